"""The flight engine against closed-form and independently integrated solutions.

References are built here, never from the engine's output: Newton's second law for a point
mass of varying mass, m(t) dv/dt = F(t) − m g(z), integrated with scipy's solve_ivp (DOP853,
rtol 1e-12) — an independent integrator and event finder; the terminal velocity
v_t = sqrt(2 m g / (ρ Cd·A)) (drag balances weight); the equilibrium of a point mass in a
uniform wind (its air-relative horizontal velocity decays to zero). Gravity is the engine's
WGS84 model (srtfs.core.gravity, tested against TR8350.2 in test_gravity.py) and the density
the US Standard Atmosphere 1976 (srtfs.standard_atmosphere, tested against its tables).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

import flightkit
from srtfs.core import gravity
from srtfs.core.atmosphere import standard_atmosphere
from srtfs.core.engine import Settings

LAT_DEG, SITE_M = 32.99, 1400.0  # flightkit's site (standard atmosphere at 1400 m)
THRUST_N, BURN_S, CUTOFF_S = 500.0, 2.0, 1e-3
DRY_KG, PROP_KG = 20.0, 1.0
VACUUM = dict(density_scale=1e-12, elevation_rad=np.pi / 2, dry_mass_kg=DRY_KG,
              propellant_mass_kg=PROP_KG)


def g_of(z_m):
    return gravity.gravity_mps2(LAT_DEG, SITE_M + z_m)


def vertical_reference(cutoff_s=CUTOFF_S):
    """Vertical vacuum flight: events of z'' = F/m − g(z), m = m_dry + m_p (1 − I(t)/I_total).

    Thrust F until t_b, then (cutoff_s > 0) a linear fall to zero over cutoff_s, then none;
    each piece is integrated on its own so no stage straddles a discontinuity.
    """
    total = THRUST_N * (BURN_S + cutoff_s / 2.0)

    def burn(t, y):
        m = DRY_KG + PROP_KG * (1.0 - THRUST_N * t / total)
        return [y[1], THRUST_N / m - g_of(y[0])]

    def cutoff(t, y):
        u = t - BURN_S
        imp = THRUST_N * (BURN_S + u - u * u / (2.0 * cutoff_s))
        m = DRY_KG + PROP_KG * (1.0 - imp / total)
        return [y[1], THRUST_N * (1.0 - u / cutoff_s) / m - g_of(y[0])]

    def coast(t, y):
        return [y[1], -g_of(y[0])]

    opts = dict(method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    rail = lambda t, y: y[0] - 5.0  # noqa: E731  (flightkit's rail: 5 m of guided travel)
    apogee = lambda t, y: y[1]  # noqa: E731
    land = lambda t, y: y[0]  # noqa: E731
    apogee.terminal, land.terminal, land.direction = True, True, -1
    t_end_burn = BURN_S + cutoff_s
    seg = [solve_ivp(burn, (0.0, BURN_S), [0.0, 0.0], events=rail, **opts)]
    if cutoff_s > 0:
        seg.append(solve_ivp(cutoff, (BURN_S, t_end_burn), seg[-1].y[:, -1], **opts))
    seg.append(solve_ivp(coast, (t_end_burn, 100.0), seg[-1].y[:, -1], events=apogee, **opts))
    seg.append(solve_ivp(coast, (seg[-1].t[-1], 200.0), seg[-1].y[:, -1], events=land, **opts))

    def state(t):
        for s in seg:
            if s.t[0] <= t <= s.t[-1]:
                return s.sol(t)
        return np.array([np.nan, np.nan])

    return dict(rail_exit_time_s=seg[0].t_events[0][0], rail_exit_speed_mps=seg[0].y_events[0][0][1],
                burnout_time_s=t_end_burn, apogee_time_s=seg[-2].t_events[0][0],
                apogee_agl_m=seg[-2].y_events[0][0][0], landing_time_s=seg[-1].t_events[0][0],
                landing_speed_mps=-seg[-1].y_events[0][0][1], state=state)


@pytest.fixture(scope="module")
def reference():
    return vertical_reference()


@pytest.fixture(scope="module")
def vacuum_flight():
    veh = dict(thrust=flightkit.step_thrust(THRUST_N, BURN_S, CUTOFF_S))
    return flightkit.run(1, veh_kw=veh, **VACUUM)


EVENT_TOLERANCES = (  # (name, atol): 0.5 ms for times (PHYSICS.md §2 asks 1 ms), mm, mm/s
    ("rail_exit_time_s", 5e-4), ("rail_exit_speed_mps", 1e-3), ("burnout_time_s", 1e-9),
    ("apogee_time_s", 5e-4), ("apogee_agl_m", 5e-3), ("landing_time_s", 5e-4),
    ("landing_speed_mps", 5e-3),
)


@pytest.mark.parametrize("adaptive", [False, True])
def test_vertical_vacuum_flight_matches_quadrature(reference, vacuum_flight, adaptive):
    res = vacuum_flight if not adaptive else flightkit.run(
        1, settings=Settings(adaptive=True, rtol=1e-10, atol=1e-9),
        veh_kw=dict(thrust=flightkit.step_thrust(THRUST_N, BURN_S, CUTOFF_S)), **VACUUM)
    assert res.status[0] == 0
    for name, atol in EVENT_TOLERANCES:
        np.testing.assert_allclose(res.events[name][0], reference[name], rtol=0, atol=atol,
                                   err_msg=name)
    np.testing.assert_allclose(res.events["apogee_east_m"][0], 0.0, atol=1e-6)
    np.testing.assert_allclose(res.events["landing_east_m"][0], 0.0, atol=1e-6)


def test_vacuum_trajectory_on_the_output_grid(reference, vacuum_flight):
    # The stored altitude at sample j is the state at t = j·output_dt (0.1 s), NaN after landing.
    z = vacuum_flight.trajectories["altitude_agl_m"][0].astype(float)
    t = np.arange(z.size) * 0.1
    flying = t <= reference["landing_time_s"]
    assert np.all(np.isfinite(z[flying])) and np.all(np.isnan(z[~flying]))
    expected = np.array([reference["state"](tj)[0] for tj in t[flying]])
    np.testing.assert_allclose(z[flying], expected, rtol=0, atol=2e-3)


def test_vacuum_energy_conserved_after_burnout(vacuum_flight, reference):
    # Specific energy e = v²/2 + Φ(z), Φ(z) = ∫0^z g(z') dz' with the engine's g(z), is constant
    # once the thrust is off in vacuum (work–energy theorem).
    traj = vacuum_flight.trajectories
    z, v = traj["altitude_agl_m"][0].astype(float), traj["speed_mps"][0].astype(float)
    t = np.arange(z.size) * 0.1
    coast = (t > reference["burnout_time_s"] + 1e-9) & np.isfinite(z)
    assert coast.sum() > 50
    phi = np.array([quad(g_of, 0.0, zj, epsabs=1e-12, epsrel=1e-13)[0] for zj in z[coast]])
    energy = 0.5 * v[coast] ** 2 + phi
    np.testing.assert_allclose(energy, energy[0], rtol=1e-6)


def test_step_cutoff_at_burnout():
    # Thrust F until t_b, then nothing (the curve's last sample has F ≠ 0).
    ref = vertical_reference(cutoff_s=0.0)
    res = flightkit.run(1, settings=Settings(max_time_s=5.5),
                        veh_kw=dict(thrust=((0.0, THRUST_N), (BURN_S, THRUST_N))), **VACUUM)
    np.testing.assert_allclose(res.events["apogee_agl_m"][0], ref["apogee_agl_m"], rtol=0, atol=5e-3)
    np.testing.assert_allclose(res.events["apogee_time_s"][0], ref["apogee_time_s"], rtol=0,
                               atol=5e-4)


# -- under canopy -------------------------------------------------------------------------------
CANOPY_CDA_M2 = 6.0


@pytest.fixture(scope="module")
def canopy_flights():
    """Vertical launch, canopy 0.2 s after apogee; flight 0 in calm air, flight 1 in a 5 m/s west wind
    (constant with height)."""
    devices = (("drogue", "apogee", CANOPY_CDA_M2, 0.2, 0.0, 0.0),)
    return flightkit.run(2, devices=devices, veh_kw=dict(
        thrust=flightkit.step_thrust(THRUST_N, BURN_S), wind_profile="constant"),
        elevation_rad=np.pi / 2, dry_mass_kg=DRY_KG, propellant_mass_kg=PROP_KG,
        wind_speed_mps=np.array([0.0, 5.0]), wind_direction_deg=270.0)


def _settled(res, i, after_s):
    """Samples of flight i at least ``after_s`` after deployment and above 1 m."""
    traj = res.trajectories
    z = traj["altitude_agl_m"][i].astype(float)
    t = np.arange(z.size) * 0.1
    m = (t > res.events["drogue_time_s"][i] + after_s) & np.isfinite(z) & (z > 1.0)
    return m, t, z


@pytest.mark.parametrize("flight", [0, 1])
def test_terminal_velocity_under_canopy(canopy_flights, flight):
    # Drag balances weight: v_t = sqrt(2 m g / (ρ Cd·A)), ρ and g local; Cd·A = canopy + body
    # (CD 0.45 on the 6 in reference area); m = dry mass (propellant burnt).
    res = canopy_flights
    assert res.status[flight] == 0
    m, _, z = _settled(res, flight, after_s=4.0)  # ≥ 10 time constants v_t/g ≈ 0.5 s
    assert m.sum() > 40
    rho = standard_atmosphere(SITE_M + z[m])[2]
    cda = CANOPY_CDA_M2 + 0.45 * np.pi * 0.1524**2 / 4
    v_t = np.sqrt(2.0 * DRY_KG * g_of(z[m]) / (rho * cda))
    vz = res.trajectories["vertical_speed_mps"][flight].astype(float)[m]
    np.testing.assert_allclose(-vz, v_t, rtol=5e-3)


def test_canopy_drifts_with_the_wind(canopy_flights):
    # A point mass under canopy in a uniform wind moves horizontally with the air: after the
    # transient (time constant ≈ v_t/g) its horizontal velocity is the wind, 5 m/s toward east.
    res = canopy_flights
    m, t, _ = _settled(res, 1, after_s=6.0)
    east = res.trajectories["east_m"][1].astype(float)
    north = res.trajectories["north_m"][1].astype(float)
    rate = np.diff(east)[m[1:] & m[:-1]] / 0.1
    np.testing.assert_allclose(rate, 5.0, rtol=5e-3)
    speed = res.trajectories["speed_mps"][1].astype(float)[m]
    vz = res.trajectories["vertical_speed_mps"][1].astype(float)[m]
    np.testing.assert_allclose(np.sqrt(speed**2 - vz**2), 5.0, rtol=5e-3)
    np.testing.assert_allclose(north[np.isfinite(north)], 0.0, atol=1e-6)
    # the calm flight comes down where it went up
    np.testing.assert_allclose(res.events["landing_east_m"][0], 0.0, atol=1e-6)


# -- convergence (PHYSICS.md §2) -----------------------------------------------------------------
def test_hop_apogee_and_landing_converge():
    # The apogee at dt = 0.01 s agrees with dt = 0.001 s to 0.05 %; the landing point with
    # descent_dt = 0.05 s agrees with descent_dt = 0.005 s to 1 m (both refined together).
    coarse, fine = flightkit.hop_flights(), flightkit.hop_flights(0.001, 0.005)
    assert np.all(coarse.status == 0) and np.all(fine.status == 0)
    np.testing.assert_allclose(coarse.events["apogee_agl_m"], fine.events["apogee_agl_m"],
                               rtol=5e-4)
    for axis in ("landing_east_m", "landing_north_m"):
        np.testing.assert_allclose(coarse.events[axis], fine.events[axis], rtol=0, atol=1.0)
    assert np.all(fine.events["landing_east_m"] > 10.0)  # the wind did carry it: a real test


def test_example_like_apogee_converges():
    # flightkit's default vehicle (6 in, 23 kg, 2000 N for 3 s, CD 0.45; apogee ≈ 2.3 km) in a
    # 5 m/s wind: dt = 0.01 s against the tightly controlled adaptive mode (dt → 0).
    s_fixed = Settings(max_time_s=22.5)
    s_fine = Settings(max_time_s=22.5, adaptive=True, rtol=1e-9, atol=1e-8)
    coarse = flightkit.run(1, settings=s_fixed, wind_speed_mps=5.0)
    fine = flightkit.run(1, settings=s_fine, wind_speed_mps=5.0)
    assert np.isfinite(fine.events["apogee_agl_m"][0]) and fine.events["apogee_agl_m"][0] > 2000.0
    np.testing.assert_allclose(coarse.events["apogee_agl_m"], fine.events["apogee_agl_m"],
                               rtol=5e-4)
    np.testing.assert_allclose(coarse.events["apogee_time_s"], fine.events["apogee_time_s"],
                               rtol=0, atol=1e-3)


def test_a_thrust_peak_shorter_than_a_step_is_seen():
    # A spike to 1200 N at 12 ms (H669N-like) with dt = 10 ms: the step ends on each knot of
    # the curve, so max acceleration is the peak's, T/m - g sin(elevation) on the rail (the drag
    # at 0.9 m/s is 3e-6 of the thrust); a step from 10 to 20 ms would read 1000 N at most.
    from srtfs.core.engine import Settings

    thrust = ((0.0, 0.0), (0.012, 1200.0), (0.05, 400.0), (1.0, 400.0), (1.001, 0.0))
    impulse = np.trapezoid([f for _, f in thrust], [t for t, _ in thrust])
    dry_kg, prop_kg = 8.0, 0.4
    mass_kg = dry_kg + prop_kg * (1.0 - 0.5 * 0.012 * 1200.0 / impulse)
    elevation = np.radians(85.0)
    expected = 1200.0 / mass_kg - g_of(0.0) * np.sin(elevation)
    res = flightkit.run(veh_kw={"thrust": thrust, "cd": 0.5}, settings=Settings(dt_s=0.01),
                        dry_mass_kg=dry_kg, propellant_mass_kg=prop_kg, rail_length_m=2.0,
                        elevation_rad=elevation)
    np.testing.assert_allclose(res.events["max_acceleration_mps2"][0], expected, rtol=1e-3)


def test_a_canopy_open_during_the_burn_still_pushes():
    from srtfs.core.engine import Settings

    # a chute opening at 0.3 s of a 3 s burn: the motor keeps pushing along the flight path.
    # With the canopy's Cd·A 0.05 m² the drag at 100 m/s is ~300 N against 2000 N of thrust,
    # so the speed must keep rising until burnout (it fell, thrust ignored, before)
    res = flightkit.run(devices=(("main", "time", 0.05, 0.0, 0.0, 0.3),), kept=np.arange(1))
    t = np.arange(res.trajectories["speed_mps"].shape[1]) * Settings().output_dt_s
    speed = res.trajectories["speed_mps"][0]
    burn = (t > 0.5) & (t < 2.9)
    assert np.all(np.diff(speed[burn]) > 0.0), speed[burn]
    np.testing.assert_allclose(res.events["burnout_time_s"][0], 3.1, atol=1e-9)  # recorded under canopy


def test_a_canopy_open_on_the_pad_with_too_weak_a_motor_ends_there():
    # deployed at t = 0 under a motor of 0.9 times the weight (above its 0.87 along a 60° rail,
    # so it does start): the canopy's point mass, pushed straight up from rest, never leaves
    # the ground, which holds it while the motor burns; the flight ends there at burnout (it
    # sank below the ground until max_time before), a flight that never left the rail
    weight_n = (8.0 + 0.4) * g_of(0.0)
    res = flightkit.run(devices=(("main", "time", 2.0, 0.0, 0.0, 0.0),), dry_mass_kg=8.0,
                        propellant_mass_kg=0.4, elevation_rad=np.radians(60.0),
                        veh_kw={"thrust": ((0.0, 0.9 * weight_n), (1.0, 0.9 * weight_n), (1.001, 0.0))})
    assert res.status[0] == 2  # "never left the rail", as without the canopy
    np.testing.assert_allclose(res.events["landing_time_s"][0], 1.001, atol=0.011)
    assert res.events["apogee_agl_m"][0] < 1e-3
