"""Per-flight values of the dispersed config keys, by inverse CDF of each flight's own uniforms.

Flight *i* draws uniform u from its key (``srtfs.core.rng``) on a sub-stream named after the
dotted path, so its values never depend on the batch, the chunking, the worker count, or on
which other keys are dispersed. A chunk of a Sobol design (``montecarlo/design.py``) carries
its rows on the config instead, and its flights fly those.
"""

from __future__ import annotations

import numpy as np

from srtfs.config import Config, get_path
from srtfs.core import rng


def _uniforms(keys: np.ndarray, path: str) -> np.ndarray:
    return rng.uniforms(keys, rng.STREAM_DISPERSION * 0x100000000 + rng.stream_id(path), 0)


def draw(dist, nominal: float, u: np.ndarray) -> np.ndarray:
    """Values of one dispersion (a resolved ``srtfs.config.Dispersion``) at uniforms u."""
    kind = dist.distribution
    mean = nominal if dist.mean is None else dist.mean
    if kind in ("normal", "truncated_normal"):
        from scipy.special import ndtr, ndtri  # only batches with a normal pay scipy's import
    if kind == "normal":
        return mean + dist.sigma * ndtri(u)
    if kind == "choice":
        values = np.asarray(dist.values, float)
        return values[np.minimum((u * values.size).astype(np.int64), values.size - 1)]
    if kind == "truncated_normal":
        lo, hi = ndtr((dist.low - mean) / dist.sigma), ndtr((dist.high - mean) / dist.sigma)
        return np.clip(mean + dist.sigma * ndtri(lo + u * (hi - lo)), dist.low, dist.high)
    if dist.low is not None and dist.high is not None:
        low, high = dist.low, dist.high
    else:
        low, high = mean - dist.half_width, mean + dist.half_width
    if kind == "uniform":
        return low + (high - low) * u
    mode = mean if dist.mode is None else dist.mode  # triangular
    width = high - low
    cut = (mode - low) / width
    left = low + np.sqrt(u * width * (mode - low))
    right = high - np.sqrt((1.0 - u) * width * (high - mode))
    return np.where(u < cut, left, right)


# Per-flight weather draws, stored in /params like dispersed keys (SPEC §7).
MEMBER_PATH = "atmosphere.member"  # float index of the ensemble member (0 = control)
TIME_PATH = "launch.time"  # s since 1970-01-01T00:00Z (UTC)
WEATHER_UNITS = {MEMBER_PATH: "1", TIME_PATH: "s"}


def weather_paths(cfg: Config) -> list[str]:
    """The /params names :func:`weather_draws` gives for this config (may be empty)."""
    atm = cfg.atmosphere
    if not atm.per_flight_weather:
        return []
    return [MEMBER_PATH, TIME_PATH]


def weather_inputs(cfg: Config) -> list[str]:
    """The weather draws that vary between flights (a Sobol design's columns): the member of
    ``member: all`` over several members, the time of a launch window."""
    atm = cfg.atmosphere
    if not atm.per_flight_weather:
        return []
    out, fc = [], atm.forecast_data
    if atm.member == "all" and fc is not None and len(fc.members) > 1:
        out.append(MEMBER_PATH)
    if isinstance(atm.time, list):
        out.append(TIME_PATH)
    return sorted(out)


def weather_draws(cfg: Config, keys: np.ndarray) -> dict[str, np.ndarray]:
    """Per-flight ``atmosphere.member`` and ``launch.time`` for a launch window or
    ``member: all``, each from the flight's own stream; {} for a single profile."""
    if not weather_paths(cfg):
        return {}
    return weather_values(cfg, np.asarray(keys).size, _uniforms(keys, MEMBER_PATH), _uniforms(keys, TIME_PATH))


def weather_values(cfg: Config, n: int, u_member, u_time) -> dict[str, np.ndarray]:
    """``atmosphere.member`` and ``launch.time`` of n flights from their uniforms: uniform over
    the members in file order, uniform over the window's whole minutes (so flights share
    profiles); a uniform that is None (no such draw) gives the first member or minute. {} for a
    single profile."""
    if not weather_paths(cfg):
        return {}
    from srtfs.formats.forecast import utc_time

    atm, fc = cfg.atmosphere, cfg.atmosphere.forecast_data
    if atm.member == "all":
        u = np.zeros(n) if u_member is None else np.asarray(u_member, float)
        count = fc.members.size
        member = fc.members[np.minimum((u * count).astype(np.int64), count - 1)].astype(float)
    else:
        member = np.full(n, float(atm.member))
    if isinstance(atm.time, list):
        start, end = (float(utc_time(t).astype("int64")) for t in atm.time)
        minutes = np.floor((end - start) / 60.0) + 1.0  # whole minutes, both ends included
        u = np.zeros(n) if u_time is None else np.asarray(u_time, float)
        time_s = start + 60.0 * np.minimum(np.floor(u * minutes), minutes - 1.0)
    else:
        time_s = np.full(n, float(utc_time(atm.time).astype("int64")))
    return {MEMBER_PATH: member, TIME_PATH: time_s}


# Per-flight failure draws (SPEC §7): 1.0 where the device (or ignition) fails, else 0.0.
FAILED_UNITS = ""  # a flag; the store writes these /params as bool


def recovery_failed_path(device: str) -> str:
    return f"recovery.{device}.failed"


def ignition_failed_path(stage: str) -> str:
    return f"stages.{stage}.ignition.failed"


def failure_probabilities(cfg: Config) -> dict[str, float]:
    """{param path: probability} of every recovery device (of every stage) and every upper
    stage's ignition whose ``failure_probability`` is above 0."""
    out = {}
    for stage in cfg.stage_list():
        for device in stage.recovery:
            if device.failure_probability > 0.0:
                out[recovery_failed_path(device.name)] = float(device.failure_probability)
        ignition = stage.ignition
        if ignition is not None and ignition.failure_probability > 0.0:
            out[ignition_failed_path(stage.name)] = float(ignition.failure_probability)
    return out


def failure_paths(cfg: Config) -> list[str]:
    """The /params names :func:`failure_draws` gives for this config (may be empty)."""
    return sorted(failure_probabilities(cfg))


def draw_failures(probability: float, u: np.ndarray) -> np.ndarray:
    """1.0 where the uniform u falls below the failure probability, else 0.0."""
    return (np.asarray(u, float) < float(probability)).astype(float)


def failure_draws(cfg: Config, keys: np.ndarray) -> dict[str, np.ndarray]:
    """Per-flight failure flags, each from the flight's own stream named after its path."""
    return {path: draw_failures(p, _uniforms(keys, path))
            for path, p in sorted(failure_probabilities(cfg).items())}


def sample(cfg: Config, keys: np.ndarray) -> dict[str, np.ndarray]:
    """{dotted path: (N,) values} for every dispersed key of the config, for flights ``keys``,
    plus the per-flight weather draws (:func:`weather_draws`) where the config asks for them,
    and the failure flags of recovery devices and ignitions (:func:`failure_draws`)."""
    rows = cfg.uncertainty._design_values
    if rows is not None:  # a Sobol design's rows for this chunk, in flight order
        out = {path: np.asarray(rows[path], float)[: np.size(keys)] for path in sorted(rows)}
        for path, flags in failure_draws(cfg, keys).items():  # not a column in earlier stores
            out.setdefault(path, flags)
        return out
    out = {}
    for path, dist in sorted(cfg.uncertainty.dispersions.items()):
        out[path] = draw(dist, get_path(cfg, path), _uniforms(keys, path))
    out.update(weather_draws(cfg, keys))
    out.update(failure_draws(cfg, keys))
    return out
