"""What kind of thing a path is, so a reader never blocks on a FIFO or a device (docs/errors.md).

Every reader of an outside file checks it first: a named pipe, a socket, a character or block
device or a folder is refused by its kind, before anything opens it. Paths are named as the user
wrote them (symbolic links are followed to find the kind, not to rename the file).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
)


def kind(path: str | Path) -> str | None:
    """None for a regular file (or a link to one); 'missing', 'a folder', 'a named pipe (FIFO)', ..."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "missing"
    except NotADirectoryError:
        return "missing"
    except OSError as exc:
        return f"unreadable ({exc.strerror or exc})"
    if stat.S_ISREG(mode):
        return None
    for test, name in KINDS:
        if test(mode):
            return name
    return "not a regular file"


def not_regular(path: str | Path, expected: str = "a file") -> str | None:
    """A message when ``path`` is not a readable regular file, else None."""
    what = kind(path)
    if what is None:
        return None
    if what == "missing":
        return "no such file"
    return f"is {what}, expected {expected}"
