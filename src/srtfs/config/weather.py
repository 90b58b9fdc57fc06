"""Weather files named by a config, read at load time: wind levels and forecasts.

``cfg.wind.levels_data`` (:class:`LevelsData`, heights above the pad) is resolved from
``wind.levels``; today's engine flies it as an equivalent ``wind.table`` (the per-level
turbulence intensity is for the per-flight kernel). ``cfg.atmosphere.forecast_data`` is the
whole :class:`srtfs.formats.Forecast`; for one launch time and one member its profile is also
``cfg.atmosphere.sounding_data``, which the engine flies like a sounding. Notes for the user
(keys that are read but unused) go to ``cfg.notes``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from srtfs.config.messages import naming as _naming
from srtfs.errors import ConfigError, FormatError


@dataclass(frozen=True, eq=False)
class LevelsData:
    """Multi-level wind, heights above the pad (MSL levels less the site elevation)."""

    height_agl_m: np.ndarray  # (P,) strictly increasing
    speed_mps: np.ndarray  # (P,)
    direction_deg: np.ndarray  # (P,) where the wind blows from, clockwise from north
    turbulence_intensity: np.ndarray  # (P,) sigma/U at each level
    source: str


def _levels(cfg, source: str | None) -> LevelsData:
    spec, wind = cfg.wind.levels, cfg.wind
    if isinstance(spec.table, str):
        from srtfs.formats.winds import read_wind_levels

        lv = _naming("wind.levels.table", source, lambda: read_wind_levels(spec.table))
        rows = np.column_stack([lv.altitude_m, lv.speed_mps, lv.direction_deg,
                                lv.turbulence_intensity])
        where = spec.table
    else:
        rows = np.array([[*r[:3], r[3] if len(r) > 3 else wind.turbulence_intensity]
                         for r in spec.table], dtype=float)
        where = f"{source or '<config>'}: wind.levels.table"
    offset = cfg.site.elevation if spec.reference == "msl" else 0.0
    arrays = [rows[:, 0] - offset, rows[:, 1], rows[:, 2] % 360.0, rows[:, 3]]
    for a in arrays:
        a.setflags(write=False)
    return LevelsData(*arrays, source=where)


def attach_levels(cfg, source: str | None) -> None:
    """Resolve ``wind.levels`` and let today's engine fly it as a table profile."""
    wind = cfg.wind
    if wind.levels is None:
        return
    data = _levels(cfg, source)
    wind._levels_data = data
    if data.height_agl_m.size and float(data.height_agl_m.max()) < 0.0:
        cfg._notes.append(f"wind.levels: every level lies below the pad (site.elevation "
                          f"{cfg.site.elevation:g} m MSL): the highest, {float(data.speed_mps[-1]):g} m/s, "
                          "blows at every height")
    wind._given = {"profile": wind.profile, "table": None,
                   "turbulence_intensity": wind.turbulence_intensity}
    wind.profile = "table"
    wind.table = [tuple(float(x) for x in row) for row in
                  zip(data.height_agl_m, data.speed_mps, data.direction_deg, strict=True)]
    # the kernel flies each level's own intensity (flight.build_vehicle: a 4-row wind table)


def _check_time(fc, text: str, file: str, source: str | None) -> None:
    if not fc.covers(text):
        raise ConfigError(source, "atmosphere.time", f"{text} is outside {file}, whose hours run "
                          f"from {fc.time_range_text()}")


def other_model(read, path: str, model: str):
    """``read()``; a FormatError of a file that is the other kind of weather file (a sounding
    given as a forecast, a forecast as a sounding) says which ``atmosphere.model`` reads it."""
    from srtfs.formats.forecast import looks_like_forecast, looks_like_sounding

    try:
        return read()
    except FormatError as exc:
        if model == "forecast" and looks_like_sounding(path):
            hint = "it reads as a sounding: set atmosphere.model: sounding"
        elif model == "sounding" and looks_like_forecast(path):
            hint = ("it looks like a forecast (Open-Meteo JSON or netCDF): give it as atmosphere.file "
                    "with atmosphere.model: forecast")
        else:
            raise
        raise FormatError(exc.path, exc.line, f"{exc.message}; {hint}") from None


def attach_forecast(cfg, source: str | None, previous=None) -> None:
    """Read ``atmosphere.file``; check times and member; the single-profile sounding."""
    atm = cfg.atmosphere
    if atm.model != "forecast":
        return
    prev = previous.atmosphere if previous is not None else None
    if prev is not None and prev.file == atm.file and prev.forecast_data is not None \
            and (previous.site.latitude, previous.site.longitude) == (cfg.site.latitude,
                                                                      cfg.site.longitude):
        fc = prev.forecast_data
    else:
        from srtfs.formats.forecast import read_forecast

        fc = _naming("atmosphere.file", source, lambda: other_model(lambda: read_forecast(
            atm.file, cfg.site.latitude, cfg.site.longitude), atm.file, "forecast"))
    atm._forecast_data = fc
    if atm.time is None:
        if fc.times.size != 1:
            raise ConfigError(source, "atmosphere.time", f"required: {atm.file} has hours from "
                              f"{fc.time_range_text()} (give one UTC time or [start, end])")
        from srtfs.formats.forecast import format_time

        atm.time = format_time(fc.times[0])
    for text in atm.time if isinstance(atm.time, list) else [atm.time]:
        _check_time(fc, text, atm.file, source)
    if atm.member != "all" and int(atm.member) not in set(fc.members.tolist()):
        raise ConfigError(source, "atmosphere.member", f"{atm.file} has members "
                          f"{int(fc.members[0])}..{int(fc.members[-1])}, not {atm.member}")
    if not atm.per_flight_weather:
        member = 0 if atm.member == "all" else int(atm.member)
        atm._sounding_data = _naming("atmosphere.file", source,
                                     lambda: fc.profile(atm.time, member))


# the wind keys each profile reads beyond turbulence_intensity (core.wind.mean_wind_enu)
PROFILE_KEYS = {"constant": ("speed", "direction"),
                "power_law": ("speed", "direction", "reference_height", "exponent"),
                "log_law": ("speed", "direction", "reference_height", "roughness_length"),
                "table": ()}


def _profile_notes(cfg) -> None:
    """Wind keys written in the config that its profile does not read (an exponent under the
    log law, a roughness length under the power law, a speed beside a table or levels)."""
    wind = cfg.wind
    profile = wind.profile if wind.levels is None else "table"
    written = {"speed", "direction", "reference_height", "exponent", "roughness_length"} & wind.written
    unused = sorted(k for k in written if k not in PROFILE_KEYS[profile])
    if unused:
        what = "wind.levels" if wind.levels is not None else f"profile {profile}"
        cfg._notes.append(f"wind: {', '.join(f'wind.{k}' for k in unused)} unused by {what}")


def weather_notes(cfg) -> None:
    """Say once which wind and site keys a sounding, a forecast or the wind profile leaves unused."""
    wind, atm = cfg.wind, cfg.atmosphere
    if atm.model not in ("sounding", "forecast"):
        _profile_notes(cfg)
        return
    given = {"speed", "direction", "profile", "reference_height", "exponent", "roughness_length",
             "table", "levels"} & wind.written  # (as written, defaults too)
    file = atm.sounding or atm.file
    if given:
        cfg._notes.append(
            f"wind: {', '.join(f'wind.{k}' for k in sorted(given))} unused: the winds come from "
            f"{file}; wind.turbulence_intensity still applies"
        )
    site = cfg.site
    air = [k for k in ("temperature", "pressure") if getattr(site, k) is not None]
    air += ["relative_humidity"] if site.relative_humidity != 0.0 else []
    if air:
        cfg._notes.append(f"site: {', '.join(f'site.{k}' for k in air)} unused: the air's temperature, "
                          f"pressure and humidity come from {file}")


def attach_weather(cfg, source: str | None, previous=None) -> None:
    """Everything weather for the loader (FormatError and ConfigError pass to the caller)."""
    cfg._notes = []
    weather_notes(cfg)
    attach_levels(cfg, source)
    attach_forecast(cfg, source, previous)
    _high_weather_note(cfg)


HIGH_WEATHER_M = 100.0  # a weather file's lowest level this far above the pad is noted


def _high_weather_note(cfg) -> None:
    """A sounding or forecast whose lowest level lies well above the pad: the air and wind
    below it, the flight's first metres, are extrapolated from that level."""
    atm = cfg.atmosphere
    fc, snd = atm.forecast_data, atm.sounding_data
    if fc is not None:
        heights = np.asarray(fc.height_m, float)
        lowest = float(np.nanmin(heights)) if np.isfinite(heights).any() else math.nan
        if fc.surface is not None and np.isfinite(np.asarray(fc.surface.pressure_pa, float)).any():
            lowest = float(fc.surface.elevation_m)  # (the levels below its ground are dropped)
    elif snd is not None:
        lowest = float(np.asarray(snd.height_m, float)[0])
    else:
        return
    gap = lowest - cfg.site.elevation
    if gap > HIGH_WEATHER_M:
        cfg._notes.append(f"atmosphere: the lowest level of {atm.sounding or atm.file} lies {gap:.0f} m above "
                          f"the pad (at {lowest:.0f} m, the pad at {cfg.site.elevation:g} m): the air and wind "
                          "below it are extrapolated from it")
