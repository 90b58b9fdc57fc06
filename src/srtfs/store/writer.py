"""StoreWriter: create a store, append flown chunks, finalize, resume an interrupted run."""

from __future__ import annotations

import datetime
import glob
import json
import os
import pathlib
import uuid

import h5py
import numpy as np

from srtfs._version import __version__
from srtfs.core.records import (
    EVENT_UNITS,
    RESERVED_BODY_NAMES,
    STATUS_NOT_FLOWN,
    TRAJECTORY_VARS,
    ChunkResult,
)
from srtfs.errors import InputError, StoreError, said
from srtfs.store import accumulators, repair
from srtfs.store.layout import (
    FORMAT,
    FORMAT_VERSION,
    body_names,
    check_format,
    create_events,
    create_history,
    create_history_stat,
    create_param,
    create_time,
    create_trajectories,
    fill_empty_history,
    flight_rows,
    open_file,
    plain,
    store_error,
)
from srtfs.store.lock import OutputLock
from srtfs.store.memory import is_dataset, is_group
from srtfs.store.rows import in_order, sort_rows, write_rows

MAX_SEED = 2**63 - 1  # stored as a signed 64-bit HDF5 attribute


def check_seed(seed) -> int:
    """The seed as an int in 0 .. 2**63 - 1 (InputError otherwise)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"seed: expected a whole number from 0 to {MAX_SEED} (2**63 - 1), got {seed!r}")
    return int(seed)


def _skeleton(
    f: h5py.File, *, config_yaml, seed, flights, rows, param_names, param_units, site,
    output_dt_s, chunk_size, resizable=False,
) -> None:
    """Root attributes and every group of a new store, all flights 'not flown yet'."""
    f.attrs.update({
        "format": FORMAT, "format_version": FORMAT_VERSION,
        "srtfs_version": __version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "store_id": uuid.uuid4().hex,  # (results opened before an overwrite see it replaced)
        "config_yaml": config_yaml, "seed": int(seed), "flights": flights,
        "complete": False, "chunk_size": int(chunk_size), "keep_trajectories": rows,
        "output_dt_s": float(output_dt_s),
        "site_latitude_deg": float(site["latitude_deg"]),
        "site_longitude_deg": float(site["longitude_deg"]),
        "site_elevation_m": float(site["elevation_m"]),
        "param_names": json.dumps(list(param_names)),  # (a reader names one that went missing)
    })
    per_chunk = flight_rows(chunk_size, flights)
    create_events(f, flights, per_chunk, resizable)
    params = f.create_group("params")
    for name in param_names:
        create_param(params, name, flights, param_units.get(name, ""), per_chunk, resizable)
    create_trajectories(f, rows, chunk_size)
    create_history(f)
    accumulators.create(f)
    f.flush()


class StoreWriter:
    """The one writer of a results store. Use ``create`` or ``resume``, then ``write_chunk``."""

    def __init__(self, file: h5py.File, path: pathlib.Path, lock: OutputLock | None = None):
        self._file, self.path, self._lock = file, path, lock
        self.discarded: list[int] = []  # run chunks a resume found half written or damaged

    # -- opening -------------------------------------------------------------------------
    @classmethod
    def create(cls, path, *, overwrite: bool = False, **layout) -> StoreWriter:
        """Write the skeleton of a new store (every flight 'not flown yet').

        ``layout``: config_yaml, seed, flights, keep_trajectories, param_names, site,
        output_dt_s, chunk_size, and optionally param_units, attrs and (see ``_filled``):
        ``resizable``: per-flight datasets that ``truncate`` can shorten (a ``--until`` run).
        ``bodies``: the bodies of a multi-stage flight, top stage first (the top stage is the
        store's own /events and /trajectories; the others get /events/<body>, ...).

        The output is locked first; the skeleton is written under a temporary name and
        renamed over ``path`` only when whole, so a failure leaves any previous file as it was.
        """
        from srtfs.formats.files import kind

        path = pathlib.Path(path)
        layout["seed"] = check_seed(layout["seed"])
        what = kind(path)
        if what == "a folder":
            raise store_error(path, "is a folder, not a results file")
        if what not in (None, "missing"):
            raise store_error(path, f"is {what}, not a results file")
        if not path.parent.is_dir():
            raise store_error(path, f"folder {path.parent} does not exist")
        lock = OutputLock(path).acquire()
        try:
            if path.exists() and not overwrite:
                raise StoreError(f"{path} exists; use {said('--overwrite or --resume', 'overwrite=True or resume=True')}")
            for stale in path.parent.glob(f".{glob.escape(path.name)}.partial-*"):
                stale.unlink(missing_ok=True)  # a killed writer's skeleton: only the lock holder writes one
            tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
            try:
                f = h5py.File(tmp, "w")
            except OSError as exc:
                raise store_error(path, f"cannot create the results store ({exc})") from None
            try:
                writer = cls._filled(f, path, lock, **layout)
                os.replace(tmp, path)
            except BaseException:
                f.close()
                tmp.unlink(missing_ok=True)
                raise
        except BaseException:
            lock.release()
            raise
        return writer

    @classmethod
    def in_memory(cls, label: str, **layout) -> StoreWriter:
        """The same store held in memory (``srtfs.store.memory``; ``srtfs.simulate``), named
        ``label`` in messages; ``layout`` as for ``create``. ``results()`` reads it back."""
        from srtfs.store.memory import MemoryFile

        layout["seed"] = check_seed(layout["seed"])
        return cls._filled(MemoryFile(label), pathlib.Path(label), None, **layout)

    @classmethod
    def _filled(cls, f, path, lock, *, config_yaml: str, seed: int, flights: int,
                keep_trajectories: int, param_names: list[str], site: dict, output_dt_s: float,
                chunk_size: int, param_units: dict[str, str] | None = None,
                resizable: bool = False, attrs: dict | None = None,
                bodies: list[str] | None = None) -> StoreWriter:
        """The writer of an open, empty file ``f`` once its skeleton is written."""
        _skeleton(
            f, config_yaml=config_yaml, seed=seed, flights=int(flights),
            rows=max(0, min(int(keep_trajectories), int(flights))),
            param_names=param_names, param_units=param_units or {}, site=site,
            output_dt_s=output_dt_s, chunk_size=chunk_size, resizable=resizable,
        )
        f.attrs.update(attrs or {})  # e.g. engine and model (SPEC §7)
        f.attrs["bodies"] = json.dumps(list(bodies or ["rocket"]))
        writer = cls(f, path, lock)
        for name in (bodies or [])[1:]:
            writer._body_groups(name, resizable)
        f.flush()
        return writer

    def results(self):
        """The ``Results`` of an in-memory store (``in_memory``), once finalized."""
        from srtfs.store.reader import Results

        return Results.in_memory(self._file, self.path)

    @classmethod
    def resume(cls, path, *, flights: int | None = None, seed: int | None = None,
               repair_now: bool = True) -> StoreWriter:
        """Open an interrupted (or damaged) store to append its missing flights.

        Run chunks left half written by a kill, or failing their checksums, are discarded first
        (``srtfs.store.repair``): the resumed run flies them again. ``flights`` and ``seed``,
        when given, must be the stored ones (checked before anything changes); with
        ``repair_now=False`` the store is only read.
        """
        path = pathlib.Path(path)
        lock = OutputLock(path).acquire()
        try:
            with open_file(path, "r") as probe:  # refusals change nothing, not even a byte
                try:
                    check_format(probe, path, exact=True)
                except StoreError:
                    raise
                except Exception:  # noqa: BLE001 - unreadable root attributes
                    repair.resumable(probe, path)
                    raise
                repair.resumable(probe, path)
                for name, asked in (("flights", flights), ("seed", seed)):
                    if asked is not None and int(asked) != int(probe.attrs[name]):
                        raise InputError(f"{path}: {said('--resume', 'resume=True')} keeps the stored {name} "
                                         f"({int(probe.attrs[name])}); got {asked}")
                try:  # (a group that is a dataset, a link to nowhere: damage no repair mends)
                    mended = repair.needed(probe) or np.any(probe["events/status"][()] == STATUS_NOT_FLOWN)
                except Exception as exc:  # noqa: BLE001
                    raise repair.unresumable(path, exc) from None
                if bool(probe.attrs.get("complete", False)) and not mended:
                    raise store_error(path, "the run is already complete; nothing to resume")
            f = open_file(path, "r+" if repair_now else "r")
            try:
                discarded = repair.repair(f, path) if repair_now else []
            except StoreError:
                f.close()
                raise
            except Exception as exc:  # noqa: BLE001 - damage beyond what a resume mends
                f.close()
                raise StoreError(f"damaged store: {path}: cannot be repaired ({type(exc).__name__}: "
                                 f"{exc}); fly it again with `srtfs run CONFIG -o OUT --overwrite`"
                                 ) from None
            except BaseException:
                f.close()
                raise
        except BaseException:
            lock.release()
            raise
        writer = cls(f, path, lock)
        writer.discarded = discarded
        return writer

    # -- state ---------------------------------------------------------------------------
    def _attr(self, name: str):
        return self._file.attrs[name]

    config_yaml = property(lambda self: str(self._attr("config_yaml")))
    seed = property(lambda self: int(self._attr("seed")))
    flights = property(lambda self: int(self._attr("flights")))
    chunk_size = property(lambda self: int(self._attr("chunk_size")))
    keep_trajectories = property(lambda self: int(self._attr("keep_trajectories")))
    output_dt_s = property(lambda self: float(self._attr("output_dt_s")))

    @property
    def samples(self) -> int:
        """The length T of the common output grid so far."""
        return int(self._file["trajectories/time_s"].shape[0])

    def missing_flights(self) -> np.ndarray:
        """Indices (int64) of the flights not flown yet (status -1)."""
        status = self._file["events/status"][()]
        return np.flatnonzero(status == STATUS_NOT_FLOWN).astype(np.int64)

    @property
    def done_flights(self) -> int:
        return self.flights - int(self.missing_flights().size)

    # -- writing -------------------------------------------------------------------------
    def _grow(self, samples: int) -> None:
        """Extend time_s and every trajectory dataset to ``samples`` (never shrinks)."""
        if samples <= self.samples:
            return
        group = self._file["trajectories"]
        del group["time_s"]  # written whole again: a damaged old grid is never read
        create_time(group).resize((samples,))
        group["time_s"][:] = np.arange(samples) * self.output_dt_s
        for var in TRAJECTORY_VARS:
            group[var].resize((group[var].shape[0], samples))

    def _body_groups(self, name: str, resizable: bool = False) -> None:
        """/events/<name>/... and /trajectories/<name>/... of a separated body (once)."""
        f = self._file
        if name in f["events"]:
            return
        if name in RESERVED_BODY_NAMES:
            raise ValueError(f"body name {name!r} clashes with a dataset name of the store")
        create_events(f, self.flights, flight_rows(self.chunk_size, self.flights), resizable,
                      group_name=f"events/{name}")
        create_trajectories(f, self.keep_trajectories, self.chunk_size, group_name=f"trajectories/{name}")
        names = body_names(f.attrs)
        if name not in names:
            f.attrs["bodies"] = json.dumps([*names, name])

    def _grow_body(self, name: str, samples: int) -> None:
        group = self._file["trajectories"][name]
        if samples <= group["time_s"].shape[0]:
            return
        group["time_s"].resize((samples,))
        group["time_s"][:] = np.arange(samples) * self.output_dt_s
        for var in TRAJECTORY_VARS:
            group[var].resize((group[var].shape[0], samples))

    def _write_body(self, body, rows, row_order, index, order) -> None:
        """One separated body's part of a chunk (same flights and kept rows as the chunk)."""
        f = self._file
        self._body_groups(body.name)
        samples = max((np.shape(v)[1] for v in body.trajectories.values()), default=0)
        self._grow_body(body.name, samples)
        group = f["trajectories"][body.name]
        for var, values in body.trajectories.items():
            write_rows(group[var], rows, in_order(values, row_order, np.float32))
        events = f["events"][body.name]
        for name, values in body.events.items():
            write_rows(events[name], index, in_order(values, order, np.float64))
        write_rows(events["status"], index, in_order(body.status, order, np.int8))

    def _check(self, chunk: ChunkResult) -> None:
        if not np.isclose(chunk.output_dt_s, self.output_dt_s, rtol=1e-12, atol=0.0):
            raise ValueError(
                f"chunk {chunk.chunk}: output_dt_s {chunk.output_dt_s} differs from the "
                f"store's {self.output_dt_s}"
            )
        flights = np.asarray(chunk.flights)
        if flights.size and (flights.min() < 0 or flights.max() >= self.flights):
            raise ValueError(f"chunk {chunk.chunk}: flight index outside 0..{self.flights - 1}")
        if np.unique(flights).size != flights.size:
            raise ValueError(f"chunk {chunk.chunk}: repeated flight indices")
        rows = np.asarray(chunk.kept_rows)
        if rows.size and (rows.min() < 0 or rows.max() >= self.keep_trajectories):
            raise ValueError(
                f"chunk {chunk.chunk}: kept row outside 0..{self.keep_trajectories - 1}"
            )
        unknown = (set(chunk.events) - set(EVENT_UNITS)) | (
            set(chunk.trajectories) - set(TRAJECTORY_VARS)
        )
        if unknown:
            raise ValueError(f"chunk {chunk.chunk}: unknown datasets {sorted(unknown)}")
        for name, body in chunk.bodies.items():
            if name in RESERVED_BODY_NAMES or name != body.name:
                raise ValueError(f"chunk {chunk.chunk}: bad body name {name!r}")
            if np.shape(body.status) != flights.shape:
                raise ValueError(f"chunk {chunk.chunk}: body {name!r} has "
                                 f"{np.size(body.status)} flights, the chunk {flights.size}")
            for var, values in body.trajectories.items():
                if var not in TRAJECTORY_VARS or np.shape(values)[0] != rows.size:
                    raise ValueError(f"chunk {chunk.chunk}: body {name!r}: bad trajectory {var}")
            if set(body.events) - set(EVENT_UNITS):
                raise ValueError(f"chunk {chunk.chunk}: body {name!r}: unknown events "
                                 f"{sorted(set(body.events) - set(EVENT_UNITS))}")

    def write_chunk(self, chunk: ChunkResult) -> None:
        """Append one flown chunk, then flush: an interruption keeps it."""
        self._check(chunk)
        f = self._file
        # A chunk already folded into the history sums is written again only after a resume
        # discarded its damaged flights: its sums are in the fold already.
        restage = int(chunk.chunk) >= accumulators.folded_chunks(f)
        if not restage and np.any(f["events/status"][np.sort(chunk.flights)] != STATUS_NOT_FLOWN):
            raise ValueError(f"chunk {chunk.chunk} is already merged into the stored history")
        self._grow(max(chunk.samples, chunk.history.samples))
        rows, order = sort_rows(chunk.kept_rows)
        group = f["trajectories"]  # each group opened once: h5py's lookups cost ~0.1 ms
        for var, values in chunk.trajectories.items():
            write_rows(group[var], rows, in_order(values, order, np.float32))
        index, order = sort_rows(chunk.flights)
        group = f["params"]
        for name, values in chunk.params.items():
            if name not in group:
                create_param(group, name, self.flights, rows=flight_rows(self.chunk_size, self.flights))
            ds = group[name]
            write_rows(ds, index, in_order(values, order, np.float64).astype(ds.dtype))
        group = f["events"]
        for name, values in chunk.events.items():
            write_rows(group[name], index, in_order(values, order, np.float64))
        for body in chunk.bodies.values():
            self._write_body(body, rows, np.argsort(np.asarray(chunk.kept_rows), kind="stable"),
                             index, order)
        if restage:
            accumulators.stage(f, int(chunk.chunk), accumulators.as_float(chunk.history))
        # Status last: a flight counts as flown once everything else of its chunk is stored (on
        # disk: flushed first); only then are its history sums folded (a resume can discard an
        # unfolded chunk).
        f.flush()
        write_rows(f["events/status"], index, in_order(chunk.status, order, np.int8))
        f.flush()
        accumulators.fold(f)
        f.flush()

    def finalize(self, complete: bool) -> None:
        """Recompute /history from every stored chunk; mark the run complete or interrupted."""
        f = self._file
        if complete and self.missing_flights().size:
            raise ValueError(f"{self.missing_flights().size} flights are not flown yet")
        samples = max(self.samples, accumulators.longest(f))
        self._grow(samples)
        group = f["trajectories"]
        del group["time_s"]  # written whole again: a damaged grid is never read
        create_time(group).resize((samples,))
        group["time_s"][:] = np.arange(samples) * self.output_dt_s
        stats = accumulators.merged(f, samples).statistics()
        for v, var in enumerate(TRAJECTORY_VARS):
            group = f["history"][var]
            for stat, values in stats.items():
                data = values if stat == "count" else values[v]
                if fill_empty_history(group, stat, data):
                    continue
                units = group[stat].attrs.get("units", "") if stat in group else ""
                if stat in group:
                    del group[stat]  # written whole again: a damaged old one is never read
                create_history_stat(group, stat, units, samples)[:] = data
        f.attrs["complete"] = bool(complete)
        f.flush()

    # -- design, convergence, truncation (docs/store.md) -----------------------------------
    @property
    def attrs(self) -> dict:
        return {key: plain(value) for key, value in self._file.attrs.items()}

    def set_attrs(self, **attrs) -> None:
        self._file.attrs.update(attrs)
        self._file.flush()

    def write_dataset(self, name: str, data, units: str) -> None:
        """A dataset (replaced if it exists) with its ``units`` attribute, e.g. design/unit_rows."""
        if name in self._file:
            del self._file[name]
        ds = self._file.create_dataset(name, data=data)
        ds.attrs["units"] = units
        self._file.flush()

    def read(self, name: str) -> np.ndarray:
        return self._file[name][()]

    def flown_events(self) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """(events, status) of every stored flight (status -1 where not flown yet)."""
        group = self._file["events"]
        events = {name: ds[()] for name, ds in group.items()
                  if name != "status" and is_dataset(ds)}
        return events, group["status"][()]

    def write_convergence(self, rows: list[dict], history: dict, attrs: dict) -> None:
        """/convergence: one row per statistic (value, interval, tolerance, met), the widths
        after every round, and why the run stopped (attrs)."""
        f = self._file
        if "convergence" in f:
            del f["convergence"]
        group = f.create_group("convergence")
        group.attrs.update(attrs)
        units = [r["units"] for r in rows]
        group.create_dataset("statistic", data=np.array([r["statistic"] for r in rows], dtype="S"))
        group["statistic"].attrs["units"] = ""
        for key in ("value", "lower", "upper", "half_width", "tolerance"):
            group.create_dataset(key, data=np.array([r[key] for r in rows], float))
            group[key].attrs["units"] = units
        group.create_dataset("met", data=np.array([r["met"] for r in rows], bool))
        group["met"].attrs["units"] = ""
        hist = group.create_group("rounds")
        hist.create_dataset("flights", data=np.asarray(history["flights"], np.int64))
        hist["flights"].attrs["units"] = "1"
        widths = np.asarray(history["half_width"], float).reshape(-1, len(rows))
        hist.create_dataset("half_width", data=widths)
        hist["half_width"].attrs["units"] = units
        f.flush()

    def truncate(self, flights: int) -> None:
        """Keep the first ``flights`` flights (a converged ``--until`` run stops early)."""
        f = self._file
        flights = int(flights)
        rows = min(self.keep_trajectories, flights)
        for group in ("events", "params"):
            for ds in f[group].values():
                if is_group(ds):  # a separated body's events
                    for sub in ds.values():
                        sub.resize((flights,))
                else:
                    ds.resize((flights,))
        top = f["trajectories"]
        for group in [top, *(g for g in top.values() if is_group(g))]:
            for var in TRAJECTORY_VARS:
                ds = group[var]
                ds.resize((rows, ds.shape[1]))
        f.attrs.update({"flights": flights, "keep_trajectories": rows})
        f.flush()

    # -- closing -------------------------------------------------------------------------
    def close(self) -> None:
        try:
            if self._file.id.valid:
                self._file.flush()
                self._file.close()
        finally:
            if self._lock is not None:
                self._lock.release()

    def __enter__(self) -> StoreWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
