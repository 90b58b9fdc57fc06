"""Where a command may write: checked before any work, so nothing an input needs is lost.

Rules (docs/errors.md): an output never replaces an input of the same command (the results
store, the config); an existing file is replaced only with ``--overwrite``; a folder, a named
pipe or a device is refused by its kind; a missing parent folder is an error, not a crash.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from srtfs.errors import InputError
from srtfs.formats.files import kind


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def output_file(path: Path | None, option: str, *, inputs=(), overwrite: bool = False) -> None:
    """Refuse an output file that would replace an input, an existing file, or is no file."""
    if path is None:
        return
    path = Path(path)
    for source in inputs:
        if source is not None and _same(path, Path(source)):
            raise InputError(f"{option} {path}: is an input of this command; choose another name")
    what = kind(path)
    if what == "a folder":
        raise InputError(f"{option} {path}: is a folder; give a file name")
    if what not in (None, "missing"):
        raise InputError(f"{option} {path}: is {what}; give a regular file name")
    if what is None and not overwrite:
        raise InputError(f"{option} {path}: exists; use --overwrite to replace it")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"{option} {path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise InputError(f"{option} {path}: folder {parent} is not writable")


def output_folder(path: Path, option: str, names, *, inputs=(), overwrite: bool = False) -> None:
    """Refuse an output folder that is a file, or whose files ``names`` exist (unless --overwrite)."""
    path = Path(path)
    what = kind(path)
    if what not in ("missing", "a folder"):
        raise InputError(f"{option} {path}: exists and is {what or 'a file'}, not a folder")
    if what == "missing":
        return
    for name in names:
        output_file(path / name, option, inputs=inputs, overwrite=overwrite)


def jsonable(obj: Any) -> Any:
    """Plain JSON types (numpy's scalars and arrays too); NaN and infinities become null."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def print_json(obj: Any) -> None:
    """A command's one JSON object on stdout (``--json``)."""
    import typer

    typer.echo(json.dumps(jsonable(obj), indent=2, allow_nan=False))
