"""Pieces shared by the one-stage and the multi-stage import: the error, the motor's mount,
casing and file, the tables written beside the config."""

from __future__ import annotations

import re
import unicodedata
from pathlib import Path

from srtfs.errors import InputError
from srtfs.formats.openrocket import Placed, motor_mounts
from srtfs.formats.openrocket.mass import Body
from srtfs.importer.motor import ImportedMotor, eng_text


class DesignError(InputError):
    """The design cannot be imported (refused components, a stage without a motor, ...)."""


def word(text: str, fallback: str, used: set[str] | None = None, lower: bool = False) -> str:
    """A config name (an ASCII word: letters, digits, _ or -, a letter or _ first) from a design's
    name: accents dropped (Été → Ete), other characters to _, ``fallback`` when nothing is left,
    and numbered _2, _3, ... past the names in ``used`` (then added to it)."""
    plain = "".join(c for c in unicodedata.normalize("NFKD", text) if not unicodedata.combining(c))
    base = re.sub(r"[^A-Za-z0-9_-]+", "_", plain).strip("_-")
    base = (base.lower() if lower else base)[:40] or fallback
    if not re.match(r"[A-Za-z_]", base):
        base = f"{fallback}_{base}"
    if used is None:
        return base
    name, i = base, 2
    while name in used:
        name, i = f"{base[:36]}_{i}", i + 1
    used.add(name)
    return name


def slug(text: str) -> str:
    return word(text, "rocket", lower=True)


def casing(motor: ImportedMotor, nozzle_m: float) -> Body:
    mass = max(motor.total_kg - motor.propellant_kg, 0.0)
    r, length = motor.diameter_m / 2, motor.length_m
    return Body(mass, nozzle_m - length / 2, mass * (3 * r * r + length * length) / 12)


def write_table(path: Path, mach, values, source: str, what: str = "cd") -> None:
    label = {"cd": "CD", "cn_alpha": "CN_alpha (per rad)", "cp": "CP (m from the nose tip)"}[what]
    lines = [f"# {label} against Mach ({source}); srtfs import", f"mach,{what}"]
    lines += [f"{m:.4f},{c:.6f}" for m, c in zip(mach, values, strict=False)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def the_mount(tree: Placed, design_path: Path, config_id: str | None, sim=None):
    mounts = motor_mounts(tree, config_id)
    if not mounts:
        of = f" (simulation '{sim.name}')" if sim is not None else ""
        raise DesignError(f"{design_path}: no motor in the motor configuration "
                          f"{config_id or '(none)'}{of} of stage '{tree.part.name}'")
    if len(mounts) > 1:
        names = ", ".join(f"{m.designation} in '{m.mount}'" for m in mounts)
        raise DesignError(f"{design_path}: several motor mounts burn together ({names}); "
                          "srtfs flies one motor per stage")
    return mounts[0]


def motor_notes(motor: ImportedMotor, mount, notes: list[str], one_stage: bool = True) -> None:
    notes.append(f"motor {motor.manufacturer} {motor.designation}: {motor.source}; "
                 f"propellant {motor.propellant_kg * 1e3:.4g} g, casing "
                 f"{(motor.total_kg - motor.propellant_kg) * 1e3:.4g} g at mid-length")
    if mount.count > 1:
        notes.append(f"motor cluster of {mount.count}: one motor of {mount.count}x thrust and "
                     "mass on the axis")
    if one_stage and (mount.ignition_event not in ("automatic", "launch") or mount.ignition_delay_s):
        notes.append(f"ignition '{mount.ignition_event}' + {mount.ignition_delay_s:g} s: "
                     "srtfs ignites at launch")


def write_motor(motor: ImportedMotor, out: Path, prefix: str = "") -> Path:
    """The motor file: a user's file copied as is, else the curve written as .eng (``prefix``
    keeps the rebuilt curves of several stages apart)."""
    if motor.copy_from is not None:
        path = out / "motors" / motor.copy_from.name
        path.write_bytes(motor.copy_from.read_bytes())
    else:
        path = out / "motors" / f"{prefix}{slug(motor.designation)}.eng"
        path.write_text(eng_text(motor, re.sub(r"\s+", "-", motor.designation)), encoding="utf-8")
    return path
