"""The first-ever run: the engine compiled into an empty cache, and ``make run`` on a fresh copy.

* ``srtfs run benchmarks/configs/calisto.yaml --flights 1 --workers 1`` with ``NUMBA_CACHE_DIR``
  pointed at a new empty folder (the engine's cache folder ``srtfs-engine-<digest>`` is made
  inside it): the cold process, then the same command twice more on the now-filled cache.
  The compile time is the cold run minus the median warm run; the cache's size is reported.
* ``--full``: ``make run`` in a fresh export of this commit (``git archive HEAD``): a new
  virtual environment, the install, an empty engine cache, then the example's 500 flights,
  ``srtfs cep`` and ``srtfs plot``. Target < 2 minutes. pip's download cache is this machine's
  as it is (a first install on a new machine also downloads the wheels).

Writes ``benchmarks/results/compile.json``.

    .venv/bin/python benchmarks/bench_compile.py [--full]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import tempfile
from pathlib import Path

from common import (  # benchmarks/common.py (this folder is on sys.path)
    CALISTO,
    REPO,
    SRTFS,
    below,
    machine,
    timed_process,
    write_result,
)

MAKE_RUN_LIMIT_S = 120.0


def _size_mb(folder: Path) -> float:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) / 1e6


def cold_and_warm(warm_runs: int = 2) -> dict:
    """One ``srtfs run`` into an empty cache, then ``warm_runs`` on the filled one."""
    cache = Path(tempfile.mkdtemp(prefix="srtfs-numba-cache-"))
    out = Path(tempfile.mkdtemp(prefix="srtfs-bench-")) / "one.h5"
    cmd = [SRTFS, "run", str(CALISTO), "--flights", "1", "--workers", "1", "-o", str(out), "--overwrite"]
    env = {"NUMBA_CACHE_DIR": str(cache)}
    try:
        cold = timed_process(cmd, env)
        warm = [timed_process(cmd, env) for _ in range(warm_runs)]
        folders = [p for p in cache.iterdir() if p.is_dir()]
        size = _size_mb(cache)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        shutil.rmtree(out.parent, ignore_errors=True)
    warm_s = statistics.median(w["wall_s"] for w in warm)
    notice = [line for line in (cold["stdout"] + cold["stderr_tail"]).splitlines() if "compil" in line.lower()]
    return {"command": f"NUMBA_CACHE_DIR=<empty folder> .venv/bin/srtfs run {CALISTO.relative_to(REPO)} "
                       "--flights 1 --workers 1",
            "cold_s": cold["wall_s"], "cold_cpu_s": cold["user_s"] + cold["sys_s"],
            "cold_peak_rss_mb": cold["peak_rss_mb"], "warm_s": [w["wall_s"] for w in warm],
            "warm_median_s": warm_s, "compile_s": cold["wall_s"] - warm_s,
            "cache_folders": [p.name for p in folders], "cache_mb": size, "compile_notice": notice}


def make_run() -> dict:
    """``make run`` in a fresh export of HEAD (new venv, install, empty engine cache)."""
    work = Path(tempfile.mkdtemp(prefix="srtfs-fresh-"))
    cache = work / "numba-cache"
    try:
        archive = subprocess.run(["git", "-C", str(REPO), "archive", "HEAD"], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(work)], input=archive, check=True)
        commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], check=True,
                                capture_output=True, text=True).stdout.strip()
        got = timed_process(["make", "run"], {"NUMBA_CACHE_DIR": str(cache)}, cwd=work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {"command": f"git archive HEAD ({commit}) into an empty folder; NUMBA_CACHE_DIR=<empty> make run",
            "wall_s": got["wall_s"], "cpu_s": got["user_s"] + got["sys_s"], "peak_rss_mb": got["peak_rss_mb"],
            "stdout_tail": got["stdout"][-1500:]}


def main(full: bool = False) -> dict:
    out = {"benchmark": "compile", "machine": machine(),
           "command": ".venv/bin/python benchmarks/bench_compile.py" + (" --full" if full else "")}
    print("  srtfs run into an empty engine cache ...", flush=True)
    out["first_run"] = first = cold_and_warm()
    print(f"  cold {first['cold_s']:.1f} s, warm {first['warm_median_s']:.2f} s: compile ≈ "
          f"{first['compile_s']:.1f} s; cache {first['cache_mb']:.1f} MB", flush=True)
    out["results"] = [{"case": "first run (compile)", "flights": 1, "median_s": first["cold_s"],
                       "flights_per_s": 1 / first["cold_s"], "peak_rss_mb": first["cold_peak_rss_mb"]}]
    out["targets"] = {}
    if full:
        print("  make run on a fresh copy (venv, install, compile, 500 flights) ...", flush=True)
        out["make_run_fresh"] = fresh = make_run()
        print(f"  make run: {fresh['wall_s']:.1f} s", flush=True)
        out["targets"]["make_run_fresh_under_2min"] = below(
            "make run on a fresh machine, install included < 2 min", fresh["wall_s"], MAKE_RUN_LIMIT_S)
    return write_result("compile", out)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="also make run on a fresh copy (long)")
    main(parser.parse_args().full)
