"""The airframe: dimensions, mass, aerodynamics and the geometry Barrowman needs."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, PrivateAttr, model_validator

from srtfs.config.models_base import FilePath, StrictModel, TableSpec, WrittenKeys
from srtfs.config.plausible import Plausible
from srtfs.config.units import Dimensionless, Inertia, Length, Mass

Positive = Field(gt=0.0)
NoseShape = Literal["conical", "ogive", "parabolic", "elliptical", "von_karman", "haack"]


class NoseGeometry(StrictModel):
    shape: NoseShape
    length: Annotated[Length, Positive]
    shape_parameter: Dimensionless | None = None


class FinGeometry(StrictModel):
    count: Annotated[int, Field(ge=1, le=16)]
    root_chord: Annotated[Length, Positive]
    tip_chord: Annotated[Length, Field(ge=0.0)]
    span: Annotated[Length, Positive]
    sweep: Length
    position: Annotated[Length, Field(ge=0.0)]
    thickness: Annotated[Length, Field(ge=0.0)]


class BoattailGeometry(StrictModel):
    length: Annotated[Length, Positive]
    aft_diameter: Annotated[Length, Positive]
    position: Annotated[Length, Field(ge=0.0)]


class Geometry(WrittenKeys):  # (written: the unused-roughness note, ``aero_tables``)
    nose: NoseGeometry
    fins: FinGeometry | None = None
    boattail: BoattailGeometry | None = None
    roughness: Annotated[Length, Field(ge=0.0)] = 20e-6


class Aerodynamics(StrictModel):
    rasaero: FilePath | None = None
    cd_power_off: TableSpec | None = None
    cd_power_on: TableSpec | None = None
    cn_alpha: TableSpec | None = None
    cp: TableSpec | None = None
    cd: Annotated[Dimensionless, Field(ge=0.0), Plausible(high=50.0)] | None = None  # 0: legal
    barrowman: bool = False
    cd_scale: Annotated[Dimensionless, Field(ge=0.0), Plausible(high=100.0)] = 1.0
    cn_scale: Annotated[Dimensionless, Field(ge=0.0), Plausible(high=100.0)] = 1.0
    _tables: object = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _one_cd(self) -> Aerodynamics:
        if self.cd is not None and (self.cd_power_off is not None or self.cd_power_on is not None):
            raise ValueError(
                "cd: give either a constant cd or cd_power_off/cd_power_on tables, not both"
            )
        return self

    @property
    def tables(self):
        """The resolved ``AeroTables`` (built at load time from whichever form is given)."""
        return self._tables

    def has_cd_source(self) -> bool:
        return any(
            x is not None for x in (self.rasaero, self.cd_power_off, self.cd_power_on, self.cd)
        )

    def has_normal_force_source(self) -> bool:
        return self.rasaero is not None or (self.cn_alpha is not None and self.cp is not None)


class Rocket(StrictModel):
    diameter: Annotated[Length, Positive, Plausible(high=20.0, unit="m")]
    length: Annotated[Length, Positive, Plausible(high=500.0, unit="m")]
    dry_mass: Annotated[Mass, Positive, Plausible(high=1e6, unit="kg")]
    dry_cg: Length
    dry_pitch_inertia: Annotated[Inertia, Positive, Plausible(high=1e10, unit="kg m^2")]
    aerodynamics: Aerodynamics
    geometry: Geometry | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Rocket:
        within_body("dry_cg", self.dry_cg, self.length)
        if self.geometry is not None:
            self._check_geometry(self.geometry)
        aero = self.aerodynamics
        geometry_ok = self.geometry is not None
        if aero.barrowman and not geometry_ok:
            raise ValueError("aerodynamics.barrowman: needs rocket.geometry (nose, fins, ...)")
        if not aero.has_cd_source() and not (aero.barrowman and geometry_ok):
            raise ValueError(
                "aerodynamics: needs a drag coefficient: a rasaero export, cd_power_off "
                "(and cd_power_on) tables, a constant cd, or barrowman: true with rocket.geometry"
            )
        if not aero.has_normal_force_source() and not geometry_ok:
            raise ValueError(
                "aerodynamics: needs cn_alpha and cp tables, a rasaero export, "
                "or barrowman: true with rocket.geometry"
            )
        return self

    def _check_geometry(self, geometry: Geometry) -> None:
        within_body("geometry.nose.length", geometry.nose.length, self.length)
        fins, tail = geometry.fins, geometry.boattail
        if fins is not None:
            within_body(
                "geometry.fins.position",
                fins.position + fins.root_chord,
                self.length,
                "the fins' trailing edge (position + root_chord)",
            )
        if tail is not None:
            within_body(
                "geometry.boattail.position",
                tail.position + tail.length,
                self.length,
                "the boattail's aft end (position + length)",
            )
            if tail.aft_diameter >= self.diameter:
                raise ValueError(
                    "geometry.boattail.aft_diameter: must be smaller than rocket.diameter"
                )


def within_body(key: str, position_m: float, length_m: float, what: str = "the position") -> None:
    """Positions are measured from the nose tip: they lie within [0, length]."""
    tolerance_m = 1e-9 * max(length_m, 1.0)
    if not (-tolerance_m <= position_m <= length_m + tolerance_m):
        raise ValueError(
            f"{key}: {what} is {position_m:g} m, outside the body [0, {length_m:g} m] "
            "(positions are measured from the nose tip, aft positive)"
        )
