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
                                                [--annotate] [--without-avx512]

``--annotate`` also counts each instruction (``--dump-instr=yes``), reads the hottest
function's machine code from the process (the kernel's ``fly_one``: JIT code has no symbols)
and writes ``results/count_kernel_annotated.txt``: the instructions by kind (moves,
multiplications, branches, ...), the groups of instructions that run equally often (a group
that runs once per right-hand side, once per step, once per state row, ...) and every
instruction with its count.

Needs valgrind (``valgrind`` and ``callgrind_control`` on the PATH); ≈ 30 s. Loads the engine
from the cache (compiles it first, in a plain process, when the cache is cold), the machine
code compiled for this machine's CPU: valgrind shows programs a CPU of its own, so the process
under it is given the host's (``NUMBA_CPU_NAME``, ``NUMBA_CPU_FEATURES``); it warns when it
compiled anything there. Python's collector is off while counting. Python's hash
seed is fixed (``PYTHONHASHSEED=0``): so the same code gives the same count to the
instruction (with a random seed two counts differed by 1.2 %). Writes
``results/count_kernel.json``.
"""

from __future__ import annotations

import argparse
import gc
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import CALISTO, disassemble, machine, write_result

HERE = Path(__file__).resolve().parent


def _inner(config: str, flights: int, dump: str | None) -> None:
    """Run under valgrind: load the engine, then count one chunk's flights; with ``dump`` (a
    folder) write this process's anonymous executable mappings there (the JIT's code)."""
    sys.path.insert(0, str(HERE))
    import kernelrun

    fly = kernelrun.flyer(config, flights, 1, 100)
    fly()  # the engine's load, the chunk's arrays: not counted
    gc.collect()  # no collection inside the counted flights (when one runs depends on the history)
    gc.disable()
    subprocess.run(["callgrind_control", "-i", "on", str(os.getpid())], capture_output=True, check=False)
    _, steps, _ = fly()
    subprocess.run(["callgrind_control", "-i", "off", str(os.getpid())], capture_output=True, check=False)
    gc.enable()
    print(f"steps {steps}", flush=True)
    print(f"compiled {_compiled_here()}", flush=True)
    if dump:
        import ctypes

        for line in Path("/proc/self/maps").read_text().splitlines():
            fields = line.split()
            if "x" in fields[1] and len(fields) < 6:  # executable, no file behind it
                lo, hi = (int(v, 16) for v in fields[0].split("-"))
                if hi - lo < 64 << 20:
                    (Path(dump) / f"{lo:x}.bin").write_bytes(ctypes.string_at(lo, hi - lo))


NOT_IN_VALGRIND = ("avx512", "avxvnni", "avx10", "amx", "vaes", "vpclmulqdq", "gfni")  # feature names' starts


def _target(without_avx512: bool) -> dict[str, str]:
    """The compile target counted: the host's, or (``--without-avx512``) the host's CPU with
    the extensions valgrind does not run switched off: on an AVX-512 host the count is then of
    code no user there runs, but two versions of the kernel count alike (a change's count)."""
    target = _host_target()
    if without_avx512:
        target["NUMBA_CPU_FEATURES"] = ",".join(
            "-" + f[1:] if f[1:].startswith(NOT_IN_VALGRIND) else f
            for f in target["NUMBA_CPU_FEATURES"].split(","))
    return target


def has_avx512() -> bool:
    """Whether this machine's compile target has AVX-512 (which valgrind does not run)."""
    return "+avx512f" in _host_target()["NUMBA_CPU_FEATURES"].split(",")


def _host_target() -> dict[str, str]:
    """numba's compile target of this machine, for the process under valgrind: valgrind shows
    programs a CPU of its own ("haswell" with fewer features here), so numba there would miss
    the engine's cached machine code (kept per CPU), compile it for that CPU and count code
    no user runs. With the host's name and features the cached code is what is counted."""
    from llvmlite import binding

    return {"NUMBA_CPU_NAME": binding.get_host_cpu_name(),
            "NUMBA_CPU_FEATURES": binding.get_host_cpu_features().flatten()}


def _compiled_here() -> int:
    """How many of the kernel's functions this process compiled instead of loading them."""
    from srtfs.core import kernel

    return sum(len(f.stats.cache_misses) for f in (kernel.fly_block, kernel.fly_block_serial, kernel.merge_history))


def _annotated(out: Path, dump: Path, steps: int) -> str:
    """The hottest function's instructions by kind, by how often they run, and one by one."""
    import collections

    costs: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    fn, addr, after_call = "", 0, False
    for line in out.read_text().splitlines():
        if line.startswith("fn="):  # "fn=(id) name" the first time, "fn=(id)" after
            fn = line[3:].split(")")[0] + ")" if line.startswith("fn=(") else line[3:]
            continue
        if line.startswith("calls="):
            after_call = True  # the next cost line is the call's inclusive cost, not its own
            continue
        m = re.match(r"^(0x[0-9a-f]+|[+-]\d+|\*)\s+\S+\s+(\d+)", line)
        if not m:
            continue
        pos = m.group(1)
        addr = int(pos, 16) if pos.startswith("0x") else addr + int(pos) if pos[0] in "+-" else addr
        if after_call:
            after_call = False
            continue
        costs[fn][addr] += int(m.group(2))
    name, counts = max(costs.items(), key=lambda kv: sum(kv[1].values()))
    start = min(counts)
    code = [(int(p.stem, 16), p) for p in dump.glob("*.bin")]
    base, path = max(((b, p) for b, p in code if b <= start), default=(None, None))
    if path is None:
        return f"no machine code found for {name}"
    rows = disassemble(path.read_bytes(), base)
    text = dict(rows)
    total = sum(counts.values())
    kinds = collections.Counter()
    for a, c in counts.items():
        kinds[(text.get(a, "?").split() or ["?"])[0]] += c
    groups = collections.Counter()
    sizes = collections.Counter()
    for c in counts.values():
        groups[c] += c
        sizes[c] += 1
    end = max(counts)
    lines = [f"# {name}: {total:,} instructions, {total / steps:.0f} a step ({steps:,} steps)",
             "", "## by kind (share of the function's instructions)"]
    lines += [f"{k:12s} {v / steps:8.1f} a step  {100 * v / total:5.1f} %" for k, v in kinds.most_common(25)]
    lines += ["", "## groups that run equally often: executions (per step), instructions in the group, "
              "their share"]
    lines += [f"{c:10,d} ({c / steps:6.3f} a step)  {sizes[c]:5d} instructions  {100 * v / total:5.1f} %"
              for c, v in groups.most_common(25)]
    lines += ["", "## every instruction: count, address, instruction"]
    lines += [f"{counts.get(a, 0):10d} {a:x} {ins}" for a, ins in rows if start <= a <= end]
    return "\n".join(lines)


def main(config: str = str(CALISTO), flights: int = 2, annotate: bool = False,
         without_avx512: bool = False) -> dict:
    if shutil.which("valgrind") is None or shutil.which("callgrind_control") is None:
        print("count_kernel: skipped: valgrind is not installed")
        return {}
    sys.path.insert(0, str(HERE))
    import kernelrun

    target = _target(without_avx512)
    if without_avx512:  # a warm cache for that target (compiled in a plain process when cold)
        subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {str(HERE)!r}); import kernelrun; "
                        f"kernelrun.fly_paths({config!r}, 1, 1)"], check=True, env=dict(os.environ, **target))
    else:
        kernelrun.fly_paths(config, 1, 1)  # a warm cache (compiles here when it is cold)
    folder = Path(tempfile.mkdtemp(prefix="srtfs-count-"))
    out = folder / "callgrind.out"
    extra = ["--dump-instr=yes"] if annotate else []
    inner = ["--dump", str(folder)] if annotate else []
    t0 = time.perf_counter()
    run = subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no", "--smc-check=all-non-file", *extra,
                          f"--callgrind-out-file={out}", sys.executable, __file__, "--inner", "--config", config,
                          "--flights", str(flights), *inner], capture_output=True, text=True, check=False,
                         env=dict(os.environ, PYTHONHASHSEED="0", **target))
    wall = time.perf_counter() - t0
    got = re.search(r"^steps (\d+)", run.stdout, re.M)
    totals = re.search(r"^totals: (\d+)", out.read_text(), re.M) if out.exists() else None
    if got and totals and annotate:
        (HERE / "results").mkdir(exist_ok=True)
        (HERE / "results" / "count_kernel_annotated.txt").write_text(_annotated(out, folder, int(got.group(1))))
    shutil.rmtree(folder, ignore_errors=True)
    if not (got and totals):
        why = ""
        if run.returncode == -4:  # SIGILL: an instruction valgrind does not emulate
            why = (" - valgrind met an instruction it cannot run: the host's compile target "
                   f"({_host_target()['NUMBA_CPU_NAME']}) has instructions beyond this valgrind "
                   "(AVX-512: valgrind emulates none of it); --without-avx512 counts the same kernel "
                   "compiled without it")
        print(f"count_kernel: failed (exit {run.returncode}): {run.stderr.strip().splitlines()[-1:]}{why}")
        return {}
    steps, instructions = int(got.group(1)), int(totals.group(1))
    compiled = re.search(r"^compiled (\d+)", run.stdout, re.M)
    if compiled and int(compiled.group(1)):
        print("count_kernel: warning: the engine was compiled under valgrind (not loaded from the cache): "
              "the count is of that code")
    result = {"config": config, "flights": flights, "steps": steps, "instructions": instructions,
              "instructions_per_step": instructions / steps, "valgrind_wall_s": wall, "machine": machine(),
              "target": {"cpu": target["NUMBA_CPU_NAME"], "without_avx512": without_avx512},
              "command": f".venv/bin/python benchmarks/count_kernel.py --config {config} --flights {flights}"
                         + (" --annotate" if annotate else "") + (" --without-avx512" if without_avx512 else "")}
    print(f"count_kernel: {Path(config).name}: {instructions / steps:.0f} instructions a step "
          f"({instructions:,} for {steps:,} steps of {flights} flights; {wall:.0f} s under valgrind)")
    write_result("count_kernel", result)
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(CALISTO))
    parser.add_argument("--flights", type=int, default=2)
    parser.add_argument("--annotate", action="store_true", help="count each instruction of the kernel too")
    parser.add_argument("--without-avx512", action="store_true",
                        help="count the kernel compiled without AVX-512 (valgrind runs none of it)")
    parser.add_argument("--inner", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--dump", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.inner:
        _inner(args.config, args.flights, args.dump)
    else:
        main(args.config, args.flights, args.annotate, args.without_avx512)
