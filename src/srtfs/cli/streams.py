"""Standard streams whose reader may go away: `srtfs stats x.h5 | head -1`, `srtfs run ... 2>&1 |
grep -q flights`. A write to a pipe nobody reads any more drops the rest of that stream's
output and nothing else: the command finishes its work (a run flies every flight, a KML is
written) and exits with its own code; the interpreter's last flush goes to /dev/null instead
of printing "Exception ignored ... BrokenPipeError"."""

from __future__ import annotations

import io
import os
import sys


class PipeSafe(io.TextIOBase):
    """A text stream over ``stream`` that goes quiet once its reader has gone (EPIPE)."""

    def __init__(self, stream):
        self._stream = stream
        self.closed_by_reader = False

    def _gone(self) -> None:
        self.closed_by_reader = True
        try:  # the descriptor itself to /dev/null: later writes and the exit's flush succeed
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self._stream.fileno())
            os.close(devnull)
        except (OSError, ValueError):
            pass

    def write(self, text: str) -> int:
        if self.closed_by_reader:
            return len(text)
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._gone()
            return len(text)

    def flush(self) -> None:
        if self.closed_by_reader:
            return
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._gone()

    def isatty(self) -> bool:
        return self._stream.isatty()

    def fileno(self) -> int:
        return self._stream.fileno()

    @property
    def encoding(self):
        return self._stream.encoding

    @property
    def errors(self):
        return self._stream.errors

    def writable(self) -> bool:
        return True


def install() -> None:
    """Wrap sys.stdout and sys.stderr (the ``srtfs`` process only: its streams end with it)."""
    for name in ("stdout", "stderr"):
        stream = getattr(sys, name)
        if stream is not None and not isinstance(stream, PipeSafe):
            setattr(sys, name, PipeSafe(stream))
