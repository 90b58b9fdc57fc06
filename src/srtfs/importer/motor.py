"""The motor of an imported design: from ``--motors DIR`` by designation, else rebuilt from a
stored simulation's ``Thrust`` and ``Motor mass`` series.

OpenRocket lowers a motor's mass in proportion to the impulse delivered, so the ``Motor mass``
samples during the burn lie on m(t) = m0 - m_p I(t)/I_total: a least-squares line through them
recovers the total and propellant masses more finely than the file's rounding (three decimals).
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from srtfs.core.propulsion import impulse_class, total_impulse_ns
from srtfs.errors import FormatError, InputError
from srtfs.formats import MotorData, read_motor
from srtfs.formats.openrocket import MountedMotor, Simulation


class MotorNotFound(InputError):
    """The design's motor is neither in --motors nor rebuildable from a stored simulation."""


@dataclass
class ImportedMotor:
    designation: str
    manufacturer: str
    time_s: np.ndarray
    thrust_n: np.ndarray  # the whole cluster
    propellant_kg: float  # the whole cluster
    total_kg: float  # the whole cluster at ignition
    diameter_m: float
    length_m: float
    delays: str
    source: str  # where it came from, for the notes
    copy_from: Path | None = None  # a user's motor file to copy as is (single motor)

    @property
    def burn_time_s(self) -> float:
        return float(self.time_s[-1])


def _normal(text: str) -> str:
    return re.sub(r"[^a-z0-9]", "", text.lower())


def _same_maker(a: str, b: str) -> bool:
    a, b = _normal(a), _normal(b)
    return not a or not b or a.startswith(b[:4]) or b.startswith(a[:4])


def _of_designation(motor: MountedMotor, folder: Path) -> list[tuple[MotorData, Path]]:
    """The motors in ``folder``'s .eng and .rse files that read as ``motor``'s designation."""
    found = []
    for path in sorted(p for p in folder.iterdir() if p.suffix.lower() in (".eng", ".rse")):
        try:
            found.append((read_motor(path, name=motor.designation), path))
        except FormatError:
            continue
    return found


def find_in_folder(motor: MountedMotor, folder: Path) -> tuple[MotorData, Path] | None:
    """The motor file in ``folder`` whose motor has ``motor``'s designation (.eng and .rse)."""
    found = [f for f in _of_designation(motor, folder) if _same_maker(f[0].manufacturer, motor.manufacturer)]
    exact = [f for f in found if _normal(f[0].designation) == _normal(motor.designation)]
    return (exact or found or [None])[0]


def not_in_folder(motor: MountedMotor, folder: Path) -> str:
    """Why ``find_in_folder`` found no file: none of the designation, or only other makers'."""
    others = _of_designation(motor, folder)
    if not others:
        return "no .eng or .rse file of that designation"
    makers = ", ".join(f"{path.name} by {data.manufacturer or 'no maker'}" for data, path in others[:3])
    return f"that designation is only in {makers}, not by {motor.manufacturer or 'the design’s maker'}"


def from_file(motor: MountedMotor, data: MotorData, path: Path) -> ImportedMotor:
    n = motor.count
    prop = data.propellant_mass_kg
    total = data.total_mass_kg
    if prop is None or not prop > 0 or total is None or not total > 0:
        raise FormatError(str(path), None, f"motor {data.designation}: the file gives no "
                          "propellant and total mass, which the import needs")
    return ImportedMotor(
        designation=data.designation, manufacturer=data.manufacturer or motor.manufacturer,
        time_s=np.asarray(data.time_s, float), thrust_n=np.asarray(data.thrust_n, float) * n,
        propellant_kg=prop * n, total_kg=total * n,
        diameter_m=_finite(data.diameter_m, motor.diameter_m),
        length_m=_finite(data.length_m, motor.length_m),
        delays=data.delays or "0", source=f"motor file {path.name}",
        copy_from=path if n == 1 else None,
    )


def _finite(value: float, fallback: float) -> float:
    return float(value) if value is not None and np.isfinite(value) and value > 0 else fallback


def _fit_masses(t: np.ndarray, thrust: np.ndarray, motor_mass: np.ndarray, burnout_s: float):
    """(total, propellant) from the Motor mass samples against delivered impulse fraction."""
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * (thrust[1:] + thrust[:-1]) * np.diff(t))])
    fraction = impulse / impulse[-1] if impulse[-1] > 0 else impulse
    burning = (t <= burnout_s) & np.isfinite(motor_mass)
    if burning.sum() >= 3 and np.ptp(fraction[burning]) > 0.5:
        a = np.stack([np.ones(burning.sum()), -fraction[burning]], axis=1)
        (total, prop), *_ = np.linalg.lstsq(a, motor_mass[burning], rcond=None)
        if total > 0 and 0 < prop < total:
            return float(total), float(prop)
    valid = motor_mass[np.isfinite(motor_mass)]
    return float(valid[0]), float(valid[0] - valid[-1])


def from_simulation(motor: MountedMotor, sim: Simulation) -> ImportedMotor | None:
    """The motor rebuilt from a simulation's Thrust (and Motor mass) series, or None."""
    series = sim.series
    if "Thrust" not in series or "Time" not in series:
        return None
    t, thrust = series["Time"], np.nan_to_num(series["Thrust"])
    positive = np.nonzero(thrust > 0)[0]
    if positive.size == 0:
        return None
    burnout = next((time for time, kind in sim.events if kind == "burnout"), None)
    end = positive[-1] + 1 if burnout is None else int(np.searchsorted(t, burnout, "right"))
    end = max(end, positive[-1] + 1)
    t_curve, f_curve = t[: end + 1].copy(), thrust[: end + 1].copy()
    f_curve[-1] = 0.0
    keep = np.concatenate([[True], np.diff(t_curve) > 0])
    t_curve, f_curve = t_curve[keep], f_curve[keep]
    if "Motor mass" in series:
        total, prop = _fit_masses(t_curve, f_curve, series["Motor mass"][: t_curve.size],
                                  float(t_curve[-1]))
    else:
        return None
    delay = "P" if motor.delay_s is None else f"{motor.delay_s:g}"
    return ImportedMotor(
        designation=motor.designation, manufacturer=motor.manufacturer,
        time_s=t_curve, thrust_n=f_curve, propellant_kg=prop, total_kg=total,
        diameter_m=motor.diameter_m, length_m=motor.length_m, delays=delay,
        source=f"rebuilt from simulation '{sim.name}' (Thrust and Motor mass series)",
    )


def burn_windows(sim: Simulation) -> list[tuple[float, float]]:
    """(ignition, burnout) times of each motor burn of a stored multi-stage flight, in the order
    they burn (the bottom stage first): the k-th ignition with the first burnout after it."""
    ignitions = sorted({time for time, kind in sim.events if kind == "ignition"})
    burnouts = sorted({time for time, kind in sim.events if kind == "burnout"})
    out = []
    for start in ignitions:
        end = next((b for b in burnouts if b > start), None)
        if end is None:
            break
        out.append((start, end))
    return out


def from_window(motor: MountedMotor, sim: Simulation, window: tuple[float, float],
                carried_kg: float) -> ImportedMotor | None:
    """A stage's motor rebuilt from the part of a multi-stage flight's ``Thrust`` and ``Motor
    mass`` series where it burns alone (``window``); ``carried_kg``: the unburnt motors of the
    stages above, which the ``Motor mass`` series also holds. None when the samples do not show
    the propellant being spent (the fit needs the mass to fall with the delivered impulse)."""
    series = sim.series
    if not {"Thrust", "Time", "Motor mass"} <= set(series):
        return None
    t0, t1 = window
    t, thrust, mass = series["Time"], np.nan_to_num(series["Thrust"]), series["Motor mass"]
    idx = np.nonzero((t >= t0) & (t <= t1))[0]
    if idx.size < 4:
        return None
    t_curve, f_curve = t[idx] - t0, thrust[idx].copy()
    m_curve = mass[idx] - carried_kg
    m_curve[[0, -1]] = np.nan  # the samples at the events may already hold the next configuration
    keep = np.concatenate([[True], np.diff(t_curve) > 0])
    t_curve, f_curve, m_curve = t_curve[keep], f_curve[keep], m_curve[keep]
    if t_curve[0] > 0:
        t_curve, f_curve = np.concatenate([[0.0], t_curve]), np.concatenate([[0.0], f_curve])
        m_curve = np.concatenate([[np.nan], m_curve])
    f_curve[0], f_curve[-1] = 0.0, 0.0
    fit = _fit_masses(t_curve, f_curve, m_curve, float(t_curve[-1]))
    total, prop = fit
    valid = m_curve[np.isfinite(m_curve)]
    if not (0 < prop < total) or valid.size < 3 or np.ptp(valid) < 0.25 * prop:
        return None
    delay = "P" if motor.delay_s is None else f"{motor.delay_s:g}"
    return ImportedMotor(
        designation=motor.designation, manufacturer=motor.manufacturer,
        time_s=t_curve, thrust_n=f_curve, propellant_kg=prop, total_kg=total,
        diameter_m=motor.diameter_m, length_m=motor.length_m, delays=delay,
        source=f"rebuilt from simulation '{sim.name}' (its Thrust and Motor mass series from "
               f"{t0:g} s to {t1:g} s, less {carried_kg * 1e3:.4g} g of unburnt motors above)",
    )


def _check_class(motor: MountedMotor, imported: ImportedMotor, sim: Simulation | None) -> None:
    """Warn when the curve's impulse is not of its designation's class (C6 with an A8's
    curve: a stored simulation of another motor configuration, or a mislabelled file)."""
    letter = re.search(r"(?<![A-Za-z0-9/])(1/[24])?([A-O])\d", motor.designation.upper())
    if letter is None:
        return
    expected = f"{letter.group(1)}A" if letter.group(1) else letter.group(2)
    per_motor = total_impulse_ns(imported.time_s, imported.thrust_n) / max(motor.count, 1)
    if not per_motor > 0.0:
        return
    found = impulse_class(per_motor)
    if found != expected:
        stale = (f" (simulation '{sim.name}' is {sim.status} in the design)"
                 if sim is not None and sim.status not in ("", "uptodate", "loaded") else "")
        warnings.warn(f"motor {motor.manufacturer} {motor.designation}: its curve ({imported.source}) "
                      f"gives {per_motor:.3g} N·s, a class {found} impulse, not class {expected}"
                      f"{stale}; check the motor, or give --motors DIR with its file", stacklevel=2)


def resolve(motor: MountedMotor, sim: Simulation | None, folder: Path | None) -> ImportedMotor:
    """The motor from ``folder`` (by designation), else rebuilt from ``sim``; else exit 2.
    Warns when its curve's total impulse is not of its designation's class."""
    found = _resolve(motor, sim, folder)
    _check_class(motor, found, sim)
    return found


def _resolve(motor: MountedMotor, sim: Simulation | None, folder: Path | None) -> ImportedMotor:
    if folder is not None:
        if not folder.is_dir():
            raise InputError(f"--motors {folder}: not a folder")
        hit = find_in_folder(motor, folder)
        if hit is not None:
            return from_file(motor, *hit)
    rebuilt = from_simulation(motor, sim) if sim is not None else None
    if rebuilt is not None and folder is not None:  # asked for a file: say it was not there
        missed = f"not in --motors {folder} ({not_in_folder(motor, folder)})"
        warnings.warn(f"motor {motor.manufacturer} {motor.designation}: {missed}; {rebuilt.source}",
                      stacklevel=2)
        rebuilt = replace(rebuilt, source=f"{missed}; {rebuilt.source}")
    if rebuilt is not None:
        return rebuilt
    where = (f"in {folder} ({not_in_folder(motor, folder)})" if folder is not None
             else "(no --motors folder given)")
    missing = [] if sim is None else [k for k in ("Time", "Thrust", "Motor mass") if k not in sim.series]
    how = ("no stored simulation" if sim is None else
           f"simulation '{sim.name}' has no {' or '.join(missing) or 'positive Thrust'} series")
    raise MotorNotFound(
        f"motor {motor.manufacturer} {motor.designation} (mount '{motor.mount}') not found "
        f"{where}, and {how} to rebuild it from; give --motors DIR with its .eng or .rse file"
    )


def eng_text(motor: ImportedMotor, name: str) -> str:
    """The motor as a RASP .eng file (the whole cluster as one motor)."""
    maker = re.sub(r"\s+", "_", motor.manufacturer.strip()) or "unknown"
    header = (f"{name} {motor.diameter_m * 1e3:.1f} {motor.length_m * 1e3:.1f} {motor.delays} "
              f"{motor.propellant_kg:.6f} {motor.total_kg:.6f} {maker}")
    lines = [f"; {motor.manufacturer} {motor.designation}: {motor.source}", header]
    lines += [f"{t:.4f} {f:.4f}" for t, f in zip(motor.time_s, motor.thrust_n, strict=False)]
    return "\n".join(lines) + "\n"
