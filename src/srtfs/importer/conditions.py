"""A stored simulation's launch conditions and the design's recovery devices, as config sections.

OpenRocket writes the rod angle (from vertical) and direction in degrees, wind directions in
radians (the direction the wind blows from, clockwise from north), altitudes in metres and the
turbulence intensity as sigma/U. "Launch into wind" points the rod toward the wind.
"""

from __future__ import annotations

import math
import warnings

from srtfs.formats.openrocket import MountedMotor, Placed, Simulation, walk
from srtfs.formats.openrocket.reader import Part
from srtfs.importer.common import word

STREAMER_MAX_CD = 0.4  # OpenRocket Streamer.MAX_COMPUTED_CD
PARACHUTE_DEFAULT_CD = 0.8  # OpenRocket Parachute.DEFAULT_CD ("auto")


def _deg(rad: float) -> float:
    return math.degrees(rad) % 360.0


def site_and_air(sim: Simulation | None, notes: list[str]) -> dict:
    """``site``, ``launch``, ``wind`` and ``atmosphere`` sections."""
    if sim is None:
        notes.append("no stored simulation: site at 0 deg N 0 deg E, sea level, 1 m vertical "
                     "rod, no wind, standard atmosphere (edit the config)")
        return {"site": {"latitude": 0.0, "longitude": 0.0, "elevation": 0.0},
                "launch": {"rail_length": 1.0, "elevation": 90.0, "azimuth": 0.0},
                "wind": {"speed": 0.0, "profile": "constant"},
                "atmosphere": {"model": "standard"}}
    c = sim.condition
    site = {"latitude": c("launchlatitude", 0.0), "longitude": c("launchlongitude", 0.0),
            "elevation": c("launchaltitude", 0.0)}
    wind = _wind(sim, site["elevation"], notes)
    angle = c("launchrodangle", 0.0)
    azimuth = c("launchroddirection", 90.0) % 360.0
    into_wind = (sim.conditions.findtext("launchintowind") or "").strip().lower() == "true"
    if into_wind:
        azimuth = wind.pop("_from_deg")
        if angle > 0:
            notes.append(f"launch into wind: the rod leans {angle:g} deg toward the wind "
                         f"(azimuth {azimuth:g} deg)")
    wind.pop("_from_deg", None)
    launch = {"rail_length": c("launchrodlength", 1.0), "elevation": 90.0 - angle,
              "azimuth": azimuth}
    notes.append(f"rail: OpenRocket's launch rod length {launch['rail_length']:g} m is taken as "
                 "the guided travel (rail_length)")
    atmosphere = {"model": "standard"}
    atm = sim.conditions.find("atmosphere")
    model = (atm.get("model", "isa") if atm is not None else "isa").lower()
    if model != "isa" and atm is not None:
        temp = atm.findtext("basetemperature")
        press = atm.findtext("basepressure")
        if temp:
            site["temperature"] = float(temp)
        if press:
            site["pressure"] = float(press)
        notes.append(f"atmosphere: OpenRocket's custom base temperature/pressure "
                     f"({temp} K, {press} Pa) set at the pad; the US 1976 lapse rates apply")
    return {"site": site, "launch": launch, "wind": wind, "atmosphere": atmosphere}


def _wind(sim: Simulation, elevation_m: float, notes: list[str]) -> dict:
    cond = sim.conditions
    kind = (cond.findtext("windmodeltype") or "average").strip().lower()
    if kind.startswith("multi"):
        levels = cond.find("wind[@model='multilevel']")
        rows = []
        ref = (levels.get("altituderef", "msl") if levels is not None else "msl").lower()
        for lvl in [] if levels is None else levels.findall("windlevel"):
            height = float(lvl.get("altitude", "0")) - (elevation_m if ref == "msl" else 0.0)
            rows.append((max(height, 0.0), float(lvl.get("speed", "0")),
                         _deg(float(lvl.get("direction", "0"))),
                         float(lvl.get("standarddeviation", "0"))))
        rows.sort()
        if rows:
            table = [[h, s, d] for h, s, d, _ in rows]
            dedup = [row for i, row in enumerate(table) if i == 0 or row[0] > table[i - 1][0]]
            if len(dedup) == 1:
                dedup.append([dedup[0][0] + 1000.0, dedup[0][1], dedup[0][2]])
            speeds = [s for _, s, _, _ in rows if s > 0]
            sigma = [sd / s for _, s, _, sd in rows if s > 0]
            ti = min(sum(sigma) / len(sigma), 1.0) if speeds else 0.0
            notes.append(f"wind: OpenRocket multi-level wind ({len(rows)} levels) as a table; "
                         f"turbulence intensity {ti:.3g} (mean sigma/U of the levels)")
            return {"profile": "table", "table": dedup, "turbulence_intensity": ti,
                    "_from_deg": dedup[0][2]}
    speed = sim.condition("windaverage", 0.0)
    direction = _deg(sim.condition("winddirection", 0.0))
    ti = min(sim.condition("windturbulence", 0.0), 1.0)
    notes.append(f"wind: OpenRocket's average wind {speed:g} m/s from {direction:g} deg, "
                 f"constant with height, turbulence intensity {ti:g}")
    return {"speed": speed, "direction": direction, "profile": "constant",
            "turbulence_intensity": ti, "_from_deg": direction}


# OpenRocket's deployment events (DeployEvent, as its files spell them)
DEPLOY_EVENTS = ("launch", "ejection", "apogee", "altitude", "currentstageseparation",
                 "lowerstageseparation", "never")


def _deployment(part: Part, config_id: str | None) -> tuple[str, float, float]:
    """(event, altitude, delay), the motor configuration's own settings first; no event
    element is OpenRocket's default, the ejection charge."""
    el = part.element
    for dep in el.findall("deploymentconfiguration"):
        if dep.get("configid") == config_id:
            el = dep
            break
    raw = el.findtext("deployevent")
    event = "ejection" if raw is None else raw.strip().lower().replace("_", "").replace(" ", "")
    if event not in DEPLOY_EVENTS:
        raise part.refuse(f"<deployevent> {raw!r} is none of OpenRocket's ({', '.join(DEPLOY_EVENTS)})")
    number = {tag: 0.0 if el.findtext(tag) is None else part.checked(tag, el.findtext(tag).strip())
              for tag in ("deployaltitude", "deploydelay")}
    return event, number["deployaltitude"], number["deploydelay"]


def _cd_area(part: Part, notes: list[str]) -> float:
    cd_text = (part.text("cd") or "auto").lower()
    if part.kind == "parachute":
        area = math.pi * (part.number("diameter") / 2) ** 2
        cd = PARACHUTE_DEFAULT_CD if cd_text.startswith("auto") else part.checked("cd", cd_text)
        if cd_text.startswith("auto"):
            notes.append(f"recovery '{part.name}': CD auto, taken as OpenRocket's {cd:g}")
        return cd * area
    length, width = part.number("striplength"), part.number("stripwidth")
    if cd_text.startswith("auto"):
        material = part.material()
        density = material.density if material else 0.0
        cd = min(0.034 * ((density + 0.025) / 0.105) * (length + 1) / length, STREAMER_MAX_CD)
        notes.append(f"recovery '{part.name}': streamer CD {cd:.3g} from OpenRocket's estimate")
    else:
        cd = part.checked("cd", cd_text)
    return cd * length * width


def recovery(trees: list[Placed], motor: MountedMotor | None, burnout_s: float,
             config_id: str | None, notes: list[str], used: set[str] | None = None,
             separation_s: float | None = None) -> list[dict]:
    """The config's ``recovery`` list (deploy: apogee, altitude, or time for ejection).

    ``burnout_s``: the motor's burnout after launch; ``separation_s``: when the stage below
    leaves (a stage of a multi-stage design: "lower stage separation" deploys then); ``used``:
    device names already taken (names are unique across the stages)."""
    flight = "one-stage flight" if used is None else "flight"
    used = set() if used is None else used
    out, left_out = [], []
    for tree in trees:
        for node in walk(tree):
            part = node.part
            if part.kind not in ("parachute", "streamer"):
                continue
            event, altitude, delay = _deployment(part, config_id)
            device = {"name": word(part.name, "device", used), "cd_area": _cd_area(part, notes)}
            if device["name"] != part.name:
                notes.append(f"recovery '{part.name}' is named '{device['name']}' in the config "
                             "(names there are ASCII words: letters, digits, _ or -)")
            if event == "apogee":
                device.update(deploy="apogee", delay=delay)
            elif event == "altitude":
                device.update(deploy="altitude", altitude=altitude, delay=delay)
            elif event == "ejection" and motor is not None and motor.delay_s is not None:
                eject = burnout_s + motor.delay_s
                device.update(deploy="time", time=eject, delay=delay)
                notes.append(f"recovery '{part.name}': deploys at the ejection charge, burnout "
                             f"{burnout_s:.3g} s + delay {motor.delay_s:g} s = {eject:.3g} s "
                             "after launch")
            elif event == "launch":  # (launch + delay: always fires)
                device.update(deploy="time", time=delay, delay=0.0)
                notes.append(f"recovery '{part.name}': deploys {delay:g} s after launch")
            elif event == "lowerstageseparation" and separation_s is not None:
                device.update(deploy="time", time=separation_s, delay=delay)
                notes.append(f"recovery '{part.name}': deploys at the separation of the stage "
                             f"below, {separation_s:.3g} s after launch (nominal)")
            else:
                why = "plugged motor (no ejection charge)" if event == "ejection" else f"event '{event}'"
                notes.append(f"recovery '{part.name}' is left out: {why} never fires in a "
                             f"{flight}")
                used.discard(device["name"])
                left_out.append(part.name)
                continue
            out.append(device)
    if left_out and not out:
        warnings.warn(f"recovery: no device of the design deploys in this flight ({', '.join(left_out)} "
                      "left out, IMPORT_NOTES.md says why): the config flies without recovery", stacklevel=2)
    return out
