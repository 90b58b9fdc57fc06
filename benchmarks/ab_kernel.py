"""The kernel's CPU per step, this checkout's ``src`` against another's, interleaved.

On a machine whose speed drifts by tens of percent between runs minutes apart, a change to
the kernel is only measured by flying both versions alternately, each in a fresh process
(``kernelrun.fly_paths``: one chunk of a config, one thread, after a one-flight warm-up), and
comparing their minima and medians. The other checkout's engine compiles on its first run
(its own cache folder: the digest covers its sources).

    git worktree add /tmp/before <commit>
    .venv/bin/python benchmarks/ab_kernel.py --before /tmp/before/src [--repeats 6] [--flights 300]

Writes ``results/ab_kernel.json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

from common import CALISTO, EXAMPLE, HERE, REPO, machine, write_result

CODE = ("import json, sys; sys.path.insert(0, sys.argv[3]); import kernelrun; "
        "print(json.dumps(kernelrun.fly_paths(sys.argv[1], int(sys.argv[2]), 7)))")


def _fly(src: Path, config: Path, flights: int) -> dict:
    """One fresh process flying ``flights`` of ``config`` with the srtfs of ``src``."""
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(src), "HOME": str(Path.home())}
    out = subprocess.run([sys.executable, "-c", CODE, str(config), str(flights), str(HERE)],
                         capture_output=True, text=True, env=env, check=False)
    if out.returncode:
        raise SystemExit(f"ab_kernel: {src} on {config.name} failed: {out.stderr.strip().splitlines()[-1]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(before: str, repeats: int = 6, flights: int = 300, configs: tuple[Path, ...] = (CALISTO, EXAMPLE)) -> dict:
    trees = {"before": Path(before).resolve(), "this": REPO / "src"}
    for src in trees.values():  # compile (or load) each engine before timing
        _fly(src, configs[0], 1)
    runs = {c.name: {t: [] for t in trees} for c in configs}
    for r in range(repeats):
        order = list(trees) if r % 2 == 0 else list(trees)[::-1]
        for c in configs:
            for t in order:
                ns = 1000.0 * _fly(trees[t], c, flights)["us_per_step"]
                runs[c.name][t].append(ns)
                print(f"  {r} {c.name:14s} {t:6s} {ns:6.0f} ns/step", flush=True)
    summary = {}
    for name, by in runs.items():
        row = {t: {"min_ns": min(v), "median_ns": statistics.median(v)} for t, v in by.items()}
        row["this_over_before_min"] = row["this"]["min_ns"] / row["before"]["min_ns"]
        row["this_over_before_median"] = row["this"]["median_ns"] / row["before"]["median_ns"]
        summary[name] = row
        print(f"  {name:14s} before {row['before']['min_ns']:.0f} / {row['before']['median_ns']:.0f}, "
              f"this {row['this']['min_ns']:.0f} / {row['this']['median_ns']:.0f} ns/step (min / median); "
              f"this/before {row['this_over_before_min']:.3f} / {row['this_over_before_median']:.3f}")
    out = {"benchmark": "ab_kernel", "machine": machine(), "before": str(trees["before"]),
           "command": f".venv/bin/python benchmarks/ab_kernel.py --before {before} --repeats {repeats} "
                      f"--flights {flights}",
           "flights": flights, "repeats": repeats, "runs_ns_per_step": runs, "summary": summary}
    return write_result("ab_kernel", out)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--before", required=True, help="the other checkout's src folder")
    parser.add_argument("--repeats", type=int, default=6, help="runs of each version and config")
    parser.add_argument("--flights", type=int, default=300, help="flights per run")
    args = parser.parse_args()
    main(args.before, args.repeats, args.flights)
