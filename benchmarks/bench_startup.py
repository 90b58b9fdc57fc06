"""The fixed cost of whole ``srtfs`` processes and of one ``srtfs.simulate`` batch (issue #9).

Whole processes, warm engine cache, srtfs's bytecode compiled (``common.compile_sources``):

* ``srtfs --help`` and ``srtfs stats STORE`` (no flight: imports and exit);
* ``srtfs run benchmarks/configs/calisto.yaml --flights 1 --workers 1 -q``: target < 1.5 s;
* ``srtfs run configs/example.yaml --flights 100 --workers 1 -q`` (1,000 kept): target < 2.5 s.

Every run records the CPU the rest of the machine used meanwhile (Linux ``/proc/stat``): the
figures are given over every run and over the runs during which nothing else ran
("uncontended": others' CPU under 0.05 s + 3 % of the run). With ``--before SRC`` (the ``src`` folder of
another checkout, e.g. ``git worktree add /tmp/old <commit>``), each case is also run with that
source on ``PYTHONPATH``, interleaved with this one, so both are timed under the same load.
Also: where a one-flight process's time goes (``process_parts.py``, medians) and what one
``simulate`` batch costs beyond its flights (``bench_montecarlo._batch_cost``), for both.
Writes ``benchmarks/results/startup.json``.

    .venv/bin/python benchmarks/bench_startup.py [--repeats 7] [--before /tmp/old/src]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import (  # benchmarks/common.py (this folder is on sys.path)
    BIN,
    CALISTO,
    EXAMPLE,
    HERE,
    REPO,
    SRTFS,
    below,
    compile_sources,
    config_file,
    load_average,
    machine,
    write_result,
)

LIMITS = {"run_1_flight": 1.5, "run_100_flights": 2.5}
# A run is uncontended when the rest of the machine used less CPU meanwhile than this (s) plus
# this share of its wall time (/proc/stat counts in clock ticks of 10 ms).
UNCONTENDED_S, UNCONTENDED_SHARE = 0.05, 0.03


def _busy_s() -> float:
    """CPU seconds the whole machine has spent busy (user, system, ...: all but idle)."""
    try:
        fields = [int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except OSError:
        return float("nan")
    return (sum(fields) - fields[3] - fields[4]) / os.sysconf("SC_CLK_TCK")


def _command(args: list[str], before: Path | None) -> tuple[list[str], dict]:
    if before is None:
        return [SRTFS, *args], {}
    code = "import sys; from srtfs.cli import main; sys.argv[0] = 'srtfs'; sys.exit(main())"
    return [str(BIN / "python"), "-c", code, *args], {"PYTHONPATH": str(before)}


def _run(cmd: list[str], env: dict) -> dict:
    busy0, t0 = _busy_s(), time.perf_counter()
    proc = subprocess.Popen(cmd, env=dict(os.environ, **env), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    own = usage.ru_utime + usage.ru_stime
    if os.waitstatus_to_exitcode(status):
        raise RuntimeError(f"{' '.join(cmd)} failed: {proc.stderr.read().decode()[-400:]}")
    proc.stderr.close()
    return {"wall_s": wall, "cpu_s": own, "others_cpu_s": max(0.0, _busy_s() - busy0 - own)}


def _summary(runs: list[dict]) -> dict:
    quiet = [r for r in runs if r["others_cpu_s"] < UNCONTENDED_S + UNCONTENDED_SHARE * r["wall_s"]]
    out = {"runs": runs, "min_s": min(r["wall_s"] for r in runs),
           "median_s": statistics.median(r["wall_s"] for r in runs),
           "median_cpu_s": statistics.median(r["cpu_s"] for r in runs), "uncontended_runs": len(quiet)}
    if quiet:
        out["uncontended_median_s"] = statistics.median(r["wall_s"] for r in quiet)
    return out


def _parts(before: Path | None, repeats: int) -> dict:
    env = dict(os.environ, **({"PYTHONPATH": str(before)} if before else {}))
    runs = [json.loads(subprocess.run([str(BIN / "python"), str(HERE / "process_parts.py"), str(CALISTO)],
                                      env=env, capture_output=True, text=True, check=True).stdout)
            for _ in range(repeats)]
    return {k: statistics.median(r[k] for r in runs) for k in runs[0]}


def _batch_cost(before: Path | None) -> dict:
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); from bench_montecarlo import _batch_cost; "
            "print(json.dumps(_batch_cost(sys.argv[2])))")
    env = dict(os.environ, **({"PYTHONPATH": str(before)} if before else {}))
    done = subprocess.run([str(BIN / "python"), "-c", code, str(HERE), str(EXAMPLE)], env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(repeats: int = 7, before: str | None = None) -> dict:
    compile_sources()
    old = Path(before).resolve() if before else None
    if old is not None:
        import compileall

        compileall.compile_dir(str(old), quiet=1)
    versions = {"this": None, **({"before": old} if old else {})}
    out = {"benchmark": "startup", "machine": machine(), "before_src": str(old) if old else None,
           "command": ".venv/bin/python benchmarks/bench_startup.py" + (f" --repeats {repeats}")
           + (f" --before {old}" if old else "")}
    with config_file(EXAMPLE, {"simulation.keep_trajectories": 1000}) as cfg, \
            tempfile.TemporaryDirectory(prefix="srtfs-bench-") as tmp:
        store = Path(tmp) / "stats.h5"
        subprocess.run([SRTFS, "run", str(cfg), "--flights", "100", "-q", "-o", str(store)], check=True)
        cases = {
            "help": ["--help"],
            "stats": ["stats", str(store)],
            "run_1_flight": ["run", str(CALISTO), "--flights", "1", "--workers", "1", "-q", "-o",
                             str(Path(tmp) / "one.h5"), "--overwrite"],
            "run_100_flights": ["run", str(cfg), "--flights", "100", "--workers", "1", "-q", "-o",
                                str(Path(tmp) / "hundred.h5"), "--overwrite"],
        }
        runs: dict[str, dict[str, list]] = {v: {c: [] for c in cases} for v in versions}
        for name, args in cases.items():
            print(f"  {name} x{repeats} ({', '.join(versions)}) ...", flush=True)
            for src in versions.values():
                _run(*_command(args, src))  # untimed: caches warm
            for _ in range(repeats):
                for v, src in versions.items():
                    runs[v][name].append(_run(*_command(args, src)))
    names = {str(cfg): "configs/example.yaml (keep_trajectories 1000)", str(store): "STORE.h5",
             tmp: "TMP", str(REPO) + "/": ""}
    out["cases"] = {}
    for name, args in cases.items():
        text = "srtfs " + " ".join(args)
        for path, short in names.items():
            text = text.replace(path, short)
        out["cases"][name] = text
    out["results"] = {v: {c: _summary(r) for c, r in per.items()} for v, per in runs.items()}
    for v, src in versions.items():
        out["results"][v]["process_parts"] = _parts(src, 5)
        out["results"][v]["simulate_batch_cost"] = _batch_cost(src)
    out["load_average_after"] = load_average()
    this = out["results"]["this"]
    for v, per in out["results"].items():
        for c in cases:
            s = per[c]
            print(f"  {v:6s} {c:16s} min {s['min_s']:.3f} s  median {s['median_s']:.3f} s  "
                  f"uncontended median {s.get('uncontended_median_s', float('nan')):.3f} s "
                  f"({s['uncontended_runs']} of {repeats})", flush=True)
        print(f"  {v:6s} one simulate batch beyond its flight: "
              f"{1000 * per['simulate_batch_cost']['fixed_cost_per_batch_s']:.0f} ms", flush=True)
    out["targets"] = {
        "run_1_flight_under_1.5s": below("one flight, whole srtfs run process < 1.5 s",
                                         this["run_1_flight"]["median_s"], LIMITS["run_1_flight"]),
        "run_100_flights_under_2.5s": below("100 flights, one worker, whole process < 2.5 s",
                                            this["run_100_flights"]["median_s"], LIMITS["run_100_flights"]),
    }
    return write_result("startup", out)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="timed runs of each case")
    parser.add_argument("--before", help="src folder of another checkout, timed alongside")
    args = parser.parse_args()
    main(args.repeats, args.before)
    sys.exit(0)
