"""The kernel's CPU per step, this checkout's ``src`` against another's, in one process.

This machine's speed drifts by tens of percent within minutes, so two kernels are only
compared by flying them in turn, a fraction of a second each, many times over. The other
checkout's package is copied under the name ``srtfs_before`` (its imports renamed) so both
kernels live in one process; each round flies the same flights (one chunk of a config, one
thread) with one version, then the other (the order alternating), and the ratio of each
round's CPU times is one paired sample. The median of those ratios is the change; the minima
of each version's times are printed beside it. Both engines are compiled afresh in this
process, into an empty cache folder (a minute or so each): with one side loaded from numba's
cache and the other compiled in the process, one checkout against itself (an A/A run) gave
1.08 (Calisto) and 1.05 (the example); with both compiled here, 1.003 and 1.000.

    git worktree add /tmp/before <commit>
    .venv/bin/python benchmarks/ab_kernel.py --before /tmp/before/src [--rounds 30] [--flights 40]

Writes ``results/ab_kernel.json``.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from common import CALISTO, EXAMPLE, REPO, machine, write_result
from kernelrun import flyer

NAME = re.compile(r"\bsrtfs(?=[.\s]|$)", re.M)


def _renamed_copy(src: Path) -> Path:
    """``src/srtfs`` copied to a temporary folder as the package ``srtfs_before``."""
    folder = Path(tempfile.mkdtemp(prefix="srtfs-ab-"))
    target = folder / "srtfs_before"
    shutil.copytree(src / "srtfs", target, ignore=shutil.ignore_patterns("__pycache__"))
    for path in target.rglob("*.py"):
        text = path.read_text()
        path.write_text(NAME.sub("srtfs_before", text))
    return folder


def main(before: str, rounds: int = 30, flights: int = 40, configs: tuple[Path, ...] = (CALISTO, EXAMPLE)) -> dict:
    copy = _renamed_copy(Path(before).resolve())
    os.environ["NUMBA_CACHE_DIR"] = str(copy / "numba-cache")  # both compiled here (see above)
    sys.path.insert(0, str(copy))
    sys.path.insert(0, str(REPO / "src"))
    summary, runs = {}, {}
    try:
        for config in configs:
            fly = {"this": flyer(str(config), flights, 7, 20), "before": flyer(str(config), flights, 7, 20, "srtfs_before")}
            for name, f in fly.items():  # compile (or load) and warm up each engine
                t0 = time.perf_counter()
                f()
                print(f"  {config.name:14s} {name:6s} first call (compile or cache load) {time.perf_counter() - t0:.1f} s",
                      flush=True)
            times = {"this": [], "before": []}
            steps = {}
            for r in range(rounds):
                for name in (("this", "before") if r % 2 == 0 else ("before", "this")):
                    cpu, steps[name], _ = fly[name]()
                    times[name].append(cpu)
            if steps["this"] != steps["before"]:
                print(f"  note: {config.name}: the versions take {steps['this']} and {steps['before']} steps")
            ns = {k: [1e9 * t / steps[k] for t in v] for k, v in times.items()}
            ratios = [a / b for a, b in zip(ns["this"], ns["before"], strict=True)]
            row = {"this_min_ns": min(ns["this"]), "before_min_ns": min(ns["before"]),
                   "this_median_ns": statistics.median(ns["this"]), "before_median_ns": statistics.median(ns["before"]),
                   "median_paired_ratio": statistics.median(ratios),
                   "paired_ratio_quartiles": [float(q) for q in np.percentile(ratios, [25, 75])],
                   "steps": steps}
            summary[config.name], runs[config.name] = row, ns
            print(f"  {config.name:14s} this/before {row['median_paired_ratio']:.3f} (median of {rounds} paired rounds, "
                  f"quartiles {row['paired_ratio_quartiles'][0]:.3f}-{row['paired_ratio_quartiles'][1]:.3f}); "
                  f"min {row['before_min_ns']:.0f} -> {row['this_min_ns']:.0f} ns/step", flush=True)
    finally:
        shutil.rmtree(copy, ignore_errors=True)
    out = {"benchmark": "ab_kernel", "machine": machine(), "before": str(Path(before).resolve()),
           "command": f".venv/bin/python benchmarks/ab_kernel.py --before {before} --rounds {rounds} --flights {flights}",
           "flights": flights, "rounds": rounds, "ns_per_step": runs, "summary": summary}
    return write_result("ab_kernel", out)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--before", required=True, help="the other checkout's src folder")
    parser.add_argument("--rounds", type=int, default=30, help="paired rounds per config")
    parser.add_argument("--flights", type=int, default=40, help="flights per round")
    args = parser.parse_args()
    main(args.before, args.rounds, args.flights)
