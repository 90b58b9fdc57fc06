"""Where a one-flight ``srtfs run`` process spends its time (printed as JSON, for
``bench_rocketpy.py`` and ``bench_startup.py``): the imports ``srtfs run`` needs (split into
the command line, the config models, numba, the scipy.linalg numba's first dispatch imports,
that first dispatch, h5py and pyproj, the rest), the config, the engine's load from the cache
(the first ``engine.fly``), then a whole ``srtfs.run`` of the same flight into a store, and a
second one.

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

t_cli = time.perf_counter()
import srtfs.config  # noqa: E402, F401  (pydantic, yaml, the config models)

t_config = time.perf_counter()
import numba  # noqa: E402, F401

t_numba = time.perf_counter()
import scipy.linalg  # noqa: E402, F401  (numba's first dispatch imports it: its BLAS check)

t_scipy = time.perf_counter()
import srtfs.core.atmosphere  # noqa: E402, F401  (calls a compiled function: numba's first dispatch)

t_dispatch = time.perf_counter()
import h5py  # noqa: E402, F401
import pyproj  # noqa: E402, F401

t_h5_proj = time.perf_counter()
import srtfs.runner  # noqa: E402

t_imports = time.perf_counter()
cfg = srtfs.load_config(sys.argv[1])
t_loaded_config = time.perf_counter()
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
    "of_which_cli_s": t_cli - t_numpy, "of_which_config_modules_s": t_config - t_cli,
    "of_which_numba_s": t_numba - t_config, "of_which_scipy_linalg_s": t_scipy - t_numba,
    "of_which_numba_first_dispatch_s": t_dispatch - t_scipy,
    "of_which_h5py_pyproj_s": t_h5_proj - t_dispatch, "of_which_rest_s": t_imports - t_h5_proj,
    "load_config_s": t_loaded_config - t_imports, "build_inputs_s": t_built - t_loaded_config,
    "first_engine_fly_s (loads the compiled kernel)": t_loaded - t_built,
    "engine_fly_1_flight_s": t_flight - t_loaded, "first_srtfs_run_1_flight_s": t_run1 - t_flight,
    "second_srtfs_run_1_flight_s": t_run2 - t_run1,
}))
