"""Cost of the 3-D attitude ascent (``simulation.model: 5dof``) against the planar one.

The same chunk of ``configs/example.yaml`` (its dispersions, per-step noise and gusts; same seed,
so the same draws) is flown by ``srtfs.montecarlo.chunk.fly_chunk`` with each model, each in a
fresh process (``fresh.py``) after a one-flight warm-up (the compiled kernel is loaded from its
cache, not timed); median of the repeats. Reports CPU seconds per flight and per integration
step, and the ratio 5dof / planar (issue #10's target: at most 1.5×). The step count is
estimated from each flight's events: apogee time / ``dt`` for the ascent plus (landing −
apogee time) / ``descent_dt`` (events add a few steps, the same in both models). Only the ascent
differs between the models; the descent is the same point mass, so the per-flight ratio is
diluted by it and the ascent-only ratio is given too, as (ratio per step − descent share) /
ascent share, an estimate. Writes ``benchmarks/results/models.json``.

    .venv/bin/python benchmarks/bench_models.py [--flights 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

from fresh import in_fresh_process  # benchmarks/fresh.py (this folder is on sys.path)

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
CONFIG = REPO / "configs" / "example.yaml"
RESULT = HERE / "results" / "models.json"
MODELS = ("5dof", "planar")
SEED = 2017
TARGET_RATIO = 1.5


def _fly(model: str, flights: int, repeats: int) -> dict:
    """In a child process: fly the chunk with ``model``; CPU and wall seconds, step counts."""
    import numpy as np

    from srtfs.config import load_config, with_values
    from srtfs.montecarlo.chunk import ChunkTask, fly_chunk

    cfg = with_values(load_config(CONFIG), {"simulation.model": model})
    fly_chunk(ChunkTask(cfg, SEED, 0, 0, 1, 0))  # warm-up: loads the compiled kernel
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        result = fly_chunk(ChunkTask(cfg, SEED, 0, 0, flights, 0))
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    sim = cfg.simulation
    apogee_t = np.asarray(result.events["apogee_time_s"], float)
    landing_t = np.asarray(result.events["landing_time_s"], float)
    ascent = np.nansum(apogee_t) / float(sim.dt)  # fixed-step rkf45 (the example's)
    descent = np.nansum(landing_t - apogee_t) / float(sim.descent_dt)
    return {"wall_s": wall, "cpu_s": cpu, "failed": int((result.status > 0).sum()),
            "ascent_steps": float(ascent), "descent_steps": float(descent),
            "apogee_mean_m": float(np.nanmean(result.events["apogee_agl_m"]))}


def main(flights: int = 1000, repeats: int = 3) -> dict:
    rows = {}
    for model in MODELS:
        got = in_fresh_process(_fly, model, flights, repeats)
        cpu = statistics.median(got["cpu_s"])
        steps = got["ascent_steps"] + got["descent_steps"]
        rows[model] = {**got, "flights": flights, "median_cpu_s": cpu,
                       "median_s": statistics.median(got["wall_s"]),
                       "flights_per_s": flights / statistics.median(got["wall_s"]),
                       "cpu_ms_per_flight": 1000.0 * cpu / flights,
                       "cpu_us_per_step": 1e6 * cpu / steps}
        print(f"  {model:>6}: {rows[model]['cpu_ms_per_flight']:7.3f} ms CPU/flight, "
              f"{rows[model]['cpu_us_per_step']:6.3f} µs/step (≈ {steps / flights:.0f} steps/flight)",
              flush=True)
    a, p = rows["5dof"], rows["planar"]
    per_flight = a["cpu_ms_per_flight"] / p["cpu_ms_per_flight"]
    per_step = a["cpu_us_per_step"] / p["cpu_us_per_step"]
    ascent_share = p["ascent_steps"] / (p["ascent_steps"] + p["descent_steps"])
    ascent_only = (per_step - (1.0 - ascent_share)) / ascent_share
    out = {
        "benchmark": "models", "config": str(CONFIG.relative_to(REPO)), "seed": SEED,
        "command": f".venv/bin/python benchmarks/bench_models.py --flights {flights} "
                   f"--repeats {repeats}",
        "machine": {"python": sys.version.split()[0], "platform": platform.platform(),
                    "cpus": os.cpu_count()},
        "note": "one chunk per model in a fresh process, one core, after a warm-up flight; "
                "median CPU time of the repeats",
        "results": [{"model": m, **r} for m, r in rows.items()],
        "ratio_5dof_over_planar": {"cpu_per_flight": per_flight, "cpu_per_step": per_step,
                                   "ascent_step_share_planar": ascent_share,
                                   "ascent_only_estimate": ascent_only},
        "targets": {f"5dof/planar CPU per step <= {TARGET_RATIO}x": {
            "met": per_step <= TARGET_RATIO,
            "margin": f"{per_step:.2f}x per step, {per_flight:.2f}x per flight, "
                      f"≈ {ascent_only:.2f}x on the ascent alone"}},
    }
    print(f"  ratio 5dof/planar: {per_flight:.2f}x per flight, {per_step:.2f}x per step, "
          f"≈ {ascent_only:.2f}x ascent only", flush=True)
    RESULT.parent.mkdir(parents=True, exist_ok=True)
    RESULT.write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    main(args.flights, args.repeats)
