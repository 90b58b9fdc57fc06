"""Motor readers: RASP .eng, RockSim .rse, CSV and inline thrust curves."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from srtfs.errors import FormatError
from srtfs.formats import (
    MotorData,
    motor_from_table,
    read_eng,
    read_motor,
    read_rse,
    read_thrust_csv,
)

# --- the real motor files ---------------------------------------------------------------------


def test_n2500(shared_data):
    # CTI N2500 (Pro98): 13,766 N·s, 5.42 s, 6.778 kg propellant (RASAero motor list header,
    # PHYSICS.md section 5).
    m = read_eng(shared_data / "motors" / "Cesaroni_N2500.eng")
    assert isinstance(m, MotorData)
    assert m.designation == "N2500"
    assert m.manufacturer == "CTI"
    np.testing.assert_allclose(m.total_impulse_ns, 13766.0, rtol=0.02)
    np.testing.assert_allclose(m.burn_time_s, 5.42, atol=0.3)
    np.testing.assert_allclose(m.propellant_mass_kg, 6.778, rtol=1e-12)
    np.testing.assert_allclose(m.total_mass_kg, 11.668, rtol=1e-12)
    # header: 98 mm diameter, 1010 mm long
    np.testing.assert_allclose([m.diameter_m, m.length_m], [0.098, 1.010], rtol=1e-12)
    # the curve starts with (0, 0) prepended before the file's first point (0.02 s, 773.7 N)
    assert (m.time_s[0], m.thrust_n[0]) == (0.0, 0.0)
    np.testing.assert_allclose([m.time_s[1], m.thrust_n[1]], [0.02, 773.7])
    np.testing.assert_allclose(m.average_thrust_n, 13766.0 / 5.42, rtol=0.03)


def test_m1670(shared_data):
    # CTI M1670 (Pro75): 6,026 N·s, 3.9 s, 3.101 kg propellant (PHYSICS.md section 5).
    m = read_motor(shared_data / "motors" / "Cesaroni_M1670.eng")
    np.testing.assert_allclose(m.total_impulse_ns, 6026.0, rtol=0.02)
    np.testing.assert_allclose(m.burn_time_s, 3.9, atol=0.05)
    np.testing.assert_allclose(m.propellant_mass_kg, 3.101, rtol=1e-12)


def test_k828fj(shared_data):
    m = read_motor(shared_data / "motors" / "AeroTech_K828FJ.eng")
    assert (m.designation, m.manufacturer, m.delays) == ("K828FJ", "AT", "6-10-14-18")
    np.testing.assert_allclose([m.diameter_m, m.length_m], [0.054, 0.579], rtol=1e-12)
    np.testing.assert_allclose(m.propellant_mass_kg, 1.45, rtol=1e-12)
    # a K motor: 1,280.01 to 2,560 N·s total impulse (NFPA 1127 impulse classes)
    assert 1280.0 < m.total_impulse_ns <= 2560.0
    # the average thrust in the designation: 828 N
    np.testing.assert_allclose(m.average_thrust_n, 828.0, rtol=0.03)


@pytest.mark.parametrize("name", [None, "L1395", "4895L1395-P", "l1395-bs"])
def test_l1395(shared_data, name):
    # CTI L1395, NDRT 2020: 4,895 N·s (PHYSICS.md section 7). The file's designation is L1395-BS.
    m = read_eng(shared_data / "motors" / "Cesaroni_4895L1395-P.eng", name)
    assert m.designation == "L1395-BS"
    np.testing.assert_allclose(m.total_impulse_ns, 4895.0, rtol=0.03)
    np.testing.assert_allclose(m.propellant_mass_kg, 2.475, rtol=1e-12)


def test_keron_csv(shared_data):
    path = shared_data / "motors" / "keron_thrust_curve.csv"
    m = read_motor(path)
    assert m.designation == "keron_thrust_curve"
    assert m.propellant_mass_kg is None and m.total_mass_kg is None
    assert math.isnan(m.diameter_m)
    # the file's first line is "0,3.8": a point at t = 0 keeps its value, nothing prepended
    assert (m.time_s[0], m.thrust_n[0]) == (0.0, 3.8)
    np.testing.assert_allclose(m.time_s[-1], 5.274)
    assert np.all(np.diff(m.time_s) > 0)


# --- a multi-motor .eng written here ---------------------------------------------------------------

MULTI_ENG = (
    "; two motors, comments and odd spacing\n"
    ";\n"
    "A8 18 70 3-5 0.0033 0.0161 Estes ; trailing comment\n"
    "   0.1   5.0\n"
    "\n"
    "   0.2   10.0 ; peak\n"
    "   0.3   013\n"  # written with a leading zero: the number 13
    "4895L1395-P 75 621 P 2.475 4.323 CTI\n"
    "0 0\n"
    "1 1000   \n"
    "2 1000   \n"
    "3 0   "  # trailing spaces and no final newline
)


@pytest.fixture
def multi_eng(tmp_path):
    path = tmp_path / "multi.eng"
    path.write_text(MULTI_ENG)
    return path


def test_multi_eng_first_and_named(multi_eng):
    first = read_eng(multi_eng)
    assert (first.designation, first.manufacturer, first.delays) == ("A8", "Estes", "3-5")
    # no end marker of 0 N: the curve ends at its last point; (0, 0) prepended
    np.testing.assert_allclose(first.time_s, [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(first.thrust_n, [0.0, 5.0, 10.0, 13.0])
    # hand trapezoid: 0.1*2.5 + 0.1*7.5 + 0.1*11.5 = 2.15 N·s
    np.testing.assert_allclose(first.total_impulse_ns, 2.15, rtol=1e-12)
    np.testing.assert_allclose(first.diameter_m, 0.018, rtol=1e-12)

    second = read_eng(multi_eng, "L1395")
    assert second.designation == "4895L1395-P"
    np.testing.assert_allclose(second.time_s, [0, 1, 2, 3])
    # trapezoid: 500 + 1000 + 500 = 2000 N·s
    np.testing.assert_allclose(second.total_impulse_ns, 2000.0, rtol=1e-12)
    assert read_eng(multi_eng, "a8").designation == "A8"


def test_unknown_motor_name_lists_designations(multi_eng):
    with pytest.raises(FormatError) as err:
        read_eng(multi_eng, "M1670")
    assert "M1670" in str(err.value)
    assert "A8" in str(err.value) and "4895L1395-P" in str(err.value)
    assert "\n" not in str(err.value)


def test_ambiguous_core_name(tmp_path):
    path = tmp_path / "two.eng"
    path.write_text("L1395-BS 75 621 0 2.4 4.3 CTI\n1 10\nL1395-P 75 621 0 2.4 4.3 CTI\n1 10\n")
    with pytest.raises(FormatError, match="ambiguous"):
        read_eng(path, "L1395")
    assert read_eng(path, "L1395-P").designation == "L1395-P"


# --- malformed .eng input --------------------------------------------------------------------------

HEADER = "X100 29 100 0 0.05 0.1 Test\n"


@pytest.mark.parametrize(
    ("body", "line", "words"),
    [
        (HEADER + "0.1 10\n0.2 abc\n", 3, "expected two numbers 'time thrust', got '0.2 abc'"),
        (HEADER + "0.1 10\nabc\n", 3, "expected two numbers 'time thrust', got 'abc'"),
        (HEADER + "0.1 10\n<kml " + "x" * 4000 + "\n", 3,  # (a KML written over it: 80 characters shown)
         "got '<kml " + "x" * 75 + "...'"),
        (HEADER + "0.1 10 5\n", 2, "expected two numbers"),
        (HEADER + "0.1 10\n0.3 20\n0.2 5\n", 4, "time must increase: 0.2 after 0.3"),
        (HEADER + "0.1 10\n0.1 20\n", 3, "time must increase"),
        (HEADER + "0.1 10\n0.2 -5\n", 3, "negative thrust"),
        (HEADER + "-0.1 10\n0.2 5\n", 2, "must not be negative"),
        (HEADER + "0.1 0\n0.2 0\n", 2, "no positive thrust"),
        ("0.1 10\n", 1, "expected a header"),
        ("X100 29 abc 0 0.05 0.1 Test\n0.1 10\n", 1, "expected non-negative numbers"),
        (HEADER, 1, "no thrust data"),
        ("X100 29 100 0 0.12 0.1 Test\n0.1 10\n", 1, "propellant mass 0.12 kg exceeds the motor's total mass 0.1 kg"),
        ("X100 29000000 100 0 0.05 0.1 Test\n0.1 10\n", 1, "diameter 29000 m lies outside the plausible 0–20 m"),
    ],
)
def test_malformed_eng(tmp_path, body, line, words):
    path = tmp_path / "bad.eng"
    path.write_text(body)
    with pytest.raises(FormatError) as err:
        read_eng(path)
    assert err.value.line == line
    assert words in str(err.value)
    assert str(err.value).startswith(f"{path}:{line}: ")
    assert "\n" not in str(err.value)


def test_exact_duplicate_rows_are_dropped(tmp_path):
    path = tmp_path / "dup.eng"
    path.write_text(HEADER + "0.1 10\n0.1 10\n0.2 0\n")
    np.testing.assert_allclose(read_eng(path).time_s, [0.0, 0.1, 0.2])


@pytest.mark.parametrize("text", ["", "  \n\n", "; only a comment\n"])
def test_empty_eng(tmp_path, text):
    path = tmp_path / "empty.eng"
    path.write_text(text)
    with pytest.raises(FormatError) as err:
        read_eng(path)
    assert str(path) in str(err.value)


def test_missing_file(tmp_path):
    for reader in (read_eng, read_rse, read_thrust_csv, read_motor):
        with pytest.raises(FormatError, match="no such file"):
            reader(tmp_path / "absent.eng")


def test_unknown_suffix(tmp_path):
    path = tmp_path / "motor.xyz"
    path.write_text("0 0\n1 1\n")
    with pytest.raises(FormatError, match="unknown motor file type"):
        read_motor(path)


# --- RockSim .rse ---------------------------------------------------------------------------------

RSE = """<engine-database>
  <engine-list>
    <engine code="J350W" mfg="AeroTech" dia="38." len="337." initWt="630." propWt="375."
            delays="6,10,14" Type="reloadable" auto-calc-mass="1">
      <comments>written for the test</comments>
      <data>
        <eng-data t="0.05" f="400." m="370." cg="170."/>
        <eng-data t="1.0" f="350." m="200." cg="175."/>
        <eng-data t="2.0" f="0." m="0." cg="180."/>
      </data>
    </engine>
    <engine code="H100" mfg="Other" dia="29" len="200" initWt="200" propWt="90" delays="0">
      <data>
        <eng-data t="0" f="50" m="90" cg="100"/>
        <eng-data t="1" f="0" m="0" cg="100"/>
      </data>
    </engine>
  </engine-list>
</engine-database>
"""


@pytest.mark.parametrize(("change", "words"), [
    (('dia="38."', 'dia="-38."'), "diameter -0.038 m lies outside the plausible 0–20 m"),
    (('propWt="375."', 'propWt="375000000000."'), r"propellant mass 3.75e\+08 kg lies outside"),
])
def test_rse_header_bounds(tmp_path, change, words):
    path = tmp_path / "motors.rse"
    path.write_text(RSE.replace(*change))
    with pytest.raises(FormatError, match=words) as err:
        read_motor(path)
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)


def test_rse_units(tmp_path):
    path = tmp_path / "motors.rse"
    path.write_text(RSE)
    m = read_motor(path)
    assert (m.designation, m.manufacturer, m.delays) == ("J350W", "AeroTech", "6,10,14")
    # mm → m, g → kg
    np.testing.assert_allclose([m.diameter_m, m.length_m], [0.038, 0.337], rtol=1e-12)
    np.testing.assert_allclose([m.propellant_mass_kg, m.total_mass_kg], [0.375, 0.630])
    np.testing.assert_allclose(m.time_s, [0.0, 0.05, 1.0, 2.0])
    np.testing.assert_allclose(m.thrust_n, [0.0, 400.0, 350.0, 0.0])
    # at the prepended t = 0 the mass is the initial weight and the CG the first sample's
    np.testing.assert_allclose(m.mass_kg, [0.630, 0.370, 0.200, 0.0])
    np.testing.assert_allclose(m.cg_m, [0.170, 0.170, 0.175, 0.180])

    h100 = read_rse(path, "h100")
    np.testing.assert_allclose(h100.time_s, [0.0, 1.0])
    np.testing.assert_allclose(h100.mass_kg, [0.090, 0.0])
    np.testing.assert_allclose(h100.total_impulse_ns, 25.0)  # 50 N × 1 s / 2


def test_rse_without_mass_samples(tmp_path):
    path = tmp_path / "m.rse"
    path.write_text(
        '<engine-database><engine-list><engine code="G1" mfg="x" dia="29" len="100">'
        '<data><eng-data t="0.5" f="10"/><eng-data t="1" f="0"/></data>'
        "</engine></engine-list></engine-database>"
    )
    m = read_rse(path)
    assert m.mass_kg is None and m.cg_m is None and m.propellant_mass_kg is None


def test_rse_bad_xml_has_line(tmp_path):
    path = tmp_path / "bad.rse"
    path.write_text(
        RSE.replace("</data>\n    </engine>\n    <engine", "</dta>\n</engine><engine", 1)
    )
    with pytest.raises(FormatError) as err:
        read_rse(path)
    assert err.value.line == 10
    assert "malformed XML" in str(err.value)


def test_rse_bad_number_has_line(tmp_path):
    path = tmp_path / "bad.rse"
    path.write_text(RSE.replace('f="350."', 'f="lots"'))
    with pytest.raises(FormatError) as err:
        read_rse(path)
    assert err.value.line == 8
    assert "expected a number, got 'lots'" in str(err.value)


def test_rse_unknown_name(tmp_path):
    path = tmp_path / "m.rse"
    path.write_text(RSE)
    with pytest.raises(FormatError, match="available: J350W, H100"):
        read_rse(path, "K550")


# --- CSV and inline ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "time_s,thrust_n\n0.5,100\n1.5,100\n2,0\n",
        "t;F\n0.5;100\n1.5;100\n2;0\n",
        "0.5\t100\n1.5\t100\n2\t0\n",
        "# comment\n0.5 100\n1.5 100\n2 0",
    ],
)
def test_thrust_csv_separators(tmp_path, text):
    path = tmp_path / "burn.txt"
    path.write_text(text)
    m = read_motor(path)
    assert m.designation == "burn"
    np.testing.assert_allclose(m.time_s, [0.0, 0.5, 1.5, 2.0])
    # trapezoid by hand: 25 + 100 + 25 = 150 N·s
    np.testing.assert_allclose(m.total_impulse_ns, 150.0, rtol=1e-12)


def test_thrust_csv_bad_number(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("time,thrust\n0.1,10\n0.2,1o\n")
    with pytest.raises(FormatError) as err:
        read_thrust_csv(path)
    assert err.value.line == 3


def test_motor_from_table():
    m = motor_from_table([[0.5, 100], [1.5, 100.0], [2, 0]])
    assert m.source == "inline"
    np.testing.assert_allclose(m.time_s, [0.0, 0.5, 1.5, 2.0])
    np.testing.assert_allclose(m.total_impulse_ns, 150.0, rtol=1e-12)
    for bad, words in [
        ([[0.5, 100], [0.4, 10]], "point 2: time must increase"),
        ([[0.5, -1]], "point 1: negative thrust"),
        ([[0.5, "x"]], "point 1: expected two numbers"),
        ([[0.5]], "point 1"),
        ([], "expected a list"),
        ("0 0", "expected a list"),
    ]:
        with pytest.raises(FormatError, match=words):
            motor_from_table(bad)


def test_motor_data_is_read_only(shared_data):
    m = read_eng(shared_data / "motors" / "Cesaroni_N2500.eng")
    with pytest.raises(ValueError):
        m.thrust_n[1] = 0.0


# --- invariants -----------------------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(
    t1=st.floats(0.01, 1.0),
    dwell=st.floats(0.01, 5.0),
    tail=st.floats(0.01, 2.0),
    thrust=st.floats(1.0, 1e4),
)
def test_trapezoid_curve_impulse(tmp_path_factory, t1, dwell, tail, thrust):
    # ramp up, plateau, ramp down: impulse F (t1/2 + dwell + tail/2) by hand
    path = tmp_path_factory.mktemp("eng") / "trap.eng"
    t2, t3 = t1 + dwell, t1 + dwell + tail
    path.write_text(f"T1 29 100 0 0.1 0.2 X\n{t1!r} {thrust!r}\n{t2!r} {thrust!r}\n{t3!r} 0\n")
    m = read_eng(path)
    np.testing.assert_allclose(m.time_s, [0.0, t1, t2, t3], rtol=1e-15)
    expected = thrust * (t1 / 2 + (t2 - t1) + (t3 - t2) / 2)
    np.testing.assert_allclose(m.total_impulse_ns, expected, rtol=1e-9)
    np.testing.assert_allclose(m.burn_time_s, t3, rtol=1e-15)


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
        "X1 29 100 0 0.1 0.2 M\n",
        "<engine",
        ' code="A"',
        "<eng-data",
        ' t="1"',
        ' f="2"',
        "/>",
        ">",
        "</engine>",
        "<engine-database>",
    ]
)


@settings(max_examples=60, deadline=None)
@given(
    text=st.lists(_TOKENS, max_size=40).map("".join),
    suffix=st.sampled_from([".eng", ".rse", ".csv"]),
)
def test_readers_raise_only_format_errors(tmp_path_factory, text, suffix):
    path = tmp_path_factory.mktemp("fuzz") / f"motor{suffix}"
    path.write_text(text)
    try:
        m = read_motor(path)
    except FormatError as err:
        assert "\n" not in str(err)
    else:
        assert m.time_s[0] == 0.0 and np.all(np.diff(m.time_s) > 0) and np.all(m.thrust_n >= 0)
