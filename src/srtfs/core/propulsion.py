"""Thrust, delivered impulse, propellant consumption and the motor impulse class.

A thrust curve is a pair of 1-D arrays shared by every flight (``time_s`` from 0, ``thrust_n``);
per-flight variation comes from the scale knobs: ``thrust_scale`` multiplies the thrust (and
the impulse), ``burn_time_scale`` s_b stretches the curve at constant impulse,
F(t) = thrust_scale F0(t / s_b) / s_b. The propellant mass falls in proportion to the impulse
the unscaled curve has delivered (``thrust_scale`` models a change of specific impulse, not of
propellant).
"""

from __future__ import annotations

import numpy as np

from srtfs.core._jit import jit
from srtfs.core.tables import interp_array, interp_outside, linear_and_integral

# NAR/Tripoli impulse classes: "A" spans (1.25, 2.5] N s, each next letter doubles.
_CLASS_A_UPPER_NS = 2.5
_LETTERS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
_CLASS_NAMES = ("1/8A", "1/4A", "1/2A", *_LETTERS)
_CLASS_UPPER_NS = _CLASS_A_UPPER_NS * 2.0 ** np.arange(-3, len(_LETTERS))


def cumulative_impulse(time_s: np.ndarray, thrust_n: np.ndarray) -> np.ndarray:
    """Delivered impulse at each sample [N s] (trapezoid rule, starts at 0), shape (P,)."""
    time_s = np.asarray(time_s, dtype=float)
    thrust_n = np.asarray(thrust_n, dtype=float)
    steps = 0.5 * (thrust_n[1:] + thrust_n[:-1]) * np.diff(time_s)
    return np.concatenate(([0.0], np.cumsum(steps)))


def total_impulse_ns(time_s: np.ndarray, thrust_n: np.ndarray) -> float:
    """Total impulse of the curve [N s] (trapezoid rule)."""
    return float(cumulative_impulse(time_s, thrust_n)[-1])


def burn_time_s(time_s: np.ndarray, thrust_n: np.ndarray) -> float:
    """Burn time: the last sample time of the curve (the curve ends where the thrust ends)."""
    return float(np.asarray(time_s, dtype=float)[-1])


def impulse_class(total_impulse_ns: float) -> str:
    """Motor class letter: "A" for (1.25, 2.5] N s, each letter doubling ("N": (10240, 20480]).

    Below A: "1/2A", "1/4A", "1/8A" (anything at or below 0.3125 N s); above "Z": "Z+".
    """
    if not total_impulse_ns > 0.0:
        raise ValueError(f"total impulse must be positive, got {total_impulse_ns}")
    index = int(np.searchsorted(_CLASS_UPPER_NS, total_impulse_ns, side="left"))
    return _CLASS_NAMES[index] if index < len(_CLASS_NAMES) else "Z+"


def impulse_class_label(total_impulse_ns: float) -> str:
    """Class with the position inside it, e.g. "N (34 % of the class range)" for 13,766 N s.

    The percentage is (I - lower) / (upper - lower) of the class bounds (for "N":
    (13766 - 10240) / (20480 - 10240) = 34 %); "Z+" has none.
    """
    name = impulse_class(total_impulse_ns)
    if name == "Z+":
        return name
    upper = _CLASS_UPPER_NS[_CLASS_NAMES.index(name)]
    fraction = (total_impulse_ns - 0.5 * upper) / (0.5 * upper)
    return f"{name} ({round(100.0 * max(fraction, 0.0))} % of the class range)"


def thrust_n(
    t_s: np.ndarray,
    time_s: np.ndarray,
    thrust_n: np.ndarray,
    thrust_scale: float | np.ndarray = 1.0,
    burn_time_scale: float | np.ndarray = 1.0,
) -> np.ndarray:
    """F(t) = thrust_scale F0(t / s_b) / s_b, zero before 0 and after the curve's end.

    ``t_s`` (N,) per flight; the scales are scalars or (N,). A larger s_b is a longer, weaker
    burn of the same total impulse.
    """
    tau = np.asarray(t_s, dtype=float) / burn_time_scale
    f0 = interp_array(tau, time_s, thrust_n, left=0.0, right=0.0)
    return thrust_scale * f0 / burn_time_scale


def burned_fraction(
    t_s: np.ndarray,
    time_s: np.ndarray,
    thrust_n: np.ndarray,
    burn_time_scale: float = 1.0,
) -> np.ndarray:
    """Delivered impulse fraction f in [0, 1] at t (0 before ignition, 1 after burnout): the
    kernel's ``solid_motor`` at each t (exact on the linear curve: quadratic within a segment)."""
    time_s, thrust_n = np.asarray(time_s, dtype=float), np.asarray(thrust_n, dtype=float)
    cum = cumulative_impulse(time_s, thrust_n)
    fraction = cum / cum[-1]
    t = np.asarray(t_s, dtype=float)
    left = [solid_motor(tau, burn_time_scale, time_s, thrust_n, fraction, 1.0, cum[-1])[1]
            for tau in (t / burn_time_scale).ravel()]
    return 1.0 - np.asarray(left, dtype=float).reshape(t.shape)


def mass_flow_kgps(
    t_s: np.ndarray,
    time_s: np.ndarray,
    thrust_n: np.ndarray,
    cum_impulse: np.ndarray,
    propellant_mass_kg: float | np.ndarray,
    burn_time_scale: float | np.ndarray = 1.0,
    thrust_scale: float | np.ndarray = 1.0,
) -> np.ndarray:
    """Solid-motor mass flow mdot = m_p F0(t/s_b) / s_b / I_total [kg/s] (for jet damping).

    ``thrust_scale`` does not change it: the same propellant burns in the same time.
    """
    del thrust_scale  # accepted for a uniform call; see the docstring
    tau = np.asarray(t_s, dtype=float) / burn_time_scale
    f0 = interp_array(tau, time_s, thrust_n, left=0.0, right=0.0)
    return propellant_mass_kg * f0 / (burn_time_scale * cum_impulse[-1])


def flow_at(t_s: np.ndarray, flow_time_s: np.ndarray, flow_kgps: np.ndarray) -> np.ndarray:
    """Mass flow of a table (hybrid oxidizer or fuel) at t [kg/s]; zero outside the table."""
    return interp_array(t_s, flow_time_s, flow_kgps, left=0.0, right=0.0)


def consumed_mass_kg(t_s: np.ndarray, flow_time_s: np.ndarray, flow_kgps: np.ndarray) -> np.ndarray:
    """Mass consumed by t [kg]: the integral of the flow table (linear between its samples, so
    quadratic within a segment: the kernel's ``flow_table``), 0 before the table and constant
    after its end."""
    time_s, flow = np.asarray(flow_time_s, dtype=float), np.asarray(flow_kgps, dtype=float)
    cumulative = cumulative_impulse(time_s, flow)  # same trapezoid integral
    t = np.asarray(t_s, dtype=float)
    used = [cumulative[-1] - flow_table(x, 1.0, time_s, flow, cumulative, cumulative[-1])[0] for x in t.ravel()]
    return np.asarray(used, dtype=float).reshape(t.shape)


# -- the scalar model the kernel evaluates ---------------------------------------------------------
@jit(step=True)
def solid_motor(tau_s, burn_time_scale, time_s, thrust_n, impulse_fraction, propellant_kg, total_impulse_ns):
    """(thrust per unit thrust_scale, propellant left, mass flow) of a solid motor at unscaled
    time tau = t / s_b: F0(tau) / s_b; m_p (1 - f(tau)); m_p F0(tau) / (s_b I_total)."""
    if tau_s > time_s[time_s.shape[0] - 1]:  # burnt out: no thrust, nothing left, no flow
        return 0.0, 0.0, 0.0
    if tau_s < time_s[0]:  # not lit yet: the full grain
        return 0.0, propellant_kg, 0.0
    if total_impulse_ns > 0.0:  # the impulse delivered by tau, exact on the linear curve
        f0, burned = linear_and_integral(tau_s, time_s, thrust_n, impulse_fraction, 1.0 / total_impulse_ns)
    else:
        f0, burned = interp_outside(tau_s, time_s, thrust_n, 0.0, 0.0), 1.0
    flow = propellant_kg * f0 / (burn_time_scale * total_impulse_ns) if total_impulse_ns > 0.0 else 0.0
    return f0 / burn_time_scale, propellant_kg * (1.0 - min(burned, 1.0)), flow


@jit(step=True)
def flow_table(tau_s, burn_time_scale, time_s, flow_kgps, cumulative_kg, mass_kg):
    """(mass left, mass flow) of a hybrid's oxidizer or fuel: the table's consumption scaled to
    the loaded mass, its time stretched by s_b (empty table: nothing burns)."""
    if time_s.shape[0] == 0:
        return 0.0, 0.0
    total = cumulative_kg[cumulative_kg.shape[0] - 1]
    per = mass_kg / total if total > 0.0 else 0.0
    rate, used = linear_and_integral(tau_s, time_s, flow_kgps, cumulative_kg, 1.0)  # (exact on the table)
    return max(mass_kg - used * per, 0.0), rate * per / burn_time_scale
