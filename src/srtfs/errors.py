"""Errors a user sees. Their ``str()`` is the whole one- or two-line message."""

from __future__ import annotations

import contextlib

# The library's errors name what the user typed: an option of the command line inside a command
# (``--force``), the argument of the Python API otherwise (``force=True``).
_command_line = [False]


@contextlib.contextmanager
def command_line():
    """Within it (a command of the ``srtfs`` app), errors name the command line's options."""
    before, _command_line[0] = _command_line[0], True
    try:
        yield
    finally:
        _command_line[0] = before


def in_command() -> bool:
    """Whether a command of the ``srtfs`` app is running (it prints its own warnings)."""
    return _command_line[0]


def said(option: str, argument: str) -> str:
    """``option`` in a command, ``argument`` from Python: ``said("--force", "force=True")``."""
    return option if _command_line[0] else argument


class SrtfsError(Exception):
    """Base of every error srtfs raises on purpose."""

    exit_code = 1


class InputError(SrtfsError):
    """Bad usage, a bad config or a bad input file: exit code 2."""

    exit_code = 2


class ConfigError(InputError):
    """A config value is missing, unknown, of the wrong unit or out of range."""

    def __init__(self, file: str | None, key: str | None, message: str):
        self.file, self.key, self.message = file, key, message
        where = ": ".join(str(p) for p in (file, key) if p)
        super().__init__(f"{where}: {message}" if where else message)


class FormatError(InputError):
    """An input file (motor, aero table, flight log, sounding) cannot be read."""

    def __init__(self, path: str, line: int | None, message: str):
        self.path, self.line, self.message = str(path), line, message
        where = f"{path}:{line}" if line else str(path)
        super().__init__(f"{where}: {message}")


class StoreError(InputError):
    """A results file is missing, not an srtfs store, or of an unknown format version."""


class RunError(SrtfsError):
    """A run that failed: exit code 1."""


class FlightWarning(UserWarning):
    """What flies but is rarely meant, said before a batch from Python as ``srtfs run`` says it
    on stderr: integration steps far too short or long (``srtfs.analysis.rocket.flight_warnings``
    gives the rocket's own: a static margin below zero, a stack separating on the rail)."""


class FlightsFailedWarning(UserWarning):
    """Every flight of a batch failed (``srtfs.run``, ``srtfs.simulate``): the store is kept for
    inspection; the command line exits 1 with the reasons instead."""
