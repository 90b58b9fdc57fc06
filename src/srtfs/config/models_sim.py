"""Numerics of the batch (simulation) and what varies between and within flights (uncertainty)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, PrivateAttr, model_validator

from srtfs.config.models_base import StrictModel
from srtfs.config.plausible import Plausible
from srtfs.config.units import Time
from srtfs.core.records import NOISE_PATHS

Positive = Field(gt=0.0)
MULTIPLE_RTOL = 1e-6  # "output_dt is an integer multiple of dt" up to float rounding of decimals


def _multiple(big: float, small: float) -> bool:
    ratio = big / small
    return round(ratio) >= 1 and math.isclose(ratio, round(ratio), rel_tol=MULTIPLE_RTOL)


def _keep(value: Any) -> int | str:
    if value == "all":
        return "all"
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"expected a whole number >= 0 or 'all', got {value!r}")
    return value


MAX_FLIGHTS = 10**12  # a trillion flights: beyond any disk and any run's time (a typo above it)


class Simulation(StrictModel):
    flights: Annotated[int, Field(ge=1, le=MAX_FLIGHTS)] = 500
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 2017
    dt: Annotated[Time, Positive, Plausible(low=1e-7, high=10.0, unit="s")] = 0.01
    descent_dt: Annotated[Time, Positive, Plausible(low=1e-7, high=100.0, unit="s")] = 0.05
    integrator: Literal["rkf45", "rkf45-adaptive"] = "rkf45"
    model: Literal["5dof", "planar"] = "5dof"  # body axis free in 3-D, or the seed's planar 3-DOF
    output_dt: Annotated[Time, Positive, Plausible(low=1e-6, high=1000.0, unit="s")] = 0.1
    keep_trajectories: Annotated[int | str, BeforeValidator(_keep)] = 1000
    max_time: Annotated[Time, Positive, Plausible(high=1e6, unit="s")] = 1800.0
    chunk_size: Annotated[int, Field(ge=1)] | None = None
    rtol: Annotated[float, Positive] = 1e-6
    atol: Annotated[float, Positive] = 1e-6

    @model_validator(mode="after")
    def _steps(self) -> Simulation:
        if self.descent_dt < self.dt:
            raise ValueError(
                f"descent_dt: must be >= dt ({self.dt:g} s), got {self.descent_dt:g} s"
            )
        for name in ("dt", "descent_dt"):
            step = getattr(self, name)
            if not _multiple(self.output_dt, step):
                raise ValueError(
                    f"output_dt: must be an integer multiple of {name} ({step:g} s), "
                    f"got {self.output_dt:g} s"
                )
        if self.max_time < self.output_dt:
            raise ValueError("max_time: must be at least output_dt")
        return self


Raw = Annotated[Any, BeforeValidator(lambda v: _raw(v))]


def _raw(value: Any) -> float | str | None:
    """A dispersion/noise value before resolution: a number, a string with units or '%'."""
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"expected a number or a string with units, got {value!r}")
    return float(value)


Distribution = Literal["normal", "uniform", "triangular", "truncated_normal", "choice"]

# Which fields each distribution takes: (required groups, allowed fields).
DISTRIBUTION_FIELDS: dict[str, tuple[tuple[tuple[str, ...], ...], set[str]]] = {
    "normal": ((("sigma",),), {"mean", "sigma"}),
    "uniform": ((("low", "high"), ("half_width",)), {"mean", "low", "high", "half_width"}),
    "triangular": (
        (("low", "high"), ("half_width",)),
        {"mean", "low", "high", "half_width", "mode"},
    ),
    "truncated_normal": ((("sigma", "low", "high"),), {"mean", "sigma", "low", "high"}),
    "choice": ((("values",),), {"values"}),
}


class Dispersion(StrictModel):
    """Drawn once per flight. After loading every value is an SI float (or None: nominal)."""

    distribution: Distribution
    mean: Raw = None
    sigma: Raw = None
    low: Raw = None
    high: Raw = None
    half_width: Raw = None
    mode: Raw = None
    values: list[Raw] | None = None
    _raw: dict = PrivateAttr(default_factory=dict)

    @model_validator(mode="after")
    def _fields_for_distribution(self) -> Dispersion:
        self._raw = self.model_dump(exclude_none=True)
        groups, allowed = DISTRIBUTION_FIELDS[self.distribution]
        given = {
            k
            for k in ("mean", "sigma", "low", "high", "half_width", "mode", "values")
            if getattr(self, k) is not None
        }
        for field in sorted(given - allowed):
            raise ValueError(
                f"{field}: not used by distribution {self.distribution!r} "
                f"(it takes {', '.join(sorted(allowed))})"
            )
        if not any(set(group) <= given for group in groups):
            needs = " or ".join(", ".join(group) for group in groups)
            raise ValueError(f"distribution: {self.distribution!r} needs {needs}")
        if self.distribution in ("uniform", "triangular") and {"low", "high"} <= given:
            if "half_width" in given or "mean" in given:
                raise ValueError(
                    "half_width: give either low/high or half_width (about mean or nominal)"
                )
        if self.values is not None and not self.values:
            raise ValueError("values: needs at least one value")
        return self


class Noise(StrictModel):
    """Re-drawn at every time step (wiener: a random walk, increments sigma * sqrt(dt))."""

    process: Literal["gaussian", "uniform", "wiener"]
    sigma: Raw = None
    half_width: Raw = None
    _raw: dict = PrivateAttr(default_factory=dict)

    @model_validator(mode="after")
    def _fields_for_process(self) -> Noise:
        self._raw = self.model_dump(exclude_none=True)
        needed = "half_width" if self.process == "uniform" else "sigma"
        other = "sigma" if needed == "half_width" else "half_width"
        if getattr(self, needed) is None:
            raise ValueError(f"{needed}: process {self.process!r} needs {needed}")
        if getattr(self, other) is not None:
            raise ValueError(f"{other}: not used by process {self.process!r}")
        return self


NOISE_TARGETS = tuple(NOISE_PATHS)  # the knobs the kernel re-draws at every step


class Uncertainty(StrictModel):
    dispersions: dict[str, Dispersion] = {}
    noise: dict[str, Noise] = {}
    # random: each flight draws its own values; sobol: a Saltelli design over the dispersions
    # (montecarlo/design.py), for variance-based sensitivity indices (docs/sensitivity.md)
    design: Literal["random", "sobol"] = "random"
    # a chunk's rows of a Sobol design ({dotted path: (n,) values}), set by the runner per task
    _design_values: object = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _design_has_inputs(self) -> Uncertainty:
        if self.design == "sobol" and not self.dispersions:  # (`srtfs check` says it, as run does)
            raise ValueError("design: 'sobol' needs at least one entry under uncertainty.dispersions "
                             "(nothing is dispersed)")
        return self
