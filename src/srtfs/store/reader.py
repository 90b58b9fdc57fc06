"""The read side: ``open_results(path) -> Results``, used by every analysis command.

Everything but the per-flight trajectories is read eagerly and the file is closed again;
trajectories are read on demand (each access opens the file briefly), so a ``Results`` holds
no open HDF5 handle and can be pickled to a worker.
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import shutil
import weakref
from collections.abc import Iterator, Mapping

import numpy as np

from srtfs.core.records import (
    EVENT_NAMES,
    MULTI_STAGE_EVENTS,
    STATUS_NOT_FLOWN,
    STATUS_OK,
    TRAJECTORY_VARS,
)
from srtfs.errors import StoreError
from srtfs.store.bodies import BodyView, read_bodies
from srtfs.store.layout import (
    HISTORY_STATS,
    body_names,
    check_format,
    damaged,
    open_file,
    plain,
)
from srtfs.store.memory import MemoryDataset, is_group

READ_ERRORS = (OSError, ValueError, RuntimeError, TypeError, MemoryError, OverflowError)
VERIFY_MAX_BYTES = 1 << 30  # trajectories up to this stored size are checked when opened


def _damage(f, path, include_trajectories: bool = True):
    """The StoreError naming the damaged datasets and flights of an open store."""
    from srtfs.store import repair

    try:
        ranges = repair.damaged_ranges(f, include_trajectories)
        other = repair.damaged_other(f)
    except Exception:  # noqa: BLE001 - too damaged to say more
        ranges, other = [], []
    if ranges:
        return damaged(path, repair.describe(ranges))
    if other:
        return damaged(path, f"checksum failure in {', '.join(other[:3])}")
    return damaged(path, "its structure cannot be read", repairable=False)


def _missing(path, what: str) -> StoreError:
    return StoreError(f"damaged store: {path}: {what} is missing; fly it again with "
                      "`srtfs run CONFIG -o OUT --overwrite`")


def _check_shapes(f, path) -> None:
    """Every dataset has the shape the root attributes give (a damaged shape is named)."""
    flights = int(f.attrs["flights"])
    samples = f["trajectories/time_s"].shape
    expected = {f"events/{n}": (flights,) for n, d in f["events"].items() if not is_group(d)}
    for body, group in f["events"].items():  # a separated body's events (multi-stage)
        if is_group(group):
            expected.update({f"events/{body}/{n}": (flights,) for n in group})
    expected.update({f"params/{n}": (flights,) for n in f["params"]})
    if bool(f.attrs.get("complete", False)) or _history_written(f):
        expected.update({f"history/{v}/{s}": samples for v in f["history"] for s in f["history"][v]})
    for name, shape in expected.items():
        if f[name].shape != shape:
            raise damaged(path, f"{name} has shape {f[name].shape}, expected {shape}", repairable=False)
    keep = int(f.attrs.get("keep_trajectories", min(flights, 1 << 62)))
    for var in TRAJECTORY_VARS:
        ds = f[f"trajectories/{var}"]
        if ds.ndim != 2 or ds.shape[0] != min(keep, flights) or ds.shape[1] != samples[0]:
            raise damaged(path, f"trajectories/{var} has shape {ds.shape}, expected "
                          f"({min(keep, flights)}, {samples[0]})", repairable=False)


def store_identity(f) -> str | None:
    """Which store a file holds: its ``store_id`` (its ``created`` time before there was one)."""
    value = f.attrs.get("store_id", f.attrs.get("created"))
    return None if value is None else str(plain(value))


class TrajectoryArray:
    """A (K, T) float32 trajectory dataset, read on access: slice it, or ``np.asarray`` it."""

    def __init__(self, path: pathlib.Path, var: str, shape: tuple[int, int], units: str,
                 owner=None, group: str = "trajectories", source=None, store=None):
        self.path, self.var, self.shape, self.units = path, var, shape, units
        self.store = store  # the store's identity when its results were opened (store_identity)
        self.group = group  # "trajectories/<body>" for a separated body
        self.dtype = np.dtype(np.float32)
        self._owner = owner  # keeps a temporary store's folder alive while this array is
        self._source = source  # the dataset itself, for a store held in memory

    ndim = property(lambda self: len(self.shape))
    size = property(lambda self: int(np.prod(self.shape)))

    def __len__(self) -> int:
        return self.shape[0]

    def __getitem__(self, key) -> np.ndarray:
        """numpy's indexing, whether the store is in memory or in a file (h5py's own allows
        no reversed or unsorted rows, no repeated ones, no second index array): from a file,
        the rows the key selects are read (sorted, once each) and the key applied to them."""
        if self._source is not None:
            return self._source[key]
        f = open_file(self.path, "r")
        with f:
            if self.store is not None and store_identity(f) != self.store:
                raise StoreError(f"{self.path}: replaced by another run since these results were "
                                 "opened; open it again (srtfs.open_results)")
            ds = f[self.group][self.var]
            try:
                first, rest = _rows_key(key)
                if first is None:  # (an Ellipsis or a new axis first: the whole dataset)
                    return ds[()][key]
                wanted = np.arange(self.shape[0])[first]  # numpy's rules and errors for the rows
                rows = np.unique(wanted)
                block = ds[rows] if rows.size else np.empty((0, *self.shape[1:]), self.dtype)
                at = np.searchsorted(rows, wanted)
                if isinstance(first, slice):  # (a slice stays basic indexing beside the rest)
                    return block[at][(slice(None), *rest)]
                return block[(at, *rest)]
            except (OSError, RuntimeError) as exc:
                raise _damage(f, self.path) from exc

    def read(self) -> np.ndarray:
        return self[()]

    def __array__(self, dtype=None, copy=None):
        data = self.read()
        return data if dtype is None else data.astype(dtype)

    def __repr__(self) -> str:
        return f"<TrajectoryArray {self.var} {self.shape} float32 [{self.units}] in {self.path}>"


def _rows_key(key) -> tuple:
    """(the index of the first axis, the rest), or (None, ...) when the key's first entry is not
    a row index (Ellipsis, None)."""
    parts = key if isinstance(key, tuple) else (key,)
    if not parts:
        return slice(None), ()
    first = parts[0]
    if first is Ellipsis or first is None:
        return None, ()
    if isinstance(first, (list, tuple)):
        first = np.asarray(first)
        if first.size == 0:  # numpy takes [] as no rows
            first = first.astype(np.intp)
    return first, parts[1:]


class _Folder:
    """A temporary store's folder: removed once nothing refers to this token (weakref)."""

    def __init__(self, path):
        self.path = path


class _Trajectories(Mapping):
    def __init__(self, arrays: dict[str, TrajectoryArray]):
        self._arrays = arrays

    def __getitem__(self, var: str) -> TrajectoryArray:
        return self._arrays[var]

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    def __repr__(self) -> str:
        first = next(iter(self._arrays.values()), None)
        shape = f" {first.shape}" if first is not None else ""
        return f"<trajectories{shape}: {', '.join(self._arrays)}>"


class Results:
    """A results store, read: events, params, status, history, attributes; lazy trajectories."""

    def __init__(self, path, _memory=None):
        self.path = pathlib.Path(path)
        self._memory = _memory  # an in-memory store (``in_memory``) instead of the file
        f = open_file(self.path, "r") if _memory is None else _memory
        with f:
            try:
                check_format(f, self.path)
            except StoreError:
                raise
            except Exception:  # noqa: BLE001
                raise damaged(self.path, "its root attributes cannot be read", repairable=False) from None
            try:
                self._read(f)
            except KeyError as exc:
                text = str(exc).strip("'\"")
                named = re.search(r"object '([^']+)' doesn't exist", text)  # (h5py's words for a missing group)
                raise _missing(self.path, named.group(1) if named else text) from None
            except StoreError:
                raise
            except Exception:  # noqa: BLE001 - any other failure to read is a damaged structure
                raise _damage(f, self.path, include_trajectories=False) from None
        self._cleanup = None
        self._config = None
        self._config_loaded = False
        self.config_error: str | None = None  # why ``config`` is None, once it was asked for

    def _read(self, f) -> None:
        """Everything but trajectory data, into memory."""
        self.attrs = {key: plain(value) for key, value in f.attrs.items()}
        required = [f"events/{n}" for n in (*EVENT_NAMES, "status") if n not in MULTI_STAGE_EVENTS]
        required += ["trajectories/time_s"]
        required += [f"history/{v}/{s}" for v in TRAJECTORY_VARS for s in HISTORY_STATS]
        required += [f"trajectories/{v}" for v in TRAJECTORY_VARS]
        for name in required:
            if name not in f:
                raise KeyError(name)
        for key in ("format", "seed", "flights", "output_dt_s", "site_latitude_deg",
                    "site_longitude_deg", "site_elevation_m"):
            if key not in f.attrs:
                raise KeyError(f"attribute {key}")
        _check_shapes(f, self.path)
        if self._memory is None:  # (an in-memory store has no chunk index to lose)
            from srtfs.store import repair

            if lost := repair.lost_ranges(f):  # written chunks an index lost: NaN, no error
                raise damaged(self.path, repair.describe_lost(lost))
        events = f["events"]
        self.status = events["status"][()].astype(np.int8)
        datasets = {n: d for n, d in events.items() if n != "status" and not is_group(d)}
        for ds in [*datasets.values(), *f["params"].values()]:
            if not is_group(ds) and ds.dtype.kind not in "fiub":  # (text where numbers belong)
                raise damaged(self.path, f"{ds.name.lstrip('/')} holds {ds.dtype}, not numbers", repairable=False)
        self.events = {name: ds[()] for name, ds in datasets.items()}
        self.units = {f"events/{n}": str(d.attrs.get("units", "")) for n, d in datasets.items()}
        self.units["events/status"] = str(events["status"].attrs.get("units", ""))
        self._bodies = read_bodies(f, self.path,
                                   body_names(self.attrs, [n for n, d in events.items()
                                                           if is_group(d)]))
        for name in json.loads(str(self.attrs.get("param_names", "[]"))):
            if name not in f["params"]:
                raise KeyError(f"params/{name}")
        self.params = {name: ds[()] for name, ds in f["params"].items()}
        self.units.update({f"params/{n}": str(d.attrs.get("units", ""))
                           for n, d in f["params"].items()})
        group = f["trajectories"]
        self.time_s = group["time_s"][()]
        self.trajectories = _Trajectories({
            var: TrajectoryArray(self.path, var, group[var].shape,
                                 str(group[var].attrs.get("units", "")), source=in_memory(group[var]),
                                 store=store_identity(f))
            for var in TRAJECTORY_VARS if var in group and not is_group(group[var])
        })
        if _history_written(f):
            self.history = {
                var: {stat: sub[stat][()] for stat in HISTORY_STATS if stat in sub}
                for var, sub in f["history"].items()
            }
        else:  # a run killed before it could finish: the streamed sums of its stored chunks
            self.history = _history_from_sums(f, self.time_s.size)
        self.convergence = _convergence(f["convergence"]) if "convergence" in f else None

    # -- bodies of a multi-stage flight (docs/stages.md) ------------------------------------
    @property
    def bodies(self) -> list[str]:
        """Names of the bodies, top stage first (``["rocket"]`` for a one-stage store)."""
        return list(self._bodies)

    @property
    def top_body(self) -> str:
        return next(iter(self._bodies))

    def body(self, name: str | None = None):
        """The top stage (this ``Results``) or a separated body's view: the same API
        (``events``, ``status``, ``trajectories``, ``history``, ``site``, ``params``, ...).
        KeyError listing the bodies for an unknown name."""
        if name is None or name == self.top_body:
            return self
        if name not in self._bodies:
            raise KeyError(f"no body named {name!r} (bodies: {', '.join(self._bodies)})")
        return BodyView(self, name, self._bodies[name])

    @classmethod
    def in_memory(cls, f, label) -> Results:
        """The results of a store held in memory (``srtfs.store.memory``): read by the same code
        as a file's; trajectories are read from memory, nothing is ever written."""
        return cls(label, _memory=f)

    @property
    def design(self) -> str:
        """How the flights' values were drawn: ``random`` or ``sobol`` (montecarlo/design.py)."""
        return str(self.attrs.get("design", "random"))

    # -- attributes ----------------------------------------------------------------------
    config_yaml = property(lambda self: str(self.attrs.get("config_yaml", "")))
    seed = property(lambda self: int(self.attrs["seed"]))
    flights = property(lambda self: int(self.attrs["flights"]))
    complete = property(lambda self: bool(self.attrs.get("complete", False)))
    output_dt_s = property(lambda self: float(self.attrs["output_dt_s"]))
    flown = property(lambda self: self.status != STATUS_NOT_FLOWN)
    ok = property(lambda self: self.status == STATUS_OK)

    @property
    def site(self) -> dict[str, float]:
        return {key: float(self.attrs[f"site_{key}"])
                for key in ("latitude_deg", "longitude_deg", "elevation_m")}

    def trajectory(self, var: str) -> np.ndarray:
        """The (K, T) float32 histories of the first K flights for ``var``, NaN after landing."""
        return self.trajectories[var].read()

    @property
    def config(self):
        """The stored config re-loaded (its files resolved beside the store), or None."""
        if not self._config_loaded:
            self._config_loaded = True
            self._config = self._load_config()
        return self._config

    def _load_config(self):
        from srtfs.errors import SrtfsError

        try:
            from srtfs.config import load_config_text

            return load_config_text(
                self.config_yaml, base_dir=self.path.parent, source_name=str(self.path)
            )
        except (SrtfsError, ImportError, OSError, ValueError) as exc:
            self.config_error = str(exc)  # e.g. a motor file named in the config has moved
            return None

    def verify(self, max_bytes: int = VERIFY_MAX_BYTES) -> None:
        """Read every trajectory chunk (their checksums); StoreError naming damaged flights.

        Skipped for trajectories stored in more than ``max_bytes`` (reading them all would
        cost more than the command itself); a damaged chunk is still reported when read.
        Results held in memory (``srtfs.simulate``) have no checksums to read.
        """
        if self._memory is not None:
            return
        f = open_file(self.path, "r")
        with f:
            try:
                group = f["trajectories"]
                size = sum(group[v].id.get_storage_size() for v in self.trajectories)
                if size > max_bytes:
                    return
                for var in self.trajectories:
                    ds = group[var]
                    step = ds.chunks[0] if ds.chunks else max(1, ds.shape[0])
                    for start in range(0, ds.shape[0], step):
                        ds[start:start + step]
            except Exception:  # noqa: BLE001 - any failure to read is damage
                raise _damage(f, self.path) from None

    def owning(self, folder) -> Results:
        """Remove ``folder`` (a temporary store's) when these results are closed or collected
        (and no trajectory array of theirs is still held)."""
        token = _Folder(folder)
        self._cleanup = weakref.finalize(token, shutil.rmtree, str(folder), True)
        self._token = token
        for array in self.trajectories.values():
            array._owner = token
        return self

    # -- context manager (no file stays open; kept for symmetry with StoreWriter) -----------
    def close(self) -> None:
        """Release the results: a temporary store (``srtfs.simulate``) is removed now."""
        if self._cleanup is not None:
            self._cleanup()

    def __enter__(self) -> Results:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "complete" if self.complete else f"{int(self.flown.sum())} flown"
        return f"<Results {self.path}: {self.flights} flights, {state}>"


def _history_written(f) -> bool:
    """Whether /history matches the output grid (a run that ended, even interrupted, writes it)."""
    samples = f["trajectories/time_s"].shape[0]
    return all(f["history"][v]["count"].shape[0] == samples for v in f["history"])


def _history_from_sums(f, samples: int) -> dict:
    from srtfs.store import accumulators

    stats = accumulators.merged(f, samples).statistics()
    return {var: {stat: (stats[stat] if stat == "count" else stats[stat][v]) for stat in HISTORY_STATS}
            for v, var in enumerate(TRAJECTORY_VARS)}


def _convergence(group) -> dict:
    """/convergence of a ``--until`` run as plain data (docs/store.md)."""
    names = [plain(v) for v in group["statistic"][()]]
    rows = []
    for i, name in enumerate(names):
        row = {"statistic": name, "units": plain(group["value"].attrs["units"][i])}
        for key in ("value", "lower", "upper", "half_width", "tolerance"):
            row[key] = float(group[key][i])
        row["met"] = bool(group["met"][i])
        rows.append(row)
    rounds = group["rounds"]
    return {**{k: plain(v) for k, v in group.attrs.items()}, "statistics": rows,
            "rounds": {"flights": rounds["flights"][()].tolist(),
                       "half_width": rounds["half_width"][()].tolist()}}


def in_memory(dataset):
    """``dataset`` when it belongs to a store held in memory (read from it directly), else None."""
    return dataset if isinstance(dataset, MemoryDataset) else None


def any_succeeded(path) -> bool:
    """Whether a flight of the store at ``path`` succeeded, reading /events/status only (a
    cheap check after a run); False too when it cannot be read (``open_results`` says why)."""
    try:
        with open_file(path, "r") as f:
            return bool(np.any(f["events/status"][()] == STATUS_OK))
    except Exception:  # noqa: BLE001 - anything unreadable is left to open_results
        return False


def open_results(path) -> Results:
    """Read a results store; StoreError (one line, naming the file) when it cannot be read."""
    if not isinstance(path, (str, os.PathLike)):
        raise StoreError(f"open_results takes a results file's path (str or pathlib.Path), not "
                         f"{type(path).__name__}")
    return Results(path)

