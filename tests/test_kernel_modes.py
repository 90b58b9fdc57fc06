"""The kernel compiled and as plain Python (``NUMBA_DISABLE_JIT=1``, for debugging) fly the same
flight; a missing numba gives a one-line error, not a traceback (docs/performance.md)."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import numpy as np

import flightkit
from srtfs.core.engine import NoiseTerm, Settings
from srtfs.core.records import EVENT_NAMES

TESTS = pathlib.Path(__file__).parent
# the hop with drogue and main, a 4 m/s west wind with 10 % turbulence and per-step noise: rail,
# ascent, canopy, an apogee-triggered and an altitude-triggered device, gusts, the noise streams
SCRIPT = """
import json, sys
import numpy as np
sys.path.insert(0, {tests!r})
import flightkit
from srtfs.core.engine import NoiseTerm, Settings
noise = (NoiseTerm("thrust_scale", "gaussian", 0.01), NoiseTerm("density_scale", "wiener", 0.002))
res = flightkit.run(1, devices=flightkit.HOP_DEVICES, settings=Settings(), veh_kw=flightkit.HOP_VEHICLE,
                    noise=noise, wind_speed_mps=4.0, turbulence_intensity=0.1,
                    deploy_altitude_m=np.array([[0.0], [15.0]]), **flightkit.HOP_PARAMS)
print(json.dumps({{k: float(v[0]) for k, v in res.events.items()}} | {{"status": int(res.status[0])}}))
"""


def _compiled():
    noise = (NoiseTerm("thrust_scale", "gaussian", 0.01), NoiseTerm("density_scale", "wiener", 0.002))
    res = flightkit.run(1, devices=flightkit.HOP_DEVICES, settings=Settings(), veh_kw=flightkit.HOP_VEHICLE,
                        noise=noise, wind_speed_mps=4.0, turbulence_intensity=0.1,
                        deploy_altitude_m=np.array([[0.0], [15.0]]), **flightkit.HOP_PARAMS)
    return res


def test_plain_python_flies_the_same_flight():
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    # (numpy's warnings as errors: the streams' uint64 words wrap without "overflow" warnings)
    out = subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-c", SCRIPT.format(tests=str(TESTS))],
                         env=env,
                         capture_output=True, text=True, timeout=600, check=True)
    plain = json.loads(out.stdout.strip().splitlines()[-1])
    res = _compiled()
    assert plain["status"] == int(res.status[0]) == 0
    for name in EVENT_NAMES:
        np.testing.assert_allclose(plain[name], res.events[name][0], rtol=1e-9, atol=1e-9, equal_nan=True,
                                   err_msg=name)
    assert np.isfinite(plain["main_time_s"]) and np.isfinite(plain["drogue_time_s"])


def test_missing_numba_is_one_line(tmp_path):
    # a numba that cannot be imported: the command says so in one line and exits 1
    (tmp_path / "numba").mkdir()
    (tmp_path / "numba" / "__init__.py").write_text("raise ImportError('numba is broken here')\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    cfg = TESTS / "data" / "tiny.yaml"
    out = subprocess.run([sys.executable, "-c", "import sys; from srtfs.cli import main; "
                          "sys.exit(main(sys.argv[1:]))", "run", str(cfg), "-o", str(tmp_path / "t.h5"),
                          "--quiet"], env=env, capture_output=True, text=True, timeout=300)
    lines = [line for line in out.stderr.strip().splitlines() if line.strip()]
    assert out.returncode == 1, out.stderr
    assert len(lines) == 1 and "numba" in lines[0] and "pip install numba" in lines[0], out.stderr
    assert "Traceback" not in out.stderr
