"""Every registered command has help with an example and a section in docs/cli.md."""

from __future__ import annotations

import pathlib

import pytest

import srtfs.cli
from srtfs.cli import main
from srtfs.cli.app import app

ROOT = pathlib.Path(__file__).resolve().parents[1]
SPEC_COMMANDS = ("run", "check", "stats", "cep", "kml", "plot", "sweep", "optimize", "compare",
                 "init")


def _command_names() -> list[str]:
    srtfs.cli._register()
    names = []
    for info in app.registered_commands:
        name = info.name or info.callback.__name__.replace("_", "-")
        names.append(name)
    return names


def test_commands_are_registered():
    names = _command_names()
    assert {"stats", "cep", "kml", "plot", "compare"} <= set(names)
    assert len(names) == len(set(names))


@pytest.mark.parametrize("name", _command_names())
def test_help_has_an_example(name, capsys):
    assert main([name, "--help"]) == 0
    out = capsys.readouterr().out
    assert "Example" in out, f"`srtfs {name} --help` shows no example"
    assert "<bool>" not in out, f"`srtfs {name} --help` shows a flag as taking a value"


def test_each_command_s_summary_is_its_first_paragraph_in_one_line(capsys, monkeypatch):
    # `srtfs --help` lists each command with its help's first paragraph; a docstring's line
    # breaks there had broken `sensitivity`'s and `import`'s summaries mid-sentence
    monkeypatch.setenv("COLUMNS", "400")
    assert main(["--help"]) == 0
    lines = capsys.readouterr().out.splitlines()
    summary = next(line for line in lines if " sensitivity " in line)
    assert "standardised regression coefficients with R², and Sobol" in summary, summary
    assert "design (uncertainty.design: sobol)." in summary, summary
    summary = next(line for line in lines if " import " in line)
    assert "IMPORT_NOTES.md listing every approximation; `srtfs check` and `srtfs run`" in summary, summary


@pytest.mark.parametrize("name", sorted(set(_command_names()) | set(SPEC_COMMANDS)))
def test_command_documented(name):
    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    assert f"### srtfs {name}\n" in text, f"docs/cli.md has no '### srtfs {name}' section"
