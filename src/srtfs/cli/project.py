"""`srtfs init`: write a ready example project that `srtfs run` flies as is."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import typer

from srtfs.cli.app import app, out_console
from srtfs.errors import InputError
from srtfs.formats.files import kind

EXAMPLE = "data/example"


def example_files() -> list[tuple[str, bytes]]:
    """(relative path, content) of every file of the bundled example project."""
    root = resources.files("srtfs").joinpath(EXAMPLE)
    out = []

    def walk(node, prefix: str) -> None:
        for child in sorted(node.iterdir(), key=lambda c: c.name):
            rel = f"{prefix}{child.name}"
            if child.is_dir():
                walk(child, rel + "/")
            else:
                out.append((rel, child.read_bytes()))

    walk(root, "")
    return out


@app.command()
def init(
    directory: Path = typer.Argument(Path("."), help="Folder to write the project into (created if missing)."),
    overwrite: bool = typer.Option(False, "--overwrite", "--force",
                                   help="Replace example files that already exist (--force: the same)."),
) -> None:
    """Write a ready example project: config, motor file and aero table.

    Example: srtfs init myrocket && srtfs run myrocket/example.yaml -o myrocket/example.h5
    """
    what = kind(directory)
    if what not in ("missing", "a folder"):
        raise InputError(f"{directory}: exists and is {what or 'a file'}, not a folder")
    files = example_files()
    for rel, _ in files:
        target = directory / rel
        if (what := kind(target)) not in ("missing", None):
            raise InputError(f"{target}: is {what}; the example writes a file there")
    clashes = [rel for rel, _ in files if (directory / rel).exists()]
    if clashes and not overwrite:
        raise InputError(f"{directory / clashes[0]} exists; use --overwrite to replace the example files")
    try:
        for rel, data in files:
            target = directory / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
    except OSError as exc:
        raise InputError(f"{directory}: cannot write the example there ({exc.strerror or exc})") from None
    out_console.print(f"wrote {len(files)} files to {directory}: " + ", ".join(r for r, _ in files), markup=False)
    out_console.print(f"next: srtfs check {directory / 'example.yaml'}", markup=False)


__all__ = ["init"]
