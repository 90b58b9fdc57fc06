"""Dispersions drawn once per flight: moments, bounds, defaults, store records, batch invariance.

Expected moments are the distributions' textbook formulas (Johnson, Kotz & Balakrishnan,
"Continuous Univariate Distributions", vol. 1 (1994) ch. 13 for the normal and truncated normal,
vol. 2 (1995) ch. 26 for the uniform and triangular), never our own output. Tolerances are
5 standard errors, two-sided: SE(mean) = σ/√N and SE(std) = σ √((κ − 1)/N) / 2 with κ the
kurtosis (normal 3, uniform 9/5, triangular 12/5; 3 bounds a truncated normal's from above).
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats
from scipy.special import ndtr

import srtfs
from srtfs.config import load_config_text
from srtfs.core import rng
from srtfs.flight import build_params
from srtfs.montecarlo import dispersions

SMALL = pathlib.Path(__file__).parent / "data" / "small.yaml"
EXAMPLE = pathlib.Path(__file__).parents[1] / "configs" / "example.yaml"
N = 5000
K_SE = 5.0
SEED = 11


def config(dispersions_: dict, base: pathlib.Path = SMALL, **simulation):
    data = yaml.safe_load(base.read_text())
    data["uncertainty"] = {"dispersions": dispersions_}
    data["simulation"].update(simulation)
    return load_config_text(yaml.safe_dump(data), base_dir=base.parent, source_name=str(base))


def draws(dispersions_: dict, n: int = N, seed: int = SEED, base: pathlib.Path = SMALL):
    cfg = config(dispersions_, base)
    return dispersions.sample(cfg, rng.flight_keys(seed, np.arange(n)))


def check_moments(x: np.ndarray, mean: float, std: float, kurtosis: float) -> None:
    n = x.size
    np.testing.assert_allclose(x.mean(), mean, rtol=0, atol=K_SE * std / np.sqrt(n))
    se_std = std * np.sqrt((kurtosis - 1.0) / n) / 2.0
    np.testing.assert_allclose(x.std(ddof=1), std, rtol=0, atol=K_SE * se_std)


def test_normal_mean_defaults_to_nominal():
    x = draws({"rocket.dry_mass": {"distribution": "normal", "sigma": "20 g"}})["rocket.dry_mass"]
    check_moments(x, 0.9, 0.02, 3.0)  # small.yaml: dry_mass 0.9 kg


def test_normal_with_mean_and_units():
    x = draws({"launch.elevation": {"distribution": "normal", "mean": "80 deg", "sigma": "0.5 deg"}})
    check_moments(x["launch.elevation"], 80.0, 0.5, 3.0)


def test_uniform_low_high_within_bounds():
    x = draws({"wind.speed": {"distribution": "uniform", "low": "2 m/s", "high": "8 m/s"}})["wind.speed"]
    assert x.min() >= 2.0 and x.max() <= 8.0
    check_moments(x, 5.0, 6.0 / np.sqrt(12.0), 9.0 / 5.0)


def test_uniform_half_width_about_nominal():
    x = draws({"wind.speed": {"distribution": "uniform", "half_width": "1 m/s"}})["wind.speed"]
    assert x.min() >= 2.0 and x.max() <= 4.0  # nominal 3 m/s
    check_moments(x, 3.0, 2.0 / np.sqrt(12.0), 9.0 / 5.0)


def test_uniform_percent_of_nominal():
    x = draws({"rocket.dry_mass": {"distribution": "uniform", "half_width": "10 %"}})["rocket.dry_mass"]
    assert x.min() >= 0.81 and x.max() <= 0.99  # 0.9 kg ± 10 %
    check_moments(x, 0.9, 0.18 / np.sqrt(12.0), 9.0 / 5.0)


def test_percent_sigma_of_nominal():
    x = draws({"rocket.dry_mass": {"distribution": "normal", "sigma": "2 %"}})["rocket.dry_mass"]
    check_moments(x, 0.9, 0.018, 3.0)


@pytest.mark.parametrize("low, high, mode", [(0.8, 1.2, 0.9), (0.8, 1.0, 0.8), (0.85, 1.0, 0.9)])
def test_triangular(low, high, mode):
    spec = {"distribution": "triangular", "low": low, "high": high}
    if mode != 0.9:
        spec["mode"] = mode  # else the mode defaults to the nominal 0.9 kg
    x = draws({"rocket.dry_mass": spec})["rocket.dry_mass"]
    assert x.min() >= low and x.max() <= high
    mean = (low + high + mode) / 3.0
    var = (low**2 + high**2 + mode**2 - low * high - low * mode - high * mode) / 18.0
    check_moments(x, mean, np.sqrt(var), 12.0 / 5.0)


def test_triangular_half_width():
    x = draws({"wind.speed": {"distribution": "triangular", "half_width": "1 m/s"}})["wind.speed"]
    assert x.min() >= 2.0 and x.max() <= 4.0
    check_moments(x, 3.0, np.sqrt(1.0 / 6.0), 12.0 / 5.0)  # symmetric: var = hw²/6


def truncated_moments(mu, sigma, low, high):
    """Mean and std of N(mu, sigma) truncated to [low, high] (Johnson, Kotz & Balakrishnan ch. 13)."""
    a, b = (low - mu) / sigma, (high - mu) / sigma
    pdf = lambda z: np.exp(-0.5 * z * z) / np.sqrt(2.0 * np.pi)  # noqa: E731
    z = ndtr(b) - ndtr(a)
    shift = (pdf(a) - pdf(b)) / z
    var = sigma**2 * (1.0 + (a * pdf(a) - b * pdf(b)) / z - shift**2)
    return mu + sigma * shift, np.sqrt(var)


@pytest.mark.parametrize("mean, low, high", [(None, 0.88, 0.94), (0.9, 0.895, 0.96), (0.9, 0.8, 1.0)])
def test_truncated_normal(mean, low, high):
    spec = {"distribution": "truncated_normal", "sigma": 0.02, "low": low, "high": high}
    if mean is not None:
        spec["mean"] = mean
    x = draws({"rocket.dry_mass": spec})["rocket.dry_mass"]
    assert x.min() >= low and x.max() <= high
    m, s = truncated_moments(0.9, 0.02, low, high)
    check_moments(x, m, s, 3.0)


def test_choice_equally_likely():
    values = [80.0, 90.0, 100.0]
    x = draws({"launch.azimuth": {"distribution": "choice", "values": ["80 deg", 90, "100 deg"]}})
    x = x["launch.azimuth"]
    assert set(np.unique(x)) == set(values)
    counts = np.array([np.sum(x == v) for v in values])
    assert stats.chisquare(counts).pvalue > 1e-3
    v = np.array(values)
    mu4 = np.mean((v - v.mean()) ** 4)
    check_moments(x, v.mean(), v.std(), mu4 / v.var() ** 2)


def test_recovery_device_by_name():
    spec = {"recovery.main.cd_area": {"distribution": "uniform", "half_width": "10 %"}}
    cfg = config(spec, EXAMPLE)
    x = dispersions.sample(cfg, rng.flight_keys(SEED, np.arange(N)))["recovery.main.cd_area"]
    assert x.min() >= 8.1 and x.max() <= 9.9  # example.yaml: main 9 m² ± 10 %
    check_moments(x, 9.0, 1.8 / np.sqrt(12.0), 9.0 / 5.0)
    p = build_params(cfg, 50, {"recovery.main.cd_area": x[:50]})
    main = [d.name for d in cfg.recovery].index("main")
    np.testing.assert_array_equal(p.cd_area_m2[main], x[:50])
    np.testing.assert_array_equal(p.cd_area_m2[1 - main], 0.6)  # the drogue keeps its nominal


def test_values_recorded_in_store(tmp_path):
    spec = {"rocket.dry_mass": {"distribution": "normal", "sigma": 0.02},
            "recovery.drogue.cd_area": {"distribution": "uniform", "half_width": "10 %"}}
    cfg = config(spec, flights=12, chunk_size=6)
    out = srtfs.run(cfg, tmp_path / "d.h5", workers=1)
    res = srtfs.open_results(out)
    expected = dispersions.sample(cfg, rng.flight_keys(cfg.simulation.seed, np.arange(12)))
    assert set(res.params) == set(expected)
    for path, values in expected.items():
        np.testing.assert_array_equal(res.params[path], values)
    import h5py

    with h5py.File(out, "r") as f:
        assert f["params/rocket.dry_mass"].attrs["units"] == "kg"
        assert f["params/recovery.drogue.cd_area"].attrs["units"] == "m^2"


def test_same_values_whatever_the_batch():
    spec = {"rocket.dry_mass": {"distribution": "normal", "sigma": 0.02},
            "wind.speed": {"distribution": "uniform", "low": 1, "high": 5}}
    small, big = draws(spec, n=100), draws(spec, n=1000)
    for path in spec:
        np.testing.assert_array_equal(small[path], big[path][:100])


@settings(max_examples=25, deadline=None)
@given(start=st.integers(0, 10**6), size=st.integers(1, 40), seed=st.integers(0, 2**32))
def test_flight_draws_depend_only_on_seed_and_index(start, size, seed):
    flights = np.arange(start, start + size)
    alone = rng.uniforms(rng.flight_keys(seed, flights[-1:]), 12345, 0)
    batch = rng.uniforms(rng.flight_keys(seed, flights), 12345, 0)
    assert batch[-1] == alone[0]


def test_flight_keys_are_seedsequence_spawns():
    # SeedSequence(seed).spawn(n)[i] is the stream numpy documents for parallel work
    children = np.random.SeedSequence(5).spawn(4)
    want = [c.generate_state(1, np.uint64)[0] for c in children]
    np.testing.assert_array_equal(rng.flight_keys(5, np.arange(4)), want)


def test_uniforms_are_uniform_and_independent_between_paths():
    keys = rng.flight_keys(SEED, np.arange(N))
    paths = ["rocket.dry_mass", "wind.speed", "launch.elevation", "recovery.main.cd_area"]
    u = np.array([dispersions._uniforms(keys, p) for p in paths])
    assert u.min() > 0.0 and u.max() < 1.0
    for row in u:
        assert stats.kstest(row, "uniform").pvalue > 1e-3
    corr = np.corrcoef(u)[np.triu_indices(len(paths), 1)]
    np.testing.assert_allclose(corr, 0.0, atol=K_SE / np.sqrt(N))
    # and between neighbouring flights (flight i vs i + 1)
    np.testing.assert_allclose(np.corrcoef(u[0, :-1], u[0, 1:])[0, 1], 0.0, atol=K_SE / np.sqrt(N))


@pytest.mark.parametrize("wind", [{"profile": "table", "table": [[0, 5, 270], [3000, 10, 270]]},
                                  {"levels": {"table": [[0, 4, 250, 0.1], [3000, 12, 270, 0.1]]}}])
def test_a_wind_key_the_wind_source_leaves_unused_gets_a_note(wind):
    data = yaml.safe_load(SMALL.read_text())
    data["wind"] = wind
    data["uncertainty"] = {"dispersions": {"wind.speed": {"distribution": "uniform", "low": 0, "high": 20}},
                           "noise": {"wind.direction": {"process": "gaussian", "sigma": "5 deg"}}}
    cfg = load_config_text(yaml.safe_dump(data), base_dir=SMALL.parent, source_name=str(SMALL))
    inert = [n for n in cfg.notes if "changes no flight" in n]
    assert [n.split(" changes")[0] for n in inert] == ["uncertainty.dispersions.wind.speed",
                                                       "uncertainty.noise.wind.direction"], cfg.notes
    source = "wind.levels" if "levels" in wind else "wind.table (profile: table)"
    assert all(f"the winds come from {source}, not wind." in n for n in inert)
    # the same draws under the power law act on the wind: no note
    data["wind"] = {"speed": "5 m/s", "direction": "270 deg"}
    cfg = load_config_text(yaml.safe_dump(data), base_dir=SMALL.parent, source_name=str(SMALL))
    assert not [n for n in cfg.notes if "changes no flight" in n]


def test_an_azimuth_dispersion_wraps_past_north():
    # 359° ± 2°: draws past 360° point where they minus 360° do (it was refused, and optimize
    # crashed on a candidate between 350° and 360°)
    data = yaml.safe_load(SMALL.read_text())
    data.pop("uncertainty", None)
    data["wind"] = {"speed": "4 m/s", "direction": "200 deg", "profile": "constant"}
    data["launch"]["azimuth"] = "359 deg"
    data["uncertainty"] = {"dispersions": {"launch.azimuth": {"distribution": "choice", "values": [361.0]}}}
    wrapped = load_config_text(yaml.safe_dump(data), base_dir=SMALL.parent, source_name=str(SMALL))
    data["launch"]["azimuth"] = "1 deg"
    data.pop("uncertainty")
    plain = load_config_text(yaml.safe_dump(data), base_dir=SMALL.parent, source_name=str(SMALL))
    a, b = (srtfs.simulate(c, flights=1, seed=3).events for c in (wrapped, plain))
    for name in ("apogee_agl_m", "landing_east_m", "landing_north_m"):
        np.testing.assert_allclose(a[name], b[name], rtol=1e-9, atol=1e-6, err_msg=name)
