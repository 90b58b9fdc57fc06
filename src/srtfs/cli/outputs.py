"""Where a command may write: checked before any work, so nothing an input needs is lost.

Rules (docs/errors.md): an output never replaces an input of the same command (the results
store, the config); an existing file is replaced only with ``--overwrite``; a folder, a named
pipe or a device is refused by its kind; a missing parent folder is an error, not a crash.
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path
from typing import Any

from srtfs.errors import InputError
from srtfs.formats.files import kind

_ADDRESS = re.compile(r"^(?:(tcp|tls|ucx|ws|wss)://)?(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.\-]+):(\d{1,5})$")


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


def scheduler_address(address: str | None) -> None:
    """A Dask scheduler address: [tcp://]HOST:PORT."""
    if address is None:
        return
    m = _ADDRESS.match(address.strip())
    if not m or not 0 < int(m.group(3)) < 65536:
        raise InputError(f"--scheduler: expected an address tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786), "
                         f"got {address!r}")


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
