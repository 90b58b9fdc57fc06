"""Where the compiled kernel's time goes, by function: ``perf record`` of a process flying a
config over and over, with a perf map naming numba's machine code.

perf cannot name JIT code by itself; this process writes ``/tmp/perf-<pid>.map`` (start
address, size, name of every function numba compiled for the engine), which ``perf report``
reads. Code loaded from numba's cache cannot be inspected, so the engine is compiled afresh
into an empty cache folder first (the compile's minute or two is not profiled). Functions
inlined into their caller (the right-hand sides into ``fly_one``) count as the caller; libm's
``pow``/``exp`` and OpenBLAS's threads are named by perf from their own libraries.

    .venv/bin/python benchmarks/perf_kernel.py [--config configs/example.yaml] [--seconds 20]
                                               [--annotate 12]

Needs Linux perf (``perf`` on the PATH; software sampling is enough). Prints the top of the
report; writes ``results/perf_kernel.txt``. ``--annotate N`` also reads the engine functions'
machine code from this process's memory, disassembles it (``objdump``) beside the samples'
addresses and writes each hot function's size and the bytes of code that hold 90 % and 99 % of
its samples (the hot loop's footprint), then its N hottest 64-instruction windows, instruction
by instruction with its samples, to ``results/perf_kernel_annotated.txt`` (inlined code has no
names: read the window's arithmetic against the source).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from common import disassemble  # benchmarks/common.py (this folder is on sys.path)

HERE = Path(__file__).resolve().parent
DEFINE = re.compile(r'^define [^@]*@"?([^"(\s]+)"?\(', re.M)


def _engine_functions() -> list[tuple[int, str]]:
    """(address, name) of every function in the libraries numba compiled for srtfs.core."""
    from numba.core.registry import CPUDispatcher

    found = {}
    for name, mod in list(sys.modules.items()):
        if not name.startswith("srtfs.core"):
            continue
        for obj in vars(mod).values():
            if not isinstance(obj, CPUDispatcher):
                continue
            for cres in obj.overloads.values():
                lib = cres.library
                engine = lib._codegen._engine  # (numba's MCJIT engine: resolves a symbol's address)
                for sym in DEFINE.findall(lib.get_llvm_str()):
                    addr = engine.get_function_address(sym)
                    if addr:
                        found[addr] = sym
    return sorted(found.items())


def _readable(sym: str) -> str:
    """``srtfs.core.kernel.fly_one`` for numba's mangled ``_ZN5srtfs4core6kernel7fly_oneB3v81...``."""
    if not sym.startswith("_ZN"):
        return sym
    parts, i = [], 3
    while i < len(sym) and sym[i].isdigit():
        j = i
        while sym[j].isdigit():
            j += 1
        size = int(sym[i:j])
        parts.append(sym[j:j + size])
        i = j + size
    return ".".join(parts) or sym


def _write_map(functions: list[tuple[int, str]]) -> Path:
    """The perf map: each function runs to the next one's start (64 KB for the last)."""
    path = Path(f"/tmp/perf-{os.getpid()}.map")
    lines = []
    for n, (addr, sym) in enumerate(functions):
        end = functions[n + 1][0] if n + 1 < len(functions) else addr + 65536
        lines.append(f"{addr:x} {max(end - addr, 1):x} {_readable(sym)}")
    path.write_text("\n".join(lines) + "\n")
    return path


def _footprint(ips, lo: int, hi: int, share: float) -> int:
    """Bytes of code (64-byte lines, hottest first) that hold ``share`` of the samples in
    [lo, hi): the hot loop's size against the instruction cache (32 KB on this machine)."""
    import collections

    lines = collections.Counter()
    for ip, c in ips.items():
        if lo <= ip < hi:
            lines[ip // 64] += c
    need, got, n = share * sum(lines.values()), 0, 0
    for _, c in lines.most_common():
        if got >= need:
            break
        got, n = got + c, n + 1
    return 64 * n


def _annotate(functions: list[tuple[int, str]], data: Path, windows: int) -> str:
    """The hottest instruction windows of the engine functions holding ≥ 1 % of the samples."""
    import collections
    import ctypes

    script = subprocess.run(["perf", "script", "-i", str(data), "-F", "ip"], capture_output=True, text=True,
                            check=False).stdout
    ips = collections.Counter(int(w, 16) for w in script.split() if w.strip())
    total = max(sum(ips.values()), 1)
    out = []
    maps = [tuple(int(x, 16) for x in line.split()[0].split("-")) for line in Path("/proc/self/maps").read_text().splitlines()]
    for n, (addr, sym) in enumerate(functions):
        end = functions[n + 1][0] if n + 1 < len(functions) else addr + 65536
        end = min([end] + [hi for lo, hi in maps if lo <= addr < hi])  # never past the code's mapping
        hits = sum(c for ip, c in ips.items() if addr <= ip < end)
        if hits < 0.01 * total:
            continue
        rows = disassemble(ctypes.string_at(addr, end - addr), addr)  # the JIT's code, read in place
        counts = [ips.get(a, 0) for a, _ in rows]
        starts = sorted(range(0, len(rows), 64), key=lambda i: -sum(counts[i:i + 64]))[:windows]
        out.append(f"== {_readable(sym)}: {100 * hits / total:.1f} % of the samples; "
                   f"{end - addr} bytes of code, {_footprint(ips, addr, end, 0.9)} bytes hold 90 % of its samples, "
                   f"{_footprint(ips, addr, end, 0.99)} bytes 99 %")
        for i in sorted(starts):
            out.append(f"-- window at {rows[i][0]:#x}: {100 * sum(counts[i:i + 64]) / total:.1f} %")
            out += [f"{counts[k]:6d}  {rows[k][1]}" for k in range(i, min(i + 64, len(rows)))]
    return "\n".join(out)


def main(config: str, seconds: float, flights: int, annotate: int = 0) -> str:
    if shutil.which("perf") is None:
        print("perf_kernel: skipped: Linux perf is not installed")
        return ""
    cache = tempfile.mkdtemp(prefix="srtfs-perf-")
    os.environ["NUMBA_CACHE_DIR"] = cache  # an empty cache: compiled here, so inspectable
    sys.path.insert(0, str(HERE))
    import kernelrun

    t0 = time.perf_counter()
    kernelrun.fly_paths(config, 2, 7)
    print(f"perf_kernel: engine compiled in {time.perf_counter() - t0:.0f} s", flush=True)
    functions = _engine_functions()  # (before the flights below: code they load is not inspectable)
    perf_map = _write_map(functions)
    stop = threading.Event()

    def fly():
        while not stop.is_set():
            kernelrun.fly_paths(config, flights, 7)

    worker = threading.Thread(target=fly, daemon=True)
    worker.start()
    data = Path(tempfile.mkdtemp(prefix="srtfs-perf-data-")) / "perf.data"
    subprocess.run(["perf", "record", "-F", "997", "-p", str(os.getpid()), "-o", str(data), "--",
                    "sleep", str(seconds)], capture_output=True, check=False)
    stop.set()
    worker.join()
    report = subprocess.run(["perf", "report", "-i", str(data), "--sort", "sym", "--stdio",
                             "--percent-limit", "0.3"], capture_output=True, text=True, check=False).stdout
    text = "\n".join(line for line in report.splitlines() if line and not line.startswith("#"))
    print(text)
    (HERE / "results").mkdir(exist_ok=True)
    if annotate:
        (HERE / "results" / "perf_kernel_annotated.txt").write_text(_annotate(functions, data, annotate))
    (HERE / "results" / "perf_kernel.txt").write_text(
        f"# .venv/bin/python benchmarks/perf_kernel.py --config {config} --seconds {seconds}\n{text}\n")
    perf_map.unlink(missing_ok=True)
    shutil.rmtree(cache, ignore_errors=True)
    shutil.rmtree(data.parent, ignore_errors=True)
    return text


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(HERE.parent / "configs" / "example.yaml"))
    parser.add_argument("--seconds", type=float, default=20.0, help="how long perf samples")
    parser.add_argument("--flights", type=int, default=200, help="flights per batch flown meanwhile")
    parser.add_argument("--annotate", type=int, default=0, help="hottest instruction windows per function")
    args = parser.parse_args()
    main(args.config, args.seconds, args.flights, args.annotate)
