"""Separated bodies in the store: /events/<body>/..., /trajectories/<body>/..., resume, reader."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from srtfs.core.records import EVENT_NAMES, TRAJECTORY_VARS
from srtfs.store import StoreWriter, open_results
from stagekit import BOOSTER_CHUTE_FAILED, MAIN_FAILED, StackBatch, create, write_store


def check_equal(res, batch: StackBatch) -> None:
    assert res.bodies == ["sustainer", "booster"]
    for name in ("sustainer", "booster"):
        body = res.body(name)
        np.testing.assert_array_equal(body.status, batch.status[name])
        for event in EVENT_NAMES:
            np.testing.assert_array_equal(body.events[event], batch.events[name][event])
        for i, var in enumerate(TRAJECTORY_VARS):
            np.testing.assert_array_equal(body.trajectory(var), batch.data[name][i][: batch.keep])
    assert res.body("sustainer") is res
    assert res.body().events is res.events


def test_bodies_round_trip(tmp_path):
    batch = StackBatch(seed=3, flights=37, keep=12)
    path = tmp_path / "stack.h5"
    write_store(path, batch, chunk_size=8)
    res = open_results(path)
    check_equal(res, batch)
    booster = res.body("booster")
    assert booster.time_s.shape == (batch.samples[1],)
    np.testing.assert_allclose(booster.time_s, np.arange(batch.samples[1]) * 0.1)
    assert booster.site == res.site and booster.params is res.params
    with h5py.File(path, "r") as f:
        assert json.loads(f.attrs["bodies"]) == ["sustainer", "booster"]
        assert f["events/booster/apogee_agl_m"].attrs["units"] == "m"
        assert f["trajectories/booster/altitude_agl_m"].shape == (12, batch.samples[1])
        assert f["params"][MAIN_FAILED].dtype == np.bool_
    np.testing.assert_array_equal(res.params[MAIN_FAILED], batch.params[MAIN_FAILED] > 0.5)
    np.testing.assert_array_equal(res.params[BOOSTER_CHUTE_FAILED],
                                  batch.params[BOOSTER_CHUTE_FAILED] > 0.5)


def test_body_history_from_kept_rows(tmp_path):
    batch = StackBatch(seed=4, flights=20, keep=20)
    path = tmp_path / "stack.h5"
    write_store(path, batch)
    hist = open_results(path).body("booster").history["altitude_agl_m"]
    rows = batch.data["booster"][TRAJECTORY_VARS.index("altitude_agl_m")].astype(float)
    np.testing.assert_allclose(hist["mean"], rows.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(hist["std"], rows.std(axis=0, ddof=1), rtol=1e-9)
    np.testing.assert_array_equal(hist["count"], np.full(batch.samples[1], 20))


def test_resume_keeps_whole_chunks(tmp_path):
    """Half the chunks, closed as if interrupted; resume writes the rest: the same store."""
    batch = StackBatch(seed=5, flights=30, keep=9)
    path = tmp_path / "stack.h5"
    chunks = batch.chunks(7)
    with create(path, batch, 7) as writer:
        for chunk in chunks[:2]:
            writer.write_chunk(chunk)
        writer.finalize(False)
    partial = open_results(path)
    assert partial.body("booster").flown.sum() == 14
    assert np.all(partial.body("booster").status[14:] == -1)
    with StoreWriter.resume(path) as writer:
        missing = writer.missing_flights()
        np.testing.assert_array_equal(missing, np.arange(14, 30))
        for chunk in chunks[2:]:
            writer.write_chunk(chunk)
        writer.finalize(True)
    check_equal(open_results(path), batch)


def test_unknown_body_lists_the_bodies(tmp_path):
    batch = StackBatch(seed=6, flights=5, keep=5)
    path = tmp_path / "stack.h5"
    write_store(path, batch)
    with pytest.raises(KeyError, match="sustainer, booster"):
        open_results(path).body("payload")


def test_old_store_is_one_body_named_rocket(tmp_path):
    batch = StackBatch(seed=7, flights=5, keep=5)
    path = tmp_path / "stack.h5"
    write_store(path, batch)
    with h5py.File(path, "r+") as f:
        del f.attrs["bodies"]
        del f["events/booster"], f["trajectories/booster"]
    res = open_results(path)
    assert res.bodies == ["rocket"] and res.body("rocket") is res


def test_truncate_shortens_bodies(tmp_path):
    batch = StackBatch(seed=8, flights=20, keep=10)
    path = tmp_path / "stack.h5"
    with StoreWriter.create(
        path, config_yaml="name: s\n", seed=1, flights=20, keep_trajectories=10,
        param_names=sorted(batch.params), site={"latitude_deg": 0.0, "longitude_deg": 0.0, "elevation_m": 0.0},
        output_dt_s=0.1, chunk_size=10, resizable=True, bodies=["sustainer", "booster"],
    ) as writer:
        for chunk in batch.chunks(10)[:1]:
            writer.write_chunk(chunk)
        writer.truncate(6)
        writer.finalize(True)
    res = open_results(path)
    assert res.body("booster").status.shape == (6,)
    assert res.body("booster").trajectories["mach"].shape[0] == 6


def test_a_body_missing_an_event_dataset_is_a_damaged_store(tmp_path):
    # `srtfs safety` had died on a KeyError where the top stage's missing event was named
    from srtfs.errors import StoreError

    path = tmp_path / "stack.h5"
    write_store(path, StackBatch(seed=5, flights=12, keep=4))
    with h5py.File(path, "r+") as f:
        del f["events/booster/landing_east_m"]
    with pytest.raises(StoreError, match=r"damaged store: .*stack.h5: events/booster/landing_east_m is missing"):
        open_results(path).body("booster")
