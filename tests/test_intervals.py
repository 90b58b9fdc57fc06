"""Confidence intervals cover the true value at the nominal rate (binomial bounds over trials)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from srtfs.analysis import intervals
from srtfs.analysis.cep import cep

TRIALS = 400
LEVEL = 0.95


def _coverage_bounds(trials: int, level: float, conservative: bool = False) -> tuple[int, int]:
    """Counts of covering trials a correct level-interval gives with 99.9 % probability."""
    lo = int(sps.binom.ppf(0.0005, trials, level))
    hi = trials if conservative else int(sps.binom.ppf(0.9995, trials, level))
    return lo, hi


def _covered(make, truth, trials=TRIALS, seed=1) -> int:
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(trials):
        lo, hi = make(rng)
        hits += int(lo <= truth <= hi)
    return hits


def test_mean_interval_coverage_normal():
    hits = _covered(lambda r: intervals.mean_interval(r.normal(10.0, 3.0, 200), LEVEL), 10.0)
    lo, hi = _coverage_bounds(TRIALS, LEVEL)
    assert lo <= hits <= hi


@pytest.mark.parametrize("dist", ["normal", "uniform"])
def test_std_interval_coverage(dist):
    if dist == "normal":
        draw, truth = (lambda r: r.normal(0.0, 2.0, 300)), 2.0
    else:
        draw, truth = (lambda r: r.uniform(-1.0, 1.0, 300)), 1.0 / np.sqrt(3.0)
    hits = _covered(lambda r: intervals.std_interval(draw(r), LEVEL), truth)
    lo, hi = _coverage_bounds(TRIALS, LEVEL)
    assert lo <= hits <= hi


@pytest.mark.parametrize("q", [0.025, 0.5, 0.975])
def test_quantile_interval_coverage_is_at_least_the_level(q):
    truth = sps.expon.ppf(q)  # a skewed distribution: the interval is distribution-free
    hits = _covered(lambda r: intervals.quantile_interval(r.exponential(1.0, 500), q, LEVEL), truth)
    lo, hi = _coverage_bounds(TRIALS, LEVEL, conservative=True)
    assert lo <= hits <= hi


def test_order_statistic_exact_coverage():
    # the interval's exact coverage F(u-1) - F(l-1) is at least the level and close to it
    for n, q in ((100, 0.5), (500, 0.9), (1000, 0.99)):
        lower, upper = intervals.order_ranks(n, q, LEVEL)
        coverage = sps.binom.cdf(upper - 1, n, q) - sps.binom.cdf(lower - 1, n, q)
        assert LEVEL <= coverage <= LEVEL + 0.03


def test_cep_interval_coverage_circular_normal():
    sigma = 50.0
    truth = {p: sigma * np.sqrt(-2.0 * np.log(1.0 - p / 100.0)) for p in (50, 90)}  # PHYSICS.md §6
    rng = np.random.default_rng(7)
    hits = {50: 0, 90: 0}
    for _ in range(TRIALS):
        e, n = rng.normal(0.0, sigma, 400), rng.normal(0.0, sigma, 400)
        ci = intervals.cep_intervals(e, n, (50, 90), LEVEL)
        for p in hits:
            hits[p] += int(ci[str(p)][0] <= truth[p] <= ci[str(p)][1])
    lo, hi = _coverage_bounds(TRIALS, LEVEL, conservative=True)
    assert all(lo <= h <= hi for h in hits.values()), hits


def test_cep_interval_brackets_the_estimate():
    rng = np.random.default_rng(3)
    e, n = rng.normal(0, 100, 1000), rng.normal(0, 50, 1000)
    est = cep(e, n, (50, 90))["cep_m"]
    ci = intervals.cep_intervals(e, n, (50, 90))
    for key in ("50", "90"):
        assert ci[key][0] <= est[key] <= ci[key][1]


def test_too_few_flights_leave_an_open_side():
    lo, hi = intervals.quantile_interval(np.arange(50.0), 0.99, LEVEL)
    assert np.isfinite(lo) and np.isnan(hi)


def test_flights_needed_match_wilks():
    # Wilks (1941): 59 flights bound the 95th percentile with 95 % confidence; 299 the 99th
    assert intervals.flights_for_quantile(0.95, 0.95) == 59
    assert intervals.flights_for_quantile(0.99, 0.95) == 299
    assert intervals.flights_for_quantile(0.95, 0.95, rank=2) == 93  # second largest (Wilks)
    n = intervals.flights_for_two_sided(0.99, 0.95)
    assert 0.99**n <= 0.025 < 0.99 ** (n - 1)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_std_interval_needs_five_values(n):
    # Bonett's trimmed mean takes 1 / (2 sqrt(n - 4)) of each tail: no interval below n = 5
    assert all(np.isnan(intervals.std_interval(np.arange(float(n)), 0.95)))
    lo, hi = intervals.std_interval(np.arange(5.0), 0.95)
    assert 0.0 < lo < np.std(np.arange(5.0), ddof=1) < hi
