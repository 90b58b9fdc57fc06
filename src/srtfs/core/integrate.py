"""Runge–Kutta–Fehlberg 4(5): the tableau, the stage and solution sums, dense output, event
location and step-size control of the per-flight kernel.

Tableau: Fehlberg (1969), NASA TR R-315, Table III (as in PHYSICS.md §2). Classic Fehlberg
propagates the 4th-order solution and uses y5 − y4 as the error estimate; ``extrapolate=True``
propagates the 5th-order one. The ``@jit`` functions work on one flight's state (R,) and its
stage derivatives k (6, R); ``rkf45_step`` drives the same tableau from Python (any shape).
"""

from __future__ import annotations

import math

import numpy as np

from srtfs.core._jit import jit

C = np.array([0.0, 1.0 / 4.0, 3.0 / 8.0, 12.0 / 13.0, 1.0, 1.0 / 2.0])
A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 4.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 32.0, 9.0 / 32.0, 0.0, 0.0, 0.0],
    [1932.0 / 2197.0, -7200.0 / 2197.0, 7296.0 / 2197.0, 0.0, 0.0],
    [439.0 / 216.0, -8.0, 3680.0 / 513.0, -845.0 / 4104.0, 0.0],
    [-8.0 / 27.0, 2.0, -3544.0 / 2565.0, 1859.0 / 4104.0, -11.0 / 40.0],
])
B4 = np.array([25.0 / 216.0, 0.0, 1408.0 / 2565.0, 2197.0 / 4104.0, -1.0 / 5.0, 0.0])
B5 = np.array([16.0 / 135.0, 0.0, 6656.0 / 12825.0, 28561.0 / 56430.0, -9.0 / 50.0, 2.0 / 55.0])


def stages_needed(adaptive: bool, extrapolate: bool) -> int:
    """Right-hand-side evaluations per step: the 6th stage only feeds y5 (B4[5] = 0)."""
    return 6 if adaptive or extrapolate else 5


# The tableau's entries as module floats: numba compiles them into the machine code, and the
# sums below are written out stage by stage (no loop over j with a run-time trip count; the
# rows' sums are independent chains the processor overlaps). Each sum adds left to right, as
# Σ_j from j = 0 would; the zero entries (A[i, 1] of i ≥ 3 aside, B4[1], B4[5], B5[1]) drop out.
A10 = float(A[1, 0])
A20, A21 = float(A[2, 0]), float(A[2, 1])
A30, A31, A32 = float(A[3, 0]), float(A[3, 1]), float(A[3, 2])
A40, A41, A42, A43 = (float(v) for v in A[4, :4])
A50, A51, A52, A53, A54 = (float(v) for v in A[5, :5])
B40, B42, B43, B44 = float(B4[0]), float(B4[2]), float(B4[3]), float(B4[4])
B50, B52, B53, B54, B55 = float(B5[0]), float(B5[2]), float(B5[3]), float(B5[4]), float(B5[5])


@jit(inline="always")
def stage_state(y, k, i, h, rows, out):
    """out = y + h Σ_j A[i, j] k[j] over the first ``rows`` rows: the state of stage i (1..5)."""
    if i == 1:
        for r in range(rows):
            out[r] = y[r] + h * (A10 * k[0, r])
    elif i == 2:
        for r in range(rows):
            out[r] = y[r] + h * (A20 * k[0, r] + A21 * k[1, r])
    elif i == 3:
        for r in range(rows):
            out[r] = y[r] + h * (A30 * k[0, r] + A31 * k[1, r] + A32 * k[2, r])
    elif i == 4:
        for r in range(rows):
            out[r] = y[r] + h * (A40 * k[0, r] + A41 * k[1, r] + A42 * k[2, r] + A43 * k[3, r])
    else:
        for r in range(rows):
            out[r] = y[r] + h * (A50 * k[0, r] + A51 * k[1, r] + A52 * k[2, r] + A53 * k[3, r]
                                 + A54 * k[4, r])


@jit(inline="always")
def solution(y, k, h, rows, extrapolate, out, err):
    """The step's solution into ``out`` (4th order, or the 5th with ``extrapolate``) and, when
    ``err`` has rows, the error estimate y5 − y4 (needs the 6th stage)."""
    with_err = err.shape[0] > 0
    for r in range(rows):
        s4 = B40 * k[0, r] + B42 * k[2, r] + B43 * k[3, r] + B44 * k[4, r]
        if with_err or extrapolate:
            s5 = B50 * k[0, r] + B52 * k[2, r] + B53 * k[3, r] + B54 * k[4, r] + B55 * k[5, r]
            if with_err:
                err[r] = h * s5 - h * s4
            out[r] = y[r] + h * (s5 if extrapolate else s4)
        else:
            out[r] = y[r] + h * s4


@jit(inline="always")
def hermite(y0, f0, y1, f1, h, s):
    """Cubic Hermite interpolant on a step at fraction s ∈ [0, 1] (scalars or arrays)."""
    s2 = s * s
    s3 = s2 * s
    return ((2.0 * s3 - 3.0 * s2 + 1.0) * y0 + (s3 - 2.0 * s2 + s) * h * f0
            + (-2.0 * s3 + 3.0 * s2) * y1 + (s3 - s2) * h * f1)


@jit(step=True)
def hermite_root(g0, d0, g1, d1, h):
    """Fraction s ∈ [0, 1] where the cubic Hermite of g (values g0, g1, slopes d0, d1 per unit
    time, step h) changes sign, by bisection (g0 and g1 of opposite signs, or g1 = 0): 50
    halvings leave 1e-15 of the step. Returns the bracket's upper end (at or after the crossing)."""
    lo, hi = 0.0, 1.0
    neg_lo = g0 < 0.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        g = hermite(g0, d0, g1, d1, h, mid)
        if (g < 0.0) == neg_lo and g != 0.0:
            lo = mid
        else:
            hi = mid
    return hi


@jit(inline="always")
def error_norm_1d(err, y0, y1, rows, size, rtol, atol):
    """RMS over ``size`` rows of err / (atol + rtol max(|y0|, |y1|)) (rows past ``rows`` have
    none): accept the step where ≤ 1 [Hairer, Nørsett & Wanner, eq. II.4.11]."""
    total = 0.0
    for r in range(rows):
        scale = atol + rtol * max(abs(y0[r]), abs(y1[r]))
        total += (err[r] / scale) ** 2
    return math.sqrt(total / size)


@jit(inline="always")
def adapt_factor(norm):
    """Step growth from the error norm: 0.9 norm^(-1/5), clipped to [0.2, 5]."""
    factor = 0.9 * (norm if norm > 0.0 else 1e-10) ** (-1.0 / 5.0)
    return min(max(factor, 0.2), 5.0)


# -- the same over arrays, for tests and callers outside the kernel ----------------------------------
def rkf45_step(f, t, y, h, k1=None, extrapolate: bool = False):
    """One RKF45 step of size h (scalar or per column) from (t, y): returns (y_next, error).

    ``f(t, y) -> dydt`` with the shapes of y; ``k1 = f(t, y)`` may be passed in when known.
    """
    ks = [f(t, y) if k1 is None else k1]
    for i in range(1, 6):
        incr = sum(A[i, j] * ks[j] for j in range(i))
        ks.append(f(t + C[i] * h, y + h * incr))
    y4 = y + h * sum(B4[j] * ks[j] for j in range(6) if B4[j] != 0.0)
    y5 = y + h * sum(B5[j] * ks[j] for j in range(6) if B5[j] != 0.0)
    return (y5 if extrapolate else y4), y5 - y4


def error_norm(err, y0, y1, rtol: float, atol: float, rows: int | None = None):
    """``error_norm_1d`` per column (flight) of (k, N) arrays."""
    err, y0, y1 = (np.asarray(a, float).reshape(np.shape(err)[0], -1) for a in (err, y0, y1))
    size = err.shape[0] if rows is None else rows
    return np.array([error_norm_1d(np.ascontiguousarray(err[:, j]), np.ascontiguousarray(y0[:, j]),
                                   np.ascontiguousarray(y1[:, j]), err.shape[0], size, rtol, atol)
                     for j in range(err.shape[1])])


def adapt_step(h, norm):
    """The next step sizes: h · ``adapt_factor(norm)`` per flight."""
    norm = np.asarray(norm, float)
    return np.asarray(h, float) * np.array([adapt_factor(v) for v in norm.ravel()]).reshape(norm.shape)
