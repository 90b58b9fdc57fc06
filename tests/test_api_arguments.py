"""The Python API checks its arguments as the CLI checks its options: srtfs errors naming the
argument, nothing left behind by a run refused after its store was made."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import srtfs
from srtfs.config import with_values
from srtfs.errors import InputError

TINY = pathlib.Path(__file__).parent / "data" / "tiny.yaml"


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"flights": 0}, "flights: must be at least 1"),
    ({"flights": -5}, "flights: must be at least 1"),
    ({"flights": "abc"}, "flights: expected a whole number"),
    ({"flights": 2.5}, "flights: expected a whole number"),
    ({"flights": True}, "flights: expected a whole number"),
    ({"seed": 1.5}, "seed: expected a whole number"),
    ({"workers": "x"}, "workers: expected a whole number"),
])
def test_simulate_refuses_what_the_cli_refuses(kwargs, words):
    with pytest.raises(InputError, match=words):
        srtfs.simulate(srtfs.load_config(TINY), **kwargs)


def test_the_api_takes_a_config_path_and_numpy_numbers(tmp_path):
    res = srtfs.simulate(TINY, flights=np.int64(3))
    assert np.asarray(res.status).shape == (3,)
    assert with_values(srtfs.load_config(TINY), {"wind.speed": np.int64(5)}).wind.speed == 5.0
    with pytest.raises(InputError, match="until: expected srtfs.analysis.convergence.Until"):
        srtfs.run(srtfs.load_config(TINY), tmp_path / "u.h5", flights=20, workers=1,
                  until=["apogee_agl_m.mean:50%"])
    assert not (tmp_path / "u.h5").exists()  # refused before any store is made
    with pytest.raises(InputError, match="config: expected a Config"):
        srtfs.simulate(42)


def test_a_run_refused_after_its_store_was_made_leaves_no_store_and_no_lock(tmp_path, monkeypatch):
    from srtfs.montecarlo import noise

    def broken(cfg):
        raise InputError("refused")
    monkeypatch.setattr(noise, "random_sources", broken)  # fails after the store's creation
    out = tmp_path / "x.h5"
    with pytest.raises(InputError, match="refused"):
        srtfs.run(srtfs.load_config(TINY), out, flights=5, workers=1)
    assert not out.exists() and not (tmp_path / ".x.h5.lock").exists()
    monkeypatch.undo()
    srtfs.run(srtfs.load_config(TINY), out, flights=5, workers=1)  # not "another run is writing"


def test_a_progress_callback_that_is_not_callable_is_refused_before_flying(tmp_path):
    out = tmp_path / "p.h5"
    with pytest.raises(InputError, match="on_progress: expected a function taking a srtfs.Progress, got 5"):
        srtfs.run(srtfs.load_config(TINY), out, flights=5, on_progress=5)
    assert not out.exists()


def test_with_values_takes_a_mapping():
    with pytest.raises(InputError, match="with_values: expected a mapping"):
        with_values(srtfs.load_config(TINY), [("wind.speed", 3)])


def test_a_run_from_python_never_replaces_its_own_inputs(tmp_path):
    # the command line refused it; srtfs.run with overwrite=True turned the motor file into a store
    import shutil

    from srtfs.config.paths import input_files
    project = tmp_path / "p"
    shutil.copytree(TINY.parents[2] / "configs", project, ignore=shutil.ignore_patterns("*.h5", "validation"))
    cfg = srtfs.load_config(project / "example.yaml")
    inputs = [project / "example.yaml", *input_files(cfg)]
    assert len(inputs) >= 3, inputs  # the config, its motor and its drag table
    for path in inputs:
        before = path.read_bytes()
        with pytest.raises(InputError, match=f"{path}: is (the config itself|a file the config reads)"):
            srtfs.run(cfg, path, flights=2, workers=1, overwrite=True)
        assert path.read_bytes() == before


def test_results_opened_before_an_overwrite_say_so_instead_of_mixing_two_runs(tmp_path):
    from srtfs.errors import StoreError
    out = tmp_path / "ow.h5"
    cfg = srtfs.load_config(TINY)
    srtfs.run(cfg, out, flights=4, seed=1, workers=1)
    old = srtfs.open_results(out)
    first = np.asarray(old.trajectories["altitude_agl_m"][0])
    srtfs.run(cfg, out, flights=2, seed=99, workers=1, overwrite=True)
    with pytest.raises(StoreError, match="replaced by another run since these results were opened"):
        old.trajectories["altitude_agl_m"][0]
    with pytest.raises(StoreError, match="replaced by another run"):
        old.trajectories["altitude_agl_m"][3]  # (a row the new store has not: was h5py's IndexError)
    again = srtfs.open_results(out)
    assert again.trajectories["altitude_agl_m"].shape[0] == 2
    assert not np.array_equal(np.asarray(again.trajectories["altitude_agl_m"][0]), first)


def test_levels_and_targets_as_a_user_types_them(tmp_path):
    from srtfs.analysis import cep, intervals, sensitivity
    from srtfs.analysis.convergence import Until
    assert Until(["apogee_agl_m.mean:1%"], level=95).level == 0.95  # 95 is 95 %, as --ci takes it
    with pytest.raises(InputError, match="level: expected a confidence level between 50 and 100 %"):
        Until(["apogee_agl_m.mean:1%"], level=150)
    x = np.random.default_rng(1).normal(size=200)
    assert intervals.event_intervals(x, level=95) == intervals.event_intervals(x, level=0.95)
    assert cep.check_levels("50") == (50.0,) and cep.check_levels(50) == (50.0,)
    assert cep.check_levels("50,90") == (50.0, 90.0)
    with pytest.raises(InputError, match="CEP levels: expected percentages"):
        cep.check_levels(["fifty"])
    assert sensitivity.check_targets("apogee_agl_m") == ("apogee_agl_m",)  # not its letters


def test_wrong_kinds_of_argument_are_named():
    from srtfs.config import with_values
    from srtfs.errors import ConfigError, StoreError
    with pytest.raises(ConfigError, match="load_config takes a config file's path .* not dict"):
        srtfs.load_config({"name": "x"})
    with pytest.raises(ConfigError, match="for YAML text use srtfs.config.load_config_text") as err:
        srtfs.simulate(TINY.read_text())
    assert len(str(err.value)) < 200  # (it was the whole YAML, then "config file not found")
    with pytest.raises(StoreError, match="open_results takes a results file's path .* not int"):
        srtfs.open_results(5)
    with pytest.raises(InputError, match="out: expected the store's path .* got int"):
        srtfs.run(srtfs.load_config(TINY), 5, flights=2)
    with pytest.raises(InputError, match="with_values: expected a Config"):
        with_values({"name": "x"}, {"wind.speed": 3})
    assert srtfs.Progress.__name__ == "Progress"  # (the on_progress error names it)


def test_a_resume_given_another_config_says_the_stored_one_flies(tmp_path):
    import warnings

    from srtfs.errors import RunError
    out = tmp_path / "r.h5"
    cfg = with_values(srtfs.load_config(TINY), {"simulation.chunk_size": 5})

    def stop(progress):
        raise KeyboardInterrupt
    for given, words in ((cfg, None), (with_values(cfg, {"wind.speed": 9.0}), "config given differs")):
        out.unlink(missing_ok=True)
        with pytest.raises(RunError, match="interrupted"):
            srtfs.run(cfg, out, flights=20, workers=1, on_progress=stop)
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            srtfs.run(given, out, resume=True, workers=1)
        said = [str(w.message) for w in seen if "config given differs" in str(w.message)]
        if words is None:
            assert not said, said  # the same config: no word
        else:
            assert said == [f"{out}: a resume flies the config stored in the store; the config given "
                            "differs from it and is not used"], said


def test_values_set_on_a_loaded_config_are_validated_when_it_flies():
    # pydantic does not check an assignment: 120° flew as status 0, a negative diameter too
    from srtfs.errors import ConfigError
    cfg = srtfs.load_config(TINY)
    cfg.launch.elevation = 120.0
    with pytest.raises(ConfigError, match="launch.elevation"):
        srtfs.simulate(cfg, flights=2)
    cfg = srtfs.load_config(TINY)
    cfg.launch.elevation = 80.0  # a valid value flies, as with_values would fly it
    res = srtfs.simulate(cfg, flights=2)
    assert "elevation: 80" in res.config_yaml


def test_errors_from_python_name_its_arguments_not_the_command_line_s_options(tmp_path):
    from srtfs.errors import StoreError
    cfg = srtfs.load_config(TINY)
    out = tmp_path / "a.h5"
    srtfs.run(cfg, out, flights=2, workers=1)
    with pytest.raises(StoreError, match=r"a.h5 exists; use overwrite=True or resume=True$"):
        srtfs.run(cfg, out, flights=2, workers=1)
    with pytest.raises(InputError, match=r"^srtfs.simulate: the store needs about .* the temporary folder \(.*\) "
                       r"has .* free; lower flights or .* \(srtfs.run takes force=True\)$"):
        srtfs.simulate(cfg, flights=10**10)
    from srtfs.cli import main
    assert main(["run", str(TINY), "-o", str(out), "--flights", "2", "-q"]) == 2  # the command's words


def test_overwrite_and_resume_together_are_refused(tmp_path, capsys):
    from srtfs.cli import main

    out = tmp_path / "o.h5"
    with pytest.raises(InputError, match=r"^overwrite=True and resume=True exclude each other"):
        srtfs.run(TINY, out, flights=2, overwrite=True, resume=True)
    assert not out.exists()
    assert main(["run", str(TINY), "-o", str(out), "--overwrite", "--resume"]) == 2
    assert "error: --overwrite and --resume exclude each other" in capsys.readouterr().err
    assert not out.exists()


def test_python_gets_the_step_warnings_the_command_prints(tmp_path):
    # dt 1e-5 s: `srtfs run` warns on stderr; simulate had said nothing
    import warnings

    from srtfs.errors import FlightWarning

    text = TINY.read_text(encoding="utf-8").replace("dt: 0.05 s, descent_dt: 0.1 s", "dt: 0.00005 s, descent_dt: 0.1 s")
    assert "0.00005" in text
    (tmp_path / "fine.yaml").write_text(text, encoding="utf-8")
    cfg = with_values(srtfs.load_config(tmp_path / "fine.yaml"), {"simulation.max_time": 1.0})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        srtfs.simulate(cfg, flights=1)
    said = [str(w.message) for w in caught if issubclass(w.category, FlightWarning)]
    assert any("simulation.dt 5e-05 s is far below" in w for w in said), said


def test_an_empty_scheduler_address_is_refused_as_on_the_command_line(tmp_path):
    with pytest.raises(InputError, match=r"^scheduler: expected an address tcp://HOST:PORT"):
        srtfs.run(TINY, tmp_path / "s.h5", flights=2, scheduler="")


def test_python_words_and_single_levels_in_the_analysis():
    from srtfs.analysis.intervals import cep_intervals
    from srtfs.analysis.sensitivity import check_targets

    east, north = np.random.default_rng(3).normal(size=(2, 400))
    assert list(cep_intervals(east, north, 50)) == ["50"]  # one level alone, as srtfs.cep takes it
    with pytest.raises(InputError, match=r"^targets: nope: not an event"):
        check_targets("nope")


def test_no_config_is_a_bad_argument():
    # (a RunError that offered simulate a resume it does not have)
    with pytest.raises(InputError, match=r"^config: expected a Config .*got None$"):
        srtfs.simulate(None)


@pytest.mark.parametrize(("east", "north", "words"), [
    (None, None, r"^east_m: expected an array of landing positions in metres, got NoneType"),
    (["a"], ["b"], r"^east_m: expected an array"),
    ([1.0, 2.0], [1.0], r"^east_m \(2 values\) and north_m \(1\) differ in length"),
])
def test_cep_names_a_bad_argument(east, north, words):
    with pytest.raises(InputError, match=words):
        srtfs.cep(east, north)
