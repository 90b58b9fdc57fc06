"""Per-flight weather profiles for the engine: one :class:`Sounding` per flight's draw.

With ``atmosphere.model: forecast`` and a launch window or ``member: all``, each flight draws
its launch time and member (``dispersions.weather_draws``, stored as ``/params/launch.time``
and ``/params/atmosphere.member``); these functions turn the drawn values into the profiles a
per-flight engine flies. Flights that drew the same (time, member) share one profile object.

    values = dispersions.sample(cfg, keys)          # includes the weather draws
    fw = flight_profiles(cfg, values)               # distinct profiles + (N,) index
    packed = pack_profiles(fw.profiles)             # (K, P) arrays for a compiled kernel
    # flight i flies packed row fw.index[i]; levels beyond packed.levels[k] repeat the top one
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srtfs.config import Config
from srtfs.formats import Sounding
from srtfs.formats.forecast import utc_time
from srtfs.montecarlo.dispersions import MEMBER_PATH, TIME_PATH


@dataclass(frozen=True, eq=False)
class FlightProfiles:
    """Distinct profiles of a batch and which one each flight flies."""

    profiles: list[Sounding]  # K distinct profiles
    index: np.ndarray  # (N,) int64: flight i flies profiles[index[i]]
    time_s: np.ndarray  # (K,) s since 1970-01-01T00:00Z of each profile
    member: np.ndarray  # (K,) int64 ensemble member of each profile


@dataclass(frozen=True, eq=False)
class PackedProfiles:
    """K profiles as (K, P) arrays, P = the most levels of any; each row is padded past its
    ``levels[k]`` real levels by repeating the top level (heights then stop increasing)."""

    levels: np.ndarray  # (K,) int64
    height_m: np.ndarray  # (K, P) above mean sea level
    pressure_pa: np.ndarray
    temperature_k: np.ndarray
    dewpoint_k: np.ndarray  # NaN where the file has no humidity
    wind_east_mps: np.ndarray  # wind blowing TOWARD east
    wind_north_mps: np.ndarray  # ... and north


def flight_profiles(cfg: Config, values: dict[str, np.ndarray], n: int | None = None
                    ) -> FlightProfiles:
    """The profile of every flight from its drawn ``launch.time`` and ``atmosphere.member``.

    Without those draws (a single time and member) every flight flies
    ``cfg.atmosphere.sounding_data`` (a sounding or the forecast's one profile); ``n`` is then
    the number of flights. A standard-atmosphere config has no profile (ValueError).
    """
    atm = cfg.atmosphere
    fc = atm.forecast_data
    if TIME_PATH not in values or MEMBER_PATH not in values:
        if atm.sounding_data is None:
            raise ValueError("this config flies the standard atmosphere: no profile")
        count = n if n is not None else len(next(iter(values.values()), []))
        t = float(utc_time(atm.time).astype("int64")) if fc is not None else np.nan
        member = int(atm.member) if fc is not None and atm.member != "all" else 0
        return FlightProfiles([atm.sounding_data], np.zeros(count, np.int64), np.array([t]),
                              np.array([member], np.int64))
    time_s = np.asarray(values[TIME_PATH], float)
    member = np.asarray(values[MEMBER_PATH], float).astype(np.int64)
    pairs = np.column_stack([time_s, member.astype(float)])
    unique, index = np.unique(pairs, axis=0, return_inverse=True)
    profiles = [fc.profile(np.datetime64(int(t), "s"), int(m)) for t, m in unique]
    return FlightProfiles(profiles, np.asarray(index, np.int64).ravel(), unique[:, 0],
                          unique[:, 1].astype(np.int64))


def profiles_for_flights(cfg: Config, values: dict[str, np.ndarray], n: int | None = None
                         ) -> list[Sounding]:
    """One :class:`Sounding` per flight (flights with the same draw share the object)."""
    fw = flight_profiles(cfg, values, n)
    return [fw.profiles[i] for i in fw.index]


def pack_profiles(profiles: list[Sounding]) -> PackedProfiles:
    """Rectangular (K, P) arrays of the profiles, for a kernel that takes no Python objects."""
    levels = np.array([p.height_m.size for p in profiles], np.int64)
    width = int(levels.max())

    def pad(a):
        a = np.asarray(a, float)
        return np.concatenate([a, np.full(width - a.size, a[-1])])

    def stack(get):
        return np.array([pad(get(p)) for p in profiles])

    rad = [np.radians(p.wind_direction_deg) for p in profiles]
    east = np.array([pad(-p.wind_speed_mps * np.sin(r)) for p, r in zip(profiles, rad, strict=True)])
    north = np.array([pad(-p.wind_speed_mps * np.cos(r)) for p, r in zip(profiles, rad, strict=True)])
    return PackedProfiles(
        levels=levels, height_m=stack(lambda p: p.height_m), pressure_pa=stack(lambda p: p.pressure_pa),
        temperature_k=stack(lambda p: p.temperature_k), dewpoint_k=stack(lambda p: p.dewpoint_k),
        wind_east_mps=east, wind_north_mps=north,
    )
