"""An interrupted `srtfs run` leaves a readable store; `--resume` completes it to the very store an
uninterrupted run writes (SPEC §3), byte for byte, /history included (chunk-order merge)."""

from __future__ import annotations

import hashlib
import json
import pathlib
import signal
import subprocess
import sys

import numpy as np
import pytest
import yaml

import srtfs
from mckit import SMALL, datasets
from srtfs.cli import main
from srtfs.config import load_config
from srtfs.config.paths import input_digests
from srtfs.errors import InputError
from srtfs.store import StoreWriter

# enough chunks that a run is still flying when the test interrupts it after its first progress
# line (a chunk of the small rocket flies in milliseconds with the compiled kernel)
FLIGHTS, CHUNK = 400, 5
CLI = [sys.executable, "-c", "import sys; from srtfs.cli import main; sys.exit(main(sys.argv[1:]))"]


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """The config file and the store of an uninterrupted run."""
    folder = tmp_path_factory.mktemp("resume")
    data = yaml.safe_load(SMALL.read_text())
    data["simulation"].update(flights=FLIGHTS, chunk_size=CHUNK)
    cfg_path = folder / "small.yaml"
    cfg_path.write_text(yaml.safe_dump(data))
    ref = srtfs.run(load_config(cfg_path), folder / "ref.h5", workers=1)
    return cfg_path, ref


def _sigint_default():
    # a suite started with SIGINT ignored (``nohup … &``) would hand that on to the run, and
    # Python keeps an inherited SIG_IGN: the run must take Ctrl-C as a user's terminal gives it
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(cfg_path, out, workers):
    return subprocess.Popen([*CLI, "run", str(cfg_path), "-o", str(out), "--workers", str(workers)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_sigint_default)


def wait_for_a_chunk(proc) -> str:
    """Block until the run reports its first finished chunk ('k/N flights ...' on stderr)."""
    line = proc.stderr.readline()
    assert f"/{FLIGHTS} flights" in line, line
    return line


def check_interrupted(out, ref, stderr: str, rc: int, reason: str) -> None:
    errors = [line for line in stderr.splitlines() if line.startswith("error:")]
    assert rc == 1, stderr
    assert len(errors) == 1 and reason in errors[0] and "--resume" in errors[0], stderr
    res, full = srtfs.open_results(out), srtfs.open_results(ref)
    assert not res.attrs["complete"]
    done = res.status == 0
    assert 0 < done.sum() < FLIGHTS and np.all(res.status[~done] == -1)
    assert np.all(done.reshape(-1, CHUNK).all(axis=1) | (~done).reshape(-1, CHUNK).all(axis=1))
    for name in ("apogee_agl_m", "landing_east_m"):  # the finished flights are kept as flown
        np.testing.assert_array_equal(res.events[name][done], full.events[name][done])
        assert np.all(np.isnan(res.events[name][~done]))


def resume_and_compare(cfg_path, out, ref, workers: int) -> None:
    """`srtfs run CONFIG -o OUT --resume` (in this process) completes the store to ``ref``."""
    argv = ["run", str(cfg_path), "-o", str(out), "--resume", "--workers", str(workers), "--quiet"]
    assert main(argv) == 0
    a, b = datasets(ref), datasets(out)
    assert a.keys() == b.keys() and "history/altitude_agl_m/mean" in a
    assert [k for k in a if a[k] != b[k]] == []
    assert srtfs.open_results(out).attrs["complete"]


@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_then_resume(setup, tmp_path, workers):
    cfg_path, ref = setup
    out = tmp_path / "run.h5"
    proc = start(cfg_path, out, workers)
    wait_for_a_chunk(proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    check_interrupted(out, ref, err, proc.returncode, "interrupted")
    resume_and_compare(cfg_path, out, ref, workers=3 - workers)


def test_killed_run_leaves_a_store_that_resumes(setup, tmp_path):
    # SIGKILL: no handler runs, so only what each chunk's write committed survives (local
    # workers are threads of this one process; a lost Dask worker is test_dask's concern)
    cfg_path, ref = setup
    out = tmp_path / "run.h5"
    proc = start(cfg_path, out, 2)
    wait_for_a_chunk(proc)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=120)
    res = srtfs.open_results(out)
    done = res.status == 0
    assert not res.attrs["complete"] and 0 < done.sum() <= FLIGHTS
    full = srtfs.open_results(ref)
    np.testing.assert_array_equal(res.events["apogee_agl_m"][done], full.events["apogee_agl_m"][done])
    resume_and_compare(cfg_path, out, ref, workers=1)


def test_resume_of_a_complete_store_is_refused(setup, capsys):
    cfg_path, ref = setup
    assert main(["run", str(cfg_path), "-o", str(ref), "--resume"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "already complete" in err and str(ref) in err


def test_resume_keeps_the_stored_seed(setup, tmp_path):
    cfg_path, _ = setup
    out = tmp_path / "part.h5"
    writer = StoreWriter.create(
        out, config_yaml=load_config(cfg_path).resolved_yaml(), seed=7, flights=FLIGHTS, keep_trajectories=0,
        param_names=[], site={"latitude_deg": 0.0, "longitude_deg": 0.0, "elevation_m": 0.0},
        output_dt_s=0.2, chunk_size=CHUNK)
    writer.close()
    with pytest.raises(InputError, match="stored seed"):
        srtfs.run(None, out, resume=True, seed=8)


def test_resume_of_a_missing_store(tmp_path, capsys):
    assert main(["run", "-o", str(tmp_path / "none.h5"), "--resume"]) == 2
    assert "no such results file" in capsys.readouterr().err


@pytest.mark.parametrize("stored", ["srtfs-kernel 1 (source 0123456789ab, numba 0.60.0)", None])
def test_resume_by_another_kernel_is_said_and_recorded(setup, tmp_path, capsys, stored):
    """A store begun by another kernel (an srtfs upgraded between the interruption and the
    resume) is completed, with one warning naming both kernels and the resuming one recorded in
    ``engine_resumed``; the same kernel resumes silently."""
    from srtfs.core._jit import engine_label

    cfg_path, _ = setup
    out = tmp_path / "part.h5"
    writer = StoreWriter.create(
        out, config_yaml=load_config(cfg_path).resolved_yaml(), seed=7, flights=2 * CHUNK, keep_trajectories=0,
        param_names=[], site={"latitude_deg": 0.0, "longitude_deg": 0.0, "elevation_m": 0.0},
        output_dt_s=0.2, chunk_size=CHUNK, attrs={"engine": stored or engine_label()})
    writer.close()
    # (not quiet where another kernel began it: a resume shows its progress and summary too)
    assert main(["run", "-o", str(out), "--resume", *([] if stored else ["--quiet"])]) == 0
    warned = [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning:")]
    attrs = srtfs.open_results(out).attrs
    assert attrs["complete"]
    if stored:
        assert len(warned) == 1 and stored in warned[0] and engine_label() in warned[0], warned
        assert attrs["engine"] == stored and attrs["engine_resumed"] == engine_label()
    else:
        assert warned == [] and "engine_resumed" not in attrs


def _empty_store(path, cfg_path, flights=10):
    """A store of ``cfg_path``'s config with no flight flown yet (an early interruption)."""
    StoreWriter.create(
        path, config_yaml=load_config(cfg_path).resolved_yaml(), seed=7, flights=flights, keep_trajectories=0,
        param_names=[], site={"latitude_deg": 0.0, "longitude_deg": 0.0, "elevation_m": 0.0},
        output_dt_s=0.2, chunk_size=CHUNK).close()
    return path


def test_resume_with_another_config_says_it_flies_the_stored_one(setup, tmp_path, capsys):
    cfg_path, _ = setup
    out = _empty_store(tmp_path / "part.h5", cfg_path)
    other = tmp_path / "other.yaml"
    data = yaml.safe_load(cfg_path.read_text())
    data["rocket"]["dry_mass"] = "30 kg"
    other.write_text(yaml.safe_dump(data))
    assert main(["run", str(other), "-o", str(out), "--resume"]) == 0
    err = capsys.readouterr().err
    assert f"warning: {other} differs from the config {out} was started with; a resume flies the stored one" in err
    same = _empty_store(tmp_path / "same.h5", cfg_path)
    assert main(["run", str(cfg_path), "-o", str(same), "--resume"]) == 0
    assert "differs" not in capsys.readouterr().err


def test_a_motor_file_changed_before_the_resume_is_refused(tmp_path, capsys):
    # the store's first flights flew the file as it was: a resume with other thrust would mix
    # two motors in one store (620 of 2000 flights of the first, 5.8 km apogees of the second)
    import shutil

    folder = tmp_path / "c"
    shutil.copytree(pathlib.Path(__file__).resolve().parents[1] / "configs", folder)
    cfg_path = folder / "example.yaml"
    out = _empty_store(tmp_path / "part.h5", cfg_path, flights=4)
    writer = StoreWriter.resume(out)
    writer.set_attrs(input_digests=json.dumps(input_digests(load_config(cfg_path))))
    writer.close()
    motor = folder / "motors" / "N2500_example.eng"
    motor.write_text(motor.read_text().replace("\n", "\n; edited\n", 1))
    assert main(["run", "-o", str(out), "--resume", "-q"]) == 2
    err = capsys.readouterr().err
    assert f"{out}: {motor} changed since this store was begun" in err and "--overwrite" in err, err
    assert srtfs.open_results(out).flown.sum() == 0  # nothing flown, and no lock left behind
    assert not list(tmp_path.glob(".part.h5.lock"))


def test_a_store_records_the_digests_of_its_input_files(tmp_path):
    import shutil

    folder = tmp_path / "c"
    shutil.copytree(pathlib.Path(__file__).resolve().parents[1] / "configs", folder)
    cfg = load_config(folder / "example.yaml")
    out = srtfs.run(cfg, tmp_path / "s.h5", flights=2, workers=1)
    digests = json.loads(srtfs.open_results(out).attrs["input_digests"])
    motor = folder / "motors" / "N2500_example.eng"
    assert digests[str(motor)] == hashlib.sha256(motor.read_bytes()).hexdigest()
    assert str(folder / "aero" / "example_cd.csv") in digests


def test_resuming_a_store_hdf5_cannot_open_says_it_is_damaged(setup, tmp_path, capsys):
    # (the resume holds the store's lock itself: that is no other run writing it)
    _, ref = setup
    out = tmp_path / "trunc.h5"
    out.write_bytes(pathlib.Path(ref).read_bytes()[:2048])
    assert main(["run", "-o", str(out), "--resume", "-q"]) == 2
    err = capsys.readouterr().err
    assert f"damaged store: {out}: cannot be opened" in err and "--overwrite" in err, err
    size = pathlib.Path(ref).stat().st_size  # (HDF5 records the file's end in its superblock)
    assert f"(truncated: 2,048 of its {size:,} bytes are there)" in " ".join(err.split()), err
    assert "is writing" not in err and not (tmp_path / ".trunc.h5.lock").exists()


def test_a_project_folder_moved_whole_resumes(tmp_path):
    # the stored config names its motor and drag table by absolute paths: after the folder moved
    # (a laptop to a cluster's disk) they are found again beside the store, as they were, and
    # checked by their digests
    import shutil

    folder = tmp_path / "project"
    shutil.copytree(pathlib.Path(__file__).resolve().parents[1] / "configs", folder)
    data = yaml.safe_load((folder / "example.yaml").read_text())
    data["simulation"].update(flights=8, chunk_size=4)
    (folder / "example.yaml").write_text(yaml.safe_dump(data))

    def stop(progress):
        raise KeyboardInterrupt

    with pytest.raises(srtfs.errors.RunError, match="4 of 8 flights are saved"):
        srtfs.run(load_config(folder / "example.yaml"), folder / "part.h5", workers=1, on_progress=stop)
    moved = tmp_path / "elsewhere"
    shutil.move(folder, moved)
    assert main(["run", "-o", str(moved / "part.h5"), "--resume", "-q", "--workers", "1"]) == 0
    res = srtfs.open_results(moved / "part.h5")
    assert res.complete and (res.status == 0).all()
