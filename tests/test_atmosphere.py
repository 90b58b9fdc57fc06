"""US Standard Atmosphere 1976, ISA + dT site adaptation and humidity (PHYSICS.md section 3)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from srtfs.core import atmosphere
from srtfs.core.atmosphere import (
    STANDARD_LAYERS,
    Layers,
    dynamic_viscosity_pa_s,
    geometric_height_m,
    geopotential_height_m,
    layered_atmosphere,
    mixing_ratio_from_rh,
    moist_density_kgm3,
    saturation_vapour_pressure_pa,
    site_layers,
    standard_atmosphere,
)

# U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562), Table I, at geometric altitude, as quoted
# in PHYSICS.md section 3: z (km), T (K), p (Pa), rho (kg/m^3), a (m/s).
US76_TABLE = [
    (0, 288.150, 101325, 1.22500, 340.294),
    (1, 281.651, 89876.29, 1.11166, 336.435),
    (5, 255.676, 54048.29, 0.736428, 320.546),
    (11, 216.774, 22699.96, 0.364802, 295.154),
    (20, 216.650, 5529.312, 0.0889099, 295.070),
    (32, 228.490, 889.0644, 0.0135552, 303.025),
    (47, 269.684, 115.8511, 1.49652e-3, 329.210),
    (51, 270.650, 70.45801, 9.06902e-4, 329.799),
    (71, 216.846, 4.479563, 7.19652e-5, 295.203),
    (86, 186.946, 0.3733805, 6.95782e-6, 274.096),
]

# US76 Table 4 layer bases (geopotential m', T_b K, p_b Pa), as quoted in PHYSICS.md section 3.
US76_BASES = [
    (0, 288.15, 101325),
    (11000, 216.65, 22632.06),
    (20000, 216.65, 5474.889),
    (32000, 228.65, 868.0187),
    (47000, 270.65, 110.9063),
    (51000, 270.65, 66.93887),
    (71000, 214.65, 3.956420),
    (84852, 186.946, 0.3733836),
]


@pytest.mark.parametrize("row", US76_TABLE, ids=[f"{r[0]}km" for r in US76_TABLE])
def test_standard_atmosphere_matches_us76_table(row):
    z_km, *expected = row
    actual = standard_atmosphere(z_km * 1000.0)
    np.testing.assert_allclose(actual, expected, rtol=1e-4)


def test_standard_atmosphere_vectorised_and_layered_agree_with_table():
    table = np.array(US76_TABLE, dtype=float)
    z_m = table[:, 0] * 1000.0
    for actual in (standard_atmosphere(z_m), layered_atmosphere(z_m, STANDARD_LAYERS)):
        for value, column in zip(actual, table[:, 1:].T, strict=True):
            np.testing.assert_allclose(value, column, rtol=1e-4)


def test_layer_base_pressures_match_us76_table_4():
    bases = np.array(US76_BASES)
    np.testing.assert_allclose(STANDARD_LAYERS.base_h_m, bases[:, 0])
    np.testing.assert_allclose(STANDARD_LAYERS.base_t_k, bases[:, 1], atol=5e-4)
    np.testing.assert_allclose(STANDARD_LAYERS.base_p_pa, bases[:, 2], rtol=2e-6)


@pytest.mark.parametrize("z_m", [86000.5, 90000.0, np.array([1000.0, 100000.0])])
def test_above_86_km_is_an_error(z_m):
    with pytest.raises(ValueError, match="above 86 km"):
        standard_atmosphere(z_m)


def test_below_minus_5_km_is_an_error_and_minus_5_km_uses_first_lapse():
    with pytest.raises(ValueError, match="below -5 km"):
        standard_atmosphere(-5001.0)
    t_k, p_pa, _, _ = standard_atmosphere(-5000.0)
    # hand calculation: H = r0 z / (r0 + z), T = T0 - 0.0065 H, p = p0 (T/T0)^(g0 M0/(R* 0.0065))
    h = 6356766.0 * -5000.0 / (6356766.0 - 5000.0)
    t_hand = 288.15 - 0.0065 * h
    p_hand = 101325.0 * (t_hand / 288.15) ** (9.80665 * 0.0289644 / (8.31432 * 0.0065))
    np.testing.assert_allclose([t_k, p_pa], [t_hand, p_hand], rtol=1e-12)


def test_layered_continues_isothermally_above_86_km():
    z_m = np.array([86000.0, 95000.0, 120000.0])
    t_k, p_pa, rho, a = layered_atmosphere(z_m, STANDARD_LAYERS)
    np.testing.assert_allclose(t_k, 186.946, atol=1e-9)
    # isothermal hydrostatic law with constant g0: p2/p1 = exp(-g0 M0 (H2 - H1) / (R* T))
    h = geopotential_height_m(z_m)
    ratio = np.exp(-9.80665 * 0.0289644 * (h - h[0]) / (8.31432 * 186.946))
    np.testing.assert_allclose(p_pa / p_pa[0], ratio, rtol=1e-10)
    assert np.all(np.isfinite(rho)) and np.all(np.isfinite(a))


def test_geopotential_of_11_km():
    # hand calculation: 6356766 * 11000 / (6356766 + 11000) = 10980.998 m'
    np.testing.assert_allclose(geopotential_height_m(11000.0), 10980.998, atol=1e-3)


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=-5000.0, max_value=200000.0, allow_nan=False))
def test_geopotential_round_trip(z_m):
    np.testing.assert_allclose(geometric_height_m(geopotential_height_m(z_m)), z_m, atol=1e-6)
    assert geopotential_height_m(z_m) <= z_m + 1e-9


def test_site_adaptation_oracle():
    # PHYSICS.md section 3: site 1401 m, 308.15 K, 86000 Pa, ISA + dT
    layers = site_layers(1401.0, 308.15, 86000.0)
    t_k, p_pa, rho, _ = layered_atmosphere(np.array([5000.0, 10000.0]), layers)
    np.testing.assert_allclose(t_k, [284.78, 252.36], atol=0.005)
    np.testing.assert_allclose(p_pa, [56816.0, 30100.0], atol=0.5)
    np.testing.assert_allclose(rho, [0.69502, 0.41552], atol=5e-6)


def test_site_adaptation_per_flight_equals_shared():
    shared = site_layers(1401.0, 308.15, 86000.0)
    per_flight = site_layers(np.full(3, 1401.0), 308.15, 86000.0)
    assert per_flight.base_t_k.shape == (8, 3) and per_flight.base_p_pa.shape == (8, 3)
    z_m = np.array([1401.0, 5000.0, 10000.0])
    for a, b in zip(
        layered_atmosphere(z_m, shared), layered_atmosphere(z_m, per_flight), strict=True
    ):
        np.testing.assert_allclose(b, a, rtol=1e-13)


def test_per_flight_batch_equals_each_flight_alone():
    elevation_m = np.array([0.0, 1401.0, 2500.0, -300.0])
    temperature_k = np.array([288.15, 308.15, 270.0, 315.0])
    pressure_pa = np.array([101325.0, 86000.0, 74000.0, 105000.0])
    batch = site_layers(elevation_m, temperature_k, pressure_pa)
    z_m = np.array([500.0, 5000.0, 25000.0, 90000.0])
    w = np.array([0.0, 0.01, 0.002, 0.02])
    out = layered_atmosphere(z_m, batch, w, np.array([0.0, 1.0, -2.0, 0.5]))
    for i in range(4):
        alone = site_layers(elevation_m[i], temperature_k[i], pressure_pa[i])
        ref = layered_atmosphere(z_m[i], alone, w[i], [0.0, 1.0, -2.0, 0.5][i])
        sub = layered_atmosphere(z_m[[i]], batch.take([i]), w[[i]], [0.0, 1.0, -2.0, 0.5][i])
        for value, expected, taken in zip(out, ref, sub, strict=True):
            np.testing.assert_allclose(value[i], expected, rtol=1e-13)
            np.testing.assert_allclose(taken, [expected], rtol=1e-13)


def test_take_on_shared_layers_is_identity():
    assert STANDARD_LAYERS.take([0, 1]) is STANDARD_LAYERS
    assert isinstance(STANDARD_LAYERS, Layers)


def test_standard_site_gives_standard_layers():
    layers = site_layers(1401.0)
    np.testing.assert_allclose(layers.base_t_k, STANDARD_LAYERS.base_t_k, rtol=1e-13)
    np.testing.assert_allclose(layers.base_p_pa, STANDARD_LAYERS.base_p_pa, rtol=1e-12)


@settings(max_examples=100, deadline=None)
@given(
    st.floats(min_value=-400.0, max_value=5000.0),
    st.floats(min_value=230.0, max_value=320.0),
    st.floats(min_value=50000.0, max_value=108000.0),
)
def test_site_layers_pass_through_the_site(elevation_m, temperature_k, pressure_pa):
    layers = site_layers(elevation_m, temperature_k, pressure_pa)
    t_k, p_pa, _, _ = layered_atmosphere(elevation_m, layers)
    np.testing.assert_allclose([t_k, p_pa], [temperature_k, pressure_pa], rtol=1e-12)
    np.testing.assert_allclose(
        np.diff(layers.base_t_k), np.diff(STANDARD_LAYERS.base_t_k), atol=1e-9
    )


def test_invalid_site_is_an_error():
    with pytest.raises(ValueError, match="positive"):
        site_layers(0.0, pressure_pa=-1.0)


def test_humidity_worked_example():
    # PHYSICS.md section 3: 30 degC, 101325 Pa, RH 80 % (Buck 1996; CIPM gas constants)
    e_s = saturation_vapour_pressure_pa(303.15)
    np.testing.assert_allclose(e_s, 4245.13, atol=0.005)
    np.testing.assert_allclose(0.8 * e_s, 3396.10, atol=0.005)
    np.testing.assert_allclose(moist_density_kgm3(101325.0, 303.15, 3396.10), 1.149615, atol=5e-7)
    np.testing.assert_allclose(moist_density_kgm3(101325.0, 303.15, 0.0), 1.164366, atol=5e-7)
    # hand calculation from the published e: w = 0.622 e / (p - e)
    w_hand = 0.622 * 3396.10 / (101325.0 - 3396.10)
    np.testing.assert_allclose(mixing_ratio_from_rh(303.15, 101325.0, 0.8), w_hand, rtol=1e-6)


def test_layered_moist_density_at_the_site():
    layers = site_layers(0.0, 303.15, 101325.0)
    w = mixing_ratio_from_rh(303.15, 101325.0, 0.8)
    _, _, rho, _ = layered_atmosphere(0.0, layers, mixing_ratio=w)
    # the dry part uses US76's R = 287.0531 rather than CIPM's 287.058: 1.7e-5 relative
    np.testing.assert_allclose(rho, 1.149615, rtol=3e-5)


def test_vapour_capped_at_saturation_aloft():
    # w = 0.5 is far above saturation at 10 km; e = e_s(T) there (hand: Buck at T, moist formula)
    t_k, p_pa, rho, _ = layered_atmosphere(10000.0, STANDARD_LAYERS, mixing_ratio=0.5)
    e_s = 611.21 * np.exp(
        (18.678 - (t_k - 273.15) / 234.5) * (t_k - 273.15) / (t_k - 273.15 + 257.14)
    )
    np.testing.assert_allclose(
        rho, (p_pa - e_s) / (287.0531 * t_k) + e_s / (461.495 * t_k), rtol=1e-6
    )


def test_temperature_offset_moves_density_not_pressure():
    t0, p0, _, _ = standard_atmosphere(3000.0)
    t_k, p_pa, rho, a = layered_atmosphere(3000.0, STANDARD_LAYERS, temperature_offset_k=5.0)
    np.testing.assert_allclose([t_k, p_pa], [t0 + 5.0, p0], rtol=1e-13)
    np.testing.assert_allclose(rho, p0 / (287.0531 * (t0 + 5.0)), rtol=1e-6)
    np.testing.assert_allclose(a, np.sqrt(1.4 * 287.0531 * (t0 + 5.0)), rtol=1e-6)


def test_sutherland_viscosity_matches_us76():
    # US76 Table I: mu = 1.7894e-5 Pa s at 0 m (288.15 K), 1.4216e-5 at 11-20 km (216.65 K)
    np.testing.assert_allclose(
        dynamic_viscosity_pa_s([288.15, 216.65]), [1.7894e-5, 1.4216e-5], rtol=1e-4
    )
    np.testing.assert_allclose(dynamic_viscosity_pa_s(273.15), 1.716e-5, rtol=1e-12)


def test_saturated_air_boils_at_the_boiling_point_of_water():
    # at 101.325 kPa water boils at 373.12 K (ITS-90; Buck's fit within 0.1 K): saturated air
    # holds its water below it and none above (the mixing ratio would turn negative)
    assert atmosphere.boiling(372.9, 101325.0, 1.0) == ""
    assert "water boils there" in atmosphere.boiling(373.4, 101325.0, 1.0)
    assert atmosphere.boiling(400.0, 86000.0, 0.3) == ""  # 73 kPa of vapour: humid, not boiling
    assert atmosphere.mixing_ratio_from_rh(400.0, 86000.0, 0.3) > 0.0
