"""Resolve dispersion and noise values to SI floats: units of the target key, or % of nominal."""

from __future__ import annotations

import difflib
from typing import Any

from srtfs.config.models_sim import NOISE_TARGETS
from srtfs.config.units import KINDS, Unit, UnitMismatch, convert

SPREAD_FIELDS = ("sigma", "half_width")  # differences: a temperature spread is a delta
LEVEL_FIELDS = ("mean", "low", "high", "mode")
MAX_SCALE_NOISE = 1.0  # a scale knob's per-step spread (σ, half-width; a walk's σ per √s)
SIGMAS = 5.0  # a normal dispersion's draws are checked over mean ± 5 sigma


class _NeedsNominal(Exception):
    """'%' on a target whose nominal comes from a file not read yet."""


def _is_percent(value: Any) -> bool:
    return isinstance(value, str) and value.strip().endswith(("%", "percent"))


def _value(raw: Any, marker: Unit, nominal, spread: bool) -> float:
    if _is_percent(raw):
        fraction = convert(raw, Unit("", *KINDS[""]))
        if nominal is None:
            raise _NeedsNominal
        if spread and nominal == 0.0:
            raise UnitMismatch(
                f"'%' is relative to the nominal value, which is 0 here; got {raw!r}"
            )
        return fraction * abs(nominal) if spread else fraction * nominal
    delta = marker.delta or (spread and marker.unit == "K")
    return convert(raw, Unit(marker.unit, marker.kind, marker.example, delta))


def _resolve_fields(spec, fields, marker, nominal, key: str) -> bool:
    """Resolve ``fields`` of ``spec`` in place; False when a field must wait for the nominal."""
    complete = True
    for field in fields:
        raw = spec._raw.get(field)
        if raw is None:
            continue
        try:
            if field == "values":
                setattr(spec, field, [_value(v, marker, nominal, False) for v in raw])
            else:
                setattr(spec, field, _value(raw, marker, nominal, field in SPREAD_FIELDS))
        except _NeedsNominal:
            complete = False
        except UnitMismatch as exc:
            raise ValueError(f"{key}.{field}: {exc}") from None
    return complete


def _check_dispersion(spec, nominal, key: str) -> None:
    for field in SPREAD_FIELDS:
        value = getattr(spec, field)
        if isinstance(value, float) and value <= 0.0:
            raise ValueError(f"{key}.{field}: must be greater than 0, got {value:g}")
    if isinstance(spec.low, float) and isinstance(spec.high, float) and spec.low >= spec.high:
        raise ValueError(f"{key}.low: must be less than high ({spec.high:g}), got {spec.low:g}")
    centre = spec.mode if spec.mode is not None else spec.mean if spec.mean is not None else nominal
    bounded = spec.distribution in ("truncated_normal", "triangular")
    if bounded and isinstance(spec.low, float) and isinstance(centre, float):
        if not spec.low <= centre <= spec.high:
            field = "mode" if spec.distribution == "triangular" else "mean"
            raise ValueError(
                f"{key}.{field}: {centre:g} lies outside [low, high] "
                f"= [{spec.low:g}, {spec.high:g}]"
            )


def _support(spec, nominal) -> tuple[float, float, str] | None:
    """(lowest, highest) value a dispersion can draw, and how that was bounded."""
    kind = spec.distribution
    mean = spec.mean if spec.mean is not None else nominal
    if kind == "choice":
        values = [v for v in spec.values or [] if isinstance(v, float)]
        return (min(values), max(values), "values") if values else None
    if kind == "normal":
        if not isinstance(mean, float) or not isinstance(spec.sigma, float):
            return None
        return mean - SIGMAS * spec.sigma, mean + SIGMAS * spec.sigma, "±5σ band"
    if isinstance(spec.low, float) and isinstance(spec.high, float):
        return spec.low, spec.high, "range"
    if isinstance(spec.half_width, float) and isinstance(mean, float):
        return mean - spec.half_width, mean + spec.half_width, "range"
    return None


WRAPPING = ("launch.azimuth",)  # an angle: a draw past 360° points where it minus 360° does


def _check_range(cfg, path: str, spec, nominal, key: str) -> None:
    """Every draw of a dispersion must lie in the key's valid range (plausible.key_range)."""
    from srtfs.config.paths import quantity_unit
    from srtfs.config.plausible import key_range

    support = _support(spec, nominal)
    if support is None or path in WRAPPING:
        return
    lo, hi, what = support
    valid = key_range(cfg, path)
    unit = quantity_unit(path)
    u = f" {unit}" if unit else ""
    if spec.distribution == "choice":
        bad = [v for v in spec.values if isinstance(v, float) and not valid.contains(v)]
        if bad:
            raise ValueError(f"{key}.values: {bad[0]:g}{u} is outside the valid range of {path} "
                             f"({valid.text(unit)})")
        return
    if valid.contains(lo) and valid.contains(hi):
        return
    fix = ("use truncated_normal with low/high inside it" if spec.distribution == "normal"
           else "narrow it, or use truncated_normal with low/high inside it")
    raise ValueError(f"{key}: the {spec.distribution}'s {what} [{lo:g}, {hi:g}]{u} leaves the valid "
                     f"range of {path} ({valid.text(unit)}); {fix}")


def _check_humid_air(cfg) -> None:
    """The hottest, most humid draw at the lowest pressure must be air that holds its water
    (``site.relative_humidity`` refuses the nominal; these are the draws around it)."""
    from srtfs.config.paths import nominal as nominal_of
    from srtfs.core.atmosphere import boiling

    site, drawn = cfg.site, {p: cfg.uncertainty.dispersions.get(p) for p in SITE_AIR}
    if site.temperature is None or not any(drawn.values()):
        return

    def end(path, high: bool):
        spec, nominal = drawn[path], nominal_of(cfg, path)
        support = _support(spec, nominal) if spec is not None else None
        return nominal if support is None else support[1 if high else 0]
    pressure = end("site.pressure", False) if site.pressure is not None else site.standard_pressure()
    why = boiling(end("site.temperature", True), pressure, end("site.relative_humidity", True))
    if why:
        keys = " and ".join(f"uncertainty.dispersions.{p}" for p, spec in drawn.items() if spec is not None)
        raise ValueError(f"{keys}: the hottest, most humid draw at the lowest pressure: {why}; narrow "
                         "the dispersion")


def _unknown_target(key: str, path: str, allowed, cfg=None) -> ValueError:
    from srtfs.config.paths import NOT_DISPERSIBLE, field_marker, schema_paths

    if path in schema_paths(cfg) and field_marker(path) is not None:
        if path.startswith(NOT_DISPERSIBLE):  # a key of the whole batch, not of a flight
            return ValueError(f"{key}: {path!r} is shared by every flight and cannot be dispersed "
                              "(sweep it with srtfs sweep --vary)")
        from srtfs.config.paths import NOT_DISPERSIBLE_IN_STAGE

        parts = path.split(".", 2)
        if parts[0] == "stages" and len(parts) == 3 and parts[2].startswith(NOT_DISPERSIBLE_IN_STAGE):
            return ValueError(f"{key}: {path!r} cannot be dispersed: a stage's separation, ignition, "
                              "tumble area and geometry are the same for every flight (sweep them "
                              "with srtfs sweep --vary; an ignition's failure is "
                              "ignition.failure_probability)")
        from srtfs.config.paths import per_stage_hint

        hint = per_stage_hint(cfg, path) if cfg is not None else None
        if hint is not None:
            return ValueError(f"{key}: {hint}")
        return ValueError(f"{key}: {path!r} is not set in this config; give it a value to disperse it")
    close = difflib.get_close_matches(path, list(allowed), n=3, cutoff=0.5)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    return ValueError(f"{key}: {path!r} is not a numeric config key that can vary{hint}")


WIND_KNOBS = ("wind.speed", "wind.direction")


def wind_source(cfg) -> str | None:
    """What the winds come from when it is not ``wind.speed``/``wind.direction`` (a table, levels,
    a sounding or a forecast: those two keys are then unused), else None."""
    atm = cfg.atmosphere
    if atm.model in ("sounding", "forecast"):
        return str(atm.sounding or atm.file)
    if cfg.wind.levels is not None:
        return "wind.levels"
    if cfg.wind.profile == "table":
        return "wind.table (profile: table)"
    return None


SITE_AIR = ("site.temperature", "site.pressure", "site.relative_humidity")


def _changes_no_flight(cfg, path: str, key: str, final: bool) -> None:
    """A note (``srtfs check``, ``srtfs run``) for a dispersion or noise of a wind key the wind
    source leaves unused, or of the site's air under a sounding or forecast: it changes no flight."""
    notes = getattr(cfg, "_notes", None)
    if not final or notes is None:
        return
    source = wind_source(cfg) if path in WIND_KNOBS else None
    if source is not None:
        notes.append(f"{key} changes no flight: the winds come from {source}, not {path} "
                     "(wind.turbulence_intensity's gusts still apply)")
    atm = cfg.atmosphere
    if path in SITE_AIR and atm.model in ("sounding", "forecast"):
        notes.append(f"{key} changes no flight: the air's temperature, pressure and humidity come from "
                     f"{atm.sounding or atm.file}, not {path}")


def resolve_uncertainty(cfg, final: bool) -> None:
    """Turn every dispersion/noise value into an SI float in place (raises ValueError).

    ``final=False`` (model validation) leaves '%' values whose nominal comes from a motor file
    not yet read; the loader calls again with ``final=True`` once the files are attached.
    """
    from srtfs.config.paths import field_marker, numeric_paths
    from srtfs.config.paths import nominal as nominal_of

    allowed = numeric_paths(cfg)
    for path, spec in cfg.uncertainty.dispersions.items():
        key = f"uncertainty.dispersions.{path}"
        if path not in allowed:
            raise _unknown_target(key, path, allowed, cfg)
        _changes_no_flight(cfg, path, key, final)
        if path.endswith(".failure_probability"):
            raise ValueError(f"{key}: each flight already draws this failure with that probability; a "
                             "distribution over the probability flies as its mean: set the mean as "
                             f"{path} (or compare values with `srtfs sweep --vary {path}=...`)")
        marker, nominal = field_marker(path), nominal_of(cfg, path)
        fields = (*LEVEL_FIELDS, *SPREAD_FIELDS, "values")
        done = _resolve_fields(spec, fields, marker, nominal, key)
        if not done and final:
            raise ValueError(f"{key}: '%' needs a nominal value; set {path} in the config")
        _check_dispersion(spec, nominal, key)
        if done:
            _check_range(cfg, path, spec, nominal, key)
    if final:
        _check_humid_air(cfg)
    for path, spec in cfg.uncertainty.noise.items():
        key = f"uncertainty.noise.{path}"
        if path.split(".")[-2:] == ["motor", "burn_time_scale"]:
            raise ValueError(f"{key}: a burn's time axis takes no per-step noise (each flight reads its "
                             f"thrust curve at one time scale); disperse it instead: uncertainty.dispersions."
                             f"{path}, drawn once per flight")
        if path not in NOISE_TARGETS:
            raise ValueError(f"{key}: per-step noise applies only to {', '.join(NOISE_TARGETS)}")
        _changes_no_flight(cfg, path, key, final)
        if not _resolve_fields(spec, SPREAD_FIELDS, field_marker(path), nominal_of(cfg, path), key) and final:
            raise ValueError(f"{key}: '%' needs a nominal value, and this config sets no top-level {path} (a "
                             "stages config: each stage has its own); give the spread as a number (1 % of a "
                             "scale is 0.01)")
        for field in SPREAD_FIELDS:
            value = getattr(spec, field)
            if isinstance(value, float) and value <= 0.0:
                raise ValueError(f"{key}.{field}: must be greater than 0, got {value:g}")
            if isinstance(value, float) and path.endswith("_scale") and value > MAX_SCALE_NOISE:
                raise ValueError(f"{key}.{field}: {value:g} is implausible for a scale (at most "
                                 f"{MAX_SCALE_NOISE:g}, 100 % of the nominal 1: a white-noise σ of 1 "
                                 "already makes the scale negative on a sixth of the steps)")
