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


PAD_BAND_M, PAD_WAIT_S = 2.0, 1.0  # a log that stays this near its start this long began on the pad
FEET_RATIO_BAND = (2.8, 3.8)  # a log apogee this many times the predicted mean: feet read as metres? (1 m = 3.28 ft)
MS_RATIO_BAND = (300.0, 3000.0)  # a log apogee time this many times the predicted mean: milliseconds read as seconds?


def compare_log(results, log) -> dict:
    """A flight log (``srtfs.formats.read_flight_log``) against the prediction: its apogee,
    the time of its apogee and the RMS altitude difference from the predicted mean history."""
    t = np.asarray(log.time_s, dtype=float)
    z = np.asarray(log.altitude_m, dtype=float)
    good = np.isfinite(t) & np.isfinite(z)
    source = getattr(log, "source", "flight log")
    if not good.any():
        raise InputError(f"{source}: no finite altitude sample")
    rows = np.flatnonzero(good)
    i = int(rows[np.argmax(z[good])])
    if i == rows[-1]:  # a download cut short, or a log of the ascent alone
        raise InputError(f"{source}: holds no apogee: its highest altitude, "
                         f"{z[i]:.1f} m, is its last sample (t = {t[i]:g} s), the rocket still climbing")
    out = compare_apogee(results, float(z[i]))
    out["apogee_time_s"] = compare_values(_successful(results, "apogee_time_s"), float(t[i]))
    rms, samples = altitude_rms_m(results, t, z)
    out["altitude_rms_m"] = rms
    out["rms_samples"] = samples
    still = np.flatnonzero(np.abs(z[good] - z[rows[0]]) > PAD_BAND_M)
    waited = float(t[rows[still[0]]] - t[rows[0]]) if still.size else 0.0
    mean_time = out["apogee_time_s"]["predicted"]["mean"]
    slow = float(t[i]) / mean_time if mean_time > 0.0 else math.nan
    if getattr(log, "time_unit", "") is None and MS_RATIO_BAND[0] <= slow <= MS_RATIO_BAND[1]:
        out["notes"] = [
            f"the log's apogee comes at t = {t[i]:,.0f} s, {slow:,.0f} times the predicted mean: its time "
            "header names no unit and was read as seconds; if the altimeter logs milliseconds, say so in "
            "the header (e.g. 'Time (ms)' or 'time_ms')"]
        waited = 0.0  # (its pad time is in the same wrong unit)
    else:
        out["notes"] = []
    out["notes"] += [] if waited <= PAD_WAIT_S else [
        f"the log stays within {PAD_BAND_M:g} m of its start for {waited:.1f} s: time on the pad before "
        "lift-off; its times are taken from the log's zero, so the apogee time and the RMS compare a "
        "shifted flight (trim the log to start at lift-off)"]
    ratio = float(z[i]) / out["predicted"]["mean"] if out["predicted"]["mean"] > 0.0 else math.nan
    if getattr(log, "altitude_unit", "") is None and FEET_RATIO_BAND[0] <= ratio <= FEET_RATIO_BAND[1]:
        out["notes"].append(
            f"the log's apogee, {z[i]:,.0f} m, is {ratio:.2f} times the predicted mean: its altitude "
            "header names no unit and was read as metres; if the altimeter logs feet, say so in the "
            "header (e.g. 'Altitude (ft)' or 'altitude_ft')")
    return out
