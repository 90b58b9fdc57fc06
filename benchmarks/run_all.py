"""Run every ``benchmarks/bench_*.py`` and print a short table (``make bench``).

Each benchmark module exposes ``main()``, which writes its JSON under ``benchmarks/results/``
and returns the same dict. Extra arguments (``--full``, ``--quick``) are passed to the
benchmarks whose ``main`` takes them.

    .venv/bin/python benchmarks/run_all.py [--full] [--quick]
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _load(path: Path):
    """Import a benchmark by module name (its worker processes import it the same way)."""
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    return importlib.import_module(path.stem)


def _rows(name: str, result: dict) -> list[str]:
    """Table lines for a result: its ``results`` rows (flights, time, speed, memory), its
    ``targets`` verdicts, or, for another layout, its top-level numbers."""
    if "skipped" in result:
        return [f"{name:<12} skipped: {result['skipped']}"]
    lines = []
    for r in result.get("results", []):
        if not isinstance(r, dict) or "flights_per_s" not in r:
            continue
        what = f"{r.get('flights', '?'):>7} flights"
        if "workers" in r:
            what += f", {r['workers']} worker(s)"
        elif "threads" in r:
            what += f", {r['threads']} thread(s)"
        if "case" in r:
            what = f"{r['case']}: {what.strip()}"
        secs = r.get("median_s", r.get("seconds", float("nan")))
        rss = max(r.get("peak_rss_mb", 0.0), r.get("main_rss_mb", 0.0), r.get("worker_rss_mb", 0.0))
        lines.append(f"{name:<12} {what:<44} {secs:9.2f} s {r['flights_per_s']:9.1f} /s {rss:8.0f} MB")
    for target, verdict in result.get("targets", {}).items():
        lines.append(f"{name:<12} target {target}: {'met' if verdict['met'] else 'MISSED'} "
                     f"({verdict['margin']})")
    if not lines:
        for key, value in result.items():
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                lines.append(f"{name:<12} {key}: {value:.4g}")
            elif isinstance(value, dict) and "flights_per_s" in value:
                lines.append(f"{name:<12} {key}: {value['flights_per_s']:.1f} flights/s")
    return lines


def main(full: bool = False, quick: bool = False) -> dict:
    results = {}
    for path in sorted(HERE.glob("bench_*.py")):
        print(f"{path.name}:", flush=True)
        module = _load(path)
        params = inspect.signature(module.main).parameters
        kwargs = {k: v for k, v in (("full", full), ("quick", quick)) if k in params}
        results[path.stem] = module.main(**kwargs)
    print()
    print(f"{'benchmark':<12} {'case':<44} {'time':>11} {'speed':>12} {'peak RSS':>11}")
    for name, result in results.items():
        for line in _rows(name.removeprefix("bench_"), result):
            print(line)
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true",
                        help="the long cases too (100,000 flights, make run on a fresh copy)")
    parser.add_argument("--quick", action="store_true", help="the short engine sizes only")
    args = parser.parse_args()
    main(args.full, args.quick)
