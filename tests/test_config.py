"""srtfs.config: units, defaults, files read at load time, dispersions, paths, YAML round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from srtfs.config import (
    get_path,
    load_config,
    load_config_text,
    numeric_paths,
    parse_quantity,
    quantity_unit,
    set_path,
    with_values,
)
from srtfs.errors import ConfigError, FormatError

# A made-up motor: 200 N for 2 s (400 N s plus the 10 ms tail: 401 N s by the trapezoid rule).
ENG = """\
; test motor
T200 38 250 0 0.25 0.6 Testworks
0.0 200.0
2.0 200.0
2.01 0.0
"""

CONFIG = """\
name: example
site:
  latitude: 32.99 deg
  longitude: -106.97 deg
  elevation: 1400 m
  temperature: 30 degC
  pressure: 86000 Pa
  relative_humidity: 0.3
launch:
  rail_length: 5.2 m
  elevation: 85 deg
  azimuth: 90 deg
wind:
  speed: 5 m/s
  direction: 270 deg
  reference_height: 10 m
  profile: power_law
  exponent: 0.143
  turbulence_intensity: 0.1
atmosphere:
  model: standard
rocket:
  diameter: 6 in
  length: 3.2 m
  dry_mass: 22.5 kg
  dry_cg: 1.95 m
  dry_pitch_inertia: 19 kg m^2
  aerodynamics:
    cd_power_off: aero/cd_off.csv
    cd_power_on: aero/cd_on.csv
    cn_alpha: aero/cn_alpha.csv
    cp: {mach: [0.0, 1.0, 2.0], value: [2.5, 2.6, 2.7]}
  geometry:
    nose: {shape: ogive, length: 0.6 m}
    fins: {count: 4, root_chord: 0.3 m, tip_chord: 0.12 m, span: 0.15 m,
           sweep: 0.18 m, position: 2.85 m, thickness: 4 mm}
    boattail: {length: 0.1 m, aft_diameter: 5 in, position: 3.1 m}
    roughness: 20 um
motor:
  thrust_curve: motors/test.eng
  position: 3.2 m
recovery:
  - {name: drogue, cd_area: 0.6 m^2, deploy: apogee, delay: 1 s}
  - {name: main, cd_area: 9 m^2, deploy: altitude, altitude: 1000 ft}
simulation:
  flights: 500
  seed: 2017
  dt: 0.01 s
  descent_dt: 0.05 s
  integrator: rkf45
  output_dt: 0.1 s
  keep_trajectories: 1000
  max_time: 1800 s
uncertainty:
  dispersions:
    rocket.dry_mass: {distribution: normal, sigma: 0.25 kg}
    launch.elevation: {distribution: normal, sigma: 0.5 deg}
    wind.speed: {distribution: uniform, low: 2 m/s, high: 8 m/s}
    wind.direction: {distribution: normal, sigma: 15 deg}
    motor.thrust_scale: {distribution: normal, mean: 1.0, sigma: 0.03}
    rocket.aerodynamics.cd_scale: {distribution: normal, mean: 1.0, sigma: 0.05}
    recovery.main.cd_area: {distribution: uniform, half_width: 10 %}
    motor.propellant_mass: {distribution: triangular, half_width: 4 %}
    site.temperature: {distribution: truncated_normal, sigma: 2 degC, low: 25 degC, high: 35 degC}
    rocket.dry_cg: {distribution: choice, values: [1.9 m, 78 in]}
  noise:
    motor.thrust_scale: {process: gaussian, sigma: 0.01}
    rocket.aerodynamics.cd_scale: {process: uniform, half_width: 0.02}
    atmosphere.density_scale: {process: wiener, sigma: 0.002}
    wind.speed: {process: gaussian, sigma: 1 kt}
"""

MINIMAL = """\
site: {latitude: 47.2, longitude: 9.0}
launch: {rail_length: 4.2}
rocket:
  diameter: 0.156
  length: 2.0
  dry_mass: 16.9
  dry_cg: 1.2
  dry_pitch_inertia: 0.78
  aerodynamics: {cd: 0.43, cn_alpha: [[0, 10.0], [1, 12.0]], cp: [[0, 1.5], [1, 1.6]]}
motor: {thrust_curve: [[0, 800], [2, 800], [2.1, 0]], position: 2.0, propellant_mass: 1.4,
        length: 0.6}
"""


def write_project(tmp_path, text: str = CONFIG):
    (tmp_path / "motors").mkdir(exist_ok=True)
    (tmp_path / "aero").mkdir(exist_ok=True)
    (tmp_path / "motors" / "test.eng").write_text(ENG)
    (tmp_path / "aero" / "cd_off.csv").write_text("mach,cd\n0.0,0.50\n1.0,0.80\n2.0,0.60\n")
    (tmp_path / "aero" / "cd_on.csv").write_text("mach,cd\n0.0,0.45\n1.0,0.70\n3.0,0.50\n")
    (tmp_path / "aero" / "cn_alpha.csv").write_text("mach,cn\n0.0,10.0\n2.0,12.0\n")
    path = tmp_path / "rocket.yaml"
    path.write_text(text)
    return path


@pytest.fixture
def cfg(tmp_path):
    return load_config(write_project(tmp_path))


# Exact definitions: 1 in = 0.0254 m, 1 lb = 0.45359237 kg, 1 ft = 0.3048 m (international yard and
# pound, 1959); 0 degC = 273.15 K; 1 kt = 1852 m / 3600 s; 1 um = 1e-6 m (SI prefixes).
@pytest.mark.parametrize(
    ("text", "unit", "expected"),
    [
        ("6 in", "m", 0.1524),
        ("55 lb", "kg", 24.94758035),
        ("1500 ft", "m", 457.2),
        ("30 degC", "K", 303.15),
        ("86 degF", "K", 303.15),
        ("8 kt", "m/s", 8 * 1852 / 3600),
        ("20 um", "m", 2e-5),
        ("0.6 m^2", "m^2", 0.6),
        ("19 kg m^2", "kg m^2", 19.0),
        ("30 %", "", 0.3),
        ("12.5", "m", 12.5),
        ("1e-3 m", "m", 1e-3),
        ("0.5 rad", "deg", 0.5 * 180 / math.pi),
        ("2 delta_degC", "delta_K", 2.0),
        ("86 kPa", "Pa", 86000.0),
    ],
)
def test_unit_strings_convert_to_si(text, unit, expected):
    np.testing.assert_allclose(parse_quantity(text, unit, "k"), expected, rtol=1e-9)


def test_wrong_dimension_names_key_and_both_kinds():
    with pytest.raises(ConfigError) as info:
        parse_quantity("3 m", "kg", "rocket.dry_mass")
    assert str(info.value) == (
        "rocket.dry_mass: expected a mass (e.g. '22.5 kg' or a number in kg), got '3 m' (a length)"
    )


def test_full_config_values_in_si(cfg):
    np.testing.assert_allclose(cfg.rocket.diameter, 0.1524, rtol=1e-12)
    np.testing.assert_allclose(cfg.site.temperature, 303.15, rtol=1e-12)
    np.testing.assert_allclose(cfg.recovery[1].altitude, 304.8, rtol=1e-12)
    np.testing.assert_allclose(cfg.rocket.geometry.fins.thickness, 0.004, rtol=1e-12)
    np.testing.assert_allclose(cfg.rocket.geometry.roughness, 2e-5, rtol=1e-12)
    assert cfg.name == "example"
    assert cfg.source_path.name == "rocket.yaml"


def test_motor_file_read_with_defaults(cfg):
    motor = cfg.motor
    assert motor.data.designation == "T200"
    # .eng header: 0.25 kg propellant, 250 mm long, 38 mm diameter
    np.testing.assert_allclose(motor.propellant_mass_kg, 0.25, rtol=1e-12)
    np.testing.assert_allclose(motor.diameter_m, 0.038, rtol=1e-12)
    np.testing.assert_allclose(motor.propellant_cg_m, 3.2 - 0.125, rtol=1e-12)
    assert motor.propellant_mass is None  # the user's config is kept as written


def test_aero_tables_on_union_grid(cfg):
    tables = cfg.rocket.aerodynamics.tables
    # Barrowman is not used for CN/CP here (both tables given), so the grid is the union
    np.testing.assert_array_equal(tables.mach, [0.0, 1.0, 2.0, 3.0])
    assert tables.cd_power_off.shape == (4, 1) and tables.alpha_deg.shape == (1,)
    np.testing.assert_allclose(tables.cd_power_off[:, 0], [0.5, 0.8, 0.6, 0.6])
    np.testing.assert_allclose(tables.cd_power_on[:, 0], [0.45, 0.70, 0.60, 0.50])
    np.testing.assert_allclose(tables.cn_alpha_per_rad[:, 0], [10.0, 11.0, 12.0, 12.0])
    np.testing.assert_allclose(tables.cp_m[:, 0], [2.5, 2.6, 2.7, 2.7])
    assert tables.damping is not None and tables.damping[0].shape == (4,)


def test_defaults(tmp_path):
    cfg = load_config_text(MINIMAL, tmp_path, "minimal.yaml")
    sim = cfg.simulation
    assert (sim.flights, sim.seed, sim.integrator, sim.keep_trajectories) == (
        500,
        2017,
        "rkf45",
        1000,
    )
    assert (sim.dt, sim.descent_dt, sim.output_dt, sim.max_time) == (0.01, 0.05, 0.1, 1800.0)
    assert sim.chunk_size is None
    wind = cfg.wind
    assert (wind.profile, wind.exponent, wind.reference_height) == ("power_law", 0.143, 10.0)
    assert (wind.turbulence_intensity, wind.roughness_length, wind.speed) == (0.0, 0.03, 0.0)
    atm = cfg.atmosphere
    assert (atm.model, atm.density_scale, atm.temperature_offset) == ("standard", 1.0, 0.0)
    assert (cfg.launch.elevation, cfg.launch.azimuth) == (90.0, 0.0)
    assert (cfg.site.elevation, cfg.site.relative_humidity, cfg.site.temperature) == (
        0.0,
        0.0,
        None,
    )
    m = cfg.motor
    assert (m.type, m.thrust_scale, m.burn_time_scale) == ("solid", 1.0, 1.0)
    aero = cfg.rocket.aerodynamics
    assert (aero.cd_scale, aero.cn_scale, aero.barrowman) == (1.0, 1.0, False)
    assert cfg.recovery == [] and cfg.uncertainty.dispersions == {}
    np.testing.assert_allclose(aero.tables.cd_power_on, 0.43)
    np.testing.assert_allclose(m.propellant_cg_m, 2.0 - 0.3)
    assert cfg.name == "srtfs"


def test_dispersions_resolved_to_si(cfg):
    d = cfg.uncertainty.dispersions
    assert d["rocket.dry_mass"].sigma == 0.25 and d["rocket.dry_mass"].mean is None
    assert (d["wind.speed"].low, d["wind.speed"].high) == (2.0, 8.0)
    np.testing.assert_allclose(d["recovery.main.cd_area"].half_width, 0.9, rtol=1e-12)  # 10 % of 9
    np.testing.assert_allclose(
        d["motor.propellant_mass"].half_width, 0.01, rtol=1e-12
    )  # 4 % of 0.25
    t = d["site.temperature"]
    np.testing.assert_allclose([t.sigma, t.low, t.high], [2.0, 298.15, 308.15], rtol=1e-12)
    np.testing.assert_allclose(d["rocket.dry_cg"].values, [1.9, 1.9812], rtol=1e-12)
    np.testing.assert_allclose(cfg.uncertainty.noise["wind.speed"].sigma, 1852 / 3600, rtol=1e-12)
    assert cfg.uncertainty.noise["atmosphere.density_scale"].process == "wiener"


def test_resolved_yaml_round_trip(cfg, tmp_path):
    text = cfg.resolved_yaml()
    data = yaml.safe_load(text)
    assert data["rocket"]["diameter"] == pytest.approx(0.1524, rel=1e-12)
    assert data["motor"]["thrust_curve"] == str(tmp_path / "motors" / "test.eng")
    again = load_config_text(text, "/nonexistent", "stored.yaml")
    assert again == cfg
    assert again.resolved_yaml() == text


@settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    dry_mass=st.floats(1.5, 500.0),  # the dispersion's ±5σ band (0.25 kg) stays above 0 kg
    wind_speed=st.floats(0.0, 30.0),  # the uniform [2, 8] moves with it, clipped at 0 m/s
    elevation=st.floats(60.0, 87.5),  # and its ±5σ band (0.5°) below 90°
    cd_scale=st.floats(0.5, 2.0),
)
def test_round_trip_of_numeric_fields(cfg, dry_mass, wind_speed, elevation, cd_scale):
    changed = with_values(
        cfg,
        {
            "rocket.dry_mass": dry_mass,
            "wind.speed": wind_speed,
            "launch.elevation": elevation,
            "rocket.aerodynamics.cd_scale": cd_scale,
        },
    )
    again = load_config_text(changed.resolved_yaml(), None, "stored.yaml")
    assert again == changed
    assert get_path(again, "rocket.dry_mass") == dry_mass
    assert get_path(again, "launch.elevation") == elevation


def test_get_set_with_values(cfg):
    assert get_path(cfg, "recovery.main.cd_area") == 9.0
    np.testing.assert_allclose(get_path(cfg, "recovery.main.altitude"), 304.8)
    assert get_path(cfg, "motor.propellant_mass") == 0.25  # from the motor file
    changed = with_values(cfg, {"wind.speed": "8 kt", "recovery.main.cd_area": "10 m^2"})
    np.testing.assert_allclose(changed.wind.speed, 8 * 1852 / 3600, rtol=1e-12)
    assert changed.recovery_device("main").cd_area == 10.0
    assert changed.motor.data is cfg.motor.data  # unchanged files are not re-read
    assert changed.rocket.aerodynamics.tables is cfg.rocket.aerodynamics.tables
    # '%' stays relative to the new nominal: 10 % of 10 m^2
    np.testing.assert_allclose(
        changed.uncertainty.dispersions["recovery.main.cd_area"].half_width, 1.0
    )
    assert cfg.wind.speed == 5.0  # the original is untouched
    data = {"recovery": [{"name": "main", "cd_area": 1.0}]}
    set_path(data, "recovery.main.cd_area", 2.0)
    set_path(data, "wind.speed", 3.0)
    assert data == {"recovery": [{"name": "main", "cd_area": 2.0}], "wind": {"speed": 3.0}}


def test_a_changed_nominal_takes_its_dispersion_along(cfg):
    # levels written as numbers move by as much as the nominal (a sweep's point flies its
    # dispersion about the swept value); spreads stay; a level written in % follows anyway
    d = cfg.uncertainty.dispersions
    changed = with_values(cfg, {"motor.thrust_scale": 0.5, "wind.speed": 7.0,
                                "rocket.dry_cg": get_path(cfg, "rocket.dry_cg") + 0.1})
    e = changed.uncertainty.dispersions
    assert (e["motor.thrust_scale"].mean, e["motor.thrust_scale"].sigma) == (0.5, d["motor.thrust_scale"].sigma)
    np.testing.assert_allclose([e["wind.speed"].low, e["wind.speed"].high], [4.0, 10.0], rtol=1e-12)
    np.testing.assert_allclose(e["rocket.dry_cg"].values, np.add(d["rocket.dry_cg"].values, 0.1), rtol=1e-12)
    assert e["rocket.dry_mass"] == d["rocket.dry_mass"]  # no level: it follows the nominal already
    # bounds moved out of the key's valid range are clipped into it (wind 0 ± 3 m/s: [0, 3])
    clipped = with_values(cfg, {"wind.speed": 0.0}).uncertainty.dispersions["wind.speed"]
    assert (clipped.low, clipped.high) == (0.0, 3.0)
    # an unbounded level that leaves it is an error naming both
    with pytest.raises(ConfigError, match=r"motor.thrust_scale.*moved with motor.thrust_scale from 1 to 0.1"):
        with_values(cfg, {"motor.thrust_scale": 0.1})


def test_with_values_rebuilds_tables_and_validates(cfg):
    changed = with_values(cfg, {"rocket.aerodynamics.cp": [[0.0, 2.0], [3.0, 2.0]]})
    np.testing.assert_allclose(changed.rocket.aerodynamics.tables.cp_m, 2.0)
    with pytest.raises(ConfigError, match="rocket.dry_mass"):
        with_values(cfg, {"rocket.dry_mass": -1.0})
    with pytest.raises(ConfigError, match="did you mean wind.speed"):
        with_values(cfg, {"wind.sped": 3.0})


def test_quantity_unit_and_numeric_paths(cfg):
    assert quantity_unit("rocket.dry_mass") == "kg"
    assert quantity_unit("launch.elevation") == "deg"
    assert quantity_unit("wind.speed") == "m/s"
    assert quantity_unit("recovery.main.cd_area") == "m^2"
    assert quantity_unit("rocket.dry_pitch_inertia") == "kg m^2"
    assert quantity_unit("atmosphere.temperature_offset") == "K"
    assert quantity_unit("motor.thrust_scale") == ""
    paths = numeric_paths(cfg)
    for knob in (
        "motor.thrust_scale",
        "motor.burn_time_scale",
        "rocket.aerodynamics.cd_scale",
        "rocket.aerodynamics.cn_scale",
        "atmosphere.density_scale",
        "atmosphere.temperature_offset",
        "recovery.drogue.delay",
        "motor.propellant_mass",
    ):
        assert knob in paths
    assert "simulation.dt" not in paths and "rocket.geometry.fins.span" not in paths
    with pytest.raises(ConfigError, match="did you mean rocket.dry_mass"):
        quantity_unit("rocket.dry_mas")


def edited(change) -> str:
    """CONFIG with ``change(data)`` applied to its plain data."""
    data = yaml.safe_load(CONFIG)
    change(data)
    return yaml.safe_dump(data, sort_keys=False)


def test_barrowman_only(tmp_path):
    text = edited(lambda d: d["rocket"].update(aerodynamics={"barrowman": True}))
    cfg = load_config(write_project(tmp_path, text))
    tables = cfg.rocket.aerodynamics.tables
    assert tables.mach[0] == 0.0 and tables.mach[-1] == pytest.approx(5.0)
    assert np.all(np.diff(tables.mach) <= 0.05 + 1e-12)
    cp = np.interp(0.3, tables.mach, tables.cp_m[:, 0])
    assert 0.6 < cp < 3.2  # behind the nose, ahead of the tail
    assert np.all(tables.cd_power_on <= tables.cd_power_off)  # the jet fills part of the base
    assert "Barrowman" in tables.source and "drag build-up" in tables.source


def _hybrid(d):
    d["motor"] = {
        "thrust_curve": [[0, 500], [4, 500], [4.1, 0]],
        "type": "hybrid",
        "position": "3.2 m",
        "length": "1.2 m",
        "oxidizer": {"mass": "4 kg", "cg": "2.2 m", "flow": [[0, 1.0], [4, 1.0]]},
        "fuel": {"mass": "1 kg", "cg": "2.8 m", "flow": "aero/fuel.csv"},
    }
    del d["uncertainty"]["dispersions"]["motor.propellant_mass"]


def test_hybrid_motor(tmp_path):
    write_project(tmp_path, edited(_hybrid))
    (tmp_path / "aero" / "fuel.csv").write_text("t,mdot\n0,0.25\n4,0.25\n")
    cfg = load_config(tmp_path / "rocket.yaml")
    np.testing.assert_allclose(cfg.motor.propellant_mass_kg, 5.0)
    np.testing.assert_allclose(cfg.motor.propellant_cg_m, (4 * 2.2 + 1 * 2.8) / 5)
    np.testing.assert_allclose(cfg.motor.fuel.flow_data[1], [0.25, 0.25])
    np.testing.assert_allclose(cfg.motor.oxidizer.flow_data[0], [0.0, 4.0])


def test_hybrid_flow_tables_are_checked(tmp_path, capsys):
    # a negative or all-zero flow is refused naming its key; a missing flow file names the
    # flow's key (not the thrust curve's); a table far from its mass is a check warning
    from srtfs.analysis.rocket import rocket_summary
    from srtfs.cli import main

    def hybrid(oxidizer_flow=None, fuel_file="aero/fuel.csv"):
        def change(d):
            _hybrid(d)
            if oxidizer_flow is not None:
                d["motor"]["oxidizer"]["flow"] = oxidizer_flow
            d["motor"]["fuel"]["flow"] = fuel_file
        path = write_project(tmp_path, edited(change))
        (tmp_path / "aero" / "fuel.csv").write_text("t,mdot\n0,0.25\n4,0.25\n")
        return path

    for flow, words in (([[0, -0.2], [4, 1.0]], "motor.oxidizer.flow: a mass flow must not be negative"),
                        ([[0, 0.0], [4, 0.0]], "motor.oxidizer.flow: the table integrates to 0 kg")):
        with pytest.raises(ConfigError, match=words):
            load_config(hybrid(flow))
    with pytest.raises(FormatError, match=r"no such file \(named by motor.fuel.flow in") as info:
        load_config(hybrid(fuel_file="aero/nofuel.csv"))
    assert "thrust_curve" not in str(info.value)
    path = hybrid([[0, 20.0], [4, 20.0]])
    warnings = rocket_summary(load_config(path))["warnings"]
    assert any("motor.oxidizer.flow integrates to 80 kg, motor.oxidizer.mass is 4 kg" in w for w in warnings)
    assert not any("motor.fuel" in w for w in warnings)  # 0.25 kg/s for 4 s: its 1 kg
    assert main(["check", str(path)]) == 0 and "scaled to the mass" in capsys.readouterr().err
    assert not any("mass drains" in w for w in warnings)  # flows to 4 s, thrust to 4.1 s
    late = rocket_summary(load_config(hybrid([[0, 0.5], [8, 0.5]])))["warnings"]
    assert "motor.oxidizer.flow runs to 8 s, the thrust curve ends at 4.1 s: mass drains after the thrust stops" in late


def test_check_warns_of_a_centre_of_pressure_off_the_body_and_a_negative_normal_force(tmp_path):
    from srtfs.analysis.rocket import rocket_summary

    def change(d):
        d["rocket"]["aerodynamics"]["cp"] = {"mach": [0.0, 1.0, 2.0], "value": [5.0, 5.0, 5.0]}
    write_project(tmp_path, edited(change))
    warnings = rocket_summary(load_config(tmp_path / "rocket.yaml"))["warnings"]
    assert any("lies 5 m from the nose tip, off the body (0-3.2 m)" in w for w in warnings)
    assert not any("CN_alpha" in w for w in warnings)
    (tmp_path / "aero" / "cn_alpha.csv").write_text("mach,cn\n0.0,-10.0\n2.0,-12.0\n")
    warnings = rocket_summary(load_config(tmp_path / "rocket.yaml"))["warnings"]
    assert any("CN_alpha at Mach 0.3 is -10.3 /rad: not positive" in w for w in warnings)


def test_reference_motor_and_rasaero_export(tmp_path, shared_data):
    def change(d):
        d["motor"]["thrust_curve"] = str(shared_data / "motors" / "Cesaroni_N2500.eng")
        d["rocket"]["aerodynamics"] = {
            "rasaero": str(shared_data / "aero" / "martlet4_rasaero2_aeroplots.csv")
        }
        d["rocket"]["length"] = "6 m"

    cfg = load_config(write_project(tmp_path, edited(change)))
    motor = cfg.motor
    assert motor.data.designation == "N2500"
    np.testing.assert_allclose(motor.propellant_mass_kg, 6.778)  # the .eng header
    np.testing.assert_allclose(motor.length_m, 1.010)
    tables = cfg.rocket.aerodynamics.tables
    np.testing.assert_allclose(tables.alpha_deg, [0.0, 2.0, 4.0])
    # first row of the export: Mach 0.01, alpha 0: CD power-off 0.61395, CNalpha 12.890 /rad,
    # CP 201.942 in from the nose tip
    i = int(np.searchsorted(tables.mach, 0.01))
    np.testing.assert_allclose(tables.cd_power_off[i, 0], 0.613950383710079, rtol=1e-9)
    np.testing.assert_allclose(tables.cn_alpha_per_rad[i, 0], 12.8901562084334838, rtol=1e-9)
    np.testing.assert_allclose(tables.cp_m[i, 0], 201.9422566058666 * 0.0254, rtol=1e-9)


def test_sounding_read_at_load_time(tmp_path):
    (tmp_path / "upper_air.csv").write_text(
        "height_m,pressure_pa,temperature_k,wind_speed_mps,wind_direction_deg\n"
        "1400,86000,303.15,3,270\n3000,70000,292.0,8,260\n"
    )
    text = edited(
        lambda d: d.update(atmosphere={"sounding": "upper_air.csv", "temperature_offset": "2 degC"})
    )
    cfg = load_config(write_project(tmp_path, text))
    assert cfg.atmosphere.model == "sounding"  # implied by the sounding
    np.testing.assert_allclose(cfg.atmosphere.sounding_data.height_m, [1400.0, 3000.0])
    assert cfg.atmosphere.temperature_offset == 2.0  # a difference: 2 degC is 2 K
    assert "sounding_data" not in cfg.model_dump()["atmosphere"]


def test_model_dump_is_the_users_config(cfg):
    data = cfg.model_dump()
    assert "data" not in data["motor"] and "tables" not in data["rocket"]["aerodynamics"]
    assert data["motor"]["propellant_mass"] is None
    # the stored dispersion keeps the nominal as "empty" so that sweeps move it
    assert data["uncertainty"]["dispersions"]["rocket.dry_mass"]["mean"] is None
