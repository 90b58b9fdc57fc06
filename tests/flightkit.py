"""Build engine inputs directly (no config file): for analytic and invariant tests of the core."""

from __future__ import annotations

import functools

import numpy as np

from srtfs.core import atmosphere, propulsion
from srtfs.core.engine import Settings, fly
from srtfs.core.rng import flight_keys
from srtfs.core.vehicle import Vehicle, broadcast_params


def vehicle(thrust=((0.0, 0.0), (0.05, 2000.0), (3.0, 2000.0), (3.1, 0.0)), cd=0.45, cn_alpha=10.0,
            cp=2.6, devices=(), wind_profile="power_law", damping=None):
    t = np.array([p[0] for p in thrust], float)
    f = np.array([p[1] for p in thrust], float)
    mach = np.array([0.0, 5.0])
    col = lambda v: np.full((2, 1), float(v))  # noqa: E731
    return Vehicle(
        motor_time_s=t, motor_thrust_n=f, motor_cum_impulse_ns=propulsion.cumulative_impulse(t, f),
        motor_kind="solid", aero_mach=mach, aero_alpha_deg=np.array([0.0]),
        cd_power_off=col(cd), cd_power_on=col(cd), cn_alpha_per_rad=col(cn_alpha), cp_m=col(cp),
        damping=damping, wind_profile=wind_profile, wind_table=None,
        device_names=tuple(d[0] for d in devices), device_triggers=tuple(d[1] for d in devices),
    )


def params(n=1, devices=(), layers=None, **over):
    base = dict(
        ref_area_m2=np.pi * 0.1524**2 / 4, dry_mass_kg=20.0, dry_cg_m=1.9, dry_inertia_kgm2=18.0,
        propellant_mass_kg=3.0, propellant_cg_m=2.7, grain_radius_m=0.04, grain_length_m=0.7,
        oxidizer_mass_kg=0.0, oxidizer_cg_m=0.0, fuel_mass_kg=0.0, fuel_cg_m=0.0, nozzle_x_m=3.2,
        thrust_scale=1.0, burn_time_scale=1.0, cd_scale=1.0, cn_scale=1.0, density_scale=1.0,
        temperature_offset_k=0.0, rail_length_m=5.0, elevation_rad=np.radians(85.0),
        azimuth_rad=np.radians(90.0), latitude_deg=32.99, site_elevation_m=1400.0,
        layers=layers if layers is not None else atmosphere.site_layers(1400.0),
        mixing_ratio=0.0, wind_speed_mps=0.0, wind_direction_deg=270.0, wind_reference_height_m=10.0,
        wind_exponent=1 / 7, wind_roughness_m=0.03, turbulence_intensity=0.0,
        cd_area_m2=[d[2] for d in devices], deploy_delay_s=[d[3] for d in devices],
        deploy_altitude_m=[d[4] for d in devices], deploy_time_s=[d[5] for d in devices],
        inflation_time_s=[0.0 for _ in devices],
    )
    base.update(over)
    return broadcast_params(n, **base)


def run(n=1, devices=(), settings=None, seed=1, noise=(), kept=None, veh_kw=None, **over):
    """devices: (name, trigger, cd_area, delay, altitude, time) tuples."""
    veh = vehicle(devices=devices, **(veh_kw or {}))
    p = params(n, devices=devices, **over)
    return fly(veh, p, settings or Settings(), flight_keys(seed, np.arange(n)), noise,
               np.arange(n) if kept is None else kept)


# -- shared scenarios for the engine tests ------------------------------------------------------
# A short hop (6 in airframe, 8 kg dry, 400 N for 0.6 s, CD 0.5; 2 m rail at 85°): apogee
# ≈ 28 m after ≈ 2.7 s, so the fine-step runs the convergence tests need stay affordable.
HOP_VEHICLE = dict(thrust=((0.0, 0.0), (0.05, 400.0), (0.55, 400.0), (0.6, 0.0)), cd=0.5)
HOP_PARAMS = dict(dry_mass_kg=8.0, propellant_mass_kg=0.4, rail_length_m=2.0)
# drogue at apogee + 0.2 s; main at an altitude AGL on the way down (per flight)
HOP_DEVICES = (("drogue", "apogee", 0.3, 0.2, 0.0, 0.0), ("main", "altitude", 2.0, 0.0, 15.0, 0.0))


def step_thrust(thrust_n, burn_s, cutoff_s=1e-3):
    """Constant thrust from t = 0 to burn_s, then a linear cut-off to zero over cutoff_s."""
    return ((0.0, thrust_n), (burn_s, thrust_n), (burn_s + cutoff_s, 0.0))


@functools.lru_cache(maxsize=8)
def hop_flights(dt_s=0.01, descent_dt_s=0.05, main_altitudes_m=(15.0,)):
    """The hop with drogue and main, one flight per main altitude, wind 4 m/s from the west
    with 10 % turbulence; cached, so the test files that compare step sizes share the runs."""
    n = len(main_altitudes_m)
    deploy_altitude = np.array([np.zeros(n), np.asarray(main_altitudes_m, float)])
    return run(n, devices=HOP_DEVICES, settings=Settings(dt_s=dt_s, descent_dt_s=descent_dt_s),
               veh_kw=HOP_VEHICLE, wind_speed_mps=4.0, turbulence_intensity=0.1,
               deploy_altitude_m=deploy_altitude, **HOP_PARAMS)


def hermite_at(t_grid, value, slope, t):
    """Cubic Hermite interpolation of sampled (value, slope) pairs at time t (grid uniform)."""
    j = int(np.searchsorted(t_grid, t) - 1)
    h = t_grid[j + 1] - t_grid[j]
    s = (t - t_grid[j]) / h
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * value[j] + h10 * h * slope[j] + h01 * value[j + 1] + h11 * h * slope[j + 1]


# -- a two-stage stack: booster, sustainer and the separated booster as three configurations ----
BOOSTER_N, BOOSTER_S, BOOSTER_DRY_KG, BOOSTER_PROP_KG = 2000.0, 2.0, 10.0, 2.0
SUSTAINER_N, SUSTAINER_S, SUSTAINER_DRY_KG, SUSTAINER_PROP_KG = 800.0, 3.0, 8.0, 1.5
# 2.001 s burn (with its 1 ms cut-off) + 0.999 s: the sustainer ignites at 3.5 s, so its thrust
# curve's knots fall on step ends, as the booster's do (a knot inside a step costs accuracy)
SEPARATION_DELAY_S, IGNITION_DELAY_S = 0.999, 0.5


def two_stage(n=1, settings=None, seed=1, body="sustainer", cd=0.0, remake=None, **over):
    """A vertical two-stage flight (drag-free by default): configuration 0 the stack (the
    booster's motor burning, the sustainer's unburnt propellant carried as dry mass), 1 the
    sustainer (its motor ignites IGNITION_DELAY_S after separation), 2 the separated booster (a
    point mass); separation SEPARATION_DELAY_S after the booster's burnout. ``remake``: a function
    of the three vehicles returning the three to fly."""
    from srtfs.core.phases import SEP_BURNOUT

    booster = vehicle(thrust=step_thrust(BOOSTER_N, BOOSTER_S), cd=cd)
    sustainer = vehicle(thrust=step_thrust(SUSTAINER_N, SUSTAINER_S), cd=cd)
    base = dict(elevation_rad=np.pi / 2, **over)
    stack = params(n, dry_mass_kg=BOOSTER_DRY_KG + SUSTAINER_DRY_KG + SUSTAINER_PROP_KG,
                   propellant_mass_kg=BOOSTER_PROP_KG, config_index=0.0, separation_trigger=float(SEP_BURNOUT),
                   separation_delay_s=SEPARATION_DELAY_S, **base)
    upper = params(n, dry_mass_kg=SUSTAINER_DRY_KG, propellant_mass_kg=SUSTAINER_PROP_KG, config_index=1.0,
                   ignition_delay_s=IGNITION_DELAY_S, **base)
    lower = params(n, dry_mass_kg=BOOSTER_DRY_KG, propellant_mass_kg=BOOSTER_PROP_KG, config_index=2.0,
                   point_mass=1.0, tumble_cd_area_m2=cd * np.pi * 0.1524**2 / 4, **base)
    segments = [stack, upper if body == "sustainer" else lower]
    vehicles = [booster, sustainer, booster] if remake is None else remake([booster, sustainer, booster])
    return fly(vehicles, segments, settings or Settings(), flight_keys(seed, np.arange(n)), (), np.arange(n))
