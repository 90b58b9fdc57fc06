"""Piecewise-linear tables: the one interpolation every model uses (``np.interp`` semantics).

``interp(x, xs, ys)`` is linear between knots, holds the end values outside (or ``left`` /
``right`` when given), and at a repeated knot (a step in the table) takes the later value,
exactly as ``numpy.interp``. ``bracket`` is the shared search: the last knot at or below x.
``axis_weight`` and ``table_at`` are the bilinear lookup of a two-axis table (the aero tables),
in the kernel and in the array API alike.
"""

from __future__ import annotations

import math

import numpy as np

from srtfs.core._jit import jit


@jit(step=True)
def bracket(x, xs):
    """The last index j with xs[j] <= x (0 when x < xs[0]); binary search."""
    lo, hi = 0, xs.shape[0] - 1
    if not x >= xs[0]:
        return 0
    if x >= xs[hi]:
        return hi
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if xs[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo


@jit(step=True)
def linear_and_integral(x, xs, ys, cumulative, scale):
    """(ys at x, its integral from xs[0] to x) of a piecewise-linear ys(xs) whose integral at
    the knots is ``cumulative`` / ``scale`` (the trapezoid sums): within a segment the
    integral is quadratic, cumulative[j] + scale (ys[j] u + slope u^2 / 2), u = x - xs[j],
    exact where a linear blend of the knots' integrals is not. Before the first knot (0,
    cumulative[0]), after the last (0, cumulative[-1])."""
    n = xs.shape[0]
    if x < xs[0]:
        return 0.0, cumulative[0]
    if x > xs[n - 1]:
        return 0.0, cumulative[n - 1]
    j = bracket(x, xs)
    if j >= n - 1:
        return ys[n - 1], cumulative[n - 1]
    width = xs[j + 1] - xs[j]
    slope = (ys[j + 1] - ys[j]) / width if width > 0.0 else 0.0
    u = x - xs[j]
    return ys[j] + slope * u, cumulative[j] + scale * (ys[j] * u + 0.5 * slope * u * u)


@jit(inline="always")
def bracket_near(x, xs, j):
    """``bracket`` started from a previous answer j: a few steps when x moves slowly (Mach along
    a flight), the same result as the binary search."""
    n = xs.shape[0]
    if not x >= xs[0]:
        return 0
    if x >= xs[n - 1]:
        return n - 1
    j = min(max(j, 0), n - 2)
    while x >= xs[j + 1]:
        j += 1
    while xs[j] > x:
        j -= 1
    return j


@jit(step=True)
def interp(x, xs, ys):
    """Linear interpolation of ys(xs) at x; the end values beyond the ends."""
    n = xs.shape[0]
    if n == 1 or not x > xs[0]:
        return ys[0]
    if x >= xs[n - 1]:
        return ys[n - 1]
    j = bracket(x, xs)
    return ys[j] + (ys[j + 1] - ys[j]) * (x - xs[j]) / (xs[j + 1] - xs[j])


@jit(step=True)
def interp_outside(x, xs, ys, left, right):
    """``interp`` with ``left`` before the first knot and ``right`` after the last."""
    if x < xs[0]:
        return left
    if x > xs[xs.shape[0] - 1]:
        return right
    return interp(x, xs, ys)


def per_spacing(axis) -> np.ndarray:
    """1 / (x[i+1] - x[i]) of an increasing axis (..., n), the last entry 0: a table weight
    without a division. 0 also where an axis repeats a knot (a padded axis), so a value
    clamped there takes the knot's own entry."""
    axis = np.asarray(axis, dtype=float)
    out = np.zeros(axis.shape)
    step = np.diff(axis, axis=-1)
    np.divide(1.0, step, out=out[..., :-1], where=step > 0.0)
    return out


@jit(step=True)
def axis_weight(x, xs, per_step, hint):
    """(index, weight) of x on an increasing axis, clamped at its ends (one table bracket,
    searched from the index ``hint`` found last time); ``per_step`` the axis's ``per_spacing``."""
    n = xs.shape[0]
    if n == 1:
        return 0, 0.0
    xc = min(max(x, xs[0]), xs[n - 1])
    i = min(bracket_near(xc, xs, hint), n - 2)
    return i, (xc - xs[i]) * per_step[i]


@jit(step=True)
def table_at(table, i, wx, j, wy):
    """Bilinear interpolation of table (X, Y) in cell (i, j) at weights (wx, wy) (``axis_weight``);
    X = 1 or Y = 1 reduce to one axis."""
    nx, ny = table.shape
    i1 = i + 1 if nx > 1 else i
    j1 = j + 1 if ny > 1 else j
    low = (1.0 - wx) * table[i, j] + wx * table[i1, j]
    high = (1.0 - wx) * table[i, j1] + wx * table[i1, j1]
    return (1.0 - wy) * low + wy * high


@jit
def _interp_many(x, xs, ys, left, right, out):
    for k in range(x.shape[0]):
        if math.isnan(left):
            out[k] = interp(x[k], xs, ys)
        else:
            out[k] = interp_outside(x[k], xs, ys, left, right)


def interp_array(x, xs, ys, left=None, right=None):
    """``interp`` (or ``interp_outside`` when ``left``/``right`` are given) over an array of x."""
    x = np.asarray(x, dtype=float)
    xs = np.ascontiguousarray(xs, dtype=float)
    ys = np.ascontiguousarray(ys, dtype=float)
    flat = np.ascontiguousarray(x).reshape(-1)
    out = np.empty(flat.size)
    lo = np.nan if left is None else float(left)
    hi = ys[-1] if right is None else float(right)
    if left is None and right is not None:
        lo = ys[0]
    _interp_many(flat, xs, ys, lo, hi, out)
    return out.reshape(x.shape) if x.ndim else float(out[0])
