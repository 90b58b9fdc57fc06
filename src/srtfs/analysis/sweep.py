"""Parameter sweeps: a Monte Carlo batch per point of a product grid of config keys.

Every point flies with the same seed, so flight i draws the same random numbers at every point
(common random numbers): differences between points are the swept keys' effect, not noise.
The sweep file ``SWEEP.h5`` holds a ``/summary`` group (one dataset per column, each with a
``units`` attribute) and the relative paths of the per-point stores, written with
:func:`srtfs.runner.run` into ``SWEEP_points/p0000.h5``, ``p0001.h5``, ... beside it.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np

from srtfs.errors import InputError, RunError
from srtfs.store.layout import SWEEP_FORMAT

FORMAT = SWEEP_FORMAT
FORMAT_VERSION = 1
MAX_POINTS = 10_000  # a grid larger than this is almost certainly a typo in a range
GRID_RTOL = 1e-9  # "stop lands on the grid" up to float rounding of decimal steps
SWEEP_LEVELS = (50, 90)
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")
_LEADING_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)(?![\d.eE])\s*(.*?)\s*$")
# Summary columns besides the swept keys: (dataset name, units, getter of a point dict).
COLUMNS: tuple[tuple[str, str, Callable[[dict], float]], ...] = (
    ("apogee_agl_m_mean", "m", lambda p: p["apogee_agl_m"]["mean"]),
    ("apogee_agl_m_std", "m", lambda p: p["apogee_agl_m"]["std"]),
    ("mean_landing_east_m", "m", lambda p: p["mean_landing"]["east_m"]),
    ("mean_landing_north_m", "m", lambda p: p["mean_landing"]["north_m"]),
    ("landing_distance_m_mean", "m", lambda p: p["landing_distance_m"]["mean"]),
    ("cep50_m", "m", lambda p: p["cep_m"]["50"]),
    ("cep90_m", "m", lambda p: p["cep_m"]["90"]),
)


COUNTS = ("flights", "succeeded")  # per point, beside the columns


FIXED = {"simulation.flights": "--flights", "simulation.seed": "--seed"}  # one value for the whole sweep


def _split_unit(text: str) -> tuple[str, str]:
    """``"2 m/s"`` and ``"2m/s"`` → ("2", "m/s"); ``"0.4"`` → ("0.4", "")."""
    found = _LEADING_NUMBER.match(text)
    if found:
        return found.group(1), found.group(2)
    parts = text.strip().split(None, 1)
    if not parts:
        return "", ""
    return parts[0], (parts[1].strip() if len(parts) > 1 else "")


def _to_si(item: str, unit: str, si_unit: str, key: str) -> float:
    from srtfs.config import parse_quantity

    number, own_unit = _split_unit(item)
    if not _NUMBER.match(number):
        raise InputError(f"--vary {key}: {item.strip()!r} is not a number (with optional units)")
    text = f"{number} {own_unit or unit}".strip()
    try:
        value = parse_quantity(text if (own_unit or unit) else float(number), si_unit, key)
    except InputError as exc:
        raise InputError(f"--vary {exc}") from None
    if not math.isfinite(value):
        raise InputError(f"--vary {key}: {item.strip()!r} is not finite")
    return float(value)


def _range(key: str, items: list[str], unit: str, si_unit: str) -> list[float]:
    if len(items) != 3:
        raise InputError(f"--vary {key}: a range is start:stop:step, got {':'.join(items)!r}")
    for name, item in zip(("start", "stop", "step"), items, strict=True):
        if not _NUMBER.match(_split_unit(item)[0]):
            raise InputError(f"--vary {key}: {name} {item.strip()!r} is not a number (with optional units)")
    if all(not _split_unit(i)[1] for i in items[:2]):
        # bare numbers: build the grid in the user's unit, then convert (offset units: degC)
        start, stop, step = (float(_split_unit(i)[0]) for i in items)
        def convert(v: float) -> float:
            return _to_si(repr(v), unit, si_unit, key)
    else:
        start, stop, step = (_to_si(i, unit, si_unit, key) for i in items)
        convert = float
    count = grid_count(start, stop, step)
    if count is None:
        raise InputError(f"--vary {key}: step {items[2].strip()!r} never reaches the stop")
    if count > MAX_POINTS:
        raise InputError(f"--vary {key}: {count} values; at most {MAX_POINTS}")
    return [convert(round(start + i * step, 12)) for i in range(count)]


def grid_count(start: float, stop: float, step: float) -> int | None:
    """Values of start:stop:step, the stop included when it lands on the grid (to float rounding
    of decimal steps); None when the step never reaches the stop."""
    if step == 0 or (stop - start) * step < 0:
        return None
    return math.floor((stop - start) / step * (1 + GRID_RTOL) + GRID_RTOL) + 1


def parse_vary(text: str) -> tuple[str, list[float]]:
    """``"wind.speed=0:10:2 m/s"`` → ("wind.speed", [0, 2, 4, 6, 8, 10]) in SI (angles: deg).

    LIST is ``a,b,c`` or ``start:stop:step`` (stop included when it lands on the grid); a unit
    after the last value applies to the bare values; values may carry their own units.
    """
    from srtfs.config.paths import number_unit

    key, sep, rest = text.partition("=")
    key = key.strip()
    if not sep or not key or not rest.strip():
        raise InputError(f"--vary: expected KEY=LIST such as wind.speed=0:10:2, got {text!r}")
    _refuse_fixed(key)
    try:
        si_unit = number_unit(key)
    except InputError as exc:
        raise InputError(f"--vary {exc}") from None
    is_range = ":" in rest
    items = rest.split(":" if is_range else ",")
    if any(not i.strip() for i in items):
        raise InputError(f"--vary {key}: empty value in {rest.strip()!r}")
    _, unit = _split_unit(items[-1])
    if is_range:
        values = _range(key, items, unit, si_unit)
    else:
        values = [_to_si(i, unit, si_unit, key) for i in items]
    return key, values


def _refuse_fixed(key: str) -> None:
    if key in FIXED:
        raise InputError(f"--vary {key}: every point flies the same flights and seed; "
                         f"set them with {FIXED[key]}")


def point_text(point: dict[str, float]) -> str:
    """``wind.speed=0, launch.azimuth=90``: a grid point in messages."""
    return ", ".join(f"{key}={value:g}" for key, value in point.items())


def grid_points(vary: dict[str, list[float]]) -> list[dict[str, float]]:
    """The product grid in order (the first key varies slowest)."""
    if not isinstance(vary, dict) or not vary:
        raise InputError("sweep: give at least one --vary KEY=LIST (in Python a dict {key: [values]})")
    for key, values in vary.items():
        _refuse_fixed(key)
        if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
            raise InputError(f"--vary {key}: expected a list of values, got {values!r}")
    sizes = [len(v) for v in vary.values()]
    if any(n == 0 for n in sizes):
        raise InputError("sweep: every --vary key needs at least one value")
    if math.prod(sizes) > MAX_POINTS:
        raise InputError(f"sweep: {math.prod(sizes)} grid points; at most {MAX_POINTS}")
    keys = list(vary)
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*vary.values())]


def _landings(results) -> dict:
    """The successful flights' mean landing point, mean landing distance and CEP50/90."""
    from srtfs.analysis.cep import cep, level_key

    ok = np.asarray(results.status) == 0
    east = np.asarray(results.events["landing_east_m"], dtype=float)[ok]
    north = np.asarray(results.events["landing_north_m"], dtype=float)[ok]
    nan = float("nan")
    try:
        zone = cep(east, north, SWEEP_LEVELS)
    except RunError:
        zone = {"mean_landing": {"east_m": nan, "north_m": nan},
                "cep_m": {level_key(p): nan for p in SWEEP_LEVELS}}
    distance = np.hypot(east, north)
    distance = distance[np.isfinite(distance)]
    return {"mean_landing": zone["mean_landing"],
            "landing_distance_m": {"mean": float(distance.mean()) if distance.size else nan},
            "cep_m": zone["cep_m"]}


def _body_summary(results) -> dict:
    """A body's succeeded flights, apogee mean and σ, and landings (NaN: no success)."""
    from srtfs.analysis.stats import summary

    ok = np.asarray(results.status) == 0
    apogee = summary(np.asarray(results.events["apogee_agl_m"], dtype=float)[ok])
    return {"succeeded": int(ok.sum()), "apogee_agl_m": {"mean": apogee["mean"], "std": apogee["std"]},
            **_landings(results)}


def point_summary(results, vary_point: dict[str, float]) -> dict:
    """One entry of ``{"points": [...]}`` (SPEC §4) from a point's results (NaN: no success);
    a multi-stage store adds ``bodies``: each lower body's succeeded flights, apogee and
    landings."""
    out = {"vary": {k: float(v) for k, v in vary_point.items()},
           "flights": int(np.asarray(results.status).size), **_body_summary(results)}
    lower = list(getattr(results, "bodies", []))[1:]
    if lower:
        out["bodies"] = {name: _body_summary(results.body(name)) for name in lower}
    return out


def unmoved_keys(result: dict) -> list[str]:
    """The --vary keys whose values changed no point's results: every two points that differ
    in that key alone summarise alike, to the bit (each point flies the same seeds), such as
    a fin thickness where a CD table gives the drag. A key given a single value is left out."""
    points = result["points"]
    keys = list(points[0]["vary"]) if points else []

    def summary(p: dict) -> str:
        return json.dumps({k: v for k, v in p.items() if k != "vary"}, sort_keys=True, default=str)

    out = []
    for key in keys:
        groups: dict[str, set] = {}
        for p in points:
            rest = json.dumps({k: v for k, v in p["vary"].items() if k != key}, sort_keys=True)
            groups.setdefault(rest, set()).add((p["vary"][key], summary(p)))
        moved = [len({v for v, _ in g}) > 1 for g in groups.values()]
        if any(moved) and all(len({s for _, s in g}) == 1 for g in groups.values()):
            out.append(key)
    return out


def points_dir(out: Path) -> Path:
    """The folder of the per-point stores: ``SWEEP_points`` beside ``SWEEP.h5``."""
    return out.with_name(f"{out.stem}_points")


def run_sweep(cfg, vary: dict[str, list[float]], flights: int | None = None,
              seed: int | None = None, out: str | Path = "sweep.h5", workers: int | None = None,
              *, overwrite: bool = False, on_point: Callable[[int, int, dict], None] | None = None,
              resume: bool = False, on_note: Callable[[int | None, dict | None, str], None] | None = None) -> dict:
    """Fly a batch per grid point, write ``out`` and the point stores; the ``--json`` object.

    ``on_note(i, point, text)`` hears each note of a point's config that the config has not; a
    note every point has comes once, with ``i`` and ``point`` None.

    ``resume`` (an interrupted sweep) keeps each point store that is complete with this
    point's config, flights and seed, completes one that is not, and flies the others anew."""
    from srtfs.config import get_path
    from srtfs.errors import RunError
    from srtfs.runner import run
    from srtfs.store import open_results

    out = Path(out)
    grid = grid_points(vary)
    configs = [_point_config(cfg, point) for point in grid]  # validate every point before flying
    grid = [{key: float(get_path(c, key)) for key in point} for point, c in zip(grid, configs, strict=True)]
    every = set.intersection(*(set(c.notes) for c in configs)) - set(cfg.notes)
    for note in sorted(every) if on_note else ():  # every point's (a constant cd for CD tables): once
        on_note(None, None, note)
    for i, point_cfg in enumerate(configs):  # a dispersion clipped into its range at this point, ...
        for note in point_cfg.notes if on_note else ():
            if note not in cfg.notes and note not in every:
                on_note(i, grid[i], note)
    seed = int(cfg.simulation.seed if seed is None else seed)
    flights = int(flights or cfg.simulation.flights)
    folder = points_dir(out)
    folder.mkdir(parents=True, exist_ok=True)
    points, stores = [], []
    for i, (point, point_cfg) in enumerate(zip(grid, configs, strict=True)):
        path = folder / f"p{i:04d}.h5"
        state = _stored_point(path, point_cfg, flights, seed) if resume else None
        try:
            if state == "partial":
                run(None, path, workers=workers, resume=True)
            elif state != "complete":
                run(point_cfg, path, flights=flights, seed=seed, workers=workers,
                    overwrite=overwrite or resume)
            res = open_results(path)
            try:
                points.append(point_summary(res, point))
            finally:
                close = getattr(res, "close", None)
                if close:
                    close()
            stores.append(str(path.relative_to(out.parent)))
            if on_point:
                on_point(i, len(grid), points[-1])
        except (RunError, KeyboardInterrupt) as exc:  # interrupted, a worker lost, a full disk
            why = str(exc) if isinstance(exc, RunError) else "interrupted"
            raise RunError(f"sweep stopped at point {i + 1} of {len(grid)} ({why}); the same "
                           "srtfs sweep with --resume keeps the points done and goes on") from None
    result = {"points": points}
    write_summary(out, result, stores, list(vary), cfg, seed, flights)
    for stale in folder.glob("p*.h5"):  # an earlier, larger sweep's points: not this sweep's
        index = re.fullmatch(r"p(\d{4,})\.h5", stale.name)
        if overwrite and index and int(index.group(1)) >= len(grid):
            stale.unlink()
    return result


def _stored_point(path: Path, point_cfg, flights: int, seed: int) -> str | None:
    """"complete" or "partial" for a point store of this very point (config, flights, seed),
    else None (missing, unreadable, or another sweep's)."""
    from srtfs.store import open_results

    try:
        res = open_results(path)
    except Exception:  # noqa: BLE001 - whatever cannot be read is flown anew
        return None
    try:
        attrs = res.attrs
        same = (attrs.get("config_yaml") == point_cfg.resolved_yaml() and int(attrs.get("flights", -1)) == flights
                and int(attrs.get("seed", -1)) == seed)
        return None if not same else "complete" if attrs.get("complete") else "partial"
    finally:
        close = getattr(res, "close", None)
        if close:
            close()


def _point_config(cfg, point: dict[str, float]):
    """The config of one grid point; a value the config refuses is an error of --vary."""
    from srtfs.config import with_values
    from srtfs.errors import ConfigError

    try:
        return with_values(cfg, point)
    except ConfigError as exc:
        raise InputError(f"--vary {point_text(point)}: {exc.key + ': ' if exc.key else ''}{exc.message}") from None


def write_summary(out: Path, result: dict, stores: list[str], keys: list[str], cfg, seed: int,
                  flights: int) -> Path:
    """The sweep file: root attributes and the ``/summary`` columns (each with ``units``)."""
    import h5py

    from srtfs.config import quantity_unit

    points = result["points"]
    with h5py.File(out, "w") as f:
        f.attrs.update({"format": FORMAT, "format_version": FORMAT_VERSION, "seed": seed,
                        "flights": flights, "vary_keys": json.dumps(keys),
                        "config_yaml": cfg.resolved_yaml()})
        g = f.create_group("summary")
        vary = g.create_group("vary")
        for key in keys:
            d = vary.create_dataset(key, data=np.array([p["vary"][key] for p in points], float))
            d.attrs["units"] = quantity_unit(key)
        for name, units, get in COLUMNS:
            d = g.create_dataset(name, data=np.array([get(p) for p in points], dtype=float))
            d.attrs["units"] = units
        for name in COUNTS:
            g.create_dataset(name, data=np.array([p[name] for p in points], dtype=np.int64)).attrs["units"] = "1"
        d = g.create_dataset("store", data=np.array(stores, dtype=h5py.string_dtype()))
        d.attrs["units"] = ""
        d.attrs["description"] = "per-point results store, relative to this file's folder"
    return out


def read_summary(path: str | Path) -> dict:
    """``{"points": [...], "stores": [Path, ...], "keys": [...]}`` from a sweep file."""
    import h5py

    from srtfs.store import heaps

    path = Path(path)
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise InputError(f"{path}: not a readable sweep file") from None
    with f:
        heaps.check(f, path)  # before any string is read: a damaged heap would hang libhdf5
        if f.attrs.get("format") != FORMAT:
            raise InputError(f"{path}: not an srtfs sweep file (write one with `srtfs sweep`)")
        g = f["summary"]
        keys = json.loads(f.attrs["vary_keys"])
        columns = {name: g[name][()] for name, _, _ in COLUMNS}
        counts = {name: g[name][()] for name in COUNTS if name in g}  # (none in older sweep files)
        vary = {k: g["vary"][k][()] for k in keys}
        stores = [path.parent / s.decode() if isinstance(s, bytes) else path.parent / s
                  for s in g["store"][()]]
    points = []
    for i in range(len(stores)):
        c = {k: float(v[i]) for k, v in columns.items()}
        points.append({
            "vary": {k: float(vary[k][i]) for k in keys},
            **{name: int(v[i]) for name, v in counts.items()},
            "apogee_agl_m": {"mean": c["apogee_agl_m_mean"], "std": c["apogee_agl_m_std"]},
            "mean_landing": {"east_m": c["mean_landing_east_m"],
                             "north_m": c["mean_landing_north_m"]},
            "landing_distance_m": {"mean": c["landing_distance_m_mean"]},
            "cep_m": {"50": c["cep50_m"], "90": c["cep90_m"]},
        })
    return {"points": points, "stores": stores, "keys": keys}
