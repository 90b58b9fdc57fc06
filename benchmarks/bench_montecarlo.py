"""Monte Carlo runs end to end: whole ``srtfs`` processes for issue #9's targets, and
``srtfs.run`` in a process for the engine-plus-store throughput.

Whole processes (warm cache; wall time from start to exit, peak RSS of the process itself):

* ``srtfs run configs/example.yaml --flights 100 --workers 1`` (dispersions, per-step noise,
  gusts), median of ``--repeats``: target < 2.5 s;
* ``srtfs sweep configs/example.yaml --vary wind.speed=2:8:2 --vary wind.direction=0:288:72
  --flights 50 --workers 2`` (4 x 5 = 20 points x 50 flights, a store per point): target < 20 s;
* ``srtfs optimize configs/example.yaml --target 33.0,-106.95 --flights 100 --workers 2``
  (the default grid and refinement, 100 flights per batch): target < 30 s;
* with ``--full``: ``srtfs run`` of 100,000 flights of the example on 2 workers, default
  store (1,000 kept trajectories): targets < 3 min and peak RSS < 1.5 GB.

In a fresh process (imports and the engine's load not timed): ``srtfs.run`` of the example
(default store) for 1,000 and 10,000 flights on 1 and 2 worker threads, default chunking:
flights/s, peak RSS; the earlier target 10,000 flights < 60 s on 2 cores.

Local workers are threads of one process (the kernel's parallel loop, numba's pool), so there
is one RSS to report. Writes ``benchmarks/results/montecarlo.json``.

    .venv/bin/python benchmarks/bench_montecarlo.py [--full] [--quick] [--repeats 3]
    .venv/bin/python benchmarks/bench_montecarlo.py --only-100k   # that case alone
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from common import (  # benchmarks/common.py (this folder is on sys.path)
    EXAMPLE,
    REPO,
    SRTFS,
    below,
    config_file,
    load_average,
    machine,
    peak_rss_mb,
    repeat_process,
    write_result,
)
from fresh import in_fresh_process

SEED = 2017
KEEP = 1000  # the default store
LIMITS = {"run_100": 2.5, "sweep": 20.0, "optimize": 30.0, "run_100k": 180.0, "rss_mb": 1536.0,
          "10k_2_workers": 60.0}
SWEEP_VARY = ["--vary", "wind.speed=2:8:2", "--vary", "wind.direction=0:288:72"]  # 4 x 5 points
TARGET_POINT = "33.0,-106.95"  # a recovery point ≈ 2.5 km north-east of the pad


def _run(cfg_path: str, flights: int, workers: int) -> dict:
    """In a fresh process: one ``srtfs.run`` after an untimed one-flight run (the engine's load)."""
    import srtfs
    from srtfs.runner import auto_chunk_size

    cfg = srtfs.load_config(cfg_path)
    with tempfile.TemporaryDirectory() as tmp:
        srtfs.run(cfg, Path(tmp) / "warm.h5", flights=1, seed=SEED, workers=1, overwrite=True)
        t0, c0 = time.perf_counter(), time.process_time()
        srtfs.run(cfg, Path(tmp) / "bench.h5", flights=flights, seed=SEED, workers=workers,
                  overwrite=True)
        seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    chunk = int(cfg.simulation.chunk_size or auto_chunk_size(flights))
    return {"median_s": seconds, "cpu_s": cpu, "peak_rss_mb": peak_rss_mb(), "chunk_size": chunk,
            "load_average_after": load_average()}


def _batch_cost(cfg_path: str, repeats: int = 10) -> dict:
    """In a fresh process: what one ``srtfs.simulate`` batch costs beyond its flights (what a
    sweep point or an optimize candidate pays): ``simulate`` of 1 flight (config copy, chunk,
    temporary HDF5 store written and read back) against ``engine.fly`` of the same flight."""
    import statistics

    import numpy as np

    import srtfs
    from srtfs.core import engine, rng
    from srtfs.flight import build_params, build_settings, build_vehicle
    from srtfs.montecarlo import dispersions
    from srtfs.montecarlo.noise import noise_terms

    cfg = srtfs.load_config(cfg_path)
    srtfs.simulate(cfg, flights=1, seed=SEED, workers=1)
    keys = rng.flight_keys(SEED, np.arange(1))
    args = (build_vehicle(cfg), build_params(cfg, 1, dispersions.sample(cfg, keys)), build_settings(cfg),
            keys, noise_terms(cfg), np.arange(1))
    sim, fly = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        srtfs.simulate(cfg, flights=1, seed=SEED, workers=1)
        sim.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        engine.fly(*args)
        fly.append(time.perf_counter() - t0)
    s, f = statistics.median(sim), statistics.median(fly)
    return {"simulate_1_flight_s": s, "engine_fly_1_flight_s": f, "fixed_cost_per_batch_s": s - f,
            "repeats": repeats}


def _process_cases(cfg: Path, repeats: int, full: bool, quick: bool, tmp: Path) -> dict:
    rel = "configs/example.yaml (keep_trajectories 1000)"
    cases = {}
    print("  srtfs run, 100 flights, 1 worker ...", flush=True)
    got = repeat_process([SRTFS, "run", str(cfg), "--flights", "100", "--workers", "1", "-q",
                          "-o", str(tmp / "run100.h5"), "--overwrite"], repeats, warm=1)
    cases["run_100_flights_1_worker"] = dict(got, flights=100, workers=1)
    if not quick:
        print("  srtfs sweep, 20 points x 50 flights ...", flush=True)
        got = repeat_process([SRTFS, "sweep", str(cfg), *SWEEP_VARY, "--flights", "50", "--workers",
                              "2", "-o", str(tmp / "sweep.h5"), "--overwrite", "--json"], repeats)
        points = json.loads(got["stdout_last"] or "{}")
        cases["sweep_20x50"] = dict(got, flights=1000, workers=2,
                                    points=len(points.get("points", [])) or None)
        print("  srtfs optimize, 100 flights per batch ...", flush=True)
        got = repeat_process([SRTFS, "optimize", str(cfg), "--target", TARGET_POINT, "--flights", "100",
                              "--workers", "2", "--json"], repeats)
        try:
            evaluated = json.loads(got["stdout_last"]).get("evaluated")
        except ValueError:
            evaluated = None
        batches = len(evaluated) if isinstance(evaluated, list) else evaluated
        cases["optimize_100_per_batch"] = dict(got, workers=2, batches=batches,
                                               flights=100 * batches if batches else None)
    if full:
        print("  srtfs run, 100,000 flights, 2 workers (long) ...", flush=True)
        got = repeat_process([SRTFS, "run", str(cfg), "--flights", "100000", "--workers", "2", "-q",
                              "-o", str(tmp / "run100k.h5"), "--overwrite"], 1)
        cases["run_100k_flights_2_workers"] = dict(got, flights=100_000, workers=2)
    for case in cases.values():
        case["command"] = case["command"].replace(str(cfg.relative_to(REPO)), rel)
        case.pop("stdout_last", None)
        if case.get("flights"):
            case["flights_per_s"] = case["flights"] / case["median_s"]
    return cases


def main_100k() -> dict:
    """Only the 100,000-flight case (``--only-100k``): ``results/montecarlo_100k.json``."""
    out = {"benchmark": "montecarlo_100k", "config": "configs/example.yaml", "seed": SEED,
           "keep_trajectories": KEEP, "machine": machine(),
           "command": ".venv/bin/python benchmarks/bench_montecarlo.py --only-100k"}
    with config_file(EXAMPLE, {"simulation.keep_trajectories": KEEP}) as cfg, \
            tempfile.TemporaryDirectory(prefix="srtfs-bench-") as tmp:
        print("  srtfs run, 100,000 flights, 2 workers (long) ...", flush=True)
        got = repeat_process([SRTFS, "run", str(cfg), "--flights", "100000", "--workers", "2", "-q",
                              "-o", str(Path(tmp) / "run100k.h5"), "--overwrite"], 1)
    got.pop("stdout_last", None)
    got["command"] = got["command"].replace(str(cfg.relative_to(REPO)),
                                            "configs/example.yaml (keep_trajectories 1000)")
    got.update(flights=100_000, workers=2, flights_per_s=100_000 / got["median_s"])
    print(f"  100,000 flights: {got['median_s']:.1f} s, peak RSS {got['peak_rss_mb']:.0f} MB", flush=True)
    out["results"] = [dict(got, case="srtfs run 100,000 flights (process)")]
    out["targets"] = {
        "100k_flights_2_workers_under_3min": below("100,000 flights on 2 workers < 3 min", got["median_s"],
                                                   LIMITS["run_100k"]),
        "100k_flights_peak_rss_under_1.5GB": below("100,000 flights: peak RSS < 1.5 GB",
                                                   got["peak_rss_mb"], LIMITS["rss_mb"], "MB")}
    return write_result("montecarlo_100k", out)


def main(full: bool = False, quick: bool = False, repeats: int = 3) -> dict:
    out = {"benchmark": "montecarlo", "config": "configs/example.yaml", "seed": SEED,
           "keep_trajectories": KEEP, "machine": machine(),
           "command": ".venv/bin/python benchmarks/bench_montecarlo.py" + (" --full" if full else "")
           + (" --quick" if quick else "") + (f" --repeats {repeats}" if repeats != 3 else "")}
    with config_file(EXAMPLE, {"simulation.keep_trajectories": KEEP}) as cfg, \
            tempfile.TemporaryDirectory(prefix="srtfs-bench-") as tmp:
        out["processes"] = _process_cases(cfg, 1 if quick else repeats, full, quick, Path(tmp))
        rows = []
        for flights in (1_000,) if quick else (1_000, 10_000):
            for workers in (1, 2):
                row = in_fresh_process(_run, str(cfg), flights, workers)
                row.update(flights=flights, workers=workers, flights_per_s=flights / row["median_s"],
                           case="srtfs.run in process")
                rows.append(row)
                print(f"  srtfs.run {flights:>6} flights, {workers} worker(s): {row['median_s']:7.2f} s  "
                      f"{row['flights_per_s']:7.1f} flights/s  peak RSS {row['peak_rss_mb']:5.0f} MB  "
                      f"(chunks of {row['chunk_size']})", flush=True)
        out["batch_cost"] = bc = in_fresh_process(_batch_cost, str(cfg))
        print(f"  one srtfs.simulate batch costs {1000 * bc['fixed_cost_per_batch_s']:.0f} ms beyond its "
              f"flights (1 flight: simulate {1000 * bc['simulate_1_flight_s']:.0f} ms, engine.fly "
              f"{1000 * bc['engine_fly_1_flight_s']:.0f} ms)", flush=True)
    p = out["processes"]
    for name, case in p.items():
        print(f"  {name}: median {case['median_s']:.2f} s, peak RSS {case['peak_rss_mb']:.0f} MB", flush=True)
        rows.append({"case": name, **{k: case[k] for k in ("median_s", "peak_rss_mb", "workers") if k in case},
                     **({"flights": case["flights"], "flights_per_s": case["flights_per_s"]}
                        if case.get("flights") else {})})
    out["results"] = rows
    targets = {"run_100_flights_1_worker_under_2.5s": below(
        "100 flights (dispersions, noise), one worker, whole process < 2.5 s",
        p["run_100_flights_1_worker"]["median_s"], LIMITS["run_100"])}
    if "sweep_20x50" in p:
        targets["sweep_20x50_under_20s"] = below("srtfs sweep 20 points x 50 flights < 20 s",
                                                 p["sweep_20x50"]["median_s"], LIMITS["sweep"])
        targets["optimize_100_per_batch_under_30s"] = below(
            "srtfs optimize, 100 flights per batch < 30 s", p["optimize_100_per_batch"]["median_s"],
            LIMITS["optimize"])
    if "run_100k_flights_2_workers" in p:
        big = p["run_100k_flights_2_workers"]
        targets["100k_flights_2_workers_under_3min"] = below(
            "100,000 flights on 2 workers < 3 min", big["median_s"], LIMITS["run_100k"])
        targets["100k_flights_peak_rss_under_1.5GB"] = below(
            "100,000 flights: peak RSS < 1.5 GB", big["peak_rss_mb"], LIMITS["rss_mb"], "MB")
    ten = [r for r in rows if r.get("flights") == 10_000 and r.get("workers") == 2 and "chunk_size" in r]
    if ten:
        targets["10k_flights_2_workers_under_60s"] = below(
            "srtfs.run 10,000 flights on 2 workers < 60 s (earlier target)", ten[0]["median_s"],
            LIMITS["10k_2_workers"])
    out["targets"] = targets
    return write_result("montecarlo", out)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="also 100,000 flights on 2 workers (long)")
    parser.add_argument("--quick", action="store_true", help="the 100-flight process and 1,000 flights only")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each whole-process case")
    parser.add_argument("--only-100k", action="store_true", help="only the 100,000-flight case")
    args = parser.parse_args()
    if args.only_100k:
        main_100k()
    else:
        main(args.full, args.quick, args.repeats)
