"""Stop-when-converged criteria of ``srtfs run --until STAT:TOL`` and their check.

STAT is ``<event>.<statistic>`` (statistic: mean, std, or a percentile pNN such as p2_5, p50,
p99) or ``cepNN`` (the CEP radius at NN %). TOL is relative with ``%`` (of the statistic's
current value) or absolute with a unit (``2 m``, ``5 ft``, ``0.1 s``; SI when bare). A
criterion is met when the half-width of the statistic's confidence interval
(``srtfs.analysis.intervals``) is at most its tolerance.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from srtfs.analysis import intervals
from srtfs.core.records import EVENT_UNITS
from srtfs.errors import InputError, said

TARGET_EVENTS = {**EVENT_UNITS, "landing_distance_m": "m"}
_PERCENTILE = re.compile(r"^p(\d+(?:_\d+)?)$")
_CEP = re.compile(r"^cep(\d+(?:[._]\d+)?)$")
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*)$")


@dataclass(frozen=True)
class Criterion:
    text: str  # as the user wrote it, e.g. "apogee_agl_m.mean:0.5%"
    statistic: str  # "apogee_agl_m.mean" or "cep90"
    event: str | None  # None for a CEP radius
    kind: str  # mean | std | quantile | cep
    q: float  # the quantile (0..1) for quantile and cep
    relative: bool
    tolerance: float  # a fraction when relative, else in the statistic's SI unit
    units: str


def _statistic(text: str, name: str) -> tuple[str | None, str, float, str]:
    cep = _CEP.match(name)
    if cep:
        level = float(cep.group(1).replace("_", "."))
        if not 0.0 < level < 100.0:
            raise InputError(f"{said('--until', 'until')} {text}: CEP level {level:g} is not between 0 and 100")
        return None, "cep", level / 100.0, "m"
    event, _, stat = name.rpartition(".")
    if event not in TARGET_EVENTS:
        known = ", ".join(sorted(TARGET_EVENTS))
        raise InputError(f"{said('--until', 'until')} {text}: {event or name!r} is not an event (one of {known}, or cepNN)")
    units = TARGET_EVENTS[event]
    if stat in ("mean", "std"):
        return event, stat, float("nan"), units
    pct = _PERCENTILE.match(stat)
    if pct:
        q = float(pct.group(1).replace("_", ".")) / 100.0
        if 0.0 < q < 1.0:
            return event, "quantile", q, units
    raise InputError(f"{said('--until', 'until')} {text}: statistic {stat!r} of {event} is not mean, std or a percentile such as p50, p97_5")


def _tolerance(text: str, tol: str, units: str) -> tuple[bool, float]:
    m = _NUMBER.match(tol)
    if not m:
        raise InputError(f"{said('--until', 'until')} {text}: tolerance {tol.strip()!r} has no number (e.g. 0.5% or 2 m)")
    value, unit = float(m.group(1)), m.group(2).strip()
    if not math.isfinite(value) or value <= 0.0:
        raise InputError(f"{said('--until', 'until')} {text}: tolerance must be a positive number, got {tol.strip()!r}")
    if unit in ("%", "percent"):
        return True, value / 100.0
    if not unit:
        return False, value
    import pint

    from srtfs.config.units import registry

    ureg = registry()
    target = "dimensionless" if units in ("1", "") else units.replace("^", "**")
    try:
        return False, float(ureg.Quantity(value, unit).to(target).magnitude)
    except (pint.errors.PintError, ValueError, TypeError, AttributeError, AssertionError):
        raise InputError(f"{said('--until', 'until')} {text}: tolerance unit {unit!r} is not a unit of {units}") from None


def parse(text: str) -> Criterion:
    """One ``STAT:TOL`` (InputError naming it when malformed)."""
    stat, sep, tol = text.partition(":")
    if not sep or not stat.strip():
        raise InputError(f"{said('--until', 'until')} {text}: expected STAT:TOL, e.g. apogee_agl_m.mean:0.5% or cep90:5%")
    event, kind, q, units = _statistic(text, stat.strip())
    relative, tolerance = _tolerance(text, tol, units)
    return Criterion(text, stat.strip(), event, kind, q, relative, tolerance, units)


def _value_interval(c: Criterion, events: dict, ok: np.ndarray, level: float):
    if c.kind == "cep":
        east = np.asarray(events["landing_east_m"], float)[ok]
        north = np.asarray(events["landing_north_m"], float)[ok]
        keep = np.isfinite(east) & np.isfinite(north)
        east, north = east[keep], north[keep]
        if east.size == 0:
            return float("nan"), intervals.NAN_PAIR
        radius = np.hypot(east - east.mean(), north - north.mean())
        return float(np.quantile(radius, c.q)), intervals.quantile_interval(radius, c.q, level)
    if c.event == "landing_distance_m":
        x = np.hypot(np.asarray(events["landing_east_m"], float), np.asarray(events["landing_north_m"], float))
    else:
        x = np.asarray(events[c.event], float)
    x = x[ok]
    x = x[np.isfinite(x)]
    if x.size < 2:
        return float("nan"), intervals.NAN_PAIR
    if c.kind == "mean":
        return float(x.mean()), intervals.mean_interval(x, level)
    if c.kind == "std":
        return float(x.std(ddof=1)), intervals.std_interval(x, level)
    return float(np.quantile(x, c.q)), intervals.quantile_interval(x, c.q, level)


class Until:
    """The criteria of one run; ``check(events, status)`` after every round of chunks."""

    def __init__(self, specs: list[str] | str, level: float = 0.95):
        self.specs = [specs] if isinstance(specs, str) else list(specs)  # one criterion as a string too
        self.level = intervals.check_level(level, "level")  # (95 is 95 %, as --ci takes it)
        self.criteria = [parse(s) for s in self.specs]
        if not self.criteria:
            raise InputError(f"{said('--until', 'until')}: give at least one STAT:TOL")

    def check(self, events: dict, status: np.ndarray) -> dict:
        """{"met": bool, "flights": flown, "statistics": [row per criterion]}."""
        status = np.asarray(status)
        ok = status == 0
        rows = []
        for c in self.criteria:
            value, (lo, hi) = _value_interval(c, events, ok, self.level)
            half = (hi - lo) / 2.0
            tol = c.tolerance * abs(value) if c.relative else c.tolerance
            met = bool(np.isfinite(half) and np.isfinite(tol) and half <= tol)
            rows.append({"statistic": c.statistic, "criterion": c.text, "units": c.units,
                         "value": value, "lower": lo, "upper": hi, "half_width": half,
                         "tolerance": tol, "met": met})
        return {"met": all(r["met"] for r in rows), "flights": int(np.sum(status >= 0)),
                "statistics": rows}
