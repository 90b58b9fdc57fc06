"""What a sounding or forecast file says at a time: the profile, and the ensemble's spread.

``weather_report`` returns plain data (what ``srtfs weather --json`` prints): the levels up to
the file's top (no US 1976 extension), and for an ensemble every member's wind on the control
member's heights with the spread across members at each height.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from srtfs.formats import Sounding, read_forecast, read_sounding
from srtfs.formats.forecast import format_time, is_forecast_file, utc_time


def _components(s: Sounding):
    rad = np.radians(s.wind_direction_deg)
    return -s.wind_speed_mps * np.sin(rad), -s.wind_speed_mps * np.cos(rad)


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


CALM_MPS = 1e-6  # a wind this slow has no direction


def _levels(s: Sounding) -> list[dict]:
    return [
        {"height_msl_m": _num(h), "pressure_pa": _num(p), "temperature_k": _num(t),
         "dewpoint_k": _num(d), "speed_mps": _num(u), "direction_deg": _num(a) if u > CALM_MPS else None}
        for h, p, t, d, u, a in zip(s.height_m, s.pressure_pa, s.temperature_k, s.dewpoint_k,
                                    s.wind_speed_mps, s.wind_direction_deg, strict=True)
    ]


def _spread(profiles: list[Sounding], heights: np.ndarray) -> dict:
    """Per height: speed mean/std/min/max over members; direction of the mean wind and the
    members' circular spread about it (deg)."""
    east, north = [], []
    for s in profiles:
        e, n = _components(s)
        east.append(np.interp(heights, s.height_m, e))
        north.append(np.interp(heights, s.height_m, n))
    east, north = np.array(east), np.array(north)
    speed = np.hypot(east, north)
    me, mn = east.mean(axis=0), north.mean(axis=0)
    # a calm wind has no direction: null, and out of the spread (it had read as "from 0")
    mean_dir = np.where(np.hypot(me, mn) > CALM_MPS, np.degrees(np.arctan2(-me, -mn)) % 360.0, np.nan)
    dirs = np.where(speed > CALM_MPS, np.degrees(np.arctan2(-east, -north)) % 360.0, np.nan)
    dev = (dirs - mean_dir + 180.0) % 360.0 - 180.0
    ddof = 1 if len(profiles) > 1 else 0
    counted = np.isfinite(dev).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        dir_std = np.where(counted > ddof, np.sqrt(np.nansum(dev**2, axis=0) / np.maximum(1, counted - ddof)),
                           np.nan)
    return {
        "height_msl_m": heights.tolist(),
        "speed_mean_mps": speed.mean(axis=0).tolist(),
        "speed_std_mps": speed.std(axis=0, ddof=ddof).tolist(),
        "speed_min_mps": speed.min(axis=0).tolist(),
        "speed_max_mps": speed.max(axis=0).tolist(),
        "direction_of_mean_deg": mean_dir.tolist(),
        "direction_std_deg": dir_std.tolist(),
        "members": {
            "speed_mps": speed.tolist(),
            "direction_deg": dirs.tolist(),
            "east_mps": east.tolist(),
            "north_mps": north.tolist(),
        },
    }


def weather_report(path: str | Path, time=None, member: int = 0,
                   latitude_deg: float | None = None, longitude_deg: float | None = None) -> dict:
    """The profile a sounding or forecast file gives (at ``time`` for a forecast: default its
    first hour), with the ensemble spread when the file has members."""
    path = Path(path)
    if not is_forecast_file(path):
        s = read_sounding(path)
        return {"source": str(path), "kind": "sounding", "time": None, "times": None,
                "members": 1, "member": None, "levels": _levels(s), "spread": None,
                "ground_msl_m": _num(s.height_m[0])}
    fc = read_forecast(path, latitude_deg, longitude_deg)
    when = fc.times[0] if time is None else utc_time(time)
    profile = fc.profile(when, member, extend=False)
    out = {
        "source": str(path), "kind": "ensemble" if fc.members.size > 1 else "forecast",
        "time": format_time(when), "times": [format_time(fc.times[0]), format_time(fc.times[-1])],
        "members": int(fc.members.size), "member": int(member), "levels": _levels(profile),
        "spread": None,
        "ground_msl_m": _num(fc.surface.elevation_m) if fc.surface is not None else None,
        "latitude_deg": _num(fc.latitude_deg), "longitude_deg": _num(fc.longitude_deg),
    }
    if fc.members.size > 1:
        profiles = [fc.profile(when, int(m), extend=False) for m in fc.members]
        out["spread"] = _spread(profiles, np.asarray(profile.height_m, float))
    return out
