"""The resolved rocket without flying it: masses, CG/CP, static margin, motor, rail exit."""

from __future__ import annotations

import math

import numpy as np

from srtfs.core.constants import G0_MPS2
from srtfs.core.propulsion import (
    burned_fraction,
    cumulative_impulse,
    impulse_class,
    impulse_class_label,
    thrust_n,
)

CHECK_MACH = 0.3  # CP and static margin are quoted at Mach 0.3 (SPEC §1, `srtfs check`)
RAIL_DT_S = 1e-3  # time step of the rail-exit estimate
MARGIN_LOW_CAL, MARGIN_HIGH_CAL = 1.0, 4.0  # usual stable range of the static margin
MIN_THRUST_TO_WEIGHT = 5.0  # the usual high-power minimum (max thrust / liftoff weight)
MIN_RAIL_EXIT_SPEED_MPS = 15.0  # the usual minimum for fin-stabilised rockets


def cp_at(tables, mach: float) -> float:
    """CP (m from the nose tip) at ``mach`` and the alpha nearest 0."""
    return _at_zero_alpha(tables, tables.cp_m, mach)


def _at_zero_alpha(tables, values, mach: float) -> float:
    """A (Mach, alpha) table of ``tables`` at ``mach`` and the alpha nearest 0."""
    j = int(np.argmin(np.abs(tables.alpha_deg)))
    return float(np.interp(mach, tables.mach, values[:, j]))


def _scaled_curve(motor) -> tuple[np.ndarray, np.ndarray]:
    data, s_b = motor.data, motor.burn_time_scale
    return np.asarray(data.time_s, float) * s_b, np.asarray(
        data.thrust_n, float
    ) * motor.thrust_scale / s_b


def rail_exit(
    motor,
    liftoff_mass_kg: float,
    rail_length_m: float,
    elevation_deg: float,
    g_mps2: float = G0_MPS2,
) -> tuple[float, float]:
    """(time_s, speed_mps) at the end of the guided travel: thrust less the weight component
    along the rail, no drag, the mass falling with the delivered impulse; the rocket does not
    slide back. NaN, NaN when it never leaves the rail during the burn."""
    data = motor.data
    burn_end_s = float(data.time_s[-1]) * motor.burn_time_scale
    along_g = g_mps2 * math.sin(math.radians(elevation_deg))
    steps = int(math.ceil(burn_end_s / RAIL_DT_S)) + 1
    t = np.arange(steps + 1) * RAIL_DT_S
    force = thrust_n(t, data.time_s, data.thrust_n, motor.thrust_scale, motor.burn_time_scale)
    mass = liftoff_mass_kg - motor.propellant_mass_kg * burned_fraction(
        t, data.time_s, data.thrust_n, motor.burn_time_scale
    )
    accel = force / mass - along_g
    s = v = 0.0
    for i in range(steps):
        a = 0.5 * (accel[i] + accel[i + 1])
        v_new = max(v + a * RAIL_DT_S, 0.0)
        s_new = s + 0.5 * (v + v_new) * RAIL_DT_S
        if s_new >= rail_length_m:
            frac = (rail_length_m - s) / (s_new - s)
            return float(t[i] + frac * RAIL_DT_S), float(v + frac * (v_new - v))
        s, v = s_new, v_new
    return math.nan, math.nan


def _motor_summary(cfg) -> dict:
    motor = cfg.motor
    time_s, force_n = _scaled_curve(motor)
    impulse_ns = float(cumulative_impulse(time_s, force_n)[-1])
    burn_s = float(time_s[-1])
    return {
        "designation": motor.data.designation,
        "manufacturer": motor.data.manufacturer,
        "type": motor.type,
        "total_impulse_ns": impulse_ns,
        "impulse_class": impulse_class(impulse_ns),
        "impulse_class_label": impulse_class_label(impulse_ns),
        "burn_time_s": burn_s,
        "average_thrust_n": impulse_ns / burn_s,
        "max_thrust_n": float(np.max(force_n)),
        "propellant_mass_kg": motor.propellant_mass_kg,
        "thrust_scale": motor.thrust_scale,
        "burn_time_scale": motor.burn_time_scale,
    }


def _margin_text(phase: str, margin: float) -> str:
    side = (
        "unstable (the centre of pressure is ahead of the CG: the rocket tumbles)"
        if margin < 0.0
        else "under-stable"
        if margin < MARGIN_LOW_CAL
        else "over-stable (weathercocks into the wind)"
    )
    return f"static margin at {phase} is {margin:.2f} cal: {side}; {MARGIN_LOW_CAL:g}-{MARGIN_HIGH_CAL:g} cal is usual"


def _warnings(summary: dict) -> list[str]:
    out = []
    for phase in ("liftoff", "burnout"):
        margin = summary[f"static_margin_{phase}_cal"]
        if not MARGIN_LOW_CAL <= margin <= MARGIN_HIGH_CAL:
            out.append(_margin_text(phase, margin))
    ttw = summary["thrust_to_weight_max"]
    if ttw < MIN_THRUST_TO_WEIGHT:
        out.append(
            f"thrust-to-weight is {ttw:.1f}: below the usual minimum of {MIN_THRUST_TO_WEIGHT:g}"
        )
    speed = summary["rail_exit_speed_mps"]
    if not speed >= MIN_RAIL_EXIT_SPEED_MPS:
        text = (
            "the rocket never leaves the rail"
            if math.isnan(speed)
            else f"rail exit speed is {speed:.1f} m/s"
        )
        out.append(f"{text}: below the usual minimum of {MIN_RAIL_EXIT_SPEED_MPS:g} m/s")
    if not summary["recovery"]:
        out.append("no recovery device: every flight comes down ballistic")
    return out


def rocket_summary(cfg) -> dict:
    """The numbers `srtfs check` prints, as plain data (SI units, names carry them)."""
    from srtfs.core.atmosphere import standard_atmosphere

    if getattr(cfg, "stages", None) is not None:
        from srtfs.analysis.stack import stack_summary

        return stack_summary(cfg)
    rocket, motor = cfg.rocket, cfg.motor
    prop_kg = motor.propellant_mass_kg
    liftoff_kg, cg_liftoff_m, cg_burnout_m, cp_m = _balance(cfg)
    burnout_kg = rocket.dry_mass
    motor_info = _motor_summary(cfg)
    weight_n = liftoff_kg * G0_MPS2
    exit_s, exit_mps = rail_exit(motor, liftoff_kg, cfg.launch.rail_length, cfg.launch.elevation)
    rho0 = float(standard_atmosphere(0.0)[2])
    summary = {
        "name": cfg.name,
        "diameter_m": rocket.diameter,
        "length_m": rocket.length,
        "liftoff_mass_kg": liftoff_kg,
        "burnout_mass_kg": burnout_kg,
        "propellant_mass_kg": prop_kg,
        "cg_liftoff_m": cg_liftoff_m,
        "cg_burnout_m": cg_burnout_m,
        "check_mach": CHECK_MACH,
        "cp_m": cp_m,
        "static_margin_liftoff_cal": _margin_cal(cfg, cp_m, cg_liftoff_m),
        "static_margin_burnout_cal": _margin_cal(cfg, cp_m, cg_burnout_m),
        "aerodynamics_source": rocket.aerodynamics.tables.source,
        "motor": motor_info,
        "thrust_to_weight_max": motor_info["max_thrust_n"] / weight_n,
        "thrust_to_weight_average": motor_info["average_thrust_n"] / weight_n,
        "rail_length_m": cfg.launch.rail_length,
        "rail_exit_time_s": exit_s,
        "rail_exit_speed_mps": exit_mps,
        "recovery": [
            {
                "name": d.name,
                "deploy": d.deploy,
                "cd_area_m2": d.cd_area,
                "descent_rate_sea_level_mps": math.sqrt(
                    2.0 * burnout_kg * G0_MPS2 / (rho0 * d.cd_area)
                ),
            }
            for d in cfg.recovery
        ],
    }
    summary["warnings"] = (_warnings(summary) + _aero_warnings(rocket, cp_m) + _flow_warnings(motor)
                           + _early_deployments(cfg.recovery, motor_info["burn_time_s"]))
    return summary


def _balance(cfg) -> tuple[float, float, float, float]:
    """(liftoff mass kg, liftoff CG m, burnout CG m, CP m at ``CHECK_MACH``) of a one-stage
    rocket: the static margins' inputs, without the motor's or the rail's numbers (``srtfs
    run``'s warnings need no more)."""
    from srtfs.core.mass import mass_properties

    rocket, motor = cfg.rocket, cfg.motor
    liftoff_kg, cg_liftoff_m, _ = mass_properties(
        rocket.dry_mass,
        rocket.dry_cg,
        rocket.dry_pitch_inertia,
        [(motor.propellant_mass_kg, motor.propellant_cg_m, 0.0)],
    )
    return float(liftoff_kg), float(cg_liftoff_m), rocket.dry_cg, cp_at(rocket.aerodynamics.tables, CHECK_MACH)


def _margin_cal(cfg, cp_m: float, cg_m: float) -> float:
    return (cp_m - cg_m) / cfg.rocket.diameter


def _early_deployments(devices, burn_s: float) -> list[str]:
    """A timed deployment that opens during the burn (the motor then pushes under the canopy)."""
    return [f"recovery.{d.name} opens at {d.time + d.delay:g} s, during the motor's burn (to "
            f"{burn_s:g} s): the motor pushes on under the open canopy" for d in devices
            if d.deploy == "time" and d.time + d.delay < burn_s]


def _aero_warnings(rocket, cp_m: float) -> list[str]:
    """A centre of pressure off the body, or a normal force that turns the rocket out of the wind."""
    out = []
    tables = rocket.aerodynamics.tables
    slope = _at_zero_alpha(tables, tables.cn_alpha_per_rad, CHECK_MACH)
    if not 0.0 <= cp_m <= rocket.length:
        out.append(f"the centre of pressure at Mach {CHECK_MACH:g} lies {cp_m:.3g} m from the nose tip, "
                   f"off the body (0-{rocket.length:g} m)")
    if slope <= 0.0:
        out.append(f"the normal-force slope CN_alpha at Mach {CHECK_MACH:g} is {slope:.3g} /rad: "
                   "not positive, so the normal force turns the rocket away from the wind")
    return out


def _flow_warnings(motor) -> list[str]:
    """A hybrid flow table whose integral is far from its loaded mass (only its shape is used)."""
    out = []
    for part in ("oxidizer", "fuel"):
        spec = getattr(motor, part, None)
        if spec is None or spec.flow_data is None:
            continue
        time_s, flow_kgps = spec.flow_data
        total = float(np.trapezoid(flow_kgps, time_s))
        if spec.mass > 0.0 and abs(total - spec.mass) > 0.05 * spec.mass:
            out.append(f"motor.{part}.flow integrates to {total:.4g} kg, motor.{part}.mass is "
                       f"{spec.mass:.4g} kg: the table's shape is scaled to the mass")
        burn_s = float(motor.data.time_s[-1]) if motor.data is not None else math.nan
        flowing = np.asarray(time_s)[np.asarray(flow_kgps) > 0.0]
        if flowing.size and flowing[-1] > 1.01 * burn_s:
            out.append(f"motor.{part}.flow runs to {flowing[-1]:.4g} s, the thrust curve ends at "
                       f"{burn_s:.4g} s: mass drains after the thrust stops")
    return out


def flight_warnings(cfg) -> list[str]:
    """What `srtfs run` says before it flies: a static margin below zero at liftoff or burnout
    (every flight tumbles), and a stack's timed separation on the rail or inside the bottom
    motor's burn. The rest of `srtfs check`'s warnings are advice it leaves to check."""
    stack = getattr(cfg, "stages", None) is not None
    if stack:
        summary = rocket_summary(cfg)
        margins = {phase: summary[f"static_margin_{phase}_cal"] for phase in ("liftoff", "burnout")}
    else:  # (only the margins: no motor curve, rail exit or atmosphere to compute or load)
        _, cg_liftoff_m, cg_burnout_m, cp_m = _balance(cfg)
        margins = {"liftoff": _margin_cal(cfg, cp_m, cg_liftoff_m), "burnout": _margin_cal(cfg, cp_m, cg_burnout_m)}
    out = [f"{_margin_text(phase, margin)}; `srtfs check` shows the rocket's CG and CP"
           for phase, margin in margins.items() if margin < 0.0]
    if stack:
        from srtfs.analysis.stack import early_separations

        out += early_separations(cfg.stage_list(), summary["stages"][0])
    return out


def mach_margin_warning(cfg, max_mach: float) -> str | None:
    """The static margin over the Mach range flown (0 to ``max_mach``): a warning when the centre of
    pressure moves ahead of the burnout CG (a flight's Mach peaks at its burnout: the liftoff CG,
    farther aft with the grain, had raised false alarms) at a Mach the flights reached, though it
    is behind it at Mach 0.3 (where `srtfs check` and the warning before the run quote it); None
    otherwise, and for a multi-stage stack (`srtfs check` gives its stages)."""
    if getattr(cfg, "stages", None) is not None or not max_mach > CHECK_MACH:
        return None
    _, _, cg_m, cp_m = _balance(cfg)
    if cfg.rocket.aerodynamics.tables.cp_m.size == 0 or (cp_m - cg_m) < 0.0:
        return None
    tables = cfg.rocket.aerodynamics.tables
    inside = np.asarray(tables.mach, float)
    mach = np.unique(np.concatenate([inside[(inside > CHECK_MACH) & (inside < max_mach)], [max_mach]]))
    margin = (np.array([cp_at(tables, m) for m in mach]) - cg_m) / cfg.rocket.diameter
    if margin.min() >= 0.0:
        return None
    k = int(np.argmin(margin))
    return (f"the static margin is below zero by Mach {mach[np.flatnonzero(margin < 0.0)[0]]:.2f} "
            f"({margin[k]:.2f} cal at Mach {mach[k]:.2f}, against the burnout CG at {cg_m:.3f} m; the flights "
            f"reached Mach {max_mach:.2f}): the centre of pressure moves ahead of the CG and the "
            "rocket may tumble there")
