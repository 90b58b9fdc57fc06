"""Every figure is written as a non-empty PNG."""

from __future__ import annotations

import pathlib
import types

import numpy as np
import pytest
from matplotlib.image import imread

from srtfs.analysis.cep import cep as cep_radii
from srtfs.analysis.cep import dispersion_ellipses
from srtfs.render import plots

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _check_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 5_000
    image = imread(path)
    assert image.shape[0] > 200 and image.shape[1] > 200
    assert np.ptp(image[..., :3]) > 0  # not a blank canvas


def _envelope(t):
    mean = 500.0 * t * (20 - t) / 100
    return {"mean": mean, "std": 0.05 * mean + 1, "min": 0.9 * mean, "max": 1.1 * mean,
            "count": np.full(t.size, 100)}


def test_envelope_and_overlay(tmp_path):
    t = np.linspace(0.0, 20.0, 201)
    env = _envelope(t)
    _check_png(plots.envelope_figure(t, env, "altitude_agl_m", "m", tmp_path / "alt.png"))
    log = types.SimpleNamespace(time_s=t[::3], altitude_m=env["mean"][::3] * 1.02)
    _check_png(plots.log_overlay(t, env, log, tmp_path / "overlay.png"))


def test_landing_scatter_and_histogram(tmp_path):
    rng = np.random.default_rng(0)
    east, north = rng.normal([[300.0], [-100.0]], [[90.0], [40.0]], (2, 3000))
    zone = {**cep_radii(east, north), "flights": 3000,
            "ellipses": dispersion_ellipses(east, north)}
    _check_png(plots.landing_scatter(east, north, zone, tmp_path / "landing.png"))
    apogee_m = rng.normal(2675.0, 48.0, 3000)
    _check_png(plots.apogee_histogram(apogee_m, tmp_path / "apogee.png"))
    _check_png(plots.apogee_histogram(apogee_m, tmp_path / "measured.png", measured_m=2700.0))


def test_importing_the_figures_leaves_the_users_matplotlib_backend():
    # a notebook's backend (inline, svg, ...) stays: the figures are made without pyplot
    import subprocess
    import sys

    code = ("import matplotlib; matplotlib.use('svg'); import matplotlib.pyplot; "
            "import srtfs.render.plots, srtfs.render.weather, srtfs.render.sensitivity; "
            "print(matplotlib.get_backend())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "svg"


def test_an_interrupted_figure_leaves_no_half_written_png(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from srtfs.render import plots

    def half(self, path, **kwargs):  # a Ctrl-C halfway through the PNG
        pathlib.Path(path).write_bytes(b"\x89PNG half")
        raise KeyboardInterrupt

    monkeypatch.setattr(Figure, "savefig", half)
    fig, _ = plots.subplots(figsize=(2, 2))
    with pytest.raises(KeyboardInterrupt):
        plots._save(fig, tmp_path / "a.png")
    assert list(tmp_path.iterdir()) == []


def _titles(monkeypatch, argv) -> dict[str, str]:
    """The title of each figure `srtfs ...` writes, by file name."""
    from srtfs.cli import main

    titles = {}
    save = plots._save

    def keep(fig, path):
        titles[pathlib.Path(path).name] = fig.axes[0].get_title()
        return save(fig, path)

    monkeypatch.setattr(plots, "_save", keep)
    assert main([str(a) for a in argv]) == 0
    return titles


def test_every_figure_of_a_multi_stage_store_names_its_body(tmp_path, monkeypatch):
    # a booster's apogee histogram and envelopes read like the rocket's before: only the
    # landing scatter said whose it was, and only with --body
    from stagekit import StackBatch, write_store

    store = tmp_path / "stack.h5"
    write_store(store, StackBatch(seed=5, flights=40, keep=8))
    top = _titles(monkeypatch, ["plot", store, "-o", tmp_path / "top"])
    assert set(top) == {"altitude_agl_m.png", "speed_mps.png", "acceleration_mps2.png",
                        "landing_scatter.png", "apogee_histogram.png"}
    assert all("of the sustainer" in t for t in top.values()), top
    low = _titles(monkeypatch, ["plot", store, "-o", tmp_path / "low", "--body", "booster"])
    assert all("of the booster" in t for t in low.values()), low
    one = _titles(monkeypatch, ["compare", store, "--body", "booster", "--apogee", "600",
                                "--plot", tmp_path / "c.png"])
    assert "of the booster" in one["c.png"], one
    env = _titles(monkeypatch, ["stats", store, "--body", "booster", "--history",
                                "altitude_agl_m", "--plot", tmp_path / "e.png"])
    assert "of the booster" in env["e.png"], env


def test_overlay_draws_a_log_with_pad_time_at_its_aligned_times(tmp_path, monkeypatch):
    # compare shifts a log that began 60 s before lift-off by its time_shift_s; the figure
    # draws it there (its apogee at 10 s, over the predicted one), the pad time left out
    t = np.linspace(0.0, 20.0, 201)
    env = _envelope(t)
    log = types.SimpleNamespace(time_s=np.concatenate([np.arange(0.0, 60.0, 0.5), t + 60.0]),
                                altitude_m=np.concatenate([np.zeros(120), env["mean"]]))
    figures = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: figures.append(fig) or pathlib.Path(path))
    plots.log_overlay(t, env, log, tmp_path / "overlay.png", time_shift_s=-60.0)
    (line,) = [ln for ln in figures[0].axes[0].get_lines() if ln.get_label() == "measured"]
    x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
    np.testing.assert_allclose(x[np.argmax(y)], 10.0, atol=0.1)
    assert x.min() >= -1.0 - 1e-9, x.min()
