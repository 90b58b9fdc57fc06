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

from srtfs.core import rng
from srtfs.core._jit import jit, prange
from srtfs.core.dynamics import (
    A_ALPHA,
    A_MACH,
    A_MASS,
    A_QDYN,
    A_THRUST,
    AUX,
    BX,
    BZ,
    CANOPY_ROWS,
    K_CD,
    K_CN,
    K_DENSITY,
    K_TEMPERATURE,
    K_THRUST,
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
    body,
    canopy,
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
    DIVERGED,
    DONE,
    RAIL,
    ST_NAN,
    ST_NO_APOGEE,
    ST_OK,
    ST_RAIL,
    ST_TIMEOUT,
    TIME_TOL_S,
    TRIG_ALTITUDE,
    TRIG_APOGEE,
    TRIG_TIME,
)
from srtfs.core.records import EVENT_NAMES, TRAJECTORY_VARS
from srtfs.core.wind import GUST_RING, gust_start, wind_from

_EV = {name: k for k, name in enumerate(EVENT_NAMES)}
I_RAIL_T, I_RAIL_V = _EV["rail_exit_time_s"], _EV["rail_exit_speed_mps"]
I_BURNOUT = _EV["burnout_time_s"]
I_APO_T, I_APO_Z, I_APO_E, I_APO_N = (_EV[k] for k in ("apogee_time_s", "apogee_agl_m", "apogee_east_m",
                                                       "apogee_north_m"))
I_MAX_V, I_MAX_M, I_MAX_A, I_MAX_Q = (_EV[k] for k in ("max_speed_mps", "max_mach", "max_acceleration_mps2",
                                                       "max_dynamic_pressure_pa"))
I_DROGUE, I_MAIN = _EV["drogue_time_s"], _EV["main_time_s"]
I_LAND_T, I_LAND_E, I_LAND_N, I_LAND_V = (_EV[k] for k in ("landing_time_s", "landing_east_m",
                                                           "landing_north_m", "landing_speed_mps"))
VARIABLES = len(TRAJECTORY_VARS)

# settings: floats (sf) and integers (si)
F_DT, F_DESCENT_DT, F_OUTPUT_DT, F_MAX_TIME, F_RTOL, F_ATOL, F_IMPULSE, F_CURVE_END = range(8)
SF_SIZE = 8
S_ADAPTIVE, S_EXTRAPOLATE, S_MODEL, S_PROFILE, S_KIND, S_DROGUE, S_MAIN = range(7)
SI_SIZE = 7
# noise processes
P_GAUSSIAN, P_UNIFORM, P_WIENER = range(3)
PROCESS_CODES = {"gaussian": P_GAUSSIAN, "uniform": P_UNIFORM, "wiener": P_WIENER}


@jit(inline="always")
def _rhs(phase, t_s, y, out, aux, p, kn, env, vehicle, model, burning, grav, rail, deploy_t, dev, hints,
         want_aux):
    if phase == CANOPY:
        canopy(t_s, y, out, aux, p, kn, env, vehicle, burning, grav, deploy_t, dev, hints)
    else:
        body(t_s, y, out, aux, phase == RAIL, p, kn, env, vehicle, model, burning, grav, rail, hints, want_aux)


@jit(inline="always")
def _base_knobs(p, kn):
    kn[K_THRUST], kn[K_CD], kn[K_CN] = p.thrust_scale, p.cd_scale, p.cn_scale
    kn[K_DENSITY], kn[K_TEMPERATURE] = p.density_scale, p.temperature_offset_k
    kn[K_WIND_SPEED], kn[K_WIND_DIRECTION] = p.wind_speed_mps, p.wind_direction_deg


@jit(inline="always")
def _noise(kn, walk, walk_next, key, counter, h, knob, process, scale, word):
    """This step's knob values: the flight's values plus each noise term's draw for step
    ``counter`` (a Wiener term holds its walk through the step, then moves σ √h ξ)."""
    for k in range(knob.shape[0]):
        if process[k] == P_UNIFORM:
            kn[knob[k]] += scale[k] * (2.0 * rng.uniform(key, word[k], counter) - 1.0)
        elif process[k] == P_GAUSSIAN:
            kn[knob[k]] += scale[k] * rng.normal(key, word[k], counter)
        else:
            kn[knob[k]] += walk[k]
            walk_next[k] = walk[k] + scale[k] * math.sqrt(h) * rng.normal(key, word[k], counter)
    kn[K_WIND_EAST], kn[K_WIND_NORTH] = wind_from(kn[K_WIND_SPEED], kn[K_WIND_DIRECTION])


@jit(inline="always")
def _next_time_event(t_s, max_time, tb, burnout_done, apogee_t, deploy_t, dev, triggers):
    """The earliest pending time event after t: max_time, burnout, timed deployments, and the
    openings of devices already triggered (an altitude trigger opens its delay later)."""
    te = max_time
    if not burnout_done and tb > t_s + TIME_TOL_S:
        te = min(te, tb)
    for d in range(deploy_t.shape[0]):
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


@jit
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
def _diverged(y, rows):
    for r in range(rows):
        if not abs(y[r]) <= DIVERGED:  # NaN fails the comparison too
            return True
    return False


END = 6  # the row of k holding f(t + h, y1)


@jit(inline="always")
def _needs_end(phase, y, y1, rail, rail_length_m, apogee_done, deploy_t, dev, triggers, t, h, apogee_t):
    """Whether this step may hold an event whose location needs f(t + h, y1): a state event
    (rail exit, apogee, landing, an altitude deployment) or a time event inside the step."""
    if phase == RAIL:
        return y1[E] * rail[0] + y1[N] * rail[1] + y1[U] * rail[2] >= rail_length_m
    apo = not apogee_done and y[VU] >= 0.0 and y1[VU] < 0.0
    if apo or (y1[U] <= 0.0 and y[U] > 0.0):
        return True
    for d in range(deploy_t.shape[0]):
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


@jit
def fly_one(i, b, fp, devices, triggers, layers, wind_tables, wind_index, motor, ox, fu, aero, sf, si,
            noise_knob, noise_process, noise_scale, noise_word, events, status, samples):
    """Fly flight i (block row b) to the ground; returns its output-grid sample count."""
    p = fp[i]
    dev = devices[i]
    ev = events[i]
    ev[:] = math.nan
    cap = samples.shape[2]
    dt, descent_dt, output_dt, max_time = sf[F_DT], sf[F_DESCENT_DT], sf[F_OUTPUT_DT], sf[F_MAX_TIME]
    adaptive, extrapolate, model = si[S_ADAPTIVE] != 0, si[S_EXTRAPOLATE] != 0, si[S_MODEL]
    stages = 6 if adaptive or extrapolate else 5
    tb = sf[F_CURVE_END] * p.burn_time_scale
    ce, se = math.cos(p.elevation_rad), math.sin(p.elevation_rad)
    rail = np.array([ce * math.sin(p.azimuth_rad), ce * math.cos(p.azimuth_rad), se])
    downrange = np.array([math.sin(p.azimuth_rad), math.cos(p.azimuth_rad)])
    grav = np.empty(2)
    grav[0], grav[1] = gravity_coefficients(p.latitude_deg)
    ring, gstate = np.zeros(GUST_RING), np.zeros(3)
    if p.gusts != 0.0:
        gust_start(ring, gstate, p.key)
    env = (layers[i], si[S_PROFILE], wind_tables[wind_index[i]], ring, gstate)
    vehicle = (motor, ox, fu, si[S_KIND], sf[F_IMPULSE], aero, tb)
    n_terms = noise_knob.shape[0]
    walk, walk_next = np.zeros(n_terms), np.zeros(n_terms)
    kn = np.empty(KNOBS)
    y = np.zeros(STATE_SIZE)
    y[BX:BZ + 1] = rail
    y1, yi = np.empty(STATE_SIZE), np.empty(STATE_SIZE)
    err = np.empty(STATE_SIZE if adaptive else 0)
    k = np.zeros((END + 1, STATE_SIZE))  # rows: the six stages, then the step's end
    aux, aux1 = np.empty(AUX), np.empty(AUX)
    hints = np.zeros(2, np.int64)  # the last Mach and alpha brackets (table searches start there)
    deploy_t = np.full(dev.shape[0], math.inf)  # +inf: not triggered yet; NaN: a failed device
    for d in range(dev.shape[0]):
        if dev[d, DEV_FAILED] != 0.0:
            deploy_t[d] = math.nan
    s_dep = np.empty(dev.shape[0])
    phase = RAIL
    t = 0.0
    counter = np.uint64(0)
    h_adapt = math.nan
    drag_rate = math.inf
    apogee_done, burnout_done = False, False
    last_j = -1
    peak_v2 = peak_mach = peak_a2 = peak_q = -math.inf
    code = ST_TIMEOUT
    while phase != DONE:
        rows = CANOPY_ROWS if phase == CANOPY else STATE_SIZE
        # -- the step's size: the grid, time events, the adaptive controller -------------------
        h_nom = _canopy_step(drag_rate, dt, descent_dt) if phase == CANOPY else dt
        if adaptive:
            h = h_adapt if not math.isnan(h_adapt) else h_nom
        else:
            h = (math.floor(t / h_nom + 1e-7) + 1.0) * h_nom - t
        grid_next = (math.floor(t / output_dt + 1e-9) + 1.0) * output_dt  # steps end on the grid
        h = min(h, grid_next - t)
        te = _next_time_event(t, max_time, tb, burnout_done, ev[I_APO_T], deploy_t, dev, triggers)
        if te - t > TIME_TOL_S:
            h = min(h, te - t)
        burning = t < tb - TIME_TOL_S
        _base_knobs(p, kn)
        _noise(kn, walk, walk_next, p.key, counter, h, noise_knob, noise_process, noise_scale, noise_word)
        # -- the stages (one right-hand side call site: the kernel inlines it once) -------------
        # stage 0 at (t, y); stages 1..S-1 at (t + c_i h, y_i); then, only when an event must be
        # located, row END at the step's end (t + h, y1) for the Hermite interpolant.
        s = 0
        need_end = False
        rejected = False
        while True:
            if s == 0:
                ts = t
                yi[:] = y
            elif s < stages:
                ts = t + C[s] * h
                stage_state(y, k, s, h, rows, yi)
            else:
                ts = t + h
                yi[:] = y1
            _rhs(phase, ts, yi, k[s], aux if s == 0 else aux1, p, kn, env, vehicle, model, burning, grav,
                 rail, deploy_t, dev, hints, s == 0)
            if s == 0:
                if phase != CANOPY:  # maxima of boost and coast: a canopy's opening shock is not modelled
                    peak_v2 = max(peak_v2, y[VE] ** 2 + y[VN] ** 2 + y[VU] ** 2)
                    peak_a2 = max(peak_a2, k[0, VE] ** 2 + k[0, VN] ** 2 + k[0, VU] ** 2)
                    peak_mach, peak_q = max(peak_mach, aux[A_MACH]), max(peak_q, aux[A_QDYN])
                pos = t / output_dt
                j = int(round(pos))
                if abs(pos - j) < 1e-6 and j > last_j:
                    for jj in range(last_j + 1, j + 1):  # (no gap in practice: steps end on the grid)
                        _record(samples, b, jj, cap, y, k[0], aux, phase, downrange)
                    last_j = j
                if phase == CANOPY:  # drag rate |a + g| / |v| sets the next step under canopy
                    ax, ay, az = k[0, VE], k[0, VN], k[0, VU] + 9.80665
                    v2 = max(y[VE] ** 2 + y[VN] ** 2 + y[VU] ** 2, 1.0)
                    drag_rate = math.sqrt((ax * ax + ay * ay + az * az) / v2)
            if s == stages - 1:
                y1[:] = y
                solution(y, k, h, rows, extrapolate, y1, err)
                if adaptive:
                    norm = error_norm_1d(err, y, y1, rows, STATE_SIZE, sf[F_RTOL], sf[F_ATOL])
                    h_adapt = h * adapt_factor(norm)
                    if not (norm <= 1.0 or h < 1e-6):
                        rejected = True  # the same counter, walk and time again, a smaller step
                        break
                if _diverged(y1, rows):
                    break
                need_end = _needs_end(phase, y, y1, rail, p.rail_length_m, apogee_done, deploy_t, dev,
                                      triggers, t, h, ev[I_APO_T])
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
        walk[:] = walk_next
        t_new = t + h
        # -- events -------------------------------------------------------------------------------
        if _diverged(y1, rows):
            code, phase = ST_NAN, DONE
            break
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
        land_c = free and y1[U] <= 0.0 and y[U] > 0.0
        apo_z = apo_e = apo_n = math.nan
        if apo_c:
            s_apo = hermite_root(y[VU], k[0, VU], y1[VU], f1[VU], h)
            apo_z = hermite(y[U], k[0, U], y1[U], f1[U], h, s_apo)
            apo_e = hermite(y[E], k[0, E], y1[E], f1[E], h, s_apo)
            apo_n = hermite(y[N], k[0, N], y1[N], f1[N], h, s_apo)
        if land_c:
            s_land = hermite_root(y[U], k[0, U], y1[U], f1[U], h)
        t_apogee = t + s_apo * h if apo_c else ev[I_APO_T]
        for d in range(dev.shape[0]):
            s_dep[d] = math.inf
            if not math.isinf(deploy_t[d]):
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
        s_sw = min(s_rail, s_land)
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
            ev[I_APO_T] = t + s_apo * h
            ev[I_APO_Z], ev[I_APO_E], ev[I_APO_N] = apo_z, apo_e, apo_n
        if phase != CANOPY and not burnout_done and t_new >= tb - TIME_TOL_S:
            burnout_done = True
            ev[I_BURNOUT] = tb
        for d in range(dev.shape[0]):
            if s_dep[d] < math.inf and s_dep[d] <= s_sw + 1e-12:
                deploy_t[d] = t_new + (dev[d, DEV_DELAY] if triggers[d] == TRIG_ALTITUDE else 0.0)
                drag_rate = math.inf
                if phase != CANOPY:
                    phase = CANOPY
        landed = land_c and s_land <= s_sw
        if landed:
            ev[I_LAND_T], ev[I_LAND_E], ev[I_LAND_N] = t_new, y1[E], y1[N]
            ev[I_LAND_V] = math.sqrt(y1[VE] ** 2 + y1[VN] ** 2 + y1[VU] ** 2)
            code = ST_OK if apogee_done else ST_NO_APOGEE
            phase = DONE
        elif t_new >= max_time - TIME_TOL_S:
            code = ST_TIMEOUT if apogee_done else ST_NO_APOGEE
            phase = DONE
        elif phase == RAIL and t_new > tb + 1.0 and \
                y1[VE] * rail[0] + y1[VN] * rail[1] + y1[VU] * rail[2] <= 1e-9:
            code = ST_RAIL
            phase = DONE
        t = t_new
        for r in range(rows):
            y[r] = y1[r]
        if phase == ASCENT:  # keep the body axis a unit vector
            nb = math.sqrt(y[BX] ** 2 + y[BX + 1] ** 2 + y[BZ] ** 2)
            y[BX], y[BX + 1], y[BZ] = y[BX] / nb, y[BX + 1] / nb, y[BZ] / nb
    status[i] = code
    ev[I_MAX_V] = math.sqrt(peak_v2) if peak_v2 > -math.inf else math.nan
    ev[I_MAX_M] = peak_mach if peak_mach > -math.inf else math.nan
    ev[I_MAX_A] = math.sqrt(peak_a2) if peak_a2 > -math.inf else math.nan
    ev[I_MAX_Q] = peak_q if peak_q > -math.inf else math.nan
    for slot, d in ((I_DROGUE, si[S_DROGUE]), (I_MAIN, si[S_MAIN])):
        if d >= 0 and not math.isinf(deploy_t[d]) and not deploy_t[d] > ev[I_LAND_T]:
            ev[slot] = deploy_t[d]
    return last_j + 1


def _fly_block(start, stop, fp, devices, triggers, layers, wind_tables, wind_index, motor, ox, fu, aero,
               sf, si, noise_knob, noise_process, noise_scale, noise_word, events, status, samples, counts):
    for b in prange(stop - start):
        counts[b] = fly_one(start + b, b, fp, devices, triggers, layers, wind_tables, wind_index, motor, ox,
                            fu, aero, sf, si, noise_knob, noise_process, noise_scale, noise_word, events,
                            status, samples)


fly_block = jit(_fly_block, parallel=True)  # local runs: threads over the block's flights
fly_block_serial = jit(_fly_block)  # Dask workers and other threads: no nested thread pool


@jit
def merge_history(samples, counts, rows, kept_row, traj, count, total, total_sq, minimum, maximum):
    """Fold a block's samples into the streamed sums, in flight order; copy kept flights' rows
    (``kept_row`` ≥ 0) into ``traj`` (K, V, T) float32."""
    for b in range(counts.shape[0]):
        n = counts[b]
        s = samples[b]
        for j in range(n):
            count[j] += 1
            for v in range(rows):
                x = s[v, j]
                total[v, j] += x
                total_sq[v, j] += x * x
                if x < minimum[v, j]:
                    minimum[v, j] = x
                if x > maximum[v, j]:
                    maximum[v, j] = x
        r = kept_row[b]
        if r >= 0:
            for v in range(rows):
                for j in range(n):
                    traj[r, v, j] = s[v, j]
