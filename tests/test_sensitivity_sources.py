"""A Sobol design gives each random source its own input: every per-step noise term, the gust
series and every failure flag (docs/sensitivity.md, "Per-step noise")."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest
import yaml

import srtfs
from srtfs.analysis.sensitivity import sensitivity
from srtfs.config import load_config_text
from srtfs.montecarlo import design
from srtfs.montecarlo.chunk import fly_chunk
from srtfs.runner import run

TINY = pathlib.Path(__file__).parent / "data" / "tiny.yaml"
BASE = 60
NOISE = {
    # white noise each step, σ 0.2 %: its draws average out over the ≈ 22 steps of the burn
    # (the impulse moves by ≈ 0.04 %)
    "motor.thrust_scale": {"process": "gaussian", "sigma": 0.002},
    # a random walk of the drag scale: ≈ 0.2 √6 ≈ 50 % by apogee, felt by the whole coast
    "rocket.aerodynamics.cd_scale": {"process": "wiener", "sigma": 0.2},
}


def config(noise=None, failure=0.3, turbulence=0.1):
    data = yaml.safe_load(TINY.read_text())
    data["uncertainty"]["design"] = "sobol"
    data["uncertainty"]["noise"] = dict(NOISE if noise is None else noise)
    data["wind"]["turbulence_intensity"] = turbulence
    data["recovery"][0]["failure_probability"] = failure
    return load_config_text(yaml.safe_dump(data), base_dir=TINY.parent, source_name=str(TINY))


NAMES = ["motor.thrust_scale", "rocket.dry_mass", "wind.direction", "recovery.drogue.failed",
         "noise.motor.thrust_scale", "noise.rocket.aerodynamics.cd_scale", "gusts"]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("sources") / "s.h5"
    run(config(), path, flights=BASE * (len(NAMES) + 2), workers=2)
    return srtfs.open_results(path)


def block(values, name):
    """The rows of AB_name (or of "A", "B") of a store's per-flight values."""
    k = {"A": 0, "B": len(NAMES) + 1}.get(name)
    k = NAMES.index(name) + 1 if k is None else k
    return np.asarray(values)[k * BASE:(k + 1) * BASE]


def test_the_design_has_a_column_per_source(store):
    assert json.loads(store.attrs["design_inputs"]) == NAMES
    assert store.attrs["design_base_samples"] == BASE and np.all(store.status == 0)


def test_ab_rows_of_a_source_keep_every_value_of_a(store):
    for name in NAMES[3:]:
        for path in NAMES[:3]:
            np.testing.assert_array_equal(block(store.params[path], name), block(store.params[path], "A"))
    failed = store.params["recovery.drogue.failed"]
    for name in NAMES[4:]:  # a noise term's or the gusts' rows keep A's failures too
        np.testing.assert_array_equal(block(failed, name), block(failed, "A"))
    np.testing.assert_array_equal(block(failed, "recovery.drogue.failed"), block(failed, "B"))
    assert 0 < np.sum(block(failed, "B")) < BASE


def test_a_failure_column_flies_every_stream_of_a(store):
    # the drogue fails (or not) after apogee, and the rows of its column draw every noise term
    # and the gusts from A's streams: the ascent is A's to the last bit
    apogee = store.events["apogee_agl_m"]
    np.testing.assert_array_equal(block(apogee, "recovery.drogue.failed"), block(apogee, "A"))
    for name in NAMES[4:]:  # each source's own stream moves the ascent
        assert np.mean(block(apogee, name) != block(apogee, "A")) > 0.9, name


def test_each_source_gets_its_own_indices(store):
    out = sensitivity(store, ["apogee_agl_m", "landing_distance_m"])
    apogee = out["targets"]["apogee_agl_m"]["inputs"]
    landing = out["targets"]["landing_distance_m"]["inputs"]
    assert set(apogee) == set(NAMES)
    # a failure after apogee has no share of the apogee: both estimators are exactly 0
    assert apogee["recovery.drogue.failed"]["sobol_first"] == 0.0
    assert apogee["recovery.drogue.failed"]["sobol_total"] == 0.0
    # the drag walk moves the apogee by far more than the averaged-out thrust noise
    walk, white = apogee["noise.rocket.aerodynamics.cd_scale"], apogee["noise.motor.thrust_scale"]
    assert walk["sobol_total"] > 5.0 * white["sobol_total"] > 0.0
    assert walk["src"] is None and walk["share"] == walk["sobol_first"]
    # a drogue that does not open decides the landing distance more than anything else
    ranked = max(landing, key=lambda k: landing[k]["sobol_total"])
    assert ranked == "recovery.drogue.failed"
    assert not any("'noise'" in note for note in out["notes"])


def test_a_gust_column_equals_the_single_noise_column_when_gusts_are_the_only_source():
    # an earlier store's column "noise" flies B's keys for everything random; with the gusts as
    # the only random source that is exactly the new column "gusts" (A's keys, B's gusts)
    cfg = config(noise={}, failure=0.0)
    names = design.inputs(cfg)
    assert names[-1] == "gusts"
    rows = design.unit_design(len(names), 8, 3)
    legacy = names[:-1] + [design.NOISE_INPUT]
    new_tasks, _ = design.tasks(cfg, 5, names, rows, 8, 0)
    old_tasks, _ = design.tasks(cfg, 5, legacy, rows, 8, 0)
    k = len(names)  # the block of the last column
    new, old = fly_chunk(new_tasks[k]), fly_chunk(old_tasks[k])
    assert new_tasks[k].start == 0 and old_tasks[k].start == (k + 1) * 8  # A's keys / B's keys
    for name in ("apogee_agl_m", "landing_east_m", "landing_north_m"):
        np.testing.assert_array_equal(new.events[name], old.events[name])
    a = fly_chunk(new_tasks[0])
    assert not np.array_equal(new.events["landing_east_m"], a.events["landing_east_m"])


def test_an_earlier_store_with_one_noise_column_still_reads(store, tmp_path):
    import h5py

    path = tmp_path / "old.h5"
    cfg = config(noise={}, failure=0.0)
    run(cfg, path, flights=30 * 6, workers=1)
    with h5py.File(path, "r+") as f:  # as an earlier version wrote it
        names = json.loads(f.attrs["design_inputs"])
        f.attrs["design_inputs"] = json.dumps(names[:-1] + ["noise"])
    out = sensitivity(srtfs.open_results(path), ["landing_distance_m"])
    entry = out["targets"]["landing_distance_m"]["inputs"]
    assert "noise" in entry and entry["noise"]["sobol_total"] is not None and "gusts" not in entry
    assert any("'noise'" in note for note in out["notes"])


def test_weather_draws_are_columns_of_their_own(tmp_path):
    import weatherkit as wk

    wk.write_json(tmp_path / "ens.json", wk.open_meteo(wk.hours(), members=range(4)))
    data = yaml.safe_load(TINY.read_text())
    data["uncertainty"]["design"] = "sobol"
    data["atmosphere"] = {"model": "forecast", "file": "ens.json", "member": "all",
                          "time": ["2026-06-20T01:00Z", "2026-06-20T04:00Z"]}
    (tmp_path / "w.yaml").write_text(yaml.safe_dump(data))
    cfg = srtfs.load_config(tmp_path / "w.yaml")
    names = design.inputs(cfg)
    assert names == ["motor.thrust_scale", "rocket.dry_mass", "wind.direction", "atmosphere.member",
                     "launch.time"]
    n = 16
    res = srtfs.open_results(run(cfg, tmp_path / "w.h5", flights=n * (len(names) + 2), workers=1))
    member, when = (np.asarray(res.params[k]) for k in ("atmosphere.member", "launch.time"))
    a, ab_member, ab_time, b = (slice(k * n, (k + 1) * n) for k in (0, 4, 5, 6))
    np.testing.assert_array_equal(member[ab_member], member[b])
    np.testing.assert_array_equal(when[ab_member], when[a])
    np.testing.assert_array_equal(when[ab_time], when[b])
    np.testing.assert_array_equal(member[ab_time], member[a])
    assert set(np.unique(member)) <= {0.0, 1.0, 2.0, 3.0} and len(np.unique(member[a])) > 1
    assert np.all(res.status == 0)
    entry = sensitivity(res, ["landing_distance_m"])["targets"]["landing_distance_m"]["inputs"]
    assert entry["atmosphere.member"]["sobol_total"] is not None


def test_a_random_store_lists_the_gusts_of_wind_levels(tmp_path):
    # turbulence given only on the wind's levels: the store records its random sources when it
    # is made, so the gust series is listed (a store of an earlier version, without the
    # attribute, falls back to its config text and sees only wind.turbulence_intensity)
    import h5py

    data = yaml.safe_load(TINY.read_text())
    data["uncertainty"]["noise"] = {"motor.thrust_scale": {"process": "gaussian", "sigma": 0.002}}
    data["wind"] = {"levels": {"table": [["0 m", "6 m/s", "90 deg", 0.1], ["1000 m", "8 m/s", "100 deg", 0.1]]}}
    cfg = load_config_text(yaml.safe_dump(data), base_dir=TINY.parent, source_name=str(TINY))
    assert (cfg.wind.turbulence_intensity or 0.0) == 0.0
    path = run(cfg, tmp_path / "r.h5", flights=24, workers=1)
    sources = ["noise.motor.thrust_scale", "gusts"]
    res = srtfs.open_results(path)
    assert json.loads(res.attrs["random_sources"]) == sources
    inputs = sensitivity(res, ["landing_distance_m"])["targets"]["landing_distance_m"]["inputs"]
    assert [name for name in inputs if name in sources] == sources
    assert inputs["gusts"]["share"] is None and inputs["gusts"]["src"] is None
    with h5py.File(path, "r+") as f:  # as an earlier version wrote it
        del f.attrs["random_sources"]
    inputs = sensitivity(srtfs.open_results(path), ["landing_distance_m"])["targets"]["landing_distance_m"]
    assert "noise.motor.thrust_scale" in inputs["inputs"] and "gusts" not in inputs["inputs"]
