"""Multi-level wind tables: CSV with units in the header (``altitude_ft, speed_kt, ...``).

A level is (altitude, speed, direction the wind blows FROM, turbulence intensity). Columns are
found by name; the unit of each is the header's suffix (``altitude_ft``, ``speed_kt``), or a
unit in brackets (``altitude (ft)``, ``speed [km/h]``), parsed with pint. Without a unit:
metres, m/s, degrees. The turbulence intensity is a fraction (``%`` in the header: percent).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.errors import FormatError
from srtfs.formats.sounding import PLAUSIBLE
from srtfs.formats.tables import read_lines, split_row, to_float

# Column names accepted for each quantity (first word of the header cell, lower case).
_NAMES = {
    "altitude": ("altitude", "height", "alt", "z", "elevation"),
    "speed": ("speed", "wind_speed", "windspeed", "wspd"),
    "direction": ("direction", "wind_direction", "winddirection", "direction_from", "dir", "wdir"),
    "turbulence_intensity": ("turbulence_intensity", "turbulence", "intensity", "ti"),
}
_SI = {"altitude": "meter", "speed": "meter / second", "direction": "degree",
       "turbulence_intensity": "dimensionless"}
# Unit spellings of rocketry and weather files that pint does not know, or reads otherwise.
_ALIASES = {"mps": "m/s", "m_s": "m/s", "kph": "km/h", "kmh": "km/h", "km_h": "km/h",
            "kts": "knot", "kt": "knot", "kn": "knot", "knots": "knot", "fps": "ft/s",
            "pct": "percent", "%": "percent", "frac": "dimensionless", "fraction": "dimensionless",
            "deg": "degree", "degrees": "degree", "agl": "", "msl": ""}
_BRACKET = re.compile(r"^(.*?)\s*[(\[]\s*(.*?)\s*[)\]]\s*$")


@dataclass(frozen=True, eq=False)
class WindLevels:
    """Wind levels in SI: altitude (m, AGL or MSL as the config says), speed (m/s), direction
    where the wind blows from (deg, clockwise from north), turbulence intensity (sigma/U)."""

    altitude_m: np.ndarray
    speed_mps: np.ndarray
    direction_deg: np.ndarray
    turbulence_intensity: np.ndarray
    source: str


def _registry():
    from srtfs.formats.units import registry

    return registry()


def _factor(path, line: int, column: str, unit_text: str, quantity: str) -> float:
    """SI value of one header unit (pint), checked against the quantity the column holds."""
    text = _ALIASES.get(unit_text.strip().lower(), unit_text.strip())
    if not text:
        return 1.0
    ureg = _registry()
    try:
        return float(ureg.Quantity(1.0, text).to(_SI[quantity]).magnitude)
    except Exception:  # pint raises several types; the user needs one message
        raise FormatError(
            str(path), line, f"column '{column}': unit '{unit_text}' is not a unit of {quantity}"
            f" (e.g. {quantity}_{'ft' if quantity == 'altitude' else 'kt'})"
        ) from None


def _split_header(cell: str) -> tuple[str, str]:
    """('altitude', 'ft') from 'altitude_ft', 'altitude (ft)', 'Altitude [ft]'."""
    cell = cell.strip()
    match = _BRACKET.match(cell)
    if match:
        return match.group(1).strip().lower().replace(" ", "_"), match.group(2)
    low = cell.lower().replace(" ", "_")
    for names in _NAMES.values():
        for name in sorted(names, key=len, reverse=True):
            if low == name:
                return name, ""
            if low.startswith(name + "_"):
                return name, cell[len(name) + 1 :]
    return low, ""


def _columns(path, line: int, header: list[str]) -> dict[str, tuple[int, float]]:
    found: dict[str, tuple[int, float]] = {}
    for j, cell in enumerate(header):
        name, unit = _split_header(cell)
        for quantity, names in _NAMES.items():
            if name in names and quantity not in found:
                found[quantity] = (j, _factor(path, line, cell, unit, quantity))
    missing = [q for q in _NAMES if q not in found]
    if missing:
        raise FormatError(
            str(path), line, f"the header lacks {', '.join(missing)} (expected columns like "
            "'altitude_ft, speed_kt, direction_deg, turbulence_intensity')"
        )
    return found


def read_wind_levels(path: str | Path) -> WindLevels:
    """Wind levels from a CSV whose header names the columns and carries their units."""
    lines = read_lines(path)
    start = next(i for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#"))
    cols = _columns(path, start + 1, split_row(lines[start]))
    rows = []
    for number, line in enumerate(lines[start + 1 :], start=start + 2):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = split_row(line)
        row = []
        for quantity, (j, factor) in cols.items():
            value = to_float(cells[j]) if j < len(cells) else None
            if value is None or not math.isfinite(value):
                cell = cells[j] if j < len(cells) else ""
                raise FormatError(str(path), number, f"{quantity}: expected a number, got '{cell}'")
            row.append(value * factor)
        rows.append((number, row))
    if not rows:
        raise FormatError(str(path), None, "no wind levels after the header")
    data = np.array([r for _, r in rows], dtype=float)
    problem = check_levels(data[:, 0], data[:, 1], data[:, 3])
    if problem:
        index, message = problem
        raise FormatError(str(path), rows[index][0], message)
    return WindLevels(data[:, 0], data[:, 1], data[:, 2] % 360.0, data[:, 3], source=str(path))


MAX_SPEED_MPS = PLAUSIBLE["wind speed"][1]  # a weather file's bound, for levels and tables too


def check_levels(altitude_m, speed_mps, intensity) -> tuple[int, str] | None:
    """(row index, message) of the first bad level, or None: altitudes strictly increasing,
    speeds in [0, MAX_SPEED_MPS], turbulence intensity in [0, 1]."""
    for i in range(len(altitude_m)):
        if i and altitude_m[i] <= altitude_m[i - 1]:
            return i, (f"altitudes must strictly increase: {altitude_m[i]:g} m after "
                       f"{altitude_m[i - 1]:g} m")
        if speed_mps[i] < 0:
            return i, f"speed must not be negative, got {speed_mps[i]:g} m/s"
        if speed_mps[i] > MAX_SPEED_MPS:
            return i, (f"speed {speed_mps[i]:g} m/s is implausible (at most {MAX_SPEED_MPS:g} m/s, twice the "
                       "fastest jet streams: a unit slip?)")
        if not 0.0 <= intensity[i] <= 1.0:
            return i, f"turbulence_intensity must be in [0, 1], got {intensity[i]:g}"
    return None
