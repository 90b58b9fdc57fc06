"""`srtfs import` and `srtfs.import_ork` on the hand-written designs: the config it writes loads
and checks, the motor (from --motors or rebuilt), recovery and conditions; bad files exit 2."""

from __future__ import annotations

import math
import pathlib
import zipfile

import numpy as np
import pytest

import srtfs
from srtfs.cli import main
from srtfs.config import load_config
from srtfs.errors import InputError

DATA = pathlib.Path(__file__).resolve().parent / "data" / "openrocket"
MOTORS = DATA / "motors"


def run_cli(args, capsys) -> tuple[int, str, str]:
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_cli_writes_a_config_that_checks(tmp_path, capsys):
    out = tmp_path / "out"
    code, stdout, err = run_cli(["import", str(DATA / "base.ork"), "--motors", str(MOTORS),
                                 "-o", str(out)], capsys)
    assert code == 0, err
    assert "base.yaml" in stdout
    for rel in ("base.yaml", "motors/Test_T100.eng", "aero/base_cd.csv", "IMPORT_NOTES.md"):
        assert (out / rel).is_file(), rel
    code, _, err = run_cli(["check", str(out / "base.yaml")], capsys)
    assert code == 0, err


def test_cli_json_is_the_import_s_result(tmp_path, capsys):
    import json

    out = tmp_path / "out"
    code, stdout, err = run_cli(["import", str(DATA / "base.ork"), "--motors", str(MOTORS), "-o", str(out),
                                 "--json"], capsys)
    assert code == 0, err
    report = json.loads(stdout)
    again = srtfs.import_ork(DATA / "base.ork", tmp_path / "api", motors_dir=MOTORS)
    assert report["config"] == str(out / "base.yaml") and report["stages"] == ["rocket"]
    assert sorted(report["written"]) == sorted(str(out / p.relative_to(tmp_path / "api")) for p in again.files)
    np.testing.assert_allclose([report["liftoff_mass_kg"], report["liftoff_cg_m"]],
                               [again.liftoff_mass_kg, again.liftoff_cg_m], rtol=1e-12)
    assert report["notes"] == again.notes and report["unchanged"] == []
    code, stdout, _ = run_cli(["import", str(DATA / "base.ork"), "--motors", str(MOTORS), "-o", str(out),
                               "--json"], capsys)  # the same import again: nothing rewritten
    assert code == 0 and json.loads(stdout)["written"] == [] and len(json.loads(stdout)["unchanged"]) == 4


def test_api_config_matches_the_mass_model(tmp_path):
    result = srtfs.import_ork(DATA / "base.ork", tmp_path, motors_dir=MOTORS)
    cfg = result.config
    structure = result.stages[0]
    casing, propellant = 0.05, 0.05  # T100: 100 g loaded, 50 g propellant
    np.testing.assert_allclose(cfg.rocket.dry_mass, structure.mass_kg + casing, rtol=1e-6)
    np.testing.assert_allclose(result.liftoff_mass_kg, structure.mass_kg + casing + propellant,
                               rtol=1e-6)
    nozzle = 0.85 + 0.15 + 0.01  # mount front + length + overhang
    np.testing.assert_allclose(cfg.motor.position, nozzle, rtol=1e-6)
    motor_cg = nozzle - 0.124 / 2
    expected_cg = (structure.mass_kg * structure.cg_m + casing * motor_cg) / (structure.mass_kg + casing)
    np.testing.assert_allclose(cfg.rocket.dry_cg, expected_cg, rtol=1e-6)
    assert cfg.motor.name == "T100"
    np.testing.assert_allclose([cfg.rocket.diameter, cfg.rocket.length], [0.05, 1.0])
    fins = cfg.rocket.geometry.fins
    np.testing.assert_allclose([fins.root_chord, fins.tip_chord, fins.span, fins.sweep,
                                fins.position], [0.1, 0.05, 0.06, 0.05, 0.9])
    assert cfg.rocket.geometry.nose.shape == "conical"
    # the "smooth" paint's 20 µm is in the CD table's build-up; the config's geometry leaves the
    # roughness out (srtfs's build-up, its only reader, does not run beside the table)
    assert "roughness" not in cfg.rocket.geometry.written
    assert "finish's roughness, 20 µm" in result.notes_path.read_text(encoding="utf-8")


@pytest.mark.parametrize("design", ["base.ork", "two_stage_flying.ork"])
def test_an_imported_config_checks_without_an_unused_key_note(design, tmp_path, capsys):
    import json

    result = srtfs.import_ork(DATA / design, tmp_path, motors_dir=MOTORS)
    code, stdout, err = run_cli(["check", str(result.config_path), "--json"], capsys)
    assert code == 0, err
    assert json.loads(stdout)["notes"] == [] and "note:" not in err, err


def test_zipped_design_equals_bare_xml(tmp_path):
    zipped = tmp_path / "zipped.ork"
    with zipfile.ZipFile(zipped, "w") as archive:
        archive.write(DATA / "base.ork", "rocket.ork")
    a = srtfs.import_ork(zipped, tmp_path / "a", motors_dir=MOTORS)
    b = srtfs.import_ork(DATA / "base.ork", tmp_path / "b", motors_dir=MOTORS)
    assert a.liftoff_mass_kg == b.liftoff_mass_kg and a.liftoff_cg_m == b.liftoff_cg_m


def test_motor_rebuilt_from_the_stored_simulation(tmp_path):
    result = srtfs.import_ork(DATA / "with_simulation.ork", tmp_path)
    data = result.config.motor.data
    # The hand-written series: 100 N from 0.05 s to 1 s; motor mass 100 g falling by 50 g.
    np.testing.assert_allclose(data.propellant_mass_kg, 0.05, rtol=1e-6)
    np.testing.assert_allclose(data.total_mass_kg, 0.1, rtol=1e-6)
    np.testing.assert_allclose(data.total_impulse_ns, 100.0 * 0.95 + 2 * 0.5 * 100 * 0.05, rtol=1e-9)
    notes = result.notes_path.read_text()
    assert "rebuilt from simulation 'Hand sim'" in notes
    # With --motors the file wins over the series.
    result = srtfs.import_ork(DATA / "with_simulation.ork", tmp_path / "m", motors_dir=MOTORS)
    assert "motor file Test_T100.eng" in result.notes_path.read_text()
    # A --motors folder without it: rebuilt all the same, with a warning and a note saying so.
    empty = tmp_path / "no_motors"
    empty.mkdir()
    with pytest.warns(UserWarning, match=f"not in --motors {empty} .*; rebuilt from simulation 'Hand sim'"):
        result = srtfs.import_ork(DATA / "with_simulation.ork", tmp_path / "e", motors_dir=empty)
    assert f"not in --motors {empty}" in result.notes_path.read_text()


def test_conditions_of_the_stored_simulation(tmp_path):
    cfg = srtfs.import_ork(DATA / "with_simulation.ork", tmp_path).config
    site, launch, wind = cfg.site, cfg.launch, cfg.wind
    np.testing.assert_allclose([site.latitude, site.longitude, site.elevation],
                               [32.99, -106.97, 1400.0])
    np.testing.assert_allclose([site.temperature, site.pressure], [303.15, 86000.0])
    np.testing.assert_allclose([launch.rail_length, launch.elevation, launch.azimuth], [2.0, 85.0, 45.0])
    np.testing.assert_allclose([wind.speed, wind.direction, wind.turbulence_intensity], [3.0, 180.0, 0.2])
    assert wind.profile == "constant"


def test_recovery_devices(tmp_path):
    cfg = srtfs.import_ork(DATA / "parachute.ork", tmp_path, motors_dir=MOTORS).config
    main_chute, drogue = cfg.recovery_device("Main"), cfg.recovery_device("Drogue")
    np.testing.assert_allclose(main_chute.cd_area, 1.5 * math.pi * 0.4**2, rtol=1e-6)
    assert (main_chute.deploy, main_chute.altitude, main_chute.delay) == ("altitude", 150.0, 0.5)
    np.testing.assert_allclose(drogue.cd_area, 0.8 * math.pi * 0.15**2, rtol=1e-6)  # CD auto
    assert (drogue.deploy, drogue.delay) == ("apogee", 1.0)
    cfg = srtfs.import_ork(DATA / "streamer.ork", tmp_path / "s", motors_dir=MOTORS).config
    streamer = cfg.recovery_device("Streamer")
    cd = 0.034 * (0.1 + 0.025) / 0.105 * (1.0 + 1.0) / 1.0  # OpenRocket's streamer estimate
    np.testing.assert_allclose(streamer.cd_area, cd * 0.1, rtol=1e-6)
    assert streamer.deploy == "time"
    np.testing.assert_allclose(streamer.time, 1.0 + 4.0, rtol=1e-6)  # burnout + ejection delay


def test_fin_approximations_are_noted(tmp_path):
    result = srtfs.import_ork(DATA / "elliptical_fins.ork", tmp_path, motors_dir=MOTORS)
    fins = result.config.rocket.geometry.fins
    np.testing.assert_allclose(0.5 * (fins.root_chord + fins.tip_chord) * fins.span,
                               math.pi / 4 * 0.1 * 0.06, rtol=3e-3)  # same area
    assert "elliptical fins approximated by a trapezoid" in result.notes_path.read_text()
    result = srtfs.import_ork(DATA / "freeform_fins.ork", tmp_path / "f", motors_dir=MOTORS)
    assert "freeform fins approximated" in result.notes_path.read_text()


def test_unknown_component_is_a_named_note(tmp_path):
    result = srtfs.import_ork(DATA / "unknown_component.ork", tmp_path, motors_dir=MOTORS)
    assert "<flux_capacitor> 'Flux capacitor'" in result.notes_path.read_text()


@pytest.mark.parametrize(
    ("name", "words"),
    [
        ("tube_fins.ork", "cannot import tube fins 'Tube fins'"),
        ("pods.ork", "cannot import pods 'Pods'"),
        ("two_stage.ork", "no motor in the motor configuration c1 of stage 'Booster'"),
        ("not_openrocket.ork", "not an OpenRocket design: the root element is <rocksim>"),
    ],
)
def test_refused_designs_exit_2_in_one_line(name, words, tmp_path, capsys):
    code, _, err = run_cli(["import", str(DATA / name), "--motors", str(MOTORS),
                            "-o", str(tmp_path)], capsys)
    assert code == 2
    assert words in err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 2


def test_bad_files_exit_2(tmp_path, capsys):
    bad_zip = tmp_path / "bad.ork"
    bad_zip.write_bytes(b"PK\x03\x04 this is not really a zip")
    text = tmp_path / "text.ork"
    text.write_text("not xml at all <<<")
    for path, words in ((bad_zip, "not a readable zip"), (text, "not well-formed XML"),
                        (tmp_path / "missing.ork", "cannot read the design")):
        code, _, err = run_cli(["import", str(path), "-o", str(tmp_path)], capsys)
        assert code == 2, path
        assert words in err and "Traceback" not in err


def test_missing_motor_names_it_and_where(tmp_path, capsys):
    code, _, err = run_cli(["import", str(DATA / "base.ork"), "-o", str(tmp_path)], capsys)
    assert code == 2
    assert f"error: {DATA / 'base.ork'}: motor Test T100" in err and "no --motors folder given" in err
    code, _, err = run_cli(["import", str(DATA / "base.ork"), "--motors", str(tmp_path),
                            "-o", str(tmp_path)], capsys)
    assert code == 2 and f"not found in {tmp_path} (no .eng or .rse file of that designation)" in err
    # the designation is there, by another maker: say so, not "no file of that designation"
    motors = tmp_path / "motors"
    motors.mkdir()
    text = (DATA / "motors" / "Test_T100.eng").read_text()
    (motors / "T100.eng").write_text(text.replace(" Test\n", " Cesaroni\n", 1))
    code, _, err = run_cli(["import", str(DATA / "base.ork"), "--motors", str(motors),
                            "-o", str(tmp_path / "out")], capsys)
    assert code == 2, err
    assert f"not found in {motors} (that designation is only in T100.eng by Cesaroni, not by Test)" in err, err


def test_unknown_simulation_name(tmp_path):
    with pytest.raises(InputError, match="no simulation named 'Nope'; stored: 'Hand sim'"):
        srtfs.import_ork(DATA / "with_simulation.ork", tmp_path, simulation="Nope")


def test_written_config_reloads_equal(tmp_path):
    result = srtfs.import_ork(DATA / "rings.ork", tmp_path, motors_dir=MOTORS)
    assert load_config(result.config_path) == result.config


def test_gzip_design_and_old_style_file(tmp_path):
    import gzip

    packed = tmp_path / "packed.ork"
    packed.write_bytes(gzip.compress((DATA / "base.ork").read_bytes()))
    a = srtfs.import_ork(packed, tmp_path / "a", motors_dir=MOTORS)
    b = srtfs.import_ork(DATA / "base.ork", tmp_path / "b", motors_dir=MOTORS)
    assert a.liftoff_mass_kg == b.liftoff_mass_kg
    old = srtfs.import_ork(DATA / "openrocket_15_style.ork", tmp_path / "c", motors_dir=MOTORS)
    np.testing.assert_allclose(old.config.rocket.diameter, 0.05)  # 'auto' from the nose
    assert "overridden to 0.5 kg for it and its subcomponents" in old.notes_path.read_text()


def test_an_import_changes_no_file_without_overwrite(tmp_path, capsys):
    # an edited config survives a second import; the same import again changes nothing and
    # passes; --overwrite replaces it; a failing import leaves no folder behind
    out = tmp_path / "out"
    args = ["import", str(DATA / "base.ork"), "--motors", str(MOTORS), "-o", str(out)]
    assert run_cli(args, capsys)[0] == 0
    config = out / "base.yaml"
    stamp = config.stat().st_mtime_ns
    code, stdout, _ = run_cli(args, capsys)  # the very same bytes: no change, and said so
    assert code == 0 and not stdout.startswith("wrote") and "unchanged (already the same): " in stdout
    assert str(config) in stdout.splitlines()[0]
    assert config.stat().st_mtime_ns == stamp
    config.write_text(config.read_text() + "# my edit\n")
    code, _, err = run_cli(args, capsys)
    assert code == 2 and err.count("\n") == 1 and "base.yaml exists; use --overwrite" in err
    assert config.read_text().endswith("# my edit\n")
    assert sorted(p.name for p in out.iterdir()) == ["IMPORT_NOTES.md", "aero", "base.yaml", "motors"]
    assert run_cli([*args, "--overwrite"], capsys)[0] == 0
    assert "# my edit" not in config.read_text()
    code, _, err = run_cli(["import", str(DATA / "base.ork"), "--simulation", "no such",
                            "-o", str(tmp_path / "new")], capsys)
    assert code == 2 and not (tmp_path / "new").exists()


def test_an_output_folder_that_is_a_file_exits_2(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    for args in (["import", str(DATA / "base.ork"), "-o", str(afile)], ["init", str(afile)]):
        code, _, err = run_cli(args, capsys)
        assert code == 2 and "is a file, not a folder" in err and "internal error" not in err, err
    assert afile.read_text() == "x"
