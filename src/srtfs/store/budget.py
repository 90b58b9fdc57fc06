"""How large a store and a run will be, estimated before anything is written (docs/store.md).

The store holds N flights' events and parameters (float64 each), K kept trajectories of T
samples (float32, 12 variables, compressed) and the per-sample history; T is bounded by
``max_time / output_dt``. The run holds, per chunk in flight, its flights' state and the kept
histories it records. A run whose estimate exceeds the free disk (or the available memory) is
refused before the store is created, unless forced. T is first taken at its bound; when that
does not fit, the runner measures it on a pilot of the batch's first flights instead
(``montecarlo.chunk.pilot_samples``), since most flights land long before max_time.
"""

from __future__ import annotations

import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srtfs.core.records import EVENT_NAMES, TRAJECTORY_VARS
from srtfs.errors import said

TRAJECTORY_COMPRESSION = 0.6  # gzip+shuffle keeps ~45-65 % of float32 histories (docs/store.md)
STATE_BYTES_PER_FLIGHT = 4096  # engine arrays per flight of a chunk (k x N float64 terms)
HISTORY_FIELDS = 5  # mean/std/min/max/count and the five accumulator sums
MARGIN = 1.1  # headroom on top of the estimate
ROOM_MARGIN_BYTES = 2_000_000  # HDF5's own records, the history written at the end
NAN_SHRINK = 256  # the NaN after a kept trajectory's landing: gzip's limit is ~1000x, counted as 256x


@dataclass(frozen=True)
class Estimate:
    disk_bytes: int
    memory_bytes: int
    samples: int
    chunk_room_bytes: int = 0  # of disk_bytes: the free room the per-chunk check asks for at the end


def samples_bound(max_time_s: float, output_dt_s: float) -> int:
    """The longest output grid a flight can produce: max_time / output_dt + 1."""
    return int(math.floor(max_time_s / output_dt_s + 1e-9)) + 1


def estimate(flights: int, keep: int, samples: int, params: int, chunk_size: int,
             workers: int = 1, bodies: int = 1, mean_samples: int | None = None) -> Estimate:
    """Disk and memory of a run of ``flights`` keeping ``keep`` trajectories of ``samples``, for
    each of its ``bodies`` (a multi-stage flight's stages); ``mean_samples`` (default
    ``samples``): the mean length of a body's trajectory before its landing (the rest, NaN up
    to the chunk's longest, is what compression all but removes)."""
    variables = len(TRAJECTORY_VARS)
    flown = samples if mean_samples is None else min(samples, mean_samples)
    per_flight = per_flight_bytes(params) + (bodies - 1) * per_flight_bytes(0)
    track_bytes = variables * 4 * (flown + (samples - flown) / NAN_SHRINK)  # a kept row, uncompressed
    trajectories = bodies * keep * track_bytes * TRAJECTORY_COMPRESSION
    history = variables * samples * 8 * HISTORY_FIELDS * 3  # /history, folded and pending sums
    chunk = min(chunk_size, flights)
    # the last chunk is checked (``check_room``) with the rest of the store written: the store's
    # size and that chunk's arrays, uncompressed
    room = int(bodies * min(chunk, keep) * track_bytes + chunk * per_flight
               + variables * samples * 8 * HISTORY_FIELDS) + ROOM_MARGIN_BYTES
    disk = flights * per_flight + trajectories + history + room
    in_flight = min(2 * max(1, workers), math.ceil(flights / max(1, chunk))) + 1
    per_chunk = (chunk * STATE_BYTES_PER_FLIGHT + min(chunk, keep) * samples * variables * 8
                 + variables * samples * 8 * HISTORY_FIELDS)
    memory = in_flight * per_chunk + history
    return Estimate(int(disk * MARGIN), int(memory * MARGIN), samples, int(room))


def per_flight_bytes(params: int) -> int:
    """A flight's events, ``params`` parameters (float64 each) and status byte."""
    return (len(EVENT_NAMES) + params) * 8 + 1


def available_memory_bytes() -> int | None:
    """MemAvailable from /proc/meminfo (Linux), else free physical pages, else None."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def human(n_bytes: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(n_bytes) < 1000 or unit == "PB":
            return f"{n_bytes:,.0f} {unit}" if unit == "B" else f"{n_bytes:,.1f} {unit}"
        n_bytes /= 1000.0
    raise AssertionError  # unreachable


def refusal(out: Path, est: Estimate, flights: int, keep: int, disk: bool = True,
            forced: bool = False) -> str | None:
    """Why the run would not fit on the disk (a store held in memory: ``disk=False``) or in
    memory, or None when it fits. ``forced`` (``--force``): only a disk that cannot hold one
    chunk is refused, as the run's per-chunk check would stop it at its first."""
    folder, free = free_bytes(out) if disk else (None, None)
    what = f"{flights:,} flights, {keep:,} kept trajectories of about {est.samples:,} samples"
    hint = (f"lower {said('--flights', 'flights')} or simulation.keep_trajectories, raise output_dt, or use "
            f"{said('--force', 'force=True')}")
    if free is not None and est.chunk_room_bytes > free:  # --force cannot help: every chunk is checked
        hint = (f"each chunk needs about {human(est.chunk_room_bytes)} free as it is written: lower "
                "simulation.chunk_size or simulation.keep_trajectories, or raise output_dt")
        if forced:
            return f"{out}: {folder} has {human(free)} free; {hint} ({said('--force', 'force=True')} cannot help)"
    if forced:
        return None
    if free is not None and est.disk_bytes > free:
        return (f"{out}: the store needs about {human(est.disk_bytes)} ({what}) but "
                f"{folder} has {human(free)} free; {hint}")
    memory = available_memory_bytes()
    if memory is not None and est.memory_bytes > memory:
        return (f"{out}: the run needs about {human(est.memory_bytes)} of memory ({what}) "
                f"but {human(memory)} is available; lower simulation.chunk_size or "
                f"{said('--workers', 'workers')}, or use {said('--force', 'force=True')}")
    return None


class DiskFull(Exception):
    """The store's disk has too little room for the next chunk (the run stops before writing it)."""


def chunk_bytes(chunk) -> int:
    """The bytes a flown chunk adds to its store at most: its arrays uncompressed, the
    trajectories' finite samples as the float32 the store keeps them in and their NaN (after
    each flight's landing, up to the chunk's longest) at ``NAN_SHRINK`` times less."""
    sets = [chunk.trajectories]
    arrays = [*chunk.events.values(), *chunk.params.values(), chunk.status]
    for body in getattr(chunk, "bodies", {}).values():
        sets.append(body.trajectories)
        arrays += [*body.events.values(), body.status]
    history = chunk.history
    arrays += [history.count, history.total, history.total_sq, history.minimum, history.maximum]
    size = finite = 0
    for tracks in sets:  # (the rows' flown samples from one variable: NaN after landing in all)
        if tracks:
            first = np.asarray(tracks.get("altitude_agl_m", next(iter(tracks.values()))))
            size += first.size * len(tracks)
            finite += int(np.count_nonzero(np.isfinite(first))) * len(tracks)
    return int(4 * (finite + (size - finite) / NAN_SHRINK) + sum(np.asarray(a).nbytes for a in arrays))


def free_bytes(out: Path) -> tuple[Path, int | None]:
    """(the store's folder, its free bytes, None when they cannot be told)."""
    folder = Path(out).parent if str(Path(out).parent) else Path(".")
    try:
        return folder, shutil.disk_usage(folder).free
    except OSError:
        return folder, None


def free_text(out: Path) -> str:
    """'FOLDER has N MB free' of the store's folder, or '' when it cannot be told."""
    folder, free = free_bytes(out)
    return f"{folder} has {human(free)} free" if free is not None else ""


def check_room(out: Path, chunk) -> None:
    """DiskFull unless the store's folder has room for ``chunk`` (its arrays uncompressed) plus a margin, and
    the process's file-size limit (``ulimit -f``) lets the store grow as much: a write that
    meets a full disk can leave an HDF5 file unreadable, and one past the limit crashes HDF5
    itself (a segmentation fault in its flush), so the run stops first."""
    need = chunk_bytes(chunk) + ROOM_MARGIN_BYTES  # (uncompressed: more than gzip writes)
    allowed = size_limit_room(out)
    if allowed is not None and allowed < need:
        raise DiskFull(f"the file-size limit of this process (ulimit -f) leaves {Path(out)} "
                       f"{human(allowed)} to grow, too little for the next chunk (about {human(need)})")
    folder, free = free_bytes(out)
    if free is None:
        return
    if free < need:
        raise DiskFull(f"{folder} has {human(free)} free, too little for the next chunk "
                       f"(about {human(need)} with room for the file's own records)")


def size_limit_room(out: Path) -> int | None:
    """Bytes the store may still grow by under the process's file-size limit (RLIMIT_FSIZE),
    None without a limit."""
    try:
        import resource
    except ImportError:  # pragma: no cover - not POSIX
        return None
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if limit == resource.RLIM_INFINITY or limit < 0:
        return None
    try:
        size = Path(out).stat().st_size
    except OSError:
        size = 0
    return max(0, limit - size)
