"""Accuracy against RocketPy: its "Calisto" example rocket flown in RocketPy (6-DOF) and srtfs.

Two cases, calm and a 5 m/s head wind (blowing from the direction the rail points, constant
with height); for each, one RocketPy ``Flight`` and one nominal srtfs flight (no dispersions).
Diagnostic variants isolate the known differences (RocketPy's lever-arm sign, issue #1186;
Earth rotation; parachute drag areas and opening altitude; canted fins); see
docs/validation-rocketpy.md. Writes ``benchmarks/results/rocketpy_calisto.{json,md}``.

    .venv/bin/python benchmarks/bench_rocketpy_calisto.py

The RocketPy figures are those of its documentation ("First Simulation"); the srtfs config is
``benchmarks/configs/calisto.yaml`` (its header explains the coordinate conversion). Skips with
a message when rocketpy or the shared data folder (``../shared/data``) is absent.
"""

from __future__ import annotations

import importlib.util
import json
import math
import sys
import time
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DATA = REPO.parent / "shared" / "data"
CONFIG = HERE / "configs" / "calisto.yaml"
RESULTS = HERE / "results"
NEEDED = ("aero/calisto_cd_power_off.csv", "aero/calisto_cd_power_on.csv",
          "motors/Cesaroni_M1670.eng")

# RocketPy's Calisto (docs/user/first_simulation.rst), RocketPy's own coordinates.
SITE = {"latitude": 32.990254, "longitude": -106.974998, "elevation": 1400.0}
RAIL = {"rail_length": 5.2, "inclination": 85.0, "heading": 0.0}
HEAD_WIND_MPS = 5.0
CASES = {"calm": 0.0, "head_wind_5mps": HEAD_WIND_MPS}
METRICS = (("apogee_agl_m", "apogee AGL", "m"), ("apogee_time_s", "apogee time", "s"),
           ("max_speed_mps", "max speed", "m/s"), ("max_mach", "max Mach", ""),
           ("rail_exit_speed_mps", "rail-exit speed", "m/s"),
           ("rail_exit_time_s", "rail-exit time", "s"),
           ("landing_time_s", "landing time", "s"), ("landing_east_m", "landing east", "m"),
           ("landing_north_m", "landing north", "m"))
APOGEE_TARGET_PCT = 2.0


def skip_reason() -> str | None:
    """Why the comparison cannot run here, or None."""
    if importlib.util.find_spec("rocketpy") is None:
        return "rocketpy is not installed (.venv/bin/pip install -e '.[bench]')"
    missing = [p for p in NEEDED if not (DATA / p).is_file()]
    if missing:
        return f"shared data absent: {', '.join(str(DATA / p) for p in missing)}"
    return None


def rocketpy_calisto(wind_from_heading_mps: float = 0.0, *, fin_cant_deg: float = 0.0,
                     earth_rotation: bool = True, lever_arm_fix: bool = False,
                     wind_east_mps: float | None = None) -> dict:
    """RocketPy's Calisto: {"env", "motor", "rocket", "nose", "fins", "tail", "buttons", "main",
    "drogue"}. The wind blows from the rail heading (0°, north) unless ``wind_east_mps`` is
    given (then it blows toward the east at that speed). ``lever_arm_fix`` negates the two
    vectors RocketPy issue #1186 describes (a diagnostic, not RocketPy's own behaviour)."""
    from rocketpy import Environment, Rocket, SolidMotor

    env = Environment(**SITE)
    if wind_east_mps is not None:
        env.set_atmospheric_model(type="custom_atmosphere", wind_u=wind_east_mps, wind_v=0.0)
    elif wind_from_heading_mps:
        # wind_v is the northward component: a wind from the north blows toward the south.
        env.set_atmospheric_model(type="custom_atmosphere", wind_u=0.0,
                                  wind_v=-wind_from_heading_mps)
    else:
        env.set_atmospheric_model(type="standard_atmosphere")
    if not earth_rotation:
        env.earth_rotation_vector = [0.0, 0.0, 0.0]
    motor = SolidMotor(
        thrust_source=str(DATA / "motors" / "Cesaroni_M1670.eng"), burn_time=3.9,
        dry_mass=1.815, dry_inertia=(0.125, 0.125, 0.002), nozzle_radius=0.033,
        throat_radius=0.011, grain_number=5, grain_density=1815, grain_outer_radius=0.033,
        grain_initial_inner_radius=0.015, grain_initial_height=0.120, grain_separation=0.005,
        grains_center_of_mass_position=0.397, center_of_dry_mass_position=0.317,
        nozzle_position=0, coordinate_system_orientation="nozzle_to_combustion_chamber",
    )
    rocket = Rocket(
        radius=0.127 / 2, mass=14.426, inertia=(6.321, 6.321, 0.034),
        power_off_drag=str(DATA / "aero" / "calisto_cd_power_off.csv"),
        power_on_drag=str(DATA / "aero" / "calisto_cd_power_on.csv"),
        center_of_mass_without_motor=0, coordinate_system_orientation="tail_to_nose",
    )
    rocket.add_motor(motor, position=-1.255)
    parts = {
        "buttons": rocket.set_rail_buttons(upper_button_position=0.0818,
                                           lower_button_position=-0.6182, angular_position=45),
        "nose": rocket.add_nose(length=0.55829, kind="von karman", position=1.278),
        "fins": rocket.add_trapezoidal_fins(n=4, root_chord=0.120, tip_chord=0.060, span=0.110,
                                            position=-1.04956, cant_angle=fin_cant_deg),
        "tail": rocket.add_tail(top_radius=0.0635, bottom_radius=0.0435, length=0.060,
                                position=-1.194656),
        "main": rocket.add_parachute(name="main", cd_s=10.0, trigger=800, sampling_rate=105,
                                     lag=1.5),
        "drogue": rocket.add_parachute(name="drogue", cd_s=1.0, trigger="apogee",
                                       sampling_rate=105, lag=1.5),
    }
    if lever_arm_fix:
        _fix_lever_arm(rocket)
    return {"env": env, "motor": motor, "rocket": rocket, **parts}


def _fix_lever_arm(rocket) -> None:
    """Negate ``com_to_cdm_function`` and ``nozzle_to_cdm``: RocketPy 1.13's equations of motion
    (``Flight.u_dot_generalized``) read them as vectors from the centre of dry mass to the centre
    of mass and to the nozzle, but they run the other way (RocketPy issue #1186, PR #1196), which
    puts the aerodynamic moment arm about a point mirrored through the centre of dry mass while
    the motor burns."""
    import numpy as np
    from rocketpy import Function

    t_s = np.linspace(0.0, float(rocket.motor.burn_out_time), 800)
    old = rocket.com_to_cdm_function
    rocket.com_to_cdm_function = Function(
        np.column_stack([t_s, [-old.get_value_opt(t) for t in t_s]]),
        interpolation="linear", extrapolation="constant")
    rocket.nozzle_to_cdm = -rocket.nozzle_to_cdm


def rocketpy_metrics(flight, elevation_m: float = SITE["elevation"]) -> dict:
    """The compared figures of one RocketPy ``Flight``."""
    return {
        "apogee_agl_m": float(flight.apogee - elevation_m),
        "apogee_time_s": float(flight.apogee_time),
        "max_speed_mps": float(flight.max_speed),
        "max_mach": float(flight.max_mach_number),
        "rail_exit_speed_mps": float(flight.out_of_rail_velocity),
        "rail_exit_time_s": float(flight.out_of_rail_time),
        "landing_time_s": float(flight.t_final),
        "landing_east_m": float(flight.x_impact),
        "landing_north_m": float(flight.y_impact),
        "main_open_agl_m": _main_open_agl_m(flight),
    }


def _main_open_agl_m(flight) -> float:
    """Altitude AGL where the main parachute opens (its trigger time plus its lag)."""
    for t_trigger, chute in flight.parachute_events:
        if chute.name == "main":
            return float(flight.altitude(t_trigger + chute.lag))
    return float("nan")


def fly_rocketpy(wind_from_heading_mps: float = 0.0, **variant) -> tuple[dict, float]:
    """One RocketPy flight of Calisto: (metrics, wall time of the ``Flight`` in s)."""
    from rocketpy import Flight

    parts = rocketpy_calisto(wind_from_heading_mps, **variant)
    t0 = time.perf_counter()
    flight = Flight(rocket=parts["rocket"], environment=parts["env"], **RAIL)
    wall_s = time.perf_counter() - t0
    return rocketpy_metrics(flight), wall_s


def srtfs_config(wind_from_heading_mps: float = 0.0, overrides: dict | None = None):
    """The srtfs Calisto config, with the head wind (from the rail azimuth) when asked."""
    import srtfs
    from srtfs.config import with_values

    cfg = srtfs.load_config(CONFIG)
    values = dict(overrides or {})
    if wind_from_heading_mps:
        values.update({"wind.speed": wind_from_heading_mps,
                       "wind.direction": cfg.launch.azimuth})
    return with_values(cfg, values) if values else cfg


def fly_srtfs(wind_from_heading_mps: float = 0.0, overrides: dict | None = None) -> tuple[dict, float]:
    """One nominal srtfs flight of Calisto: (metrics, wall time in s)."""
    import srtfs

    cfg = srtfs_config(wind_from_heading_mps, overrides)
    t0 = time.perf_counter()
    res = srtfs.simulate(cfg, flights=1, seed=cfg.simulation.seed, workers=1)
    wall_s = time.perf_counter() - t0
    return {key: float(res.events[key][0]) for key, _, _ in METRICS}, wall_s


def mass_check() -> dict:
    """RocketPy's own dry mass, dry CG and inertia beside the srtfs config's (converted)."""
    import srtfs

    rocket = rocketpy_calisto()["rocket"]
    cfg = srtfs.load_config(CONFIG)
    nose_tip = 1.278  # RocketPy z of the nose tip: x_srtfs = 1.278 - z
    return {
        "rocketpy": {"dry_mass_kg": float(rocket.dry_mass),
                     "dry_cg_from_nose_m": nose_tip - float(rocket.center_of_dry_mass_position),
                     "dry_pitch_inertia_kgm2": float(rocket.dry_I_11),
                     "propellant_mass_kg": float(rocket.motor.propellant_initial_mass),
                     "cp_mach0_from_nose_m": nose_tip - float(rocket.cp_position(0.0)),
                     "static_margin_liftoff_cal": float(rocket.static_margin(0.0))},
        "srtfs_config": {"dry_mass_kg": cfg.rocket.dry_mass, "dry_cg_from_nose_m": cfg.rocket.dry_cg,
                         "dry_pitch_inertia_kgm2": cfg.rocket.dry_pitch_inertia,
                         "propellant_mass_kg": cfg.motor.propellant_mass_kg},
    }


def _diff(srtfs_m: dict, rocketpy_m: dict) -> dict:
    out = {}
    for key, _, _ in METRICS:
        a, b = srtfs_m[key], rocketpy_m[key]
        out[key] = {"abs": a - b, "pct": 100.0 * (a - b) / abs(b) if b else math.nan}
    dist = math.hypot(srtfs_m["landing_east_m"] - rocketpy_m["landing_east_m"],
                      srtfs_m["landing_north_m"] - rocketpy_m["landing_north_m"])
    out["landing_separation_m"] = dist
    return out


SRTFS_PARACHUTES_AS_ROCKETPY = "srtfs_parachutes_as_rocketpy"
DIAGNOSTICS = {
    # name: (what it isolates, srtfs variant, RocketPy variant); None = the baseline flight
    "rocketpy_lever_arm_fixed": (
        "RocketPy with the centre-of-mass and nozzle vectors of u_dot_generalized negated "
        "(RocketPy issue #1186)", None, {"lever_arm_fix": True}),
    "rocketpy_no_earth_rotation": (
        "RocketPy with Coriolis off (srtfs has a non-rotating Earth)", None,
        {"earth_rotation": False}),
    SRTFS_PARACHUTES_AS_ROCKETPY: (
        "srtfs main Cd·A 9 m² (drogue 1 m² + main 9 m² = RocketPy's main alone); the main "
        "opens 1.5 s after its 800 m trigger in both", True, None),
    "rocketpy_fin_cant_0.5deg": (
        "RocketPy with the docs' 0.5° fin cant (roll; srtfs has no roll axis)", None,
        {"fin_cant_deg": 0.5}),
    "like_for_like": (
        "all of the above but the fin cant: RocketPy lever arm fixed, no Earth rotation; srtfs "
        "parachutes as RocketPy's", True, {"lever_arm_fix": True, "earth_rotation": False}),
}


def _srtfs_parachute_overrides(rocketpy_m: dict) -> dict:
    """srtfs's parachutes as RocketPy's: RocketPy drops the drogue when the main opens, srtfs
    keeps both, so srtfs's main gets RocketPy's main Cd·A less the drogue's. srtfs honours the
    main's 1.5 s delay after its altitude trigger, as RocketPy's lag, so the opening altitude
    (``rocketpy_m["main_open_agl_m"]``, about 773 m) needs no override."""
    del rocketpy_m
    return {"recovery.main.cd_area": 9.0}


def run_case(name: str, wind_mps: float) -> dict:
    """Both simulators on one case, with the diagnostic variants."""
    rp, rp_s = fly_rocketpy(wind_mps)
    sr, sr_s = fly_srtfs(wind_mps)
    case = {"wind_from_rail_heading_mps": wind_mps, "rocketpy": rp, "srtfs": sr,
            "difference_srtfs_minus_rocketpy": _diff(sr, rp),
            "wall_time_s": {"rocketpy_flight": rp_s, "srtfs_simulate_1_flight": sr_s},
            "apogee_within_target": abs(sr["apogee_agl_m"] / rp["apogee_agl_m"] - 1.0) * 100
            <= APOGEE_TARGET_PCT, "diagnostics": {}}
    srtfs_variant = None
    for diag, (what, sr_variant, rp_variant) in DIAGNOSTICS.items():
        if sr_variant and srtfs_variant is None:
            srtfs_variant = fly_srtfs(wind_mps, _srtfs_parachute_overrides(rp))[0]
        sr_d = srtfs_variant if sr_variant else sr
        rp_d = fly_rocketpy(wind_mps, **rp_variant)[0] if rp_variant else rp
        case["diagnostics"][diag] = {
            "what": what, "srtfs": sr_d, "rocketpy": rp_d,
            "difference_srtfs_minus_rocketpy": _diff(sr_d, rp_d)}
        print(f"  {name}: {diag} done", flush=True)
    return case


def _fmt(value: float, unit: str) -> str:
    digits = 3 if unit == "" else (2 if unit in ("s", "m/s") else 1)
    return f"{value:.{digits}f}"


def markdown_table(result: dict) -> str:
    """The comparison as a markdown table (one block per case)."""
    lines = []
    for name, case in result["cases"].items():
        lines += [f"**{name}** (wind {case['wind_from_rail_heading_mps']:g} m/s from the rail "
                  "heading)", "", "| quantity | RocketPy 6-DOF | srtfs 3-DOF | srtfs − RocketPy |",
                  "|---|---|---|---|"]
        d = case["difference_srtfs_minus_rocketpy"]
        for key, label, unit in METRICS:
            u = f" ({unit})" if unit else ""
            pct = d[key]["pct"]
            rel = f" ({pct:+.2f} %)" if key.startswith(("apogee", "max", "rail")) else ""
            lines.append(f"| {label}{u} | {_fmt(case['rocketpy'][key], unit)} | "
                         f"{_fmt(case['srtfs'][key], unit)} | {d[key]['abs']:+.3g}{rel} |")
        lines.append(f"| landing-point separation (m) | | | {d['landing_separation_m']:.1f} |")
        lines.append("")
        lines.append("| diagnostic | apogee Δ (%) | landing time Δ (s) | landing east Δ (m) | "
                     "landing north Δ (m) | separation (m) |")
        lines.append("|---|---|---|---|---|---|")
        for diag, body in case["diagnostics"].items():
            dd = body["difference_srtfs_minus_rocketpy"]
            lines.append(f"| {diag} | {dd['apogee_agl_m']['pct']:+.2f} | "
                         f"{dd['landing_time_s']['abs']:+.1f} | {dd['landing_east_m']['abs']:+.1f} | "
                         f"{dd['landing_north_m']['abs']:+.1f} | {dd['landing_separation_m']:.1f} |")
        lines.append("")
    return "\n".join(lines)


def main() -> dict:
    """Run the comparison, write the JSON and markdown results, return the result dict."""
    reason = skip_reason()
    if reason:
        print(f"rocketpy_calisto: skipped: {reason}")
        return {"skipped": reason}
    warnings.filterwarnings("ignore")
    from importlib.metadata import version

    import numpy as np

    import srtfs

    result = {
        "benchmark": "rocketpy_calisto",
        "measured": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "versions": {"rocketpy": version("rocketpy"), "srtfs": srtfs.__version__,
                     "numpy": np.__version__, "python": sys.version.split()[0]},
        "srtfs_config": str(CONFIG.relative_to(REPO)),
        "apogee_target_pct": APOGEE_TARGET_PCT,
        "mass_properties": mass_check(),
        "cases": {},
    }
    for name, wind in CASES.items():
        print(f"rocketpy_calisto: flying {name} ...", flush=True)
        result["cases"][name] = run_case(name, wind)
    result["apogee_within_target"] = all(c["apogee_within_target"] for c in result["cases"].values())
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "rocketpy_calisto.json").write_text(json.dumps(result, indent=2) + "\n")
    table = markdown_table(result)
    (RESULTS / "rocketpy_calisto.md").write_text(
        f"# srtfs vs RocketPy, Calisto ({result['measured']})\n\n{table}\n")
    print(table)
    return result


if __name__ == "__main__":
    main()
