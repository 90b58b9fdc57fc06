"""Bad configs through `srtfs check`: exit code 2, the key or file named, one or two lines."""

from __future__ import annotations

import pytest
import yaml

import srtfs.cli.check  # noqa: F401  (registers the command on the app)
from srtfs.cli import main
from test_config import CONFIG, write_project


def edit(change):
    data = yaml.safe_load(CONFIG)
    change(data)
    return yaml.safe_dump(data, sort_keys=False)


def run_check(path, capsys) -> tuple[int, str]:
    capsys.readouterr()
    code = main(["check", str(path)])
    err = capsys.readouterr().err
    return code, err


def _set(section, key, value):
    def change(d):
        node = d
        for name in section.split("."):
            node = node[name] if not isinstance(node, list) else node[int(name)]
        node[key] = value

    return change


CASES = [
    (
        "unknown top-level key",
        lambda d: d.update(colour="red"),
        "colour: unknown key (expected one of: name, site, launch",
    ),
    (
        "unknown nested key",
        _set("rocket", "dry_mas", 22.5),
        "rocket.dry_mas: unknown key; did you mean 'dry_mass'?",
    ),
    (
        "unknown deep key",
        _set("rocket.geometry.fins", "cant", 1),
        "rocket.geometry.fins.cant: unknown key",
    ),
    (
        "wrong dimension",
        _set("rocket", "dry_mass", "3 m"),
        "rocket.dry_mass: expected a mass (e.g. '22.5 kg' or a number in kg), got '3 m' (a length)",
    ),
    ("negative mass", _set("rocket", "dry_mass", -3), "rocket.dry_mass: must be greater than 0"),
    (
        "negative length",
        _set("rocket", "length", "-3.2 m"),
        "rocket.length: must be greater than 0",
    ),
    (
        "humidity above 1",
        _set("site", "relative_humidity", 1.5),
        "site.relative_humidity: must be less than or equal to 1",
    ),
    (
        "unknown dispersion target",
        _set("uncertainty.dispersions", "rocket.dry_mas", {"distribution": "normal", "sigma": 1}),
        "uncertainty.dispersions.rocket.dry_mas: 'rocket.dry_mas' is not a numeric config key",
    ),
    (
        "dispersion sigma of the wrong dimension",
        _set(
            "uncertainty.dispersions", "rocket.dry_mass", {"distribution": "normal", "sigma": "1 m"}
        ),
        "uncertainty.dispersions.rocket.dry_mass.sigma: expected a mass",
    ),
    (
        "dispersion low >= high",
        _set(
            "uncertainty.dispersions",
            "wind.speed",
            {"distribution": "uniform", "low": 8, "high": 2},
        ),
        "uncertainty.dispersions.wind.speed.low: must be less than high",
    ),
    (
        "noise on a key without noise",
        _set("uncertainty.noise", "rocket.dry_mass", {"process": "gaussian", "sigma": 1}),
        "uncertainty.noise.rocket.dry_mass: per-step noise applies only to",
    ),
    (
        "per-step noise on the burn time, which only a dispersion varies",
        _set("uncertainty.noise", "motor.burn_time_scale", {"process": "gaussian", "sigma": 0.01}),
        "uncertainty.noise.motor.burn_time_scale: a burn's time axis takes no per-step noise (each flight "
        "reads its thrust curve at one time scale); disperse it instead: "
        "uncertainty.dispersions.motor.burn_time_scale, drawn once per flight",
    ),
    (
        "output_dt not a multiple of dt",
        _set("simulation", "output_dt", 0.125),
        "simulation.output_dt: must be an integer multiple of dt (0.01 s), got 0.125 s",
    ),
    (
        "recovery device by name",
        _set("recovery.1", "cd_area", -9),
        "recovery.main.cd_area: must be greater than 0",
    ),
    (
        "deploy-specific field",
        lambda d: d["recovery"][1].pop("altitude"),
        "recovery.main.altitude: deploy: altitude needs altitude",
    ),
    (
        "duplicate device names",
        _set("recovery.1", "name", "drogue"),
        "recovery: device name 'drogue' is used twice",
    ),
    (
        "missing required key",
        lambda d: d["launch"].pop("rail_length"),
        "launch.rail_length: required key is missing",
    ),
    (
        "position outside the body",
        _set("rocket", "dry_cg", 4.0),
        "rocket.dry_cg: the position is 4 m, outside",
    ),
    (
        "no aerodynamics",
        lambda d: (d["rocket"].pop("geometry"), d["rocket"].update(aerodynamics={"cd": 0.4})),
        "rocket.aerodynamics: needs cn_alpha and cp tables, a rasaero export, or barrowman: true",
    ),
    ("a nozzle beyond the body's 10 %", _set("motor", "position", "10 m"),
     "motor.position: the nozzle exit is at 10 m, outside [0,"),
    ("an inline curve without its propellant mass", lambda d: d["motor"].update(
        thrust_curve=[[0, 0], [0.1, 100], [1.0, 0]]) or d["motor"].pop("propellant_mass", None),
     "motor.propellant_mass: an inline thrust curve gives no propellant mass; set motor.propellant_mass"),
    ("bare temperature", _set("site", "temperature", 30),
     "site.temperature: 30 is 30 K: implausible; a bare number is in kelvin (write '30 degC' for Celsius)"),
    # -300 degC = 273.15 - 300 = -26.85 K: below absolute zero, not a Celsius slip
    ("below absolute zero", _set("site", "temperature", "-300 degC"),
     "site.temperature: -300 degC is -26.85 K, at or below absolute zero"),
    ("air colder than any pad's", _set("site", "temperature", "-200 degC"),
     "site.temperature: -200 degC is 73.15 K: implausible (colder than"),
    (
        "unknown field of a dispersion",
        lambda d: d["uncertainty"]["dispersions"]["rocket.dry_mass"].update(sd=1),
        "uncertainty.dispersions.rocket.dry_mass.sd: unknown key (expected one of: distribution, mean, sigma",
    ),
    (
        "dispersing a key the config does not set",
        lambda d: (d["site"].pop("pressure"), d["uncertainty"]["dispersions"].update(
            {"site.pressure": {"distribution": "normal", "sigma": "100 Pa"}})),
        "'site.pressure' is not set in this config; give it a value to disperse it",
    ),
    (
        "dispersing a key of the whole batch",
        lambda d: d["uncertainty"]["dispersions"].update({"simulation.dt": {"distribution": "normal", "sigma": 0.001}}),
        "'simulation.dt' is shared by every flight and cannot be dispersed",
    ),
    (
        "a wind table row of two values",
        lambda d: d["wind"].update(profile="table", table=[[0, 3], [100, 5]]),
        "wind.table: row 1: expected [height, speed, direction_from], got [0, 3]",
    ),
    (
        "an absurd per-step noise on a scale",
        lambda d: d["uncertainty"]["noise"].update({"motor.thrust_scale": {"process": "gaussian", "sigma": 50}}),
        "uncertainty.noise.motor.thrust_scale.sigma: 50 is implausible for a scale (at most 1",
    ),
    (
        "a distribution over a failure probability",
        lambda d: d["uncertainty"]["dispersions"].update(
            {"recovery.main.failure_probability": {"distribution": "uniform", "low": 0.1, "high": 0.5}}),
        "recovery.main.failure_probability: each flight already draws this failure with that probability",
    ),
    (
        "a dispersion of a key every flight shares",
        lambda d: d["uncertainty"]["dispersions"].update({"rocket.length": {"distribution": "normal", "sigma": 0.01}}),
        "rocket.length: cannot vary per flight (it feeds tables every flight shares)",
    ),
    (
        "air too hot to hold its humidity (water boils at the pad)",
        lambda d: d["site"].update({"temperature": "400 K", "relative_humidity": 1.0}),
        "site.relative_humidity: at 400 K and 86 kPa a relative humidity of 1 is a vapour pressure of 244.5 kPa",
    ),
    (
        "a temperature dispersion that reaches boiling air",
        lambda d: (d["site"].update({"relative_humidity": 0.9}), d["uncertainty"]["dispersions"].update(
            {"site.temperature": {"distribution": "uniform", "low": "300 K", "high": "390 K"}})),
        "uncertainty.dispersions.site.temperature: the hottest, most humid draw at the lowest pressure: at 390 K",
    ),
    (
        "a folder as the motor file",
        _set("motor", "thrust_curve", "aero"),
        "aero: is a folder, expected a motor file (named by motor.thrust_curve",
    ),
]


@pytest.mark.parametrize(("label", "change", "expected"), CASES, ids=[c[0] for c in CASES])
def test_bad_config_is_one_clear_line(tmp_path, capsys, label, change, expected):
    path = write_project(tmp_path, edit(change))
    code, err = run_check(path, capsys)
    assert code == 2, err
    assert "Traceback" not in err
    assert 1 <= len(err.strip().splitlines()) <= 2, err
    assert str(path) in err
    assert expected in err


def test_missing_motor_file(tmp_path, capsys):
    path = write_project(tmp_path, edit(_set("motor", "thrust_curve", "motors/absent.eng")))
    code, err = run_check(path, capsys)
    assert code == 2 and "Traceback" not in err
    assert "absent.eng" in err and len(err.strip().splitlines()) <= 2


def test_malformed_motor_file(tmp_path, capsys):
    path = write_project(tmp_path)
    (tmp_path / "motors" / "test.eng").write_text(
        "T200 38 250 0 0.25 0.6 Testworks\n0.0 200.0\n1.0 lots\n"
    )
    code, err = run_check(path, capsys)
    assert code == 2 and "Traceback" not in err
    assert "test.eng" in err and len(err.strip().splitlines()) <= 2


def test_invalid_yaml_names_file_and_line(tmp_path, capsys):
    path = write_project(tmp_path, "name: x\nsite:\n  latitude: 1\n   longitude: 2\n")
    code, err = run_check(path, capsys)
    assert code == 2 and "Traceback" not in err
    assert f"{path}:4" in err and "invalid YAML" in err


def test_duplicate_yaml_key(tmp_path, capsys):
    path = write_project(tmp_path, CONFIG.replace("  seed: 2017\n", "  seed: 2017\n  seed: 1\n"))
    code, err = run_check(path, capsys)
    assert code == 2 and "key 'seed' is given twice" in err


def test_missing_config_file(tmp_path, capsys):
    code, err = run_check(tmp_path / "nope.yaml", capsys)
    assert code == 2 and "nope.yaml" in err and "not found" in err


def test_a_yaml_merge_key_works(tmp_path, capsys):
    # `<<: *anchor` (YAML 1.1 merge) fills a mapping; the keys beside it win
    text = CONFIG.replace("rocket:\n", "rocket: &body\n", 1)
    assert "&body" in text
    path = write_project(tmp_path, text)
    from srtfs.config.loader import _parse_yaml

    data = _parse_yaml("defaults: &d {cd_area: 1.0, deploy: apogee}\ndevice:\n  <<: *d\n  cd_area: 2.0\n", "t.yaml")
    assert data["device"] == {"cd_area": 2.0, "deploy": "apogee"}
    assert run_check(path, capsys)[0] == 0


def test_a_long_value_is_cut_in_the_message(tmp_path, capsys):
    path = write_project(tmp_path, edit(lambda d: d.update(recovery={"main": {"cd_area": 9.0, "x": "y" * 300}})))
    code, err = run_check(path, capsys)
    assert code == 2 and "recovery: " in err and "…" in err and len(err) < 300, err


def test_tolerances_of_the_fixed_step_integrator_are_a_warning(tmp_path, capsys):
    path = write_project(tmp_path, edit(lambda d: d["simulation"].update(rtol=1e-9)))
    code, err = run_check(path, capsys)
    assert code == 0 and "simulation.rtol apply to integrator rkf45-adaptive only" in err
    path = write_project(tmp_path, edit(lambda d: d["simulation"].update(rtol=1e-9, integrator="rkf45-adaptive")))
    assert "rkf45-adaptive only" not in run_check(path, capsys)[1]


def test_a_fractional_count_says_so_once(tmp_path, capsys):
    path = write_project(tmp_path, edit(lambda d: d["simulation"].update(flights=20.5)))
    code, err = run_check(path, capsys)
    assert code == 2 and "simulation.flights: must be a whole number, got 20.5" in err, err


def test_a_malformed_drag_table_names_its_own_key(tmp_path, capsys):
    path = write_project(tmp_path)
    (tmp_path / "aero" / "cd_on.csv").write_text("mach,cd\n0.0,0.45\n1.0,lots\n")
    code, err = run_check(path, capsys)
    assert code == 2 and "cd_on.csv:3" in err, err
    assert f"(named by rocket.aerodynamics.cd_power_on in {path})" in err, err
