"""Standard streams whose reader may go away: `srtfs stats x.h5 | head -1`, `srtfs run ... 2>&1 |
grep -q flights`. A write to a pipe nobody reads any more drops the rest of that stream's
output and nothing else: the command finishes its work (a run flies every flight, a KML is
written) and exits with its own code; the interpreter's last flush goes to /dev/null instead
of printing "Exception ignored ... BrokenPipeError"."""

from __future__ import annotations

import codecs
import io
import os
import sys

# what a terminal that is not UTF-8 (PYTHONIOENCODING=ascii, a Latin-1 locale) shows for the
# characters srtfs prints; anything else becomes "?"
ASCII_FORMS = {"±": "+/-", "σ": "sigma", "µ": "u", "μ": "u", "°": " deg", "–": "-", "—": "-",
               "−": "-", "×": "x", "²": "^2", "³": "^3", "≥": ">=", "≤": "<=", "≈": "~", "…": "...",
               "→": "->", "·": ".", "√": "sqrt", "’": "'", "‘": "'", "“": '"', "”": '"', "Δ": "d",
               "α": "alpha", "θ": "theta", "ρ": "rho", "ω": "omega", "█": "#", "¼": "1/4", "½": "1/2"}


def _ascii_forms(exc: UnicodeError):
    if not isinstance(exc, UnicodeEncodeError):
        raise exc
    text = exc.object[exc.start:exc.end]
    return "".join(ASCII_FORMS.get(c, "?") for c in text), exc.end


ERRORS = "srtfs-ascii"
codecs.register_error(ERRORS, _ascii_forms)


def ascii_text(text: str, encoding: str) -> str:
    """``text`` with the characters ``encoding`` cannot write in their ASCII forms, as the
    ``ERRORS`` handler writes them (a table's cells are rewritten so before Rich lays them out:
    its columns then line up); an encoding Python does not know is taken as ASCII."""
    try:
        codecs.lookup(encoding)
    except LookupError:
        encoding = "ascii"
    try:
        text.encode(encoding)
        return text
    except UnicodeEncodeError:
        pass
    try:
        "°".encode(encoding)
    except UnicodeEncodeError:  # (a unit's degree sign joins its letter: "degC", not " degC")
        text = text.replace("°C", "degC").replace("°F", "degF")
    return text.encode(encoding, errors=ERRORS).decode(encoding)


def encodable(stream) -> None:
    """A stream whose encoding cannot write every character (not UTF-8) writes ASCII forms of
    them instead of failing (a UnicodeEncodeError had ended the command after its first line)."""
    encoding = (getattr(stream, "encoding", None) or "").lower().replace("_", "-")
    if encoding.startswith("utf") or not hasattr(stream, "reconfigure"):
        return
    try:
        stream.reconfigure(errors=ERRORS)
    except (ValueError, OSError):  # (a stream that cannot change its errors mid-way)
        pass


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
            encodable(stream)
            setattr(sys, name, PipeSafe(stream))
