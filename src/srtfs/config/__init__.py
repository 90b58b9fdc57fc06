"""The YAML config: pydantic models (extra="forbid"), units (pint), loading, readable errors.

Past :func:`load_config` every quantity is an SI float (angles in degrees) and every file the
config names has been read (``cfg.motor.data``, ``cfg.rocket.aerodynamics.tables``,
``cfg.atmosphere.sounding_data``).
"""

from srtfs.config.aero_tables import AeroTables, airframe_from_config, build_aero_tables
from srtfs.config.loader import load_config, load_config_text
from srtfs.config.models import (
    Aerodynamics,
    Atmosphere,
    Config,
    Dispersion,
    Geometry,
    HybridPart,
    Launch,
    Motor,
    Noise,
    RecoveryDevice,
    Rocket,
    Simulation,
    Site,
    Uncertainty,
    Wind,
)
from srtfs.config.models_sim import NOISE_TARGETS
from srtfs.config.paths import get_path, numeric_paths, quantity_unit, set_path, with_values
from srtfs.config.units import parse_option, parse_quantity

__all__ = [
    "NOISE_TARGETS",
    "AeroTables",
    "Aerodynamics",
    "Atmosphere",
    "Config",
    "Dispersion",
    "Geometry",
    "HybridPart",
    "Launch",
    "Motor",
    "Noise",
    "RecoveryDevice",
    "Rocket",
    "Simulation",
    "Site",
    "Uncertainty",
    "Wind",
    "airframe_from_config",
    "build_aero_tables",
    "get_path",
    "load_config",
    "load_config_text",
    "numeric_paths",
    "parse_option",
    "parse_quantity",
    "quantity_unit",
    "set_path",
    "with_values",
]
