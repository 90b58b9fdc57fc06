"""Fly one chunk of a batch: draw its flights' values, build the arrays, run the engine."""

from __future__ import annotations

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
