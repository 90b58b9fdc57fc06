"""rocket.geometry.roughness, read by the drag build-up alone: written beside a drag the
build-up does not make (CD tables, a RASAero export, a constant cd), one note says it is unused,
in `srtfs check` and `srtfs run` (docs/config.md)."""

from __future__ import annotations

import json
import pathlib

import pytest

from srtfs.cli import main
from srtfs.config import load_config, with_values
from test_config import CONFIG, write_project

REPO = pathlib.Path(__file__).resolve().parents[1]
TABLES_NOTE = ("rocket.geometry.roughness unused: the CD tables (rocket.aerodynamics.cd_power_off, "
               "cd_power_on) replace the drag build-up, which alone reads it")
CD_TABLES = "    cd_power_off: aero/cd_off.csv\n    cd_power_on: aero/cd_on.csv\n"


def _notes(tmp_path, text: str = CONFIG) -> list[str]:
    return load_config(write_project(tmp_path, text)).notes


def _about(notes: list[str], key: str) -> list[str]:
    return [n for n in notes if n.startswith(key) or f".{key}" in n.split(" ", 1)[0]]


def test_roughness_beside_cd_tables_is_one_note_in_check_and_run(tmp_path, capsys):
    path = write_project(tmp_path)  # CD tables and a geometry with roughness: 20 um
    capsys.readouterr()
    assert main(["check", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    assert _about(json.loads(captured.out)["notes"], "rocket.geometry.roughness") == [TABLES_NOTE]
    assert captured.err.count(f"note: {TABLES_NOTE}") == 1, captured.err
    # (this rocket never leaves the rail, exit code 1: the notes come before any flight)
    assert main(["run", str(path), "-o", str(tmp_path / "r.h5"), "--flights", "2", "-q",
                 "--workers", "1"]) in (0, 1)
    err = capsys.readouterr().err
    assert err.count(f"note: {TABLES_NOTE}") == 1, err


@pytest.mark.parametrize(("aero", "noted"), [
    (CD_TABLES, None),  # roughness left at its default: nothing written, nothing to say
    ("    barrowman: true\n", None),  # the build-up runs: it reads the roughness
    ("    cd: 0.5\n", "rocket.geometry.roughness unused: the constant cd (rocket.aerodynamics.cd) "
                     "replaces the drag build-up, which alone reads it"),
    ("    cd_power_off: aero/cd_off.csv\n", "rocket.geometry.roughness unused: the CD table "
     "(rocket.aerodynamics.cd_power_off) replaces the drag build-up, which alone reads it"),
])
def test_roughness_is_noted_only_when_written_and_the_build_up_does_not_run(aero, noted, tmp_path):
    text = CONFIG.replace(CD_TABLES, aero)
    if noted is None and aero == CD_TABLES:
        text = text.replace("    roughness: 20 um\n", "")
    assert _about(_notes(tmp_path, text), "rocket.geometry.roughness") == ([noted] if noted else [])


def test_a_motor_diameter_beside_cd_tables_is_not_noted(tmp_path):
    """The build-up alone reads motor.diameter too (the power-on base), but it describes the
    motor (an inline curve has no other place for it): not noted."""
    text = CONFIG.replace("  position: 3.2 m\n", "  position: 3.2 m\n  diameter: 98 mm\n", 1)
    assert _about(_notes(tmp_path, text), "motor.diameter") == []


def test_a_stage_s_roughness_is_named_with_its_stage(tmp_path):
    text = (REPO / "configs" / "two_stage.yaml").read_text(encoding="utf-8")
    text = text.replace("position: 1.78 m, thickness: 3 mm}\n",
                        "position: 1.78 m, thickness: 3 mm}\n        roughness: 60 um\n")
    path = tmp_path / "two_stage.yaml"
    path.write_text(text, encoding="utf-8")
    (tmp_path / "motors").symlink_to(REPO / "configs" / "motors")
    assert _about(load_config(path).notes, "rocket.geometry.roughness") == [
        "stages.sustainer.rocket.geometry.roughness unused: the constant cd "
        "(stages.sustainer.rocket.aerodynamics.cd) replaces the drag build-up, which alone reads it"]


def test_a_derived_config_keeps_the_note_once_and_a_swept_roughness_gets_it(tmp_path):
    cfg = load_config(write_project(tmp_path))
    assert with_values(cfg, {"rocket.dry_mass": 23.0}).notes == cfg.notes  # (not twice, none new)
    plain = load_config(write_project(tmp_path, CONFIG.replace("    roughness: 20 um\n", "")))
    assert _about(with_values(plain, {"rocket.dry_mass": 23.0}).notes, "rocket.geometry.roughness") == []
    swept = with_values(plain, {"rocket.geometry.roughness": "60 um"})
    assert _about(swept.notes, "rocket.geometry.roughness") == [TABLES_NOTE]
