"""Fly a batch of flights: pack the batch into the kernel's arrays, run it, unpack the results.

Python's part is small: per-flight records (``vehicle.FLIGHT_DTYPE``), device and layer tables,
the shared tables, the settings and the noise terms go in; per-flight events and status, the
kept flights' trajectories and the streamed statistics come out. The kernel (``kernel``) flies
blocks of flights in parallel; blocks are merged in flight order, so the result is the same
whatever the thread count. See docs/architecture.md.
"""

from __future__ import annotations

import math
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.core import _jit, kernel, rng, steps
from srtfs.core.phases import DEVICE_FIELDS, TRIGGER_CODES
from srtfs.core.records import EVENT_NAMES, KNOB_SLOTS, TRAJECTORY_VARS, HistoryAccumulator
from srtfs.core.tables import per_spacing
from srtfs.core.vehicle import DEVICE_ARRAYS, FLIGHT_DTYPE, SCALAR_FIELDS, FlightParams, Vehicle
from srtfs.core.wind import PROFILE_CODES, wind_from

MODELS = {"planar": 0, "5dof": 1}
KNOB_CODES = {name: slot for slot, name in enumerate(KNOB_SLOTS)}
BLOCK = 256  # flights per parallel block (the unit of the in-order merge)
_LOCAL = threading.local()  # ``flies_local_runs``: this thread flies a local run's chunks


def flies_local_runs() -> None:
    """Mark the calling thread as the one flying a local run's chunks (``executors.run_serial``'s
    helper): ``fly`` there uses the parallel block loop, as on the main thread."""
    _LOCAL.flies = True


def parallel_here() -> bool:
    """Whether ``fly`` may spread a block over numba's threads from this thread: the main thread
    or a local run's flying thread; any other (a Dask worker's, a user's) flies its blocks
    serially, with no nested thread pool."""
    return threading.current_thread() is threading.main_thread() or getattr(_LOCAL, "flies", False)
FIRST_CAP = 1024  # output samples a block starts with (grown from the flights it has seen)


@dataclass(frozen=True)
class Settings:
    """Numerical settings of a batch (SI)."""

    dt_s: float = 0.01
    descent_dt_s: float = 0.05
    output_dt_s: float = 0.1
    max_time_s: float = 1800.0
    adaptive: bool = False
    rtol: float = 1e-7
    atol: float = 1e-6
    extrapolate: bool = False
    model: str = "5dof"


@dataclass(frozen=True)
class NoiseTerm:
    """Noise added to one knob at every step: gaussian/uniform each step, or a wiener walk."""

    knob: str  # a key of KNOB_CODES
    process: str  # gaussian | uniform | wiener
    scale: float  # sigma (gaussian, wiener per sqrt(s)) or half width (uniform)

    @property
    def stream(self) -> int:
        return rng.STREAM_NOISE * 0x10000 + rng.stream_id(self.knob) % 0x10000


@dataclass
class FlownBatch:
    """What ``fly`` returns: per-flight events and status, kept trajectories, streamed statistics."""

    status: np.ndarray  # (N,) int8
    events: dict[str, np.ndarray]  # EVENT_NAMES -> (N,)
    kept: np.ndarray  # (K,) batch-local indices whose trajectories are in ``trajectories``
    trajectories: dict[str, np.ndarray]  # var -> (K, T) float32
    history: HistoryAccumulator
    steps: np.ndarray | None = None  # (N,) integration steps each flight took


def _flight_records(segments: list[FlightParams], keys: np.ndarray, veh: Vehicle,
                    gust_keys: np.ndarray) -> np.ndarray:
    """(N, S) records: flight i's segment s (a one-stage flight has one)."""
    n = segments[0].size
    fp = np.zeros((n, len(segments)), FLIGHT_DTYPE)
    table_ti = veh.wind_table is not None and veh.wind_profile == "table" and len(veh.wind_table) > 3 \
        and bool(np.any(np.nan_to_num(np.asarray(veh.wind_table[3], float)) > 0.0))
    for s, p in enumerate(segments):
        for name in SCALAR_FIELDS:
            fp[name][:, s] = getattr(p, name)
        fp["key"][:, s] = np.asarray(keys, np.uint64)
        fp["gust_key"][:, s] = np.asarray(gust_keys, np.uint64)
        fp["gusts"][:, s] = (p.turbulence_intensity > 0.0) | table_ti
    fp["n_segments"] = len(segments)
    return fp.view(np.recarray) if _jit.DISABLED else fp  # plain Python reads fields as attributes


def _devices(p: FlightParams) -> np.ndarray:
    cols = [np.asarray(getattr(p, name), float) for name in DEVICE_ARRAYS]
    assert len(cols) == len(DEVICE_FIELDS)
    return np.ascontiguousarray(np.stack(cols, axis=-1).transpose(1, 0, 2))  # (N, D, 5)


def _layers(p: FlightParams) -> np.ndarray:
    """(N, 4, L) per-flight layers: base heights, lapse rates, base T and p (shared (L,) rows or
    per-flight (L, N) ones)."""
    lay = p.layers
    size = np.shape(lay.base_h_m)[0]
    out = np.empty((p.size, 4, size))
    for k, rows in enumerate(lay):
        rows = np.asarray(rows, float)
        out[:, k] = rows.T if rows.ndim == 2 else rows
    return out


def _wind_tables(veh: Vehicle) -> np.ndarray:
    """(K, 4, P) tables of height, wind east, wind north and turbulence intensity (NaN: the
    flight's own)."""
    if veh.wind_profile != "table" or (veh.wind_table is None and veh.wind_tables is None):
        return np.zeros((1, 4, 1))
    tabs = [veh.wind_table] if veh.wind_tables is None else list(veh.wind_tables)
    out = []
    for tab in tabs:
        tab = np.asarray(tab, float)
        east, north = wind_from(np.ascontiguousarray(tab[1]), np.ascontiguousarray(tab[2]))
        ti = tab[3] if tab.shape[0] > 3 else np.full(tab.shape[1], np.nan)
        out.append([tab[0], east, north, ti])
    return np.ascontiguousarray(np.array(out, float))


def _flow(table) -> np.ndarray:
    if table is None:
        return np.zeros((3, 0))
    return np.array([np.asarray(a, float) for a in table])


def _pad_axis(axis: np.ndarray, size: int) -> np.ndarray:
    """An increasing axis continued past its end by repeating its last knot (the value holds)."""
    return np.concatenate([axis, np.full(size - axis.size, axis[-1])]) if axis.size else np.zeros(size)


def _pad_rows(table: np.ndarray, size: int, axis: int) -> np.ndarray:
    """A table continued along ``axis`` by repeating its last entry."""
    table = np.asarray(table, float)
    if table.shape[axis] == size:
        return table
    if table.shape[axis] == 0:
        shape = list(table.shape)
        shape[axis] = size
        return np.zeros(shape)
    last = np.take(table, [-1], axis=axis)
    return np.concatenate([table, np.repeat(last, size - table.shape[axis], axis=axis)], axis=axis)


def _configurations(vehicles: list[Vehicle]):
    """The tables of every vehicle configuration, stacked on a leading axis (C, ...), each padded
    to the longest by repeating its ends; and their (total impulse, curve end, motor kind)."""
    motors, oxs, fus, aeros, config_f = [], [], [], [], []
    for veh in vehicles:
        cum = np.asarray(veh.motor_cum_impulse_ns, float)
        frac = cum / cum[-1] if cum[-1] > 0 else np.zeros_like(cum)
        motors.append(np.array([veh.motor_time_s, veh.motor_thrust_n, frac], float))
        oxs.append(_flow(veh.oxidizer_flow))
        fus.append(_flow(veh.fuel_flow))
        damp = np.zeros((3, 0)) if veh.damping is None else np.array(
            [np.broadcast_to(np.asarray(c, float), veh.aero_mach.shape) for c in veh.damping])
        aeros.append((np.asarray(veh.aero_mach, float), np.asarray(veh.aero_alpha_deg, float),
                      np.asarray(veh.cd_power_off, float), np.asarray(veh.cd_power_on, float),
                      np.asarray(veh.cn_alpha_per_rad, float), np.asarray(veh.cp_m, float), damp))
        config_f.append((veh.total_impulse_ns, veh.burn_time_s, 0.0 if veh.motor_kind == "solid" else 1.0))
    c = np.ascontiguousarray
    width = max(m.shape[1] for m in motors)
    motor = c([np.array([_pad_axis(m[0], width), _pad_rows(m[1], width, 0), _pad_rows(m[2], width, 0)])
               for m in motors])
    flows = []
    for tabs in (oxs, fus):
        size = max(t.shape[1] for t in tabs)
        flows.append(c([_pad_rows(t, size, 1) for t in tabs]))
    n_mach = max(a[0].size for a in aeros)
    n_alpha = max(a[1].size for a in aeros)
    n_damp = n_mach if any(a[6].shape[1] for a in aeros) else 0
    mach_axes, alpha_axes = c([_pad_axis(a[0], n_mach) for a in aeros]), c([_pad_axis(a[1], n_alpha) for a in aeros])
    packed = (
        mach_axes, alpha_axes,
        *(c([_pad_rows(_pad_rows(a[k], n_mach, 0), n_alpha, 1) for a in aeros]) for k in range(2, 6)),
        c([_pad_rows(a[6] if a[6].shape[1] else np.zeros((3, 0)), n_damp, 1) if n_damp else np.zeros((3, 0))
           for a in aeros]),
        per_spacing(mach_axes), per_spacing(alpha_axes),
    )
    return motor, flows[0], flows[1], packed, np.array(config_f, float)


def _settings(veh: Vehicle, s: Settings):
    sf = np.zeros(kernel.SF_SIZE)
    sf[kernel.F_DT], sf[kernel.F_DESCENT_DT], sf[kernel.F_OUTPUT_DT] = s.dt_s, s.descent_dt_s, s.output_dt_s
    sf[kernel.F_MAX_TIME], sf[kernel.F_RTOL], sf[kernel.F_ATOL] = s.max_time_s, s.rtol, s.atol
    si = np.zeros(kernel.SI_SIZE, np.int64)
    si[kernel.S_ADAPTIVE], si[kernel.S_EXTRAPOLATE] = int(s.adaptive), int(s.extrapolate)
    si[kernel.S_MODEL] = MODELS[s.model]
    si[kernel.S_PROFILE] = PROFILE_CODES[veh.wind_profile]
    si[kernel.S_DROGUE], si[kernel.S_MAIN] = drogue_and_main(veh.device_names, veh.device_cd_areas_m2)
    return sf, si


def drogue_and_main(names: tuple[str, ...], cd_areas: tuple[float, ...]) -> tuple[int, int]:
    """The devices whose openings are ``drogue_time_s`` and ``main_time_s`` (-1: none): the
    ones named ``drogue`` and ``main``; else the smallest and the largest nominal Cd·A of the
    others (an import's 'Apex 12 Drogue' and '42 in main' by their size, whatever their
    order); a single unnamed device is the drogue."""
    d = len(names)
    areas = cd_areas if len(cd_areas) == d else tuple(range(d))
    order = sorted(range(d), key=lambda k: (areas[k], k))
    drogue = names.index("drogue") if "drogue" in names else None
    main = names.index("main") if "main" in names else None
    if drogue is None:
        drogue = next((k for k in order if k != main), -1)
    if main is None:
        main = next((k for k in reversed(order) if k != drogue), -1)
    return drogue, main


def _noise(noise: tuple[NoiseTerm, ...]):
    knob = np.array([KNOB_CODES[t.knob] for t in noise], np.int64)
    process = np.array([steps.PROCESS_CODES[t.process] for t in noise], np.int64)
    scale = np.array([t.scale for t in noise], float)
    word = np.array([rng.stream_word(t.stream) for t in noise], np.uint64)
    return knob, process, scale, word


def needs_compiling() -> bool:
    """True when this machine has no compiled engine cached yet (the first run compiles it)."""
    if _jit.DISABLED or kernel.fly_block.signatures:
        return False
    try:  # numba's own cache folder for this source file (one per install path)
        folder = Path(kernel.fly_block._cache._cache_path)
    except AttributeError:  # another numba layout: look anywhere under the engine's cache
        folder = _jit.CACHE_DIR
    return not any(folder.rglob("kernel._fly_block*.nbi"))


def fly(veh: Vehicle | list[Vehicle], params: FlightParams | list[FlightParams], settings: Settings,
        keys: np.ndarray, noise: tuple[NoiseTerm, ...] = (), kept: np.ndarray | None = None,
        noise_keys: np.ndarray | None = None, gust_keys: np.ndarray | None = None) -> FlownBatch:
    """Fly N flights (the columns of ``params``) from the rail to the ground.

    ``keys`` (N,) are the flights' random-stream keys; each noise term and the gust series draw
    from them unless ``noise_keys`` (N, terms) or ``gust_keys`` (N,) say otherwise (a Sobol
    design's column for one of them flies another row's stream: ``montecarlo.design``).

    A multi-stage path gives a list of segments (``params``: the stack first, then the body the
    path follows after each separation, each segment's ``config_index`` naming its entry of the
    list of vehicle configurations ``veh``); the last segment's body deploys its recovery.
    """
    vehicles = list(veh) if isinstance(veh, list | tuple) else [veh]
    segments = list(params) if isinstance(params, list | tuple) else [params]
    body_params, body = segments[-1], vehicles[int(np.asarray(segments[-1].config_index).flat[0])]
    n = segments[0].size
    kept = np.arange(0) if kept is None else np.asarray(kept, np.int64)
    keys = np.asarray(keys, np.uint64)
    fp = _flight_records(segments, keys, vehicles[0], keys if gust_keys is None else gust_keys)
    if noise_keys is None:
        noise_keys = np.repeat(keys[:, None], len(noise), axis=1)
    noise_keys = np.ascontiguousarray(noise_keys, np.uint64).reshape(n, len(noise))
    devices, layers = _devices(body_params), _layers(segments[0])
    triggers = np.array([TRIGGER_CODES[t] for t in body.device_triggers], np.int64)
    wind_tables = _wind_tables(vehicles[0])
    wind_index = np.asarray(segments[0].wind_table_index, float).astype(np.int64)
    motor, ox, fu, aero, config_f = _configurations(vehicles)
    sf, si = _settings(body, settings)
    noise_arrays = _noise(tuple(noise))
    events = np.empty((n, len(EVENT_NAMES)))
    status = np.empty(n, np.int8)
    steps = np.zeros(n, np.uint64)
    kept_row = np.full(n, -1, np.int64)
    kept_row[kept] = np.arange(kept.size)
    variables = len(TRAJECTORY_VARS)
    traj = np.full((kept.size, variables, 0), np.nan, np.float32)  # (allocated once the first flight is seen)
    hist = HistoryAccumulator.empty(FIRST_CAP)
    block_fn = kernel.fly_block if parallel_here() else kernel.fly_block_serial
    most = max(1, math.ceil(settings.max_time_s / settings.output_dt_s) + 2)
    cap = None
    args = (fp, devices, triggers, layers, wind_tables, wind_index, motor, ox, fu, aero, config_f, sf, si,
            *noise_arrays, noise_keys, events, status, steps)

    def run(start, stop, size, scratch=True):
        shape = (stop - start, variables, size)
        samples = _scratch(math.prod(shape))[:math.prod(shape)].reshape(shape) if scratch else np.empty(shape)
        counts = np.empty(stop - start, np.int64)
        with np.errstate(over="ignore"):  # (plain Python, NUMBA_DISABLE_JIT: the streams' uint64 words wrap)
            block_fn(start, stop, *args, samples, counts)
        return samples, counts

    start = 0
    while start < n:
        if cap is None:  # the first flight alone, with room for max_time: it sizes the buffers
            samples, counts = run(0, 1, most)
            stop = 1
        else:
            stop = min(n, start + BLOCK)
            samples, counts = run(start, stop, cap)
        longest = int(counts.max())
        cap = max(cap or 0, min(most, int(1.25 * longest) + 64))
        if longest > hist.samples:  # grown to the blocks' buffer width (the longest flight's + 25 %)
            hist = hist.grown(max(longest, cap))
        if longest > traj.shape[2]:
            grown = _kept_rows(traj.shape[:2] + (max(longest, cap),))
            grown[:, :, :traj.shape[2]] = traj
            traj = grown
        width = samples.shape[2]
        lo = 0
        for b in np.flatnonzero(counts > width).tolist() + [stop - start]:
            if b > lo:  # the rows that fitted, then one that did not, flown again with room
                _merge(samples[lo:b], counts[lo:b], kept_row[start + lo:start + b], traj, hist)
            if b < stop - start:
                again, again_counts = run(start + b, start + b + 1, int(counts[b]), scratch=False)
                _merge(again, again_counts, kept_row[start + b:start + b + 1], traj, hist)
            lo = b + 1
        start = stop
    used = int(hist.count.nonzero()[0].max()) + 1 if hist.count.any() else 0
    history = HistoryAccumulator(hist.count[:used], hist.total[:, :used], hist.total_sq[:, :used],
                                 hist.minimum[:, :used], hist.maximum[:, :used])
    # views into the one (K, 12, T) array, not copies: fresh memory is page faults (tens of MB)
    trajectories = {v: traj[:, k, :used] for k, v in enumerate(TRAJECTORY_VARS)}
    return FlownBatch(status, {name: events[:, k].copy() for k, name in enumerate(EVENT_NAMES)}, kept,
                      trajectories, history, steps.astype(np.int64))


def _scratch(size: int) -> np.ndarray:
    """This thread's output-grid buffer of at least ``size`` floats, reused by every block it
    flies: fresh memory is paid for in page faults (the kernel zeroes each new page), ≈ 90 MB a
    block of 256 Calisto flights, once per block when each had its own. Grown by a quarter
    more than asked: the next blocks' longer flights fit."""
    buf = getattr(_LOCAL, "samples", None)
    if buf is None or buf.size < size:
        buf = _LOCAL.samples = None  # (the old one released before the larger is allocated)
        buf = _LOCAL.samples = np.empty(int(1.25 * size))
    return buf


POOLED = 2  # kept-trajectory arrays a thread keeps for its next batches


def _kept_rows(shape: tuple[int, ...]) -> np.ndarray:
    """A NaN-filled float32 array for a batch's kept trajectories: one of this thread's pooled
    arrays when one is free (only the pool refers to it: the batch it was lent to and every view
    of it are gone, e.g. once the store wrote them), else a new one, pooled while the pool has
    room. Fresh memory is paid for in page faults: ≈ 90 MB, 0.3 s on the benchmark machine, for
    a chunk of 500 kept Calisto flights, once per chunk when each had its own."""
    size = math.prod(shape)
    if not size:
        return np.full(shape, np.nan, np.float32)
    pool = _LOCAL.__dict__.setdefault("kept", [])
    free = [slot for slot in range(len(pool)) if sys.getrefcount(pool[slot]) == 2]  # (the pool's, the call's)
    if free and pool[free[0]].size >= size:
        slot = free[0]
    elif free or len(pool) < POOLED:  # a free one too small, or room: a new one of this size
        slot = free[0] if free else len(pool)
        pool[slot:slot + 1] = [np.empty(int(1.25 * size), np.float32)]
    else:
        return np.full(shape, np.nan, np.float32)
    rows = pool[slot][:size].reshape(shape)
    rows.fill(np.nan)
    return rows


def _merge(samples, counts, kept_row, traj, hist: HistoryAccumulator) -> None:
    kernel.merge_history(samples, counts, samples.shape[1], kept_row, traj, hist.count, hist.total,
                         hist.total_sq, hist.minimum, hist.maximum)


__all__ = ["Settings", "NoiseTerm", "FlownBatch", "fly", "needs_compiling"]
