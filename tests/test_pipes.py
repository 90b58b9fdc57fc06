"""A reader that goes away (`srtfs stats x.h5 | head -1`, `srtfs run ... 2>&1 | grep -q x`) stops
the output, not the work: the command finishes and exits with its own code, silently (it was
exit 1 with nothing said, and a run stopped halfway)."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import srtfs
from mckit import SMALL

SRTFS = pathlib.Path(sys.executable).parent / "srtfs"  # the console script, as a shell runs it


def _closed_reader(*args) -> int:
    """Run ``srtfs args`` with stdout's and stderr's readers gone before it writes a byte."""
    proc = subprocess.Popen([str(SRTFS), *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    proc.stderr.close()
    return proc.wait(timeout=300)


def test_a_run_whose_output_reader_went_away_flies_every_flight(tmp_path):
    out = tmp_path / "s.h5"
    assert _closed_reader("run", SMALL, "--flights", 30, "-o", out, "--workers", 1) == 0
    res = srtfs.open_results(out)
    assert res.attrs["complete"] and (res.status >= 0).all()


def test_readers_exit_with_their_own_code(tmp_path):
    store = srtfs.run(srtfs.load_config(SMALL), tmp_path / "s.h5", flights=4, workers=1)
    for args in (("stats", store), ("stats", store, "--json"), ("check", SMALL),
                 ("kml", store, "-o", tmp_path / "s.kml")):
        proc = subprocess.Popen([str(SRTFS), *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        proc.stdout.close()
        err = proc.stderr.read()
        assert proc.wait(timeout=300) == 0 and err == b"", (args, err)
    assert (tmp_path / "s.kml").is_file()
    assert _closed_reader("stats", tmp_path / "none.h5") == 2  # a bad input stays exit 2


def test_a_terminal_that_is_not_utf8_gets_ascii_forms(tmp_path):
    # PYTHONIOENCODING=ascii (an ASCII terminal): the ± of the summary had ended the command
    # with an internal error after its first line
    import os

    store = srtfs.run(srtfs.load_config(SMALL), tmp_path / "s.h5", flights=4, workers=1)
    env = {**os.environ, "PYTHONIOENCODING": "ascii"}
    for args in (("stats", store), ("check", SMALL), ("--help",)):
        proc = subprocess.run([str(SRTFS), *map(str, args)], capture_output=True, env=env, timeout=300)
        assert proc.returncode == 0 and proc.stderr == b"", (args, proc.stderr)
        proc.stdout.decode("ascii")  # nothing but ASCII
    stats = subprocess.run([str(SRTFS), "stats", str(store)], capture_output=True, env=env, timeout=300)
    assert b"+/-" in stats.stdout, stats.stdout
