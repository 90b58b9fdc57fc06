"""Stopping a run cleanly: SIGINT/SIGTERM held around the store's writes and its creation, and
the flag a stop sets so the run ends after the chunk it is writing (docs/montecarlo.md)."""

from __future__ import annotations

import contextlib
import signal
import threading


@contextlib.contextmanager
def signals_deferred(deliver: bool = True):
    """Hold SIGINT/SIGTERM (when Python handles them) until the block ends, then deliver them
    (``deliver=False``: only set ``stop_requested``, which the run checks before its first chunk
    and after each one).

    Used around every store write, so an interruption never leaves half a chunk behind, and
    around the store's creation, so one never leaves a store no run closes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        handler = signal.getsignal(sig)
        if callable(handler):  # Ctrl-C's default handler raises KeyboardInterrupt
            previous[sig] = signal.signal(sig, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    for sig in dict.fromkeys(caught):
        stop_requested.set()
        if deliver:
            previous[sig](sig, None)


# Set by a stop signal (the CLI's SIGINT/SIGTERM handler, a deferred one above): the run stops
# after the chunk it is writing even when the KeyboardInterrupt raised for it was swallowed (one
# raised inside a callback of the garbage collector is only printed, "Exception ignored").
stop_requested = threading.Event()
