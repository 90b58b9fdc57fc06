"""Two-column numeric tables (CD, CN_alpha or CP vs Mach) and the text helpers the readers share."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np

from srtfs.errors import ConfigError, FormatError

# Exact unit conversions (international yard and pound agreement, 1959; nautical mile, 1929).
FOOT_M = 0.3048
INCH_M = 0.0254
KNOT_MPS = 1852.0 / 3600.0

_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|[+-]?(nan|inf|infinity)", re.I)
_SEPARATORS = re.compile(r"[,;\t]")

MAX_TEXT_BYTES = 64_000_000  # a motor, aero, sounding or log file larger than this is not one
Row = tuple[int, float, float]  # (1-based line number, x, y)


def read_text(path: str | Path) -> str:
    """The whole text of a file; FormatError when missing, unreadable, binary or empty."""
    from srtfs.formats.files import not_regular

    p = Path(path)
    problem = not_regular(p, "a text file")
    if problem:
        raise FormatError(str(path), None, problem)
    size = p.stat().st_size
    if size > MAX_TEXT_BYTES:
        raise FormatError(str(path), None, f"is {size / 1e6:,.0f} MB; a text input file is at most "
                          f"{MAX_TEXT_BYTES / 1e6:,.0f} MB")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise FormatError(str(p), None, f"cannot read the file: {exc.strerror or exc}") from None
    if b"\x00" in raw:
        raise FormatError(str(p), None, "not a text file (contains NUL bytes)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    if not text.strip():
        raise FormatError(str(p), None, "the file is empty")
    return text


def read_lines(path: str | Path) -> list[str]:
    """The lines of a text file (see :func:`read_text` for the errors)."""
    return read_text(path).splitlines()


def to_float(text: str) -> float | None:
    """A decimal number (``01.05``, ``1e3``, ``nan`` accepted), or None when it is not one."""
    text = text.strip()
    if not _NUMBER.fullmatch(text):
        return None
    return float(text)


def split_row(line: str) -> list[str]:
    """Cells of a line separated by commas, semicolons, tabs, or else whitespace."""
    line = line.strip()
    if _SEPARATORS.search(line):
        cells = [c.strip() for c in _SEPARATORS.split(line)]
        while cells and not cells[-1]:
            cells.pop()
        return cells
    return line.split()


NOT_NEGATIVE = ("Mach", "time")  # first columns that cannot hold a negative value


def read_pairs(path: str | Path, lines: list[str], labels: str) -> list[Row]:
    """Rows of two numbers; one non-numeric header line may precede them; '#' lines are comments."""
    rows: list[Row] = []
    seen_first = False
    for number, line in enumerate(lines, start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = split_row(line)
        values = [to_float(c) for c in cells]
        first, seen_first = not seen_first, True
        if first and not any(v is not None for v in values):
            continue  # header
        if len(values) != 2 or None in values:
            raise FormatError(
                str(path), number, f"expected two numbers '{labels}', got '{line.strip()}'"
            )
        x, y = values
        if not (math.isfinite(x) and math.isfinite(y)):
            raise FormatError(str(path), number, f"expected finite numbers, got '{line.strip()}'")
        rows.append((number, x, y))
    if not rows:
        raise FormatError(str(path), None, f"no data rows '{labels}' found")
    return rows


def increasing_rows(rows: list[Row], fail: Callable[[int, str], None], name: str) -> list[Row]:
    """Rows whose x strictly increases; an exact repeat of the previous row is dropped.

    ``fail(where, message)`` raises; ``where`` is the row's first element.
    """
    kept = [rows[0]]
    for row in rows[1:]:
        prev = kept[-1]
        if row[1:] == prev[1:]:
            continue
        if row[1] <= prev[1]:
            fail(row[0], f"{name} must increase: {row[1]:g} after {prev[1]:g}")
        kept.append(row)
    return kept


def check_values(rows: list[Row], fail: Callable[[int, str], None], what: str,
                 low: float | None = None, high: float | None = None) -> None:
    """Every y within [low, high] (valid range and plausibility bound), else fail at its row."""
    for where, _, y in rows:
        if low is not None and y < low:
            fail(where, f"{what} {y:g} is below {low:g}")
        if high is not None and y > high:
            fail(where, f"{what} {y:g} is above the plausibility bound {high:g}")


def read_table_csv(path: str | Path, what: str | None = None, low: float | None = None,
                   high: float | None = None, x_name: str = "x") -> tuple[np.ndarray, np.ndarray]:
    """Two numeric columns (x, y), e.g. CD vs Mach; header optional; x strictly increasing.

    With ``what``, every y must lie in [low, high] (e.g. a CD in [0, 50]). ``x_name`` names the
    first column in messages; a Mach number or a time must not be negative.
    """

    def fail(line: int, message: str) -> None:
        raise FormatError(str(path), line, message)

    rows = increasing_rows(read_pairs(path, read_lines(path), f"{x_name} {what or 'y'}"), fail, x_name)
    if x_name in NOT_NEGATIVE and rows[0][1] < 0.0:
        fail(rows[0][0], f"{x_name} must not be negative, got {rows[0][1]:g}")
    if what is not None:
        check_values(rows, fail, what, low, high)
    x = np.array([r[1] for r in rows], dtype=float)
    y = np.array([r[2] for r in rows], dtype=float)
    return x, y


def _inline_number(value: object, key: str, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(None, key, f"{what}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(None, key, f"{what}: expected a finite number, got {value!r}")
    return float(value)


def _inline_rows(value: object, key: str) -> list[tuple[int, float, float]]:
    if isinstance(value, dict):
        if set(value) != {"mach", "value"}:
            raise ConfigError(
                None, key, f"expected keys 'mach' and 'value', got {sorted(map(str, value))}"
            )
        xs, ys = value["mach"], value["value"]
        if not isinstance(xs, list | tuple) or not isinstance(ys, list | tuple):
            raise ConfigError(None, key, "'mach' and 'value' must be lists of numbers")
        if len(xs) != len(ys):
            raise ConfigError(None, key, f"'mach' has {len(xs)} values but 'value' has {len(ys)}")
        pairs = list(zip(xs, ys, strict=True))
    elif isinstance(value, list | tuple):
        pairs = []
        for i, item in enumerate(value, start=1):
            if not isinstance(item, list | tuple) or len(item) != 2:
                raise ConfigError(None, key, f"row {i}: expected a pair [x, y], got {item!r}")
            pairs.append((item[0], item[1]))
    else:
        raise ConfigError(
            None, key, f"expected {{mach: [...], value: [...]}} or [[x, y], ...], got {value!r}"
        )
    if not pairs:
        raise ConfigError(None, key, "the table is empty")
    return [
        (i, _inline_number(x, key, f"row {i}"), _inline_number(y, key, f"row {i}"))
        for i, (x, y) in enumerate(pairs, start=1)
    ]


def table_from_inline(value: object, key: str, what: str | None = None, low: float | None = None,
                      high: float | None = None, x_name: str = "x") -> tuple[np.ndarray, np.ndarray]:
    """An inline table ``{"mach": [...], "value": [...]}`` or ``[[x, y], ...]`` → (x, y)."""

    def fail(row: int, message: str) -> None:
        raise ConfigError(None, key, f"row {row}: {message}")

    rows = increasing_rows(_inline_rows(value, key), fail, x_name)
    if x_name in NOT_NEGATIVE and rows[0][1] < 0.0:
        fail(rows[0][0], f"{x_name} must not be negative, got {rows[0][1]:g}")
    if what is not None:
        check_values(rows, fail, what, low, high)
    return np.array([r[1] for r in rows]), np.array([r[2] for r in rows])
