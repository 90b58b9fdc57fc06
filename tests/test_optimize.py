"""srtfs optimize: polygon geometry, the pointing search and the command."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
import pytest
import simplekml
from hypothesis import given, settings
from hypothesis import strategies as st

import srtfs
from srtfs import geo
from srtfs.analysis import optimize as opt
from srtfs.analysis import zones
from srtfs.cli import main
from srtfs.errors import FormatError, InputError, RunError

# The same small rocket as tests/test_sweep.py: wind 6 m/s FROM the east (90°), the config's
# rail points north at 85°: a cross wind. Drift under the drogue carries it ~200 m west.
TINY_YAML = (pathlib.Path(__file__).parent / "data" / "tiny.yaml").read_text(encoding="utf-8")
WIND_FROM_DEG = 90.0
# A coarse search the tests can afford: rail at 80°, azimuth every 90°.
SEARCH = {"elevation_deg": (80.0, 80.0), "azimuth_deg": (0.0, 360.0), "azimuth_step_deg": 90.0}


def _square(half_m: float, east0_m: float = 0.0, north0_m: float = 0.0) -> zones.Polygon:
    e = np.array([-1, 1, 1, -1]) * half_m + east0_m
    n = np.array([-1, -1, 1, 1]) * half_m + north0_m
    return zones.Polygon("square", e, n, e, n)


# --- geometry ------------------------------------------------------------------------------

def test_signed_distance_of_a_square():
    sq = _square(5.0)
    # inside: distance to the nearest side; outside: to the nearest side or corner (hand values)
    np.testing.assert_allclose(zones.signed_distance_m([0, 4, 8, 8], [0, 0, 0, 9], sq),
                               [5.0, 1.0, -3.0, -5.0], atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(x=st.floats(-20, 20), y=st.floats(-20, 20))
def test_containment_matches_the_rectangle(x, y):
    sq = _square(5.0, 2.0, -1.0)
    inside = abs(x - 2.0) < 5.0 and abs(y + 1.0) < 5.0
    on_edge = min(abs(abs(x - 2.0) - 5.0), abs(abs(y + 1.0) - 5.0)) < 1e-9
    if not on_edge:
        assert bool(zones.contains(x, y, sq)[0]) == inside


def test_ring_excursion_and_clearance():
    sq = _square(5.0)
    assert zones.ring_excursion_m(0.0, 0.0, 3.0, [sq]) == 0.0
    # radius 7 about the centre pokes 7 − 5 = 2 m past each side (the corners are 7.07 m away)
    np.testing.assert_allclose(zones.ring_excursion_m(0.0, 0.0, 7.0, [sq]), 2.0, atol=1e-3)
    # a zone of two squares side by side: a ring straddling their common edge is inside
    right = _square(5.0, 10.0)
    assert zones.ring_excursion_m(5.0, 0.0, 4.0, [sq, right]) == 0.0
    np.testing.assert_allclose(zones.ring_clearance_m(20.0, 0.0, 5.0, [sq]), 10.0, atol=1e-12)
    np.testing.assert_allclose(zones.ring_clearance_m(0.0, 0.0, 1.0, [sq]), -6.0, atol=1e-12)
    corner_gap = math.hypot(3.0, 4.0) - 2.0  # centre (8, 9) to the corner (5, 5), radius 2
    np.testing.assert_allclose(zones.ring_clearance_m(8.0, 9.0, 2.0, [sq]), corner_gap)


def test_centroid_of_an_l_shape():
    # L of two unit-height rectangles: [0,2]x[0,1] (area 2, centre (1, .5)) and [0,1]x[1,2]
    # (area 1, centre (.5, 1.5)): centroid ((2 + .5)/3, (1 + 1.5)/3)
    e = np.array([0, 2, 2, 1, 1, 0], float)
    n = np.array([0, 0, 1, 1, 2, 2], float)
    poly = zones.Polygon("L", e, n, e, n)
    np.testing.assert_allclose(zones.centroid_m([poly]), (2.5 / 3, 2.5 / 3), atol=1e-12)


def _write_kml(path, site, squares: list[tuple[float, float, float]]):
    """A KML as a user makes it (simplekml), squares (east0, north0, half) about the site."""
    kml = simplekml.Kml()
    for i, (e0, n0, half) in enumerate(squares):
        e = np.array([-1, 1, 1, -1, -1]) * half + e0
        n = np.array([-1, -1, 1, 1, -1]) * half + n0
        lat, lon = geo.enu_to_geodetic(site[0], site[1], e, n)
        kml.newpolygon(name=f"zone {i}", outerboundaryis=list(zip(lon, lat, strict=True)))
    kml.save(str(path))
    return path


def test_read_polygons_simplekml_and_bare_kml(tmp_path):
    path = _write_kml(tmp_path / "z.kml", (40.0, -105.0), [(0, 0, 100), (500, 0, 50)])
    polys = zones.to_enu(zones.read_polygons(path), {"latitude_deg": 40.0,
                                                     "longitude_deg": -105.0})
    assert [p.name for p in polys] == ["zone 0", "zone 1"]
    np.testing.assert_allclose(polys[1].east_m, [450, 550, 550, 450], atol=1e-3)
    bare = tmp_path / "bare.kml"  # no namespace, no Placemark name
    bare.write_text("<kml><Polygon><outerBoundaryIs><LinearRing><coordinates>"
                    "0,0 1,0 1,1 0,0</coordinates></LinearRing></outerBoundaryIs></Polygon></kml>")
    (p,) = zones.read_polygons(bare)
    assert p.name == "polygon 1" and p.lon_deg.tolist() == [0, 1, 1]
    empty = tmp_path / "empty.kml"
    empty.write_text("<kml><Document/></kml>")
    with pytest.raises(FormatError, match="no Polygon"):
        zones.read_polygons(empty)


def test_parse_range():
    assert opt.parse_range("80:90", "--elevation", 0, 90) == (80.0, 90.0)
    assert opt.parse_range("85", "--elevation", 0, 90) == (85.0, 85.0)
    with pytest.raises(InputError, match="--elevation"):
        opt.parse_range("85:95", "--elevation", 0, 90)
    with pytest.raises(InputError, match="--azimuth"):
        opt.parse_range("north", "--azimuth", -360, 720)



def test_parse_range_takes_units_as_a_list_does():
    """A unit after the last value applies to the bare ones; each value may carry its own."""
    assert opt.parse_range("80:90 deg", "--elevation", 0, 90) == (80.0, 90.0)
    lo, hi = opt.parse_range("1.4:1.5 rad", "--elevation", 0, 90)
    assert lo == pytest.approx(math.degrees(1.4)) and hi == pytest.approx(math.degrees(1.5))
    assert opt.parse_range("85 degree", "--elevation", 0, 90) == (85.0, 85.0)
    assert opt.parse_range("1.5 rad:90", "--elevation", 0, 90)[0] == pytest.approx(math.degrees(1.5))
    with pytest.raises(InputError, match="--elevation: expected an angle"):
        opt.parse_range("80:90 m", "--elevation", 0, 90)
    with pytest.raises(InputError, match="--azimuth"):
        opt.parse_range("nan", "--azimuth", -360, 720)

def test_coarse_grid():
    grid = opt.coarse_grid((80, 90), (0, 360), 30)
    assert len(grid) == 3 * 12 and (85.0, 330.0) in grid and (80.0, 360.0) not in grid
    assert opt.coarse_grid((85, 85), (30, 90), 30) == [(85, 30), (85, 60), (85, 90)]


# --- the search ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tiny_cfg(tmp_path_factory):
    path = tmp_path_factory.mktemp("opt") / "tiny.yaml"
    # the planar model: these tests check the search against the drift geometry of a rocket that
    # flies in its rail's plane (the 3-D model's weathercocking moves the zones; test_engine_*)
    path.write_text(TINY_YAML.replace("max_time: 200 s}", "max_time: 200 s, model: planar}"),
                    encoding="utf-8")
    return srtfs.load_config(path)


@pytest.fixture(scope="module")
def evaluator(tiny_cfg):
    """One memo of landing zones shared by the tests (same seed: common random numbers)."""
    return opt.LandingEvaluator(tiny_cfg, flights=10, seed=1, workers=1)


def _bearing_gap_deg(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def test_target_at_the_pad_points_into_the_wind(tiny_cfg, evaluator):
    objective = opt.target_objective(tiny_cfg, tiny_cfg.site.latitude, tiny_cfg.site.longitude)
    np.testing.assert_allclose([objective.target_east_m, objective.target_north_m], 0, atol=1e-6)
    result = opt.optimize(tiny_cfg, objective, evaluator=evaluator, refine_evaluations=4,
                          **SEARCH)
    assert _bearing_gap_deg(result["best"]["launch.azimuth"], WIND_FROM_DEG) < 45.0
    assert result["best"]["launch.elevation"] == 80.0
    assert result["target_distance_m"] < 0.6 * result["baseline"]["target_distance_m"]
    assert result["baseline"]["launch.elevation"] == 85.0
    assert result["baseline"]["launch.azimuth"] == 0.0
    assert result["evaluated"] >= 5


def test_newton_steps_land_on_a_reachable_target(tiny_cfg, evaluator):
    # the landing point of an off-grid pointing is a target the search can reach exactly: its
    # Newton steps on the landing point get there in a few batches (a simplex in (elevation,
    # azimuth) crept 16 batches and stopped 18 m short on the example)
    from srtfs import geo

    aim = evaluator(83.3, 121.7)["mean_landing"]
    lat, lon = geo.enu_to_geodetic(tiny_cfg.site.latitude, tiny_cfg.site.longitude, aim["east_m"],
                                   aim["north_m"])
    objective = opt.target_objective(tiny_cfg, float(np.ravel(lat)[0]), float(np.ravel(lon)[0]))
    result = opt.optimize(tiny_cfg, objective, evaluator=evaluator, refine_evaluations=12,
                          elevation_deg=(80.0, 90.0), azimuth_deg=(0.0, 360.0), azimuth_step_deg=90.0)
    assert result["target_distance_m"] <= opt.AIM_TOL_M, result
    assert result["refine"]["converged"] and 1 <= result["refine"]["evaluations"] <= 8, result["refine"]
    assert result["succeeded"] + sum(result["failures"].values()) == result["flights"]
    assert abs(result["best"]["launch.elevation"] - 83.3) < 0.2
    assert _bearing_gap_deg(result["best"]["launch.azimuth"], 121.7) < 1.0


def test_keep_in_chooses_the_pointing_whose_cep99_fits(tiny_cfg, evaluator, tmp_path):
    site = (tiny_cfg.site.latitude, tiny_cfg.site.longitude)
    upwind = evaluator(80.0, 90.0)["mean_landing"]  # where the into-the-wind pointing lands
    kml = _write_kml(tmp_path / "zone.kml", site, [(upwind["east_m"], upwind["north_m"], 80.0)])
    objective = opt.zone_objective(tiny_cfg, "keep_in", kml)
    result = opt.optimize(tiny_cfg, objective, evaluator=evaluator, refine_evaluations=0,
                          **SEARCH)
    assert result["best"] == {"launch.elevation": 80.0, "launch.azimuth": 90.0}
    assert result["excursion_m"] == 0.0
    assert result["baseline"]["excursion_m"] > 50.0  # the config's pointing lands ~150 m away


def test_avoid_keeps_cep99_off_the_hazard(tiny_cfg, evaluator, tmp_path):
    site = (tiny_cfg.site.latitude, tiny_cfg.site.longitude)
    downwind = evaluator(85.0, 0.0)["mean_landing"]  # the config's own landing zone
    kml = _write_kml(tmp_path / "hazard.kml", site,
                     [(downwind["east_m"], downwind["north_m"], 60.0)])
    objective = opt.zone_objective(tiny_cfg, "avoid", kml)
    result = opt.optimize(tiny_cfg, objective, evaluator=evaluator, refine_evaluations=0,
                          **SEARCH)
    assert result["clearance_m"] > 0.0 > result["baseline"]["clearance_m"]
    assert _bearing_gap_deg(result["best"]["launch.azimuth"], WIND_FROM_DEG) < 45.0


# --- the command -----------------------------------------------------------------------------

def test_optimize_command_json(tiny_cfg, evaluator, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(opt, "LandingEvaluator", lambda *a, **k: evaluator)
    kml = tmp_path / "best.kml"
    rc = main(["optimize", str(tiny_cfg.source_path), "--target", "40.0,-105.0",
               "--elevation", "80", "--azimuth-step", "90", "--refine", "0", "--flights", "10",
               "--kml", str(kml), "--json"])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert {"best", "mean_landing", "target_distance_m", "cep_m", "evaluated",
            "baseline"} <= set(data)
    assert set(data["best"]) == {"launch.elevation", "launch.azimuth"}
    assert set(data["cep_m"]) == {"50", "90", "99"}
    assert {"latitude_deg", "longitude_deg", "east_m", "north_m"} == set(data["mean_landing"])
    assert "Recovery target" in kml.read_text()


@pytest.mark.parametrize("args", [
    [],
    ["--target", "40,-105", "--avoid", "x.kml"],
    ["--target", "forty,-105"],
    ["--target", "40,-105", "--elevation", "80:95"],
])
def test_optimize_usage_errors_exit_2(tiny_cfg, capsys, args):
    assert main(["optimize", str(tiny_cfg.source_path), *args]) == 2
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.parametrize(("target", "words"), [("95,0", "--target: latitude 95 is outside -90..90 degrees"),
                                               ("32.99,200", "--target: longitude 200 is outside -180..180")])
def test_optimize_target_out_of_range_names_the_bound(tiny_cfg, capsys, target, words):
    assert main(["optimize", str(tiny_cfg.source_path), "--target", target]) == 2
    assert words in capsys.readouterr().err


def test_optimize_target_and_azimuth_step_take_angles_with_units(tiny_cfg, capsys, monkeypatch):
    seen = {}

    def search(cfg, objective, elevation_deg, azimuth_deg, **kw):
        seen.update(target=objective.target_deg, step=kw["azimuth_step_deg"])
        raise RunError("stop here")

    monkeypatch.setattr(opt, "optimize", search)
    assert main(["optimize", str(tiny_cfg.source_path), "--target", "40 deg,-105 deg",
                 "--azimuth-step", "0.25 rad"]) == 1
    assert seen["target"] == pytest.approx((40.0, -105.0))
    assert seen["step"] == pytest.approx(math.degrees(0.25))
    assert main(["optimize", str(tiny_cfg.source_path), "--target", "40,-105", "--azimuth-step", "45"]) == 1
    assert seen["step"] == 45.0  # bare: degrees, as before
    capsys.readouterr()
    for option, value, words in [("--target", "40 m,-105", "(a length)"),
                                 ("--azimuth-step", "45 m", "(a length)"),
                                 ("--azimuth-step", "0.5 deg", "at least 1 deg")]:
        extra = [] if option == "--target" else ["--target", "40,-105"]
        assert main(["optimize", str(tiny_cfg.source_path), option, value, *extra]) == 2
        err = " ".join(capsys.readouterr().err.split())
        assert f"{option}: " in err and words in err and "Traceback" not in err, err


EXAMPLE = pathlib.Path(__file__).parents[1] / "configs" / "example.yaml"


def test_elevation_search_keeps_the_elevation_dispersion_valid():
    """The example disperses launch.elevation normally with σ 0.5 deg (a ±5σ band of 2.5 deg):
    a candidate above 87.5 deg would draw past 90 deg, so the search stops there; the example's
    own optimize then runs (it failed on its first batch at 90 deg before)."""
    cfg = srtfs.load_config(EXAMPLE)
    assert opt.feasible_elevations(cfg, (80.0, 90.0)) == pytest.approx((80.0, 87.5), abs=1e-6)
    assert opt.feasible_elevations(cfg, (70.0, 85.0)) == pytest.approx((70.0, 85.0))
    with pytest.raises(InputError, match="launch.elevation"):
        opt.feasible_elevations(cfg, (88.0, 90.0))


def test_the_python_api_checks_as_the_command(tiny_cfg, evaluator):
    with pytest.raises(InputError, match="latitude 140 is outside -90..90"):
        opt.target_objective(tiny_cfg, 140.0, -105.0)
    with pytest.raises(InputError, match="latitude nan"):
        opt.target_objective(tiny_cfg, float("nan"), -105.0)
    objective = opt.target_objective(tiny_cfg, tiny_cfg.site.latitude, tiny_cfg.site.longitude)
    with pytest.raises(InputError, match="--elevation: '88.0:80.0' must satisfy"):
        opt.optimize(tiny_cfg, objective, evaluator=evaluator, elevation_deg=(88.0, 80.0))


def test_both_angles_fixed_has_nothing_to_refine(tiny_cfg, evaluator):
    objective = opt.target_objective(tiny_cfg, tiny_cfg.site.latitude, tiny_cfg.site.longitude)
    result = opt.optimize(tiny_cfg, objective, evaluator=evaluator, elevation_deg=(80.0, 80.0),
                          azimuth_deg=(90.0, 90.0))
    assert result["refine"] == {"evaluations": 0, "converged": True, "limit": opt.REFINE_EVALUATIONS}


# --- multi-stage: every body that comes down ---------------------------------------------------

def _zone(east_m: float, north_m: float, ring_m: float, flights: int = 5) -> dict:
    return {"mean_landing": {"east_m": east_m, "north_m": north_m}, "cep_m": {"99": ring_m},
            "flights": flights, "failures": {}}


def test_keep_in_and_avoid_weigh_the_worst_body():
    # the sustainer's CEP99 ring (radius 50 m about the zone's centre) fits in a 400 m square;
    # the booster's (50 m about 1000 m east) is 850 m out of it: the pointing is 850 m outside
    batch = {**_zone(0.0, 0.0, 50.0), "body": "sustainer", "bodies": {"booster": _zone(1000.0, 0.0, 50.0)}}
    zone = opt.Objective("keep_in", 0.0, 0.0, None, [_square(200.0)])
    value, metrics = opt.score(zone, batch)
    np.testing.assert_allclose(metrics["excursion_m"], 1000.0 + 50.0 - 200.0, rtol=1e-3)
    assert metrics["bodies"]["sustainer"]["excursion_m"] == 0.0
    assert value >= opt.KEEP_IN_WEIGHT * 800.0
    only_top = opt.Objective("keep_in", 0.0, 0.0, None, [_square(200.0)], body="sustainer")
    assert opt.score(only_top, batch)[1]["excursion_m"] == 0.0
    # a hazard under the booster's landings: overlapped by 250 m (its centre 200 m inside + 50 m)
    hazard = opt.Objective("avoid", polygons=[_square(200.0, 1000.0)])
    np.testing.assert_allclose(opt.score(hazard, batch)[1]["clearance_m"], -250.0, atol=1e-9)
    # a body without a successful landing has no ring to weigh; aimed at, the pointing is the worst
    batch["bodies"]["booster"] = {**_zone(math.nan, math.nan, math.nan, 0), "mean_landing": None, "cep_m": None}
    assert opt.score(zone, batch)[1]["excursion_m"] == 0.0
    assert opt.score(opt.Objective("target", 0.0, 0.0, body="booster"), batch)[0] == math.inf


@pytest.fixture(scope="module")
def two_stage(tmp_path_factory):
    from stagekit import certain_two_stage

    return certain_two_stage(tmp_path_factory.mktemp("two"))


def test_optimize_on_stages_scores_every_body(two_stage, tmp_path, capsys):
    """keep-in: a zone about the sustainer's landing that the booster misses: the command's
    excursion is the booster's; --target with --body aims the booster."""
    fixed = ["--elevation", "87", "--azimuth", "90", "--flights", "3", "--workers", "1", "--json"]
    assert main(["optimize", str(two_stage), "--target", "32.99,-106.97", *fixed]) == 0
    first = json.loads(capsys.readouterr().out)
    top, booster = first["bodies"]["sustainer"], first["bodies"]["booster"]
    assert first["body"] == "sustainer" and top["succeeded"] == booster["succeeded"] == 3
    assert first["mean_landing"] == top["mean_landing"]
    # the booster comes down short of the sustainer, downwind (east) of the pad
    assert 200.0 < top["mean_landing"]["east_m"] - booster["mean_landing"]["east_m"]
    site = (32.99, -106.97)
    kml = _write_kml(tmp_path / "zone.kml", site, [(top["mean_landing"]["east_m"],
                                                     top["mean_landing"]["north_m"], 2.0 * top["cep_m"]["99"])])
    assert main(["optimize", str(two_stage), "--keep-in", str(kml), *fixed]) == 0
    kept = json.loads(capsys.readouterr().out)
    assert kept["bodies"]["sustainer"]["excursion_m"] == 0.0 < kept["bodies"]["booster"]["excursion_m"]
    assert kept["excursion_m"] == kept["bodies"]["booster"]["excursion_m"]
    assert main(["optimize", str(two_stage), "--keep-in", str(kml), *fixed[:-1]]) == 0
    text = capsys.readouterr().out
    assert "best: booster" in text and "every body's (sustainer, booster) CEP99 ring" in text
    assert "m outside the zone (the booster's)" in text
    assert main(["optimize", str(two_stage), "--keep-in", str(kml), "--body", "sustainer", *fixed]) == 0
    assert json.loads(capsys.readouterr().out)["excursion_m"] == 0.0
    lat, lon = geo.enu_to_geodetic(*site, booster["mean_landing"]["east_m"], booster["mean_landing"]["north_m"])
    aim = f"{float(np.ravel(lat)[0])},{float(np.ravel(lon)[0])}"
    assert main(["optimize", str(two_stage), "--target", aim, "--body", "booster", *fixed]) == 0
    aimed = json.loads(capsys.readouterr().out)
    assert aimed["body"] == "booster" and aimed["target_distance_m"] < 1.0
    assert aimed["mean_landing"] == aimed["bodies"]["booster"]["mean_landing"]
    assert main(["optimize", str(two_stage), "--target", aim, "--body", "payload", *fixed]) == 2
    assert "--body: the config has no body named 'payload' (bodies: sustainer, booster)" in capsys.readouterr().err


class _Zones:
    """An evaluator of made-up batches: ``zone(elevation, azimuth)`` gives each pointing's."""

    flights = 10
    key = staticmethod(opt.LandingEvaluator.key)

    def __init__(self, zone):
        self.zone = zone

    def __call__(self, elevation_deg, azimuth_deg):
        return {**self.zone(*self.key(elevation_deg, azimuth_deg)), "body": "rocket", "bodies": {}}


def test_a_pointing_that_loses_flights_ranks_behind_one_that_loses_none(tiny_cfg):
    # below 85° half the flights are lost (an upper stage inhibited by its tilt, say) but the
    # others land on the target; from 85° up every flight lands, 500 m off: the search keeps them
    def zone(elevation_deg, azimuth_deg):
        lost = 5 if elevation_deg < 85.0 else 0
        return {**_zone(0.0 if lost else 500.0, 0.0, 50.0, 10 - lost),
                "failures": {"upper stage not ignited: tilt beyond ignition.max_tilt": lost} if lost else {}}

    objective = opt.Objective("target", 0.0, 0.0)
    result = opt.optimize(tiny_cfg, objective, evaluator=_Zones(zone), elevation_deg=(80.0, 90.0),
                          azimuth_step_deg=90.0, refine_evaluations=0)
    assert result["best"]["launch.elevation"] >= 85.0 and result["failures"] == {}
    value, _ = opt.score(objective, _Zones(zone)(80.0, 0.0))
    np.testing.assert_allclose(value, opt.LOST_WEIGHT * 0.5)
    # a pointing that lost every flight has no zone: behind all; when all did, nothing to choose
    assert opt.score(objective, {**_zone(0, 0, 0, 0), "mean_landing": None})[0] == math.inf
    with pytest.raises(RunError, match=r"optimize: the rocket's flights failed at every pointing searched .*at "
                                       r"the config's: 10 never left the rail"):
        opt.optimize(tiny_cfg, objective, evaluator=_Zones(lambda e, a: {
            **_zone(0, 0, 0, 0), "mean_landing": None, "cep_m": None, "failures": {"never left the rail": 10}}),
            elevation_deg=(80.0, 90.0), azimuth_step_deg=90.0, refine_evaluations=0)


def test_newton_steps_into_pointings_that_lose_flights_stop_and_the_refinement_goes_on(tiny_cfg):
    # the landing moves 100 m east per degree of tilt to the east; beyond 7 deg of tilt half the
    # flights are lost (an upper stage's max_tilt) while the rest land on the aim: the steps
    # stopped there and said the aim was reached, and the config's pointing came out best
    def zone(elevation_deg, azimuth_deg):
        tilt = 90.0 - elevation_deg
        east, north = 100.0 * tilt * math.sin(math.radians(azimuth_deg)), 100.0 * tilt * math.cos(
            math.radians(azimuth_deg))
        lost = 5 if tilt > 7.0 else 0
        return {**_zone(east, north, 20.0, 10 - lost), "failures": {"inhibited": lost} if lost else {}}

    objective = opt.Objective("target", 1000.0, 0.0)
    result = opt.optimize(tiny_cfg, objective, evaluator=_Zones(zone), elevation_deg=(70.0, 90.0),
                          azimuth_step_deg=90.0, refine_evaluations=16)
    assert result["failures"] == {}
    assert 90.0 - result["best"]["launch.elevation"] <= 7.0 + 1e-9
    # 300 m is the nearest a pointing that loses nothing lands; the grid's best was 500 m off
    assert 300.0 - 1e-6 <= result["target_distance_m"] < 450.0
    assert result["refine"]["evaluations"] > 2


def test_a_best_pointing_farther_than_the_config_s_says_farther():
    # the config's own pointing outside the range searched can land nearer: "-1,362 m closer" before
    from srtfs.cli.plan import _verdict

    result = {"objective": "target", "target_distance_m": 1907.0, "baseline": {"target_distance_m": 545.0}}
    assert _verdict(result) == "lands 1,907 m from the target, 1,362 m farther than the config's pointing (545 m)"
    result["target_distance_m"] = 100.0
    assert _verdict(result) == "lands 100 m from the target, 445 m closer than the config's pointing (545 m)"


def test_a_target_out_of_reach_is_said_so():
    # a target 996 km away, the best pointing 996 km from it: no longer search can help (the
    # note had offered --refine 32); a target 1 km away missed by 20 m is no such case
    from srtfs.analysis.optimize import Objective
    from srtfs.cli.plan import _beyond_reach

    def result(kind, key, best, config):
        return {"objective": kind, key: best, "baseline": {key: config}}

    far = Objective("target", target_east_m=0.0, target_north_m=996_000.0)
    said = _beyond_reach(result("target", "target_distance_m", 995_900.0, 996_045.0), far)
    assert said is not None and "beyond reach" in said and "996,000 m from the pad" in said
    near = Objective("target", target_east_m=600.0, target_north_m=800.0)
    assert _beyond_reach(result("target", "target_distance_m", 20.0, 900.0), near) is None
    # a target at the pad, the best 116 m from it against the config's 953 m: reached as near
    # as the wind allows, not beyond reach (a false alarm before)
    pad = Objective("target", target_east_m=0.0, target_north_m=0.0)
    assert _beyond_reach(result("target", "target_distance_m", 116.0, 953.0), pad) is None
    zone = Objective("keep_in", target_east_m=3000.0, target_north_m=4000.0)
    assert "keep-in zone" in _beyond_reach(result("keep_in", "excursion_m", 4899.0, 4950.0), zone)
    assert _beyond_reach({"objective": "avoid", "clearance_m": -5.0}, zone) is None
