"""Errors a user sees. Their ``str()`` is the whole one- or two-line message."""

from __future__ import annotations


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


class FlightsFailedWarning(UserWarning):
    """Every flight of a batch failed (``srtfs.run``, ``srtfs.simulate``): the store is kept for
    inspection; the command line exits 1 with the reasons instead."""
