"""`srtfs import` on OpenRocket's own example designs (../shared/data/openrocket), against the
values OpenRocket stored in them: liftoff mass and CG (its ``Mass`` and ``CG location`` series
at t = 0, rounded to three decimals in the file) and the apogee of its stored simulation (``maxaltitude``),
flown with the same motor (rebuilt from the ``Thrust`` series) and conditions.
Targets (issue #15): mass and CG within 1 %, apogee within 5 %, an import under 2 s."""

from __future__ import annotations

import json
import re
import time
import zipfile

import numpy as np
import pytest

import srtfs
from srtfs.cli import main
from srtfs.formats.openrocket import motor_mounts, place, read_ork, stage_mass
from srtfs.formats.openrocket.mass import Body, combine

ONE_STAGE = ("A simple model rocket", "Chute release", "Dual parachute deployment")
THREE_STAGE = "Three stage low power rocket"


@pytest.fixture
def examples(shared_data):
    folder = shared_data / "openrocket"
    if not folder.is_dir():
        pytest.skip(f"OpenRocket example designs {folder} are absent")
    return folder


def _simulations(folder, name):
    return [s.name for s in read_ork(folder / f"{name}.ork").simulations]


@pytest.mark.parametrize("name", ONE_STAGE)
def test_liftoff_mass_and_cg_match_openrocket(name, examples, tmp_path):
    design = examples / f"{name}.ork"
    for i, sim_name in enumerate(_simulations(examples, name)):
        start = time.perf_counter()
        result = srtfs.import_ork(design, tmp_path / str(i), simulation=sim_name)
        assert time.perf_counter() - start < 2.0
        sim = read_ork(design).simulation(sim_name)
        np.testing.assert_allclose(result.liftoff_mass_kg, sim.series["Mass"][0], rtol=0.01,
                                   err_msg=f"{name} / {sim_name}: liftoff mass")
        np.testing.assert_allclose(result.liftoff_cg_m, sim.series["CG location"][0], rtol=0.01,
                                   err_msg=f"{name} / {sim_name}: liftoff CG")


@pytest.mark.parametrize("name", ONE_STAGE)
def test_dry_pitch_inertia_matches_openrocket(name, examples, tmp_path):
    """OpenRocket's ``Longitudinal moment of inertia`` 0.2 s after burnout (the dry vehicle and
    the spent casing; four significant digits in the file) within 2 %. The Dual parachute
    design overrides its stage's mass with 'override subcomponents': OpenRocket puts the
    override at the parts' CG and keeps the parts' own inertias (0.208 kg m², not 0.273)."""
    design = examples / f"{name}.ork"
    sim = read_ork(design).simulations[0]
    burnout = next(t for t, kind in sim.events if kind == "burnout")
    i = int(np.searchsorted(sim.series["Time"], burnout + 0.2))
    result = srtfs.import_ork(design, tmp_path, simulation=sim.name)
    np.testing.assert_allclose(result.config.rocket.dry_pitch_inertia,
                               sim.series["Longitudinal moment of inertia"][i], rtol=0.02,
                               err_msg=f"{name}: dry pitch inertia")


def test_three_stage_design_per_stage_masses(examples):
    """The per-stage mass model: stages plus motors at t = 0 add up to OpenRocket's liftoff
    mass and CG."""
    design = read_ork(examples / f"{THREE_STAGE}.ork")
    trees = place(design)
    assert len(trees) == 3
    for sim in design.simulations:
        bodies = [b for tree in trees for b in stage_mass(tree).bodies]
        mounts = [m for tree in trees for m in motor_mounts(tree, sim.config_id)]
        # OpenRocket's Motor mass series is the motors' sum; share it by rated length.
        share = sim.series["Motor mass"][0] / sum(m.length_m for m in mounts)
        bodies += [Body(share * m.length_m, m.nozzle_m - m.length_m / 2) for m in mounts]
        total = combine(bodies)
        np.testing.assert_allclose(total.mass_kg, sim.series["Mass"][0], rtol=0.01)
        np.testing.assert_allclose(total.cg_m, sim.series["CG location"][0], rtol=0.01)


@pytest.mark.parametrize("index", [0, 1, 2])
def test_three_stage_design_imports_as_stages(index, examples, tmp_path, capsys):
    """Each stored simulation: a stages: config (bottom first) whose whole vehicle at liftoff
    (`srtfs check --json`) has OpenRocket's t = 0 mass and CG within 1 %."""
    design = examples / f"{THREE_STAGE}.ork"
    sim = read_ork(design).simulations[index]
    result = srtfs.import_ork(design, tmp_path, simulation=sim.name)
    assert [s.name for s in result.config.stage_list()] == ["booster_stage", "booster_stage_2",
                                                            "sustainer"]
    assert main(["check", str(result.config_path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(report["liftoff_mass_kg"], sim.series["Mass"][0], rtol=0.01)
    np.testing.assert_allclose(report["cg_liftoff_m"], sim.series["CG location"][0], rtol=0.01)
    notes = result.notes_path.read_text()
    assert "separation OpenRocket 'upperignition' + 0 s" in notes


def test_three_stage_boosters_tumble_with_openrocket_s_drag(examples, tmp_path):
    """Each booster's tumble_cd_area is OpenRocket's tumble drag: the ``Drag coefficient`` its
    stored booster branches hold after their TUMBLE event (11.2550 for the bottom booster,
    13.1930 for the middle one, in all three simulations) on their reference area (⌀ 25 mm)."""
    result = srtfs.import_ork(examples / f"{THREE_STAGE}.ork", tmp_path)
    bottom, middle, _ = result.config.stage_list()
    reference_m2 = np.pi * 0.0125**2
    np.testing.assert_allclose([bottom.tumble_cd_area, middle.tumble_cd_area],
                               [11.2550 * reference_m2, 13.1930 * reference_m2], rtol=2e-3)


@pytest.mark.slow
def test_three_stage_apogee_matches_openrocket(examples, tmp_path):
    """One flight of the first stored simulation (A8 over two B6-0): the top stage's apogee
    within 5 % of OpenRocket's maxaltitude (measured: 263.5 m against 268.3 m, -1.8 %)."""
    result = srtfs.import_ork(examples / f"{THREE_STAGE}.ork", tmp_path)
    flown = srtfs.simulate(result.config, flights=1, seed=1)
    assert set(flown.bodies) == {"sustainer", "booster_stage", "booster_stage_2"}
    np.testing.assert_allclose(flown.events["apogee_agl_m"][0], result.openrocket["maxaltitude"],
                               rtol=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("name", ONE_STAGE)
def test_apogee_matches_openrocket(name, examples, tmp_path):
    """One flight of the imported config (drag build-up, first stored simulation)."""
    result = srtfs.import_ork(examples / f"{name}.ork", tmp_path)
    flown = srtfs.simulate(result.config, flights=1, seed=1)
    np.testing.assert_allclose(flown.events["apogee_agl_m"][0], result.openrocket["maxaltitude"],
                               rtol=0.05)


@pytest.mark.slow
def test_drag_from_simulation(examples, tmp_path):
    result = srtfs.import_ork(examples / "Chute release.ork", tmp_path, drag_from_simulation=True)
    assert "OpenRocket's own CD" in result.notes_path.read_text()
    flown = srtfs.simulate(result.config, flights=1, seed=1)
    np.testing.assert_allclose(flown.events["apogee_agl_m"][0], result.openrocket["maxaltitude"],
                               rtol=0.05)


def test_check_runs_on_an_imported_example(examples, tmp_path, capsys):
    result = srtfs.import_ork(examples / "Dual parachute deployment.ork", tmp_path)
    assert main(["check", str(result.config_path), "--json"]) == 0
    out = capsys.readouterr().out
    assert '"liftoff_mass_kg"' in out
    notes = result.notes_path.read_text()
    assert "override honoured: Sustainer: mass overridden to 1.36078 kg" in notes


def test_a_motor_file_several_stages_share_is_written_once(examples, tmp_path):
    # every stage of the three-stage example flies Estes motors; given a folder holding its C6,
    # the file is copied once and listed once (it was listed for each stage)
    motors = tmp_path / "motors_in"
    motors.mkdir()
    curve = "\n".join(f"{t:.2f} {f:.1f}" for t, f in ((0.0, 0.0), (0.2, 14.0), (0.5, 6.0), (1.8, 4.0), (1.86, 0.0)))
    (motors / "Estes_C6.eng").write_text(f"C6 18.0 70.0 5 0.0108 0.0242 Estes\n{curve}\n", encoding="utf-8")
    result = srtfs.import_ork(examples / f"{THREE_STAGE}.ork", tmp_path / "out", motors_dir=motors,
                              simulation="Simulation 3")
    written = [str(p) for p in result.files]
    assert len(written) == len(set(written)), written


def test_a_stage_keeps_its_own_unique_name_past_a_clash(examples, tmp_path):
    """OpenRocket's three-stage example with its stages named 'Booster_2', 'Booster', 'Booster'
    (top first): the top stage's name is its own alone, so it stays `booster_2`; the two
    boosters are `booster` (bottom) and `booster_3`, noted."""
    text = zipfile.ZipFile(examples / f"{THREE_STAGE}.ork").read("rocket.ork").decode("utf-8")
    names = iter(["Booster_2", "Booster", "Booster"])
    text = re.sub(r"<stage>\s*<name>[^<]*</name>", lambda _: f"<stage><name>{next(names)}</name>", text)
    design = tmp_path / "renamed.ork"
    design.write_text(text, encoding="utf-8")
    result = srtfs.import_ork(design, tmp_path / "out")
    assert [s.name for s in result.config.stage_list()] == ["booster", "booster_3", "booster_2"]
    notes = result.notes_path.read_text()
    assert "OpenRocket's stage 'Booster' (2nd from the top) is named 'booster_3'" in notes
