"""The store's layout (SPEC §3): names, dtypes, storage options, opening and format checks."""

from __future__ import annotations

import json
import pathlib
import re

import h5py
import numpy as np

from srtfs.core.records import (
    EVENT_UNITS,
    STATUS_CODES,
    STATUS_NOT_FLOWN,
    TRAJECTORY_UNITS,
)
from srtfs.errors import StoreError
from srtfs.store import heaps
from srtfs.store.memory import is_dataset

FORMAT = "srtfs"
SWEEP_FORMAT = "srtfs-sweep"  # the summary file of `srtfs sweep` (analysis.sweep writes it)
FORMAT_VERSION = 2  # 2: every dataset chunked with Fletcher-32 checksums; 1 still read
HISTORY_STATS = ("mean", "std", "min", "max", "count")
COUNT_UNITS = "1"  # a number of flights
STATUS_UNITS = ""  # a code, see the status_codes attribute
TRAJECTORY_CHUNK = (64, 512)  # flights x samples per HDF5 chunk (rows capped at K)
# gzip level 4 with byte shuffle: every HDF5 build reads it (lzf needs h5py's own filter).
# Measured on 1000 x 3000 x 12 float32 histories: gzip+shuffle 2.7 s / 64 MB, lzf+shuffle
# 1.45 s / 70 MB, gzip without shuffle 5.3 s / 95 MB (docs/store.md).
COMPRESSION = {"compression": "gzip", "compression_opts": 4, "shuffle": True}
HISTORY_CHUNK = 1024
FLAG_SUFFIX = ".failed"  # /params of failure draws, bool
CHECKSUM = {"fletcher32": True}  # HDF5 verifies every chunk it reads: damage is an OSError
MAX_FLIGHT_CHUNK = 1 << 24  # events rows per HDF5 chunk at most (an HDF5 chunk is < 4 GB)


def flight_rows(chunk_size: int, flights: int) -> int:
    """Events/params/status rows per HDF5 chunk: one run chunk, so chunks never share one."""
    return max(1, min(int(chunk_size), int(flights), MAX_FLIGHT_CHUNK))


def trajectory_rows(chunk_size: int, rows: int) -> int:
    """Trajectory rows per HDF5 chunk: the largest divisor of the run's chunk size <= 64, so
    a run chunk's kept flights fill whole HDF5 chunks and a resume can replace them alone."""
    cap = max(1, min(rows, TRAJECTORY_CHUNK[0]))
    return next(d for d in range(cap, 0, -1) if int(chunk_size) % d == 0)


def store_error(path, message: str) -> StoreError:
    return StoreError(f"{path}: {message}")


def repair_hint(path) -> str:
    return f"`srtfs run -o {path} --resume` repairs it"


def damaged(path, what: str, repairable: bool = True) -> StoreError:
    """The one message of a store whose data fails its checksums or structure: a resume
    repairs damaged flights' chunks (it flies them again); a store whose structure, shapes or
    root attributes are damaged is flown again."""
    hint = repair_hint(path) if repairable else "fly it again with `srtfs run CONFIG -o OUT --overwrite`"
    return StoreError(f"damaged store: {path}: {what}; {hint}")


def damaged_sweep(path, what: str) -> StoreError:
    """The message of a damaged summary file of `srtfs sweep`: a resume of the sweep writes it
    again from its point stores (it keeps the points done)."""
    return StoreError(f"damaged sweep file: {path}: {what}; the same `srtfs sweep` with --resume "
                      "writes it again from its point stores")


def open_file(path, mode: str) -> h5py.File:
    """Open an existing store ('r' or 'r+'); StoreError when missing, not HDF5 or damaged."""
    from srtfs.formats.files import kind

    p = pathlib.Path(path)
    what = kind(p)
    if what == "missing":
        raise store_error(path, "no such results file")
    if what is not None:
        raise store_error(path, f"is {what}, expected a results file (.h5)")
    try:
        is_hdf5 = h5py.is_hdf5(p)
    except OSError:
        is_hdf5 = False
    if not is_hdf5:
        raise store_error(path, "not an HDF5 file (expected an srtfs results store)")
    try:
        f = h5py.File(p, mode)
    except OSError as exc:
        from srtfs.store.lock import being_written

        if being_written(p):  # not damaged: its run holds it (HDF5 locks the file while writing)
            raise StoreError(f"{path}: an srtfs run is writing this store now; read it once that run "
                             "has ended (nothing was changed)") from None
        reason = str(exc).split("(")[0].strip() or type(exc).__name__
        cut = re.search(r"truncated file: eof = (\d+).*stored_eof = (\d+)", str(exc))
        if cut:  # (a copy cut short, a disk that filled while the file was written)
            reason = f"truncated: {int(cut[1]):,} of its {int(cut[2]):,} bytes are there"
        raise StoreError(f"damaged store: {path}: cannot be opened ({reason}); fly it again with "
                         "`srtfs run ... --overwrite`") from None
    try:  # before any string attribute is read: a damaged heap would hang libhdf5
        heaps.check(f, path)
    except BaseException:
        f.close()
        raise
    return f


GROUPS = ("params", "events", "trajectories", "history")  # SPEC §3's groups
DESIGNS = ("random", "sobol")  # the store's design attribute (config: uncertainty.design)
NUMBER_ATTRS = ("format_version", "seed", "flights", "chunk_size", "keep_trajectories", "output_dt_s",
                "site_latitude_deg", "site_longitude_deg", "site_elevation_m")


def _check_attrs(f: h5py.File, path) -> None:
    """A damaged store (no repair) where a root attribute a reader uses is of the wrong kind."""
    for key in NUMBER_ATTRS:
        if key in f.attrs:
            value = f.attrs[key]
            if np.ndim(value) != 0 or not np.issubdtype(np.asarray(value).dtype, np.number):
                raise damaged(path, f"its attribute {key} is {plain(value)!r}, not a number", repairable=False)
    version = f.attrs.get("format_version", None)
    if version is not None and not (np.isfinite(version) and version == int(version) and version >= 1):
        raise damaged(path, f"its attribute format_version is {plain(version)!r}, not a whole number "
                      "from 1", repairable=False)
    if "complete" in f.attrs and not isinstance(f.attrs["complete"], (bool, np.bool_)):
        raise damaged(path, f"its attribute complete is {plain(f.attrs['complete'])!r}, not true or "
                      "false", repairable=False)
    if "design" in f.attrs and plain(f.attrs["design"]) not in DESIGNS:
        raise damaged(path, f"its attribute design is {plain(f.attrs['design'])!r}, not one of "
                      f"{', '.join(DESIGNS)}", repairable=False)
    for group in GROUPS:
        if group in f and is_dataset(f[group]):
            raise damaged(path, f"{group} is a dataset, not a group", repairable=False)
    if "bodies" in f.attrs:
        try:
            names = json.loads(plain(f.attrs["bodies"]))
        except (TypeError, ValueError):
            names = None
        if not (isinstance(names, list) and names and all(isinstance(n, str) and n for n in names)):
            raise damaged(path, f"its attribute bodies is {plain(f.attrs['bodies'])!r}, not a list of "
                          "body names", repairable=False)


def check_format(f: h5py.File, path, *, exact: bool = False) -> None:
    """StoreError unless ``f`` is an srtfs store this version reads (writes, if ``exact``) and its
    root attributes are of their kinds."""
    if f.attrs.get("format") != FORMAT:
        if f.attrs.get("format") == SWEEP_FORMAT:
            points = f"{pathlib.Path(path).stem}_points"  # (analysis.sweep.points_dir)
            raise store_error(path, f"a sweep's summary, not a results store: each point's store is in "
                              f"{points}/ (srtfs stats {points}/p0000.h5)")
        raise store_error(path, "not an srtfs results store (no format='srtfs' attribute)")
    _check_attrs(f, path)
    version = int(f.attrs.get("format_version", -1))
    if version > FORMAT_VERSION:
        raise store_error(
            path, f"format version {version} is newer than this srtfs reads ({FORMAT_VERSION})"
        )
    if exact and version != FORMAT_VERSION:
        raise store_error(
            path, f"format version {version} cannot be appended to (this srtfs writes "
            f"{FORMAT_VERSION})"
        )


def _growable(resizable: bool) -> dict:
    """Storage options of a per-flight dataset: fixed size, or (a --until run) shrinkable."""
    return {"maxshape": (None,)} if resizable else {}


def create_events(f: h5py.File, flights: int, rows: int | None = None, resizable: bool = False,
                  group_name: str = "events") -> None:
    """/events/<name> (N,) float64 NaN, and /events/status int8 -1 with its code table
    (``group_name`` "events/<body>" for a separated body of a multi-stage run)."""
    group = f.create_group(group_name)
    chunks = (rows or flight_rows(flights, flights),)
    extra = _growable(resizable)
    for name, units in EVENT_UNITS.items():
        ds = group.create_dataset(name, shape=(flights,), dtype="f8", fillvalue=np.nan,
                                  chunks=chunks, **CHECKSUM, **extra)
        ds.attrs["units"] = units
    status = group.create_dataset(
        "status", shape=(flights,), dtype="i1", fillvalue=STATUS_NOT_FLOWN, chunks=chunks,
        **CHECKSUM, **extra,
    )
    status.attrs["units"] = STATUS_UNITS
    status.attrs["status_codes"] = json.dumps({str(k): v for k, v in STATUS_CODES.items()})


def is_flag(name: str) -> bool:
    """A per-flight yes/no draw (``recovery.<name>.failed``, ``stages.<name>.ignition.failed``):
    stored as bool (False for flights not flown yet)."""
    return name.endswith(FLAG_SUFFIX)


def create_param(group: h5py.Group, name: str, flights: int, units: str = "",
                 rows: int | None = None, resizable: bool = False) -> h5py.Dataset:
    flag = is_flag(name)
    ds = group.create_dataset(name, shape=(flights,), dtype=bool if flag else "f8",
                              fillvalue=False if flag else np.nan,
                              chunks=(rows or flight_rows(flights, flights),), **CHECKSUM,
                              **_growable(resizable))
    ds.attrs["units"] = units
    return ds


def create_time(group: h5py.Group) -> h5py.Dataset:
    time_s = group.create_dataset(
        "time_s", shape=(0,), maxshape=(None,), dtype="f8", chunks=(HISTORY_CHUNK,), **CHECKSUM
    )
    time_s.attrs["units"] = "s"
    return time_s


def create_trajectories(f: h5py.File, rows: int, chunk_size: int | None = None,
                        group_name: str = "trajectories") -> None:
    """/trajectories/time_s (T,) and /trajectories/<var> (K, T) float32, T growable from 0
    (``group_name`` "trajectories/<body>" for a separated body: its own time_s and T)."""
    group = f.create_group(group_name)
    create_time(group)
    chunks = (trajectory_rows(chunk_size or max(1, rows), max(1, rows)), TRAJECTORY_CHUNK[1])
    # A chunk may not exceed a fixed maximum: with K = 0 the row axis is left unlimited.
    maxshape = (rows if rows > 0 else None, None)
    for var, units in TRAJECTORY_UNITS.items():
        ds = group.create_dataset(
            var, shape=(rows, 0), maxshape=maxshape, dtype="f4", chunks=chunks,
            fillvalue=np.float32(np.nan), **COMPRESSION, **CHECKSUM,
        )
        ds.attrs["units"] = units


def create_history_stat(sub: h5py.Group, stat: str, units: str, samples: int = 0) -> h5py.Dataset:
    is_count = stat == "count"
    ds = sub.create_dataset(
        stat, shape=(samples,), maxshape=(None,), chunks=(HISTORY_CHUNK,),
        dtype="i8" if is_count else "f8", fillvalue=0 if is_count else np.nan,
        **COMPRESSION, **CHECKSUM,
    )
    ds.attrs["units"] = COUNT_UNITS if is_count else units
    return ds


def fill_empty_history(group, stat: str, data: np.ndarray) -> bool:
    """Fill in place a /history dataset the skeleton left empty (shape (0,)); False when it holds
    data already (a resumed store: it is written whole again instead) or cannot be resized."""
    try:
        ds = group.get(stat)
        if not is_dataset(ds) or ds.shape != (0,):
            return False
        ds.resize(data.shape)
        ds[:] = data
    except Exception:  # noqa: BLE001 - a damaged dataset: replaced by the caller
        return False
    return True


def create_history(f: h5py.File) -> None:
    """/history/<var>/{mean,std,min,max,count} (T,), growable from 0."""
    group = f.create_group("history")
    for var, units in TRAJECTORY_UNITS.items():
        sub = group.create_group(var)
        for stat in HISTORY_STATS:
            create_history_stat(sub, stat, units)


def body_names(attrs, groups=()) -> list[str]:
    """The root attr ``bodies`` (JSON list, top stage first); a store written before
    multi-stage runs holds one body, ``"rocket"``. ``groups``: body groups found in /events."""
    text = attrs.get("bodies")
    names = json.loads(plain(text)) if text else ["rocket"]
    return names + [g for g in groups if g not in names]


def plain(value):
    """An HDF5 attribute value as a plain Python value."""
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value
