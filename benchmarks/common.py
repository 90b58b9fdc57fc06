"""Helpers the benchmarks share: machine and load, whole-process timing, target verdicts,
configs written for a benchmark, the flight-step estimate.

Not a benchmark itself (``run_all.py`` runs ``bench_*.py`` only).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
RESULTS = HERE / "results"
EXAMPLE = REPO / "configs" / "example.yaml"
CALISTO = HERE / "configs" / "calisto.yaml"
BIN = Path(sys.executable).parent
SRTFS = str(BIN / "srtfs")  # the console script of the same environment


def load_average() -> list[float]:
    """The 1, 5 and 15 minute load averages (the machine has 2 cores: 2.0 is full)."""
    return [round(x, 2) for x in os.getloadavg()] if hasattr(os, "getloadavg") else []


def machine() -> dict:
    """Versions, cores and the load average now."""
    info = {"cpus": os.cpu_count(), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "python": sys.version.split()[0], "load_average_1_5_15": load_average(),
            "python_dont_write_bytecode": bool(os.environ.get("PYTHONDONTWRITEBYTECODE")),
            "srtfs_bytecode": "compiled before timing processes (common.compile_sources)",
            "measured_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    for name in ("srtfs", "numpy", "numba", "llvmlite", "rocketpy"):
        try:
            info[name] = version(name)
        except PackageNotFoundError:
            pass
    return info


def peak_rss_mb() -> float:
    """This process's peak resident set so far (MB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


_COMPILED: list[bool] = []


def compile_sources() -> None:
    """Compile srtfs's own modules (``src/``) to bytecode once, as any installed srtfs has them:
    where Python may not write bytecode (``PYTHONDONTWRITEBYTECODE=1``, as in some sandboxes)
    an editable install has none, and every process would compile each srtfs module it
    imports again (≈ 0.15–0.2 s of a one-flight ``srtfs run``; docs/performance.md)."""
    if not _COMPILED:
        import compileall

        compileall.compile_dir(str(REPO / "src"), quiet=1)
        _COMPILED.append(True)


def timed_process(cmd: list[str], env: dict | None = None, cwd: str | Path | None = None) -> dict:
    """Run one whole process: wall, user and system seconds, its own peak RSS (the child is
    reaped by ``os.wait4``, so the rusage is its own), the output; raises on failure. srtfs's
    modules are compiled to bytecode first (``compile_sources``)."""
    compile_sources()
    full_env = dict(os.environ, **(env or {}))
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, env=full_env, cwd=cwd, stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)  # tell Popen it is reaped
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read(), err.read()
    got = {"wall_s": wall, "user_s": usage.ru_utime, "sys_s": usage.ru_stime,
           "peak_rss_mb": usage.ru_maxrss / 1024.0, "returncode": proc.returncode,
           "stdout": stdout, "stderr_tail": stderr[-600:]}
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited with {proc.returncode}: {stderr[-600:]}")
    return got


def repeat_process(cmd: list[str], repeats: int, env: dict | None = None, warm: int = 0,
                   cwd: str | Path | None = None) -> dict:
    """``warm`` untimed runs, then ``repeats`` timed ones: every run's figures and the medians."""
    for _ in range(warm):
        timed_process(cmd, env, cwd)
    runs = [timed_process(cmd, env, cwd) for _ in range(repeats)]
    walls = [r["wall_s"] for r in runs]
    return {"command": " ".join(_short(c) for c in cmd), "repeats": repeats,
            "wall_s": walls, "median_s": statistics.median(walls),
            "cpu_s": [r["user_s"] + r["sys_s"] for r in runs],
            "median_cpu_s": statistics.median(r["user_s"] + r["sys_s"] for r in runs),
            "peak_rss_mb": max(r["peak_rss_mb"] for r in runs),
            "stdout_last": runs[-1]["stdout"], "load_average_after": load_average()}


def _short(arg: str) -> str:
    """A command argument as a reader would type it (paths relative to the repository)."""
    for base, name in ((BIN, ".venv/bin"), (REPO, ".")):
        with contextlib.suppress(ValueError):
            rel = Path(arg).relative_to(base)
            return f"{name}/{rel}" if name != "." else str(rel)
    return arg


def below(name: str, value: float, limit: float, unit: str = "s", inclusive: bool = False) -> dict:
    """A ``value < limit`` target (``value <= limit`` if ``inclusive``): met or missed, and by how much."""
    met = value <= limit if inclusive else value < limit
    margin = (f"{limit - value:.3g} {unit} under ({100 * (1 - value / limit):.0f} % below the limit)"
              if met else f"missed by {value - limit:.3g} {unit} ({100 * (value / limit - 1):.0f} % over)")
    return {"target": name, "value": value, "limit": limit, "unit": unit, "met": met, "margin": margin}


def at_least(name: str, value: float, limit: float, unit: str = "x") -> dict:
    """A ``value >= limit`` target."""
    met = value >= limit
    margin = (f"{value / limit:.2f}x the limit" if met
              else f"missed: {value:.3g} {unit}, {100 * (1 - value / limit):.0f} % short "
                   f"(needs {limit / value:.2f}x more)")
    return {"target": name, "value": value, "limit": limit, "unit": unit, "met": met, "margin": margin}


def write_result(name: str, out: dict) -> dict:
    """``benchmarks/results/<name>.json``; prints the verdicts; returns ``out``."""
    for key, verdict in out.get("targets", {}).items():
        print(f"  target {key}: {'met' if verdict['met'] else 'MISSED'} ({verdict['margin']})",
              flush=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"{name}.json").write_text(json.dumps(out, indent=2, default=float) + "\n")
    return out


@contextlib.contextmanager
def config_file(base: Path, changes: dict | None = None, blocks: dict | None = None,
                drop: tuple[str, ...] = ()) -> Iterator[Path]:
    """A copy of the config ``base`` with dotted ``changes`` (``simulation.keep_trajectories``),
    whole top-level ``blocks`` replaced, dotted keys in ``drop`` removed; written beside
    ``base`` (its relative file paths stay valid) and removed afterwards."""
    data = yaml.safe_load(base.read_text())
    data.update(blocks or {})
    for key, value in (changes or {}).items():
        node, *path, last = [data, *key.split(".")]
        for part in path:
            node = node.setdefault(part, {})
        node[last] = value
    for key in drop:
        node, *path, last = [data, *key.split(".")]
        for part in path:
            node = node.get(part, {})
        node.pop(last, None)
    fd, name = tempfile.mkstemp(prefix=f".bench-{base.stem}-", suffix=".yaml", dir=base.parent)
    os.close(fd)
    path = Path(name)
    try:
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        yield path
    finally:
        path.unlink(missing_ok=True)


def estimated_steps(events: dict, dt_s: float, descent_dt_s: float) -> tuple[int, list]:
    """Flight-steps of a fixed-step batch estimated from its events: ⌈t_open / dt⌉ steps of
    ``dt`` up to the first canopy opening (drogue or main), then ⌈(t_land − t_open) /
    descent_dt⌉ under canopy (landing time alone over ``dt`` for a flight with no canopy).
    The kernel also ends a step at every time event (burnout, deployments); counting its
    steps in plain Python (``bench_engine.py``) puts the estimate within 0.1 % of the
    count. Returns (steps, indices of flights without a landing time)."""
    ascent, canopy, skipped = step_split(events, dt_s, descent_dt_s)
    return ascent + canopy, skipped


def step_split(events: dict, dt_s: float, descent_dt_s: float) -> tuple[int, int, list]:
    """``estimated_steps`` as (body steps of ``dt``, canopy steps of ``descent_dt``, skipped)."""
    import numpy as np

    land = np.asarray(events["landing_time_s"], float)
    opens = np.fmin(np.asarray(events["drogue_time_s"], float),
                    np.asarray(events["main_time_s"], float))
    ascent, canopy, skipped = 0, 0, []
    for k, (t_land, t_open) in enumerate(zip(land, opens, strict=True)):
        if not math.isfinite(t_land):
            skipped.append(k)
            continue
        if math.isfinite(t_open) and t_open < t_land:
            ascent += math.ceil(t_open / dt_s - 1e-9)
            canopy += math.ceil((t_land - t_open) / descent_dt_s - 1e-9)
        else:
            ascent += math.ceil(t_land / dt_s - 1e-9)
    return ascent, canopy, skipped


def disassemble(code: bytes, base: int) -> list[tuple[int, str]]:
    """(address, instruction) of x86-64 machine code that starts at address ``base``
    (``objdump`` of the raw bytes): what ``perf_kernel.py`` and ``count_kernel.py`` read the
    JIT's code with."""
    folder = Path(tempfile.mkdtemp(prefix="srtfs-code-"))
    try:
        (folder / "code.bin").write_bytes(code)
        listing = subprocess.run(["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", f"--adjust-vma={base:#x}",
                                  str(folder / "code.bin")], capture_output=True, text=True, check=False).stdout
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return [(int(m.group(1), 16), m.group(2).strip()) for m in
            (re.match(r"\s*([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*(.*)", line) for line in listing.splitlines()) if m]
