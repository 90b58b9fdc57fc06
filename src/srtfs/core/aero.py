"""Aerodynamic coefficients in flight: table lookup, normal force, pitch and jet damping.

Scalar ``@jit`` functions (they also take arrays): the kernel evaluates them at every
right-hand side. Positions are metres from the nose tip, aft positive; coefficients are on the
body reference area.
"""

from __future__ import annotations

import numpy as np

from srtfs.core._jit import jit
from srtfs.core.tables import axis_weight, per_spacing, table_at


def lookup(
    table: np.ndarray,
    mach_axis: np.ndarray,
    alpha_axis_deg: np.ndarray,
    mach: np.ndarray,
    alpha_deg: np.ndarray,
) -> np.ndarray:
    """Bilinear interpolation of ``table`` (M, A) at (mach, |alpha_deg|), clamped at the axis ends
    (``tables.axis_weight`` and ``table_at``, what the kernel calls, at every point).

    ``mach_axis`` (M,) and ``alpha_axis_deg`` (A,) increase; A = 1 is a pure Mach table
    (``np.interp``). ``mach`` and ``alpha_deg`` are (N,), one value per flight. Returns (N,).
    """
    table = np.ascontiguousarray(table, dtype=float)
    xs = np.ascontiguousarray(mach_axis, dtype=float)
    ys = np.ascontiguousarray(alpha_axis_deg, dtype=float)
    mach, alpha = np.broadcast_arrays(np.asarray(mach, float), np.abs(np.asarray(alpha_deg, float)))
    out = np.empty(mach.shape)
    _lookup_many(table, xs, ys, per_spacing(xs), per_spacing(ys), np.ascontiguousarray(mach).reshape(-1),
                 np.ascontiguousarray(alpha).reshape(-1), out.reshape(-1))
    return out


@jit
def _lookup_many(table, xs, ys, per_x, per_y, mach, alpha, out):
    i = j = 0  # each point's brackets searched from the last point's, as along a flight
    for k in range(mach.shape[0]):
        i, wx = axis_weight(mach[k], xs, per_x, i)
        j, wy = axis_weight(alpha[k], ys, per_y, j)
        out[k] = table_at(table, i, wx, j, wy)


@jit
def normal_force_coefficient(cn_alpha_per_rad: np.ndarray, alpha_rad: np.ndarray) -> np.ndarray:
    """CN = CN_alpha sin(alpha): linear at small alpha, bounded at large; sign follows alpha."""
    return cn_alpha_per_rad * np.sin(alpha_rad)


@jit
def pitch_damping_sum(
    c0: np.ndarray, c1: np.ndarray, c2: np.ndarray, x_cg_m: np.ndarray
) -> np.ndarray:
    """sum_i CN_alpha_i (x_i - x_cg)^2 [m^2] = c2 - 2 x_cg c1 + x_cg^2 c0 (arrays broadcast).

    ``c0, c1, c2`` are sum CN_alpha_i, sum CN_alpha_i x_i, sum CN_alpha_i x_i^2
    (``barrowman.damping_moments`` or ``lumped_damping_moments``).
    """
    return c2 - 2.0 * x_cg_m * c1 + x_cg_m * x_cg_m * c0


@jit
def pitch_damping_moment_nm(
    density: np.ndarray,
    airspeed: np.ndarray,
    ref_area_m2: float | np.ndarray,
    pitch_rate_rad_s: np.ndarray,
    damping_sum_m2: np.ndarray,
) -> np.ndarray:
    """Aerodynamic pitch damping M = -0.5 rho V S q sum_i CN_alpha_i (x_i - x_cg)^2 [N m].

    A component at l = x_i - x_cg sees the extra angle of attack q l / V; its normal force
    0.5 rho V^2 S CN_alpha_i q l / V, times the arm l, opposes the rotation.
    ``density`` kg/m^3, ``airspeed`` m/s, ``pitch_rate_rad_s`` rad/s.
    """
    return -0.5 * density * airspeed * ref_area_m2 * pitch_rate_rad_s * damping_sum_m2


def lumped_damping_moments(
    cn_alpha: np.ndarray, x_cp: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(c0, c1, c2) for a rocket known only by its total CN_alpha and CP (one lumped component).

    Lumping all normal force at the CP underestimates the damping of a rocket with a lifting
    nose and fins (sum CN_i l_i^2 >= CN l_cp^2 when every CN_i > 0): a conservative choice.
    """
    cn_alpha = np.asarray(cn_alpha, dtype=float)
    x_cp = np.asarray(x_cp, dtype=float)
    return cn_alpha, cn_alpha * x_cp, cn_alpha * x_cp * x_cp


@jit
def jet_damping_moment_nm(
    mass_flow_kgps: np.ndarray,
    nozzle_x_m: float | np.ndarray,
    x_cg_m: np.ndarray,
    pitch_rate: np.ndarray,
) -> np.ndarray:
    """Jet damping -mdot (x_nozzle - x_cg)^2 q [N m]; ``pitch_rate`` in rad/s.

    The exhaust leaving the nozzle carries the transverse velocity q (x_nozzle - x_cg) of the
    nozzle exit; the internal-flow (Coriolis) terms of the propellant are neglected.
    """
    arm_m = nozzle_x_m - x_cg_m
    return -mass_flow_kgps * arm_m * arm_m * pitch_rate
