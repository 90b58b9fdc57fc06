"""Which dispersed input drives each target's spread (docs/sensitivity.md).

* Any store: standardised regression coefficients, SRC_i = b_i σ_i / σ_Y of the least-squares
  fit of the target on every dispersed input, with the fit's R². For independent inputs and a
  near-linear response, SRC_i² is input i's share of the variance and Σ SRC_i² ≈ R²; a low R²
  (below ``LOW_R2``) says the response is not linear in the inputs, or that randomness no input
  carries (per-step noise, gusts) is large: the linear shares are then not to be trusted.
  Regression cannot attribute per-step noise (it has no per-flight value): it is in 1 - R².
* A store flown with ``uncertainty.design: sobol``: first-order and total Sobol indices,
  S_i = V[E(Y|X_i)]/V(Y) and S_Ti = E[V(Y|X_~i)]/V(Y), from SALib's Saltelli (2010) and
  Jansen estimators, with bootstrap confidence intervals (SALib's ``conf_level``). Each
  per-step noise term (``noise.<path>``) and the gust series (``gusts``) is an input of its
  own, as are the weather draws and failure flags (``montecarlo/design.py``); stores of
  earlier versions have one input ``noise`` for every random source.

``share`` is SRC² from a random store and the first-order index from a Sobol store.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import yaml

from srtfs.analysis.stats import event_values, no_spread
from srtfs.core.records import EVENT_UNITS
from srtfs.errors import InputError, said
from srtfs.montecarlo.sources import GUSTS, NOISE_INPUT, NOISE_PREFIX, is_source

DEFAULT_TARGETS: tuple[str, ...] = ("apogee_agl_m", "landing_distance_m", "landing_east_m",
                                    "landing_north_m", "max_mach", "max_acceleration_mps2")
TARGETS: tuple[str, ...] = (*EVENT_UNITS, "landing_distance_m")
LOW_R2 = 0.7  # below this, a linear model leaves too much unexplained to rank inputs by SRC²


def check_targets(targets) -> tuple[str, ...]:
    if isinstance(targets, str):  # (one target alone, not its letters)
        targets = [targets]
    chosen = tuple(targets) if targets else DEFAULT_TARGETS
    for name in chosen:
        if name not in TARGETS:
            raise InputError(f"{said('--target', 'targets:')} {name}: not an event; expected one of "
                             f"{', '.join(TARGETS)}")
    return tuple(dict.fromkeys(chosen))


def src(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """(SRC per column, R²) of the least-squares fit y ~ 1 + x (rows = flights)."""
    sx, sy = x.std(axis=0, ddof=1), y.std(ddof=1)
    if not np.isfinite(sy) or no_spread(y) or y.size <= x.shape[1] + 1:  # (a constant's std: a few ulps)
        return np.full(x.shape[1], np.nan), float("nan")
    used = sx > 0.0
    z = (x[:, used] - x[:, used].mean(axis=0)) / sx[used]
    t = (y - y.mean()) / sy
    coef, *_ = np.linalg.lstsq(z, t, rcond=None)
    resid = t - z @ coef
    r2 = 1.0 - float(resid @ resid) / float(t @ t)
    out = np.full(x.shape[1], np.nan)
    out[used] = coef
    return out, r2


def sobol_indices(names: list[str], y_interleaved: np.ndarray, level: float = 0.95,
                  resamples: int = 100, seed: int = 0) -> dict:
    """{name: (S1, S1 half-width, ST, ST half-width)} from SALib (rows in SALib's order)."""
    from SALib.analyze import sobol as sobol_analyze

    d = len(names)
    problem = {"num_vars": d, "names": list(names), "bounds": [[0.0, 1.0]] * d}
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        res = sobol_analyze.analyze(problem, np.asarray(y_interleaved, float), calc_second_order=False,
                                    num_resamples=resamples, conf_level=level,
                                    seed=seed + 1)  # (SALib leaves a seed of 0 unseeded: `if seed:`)
    return {name: (float(res["S1"][i]), float(res["S1_conf"][i]), float(res["ST"][i]),
                   float(res["ST_conf"][i])) for i, name in enumerate(names)}


def _random_sources(results) -> list[str]:
    """The noise terms and gusts of a random store's flights: its ``random_sources`` attribute
    (``noise.random_sources``, written when the store was made). A store of an earlier version
    has none; its config text (SI numbers, ``Config.resolved_yaml``) gives its noise terms and
    a gust series of ``wind.turbulence_intensity``, not one given only on wind levels."""
    if "random_sources" in results.attrs:
        return list(json.loads(results.attrs["random_sources"]))
    config_yaml = results.config_yaml
    try:
        data = yaml.safe_load(config_yaml) or {}
    except yaml.YAMLError:
        return []
    unc = data.get("uncertainty") or {}
    ti = float((data.get("wind") or {}).get("turbulence_intensity") or 0.0)
    gusty = ti > 0.0 or "wind.turbulence_intensity" in (unc.get("dispersions") or {})
    return [NOISE_PREFIX + path for path in sorted(unc.get("noise") or {})] + ([GUSTS] if gusty else [])


MIN_BASE_SAMPLES = 4  # fewer usable base samples give no Sobol indices (SALib's estimators need them)
ROUGH_BASE_SAMPLES = 64  # below this the indices are noted as rough (their intervals are wide)


def _entry(src_i=None, share=None, first=None, total=None) -> dict:
    out = {"src": src_i, "share": share, "sobol_first": None, "sobol_total": None}
    if first is not None:
        s1, c1, st, ct = first + total
        out.update(sobol_first=s1, sobol_total=st, sobol_first_ci=[s1 - c1, s1 + c1],
                   sobol_total_ci=[st - ct, st + ct])
    return out


def _sobol_target(results, names, y, ok, level, resamples, seed):
    """(indices, base samples used, the inputs none of whose kept samples moved them). An input
    whose every change between A and AB_i lies in a dropped sample (a failure flag whose flights
    all failed: an ignition failure is status 8) has no estimate; SALib would call it 0."""
    base = int(results.attrs["design_base_samples"])
    d = len(names)
    rows = y.reshape(d + 2, base).T  # (N, D+2): A, AB_1..AB_D, B of each base sample
    good = np.all(ok.reshape(d + 2, base).T & np.isfinite(rows), axis=1)
    if good.sum() < MIN_BASE_SAMPLES or no_spread(rows[good]):
        return None, int(good.sum()), []
    indices = sobol_indices(names, rows[good].reshape(-1), level, resamples, seed)
    unmoved = []
    for i, name in enumerate(names):
        if name in results.params:
            drawn = np.asarray(results.params[name], float).reshape(d + 2, base).T
            if not np.any(good & (drawn[:, 0] != drawn[:, 1 + i])):
                unmoved.append(name)
                indices.pop(name)
    return indices, int(good.sum()), unmoved


def sensitivity(results, targets=None, level: float = 0.95, resamples: int = 100, seed: int = 0) -> dict:
    """The ``srtfs sensitivity --json`` object (SPEC §7) of a results store. A store of one
    flight, or a target few flights have, gives undefined spreads and 0/0 fits: the object says
    so with nulls and a note, without numpy's warnings."""
    with warnings.catch_warnings(), np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return _sensitivity(results, targets, level, resamples, seed)


def _sensitivity(results, targets, level: float, resamples: int, seed: int) -> dict:
    targets = check_targets(targets)
    status = np.asarray(results.status)
    values = event_values(results)
    inputs = sorted(results.params)
    if not inputs:
        raise InputError(f"{results.path}: no dispersed input in this store "
                         "(nothing under uncertainty.dispersions); there is nothing to rank")
    x = np.column_stack([np.asarray(results.params[k], float) for k in inputs])
    sobol = results.design == "sobol"
    names = json.loads(results.attrs["design_inputs"]) if sobol else None
    sources = [n for n in names if is_source(n) or n == NOISE_INPUT] if sobol else \
        _random_sources(results)
    rough = []
    out = {"flights": int(np.sum(results.flown)), "design": results.design, "level": level,  # flown ones
           "base_samples": int(results.attrs["design_base_samples"]) if sobol else None,
           "targets": {}, "notes": []}
    for target in targets:
        y = np.asarray(values[target], float) if target in values else np.full(status.size, np.nan)
        ok = (status == 0) & np.isfinite(y) & np.all(np.isfinite(x), axis=1)
        coef, r2 = src(x[ok], y[ok])
        entry = {"r2": r2, "flights_used": int(ok.sum()),
                 "residual": 1.0 - r2 if np.isfinite(r2) else None,
                 "low_r2": bool(np.isfinite(r2) and r2 < LOW_R2), "inputs": {}}
        indices, used, unmoved = _sobol_target(results, names, y, ok, level, resamples, seed) if sobol \
            else (None, 0, [])
        if sobol:
            entry["base_samples_used"] = used
        if unmoved:
            entry["unmoved"] = unmoved
        for i, name in enumerate(inputs):
            c = float(coef[i]) if np.isfinite(coef[i]) else None
            if indices and name in indices:
                s = indices[name]
                entry["inputs"][name] = _entry(c, s[0], s[:2], s[2:])
            else:  # a random store, too few flights, or a draw outside an earlier store's design
                entry["inputs"][name] = _entry(c, c * c if c is not None else None)
        for name in sources:  # no per-flight value: Sobol indices only
            s = indices.get(name) if indices else None
            entry["inputs"][name] = _entry(None, s[0], s[:2], s[2:]) if s else _entry()
        out["targets"][target] = entry
        if sobol and indices is None and used < MIN_BASE_SAMPLES:
            rough.append(f"{target}: {used} usable base sample(s), too few for Sobol indices (at least "
                         f"{MIN_BASE_SAMPLES}); its shares are SRC² of the regression instead")
        elif sobol and used < ROUGH_BASE_SAMPLES:
            rough.append(f"{target}: Sobol indices from {used} base samples are rough (their "
                         f"intervals say how rough; {ROUGH_BASE_SAMPLES} or more settle them)")
    out["notes"] = _notes(out, bool(sources), sobol, NOISE_INPUT in sources, x.shape[1]) + rough
    return out


def _notes(out: dict, noisy: bool, sobol: bool, lumped: bool, columns: int) -> list[str]:
    """The notes under the tables; ``columns``: the dispersed inputs the regression fits."""
    notes = []
    low = [t for t, e in out["targets"].items() if e["low_r2"]]
    if low:
        notes.append(f"R² below {LOW_R2:g} for {', '.join(low)}: the response is not linear in the "
                     "inputs (or unattributed noise is large); the linear shares are not to be trusted there"
                     + ("" if sobol else "; fly uncertainty.design: sobol for variance-based indices"))
    if noisy and not sobol:
        notes.append("per-step noise and turbulence have no per-flight value: regression cannot "
                     "attribute them; their variance is in the residual 1 - R²")
    if lumped:
        notes.append("'noise' is every per-step noise term, the gust series and the failures together "
                     "(a store of an earlier version: one random stream per flight drives them all)")
    unmoved = sorted({name for e in out["targets"].values() for name in e.get("unmoved", [])})
    if unmoved:
        notes.append(f"{', '.join(unmoved)}: every base sample in which the design changed it was left "
                     "out (its flights failed: status not 0), so its share cannot be told and is null; "
                     "`srtfs stats` counts those failures")
    dead = [t for t, e in out["targets"].items() if e["r2"] is None or not np.isfinite(e["r2"])]
    few = [t for t in dead if out["targets"][t]["flights_used"] <= columns + 1]
    if few:  # (src: a fit of 1 + columns coefficients wants more flights than that)
        used = sorted({out["targets"][t]["flights_used"] for t in few})
        notes.append(f"too few successful flights for the regression of {columns} dispersed inputs "
                     f"({'/'.join(map(str, used))} used; it needs at least {columns + 2}) for "
                     f"{', '.join(few)}: fly more flights")
    if set(dead) - set(few):
        notes.append(f"no spread to analyse for {', '.join(t for t in dead if t not in few)}")
    return notes


def ranked(entry: dict) -> list[tuple[str, dict]]:
    """A target's inputs, largest share first (total index first on a Sobol store)."""
    def key(item):
        e = item[1]
        v = e["sobol_total"] if e["sobol_total"] is not None else e["share"]
        return -(v if v is not None and np.isfinite(v) else -1.0)
    return sorted(entry["inputs"].items(), key=key)
