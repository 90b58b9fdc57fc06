"""A chunk index that lost entries of written chunks (its B-tree node's entry count zeroed) read
as fill values, NaN, without an error: the store is named damaged, exit 2, naming the dataset
and flights, and `--resume` flies them again; an interrupted store's unwritten chunks are not
damage (docs/store.md)."""

from __future__ import annotations

import pathlib

import h5py
import numpy as np
import pytest
import yaml

import srtfs
from clikit import TINY, assert_contract, cli
from srtfs.errors import StoreError
from srtfs.store import writer as store_writer

FLIGHTS, CHUNK = 12, 4  # three HDF5 chunks per per-flight dataset, in one B-tree leaf


@pytest.fixture(scope="module")
def config(tmp_path_factory) -> pathlib.Path:
    data = yaml.safe_load(TINY.read_text())
    data["simulation"]["chunk_size"] = CHUNK
    path = tmp_path_factory.mktemp("index") / "c.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def store(config) -> pathlib.Path:
    out = config.with_name("s.h5")
    rc, _, err = cli("run", config, "-o", out, "--flights", FLIGHTS, "--workers", 1, "--quiet")
    assert rc == 0, err
    return out


def leaf(path: pathlib.Path, name: str) -> tuple[int, int]:
    """The file offset of the (version 1) B-tree leaf holding every chunk of dataset ``name``, and
    its entry count (file format spec, III.A.1: "TREE", node type 1 = chunks, level 0, entries
    used (2 bytes), two sibling addresses, then key (size, filter mask, 2 x 8-byte offsets) and
    child address pairs)."""
    with h5py.File(path, "r") as f:
        ds = f[name]
        chunks = {ds.id.get_chunk_info(i).byte_offset for i in range(ds.id.get_num_chunks())}
    data = path.read_bytes()
    at = data.find(b"TREE")
    while at != -1:
        kind, level, used = data[at + 4], data[at + 5], int.from_bytes(data[at + 6:at + 8], "little")
        children = {int.from_bytes(data[p + 24:p + 32], "little") for p in range(at + 24, at + 24 + 32 * used, 32)}
        if kind == 1 and level == 0 and children == chunks:
            return at, used
        at = data.find(b"TREE", at + 1)
    raise AssertionError(f"no B-tree leaf holds the chunks of {name}")


def with_entries(store: pathlib.Path, out: pathlib.Path, name: str, entries: int) -> pathlib.Path:
    """A copy of ``store`` whose chunk index of ``name`` keeps its first ``entries`` chunks."""
    at, used = leaf(store, name)
    assert used == FLIGHTS // CHUNK and entries < used
    data = bytearray(store.read_bytes())
    data[at + 6:at + 8] = entries.to_bytes(2, "little")
    out.write_bytes(bytes(data))
    with h5py.File(out, "r") as f:  # what HDF5 makes of it: no error, fill values
        assert f[name].id.get_num_chunks() == entries
        assert np.isnan(f[name][entries * CHUNK:]).all()
    return out


@pytest.mark.parametrize(("name", "entries", "flights"), [
    ("events/apogee_agl_m", 0, "0-3, 4-7, 8-11"), ("events/landing_east_m", 2, "8-11"),
    ("params/rocket.dry_mass", 1, "4-7, 8-11")])
def test_a_chunk_index_that_lost_written_chunks_is_named(store, tmp_path, name, entries, flights):
    # `srtfs stats` showed the other flights' apogee (or a landing zone without the lost flights,
    # "—" for all of them lost) with exit 0
    out = with_entries(store, tmp_path / "d.h5", name, entries)
    rc, _, err = cli("stats", out)
    assert_contract(rc, err)
    assert rc == 2 and err.strip() == (f"error: damaged store: {out}: the chunk index of {name} has lost "
                                       f"written chunks (flights {flights} would read as NaN); "
                                       f"`srtfs run -o {out} --resume` repairs it"), err
    with pytest.raises(StoreError, match=f"the chunk index of {name} has lost"):
        srtfs.open_results(out)


def test_a_resume_flies_the_lost_chunks_again(store, tmp_path):
    out = with_entries(store, tmp_path / "d.h5", "events/apogee_agl_m", 1)
    rc, _, err = cli("run", "-o", out, "--resume", "--workers", 1, "--quiet")
    assert rc == 0, err
    res, ref = srtfs.open_results(out), srtfs.open_results(store)
    np.testing.assert_array_equal(res.status, ref.status)
    for key in ("apogee_agl_m", "landing_east_m"):  # the same seed: the same flights again
        np.testing.assert_array_equal(res.events[key], ref.events[key])
    assert np.isfinite(res.events["apogee_agl_m"]).all()


def test_an_interrupted_store_is_not_damaged(config, tmp_path, monkeypatch):
    # chunks not flown yet are in no chunk index: a partial store is read and resumed as before
    write_chunk, calls = store_writer.StoreWriter.write_chunk, []

    def interrupted_at_the_third(self, chunk):
        calls.append(chunk.chunk)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return write_chunk(self, chunk)

    monkeypatch.setattr(store_writer.StoreWriter, "write_chunk", interrupted_at_the_third)
    out = tmp_path / "p.h5"
    rc, _, err = cli("run", config, "-o", out, "--flights", FLIGHTS, "--workers", 1, "--quiet")
    assert rc in (1, 130), err
    monkeypatch.undo()
    with h5py.File(out, "r") as f:
        assert f["events/apogee_agl_m"].id.get_num_chunks() == 2  # one chunk legitimately absent
    res = srtfs.open_results(out)
    assert (res.status != -1).sum() == 2 * CHUNK and not res.attrs["complete"]
    rc, _, err = cli("stats", out)
    assert rc == 0, err
    rc, _, err = cli("run", "-o", out, "--resume", "--workers", 1, "--quiet")
    assert rc == 0, err
    assert (srtfs.open_results(out).status != -1).all()
