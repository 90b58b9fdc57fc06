"""Where a kernel step's time goes: compiled loops over the kernel's own parts, one flight.

Each loop sets flight ``i`` up as ``kernel.fly_one`` does and calls one part ``reps`` times
from a realistic state, each call's input moved by the last call's output (a dependent chain,
as the stages of a step are; the time moves by 1e-7 s a call, so nothing is hoisted): the
right-hand side of the body in boost and in coast and under canopy (``kernel._rhs``, which
inlines ``dynamics.body``/``canopy``), the two pieces both share (``dynamics.air``:
atmosphere, gravity, wind and gusts; ``dynamics.motor_state``), the per-step noise draws
(``kernel._noise``), one RKF45 stage sum and solution (``integrate``). The loops are compiled
as the step loop is (``jit(step=True)``: no reference counting of the array views; with it
every call paid atomic increments that the kernel does not, and a canopy right-hand side
timed 218 ns against the kernel's 341 ns for a whole step of five). ``bench_engine.py``
compares 5 right-hand sides plus these per step with the kernel's measured time per step;
the rest is the step's control (step size, time events, event tests, output samples, maxima).

``*_two_flights_ns``: the same right-hand-side chain for two flights at once, their calls
alternating (ns per right-hand side): what flying two flights interleaved on one thread would
gain if the processor overlapped one flight's dependency chain with the other's.

The loops are compiled once into the engine's cache folder (``NUMBA_CACHE_DIR``); the first
run after an engine change compiles them (≈ 20–60 s).
"""

from __future__ import annotations

import math
import time

import numpy as np

from srtfs.core import engine, kernel
from srtfs.core._jit import jit
from srtfs.core.dynamics import AIR_MEMO, BX, KNOBS, STATE_SIZE, VU, WX, U, air, motor_state
from srtfs.core.gravity import gravity_coefficients
from srtfs.core.integrate import solution, stage_state
from srtfs.core.phases import ASCENT, CANOPY
from srtfs.core.wind import GUST_RING, gust_start


@jit
def _setup(i, fp, layers, wind_tables, wind_index, motors, oxs, fus, aeros, config_f, si, noise_knob,
           noise_process, noise_scale, noise_word):
    """Flight i's set-up as ``kernel.fly_one`` does it: rail axis, gravity, gusts, the flight's
    remembered powers, its vehicle (first segment) and this step's knob values."""
    p = fp[i, 0]
    ce, se = math.cos(p.elevation_rad), math.sin(p.elevation_rad)
    rail = np.array([ce * math.sin(p.azimuth_rad), ce * math.cos(p.azimuth_rad), se])
    grav = np.empty(2)
    grav[0], grav[1] = gravity_coefficients(p.latitude_deg)
    ring, gstate = np.zeros(GUST_RING), np.zeros(3)
    if p.gusts != 0.0:
        gust_start(ring, gstate, p.gust_key)
    memo = np.full(AIR_MEMO, np.nan)
    env = (layers[i], si[kernel.S_PROFILE], wind_tables[wind_index[i]], ring, gstate, memo)
    vehicle = kernel._segment(p, 0.0, 0.0, motors, oxs, fus, aeros, config_f, si)
    kn = np.empty(KNOBS)
    n = noise_knob.shape[0]
    kernel._base_knobs(p, kn)
    kernel._noise(kn, np.zeros(n), np.zeros(n), np.full(n, p.key), np.uint64(0), 0.01, noise_knob, noise_process,
                  noise_scale, noise_word, True, True, False)
    return rail, grav, env, vehicle, kn


@jit(step=True)
def _rhs_chain(reps, lanes, phase, t0, burning, p, rail, grav, env0, env1, vehicle, kn, model, deploy_t, dev,
               hints, y, out, aux):
    """``reps`` rounds of ``lanes`` (1 or 2) flights' right-hand sides, each from the state its
    last one moved (y += 1e-6 s · dy/dt; every 5th with the derived outputs, as stage 0)."""
    for r in range(reps):
        for lane in range(lanes):
            env = env0 if lane == 0 else env1
            yl, ol = y[lane], out[lane]
            for q in range(yl.shape[0]):
                yl[q] += 1e-6 * ol[q]
            kernel._rhs(phase, t0 + 1e-7 * r, yl, ol, aux[lane], p, kn, env, vehicle, model, burning, grav, rail,
                        deploy_t, dev, hints[lane], r % 5 == 0)
    return y[0, VU] + y[lanes - 1, VU]


@jit
def rhs_loop(reps, lanes, phase, t0, y0, burning, i, fp, devices, triggers, layers, wind_tables, wind_index,
             motors, oxs, fus, aeros, config_f, sf, si, noise_knob, noise_process, noise_scale, noise_word):
    """``reps`` right-hand sides of ``phase`` per flight, ``lanes`` flights (the second 3 m
    higher, with its own remembered powers and table brackets); returns a checksum."""
    p = fp[i, 0]
    rail, grav, env0, vehicle, kn = _setup(i, fp, layers, wind_tables, wind_index, motors, oxs, fus, aeros,
                                           config_f, si, noise_knob, noise_process, noise_scale, noise_word)
    env1 = _setup(i, fp, layers, wind_tables, wind_index, motors, oxs, fus, aeros, config_f, si, noise_knob,
                  noise_process, noise_scale, noise_word)[2]
    dev = devices[i]
    deploy_t = np.full(dev.shape[0], math.inf)
    if phase == CANOPY:
        deploy_t[0] = 0.5 * t0  # the first device open for a while
    y = np.empty((2, STATE_SIZE))
    y[0], y[1] = y0, y0
    y[1, U] += 3.0
    return _rhs_chain(reps, lanes, phase, t0, burning, p, rail, grav, env0, env1, vehicle, kn, si[kernel.S_MODEL],
                      deploy_t, dev, np.zeros((2, 2), np.int64), y, np.zeros((2, STATE_SIZE)), np.empty((2, 5)))


@jit(step=True)
def _env_chain(reps, what, t0, z, p, kn, lay, profile, table, ring, gstate, memo, grav, vehicle):
    motor, ox, fu, kind, impulse, aero, tb, t_ign, burnt = vehicle
    burning = t0 < tb
    acc = 0.0
    for r in range(reps):
        t = t0 + 1e-7 * r + 1e-12 * acc
        if what == 0:
            rho, a, g, we, wn = air(t, z + 1e-4 * (r % 1000) + 1e-9 * acc, p, kn, lay, profile, table, ring, gstate,
                                    grav, memo)
            acc = rho + we
        else:
            thrust, m, x_cg, inertia, flow = motor_state(t, p, motor, ox, fu, kind, impulse, kn[0], burning)
            acc = m + 1e-3 * thrust
    return acc


@jit
def env_loop(reps, what, t0, z, i, fp, devices, triggers, layers, wind_tables, wind_index, motors, oxs, fus,
             aeros, config_f, sf, si, noise_knob, noise_process, noise_scale, noise_word):
    """``reps`` calls of one shared piece of both right-hand sides: the air (atmosphere, gravity,
    wind and gusts: ``what`` = 0) or the motor's state (thrust, mass, CG, inertia: 1)."""
    p = fp[i, 0]
    rail, grav, env, vehicle, kn = _setup(i, fp, layers, wind_tables, wind_index, motors, oxs, fus, aeros,
                                          config_f, si, noise_knob, noise_process, noise_scale, noise_word)
    lay, profile, table, ring, gstate, memo = env
    return _env_chain(reps, what, t0, z, p, kn, lay, profile, table, ring, gstate, memo, grav, vehicle)


@jit(step=True)
def _noise_chain(reps, p, kn, walk, walk_next, keys, noise_knob, noise_process, noise_scale, noise_word):
    acc = 0.0
    for r in range(reps):
        kernel._base_knobs(p, kn)
        kernel._noise(kn, walk, walk_next, keys, np.uint64(r), 0.01, noise_knob, noise_process, noise_scale,
                      noise_word, True, True, False)
        kernel._copy(walk_next, walk)
        acc += kn[0]
    return acc


@jit
def noise_loop(reps, i, fp, noise_knob, noise_process, noise_scale, noise_word):
    """``reps`` steps' knob values: the flight's, plus each noise term's draw."""
    n = noise_knob.shape[0]
    return _noise_chain(reps, fp[i, 0], np.empty(KNOBS), np.zeros(n), np.zeros(n), np.full(n, fp[i, 0].key),
                        noise_knob, noise_process, noise_scale, noise_word)


@jit(step=True)
def _stages_chain(reps, y0, rows, k, yi, y1, err):
    for r in range(reps):
        h = 0.01 + 1e-12 * (r % 7)
        for s in range(1, 5):
            stage_state(y0, k, s, h, rows, yi)
        solution(y0, k, h, rows, False, y1, err)
        y0[0] = y1[0] - 1e-3 * yi[1]  # the next step starts from this one's solution
    return y0[0]


@jit
def stages_loop(reps, y0, rows):
    """``reps`` steps' stage sums (stages 1-4) and the 4th-order solution, over ``rows`` rows."""
    k = np.ones((7, STATE_SIZE))
    for s in range(7):
        for r in range(STATE_SIZE):
            k[s, r] = 1e-3 * (s + 1) + 1e-4 * r
    return _stages_chain(reps, y0.copy(), rows, k, np.empty(STATE_SIZE), np.empty(STATE_SIZE), np.empty(0))


def _state(phase: int) -> np.ndarray:
    y = np.zeros(STATE_SIZE)
    if phase == CANOPY:
        y[:6] = [300.0, 100.0, 1500.0, 5.0, 1.0, -25.0]
        return y
    y[:6] = [100.0, 50.0, 1500.0, 5.0, 2.0, 150.0]
    b = np.array([0.03, 0.02, 1.0])
    y[BX:BX + 3] = b / np.linalg.norm(b)
    y[WX:WX + 3] = [0.01, -0.01, 0.0]
    return y


def _packed(veh, params, settings, keys, noise):
    """The kernel's arguments as ``engine.fly`` packs them (its own private helpers)."""
    fp = engine._flight_records([params], keys, veh, keys)
    devices, layers = engine._devices(params), engine._layers(params)
    triggers = np.array([engine.TRIGGER_CODES[t] for t in veh.device_triggers], np.int64)
    wind_tables = engine._wind_tables(veh)
    wind_index = np.asarray(params.wind_table_index, float).astype(np.int64)
    motors, oxs, fus, aeros, config_f = engine._configurations([veh])
    sf, si = engine._settings(veh, settings)
    return (fp, devices, triggers, layers, wind_tables, wind_index, motors, oxs, fus, aeros, config_f, sf, si,
            *engine._noise(tuple(noise)))


def _ns(fn, reps: int, *args) -> float:
    """Median nanoseconds per call over 5 timings of ``reps`` calls (one untimed warm-up)."""
    fn(1000, *args)
    got = []
    for _ in range(5):
        c0 = time.process_time()
        fn(reps, *args)
        got.append((time.process_time() - c0) / reps * 1e9)
    return float(np.median(got))


def measure(veh, params, settings, keys, noise, reps: int = 200_000) -> dict:
    """ns per call of each part for flight 0 of the batch (compiles the loops the first time)."""
    t0 = time.perf_counter()
    a = _packed(veh, params, settings, keys, noise)
    fp = a[0]
    noise_arrays = a[13:]
    rest = (0, *a)
    out = {
        "rhs_body_boost_ns": _ns(rhs_loop, reps, 1, ASCENT, 1.0, _state(ASCENT), True, *rest),
        "rhs_body_coast_ns": _ns(rhs_loop, reps, 1, ASCENT, 15.0, _state(ASCENT), False, *rest),
        "rhs_canopy_ns": _ns(rhs_loop, reps, 1, CANOPY, 100.0, _state(CANOPY), False, *rest),
        "rhs_body_coast_two_flights_ns": _ns(rhs_loop, reps, 2, ASCENT, 15.0, _state(ASCENT), False, *rest) / 2,
        "rhs_canopy_two_flights_ns": _ns(rhs_loop, reps, 2, CANOPY, 100.0, _state(CANOPY), False, *rest) / 2,
        "air_ns": _ns(env_loop, reps, 0, 15.0, 1500.0, *rest),
        "motor_state_boost_ns": _ns(env_loop, reps, 1, 1.0, 1500.0, *rest),
        "motor_state_after_burnout_ns": _ns(env_loop, reps, 1, 15.0, 1500.0, *rest),
        "noise_per_step_ns": _ns(noise_loop, reps, 0, fp, *noise_arrays),
        "stage_sums_body_per_step_ns": _ns(stages_loop, reps, _state(ASCENT), STATE_SIZE),
        "stage_sums_canopy_per_step_ns": _ns(stages_loop, reps, _state(CANOPY), 6),
        "noise_terms": len(noise), "gusts": bool(fp["gusts"][0, 0]),
    }
    out["wall_incl_compile_s"] = time.perf_counter() - t0
    return out
