"""An exclusive lock on a store's output, held by its one writer for the whole run.

The lock is ``fcntl.flock`` on a sidecar file ``.OUT.h5.lock`` beside the store (HDF5 keeps
its own locks on the store itself). It is taken before the store is created, replaced or
resumed, so a second writer of the same path exits 2 and changes nothing; the sidecar is
removed when the writer closes (a crashed writer's lock goes with its process).
"""

from __future__ import annotations

import os
from pathlib import Path

from srtfs.errors import InputError, said

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock
    fcntl = None


_HELD: set[Path] = set()  # the sidecars this process holds: its own lock is no other writer


def lock_path(path: Path) -> Path:
    path = Path(path)
    return path.with_name(f".{path.name}.lock")


def being_written(path) -> bool:
    """Whether a writer holds the lock of the store at ``path`` now (a reader cannot open it);
    through a link too (the writer's lock is beside the name it was given)."""
    if fcntl is None:
        return False
    real = Path(path).resolve()
    return _locked(lock_path(Path(path))) or (real != Path(path).absolute() and _locked(lock_path(real)))


def _locked(lock: Path) -> bool:
    if lock.resolve() in _HELD:  # (a resume opening the store it has locked)
        return False
    try:
        fd = os.open(lock, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False
    finally:
        os.close(fd)  # (closing drops a shared lock this took)
    return False


class OutputLock:
    """``OutputLock(path).acquire()`` or InputError; ``release()`` removes the sidecar."""

    def __init__(self, path):
        self.path = Path(path)
        self.file = lock_path(self.path)
        self.fd: int | None = None

    def acquire(self) -> OutputLock:
        if fcntl is None:
            return self
        for _ in range(100):  # the sidecar may be removed between open and flock: try again
            try:
                fd = os.open(self.file, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise InputError(f"{self.path}: cannot lock the output ({exc.strerror or exc})") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise InputError(
                    f"{self.path}: another srtfs run is writing this store; wait for it to end "
                    f"or choose another {said('-o', 'out')} (nothing was changed)"
                ) from None
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(self.file))
            except FileNotFoundError:
                same = False
            if same:
                try:
                    os.ftruncate(fd, 0)
                    os.write(fd, f"{os.getpid()}\n".encode())
                except OSError as exc:  # a full disk: no lock left behind
                    os.close(fd)
                    self.file.unlink(missing_ok=True)
                    raise InputError(f"{self.path}: cannot lock the output ({exc.strerror or exc}; "
                                     "nothing was changed)") from None
                self.fd = fd
                _HELD.add(self.file.resolve())
                return self
            os.close(fd)
        raise InputError(f"{self.path}: cannot lock the output (the lock file keeps changing)")

    def release(self) -> None:
        if self.fd is None:
            return
        _HELD.discard(self.file.resolve())
        try:
            os.unlink(self.file)
        except FileNotFoundError:
            pass
        os.close(self.fd)
        self.fd = None

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
