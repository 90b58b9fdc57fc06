"""Fly one chunk of a batch: draw its flights' values, build the arrays, run the engine."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srtfs.config import Config
from srtfs.core import engine, rng
from srtfs.core.records import ChunkResult
from srtfs.flight import build_params, build_settings, build_vehicle, check_dispersible
from srtfs.montecarlo import dispersions, weather
from srtfs.montecarlo.noise import noise_terms


@dataclass(frozen=True)
class ChunkTask:
    """Everything a worker needs for one chunk (picklable; the config carries its files' data)."""

    cfg: Config
    seed: int
    chunk: int
    start: int
    stop: int
    keep_trajectories: int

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
    params = build_params(cfg, flights.size, values, profiles)
    kept = np.flatnonzero(flights < task.keep_trajectories)
    flown = engine.fly(build_vehicle(cfg, profiles), params, build_settings(cfg), keys, noise_terms(cfg),
                       kept)
    return ChunkResult(
        chunk=task.chunk, flights=flights, status=flown.status, events=flown.events,
        params={k: np.asarray(v, float) for k, v in values.items()},
        output_dt_s=cfg.simulation.output_dt, kept_rows=flights[kept],
        trajectories=flown.trajectories, history=flown.history,
    )
