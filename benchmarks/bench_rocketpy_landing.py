"""Landing zone against RocketPy: Calisto in a cross wind, and a dispersed-wind-direction batch.

Two comparisons of RocketPy's "Calisto" (6-DOF) with srtfs's two ascent models
(``simulation.model: 5dof`` and ``planar``), the rocket and site of
``bench_rocketpy_calisto.py`` (rail 5.2 m at 85° toward north):

0. **In plane.** Calm and the 5 m/s head wind of ``bench_rocketpy_calisto.py``, nominal
   flights, both srtfs models (target: apogee within 1 % of RocketPy's).
1. **Cross wind.** A constant 8 m/s wind from the east (across the rail's plane): one nominal
   flight in each. Targets (issue #10): apogee within 2 % of RocketPy's and the landing point
   within 10 % of RocketPy's drift distance (its landing point's distance from the pad). A
   like-for-like diagnostic removes the known, documented differences (RocketPy's lever-arm
   sign, issue #1186; Earth rotation; parachute drag areas and main opening altitude), as in
   docs/validation-rocketpy.md.
2. **Monte Carlo.** ``--flights`` flights (default 200) at 8 m/s, the wind direction drawn
   normal about east (from 90°, σ ``--sigma-deg``, default 30°), nothing else dispersed. srtfs
   draws the directions (its ``params/wind.direction``, the same seed for both models);
   RocketPy flies one ``Flight`` per drawn direction, so the three batches have the same inputs
   flight by flight. Mean landing point, CEP50/CEP90 about it, 1-σ ellipse axes and bearing
   (``srtfs.analysis.cep``, the same functions for all three).

Writes ``benchmarks/results/rocketpy_landing.json``. Skips with a message when RocketPy or the
shared data folder is absent. RocketPy's batch takes a few minutes (≈ 1 s per flight).

    .venv/bin/python benchmarks/bench_rocketpy_landing.py [--flights 200] [--sigma-deg 30]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import bench_rocketpy_calisto as calisto  # noqa: E402  (the shared Calisto definitions)

RESULTS = HERE / "results"
WIND_MPS = 8.0
WIND_FROM_DEG = 90.0  # from the east: blows toward the west, across the rail's plane
MODELS = ("5dof", "planar")
APOGEE_TARGET_PCT = 2.0
LANDING_TARGET_PCT_OF_DRIFT = 10.0
SEED = 2026


def _wind_components(speed_mps: float, from_deg: float) -> tuple[float, float]:
    """(east, north) components of a wind blowing *from* the compass bearing ``from_deg``."""
    rad = math.radians(from_deg)
    return -speed_mps * math.sin(rad), -speed_mps * math.cos(rad)


def fly_rocketpy(from_deg: float, *, lever_arm_fix: bool = False,
                 earth_rotation: bool = True) -> dict:
    """One RocketPy Calisto flight in a constant wind of WIND_MPS from ``from_deg``."""
    from rocketpy import Flight

    u, v = _wind_components(WIND_MPS, from_deg)
    parts = calisto.rocketpy_calisto(lever_arm_fix=lever_arm_fix, earth_rotation=earth_rotation,
                                     wind_east_mps=u)
    if v:
        parts["env"].set_atmospheric_model(type="custom_atmosphere", wind_u=u, wind_v=v)
    flight = Flight(rocket=parts["rocket"], environment=parts["env"], **calisto.RAIL)
    return calisto.rocketpy_metrics(flight)


def srtfs_config(model: str, overrides: dict | None = None):
    from srtfs.config import with_values

    values = {"wind.speed": WIND_MPS, "wind.direction": WIND_FROM_DEG, "simulation.model": model,
              **(overrides or {})}
    return with_values(calisto.srtfs_config(), values)


def fly_srtfs(model: str, overrides: dict | None = None) -> dict:
    import srtfs

    res = srtfs.simulate(srtfs_config(model, overrides), flights=1, workers=1)
    return {key: float(res.events[key][0]) for key, _, _ in calisto.METRICS}


def _verdict(sr: dict, rp: dict) -> dict:
    drift_m = math.hypot(rp["landing_east_m"], rp["landing_north_m"])
    apart_m = math.hypot(sr["landing_east_m"] - rp["landing_east_m"],
                         sr["landing_north_m"] - rp["landing_north_m"])
    apogee_pct = 100.0 * (sr["apogee_agl_m"] / rp["apogee_agl_m"] - 1.0)
    return {
        "apogee_diff_pct": apogee_pct, "landing_apart_m": apart_m,
        "rocketpy_drift_m": drift_m, "landing_apart_pct_of_drift": 100.0 * apart_m / drift_m,
        "apogee_within_target": abs(apogee_pct) <= APOGEE_TARGET_PCT,
        "landing_within_target": 100.0 * apart_m / drift_m <= LANDING_TARGET_PCT_OF_DRIFT,
    }


def in_plane() -> dict:
    """Calm and the 5 m/s head wind (bench_rocketpy_calisto's cases) with both srtfs models:
    apogee and landing point beside RocketPy's (target: apogee within 1 %)."""
    out = {}
    for name, wind in calisto.CASES.items():
        rp = calisto.fly_rocketpy(wind)[0]
        case = {"wind_from_rail_heading_mps": wind, "rocketpy": rp, "srtfs": {}}
        for model in MODELS:
            sr = calisto.fly_srtfs(wind, {"simulation.model": model})[0]
            case["srtfs"][model] = {"nominal": sr, "vs_rocketpy": _verdict(sr, rp)}
        out[name] = case
        print(f"  in plane: {name} done", flush=True)
    return out


def cross_wind() -> dict:
    """The nominal cross-wind flight in RocketPy and both srtfs models, with the diagnostics:
    each known difference removed alone, then all together (like for like)."""
    rp = fly_rocketpy(WIND_FROM_DEG)
    rp_like = fly_rocketpy(WIND_FROM_DEG, lever_arm_fix=True, earth_rotation=False)
    rp_arm = fly_rocketpy(WIND_FROM_DEG, lever_arm_fix=True)
    rp_flat = fly_rocketpy(WIND_FROM_DEG, earth_rotation=False)
    chutes = calisto._srtfs_parachute_overrides(rp_like)
    out = {"wind_mps": WIND_MPS, "wind_from_deg": WIND_FROM_DEG, "rocketpy": rp,
           "rocketpy_like_for_like": rp_like, "rocketpy_lever_arm_fixed": rp_arm,
           "rocketpy_no_earth_rotation": rp_flat, "srtfs": {}}
    for model in MODELS:
        sr = fly_srtfs(model)
        sr_like = fly_srtfs(model, chutes)
        out["srtfs"][model] = {
            "nominal": sr, "vs_rocketpy": _verdict(sr, rp), "like_for_like": sr_like,
            "like_for_like_vs_rocketpy": _verdict(sr_like, rp_like),
            "diagnostics_vs_rocketpy": {
                "rocketpy_lever_arm_fixed": _verdict(sr, rp_arm),
                "rocketpy_no_earth_rotation": _verdict(sr, rp_flat),
                "srtfs_parachutes_as_rocketpy": _verdict(fly_srtfs(model, chutes), rp)}}
        print(f"  cross wind: {model} done", flush=True)
    return out


def zone(east, north) -> dict:
    """Mean landing point, CEP50/CEP90 and the 1-σ ellipse of a set of landing points."""
    import numpy as np

    from srtfs.analysis.cep import cep, dispersion_ellipses

    east, north = np.asarray(east, float), np.asarray(north, float)
    c = cep(east, north, levels=(50.0, 90.0))
    ell = dispersion_ellipses(east, north, sigmas=(1.0,))[0]
    return {"landings": int(np.sum(np.isfinite(east) & np.isfinite(north))),
            "mean_east_m": c["mean_landing"]["east_m"], "mean_north_m": c["mean_landing"]["north_m"],
            "cep50_m": c["cep_m"]["50"], "cep90_m": c["cep_m"]["90"],
            "semi_major_1sigma_m": ell["semi_major_m"], "semi_minor_1sigma_m": ell["semi_minor_m"],
            "bearing_deg": ell["orientation_deg"]}


def _batch_srtfs(model: str, flights: int, disp: dict, overrides: dict | None = None):
    import numpy as np

    import srtfs

    t0 = time.perf_counter()
    res = srtfs.simulate(srtfs_config(model, {**disp, **(overrides or {})}), flights=flights,
                         seed=SEED, workers=1)
    wall = time.perf_counter() - t0
    ok = np.asarray(res.status) == 0
    east = np.where(ok, res.events["landing_east_m"], np.nan)
    north = np.where(ok, res.events["landing_north_m"], np.nan)
    apogee = np.asarray(res.events["apogee_agl_m"], float)[ok]
    drawn = np.asarray(res.params["wind.direction"], float)
    return drawn, {**zone(east, north), "wall_s": wall, "apogee_mean_m": float(apogee.mean()),
                   "landing_east_m": east.tolist(), "landing_north_m": north.tolist()}


def _batch_rocketpy(directions, **variant) -> dict:
    import numpy as np

    e, n, apo = [], [], []
    t0 = time.perf_counter()
    for i, d in enumerate(directions):
        m = fly_rocketpy(float(d), **variant)
        e.append(m["landing_east_m"])
        n.append(m["landing_north_m"])
        apo.append(m["apogee_agl_m"])
        if (i + 1) % 50 == 0:
            print(f"  monte carlo: RocketPy {i + 1}/{len(directions)}", flush=True)
    return {**zone(e, n), "wall_s": time.perf_counter() - t0, "apogee_mean_m": float(np.mean(apo)),
            "landing_east_m": e, "landing_north_m": n}


def _paired(sr: dict, rp: dict) -> dict:
    import numpy as np

    gap = np.hypot(np.asarray(sr["landing_east_m"]) - np.asarray(rp["landing_east_m"]),
                   np.asarray(sr["landing_north_m"]) - np.asarray(rp["landing_north_m"]))
    return {"median": float(np.nanmedian(gap)), "max": float(np.nanmax(gap))}


def monte_carlo(flights: int, sigma_deg: float, like_for_like: bool = True) -> dict:
    """``flights`` flights with the wind direction drawn normal about WIND_FROM_DEG; with
    ``like_for_like`` the same draws again with the known differences removed (RocketPy's lever
    arm fixed and Earth rotation off, srtfs's parachutes as RocketPy's)."""
    import numpy as np

    disp = {"uncertainty.dispersions": {
        "wind.direction": {"distribution": "normal", "sigma": f"{sigma_deg} deg"}}}
    out = {"flights": flights, "wind_mps": WIND_MPS, "wind_from_mean_deg": WIND_FROM_DEG,
           "wind_from_sigma_deg": sigma_deg, "seed": SEED, "srtfs": {}}
    directions = None
    for model in MODELS:
        drawn, out["srtfs"][model] = _batch_srtfs(model, flights, disp)
        if directions is None:
            directions = drawn
        elif not np.allclose(drawn, directions):
            raise RuntimeError("the two srtfs models drew different wind directions")
        print(f"  monte carlo: srtfs {model} done ({out['srtfs'][model]['wall_s']:.1f} s)",
              flush=True)
    out["wind_from_deg_drawn"] = directions.tolist()
    out["rocketpy"] = _batch_rocketpy(directions)
    for model in MODELS:
        out["srtfs"][model]["paired_landing_apart_m"] = _paired(out["srtfs"][model],
                                                                out["rocketpy"])
    if like_for_like:
        rp_like = fly_rocketpy(WIND_FROM_DEG, lever_arm_fix=True, earth_rotation=False)
        chutes = calisto._srtfs_parachute_overrides(rp_like)
        like = {"what": "RocketPy lever arm fixed (issue #1186) and Earth rotation off; srtfs "
                        "main Cd·A 9 m² opened at RocketPy's opening altitude",
                "rocketpy": _batch_rocketpy(directions, lever_arm_fix=True,
                                            earth_rotation=False), "srtfs": {}}
        for model in MODELS:
            like["srtfs"][model] = _batch_srtfs(model, flights, disp, chutes)[1]
            like["srtfs"][model]["paired_landing_apart_m"] = _paired(like["srtfs"][model],
                                                                     like["rocketpy"])
        out["like_for_like"] = like
    return out


def markdown(result: dict) -> str:
    lines = ["| in plane | RocketPy apogee (m) | srtfs model | srtfs apogee (m) | apogee Δ | "
             "landing apart (m) |", "|---|---:|---|---:|---:|---:|"]
    for name, case in result["in_plane"].items():
        for model, body in case["srtfs"].items():
            v = body["vs_rocketpy"]
            lines.append(f"| {name} | {case['rocketpy']['apogee_agl_m']:.1f} | {model} | "
                         f"{body['nominal']['apogee_agl_m']:.1f} | {v['apogee_diff_pct']:+.2f} % | "
                         f"{v['landing_apart_m']:.0f} |")
    cw = result["cross_wind"]
    rp = cw["rocketpy"]
    lines += ["","| cross wind 8 m/s from the east | apogee AGL (m) | landing east, north (m) | "
             "apogee Δ | landing apart (% of RocketPy's drift) |", "|---|---:|---:|---:|---:|",
             f"| RocketPy 6-DOF | {rp['apogee_agl_m']:.1f} | {rp['landing_east_m']:.0f}, "
             f"{rp['landing_north_m']:.0f} | | |"]
    for model, body in cw["srtfs"].items():
        s, v = body["nominal"], body["vs_rocketpy"]
        lines.append(f"| srtfs {model} | {s['apogee_agl_m']:.1f} | {s['landing_east_m']:.0f}, "
                     f"{s['landing_north_m']:.0f} | {v['apogee_diff_pct']:+.2f} % | "
                     f"{v['landing_apart_m']:.0f} m ({v['landing_apart_pct_of_drift']:.1f} %) |")
    for model, body in cw["srtfs"].items():
        for diag, v in body["diagnostics_vs_rocketpy"].items():
            lines.append(f"| {diag}, srtfs {model} | | | {v['apogee_diff_pct']:+.2f} % | "
                         f"{v['landing_apart_m']:.0f} m ({v['landing_apart_pct_of_drift']:.1f} %) |")
        v = body["like_for_like_vs_rocketpy"]
        lines.append(f"| like for like, srtfs {model} | | | {v['apogee_diff_pct']:+.2f} % | "
                     f"{v['landing_apart_m']:.0f} m ({v['landing_apart_pct_of_drift']:.1f} %) |")
    mc = result.get("monte_carlo")
    if mc:
        lines += ["", "| Monte Carlo | mean east, north (m) | CEP50 (m) | CEP90 (m) | "
                  "1σ semi-axes (m) | bearing | mean apogee (m) |",
                  "|---|---:|---:|---:|---:|---:|---:|"]
        rows = [("RocketPy 6-DOF", mc["rocketpy"])] + [
            (f"srtfs {m}", mc["srtfs"][m]) for m in MODELS]
        if "like_for_like" in mc:
            lk = mc["like_for_like"]
            rows += [("like for like: RocketPy", lk["rocketpy"])] + [
                (f"like for like: srtfs {m}", lk["srtfs"][m]) for m in MODELS]
        for name, z in rows:
            lines.append(f"| {name} | {z['mean_east_m']:.0f}, {z['mean_north_m']:.0f} | "
                         f"{z['cep50_m']:.0f} | {z['cep90_m']:.0f} | "
                         f"{z['semi_major_1sigma_m']:.0f} × {z['semi_minor_1sigma_m']:.0f} | "
                         f"{z['bearing_deg']:.1f}° | {z['apogee_mean_m']:.1f} |")
    return "\n".join(lines)


def main(flights: int = 200, sigma_deg: float = 30.0) -> dict:
    """Fly both comparisons, write the JSON, return it."""
    reason = calisto.skip_reason()
    if reason:
        print(f"rocketpy_landing: skipped: {reason}")
        return {"skipped": reason}
    warnings.filterwarnings("ignore")
    from importlib.metadata import version

    import numpy as np

    import srtfs

    result = {"benchmark": "rocketpy_landing", "measured": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
              "versions": {"rocketpy": version("rocketpy"), "srtfs": srtfs.__version__,
                           "numpy": np.__version__, "python": sys.version.split()[0]},
              "limits": {"apogee_pct": APOGEE_TARGET_PCT,
                          "landing_pct_of_drift": LANDING_TARGET_PCT_OF_DRIFT}}
    print("rocketpy_landing: in plane ...", flush=True)
    result["in_plane"] = in_plane()
    print("rocketpy_landing: cross wind ...", flush=True)
    result["cross_wind"] = cross_wind()
    if flights > 0:
        print(f"rocketpy_landing: Monte Carlo, {flights} flights ...", flush=True)
        result["monte_carlo"] = monte_carlo(flights, sigma_deg)
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / "rocketpy_landing.json"
    path.write_text(json.dumps(result, indent=2) + "\n")
    print(markdown(result))
    print(f"wrote {path.relative_to(HERE.parent)}")
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=200)
    parser.add_argument("--sigma-deg", type=float, default=30.0)
    args = parser.parse_args()
    main(args.flights, args.sigma_deg)
