"""`srtfs safety` and `--body`: figures recomputed here from the stored numbers, KML folders."""

from __future__ import annotations

import json
import math
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml

from srtfs.cli import main
from srtfs.store import open_results
from stagekit import BOOSTER_CHUTE_FAILED, MAIN_FAILED, StackBatch, write_store

NS = {"k": "http://www.opengis.net/kml/2.2"}
FT_M = 0.3048


@pytest.fixture(scope="module")
def stack(tmp_path_factory):
    batch = StackBatch(seed=11, flights=400, keep=30)
    path = tmp_path_factory.mktemp("safety") / "stack.h5"
    write_store(path, batch, chunk_size=64)
    return path, batch


def run_json(capsys, *args) -> dict:
    capsys.readouterr()
    assert main(list(args)) == 0
    return json.loads(capsys.readouterr().out)


def p99_by_hand(x: np.ndarray) -> float:
    """The 99th percentile with linear interpolation between order statistics."""
    x = np.sort(x)
    h = (x.size - 1) * 0.99
    lo = math.floor(h)
    return float(x[lo] + (h - lo) * (x[min(lo + 1, x.size - 1)] - x[lo]))


def ellipse_by_hand(e: np.ndarray, n: np.ndarray) -> tuple[float, float, float]:
    """3σ semi-axes and bearing from the closed-form eigenvalues of the 2x2 covariance."""
    de, dn = e - e.mean(), n - n.mean()
    a, b, c = (de @ de) / (e.size - 1), (de @ dn) / (e.size - 1), (dn @ dn) / (e.size - 1)
    mid, half = (a + c) / 2, math.hypot((a - c) / 2, b)
    major, minor = mid + half, mid - half
    angle_from_east = 0.5 * math.atan2(2 * b, a - c)
    bearing = (90.0 - math.degrees(angle_from_east)) % 180.0
    return 3 * math.sqrt(major), 3 * math.sqrt(minor), bearing


def test_safety_figures_recomputed(stack, capsys):
    path, batch = stack
    radius_m = 500.0
    site = "32.99,-106.97"  # the pad (stagekit.SITE): the circle about the pad
    out = run_json(capsys, "safety", str(path), "--json", "--keep-in", f"{site},{radius_m} m")
    assert list(out["bodies"]) == ["sustainer", "booster"]
    for body, device_flag in (("sustainer", MAIN_FAILED), ("booster", BOOSTER_CHUTE_FAILED)):
        got = out["bodies"][body]
        ev = batch.events[body]
        assert got["apogee_agl_m_p99"] == pytest.approx(p99_by_hand(ev["apogee_agl_m"]), rel=1e-12)
        expected_radius = max(0.25 * p99_by_hand(ev["apogee_agl_m"]), 1500 * FT_M)
        assert got["quarter_altitude_radius_m"] == pytest.approx(expected_radius, rel=1e-12)
        e, n = ev["landing_east_m"], ev["landing_north_m"]
        major, minor, bearing = ellipse_by_hand(e, n)
        ell = got["ellipse_3sigma"]
        assert ell["sigma"] == 3
        assert ell["semi_major_m"] == pytest.approx(major, rel=1e-9)
        assert ell["semi_minor_m"] == pytest.approx(minor, rel=1e-9)
        assert ell["orientation_deg"] == pytest.approx(bearing, abs=1e-6)
        assert ell["center_east_m"] == pytest.approx(e.mean(), rel=1e-12)
        distances = [math.hypot(a, b) for a, b in zip(e, n, strict=True)]
        assert got["max_landing_distance_m"] == pytest.approx(max(distances), rel=1e-12)
        outside = sum(d > radius_m for d in distances) / len(distances)
        assert got["outside_keep_in"] == pytest.approx(outside, abs=1.5 / len(distances))
        # outcomes: the device flag first, then the status failure, else nominal
        flags = batch.params[device_flag] > 0.5
        status = batch.status[body]
        counts: dict[str, int] = {}
        for flag, code in zip(flags, status, strict=True):
            if flag:
                key = device_flag.split(".")[1] + "_failed"
            elif code == 1:
                key = "non_finite_state"
            elif code == 3:
                key = "never_reached_apogee"
            else:
                key = "nominal"
            counts[key] = counts.get(key, 0) + 1
        assert {k: v for k, v in got["outcomes"].items() if v} == counts
        assert sum(got["outcomes"].values()) == batch.flights


def test_quarter_altitude_floor(tmp_path, capsys):
    """Below 6,000 ft of apogee the radius is the 1,500 ft floor."""
    batch = StackBatch(seed=12, flights=50, keep=5)
    for body in batch.events:
        batch.events[body]["apogee_agl_m"] = np.linspace(100.0, 1000.0, 50)
    path = tmp_path / "low.h5"
    write_store(path, batch)
    out = run_json(capsys, "safety", str(path), "--json")
    for body in out["bodies"].values():
        assert body["quarter_altitude_radius_m"] == pytest.approx(457.2, abs=1e-9)
        assert body["outside_keep_in"] is None


def test_keep_in_polygon_and_kml(stack, tmp_path, capsys):
    path, batch = stack
    from srtfs import geo

    corners_en = [(-2000, -2000), (2000, -2000), (2000, 2000), (-2000, 2000)]
    lats, lons = [], []
    for e, n in corners_en:
        lat, lon = geo.enu_to_geodetic(32.99, -106.97, e, n)
        lats.append(float(np.ravel(lat)[0]))
        lons.append(float(np.ravel(lon)[0]))
    text = ";".join(f"{a},{b}" for a, b in zip(lats, lons, strict=True))
    out = run_json(capsys, "safety", str(path), "--json", "--keep-in", text)
    assert out["bodies"]["sustainer"]["outside_keep_in"] == 0.0  # all land within 2 km
    kml = tmp_path / "zone.kml"
    coords = " ".join(f"{b},{a},0" for a, b in zip([*lats, lats[0]], [*lons, lons[0]], strict=True))
    kml.write_text(f'<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><name>box</name>'
                   f"<Polygon><outerBoundaryIs><LinearRing><coordinates>{coords}</coordinates>"
                   "</LinearRing></outerBoundaryIs></Polygon></Placemark></kml>")
    again = run_json(capsys, "safety", str(path), "--json", "--keep-in", str(kml))
    assert again["bodies"]["booster"]["outside_keep_in"] == 0.0
    # a hole in the zone (a road, a lake) is not in it: the landings inside the hole are outside
    from srtfs.store import open_results

    res = open_results(path)
    east, north = (np.asarray(res.events[k]) for k in ("landing_east_m", "landing_north_m"))
    ok = np.isfinite(east) & np.isfinite(north)  # every landing, failed flights' too
    ce, cn = float(np.median(east[ok])), float(np.median(north[ok]))
    half = float(np.median(np.hypot(east[ok] - ce, north[ok] - cn)))  # a hole around half the landings
    hole = []
    for e, n in [(ce - half, cn - half), (ce - half, cn + half), (ce + half, cn + half), (ce + half, cn - half)]:
        lat, lon = geo.enu_to_geodetic(32.99, -106.97, e, n)
        hole.append(f"{float(np.ravel(lon)[0])},{float(np.ravel(lat)[0])},0")
    kml.write_text(f'<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><name>box</name>'
                   f"<Polygon><outerBoundaryIs><LinearRing><coordinates>{coords}</coordinates>"
                   "</LinearRing></outerBoundaryIs><innerBoundaryIs><LinearRing><coordinates>"
                   f"{' '.join([*hole, hole[0]])}</coordinates></LinearRing></innerBoundaryIs></Polygon>"
                   "</Placemark></kml>")
    holed = run_json(capsys, "safety", str(path), "--json", "--keep-in", str(kml))
    in_hole = (np.abs(east - ce) < half) & (np.abs(north - cn) < half)  # the hole is near square in ENU
    expected = float(np.mean(in_hole[ok]))
    assert 0.1 < expected < 0.9
    np.testing.assert_allclose(holed["bodies"]["sustainer"]["outside_keep_in"], expected, atol=1.5 / ok.sum())
    assert "1 hole(s) outside it" in holed["keep_in"]


def test_safety_table_and_bad_zone(stack, capsys):
    path, _ = stack
    capsys.readouterr()
    assert main(["safety", str(path)]) == 0
    text = capsys.readouterr().out
    assert "quarter-altitude radius" in text and "booster" in text and "101.25(g)" in text
    assert main(["safety", str(path), "--keep-in", "not a zone"]) == 2
    assert "--keep-in" in capsys.readouterr().err
    assert main(["safety", str(path), "--keep-in", "32.99,-106.97,3 kg"]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "--keep-in: the circle's radius: expected a length" in err and "(a mass)" in err, err


def test_keep_in_circle_takes_angles_with_units(stack, capsys):
    path, _ = stack
    bare = run_json(capsys, "safety", str(path), "--json", "--keep-in", "32.99,-106.97,500 m")
    for text in ("32.99 deg,-106.97 deg,500 m", "32.99 degree, -106.97, 0.5 km"):
        assert run_json(capsys, "safety", str(path), "--json", "--keep-in", text)["bodies"] == bare["bodies"]
    assert main(["safety", str(path), "--keep-in", "32.99 m,-106.97,500 m"]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "--keep-in: expected an angle" in err and "(a length)" in err, err


def test_safety_is_fast_on_10000_flights(tmp_path, capsys):
    batch = StackBatch(seed=13, flights=10_000, keep=10, samples=(5, 5))
    path = tmp_path / "big.h5"
    write_store(path, batch, chunk_size=2500)
    start = time.perf_counter()
    run_json(capsys, "safety", str(path), "--json", "--keep-in", "32.99,-106.97,1 km")
    assert time.perf_counter() - start < 2.0


def test_body_selection(stack, capsys):
    path, batch = stack
    top = run_json(capsys, "stats", str(path), "--json")
    booster = run_json(capsys, "stats", str(path), "--json", "--body", "booster")
    ok = batch.status["booster"] == 0
    assert booster["succeeded"] == int(ok.sum())
    assert booster["events"]["apogee_agl_m"]["mean"] == pytest.approx(
        batch.events["booster"]["apogee_agl_m"][ok].mean(), rel=1e-12)
    assert top == run_json(capsys, "stats", str(path), "--json", "--body", "sustainer")
    assert (top["body"], booster["body"]) == ("sustainer", "booster")  # whose figures these are
    cep = run_json(capsys, "cep", str(path), "--json", "--body", "booster")
    assert cep["body"] == "booster"
    assert run_json(capsys, "cep", str(path), "--json")["body"] == "sustainer"
    capsys.readouterr()
    assert main(["stats", str(path), "--body", "booster"]) == 0
    assert capsys.readouterr().out.startswith("body: booster\n")
    assert cep["mean_landing"]["east_m"] == pytest.approx(
        batch.events["booster"]["landing_east_m"][ok].mean(), rel=1e-12)
    compare = run_json(capsys, "compare", str(path), "--apogee", "600", "--json", "--body",
                       "booster")
    assert compare["predicted"]["mean"] == pytest.approx(booster["events"]["apogee_agl_m"]["mean"])
    # compare names the body too (it gave the top stage's prediction without saying so)
    assert compare["body"] == "booster"
    assert run_json(capsys, "compare", str(path), "--apogee", "600", "--json")["body"] == "sustainer"
    capsys.readouterr()
    assert main(["compare", str(path), "--apogee", "600"]) == 0
    assert capsys.readouterr().out.startswith("body: sustainer\n")
    for command in (["stats"], ["cep"], ["kml", "-o", "x.kml"], ["plot", "-o", "plots"],
                    ["compare", "--apogee", "600"]):
        capsys.readouterr()
        assert main([command[0], str(path), *command[1:], "--body", "payload"]) == 2
        assert "sustainer, booster" in capsys.readouterr().err


def test_plot_body(stack, tmp_path, capsys):
    path, _ = stack
    assert main(["plot", str(path), "-o", str(tmp_path / "plots"), "--body", "booster"]) == 0
    assert (tmp_path / "plots" / "altitude_agl_m.png").stat().st_size > 0


def _folders(path):
    root = ET.parse(path).getroot()
    return root.find("k:Document", NS).findall("k:Folder", NS)


def test_kml_folder_per_body_with_failures(stack, tmp_path):
    path, batch = stack
    out = tmp_path / "stack.kml"
    assert main(["kml", str(path), "-o", str(out)]) == 0
    folders = {f.find("k:name", NS).text: f for f in _folders(out)}
    assert list(folders) == ["Launch site", "sustainer", "booster"]
    for body, flag in (("sustainer", MAIN_FAILED), ("booster", BOOSTER_CHUTE_FAILED)):
        sub = {f.find("k:name", NS).text: f for f in folders[body].findall("k:Folder", NS)}
        assert {"Landing points", "Failure landings", "CEP rings",
                "Dispersion ellipses"} <= set(sub)
        marks = sub["Failure landings"].findall("k:Placemark", NS)
        assert len(marks) == int((batch.params[flag] > 0.5).sum())
        assert all(m.find("k:name", NS).text.startswith(flag.split(".")[1]) for m in marks)
    icons = {body: {h.text for h in folders[body].iter(f"{{{NS['k']}}}href")
                    if "forbidden" not in h.text} for body in ("sustainer", "booster")}
    assert icons["sustainer"].isdisjoint(icons["booster"])  # distinct styles
    single = tmp_path / "booster.kml"
    assert main(["kml", str(path), "-o", str(single), "--body", "booster"]) == 0
    names = [f.find("k:name", NS).text for f in _folders(single)]
    assert "booster" not in names and "Landing points" in names


def test_one_stage_flight_with_failures(tmp_path, capsys):
    """tiny.yaml flown with a 50 % drogue failure: the draws land in /params (bool) and the
    safety report counts them; a failed drogue never opens."""
    import srtfs
    from srtfs.config import load_config_text
    from test_stages_config import TINY

    data = yaml.safe_load(TINY.read_text())
    data["recovery"][0]["failure_probability"] = 0.5
    data["simulation"]["flights"] = 40
    cfg = load_config_text(yaml.safe_dump(data), base_dir=TINY.parent)
    out = tmp_path / "tiny.h5"
    srtfs.run(cfg, out)
    res = open_results(out)
    assert res.bodies == ["rocket"]
    failed = res.params["recovery.drogue.failed"]
    assert failed.dtype == np.bool_ and 5 <= failed.sum() <= 35
    assert np.all(np.isnan(res.events["drogue_time_s"][failed]))
    assert np.all(np.isfinite(res.events["drogue_time_s"][~failed & (res.status == 0)]))
    report = run_json(capsys, "safety", str(out), "--json")
    outcomes = report["bodies"]["rocket"]["outcomes"]
    assert outcomes["drogue_failed"] == int(failed.sum())
    assert outcomes["nominal"] == int((~failed & (res.status == 0)).sum())
    distance = np.hypot(res.events["landing_east_m"], res.events["landing_north_m"])
    assert report["bodies"]["rocket"]["max_landing_distance_m"] == pytest.approx(
        float(np.nanmax(distance)), rel=1e-12)


@pytest.mark.parametrize("zone, word", [
    ("95,-105,100", "latitude 95"),
    ("40,-200,100", "longitude -200"),
    ("-90.5,10,1 km", "latitude -90.5"),
    ("nan,10,100", "latitude nan"),
    ("32.99,-106.97;95,-106.97;32.98,-106.96", "latitude 95"),
    ("32.99,-106.97;32.99,181;32.98,-106.96", "longitude 181"),
])
def test_keep_in_outside_the_globe_exits_2(stack, capsys, zone, word):
    from clikit import assert_contract

    path, _ = stack
    capsys.readouterr()
    rc = main(["safety", str(path), "--keep-in", zone])
    out, err = capsys.readouterr()
    assert_contract(rc, err)
    assert rc == 2 and out == "" and "--keep-in" in err and word in err


def test_keep_in_kml_outside_the_globe_exits_2(stack, capsys, tmp_path):
    path, _ = stack
    kml = tmp_path / "bad.kml"
    kml.write_text('<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Polygon>'
                   "<outerBoundaryIs><LinearRing><coordinates>-106.9,32.9 -106.8,95.0 "
                   "-106.8,32.8 -106.9,32.9</coordinates></LinearRing></outerBoundaryIs>"
                   "</Polygon></Placemark></kml>")
    capsys.readouterr()
    assert main(["safety", str(path), "--keep-in", str(kml)]) == 2
    err = capsys.readouterr().err
    assert "--keep-in bad.kml" in err and "latitude 95" in err and len(err.strip().splitlines()) == 1


def test_every_flight_failed_keeps_the_ellipse_keys(tmp_path, capsys):
    batch = StackBatch(seed=14, flights=20, keep=2)
    batch.status["sustainer"][:] = 3
    for ev in batch.events.values():
        ev["landing_east_m"][:] = np.nan
        ev["landing_north_m"][:] = np.nan
    path = tmp_path / "failed.h5"
    write_store(path, batch)
    out = run_json(capsys, "safety", str(path), "--json")
    for body in out["bodies"].values():
        ellipse = body["ellipse_3sigma"]
        assert body["landings"] == 0
        for key in ("semi_major_m", "semi_minor_m", "orientation_deg", "center_east_m",
                    "center_north_m", "center_latitude_deg", "center_longitude_deg"):
            assert key in ellipse and ellipse[key] is None, key
    capsys.readouterr()
    assert main(["safety", str(path)]) == 0  # the table too
    err = " ".join(capsys.readouterr().err.split())
    assert "Traceback" not in err and "landed in none of its" in err, err


def test_outcomes_count_what_went_wrong_first():
    # an ignition fails (or is inhibited) before any chute is asked to open: it is the
    # flight's outcome even when a device's failure was drawn too
    from srtfs.analysis.safety import outcomes

    status = np.array([8, 8, 6, 0, 3, 9, 7, 8])
    flags = {"drogue_failed": np.array([True, False, True, True, True, False, False, False]),
             "ignition_failed": np.array([True, True, False, False, False, True, True, False])}
    got = outcomes(status, flags)
    # flight 8: a failure of the stage below (status 8, no draw of its own): the same outcome
    assert got["ignition_failed"] == 3 and got["drogue_failed"] == 2  # drogue: flights 3 and 4
    assert got["ignition_inhibited_speed"] == 1
    # a drawn failure whose ignition never came (flight 5: the stages never separated; flight
    # 6: its altitude inhibit refused it first) counts by what the flight's status says
    assert got["stages_never_separated"] == 1 and got["ignition_inhibited_altitude"] == 1
    assert got["nominal"] == 0 and sum(got.values()) == status.size


def test_a_zone_s_hole_is_outside_it_and_its_edge_a_boundary():
    from srtfs.analysis import zones

    def ring(half, cx=0.0):
        e = np.array([-half, half, half, -half]) + cx
        n = np.array([-half, -half, half, half])
        return zones.Polygon("r", e, n, e, n)

    hole = ring(100.0, cx=200.0)
    zone = zones.Polygon("z", *([ring(1000.0).east_m, ring(1000.0).north_m] * 2), holes=(hole,))
    inside = zones.contains([0.0, 200.0, 310.0, 1500.0], [0.0, 0.0, 0.0, 0.0], zone)
    np.testing.assert_array_equal(inside, [True, False, True, False])
    np.testing.assert_allclose(zones.edge_distance_m([200.0, 0.0], [0.0, 0.0], zone), [100.0, 100.0])
    # the centroid of the square with its hole taken out: (0·4e6 − 200·4e4) / (4e6 − 4e4)
    np.testing.assert_allclose(zones.centroid_m([zone]), (-200.0 * 4e4 / (4e6 - 4e4), 0.0), atol=1e-9)


def test_a_disc_over_a_hole_reaches_outside_and_a_stray_hole_is_refused(tmp_path):
    from srtfs.analysis import zones
    from srtfs.errors import FormatError

    def square(half, cx=0.0):
        e = np.array([-half, half, half, -half]) + cx
        n = np.array([-half, -half, half, half])
        return e, n

    lake = zones.Polygon("lake", *square(300.0), *square(300.0))
    zone = zones.Polygon("z", *square(4000.0), *square(4000.0), holes=(lake,))
    plain = zones.Polygon("z", *square(4000.0), *square(4000.0))
    # a 2 km disc about a point 600 m from the lake's centre covers the whole lake: it reaches out
    # by the lake's depth in from its shore at its centre, 300 m
    np.testing.assert_allclose(zones.ring_excursion_m(600.0, 0.0, 2000.0, [zone]), 300.0, atol=1e-6)
    assert zones.ring_excursion_m(600.0, 0.0, 2000.0, [plain]) == 0.0
    assert zones.ring_excursion_m(2000.0, 2000.0, 500.0, [zone]) == 0.0  # a disc clear of the lake

    def ring(lons, lats):
        return " ".join(f"{a},{b}" for a, b in zip([*lons, lons[0]], [*lats, lats[0]], strict=True))

    kml = tmp_path / "stray.kml"
    kml.write_text('<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><name>box</name><Polygon>'
                   f"<outerBoundaryIs><LinearRing><coordinates>{ring([0, 1, 1, 0], [0, 0, 1, 1])}"
                   "</coordinates></LinearRing></outerBoundaryIs><innerBoundaryIs><LinearRing><coordinates>"
                   f"{ring([5, 6, 6, 5], [0, 0, 1, 1])}</coordinates></LinearRing></innerBoundaryIs>"
                   "</Polygon></Placemark></kml>")
    with pytest.raises(FormatError, match="box, hole 1: an inner boundary .* must lie inside"):
        zones.read_polygons(kml)
