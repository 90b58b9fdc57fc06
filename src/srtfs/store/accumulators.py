"""/_accumulators: the streamed history sums, kept so /history can be recomputed after a resume.

Each chunk's HistoryAccumulator is stored under ``/_accumulators/<chunk>``. Chunks 0, 1, ...
that have all arrived are folded, in chunk order, into ``/_accumulators/folded`` (attribute
``folded_chunks`` = how many), so the file holds one merged accumulator plus the few chunks
that arrived ahead of a missing one. The history is then ``folded`` merged with the pending
chunks in chunk order: the same left fold over chunk numbers whatever order chunks arrived in,
in one run or across resumes, hence byte-identical statistics.
"""

from __future__ import annotations

import json

import h5py
import numpy as np

from srtfs.core.records import TRAJECTORY_VARS, HistoryAccumulator

GROUP = "_accumulators"
FOLDED = "folded"
NEXT = "folded_next"  # a fold being written; renamed to FOLDED once whole (see tidy)
FIELDS = ("count", "total", "total_sq", "minimum", "maximum")
FIELD_UNITS = {
    "count": "1",
    "total": "per row: the units of that row's variable (attribute variables)",
    "total_sq": "per row: the square of that row's variable's units",
    "minimum": "per row: the units of that row's variable",
    "maximum": "per row: the units of that row's variable",
}


def create(f: h5py.File) -> None:
    group = f.create_group(GROUP)
    group.attrs["folded_chunks"] = 0
    group.attrs["variables"] = json.dumps(list(TRAJECTORY_VARS))


def _write(group: h5py.Group, name: str, acc: HistoryAccumulator) -> h5py.Group:
    if name in group:
        del group[name]
    sub = group.create_group(name)
    for field in FIELDS:
        data = getattr(acc, field)
        extra = {"chunks": True, "fletcher32": True} if np.size(data) else {}
        ds = sub.create_dataset(field, data=data, **extra)
        ds.attrs["units"] = FIELD_UNITS[field]
    return sub


def _read(sub: h5py.Group) -> HistoryAccumulator:
    return HistoryAccumulator(**{field: sub[field][()] for field in FIELDS})


def folded_chunks(f: h5py.File) -> int:
    return int(f[GROUP].attrs["folded_chunks"])


def _pending(group: h5py.Group) -> list[int]:
    return sorted(int(name) for name in group if name.isdigit())


def pending(f: h5py.File) -> list[int]:
    """Chunks whose accumulator is stored but not folded yet."""
    return _pending(f[GROUP])


def stage(f: h5py.File, chunk: int, acc: HistoryAccumulator) -> None:
    """Keep chunk ``chunk``'s accumulator (not folded yet: see ``fold``)."""
    if chunk < folded_chunks(f):
        raise ValueError(f"chunk {chunk} is already merged into the stored history")
    _write(f[GROUP], str(chunk), acc)


def reset(f: h5py.File) -> None:
    """Forget every stored sum (a damaged fold: the resume flies every chunk again)."""
    group = f[GROUP]
    for name in list(group):
        del group[name]
    group.attrs["folded_chunks"] = 0


def discard(f: h5py.File, chunk: int) -> None:
    """Forget a chunk's staged accumulator (a chunk a resume flies again)."""
    group = f[GROUP]
    if str(chunk) in group:
        del group[str(chunk)]


def fold(f: h5py.File) -> None:
    """Fold every staged chunk contiguous with the fold, in chunk order.

    The new fold is written whole as ``folded_next`` before the old one goes, so an
    interruption at any point leaves either fold usable (``tidy`` finishes the swap).
    """
    group = f[GROUP]
    done = folded_chunks(f)
    if str(done) not in group:
        return
    merged = _read(group[FOLDED]) if FOLDED in group else None
    folded: list[int] = []
    while str(done) in group:
        nxt = _read(group[str(done)])
        merged = nxt if merged is None else merged.merge(nxt)
        folded.append(done)
        done += 1
    _write(group, NEXT, merged).attrs["chunks"] = done
    f.flush()
    _swap(group)
    for number in folded:
        del group[str(number)]


def _swap(group: h5py.Group) -> None:
    if FOLDED in group:
        del group[FOLDED]
    group.move(NEXT, FOLDED)
    group.attrs["folded_chunks"] = int(group[FOLDED].attrs["chunks"])


def store(f: h5py.File, chunk: int, acc: HistoryAccumulator) -> None:
    """Stage chunk ``chunk``'s accumulator and fold (a chunk written whole in one call)."""
    stage(f, chunk, acc)
    fold(f)


def tidy(f: h5py.File) -> None:
    """After an interruption: finish or drop a half-done fold, drop staged chunks it holds."""
    group = f[GROUP]
    if NEXT in group:
        if FOLDED in group and int(group[FOLDED].attrs.get("chunks", -1)) == folded_chunks(f):
            del group[NEXT]  # the old fold is intact: the new one may be half written
        else:
            _swap(group)  # the old fold was already removed: the new one is whole
    if FOLDED in group and "chunks" not in group[FOLDED].attrs:
        group[FOLDED].attrs["chunks"] = folded_chunks(f)
    done = folded_chunks(f)
    for number in _pending(group):
        if number < done:
            del group[str(number)]


def verify(f: h5py.File, chunk: int | None = None) -> None:
    """Read a staged chunk's accumulator (or the fold): OSError when its checksum fails."""
    group = f[GROUP]
    name = FOLDED if chunk is None else str(chunk)
    if name in group:
        _read(group[name])


def merged(f: h5py.File, samples: int) -> HistoryAccumulator:
    """Every stored accumulator merged in chunk order, grown to ``samples``."""
    group = f[GROUP]
    acc = _read(group[FOLDED]) if FOLDED in group else None
    for number in _pending(group):
        nxt = _read(group[str(number)])
        acc = nxt if acc is None else acc.merge(nxt)
    if acc is None:
        acc = HistoryAccumulator.empty(samples)
    return acc.grown(samples)


def longest(f: h5py.File) -> int:
    """The longest sample count among the stored accumulators (0 if none)."""
    group = f[GROUP]
    return max((group[name]["count"].shape[0] for name in group if name != NEXT), default=0)


def as_float(acc: HistoryAccumulator) -> HistoryAccumulator:
    """A chunk's accumulator with the dtypes the store keeps (int64 count, float64 sums)."""
    return HistoryAccumulator(
        count=np.asarray(acc.count, np.int64),
        **{field: np.asarray(getattr(acc, field), np.float64) for field in FIELDS[1:]},
    )
