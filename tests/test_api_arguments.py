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
