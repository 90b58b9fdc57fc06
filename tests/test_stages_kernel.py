"""A two-stage flight in the kernel: the stack, the separation, the sustainer's ignition after
its delay, and the separated booster, against an independent integration (scipy's DOP853,
rtol 1e-12) of Newton's law for a point mass of varying mass, m dv/dt = F(t) − m g(z), and
against single-body flights started from the separation state (PHYSICS.md §1.6)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import flightkit as fk
from srtfs.core import atmosphere, gravity

LAT_DEG, SITE_M = 32.99, 1400.0  # flightkit's site
VACUUM = dict(density_scale=1e-12)


def g_of(z_m):
    return gravity.gravity_mps2(LAT_DEG, SITE_M + z_m)


def reference():
    """Events of both bodies: booster burn (linear propellant use over its impulse), coast to
    separation, then the sustainer (ignition after the delay) and the spent booster apart."""
    opts = dict(method="DOP853", rtol=1e-12, atol=1e-12)
    cut = 1e-3  # flightkit.step_thrust's linear cut-off

    def burning(thrust, seconds, dry, prop, t0):
        total = thrust * (seconds + cut / 2.0)

        def f(t, y):
            u = t - t0
            if u <= seconds:
                imp, force = thrust * u, thrust
            else:
                w = u - seconds
                imp, force = thrust * (seconds + w - w * w / (2.0 * cut)), thrust * (1.0 - w / cut)
            return [y[1], force / (dry + prop * (1.0 - imp / total)) - g_of(y[0])]
        return f

    def coast(t, y):
        return [y[1], -g_of(y[0])]

    apogee = lambda t, y: y[1]  # noqa: E731
    apogee.terminal = True
    stack_dry = fk.BOOSTER_DRY_KG + fk.SUSTAINER_DRY_KG + fk.SUSTAINER_PROP_KG
    b_end = fk.BOOSTER_S + cut
    s1 = solve_ivp(burning(fk.BOOSTER_N, fk.BOOSTER_S, stack_dry, fk.BOOSTER_PROP_KG, 0.0), (0.0, b_end),
                   [0.0, 0.0], **opts)
    t_sep = b_end + fk.SEPARATION_DELAY_S
    s2 = solve_ivp(coast, (b_end, t_sep), s1.y[:, -1], **opts)
    sep = s2.y[:, -1]
    t_ign = t_sep + fk.IGNITION_DELAY_S
    s3 = solve_ivp(coast, (t_sep, t_ign), sep, **opts)
    s_end = t_ign + fk.SUSTAINER_S + cut
    s4 = solve_ivp(burning(fk.SUSTAINER_N, fk.SUSTAINER_S, fk.SUSTAINER_DRY_KG, fk.SUSTAINER_PROP_KG, t_ign),
                   (t_ign, s_end), s3.y[:, -1], **opts)
    s5 = solve_ivp(coast, (s_end, 500.0), s4.y[:, -1], events=apogee, **opts)
    b5 = solve_ivp(coast, (t_sep, 500.0), sep, events=apogee, **opts)
    return dict(t_sep=t_sep, z_sep=sep[0], v_sep=sep[1], t_ign=t_ign,
                sustainer=(s5.t_events[0][0], s5.y_events[0][0][0]), booster=(b5.t_events[0][0], b5.y_events[0][0][0]))


@pytest.fixture(scope="module")
def ref():
    return reference()


@pytest.mark.parametrize("body", ["sustainer", "booster"])
def test_drag_free_two_stage_matches_independent_integration(ref, body):
    res = fk.two_stage(body=body, **VACUUM)
    ev = res.events
    assert res.status[0] == 0
    np.testing.assert_allclose(ev["separation_time_s"][0], ref["t_sep"], rtol=0, atol=1e-9)
    t_apo, z_apo = ref[body]
    np.testing.assert_allclose(ev["apogee_time_s"][0], t_apo, rtol=0, atol=5e-4)
    np.testing.assert_allclose(ev["apogee_agl_m"][0], z_apo, rtol=0, atol=5e-3)
    if body == "sustainer":
        np.testing.assert_allclose(ev["ignition_time_s"][0], ref["t_ign"], rtol=0, atol=1e-9)
    else:
        assert np.isnan(ev["ignition_time_s"][0])


def test_the_stack_is_the_same_for_both_bodies(ref):
    # the bodies share the flight up to the separation (velocity continuous, the masses split)
    up, low = fk.two_stage(body="sustainer", **VACUUM), fk.two_stage(body="booster", **VACUUM)
    samples = min(up.trajectories["altitude_agl_m"].shape[1], low.trajectories["altitude_agl_m"].shape[1])
    t = np.arange(samples) * 0.1
    before = t < ref["t_sep"] - 1e-9
    for var in ("altitude_agl_m", "vertical_speed_mps", "mass_kg"):
        np.testing.assert_array_equal(up.trajectories[var][0, :samples][before],
                                      low.trajectories[var][0, :samples][before])
    mass_up, mass_low = up.trajectories["mass_kg"][0, :samples], low.trajectories["mass_kg"][0, :samples]
    after = np.flatnonzero(t > ref["t_sep"] + 1e-9)[0]
    np.testing.assert_allclose(mass_up[after], fk.SUSTAINER_DRY_KG + fk.SUSTAINER_PROP_KG, rtol=1e-6)
    np.testing.assert_allclose(mass_low[after], fk.BOOSTER_DRY_KG, rtol=1e-6)
    stack = fk.BOOSTER_DRY_KG + fk.SUSTAINER_DRY_KG + fk.SUSTAINER_PROP_KG  # its propellant burnt
    np.testing.assert_allclose(mass_up[before][-1], stack, rtol=1e-6)
    np.testing.assert_allclose(mass_up[after] + mass_low[after], stack, rtol=1e-6)  # the split


def test_inhibited_ignition_keeps_the_sustainer_unlit(ref):
    res = fk.two_stage(ignition_min_speed_mps=1e4, **VACUUM)
    assert res.status[0] == 6  # "upper stage not ignited: speed below ignition.min_speed"
    assert np.isnan(res.events["ignition_time_s"][0])
    # it coasts from the separation like the spent booster's ballistic arc
    t_apo, _ = ref["booster"]
    np.testing.assert_allclose(res.events["apogee_time_s"][0], t_apo, rtol=0, atol=5e-4)
    failed = fk.two_stage(ignition_failed=1.0, **VACUUM)
    assert failed.status[0] == 8 and np.isnan(failed.events["ignition_time_s"][0])


def test_aero_tables_of_different_lengths_across_configurations():
    """The configurations' tables are padded to the longest Mach axis by repeating its last
    knot: a stack flying past the end of its shorter table holds its last value, as it does on
    a table of the longer axis with the same values (the padding's zero spacing gives a weight
    of 0, not 0/0). Tolerance: a constant table interpolated with other weights, rounding only."""
    from dataclasses import replace

    def on_axis(veh, mach):
        mach = np.asarray(mach, float)
        col = lambda v: np.full((mach.size, 1), float(v))  # noqa: E731
        return replace(veh, aero_mach=mach, cd_power_off=col(0.4), cd_power_on=col(0.4),
                       cn_alpha_per_rad=col(10.0), cp_m=col(2.6))

    long_axis = np.array([0.0, 0.5, 1.0, 2.0, 5.0])
    short = fk.two_stage(cd=0.4, remake=lambda v: [on_axis(v[0], [0.0, 0.1]), on_axis(v[1], long_axis),
                                                    on_axis(v[2], long_axis)])
    same = fk.two_stage(cd=0.4, remake=lambda v: [on_axis(x, long_axis) for x in v])
    assert short.status[0] == 0 and same.status[0] == 0
    assert same.events["max_mach"][0] > 0.3  # past the short table's end (Mach 0.1)
    np.testing.assert_allclose(short.events["apogee_agl_m"], same.events["apogee_agl_m"], rtol=1e-12)


# -- with drag: each body after the separation against its own flight from the separation state --
CD = 0.5
AREA_M2 = np.pi * 0.1524**2 / 4  # flightkit's reference area (the booster's tumble area too)


def rho_of(z_m):
    return float(atmosphere.standard_atmosphere(SITE_M + z_m)[2])  # flightkit's site is standard


def _drag_flight(t0, y0, t_end, dry, prop=0.0, thrust=0.0, burn=(0.0, 0.0)):
    """Apogee (t, z) of a vertical point mass with drag ½ρv²·CD·A from (t0, [z, v]): the
    sustainer's coast, its burn from burn[0] to burn[1] (+1 ms cut-off), its coast again; or the
    booster's tumble (no thrust)."""
    cut, (t_on, t_off) = 1e-3, burn
    total = thrust * (t_off - t_on + cut / 2.0)

    def f(t, y):
        u = t - t_on
        if thrust == 0.0 or u < 0.0:
            imp, force = (0.0 if u < 0.0 or thrust == 0.0 else total), 0.0
        elif u <= t_off - t_on:
            imp, force = thrust * u, thrust
        elif u <= t_off - t_on + cut:
            w = u - (t_off - t_on)
            imp, force = thrust * (t_off - t_on + w - w * w / (2.0 * cut)), thrust * (1.0 - w / cut)
        else:
            imp, force = total, 0.0
        m = dry + prop * (1.0 - imp / total) if thrust else dry
        drag = 0.5 * rho_of(y[0]) * y[1] * abs(y[1]) * CD * AREA_M2
        return [y[1], (force - drag) / m - g_of(y[0])]

    apogee = lambda t, y: y[1]  # noqa: E731
    apogee.terminal, apogee.direction = True, -1
    knots = [t for t in (t_on, t_off, t_off + cut) if t > t0] if thrust else []
    t, y = t0, np.asarray(y0, float)
    for stop in [*knots, t_end]:  # the thrust's corners as the ends of pieces
        sol = solve_ivp(f, (t, stop), y, method="DOP853", rtol=1e-12, atol=1e-10, events=apogee)
        if sol.t_events[0].size:
            return sol.t_events[0][0], sol.y_events[0][0][0]
        t, y = stop, sol.y[:, -1]
    raise AssertionError("no apogee")


@pytest.fixture(scope="module")
def with_drag():
    return {body: fk.two_stage(body=body, cd=CD) for body in ("sustainer", "booster")}


def test_with_drag_each_body_flies_on_from_the_separation_state(ref, with_drag):
    # the booster tumbling and the sustainer (its coast, burn and coast) after the separation
    # equal single-body flights started from the kernel's own separation state (t = 3.0 s is on
    # the 0.1 s output grid; float32 samples), integrated by DOP853 with the drag ½ρv²·CD·A
    t_sep = ref["t_sep"]
    np.testing.assert_allclose(t_sep, 3.0, rtol=0, atol=1e-12)
    j = int(round(t_sep / 0.1))
    for body, res in with_drag.items():
        assert res.status[0] == 0
        np.testing.assert_allclose(res.events["separation_time_s"][0], t_sep, rtol=0, atol=1e-9)
        z0 = float(res.trajectories["altitude_agl_m"][0, j])
        v0 = float(res.trajectories["vertical_speed_mps"][0, j])
        if body == "sustainer":
            t_ign = ref["t_ign"]
            t_apo, z_apo = _drag_flight(t_sep, [z0, v0], 200.0, fk.SUSTAINER_DRY_KG, fk.SUSTAINER_PROP_KG,
                                        fk.SUSTAINER_N, (t_ign, t_ign + fk.SUSTAINER_S))
        else:
            t_apo, z_apo = _drag_flight(t_sep, [z0, v0], 200.0, fk.BOOSTER_DRY_KG)
        # the start state's float32 rounding (≈ 1e-7 relative) and RKF45 at 0.01 s
        np.testing.assert_allclose(res.events["apogee_time_s"][0], t_apo, rtol=0, atol=2e-3)
        np.testing.assert_allclose(res.events["apogee_agl_m"][0], z_apo, rtol=2e-6, atol=1e-3)


def test_with_drag_the_separation_state_is_the_stack_s_flight(with_drag):
    # the stack to the separation, against DOP853 of the same point mass with drag from the pad
    up = with_drag["sustainer"]
    stack_dry = fk.BOOSTER_DRY_KG + fk.SUSTAINER_DRY_KG + fk.SUSTAINER_PROP_KG
    cut = 1e-3

    def f(t, y):
        if t <= fk.BOOSTER_S:
            imp, force = fk.BOOSTER_N * t, fk.BOOSTER_N
        elif t <= fk.BOOSTER_S + cut:
            w = t - fk.BOOSTER_S
            imp, force = fk.BOOSTER_N * (fk.BOOSTER_S + w - w * w / (2 * cut)), fk.BOOSTER_N * (1 - w / cut)
        else:
            imp, force = fk.BOOSTER_N * (fk.BOOSTER_S + cut / 2), 0.0
        m = stack_dry + fk.BOOSTER_PROP_KG * (1 - imp / (fk.BOOSTER_N * (fk.BOOSTER_S + cut / 2)))
        drag = 0.5 * rho_of(y[0]) * y[1] * abs(y[1]) * CD * AREA_M2
        return [y[1], (force - drag) / m - g_of(y[0])]

    y, t = [0.0, 0.0], 0.0
    for stop in (fk.BOOSTER_S, fk.BOOSTER_S + cut, 3.0):
        y = solve_ivp(f, (t, stop), y, method="DOP853", rtol=1e-12, atol=1e-10).y[:, -1]
        t = stop
    z, v = up.trajectories["altitude_agl_m"][0, 30], up.trajectories["vertical_speed_mps"][0, 30]
    np.testing.assert_allclose([z, v], y, rtol=2e-6)
    assert v > 100.0 and z > 150.0  # a real climb: the drag is a few per cent of the thrust here
