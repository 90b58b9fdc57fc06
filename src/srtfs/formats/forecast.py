"""Forecasts on pressure levels (Open-Meteo JSON, ERA5/GFS netCDF) and the profile they give.

A :class:`Forecast` holds, per (time, member, level), the geometric height above mean sea level,
pressure, temperature, relative humidity and the wind vector, levels sorted by height.
``forecast.profile(time, member)`` is the :class:`~srtfs.formats.sounding.Sounding` the engine
flies: linear in time between the file's hours, the surface level (where the file has one)
first, the dew point from the relative humidity, and US 1976 levels above the file's top so
the air blends into the standard atmosphere (see docs/weather.md).
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.core import atmosphere
from srtfs.core.constants import (
    BUCK_A,
    BUCK_B_C,
    BUCK_C_C,
    BUCK_E0_PA,
    G0_MPS2,
    R_AIR,
    T_ZERO_CELSIUS_K,
    US76_BASE_H_M,
    US76_TOP_M,
)
from srtfs.errors import FormatError
from srtfs.formats.sounding import Sounding, check_plausible

# Above the file's top the temperature departure from US 1976 fades linearly to zero over this
# depth (a choice: soundings and forecasts end in the lower stratosphere, where departures from
# the standard profile are a few kelvin and shrink with height).
BLEND_DEPTH_M = 5000.0
BLEND_STEP_M = 1000.0
# A pressure level above the ground may not hold more than the surface pressure, give or take
# this factor (1 %, ≈ 80 m of height: the model's ground and the file's elevation may differ).
SURFACE_SLACK = 1.01


@dataclass(frozen=True, eq=False)
class Surface:
    """Surface values per (time, member), NaN where the file has none."""

    elevation_m: float  # the ground the surface values belong to, above mean sea level
    pressure_pa: np.ndarray
    temperature_k: np.ndarray
    relative_humidity: np.ndarray
    wind_east_mps: np.ndarray
    wind_north_mps: np.ndarray


@dataclass(frozen=True, eq=False)
class Forecast:
    """Pressure-level forecast at one point; arrays are (time, member, level) in SI.

    Winds blow TOWARD east/north (u, v). Members are numbered in file order, 0 the control.
    """

    times: np.ndarray  # (T,) datetime64[s], UTC
    members: np.ndarray  # (M,) int
    height_m: np.ndarray  # geometric, above mean sea level
    pressure_pa: np.ndarray
    temperature_k: np.ndarray
    relative_humidity: np.ndarray  # 0..1, NaN where absent
    wind_east_mps: np.ndarray
    wind_north_mps: np.ndarray
    source: str
    latitude_deg: float = math.nan
    longitude_deg: float = math.nan
    surface: Surface | None = None

    def __post_init__(self) -> None:  # absurd magnitudes of any reader's levels (`check_plausible`)
        if self.surface is not None:
            for name, values in (("pressure", self.surface.pressure_pa), ("temperature", self.surface.temperature_k),
                                 ("wind speed", np.hypot(self.surface.wind_east_mps, self.surface.wind_north_mps))):
                check_plausible(self.source, name, values, where="surface ")
        for name, values in (("pressure", self.pressure_pa), ("temperature", self.temperature_k),
                             ("wind speed", np.hypot(self.wind_east_mps, self.wind_north_mps))):
            check_plausible(self.source, name, values, where=self._level)
        self._check_pressure_falls()

    def _check_pressure_falls(self) -> None:
        """Pressure falls with height at every time and member: a level above another at a higher
        pressure, or a surface pressure below a level above the ground, is a unit slip (a height
        in feet, a pressure in hPa) that would fly nonsense air. The profiles are tested at once;
        only those that may fail (or miss a value) are looked at one by one, for the message."""
        order = np.argsort(-self.pressure_pa, axis=-1, kind="stable")
        height = np.take_along_axis(self.height_m, order, axis=-1)
        pressure = np.take_along_axis(self.pressure_pa, order, axis=-1)
        valid = np.isfinite(height) & np.isfinite(pressure)
        full = valid.all(axis=-1)
        suspect = ~full | (np.diff(height, axis=-1) <= 0.0).any(axis=-1)
        if self.surface is not None:
            ps = np.asarray(self.surface.pressure_pa, float)
            with np.errstate(invalid="ignore"):
                above = valid & (height > self.surface.elevation_m) & (pressure >= ps[..., None] * SURFACE_SLACK)
            suspect |= np.isfinite(ps) & above.any(axis=-1)
        for t, m in np.argwhere(suspect):  # (time-major, as the file's profiles are)
            ok = valid[t, m]
            why = self._rising(int(t), int(m), height[t, m][ok], pressure[t, m][ok])
            if why:
                raise FormatError(self.source, None, why)

    def _rising(self, t: int, m: int, h: np.ndarray, p: np.ndarray) -> str:
        """Why the profile (time t, member m; its finite levels by falling pressure) does not fall
        with height, or ""."""
        where = f"{format_time(self.times[t])}, member {int(self.members[m])}"
        bad = np.flatnonzero(np.diff(h) <= 0.0)
        if bad.size:
            k = int(bad[0])
            return (f"{where}: the {p[k + 1] / 100.0:g} hPa level lies at {h[k + 1]:.0f} m, not above the "
                    f"{p[k] / 100.0:g} hPa level at {h[k]:.0f} m: pressure must fall with height (a height "
                    "or pressure in the wrong unit?)")
        if self.surface is None:
            return ""
        ps = float(self.surface.pressure_pa[t, m])
        above = (h > self.surface.elevation_m) & (p >= ps * SURFACE_SLACK)
        if np.isfinite(ps) and above.any():
            k = int(np.flatnonzero(above)[0])
            return (f"{where}: the surface pressure {ps / 100.0:g} hPa at {self.surface.elevation_m:.0f} m "
                    f"is not above the {p[k] / 100.0:g} hPa level at {h[k]:.0f} m: pressure must fall with "
                    "height")
        return ""

    def _level(self, flat: int) -> str:
        """'2026-06-20T13:00Z, member 0, 700 hPa: ' of a (time, member, level) value's flat index."""
        t, m, k = (int(v) for v in np.unravel_index(flat, self.pressure_pa.shape))
        return f"{format_time(self.times[t])}, member {int(self.members[m])}, {self.pressure_pa[t, m, k] / 100.0:g} hPa: "

    def time_range_text(self) -> str:
        return f"{format_time(self.times[0])} to {format_time(self.times[-1])}"

    def covers(self, time) -> bool:
        t = utc_time(time)
        return bool(self.times[0] <= t <= self.times[-1])

    def member_index(self, member: int) -> int:
        where = np.flatnonzero(self.members == int(member))
        if where.size == 0:
            raise FormatError(
                self.source, None,
                f"has no member {member} (members {int(self.members[0])}..{int(self.members[-1])})",
            )
        return int(where[0])

    def _weights(self, time) -> tuple[int, int, float]:
        t = utc_time(time)
        if not self.covers(t):
            raise FormatError(
                self.source, None,
                f"does not cover {format_time(t)}: its hours run from {self.time_range_text()}",
            )
        sec = self.times.astype("int64")
        i = int(np.clip(np.searchsorted(sec, t.astype("int64"), side="right") - 1, 0, sec.size - 1))
        if i == sec.size - 1:
            return i, i, 0.0
        return i, i + 1, float((t.astype("int64") - sec[i]) / (sec[i + 1] - sec[i]))

    def profile(self, time, member: int = 0, extend: bool = True) -> Sounding:
        """The profile at a UTC time (linear between the file's hours) for one member."""
        i, j, w = self._weights(time)
        m = self.member_index(member)

        def at(a):
            return (1.0 - w) * a[i, m] + w * a[j, m] if w else a[i, m]

        height, pressure, temp, rh, east, north = (
            np.asarray(at(a), float) for a in (self.height_m, self.pressure_pa, self.temperature_k,
                                               self.relative_humidity, self.wind_east_mps,
                                               self.wind_north_mps)
        )
        ok = np.isfinite(height) & np.isfinite(pressure) & np.isfinite(temp)
        ok &= np.isfinite(east) & np.isfinite(north)
        sfc = self.surface
        if sfc is not None and math.isfinite(sfc.elevation_m):
            values = [float(at(a)) for a in (sfc.pressure_pa, sfc.temperature_k,
                                             sfc.relative_humidity, sfc.wind_east_mps,
                                             sfc.wind_north_mps)]
            if all(math.isfinite(v) for k, v in enumerate(values) if k != 2):
                ok &= height > sfc.elevation_m  # levels below the ground are extrapolated
                height = np.append(height[ok], sfc.elevation_m)
                pressure, temp, rh, east, north = (
                    np.append(a[ok], v) for a, v in zip((pressure, temp, rh, east, north), values,
                                                        strict=True)
                )
                ok = np.ones(height.size, bool)
        height, pressure, temp, rh, east, north = (
            a[ok] for a in (height, pressure, temp, rh, east, north)
        )
        order = np.argsort(height, kind="stable")
        height, pressure, temp, rh, east, north = (
            a[order] for a in (height, pressure, temp, rh, east, north)
        )
        keep = np.concatenate([[True], np.diff(height) > 0]) if height.size else np.array([], bool)
        height, pressure, temp, rh, east, north = (
            a[keep] for a in (height, pressure, temp, rh, east, north)
        )
        when = f"{format_time(utc_time(time))}, member {int(member)}"
        if height.size < 2:
            raise FormatError(self.source, None, f"fewer than two complete levels at {when}")
        dew = dewpoint_from_rh_k(temp, rh)
        speed = np.hypot(east, north)
        direction = np.degrees(np.arctan2(-east, -north)) % 360.0
        if extend:
            height, pressure, temp, dew, speed, direction = extend_with_standard(
                height, pressure, temp, dew, speed, direction
            )
        arrays = [np.ascontiguousarray(a, dtype=float)
                  for a in (height, pressure, temp, dew, speed, direction)]
        for a in arrays:
            a.setflags(write=False)
        return Sounding(*arrays, source=f"{self.source} ({when})")


# --- times ----------------------------------------------------------------------------------------


def utc_time(value) -> np.datetime64:
    """A UTC instant (datetime64[s]) from '2026-06-20T14:00Z', a datetime, or datetime64.

    Text without a zone is UTC; a zone offset is converted to UTC. Raises ValueError.
    """
    if isinstance(value, np.datetime64):
        return value.astype("datetime64[s]")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return np.datetime64(int(round(value)), "s")
    if isinstance(value, dt.date) and not isinstance(value, dt.datetime):
        value = dt.datetime(value.year, value.month, value.day)
    if isinstance(value, str):
        text = value.strip()
        if text.endswith(("Z", "z")):
            text = text[:-1] + "+00:00"
        try:
            value = dt.datetime.fromisoformat(text.replace(" UTC", "+00:00"))
        except ValueError:
            raise ValueError(
                f"expected a UTC time like '2026-06-20T14:00Z', got {value!r}"
            ) from None
    if not isinstance(value, dt.datetime):
        raise ValueError(f"expected a UTC time like '2026-06-20T14:00Z', got {value!r}")
    if value.tzinfo is not None:
        value = value.astimezone(dt.timezone.utc).replace(tzinfo=None)
    return np.datetime64(value.replace(microsecond=0), "s")


def format_time(t) -> str:
    return str(np.datetime_as_string(np.datetime64(t, "s"), unit="s")) + "Z"


# --- humidity and the standard atmosphere above the top -------------------------------------------


def dewpoint_from_rh_k(temperature_k, relative_humidity):
    """Dew point (K) where e = RH e_s(T) reaches saturation: Buck's formula inverted exactly
    (a quadratic in T), so the engine's Buck e_s gives back the file's RH. NaN where RH is."""
    t_c = np.asarray(temperature_k, float) - T_ZERO_CELSIUS_K
    rh = np.asarray(relative_humidity, float)
    e_s = BUCK_E0_PA * np.exp((BUCK_A - t_c / BUCK_B_C) * t_c / (BUCK_C_C + t_c))
    with np.errstate(divide="ignore", invalid="ignore"):
        lnr = np.log(np.clip(rh, 1e-6, 1.0) * e_s / BUCK_E0_PA)
        b = BUCK_A - lnr
        root = b * b - 4.0 * BUCK_C_C * lnr / BUCK_B_C
        dew_c = BUCK_B_C / 2.0 * (b - np.sqrt(root))
    return np.where(np.isfinite(rh), dew_c + T_ZERO_CELSIUS_K, np.nan)


def _hydrostatic(h0, p0, t0, h1, t1):
    """Pressure at geopotential h1 for a temperature linear in H from (h0, t0) to (h1, t1)."""
    lapse = (t1 - t0) / (h1 - h0)
    if abs(lapse) < 1e-12:
        return p0 * math.exp(-G0_MPS2 * (h1 - h0) / (R_AIR * t0))
    return p0 * (t1 / t0) ** (-G0_MPS2 / (R_AIR * lapse))


def extend_with_standard(height, pressure, temp, dew, speed, direction):
    """Append US 1976 levels above the top: the temperature departure at the top fades to zero
    over BLEND_DEPTH_M, pressure follows hydrostatically, the top wind is held, no humidity."""
    top = float(height[-1])
    if top >= US76_TOP_M - BLEND_STEP_M:
        return height, pressure, temp, dew, speed, direction
    bases = atmosphere.geometric_height_m(US76_BASE_H_M)
    blend = top + BLEND_STEP_M * np.arange(1, int(BLEND_DEPTH_M / BLEND_STEP_M) + 1)
    z = np.unique(np.concatenate([blend, bases[bases > top + 1.0]]))
    z = z[(z > top) & (z <= US76_TOP_M)]
    z = z[np.concatenate([[True], np.diff(z) > 1.0])]
    t_std_top = float(atmosphere.standard_atmosphere(top)[0])
    offset = float(temp[-1]) - t_std_top
    fade = np.clip(1.0 - (z - top) / BLEND_DEPTH_M, 0.0, 1.0)
    t_new = atmosphere.standard_atmosphere(z)[0] + offset * fade
    h = atmosphere.geopotential_height_m(np.concatenate([[top], z]))
    t_all = np.concatenate([[float(temp[-1])], t_new])
    p_new = [float(pressure[-1])]
    for k in range(1, h.size):
        p_new.append(_hydrostatic(h[k - 1], p_new[-1], t_all[k - 1], h[k], t_all[k]))
    n = z.size
    return (
        np.concatenate([height, z]),
        np.concatenate([pressure, p_new[1:]]),
        np.concatenate([temp, t_new]),
        np.concatenate([dew, np.full(n, np.nan)]),
        np.concatenate([speed, np.full(n, speed[-1])]),
        np.concatenate([direction, np.full(n, direction[-1])]),
    )


# --- reading ----------------------------------------------------------------------------------------


def _forecast_head(p: Path) -> bytes | None:
    """A file's first bytes when they are a forecast's (JSON, or netCDF/HDF5), else None (a
    text file, or one that cannot be read)."""
    try:
        head = _head(p)
    except FormatError:
        return None
    return head if head.startswith((b"CDF", b"\x89HDF")) or head.lstrip()[:1] in (b"{", b"[") else None


def is_forecast_file(path: str | Path) -> bool:
    """True for a JSON or netCDF file (a forecast), False for a text sounding."""
    p = Path(path)
    return p.suffix.lower() in (".json", ".nc", ".nc4", ".netcdf", ".cdf") or _forecast_head(p) is not None


def looks_like_forecast(path: str | Path) -> bool:
    """Whether a file's first bytes are a forecast's (JSON, or netCDF/HDF5 other than a
    results store), whatever its name."""
    head = _forecast_head(Path(path))
    return head is not None and not (head.startswith(b"\x89HDF") and _is_results_store(Path(path)))


def looks_like_sounding(path: str | Path) -> bool:
    """Whether a file reads as a sounding (UWyo TEXT:LIST or the CSV with named columns)."""
    from srtfs.formats.sounding import read_sounding

    if looks_like_forecast(path):
        return False
    try:
        read_sounding(path)
    except FormatError:
        return False
    return True


def _is_results_store(p: Path) -> bool:
    """Whether an HDF5 file is an srtfs results store or sweep file (its ``format`` attribute).
    A file libhdf5 would never finish reading (or would crash on) is told before any attribute
    is read: laid out as a store or sweep file, it is one (the caller says so); any other HDF5
    file is named unreadable."""
    import h5py

    from srtfs.formats import heaps

    try:
        with h5py.File(p, "r") as f:
            what = heaps.damage(f)
            if what is not None:
                if heaps.is_store_like(f):
                    return True
                raise FormatError(str(p), None, f"{what}; download or write the file again")
            return str(f.attrs.get("format", "")).startswith("srtfs")
    except (OSError, ValueError):
        return False


def _head(p: Path) -> bytes:
    """The first bytes of a file (its signature); FormatError when it cannot be opened."""
    if not p.exists():
        raise FormatError(str(p), None, "no such file")
    try:
        with p.open("rb") as f:
            return f.read(16)
    except OSError as exc:
        raise FormatError(str(p), None, f"cannot read the file: {exc.strerror or exc}") from None


def read_forecast(path: str | Path, latitude_deg: float | None = None,
                  longitude_deg: float | None = None) -> Forecast:
    """An Open-Meteo JSON (forecast or ensemble API) or an ERA5/GFS pressure-level netCDF.

    The netCDF grid is interpolated to (latitude_deg, longitude_deg), which it then needs.
    """
    p = Path(path)
    head = _head(p)
    if head.startswith((b"CDF", b"\x89HDF")) or p.suffix.lower() in (".nc", ".nc4", ".netcdf"):
        from srtfs.formats.forecast_netcdf import read_netcdf_forecast

        if head.startswith(b"\x89HDF") and _is_results_store(p):
            raise FormatError(str(p), None, "is an srtfs results store, not a weather file; give the "
                              "sounding or forecast file (the config's atmosphere.file) or the config")
        if latitude_deg is None or longitude_deg is None:
            raise FormatError(str(p), None, "a gridded netCDF forecast needs the site's "
                              "latitude and longitude to pick its grid point")
        return _readable(p, "an ERA5/GFS pressure-level netCDF",
                         lambda: read_netcdf_forecast(p, latitude_deg, longitude_deg))
    from srtfs.formats.openmeteo import read_open_meteo

    fc = _readable(p, "an Open-Meteo response", lambda: read_open_meteo(p))
    if latitude_deg is not None and longitude_deg is not None:
        _near_the_site(p, fc, latitude_deg, longitude_deg)
    return fc


FAR_KM = 150.0  # the grid point of the coarsest ensemble (1°) lies within ≈ 80 km of the asked site


def _near_the_site(p: Path, fc, latitude_deg: float, longitude_deg: float) -> None:
    """A forecast downloaded for another place is refused (a netCDF grid is interpolated to the
    site and refuses a site outside it; a JSON holds one grid point)."""
    from srtfs.geo import WGS84

    lat0, lon0 = fc.latitude_deg, fc.longitude_deg
    if not (math.isfinite(lat0) and math.isfinite(lon0)):
        return
    km = WGS84.inv(lon0, lat0, longitude_deg, latitude_deg)[2] / 1000.0
    if km > FAR_KM:
        raise FormatError(str(p), None, f"is a forecast for {lat0:.6g}, {lon0:.6g}, {km:,.0f} km from the site "
                          f"({latitude_deg:.6g}, {longitude_deg:.6g}); download it with the site's "
                          "latitude= and longitude=")


def _readable(p: Path, what: str, read):
    """``read()``, with a file whose layout the reader did not foresee (a null where a table is
    due, a value of the wrong type, a variable without its dimension) named as unreadable."""
    try:
        return read()
    except FormatError:
        raise
    except (AttributeError, IndexError, KeyError, TypeError, ValueError) as exc:
        raise FormatError(str(p), None, f"cannot be read as {what} ({type(exc).__name__}: {exc})") from None
