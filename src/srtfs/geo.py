"""Local east/north offsets <-> latitude/longitude, geodesic circles and ellipses (pyproj, WGS84).

An offset (east_m, north_m) from the pad is read in the pad's local horizontal plane as a
bearing ``atan2(east, north)`` and a distance ``hypot(east, north)``, and mapped to the point
that distance along the WGS84 geodesic leaving the pad on that bearing (``Geod.fwd``). This is
the azimuthal equidistant projection centred on the pad: exact for bearings and ground
distances from the pad, and within millimetres of the tangent plane out to tens of kilometres
(the plane and the arc differ by about d^3 / (6 R^2): 4 mm at 10 km). A flat-earth conversion
with the local radii of curvature is about 5 m off at 10 km (PHYSICS.md §6).

Polygons (rings, ellipses) are (lons, lats) in KML order: counter-clockwise seen from above,
first vertex repeated at the end.
"""

from __future__ import annotations

import numpy as np
from pyproj import Geod

WGS84 = Geod(ellps="WGS84")
MIN_SEGMENTS = 72  # KML rings: at least 72 segments (PHYSICS.md §6)


def _broadcast(*arrays) -> list[np.ndarray]:
    return [np.array(a, dtype=float) for a in np.broadcast_arrays(*arrays)]


def enu_to_geodetic(latitude_deg, longitude_deg, east_m, north_m) -> tuple[np.ndarray, np.ndarray]:
    """Latitude and longitude (deg) of points east_m/north_m from (latitude_deg, longitude_deg).

    Arrays broadcast together; the result has their common shape.
    """
    lat0, lon0, east, north = _broadcast(latitude_deg, longitude_deg, east_m, north_m)
    azimuth_deg = np.degrees(np.arctan2(east, north))
    distance_m = np.hypot(east, north)
    lon, lat, _ = WGS84.fwd(lon0.ravel(), lat0.ravel(), azimuth_deg.ravel(), distance_m.ravel())
    shape = lat0.shape
    return np.asarray(lat, float).reshape(shape), np.asarray(lon, float).reshape(shape)


def geodetic_to_enu(lat0, lon0, lat, lon) -> tuple[np.ndarray, np.ndarray]:
    """East and north offsets (m) of (lat, lon) from (lat0, lon0), all in degrees: the inverse."""
    lat0, lon0, lat, lon = _broadcast(lat0, lon0, lat, lon)
    azimuth_deg, _, distance_m = WGS84.inv(lon0.ravel(), lat0.ravel(), lon.ravel(), lat.ravel())
    azimuth_rad = np.radians(np.asarray(azimuth_deg, float))
    distance_m = np.asarray(distance_m, float)
    shape = lat0.shape
    east = (distance_m * np.sin(azimuth_rad)).reshape(shape)
    north = (distance_m * np.cos(azimuth_rad)).reshape(shape)
    return east, north


def _polygon(lat0, lon0, east_m, north_m) -> tuple[np.ndarray, np.ndarray]:
    """Closed (lons, lats) ring through the given offsets: first vertex repeated at the end."""
    lat, lon = enu_to_geodetic(lat0, lon0, east_m, north_m)
    return np.append(lon, lon[0]), np.append(lat, lat[0])


def _angles_rad(segments: int) -> np.ndarray:
    if segments < MIN_SEGMENTS:
        raise ValueError(f"segments must be at least {MIN_SEGMENTS}, got {segments}")
    return np.linspace(0.0, 2.0 * np.pi, int(segments), endpoint=False)


def geodesic_ring(
    lat0: float, lon0: float, radius_m: float, segments: int = MIN_SEGMENTS
) -> tuple[np.ndarray, np.ndarray]:
    """(lons, lats) of the circle of geodesic radius radius_m about (lat0, lon0) in degrees.

    Counter-clockwise from due east (east, north, west, south), segments + 1 points.
    """
    theta = _angles_rad(segments)
    return _polygon(lat0, lon0, radius_m * np.cos(theta), radius_m * np.sin(theta))


def ellipse_offsets(semi_major_m: float, semi_minor_m: float, orientation_deg: float,
                    segments: int = MIN_SEGMENTS) -> tuple[np.ndarray, np.ndarray]:
    """(east, north) offsets (m) of an ellipse's vertices about its centre, counter-clockwise
    from the tip of the semi-major axis (``orientation_deg``: its compass bearing)."""
    theta = _angles_rad(segments)
    bearing_rad = np.radians(orientation_deg)
    major = np.array([np.sin(bearing_rad), np.cos(bearing_rad)])  # (east, north) unit vector
    minor = np.array([-major[1], major[0]])  # major turned 90 deg counter-clockwise
    along = semi_major_m * np.cos(theta)
    across = semi_minor_m * np.sin(theta)
    return along * major[0] + across * minor[0], along * major[1] + across * minor[1]


def pad_polygon(site_lat: float, site_lon: float, east_m, north_m) -> tuple[np.ndarray, np.ndarray]:
    """Closed (lons, lats) ring through points given in the pad's east/north frame, placed as
    the landings are (a geodesic from the pad): an ellipse of the landings' covariance keeps its
    orientation against them even near a pole, where north at the pad and at the mean differ."""
    return _polygon(site_lat, site_lon, east_m, north_m)
