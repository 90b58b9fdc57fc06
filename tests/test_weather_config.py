"""Weather in the config: wind levels, forecasts, per-flight draws, `srtfs weather`."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
import pytest
import yaml

import srtfs
import weatherkit as wk
from srtfs.cli import main
from srtfs.config import load_config_text
from srtfs.core import rng
from srtfs.errors import ConfigError
from srtfs.montecarlo import dispersions
from srtfs.montecarlo.weather import flight_profiles, pack_profiles, profiles_for_flights

TINY = pathlib.Path(__file__).parent / "data" / "tiny.yaml"
WINDOW = ["2026-06-20T01:00Z", "2026-06-20T04:00Z"]


def _tiny(**sections) -> dict:
    data = yaml.safe_load(TINY.read_text(encoding="utf-8"))
    data.pop("uncertainty")
    data.update(sections)
    return data


def _load(tmp_path, data) -> srtfs.config.Config:
    path = tmp_path / "cfg.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return srtfs.load_config(path)


def _forecast_cfg(tmp_path, name="om.json", time="2026-06-20T02:30Z", member=0, **kw):
    wk.write_json(tmp_path / name, wk.open_meteo(wk.hours(), **kw))
    atm = {"model": "forecast", "file": name, "time": time, "member": member}
    return _load(tmp_path, _tiny(atmosphere=atm))


def _apogee_landing(cfg):
    res = srtfs.simulate(cfg, flights=1, seed=1, workers=1)
    ev = res.events
    return np.array([ev["apogee_agl_m"][0], ev["landing_east_m"][0], ev["landing_north_m"][0]])


def test_forecast_flies_like_constant_wind(tmp_path):
    """A forecast with US 1976 temperatures and a constant 6 m/s wind from 90 deg flies like
    tiny.yaml's constant-wind, standard-atmosphere config."""
    reference = _apogee_landing(_load(tmp_path, _tiny()))
    cfg = _forecast_cfg(tmp_path, surface_elevation=1500.0, speed_mps=6.0, direction_deg=90.0)
    assert cfg.atmosphere.sounding_data is not None and not cfg.atmosphere.per_flight_weather
    assert any("wind.speed" in note for note in cfg.notes)  # the wind section stays, unused
    flown = _apogee_landing(cfg)
    assert reference[1] < -50.0  # drifted west, downwind of an east wind
    np.testing.assert_allclose(flown, reference, rtol=1e-6, atol=1e-3)


def test_wind_levels_fly_like_constant_wind(tmp_path):
    reference = _apogee_landing(_load(tmp_path, _tiny()))
    levels = {"reference": "msl", "table": [["1500 m", "6 m/s", "90 deg", 0.0],
                                            ["3000 m", "6 m/s", "90 deg", 0.0]]}
    cfg = _load(tmp_path, _tiny(wind={"levels": levels}))
    np.testing.assert_allclose(cfg.wind.levels_data.height_agl_m, [0.0, 1500.0])
    np.testing.assert_allclose(_apogee_landing(cfg), reference, rtol=1e-9, atol=1e-6)
    # the resolved config shows the user's levels, not the derived table, and loads back equal
    text = cfg.resolved_yaml()
    assert "levels" in text and "table: [" not in text
    assert load_config_text(text, tmp_path) == cfg


def test_wind_levels_csv_in_config(tmp_path):
    (tmp_path / "winds.csv").write_text(
        "altitude_ft,speed_kt,direction_deg,turbulence_intensity\n0,10,270,0.1\n1000,20,280,0.2\n",
        encoding="utf-8")
    cfg = _load(tmp_path, _tiny(wind={"levels": {"table": "winds.csv"}}))
    lv = cfg.wind.levels_data
    np.testing.assert_allclose(lv.height_agl_m, [0.0, 304.8])
    np.testing.assert_allclose(lv.speed_mps, [10 * 1852 / 3600, 20 * 1852 / 3600])
    np.testing.assert_allclose(lv.turbulence_intensity, [0.1, 0.2])
    assert cfg.wind.profile == "table"
    from srtfs.flight import build_vehicle  # the kernel flies each level's own intensity

    np.testing.assert_allclose(build_vehicle(cfg).wind_table[3], [0.1, 0.2])
    assert not any("largest level's" in note for note in cfg.notes)


@pytest.mark.parametrize(("wind", "words"), [
    ({"levels": {"table": [[0, 1, 2, 0], [0, 1, 2, 0]]}}, "strictly increase"),
    ({"levels": {"table": [[0, "3 kg", 2, 0]]}}, "expected a speed"),
    ({"levels": {"table": [[0, 1, 2, 0]]}, "profile": "table", "table": [[0, 1, 2]]}, "not both"),
    ({"levels": {"table": [[0, 1, 2, 0], [1000, "900 kt", 2, 0]]}}, "speed 463 m/s is implausible"),
    ({"profile": "table", "table": [[0, 5, 270], [3000, 500, 270]]}, "speed 500 m/s is implausible"),
])
def test_wind_levels_errors(tmp_path, wind, words):
    with pytest.raises(ConfigError, match=words):
        _load(tmp_path, _tiny(wind=wind))


def test_times_outside_the_file_refused(tmp_path):
    with pytest.raises(ConfigError) as err:
        _forecast_cfg(tmp_path, time="2026-06-21T12:00Z")
    text = str(err.value)
    assert "atmosphere.time" in text and "om.json" in text
    assert "2026-06-20T00:00:00Z to 2026-06-20T05:00:00Z" in text
    with pytest.raises(ConfigError, match="outside"):
        _forecast_cfg(tmp_path, time=["2026-06-20T03:00Z", "2026-06-20T09:00Z"])
    with pytest.raises(ConfigError, match="members 0..0, not 3"):
        _forecast_cfg(tmp_path, member=3)
    data = _tiny(atmosphere={"model": "forecast", "file": "om.json", "time": "2026-06-21T12:00Z"})
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(data), encoding="utf-8")
    assert main(["check", str(tmp_path / "bad.yaml")]) == 2


def test_a_member_is_a_number_or_all(tmp_path):
    wk.write_json(tmp_path / "ens.json", wk.open_meteo(wk.hours(), members=range(3)))
    for member in (True, -1, 1.5, "two"):
        atm = {"model": "forecast", "file": "ens.json", "time": "2026-06-20T02:00Z", "member": member}
        with pytest.raises(ConfigError, match=r"atmosphere.member: expected an ensemble member number >= 0"):
            _load(tmp_path, _tiny(atmosphere=atm))


def test_member_drawn_per_flight_at_the_right_rate(tmp_path):
    cfg = _forecast_cfg(tmp_path, "ens.json", time=WINDOW, member="all", members=range(5))
    assert cfg.atmosphere.per_flight_weather and cfg.atmosphere.sounding_data is None
    n = 20000
    keys = rng.flight_keys(3, np.arange(n))
    draws = dispersions.weather_draws(cfg, keys)
    counts = np.bincount(draws["atmosphere.member"].astype(int), minlength=5)
    # binomial(n, 1/5): mean 4000, sigma 56.6; 5 sigma bounds
    sigma = np.sqrt(n * 0.2 * 0.8)
    assert np.all(np.abs(counts - n * 0.2) < 5 * sigma), counts
    start, end = (float(np.datetime64(t[:-1], "s").astype("int64")) for t in WINDOW)
    t = draws["launch.time"]
    assert t.min() >= start and t.max() <= end
    assert abs(np.mean(t) - (start + end) / 2) < 5 * (end - start) / np.sqrt(12 * n)
    # a flight's draw does not depend on the batch it is drawn in
    alone = dispersions.weather_draws(cfg, keys[1234:1235])
    assert alone["atmosphere.member"][0] == draws["atmosphere.member"][1234]
    assert alone["launch.time"][0] == draws["launch.time"][1234]
    assert set(dispersions.sample(cfg, keys[:3])) == {"atmosphere.member", "launch.time"}


def test_profiles_for_flights(tmp_path):
    cfg = _forecast_cfg(tmp_path, "ens.json", time="2026-06-20T02:00Z", member="all",
                        members=range(3), member_speed=lambda m: 2.0 + m, speed_unit="m/s")
    keys = rng.flight_keys(1, np.arange(50))
    values = dispersions.sample(cfg, keys)
    profiles = profiles_for_flights(cfg, values)
    assert len(profiles) == 50
    for p, m in zip(profiles, values["atmosphere.member"], strict=True):
        np.testing.assert_allclose(p.wind_speed_mps, 2.0 + m)
    fw = flight_profiles(cfg, values)
    assert len(fw.profiles) == 3 and fw.index.shape == (50,)
    packed = pack_profiles(fw.profiles)
    assert packed.height_m.shape == (3, int(packed.levels.max()))
    np.testing.assert_allclose(np.hypot(packed.wind_east_mps, packed.wind_north_mps)[:, 0],
                               2.0 + fw.member)


def test_each_flight_flies_its_own_member(tmp_path):
    """member: all: flight i of the ensemble run flies exactly as flight i of a run fixed to the
    member it drew (same seed, same keys: the same gusts), and a faster member drifts further."""
    kw = dict(members=range(3), member_speed=lambda m: 2.0 + 3.0 * m, speed_unit="m/s")
    cfg = _forecast_cfg(tmp_path, "ens.json", time="2026-06-20T02:00Z", member="all", **kw)
    res = srtfs.simulate(cfg, flights=12, seed=4, workers=1)
    drawn = res.params["atmosphere.member"].astype(int)
    assert len(set(drawn)) > 1 and np.all(res.status == 0)
    for m in sorted(set(drawn)):
        fixed = srtfs.simulate(_forecast_cfg(tmp_path, "ens.json", time="2026-06-20T02:00Z", member=int(m),
                                             **kw), flights=12, seed=4, workers=1)
        same = drawn == m
        for name in ("apogee_agl_m", "landing_east_m", "landing_north_m"):
            np.testing.assert_allclose(res.events[name][same], fixed.events[name][same], rtol=1e-12,
                                       atol=1e-9, err_msg=name)
    drift = np.hypot(res.events["landing_east_m"], res.events["landing_north_m"])
    means = [drift[drawn == m].mean() for m in sorted(set(drawn))]
    assert np.all(np.diff(means) > 0.0)


def test_a_launch_window_flies_per_flight_times(tmp_path):
    cfg = _forecast_cfg(tmp_path, "ens.json", time=WINDOW, member="all", members=range(3))
    res = srtfs.simulate(cfg, flights=6, seed=2, workers=1)
    assert np.all(res.status == 0)
    start, end = (float(np.datetime64(t[:-1], "s").astype("int64")) for t in WINDOW)
    assert np.all((res.params["launch.time"] >= start) & (res.params["launch.time"] <= end))


def test_weather_command(tmp_path, capsys):
    wk.write_json(tmp_path / "ens.json", wk.open_meteo(wk.hours(), members=range(4),
                                                        member_speed=lambda m: 2.0 + m))
    png = tmp_path / "ens.png"
    assert main(["weather", str(tmp_path / "ens.json"), "--time", "2026-06-20T01:30Z",
                 "-o", str(png), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["kind"] == "ensemble" and report["members"] == 4
    np.testing.assert_allclose(report["spread"]["speed_min_mps"], 2.0, rtol=1e-6)
    np.testing.assert_allclose(report["spread"]["speed_max_mps"], 5.0, rtol=1e-6)
    assert png.stat().st_size > 10000
    forecast = (tmp_path / "ens.json").read_bytes()
    capsys.readouterr()
    for out, word in ((png, "--overwrite"), (tmp_path / "ens.json", "is an input")):  # nothing is lost
        assert main(["weather", str(tmp_path / "ens.json"), "-o", str(out)]) == 2
        assert word in capsys.readouterr().err
    assert (tmp_path / "ens.json").read_bytes() == forecast
    assert main(["weather", str(tmp_path / "ens.json"), "-o", str(png), "--overwrite"]) == 0
    assert main(["weather", str(tmp_path / "ens.json"), "--time", "2026-07-01T00:00Z"]) == 2
    assert "ens.json" in capsys.readouterr().err
    assert main(["weather", str(tmp_path / "ens.json"), "--time", "soon"]) == 2
    assert "error: --time: expected a UTC time" in capsys.readouterr().err
    broken = wk.open_meteo(wk.hours())
    broken["latitude"] = "forty"
    wk.write_json(tmp_path / "broken.json", broken)  # the file's fault, not --time's
    assert main(["weather", str(tmp_path / "broken.json"), "--time", "2026-06-20T01:30Z"]) == 2
    assert "broken.json: latitude: expected a number of degrees, got 'forty'" in capsys.readouterr().err
    sounding = tmp_path / "s.csv"
    sounding.write_text("height_m,pressure_pa,temperature_c,wind_speed_mps,wind_direction_deg\n"
                        "400,96000,10,3,270\n1000,89900,6,8,360\n", encoding="utf-8")
    assert main(["weather", str(sounding)]) == 0
    assert "sounding" in capsys.readouterr().out
    assert main(["weather", str(sounding), "--at", "95,0"]) == 2  # (read "outside the grid" of a netCDF)
    assert "--at: a latitude lies within -90..90 deg" in capsys.readouterr().err
    for option in (["--member", "2"], ["--time", "2026-06-20T12:00Z"], ["--at", "40,-105"]):
        assert main(["weather", str(sounding), *option]) == 2  # (ignored, silently, before)
        err = capsys.readouterr().err
        assert f"{option[0]}: " in err and "is a sounding, one profile" in err, err


def test_model_inferred_from_the_file(tmp_path):
    wk.write_json(tmp_path / "om.json", wk.open_meteo(wk.hours()))
    cfg = _load(tmp_path, _tiny(atmosphere={"file": "om.json", "time": "2026-06-20T01:00Z"}))
    assert cfg.atmosphere.model == "forecast"
    (tmp_path / "s.csv").write_text(
        "height_m,pressure_pa,temperature_c,wind_speed_mps,wind_direction_deg\n"
        "1400,86000,20,3,270\n3000,70000,10,8,280\n", encoding="utf-8")
    cfg = _load(tmp_path, _tiny(atmosphere={"file": "s.csv"}))
    assert cfg.atmosphere.model == "sounding" and cfg.atmosphere.sounding.endswith("s.csv")
    with pytest.raises(ConfigError, match="member: given but model is 'standard'"):
        _load(tmp_path, _tiny(atmosphere={"member": "all"}))


def test_a_weather_file_given_as_the_other_model_names_the_model_that_reads_it(tmp_path):
    (tmp_path / "s.csv").write_text(
        "height_m,pressure_pa,temperature_c,wind_speed_mps,wind_direction_deg\n"
        "1400,86000,20,3,270\n3000,70000,10,8,280\n", encoding="utf-8")
    wk.write_json(tmp_path / "om.json", wk.open_meteo(wk.hours()))
    (tmp_path / "om.txt").write_text((tmp_path / "om.json").read_text(), encoding="utf-8")
    cases = [({"model": "forecast", "file": "s.csv", "time": "2026-06-20T01:00Z"},
              r"s.csv:1: not valid JSON .*; it reads as a sounding: set atmosphere.model: sounding "
              r"\(named by atmosphere.file in "),
             ({"model": "sounding", "sounding": "om.json"},
              r"om.json:1: not a UWyo .*; it looks like a forecast \(Open-Meteo JSON or netCDF\): give it "
              r"as atmosphere.file with atmosphere.model: forecast \(named by atmosphere.sounding in "),
             ({"file": "om.txt"}, r"om.txt:1: .*; it looks like a forecast")]  # (a sounding by its name)
    for atm, words in cases:
        with pytest.raises(srtfs.errors.FormatError, match=words):
            _load(tmp_path, _tiny(atmosphere=atm))
    (tmp_path / "bad.csv").write_text("height_m,speed\n1,2\n", encoding="utf-8")  # neither kind
    with pytest.raises(srtfs.errors.FormatError) as said:
        _load(tmp_path, _tiny(atmosphere={"model": "forecast", "file": "bad.csv",
                                          "time": "2026-06-20T01:00Z"}))
    assert "atmosphere.model" not in str(said.value)


def test_a_netcdf_forecast_given_as_a_sounding_names_the_forecast_model(tmp_path):
    pytest.importorskip("xarray")
    wk.write_era5(tmp_path / "era5.nc", np.array(wk.hours(), dtype="datetime64[m]"))
    with pytest.raises(srtfs.errors.FormatError, match=r"era5.nc: not a text file .*; it looks like a "
                                                       r"forecast .*atmosphere.model: forecast"):
        _load(tmp_path, _tiny(atmosphere={"model": "sounding", "sounding": "era5.nc"}))


def test_weather_command_netcdf_site(tmp_path, capsys):
    pytest.importorskip("xarray")
    path = wk.write_era5(tmp_path / "era5.nc", np.array(wk.hours(), dtype="datetime64[m]"))
    assert main(["weather", str(path), "--at", "40.0,-105.0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["levels"][0]["pressure_pa"] == 100000.0
    assert main(["weather", str(path), "--at", "45.0,-105.0"]) == 2
    err = capsys.readouterr().err
    assert "era5.nc" in err and "outside the grid" in err
    assert main(["weather", str(tmp_path)]) == 2  # a folder, not a file


def test_weather_at_takes_angles_with_units(tmp_path, capsys):
    pytest.importorskip("xarray")
    path = wk.write_era5(tmp_path / "era5.nc", np.array(wk.hours(), dtype="datetime64[m]"))
    assert main(["weather", str(path), "--at", "40.0,-105.0", "--json"]) == 0
    bare = json.loads(capsys.readouterr().out)
    for at in ("40 deg,-105 deg", f"{math.radians(40.0)!r} rad,-105 degree"):
        assert main(["weather", str(path), "--at", at, "--json"]) == 0
        assert json.loads(capsys.readouterr().out) == bare
    assert main(["weather", str(path), "--at", "40 m,-105"]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "--at: expected an angle" in err and "(a length)" in err and "Traceback" not in err, err


def test_the_pad_gets_the_wind_between_the_levels_around_it():
    # a level 50 m below the pad (3 m/s from the south), one 100 m above (15 m/s from the west):
    # the pad's wind is a third of the way between them, per component, not the upper one's
    from types import SimpleNamespace

    from srtfs.flight import _profile_wind

    snd = SimpleNamespace(height_m=[1450.0, 1600.0, 3000.0], wind_speed_mps=[3.0, 15.0, 20.0],
                          wind_direction_deg=[180.0, 270.0, 270.0])
    table = _profile_wind(snd, 1500.0)
    np.testing.assert_allclose(table[0], [0.0, 100.0, 1500.0])
    east, north = 15.0 / 3.0, 3.0 * 2.0 / 3.0  # toward the east and the north
    np.testing.assert_allclose(table[1, 0], np.hypot(east, north), rtol=1e-12)
    np.testing.assert_allclose(table[2, 0], np.degrees(np.arctan2(-east, -north)) % 360.0, rtol=1e-12)
    np.testing.assert_allclose(table[1:3, 1:], [[15.0, 20.0], [270.0, 270.0]])
    level = _profile_wind(SimpleNamespace(height_m=[1500.0, 1600.0], wind_speed_mps=[3.0, 15.0],
                                          wind_direction_deg=[180.0, 270.0]), 1500.0)
    np.testing.assert_allclose(level[0], [0.0, 100.0])  # a level at the pad itself: kept as it is


def test_the_site_s_air_under_a_forecast_is_noted_as_unused(tmp_path):
    # the forecast gives the air: site.temperature (and a dispersion of it) change no flight
    wk.write_json(tmp_path / "om.json", wk.open_meteo(wk.hours()))
    atm = {"model": "forecast", "file": "om.json", "time": "2026-06-20T02:30Z", "member": 0}
    data = _tiny(atmosphere=atm)
    data["site"]["temperature"] = "30 degC"
    data["uncertainty"] = {"dispersions": {"site.temperature": {"distribution": "normal", "sigma": "5 K"}}}
    cfg = _load(tmp_path, data)
    assert any(n.startswith("site: site.temperature unused: the air's temperature") for n in cfg.notes), cfg.notes
    assert any(n.startswith("uncertainty.dispersions.site.temperature changes no flight") for n in cfg.notes)
    res = srtfs.simulate(cfg, flights=4, seed=1)
    assert np.ptp(res.params["site.temperature"]) > 1.0 and np.ptp(res.events["apogee_agl_m"]) == 0.0


@pytest.mark.parametrize(("wind", "unused"), [
    ({"profile": "log_law", "exponent": 0.2}, "wind.exponent unused by profile log_law"),
    ({"profile": "log_law", "exponent": 0.143}, "wind.exponent unused by profile log_law"),  # its default, written
    ({"profile": "power_law", "roughness_length": "0.1 m"}, "wind.roughness_length unused by profile power_law"),
    ({"profile": "constant", "reference_height": "20 m", "exponent": 0.2},
     "wind.exponent, wind.reference_height unused by profile constant"),
    ({"speed": "4 m/s", "levels": {"table": [["0 m", "6 m/s", "90 deg"], ["1000 m", "9 m/s", "90 deg"]]}},
     "wind.direction, wind.speed unused by wind.levels"),
])
def test_wind_keys_the_profile_does_not_read_are_noted(tmp_path, wind, unused):
    cfg = _load(tmp_path, _tiny(wind={"direction": "90 deg", **wind}))
    assert f"wind: {unused}" in cfg.notes, cfg.notes
    plain = _load(tmp_path, _tiny(wind={"profile": "log_law", "speed": "6 m/s", "roughness_length": "0.1 m"}))
    assert not [n for n in plain.notes if "unused" in n], plain.notes


def test_wind_levels_all_below_the_pad_are_noted(tmp_path):
    # tiny.yaml's pad is at 1500 m MSL: levels at 100 and 1000 m MSL are both below it, so the
    # wind is the upper level's, constant beyond the table's end, at every height of the flight
    levels = {"reference": "msl", "table": [["100 m", "5 m/s", "90 deg"], ["1000 m", "8 m/s", "90 deg"]]}
    cfg = _load(tmp_path, _tiny(wind={"levels": levels}))
    assert any(n.startswith("wind.levels: every level lies below the pad (site.elevation 1500 m MSL): "
                            "the highest, 8 m/s,") for n in cfg.notes), cfg.notes
    above = {"reference": "msl", "table": [["100 m", "5 m/s", "90 deg"], ["2000 m", "8 m/s", "90 deg"]]}
    assert not [n for n in _load(tmp_path, _tiny(wind={"levels": above})).notes if "below the pad" in n]


def test_weather_that_starts_well_above_the_pad_is_noted(tmp_path):
    # tiny.yaml's pad is at 1500 m MSL; a forecast whose ground is at 2500 m (its levels below
    # it dropped) leaves the first kilometre of air to extrapolation: said once; one whose
    # ground is the pad's says nothing
    high = _forecast_cfg(tmp_path, surface_elevation=2500.0)
    assert any(n.startswith("atmosphere: the lowest level of") and "lies 1000 m above the pad" in n
               for n in high.notes), high.notes
    level = _forecast_cfg(tmp_path, name="level.json", surface_elevation=1500.0)
    assert not [n for n in level.notes if "above the pad" in n], level.notes
