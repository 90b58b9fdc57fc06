"""Normal gravity of the WGS84 ellipsoid: Somigliana at the surface, free-air height correction.

Source: NIMA TR8350.2 (3rd ed., 2000), eq. (4-1) for the surface and eq. (4-3) for the
second-order free-air reduction with ellipsoidal height h (taken as the altitude above MSL):
    g(h) = gamma [1 - 2/a (1 + f + m - 2 f sin^2 phi) h + 3 h^2 / a^2]
The kernel computes ``gravity_coefficients`` once per flight and ``gravity_at`` per evaluation;
``gravity_mps2`` is the two together (scalars or arrays).
"""

from __future__ import annotations

import numpy as np

from srtfs.core._jit import arg, jit
from srtfs.core.constants import (
    WGS84_A_M,
    WGS84_E2,
    WGS84_F,
    WGS84_GAMMA_E_MPS2,
    WGS84_M,
    WGS84_SOMIGLIANA_K,
)


@jit
def gravity_coefficients(latitude_deg):
    """(surface gravity gamma, linear height coefficient 2/a (1 + f + m - 2 f sin^2 phi))."""
    sin2 = np.sin(np.radians(latitude_deg)) ** 2
    gamma = WGS84_GAMMA_E_MPS2 * (1.0 + WGS84_SOMIGLIANA_K * sin2) / np.sqrt(1.0 - WGS84_E2 * sin2)
    return gamma, 2.0 / WGS84_A_M * (1.0 + WGS84_F + WGS84_M - 2.0 * WGS84_F * sin2)


QUADRATIC_PER_M2 = 3.0 / (WGS84_A_M * WGS84_A_M)  # the 3 h^2 / a^2 term's coefficient


@jit(inline="always")
def gravity_at(gamma, linear, altitude_msl_m):
    """g(h) = gamma (1 - linear h + 3 h^2 / a^2), TR8350.2 eq. (4-3)."""
    h = altitude_msl_m
    return gamma * (1.0 - linear * h + h * h * QUADRATIC_PER_M2)


@jit
def _gravity(latitude_deg, altitude_msl_m):
    gamma, linear = gravity_coefficients(latitude_deg)
    return gravity_at(gamma, linear, altitude_msl_m)


def somigliana_mps2(latitude_deg):
    """Normal gravity on the WGS84 ellipsoid at geodetic latitude (m/s^2), TR8350.2 eq. (4-1)."""
    return gravity_coefficients(arg(latitude_deg))[0]


def gravity_mps2(latitude_deg, altitude_msl_m):
    """Gravity magnitude (m/s^2) at geodetic latitude and altitude above MSL (WGS84, 2nd order)."""
    lat, alt = arg(latitude_deg), arg(altitude_msl_m)
    if np.ndim(lat) or np.ndim(alt):
        lat, alt = (np.ascontiguousarray(a) for a in np.broadcast_arrays(lat, alt))
    return _gravity(lat, alt)
