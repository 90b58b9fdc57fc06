"""RASAero II "Aero Plots" CSV export → coefficients on a (Mach × alpha) grid."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.errors import FormatError
from srtfs.formats.tables import INCH_M, read_lines, split_row, to_float

# Accepted header spellings after normalisation (lower case; spaces, '-' and '_' removed; a
# trailing unit in parentheses such as "(deg)" or "(per rad)" removed).
_COLUMNS = {
    "mach": ("mach", "machnumber"),
    "alpha": ("alpha", "aoa", "angleofattack"),
    "cd_power_off": ("cdpoweroff",),
    "cd_power_on": ("cdpoweron",),
    "cn": ("cn",),
    "cn_alpha": ("cnalpha(0to4deg)", "cnalpha"),
    "cp": ("cp",),
    "reynolds": ("reynoldsnumber", "reynolds", "re"),
}
_LABELS = {
    "mach": "Mach",
    "alpha": "Alpha",
    "cd_power_off": "CD Power-Off",
    "cd_power_on": "CD Power-On",
    "cn": "CN",
    "cn_alpha": "CNalpha (0 to 4 deg) (per rad)",
    "cp": "CP",
    "reynolds": "Reynolds Number",
}
_UNITS = {
    "deg",
    "degree",
    "degrees",
    "perrad",
    "1/rad",
    "/rad",
    "rad",
    "in",
    "inch",
    "inches",
    "m",
    "cm",
    "mm",
    "-",
}
_CP_SCALE_M = {
    "": INCH_M,
    "in": INCH_M,
    "inch": INCH_M,
    "inches": INCH_M,
    "m": 1.0,
    "cm": 0.01,
    "mm": 1e-3,
}
# An export cut short may lack cells at the top or bottom of its Mach range: up to this
# fraction of the Mach values (at least one) may be dropped there; any other hole is an error.
_MAX_EDGE_TRIM = 0.01
MAX_CD = 50.0  # plausibility bound of a drag coefficient (SPEC §7)


@dataclass(frozen=True, eq=False)
class RasaeroData:
    """Coefficients on the (Mach, alpha) grid; CP in metres from the nose tip."""

    mach: np.ndarray  # (M,)
    alpha_deg: np.ndarray  # (A,)
    cd_power_off: np.ndarray  # (M, A)
    cd_power_on: np.ndarray
    cn: np.ndarray
    cn_alpha_per_rad: np.ndarray
    cp_m: np.ndarray
    reynolds: np.ndarray | None
    source: str


def _normalise(header: str) -> tuple[str, str]:
    """(name, unit): lower case without blanks; a trailing unit in parentheses split off."""
    name = re.sub(r"[\s_\-]", "", header.lower())
    unit = ""
    while (m := re.search(r"\(([^()]*)\)$", name)) and m.group(1) in _UNITS:
        unit = unit or m.group(1)
        name = name[: m.start()]
    return name, unit


def _column_map(path: str | Path, line: int, header: list[str]) -> tuple[dict[str, int], str]:
    """Column index of every field (Reynolds optional) and the unit of CP."""
    found: dict[str, int] = {}
    cp_unit = ""
    for index, cell in enumerate(header):
        name, unit = _normalise(cell)
        for field, spellings in _COLUMNS.items():
            if name in spellings and field not in found:
                found[field] = index
                cp_unit = unit if field == "cp" else cp_unit
    missing = [_LABELS[f] for f in _COLUMNS if f not in found and f != "reynolds"]
    if missing:
        raise FormatError(
            str(path),
            line,
            f"missing column(s) {', '.join(repr(m) for m in missing)} in the header",
        )
    if cp_unit not in _CP_SCALE_M:
        raise FormatError(
            str(path), line, f"unknown unit '{cp_unit}' for CP: expected in, m, cm or mm"
        )
    return found, cp_unit


def _rows(path: str | Path, lines: list[str], start: int, columns: dict[str, int]):
    """(line number, {field: value}) of every row after line ``start``; empty Reynolds → NaN."""
    for number, line in enumerate(lines[start:], start=start + 1):
        if not line.strip():
            continue
        cells = split_row(line)
        values = {}
        for field, index in columns.items():
            cell = cells[index] if index < len(cells) else ""
            value = to_float(cell)
            if value is None and field == "reynolds" and not cell:
                value = math.nan
            if value is None or (field != "reynolds" and not math.isfinite(value)):
                raise FormatError(
                    str(path), number, f"column '{_LABELS[field]}': expected a number, got '{cell}'"
                )
            if field.startswith("cd_") and not 0.0 <= value <= MAX_CD:
                raise FormatError(str(path), number, f"column '{_LABELS[field]}': CD {value:g} is "
                                  f"outside [0, {MAX_CD:g}] (valid range and plausibility bound)")
            values[field] = value
        yield number, values


def _grid_cells(path: str | Path, lines: list[str], start: int, columns: dict[str, int]) -> dict:
    cells: dict[tuple[float, float], dict[str, float]] = {}
    for number, values in _rows(path, lines, start, columns):
        key = (round(values["mach"], 9), round(values["alpha"], 9))
        if key in cells and cells[key] != values:
            raise FormatError(
                str(path),
                number,
                f"a second, different row for Mach {key[0]:g}, alpha {key[1]:g} deg",
            )
        cells[key] = values
    if not cells:
        raise FormatError(str(path), None, "no data rows after the header")
    return cells


def _trimmed_mach(path: str | Path, mach: np.ndarray, alpha: np.ndarray, cells: dict):
    """The Mach axis without incomplete values at its ends (see _MAX_EDGE_TRIM)."""
    complete = np.array([all((m, a) in cells for a in alpha) for m in mach])
    if complete.all():
        return mach
    good = np.flatnonzero(complete)
    limit = max(1, int(_MAX_EDGE_TRIM * mach.size))
    if good.size >= 2 and np.all(complete[good[0] : good[-1] + 1]):
        if mach.size - good.size <= limit:
            return mach[good[0] : good[-1] + 1]
    interior = [
        i for i in range(mach.size) if not complete[i] and good.size and good[0] < i < good[-1]
    ]
    hole = interior[0] if interior else int(np.flatnonzero(~complete)[0])
    a = next(a for a in alpha if (mach[hole], a) not in cells)
    raise FormatError(
        str(path), None, f"incomplete grid: no row for Mach {mach[hole]:g}, alpha {a:g} deg"
    )


def read_rasaero(path: str | Path) -> RasaeroData:
    """Read a RASAero II "Aero Plots" CSV export (rows per alpha block or interleaved)."""
    lines = read_lines(path)
    header = next(i for i, line in enumerate(lines) if line.strip())
    columns, cp_unit = _column_map(path, header + 1, split_row(lines[header]))
    cells = _grid_cells(path, lines, header + 1, columns)
    alpha = np.array(sorted({a for _, a in cells}))
    mach = _trimmed_mach(path, np.array(sorted({m for m, _ in cells})), alpha, cells)

    def grid(field: str, scale: float = 1.0) -> np.ndarray:
        table = np.array([[cells[(m, a)][field] for a in alpha] for m in mach]) * scale
        table.setflags(write=False)
        return table

    return RasaeroData(
        mach=mach,
        alpha_deg=alpha,
        cd_power_off=grid("cd_power_off"),
        cd_power_on=grid("cd_power_on"),
        cn=grid("cn"),
        cn_alpha_per_rad=grid("cn_alpha"),
        cp_m=grid("cp", _CP_SCALE_M[cp_unit]),
        reynolds=grid("reynolds") if "reynolds" in columns else None,
        source=str(path),
    )
