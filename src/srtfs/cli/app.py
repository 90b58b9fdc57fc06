"""The Typer application and the one error boundary every command shares (docs/errors.md).

Every usage error (an unknown command or option, a value of the wrong type or out of range, a
missing argument) and every ``srtfs.errors.InputError`` becomes one line on stderr and exit code
2; a failed run (``RunError``) exits 1; ``srtfs --debug ...`` shows the traceback instead. Typer
ships its own copy of click (``typer._click``): its exceptions are the ones caught here.
"""

from __future__ import annotations

import os
import re
import sys
import warnings

import typer
from rich.console import Console
from typer._click import exceptions as click_exc

from srtfs.errors import FlightsFailedWarning, SrtfsError, command_line


def _flags_show_no_type() -> None:
    """Typer 0.29 writes "<bool>" after every flag in --help (--resume <bool>), as if it took a
    value that the parser then refuses; a flag shows its name and help only, as before 0.29."""
    from typer.core import TyperOption

    shown = getattr(TyperOption, "display_type_rich", None)
    if shown is None or getattr(shown, "srtfs_flags", False):
        return

    def display_type_rich(self, ctx):
        return None if getattr(self, "is_flag", False) else shown(self, ctx)

    display_type_rich.srtfs_flags = True
    TyperOption.display_type_rich = display_type_rich


_flags_show_no_type()
app = typer.Typer(
    name="srtfs",
    help="Monte Carlo flight simulator for high-power and sounding rockets.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
err_console = Console(stderr=True, highlight=False, soft_wrap=True, emoji=False)  # ":-1:" stays text
out_console = Console(highlight=False, soft_wrap=True, emoji=False)


def _cell_text(cell) -> str:
    """The text of a table cell (a str, a rich Text, or another renderable: none)."""
    from rich.text import Text

    return cell if isinstance(cell, str) else cell.plain if isinstance(cell, Text) else ""


def _in_encoding(obj, encoding: str):
    """A table, text or group whose strings ``encoding`` can write (``streams.ascii_text``); a
    Text keeps its style, not its inner spans."""
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    from srtfs.cli.streams import ascii_text

    if isinstance(obj, str):
        return ascii_text(obj, encoding)
    if isinstance(obj, Text):
        plain = ascii_text(obj.plain, encoding)
        return obj if plain == obj.plain else Text(plain, style=obj.style, justify=obj.justify,
                                                   overflow=obj.overflow, no_wrap=obj.no_wrap)
    if isinstance(obj, Group):
        return Group(*(_in_encoding(part, encoding) for part in obj.renderables))
    if isinstance(obj, Table):
        obj.title = _in_encoding(obj.title, encoding) if obj.title is not None else None
        for column in obj.columns:
            column.header = _in_encoding(column.header, encoding)
            column._cells = [_in_encoding(cell, encoding) for cell in column._cells]
    return obj


def show_table(renderable) -> None:
    """A table on stdout, never cut: a word longer than its column folds onto the next line, and
    on a terminal narrower than the table's narrowest whole form (every number in one piece) it
    is printed at that width, the terminal wrapping its lines, instead of shortening values to
    "…" or dropping columns."""
    from rich.cells import cell_len
    from rich.console import Group
    from rich.measure import Measurement
    from rich.table import Table

    encoding = (out_console.encoding or "utf-8").lower()
    if not encoding.startswith("utf"):  # (written in ASCII forms before the layout: columns line up)
        renderable = _in_encoding(renderable, encoding)
    wide = out_console.options.update_width(10_000)
    parts = list(renderable.renderables) if isinstance(renderable, Group) else [renderable]
    for table in (part for part in parts if isinstance(part, Table)):
        for column in table.columns:  # (Rich measures a no_wrap cell by its longest word)
            if column.overflow == "ellipsis":  # a word longer than its column folds, whole
                column.overflow = "fold"
            if column.no_wrap:
                whole = max(Measurement.get(out_console, wide, cell).maximum
                            for cell in (column.header, *column.cells))
            else:  # (wrapped at its spaces, never inside a word: "quarter-al / titude" before)
                whole = max((cell_len(word) for cell in (column.header, *column.cells)
                             for word in _cell_text(cell).split()), default=0)
            column.min_width = max(column.min_width or 0, whole)
    need = Measurement.get(out_console, wide, renderable).minimum
    if need <= out_console.width:
        out_console.print(renderable)
        return
    saved = out_console._width  # (None: the terminal's width, read at each print; print(width=) only narrows)
    out_console.width = need
    try:
        out_console.print(renderable)
    finally:
        out_console._width = saved


state = {"debug": False}
PROG = "srtfs"
INTERRUPTED = 130  # the exit code of a command stopped by Ctrl-C (128 + SIGINT)


@app.callback()
def _root(
    debug: bool = typer.Option(False, "--debug", help="Show a traceback on errors."),
) -> None:
    """srtfs: how high will it go, where will it land, and how sure are we."""
    state["debug"] = debug


def one_line(text: str) -> str:
    """``text`` with line breaks and control characters escaped: an error stays one line."""
    out = []
    for c in str(text):
        if c == "\t" or (c.isprintable() and c not in "\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029"):
            out.append(c)
        else:
            out.append(c.encode("unicode_escape").decode("ascii"))
    return "".join(out)


def fail(message: str, code: int = 2) -> None:
    """Print a one-line error and exit (used for usage errors found by a command)."""
    err_console.print(f"error: {one_line(message)}", markup=False)
    raise typer.Exit(code)


# --- usage errors in plain words ----------------------------------------------------------------

_PHRASES = (
    (re.compile(r"Input should be greater than or equal to (\S+)"), r"expected a number >= \1"),
    (re.compile(r"Input should be greater than (\S+)"), r"expected a number > \1"),
    (re.compile(r"Input should be less than or equal to (\S+)"), r"expected a number <= \1"),
    (re.compile(r"Input should be less than (\S+)"), r"expected a number < \1"),
    (re.compile(r"Input should be a valid integer.*"), "expected a whole number"),
    (re.compile(r"Input should be a valid number.*"), "expected a number"),
    (re.compile(r"Input should be a finite number.*"), "expected a finite number"),
    (re.compile(r"Input should be a valid boolean.*"), "expected true or false"),
    (re.compile(r"Input should be (.*)"), r"expected \1"),
)


def _plain(message: str) -> str:
    for pattern, repl in _PHRASES:
        if pattern.search(message):
            return pattern.sub(repl, message).rstrip(".")
    return message.rstrip(".")


def _command_names() -> list[str]:
    return sorted(c.name or getattr(c.callback, "__name__", "?") for c in app.registered_commands)


def _command(exc, argv: list[str]) -> str:
    ctx = getattr(exc, "ctx", None)
    parts = (getattr(ctx, "command_path", "") if ctx is not None else "").split()
    if len(parts) > 1:
        return " ".join([PROG, *parts[1:]])
    names = _command_names()
    first = next((a for a in argv if not a.startswith("-")), None)
    return f"{PROG} {first}" if first in names else PROG


def _given(argv: list[str], opts: list[str], last: bool = False) -> str | None:
    """The value the user gave an option (``--seed abc`` → 'abc'), when it can be found: the
    last one given with ``last`` (an option given twice takes its last value)."""
    found = None
    for i, arg in enumerate(argv):
        for opt in opts:
            value = None
            if arg == opt and i + 1 < len(argv):
                value = argv[i + 1]
            elif opt.startswith("--") and arg.startswith(opt + "="):
                value = arg[len(opt) + 1:]
            if value is not None:
                if not last:
                    return value
                found = value
    return found


def _hint(exc) -> str:
    """The option as the user would type it: '--flights' (or the argument's name)."""
    hint = getattr(exc, "param_hint", None)
    if hint:
        return hint if isinstance(hint, str) else " / ".join(hint)
    param = getattr(exc, "param", None)
    opts = list(getattr(param, "opts", []) or [])
    if getattr(param, "param_type_name", "") == "argument":
        return (param.metavar or param.name or "argument").upper()
    return " / ".join(opts) if opts else str(getattr(param, "name", "a value"))


def usage_message(exc: click_exc.UsageError, argv: list[str]) -> str:
    """One line naming the command, the option or value, and what is expected."""
    where = _command(exc, argv)
    if isinstance(exc, click_exc.NoSuchOption):
        close = sorted(exc.possibilities or [])
        hint = f"; did you mean {' or '.join(close)}?" if close else ""
        return f"{where}: unknown option {exc.option_name!r}{hint} (see `{where} --help`)"
    if isinstance(exc, click_exc.MissingParameter):
        param = exc.param
        if param is not None and getattr(param, "param_type_name", "") == "argument":
            name = (param.metavar or param.name or "").upper()
            return f"{where}: missing argument {name} (see `{where} --help`)"
        return f"{where}: missing option {_hint(exc)} (see `{where} --help`)"
    if isinstance(exc, click_exc.BadParameter):
        param = exc.param
        opts = list(getattr(param, "opts", []) or [])
        given = _given(argv, opts, last=not getattr(param, "multiple", False)) if opts else None
        got = f", got {given!r}" if given is not None else ""
        return f"{where}: {_hint(exc)}: {_plain(exc.message)}{got}"
    if isinstance(exc, click_exc.BadOptionUsage):
        message = exc.message
        if "requires" in message:
            return f"{where}: option {exc.option_name} needs a value (see `{where} --help`)"
        return f"{where}: {_plain(message)}"
    text = exc.format_message()
    m = re.match(r"No such command '(.*)'", text)
    if m:
        names = _command_names()
        return f"{PROG}: unknown command {m.group(1)!r} (commands: {', '.join(names)})"
    m = re.match(r"Got unexpected extra argument(?:s|\(s\))? \((.*)\)", text)
    if m:
        return f"{where}: unexpected argument {m.group(1)!r} (see `{where} --help`)"
    return f"{where}: {_plain(text)}"


# --- warnings: one line each, no source paths ---------------------------------------------------

def _show_warning_once():
    seen: set[str] = set()

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        text = str(message).splitlines()[0] if str(message) else category.__name__
        if issubclass(category, RuntimeWarning):
            text = f"numerical problem: {text}"
        if text not in seen:
            seen.add(text)
            err_console.print(f"warning: {one_line(text)}", markup=False)

    return show


def _still_flying() -> bool:
    executors = sys.modules.get("srtfs.montecarlo.executors")  # (loaded only by a command that flies)
    return executors is not None and executors.still_flying()


def run_app(argv: list[str]) -> int:
    """Run the app in standalone-off mode so errors become one line and an exit code."""
    debug = "--debug" in argv
    if debug:  # the root option, accepted after the command too (`srtfs stats x.h5 --debug`)
        argv = ["--debug", *(a for a in argv if a != "--debug")]
    with warnings.catch_warnings(), command_line():  # (errors name options, not the API's arguments)
        warnings.simplefilter("default")
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        warnings.filterwarnings("ignore", category=PendingDeprecationWarning)
        warnings.filterwarnings("ignore", category=FlightsFailedWarning)  # (its commands exit 1, saying why)
        warnings.showwarning = _show_warning_once()
        previous = sys.unraisablehook
        sys.unraisablehook = _stop_not_printed(previous)
        try:
            return _run(argv, debug)
        finally:
            sys.unraisablehook = previous
            stops = sys.modules.get("srtfs.montecarlo.stops")
            if stops is not None:  # (a stop does not outlive its command)
                stops.stop_requested.clear()


def _stop_not_printed(previous):
    """An ``unraisablehook`` for a Ctrl-C the interpreter could not raise (it hit a garbage-
    collector callback: "Exception ignored in ... KeyboardInterrupt"): no traceback, the run's
    stop flag set instead, so the command still stops and says so in one line."""
    def hook(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            from srtfs.montecarlo.stops import stop_requested

            stop_requested.set()
            return
        previous(unraisable)

    return hook


def _run(argv: list[str], debug: bool) -> int:
    try:
        rc = app(args=argv, prog_name=PROG, standalone_mode=False)
    except SrtfsError as exc:
        if debug:
            raise
        err_console.print(f"error: {one_line(exc)}", markup=False)
        # h5py's teardown of a file the disk refused can crash; an interrupted run's dropped chunk
        # (or the engine's first compile, minutes) would hold the exit, and a stop at the wrong
        # instant has left the kernel's idle helper thread unjoinable: end now, files closed
        if getattr(exc, "broken_store", False) or (state.get("process") and (
                _still_flying() or getattr(exc, "interrupted", False))):
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(exc.exit_code)
        return exc.exit_code
    except click_exc.NoArgsIsHelpError as exc:
        err_console.print(exc.format_message(), markup=False)
        return 2
    except click_exc.UsageError as exc:
        if debug:
            raise
        err_console.print(f"error: {one_line(usage_message(exc, argv))}", markup=False)
        return 2
    except click_exc.ClickException as exc:
        if debug:
            raise
        err_console.print(f"error: {one_line(exc.format_message())}", markup=False)
        return 2
    except typer.Exit as exc:
        return exc.exit_code
    except typer.Abort:
        err_console.print("error: aborted", markup=False)
        return INTERRUPTED
    except KeyboardInterrupt:
        err_console.print("error: interrupted", markup=False)
        return INTERRUPTED
    except ImportError as exc:
        if debug or type(exc).__name__ != "EngineUnavailable":
            raise
        err_console.print(f"error: {exc}", markup=False)  # numba missing or broken: one line
        return 1
    except Exception as exc:  # noqa: BLE001 - the last line of defence for the user
        if debug:
            raise
        err_console.print(
            f"error: internal error {type(exc).__name__}: {one_line(exc)} (please report it; "
            "run with --debug for a traceback)", markup=False)
        return 1
    if rc == INTERRUPTED:  # Typer turned a Ctrl-C in a command into this code, silently
        err_console.print("error: interrupted", markup=False)
    return rc if isinstance(rc, int) else 0
