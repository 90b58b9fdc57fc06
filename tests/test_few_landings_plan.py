"""Sweep points, optimize candidates and safety bodies of fewer than 3 successful landings: the
text tables mark their CEP (0 m from one landing, half the separation of two) as no landing
zone and say why in a note, the JSON keeps the numbers, a keep-in or avoid search never picks
a pointing on such a ring, and the optimize KML draws none."""

from __future__ import annotations

import io
import json
import math
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from srtfs.analysis import optimize as opt
from srtfs.analysis import zones
from srtfs.errors import RunError

K = "{http://www.opengis.net/kml/2.2}"
SITE = {"latitude_deg": 32.99, "longitude_deg": -106.97, "elevation_m": 1400.0}
TINY = pathlib.Path(__file__).parent / "data" / "tiny.yaml"


def _text(renderable, width: int = 140) -> str:
    from rich.console import Console

    out = io.StringIO()
    Console(file=out, width=width, color_system=None).print(renderable)
    return out.getvalue()


def _rows(text: str) -> dict[str, list[str]]:
    """Table rows by their first cell (cells split at runs of spaces)."""
    rows = {}
    for line in text.splitlines():
        cells = line.split()
        if cells:
            rows.setdefault(cells[0], cells)
    return rows


def _point(speed, succeeded, radii, bodies=None):
    out = {"vary": {"wind.speed": speed}, "flights": 50, "succeeded": succeeded,
           "apogee_agl_m": {"mean": 900.0, "std": 10.0},
           "mean_landing": {"east_m": 100.0 * speed, "north_m": 0.0},
           "landing_distance_m": {"mean": 100.0 * speed},
           "cep_m": dict(zip(("50", "90"), radii, strict=True))}
    if bodies:
        out["bodies"] = bodies
    return out


def test_the_sweep_table_marks_the_cep_of_fewer_than_3_landings_and_says_why():
    from srtfs.cli.plan import sweep_table

    nan = float("nan")
    result = {"points": [_point(1.0, 1, (0.0, 0.0)), _point(2.0, 2, (40.0, 40.0)),
                         _point(3.0, 50, (30.0, 80.0)), _point(4.0, 0, (nan, nan))]}
    text = _text(sweep_table(result))
    rows = _rows(text)
    assert rows["1"][-2:] == ["—*", "—*"] and rows["2"][-2:] == ["—*", "—*"], text
    assert rows["3"][-2:] == ["30", "80"] and rows["4"][-2:] == ["—", "—"], text
    note = " ".join(line for line in text.splitlines() if "landing zone" in line or "wind.speed=" in line)
    assert "fewer than 3 successful landings" in note, text
    assert "wind.speed=1 (1 landing)" in note and "wind.speed=2 (2 landings)" in note, text
    assert "wind.speed=3" not in note and "wind.speed=4" not in note, text
    every = _text(sweep_table({"points": [_point(3.0, 50, (30.0, 80.0))]}))
    assert "*" not in every and "fewer than" not in every, every


def test_the_sweep_table_of_a_lower_body_marks_that_body_s_few_landings():
    from srtfs.cli.plan import sweep_table

    booster = {"succeeded": 2, "apogee_agl_m": {"mean": 300.0, "std": 5.0},
               "mean_landing": {"east_m": 10.0, "north_m": 0.0}, "landing_distance_m": {"mean": 10.0},
               "cep_m": {"50": 12.0, "90": 12.0}}
    result = {"points": [_point(5.0, 50, (30.0, 80.0), {"booster": booster})]}
    top = _text(sweep_table(result))
    assert _rows(top)["5"][-2:] == ["30", "80"] and "fewer than" not in top, top
    low = _text(sweep_table(result, "booster"))
    assert _rows(low)["5"][-2:] == ["—*", "—*"], low
    assert "the booster" in low and "wind.speed=5 (2 landings)" in low, low


def _entry(succeeded, ring_m, measure):
    return {"mean_landing": {"east_m": 10.0, "north_m": 20.0}, "excursion_m": measure,
            "target_distance_m": 5.0, "cep_m": {"50": ring_m / 3, "90": ring_m / 2, "99": ring_m},
            "succeeded": succeeded, "failures": {"upper stage ignition failed": 50 - succeeded}}


def test_the_optimize_table_marks_a_pointing_of_fewer_than_3_landings():
    from srtfs.cli.plan import optimize_table

    result = {"objective": "keep_in", "best": {"launch.elevation": 84.0, "launch.azimuth": 90.0},
              **_entry(48, 300.0, 0.0),
              "baseline": {"launch.elevation": 85.0, "launch.azimuth": 0.0, **_entry(2, 60.0, 12.0)}}
    text = _text(optimize_table(result))
    rows = _rows(text)
    assert rows["best"][-4:] == ["100", "150", "300", "0.0"], text
    # the config's CEP and the keep-in measure of its ring (of 2 landings) are no zone
    assert rows["config"][-4:] == ["—*", "—*", "—*", "—*"], text
    assert "fewer than 3 successful landings" in text and "config (2 landings)" in text, text
    assert "best (" not in text, text
    # --target weighs the mean landing point alone: its distance stands
    aimed = {**result, "objective": "target"}
    assert _rows(_text(optimize_table(aimed)))["config"][-1] == "5.0"


def test_the_optimize_summary_says_the_config_s_ring_is_of_fewer_than_3_landings():
    # the line under the table quoted "config's pointing: 12 m outside" as a ring's measure
    # while the table marked that row's ring as no zone
    from srtfs.cli.plan import _verdict

    result = {"objective": "keep_in", "best": {"launch.elevation": 84.0, "launch.azimuth": 90.0},
              **_entry(48, 300.0, 0.0),
              "baseline": {"launch.elevation": 85.0, "launch.azimuth": 0.0, **_entry(2, 60.0, 12.0)}}
    line = _verdict(result)
    assert "config's pointing: 12 m outside" in line, line
    assert "2 landings" in line and "fewer than 3" in line, line
    avoid = {**result, "objective": "avoid", "clearance_m": 40.0,
             "baseline": {**result["baseline"], "clearance_m": -5.0}}
    line = _verdict(avoid)
    assert "config's pointing: -5 m" in line and "2 landings" in line and "fewer than 3" in line, line
    # a ring of 3 landings or more is a zone: nothing said
    enough = {**result, "baseline": {**result["baseline"], "succeeded": 3}}
    assert "fewer than" not in _verdict(enough) and "landings" not in _verdict(enough), _verdict(enough)
    # two bodies: the one whose ring is of too few landings is named
    booster, sustainer = _entry(1, 0.0, 30.0), _entry(40, 90.0, 12.0)
    two = {**result, "bodies": {"booster": _entry(40, 80.0, 0.0), "sustainer": _entry(48, 300.0, 0.0)},
           "body": "sustainer",
           "baseline": {**result["baseline"], "excursion_m": 30.0,
                        "bodies": {"booster": booster, "sustainer": sustainer}}}
    line = _verdict(two)
    assert "config's pointing: 30 m outside" in line, line
    assert "booster's" in line and "1 landing" in line and "fewer than 3" in line, line
    assert "40 landings" not in line, line


# --- the search ------------------------------------------------------------------------------

def _zone(east_m, north_m, ring_m, flights):
    return {"mean_landing": {"east_m": east_m, "north_m": north_m}, "cep_m": {"99": ring_m},
            "flights": flights, "failures": {}}


class _Batches:
    """Made-up batches of a two-stage config: ``zone(elevation, azimuth)`` gives each one."""

    key = staticmethod(opt.LandingEvaluator.key)

    def __init__(self, zone, flights=10):
        self.zone, self.flights = zone, flights

    def __call__(self, elevation_deg, azimuth_deg):
        return self.zone(*self.key(elevation_deg, azimuth_deg))


@pytest.fixture(scope="module")
def tiny_cfg():
    import srtfs

    return srtfs.load_config(TINY)


def _square(half_m):
    e = np.array([-1, 1, 1, -1]) * half_m
    n = np.array([-1, -1, 1, 1]) * half_m
    return zones.Polygon("square", e, n, e, n)


def test_a_booster_ring_of_one_landing_never_wins_a_keep_in(tiny_cfg):
    # the sustainer lands all 10 flights in the middle of a 400 m square at every pointing; the
    # booster's 10 landings ring 300 m (100 m outside the square) except at azimuth 90, where
    # one booster landed: its CEP99 of 0 m "fits", and that pointing won the search
    def zone(elevation_deg, azimuth_deg):
        one = azimuth_deg == 90.0
        booster = {**_zone(0.0, 0.0, 0.0 if one else 300.0, 1 if one else 10),
                   "failures": {"non-finite state (NaN or infinity)": 9} if one else {}}
        return {**_zone(0.0, 0.0, 50.0, 10), "body": "sustainer", "bodies": {"booster": booster}}

    objective = opt.Objective("keep_in", 0.0, 0.0, None, [_square(200.0)])
    value, metrics = opt.score(objective, zone(80.0, 90.0))
    assert value == math.inf and metrics["excursion_m"] == 0.0  # (the ring's measure stays reported)
    result = opt.optimize(tiny_cfg, objective, evaluator=_Batches(zone), elevation_deg=(80.0, 80.0),
                          azimuth_step_deg=90.0, refine_evaluations=0)
    assert result["best"]["launch.azimuth"] != 90.0
    assert result["bodies"]["booster"]["succeeded"] == 10
    np.testing.assert_allclose(result["excursion_m"], 100.0, atol=0.5)


@pytest.mark.parametrize("kind", ["keep_in", "avoid"])
def test_a_zone_search_where_every_pointing_landed_fewer_than_3_ends_saying_so(tiny_cfg, kind):
    # 8 of the 10 flights fail at every pointing (the same drawn failures): every CEP99 is half
    # the separation of the two landings, and the search picked among those rings
    def zone(elevation_deg, azimuth_deg):
        return {**_zone(100.0 * (azimuth_deg / 90.0), 0.0, 10.0 + azimuth_deg, 2),
                "failures": {"upper stage ignition failed": 8}, "body": "rocket", "bodies": {}}

    objective = opt.Objective(kind, 0.0, 0.0, None, [_square(200.0)])
    with pytest.raises(RunError, match=r"optimize: the rocket's CEP99 ring needs at least 3 successful "
                                       r"landings, and it had fewer at every pointing searched .*at the "
                                       r"config's: 2 of 10; 8 upper stage ignition failed"):
        opt.optimize(tiny_cfg, objective, evaluator=_Batches(zone), elevation_deg=(80.0, 80.0),
                     azimuth_step_deg=90.0, refine_evaluations=0)


def test_a_target_search_of_two_landings_still_aims_the_mean_point(tiny_cfg):
    # --target weighs no ring: two landings give a mean landing point to aim
    def zone(elevation_deg, azimuth_deg):
        return {**_zone(100.0 * math.sin(math.radians(azimuth_deg)), 0.0, 10.0, 2),
                "failures": {"upper stage ignition failed": 8}, "body": "rocket", "bodies": {}}

    result = opt.optimize(tiny_cfg, opt.Objective("target", 100.0, 0.0), evaluator=_Batches(zone),
                          elevation_deg=(80.0, 80.0), azimuth_step_deg=90.0, refine_evaluations=0)
    assert result["best"]["launch.azimuth"] == 90.0 and result["target_distance_m"] < 1e-6


def _keep_in_kml(path):
    import simplekml

    from srtfs import geo

    kml = simplekml.Kml()
    e, n = np.array([-1, 1, 1, -1, -1]) * 2000.0, np.array([-1, -1, 1, 1, -1]) * 2000.0
    lat, lon = geo.enu_to_geodetic(SITE["latitude_deg"], SITE["longitude_deg"], e, n)
    kml.newpolygon(name="zone", outerboundaryis=list(zip(lon, lat, strict=True)))
    kml.save(str(path))
    return path


@pytest.mark.parametrize("option", ["--keep-in", "--avoid"])
def test_a_zone_search_of_2_flights_a_candidate_is_refused_before_flying(tmp_path, capsys, option):
    from srtfs.cli import main

    kml = _keep_in_kml(tmp_path / "zone.kml")
    assert main(["optimize", str(TINY), option, str(kml), "--flights", "2", "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --flights 2:") and "at least 3 landings" in err, err
    assert len(err.splitlines()) == 1, err


def test_the_optimize_kml_draws_no_ring_of_fewer_than_3_landings(tmp_path):
    from srtfs.render.plan_kml import optimize_kml

    def entry(succeeded, ring_m):
        return {"mean_landing": {"east_m": 50.0, "north_m": 0.0},
                "cep_m": {"50": ring_m / 2, "90": ring_m, "99": ring_m}, "succeeded": succeeded}

    result = {"objective": "target", "best": {"launch.elevation": 84.0, "launch.azimuth": 90.0},
              **entry(2, 40.0), "baseline": {"launch.elevation": 85.0, "launch.azimuth": 0.0,
                                             **entry(10, 80.0)}}
    objective = opt.Objective("target", 0.0, 0.0, (SITE["latitude_deg"], SITE["longitude_deg"]))
    root = ET.parse(optimize_kml(tmp_path / "o.kml", result, SITE, objective)).getroot()
    names = [p.find(f"{K}name").text for p in root.iter(f"{K}Placemark")]
    assert "best mean landing" in names and not any(n.startswith("best CEP") for n in names), names
    assert "config CEP99 80 m" in names, names
    two = {**result, "bodies": {"sustainer": entry(10, 80.0), "booster": entry(1, 0.0)}}
    root = ET.parse(optimize_kml(tmp_path / "t.kml", two, SITE, objective)).getroot()
    names = [p.find(f"{K}name").text for p in root.iter(f"{K}Placemark")]
    assert "best booster mean landing" in names and "best sustainer CEP99 80 m" in names, names
    assert not any(n.startswith("best booster CEP") for n in names), names


# --- srtfs safety ------------------------------------------------------------------------------

def test_the_safety_table_marks_a_3_sigma_ellipse_of_fewer_than_3_landings():
    from srtfs.render.safety import safety_table

    def body(landings, major, minor):
        return {"flights": 10, "landings": landings, "apogee_agl_m_p99": 900.0,
                "quarter_altitude_radius_m": 457.2,
                "ellipse_3sigma": {"semi_major_m": major, "semi_minor_m": minor, "orientation_deg": 45.0,
                                   "center_east_m": 10.0, "center_north_m": 20.0},
                "max_landing_distance_m": 50.0, "outcomes": {"nominal": landings}}

    report = {"bodies": {"sustainer": body(10, 120.0, 60.0), "booster": body(2, 90.0, 0.0)}}
    text = _text(safety_table(report, "s.h5"))
    line = next(x for x in text.splitlines() if "semi-axes" in x)
    assert "120 × 60 m" in line and "—*" in line and "90 × 0" not in line, text
    assert "fewer than 3 landings" in text and "booster (2 landings)" in text, text
    json.dumps(report)  # (the report itself is left as it is)
    whole = _text(safety_table({"bodies": {"sustainer": body(10, 120.0, 60.0)}}, "s.h5"))
    assert "—*" not in whole and "fewer than" not in whole, whole
