"""Multi-stage vehicles (SPEC §7 ``stages:``): separation, ignition and its inhibits.

A stage is a ``rocket`` and a ``motor`` as the top-level ones (positions measured from that
stage's own nose/top), the recovery it flies on after separation and the drag it tumbles with
when it has none. The list is bottom stage first; docs/stages.md describes how a stack flies.
"""

from __future__ import annotations

import re
from typing import Annotated, Literal

from pydantic import Field, model_validator

from srtfs.config.models_base import StrictModel
from srtfs.config.models_motor import Motor, RecoveryDevice
from srtfs.config.models_rocket import Rocket, within_body
from srtfs.config.units import Angle, Area, Dimensionless, Length, Speed, Time
from srtfs.core.records import RESERVED_BODY_NAMES

MOTOR_OVERHANG = 0.1  # the nozzle exit may stand out aft of the body by up to 10 % of its length
# Drag coefficient of a cylinder broadside to the flow at Re ~ 1e4-1e5 (Hoerner, Fluid-Dynamic
# Drag, ch. 3), on length x diameter: the default drag of a tumbling body without recovery.
BROADSIDE_CD = 1.2
ONE_STAGE_NAME = "rocket"  # the name of the only stage of a config without ``stages:``
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")
Probability = Annotated[Dimensionless, Field(ge=0.0, le=1.0)]


class Separation(StrictModel):
    """When the stage above leaves this one: ``delay`` after the trigger event."""

    trigger: Literal["burnout", "time", "altitude"] = "burnout"
    delay: Annotated[Time, Field(ge=0.0)] = 0.0
    time: Annotated[Time, Field(ge=0.0)] | None = None  # since launch
    altitude: Annotated[Length, Field(gt=0.0)] | None = None  # AGL, climbing

    @model_validator(mode="after")
    def _trigger(self) -> Separation:
        for field in ("time", "altitude"):
            given = getattr(self, field) is not None
            if self.trigger == field and not given:
                raise ValueError(f"{field}: trigger: {field} needs {field}")
            if self.trigger != field and given:
                raise ValueError(
                    f"{field}: only used with trigger: {field} (trigger is {self.trigger!r})"
                )
        return self

    def nominal_time_s(self, lower_burn_time_s: float | None) -> float | None:
        """Separation time since launch when it is known before flying (None for altitude)."""
        if self.trigger == "time":
            return float(self.time) + self.delay
        if self.trigger == "burnout" and lower_burn_time_s is not None:
            return float(lower_burn_time_s) + self.delay
        return None


class Ignition(StrictModel):
    """The motor of an upper stage starts ``delay`` after separation (or at ``time`` after
    launch), provided every inhibit given holds at that instant; else it never starts."""

    delay: Annotated[Time, Field(ge=0.0)] = 0.0
    time: Annotated[Time, Field(ge=0.0)] | None = None
    max_tilt: Annotated[Angle, Field(ge=0.0, le=180.0)] | None = None  # from the vertical
    min_speed: Annotated[Speed, Field(ge=0.0)] | None = None
    min_altitude: Annotated[Length, Field(ge=0.0)] | None = None  # AGL
    failure_probability: Probability = 0.0

    @model_validator(mode="after")
    def _one_instant(self) -> Ignition:
        if self.time is not None and "delay" in self.model_fields_set and self.delay > 0.0:
            raise ValueError("time: give either delay (after separation) or time (after launch)")
        return self


class Stage(StrictModel):
    """One stage of a stack: its airframe and motor alone, and what it does when it is free."""

    name: str
    rocket: Rocket
    motor: Motor | None = None
    separation: Separation | None = None
    ignition: Ignition | None = None
    recovery: list[RecoveryDevice] = []
    tumble_cd_area: Annotated[Area, Field(gt=0.0)] | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Stage:
        if not _NAME.match(self.name):
            raise ValueError(f"name: {self.name!r} must be a word (letters, digits, _ or -)")
        if self.name in RESERVED_BODY_NAMES:  # a separated body's store group sits beside those datasets
            raise ValueError(f"name: {self.name!r} is the name of a stored event or variable; choose "
                             "another (e.g. booster, sustainer)")
        if self.motor is None:
            raise ValueError("motor: every stage needs a motor (thrust_curve, position)")
        check_motor_in_body(self.motor, self.rocket.length)
        return self

    @property
    def tumble_drag_area_m2(self) -> float:
        """``tumble_cd_area`` when given, else the broadside estimate 1.2 x length x diameter."""
        if self.tumble_cd_area is not None:
            return float(self.tumble_cd_area)
        return BROADSIDE_CD * self.rocket.length * self.rocket.diameter


def check_motor_in_body(motor: Motor, length_m: float) -> None:
    """The motor's nozzle exit and propellant lie within the body (ValueError naming the key)."""
    if not 0.0 <= motor.position <= length_m * (1.0 + MOTOR_OVERHANG):
        raise ValueError(
            f"motor.position: the nozzle exit is at {motor.position:g} m, outside [0, "
            f"{length_m * (1.0 + MOTOR_OVERHANG):g} m]: the body's {length_m:g} m and a nozzle at most "
            f"{100 * MOTOR_OVERHANG:g} % of it beyond (positions are measured from the nose tip)"
        )
    if motor.propellant_cg is not None:
        within_body("motor.propellant_cg", motor.propellant_cg, length_m)
    for part in ("oxidizer", "fuel"):
        if getattr(motor, part) is not None:
            within_body(f"motor.{part}.cg", getattr(motor, part).cg, length_m)


def check_stack(stages: list[Stage]) -> None:
    """Rules across the stages of ``stages:`` (ValueError "stages.<name>.<key>: ...")."""
    if len(stages) < 2:
        raise ValueError(
            "stages: a single stage is not a stack; use the top-level rocket/motor/recovery"
        )
    names = [s.name for s in stages]
    for name in names:
        if names.count(name) > 1:
            raise ValueError(f"stages.{name}: stage name {name!r} is used twice")
    for i, stage in enumerate(stages):
        key = f"stages.{stage.name}"
        top = i == len(stages) - 1
        if top and stage.separation is not None:
            raise ValueError(f"{key}.separation: the top stage has nothing above it to separate")
        if top and stage.tumble_cd_area is not None:
            raise ValueError(f"{key}.tumble_cd_area: the top stage flies its own aerodynamics to the "
                             "ground; tumble_cd_area is for a stage below it, once separated")
        if not top and stage.separation is None:
            raise ValueError(f"{key}.separation: a stage with a stage above needs a separation "
                             "(trigger: burnout | time | altitude)")
        if i == 0 and stage.ignition is not None:
            raise ValueError(f"{key}.ignition: the bottom stage lights on the pad; "
                             "ignition applies to the stages above it")
    devices = [(s.name, d.name) for s in stages for d in s.recovery]
    for stage_name, device in devices:
        owners = [s for s, d in devices if d == device]
        if len(owners) > 1:
            raise ValueError(f"stages.{stage_name}.recovery: device name {device!r} is used "
                             f"twice ({', '.join(owners)}); names must be unique across stages")


def _burn_s(stage) -> float | None:
    data = stage.motor.data
    if data is None:
        return None
    return float(data.burn_time_s) * float(stage.motor.burn_time_scale)


def nominal_timeline(stages: list[Stage]) -> list[dict]:
    """Each stage's nominal ``ignition_s``, ``burnout_s`` and ``separation_s`` (since launch,
    bottom first; None where unknown before flying: after an altitude separation, or without the
    motor file read). A stage lights at launch (the bottom one) or after the separation below it,
    so a middle stage's burnout separation comes after its own ignition plus its burn."""
    out: list[dict] = []
    for i, stage in enumerate(stages):
        below = out[-1]["separation_s"] if out else None
        ignition = stage.ignition
        if i == 0:
            lit = 0.0
        elif ignition is not None and ignition.time is not None:
            lit = float(ignition.time) if below is None else max(float(ignition.time), below)
        elif below is not None:
            lit = below + (float(ignition.delay) if ignition is not None else 0.0)
        else:
            lit = None
        burn = _burn_s(stage)
        burnout = lit + burn if lit is not None and burn is not None else None
        separation = None
        if stage.separation is not None:
            separation = stage.separation.nominal_time_s(burnout)
        out.append({"ignition_s": lit, "burnout_s": burnout, "separation_s": separation})
    return out


def check_ignition_times(stages: list[Stage]) -> None:
    """An ignition ``time`` may not come before the separation it follows (motor files read)."""
    timeline = nominal_timeline(stages)
    for i, (lower, upper) in enumerate(zip(stages[:-1], stages[1:], strict=True)):
        ignition = upper.ignition
        if ignition is None or ignition.time is None:
            continue
        separation_s = timeline[i]["separation_s"]
        if separation_s is not None and ignition.time < separation_s:
            raise ValueError(
                f"stages.{upper.name}.ignition.time: {ignition.time:g} s is before the "
                f"separation from {lower.name} at {separation_s:g} s (an upper stage lights "
                "after it separates)"
            )


def one_stage(rocket: Rocket, motor: Motor, recovery: list[RecoveryDevice]) -> Stage:
    """The only stage of a config without ``stages:`` (the same objects, files attached)."""
    return Stage.model_construct(
        name=ONE_STAGE_NAME, rocket=rocket, motor=motor, separation=None, ignition=None,
        recovery=recovery, tumble_cd_area=None,
    )
