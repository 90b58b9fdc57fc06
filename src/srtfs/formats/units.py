"""The one pint unit registry of srtfs (configs, file headers, command-line values), and a
memo of the quantities it converted.

The registry is built on first use (importing srtfs stays cheap) and cached on disk by pint
itself (``cache_folder=":auto:"``, the user's cache folder): parsing pint's definitions costs
about half a second, loading them from the cache a fifth of that. Without a writable cache
folder the registry is built without one.

Importing pint itself (≈ 0.2 s, with the dask it imports when installed) is most of what is left,
so the conversions of config strings are remembered too: ``remembered(key)`` answers a string
converted before (on this machine, by the same pint and the same srtfs conversion code) without
importing pint; ``remember(key, value)`` records a new one, written to
``$XDG_CACHE_HOME/srtfs/units-<digest>.json`` (default ``~/.cache/srtfs``) when the process
exits. Only successful conversions are kept, so every error still comes from pint; a missing,
unreadable or unwritable memo only means pint is asked again.
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import json
import os
import tempfile
from functools import lru_cache
from pathlib import Path

MEMO_MAX_ENTRIES = 20_000  # a memo grown past this starts afresh


@lru_cache(maxsize=1)
def registry():
    import pint

    try:
        return pint.UnitRegistry(cache_folder=":auto:")
    except Exception:  # noqa: BLE001 - no usable cache folder: parse the definitions
        return pint.UnitRegistry()


def _digest() -> str | None:
    """What a remembered conversion depends on: pint's version and srtfs's conversion code."""
    try:
        from importlib.metadata import version

        h = hashlib.sha1(version("pint").encode())
        here = Path(__file__).resolve().parent
        for source in (here / "units.py", here.parent / "config" / "units.py"):
            h.update(source.read_bytes())
    except Exception:  # noqa: BLE001 - no metadata or no source: no memo
        return None
    return h.hexdigest()[:12]


def _memo_path() -> Path | None:
    digest = _digest()
    if digest is None:
        return None
    try:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    except RuntimeError:  # no home folder: no memo
        return None
    return base / "srtfs" / f"units-{digest}.json"


def _read(path: Path | None) -> dict[str, float]:
    try:
        data = json.loads(path.read_text(encoding="utf-8")) if path is not None else {}
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    return {k: v for k, v in data.items() if isinstance(k, str) and isinstance(v, float)}


class _Memo:
    def __init__(self) -> None:
        self.path = _memo_path()
        self.values = _read(self.path)
        self.new: dict[str, float] = {}

    def save(self) -> None:
        """Merge the new conversions into the file (another process may have written it)."""
        if not self.new or self.path is None:
            return
        merged = _read(self.path)
        if len(merged) + len(self.new) > MEMO_MAX_ENTRIES:
            merged = {}
        merged.update(self.new)
        tmp = None
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=".units-", suffix=".tmp", dir=self.path.parent)
            with os.fdopen(fd, "w", encoding="utf-8") as out:
                json.dump(merged, out)
            os.replace(tmp, self.path)  # whole or not at all, for any reader
        except OSError:
            if tmp is not None:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
            return
        self.new.clear()


@lru_cache(maxsize=1)
def _memo() -> _Memo:
    memo = _Memo()
    atexit.register(memo.save)
    return memo


def memo_key(text: str, unit: str, delta: bool) -> str:
    """The memo's key of a config string converted to ``unit`` (a difference if ``delta``)."""
    return f"{unit}|{int(delta)}|{text}"


def remembered(key: str) -> float | None:
    """A conversion done before (``memo_key``), or None."""
    return _memo().values.get(key)


def remember(key: str, value: float) -> None:
    """Record a successful conversion (written to the memo file at exit)."""
    memo = _memo()
    if memo.values.get(key) != value:
        memo.values[key] = value
        memo.new[key] = value
