"""Where a kernel step's time goes: compiled loops over the kernel's own parts, one flight.

Each loop sets flight ``i`` up as ``kernel.fly_one`` does and calls one part ``reps`` times at
a fixed, realistic state (the time moved by 1e-7 s a call so nothing is hoisted): the
right-hand side of the body in boost and in coast and under canopy (``kernel._rhs``, which
inlines ``dynamics.body``/``canopy``), the two pieces both share (``dynamics.air``: atmosphere,
gravity, wind and gusts; ``dynamics.motor_state``), the per-step noise draws (``kernel._noise``), one RKF45
stage sum and solution (``integrate``). ``bench_engine.py`` compares 5 right-hand sides plus
these per step with the kernel's measured time per step; the rest is the step's control
(step size, time events, event tests, output samples, maxima).

The loops are compiled once into the engine's cache folder (``NUMBA_CACHE_DIR``); the first
run after an engine change compiles them (≈ 20–60 s).
"""

from __future__ import annotations

import math
import time

import numpy as np

from srtfs.core import engine, kernel
from srtfs.core._jit import jit
from srtfs.core.dynamics import AIR_MEMO, BX, KNOBS, STATE_SIZE, VU, WX, air, motor_state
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
        gust_start(ring, gstate, p.key)
    memo = np.full(AIR_MEMO, np.nan)
    env = (layers[i], si[kernel.S_PROFILE], wind_tables[wind_index[i]], ring, gstate, memo)
    vehicle = kernel._segment(p, 0.0, 0.0, motors, oxs, fus, aeros, config_f, si)
    kn = np.empty(KNOBS)
    n = noise_knob.shape[0]
    kernel._base_knobs(p, kn)
    kernel._noise(kn, np.zeros(n), np.zeros(n), p.key, np.uint64(0), 0.01, noise_knob, noise_process,
                  noise_scale, noise_word, True, True, False)
    return rail, grav, env, vehicle, kn


@jit
def rhs_loop(reps, phase, t0, y0, burning, i, fp, devices, triggers, layers, wind_tables, wind_index,
             motors, oxs, fus, aeros, config_f, sf, si, noise_knob, noise_process, noise_scale, noise_word):
    """``reps`` right-hand sides of ``phase`` (every 5th with the derived outputs, as stage 0);
    returns a checksum."""
    p = fp[i, 0]
    rail, grav, env, vehicle, kn = _setup(i, fp, layers, wind_tables, wind_index, motors, oxs, fus, aeros,
                                          config_f, si, noise_knob, noise_process, noise_scale, noise_word)
    dev = devices[i]
    deploy_t = np.full(dev.shape[0], math.inf)
    if phase == CANOPY:
        deploy_t[0] = 0.5 * t0  # the first device open for a while
    hints = np.zeros(2, np.int64)
    out, aux = np.empty(STATE_SIZE), np.empty(5)
    acc = 0.0
    for r in range(reps):
        kernel._rhs(phase, t0 + 1e-7 * (r % 1000), y0, out, aux, p, kn, env, vehicle, si[kernel.S_MODEL],
                    burning, grav, rail, deploy_t, dev, hints, r % 5 == 0)
        acc += out[VU]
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
    motor, ox, fu, kind, impulse, aero, tb, t_ign, burnt = vehicle
    burning = t0 < tb
    acc = 0.0
    for r in range(reps):
        t = t0 + 1e-7 * (r % 1000)
        if what == 0:
            rho, a, g, we, wn = air(t, z + 1e-4 * (r % 1000), p, kn, lay, profile, table, ring, gstate, grav,
                                    memo)
            acc += rho + we
        else:
            thrust, m, x_cg, inertia, flow = motor_state(t, p, motor, ox, fu, kind, impulse, kn[0], burning)
            acc += m + thrust
    return acc


@jit
def noise_loop(reps, i, fp, noise_knob, noise_process, noise_scale, noise_word):
    """``reps`` steps' knob values: the flight's, plus each noise term's draw."""
    p = fp[i, 0]
    kn = np.empty(KNOBS)
    n = noise_knob.shape[0]
    walk, walk_next = np.zeros(n), np.zeros(n)
    acc = 0.0
    for r in range(reps):
        kernel._base_knobs(p, kn)
        kernel._noise(kn, walk, walk_next, p.key, np.uint64(r), 0.01, noise_knob, noise_process, noise_scale,
                      noise_word, True, True, False)
        walk[:] = walk_next
        acc += kn[0]
    return acc


@jit
def stages_loop(reps, y0, rows):
    """``reps`` steps' stage sums (stages 1-4) and the 4th-order solution, over ``rows`` rows."""
    k = np.ones((7, STATE_SIZE))
    for s in range(7):
        for r in range(STATE_SIZE):
            k[s, r] = 1e-3 * (s + 1) + 1e-4 * r
    yi, y1, err = np.empty(STATE_SIZE), np.empty(STATE_SIZE), np.empty(0)
    acc = 0.0
    for r in range(reps):
        h = 0.01 + 1e-12 * (r % 7)
        for s in range(1, 5):
            stage_state(y0, k, s, h, rows, yi)
        solution(y0, k, h, rows, False, y1, err)
        acc += y1[0] + yi[1]
    return acc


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
    fp = engine._flight_records([params], keys, veh)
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
        "rhs_body_boost_ns": _ns(rhs_loop, reps, ASCENT, 1.0, _state(ASCENT), True, *rest),
        "rhs_body_coast_ns": _ns(rhs_loop, reps, ASCENT, 15.0, _state(ASCENT), False, *rest),
        "rhs_canopy_ns": _ns(rhs_loop, reps, CANOPY, 100.0, _state(CANOPY), False, *rest),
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
