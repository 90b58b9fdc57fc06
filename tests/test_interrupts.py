"""A Ctrl-C or SIGTERM at any moment of a command ends in one line and a documented exit code
(docs/errors.md): while the ``srtfs`` command starts (130), inside a command that reads a
store (130), and while a finished run's store is closed (1, the store complete)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

import srtfs
from mckit import SMALL
from srtfs.cli import main
from srtfs.store import writer as store_writer

# A console script named srtfs whose imports are stopped by a Ctrl-C 20 ms in (the imports of
# the command line take a few hundred milliseconds): what a user's early Ctrl-C meets.
STARTUP = """
import signal, sys
def stop(signum, frame):
    raise KeyboardInterrupt
signal.signal(signal.SIGALRM, stop)
signal.setitimer(signal.ITIMER_REAL, 0.02)
from srtfs.cli import main
signal.setitimer(signal.ITIMER_REAL, 0)
sys.exit(main())
"""


def errors(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("error:")]


def test_ctrl_c_while_the_command_starts(tmp_path):
    script = tmp_path / "srtfs"
    script.write_text(STARTUP)
    proc = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True,
                          timeout=120, env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.strip() == "error: interrupted", proc.stderr


def test_ctrl_c_while_imported_by_python_stays_a_keyboard_interrupt(tmp_path):
    script = tmp_path / "analysis.py"
    script.write_text(STARTUP.replace("sys.exit(main())", "print('imported')"))
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
    assert proc.returncode == -signal.SIGINT and "KeyboardInterrupt" in proc.stderr, proc.stderr


def test_ctrl_c_inside_a_reading_command(tmp_path, monkeypatch, capsys):
    store = srtfs.run(srtfs.load_config(SMALL), tmp_path / "s.h5", flights=4, workers=1)
    import srtfs.analysis.stats as stats

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(stats, "event_statistics", interrupted)
    rc = main(["stats", str(store)])
    err = capsys.readouterr().err
    assert rc == 130 and errors(err) == ["error: interrupted"], err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_while_the_finished_store_is_closed(tmp_path, monkeypatch, capsys, sig):
    finalize = store_writer.StoreWriter.finalize

    def signalled(self, complete):
        os.kill(os.getpid(), sig)  # held until the store is closed, then delivered
        return finalize(self, complete)

    monkeypatch.setattr(store_writer.StoreWriter, "finalize", signalled)
    previous = signal.getsignal(sig)
    out = tmp_path / "s.h5"
    rc = main(["run", str(SMALL), "--flights", "6", "-o", str(out), "--workers", "1", "-q"])
    assert signal.getsignal(sig) == previous
    err = capsys.readouterr().err
    assert rc == 1, err
    assert errors(err) == [f"error: interrupted as the run ended: all 6 flights are saved in {out}"], err
    res = srtfs.open_results(out)
    assert res.attrs["complete"] and (res.status == 0).all()


# A run whose first chunk takes a minute (the engine's first compile on a cold cache takes
# that long): a Ctrl-C 2 s in must end the process at once, not after the chunk.
SLOW_FIRST_CHUNK = """
import os, signal, sys, threading, time
import srtfs.montecarlo.executors as executors
fly = executors.fly_chunk
def slow(task):
    time.sleep(60)
    return fly(task)
executors.fly_chunk = slow
threading.Timer(2.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
from srtfs.cli import main
sys.argv = ["srtfs", "run", sys.argv[1], "--flights", "20", "-o", sys.argv[2], "--workers", "1", "-q"]
sys.exit(main())
"""


def test_ctrl_c_while_the_first_chunk_flies_ends_at_once(tmp_path):
    import time

    out = tmp_path / "s.h5"
    script = tmp_path / "slow.py"
    script.write_text(SLOW_FIRST_CHUNK)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, str(script), str(SMALL), str(out)], capture_output=True,
                          text=True, timeout=120, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert time.perf_counter() - t0 < 30.0, proc.stderr  # not the chunk's 60 s
    assert proc.returncode == 1, proc.stderr
    assert errors(proc.stderr) == [f"error: interrupted: 0 of 20 flights are saved in {out}; "
                                   f"`srtfs run -o {out} --resume` flies the rest"], proc.stderr
    assert not srtfs.open_results(out).attrs["complete"]


def test_ctrl_c_while_the_summary_prints_says_the_store_is_complete(tmp_path, monkeypatch, capsys):
    import srtfs.cli.run as run_cli

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(run_cli, "_summary", interrupted)
    out = tmp_path / "s.h5"
    rc = main(["run", str(SMALL), "--flights", "6", "-o", str(out), "--workers", "1"])
    err = capsys.readouterr().err
    assert rc == 1 and errors(err) == [f"error: interrupted as the run ended: all 6 flights are saved in {out}"]
    assert srtfs.open_results(out).attrs["complete"]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_while_the_store_is_made_stops_the_run_with_the_store_closed(tmp_path, monkeypatch, capsys, sig):
    # a stop while the store was created was sometimes lost (the run then flew every flight and
    # exited 0), or ended as "interrupted", exit 130, with a 0-flight store and its lock left
    create = store_writer.StoreWriter.create

    def signalled(*args, **kwargs):
        writer = create(*args, **kwargs)
        os.kill(os.getpid(), sig)  # held until the store is made, then seen before the first chunk
        return writer

    monkeypatch.setattr(store_writer.StoreWriter, "create", staticmethod(signalled))
    out = tmp_path / "s.h5"
    rc = main(["run", str(SMALL), "--flights", "6", "-o", str(out), "--workers", "1", "-q"])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert errors(err) == [f"error: interrupted: 0 of 6 flights are saved in {out}; `srtfs run -o {out} "
                           "--resume` flies the rest"], err
    assert not (tmp_path / ".s.h5.lock").exists()
    assert main(["run", "-o", str(out), "--resume", "-q", "--workers", "1"]) == 0
    assert (srtfs.open_results(out).status == 0).all()


def test_a_ctrl_c_the_interpreter_could_not_raise_prints_no_traceback_and_stops():
    # "Exception ignored in: <function WeakValueDictionary...> ... KeyboardInterrupt" after a run:
    # the command line's hook swallows it and sets the stop flag the run and its end check
    import types

    from srtfs.cli.app import _stop_not_printed
    from srtfs.montecarlo.stops import stop_requested

    seen = []
    hook = _stop_not_printed(seen.append)
    stop_requested.clear()
    hook(types.SimpleNamespace(exc_value=KeyboardInterrupt(), exc_type=KeyboardInterrupt))
    assert stop_requested.is_set() and seen == []
    stop_requested.clear()
    other = types.SimpleNamespace(exc_value=ValueError("x"), exc_type=ValueError)
    hook(other)
    assert seen == [other] and not stop_requested.is_set()


def test_ctrl_c_after_the_summary_says_the_store_is_complete(tmp_path, monkeypatch, capsys):
    # a stop as the last warnings printed was "error: interrupted", exit 130, for a complete store
    import srtfs.cli.run as run_cli

    def interrupted(path, cfg, res=None):
        os.kill(os.getpid(), signal.SIGINT)  # held until the summary's end, then said

    monkeypatch.setattr(run_cli, "_after_the_flights", interrupted)
    out = tmp_path / "s.h5"
    rc = main(["run", str(SMALL), "--flights", "6", "-o", str(out), "--workers", "1", "-q"])
    err = capsys.readouterr().err
    assert rc == 1 and errors(err) == [f"error: interrupted as the run ended: all 6 flights are saved in {out}"], err
