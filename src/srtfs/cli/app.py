"""The Typer application and the error boundary every command shares."""

from __future__ import annotations

import click
import typer
from rich.console import Console

from srtfs.errors import SrtfsError

app = typer.Typer(
    name="srtfs",
    help="Monte Carlo flight simulator for high-power and sounding rockets.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
err_console = Console(stderr=True, highlight=False, soft_wrap=True)
out_console = Console(highlight=False, soft_wrap=True)

state = {"debug": False}


@app.callback()
def _root(
    debug: bool = typer.Option(False, "--debug", help="Show a traceback on errors."),
) -> None:
    """srtfs: how high will it go, where will it land, and how sure are we."""
    state["debug"] = debug


def fail(message: str, code: int = 2) -> None:
    """Print a one-line error and exit (used for usage errors found by a command)."""
    err_console.print(f"[bold red]error:[/] {message}", markup=True)
    raise typer.Exit(code)


def run_app(argv: list[str]) -> int:
    """Run the app in standalone-off mode so errors become one line and an exit code."""
    debug = "--debug" in argv
    try:
        rc = app(args=argv, standalone_mode=False)
    except SrtfsError as exc:
        if debug:
            raise
        err_console.print(f"error: {exc}", markup=False)
        return exc.exit_code
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.ClickException as exc:
        err_console.print(f"error: {exc.format_message()}", markup=False)
        return 2
    except click.exceptions.Abort:
        err_console.print("error: aborted", markup=False)
        return 130
    except KeyboardInterrupt:
        err_console.print("error: interrupted", markup=False)
        return 130
    except ImportError as exc:
        if debug or type(exc).__name__ != "EngineUnavailable":
            raise
        err_console.print(f"error: {exc}", markup=False)  # numba missing or broken: one line
        return 1
    except Exception as exc:  # noqa: BLE001 - the last line of defence for the user
        if debug:
            raise
        err_console.print(f"error: {type(exc).__name__}: {exc} (run with --debug for a traceback)", markup=False)
        return 1
    return rc if isinstance(rc, int) else 0
