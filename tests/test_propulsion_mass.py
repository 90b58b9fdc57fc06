"""srtfs.core.propulsion and srtfs.core.mass: analytic curves, class boundaries, parallel axes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from srtfs.core import mass, propulsion

# Triangle: 0 -> 100 N at 1 s -> 0 at 3 s. Impulse = 0.5 * 3 s * 100 N = 150 N s.
TIME_S = np.array([0.0, 1.0, 3.0])
THRUST_N = np.array([0.0, 100.0, 0.0])


def test_triangle_impulse_and_burn_time():
    cum = propulsion.cumulative_impulse(TIME_S, THRUST_N)
    np.testing.assert_allclose(cum, [0.0, 50.0, 150.0], rtol=1e-12)
    assert propulsion.total_impulse_ns(TIME_S, THRUST_N) == pytest.approx(150.0, rel=1e-12)
    assert propulsion.burn_time_s(TIME_S, THRUST_N) == 3.0


def test_thrust_interpolation_and_zero_outside():
    t = np.array([-1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 4.0])
    out = propulsion.thrust_n(t, TIME_S, THRUST_N)
    np.testing.assert_allclose(out, [0.0, 0.0, 50.0, 100.0, 50.0, 0.0, 0.0], atol=1e-12)
    # burn_time_scale 2: F(t) = F0(t/2)/2 -> peak 50 N at 2 s
    out = propulsion.thrust_n(np.array([2.0, 6.5]), TIME_S, THRUST_N, 1.0, 2.0)
    np.testing.assert_allclose(out, [50.0, 0.0], atol=1e-12)


def _impulse_of_scaled_curve(thrust_scale: float, burn_time_scale: float) -> float:
    # The scaled curve is piecewise linear with breakpoints at s_b * TIME_S: the trapezoid
    # rule on a grid that contains them is exact.
    grid = np.union1d(np.linspace(-1.0, 4.0 * burn_time_scale, 2001), burn_time_scale * TIME_S)
    force = propulsion.thrust_n(grid, TIME_S, THRUST_N, thrust_scale, burn_time_scale)
    return float(np.sum(0.5 * (force[1:] + force[:-1]) * np.diff(grid)))


@settings(max_examples=40, deadline=None)
@given(st.floats(0.5, 1.5), st.floats(0.5, 2.0))
def test_scaling_laws(thrust_scale, burn_time_scale):
    np.testing.assert_allclose(
        _impulse_of_scaled_curve(thrust_scale, 1.0), 150.0 * thrust_scale, rtol=1e-9
    )
    np.testing.assert_allclose(_impulse_of_scaled_curve(1.0, burn_time_scale), 150.0, rtol=1e-9)


def test_per_flight_scales_broadcast():
    t = np.array([1.0, 2.0, 1.0])
    out = propulsion.thrust_n(
        t, TIME_S, THRUST_N, np.array([1.0, 1.0, 1.1]), np.array([1.0, 2.0, 1.0])
    )
    np.testing.assert_allclose(out, [100.0, 50.0, 110.0], rtol=1e-12)


@pytest.mark.parametrize(
    ("impulse_ns", "letter"),
    [
        (1.25, "1/2A"),
        (1.26, "A"),
        (2.5, "A"),
        (2.51, "B"),
        (0.3, "1/8A"),
        (0.5, "1/4A"),
        (10_240.0, "M"),  # N: 10,240.01-20,480 N s (NAR)
        (10_240.01, "N"),
        (13_766.0, "N"),  # CTI N2500
        (20_480.0, "N"),
        (20_480.01, "O"),
        (6_026.0, "M"),  # CTI M1670 (5,120.01-10,240)
        (4_895.0, "L"),  # CTI L1395
        (2.5 * 2**25, "Z"),
        (2.5 * 2**25 * 1.01, "Z+"),
    ],
)
def test_impulse_class_boundaries(impulse_ns, letter):
    assert propulsion.impulse_class(impulse_ns) == letter


def test_impulse_class_label_and_errors():
    # (13766 - 10240) / (20480 - 10240) = 0.344
    assert propulsion.impulse_class_label(13_766.0) == "N (34 % of the class range)"
    assert propulsion.impulse_class_label(20_480.0) == "N (100 % of the class range)"
    assert propulsion.impulse_class_label(1e9) == "Z+"
    with pytest.raises(ValueError):
        propulsion.impulse_class(0.0)


def test_real_motor_total_impulse(shared_data):
    # CTI N2500: 13,766 N s, 5.42 s (data/README.md; OpenRocket's RASAero motor list)
    rows = [
        line.split()
        for line in (shared_data / "motors" / "Cesaroni_N2500.eng").read_text().splitlines()
        if line.strip() and not line.startswith(";")
    ][1:]
    pairs = np.array([[float(a), float(b)] for a, b in rows])
    time_s = np.concatenate(([0.0], pairs[:, 0]))
    thrust = np.concatenate(([0.0], pairs[:, 1]))
    impulse = propulsion.total_impulse_ns(time_s, thrust)
    np.testing.assert_allclose(impulse, 13_766.0, rtol=1e-3)
    assert propulsion.burn_time_s(time_s, thrust) == pytest.approx(5.42)
    assert propulsion.impulse_class(impulse) == "N"


def test_burned_fraction_values_and_monotone():
    f = propulsion.burned_fraction(np.array([-1.0, 0.0, 1.0, 3.0, 10.0]), TIME_S, THRUST_N)
    np.testing.assert_allclose(f, [0.0, 0.0, 1.0 / 3.0, 1.0, 1.0], atol=1e-12)
    # stretched burn: at t = 2 s with s_b = 2 the unscaled curve is at 1 s
    f2 = propulsion.burned_fraction(np.array([2.0]), TIME_S, THRUST_N, 2.0)
    np.testing.assert_allclose(f2, [1.0 / 3.0], rtol=1e-12)
    t = np.linspace(-1.0, 5.0, 601)
    f = propulsion.burned_fraction(t, TIME_S, THRUST_N)
    assert np.all(np.diff(f) >= 0.0) and f[0] == 0.0 and f[-1] == 1.0


def test_burned_fraction_is_the_delivered_impulse_within_a_segment():
    # F rises 0 -> 100 N over 1 s, then falls to 0 at 3 s (150 N s in all): by 0.5 s the
    # motor has delivered 100 * 0.5^2 / 2 = 12.5 N s (a twelfth, not the sixth a linear blend
    # of the knots' impulses gives); by 2 s, 50 + 100 - 50 / 2 = 125 N s
    f = propulsion.burned_fraction(np.array([0.5, 2.0]), TIME_S, THRUST_N)
    np.testing.assert_allclose(f, [12.5 / 150.0, 125.0 / 150.0], rtol=1e-12)
    # the hybrid's flow table alike: 0 -> 4 kg/s over 4 s has consumed 4 * 2^2 / (2 * 4) = 2 kg at 2 s
    np.testing.assert_allclose(propulsion.consumed_mass_kg(np.array([2.0]), np.array([0.0, 4.0]),
                                                           np.array([0.0, 4.0])), [2.0], rtol=1e-12)


def test_solid_mass_flow_integrates_to_the_propellant():
    cum = propulsion.cumulative_impulse(TIME_S, THRUST_N)
    # peak: 6 kg * 100 N / 150 N s = 4 kg/s; integral over the burn = 6 kg (trapezoid exact)
    mdot = propulsion.mass_flow_kgps(TIME_S, TIME_S, THRUST_N, cum, 6.0)
    np.testing.assert_allclose(mdot, [0.0, 4.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(np.sum(0.5 * (mdot[1:] + mdot[:-1]) * np.diff(TIME_S)), 6.0)
    stretched = propulsion.mass_flow_kgps(np.array([2.0]), TIME_S, THRUST_N, cum, 6.0, 2.0, 1.3)
    np.testing.assert_allclose(stretched, [2.0], rtol=1e-12)


def test_hybrid_consumed_mass_of_a_constant_flow():
    flow_t, flow = np.array([0.0, 5.0]), np.array([2.0, 2.0])
    t = np.array([-1.0, 0.0, 1.5, 5.0, 8.0])
    np.testing.assert_allclose(
        propulsion.consumed_mass_kg(t, flow_t, flow), [0.0, 0.0, 3.0, 10.0, 10.0], atol=1e-12
    )
    np.testing.assert_allclose(propulsion.flow_at(t, flow_t, flow), [0, 2, 2, 2, 0], atol=1e-12)
    # a ramp 0 -> 4 kg/s over 4 s: consumed 0.5 * 4 * 4 = 8 kg
    np.testing.assert_allclose(
        propulsion.consumed_mass_kg(np.array([4.0]), np.array([0.0, 4.0]), np.array([0.0, 4.0])),
        [8.0],
    )


def test_cylinder_pitch_inertia_by_hand():
    # 6 kg, r = 0.05 m, L = 0.8 m: 6 (3 * 0.0025 + 0.64) / 12 = 0.32375 kg m^2
    np.testing.assert_allclose(mass.cylinder_pitch_inertia(6.0, 0.05, 0.8), 0.32375, rtol=1e-12)


def test_parallel_axis_two_point_masses():
    # 2 kg at 1 m and 3 kg at 2 m (no own inertia): CG = (2 + 6)/5 = 1.6 m,
    # I = 2 * 0.6^2 + 3 * 0.4^2 = 0.72 + 0.48 = 1.2 kg m^2.
    m, cg, inertia = mass.mass_properties(2.0, 1.0, 0.0, [(3.0, 2.0, 0.0)])
    np.testing.assert_allclose([m, cg, inertia], [5.0, 1.6, 1.2], rtol=1e-12)
    # with own inertias 0.5 and 0.25 kg m^2: I = 1.2 + 0.75
    m, cg, inertia = mass.mass_properties(2.0, 1.0, 0.5, [(3.0, 2.0, 0.25)])
    np.testing.assert_allclose(inertia, 1.95, rtol=1e-12)


def test_mass_properties_broadcast_over_flights():
    n = 5
    dry = np.full(n, 22.5)
    burned = np.linspace(0.0, 1.0, n)
    grain = mass.solid_grain(6.778, 2.7, 0.049, 0.9, burned)
    m, cg, inertia = mass.mass_properties(dry, 1.95, 19.0, [grain])
    assert m.shape == cg.shape == inertia.shape == (n,)
    np.testing.assert_allclose(m, 22.5 + 6.778 * (1 - burned), rtol=1e-12)
    # burnt out: the dry vehicle alone
    np.testing.assert_allclose([m[-1], cg[-1], inertia[-1]], [22.5, 1.95, 19.0], rtol=1e-12)
    # full: CG = (22.5 * 1.95 + 6.778 * 2.7) / 29.278
    np.testing.assert_allclose(cg[0], (22.5 * 1.95 + 6.778 * 2.7) / 29.278, rtol=1e-12)
    # each column equals the same calculation done alone (batch == single flight)
    for k in range(n):
        single = mass.mass_properties(
            22.5, 1.95, 19.0, [mass.solid_grain(6.778, 2.7, 0.049, 0.9, burned[k])]
        )
        np.testing.assert_allclose([m[k], cg[k], inertia[k]], single, rtol=1e-12)


def test_solid_grain_inertia_is_a_cylinder_of_the_remaining_mass():
    m, cg, inertia = mass.solid_grain(np.array([6.0, 6.0]), 2.7, 0.05, 0.8, np.array([0.0, 0.5]))
    np.testing.assert_allclose(m, [6.0, 3.0])
    np.testing.assert_allclose(cg, [2.7, 2.7])
    np.testing.assert_allclose(inertia, [0.32375, 0.161875], rtol=1e-12)
