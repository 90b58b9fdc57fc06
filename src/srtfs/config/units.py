"""Quantities in the config: a number (already SI, angles in degrees) or a string with units.

Strings are parsed with pint once, here; past the loader every quantity is an SI float.
Each quantity type is ``Annotated[float, BeforeValidator(...), Unit(...)]``, so the unit of a
field can be read back from the model (``quantity_unit("rocket.dry_mass") == "kg"``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import BeforeValidator

from srtfs.errors import ConfigError

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")
_OFFSET_UNITS = ("degree_Celsius", "degree_Fahrenheit", "degree_Reaumur")
_FRACTIONS = ("percent", "permille", "ppm", "dimensionless")


@dataclass(frozen=True)
class Unit:
    """Marker carried by a quantity type: the SI unit of the field and what it measures."""

    unit: str  # "kg", "m", "deg", "" for a pure number
    kind: str  # "a mass"
    example: str  # "22.5 kg"
    delta: bool = False  # a temperature difference rather than an absolute temperature


# What each SI unit measures, for error messages ("expected a mass ... got '3 m' (a length)").
KINDS: dict[str, tuple[str, str]] = {
    "m": ("a length", "5.2 m"),
    "kg": ("a mass", "22.5 kg"),
    "s": ("a time", "1.5 s"),
    "deg": ("an angle", "85 deg"),
    "m/s": ("a speed", "5 m/s"),
    "m^2": ("an area", "0.6 m^2"),
    "kg m^2": ("a moment of inertia", "19 kg m^2"),
    "K": ("a temperature", "30 degC"),
    "Pa": ("a pressure", "86000 Pa"),
    "N": ("a force", "2500 N"),
    "kg/s": ("a mass flow", "1.2 kg/s"),
    "": ("a pure number", "0.3"),
}


def registry():
    """The one pint registry (``srtfs.formats.units``: created on first use, cached on disk)."""
    from srtfs.formats.units import registry as shared

    return shared()


class UnitMismatch(ValueError):
    """A value that is not a quantity of the expected dimension (message without the key)."""


def _describe(quantity) -> str:
    """'a length', 'a mass', ... for the dimension of a parsed quantity (for error messages)."""
    ureg = registry()
    if quantity.dimensionless:
        return "a fraction" if str(quantity.units) in _FRACTIONS else "an angle"
    for unit, (kind, _) in KINDS.items():
        si = unit.replace("^", "**").replace(" ", "*")
        if (
            unit not in ("", "deg")
            and quantity.dimensionality == ureg.Quantity(1.0, si).dimensionality
        ):
            return kind
    return f"units of {quantity.dimensionality}"


def _parse(text: str, expected: str):
    """A pint quantity from '6 in', '30 degC', '19 kg m^2', '2 %' (a bare number is unitless)."""
    ureg = registry()
    match = _NUMBER.match(text)
    try:
        if match is None:
            raise ValueError("no number")
        number, unit_text = float(match.group(1)), match.group(2)
        return ureg.Quantity(number, ureg.parse_units(unit_text) if unit_text else "")
    except Exception as exc:  # pint raises several types; the user needs one message
        raise UnitMismatch(f"{expected}, got {text!r} (not a number with known units)") from exc


def convert(value: Any, marker: Unit) -> float:
    """The SI float (degrees for angles) of ``value``; raises UnitMismatch with a readable text."""
    kind, example = KINDS[marker.unit]
    if marker.delta:
        kind, example = "a temperature difference", "2 K"
    expected = f"expected {kind} (e.g. '{example}' or a number in {marker.unit or 'SI'})"
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise UnitMismatch(f"{expected}, got {value!r}")
    if isinstance(value, str):
        from srtfs.formats.units import memo_key, remember, remembered

        key = memo_key(value, marker.unit, marker.delta)
        result = remembered(key)  # converted before: no need to import pint
        if result is None:
            result = _to_si(_parse(value, expected), marker, expected, value)
            if math.isfinite(result):
                remember(key, result)
    else:
        try:
            result = float(value)
        except OverflowError:  # (a whole number of 309 digits or more)
            result = math.inf
    if not math.isfinite(result):
        raise UnitMismatch(f"{expected}, got {value!r} (not a finite number)")
    return result


def _to_si(quantity, marker: Unit, expected: str, text: str) -> float:
    ureg = registry()
    unit = marker.unit
    if str(quantity.units) == "dimensionless":
        return float(quantity.magnitude)
    if marker.delta and str(quantity.units) in _OFFSET_UNITS:
        quantity = ureg.Quantity(quantity.magnitude, "delta_" + str(quantity.units))
    fraction = str(quantity.units) in _FRACTIONS
    if unit in ("", "deg") and fraction != (unit == ""):
        raise UnitMismatch(f"{expected}, got {text!r} ({_describe(quantity)})")
    target = {"deg": "degree", "": "dimensionless"}.get(
        unit, unit.replace("^", "**").replace(" ", "*")
    )
    try:
        return float(quantity.to(target).magnitude)
    except Exception as exc:
        raise UnitMismatch(f"{expected}, got {text!r} ({_describe(quantity)})") from exc


def parse_quantity(value: Any, unit: str, key: str | None = None) -> float:
    """``value`` (number or string with units) in the SI ``unit``; ConfigError names ``key``."""
    if unit not in KINDS and unit != "delta_K":
        raise ValueError(f"unknown SI unit {unit!r}; one of {sorted(KINDS)}")
    marker = Unit("K", "", "", delta=True) if unit == "delta_K" else Unit(unit, *KINDS[unit])
    try:
        return convert(value, marker)
    except UnitMismatch as exc:
        raise ConfigError(None, key, str(exc)) from None


def _quantity_type(unit: str, delta: bool = False):
    kind, example = KINDS[unit]
    marker = Unit(unit, kind, example, delta)
    return Annotated[float, BeforeValidator(lambda v: convert(v, marker)), marker]


Length = _quantity_type("m")
Mass = _quantity_type("kg")
Time = _quantity_type("s")
Angle = _quantity_type("deg")
Speed = _quantity_type("m/s")
Area = _quantity_type("m^2")
Inertia = _quantity_type("kg m^2")
Temperature = _quantity_type("K")
TemperatureDelta = _quantity_type("K", delta=True)
Pressure = _quantity_type("Pa")
Force = _quantity_type("N")
MassFlow = _quantity_type("kg/s")
Dimensionless = _quantity_type("")


def split_number(text: str) -> tuple[str, str] | None:
    """``"45 deg"`` → ("45", "deg"), ``"0.4"`` → ("0.4", ""): a value's number and its unit
    text, as the config's quantities are read; None when the text starts with no number."""
    found = _NUMBER.match(str(text))
    return (found.group(1), found.group(2)) if found else None


def parse_option(text: str, unit: str, option: str) -> float:
    """A command-line value with optional units in the SI ``unit`` (``"45 deg"``, ``"0.8 rad"``,
    ``"95 %"``): a bare number is already in ``unit`` (and needs no pint); a unit of another kind,
    or no number, raises ConfigError naming ``option``."""
    found = split_number(text)
    value = float(found[0]) if found and not found[1] else str(text).strip()
    return parse_quantity(value, unit, option)
