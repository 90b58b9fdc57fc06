"""A multi-stage OpenRocket design as a ``stages:`` config (SPEC §7, docs/stages.md).

Each flying OpenRocket stage (OpenRocket lists them top first) becomes one entry of ``stages:``
(bottom first): its own ``rocket`` (diameter, length, dry mass, dry CG and pitch inertia from
that stage's own top), ``motor`` (nozzle from its top), ``separation`` (the stage below the
next one leaves), ``ignition`` (upper stages), ``recovery`` (the devices inside it).
Aerodynamics: the tables of stage c describe the stack of stages c..top (SPEC §7): CN_alpha
and CP (from the stack's nose tip) summed over the nose, every fin set and the boattail, and
the drag build-up over the stacked geometry, written as tables; the top stage alone flies on
Barrowman from its geometry as a one-stage import does. OpenRocket's timeline (ignition and
separation events and their delays) becomes srtfs's burnout / time / altitude triggers; where
it has no counterpart, the closest is taken and noted.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.config.models_stages import BROADSIDE_CD
from srtfs.core.records import RESERVED_BODY_NAMES
from srtfs.formats.openrocket import Placed, combine, stage_mass, walk
from srtfs.formats.openrocket.layout import fin_count, fin_points, polygon_area_centroid, profile
from srtfs.formats.openrocket.mass import Body, outer_samples, overrides
from srtfs.importer import aero, conditions
from srtfs.importer.common import casing, motor_notes, the_mount, word, write_motor, write_table
from srtfs.importer.motor import (
    ImportedMotor,
    MotorNotFound,
    burn_windows,
    find_in_folder,
    from_file,
    from_window,
    not_in_folder,
)


@dataclass
class StageRow:
    """What one stage became, for the notes and the result."""

    name: str
    openrocket: str
    offset_m: float
    rocket: dict
    motor: ImportedMotor
    separation: str
    ignition: str


# OpenRocket's drag of a tumbling stage (BasicTumbleStepper, from its technical documentation):
# C_D 1.42 on the fins' one-side area times an efficiency by fin count, 0.56 on the bodies' side
# silhouette (nose cones, transitions and body tubes: the integral of 2 r over their length)
TUMBLE_CD_FINS, TUMBLE_CD_BODIES = 1.42, 0.56
FIN_EFFICIENCY = (0.0, 0.5, 1.0, 1.41, 1.81, 1.73, 1.90, 1.85)  # by fin count; more than 7 take the last


def tumble_cd_area(tree: Placed) -> float:
    """The drag area (m²) OpenRocket gives the stage ``tree`` when it tumbles."""
    fins = bodies = 0.0
    for node in walk(tree):
        if node.kind.endswith("finset"):
            count = fin_count(node.part)
            one_fin = polygon_area_centroid(fin_points(node.part))[0]
            fins += one_fin * FIN_EFFICIENCY[min(max(count, 0), len(FIN_EFFICIENCY) - 1)]
        elif node.kind in ("nosecone", "transition", "bodytube"):  # (as OpenRocket integrates a planform)
            xs, radii = outer_samples(profile(node.part))
            bodies += float(np.sum((radii[:-1] + radii[1:]) * np.diff(xs)))  # ∫ 2 r dx, trapezoids
    return TUMBLE_CD_FINS * fins + TUMBLE_CD_BODIES * bodies


def _event(text: str | None, default: str) -> str:
    return re.sub(r"[^a-z]", "", (text or default).lower())


def _separation_setting(stage: Placed, config_id: str | None) -> tuple[str, float, float]:
    """(event, delay, altitude) of a stage's separation, the configuration's own first."""
    el = stage.part.element
    for conf in el.findall("separationconfiguration"):
        if conf.get("configid") == config_id:
            el = conf
            break
    part = stage.part
    return (_event(el.findtext("separationevent"), "upperignition"),
            part.checked("separationdelay", (el.findtext("separationdelay") or "0").strip() or "0"),
            part.checked("separationaltitude", (el.findtext("separationaltitude") or "0").strip() or "0"))


def _ordinal(n: int) -> str:
    return f"{n}{'th' if 10 <= n % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(n % 10, 'th')}"


def _names(order: list[Placed], notes: list[str]) -> list[str]:
    """The stages' config names (bottom first): OpenRocket's, made words. A name that is one
    stage's alone stays; where stages share one (OpenRocket allows it) the bottom one keeps it and
    those above are numbered _2, _3, ... past every name taken; a name of a stored event or
    variable (a body's store group sits beside those) is numbered too. Each numbered one: a note."""
    bases = [word(tree.part.name, "stage", lower=True) for tree in order]
    own = {b for b in bases if bases.count(b) == 1 and b not in RESERVED_BODY_NAMES}
    used = own | RESERVED_BODY_NAMES
    names = []
    for k, (tree, base) in enumerate(zip(order, bases, strict=True)):
        name = base if base in own else word(tree.part.name, "stage", used, lower=True)
        if name != base:
            why = (f"'{base}' is the name of a stored event or variable" if base in RESERVED_BODY_NAMES
                   else f"a stage below is also '{base}', and the config's stage names are unique")
            notes.append(f"stage '{name}': OpenRocket's stage '{tree.part.name}' "
                         f"({_ordinal(len(order) - k)} from the top) is named '{name}' in the "
                         f"config: {why}")
        names.append(name)
    return names


def _motors(order, names, mounts, sim, folder: Path | None) -> list[ImportedMotor]:
    """Each stage's motor (bottom first): from ``folder`` by designation, else rebuilt from
    the stored flight, top stage first: the top burn's samples hold its motor alone. A lower
    stage with the same motor as a stage above takes that one: in OpenRocket 24.12's stored
    ``Motor mass`` series the unlit motors above lose mass during a lower burn too (OpenRocket's
    three-stage example: the first burn's series falls by all three motors' propellant), so a
    lower burn's fit is the last resort (less the full motors above)."""
    windows = burn_windows(sim) if sim is not None else []
    out: list[ImportedMotor | None] = [None] * len(order)
    for k in reversed(range(len(order))):
        mount = mounts[k]
        if folder is not None:
            if not folder.is_dir():
                raise MotorNotFound(f"--motors {folder}: not a folder")
            hit = find_in_folder(mount, folder)
            if hit is not None:
                out[k] = from_file(mount, *hit)
                continue
        above = next((j for j in range(k + 1, len(order)) if out[j].designation == mount.designation
                      and out[j].manufacturer == mount.manufacturer), None)
        if above is not None:  # a lower burn's Motor mass series is not reliable (below)
            same = out[above]
            out[k] = ImportedMotor(**{**same.__dict__, "delays": (
                "P" if mount.delay_s is None else f"{mount.delay_s:g}"), "source": same.source + (
                f"; the same motor as stage '{names[above]}' above")})
            continue
        if sim is not None and len(windows) == len(order):
            carried = sum(m.total_kg for m in out[k + 1:])
            out[k] = from_window(mount, sim, windows[k], carried)
        if out[k] is None:
            where = (f"in {folder} ({not_in_folder(mount, folder)})" if folder is not None
                     else "(no --motors folder given)")
            how = ("no stored simulation" if sim is None else
                   f"simulation '{sim.name}' holds {len(windows)} motor burns for "
                   f"{len(order)} stages")
            raise MotorNotFound(
                f"motor {mount.manufacturer} {mount.designation} of stage '{names[k]}' (OpenRocket's "
                f"'{order[k].part.name}') not found {where}, and {how} to rebuild it from; give --motors DIR")
    return out


def _upper_ignition(mount, burnout_s: float, eject_s: float | None) -> float | None:
    """OpenRocket's ignition time (after launch) of an upper stage's motor; None: never."""
    event, delay = _event(mount.ignition_event, "automatic"), mount.ignition_delay_s
    if event in ("automatic", "ejection", "ejectioncharge"):
        return None if eject_s is None else eject_s + delay
    if event == "burnout":
        return burnout_s + delay
    if event == "launch":
        return delay
    return None


def _timeline(order, mounts, motors, sim, config_id, notes, names):
    """Per stage (bottom first): separation dict (None for the top), ignition dict (None for
    the bottom), nominal ignition and separation times after launch, and their summaries."""
    n = len(order)
    or_sep = sorted({t for t, kind in sim.events if kind == "stageseparation"}) if sim else []
    ign_s, sep_s = [0.0] * n, [None] * n
    seps, igns, sep_text, ign_text = [None] * n, [None] * n, ["—"] * n, ["at launch"] + [""] * (n - 1)
    bottom = _event(mounts[0].ignition_event, "automatic")
    if bottom not in ("automatic", "launch") or mounts[0].ignition_delay_s:
        notes.append(f"stage '{names[0]}': ignition '{bottom}' + "
                     f"{mounts[0].ignition_delay_s:g} s; srtfs lights the bottom stage at launch")
    for k in range(n - 1):
        name, upper = names[k], names[k + 1]
        burnout = ign_s[k] + motors[k].burn_time_s
        eject = None if mounts[k].delay_s is None else burnout + mounts[k].delay_s
        t_ign = _upper_ignition(mounts[k + 1], burnout, eject)
        event, delay, altitude = _separation_setting(order[k], config_id)
        exact = True
        if event == "upperignition" and t_ign is not None and t_ign + delay >= burnout:
            sep, when = {"trigger": "burnout", "delay": t_ign + delay - burnout}, t_ign + delay
        elif event == "burnout":
            sep, when = {"trigger": "burnout", "delay": delay}, burnout + delay
        elif event == "ejection" and eject is not None:
            sep, when = {"trigger": "burnout", "delay": eject + delay - burnout}, eject + delay
        elif event in ("launch", "ignition"):
            when = (0.0 if event == "launch" else ign_s[k]) + delay
            sep = {"trigger": "time", "time": when}
        elif event == "altitudeascending":
            sep, when = {"trigger": "altitude", "altitude": altitude, "delay": delay}, None
            if k < len(or_sep):
                when = or_sep[k]
        else:
            sep, when, exact = {"trigger": "burnout", "delay": delay}, burnout + delay, False
        seps[k], sep_s[k] = sep, when
        sep_text[k] = f"OpenRocket '{event}' + {delay:g} s → " + ", ".join(
            f"{key} {value:.4g}" if isinstance(value, float) else f"{key} {value}"
            for key, value in sep.items())
        notes.append(f"stage '{name}': separation {sep_text[k]}"
                     + (f" (nominally {when:.4g} s after launch)" if when is not None else ""))
        if not exact:
            notes.append(f"stage '{name}': separation event '{event}' + {delay:g} s has no srtfs "
                         f"counterpart here; the closest, trigger: burnout + {delay:g} s, is used")
        ign = {"delay": 0.0}
        if t_ign is None:
            ign["failure_probability"] = 1.0
            notes.append(f"stage '{upper}': its motor never lights in OpenRocket's setting "
                         f"('{mounts[k + 1].ignition_event}'{', plugged motor below' if eject is None else ''}); "
                         "ignition.failure_probability: 1")
        elif when is not None and t_ign >= when:
            ign["delay"] = t_ign - when
        else:
            notes.append(f"stage '{upper}': OpenRocket lights it at {t_ign:.4g} s, before or "
                         "without a known separation; srtfs lights an upper stage only after "
                         "it separates: ignition at separation (delay 0)")
        igns[k + 1] = ign
        ign_s[k + 1] = (when if when is not None else burnout) + ign["delay"]
        ign_text[k + 1] = (f"OpenRocket '{mounts[k + 1].ignition_event}' + "
                           f"{mounts[k + 1].ignition_delay_s:g} s → delay {ign['delay']:.4g} s "
                           f"after separation (nominally {ign_s[k + 1]:.4g} s after launch)")
        notes.append(f"stage '{upper}': ignition {ign_text[k + 1]}")
    return seps, igns, ign_s, sep_s, sep_text, ign_text


def _stack_root(design, trees: list[Placed]) -> Placed:
    """The stages of ``trees`` (top first) under one root: a stack's geometry."""
    root = Placed(design.rocket, 0.0, sum(t.length_m for t in trees), -1)
    root.children = list(trees)
    return root


def _stage_diameter(tree: Placed) -> float:
    radii = [max(profile(n.part).fore_m, profile(n.part).aft_m)
             for n in walk(tree) if n.kind in ("nosecone", "transition", "bodytube")]
    return 2 * max(radii) if radii else 0.0


def _aero_files(design, order, k, sim, sep_or, drag_from_simulation, out, prefix, notes, diameter):
    """The aerodynamics section of stage k's ``rocket`` (the stack of stages k..top)."""
    stack = _stack_root(design, list(reversed(order[k:])))
    frame = aero.airframe(stack, every_fin=True)
    if k == 0:
        notes += [f"stack: {note}" for note in frame.notes]
    elevation = sim.condition("launchaltitude", 0.0) if sim is not None else 0.0
    cd_given = None
    if drag_from_simulation:
        t_from = sep_or[k - 1] if 0 < k <= len(sep_or) else -math.inf
        t_to = sep_or[k] if k < len(sep_or) else math.inf
        table = aero.simulation_cd(sim, t_from, t_to)
        if table is None:
            notes.append(f"drag of stage {k + 1}'s stack: the stored simulation has too few "
                         "samples for it; the drag build-up is used")
        else:
            cd_given = np.interp(aero.DRAG_MACH, *table)
    tables = aero.stack_tables(frame, elevation, cd_given)
    scale = (frame.diameter_m / diameter) ** 2  # the tables' reference area is the stage's own
    names = {}
    for what, values in (("cd", tables["cd"] * scale), ("cn_alpha", tables["cn_alpha"] * scale),
                         ("cp", tables["cp"])):
        path = out / "aero" / f"{prefix}_{what}.csv"
        source = (f"the stack of {', '.join(t.part.name for t in reversed(order[k:]))}, "
                  + ("OpenRocket's CD" if cd_given is not None and what == "cd" else "srtfs Barrowman and drag build-up"))
        write_table(path, tables["mach"], values, source, what)
        names[what] = path
    return ({"cd_power_off": f"aero/{names['cd'].name}", "cd_power_on": f"aero/{names['cd'].name}",
             "cn_alpha": f"aero/{names['cn_alpha'].name}", "cp": f"aero/{names['cp'].name}"},
            list(names.values()))


def _top_aero(tree, sim, drag_from_simulation, sep_or, out, prefix, notes):
    """The top stage alone: Barrowman from its geometry and a CD table, as a one-stage import."""
    frame = aero.airframe(tree)
    notes += [f"top stage: {note}" for note in frame.notes]
    elevation = sim.condition("launchaltitude", 0.0) if sim is not None else 0.0
    mach, cd = aero.buildup_cd(frame, elevation)
    source = "srtfs drag build-up of the top stage's geometry"
    table = aero.simulation_cd(sim, sep_or[-1] if sep_or else -math.inf) if drag_from_simulation else None
    if table is not None:
        mach, cd, source = *table, f"OpenRocket simulation '{sim.name}' after the last separation"
    else:
        notes.append(f"top stage: the drag build-up of its CD table takes the surface finish's "
                     f"roughness, {frame.roughness_m * 1e6:g} µm")
    path = out / "aero" / f"{prefix}_cd.csv"
    write_table(path, mach, cd, source)
    return frame, {"barrowman": True, "cd_power_off": f"aero/{path.name}",
                   "cd_power_on": f"aero/{path.name}"}, [path]


def build_stages(design, design_path, sim, config_id, flying, motors_dir, drag_from_simulation,
                 out: Path, prefix: str, notes: list[str]):
    """(the ``stages:`` list, files written, the whole vehicle at liftoff from the top nose tip,
    per-stage rows) of the flying stages ``flying`` (OpenRocket's order, top first)."""
    order = list(reversed(flying))
    n = len(order)
    mounts = [the_mount(tree, design_path, config_id, sim) for tree in order]
    folder = Path(motors_dir) if motors_dir is not None else None
    names = _names(order, notes)
    motors = _motors(order, names, mounts, sim, folder)
    seps, igns, ign_s, sep_s, sep_text, ign_text = _timeline(order, mounts, motors, sim,
                                                             config_id, notes, names)
    sep_or = sorted({t for t, kind in sim.events if kind == "stageseparation"}) if sim else []
    files, entries, rows, liftoff_bodies, used = [], [], [], [], set()
    for k, (tree, mount, motor, name) in enumerate(zip(order, mounts, motors, names, strict=True)):
        own: list[str] = []
        motor_notes(motor, mount, own, one_stage=False)
        notes += [f"stage '{name}': {note}" for note in own]
        notes += [f"override honoured: {o}" for o in overrides(tree)]
        structure = stage_mass(tree)
        dry = combine(structure.bodies + [casing(motor, mount.nozzle_m)])
        liftoff_bodies += dry.bodies + [Body(motor.propellant_kg, mount.nozzle_m - motor.length_m / 2)]
        offset = tree.x_m
        stage_prefix = f"{prefix}_{name}"
        if k == n - 1:
            frame, aerodynamics, written = _top_aero(tree, sim, drag_from_simulation, sep_or, out,
                                                     stage_prefix, notes)
            diameter, geometry = frame.diameter_m, frame.geometry()
        else:
            diameter, geometry = _stage_diameter(tree), None
            aerodynamics, written = _aero_files(design, order, k, sim, sep_or, drag_from_simulation,
                                                out, stage_prefix, notes, diameter)
        files += written
        rocket = {"diameter": diameter, "length": tree.length_m, "dry_mass": dry.mass_kg,
                  "dry_cg": dry.cg_m - offset, "dry_pitch_inertia": dry.pitch_inertia_kgm2,
                  "aerodynamics": aerodynamics}
        if geometry is not None:
            rocket["geometry"] = geometry
        motor_file = write_motor(motor, out, f"{name}_")
        files.append(motor_file)
        entry = {"name": name, "rocket": rocket,
                 "motor": {"thrust_curve": f"motors/{motor_file.name}",
                           "position": mount.nozzle_m - offset,
                           "propellant_mass": motor.propellant_kg}}
        if motor.copy_from is not None:
            entry["motor"]["name"] = motor.designation
        if seps[k] is not None:
            entry["separation"] = seps[k]
        if igns[k] is not None:
            entry["ignition"] = igns[k]
        entry["recovery"] = conditions.recovery(
            [tree], mount, ign_s[k] + motor.burn_time_s, config_id, notes, used=used,
            separation_s=sep_s[k - 1] if k > 0 else None)
        if k < n - 1:  # (the top stage flies its own aerodynamics to the ground)
            entry["tumble_cd_area"] = tumble_cd_area(tree)
            notes.append(f"stage '{name}': tumble_cd_area {entry['tumble_cd_area']:.4g} m² from "
                         "OpenRocket's tumble model (C_D 1.42 on the fins' side area times the "
                         "fin-count efficiency, 0.56 on the bodies' side silhouette), used while it "
                         "has no recovery open after separation; srtfs's broadside default would be "
                         f"{BROADSIDE_CD * tree.length_m * diameter:.3g} m² (C_D {BROADSIDE_CD:g} on length x diameter)")
        entries.append(entry)
        rows.append(StageRow(name, tree.part.name, offset, rocket, motor, sep_text[k], ign_text[k]))
    notes.append("aerodynamics: each lower stage's tables are its stack's (that stage and every "
                 "stage above): Barrowman CN_alpha and CP from the stack's nose tip summed over "
                 "the nose, every fin set and the boattail, and the drag build-up over the stacked "
                 "geometry; the top stage flies on Barrowman from its own geometry. No pitch "
                 "damping from the geometry in the lower stages' tables (srtfs's default applies)")
    return entries, files, combine(liftoff_bodies), rows


def stage_table(rows: list[StageRow]) -> list[str]:
    """IMPORT_NOTES.md lines: the ``stages:`` entries, bottom first."""
    lines = ["", "## Stages (the config's `stages:`, bottom first)", "",
             "| stage | OpenRocket stage | top from the nose tip | length | diameter | dry mass "
             "(with casing) | dry CG from its top | pitch inertia | motor | propellant | "
             "separation | ignition |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rk = r.rocket
        lines.append(f"| {r.name} | {r.openrocket} | {r.offset_m:.4g} m | {rk['length']:.4g} m | "
                     f"{rk['diameter']:.4g} m | {rk['dry_mass']:.5g} kg | {rk['dry_cg']:.4g} m | "
                     f"{rk['dry_pitch_inertia']:.4g} kg m² | {r.motor.designation} | "
                     f"{r.motor.propellant_kg * 1e3:.4g} g | {r.separation} | {r.ignition} |")
    return lines


__all__ = ["StageRow", "build_stages", "stage_table"]
