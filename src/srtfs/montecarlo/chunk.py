"""Fly one chunk of a batch: draw its flights' values, build the arrays, run the engine."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from srtfs.config import Config
from srtfs.core import engine, rng
from srtfs.core.records import BodyResult, ChunkResult
from srtfs.flight import build_settings, check_dispersible
from srtfs.montecarlo import dispersions, weather
from srtfs.montecarlo.noise import noise_terms, source_keys
from srtfs.stacks import body_paths


@dataclass(frozen=True)
class ChunkTask:
    """Everything a worker needs for one chunk (picklable; the config carries its files' data)."""

    cfg: Config
    seed: int
    chunk: int
    start: int
    stop: int
    keep_trajectories: int
    # (random source, first flight index): that source draws from those flights' keys (a Sobol
    # design's AB rows of a noise term or of the gusts, ``design.py``); the rest draw from the flights' own
    other_keys: tuple[tuple[str, int], ...] = ()

    @property
    def flights(self) -> np.ndarray:
        return np.arange(self.start, self.stop, dtype=np.int64)


def fly_chunk(task: ChunkTask) -> ChunkResult:
    """The flown chunk: events, the dispersed values, kept trajectories and statistics."""
    cfg, flights = task.cfg, task.flights
    check_dispersible(cfg, cfg.uncertainty.dispersions)
    keys = rng.flight_keys(task.seed, flights)
    values = dispersions.sample(cfg, keys)
    profiles = None
    if cfg.atmosphere.per_flight_weather:  # each flight its own launch time and ensemble member
        fw = weather.flight_profiles(cfg, values, flights.size)
        profiles = (fw.profiles, fw.index)
    kept = np.flatnonzero(flights < task.keep_trajectories)
    settings, noise = build_settings(cfg), noise_terms(cfg)
    noise_keys, gust_keys = source_keys(cfg, task.seed, keys, task.other_keys)
    paths = body_paths(cfg, flights.size, values, profiles)  # the top stage first
    flown = [engine.fly(path.vehicles, path.segments, settings, keys, noise, kept, noise_keys, gust_keys)
             for path in paths]
    top = flown[0]
    bodies = {path.name: BodyResult(path.name, f.status, f.events, f.trajectories)
              for path, f in zip(paths[1:], flown[1:], strict=True)}
    return ChunkResult(
        chunk=task.chunk, flights=flights, status=top.status, events=top.events,
        params={k: np.asarray(v, float) for k, v in values.items()},
        output_dt_s=cfg.simulation.output_dt, kept_rows=flights[kept],
        trajectories=top.trajectories, history=top.history, bodies=bodies,
    )


PILOT_FLIGHTS = 8  # flown to size a run whose max_time bound would not fit (``pilot_samples``)
PILOT_HEADROOM = 1.25  # the run's flights may fly this much longer than the pilot's longest


def pilot_samples(cfg: Config, seed: int, flights: int, bound: int) -> tuple[int, int]:
    """The output samples to size the store for, from the batch's first flights (flown here,
    not stored): (their longest, the mean length of a body's trajectory), each plus a quarter,
    at most the max_time bound. A kept trajectory's samples after its landing are NaN, which
    the store's compression all but removes, so the store is sized on the mean and a chunk's
    arrays on the longest. The run's per-chunk room check still guards what the estimate
    misses (docs/store.md)."""
    n = min(PILOT_FLIGHTS, flights)
    pilot = fly_chunk(ChunkTask(cfg, seed, 0, 0, n, keep_trajectories=n))
    lengths = [_flown_samples(pilot.trajectories)]
    lengths += [_flown_samples(body.trajectories) for body in pilot.bodies.values()]
    flown = np.concatenate(lengths)
    if not flown.any():
        return bound, bound
    return (min(bound, math.ceil(PILOT_HEADROOM * int(flown.max()))),
            min(bound, math.ceil(PILOT_HEADROOM * float(flown.mean()))))


def _flown_samples(trajectories: dict) -> np.ndarray:
    """Per kept row: the samples up to its last finite one (0 for a row never sampled)."""
    tracks = [np.isfinite(t) for t in trajectories.values()]
    if not tracks:
        return np.zeros(0, int)
    finite = np.logical_or.reduce(tracks)
    last = finite.shape[1] - np.argmax(finite[:, ::-1], axis=1)
    return np.where(finite.any(axis=1), last, 0)
