"""Valid ranges of config keys, one definition for nominal values and dispersed draws.

A field's range is what its pydantic annotation says: ``Field(gt=..., ge=..., lt=..., le=...)``
for physics (a mass is > 0) and :class:`Plausible` for absurd magnitudes (SPEC §7: a mass over
1e6 kg, a CD above 50). :func:`key_range` reads both back for a dotted path, so the dispersion
check (``uncertainty.py``) refuses a distribution whose draws can leave the range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import annotated_types as at
from pydantic_core import core_schema

SIGMAS = 5.0  # a normal's draws are checked over mean ± 5 sigma


@dataclass(frozen=True)
class Plausible:
    """Plausibility bounds of a physical input (refuses absurd magnitudes only)."""

    low: float | None = None
    high: float | None = None
    unit: str = ""

    def __get_pydantic_core_schema__(self, source, handler):
        return core_schema.no_info_after_validator_function(self.check, handler(source))

    def check(self, value):
        if value is None:
            return value
        u = f" {self.unit}" if self.unit else ""
        if self.high is not None and value > self.high:
            raise ValueError(f"{value:g}{u} is above the plausibility bound {self.high:g}{u}")
        if self.low is not None and value < self.low:
            raise ValueError(f"{value:g}{u} is below the plausibility bound {self.low:g}{u}")
        return value


@dataclass(frozen=True)
class Range:
    low: float = -math.inf
    low_open: bool = False
    high: float = math.inf
    high_open: bool = False

    def contains(self, value: float) -> bool:
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def text(self, unit: str) -> str:
        u = f" {unit}" if unit else ""
        lo = "" if self.low == -math.inf else f"{'>' if self.low_open else '>='} {self.low:g}{u}"
        hi = "" if self.high == math.inf else f"{'<' if self.high_open else '<='} {self.high:g}{u}"
        return " and ".join(p for p in (lo, hi) if p) or "any value"


def _metadata(annotation, out: list) -> None:
    out.extend(getattr(annotation, "__metadata__", ()))
    import typing

    for arg in typing.get_args(annotation):
        _metadata(arg, out)


def _range_of(field) -> Range:
    meta = list(field.metadata)
    _metadata(field.annotation, meta)
    r = Range()
    for m in meta:
        items = list(getattr(m, "metadata", [])) if not isinstance(m, (at.Gt, at.Ge, at.Lt, at.Le, Plausible)) else [m]
        for item in items or [m]:
            if isinstance(item, at.Gt) and item.gt >= r.low:
                r = Range(float(item.gt), True, r.high, r.high_open)
            elif isinstance(item, at.Ge) and item.ge > r.low:
                r = Range(float(item.ge), False, r.high, r.high_open)
            elif isinstance(item, at.Lt) and item.lt <= r.high:
                r = Range(r.low, r.low_open, float(item.lt), True)
            elif isinstance(item, at.Le) and item.le < r.high:
                r = Range(r.low, r.low_open, float(item.le), False)
            elif isinstance(item, Plausible):
                if item.low is not None and item.low > r.low:
                    r = Range(item.low, False, r.high, r.high_open)
                if item.high is not None and item.high < r.high:
                    r = Range(r.low, r.low_open, item.high, False)
    return r


def key_range(cfg, path: str) -> Range:
    """The valid range of a dotted config path (field constraints, plausibility, the body)."""
    from srtfs.config.paths import _schema_walk

    found = _schema_walk(path)
    if found is None:
        return Range()
    model, name = found
    r = _range_of(model.model_fields[name])
    rocket, local = cfg.rocket, path
    if path.startswith("stages.") and getattr(cfg, "stages", None):  # a stage's own body
        stage_name, local = path.split(".")[1], ".".join(path.split(".")[2:])
        rocket = next((st.rocket for st in cfg.stages if st.name == stage_name), None)
    if rocket is None:
        return r
    length = rocket.length
    if local in ("rocket.dry_cg", "motor.propellant_cg", "motor.oxidizer.cg", "motor.fuel.cg"):
        r = Range(max(r.low, 0.0), False, min(r.high, length), False)
    if local == "motor.position":
        r = Range(max(r.low, 0.0), False, min(r.high, length * 1.1), False)
    return r


MAX_DT_S = 0.05  # a fixed body step above this resolves neither a burn nor the pitch motion
MAX_DESCENT_DT_S = 1.0  # a canopy's opening and the fall's transient take 1-2 s
WALK_SPREAD_WARN = 0.5  # a scale's Wiener walk this wide over max_time is held at 0 often


def step_warnings(cfg) -> list[str]:
    """One-line warnings for integration steps far below what the flight needs, or too long."""
    sim, out = cfg.simulation, []
    steps = sim.max_time / sim.dt
    if sim.dt < 1e-4:
        out.append(f"simulation.dt {sim.dt:g} s is far below what a rocket flight needs "
                   f"(1e-3 to 1e-2 s); up to {steps:,.0f} steps per flight will be slow")
    motor = cfg.motor.data if cfg.motor is not None else cfg.stage_list()[0].motor.data
    burn_s = float(motor.time_s[-1]) if motor is not None and len(motor.time_s) else math.nan
    fixed = sim.integrator == "rkf45"
    if math.isfinite(burn_s) and sim.dt > burn_s:
        out.append(f"simulation.dt {sim.dt:g} s is longer than the motor burn ({burn_s:g} s): "
                   "the thrust curve is not resolved")
    elif fixed and sim.dt > MAX_DT_S:
        out.append(f"simulation.dt {sim.dt:g} s is far above what a rocket flight needs (1e-3 to 1e-2 s): "
                   "the boost and the pitch motion are not resolved and flights may fail; use 0.01 s "
                   "or simulation.integrator: rkf45-adaptive")
    if fixed and sim.descent_dt > MAX_DESCENT_DT_S:
        out.append(f"simulation.descent_dt {sim.descent_dt:g} s is far above what a descent needs "
                   f"(0.05 to 0.5 s): the fall after apogee and each canopy's opening are not resolved "
                   "(landing points move by tens of metres)")
    for path, spec in cfg.uncertainty.noise.items():
        if spec.process == "wiener" and path.endswith("_scale") and isinstance(spec.sigma, float):
            spread = spec.sigma * math.sqrt(sim.max_time)
            if spread >= WALK_SPREAD_WARN:
                out.append(f"uncertainty.noise.{path}: a random walk of σ {spec.sigma:g}/√s spreads "
                           f"{spread:.2g} over max_time {sim.max_time:g} s: the scale wanders to 0 "
                           "(where it is held) on many flights")
    given = sorted({"rtol", "atol"} & sim.model_fields_set)
    if given and fixed:
        out.append(f"simulation.{'/'.join(given)} apply to integrator rkf45-adaptive only; the fixed "
                   "steps of rkf45 (dt, descent_dt) ignore them")
    return out
