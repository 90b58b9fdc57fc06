"""A disk that fills during a run: the run stops with one line (exit 1) before the write that
would leave the store unreadable, or right after a write the disk refused; the flights saved
stay readable and a resume completes the store as one go would have written it."""

from __future__ import annotations

import collections
import pathlib

import numpy as np
import pytest

import srtfs
from srtfs.cli import main
from srtfs.config import load_config
from srtfs.errors import RunError
from srtfs.montecarlo import stops
from srtfs.runner import run
from srtfs.store import budget
from srtfs.store.writer import StoreWriter

TINY = pathlib.Path(__file__).parent / "data" / "tiny.yaml"
FLIGHTS, CHUNK = 60, 20


def config():
    cfg = load_config(TINY)
    cfg.simulation.chunk_size = CHUNK
    return cfg


def same(a, b):
    ra, rb = srtfs.open_results(a), srtfs.open_results(b)
    np.testing.assert_array_equal(ra.status, rb.status)
    for name, values in ra.events.items():
        np.testing.assert_array_equal(values, rb.events[name])
    for name, values in ra.params.items():
        np.testing.assert_array_equal(values, rb.params[name])


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    return run(config(), tmp_path_factory.mktemp("ref") / "ref.h5", flights=FLIGHTS, workers=1)


def test_a_disk_too_full_for_the_next_chunk_stops_the_run_before_it(tmp_path, monkeypatch, reference):
    usage = collections.namedtuple("usage", "total used free")
    calls = {"n": 0}
    real = budget.shutil.disk_usage

    def filling(path):  # room for the start's estimate and two chunks, then a full disk
        calls["n"] += 1
        return usage(10**9, 0, 10**9 if calls["n"] <= 3 else 1000)
    monkeypatch.setattr(budget.shutil, "disk_usage", filling)
    out = tmp_path / "full.h5"
    with pytest.raises(RunError, match=r"has 1.0 kB free, too little for the next chunk.*40 of 60 flights are saved"):
        run(config(), out, flights=FLIGHTS, workers=1)
    assert int(np.sum(srtfs.open_results(out).status >= 0)) == 40  # readable, what it saved
    monkeypatch.setattr(budget.shutil, "disk_usage", real)
    run(None, out, resume=True, workers=1)
    same(reference, out)


def test_a_write_the_disk_refuses_stops_the_run_in_one_line(tmp_path, monkeypatch, capsys, reference):
    real = StoreWriter.write_chunk
    calls = {"n": 0}

    def refusing(self, chunk):
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("Unable to synchronously flush file (file write failed: errno = 28)")
        return real(self, chunk)
    monkeypatch.setattr(StoreWriter, "write_chunk", refusing)
    out = tmp_path / "refused.h5"
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY.read_text().replace("max_time: 200 s}", f"max_time: 200 s, chunk_size: {CHUNK}}}"))
    monkeypatch.setattr("os._exit", lambda code: (_ for _ in ()).throw(SystemExit(code)))  # (the CLI's exit)
    with pytest.raises(SystemExit) as info:
        main(["run", str(path), "-o", str(out), "--flights", str(FLIGHTS), "--workers", "1", "-q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert info.value.code == 1 and err[-1].startswith("error: writing the store failed (Unable to synchronously")
    assert "20 of 60 flights are saved" in err[-1] and "--resume" in err[-1]
    monkeypatch.setattr(StoreWriter, "write_chunk", real)
    assert main(["run", "-o", str(out), "--resume", "-q", "--workers", "1"]) == 0
    same(reference, out)


def test_a_stop_whose_interrupt_was_swallowed_still_stops_the_run(tmp_path, reference):
    # a KeyboardInterrupt raised inside a garbage-collector callback is only printed; the stop
    # flag the CLI's signal handler sets stops the run after the chunk it is writing

    def swallowed(progress):
        stops.stop_requested.set()  # (as the handler does; its raise lost)

    out = tmp_path / "stopped.h5"
    with pytest.raises(RunError, match=r"interrupted: 20 of 60 flights are saved"):
        run(config(), out, flights=FLIGHTS, workers=1, on_progress=swallowed)
    run(None, out, resume=True, workers=1)
    same(reference, out)


def test_a_file_size_limit_stops_the_run_before_hdf5_meets_it(tmp_path):
    # `ulimit -f`: a write past it fails (Python ignores SIGXFSZ), and HDF5 crashed on it with a
    # segmentation fault (exit 139, nothing said); the room check counts the limit as the disk
    import resource
    import subprocess
    import sys

    out = tmp_path / "s.h5"
    limit = 300_000  # bytes: the store's first records fit, its first chunk of trajectories not

    def limited():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    proc = subprocess.run([sys.executable, "-c", "import sys; from srtfs.cli import main; "
                           "sys.exit(main(sys.argv[1:]))", "run", str(TINY), "--flights", str(FLIGHTS),
                           "-o", str(out), "--workers", "1", "-q"],
                          capture_output=True, text=True, timeout=300, preexec_fn=limited)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "the file-size limit of this process (ulimit -f)" in lines[0], proc.stderr
    assert "--resume" in lines[0]
    assert srtfs.open_results(out).flights == FLIGHTS  # readable: nothing half written


def test_a_disk_the_max_time_bound_overfills_is_sized_by_a_pilot(tmp_path, monkeypatch):
    # tiny lands in ≈ 40 s of its 200 s max_time: a disk between the two estimates takes the run
    from srtfs.montecarlo.chunk import pilot_samples

    cfg = config()
    cfg.simulation.keep_trajectories = FLIGHTS
    sim = cfg.simulation
    bound = budget.samples_bound(sim.max_time, sim.output_dt)
    pilot, mean = pilot_samples(cfg, sim.seed, FLIGHTS, bound)
    assert mean <= pilot < bound / 2
    params = len(cfg.uncertainty.dispersions)
    crude = budget.estimate(FLIGHTS, FLIGHTS, bound, params, CHUNK).disk_bytes
    measured = budget.estimate(FLIGHTS, FLIGHTS, pilot, params, CHUNK, mean_samples=mean).disk_bytes
    usage = collections.namedtuple("usage", "total used free")
    free = {"bytes": int((crude * measured) ** 0.5)}
    monkeypatch.setattr(budget.shutil, "disk_usage", lambda path: usage(10**12, 0, free["bytes"]))
    out = run(cfg, tmp_path / "fits.h5", flights=FLIGHTS, workers=1)
    res = srtfs.open_results(out)
    assert np.all(res.status == 0)
    flying = np.isfinite(np.asarray(res.trajectory("altitude_agl_m"))).any(axis=0)
    assert np.flatnonzero(flying)[-1] + 1 <= pilot  # the quarter's headroom covered every flight
    free["bytes"] = int(measured * 0.9)  # too little even for the pilot's estimate: refused, nothing written
    with pytest.raises(srtfs.errors.InputError, match=r"kept trajectories of about \d+ samples.*raise output_dt"):
        run(cfg, tmp_path / "small.h5", flights=FLIGHTS, workers=1)
    assert not (tmp_path / "small.h5").exists()
    # too little even for one chunk's room: --force would not help, the chunk size would
    room = budget.estimate(FLIGHTS, FLIGHTS, pilot, params, CHUNK, mean_samples=mean).chunk_room_bytes
    free["bytes"] = int(room * 0.9)
    with pytest.raises(srtfs.errors.InputError, match=r"each chunk needs about .* free as it is written: lower "
                                                      r"simulation.chunk_size"):
        run(cfg, tmp_path / "small.h5", flights=FLIGHTS, workers=1)
    # ... and --force is refused there too, before anything is written (it left a 0-flight store)
    with pytest.raises(srtfs.errors.InputError, match=r"simulation.chunk_size.*\(force=True cannot help\)"):
        run(cfg, tmp_path / "small.h5", flights=FLIGHTS, workers=1, force=True)
    assert not (tmp_path / "small.h5").exists()
    free["bytes"] = int(measured * 0.9)  # the whole store does not fit, one chunk does: --force flies
    out = run(cfg, tmp_path / "forced.h5", flights=FLIGHTS, workers=1, force=True)
    assert np.all(srtfs.open_results(out).status == 0)


def test_a_disk_too_full_for_the_lock_file_is_an_input_error(tmp_path, monkeypatch):
    # the first byte a run writes is its lock's PID: a full disk there was an internal error
    # (exit 1) that left an empty lock file behind
    import errno
    import os

    from srtfs.store import lock

    def full(fd, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(lock.os, "write", full)
    with pytest.raises(srtfs.errors.InputError, match=r"cannot lock the output \(No space left on device"):
        run(config(), tmp_path / "s.h5", flights=2, workers=1)
    assert os.listdir(tmp_path) == []
