"""The root config model (SPEC §2). Sections live in models_site/_rocket/_motor/_sim."""

from __future__ import annotations

import re
from pathlib import Path

from pydantic import Field, PrivateAttr, field_validator, model_validator

from srtfs.config.models_base import StrictModel
from srtfs.config.models_motor import HybridPart, Motor, RecoveryDevice
from srtfs.config.models_rocket import (
    Aerodynamics,
    BoattailGeometry,
    FinGeometry,
    Geometry,
    NoseGeometry,
    Rocket,
    within_body,
)
from srtfs.config.models_sim import Dispersion, Noise, Simulation, Uncertainty
from srtfs.config.models_site import Atmosphere, Launch, Site, Wind

__all__ = [
    "Aerodynamics",
    "Atmosphere",
    "BoattailGeometry",
    "Config",
    "Dispersion",
    "FinGeometry",
    "Geometry",
    "HybridPart",
    "Launch",
    "Motor",
    "Noise",
    "NoseGeometry",
    "RecoveryDevice",
    "Rocket",
    "Simulation",
    "Site",
    "Uncertainty",
    "Wind",
]

MOTOR_OVERHANG = 0.1  # the nozzle exit may stand out aft of the body by up to 10 % of its length
_NAME = re.compile(r"^[^/\\\s][^/\\]*$")


class Config(StrictModel):
    """A validated config: SI floats (angles in degrees); files read by the loader."""

    name: str = "srtfs"
    site: Site
    launch: Launch
    wind: Wind = Field(default_factory=Wind)
    atmosphere: Atmosphere = Field(default_factory=Atmosphere)
    rocket: Rocket
    motor: Motor
    recovery: list[RecoveryDevice] = []
    simulation: Simulation = Field(default_factory=Simulation)
    uncertainty: Uncertainty = Field(default_factory=Uncertainty)
    _source_path: Path | None = PrivateAttr(default=None)
    _base_dir: Path | None = PrivateAttr(default=None)
    _notes: list[str] = PrivateAttr(default_factory=list)

    @field_validator("name")
    @classmethod
    def _file_name(cls, value: str) -> str:
        if not _NAME.match(value):
            raise ValueError(f"expected a name usable as a file name (no '/'), got {value!r}")
        return value

    @model_validator(mode="after")
    def _cross_checks(self) -> Config:
        names = [device.name for device in self.recovery]
        for name in names:
            if names.count(name) > 1:
                raise ValueError(
                    f"recovery: device name {name!r} is used twice (names must be unique)"
                )
        length_m = self.rocket.length
        motor = self.motor
        if not 0.0 <= motor.position <= length_m * (1.0 + MOTOR_OVERHANG):
            raise ValueError(
                f"motor.position: the nozzle exit is at {motor.position:g} m, outside the body "
                f"[0, {length_m:g} m] (positions are measured from the nose tip)"
            )
        if motor.propellant_cg is not None:
            within_body("motor.propellant_cg", motor.propellant_cg, length_m)
        for part in ("oxidizer", "fuel"):
            if getattr(motor, part) is not None:
                within_body(f"motor.{part}.cg", getattr(motor, part).cg, length_m)
        from srtfs.config.uncertainty import resolve_uncertainty

        resolve_uncertainty(self, final=False)
        return self

    @property
    def source_path(self) -> Path | None:
        """The config file this was loaded from (None for text loaded without a file)."""
        return self._source_path

    @property
    def notes(self) -> list[str]:
        """Things the user should know about this config (keys read but unused), once each."""
        return list(self._notes)

    @property
    def base_dir(self) -> Path | None:
        """The folder relative paths were resolved against."""
        return self._base_dir

    def recovery_device(self, name: str) -> RecoveryDevice:
        for device in self.recovery:
            if device.name == name:
                return device
        raise KeyError(name)

    def user_dict(self) -> dict:
        """The config as plain data, with dispersion and noise values as the user wrote them."""
        data = self.model_dump(mode="json", exclude_none=True)
        unc = data.get("uncertainty", {})
        for section in ("dispersions", "noise"):
            for path, spec in getattr(self.uncertainty, section).items():
                unc[section][path] = dict(spec._raw) if spec._raw else unc[section][path]
        return data

    def resolved_yaml(self) -> str:
        """The resolved config (SI numbers, absolute paths) as YAML; loads back equal."""
        import yaml

        return yaml.safe_dump(self.model_dump(mode="json", exclude_none=True), sort_keys=False)
