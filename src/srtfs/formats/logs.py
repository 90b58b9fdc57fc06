"""Altimeter flight logs (CSV with a header): time and altitude AGL, plus other numeric columns."""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from srtfs.errors import FormatError
from srtfs.formats.tables import FOOT_M, read_lines, to_float

# a column's unit: in brackets, "Altitude (ft)", "time [ms]"; a suffix, "altitude_ft", "AltitudeFt";
# or its last word, "Altitude ft". Unknown units in brackets are refused, not read as metres.
LENGTHS = {"m": 1.0, "meter": 1.0, "meters": 1.0, "metre": 1.0, "metres": 1.0, "ft": FOOT_M, "feet": FOOT_M,
           "foot": FOOT_M, "km": 1000.0, "kft": 1000.0 * FOOT_M, "cm": 0.01, "mm": 0.001, "mi": 1609.344}
TIMES = {"s": 1.0, "sec": 1.0, "secs": 1.0, "second": 1.0, "seconds": 1.0, "ms": 1e-3, "msec": 1e-3,
         "us": 1e-6, "µs": 1e-6, "usec": 1e-6, "min": 60.0, "mins": 60.0, "minute": 60.0, "minutes": 60.0}
_BRACKETS = re.compile(r"[(\[]\s*([^)\]]*?)\s*[)\]]")
_REFERENCES = ("agl", "msl", "asl", "amsl", "above", "ground", "level", "sea")


@dataclass(frozen=True, eq=False)
class FlightLog:
    """A measured flight: time from the log's zero, altitude above ground, other columns."""

    time_s: np.ndarray
    altitude_m: np.ndarray  # AGL, as the altimeter recorded it
    source: str
    columns: dict[str, np.ndarray] = field(default_factory=dict)
    # the altitude and time headers as written when they give a unit, or their format does (an
    # AltOS export: "height (m, AltOS)"); None: none given, metres and seconds assumed
    altitude_unit: str | None = None
    time_unit: str | None = None


def _bare(header: str) -> str:
    """The header without its parenthesised or bracketed parts, lower case."""
    return re.sub(r"[(\[][^)\]]*[)\]]", "", header.lower()).strip()


def _unit(header: str, units: dict) -> tuple[float | None, str | None]:
    """(SI factor of a column's unit or None when it gives none, the bracketed text when it is no
    unit of ``units``)."""
    bracket = _BRACKETS.search(header)
    if bracket:
        words = [w.strip(".") for w in re.split(r"[\s,/-]+", bracket.group(1).lower())]
        words = [w for w in words if w and w not in _REFERENCES]
        if not words:
            return None, None
        if len(words) == 1 and words[0] in units:
            return units[words[0]], None
        return None, bracket.group(1)
    camel = re.search(r"[a-z]([A-Z][a-z]*)$", header.strip())
    for token in (re.split(r"[_\s]", header.strip())[-1].lower(), camel.group(1).lower() if camel else ""):
        if token in units and token != header.strip().lower():
            return units[token], None
    return None, None


def _scale(path, line: int, header: str, units: dict, what: str) -> float:
    factor, unknown = _unit(header, units)
    if unknown is not None:
        known = ", ".join(sorted(set(units) - {"meters", "metres", "secs", "mins"}))
        raise FormatError(str(path), line, f"column '{header}': unit '{unknown}' is not a {what} srtfs "
                          f"reads ({known})")
    return 1.0 if factor is None else factor


def _time_score(header: str) -> int | None:
    """How surely a header names the time (None: not a time column): 2 with a time unit, 0
    without one; a bracketed unit that is no time ("Time-Axial Accel (Gs)") is no time column."""
    low = header.lower()
    suffixed = re.fullmatch(r"t[_\s]+(\S+)", _bare(header))  # t_s, t_ms, "t ms"
    if "time" not in low and _bare(header) != "t" and not (suffixed and suffixed.group(1) in TIMES):
        return None
    factor, unknown = _unit(header, TIMES)
    return None if unknown is not None else 2 if factor is not None else 0


def _is_altitude(header: str) -> bool:
    bare = _bare(header)
    return "alt" in header.lower() or bare in ("z", "h") or bare.startswith("height")


def _delimiter(header_line: str) -> str | None:
    """The header's separator: ';' (then a decimal comma is read), a tab, ',', else whitespace."""
    for sep in (";", "\t", ","):
        if sep in header_line:
            return sep
    return None


def _cells(line: str, sep: str | None) -> list[str]:
    if sep is None:
        return line.split()
    cells = [c.strip() for c in next(csv.reader([line.strip()], delimiter=sep, skipinitialspace=True), [])]
    if sep == ";":  # a spreadsheet's decimal comma: 0,06 is 0.06 there
        cells = [c.replace(",", ".") if re.fullmatch(r"[-+]?\d*,\d+(?:[eE][-+]?\d+)?", c) else c for c in cells]
    while cells and not cells[-1]:
        cells.pop()
    return cells


def _table(path: str | Path, lines: list[str]) -> tuple[int, list[str], list[tuple[int, list]]]:
    """(header line number, header names, [(line number, values or None per cell)])."""
    start = next((i for i, line in enumerate(lines) if line.strip()), None)
    if start is None:
        raise FormatError(str(path), None, "the file is empty")
    sep = _delimiter(lines[start])
    header = _cells(lines[start], sep)
    if all(to_float(c) is not None for c in header):
        raise FormatError(str(path), start + 1, "expected a header line naming the columns")
    rows = []
    for number, line in enumerate(lines[start + 1 :], start=start + 2):
        if line.strip():
            cells = _cells(line, sep)
            values = [to_float(cells[j]) if j < len(cells) else None for j in range(len(header))]
            rows.append((number, values))
    if not rows:
        raise FormatError(str(path), None, f"no data rows after the header line {start + 1}; expected a CSV: a "
                          "header naming the columns, then a row of numbers per sample")
    return start + 1, header, rows


PREAMBLE_LINES = 10  # header lines tried below a preamble


def _header(path, lines: list[str]) -> tuple[int, list[str], list]:
    """The table from the first line that names a time and an altitude column (the first
    non-empty line when none of the first few does)."""
    starts = [i for i, raw in enumerate(lines) if raw.strip()][:PREAMBLE_LINES]
    for start in starts:
        try:
            line, header, rows = _table(path, [""] * start + lines[start:])
        except FormatError:
            continue
        header = [h.strip() for h in header]
        if _pick(header, rows, _time_score) is not None and _pick(header, rows, _altitude_score) is not None:
            return line, header, rows
    line, header, rows = _table(path, lines)
    return line, [h.strip() for h in header], rows


def _named(path, header: list[str], wanted: str, line: int) -> int:
    for j, name in enumerate(header):
        if name.strip().lower() == wanted.strip().lower():
            return j
    raise FormatError(str(path), line, f"no column '{wanted}'; the header is {header}")


def _pick(header: list[str], rows, accept) -> int | None:
    """Best-scoring column with numbers in it; ``accept(name)`` gives a score or None."""
    best, best_score = None, None
    for j, name in enumerate(header):
        score = accept(name)
        if score is None or not any(v[j] is not None for _, v in rows):
            continue
        if best_score is None or score > best_score:
            best, best_score = j, score
    return best


def _altitude_score(name: str) -> int | None:
    """2 for a header with "alt" (3 if it also says AGL, 0 if it says MSL), 1 for a bare
    z/h/height (2 with AGL)."""
    if not _is_altitude(name):
        return None
    low = name.lower()
    return 0 if _above_sea(name) else (2 if "alt" in low else 1) + (1 if "agl" in low else 0)


def _above_sea(name: str) -> bool:
    return re.search(r"\b(msl|amsl|asl)\b", name.lower()) is not None


def read_flight_log(
    path: str | Path, time_column: str | None = None, altitude_column: str | None = None
) -> FlightLog:
    """Time and altitude AGL of an altimeter CSV; columns found from the header (or named).

    Rows whose time or altitude is not a finite number are skipped; time must not decrease.
    Lines starting with '#' are comments; a preamble above the header (a title line) is
    skipped when a later line among the first few names a time and an altitude column.
    """
    raw_lines = read_lines(path)
    altos = _altos_header(raw_lines)
    lines = [("" if raw.lstrip().startswith("#") else raw) for raw in raw_lines]
    if altos is not None:  # its 'altitude' columns are above sea level; 'height' is above the pad
        lines[altos] = raw_lines[altos].strip().lstrip("#")
        time_column, altitude_column = time_column or "time", altitude_column or "height"
    line, header, rows = _header(path, lines)
    if altos is not None and altitude_column == "height" and "height" not in [h.lower() for h in header]:
        raise FormatError(str(path), line, "an AltOS export without its 'height' column (metres above the "
                          "pad, which compare needs; its 'altitude' is above sea level)")
    it = (
        _named(path, header, time_column, line) if time_column else _pick(header, rows, _time_score)
    )
    ia = (
        _named(path, header, altitude_column, line)
        if altitude_column
        else _pick(header, rows, _altitude_score)
    )
    if ia is None:
        _missing(path, line, header, rows, "altitude", _altitude_score)
    if it is None:
        _missing(path, line, header, rows, "time", _time_score)
    if it == ia:
        raise FormatError(str(path), line, f"time and altitude are the same column '{header[it]}'")
    kept = [(n, v) for n, v in rows if _finite(v[it]) and _finite(v[ia])]
    if not kept:
        raise FormatError(str(path), None, f"no numeric rows in '{header[it]}' and '{header[ia]}'")
    if _above_sea(header[ia]):
        raise FormatError(str(path), line, f"column '{header[ia]}' is the altitude above sea level; give the "
                          "altitude above the pad (AGL), e.g. a column 'Altitude AGL (m)'")
    time = np.array([v[it] for _, v in kept]) * _scale(path, line, header[it], TIMES, "time unit")
    back = np.flatnonzero(np.diff(time) < 0)
    if back.size:
        n = kept[back[0] + 1][0]
        raise FormatError(
            str(path), n, f"time decreases: {time[back[0] + 1]:g} s after {time[back[0]]:g} s"
        )
    if time[-1] <= time[0]:
        raise FormatError(str(path), None, f"'{header[it]}' does not advance over the log's {len(kept)} rows "
                          f"(from {time[0]:g} to {time[-1]:g} s): not a flight's times")
    altitude = np.array([v[ia] for _, v in kept]) * _scale(path, line, header[ia], LENGTHS, "length")
    units = [header[ia] if _unit(header[ia], LENGTHS)[0] else None,
             header[it] if _unit(header[it], TIMES)[0] else None]
    if altos is not None:  # the format fixes its units
        units = [f"{header[ia]} (m, AltOS)", f"{header[it]} (s, AltOS)"]
    return FlightLog(time, altitude, str(path), _other_columns(header, kept, {it, ia}), *units)


# Altus Metrum's AltOS CSV (AltosUI "Export Data"): '#' comment lines, then a header that starts
# with '#' too, "#version,serial,flight[,call],time,...,height,...": time in seconds from boost
# (negative on the pad), height in metres above the pad; its 'altitude' columns are above sea level.
ALTOS_HEADER = ("version", "serial", "flight")


def _altos_header(lines: list[str]) -> int | None:
    """The index of an AltOS export's header line (None: the file is no AltOS export)."""
    for j, raw in enumerate(lines):
        text = raw.strip()
        names = [c.strip().lower() for c in text.lstrip("#").split(",")]
        if tuple(names[:3]) == ALTOS_HEADER and "time" in names:
            return j
        if text and not text.startswith("#"):  # (the header, its '#' taken off by a spreadsheet)
            return None
    return None


EXPECTED = "expected a CSV whose header names a time column ('Time (s)') and an altitude AGL column ('Altitude (ft)')"


def _missing(path, line: int, header: list[str], rows, what: str, accept) -> None:
    """Raise: no ``what`` column; naming the one that has the name but no number in any row."""
    named = [h for h in header if accept(h) is not None]
    if named:
        raise FormatError(str(path), line, f"no {what} column with numbers: '{named[0]}' holds none in "
                          f"its {len(rows)} rows")
    raise FormatError(str(path), line, f"no {what} column found in the header {header}; {EXPECTED}")


def _finite(value: float | None) -> bool:
    return value is not None and math.isfinite(value)


def _other_columns(header: list[str], kept, skip: set[int]) -> dict[str, np.ndarray]:
    """Every other column that is numeric (NaN allowed) on all the rows kept."""
    columns: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        if j in skip or any(v[j] is None for _, v in kept):
            continue
        key, k = name, 2
        while key in columns:
            key, k = f"{name} ({k})", k + 1
        columns[key] = np.array([v[j] for _, v in kept])
    return columns
