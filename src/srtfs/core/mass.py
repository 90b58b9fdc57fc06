"""Mass, centre of gravity and pitch inertia of the vehicle (parallel-axis theorem).

Positions are metres from the nose tip, aft positive; inertias are about the transverse
(pitch) axis. Every argument may be a scalar or an array; results broadcast (e.g. (N,)).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from srtfs.core._jit import jit

Part = tuple[np.ndarray | float, np.ndarray | float, np.ndarray | float]


def cylinder_pitch_inertia(
    mass_kg: np.ndarray | float, radius_m: np.ndarray | float, length_m: np.ndarray | float
) -> np.ndarray:
    """Solid cylinder about its centre, transverse axis: m (3 r^2 + L^2) / 12 [kg m^2]."""
    return (
        np.asarray(mass_kg, dtype=float) * (3.0 * np.square(radius_m) + np.square(length_m)) / 12.0
    )


def mass_properties(
    dry_mass_kg: np.ndarray | float,
    dry_cg_m: np.ndarray | float,
    dry_inertia_kgm2: np.ndarray | float,
    parts: Sequence[Part],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Total mass, CG and pitch inertia about the total CG of the dry vehicle plus ``parts``.

    ``parts``: (mass_kg, cg_m, own_inertia_kgm2) each, the inertia about the part's own CG.
    I = sum_i [I_i + m_i (x_i - x_cg)^2].
    """
    items = [(dry_mass_kg, dry_cg_m, dry_inertia_kgm2), *parts]
    masses = [np.asarray(m, dtype=float) for m, _, _ in items]
    cgs = [np.asarray(x, dtype=float) for _, x, _ in items]
    total = sum(masses[1:], masses[0])
    cg = sum((m * x for m, x in zip(masses, cgs, strict=True)), 0.0) / total
    inertia = 0.0
    for m, x, (_, _, own) in zip(masses, cgs, items, strict=True):
        inertia = inertia + np.asarray(own, dtype=float) + m * np.square(x - cg)
    return np.asarray(total), np.asarray(cg), np.asarray(inertia)


def solid_grain(
    propellant_mass_kg: np.ndarray | float,
    cg_m: np.ndarray | float,
    radius_m: np.ndarray | float,
    length_m: np.ndarray | float,
    burned_fraction: np.ndarray | float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mass, cg, own inertia) of the remaining grain: mass m_p (1 - f) at a fixed CG, inertia of
    a solid cylinder of that mass and of the full grain's size (the grain burns from the bore
    outward in reality; the difference is small beside the vehicle's inertia)."""
    mass = np.asarray(propellant_mass_kg, dtype=float) * (1.0 - np.asarray(burned_fraction))
    mass, cg = (a.copy() for a in np.broadcast_arrays(mass, np.asarray(cg_m, dtype=float)))
    return mass, cg, cylinder_pitch_inertia(mass, radius_m, length_m)


# -- the scalar model the kernel evaluates: moments about the nose tip ---------------------------------
@jit(inline="always")
def add_part(mass_kg, moment_kgm, second_kgm2, part_kg, part_cg_m, part_own_kgm2):
    """(m, m x, I_tip) of a body plus a part: sums of mass, first and second moments about the
    nose tip (the part's own inertia about its CG added to its point-mass term)."""
    return (mass_kg + part_kg, moment_kgm + part_kg * part_cg_m,
            second_kgm2 + part_own_kgm2 + part_kg * part_cg_m * part_cg_m)


@jit(inline="always")
def about_cg(mass_kg, moment_kgm, second_kgm2):
    """(x_cg, pitch inertia about the CG) from the moments: the parallel-axis theorem."""
    x_cg = moment_kgm / mass_kg
    return x_cg, second_kgm2 - mass_kg * x_cg * x_cg
