"""Where a one-flight ``srtfs run`` process spends its time (printed as JSON, for
``bench_rocketpy.py``): the imports ``srtfs run`` needs, the config (pint's unit registry is
built on the first quantity), the engine's load from the cache (the first ``engine.fly``),
then a whole ``srtfs.run`` of the same flight into a store, and a second one.

    .venv/bin/python benchmarks/process_parts.py CONFIG
"""

import json
import sys
import tempfile
import time
from pathlib import Path

t0 = time.perf_counter()
import numpy as np  # noqa: E402

t_numpy = time.perf_counter()
import srtfs.cli.app  # noqa: E402, F401  (what the console script imports first)
import srtfs.runner  # noqa: E402

t_imports = time.perf_counter()
cfg = srtfs.load_config(sys.argv[1])
t_config = time.perf_counter()
from srtfs.core import engine, rng  # noqa: E402
from srtfs.flight import build_params, build_settings, build_vehicle  # noqa: E402

keys = rng.flight_keys(0, np.arange(1))
args = (build_vehicle(cfg), build_params(cfg, 1), build_settings(cfg), keys, (), np.arange(1))
t_built = time.perf_counter()
engine.fly(*args)
t_loaded = time.perf_counter()
engine.fly(*args)
t_flight = time.perf_counter()
with tempfile.TemporaryDirectory() as tmp:
    srtfs.runner.run(cfg, Path(tmp) / "a.h5", flights=1, workers=1)
    t_run1 = time.perf_counter()
    srtfs.runner.run(cfg, Path(tmp) / "b.h5", flights=1, workers=1)
    t_run2 = time.perf_counter()
print(json.dumps({
    "import_numpy_s": t_numpy - t0, "import_srtfs_cli_and_runner_s": t_imports - t_numpy,
    "load_config_s": t_config - t_imports, "build_inputs_s": t_built - t_config,
    "first_engine_fly_s (loads the compiled kernel)": t_loaded - t_built,
    "engine_fly_1_flight_s": t_flight - t_loaded, "first_srtfs_run_1_flight_s": t_run1 - t_flight,
    "second_srtfs_run_1_flight_s": t_run2 - t_run1,
}))
