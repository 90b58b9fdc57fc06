"""srtfs.geo: ENU <-> geodetic on WGS84, geodesic rings and ellipses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod

from srtfs.geo import ellipse_offsets, enu_to_geodetic, geodesic_ring, geodetic_to_enu, pad_polygon

GEOD = Geod(ellps="WGS84")
# WGS84 defining constants (NIMA TR8350.2, Table 3.1): semi-major axis, first eccentricity squared.
A_M = 6378137.0
E2 = 6.69437999014e-3
SPACEPORT = (32.99, -106.97)  # Spaceport America area, SPEC §2's example site

lat_st = st.floats(-80.0, 80.0)
lon_st = st.floats(-180.0, 180.0)
offset_st = st.floats(-50_000.0, 50_000.0)


def _radii_m(lat_deg: float) -> tuple[float, float]:
    """Meridian (M) and prime-vertical (N) radii of curvature of WGS84 at a latitude."""
    w = 1.0 - E2 * np.sin(np.radians(lat_deg)) ** 2
    return A_M * (1.0 - E2) / w**1.5, A_M / np.sqrt(w)


def _shoelace_m2(lons, lats, lat0, lon0) -> float:
    east, north = geodetic_to_enu(lat0, lon0, lats, lons)
    return 0.5 * float(np.sum(east[:-1] * north[1:] - east[1:] * north[:-1]))


@settings(max_examples=60, deadline=None)
@given(lat_st, lon_st, offset_st, offset_st)
def test_enu_round_trip(lat0, lon0, east, north):
    lat, lon = enu_to_geodetic(lat0, lon0, east, north)
    east_back, north_back = geodetic_to_enu(lat0, lon0, lat, lon)
    np.testing.assert_allclose([east_back, north_back], [east, north], rtol=0, atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(lat_st, lon_st, st.floats(-0.3, 0.3), st.floats(-0.3, 0.3))
def test_geodetic_round_trip(lat0, lon0, dlat, dlon):
    lat, lon = lat0 + dlat, lon0 + dlon
    east, north = geodetic_to_enu(lat0, lon0, lat, lon)
    lat_back, lon_back = enu_to_geodetic(lat0, lon0, east, north)
    np.testing.assert_allclose(lat_back, lat, rtol=0, atol=1e-10)
    dlon_back = (lon_back - lon + 180.0) % 360.0 - 180.0  # longitudes wrap at the antimeridian
    np.testing.assert_allclose(dlon_back, 0.0, rtol=0, atol=1e-10)


def test_vectorised_shapes_and_distance():
    lat0, lon0 = SPACEPORT
    east = np.array([[0.0, 1000.0, -2500.0], [300.0, 0.0, 7000.0]])
    north = np.array([[0.0, 0.0, 4000.0], [-300.0, -9000.0, 7000.0]])
    lat, lon = enu_to_geodetic(lat0, lon0, east, north)
    assert lat.shape == lon.shape == (2, 3)
    # Geodesic distance from the pad is the planar distance by construction.
    _, _, dist = GEOD.inv(np.full(6, lon0), np.full(6, lat0), lon.ravel(), lat.ravel())
    np.testing.assert_allclose(dist, np.hypot(east, north).ravel(), rtol=0, atol=1e-6)


def test_flat_earth_differs_by_metres_at_10_km():
    """PHYSICS.md §6: a flat-earth conversion is ~5 m off at 10 km.

    Flat earth with the local radii of curvature: lat = lat0 + n/M, lon = lon0 + e/(N cos lat0).
    Due north it follows the meridian (agrees within 0.1 m: M grows 7 cm per 10 km here). Due east it stays on the parallel,
    while the geodesic bends toward the equator by d^2 tan(lat0) / (2 N) (sphere of radius N):
    10 km at 32.99 deg -> 5.08 m.
    """
    lat0, lon0 = SPACEPORT
    m_m, n_m = _radii_m(lat0)
    d_m = 10_000.0
    lat_n, lon_n = enu_to_geodetic(lat0, lon0, 0.0, d_m)
    np.testing.assert_allclose(np.radians(lat_n - lat0) * m_m, d_m, rtol=0, atol=0.1)
    np.testing.assert_allclose(lon_n, lon0, rtol=0, atol=1e-12)

    lat_e, lon_e = enu_to_geodetic(lat0, lon0, d_m, 0.0)
    lon_flat = lon0 + np.degrees(d_m / (n_m * np.cos(np.radians(lat0))))
    offset_south_m = np.radians(lat0 - lat_e) * m_m
    expected_m = d_m**2 * np.tan(np.radians(lat0)) / (2.0 * n_m)
    np.testing.assert_allclose(expected_m, 5.08, atol=0.01)
    np.testing.assert_allclose(offset_south_m, expected_m, rtol=0.02)
    east_error_m = np.radians(lon_e - lon_flat) * n_m * np.cos(np.radians(lat0))
    np.testing.assert_allclose(east_error_m, 0.0, atol=0.05)


@pytest.mark.parametrize("lat0, lon0", [SPACEPORT, (-45.0, 170.0), (67.9, 21.1), (0.0, 0.0)])
@pytest.mark.parametrize("radius_m", [25.0, 850.0, 12_000.0])
def test_ring_radius_closed_counter_clockwise(lat0, lon0, radius_m):
    lons, lats = geodesic_ring(lat0, lon0, radius_m)
    assert lons.shape == lats.shape == (73,)
    assert lons[0] == lons[-1] and lats[0] == lats[-1]
    az, _, dist = GEOD.inv(np.full(73, lon0), np.full(73, lat0), lons, lats)
    np.testing.assert_allclose(dist, radius_m, rtol=0, atol=1e-3)
    np.testing.assert_allclose(az[0], 90.0, atol=1e-6)  # starts due east
    np.testing.assert_allclose(az[18] % 360.0, 0.0, atol=1e-6)  # a quarter turn later: north
    # Regular 72-gon inscribed in the circle: area = (n/2) r^2 sin(2 pi / n), positive = CCW.
    expected_m2 = 36.0 * radius_m**2 * np.sin(2.0 * np.pi / 72.0)
    np.testing.assert_allclose(_shoelace_m2(lons, lats, lat0, lon0), expected_m2, rtol=1e-6)


def test_ring_segments():
    lons, lats = geodesic_ring(*SPACEPORT, 100.0, segments=360)
    assert lons.shape == (361,)
    with pytest.raises(ValueError, match="at least 72"):
        geodesic_ring(*SPACEPORT, 100.0, segments=36)


@pytest.mark.parametrize("orientation_deg", [0.0, 70.67, 135.0, 290.0])
def test_ellipse_axes_and_orientation(orientation_deg):
    lat0, lon0 = SPACEPORT
    a_m, b_m = 105.13, 38.05  # PHYSICS.md §6 oracle semi-axes
    lons, lats = pad_polygon(lat0, lon0, *ellipse_offsets(a_m, b_m, orientation_deg))
    assert lons.shape == (73,) and lons[0] == lons[-1] and lats[0] == lats[-1]
    az, _, dist = GEOD.inv(np.full(73, lon0), np.full(73, lat0), lons, lats)
    np.testing.assert_allclose(dist[[0, 18, 36, 54]], [a_m, b_m, a_m, b_m], rtol=0, atol=1e-6)
    # Tip of the semi-major axis on its bearing; a quarter turn counter-clockwise is 90 deg less.
    bearings = np.array([orientation_deg, orientation_deg - 90.0, orientation_deg + 180.0])
    np.testing.assert_allclose(np.cos(np.radians(az[[0, 18, 36]] - bearings)), 1.0, atol=1e-12)
    # Affine image of the regular 72-gon: area = (n/2) a b sin(2 pi / n), positive = CCW.
    expected_m2 = 36.0 * a_m * b_m * np.sin(2.0 * np.pi / 72.0)
    np.testing.assert_allclose(_shoelace_m2(lons, lats, lat0, lon0), expected_m2, rtol=1e-6)
