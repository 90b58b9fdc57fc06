"""`srtfs check`: the resolved rocket, in a table or as JSON, with hand-calculated values."""

from __future__ import annotations

import json
import math

import numpy as np
import yaml

import srtfs.cli.check  # noqa: F401  (registers the command on the app)
from srtfs.analysis.rocket import rocket_summary
from srtfs.cli import main
from srtfs.config import load_config, load_config_text
from test_config import CONFIG, MINIMAL, write_project

G0 = 9.80665  # standard gravity (3rd CGPM, 1901)
RHO0 = 1.225  # US Standard Atmosphere 1976, sea-level density


def check_json(path, capsys) -> tuple[int, dict, str]:
    capsys.readouterr()
    code = main(["check", str(path), "--json"])
    captured = capsys.readouterr()
    return code, json.loads(captured.out), captured.err


def test_table_output(tmp_path, capsys):
    path = write_project(tmp_path)
    capsys.readouterr()
    assert main(["check", str(path)]) == 0
    captured = capsys.readouterr()
    for text in ("static margin", "CP at Mach 0.3", "T200", "class I", "rail exit speed"):
        assert text in captured.out
    # a 401 N s motor under a 22.75 kg rocket: thrust-to-weight 0.9, stays on the rail
    assert "warning: thrust-to-weight is 0.9" in captured.err
    assert "never leaves the rail" in captured.err


def test_json_summary_against_hand_calculation(tmp_path, capsys):
    code, s, _ = check_json(write_project(tmp_path), capsys)
    assert code == 0
    liftoff_kg = 22.5 + 0.25  # dry mass + the .eng header's propellant
    cg_m = (22.5 * 1.95 + 0.25 * (3.2 - 0.125)) / liftoff_kg  # propellant at the motor's mid-length
    cp_m = 2.5 + 0.3 * (2.6 - 2.5)  # the inline CP table at Mach 0.3
    np.testing.assert_allclose(s["liftoff_mass_kg"], liftoff_kg, rtol=1e-12)
    np.testing.assert_allclose(s["cg_liftoff_m"], cg_m, rtol=1e-12)
    np.testing.assert_allclose(s["cp_m"], cp_m, rtol=1e-12)
    np.testing.assert_allclose(s["static_margin_liftoff_cal"], (cp_m - cg_m) / 0.1524, rtol=1e-9)
    np.testing.assert_allclose(s["static_margin_burnout_cal"], (cp_m - 1.95) / 0.1524, rtol=1e-9)
    m = s["motor"]
    np.testing.assert_allclose(m["total_impulse_ns"], 200 * 2.0 + 0.5 * 200 * 0.01, rtol=1e-12)
    assert m["impulse_class"] == "I"  # 320 < 401 <= 640 N s
    np.testing.assert_allclose(m["burn_time_s"], 2.01)
    np.testing.assert_allclose(m["max_thrust_n"], 200.0)
    np.testing.assert_allclose(s["thrust_to_weight_max"], 200.0 / (liftoff_kg * G0), rtol=1e-12)
    drogue = s["recovery"][0]
    np.testing.assert_allclose(
        drogue["descent_rate_sea_level_mps"], math.sqrt(2 * 22.5 * G0 / (RHO0 * 0.6)), rtol=1e-4
    )
    assert s["rail_exit_speed_mps"] is None
    assert len(s["warnings"]) == 2


def test_rail_exit_constant_thrust(tmp_path):
    # 2000 N on 20 kg, vertical: a = 100 - g; v = sqrt(2 a L), t = sqrt(2 L / a) (no drag).
    data = yaml.safe_load(MINIMAL)
    data["motor"] = {
        "thrust_curve": [[0, 2000], [3, 2000], [3.01, 0]],
        "position": 2.0,
        "propellant_mass": 1e-6,
        "length": 0.5,
    }
    data["rocket"]["dry_mass"] = 20.0
    data["launch"] = {"rail_length": 5.0, "elevation": 90}
    s = rocket_summary(load_config_text(yaml.safe_dump(data), tmp_path, "c.yaml"))
    a = 2000 / 20.0 - G0
    np.testing.assert_allclose(s["rail_exit_speed_mps"], math.sqrt(2 * a * 5.0), rtol=1e-5)
    np.testing.assert_allclose(s["rail_exit_time_s"], math.sqrt(2 * 5.0 / a), rtol=1e-4)
    # at 60 deg only g sin(60 deg) acts along the rail
    data["launch"]["elevation"] = 60
    s = rocket_summary(load_config_text(yaml.safe_dump(data), tmp_path, "c.yaml"))
    a = 2000 / 20.0 - G0 * math.sin(math.radians(60))
    np.testing.assert_allclose(s["rail_exit_speed_mps"], math.sqrt(2 * a * 5.0), rtol=1e-5)


def test_plausible_high_power_rocket(tmp_path, capsys, shared_data):
    data = yaml.safe_load(CONFIG)
    data["motor"]["thrust_curve"] = str(shared_data / "motors" / "Cesaroni_N2500.eng")
    data["rocket"]["aerodynamics"] = {"barrowman": True}
    path = tmp_path / "rocket.yaml"
    write_project(tmp_path, yaml.safe_dump(data))
    code, s, err = check_json(path, capsys)
    assert code == 0
    m = s["motor"]
    assert m["designation"] == "N2500" and m["impulse_class"] == "N"
    np.testing.assert_allclose(m["total_impulse_ns"], 13766, rtol=0.01)  # published: 13,766 N s
    np.testing.assert_allclose(m["burn_time_s"], 5.42)
    assert 1.0 < s["static_margin_liftoff_cal"] < 4.0
    assert s["static_margin_burnout_cal"] > s["static_margin_liftoff_cal"]  # CG moves forward
    assert 5.0 < s["thrust_to_weight_max"] < 30.0
    assert 15.0 < s["rail_exit_speed_mps"] < 40.0
    np.testing.assert_allclose(s["liftoff_mass_kg"], 22.5 + 6.778)
    cfg = load_config(path)
    assert s["cp_m"] < cfg.rocket.length


def test_help_has_example(capsys):
    main(["check", "--help"])
    assert "Example: srtfs check configs/example.yaml" in capsys.readouterr().out


def test_no_recovery_is_warned(tmp_path, capsys):
    path = write_project(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["recovery"], data["uncertainty"] = [], {}
    path.write_text(yaml.safe_dump(data))
    code, s, _ = check_json(path, capsys)
    assert code == 0 and "no recovery device: every flight comes down ballistic" in s["warnings"]
    assert len(s["warnings"]) == 3


def test_a_negative_margin_is_called_unstable():
    from srtfs.analysis.rocket import _warnings

    summary = {"static_margin_liftoff_cal": -4.29, "static_margin_burnout_cal": 0.5,
               "thrust_to_weight_max": 10.0, "rail_exit_speed_mps": 30.0, "recovery": [{}]}
    out = _warnings(summary)
    assert out[0].startswith("static margin at liftoff is -4.29 cal: unstable (the centre of pressure")
    assert "under-stable" in out[1]


def test_a_timed_deployment_during_the_burn_is_warned(tmp_path, capsys):
    path = write_project(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["recovery"] = [{"name": "main", "cd_area": "9 m^2", "deploy": "time", "time": "1 s",
                         "delay": "0.5 s"}]
    path.write_text(yaml.safe_dump(data))
    code, s, _ = check_json(path, capsys)
    assert code == 0
    assert "recovery.main opens at 1.5 s, during the motor's burn (to 2.01 s): the motor pushes on " \
           "under the open canopy" in s["warnings"]



def test_check_lists_the_uncertainties_as_resolved(capsys):
    # the example's dispersions and noise, each in SI with its unit and the nominal it is about
    import pathlib

    example = pathlib.Path(__file__).parents[1] / "configs" / "example.yaml"
    code, s, _ = check_json(example, capsys)
    unc = s["uncertainty"]
    assert code == 0 and unc["design"] == "random"
    assert unc["dispersions"]["rocket.dry_mass"] == {"distribution": "normal", "sigma": 0.25, "unit": "kg",
                                                     "nominal": 42.0}
    main_area = unc["dispersions"]["recovery.main.cd_area"]  # '10 %' of the nominal 9 m²
    assert main_area["distribution"] == "uniform" and abs(main_area["half_width"] - 0.9) < 1e-12
    assert unc["noise"]["atmosphere.density_scale"] == {"process": "wiener", "sigma": 0.002, "unit": "",
                                                        "nominal": 1.0}
    from srtfs.cli.check import _spec_text

    assert _spec_text(unc["dispersions"]["rocket.dry_mass"]) == "normal: σ 0.25 kg about the nominal 42 kg"
    assert _spec_text(unc["noise"]["atmosphere.density_scale"]) == "wiener: σ 0.002/√s"
    assert main(["check", str(example)]) == 0
    out = capsys.readouterr().out
    assert "dispersion rocket.dry_mass" in out and "noise atmosphere.density_scale" in out


def test_a_margin_lost_at_the_mach_flown_is_warned_of():
    # tiny.yaml: CG at burnout (when the Mach peaks) the dry CG, 0.7 m, d = 0.08 m; a CP table
    # 0.95 m to Mach 0.8, then falling linearly to 0.5 m at Mach 2 (a supersonic shift forward)
    import pathlib

    from srtfs.analysis.rocket import mach_margin_warning

    text = (pathlib.Path(__file__).parent / "data" / "tiny.yaml").read_text(encoding="utf-8")
    shifted = text.replace("cp: {mach: [0.0, 2.0], value: [0.95, 0.95]}",
                           "cp: {mach: [0.0, 0.8, 2.0], value: [0.95, 0.95, 0.5]}")
    assert shifted != text
    cfg = load_config_text(shifted)
    cg = 0.7
    # at Mach 1.2 the CP is 0.95 - 0.45 * 0.4 / 1.2 = 0.80 m, behind the CG: nothing to say
    assert mach_margin_warning(cfg, 1.2) is None
    # at Mach 1.5 it is 0.95 - 0.45 * 0.7 / 1.2 = 0.6875 m, ahead of it
    warning = mach_margin_warning(cfg, 1.5)
    margin = (0.95 - 0.45 * 0.7 / 1.2 - cg) / 0.08
    assert warning is not None and f"{margin:.2f} cal at Mach 1.50" in warning, warning
    assert "the flights reached Mach 1.50" in warning and f"burnout CG at {cg:.3f} m" in warning
    # at Mach 1.45 the CP is 0.95 - 0.45 * 0.65 / 1.2 = 0.706 m: ahead of the liftoff CG
    # (0.733 m), behind the burnout one: no alarm (the liftoff CG had raised one)
    assert mach_margin_warning(cfg, 1.45) is None
    assert mach_margin_warning(load_config_text(text), 1.5) is None  # CP fixed at 0.95 m
