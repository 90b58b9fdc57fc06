"""Motor thrust curves: RASP .eng, RockSim .rse, two-column CSV, inline tables."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.errors import FormatError
from srtfs.formats.files import not_regular
from srtfs.formats.tables import increasing_rows, read_lines, read_pairs, read_text, to_float

_ENG_HEADER = "designation diameter_mm length_mm delays propellant_kg total_kg manufacturer"
_CSV_SUFFIXES = (".csv", ".txt", ".dat")
MAX_THRUST_N = 1e7  # plausibility bound (SPEC §7): larger than any rocket motor flown
MAX_BURN_S = 1e4  # plausibility bound of a thrust curve's duration


@dataclass(frozen=True, eq=False)
class MotorData:
    """A motor: header data and a thrust curve starting at (0 s, 0 N) unless t = 0 is given."""

    designation: str
    manufacturer: str
    diameter_m: float  # NaN when the file does not say (CSV, inline)
    length_m: float  # NaN when the file does not say
    delays: str
    propellant_mass_kg: float | None
    total_mass_kg: float | None
    time_s: np.ndarray
    thrust_n: np.ndarray
    source: str
    mass_kg: np.ndarray | None = None  # .rse: motor mass per sample
    cg_m: np.ndarray | None = None  # .rse: CG per sample, from the motor's forward end

    @property
    def total_impulse_ns(self) -> float:
        """Trapezoidal integral of the thrust curve."""
        t, f = self.time_s, self.thrust_n
        return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))

    @property
    def burn_time_s(self) -> float:
        """The final time of the curve."""
        return float(self.time_s[-1])

    @property
    def average_thrust_n(self) -> float:
        """Total impulse over burn time."""
        return self.total_impulse_ns / self.burn_time_s


# --- the curve: shared validation -----------------------------------------------------------------


def _curve_indices(
    rows: list[tuple[int, float, float]], fail: Callable[[int, str], None]
) -> tuple[list[int], bool]:
    """Indices of the rows kept (exact repeats dropped) and whether (0, 0) must be prepended."""
    if not rows:
        fail(0, "no thrust data")
    for where, t, f in rows:
        if not (math.isfinite(t) and math.isfinite(f)):
            fail(where, f"expected finite numbers, got time {t!r}, thrust {f!r}")
        if f < 0:
            fail(where, f"negative thrust {f:g} N at t = {t:g} s")
        if f > MAX_THRUST_N:
            fail(where, f"thrust {f:g} N at t = {t:g} s is above the plausibility bound "
                        f"{MAX_THRUST_N:g} N")
        if t > MAX_BURN_S:
            fail(where, f"time {t:g} s is above the plausibility bound {MAX_BURN_S:g} s")
    if rows[0][1] < 0:
        fail(rows[0][0], f"time must not be negative, got {rows[0][1]:g} s")
    indexed = [(i, t, f) for i, (_, t, f) in enumerate(rows)]
    where = [r[0] for r in rows]
    kept = increasing_rows(indexed, lambda i, m: fail(where[i], m), "time")
    if not any(f > 0 for _, _, f in kept):
        fail(rows[0][0], "the thrust curve has no positive thrust")
    return [k[0] for k in kept], rows[0][1] > 0


def _frozen(values: Sequence[float] | np.ndarray) -> np.ndarray:
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


def _build(
    rows: list[tuple[int, float, float]],
    fail: Callable[[int, str], None],
    extras: dict[str, tuple[list[float], float]] | None = None,
    **header: object,
) -> MotorData:
    """MotorData from validated rows; ``extras`` maps a field to (per-row values, value at t=0)."""
    keep, prepend = _curve_indices(rows, fail)
    time = [rows[i][1] for i in keep]
    thrust = [rows[i][2] for i in keep]
    if prepend:
        time, thrust = [0.0, *time], [0.0, *thrust]
    fields: dict[str, np.ndarray | None] = {"mass_kg": None, "cg_m": None}
    for name, (values, at_zero) in (extras or {}).items():
        picked = [values[i] for i in keep]
        fields[name] = _frozen([at_zero, *picked] if prepend else picked)
    return MotorData(time_s=_frozen(time), thrust_n=_frozen(thrust), **header, **fields)


# the header's plausibility bounds: those of the config keys they stand for (motor.diameter, ...)
HEADER_BOUNDS = {"diameter_m": ("diameter", 20.0, "m"), "length_m": ("length", 500.0, "m"),
                 "propellant_mass_kg": ("propellant mass", 1e6, "kg"), "total_mass_kg": ("total mass", 1e6, "kg")}


def _check_header(header: dict, fail: Callable[[int, str], None], line: int | None) -> dict:
    """The header's sizes and masses: finite, not negative, within the bounds; propellant ≤ total."""
    for key, (name, high, unit) in HEADER_BOUNDS.items():
        value = header.get(key)
        if value is None or (isinstance(value, float) and math.isnan(value)):
            continue
        if not 0.0 <= value <= high:
            fail(line or 0, f"the header's {name} {value:g} {unit} lies outside the plausible 0–{high:g} {unit}")
    prop, total = header.get("propellant_mass_kg"), header.get("total_mass_kg")
    if prop is not None and total is not None and total > 0.0 and prop > total * (1.0 + 1e-9):
        fail(line or 0, f"the header's propellant mass {prop:g} kg exceeds the motor's total mass {total:g} kg")
    return header


def _file_fail(path: str | Path) -> Callable[[int, str], None]:
    def fail(line: int, message: str) -> None:
        raise FormatError(str(path), line or None, message)

    return fail


# --- choosing a motor by name -----------------------------------------------------------------------


def _core_name(designation: str) -> str:
    """'4895L1395-P' → 'L1395': the impulse class letter and average thrust, without the total
    impulse prefix and the propellant or delay suffix."""
    upper = designation.strip().upper()
    match = re.match(r"\d*([A-Z])(\d+)", upper)
    return match.group(1) + match.group(2) if match else upper.split("-")[0]


def _select(path: str | Path, designations: list[str], name: str | None) -> int:
    """Index of the motor called ``name``: exact (case-insensitive), else by core name."""
    if name is None:
        return 0
    wanted = name.strip().upper()
    for i, d in enumerate(designations):
        if d.upper() == wanted:
            return i
    close = [i for i, d in enumerate(designations) if _core_name(d) == _core_name(wanted)]
    if len(close) == 1:
        return close[0]
    listing = ", ".join(designations[i] for i in (close or range(len(designations))))
    if close:
        raise FormatError(str(path), None, f"motor name '{name}' is ambiguous: {listing}")
    raise FormatError(str(path), None, f"no motor named '{name}'; available: {listing}")


# --- RASP .eng ---------------------------------------------------------------------------------------

SHOWN_CHARS = 80  # of a bad line quoted in a message (a file of another kind has lines of kilobytes)


def _shown(line: str) -> str:
    line = line.strip()
    return line if len(line) <= SHOWN_CHARS else f"{line[:SHOWN_CHARS]}..."



def _eng_header(path: str | Path, number: int, tokens: list[str], line: str) -> dict:
    if len(tokens) < 7:
        raise FormatError(str(path), number, f"expected a header '{_ENG_HEADER}', got '{_shown(line)}'")
    values = [to_float(tokens[i]) for i in (1, 2, 4, 5)]
    if None in values or not all(math.isfinite(v) and v >= 0 for v in values):
        raise FormatError(
            str(path),
            number,
            f"expected non-negative numbers for diameter_mm length_mm propellant_kg total_kg "
            f"in the header '{_ENG_HEADER}', got '{_shown(line)}'",
        )
    dia_mm, len_mm, prop_kg, total_kg = values
    return _check_header({
        "designation": tokens[0],
        "manufacturer": " ".join(tokens[6:]),
        "diameter_m": dia_mm * 1e-3,
        "length_m": len_mm * 1e-3,
        "delays": tokens[3],
        "propellant_mass_kg": prop_kg,
        "total_mass_kg": total_kg,
    }, _file_fail(path), number)


def _eng_motors(path: str | Path, lines: list[str]) -> list[tuple[int, dict, list]]:
    """Every motor of a RASP file as (header line number, header fields, rows)."""
    motors: list[tuple[int, dict, list]] = []
    for number, raw in enumerate(lines, start=1):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        numeric = [to_float(t) for t in tokens]
        if not motors or (numeric[0] is None and len(tokens) >= 7):
            motors.append((number, _eng_header(path, number, tokens, line), []))
        elif len(tokens) != 2 or None in numeric:
            raise FormatError(
                str(path), number, f"expected two numbers 'time thrust', got '{_shown(line)}'"
            )
        else:
            motors[-1][2].append((number, numeric[0], numeric[1]))
    if not motors:
        raise FormatError(str(path), None, "no motor found (only comments or blank lines)")
    return motors


def read_eng(path: str | Path, name: str | None = None) -> MotorData:
    """A motor from a RASP .eng file: the first one, or the one called ``name``.

    ``name`` matches a designation exactly (case-insensitive), else by its core name: the total
    impulse prefix and the suffix after the average thrust are ignored ("L1395" and "4895L1395-P"
    both match "L1395-BS"); a core name shared by several motors is an error.
    """
    motors = _eng_motors(path, read_lines(path))
    chosen = _select(path, [m[1]["designation"] for m in motors], name)
    number, header, rows = motors[chosen]
    if not rows:
        raise FormatError(str(path), number, f"motor '{header['designation']}' has no thrust data")
    return _build(rows, _file_fail(path), source=str(path), **header)


# --- RockSim .rse -------------------------------------------------------------------------------------


def _parse_xml(path: str | Path, text: str) -> ET.Element:
    try:
        return ET.fromstring(text)
    except ET.ParseError as exc:
        line = exc.position[0] if exc.position else None
        reason = re.sub(r": line \d+, column \d+$", "", str(exc))
        raise FormatError(str(path), line, f"malformed XML: {reason}") from None


def _tag_lines(text: str, tag: str) -> list[int]:
    """Line numbers of the successive ``<tag`` openings (for messages)."""
    return [text.count("\n", 0, m.start()) + 1 for m in re.finditer(rf"<{tag}\b", text)]


def _attr(path, line, element: ET.Element, key: str, scale: float, required: bool):
    raw = element.get(key)
    if raw is None or not raw.strip():
        if required:
            raise FormatError(str(path), line, f"<{element.tag}> lacks the attribute '{key}'")
        return None
    value = to_float(raw)
    if value is None or not math.isfinite(value):
        raise FormatError(str(path), line, f"<{element.tag}> {key}: expected a number, got '{raw}'")
    return value * scale


def read_rse(path: str | Path, name: str | None = None) -> MotorData:
    """A motor from a RockSim .rse file (dia, len and cg in mm; masses in grams)."""
    text = read_text(path)
    root = _parse_xml(path, text)
    engines = list(root.iter("engine"))
    if not engines:
        raise FormatError(str(path), None, "no <engine> element found")
    lines = _tag_lines(text, "engine")
    chosen = _select(path, [e.get("code", "").strip() for e in engines], name)
    engine = engines[chosen]
    line = lines[chosen] if len(lines) == len(engines) else None
    code = engine.get("code", "").strip()
    if not code:
        raise FormatError(str(path), line, "<engine> lacks the attribute 'code'")
    init_kg = _attr(path, line, engine, "initWt", 1e-3, False)
    dia_m = _attr(path, line, engine, "dia", 1e-3, False)
    len_m = _attr(path, line, engine, "len", 1e-3, False)
    header = {
        "designation": code,
        "manufacturer": engine.get("mfg", "").strip(),
        "diameter_m": math.nan if dia_m is None else dia_m,
        "length_m": math.nan if len_m is None else len_m,
        "delays": engine.get("delays", "").strip(),
        "propellant_mass_kg": _attr(path, line, engine, "propWt", 1e-3, False),
        "total_mass_kg": init_kg,
    }
    _check_header(header, _file_fail(path), line)
    sample_lines = _tag_lines(text, "eng-data")
    if len(sample_lines) != len(list(root.iter("eng-data"))):
        sample_lines = []
    offset = sum(len(list(e.iter("eng-data"))) for e in engines[:chosen])
    return _rse_curve(path, engine, sample_lines[offset:], header, init_kg)


def _rse_curve(path, engine: ET.Element, lines: list[int], header: dict, init_kg) -> MotorData:
    rows, masses, cgs = [], [], []
    for k, sample in enumerate(engine.iter("eng-data")):
        line = lines[k] if k < len(lines) else None
        t = _attr(path, line, sample, "t", 1.0, True)
        f = _attr(path, line, sample, "f", 1.0, True)
        rows.append((line or 0, t, f))
        masses.append(_attr(path, line, sample, "m", 1e-3, False))
        cgs.append(_attr(path, line, sample, "cg", 1e-3, False))
    extras = {}
    if rows and None not in masses:
        extras["mass_kg"] = (masses, init_kg if init_kg is not None else masses[0])
    if rows and None not in cgs:
        extras["cg_m"] = (cgs, cgs[0])
    return _build(rows, _file_fail(path), extras, source=str(path), **header)


# --- CSV and inline ---------------------------------------------------------------------------------


def read_thrust_csv(path: str | Path) -> MotorData:
    """Two numeric columns time_s, thrust_n; optional header; designation from the file stem."""
    rows = read_pairs(path, read_lines(path), "time thrust")
    return _build(rows, _file_fail(path), **_unknown_header(Path(path).stem), source=str(path))


def _unknown_header(designation: str) -> dict:
    return {
        "designation": designation,
        "manufacturer": "",
        "diameter_m": math.nan,
        "length_m": math.nan,
        "delays": "",
        "propellant_mass_kg": None,
        "total_mass_kg": None,
    }


def motor_from_table(points: object, source: str = "inline") -> MotorData:
    """An inline ``[[t, F], ...]`` thrust curve; errors are FormatError(source, None, ...)."""

    def fail(point: int, message: str) -> None:
        raise FormatError(source, None, f"point {point}: {message}" if point else message)

    if not isinstance(points, list | tuple) or not points:
        raise FormatError(
            source, None, f"expected a list of [time_s, thrust_n] pairs, got {points!r}"
        )
    rows = []
    for i, item in enumerate(points, start=1):
        ok = isinstance(item, list | tuple) and len(item) == 2
        if not ok or any(isinstance(v, bool) or not isinstance(v, int | float) for v in item):
            fail(i, f"expected two numbers [time_s, thrust_n], got {item!r}")
        rows.append((i, float(item[0]), float(item[1])))
    return _build(rows, fail, **_unknown_header(source), source=source)


def read_motor(path: str | Path, name: str | None = None) -> MotorData:
    """Read a motor file by its suffix: .eng, .rse, or .csv/.txt/.dat (two columns)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".eng":
        return read_eng(path, name)
    if suffix == ".rse":
        return read_rse(path, name)
    if suffix in _CSV_SUFFIXES:
        return read_thrust_csv(path)
    problem = not_regular(path, "a motor file")  # a folder or a missing file: say that first
    raise FormatError(
        str(path),
        None,
        problem or f"unknown motor file type '{suffix}': expected .eng, .rse, .csv, .txt or .dat",
    )
