"""Readers of outside files: motors, RASAero II exports, CSV tables, flight logs, soundings,
forecasts (Open-Meteo JSON, ERA5/GFS netCDF) and multi-level wind tables.

Every reader raises :class:`srtfs.errors.FormatError` (path, line, message) for a file it
cannot read; values come back in SI units.
"""

from srtfs.formats.forecast import Forecast, read_forecast
from srtfs.formats.logs import FlightLog, read_flight_log
from srtfs.formats.motors import (
    MotorData,
    motor_from_table,
    read_eng,
    read_motor,
    read_rse,
    read_thrust_csv,
)
from srtfs.formats.rasaero import RasaeroData, read_rasaero
from srtfs.formats.sounding import Sounding, read_sounding
from srtfs.formats.tables import read_table_csv, table_from_inline
from srtfs.formats.winds import WindLevels, read_wind_levels

__all__ = [
    "FlightLog",
    "Forecast",
    "MotorData",
    "RasaeroData",
    "Sounding",
    "WindLevels",
    "motor_from_table",
    "read_eng",
    "read_flight_log",
    "read_forecast",
    "read_motor",
    "read_rasaero",
    "read_rse",
    "read_sounding",
    "read_table_csv",
    "read_thrust_csv",
    "read_wind_levels",
    "table_from_inline",
]
