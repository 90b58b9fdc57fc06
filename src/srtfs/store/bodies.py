"""Separated bodies of a multi-stage run, read: ``/events/<body>/...``, ``/trajectories/<body>/...``.

The top stage is the store's own SPEC §3 datasets; every other body (a booster) has the same
event names and trajectory variables for the same flights and kept rows. A :class:`BodyView`
answers like a ``Results`` (events, status, trajectories, history, site, params, ...) so every
analysis function takes either. Its ``history`` is computed from its kept trajectories (the
first K flights), not streamed over every flight as the top stage's /history is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srtfs.core.records import STATUS_NOT_FLOWN, STATUS_OK, TRAJECTORY_VARS
from srtfs.store.memory import is_dataset


@dataclass
class BodyData:
    status: np.ndarray
    events: dict[str, np.ndarray]
    units: dict[str, str]
    time_s: np.ndarray
    trajectories: dict  # var -> TrajectoryArray


def read_bodies(f, path, names: list[str]) -> dict[str, BodyData | None]:
    """{name: data} in ``names`` order; None for the top stage (the store's own datasets) and
    for a listed body whose groups are missing (read as never flown)."""
    from srtfs.store.reader import TrajectoryArray, in_memory, store_identity

    out: dict[str, BodyData | None] = {}
    top = [n for n, d in f["events"].items() if is_dataset(d)]  # (a body's events are the top stage's)
    for i, name in enumerate(names):
        if i == 0 or name not in f["events"]:
            out[name] = None
            continue
        events = f["events"][name]
        lost = [n for n in top if n not in events]
        if lost:
            from srtfs.store.layout import damaged

            raise damaged(path, f"events/{name}/{lost[0]} is missing", repairable=False)
        group = f["trajectories"][name]
        out[name] = BodyData(
            status=events["status"][()].astype(np.int8),
            events={n: d[()] for n, d in events.items() if n != "status"},
            units={f"events/{name}/{n}": str(d.attrs.get("units", "")) for n, d in events.items()},
            time_s=group["time_s"][()],
            trajectories={
                var: TrajectoryArray(path, var, group[var].shape,
                                     str(group[var].attrs.get("units", "")),
                                     group=f"trajectories/{name}", source=in_memory(group[var]),
                                     store=store_identity(f))
                for var in TRAJECTORY_VARS if var in group
            },
        )
    return out


def _not_flown(results) -> BodyData:
    n = int(np.size(results.status))
    return BodyData(status=np.full(n, STATUS_NOT_FLOWN, np.int8),
                    events={k: np.full(n, np.nan) for k in results.events},
                    units={}, time_s=np.zeros(0), trajectories={})


def envelope_from_rows(rows: np.ndarray) -> dict[str, np.ndarray]:
    """mean, std (ddof=1), min, max, count over the finite values of each column of (K, T)."""
    x = np.asarray(rows, float)
    finite = np.isfinite(x)
    count = finite.sum(axis=0)
    n = count.astype(float)
    zero = np.where(finite, x, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = zero.sum(axis=0) / n
        var = (np.where(finite, (x - mean) ** 2, 0.0)).sum(axis=0) / (n - 1.0)
    std = np.sqrt(np.where(var < 0.0, 0.0, var))
    std[count < 2] = np.nan
    mean[count == 0] = np.nan
    with np.errstate(invalid="ignore"):
        mn = np.where(count > 0, np.nanmin(np.where(finite, x, np.inf), axis=0), np.nan)
        mx = np.where(count > 0, np.nanmax(np.where(finite, x, -np.inf), axis=0), np.nan)
    return {"mean": mean, "std": std, "min": mn, "max": mx, "count": count.astype(np.int64)}


class BodyView:
    """One separated body of a store, answering like the ``Results`` it belongs to."""

    def __init__(self, results, name: str, data: BodyData | None):
        self._results, self.name = results, name
        data = data if data is not None else _not_flown(results)
        self.status, self.events, self.time_s = data.status, data.events, data.time_s
        self.trajectories = data.trajectories
        self._units = data.units
        self._history: dict | None = None

    def __getattr__(self, attr: str):  # path, attrs, params, site, config, flights, seed, ...
        if attr.startswith("_"):
            raise AttributeError(attr)
        return getattr(self._results, attr)

    flown = property(lambda self: self.status != STATUS_NOT_FLOWN)
    ok = property(lambda self: self.status == STATUS_OK)

    @property
    def units(self) -> dict[str, str]:
        return {**self._results.units, **self._units}

    def trajectory(self, var: str) -> np.ndarray:
        return self.trajectories[var].read()

    @property
    def history(self) -> dict[str, dict[str, np.ndarray]]:
        """Envelopes of the kept flights' trajectories (K flights, not every flight)."""
        if self._history is None:
            self._history = {var: envelope_from_rows(arr.read())
                             for var, arr in self.trajectories.items()}
        return self._history

    def __repr__(self) -> str:
        return f"<Body {self.name} of {self._results!r}>"
