"""ERA5 / GFS pressure-level netCDF → :class:`Forecast` at a site (needs ``srtfs[weather]``).

Variables by ERA5 short name (``u``, ``v``, ``t``, ``z`` geopotential in m²/s² or ``gh``
geopotential height in gpm, ``r`` relative humidity in %), or GFS/NCSS long names, in the units
their ``units`` attributes declare (``_UNITS``: m/s, knots, km/h; K, degC; m²/s², gpm; %, 1); dimensions
``time``/``valid_time``, ``pressure_level``/``level``/``isobaric*``, ``latitude``/``lat``,
``longitude``/``lon`` and an optional ensemble ``number``. The grid is interpolated bilinearly
to the site (the nearest point where the grid has a single row or column); a site outside the
grid is an error.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from srtfs.core import atmosphere
from srtfs.core.constants import G0_MPS2
from srtfs.errors import FormatError
from srtfs.formats.forecast import Forecast

_VARS = {
    "u": ("u", "u-component_of_wind_isobaric", "ugrd", "UGRD", "eastward_wind"),
    "v": ("v", "v-component_of_wind_isobaric", "vgrd", "VGRD", "northward_wind"),
    "t": ("t", "Temperature_isobaric", "tmp", "TMP", "air_temperature"),
    "z": ("z", "geopotential"),
    "gh": ("gh", "Geopotential_height_isobaric", "hgt", "HGT", "geopotential_height"),
    "r": ("r", "Relative_humidity_isobaric", "rh", "RH", "relative_humidity"),
}
# the units each variable may declare (its ``units`` attribute, compared without case or spaces)
# and the factor and offset to SI: m/s, K, geopotential height (gpm), a fraction. No attribute:
# the first (ERA5's) unit. Any other unit is refused, named: knots read as m/s had flown twice
# the wind, silently.
_SPEED = ((("ms**-1", "m/s", "ms-1", "m.s-1", "meters/second", "metre/second", "meterspersecond"), 1.0, 0.0),
          (("knots", "knot", "kt", "kts"), 1852.0 / 3600.0, 0.0),
          (("kmh**-1", "km/h", "kmh-1", "kph", "km.h-1"), 1.0 / 3.6, 0.0))
_UNITS = {
    "u": _SPEED, "v": _SPEED,
    "t": ((("k", "kelvin", "degk", "degreesk"), 1.0, 0.0),
          (("degc", "°c", "c", "celsius", "degree_celsius", "degreesc"), 1.0, 273.15)),
    "z": ((("m**2s**-2", "m2s-2", "m^2/s^2", "m2/s2", "m^2s^-2"), 1.0 / G0_MPS2, 0.0),  # geopotential
          (("gpm", "m"), 1.0, 0.0)),  # (a geopotential height stored under z)
    "gh": ((("gpm", "m", "geopotentialmeters"), 1.0, 0.0),
           (("m**2s**-2", "m2s-2", "m^2/s^2", "m2/s2"), 1.0 / G0_MPS2, 0.0)),
    "r": ((("%", "percent", "pct"), 0.01, 0.0),
          (("1", "fraction", "0-1", "(0-1)", "dimensionless"), 1.0, 0.0)),
}


def _to_si(path: Path, ds, key: str, name: str, values: np.ndarray) -> np.ndarray:
    """``values`` of variable ``name`` (ERA5 short name ``key``) in SI, by its units attribute."""
    raw = str(ds[name].attrs.get("units", "")).strip()
    given = raw.lower().replace(" ", "")
    choices = _UNITS[key]
    if not given:
        _, factor, offset = choices[0]
        return values * factor + offset
    for spellings, factor, offset in choices:
        if given in spellings:
            return values * factor + offset
    accepted = ", ".join(repr(spellings[0]) for spellings, _, _ in choices)
    raise FormatError(str(path), None, f"variable {name}: units {raw!r} not understood (expected "
                      f"{accepted})")


_TIME = ("valid_time", "time", "time1", "time2")
_LEVEL = ("pressure_level", "level", "isobaric", "isobaric1", "isobaric2", "plev", "lev")
_LAT = ("latitude", "lat")
_LON = ("longitude", "lon")


def _first(names, candidates):
    return next((c for c in candidates if c in names), None)


def _open(path: Path):
    try:
        import xarray as xr
    except ImportError:
        raise FormatError(str(path), None, "reading a netCDF forecast needs the optional extra: "
                          "pip install 'srtfs[weather]'") from None
    try:
        return xr.open_dataset(path)
    except Exception as exc:  # xarray raises many types for an unreadable file
        raise FormatError(str(path), None, f"cannot read the netCDF file ({exc})") from None


def _axis_weights(path, coord: np.ndarray, value: float, what: str):
    """(indices, weights) along one axis for linear interpolation at ``value``."""
    order = np.argsort(coord)
    c = coord[order]
    step = float(np.min(np.diff(c))) if c.size > 1 else 0.0
    tol = step / 2.0 if c.size > 1 else 0.25
    if not c[0] - tol <= value <= c[-1] + tol:
        raise FormatError(str(path), None, f"the site's {what} {value:g} deg is outside the "
                          f"grid, which covers {c[0]:g} to {c[-1]:g} deg")
    if c.size == 1 or value <= c[0] or value >= c[-1]:
        k = int(np.argmin(np.abs(c - value)))
        return [int(order[k])], [1.0]
    k = int(np.searchsorted(c, value) - 1)
    if c[k + 1] - c[k] > 1.5 * float(np.median(np.diff(c))):  # a gap: the grid's two sides, not neighbours
        raise FormatError(str(path), None, f"the site's {what} {value:g} deg is outside the "
                          f"grid, which covers {c[0]:g} to {c[-1]:g} deg")
    w = (value - c[k]) / (c[k + 1] - c[k])
    if w == 0.0 or w == 1.0:  # on a grid line: its row alone (a neighbour's missing values weigh nothing)
        return [int(order[k] if w == 0.0 else order[k + 1])], [1.0]
    return [int(order[k]), int(order[k + 1])], [1.0 - w, w]


def read_netcdf_forecast(path: str | Path, latitude_deg: float, longitude_deg: float) -> Forecast:
    """The pressure-level forecast of a netCDF grid at the site (bilinear in lat/lon)."""
    path = Path(path)
    ds = _open(path)
    try:
        return _read(path, ds, float(latitude_deg), float(longitude_deg))
    finally:
        ds.close()


def _times(path: Path, name: str, values: np.ndarray) -> np.ndarray:
    """The time coordinate as datetime64[s]: decoded times (CF units such as "hours since ...")
    or ISO 8601 text; plain numbers without units are refused, not read as seconds of 1970."""
    if values.dtype.kind in "USO":
        try:
            return values.astype("datetime64[s]")
        except (TypeError, ValueError):
            pass
    elif values.dtype.kind == "M":
        return values.astype("datetime64[s]")
    raise FormatError(str(path), None, f"coordinate {name}: expected times (CF units such as "
                      f"'hours since 1900-01-01', or ISO 8601 text), got {values.dtype} values")


def _read(path: Path, ds, lat: float, lon: float) -> Forecast:
    for name in (*_TIME, *_LEVEL, *_LAT, *_LON):  # a single time, level or point saved as a scalar coordinate
        if name in ds.coords and ds[name].ndim == 0:
            ds = ds.expand_dims(name)
    names = set(ds.variables)
    var = {key: _first(names, cands) for key, cands in _VARS.items()}
    missing = [k for k in ("u", "v", "t") if var[k] is None]
    if var["z"] is None and var["gh"] is None:
        missing.append("z (geopotential) or gh (geopotential height)")
    if missing:
        raise FormatError(str(path), None, f"lacks the variable(s) {', '.join(missing)}")
    ref = ds[var["t"]]
    dims = set(ref.dims)
    isobaric = sorted(d for d in dims if d.startswith("isobaric"))
    tdim, ldim = _first(dims, _TIME), _first(dims, (*_LEVEL, *isobaric))
    latdim, londim = _first(dims, _LAT), _first(dims, _LON)
    for what, dim in (("time", tdim), ("pressure level", ldim), ("latitude", latdim),
                      ("longitude", londim)):
        if dim is None:
            raise FormatError(str(path), None, f"variable {var['t']} has no {what} dimension "
                              f"(dimensions: {', '.join(ref.dims)})")
    for dim in (tdim, ldim, latdim, londim):  # (a 2-D latitude: a curvilinear grid, not read)
        if dim in ds.variables and ds[dim].ndim != 1:
            raise FormatError(str(path), None, f"coordinate {dim}: expected one value per {dim} (1-D), "
                              f"got dimensions {', '.join(ds[dim].dims)}")
    lats = np.asarray(ds[latdim].values, float)
    lons = np.asarray(ds[londim].values, float)
    li, lw = _axis_weights(path, lats, lat, "latitude")
    # longitudes as east of the site, in [-180, 180): a grid in 0..360 or -180..180, or one across
    # the meridian its numbers wrap at (359.5, ..., 0.5), is then one straight axis through 0
    east_of_site = (lons - lon + 180.0) % 360.0 - 180.0
    try:
        oi, ow = _axis_weights(path, east_of_site, 0.0, "longitude")
    except FormatError:  # (the grid's extent about its own middle, in -180..180)
        mid = math.degrees(math.atan2(np.sin(np.radians(lons)).mean(), np.cos(np.radians(lons)).mean()))
        about = (lons - mid + 180.0) % 360.0 - 180.0
        west, east = (float((mid + d + 180.0) % 360.0 - 180.0) for d in (about.min(), about.max()))
        raise FormatError(str(path), None, f"the site's longitude {lon:g} deg is outside the grid, "
                          f"which covers {west:g} to {east:g} deg") from None
    member_dim = "number" if "number" in dims else None
    order = [tdim, *([member_dim] if member_dim else []), ldim, latdim, londim]

    def field(key: str) -> np.ndarray:
        da = ds[var[key]]
        lacking = [d for d in order if d not in da.dims]
        if lacking:
            raise FormatError(str(path), None, f"variable {var[key]} lacks the dimension(s) "
                              f"{', '.join(lacking)} that {var['t']} has (dimensions: "
                              f"{', '.join(da.dims) or 'none'})")
        extra = [d for d in da.dims if d not in order]
        da = da.isel({d: 0 for d in extra}).transpose(*order)
        block = np.asarray(da.isel({latdim: li, londim: oi}).values, float)
        if member_dim is None:
            block = block[:, None]
        return np.einsum("tmlab,a,b->tml", block, np.array(lw), np.array(ow))

    def si(key: str) -> np.ndarray:
        return _to_si(path, ds, key, var[key], field(key))

    u, v, t = si("u"), si("v"), si("t")
    h_geo = si("z") if var["z"] is not None else si("gh")  # geopotential height (gpm)
    rh = si("r") if var["r"] is not None else np.full(t.shape, np.nan)
    levels = np.asarray(ds[ldim].values, float)
    units = str(ds[ldim].attrs.get("units", "")).strip()
    level_pa = levels if units == "Pa" or (not units and levels.max() > 2000.0) else levels * 100.0
    times = _times(path, tdim, np.asarray(ds[tdim].values))
    sort_t = np.argsort(times)
    sort_l = np.argsort(-level_pa)  # bottom (highest pressure) first
    members = np.arange(ds.sizes[member_dim] if member_dim else 1)  # file order, 0 = control

    def arrange(a):
        return np.ascontiguousarray(a[sort_t][:, :, sort_l])

    shape = t.shape
    pressure = np.broadcast_to(level_pa[sort_l], shape).copy()
    if not np.any(np.isfinite(t)):
        raise FormatError(str(path), None, "has no temperature value at the site")
    return Forecast(
        times=times[sort_t], members=members, height_m=atmosphere.geometric_height_m(arrange(h_geo)),
        pressure_pa=pressure, temperature_k=arrange(t), relative_humidity=arrange(rh),
        wind_east_mps=arrange(u), wind_north_mps=arrange(v), source=str(path),
        latitude_deg=lat, longitude_deg=lon if math.isfinite(lon) else math.nan,
    )
