"""A store whose HDF5 global heap (its string attributes) is damaged so that libhdf5 would read
it forever: every reader names it in one line, exit 2, instead of hanging (docs/store.md)."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import h5py
import pytest

import srtfs
from clikit import TINY, assert_contract, cli, errors, tiny_store
from srtfs.errors import StoreError
from srtfs.formats import heaps

CLI = [sys.executable, "-c", "import sys; from srtfs.cli import main; sys.exit(main(sys.argv[1:]))"]
HANG_S = 60  # far beyond a command on a 3-flight store (about 2 s): a hang fails, not waits


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> pathlib.Path:
    return tiny_store(tmp_path_factory.mktemp("heaps"))


def collections(data: bytes) -> list[tuple[int, list[tuple[int, int, int]]]]:
    """Every global heap collection of an HDF5 file's bytes (file format spec, III.E, 8-byte
    lengths): its offset and its objects' (offset, heap index, size), up to the free space."""
    found, at = [], data.find(b"GCOL\x01")
    while at != -1:
        end, p, objects = at + int.from_bytes(data[at + 8:at + 16], "little"), at + 16, []
        while p + 16 <= end:
            index, size = int.from_bytes(data[p:p + 2], "little"), int.from_bytes(data[p + 8:p + 16], "little")
            objects.append((p, index, size))
            if index == 0:  # the free space, always last
                break
            p += 16 + (size + 7) // 8 * 8
        found.append((at, objects))
        at = data.find(b"GCOL\x01", at + 1)
    return found


def zeroed_header(data: bytes) -> tuple[bytes, int]:
    """The first collection's first object header zeroed (index 0, size 0)."""
    at, objects = collections(data)[0]
    first = objects[0][0]
    return data[:first] + bytes(16) + data[first + 16:], at


def size_into_free_space(data: bytes) -> tuple[bytes, int]:
    """One byte flipped in the size of the object before a collection's free space, so that the
    next object header is read 32 bytes into the free space (zeros: index 0, size 0)."""
    for at, objects in collections(data):
        if len(objects) >= 2 and objects[-1][1] == 0 and objects[-1][2] >= 64:
            (p, _, size), (free, _, _) = objects[-2], objects[-1]
            bit = next(b for b in (0x20, 0x40, 0x80) if not size & b)
            assert data[free + bit:free + bit + 16] == bytes(16)  # the free space is zeros
            return data[:p + 8] + bytes([data[p + 8] ^ bit]) + data[p + 9:], at
    raise AssertionError("no collection with free space in the store")


def run(*args) -> tuple[int, str]:
    try:
        proc = subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True, timeout=HANG_S)
    except subprocess.TimeoutExpired:
        pytest.fail(f"srtfs {' '.join(map(str, args))} hung on a damaged global heap")
    return proc.returncode, proc.stderr


@pytest.mark.parametrize(("command", "damage"), [("stats", zeroed_header), ("stats", size_into_free_space),
                                               ("cep", zeroed_header), ("resume", size_into_free_space)])
def test_a_heap_libhdf5_would_read_forever_is_named(store, tmp_path, command, damage):
    # libhdf5 2.0 walks a collection by its objects' sizes and stands still on a size of 0:
    # `srtfs stats` (and every reader, and --resume) hung before the first line of output
    data, at = damage(store.read_bytes())
    out = tmp_path / "d.h5"
    out.write_bytes(data)
    args = ("run", "-o", out, "--resume", "--quiet", "--workers", 1) if command == "resume" else (command, out)
    rc, err = run(*args)
    assert_contract(rc, err)
    assert rc == 2 and err.startswith(f"error: damaged store: {out}: the heap of its string "
                                      f"attributes at byte {at:,} is damaged"), err
    assert "--overwrite" in err
    assert out.read_bytes() == data  # a refused resume changes no byte


def store_error_of(imports: str, call: str, path) -> subprocess.CompletedProcess:
    """``call(path)`` in a fresh interpreter, its StoreError printed; a hang fails the test."""
    code = (f"import sys\n{imports}\nfrom srtfs.errors import StoreError\ntry:\n    {call}(sys.argv[1])\n"
            "except StoreError as exc:\n    print(exc)")
    try:
        return subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True,
                              timeout=HANG_S)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{call} hung on a damaged global heap")


def test_the_python_api_raises_the_store_error(store, tmp_path):
    data, at = size_into_free_space(store.read_bytes())
    out = tmp_path / "d.h5"
    out.write_bytes(data)
    proc = store_error_of("import srtfs", "srtfs.open_results", out)
    assert proc.stdout.startswith(f"damaged store: {out}: the heap of its string attributes at "
                                  f"byte {at:,}"), proc.stdout + proc.stderr


def test_the_walk_follows_libhdf5(store):
    # a collection of 4096 bytes, 8-byte lengths: object headers (index, size) at given offsets
    def collection(*headers: tuple[int, int, int]) -> bytes:
        data = bytearray(4096)
        data[:16] = b"GCOL\x01" + bytes(3) + (4096).to_bytes(8, "little")
        for at, index, size in headers:
            data[at:at + 16] = index.to_bytes(2, "little") + bytes(6) + size.to_bytes(8, "little")
        return bytes(data)

    free = 4096 - 40  # after a 4-byte object (16 + 8 bytes) at byte 16
    assert not heaps.stalls(collection((16, 1, 4), (40, 0, free)))
    assert heaps.stalls(collection((16, 1, 4), (40, 0, 0)))  # a free space of size 0
    assert heaps.stalls(collection((16, 1, 4 + 64), (40, 0, free)))  # lands in the zeros
    assert not heaps.stalls(collection((16, 1, 5000), (40, 0, free)))  # off the end: an error
    assert not heaps.stalls(collection((16, 1, 4), (40, 0, free - 8)))  # 8 bytes left: free
    # every collection of an intact store walks to its end
    assert collections(store.read_bytes())
    assert heaps.stalled_collection(store, [(0, store.stat().st_size)]) is None


def test_a_file_is_walked_once_per_version(store, tmp_path, monkeypatch):
    out = tmp_path / "s.h5"
    out.write_bytes(store.read_bytes())
    walked = []
    real = heaps.stalled_collection
    monkeypatch.setattr(heaps, "stalled_collection", lambda *a: walked.append(a[0]) or real(*a))
    res = srtfs.open_results(out)
    res.trajectories["east_m"][0]
    res.verify()
    assert walked == [str(out)]
    out.write_bytes(size_into_free_space(store.read_bytes())[0])  # the file written again, later
    os.utime(out, ns=(out.stat().st_atime_ns, out.stat().st_mtime_ns + 10**9))
    with pytest.raises(StoreError, match="the heap of its string attributes"):
        res.trajectories["east_m"][0]
    assert len(walked) == 2


def test_a_chunk_index_giving_under_4_bytes_is_named_not_a_crash(store, tmp_path):
    # a chunk's size zeroed in its (version 1) B-tree key: libhdf5 2.0 checks a Fletcher-32 sum
    # before the chunk's buffer and dies of a segmentation fault (exit -11, no message)
    data = bytearray(store.read_bytes())
    with h5py.File(store, "r") as f:
        info = f["events/apogee_agl_m"].id.get_chunk_info(0)
    child = data.find(info.byte_offset.to_bytes(8, "little"))  # the child address after its key
    key = child - 24  # size (4), filter mask (4), the chunk's offset and the element's (2 x 8)
    assert int.from_bytes(data[key:key + 4], "little") == info.size
    data[key:key + 4] = bytes(4)
    out = tmp_path / "d.h5"
    out.write_bytes(bytes(data))
    rc, err = run("stats", out)
    assert_contract(rc, err)
    assert rc == 2 and err.startswith(f"error: damaged store: {out}: the chunk index of "
                                      "events/apogee_agl_m gives a chunk of under 4 bytes"), err


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> pathlib.Path:
    out = tmp_path_factory.mktemp("sweep") / "wind.h5"
    rc, _, err = cli("sweep", TINY, "--vary", "wind.speed=0,6", "--flights", 3, "-o", out, "--workers", 1,
                     "--json")
    assert rc == 0, err
    return out


@pytest.mark.parametrize("damage", [zeroed_header, size_into_free_space])
def test_a_sweep_file_whose_heap_libhdf5_would_read_forever_is_named(sweep_file, tmp_path, damage):
    # read_summary opened the sweep file with h5py alone: its first string (vary_keys) never came back
    import shutil

    data, at = damage(sweep_file.read_bytes())
    out = tmp_path / sweep_file.name
    out.write_bytes(data)
    shutil.copytree(sweep_file.with_name("wind_points"), tmp_path / "wind_points")
    proc = store_error_of("from srtfs.analysis.sweep import read_summary", "read_summary", out)
    said = (f"damaged sweep file: {out}: the heap of its string attributes at byte {at:,} is damaged "
            "(HDF5 would never finish reading it); the same `srtfs sweep` with --resume writes it again")
    assert proc.stdout.startswith(said), proc.stdout + proc.stderr
    rc, err = run("stats", out)  # a reader of stores given the sweep file: its own words, not a store's
    assert_contract(rc, err)
    assert rc == 2 and err.startswith(f"error: {said}"), err
    # what the message says mends it: the sweep resumed keeps its points and writes the file again
    rc, err = run("sweep", TINY, "--vary", "wind.speed=0,6", "--flights", 3, "-o", out, "--workers", 1,
                  "--resume", "--json")
    assert rc == 0, err
    from srtfs.analysis.sweep import read_summary

    assert read_summary(out)["points"] == read_summary(sweep_file)["points"]


@pytest.mark.parametrize(("kind", "model"), [("store", "forecast"), ("store", "sounding"),
                                             ("sweep", "forecast")])
def test_a_damaged_store_given_as_the_weather_file_is_named(store, sweep_file, tmp_path, kind, model):
    # the weather readers opened an HDF5 file with h5py alone to read its `format` attribute
    # (is it a results store?): a damaged heap there never came back. Laid out as a store or a
    # sweep file (its groups), it is refused as an intact one is: the wrong file for the weather
    from clikit import tiny_data, write_config

    source = store if kind == "store" else sweep_file
    said = {}
    for name, data in (("intact", source.read_bytes()), ("damaged", zeroed_header(source.read_bytes())[0])):
        out = tmp_path / name / "weather.h5"
        out.parent.mkdir()
        out.write_bytes(data)
        rc, err = run("weather", out, "--at", "40,-105")
        assert_contract(rc, err)
        assert rc == 2, err
        config = tiny_data()
        config["atmosphere"] = {"model": model, "file": str(out)}
        if model == "forecast":
            config["atmosphere"]["time"] = "2026-06-20T14:00Z"
        rc, check_err = run("check", write_config(out.parent, config))
        assert_contract(rc, check_err)
        assert rc == 2 and len(errors(check_err)) == 1, check_err
        said[name] = (err.replace(str(out.parent), "<dir>"), check_err.replace(str(out.parent), "<dir>"))
    assert said["damaged"] == said["intact"]
    assert "is an srtfs results store, not a weather file" in said["damaged"][0]


def test_a_damaged_heap_in_a_netcdf_forecast_is_named_as_the_forecast_s(tmp_path):
    # an HDF5 file laid out as neither a store nor a sweep file (a netCDF-4 forecast): its own
    # file named, not "fly it again"
    with h5py.File(tmp_path / "g.nc", "w") as f:
        f.attrs["title"] = "a forecast"
        f.attrs["history"] = "downloaded"
        f.create_dataset("t", data=[1.0, 2.0])
    data, at = zeroed_header((tmp_path / "g.nc").read_bytes())
    out = tmp_path / "f.nc"
    out.write_bytes(data)
    rc, err = run("weather", out, "--at", "40,-105")
    assert_contract(rc, err)
    assert rc == 2 and err.startswith(f"error: {out}: the heap of its string attributes at byte {at:,} "
                                      "is damaged"), err
    assert "srtfs run" not in err, err
