"""CEP radii and dispersion ellipses against closed-form values (PHYSICS.md §6)."""

from __future__ import annotations

import types

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from srtfs.analysis.cep import (
    cep,
    check_levels,
    dispersion_ellipses,
    landing_zone,
    level_key,
    ring_index,
)
from srtfs.errors import InputError, RunError

# Circular normal scatter: CEP_p = σ √(−2 ln(1 − p)) (Rayleigh quantile), PHYSICS.md §6.
RAYLEIGH_FACTORS = {"25": 0.75853, "50": 1.17741, "75": 1.66511, "90": 2.14597, "95": 2.44775,
                    "99": 3.03485}


def test_circular_normal_cep_matches_rayleigh_quantiles():
    rng = np.random.default_rng(20170)
    sigma_m = 100.0
    east, north = rng.normal(250.0, sigma_m, (2, 200_000))
    out = cep(east, north, levels=(25, 50, 75, 90, 95, 99))
    assert list(out["cep_m"]) == list(RAYLEIGH_FACTORS)
    for level, factor in RAYLEIGH_FACTORS.items():
        p = float(level) / 100
        np.testing.assert_allclose(factor, np.sqrt(-2 * np.log(1 - p)), rtol=1e-5)
        # sampling error of a quantile at N = 200,000 is below 0.3 %
        np.testing.assert_allclose(out["cep_m"][level], factor * sigma_m, rtol=0.01)
    np.testing.assert_allclose(out["mean_landing"]["east_m"], 250.0, atol=1.0)
    np.testing.assert_allclose(out["mean_landing"]["north_m"], 250.0, atol=1.0)


def test_elliptical_normal_cep50():
    # σ 100 × 50 m: exact CEP50 = 87.042 m (PHYSICS.md §6)
    rng = np.random.default_rng(7)
    east = rng.normal(0.0, 100.0, 200_000)
    north = rng.normal(0.0, 50.0, 200_000)
    np.testing.assert_allclose(cep(east, north, levels=(50,))["cep_m"]["50"], 87.042, rtol=0.01)


def _sample_with_covariance(cov, n=500, seed=3):
    """Points whose sample covariance (ddof=1) is exactly ``cov``: whiten, then recolour."""
    z = np.random.default_rng(seed).normal(size=(n, 2))
    z -= z.mean(axis=0)
    white = z @ np.linalg.inv(np.linalg.cholesky(np.cov(z.T, ddof=1))).T
    pts = white @ np.linalg.cholesky(np.asarray(cov)).T + np.array([40.0, -30.0])
    return pts[:, 0], pts[:, 1]


def test_ellipse_oracle():
    # cov [[1e4, 3e3], [3e3, 2.5e3]] → λ 11052.34, 1447.66; 1-σ semi-axes 105.13, 38.05 m;
    # major axis 19.33° from east, bearing 70.67° (PHYSICS.md §6)
    east, north = _sample_with_covariance([[1e4, 3e3], [3e3, 2.5e3]])
    ellipses = dispersion_ellipses(east, north)
    assert [e["sigma"] for e in ellipses] == [1, 2, 3]
    for e in ellipses:
        k = e["sigma"]
        np.testing.assert_allclose(e["semi_major_m"], k * np.sqrt(11052.34), atol=0.01 * k)
        np.testing.assert_allclose(e["semi_minor_m"], k * np.sqrt(1447.66), atol=0.01 * k)
        np.testing.assert_allclose(e["orientation_deg"], 70.67, atol=0.01)
    np.testing.assert_allclose(ellipses[0]["semi_major_m"], 105.13, atol=0.01)
    np.testing.assert_allclose(ellipses[0]["semi_minor_m"], 38.05, atol=0.01)


def test_ellipse_probabilities():
    # 1 − e^(−k²/2): 39.35 %, 86.47 %, 98.89 % (PHYSICS.md §6)
    ellipses = dispersion_ellipses(*_sample_with_covariance([[4.0, 0.0], [0.0, 1.0]]))
    probs = [e["probability"] for e in ellipses]
    np.testing.assert_allclose(probs, [0.3935, 0.8647, 0.9889], atol=5e-5)


@pytest.mark.parametrize(
    ("cov", "bearing_deg"),
    [([[1.0, 0.0], [0.0, 4.0]], 0.0),  # major axis north-south
     ([[4.0, 0.0], [0.0, 1.0]], 90.0),  # east-west
     ([[2.5, -1.5], [-1.5, 2.5]], 135.0)],  # along south-east / north-west
)
def test_ellipse_bearing_is_a_compass_bearing(cov, bearing_deg):
    e = dispersion_ellipses(*_sample_with_covariance(cov))[0]
    # a bearing of 0 and one of 180 are the same axis
    diff = (e["orientation_deg"] - bearing_deg + 90.0) % 180.0 - 90.0
    np.testing.assert_allclose(diff, 0.0, atol=1e-6)
    assert 0.0 <= e["orientation_deg"] < 180.0


def test_nan_landings_are_ignored():
    east = np.array([0.0, 3.0, np.nan, 0.0, -3.0])
    north = np.array([4.0, 0.0, 1.0, np.nan, 0.0])
    out = cep(east, north, levels=(50, 100 - 1e-9))
    # three points (0, 4), (3, 0), (−3, 0): mean (0, 4/3)
    np.testing.assert_allclose(out["mean_landing"]["north_m"], 4 / 3, rtol=1e-12)
    radii = np.sort([8 / 3, np.hypot(3, 4 / 3), np.hypot(3, 4 / 3)])
    np.testing.assert_allclose(out["cep_m"]["50"], np.median(radii), rtol=1e-12)


def test_level_keys_and_checks():
    assert [level_key(v) for v in (50, 50.0, 99.9, 2.5)] == ["50", "50", "99.9", "2.5"]
    assert check_levels([90, 50, 50.0]) == (50.0, 90.0)
    for bad in ([], [0], [100], [-5], [float("nan")]):
        with pytest.raises(InputError):
            check_levels(bad)
    with pytest.raises(RunError):
        cep([np.nan], [np.nan])


@pytest.mark.parametrize(("levels", "meant"), [(0.5, "50"), ((0.5, 0.9), "50"), ("0.95", "95"),
                                               ([50, 0.999], "99.9")])
def test_a_fraction_is_refused_as_a_level(levels, meant):
    # 0.5 would be the CEP0.5 ring, a few centimetres: surely 50 % was meant
    with pytest.raises(InputError, match=rf"CEP levels: 0\.\d+ reads as 0\.\d+ % .*did you mean {meant}\?"):
        cep([0.0, 1.0, 2.0], [0.0, 1.0, 3.0], levels=levels)
    assert check_levels([1, 50]) == (1.0, 50.0)  # 1 % is a percentage still


def test_ring_index():
    zone = {"mean_landing": {"east_m": 10.0, "north_m": 0.0}, "cep_m": {"50": 5.0, "90": 20.0}}
    idx = ring_index(np.array([10.0, 14.0, 10.0, 40.0]), np.array([0.0, 3.0, 15.0, 0.0]), zone)
    np.testing.assert_array_equal(idx, [0, 0, 1, 2])


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    angle_rad=st.floats(0.0, 2 * np.pi),
    shift_m=st.tuples(st.floats(-1e4, 1e4), st.floats(-1e4, 1e4)),
    scale=st.floats(0.1, 10.0),
)
def test_cep_invariant_under_rigid_motion_and_scales(seed, angle_rad, shift_m, scale):
    east, north = np.random.default_rng(seed).normal(0.0, [[80.0], [30.0]], (2, 64))
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    east2 = scale * (c * east - s * north) + shift_m[0]
    north2 = scale * (s * east + c * north) + shift_m[1]
    a, b = cep(east, north)["cep_m"], cep(east2, north2)["cep_m"]
    np.testing.assert_allclose([b[k] for k in a], [scale * a[k] for k in a], rtol=1e-6, atol=1e-6)
    assert np.all(np.diff(list(a.values())) >= 0)
    ea, eb = dispersion_ellipses(east, north)[0], dispersion_ellipses(east2, north2)[0]
    np.testing.assert_allclose(eb["semi_major_m"], scale * ea["semi_major_m"], rtol=1e-6)


def test_landing_zone_uses_successful_landings_only():
    pytest.importorskip("srtfs.geo")
    east = np.array([100.0, -100.0, 0.0, 0.0, 5000.0])
    north = np.array([0.0, 0.0, 100.0, -100.0, 5000.0])
    results = types.SimpleNamespace(
        events={"landing_east_m": east, "landing_north_m": north},
        status=np.array([0, 0, 0, 0, 3], np.int8),
        site={"latitude_deg": 32.99, "longitude_deg": -106.97, "elevation_m": 1400.0},
    )
    zone = landing_zone(results, levels=(50, 90))
    assert zone["flights"] == 4
    np.testing.assert_allclose([zone["mean_landing"]["east_m"], zone["mean_landing"]["north_m"]],
                               [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(zone["mean_landing"]["latitude_deg"], 32.99, atol=1e-9)
    np.testing.assert_allclose(zone["mean_landing"]["longitude_deg"], -106.97, atol=1e-9)
    np.testing.assert_allclose(list(zone["cep_m"].values()), [100.0, 100.0], rtol=1e-12)
    np.testing.assert_allclose(zone["landing_distance_m"]["mean"], 100.0, rtol=1e-12)
    np.testing.assert_allclose(zone["landing_distance_m"]["std"], 0.0, atol=1e-12)
    results.status[:] = 2
    with pytest.raises(RunError, match="no successful landing"):
        landing_zone(results)
