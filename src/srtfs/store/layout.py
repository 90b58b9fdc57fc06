"""The store's layout (SPEC §3): names, dtypes, storage options, opening and format checks."""

from __future__ import annotations

import json
import pathlib

import h5py
import numpy as np

from srtfs.core.records import (
    EVENT_UNITS,
    STATUS_CODES,
    STATUS_NOT_FLOWN,
    TRAJECTORY_UNITS,
)
from srtfs.errors import StoreError

FORMAT = "srtfs"
FORMAT_VERSION = 1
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


def store_error(path, message: str) -> StoreError:
    return StoreError(f"{path}: {message}")


def open_file(path, mode: str) -> h5py.File:
    """Open an existing store ('r' or 'r+'); StoreError when missing or not HDF5."""
    p = pathlib.Path(path)
    if not p.is_file():
        raise store_error(path, "no such results file")
    if not h5py.is_hdf5(p):
        raise store_error(path, "not an HDF5 file (expected an srtfs results store)")
    try:
        return h5py.File(p, mode)
    except OSError as exc:
        raise store_error(path, f"cannot open the results store ({exc})") from None


def check_format(f: h5py.File, path, *, exact: bool = False) -> None:
    """StoreError unless ``f`` is an srtfs store this version reads (writes, if ``exact``)."""
    if f.attrs.get("format") != FORMAT:
        raise store_error(path, "not an srtfs results store (no format='srtfs' attribute)")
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


def _growable(flights: int, resizable: bool) -> dict:
    """Storage options of a per-flight dataset: fixed size, or (a --until run) shrinkable."""
    if not resizable:
        return {}
    return {"maxshape": (None,), "chunks": (max(1, min(flights, 4096)),)}


def create_events(f: h5py.File, flights: int, resizable: bool = False,
                  group_name: str = "events") -> None:
    """/events/<name> (N,) float64 NaN, and /events/status int8 -1 with its code table
    (``group_name`` "events/<body>" for a separated body of a multi-stage run)."""
    group = f.create_group(group_name)
    extra = _growable(flights, resizable)
    for name, units in EVENT_UNITS.items():
        ds = group.create_dataset(name, shape=(flights,), dtype="f8", fillvalue=np.nan, **extra)
        ds.attrs["units"] = units
    status = group.create_dataset(
        "status", shape=(flights,), dtype="i1", fillvalue=STATUS_NOT_FLOWN, **extra
    )
    status.attrs["units"] = STATUS_UNITS
    status.attrs["status_codes"] = json.dumps({str(k): v for k, v in STATUS_CODES.items()})


def is_flag(name: str) -> bool:
    """A per-flight yes/no draw (``recovery.<name>.failed``, ``stages.<name>.ignition.failed``):
    stored as bool (False for flights not flown yet)."""
    return name.endswith(FLAG_SUFFIX)


def create_param(group: h5py.Group, name: str, flights: int, units: str = "",
                 resizable: bool = False) -> h5py.Dataset:
    flag = is_flag(name)
    ds = group.create_dataset(name, shape=(flights,), dtype=bool if flag else "f8",
                              fillvalue=False if flag else np.nan,
                              **_growable(flights, resizable))
    ds.attrs["units"] = units
    return ds


def create_trajectories(f: h5py.File, rows: int, group_name: str = "trajectories") -> None:
    """/trajectories/time_s (T,) and /trajectories/<var> (K, T) float32, T growable from 0
    (``group_name`` "trajectories/<body>" for a separated body: its own time_s and T)."""
    group = f.create_group(group_name)
    time_s = group.create_dataset(
        "time_s", shape=(0,), maxshape=(None,), dtype="f8", chunks=(HISTORY_CHUNK,)
    )
    time_s.attrs["units"] = "s"
    chunks = (max(1, min(rows, TRAJECTORY_CHUNK[0])), TRAJECTORY_CHUNK[1])
    # A chunk may not exceed a fixed maximum: with K = 0 the row axis is left unlimited.
    maxshape = (rows if rows > 0 else None, None)
    for var, units in TRAJECTORY_UNITS.items():
        ds = group.create_dataset(
            var, shape=(rows, 0), maxshape=maxshape, dtype="f4", chunks=chunks,
            fillvalue=np.float32(np.nan), **COMPRESSION,
        )
        ds.attrs["units"] = units


def create_history(f: h5py.File) -> None:
    """/history/<var>/{mean,std,min,max,count} (T,), growable from 0."""
    group = f.create_group("history")
    for var, units in TRAJECTORY_UNITS.items():
        sub = group.create_group(var)
        for stat in HISTORY_STATS:
            is_count = stat == "count"
            ds = sub.create_dataset(
                stat, shape=(0,), maxshape=(None,), chunks=(HISTORY_CHUNK,),
                dtype="i8" if is_count else "f8", fillvalue=0 if is_count else np.nan,
                **COMPRESSION,
            )
            ds.attrs["units"] = COUNT_UNITS if is_count else units


RESERVED_BODY_NAMES = frozenset({"status", "time_s", *EVENT_UNITS, *TRAJECTORY_UNITS})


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
