"""Where and in what air: site, launch rail, wind, atmosphere."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, PrivateAttr, model_validator

from srtfs.config.models_base import FilePath, StrictModel
from srtfs.config.plausible import Plausible
from srtfs.config.units import (
    Angle,
    Dimensionless,
    Length,
    Pressure,
    Speed,
    Temperature,
    TemperatureDelta,
)

MIN_TEMPERATURE_K = 150.0  # below any surface or sounding temperature; a bare "30" is a degC slip


class Site(StrictModel):
    latitude: Annotated[Angle, Field(ge=-90.0, le=90.0)]
    longitude: Annotated[Angle, Field(ge=-180.0, le=360.0)]
    elevation: Annotated[Length, Plausible(low=-1000.0, high=1e4, unit="m")] = 0.0
    temperature: Annotated[Temperature, Plausible(high=400.0, unit="K")] | None = None
    pressure: Annotated[Pressure, Field(gt=0.0), Plausible(low=1e3, high=2e5, unit="Pa")] | None = None
    relative_humidity: Annotated[Dimensionless, Field(ge=0.0, le=1.0)] = 0.0

    @model_validator(mode="after")
    def _plausible(self) -> Site:
        if self.temperature is not None and self.temperature < MIN_TEMPERATURE_K:
            raise ValueError(
                f"temperature: {self.temperature:g} K is implausible; a bare number is in kelvin "
                f"(write '{self.temperature:g} degC' for Celsius)"
            )
        return self


class Launch(StrictModel):
    rail_length: Annotated[Length, Field(gt=0.0), Plausible(high=1000.0, unit="m")]
    elevation: Annotated[Angle, Field(gt=0.0, le=90.0)] = 90.0
    azimuth: Annotated[Angle, Field(ge=-360.0, le=360.0)] = 0.0


WindRow = tuple[Length, Speed, Angle]


class Wind(StrictModel):
    speed: Annotated[Speed, Field(ge=0.0), Plausible(high=200.0, unit="m/s")] = 0.0
    direction: Angle = 0.0
    reference_height: Annotated[Length, Field(gt=0.0), Plausible(high=1e5, unit="m")] = 10.0
    profile: Literal["constant", "power_law", "log_law", "table"] = "power_law"
    exponent: Annotated[Dimensionless, Field(ge=0.0, le=1.0)] = 0.143
    roughness_length: Annotated[Length, Field(gt=0.0)] = 0.03
    turbulence_intensity: Annotated[Dimensionless, Field(ge=0.0, le=1.0)] = 0.0
    table: list[WindRow] | None = None

    @model_validator(mode="after")
    def _profile_inputs(self) -> Wind:
        if self.profile == "table":
            if not self.table:
                raise ValueError(
                    "table: profile 'table' needs [[height_m, speed_mps, direction_deg], ...]"
                )
            heights = [row[0] for row in self.table]
            if any(b <= a for a, b in zip(heights, heights[1:], strict=False)) or heights[0] < 0:
                raise ValueError("table: heights must be >= 0 and strictly increasing")
            if any(row[1] < 0 for row in self.table):
                raise ValueError("table: speeds must be >= 0")
        elif self.table is not None:
            raise ValueError(f"table: given but profile is {self.profile!r} (set profile: table)")
        if self.profile == "log_law" and self.reference_height <= self.roughness_length:
            raise ValueError("reference_height: must exceed roughness_length for the log law")
        return self


class Atmosphere(StrictModel):
    model: Literal["standard", "sounding"] | None = None
    sounding: FilePath | None = None
    density_scale: Annotated[Dimensionless, Field(gt=0.0), Plausible(high=100.0)] = 1.0
    temperature_offset: Annotated[TemperatureDelta, Plausible(low=-200.0, high=200.0, unit="K")] = 0.0
    _sounding_data: object = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _model_inputs(self) -> Atmosphere:
        if self.model is None:
            self.model = "sounding" if self.sounding else "standard"
        if self.model == "sounding" and not self.sounding:
            raise ValueError("sounding: model 'sounding' needs sounding: <file>")
        if self.model == "standard" and self.sounding:
            raise ValueError("sounding: given but model is 'standard' (set model: sounding)")
        return self

    @property
    def sounding_data(self):
        """The ``Sounding`` read from ``sounding`` at load time (None for the standard model)."""
        return self._sounding_data
