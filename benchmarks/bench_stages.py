"""Cost of a two-stage Monte Carlo against a one-stage one, per integration step.

``configs/two_stage.yaml`` flies two kernel paths per flight (the sustainer's, and the booster's,
which re-flies the shared stack up to the separation, docs/stages.md); ``configs/example.yaml``
one. Each is flown as one chunk by ``srtfs.montecarlo.chunk``'s path builder and
``srtfs.core.engine.fly`` in a fresh process (``fresh.py``) after a warm-up flight (the compiled
kernel loaded, not timed), counting the kernel's own steps (``FlownBatch.steps``). Issue #11's
target: a two-stage Monte Carlo costs at most 2.5× a one-stage one of the same steps, i.e. the
CPU time per step of the two-stage batch at most 2.5× the one-stage batch's. Also times
``srtfs safety`` on a 10,000-flight two-stage store (target < 2 s) with ``--full``. Writes
``benchmarks/results/stages.json``.

    .venv/bin/python benchmarks/bench_stages.py [--flights 500] [--full]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import below, write_result  # benchmarks/common.py (this folder is on sys.path)
from fresh import in_fresh_process
from kernelrun import fly_paths

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
CONFIGS = {"one_stage": REPO / "configs" / "example.yaml", "two_stage": REPO / "configs" / "two_stage.yaml"}
TARGET_RATIO = 2.5
SEED = 2026


def _fly(path: str, flights: int) -> dict:
    return fly_paths(path, flights, SEED)


def _safety_seconds(flights: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "two.h5"
        cli = [str(Path(sys.executable).parent / "srtfs")]
        subprocess.run([*cli, "run", str(CONFIGS["two_stage"]), "-o", str(store), "--flights", str(flights),
                        "--quiet"], check=True)
        t0 = time.perf_counter()
        subprocess.run([*cli, "safety", str(store), "--json"], check=True, capture_output=True)
        return time.perf_counter() - t0


def main(flights: int = 500, full: bool = False) -> dict:
    rows = {}
    for name, path in CONFIGS.items():
        got = in_fresh_process(_fly, str(path), flights)
        got["flights_per_s"] = flights / got["cpu_s"]
        rows[name] = got
    ratio = rows["two_stage"]["us_per_step"] / rows["one_stage"]["us_per_step"]
    out = {
        "benchmark": "stages", "flights": flights, "load_average": os.getloadavg(), "results": [
            {"case": k, "flights": flights, **v} for k, v in rows.items()],
        "per_step_ratio": ratio,
        "targets": {"two_stage_cost_per_step": below("two-stage cost per step <= 2.5x one-stage", ratio,
                                                     TARGET_RATIO, "x", inclusive=True)},
    }
    if full:
        out["targets"]["safety_10000_under_2s"] = below("srtfs safety on 10,000 flights < 2 s",
                                                        _safety_seconds(10000), 2.0)
    return write_result("stages", out)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=500)
    ap.add_argument("--full", action="store_true")
    args = ap.parse_args()
    print(json.dumps(main(args.flights, args.full), indent=2))
