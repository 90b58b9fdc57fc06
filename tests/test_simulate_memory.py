"""``srtfs.simulate`` holds small batches' stores in memory: the results equal the file's."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
import yaml

import mckit
import srtfs
import weatherkit as wk
from srtfs import runner
from srtfs.config import load_config_text
from srtfs.store.memory import MemoryFile

ROOT = pathlib.Path(__file__).resolve().parents[1]
TINY = pathlib.Path(__file__).parent / "data" / "tiny.yaml"


def _same(a, b, where: str) -> None:
    """Equal values, types, dtypes and (for dicts) key order."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), where
        for key in a:
            _same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, where
        assert a.tobytes() == b.tobytes(), where  # NaNs and signed zeros included
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), where
    else:
        assert type(a) is type(b) and a == b, f"{where}: {a!r} != {b!r}"


def _compare(mem, disk) -> None:
    where = ("created", "store_id", "store_folder")  # (when, which store, and in which folder)
    attrs = {k: v for k, v in disk.attrs.items() if k not in where}
    _same({k: v for k, v in mem.attrs.items() if k not in where}, attrs, "attrs")
    for name in ("status", "events", "params", "units", "time_s", "history", "convergence",
                 "bodies", "design", "site", "flights", "seed", "complete"):
        _same(getattr(mem, name), getattr(disk, name), name)
    for body in disk.bodies:
        m, d = mem.body(body), disk.body(body)
        for name in ("status", "events", "units", "time_s", "history"):
            _same(getattr(m, name), getattr(d, name), f"{body}.{name}")
        assert list(m.trajectories) == list(d.trajectories)
        for var, arr in d.trajectories.items():
            assert (m.trajectories[var].shape, m.trajectories[var].units) == (arr.shape, arr.units)
            _same(m.trajectory(var), d.trajectory(var), f"{body}.trajectories[{var}]")
            _same(m.trajectories[var][1:3, 5:9], arr[1:3, 5:9], f"{body} slice of {var}")


def _both(cfg, flights: int, tmp_path: pathlib.Path, seed: int = 3, workers: int = 1):
    """The batch from ``srtfs.simulate`` (in memory) and from ``srtfs.run`` into a file."""
    assert runner._fits_in_memory(cfg, flights)
    mem = srtfs.simulate(cfg, flights=flights, seed=seed, workers=workers)
    disk = srtfs.open_results(srtfs.run(cfg, tmp_path / "disk.h5", flights=flights, seed=seed,
                                        workers=workers))
    return mem, disk


def _config(data: dict, tmp_path: pathlib.Path, base: pathlib.Path):
    return load_config_text(yaml.safe_dump(data), base_dir=base, source_name=str(tmp_path / "c.yaml"))


def test_memory_results_equal_the_store_file(tmp_path):
    """Dispersions, per-step noise, gusts, failures drawn per flight; several chunks, a
    kept-trajectory count below the flights."""
    data = yaml.safe_load(mckit.SMALL.read_text(encoding="utf-8"))
    data["simulation"].update(chunk_size=4, keep_trajectories=5)
    data["recovery"][0]["failure_probability"] = 0.3
    cfg = _config(data, tmp_path, mckit.SMALL.parent)
    mem, disk = _both(cfg, 11, tmp_path)
    assert "recovery.drogue.failed" in disk.params
    assert str(mem.path).startswith("<memory>") and not pathlib.Path(mem.path).exists()
    assert mem.trajectories["altitude_agl_m"]._source is not None
    _compare(mem, disk)
    mem.verify()  # nothing to check in memory
    assert mem.config.resolved_yaml() == disk.config.resolved_yaml()


def test_memory_results_equal_for_the_example_two_threads(tmp_path):
    cfg = srtfs.load_config(ROOT / "configs" / "example.yaml")
    _compare(*_both(cfg, 6, tmp_path, workers=2))


def test_memory_results_equal_for_two_stages(tmp_path):
    cfg = srtfs.load_config(ROOT / "configs" / "two_stage.yaml")
    mem, disk = _both(cfg, 3, tmp_path)
    assert len(disk.bodies) == 2
    _compare(mem, disk)


def test_memory_results_equal_for_a_sobol_design(tmp_path):
    data = yaml.safe_load(TINY.read_text(encoding="utf-8"))
    data["uncertainty"]["design"] = "sobol"
    cfg = _config(data, tmp_path, TINY.parent)
    mem, disk = _both(cfg, 12, tmp_path)
    assert mem.design == "sobol"
    _compare(mem, disk)


def test_memory_results_equal_when_every_flight_fails(tmp_path):
    data = yaml.safe_load(TINY.read_text(encoding="utf-8"))
    data.pop("uncertainty")
    data["rocket"]["dry_mass"] = "500 kg"  # far too heavy to leave the rail
    cfg = _config(data, tmp_path, TINY.parent)
    with pytest.warns(srtfs.errors.FlightsFailedWarning) as said:  # each way says so
        mem, disk = _both(cfg, 2, tmp_path)
    assert len(said) == 2 and not disk.ok.any()
    _compare(mem, disk)
    memory, stored = (str(w.message) for w in said)
    assert memory.startswith(f"srtfs.simulate (config {cfg.name}): every flight failed"), memory
    assert "<memory>" not in memory and stored.startswith(f"{tmp_path / 'disk.h5'}: "), stored


def test_a_large_batch_that_fails_names_the_call_not_its_temporary_store(tmp_path, monkeypatch):
    data = yaml.safe_load(TINY.read_text(encoding="utf-8"))
    data.pop("uncertainty")
    data["rocket"]["dry_mass"] = "500 kg"  # far too heavy to leave the rail
    cfg = _config(data, tmp_path, TINY.parent)
    monkeypatch.setattr(runner, "MEMORY_STORE_MAX_BYTES", 0)
    with pytest.warns(srtfs.errors.FlightsFailedWarning) as said:
        res = srtfs.simulate(cfg, flights=2, seed=1)
    res.close()
    assert [str(w.message).split(":")[0] for w in said] == [f"srtfs.simulate (config {cfg.name})"]


def test_memory_results_equal_with_per_flight_weather(tmp_path):
    kw = dict(members=range(3), member_speed=lambda m: 2.0 + 3.0 * m, speed_unit="m/s")
    wk.write_json(tmp_path / "ens.json", wk.open_meteo(wk.hours(), **kw))
    data = yaml.safe_load(TINY.read_text(encoding="utf-8"))
    data.pop("uncertainty")
    data["atmosphere"] = {"model": "forecast", "file": str(tmp_path / "ens.json"),
                          "time": ["2026-06-20T01:00Z", "2026-06-20T04:00Z"], "member": "all"}
    cfg = _config(data, tmp_path, TINY.parent)
    assert cfg.atmosphere.per_flight_weather
    _compare(*_both(cfg, 5, tmp_path))


def test_large_batches_keep_a_temporary_store(monkeypatch):
    cfg = mckit.config()
    monkeypatch.setattr(runner, "MEMORY_STORE_MAX_BYTES", 0)
    assert not runner._fits_in_memory(cfg, 2)
    res = srtfs.simulate(cfg, flights=2, seed=1)
    try:
        assert pathlib.Path(res.path).is_file()
    finally:
        res.close()
    assert not pathlib.Path(res.path).exists()


def test_memory_file_reads_copies_and_grows_with_its_fill_value():
    f = MemoryFile("<memory>/x.h5")
    ds = f.create_dataset("a/b", shape=(2, 0), maxshape=(2, None), dtype="f4",
                          fillvalue=np.float32(np.nan), compression="gzip")
    ds.resize((2, 3))
    ds[0, :2] = [1.0, 2.0]
    got = ds[()]
    got[0, 0] = 9.0
    assert ds[0, 0] == 1.0 and np.isnan(ds[1, 2]) and ds.dtype == np.float32
    assert "a/b" in f and "a/c" not in f and list(f) == ["a"] and f["a"].name == "/a"
    f.create_group("a/c")
    assert list(f["a"]) == ["b", "c"]
    f["a"].move("b", "z")
    assert list(f["a"]) == ["c", "z"]
    del f["a/z"]
    assert list(f["a"]) == ["c"]
    with pytest.raises(ValueError):
        f.create_group("a/c")


# numpy's indexing on the kept trajectories, the same in memory and from a file (h5py's own
# refused reversed, unsorted and repeated rows and a second index array)
INDEXES = [np.s_[::-1], np.s_[[4, 0, 2]], np.s_[[1, 1]], np.s_[np.array([-1, 0])], np.s_[[0, 1], [2, 3]],
           np.s_[None], np.s_[-1], np.s_[2, 5:10], np.s_[..., 3], np.s_[np.array([True, False] * 5)],
           np.s_[()], np.s_[1:8:3, ::2], np.s_[[]], np.s_[np.int64(3)], np.s_[:, [5, 1]], np.s_[3, ::-1],
           np.s_[[2, 3], 4], np.s_[::-2, [1, 2]]]


def test_trajectories_index_as_numpy_from_a_file_too(tmp_path):
    cfg = mckit.config(flights=10, keep_trajectories="all")
    memory = srtfs.simulate(cfg, flights=10, seed=3)
    stored = srtfs.open_results(srtfs.run(cfg, tmp_path / "s.h5", flights=10, seed=3, workers=1))
    a, b = memory.trajectories["altitude_agl_m"], stored.trajectories["altitude_agl_m"]
    plain = np.asarray(a)
    for key in INDEXES:
        np.testing.assert_array_equal(b[key], plain[key], err_msg=str(key))
        assert b[key].shape == plain[key].shape == a[key].shape, key
    for key in (np.s_[-11], np.s_[10], np.s_[[0, 12]]):  # numpy's own error, with the right index
        with pytest.raises(IndexError, match="out of bounds for axis 0 with size 10"):
            b[key]


def test_a_batch_of_many_flights_is_not_held_in_memory():
    # 1e9 flights keep 2 trajectories but 30 events each: 240 GB, not a memory store (numpy's
    # MemoryError, or the kernel's OOM killer, came before the run's size check)
    cfg = mckit.config(keep_trajectories=2)
    assert runner._fits_in_memory(cfg, 1000)
    assert not runner._fits_in_memory(cfg, 10**9)


def test_an_interrupted_simulate_on_disk_points_at_no_store(monkeypatch):
    # a batch too big for memory flies into a temporary store, removed when the run fails: its
    # error must not send the user to `srtfs run -o <that store> --resume`
    import glob
    import tempfile

    monkeypatch.setattr(runner, "MEMORY_STORE_MAX_BYTES", 0)
    made = set(glob.glob(f"{tempfile.gettempdir()}/srtfs-*"))

    def interrupted(cfg, out, **kwargs):
        raise srtfs.errors.RunError(f"interrupted: 0 of 5 flights are saved in {out}; `srtfs run -o {out} "
                                    "--resume` flies the rest")

    monkeypatch.setattr(runner, "run", interrupted)
    with pytest.raises(srtfs.errors.RunError) as info:
        runner.simulate(mckit.SMALL, flights=5)
    assert str(info.value) == "interrupted: 0 of 5 flights were flown (srtfs.simulate keeps no store to resume)"
    assert set(glob.glob(f"{tempfile.gettempdir()}/srtfs-*")) == made
