"""The landing-zone KML, parsed back with xml.etree (PHYSICS.md §6: lon,lat order,
counter-clockwise rings, first vertex repeated, at least 72 segments)."""

from __future__ import annotations

import types
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from srtfs import geo
from srtfs.analysis.cep import landing_geodetic, landing_zone, ring_index, successful_landings
from srtfs.render.kml import MAX_LANDING_PLACEMARKS, landing_kml

NS = {"k": "http://www.opengis.net/kml/2.2"}
SITE = {"latitude_deg": 47.213476, "longitude_deg": 9.003336, "elevation_m": 407.0}  # Bella Lui


def _coords(element) -> np.ndarray:
    text = element.find(".//k:coordinates", NS).text
    return np.array([[float(v) for v in c.split(",")] for c in text.split()])


def _write(tmp_path, n=5000, trajectory=True):
    rng = np.random.default_rng(42)
    east = rng.normal(400.0, 120.0, n)
    north = 0.5 * east + rng.normal(-200.0, 60.0, n)
    res = types.SimpleNamespace(
        events={"landing_east_m": east, "landing_north_m": north},
        status=np.zeros(n, np.int8), site=SITE,
    )
    zone = landing_zone(res, levels=(50, 90, 99))
    e, nn, idx = successful_landings(res)
    lat, lon = landing_geodetic(res, idx)
    track = None
    if trajectory:
        t = np.linspace(0.0, 1.0, 50)
        tl, tn = geo.enu_to_geodetic(SITE["latitude_deg"], SITE["longitude_deg"],
                                     400 * t, -200 * t)
        track = (tn, tl, SITE["elevation_m"] + 2000.0 * 4 * t * (1 - t))
    path = landing_kml(tmp_path / "zone.kml", zone, SITE, (lat, lon, ring_index(e, nn, zone)),
                       track, name="test")
    return path, zone


def _folders(path):
    root = ET.parse(path).getroot()
    return {f.find("k:name", NS).text: f for f in root.iter(f"{{{NS['k']}}}Folder")}


def test_folders_and_names(tmp_path):
    path, zone = _write(tmp_path)
    folders = _folders(path)
    assert set(folders) == {"Launch site", "Landing points", "CEP rings", "Dispersion ellipses",
                            "Mean trajectory"}
    site = _coords(folders["Launch site"].find("k:Placemark", NS))[0]
    np.testing.assert_allclose(site[:2], [SITE["longitude_deg"], SITE["latitude_deg"]], atol=1e-9)
    names = [p.find("k:name", NS).text for p in folders["CEP rings"].findall("k:Placemark", NS)]
    assert f"CEP50 {zone['cep_m']['50']:.0f} m" in names
    assert len(folders["Dispersion ellipses"].findall("k:Placemark", NS)) == 3


@pytest.mark.parametrize("folder", ["CEP rings", "Dispersion ellipses"])
def test_polygons_closed_counter_clockwise_lon_lat(tmp_path, folder):
    path, zone = _write(tmp_path)
    polygons = _folders(path)[folder].findall(".//k:Polygon", NS)
    assert polygons
    mean = zone["mean_landing"]
    for pol in polygons:
        assert pol.find("k:altitudeMode", NS).text == "clampToGround"
        xyz = _coords(pol)
        assert xyz.shape[0] >= 73
        np.testing.assert_array_equal(xyz[0], xyz[-1])
        lon, lat = xyz[:, 0], xyz[:, 1]
        # lon,lat order: the latitude column is near the site's latitude (47.2), not 9.0
        np.testing.assert_allclose(lat, SITE["latitude_deg"], atol=0.05)
        np.testing.assert_allclose(lon, SITE["longitude_deg"], atol=0.05)
        east, north = geo.geodetic_to_enu(mean["latitude_deg"], mean["longitude_deg"], lat, lon)
        area_m2 = 0.5 * np.sum(east[:-1] * north[1:] - east[1:] * north[:-1])
        assert area_m2 > 0  # counter-clockwise seen from above
    if folder == "CEP rings":
        for pol, radius_m in zip(polygons, sorted(zone["cep_m"].values()), strict=True):
            xyz = _coords(pol)
            east, north = geo.geodetic_to_enu(mean["latitude_deg"], mean["longitude_deg"],
                                              xyz[:, 1], xyz[:, 0])
            np.testing.assert_allclose(np.hypot(east, north), radius_m, rtol=1e-6)


def test_landing_placemarks_capped_and_trajectory_absolute(tmp_path):
    path, _ = _write(tmp_path, n=5000)
    folders = _folders(path)
    points = folders["Landing points"].findall("k:Placemark", NS)
    assert len(points) == MAX_LANDING_PLACEMARKS == 2000
    assert "2000 of 5000" in folders["Landing points"].find("k:description", NS).text
    line = folders["Mean trajectory"].find(".//k:LineString", NS)
    assert line.find("k:altitudeMode", NS).text == "absolute"
    xyz = _coords(line)
    np.testing.assert_allclose(xyz[0], [SITE["longitude_deg"], SITE["latitude_deg"], 407.0],
                               atol=1e-9)
    np.testing.assert_allclose(xyz[:, 2].max(), 407.0 + 2000.0, rtol=1e-3)
    assert path.stat().st_size < 2_000_000


def test_small_batch_draws_every_landing_without_trajectory(tmp_path):
    path, _ = _write(tmp_path, n=300, trajectory=False)
    folders = _folders(path)
    assert len(folders["Landing points"].findall("k:Placemark", NS)) == 300
    assert "Mean trajectory" not in folders


def _zone_kml(tmp_path, site, n=2000, flights=None, east0=-300.0):
    rng = np.random.default_rng(7)
    east = rng.normal(east0, 150.0, n)
    north = 0.6 * east + rng.normal(900.0, 50.0, n)
    res = types.SimpleNamespace(events={"landing_east_m": east, "landing_north_m": north},
                                status=np.zeros(n, np.int8), site=site)
    zone = landing_zone(res, levels=(50, 99))
    e, nn, idx = successful_landings(res)
    lat, lon = landing_geodetic(res, idx)
    landings = (lat, lon, ring_index(e, nn, zone)) + ((flights,) if flights is not None else ())
    return landing_kml(tmp_path / "z.kml", zone, site, landings), zone, (east, north)


def test_ellipses_keep_their_orientation_against_the_landings_near_a_pole(tmp_path):
    # the ellipse is of the landings' covariance in the pad's frame: drawn there, not about the
    # mean point with north at the mean (near a pole those norths differ by tens of degrees)
    site = {"latitude_deg": 89.99124, "longitude_deg": 10.0, "elevation_m": 0.0}
    path, zone, (east, north) = _zone_kml(tmp_path, site)
    mean = np.array([zone["mean_landing"]["east_m"], zone["mean_landing"]["north_m"]])
    for mark, e in zip(_folders(path)["Dispersion ellipses"].findall("k:Placemark", NS), zone["ellipses"], strict=True):
        ring = _coords(mark)
        ve, vn = geo.geodetic_to_enu(site["latitude_deg"], site["longitude_deg"], ring[:, 1], ring[:, 0])
        d = np.hypot(ve - mean[0], vn - mean[1])
        tip = int(np.argmax(d))
        bearing = np.degrees(np.arctan2(ve[tip] - mean[0], vn[tip] - mean[1])) % 180.0
        assert abs((bearing - e["orientation_deg"] + 90.0) % 180.0 - 90.0) < 0.5
        np.testing.assert_allclose(d.max(), e["semi_major_m"], rtol=1e-3)


def test_rings_wind_counter_clockwise_across_the_antimeridian(tmp_path):
    site = {"latitude_deg": -40.0, "longitude_deg": 179.9999, "elevation_m": 0.0}
    path, zone, _ = _zone_kml(tmp_path, site, east0=0.0)  # the landings straddle 180°
    folders = _folders(path)
    for folder in ("CEP rings", "Dispersion ellipses"):
        for mark in folders[folder].findall("k:Placemark", NS):
            if mark.find(".//k:Polygon", NS) is None:
                continue  # (the mean landing point)
            ring = _coords(mark)
            assert ring[:, 0].max() > 179.0 and ring[:, 0].min() < -179.0  # it crosses
            ve, vn = geo.geodetic_to_enu(site["latitude_deg"], site["longitude_deg"], ring[:, 1], ring[:, 0])
            assert np.sum(ve[:-1] * vn[1:] - ve[1:] * vn[:-1]) > 0.0  # counter-clockwise on the ground


def test_landing_placemarks_are_named_by_their_flight(tmp_path):
    flights = np.arange(0, 40, 2)  # every other flight landed
    path, _, _ = _zone_kml(tmp_path, SITE, n=flights.size, flights=flights)
    names = [p.find("k:name", NS).text for p in _folders(path)["Landing points"].findall("k:Placemark", NS)]
    assert names == [f"flight {k + 1}" for k in flights]


def test_a_distance_that_rounds_to_zero_from_below_reads_0():
    from srtfs.render import whole

    assert (whole(-0.4), whole(0.4), whole(-0.6), whole(1234.5)) == ("0", "0", "-1", "1,234")


KML_NS = "{http://www.opengis.net/kml/2.2}"


def _folder_names(path) -> list[str]:
    root = ET.parse(path).getroot()
    return [f.find(f"{KML_NS}name").text for f in root.iter(f"{KML_NS}Folder")]


def test_a_stack_whose_top_stage_always_failed_still_draws_the_booster(tmp_path):
    # every sustainer ignition fails: the booster lands (status ok), the sustainer never does;
    # the KML had been refused for the whole store, even with --body booster
    import yaml

    from srtfs.cli import main
    from stagekit import certain_two_stage

    path = certain_two_stage(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["stages"][1]["ignition"]["failure_probability"] = 1.0
    path.write_text(yaml.safe_dump(data))
    store = tmp_path / "f.h5"
    assert main(["run", str(path), "-o", str(store), "--flights", "3", "-q", "--workers", "1"]) == 1
    assert main(["kml", str(store), "-o", str(tmp_path / "all.kml")]) == 0
    folders = _folder_names(tmp_path / "all.kml")
    top = folders.index("sustainer")
    assert folders[top + 1] == "Failure landings" and "booster" in folders, folders
    assert "CEP rings" in folders[folders.index("booster"):], folders
    assert main(["kml", str(store), "-o", str(tmp_path / "b.kml"), "--body", "booster"]) == 0
    root = ET.parse(tmp_path / "b.kml").getroot()
    assert root.find(f"{KML_NS}Document/{KML_NS}name").text == "f: booster"  # the body named
    assert main(["kml", str(store), "-o", str(tmp_path / "s.kml"), "--body", "sustainer"]) == 1


def test_a_site_longitude_written_0_to_360_is_drawn_at_minus_180_to_180(tmp_path):
    import pathlib

    import srtfs

    text = (pathlib.Path(__file__).parent / "data" / "tiny.yaml").read_text(encoding="utf-8")
    (tmp_path / "east.yaml").write_text(text.replace("longitude: -105.0 deg", "longitude: 255.0 deg"),
                                        encoding="utf-8")
    store = srtfs.run(srtfs.load_config(tmp_path / "east.yaml"), tmp_path / "e.h5", flights=2, workers=1)
    from srtfs.cli import main

    assert main(["kml", str(store), "-o", str(tmp_path / "e.kml")]) == 0
    root = ET.parse(tmp_path / "e.kml").getroot()
    site = next(p for p in root.iter(f"{KML_NS}Placemark") if p.find(f"{KML_NS}name").text == "Launch site")
    lon, lat = (float(v) for v in site.find(f".//{KML_NS}coordinates").text.split(",")[:2])
    np.testing.assert_allclose([lon, lat], [-105.0, 40.0], atol=1e-9)  # 255 deg east = 105 deg west


def test_a_mean_landing_west_and_south_of_the_pad_reads_west_and_south(tmp_path):
    # it read "-979 m east, -12 m north of the pad" before
    from srtfs.render import offset_text

    rng = np.random.default_rng(3)
    east, north = rng.normal(-979.0, 50.0, 200), rng.normal(-120.0, 30.0, 200)
    res = types.SimpleNamespace(events={"landing_east_m": east, "landing_north_m": north},
                                status=np.zeros(east.size, np.int8), site=SITE)
    zone = landing_zone(res, levels=(50, 90))
    e, n, idx = successful_landings(res)
    lat, lon = landing_geodetic(res, idx)
    path = landing_kml(tmp_path / "w.kml", zone, SITE, (lat, lon, ring_index(e, n, zone)))
    mean = next(p for p in _folders(path)["CEP rings"].findall("k:Placemark", NS)
                if p.find("k:name", NS).text == "Mean landing point")
    text = mean.find("k:description", NS).text
    m = zone["mean_landing"]
    assert text == f"{-m['east_m']:,.0f} m west, {-m['north_m']:,.0f} m south of the pad", text
    assert "-" not in text
    assert offset_text(0.3, -0.4) == "0 m east, 0 m north of the pad"
    assert offset_text(1234.6, 7.0) == "1,235 m east, 7 m north of the pad"


def test_a_lone_failure_landing_is_one_landing():
    # the failure folder read "1 landings of flights with a failed recovery device"
    import simplekml

    from srtfs.render import kml as kml_module

    doc = simplekml.Kml()
    kml_module._failure_folder(doc, (np.array([32.99]), np.array([-106.97]), ["flight 3: main failed"]))
    text = doc.kml()
    assert "1 landing of flights with a failed recovery device" in text and "1 landings" not in text
