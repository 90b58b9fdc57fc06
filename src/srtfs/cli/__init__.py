"""The ``srtfs`` command line: a thin skin over the library (one module per command group)."""

from __future__ import annotations

import gc
import os
import sys


def _interrupted_while_starting() -> None:
    """A Ctrl-C while the ``srtfs`` command starts (its imports take most of a second): the
    one-line message and exit 130, not a traceback of whichever import it stopped. Imported by
    other Python code, the interruption stays a KeyboardInterrupt."""
    script = os.path.basename(getattr(sys.modules.get("__main__"), "__file__", None) or "")
    if not script.startswith("srtfs"):
        raise KeyboardInterrupt
    sys.stderr.write("error: interrupted\n")
    raise SystemExit(130)


try:
    import typer

    from srtfs.cli.app import app
except KeyboardInterrupt:
    _interrupted_while_starting()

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
    _one_line_summaries()


def _one_line_summaries() -> None:
    """Each command's line in ``srtfs --help``: its help's first paragraph as one line (Typer
    keeps the docstring's line breaks there, so a summary of two lines broke mid-sentence)."""
    import inspect

    for info in app.registered_commands:
        if info.short_help is None and info.help is None and info.callback is not None:
            first = (inspect.getdoc(info.callback) or "").split("\n\n")[0]
            info.short_help = " ".join(first.split()) or None


# The console script's process ends with its command: a young generation this size spares it
# most of the full collections that walk every object numba and pydantic create while starting.
PROCESS_GC_THRESHOLD = (10_000, 10, 10)


def main(argv: list[str] | None = None) -> int:
    """Console entry point: run the app, map srtfs errors to one line and an exit code.

    Called without ``argv`` (the ``srtfs`` console script), the process ends with the command:
    the garbage collector runs less often while it starts, and what is left is frozen before the
    interpreter exits, so its exit does not walk every object again (≈ 0.3 s of a one-flight
    ``srtfs run``; docs/performance.md). Nothing else changes: files are closed by the commands
    themselves, and atexit handlers and finalizers still run.
    """
    from srtfs.cli.app import err_console, run_app

    process = argv is None
    if process:
        gc.set_threshold(*PROCESS_GC_THRESHOLD)
        from srtfs.cli import streams
        from srtfs.cli.app import state

        state["process"] = True  # the console script: its process ends with the command
        streams.install()  # a reader that goes away (`| head -1`) stops the output, not the work
    try:
        try:
            _register()
        except KeyboardInterrupt:
            _interrupted_while_starting()
        argv = argv if argv is not None else sys.argv[1:]
        if _UNAVAILABLE and "--debug" not in argv:
            err_console.print(f"error: {_UNAVAILABLE[0]}", markup=False)
            return 1
        return run_app(argv)
    finally:
        if process:
            gc.freeze()


try:
    _register()
except KeyboardInterrupt:
    _interrupted_while_starting()
typer  # noqa: B018  (re-exported for command modules)
