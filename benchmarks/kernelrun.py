"""One chunk of a config flown straight through the kernel (every body path), timed in CPU
seconds, with the kernel's own step counts (``srtfs.core.engine.FlownBatch.steps``); used by
the benchmarks that compare costs per integration step. Call it in a fresh process.
``flyer`` prepares such a chunk once for a package by name (``srtfs``, or another checkout's
copy: ``ab_kernel.py``) and returns the function that flies it."""

from __future__ import annotations

import importlib
import time


def flyer(path: str, flights: int, seed: int, kept: int = 100, package: str = "srtfs"):
    """A function flying ``flights`` of the config at ``path`` with ``package``'s srtfs on one
    thread, the same flights at every call: returns (CPU seconds, kernel steps, body paths)."""
    import numpy as np

    mod = {n: importlib.import_module(f"{package}.{n}") for n in
           ("config", "core.engine", "core.rng", "core._jit", "flight", "montecarlo.dispersions",
            "montecarlo.noise", "montecarlo.weather", "stacks")}
    mod["core._jit"].set_threads(1)
    cfg = mod["config"].load_config(path)
    keys = mod["core.rng"].flight_keys(seed, np.arange(flights))
    values = mod["montecarlo.dispersions"].sample(cfg, keys)
    profiles = None
    if cfg.atmosphere.per_flight_weather:  # each flight its own profile, as fly_chunk does
        fw = mod["montecarlo.weather"].flight_profiles(cfg, values, flights)
        profiles = (fw.profiles, fw.index)
    paths = mod["stacks"].body_paths(cfg, flights, values, profiles)
    settings, terms = mod["flight"].build_settings(cfg), mod["montecarlo.noise"].noise_terms(cfg)
    kept_rows = np.arange(min(flights, kept))

    def fly():
        c0 = time.process_time()
        steps = sum(int(mod["core.engine"].fly(p.vehicles, p.segments, settings, keys, terms, kept_rows).steps.sum())
                    for p in paths)
        return time.process_time() - c0, steps, len(paths)

    return fly


def fly_paths(path: str, flights: int, seed: int, kept: int = 100) -> dict:
    """CPU seconds and kernel steps of ``flights`` flights of the config at ``path`` (after a
    one-flight warm-up that loads the compiled kernel), on one thread."""
    flyer(path, 1, seed, kept)()
    cpu, steps, bodies = flyer(path, flights, seed, kept)()
    return {"cpu_s": cpu, "steps": steps, "bodies": bodies, "us_per_step": 1e6 * cpu / steps}
