"""Mean wind profiles and Kasdin pink-noise gusts (PHYSICS.md section 4)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import welch

from srtfs.core.wind import (
    PINK_STD,
    gust_at,
    gust_samples,
    gust_series,
    gust_start,
    kasdin_coefficients,
    log_law_speed,
    mean_wind_enu,
    pink_noise,
    power_law_speed,
    table_wind_enu,
    wind_components,
)

# Kasdin (1995) AR(2) with alpha = 5/3: x_n = w_n + p1 x_(n-1) + p2 x_(n-2), by hand
P1, P2 = 5.0 / 6.0, 5.0 / 72.0


@pytest.fixture(scope="module")
def long_series():
    normals = np.random.default_rng(20090521).standard_normal((200, 20000))
    return pink_noise(normals)[0]


def test_direction_is_where_the_wind_blows_from():
    east, north = wind_components(5.0, np.array([270.0, 0.0, 90.0, 180.0, 225.0]))
    s = 5.0 / np.sqrt(2.0)
    np.testing.assert_allclose(east, [5.0, 0.0, -5.0, 0.0, s], atol=1e-12)
    np.testing.assert_allclose(north, [0.0, -5.0, 0.0, 5.0, s], atol=1e-12)


def test_power_law_oracle():
    # PHYSICS.md section 4: 5 m/s at 10 m, exponent 1/7 -> 6.95 m/s at 100 m, 9.65 m/s at 1 km
    speed = power_law_speed(np.array([-1.0, 0.0, 10.0, 100.0, 1000.0]), 5.0, 10.0, 1.0 / 7.0)
    np.testing.assert_allclose(speed, [0.0, 0.0, 5.0, 6.95, 9.65], atol=0.005)


def test_log_law_values():
    # hand: u* = 0.41 * 5 / ln(10 / 0.03) = 0.352892 m/s; U(100) = u*/0.41 ln(100 / 0.03)
    u_star = 0.41 * 5.0 / np.log(10.0 / 0.03)
    np.testing.assert_allclose(u_star, 0.352892, atol=1e-6)
    speed = log_law_speed(np.array([0.0, 0.03, 10.0, 100.0]), 5.0, 10.0, 0.03)
    np.testing.assert_allclose(
        speed, [0.0, 0.0, 5.0, u_star / 0.41 * np.log(100.0 / 0.03)], rtol=1e-12
    )
    np.testing.assert_allclose(speed[3], 6.981863, atol=1e-6)


def test_table_interpolates_components_and_holds_the_ends():
    heights, speeds, directions = [100.0, 1100.0], [10.0, 10.0], [270.0, 0.0]
    east, north = table_wind_enu(
        np.array([0.0, 100.0, 600.0, 1100.0, 5000.0]), heights, speeds, directions
    )
    # 10 m/s toward east at 100 m, 10 m/s toward south at 1100 m: halfway (5, -5)
    np.testing.assert_allclose(east, [10.0, 10.0, 5.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(north, [0.0, 0.0, -5.0, -10.0, -10.0], atol=1e-12)


def test_mean_wind_profiles_per_flight():
    z = np.array([10.0, 100.0, 1000.0])
    speed = np.array([5.0, 4.0, 2.0])
    east, north = mean_wind_enu(z, "power_law", speed, 270.0)
    np.testing.assert_allclose(east, speed * (z / 10.0) ** (1.0 / 7.0), rtol=1e-12)
    np.testing.assert_allclose(north, 0.0, atol=1e-12)
    east, north = mean_wind_enu(z, "constant", speed, np.array([180.0, 180.0, 0.0]))
    np.testing.assert_allclose(north, [5.0, 4.0, -2.0], atol=1e-12)
    east, _ = mean_wind_enu(z, "constant", 3.0, 270.0)
    np.testing.assert_allclose(east, [3.0, 3.0, 3.0], atol=1e-12)
    east, _ = mean_wind_enu(z, "log_law", speed, 270.0, roughness_length_m=0.1)
    np.testing.assert_allclose(east, speed * np.log(z / 0.1) / np.log(100.0), rtol=1e-12)
    table = np.array([[0.0, 2000.0], [4.0, 8.0], [90.0, 90.0]])
    east, _ = mean_wind_enu(z, "table", speed, 0.0, table=table)
    np.testing.assert_allclose(east, -(4.0 + 4.0 * z / 2000.0), rtol=1e-12)


def test_mean_wind_errors():
    with pytest.raises(ValueError, match="unknown wind profile"):
        mean_wind_enu(10.0, "cubic", 5.0, 0.0)
    with pytest.raises(ValueError, match="table"):
        mean_wind_enu(10.0, "table", 5.0, 0.0)


def test_kasdin_coefficients():
    # PHYSICS.md section 4: a0 = 1, a_k = (k - 1 - alpha/2) a_(k-1) / k -> 1, -5/6, -5/72
    np.testing.assert_allclose(
        kasdin_coefficients(5.0 / 3.0, 2), [1.0, -0.833333, -0.0694444], atol=5e-7
    )
    # alpha = 1 (1/f noise), 3 poles, by hand: 1, -1/2, -1/8, -1/16
    np.testing.assert_allclose(kasdin_coefficients(1.0, 3), [1.0, -0.5, -0.125, -0.0625])


def test_ar2_stationary_std_analytic():
    # Box & Jenkins: gamma0 = (1 - p2) / ((1 + p2) ((1 - p2)^2 - p1^2)) for unit white noise
    gamma0 = (1.0 - P2) / ((1.0 + P2) * ((1.0 - P2) ** 2 - P1**2))
    # the same from the Yule-Walker equations solved numerically
    yule_walker = np.array([[1.0, -P1, -P2], [-P1, 1.0 - P2, 0.0], [-P2, -P1, 1.0]])
    gammas = np.linalg.solve(yule_walker, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(gammas[0], gamma0, rtol=1e-12)
    # exact: 2.252546; PHYSICS.md quotes 2.2526 (the constant used), 2.4e-5 relative apart
    np.testing.assert_allclose(np.sqrt(gamma0), 2.252546, atol=5e-7)
    np.testing.assert_allclose(PINK_STD, np.sqrt(gamma0), atol=1e-4)


def test_long_series_std(long_series):
    np.testing.assert_allclose(long_series[:, 100:].std(), 2.2526, rtol=0.02)


def test_pink_spectrum(long_series):
    f, psd = welch(long_series, fs=20.0, nperseg=2048, axis=-1)
    psd = psd.mean(axis=0)
    band = (f >= 0.5) & (f <= 5.0)
    slope = np.polyfit(np.log(f[band]), np.log(psd[band]), 1)[0]
    assert -1.8 < slope < -1.5
    # analytic one-sided PSD of the AR(2) filter: (2 / fs) / |1 - p1 z^-1 - p2 z^-2|^2
    z = np.exp(-2j * np.pi * f[band] / 20.0)
    analytic = (2.0 / 20.0) / np.abs(1.0 - P1 * z - P2 * z**2) ** 2
    np.testing.assert_allclose(psd[band], analytic, rtol=0.08)


def test_recursion_by_hand_and_reproducibility():
    w = np.array([[1.0, 0.0, 0.0, 2.0], [0.5, -1.0, 0.0, 0.0]])
    x, state = pink_noise(w)
    hand = np.zeros_like(w)
    for n in range(4):
        hand[:, n] = (
            w[:, n] + P1 * (hand[:, n - 1] if n else 0) + P2 * (hand[:, n - 2] if n > 1 else 0)
        )
    np.testing.assert_allclose(x, hand, rtol=1e-12)
    np.testing.assert_allclose(state, hand[:, -2:], rtol=1e-12)
    np.testing.assert_array_equal(pink_noise(w)[0], x)


@pytest.mark.parametrize("split", [1, 2, 7])
def test_state_continues_the_series(split):
    w = np.random.default_rng(7).standard_normal((3, 40))
    whole, state = pink_noise(w)
    first, mid = pink_noise(w[:, :split])
    second, end = pink_noise(w[:, split:], mid)
    np.testing.assert_allclose(np.concatenate([first, second], axis=1), whole, rtol=1e-12)
    np.testing.assert_allclose(end, state, rtol=1e-12)


def test_gust_samples(long_series):
    normals = np.random.default_rng(20090521).standard_normal((200, 20000))
    gusts = gust_samples(normals, drop=10)
    assert gusts.shape == (200, 19990)
    np.testing.assert_allclose(gusts, long_series[:, 10:] / 2.2526, rtol=1e-12)
    np.testing.assert_allclose(gusts.std(), 1.0, rtol=0.02)


def test_kernel_gust_series_is_the_filtered_stream():
    # the kernel's per-flight series: sample k is the Kasdin filter over the flight's own
    # N(0, 1) gust stream (counters 0, 1, ...), the first 10 outputs dropped, over PINK_STD
    from srtfs.core import rng

    key = rng.flight_keys(3, np.arange(1))[0]
    normals = rng.normals(np.array([key]), rng.STREAM_GUST, np.arange(410)[None, :])
    np.testing.assert_allclose(gust_series(key, 400), gust_samples(normals)[0, :400], rtol=1e-12)


def test_kernel_gust_interpolates_between_samples():
    from srtfs.core import rng

    key = np.uint64(rng.flight_keys(5, np.arange(1))[0])
    ring, state = np.zeros(32), np.zeros(3)
    gust_start(ring, state, key)
    at = [gust_at(t, ring, state, key) for t in (0.0, 0.05, 0.075, 0.1, 0.125)]
    np.testing.assert_allclose(at[2], 0.5 * (at[1] + at[3]), rtol=1e-12)
    samples = gust_series(key, 4)
    np.testing.assert_allclose([at[0], at[1], at[3]], samples[:3], rtol=1e-12)
    np.testing.assert_allclose(at[4], 0.5 * (samples[2] + samples[3]), rtol=1e-12)
