"""`srtfs import` of a multi-stage design (the hand-written two-stage design): one entry of
``stages:`` per OpenRocket stage, bottom first, with its own rocket (positions from its own
top), motor, separation, ignition and recovery; the booster's tables are the stack's."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

import srtfs
from srtfs.cli import main
from srtfs.core import barrowman as bm
from srtfs.formats import read_table_csv
from srtfs.formats.openrocket import place, read_ork, stage_mass

DATA = pathlib.Path(__file__).resolve().parent / "data" / "openrocket"
MOTORS = DATA / "motors"
DESIGN = DATA / "two_stage_flying.ork"
T100_KG, T100_PROPELLANT_KG, T100_LENGTH_M = 0.1, 0.05, 0.124


@pytest.fixture
def imported(tmp_path):
    return srtfs.import_ork(DESIGN, tmp_path, motors_dir=MOTORS)


def test_stages_bottom_first_with_their_own_positions(imported):
    cfg = imported.config
    booster, sustainer = cfg.stage_list()
    assert [booster.name, sustainer.name] == ["booster", "sustainer"]
    structures = [stage_mass(tree) for tree in place(read_ork(DESIGN))]  # top first
    for stage, structure, top_m in ((booster, structures[1], 1.0), (sustainer, structures[0], 0.0)):
        casing_kg = T100_KG - T100_PROPELLANT_KG
        np.testing.assert_allclose(stage.rocket.dry_mass, structure.mass_kg + casing_kg, rtol=1e-6)
        nozzle = stage.motor.position + top_m
        cg = (structure.mass_kg * structure.cg_m + casing_kg * (nozzle - T100_LENGTH_M / 2)) / (
            structure.mass_kg + casing_kg)
        np.testing.assert_allclose(stage.rocket.dry_cg + top_m, cg, rtol=1e-6)
    np.testing.assert_allclose([booster.rocket.length, sustainer.rocket.length], [0.3, 1.0])
    np.testing.assert_allclose(booster.motor.position, 0.3 + 0.01)  # aft end + overhang
    np.testing.assert_allclose(sustainer.motor.position, 1.0 + 0.01)
    total = sum(s.mass_kg for s in structures) + 2 * T100_KG
    np.testing.assert_allclose(imported.liftoff_mass_kg, total, rtol=1e-6)


def test_separation_ignition_and_recovery(imported):
    booster, sustainer = imported.config.stage_list()
    # OpenRocket: separation at the booster's burnout + 0.2 s; the sustainer lit 0.5 s after
    # the booster's burnout (1 s), i.e. 0.3 s after the separation.
    assert booster.separation.trigger == "burnout"
    np.testing.assert_allclose(booster.separation.delay, 0.2)
    assert booster.ignition is None and sustainer.separation is None
    np.testing.assert_allclose(sustainer.ignition.delay, 0.3, atol=1e-9)
    assert [(d.name, d.deploy) for d in booster.recovery] == [("Booster_streamer", "apogee")]
    np.testing.assert_allclose(booster.recovery[0].cd_area, 0.5 * 1.0 * 0.1)
    assert [(d.name, d.deploy, d.delay) for d in sustainer.recovery] == [("Main", "apogee", 1.0)]
    # OpenRocket's tumble drag: C_D 1.42 on three trapezoid fins' side area (root 0.12, tip 0.06,
    # span 0.08 m) at the 3-fin efficiency 1.41, and 0.56 on the 0.3 m x 0.05 m tube's silhouette
    np.testing.assert_allclose(booster.tumble_cd_area, 1.42 * 1.41 * (0.12 + 0.06) / 2 * 0.08 + 0.56 * 0.3 * 0.05,
                               rtol=1e-9)
    notes = imported.notes_path.read_text()
    assert "tumble_cd_area 0.02282 m² from OpenRocket's tumble model" in notes
    assert "separation OpenRocket 'burnout' + 0.2 s" in notes
    assert "## Stages" in notes


def test_booster_tables_are_the_stacks(imported):
    """CN_alpha and CP of the booster's tables: nose + both fin sets (Barrowman), CP from the
    stack's nose tip; the sustainer flies on Barrowman from its own geometry."""
    booster, sustainer = imported.config.stage_list()
    assert booster.rocket.geometry is None and sustainer.rocket.aerodynamics.barrowman
    base = imported.config_path.parent
    mach, cn = read_table_csv(base / booster.rocket.aerodynamics.cn_alpha)
    _, cp = read_table_csv(base / booster.rocket.aerodynamics.cp)
    d, m = 0.05, np.array([0.3])
    upper = bm.Fins(3, 0.1, 0.05, 0.06, 0.05, 0.9, 0.003, d)
    lower = bm.Fins(3, 0.12, 0.06, 0.08, 0.06, 1.3 - 0.12, 0.003, d)
    parts = [(2.0, 0.2 * 2 / 3)] + [(bm.fin_cn_alpha_per_rad(f, d, m)[0], bm.fin_cp_m(f))
                                    for f in (upper, lower)]
    cn_sum = sum(c for c, _ in parts)
    np.testing.assert_allclose(np.interp(0.3, mach, cn), cn_sum, rtol=1e-3)
    np.testing.assert_allclose(np.interp(0.3, mach, cp), sum(c * x for c, x in parts) / cn_sum,
                               rtol=1e-3)
    _, cd_stack = read_table_csv(base / booster.rocket.aerodynamics.cd_power_off)
    _, cd_top = read_table_csv(base / sustainer.rocket.aerodynamics.cd_power_off)
    assert cd_stack[10] > cd_top[10]  # more length, fins and the same base


def test_cli_import_and_check(tmp_path, capsys):
    assert main(["import", str(DESIGN), "--motors", str(MOTORS), "-o", str(tmp_path)]) == 0
    capsys.readouterr()
    assert main(["check", str(tmp_path / "two_stage_flying.yaml"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    result = srtfs.import_ork(DESIGN, tmp_path / "again", motors_dir=MOTORS)
    np.testing.assert_allclose(report["liftoff_mass_kg"], result.liftoff_mass_kg, rtol=1e-6)
    np.testing.assert_allclose(report["cg_liftoff_m"], result.liftoff_cg_m, rtol=1e-6)


@pytest.mark.slow
def test_imported_two_stage_flies(imported):
    flown = srtfs.simulate(imported.config, flights=1, seed=1)
    assert set(flown.bodies) == {"sustainer", "booster"}
    booster = flown.body("booster")
    assert flown.events["apogee_agl_m"][0] > booster.events["apogee_agl_m"][0] > 0


def _renamed(tmp_path, top: str, bottom: str) -> pathlib.Path:
    """The two-stage design with its stages named ``top`` (the sustainer) and ``bottom``."""
    text = DESIGN.read_text(encoding="utf-8")
    text = text.replace("<name>Sustainer</name>", f"<name>{top}</name>", 1)
    text = text.replace("<name>Booster</name>", f"<name>{bottom}</name>", 1)
    path = tmp_path / "renamed.ork"
    path.write_text(text, encoding="utf-8")
    return path


def test_two_stages_of_one_name_are_numbered_bottom_first_with_a_note(tmp_path, capsys):
    """OpenRocket lets two stages share a name; the config's must be unique: the bottom one keeps
    it, the one above is numbered, a note says so, and `srtfs check` takes the config."""
    result = srtfs.import_ork(_renamed(tmp_path, "Stage", "Stage"), tmp_path / "out",
                              motors_dir=MOTORS)
    assert [s.name for s in result.config.stage_list()] == ["stage", "stage_2"]
    notes = result.notes_path.read_text()
    assert "OpenRocket's stage 'Stage' (1st from the top) is named 'stage_2'" in notes
    assert "named 'stage' in the config" not in notes  # (the bottom one keeps its name: no note)
    assert main(["check", str(result.config_path), "--json"]) == 0
    assert [s["name"] for s in json.loads(capsys.readouterr().out)["stages"]] == ["stage", "stage_2"]


def test_a_missing_motor_names_its_stage_as_the_config_does(tmp_path):
    """Two stages named 'Stage' in OpenRocket are 'stage' and 'stage_2' in the config: the error of
    a motor not found names the stage by its config name (OpenRocket's beside it), not 'Stage'."""
    from srtfs.errors import InputError

    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError) as caught:
        srtfs.import_ork(_renamed(tmp_path, "Stage", "Stage"), tmp_path / "out", motors_dir=tmp_path / "empty")
    said = str(caught.value)
    # the top stage's motor is looked for first (a lower stage may take the same motor)
    assert "motor Test T100 of stage 'stage_2' (OpenRocket's 'Stage') not found" in said, said


def test_a_stage_named_as_a_stored_variable_is_renamed_not_refused(tmp_path, capsys):
    """A stage called 'Mach' or 'Status' would put its store group beside the dataset of that
    name, which a config refuses: the import numbers it and notes why."""
    result = srtfs.import_ork(_renamed(tmp_path, "Mach", "Status"), tmp_path / "out",
                              motors_dir=MOTORS)
    assert [s.name for s in result.config.stage_list()] == ["status_2", "mach_2"]
    notes = result.notes_path.read_text()
    assert "OpenRocket's stage 'Mach' (1st from the top) is named 'mach_2'" in notes
    assert "'mach' is the name of a stored event or variable" in notes
    assert main(["check", str(result.config_path)]) == 0
    capsys.readouterr()
