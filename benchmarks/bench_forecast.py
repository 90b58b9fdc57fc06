"""Cost of a forecast-driven flight against a constant-wind one, per integration step.

``configs/example.yaml`` flown as configured (a power-law wind, US 1976 adapted to the site)
and with ``atmosphere.model: forecast`` on an Open-Meteo ensemble file written here in the real
structure (US 1976 pressure levels, 5 members of different winds, ``member: all``: each flight
its own profile and wind table); the same seed and dispersions. Each case flies one chunk through
``srtfs.montecarlo.chunk.fly_chunk`` in a fresh process after a warm-up; the kernel's step
counts come from ``srtfs.core.engine.fly`` on the same inputs. Issue #12's target: a
forecast-driven flight costs < 1.3× a constant-wind one per step. Writes
``benchmarks/results/forecast.json``.

    .venv/bin/python benchmarks/bench_forecast.py [--flights 300]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

import yaml

from common import below, write_result  # benchmarks/common.py (this folder is on sys.path)
from fresh import in_fresh_process
from kernelrun import fly_paths

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
CONFIG = REPO / "configs" / "example.yaml"
TARGET_RATIO = 1.3
SEED = 2017


def _forecast_file(path: Path, elevation_m: float, latitude_deg: float, longitude_deg: float) -> None:
    sys.path.insert(0, str(REPO / "tests"))
    import weatherkit as wk  # the tests' writer of Open-Meteo responses in their real structure

    data = wk.open_meteo(wk.hours(), members=range(5), member_speed=lambda m: 3.0 + 2.0 * m,
                         direction_deg=270.0, surface_elevation=elevation_m)
    data["latitude"], data["longitude"] = latitude_deg, longitude_deg  # (downloaded for the site)
    wk.write_json(path, data)


def _fly(path: str, flights: int) -> dict:
    return fly_paths(path, flights, SEED)


def main(flights: int = 300) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        data = yaml.safe_load(CONFIG.read_text())
        base = CONFIG.parent
        for section in ("motor",):
            data[section]["thrust_curve"] = str(base / data[section]["thrust_curve"])
        aero = data["rocket"]["aerodynamics"]
        for key, value in list(aero.items()):
            if isinstance(value, str) and value.endswith((".csv", ".CSV")):
                aero[key] = str(base / value)
        constant = tmp / "constant.yaml"
        constant.write_text(yaml.safe_dump(data))
        site = data["site"]
        _forecast_file(tmp / "ens.json", *(float(str(site[k]).split()[0]) for k in ("elevation", "latitude",
                                                                                     "longitude")))
        data["atmosphere"] = {"model": "forecast", "file": str(tmp / "ens.json"),
                              "time": "2026-06-20T02:00Z", "member": "all"}
        forecast = tmp / "forecast.yaml"
        forecast.write_text(yaml.safe_dump(data))
        rows = {name: in_fresh_process(_fly, str(path), flights)
                for name, path in (("constant_wind", constant), ("forecast", forecast))}
    ratio = rows["forecast"]["us_per_step"] / rows["constant_wind"]["us_per_step"]
    out = {"benchmark": "forecast", "flights": flights, "load_average": os.getloadavg(),
           "results": [{"case": k, "flights": flights, **v} for k, v in rows.items()],
           "per_step_ratio": ratio,
           "targets": {"forecast_cost_per_step": below("forecast-driven cost per step < 1.3x constant wind",
                                                       ratio, TARGET_RATIO, "x")}}
    return write_result("forecast", out)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=300)
    print(json.dumps(main(ap.parse_args().flights), indent=2))
