"""Invariants of the 3-D attitude ascent (PHYSICS.md §1.5): the physics has no preferred compass
direction, the 3-D model reduces to the planar one when nothing pushes the rocket out of its
rail's plane, and a vertical rail in calm air keeps the flight vertical."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import flightkit
from srtfs.core.engine import Settings

FEW = settings(max_examples=3, deadline=None)
HOP = dict(veh_kw=flightkit.HOP_VEHICLE, devices=flightkit.HOP_DEVICES,
           deploy_altitude_m=np.array([[0.0], [15.0]]), **flightkit.HOP_PARAMS)


def _landing(res):
    return np.array([res.events["landing_east_m"][0], res.events["landing_north_m"][0]])


@FEW
@given(azimuth=st.floats(0.0, 360.0), wind_from=st.floats(0.0, 360.0), turn=st.floats(10.0, 350.0))
def test_turning_wind_and_rail_together_turns_the_flight(azimuth, wind_from, turn):
    # a cross wind (any angle to the rail): turning both by the same angle turns the landing point
    # about the pad by that angle, and leaves the apogee as it was (constant wind, no gusts)
    kw = dict(wind_speed_mps=5.0, veh_kw=dict(flightkit.HOP_VEHICLE, wind_profile="constant"))
    kw.update({k: v for k, v in HOP.items() if k != "veh_kw"})
    a = flightkit.run(1, azimuth_rad=np.radians(azimuth), wind_direction_deg=wind_from, **kw)
    b = flightkit.run(1, azimuth_rad=np.radians(azimuth + turn), wind_direction_deg=wind_from + turn, **kw)
    assert a.status[0] == b.status[0] == 0
    c, s = np.cos(np.radians(turn)), np.sin(np.radians(turn))
    e, n = _landing(a)
    turned = np.array([c * e + s * n, -s * e + c * n])  # compass bearings grow clockwise
    np.testing.assert_allclose(_landing(b), turned, rtol=0, atol=1.0)
    np.testing.assert_allclose(b.events["apogee_agl_m"][0], a.events["apogee_agl_m"][0], rtol=1e-6)


@FEW
@given(azimuth=st.floats(0.0, 360.0), speed=st.floats(0.0, 8.0), head=st.booleans())
def test_wind_in_the_rails_plane_flies_as_the_planar_model(azimuth, speed, head):
    wind_from = azimuth if head else azimuth + 180.0
    kw = dict(azimuth_rad=np.radians(azimuth), wind_speed_mps=speed, wind_direction_deg=wind_from,
              turbulence_intensity=0.1, **HOP)
    full = flightkit.run(1, settings=Settings(model="5dof"), **kw)
    planar = flightkit.run(1, settings=Settings(model="planar"), **kw)
    np.testing.assert_allclose(full.events["apogee_agl_m"][0], planar.events["apogee_agl_m"][0], rtol=1e-3)
    np.testing.assert_allclose(_landing(full), _landing(planar), rtol=0, atol=1.0)


def test_a_vertical_rail_in_calm_air_stays_vertical():
    res = flightkit.run(1, elevation_rad=np.pi / 2, wind_speed_mps=0.0, **HOP)
    assert res.status[0] == 0
    for name in ("apogee_east_m", "apogee_north_m", "landing_east_m", "landing_north_m"):
        np.testing.assert_allclose(res.events[name][0], 0.0, atol=1e-6, err_msg=name)
    # the body axis stays vertical: alpha 0 climbing, 180 degrees falling tail first after the
    # apogee (nothing turns a perfectly vertical rocket in calm air) until the drogue opens
    alpha = res.trajectories["angle_of_attack_deg"][0]
    alpha = alpha[np.isfinite(alpha)]
    np.testing.assert_allclose(np.minimum(alpha, 180.0 - alpha), 0.0, atol=1e-6)
    t = np.arange(res.trajectories["pitch_deg"].shape[1]) * 0.1
    body = t < res.events["drogue_time_s"][0]
    np.testing.assert_allclose(res.trajectories["pitch_deg"][0][body], 90.0, atol=1e-6)


def test_a_cross_wind_turns_the_3d_rocket_out_of_its_plane():
    # rail toward north, wind from the east: the 3-D model weathercocks east (into the wind)
    # while the planar one flies in its plane and only drifts west with the air
    kw = dict(azimuth_rad=0.0, wind_speed_mps=6.0, wind_direction_deg=90.0,
              veh_kw=dict(wind_profile="constant"))
    full = flightkit.run(1, settings=Settings(model="5dof", max_time_s=40.0), **kw)
    planar = flightkit.run(1, settings=Settings(model="planar", max_time_s=40.0), **kw)
    assert full.events["apogee_east_m"][0] > planar.events["apogee_east_m"][0] + 50.0
