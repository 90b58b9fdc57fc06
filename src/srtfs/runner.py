"""Run a batch: cut it into chunks, fly them on an executor, stream them into the store.

One writer (this process) appends each finished chunk to the HDF5 store as it arrives, so a
run interrupted by Ctrl-C or a dead worker leaves a readable store with every finished chunk;
``resume=True`` flies only the missing chunks, with the stored config, seed and chunk layout,
and ends with the store an uninterrupted run gives. Ctrl-C while a chunk is being written
waits for that write to end, so a chunk is stored whole or not at all.
"""

from __future__ import annotations

import contextlib
import math
import shutil
import signal
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs import geo
from srtfs.config import Config, load_config_text, quantity_unit
from srtfs.core.records import ChunkResult
from srtfs.errors import InputError, RunError
from srtfs.flight import check_dispersible
from srtfs.montecarlo.chunk import ChunkTask
from srtfs.montecarlo.executors import WorkerLost, default_workers, execute
from srtfs.store import StoreWriter, budget, open_results
from srtfs.store.writer import check_seed

# Flights per chunk: the step loop costs a fixed ~0.5 ms of numpy overhead per step whatever the
# chunk holds, so chunks of a few thousand flights vectorise well (docs/performance.md); four or
# more chunks keep two workers busy; 5,000 flights keep a chunk's memory and its save small.
MAX_CHUNK = 5000
MIN_CHUNK = 250


def auto_chunk_size(flights: int) -> int:
    """Flights per chunk when the config does not say: independent of the worker count."""
    return int(min(MAX_CHUNK, max(MIN_CHUNK, math.ceil(flights / 4))))


@dataclass
class Progress:
    """What a progress display is told after every chunk."""

    done: int
    total: int
    elapsed_s: float
    failed: int


def _site(cfg: Config) -> dict:
    return {"latitude_deg": cfg.site.latitude, "longitude_deg": cfg.site.longitude,
            "elevation_m": cfg.site.elevation}


def _with_geodetic(chunk: ChunkResult, site: dict) -> ChunkResult:
    ev = chunk.events
    ok = np.isfinite(ev["landing_east_m"])
    if ok.any():
        lat, lon = geo.enu_to_geodetic(site["latitude_deg"], site["longitude_deg"],
                                       ev["landing_east_m"][ok], ev["landing_north_m"][ok])
        ev["landing_latitude_deg"][ok] = np.ravel(lat)
        ev["landing_longitude_deg"][ok] = np.ravel(lon)
    return chunk


def _tasks(cfg: Config, seed: int, flights: int, chunk_size: int, keep: int, only: np.ndarray | None):
    tasks = []
    for c in range(math.ceil(flights / chunk_size)):
        start, stop = c * chunk_size, min(flights, (c + 1) * chunk_size)
        if only is not None and not np.any((only >= start) & (only < stop)):
            continue
        tasks.append(ChunkTask(cfg, seed, c, start, stop, keep))
    return tasks


def _keep(cfg: Config, flights: int) -> int:
    k = cfg.simulation.keep_trajectories
    return flights if k == "all" else min(int(k), flights)


@contextlib.contextmanager
def _signals_deferred():
    """Hold SIGINT/SIGTERM (when Python handles them) until the block ends, then deliver them.

    Used around every store write, so an interruption never leaves half a chunk behind.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        handler = signal.getsignal(sig)
        if callable(handler):  # Ctrl-C's default handler raises KeyboardInterrupt
            previous[sig] = signal.signal(sig, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    for sig in dict.fromkeys(caught):
        previous[sig](sig, None)


def _open_resumed(out: Path, flights: int | None, seed: int | None):
    writer = StoreWriter.resume(out, flights=flights, seed=seed)
    for name, asked, stored in (("flights", flights, writer.flights), ("seed", seed, writer.seed)):
        if asked is not None and int(asked) != stored:
            writer.close()
            raise InputError(f"{out}: --resume keeps the stored {name} ({stored}); got {asked}")
    cfg = load_config_text(writer.config_yaml, base_dir=out.parent, source_name=str(out))
    return writer, cfg


def _open_new(cfg: Config | None, out: Path, flights, seed, overwrite: bool, force: bool = False,
              workers: int = 1):
    if cfg is None:
        raise RunError("run needs a config (or resume=True)")
    flights = int(flights or cfg.simulation.flights)
    seed = int(cfg.simulation.seed if seed is None else seed)
    check_seed(seed)
    check_dispersible(cfg, cfg.uncertainty.dispersions)
    chunk_size = int(cfg.simulation.chunk_size or auto_chunk_size(flights))
    names = sorted(cfg.uncertainty.dispersions)
    sim = cfg.simulation
    est = budget.estimate(flights, _keep(cfg, flights), budget.samples_bound(sim.max_time, sim.output_dt),
                          len(names), chunk_size, workers)
    budget.check(out, est, flights, _keep(cfg, flights), force)
    return StoreWriter.create(
        out, config_yaml=cfg.resolved_yaml(), seed=seed, flights=flights,
        keep_trajectories=_keep(cfg, flights), param_names=names,
        param_units={name: quantity_unit(name) or "1" for name in names},
        site=_site(cfg), output_dt_s=cfg.simulation.output_dt, chunk_size=chunk_size,
        overwrite=overwrite,
    )


def run(cfg: Config | None, out: str | Path, *, flights: int | None = None, seed: int | None = None,
        workers: int | None = None, scheduler: str | None = None, resume: bool = False,
        overwrite: bool = False, on_progress: Callable[[Progress], None] | None = None,
        force: bool = False) -> Path:
    """Fly the batch into the store ``out``; returns its path. See the module docstring."""
    out = Path(out)
    workers = default_workers() if workers is None else max(1, int(workers))
    if resume:
        writer, cfg = _open_resumed(out, flights, seed)
        only = writer.missing_flights()
    else:
        writer, only = _open_new(cfg, out, flights, seed, overwrite, force, workers), None
    flights, seed, chunk_size = writer.flights, writer.seed, writer.chunk_size
    site = _site(cfg)
    tasks = _tasks(cfg, seed, flights, chunk_size, _keep(cfg, flights), only)
    done = flights - sum(t.stop - t.start for t in tasks)
    failed, t0 = 0, time.perf_counter()
    complete = False
    chunks = execute(tasks, workers, scheduler)
    try:
        for chunk in chunks:
            with _signals_deferred():
                writer.write_chunk(_with_geodetic(chunk, site))
            done += chunk.flights.size
            failed += int(np.sum(chunk.status > 0))
            if on_progress:
                on_progress(Progress(done, flights, time.perf_counter() - t0, failed))
        complete = True
    except (KeyboardInterrupt, WorkerLost) as exc:
        why = "interrupted" if isinstance(exc, KeyboardInterrupt) else str(exc)
        raise RunError(
            f"{why}: {writer.done_flights} of {flights} flights are saved in {out}; "
            f"`srtfs run CONFIG -o {out} --resume` flies the rest"
        ) from None
    finally:
        with _signals_deferred():
            if hasattr(chunks, "close"):
                chunks.close()
            writer.finalize(complete=complete)
            writer.close()
    return out


def simulate(cfg: Config, flights: int | None = None, seed: int | None = None, workers: int = 1):
    """Fly a batch and return its results (``srtfs.store.Results``) without naming a file.

    The store lives in a temporary folder that is removed when the results are closed or
    collected (or when the run fails): nothing is left behind.
    """
    folder = Path(tempfile.mkdtemp(prefix="srtfs-"))
    try:
        path = run(cfg, folder / f"{cfg.name or 'srtfs'}.h5", flights=flights, seed=seed,
                   workers=workers)
        return open_results(path).owning(folder)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise


__all__ = ["run", "simulate", "Progress", "auto_chunk_size"]
