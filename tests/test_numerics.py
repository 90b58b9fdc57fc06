"""The step loop's numerical shortcuts against the functions they stand in for.

``rng.ndtri`` (Wichura's AS 241) against scipy's ``ndtri`` and CPython's
``statistics.NormalDist.inv_cdf`` (the same algorithm, an independent transcription);
``powers.power`` (a power taken from the last one computed) against ``math.pow``; the
atmosphere's remembered pressure ratio against the plain US76 evaluation.
"""

from __future__ import annotations

import math
import statistics

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import ndtri as scipy_ndtri

from srtfs.core import atmosphere, rng
from srtfs.core.atmosphere import PRESSURE_MEMO, STANDARD_LAYERS, layer_tp
from srtfs.core.powers import MEMO, NEAR_MAX, power, window


def test_ndtri_matches_scipy_to_rounding():
    p = np.concatenate([np.linspace(1e-9, 1.0 - 1e-9, 40_001), np.logspace(-300, -2, 400),
                        1.0 - np.logspace(-15, -2, 200)])
    got = np.array([rng.ndtri(v) for v in p])
    np.testing.assert_allclose(got, scipy_ndtri(p), rtol=2e-15, atol=1e-300)


def test_ndtri_is_the_stdlib_algorithm_in_the_centre():
    normal = statistics.NormalDist()
    for v in np.linspace(0.001, 0.999, 999):
        np.testing.assert_allclose(rng.ndtri(v), normal.inv_cdf(v), rtol=1e-15, atol=1e-16)


def test_ndtri_ends():
    assert rng.ndtri(0.0) == -math.inf and rng.ndtri(1.0) == math.inf
    assert math.isnan(rng.ndtri(-0.1)) and math.isnan(rng.ndtri(1.5)) and math.isnan(rng.ndtri(math.nan))
    assert rng.ndtri(0.5) == 0.0


@settings(max_examples=400, deadline=None)
@given(base=st.floats(0.05, 20.0), n=st.floats(-40.0, 40.0), rel=st.floats(-2.0 * NEAR_MAX, 2.0 * NEAR_MAX))
def test_power_from_a_remembered_power_is_math_pow(base, n, rel):
    memo = np.full(MEMO, np.nan)
    np.testing.assert_allclose(power(base, n, memo), math.pow(base, n), rtol=1e-15)
    x = base * (1.0 + rel)  # inside the window: the series; outside: math.pow again
    np.testing.assert_allclose(power(x, n, memo), math.pow(x, n), rtol=6e-16)


def test_power_at_the_edges_of_its_window():
    """Just inside the window, where the series' truncation is largest: the US76 layers'
    pressure exponents g0 / (R L) and a 1/7 wind law agree with ``math.pow`` to its rounding
    (2.7 ulp), and a wider exponent has a narrower window."""
    lapses = STANDARD_LAYERS.lapse_k_per_m[STANDARD_LAYERS.lapse_k_per_m != 0.0]
    exponents = [*(-atmosphere.G_OVER_R / lapses), 1.0 / 7.0, 0.143, 2.0]
    for n in exponents:
        memo = np.full(MEMO, np.nan)
        power(0.8, n, memo)
        edge = memo[9] * (1.0 - 1e-9)
        assert 1e-4 < edge <= NEAR_MAX
        for x in (0.8 * (1.0 + edge), 0.8 * (1.0 - edge)):
            np.testing.assert_allclose(power(x, n, memo), math.pow(x, n), rtol=6e-16)
    assert window(-34.16, 1.0) < window(5.2559, 1.0)


def test_power_without_memo_is_math_pow():
    for x, n in [(0.9, 5.25588), (1.7, -0.3), (3.0, 1.0 / 7.0)]:
        assert power(x, n, np.empty(0)) == math.pow(x, n)


def test_remembered_pressure_follows_a_climb_and_a_descent():
    """A flight's sequence of heights (3.5 m apart, up to 25 km and down) with the memo gives the
    US76 pressure of the plain evaluation at every height, across layer changes. Tolerance: the
    ratio T / T_b is rounded (relative 1.1e-16) before it is raised to |n| = g0 / (R L) (34 in
    the 20-32 km layer), in both evaluations: they may differ by 2 |n| 1.1e-16 ≈ 8e-15."""
    base_h, lapse = STANDARD_LAYERS.base_h_m, STANDARD_LAYERS.lapse_k_per_m
    base_t, base_p = STANDARD_LAYERS.base_t_k, STANDARD_LAYERS.base_p_pa
    heights = np.concatenate([np.arange(-500.0, 25_000.0, 0.5), np.arange(25_000.0, 0.0, -3.0)])
    memo = np.full(PRESSURE_MEMO, np.nan)
    got = np.array([layer_tp(h, base_h, lapse, base_t, base_p, memo)[1] for h in heights[::7]])
    plain = np.array([atmosphere.pressure_in_layer(base_p[i], base_t[i], lapse[i], h - base_h[i])
                      for h in heights[::7] for i in [atmosphere.layer_index(h, base_h, 0)]])
    np.testing.assert_allclose(got, plain, rtol=1.2e-14)


def test_layer_search_from_any_start_finds_the_last_base_below():
    """layer_index searched from the flight's last layer (up or down, padded +inf bases beyond
    the profile) gives the last base at or below h, 0 below the first: np.searchsorted's answer."""
    base_h = np.concatenate([np.sort(np.random.default_rng(5).uniform(0.0, 30_000.0, 40)), [np.inf] * 3])
    for h in np.random.default_rng(6).uniform(-1_000.0, 40_000.0, 300):
        expected = max(int(np.searchsorted(base_h, h, side="right")) - 1, 0)
        for start in (0, 7, 39, 42, -3, 99):
            assert atmosphere.layer_index(h, base_h, start) == expected, (h, start)


def test_remembered_saturation_cap_changes_no_density():
    """The memo's saturation pressure only skips a cap that cannot bind: along a climb to 30 km
    and back (a moist flight's vapour pressure reaches saturation aloft and the cap binds), with
    temperature offsets, rho with the memo equals rho without it. Tolerance: the pressure
    memo's rounding (1.2e-14, the test above); a cap skipped where it binds would be off by the
    excess vapour's share of rho (1e-5 and more for 0.1 % over saturation)."""
    layers = np.vstack([STANDARD_LAYERS.base_h_m, STANDARD_LAYERS.lapse_k_per_m, STANDARD_LAYERS.base_t_k,
                        STANDARD_LAYERS.base_p_pa])
    heights = np.concatenate([np.arange(0.0, 30_000.0, 1.7), np.arange(30_000.0, 0.0, -2.3)])[::5]
    capped = 0
    for mixing, offset in ((0.003, 0.0), (0.001, -15.0), (0.008, 10.0)):  # unsaturated at the ground
        memo = np.full(atmosphere.STATE_MEMO, np.nan)
        got = np.array([atmosphere.air_state(z, layers, mixing, offset, memo) for z in heights])
        plain = np.array([atmosphere.air_state(z, layers, mixing, offset, np.empty(0)) for z in heights])
        np.testing.assert_allclose(got[:, 2], plain[:, 2], rtol=1.2e-14, atol=0.0)
        vapour = mixing * plain[:, 1] / (atmosphere.EPSILON_VAPOUR + mixing)
        capped += int(np.sum(vapour > [atmosphere.saturation_pressure_pa(t) for t in plain[:, 0]]))
    assert capped > 100  # the cap did bind on the way
