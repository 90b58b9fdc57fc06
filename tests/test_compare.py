"""A measured apogee or flight log against a predicted batch."""

from __future__ import annotations

import types

import numpy as np
import pytest

from srtfs.analysis.compare import compare_apogee, compare_log, percentile_of
from srtfs.errors import InputError, RunError


def _results(apogee_m, apogee_time_s=None, time_s=None, mean_altitude_m=None):
    n = len(apogee_m)
    events = {"apogee_agl_m": np.asarray(apogee_m, float),
              "apogee_time_s": np.asarray(apogee_time_s if apogee_time_s is not None
                                          else np.full(n, 10.0), float)}
    history = {}
    if mean_altitude_m is not None:
        history["altitude_agl_m"] = {"mean": np.asarray(mean_altitude_m, float)}
    return types.SimpleNamespace(events=events, status=np.zeros(n, np.int8), history=history,
                                 time_s=np.asarray(time_s if time_s is not None else [], float))


def test_percentile_by_hand():
    # 10 values 1..10: 3.5 has 3 below → 30 %; 4 has 3 below and one tie → 35 %
    np.testing.assert_allclose(percentile_of(np.arange(1, 11), 3.5), 30.0)
    np.testing.assert_allclose(percentile_of(np.arange(1, 11), 4.0), 35.0)


def test_compare_apogee_normal_batch():
    rng = np.random.default_rng(5)
    predicted = rng.normal(2675.0, 48.0, 20_000)
    res = _results(predicted)
    # one standard deviation above the mean: the 84.13th percentile of a normal distribution
    out = compare_apogee(res, 2675.0 + 48.0)
    np.testing.assert_allclose(out["percentile"], 84.13, atol=1.0)
    assert out["within_2sigma"] is True
    np.testing.assert_allclose(out["predicted"]["mean"], predicted.mean(), rtol=1e-12)
    np.testing.assert_allclose(out["predicted"]["std"], predicted.std(ddof=1), rtol=1e-12)
    np.testing.assert_allclose(out["predicted"]["p2_5"], 2675.0 - 1.95996 * 48.0, atol=3.0)
    far = compare_apogee(res, 2675.0 + 2.5 * 48.0)
    assert far["within_2sigma"] is False
    np.testing.assert_allclose(far["percentile"], 99.38, atol=0.3)  # Φ(2.5) = 0.99379


def test_compare_apogee_takes_a_length_with_its_unit():
    res = _results(np.random.default_rng(5).normal(2675.0, 48.0, 2000))
    feet = compare_apogee(res, "8777 ft")  # 8777 ft = 2675.2296 m (0.3048 m a foot, exact)
    np.testing.assert_allclose(feet["measured"], 2675.2296, rtol=1e-12)
    assert feet["percentile"] == compare_apogee(res, 2675.2296)["percentile"]
    with pytest.raises(InputError, match="measured apogee"):
        compare_apogee(res, "8777 kg")
    with pytest.raises(InputError, match="measured apogee: expected a number of metres"):
        compare_apogee(res, [1.0])


def test_compare_without_successful_flight_is_a_run_error():
    res = _results([np.nan, np.nan])
    with pytest.raises(RunError):
        compare_apogee(res, 100.0)


def test_compare_log_on_real_flights(shared_data):
    formats = pytest.importorskip("srtfs.formats")
    if not hasattr(formats, "read_flight_log"):
        pytest.skip("srtfs.formats.read_flight_log is not available")
    for csv in sorted((shared_data / "flights").glob("*.csv")):
        log = formats.read_flight_log(csv)
        t, z = np.asarray(log.time_s, float), np.asarray(log.altitude_m, float)
        i = int(np.nanargmax(z))
        rng = np.random.default_rng(17)
        # predicted apogees normal about the log's maximum: the measurement sits at the median
        apogees = z[i] + rng.normal(0.0, 15.0, 4001)
        grid = np.arange(0.0, t.max() + 0.05, 0.05)
        res = _results(apogees, apogee_time_s=t[i] + rng.normal(0.0, 0.3, 4001), time_s=grid,
                       mean_altitude_m=np.interp(grid, t, z) + 2.0)
        out = compare_log(res, log)
        np.testing.assert_allclose(out["measured"], z[i], rtol=1e-12)
        np.testing.assert_allclose(out["percentile"], 50.0, atol=2.0)
        assert out["within_2sigma"] is True
        np.testing.assert_allclose(out["apogee_time_s"]["measured"], t[i], rtol=1e-12)
        np.testing.assert_allclose(out["apogee_time_s"]["percentile"], 50.0, atol=2.5)
        # the predicted mean history is the log itself shifted up 2 m: RMS difference 2 m
        np.testing.assert_allclose(out["altitude_rms_m"], 2.0, atol=0.05, err_msg=csv.name)
        assert out["rms_samples"] > 100
    # a measurement 3σ above the band is outside it
    out = compare_apogee(_results(rng.normal(1000.0, 10.0, 4001)), 1030.0)
    assert out["within_2sigma"] is False and out["percentile"] > 99.0


def test_a_log_without_its_apogee_is_refused_and_pad_time_is_noted():
    grid = np.arange(0.0, 30.0, 0.5)
    res = _results(np.full(50, 100.0) + np.arange(50), apogee_time_s=np.full(50, 10.0), time_s=grid,
                   mean_altitude_m=np.interp(grid, [0, 10, 30], [0, 100, 0]))
    climbing = types.SimpleNamespace(time_s=np.array([0.0, 1.0, 2.0]), altitude_m=np.array([0.0, 20.0, 35.0]),
                                     source="cut.csv")
    with pytest.raises(InputError, match=r"cut.csv: holds no apogee: its highest altitude, 35.0 m, is its last"):
        compare_log(res, climbing)
    t = np.arange(0.0, 20.0, 0.5)
    flown = np.interp(t, [0, 10, 20], [0, 100, 10])
    assert compare_log(res, types.SimpleNamespace(time_s=t, altitude_m=flown, source="ok.csv"))["notes"] == []
    waited = types.SimpleNamespace(time_s=t, altitude_m=np.interp(t, [0, 5, 15, 20], [0, 0.5, 100, 60]),
                                   source="pad.csv")  # 5 s on the pad first
    notes = compare_log(res, waited)["notes"]
    assert len(notes) == 1 and "stays within 2 m of its start for 5.5 s" in notes[0], notes


def test_a_decimal_comma_apogee_is_refused():
    from srtfs.cli.results import parse_length_m

    assert parse_length_m("8777 ft", "--apogee") == pytest.approx(2675.2296)
    for text in ("0,459 km", "459,0"):  # (0.0 m and 4590 m before)
        with pytest.raises(InputError, match="a decimal point, not a comma"):
            parse_length_m(text, "--apogee")
    for text, words in (("-5", r"expected more than 0 m \(a height above the pad\), got '-5'"),
                        ("0 ft", "expected more than 0 m"),
                        ("2.7kg", r"got '2.7kg' \(a mass\)")):
        with pytest.raises(InputError, match=words):
            parse_length_m(text, "--apogee")


def test_a_log_in_feet_under_a_bare_altitude_header_is_noted(tmp_path):
    # the rocket flew to 100 m (328 ft); an altimeter that logs feet under a bare "Altitude"
    # header is read as metres (nothing in the file says otherwise), 3.28 times the prediction
    from srtfs.formats import read_flight_log

    grid = np.arange(0.0, 30.0, 0.5)
    res = _results(np.full(50, 100.0) + np.linspace(-5, 5, 50), time_s=grid,
                   mean_altitude_m=np.interp(grid, [0, 10, 30], [0, 100, 0]))
    t = np.arange(0.0, 20.0, 0.5)
    feet = np.interp(t, [0, 10, 20], [0, 100, 10]) / 0.3048
    for header, noted in (("Time,Altitude", True), ("Time,Altitude (ft)", False), ("Time,Altitude (m)", False)):
        path = tmp_path / "log.csv"
        path.write_text(header + "\n" + "".join(f"{a:g},{b:.2f}\n" for a, b in zip(t, feet, strict=True)))
        notes = compare_log(res, read_flight_log(path))["notes"]
        assert any("names no unit and was read as metres" in n and "3.28 times" in n for n in notes) == noted, notes


def test_a_log_in_milliseconds_under_a_bare_time_header_is_noted(tmp_path):
    # an altimeter that logs milliseconds under a bare "Time" header is read as seconds: its
    # apogee comes 1000 times later than predicted, and its first 50 ms look like 50 s on the pad
    from srtfs.formats import read_flight_log

    grid = np.arange(0.0, 30.0, 0.5)
    res = _results(np.full(50, 100.0) + np.linspace(-5, 5, 50), apogee_time_s=np.full(50, 10.0), time_s=grid,
                   mean_altitude_m=np.interp(grid, [0, 10, 30], [0, 100, 0]))
    t = np.arange(0.0, 20.0, 0.05)
    z = np.interp(t, [0, 10, 20], [0, 100, 10])
    for header, factor, noted in (("Time,Altitude", 1000.0, True), ("Time (ms),Altitude", 1000.0, False),
                                  ("time_ms,alt_m", 1000.0, False), ("Time,Altitude", 1.0, False)):
        path = tmp_path / "log.csv"
        path.write_text(header + "\n" + "".join(f"{a * factor:.0f},{b:.2f}\n" if factor > 1 else f"{a:g},{b:.2f}\n"
                                                for a, b in zip(t, z, strict=True)))
        out = compare_log(res, read_flight_log(path))
        notes = out["notes"]
        assert any("names no unit and was read as seconds" in n and "1,000 times" in n for n in notes) == noted, notes
        assert not any("on the pad" in n for n in notes), notes
        if not noted:
            np.testing.assert_allclose(out["apogee_time_s"]["measured"], 10.0, atol=0.05)


def test_rows_repeating_a_time_count_once():
    # a logger export that writes each descent row three times, and one time with three
    # readings: each time is one sample (its readings' mean), not three
    grid = np.arange(0.0, 20.25, 0.5)
    t = np.arange(0.0, 20.0, 0.5)
    z = np.interp(t, [0, 10, 20], [0, 100, 10])
    # predicted mean: the log on the way up, 4 m above it after the apogee (t > 10 s)
    res = _results(np.full(50, 100.0) + np.linspace(-5, 5, 50), apogee_time_s=np.full(50, 10.0), time_s=grid,
                   mean_altitude_m=np.interp(grid, t, z) + np.where(grid > 10.0, 4.0, 0.0))
    times, heights = [], []
    for a, b in zip(t, z, strict=True):
        reps = [b - 1.0, b, b + 1.0] if a == 5.0 else [b] * (3 if a > 10.0 else 1)
        times += [a] * len(reps)
        heights += reps
    log = types.SimpleNamespace(time_s=np.array(times), altitude_m=np.array(heights), source="dup.csv")
    out = compare_log(res, log)
    # 21 samples at t <= 10 s differ by 0, 19 after by 4 m: RMS = 4 sqrt(19/40) m
    np.testing.assert_allclose(out["altitude_rms_m"], 4.0 * np.sqrt(19 / 40), rtol=1e-9)
    assert out["rms_samples"] == 40
    np.testing.assert_allclose((out["measured"], out["apogee_time_s"]["measured"]), (100.0, 10.0))
    assert any("40 rows repeat the time of the row before" in n for n in out["notes"]), out
    # a log cut short while climbing is refused even when its last row is written twice
    climbing = types.SimpleNamespace(time_s=np.array([0.0, 1.0, 2.0, 2.0]),
                                     altitude_m=np.array([0.0, 20.0, 35.0, 35.0]), source="cut.csv")
    with pytest.raises(InputError, match="holds no apogee"):
        compare_log(res, climbing)


def _sine_prediction():
    # a made-up flight: 100 m sin(pi t / 20 s) until it lands at 20 s; apogee 100 m at 10 s
    grid = np.arange(0.0, 30.0, 0.05)
    mean = np.where(grid <= 20.0, 100.0 * np.sin(np.pi * np.minimum(grid, 20.0) / 20.0), np.nan)
    rng = np.random.default_rng(11)
    return _results(100.0 + rng.normal(0.0, 5.0, 400), apogee_time_s=10.0 + rng.normal(0.0, 0.2, 400),
                    time_s=grid, mean_altitude_m=mean)


def test_a_log_with_time_on_the_pad_is_aligned_at_lift_off():
    # 60 s on the pad (barometer noise 0.3 m, one 4 m gust at 30 s), then the predicted flight
    res = _sine_prediction()
    rng = np.random.default_rng(4)
    pad_t = np.arange(0.0, 60.0, 0.1)
    pad_z = rng.normal(0.0, 0.3, pad_t.size)
    pad_z[300] = 4.0
    fly_t = np.arange(0.0, 20.0 + 1e-9, 0.1)
    log = types.SimpleNamespace(time_s=np.concatenate([pad_t, fly_t + 60.0]), source="pad.csv",
                                altitude_m=np.concatenate([pad_z, 100.0 * np.sin(np.pi * fly_t / 20.0)]))
    out = compare_log(res, log)
    np.testing.assert_allclose(out["apogee_time_s"]["measured"], 10.0, atol=0.05)
    np.testing.assert_allclose(out["time_shift_s"], -60.0, atol=0.05)
    assert out["apogee_time_s"]["within_2sigma"] is True
    assert out["altitude_rms_m"] < 0.2, out["altitude_rms_m"]
    assert 190 <= out["rms_samples"] <= 201, out["rms_samples"]  # the flight's rows, not the pad's
    assert len(out["notes"]) == 1 and "on the pad" in out["notes"][0] and "shifted by -60.0" in out["notes"][0], out
    # the same flight logged from lift-off is not moved
    trimmed = types.SimpleNamespace(time_s=fly_t, altitude_m=100.0 * np.sin(np.pi * fly_t / 20.0), source="ok.csv")
    out = compare_log(res, trimmed)
    assert out["time_shift_s"] == 0.0 and out["notes"] == []
    np.testing.assert_allclose(out["apogee_time_s"]["measured"], 10.0, atol=1e-9)


def test_real_logs_with_time_on_the_pad_prepended(shared_data, tmp_path):
    # the measured logs with 60 s of pad rows (their first altitude) written before them
    from srtfs.formats import read_flight_log

    for csv in sorted((shared_data / "flights").glob("*.csv")):
        log = read_flight_log(csv)
        t, z = np.asarray(log.time_s, float), np.asarray(log.altitude_m, float)
        i = int(np.argmax(z))
        rng = np.random.default_rng(17)
        grid = np.arange(0.0, t.max() + 0.05, 0.05)
        res = _results(z[i] + rng.normal(0.0, 15.0, 4001), apogee_time_s=t[i] + rng.normal(0.0, 0.3, 4001),
                       time_s=grid, mean_altitude_m=np.interp(grid, t, z) + 2.0)
        trimmed = compare_log(res, log)
        pad = np.arange(0.0, 60.0, 0.1)
        path = tmp_path / csv.name
        path.write_text("Time (s),Altitude (m)\n" + "".join(
            f"{a:.5f},{b:.5f}\n" for a, b in zip(np.concatenate([pad, t + 60.0]),
                                                 np.concatenate([np.full(pad.size, z[0]), z]), strict=True)))
        out = compare_log(res, read_flight_log(path))
        np.testing.assert_allclose(out["apogee_time_s"]["measured"], t[i], atol=0.02, err_msg=csv.name)
        np.testing.assert_allclose(out["altitude_rms_m"], trimmed["altitude_rms_m"], atol=0.1, err_msg=csv.name)
        assert abs(out["rms_samples"] - trimmed["rms_samples"]) <= 2, (csv.name, out["rms_samples"])
        np.testing.assert_allclose(out["measured"], trimmed["measured"], atol=1e-4)  # (written to 5 decimals)


def test_an_altos_export_against_a_prediction():
    # the synthetic AltOS fixture: 2 s of pad rows at negative times, boost at t = 0, apogee
    # 342.94 m at 9.10 s of boost; against a prediction of the same profile its clock is kept
    import pathlib

    from srtfs.formats import read_flight_log

    log = read_flight_log(pathlib.Path(__file__).parent / "data" / "altos_export_synthetic.csv")
    grid = np.arange(0.0, 30.0, 0.05)
    coast = np.clip(grid - 1.5, 0.0, None)
    up = np.where(grid <= 1.5, 25.0 * grid**2, 56.25 + 75.0 * coast - 4.905 * coast**2)
    mean = np.where(grid <= 9.1, up, np.clip(343.0 - 20.0 * (grid - 9.1), 0.0, None))
    rng = np.random.default_rng(2)
    res = _results(343.0 + rng.normal(0.0, 10.0, 400), apogee_time_s=9.1 + rng.normal(0.0, 0.2, 400),
                   time_s=grid, mean_altitude_m=mean)
    out = compare_log(res, log)
    np.testing.assert_allclose((out["measured"], out["apogee_time_s"]["measured"]), (342.94, 9.10), atol=0.06)
    np.testing.assert_allclose(out["time_shift_s"], 0.0, atol=0.06)
    assert out["altitude_rms_m"] < 1.0, out


def test_a_log_timed_from_its_boost_keeps_its_clock_and_says_nothing_of_a_shift(tmp_path):
    # an AltOS export (time 0 at boost, pad rows before it) lifts off 2 m up at 0.28 s: against a
    # prediction lifting off within milliseconds of it, the note said "shifted by +0.00 s"
    import pathlib

    from srtfs.formats import read_flight_log

    log = read_flight_log(pathlib.Path(__file__).parent / "data" / "altos_export_synthetic.csv")
    grid = np.arange(0.0, 30.0, 0.01)
    liftoff = 0.2828  # where the log passes 2 m over its pad level (its rows at 0.25 s and 0.30 s)
    mean = np.where(grid < liftoff, 2.0 * grid / liftoff, 2.0 + 40.0 * (grid - liftoff))
    res = _results(np.full(50, 343.0), apogee_time_s=np.full(50, 9.1), time_s=grid, mean_altitude_m=mean)
    out = compare_log(res, log)
    assert out["time_shift_s"] == 0.0
    assert not any("shifted" in n for n in out["notes"]), out["notes"]
