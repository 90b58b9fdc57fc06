"""Shared by the hostile-input tests: call the CLI in-process and check the error contract."""

from __future__ import annotations

import contextlib
import io
import pathlib

import yaml

from srtfs.cli import main

DATA = pathlib.Path(__file__).parent / "data"
TINY = DATA / "tiny.yaml"
SMALL = DATA / "small.yaml"


def cli(*args) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of ``srtfs ARGS`` run in this process."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in args])
    return rc, out.getvalue(), err.getvalue()


def tiny_store(folder: pathlib.Path) -> pathlib.Path:
    """A complete store of the tiny rocket (3 flights, one worker) in ``folder``."""
    path = folder / "tiny.h5"
    rc, _, err = cli("run", TINY, "-o", path, "--flights", 3, "--workers", 1, "--quiet")
    assert rc == 0, err
    return path


def errors(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("error:")]


def assert_contract(rc: int, stderr: str, allowed=(0, 2), failed_run_ok: bool = False) -> None:
    """Exit 0, or 2 with one error line naming the culprit; never a traceback or exit 1 for
    bad input (1 only for a run whose flights all failed or a store with no success)."""
    assert "Traceback" not in stderr, stderr
    assert "internal error" not in stderr, stderr
    if rc == 1 and failed_run_ok:
        assert len(errors(stderr)) == 1, stderr
        assert ("every flight failed" in stderr or "no successful flight" in stderr
                or "interrupted" in stderr), stderr
        return
    assert rc in allowed, (rc, stderr)
    if rc != 0:
        lines = [line for line in stderr.strip().splitlines() if not line.startswith("warning:")]
        assert len(lines) == 1 and lines[0].startswith("error: "), stderr
        assert len(lines[0]) > len("error: ") + 5, stderr


def tiny_data() -> dict:
    return yaml.safe_load(TINY.read_text())


def write_config(folder: pathlib.Path, data: dict, name: str = "c.yaml") -> pathlib.Path:
    path = folder / name
    path.write_text(yaml.safe_dump(data, allow_unicode=True, sort_keys=False), encoding="utf-8")
    return path
