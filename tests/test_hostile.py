"""Hostile input, one case per class of issue #14: exit 2 with one line naming the culprit (or 1 for
a run whose flights all failed), never a traceback, nothing lost (docs/errors.md)."""

from __future__ import annotations

import glob
import json
import os
import pathlib
import subprocess
import sys
import tempfile

import h5py
import numpy as np
import pytest
import yaml

import srtfs
from clikit import SMALL, TINY, assert_contract, cli, tiny_data, tiny_store, write_config
from mckit import datasets

CLI = [sys.executable, "-c", "import sys; from srtfs.cli import main; sys.exit(main(sys.argv[1:]))"]


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> pathlib.Path:
    """A complete store of the tiny rocket (3 flights)."""
    return tiny_store(tmp_path_factory.mktemp("hostile"))


# --- usage errors ------------------------------------------------------------------------------

USAGE = [
    (["frob"], "unknown command 'frob'"),
    (["run", TINY, "--bogus"], "srtfs run: unknown option '--bogus'"),
    (["run", TINY, "--flight", "3"], "did you mean --flights"),
    (["run", TINY, "--flights", "0"], "srtfs run: --flights: expected a number >= 1, got '0'"),
    (["run", TINY, "--flights", "5", "--flights", "0"],  # the last one counts, and is quoted
     "srtfs run: --flights: expected a number >= 1, got '0'"),
    (["run", TINY, "--workers", "-1"], "--workers: expected a number >= 1, got '-1'"),
    (["run", TINY, "--seed", "abc"], "--seed: expected a whole number, got 'abc'"),
    (["run", TINY, "--seed", str(2**70)], "--seed: expected a number <= 9223372036854775807"),
    (["run", TINY, "--scheduler"], "srtfs run: option --scheduler needs a value"),
    (["run", TINY, "--scheduler", "localhost"], "--scheduler: expected an address tcp://HOST:PORT"),
    (["stats"], "srtfs stats: missing argument RESULTS.H5"),
    (["kml", "x.h5"], "srtfs kml: missing option -o / --output"),
    (["cep", "x.h5", "--levels", "50,abc"], "--levels: 'abc' is not a number"),
]


@pytest.mark.parametrize(("args", "expected"), USAGE, ids=[" ".join(map(str, a))[:40] for a, _ in USAGE])
def test_usage_errors_exit_2_with_one_line(args, expected):
    rc, _, err = cli(*args)
    assert_contract(rc, err)
    assert rc == 2 and expected in err, err


def test_debug_shows_a_traceback():
    with pytest.raises(Exception, match="No such command"):
        cli("--debug", "frob")


def test_debug_after_the_command_too(tmp_path):
    # the internal-error line says "run with --debug": where a user adds it, at the end
    from srtfs.errors import StoreError

    with pytest.raises(StoreError, match="no such results file"):
        cli("stats", str(tmp_path / "none.h5"), "--debug")


def test_real_exit_codes_in_a_subprocess(tmp_path):
    proc = subprocess.run([*CLI, "run", str(TINY), "--flights", "0"], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "--flights" in proc.stderr
    proc = subprocess.run([*CLI, "stats", str(tmp_path / "none.h5")], capture_output=True, text=True)
    assert proc.returncode == 2 and "no such results file" in proc.stderr


# --- ranges and plausibility --------------------------------------------------------------------

def _dispersion(key, spec):
    def change(d):
        d["uncertainty"]["dispersions"][key] = spec
    return change


def _set(section, key, value):
    def change(d):
        d[section][key] = value
    return change


def _set_rocket(key, value):
    return _set("rocket", key, value)


RANGES = [
    (_dispersion("rocket.dry_mass", {"distribution": "uniform", "half_width": "150 %"}),
     "rocket.dry_mass: the uniform's range [-1, 5] kg leaves the valid range"),
    (_dispersion("launch.elevation", {"distribution": "normal", "sigma": "30 deg"}),
     "±5σ band"),
    (_dispersion("rocket.dry_mass", {"distribution": "choice", "values": ["2 kg", "-1 kg"]}),
     "values: -1 kg is outside the valid range of rocket.dry_mass"),
    (_dispersion("launch.elevation", {"distribution": "uniform", "low": 80, "high": 100}),
     "[80, 100] deg leaves the valid range of launch.elevation (> 0 deg and <= 90 deg)"),
    (_dispersion("launch.rail_length", {"distribution": "normal", "sigma": "1 m"}),
     "truncated_normal"),
    (_set_rocket("dry_mass", "1e308 kg"), "rocket.dry_mass: 1e+308 kg is above the plausibility bound"),
    (_set("simulation", "dt", "1e-9 s"), "simulation.dt: 1e-09 s is below the plausibility bound"),
    (_set("simulation", "seed", 2**70), "simulation.seed: must be less than or equal to"),
    (lambda d: d["motor"].update(thrust_curve=[[0, 0], [0.1, 1e308], [1, 0]]),
     "above the plausibility bound 1e+07 N"),
]


@pytest.mark.parametrize(("change", "expected"), RANGES, ids=[e[:30] for _, e in RANGES])
def test_out_of_range_values_are_named(tmp_path, change, expected):
    data = tiny_data()
    change(data)
    rc, _, err = cli("check", write_config(tmp_path, data))
    assert_contract(rc, err)
    assert rc == 2 and expected in err, err


def test_legal_edge_values_stay_legal(tmp_path):
    data = tiny_data()
    data["rocket"]["aerodynamics"]["cd"] = 0.0  # zero drag (SPEC §7)
    data["recovery"][0].update(cd_area="1e-6 m^2", delay=0)
    data["uncertainty"]["dispersions"]["launch.elevation"] = {
        "distribution": "truncated_normal", "sigma": "30 deg", "low": "60 deg", "high": "90 deg"}
    rc, _, err = cli("check", write_config(tmp_path, data))
    assert rc == 0, err


def test_negative_cd_in_a_csv_names_file_and_line(tmp_path):
    (tmp_path / "cd.csv").write_text("mach,cd\n0,0.5\n1,-0.2\n")
    data = tiny_data()
    aero = data["rocket"]["aerodynamics"]
    aero.pop("cd")
    aero["cd_power_off"] = "cd.csv"
    rc, _, err = cli("check", write_config(tmp_path, data))
    assert_contract(rc, err)
    assert rc == 2 and "cd.csv:3: CD -0.2 is below 0" in err, err


def test_sounding_below_the_pad(tmp_path):
    (tmp_path / "s.csv").write_text(
        "height_m,pressure_pa,temperature_k,wind_speed_mps,wind_direction_deg\n"
        "100,101000,288,1,0\n900,92000,283,2,10\n")
    data = tiny_data()
    data["atmosphere"] = {"model": "sounding", "sounding": "s.csv"}
    rc, _, err = cli("check", write_config(tmp_path, data))
    assert_contract(rc, err)
    assert rc == 2 and "s.csv" in err and "not above the pad (1500 m)" in err, err


def test_misspelt_required_key_and_unicode_key(tmp_path):
    data = tiny_data()
    data["launch"]["rail_lenght"] = data["launch"].pop("rail_length")
    rc, _, err = cli("check", write_config(tmp_path, data))
    assert rc == 2 and "launch.rail_length: required key is missing; found 'rail_lenght'" in err
    data = tiny_data()
    data["rocket"]["dry\u200bmass"] = 1.0
    rc, _, err = cli("check", write_config(tmp_path, data))
    assert rc == 2 and "rocket.dry\\u200bmass: unknown key" in err, err


def test_tiny_step_warns_and_a_step_longer_than_the_burn(tmp_path):
    from srtfs.config import load_config
    from srtfs.config.plausible import step_warnings

    data = tiny_data()
    data["simulation"].update(dt="1e-5 s", descent_dt="1e-5 s", output_dt="0.5 s")
    assert "far below" in step_warnings(load_config(write_config(tmp_path, data)))[0]
    data["simulation"].update(dt="2 s", descent_dt="2 s", output_dt="2 s")
    warned = step_warnings(load_config(write_config(tmp_path, data)))
    assert "longer than the motor burn" in warned[0] and "descent_dt 2 s is far above" in warned[1]
    data["simulation"].update(dt="0.1 s", descent_dt="0.1 s", output_dt="0.1 s")  # of a 0.2 s+ burn
    warned = step_warnings(load_config(write_config(tmp_path, data)))
    assert len(warned) == 1 and "dt 0.1 s is far above what a rocket flight needs" in warned[0], warned
    data["simulation"].update(dt="0.01 s", descent_dt="0.05 s", output_dt="0.1 s", max_time="800 s")
    data["uncertainty"] = {"noise": {"atmosphere.density_scale": {"process": "wiener", "sigma": 0.05}}}
    warned = step_warnings(load_config(write_config(tmp_path, data)))
    assert warned == ["uncertainty.noise.atmosphere.density_scale: a random walk of σ 0.05/√s spreads "
                      "1.4 over max_time 800 s: the scale wanders to 0 (where it is held) on many flights"]


# --- files --------------------------------------------------------------------------------------

@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_a_fifo_is_refused_without_blocking(tmp_path, store):
    os.mkfifo(tmp_path / "pipe.eng")
    data = tiny_data()
    data["motor"]["thrust_curve"] = "pipe.eng"
    rc, _, err = cli("check", write_config(tmp_path, data))
    assert rc == 2 and "pipe.eng: is a named pipe (FIFO)" in err, err
    rc, _, err = cli("stats", tmp_path / "pipe.eng")
    assert rc == 2 and "named pipe" in err
    rc, _, err = cli("check", tmp_path / "pipe.eng")
    assert rc == 2 and "named pipe" in err
    rc, _, err = cli("compare", store, "--flight-log", tmp_path / "pipe.eng")
    assert rc == 2 and "named pipe" in err


def test_a_symlinked_file_is_named_as_written(tmp_path):
    target = tmp_path / "real"
    target.mkdir()
    (target / "m.eng").write_text("broken\n")
    (tmp_path / "link.eng").symlink_to(target / "m.eng")
    data = tiny_data()
    data["motor"]["thrust_curve"] = "link.eng"
    rc, _, err = cli("check", write_config(tmp_path, data))
    assert rc == 2 and "link.eng" in err and "real" not in err, err


# --- outputs never lose an input ----------------------------------------------------------------

def test_outputs_never_replace_the_input_store(tmp_path, store):
    before = store.read_bytes()
    rc, _, err = cli("kml", store, "-o", store)
    assert rc == 2 and "is an input of this command" in err
    rc, _, err = cli("kml", store, "-o", store, "--overwrite")
    assert rc == 2 and store.read_bytes() == before
    rc, _, err = cli("cep", store, "--kml", store, "--overwrite")
    assert rc == 2 and store.read_bytes() == before


def test_output_files_need_overwrite_and_a_real_place(tmp_path, store):
    kml = tmp_path / "a.kml"
    kml.write_text("mine")
    rc, _, err = cli("kml", store, "-o", kml)
    assert rc == 2 and "exists; use --overwrite" in err and kml.read_text() == "mine"
    assert cli("kml", store, "-o", kml, "--overwrite")[0] == 0
    rc, _, err = cli("kml", store, "-o", tmp_path)
    assert rc == 2 and "is a folder" in err
    rc, _, err = cli("kml", store, "-o", tmp_path / "missing" / "a.kml")
    assert rc == 2 and "does not exist" in err
    (tmp_path / "file").write_text("x")
    rc, _, err = cli("plot", store, "-o", tmp_path / "file")
    assert rc == 2 and "is a file, not a folder" in err


def test_run_output_is_not_the_config(tmp_path):
    config = write_config(tmp_path, tiny_data())
    rc, _, err = cli("run", config, "-o", config, "--overwrite", "--flights", 1)
    assert rc == 2 and "is the config itself" in err
    assert yaml.safe_load(config.read_text())["name"] == "tiny"


def test_a_second_writer_is_refused_and_changes_nothing(tmp_path, store):
    from srtfs.store.lock import OutputLock

    copy = tmp_path / "busy.h5"
    copy.write_bytes(store.read_bytes())
    before = copy.read_bytes()
    with OutputLock(copy):  # as a first run holds it
        rc, _, err = cli("run", TINY, "-o", copy, "--overwrite", "--flights", 1, "--quiet")
        assert rc == 2 and "another srtfs run is writing this store" in err
        rc, _, err = cli("run", "-o", copy, "--resume")
        assert rc == 2 and "another srtfs run" in err
    assert copy.read_bytes() == before
    assert not (tmp_path / ".busy.h5.lock").exists()


def test_huge_runs_are_refused_before_writing(tmp_path):
    out = tmp_path / "huge.h5"
    rc, _, err = cli("run", TINY, "-o", out, "--flights", 10**9)
    assert_contract(rc, err)
    assert rc == 2 and "the store needs about" in err and "--force" in err
    assert list(tmp_path.iterdir()) == []


def test_a_seed_beyond_64_bits_leaves_nothing(tmp_path):
    data = tiny_data()
    config = write_config(tmp_path, data)
    out = tmp_path / "s.h5"
    with pytest.raises(srtfs.errors.InputError, match="seed"):
        srtfs.run(srtfs.load_config(config), out, seed=2**70)
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]


def test_a_run_whose_flights_all_fail_exits_1(tmp_path):
    data = tiny_data()
    data["rocket"]["dry_mass"] = "200 kg"  # thrust-to-weight below 1
    data["uncertainty"]["dispersions"] = {}
    out = tmp_path / "heavy.h5"
    rc, _, err = cli("run", write_config(tmp_path, data), "-o", out, "--flights", 2, "--quiet")
    assert rc == 1 and "every flight failed (2 never left the rail)" in err, err
    assert out.exists()
    # --json still prints its object first: no statistic, the failures by reason
    rc, text, err = cli("run", write_config(tmp_path, data), "-o", out, "--flights", 2, "-q", "--json",
                        "--overwrite")
    report = json.loads(text)
    assert rc == 1 and "every flight failed" in err, err
    assert report["succeeded"] == 0 and report["failures"] == {"never left the rail": 2}
    assert report["apogee_agl_m"]["mean"] is None and report["cep_m"] is None
    assert "warning" not in err  # (the API's warning: the command says it as its error)
    # the Python API warns, in memory and into a file (nothing else would say so)
    cfg = srtfs.load_config(write_config(tmp_path, data))
    with pytest.warns(srtfs.errors.FlightsFailedWarning, match="every flight failed"):
        res = srtfs.simulate(cfg, flights=2)
    assert not res.ok.any()
    with pytest.warns(srtfs.errors.FlightsFailedWarning, match="heavy.h5: every flight failed"):
        srtfs.run(cfg, out, flights=2, workers=1, overwrite=True)


def test_simulate_leaves_nothing_behind():
    cfg = srtfs.load_config(TINY)
    pattern = os.path.join(tempfile.gettempdir(), "srtfs-*")
    before = set(glob.glob(pattern))
    res = srtfs.simulate(cfg, flights=2, seed=1)
    assert res.trajectory("east_m").shape[0] == 2
    del res
    res = srtfs.simulate(cfg, flights=2, seed=1)
    res.close()
    assert set(glob.glob(pattern)) - before == set()


# --- damaged stores -----------------------------------------------------------------------------

FLIGHTS, CHUNK = 20, 5
KILL = """
import os, sys
import srtfs
from srtfs.config import load_config
from srtfs.store import writer
mode = sys.argv[1]
stage, fold = writer.accumulators.stage, writer.accumulators.fold
def dying_stage(f, chunk, acc):
    if mode == "stage" and chunk == 2:
        f.flush()
        os._exit(3)
    return stage(f, chunk, acc)
def dying_fold(f):
    if mode == "fold" and writer.accumulators.folded_chunks(f) == 2:
        group = f[writer.accumulators.GROUP]
        merged = writer.accumulators._read(group["folded"]).merge(writer.accumulators._read(group["2"]))
        writer.accumulators._write(group, "folded_next", merged).attrs["chunks"] = 3
        f.flush()
        os._exit(3)
    return fold(f)
writer.accumulators.stage, writer.accumulators.fold = dying_stage, dying_fold
srtfs.run(load_config(sys.argv[3]), sys.argv[2], workers=1)
"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("damage")
    data = yaml.safe_load(SMALL.read_text())
    data["simulation"].update(flights=FLIGHTS, chunk_size=CHUNK)
    config = folder / "small.yaml"
    config.write_text(yaml.safe_dump(data))
    ref = srtfs.run(srtfs.load_config(config), folder / "ref.h5", workers=1)
    return config, ref


def flip(path, dataset: str, index: int) -> None:
    """Invert one byte in the middle of HDF5 chunk ``index`` of ``dataset``."""
    with h5py.File(path, "r") as f:
        info = f[dataset].id.get_chunk_info(index)
    with open(path, "r+b") as fh:
        fh.seek(info.byte_offset + info.size // 2)
        byte = fh.read(1)
        fh.seek(info.byte_offset + info.size // 2)
        fh.write(bytes([byte[0] ^ 0xFF]))


def same_store(a, b) -> bool:
    da, db = datasets(a), datasets(b)
    return da.keys() == db.keys() and all(da[k] == db[k] for k in da)


@pytest.mark.parametrize("mode", ["stage", "fold"])
def test_resume_after_a_kill_mid_write_gives_the_uninterrupted_store(reference, tmp_path, mode):
    config, ref = reference
    out = tmp_path / "killed.h5"
    proc = subprocess.run([sys.executable, "-c", KILL, mode, str(out), str(config)])
    assert proc.returncode == 3 and out.exists()
    rc, _, err = cli("run", "-o", out, "--resume", "--seed", 99)
    assert rc == 2 and "stored seed" in err  # a refused resume changes nothing ...
    before = out.read_bytes()
    assert cli("run", "-o", out, "--resume", "--seed", 99)[0] == 2 and out.read_bytes() == before
    rc, _, err = cli("run", "-o", out, "--resume", "--quiet", "--workers", 1)
    assert rc == 0, err
    assert same_store(ref, out)


@pytest.mark.parametrize("dataset", ["events/apogee_agl_m", "params/wind.speed",
                                     "trajectories/east_m", "history/altitude_agl_m/mean"])
def test_checksums_name_the_damage_and_resume_repairs_it(reference, tmp_path, dataset):
    _, ref = reference
    out = tmp_path / "d.h5"
    out.write_bytes(ref.read_bytes())
    flip(out, dataset, 0 if dataset.startswith("history") else 1)
    rc, _, err = cli("stats", out)
    assert_contract(rc, err)
    assert rc == 2 and err.startswith(f"error: damaged store: {out}") and "--resume` repairs it" in err
    if not dataset.startswith("history"):
        assert "(flights 5-9)" in err and dataset in err
    rc, _, err = cli("run", "-o", out, "--resume", "--quiet", "--workers", 1)
    assert rc == 0, err
    assert same_store(ref, out)
    assert cli("stats", out)[0] == 0


def test_truncated_and_gutted_stores(reference, tmp_path):
    _, ref = reference
    out = tmp_path / "t.h5"
    out.write_bytes(ref.read_bytes()[:30000])
    rc, _, err = cli("stats", out)
    assert_contract(rc, err)
    assert rc == 2 and "damaged store" in err
    out.write_bytes(ref.read_bytes())
    with h5py.File(out, "r+") as f:
        del f["events/apogee_agl_m"]
    rc, _, err = cli("cep", out)
    assert rc == 2 and "events/apogee_agl_m is missing" in err, err


def test_old_format_1_stores_are_still_read(reference, tmp_path):
    _, ref = reference
    out = tmp_path / "v1.h5"
    out.write_bytes(ref.read_bytes())
    with h5py.File(out, "r+") as f:
        f.attrs["format_version"] = 1
    res = srtfs.open_results(out)
    np.testing.assert_array_equal(res.events["apogee_agl_m"],
                                  srtfs.open_results(ref).events["apogee_agl_m"])


def test_runtime_warnings_are_one_line_without_source_paths(capsys):
    import warnings

    from srtfs.cli.app import _show_warning_once

    show = _show_warning_once()
    for _ in range(2):
        show(RuntimeWarning("overflow encountered in multiply"), RuntimeWarning,
             "/site-packages/numpy/x.py", 12)
    err = capsys.readouterr().err
    assert err == "warning: numerical problem: overflow encountered in multiply\n"
    assert warnings.showwarning is not show  # installed only while a command runs


def test_damage_a_resume_cannot_mend_points_at_overwrite(reference, tmp_path):
    # a flipped byte in /events/status: which flights were flown is lost, so the readers' hint is
    # to fly the store again (they promised a repair that the resume then refused)
    _, ref = reference
    out = tmp_path / "s.h5"
    out.write_bytes(ref.read_bytes())
    flip(out, "events/status", 0)
    rc, _, err = cli("stats", out)
    assert_contract(rc, err)
    assert rc == 2 and "--overwrite" in err and "repairs it" not in err, err


def test_a_complete_store_with_a_flight_not_flown_resumes_it(reference, tmp_path):
    # the readers say "--resume flies the rest"; the resume refused a store marked complete
    _, ref = reference
    out = tmp_path / "s.h5"
    out.write_bytes(ref.read_bytes())
    with h5py.File(out, "r+") as f:
        f["events/status"][3] = -1
    rc, _, err = cli("run", "-o", out, "--resume", "--quiet", "--workers", 1)
    assert rc == 0, err
    assert same_store(ref, out)


@pytest.mark.parametrize("removed", ["params", "params/wind.speed"])
def test_a_missing_params_group_or_input_is_named(reference, tmp_path, removed):
    # a deleted /params garbled h5py's words into the message; a deleted input went unseen and
    # sensitivity silently dropped it
    _, ref = reference
    out = tmp_path / "s.h5"
    out.write_bytes(ref.read_bytes())
    with h5py.File(out, "r+") as f:
        assert "params/wind.speed" in f
        del f[removed]
    rc, _, err = cli("stats", out)
    assert_contract(rc, err)
    assert rc == 2 and f"damaged store: {out}: {removed} is missing; fly it again" in err, err


@pytest.mark.parametrize(("damage", "command", "words"), [
    ("f.attrs['format_version'] = np.array([2, 2])", "resume", "its attribute format_version is [2, 2], not a number"),
    ("f.attrs['bodies'] = '[]'", "safety", "its attribute bodies is '[]', not a list of body names"),
    ("f.attrs['site_latitude_deg'] = 'north'", "safety", "its attribute site_latitude_deg is 'north', not a number"),
    ("del f['events/apogee_agl_m']; f['events/apogee_agl_m'] = np.array([b'x'] * len(f['events/status']))",
     "stats", "events/apogee_agl_m holds |S1, not numbers"),
    ("del f['history']; f['history'] = np.zeros(3)", "resume", "history is a dataset, not a group"),
    ("f.attrs['format_version'] = 2.5", "stats", "its attribute format_version is 2.5, not a whole number from 1"),
    ("f.attrs['format_version'] = 0", "resume", "its attribute format_version is 0, not a whole number from 1"),
    ("f.attrs['complete'] = 'yes'", "stats", "its attribute complete is 'yes', not true or false"),
    ("f.attrs['design'] = 'foo'", "sensitivity", "its attribute design is 'foo', not one of random, sobol"),
])
def test_hand_damaged_stores_are_named_not_internal_errors(reference, tmp_path, damage, command, words):
    _, ref = reference
    out = tmp_path / "s.h5"
    out.write_bytes(ref.read_bytes())
    with h5py.File(out, "r+") as f:
        exec(damage, {"f": f, "np": np})  # noqa: S102 - the damage, as written above
    args = ("run", "-o", out, "--resume", "--quiet") if command == "resume" else (command, out)
    rc, _, err = cli(*args)
    assert_contract(rc, err)
    assert rc == 2 and f"damaged store: {out}: {words}" in err and "--overwrite" in err, err


def test_a_whole_number_too_large_for_a_float_is_named(tmp_path):
    # 1 and 309 zeros, unquoted: float() overflows (an internal error before); the same as a
    # flight count is beyond the trillion flights a config may ask
    big = "1" + "0" * 309
    text = pathlib.Path(TINY).read_text(encoding="utf-8")
    (tmp_path / "mass.yaml").write_text(text.replace("dry_mass: 2.0 kg", f"dry_mass: {big}"), encoding="utf-8")
    rc, _, err = cli("check", tmp_path / "mass.yaml")
    assert rc == 2 and "rocket.dry_mass: expected a mass" in err, err
    (tmp_path / "many.yaml").write_text(text.replace("flights: 10,", f"flights: {big},"), encoding="utf-8")
    rc, _, err = cli("run", tmp_path / "many.yaml", "-o", tmp_path / "m.h5")
    assert rc == 2 and "simulation.flights: must be less than or equal to 1000000000000" in err, err
    rc, _, err = cli("run", TINY, "-o", tmp_path / "m.h5", "--flights", "1" + "0" * 40)
    assert rc == 2 and "--flights: expected a number <= 1000000000000" in err, err
