"""Invariants of the flight engine (hypothesis, few examples): batch independence,
reproducibility, permutation, sign conventions and monotone responses.

Sources: SPEC §2 (wind direction is where the wind blows FROM, clockwise from north; east/north
from the rail); srtfs.core.rng (flight i draws the same numbers whatever batch it is in);
weathercocking: a statically stable rocket turns its nose into the relative wind while it
climbs, so it flies into the wind (Stine & Stine, *Handbook of Model Rocketry*, 7th ed., ch. 9;
Niskanen 2009, OpenRocket technical documentation §3.1).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import flightkit
from srtfs.core.engine import NoiseTerm, Settings, fly
from srtfs.core.records import EVENT_NAMES
from srtfs.core.rng import flight_keys

NOISE = (NoiseTerm("thrust_scale", "gaussian", 0.01), NoiseTerm("cd_scale", "uniform", 0.02),
         NoiseTerm("density_scale", "wiener", 0.002))
DEVICES = flightkit.HOP_DEVICES
FEW = settings(max_examples=2, deadline=None)


def dispersed_hop(n, seed):
    """The hop with drogue and main, per-flight dispersed values, gusts: (vehicle, params, keys)."""
    rng = np.random.default_rng(seed)
    veh = flightkit.vehicle(devices=DEVICES, **flightkit.HOP_VEHICLE)
    over = dict(flightkit.HOP_PARAMS)
    over.update(
        dry_mass_kg=rng.normal(8.0, 0.3, n), thrust_scale=rng.normal(1.0, 0.03, n),
        cd_scale=rng.normal(1.0, 0.05, n), elevation_rad=np.radians(rng.normal(85.0, 1.0, n)),
        wind_speed_mps=rng.uniform(2.0, 6.0, n), wind_direction_deg=rng.normal(270.0, 20.0, n),
        turbulence_intensity=0.1,
        cd_area_m2=np.array([rng.uniform(0.27, 0.33, n), rng.uniform(1.8, 2.2, n)]),
        deploy_altitude_m=np.array([np.zeros(n), rng.uniform(10.0, 20.0, n)]),
    )
    p = flightkit.params(n, devices=DEVICES, **over)
    return veh, p, flight_keys(seed, np.arange(n))


def _assert_same_events(a, b, rtol=1e-12):
    for name in EVENT_NAMES:
        np.testing.assert_allclose(a[name], b[name], rtol=rtol, atol=0, equal_nan=True,
                                   err_msg=name)


@FEW
@given(seed=st.integers(0, 2**31 - 1), i=st.integers(0, 199))
def test_flight_alone_equals_flight_in_batch(seed, i):
    n = 200
    veh, p, keys = dispersed_hop(n, seed)
    batch = fly(veh, p, Settings(), keys, NOISE, kept=np.array([i]))
    alone = fly(veh, p.take(np.array([i])), Settings(), keys[[i]], NOISE, kept=np.array([0]))
    assert np.all(batch.status >= 0)
    assert alone.status[0] == batch.status[i]
    _assert_same_events({k: v[[i]] for k, v in batch.events.items()}, alone.events)
    for var, traj in alone.trajectories.items():
        t = traj.shape[1]
        np.testing.assert_allclose(batch.trajectories[var][0, :t], traj[0], rtol=1e-6,
                                   equal_nan=True, err_msg=var)
        assert np.all(np.isnan(batch.trajectories[var][0, t:]))


def test_same_seed_same_events():
    veh, p, keys = dispersed_hop(6, 11)
    first = fly(veh, p, Settings(), keys, NOISE)
    second = fly(veh, p, Settings(), keys, NOISE)
    np.testing.assert_array_equal(first.status, second.status)
    for name in EVENT_NAMES:
        np.testing.assert_array_equal(first.events[name], second.events[name], err_msg=name)


@FEW
@given(perm=st.permutations(range(6)))
def test_permuting_flights_permutes_results(perm):
    perm = np.array(perm)
    veh, p, keys = dispersed_hop(6, 5)
    base = fly(veh, p, Settings(), keys, NOISE)
    shuffled = fly(veh, p.take(perm), Settings(), keys[perm], NOISE)
    np.testing.assert_array_equal(shuffled.status, base.status[perm])
    _assert_same_events({k: v[perm] for k, v in base.events.items()}, shuffled.events)


# -- sign conventions ------------------------------------------------------------------------
@FEW
@given(directions=st.lists(st.floats(0.0, 359.0), min_size=2, max_size=4))
def test_wind_carries_the_landing_point_downwind(directions):
    # Vertical launch, big drogue at apogee + 0.2 s, 5 m/s wind FROM `direction`: the descent
    # drifts toward direction + 180° (a wind from the west, 270°, carries it east). Within
    # ±15°: the in-plane part of the wind also weathercocks the climb, the cross-plane part
    # only drifts it (docs/physics.md §2.2), which skews the bearing by up to ≈ 10°.
    d = np.array([270.0, *directions])
    n = d.size
    devices = (("drogue", "apogee", 1.0, 0.2, 0.0, 0.0),)
    res = flightkit.run(n, devices=devices, veh_kw=flightkit.HOP_VEHICLE,
                        elevation_rad=np.pi / 2, wind_speed_mps=5.0, wind_direction_deg=d,
                        **flightkit.HOP_PARAMS)
    east, north = res.events["landing_east_m"], res.events["landing_north_m"]
    assert east[0] > 5.0 and abs(north[0]) < 1e-6
    bearing = np.degrees(np.arctan2(east, north)) % 360.0
    off = (bearing - (d + 180.0) + 180.0) % 360.0 - 180.0
    np.testing.assert_allclose(off, 0.0, atol=15.0)
    assert np.all(np.hypot(east, north) > 5.0)


def test_weathercocking_into_the_wind():
    # flightkit's example-like vehicle (2000 N for 3 s), rail azimuth 90° (east), 6 m/s wind:
    # 0 calm; 1 head wind (from 90°, the rail points into it); 2 tail wind (from 270°);
    # 3 vertical rail, wind from the west (270°).
    res = flightkit.run(
        4, settings=Settings(adaptive=True, max_time_s=23.0),
        elevation_rad=np.radians([85.0, 85.0, 85.0, 90.0]),
        wind_speed_mps=np.array([0.0, 6.0, 6.0, 6.0]),
        wind_direction_deg=np.array([270.0, 90.0, 270.0, 270.0]))
    ev = res.events
    down = ev["apogee_east_m"]  # downrange = east for azimuth 90°
    assert down[1] > down[0] + 50.0  # into a head wind: turns further downrange (into it)
    assert ev["apogee_agl_m"][1] < ev["apogee_agl_m"][0]  # ... on a flatter, lower path
    assert down[2] < down[0] - 50.0  # with a tail wind it turns back toward the wind
    assert down[3] < -50.0  # vertical rail: the apogee lies upwind (west)
    pitch = res.trajectories["pitch_deg"][3].astype(float)
    t = np.arange(pitch.size) * 0.1
    boost = (t > ev["rail_exit_time_s"][3] + 0.3) & (t < 3.0)
    assert np.all(pitch[boost] > 90.0)  # nose past the vertical toward the west (wind side)


@FEW
@given(low=st.floats(0.7, 1.2), step=st.floats(0.05, 0.4))
def test_drag_lowers_and_thrust_raises_apogee(low, step):
    high = low + step
    res = flightkit.run(4, settings=Settings(max_time_s=5.0), veh_kw=flightkit.HOP_VEHICLE,
                        cd_scale=np.array([low, high, 1.0, 1.0]),
                        thrust_scale=np.array([1.0, 1.0, low, high]), **flightkit.HOP_PARAMS)
    apogee = res.events["apogee_agl_m"]
    assert np.all(np.isfinite(apogee))
    assert apogee[1] < apogee[0]  # more drag, lower
    assert apogee[3] > apogee[2]  # more thrust, higher


def test_kept_trajectories_lent_from_the_pool_are_never_written_over_and_come_back_the_same():
    # each thread pools the arrays its batches' kept trajectories are lent in: a batch still held
    # keeps its own, a pooled array comes back NaN-filled (the samples after landing stay NaN)
    first = flightkit.run(n=3, seed=1)
    kept_first = {v: a.copy() for v, a in first.trajectories.items()}
    second = flightkit.run(n=2, seed=2)
    kept_second = {v: a.copy() for v, a in second.trajectories.items()}
    third = flightkit.run(n=4, seed=3)  # (the pool is full: an array of its own)
    for v, a in kept_first.items():
        np.testing.assert_array_equal(first.trajectories[v], a)
        np.testing.assert_array_equal(second.trajectories[v], kept_second[v])
    del first, second, third
    again = flightkit.run(n=2, seed=2)  # into a pooled array the first batch held
    for v, a in kept_second.items():
        np.testing.assert_array_equal(again.trajectories[v], a)
