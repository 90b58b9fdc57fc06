"""Forecast and wind-level readers on files written in their real structure (tests/weatherkit.py)."""

from __future__ import annotations

import numpy as np
import pytest

import weatherkit as wk
from srtfs.core import atmosphere
from srtfs.errors import FormatError
from srtfs.formats import read_forecast, read_wind_levels
from srtfs.formats.forecast import BLEND_DEPTH_M, dewpoint_from_rh_k, utc_time

R0_M = 6356766.0  # US 1976 effective Earth radius (PHYSICS.md §3)
KNOT = 1852.0 / 3600.0


def _om(tmp_path, name="om.json", **kw):
    return read_forecast(wk.write_json(tmp_path / name, wk.open_meteo(wk.hours(), **kw)))


@pytest.mark.parametrize(("speed_unit", "temp_unit"),
                         [("km/h", "°C"), ("m/s", "°F"), ("kn", "°C"), ("mp/h", "°F")])
def test_open_meteo_units(tmp_path, speed_unit, temp_unit):
    fc = _om(tmp_path, speed_mps=7.5, direction_deg=250.0, speed_unit=speed_unit,
             temp_unit=temp_unit)
    s = fc.profile("2026-06-20T03:00Z", extend=False)
    np.testing.assert_allclose(s.wind_speed_mps, 7.5, rtol=1e-6)
    np.testing.assert_allclose(s.wind_direction_deg, 250.0, atol=1e-9)
    # the wind from 250 deg blows toward the east-north-east: u > 0, v > 0
    assert fc.wind_east_mps[0, 0, 0] > 0 and fc.wind_north_mps[0, 0, 0] > 0
    np.testing.assert_allclose(s.temperature_k, atmosphere.standard_atmosphere(s.height_m)[0],
                               atol=1e-4)
    np.testing.assert_allclose(s.pressure_pa[:3], [100000.0, 92500.0, 85000.0])


def test_geopotential_to_geometric(tmp_path):
    data = wk.open_meteo(wk.hours())
    data["hourly"]["geopotential_height_500hPa"] = [5500.0] * 6
    fc = read_forecast(wk.write_json(tmp_path / "om.json", data))
    level = list(wk.LEVELS_HPA).index(500)
    np.testing.assert_allclose(fc.height_m[0, 0, level], R0_M * 5500.0 / (R0_M - 5500.0))
    assert fc.height_m[0, 0, level] - 5500.0 == pytest.approx(4.76, abs=0.01)


def test_times_local_and_unix(tmp_path):
    data = wk.open_meteo(wk.hours())
    data["utc_offset_seconds"] = -6 * 3600  # America/Denver in summer: local = UTC - 6 h
    fc = read_forecast(wk.write_json(tmp_path / "local.json", data))
    assert fc.times[0] == np.datetime64("2026-06-20T06:00", "s")
    data = wk.open_meteo(wk.hours())
    data["hourly"]["time"] = [1781913600 + 3600 * i for i in range(6)]
    data["hourly_units"]["time"] = "unixtime"
    fc = read_forecast(wk.write_json(tmp_path / "unix.json", data))
    assert fc.times[1] == np.datetime64(1781913600 + 3600, "s")


def test_interpolation_in_time(tmp_path):
    data = wk.open_meteo(wk.hours(n=2), speed_unit="m/s")
    for p in wk.LEVELS_HPA:
        data["hourly"][f"wind_speed_{p}hPa"] = [2.0, 6.0]
        data["hourly"][f"temperature_{p}hPa"] = [10.0, 14.0]
    fc = read_forecast(wk.write_json(tmp_path / "om.json", data))
    s = fc.profile("2026-06-20T00:15Z", extend=False)
    np.testing.assert_allclose(s.wind_speed_mps, 3.0)
    np.testing.assert_allclose(s.temperature_k, 11.0 + 273.15)
    assert utc_time("2026-06-20T02:15+02:00") == np.datetime64("2026-06-20T00:15", "s")


def test_humidity_to_dewpoint(tmp_path):
    # PHYSICS.md §3 worked example: 30 degC, RH 80 % -> e = 3396.10 Pa = e_s(dew point)
    dew = dewpoint_from_rh_k(303.15, 0.8)
    assert atmosphere.saturation_vapour_pressure_pa(dew) == pytest.approx(3396.10, abs=0.01)
    fc = _om(tmp_path, rh=0.5)
    s = fc.profile("2026-06-20T00:00Z", extend=False)
    ratio = atmosphere.saturation_vapour_pressure_pa(s.dewpoint_k) / \
        atmosphere.saturation_vapour_pressure_pa(s.temperature_k)
    np.testing.assert_allclose(ratio, 0.5, rtol=1e-9)
    assert np.isnan(_om(tmp_path, "dry.json").profile("2026-06-20T00:00Z").dewpoint_k).all()


def test_surface_level_replaces_levels_below_ground(tmp_path):
    fc = _om(tmp_path, surface_elevation=1500.0)
    s = fc.profile("2026-06-20T00:00Z", extend=False)
    assert s.height_m[0] == 1500.0 and np.all(s.height_m[1:] > 1500.0)
    assert s.height_m.size == len(wk.LEVELS_HPA) - 2  # 1000 and 925 hPa lie below 1500 m
    np.testing.assert_allclose(s.pressure_pa[0], atmosphere.standard_atmosphere(1500.0)[1])


def test_standard_atmosphere_above_the_top(tmp_path):
    fc = _om(tmp_path, temp_offset_k=5.0)
    s = fc.profile("2026-06-20T00:00Z")
    top = fc.height_m[0, 0, -1]
    above = s.height_m > top + BLEND_DEPTH_M
    assert s.height_m[-1] == pytest.approx(86000.0, abs=1.0)
    # past the blend the temperature is US 1976's; pressure continues hydrostatically
    np.testing.assert_allclose(s.temperature_k[above],
                               atmosphere.standard_atmosphere(s.height_m[above])[0], atol=1e-9)
    at_top = np.flatnonzero(s.height_m == top)[0]
    t_next = s.temperature_k[at_top + 1] - atmosphere.standard_atmosphere(s.height_m[at_top + 1])[0]
    assert 0.0 < t_next < 5.0  # the +5 K departure fades
    assert np.all(np.diff(s.pressure_pa) < 0)
    np.testing.assert_allclose(s.wind_speed_mps[above], s.wind_speed_mps[at_top])


def test_ensemble_members(tmp_path):
    fc = _om(tmp_path, "ens.json", members=range(4), member_speed=lambda m: 2.0 + m,
             speed_unit="m/s")
    assert fc.members.tolist() == [0, 1, 2, 3]
    assert fc.height_m.shape == (6, 4, len(wk.LEVELS_HPA))
    np.testing.assert_allclose(fc.profile("2026-06-20T01:00Z", 3).wind_speed_mps, 5.0)
    np.testing.assert_allclose(fc.profile("2026-06-20T01:00Z", 0).wind_speed_mps, 2.0)
    with pytest.raises(FormatError, match="no member 7"):
        fc.profile("2026-06-20T01:00Z", 7)


def test_a_calm_ensemble_has_no_direction(tmp_path):
    # three members, all calm: a direction of zero wind is undefined (it had read "from 0" with
    # a spread of 220 deg, beyond the documented +-180)
    from srtfs.analysis.weather import weather_report

    wk.write_json(tmp_path / "calm.json", wk.open_meteo(wk.hours(), members=range(3), speed_mps=0.0))
    report = weather_report(tmp_path / "calm.json", "2026-06-20T01:00Z", 0, None, None)
    spread = report["spread"]
    assert all(np.isnan(v) for v in spread["direction_std_deg"]), spread["direction_std_deg"]
    assert all(np.isnan(v) for v in spread["direction_of_mean_deg"])
    assert all(level["direction_deg"] is None for level in report["levels"])
    windy = weather_report(_om(tmp_path, "w.json", members=range(3), member_speed=lambda m: 2.0 + m,
                               speed_unit="m/s").source, "2026-06-20T01:00Z", 0, None, None)
    np.testing.assert_allclose(windy["spread"]["direction_std_deg"], 0.0, atol=1e-9)  # all from 90 deg


def test_bad_open_meteo_files(tmp_path):
    data = wk.open_meteo(wk.hours(), members=range(3), drop=("temperature_500hPa_member02",))
    with pytest.raises(FormatError, match="lacks the variable temperature_500hPa_member02"):
        read_forecast(wk.write_json(tmp_path / "missing.json", data))
    data = wk.open_meteo(wk.hours(), members=range(3))
    data["hourly"]["wind_speed_850hPa_member01"] = [1.0] * 4
    with pytest.raises(FormatError, match="wind_speed_850hPa_member01 has 4 values"):
        read_forecast(wk.write_json(tmp_path / "short.json", data))
    data = wk.open_meteo(wk.hours(), surface_elevation=1500.0)
    del data["hourly"]["surface_pressure"]  # (the whole ground had been dropped, silently)
    with pytest.raises(FormatError, match="has surface values but not surface_pressure"):
        read_forecast(wk.write_json(tmp_path / "nosp.json", data))
    fc = _om(tmp_path)
    with pytest.raises(FormatError) as err:
        fc.profile("2026-06-21T00:00Z")
    assert "om.json" in str(err.value) and "2026-06-20T00:00:00Z to 2026-06-20T05:00:00Z" in str(err.value)
    with pytest.raises(FormatError, match="no pressure-level variables"):
        read_forecast(wk.write_json(tmp_path / "none.json", {"hourly": {"time": ["2026-06-20T00:00"]}}))
    (tmp_path / "bad.json").write_text("{nope", encoding="utf-8")
    with pytest.raises(FormatError, match="not valid JSON"):
        read_forecast(tmp_path / "bad.json")
    # layouts the reader did not foresee: named as the file's, never an internal error
    for name, change, words in (
            ("null_units.json", lambda d: d.update(hourly_units=None), None),
            ("one_time.json", lambda d: d["hourly"].update(time="2026-06-20T00:00"), "expected a list of times"),
            ("list_unit.json", lambda d: d["hourly_units"].update(wind_speed_850hPa=["km/h"]),
             r"hourly_units.wind_speed_850hPa: expected a unit as text \(e.g. 'km/h'\), got a list"),
            ("text_latitude.json", lambda d: d.update(latitude="forty"), "latitude: expected a number of degrees, got .forty.")):
        data = wk.open_meteo(wk.hours())
        data.setdefault("hourly_units", {})
        change(data)
        path = wk.write_json(tmp_path / name, data)
        if words is None:  # no units at all: Open-Meteo's defaults
            assert read_forecast(path).times.size == 6
        else:
            with pytest.raises(FormatError, match=words):
                read_forecast(path)
    import warnings

    reference = _om(tmp_path).times
    for mark, shift in (("Z", 0), ("+02:00", 7200)):  # times carrying their zone: no further offset
        data = wk.open_meteo(wk.hours())
        data["utc_offset_seconds"] = 7200  # (the local hours would be two ahead)
        data["hourly"]["time"] = [str(np.datetime64(t) + np.timedelta64(shift, "s")) + mark
                                  for t in data["hourly"]["time"]]
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            times = read_forecast(wk.write_json(tmp_path / "zoned.json", data)).times
        np.testing.assert_array_equal(times, reference, err_msg=mark)


def _set(*keys, value):
    def change(data):
        for key in keys[:-1]:
            data = data[key]
        data[keys[-1]] = value
    return change


@pytest.mark.parametrize(("change", "words"), [
    (_set("hourly", value=[1, 2]), "hourly: expected an object of variables .*, got a list"),
    (_set("hourly", "temperature_850hPa", value=[[1.0, 2.0]] * 6),
     r"hourly.temperature_850hPa: expected one number per time, got a list at entry 0"),
    (_set("hourly", "time", value=[[t] for t in wk.hours()]),
     r"hourly.time: expected one time per entry \(ISO 8601 text or unix seconds\), got a list at entry 0"),
    (_set("hourly_units", value=["km/h"]), r"hourly_units: expected an object of units \(name: unit\), got a list"),
    (_set("hourly_units", "wind_speed_850hPa", value={"unit": "km/h"}),
     r"hourly_units.wind_speed_850hPa: expected a unit as text \(e.g. 'km/h'\), got an object"),
    (_set("utc_offset_seconds", value="zero"), "utc_offset_seconds: expected a whole number of seconds, got 'zero'"),
    (_set("hourly", "surface_pressure", value=[[850.0]] * 6),
     r"hourly.surface_pressure: expected one number per time, got a list at entry 0"),
    (_set("elevation", value=[1500]), r"elevation: expected a number of metres .*, got \[1500\]"),
])
def test_open_meteo_layouts_are_refused_by_key(tmp_path, change, words):
    # a JSON whose layout is wrong (lists where numbers or objects are due) is refused in one
    # line naming the file and the key, never with Python's own words ("unhashable type: 'list'")
    data = wk.open_meteo(wk.hours(), surface_elevation=1500.0)
    change(data)
    path = wk.write_json(tmp_path / "om.json", data)
    with pytest.raises(FormatError, match=words) as said:
        read_forecast(path, 40.0, -105.0)
    text = str(said.value)
    assert text.startswith(f"{path}: ") and "\n" not in text, text
    assert "Error" not in text and "unhashable" not in text and "cannot be read as" not in text, text


@pytest.mark.parametrize(("change", "words"), [
    (lambda ds: ds.assign(u=ds["u"].isel(pressure_level=0, drop=True)),
     "variable u lacks the dimension.s. pressure_level that t has .dimensions: valid_time, latitude, longitude."),
    (lambda ds: ds.assign(v=ds["v"].rename(latitude="y")), "variable v lacks the dimension.s. latitude that t has"),
    (lambda ds: ds.assign(t=ds["t"].expand_dims(number=2)), "variable u lacks the dimension.s. number that t has"),
    (lambda ds: ds.assign_coords(latitude=(("latitude", "longitude"), np.zeros((4, 4)))),
     "coordinate latitude: expected one value per latitude .1-D., got dimensions latitude, longitude"),
    (lambda ds: ds.assign_coords(valid_time=np.arange(ds.sizes["valid_time"], dtype=float)),
     "coordinate valid_time: expected times .*got float64 values"),
])
def test_netcdf_layouts_are_refused_by_variable(tmp_path, change, words):
    xr = pytest.importorskip("xarray")
    wk.write_era5(tmp_path / "era5.nc", np.array(wk.hours(), dtype="datetime64[m]"))
    with xr.open_dataset(tmp_path / "era5.nc", engine="h5netcdf") as ds:
        odd = change(ds.load())
    odd.to_netcdf(tmp_path / "odd.nc", engine="h5netcdf")
    with pytest.raises(FormatError, match=words) as said:
        read_forecast(tmp_path / "odd.nc", 40.0, -105.0)
    text = str(said.value)
    assert text.startswith(f"{tmp_path / 'odd.nc'}: ") and "cannot be read as" not in text, text


def _refused_sounding(tmp_path, rows: str, words: str) -> None:
    """A CSV sounding of ``rows`` under the standard header is refused with ``words``."""
    from srtfs.formats import read_sounding

    sounding = tmp_path / "s.csv"
    sounding.write_text("height_m,pressure_pa,temperature_c,wind_speed_mps,wind_direction_deg\n" + rows,
                        encoding="utf-8")
    with pytest.raises(FormatError, match=words):
        read_sounding(sounding)


def test_absurd_weather_values_are_refused_naming_them(tmp_path):
    # a typing or unit slip (1e9 °C, a negative speed, 900 m/s) is refused, naming the level;
    # the bounds (100–400 K, ≤ 120 kPa, ≤ 200 m/s) are far outside the Earth's atmosphere

    data = wk.open_meteo(wk.hours())
    data["hourly"]["temperature_700hPa"] = [1e9] * 6
    with pytest.raises(FormatError, match=r"700 hPa: temperature 1e\+09 K lies outside the plausible 100–400 K"):
        read_forecast(wk.write_json(tmp_path / "hot.json", data))
    data = wk.open_meteo(wk.hours())
    data["hourly"]["wind_speed_700hPa"] = [-10.0] * 6
    with pytest.raises(FormatError, match="wind_speed_700hPa: a wind speed must not be negative, got -10.0 km/h"):
        read_forecast(wk.write_json(tmp_path / "negative.json", data))
    data = wk.open_meteo(wk.hours(), speed_mps=900.0)
    with pytest.raises(FormatError, match="wind speed 900 m/s lies outside"):
        read_forecast(wk.write_json(tmp_path / "fast.json", data))
    _refused_sounding(tmp_path, "400,96000,10,3,270\n1000,89900,1e9,8,360\n",
                      r"s.csv:3: temperature 1e\+09 K lies outside")
    _refused_sounding(tmp_path, "1619,838,10,3,270\n3000,700,1,8,360\n",  # hPa in the Pa column
                      r"s.csv:2: pressure 838 Pa at 1619 m is implausible below 10 km")
    levels = tmp_path / "levels.csv"
    levels.write_text("altitude_m,speed_kt,direction_deg,turbulence_intensity\n0,10,270,0.1\n3000,900,270,0.1\n",
                      encoding="utf-8")
    with pytest.raises(FormatError, match=r"levels.csv:3: speed 463 m/s is implausible"):
        read_wind_levels(levels)
    assert read_forecast(wk.write_json(tmp_path / "ok.json", wk.open_meteo(wk.hours(), speed_mps=90.0)))
    for rh, words in ((1.5, "got 150.0 %"), (-0.1, "got -10.0 %")):  # a fraction's slip, a sign's
        with pytest.raises(FormatError, match=f"relative_humidity_1000hPa: a relative humidity lies within "
                                              f"0-105 %, {words}"):
            read_forecast(wk.write_json(tmp_path / "rh.json", wk.open_meteo(wk.hours(), rh=rh)))


def test_pressure_that_does_not_fall_with_height_is_refused(tmp_path):
    # a geopotential height in feet (500 hPa at 1700 "m", under the 600 hPa level), a surface
    # pressure of 500 hPa under a 700 hPa level, a sounding whose pressure rises: unit slips
    # that had flown (one put the pad at 14.7 kPa)

    data = wk.open_meteo(wk.hours())
    data["hourly"]["geopotential_height_500hPa"] = [1700.0] * 6
    with pytest.raises(FormatError, match=r"member 0: the 500 hPa level lies at 1700 m, not above the 600 hPa"):
        read_forecast(wk.write_json(tmp_path / "feet.json", data))
    data = wk.open_meteo(wk.hours(), surface_elevation=1500.0)
    data["hourly"]["surface_pressure"] = [500.0] * 6
    with pytest.raises(FormatError, match=r"the surface pressure 500 hPa at 1500 m is not above the 700 hPa level"):
        read_forecast(wk.write_json(tmp_path / "surface.json", data))
    _refused_sounding(tmp_path, "1000,91000,10,3,270\n1500,91500,8,8,270\n",
                      r"s.csv:3: pressure 91500 Pa at 1500 m is not below the 91000 Pa")


def test_era5_netcdf_bilinear(tmp_path):
    pytest.importorskip("xarray")
    times = np.array(wk.hours(), dtype="datetime64[m]")
    path = wk.write_era5(tmp_path / "era5.nc", times)
    fc = read_forecast(path, 40.2, -105.2)
    # u grows by 1 m/s per degree of longitude: 5 + 0.8 at -105.2; v = -2 everywhere
    np.testing.assert_allclose(fc.wind_east_mps, 5.8, rtol=1e-9)
    np.testing.assert_allclose(fc.wind_north_mps, -2.0)
    np.testing.assert_allclose(fc.relative_humidity, 0.5)
    np.testing.assert_allclose(fc.pressure_pa[0, 0, :2], [100000.0, 92500.0])
    h500 = wk.us76_level(500)[0]
    np.testing.assert_allclose(fc.height_m[0, 0, list(wk.LEVELS_HPA).index(500)],
                               R0_M * h500 / (R0_M - h500), rtol=1e-9)
    # longitudes given 0..360 pick the same point
    np.testing.assert_allclose(read_forecast(path, 40.2, 254.8).wind_east_mps, 5.8, rtol=1e-9)
    s = fc.profile("2026-06-20T02:00Z", extend=False)
    np.testing.assert_allclose(s.wind_direction_deg,
                               np.degrees(np.arctan2(-5.8, 2.0)) % 360.0, atol=1e-9)


def test_era5_netcdf_errors_and_members(tmp_path):
    pytest.importorskip("xarray")
    times = np.array(wk.hours(), dtype="datetime64[m]")
    path = wk.write_era5(tmp_path / "era5.nc", times)
    with pytest.raises(FormatError, match="outside the grid, which covers 39.5 to 41"):
        read_forecast(path, 45.0, -105.0)
    with pytest.raises(FormatError, match="lacks the variable.*z \\(geopotential\\)"):
        read_forecast(wk.write_era5(tmp_path / "noz.nc", times, drop=("z",)), 40.0, -105.0)
    ens = read_forecast(wk.write_era5(tmp_path / "ens.nc", times, members=3), 40.0, -105.0)
    assert ens.members.tolist() == [0, 1, 2]
    np.testing.assert_allclose(ens.wind_east_mps[0, :, 0], [6.0, 6.5, 7.0])


@pytest.mark.parametrize(("variable", "units", "scale", "offset"), [
    ("u", "knots", 3600.0 / 1852.0, 0.0),  # a knot is 1852 m an hour
    ("u", "km h**-1", 3.6, 0.0),
    ("t", "degC", 1.0, -273.15),
    ("r", "1", 0.01, 0.0),  # a fraction, not %
    ("z", "m", 1.0 / 9.80665, 0.0),  # a geopotential height stored under z
])
def test_netcdf_units_attributes_are_read(tmp_path, variable, units, scale, offset):
    # the file's own units: the same weather as ERA5's SI file (knots had been read as m/s)
    xr = pytest.importorskip("xarray")
    times = np.array(wk.hours(), dtype="datetime64[m]")
    reference = read_forecast(wk.write_era5(tmp_path / "era5.nc", times), 40.0, -105.0)
    with xr.open_dataset(tmp_path / "era5.nc", engine="h5netcdf") as ds:
        other = ds.load()
    other[variable] = other[variable] * scale + offset
    other[variable].attrs["units"] = units
    other.to_netcdf(tmp_path / "other.nc", engine="h5netcdf")
    fc = read_forecast(tmp_path / "other.nc", 40.0, -105.0)
    for field in ("wind_east_mps", "temperature_k", "relative_humidity", "height_m"):
        np.testing.assert_allclose(getattr(fc, field), getattr(reference, field), rtol=1e-9, atol=1e-9)
    other[variable].attrs["units"] = "furlongs"
    other.to_netcdf(tmp_path / "odd.nc", engine="h5netcdf")
    with pytest.raises(FormatError, match=f"variable {variable}: units 'furlongs' not understood"):
        read_forecast(tmp_path / "odd.nc", 40.0, -105.0)


def test_wind_levels_csv_units(tmp_path):
    path = tmp_path / "winds.csv"
    path.write_text("altitude_ft, speed_kt, direction_deg, turbulence_intensity\n"
                    "0, 10, 270, 0.1\n1000, 20, 280, 0.05\n", encoding="utf-8")
    lv = read_wind_levels(path)
    np.testing.assert_allclose(lv.altitude_m, [0.0, 304.8])
    np.testing.assert_allclose(lv.speed_mps, [10 * KNOT, 20 * KNOT])
    np.testing.assert_allclose(lv.turbulence_intensity, [0.1, 0.05])
    path.write_text("altitude (m), speed [km/h], direction, turbulence_intensity_%\n"
                    "100, 36, 90, 10\n", encoding="utf-8")
    lv = read_wind_levels(path)
    np.testing.assert_allclose([lv.speed_mps[0], lv.turbulence_intensity[0]], [10.0, 0.1])


@pytest.mark.parametrize(("text", "words"), [
    ("altitude_ft,speed_kg,direction_deg,turbulence_intensity\n0,1,2,0\n", "not a unit of speed"),
    ("altitude_m,speed_mps,direction_deg\n0,1,2\n", "lacks turbulence_intensity"),
    ("altitude_m,speed_mps,direction_deg,ti\n0,1,2,0\n0,1,2,0\n", "strictly increase"),
    ("altitude_m,speed_mps,direction_deg,ti\n0,1,2,1.5\n", "in [0, 1]"),
])
def test_wind_levels_csv_errors(tmp_path, text, words):
    path = tmp_path / "w.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(FormatError, match=words.replace("[", "\\[").replace("]", "\\]")):
        read_wind_levels(path)


def test_a_results_store_is_named_as_one(tmp_path):
    # an srtfs store is HDF5 as a netCDF-4 file is: named for what it is, not asked for a site
    import pathlib

    import srtfs

    store = srtfs.run(srtfs.load_config(pathlib.Path(__file__).parent / "data" / "tiny.yaml"), tmp_path / "r.h5",
                      flights=1, workers=1)
    with pytest.raises(FormatError, match=r"r\.h5: is an srtfs results store, not a weather file"):
        read_forecast(store, 40.0, -105.0)


def test_a_grid_across_the_meridian_its_longitudes_wrap_at(tmp_path):
    # GFS's 0..360 longitudes around Greenwich (359.5 ... 0.5): the same grid as -0.5 ... 0.5
    import xarray as xr

    lons = (-0.5, -0.25, 0.0, 0.25, 0.5)
    plain = wk.write_era5(tmp_path / "plain.nc", wk.hours(n=2), lats=(43.5, 43.0), lons=lons)
    with xr.open_dataset(plain) as ds:
        wrapped = ds.load().assign_coords(longitude=[359.5, 359.75, 0.0, 0.25, 0.5])
    wrapped.to_netcdf(tmp_path / "wrapped.nc", engine="h5netcdf")
    ref = read_forecast(plain, 43.2, -0.1).profile(wk.hours(n=1)[0])
    for lon in (-0.1, 359.9):
        got = read_forecast(tmp_path / "wrapped.nc", 43.2, lon).profile(wk.hours(n=1)[0])
        np.testing.assert_allclose(got.wind_speed_mps, ref.wind_speed_mps, rtol=1e-12)
        np.testing.assert_allclose(got.wind_direction_deg, ref.wind_direction_deg, rtol=1e-12)
    np.testing.assert_allclose(ref.wind_speed_mps[0], np.hypot(5.0 + 0.4, -2.0), rtol=1e-9)  # u grows eastward
    for lon in (180.0, -90.0, 1.0):  # far side of the globe, elsewhere, just east of the grid
        with pytest.raises(FormatError, match=r"wrapped.nc: the site's longitude .* is outside the grid, "
                                              r"which covers -0.5 to 0.5 deg"):
            read_forecast(tmp_path / "wrapped.nc", 43.2, lon)


def test_a_forecast_for_another_place_is_refused(tmp_path):
    # the JSON's grid point (40, -105) against the site: a few km is the grid, 800 km a mistake
    path = wk.write_json(tmp_path / "om.json", wk.open_meteo(wk.hours()))
    assert read_forecast(path, 40.1, -105.1).times.size == 6
    with pytest.raises(FormatError, match=r"om.json: is a forecast for 40, -105, 79\d km from the site "
                                          r"\(32.99, -106.97\); download it with the site's latitude="):
        read_forecast(path, 32.99, -106.97)


def test_a_point_cut_from_a_grid_and_a_site_on_a_grid_line(tmp_path):
    # ds.sel(latitude=..., longitude=...) keeps them as scalar coordinates: one grid point; a
    # site on a grid row reads that row alone, whatever its neighbour holds (NaN here)
    import xarray as xr

    grid = wk.write_era5(tmp_path / "grid.nc", wk.hours(n=2))
    when = wk.hours(n=1)[0]
    ref = read_forecast(grid, 40.0, -105.0).profile(when)
    with xr.open_dataset(grid) as ds:
        point = ds.load().sel(latitude=40.0, longitude=-105.0)
        holed = ds.load()
    point.to_netcdf(tmp_path / "point.nc", engine="h5netcdf")
    holed["u"].loc[{"latitude": 39.5}] = np.nan
    holed.to_netcdf(tmp_path / "holed.nc", engine="h5netcdf")
    for name in ("point.nc", "holed.nc"):
        got = read_forecast(tmp_path / name, 40.0, -105.0).profile(when)
        np.testing.assert_allclose(got.wind_speed_mps, ref.wind_speed_mps, rtol=1e-12, err_msg=name)
