"""Right-hand sides of the flight phases, one flight at a time: rhs(t, y) -> dy/dt.

State y (12): position E, N, U (m from the rail foot), velocity (m/s), the body-axis unit
vector b and the transverse angular rate ω (rad/s, ω ⊥ b: no roll). Under a canopy only the
first six rows move. Every function here is a scalar ``@jit`` model; ``Flight`` values come in
as a numpy record ``p`` (``vehicle.FLIGHT_DTYPE``), the step's knob values as ``kn``.

Body (rail and free flight, PHYSICS.md §1.1, §1.2, §1.5): thrust along b; drag along the
relative wind v_r = v − w; the normal force q S CN_α (b − (b·û) û), û the unit relative wind (in
the ``planar`` model its component in the rail's vertical plane), i.e. of size q S CN_α sin α
perpendicular to û on the side b points to; the moment of that force about the CG,
q S CN_α (x_cp − x_cg) (b × û), turns b toward û when the CP is aft; damping −(½ρVS Σ CN_αi
(x_i − x_cg)² + ṁ (x_nozzle − x_cg)²) ω; I(t) the transverse inertia. On the rail: along the
rail axis only, never sliding back, no rotation.
"""

from __future__ import annotations

import math

import numpy as np

from srtfs.core._jit import jit
from srtfs.core.atmosphere import STATE_MEMO, air_state
from srtfs.core.gravity import gravity_at
from srtfs.core.mass import about_cg, add_part
from srtfs.core.powers import MEMO
from srtfs.core.propulsion import flow_table, solid_motor
from srtfs.core.tables import axis_weight, interp_outside, table_at
from srtfs.core.wind import TABLE, gust_at, profile_factor, table_wind

STATE_SIZE = 12
E, N, U, VE, VN, VU, BX, BY, BZ, WX, WY, WZ = range(STATE_SIZE)
CANOPY_ROWS = 6
AIR_MEMO = STATE_MEMO + MEMO  # a flight's remembered powers and saturation pressure (``air``)

# the step's knob values (kn): configured value plus this step's noise, in records.KNOB_SLOTS order
K_THRUST, K_CD, K_CN, K_DENSITY, K_TEMPERATURE, K_WIND_SPEED, K_WIND_DIRECTION = range(7)
K_WIND_EAST, K_WIND_NORTH = 7, 8  # the reference wind's components (from speed and direction)
KNOBS = 9
# derived outputs of a right-hand side (aux)
A_MACH, A_QDYN, A_ALPHA, A_THRUST, A_MASS = range(5)
AUX = 5

SOLID, HYBRID = 0, 1
PLANAR, FIVE_DOF = 0, 1


@jit(inline="always")
def motor_state(t_s, p, motor, ox, fu, kind, total_impulse_ns, thrust_scale, burning):
    """(thrust N, mass kg, x_cg m, transverse inertia kg m², mass flow kg/s) at t after the
    motor's ignition (before it: -inf or negative, a full unburnt motor)."""
    s_b = p.burn_time_scale
    tau = t_s / s_b
    m, mx, mxx = add_part(0.0, 0.0, 0.0, p.dry_mass_kg, p.dry_cg_m, p.dry_inertia_kgm2)
    if kind == SOLID:
        unit, left, flow = solid_motor(tau, s_b, motor[0], motor[1], motor[2], p.propellant_mass_kg,
                                       total_impulse_ns)
        grain_k = (3.0 * p.grain_radius_m**2 + p.grain_length_m**2) / 12.0  # solid cylinder
        m, mx, mxx = add_part(m, mx, mxx, left, p.propellant_cg_m, left * grain_k)
    else:
        unit = interp_outside(tau, motor[0], motor[1], 0.0, 0.0) / s_b
        ox_left, ox_flow = flow_table(tau, s_b, ox[0], ox[1], ox[2], p.oxidizer_mass_kg)
        fu_left, fu_flow = flow_table(tau, s_b, fu[0], fu[1], fu[2], p.fuel_mass_kg)
        m, mx, mxx = add_part(m, mx, mxx, ox_left, p.oxidizer_cg_m, 0.0)
        m, mx, mxx = add_part(m, mx, mxx, fu_left, p.fuel_cg_m, 0.0)
        flow = ox_flow + fu_flow
    x_cg, inertia = about_cg(m, mx, mxx)
    if not burning:  # a step that starts at burnout has no thrust (a curve's step cut-off)
        unit, flow = 0.0, 0.0
    return unit * thrust_scale, m, x_cg, inertia, flow


@jit(inline="always")
def drag_coefficient(aero, mach, hints):
    """Power-off CD at Mach and zero angle of attack (a body under canopy)."""
    mach_axis, cd_off = aero[0], aero[2]
    i, wx = axis_weight(mach, mach_axis, aero[7], hints[0])
    hints[0] = i
    return table_at(cd_off, i, wx, 0, 0.0)


@jit(inline="always")
def coefficients(aero, mach, alpha_deg, power_on, hints):
    """(CD, CN_alpha /rad, x_cp m, damping sums c0, c1, c2 or NaN) at Mach and |alpha|: the
    tables of ``aero`` = (mach axis, alpha axis, CD off, CD on, CN_alpha, CP, damping (3, M), the
    two axes' reciprocal spacings);
    ``hints`` holds the flight's last Mach and alpha brackets."""
    mach_axis, alpha_axis, cd_off, cd_on, cna_t, cp_t, damp, per_mach, per_alpha = aero
    i, wx = axis_weight(mach, mach_axis, per_mach, hints[0])
    j, wy = axis_weight(abs(alpha_deg), alpha_axis, per_alpha, hints[1])
    hints[0], hints[1] = i, j
    cd = table_at(cd_on if power_on else cd_off, i, wx, j, wy)
    cna = table_at(cna_t, i, wx, j, wy)
    x_cp = table_at(cp_t, i, wx, j, wy)
    if damp.shape[1] == 0:
        return cd, cna, x_cp, math.nan, math.nan, math.nan
    i1 = i + 1 if damp.shape[1] > 1 else i
    c0 = (1.0 - wx) * damp[0, i] + wx * damp[0, i1]
    c1 = (1.0 - wx) * damp[1, i] + wx * damp[1, i1]
    c2 = (1.0 - wx) * damp[2, i] + wx * damp[2, i1]
    return cd, cna, x_cp, c0, c1, c2


@jit(inline="always")
def wind_at(t_s, z_agl_m, p, kn, profile, table, gust_ring, gust_state, key, memo):
    """Wind (east, north) at height z and time t: the mean profile (or table) times the gust
    factor 1 + I x(t), I the local level's turbulence intensity (the flight's where none)."""
    if profile == TABLE:
        east, north, intensity = table_wind(z_agl_m, table)
        if math.isnan(intensity):
            intensity = p.turbulence_intensity
    else:
        f = profile_factor(profile, z_agl_m, p.wind_reference_height_m, p.wind_exponent, p.wind_roughness_m,
                           memo)
        east, north, intensity = kn[K_WIND_EAST] * f, kn[K_WIND_NORTH] * f, p.turbulence_intensity
    if p.gusts != 0.0 and intensity != 0.0:
        factor = 1.0 + intensity * gust_at(t_s, gust_ring, gust_state, key)
        east, north = east * factor, north * factor
    return east, north


@jit(inline="always")
def air(t_s, z_agl_m, p, kn, layers, profile, table, gust_ring, gust_state, grav, memo):
    """(rho, speed of sound, gravity, wind east, wind north) at height z AGL; ``memo``
    (``AIR_MEMO``) the flight's remembered pressure ratio and wind-profile power."""
    alt = p.site_elevation_m + z_agl_m
    _, _, rho, a = air_state(alt, layers, p.mixing_ratio, kn[K_TEMPERATURE], memo[0:STATE_MEMO])
    g = gravity_at(grav[0], grav[1], alt)
    we, wn = wind_at(t_s, z_agl_m, p, kn, profile, table, gust_ring, gust_state, p.gust_key,
                     memo[STATE_MEMO:AIR_MEMO])
    return rho * kn[K_DENSITY], a, g, we, wn


@jit(inline="always")
def surroundings(t_s, y, p, kn, env, vehicle, burning, grav):
    """What every phase's right-hand side starts from: the air (rho, a), gravity, the motor's
    state (thrust, mass, x_cg, inertia, mass flow) and the air-relative velocity."""
    layers, profile, table, gust_ring, gust_state, memo = env
    motor, ox, fu, kind, impulse, aero, tb, t_ign, burnt = vehicle
    rho, a, g, we, wn = air(t_s, y[U], p, kn, layers, profile, table, gust_ring, gust_state, grav, memo)
    if kind == SOLID and t_s > tb >= t_ign:  # a burnt-out solid motor: the segment's constant state
        motor_now = burnt
    else:
        motor_now = motor_state(t_s - t_ign, p, motor, ox, fu, kind, impulse, kn[K_THRUST], burning)
    return rho, a, g, y[VE] - we, y[VN] - wn, y[VU], motor_now


@jit(inline="always")
def body(t_s, y, out, aux, on_rail, p, kn, vehicle, model, burning, around, rail, hints, want_aux):
    """Rail and free flight of the body: dy/dt (12) into ``out``; derived values into ``aux``;
    ``around`` what ``surroundings`` gives at (t, y)."""
    aero, tb = vehicle[5], vehicle[6]
    rho, a, g, rx, ry, rz, motor_now = around
    thrust, m, x_cg, inertia, flow = motor_now
    speed2 = rx * rx + ry * ry + rz * rz
    airspeed = math.sqrt(speed2)
    bx, by, bz = y[BX], y[BY], y[BZ]
    ux, uy, uz = rx, ry, rz  # the relative wind the angle of attack is taken from
    u_norm = airspeed
    if model == PLANAR:  # its component in the rail's vertical plane (normal (cos az, -sin az, 0))
        nx, ny = math.cos(p.azimuth_rad), -math.sin(p.azimuth_rad)
        across = ux * nx + uy * ny
        ux, uy = ux - across * nx, uy - across * ny
        u_norm = math.sqrt(ux * ux + uy * uy + uz * uz)
    cos_a = 1.0
    if u_norm > 0.0 and not on_rail:
        inv_u = 1.0 / u_norm
        ux, uy, uz = ux * inv_u, uy * inv_u, uz * inv_u
        cos_a = min(max(bx * ux + by * uy + bz * uz, -1.0), 1.0)
    # the angle itself only where a table has an alpha axis or the output grid asks for it
    alpha_deg = math.degrees(math.acos(cos_a)) if want_aux or aero[1].shape[0] > 1 else 0.0
    mach = airspeed / a
    half_rho_v_s = 0.5 * rho * airspeed * p.ref_area_m2
    qdyn = 0.5 * rho * speed2
    qs = half_rho_v_s * airspeed
    cd, cna, x_cp, c0, c1, c2 = coefficients(aero, mach, alpha_deg, burning and t_s < tb, hints)
    cd *= kn[K_CD]
    cna *= kn[K_CN]
    inv_m = 1.0 / m
    drag = half_rho_v_s * cd * inv_m  # drag / (m V) = ½ ρ V S CD / m
    ft = thrust * inv_m
    ax = -drag * rx + ft * bx
    ay = -drag * ry + ft * by
    az = -drag * rz + ft * bz - g
    if on_rail:  # along the rail axis only, never sliding back; no rotation
        along = ax * rail[0] + ay * rail[1] + az * rail[2]
        v_along = y[VE] * rail[0] + y[VN] * rail[1] + y[VU] * rail[2]
        if v_along <= 0.0 and along < 0.0:
            along = 0.0
        ax, ay, az = along * rail[0], along * rail[1], along * rail[2]
        for r in range(6, 12):
            out[r] = 0.0
    else:
        cos_u = bx * ux + by * uy + bz * uz
        nf = qs * cna * inv_m  # normal force / m per unit of (b - (b.u) u)
        if u_norm > 0.0:
            ax += nf * (bx - cos_u * ux)
            ay += nf * (by - cos_u * uy)
            az += nf * (bz - cos_u * uz)
        arm = x_cp - x_cg
        if math.isnan(c0):
            dsum = cna * arm * arm
        else:
            dsum = c2 - 2.0 * x_cg * c1 + x_cg * x_cg * c0
        damp = half_rho_v_s * dsum + flow * (p.nozzle_x_m - x_cg) ** 2
        moment = qs * cna * arm if u_norm > 0.0 else 0.0
        wx, wy, wz = y[WX], y[WY], y[WZ]
        inv_i = 1.0 / inertia
        out[BX] = wy * bz - wz * by  # db/dt = ω × b
        out[BY] = wz * bx - wx * bz
        out[BZ] = wx * by - wy * bx
        out[WX] = (moment * (by * uz - bz * uy) - damp * wx) * inv_i  # τ = M (b × û) − D ω
        out[WY] = (moment * (bz * ux - bx * uz) - damp * wy) * inv_i
        out[WZ] = (moment * (bx * uy - by * ux) - damp * wz) * inv_i
    out[E], out[N], out[U] = y[VE], y[VN], y[VU]
    out[VE], out[VN], out[VU] = ax, ay, az
    aux[A_MACH], aux[A_QDYN], aux[A_ALPHA] = mach, qdyn, 0.0 if on_rail else alpha_deg
    aux[A_THRUST], aux[A_MASS] = thrust, m


@jit(step=True, inline="always")
def deployed_area(t_s, deploy_t, devices):
    """Σ Cd·A (m²) of the open devices at t, each growing linearly over its inflation time;
    ``deploy_t`` (D,) is +inf until a device is triggered (NaN: it failed); devices (D, 6) rows as
    ``phases.DEVICE_FIELDS``."""
    area = 0.0
    for d in range(deploy_t.shape[0]):
        since = t_s - deploy_t[d]
        if not since >= 0.0:
            continue
        inflation = devices[d, 4]
        area += devices[d, 0] if since >= inflation else devices[d, 0] * (since / inflation)
    return area


@jit(inline="always")
def canopy(t_s, y, out, aux, p, kn, vehicle, around, deploy_t, devices, hints):
    """Point mass under canopy with the full wind vector: dy/dt rows 0..5 into ``out``;
    ``around`` what ``surroundings`` gives at (t, y)."""
    rho, a, g, rx, ry, rz, motor_now = around
    thrust, m = motor_now[0], motor_now[1]
    aero = vehicle[5]
    speed2 = rx * rx + ry * ry + rz * rz
    airspeed = math.sqrt(speed2)
    mach = airspeed / a
    cd_body = drag_coefficient(aero, mach, hints)
    opened = deployed_area(t_s, deploy_t, devices)
    tumbling = p.point_mass != 0.0 and opened == 0.0  # a separated lower stage with nothing open
    cda = opened + (p.tumble_cd_area_m2 * kn[K_CD] if tumbling else cd_body * kn[K_CD] * p.ref_area_m2)
    k = rho * cda * airspeed * (0.5 / m)  # (the mass's division off the chain from the state)
    out[E], out[N], out[U] = y[VE], y[VN], y[VU]
    out[VE], out[VN], out[VU] = -k * rx, -k * ry, -k * rz - g
    if thrust != 0.0:  # a motor still burning under an open canopy pushes along the flight path
        speed = math.sqrt(y[VE] * y[VE] + y[VN] * y[VN] + y[VU] * y[VU])
        push = thrust / m
        if speed > 1e-9:
            push /= speed
            out[VE], out[VN], out[VU] = out[VE] + push * y[VE], out[VN] + push * y[VN], out[VU] + push * y[VU]
        else:  # at rest (opened on the pad): straight up
            out[VU] += push
    if out[VU] < 0.0 and y[U] <= 0.0 and t_s < vehicle[6] and y[VE] == 0.0 and y[VN] == 0.0 and y[VU] == 0.0:
        out[VE] = out[VN] = out[VU] = 0.0  # at rest on the pad before burnout: the ground holds it
    aux[A_MACH], aux[A_QDYN], aux[A_ALPHA], aux[A_THRUST], aux[A_MASS] = mach, 0.5 * rho * speed2, 0.0, thrust, m


__all__ = ["body", "canopy", "motor_state", "coefficients", "deployed_area", "np"]
