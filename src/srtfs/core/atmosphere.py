"""US Standard Atmosphere 1976 (0-86 km), ISA + dT site adaptation, humidity, viscosity.

The scalar ``@jit`` functions (``layer_tp``, ``air_state``, ``saturation_pressure_pa``) are the
model the flight kernel evaluates; the array functions below (``standard_atmosphere``,
``layered_atmosphere``, ``site_layers``) run those same scalar functions over arrays, for the
API, the config-time set-up and the tests. Altitudes are geometric metres above mean sea level
unless a name says geopotential (``h_m``). See docs/physics-atmosphere-wind.md.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from srtfs.core._jit import jit
from srtfs.core.constants import (
    BUCK_A,
    BUCK_B_C,
    BUCK_C_C,
    BUCK_E0_PA,
    EPSILON_VAPOUR,
    G0_MPS2,
    GAMMA_AIR,
    P0_PA,
    R0_M,
    R_AIR,
    R_DRY,
    R_VAPOUR,
    SUTHERLAND_MU_REF_PA_S,
    SUTHERLAND_S_K,
    SUTHERLAND_T_REF_K,
    T0_K,
    T_ZERO_CELSIUS_K,
    US76_BASE_H_M,
    US76_BOTTOM_M,
    US76_LAPSE_K_PER_M,
    US76_TOP_M,
)
from srtfs.core.powers import MEMO, power

G_OVER_R = G0_MPS2 / R_AIR  # K/m, g0 M0 / R* = 0.034163195
GAMMA_R = GAMMA_AIR * R_AIR
MOIST_K = 1.0 / R_AIR - 1.0 / R_VAPOUR


# -- the scalar model (what the kernel calls) ---------------------------------------------------
@jit(inline="always")
def geopotential(z_m):
    """Geopotential height H = r0 z / (r0 + z) of a geometric altitude z [US76 eq. 18]."""
    return R0_M * z_m / (R0_M + z_m)


@jit(step=True, inline="always")
def layer_index(h_m, base_h, start):
    """The layer holding geopotential height h: the last base at or below it (0 below the first),
    searched from layer ``start`` (the flight's last: a sounding's many levels cost a step or
    two). Bases past the profile may be padded with +inf."""
    i = min(max(start, 0), base_h.shape[0] - 1)
    while i + 1 < base_h.shape[0] and base_h[i + 1] <= h_m:
        i += 1
    while i > 0 and base_h[i] > h_m:
        i -= 1
    return i


@jit(inline="always")
def pressure_in_layer(p_base, t_base, lapse, dh):
    """Hydrostatic pressure dh above a layer base [US76 eqs. 33a, 33b]:
    p_b (T_b / T)^(g0 / (R L)) in a gradient layer, p_b exp(-g0 dh / (R T_b)) in an isothermal one."""
    if lapse != 0.0:
        return p_base * math.pow((t_base + lapse * dh) / t_base, -G_OVER_R / lapse)
    return p_base * math.exp(-G_OVER_R * dh / t_base)


PRESSURE_MEMO = 3 + MEMO  # the layer, 1 / T_b, the exponent, then ``powers.power``'s memo


@jit(step=True, inline="always")
def layer_tp(h_m, base_h, lapse, base_t, base_p, memo):
    """(T, p) at geopotential height h_m in a layered atmosphere (per-layer arrays). ``memo``
    (``PRESSURE_MEMO`` floats, or empty) remembers the flight's layer, its 1 / T_b and exponent
    and the last pressure ratio, so a gradient layer's p_b (T / T_b)^(-g0 / (R L)) costs no
    division."""
    i = layer_index(h_m, base_h, int(memo[0]) if memo.shape[0] == PRESSURE_MEMO and memo[0] >= 0.0 else 0)
    dh = h_m - base_h[i]
    t = base_t[i] + lapse[i] * dh
    if lapse[i] == 0.0 or memo.shape[0] != PRESSURE_MEMO:
        return t, pressure_in_layer(base_p[i], base_t[i], lapse[i], dh)
    if memo[0] != i:  # a new layer: its constants, and nothing remembered of its powers
        memo[0], memo[1], memo[2] = i, 1.0 / base_t[i], -G_OVER_R / lapse[i]
        memo[3:] = math.nan
    return t, base_p[i] * power(t * memo[1], memo[2], memo[3:])


@jit(inline="always")
def saturation_pressure_pa(t_k):
    """Saturation vapour pressure over water, Buck (1996), in Pa."""
    t_c = t_k - T_ZERO_CELSIUS_K
    return BUCK_E0_PA * math.exp((BUCK_A - t_c / BUCK_B_C) * t_c / (BUCK_C_C + t_c))


STATE_MEMO = PRESSURE_MEMO + 2  # ``layer_tp``'s, then a temperature T_s and its saturation pressure
SATURATION_MARGIN_K = 2.0  # T_s is taken this far below the temperature it is computed at


@jit(step=True, inline="always")
def air_state(z_msl_m, layers, mixing_ratio, temperature_offset_k, memo):
    """(T, p, rho, a) at a geometric altitude: the layers' T and p (``layers`` (4, L): base
    heights, lapse rates, base temperatures and pressures); ``temperature_offset_k`` added to T
    after the pressure (it moves rho and a only); a vapour mixing ratio makes the density moist,
    its vapour pressure w p / (0.622 + w) capped at saturation [CIPM].

    ``memo`` (``STATE_MEMO`` floats, or empty: ``math.pow`` and the saturation pressure every
    time) holds ``layer_tp``'s and a saturation pressure e_s(T_s) at a T_s below T: e_s rises
    with T, so a vapour pressure at or under e_s(T_s) is under e_s(T) wherever T ≥ T_s and the
    cap need not be evaluated (the result is the same to the last bit)."""
    remember = memo.shape[0] == STATE_MEMO
    t, p = layer_tp(geopotential(z_msl_m), layers[0], layers[1], layers[2], layers[3],
                    memo[0:PRESSURE_MEMO] if remember else memo)
    t = t + temperature_offset_k
    inv_t = 1.0 / t
    rho = p * inv_t * (1.0 / R_AIR)
    if mixing_ratio != 0.0:
        e = p * (mixing_ratio / (EPSILON_VAPOUR + mixing_ratio))  # (the fraction: no division after p)
        if not (remember and t >= memo[PRESSURE_MEMO] and e <= memo[PRESSURE_MEMO + 1]):
            e = min(e, saturation_pressure_pa(t))
            if remember:  # (NaN at first: the comparisons above fail, the cap is evaluated)
                t_s = t - SATURATION_MARGIN_K
                memo[PRESSURE_MEMO], memo[PRESSURE_MEMO + 1] = t_s, saturation_pressure_pa(t_s)
        rho = rho - e * MOIST_K * inv_t
    return t, p, rho, math.sqrt(GAMMA_R * t)


@jit
def base_pressures(base_h, lapse, base_t, p_first):
    """Pressure at every base by hydrostatic integration from p_first at the first base."""
    out = np.empty(base_h.shape[0])
    out[0] = p_first
    for k in range(base_h.shape[0] - 1):
        out[k + 1] = pressure_in_layer(out[k], base_t[k], lapse[k], base_h[k + 1] - base_h[k])
    return out


# -- the same model over arrays -----------------------------------------------------------------
class Layers(NamedTuple):
    """Atmosphere layers in geopotential height; bases (L,) shared or (L, N) per flight."""

    base_h_m: np.ndarray  # (L,) geopotential height of each layer base, increasing
    lapse_k_per_m: np.ndarray  # (L,) temperature gradient dT/dH in each layer
    base_t_k: np.ndarray  # (L,) or (L, N) temperature at each base
    base_p_pa: np.ndarray  # (L,) or (L, N) pressure at each base

    def take(self, idx) -> Layers:
        """The layers of a subset of flights (per-flight bases indexed on the last axis)."""
        if np.ndim(self.base_t_k) < 2 and np.ndim(self.base_p_pa) < 2:
            return self
        t = self.base_t_k[:, idx] if np.ndim(self.base_t_k) == 2 else self.base_t_k
        p = self.base_p_pa[:, idx] if np.ndim(self.base_p_pa) == 2 else self.base_p_pa
        return Layers(self.base_h_m, self.lapse_k_per_m, t, p)

    def columns(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(base_t, base_p) as (N, L) arrays, one row per flight."""
        size = self.base_h_m.shape[0]
        t = np.broadcast_to(np.asarray(self.base_t_k, float).reshape(size, -1), (size, n)).T
        p = np.broadcast_to(np.asarray(self.base_p_pa, float).reshape(size, -1), (size, n)).T
        return np.array(t, order="C"), np.array(p, order="C")  # copies, writable (see _flights)


@jit
def _state_many(z, col, base_h, lapse, base_t, base_p, mixing, offset, out):
    table = np.empty((4, base_h.shape[0]))  # air_state's (4, L) layers; rows 2, 3 per column
    table[0], table[1] = base_h, lapse
    no_memo = np.empty(0)
    for i in range(z.shape[0]):
        c = col[i]
        table[2], table[3] = base_t[c], base_p[c]
        t, p, rho, a = air_state(z[i], table, mixing[i], offset[i], no_memo)
        out[0, i], out[1, i], out[2, i], out[3, i] = t, p, rho, a


@jit
def _tp_many(h, col, base_h, lapse, base_t, base_p, out):
    for i in range(h.shape[0]):
        c = col[i]
        out[0, i], out[1, i] = layer_tp(h[i], base_h, lapse, base_t[c], base_p[c], np.empty(0))


def _flights(layers: Layers, *values):
    """Broadcast values against the layers' flights: (shape, flat values..., column per point,
    (N, L) bases)."""
    per_flight = [np.shape(b)[1] for b in (layers.base_t_k, layers.base_p_pa) if np.ndim(b) == 2]
    n = per_flight[0] if per_flight else 1
    arrays = [np.asarray(v, dtype=float) for v in values]
    shape = np.broadcast_shapes(*(a.shape for a in arrays), (n,) if per_flight else ())
    # np.array copies: a broadcast view of one element passes as contiguous but is read-only,
    # which numba types (and compiles) apart from a writable array
    flat = [np.array(np.broadcast_to(a, shape), order="C").reshape(-1) for a in arrays]
    cols = np.broadcast_to(np.arange(n), shape) if per_flight else np.zeros(shape, np.int64)
    base_t, base_p = layers.columns(n)
    return shape, flat, np.array(cols, np.int64, order="C").reshape(-1), base_t, base_p


def _evaluate(h_m, layers: Layers) -> tuple[np.ndarray, np.ndarray]:
    """(T, p) at geopotential heights h_m (``layer_tp`` at every point)."""
    shape, (h,), cols, base_t, base_p = _flights(layers, h_m)
    out = np.empty((2, h.size))
    _tp_many(h, cols, np.asarray(layers.base_h_m, float), np.asarray(layers.lapse_k_per_m, float),
             base_t, base_p, out)
    return out[0].reshape(shape), out[1].reshape(shape)


def geopotential_height_m(z_m):
    """Geopotential height H = r0 z / (r0 + z) of a geometric altitude z [US76 eq. 18]."""
    return geopotential(np.asarray(z_m, dtype=float))


def geometric_height_m(h_m):
    """Geometric altitude z = r0 H / (r0 - H) of a geopotential height H (inverse of the above)."""
    h_m = np.asarray(h_m, dtype=float)
    return R0_M * h_m / (R0_M - h_m)


def _base_temperatures(base_h, lapse, t_first) -> np.ndarray:
    """Temperature at every base, continuous across layers, from t_first at the first base."""
    return t_first + np.concatenate([[0.0], np.cumsum(lapse[:-1] * np.diff(base_h))])


def _base_pressures(base_h, lapse, base_t, p_first) -> np.ndarray:
    """``base_pressures`` for shared (L,) or per-flight (L, N) base temperatures."""
    base_t = np.asarray(base_t, float)
    if base_t.ndim == 1:
        return base_pressures(base_h, lapse, base_t, float(p_first))
    p_first = np.broadcast_to(np.asarray(p_first, float), base_t.shape[1:])
    return np.stack([base_pressures(base_h, lapse, np.ascontiguousarray(base_t[:, j]), float(p_first[j]))
                     for j in range(base_t.shape[1])], axis=1)


_STD_T_K = _base_temperatures(US76_BASE_H_M, US76_LAPSE_K_PER_M, T0_K)
STANDARD_LAYERS = Layers(
    US76_BASE_H_M, US76_LAPSE_K_PER_M, _STD_T_K,
    _base_pressures(US76_BASE_H_M, US76_LAPSE_K_PER_M, _STD_T_K, P0_PA),
)


def standard_atmosphere(altitude_m):
    """US 1976 (T_K, p_Pa, rho_kgm3, a_mps) at geometric altitude above MSL, -5 to 86 km."""
    z = np.asarray(altitude_m, dtype=float)
    if np.any(z > US76_TOP_M):
        raise ValueError(
            f"altitude {np.max(z):.6g} m is above 86 km, the top of the US Standard Atmosphere "
            "1976 model (geometric altitude above mean sea level)"
        )
    if np.any(z < US76_BOTTOM_M):
        raise ValueError(
            f"altitude {np.min(z):.6g} m is below -5 km, the bottom of the US Standard "
            "Atmosphere 1976 tables (geometric altitude above mean sea level)"
        )
    return layered_atmosphere(z, STANDARD_LAYERS)


def site_layers(elevation_m, temperature_k=None, pressure_pa=None) -> Layers:
    """ISA + dT layers through a site's measured temperature and pressure (None = standard).

    Lapse rates are kept; every base temperature is offset by dT = T_site - T_std(elevation);
    base pressures follow by hydrostatic integration up and down from the site pressure (None:
    the standard pressure at the elevation). Any (N,) argument gives (L, N) per-flight bases.
    """
    h_site = geopotential_height_m(elevation_m)
    t_std, p_std = _evaluate(h_site, STANDARD_LAYERS)
    t_site = t_std if temperature_k is None else np.asarray(temperature_k, dtype=float)
    p_site = p_std if pressure_pa is None else np.asarray(pressure_pa, dtype=float)
    if np.any(t_site <= 0.0) or np.any(p_site <= 0.0):
        raise ValueError("site temperature (K) and pressure (Pa) must be positive")
    h_site, t_site, t_std, p_site = np.broadcast_arrays(h_site, t_site, t_std, p_site)
    base_h, lapse = US76_BASE_H_M, US76_LAPSE_K_PER_M
    delta_t = t_site - t_std
    base_t = _STD_T_K[:, None] + delta_t if delta_t.ndim else _STD_T_K + delta_t
    unit_p = _base_pressures(base_h, lapse, base_t, 1.0)
    _, p_unit_site = _evaluate(h_site, Layers(base_h, lapse, base_t, unit_p))
    return Layers(base_h, lapse, base_t, unit_p * (p_site / p_unit_site))


def saturation_vapour_pressure_pa(temperature_k):
    """``saturation_pressure_pa`` over arrays (Pa)."""
    t = np.asarray(temperature_k, dtype=float)
    out = np.array([saturation_pressure_pa(v) for v in t.reshape(-1)]).reshape(t.shape)
    return out if out.ndim else float(out)


def boiling(temperature_k, pressure_pa, relative_humidity) -> str:
    """Why no air holds this humidity (its vapour pressure RH e_s(T) at or above the air's
    pressure: water boils there, and the mixing ratio turns negative), or "" when it can."""
    e = float(relative_humidity) * float(saturation_vapour_pressure_pa(float(temperature_k)))
    if e < float(pressure_pa):
        return ""
    return (f"at {float(temperature_k):.5g} K and {float(pressure_pa) / 1e3:.4g} kPa a relative humidity "
            f"of {float(relative_humidity):g} is a vapour pressure of {e / 1e3:.4g} kPa, at or above the "
            "air's pressure: water boils there, and no air holds that humidity")


def mixing_ratio_from_rh(temperature_k, pressure_pa, relative_humidity):
    """Water-vapour mixing ratio w = 0.622 e / (p - e), e = RH e_s(T) (kg/kg)."""
    e = np.asarray(relative_humidity, dtype=float) * saturation_vapour_pressure_pa(temperature_k)
    return EPSILON_VAPOUR * e / (pressure_pa - e)


def moist_density_kgm3(pressure_pa, temperature_k, vapour_pressure_pa):
    """Density of moist air rho = (p - e)/(R_d T) + e/(R_v T) (CIPM gas constants)."""
    t = np.asarray(temperature_k, dtype=float)
    return (pressure_pa - vapour_pressure_pa) / (R_DRY * t) + vapour_pressure_pa / (R_VAPOUR * t)


def layered_atmosphere(altitude_msl_m, layers: Layers, mixing_ratio=0.0, temperature_offset_k=0.0):
    """(T_K, p_Pa, rho_kgm3, a_mps) at geometric altitudes with shared or per-flight layers
    (``air_state`` at every point).

    Never raises: above the last base (84852 m', 86 km) the last layer continues isothermally.
    """
    shape, (z, w, dt), cols, base_t, base_p = _flights(layers, altitude_msl_m, mixing_ratio,
                                                       temperature_offset_k)
    out = np.empty((4, z.size))
    _state_many(z, cols, np.asarray(layers.base_h_m, float), np.asarray(layers.lapse_k_per_m, float),
                base_t, base_p, w, dt, out)
    return tuple(out[k].reshape(shape) for k in range(4))


def dynamic_viscosity_pa_s(temperature_k):
    """Dynamic viscosity of air by Sutherland's law, Pa s."""
    t = np.asarray(temperature_k, dtype=float)
    ratio = t / SUTHERLAND_T_REF_K
    return (
        SUTHERLAND_MU_REF_PA_S
        * ratio
        * np.sqrt(ratio)
        * ((SUTHERLAND_T_REF_K + SUTHERLAND_S_K) / (t + SUTHERLAND_S_K))
    )
