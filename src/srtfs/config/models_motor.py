"""Motor (solid or hybrid) and recovery devices."""

from __future__ import annotations

import re
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, PrivateAttr, model_validator

from srtfs.config.models_base import StrictModel, curve_spec
from srtfs.config.plausible import Plausible
from srtfs.config.units import Area, Dimensionless, Length, Mass, Time

Positive = Field(gt=0.0)
ThrustCurve = Annotated[Any, BeforeValidator(curve_spec(("s", "N"), "time, thrust"))]
FlowCurve = Annotated[Any, BeforeValidator(curve_spec(("s", "kg/s"), "time, mass flow"))]


class HybridPart(StrictModel):
    """Oxidizer or fuel of a hybrid: its mass, CG and mass-flow table."""

    mass: Annotated[Mass, Positive, Plausible(high=1e6, unit="kg")]
    cg: Length
    flow: FlowCurve
    _flow_data: object = PrivateAttr(default=None)

    @property
    def flow_data(self):
        """(time_s (T,), mass_flow_kgps (T,)) read at load time."""
        return self._flow_data


class Motor(StrictModel):
    thrust_curve: ThrustCurve
    name: str | None = None
    type: Literal["solid", "hybrid"] = "solid"
    position: Length
    propellant_mass: Annotated[Mass, Positive, Plausible(high=1e6, unit="kg")] | None = None
    propellant_cg: Length | None = None
    diameter: Annotated[Length, Positive, Plausible(high=20.0, unit="m")] | None = None
    length: Annotated[Length, Positive, Plausible(high=500.0, unit="m")] | None = None
    thrust_scale: Annotated[Dimensionless, Positive, Plausible(high=100.0)] = 1.0
    burn_time_scale: Annotated[Dimensionless, Positive, Plausible(high=100.0)] = 1.0
    oxidizer: HybridPart | None = None
    fuel: HybridPart | None = None
    _data: object = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _kind(self) -> Motor:
        if self.type == "hybrid":
            for part in ("oxidizer", "fuel"):
                if getattr(self, part) is None:
                    raise ValueError(f"{part}: a hybrid motor needs {part}: {{mass, cg, flow}}")
            if self.propellant_mass is not None or self.propellant_cg is not None:
                raise ValueError(
                    "propellant_mass: a hybrid's propellant is oxidizer.mass + fuel.mass"
                )
        else:
            for part in ("oxidizer", "fuel"):
                if getattr(self, part) is not None:
                    raise ValueError(f"{part}: only for type: hybrid")
        return self

    @property
    def data(self):
        """The ``MotorData`` read from ``thrust_curve`` at load time."""
        return self._data

    @property
    def propellant_mass_kg(self) -> float:
        """The propellant mass: as given, else the motor file's (a hybrid: oxidizer + fuel)."""
        if self.type == "hybrid":
            return self.oxidizer.mass + self.fuel.mass
        if self.propellant_mass is not None:
            return self.propellant_mass
        return _from_data(self._data, "propellant_mass_kg", "propellant mass", "propellant_mass")

    @property
    def length_m(self) -> float:
        if self.length is not None:
            return self.length
        return _from_data(self._data, "length_m", "motor length", "length")

    @property
    def diameter_m(self) -> float:
        if self.diameter is not None:
            return self.diameter
        return _from_data(self._data, "diameter_m", "motor diameter", "diameter")

    @property
    def propellant_cg_m(self) -> float:
        """As given, else the motor's mid-length (a hybrid: oxidizer and fuel, mass-weighted)."""
        if self.type == "hybrid":
            ox, fuel = self.oxidizer, self.fuel
            return (ox.mass * ox.cg + fuel.mass * fuel.cg) / (ox.mass + fuel.mass)
        if self.propellant_cg is not None:
            return self.propellant_cg
        return self.position - 0.5 * self.length_m


def _from_data(data, attribute: str, what: str, key: str) -> float:
    value = getattr(data, attribute, None) if data is not None else None
    if value is None or not value > 0:
        source = "an inline thrust curve gives" if str(getattr(data, "source", "")).endswith("thrust_curve") else \
            "the motor file gives"
        raise ValueError(f"{source} no {what}; set motor.{key}")
    return float(value)


_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")


class RecoveryDevice(StrictModel):
    name: str
    cd_area: Annotated[Area, Positive, Plausible(high=1e5, unit="m^2")]
    deploy: Literal["apogee", "altitude", "time"]
    delay: Annotated[Time, Field(ge=0.0), Plausible(high=1e5, unit="s")] = 0.0
    altitude: Annotated[Length, Positive, Plausible(high=1e6, unit="m")] | None = None
    time: Annotated[Time, Field(ge=0.0), Plausible(high=1e6, unit="s")] | None = None
    inflation_time: Annotated[Time, Field(ge=0.0), Plausible(high=1e4, unit="s")] = 0.0
    # chance (0..1) that the device never opens; drawn per flight as recovery.<name>.failed
    failure_probability: Annotated[Dimensionless, Field(ge=0.0, le=1.0)] = 0.0

    @model_validator(mode="after")
    def _trigger(self) -> RecoveryDevice:
        if not _NAME.match(self.name):
            raise ValueError(f"name: {self.name!r} must be a word (letters, digits, _ or -)")
        for field in ("altitude", "time"):
            given = getattr(self, field) is not None
            if self.deploy == field and not given:
                raise ValueError(f"{field}: deploy: {field} needs {field}")
            if self.deploy != field and given:
                raise ValueError(
                    f"{field}: only used with deploy: {field} (deploy is {self.deploy!r})"
                )
        return self
