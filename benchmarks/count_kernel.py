"""Machine instructions per kernel step: a count that does not drift with the machine's speed.

This machine's speed moves by tens of percent within minutes (docs/performance.md), so a
kernel change of a few percent is hard to see in times. The number of instructions the
processor retires for the same flights is a property of the code alone: this script flies a
chunk of a config under valgrind's callgrind with counting switched on only around the
flights (``callgrind_control -i on``/``off`` from inside the process, so the imports and the
cache load are not counted) and divides by the kernel's own step count. Instructions per
step against CPU nanoseconds per step (``bench_engine.py``, ``ab_kernel.py``) give the
instructions per cycle, i.e. whether a step waits on latency or is bound by the number of
instructions.

    .venv/bin/python benchmarks/count_kernel.py [--config benchmarks/configs/calisto.yaml] [--flights 2]

Needs valgrind (``valgrind`` and ``callgrind_control`` on the PATH); ≈ 30 s. Loads the engine
from the cache (compiles it first, in a plain process, when the cache is cold). Python's hash
seed is fixed (``PYTHONHASHSEED=0``): so the same code gives the same count to the
instruction (with a random seed two counts differed by 1.2 %). Writes
``results/count_kernel.json``.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import CALISTO, machine, write_result

HERE = Path(__file__).resolve().parent


def _inner(config: str, flights: int) -> None:
    """Run under valgrind: load the engine, then count one chunk's flights."""
    sys.path.insert(0, str(HERE))
    import kernelrun

    fly = kernelrun.flyer(config, flights, 1, 100)
    fly()  # the engine's load, the chunk's arrays: not counted
    subprocess.run(["callgrind_control", "-i", "on", str(os.getpid())], capture_output=True, check=False)
    _, steps, _ = fly()
    subprocess.run(["callgrind_control", "-i", "off", str(os.getpid())], capture_output=True, check=False)
    print(f"steps {steps}", flush=True)


def main(config: str = str(CALISTO), flights: int = 2) -> dict:
    if shutil.which("valgrind") is None or shutil.which("callgrind_control") is None:
        print("count_kernel: skipped: valgrind is not installed")
        return {}
    sys.path.insert(0, str(HERE))
    import kernelrun

    kernelrun.fly_paths(config, 1, 1)  # a warm cache (compiles here when it is cold)
    folder = Path(tempfile.mkdtemp(prefix="srtfs-count-"))
    out = folder / "callgrind.out"
    t0 = time.perf_counter()
    run = subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no", "--smc-check=all-non-file",
                          f"--callgrind-out-file={out}", sys.executable, __file__, "--inner", "--config", config,
                          "--flights", str(flights)], capture_output=True, text=True, check=False,
                         env=dict(os.environ, PYTHONHASHSEED="0"))
    wall = time.perf_counter() - t0
    got = re.search(r"^steps (\d+)", run.stdout, re.M)
    totals = re.search(r"^totals: (\d+)", out.read_text(), re.M) if out.exists() else None
    shutil.rmtree(folder, ignore_errors=True)
    if not (got and totals):
        print(f"count_kernel: failed (exit {run.returncode}): {run.stderr.strip().splitlines()[-1:]}")
        return {}
    steps, instructions = int(got.group(1)), int(totals.group(1))
    result = {"config": config, "flights": flights, "steps": steps, "instructions": instructions,
              "instructions_per_step": instructions / steps, "valgrind_wall_s": wall, "machine": machine(),
              "command": f".venv/bin/python benchmarks/count_kernel.py --config {config} --flights {flights}"}
    print(f"count_kernel: {Path(config).name}: {instructions / steps:.0f} instructions a step "
          f"({instructions:,} for {steps:,} steps of {flights} flights; {wall:.0f} s under valgrind)")
    write_result("count_kernel", result)
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(CALISTO))
    parser.add_argument("--flights", type=int, default=2)
    parser.add_argument("--inner", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.inner:
        _inner(args.config, args.flights)
    else:
        main(args.config, args.flights)
