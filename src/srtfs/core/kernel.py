"""The flight kernel: one flight from the rail to the ground, and a block of flights in parallel.

``fly_one`` steps one flight with RKF45 (fixed ``dt``/``descent_dt`` steps aligned to the
output grid and to time events, or the adaptive mode), evaluating the phase table's
right-hand side (``phases``, ``dynamics``). State events (rail exit, apogee, altitude
deployment, landing) are located on the step's cubic Hermite interpolant and the flight is
moved back to the earliest switching one; time events (burnout, timed deployments, max_time)
end a step exactly. Per-step noise and gusts come from the flight's own counter-based stream,
so a flight's numbers never depend on the block, chunk, thread or worker it is flown in.

``fly_block`` runs ``fly_one`` over a block of flights with ``prange``; each flight writes only
its own rows (events, status, output-grid samples), so the result is the same whatever the
thread count. ``merge_history`` folds the block's samples into the streamed statistics in
flight order.
"""

from __future__ import annotations

import math

import numpy as np

from srtfs.core._jit import jit, prange
from srtfs.core.dynamics import (
    A_MACH,
    A_QDYN,
    AIR_MEMO,
    AUX,
    BX,
    BZ,
    CANOPY_ROWS,
    K_WIND_DIRECTION,
    K_WIND_EAST,
    K_WIND_NORTH,
    K_WIND_SPEED,
    KNOBS,
    STATE_SIZE,
    VE,
    VN,
    VU,
    WX,
    E,
    N,
    U,
)
from srtfs.core.gravity import gravity_coefficients
from srtfs.core.integrate import (
    C,
    adapt_factor,
    error_norm_1d,
    hermite,
    hermite_root,
    solution,
    stage_state,
)
from srtfs.core.phases import (
    ASCENT,
    CANOPY,
    DEV_ALTITUDE,
    DEV_DELAY,
    DEV_FAILED,
    DEV_TIME,
    DONE,
    RAIL,
    SEP_ALTITUDE,
    ST_NAN,
    ST_NO_APOGEE,
    ST_NO_SEPARATION,
    ST_OK,
    ST_RAIL,
    ST_TIMEOUT,
    TIME_TOL_S,
    TRIG_ALTITUDE,
    TRIG_APOGEE,
    TRIG_TIME,
)
from srtfs.core.records import EVENT_NAMES
from srtfs.core.steps import (
    _accept,
    _base_knobs,
    _canopy_step,
    _diverged,
    _held_at_zero,
    _ignite,
    _lands,
    _needs_end,
    _next_time_event,
    _noise,
    _record,
    _rhs,
    _segment,
    _sep_time,
    _wind_noisy,
)
from srtfs.core.wind import GUST_RING, gust_start, wind_from

_EV = {name: k for k, name in enumerate(EVENT_NAMES)}
I_RAIL_T, I_RAIL_V = _EV["rail_exit_time_s"], _EV["rail_exit_speed_mps"]
I_BURNOUT = _EV["burnout_time_s"]
I_APO_T, I_APO_Z, I_APO_E, I_APO_N = (_EV[k] for k in ("apogee_time_s", "apogee_agl_m", "apogee_east_m",
                                                       "apogee_north_m"))
I_MAX_V, I_MAX_M, I_MAX_A, I_MAX_Q = (_EV[k] for k in ("max_speed_mps", "max_mach", "max_acceleration_mps2",
                                                       "max_dynamic_pressure_pa"))
I_DROGUE, I_MAIN = _EV["drogue_time_s"], _EV["main_time_s"]
I_SEPARATION, I_IGNITION = _EV["separation_time_s"], _EV["ignition_time_s"]
I_LAND_T, I_LAND_E, I_LAND_N, I_LAND_V = (_EV[k] for k in ("landing_time_s", "landing_east_m",
                                                           "landing_north_m", "landing_speed_mps"))

# settings: floats (sf) and integers (si)
F_DT, F_DESCENT_DT, F_OUTPUT_DT, F_MAX_TIME, F_RTOL, F_ATOL = range(6)
SF_SIZE = 6
C_IMPULSE, C_CURVE_END, C_KIND = range(3)  # per vehicle configuration (config_f)
S_ADAPTIVE, S_EXTRAPOLATE, S_MODEL, S_PROFILE, S_DROGUE, S_MAIN = range(6)
SI_SIZE = 6


END = 6  # the row of k holding f(t + h, y1)


@jit(inline="always")
def _copy(src, dst):
    for r in range(src.shape[0]):
        dst[r] = src[r]


@jit(inline="always")
def work_size(n_terms, n_devices):
    """Floats of scratch ``fly_one`` needs: its state, stage and knob arrays, carved at its start."""
    return 3 + 2 + 2 + GUST_RING + 3 + AIR_MEMO + 2 * n_terms + KNOBS + 4 * STATE_SIZE + (END + 1) * STATE_SIZE \
        + 2 * AUX + 2 * n_devices


@jit(step=True)
def fly_one(i, b, fp, devices, triggers, layers, wind_tables, wind_index, motors, oxs, fus, aeros, config_f,
            sf, si, noise_knob, noise_process, noise_scale, noise_word, noise_keys, events, status, steps, samples,
            work, hints):
    """Fly flight path i (block row b) to the ground: segment after segment (the stack, then
    the body this path follows after each separation); returns its output-grid sample count.

    ``work`` (``work_size`` floats) and ``hints`` (2 integers) are the flight's scratch, given by
    the block loop: the step loop itself never creates an array (it is compiled without
    reference counting, ``jit(step=True)``)."""
    seg = 0
    p = fp[i, 0]
    n_seg = int(p.n_segments)
    dev = devices[i]
    n_dev = dev.shape[0] if n_seg == 1 else 0  # only the last segment's body deploys recovery
    ev = events[i]
    ev[:] = math.nan
    cap = samples.shape[2]
    dt, descent_dt, output_dt, max_time = sf[F_DT], sf[F_DESCENT_DT], sf[F_OUTPUT_DT], sf[F_MAX_TIME]
    inv_dt, inv_descent, inv_output = 1.0 / dt, 1.0 / descent_dt, 1.0 / output_dt
    adaptive, extrapolate, model = si[S_ADAPTIVE] != 0, si[S_EXTRAPOLATE] != 0, si[S_MODEL]
    stages = 6 if adaptive or extrapolate else 5
    vehicle = _segment(p, 0.0, 0.0, motors, oxs, fus, aeros, config_f, si)
    tb, t_ign = vehicle[6], 0.0
    pending_ignition = False  # an upper stage's motor waits for its ignition (inhibits checked then)
    ign_code = 0
    ce, se = math.cos(p.elevation_rad), math.sin(p.elevation_rad)
    n_terms = noise_knob.shape[0]
    term_keys = noise_keys[i]  # the key each noise term draws from
    o = 0
    rail, o = work[o:o + 3], o + 3
    downrange, o = work[o:o + 2], o + 2
    grav, o = work[o:o + 2], o + 2
    ring, o = work[o:o + GUST_RING], o + GUST_RING
    gstate, o = work[o:o + 3], o + 3
    memo, o = work[o:o + AIR_MEMO], o + AIR_MEMO
    walk, o = work[o:o + n_terms], o + n_terms
    walk_next, o = work[o:o + n_terms], o + n_terms
    kn, o = work[o:o + KNOBS], o + KNOBS
    y, o = work[o:o + STATE_SIZE], o + STATE_SIZE
    y1, o = work[o:o + STATE_SIZE], o + STATE_SIZE
    yi, o = work[o:o + STATE_SIZE], o + STATE_SIZE
    err, o = work[o:o + (STATE_SIZE if adaptive else 0)], o + STATE_SIZE
    k, o = work[o:o + (END + 1) * STATE_SIZE].reshape((END + 1, STATE_SIZE)), o + (END + 1) * STATE_SIZE
    aux, o = work[o:o + AUX], o + AUX
    aux1, o = work[o:o + AUX], o + AUX
    deploy_t, o = work[o:o + dev.shape[0]], o + dev.shape[0]  # +inf: not triggered; NaN: failed
    s_dep = work[o:o + dev.shape[0]]
    rail[0], rail[1], rail[2] = ce * math.sin(p.azimuth_rad), ce * math.cos(p.azimuth_rad), se
    downrange[0], downrange[1] = math.sin(p.azimuth_rad), math.cos(p.azimuth_rad)
    grav[0], grav[1] = gravity_coefficients(p.latitude_deg)
    ring[:] = 0.0
    gstate[:] = 0.0
    if p.gusts != 0.0:
        gust_start(ring, gstate, p.gust_key)
    memo[:] = math.nan  # nothing remembered yet
    env = (layers[i], si[S_PROFILE], wind_tables[wind_index[i]], ring, gstate, memo)
    walk[:] = 0.0
    walk_next[:] = 0.0
    y[:] = 0.0
    y[BX], y[BX + 1], y[BZ] = rail[0], rail[1], rail[2]
    k[:, :] = 0.0  # rows: the six stages, then the step's end
    hints[:] = 0  # the last Mach and alpha brackets (table searches start there)
    wind_noisy = _wind_noisy(noise_knob)  # else the reference wind's components once, here
    _base_knobs(p, kn)
    kn[K_WIND_EAST], kn[K_WIND_NORTH] = wind_from(kn[K_WIND_SPEED], kn[K_WIND_DIRECTION])
    for d in range(dev.shape[0]):
        deploy_t[d] = math.nan if dev[d, DEV_FAILED] != 0.0 else math.inf
    phase = RAIL
    t = 0.0
    counter = np.uint64(0)
    h_adapt = math.nan
    drag_rate = math.inf
    apogee_done, burnout_done = False, False
    last_j = -1
    te = -math.inf  # the next time event (none searched yet)
    sep_at = math.nan  # an altitude separation's time once its altitude is crossed (plus its delay)
    peak_v2 = peak_mach = peak_a2 = peak_q = -math.inf
    code = ST_TIMEOUT
    while phase != DONE:
        rows = CANOPY_ROWS if phase == CANOPY else STATE_SIZE
        # -- the step's size: the grid, time events, the adaptive controller -------------------
        h_nom = _canopy_step(drag_rate, dt, descent_dt) if phase == CANOPY else dt
        if adaptive:
            h = h_adapt if not math.isnan(h_adapt) else h_nom
        else:  # (reciprocals of the two usual steps kept: no division on the step's chain)
            per_h = inv_dt if h_nom == dt else inv_descent if h_nom == descent_dt else 1.0 / h_nom
            h = (math.floor(t * per_h + 1e-7) + 1.0) * h_nom - t
        grid_next = (math.floor(t * inv_output + 1e-9) + 1.0) * output_dt  # steps end on the grid
        h = min(h, grid_next - t)
        if te <= t + TIME_TOL_S:  # reached, or an event moved the times (te = -inf): search again
            sep = _sep_time(p, tb, sep_at) if seg < n_seg - 1 else math.nan
            t_other = t_ign if pending_ignition and not sep <= t_ign else sep  # the earlier (NaN: not known)
            te = _next_time_event(t, max_time, tb, burnout_done, ev[I_APO_T], deploy_t, dev, triggers, n_dev,
                                  t_other, vehicle[0][0], vehicle[7], p.burn_time_scale)
            if sep <= t + TIME_TOL_S:  # a separation due on entering the segment: this step, at its start
                te = t
        if te - t > TIME_TOL_S:
            h = min(h, te - t)
        burning = t < tb - TIME_TOL_S and t >= t_ign - TIME_TOL_S
        _base_knobs(p, kn)
        _noise(kn, walk, walk_next, term_keys, counter, h, noise_knob, noise_process, noise_scale, noise_word,
               wind_noisy, burning, phase == CANOPY)
        if n_terms != 0:
            _held_at_zero(kn)
        # -- the stages (one right-hand side call site: the kernel inlines it once) -------------
        # stage 0 at (t, y); stages 1..S-1 at (t + c_i h, y_i); then, only when an event must be
        # located, row END at the step's end (t + h, y1) for the Hermite interpolant.
        s = 0
        need_end = False
        rejected = False
        blown = False
        pos = t * inv_output
        j_grid = int(round(pos))
        on_grid = abs(pos - j_grid) < 1e-6 and j_grid > last_j  # this step starts on the output grid
        while True:
            if s == 0:
                ts = t
                _copy(y, yi)
            elif s < stages:
                ts = t + C[s] * h
                if rows == STATE_SIZE:  # (trip counts the compiler knows: two unrolled copies)
                    stage_state(y, k, s, h, STATE_SIZE, yi)
                else:
                    stage_state(y, k, s, h, CANOPY_ROWS, yi)
            else:
                ts = t + h
                _copy(y1, yi)
            _rhs(phase, ts, yi, k[s], aux if s == 0 else aux1, p, kn, env, vehicle, model, burning, grav,
                 rail, deploy_t, dev, hints, s == 0 and on_grid)  # (the angle of attack: recorded only)
            if s == 0:
                peak_v2 = max(peak_v2, y[VE] ** 2 + y[VN] ** 2 + y[VU] ** 2)
                peak_mach, peak_q = max(peak_mach, aux[A_MACH]), max(peak_q, aux[A_QDYN])
                if phase != CANOPY:  # (acceleration: a canopy's opening shock is not modelled)
                    peak_a2 = max(peak_a2, k[0, VE] ** 2 + k[0, VN] ** 2 + k[0, VU] ** 2)
                if on_grid:
                    for jj in range(last_j + 1, j_grid + 1):  # (no gap in practice: steps end on the grid)
                        _record(samples, b, jj, cap, y, k[0], aux, phase, downrange)
                    last_j = j_grid
                if phase == CANOPY:  # drag rate |a + g| / |v| sets the next step under canopy
                    ax, ay, az = k[0, VE], k[0, VN], k[0, VU] + 9.80665
                    v2 = max(y[VE] ** 2 + y[VN] ** 2 + y[VU] ** 2, 1.0)
                    drag_rate = math.sqrt((ax * ax + ay * ay + az * az) / v2)
            if s == stages - 1:
                if rows == STATE_SIZE:
                    solution(y, k, h, STATE_SIZE, extrapolate, y1, err)
                else:  # the rows a canopy does not step keep y's values
                    for r in range(CANOPY_ROWS, STATE_SIZE):
                        y1[r] = y[r]
                    solution(y, k, h, CANOPY_ROWS, extrapolate, y1, err)
                if adaptive:
                    norm = error_norm_1d(err, y, y1, rows, STATE_SIZE, sf[F_RTOL], sf[F_ATOL])
                    h_adapt = h * adapt_factor(norm)
                    if not (norm <= 1.0 or h < 1e-6):
                        rejected = True  # the same counter, walk and time again, a smaller step
                        break
                blown = _diverged(y1, rows)
                if blown:
                    break
                sep_alt = p.separation_altitude_m if seg < n_seg - 1 and \
                    p.separation_trigger == SEP_ALTITUDE and math.isnan(sep_at) else math.inf
                need_end = _needs_end(phase, y, y1, rail, p.rail_length_m, apogee_done, deploy_t, dev,
                                      triggers, t, h, ev[I_APO_T], n_dev, sep_alt)
                if not need_end:
                    break
                s = END
            elif s == END:
                break
            else:
                s += 1
        if rejected:
            continue
        counter += np.uint64(1)
        _copy(walk_next, walk)
        t_new = t + h
        # -- events -------------------------------------------------------------------------------
        if blown:
            code, phase = ST_NAN, DONE
            break
        if not need_end and phase != RAIL and t_new < te - TIME_TOL_S:
            # a quiet step: no state event crossed (``_needs_end``) and no time event reached
            t = t_new
            _accept(y1, y, rows, phase == ASCENT)
            continue
        f1 = k[END]
        s_rail = s_apo = s_land = math.inf
        free = phase != RAIL
        rail_c = False
        if phase == RAIL:
            along1 = y1[E] * rail[0] + y1[N] * rail[1] + y1[U] * rail[2]
            if along1 >= p.rail_length_m:
                rail_c = True
                g0 = p.rail_length_m - (y[E] * rail[0] + y[N] * rail[1] + y[U] * rail[2])
                d0 = -(k[0, E] * rail[0] + k[0, N] * rail[1] + k[0, U] * rail[2])
                d1 = -(f1[E] * rail[0] + f1[N] * rail[1] + f1[U] * rail[2])
                s_rail = hermite_root(g0, d0, p.rail_length_m - along1, d1, h)
        apo_c = free and not apogee_done and y[VU] >= 0.0 and y1[VU] < 0.0
        land_c = free and _lands(y[U], y1[U])
        apo_z = apo_e = apo_n = math.nan
        if apo_c:
            s_apo = hermite_root(y[VU], k[0, VU], y1[VU], f1[VU], h)
            apo_z = hermite(y[U], k[0, U], y1[U], f1[U], h, s_apo)
            apo_e = hermite(y[E], k[0, E], y1[E], f1[E], h, s_apo)
            apo_n = hermite(y[N], k[0, N], y1[N], f1[N], h, s_apo)
        if land_c:  # (from below the ground: at once)
            s_land = hermite_root(y[U], k[0, U], y1[U], f1[U], h) if y[U] >= 0.0 else 0.0
        t_apogee = t + s_apo * h if apo_c else ev[I_APO_T]
        s_sep = math.inf  # a separation ending this segment: at a time, or at an altitude climbing
        if seg < n_seg - 1:
            when = _sep_time(p, tb, sep_at)
            if not math.isnan(when):
                if when <= t + h + 1e-12:
                    s_sep = min(max((when - t) / h, 0.0), 1.0) if h > 0.0 else 0.0
            elif p.separation_trigger == SEP_ALTITUDE and y[U] < p.separation_altitude_m <= y1[U]:
                alt = p.separation_altitude_m
                s_cross = hermite_root(y[U] - alt, k[0, U], y1[U] - alt, f1[U], h)
                if p.separation_delay_s > 0.0:  # the separation itself is a time event, later
                    sep_at, te = t + s_cross * h + p.separation_delay_s, -math.inf
                else:
                    s_sep = s_cross
        for d in range(dev.shape[0]):
            s_dep[d] = math.inf
            if d >= n_dev or not math.isinf(deploy_t[d]):
                continue
            trig = triggers[d]
            if trig == TRIG_ALTITUDE:
                alt = dev[d, DEV_ALTITUDE]
                if free and (apogee_done or apo_c) and y1[U] <= alt:
                    if apo_c and y[U] <= alt:
                        s_dep[d] = s_apo  # already below the altitude at apogee
                    elif y[U] > alt:
                        s_dep[d] = hermite_root(y[U] - alt, k[0, U], y1[U] - alt, f1[U], h)
                    elif apogee_done:
                        s_dep[d] = 0.0
            else:
                when = dev[d, DEV_TIME] + dev[d, DEV_DELAY] if trig == TRIG_TIME else \
                    t_apogee + dev[d, DEV_DELAY] if trig == TRIG_APOGEE else math.nan
                if when <= t + h + 1e-12:
                    s_dep[d] = min(max((when - t) / h, 0.0), 1.0) if h > 0.0 else 0.0
        s_sw = min(min(s_rail, s_land), s_sep)
        for d in range(dev.shape[0]):
            s_sw = min(s_sw, s_dep[d])
        if s_sw < 1.0:  # back to the earliest switching event, on the step's Hermite
            for r in range(rows):
                y1[r] = hermite(y[r], k[0, r], y1[r], f1[r], h, s_sw)
            t_new = t + s_sw * h
        # -- apply them ---------------------------------------------------------------------------
        if rail_c and s_rail <= s_sw:
            phase = ASCENT
            ev[I_RAIL_T] = t_new
            ev[I_RAIL_V] = math.sqrt(y1[VE] ** 2 + y1[VN] ** 2 + y1[VU] ** 2)
            y1[WX:] = 0.0
        if apo_c and s_apo <= s_sw + 1e-12:
            apogee_done = True
            te = -math.inf
            ev[I_APO_T] = t + s_apo * h
            ev[I_APO_Z], ev[I_APO_E], ev[I_APO_N] = apo_z, apo_e, apo_n
        if not burnout_done and t_new >= tb - TIME_TOL_S:  # (under canopy too: the motor still pushes)
            burnout_done, te = True, -math.inf
            ev[I_BURNOUT] = tb  # (the last motor's burnout on a multi-stage path)
        for d in range(dev.shape[0]):
            if s_dep[d] < math.inf and s_dep[d] <= s_sw + 1e-12:
                deploy_t[d] = t_new + (dev[d, DEV_DELAY] if triggers[d] == TRIG_ALTITUDE else 0.0)
                te = -math.inf
                drag_rate = math.inf
                if phase != CANOPY:
                    phase = CANOPY
        if pending_ignition and t_new >= t_ign - TIME_TOL_S:  # the upper stage's ignition, if allowed
            pending_ignition, te = False, -math.inf
            vehicle, tb, burnout_done, ign_code, lit = _ignite(p, y1, vehicle, tb, burnout_done, ign_code)
            if lit:
                ev[I_IGNITION] = t_ign
        if s_sep < math.inf and s_sep <= s_sw + 1e-12:  # into the next segment's body
            ev[I_SEPARATION] = t_new  # (the last on the path: when this body began to fly alone)
            seg, te, sep_at = seg + 1, -math.inf, math.nan
            p = fp[i, seg]
            n_dev = dev.shape[0] if seg == n_seg - 1 else 0
            vehicle = _segment(p, t_new, t_ign, motors, oxs, fus, aeros, config_f, si)
            tb, t_ign = vehicle[6], vehicle[7]
            burnout_done = tb <= t_new
            pending_ignition = p.point_mass == 0.0 or pending_ignition  # (a body left unlit keeps its own)
            if pending_ignition and t_ign <= t_new + TIME_TOL_S:  # no delay: its inhibits now
                pending_ignition = False
                vehicle, tb, burnout_done, ign_code, lit = _ignite(p, y1, vehicle, tb, burnout_done, ign_code)
                if lit:
                    ev[I_IGNITION] = t_ign
            if p.point_mass != 0.0 and phase != CANOPY:  # a separated body tumbles: a point mass
                phase = CANOPY
                drag_rate = math.inf
        landed = land_c and s_land <= s_sw
        if landed:
            ev[I_LAND_T], ev[I_LAND_E], ev[I_LAND_N] = t_new, y1[E], y1[N]
            ev[I_LAND_V] = math.sqrt(y1[VE] ** 2 + y1[VN] ** 2 + y1[VU] ** 2)
            code = (ign_code if ign_code != 0 else ST_OK) if apogee_done else ST_NO_APOGEE
            if seg < n_seg - 1 and apogee_done:  # (above the apogee; after a burnout that never came)
                code = ign_code if ign_code != 0 else ST_NO_SEPARATION
            if code == ST_OK and math.isnan(ev[I_RAIL_T]) and ev[I_APO_Z] < p.rail_length_m * se:
                code = ST_RAIL  # a canopy opened on the rail, and the rocket never rose above it
            phase = DONE
        elif t_new >= max_time - TIME_TOL_S:
            code = ST_TIMEOUT if apogee_done else ST_NO_APOGEE
            phase = DONE
        elif phase == RAIL and t_new > tb + 1.0 and \
                y1[VE] * rail[0] + y1[VN] * rail[1] + y1[VU] * rail[2] <= 1e-9:
            code = ST_RAIL
            phase = DONE
        t = t_new
        _accept(y1, y, rows, phase == ASCENT)
    status[i] = code
    steps[i] = counter  # accepted steps (the noise counter), for the benchmarks' steps per second
    ev[I_MAX_V] = math.sqrt(peak_v2) if peak_v2 > -math.inf else math.nan
    ev[I_MAX_M] = peak_mach if peak_mach > -math.inf else math.nan
    ev[I_MAX_A] = math.sqrt(peak_a2) if peak_a2 > -math.inf else math.nan
    ev[I_MAX_Q] = peak_q if peak_q > -math.inf else math.nan
    for slot, d in ((I_DROGUE, si[S_DROGUE]), (I_MAIN, si[S_MAIN])):
        if d >= 0 and not math.isinf(deploy_t[d]) and not deploy_t[d] > ev[I_LAND_T]:
            ev[slot] = deploy_t[d]
    return last_j + 1


def _fly_block(start, stop, fp, devices, triggers, layers, wind_tables, wind_index, motors, oxs, fus, aeros,
               config_f, sf, si, noise_knob, noise_process, noise_scale, noise_word, noise_keys, events, status,
               steps, samples, counts):
    size = work_size(noise_knob.shape[0], devices.shape[1])
    for b in prange(stop - start):
        work = np.empty(size)
        hints = np.zeros(2, np.int64)
        # int64 indices: the parallel loop's own index is unsigned in the compiled loop body and
        # signed where the loop is typed, and each would compile fly_one once more (≈ 30 s).
        counts[b] = fly_one(np.int64(start + b), np.int64(b), fp, devices, triggers, layers, wind_tables, wind_index, motors, oxs,
                            fus, aeros, config_f, sf, si, noise_knob, noise_process, noise_scale, noise_word,
                            noise_keys, events, status, steps, samples, work, hints)


fly_block = jit(_fly_block, parallel=True)  # local runs: threads over the block's flights
fly_block_serial = jit(_fly_block)  # Dask workers and other threads: no nested thread pool


@jit(step=True)
def merge_history(samples, counts, rows, kept_row, traj, count, total, total_sq, minimum, maximum):
    """Fold a block's samples into the streamed sums, in flight order; copy kept flights' rows
    (``kept_row`` ≥ 0) into ``traj`` (K, V, T) float32. Each variable's row is swept along
    time (contiguous, vectorised); a (variable, sample) sum still adds the flights in order."""
    for b in range(counts.shape[0]):
        n = counts[b]
        s = samples[b]
        for j in range(n):
            count[j] += 1
        for v in range(rows):
            sv, tv, qv, lo, hi = s[v], total[v], total_sq[v], minimum[v], maximum[v]
            for j in range(n):
                x = sv[j]
                tv[j] += x
                qv[j] += x * x
                lo[j] = min(lo[j], x)
                hi[j] = max(hi[j], x)
        r = kept_row[b]
        if r >= 0:
            for v in range(rows):
                for j in range(n):
                    traj[r, v, j] = s[v, j]
