"""OpenRocket design → srtfs config: ``import_ork(design, out_dir, ...) -> ImportResult``.

Writes ``<name>.yaml``, its motor file (``motors/``), its drag table (``aero/``) and
``IMPORT_NOTES.md`` listing every approximation; the config loads, checks and flies unchanged.
Reading and weighing the design is :mod:`srtfs.formats.openrocket`; this layer sits just above
``srtfs.config`` (it validates what it writes with ``load_config``).
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from srtfs.errors import InputError
from srtfs.formats.files import kind
from srtfs.formats.openrocket import MassProperties, Placed, combine, place, read_ork, stage_mass
from srtfs.formats.openrocket.mass import Body, overrides
from srtfs.formats.openrocket.reader import FILE_VERSIONS
from srtfs.importer import aero, conditions
from srtfs.importer.common import (
    DesignError,
    casing,
    motor_notes,
    slug,
    the_mount,
    write_motor,
    write_table,
)
from srtfs.importer.motor import MotorNotFound, resolve
from srtfs.importer.notes import notes_markdown
from srtfs.importer.stages import build_stages, stage_table

__all__ = ["DesignError", "ImportResult", "MotorNotFound", "import_ork"]


@dataclass
class ImportResult:
    config_path: Path
    notes_path: Path
    files: list[Path]
    config: object  # the loaded srtfs Config
    notes: list[str]
    stages: list[MassProperties]  # per stage, structure only (top stage first)
    liftoff_mass_kg: float
    liftoff_cg_m: float
    openrocket: dict = field(default_factory=dict)  # the chosen simulation's summary figures
    unchanged: list[Path] = field(default_factory=list)  # of ``files``: already there, the same bytes


def _round(value):
    if isinstance(value, float):
        return float(f"{value:.7g}") if math.isfinite(value) else value
    if isinstance(value, dict):
        return {k: _round(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_round(v) for v in value]
    return value


def _active_stages(design, config_id: str | None, trees: list[Placed]) -> list[Placed]:
    for el in design.rocket.element.findall("motorconfiguration"):
        if el.get("configid") == config_id:
            inactive = {int(s.get("number", -1)) for s in el.findall("stage")
                        if (s.get("active") or "true").lower() == "false"}
            active = [t for i, t in enumerate(trees) if i not in inactive]
            if not active:
                raise DesignError(f"{design.path}: every stage is inactive in the motor configuration "
                                  f"of the simulation; nothing flies (activate a stage in OpenRocket)")
            return active
    return trees


def _default_config_id(design) -> str | None:
    configs = design.rocket.element.findall("motorconfiguration")
    chosen = next((c for c in configs if (c.get("default") or "") == "true"), None)
    chosen = chosen if chosen is not None else (configs[0] if configs else None)
    return chosen.get("configid") if chosen is not None else None


def _flying_stages(design, config_id: str | None):
    """(placed trees, per-stage masses, the stages that fly), top first."""
    trees = place(design)
    stage_props = [stage_mass(tree) for tree in trees]
    return trees, stage_props, _active_stages(design, config_id, trees)


def _write_drag(path: Path, frame, sim, drag_table, notes: list[str]) -> None:
    if drag_table is not None:
        notes.append(f"drag: OpenRocket's own CD against Mach from simulation '{sim.name}' "
                     f"(ascent, Mach {drag_table[0][0]:.2f} to {drag_table[0][-1]:.2f}; held "
                     "constant beyond); the same table power-on and power-off")
        write_table(path, *drag_table, f"OpenRocket simulation '{sim.name}'")
        return
    elevation = sim.condition("launchaltitude", 0.0) if sim is not None else 0.0
    mach, cd = aero.buildup_cd(frame, elevation)
    notes.append("drag: srtfs drag build-up from the geometry (friction with the surface "
                 f"finish's roughness, {frame.roughness_m * 1e6:g} µm, nose, fins, boattail, base) "
                 "plus OpenRocket's launch-lug, "
                 "rail-button and rounded/airfoil fin-edge drag; the same table power-on "
                 "and power-off, as OpenRocket")
    write_table(path, mach, cd, "srtfs drag build-up of the imported geometry")


def _rocket_section(frame, dry: MassProperties, cd_name: str) -> dict:
    return {
        "diameter": frame.diameter_m, "length": frame.length_m,
        "dry_mass": dry.mass_kg, "dry_cg": dry.cg_m, "dry_pitch_inertia": dry.pitch_inertia_kgm2,
        "aerodynamics": {"barrowman": True, "cd_power_off": f"aero/{cd_name}",
                         "cd_power_on": f"aero/{cd_name}"},
        "geometry": frame.geometry(),
    }


def import_ork(
    design_path: str | Path,
    out_dir: str | Path | None = None,
    simulation: str | None = None,
    motors_dir: str | Path | None = None,
    drag_from_simulation: bool = False,
    overwrite: bool = False,
) -> ImportResult:
    """Import an OpenRocket design; see docs/import.md. Errors are ``InputError`` (exit 2).

    The files are written into a staging folder inside ``out_dir`` first and moved into place
    only when the whole import succeeded: a failing import leaves the folder as it was, and a
    file of the folder that would change is replaced only with ``overwrite`` (one with the
    very same bytes, e.g. a motor file copied from ``--motors`` onto itself, is no change)."""
    from srtfs.config import load_config

    design_path = Path(design_path)
    out = Path(out_dir) if out_dir is not None else Path.cwd()
    what = kind(out)
    if what not in ("missing", "a folder"):
        raise InputError(f"-o {out}: exists and is {what or 'a file'}, not a folder")
    design = read_ork(design_path)
    if design.refused:
        raise DesignError(f"{design_path}: cannot import {', '.join(design.refused)} "
                          "(no such component in srtfs; remove it or model it by hand)")
    created = what == "missing"
    try:
        out.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".srtfs-import-", dir=out))
    except OSError as exc:
        raise InputError(f"-o {out}: cannot write there ({exc.strerror or exc})") from None
    try:
        try:
            config_path, notes_path, files, notes, stage_props, liftoff, sim = _write_import(
                design, design_path, stage, simulation, motors_dir, drag_from_simulation)
        except MotorNotFound as exc:  # (named with the design it is missing from)
            raise MotorNotFound(str(exc) if str(exc).startswith("--motors") else f"{design_path}: {exc}") from None
        _validate(config_path, design_path)  # (before anything reaches the folder)
        moved, unchanged = _move_into(stage, out, overwrite)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if created and not any(out.iterdir()):
            out.rmdir()  # a folder the failed import made: gone again
    config_path, notes_path = moved[config_path], moved[notes_path]
    written = list(dict.fromkeys([config_path, *(moved[f] for f in files), notes_path]))  # (a shared motor once)
    return ImportResult(config_path, notes_path, written,
                        load_config(config_path), notes, stage_props, liftoff.mass_kg,
                        liftoff.cg_m, dict(sim.summary) if sim is not None else {}, unchanged)


def _validate(staged: Path, design_path: Path) -> None:
    """Load the staged config as ``srtfs check`` would: a design whose values make no valid
    config (a parachute of no area, a rod of no length) is refused naming the design, with the
    config key and the value it gave, and nothing is written."""
    from srtfs.config import load_config
    from srtfs.errors import SrtfsError

    try:
        load_config(staged)
    except SrtfsError as exc:
        # the staging folder is gone once refused: its files by their place in the import
        text = str(exc).replace(f"{staged}: ", "").replace(str(staged), staged.name)
        text = text.replace(f"{staged.parent}{os.sep}", "")
        raise DesignError(f"{design_path}: its values make no valid config: {text}") from None


def _move_into(stage: Path, out: Path, overwrite: bool) -> tuple[dict[Path, Path], list[Path]]:
    """Move every file written under ``stage`` to the same place under ``out``: ({staged:
    final}, the finals already there with the same bytes, left untouched). Refuses (before
    moving any) a file of ``out`` it would change, unless ``overwrite``."""
    staged = sorted(p for p in stage.rglob("*") if p.is_file())
    final = {p: out / p.relative_to(stage) for p in staged}
    unchanged = []
    for p, target in final.items():
        what = kind(target)
        if what == "missing":
            continue
        if what is not None:
            raise InputError(f"-o {out}: {target} is {what}; the import writes a file there")
        if target.read_bytes() == p.read_bytes():
            unchanged.append(target)
        elif not overwrite:
            raise InputError(f"-o {out}: {target} exists; use --overwrite to replace it")
    for p, target in final.items():
        if target not in unchanged:
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(p, target)
    return final, unchanged


def _write_import(design, design_path, out, simulation, motors_dir, drag_from_simulation):
    """Write the config, its files and the notes into ``out``; (config, notes, files, notes' lines,
    stage properties, liftoff mass properties, the simulation used)."""
    notes = [f"component not read (unknown to the importer): {u}" for u in design.unknown]
    sim = design.simulation(simulation)
    if design.version not in FILE_VERSIONS:
        version = "no document version" if design.version is None else f"document version {design.version!r}"
        warnings.warn(f"{design_path}: {version} (written by '{design.creator}'), not one OpenRocket "
                      f"reads ({FILE_VERSIONS[0]}–{FILE_VERSIONS[-1]}); read as the newest, so check "
                      "the imported config", stacklevel=2)
        notes.append(f"{version} of the design is not one OpenRocket reads; read as "
                     f"{FILE_VERSIONS[-1]}")
    if sim is not None and sim.status == "outdated":
        warnings.warn(f"{design_path}: simulation '{sim.name}' is outdated in the design (changed since it "
                      "was run): OpenRocket's stored figures, and a motor rebuilt from its series, are of "
                      "the design as it was then; run it again in OpenRocket and save", stacklevel=2)
        notes.append(f"simulation '{sim.name}' is outdated in the design: its stored figures are of an "
                     "earlier version of it")
    config_id = sim.config_id if sim is not None else _default_config_id(design)
    trees, stage_props, flying = _flying_stages(design, config_id)
    name = slug(design.name)
    for folder in ("motors", "aero"):
        (out / folder).mkdir(parents=True, exist_ok=True)
    cfg = {"name": name, **conditions.site_and_air(sim, notes)}
    if len(flying) > 1 and flying != trees[:len(flying)]:
        raise DesignError(f"{design_path}: the active stages of the motor configuration are not "
                          "the top ones; srtfs stacks stages from the top nose tip down")
    if len(flying) > 1:
        if drag_from_simulation and (sim is None or aero.simulation_cd(sim) is None):
            raise DesignError(f"{design_path}: --drag-from-simulation: no stored simulation "
                              "with Drag coefficient and Mach number series")
        entries, files, liftoff, rows = build_stages(
            design, design_path, sim, config_id, flying, motors_dir, drag_from_simulation, out,
            name, notes)
        cfg["stages"] = entries
        dry, extra = None, stage_table(rows)
    else:
        files, liftoff, dry = _one_stage(cfg, design, design_path, sim, config_id, trees,
                                         stage_props, flying[0], motors_dir,
                                         drag_from_simulation, out, name, notes)
        extra = []
    config_path = out / f"{name}.yaml"
    header = (f"# Imported from {design_path.name} ({design.creator}) by `srtfs import`"
              + (f", simulation '{sim.name}'" if sim else "") + ". See IMPORT_NOTES.md.\n")
    config_path.write_text(header + yaml.safe_dump(_round(cfg), sort_keys=False), encoding="utf-8")
    notes_path = out / "IMPORT_NOTES.md"
    notes_path.write_text(
        notes_markdown(design, sim, stage_props, liftoff, dry, notes, config_path.name, extra),
        encoding="utf-8",
    )
    return config_path, notes_path, files, notes, stage_props, liftoff, sim


def _one_stage(cfg, design, design_path, sim, config_id, trees, stage_props, tree, motors_dir,
               drag_from_simulation, out, name, notes):
    """Fill ``cfg`` with the one stage's rocket, motor and recovery; (files, liftoff, dry)."""
    mount = the_mount(tree, design_path, config_id, sim)
    drag_table = aero.simulation_cd(sim) if (drag_from_simulation and sim is not None) else None
    if drag_from_simulation and drag_table is None:
        raise DesignError(f"{design_path}: --drag-from-simulation: no stored simulation with "
                          "Drag coefficient and Mach number series")
    motor = resolve(mount, sim, Path(motors_dir) if motors_dir is not None else None)
    motor_notes(motor, mount, notes)
    notes += [f"override honoured: {o}" for o in overrides(tree)]
    frame = aero.airframe(tree)
    notes += frame.notes
    structure = stage_props[trees.index(tree)]
    dry = combine(structure.bodies + [casing(motor, mount.nozzle_m)])
    liftoff = combine(dry.bodies + [Body(motor.propellant_kg, mount.nozzle_m - motor.length_m / 2)])
    motor_file = write_motor(motor, out)
    cd_file = out / "aero" / f"{name}_cd.csv"
    _write_drag(cd_file, frame, sim, drag_table, notes)
    cfg["rocket"] = _rocket_section(frame, dry, cd_file.name)
    cfg["motor"] = {"thrust_curve": f"motors/{motor_file.name}", "position": mount.nozzle_m,
                    "propellant_mass": motor.propellant_kg}
    if motor.copy_from is not None:
        cfg["motor"]["name"] = motor.designation
    cfg["recovery"] = conditions.recovery([tree], mount, motor.burn_time_s, config_id, notes)
    return [motor_file, cd_file], liftoff, dry
