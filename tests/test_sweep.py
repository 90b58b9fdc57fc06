"""srtfs sweep: the --vary grammar, the product grid, the sweep file and the command."""

from __future__ import annotations

import json
import math
import pathlib
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import srtfs
from srtfs.analysis import sweep
from srtfs.cli import main
from srtfs.errors import InputError

KNOT_MPS = 1852.0 / 3600.0  # international knot: 1852 m per hour (exact, by definition)
ZERO_CELSIUS_K = 273.15  # SI brochure, 9th ed.

# A small, quick rocket: ~200 m apogee, one drogue at apogee; wind 6 m/s from the east.
TINY_YAML = (pathlib.Path(__file__).parent / "data" / "tiny.yaml").read_text(encoding="utf-8")


@pytest.fixture
def tiny(tmp_path):
    # the planar model: the drift checks below take the apogee above the pad, as a rocket that
    # flies in its rail's plane has it (the 3-D model weathercocks into this cross wind)
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY_YAML.replace("max_time: 200 s}", "max_time: 200 s, model: planar}"),
                    encoding="utf-8")
    return path


# --- the --vary grammar ----------------------------------------------------------------------

@pytest.mark.parametrize(("text", "key", "expected"), [
    ("wind.speed=0:10:2 m/s", "wind.speed", [0, 2, 4, 6, 8, 10]),
    ("wind.direction=0:315:45", "wind.direction", [0, 45, 90, 135, 180, 225, 270, 315]),
    ("rocket.aerodynamics.cd=0.31,0.4,0.6,0.8,1.0", "rocket.aerodynamics.cd",
     [0.31, 0.4, 0.6, 0.8, 1.0]),
    ("wind.speed=0:10:3", "wind.speed", [0, 3, 6, 9]),  # stop off the grid: not included
    ("wind.speed=0:8:4 kt", "wind.speed", [0, 4 * KNOT_MPS, 8 * KNOT_MPS]),
    ("wind.speed=4 m/s, 8 kt", "wind.speed", [4, 8 * KNOT_MPS]),
    ("site.temperature=10:20:5 degC", "site.temperature",
     [10 + ZERO_CELSIUS_K, 15 + ZERO_CELSIUS_K, 20 + ZERO_CELSIUS_K]),
    ("launch.azimuth=0:1:0.1", "launch.azimuth", [i / 10 for i in range(11)]),
    ("wind.speed=3:0:-1.5", "wind.speed", [3, 1.5, 0]),
    ("wind.speed=1kt,2kt", "wind.speed", [1852 / 3600, 2 * 1852 / 3600]),  # a knot: 1852 m per hour
    ("wind.speed=0:10:5kt", "wind.speed", [0, 5 * 1852 / 3600, 10 * 1852 / 3600]),
])
def test_parse_vary(text, key, expected):
    got_key, values = sweep.parse_vary(text)
    assert got_key == key
    np.testing.assert_allclose(values, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(("text", "needle"), [
    ("wind.speed", "KEY=LIST"),
    ("no.such.key=1,2", "no.such.key"),
    ("wind.speed=a,b", "not a number"),
    ("wind.speed=1:2", "start:stop:step"),
    ("wind.speed=0:10:-1", "never reaches"),
    ("wind.speed=1 kg,2 kg", "speed"),
    ("wind.speed=1kg,2", r"got '1 kg' \(a mass\)"),
    ("wind.speed=0:10:abc", "step 'abc' is not a number"),
    ("nope=1,2", r"nope: unknown config key$"),  # (it had suggested name, a text key)
    ("rocket.dry_mas=1,2", r"did you mean rocket.dry_mass"),
    ("wind.speed=0:1e:1", "stop '1e' is not a number"),
    ("wind.speed=1,,2", "empty"),
    ("simulation.seed=1,2", "same flights and seed"),
    ("simulation.flights=10,20", "--flights"),
])
def test_parse_vary_errors_name_the_option(text, needle):
    with pytest.raises(InputError, match=needle) as info:
        sweep.parse_vary(text)
    assert str(info.value).startswith("--vary")
    assert "\n" not in str(info.value)


@settings(max_examples=60, deadline=None)
@given(start=st.integers(-50, 50), step=st.integers(1, 20), count=st.integers(1, 40),
       scale=st.sampled_from([1.0, 0.1, 0.25]))
def test_range_hits_the_inclusive_stop(start, step, count, scale):
    a, d = start * scale, step * scale
    stop = a + (count - 1) * d
    _, values = sweep.parse_vary(f"wind.direction={a!r}:{stop!r}:{d!r}")
    assert len(values) == count
    np.testing.assert_allclose(np.diff(values), d, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose([values[0], values[-1]], [a, stop], atol=1e-9)


def test_grid_is_the_product_in_order():
    grid = sweep.grid_points({"wind.speed": [0.0, 5.0], "wind.direction": [0.0, 90.0, 180.0]})
    assert [tuple(p.values()) for p in grid] == [
        (0, 0), (0, 90), (0, 180), (5, 0), (5, 90), (5, 180)]
    with pytest.raises(InputError):
        sweep.grid_points({})


# --- the library -----------------------------------------------------------------------------

def test_run_sweep_writes_summary_and_point_stores(tiny, tmp_path):
    cfg = srtfs.load_config(tiny)
    out = tmp_path / "wind.h5"
    result = sweep.run_sweep(cfg, {"wind.speed": [0.0, 6.0]}, flights=10, seed=3, out=out,
                             workers=1)
    assert [p["vary"] for p in result["points"]] == [{"wind.speed": 0.0}, {"wind.speed": 6.0}]
    calm, windy = result["points"]
    # Drift under the drogue: wind speed × (descent time + deployment delay), with the
    # descent rate from weight = drag: v = sqrt(2 m g / (rho CdA)); rho(1500 m) = 1.0581 kg/m^3
    # (US Standard Atmosphere 1976), m = 2.0 kg after burnout, CdA = 1 m^2, delay 1 s.
    v_descent = math.sqrt(2 * 2.0 * 9.80665 / (1.0581 * 1.0))
    drift_m = 6.0 * (windy["apogee_agl_m"]["mean"] / v_descent + 1.0)
    # the wind blows from the east: the drift is toward the west (negative east)
    np.testing.assert_allclose(calm["mean_landing"]["east_m"] - windy["mean_landing"]["east_m"],
                               drift_m, rtol=0.2)
    assert abs(calm["mean_landing"]["east_m"]) < 10.0
    with h5py.File(out, "r") as f:
        g = f["summary"]
        for name in ("apogee_agl_m_mean", "apogee_agl_m_std", "mean_landing_east_m",
                     "mean_landing_north_m", "landing_distance_m_mean", "cep50_m", "cep90_m"):
            assert g[name].attrs["units"] == "m"
            assert g[name].shape == (2,)
        assert g["vary"]["wind.speed"].attrs["units"] == "m/s"
        np.testing.assert_allclose(g["vary"]["wind.speed"][()], [0.0, 6.0])
        stores = [s.decode() for s in g["store"][()]]
    assert stores == ["wind_points/p0000.h5", "wind_points/p0001.h5"]
    back = sweep.read_summary(out)
    assert back["points"] == result["points"]
    res = srtfs.open_results(back["stores"][1])
    np.testing.assert_allclose(res.events["apogee_agl_m"].mean(), windy["apogee_agl_m"]["mean"])


def test_common_random_numbers_make_points_comparable(tiny, tmp_path):
    # Drogue size acts after apogee only: with the same per-flight draws at every point the
    # apogees agree to rounding.
    cfg = srtfs.load_config(tiny)
    result = sweep.run_sweep(cfg, {"recovery.drogue.cd_area": [0.8, 1.6]}, flights=10, seed=5,
                             out=tmp_path / "crn.h5", workers=1)
    small, big = result["points"]
    np.testing.assert_allclose(big["apogee_agl_m"]["mean"], small["apogee_agl_m"]["mean"],
                               rtol=1e-9)
    np.testing.assert_allclose(big["apogee_agl_m"]["std"], small["apogee_agl_m"]["std"],
                               rtol=1e-9)
    # Wind drift ∝ time under the drogue: h / v + delay, v = sqrt(2 m g / (rho CdA)).
    h = small["apogee_agl_m"]["mean"]
    v_small, v_big = (math.sqrt(2 * 2.0 * 9.80665 / (1.0581 * cda)) for cda in (0.8, 1.6))
    expected = (h / v_big + 1.0) / (h / v_small + 1.0)
    ratio = big["mean_landing"]["east_m"] / small["mean_landing"]["east_m"]
    np.testing.assert_allclose(ratio, expected, rtol=0.05)


# --- the command -----------------------------------------------------------------------------

def test_sweep_command_json_and_kml(tiny, tmp_path, capsys):
    out, kml = tmp_path / "s.h5", tmp_path / "s.kml"
    rc = main(["sweep", str(tiny), "--vary", "launch.azimuth=0,90", "--flights", "10",
               "--workers", "1", "-o", str(out), "--kml", str(kml), "--json"])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert list(data) == ["points"]
    assert len(data["points"]) == 2
    for p in data["points"]:
        assert set(p) == {"vary", "flights", "succeeded", "apogee_agl_m", "mean_landing",
                          "landing_distance_m", "cep_m"}
        assert p["flights"] == 10 and 0 <= p["succeeded"] <= 10
        assert set(p["apogee_agl_m"]) == {"mean", "std"}
        assert set(p["mean_landing"]) == {"east_m", "north_m"}
        assert set(p["cep_m"]) == {"50", "90"}
    assert [p["vary"]["launch.azimuth"] for p in data["points"]] == [0.0, 90.0]
    folders = [e for e in ET.parse(kml).getroot().iter() if e.tag.endswith("Folder")]
    names = [next(c.text for c in f if c.tag.endswith("name")) for f in folders]
    assert sum(n.startswith("p000") for n in names) == 2


def test_sweep_command_units_after_a_space(tiny, tmp_path, capsys):
    rc = main(["sweep", str(tiny), "--vary", "wind.speed=0:1:1", "m/s", "--flights", "10",
               "--workers", "1", "-o", str(tmp_path / "u.h5")])
    assert rc == 0
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("vary", ["wind.sped=1,2", "wind.speed=1:2", "wind.speed=-5,5"])
def test_sweep_command_bad_vary_exits_2(tiny, tmp_path, capsys, vary):
    rc = main(["sweep", str(tiny), "--vary", vary, "-o", str(tmp_path / "x.h5")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "--vary" in err and "Traceback" not in err


def test_a_swept_dispersed_mean_moves_and_a_smaller_sweep_removes_stale_points(tiny, tmp_path, capsys):
    # tiny disperses motor.thrust_scale about an explicit mean 1.0: the sweep's value moves it
    out = tmp_path / "f.h5"
    args = ["sweep", str(tiny), "--flights", "4", "--workers", "1", "-o", str(out), "--json", "--overwrite"]
    assert main([*args, "--vary", "motor.thrust_scale=1,0.6,0.8"]) == 0
    apogee = [p["apogee_agl_m"]["mean"] for p in json.loads(capsys.readouterr().out)["points"]]
    assert apogee[0] > apogee[2] > apogee[1]  # less thrust, lower
    drawn = np.asarray(srtfs.open_results(tmp_path / "f_points" / "p0001.h5").params["motor.thrust_scale"])
    np.testing.assert_allclose(drawn.mean(), 0.6, atol=0.05)  # σ 0.03 about the swept 0.6
    assert main([*args, "--vary", "motor.thrust_scale=1"]) == 0
    assert sorted(q.name for q in (tmp_path / "f_points").iterdir()) == ["p0000.h5"]


def test_sweep_kml_may_not_be_a_point_store(tiny, tmp_path, capsys):
    (tmp_path / "k_points").mkdir()
    rc = main(["sweep", str(tiny), "--vary", "wind.speed=1,2", "--flights", "3", "--workers", "1",
               "-o", str(tmp_path / "k.h5"), "--kml", str(tmp_path / "k_points" / "p0000.h5")])
    assert rc == 2 and "point store" in capsys.readouterr().err
    assert not (tmp_path / "k.h5").exists()


def test_an_interrupted_sweep_resumes_to_the_one_go_sweep(tiny, tmp_path, capsys, monkeypatch):
    import srtfs.runner
    from srtfs.errors import RunError

    args = ["sweep", str(tiny), "--vary", "launch.azimuth=0,90,180", "--flights", "6", "--workers", "1",
            "--json"]
    assert main([*args, "-o", str(tmp_path / "one.h5")]) == 0
    one_go = json.loads(capsys.readouterr().out)
    real_run, calls = srtfs.runner.run, []

    def interrupted_at_the_second(cfg, out, **kw):
        calls.append(out)
        if len(calls) == 2:
            raise RunError(f"interrupted: 0 of 6 flights are saved in {out}")
        return real_run(cfg, out, **kw)

    monkeypatch.setattr(srtfs.runner, "run", interrupted_at_the_second)
    out = tmp_path / "s.h5"
    assert main([*args, "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "sweep stopped at point 2 of 3 (interrupted: 0 of 6 flights" in err
    assert "the same srtfs sweep with --resume keeps the points done and goes on" in err
    monkeypatch.setattr(srtfs.runner, "run", real_run)
    assert main([*args, "-o", str(out)]) == 2  # the points are there: not replaced silently
    err = " ".join(capsys.readouterr().err.split())
    assert "holds the point stores of an earlier sweep (an interrupted one, as s.h5 is missing): " \
           "--resume goes on with them, --overwrite replaces them" in err, err
    assert main([*args, "-o", str(out), "--resume", "--overwrite"]) == 2
    assert "--overwrite and --resume exclude each other" in capsys.readouterr().err
    first = tmp_path / "s_points" / "p0000.h5"
    stamp = first.stat().st_mtime_ns
    assert main([*args, "-o", str(out), "--resume"]) == 0
    assert json.loads(capsys.readouterr().out) == one_go
    assert first.stat().st_mtime_ns == stamp  # kept, not flown again


def test_a_sweep_whose_every_flight_failed_exits_1(tiny, tmp_path, capsys):
    heavy = tmp_path / "heavy.yaml"
    heavy.write_text(tiny.read_text().replace("dry_mass: 2.0 kg", "dry_mass: 100 kg"), encoding="utf-8")
    rc = main(["sweep", str(heavy), "--vary", "launch.azimuth=0,90", "--flights", "2", "--workers", "1",
               "-o", str(tmp_path / "h.h5"), "--json"])
    captured = capsys.readouterr()
    assert rc == 1
    assert [p["succeeded"] for p in json.loads(captured.out)["points"]] == [0, 0]
    assert "warning: point 1 (launch.azimuth=0): every flight failed" in captured.err
    assert "every flight of every point failed" in captured.err



def test_the_sweep_and_optimize_tables_fit_80_columns_and_cut_no_number():
    import io

    from rich.console import Console

    from srtfs.cli.plan import optimize_table, sweep_table

    point = {"vary": {"wind.speed": 12.5, "launch.azimuth": 337.5}, "flights": 9, "succeeded": 9,
             "apogee_agl_m": {"mean": 31234.0, "std": 1234.0},
             "mean_landing": {"east_m": -12345.0, "north_m": -23456.0},
             "landing_distance_m": {"mean": 26506.0}, "cep_m": {"50": 2345.0, "90": 4567.0}}
    zone = {"mean_landing": {"east_m": -12345.0, "north_m": 23456.0},
            "cep_m": {"50": 2345.0, "90": 4567.0, "99": 6789.0}, "clearance_m": -1234.5}
    best = {"objective": "avoid", "best": {"launch.elevation": 84.25, "launch.azimuth": 337.5}, **zone,
            "baseline": {"launch.elevation": 85.0, "launch.azimuth": 0.0, **zone}}
    for table, numbers in ((sweep_table({"points": [point]}), ["12.5", "337.5", "31,234", "2,468",
                                                                "-12,345", "-23,456", "26,506"]),
                           (optimize_table(best), ["84.25", "337.50", "-12,345", "23,456", "6,789",
                                                   "-1,234.5"])):
        out = io.StringIO()
        Console(file=out, width=80, color_system=None).print(table)
        lines = out.getvalue().splitlines()
        assert max(len(line) for line in lines) <= 80, out.getvalue()
        body = out.getvalue()
        assert all(n in body for n in numbers) and "…" not in body, body


def test_run_sweep_in_python_as_the_command(tiny, tmp_path):
    # units in the values, reported in SI; an existing sweep needs overwrite=True; flights and
    # seed are not grid keys; a value that is not a list is named
    cfg = srtfs.load_config(tiny)
    out = tmp_path / "w.h5"
    result = sweep.run_sweep(cfg, {"wind.speed": ["2 m/s", "4 kt"]}, flights=3, out=out, workers=1)
    np.testing.assert_allclose([p["vary"]["wind.speed"] for p in result["points"]], [2.0, 4 * KNOT_MPS])
    with pytest.raises(InputError, match="exists"):
        sweep.run_sweep(cfg, {"wind.speed": [2.0]}, flights=3, out=out, workers=1)
    assert sweep.run_sweep(cfg, {"wind.speed": [2.0]}, flights=3, out=out, workers=1, overwrite=True)
    with pytest.raises(InputError, match="every point flies the same flights and seed"):
        sweep.run_sweep(cfg, {"simulation.seed": [1, 2]}, out=tmp_path / "s.h5")
    with pytest.raises(InputError, match="expected a list of values, got 3.0"):
        sweep.run_sweep(cfg, {"wind.speed": 3.0}, out=tmp_path / "s.h5")


def test_a_dispersion_clipped_at_a_point_is_a_note(tiny, tmp_path, capsys):
    # tiny's wind.speed (6 m/s) has no dispersion: give it uniform [4, 8] m/s, then sweep it to
    # 0 m/s, where the moved bounds [-2, 2] are clipped to [0, 2]
    import yaml

    data = yaml.safe_load(tiny.read_text())
    data["uncertainty"]["dispersions"]["wind.speed"] = {"distribution": "uniform", "low": "4 m/s", "high": "8 m/s"}
    path = tmp_path / "windy.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["sweep", str(path), "--vary", "wind.speed=0,6", "--flights", "2", "--workers", "1",
                 "-o", str(tmp_path / "w.h5")]) == 0
    err = capsys.readouterr().err
    assert ("note: point 1 (wind.speed=0): uncertainty.dispersions.wind.speed: its bounds moved with it "
            "to [-2, 2] and were clipped to the valid [0, 2] (m/s)") in err
    assert "point 2 (" not in err.replace("point 2/2", "")
    # a key whose range excludes 0 (a drag area > 0): clipped just inside it, not to 0 and refused
    from srtfs.config import with_values

    data["recovery"][0]["cd_area"] = "4 m^2"
    data["uncertainty"]["dispersions"]["recovery.drogue.cd_area"] = {"distribution": "uniform", "low": "3 m^2",
                                                                      "high": "5 m^2"}
    path.write_text(yaml.safe_dump(data))
    moved = with_values(srtfs.load_config(path), {"recovery.drogue.cd_area": 0.5})
    spec = moved.uncertainty.dispersions["recovery.drogue.cd_area"]
    assert 0.0 < spec.low < 1e-300 and spec.high == 1.5
    assert any("were clipped to the valid (0, 1.5] (m^2)" in n for n in moved.notes), moved.notes


def test_a_swept_constant_cd_flies_instead_of_the_cd_tables(tiny, tmp_path, capsys):
    # SPEC's `--vary rocket.aerodynamics.cd=...` on a config whose drag is a cd_power_off table:
    # each point flies its constant, as a config giving only that cd does; the note comes once
    import yaml

    from srtfs.config import with_values

    data = yaml.safe_load(tiny.read_text())
    aero = data["rocket"]["aerodynamics"]
    del aero["cd"]
    aero["cd_power_off"] = {"mach": [0.0, 2.0], "value": [0.9, 0.9]}
    tables = tmp_path / "tables.yaml"
    tables.write_text(yaml.safe_dump(data))
    args = ["--flights", "4", "--workers", "1", "--json"]
    assert main(["sweep", str(tables), "--vary", "rocket.aerodynamics.cd=0.35,0.5", *args,
                 "-o", str(tmp_path / "t.h5")]) == 0
    out, err = capsys.readouterr()
    swept = [p["apogee_agl_m"]["mean"] for p in json.loads(out)["points"]]
    note = "rocket.aerodynamics.cd: the constant cd flies instead of the cd_power_off table"
    assert err.count(note) == 1 and "note: point" not in err, err
    for cd, apogee in zip((0.35, 0.5), swept, strict=True):
        aero.pop("cd_power_off", None)
        aero["cd"] = cd
        constant = tmp_path / f"cd{cd}.yaml"
        constant.write_text(yaml.safe_dump(data))
        assert main(["sweep", str(constant), "--vary", f"rocket.aerodynamics.cd={cd}", *args,
                     "-o", str(tmp_path / f"c{cd}.h5")]) == 0
        alone = json.loads(capsys.readouterr().out)["points"][0]["apogee_agl_m"]["mean"]
        assert apogee == alone  # to the bit: the same flights
    assert swept[0] > swept[1]
    moved = with_values(srtfs.load_config(tables), {"rocket.aerodynamics.cd": 0.35})
    assert moved.rocket.aerodynamics.cd_power_off is None and moved.rocket.aerodynamics.cd == 0.35
    assert any(note in n for n in moved.notes), moved.notes
    aero["cd_power_off"] = {"mach": [0.0, 2.0], "value": [0.9, 0.9]}
    both = tmp_path / "both.yaml"
    both.write_text(yaml.safe_dump(data))  # a file giving both stays an error
    assert main(["check", str(both)]) == 2
    assert "not both" in capsys.readouterr().err


def test_a_sobol_sweep_says_how_many_flights_a_point_flies(tiny, tmp_path, capsys):
    import yaml

    data = yaml.safe_load(tiny.read_text())
    data["uncertainty"]["design"] = "sobol"
    path = tmp_path / "sobol.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["sweep", str(path), "--vary", "wind.speed=2,4", "--flights", "11", "--workers", "1",
                 "-o", str(tmp_path / "s.h5"), "--json"]) == 0
    captured = capsys.readouterr()
    flown = json.loads(captured.out)["points"][0]["flights"]
    assert "flies N·(D+2) = " in captured.err and f"= {flown} flights (asked 11)" in captured.err, captured.err


def test_a_multi_stage_sweep_reports_every_body(tmp_path, capsys):
    # the booster's chute swept: the booster's landings move, the sustainer's do not
    from stagekit import certain_two_stage

    path = certain_two_stage(tmp_path)
    out = tmp_path / "b.h5"
    assert main(["sweep", str(path), "--vary", "recovery.booster_chute.cd_area=0.8,1.6", "--flights", "3",
                 "--workers", "1", "-o", str(out), "--json"]) == 0
    points = json.loads(capsys.readouterr().out)["points"]
    top = [p["mean_landing"]["east_m"] for p in points]
    booster = [p["bodies"]["booster"]["mean_landing"]["east_m"] for p in points]
    assert top[0] == top[1] and abs(booster[1] - booster[0]) > 10.0
    store = srtfs.open_results(out.with_name("b_points") / "p0001.h5").body("booster")
    ok = np.asarray(store.status) == 0
    np.testing.assert_allclose(booster[1], np.mean(np.asarray(store.events["landing_east_m"])[ok]), rtol=1e-12)
    np.testing.assert_allclose(points[1]["bodies"]["booster"]["apogee_agl_m"]["mean"],
                               np.mean(np.asarray(store.events["apogee_agl_m"])[ok]), rtol=1e-12)
    # --body booster: the table is the booster's (its landings move with its chute); the sweep's
    # points are kept, so the second command flies nothing again
    assert main(["sweep", str(path), "--vary", "recovery.booster_chute.cd_area=0.8,1.6", "--flights", "3",
                 "--workers", "1", "-o", str(out), "--resume", "--body", "booster"]) == 0
    table = capsys.readouterr().out
    assert "the booster's east, north" in table
    assert f"{booster[0]:,.0f}" in table and f"{booster[1]:,.0f}" in table
    assert main(["sweep", str(path), "--vary", "wind.speed=1,2", "-o", str(tmp_path / "c.h5"),
                 "--body", "payload"]) == 2
    assert "--body: the config has no body named 'payload'" in capsys.readouterr().err


def test_a_reader_given_the_sweep_file_points_to_its_point_stores(tmp_path, capsys):
    import h5py

    path = tmp_path / "wind.h5"
    with h5py.File(path, "w") as f:  # the sweep file's root attribute, as write_summary sets it
        f.attrs["format"] = sweep.FORMAT
    assert main(["stats", str(path)]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "wind.h5: a sweep's summary, not a results store: each point's store is in wind_points/" in err, err


def test_a_key_that_moves_no_point_is_found():
    # points differing in fins.thickness alone summarise alike: it moved nothing; wind.speed did
    base = {"flights": 4, "succeeded": 4}
    points = [{"vary": {"t": t, "w": w}, **base, "apogee": 100.0 + w} for t in (1.0, 2.0) for w in (2.0, 4.0)]
    assert sweep.unmoved_keys({"points": points}) == ["t"]
    points[0]["apogee"] += 1e-9  # any change at all: moved
    assert sweep.unmoved_keys({"points": points}) == []
    single = [{"vary": {"t": 1.0}, **base, "apogee": 1.0}]  # one value: nothing to say
    assert sweep.unmoved_keys({"points": single}) == []


def test_a_value_given_twice_is_flown_once(tiny, tmp_path, capsys):
    out = tmp_path / "twice.h5"
    assert main(["sweep", str(tiny), "--vary", "wind.speed=1,1,2", "--flights", "2", "--workers", "1",
                 "-o", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    assert [p["vary"]["wind.speed"] for p in json.loads(captured.out)["points"]] == [1.0, 2.0]
    assert "note: --vary wind.speed: a value given more than once is flown once" in captured.err


def test_a_number_that_rounds_to_zero_from_below_reads_0_in_the_tables():
    from srtfs.cli.plan import _fmt

    assert (_fmt(-0.3), _fmt(-0.6), _fmt(-1234.4), _fmt(-0.04, 1), _fmt(None)) == ("0", "-1", "-1,234", "0.0", "—")
