"""The one place the flight engine meets numba: the compile decorator and its on-disk cache.

Every model is an ``@jit`` scalar function (nopython, cached). Numba keys a cached function on
its own source file only, so a change in a function it calls (another module) could leave a
stale machine-code cache behind. The cache therefore lives in a folder named after a digest of
every ``srtfs.core`` source file, numba's and numpy's versions: change any model and the engine
compiles afresh; nothing stale is ever loaded.

Where: ``$NUMBA_CACHE_DIR/srtfs-engine-<digest>`` when the user sets ``NUMBA_CACHE_DIR`` (read-only
installs, clusters: point it at a writable shared folder), else
``$XDG_CACHE_HOME/srtfs/srtfs-engine-<digest>`` (default ``~/.cache/srtfs/…``), else a temporary
folder. The variable is then set to that folder, so processes this one starts use it too.
``NUMBA_DISABLE_JIT=1`` runs every function as plain Python (debugging; thousands of times
slower).

Each process marks its folder as used (its modification time); a process that creates a new
folder (the first run after an upgrade or a change to the core) deletes the engine folders
beside it that no process has used for ``STALE_DAYS`` days, so upgrades do not pile up caches.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

ENGINE_VERSION = "2"  # the kernel's generation; the store records it with the source digest


class EngineUnavailable(ImportError):
    """numba is missing or broken: the flight engine cannot be compiled."""


def _digest() -> str:
    h = hashlib.sha1()
    here = Path(__file__).parent
    for path in sorted(here.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    try:
        from importlib.metadata import version

        h.update(version("numba").encode())
        h.update(version("numpy").encode())
    except Exception:  # pragma: no cover - metadata missing in an unusual install
        pass
    return h.hexdigest()[:12]


SOURCE_DIGEST = _digest()


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".write-test"
        probe.write_text("")
        probe.unlink()
        return True
    except OSError:
        return False


STALE_DAYS = 30  # an engine folder no process used for this long is deleted by a new one


def prune(folder: Path, days: float = STALE_DAYS) -> list[Path]:
    """Delete the other ``srtfs-engine-*`` folders beside ``folder`` that no process has used
    for ``days`` days (best effort: a folder that cannot be read or deleted stays); returns
    those deleted."""
    cutoff = time.time() - days * 86400.0
    gone = []
    for other in folder.parent.glob("srtfs-engine-*"):
        try:
            if other != folder and other.is_dir() and not other.is_symlink() and other.stat().st_mtime < cutoff:
                shutil.rmtree(other)
                gone.append(other)
        except OSError:
            pass
    return gone


def _mark_used(folder: Path, created: bool) -> None:
    try:
        os.utime(folder)
        if created:
            prune(folder)
    except OSError:  # a read-only shared cache: nothing to mark
        pass


def _cache_dir() -> Path:
    name = f"srtfs-engine-{SOURCE_DIGEST}"
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user and Path(user).name.startswith("srtfs-engine-"):  # set by a parent srtfs process
        candidates = [Path(user).with_name(name)]
    elif user:
        candidates = [Path(user) / name]
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        candidates = [base / "srtfs" / name]
    candidates.append(Path(tempfile.gettempdir()) / f"srtfs-engine-{SOURCE_DIGEST}")
    for folder in candidates:
        created = not folder.exists()
        if _writable(folder):
            _mark_used(folder, created)
            return folder
    return candidates[-1]


CACHE_DIR = _cache_dir()
os.environ["NUMBA_CACHE_DIR"] = str(CACHE_DIR)

try:
    import numba
    from numba import config as _numba_config
except Exception as exc:  # ImportError, or a broken llvmlite
    raise EngineUnavailable(
        f"the flight engine needs numba ({type(exc).__name__}: {exc}); "
        "install it with `pip install numba`"
    ) from None

_numba_config.CACHE_DIR = str(CACHE_DIR)  # numba may have been imported before us
DISABLED = bool(_numba_config.DISABLE_JIT)
prange = numba.prange


# No floating-point freedoms (fastmath), not even fused multiply-adds ("contract"), reciprocals
# ("arcp") or signless zeros ("nsz"): with them LLVM decides where to fuse or reciprocate by the
# code around each operation, so the same source compiled into another caller or another
# specialization (a Dask worker's read-only arrays, a serial block) gave other last bits, and a
# store was no longer the same whatever the workers. Strict IEEE arithmetic is a function of the
# source alone (docs/performance.md: ≈ 0–10 % of a step).


def jit(fn=None, *, step=False, **options):
    """``numba.njit(cache=True, error_model="numpy")``: nopython only; a division by zero gives
    inf/NaN (flagged as a blow-up by the kernel) instead of raising inside a parallel loop.

    ``step=True`` marks a function of the kernel's step loop that reads and writes the arrays
    it is given but never creates one: it is compiled without numba's reference counting (each
    array view would otherwise cost an atomic increment and decrement of a count shared by all
    the flights and threads reading the same table). Functions inlined into it
    (``inline="always"``) are compiled with its flags. A ``step`` function
    returns scalars only: an array view it returned would not be counted, and a counting
    caller would release it once too often."""
    opts = {"cache": True, "error_model": "numpy", "nogil": True}
    if step:
        opts["_nrt"] = False
    opts.update(options)
    if fn is None:
        return lambda f: numba.njit(**opts)(f)
    return numba.njit(**opts)(fn)


def engine_label() -> str:
    """What the store records as its ``engine`` attribute."""
    return f"srtfs-kernel {ENGINE_VERSION} (source {SOURCE_DIGEST}, numba {numba.__version__})"


PARALLEL_CHUNK = 4  # flights a thread takes at a time from a block (flights differ in length)


def set_threads(threads: int) -> int:
    """Threads the parallel kernel may use (clamped to numba's pool); returns the number set.
    The block's flights are handed out ``PARALLEL_CHUNK`` at a time rather than split in equal
    halves up front, so a thread that drew short flights takes more of them."""
    n = max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS))
    if not DISABLED:
        numba.set_num_threads(n)
        numba.set_parallel_chunksize(PARALLEL_CHUNK)
    return n


def arg(x):
    """An API argument for a jitted function: a float for a scalar, else a float64 array."""
    a = np.asarray(x, dtype=float)
    return float(a) if a.ndim == 0 else a
