"""Flight logs (altimeter CSV) and upper-air soundings (UWyo TEXT:LIST, CSV)."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from srtfs.errors import FormatError
from srtfs.formats import read_flight_log, read_sounding

FOOT_M = 0.3048  # exact (1959 international yard and pound agreement)
KNOT_MPS = 1852.0 / 3600.0  # exact (international nautical mile, 1929)

# --- the real flight logs -------------------------------------------------------------------------


def test_bella_lui(shared_data):
    log = read_flight_log(shared_data / "flights" / "bella_lui_2020_flight_data.csv")
    # PHYSICS.md section 7: apogee 458.97 m AGL
    np.testing.assert_allclose(log.altitude_m.max(), 458.97, atol=1.0)
    # the time column is "time aprox (s)" (not "time(not s)"): first rows 0.00, 0.06 s
    np.testing.assert_allclose(log.time_s[:2], [0.0, 0.06])
    assert "v (m/s)" in log.columns and "z (m)" not in log.columns
    # max vertical speed 90.0 m/s (PHYSICS.md section 7), from the v column
    np.testing.assert_allclose(log.columns["v (m/s)"].max(), 90.0, atol=1.0)
    assert log.time_s.shape == log.altitude_m.shape == log.columns["v (m/s)"].shape


def test_ndrt(shared_data):
    log = read_flight_log(shared_data / "flights" / "ndrt_2020_flight_data.csv")
    # PHYSICS.md section 7: the log's maximum is 4332 ft = 1320.4 m AGL
    np.testing.assert_allclose(log.altitude_m.max(), 1320.4, atol=2.0)
    # "Time (s)" chosen over "Time-Axial Accel (Gs)"; its first value is 0.04375 s
    np.testing.assert_allclose(log.time_s[0], 0.04375)
    assert not any("bILBA" in k for k in log.columns)  # b0000-style cells are not numbers
    assert "Axial Accel (Gs)" in log.columns


# --- logs written here ------------------------------------------------------------------------------


def _log(tmp_path, text, name="log.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_feet_and_skipped_rows(tmp_path):
    path = _log(
        tmp_path,
        "Time (sec),Altitude (ft),flags\n0,0,a\n1,1000,b\n2,,c\n3,nan,d\nx,5,e\n4,2000,f\n",
    )
    log = read_flight_log(path)
    np.testing.assert_allclose(log.time_s, [0, 1, 4])
    np.testing.assert_allclose(log.altitude_m, [0.0, 304.8, 609.6], rtol=1e-12)
    assert log.columns == {}


def test_bare_names_and_explicit_columns(tmp_path):
    path = _log(tmp_path, "t, h, baro alt (m)\n0, 1, 10\n0.5, 2, 20\n")
    log = read_flight_log(path)
    np.testing.assert_allclose(log.altitude_m, [10, 20])  # the first "alt" header wins over "h"
    log = read_flight_log(path, time_column="T", altitude_column="h")
    np.testing.assert_allclose(log.altitude_m, [1, 2])
    np.testing.assert_allclose(log.columns["baro alt (m)"], [10, 20])
    with pytest.raises(FormatError, match="no column 'alt'"):
        read_flight_log(path, altitude_column="alt")


def test_milliseconds(tmp_path):
    log = read_flight_log(_log(tmp_path, "time (ms);z (m)\n0;0\n500;12\n"))
    np.testing.assert_allclose(log.time_s, [0.0, 0.5])


def test_no_altitude_column_lists_header(tmp_path):
    path = _log(tmp_path, "time (s),pressure (Pa),accel\n0,101325,1\n1,100000,2\n")
    with pytest.raises(FormatError) as err:
        read_flight_log(path)
    message = str(err.value)
    assert "no altitude column" in message and "pressure (Pa)" in message and "accel" in message
    assert "\n" not in message


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("altitude (m),v\n1,2\n", "no time column"),
        ("0,1\n1,2\n", "expected a header line"),
        ("time (s),alt (m)\n", "no data rows"),
        ("time (s),alt (m)\n1,x\nx,2\n", "no numeric rows"),
        ("time (s),alt (m)\nx,y\n", "no altitude column"),
        ("time (s),alt (m)\n1,0\n0.5,2\n", "time decreases"),
        ("", "empty"),
        # logs a reader would misread: refused rather than read as metres and seconds
        ("time (s),Altitude (ft MSL)\n0,5000\n1,5100\n", "is the altitude above sea level"),
        ("time (s),Altitude (furlongs)\n0,0\n1,1\n", "unit 'furlongs' is not a length"),
        ("time (s),altitude (m)\n0,0\n0,10\n0,20\n", "does not advance over the log's 3 rows"),
    ],
)
def test_log_errors(tmp_path, text, words):
    with pytest.raises(FormatError, match=words):
        read_flight_log(_log(tmp_path, text))


def test_log_missing_file(tmp_path):
    with pytest.raises(FormatError, match="no such file"):
        read_flight_log(tmp_path / "absent.csv")


# --- soundings ----------------------------------------------------------------------------------------

UWYO = """<HTML>
<TITLE>University of Wyoming - Radiosonde Data</TITLE>
<BODY BGCOLOR="white">
<H2>06610 Payerne Observations at 12Z 22 Feb 2020</H2>
<PRE>
-----------------------------------------------------------------------------
   PRES   HGHT   TEMP   DWPT   RELH   MIXR   DRCT   SKNT   THTA   THTE   THTV
    hPa     m      C      C      %    g/kg    deg   knot     K      K      K
-----------------------------------------------------------------------------
 1000.0    175
  963.0    491    9.4    0.4     53   4.07    230      6  285.7  297.5  286.4
  950.0    606    8.8   -1.2     50   3.71    250     10  286.2  297.0  286.9
  925.0    831    7.0                                     286.6
  900.0   1061    5.2   -3.8     52   3.09    250     20  287.0  296.1  287.6
  850.0   1508    1.6
</PRE><H3>Station information and sounding indices</H3><PRE>
                         Station identifier: PAY
                             Station number: 06610
                           Observation time: 200222/1200
</PRE>
"""


def test_uwyo(tmp_path):
    s = read_sounding(_log(tmp_path, UWYO, "payerne.txt"))
    # the 1000 hPa line (below ground, no temperature) is skipped
    np.testing.assert_allclose(s.height_m, [491, 606, 831, 1061, 1508])
    np.testing.assert_allclose(s.pressure_pa, [96300, 95000, 92500, 90000, 85000])
    np.testing.assert_allclose(s.temperature_k, np.array([9.4, 8.8, 7.0, 5.2, 1.6]) + 273.15)
    np.testing.assert_allclose(s.dewpoint_k[[0, 1, 3]], np.array([0.4, -1.2, -3.8]) + 273.15)
    assert np.isnan(s.dewpoint_k[2]) and np.isnan(s.dewpoint_k[4])
    # 831 m has no wind: between 10 kt and 20 kt from 250 deg at 606 and 1061 m, the wind
    # vector interpolates to 10 + 10 * 225/455 = 14.945 kt from 250 deg; above 1061 m the top
    # wind is held (20 kt)
    knots = [6, 10, 10 + 10 * 225 / 455, 20, 20]
    np.testing.assert_allclose(s.wind_speed_mps, np.array(knots) * KNOT_MPS, rtol=1e-9)
    np.testing.assert_allclose(s.wind_direction_deg, [230, 250, 250, 250, 250], atol=1e-9)


def test_uwyo_bad_cell(tmp_path):
    text = UWYO.replace("  950.0    606    8.8", "  950.0    6x6    8.8")
    with pytest.raises(FormatError) as err:
        read_sounding(_log(tmp_path, text, "bad.txt"))
    assert err.value.line == 12 and "HGHT" in str(err.value)


def test_sounding_csv(tmp_path):
    text = (
        "height_m,pressure_pa,temperature_c,dewpoint_c,wind_speed_mps,wind_direction_deg\n"
        "400,96000,10,2,3,270\n"
        "1000,89900,6,,8,360\n"
    )
    s = read_sounding(_log(tmp_path, text, "sounding.csv"))
    np.testing.assert_allclose(s.temperature_k, [283.15, 279.15])
    np.testing.assert_allclose(s.dewpoint_k[0], 275.15)
    assert np.isnan(s.dewpoint_k[1])
    np.testing.assert_allclose(s.wind_direction_deg, [270.0, 0.0])  # 360 deg is north, 0
    text_k = "height_m,pressure_pa,temperature_k,wind_speed_mps,wind_direction_deg\n0,1e5,290,0,0\n"
    s = read_sounding(_log(tmp_path, text_k, "k.csv"))
    np.testing.assert_allclose(s.temperature_k, [290.0])
    assert np.isnan(s.dewpoint_k).all()


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("height_m,pressure_pa,wind_speed_mps,wind_direction_deg\n0,1e5,0,0\n", 1, "temperature_k"),
        ("height_m,temperature_k\n0,290\n", 1, "pressure_pa"),
        (
            "height_m,pressure_pa,temperature_k,wind_speed_mps,wind_direction_deg\n"
            "100,1e5,290,1,0\n100,0.99e5,289,1,0\n",
            3,
            "height_m must increase",
        ),
        (
            "height_m,pressure_pa,temperature_k,wind_speed_mps,wind_direction_deg\n"
            "100,1e5,warm,1,0\n",
            2,
            "temperature_k: expected a number",
        ),
        (
            "height_m,pressure_pa,temperature_k,wind_speed_mps,wind_direction_deg\n"
            "100,1e5,290,-1,0\n",
            2,
            "wind speed must not be negative",
        ),
    ],
)
def test_sounding_csv_errors(tmp_path, text, line, words):
    with pytest.raises(FormatError) as err:
        read_sounding(_log(tmp_path, text, "s.csv"))
    assert err.value.line == line and words in str(err.value)


def test_sounding_missing_and_empty(tmp_path):
    with pytest.raises(FormatError, match="no such file"):
        read_sounding(tmp_path / "absent.txt")
    with pytest.raises(FormatError, match="empty"):
        read_sounding(_log(tmp_path, "\n\n", "e.txt"))


_TOKENS = st.sampled_from(
    [
        "0",
        "1.5",
        "-2",
        "abc",
        "nan",
        ",",
        ";",
        " ",
        "\n",
        "time (s)",
        "alt (ft)",
        "z",
        "PRES",
        "HGHT",
        "TEMP",
        "DRCT",
        "SKNT",
        "-----",
        "height_m",
        "pressure_pa",
        "temperature_k",
    ]
)


@settings(max_examples=60, deadline=None)
@given(text=st.lists(_TOKENS, max_size=40).map("".join), sounding=st.booleans())
def test_readers_raise_only_format_errors(tmp_path_factory, text, sounding):
    path = tmp_path_factory.mktemp("fuzz") / "file.csv"
    path.write_text(text)
    try:
        (read_sounding if sounding else read_flight_log)(path)
    except FormatError as err:
        assert "\n" not in str(err)


FLIGHT = [(0.0, 0.0), (0.5, 40.0), (1.0, 70.0), (1.5, 80.0), (2.0, 60.0)]


@pytest.mark.parametrize(("header", "sep", "scale"), [
    ("time (s);altitude (m)", ";", 1.0),  # a European spreadsheet: decimal commas below
    ('"time (s)","altitude (m)"', ",", 1.0),  # every cell quoted
    ("time_ms,altitude_ft", ",", 0.3048),
    ("TimeMs,AltitudeFt", ",", 0.3048),
    ("Time (us)\tHeight AGL (cm)", "\t", 0.01),
    ("time (min),Alt (ft.)", ",", 0.3048),
    ("Time (s),Altitude MSL (m),Height AGL (m)", ",", 1.0),  # the AGL column, not the MSL one
])
def test_headers_as_exports_write_them(tmp_path, header, sep, scale):
    time_unit = {"ms": 1e3, "Ms": 1e3, "us": 1e6, "min": 1 / 60}.get(
        next((u for u in ("us", "min", "Ms", "ms") if u in header), ""), 1.0)
    rows = []
    for t, z in FLIGHT:
        cells = [repr(t * time_unit), *([repr(z + 1500.0)] if "MSL" in header else []), repr(z / scale)]
        if sep == ";":
            cells = [c.replace(".", ",") for c in cells]
        if header.startswith('"'):
            cells = [f'"{c}"' for c in cells]
        rows.append(sep.join(cells))
    log = read_flight_log(_log(tmp_path, "\n".join([header, *rows]) + "\n"))
    np.testing.assert_allclose(log.time_s, [t for t, _ in FLIGHT], rtol=1e-12)
    np.testing.assert_allclose(log.altitude_m, [z for _, z in FLIGHT], rtol=1e-12, atol=1e-12)


def test_comments_and_a_title_above_the_header(tmp_path):
    body = "time (s),altitude (m)\n0,0\n1,70\n2,60\n"
    for text in ("# StratoLogger export\n# apogee 230 ft\n" + body, "Flight 3 data\n\n" + body):
        np.testing.assert_allclose(read_flight_log(_log(tmp_path, text)).altitude_m, [0, 70, 60])


def test_log_errors_say_what_was_expected(tmp_path):
    # a column named as the altitude but holding words is named, not said missing
    with pytest.raises(FormatError, match=r"no altitude column with numbers: 'Altitude \(m\)' holds none in its 2 rows"):
        read_flight_log(_log(tmp_path, "Time (s),Altitude (m)\n0,high\n1,low\n"))
    with pytest.raises(FormatError, match=r"no time column with numbers: 'Time \(s\)' holds none"):
        read_flight_log(_log(tmp_path, "Time (s),Altitude (m)\nnoon,0\nlater,1\n"))
    # a file that is no CSV says what a log is
    for text in ('{"time": [0, 1, 2], "altitude": [0, 10, 5]}\n',
                 "This is a flight report.\nWe flew to 1500 ft on Saturday.\n"):
        with pytest.raises(FormatError) as err:
            read_flight_log(_log(tmp_path, text))
        message = str(err.value)
        assert "log.csv" in message and "expected a CSV" in message and "\n" not in message, message


def test_a_bare_t_with_a_unit_suffix_is_the_time(tmp_path):
    log = read_flight_log(_log(tmp_path, "t_ms   alt_ft\n0   0\n500   100\n1000   50\n"))
    np.testing.assert_allclose(log.time_s, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(log.altitude_m, [0.0, 30.48, 15.24])
    log = read_flight_log(_log(tmp_path, "t_s,alt_m,tilt\n0,0,1\n1,10,2\n"))
    np.testing.assert_allclose(log.time_s, [0.0, 1.0])


# --- Altus Metrum AltOS exports (AltosUI "Export Data", CSV) ----------------------------------------

ALTOS_FIXTURE = pathlib.Path(__file__).parent / "data" / "altos_export_synthetic.csv"  # made-up values


def test_an_altos_export_is_read_by_its_height_above_the_pad():
    # the header line starts with '#' like AltOS's comments; its 'altitude' columns are above sea
    # level (the barometer's, the GPS's; the fixture's pad is at 1400 m) and 'height' is above the
    # pad, in metres; 'time' is in seconds from boost, negative on the pad
    log = read_flight_log(ALTOS_FIXTURE)
    assert log.time_s.size == 38
    np.testing.assert_allclose(log.time_s[:5], [-2.0, -1.5, -1.0, -0.5, 0.0])
    np.testing.assert_allclose(log.altitude_m[:5], 0.0)
    i = int(np.argmax(log.altitude_m))
    np.testing.assert_allclose((log.time_s[i], log.altitude_m[i]), (9.10, 342.94))
    np.testing.assert_allclose(log.columns["altitude"] - log.altitude_m, 1400.0, atol=0.01)
    assert log.columns["state"][i] == 6  # drogue: AltOS's state numbers are kept as a column
    assert log.altitude_unit is not None and log.time_unit is not None  # the format fixes m and s


def test_an_older_altos_export_with_its_clock_column(tmp_path):
    # version 5: 'clock' (ticks / 100 since power-on) beside 'time' (s from boost), two speeds
    header = ("#version,serial,flight,call,time,clock,rssi,lqi,state,state_name,acceleration,pressure,"
              "altitude,height,accel_speed,baro_speed,temperature,battery_voltage,drogue_voltage,main_voltage")
    rows = [f"5, 2301, 4,N0CALL, {t:8.2f}, {t + 912.4:8.2f},  -80, 100, {s},{n:>8s},    0.00,  85000.00,"
            f" {h + 1610.0:8.2f}, {h:8.2f},    0.00,    0.00, 20.0, 3.90, 3.80, 3.80"
            for t, h, s, n in ((-1.0, 0.0, 2, "pad"), (0.0, 0.0, 3, "boost"), (2.0, 90.0, 5, "coast"),
                               (5.0, 150.0, 6, "drogue"), (9.0, 60.0, 6, "drogue"))]
    log = read_flight_log(_log(tmp_path, "# Main deploy: 150\n" + header + "\n" + "\n".join(rows) + "\n"))
    np.testing.assert_allclose(log.time_s, [-1.0, 0.0, 2.0, 5.0, 9.0])
    np.testing.assert_allclose(log.altitude_m, [0.0, 0.0, 90.0, 150.0, 60.0])
    # saved again by a spreadsheet that dropped the header's '#': still its height, not 'altitude'
    log = read_flight_log(_log(tmp_path, header.lstrip("#") + "\n" + "\n".join(rows) + "\n"))
    np.testing.assert_allclose(log.altitude_m, [0.0, 0.0, 90.0, 150.0, 60.0])
    # an AltOS header without its height column is refused, naming the column it needs
    with pytest.raises(FormatError, match="'height'"):
        read_flight_log(_log(tmp_path, header.replace(",height", "") + "\n" + "\n".join(rows) + "\n"))
