"""`srtfs sensitivity`, `stats --ci`, `cep --ci` and the Sobol design on small real stores."""

from __future__ import annotations

import contextlib
import io
import json
import pathlib
import re
import time

import numpy as np
import pytest
import yaml

import srtfs
from srtfs.analysis.sensitivity import DEFAULT_TARGETS, sensitivity
from srtfs.cli import main
from srtfs.config import load_config_text
from srtfs.core.records import EVENT_NAMES, ChunkResult, HistoryAccumulator
from srtfs.errors import ConfigError
from srtfs.runner import run
from srtfs.store import StoreWriter

TINY = pathlib.Path(__file__).parent / "data" / "tiny.yaml"


def tiny(design="random", **changes):
    data = yaml.safe_load(TINY.read_text())
    data["uncertainty"]["design"] = design
    data["wind"]["turbulence_intensity"] = 0.1
    for key, value in changes.items():
        data[key] = value
    return load_config_text(yaml.safe_dump(data), base_dir=TINY.parent, source_name=str(TINY))


def cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in args])
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sens")
    sobol = run(tiny("sobol"), folder / "sobol.h5", flights=700, workers=1)
    random = run(tiny(), folder / "random.h5", flights=400, workers=1)
    return srtfs.open_results(sobol), srtfs.open_results(random)


def test_sobol_store_records_its_design(stores):
    res, _ = stores
    names = json.loads(res.attrs["design_inputs"])
    assert names == ["motor.thrust_scale", "rocket.dry_mass", "wind.direction", "gusts"]
    n = res.attrs["design_base_samples"]
    assert n == 117 and res.flights == n * (len(names) + 2) >= 700  # rounded up
    dm = res.params["rocket.dry_mass"]
    np.testing.assert_array_equal(dm[n:2 * n], dm[:n])  # AB_thrust keeps A's dry mass
    np.testing.assert_array_equal(dm[2 * n:3 * n], dm[-n:])  # AB_dry_mass takes B's
    assert np.all(res.status == 0)


def test_sobol_indices_of_a_real_store(stores):
    res, _ = stores
    out = sensitivity(res, ["apogee_agl_m", "landing_distance_m"])
    apogee = out["targets"]["apogee_agl_m"]["inputs"]
    # apogee: thrust and mass matter, wind direction and gusts hardly
    assert apogee["motor.thrust_scale"]["sobol_total"] > 0.3
    assert apogee["rocket.dry_mass"]["sobol_total"] > 0.15
    assert apogee["wind.direction"]["sobol_total"] < 0.05
    assert apogee["gusts"]["sobol_total"] < 0.02 and apogee["gusts"]["src"] is None
    for e in apogee.values():
        lo, hi = e["sobol_total_ci"]
        assert lo <= e["sobol_total"] <= hi
    total = sum(e["sobol_first"] for e in apogee.values())
    assert 0.8 < total < 1.2  # nearly additive: first-order indices add up to about 1


def test_regression_shares_of_a_random_store(stores):
    _, res = stores
    out = sensitivity(res)
    assert list(out["targets"]) == list(DEFAULT_TARGETS)
    apogee = out["targets"]["apogee_agl_m"]
    assert apogee["r2"] > 0.95 and not apogee["low_r2"]
    shares = {k: v["share"] for k, v in apogee["inputs"].items() if v["share"] is not None}
    assert max(shares, key=shares.get) == "motor.thrust_scale"
    assert sum(shares.values()) == pytest.approx(apogee["r2"], abs=0.05)
    assert apogee["inputs"]["gusts"] == {"src": None, "share": None, "sobol_first": None,
                                         "sobol_total": None}
    assert any("residual" in note for note in out["notes"])


def test_sensitivity_json_and_table(stores, tmp_path):
    res, _ = stores
    rc, out, err = cli("sensitivity", res.path, "--target", "apogee_agl_m", "--json",
                       "--plot", tmp_path / "t.png")
    assert rc == 0, err
    data = json.loads(out)
    entry = data["targets"]["apogee_agl_m"]
    assert set(entry["inputs"]["rocket.dry_mass"]) >= {"src", "share", "sobol_first", "sobol_total"}
    assert "body" not in data  # a one-body store names none, as stats and cep
    assert (tmp_path / "t.png").stat().st_size > 1000
    rc, out, _ = cli("sensitivity", res.path, "--target", "max_mach")
    assert rc == 0 and "S total" in out and "motor.thrust_scale" in out


def test_plot_sensitivity_writes_the_tornado(stores, tmp_path):
    _, res = stores
    rc, out, err = cli("plot", res.path, "-o", tmp_path / "p", "--sensitivity")
    assert rc == 0, err
    assert (tmp_path / "p" / "sensitivity.png").is_file()


def test_stats_and_cep_ci_json(stores):
    _, res = stores
    rc, out, err = cli("stats", res.path, "--json", "--ci", "95")
    assert rc == 0, err
    apogee = json.loads(out)["events"]["apogee_agl_m"]
    ci = apogee["ci"]
    assert ci["level"] == 0.95 and set(ci) == {"level", "mean", "std", "p2_5", "p50", "p97_5"}
    for key in ("mean", "std", "p2_5", "p50", "p97_5"):
        assert ci[key][0] <= apogee[key] <= ci[key][1]
    rc, out, err = cli("cep", res.path, "--json", "--ci", "95", "--levels", "50,90")
    assert rc == 0, err
    zone = json.loads(out)
    assert set(zone["cep_ci_m"]) == {"50", "90"}
    for key, (lo, hi) in zone["cep_ci_m"].items():
        assert lo <= zone["cep_m"][key] <= hi
    rc, out, _ = cli("stats", res.path, "--ci", "95")
    assert rc == 0 and "confidence intervals" in out


def test_ci_takes_a_percent(stores):
    _, res = stores
    for command in ("stats", "cep"):
        rc, bare, err = cli(command, res.path, "--json", "--ci", "95")
        assert rc == 0, err
        for level in ("95 %", "95%", "0.95"):
            rc, out, err = cli(command, res.path, "--json", "--ci", level)
            assert rc == 0 and json.loads(out) == json.loads(bare), (level, err)
        rc, _, err = cli(command, res.path, "--ci", "95 deg")
        err = " ".join(err.split())
        assert rc == 2 and "--ci: expected a confidence level" in err and "(an angle)" in err, err


@pytest.mark.parametrize("args, word", [
    (["sensitivity", "{r}", "--target", "apogee"], "--target apogee: not an event"),
    (["stats", "{r}", "--ci", "120"], "--ci"),
])
def test_bad_input_exits_2_naming_it(stores, args, word):
    _, res = stores
    rc, _, err = cli(*[a.format(r=res.path) for a in args])
    assert rc == 2 and word in err


def test_sobol_with_nothing_dispersed_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="uncertainty.design"):  # at loading: check says it too
        tiny("sobol", uncertainty={"design": "sobol"})
    path = tmp_path / "c.yaml"
    data = yaml.safe_load(TINY.read_text())
    data["uncertainty"] = {"design": "sobol"}
    path.write_text(yaml.safe_dump(data))
    for command in (("run", path, "-o", tmp_path / "y.h5"), ("check", path)):
        rc, _, err = cli(*command)
        assert rc == 2 and "nothing is dispersed" in err


def _synthetic_store(path, flights: int, inputs: int):
    """A store of ``flights`` made-up flights (fast): linear events of the params."""
    rng = np.random.default_rng(0)
    names = [f"rocket.dry_mass{i}" for i in range(inputs)]
    w = StoreWriter.create(path, config_yaml="name: synthetic\n", seed=0, flights=flights,
                           keep_trajectories=0, param_names=names, site={
                               "latitude_deg": 0.0, "longitude_deg": 0.0, "elevation_m": 0.0},
                           output_dt_s=0.1, chunk_size=flights)
    params = {k: rng.normal(size=flights) for k in names}
    x = np.column_stack(list(params.values()))
    events = {k: x @ rng.normal(size=inputs) + rng.normal(size=flights) for k in EVENT_NAMES}
    w.write_chunk(ChunkResult(0, np.arange(flights), np.zeros(flights, np.int8), events, params,
                              0.1, np.zeros(0, np.int64), {}, HistoryAccumulator.empty(0)))
    w.finalize(complete=True)
    w.close()
    return path


def test_sensitivity_of_10000_flights_is_quick(tmp_path):
    path = _synthetic_store(tmp_path / "big.h5", 10_000, 10)
    t0 = time.perf_counter()
    rc, _, err = cli("sensitivity", path, "--json")
    elapsed_s = time.perf_counter() - t0
    assert rc == 0, err
    assert elapsed_s < 5.0


def test_interrupted_sobol_run_resumes_to_the_same_store(tmp_path, stores):
    from srtfs.errors import RunError

    res, _ = stores
    cfg = tiny("sobol")
    path = tmp_path / "s.h5"
    seen = []

    def stop(progress):
        seen.append(progress.done)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(RunError):
        run(cfg, path, flights=700, workers=1, on_progress=stop)
    assert 0 < srtfs.open_results(path).flown.sum() < res.flights
    run(None, path, resume=True, workers=1)
    again = srtfs.open_results(path)
    for name, values in res.params.items():
        np.testing.assert_array_equal(again.params[name], values)
    np.testing.assert_array_equal(again.events["apogee_agl_m"], res.events["apogee_agl_m"])


def test_low_r2_is_flagged(tmp_path):
    path = _synthetic_store(tmp_path / "nl.h5", 2000, 2)
    import h5py

    with h5py.File(path, "r+") as f:  # a target the inputs explain only through a square
        x = f["params/rocket.dry_mass0"][()]
        f["events/max_mach"][...] = x**2
    out = sensitivity(srtfs.open_results(path), ["max_mach"])
    entry = out["targets"]["max_mach"]
    assert entry["r2"] < 0.1 and entry["low_r2"]
    assert any("not to be trusted" in n for n in out["notes"])


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A synthetic 60-flight store (two inputs) and a copy of it to modify."""
    return _synthetic_store(tmp_path_factory.mktemp("small") / "small.h5", 60, 2)


def _set_event(path, name, values):
    import h5py

    with h5py.File(path, "r+") as f:
        f[f"events/{name}"][...] = values


def test_plot_is_checked_before_any_work(small, tmp_path):
    from clikit import assert_contract

    before = small.read_bytes()
    rc, out, err = cli("sensitivity", small, "--plot", small)
    assert_contract(rc, err)
    assert rc == 2 and "--plot" in err and "input" in err and out == ""
    assert small.read_bytes() == before  # the store is never replaced by a PNG
    old = tmp_path / "t.png"
    old.write_bytes(b"an earlier chart")
    rc, _, err = cli("sensitivity", small, "--plot", old)
    assert rc == 2 and "--overwrite" in err and old.read_bytes() == b"an earlier chart"
    for path, word in ((tmp_path, "folder"), (tmp_path / "missing" / "t.png", "does not exist")):
        rc, _, err = cli("sensitivity", small, "--plot", path)
        assert_contract(rc, err)
        assert rc == 2 and "--plot" in err and word in err
    rc, _, err = cli("sensitivity", small, "--plot", old, "--overwrite", "--json")
    assert rc == 0, err
    assert old.read_bytes()[:4] == b"\x89PNG"


def test_constant_target_has_no_spread(small, tmp_path):
    path = tmp_path / "flat.h5"
    path.write_bytes(small.read_bytes())
    _set_event(path, "burnout_time_s", np.full(60, 1.1))  # summed mean 1.0999999999999996
    _set_event(path, "separation_time_s", np.full(60, 10.35))
    rc, out, err = cli("sensitivity", path, "--json", "--target", "burnout_time_s",
                       "--target", "separation_time_s", "--target", "max_mach")
    assert rc == 0 and err == "", err
    data = json.loads(out)
    for name in ("burnout_time_s", "separation_time_s"):
        entry = data["targets"][name]
        assert entry["r2"] is None and entry["residual"] is None and entry["low_r2"] is False
        assert entry["flights_used"] == 60
        assert all(e["src"] is None and e["share"] is None for e in entry["inputs"].values())
    assert data["targets"]["max_mach"]["r2"] > 0.5  # a target with spread is analysed as before
    notes = " ".join(data["notes"])
    assert "no spread" in notes and "burnout_time_s, separation_time_s" in notes
    assert "sobol" not in notes.lower() and "R²" not in notes
    rc, out, _ = cli("sensitivity", path, "--target", "burnout_time_s")
    assert rc == 0 and "no spread" in out and "not to be trusted" not in out


def test_landing_distance_is_unchanged_by_a_constant_coordinate(small, tmp_path):
    path = tmp_path / "east.h5"
    path.write_bytes(small.read_bytes())
    _set_event(path, "landing_east_m", np.full(60, 5.0))
    rc, out, err = cli("sensitivity", path, "--json", "--target", "landing_distance_m")
    assert rc == 0, err
    raw = sensitivity(srtfs.open_results(path), ["landing_distance_m"])
    assert json.loads(out)["targets"]["landing_distance_m"]["r2"] == pytest.approx(
        raw["targets"]["landing_distance_m"]["r2"], rel=1e-12)


def test_no_numpy_warnings_for_too_few_flights(small, tmp_path):
    one = _synthetic_store(tmp_path / "one.h5", 1, 2)
    rc, out, err = cli("sensitivity", one, "--plot", tmp_path / "one.png")
    assert rc == 0 and "warning" not in err, err
    assert "1 flight," in out and "too few successful flights for the regression of" in out
    rc, out, err = cli("sensitivity", one, "--json")
    assert rc == 0 and "warning" not in err and "NaN" not in out
    assert json.loads(out)["targets"]["apogee_agl_m"]["r2"] is None
    sparse = tmp_path / "sparse.h5"
    sparse.write_bytes(small.read_bytes())
    main_s = np.full(60, np.nan)
    main_s[:2] = [100.0, 101.0]  # a main that opened in two flights only
    _set_event(sparse, "main_time_s", main_s)
    rc, out, err = cli("sensitivity", sparse, "--target", "main_time_s")
    assert rc == 0 and "warning" not in err, err
    # a main that opened in two flights: too few for the fit, said with what it needs
    assert re.search(r"too few successful flights for the regression of (\d+) dispersed inputs \(2 used; it "
                     r"needs at least (\d+)\) for main_time_s: fly more flights", out), out
    n = int(re.search(r"regression of (\d+) dispersed", out).group(1))
    assert f"needs at least {n + 2})" in out


def test_sensitivity_of_a_booster(tmp_path, capsys):
    # --body: the booster's own landing, driven by its own chute's failures (which the top stage's
    # landing knows nothing of)
    import pathlib

    import yaml

    config = pathlib.Path(__file__).resolve().parents[1] / "configs" / "two_stage.yaml"
    data = yaml.safe_load(config.read_text())
    data["stages"][0]["recovery"][0]["failure_probability"] = 0.3
    for stage in data["stages"]:
        stage["motor"]["thrust_curve"] = str(config.parent / stage["motor"]["thrust_curve"])
    path = tmp_path / "two.yaml"
    path.write_text(yaml.safe_dump(data))
    store = tmp_path / "two.h5"
    assert main(["run", str(path), "--flights", "120", "--workers", "1", "-o", str(store), "-q"]) == 0
    capsys.readouterr()
    assert main(["sensitivity", str(store), "--body", "booster", "--target", "landing_time_s", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    inputs = out["targets"]["landing_time_s"]["inputs"]
    assert out["body"] == "booster"
    assert max(inputs, key=lambda k: inputs[k]["share"] or 0.0) == "recovery.booster_chute.failed", inputs
    assert main(["sensitivity", str(store), "--body", "nobody"]) == 2
    # without --body: the top stage's figures, named so in the JSON and the text, as stats and cep
    capsys.readouterr()
    assert main(["sensitivity", str(store), "--target", "landing_time_s", "--json"]) == 0
    top = json.loads(capsys.readouterr().out)
    assert top["body"] == "sustainer" and set(top["targets"]) == {"landing_time_s"}
    assert main(["stats", str(store), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["body"] == top["body"]
    assert main(["sensitivity", str(store), "--target", "landing_time_s"]) == 0
    assert capsys.readouterr().out.startswith("body: sustainer\n")


def test_an_input_whose_changes_all_failed_has_no_sobol_index(tmp_path):
    # a sustainer ignition failure is status 8: every base sample in which the design flips it
    # is left out, so nothing estimates its share (SALib would call it exactly 0)
    from stagekit import certain_two_stage

    path = certain_two_stage(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["stages"][1]["ignition"]["failure_probability"] = 0.3
    data["uncertainty"] = {"design": "sobol", "dispersions": {"wind.direction": {"distribution": "normal",
                                                                                "sigma": "20 deg"}}}
    path.write_text(yaml.safe_dump(data))
    res = srtfs.open_results(run(srtfs.load_config(path), tmp_path / "s.h5", flights=64, workers=1))
    out = sensitivity(res, ["landing_distance_m"])
    entry = out["targets"]["landing_distance_m"]
    flag = "stages.sustainer.ignition.failed"
    assert entry["unmoved"] == [flag] and entry["inputs"][flag]["sobol_total"] is None
    assert entry["inputs"]["wind.direction"]["sobol_total"] is not None
    assert any(n.startswith(f"{flag}: every base sample in which the design changed it") for n in out["notes"])


def test_a_sobol_store_of_too_few_base_samples_says_so(tmp_path):
    # 4 inputs (+2) x 2 base samples = 12 flights: too few for the estimators (4 at least), so
    # the shares are SRC² and a note says why; 5 base samples give rough indices, noted too
    few = srtfs.open_results(run(tiny("sobol"), tmp_path / "few.h5", flights=12, workers=1))
    out = sensitivity(few, ["apogee_agl_m"])
    entry = out["targets"]["apogee_agl_m"]
    assert entry["base_samples_used"] == 2 and entry["inputs"]["rocket.dry_mass"]["sobol_first"] is None
    assert any("2 usable base sample(s), too few for Sobol indices" in n for n in out["notes"]), out["notes"]
    some = srtfs.open_results(run(tiny("sobol"), tmp_path / "some.h5", flights=30, workers=1))
    notes = sensitivity(some, ["apogee_agl_m"])["notes"]
    assert any("Sobol indices from 5 base samples are rough" in n for n in notes), notes
