"""Recovery zones and hazards: KML polygons, and where a CEP ring lies relative to them.

Polygons are read from any KML ``Polygon/outerBoundaryIs/LinearRing/coordinates`` (namespace
tolerant), with their ``innerBoundaryIs`` rings as holes (not part of the zone: a building, a
road or a lake inside a recovery area), and converted to east/north metres about
the pad with :func:`srtfs.geo.geodetic_to_enu`. The geometry is planar in that frame: exact
for a disc (a CEP ring) and a polygon of straight edges in the pad's horizontal plane.

Signed distance convention: positive inside a polygon, negative outside.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.errors import FormatError

RING_SAMPLES = 360  # points on a CEP ring when measuring its excursion outside a zone
DISC_RADII, DISC_STRIDE = 8, 5  # with holes: the disc's inside on 7 circles of 72 points


@dataclass(frozen=True)
class Polygon:
    """One polygon: name and its closed outer ring, in degrees and in metres about the pad, and
    its holes (each a ``Polygon`` of its own ring)."""

    name: str
    lon_deg: np.ndarray
    lat_deg: np.ndarray
    east_m: np.ndarray | None = None
    north_m: np.ndarray | None = None
    holes: tuple = ()


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _children(elem, name: str):
    return [c for c in elem if _local(c.tag) == name]


def _coordinates(text: str, path: Path) -> tuple[np.ndarray, np.ndarray]:
    lons, lats = [], []
    for tuple_text in (text or "").split():
        parts = tuple_text.split(",")
        try:
            lons.append(float(parts[0]))
            lats.append(float(parts[1]))
        except (ValueError, IndexError):
            raise FormatError(path, None, f"bad KML coordinate {tuple_text!r}; "
                                          "expected lon,lat[,alt]") from None
    if len(lons) >= 2 and (lons[0], lats[0]) == (lons[-1], lats[-1]):
        lons, lats = lons[:-1], lats[:-1]
    if len(lons) < 3:
        raise FormatError(path, None, "a KML Polygon needs at least three distinct vertices")
    return np.asarray(lons, float), np.asarray(lats, float)


def _placemark_name(elem, parents: dict) -> str:
    while elem is not None:
        if _local(elem.tag) == "Placemark":
            names = _children(elem, "name")
            return (names[0].text or "").strip() if names else ""
        elem = parents.get(elem)
    return ""


def read_polygons(path: str | Path) -> list[Polygon]:
    """Every Polygon of a KML file (its outer ring and holes), named after its Placemark (or
    numbered)."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise FormatError(path, None, "no such KML file") from None
    except ET.ParseError as exc:
        raise FormatError(path, exc.position[0], f"not valid KML/XML ({exc})") from None
    parents = {child: parent for parent in root.iter() for child in parent}
    polygons: list[Polygon] = []
    for poly in (e for e in root.iter() if _local(e.tag) == "Polygon"):
        outer = [e for b in _children(poly, "outerBoundaryIs") for e in b.iter()
                 if _local(e.tag) == "coordinates"]
        if not outer:
            raise FormatError(path, None, "a KML Polygon without outerBoundaryIs coordinates")
        lon, lat = _coordinates(outer[0].text, path)
        name = _placemark_name(poly, parents) or f"polygon {len(polygons) + 1}"
        holes = tuple(Polygon(f"{name}, hole {k + 1}", *_coordinates(ring.text, path))
                      for k, ring in enumerate(e for b in _children(poly, "innerBoundaryIs") for e in b.iter()
                                               if _local(e.tag) == "coordinates"))
        for hole in holes:  # (planar in degrees: a hole is well inside a zone of a few km)
            if not np.all(_in_ring(hole.lon_deg, hole.lat_deg, lon, lat)):
                raise FormatError(path, None, f"{hole.name}: an inner boundary (a hole) must lie inside "
                                  f"its polygon's outer boundary")
        polygons.append(Polygon(name, lon, lat, holes=holes))
    if not polygons:
        raise FormatError(path, None, "no Polygon in this KML file")
    return polygons


def to_enu(polygons: list[Polygon], site: dict) -> list[Polygon]:
    """The polygons with east/north metres about the site (``latitude_deg``, ``longitude_deg``)."""
    from srtfs import geo

    out = []
    for p in polygons:
        east, north = geo.geodetic_to_enu(site["latitude_deg"], site["longitude_deg"],
                                          p.lat_deg, p.lon_deg)
        out.append(Polygon(p.name, p.lon_deg, p.lat_deg, np.ravel(east), np.ravel(north),
                           tuple(to_enu(list(p.holes), site))))
    return out


def _in_ring(x, y, xe, ye) -> np.ndarray:
    """Whether each point lies inside one closed ring (even-odd ray casting)."""
    x0, y0 = xe[:, None], ye[:, None]
    x1, y1 = np.roll(xe, -1)[:, None], np.roll(ye, -1)[:, None]
    crosses = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return np.count_nonzero(crosses & (x < x_cross), axis=0) % 2 == 1


def contains(east_m, north_m, poly: Polygon) -> np.ndarray:
    """Whether each point lies inside the polygon: inside its outer ring and in none of its holes."""
    x, y = np.atleast_1d(np.asarray(east_m, float)), np.atleast_1d(np.asarray(north_m, float))
    inside = _in_ring(x, y, poly.east_m, poly.north_m)
    for hole in poly.holes:
        inside &= ~_in_ring(x, y, hole.east_m, hole.north_m)
    return inside


def _ring_distance_m(x, y, east, north) -> np.ndarray:
    xe, ye = east[:, None], north[:, None]
    dx, dy = np.roll(east, -1)[:, None] - xe, np.roll(north, -1)[:, None] - ye
    length2 = dx**2 + dy**2
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(np.where(length2 > 0, ((x - xe) * dx + (y - ye) * dy) / length2, 0.0), 0, 1)
    return np.min(np.hypot(x - (xe + t * dx), y - (ye + t * dy)), axis=0)


def edge_distance_m(east_m, north_m, poly: Polygon) -> np.ndarray:
    """Distance from each point to the polygon's boundary (the nearest edge of its outer ring
    or of a hole)."""
    x, y = np.atleast_1d(np.asarray(east_m, float)), np.atleast_1d(np.asarray(north_m, float))
    return np.min([_ring_distance_m(x, y, r.east_m, r.north_m) for r in (poly, *poly.holes)], axis=0)


def signed_distance_m(east_m, north_m, poly: Polygon) -> np.ndarray:
    """Distance to the boundary, positive inside the polygon and negative outside."""
    d = edge_distance_m(east_m, north_m, poly)
    return np.where(contains(east_m, north_m, poly), d, -d)


def ring_excursion_m(center_east_m: float, center_north_m: float, radius_m: float,
                     zone: list[Polygon]) -> float:
    """How far the disc of ``radius_m`` reaches outside the union of the zone polygons (0 when
    it lies inside): the largest distance from the zone of a point of its ring or its centre,
    and with holes of points inside the disc and of each hole's centre in it (a disc over a
    lake reaches out by the lake's depth in from its shore)."""
    theta = np.linspace(0.0, 2.0 * np.pi, RING_SAMPLES, endpoint=False)
    x = np.append(center_east_m + radius_m * np.cos(theta), center_east_m)
    y = np.append(center_north_m + radius_m * np.sin(theta), center_north_m)
    if any(poly.holes for poly in zone):  # the disc's inside too, and each hole's centre in it
        r, a = np.meshgrid(radius_m * np.arange(1, DISC_RADII) / DISC_RADII, theta[::DISC_STRIDE])
        x, y = np.append(x, center_east_m + (r * np.cos(a)).ravel()), np.append(y, center_north_m + (r * np.sin(a)).ravel())
        for hole in (h for poly in zone for h in poly.holes):
            _, hx, hy = _area_centroid(hole.east_m, hole.north_m)
            if math.hypot(hx - center_east_m, hy - center_north_m) < radius_m:
                x, y = np.append(x, hx), np.append(y, hy)
    depth = np.max([signed_distance_m(x, y, p) for p in zone], axis=0)  # best polygon per point
    return float(max(0.0, -depth.min()))


def ring_clearance_m(center_east_m: float, center_north_m: float, radius_m: float,
                     hazards: list[Polygon]) -> float:
    """Smallest gap between the disc of ``radius_m`` and any hazard polygon (negative: overlap).

    The disc and a polygon are disjoint exactly when the centre is outside the polygon and
    farther than ``radius_m`` from its boundary.
    """
    return float(min(-signed_distance_m(center_east_m, center_north_m, p)[0] - radius_m
                     for p in hazards))


def _area_centroid(x, y) -> tuple[float, float, float]:
    """(signed area, centroid east, centroid north) of one ring (shoelace formula)."""
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = 0.5 * cross.sum()
    if abs(area) < 1e-9:  # degenerate: its vertices' mean
        return 0.0, float(x.mean()), float(y.mean())
    return float(area), float(((x + x1) * cross).sum() / (6.0 * area)), float(((y + y1) * cross).sum() / (6.0 * area))


def centroid_m(polygons: list[Polygon]) -> tuple[float, float]:
    """Area-weighted centroid (east_m, north_m) of the polygons, their holes taken out."""
    weights, cxs, cys = [], [], []
    for p in polygons:
        area, cx, cy = _area_centroid(p.east_m, p.north_m)
        area = abs(area)
        moment_x, moment_y = area * cx, area * cy
        for hole in p.holes:  # (each inside its polygon: read_polygons refuses one that is not)
            a, hx, hy = _area_centroid(hole.east_m, hole.north_m)
            area, moment_x, moment_y = area - abs(a), moment_x - abs(a) * hx, moment_y - abs(a) * hy
        if area > 0:
            cx, cy = moment_x / area, moment_y / area
        weights.append(max(area, 1e-9))  # (a degenerate polygon: its vertices' mean, no weight)
        cxs.append(cx)
        cys.append(cy)
    return float(np.average(cxs, weights=weights)), float(np.average(cys, weights=weights))
