"""Where and in what air: site, launch rail, wind, atmosphere."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import (
    BeforeValidator,
    Field,
    PrivateAttr,
    ValidationInfo,
    field_validator,
    model_serializer,
    model_validator,
)

from srtfs.config.models_base import FilePath, StrictModel, WrittenKeys, resolve_path
from srtfs.config.plausible import Plausible
from srtfs.config.units import (
    Angle,
    Dimensionless,
    Length,
    Pressure,
    Speed,
    Temperature,
    TemperatureDelta,
    Unit,
    UnitMismatch,
    convert,
)
from srtfs.formats.winds import MAX_SPEED_MPS

MIN_TEMPERATURE_K = 150.0  # below any surface or sounding temperature; a bare "30" is a degC slip


class Site(StrictModel):
    latitude: Annotated[Angle, Field(ge=-90.0, le=90.0)]
    longitude: Annotated[Angle, Field(ge=-180.0, le=360.0)]
    elevation: Annotated[Length, Plausible(low=-1000.0, high=1e4, unit="m")] = 0.0
    temperature: Annotated[Temperature, Plausible(high=400.0, unit="K")] | None = None
    pressure: Annotated[Pressure, Field(gt=0.0), Plausible(low=1e3, high=2e5, unit="Pa")] | None = None
    relative_humidity: Annotated[Dimensionless, Field(ge=0.0, le=1.0)] = 0.0

    @field_validator("temperature", mode="before")
    @classmethod
    def _above_absolute_zero(cls, value: Any) -> Any:
        """Below absolute zero, or colder than any air: the hint to write degC only for a bare
        number (a slip for Celsius), the value as written otherwise."""
        if value is None:
            return value
        kelvin = convert(value, Temperature.__metadata__[1])
        bare = isinstance(value, (int, float)) and not isinstance(value, bool)
        if isinstance(value, str):
            try:
                float(value)
                bare = True
            except ValueError:
                pass
        if kelvin <= 0.0:
            raise ValueError(f"{value!s} is {kelvin:g} K, at or below absolute zero")
        if kelvin < MIN_TEMPERATURE_K:
            hint = f"; a bare number is in kelvin (write '{value!s} degC' for Celsius)" if bare else \
                f" (colder than {MIN_TEMPERATURE_K:g} K: no air at a pad is)"
            raise ValueError(f"{value!s} is {kelvin:g} K: implausible{hint}")
        return kelvin

    def standard_pressure(self) -> float:
        """US 1976's pressure at the pad's elevation (Pa): the pad's pressure when none is given."""
        from srtfs.core.atmosphere import standard_atmosphere

        return float(standard_atmosphere(self.elevation)[1])

    @model_validator(mode="after")
    def _plausible(self) -> Site:
        if self.temperature is not None and self.relative_humidity > 0.0:
            from srtfs.core.atmosphere import boiling

            p = self.pressure if self.pressure is not None else self.standard_pressure()
            why = boiling(self.temperature, p, self.relative_humidity)
            if why:
                raise ValueError(f"relative_humidity: {why}")
        return self


class Launch(StrictModel):
    rail_length: Annotated[Length, Field(gt=0.0), Plausible(high=1000.0, unit="m")]
    elevation: Annotated[Angle, Field(gt=0.0, le=90.0)] = 90.0
    azimuth: Annotated[Angle, Field(ge=-360.0, le=360.0)] = 0.0


WindRow = tuple[Length, Speed, Angle]


def _wind_rows(value: Any) -> Any:
    """Each row of ``wind.table`` three values, said so (pydantic would say 'required key')."""
    if isinstance(value, list):
        for i, row in enumerate(value, start=1):
            if not isinstance(row, (list, tuple)) or len(row) != 3:
                raise ValueError(f"row {i}: expected [height, speed, direction_from], got {row!r}")
    return value
_LEVEL_UNITS = (Unit("m", "a length", "1500 ft"), Unit("m/s", "a speed", "8 kt"),
                Unit("deg", "an angle", "270 deg"), Unit("", "a pure number", "0.1"))


def _level_rows(value: Any, info: ValidationInfo) -> str | list[list[float]]:
    """A CSV path, or inline [[altitude, speed, direction_from, turbulence_intensity], ...]."""
    if isinstance(value, str):
        return resolve_path(value, info)
    if not isinstance(value, list) or not value:
        raise ValueError("expected a CSV path or a non-empty list "
                         "[[altitude, speed, direction_from, turbulence_intensity], ...]")
    rows = []
    for i, row in enumerate(value, start=1):
        if not isinstance(row, (list, tuple)) or len(row) not in (3, 4):
            raise ValueError(f"row {i}: expected [altitude, speed, direction_from, "
                             f"turbulence_intensity], got {row!r}")
        try:
            rows.append([convert(v, u) for v, u in zip(row, _LEVEL_UNITS, strict=False)])
        except UnitMismatch as exc:
            raise ValueError(f"row {i}: {exc}") from None
    return rows


class WindLevelsSpec(StrictModel):
    """Multi-level wind: levels linear in altitude, constant beyond the ends (OpenRocket 24.12)."""

    reference: Literal["agl", "msl"] = "agl"
    table: Annotated[Any, BeforeValidator(_level_rows)]

    @model_validator(mode="after")
    def _rows(self) -> WindLevelsSpec:
        if isinstance(self.table, list):
            from srtfs.formats.winds import check_levels

            alt = [r[0] for r in self.table]
            ti = [r[3] if len(r) > 3 else 0.0 for r in self.table]
            problem = check_levels(alt, [r[1] for r in self.table], ti)
            if problem:
                raise ValueError(f"table: row {problem[0] + 1}: {problem[1]}")
        return self


class Wind(WrittenKeys):  # (written: ``config.weather``'s unused-key note)
    speed: Annotated[Speed, Field(ge=0.0), Plausible(high=MAX_SPEED_MPS, unit="m/s")] = 0.0
    direction: Angle = 0.0
    reference_height: Annotated[Length, Field(gt=0.0), Plausible(high=1e5, unit="m")] = 10.0
    profile: Literal["constant", "power_law", "log_law", "table"] = "power_law"
    exponent: Annotated[Dimensionless, Field(ge=0.0, le=1.0)] = 0.143
    roughness_length: Annotated[Length, Field(gt=0.0)] = 0.03
    turbulence_intensity: Annotated[Dimensionless, Field(ge=0.0, le=1.0)] = 0.0
    table: Annotated[list[WindRow] | None, BeforeValidator(_wind_rows)] = None
    levels: WindLevelsSpec | None = None
    # set by the loader from `levels`: the resolved levels and the user's own profile keys
    _levels_data: object = PrivateAttr(default=None)
    _given: dict | None = PrivateAttr(default=None)
    @model_serializer(mode="wrap")
    def _as_written(self, handler):
        """Dump the user's keys: the table the loader derives from `levels` is not shown."""
        data = handler(self)
        if self._given is not None and isinstance(data, dict):
            for key, value in self._given.items():
                if value is None:
                    data.pop(key, None)
                else:
                    data[key] = value
        return data

    @property
    def levels_data(self):
        """``srtfs.config.weather.LevelsData`` of ``levels`` (heights AGL), or None."""
        return self._levels_data

    @model_validator(mode="after")
    def _profile_inputs(self) -> Wind:
        if self.levels is not None and (self.table is not None or self.profile == "table"):
            raise ValueError("levels: give either levels or a table profile, not both")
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
            fast = next((row[1] for row in self.table if row[1] > MAX_SPEED_MPS), None)
            if fast is not None:
                raise ValueError(f"table: speed {fast:g} m/s is implausible (at most {MAX_SPEED_MPS:g} m/s: "
                                 "a unit slip?)")
        elif self.table is not None:
            raise ValueError(f"table: given but profile is {self.profile!r} (set profile: table)")
        if self.profile == "log_law" and self.reference_height <= self.roughness_length:
            raise ValueError("reference_height: must exceed roughness_length for the log law")
        return self


def _utc_text(value: Any) -> str:
    from srtfs.formats.forecast import format_time, utc_time

    return format_time(utc_time(value))


def _launch_time(value: Any) -> str | list[str]:
    """One UTC time, or a [start, end] launch window, as 'YYYY-MM-DDTHH:MM:SSZ' text."""
    if value is None:
        return None
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise ValueError(f"expected one UTC time or a window [start, end], got {value!r}")
        start, end = _utc_text(value[0]), _utc_text(value[1])
        if end <= start:
            raise ValueError(f"the window's end {end} must come after its start {start}")
        return [start, end]
    return _utc_text(value)


_FORECAST_SUFFIXES = (".json", ".nc", ".nc4", ".netcdf", ".cdf")


def _member(value):
    """'all' or a whole number ≥ 0 (``true``/``false`` are no member: pydantic read them as 1 and 0)."""
    if value == "all" or (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
        return value
    if isinstance(value, float) and value.is_integer() and value >= 0:
        return int(value)
    raise ValueError(f"expected an ensemble member number >= 0 (0: the control run) or 'all', got {value!r}")


class Atmosphere(StrictModel):
    model: Literal["standard", "sounding", "forecast"] | None = None
    sounding: FilePath | None = None
    file: FilePath | None = None
    time: Annotated[Any, BeforeValidator(_launch_time)] = None
    member: Annotated[Literal["all"] | int, BeforeValidator(_member)] = 0  # (``_member`` checks it)
    density_scale: Annotated[Dimensionless, Field(gt=0.0), Plausible(high=100.0)] = 1.0
    temperature_offset: Annotated[TemperatureDelta, Plausible(low=-200.0, high=200.0, unit="K")] = 0.0
    _sounding_data: object = PrivateAttr(default=None)
    _forecast_data: object = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _model_inputs(self) -> Atmosphere:
        if self.model is None:  # a `file:` that is not JSON or netCDF is a sounding
            forecast = self.file and self.file.lower().endswith(_FORECAST_SUFFIXES)
            self.model = ("forecast" if forecast else "sounding") if self.file else (
                "sounding" if self.sounding else "standard")
        if self.model == "sounding" and self.file and not self.sounding:
            self.sounding, self.file = self.file, None  # `file:` is accepted for a sounding too
        if self.model == "sounding" and not self.sounding:
            raise ValueError("sounding: model 'sounding' needs sounding: <file>")
        if self.model != "sounding" and self.sounding:
            raise ValueError(f"sounding: given but model is {self.model!r} (set model: sounding)")
        if self.model == "forecast" and not self.file:
            raise ValueError("file: model 'forecast' needs file: <Open-Meteo JSON or netCDF>")
        if self.model != "forecast":
            for key in ("file", "time"):
                if getattr(self, key) is not None:
                    raise ValueError(f"{key}: given but model is {self.model!r} (set model: forecast)")
            if self.member != 0:
                raise ValueError(f"member: given but model is {self.model!r} (set model: forecast)")
        return self

    @property
    def forecast_data(self):
        """The ``srtfs.formats.Forecast`` read from ``file`` at load time (None otherwise)."""
        return self._forecast_data

    @property
    def per_flight_weather(self) -> bool:
        """True when each flight draws its launch time or ensemble member."""
        if self.model != "forecast":
            return False
        fc = self._forecast_data
        members = 1 if fc is None else len(fc.members)
        return isinstance(self.time, list) or (self.member == "all" and members > 1)

    @property
    def sounding_data(self):
        """The ``Sounding`` read from ``sounding`` at load time (None for the standard model)."""
        return self._sounding_data
