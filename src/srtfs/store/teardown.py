"""h5py's noise as a store is torn down after a write the disk refused (the run says it in one line)."""

from __future__ import annotations

import sys
import traceback


def quiet_h5py_teardown() -> None:
    """While a run writes its store: after a write the disk refused, h5py's objects report the
    failed flushes as they are freed (Cython prints each __dealloc__'s traceback through
    sys.excepthook, then "Exception ignored in ..." through sys.unraisablehook: 200 lines); the
    run's own one-line error says what happened."""
    previous, previous_except = sys.unraisablehook, sys.excepthook

    def from_h5py(tb) -> bool:
        return "h5py" in "".join(traceback.format_tb(tb) or [])

    def hook(unraisable):
        if "h5py" not in repr(getattr(unraisable, "object", "")) and not from_h5py(unraisable.exc_traceback):
            previous(unraisable)

    def excepthook(kind, value, tb):
        if not from_h5py(tb):
            previous_except(kind, value, tb)

    sys.unraisablehook, sys.excepthook = hook, excepthook
