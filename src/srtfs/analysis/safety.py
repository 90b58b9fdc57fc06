"""The range-safety report (`srtfs safety`, SPEC §7, PHYSICS §6), per body of a results store.

For each body (the top stage first, then every separated body):

- the quarter-altitude radius max(¼ × the 99th-percentile apogee AGL, 1,500 ft = 457.2 m), the
  recovery-area minimum of 14 CFR 101.25(g) for amateur rockets;
- the 3σ impact ellipse about the mean impact point (14 CFR 101.29(b)(7) asks for the impact
  area within 3σ), from the sample covariance as in ``analysis/cep.py``;
- the largest landing distance from the pad of any flight, recovery failures included;
- the share of landings outside a keep-in zone (a KML polygon file, a circle or a lat/lon list);
- the count of each outcome: ``nominal``, ``<device>_failed``, ``ignition_failed``, and each
  flight failure by its status text (``never_reached_apogee``, ...).

Every flown flight with a finite value counts (failures included): a range-safety figure is
about where anything may come down, not about the nominal flights.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from srtfs.core.phases import (
    ST_IGNITION_FAILED,
    ST_INHIBIT_ALTITUDE,
    ST_INHIBIT_SPEED,
    ST_INHIBIT_TILT,
    ST_NO_SEPARATION,
)
from srtfs.core.records import STATUS_CODES
from srtfs.errors import InputError

LAT_FIRST = " (LAT,LON: the latitude first)"
QUARTER_ALTITUDE_MIN_M = 457.2  # 1,500 ft, 14 CFR 101.25(g)
APOGEE_PERCENTILE = 99.0
SIGMA = 3.0  # 14 CFR 101.29(b)(7)


# -- which failure flags belong to which body -----------------------------------------------------

def body_devices(results) -> dict[str, list[str]]:
    """{body: [recovery device names]} from the stored config (read as YAML, no files opened);
    a store whose config cannot be read gives every ``recovery.<name>.failed`` to the top body."""
    import yaml

    bodies = results.bodies
    try:
        data = yaml.safe_load(results.config_yaml) or {}
    except yaml.YAMLError:
        data = {}
    out = {name: [] for name in bodies}
    stages = data.get("stages") if isinstance(data, dict) else None
    if isinstance(stages, list):
        for stage in stages:
            if isinstance(stage, dict) and stage.get("name") in out:
                out[stage["name"]] = [d.get("name") for d in stage.get("recovery") or []
                                      if isinstance(d, dict)]
    elif isinstance(data, dict) and isinstance(data.get("recovery"), list):
        out[bodies[0]] = [d.get("name") for d in data["recovery"] if isinstance(d, dict)]
    else:
        out[bodies[0]] = [p.split(".")[1] for p in results.params
                          if p.startswith("recovery.") and p.endswith(".failed")]
    return out


def _flag(results, path: str) -> np.ndarray | None:
    value = results.params.get(path)
    if value is None:
        return None
    return np.asarray(value, float) > 0.5


def failure_flags(results, body: str, devices: list[str]) -> dict[str, np.ndarray]:
    """{outcome label: (N,) bool} of the failure draws of ``body``: ``<device>_failed`` for its
    recovery devices, ``ignition_failed`` for its ignition (only the flags the store holds)."""
    out = {}
    for device in devices:
        flag = _flag(results, f"recovery.{device}.failed")
        if flag is not None:
            out[f"{device}_failed"] = flag
    flag = _flag(results, f"stages.{body}.ignition.failed")
    if flag is not None:
        out["ignition_failed"] = flag
    return out


def _status_label(code: int) -> str:
    text = STATUS_CODES.get(int(code), f"failure code {int(code)}").split("(")[0].strip()
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")


# the outcome keys of the staging's status codes (an upper stage unlit, no separation): short
# and the same in every body's column (the drawn failure and status 8 are one outcome)
STAGING = {ST_INHIBIT_TILT: "ignition_inhibited_tilt", ST_INHIBIT_SPEED: "ignition_inhibited_speed",
           ST_INHIBIT_ALTITUDE: "ignition_inhibited_altitude", ST_IGNITION_FAILED: "ignition_failed",
           ST_NO_SEPARATION: "stages_never_separated"}


def outcomes(status: np.ndarray, flags: dict[str, np.ndarray]) -> dict[str, int]:
    """Each flown flight counted once, by what went wrong first in its flight: its ignition
    (the drawn failure, or a staging status: inhibited, never separated), else its first
    failed recovery device (in device order), else its status failure, else ``nominal``."""
    status = np.asarray(status)
    flown = status >= 0
    label = np.full(status.size, "", dtype=object)
    for code, key in STAGING.items():  # what stopped the staging, as the flight's status says
        label[status == code] = key
    if "ignition_failed" in flags:  # the ignition comes before any recovery device
        label[(label == "") & flags["ignition_failed"] & flown] = "ignition_failed"
    for name, flag in flags.items():
        label[(label == "") & flag & flown] = name
    for code in np.unique(status[status > 0]):
        label[(label == "") & (status == code)] = _status_label(code)
    label[(label == "") & flown] = "nominal"
    counts = {"nominal": int(np.count_nonzero(label == "nominal"))}
    for name in flags:  # every failure draw the body has, even when none failed
        counts[name] = int(np.count_nonzero(label == name))
    for code in np.unique(status[status > 0]):  # flight failures that remain after the draws
        key = STAGING.get(int(code), _status_label(code))
        count = int(np.count_nonzero(label == key))
        if count and key not in counts:
            counts[key] = count
    return counts


# -- keep-in zones --------------------------------------------------------------------------------

@dataclass(frozen=True)
class KeepIn:
    """A keep-in zone in metres about the pad: a circle or polygons (inside any = inside)."""

    description: str
    circle: tuple[float, float, float] | None = None  # east_m, north_m, radius_m
    polygons: tuple = ()

    def inside(self, east_m, north_m) -> np.ndarray:
        from srtfs.analysis.zones import contains

        east, north = np.asarray(east_m, float), np.asarray(north_m, float)
        if self.circle is not None:
            e, n, r = self.circle
            return np.hypot(east - e, north - n) <= r
        out = np.zeros(east.shape, bool)
        for poly in self.polygons:
            out |= contains(east, north, poly)
        return out


def _pairs(text: str) -> list[tuple[float, float]]:
    return [lat_lon_text(item, "--keep-in") for item in text.split(";")]


def lat_lon_text(text: str, option: str) -> tuple[float, float]:
    """``"LAT,LON"`` in degrees (``lat_lon_deg`` of its two parts); ValueError for a text that
    is not two comma-separated numbers."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 2:
        raise ValueError(text)
    return lat_lon_deg(parts, option)


def lat_lon_deg(parts, option: str) -> tuple[float, float]:
    """(latitude, longitude) in degrees of two texts, each a number of degrees or an angle with
    units (``"40 deg"``, ``"0.7 rad"``); ValueError for a text that is no number, InputError
    naming ``option`` for a unit of another kind (``"40 m"``)."""
    from srtfs.config.units import parse_option, split_number

    values = []
    for part in parts:
        if split_number(part) is None:  # ("nan" is a float, refused by check_lat_lon)
            values.append(float(part))
        else:
            values.append(parse_option(part, "deg", option))
    return values[0], values[1]


def check_lat_lon(lat: float, lon: float, option: str = "--keep-in", hint: str = "") -> None:
    """InputError naming ``option`` unless -90 <= lat <= 90 and -180 <= lon <= 180 (degrees)."""
    if not -90.0 <= lat <= 90.0:
        raise InputError(f"{option}: latitude {lat:g} is outside -90..90 degrees{hint}")
    if not -180.0 <= lon <= 180.0:
        raise InputError(f"{option}: longitude {lon:g} is outside -180..180 degrees")


def keep_in_zone(text: str, site: dict) -> KeepIn:
    """``ZONE.kml`` (its polygons), ``LAT,LON,RADIUS`` (a circle; radius with units, metres
    when bare) or ``LAT,LON;LAT,LON;LAT,LON;...`` (a polygon of ≥ 3 vertices)."""
    from pathlib import Path

    from srtfs import geo
    from srtfs.analysis.zones import Polygon, read_polygons, to_enu

    lat0, lon0 = site["latitude_deg"], site["longitude_deg"]
    if text.strip().lower().endswith(".kml") or Path(text).is_file():
        found = read_polygons(text)
        for ring in (r for poly in found for r in (poly, *poly.holes)):
            for lat, lon in zip(np.asarray(ring.lat_deg, float), np.asarray(ring.lon_deg, float),
                                strict=True):
                check_lat_lon(float(lat), float(lon), f"--keep-in {Path(text).name}")
        polygons = to_enu(found, site)
        holes = sum(len(poly.holes) for poly in polygons)
        label = f"{len(polygons)} polygon(s)" + (f", {holes} hole(s) outside it" if holes else "")
        return KeepIn(f"{Path(text).name} ({label})", polygons=tuple(polygons))
    usage = ("--keep-in: expected ZONE.kml, LAT,LON,RADIUS (a circle, e.g. "
             "'32.99,-106.97,1.5 km') or LAT,LON;LAT,LON;LAT,LON (a polygon), got " + repr(text))
    parts = [p.strip() for p in text.split(",")]
    if ";" not in text and len(parts) == 3:
        from srtfs.config.units import parse_quantity

        try:
            lat, lon = lat_lon_deg(parts[:2], "--keep-in")
        except ValueError:
            raise InputError(usage) from None
        try:
            radius_m = parse_quantity(parts[2], "m")
        except InputError as exc:  # a radius of another kind ("3 kg"): named
            raise InputError(f"--keep-in: the circle's radius: {exc}") from None
        check_lat_lon(lat, lon, hint=LAT_FIRST)
        if not radius_m > 0:
            raise InputError("--keep-in: the circle's radius must be greater than 0")
        east, north = geo.geodetic_to_enu(lat0, lon0, lat, lon)
        return KeepIn(f"circle of {radius_m:g} m about {lat:g}, {lon:g}",
                      circle=(float(np.ravel(east)[0]), float(np.ravel(north)[0]), radius_m))
    try:
        pairs = _pairs(text)
    except ValueError:
        raise InputError(usage) from None
    if len(pairs) < 3:
        raise InputError("--keep-in: a polygon needs at least three LAT,LON vertices")
    for lat, lon in pairs:
        check_lat_lon(lat, lon, hint=LAT_FIRST)
    lat, lon = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    (poly,) = to_enu([Polygon("keep-in", lon, lat)], site)
    return KeepIn(f"polygon of {len(pairs)} vertices", polygons=(poly,))


# -- the report -----------------------------------------------------------------------------------

def body_safety(view, flags: dict[str, np.ndarray], zone: KeepIn | None) -> dict:
    """The safety figures of one body (a ``Results`` or a body view)."""
    from srtfs.analysis.cep import dispersion_ellipses

    status = np.asarray(view.status)
    flown = status >= 0
    apogee = np.asarray(view.events["apogee_agl_m"], float)
    apogee = apogee[flown & np.isfinite(apogee)]
    p99 = float(np.percentile(apogee, APOGEE_PERCENTILE)) if apogee.size else float("nan")
    radius = max(0.25 * p99, QUARTER_ALTITUDE_MIN_M) if apogee.size else float("nan")
    east = np.asarray(view.events["landing_east_m"], float)
    north = np.asarray(view.events["landing_north_m"], float)
    landed = flown & np.isfinite(east) & np.isfinite(north)
    east, north = east[landed], north[landed]
    ellipse = dispersion_ellipses(east, north, (SIGMA,))[0]
    nan = float("nan")
    ellipse["center_east_m"] = float(east.mean()) if east.size else nan
    ellipse["center_north_m"] = float(north.mean()) if east.size else nan
    ellipse["center_latitude_deg"] = ellipse["center_longitude_deg"] = nan  # null: no landing
    if east.size:
        from srtfs import geo

        site = view.site
        lat, lon = geo.enu_to_geodetic(site["latitude_deg"], site["longitude_deg"],
                                       ellipse["center_east_m"], ellipse["center_north_m"])
        ellipse["center_latitude_deg"] = float(np.ravel(lat)[0])
        ellipse["center_longitude_deg"] = float(np.ravel(lon)[0])
    distance = np.hypot(east, north)
    outside = None
    if zone is not None and east.size:
        outside = float(np.count_nonzero(~zone.inside(east, north)) / east.size)
    return {
        "flights": int(np.count_nonzero(flown)),
        "landings": int(east.size),
        "apogee_agl_m_p99": p99,
        "quarter_altitude_radius_m": radius,
        "ellipse_3sigma": ellipse,
        "max_landing_distance_m": float(distance.max()) if distance.size else nan,
        "outside_keep_in": outside,
        "outcomes": outcomes(status, flags),
    }


def safety_report(results, zone: KeepIn | None = None) -> dict:
    """The ``srtfs safety --json`` object: ``{"bodies": {name: {...}}}``, top stage first."""
    devices = body_devices(results)
    bodies = {}
    for name in results.bodies:
        flags = failure_flags(results, name, devices.get(name, []))
        bodies[name] = body_safety(results.body(name), flags, zone)
    out = {"bodies": bodies}
    if zone is not None:
        out["keep_in"] = zone.description
    return out


def failure_landings(results, body: str | None = None):
    """(latitude_deg, longitude_deg, labels) of the landings of ``body`` (the top stage by
    default) in flights where one of its recovery devices or its ignition failed."""
    from srtfs.analysis.cep import landing_geodetic

    name = body or results.bodies[0]
    view = results.body(name)
    flags = failure_flags(results, name, body_devices(results).get(name, []))
    east = np.asarray(view.events["landing_east_m"], float)
    north = np.asarray(view.events["landing_north_m"], float)
    landed = (np.asarray(view.status) >= 0) & np.isfinite(east) & np.isfinite(north)
    labels = np.full(east.size, "", dtype=object)
    for label, flag in flags.items():
        labels[(labels == "") & flag] = label
    index = np.flatnonzero(landed & (labels != ""))
    if index.size == 0:
        return np.zeros(0), np.zeros(0), []
    lat, lon = landing_geodetic(view, index)
    return lat, lon, [f"{labels[i]} (flight {i + 1})" for i in index]
