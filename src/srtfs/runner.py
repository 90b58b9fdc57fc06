"""Run a batch: cut it into chunks, fly them on an executor, stream them into the store.

One writer (this process) appends each finished chunk to the HDF5 store as it arrives, so a
run interrupted by Ctrl-C or a dead worker leaves a readable store with every finished chunk;
``resume=True`` flies only the missing chunks, with the stored config, seed and chunk layout,
and ends with the store an uninterrupted run gives. Ctrl-C while a chunk is being written
waits for that write to end, so a chunk is stored whole or not at all.

Two variants (docs/sensitivity.md): ``until`` (an ``srtfs.analysis.convergence.Until``) flies
rounds of chunks of at most 1,000 flights and stops once every named statistic's interval is
narrow enough, ``flights`` being the cap; a config with ``uncertainty.design: sobol`` flies a
Saltelli design (``montecarlo/design.py``) instead of independent random draws.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import math
import os
import shutil
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.config import Config, load_config_text, quantity_unit
from srtfs.config.paths import (
    changed_inputs,
    input_digests,
    moved_inputs,
    refuse_output_over_inputs,
)
from srtfs.core._jit import engine_label
from srtfs.core.records import TRAJECTORY_VARS, ChunkResult
from srtfs.errors import InputError, RunError, in_command, said
from srtfs.flight import check_dispersible
from srtfs.montecarlo import design, noise
from srtfs.montecarlo.arguments import (
    check_arguments,
    refuse_overwrite_with_resume,
    warn_before_flying,
    warn_other_config,
)
from srtfs.montecarlo.chunk import ChunkTask, pilot_samples
from srtfs.montecarlo.dispersions import (
    FAILED_UNITS,
    WEATHER_UNITS,
    failure_paths,
    weather_paths,
)
from srtfs.montecarlo.executors import WorkerLost, check_cluster, cluster, default_workers, execute
from srtfs.montecarlo.stops import signals_deferred, stop_requested
from srtfs.store import StoreWriter, budget, open_results
from srtfs.store.teardown import quiet_h5py_teardown
from srtfs.store.writer import check_seed

# Flights per chunk: a chunk is the unit of saving and resuming; its flights run in parallel
# blocks inside the kernel. Four or more chunks give an interrupted run something to keep;
# 5,000 flights keep a chunk's memory and its save small.
MAX_CHUNK = 5000
MIN_CHUNK = 250
UNTIL_CHUNK = 1000  # while converging, chunks hold at most this many flights (SPEC §7)
# ``simulate`` holds a batch's store in memory when its kept trajectories take at most this
# (float32, every variable, at the longest output grid); a larger one goes to a temporary file.
MEMORY_STORE_MAX_BYTES = 512 * 2**20


def auto_chunk_size(flights: int) -> int:
    """Flights per chunk when the config does not say: independent of the worker count."""
    return int(min(MAX_CHUNK, max(MIN_CHUNK, -(-int(flights) // 4))))  # (whole numbers: any count)


@dataclass
class Progress:
    """What a progress display is told after every chunk."""

    done: int
    total: int
    elapsed_s: float
    failed: int
    convergence: dict | None = None  # a --until run: the last check (Until.check)


def _site(cfg: Config) -> dict:
    return {"latitude_deg": cfg.site.latitude, "longitude_deg": cfg.site.longitude,
            "elevation_m": cfg.site.elevation}


def _with_geodetic(chunk: ChunkResult, site: dict) -> ChunkResult:
    """Landing latitude and longitude of every body from its east/north offsets (pyproj, imported
    here: a batch of several chunks imports it while its second chunk flies)."""
    from srtfs import geo
    for ev in [chunk.events] + [body.events for body in chunk.bodies.values()]:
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


def _open_resumed(out: Path, flights: int | None, seed: int | None):
    writer = StoreWriter.resume(out, flights=flights, seed=seed)
    for name, asked, stored in (("flights", flights, writer.flights), ("seed", seed, writer.seed)):
        if asked is not None and int(asked) != stored:
            writer.close()
            raise InputError(f"{out}: {said('--resume', 'resume=True')} keeps the stored {name} ({stored}); got {asked}")
    digests, text = moved_inputs(writer.attrs.get("input_digests"), writer.attrs.get("store_folder"), out,
                                 writer.config_yaml)
    cfg = load_config_text(text, base_dir=out.parent, source_name=str(out))
    changed = changed_inputs(digests, cfg)
    if changed:
        writer.close()
        raise InputError(f"{out}: {changed[0]} changed since this store was begun (its flights so far flew "
                         "the earlier file); restore it to resume, or fly the store again with --overwrite")
    flown_by, now = writer.attrs.get("engine"), engine_label()
    if flown_by and flown_by != now:  # two kernels' flights in one store: said, and recorded
        writer.set_attrs(engine_resumed=now)
        warnings.warn(f"{out}: its flights so far were flown by {flown_by}; the rest are flown by {now} "
                      "(attribute engine_resumed); fly it again for one kernel's flights", stacklevel=2)
    return writer, cfg


def _open_new(cfg: Config | None, out: Path, flights, seed, overwrite: bool, until=None,
              force: bool = False, workers: int = 1, memory: bool = False):
    """The writer of a new store at ``out`` (held in memory and named ``out`` if ``memory``)."""
    if cfg is None:
        raise RunError("run needs a config (or resume=True)")
    if not memory:
        refuse_output_over_inputs(cfg, out)
    flights = int(flights or cfg.simulation.flights)
    seed = int(cfg.simulation.seed if seed is None else seed)
    check_seed(seed)
    check_dispersible(cfg, cfg.uncertainty.dispersions)
    sobol = cfg.uncertainty.design == "sobol"
    if sobol and until is not None:
        raise InputError(f"{said('--until', 'until')} flies independent random flights; it cannot be used with "
                         "uncertainty.design: sobol")
    if sobol:
        inputs = design.inputs(cfg)
        base = design.base_samples(flights, len(inputs))
        flights = base * (len(inputs) + 2)
    chunk_size = int(cfg.simulation.chunk_size or auto_chunk_size(flights))
    keep = _keep(cfg, flights)
    if until is not None:
        chunk_size = min(chunk_size, UNTIL_CHUNK)
    if sobol:
        chunk_size, keep = min(chunk_size, base), min(keep, base)
    names = sorted(cfg.uncertainty.dispersions)
    units = {name: quantity_unit(name) or "1" for name in names}
    units.update({name: WEATHER_UNITS[name] for name in weather_paths(cfg)})  # launch.time, member
    units.update({name: FAILED_UNITS for name in failure_paths(cfg)})  # recovery.<name>.failed
    sim = cfg.simulation
    bound = budget.samples_bound(sim.max_time, sim.output_dt)
    bodies = len(cfg.stage_list())
    est = budget.estimate(flights, keep, bound, len(names), chunk_size, workers, bodies)
    refused = budget.refusal(out, est, flights, keep, disk=not memory, forced=force)
    if refused is not None:  # sized again on the batch's first flights (most land long before max_time)
        longest, mean = pilot_samples(cfg, seed, flights, bound)
        est = budget.estimate(flights, keep, longest, len(names), chunk_size, workers, bodies, mean)
        refused = budget.refusal(out, est, flights, keep, disk=not memory, forced=force)
    if refused is not None:
        raise InputError(refused)
    layout = dict(
        config_yaml=cfg.resolved_yaml(), seed=seed, flights=flights,
        keep_trajectories=keep, param_names=names + weather_paths(cfg) + failure_paths(cfg),
        param_units=units,
        site=_site(cfg), output_dt_s=cfg.simulation.output_dt, chunk_size=chunk_size,
        resizable=until is not None,
        attrs={"engine": engine_label(), "model": cfg.simulation.model,
               "input_digests": json.dumps(input_digests(cfg)),  # (a resume checks them)
               # the config flown, that no report of this store may write over
               "config_file": str(cfg.source_path.resolve()) if cfg.source_path is not None else "",
               **({} if memory else {"store_folder": str(out.parent.resolve())})},  # (moved: found again)
        bodies=[stage.name for stage in reversed(cfg.stage_list())],  # top stage first
    )
    if memory:
        writer = StoreWriter.in_memory(str(out), **layout)
    else:
        writer = StoreWriter.create(out, overwrite=overwrite, **layout)
    try:
        if sobol:
            writer.set_attrs(design="sobol", design_base_samples=base, design_inputs=json.dumps(inputs))
            writer.write_dataset("design/unit_rows", design.unit_design(len(inputs), base, seed), "1")
        else:  # the sources without a per-flight value, for ``srtfs sensitivity`` to list
            writer.set_attrs(design="random", random_sources=json.dumps(noise.random_sources(cfg)))
        if until is not None:
            writer.set_attrs(until=json.dumps(until.specs), until_level=until.level, until_cap=flights)
    except BaseException:  # the new store is not left behind, nor its lock held
        writer.close()
        if not memory:
            out.unlink(missing_ok=True)
        raise
    return writer


def run(cfg: Config | str | Path | None, out: str | Path, *, flights: int | None = None,
        seed: int | None = None, workers: int | None = None, scheduler: str | None = None,
        resume: bool = False, overwrite: bool = False,
        on_progress: Callable[[Progress], None] | None = None, until=None, force: bool = False) -> Path:
    """Fly a Monte Carlo batch into the HDF5 store ``out`` (``srtfs run``); returns its path.

    ``cfg`` is a loaded config or a config file's path (None with ``resume``: the stored one).
    ``flights`` and ``seed`` default to the config's ``simulation.flights`` and ``seed``;
    ``workers`` to every core of this machine (threads of the compiled kernel); ``scheduler``
    (``tcp://HOST:PORT``) flies the chunks on a Dask cluster instead. An existing ``out`` is
    refused unless ``overwrite=True``; ``resume=True`` completes an interrupted store with its
    stored config, seed and flights. ``on_progress`` is called after every stored chunk with a
    ``Progress`` (done, total, elapsed_s, failed, check). ``until`` (an
    ``srtfs.analysis.convergence.Until``) stops once its statistics have converged, ``flights``
    being the cap. A store too large for the disk or memory is refused unless ``force=True``.
    Errors are ``srtfs.errors`` exceptions: ``InputError`` for bad arguments and input,
    ``RunError`` for an interrupted run (its flights saved, resumable). More: the module
    docstring, docs/montecarlo.md."""
    if on_progress is not None and not callable(on_progress):  # (checked before any flight)
        raise InputError(f"on_progress: expected a function taking a srtfs.Progress, got {on_progress!r}")
    if not isinstance(out, (str, os.PathLike)):
        raise InputError(f"out: expected the store's path (str or pathlib.Path), got {type(out).__name__}")
    out = Path(out)
    refuse_overwrite_with_resume(overwrite, resume)
    cfg, flights, seed, until = check_arguments(cfg, flights, seed, workers, until, resume)
    if cfg is not None and not in_command():  # (the command prints them itself, before its notice)
        warn_before_flying(cfg)
    workers = default_workers() if workers is None else max(1, int(workers))
    with cluster(scheduler) if scheduler is not None else contextlib.nullcontext() as client:
        if client is not None:  # before any store is opened: a refused cluster changes no file
            check_cluster(client, scheduler)
            workers = max(1, sum(client.nthreads().values()))  # (--until's rounds: a chunk per worker thread)
        with signals_deferred(deliver=False):  # (a stop now is seen by _fly_into, which closes the store)
            if resume:
                given = cfg
                writer, cfg = _open_resumed(out, flights, seed)
                only = writer.missing_flights()
                warn_other_config(given, cfg, out)
            else:
                writer, only = _open_new(cfg, out, flights, seed, overwrite, until, force, workers), None
        _fly_into(writer, cfg, only, workers, client, on_progress, until)
    from srtfs.store import any_succeeded

    if not any_succeeded(out) and not _SIMULATING.get():  # (simulate names its batch itself)
        _warn_all_failed(out)
    return out


_SIMULATING = contextvars.ContextVar("srtfs_simulating", default=False)  # simulate's large batch (named by it)


def _warn_all_failed(where) -> None:
    from srtfs.errors import FlightsFailedWarning

    warnings.warn(f"{where}: every flight failed (their status codes: results.status; `srtfs stats` "
                  "lists the reasons, `srtfs check` the rocket's margins and thrust-to-weight)",
                  FlightsFailedWarning, stacklevel=3)


def _fly_into(writer, cfg: Config, only, workers: int, client, on_progress, until,
              memory: bool = False) -> None:
    """Fly the store's missing flights (``only``, or all), write them, finalize and close it."""
    out = writer.path
    flights, seed, chunk_size = writer.flights, writer.seed, writer.chunk_size
    site = _site(cfg)
    keep = writer.keep_trajectories
    shifts = {}
    with signals_deferred(deliver=False):
        if writer.attrs.get("design") == "sobol":
            tasks, shifts = design.tasks(cfg, seed, json.loads(writer.attrs["design_inputs"]),
                                         writer.read("design/unit_rows"), chunk_size, keep, only)
        else:
            tasks = _tasks(cfg, seed, flights, chunk_size, keep, only)
    state = {"done": flights - sum(t.stop - t.start for t in tasks), "failed": 0,
             "t0": time.perf_counter(), "check": None}
    complete = False

    def fly(batch):
        if stop_requested.is_set():  # (a stop while the store was made, or a swallowed one)
            raise KeyboardInterrupt
        chunks = execute(batch, workers, client)
        try:
            for chunk in chunks:
                chunk = _with_geodetic(design.placed(chunk, shifts), site)
                if not memory:  # (a write that meets a full disk can leave the file unreadable)
                    budget.check_room(out, chunk)
                with signals_deferred():
                    try:
                        writer.write_chunk(chunk)
                    except (OSError, RuntimeError) as exc:  # the disk or file system refused it
                        raise budget.DiskFull(f"writing the store failed ({str(exc).split('(')[0].strip()}); "
                                              f"{budget.free_text(out)}") from None
                state["done"] += chunk.flights.size
                state["failed"] += int(np.sum(chunk.status > 0))
                if on_progress:
                    on_progress(Progress(state["done"], flights, time.perf_counter() - state["t0"],
                                         state["failed"], state["check"]))
                if stop_requested.is_set():
                    raise KeyboardInterrupt
        finally:
            if hasattr(chunks, "close"):
                with signals_deferred():
                    chunks.close()

    hooks = sys.unraisablehook, sys.excepthook
    if not memory:
        quiet_h5py_teardown()
    try:
        if until is None:
            fly(tasks)
        else:
            _fly_until(writer, until, tasks, workers, fly, state, on_progress)
        complete = True
    except (KeyboardInterrupt, WorkerLost, budget.DiskFull) as exc:
        state["broken"] = isinstance(exc, budget.DiskFull)  # then no /history now: a resume rebuilds it
        why = "interrupted" if isinstance(exc, KeyboardInterrupt) else str(exc)
        if memory:
            raise RunError(f"{why} after {writer.done_flights} of {writer.flights} flights "
                           "(srtfs.simulate keeps no store to resume)") from None
        error = RunError(
            f"{why}: {writer.done_flights} of {writer.flights} flights are saved in {out}; "
            + said(f"`srtfs run -o {out} --resume` ", f"srtfs.run(None, {str(out)!r}, resume=True) ")
            + ("finishes the store" if writer.done_flights == writer.flights
                                                 else "flies the rest"))
        error.broken_store = bool(state.get("broken"))  # the CLI then exits without h5py's teardown
        error.interrupted = isinstance(exc, KeyboardInterrupt)
        raise error from None
    finally:
        stop_requested.clear()  # (the next run in this process starts unstopped)
        try:
            with signals_deferred():
                try:
                    _end(writer, complete, bool(state.get("broken")))
                finally:
                    sys.unraisablehook, sys.excepthook = hooks
        except KeyboardInterrupt:  # a signal held while the store was closed
            if complete and not memory:
                raise interrupted_at_the_end(flights, out) from None
            if complete:
                raise
            # else the interruption's or the failure's own error is on its way


def interrupted_at_the_end(flights: int, out) -> RunError:
    """The error of a stop signal that came once every flight was stored."""
    return RunError(f"interrupted as the run ended: all {flights} flights are saved in {out}")


def _end(writer, complete: bool, broken: bool) -> None:
    """Finalize the store (not after a full disk: no more writes) and close it; a close or an
    interrupted finalize the disk refuses leaves the stored chunks as they are (the run's error
    says what happened)."""
    try:
        if not broken:
            writer.finalize(complete=complete)
    except (OSError, RuntimeError):
        if complete:
            raise
    finally:
        try:
            writer.close()
        except (OSError, RuntimeError):
            if not broken:
                raise


def _fly_until(writer, until, tasks, workers: int, fly, state, on_progress) -> None:
    """Rounds of ``workers`` chunks (in flight order) until every criterion is met or the
    tasks run out; then /convergence records the last check and why the run stopped."""
    history = {"flights": [], "half_width": []}
    stored = writer.attrs.get("convergence_rounds")
    if stored:  # a resumed run keeps the rounds already checked
        history = json.loads(stored)

    def check():
        events, status = writer.flown_events()
        verdict = until.check(events, status)
        missing = np.flatnonzero(status < 0)
        if missing.size and np.any(status[missing[0]:] >= 0):  # holes left by an interruption
            verdict["met"] = False
        state["check"] = verdict
        history["flights"].append(verdict["flights"])
        history["half_width"].append([r["half_width"] for r in verdict["statistics"]])
        writer.set_attrs(convergence_rounds=json.dumps(history))
        return verdict

    tasks = sorted(tasks, key=lambda t: t.start)
    verdict = check() if state["done"] else None
    while tasks and not (verdict and verdict["met"]):
        batch, tasks = tasks[:workers], tasks[workers:]
        fly(batch)
        verdict = check()
        if on_progress:
            on_progress(Progress(state["done"], writer.flights, time.perf_counter() - state["t0"],
                                 state["failed"], verdict))
    flown = verdict["flights"] if verdict else 0
    if verdict and verdict["met"]:
        reason = f"converged: every interval within its tolerance after {flown} flights"
    else:
        reason = f"reached the cap of {writer.flights} flights before every interval was within its tolerance"
    with signals_deferred():
        if flown < writer.flights:
            writer.truncate(flown)
        writer.write_convergence(
            verdict["statistics"] if verdict else [], history,
            {"reason": reason, "converged": bool(verdict and verdict["met"]),
             "flights": flown, "cap": int(writer.attrs.get("until_cap", writer.flights)),
             "level": until.level, "until": json.dumps(until.specs), "units": "1"},
        )


def _fits_in_memory(cfg: Config, flights: int | None) -> bool:
    """Whether a ``simulate`` batch keeps its store in memory: its kept trajectories, at their
    longest (max_time / output_dt samples), and its per-flight events, parameters and status
    take at most ``MEMORY_STORE_MAX_BYTES`` (a larger one goes to a temporary file, which the
    run's disk and memory check guards)."""
    sim = cfg.simulation
    n = max(2, int(flights or sim.flights))
    keep = _keep(cfg, n)  # a Sobol design keeps at most N rows
    samples = budget.samples_bound(sim.max_time, sim.output_dt)
    per_flight = budget.per_flight_bytes(len(cfg.uncertainty.dispersions))
    return keep * samples * len(TRAJECTORY_VARS) * 4 + n * per_flight <= MEMORY_STORE_MAX_BYTES


def simulate(cfg: Config | str | Path, flights: int | None = None, seed: int | None = None,
             workers: int | None = 1):
    """Fly a batch and return its results (``srtfs.store.Results``) without naming a file.

    ``cfg`` is a loaded config or a config file's path; ``flights`` and ``seed`` default to the
    config's. ``workers`` is 1 by default (a notebook's batches are small and the machine stays
    free; ``srtfs.run`` and the command line use every core); None takes every core.

    A batch whose kept trajectories fit in ``MEMORY_STORE_MAX_BYTES`` is held in memory (the
    store's own writer and reader on in-memory datasets: ``srtfs.store.memory``; its ``path``
    is ``<memory>/NAME.h5``, no file). A larger one goes to a store in a temporary folder that
    is removed when the results are closed or collected (or when the run fails). Either way
    nothing is left behind, and the results are the same.
    """
    cfg, flights, seed, _ = check_arguments(cfg, flights, seed, workers, None, resumable=False)
    batch = f"srtfs.simulate (config {cfg.name})"  # (what a warning names: no file the caller sees)
    if _fits_in_memory(cfg, flights):
        if not in_command():
            warn_before_flying(cfg)  # (a larger batch's ``run`` warns of them)
        label = Path("<memory>") / f"{cfg.name or 'srtfs'}.h5"
        threads = default_workers() if workers is None else max(1, int(workers))
        writer = _open_new(cfg, label, flights, seed, False, workers=threads, memory=True)
        _fly_into(writer, cfg, None, threads, None, None, None, memory=True)
        results = writer.results()
        if not results.ok.any():
            _warn_all_failed(batch)
        return results
    folder = Path(tempfile.mkdtemp(prefix="srtfs-"))
    try:
        token = _SIMULATING.set(True)
        try:
            path = run(cfg, folder / f"{cfg.name or 'srtfs'}.h5", flights=flights, seed=seed,
                       workers=workers)
        finally:
            _SIMULATING.reset(token)
        results = open_results(path).owning(folder)
        if not results.ok.any():
            _warn_all_failed(batch)
        return results
    except RunError as exc:  # (its temporary store goes: no "--resume" to point at)
        shutil.rmtree(folder, ignore_errors=True)
        text = str(exc)
        if " are saved in " not in text:
            raise
        raise RunError(text.split(" are saved in ")[0] + " were flown (srtfs.simulate keeps no store to "
                       "resume)") from None
    except InputError as exc:  # (a batch too large: in the caller's words, not the temporary store's)
        shutil.rmtree(folder, ignore_errors=True)
        text = str(exc).replace(f"{folder / (cfg.name or 'srtfs')}.h5: ", "srtfs.simulate: ")
        text = text.replace(str(folder), f"the temporary folder ({folder.parent})")
        raise InputError(text.replace(", or use force=True", " (srtfs.run takes force=True)")) from None
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise


__all__ = ["run", "simulate", "Progress", "auto_chunk_size"]
