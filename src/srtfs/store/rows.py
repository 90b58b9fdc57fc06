"""Per-flight rows written into a store's datasets (HDF5 or in memory) in a few calls."""

from __future__ import annotations

import numpy as np

MAX_RUNS = 8  # contiguous index runs written slice by slice; more scattered → one bulk write


def _runs(index: np.ndarray) -> list[tuple[int, int, int]]:
    """(start, stop, offset) of the contiguous runs of a sorted unique index array."""
    breaks = np.flatnonzero(np.diff(index) != 1) + 1
    starts = np.concatenate([[0], breaks])
    stops = np.concatenate([breaks, [index.size]])
    return [(int(index[a]), int(index[b - 1]) + 1, int(a)) for a, b in zip(starts, stops, strict=True)]


def write_rows(ds, index: np.ndarray, values: np.ndarray) -> None:
    """ds[index] = values along axis 0 (index sorted, unique), a few h5py calls whatever n."""
    if values.size == 0:
        return
    width = values.shape[1] if values.ndim == 2 else None
    runs = _runs(index)
    if len(runs) <= MAX_RUNS:
        for start, stop, offset in runs:
            block = values[offset : offset + stop - start]
            if width is None:
                ds[start:stop] = block
            else:
                ds[start:stop, :width] = block
    elif width is None:  # scattered scalars: read-modify-write the bounding range
        lo, hi = int(index[0]), int(index[-1]) + 1
        span = ds[lo:hi]
        span[index - lo] = values
        ds[lo:hi] = span
    else:
        ds[index, :width] = values


def in_order(values, order: np.ndarray, dtype) -> np.ndarray:
    """values (as ``dtype``) taken in ``order`` along axis 0; no copy when they are in it already
    (a chunk's flights and kept rows are): a chunk's kept trajectories are tens of MB."""
    values = np.asarray(values, dtype)
    if np.array_equal(order, np.arange(order.size)):
        return values
    return values[order]


def sort_rows(index) -> tuple[np.ndarray, np.ndarray]:
    """(sorted index, the order that sorts it): h5py writes need increasing indices."""
    index = np.asarray(index, np.int64)
    order = np.argsort(index, kind="stable")
    return index[order], order
