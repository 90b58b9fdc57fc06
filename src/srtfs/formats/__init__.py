"""Readers of outside files: motors, RASAero II exports, CSV tables, flight logs, soundings,
forecasts (Open-Meteo JSON, ERA5/GFS netCDF) and multi-level wind tables.

Every reader raises :class:`srtfs.errors.FormatError` (path, line, message) for a file it
cannot read; values come back in SI units.

The names below are imported on first use (``from srtfs.formats import read_motor``), so a
module that needs only one reader, or only ``srtfs.formats.files``, does not import them all
(the forecast readers import the flight engine's atmosphere, hence numba).
"""

from __future__ import annotations

import importlib

_WHERE = {
    "Forecast": "forecast", "read_forecast": "forecast",
    "FlightLog": "logs", "read_flight_log": "logs",
    "MotorData": "motors", "motor_from_table": "motors", "read_eng": "motors",
    "read_motor": "motors", "read_rse": "motors", "read_thrust_csv": "motors",
    "RasaeroData": "rasaero", "read_rasaero": "rasaero",
    "Sounding": "sounding", "read_sounding": "sounding",
    "read_table_csv": "tables", "table_from_inline": "tables",
    "WindLevels": "winds", "read_wind_levels": "winds",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'srtfs.formats' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"srtfs.formats.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
