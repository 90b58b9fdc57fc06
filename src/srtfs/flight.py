"""From a validated config (plus per-flight values) to the arrays the flight engine needs.

``build_vehicle(cfg)`` gives the tables every flight shares; ``build_params(cfg, n, values)``
gives one value per flight for each parameter, taking a dispersed dotted path's (N,) array from
``values`` where there is one and the config's nominal value otherwise.
"""

from __future__ import annotations

import numpy as np

from srtfs.config import Config
from srtfs.config.paths import nominal as nominal_of
from srtfs.core import atmosphere, propulsion
from srtfs.core.engine import Settings
from srtfs.core.vehicle import FlightParams, Vehicle, broadcast_params
from srtfs.core.wind import wind_components
from srtfs.errors import ConfigError

# Dotted config paths the engine reads per flight (what can be dispersed).
SITE = ("site.latitude", "site.elevation", "site.temperature", "site.pressure", "site.relative_humidity")
LAUNCH = ("launch.rail_length", "launch.elevation", "launch.azimuth")
WIND = ("wind.speed", "wind.direction", "wind.reference_height", "wind.exponent",
        "wind.roughness_length", "wind.turbulence_intensity")
KNOBS = ("motor.thrust_scale", "motor.burn_time_scale", "rocket.aerodynamics.cd_scale",
         "rocket.aerodynamics.cn_scale", "atmosphere.density_scale", "atmosphere.temperature_offset")
STAGE_KNOBS = KNOBS[:4]  # a stage's own: its motor's thrust and burn time, its tables' CD and CN
ROCKET = ("rocket.diameter", "rocket.dry_mass", "rocket.dry_cg", "rocket.dry_pitch_inertia",
          "rocket.aerodynamics.cd")
MOTOR = ("motor.position", "motor.propellant_mass", "motor.propellant_cg", "motor.diameter",
         "motor.length", "motor.oxidizer.mass", "motor.oxidizer.cg", "motor.fuel.mass", "motor.fuel.cg")
DEVICE_FIELDS = ("cd_area", "delay", "altitude", "time", "inflation_time")  # dispersible per flight


def stage_config(cfg: Config, stage) -> Config:
    """The config as if the stage were the whole rocket (its rocket, motor and recovery)."""
    return cfg.model_copy(update={"rocket": stage.rocket, "motor": stage.motor,
                                  "recovery": list(stage.recovery or [])})


def per_flight_paths(cfg: Config) -> list[str]:
    """Every dotted path ``build_params`` takes per flight for this config (with ``stages:``,
    a stage's own as ``stages.<name>.<path>``)."""
    if cfg.rocket is None and getattr(cfg, "stages", None):
        paths = list(SITE + LAUNCH + WIND + KNOBS)
        for st in cfg.stages:  # (a stage's knobs scale its own motor and its stack's tables)
            for path in _vehicle_paths(stage_config(cfg, st)) + list(STAGE_KNOBS):
                paths.append(path if path.startswith("recovery.") else f"stages.{st.name}.{path}")
        return paths
    return list(SITE + LAUNCH + WIND + KNOBS) + _vehicle_paths(cfg)


def _vehicle_paths(cfg: Config) -> list[str]:
    paths = list(ROCKET[:4])
    if cfg.rocket.aerodynamics.cd is not None:
        paths.append("rocket.aerodynamics.cd")
    paths += ["motor.position"]
    if cfg.motor.type == "hybrid":
        paths += list(MOTOR[5:])
    else:
        paths += list(MOTOR[1:5])
    for dev in cfg.recovery:
        paths += [f"recovery.{dev.name}.{f}" for f in DEVICE_FIELDS]
    return paths


def check_dispersible(cfg: Config, paths) -> None:
    """A clear error for a dispersion/noise target the engine cannot vary per flight."""
    allowed = set(per_flight_paths(cfg))
    for path in paths:
        if path not in allowed:
            why = ("it only places the pad on the map (gravity follows the latitude)"
                   if path == "site.longitude" else "it feeds tables every flight shares")
            raise ConfigError(cfg.source_name, f"uncertainty.dispersions.{path}",
                              f"cannot vary per flight ({why}); vary it with `srtfs sweep --vary` instead")


def _cum(table):
    if table is None:
        return None
    t, q = (np.asarray(a, float) for a in table)
    return t, q, propulsion.cumulative_impulse(t, q)


def _profiles(cfg: Config, profiles):
    """(soundings, per-flight index) a batch flies: the given per-flight profiles, else the
    config's one sounding (or forecast profile) for every flight, else None."""
    if profiles is not None:
        return profiles
    snd = cfg.atmosphere.sounding_data
    return None if snd is None else ([snd], None)


def _profile_wind(snd, elevation_m: float) -> np.ndarray:
    """A sounding's winds as a (4, P) table from the pad up: height, speed, direction, intensity
    (NaN: the wind section's turbulence intensity applies). Levels below the pad are left out;
    where one lies below and one above, the pad gets the wind interpolated between them (per
    component, as the flight interpolates between levels), so the lowest level above the pad
    does not blow unchanged down to the ground."""
    z = np.asarray(snd.height_m, float) - elevation_m
    speed, direction = np.asarray(snd.wind_speed_mps, float), np.asarray(snd.wind_direction_deg, float)
    below, above = np.flatnonzero(z < 0.0), np.flatnonzero(z >= 0.0)
    if below.size and above.size and z[above].min() > 0.0:
        lo, hi = below[np.argmax(z[below])], above[np.argmin(z[above])]
        east, north = wind_components(speed[[lo, hi]], direction[[lo, hi]])
        w = -z[lo] / (z[hi] - z[lo])
        e0, n0 = east[0] + w * (east[1] - east[0]), north[0] + w * (north[1] - north[0])
        z, speed = np.append(z, 0.0), np.append(speed, np.hypot(e0, n0))
        direction = np.append(direction, np.degrees(np.arctan2(-e0, -n0)) % 360.0)
    table = np.array([z, speed, direction, np.full(z.size, np.nan)])
    table = table[:, np.argsort(table[0], kind="stable")]
    return table[:, table[0] >= 0.0] if np.sum(table[0] >= 0.0) >= 2 else table


def _padded(tables: list[np.ndarray]) -> np.ndarray:
    """(K, R, P) from tables (R, P_k): each padded past its end by repeating its last column."""
    width = max(t.shape[1] for t in tables)
    return np.array([np.concatenate([t, np.repeat(t[:, -1:], width - t.shape[1], axis=1)], axis=1)
                     for t in tables])


def build_vehicle(cfg: Config, profiles=None) -> Vehicle:
    """The tables shared by every flight of the config (``profiles``: (soundings, per-flight
    index) when the flights fly their own weather profiles)."""
    motor, tables = cfg.motor.data, cfg.rocket.aerodynamics.tables
    t = np.asarray(motor.time_s, float)
    f = np.asarray(motor.thrust_n, float)
    wind_profile, wind_table, wind_tables = cfg.wind.profile, None, None
    chosen = _profiles(cfg, profiles)
    levels = cfg.wind.levels_data
    if chosen is not None:
        wind_profile = "table"
        wind_tables = _padded([_profile_wind(s, cfg.site.elevation) for s in chosen[0]])
    elif levels is not None:  # multi-level wind: each level its own turbulence intensity
        wind_table = np.array([levels.height_agl_m, levels.speed_mps, levels.direction_deg,
                               levels.turbulence_intensity], float)
    elif cfg.wind.table:
        wind_table = np.asarray(cfg.wind.table, float).T
    kind = cfg.motor.type
    ox = _cum(cfg.motor.oxidizer.flow_data) if kind == "hybrid" else None
    fu = _cum(cfg.motor.fuel.flow_data) if kind == "hybrid" else None
    return Vehicle(
        motor_time_s=t, motor_thrust_n=f, motor_cum_impulse_ns=propulsion.cumulative_impulse(t, f),
        motor_kind=kind, aero_mach=np.asarray(tables.mach, float),
        aero_alpha_deg=np.asarray(tables.alpha_deg, float),
        cd_power_off=np.asarray(tables.cd_power_off, float), cd_power_on=np.asarray(tables.cd_power_on, float),
        cn_alpha_per_rad=np.asarray(tables.cn_alpha_per_rad, float), cp_m=np.asarray(tables.cp_m, float),
        damping=tables.damping, wind_profile=wind_profile, wind_table=wind_table, wind_tables=wind_tables,
        device_names=tuple(d.name for d in cfg.recovery), device_triggers=tuple(d.deploy for d in cfg.recovery),
        device_cd_areas_m2=tuple(float(d.cd_area) for d in cfg.recovery), oxidizer_flow=ox, fuel_flow=fu,
    )


def _sounding_layers(snd) -> np.ndarray:
    """A sounding's layers (4, L): geopotential base heights, lapse rates, base T and p."""
    h = atmosphere.geopotential_height_m(np.asarray(snd.height_m, float))
    t = np.asarray(snd.temperature_k, float)
    lapse = np.append(np.diff(t) / np.diff(h), 0.0)
    return np.array([h, lapse, t, np.asarray(snd.pressure_pa, float)])


def _profile_atmosphere(soundings, index, elevation_m):
    """Per-flight layers and the site's T, p and relative humidity from each flight's profile."""
    tables = [_sounding_layers(s) for s in soundings]
    width = max(t.shape[1] for t in tables)
    packed = np.array([np.concatenate([t, np.tile(np.array([[np.inf], [0.0], [t[2, -1]], [t[3, -1]]]),
                                                  width - t.shape[1])], axis=1) for t in tables])
    site = []
    for snd, tab in zip(soundings, tables, strict=True):
        lay = atmosphere.Layers(*tab)
        t_site, p_site, _, _ = atmosphere.layered_atmosphere(np.mean(elevation_m), lay)
        dew = np.interp(np.mean(elevation_m), snd.height_m, snd.dewpoint_k)
        rh = 0.0 if not np.isfinite(dew) else atmosphere.saturation_vapour_pressure_pa(dew) / \
            atmosphere.saturation_vapour_pressure_pa(t_site)
        site.append((float(t_site), float(p_site), float(rh)))
    site = np.array(site)[index]
    rows = packed[index]  # (N, 4, L)
    layers = atmosphere.Layers(rows[:, 0].T, rows[:, 1].T, rows[:, 2].T, rows[:, 3].T)
    return layers, site[:, 0], site[:, 1], site[:, 2]


def build_params(cfg: Config, n: int, values: dict[str, np.ndarray] | None = None,
                 profiles=None) -> FlightParams:
    """Per-flight parameters: ``values[path]`` (N,) where given, the config's value elsewhere
    (``profiles``: (soundings, per-flight index) when the flights fly their own weather)."""
    values = values or {}

    def v(path, default=None):
        if path in values:
            return np.asarray(values[path], float)
        nominal = nominal_of(cfg, path)
        return default if nominal is None else nominal

    elev = v("site.elevation", 0.0)
    chosen = _profiles(cfg, profiles)
    wind_index = 0.0
    if chosen is not None:
        soundings, index = chosen
        index = np.zeros(n, np.int64) if index is None else np.asarray(index, np.int64)
        layers, t_site, p_site, rh = _profile_atmosphere(soundings, index, elev)
        wind_index = index.astype(float)
    else:
        layers = atmosphere.site_layers(elev, v("site.temperature"), v("site.pressure"))
        t_site, p_site, _, _ = atmosphere.layered_atmosphere(elev, layers)
        rh = v("site.relative_humidity", 0.0)
    mixing = atmosphere.mixing_ratio_from_rh(t_site, p_site, rh) if np.any(np.asarray(rh) > 0) else 0.0
    boils = ~(np.asarray(mixing, float) >= 0.0) | ~np.isfinite(mixing)
    if np.any(boils):  # (a draw, or a sounding's surface, beyond boiling: Site refuses the nominal)
        t, p, h, boils = np.broadcast_arrays(t_site, p_site, rh, boils)
        k = int(np.flatnonzero(boils)[0])
        raise ConfigError(cfg.source_name, "site.relative_humidity",
                          f"a flight's air at the pad: {atmosphere.boiling(t.flat[k], p.flat[k], h.flat[k])}; "
                          "narrow the temperature or humidity dispersion")

    diameter = v("rocket.diameter")
    cd_scale = v("rocket.aerodynamics.cd_scale", 1.0)
    if "rocket.aerodynamics.cd" in values:  # a dispersed constant CD scales the shared table
        cd_scale = cd_scale * values["rocket.aerodynamics.cd"] / cfg.rocket.aerodynamics.cd
    motor = cfg.motor
    position = v("motor.position")
    hybrid = motor.type == "hybrid"
    if hybrid:
        prop_mass, prop_cg, radius, length = 0.0, 0.0, 0.0, 0.0
        ox_m, ox_cg = v("motor.oxidizer.mass"), v("motor.oxidizer.cg")
        fu_m, fu_cg = v("motor.fuel.mass"), v("motor.fuel.cg")
    else:
        ox_m = ox_cg = fu_m = fu_cg = 0.0
        prop_mass = v("motor.propellant_mass")
        prop_cg = v("motor.propellant_cg")
        if "motor.position" in values and "motor.propellant_cg" not in values and motor.propellant_cg is None:
            prop_cg = prop_cg + (position - motor.position)  # the grain moves with the motor
        # grain outer radius ~ 90 % of the case radius; an inline curve without motor.diameter
        # takes the body diameter, without motor.length the grain's inertia has no length term
        radius = 0.45 * v("motor.diameter", diameter)
        length = v("motor.length", 0.0)
    devs = cfg.recovery

    def dev(field, default):
        rows = [v(f"recovery.{d.name}.{field}", default) for d in devs]
        rows = [np.broadcast_to(np.asarray(default if r is None else r, float), (n,)) for r in rows]
        return np.array(rows).reshape(len(devs), n)

    return broadcast_params(
        n,
        ref_area_m2=np.pi * diameter**2 / 4.0, dry_mass_kg=v("rocket.dry_mass"), dry_cg_m=v("rocket.dry_cg"),
        dry_inertia_kgm2=v("rocket.dry_pitch_inertia"), propellant_mass_kg=prop_mass,
        propellant_cg_m=prop_cg, grain_radius_m=radius, grain_length_m=length,
        oxidizer_mass_kg=ox_m, oxidizer_cg_m=ox_cg, fuel_mass_kg=fu_m, fuel_cg_m=fu_cg,
        nozzle_x_m=position, thrust_scale=v("motor.thrust_scale", 1.0),
        burn_time_scale=v("motor.burn_time_scale", 1.0), cd_scale=cd_scale,
        cn_scale=v("rocket.aerodynamics.cn_scale", 1.0), density_scale=v("atmosphere.density_scale", 1.0),
        temperature_offset_k=v("atmosphere.temperature_offset", 0.0),
        rail_length_m=v("launch.rail_length"), elevation_rad=np.radians(v("launch.elevation")),
        azimuth_rad=np.radians(v("launch.azimuth")), latitude_deg=v("site.latitude"),
        site_elevation_m=elev, layers=layers, mixing_ratio=mixing,
        wind_speed_mps=v("wind.speed", 0.0), wind_direction_deg=v("wind.direction", 0.0),
        wind_reference_height_m=v("wind.reference_height", 10.0), wind_exponent=v("wind.exponent", 1 / 7),
        wind_roughness_m=v("wind.roughness_length", 0.03),
        turbulence_intensity=v("wind.turbulence_intensity", 0.0),
        cd_area_m2=dev("cd_area", 0.0), deploy_delay_s=dev("delay", 0.0),
        deploy_altitude_m=dev("altitude", np.nan), deploy_time_s=dev("time", np.inf),
        inflation_time_s=dev("inflation_time", 0.0), device_failed=dev("failed", 0.0),
        wind_table_index=wind_index,
    )


def build_settings(cfg: Config) -> Settings:
    s = cfg.simulation
    return Settings(dt_s=s.dt, descent_dt_s=s.descent_dt, output_dt_s=s.output_dt, max_time_s=s.max_time,
                    adaptive=s.integrator == "rkf45-adaptive", rtol=s.rtol, atol=s.atol, model=s.model)
