"""Open-Meteo JSON responses (forecast API and ensemble API) → :class:`Forecast`.

Pressure-level variables ``wind_speed_<P>hPa``, ``wind_direction_<P>hPa``,
``geopotential_height_<P>hPa``, ``temperature_<P>hPa`` and optionally
``relative_humidity_<P>hPa``, each with a ``_memberNN`` suffix in an ensemble response (the
control member has none); surface values ``surface_pressure``, ``temperature_2m``,
``relative_humidity_2m``, ``wind_speed_10m``, ``wind_direction_10m`` where present. Units are
read from ``hourly_units``. Geopotential heights become geometric heights, z = r0 H/(r0 − H).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from srtfs.core import atmosphere
from srtfs.errors import FormatError
from srtfs.formats.forecast import Forecast, Surface
from srtfs.formats.tables import KNOT_MPS, read_text

_LEVEL_VAR = re.compile(
    r"^(temperature|relative_humidity|wind_?speed|wind_?direction|geopotential_height)"
    r"_(\d+(?:\.\d+)?)hPa(?:_member(\d+))?$"
)
_SURFACE_VAR = re.compile(
    r"^(surface_pressure|temperature_2m|relative_humidity_2m|wind_?speed_10m|wind_?direction_10m)"
    r"(?:_member(\d+))?$"
)
REQUIRED = ("wind_speed", "wind_direction", "geopotential_height", "temperature")
# Open-Meteo's unit labels (``hourly_units``) → (scale, offset) to SI.
_SPEED = {"km/h": (1 / 3.6, 0.0), "m/s": (1.0, 0.0), "kn": (KNOT_MPS, 0.0),
          "kt": (KNOT_MPS, 0.0), "mp/h": (0.44704, 0.0), "mph": (0.44704, 0.0)}
_TEMPERATURE = {"°C": (1.0, 273.15), "°F": (5 / 9, 273.15 - 32 * 5 / 9), "K": (1.0, 0.0)}
_UNITS = {
    "wind_speed": _SPEED,
    "temperature": _TEMPERATURE,
    "wind_direction": {"°": (1.0, 0.0), "deg": (1.0, 0.0)},
    "geopotential_height": {"m": (1.0, 0.0), "gpm": (1.0, 0.0), "ft": (0.3048, 0.0)},
    "relative_humidity": {"%": (0.01, 0.0)},
    "surface_pressure": {"hPa": (100.0, 0.0), "Pa": (1.0, 0.0), "kPa": (1000.0, 0.0)},
}
_DEFAULT_UNIT = {"wind_speed": "km/h", "temperature": "°C", "wind_direction": "°",
                 "geopotential_height": "m", "relative_humidity": "%", "surface_pressure": "hPa"}
_SURFACE_KIND = {"surface_pressure": "surface_pressure", "temperature_2m": "temperature",
                 "relative_humidity_2m": "relative_humidity", "wind_speed_10m": "wind_speed",
                 "wind_direction_10m": "wind_direction"}


def _kind(name: str) -> str:
    return name.replace("windspeed", "wind_speed").replace("winddirection", "wind_direction")


def _json_type(value) -> str:
    """How a JSON value reads in a message: a list, an object, text, a number, true, null."""
    if isinstance(value, bool):
        return "true/false"
    return {list: "a list", dict: "an object", str: "text", int: "a number", float: "a number",
            type(None): "null"}.get(type(value), type(value).__name__)


def _response(path: Path) -> dict:
    try:
        data = json.loads(read_text(path))
    except json.JSONDecodeError as exc:
        raise FormatError(str(path), exc.lineno, f"not valid JSON ({exc.msg})") from None
    if isinstance(data, list):
        if len(data) != 1:
            raise FormatError(str(path), None, f"holds {len(data)} locations; download one "
                              "location per file")
        data = data[0]
    if not isinstance(data, dict):
        raise FormatError(str(path), None, "not an Open-Meteo response (expected a JSON object)")
    if data.get("error"):
        raise FormatError(str(path), None, f"is an Open-Meteo error: {data.get('reason', '?')}")
    if "hourly" in data and not isinstance(data["hourly"], dict):
        raise FormatError(str(path), None, "hourly: expected an object of variables (name: list of "
                          f"values, one per time), got {_json_type(data['hourly'])}")
    if not isinstance(data.get("hourly"), dict) or "time" not in data["hourly"]:
        raise FormatError(str(path), None, "not an Open-Meteo response: no 'hourly' with 'time'")
    if data.get("hourly_units") is not None and not isinstance(data["hourly_units"], dict):
        raise FormatError(str(path), None, "hourly_units: expected an object of units (name: unit), "
                          f"got {_json_type(data['hourly_units'])}")
    return data


def _unit(path: Path, data: dict, name: str, default: str) -> str:
    """``hourly_units[name]`` (``default`` when absent), refused unless it is text."""
    unit = (data.get("hourly_units") or {}).get(name, default)
    if not isinstance(unit, str):
        raise FormatError(str(path), None, f"hourly_units.{name}: expected a unit as text (e.g. "
                          f"'{default}'), got {_json_type(unit)}")
    return unit


def _scalars(path: Path, name: str, raw: list, what: str) -> None:
    """Refuse a list, object or true/false where each entry of ``hourly.<name>`` is one value."""
    for i, value in enumerate(raw):
        if isinstance(value, (list, dict, bool)):
            raise FormatError(str(path), None, f"hourly.{name}: expected {what}, got "
                              f"{_json_type(value)} at entry {i}")


def _offset_s(path: Path, data: dict) -> int:
    """``utc_offset_seconds`` (0 when absent), a whole number of seconds or refused."""
    value = data.get("utc_offset_seconds", 0) or 0
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
        raise FormatError(str(path), None, "utc_offset_seconds: expected a whole number of seconds, "
                          f"got {value!r}")
    return int(value)


def _times(path: Path, data: dict) -> np.ndarray:
    raw = data["hourly"]["time"]
    if not isinstance(raw, list):
        raise FormatError(str(path), None, f"hourly.time: expected a list of times, got {type(raw).__name__}")
    _scalars(path, "time", raw, "one time per entry (ISO 8601 text or unix seconds)")
    units = _unit(path, data, "time", "iso8601")
    zoned = any(isinstance(r, str) and re.search(r"(Z|z|[+-]\d\d:?\d\d)$", r.strip()) for r in raw)
    if zoned:  # times that carry their zone (Z, +02:00) are UTC once converted: no offset to apply
        from srtfs.formats.forecast import utc_time

        try:
            raw = [int(utc_time(r).astype("int64")) for r in raw]
        except (ValueError, TypeError):
            raise FormatError(str(path), None, "hourly.time: expected ISO 8601 times") from None
        units = "unixtime"
    try:
        if units == "unixtime" or (raw and isinstance(raw[0], (int, float))):
            times = np.array(raw, dtype="int64").astype("datetime64[s]")
        else:
            times = np.array(raw, dtype="datetime64[s]")
    except (ValueError, TypeError):
        raise FormatError(str(path), None, "hourly.time: expected ISO 8601 times") from None
    # iso8601 times are local to the requested timezone; utc_offset_seconds brings them to UTC
    if units != "unixtime":
        times = times - np.timedelta64(_offset_s(path, data), "s")
    if times.size == 0:
        raise FormatError(str(path), None, "hourly.time is empty")
    if np.any(np.diff(times.astype("int64")) <= 0):
        raise FormatError(str(path), None, "hourly.time must increase")
    return times


# Above this a humidity is a slip (a fraction read as %, a misplaced column); up to it, the few
# per cent a model reports over saturation are clipped to saturation as before.
MAX_RELATIVE_HUMIDITY = 1.05


def _values(path: Path, data: dict, name: str, kind: str, n: int) -> np.ndarray:
    raw = data["hourly"][name]
    if not isinstance(raw, list) or len(raw) != n:
        got = len(raw) if isinstance(raw, list) else type(raw).__name__
        raise FormatError(str(path), None, f"hourly.{name} has {got} values, hourly.time has {n}")
    _scalars(path, name, raw, "one number per time")
    unit = _unit(path, data, name, _DEFAULT_UNIT[kind])
    if unit not in _UNITS[kind]:
        raise FormatError(str(path), None, f"hourly_units.{name}: unknown unit '{unit}' "
                          f"(expected one of {', '.join(_UNITS[kind])})")
    scale, offset = _UNITS[kind][unit]
    try:
        values = np.array(raw, dtype=float) * scale + offset
    except (TypeError, ValueError, OverflowError):
        raise FormatError(str(path), None, f"hourly.{name}: expected numbers") from None
    if kind == "wind_speed" and np.any(values < 0.0):  # (a negative speed would turn the wind about)
        raise FormatError(str(path), None, f"hourly.{name}: a wind speed must not be negative, got "
                          f"{raw[int(np.flatnonzero(values < 0.0)[0])]} {unit}")
    if kind == "relative_humidity":  # (clipped to saturation, or a dew point of -115 °C, silently)
        outside = np.flatnonzero((values < 0.0) | (values > MAX_RELATIVE_HUMIDITY))
        if outside.size:
            raise FormatError(str(path), None, f"hourly.{name}: a relative humidity lies within "
                              f"0-{100 * MAX_RELATIVE_HUMIDITY:g} %, got {raw[int(outside[0])]} {unit}")
    return values


def _wind(speed, direction):
    rad = np.radians(direction)
    return -speed * np.sin(rad), -speed * np.cos(rad)


def read_open_meteo(path: str | Path) -> Forecast:
    """A forecast-API or ensemble-API response saved as JSON (one location, one model)."""
    path = Path(path)
    data = _response(path)
    times = _times(path, data)
    n = times.size
    found: dict[tuple[str, float, int], str] = {}
    surface: dict[tuple[str, int], str] = {}
    for name in data["hourly"]:
        match = _LEVEL_VAR.match(name)
        if match:
            found[(_kind(match.group(1)), float(match.group(2)), int(match.group(3) or 0))] = name
            continue
        match = _SURFACE_VAR.match(name)
        if match:
            surface[(_SURFACE_KIND[_kind(match.group(1))], int(match.group(2) or 0))] = name
    if not found:
        raise FormatError(str(path), None, "has no pressure-level variables (e.g. "
                          "temperature_850hPa); request them in 'hourly=', one model per file")
    levels = sorted({lev for _, lev, _ in found}, reverse=True)  # hPa, bottom first
    members = sorted({m for _, _, m in found})
    shape = (n, len(members), len(levels))
    arrays = {kind: np.full(shape, np.nan) for kind in (*REQUIRED, "relative_humidity")}
    for mi, member in enumerate(members):
        suffix = f"_member{member:02d}" if member else ""
        for li, level in enumerate(levels):
            for kind in (*REQUIRED, "relative_humidity"):
                name = found.get((kind, level, member))
                if name is None:
                    if kind in REQUIRED:
                        label = f"{level:g}hPa{suffix}"
                        raise FormatError(str(path), None, f"lacks the variable {kind}_{label} "
                                          f"(every level and member needs {', '.join(REQUIRED)})")
                    continue
                arrays[kind][:, mi, li] = _values(path, data, name, kind, n)
    height = atmosphere.geometric_height_m(arrays["geopotential_height"])
    east, north = _wind(arrays["wind_speed"], arrays["wind_direction"])
    pressure = np.broadcast_to(np.array(levels) * 100.0, shape).copy()
    return Forecast(
        times=times, members=np.array(members, dtype=int), height_m=height, pressure_pa=pressure,
        temperature_k=arrays["temperature"], relative_humidity=arrays["relative_humidity"],
        wind_east_mps=east, wind_north_mps=north, source=str(path),
        latitude_deg=_degrees(path, data, "latitude"), longitude_deg=_degrees(path, data, "longitude"),
        surface=_surface(path, data, surface, members, n),
    )


def _degrees(path, data: dict, key: str) -> float:
    """The response's ``latitude`` or ``longitude`` (NaN when absent), a number or refused."""
    value = data.get(key, math.nan)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FormatError(str(path), None, f"{key}: expected a number of degrees, got {value!r}")
    return float(value)


def _surface(path, data, names, members, n) -> Surface | None:
    elevation = data.get("elevation")
    if names and elevation is not None and (isinstance(elevation, bool)
                                            or not isinstance(elevation, (int, float))):
        raise FormatError(str(path), None, f"elevation: expected a number of metres (the surface "
                          f"values' ground), got {elevation!r}")
    if not names or not isinstance(elevation, (int, float)) or not math.isfinite(elevation):
        return None
    needed = {kind: name for name, kind in _SURFACE_KIND.items() if kind != "relative_humidity"}
    for member in sorted({m for _, m in names}):  # (a part of the ground's values had dropped it all, silently)
        missing = [needed[kind] for kind in needed if (kind, member) not in names]
        if missing:
            suffix = f"_member{member:02d}" if member else ""
            raise FormatError(str(path), None, f"has surface values but not {', '.join(m + suffix for m in missing)}: "
                              "give the surface's pressure, 2 m temperature and 10 m wind together, or none")
    out = {}
    for key in _SURFACE_KIND.values():
        out[key] = np.full((n, len(members)), np.nan)
    for (kind, member), name in names.items():
        if member in members:
            out[kind][:, members.index(member)] = _values(path, data, name, kind, n)
    east, north = _wind(out["wind_speed"], out["wind_direction"])
    return Surface(float(elevation), out["surface_pressure"], out["temperature"],
                   out["relative_humidity"], east, north)
