"""Forecast files in their real structure, written by the tests: Open-Meteo forecast and
ensemble responses (JSON) and an ERA5 pressure-level netCDF (xarray, ERA5's names)."""

from __future__ import annotations

import json

import numpy as np

from srtfs.core import atmosphere

LEVELS_HPA = (1000, 925, 850, 700, 600, 500, 400, 300, 250, 200, 150, 100)
KMH_PER_MPS = 3.6


def us76_level(p_hpa: float) -> tuple[float, float]:
    """(geopotential height m', temperature K) of a pressure level in US 1976 (by bisection)."""
    lo, hi = -4000.0, 40000.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if atmosphere.standard_atmosphere(mid)[1] > p_hpa * 100.0:
            lo = mid
        else:
            hi = mid
    z = 0.5 * (lo + hi)
    return float(atmosphere.geopotential_height_m(z)), float(atmosphere.standard_atmosphere(z)[0])


def open_meteo(times, speed_mps=6.0, direction_deg=90.0, members=(0,), temp_offset_k=0.0,
               rh=None, speed_unit="km/h", temp_unit="°C", surface_elevation=None,
               member_speed=None, drop=()):
    """An Open-Meteo response dict: US76 levels, a constant wind (per member if given)."""
    n = len(times)
    hourly = {"time": list(times)}
    units = {"time": "iso8601"}
    to_speed = {"km/h": KMH_PER_MPS, "m/s": 1.0, "kn": 3600 / 1852, "mp/h": 1 / 0.44704}[speed_unit]

    def temp(k):
        return k - 273.15 if temp_unit == "°C" else (k - 273.15) * 9 / 5 + 32

    for m in members:
        suffix = f"_member{m:02d}" if m else ""
        speed = member_speed(m) if member_speed else speed_mps
        for p in LEVELS_HPA:
            h, t = us76_level(p)
            values = {
                f"temperature_{p}hPa": (temp(t + temp_offset_k), temp_unit),
                f"wind_speed_{p}hPa": (speed * to_speed, speed_unit),
                f"wind_direction_{p}hPa": (direction_deg, "°"),
                f"geopotential_height_{p}hPa": (h, "m"),
            }
            if rh is not None:
                values[f"relative_humidity_{p}hPa"] = (rh * 100.0, "%")
            for name, (value, unit) in values.items():
                if name + suffix in drop:
                    continue
                hourly[name + suffix] = [round(float(value), 6)] * n
                units[name + suffix] = unit
        if surface_elevation is not None:
            t, p, _, _ = atmosphere.standard_atmosphere(surface_elevation)
            for name, value, unit in (("temperature_2m", temp(t + temp_offset_k), temp_unit),
                                      ("surface_pressure", p / 100.0, "hPa"),
                                      ("wind_speed_10m", speed * to_speed, speed_unit),
                                      ("wind_direction_10m", direction_deg, "°")):
                hourly[name + suffix] = [float(value)] * n
                units[name + suffix] = unit
    out = {"latitude": 40.0, "longitude": -105.0, "generationtime_ms": 1.2,
           "utc_offset_seconds": 0, "timezone": "GMT", "timezone_abbreviation": "GMT",
           "elevation": surface_elevation if surface_elevation is not None else 1500.0,
           "hourly_units": units, "hourly": hourly}
    return out


def hours(start="2026-06-20T00:00", n=6):
    t0 = np.datetime64(start, "m")
    return [str(t0 + np.timedelta64(60 * i, "m")) for i in range(n)]


def write_json(path, data):
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def write_era5(path, times, lats=(41.0, 40.5, 40.0, 39.5), lons=(-106.0, -105.5, -105.0, -104.5),
               u_mps=5.0, v_mps=-2.0, members=None, drop=()):
    """An ERA5-style netCDF: valid_time, pressure_level (hPa), latitude (descending), longitude;
    u, v, t (K), z (geopotential, m^2/s^2), r (%). The wind grows eastward across the grid."""
    import xarray as xr

    levels = np.array(LEVELS_HPA, float)
    h = np.array([us76_level(p)[0] for p in levels])
    t = np.array([us76_level(p)[1] for p in levels])
    nt, nl, ny, nx = len(times), levels.size, len(lats), len(lons)
    shape = (nt, nl, ny, nx)
    dims = ("valid_time", "pressure_level", "latitude", "longitude")
    lon_arr = np.asarray(lons, float)
    u = u_mps + (lon_arr - lon_arr[0])[None, None, None, :] * np.ones(shape)
    data = {
        "u": (dims, u), "v": (dims, np.full(shape, v_mps)),
        "t": (dims, np.broadcast_to(t[None, :, None, None], shape).copy()),
        "z": (dims, np.broadcast_to((h * 9.80665)[None, :, None, None], shape).copy()),
        "r": (dims, np.full(shape, 50.0)),
    }
    coords = {"valid_time": np.array(times, dtype="datetime64[ns]"), "pressure_level": levels,
              "latitude": np.asarray(lats, float), "longitude": lon_arr}
    if members:
        dims_m = ("number", *dims)
        data = {k: (dims_m, np.stack([v[1] + (0.5 * m if k == "u" else 0.0)
                                      for m in range(members)])) for k, v in data.items()}
        coords["number"] = np.arange(members)
    ds = xr.Dataset({k: v for k, v in data.items() if k not in drop}, coords=coords)
    ds["pressure_level"].attrs["units"] = "hPa"
    ds.to_netcdf(path, engine="h5netcdf")
    return path
