"""`srtfs import` of damaged or hand-edited designs: a value that is no number, a size that is
negative or absurd, a word OpenRocket never writes, a fin set of no fins, a FIFO: each is
refused with exit 2 naming the file, the component and the element, and a refused import
leaves the -o folder as it was."""

from __future__ import annotations

import os
import pathlib

import pytest
import yaml

from srtfs.cli import main

DATA = pathlib.Path(__file__).resolve().parent / "data" / "openrocket"
MOTORS = DATA / "motors"
DESIGN = (DATA / "parachute.ork").read_text(encoding="utf-8")


def _edited(tmp_path, old: str, new: str, name: str = "edited.ork") -> pathlib.Path:
    assert DESIGN.count(old) >= 1, old
    path = tmp_path / name
    path.write_text(DESIGN.replace(old, new, 1), encoding="utf-8")
    return path


def _import(path, out, capsys, *extra) -> tuple[int, str]:
    code = main(["import", str(path), "--motors", str(MOTORS), "-o", str(out), *extra])
    return code, capsys.readouterr().err


@pytest.mark.parametrize(("old", "new", "words"), [
    ("<length>0.8</length>", "<length>0,8</length>", "bodytube 'Body': <length> '0,8' is not a number"),
    ("<length>0.8</length>", "<length>80 cm</length>", "bodytube 'Body': <length> '80 cm' is not a number"),
    ("<length>0.8</length>", "<length></length>", "bodytube 'Body': <length> '' is not a number"),
    ("<length>0.8</length>", "<length>-0.8</length>", "bodytube 'Body': <length> '-0.8' is negative"),
    ("<length>0.8</length>", "<length>1e308</length>", "<length> '1e308' is not a finite number of at most"),
    ("<length>0.8</length>", "<length>NaN</length>", "<length> 'NaN' is not a finite number"),
    ('density="1000.0" group="Custom">Test tube', 'density="1,0 g/cm3" group="Custom">Test tube',
     "<material density> '1,0 g/cm3' is not a number"),
    ('density="1000.0" group="Custom">Test tube', 'group="Custom">Test tube', "has no density"),
    ('density="1000.0" group="Custom">Test tube', 'density="-680" group="Custom">Test tube', "is negative"),
    ("<shape>conical</shape>", "<shape>bogus</shape>", "nosecone 'Nose': <shape> 'bogus' is none of OpenRocket's"),
    ("<finish>smooth</finish>", "<finish>glossy</finish>", "<finish> 'glossy' is none of OpenRocket's"),
    ("<fincount>3</fincount>", "<fincount>0</fincount>", "0 fins: a fin set has a whole number of them"),
    ("<fincount>3</fincount>", "<fincount>2.5</fincount>", "2.5 fins: a fin set has a whole number of them"),
    ("<deploydelay>0.5</deploydelay>", "<deploydelay></deploydelay>", "<deploydelay> '' is not a number"),
    ('<axialoffset method="top">0.05</axialoffset>', '<axialoffset method="sideways">0.05</axialoffset>',
     "<axialoffset method='sideways'> is none of OpenRocket's"),
    ("<deployevent>altitude</deployevent>", "<deployevent>bogus</deployevent>",
     "parachute 'Main': <deployevent> 'bogus' is none of OpenRocket's"),
    ("<deploydelay>0.5</deploydelay>", "<deploydelay>half</deploydelay>", "<deploydelay> 'half' is not a number"),
    ("<delay>4.0</delay>", "<delay>P</delay>", "motor <delay> 'P': seconds, or 'none' for a plugged motor"),
    ("<delay>4.0</delay>", "<delay>NaN</delay>", "<motor delay> 'NaN' is not a finite number"),
    ("<length>0.2</length>", "<length>0</length>",  # (an internal error of the drag build-up)
     "nosecone 'Nose': <length> 0 m: a nose cone needs a length above 0"),
    ("<ignitionevent>automatic</ignitionevent>", "<ignitionevent>whenever</ignitionevent>",
     "<ignitionevent> 'whenever' is none of OpenRocket's (automatic, launch, ejectioncharge, burnout, never)"),
])
def test_a_value_openrocket_never_writes_is_refused_naming_it(tmp_path, capsys, old, new, words):
    code, err = _import(_edited(tmp_path, old, new), tmp_path / "out", capsys)
    assert code == 2 and words in err and "edited.ork" in err, err
    assert "internal error" not in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "out").exists()  # nothing written


def test_a_refused_import_with_overwrite_keeps_the_folder_as_it_was(tmp_path, capsys):
    # the design's values make no valid config (a parachute of no area): the good import's
    # files stay, none of the bad one's arrive
    out = tmp_path / "out"
    assert _import(DATA / "parachute.ork", out, capsys)[0] == 0
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    bad = _edited(tmp_path, "<diameter>0.8</diameter>", "<diameter>0.0</diameter>")
    code, err = _import(bad, out, capsys, "--overwrite")
    assert code == 2, err
    assert "edited.ork: its values make no valid config: recovery.Main.cd_area: must be greater than 0" in err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert not any(p.name.startswith(".srtfs-import-") for p in out.iterdir())


def test_a_launch_deployment_deploys_its_delay_after_launch(tmp_path, capsys):
    # OpenRocket's "launch" event plus a delay always fires: a timed deployment (it was dropped,
    # and the rocket flew without its main)
    path = _edited(tmp_path, "<deployevent>altitude</deployevent>", "<deployevent>launch</deployevent>")
    assert _import(path, tmp_path / "out", capsys)[0] == 0
    (config,) = (tmp_path / "out").glob("*.yaml")
    main_chute = next(d for d in yaml.safe_load(config.read_text())["recovery"] if d["name"] == "Main")
    assert main_chute["deploy"] == "time" and main_chute["time"] == 0.5


def test_a_design_without_deployment_event_deploys_at_ejection_and_accents_are_kept_readable(tmp_path, capsys):
    text = DESIGN.replace("<deployevent>altitude</deployevent>", "", 1).replace("<name>Main</name>",
                                                                             "<name>Été</name>", 1)
    path = tmp_path / "plain.ork"
    path.write_text(text, encoding="utf-8")
    assert _import(path, tmp_path / "out", capsys)[0] == 0
    (config,) = (tmp_path / "out").glob("*.yaml")
    devices = {d["name"]: d for d in yaml.safe_load(config.read_text())["recovery"]}
    assert devices["Ete"]["deploy"] == "time"  # OpenRocket's default: the ejection charge
    assert "recovery 'Été' is named 'Ete' in the config" in (tmp_path / "out" / "IMPORT_NOTES.md").read_text()


def test_every_device_left_out_is_warned_of(tmp_path, capsys):
    path = tmp_path / "never.ork"
    path.write_text(DESIGN.replace("<deployevent>altitude</deployevent>", "<deployevent>never</deployevent>")
                    .replace("<deployevent>apogee</deployevent>", "<deployevent>never</deployevent>"),
                    encoding="utf-8")
    code, err = _import(path, tmp_path / "out", capsys)
    assert code == 0
    assert "warning: recovery: no device of the design deploys in this flight (Main, Drogue left out" in err


def test_a_fifo_is_refused_without_blocking(tmp_path, capsys):
    fifo = tmp_path / "pipe.ork"
    os.mkfifo(fifo)
    code, err = _import(fifo, tmp_path / "out", capsys)
    assert code == 2 and "cannot read the design: is a named pipe (FIFO)" in err, err


SIMULATED = (DATA / "with_simulation.ork").read_text(encoding="utf-8")  # its motor: 100 N·s, class G


def _simulated(tmp_path, *edits) -> pathlib.Path:
    text = SIMULATED
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "sim.ork"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(("designation", "status", "warned"), [
    ("G100", "uptodate", []),
    ("C100", "uptodate", ["motor Test C100: its curve (rebuilt from simulation 'Hand sim'",
                          "gives 100 N·s, a class G impulse, not class C"]),
    ("G100", "outdated", ["simulation 'Hand sim' is outdated in the design"]),
])
def test_a_motor_or_simulation_that_does_not_fit_is_warned_of(tmp_path, capsys, designation, status, warned):
    path = _simulated(tmp_path, ("<designation>T100</designation>", f"<designation>{designation}</designation>"),
                      ('<simulation status="uptodate">', f'<simulation status="{status}">'))
    code = main(["import", str(path), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 0, err
    assert all(w in err for w in warned) and (warned or "warning" not in err), err


def test_two_simulations_of_one_name_are_refused(tmp_path, capsys):
    start, end = SIMULATED.index("<simulation "), SIMULATED.index("</simulation>") + len("</simulation>")
    path = tmp_path / "twice.ork"
    path.write_text(SIMULATED[:end] + SIMULATED[start:end] + SIMULATED[end:], encoding="utf-8")
    assert main(["import", str(path), "--simulation", "hand sim", "-o", str(tmp_path / "out")]) == 2
    assert "2 stored simulations are named 'hand sim' (the 1st, 2nd); rename them apart" in capsys.readouterr().err


@pytest.mark.parametrize("version", ['version="7.3"', ""])
def test_a_document_version_openrocket_does_not_read_is_warned_and_read(tmp_path, capsys, version):
    # OpenRocket reads such a file "anyway" with a warning; so does the importer, and says so
    path = _edited(tmp_path, 'version="1.10"', version)
    code, err = _import(path, tmp_path / "out", capsys)
    assert code == 0, err
    what = "document version '7.3'" if version else "no document version"
    assert f"{what} (written by 'hand-written test design'), not one OpenRocket reads (1.0–1.11)" in err, err
    assert "read as 1.11" in (tmp_path / "out" / "IMPORT_NOTES.md").read_text(encoding="utf-8")
