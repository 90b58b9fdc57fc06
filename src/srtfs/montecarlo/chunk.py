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


def pilot_samples(cfg: Config, seed: int, flights: int, bound: int) -> int:
    """The output samples to size the store for, from the batch's first flights (flown here,
    not stored): their longest plus a quarter, at most the max_time bound. The run's per-chunk
    room check still guards what the estimate misses (docs/store.md)."""
    n = min(PILOT_FLIGHTS, flights)
    pilot = fly_chunk(ChunkTask(cfg, seed, 0, 0, n, keep_trajectories=n))
    longest = int(np.flatnonzero(pilot.history.count)[-1]) + 1 if pilot.history.count.any() else bound
    for body in pilot.bodies.values():
        for track in body.trajectories.values():
            finite = np.flatnonzero(np.isfinite(track).any(axis=0))
            longest = max(longest, int(finite[-1]) + 1 if finite.size else 0)
    return min(bound, math.ceil(PILOT_HEADROOM * longest))
