"""Reading forecast files: a ~1 MB Open-Meteo ensemble JSON and a ~10 MB ERA5-style netCDF.

Writes both files (in a temporary folder) in their real structure, then times
``srtfs.formats.read_forecast`` on each, in a fresh process (a cold interpreter: imports of
xarray and h5netcdf included), plus one ``profile()``. Target: each read under 1 s (the
first read of a process also pays the imports; both are reported).
Writes ``benchmarks/results/weather.json``.

    .venv/bin/python benchmarks/bench_weather.py
"""

from __future__ import annotations

import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fresh import in_fresh_process  # benchmarks/fresh.py (this folder is on sys.path)

HERE = Path(__file__).resolve().parent
RESULT = HERE / "results" / "weather.json"
sys.path.insert(0, str(HERE.parent / "tests"))
TARGET_S = 1.0
SITE = (33.0, -107.0)  # latitude, longitude the forecasts are read at


def _write_json(path: Path) -> int:
    import weatherkit as wk

    data = wk.open_meteo(wk.hours(n=168), members=range(12), member_speed=lambda m: 3.0 + m,
                         rh=0.4, surface_elevation=1400.0)
    data["latitude"], data["longitude"] = SITE  # (downloaded for the site it is read at)
    rand = np.random.default_rng(1)
    for name, values in data["hourly"].items():  # realistic digits, not repeated constants
        if name != "time":
            data["hourly"][name] = [round(v * (1 + 0.01 * rand.standard_normal()), 2) for v in values]
    wk.write_json(path, data)
    return path.stat().st_size


def _write_netcdf(path: Path) -> int:
    import weatherkit as wk

    times = np.datetime64("2026-06-20T00:00", "m") + np.arange(34) * np.timedelta64(60, "m")
    lats = list(np.linspace(36.0, 30.0, 25))  # descending, as ERA5 stores them
    lons = list(np.linspace(-110.0, -104.0, 25))
    wk.write_era5(path, times, lats=lats, lons=lons)
    return path.stat().st_size


def _read(path: str, lat: float, lon: float) -> dict:
    """In a child process: the first read's wall time (imports of srtfs, and of xarray for a
    netCDF, included), a second read's, and one profile's."""
    t0 = time.perf_counter()
    from srtfs.formats import read_forecast

    fc = read_forecast(path, lat, lon)
    t1 = time.perf_counter()
    fc = read_forecast(path, lat, lon)
    t2 = time.perf_counter()
    fc.profile(fc.times[len(fc.times) // 2], int(fc.members[-1]))
    t3 = time.perf_counter()
    return {"first_read_s": t1 - t0, "read_s": t2 - t1, "profile_s": t3 - t2,
            "shape": list(fc.height_m.shape)}


def main() -> dict:
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        cases = [("open_meteo_ensemble_json", Path(folder) / "ensemble.json", _write_json)]
        try:
            import h5netcdf  # noqa: F401
            import xarray  # noqa: F401

            cases.append(("era5_netcdf", Path(folder) / "era5.nc", _write_netcdf))
        except ImportError:
            pass
        for name, path, write in cases:
            size = write(path)
            got = in_fresh_process(_read, str(path), *SITE)
            rows.append({"case": name, "bytes": size, **got})
    out = {
        "python": platform.python_version(), "machine": platform.machine(), "results": rows,
        "targets": {
            f"{r['case']} read < {TARGET_S:g} s": {
                "met": r["read_s"] < TARGET_S,
                "margin": f"{r['read_s']:.3f} s for {r['bytes'] / 1e6:.1f} MB "
                          f"({r['first_read_s']:.3f} s with a cold interpreter's imports)",
            } for r in rows
        },
    }
    RESULT.parent.mkdir(exist_ok=True)
    RESULT.write_text(json.dumps(out, indent=2), encoding="utf-8")
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
