"""Flight events and status codes of the engine: where they happen and what they record.

Expected values are closed forms (constant acceleration along a rail, s = a t²/2; a thrust
rising linearly, s = k (t − t0)³/6; free fall near apogee, z = z_a − g (t − t_a)²/2) or the
rules of the trigger (apogee + delay, altitude on the way down, time), PHYSICS.md §1–2.
"""

from __future__ import annotations

import numpy as np
import pytest

import flightkit
from srtfs.core import gravity
from srtfs.core.engine import Settings

LAT_DEG, SITE_M = 32.99, 1400.0  # flightkit's site
G_PAD = float(gravity.gravity_mps2(LAT_DEG, SITE_M))
VACUUM = dict(density_scale=1e-12, propellant_mass_kg=0.0)  # no drag, constant mass
HOP = dict(veh_kw=flightkit.HOP_VEHICLE, **flightkit.HOP_PARAMS)
SWITCHING_EVENTS = ("rail_exit_time_s", "burnout_time_s", "apogee_time_s", "drogue_time_s",
                    "main_time_s", "landing_time_s")


def _grid(res, var, i=0):
    v = res.trajectories[var][i].astype(float)
    return np.arange(v.size) * 0.1, v  # Settings() default output_dt = 0.1 s


# -- independence of the step size --------------------------------------------------------------
def test_event_times_independent_of_step_size():
    # PHYSICS.md §2: events are located inside the step to better than 1 ms, so dt = 0.01 s /
    # descent_dt = 0.05 s and dt = 0.001 s / descent_dt = 0.005 s give the same times.
    coarse, fine = flightkit.hop_flights(), flightkit.hop_flights(0.001, 0.005)
    for name in SWITCHING_EVENTS:
        assert np.all(np.isfinite(coarse.events[name])), name
        np.testing.assert_allclose(coarse.events[name], fine.events[name], rtol=0, atol=1e-3,
                                   err_msg=name)


# -- the rail ---------------------------------------------------------------------------------
def test_rail_exit_speed_constant_thrust_no_drag():
    # Constant thrust F, constant mass m, rail at elevation e, no drag: a = F/m − g sin e along
    # the rail, exit after L at t = sqrt(2 L / a) with v = sqrt(2 a L).
    force, mass, elev, rail = 1000.0, 20.0, np.radians(80.0), 5.0
    res = flightkit.run(1, settings=Settings(max_time_s=1.0),
                        veh_kw=dict(thrust=flightkit.step_thrust(force, 3.0)),
                        dry_mass_kg=mass, elevation_rad=elev, rail_length_m=rail, **VACUUM)
    a = force / mass - G_PAD * np.sin(elev)
    np.testing.assert_allclose(res.events["rail_exit_speed_mps"][0], np.sqrt(2 * a * rail),
                               rtol=1e-5)
    np.testing.assert_allclose(res.events["rail_exit_time_s"][0], np.sqrt(2 * rail / a),
                               rtol=0, atol=1e-5)


SLOW_RISE = dict(mass=10.0, elev=np.radians(85.0), rail=5.0, f_max=400.0, t_rise=2.0)


def test_no_sliding_back_while_thrust_below_weight():
    # F = F_max t / T rises from zero: the rocket rests on the rail until F = m g sin e at
    # t0 = m g sin e T / F_max, then a = k (t − t0), k = F_max / (m T): s = k (t − t0)³ / 6,
    # exit at t0 + (6 L / k)^(1/3) with v = k (t_exit − t0)² / 2.
    c = SLOW_RISE
    thrust = ((0.0, 0.0), (c["t_rise"], c["f_max"]), (c["t_rise"] + 0.05, 0.0))
    res = flightkit.run(1, settings=Settings(max_time_s=2.0, output_dt_s=0.01),
                        veh_kw=dict(thrust=thrust), dry_mass_kg=c["mass"],
                        elevation_rad=c["elev"], rail_length_m=c["rail"], **VACUUM)
    w_along = c["mass"] * G_PAD * np.sin(c["elev"])
    t0 = w_along * c["t_rise"] / c["f_max"]
    k = c["f_max"] / (c["mass"] * c["t_rise"])
    t_exit = t0 + (6.0 * c["rail"] / k) ** (1.0 / 3.0)
    np.testing.assert_allclose(res.events["rail_exit_time_s"][0], t_exit, rtol=0, atol=5e-4)
    np.testing.assert_allclose(res.events["rail_exit_speed_mps"][0], k * (t_exit - t0) ** 2 / 2,
                               rtol=1e-3)
    z = res.trajectories["altitude_agl_m"][0].astype(float)
    vz = res.trajectories["vertical_speed_mps"][0].astype(float)
    t = np.arange(z.size) * 0.01
    resting = t < t0 - 1e-6
    assert resting.sum() > 40
    np.testing.assert_array_equal(z[resting], 0.0)  # at rest, not below the rail foot
    np.testing.assert_array_equal(vz[resting], 0.0)
    assert np.all(vz[np.isfinite(vz)] >= 0.0)


def test_never_left_the_rail():
    # Thrust peaks below the weight component along the rail: status 2, no flight events.
    c = SLOW_RISE
    f_peak = 0.9 * c["mass"] * G_PAD * np.sin(c["elev"])
    thrust = ((0.0, 0.0), (1.0, f_peak), (1.05, 0.0))
    res = flightkit.run(1, settings=Settings(max_time_s=20.0), veh_kw=dict(thrust=thrust),
                        dry_mass_kg=c["mass"], elevation_rad=c["elev"], **VACUUM)
    assert res.status[0] == 2
    for name in ("rail_exit_time_s", "apogee_time_s", "landing_time_s"):
        assert np.isnan(res.events[name][0]), name
    z = res.trajectories["altitude_agl_m"][0]
    np.testing.assert_array_equal(z[np.isfinite(z)], 0.0)


# -- deployment triggers -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def hop_two_mains():
    # flight 0: main at 15 m on the way down; flight 1: main at 500 m, above the ≈ 28 m apogee
    return flightkit.hop_flights(main_altitudes_m=(15.0, 500.0))


def test_drogue_at_apogee_plus_delay(hop_two_mains):
    ev = hop_two_mains.events
    assert np.all(hop_two_mains.status == 0)
    delay = flightkit.HOP_DEVICES[0][3]
    np.testing.assert_allclose(ev["drogue_time_s"], ev["apogee_time_s"] + delay, rtol=0, atol=1e-9)


def test_main_at_altitude_on_descent(hop_two_mains):
    ev = hop_two_mains.events
    t_main = ev["main_time_s"][0]
    assert t_main > ev["drogue_time_s"][0]
    t, z = _grid(hop_two_mains, "altitude_agl_m")
    _, vz = _grid(hop_two_mains, "vertical_speed_mps")
    # altitude at the main's time, from the stored samples and their slopes (cubic Hermite)
    np.testing.assert_allclose(flightkit.hermite_at(t, z, vz, t_main), 15.0, rtol=0, atol=1e-2)
    assert flightkit.hermite_at(t, vz, np.gradient(vz, t), t_main) < -1.0  # descending


def test_main_above_apogee_opens_at_apogee(hop_two_mains):
    ev = hop_two_mains.events
    np.testing.assert_allclose(ev["main_time_s"][1], ev["apogee_time_s"][1], rtol=0, atol=1e-9)
    assert ev["apogee_agl_m"][1] < 500.0


def test_deployment_at_apogee_without_delay_keeps_the_apogee():
    n = 16
    res = flightkit.run(n, devices=(("drogue", "apogee", 0.3, 0.0, 0.0, 0.0),),
                        wind_speed_mps=np.linspace(0.0, 6.0, n), **HOP)
    ev = res.events
    np.testing.assert_array_equal(res.status, 0)
    np.testing.assert_allclose(ev["drogue_time_s"], ev["apogee_time_s"], rtol=0, atol=1e-9)


def test_time_triggered_deployment():
    # Deploy at t = 1.5 s (climbing: the apogee is then found under canopy) and at 3.5 s
    # (after the ≈ 2.7 s apogee): exactly at those times.
    times = np.array([1.5, 3.5])
    res = flightkit.run(2, devices=(("drogue", "time", 0.5, 0.0, 0.0, 0.0),),
                        deploy_time_s=times[None, :], **HOP)
    ev = res.events
    np.testing.assert_array_equal(res.status, 0)
    np.testing.assert_allclose(ev["drogue_time_s"], times, rtol=0, atol=1e-9)
    assert ev["apogee_time_s"][0] > times[0] and ev["apogee_time_s"][1] < times[1]
    assert np.all(ev["landing_time_s"] > ev["drogue_time_s"])


# -- ballistic flights, the output grid and the streamed history -----------------------------------
@pytest.fixture(scope="module")
def ballistic():
    # no recovery device; three thrust levels so the landing times differ
    return flightkit.run(3, thrust_scale=np.array([0.9, 1.0, 1.1]), **HOP)


def test_ballistic_flight_lands_ok(ballistic):
    ev = ballistic.events
    np.testing.assert_array_equal(ballistic.status, 0)
    assert np.all(ev["landing_time_s"] > ev["apogee_time_s"])
    assert np.all(np.isnan(ev["drogue_time_s"])) and np.all(np.isnan(ev["main_time_s"]))
    assert np.all(np.diff(ev["apogee_agl_m"]) > 0.0)  # more thrust, higher


def test_trajectories_on_the_grid_and_nan_after_landing(ballistic):
    for i in range(3):
        t, z = _grid(ballistic, "altitude_agl_m", i)
        landing = ballistic.events["landing_time_s"][i]
        flying = t < landing
        assert np.all(np.isfinite(z[flying])) and np.all(np.isnan(z[~flying]))
        assert z[0] == 0.0
    # samples around the apogee lie on the free-fall parabola z_a − g (t − t_a)² / 2: the stored
    # value at index j is the state at exactly t = j · output_dt
    t, z = _grid(ballistic, "altitude_agl_m", 1)
    t_a, z_a = ballistic.events["apogee_time_s"][1], ballistic.events["apogee_agl_m"][1]
    near = np.abs(t - t_a) < 0.25
    assert near.sum() >= 4
    g = float(gravity.gravity_mps2(LAT_DEG, SITE_M + z_a))
    np.testing.assert_allclose(z[near], z_a - 0.5 * g * (t[near] - t_a) ** 2, rtol=0, atol=1e-3)


def test_history_counts_follow_the_landings(ballistic):
    count = ballistic.history.count
    t = np.arange(count.size) * 0.1
    landing = ballistic.events["landing_time_s"]
    expected = (t[:, None] < landing[None, :]).sum(axis=1)
    np.testing.assert_array_equal(count, expected)
    assert count[0] == 3 and count[-1] >= 1
    # the grid ends with the last flight: nothing recorded past the last landing
    assert t[-1] < landing.max() <= t[-1] + 0.1 + 1e-9
    stats = ballistic.history.statistics()
    np.testing.assert_allclose(stats["max"][0][count > 0].max(),
                               np.nanmax(ballistic.trajectories["east_m"]), rtol=1e-6)


def test_max_time_exceeded():
    # max_time 3.5 s: flight 0 is past its ≈ 2.7 s apogee (status 4), flight 1 with twice the
    # thrust still climbs (status 3, never reached apogee).
    res = flightkit.run(2, settings=Settings(max_time_s=3.5), thrust_scale=np.array([1.0, 2.0]),
                        **HOP)
    np.testing.assert_array_equal(res.status, [4, 3])
    ev = res.events
    assert np.isfinite(ev["apogee_time_s"][0]) and np.isnan(ev["apogee_time_s"][1])
    assert np.all(np.isnan(ev["landing_time_s"]))
    t, z = _grid(res, "altitude_agl_m", 0)
    assert t[np.isfinite(z)].max() <= 3.5 + 1e-9


def test_altitude_and_time_triggers_honour_their_delay():
    """`delay` counts from the trigger for every trigger kind (docs/config.md): the main opens
    its delay after the altitude crossing, a timed device at time + delay."""
    drogue = ("drogue", "apogee", 0.6, 1.0, 0.0, 0.0)
    crossing = flightkit.run(n=1, devices=(drogue, ("main", "altitude", 9.0, 0.0, 305.0, 0.0)))
    delayed = flightkit.run(n=1, devices=(drogue, ("main", "altitude", 9.0, 2.0, 305.0, 0.0)))
    np.testing.assert_allclose(delayed.events["main_time_s"], crossing.events["main_time_s"] + 2.0, atol=1e-6)
    assert delayed.events["landing_time_s"][0] < crossing.events["landing_time_s"][0]  # fell faster meanwhile
    timed = flightkit.run(n=1, devices=(("drogue", "time", 0.6, 1.5, 0.0, 10.0),))
    np.testing.assert_allclose(timed.events["drogue_time_s"], 11.5, atol=1e-9)


def test_stiff_canopy_stays_stable_at_descent_dt():
    """A light vehicle opening a large canopy at speed is stiff (k·h > 2.8 at 0.05 s): the canopy
    step shrinks to the drag time constant, so its landing agrees with descent_dt = 0.005 s to
    0.05 m (PHYSICS.md §2 asks for 1 m) instead of blowing up."""
    kw = dict(devices=(("drogue", "apogee", 6.0, 0.0, 0.0, 0.0),), dry_mass_kg=2.0, propellant_mass_kg=0.3,
              elevation_rad=np.radians(60.0), ref_area_m2=0.003,
              veh_kw=dict(thrust=((0.0, 0.0), (0.05, 300.0), (0.8, 300.0), (0.85, 0.0))))
    coarse = flightkit.run(n=1, settings=Settings(descent_dt_s=0.05), **kw)
    fine = flightkit.run(n=1, settings=Settings(descent_dt_s=0.005), **kw)
    assert coarse.status[0] == 0
    np.testing.assert_allclose(coarse.events["landing_east_m"], fine.events["landing_east_m"], atol=0.05)
    np.testing.assert_allclose(coarse.events["landing_time_s"], fine.events["landing_time_s"], atol=1e-3)


@pytest.mark.parametrize("order", [("big", "small"), ("small", "big")])
def test_drogue_and_main_events_follow_the_devices_size_not_their_order(order):
    # an import names its devices after OpenRocket's parts ('Apex 12 Drogue', '42 in main'), in
    # the design's order: the drogue event is the smaller canopy's opening, the main the larger's
    import yaml

    import srtfs
    from mckit import SMALL
    from srtfs.config import load_config_text

    data = yaml.safe_load(SMALL.read_text())
    devices = {"big": {"name": "big", "cd_area": "0.5 m^2", "deploy": "altitude", "altitude": "60 m"},
               "small": {"name": "small", "cd_area": "0.04 m^2", "deploy": "apogee", "delay": "0.5 s"}}
    data["recovery"] = [devices[name] for name in order]
    data["uncertainty"] = {}
    cfg = load_config_text(yaml.safe_dump(data), base_dir=SMALL.parent, source_name=str(SMALL))
    ev = srtfs.simulate(cfg, flights=1).events
    np.testing.assert_allclose(ev["drogue_time_s"], ev["apogee_time_s"] + 0.5, atol=1e-9)
    assert ev["main_time_s"][0] > ev["drogue_time_s"][0] + 1.0, ev["main_time_s"]
