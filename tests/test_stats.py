"""Event statistics and history envelopes, checked against numpy's own estimators."""

from __future__ import annotations

import types

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from srtfs.analysis.stats import (
    MAIN_EVENTS,
    event_statistics,
    failure_breakdown,
    history_envelope,
    no_spread,
    summary,
)
from srtfs.errors import InputError


def _fake_results(n=400, seed=11):
    rng = np.random.default_rng(seed)
    status = np.zeros(n, np.int8)
    status[::50] = 2  # never left the rail
    status[-3:] = -1  # not flown yet
    events = {
        "apogee_agl_m": rng.normal(2600.0, 50.0, n),
        "apogee_time_s": rng.normal(24.0, 0.5, n),
        "max_speed_mps": rng.normal(300.0, 5.0, n),
        "max_mach": rng.normal(0.9, 0.02, n),
        "max_acceleration_mps2": rng.normal(120.0, 3.0, n),
        "rail_exit_speed_mps": rng.normal(30.0, 1.0, n),
        "burnout_time_s": rng.normal(5.4, 0.05, n),
        "landing_time_s": rng.normal(180.0, 5.0, n),
        "landing_east_m": rng.normal(300.0, 80.0, n),
        "landing_north_m": rng.normal(-50.0, 40.0, n),
        "max_dynamic_pressure_pa": rng.normal(5e4, 1e3, n),
        "main_time_s": np.full(n, np.nan),  # no main chute on this rocket
    }
    for name in events:
        events[name][status != 0] = np.nan
    return types.SimpleNamespace(events=events, status=status)


def test_summary_equals_numpy():
    x = np.random.default_rng(1).gamma(3.0, 2.0, 1001)
    x_nan = np.append(x, [np.nan, np.inf])
    s = summary(x_nan)
    np.testing.assert_allclose(
        [s["mean"], s["std"], s["min"], s["max"], s["p2_5"], s["p50"], s["p97_5"]],
        [np.mean(x), np.std(x, ddof=1), np.min(x), np.max(x), *np.percentile(x, [2.5, 50, 97.5])],
        rtol=1e-12,
    )
    assert s["count"] == 1001


def test_summary_degenerate():
    empty = summary([np.nan])
    assert empty["count"] == 0 and np.isnan(empty["mean"])
    one = summary([5.0])
    assert one["mean"] == 5.0 and one["p97_5"] == 5.0 and np.isnan(one["std"])


@settings(max_examples=50, deadline=None)
@given(arrays(np.float64, st.integers(2, 60), elements=st.floats(-1e6, 1e6)))
def test_summary_orders_its_quantiles(x):
    s = summary(x)
    tol = 1e-9 * (1 + np.abs(x).max())
    assert s["min"] - tol <= s["p2_5"] <= s["p50"] + tol
    assert s["p50"] <= s["p97_5"] + tol <= s["max"] + 2 * tol
    assert s["min"] - tol <= s["mean"] <= s["max"] + tol


def test_event_statistics_over_successful_flights():
    res = _fake_results()
    out = event_statistics(res)
    ok = res.status == 0
    assert out["flights"] == 400
    assert out["succeeded"] == int(ok.sum()) == 389
    assert out["failed"] == 8 and out["not_flown"] == 3
    assert list(out["events"])[: len(MAIN_EVENTS)] == list(MAIN_EVENTS)
    assert "max_dynamic_pressure_pa" in out["events"] and "main_time_s" not in out["events"]
    for name in ("apogee_agl_m", "max_mach", "landing_time_s"):
        x = res.events[name][ok]
        s = out["events"][name]
        np.testing.assert_allclose([s["mean"], s["std"], s["p50"]],
                                   [x.mean(), x.std(ddof=1), np.median(x)], rtol=1e-12)
    d = np.hypot(res.events["landing_east_m"][ok], res.events["landing_north_m"][ok])
    np.testing.assert_allclose(out["events"]["landing_distance_m"]["max"], d.max(), rtol=1e-12)


def test_complete_store_has_no_not_flown_key():
    res = _fake_results()
    res.status[res.status < 0] = 0
    assert "not_flown" not in event_statistics(res)


def test_failure_breakdown_names_the_reasons():
    assert failure_breakdown(_fake_results()) == {"never left the rail": 8}


def test_history_envelope_and_unknown_variable():
    t = np.arange(5) * 0.1
    hist = {"altitude_agl_m": {k: np.arange(5.0) + i for i, k in
                               enumerate(("mean", "std", "min", "max", "count"))}}
    res = types.SimpleNamespace(history=hist, time_s=t)
    env = history_envelope(res, "altitude_agl_m")
    np.testing.assert_array_equal(env["time_s"], t)
    np.testing.assert_array_equal(env["max"], np.arange(5.0) + 3)
    with pytest.raises(InputError, match="altitude_agl_m"):
        history_envelope(res, "altitude_m")


@pytest.mark.parametrize("value", [10.35, 1.1, -106.97, 0.0, 177918.4])
def test_constant_sample_has_its_value_as_mean_and_no_spread(value):
    from srtfs.analysis.intervals import event_intervals
    from srtfs.render.tables import fmt

    x = np.full(100, value)  # numpy's summed mean of it is an ulp or so off (but for 0)
    s = summary(np.append(x, np.nan))
    assert s["mean"] == value and s["std"] == 0.0 and s["min"] == s["max"] == value
    assert fmt(s["mean"]) == fmt(s["min"]) == fmt(s["max"])  # never "mean 10.3 ... min 10.4"
    ci = event_intervals(x, 0.95)
    assert ci["mean"] == [value, value] and ci["std"] == [0.0, 0.0]
    assert no_spread(x) and no_spread(x * (1 + 1e-15))
    assert not no_spread(x + np.arange(100) * 1e-9 * max(1.0, abs(value)))
    assert not no_spread([np.nan])
    # a value that is 0 in every flight but for round-off (a landing north of a flight with no cross wind)
    assert no_spread([1.1e-13, -0.9e-13, 2e-14]) and not no_spread([0.0, 2e-9])


def test_mean_of_a_sample_stays_within_min_and_max():
    x = np.full(100, 10.35)
    assert x.mean() < 10.35 and x.std(ddof=1) > 0  # the summation round-off guarded against
    s = summary(x)
    assert s["min"] <= s["mean"] <= s["max"] and s["std"] == 0.0


def _stats_text(stats, ci: bool = False) -> str:
    from rich.console import Console

    from srtfs.render.sensitivity import stats_ci_table
    from srtfs.render.tables import stats_table

    console = Console(width=80, record=True, file=open("/dev/null", "w"))  # noqa: SIM115
    console.print(stats_ci_table(stats) if ci else stats_table(stats))
    console.file.close()
    return console.export_text()


def _wide_stats():
    """Statistics like a two-stage store's: max q of 178 kPa, long names, lat/lon."""
    rng = np.random.default_rng(3)
    events = {
        "apogee_agl_m": rng.normal(9968.8, 40.0, 30),
        "rail_exit_speed_mps": rng.normal(32.3, 0.1, 30),
        "max_dynamic_pressure_pa": rng.normal(177918.4, 180.0, 30),
        "landing_east_m": rng.normal(-3749.8, 1000.0, 30),
        "landing_latitude_deg": rng.normal(32.989382, 0.005, 30),
        "landing_longitude_deg": rng.normal(-106.929879, 0.01, 30),
        "separation_time_s": np.full(30, 4.9),
    }
    from srtfs.analysis.intervals import event_intervals

    out = {"flights": 30, "succeeded": 30, "failed": 0, "events": {}}
    for name, x in events.items():
        out["events"][name] = {**summary(x), "ci": event_intervals(x, 0.95)}
    return out


@pytest.mark.parametrize("ci", [False, True])
def test_stats_tables_never_cut_a_number_at_80_columns(ci):
    stats = _wide_stats()
    text = _stats_text(stats, ci)
    assert "…" not in text
    assert max(len(line) for line in text.splitlines()) <= 80
    lat, q = stats["events"]["landing_latitude_deg"], stats["events"]["max_dynamic_pressure_pa"]
    if ci:
        for lo, hi in (lat["ci"]["mean"], q["ci"]["p50"]):
            assert f"{lo:.6f}" in text or f"{lo:.0f}" in text
            assert f"{hi:.6f}" in text or f"{hi:.0f}" in text
    else:
        assert f"{lat['mean']:.6f}" in text and f"{lat['std']:.6f}" in text  # 6 decimals
        assert f"{q['max']:.0f}" in text and f"{q['mean']:.0f}" in text
    assert "rail exit" in text and "(m/s)" in text
