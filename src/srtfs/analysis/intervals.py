"""Confidence intervals on the statistics srtfs prints (docs/sensitivity.md, "How sure").

* Percentiles and CEP radii: distribution-free order-statistic intervals. The interval
  [X_(l), X_(u)] of the sorted sample holds the true p-quantile with probability
  F(u-1) - F(l-1), F the Binomial(n, p) CDF; l and u are the binomial α/2 and 1-α/2 points,
  so the coverage is at least the level whatever the distribution (Hahn & Meeker 1991 §5.2;
  the same binomial argument gives Hanson & Beard's flight counts, NASA/TP-2010-216447). No
  resampling: exact, reproducible, and cheap enough to run after every chunk of a ``--until``
  run. CEP radii are measured about the estimated mean point; its uncertainty is O(1/n) of
  the radius and is neglected (the coverage tests check that this is harmless).
* Mean: Student's t interval (the central limit theorem; the tests check its coverage).
* Standard deviation: Bonett's (2006) interval on ln σ² with the sample kurtosis, which keeps
  its coverage for non-normal data where the chi-square interval does not.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import stats as sps

NAN_PAIR = (float("nan"), float("nan"))
SUMMARY_QUANTILES = {"p2_5": 0.025, "p50": 0.5, "p97_5": 0.975}


def _finite(values) -> np.ndarray:
    x = np.asarray(values, float).ravel()
    return x[np.isfinite(x)]


def check_level(level: float, name: str = "--ci") -> float:
    """A confidence level as a fraction: 95 → 0.95 (percent when above 1); a text may carry a
    percent sign (``"95 %"``); ``name`` is the option or argument an error names."""
    from srtfs.errors import InputError

    expected = f"{name}: expected a confidence level between 50 and 100 %"
    try:
        if isinstance(level, str):
            from srtfs.config.units import parse_option

            value = parse_option(level, "", name)
        else:
            value = float(level)
    except InputError as exc:  # a unit of another kind ("95 deg"): named
        kind = str(exc).rpartition("(")[2].rstrip(")")
        raise InputError(f"{expected}, got {level!r} ({kind})") from None
    except (TypeError, ValueError):
        raise InputError(f"{expected}, got {level!r}") from None
    value = round(value / 100.0 if value > 1.0 else value, 12)  # ("95 %": 0.95, not 0.9500000000000001)
    if not 0.5 <= value < 1.0:  # (NaN fails it too)
        raise InputError(f"{expected}, got {level!r}")
    return value


def mean_interval(values, level: float = 0.95) -> tuple[float, float]:
    x = _finite(values)
    if x.size < 2:
        return NAN_PAIR
    if x.min() == x.max():  # a constant: no uncertainty (a summed mean is a few ulps off)
        return float(x[0]), float(x[0])
    half = sps.t.ppf(0.5 + level / 2.0, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size)
    return float(x.mean() - half), float(x.mean() + half)


def std_interval(values, level: float = 0.95) -> tuple[float, float]:
    """Bonett (2006), "Approximate confidence interval for standard deviation of nonnormal
    distributions", Comput. Stat. Data Anal. 50: 775-782 (trimmed-mean kurtosis estimate)."""
    x = _finite(values)
    n = x.size
    if n < 5:  # the kurtosis estimate trims 1 / (2 sqrt(n - 4)) of each tail
        return NAN_PAIR
    s2 = x.var(ddof=1)
    if s2 <= 0.0 or x.min() == x.max():
        return 0.0, 0.0
    z = sps.norm.ppf(0.5 + level / 2.0)
    trim = sps.trim_mean(x, 1.0 / (2.0 * math.sqrt(n - 4)))
    kurt = n * np.sum((x - trim) ** 4) / np.sum((x - x.mean()) ** 2) ** 2
    c = n / (n - z)
    se = c * math.sqrt(max(kurt - (n - 3.0) / n, 0.0) / (n - 1.0))
    lo, hi = math.log(c * s2) - z * se, math.log(c * s2) + z * se
    return float(math.sqrt(math.exp(lo))), float(math.sqrt(math.exp(hi)))


def order_ranks(n: int, q: float, level: float) -> tuple[int, int]:
    """1-based ranks (l, u) of the order-statistic interval; 0 or n+1 where none exists."""
    alpha = 1.0 - level
    lower = int(sps.binom.ppf(alpha / 2.0, n, q))  # F(lower - 1) < α/2
    upper = int(sps.binom.ppf(1.0 - alpha / 2.0, n, q)) + 1  # F(upper - 1) ≥ 1 - α/2
    return lower, upper


def quantile_interval(values, q: float, level: float = 0.95, sorted_values=None) -> tuple[float, float]:
    """Distribution-free interval on the q-quantile; NaN on a side the sample cannot bound."""
    xs = np.sort(_finite(values)) if sorted_values is None else sorted_values
    n = xs.size
    if n == 0:
        return NAN_PAIR
    lower, upper = order_ranks(n, q, level)
    lo = float(xs[lower - 1]) if lower >= 1 else float("nan")
    hi = float(xs[upper - 1]) if upper <= n else float("nan")
    return lo, hi


def event_intervals(values, level: float = 0.95) -> dict:
    """The ``"ci"`` entry of ``srtfs stats --json --ci``: mean, std and the summary quantiles."""
    level = check_level(level, "level")
    x = _finite(values)
    xs = np.sort(x)
    out = {"level": level, "mean": list(mean_interval(x, level)), "std": list(std_interval(x, level))}
    for key, q in SUMMARY_QUANTILES.items():
        out[key] = list(quantile_interval(x, q, level, sorted_values=xs))
    return out


def cep_intervals(east_m, north_m, levels: Sequence[float], level: float = 0.95) -> dict:
    """``"cep_ci_m"`` of ``srtfs cep --json --ci``: {level key: [lo, hi]} of each CEP radius."""
    from srtfs.analysis.cep import check_levels, level_key

    levels = check_levels(levels)  # (one level alone too, or "50,90")
    level = check_level(level, "level")
    east, north = np.asarray(east_m, float), np.asarray(north_m, float)
    keep = np.isfinite(east) & np.isfinite(north)
    east, north = east[keep], north[keep]
    radius = np.sort(np.hypot(east - east.mean(), north - north.mean())) if east.size else east
    return {level_key(p): list(quantile_interval(radius, p / 100.0, level, sorted_values=radius))
            for p in levels}


def flights_for_quantile(p: float, confidence: float, rank: int = 1) -> int:
    """Fewest flights for which the ``rank``-th largest value bounds the p-quantile from above
    with the given confidence: 1 - BinomCDF(rank - 1; n, 1 - p) ≥ confidence (Wilks 1941;
    Hanson & Beard 2010). rank 1 (the largest flight): n ≥ ln(1 - confidence) / ln p."""
    n = max(rank, int(math.floor(math.log(1.0 - confidence) / math.log(p))))
    while sps.binom.sf(rank - 1, n, 1.0 - p) < confidence:
        n += 1
    return n


def flights_for_two_sided(p: float, level: float) -> int:
    """Fewest flights for which the order-statistic interval on the p-quantile exists on both
    sides (a finite lower and upper bound) at the given level."""
    # both ends exist once max(p, 1-p)^n ≤ α/2 (no flight, or every flight, below the quantile)
    n = max(2, int(math.floor(math.log((1.0 - level) / 2.0) / math.log(max(p, 1.0 - p)))))
    while True:
        lower, upper = order_ranks(n, p, level)
        if lower >= 1 and upper <= n:
            return n
        n += 1
