"""Staging times and separated bodies on configs/two_stage.yaml, flown deterministically (no
wind gusts, no dispersions, no failures): separation delays of every trigger, an ignition
time before an altitude separation, a separation never reached, the booster under its chute."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
import yaml

import srtfs
from srtfs.config import load_config_text
from srtfs.core.records import STATUS_CODES
from srtfs.errors import ConfigError
from srtfs.runner import run

TWO_STAGE = pathlib.Path(__file__).resolve().parents[1] / "configs" / "two_stage.yaml"
R_DRY = 287.05  # J/(kg K), dry air
G_SITE = 9.791  # m/s², WGS84 normal gravity at 33° N, 1.4 km (Moritz 1980: 9.7959 at sea level)


def det(change=None):
    data = yaml.safe_load(TWO_STAGE.read_text())
    data["wind"]["turbulence_intensity"] = 0.0
    data.pop("uncertainty", None)
    for stage in data["stages"]:
        for device in stage.get("recovery", []):
            device.pop("failure_probability", None)
        if "ignition" in stage:
            stage["ignition"].pop("failure_probability", None)
    if change:
        change(data["stages"][0], data["stages"][1], data)
    return load_config_text(yaml.safe_dump(data), base_dir=TWO_STAGE.parent, source_name=str(TWO_STAGE))


def fly(tmp_path, cfg, name="s"):
    res = srtfs.open_results(run(cfg, tmp_path / f"{name}.h5", flights=1, workers=1))
    return res, res.body("booster")


@pytest.fixture(scope="module")
def nominal(tmp_path_factory):
    return fly(tmp_path_factory.mktemp("nominal"), det())


def test_every_separation_trigger_waits_its_delay(tmp_path, nominal):
    top, _ = nominal
    burnout = float(top.body("booster").events["burnout_time_s"][0])
    np.testing.assert_allclose(top.events["separation_time_s"][0], burnout + 1.0, atol=1e-9)  # burnout + 1 s

    def timed(booster, sustainer, data):
        booster["separation"] = {"trigger": "time", "time": "5.5 s", "delay": "0.5 s"}
    top, _ = fly(tmp_path, det(timed), "timed")
    np.testing.assert_allclose(top.events["separation_time_s"][0], 6.0, atol=1e-9)
    np.testing.assert_allclose(top.events["ignition_time_s"][0], 8.0, atol=1e-9)  # its 2 s after

    def at_altitude(delay):
        def change(booster, sustainer, data):
            booster["separation"] = {"trigger": "altitude", "altitude": "1000 m", "delay": f"{delay} s"}
        return change
    now, _ = fly(tmp_path, det(at_altitude(0.0)), "alt0")
    later, _ = fly(tmp_path, det(at_altitude(0.3)), "alt3")
    crossing = float(now.events["separation_time_s"][0])
    assert 3.0 < crossing < 6.0
    np.testing.assert_allclose(later.events["separation_time_s"][0], crossing + 0.3, atol=1e-9)


def test_an_ignition_time_before_an_altitude_separation_lights_at_the_separation(tmp_path):
    def change(booster, sustainer, data):
        booster["separation"] = {"trigger": "altitude", "altitude": "1000 m"}
        sustainer["ignition"] = {"time": "4.0 s", "max_tilt": "20 deg", "min_speed": "40 m/s"}
    top, _ = fly(tmp_path, det(change))
    separation = float(top.events["separation_time_s"][0])
    assert separation > 4.0  # the stack climbs past 1000 m after 4 s
    np.testing.assert_allclose(top.events["ignition_time_s"][0], separation, atol=1e-9)
    burn = float(top.events["burnout_time_s"][0]) - separation
    np.testing.assert_allclose(burn, 3.45, atol=0.02)  # the L1395's whole curve, from its start


def test_a_separation_never_reached_is_a_failure_of_both_bodies(tmp_path):
    def change(booster, sustainer, data):
        booster["separation"] = {"trigger": "altitude", "altitude": "5000 m"}  # the stack peaks ≈ 4.1 km
    with pytest.warns(srtfs.errors.FlightsFailedWarning):
        res = srtfs.open_results(run(det(change), tmp_path / "never.h5", flights=1, workers=1))
    assert res.status[0] == 9 and res.body("booster").status[0] == 9  # "stages never separated"
    assert math.isnan(res.events["separation_time_s"][0])


def test_the_booster_under_its_chute_falls_at_the_chutes_terminal_speed(nominal):
    # v = sqrt(2 m g / (rho CdA)) with CdA the chute's 1.2 m² (plus the body's axial 0.52 x
    # 81 cm², 0.35 %): the tumble area (0.16 m², 13 %) applies only while nothing is open
    _, booster = nominal
    mass = np.asarray(booster.trajectories["mass_kg"])[0]
    mass = float(mass[np.isfinite(mass)][-1])
    rho = 86000.0 / (R_DRY * 303.15)  # the site's air at the pad (dry; humidity: < 0.5 %)
    chute = math.sqrt(2.0 * mass * G_SITE / (rho * (1.2 + 0.52 * math.pi * 0.1016 ** 2 / 4)))
    vz = np.asarray(booster.trajectories["vertical_speed_mps"])[0]
    speed = -float(vz[np.isfinite(vz)][-1])  # the last sample before landing (the wind drifts it sideways)
    np.testing.assert_allclose(speed, chute, rtol=0.015)
    tumbled = math.sqrt(2.0 * mass * G_SITE / (rho * (1.2 + 0.16)))
    assert abs(speed - tumbled) > 0.04 * tumbled


def test_tumble_cd_area_on_the_top_stage_is_refused():
    def change(booster, sustainer, data):
        sustainer["tumble_cd_area"] = "0.2 m^2"
    with pytest.raises(ConfigError, match="stages.sustainer.tumble_cd_area: the top stage flies its own"):
        det(change)


def three(middle_change):
    """two_stage.yaml with a middle stage: a copy of the sustainer that separates 1 s after its
    burnout, the sustainer lit 2 s after that separation."""
    def change(booster, sustainer, data):
        middle = {**yaml.safe_load(yaml.safe_dump(sustainer)), "name": "middle",
                  "separation": {"trigger": "burnout", "delay": "1 s"}}
        middle["ignition"] = {"delay": "1 s"}
        middle["recovery"] = [{"name": "middle_chute", "cd_area": "1 m^2", "deploy": "apogee"}]
        middle["rocket"].pop("geometry")
        middle["rocket"]["aerodynamics"] = dict(booster["rocket"]["aerodynamics"])
        sustainer["ignition"] = {"delay": "2 s"}
        middle_change(middle)
        data["stages"] = [booster, middle, sustainer]
    return det(change)


@pytest.mark.filterwarnings("ignore::srtfs.errors.FlightsFailedWarning")
def test_a_middle_stage_that_never_lights_never_burns_out_and_is_the_flight_s_status(tmp_path):
    # its burnout separation never comes: the middle and the top land as one, status "ignition
    # failed" for both (what went wrong first), and the top's motor never lights
    def fails(middle):
        middle["ignition"]["failure_probability"] = 1.0
    res = srtfs.open_results(run(three(fails), tmp_path / "f.h5", flights=1, workers=1))
    codes = {name: int(res.body(name).status[0]) if name != "sustainer" else int(res.status[0])
             for name in ("sustainer", "middle", "booster")}
    assert codes["booster"] == 0, codes  # it separated as usual, at its burnout + 1 s
    assert codes["sustainer"] == codes["middle"] != 0, codes
    assert STATUS_CODES[codes["sustainer"]] == "upper stage ignition failed"
    assert math.isnan(res.events["ignition_time_s"][0])
    one_separation = float(res.body("booster").events["separation_time_s"][0])
    np.testing.assert_allclose(res.events["separation_time_s"][0], one_separation)


def test_each_body_s_separation_is_the_one_it_began_to_fly_alone_at(tmp_path):
    # three stages: the booster leaves at its burnout + 1 s, the top (and the middle body) at the
    # middle's burnout + 1 s, the stack's second separation
    res = srtfs.open_results(run(three(lambda middle: None), tmp_path / "t.h5", flights=1, workers=1))
    booster, middle = res.body("booster").events, res.body("middle").events
    assert int(res.status[0]) == 0 and int(res.body("middle").status[0]) == 0
    np.testing.assert_allclose(booster["separation_time_s"][0], booster["burnout_time_s"][0] + 1.0, atol=1e-9)
    np.testing.assert_allclose(middle["separation_time_s"][0], middle["burnout_time_s"][0] + 1.0, atol=1e-9)
    np.testing.assert_allclose(res.events["separation_time_s"][0], middle["separation_time_s"][0], rtol=0, atol=0)
    assert middle["burnout_time_s"][0] > booster["separation_time_s"][0] + 1.0  # lit 1 s after the first


@pytest.mark.filterwarnings("ignore::srtfs.errors.FlightsFailedWarning")
def test_a_middle_stage_s_inhibit_stays_the_status_when_the_top_lights(tmp_path):
    # a time separation: the top separates and lights, but its flight lacked the middle's burn
    def inhibited(middle):
        middle["separation"] = {"trigger": "time", "time": "8 s"}
        middle["ignition"]["min_speed"] = "1000 m/s"
    res = srtfs.open_results(run(three(inhibited), tmp_path / "i.h5", flights=1, workers=1))
    assert STATUS_CODES[int(res.status[0])] == \
        "upper stage not ignited: speed below ignition.min_speed"
    assert res.body("middle").status[0] == res.status[0]
    assert np.isfinite(res.events["ignition_time_s"][0])  # the top stage did light


@pytest.mark.filterwarnings("ignore::srtfs.errors.FlightsFailedWarning")
def test_a_body_released_at_the_pad_lands_there(tmp_path):
    # a booster too weak to leave the rail separates where it stands: it lands at once, it does
    # not fall through the ground until max_time
    def weak(booster, sustainer, data):
        booster["motor"] = {"thrust_curve": [[0, 0], [0.001, 1000], [0.002, 0]], "position": "1.3 m",
                            "propellant_mass": "0.001 kg", "length": "0.2 m", "diameter": "75 mm"}
    res = srtfs.open_results(run(det(weak), tmp_path / "w.h5", flights=1, workers=1))
    booster = res.body("booster")
    assert float(booster.events["landing_time_s"][0]) < 1.5  # separated at burnout + 1 s
    assert abs(float(booster.events["landing_north_m"][0])) < 0.1


def test_a_stage_s_own_knobs_disperse_its_own_motor(tmp_path, nominal):
    # stages.<name>.motor.thrust_scale / burn_time_scale: the sustainer's thrust moves only what
    # follows its ignition; the booster's burn time moves its burnout and so its separation
    def dispersed(booster, sustainer, data):
        data["uncertainty"] = {"dispersions": {
            "stages.sustainer.motor.thrust_scale": {"distribution": "uniform", "low": 0.9, "high": 1.1},
            "stages.booster.motor.burn_time_scale": {"distribution": "uniform", "low": 0.95, "high": 1.05}}}
    res = srtfs.open_results(run(det(dispersed), tmp_path / "k.h5", flights=12, workers=1))
    thrust = np.asarray(res.params["stages.sustainer.motor.thrust_scale"])
    stretch = np.asarray(res.params["stages.booster.motor.burn_time_scale"])
    assert np.ptp(thrust) > 0.05 and np.ptp(stretch) > 0.02
    burn = float(nominal[0].body("booster").events["burnout_time_s"][0])  # the booster's, unscaled
    np.testing.assert_allclose(res.events["separation_time_s"], burn * stretch + 1.0, atol=1e-6)
    # a hotter sustainer flies higher: the apogee rises with it over the flights' own scatter
    apogee = np.asarray(res.events["apogee_agl_m"])
    assert np.corrcoef(thrust, apogee)[0, 1] > 0.9


@pytest.mark.filterwarnings("ignore::srtfs.errors.FlightWarning", "ignore::srtfs.errors.FlightsFailedWarning")
def test_a_middle_stage_timed_to_separate_before_it_flies_free_separates_then_and_lights_on_its_own(tmp_path):
    # the middle's separation (4 s) is due before the booster leaves it (≈ 4.9 s): the middle and
    # the top part at once as the booster separates; the middle body, a point mass, still lights
    # at its planned time (1 s after it flew free) by the ignition rules, a tilt limit refusing it
    def early(tilt):
        def change(middle):
            middle["separation"] = {"trigger": "time", "time": "4 s"}
            if tilt:
                middle["ignition"]["max_tilt"] = "20 deg"
        return change
    for tilt in (False, True):
        res = srtfs.open_results(run(three(early(tilt)), tmp_path / f"e{tilt}.h5", flights=1, workers=1))
        booster, middle = res.body("booster").events, res.body("middle").events
        freed = float(booster["separation_time_s"][0])
        assert 4.5 < freed < 5.5
        np.testing.assert_allclose(middle["separation_time_s"][0], freed, rtol=0, atol=0)
        np.testing.assert_allclose(res.events["separation_time_s"][0], freed, rtol=0, atol=0)
        np.testing.assert_allclose(res.events["ignition_time_s"][0], freed + 2.0, atol=1e-9)  # the top's own
        assert int(res.status[0]) == 0
        if tilt:
            assert STATUS_CODES[int(res.body("middle").status[0])] == \
                "upper stage not ignited: tilt beyond ignition.max_tilt"
            assert math.isnan(middle["ignition_time_s"][0])
            np.testing.assert_allclose(middle["burnout_time_s"][0], booster["burnout_time_s"][0])
        else:
            assert int(res.body("middle").status[0]) == 0
            np.testing.assert_allclose(middle["ignition_time_s"][0], freed + 1.0, atol=1e-9)
            np.testing.assert_allclose(middle["burnout_time_s"][0] - middle["ignition_time_s"][0], 3.45, atol=0.02)
