"""One chunk of a config flown straight through the kernel (every body path), timed in CPU
seconds, with the kernel's own step counts (``srtfs.core.engine.FlownBatch.steps``); used by
the benchmarks that compare costs per integration step. Call it in a fresh process."""

from __future__ import annotations

import time


def fly_paths(path: str, flights: int, seed: int, kept: int = 100) -> dict:
    """CPU seconds and kernel steps of ``flights`` flights of the config at ``path`` (after a
    one-flight warm-up that loads the compiled kernel), on one thread."""
    import numpy as np

    from srtfs.config import load_config
    from srtfs.core import engine, rng
    from srtfs.core._jit import set_threads
    from srtfs.flight import build_settings
    from srtfs.montecarlo import dispersions, weather
    from srtfs.montecarlo.noise import noise_terms
    from srtfs.stacks import body_paths

    set_threads(1)
    cfg = load_config(path)

    def run(n):
        keys = rng.flight_keys(seed, np.arange(n))
        values = dispersions.sample(cfg, keys)
        profiles = None
        if cfg.atmosphere.per_flight_weather:  # each flight its own profile, as fly_chunk does
            fw = weather.flight_profiles(cfg, values, n)
            profiles = (fw.profiles, fw.index)
        paths = body_paths(cfg, n, values, profiles)
        c0 = time.process_time()
        steps = sum(int(engine.fly(p.vehicles, p.segments, build_settings(cfg), keys, noise_terms(cfg),
                                   np.arange(min(n, kept))).steps.sum()) for p in paths)
        return time.process_time() - c0, steps, len(paths)

    run(1)
    cpu, steps, bodies = run(flights)
    return {"cpu_s": cpu, "steps": steps, "bodies": bodies, "us_per_step": 1e6 * cpu / steps}
