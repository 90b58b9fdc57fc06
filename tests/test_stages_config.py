"""`stages:` in the config, failure probabilities, and the failure draws (SPEC §7)."""

from __future__ import annotations

import copy
import json
import pathlib
import re

import numpy as np
import pytest
import yaml

import srtfs.cli.check  # noqa: F401  (registers the command on the app)
from srtfs.cli import main
from srtfs.config import load_config, load_config_text
from srtfs.errors import ConfigError
from srtfs.montecarlo.dispersions import draw_failures, failure_draws, failure_paths, sample

ROOT = pathlib.Path(__file__).resolve().parents[1]
TINY = pathlib.Path(__file__).parent / "data" / "tiny.yaml"
TWO_STAGE = ROOT / "configs" / "two_stage.yaml"


def tiny() -> dict:
    return yaml.safe_load(TINY.read_text())


def stacked() -> dict:
    """tiny.yaml as two stages: a booster under a copy of the tiny rocket."""
    data = tiny()
    booster = {
        "name": "booster", "rocket": copy.deepcopy(data["rocket"]),
        "motor": copy.deepcopy(data["motor"]),
        "separation": {"trigger": "burnout", "delay": "0.5 s"},
        "recovery": [{"name": "booster_chute", "cd_area": "0.5 m^2", "deploy": "apogee"}],
    }
    sustainer = {
        "name": "sustainer", "rocket": data.pop("rocket"), "motor": data.pop("motor"),
        "ignition": {"delay": "1 s", "max_tilt": "20 deg", "min_speed": "30 m/s"},
        "recovery": data.pop("recovery"),
    }
    data["stages"] = [booster, sustainer]
    data["uncertainty"] = {"dispersions": {"wind.direction": {"distribution": "normal",
                                                              "sigma": "10 deg"}}}
    return data


def load(data: dict):
    return load_config_text(yaml.safe_dump(data, sort_keys=False), base_dir=TINY.parent)


def test_stage_list_of_a_stack():
    cfg = load(stacked())
    stages = cfg.stage_list()
    assert [s.name for s in stages] == ["booster", "sustainer"]
    booster, sustainer = stages
    assert booster.separation.trigger == "burnout" and booster.separation.delay == 0.5
    assert booster.ignition is None and sustainer.separation is None
    assert sustainer.ignition.max_tilt == 20.0 and sustainer.ignition.min_speed == 30.0
    for stage in stages:
        assert stage.motor.data is not None and stage.rocket.aerodynamics.tables is not None
    assert booster.tumble_cd_area is None
    assert booster.tumble_drag_area_m2 == pytest.approx(1.2 * 1.2 * 0.08)  # broadside, L x d
    assert cfg.rocket is None and cfg.motor is None
    assert [d.name for d in cfg.all_recovery()] == ["booster_chute", "drogue"]


def test_stage_list_of_one_stage_config():
    cfg = load(tiny())
    (stage,) = cfg.stage_list()
    assert stage.name == "rocket" and stage.rocket is cfg.rocket and stage.motor is cfg.motor
    assert stage.recovery is cfg.recovery and stage.separation is None and stage.ignition is None
    assert stage.tumble_cd_area is None and stage.motor.data is not None
    assert cfg.recovery[0].failure_probability == 0.0


def test_resolved_yaml_loads_back():
    cfg = load(stacked())
    again = load_config_text(cfg.resolved_yaml())
    assert [s.name for s in again.stage_list()] == ["booster", "sustainer"]


def _with(change):
    data = stacked()
    change(data)
    return data


def _stage(data, i):
    return data["stages"][i]


BAD = [
    ("top-level rocket", lambda d: d.update(rocket=_stage(d, 0)["rocket"]), "rocket"),
    ("top-level motor", lambda d: d.update(motor=_stage(d, 0)["motor"]), "motor"),
    ("top-level recovery", lambda d: d.update(recovery=_stage(d, 1)["recovery"]), "recovery"),
    ("a stage without a motor", lambda d: _stage(d, 1).pop("motor"), "stages.sustainer.motor"),
    ("ignition before separation", lambda d: _stage(d, 1)["ignition"].update(
        time="0.5 s", delay=0), "stages.sustainer.ignition.time"),
    ("inhibit with wrong units: tilt", lambda d: _stage(d, 1)["ignition"].update(
        max_tilt="20 m/s"), "stages.sustainer.ignition.max_tilt"),
    ("inhibit with wrong units: speed", lambda d: _stage(d, 1)["ignition"].update(
        min_speed="30 deg"), "stages.sustainer.ignition.min_speed"),
    ("inhibit with wrong units: altitude", lambda d: _stage(d, 1)["ignition"].update(
        min_altitude="3 s"), "stages.sustainer.ignition.min_altitude"),
    ("failure probability above 1", lambda d: _stage(d, 1)["recovery"][0].update(
        failure_probability=1.5), "stages.sustainer.recovery.drogue.failure_probability"),
    ("failure probability below 0", lambda d: _stage(d, 1)["ignition"].update(
        failure_probability=-0.1), "stages.sustainer.ignition.failure_probability"),
    ("duplicate stage names", lambda d: _stage(d, 0).update(name="sustainer"),
     "stages.sustainer: stage name 'sustainer' is used twice"),
    ("a stage named as a stored dataset", lambda d: _stage(d, 0).update(name="status"),
     "'status' is the name of a stored event or variable"),
    ("a stage named as an event", lambda d: _stage(d, 0).update(name="apogee_agl_m"),
     "'apogee_agl_m' is the name of a stored event"),
    ("one stage", lambda d: d["stages"].pop(0), "use the top-level rocket/motor/recovery"),
    ("device names across stages", lambda d: _stage(d, 0)["recovery"][0].update(name="drogue"),
     "drogue"),
    ("no separation under a stage", lambda d: _stage(d, 0).pop("separation"), "separation"),
    ("separation on the top stage", lambda d: _stage(d, 1).update(
        separation={"trigger": "burnout"}), "separation"),
    ("ignition on the bottom stage", lambda d: _stage(d, 0).update(ignition={"delay": 1}),
     "ignition"),
    ("separation time without its value", lambda d: _stage(d, 0).update(
        separation={"trigger": "time"}), "time"),
    ("unknown key in a stage", lambda d: _stage(d, 0).update(separaton={}),
     "stages.booster.separaton: unknown key; did you mean 'separation'?"),
    ("unknown key in an ignition", lambda d: _stage(d, 1)["ignition"].update(max_tlt=3),
     "stages.sustainer.ignition.max_tlt: unknown key; did you mean 'max_tilt'?"),
]


@pytest.mark.parametrize(("what", "change", "named"), BAD, ids=[b[0] for b in BAD])
def test_bad_stage_configs(what, change, named, tmp_path, capsys):
    data = _with(change)
    with pytest.raises(ConfigError, match=re.escape(named)):
        load(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    capsys.readouterr()
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err and len(err.strip().splitlines()) <= 2


def test_one_stage_device_probability_bounds():
    data = tiny()
    data["recovery"][0]["failure_probability"] = 2
    with pytest.raises(ConfigError, match="failure_probability"):
        load(data)


# -- failure draws -------------------------------------------------------------------------------

@pytest.mark.parametrize("probability", [0.02, 0.3, 0.9])
def test_failure_draws_at_the_asked_probability(probability):
    """Binomial: the count of failures among n flights is within 5 sigma of n p."""
    from srtfs.core import rng
    from srtfs.montecarlo.dispersions import _uniforms

    n = 20_000
    u = _uniforms(rng.flight_keys(7, np.arange(n)), "recovery.main.failed")
    failed = draw_failures(probability, u)
    assert set(np.unique(failed)) <= {0.0, 1.0}
    sigma = np.sqrt(n * probability * (1 - probability))
    assert abs(failed.sum() - n * probability) < 5 * sigma


def test_failure_paths_and_sample():
    data = stacked()
    data["stages"][1]["recovery"][0]["failure_probability"] = 0.25
    data["stages"][1]["ignition"]["failure_probability"] = 0.5
    cfg = load(data)
    assert failure_paths(cfg) == ["recovery.drogue.failed", "stages.sustainer.ignition.failed"]
    from srtfs.core import rng

    keys = rng.flight_keys(11, np.arange(4000))
    values = sample(cfg, keys)
    for path, p in (("recovery.drogue.failed", 0.25), ("stages.sustainer.ignition.failed", 0.5)):
        x = values[path]
        sigma = np.sqrt(x.size * p * (1 - p))
        assert abs(x.sum() - x.size * p) < 5 * sigma
    # the flags of a flight do not depend on which other flights are in the batch
    again = failure_draws(cfg, keys[100:200])
    np.testing.assert_array_equal(again["recovery.drogue.failed"],
                                  values["recovery.drogue.failed"][100:200])
    assert "recovery.booster_chute.failed" not in values  # probability 0: no draw


def test_two_stage_example_checks(capsys):
    cfg = load_config(TWO_STAGE)
    assert [s.name for s in cfg.stage_list()] == ["booster", "sustainer"]
    assert cfg.recovery_device("main").failure_probability == pytest.approx(0.02)
    capsys.readouterr()
    assert main(["check", str(TWO_STAGE), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    stages = {s["name"]: s for s in out["stages"]}
    assert set(stages) == {"booster", "sustainer"}
    mass_kg = sum(s["dry_mass_kg"] + s["propellant_mass_kg"] for s in stages.values())
    np.testing.assert_allclose(out["liftoff_mass_kg"], mass_kg, rtol=1e-12)
    # the CG from the top nose tip, recomputed: the booster sits 2.0 m below the nose tip
    cfg_s, cfg_b = cfg.stage_list()[1], cfg.stage_list()[0]
    moments = (cfg_s.rocket.dry_mass * cfg_s.rocket.dry_cg
               + cfg_s.motor.propellant_mass_kg * cfg_s.motor.propellant_cg_m
               + cfg_b.rocket.dry_mass * (2.0 + cfg_b.rocket.dry_cg)
               + cfg_b.motor.propellant_mass_kg * (2.0 + cfg_b.motor.propellant_cg_m))
    np.testing.assert_allclose(out["cg_liftoff_m"], moments / mass_kg, rtol=1e-12)
    np.testing.assert_allclose(out["burnout_mass_kg"], mass_kg - 3.101, rtol=1e-12)
    margin = (out["cp_m"] - out["cg_liftoff_m"]) / 0.1016
    np.testing.assert_allclose(out["static_margin_liftoff_cal"], margin, rtol=1e-12)
    assert 1.0 < out["static_margin_liftoff_cal"] < 6.0
    assert stages["sustainer"]["ignition"]["max_tilt"] == pytest.approx(20.0)


def test_dispersions_of_stage_keys():
    """``stages.<name>.<path>`` and a stage's devices as ``recovery.<name>.<field>``."""
    from srtfs.config import get_path, with_values
    from srtfs.core import rng

    data = stacked()
    data["uncertainty"]["dispersions"].update({
        "stages.booster.rocket.dry_mass": {"distribution": "normal", "sigma": "0.1 kg"},
        "stages.sustainer.motor.propellant_mass": {"distribution": "uniform", "half_width": "1 %"},
        "recovery.booster_chute.cd_area": {"distribution": "uniform", "half_width": "10 %"},
    })
    cfg = load(data)
    assert get_path(cfg, "recovery.booster_chute.cd_area") == pytest.approx(0.5)
    assert get_path(cfg, "stages.sustainer.motor.propellant_mass") == pytest.approx(0.25)
    values = sample(cfg, rng.flight_keys(3, np.arange(2000)))
    np.testing.assert_allclose(values["stages.booster.rocket.dry_mass"].mean(), 2.0, atol=0.02)
    chute = values["recovery.booster_chute.cd_area"]
    assert 0.45 <= chute.min() and chute.max() <= 0.55
    spread = cfg.uncertainty.dispersions["stages.sustainer.motor.propellant_mass"].half_width
    assert spread == pytest.approx(0.0025)
    again = with_values(cfg, {"recovery.booster_chute.cd_area": 0.7,
                              "stages.booster.rocket.dry_mass": "2.5 kg"})
    assert again.recovery_device("booster_chute").cd_area == pytest.approx(0.7)
    assert again.stages[0].rocket.dry_mass == pytest.approx(2.5)
    for bad, why in (("stages.booster.separation.delay", "cannot be dispersed: a stage's separation"),
                     ("stages.nope.rocket.dry_mass", "")):
        data = stacked()
        data["uncertainty"]["dispersions"][bad] = {"distribution": "normal", "sigma": 0.1}
        with pytest.raises(ConfigError, match=re.escape(f"uncertainty.dispersions.{bad}")) as info:
            load(data)
        assert why in str(info.value) and "is not set in this config" not in str(info.value), info.value


def test_a_top_level_stage_key_points_at_the_stages():
    # a stages config has no top-level motor: a dispersion or a sweep of motor.* says where it is
    from srtfs.config import with_values

    data = stacked()
    data["uncertainty"]["dispersions"]["motor.thrust_scale"] = {"distribution": "normal", "sigma": 0.02}
    with pytest.raises(ConfigError, match=r"no top-level motor: give it per stage, as "
                                          r"stages.<name>.motor.thrust_scale \(stages: booster, sustainer"):
        load(data)
    with pytest.raises(ConfigError, match=r"e.g. stages.sustainer.rocket.aerodynamics.cd_scale"):
        with_values(load(stacked()), {"rocket.aerodynamics.cd_scale": 1.1})


def test_a_percent_noise_spread_on_a_stages_config_is_refused_naming_it():
    # no top-level nominal to take the % of: exit 2 at load, not a crash in check or run
    data = stacked()
    data["uncertainty"]["noise"] = {"motor.thrust_scale": {"process": "gaussian", "sigma": "1 %"}}
    with pytest.raises(ConfigError, match=r"uncertainty.noise.motor.thrust_scale: '%' needs a nominal value.*"
                                          r"give the spread as a number \(1 % of a scale is 0.01\)"):
        load(data)


@pytest.mark.filterwarnings("ignore::srtfs.errors.FlightsFailedWarning")  # (the sustainer's min_speed inhibits it)
def test_per_step_noise_on_a_stack_acts_on_each_stage_motor(tmp_path):
    # the noise terms are knobs of the flight, not of a section: on a stages config
    # motor.thrust_scale scales whichever stage's motor burns (no top-level motor needed)
    from srtfs.runner import run
    from srtfs.store import open_results

    data = stacked()
    data["uncertainty"] = {"dispersions": {}}
    quiet = load_config_text(yaml.safe_dump(data), base_dir=TINY.parent, source_name="s.yaml")
    data["uncertainty"]["noise"] = {"motor.thrust_scale": {"process": "wiener", "sigma": 0.3},
                                    "rocket.aerodynamics.cd_scale": {"process": "gaussian", "sigma": 0.02}}
    noisy = load_config_text(yaml.safe_dump(data), base_dir=TINY.parent, source_name="s.yaml")
    assert noisy.uncertainty.noise["motor.thrust_scale"].sigma == 0.3
    apogee = []
    for name, cfg in (("quiet", quiet), ("noisy", noisy)):
        res = open_results(run(cfg, tmp_path / f"{name}.h5", flights=6, workers=1))
        apogee.append(np.asarray(res.events["apogee_agl_m"]))
    assert np.ptp(apogee[0]) == 0.0  # no dispersion, no noise: the same flight six times
    assert np.ptp(apogee[1]) > 1.0  # each flight its own thrust walk


def test_a_misspelt_stage_in_a_key_gets_a_suggestion():
    import pathlib

    import srtfs
    from srtfs.config import with_values
    from srtfs.errors import ConfigError

    cfg = srtfs.load_config(pathlib.Path(__file__).parents[1] / "configs" / "two_stage.yaml")
    with pytest.raises(ConfigError, match="no stage named 'boostr'; did you mean 'booster'"):
        with_values(cfg, {"stages.boostr.rocket.dry_mass": 5})


def _separation_warnings(path, stage: int, times) -> dict[str, list[str]]:
    """``check``'s separation warnings for each timed separation of stage ``stage`` (``run``
    says the same ones, asserted here)."""
    import yaml

    from srtfs.analysis.rocket import flight_warnings, rocket_summary
    from srtfs.config import load_config

    data = yaml.safe_load(path.read_text())
    found = {}
    for when in times:
        data["stages"][stage]["separation"] = {"trigger": "time", "time": when}
        path.write_text(yaml.safe_dump(data))
        cfg = load_config(path)
        found[when] = [w for w in rocket_summary(cfg)["warnings"] if "separation at" in w]
        assert [w for w in flight_warnings(cfg) if "separation at" in w] == found[when]  # run says it too
    return found


def test_a_timed_separation_on_the_rail_or_in_the_burn_is_warned_of(tmp_path):
    # two_stage.yaml's booster motor (Cesaroni M1670) burns 3.9 s; the stack leaves its 5.2 m
    # rail in well under a second: a separation at 0.1 s is on the rail, one at 1 s in the burn

    from stagekit import certain_two_stage

    found = _separation_warnings(certain_two_stage(tmp_path), 0, ("0.1 s", "1 s", "6 s"))
    assert len(found["0.1 s"]) == 1 and "before the stack leaves the rail" in found["0.1 s"][0]
    assert found["1 s"] == ["stages.booster.separation at 1 s, during its motor's burn (to 3.9 s): "
                            "the booster tumbles on under thrust as a point mass"]
    assert found["6 s"] == []


def test_a_top_stage_ignition_time_before_the_middle_stage_separates_is_refused(tmp_path):
    # the middle stage lights at 5.9 s and burns 3.45 s: its burnout separation is at 10.35 s,
    # not at its burn time plus the delay (4.45 s) counted from launch
    import yaml

    from srtfs.config import load_config
    from srtfs.errors import ConfigError
    from stagekit import certain_three_stage

    path = certain_three_stage(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["stages"][2]["ignition"] = {"time": "8 s"}
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"stages\.sustainer\.ignition\.time.*8 s is before the "
                                          r"separation from middle at 10\.35 s"):
        load_config(path)
    data["stages"][2]["ignition"] = {"time": "11 s"}
    path.write_text(yaml.safe_dump(data))
    assert load_config(path).stages[2].ignition.time == 11.0


def test_a_middle_stage_s_timed_separation_inside_its_burn_or_before_it_flies_free_is_warned_of(tmp_path):
    # the middle stage flies free at 4.9 s, lights at 5.9 s and burns out at 9.35 s

    from stagekit import certain_three_stage

    found = _separation_warnings(certain_three_stage(tmp_path), 1, ("4 s", "7 s", "12 s"))
    assert found["4 s"] == ["stages.middle.separation at 4 s, before the middle separates from the "
                            "booster (at 4.9 s): the stage above leaves it as soon as it flies free"]
    assert found["7 s"] == ["stages.middle.separation at 7 s, during its motor's burn (5.9 to 9.35 s): "
                            "the middle tumbles on under thrust as a point mass"]
    assert found["12 s"] == []
