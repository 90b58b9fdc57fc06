"""A landing zone of too few landings (1, 2) or of landings at one point or on one line: the
KML and the landing scatter draw no ring of 0 m and no ellipse without width, their legends
name only what is drawn, and the CEP table, the KML and the run summary say why."""

from __future__ import annotations

import json
import types
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from srtfs import geo
from srtfs.analysis.cep import (
    MIN_ZONE_LANDINGS,
    dispersion_ellipses,
    drawn_ellipses,
    drawn_rings,
    landing_geodetic,
    landing_zone,
    ring_index,
    successful_landings,
)
from srtfs.render.kml import landing_kml

K = "{http://www.opengis.net/kml/2.2}"
SITE = {"latitude_deg": 32.99, "longitude_deg": -106.97, "elevation_m": 1400.0}


def _zone_kml(tmp_path, east, north, levels=(25, 50, 75, 90, 95, 99)):
    east, north = np.asarray(east, float), np.asarray(north, float)
    res = types.SimpleNamespace(events={"landing_east_m": east, "landing_north_m": north},
                                status=np.zeros(east.size, np.int8), site=SITE)
    zone = landing_zone(res, levels=levels)
    e, n, idx = successful_landings(res)
    lat, lon = landing_geodetic(res, idx)
    path = landing_kml(tmp_path / "z.kml", zone, SITE, (lat, lon, ring_index(e, n, zone), idx))
    return ET.parse(path).getroot(), zone


def _folders(element) -> dict:
    return {f.find(f"{K}name").text: f for f in element.iter(f"{K}Folder")}


def _names(folder) -> list[str]:
    return [p.find(f"{K}name").text for p in folder.findall(f"{K}Placemark")]


def _radii_m(root, zone) -> list[float]:
    """Radius of every polygon drawn, about the mean landing point (m)."""
    mean = zone["mean_landing"]
    out = []
    for pol in root.iter(f"{K}Polygon"):
        xyz = np.array([[float(v) for v in c.split(",")] for c in
                        pol.find(f".//{K}coordinates").text.split()])
        east, north = geo.geodetic_to_enu(mean["latitude_deg"], mean["longitude_deg"],
                                          xyz[:, 1], xyz[:, 0])
        out.append(float(np.hypot(east, north).max()))
    return out


def test_a_lone_landing_is_drawn_without_rings_or_ellipses(tmp_path):
    root, zone = _zone_kml(tmp_path, [800.0], [-300.0])
    assert not list(root.iter(f"{K}Polygon"))  # it drew six rings of 0 m
    folders = _folders(root)
    assert "CEP rings" not in folders and "Dispersion ellipses" not in folders
    (mark,) = folders["Landing points"].findall(f"{K}Placemark")
    lat, lon = geo.enu_to_geodetic(SITE["latitude_deg"], SITE["longitude_deg"], 800.0, -300.0)
    xyz = [float(v) for v in mark.find(f".//{K}coordinates").text.split(",")]
    np.testing.assert_allclose(xyz[:2], [float(np.ravel(lon)[0]), float(np.ravel(lat)[0])],
                               atol=1e-9)
    assert "CEP" not in (mark.find(f"{K}description").text or "")  # no "inside CEP25"
    text = root.find(f"{K}Document/{K}description").text
    assert text.startswith("1 successful landing.") and "at least 3 landings" in text, text


def test_two_landings_draw_their_mean_and_say_every_cep_is_half_their_separation(tmp_path):
    root, zone = _zone_kml(tmp_path, [0.0, 300.0], [0.0, 400.0])  # 500 m apart
    assert not list(root.iter(f"{K}Polygon"))
    folders = _folders(root)
    assert _names(folders["CEP rings"]) == ["Mean landing point"]
    assert "Dispersion ellipses" not in folders
    np.testing.assert_allclose(list(zone["cep_m"].values()), 250.0, rtol=1e-9)
    assert "half their separation, 250.0 m" in folders["CEP rings"].find(f"{K}description").text


def test_no_ring_of_zero_metres_and_the_landing_colours_name_only_drawn_rings(tmp_path):
    # three landings on the mean point, two 100 m either side of it on an east-west line:
    # radii 0, 0, 0, 100, 100 m, so CEP25 = CEP50 = 0 m and CEP75 = CEP90 = 100 m
    east, north = [0.0, 0.0, 0.0, 100.0, -100.0], [0.0] * 5
    root, zone = _zone_kml(tmp_path, east, north, levels=(25, 50, 75, 90))
    folders = _folders(root)
    rings = [n for n in _names(folders["CEP rings"]) if n != "Mean landing point"]
    assert rings == ["CEP75 100 m", "CEP90 100 m"]
    np.testing.assert_allclose(_radii_m(root, zone), 100.0, rtol=1e-3)
    assert "Dispersion ellipses" not in folders  # on one line: no width
    where = {p.find(f"{K}description").text for p in folders["Landing points"].findall(f"{K}Placemark")}
    assert where == {"inside CEP75"}
    note = folders["CEP rings"].find(f"{K}description").text
    assert "CEP25, CEP50 are 0 m: not drawn" in note and "one line" in note, note


def test_landings_at_one_point_draw_nothing_around_it(tmp_path):
    root, zone = _zone_kml(tmp_path, [120.0] * 4, [-80.0] * 4)
    assert not list(root.iter(f"{K}Polygon"))
    assert "Every landing at one point" in root.find(f"{K}Document/{K}description").text


def test_a_normal_scatter_draws_every_ring_and_ellipse(tmp_path):
    rng = np.random.default_rng(11)
    root, zone = _zone_kml(tmp_path, rng.normal(300.0, 80.0, 400), rng.normal(0.0, 40.0, 400))
    folders = _folders(root)
    assert len(_names(folders["CEP rings"])) == 1 + 6 and len(_names(folders["Dispersion ellipses"])) == 3
    assert root.find(f"{K}Document/{K}description").text == "400 successful landings"
    assert drawn_rings(zone) == sorted(zone["cep_m"].items(), key=lambda kv: kv[1])


def test_two_landings_have_a_flat_ellipse_without_rounding_noise():
    # two points: the sample covariance (ddof=1) has rank 1; its variance along their line is
    # d²/2, so the 1σ semi-major axis is d/√2 and the semi-minor is 0 (it read 9.5e-7 m)
    rng = np.random.default_rng(1)
    for _ in range(100):
        east, north = rng.normal(1000.0, 100.0, 2), rng.normal(0.0, 100.0, 2)
        e = dispersion_ellipses(east, north, (1,))[0]
        assert e["semi_minor_m"] == 0.0
        np.testing.assert_allclose(e["semi_major_m"], np.hypot(*np.diff([east, north])) / np.sqrt(2),
                                   rtol=1e-9)
    zone = {"flights": 5, "cep_m": {"50": 10.0}, "ellipses": dispersion_ellipses(
        [0.0, 1.0, 2.0, 3.0, 4.0], [0.0, 2.0, 4.0, 6.0, 8.0])}  # five on one line
    assert drawn_ellipses(zone) == []
    assert MIN_ZONE_LANDINGS == 3


@pytest.fixture
def figures(monkeypatch):
    """The figures the plots module saves, kept (not written) to read their legends."""
    from srtfs.render import plots

    kept = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: kept.append(fig) or path)
    return plots, kept


def _legend(fig) -> list[str]:
    return fig.axes[0].get_legend_handles_labels()[1]


def test_a_lone_landing_scatter_names_no_ring_and_an_envelope_of_one_flight_no_sigma(figures):
    plots, kept = figures
    zone = {"flights": 1, "mean_landing": {"east_m": 800.0, "north_m": -300.0},
            "cep_m": {"50": 0.0, "90": 0.0}, "ellipses": dispersion_ellipses([800.0], [-300.0])}
    plots.landing_scatter([800.0], [-300.0], zone, "scatter.png")
    assert _legend(kept[-1]) == ["landings", "launch pad", "mean landing"]
    t = np.linspace(0.0, 10.0, 11)
    one = {"mean": t, "std": np.full(t.size, np.nan), "min": t, "max": t}  # σ of one flight
    plots.envelope_figure(t, one, "altitude_agl_m", "m", "alt.png")
    assert _legend(kept[-1]) == ["mean"]
    rng = np.random.default_rng(2)
    east, north = rng.normal(0.0, 50.0, (2, 300))
    many = landing_zone(types.SimpleNamespace(
        events={"landing_east_m": east, "landing_north_m": north},
        status=np.zeros(300, np.int8), site=SITE), levels=(50, 90))
    plots.landing_scatter(east, north, many, "many.png")
    assert [x.split(" ")[0] for x in _legend(kept[-1]) if "CEP" in x or "ellipse" in x] == \
        ["CEP50", "CEP90", "1σ", "2σ", "3σ"]
    plots.envelope_figure(t, {**one, "std": 0.1 * t + 1, "min": t - 2, "max": t + 2},
                          "altitude_agl_m", "m", "alt.png")
    assert _legend(kept[-1]) == ["min–max", "mean ± σ", "mean"]


@pytest.mark.parametrize("flights", [1, 3])
def test_the_envelope_title_of_one_flight_says_one_flight(figures, tmp_path, capsys, flights):
    # "every flight still flying" read as a statistic over flights a store of one does not have
    import pathlib

    import srtfs
    from srtfs.cli import main

    plots, kept = figures
    config = pathlib.Path(__file__).parent / "data" / "tiny.yaml"
    store = srtfs.run(srtfs.load_config(config), tmp_path / "s.h5", flights=flights, workers=1)
    assert main(["plot", str(store), "-o", str(tmp_path / "p")]) == 0
    capsys.readouterr()
    titles = [fig.axes[0].get_title() for fig in kept if fig.axes[0].get_title().startswith("altitude")]
    assert len(titles) == 1, titles
    if flights == 1:
        assert titles[0].endswith(": the flight") and "every" not in titles[0], titles
    else:
        assert titles[0].endswith(": every flight still flying"), titles
    t = np.linspace(0.0, 10.0, 11)  # an envelope without counts: σ undefined, one flight
    plots.envelope_figure(t, {"mean": t, "std": np.full(t.size, np.nan), "min": t, "max": t},
                          "speed_mps", "m/s", "v.png", body="booster")
    assert kept[-1].axes[0].get_title() == "speed of the booster: the flight"


@pytest.mark.parametrize("flights", [1, 2])
def test_cep_and_kml_commands_on_a_store_of_few_flights(tmp_path, capsys, flights):
    import pathlib

    import srtfs
    from srtfs.cli import main

    config = pathlib.Path(__file__).parent / "data" / "tiny.yaml"
    store = srtfs.run(srtfs.load_config(config), tmp_path / "few.h5", flights=flights, workers=1)
    capsys.readouterr()
    assert main(["cep", str(store), "--kml", str(tmp_path / "few.kml"), "--ci", "95"]) == 0
    out = capsys.readouterr().out
    assert "CEP rings and dispersion ellipses need at least 3 landings: none drawn" in out, out
    assert not list(ET.parse(tmp_path / "few.kml").getroot().iter(f"{K}Polygon"))
    assert main(["cep", str(store), "--json", "--ci", "95"]) == 0

    def no_nan(word):
        raise AssertionError(f"{word} in the JSON")

    zone = json.loads(capsys.readouterr().out, parse_constant=no_nan)  # nulls, never NaN
    assert zone["flights"] == flights and len(zone["ellipses"]) == 3
    if flights == 1:
        assert zone["ellipses"][0]["semi_major_m"] is None and zone["landing_distance_m"]["std"] is None
    assert main(["kml", str(store), "-o", str(tmp_path / "k.kml")]) == 0
    assert not list(ET.parse(tmp_path / "k.kml").getroot().iter(f"{K}Polygon"))


def test_a_two_stage_store_of_one_flight_draws_each_body_without_rings(tmp_path, capsys):
    from srtfs.cli import main
    from stagekit import certain_two_stage

    path = certain_two_stage(tmp_path)
    store = tmp_path / "one.h5"
    assert main(["run", str(path), "-o", str(store), "--flights", "1", "--workers", "1"]) == 0
    assert "(one landing: no CEP)" in capsys.readouterr().out
    assert main(["kml", str(store), "-o", str(tmp_path / "one.kml")]) == 0
    root = ET.parse(tmp_path / "one.kml").getroot()
    assert not list(root.iter(f"{K}Polygon"))
    bodies = {f.find(f"{K}name").text: f for f in root.find(f"{K}Document").findall(f"{K}Folder")}
    for body in ("sustainer", "booster"):
        sub = _folders(bodies[body])
        assert len(sub["Landing points"].findall(f"{K}Placemark")) == 1
        assert "at least 3 landings" in bodies[body].find(f"{K}description").text


def test_a_sweep_point_of_few_landings_draws_its_mean_but_no_ring(tmp_path):
    from srtfs.render.plan_kml import sweep_kml

    def point(speed, succeeded, radii):
        return {"vary": {"wind.speed": speed}, "flights": 50, "succeeded": succeeded,
                "mean_landing": {"east_m": 100.0 * speed, "north_m": 0.0},
                "cep_m": dict(zip(("50", "90"), radii, strict=True))}

    result = {"points": [point(1.0, 1, (0.0, 0.0)), point(2.0, 2, (40.0, 40.0)),
                         point(3.0, 50, (30.0, 80.0)), point(4.0, 50, (0.0, 0.0))]}
    root = ET.parse(sweep_kml(tmp_path / "s.kml", result, SITE)).getroot()
    drawn = {f.find(f"{K}name").text: [p.find(f"{K}name").text for p in f.findall(f"{K}Placemark")]
             for f in root.iter(f"{K}Folder") if f.find(f"{K}name").text.startswith("p")}
    assert drawn == {"p0000: wind.speed=1": ["wind.speed=1 mean landing"],
                     "p0001: wind.speed=2": ["wind.speed=2 mean landing"],
                     "p0002: wind.speed=3": ["wind.speed=3 mean landing", "wind.speed=3 CEP50 30 m",
                                             "wind.speed=3 CEP90 80 m"],
                     "p0003: wind.speed=4": ["wind.speed=4 mean landing"]}  # 0 m: not drawn
