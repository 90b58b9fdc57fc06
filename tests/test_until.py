"""`srtfs run --until`: stops at the promised width and not much later, records /convergence,
resumes when interrupted; bad criteria end with exit 2 naming them."""

from __future__ import annotations

import contextlib
import io
import json
import pathlib

import numpy as np
import pytest
import yaml

import srtfs
from srtfs.analysis.convergence import Until, parse
from srtfs.cli import main
from srtfs.config import load_config_text
from srtfs.errors import InputError, RunError
from srtfs.runner import run

TINY = pathlib.Path(__file__).parent / "data" / "tiny.yaml"
CHUNK = 200
UNTIL = ["apogee_agl_m.mean:0.6%", "cep90:8%"]


def tiny(**simulation):
    data = yaml.safe_load(TINY.read_text())
    data["simulation"].update(simulation)
    return load_config_text(yaml.safe_dump(data), base_dir=TINY.parent, source_name=str(TINY))


def cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(args))
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def converged(tmp_path_factory):
    path = tmp_path_factory.mktemp("until") / "u.h5"
    run(tiny(chunk_size=CHUNK), path, flights=4000, workers=1, until=Until(UNTIL))
    return srtfs.open_results(path)


def test_stops_at_the_promised_width_and_not_much_later(converged):
    conv = converged.convergence
    assert conv["converged"] and conv["flights"] == converged.flights < 4000
    rows = conv["statistics"]
    assert all(r["met"] and r["half_width"] <= r["tolerance"] for r in rows)
    flights, widths = conv["rounds"]["flights"], np.asarray(conv["rounds"]["half_width"])
    assert flights[-1] == converged.flights and np.all(np.diff(flights) == CHUNK)
    # one chunk earlier, some criterion was still too wide: at most one chunk of overshoot
    earlier = Until(UNTIL).check({k: v[:-CHUNK] for k, v in converged.events.items()},
                                 converged.status[:-CHUNK])
    assert not earlier["met"]
    np.testing.assert_allclose(widths[-2], [r["half_width"] for r in earlier["statistics"]])


def test_store_is_a_plain_store_of_the_flights_flown(converged):
    assert converged.complete and converged.status.size == converged.flights
    assert np.all(converged.status >= 0)
    assert converged.params["rocket.dry_mass"].size == converged.flights
    mean = converged.events["apogee_agl_m"].mean()
    row = converged.convergence["statistics"][0]
    np.testing.assert_allclose(row["value"], mean, rtol=1e-12)
    assert row["lower"] < mean < row["upper"]


def test_cap_reached(tmp_path):
    path = run(tiny(chunk_size=100), tmp_path / "cap.h5", flights=300, workers=1,
               until=Until(["apogee_agl_m.mean:0.01%"]))
    res = srtfs.open_results(path)
    assert res.flights == 300 and not res.convergence["converged"]
    assert "cap" in res.convergence["reason"]


def test_interrupted_until_run_resumes(tmp_path, converged):
    path = tmp_path / "i.h5"

    def stop(progress):
        if progress.convergence is not None:
            raise KeyboardInterrupt

    with pytest.raises(RunError, match=r"srtfs.run\(None, .*i.h5., resume=True\) flies the rest"):
        run(tiny(chunk_size=CHUNK), path, flights=4000, workers=1, until=Until(UNTIL), on_progress=stop)
    rc, _, err = cli("run", "-o", str(path), "--resume", "--workers", "1", "--quiet")
    assert rc == 0, err
    res = srtfs.open_results(path)
    assert res.flights == converged.flights and res.convergence["converged"]
    np.testing.assert_array_equal(res.events["apogee_agl_m"], converged.events["apogee_agl_m"])


def test_cli_until_shows_widths_and_reason(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    data = yaml.safe_load(TINY.read_text())
    data["simulation"]["chunk_size"] = 300
    cfg.write_text(yaml.safe_dump(data))
    rc, out, err = cli("run", str(cfg), "-o", str(tmp_path / "c.h5"), "--flights", "900",
                       "--workers", "1", "--until", "apogee_agl_m.mean:2 m")
    assert rc == 0, err
    assert "apogee_agl_m.mean ±" in err and "converged" in out
    # the same run with --json: its convergence as the store records it, the criteria as a list
    import json

    rc, out, err = cli("run", str(cfg), "-o", str(tmp_path / "c.h5"), "--flights", "900", "--overwrite",
                       "--workers", "1", "--until", "apogee_agl_m.mean:2 m", "--json", "-q")
    conv = json.loads(out)["convergence"]
    assert rc == 0 and conv["until"] == ["apogee_agl_m.mean:2 m"] and conv["converged"] is True, err
    assert conv["flights"] == json.loads(out)["flights"] and conv["statistics"][0]["met"] is True


@pytest.mark.parametrize("spec, word", [
    ("apogee_agl_m.mean:%", "no number"),
    ("apogee_agl_m.mean", "STAT:TOL"),
    ("apogee.mean:1%", "'apogee' is not an event"),
    ("apogee_agl_m.median:1%", "median"),
    ("apogee_agl_m.mean:2 kg", "kg"),
    ("cep120:5%", "CEP level"),
])
def test_bad_criteria_exit_2_naming_them(tmp_path, spec, word):
    with pytest.raises(InputError, match=word):
        parse(spec)
    rc, _, err = cli("run", str(TINY), "-o", str(tmp_path / "x.h5"), "--until", spec)
    assert rc == 2 and spec in err and not (tmp_path / "x.h5").exists()


def test_tolerances_parse_with_units():
    assert parse("apogee_agl_m.p99:10 ft").tolerance == pytest.approx(3.048)
    assert parse("cep90:5%").relative and parse("cep90:5%").tolerance == pytest.approx(0.05)
    assert parse("max_mach.std:0.01").tolerance == 0.01
    assert json.loads(json.dumps(Until(UNTIL).specs)) == UNTIL


def test_one_criterion_may_be_given_as_a_string():
    from srtfs.analysis.convergence import Until

    assert Until("apogee_agl_m.mean:1%").specs == Until(["apogee_agl_m.mean:1%"]).specs == ["apogee_agl_m.mean:1%"]
