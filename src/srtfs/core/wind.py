"""Mean wind profiles (constant, power law, log law, table) and Kasdin pink-noise gusts.

Directions are meteorological: where the wind blows FROM, clockwise from north, in degrees.
Gusts follow Niskanen (2009, OpenRocket): a 1/f^(5/3) series from Kasdin's (1995) IIR filter,
sampled at 20 Hz per flight; the kernel forms wind = U (1 + I x) with x of unit variance.
The scalar ``@jit`` functions are what the kernel evaluates; the array functions run them over
arrays for the API and the tests.
"""

from __future__ import annotations

import math

import numpy as np

from srtfs.core import rng
from srtfs.core._jit import arg, jit
from srtfs.core.constants import VON_KARMAN
from srtfs.core.powers import power
from srtfs.core.tables import interp, interp_array

# Stationary standard deviation of the raw 2-pole, alpha = 5/3 Kasdin output for w ~ N(0, 1):
# the AR(2) variance (1 - p2) / ((1 + p2) ((1 - p2)^2 - p1^2)) with p1 = 5/6, p2 = 5/72
# (Box & Jenkins, Time Series Analysis, eq. 3.2.24), as quoted in PHYSICS.md section 4.
PINK_STD = 2.2526
PINK_ALPHA = 5.0 / 3.0  # von Karman / Kaimal inertial range, S(f) ~ f^(-5/3)
PINK_POLES = 2  # OpenRocket's choice (Niskanen 2009)
GUST_SAMPLE_RATE_HZ = 20.0  # OpenRocket's gust sampling rate (Niskanen 2009)
GUST_DROP = 10  # the filter's first outputs are discarded (PHYSICS.md §4)
GUST_RING = 32  # samples a flight keeps (1.6 s at 20 Hz: far more than one step spans)
RING_MASK = GUST_RING - 1  # k % GUST_RING for k ≥ 0 (GUST_RING a power of two)
assert GUST_RING & RING_MASK == 0

PROFILE_CODES = {"constant": 0, "power_law": 1, "log_law": 2, "table": 3}
CONSTANT, POWER_LAW, LOG_LAW, TABLE = 0, 1, 2, 3


def kasdin_coefficients(alpha=PINK_ALPHA, poles=PINK_POLES) -> np.ndarray:
    """Kasdin (1995) AR coefficients a_0..a_poles: a_0 = 1, a_k = (k - 1 - alpha/2) a_(k-1) / k."""
    a = np.ones(poles + 1)
    for k in range(1, poles + 1):
        a[k] = (k - 1 - alpha / 2.0) * a[k - 1] / k
    return a


_A1, _A2 = (float(c) for c in kasdin_coefficients()[1:])
_NO_MEMO = np.empty(0)  # the array APIs: every power from math.pow


# -- the scalar model -----------------------------------------------------------------------------
@jit(inline="always")
def wind_from(speed_mps, direction_from_deg):
    """(east, north) of a wind blowing FROM direction_from_deg (270 deg -> east = +speed)."""
    rad = np.radians(direction_from_deg)
    return -speed_mps * np.sin(rad), -speed_mps * np.cos(rad)


@jit(inline="always")
def power_law_factor(height_agl_m, reference_height_m, exponent, memo):
    """(z / z_ref)^exponent; 0 at or below the ground (``memo``: ``powers.power``'s, or empty)."""
    if height_agl_m > 0.0:
        return power(height_agl_m / reference_height_m, exponent, memo)
    return 0.0


@jit(inline="always")
def log_law_factor(height_agl_m, reference_height_m, roughness_length_m):
    """ln(z / z0) / ln(z_ref / z0) (the log law through U_ref at z_ref); 0 at or below z0."""
    if height_agl_m > roughness_length_m:
        return math.log(height_agl_m / roughness_length_m) / math.log(reference_height_m / roughness_length_m)
    return 0.0


@jit(inline="always")
def profile_factor(profile, height_agl_m, reference_height_m, exponent, roughness_length_m, memo):
    """U(z) / U_ref of an analytic profile (constant, power law, log law)."""
    if profile == POWER_LAW:
        return power_law_factor(height_agl_m, reference_height_m, exponent, memo)
    if profile == LOG_LAW:
        return log_law_factor(height_agl_m, reference_height_m, roughness_length_m)
    return 1.0


@jit(step=True)
def table_wind(height_m, table):
    """(east, north, turbulence intensity) of a wind table (4, P): height, east, north,
    intensity rows; linear per component, constant beyond the ends (NaN intensity: none given)."""
    h = table[0]
    return interp(height_m, h, table[1]), interp(height_m, h, table[2]), interp(height_m, h, table[3])


@jit(inline="always")
def pink_step(white, previous1, previous2):
    """One output of Kasdin's 2-pole filter: x_n = w_n - a_1 x_(n-1) - a_2 x_(n-2)."""
    return white - _A1 * previous1 - _A2 * previous2


@jit(step=True)
def gust_start(ring, state, key):
    """A flight's gust series from its key: the filter run over the first GUST_DROP raw samples
    (discarded); ``state`` = [x_(n-1), x_(n-2), samples drawn]."""
    word = rng.stream_word_gust()
    x1 = x2 = 0.0
    for k in range(GUST_DROP):
        x = pink_step(rng.normal(key, word, np.uint64(k)), x1, x2)
        x1, x2 = x, x1
    state[0], state[1], state[2] = x1, x2, 0.0
    ring[:] = np.nan


@jit(step=True)
def _gust_draw(ring, state, key, upto):
    """Draw the series up to sample index ``upto`` (unit variance, into the ring)."""
    word = rng.stream_word_gust()
    drawn = int(state[2])
    x1, x2 = state[0], state[1]
    while drawn <= upto:
        x = pink_step(rng.normal(key, word, np.uint64(drawn + GUST_DROP)), x1, x2)
        x1, x2 = x, x1
        ring[drawn % GUST_RING] = x / PINK_STD
        drawn += 1
    state[0], state[1], state[2] = x1, x2, float(drawn)


@jit(step=True, inline="always")
def gust_at(t_s, ring, state, key):
    """The flight's unit-variance gust at time t: linear between its 20 Hz samples (sample k at
    k / 20 s). Times only move forward by less than the ring between calls."""
    pos = t_s * GUST_SAMPLE_RATE_HZ
    if pos < 0.0:
        pos = 0.0
    k = int(pos)
    if k + 1 >= state[2]:
        _gust_draw(ring, state, key, k + 1)
    frac = pos - k
    return ring[k & RING_MASK] * (1.0 - frac) + ring[(k + 1) & RING_MASK] * frac  # (k ≥ 0)


@jit
def _pink_rows(w, x1, x2, out):
    for i in range(w.shape[0]):
        a, b = x1[i], x2[i]
        for n in range(w.shape[1]):
            x = pink_step(w[i, n], a, b)
            out[i, n] = x
            a, b = x, a
        x1[i], x2[i] = a, b


# -- the same model over arrays ---------------------------------------------------------------------
def wind_components(speed_mps, direction_from_deg):
    """(east, north) of a wind blowing FROM direction_from_deg (270 deg -> east = +speed)."""
    s, d = (np.array(a) for a in np.broadcast_arrays(np.asarray(speed_mps, float),
                                                     np.asarray(direction_from_deg, float)))
    return wind_from(arg(s), arg(d))


def _factor_array(fn, z, a, b):
    z, a, b = np.broadcast_arrays(*(np.asarray(v, float) for v in (z, a, b)))
    out = np.array([fn(zi, ai, bi) for zi, ai, bi in zip(z.ravel(), a.ravel(), b.ravel(), strict=True)])
    return out.reshape(z.shape)


def power_law_speed(height_agl_m, speed_ref_mps, reference_height_m, exponent):
    """U_ref (z / z_ref)^exponent; 0 at or below the ground."""
    return np.asarray(speed_ref_mps, float) * _factor_array(
        lambda z, ref, e: power_law_factor(z, ref, e, _NO_MEMO), height_agl_m, reference_height_m, exponent)


def log_law_speed(height_agl_m, speed_ref_mps, reference_height_m, roughness_length_m):
    """(u*/kappa) ln(z / z0), u* = kappa U_ref / ln(z_ref / z0); 0 at or below z0."""
    return np.asarray(speed_ref_mps, float) * _factor_array(log_law_factor, height_agl_m,
                                                            reference_height_m, roughness_length_m)


def friction_velocity_mps(speed_ref_mps, reference_height_m, roughness_length_m):
    """u* = kappa U_ref / ln(z_ref / z0) of the log law."""
    return VON_KARMAN * speed_ref_mps / np.log(reference_height_m / roughness_length_m)


def table_wind_enu(height_agl_m, table_height_m, table_speed_mps, table_direction_deg):
    """(east, north) interpolated linearly in height per component; constant beyond the ends."""
    east_t, north_t = wind_components(table_speed_mps, table_direction_deg)
    z = np.asarray(height_agl_m, dtype=float)
    return interp_array(z, table_height_m, east_t), interp_array(z, table_height_m, north_t)


def mean_wind_enu(height_agl_m, profile, speed_ref_mps, direction_deg, reference_height_m=10.0,
                  exponent=1.0 / 7.0, roughness_length_m=0.03, table=None):
    """Mean wind (east, north) in m/s at heights AGL for profile constant|power_law|log_law|table.

    speed_ref_mps and direction_deg may be per flight; "table" uses only ``table`` (3, P):
    height_m, speed_mps, direction_deg rows, heights increasing.
    """
    z = np.asarray(height_agl_m, dtype=float)
    if profile == "table":
        if table is None:
            raise ValueError('profile "table" needs table=(heights, speeds, directions)')
        heights, speeds, directions = np.asarray(table, dtype=float)[:3]
        return table_wind_enu(z, heights, speeds, directions)
    if profile == "constant":
        shape = np.broadcast_shapes(z.shape, np.shape(speed_ref_mps))
        speed = np.broadcast_to(np.asarray(speed_ref_mps, dtype=float), shape)
    elif profile == "power_law":
        speed = power_law_speed(z, speed_ref_mps, reference_height_m, exponent)
    elif profile == "log_law":
        speed = log_law_speed(z, speed_ref_mps, reference_height_m, roughness_length_m)
    else:
        raise ValueError(f"unknown wind profile {profile!r}: expected constant, power_law, log_law or table")
    return wind_components(speed, direction_deg)


def pink_noise(normals, state=None):
    """Raw pink noise x_n = w_n - a_1 x_(n-1) - a_2 x_(n-2) along the last axis (``pink_step``).

    normals (N, n) white N(0, 1) per flight; state (N, poles) the previous outputs, oldest
    first (None: zeros). Returns (x (N, n), state) with the state to continue the series.
    """
    w = np.asarray(normals, dtype=float)
    rows = np.ascontiguousarray(w.reshape(-1, w.shape[-1]))
    prev = np.zeros(rows.shape[:1] + (2,)) if state is None else np.asarray(state, float).reshape(-1, 2)
    x1, x2 = prev[:, 1].copy(), prev[:, 0].copy()
    out = np.empty_like(rows)
    _pink_rows(rows, x1, x2, out)
    return out.reshape(w.shape), np.stack([x2, x1], axis=-1).reshape(w.shape[:-1] + (2,))


def gust_samples(normals, drop=GUST_DROP):
    """Unit-variance pink samples (N, n - drop) from a zero start, the first ``drop`` discarded."""
    x, _ = pink_noise(normals)
    return x[..., drop:] / PINK_STD


def gust_series(key, samples: int) -> np.ndarray:
    """The first ``samples`` gust samples (``gust_at`` at k / 20 s) of the flight with ``key``."""
    ring, state = np.zeros(GUST_RING), np.zeros(3)
    gust_start(ring, state, np.uint64(key))
    return np.array([gust_at(k / GUST_SAMPLE_RATE_HZ, ring, state, np.uint64(key)) for k in range(samples)])
