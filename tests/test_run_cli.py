"""`srtfs run`: default output name, --flights/--seed, progress lines, summary, --quiet, errors."""

from __future__ import annotations

import contextlib
import io
import pathlib
import re

import numpy as np
import pytest

import srtfs
from srtfs.cli import main

SMALL = pathlib.Path(__file__).parent / "data" / "small.yaml"
NUMBER = r"(-?[\d,]+(?:\.\d+)?)"


def number(text: str) -> float:
    return float(text.replace(",", ""))


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """`srtfs run small.yaml --flights 6 --seed 3` in an empty working directory."""
    folder = tmp_path_factory.mktemp("cli")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(folder)
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = main(["run", str(SMALL), "--flights", "6", "--seed", "3", "--workers", "1"])
    return folder, rc, out.getvalue(), err.getvalue()


def test_default_output_name_and_options(default_run):
    folder, rc, _, err = default_run
    assert rc == 0, err
    assert sorted(p.name for p in folder.iterdir()) == ["small.h5"]  # name: small
    res = srtfs.open_results(folder / "small.h5")
    assert int(res.attrs["flights"]) == 6 and int(res.attrs["seed"]) == 3
    assert res.status.shape == (6,) and np.all(res.status == 0)


def test_plain_progress_lines_off_a_terminal(default_run):
    _, _, _, err = default_run
    lines = [line for line in err.splitlines() if re.match(r"\d+/6 flights, ", line)]
    assert lines and lines[-1].startswith("6/6 flights") and "flights/s" in lines[-1]


def test_summary_line(default_run):
    folder, _, out, _ = default_run
    res = srtfs.open_results(folder / "small.h5")
    apogee = res.events["apogee_agl_m"]
    m = re.search(rf"apogee {NUMBER} m ± {NUMBER} m \(2σ\)", out)
    assert m, out
    np.testing.assert_allclose(number(m.group(1)), apogee.mean(), atol=0.5)
    np.testing.assert_allclose(number(m.group(2)), 2 * apogee.std(ddof=1), atol=0.5)
    # CEP50 by its SPEC §4 definition: median radial distance about the mean landing point
    east, north = res.events["landing_east_m"], res.events["landing_north_m"]
    radius = np.hypot(east - east.mean(), north - north.mean())
    m = re.search(rf"CEP50 {NUMBER} m", out)
    assert m, out
    np.testing.assert_allclose(number(m.group(1)), np.percentile(radius, 50), atol=0.5)
    assert "failures: 0 of 6" in out


def test_json_summary_is_the_store_s_numbers(tmp_path):
    # --json (with --quiet, as a CI job runs it): one object on stdout, the numbers stats/cep give
    import json

    out, err = io.StringIO(), io.StringIO()
    path = tmp_path / "j.h5"
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["run", str(SMALL), "--flights", "6", "--seed", "3", "--workers", "1", "-o", str(path),
                   "-q", "--json"])
    assert rc == 0, err.getvalue()
    report = json.loads(out.getvalue())
    res = srtfs.open_results(path)
    apogee = res.events["apogee_agl_m"]
    assert (report["output"], report["flights"], report["flown"]) == (str(path), 6, 6)
    assert (report["succeeded"], report["failed"], report["failures"]) == (6, 0, {})
    np.testing.assert_allclose(report["apogee_agl_m"]["mean"], apogee.mean(), rtol=1e-12)
    np.testing.assert_allclose(report["apogee_agl_m"]["std"], apogee.std(ddof=1), rtol=1e-12)
    east, north = res.events["landing_east_m"], res.events["landing_north_m"]
    np.testing.assert_allclose([report["mean_landing"]["east_m"], report["mean_landing"]["north_m"]],
                               [east.mean(), north.mean()], rtol=1e-12)
    radius = np.hypot(east - east.mean(), north - north.mean())
    np.testing.assert_allclose(report["cep_m"]["50"], np.percentile(radius, 50), rtol=1e-9)
    assert report["elapsed_s"] > 0 and "convergence" not in report


def test_existing_output_then_overwrite_quietly(tmp_path, capsys, monkeypatch):
    from srtfs.core import engine

    out = tmp_path / "x.h5"
    out.write_bytes(b"not a store")
    with monkeypatch.context() as mp:  # a cold cache: the refusal comes before the compile notice
        mp.setattr(engine, "needs_compiling", lambda: True)
        assert main(["run", str(SMALL), "-o", str(out), "--flights", "3"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "exists" in err and "--overwrite" in err, err
    assert out.read_bytes() == b"not a store"
    assert main(["run", str(SMALL), "--output", str(out), "--flights", "3", "--overwrite", "--quiet",
                 "--workers", "1"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""
    assert np.all(srtfs.open_results(out).status == 0)


def test_an_output_never_replaces_a_file_the_config_reads(tmp_path, capsys):
    import shutil

    shutil.copytree(pathlib.Path(__file__).resolve().parents[1] / "configs", tmp_path / "c")
    motor = tmp_path / "c" / "motors" / "N2500_example.eng"
    before = motor.read_bytes()
    assert main(["run", str(tmp_path / "c" / "example.yaml"), "-o", str(motor), "--overwrite",
                 "--flights", "2", "-q"]) == 2
    assert "is an input" in capsys.readouterr().err
    assert motor.read_bytes() == before


def test_bad_config_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(SMALL.read_text().replace("  dry_mass: 0.9 kg", "  dry_mass: 3 m"))
    assert main(["run", str(bad), "-o", str(tmp_path / "bad.h5")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "rocket.dry_mass" in err and str(bad) in err
    assert not (tmp_path / "bad.h5").exists()
    assert main(["run", str(tmp_path / "missing.yaml")]) == 2


def test_undispersible_key_exit_2(tmp_path, capsys):
    bad = tmp_path / "geo.yaml"
    text = SMALL.read_text().replace(
        "  dispersions:\n", "  dispersions:\n    rocket.length: {distribution: normal, sigma: 1 cm}\n")
    bad.write_text(text)
    assert main(["run", str(bad), "-o", str(tmp_path / "geo.h5")]) == 2
    err = capsys.readouterr().err
    assert "rocket.length" in err and "sweep" in err
    assert not (tmp_path / "geo.h5").exists()


def test_the_summary_of_a_run_where_every_flight_failed_shows_no_nan_apogee():
    from srtfs.render.tables import run_summary_line

    stats = {"flights": 3, "failed": 3, "events": {"apogee_agl_m": {"mean": float("nan"), "std": float("nan")}}}
    text = run_summary_line("x.h5", stats, None, 1.0)
    assert "nan" not in text and "failures: 3 of 3" in text
    stats["flights"] = 1000  # a resume that flew the last 400: its speed is of those
    assert "1000 flights (400 flown now) in 2.0 s (200 flights/s)" in run_summary_line("x.h5", stats, None, 2.0, 400)
    one = {"flights": 1, "failed": 0, "events": {"apogee_agl_m": {"mean": 3031.5, "std": float("nan")}}}
    text = run_summary_line("x.h5", one, None, 1.0)  # one flight has no σ (ddof 1)
    assert "nan" not in text and "apogee 3,032 m  =  9,946 ft AGL (one successful flight: no spread)" in text


def test_a_run_whose_flights_all_blew_up_points_at_the_step(tmp_path):
    # every flight non-finite (status 1): the hint is the step, not the rocket's margins
    import h5py

    from srtfs.cli.run import _all_failed
    from srtfs.errors import RunError
    from test_results_cli import _store

    path = _store(tmp_path / "nan.h5", chunks=1, size=10, failed=(10,))
    with h5py.File(path, "r+") as f:  # the synthetic failures as status 1
        f["events/status"][:] = 1
    with pytest.raises(RunError, match=r"every flight failed \(10 non-finite state.*\); a smaller "
                                       r"simulation.dt, or simulation.integrator: rkf45-adaptive"):
        _all_failed(path)


def test_a_run_whose_upper_stage_never_lights_names_its_inhibits(tmp_path):
    # an ignition that waits for 30 km of altitude, far above where two_stage.yaml's stack
    # coasts when the sustainer is due: no flight lights it, and the hint names the inhibits,
    # not margins or thrust
    import yaml

    from srtfs.cli.run import _all_failed
    from srtfs.errors import RunError
    from stagekit import certain_two_stage

    path = certain_two_stage(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["stages"][1]["ignition"]["min_altitude"] = "30000 m"
    # ... and an igniter that always fails: never fired, it cannot fail (docs/stages.md: the
    # failure is drawn "although the inhibits allow it"), so the inhibit is the reason
    data["stages"][1]["ignition"]["failure_probability"] = 1.0
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "high.h5"
    assert main(["run", str(path), "-o", str(out), "--flights", "2", "-q", "--workers", "1"]) == 1
    with pytest.raises(RunError, match=r"every flight failed \(2 upper stage not ignited: altitude below "
                                       r"ignition.min_altitude\); the upper stage's ignition inhibits "
                                       r"\(stages.\*.ignition max_tilt, min_speed, min_altitude\) held it back"):
        _all_failed(out)


def test_a_run_that_separates_on_the_rail_names_the_separation_time(tmp_path, capsys):
    # two_stage.yaml with its booster dropped at 0.05 s, long before the stack leaves the rail
    # (~0.4 s): no flight leaves it, and the hint names the separation, not `srtfs check`
    import yaml

    from stagekit import certain_two_stage

    path = certain_two_stage(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["stages"][0]["separation"] = {"trigger": "time", "time": "0.05 s"}
    path.write_text(yaml.safe_dump(data))
    capsys.readouterr()
    assert main(["run", str(path), "-o", str(tmp_path / "r.h5"), "--flights", "2", "-q", "--workers", "1"]) == 1
    err = " ".join(capsys.readouterr().err.split())
    assert "every flight failed (2 never left the rail); stages.booster.separation at 0.05 s comes before " \
           "the stack leaves the rail (at 0.395 s): the sustainer separates on the rail" in err, err
    assert "srtfs check" not in err.split("every flight failed")[1], err


def test_an_upper_motor_that_never_lit_is_not_said_to_burn(tmp_path, capsys):
    # a separation at 1 s, inside the booster's burn, and an ignition that always fails: the
    # sustainer has no burnout (it never lit) and lands as a failure: no "still burning"
    import yaml

    from stagekit import certain_two_stage

    path = certain_two_stage(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["stages"][0]["separation"] = {"trigger": "time", "time": "1 s"}
    data["stages"][1]["ignition"]["failure_probability"] = 1.0
    path.write_text(yaml.safe_dump(data))
    capsys.readouterr()
    assert main(["run", str(path), "-o", str(tmp_path / "f.h5"), "--flights", "2", "-q", "--workers", "1"]) == 1
    err = " ".join(capsys.readouterr().err.split())
    assert "every flight failed (2 upper stage not ignited" in err, err  # (its altitude inhibit, at 1 s)
    assert "still burning" not in err and "motor burned" not in err, err


def test_an_upper_motor_lit_after_its_apogee_is_warned_of(tmp_path, capsys):
    # a sustainer lit 60 s after separation with no inhibits: it coasts over its apogee first
    # and fires on the way down; the ignition is allowed, so the flights are "ok", but say so
    import yaml

    from srtfs.analysis.stats import lit_after_apogee
    from stagekit import certain_two_stage

    path = certain_two_stage(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["stages"][1]["ignition"] = {"delay": "60 s"}
    path.write_text(yaml.safe_dump(data))
    capsys.readouterr()
    out = tmp_path / "late.h5"
    assert main(["run", str(path), "-o", str(out), "--flights", "2", "-q", "--workers", "1"]) == 0
    err = " ".join(capsys.readouterr().err.split())
    assert re.search(r"warning: in 2 of 2 flights the sustainer's motor lit after its apogee \(from \d+\.\d\d s; "
                     r"apogee at \d+\.\d\d s\): it fires on the way down", err), err
    res = srtfs.open_results(out)
    hit = lit_after_apogee(res)
    assert set(hit) == {"sustainer"}  # (the booster has no ignition of its own)
    ev = res.events
    assert hit["sustainer"]["earliest_s"] == float(np.min(ev["ignition_time_s"]))
    assert hit["sustainer"]["earliest_s"] > float(np.max(ev["apogee_time_s"]))
    capsys.readouterr()
    (tmp_path / "ok").mkdir()
    assert main(["run", str(certain_two_stage(tmp_path / "ok")), "-o", str(tmp_path / "ok.h5"), "--flights", "2",
                 "-q", "--workers", "1"]) == 0
    assert "after its apogee" not in capsys.readouterr().err


def test_flights_max_time_ended_before_apogee_get_the_max_time_hint(tmp_path, capsys):
    # tiny.yaml reaches apogee after ~6.8 s (its stats); a max_time of 3 s ends every flight
    # climbing: status 3, "never reached apogee", and the hint had sent to `srtfs check`
    text = (pathlib.Path(__file__).parent / "data" / "tiny.yaml").read_text(encoding="utf-8")
    (tmp_path / "short.yaml").write_text(text.replace("max_time: 200 s", "max_time: 3 s"), encoding="utf-8")
    assert main(["run", str(tmp_path / "short.yaml"), "-o", str(tmp_path / "s.h5"), "--flights", "2", "-q",
                 "--workers", "1"]) == 1
    err = " ".join(capsys.readouterr().err.split())
    assert "never reached apogee); they were still climbing when simulation.max_time ended them" in err, err


def test_a_canopy_opened_under_thrust_is_warned_of(tmp_path, capsys):
    # tiny.yaml's motor burns 1.1 s; a drogue timed at 0.5 s opens while it burns: the flights are
    # "ok", but under the canopy the thrust is pushed along the path (docs/physics.md), so say so
    text = (pathlib.Path(__file__).parent / "data" / "tiny.yaml").read_text(encoding="utf-8")
    early = text.replace("deploy: apogee, delay: 1 s", "deploy: time, time: 0.5 s")
    assert early != text
    (tmp_path / "early.yaml").write_text(early, encoding="utf-8")
    out = tmp_path / "early.h5"
    assert main(["run", str(tmp_path / "early.yaml"), "-o", str(out), "--flights", "4", "-q",
                 "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert re.search(r"warning: in 4 of 4 flights the drogue opened while its motor burned "
                     r"\(from 0\.50 s; burnout at 1\.1\d s\)", err), err
    from srtfs.analysis.stats import opened_under_thrust

    hit = opened_under_thrust(srtfs.open_results(out))
    assert hit["rocket"]["flights"] == 4 and hit["rocket"]["earliest_s"] == 0.5
    (tmp_path / "late.yaml").write_text(text, encoding="utf-8")  # at apogee + 1 s: nothing to say
    assert main(["run", str(tmp_path / "late.yaml"), "-o", str(tmp_path / "late.h5"), "--flights", "2",
                 "-q", "--workers", "1"]) == 0
    assert "opened while" not in capsys.readouterr().err


def test_a_motor_still_burning_at_landing_is_warned_of(tmp_path, capsys):
    # launched at 30 deg on a 20 s sustainer burn weaker than the rocket's weight, tiny.yaml lands
    # long before burnout: no burnout is recorded, and its drogue (apogee + 1 s) opened under thrust
    text = (pathlib.Path(__file__).parent / "data" / "tiny.yaml").read_text(encoding="utf-8")
    long = text.replace("elevation: 85 deg", "elevation: 30 deg").replace(
        "[1.0, 150], [1.1, 0]", "[1.0, 150], [1.1, 15], [20, 15], [20.1, 0]")
    assert long.count("20.1") == 1 and "30 deg" in long
    (tmp_path / "long.yaml").write_text(long, encoding="utf-8")
    out = tmp_path / "long.h5"
    assert main(["run", str(tmp_path / "long.yaml"), "-o", str(out), "--flights", "3", "-q",
                 "--workers", "1"]) == 0
    err = " ".join(capsys.readouterr().err.split())
    assert re.search(r"in 3 of 3 flights the drogue opened while its motor burned \(from \d+\.\d\d s; "
                     r"still burning when it landed\)", err), err
    assert re.search(r"in 3 of 3 flights the rocket reached the ground with its motor still burning", err), err
    from srtfs.analysis.stats import landed_under_thrust, opened_under_thrust

    res = srtfs.open_results(out)
    landed = landed_under_thrust(res)["rocket"]
    assert landed["flights"] == 3 and 1.1 < landed["latest_s"] < 20.0  # after the boost, before burnout
    assert np.isnan(opened_under_thrust(res)["rocket"]["burnout_s"])


def test_an_unstable_rocket_is_warned_of_before_it_flies(tmp_path, capsys):
    # a CP at 0.5 m, ahead of tiny.yaml's CG (0.733 m at liftoff, 0.7 m at burnout; d = 0.08 m):
    # every flight tumbles; `srtfs run` says so as `srtfs check` does, with --quiet too
    text = (pathlib.Path(__file__).parent / "data" / "tiny.yaml").read_text(encoding="utf-8")
    (tmp_path / "u.yaml").write_text(text.replace("value: [0.95, 0.95]", "value: [0.5, 0.5]"), encoding="utf-8")
    assert main(["run", str(tmp_path / "u.yaml"), "-o", str(tmp_path / "u.h5"), "--flights", "2", "-q",
                 "--workers", "1"]) in (0, 1)
    err = " ".join(capsys.readouterr().err.split())
    liftoff, burnout = (0.5 - (2.0 * 0.7 + 0.25 * 1.0) / 2.25) / 0.08, (0.5 - 0.7) / 0.08
    assert f"warning: static margin at liftoff is {liftoff:.2f} cal: unstable" in err, err
    assert f"warning: static margin at burnout is {burnout:.2f} cal: unstable" in err, err
    (tmp_path / "s.yaml").write_text(text, encoding="utf-8")
    capsys.readouterr()
    assert main(["run", str(tmp_path / "s.yaml"), "-o", str(tmp_path / "t.h5"), "--flights", "1", "-q",
                 "--workers", "1"]) == 0
    assert "static margin" not in capsys.readouterr().err


def test_the_sobol_rounding_note_shows_with_quiet(tmp_path, capsys):
    # --quiet silences progress and the summary, not notes (docs/cli.md)
    text = (pathlib.Path(__file__).parent / "data" / "tiny.yaml").read_text(encoding="utf-8")
    (tmp_path / "s.yaml").write_text(text.replace("uncertainty:\n", "uncertainty:\n  design: sobol\n"),
                                     encoding="utf-8")
    assert main(["run", str(tmp_path / "s.yaml"), "-o", str(tmp_path / "s.h5"), "--flights", "7", "-q",
                 "--workers", "1"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and "note: a Sobol design over 3 inputs" in captured.err, captured.err
    assert "= 10 flights (asked 7)" in captured.err


def test_the_summary_names_the_side_of_the_pad_the_mean_landing_is_on():
    # it read "landing: mean -979 m east, -120 m north" for a landing west and south of the pad
    from srtfs.render.tables import run_summary_line

    stats = {"flights": 50, "failed": 0, "events": {"apogee_agl_m": {"mean": 3000.0, "std": 20.0}}}
    zone = {"flights": 50, "cep_m": {"50": 210.0, "90": 480.0},
            "mean_landing": {"east_m": -979.4, "north_m": -120.2}}
    text = run_summary_line("x.h5", stats, zone, 1.0)
    assert "landing: mean 979 m west, 120 m south of the pad; CEP50 210 m, CEP90 480 m" in text
    assert "-979" not in text
    from srtfs.render.tables import cep_table

    zone.update(ellipses=[], distance_from_pad_m={})
    head = cep_table(zone).renderables[0].plain
    assert head.startswith("50 landings; mean landing point 979 m west, 120 m south of the pad (")


def test_the_summary_of_one_slow_flight_reads_as_english():
    # it read "1 flights in 26.3 s (0 flights/s)"
    from srtfs.render.tables import run_summary_line

    one = {"flights": 1, "failed": 0, "events": {"apogee_agl_m": {"mean": 3031.5, "std": float("nan")}}}
    assert run_summary_line("x.h5", one, None, 26.3).startswith("1 flight in 26.3 s (0.038 flights/s) -> x.h5")
    many = dict(one, flights=500)
    assert run_summary_line("x.h5", many, None, 2.0).startswith("500 flights in 2.0 s (250 flights/s)")
    assert "(5 flights/s)" in run_summary_line("x.h5", dict(one, flights=10), None, 2.0)


def test_a_multi_stage_run_says_whose_figures_its_summary_gives(tmp_path, capsys):
    # the summary gave the top stage's apogee and landing without naming it (stats and cep do)
    import json

    from stagekit import certain_two_stage

    path = certain_two_stage(tmp_path)
    assert main(["run", str(path), "-o", str(tmp_path / "a.h5"), "--flights", "3", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert ("(apogee, landing and failures of the top stage, sustainer; `srtfs stats --body NAME` for "
            "the others: booster)") in out, out
    assert main(["run", str(path), "-o", str(tmp_path / "b.h5"), "--flights", "3", "--workers", "1",
                 "--json", "-q"]) == 0
    assert json.loads(capsys.readouterr().out)["body"] == "sustainer"
    tiny = pathlib.Path(__file__).parent / "data" / "tiny.yaml"
    assert main(["run", str(tiny), "-o", str(tmp_path / "c.h5"), "--flights", "3", "--workers", "1",
                 "--json", "-q"]) == 0
    assert "body" not in json.loads(capsys.readouterr().out)  # one body: nothing to say
