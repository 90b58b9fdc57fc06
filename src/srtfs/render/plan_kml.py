"""KML for landing-zone planning: a folder per sweep point, and an optimised pointing."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import simplekml

from srtfs import geo
from srtfs.render import landings_text, offset_text
from srtfs.render.kml import RING_RGB, RING_SEGMENTS, _ccw, _polygon, _site_folder

BASELINE_RGB = (160, 160, 160)
ZONE_RGB = (49, 130, 189)
HAZARD_RGB = (215, 48, 39)


def _latlon(site: dict, east_m: float, north_m: float) -> tuple[float, float]:
    lat, lon = geo.enu_to_geodetic(site["latitude_deg"], site["longitude_deg"], east_m, north_m)
    return float(np.ravel(lat)[0]), float(np.ravel(lon)[0])


def _zone_rings(folder, site: dict, mean: dict, cep_m: dict, label: str, rgb=None,
                landings: int | None = None) -> None:
    """Mean landing point and the CEP rings about it: none of 0 m or not finite, none from
    fewer than ``MIN_ZONE_LANDINGS`` landings (``landings``: the point's successful flights)."""
    from srtfs.analysis.cep import MIN_ZONE_LANDINGS, rings_to_draw

    east, north = mean["east_m"], mean["north_m"]
    if not (math.isfinite(east) and math.isfinite(north)):
        folder.description = "no successful landing"
        return
    lat, lon = _latlon(site, east, north)
    pnt = folder.newpoint(name=f"{label} mean landing", coords=[(lon, lat)])
    pnt.description = offset_text(east, north)
    if landings is not None and landings < MIN_ZONE_LANDINGS:
        folder.description = (f"{landings_text(landings, 'successful')}: "
                              f"CEP rings need at least {MIN_ZONE_LANDINGS}, none drawn")
        return
    rings = rings_to_draw(cep_m)
    for i, (level, radius_m) in enumerate(rings):
        lons, lats = geo.geodesic_ring(lat, lon, radius_m, segments=RING_SEGMENTS)
        colour = rgb or RING_RGB[round(i * (len(RING_RGB) - 1) / max(len(rings) - 1, 1))]
        _polygon(folder, f"{label} CEP{level} {radius_m:.0f} m", _ccw(lons, lats), colour,
                 f"{level} % of the landings lie within {radius_m:.1f} m of the mean")


def _point_label(vary: dict) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in vary.items())


def sweep_kml(path, result: dict, site: dict, name: str = "srtfs sweep") -> pathlib.Path:
    """One folder per sweep point (``run_sweep``'s ``points``): mean landing and CEP rings."""
    kml = simplekml.Kml(name=name)
    _site_folder(kml, site)
    for i, point in enumerate(result["points"]):
        label = _point_label(point["vary"])
        folder = kml.newfolder(name=f"p{i:04d}: {label}")
        _zone_rings(folder, site, point["mean_landing"], point["cep_m"], label,
                    landings=point.get("succeeded"))
        for name, body in point.get("bodies", {}).items():  # (a multi-stage sweep's lower bodies)
            _zone_rings(folder.newfolder(name=name), site, body["mean_landing"], body["cep_m"],
                        f"{label} {name}", landings=body.get("succeeded"))
    path = pathlib.Path(path)
    kml.save(str(path), format=False)
    return path


def _polygons_folder(kml, polygons, title: str, rgb) -> None:
    folder = kml.newfolder(name=title)
    def ring(p):  # closed, counter-clockwise
        return _ccw(np.append(p.lon_deg, p.lon_deg[0]), np.append(p.lat_deg, p.lat_deg[0]))

    for p in polygons:
        pol = _polygon(folder, p.name, ring(p), rgb)
        pol.innerboundaryis = [ring(h)[::-1] for h in p.holes]  # (a hole's ring runs the other way)


def _body_rings(folder, site, entry: dict, label: str, rgb=None) -> None:
    """A pointing's rings: of its one body, or of every body of a multi-stage config that landed
    (none of a body of fewer than ``MIN_ZONE_LANDINGS`` successful landings: ``succeeded``)."""
    bodies = entry.get("bodies")
    if not bodies:
        _zone_rings(folder, site, entry["mean_landing"], entry["cep_m"], label, rgb,
                    landings=entry.get("succeeded"))
        return
    for name, one in bodies.items():
        if one["mean_landing"] is not None:
            _zone_rings(folder.newfolder(name=name), site, one["mean_landing"], one["cep_m"],
                        f"{label} {name}", rgb, landings=one.get("succeeded"))


def optimize_kml(path, result: dict, site: dict, objective, name: str = "srtfs optimize"
                 ) -> pathlib.Path:
    """The best pointing's landing zone, the config pointing's, and the target or zones."""
    kml = simplekml.Kml(name=name)
    _site_folder(kml, site)
    if objective.kind == "target" and objective.target_deg is not None:
        lat, lon = objective.target_deg
        folder = kml.newfolder(name="Target")
        pnt = folder.newpoint(name="Recovery target", coords=[(lon, lat)])
        pnt.style.iconstyle.icon.href = "http://maps.google.com/mapfiles/kml/paddle/grn-stars.png"
    elif objective.kind == "keep_in":
        _polygons_folder(kml, objective.polygons, "Keep-in zone", ZONE_RGB)
    else:
        _polygons_folder(kml, objective.polygons, "Hazards", HAZARD_RGB)
    best = result["best"]
    folder = kml.newfolder(name=(f"Best: elevation {best['launch.elevation']:.1f}°, "
                                 f"azimuth {best['launch.azimuth']:.1f}°"))
    _body_rings(folder, site, result, "best")
    base = result["baseline"]
    folder = kml.newfolder(name=(f"Config pointing: elevation {base['launch.elevation']:.1f}°, "
                                 f"azimuth {base['launch.azimuth']:.1f}°"))
    _body_rings(folder, site, base, "config", BASELINE_RGB)
    path = pathlib.Path(path)
    kml.save(str(path), format=False)
    return path
