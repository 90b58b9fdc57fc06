"""Per-step noise (the kernel's ``_noise``): per-step statistics, independence, Wiener growth, reproducibility.

Expected values: a gaussian step noise has std σ; a uniform one on [−hw, hw] has std hw/√3; a
Wiener walk with increments σ√h has Var W(t) = σ² t (Karatzas & Shreve, "Brownian Motion and
Stochastic Calculus", 1991, §2.1). Tolerances are 5 standard errors, two-sided: SE(std) =
σ √((κ − 1)/n) / 2 (κ = 3 normal, 9/5 uniform), SE(var) = var √(2/(n − 1)) for normal samples,
SE(correlation) = 1/√n for independent samples.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
import yaml
from scipy import stats

from srtfs.config import load_config_text
from srtfs.core import engine, kernel, rng
from srtfs.core._jit import jit
from srtfs.core.dynamics import KNOBS
from srtfs.core.engine import NoiseTerm
from srtfs.montecarlo.noise import KNOB_OF_PATH, noise_terms

SMALL = pathlib.Path(__file__).parent / "data" / "small.yaml"
K_SE = 5.0
SEED = 3


@jit
def _draw_flights(keys, walk, counters, h, knob, process, scale, word, out, burning, canopy):
    """The kernel's per-step noise of each flight (its knob offsets); advances the walks."""
    for i in range(keys.shape[0]):
        kn = np.zeros(KNOBS)
        nxt = walk[:, i].copy()
        term_keys = np.full(knob.shape[0], keys[i])  # every term from the flight's own key
        kernel._noise(kn, walk[:, i].copy(), nxt, term_keys, counters[i], h[i], knob, process, scale, word, True,
                      burning, canopy)
        for k in range(knob.shape[0]):
            out[k, i] = kn[knob[k]]
        walk[:, i] = nxt


def draw(terms, keys, walk, counters, h, burning=True, canopy=False):
    """Offsets (T, n) of ``terms`` for flights ``keys`` at step ``counters`` (n,), in a step
    of a burn (``burning``) or under canopy (``canopy``)."""
    out = np.empty((len(terms), keys.size))
    _draw_flights(keys, walk, np.asarray(counters, np.uint64), np.asarray(h, float),
                  *engine._noise(tuple(terms)), out, burning, canopy)
    return out


def steps(terms, flights: int, n_steps: int, h_s=0.01, seed: int = SEED, first: int = 0):
    """(n_steps, T, flights) offsets of ``terms`` over steps 0..n_steps-1, as the engine draws them."""
    keys = rng.flight_keys(seed, np.arange(first, first + flights))
    walk = np.zeros((len(terms), flights))
    out = np.empty((n_steps, len(terms), flights))
    for n in range(n_steps):
        h = np.broadcast_to(np.asarray(h_s(n) if callable(h_s) else h_s, float), (flights,))
        out[n] = draw(terms, keys, walk, np.full(flights, n, np.uint64), h)
    return out


def check_std(x, std, kurtosis):
    se = std * np.sqrt((kurtosis - 1.0) / x.size) / 2.0
    np.testing.assert_allclose(x.std(), std, rtol=0, atol=K_SE * se)


def test_gaussian_per_step():
    sigma = 0.01
    x = steps([NoiseTerm("thrust_scale", "gaussian", sigma)], 2000, 40)[:, 0, :]
    np.testing.assert_allclose(x.mean(), 0.0, atol=K_SE * sigma / np.sqrt(x.size))
    check_std(x, sigma, 3.0)
    for step in x:  # every step on its own, across the flights
        np.testing.assert_allclose(step.mean(), 0.0, atol=K_SE * sigma / np.sqrt(step.size))
        check_std(step, sigma, 3.0)


def test_uniform_per_step():
    hw = 0.02
    x = steps([NoiseTerm("cd_scale", "uniform", hw)], 2000, 40)[:, 0, :]
    assert np.abs(x).max() <= hw
    check_std(x, hw / np.sqrt(3.0), 9.0 / 5.0)
    for step in x:
        check_std(step, hw / np.sqrt(3.0), 9.0 / 5.0)
    assert stats.kstest((x.ravel() / hw + 1.0) / 2.0, "uniform").pvalue > 1e-3


@pytest.mark.parametrize("process", ["gaussian", "uniform"])
def test_independent_between_steps_and_terms(process):
    terms = [NoiseTerm("thrust_scale", process, 1.0), NoiseTerm("cd_scale", process, 1.0)]
    x = steps(terms, 1000, 40)  # (S, 2, N)
    a = x[:, 0, :]
    lag1 = np.corrcoef(a[:-1].ravel(), a[1:].ravel())[0, 1]
    np.testing.assert_allclose(lag1, 0.0, atol=K_SE / np.sqrt(a[1:].size))
    cross = np.corrcoef(x[:, 0, :].ravel(), x[:, 1, :].ravel())[0, 1]
    np.testing.assert_allclose(cross, 0.0, atol=K_SE / np.sqrt(a.size))


def test_wiener_variance_grows_linearly():
    sigma, h, flights = 0.002, 0.01, 4000
    w = steps([NoiseTerm("density_scale", "wiener", sigma)], flights, 401, h)[:, 0, :]
    np.testing.assert_array_equal(w[0], 0.0)  # the walk starts at the nominal value
    for n in (25, 100, 200, 400):  # the value during step n is W(n h)
        var = sigma**2 * n * h
        np.testing.assert_allclose(w[n].var(ddof=1), var, rtol=K_SE * np.sqrt(2.0 / (flights - 1)))
    # increments over disjoint intervals are independent
    inc1, inc2 = w[200] - w[0], w[400] - w[200]
    np.testing.assert_allclose(np.corrcoef(inc1, inc2)[0, 1], 0.0, atol=K_SE / np.sqrt(flights))


def test_wiener_variance_with_varying_steps():
    """An adaptive step: the increments σ√h sum to Var W = σ² Σh whatever the step sizes."""
    sigma, flights, n_steps = 0.5, 3000, 120
    sizes = np.random.default_rng(0).uniform(0.002, 0.05, (n_steps, flights))
    w = steps([NoiseTerm("wind_speed_mps", "wiener", sigma)], flights, n_steps, lambda n: sizes[n])
    t_s = sizes[:-1].sum(axis=0)  # time reached at the start of the last step
    z = w[-1, 0] / (sigma * np.sqrt(t_s))
    np.testing.assert_allclose(z.var(ddof=1), 1.0, rtol=K_SE * np.sqrt(2.0 / (flights - 1)))


def test_reproducible_for_a_flight_whatever_the_batch():
    terms = [NoiseTerm("thrust_scale", "gaussian", 0.01), NoiseTerm("cd_scale", "uniform", 0.02),
             NoiseTerm("density_scale", "wiener", 0.002)]
    big = steps(terms, 100, 30)
    part = steps(terms, 10, 30, first=40)  # flights 40..49 flown alone
    np.testing.assert_array_equal(part, big[:, :, 40:50])
    # flights at different step counts in one call: each draws its own counter
    keys = rng.flight_keys(SEED, np.arange(100))
    counters = np.arange(100, dtype=np.uint64) % 30
    mixed = draw(terms[:2], keys, np.zeros((2, 100)), counters, np.full(100, 0.01))
    np.testing.assert_array_equal(mixed[:, 45], big[45 % 30, :2, 45])


def test_idle_knobs_are_not_drawn_and_the_others_keep_their_draws():
    """Thrust outside a burn and the normal force under canopy act on nothing: their memoryless
    terms add nothing there, every other term draws what it draws in a burn, and a Wiener walk
    on thrust moves on through a coast (its value at the next ignition is the same)."""
    keys = rng.flight_keys(SEED, np.arange(50))
    counters, h = np.full(50, 7, np.uint64), np.full(50, 0.01)
    for terms, idle_rows in (
            ([NoiseTerm("thrust_scale", "gaussian", 0.01), NoiseTerm("cn_scale", "uniform", 0.02),
              NoiseTerm("cd_scale", "gaussian", 0.05), NoiseTerm("density_scale", "wiener", 0.002)], 2),
            ([NoiseTerm("thrust_scale", "wiener", 0.1)], 0)):
        walk = np.random.default_rng(1).normal(size=(len(terms), 50))
        burn_walk, idle_walk = walk.copy(), walk.copy()
        burn = draw(terms, keys, burn_walk, counters, h)
        idle = draw(terms, keys, idle_walk, counters, h, burning=False, canopy=True)
        np.testing.assert_array_equal(idle[:idle_rows], 0.0)
        assert np.all(burn[:idle_rows] != 0.0)
        np.testing.assert_array_equal(idle[idle_rows:], burn[idle_rows:])
        np.testing.assert_array_equal(idle_walk, burn_walk)
        assert not np.array_equal(burn_walk, walk)


def test_config_noise_to_terms():
    data = yaml.safe_load(SMALL.read_text())
    cfg = load_config_text(yaml.safe_dump(data), base_dir=SMALL.parent)
    terms = {t.knob: t for t in noise_terms(cfg)}
    assert terms["thrust_scale"] == NoiseTerm("thrust_scale", "gaussian", 0.01)
    assert terms["cd_scale"] == NoiseTerm("cd_scale", "uniform", 0.02)
    assert terms["density_scale"] == NoiseTerm("density_scale", "wiener", 0.002)
    streams = [NoiseTerm(k, "gaussian", 1.0).stream for k in KNOB_OF_PATH.values()]
    assert len(set(streams)) == len(streams)  # every knob its own stream


def test_a_noisy_scale_is_held_at_zero():
    # a random walk of σ 0.5/√s on the density scale wanders below -1 within seconds: the scale
    # is held at 0 there (no air), never negative (negative drag, a dynamic pressure below 0)
    import flightkit

    res = flightkit.run(8, noise=(NoiseTerm("density_scale", "wiener", 0.5),), kept=np.arange(8))
    q = res.trajectories["dynamic_pressure_pa"]
    assert np.nanmin(q) >= 0.0
    assert np.mean(q[np.isfinite(q)] == 0.0) > 0.01  # the walk did reach 0 (the test has teeth)
