"""A Sobol (Saltelli) design over a flight's random inputs: which values each flight flies, and
with which random-stream keys, so that variance-based sensitivity indices can be estimated.

The design has D columns, each one input:

- every dispersed key (sorted), mapped from its unit column through its inverse CDF
  (``dispersions.draw``);
- the per-flight weather draws of a launch window or ``member: all`` (``launch.time``,
  ``atmosphere.member``) and every failure flag (``recovery.<name>.failed``,
  ``stages.<name>.ignition.failed``), mapped as their random draws map their uniforms;
- every per-step noise term (``noise.<config path>``) and the gust series (``gusts``): random
  sources with no per-flight value. Such a column's value is *which random stream* the source
  draws from: rows of A and B fly their own flights' keys, and a row of AB_i flies A's key for
  every source but source i, which draws from B's (``noise.source_keys``).

SALib's ``sample.sobol`` (scrambled Sobol' sequence, Saltelli 2010, no second-order rows) gives
N·(D+2) rows in unit uniforms. The store holds them in blocks of N flights: block 0 is the
matrix A, blocks 1..D are AB_i (A with column i taken from B), block D+1 is B. Flight
``k·N + j`` is row ``j`` of block ``k``; ``store_order`` turns that into SALib's order.

Stores written before each source had its own column have one column ``noise`` for all of
them (and draw the failures from the flight's key): its AB rows fly B's keys for everything
random; they are flown and read as they were written.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from srtfs.config import Config, get_path
from srtfs.core.records import ChunkResult
from srtfs.errors import ConfigError
from srtfs.montecarlo import dispersions
from srtfs.montecarlo.chunk import ChunkTask
from srtfs.montecarlo.noise import random_sources
from srtfs.montecarlo.sources import NOISE_INPUT, is_source

U_EPS = 1e-12  # Sobol points may touch 0; inverse CDFs need the open interval


def inputs(cfg: Config) -> list[str]:
    """The design's columns: the dispersed keys (sorted), the per-flight weather draws, the
    failure flags, the noise terms and the gusts (each where there is any)."""
    names = sorted(cfg.uncertainty.dispersions)
    if not names:
        where = cfg.source_name
        raise ConfigError(where, "uncertainty.design",
                          "'sobol' needs at least one entry under uncertainty.dispersions (nothing is dispersed)")
    return names + dispersions.weather_inputs(cfg) + dispersions.failure_paths(cfg) + random_sources(cfg)


def base_samples(flights: int, columns: int) -> int:
    """N for at least ``flights`` flights: flights are rounded up to N·(D+2)."""
    return max(2, math.ceil(int(flights) / (columns + 2)))


def unit_design(columns: int, n: int, seed: int) -> np.ndarray:
    """(N·(D+2), D) unit uniforms in block order (A, AB_1..AB_D, B), from SALib."""
    from SALib.sample import sobol as sobol_sample

    problem = {"num_vars": columns, "names": [f"x{i}" for i in range(columns)],
               "bounds": [[0.0, 1.0]] * columns}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # N need not be a power of 2 (SALib warns)
        rows = sobol_sample.sample(problem, n, calc_second_order=False, scramble=True,
                                   seed=int(seed) % 2**32)
    rows = np.clip(rows, U_EPS, 1.0 - U_EPS)
    # SALib's order is interleaved (row j·(D+2)+k); the store's is by block (k·N + j)
    return rows.reshape(n, columns + 2, columns).transpose(1, 0, 2).reshape(-1, columns)


def store_order(values: np.ndarray, n: int, columns: int) -> np.ndarray:
    """Per-flight values in store (block) order → SALib's interleaved order."""
    return np.asarray(values).reshape(columns + 2, n).T.reshape(-1)


@dataclass(frozen=True)
class Block:
    """Rows [start, stop) of the store, flown with the keys of flights [key_start, ...); the
    random ``source`` (if any) draws from the keys of flights [source_start, ...) instead."""

    start: int
    stop: int
    key_start: int
    source: str | None = None
    source_start: int = 0


def blocks(n: int, names: list[str]) -> list[Block]:
    """The D+2 blocks with the flight index each one's random-stream keys come from."""
    d = len(names)
    b_start = (d + 1) * n
    out = [Block(0, n, 0)]
    for i, name in enumerate(names, start=1):
        if is_source(name):
            out.append(Block(i * n, (i + 1) * n, 0, name, b_start))
        else:  # (the single column of earlier stores: all of B's streams)
            out.append(Block(i * n, (i + 1) * n, b_start if name == NOISE_INPUT else 0))
    out.append(Block(b_start, b_start + n, b_start))
    return out


def values(cfg: Config, names: list[str], unit_rows: np.ndarray) -> dict[str, np.ndarray]:
    """{dotted path: (n,) values} of design rows (n, D): each dispersion through its inverse
    CDF, the weather draws and failure flags as their random draws map a uniform."""
    disp = cfg.uncertainty.dispersions
    column = {name: unit_rows[:, i] for i, name in enumerate(names)}
    out = {path: dispersions.draw(disp[path], get_path(cfg, path), column[path]) for path in names if path in disp}
    out.update(dispersions.weather_values(cfg, unit_rows.shape[0], column.get(dispersions.MEMBER_PATH),
                                          column.get(dispersions.TIME_PATH)))
    for path, probability in dispersions.failure_probabilities(cfg).items():
        if path in column:
            out[path] = dispersions.draw_failures(probability, column[path])
    return out


def with_rows(cfg: Config, rows: dict[str, np.ndarray]) -> Config:
    """A copy of the config whose flights fly ``rows`` instead of their random draws."""
    unc = cfg.uncertainty.model_copy()
    unc._design_values = rows
    out = cfg.model_copy(update={"uncertainty": unc})
    return out


def tasks(cfg: Config, seed: int, names: list[str], unit_rows: np.ndarray, chunk_size: int,
          keep: int, only: np.ndarray | None = None) -> tuple[list[ChunkTask], dict[int, int]]:
    """The chunks of a design (cut inside blocks) and, per chunk number, the shift from the
    flights whose keys it flies with to the rows it fills. ``only``: flights still missing."""
    n = unit_rows.shape[0] // (len(names) + 2)
    out, shifts = [], {}
    chunk = -1
    for block in blocks(n, names):
        for start in range(block.start, block.stop, chunk_size):
            chunk += 1  # numbered over the whole design, so a resume keeps the numbers
            stop = min(block.stop, start + chunk_size)
            if only is not None and not np.any((only >= start) & (only < stop)):
                continue
            key0 = block.key_start + (start - block.start)
            shifts[chunk] = start - key0
            task_cfg = with_rows(cfg, values(cfg, names, unit_rows[start:stop]))
            other = ((block.source, block.source_start + (start - block.start)),) if block.source else ()
            # trajectories only where the keys' flights are the rows' own (block A)
            out.append(ChunkTask(task_cfg, seed, chunk, key0, key0 + stop - start,
                                 keep if key0 == start else 0, other))
    return out, shifts


def placed(chunk: ChunkResult, shifts: dict[int, int]) -> ChunkResult:
    """A chunk flown with another block's keys, moved to the rows it fills."""
    shift = shifts.get(chunk.chunk, 0) if shifts else 0
    if shift:
        chunk.flights = chunk.flights + shift
    return chunk
