"""srtfs.store: the HDF5 layout (SPEC §3), lossless round trips, streamed history, resume."""

from __future__ import annotations

import json
import warnings

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import srtfs
from srtfs.core.records import (
    EVENT_NAMES,
    TRAJECTORY_UNITS,
    TRAJECTORY_VARS,
    ChunkResult,
    HistoryAccumulator,
)
from srtfs.errors import StoreError
from srtfs.store import FORMAT_VERSION, StoreWriter, open_results

DT_S = 0.1
SITE = {"latitude_deg": 32.99, "longitude_deg": -106.97, "elevation_m": 1400.0}
PARAMS = {"rocket.dry_mass": "kg", "wind.speed": "m/s"}
YAML = "name: test\nmotor: {thrust_curve: gone/missing.eng}\n"


class Batch:
    """A hand-made batch: every flight's full float64 histories, cut into ChunkResults."""

    def __init__(self, seed: int, flights: int, keep: int, max_samples: int):
        rng = np.random.default_rng(seed)
        self.flights, self.keep = flights, keep
        self.lengths = rng.integers(1, max_samples + 1, flights)  # samples until landing
        self.samples = int(self.lengths.max())
        t = np.arange(self.samples)
        base = rng.normal(100.0, 10.0, (len(TRAJECTORY_VARS), flights, 1))
        data = base + rng.normal(0.0, 5.0, (len(TRAJECTORY_VARS), flights, self.samples))
        self.flying = t[None, :] < self.lengths[:, None]  # (N, T)
        self.data = np.where(self.flying[None], data, np.nan)  # (V, N, T)
        self.status = rng.choice(np.array([0, 0, 0, 1, 3], np.int8), flights)
        self.events = {n: rng.normal(0.0, 1e3, flights) for n in EVENT_NAMES}
        self.events["drogue_time_s"][rng.random(flights) < 0.3] = np.nan  # events that never happened
        self.params = {n: rng.uniform(1.0, 30.0, flights) for n in PARAMS}

    def chunk(self, number: int, flights: np.ndarray) -> ChunkResult:
        flights = np.asarray(flights, np.int64)
        own = self.data[:, flights, : int(self.lengths[flights].max())]  # (V, n, T_c)
        flying = ~np.isnan(own[0])
        acc = HistoryAccumulator(
            count=flying.sum(axis=0).astype(np.int64),
            total=np.where(flying, own, 0.0).sum(axis=1),
            total_sq=np.where(flying, own**2, 0.0).sum(axis=1),
            minimum=np.where(flying, own, np.inf).min(axis=1),
            maximum=np.where(flying, own, -np.inf).max(axis=1),
        )
        kept = flights < self.keep
        return ChunkResult(
            chunk=number, flights=flights, status=self.status[flights],
            events={n: v[flights] for n, v in self.events.items()},
            params={n: v[flights] for n, v in self.params.items()},
            output_dt_s=DT_S, kept_rows=flights[kept],
            trajectories={v: own[i][kept].astype(np.float32) for i, v in enumerate(TRAJECTORY_VARS)},
            history=acc,
        )

    def chunks(self, chunk_size: int, order: np.ndarray | None = None, rng=None) -> list:
        """Chunks of flights (a shuffled partition when rng is given), in arrival order."""
        index = np.arange(self.flights) if rng is None else rng.permutation(self.flights)
        parts = [index[i : i + chunk_size] for i in range(0, self.flights, chunk_size)]
        chunks = [self.chunk(c, part) for c, part in enumerate(parts)]
        return chunks if order is None else [chunks[i] for i in order]


def create(path, batch: Batch, chunk_size: int, **kw) -> StoreWriter:
    return StoreWriter.create(
        path, config_yaml=YAML, seed=7, flights=batch.flights, keep_trajectories=batch.keep,
        param_names=list(PARAMS), site=SITE, output_dt_s=DT_S, chunk_size=chunk_size,
        param_units=PARAMS, **kw,
    )


def write_all(path, batch: Batch, chunks: list, chunk_size: int) -> None:
    with create(path, batch, chunk_size, overwrite=True) as writer:
        for chunk in chunks:
            writer.write_chunk(chunk)
        writer.finalize(complete=True)


def datasets(path) -> dict[str, np.ndarray]:
    out = {}
    with h5py.File(path, "r") as f:
        for top in ("events", "params", "trajectories", "history"):
            f[top].visititems(
                lambda name, obj, top=top: out.__setitem__(f"{top}/{name}", obj[()])
                if isinstance(obj, h5py.Dataset) else None
            )
    return out


def check_round_trip(path, batch: Batch) -> None:
    res = open_results(path)
    for name in EVENT_NAMES:
        np.testing.assert_array_equal(res.events[name], batch.events[name])
    np.testing.assert_array_equal(res.status, batch.status)
    for name in PARAMS:
        np.testing.assert_array_equal(res.params[name], batch.params[name])
    k = min(batch.keep, batch.flights)
    np.testing.assert_allclose(res.time_s, np.arange(batch.samples) * DT_S, rtol=1e-15, atol=0)
    for i, var in enumerate(TRAJECTORY_VARS):
        stored = res.trajectory(var)
        assert stored.dtype == np.float32 and stored.shape == (k, batch.samples)
        np.testing.assert_array_equal(stored, batch.data[i, :k].astype(np.float32))
    # /history against numpy over the union of flights, per sample (NaN where too few fly).
    count = batch.flying.sum(axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN samples: numpy warns, gives NaN
        expected = {
            "mean": np.nanmean(batch.data, axis=1),
            "std": np.nanstd(batch.data, axis=1, ddof=1),
            "min": np.nanmin(batch.data, axis=1),
            "max": np.nanmax(batch.data, axis=1),
        }
    for i, var in enumerate(TRAJECTORY_VARS):
        hist = res.history[var]
        np.testing.assert_array_equal(hist["count"], count)
        for stat in ("mean", "min", "max"):
            np.testing.assert_allclose(hist[stat], expected[stat][i], rtol=1e-12, atol=1e-9)
        std = np.where(count >= 2, expected["std"][i], np.nan)
        # The streamed sums (n, Σx, Σx²) lose about sqrt(eps) · |x| of a std by cancellation
        # when the spread is tiny against the values (hypothesis found std 1e-4 at |x| ~ 10).
        scale = float(np.nanmax(np.abs(batch.data[i]), initial=0.0))
        np.testing.assert_allclose(hist["std"], std, rtol=1e-9, atol=max(1e-9, 1e-7 * scale))


layouts = st.tuples(
    st.integers(0, 10_000),  # seed
    st.integers(1, 60),  # flights
    st.integers(0, 70),  # keep_trajectories (may exceed flights)
    st.integers(1, 25),  # chunk size
    st.integers(1, 40),  # longest flight, in samples
    st.booleans(),  # contiguous chunks, or a shuffled partition (scattered indices)
)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(layout=layouts, data=st.data())
def test_round_trip_any_chunk_layout(tmp_path, layout, data):
    seed, flights, keep, chunk_size, samples, shuffled = layout
    batch = Batch(seed, flights, keep, samples)
    rng = np.random.default_rng(seed) if shuffled else None
    n_chunks = -(-flights // chunk_size)
    order = data.draw(st.permutations(range(n_chunks)))
    write_all(tmp_path / "out.h5", batch, batch.chunks(chunk_size, np.array(order), rng), chunk_size)
    check_round_trip(tmp_path / "out.h5", batch)


def test_history_from_a_hand_count(tmp_path):
    """Three flights of 1, 2 and 3 samples, value = 10 * flight + sample: stats by hand."""
    batch = Batch(0, 3, 3, 3)
    batch.lengths = np.array([1, 2, 3])
    batch.samples = 3
    batch.flying = np.arange(3)[None, :] < batch.lengths[:, None]
    values = 10.0 * np.arange(3)[:, None] + np.arange(3)[None, :]
    batch.data = np.where(batch.flying, values, np.nan)[None].repeat(len(TRAJECTORY_VARS), axis=0)
    write_all(tmp_path / "hand.h5", batch, batch.chunks(2, np.array([1, 0])), 2)
    hist = open_results(tmp_path / "hand.h5").history["altitude_agl_m"]
    # sample 0: {0, 10, 20}; sample 1: {11, 21}; sample 2: {22}
    np.testing.assert_array_equal(hist["count"], [3, 2, 1])
    np.testing.assert_allclose(hist["mean"], [10.0, 16.0, 22.0], rtol=1e-15)
    np.testing.assert_allclose(hist["std"][:2], [10.0, np.sqrt(50.0)], rtol=1e-14)
    assert np.isnan(hist["std"][2])
    np.testing.assert_array_equal(hist["min"], [0.0, 11.0, 22.0])
    np.testing.assert_array_equal(hist["max"], [20.0, 21.0, 22.0])


def test_layout_attributes_and_units(tmp_path):
    batch = Batch(3, 150, 100, 700)
    path = tmp_path / "run.h5"
    write_all(path, batch, batch.chunks(60, np.array([2, 0, 1])), 60)
    with h5py.File(path, "r") as f:
        attrs = dict(f.attrs)
        assert attrs["format"] == "srtfs" and attrs["format_version"] == FORMAT_VERSION == 2
        assert attrs["srtfs_version"] == srtfs.__version__
        assert attrs["created"].endswith("+00:00")  # ISO 8601, UTC
        assert (attrs["seed"], attrs["flights"], attrs["chunk_size"]) == (7, 150, 60)
        assert attrs["keep_trajectories"] == 100 and bool(attrs["complete"]) is True
        assert attrs["config_yaml"] == YAML and attrs["output_dt_s"] == DT_S
        assert attrs["site_latitude_deg"] == 32.99 and attrs["site_elevation_m"] == 1400.0
        codes = json.loads(f["events/status"].attrs["status_codes"])
        assert codes["0"] == "ok" and codes["-1"] == "not flown yet"
        assert f["events/status"].dtype == np.int8
        traj = f["trajectories/east_m"]
        assert traj.shape == (100, batch.samples) and traj.maxshape == (100, None)
        # rows per HDF5 chunk: the largest divisor of the run's chunk size (60) up to 64
        assert traj.chunks == (60, 512) and traj.compression == "gzip" and traj.fletcher32
        assert traj.dtype == np.float32 and np.isnan(traj.fillvalue)
        assert f["params/rocket.dry_mass"].attrs["units"] == "kg"
        assert f["trajectories/mass_kg"].attrs["units"] == TRAJECTORY_UNITS["mass_kg"]
        assert f["history/speed_mps/std"].attrs["units"] == "m/s"
        no_units = []
        f.visititems(lambda n, o: no_units.append(n)
                     if isinstance(o, h5py.Dataset) and "units" not in o.attrs else None)
        assert no_units == []
        assert len(f["_accumulators"]) == 1  # every chunk folded into one accumulator


def test_results_reader(tmp_path):
    batch = Batch(5, 20, 4, 30)
    path = tmp_path / "r.h5"
    write_all(path, batch, batch.chunks(8), 8)
    with open_results(path) as res:
        assert (res.flights, res.seed, res.complete, res.config_yaml) == (20, 7, True, YAML)
        assert res.site == SITE
        np.testing.assert_array_equal(res.ok, batch.status == 0)
        assert res.flown.all() and set(res.events) == set(EVENT_NAMES)
        assert set(res.trajectories) == set(TRAJECTORY_VARS)
        lazy = res.trajectories["north_m"]
        assert lazy.shape == (4, batch.samples) and len(lazy) == 4
        np.testing.assert_array_equal(lazy[1:3, :5], batch.data[1, 1:3, :5].astype(np.float32))
        np.testing.assert_array_equal(np.asarray(lazy), res.trajectory("north_m"))
        assert res.config is None and res.config_error  # its motor file does not exist


def test_interrupted_store_resumes_to_the_one_go_store(tmp_path):
    batch = Batch(11, 90, 50, 80)
    chunks = batch.chunks(30)
    write_all(tmp_path / "one_go.h5", batch, [chunks[1], chunks[2], chunks[0]], 30)

    part = tmp_path / "part.h5"
    with create(part, batch, 30) as writer:
        writer.write_chunk(chunks[2])
        writer.write_chunk(chunks[0])
        writer.finalize(complete=False)
    interrupted = open_results(part)
    assert not interrupted.complete and interrupted.flown.sum() == 60
    np.testing.assert_array_equal(interrupted.history["mach"]["count"],
                                  batch.flying[np.r_[0:30, 60:90]].sum(axis=0))

    with StoreWriter.resume(part) as writer:
        np.testing.assert_array_equal(writer.missing_flights(), np.arange(30, 60))
        assert writer.done_flights == 60 and writer.chunk_size == 30
        assert (writer.config_yaml, writer.seed, writer.flights) == (YAML, 7, 90)
        writer.write_chunk(chunks[1])
        assert writer.missing_flights().size == 0
        writer.finalize(complete=True)
        writer.close()  # idempotent with __exit__

    expected, resumed = datasets(tmp_path / "one_go.h5"), datasets(part)
    assert sorted(resumed) == sorted(expected)
    for name, values in expected.items():
        assert resumed[name].dtype == values.dtype, name
        assert resumed[name].tobytes() == values.tobytes(), name
    check_round_trip(part, batch)


def test_errors(tmp_path):
    batch = Batch(1, 6, 2, 5)
    path = tmp_path / "out.h5"
    write_all(path, batch, batch.chunks(3), 3)
    with pytest.raises(StoreError, match=r"out\.h5 exists; use overwrite=True or resume=True"):
        create(path, batch, 3)
    with pytest.raises(StoreError, match=r"out\.h5: the run is already complete"):
        StoreWriter.resume(path)
    with pytest.raises(StoreError, match="does not exist"):
        create(tmp_path / "nowhere" / "out.h5", batch, 3)

    text = tmp_path / "notes.h5"
    text.write_text("not a store\n")
    with pytest.raises(StoreError, match=r"notes\.h5: not an HDF5 file"):
        open_results(text)
    with pytest.raises(StoreError, match=r"gone\.h5: no such results file"):
        open_results(tmp_path / "gone.h5")

    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.create_dataset("x", data=[1.0])
    for opener in (open_results, StoreWriter.resume):
        with pytest.raises(StoreError, match=r"other\.h5: not an srtfs results store"):
            opener(other)

    newer = tmp_path / "newer.h5"
    create(newer, batch, 3).close()
    with h5py.File(newer, "r+") as f:
        f.attrs["format_version"] = FORMAT_VERSION + 1
    for opener in (open_results, StoreWriter.resume):
        with pytest.raises(StoreError, match=rf"newer\.h5: format version {FORMAT_VERSION + 1} is newer"):
            opener(newer)


def test_write_chunk_rejects_bad_chunks(tmp_path):
    batch = Batch(2, 10, 3, 6)
    with create(tmp_path / "bad.h5", batch, 5) as writer:
        good = batch.chunk(0, np.arange(5))
        writer.write_chunk(good)
        with pytest.raises(ValueError, match="already merged"):
            writer.write_chunk(good)
        late = batch.chunk(1, np.arange(5, 10))
        late.output_dt_s = 0.05
        with pytest.raises(ValueError, match="output_dt_s"):
            writer.write_chunk(late)
        with pytest.raises(ValueError, match="not flown yet"):
            writer.finalize(complete=True)


def test_scattered_flight_indices(tmp_path):
    """Chunks of scattered flights (a resumed run's leftovers): bulk writes, not slice runs."""
    batch = Batch(9, 200, 150, 20)
    chunks = batch.chunks(50, np.array([3, 1, 0, 2]), np.random.default_rng(4))
    assert len(np.flatnonzero(np.diff(np.sort(chunks[0].flights)) != 1)) > 8
    assert len(np.flatnonzero(np.diff(np.sort(chunks[0].kept_rows)) != 1)) > 8
    write_all(tmp_path / "scattered.h5", batch, chunks, 50)
    check_round_trip(tmp_path / "scattered.h5", batch)


def test_a_killed_writers_skeleton_is_removed_by_the_next_writer(tmp_path):
    """A writer killed while writing its skeleton leaves `.OUT.h5.partial-PID` beside the
    store; the next writer of that store (which holds the lock, so no live writer owns one)
    deletes it, and leaves other stores' files alone (a name with glob characters included)."""
    batch = Batch(1, 6, 2, 5)
    path = tmp_path / "out[1].h5"
    stale = [tmp_path / ".out[1].h5.partial-4242", tmp_path / ".out[1].h5.partial-1"]
    others = [tmp_path / ".out1.h5.partial-4242", tmp_path / ".other.h5.partial-4242"]
    for p in stale + others:
        p.write_bytes(b"half a skeleton")
    create(path, batch, 3).close()
    assert [p.exists() for p in stale] == [False, False]
    assert [p.exists() for p in others] == [True, True]
    assert not list(tmp_path.glob(".out[[]1].h5.partial-*"))


def test_a_store_being_written_is_said_to_be_so_not_damaged(tmp_path):
    # a reader meeting the writer's HDF5 lock must not advise flying the store again
    import subprocess
    import sys

    path = tmp_path / "live.h5"
    create(path, Batch(1, 6, 2, 5), 3).close()
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time, h5py; from srtfs.store.lock import OutputLock\n"
         f"lock = OutputLock({str(path)!r}).acquire(); f = h5py.File({str(path)!r}, 'r+')\n"
         "print('held', flush=True); time.sleep(60)"],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(StoreError, match="an srtfs run is writing this store now") as info:
            open_results(path)
        assert "overwrite" not in str(info.value) and "damaged" not in str(info.value)
        (tmp_path / "sub").mkdir()
        (tmp_path / "sub" / "link.h5").symlink_to(path)  # a reader through a link sees it too
        with pytest.raises(StoreError, match="an srtfs run is writing this store now"):
            open_results(tmp_path / "sub" / "link.h5")
    finally:
        holder.kill()
        holder.wait()
    assert np.asarray(open_results(path).status).shape == (6,)  # once it has ended: readable
