"""Is a measured flight inside the predicted band? Apogee and flight-log comparisons."""

from __future__ import annotations

import math

import numpy as np

from srtfs.analysis.stats import summary
from srtfs.errors import InputError, RunError

PREDICTED_KEYS: tuple[str, ...] = ("mean", "std", "p2_5", "p97_5")


def percentile_of(predicted, measured: float) -> float:
    """Percentage of predicted values below ``measured`` (ties count half), 0–100."""
    x = np.asarray(predicted, dtype=float)
    x = x[np.isfinite(x)]
    below = np.count_nonzero(x < measured)
    ties = np.count_nonzero(x == measured)
    return float(100.0 * (below + 0.5 * ties) / x.size)


def compare_values(predicted, measured: float) -> dict:
    """{measured, predicted {mean, std, p2_5, p97_5}, percentile, within_2sigma}."""
    stats = summary(predicted)
    if stats["count"] == 0:
        raise RunError("no successful flight to compare the measurement with")
    mean, std = stats["mean"], stats["std"]
    within = bool(abs(measured - mean) <= 2.0 * std) if np.isfinite(std) else bool(measured == mean)
    return {
        "measured": float(measured),
        "predicted": {k: stats[k] for k in PREDICTED_KEYS},
        "percentile": percentile_of(predicted, measured),
        "within_2sigma": within,
    }


def _successful(results, name: str) -> np.ndarray:
    values = np.asarray(results.events[name], dtype=float)
    ok = np.asarray(results.status) == 0
    if not np.isfinite(values[ok]).any():
        where = getattr(results, "path", None) or "the results"
        raise RunError(f"{where}: no successful flight with {name} to compare with")
    return values[ok]


def compare_apogee(results, measured_m) -> dict:
    """A measured apogee (m AGL, or text with a unit: "8777 ft") against the predicted apogees
    of the successful flights."""
    if isinstance(measured_m, str):
        from srtfs.config import parse_quantity

        measured_m = parse_quantity(measured_m, "m", "measured apogee")
    try:
        value = float(measured_m)
    except (TypeError, ValueError):
        raise InputError(f"measured apogee: expected a number of metres or a length with its unit, "
                         f"got {measured_m!r}") from None
    if not np.isfinite(value):
        raise InputError(f"measured apogee {measured_m!r} is not a finite number")
    return compare_values(_successful(results, "apogee_agl_m"), value)


def altitude_rms_m(results, time_s, altitude_m) -> tuple[float, int]:
    """RMS of measured minus predicted mean altitude where both exist; (rms, samples)."""
    hist = results.history.get("altitude_agl_m")
    if hist is None:
        return float("nan"), 0
    grid_s = np.asarray(results.time_s, dtype=float)
    mean = np.asarray(hist["mean"], dtype=float)
    n = min(grid_s.size, mean.size)
    grid_s, mean = grid_s[:n], mean[:n]
    good = np.isfinite(mean)
    if good.sum() < 2:
        return float("nan"), 0
    t = np.asarray(time_s, dtype=float)
    z = np.asarray(altitude_m, dtype=float)
    inside = np.isfinite(t) & np.isfinite(z) & (t >= grid_s[good][0]) & (t <= grid_s[good][-1])
    # Interpolate over the grid, then drop samples whose bracketing grid points are not finite.
    predicted = np.interp(t[inside], grid_s, np.where(good, mean, np.nan))
    diff = z[inside] - predicted
    diff = diff[np.isfinite(diff)]
    if diff.size == 0:
        return float("nan"), 0
    return float(np.sqrt(np.mean(diff**2))), int(diff.size)


PAD_BAND_M, PAD_WAIT_S = 2.0, 1.0  # a log that stays this near its pad level this long began on the pad
SHIFT_MIN_S = 0.005  # a lift-off within this of the prediction's: the log's own clock (0.00 s said)
FEET_RATIO_BAND = (2.8, 3.8)  # a log apogee this many times the predicted mean: feet read as metres? (1 m = 3.28 ft)
MS_RATIO_BAND = (300.0, 3000.0)  # a log apogee time this many times the predicted mean: milliseconds read as seconds?


def _one_per_time(t: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """(times, altitudes, rows merged): rows that repeat a time become one sample at that time,
    the mean of their altitudes (a logger export writing a sample twice must not weigh it twice)."""
    times, inverse, counts = np.unique(t, return_inverse=True, return_counts=True)
    if times.size == t.size:
        return t, z, 0
    return times, np.bincount(inverse, weights=z) / counts, int(t.size - times.size)


def _crossing(t: np.ndarray, z: np.ndarray, k: int, level: float) -> float:
    """The time between samples k and k + 1 where z passes ``level`` (linear)."""
    dz = z[k + 1] - z[k]
    return float(t[k] + (t[k + 1] - t[k]) * ((level - z[k]) / dz if dz > 0.0 else 1.0))


def _last_on_pad(z: np.ndarray, apogee: int, pad_level: float) -> int:
    """The last sample before the apogee within PAD_BAND_M of the pad level (-1: none); a gust
    or a pressure spike on the pad before it is passed over."""
    on_pad = np.flatnonzero(z[:apogee] - pad_level <= PAD_BAND_M)
    return int(on_pad[-1]) if on_pad.size else -1


def _predicted_liftoff_s(results) -> float:
    """When the predicted mean altitude first rises PAD_BAND_M above its start (0 without it)."""
    hist = results.history.get("altitude_agl_m")
    if hist is None:
        return 0.0
    grid = np.asarray(results.time_s, dtype=float)
    mean = np.asarray(hist["mean"], dtype=float)[: grid.size]
    good = np.flatnonzero(np.isfinite(mean))
    if good.size < 2:
        return 0.0
    g, m = grid[good], mean[good]
    up = np.flatnonzero(m - m[0] > PAD_BAND_M)
    return 0.0 if up.size == 0 or up[0] == 0 else _crossing(g, m, int(up[0]) - 1, m[0] + PAD_BAND_M)


def _align_at_liftoff(results, t: np.ndarray, z: np.ndarray, apogee: int) -> tuple[float, float, float]:
    """(time on the pad, the log's lift-off time, the shift that puts it at the prediction's)."""
    k = _last_on_pad(z, apogee, float(z[0]))
    if k < 0:
        return 0.0, math.nan, 0.0
    pad_level = float(np.median(z[: k + 1]))  # the pad's barometer noise averaged out
    k = max(_last_on_pad(z, apogee, pad_level), 0)
    waited = float(t[k + 1] - t[0])
    if waited <= PAD_WAIT_S or z[apogee] - pad_level <= PAD_BAND_M:  # (or it never left the pad)
        return waited, math.nan, 0.0
    liftoff = _crossing(t, z, k, pad_level + PAD_BAND_M)
    return waited, liftoff, _predicted_liftoff_s(results) - liftoff


def compare_log(results, log) -> dict:
    """A flight log (``srtfs.formats.read_flight_log``) against the prediction: its apogee,
    the time of its apogee and the RMS altitude difference from the predicted mean history.

    Rows repeating a time count once (their mean altitude). A log that starts on the pad
    (within PAD_BAND_M of its pad level for more than PAD_WAIT_S) is shifted in time so that
    its lift-off, where it last leaves the pad before its apogee and passes PAD_BAND_M above
    it, comes when the predicted mean altitude passes PAD_BAND_M."""
    t = np.asarray(log.time_s, dtype=float)
    z = np.asarray(log.altitude_m, dtype=float)
    good = np.isfinite(t) & np.isfinite(z)
    source = getattr(log, "source", "flight log")
    if not good.any():
        raise InputError(f"{source}: no finite altitude sample")
    t, z, merged = _one_per_time(t[good], z[good])
    i = int(np.argmax(z))
    if i == z.size - 1:  # a download cut short, or a log of the ascent alone
        raise InputError(f"{source}: holds no apogee: its highest altitude, "
                         f"{z[i]:.1f} m, is its last sample (t = {t[i]:g} s), the rocket still climbing")
    out = compare_apogee(results, float(z[i]))
    first_apogee_time = compare_values(_successful(results, "apogee_time_s"), float(t[i]))
    mean_time = first_apogee_time["predicted"]["mean"]
    slow = float(t[i]) / mean_time if mean_time > 0.0 else math.nan
    notes = [] if not merged else [
        f"{merged} rows repeat the time of the row before (a logger writing a sample more than once): "
        "each time is counted once, at its rows' mean altitude"]
    if getattr(log, "time_unit", "") is None and MS_RATIO_BAND[0] <= slow <= MS_RATIO_BAND[1]:
        notes.append(
            f"the log's apogee comes at t = {t[i]:,.0f} s, {slow:,.0f} times the predicted mean: its time "
            "header names no unit and was read as seconds; if the altimeter logs milliseconds, say so in "
            "the header (e.g. 'Time (ms)' or 'time_ms')")
        waited, liftoff, shift = 0.0, math.nan, 0.0  # (its pad time is in the same wrong unit)
    else:
        waited, liftoff, shift = _align_at_liftoff(results, t, z, i)
        shift = 0.0 if abs(shift) < SHIFT_MIN_S else shift  # (a log timed from its boost, as AltOS's)
    if shift != 0.0:
        notes.append(
            f"the log stays within {PAD_BAND_M:g} m of its start for {waited:.1f} s: time on the pad before "
            f"lift-off, taken where it last leaves the pad before its apogee (t = {liftoff:.2f} s of the log, "
            f"{PAD_BAND_M:g} m above the pad) and set where the predicted mean altitude is {PAD_BAND_M:g} m "
            f"up: its times are shifted by {shift:+.2f} s")
        t = t + shift
    out["apogee_time_s"] = (first_apogee_time if shift == 0.0 else
                            compare_values(_successful(results, "apogee_time_s"), float(t[i])))
    out["time_shift_s"] = float(shift)
    rms, samples = altitude_rms_m(results, t, z)
    out["altitude_rms_m"] = rms
    out["rms_samples"] = samples
    out["notes"] = notes
    ratio = float(z[i]) / out["predicted"]["mean"] if out["predicted"]["mean"] > 0.0 else math.nan
    if getattr(log, "altitude_unit", "") is None and FEET_RATIO_BAND[0] <= ratio <= FEET_RATIO_BAND[1]:
        out["notes"].append(
            f"the log's apogee, {z[i]:,.0f} m, is {ratio:.2f} times the predicted mean: its altitude "
            "header names no unit and was read as metres; if the altimeter logs feet, say so in the "
            "header (e.g. 'Altitude (ft)' or 'altitude_ft')")
    return out
