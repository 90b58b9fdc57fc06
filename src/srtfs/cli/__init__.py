"""The ``srtfs`` command line: a thin skin over the library (one module per command group)."""

from __future__ import annotations

import sys

import typer

from srtfs.cli.app import app

__all__ = ["app", "main"]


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


def main(argv: list[str] | None = None) -> int:
    """Console entry point: run the app, map srtfs errors to one line and an exit code."""
    from srtfs.cli.app import run_app

    _register()
    return run_app(argv if argv is not None else sys.argv[1:])


_register()
typer  # noqa: B018  (re-exported for command modules)
