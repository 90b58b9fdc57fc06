"""OpenRocket designs (.ork): the reader, the layout of the components and their mass model.

``read_ork(path) -> Design``; ``place(design) -> [Placed]`` (one tree per stage);
``stage_mass(tree) -> MassProperties`` (structure only, no motor); ``motor_mounts(tree,
config_id) -> [MountedMotor]``. The config builder is :mod:`srtfs.importer`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from srtfs.formats.openrocket.layout import Placed, place, walk
from srtfs.formats.openrocket.mass import MassProperties, cluster_count, combine, structure
from srtfs.formats.openrocket.reader import Design, Part, Simulation, read_ork


@dataclass(frozen=True)
class MountedMotor:
    """A motor named by a mount for one motor configuration."""

    mount: str
    manufacturer: str
    designation: str
    diameter_m: float
    length_m: float
    delay_s: float | None  # ejection delay after burnout; None: plugged ("none")
    nozzle_m: float  # nozzle exit from the nose tip
    count: int  # motors in the cluster
    stage: int
    ignition_event: str
    ignition_delay_s: float


def _delay(part, text: str | None) -> float | None:
    """A motor's ejection delay (s); None for a plugged motor (OpenRocket writes ``none``)."""
    if text is None or text.strip().lower() == "none":
        return None
    try:
        float(text)
    except ValueError:
        raise part.refuse(f"motor <delay> {text.strip()!r}: seconds, or 'none' for a plugged motor") from None
    return part.checked("motor delay", text.strip())


# OpenRocket's IgnitionEvent names as it writes them (lower case, no underscores); "ejection" as
# older files spell the charge.
IGNITION_EVENTS = ("automatic", "launch", "ejectioncharge", "ejection", "burnout", "never")


def _ignition_event(part, text: str) -> str:
    event = text.strip()
    if event.lower().replace("_", "") not in IGNITION_EVENTS:
        raise part.refuse(f"<ignitionevent> {event!r} is none of OpenRocket's "
                          f"({', '.join(e for e in IGNITION_EVENTS if e != 'ejection')})")
    return event


def _number(part, tag: str, text: str | None, default: float) -> float:
    return default if text is None or not text.strip() else part.checked(tag, text.strip())


def motor_mounts(tree: Placed, config_id: str | None) -> list[MountedMotor]:
    """The motors of a stage tree in configuration ``config_id`` (None: the first listed)."""
    out = []
    for node in walk(tree):
        mount = node.part.element.find("motormount")
        if mount is None:
            continue
        motors = mount.findall("motor")
        chosen = next((m for m in motors if m.get("configid") == config_id), None)
        if chosen is None and config_id is None and motors:
            chosen = motors[0]
        if chosen is None:
            continue
        ignition = next(
            (i for i in mount.findall("ignitionconfiguration") if i.get("configid") == config_id),
            None,
        )
        event = (ignition if ignition is not None else mount).findtext("ignitionevent") or "automatic"
        delay = (ignition if ignition is not None else mount).findtext("ignitiondelay") or "0"
        part = node.part
        overhang = _number(part, "overhang", mount.findtext("overhang"), 0.0)
        count = cluster_count(node.part.text("clusterconfiguration")) if node.kind == "innertube" else 1
        out.append(
            MountedMotor(
                mount=node.part.name,
                manufacturer=(chosen.findtext("manufacturer") or "").strip(),
                designation=(chosen.findtext("designation") or "").strip(),
                diameter_m=_number(part, "motor diameter", chosen.findtext("diameter"), math.nan),
                length_m=_number(part, "motor length", chosen.findtext("length"), math.nan),
                delay_s=_delay(part, chosen.findtext("delay")),
                nozzle_m=node.x_m + node.length_m + overhang,
                count=count,
                stage=node.stage,
                ignition_event=_ignition_event(part, event),
                ignition_delay_s=_number(part, "ignitiondelay", delay, 0.0),
            )
        )
    return out


def stage_mass(tree: Placed) -> MassProperties:
    """Structure of one stage (motors excluded): mass, CG from the nose tip, pitch inertia."""
    return structure(tree)


__all__ = [
    "Design",
    "MassProperties",
    "MountedMotor",
    "Part",
    "Placed",
    "Simulation",
    "combine",
    "motor_mounts",
    "place",
    "read_ork",
    "stage_mass",
    "walk",
]
