"""The pieces of a kernel step, each a small ``@jit`` function of one flight: the right-hand side
of the flight's phase, the step's knob values (noise), the next time event, the canopy step
size, the output-grid record, the blow-up test, which events need the step's end derivative,
and the segments of a multi-stage path (what the vehicle is after a separation; whether an
upper stage may ignite). ``kernel.fly_one`` strings them together.
"""

from __future__ import annotations

import math

import numpy as np

from srtfs.core import rng
from srtfs.core._jit import jit
from srtfs.core.dynamics import (
    A_ALPHA,
    A_MACH,
    A_MASS,
    A_QDYN,
    A_THRUST,
    BX,
    BZ,
    K_CD,
    K_CN,
    K_DENSITY,
    K_TEMPERATURE,
    K_THRUST,
    K_WIND_DIRECTION,
    K_WIND_EAST,
    K_WIND_NORTH,
    K_WIND_SPEED,
    VE,
    VN,
    VU,
    E,
    N,
    U,
    body,
    canopy,
    motor_state,
    surroundings,
)
from srtfs.core.phases import (
    CANOPY,
    DEV_ALTITUDE,
    DEV_DELAY,
    DEV_TIME,
    DIVERGED,
    RAIL,
    SEP_BURNOUT,
    SEP_TIME,
    ST_IGNITION_FAILED,
    ST_INHIBIT_ALTITUDE,
    ST_INHIBIT_SPEED,
    ST_INHIBIT_TILT,
    TIME_TOL_S,
    TRIG_ALTITUDE,
    TRIG_APOGEE,
    TRIG_TIME,
)
from srtfs.core.wind import wind_from

# noise processes
P_GAUSSIAN, P_UNIFORM, P_WIENER = range(3)
PROCESS_CODES = {"gaussian": P_GAUSSIAN, "uniform": P_UNIFORM, "wiener": P_WIENER}


@jit(inline="always")
def _rhs(phase, t_s, y, out, aux, p, kn, env, vehicle, model, burning, grav, rail, deploy_t, dev, hints,
         want_aux):
    """The phase's right-hand side at (t, y); the air, gravity and motor it starts from are
    evaluated once, ahead of the phase's branch (one inlined copy of them in the kernel)."""
    around = surroundings(t_s, y, p, kn, env, vehicle, burning, grav)
    if phase == CANOPY:
        canopy(t_s, y, out, aux, p, kn, vehicle, around, deploy_t, dev, hints)
    else:
        body(t_s, y, out, aux, phase == RAIL, p, kn, vehicle, model, burning, around, rail, hints, want_aux)


@jit(inline="always")
def _base_knobs(p, kn):
    kn[K_THRUST], kn[K_CD], kn[K_CN] = p.thrust_scale, p.cd_scale, p.cn_scale
    kn[K_DENSITY], kn[K_TEMPERATURE] = p.density_scale, p.temperature_offset_k
    kn[K_WIND_SPEED], kn[K_WIND_DIRECTION] = p.wind_speed_mps, p.wind_direction_deg


@jit(inline="always")
def _wind_noisy(knob):
    """Whether a noise term moves the reference wind's speed or direction (then its east and
    north components are formed every step)."""
    for k in range(knob.shape[0]):
        if knob[k] == K_WIND_SPEED or knob[k] == K_WIND_DIRECTION:
            return True
    return False


@jit(inline="always")
def _noise(kn, walk, walk_next, keys, counter, h, knob, process, scale, word, wind_noisy, burning, canopy):
    """This step's knob values: the flight's values plus each noise term's draw for step
    ``counter`` (a Wiener term holds its walk through the step, then moves σ √h ξ); the wind's
    components follow a noisy speed or direction (else they keep the flight's). Term k draws
    from ``keys[k]``: the flight's own key, but for a Sobol design's column of that term.

    A draw is a pure function of (flight, term, step), so a memoryless term whose knob does not
    act in this step is not drawn: thrust outside a burn (no thrust to scale), the normal force
    under canopy (a point mass). A Wiener term always moves (its walk carries on)."""
    for k in range(knob.shape[0]):
        if process[k] != P_WIENER and ((knob[k] == K_THRUST and not burning) or (knob[k] == K_CN and canopy)):
            continue
        u = rng.uniform(keys[k], word[k], counter)  # (a normal is ndtri of it: ``rng.normal``, inlined once)
        if process[k] == P_UNIFORM:
            kn[knob[k]] += scale[k] * (2.0 * u - 1.0)
        else:
            z = rng.ndtri(u)
            if process[k] == P_GAUSSIAN:
                kn[knob[k]] += scale[k] * z
            else:
                kn[knob[k]] += walk[k]
                walk_next[k] = walk[k] + scale[k] * math.sqrt(h) * z
    if wind_noisy:
        kn[K_WIND_EAST], kn[K_WIND_NORTH] = wind_from(kn[K_WIND_SPEED], kn[K_WIND_DIRECTION])


@jit(inline="always")
def _held_at_zero(kn):
    """A scale is never negative: a noisy one (a random walk's wander) is held at 0 there."""
    kn[K_THRUST], kn[K_CD] = max(kn[K_THRUST], 0.0), max(kn[K_CD], 0.0)
    kn[K_CN], kn[K_DENSITY] = max(kn[K_CN], 0.0), max(kn[K_DENSITY], 0.0)


@jit(inline="always")
def _next_knot(t_s, knots, t_ign, s_b, tb):
    """The thrust curve's next knot after t during the burn (``knots`` its time axis, stretched
    by ``s_b`` from the ignition at ``t_ign``), else inf: a step ends on each of the curve's
    kinks, so the integration never straddles one and a peak the curve holds for less than a
    step is seen by the maxima. A binary search: measured curves may hold hundreds of knots."""
    j = np.searchsorted(knots, (t_s + TIME_TOL_S - t_ign) / s_b, side="right")
    if j < knots.shape[0]:
        when = t_ign + knots[j] * s_b
        if when < tb - TIME_TOL_S:
            return when
    return math.inf


@jit(inline="always")
def _next_time_event(t_s, max_time, tb, burnout_done, apogee_t, deploy_t, dev, triggers, n_dev, t_other,
                     knots, t_ign, s_b):
    """The earliest pending time event after t: max_time, burnout and the thrust curve's knots
    before it, a timed separation or an ignition (``t_other``), timed deployments, and the
    openings of devices already triggered (an altitude trigger opens its delay later)."""
    te = max_time
    if not burnout_done and tb > t_s + TIME_TOL_S:
        te = min(te, min(tb, _next_knot(t_s, knots, t_ign, s_b, tb)))
    if t_other > t_s + TIME_TOL_S:
        te = min(te, t_other)
    for d in range(n_dev):
        if math.isinf(deploy_t[d]):
            trig = triggers[d]
            when = math.inf
            if trig == TRIG_TIME:
                when = dev[d, DEV_TIME] + dev[d, DEV_DELAY]
            elif trig == TRIG_APOGEE and not math.isnan(apogee_t):
                when = apogee_t + dev[d, DEV_DELAY]
            if when > t_s + TIME_TOL_S:
                te = min(te, when)
        elif deploy_t[d] > t_s + TIME_TOL_S:
            te = min(te, deploy_t[d])
    return te


@jit(inline="always")
def _canopy_step(drag_rate, dt, descent_dt):
    """descent_dt where the drag time constant allows it (k h ≤ 1), else dt, halved until stable;
    right after an opening (rate unknown, inf) dt. Every level divides the output grid."""
    h = descent_dt if drag_rate * descent_dt <= 1.0 else dt
    if not math.isinf(drag_rate) and drag_rate * dt > 1.0:
        h = dt * 2.0 ** -math.ceil(math.log2(drag_rate * dt))
    return h


@jit(step=True)
def _record(samples, b, j, cap, y, k0, aux, phase, downrange):
    """The output-grid values of one sample (TRAJECTORY_VARS order) into samples[b, :, j]."""
    if j >= cap:
        return
    vx, vy, vz = y[VE], y[VN], y[VU]
    s = samples[b]
    s[0, j], s[1, j], s[2, j] = y[E], y[N], y[U]
    s[3, j] = math.sqrt(vx * vx + vy * vy + vz * vz)
    s[4, j] = vz
    s[5, j] = math.sqrt(k0[VE] ** 2 + k0[VN] ** 2 + k0[VU] ** 2)
    s[6, j] = aux[A_MACH]
    if phase == CANOPY:
        s[7, j] = math.degrees(math.atan2(vz, math.hypot(vx, vy)))
    else:  # the body axis above the downrange horizontal, in the rail's vertical plane
        s[7, j] = math.degrees(math.atan2(y[BZ], y[BX] * downrange[0] + y[BX + 1] * downrange[1]))
    s[8, j], s[9, j], s[10, j], s[11, j] = aux[A_ALPHA], aux[A_QDYN], aux[A_THRUST], aux[A_MASS]


@jit(inline="always")
def _accept(y1, y, rows, ascent):
    """The step's end state into y; in the ascent, the body axis kept a unit vector."""
    for r in range(rows):
        y[r] = y1[r]
    if ascent:
        nb = math.sqrt(y[BX] ** 2 + y[BX + 1] ** 2 + y[BZ] ** 2)
        y[BX], y[BX + 1], y[BZ] = y[BX] / nb, y[BX + 1] / nb, y[BZ] / nb


@jit(inline="always")
def _diverged(y, rows):
    bad = False
    for r in range(rows):  # (no early exit: one branch after the loop)
        bad |= not abs(y[r]) <= DIVERGED  # NaN fails the comparison too
    return bad


@jit(inline="always")
def _lands(z0, z1):
    """Whether a free step from height z0 to z1 (AGL) lands: it crosses z = 0 going down, or
    moves down from the ground or below it (a canopy open on the pad, too weak a push to climb;
    a body released below the pad by a rail it sank on)."""
    return z1 <= 0.0 and (z0 > 0.0 or z1 < z0)


@jit(inline="always")
def _needs_end(phase, y, y1, rail, rail_length_m, apogee_done, deploy_t, dev, triggers, t, h, apogee_t,
               n_dev, sep_altitude):
    """Whether this step may hold an event whose location needs f(t + h, y1): a state event
    (rail exit, apogee, landing, an altitude separation or deployment) or a time event inside
    the step."""
    if phase == RAIL:
        return y1[E] * rail[0] + y1[N] * rail[1] + y1[U] * rail[2] >= rail_length_m
    apo = not apogee_done and y[VU] >= 0.0 and y1[VU] < 0.0
    if apo or _lands(y[U], y1[U]) or (y[U] < sep_altitude and y1[U] >= sep_altitude):
        return True
    for d in range(n_dev):
        if not math.isinf(deploy_t[d]):
            continue
        trig = triggers[d]
        if trig == TRIG_ALTITUDE:
            if (apogee_done or apo) and y1[U] <= dev[d, DEV_ALTITUDE]:
                return True
        else:
            when = dev[d, DEV_TIME] + dev[d, DEV_DELAY] if trig == TRIG_TIME else apogee_t + dev[d, DEV_DELAY]
            if when < t + h - 1e-12:
                return True
    return False


@jit(step=True)
def _segment_state(p, t_s, t_ign_before, motors, oxs, fus, config_f):
    """(configuration, ignition time, burnout time, motor state once burnt out) of the segment
    entered at t: a separated body that tumbles keeps the motor it had; an upper stage ignites
    its delay after separation, or at its time. Scalars only: a ``step`` function never hands
    an array to its caller."""
    c = int(p.config_index)
    if p.point_mass != 0.0 or t_s == 0.0:
        t_ign = t_ign_before
    elif not math.isnan(p.ignition_time_s):  # never before the separation it follows
        t_ign = max(p.ignition_time_s, t_s)
    else:
        t_ign = t_s + p.ignition_delay_s
    tb = t_ign + config_f[c, 1] * p.burn_time_scale
    burnt = motor_state(math.inf, p, motors[c], oxs[c], fus[c], int(config_f[c, 2]), config_f[c, 0], 1.0, False)
    return c, t_ign, tb, burnt


@jit(inline="always")
def _segment(p, t_s, t_ign_before, motors, oxs, fus, aeros, config_f, si):
    """The vehicle of a flight's segment entered at t (a stack, or a body after separation):
    its configuration's tables, its motor's ignition and burnout times and its motor state once
    burnt out (``dynamics.surroundings``); the views are taken here, in the caller."""
    c, t_ign, tb, burnt = _segment_state(p, t_s, t_ign_before, motors, oxs, fus, config_f)
    aero = (aeros[0][c], aeros[1][c], aeros[2][c], aeros[3][c], aeros[4][c], aeros[5][c], aeros[6][c],
            aeros[7][c], aeros[8][c])
    return (motors[c], oxs[c], fus[c], int(config_f[c, 2]), config_f[c, 0], aero, tb, t_ign, burnt)


@jit(inline="always")
def _sep_time(p, tb, sep_at):
    """The time of the separation ending the segment: burnout, a time, or (``sep_at``, NaN
    until then) the crossing of its altitude, each plus its delay; NaN while it is not known or
    when the segment does not separate."""
    trig = p.separation_trigger
    if trig == SEP_BURNOUT:  # (a motor that never lit, tb = -inf, never burns out)
        return tb + p.separation_delay_s if tb > -math.inf else math.nan
    if trig == SEP_TIME:
        return p.separation_time_s + p.separation_delay_s
    return sep_at


@jit(inline="always")
def _ignite(p, y, vehicle, tb, burnout_done, code):
    """An upper stage's ignition at state y: (vehicle, tb, burnout_done, the flight's code, lit).
    Refused by its inhibits or its drawn failure, its motor never burns (burnout at -inf, its
    ignition at +inf); the flight's code keeps the first refusal of its path (a middle stage's
    failure is not hidden by the stage above it lighting)."""
    refused = _inhibited(p, y)
    if refused == 0:
        return vehicle, tb, burnout_done, code, True
    unlit = (vehicle[0], vehicle[1], vehicle[2], vehicle[3], vehicle[4], vehicle[5], -math.inf, math.inf,
             vehicle[8])
    return unlit, -math.inf, True, code if code != 0 else refused, False


@jit(inline="always")
def _inhibited(p, y):
    """The status code of an ignition its inhibits forbid (tilt from vertical, speed, altitude)
    or that fails although they allow it (the drawn failure: an igniter never fired cannot
    fail), else 0. A separated body is a point mass tumbling with no attitude: any tilt limit
    refuses it."""
    tilt = math.pi if p.point_mass != 0.0 else math.acos(min(max(y[BZ], -1.0), 1.0))
    if tilt > p.ignition_max_tilt_rad:
        return ST_INHIBIT_TILT
    if math.sqrt(y[VE] ** 2 + y[VN] ** 2 + y[VU] ** 2) < p.ignition_min_speed_mps:
        return ST_INHIBIT_SPEED
    if y[U] < p.ignition_min_altitude_m:
        return ST_INHIBIT_ALTITUDE
    if p.ignition_failed != 0.0:
        return ST_IGNITION_FAILED
    return 0
