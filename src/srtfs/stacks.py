"""Multi-stage vehicles as the kernel's flight paths: stacks, separations, ignitions, bodies.

A config with ``stages:`` (bottom first) flies as several paths per flight, one per body: the
top stage's path is the stack of every stage, then (after each separation) the stack of the
stages still attached, down to the top stage alone; the path of lower stage k is the same
stacks up to its own separation, then stage k alone as a point mass (tumbling, or under its
recovery). Every path of a flight uses the flight's key, so the shared stack segments are the
same numbers in each (``tests/test_stages_kernel.py``).

Configurations (the kernel's vehicle tables): stack c = stages c..top, flown on stage c's
aerodynamics ("a stage's aerodynamics describe the vehicle that flies while that stage is the
lowest one", SPEC §7) with stage c's motor burning and the upper stages' unburnt propellant
carried as dry mass; then each lower stage alone with a constant drag coefficient
``tumble_cd_area / S`` (default: broadside C_D 1.2 on length × diameter, docs/stages.md).
Positions inside a stage are from that stage's own top; a stage sits below the stages above
it, so its offset in the stack is the sum of their lengths.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from srtfs.config import Config
from srtfs.core.mass import cylinder_pitch_inertia, mass_properties
from srtfs.core.phases import SEPARATION_TRIGGERS
from srtfs.core.vehicle import FlightParams, Vehicle
from srtfs.flight import build_params, build_vehicle, stage_config


@dataclass(frozen=True)
class BodyPath:
    """One body's flight path: the vehicle configurations and the segments it flies."""

    name: str
    vehicles: list[Vehicle]
    segments: list[FlightParams]


def _stage_values(values: dict, name: str) -> dict:
    """The per-flight values a stage sees: ``stages.<name>.<path>`` as ``<path>``, and every
    value that is not a stage's (site, launch, wind, knobs, recovery outcomes)."""
    prefix = f"stages.{name}."
    own = {k[len(prefix):]: v for k, v in values.items() if k.startswith(prefix)}
    shared = {k: v for k, v in values.items() if not k.startswith("stages.")}
    return shared | own


def _unburnt(p: FlightParams, offset_m: float) -> list:
    """An upper stage's full motor as parts (mass, cg, own inertia) of the stack's dry mass."""
    parts = []
    if np.any(p.propellant_mass_kg > 0.0):
        own = cylinder_pitch_inertia(p.propellant_mass_kg, p.grain_radius_m, p.grain_length_m)
        parts.append((p.propellant_mass_kg, p.propellant_cg_m + offset_m, own))
    for m, x in ((p.oxidizer_mass_kg, p.oxidizer_cg_m), (p.fuel_mass_kg, p.fuel_cg_m)):
        if np.any(m > 0.0):
            parts.append((m, x + offset_m, 0.0))
    return parts


def _separation(stage) -> dict:
    sep = stage.separation
    if sep is None:
        return {}
    return dict(separation_trigger=float(SEPARATION_TRIGGERS.index(sep.trigger)),
                separation_delay_s=float(sep.delay or 0.0),
                separation_time_s=np.nan if sep.time is None else float(sep.time),
                separation_altitude_m=np.nan if sep.altitude is None else float(sep.altitude))


def _ignition(stage, values: dict) -> dict:
    ign = stage.ignition
    failed = values.get(f"stages.{stage.name}.ignition.failed", 0.0)
    if ign is None:
        return dict(ignition_failed=failed)
    return dict(ignition_delay_s=float(ign.delay or 0.0),
                ignition_time_s=np.nan if ign.time is None else float(ign.time),
                ignition_max_tilt_rad=np.pi if ign.max_tilt is None else float(np.radians(ign.max_tilt)),
                ignition_min_speed_mps=0.0 if ign.min_speed is None else float(ign.min_speed),
                ignition_min_altitude_m=-np.inf if ign.min_altitude is None else float(ign.min_altitude),
                ignition_failed=failed)


def body_paths(cfg: Config, n: int, values: dict | None = None, profiles=None) -> list[BodyPath]:
    """Every body's path of a multi-stage config, the top stage first (one path, the config's
    own vehicle, for a one-stage config)."""
    values = values or {}
    stages = cfg.stage_list() if hasattr(cfg, "stage_list") else [None]
    if len(stages) == 1:
        return [BodyPath(getattr(stages[0], "name", "rocket"), [build_vehicle(cfg, profiles)],
                         [build_params(cfg, n, values, profiles)])]
    top = len(stages) - 1
    own = []
    for st in stages:
        scfg = stage_config(cfg, st)
        own.append((build_vehicle(scfg, profiles), build_params(scfg, n, _stage_values(values, st.name), profiles)))
    lengths = np.array([float(st.rocket.length) for st in stages])
    offset = [float(lengths[j + 1:].sum()) for j in range(len(stages))]
    vehicles, stacks, ignitions = [], [], []
    for c, st in enumerate(stages):  # the stack of stages c..top flies on stage c's tables and motor
        veh, p = own[c]
        parts = []
        for j in range(c + 1, len(stages)):
            q = own[j][1]
            parts.append((q.dry_mass_kg, q.dry_cg_m + offset[j], q.dry_inertia_kgm2))
            parts += _unburnt(q, offset[j])
        m, x, inertia = mass_properties(p.dry_mass_kg, p.dry_cg_m + offset[c], p.dry_inertia_kgm2, parts)
        shift = offset[c]
        seg = replace(p, dry_mass_kg=np.broadcast_to(m, (n,)).copy(), dry_cg_m=np.broadcast_to(x, (n,)).copy(),
                      dry_inertia_kgm2=np.broadcast_to(inertia, (n,)).copy(),
                      propellant_cg_m=p.propellant_cg_m + shift, nozzle_x_m=p.nozzle_x_m + shift,
                      oxidizer_cg_m=p.oxidizer_cg_m + shift, fuel_cg_m=p.fuel_cg_m + shift,
                      config_index=np.full(n, float(c)))
        ignitions.append(_ignition(st, values) if c > 0 else {})
        extra = (_separation(st) if c < top else {}) | ignitions[c]
        stacks.append(replace(seg, **{k: np.broadcast_to(np.asarray(v, float), (n,)).copy()
                                      for k, v in extra.items()}))
        vehicles.append(veh)
    paths = [BodyPath(stages[top].name, vehicles, stacks)]
    for k in range(top):  # a lower stage: the stacks up to its separation, then itself alone
        p = own[k][1]
        alone = replace(p, config_index=np.full(n, float(len(vehicles) + k)), point_mass=np.ones(n),
                        tumble_cd_area_m2=np.full(n, stages[k].tumble_drag_area_m2),
                        **{key: getattr(stacks[k], key) for key in ignitions[k]})  # a motor left unlit lights
        paths.append(BodyPath(stages[k].name, None, stacks[:k + 1] + [alone]))
    every = vehicles + [own[k][0] for k in range(top)]  # a lone lower stage: its own drag under canopy
    return [replace(path, vehicles=every) for path in paths]
