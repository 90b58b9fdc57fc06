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
)
from srtfs.config.models_sim import Dispersion, Noise, Simulation, Uncertainty
from srtfs.config.models_site import Atmosphere, Launch, Site, Wind
from srtfs.config.models_stages import (
    Ignition,
    Separation,
    Stage,
    check_motor_in_body,
    check_stack,
    one_stage,
)

__all__ = [
    "Aerodynamics",
    "Atmosphere",
    "BoattailGeometry",
    "Config",
    "Dispersion",
    "FinGeometry",
    "Geometry",
    "HybridPart",
    "Ignition",
    "Launch",
    "Motor",
    "Noise",
    "NoseGeometry",
    "RecoveryDevice",
    "Rocket",
    "Separation",
    "Simulation",
    "Site",
    "Stage",
    "Uncertainty",
    "Wind",
]

_NAME = re.compile(r"^[^/\\\s][^/\\]*$")


class Config(StrictModel):
    """A validated config: SI floats (angles in degrees); files read by the loader."""

    name: str = "srtfs"
    site: Site
    launch: Launch
    wind: Wind = Field(default_factory=Wind)
    atmosphere: Atmosphere = Field(default_factory=Atmosphere)
    rocket: Rocket | None = None  # required without stages:, an error with them
    motor: Motor | None = None
    recovery: list[RecoveryDevice] = []
    stages: list[Stage] | None = None  # bottom stage first (models_stages.py)
    simulation: Simulation = Field(default_factory=Simulation)
    uncertainty: Uncertainty = Field(default_factory=Uncertainty)
    _source_path: Path | None = PrivateAttr(default=None)
    _source_name: str | None = PrivateAttr(default=None)  # the file as the user named it
    _base_dir: Path | None = PrivateAttr(default=None)
    _notes: list[str] = PrivateAttr(default_factory=list)
    _checked: dict | None = PrivateAttr(default=None)  # the values as last validated (``checked``)

    @field_validator("name")
    @classmethod
    def _file_name(cls, value: str) -> str:
        if not _NAME.match(value):
            raise ValueError(f"expected a name usable as a file name (no '/'), got {value!r}")
        return value

    @model_validator(mode="after")
    def _cross_checks(self) -> Config:
        if self.stages is not None:
            for key in ("rocket", "motor"):
                if getattr(self, key) is not None:
                    raise ValueError(f"{key}: with stages:, each stage has its own {key} "
                                     "(remove the top-level one)")
            if self.recovery:
                raise ValueError("recovery: with stages:, each stage has its own recovery "
                                 "(remove the top-level one)")
            check_stack(self.stages)
        else:
            for key in ("rocket", "motor"):
                if getattr(self, key) is None:
                    raise ValueError(f"{key}: required (or describe the vehicle under stages:)")
        names = [device.name for device in self.recovery]
        for name in names:
            if names.count(name) > 1:
                raise ValueError(
                    f"recovery: device name {name!r} is used twice (names must be unique)"
                )
        if self.rocket is not None:
            check_motor_in_body(self.motor, self.rocket.length)
        from srtfs.config.uncertainty import resolve_uncertainty

        resolve_uncertainty(self, final=False)
        return self

    def stage_list(self) -> list[Stage]:
        """The stages, bottom first; a config without ``stages:`` is one stage, ``"rocket"``."""
        if self.stages is not None:
            return list(self.stages)
        return [one_stage(self.rocket, self.motor, self.recovery)]

    def all_recovery(self) -> list[RecoveryDevice]:
        """Every recovery device of every stage (names are unique across stages)."""
        return [device for stage in self.stage_list() for device in stage.recovery]

    @property
    def source_path(self) -> Path | None:
        """The config file this was loaded from (None for text loaded without a file)."""
        return self._source_path

    @property
    def source_name(self) -> str | None:
        """The config file as the user named it (``configs/x.yaml``), for messages; None for
        text loaded without a file."""
        return self._source_name if self._source_name is not None else (
            str(self._source_path) if self._source_path is not None else None)

    @property
    def notes(self) -> list[str]:
        """Things the user should know about this config (keys read but unused), once each."""
        return list(self._notes)

    @property
    def base_dir(self) -> Path | None:
        """The folder relative paths were resolved against."""
        return self._base_dir

    def recovery_device(self, name: str) -> RecoveryDevice:
        for device in self.all_recovery():
            if device.name == name:
                return device
        raise KeyError(name)

    def checked(self) -> Config:
        """This config, its values noted as validated (the loader's last step)."""
        self._checked = self.model_dump()
        return self

    def assigned_since_checked(self) -> bool:
        """Whether an attribute was set directly since the config was validated (pydantic does
        not validate assignments: ``cfg.launch.elevation = 120`` is seen here)."""
        try:
            return self._checked is not None and bool(self.model_dump() != self._checked)
        except (TypeError, ValueError):  # (values that do not compare: take them as changed)
            return True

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
