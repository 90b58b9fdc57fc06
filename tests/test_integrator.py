"""The batch RKF45 stepper, its dense output and event location (srtfs.core.integrate).

References: Fehlberg (1969), NASA TR R-315 (the tableau and its orders); PHYSICS.md §2 (the
oracle values for y' = y, h = 0.1); Hairer, Nørsett & Wanner, *Solving ODEs I* (2nd ed.),
§II.4 (step-size control: the error norm and the controller h·0.9·err^(-1/5)).
"""

from __future__ import annotations

import numpy as np
import pytest

from srtfs.core import integrate


def _growth(t, y):
    return y


def _decay(t, y):
    return -y


def _integrate(f, y0, t_end, h, extrapolate=False):
    """Fixed-step RKF45 from 0 to t_end with a step that divides it."""
    steps = int(round(t_end / h))
    y = np.array(y0, float)
    t = 0.0
    for _ in range(steps):
        y, _ = integrate.rkf45_step(f, t, y, h, extrapolate=extrapolate)
        t += h
    return y


# -- the oracle -------------------------------------------------------------------------------
# PHYSICS.md §2: y' = y, y(0) = 1, h = 0.1 → y4 = 1.1051709294872, y5 = 1.1051709171474
# (exact e^0.1 = 1.1051709180756). Both are pure tableau arithmetic: agree to 1e-13.
Y4_ORACLE = 1.1051709294872
Y5_ORACLE = 1.1051709171474


def test_oracle_fourth_order_propagated():
    y = np.ones((1, 3))
    y1, err = integrate.rkf45_step(_growth, 0.0, y, 0.1)
    np.testing.assert_allclose(y1, Y4_ORACLE, rtol=0, atol=1e-13)
    np.testing.assert_allclose(err, Y5_ORACLE - Y4_ORACLE, rtol=1e-4, atol=1e-15)


def test_oracle_local_extrapolation_propagates_fifth_order():
    y = np.ones((1, 2))
    y1, err = integrate.rkf45_step(_growth, 0.0, y, 0.1, extrapolate=True)
    np.testing.assert_allclose(y1, Y5_ORACLE, rtol=0, atol=1e-13)
    # the error estimate is y5 - y4 whichever solution is propagated
    np.testing.assert_allclose(err, Y5_ORACLE - Y4_ORACLE, rtol=1e-4, atol=1e-15)


def test_oracle_with_given_first_stage_and_per_flight_step():
    # k1 = f(t, y) may be passed in; h may be (N,): column j uses its own step.
    h = np.array([0.1, 0.05, 0.1])
    y = np.array([[1.0, 1.0, 2.0]])
    y1, err = integrate.rkf45_step(_growth, 0.0, y, h, k1=y.copy())
    y_half, _ = integrate.rkf45_step(_growth, 0.0, np.ones((1, 1)), 0.05)
    np.testing.assert_allclose(y1[0], [Y4_ORACLE, y_half[0, 0], 2.0 * Y4_ORACLE], rtol=0, atol=1e-13)
    np.testing.assert_allclose(err[0, 2], 2.0 * (Y5_ORACLE - Y4_ORACLE), rtol=1e-4)


def test_error_estimate_is_fifth_order_locally():
    # The local error of the 4th-order solution is O(h^5): halving h divides y5 - y4 by ≈ 32.
    errs = [abs(integrate.rkf45_step(_decay, 0.0, np.ones((1, 1)), h)[1][0, 0])
            for h in (0.2, 0.1, 0.05)]
    np.testing.assert_allclose([errs[0] / errs[1], errs[1] / errs[2]], 32.0, rtol=0.15)


# -- global convergence ---------------------------------------------------------------------
def test_fourth_order_convergence_on_decay():
    # y' = -y, y(0) = 1: exact e^-t. Global error O(h^4): halving h divides it by ≈ 16.
    t_end = 2.0
    errors = [abs(_integrate(_decay, [[1.0]], t_end, h)[0, 0] - np.exp(-t_end))
              for h in (0.2, 0.1, 0.05)]
    ratios = np.array([errors[0] / errors[1], errors[1] / errors[2]])
    assert np.all((ratios > 12.0) & (ratios < 20.0)), ratios


def test_fourth_order_convergence_on_harmonic_oscillator():
    # x'' = -ω² x, x(0) = 1, v(0) = 0: x = cos ωt, v = -ω sin ωt (ω = 2 rad/s, two periods).
    omega = 2.0

    def osc(t, y):
        return np.stack([y[1], -omega**2 * y[0]])

    t_end = 2.0 * np.pi
    exact = np.array([np.cos(omega * t_end), -omega * np.sin(omega * t_end)])
    errors = []
    for h in (t_end / 64, t_end / 128, t_end / 256):
        y = _integrate(osc, [[1.0], [0.0]], t_end, h)
        errors.append(np.max(np.abs(y[:, 0] - exact)))
    ratios = np.array([errors[0] / errors[1], errors[1] / errors[2]])
    assert np.all((ratios > 12.0) & (ratios < 20.0)), ratios
    # and the solution itself is right (max error at h = T/256 of a unit-amplitude oscillation)
    assert errors[-1] < 1e-6


def test_extrapolated_solution_is_more_accurate():
    # Local extrapolation propagates the 5th-order solution: smaller global error on y' = -y.
    e4 = abs(_integrate(_decay, [[1.0]], 2.0, 0.1)[0, 0] - np.exp(-2.0))
    e5 = abs(_integrate(_decay, [[1.0]], 2.0, 0.1, extrapolate=True)[0, 0] - np.exp(-2.0))
    assert e5 < 0.2 * e4


# -- dense output ---------------------------------------------------------------------------
@pytest.mark.parametrize("coeffs", [(1.0, -2.0, 0.5, 3.0), (-0.3, 0.0, 4.0, -1.0), (0.0, 2.0, 0.0, 0.0)])
def test_hermite_exact_for_cubics(coeffs):
    # A cubic is fixed by its values and slopes at both ends: the Hermite interpolant is exact.
    a, b, c, d = coeffs
    t0, h = 1.3, np.array([0.4, 0.05])

    def poly(t):
        return a * t**3 + b * t**2 + c * t + d

    def slope(t):
        return 3 * a * t**2 + 2 * b * t + c

    y0, f0 = np.full((1, 2), poly(t0)), np.full((1, 2), slope(t0))
    t1 = t0 + h
    y1, f1 = poly(t1)[None, :], slope(t1)[None, :]
    for s in (0.0, 0.17, 0.5, 0.83, 1.0):
        got = integrate.hermite(y0, f0, y1, f1, h, s)
        np.testing.assert_allclose(got[0], poly(t0 + s * h), rtol=1e-13, atol=1e-13)


# -- event location ----------------------------------------------------------------------------
def test_hermite_root_linear_roots():
    # g(s) = s − r on a unit step: values −r and 1 − r, slopes 1 (a cubic Hermite that is linear)
    for r in (0.0137, 0.5, 0.999, 0.25):
        s = integrate.hermite_root(-r, 1.0, 1.0 - r, 1.0, 1.0)
        np.testing.assert_allclose(s, r, rtol=0, atol=2.0**-39)
        assert s >= r  # the returned bracket end is at or after the crossing


def test_hermite_root_nonlinear_and_sign_of_slope():
    # g = s² − 0.3 (Hermite-exact) rises through √0.3; g = 0.25 − s² falls through 1/2.
    s1 = integrate.hermite_root(-0.3, 0.0, 0.7, 2.0, 1.0)
    s2 = integrate.hermite_root(0.25, 0.0, -0.75, -2.0, 1.0)
    np.testing.assert_allclose(s1, np.sqrt(0.3), atol=1e-12)
    np.testing.assert_allclose(s2, 0.5, atol=1e-12)


def test_hermite_root_on_the_step_end():
    # g(1) = 0 exactly: the crossing is the end of the step.
    s = integrate.hermite_root(-1.0, 1.0, 0.0, 1.0, 1.0)
    np.testing.assert_allclose(s, 1.0, atol=1e-15)


def test_event_time_of_hermite_interpolated_flight():
    # A free-fall step z = z0 + v0 t − g t²/2 (a quadratic: Hermite exact); the crossing of
    # z = 0 at t* = (v0 + √(v0² + 2 g z0))/g, located to better than 1 µs on a 0.5 s step.
    g, z0, v0, h = 9.81, 1.0, -3.0, 0.5
    t_star = (v0 + np.sqrt(v0**2 + 2 * g * z0)) / g
    s = integrate.hermite_root(z0, v0, z0 + v0 * h - g * h * h / 2, v0 - g * h, h)
    np.testing.assert_allclose(s * h, t_star, rtol=0, atol=1e-6)


def test_kernel_step_functions_match_the_oracle():
    # the kernel's own stage and solution sums on y' = y (one flight, one row)
    y, h = np.ones(1), 0.1
    k = np.zeros((6, 1))
    yi = np.empty(1)
    k[0] = y
    for i in range(1, 6):
        integrate.stage_state(y, k, i, h, 1, yi)
        k[i] = yi
    out, err = np.empty(1), np.empty(1)
    integrate.solution(y, k, h, 1, False, out, err)
    np.testing.assert_allclose(out, [Y4_ORACLE], rtol=0, atol=1e-13)
    np.testing.assert_allclose(out + err, [Y5_ORACLE], rtol=0, atol=1e-13)
    integrate.solution(y, k, h, 1, True, out, np.empty(0))
    np.testing.assert_allclose(out, [Y5_ORACLE], rtol=0, atol=1e-13)


def test_kernel_stage_sums_are_the_tableau_rows():
    # stage_state and solution write the tableau's sums out stage by stage: each must equal
    # y + h Σ_j A[i, j] k[j] (and the B4/B5 rows) of Fehlberg's table, on arbitrary stages.
    rng = np.random.default_rng(11)
    rows, h = 12, 0.037
    y = rng.normal(size=rows)
    k = rng.normal(size=(7, rows))
    out = np.empty(rows)
    for i in range(1, 6):
        integrate.stage_state(y, k, i, h, rows, out)
        np.testing.assert_allclose(out, y + h * (integrate.A[i, :i] @ k[:i]), rtol=1e-14, atol=1e-15)
    err = np.empty(rows)
    integrate.solution(y, k, h, rows, False, out, err)
    np.testing.assert_allclose(out, y + h * (integrate.B4 @ k[:6]), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(err, h * ((integrate.B5 - integrate.B4) @ k[:6]), rtol=1e-12, atol=1e-15)
    integrate.solution(y, k, h, 6, True, out, np.empty(0))  # only the first rows are written
    np.testing.assert_allclose(out[:6], y[:6] + h * (integrate.B5 @ k[:6, :6]), rtol=1e-14, atol=1e-15)


# -- adaptive step control ---------------------------------------------------------------------
def test_error_norm_is_scaled_rms_per_flight():
    # HNW eq. (4.11): sqrt(mean((err_i / (atol + rtol max(|y0_i|, |y1_i|)))²)) per column.
    err = np.array([[1e-6, 3e-6], [2e-6, 0.0]])
    y0 = np.array([[1.0, -10.0], [0.0, 0.0]])
    y1 = np.array([[3.0, 5.0], [-1.0, 0.0]])
    rtol, atol = 1e-6, 1e-6
    s00, s10 = atol + rtol * 3.0, atol + rtol * 1.0
    s01 = atol + rtol * 10.0
    expected = [np.sqrt(((1e-6 / s00) ** 2 + (2e-6 / s10) ** 2) / 2),
                np.sqrt(((3e-6 / s01) ** 2 + 0.0) / 2)]
    np.testing.assert_allclose(integrate.error_norm(err, y0, y1, rtol, atol), expected, rtol=1e-14)


def test_adapt_step_controller():
    # h_new = h · clip(0.9 · norm^(-1/5), 0.2, 5): norm 1 → 0.9 h; norm 0.9^5 → h; tiny → 5 h;
    # huge → 0.2 h; zero (an exact step) → the largest growth.
    h = np.full(5, 0.02)
    norm = np.array([1.0, 0.9**5, 1e-12, 1e9, 0.0])
    np.testing.assert_allclose(integrate.adapt_step(h, norm),
                               0.02 * np.array([0.9, 1.0, 5.0, 0.2, 5.0]), rtol=1e-12)


def test_adaptive_loop_meets_tolerance_and_adapts():
    # Accept-reject loop built from the module's pieces on y' = -y over [0, 5]: the global
    # error stays within a small multiple of the tolerance and the step grows as y decays.
    rtol, atol = 1e-8, 1e-10
    t, y, h = 0.0, np.ones((1, 1)), np.array([1e-3])
    steps, rejected, accepted_h = 0, 0, []
    while t < 5.0 - 1e-12:
        h = np.minimum(h, 5.0 - t)
        y1, err = integrate.rkf45_step(_decay, t, y, h)
        norm = integrate.error_norm(err, y, y1, rtol, atol)
        if norm[0] <= 1.0:
            t, y = t + h[0], y1
            accepted_h.append(h[0])
            steps += 1
        else:
            rejected += 1
        h = integrate.adapt_step(h, norm)
    np.testing.assert_allclose(y[0, 0], np.exp(-5.0), rtol=0, atol=50 * (atol + rtol * 1.0))
    assert accepted_h[-2] > 5 * accepted_h[0]  # it grew from the cautious first step
    assert steps < 400 and rejected < steps
