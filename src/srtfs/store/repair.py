"""Find damaged chunks (Fletcher-32 failures, half-written chunks) and make a store resumable.

Every dataset of a format-2 store is chunked with HDF5's Fletcher-32 filter, and the per-flight
datasets are chunked so that one run chunk owns whole HDF5 chunks (``layout.flight_rows`` and
``layout.trajectory_rows``). A run chunk counts as stored once its status is written, which
happens after its data and its staged history sums and before they are folded. On resume, a
run chunk that is half written (status not set) or fails its checksums and is not folded yet
is discarded: its HDF5 chunks are replaced whole by fill values (``write_direct_chunk``, so
the damaged bytes are never decoded), its staged sums removed, and the runner flies it again.
"""

from __future__ import annotations

import math

import h5py
import numpy as np

from srtfs.core.records import STATUS_NOT_FLOWN
from srtfs.errors import StoreError
from srtfs.store import accumulators


def _fill_bytes(ds: h5py.Dataset) -> tuple[int, bytes]:
    """The stored bytes of one whole chunk of fill values, through ``ds``'s own filters."""
    kwargs = {"compression": ds.compression, "compression_opts": ds.compression_opts,
              "shuffle": ds.shuffle, "fletcher32": ds.fletcher32}
    with h5py.File(f"srtfs-fill-{id(ds)}.h5", "w", driver="core", backing_store=False) as mem:
        tmp = mem.create_dataset("x", shape=ds.chunks, chunks=ds.chunks, dtype=ds.dtype,
                                 fillvalue=ds.fillvalue, **{k: v for k, v in kwargs.items() if v})
        tmp[...] = np.full(ds.chunks, ds.fillvalue, dtype=ds.dtype)
        mem.flush()
        return tmp.id.read_direct_chunk((0,) * ds.ndim)


def reset_rows(ds: h5py.Dataset, start: int, stop: int) -> None:
    """Fill values in rows [start, stop) (whole HDF5 chunks), without reading what is there."""
    if ds.chunks is None or start >= min(stop, ds.shape[0]):
        return
    rows = ds.chunks[0]
    fill = None
    first = (start // rows) * rows
    columns = [0] if ds.ndim == 1 else range(0, max(ds.shape[1], 1), ds.chunks[1])
    for r in range(first, min(stop, ds.shape[0]), rows):
        for c in columns:
            coord = (r,) if ds.ndim == 1 else (r, c)
            if ds.ndim == 2 and ds.shape[1] == 0:
                continue
            info = ds.id.get_chunk_info_by_coord(coord)
            if info.byte_offset is None:
                continue  # never written: already fill values
            if fill is None:
                fill = _fill_bytes(ds)
            ds.id.write_direct_chunk(coord, fill[1], fill[0])


def readable(ds: h5py.Dataset, start: int, stop: int) -> bool:
    """Whether rows [start, stop) decode and pass their checksums."""
    if start >= min(stop, ds.shape[0]) or (ds.ndim == 2 and ds.shape[1] == 0):
        return True
    try:
        ds[start:min(stop, ds.shape[0])]
    except (OSError, ValueError, RuntimeError):
        return False
    return True


def _datasets(group: h5py.Group, skip=()) -> list[h5py.Dataset]:
    """The datasets of a group and of its sub-groups (a separated body's, multi-stage runs)."""
    out = []
    for name, item in group.items():
        if isinstance(item, h5py.Group):
            out += _datasets(item, skip)
        elif name not in skip:
            out.append(item)
    return out


def per_flight(f: h5py.File) -> list[h5py.Dataset]:
    """Every per-flight dataset but the top stage's status (a body's status included)."""
    out = [ds for ds in _datasets(f["events"]) if ds.name != "/events/status"]
    out += [ds for ds in f["params"].values() if isinstance(ds, h5py.Dataset)]
    return out


def trajectories(f: h5py.File) -> list[h5py.Dataset]:
    return _datasets(f["trajectories"], skip=("time_s",))


def damaged_ranges(f: h5py.File, include_trajectories: bool = True) -> list[tuple[int, int, str]]:
    """(first flight, last flight + 1, dataset) of every block that fails to read."""
    out = []
    flights = int(f.attrs["flights"])
    datasets = per_flight(f) + (trajectories(f) if include_trajectories else [])
    for ds in datasets:
        if ds.chunks is None:
            step = max(1, ds.shape[0])
        else:
            step = ds.chunks[0]
        for start in range(0, ds.shape[0], step):
            if not readable(ds, start, start + step):
                out.append((start, min(start + step, ds.shape[0], flights), ds.name))
    return out


def _indexed_rows(ds: h5py.Dataset) -> set[int]:
    """The first rows of the chunks ``ds``'s chunk index holds (written chunks)."""
    rows: set[int] = set()
    ds.id.chunk_iter(lambda c: rows.add(int(c.chunk_offset[0])))
    return rows


def lost_ranges(f: h5py.File) -> list[tuple[int, int, str]]:
    """(first flight, last flight + 1, dataset) of every chunk of /events and /params that holds
    a flight its status records as flown but that its dataset's chunk index does not hold: a
    damaged index (an entry count zeroed) reads such a chunk as fill values, NaN, without an
    error. A flight is flown once all its chunk's data is written (status last), so an
    interrupted store's chunks not flown yet are not counted."""
    out = []
    groups = [(f["events"], [*f["params"].values()])]
    groups += [(g, []) for g in f["events"].values() if isinstance(g, h5py.Group)]  # a body's own
    for group, more in groups:
        flown = group["status"][()] != STATUS_NOT_FLOWN
        for ds in [*(d for n, d in group.items() if n != "status"), *more]:
            if not isinstance(ds, h5py.Dataset) or ds.chunks is None or ds.ndim != 1:
                continue  # (a format-1 store's contiguous events, a body's group)
            step, written = ds.chunks[0], _indexed_rows(ds)
            for start in range(0, min(ds.shape[0], flown.size), step):
                if start not in written and flown[start:start + step].any():
                    out.append((start, min(start + step, ds.shape[0]), ds.name))
    return out


def damaged_other(f: h5py.File) -> list[str]:
    """Names of the grid and history datasets that fail to read."""
    out = []
    candidates = [f["trajectories/time_s"]] + [ds for sub in f["history"].values()
                                               for ds in sub.values()]
    for ds in candidates:
        try:
            ds[()]
        except (OSError, ValueError, RuntimeError):
            out.append(ds.name.lstrip("/"))
    return out


def _named(ranges) -> tuple[str, str]:
    """('events/apogee_agl_m, ...', '5-9, 20-24') of (first, last + 1, dataset) ranges."""
    spans = sorted({(a, b) for a, b, _ in ranges})
    text = ", ".join(f"{a}" if b - a == 1 else f"{a}-{b - 1}" for a, b in spans[:4])
    more = " ..." if len(spans) > 4 else ""
    names = sorted({n.lstrip("/") for _, _, n in ranges})
    return ", ".join(names[:3]) + (" ..." if len(names) > 3 else ""), text + more


def describe(ranges) -> str:
    """'checksum failure in events/apogee_agl_m, ... (flights 5-9)' for a message."""
    shown, flights = _named(ranges)
    return f"checksum failure in {shown} (flights {flights})"


def describe_lost(ranges) -> str:
    """'the chunk index of events/apogee_agl_m has lost ... (flights 4-7 ...)' for a message."""
    shown, flights = _named(ranges)
    return (f"the chunk index of {shown} has lost written chunks (flights {flights} would read as "
            "NaN)")


def _history_ok(f: h5py.File) -> bool:
    try:
        f["trajectories/time_s"][()]
        for sub in f["history"].values():
            for ds in sub.values():
                ds[()]
    except (OSError, ValueError, RuntimeError, KeyError):
        return False
    return True


def _fold_ok(f: h5py.File) -> bool:
    try:
        accumulators.verify(f)
    except (OSError, ValueError, RuntimeError, KeyError):
        return False
    return True


def needed(f: h5py.File) -> bool:
    """Whether a complete store has damage a resume would repair (read only)."""
    try:
        return bool(damaged_ranges(f)) or bool(lost_ranges(f)) or not _history_ok(f)
    except (OSError, ValueError, RuntimeError, KeyError):
        return True


def repair(f: h5py.File, path) -> list[int]:
    """Make an interrupted or damaged store resumable; the run chunks discarded (to fly again).

    A damaged chunk already folded into the history sums is flown again without its sums (the
    fold holds them, and the same seed gives the same flights); a damaged fold discards every
    chunk, so the resume flies the whole batch again.
    """
    accumulators.tidy(f)
    flights, size = int(f.attrs["flights"]), int(f.attrs["chunk_size"])
    keep = int(f.attrs["keep_trajectories"])
    refly_all = not _fold_ok(f) and not bool(f.attrs.get("complete", False))
    if refly_all:  # a complete store's /history is final: its private sums are not needed
        accumulators.reset(f)
        for ds in [*per_flight(f), f["events/status"], *trajectories(f)]:
            reset_rows(ds, 0, ds.shape[0])
    status_ds = f["events/status"]
    staged = set(accumulators.pending(f))
    try:
        lost = lost_ranges(f)
    except (OSError, ValueError, RuntimeError, KeyError):
        lost = []  # (a status that cannot be read: its chunks are discarded below)
    discarded = []
    for c in range(math.ceil(flights / size)):
        start, stop = c * size, min(flights, (c + 1) * size)
        try:
            status = status_ds[start:stop]
        except (OSError, ValueError, RuntimeError):
            status = None
        stored = status is not None and bool(np.all(status != STATUS_NOT_FLOWN))
        untouched = status is not None and bool(np.all(status == STATUS_NOT_FLOWN))
        if stored:
            ok = all(readable(ds, start, stop) for ds in per_flight(f))
            ok = ok and all(readable(ds, start, min(stop, keep)) for ds in trajectories(f))
            ok = ok and not any(a < stop and start < b for a, b, _ in lost)
            if ok and c in staged:
                try:
                    accumulators.verify(f, c)
                except (OSError, ValueError, RuntimeError, KeyError):
                    ok = False
            if ok:
                continue
        if untouched and c not in staged and all(readable(ds, start, stop) for ds in per_flight(f)):
            continue  # never written: nothing to discard
        for ds in [*per_flight(f), status_ds]:
            reset_rows(ds, start, stop)
        for ds in trajectories(f):
            reset_rows(ds, start, min(stop, keep))
        accumulators.discard(f, c)
        discarded.append(c)
    if discarded or refly_all or not _history_ok(f):
        f.attrs["complete"] = False  # the resume flies what is missing and rewrites /history
    f.flush()
    return discarded


def resumable(f: h5py.File, path) -> None:
    """StoreError unless what a resume needs first can be read (attributes, status)."""
    try:
        for name in ("format", "config_yaml", "seed", "flights", "chunk_size",
                     "keep_trajectories", "output_dt_s", "site_latitude_deg",
                     "site_longitude_deg", "site_elevation_m"):
            f.attrs[name]
        status = f["events/status"]
        if status.shape != (int(f.attrs["flights"]),):
            raise ValueError("status shape")
        status[()]
        _ = f["trajectories/time_s"].shape
        f["_accumulators"].attrs["folded_chunks"]
    except Exception as exc:  # noqa: BLE001 - any failure here is damage a resume cannot mend
        raise unresumable(path, exc) from None


def unresumable(path, exc: Exception) -> StoreError:
    return StoreError(f"damaged store: {path}: cannot be resumed ({type(exc).__name__}: {exc}); fly it "
                      "again with `srtfs run CONFIG -o OUT --overwrite`")
