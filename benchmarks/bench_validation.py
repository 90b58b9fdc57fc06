"""Regenerate the validation table of docs/validation.md (real flights, PHYSICS.md §7).

Flies each configs/validation/*.yaml, compares it with the measured flight (the shared flight
logs through `srtfs compare --flight-log` logic when ../shared/data is present, else the
published apogee), runs the TMR-1A CD sweep, writes benchmarks/results/validation.json and
prints a markdown table. Nothing is fitted to the measurements.

    .venv/bin/python benchmarks/bench_validation.py [--flights 200] [--sweep-flights 50] [--workers W]
        [--models 5dof,planar]

Each case is flown with every model asked for (``simulation.model``; the first is the table's
and the sweep's). TMR-1A's published inputs contradict each other (docs/validation.md): its row
is marked "inputs inconsistent" whatever the numbers.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import time

import numpy as np

import srtfs
from srtfs.analysis import compare
from srtfs.analysis.stats import event_statistics
from srtfs.analysis.sweep import run_sweep
from srtfs.config import with_values
from srtfs.formats import read_flight_log
from srtfs.runner import run

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs" / "validation"
RESULTS = ROOT / "benchmarks" / "results"
SHARED_FLIGHTS = ROOT.parent / "shared" / "data" / "flights"
FT_M = 0.3048  # international foot (exact)

# Measured figures, PHYSICS.md §7 (None: not published).
CASES = (
    {"name": "bella_lui", "title": "Bella Lui (EPFL, 2020)", "apogee_m": 458.97,
     "max_speed_mps": 90.0, "max_acceleration_mps2": 58.73,
     "log": "bella_lui_2020_flight_data.csv", "earlier": "RocketPy 6-DOF + ERA5: 460.5–460.9 m"},
    {"name": "ndrt_2020", "title": "NDRT 2020 (Notre Dame)", "apogee_m": 4320 * FT_M,
     "max_speed_mps": None, "max_acceleration_mps2": None,
     "log": "ndrt_2020_flight_data.csv", "earlier": "RocketPy: 1293–1310 m"},
    {"name": "tmr1a", "title": "TMR-1A (CSTP, Nigeria)", "apogee_m": 480.0,
     "max_speed_mps": 84.0, "max_acceleration_mps2": 34.0,
     "log": None, "earlier": "Simulink 3-DOF: 508.8 m, 88.1 m/s, 36.15 m/s²",
     "note": "inputs inconsistent"},
)
TMR_CD_SWEEP = [0.31, 0.4, 0.6, 0.8, 1.0]  # the TMR-1A paper's drag-coefficient sweep
MODELS = ("5dof", "planar")


def _plain(obj):
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    return obj


def _config(name: str, model: str):
    return with_values(srtfs.load_config(CONFIGS / f"{name}.yaml"), {"simulation.model": model})


def fly_case(case: dict, flights: int, workers: int | None, model: str = MODELS[0]) -> dict:
    cfg = _config(case["name"], model)
    out = RESULTS / "validation" / f"{case['name']}_{model}.h5"
    out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    run(cfg, out, flights=flights, workers=workers, overwrite=True)
    elapsed_s = time.perf_counter() - t0
    res = srtfs.open_results(out)
    stats = event_statistics(res)["events"]
    log_path = SHARED_FLIGHTS / case["log"] if case["log"] else None
    if log_path is not None and log_path.is_file():
        cmp = compare.compare_log(res, read_flight_log(log_path))
        source = f"--flight-log ../shared/data/flights/{case['log']}"
    else:
        cmp = compare.compare_apogee(res, case["apogee_m"])
        source = f"--apogee {case['apogee_m']:.2f}"
    out_case = {
        "name": case["name"], "title": case["title"], "model": model, "flights": flights, "store": str(
            out.relative_to(ROOT)), "elapsed_s": elapsed_s,
        "succeeded": int(np.sum(np.asarray(res.status) == 0)),
        "published_apogee_m": case["apogee_m"], "compare_source": source, "compare": cmp,
        "predicted": {k: stats[k] for k in ("apogee_agl_m", "max_speed_mps",
                                            "max_acceleration_mps2") if k in stats},
        "measured": {"max_speed_mps": case["max_speed_mps"],
                     "max_acceleration_mps2": case["max_acceleration_mps2"]},
        "earlier_prediction": case["earlier"], "note": case.get("note"),
    }
    apogee = out_case["predicted"]["apogee_agl_m"]
    out_case["apogee_error_pct"] = 100 * (apogee["mean"] - cmp["measured"]) / cmp["measured"]
    return out_case


def tmr_cd_sweep(flights: int, workers: int | None, model: str = MODELS[0]) -> dict:
    cfg = _config("tmr1a", model)
    return run_sweep(cfg, {"rocket.aerodynamics.cd": TMR_CD_SWEEP}, flights=flights,
                     out=RESULTS / "validation" / "tmr1a_cd_sweep.h5", workers=workers, overwrite=True)


# What the measured TMR-1A flight implies: a flat thrust of the paper's 1.07 kN (the measured
# 34 m/s² at 24 kg is 24 · (34 + 9.81) ≈ 1.05 kN) held for a range of burn times, one nominal
# flight each (no dispersions). Not a fit: the table shows which impulse the flight is
# consistent with; the config keeps the published reconstruction.
TMR_IMPLIED_THRUST_N = 1070.0
TMR_IMPLIED_BURNS_S = (1.16, 2.0, 2.5, 3.0, 3.5)  # 1.16 s = 4.3 kg / 3.7 kg/s (Table 2)


def tmr_implied(model: str = MODELS[0]) -> list[dict]:
    import tempfile

    rows = []
    folder = pathlib.Path(tempfile.mkdtemp(prefix="srtfs-tmr1a-"))
    for burn_s in TMR_IMPLIED_BURNS_S:
        curve = folder / f"flat_{burn_s:g}s.csv"
        f = TMR_IMPLIED_THRUST_N  # 0.05 s rise, flat, 0.1 s fall: impulse F · (burn − 0.075 s)
        curve.write_text(f"time_s,thrust_n\n0.0,0.0\n0.05,{f}\n{burn_s - 0.1},{f}\n{burn_s},0.0\n")
        cfg = with_values(_config("tmr1a", model), {"motor.thrust_curve": str(curve),
                                                    "uncertainty.dispersions": {}})
        res = srtfs.simulate(cfg, flights=1, seed=1)
        ev = {k: float(res.events[k][0]) for k in ("apogee_agl_m", "max_speed_mps",
                                                   "max_acceleration_mps2")}
        impulse = TMR_IMPLIED_THRUST_N * (burn_s - 0.075)
        rows.append({"thrust_n": TMR_IMPLIED_THRUST_N, "burn_s": burn_s, "impulse_ns": impulse,
                     "isp_s_if_4_3_kg": impulse / (4.3 * 9.80665), **ev})
    return rows


# The reconstructed curves the configs flew before the measured ones (kept for this comparison).
RECONSTRUCTED = {"bella_lui": "K828FJ_reconstructed.eng", "ndrt_2020": "L1395_reconstructed.eng"}


def reconstructed(flights: int, workers: int | None, model: str = MODELS[0]) -> list[dict]:
    """Bella Lui and NDRT again with the earlier reconstructed thrust curves, same seeds."""
    rows = []
    for case in CASES:
        if case["name"] not in RECONSTRUCTED:
            continue
        motor = CONFIGS / "motors" / RECONSTRUCTED[case["name"]]
        cfg = with_values(_config(case["name"], model), {"motor.thrust_curve": str(motor)})
        out = RESULTS / "validation" / f"{case['name']}_reconstructed.h5"
        run(cfg, out, flights=flights, workers=workers, overwrite=True)
        stats = event_statistics(srtfs.open_results(out))["events"]
        apogee = stats["apogee_agl_m"]
        rows.append({"name": case["name"], "motor": motor.name, "model": model,
                     "flights": flights, "apogee_agl_m": apogee,
                     "max_acceleration_mps2": stats.get("max_acceleration_mps2"),
                     "apogee_error_pct": 100 * (apogee["mean"] - case["apogee_m"])
                     / case["apogee_m"]})
    return rows


def _pm(stats: dict | None, digits: int = 1) -> str:
    if not stats:
        return "—"
    return f"{stats['mean']:.{digits}f} ± {2 * stats['std']:.{digits}f}"


def markdown(cases: list[dict], sweep: dict | None) -> str:
    lines = [
        "| flight | model | predicted apogee (m, mean ± 2σ) | measured (m) | error | percentile | "
        "inside 2σ | predicted v_max (m/s) | measured | predicted a_max (m/s²) | measured |",
        "|---|---|---:|---:|---:|---:|:-:|---:|---:|---:|---:|",
    ]
    for c in cases:
        p, m, cmp = c["predicted"], c["measured"], c["compare"]
        lines.append(
            f"| {c['title']} | {c['model']} | {_pm(p['apogee_agl_m'])} | {cmp['measured']:.1f} | "
            f"{c['apogee_error_pct']:+.1f} % | {cmp['percentile']:.0f} | "
            f"{'yes' if cmp['within_2sigma'] else 'no'}"
            f"{' (' + c['note'] + ')' if c.get('note') else ''} | {_pm(p.get('max_speed_mps'))} | "
            f"{m['max_speed_mps'] or '—'} | {_pm(p.get('max_acceleration_mps2'))} | "
            f"{m['max_acceleration_mps2'] or '—'} |")
    if sweep:
        lines += ["", "| TMR-1A CD | apogee (m, mean ± 2σ) | error vs 480 m |", "|---:|---:|---:|"]
        for point in sweep["points"]:
            a = point["apogee_agl_m"]
            lines.append(f"| {point['vary']['rocket.aerodynamics.cd']:g} | "
                         f"{a['mean']:.0f} ± {2 * a['std']:.0f} | "
                         f"{100 * (a['mean'] - 480.0) / 480.0:+.0f} % |")
    return "\n".join(lines)


def markdown_implied(rows: list[dict]) -> str:
    lines = ["| TMR-1A flat thrust (N) | burn (s) | impulse (N·s) | Isp if 4.3 kg burn (s) | "
             "apogee (m) | v_max (m/s) | a_max (m/s²) |", "|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['thrust_n']:.0f} | {r['burn_s']:g} | {r['impulse_ns']:.0f} | "
                     f"{r['isp_s_if_4_3_kg']:.0f} | {r['apogee_agl_m']:.0f} | "
                     f"{r['max_speed_mps']:.1f} | {r['max_acceleration_mps2']:.1f} |")
    lines.append("| measured | | | | 480 | 84 | 34 |")
    return "\n".join(lines)


def main(flights: int = 200, sweep_flights: int = 50, workers: int | None = None,
         models: tuple[str, ...] = MODELS) -> dict:
    """Fly the validation cases (each model) and the TMR-1A CD sweep (the first model); write
    and return the table's data."""
    cases = [fly_case(c, flights, workers, model) for c in CASES for model in models]
    sweep = tmr_cd_sweep(sweep_flights, workers, models[0]) if sweep_flights > 0 else None
    implied = tmr_implied(models[0])
    rebuilt = reconstructed(flights, workers, models[0])
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / "validation.json"
    result = _plain({"cases": cases, "models": list(models), "tmr1a_cd_sweep": sweep,
                     "tmr1a_implied_by_the_flight": implied, "reconstructed_motors": rebuilt,
                     "srtfs_version": srtfs.__version__})
    path.write_text(json.dumps(result, indent=2) + "\n")
    print(markdown(cases, sweep))
    print()
    print(markdown_implied(implied))
    for r in rebuilt:
        print(f"{r['name']} with {r['motor']}: apogee {_pm(r['apogee_agl_m'])} m "
              f"({r['apogee_error_pct']:+.1f} %), a_max {_pm(r['max_acceleration_mps2'])} m/s²")
    print(f"\nwrote {path.relative_to(ROOT)}")
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=200)
    parser.add_argument("--sweep-flights", type=int, default=50)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--models", default=",".join(MODELS),
                        help="comma-separated simulation.model values (first: the sweep's)")
    args = parser.parse_args()
    main(args.flights, args.sweep_flights, args.workers, tuple(args.models.split(",")))
