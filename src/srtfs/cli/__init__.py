"""The ``srtfs`` command line: a thin skin over the library (one module per command group)."""

from __future__ import annotations

import sys

import typer

from srtfs.cli.app import app

__all__ = ["app", "main"]


_UNAVAILABLE: list[ImportError] = []  # the flight engine (numba) could not be imported


def _register() -> None:
    # Importing a command module registers its commands on ``app``.
    import importlib

    for name in ("run", "check", "results", "sensitivity", "plan", "project", "importer", "weather",
                 "safety"):
        try:
            importlib.import_module(f"srtfs.cli.{name}")
        except ModuleNotFoundError as exc:  # a command group not built yet
            if exc.name != f"srtfs.cli.{name}":
                raise
        except ImportError as exc:  # numba missing or broken: say so in main, in one line
            if type(exc).__name__ != "EngineUnavailable":
                raise
            _UNAVAILABLE[:] = [exc]
            return


def main(argv: list[str] | None = None) -> int:
    """Console entry point: run the app, map srtfs errors to one line and an exit code."""
    from srtfs.cli.app import err_console, run_app

    _register()
    argv = argv if argv is not None else sys.argv[1:]
    if _UNAVAILABLE and "--debug" not in argv:
        err_console.print(f"error: {_UNAVAILABLE[0]}", markup=False)
        return 1
    return run_app(argv)


_register()
typer  # noqa: B018  (re-exported for command modules)
