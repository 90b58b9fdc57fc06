"""RASAero II "Aero Plots" exports and two-column CSV tables (CD, CN_alpha, CP vs Mach)."""

from __future__ import annotations

import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from srtfs.errors import ConfigError, FormatError
from srtfs.formats import read_rasaero, read_table_csv, table_from_inline

INCH_M = 0.0254  # exact (1959 international yard and pound agreement)

# --- the real RASAero II export ------------------------------------------------------------------


def test_martlet4_grid(shared_data):
    r = read_rasaero(shared_data / "aero" / "martlet4_rasaero2_aeroplots.csv")
    # Mach 0.01 to 25 by 0.01 at alpha 0, 2, 4 deg; the export has no Mach 25.00 row at alpha 4,
    # so the complete grid ends at Mach 24.99 (2,499 Mach values).
    assert r.mach.shape == (2499,) and r.alpha_deg.shape == (3,)
    np.testing.assert_allclose(r.alpha_deg, [0.0, 2.0, 4.0])
    np.testing.assert_allclose(r.mach[[0, 99, -1]], [0.01, 1.0, 24.99])
    for table in (r.cd_power_off, r.cd_power_on, r.cn, r.cn_alpha_per_rad, r.cp_m, r.reynolds):
        assert table.shape == (2499, 3)
    # spot values read off the file, rows "1.00,0,...", "1.00,2,..." and "1.00,4,..."
    i = 99
    np.testing.assert_allclose(
        r.cd_power_off[i], [0.590068181770786, 0.607394134254919, 0.663481950999566], rtol=1e-12
    )
    np.testing.assert_allclose(r.cn[i], [0.0, 0.486146832793773, 1.03177352588029], rtol=1e-12)
    np.testing.assert_allclose(r.cn_alpha_per_rad[i], 14.7790656752107, rtol=1e-12)
    cp_in = [202.69247136736, 198.433172646669, 194.87578219728]
    np.testing.assert_allclose(r.cp_m[i], np.array(cp_in) * INCH_M, rtol=1e-12)
    np.testing.assert_allclose(r.reynolds[i], 148896100.0, rtol=1e-12)
    # row "0.01,0,...": CD power-off 0.613950383710079, CP 201.94225660586665 in
    np.testing.assert_allclose(r.cd_power_off[0, 0], 0.613950383710079, rtol=1e-12)
    np.testing.assert_allclose(r.cp_m[0, 0], 201.9422566058666475 * INCH_M, rtol=1e-12)


# --- small exports written here -----------------------------------------------------------------

HEADER = (
    "Mach,Alpha,CD,CD Power-Off,CD Power-On,CA Power-Off,CA Power-On,CL,CN,CN Potential,"
    "CN Viscous,CNalpha (0 to 4 deg) (per rad),CP,CP (0 to 4 deg),Reynolds Number"
)


def _row(mach: float, alpha: float) -> str:
    # made-up but distinct values: CD off = 0.5 + mach/10 + alpha/100, CD on = CD off - 0.05,
    # CN = alpha/10, CNalpha = 10 + mach, CP = 100 + mach in, CP(0-4) = 999, Re = 1e6 mach
    cd = 0.5 + mach / 10 + alpha / 100
    cells = [
        mach,
        alpha,
        0.7,
        cd,
        cd - 0.05,
        0,
        0,
        0,
        alpha / 10,
        0,
        0,
        10 + mach,
        100 + mach,
        999,
        1e6 * mach,
    ]
    return ",".join(repr(float(c)) for c in cells)


def _write(path, rows, header=HEADER):
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    return path


def _check_small(r, mach, alpha):
    np.testing.assert_allclose(r.mach, mach)
    np.testing.assert_allclose(r.alpha_deg, alpha)
    m, a = np.meshgrid(mach, alpha, indexing="ij")
    np.testing.assert_allclose(r.cd_power_off, 0.5 + m / 10 + a / 100, rtol=1e-12)
    np.testing.assert_allclose(r.cd_power_on, 0.45 + m / 10 + a / 100, rtol=1e-12)
    np.testing.assert_allclose(r.cn, a / 10, rtol=1e-12)
    np.testing.assert_allclose(r.cn_alpha_per_rad, 10 + m, rtol=1e-12)
    np.testing.assert_allclose(r.cp_m, (100 + m) * INCH_M, rtol=1e-12)


MACH = [0.1, 0.5, 0.9, 1.2]
ALPHA = [0.0, 2.0, 4.0]


def test_blocks_and_interleaved_rows_give_the_same_grid(tmp_path):
    blocks = [_row(m, a) for a in ALPHA for m in MACH]
    _check_small(read_rasaero(_write(tmp_path / "blocks.csv", blocks)), MACH, ALPHA)
    interleaved = [_row(m, a) for m in MACH for a in ALPHA]
    _check_small(read_rasaero(_write(tmp_path / "inter.csv", interleaved)), MACH, ALPHA)
    shuffled = list(blocks)
    random.Random(4).shuffle(shuffled)
    _check_small(read_rasaero(_write(tmp_path / "shuffled.csv", shuffled)), MACH, ALPHA)


def test_header_variants(tmp_path):
    header = HEADER.replace("Mach,Alpha,", "Mach Number, Alpha (deg),").replace(
        "CD Power-Off", "cd power-off"
    )
    r = read_rasaero(_write(tmp_path / "variants.csv", [_row(m, 0.0) for m in MACH], header))
    _check_small(r, MACH, [0.0])
    assert r.cd_power_off.shape == (4, 1)


def test_without_reynolds(tmp_path):
    header = HEADER.replace(",Reynolds Number", "")
    rows = [_row(m, 0.0).rsplit(",", 1)[0] for m in MACH]
    assert read_rasaero(_write(tmp_path / "nore.csv", rows, header)).reynolds is None


def test_missing_column_is_named(tmp_path):
    header = HEADER.replace(",CP,", ",XP,")
    with pytest.raises(FormatError) as err:
        read_rasaero(_write(tmp_path / "nocp.csv", [_row(0.5, 0.0)], header))
    assert "'CP'" in str(err.value) and err.value.line == 1


def test_incomplete_grid(tmp_path):
    rows = [_row(m, a) for a in ALPHA for m in MACH if (m, a) != (0.5, 2.0)]
    with pytest.raises(FormatError, match=r"incomplete grid: no row for Mach 0.5, alpha 2 deg"):
        read_rasaero(_write(tmp_path / "hole.csv", rows))


def test_bad_number_has_line(tmp_path):
    rows = [_row(m, 0.0) for m in MACH]
    rows[2] = rows[2].replace("0.9,", "O.9,", 1)
    with pytest.raises(FormatError) as err:
        read_rasaero(_write(tmp_path / "bad.csv", rows))
    assert err.value.line == 4 and "'Mach'" in str(err.value)


def test_conflicting_duplicate_row(tmp_path):
    second = _row(0.5, 0.0).split(",")
    second[3] = "9.9"  # CD Power-Off differs from the first row at Mach 0.5, alpha 0
    rows = [_row(m, 0.0) for m in MACH] + [",".join(second), _row(0.9, 0.0)]
    with pytest.raises(FormatError) as err:
        read_rasaero(_write(tmp_path / "dup.csv", rows))
    assert err.value.line == 6


def test_rasaero_empty_and_missing(tmp_path):
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(FormatError, match="empty"):
        read_rasaero(tmp_path / "empty.csv")
    with pytest.raises(FormatError, match="no such file"):
        read_rasaero(tmp_path / "absent.csv")


# --- two-column tables ----------------------------------------------------------------------------


def test_calisto_cd(shared_data):
    mach, cd = read_table_csv(shared_data / "aero" / "calisto_cd_power_off.csv")
    assert mach.shape == cd.shape == (200,)
    # first and last lines of the file: "0.01,0.333865758" and "2,0.511890654"
    np.testing.assert_allclose([mach[0], cd[0]], [0.01, 0.333865758])
    np.testing.assert_allclose([mach[-1], cd[-1]], [2.0, 0.511890654])


def test_valetudo_leading_zero(shared_data):
    mach, cd = read_table_csv(shared_data / "aero" / "valetudo_cd_power_off_rasaero.csv")
    # the file's second line is "0.02,01.05": the number 1.05
    np.testing.assert_allclose(cd[:2], [0.949, 1.05])
    np.testing.assert_allclose(mach[-1], 1.53)


@pytest.mark.parametrize(
    "text",
    [
        "mach,cd\n0.1,0.5\n0.5,0.6\n",
        "0.1;0.5\n0.5;0.6",
        "  0.1   0.5\n\n 0.5\t0.6\n",
        "Mach CD\n0.1, 0.5\n0.1, 0.5\n0.5, 0.6\n",
    ],
)
def test_table_layouts(tmp_path, text):
    path = tmp_path / "t.csv"
    path.write_text(text)
    x, y = read_table_csv(path)
    np.testing.assert_allclose(x, [0.1, 0.5])
    np.testing.assert_allclose(y, [0.5, 0.6])


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("0.1,0.5\n0.5,0.6\n0.3,0.7\n", 3, "x must increase: 0.3 after 0.5"),
        ("0.1,0.5\n0.1,0.6\n", 2, "x must increase"),
        ("mach,cd\n0.1,0.5\nfoo,bar\n", 3, "expected two numbers"),
        ("0.1,0.5,0.7\n", 1, "expected two numbers"),
        ("0.1,inf\n", 1, "finite"),
    ],
)
def test_table_errors(tmp_path, text, line, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(FormatError) as err:
        read_table_csv(path)
    assert err.value.line == line and words in str(err.value)


def test_an_aero_table_names_its_columns_and_refuses_a_negative_mach(tmp_path):
    path = tmp_path / "cd.csv"
    for text, line, words in (("-1,0.5\n0.5,0.6\n", 1, "Mach must not be negative, got -1"),
                              ("0.1,0.5\n0.05,0.6\n", 2, "Mach must increase: 0.05 after 0.1"),
                              ("mach,cd\n", None, "no data rows 'Mach CD' found")):
        path.write_text(text)
        with pytest.raises(FormatError) as err:
            read_table_csv(path, "CD", 0.0, 50.0, x_name="Mach")
        assert err.value.line == line and words in str(err.value)
    with pytest.raises(ConfigError, match="row 1: Mach must not be negative"):
        table_from_inline([[-0.5, 0.5], [1.0, 0.6]], "rocket.aerodynamics.cd", "CD", 0.0, 50.0, x_name="Mach")


def test_table_empty(tmp_path):
    (tmp_path / "e.csv").write_text("mach,cd\n")
    with pytest.raises(FormatError, match="no data rows"):
        read_table_csv(tmp_path / "e.csv")


def test_inline_tables():
    x, y = table_from_inline({"mach": [0.1, 0.5], "value": [0.5, 0.6]}, "rocket.aerodynamics.cd")
    np.testing.assert_allclose(x, [0.1, 0.5])
    np.testing.assert_allclose(y, [0.5, 0.6])
    x, y = table_from_inline([[0, 1], [1, 2.5]], "k")
    np.testing.assert_allclose(y, [1.0, 2.5])
    for bad in (
        {"mach": [0.1, 0.5], "value": [0.5]},
        {"mach": [0.1], "cd": [0.5]},
        [[0.1, 0.5], [0.05, 0.6]],
        [[0.1, "x"]],
        [[0.1]],
        [],
        "0.5",
        [[True, 1.0]],
    ):
        with pytest.raises(ConfigError) as err:
            table_from_inline(bad, "rocket.aerodynamics.cp")
        assert err.value.key == "rocket.aerodynamics.cp"
        assert str(err.value).startswith("rocket.aerodynamics.cp: ")


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=30, unique=True))
def test_table_round_trip(tmp_path_factory, xs):
    # written with repr, read back exactly, whatever the separator
    xs = sorted(xs)
    ys = [x * 0.5 - 3 for x in xs]
    path = tmp_path_factory.mktemp("tab") / "t.csv"
    path.write_text("x;y\n" + "\n".join(f"{x!r};{y!r}" for x, y in zip(xs, ys, strict=True)))
    x, y = read_table_csv(path)
    np.testing.assert_array_equal(x, xs)
    np.testing.assert_array_equal(y, ys)


_TOKENS = st.sampled_from(
    ["0", "1.5", "-2", "abc", "nan", ",", " ", "\n", HEADER + "\n", "Mach,Alpha,CP\n", "01.05"]
)


@settings(max_examples=60, deadline=None)
@given(text=st.lists(_TOKENS, max_size=40).map("".join), rasaero=st.booleans())
def test_readers_raise_only_format_errors(tmp_path_factory, text, rasaero):
    path = tmp_path_factory.mktemp("fuzz") / "file.csv"
    path.write_text(text)
    try:
        result = (read_rasaero if rasaero else read_table_csv)(path)
    except FormatError as err:
        assert "\n" not in str(err)
    else:
        mach = result.mach if rasaero else result[0]
        assert np.all(np.diff(mach) > 0)
