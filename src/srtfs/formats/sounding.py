"""Upper-air soundings: University of Wyoming TEXT:LIST, or a CSV with named SI columns."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.errors import FormatError
from srtfs.formats.tables import KNOT_MPS, read_lines, split_row, to_float

CELSIUS_K = 273.15  # K, 0 degC (SI definition)
HPA_PA = 100.0

_CSV_REQUIRED = ("height_m", "pressure_pa", "wind_speed_mps", "wind_direction_deg")

# Absurd magnitudes a weather file's level may not hold (SI): the bounds are far outside the
# Earth's atmosphere up to 86 km (≈ 180–330 K, surface pressure ≤ 108.4 kPa, jet-stream winds
# ≤ ≈ 110 m/s), so they refuse only what is a typing or unit slip (°C read as K, km/h as m/s).
PLAUSIBLE = {"temperature": (100.0, 400.0, "K"), "pressure": (1.0, 1.2e5, "Pa"),
             "wind speed": (0.0, 200.0, "m/s")}


LOW_HEIGHT_M, LOW_PRESSURE_PA = 10_000.0, 20_000.0  # no level below 10 km MSL holds less than 20 kPa


def check_plausible(source: str, name: str, values, line=None, where="") -> None:
    """FormatError naming ``name``'s first finite value outside its ``PLAUSIBLE`` bounds: its
    line when ``line(i)`` gives it (i the flat index), and ``where`` before the message (text,
    or ``where(i)``)."""
    lo, hi, unit = PLAUSIBLE[name]
    values = np.asarray(values, dtype=float)
    with np.errstate(invalid="ignore"):
        bad = np.flatnonzero(np.isfinite(values) & ((values < lo) | (values > hi)))
    if bad.size:
        i = int(bad[0])
        value = float(values.reshape(-1)[i])
        prefix = where(i) if callable(where) else where
        raise FormatError(source, line(i) if line else None,
                          f"{prefix}{name} {value:g} {unit} lies outside the plausible {lo:g}–{hi:g} {unit}")


@dataclass(frozen=True, eq=False)
class Sounding:
    """Profiles by height above mean sea level (strictly increasing)."""

    height_m: np.ndarray
    pressure_pa: np.ndarray
    temperature_k: np.ndarray
    dewpoint_k: np.ndarray  # NaN where absent
    wind_speed_mps: np.ndarray
    wind_direction_deg: np.ndarray  # where the wind blows from, clockwise from north
    source: str


def read_sounding(path: str | Path) -> Sounding:
    """A UWyo TEXT:LIST sounding (detected by its PRES/HGHT header) or a CSV with named columns."""
    lines = read_lines(path)
    for number, line in enumerate(lines):
        tokens = line.split()
        if "PRES" in tokens and "HGHT" in tokens:
            return _uwyo(path, lines, number)
    return _csv(path, lines)


# --- University of Wyoming TEXT:LIST ------------------------------------------------------------


def _spans(header: str) -> dict[str, tuple[int, int]]:
    """Column name → (start, end) character span: fixed width, names right-aligned."""
    spans, start = {}, 0
    for match in re.finditer(r"\S+", header):
        spans[match.group()] = (start, match.end())
        start = match.end()
    return spans


def _uwyo(path: str | Path, lines: list[str], header_index: int) -> Sounding:
    spans = _spans(lines[header_index])
    for name in ("PRES", "HGHT", "TEMP", "DRCT", "SKNT"):
        if name not in spans:
            raise FormatError(str(path), header_index + 1, f"the header lacks the column {name}")
    rows = []
    for number, line in enumerate(lines[header_index + 1 :], start=header_index + 2):
        text = line.strip()
        if not text and rows:
            break
        if not text or set(text) <= {"-"} or (number == header_index + 2 and "hPa" in text):
            continue  # separator lines and the units line
        if to_float(text.split()[0]) is None:
            break  # end of the table (HTML tag, station information)
        rows.append((number, {k: _cell(path, number, line, k, s) for k, s in spans.items()}))
    kept, last = [], -math.inf
    for number, cell in rows:
        if None in (cell["PRES"], cell["HGHT"], cell["TEMP"]) or cell["HGHT"] <= last:
            continue  # incomplete level, or not above the previous one
        kept.append((number, cell))
        last = cell["HGHT"]
    if not kept:
        raise FormatError(str(path), None, "no level with pressure, height and temperature")

    def col(name: str) -> np.ndarray:
        return np.array([math.nan if c.get(name) is None else c[name] for _, c in kept])

    return _finish(
        path,
        [n for n, _ in kept],
        col("HGHT"),
        col("PRES") * HPA_PA,
        col("TEMP") + CELSIUS_K,
        col("DWPT") + CELSIUS_K,
        col("SKNT") * KNOT_MPS,
        col("DRCT"),
    )


def _cell(path, number: int, line: str, name: str, span: tuple[int, int]) -> float | None:
    text = line[span[0] : span[1]].strip()
    if not text:
        return None
    value = to_float(text)
    if value is None or not math.isfinite(value):
        raise FormatError(str(path), number, f"column {name}: expected a number, got '{text}'")
    return value


# --- CSV -------------------------------------------------------------------------------------------


def _csv(path: str | Path, lines: list[str]) -> Sounding:
    start = next(i for i, line in enumerate(lines) if line.strip())
    header = [h.strip().lower() for h in split_row(lines[start])]
    missing = [c for c in _CSV_REQUIRED if c not in header]
    if "temperature_k" not in header and "temperature_c" not in header:
        missing.append("temperature_k (or temperature_c)")
    if missing:
        raise FormatError(
            str(path),
            start + 1,
            f"not a UWyo TEXT:LIST sounding, and the CSV header lacks {', '.join(missing)}",
        )
    temp = "temperature_k" if "temperature_k" in header else "temperature_c"
    dew = next((d for d in ("dewpoint_k", "dewpoint_c") if d in header), None)
    wanted = [*_CSV_REQUIRED, temp] + ([dew] if dew else [])
    numbers, values = [], {name: [] for name in wanted}
    for number, line in enumerate(lines[start + 1 :], start=start + 2):
        if not line.strip():
            continue
        cells = split_row(line)
        for name in wanted:
            j = header.index(name)
            cell = cells[j] if j < len(cells) else ""
            value = math.nan if name == dew and not cell else to_float(cell)
            if value is None or (name != dew and not math.isfinite(value)):
                raise FormatError(
                    str(path), number, f"column {name}: expected a number, got '{cell}'"
                )
            values[name].append(value)
        numbers.append(number)
    if not numbers:
        raise FormatError(str(path), None, "no data rows after the header")
    arr = {name: np.array(v) for name, v in values.items()}
    back = np.flatnonzero(np.diff(arr["height_m"]) <= 0)
    if back.size:
        raise FormatError(str(path), numbers[back[0] + 1], "height_m must increase")
    offset = CELSIUS_K if temp == "temperature_c" else 0.0
    dew_k = np.full(len(numbers), math.nan) if dew is None else arr[dew]
    if dew == "dewpoint_c":
        dew_k = dew_k + CELSIUS_K
    return _finish(
        path,
        numbers,
        arr["height_m"],
        arr["pressure_pa"],
        arr[temp] + offset,
        dew_k,
        arr["wind_speed_mps"],
        arr["wind_direction_deg"],
    )


# --- common checks ------------------------------------------------------------------------------


def _finish(path, numbers, height, pressure, temperature, dewpoint, speed, direction) -> Sounding:
    """Check ranges, fill missing winds by interpolating the wind vector in height, freeze."""
    for name, bad_values in (
        ("pressure must be positive", pressure <= 0),
        ("temperature must be positive (K)", temperature <= 0),
        ("wind speed must not be negative", speed < 0),
    ):
        bad = np.flatnonzero(bad_values)
        if bad.size:
            raise FormatError(str(path), numbers[bad[0]], name)
    for name, values in (("pressure", pressure), ("temperature", temperature), ("temperature", dewpoint),
                         ("wind speed", speed)):
        check_plausible(str(path), name, values, lambda i: numbers[i])
    rises = np.flatnonzero(np.diff(np.asarray(pressure, float)) >= 0.0)
    if rises.size:  # (levels come sorted by height)
        i = int(rises[0]) + 1
        raise FormatError(str(path), numbers[i], f"pressure {pressure[i]:g} Pa at {height[i]:g} m is not below "
                          f"the {pressure[i - 1]:g} Pa at {height[i - 1]:g} m beneath it: pressure must fall "
                          "with height")
    low = np.flatnonzero((np.asarray(height) < LOW_HEIGHT_M) & (np.asarray(pressure) < LOW_PRESSURE_PA))
    if low.size:  # (US 1976: 26.4 kPa at 10 km; a hPa column read as Pa gives about 1 kPa there)
        i = int(low[0])
        raise FormatError(str(path), numbers[i], f"pressure {pressure[i]:g} Pa at {height[i]:g} m is implausible "
                          f"below {LOW_HEIGHT_M / 1000:g} km (at least {LOW_PRESSURE_PA / 1000:g} kPa there): "
                          "hPa in a Pa column?")
    speed, direction = _fill_wind(path, height, speed, direction)
    arrays = [
        np.asarray(a, dtype=float)
        for a in (height, pressure, temperature, dewpoint, speed, direction)
    ]
    for a in arrays:
        a.setflags(write=False)
    return Sounding(*arrays, source=str(path))


def _fill_wind(path, height, speed, direction):
    have = np.isfinite(speed) & np.isfinite(direction)
    if have.all():
        return speed, direction % 360.0
    if not have.any():
        raise FormatError(str(path), None, "no level has a wind speed and direction")
    rad = np.radians(direction[have])
    east = np.interp(height, height[have], -speed[have] * np.sin(rad))
    north = np.interp(height, height[have], -speed[have] * np.cos(rad))
    filled_speed = np.where(have, speed, np.hypot(east, north))
    filled_dir = np.where(have, direction, np.degrees(np.arctan2(-east, -north)))
    return filled_speed, filled_dir % 360.0
