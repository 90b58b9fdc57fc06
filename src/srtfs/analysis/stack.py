"""`srtfs check` of a multi-stage vehicle: the whole stack at liftoff and each stage.

Positions are from the top nose tip of the vehicle described: a stage sits below every stage
above it, so a position x inside stage i (from its own top) is offset_i + x, offset_i the sum
of the lengths above. The vehicle "while stage i is the lowest" is stage i and every stage
above it; stage i's aerodynamic tables describe that vehicle (SPEC §7), their CP from its
nose tip. Masses and inertias add by parallel axes (PHYSICS §1.6).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

from srtfs.core.constants import G0_MPS2


def _offsets(stages) -> list[float]:
    """Position of each stage's top in the stack, from the top nose tip (bottom stage first)."""
    out, below = [], 0.0
    for stage in reversed(stages):
        out.append(below)
        below += stage.rocket.length
    return out[::-1]


def _substack(stages, lowest: int, with_propellant) -> tuple[float, float, float]:
    """(mass_kg, cg_m from the substack's nose tip, pitch inertia) of stages[lowest:];
    ``with_propellant(i)`` tells whether stage i still holds its propellant."""
    from srtfs.core.mass import mass_properties

    part = stages[lowest:]
    offsets = _offsets(part)
    items = []
    for i, (stage, offset) in enumerate(zip(part, offsets, strict=True)):
        r, m = stage.rocket, stage.motor
        items.append((r.dry_mass, offset + r.dry_cg, r.dry_pitch_inertia))
        if with_propellant(lowest + i):
            items.append((m.propellant_mass_kg, offset + m.propellant_cg_m, 0.0))
    mass, cg, inertia = mass_properties(*items[0], items[1:])
    return float(mass), float(cg), float(inertia)


def _stage_entry(cfg, stages, i: int) -> dict:
    from srtfs.analysis.rocket import CHECK_MACH, _motor_summary, cp_at, rail_exit

    stage = stages[i]
    rocket, motor = stage.rocket, stage.motor
    lit_kg, cg_lit_m, inertia = _substack(stages, i, lambda j: True)
    out_kg, cg_out_m, _ = _substack(stages, i, lambda j: j != i)
    cp_m = cp_at(rocket.aerodynamics.tables, CHECK_MACH)
    motor_info = _motor_summary(SimpleNamespace(motor=motor))
    weight_n = lit_kg * G0_MPS2
    rho0_kgm3 = 1.225  # ISA sea level (US 1976), for the descent-rate estimate
    entry = {
        "name": stage.name,
        "length_m": rocket.length,
        "diameter_m": rocket.diameter,
        "offset_m": _offsets(stages)[i],
        "dry_mass_kg": rocket.dry_mass,
        "propellant_mass_kg": motor.propellant_mass_kg,
        "vehicle": [s.name for s in stages[i:]],
        "ignition_mass_kg": lit_kg,
        "ignition_pitch_inertia_kgm2": inertia,
        "burnout_mass_kg": out_kg,
        "cg_ignition_m": cg_lit_m,
        "cg_burnout_m": cg_out_m,
        "cp_m": cp_m,
        "static_margin_ignition_cal": (cp_m - cg_lit_m) / rocket.diameter,
        "static_margin_burnout_cal": (cp_m - cg_out_m) / rocket.diameter,
        "aerodynamics_source": rocket.aerodynamics.tables.source,
        "motor": motor_info,
        "thrust_to_weight_max": motor_info["max_thrust_n"] / weight_n,
        "separation": stage.separation.model_dump() if stage.separation else None,
        "ignition": stage.ignition.model_dump() if stage.ignition else None,
        "tumble_cd_area_m2": stage.tumble_cd_area,
        "recovery": [
            {"name": d.name, "deploy": d.deploy, "cd_area_m2": d.cd_area,
             "failure_probability": d.failure_probability,
             "descent_rate_sea_level_mps": math.sqrt(
                 2.0 * rocket.dry_mass * G0_MPS2 / (rho0_kgm3 * d.cd_area))}
            for d in stage.recovery
        ],
    }
    if i == 0:
        entry["rail_exit_time_s"], entry["rail_exit_speed_mps"] = rail_exit(
            motor, lit_kg, cfg.launch.rail_length, cfg.launch.elevation)
    return entry


def stack_summary(cfg) -> dict:
    """The `srtfs check --json` object of a config with ``stages:``: the whole vehicle at
    liftoff (the keys of a one-stage summary) and each stage under ``stages``."""
    from srtfs.analysis.rocket import CHECK_MACH, _warnings

    stages = cfg.stage_list()
    entries = [_stage_entry(cfg, stages, i) for i in range(len(stages))]
    bottom = entries[0]
    weight_n = bottom["ignition_mass_kg"] * G0_MPS2
    summary = {
        "name": cfg.name,
        "diameter_m": max(s.rocket.diameter for s in stages),
        "length_m": sum(s.rocket.length for s in stages),
        "liftoff_mass_kg": bottom["ignition_mass_kg"],
        "burnout_mass_kg": bottom["burnout_mass_kg"],  # the stack at the bottom stage's burnout
        "propellant_mass_kg": sum(s.motor.propellant_mass_kg for s in stages),
        "cg_liftoff_m": bottom["cg_ignition_m"],
        "cg_burnout_m": bottom["cg_burnout_m"],
        "check_mach": CHECK_MACH,
        "cp_m": bottom["cp_m"],
        "static_margin_liftoff_cal": bottom["static_margin_ignition_cal"],
        "static_margin_burnout_cal": bottom["static_margin_burnout_cal"],
        "aerodynamics_source": bottom["aerodynamics_source"],
        "motor": bottom["motor"],
        "thrust_to_weight_max": bottom["motor"]["max_thrust_n"] / weight_n,
        "thrust_to_weight_average": bottom["motor"]["average_thrust_n"] / weight_n,
        "rail_length_m": cfg.launch.rail_length,
        "rail_exit_time_s": bottom["rail_exit_time_s"],
        "rail_exit_speed_mps": bottom["rail_exit_speed_mps"],
        "recovery": [{**d, "stage": e["name"]} for e in entries for d in e["recovery"]],
        "stages": entries,
    }
    summary["warnings"] = _warnings(summary)
    if summary["recovery"] and not entries[-1]["recovery"]:
        summary["warnings"].append(f"the top stage {entries[-1]['name']!r} has no recovery device: "
                                   "it comes down ballistic")
    summary["warnings"] += early_separations(stages, bottom)
    for entry in entries[1:]:
        margin = entry["static_margin_ignition_cal"]
        if margin < 1.0:
            summary["warnings"].append(
                f"stages.{entry['name']}: static margin at its ignition is {margin:.2f} cal "
                "(under-stable; 1-4 cal is usual)")
    return summary


def rail_separation(stage, entry: dict) -> tuple[float, float] | None:
    """(separation, rail exit) times in s when the bottom stage's timed separation comes
    before the stack leaves the rail (nominal values), else None."""
    sep = stage.separation
    when = sep.nominal_time_s(None) if sep is not None else None
    exit_s = entry["rail_exit_time_s"]
    if when is None or not math.isfinite(exit_s) or when >= exit_s:
        return None
    return when, exit_s


def early_separation(stage, entry: dict) -> list[str]:
    """A timed separation of the bottom stage before the stack leaves the rail, or during the
    bottom motor's burn (the booster then tumbles on under thrust, a point mass)."""
    sep = stage.separation
    when = sep.nominal_time_s(None) if sep is not None else None
    if when is None:
        return []
    burn_s = entry["motor"]["burn_time_s"]
    where = f"stages.{stage.name}.separation at {when:g} s"
    on_rail = rail_separation(stage, entry)
    if on_rail is not None:
        return [f"{where}, before the stack leaves the rail (at {on_rail[1]:.3g} s): the stage above "
                "separates on the rail"]
    if when < burn_s:
        return [f"{where}, during its motor's burn (to {burn_s:g} s): the {stage.name} tumbles on "
                "under thrust as a point mass"]
    return []


def early_separations(stages, bottom: dict) -> list[str]:
    """early_separation of the bottom stage, and of each middle stage a timed separation before
    it flies free of the stage below or before its own motor burns out (nominal times)."""
    from srtfs.config.models_stages import nominal_timeline

    out = early_separation(stages[0], bottom)
    timeline = nominal_timeline(stages)
    for i, stage in enumerate(stages[1:-1], start=1):
        sep = stage.separation
        if sep.trigger != "time":
            continue
        when, below = sep.nominal_time_s(None), timeline[i - 1]["separation_s"]
        lit, burnout = timeline[i]["ignition_s"], timeline[i]["burnout_s"]
        where = f"stages.{stage.name}.separation at {when:g} s"
        if below is not None and when < below:
            out.append(f"{where}, before the {stage.name} separates from the {stages[i - 1].name} "
                       f"(at {below:g} s): the stage above leaves it as soon as it flies free")
        elif lit is not None and burnout is not None and when < burnout:
            out.append(f"{where}, during its motor's burn ({lit:g} to {burnout:g} s): the "
                       f"{stage.name} tumbles on under thrust as a point mass")
    return out
