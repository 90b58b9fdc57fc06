"""Google Earth KML of a landing zone: site, landing points, CEP rings, ellipses, mean path."""

from __future__ import annotations

import pathlib

import numpy as np
import simplekml

from srtfs import geo
from srtfs.analysis.cep import drawn_ellipses, drawn_rings
from srtfs.render import landings_text, offset_text, zone_note

# Landing placemarks drawn at most (evenly spaced over the flights) so a 100,000-flight KML
# stays a few hundred kilobytes; the rings and ellipses use every flight.
MAX_LANDING_PLACEMARKS = 2000
RING_SEGMENTS = 72  # PHYSICS.md §6: at least 72 segments per ring

# Ring colours from the inner to the outer level (r, g, b); landings outside all rings: grey.
RING_RGB: tuple[tuple[int, int, int], ...] = (
    (26, 152, 80), (145, 207, 96), (217, 239, 139), (254, 224, 139), (252, 141, 89), (215, 48, 39),
)
OUTSIDE_RGB = (160, 160, 160)
ELLIPSE_RGB: tuple[tuple[int, int, int], ...] = ((49, 130, 189), (107, 174, 214), (158, 202, 225))
TRAJECTORY_RGB = (255, 255, 255)
FAILURE_RGB = (255, 0, 0)
FAILURE_ICON = "http://maps.google.com/mapfiles/kml/shapes/forbidden.png"
# One landing icon and trajectory colour per body of a multi-stage flight (top stage first).
BODY_ICONS = ("shaded_dot", "square", "triangle", "star", "donut")
BODY_TRAJECTORY_RGB = ((255, 255, 255), (255, 170, 0), (0, 200, 255), (200, 120, 255))


def _ring_rgb(i: int, count: int) -> tuple[int, int, int]:
    if i >= count:
        return OUTSIDE_RGB
    # spread the palette over however many levels there are
    j = round(i * (len(RING_RGB) - 1) / max(count - 1, 1))
    return RING_RGB[j]


def _kml_color(rgb: tuple[int, int, int], alpha: int = 255) -> str:
    return simplekml.Color.rgb(*rgb, a=alpha)


def _ccw(lons, lats):
    """Counter-clockwise (positive shoelace area in the lon/lat plane) closed ring; the winding
    is measured on longitudes unwrapped across the antimeridian (179.99° next to −179.99°)."""
    lons, lats = np.asarray(lons, dtype=float), np.asarray(lats, dtype=float)
    flat = np.degrees(np.unwrap(np.radians(lons)))
    area = np.sum(flat[:-1] * lats[1:] - flat[1:] * lats[:-1])
    if area < 0:
        lons, lats = lons[::-1], lats[::-1]
    if lons[0] != lons[-1] or lats[0] != lats[-1]:
        lons, lats = np.append(lons, lons[0]), np.append(lats, lats[0])
    return list(zip(lons.tolist(), lats.tolist(), strict=True))


def _polygon(folder, name: str, ring, rgb, description: str = ""):
    pol = folder.newpolygon(name=name, outerboundaryis=ring, description=description)
    pol.altitudemode = simplekml.AltitudeMode.clamptoground
    pol.tessellate = 1
    pol.style.linestyle.color = _kml_color(rgb)
    pol.style.linestyle.width = 2
    pol.style.polystyle.color = _kml_color(rgb, 40)
    return pol


def _site_folder(kml, site: dict) -> None:
    folder = kml.newfolder(name="Launch site")
    lon = (float(site["longitude_deg"]) + 180.0) % 360.0 - 180.0  # (a config may write 0..360 deg)
    pnt = folder.newpoint(name="Launch site", coords=[(lon, site["latitude_deg"])])
    pnt.description = (f"{site['latitude_deg']:.6f}, {lon:.6f}, "
                       f"elevation {site.get('elevation_m', 0.0):.0f} m")
    pnt.style.iconstyle.icon.href = "http://maps.google.com/mapfiles/kml/shapes/target.png"


def _icon(body_index: int) -> str:
    shape = BODY_ICONS[body_index % len(BODY_ICONS)]
    return f"http://maps.google.com/mapfiles/kml/shapes/{shape}.png"


def _landing_folder(kml, landings, levels: list[str], body_index: int = 0) -> None:
    lat, lon, ring = (np.asarray(a) for a in landings[:3])
    flights = np.asarray(landings[3]) if len(landings) > 3 else None  # their flight indices
    n = lat.size
    pick = np.unique(np.linspace(0, n - 1, min(n, MAX_LANDING_PLACEMARKS)).round().astype(int))
    folder = kml.newfolder(name="Landing points")
    drawn = f"all {n}" if pick.size == n else f"{pick.size} of {n} (evenly spaced)"
    folder.description = (f"Landing points drawn: {drawn}; at most {MAX_LANDING_PLACEMARKS}. "
                          + ("Colour: the smallest CEP ring holding the point." if levels else
                             "No CEP ring drawn."))
    styles = {}
    for i in pick.tolist() if n else []:
        k = int(ring[i])
        if k not in styles:
            style = simplekml.Style()
            style.iconstyle.color = _kml_color(_ring_rgb(k, len(levels)))
            style.iconstyle.scale = 0.5
            style.iconstyle.icon.href = _icon(body_index)
            style.labelstyle.scale = 0
            styles[k] = style
        where = (f"inside CEP{levels[k]}" if k < len(levels) else
                 "outside every CEP ring" if levels else "")
        label = f"flight {int(flights[i]) + 1}" if flights is not None else f"landing {i + 1}"
        pnt = folder.newpoint(name=label, coords=[(float(lon[i]), float(lat[i]))],
                              description=where)
        pnt.style = styles[k]


def _ring_folder(kml, zone: dict, note: str | None) -> None:
    """The mean landing point and the CEP rings worth drawing (``analysis.cep.drawn_rings``);
    nothing for a lone landing (its placemark is the mean)."""
    if zone["flights"] < 2:
        return
    folder = kml.newfolder(name="CEP rings")
    if note:
        folder.description = note
    mean = zone["mean_landing"]
    lat0, lon0 = mean["latitude_deg"], mean["longitude_deg"]
    pnt = folder.newpoint(name="Mean landing point", coords=[(lon0, lat0)])
    pnt.description = offset_text(mean['east_m'], mean['north_m'])
    levels = drawn_rings(zone)
    for i, (level, radius_m) in enumerate(levels):
        lons, lats = geo.geodesic_ring(lat0, lon0, radius_m, segments=RING_SEGMENTS)
        _polygon(folder, f"CEP{level} {radius_m:.0f} m", _ccw(lons, lats),
                 _ring_rgb(i, len(levels)),
                 f"{level} % of the landings lie within {radius_m:.1f} m of the mean landing point")


def _ellipse_folder(kml, zone: dict, site: dict) -> None:
    """The ellipses with an area (``analysis.cep.drawn_ellipses``); no folder without one."""
    ellipses = drawn_ellipses(zone)
    if not ellipses:
        return
    folder = kml.newfolder(name="Dispersion ellipses")
    mean = zone["mean_landing"]
    for i, e in enumerate(ellipses):
        east, north = geo.ellipse_offsets(e["semi_major_m"], e["semi_minor_m"], e["orientation_deg"],
                                          segments=RING_SEGMENTS)  # in the pad's frame, as the covariance
        lons, lats = geo.pad_polygon(site["latitude_deg"], site["longitude_deg"], mean["east_m"] + east,
                                     mean["north_m"] + north)
        name = f"{e['sigma']:g}σ ellipse {e['semi_major_m']:.0f} × {e['semi_minor_m']:.0f} m"
        desc = (f"{100 * e['probability']:.2f} % of a normal scatter; major axis bearing "
                f"{e['orientation_deg']:.1f}°")
        _polygon(folder, name, _ccw(lons, lats), ELLIPSE_RGB[min(i, len(ELLIPSE_RGB) - 1)], desc)


def _failure_folder(kml, failures) -> None:
    """Landings of the flights whose recovery (or ignition) failed, each with its label."""
    lat, lon, labels = failures
    folder = kml.newfolder(name="Failure landings")
    folder.description = (f"{landings_text(len(labels))} of flights with a failed recovery device or "
                          "ignition (failure_probability draws)")
    style = simplekml.Style()
    style.iconstyle.color = _kml_color(FAILURE_RGB)
    style.iconstyle.scale = 0.8
    style.iconstyle.icon.href = FAILURE_ICON
    for i, label in enumerate(labels):
        pnt = folder.newpoint(name=f"{label}", coords=[(float(lon[i]), float(lat[i]))])
        pnt.style = style


def _trajectory_folder(kml, trajectory, rgb=TRAJECTORY_RGB) -> None:
    folder = kml.newfolder(name="Mean trajectory")
    lon, lat, alt = (np.asarray(a, dtype=float) for a in trajectory)
    line = folder.newlinestring(name="Mean trajectory",
                                coords=list(zip(lon.tolist(), lat.tolist(), alt.tolist(),
                                                strict=True)))
    line.altitudemode = simplekml.AltitudeMode.absolute
    line.description = "Mean over the flights still flying at each output time (MSL altitude)"
    line.style.linestyle.color = _kml_color(rgb)
    line.style.linestyle.width = 3


def _zone_folders(parent, zone: dict | None, landings, trajectory, failures, body_index: int,
                  site: dict) -> None:
    """A body's folders; ``zone`` None for a body with no successful landing (its failure
    landings only: an upper stage that never lit, above a booster that landed)."""
    if zone is None:
        if failures is not None and len(failures[2]):
            _failure_folder(parent, failures)
        return
    levels = [k for k, _ in drawn_rings(zone)]
    _landing_folder(parent, landings, levels, body_index)
    if failures is not None and len(failures[2]):
        _failure_folder(parent, failures)
    _ring_folder(parent, zone, zone_note(zone))
    _ellipse_folder(parent, zone, site)
    if trajectory is not None:
        rgb = BODY_TRAJECTORY_RGB[body_index % len(BODY_TRAJECTORY_RGB)]
        _trajectory_folder(parent, trajectory, rgb)


def _summary(zone: dict | None, of: str = "") -> str:
    """'12 successful landings[ of booster]', and what the map leaves out (``zone_note``)."""
    n = 0 if zone is None else zone["flights"]
    text = f"{landings_text(n, 'successful')}{of}"
    note = None if zone is None else zone_note(zone)
    return f"{text}. {note}" if note else text


def landing_kml(path, zone: dict, site: dict, landings, trajectory=None, name: str = "srtfs",
                failures=None):
    """Write the KML of a landing zone (``analysis.cep.landing_zone``) to ``path``.

    ``landings`` is (latitude_deg, longitude_deg, ring index[, flight index]) per landing (a
    placemark is named by its flight, 1-based, as the failure landings are); ``trajectory`` is
    (lon_deg, lat_deg, altitude_msl_m) or None; ``failures`` (latitude_deg, longitude_deg,
    labels) of the failure landings, or None.
    """
    kml = simplekml.Kml(name=name)
    kml.document.description = _summary(zone)
    _site_folder(kml, site)
    _zone_folders(kml, zone, landings, trajectory, failures, 0, site)
    path = pathlib.Path(path)
    kml.save(str(path), format=False)
    return path


def bodies_kml(path, site: dict, bodies: list[dict], name: str = "srtfs"):
    """The KML of a multi-stage flight: one folder per body (top stage first), each with its
    landings (own icon), failure landings, CEP rings, ellipses and mean path (own colour).
    ``bodies``: dicts with ``name``, ``zone``, ``landings``, ``trajectory``, ``failures``."""
    kml = simplekml.Kml(name=name)
    kml.document.description = ", ".join(
        f"{b['name']}: {landings_text(0 if b['zone'] is None else b['zone']['flights'])}"
        for b in bodies)
    _site_folder(kml, site)
    for i, body in enumerate(bodies):
        folder = kml.newfolder(name=body["name"])
        folder.description = _summary(body["zone"], f" of {body['name']}")
        _zone_folders(folder, body["zone"], body["landings"], body.get("trajectory"),
                      body.get("failures"), i, site)
    path = pathlib.Path(path)
    kml.save(str(path), format=False)
    return path
