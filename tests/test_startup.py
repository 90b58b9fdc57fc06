"""What a process imports and remembers to start quickly (docs/performance.md)."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import pytest

import srtfs.formats
from srtfs.config.units import Unit, UnitMismatch, convert
from srtfs.formats import units

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "configs" / "example.yaml"


def _python(code: str, cache: pathlib.Path) -> str:
    env = {**os.environ, "XDG_CACHE_HOME": str(cache)}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          timeout=300, check=True)
    return done.stdout


LOAD = f"""
import json, sys
import srtfs
cfg = srtfs.load_config({str(EXAMPLE)!r})
print(json.dumps({{"pint": "pint" in sys.modules, "yaml": cfg.resolved_yaml()}}))
"""


def test_config_quantities_are_remembered_without_pint(tmp_path):
    first = json.loads(_python(LOAD, tmp_path))
    memo = list((tmp_path / "srtfs").glob("units-*.json"))
    assert first["pint"] and len(memo) == 1
    assert json.loads(memo[0].read_text())["m|0|6 in"] == pytest.approx(0.1524)
    second = json.loads(_python(LOAD, tmp_path))
    assert not second["pint"] and second["yaml"] == first["yaml"]
    memo[0].write_text("{not json")  # a damaged memo is only a slower start
    third = json.loads(_python(LOAD, tmp_path))
    assert third["pint"] and third["yaml"] == first["yaml"]


def test_a_remembered_conversion_is_pint_s(monkeypatch):
    length = Unit("m", "a length", "5.2 m")
    key = units.memo_key("3 ft", "m", False)
    monkeypatch.setattr(units._memo(), "values", {})
    assert convert("3 ft", length) == pytest.approx(0.9144)
    assert units.remembered(key) == convert("3 ft", length)
    with pytest.raises(UnitMismatch, match="a length"):  # errors are never remembered
        convert("3 kg", length)
    assert units.remembered(units.memo_key("3 kg", "m", False)) is None
    delta = Unit("K", "a temperature", "30 degC", delta=True)
    assert convert("2 degC", delta) == pytest.approx(2.0)  # a difference: its own key
    assert convert("2 degC", Unit("K", "a temperature", "30 degC")) == pytest.approx(275.15)


def test_the_memo_is_written_whole(tmp_path, monkeypatch):
    memo = units._Memo()
    memo.path = tmp_path / "srtfs" / "units-x.json"
    memo.new = {"m|0|1 ft": 0.3048}
    memo.save()
    memo.new = {"m|0|2 ft": 0.6096}
    memo.save()
    assert json.loads(memo.path.read_text()) == {"m|0|1 ft": 0.3048, "m|0|2 ft": 0.6096}
    assert sorted(p.name for p in memo.path.parent.iterdir()) == ["units-x.json"]


def test_formats_names_are_imported_on_first_use():
    for name in srtfs.formats.__all__:
        assert callable(getattr(srtfs.formats, name)), name
    with pytest.raises(AttributeError):
        srtfs.formats.read_nothing  # noqa: B018


def _loaded_by(modules: str, watched: tuple[str, ...]) -> list[str]:
    """Which of ``watched`` a fresh interpreter has imported after ``import <modules>``."""
    code = f"import sys, json, {modules}; print(json.dumps(sorted(m for m in {watched!r} if m in sys.modules)))"
    return json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                                     check=True).stdout)


def test_the_command_line_imports_no_engine_until_a_command_needs_it():
    assert _loaded_by("srtfs.cli", ("numba", "pint", "h5py", "scipy", "pyproj", "matplotlib", "dask")) == []


def test_the_results_commands_analysis_imports_no_engine():
    """`srtfs stats`, `cep` and `sensitivity` read a store: their analysis needs no numba (its
    import alone is ≈ 1.4 s of a process)."""
    modules = "srtfs.analysis.sensitivity, srtfs.analysis.stats, srtfs.analysis.cep"
    assert _loaded_by(modules, ("numba", "srtfs.core.engine")) == []


def test_the_console_script_runs_and_exits_as_before(tmp_path):
    """The process mode of ``main()`` (GC thresholds, frozen at exit) changes no outcome."""
    srtfs_bin = pathlib.Path(sys.executable).with_name("srtfs")
    ok = subprocess.run([str(srtfs_bin), "run", str(EXAMPLE), "--flights", "2", "--workers", "1",
                         "-o", str(tmp_path / "a.h5")], capture_output=True, text=True, timeout=600)
    assert ok.returncode == 0 and "a.h5" in ok.stdout, ok.stderr
    bad = subprocess.run([str(srtfs_bin), "run", str(EXAMPLE), "--flights", "0"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and bad.stderr.startswith("error:")
