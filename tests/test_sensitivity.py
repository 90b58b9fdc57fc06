"""Sensitivity estimators against known answers: a linear model and the Ishigami function."""

from __future__ import annotations

import numpy as np
from scipy import stats as sps

from srtfs.analysis.sensitivity import src
from srtfs.montecarlo.design import blocks, store_order, unit_design

# PHYSICS.md §6 (Saltelli et al. 2010; Ishigami & Homma 1990), a = 7, b = 0.1
ISHIGAMI_S1 = (0.3139, 0.4424, 0.0)
ISHIGAMI_ST = (0.5576, 0.4424, 0.2437)


def ishigami(u: np.ndarray) -> np.ndarray:
    x = -np.pi + 2.0 * np.pi * u
    return np.sin(x[:, 0]) + 7.0 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])


def linear(u: np.ndarray, a=(3.0, 2.0, 1.0, 0.0)) -> np.ndarray:
    return u @ np.asarray(a)


def _indices(func, d: int, n: int, seed: int):
    from srtfs.analysis.sensitivity import sobol_indices

    rows = unit_design(d, n, seed)  # store (block) order, as srtfs flies it
    y = store_order(func(rows), n, d)
    return sobol_indices([f"x{i}" for i in range(d)], y, seed=seed)


def test_design_blocks_are_saltelli_matrices():
    d, n = 3, 64
    rows = unit_design(d, n, 5).reshape(d + 2, n, d)
    a, b = rows[0], rows[-1]
    for i in range(d):
        ab = rows[i + 1]
        np.testing.assert_array_equal(ab[:, i], b[:, i])
        np.testing.assert_array_equal(np.delete(ab, i, axis=1), np.delete(a, i, axis=1))
    assert np.all((rows > 0.0) & (rows < 1.0))


def test_a_random_source_column_takes_b_keys_for_that_source_only():
    out = blocks(10, ["x", "noise.motor.thrust_scale", "gusts"])
    assert [(b.start, b.key_start, b.source, b.source_start) for b in out] == [
        (0, 0, None, 0), (10, 0, None, 0), (20, 0, "noise.motor.thrust_scale", 40), (30, 0, "gusts", 40),
        (40, 40, None, 0)]


def test_the_single_noise_column_of_earlier_stores_flies_b_keys():
    out = blocks(10, ["x", "noise"])
    assert [(b.start, b.key_start, b.source) for b in out] == [(0, 0, None), (10, 0, None), (20, 30, None),
                                                               (30, 30, None)]


def test_linear_model_indices_inside_their_intervals():
    a = np.array([3.0, 2.0, 1.0, 0.0])
    truth = a**2 / np.sum(a**2)  # uniform inputs: S_i = ST_i = a_i² / Σ a²
    got = _indices(linear, 4, 2048, seed=11)
    for i, t in enumerate(truth):
        s1, c1, st, ct = got[f"x{i}"]
        assert abs(s1 - t) <= c1, (i, s1, c1, t)
        assert abs(st - t) <= ct, (i, st, ct, t)


def test_ishigami_indices_inside_their_intervals():
    got = _indices(ishigami, 3, 4096, seed=3)
    for i in range(3):
        s1, c1, st, ct = got[f"x{i}"]
        assert abs(s1 - ISHIGAMI_S1[i]) <= c1, (i, s1, c1)
        assert abs(st - ISHIGAMI_ST[i]) <= ct, (i, st, ct)
        assert c1 < 0.06 and ct < 0.06  # and the intervals are informative


def test_ishigami_intervals_cover_at_the_nominal_rate():
    trials = 40
    hits = np.zeros((3, 2), int)  # (input, first/total): independent trials for each index
    for seed in range(trials):
        got = _indices(ishigami, 3, 512, seed=100 + seed)
        for i in range(3):
            s1, c1, st, ct = got[f"x{i}"]
            hits[i] += [abs(s1 - ISHIGAMI_S1[i]) <= c1, abs(st - ISHIGAMI_ST[i]) <= ct]
    # each index: a 95 % interval covers at least this often with probability 1 - 0.001/6
    lo = sps.binom.ppf(0.001 / 6, trials, 0.95)
    assert np.all(hits >= lo), hits


def test_src_of_a_linear_model_with_noise():
    rng = np.random.default_rng(2)
    n = 20000
    x = np.column_stack([rng.normal(0, 1, n), rng.normal(0, 2, n), rng.normal(0, 1, n)])
    y = 2.0 * x[:, 0] + 1.0 * x[:, 1] + rng.normal(0, 1.0, n)
    var_y = 4.0 + 4.0 + 1.0
    coef, r2 = src(x, y)
    np.testing.assert_allclose(coef, [2.0 / np.sqrt(var_y), 2.0 / np.sqrt(var_y), 0.0], atol=0.01)
    np.testing.assert_allclose(r2, 8.0 / 9.0, atol=0.01)


def test_sobol_intervals_are_the_same_at_every_call_seed_0_too():
    # SALib leaves a seed of 0 unseeded (`if seed:`): srtfs's bootstrap must not depend on it
    first, again = _indices(ishigami, 3, 512, seed=0), _indices(ishigami, 3, 512, seed=0)
    assert first == again
    assert _indices(ishigami, 3, 512, seed=1) != first
