"""The flight kernel alone: CPU time per flight and per flight-step, on one thread.

``srtfs.core.engine.fly`` (pack the batch, run the compiled kernel over it, merge its blocks)
on arrays prepared beforehand exactly as ``srtfs.montecarlo.chunk.fly_chunk`` prepares them;
nothing of the config, the sampling of dispersions or the store is timed. Cases:

* ``calisto``: RocketPy's Calisto (``benchmarks/configs/calisto.yaml``), nominal, calm (the
  issue #9 target: < 5 ms of kernel per flight);
* ``calisto_mc``: Calisto with ``configs/example.yaml``'s dispersions and per-step noise and a
  5 m/s west wind (the batch of ``bench_rocketpy.py``);
* ``example``: ``configs/example.yaml`` (dispersions, per-step noise, gusts).

N = 1, 100, 1000 flights (10,000 of the example too, once, unless ``--quick``), median of 3 repeats,
one thread (``set_threads(1)``), plus N = 1000 on 2 threads. Each config runs in a fresh
process whose cache is warm (the first flight, loading the compiled kernel, is timed apart).

Flight-steps are the sum over flights of each flight's steps, estimated from its events
(``common.estimated_steps``: ⌈t_open/dt⌉ + ⌈(t_land − t_open)/descent_dt⌉); the estimate is
checked against an exact count of the kernel's steps and right-hand sides on a few flights
flown as plain Python (``NUMBA_DISABLE_JIT=1``, the kernel's ``solution`` and ``_rhs``
wrapped to count), unless ``--quick``. Where the time of a step goes: ``kernel_parts.py``.
Writes ``benchmarks/results/engine.json``.

    .venv/bin/python benchmarks/bench_engine.py [--quick]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import time

from common import (  # benchmarks/common.py (this folder is on sys.path)
    CALISTO,
    EXAMPLE,
    at_least,
    below,
    config_file,
    estimated_steps,
    machine,
    peak_rss_mb,
    step_split,
    write_result,
)
from fresh import in_fresh_process

SEED = 2017
KERNEL_MS_TARGET = 5.0  # kernel alone per Calisto flight
STEPS_TARGET = 3.0e6  # flight-steps/s per core (≈ 200x RocketPy's per-flight time)
WIND_5_WEST = {"speed": "5 m/s", "direction": "270 deg", "profile": "constant"}


def _prepare(cfg_path: str, n: int):
    """The engine's inputs for flights 0..n-1, as ``fly_chunk`` builds them."""
    import numpy as np

    import srtfs
    from srtfs.core import rng
    from srtfs.flight import build_params, build_settings, build_vehicle, check_dispersible
    from srtfs.montecarlo import dispersions
    from srtfs.montecarlo.noise import noise_terms

    cfg = srtfs.load_config(cfg_path)
    check_dispersible(cfg, cfg.uncertainty.dispersions)
    flights = np.arange(n, dtype=np.int64)
    keys = rng.flight_keys(SEED, flights)
    values = dispersions.sample(cfg, keys)
    params = build_params(cfg, n, values, None)
    kept = np.flatnonzero(flights < int(cfg.simulation.keep_trajectories))
    return cfg, (build_vehicle(cfg, None), params, build_settings(cfg), keys, noise_terms(cfg), kept)


def _kernel(cfg_path: str, sizes: list[int], repeats: int, parts: bool) -> dict:
    """In a fresh process: time ``engine.fly`` at each N (1 thread), N = 1000 on 2 threads."""
    t0 = time.perf_counter()
    from srtfs.core import _jit, engine

    import_s = time.perf_counter() - t0
    cfg, args = _prepare(cfg_path, 1)
    t0 = time.perf_counter()
    engine.fly(*args)  # loads the compiled kernel from the cache (or compiles it)
    first_s = time.perf_counter() - t0
    settings = args[2]
    rows = []
    for threads, n in [(1, n) for n in sizes] + [(2, 1000)]:
        _jit.set_threads(threads)
        _, args = _prepare(cfg_path, n)
        wall, cpu = [], []
        reps = 1 if n >= 10_000 else repeats
        for _ in range(reps):
            w0, c0 = time.perf_counter(), time.process_time()
            flown = engine.fly(*args)
            wall.append(time.perf_counter() - w0)
            cpu.append(time.process_time() - c0)
        body, canopy, skipped = step_split(flown.events, settings.dt_s, settings.descent_dt_s)
        steps = body + canopy
        wall_m, cpu_m = statistics.median(wall), statistics.median(cpu)
        rows.append({"flights": n, "threads": threads, "repeats": reps, "wall_s": wall, "cpu_s": cpu,
                     "median_s": wall_m, "median_cpu_s": cpu_m, "flights_per_s": n / wall_m,
                     "cpu_ms_per_flight": 1000.0 * cpu_m / n, "wall_ms_per_flight": 1000.0 * wall_m / n,
                     "steps": steps, "steps_per_flight": steps / n, "body_steps": body,
                     "canopy_steps": canopy,
                     "cpu_ns_per_step": 1e9 * cpu_m / steps, "flight_steps_per_cpu_s": steps / cpu_m,
                     "flight_steps_per_wall_s": steps / wall_m,
                     "failed": int((flown.status > 0).sum()), "no_landing_time": len(skipped),
                     "peak_rss_mb": peak_rss_mb()})
    out = {"import_s": import_s, "first_flight_s": first_s, "rows": rows,
           "dt_s": settings.dt_s, "descent_dt_s": settings.descent_dt_s, "model": settings.model,
           "keep_trajectories": int(cfg.simulation.keep_trajectories)}
    if parts:
        import kernel_parts

        _, args = _prepare(cfg_path, 1)
        out["parts"] = kernel_parts.measure(*args[:5])
    return out


def _phase_split(rows: list[dict]) -> dict:
    """The kernel's cost of a body step and of a canopy step, from Calisto flown again with
    descent_dt halved (twice the canopy steps, the same body steps): the extra CPU time over
    the extra canopy steps is a canopy step; the rest of the time over the body steps is a
    body step. Both include every per-step cost (5 right-hand sides, noise, events, samples)."""
    with config_file(CALISTO, {"simulation.keep_trajectories": 1000,
                               "simulation.descent_dt": "0.025 s"}) as path:
        half = in_fresh_process(_kernel, str(path), [100], 3, False)["rows"][0]
    base = next(r for r in rows if r["flights"] == 100 and r["threads"] == 1)
    canopy_ns = 1e9 * (half["median_cpu_s"] - base["median_cpu_s"]) / (half["canopy_steps"] - base["canopy_steps"])
    body_ns = (1e9 * base["median_cpu_s"] - canopy_ns * base["canopy_steps"]) / base["body_steps"]
    return {"what": "Calisto N = 100, 1 thread, descent_dt 0.05 s vs 0.025 s", "body_step_ns": body_ns,
            "canopy_step_ns": canopy_ns, "body_steps_per_flight": base["body_steps"] / 100,
            "canopy_steps_per_flight": base["canopy_steps"] / 100,
            "body_share": body_ns * base["body_steps"] / (1e9 * base["median_cpu_s"]),
            "half_descent_dt_row": half}


def _count(cfg_path: str, n: int) -> dict:
    """In a fresh process with NUMBA_DISABLE_JIT=1: the exact steps (calls of ``solution``,
    rejected adaptive steps included) and right-hand sides of n flights, and the estimate."""
    import warnings

    from srtfs.core import _jit, engine, kernel

    warnings.filterwarnings("ignore", category=RuntimeWarning)  # numpy's uint64 overflow: the hash
    assert _jit.DISABLED, "NUMBA_DISABLE_JIT=1 must be set before srtfs is imported"
    calls = {"rhs": 0, "steps": 0}
    rhs, solution = kernel._rhs, kernel.solution

    def counted_rhs(*a):
        calls["rhs"] += 1
        return rhs(*a)

    def counted_solution(*a):
        calls["steps"] += 1
        return solution(*a)

    kernel._rhs, kernel.solution = counted_rhs, counted_solution
    _, args = _prepare(cfg_path, n)
    t0 = time.perf_counter()
    flown = engine.fly(*args)
    seconds = time.perf_counter() - t0
    est, _ = estimated_steps(flown.events, args[2].dt_s, args[2].descent_dt_s)
    return {"flights": n, "counted_steps": calls["steps"], "counted_rhs": calls["rhs"],
            "rhs_per_step": calls["rhs"] / calls["steps"], "estimated_steps": est,
            "estimate_error_pct": 100.0 * (est / calls["steps"] - 1.0), "plain_python_s": seconds}


@contextlib.contextmanager
def _env(**values):
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _cases():
    import yaml

    example = yaml.safe_load(EXAMPLE.read_text())
    mc = {"wind": WIND_5_WEST, "uncertainty": example["uncertainty"]}
    return {
        "calisto": (CALISTO, {}, {"simulation.keep_trajectories": 1000}),
        "calisto_mc": (CALISTO, mc, {"simulation.keep_trajectories": 1000}),
        "example": (EXAMPLE, {}, {"simulation.keep_trajectories": 1000}),
    }


def main(quick: bool = False) -> dict:
    out = {"benchmark": "engine", "seed": SEED, "machine": machine(),
           "command": ".venv/bin/python benchmarks/bench_engine.py" + (" --quick" if quick else ""),
           "what": "srtfs.core.engine.fly on prepared arrays (kernel, block merge, packing); "
                   "CPU time on 1 thread; steps estimated from the events (see step_count)",
           "cases": {}, "step_count": {}}
    for name, (base, blocks, changes) in _cases().items():
        sizes = [1, 100, 1000] + ([10_000] if name == "example" and not quick else [])
        with config_file(base, changes, blocks) as path:
            got = in_fresh_process(_kernel, str(path), sizes, 1 if quick else 3,
                                   name != "calisto_mc" and not quick)
            if not quick:
                with _env(NUMBA_DISABLE_JIT="1"):
                    out["step_count"][name] = in_fresh_process(_count, str(path), 2)
        out["cases"][name] = got
        for r in got["rows"]:
            print(f"  {name:<10} N = {r['flights']:>6} ({r['threads']} thr): {r['median_s']:7.3f} s  "
                  f"{r['cpu_ms_per_flight']:7.3f} ms CPU/flight  {r['steps_per_flight']:7.0f} steps/flight  "
                  f"{r['cpu_ns_per_step']:6.0f} ns/step  {r['flight_steps_per_cpu_s'] / 1e6:5.2f} M steps/s",
                  flush=True)
        if name in out["step_count"]:
            c = out["step_count"][name]
            print(f"  {name:<10} counted {c['counted_steps']} steps, {c['counted_rhs']} RHS "
                  f"(estimate {c['estimated_steps']}, {c['estimate_error_pct']:+.2f} %)", flush=True)
        if "parts" in got:
            print(f"  {name:<10} parts (ns): " + ", ".join(
                f"{k.removesuffix('_ns')} {v:.0f}" for k, v in got["parts"].items() if k.endswith("_ns")),
                flush=True)
    if not quick:  # instructions per step (count_kernel.py; skipped without valgrind)
        import count_kernel

        for name, cfg in (("calisto", CALISTO), ("example", EXAMPLE)):
            got = count_kernel.main(str(cfg))
            if not got and count_kernel.has_avx512():  # (valgrind cannot run it: the kernel without it)
                got = count_kernel.main(str(cfg), without_avx512=True)
            if got:
                rows = [r for r in out["cases"][name]["rows"] if r["threads"] == 1]
                ns = rows[-1]["cpu_ns_per_step"]  # the largest N
                out.setdefault("instructions", {})[name] = {
                    "instructions_per_step": got["instructions_per_step"], "cpu_ns_per_step": ns,
                    "instructions_per_ns": got["instructions_per_step"] / ns,
                    "counted_without_avx512": got["target"]["without_avx512"]}
                print(f"  {name:<10} {got['instructions_per_step']:.0f} instructions a step: "
                      f"{got['instructions_per_step'] / ns:.1f} per ns of CPU", flush=True)
        out["phase_split"] = _phase_split(out["cases"]["calisto"]["rows"])
        ps = out["phase_split"]
        print(f"  calisto: a body step (dt) costs {ps['body_step_ns']:.0f} ns, a canopy step "
              f"(descent_dt) {ps['canopy_step_ns']:.0f} ns (from descent_dt halved)", flush=True)
    one = {r["flights"]: r for r in out["cases"]["calisto"]["rows"] if r["threads"] == 1}
    big = one[max(one)]
    out["targets"] = {
        "kernel_under_5ms_per_calisto_flight": below(
            "kernel < 5 ms per flight (Calisto, 1 thread, N = 1000)", big["cpu_ms_per_flight"],
            KERNEL_MS_TARGET, "ms"),
        "kernel_under_5ms_single_calisto_flight": below(
            "kernel < 5 ms per flight (Calisto, one flight alone)", one[1]["cpu_ms_per_flight"],
            KERNEL_MS_TARGET, "ms"),
        "kernel_3M_flight_steps_per_s": at_least(
            "≈ 3 M flight-steps/s per core (Calisto, N = 1000)", big["flight_steps_per_cpu_s"],
            STEPS_TARGET, "steps/s"),
    }
    ex = {r["flights"]: r for r in out["cases"]["example"]["rows"] if r["threads"] == 1}
    out["targets"]["kernel_3M_flight_steps_per_s_example"] = at_least(
        "≈ 3 M flight-steps/s per core (example: noise, gusts)", ex[max(ex)]["flight_steps_per_cpu_s"],
        STEPS_TARGET, "steps/s")
    out["results"] = [dict(r, case=n) for n, c in out["cases"].items() for r in c["rows"]]
    return write_result("engine", out)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="N = 1, 100, 1000 once each; no step count, no parts")
    main(parser.parse_args().quick)
