"""The local executor: chunks come back in order, flown one ahead on a helper thread that uses
the requested thread count and the parallel block loop; closing it early (an interruption)
waits for the chunk in flight and leaves no thread behind."""

from __future__ import annotations

import threading
import time

import numba
import pytest

from srtfs.core import engine
from srtfs.montecarlo import executors


@pytest.fixture
def recorded(monkeypatch):
    seen = []

    def fake_fly_chunk(task):
        time.sleep(0.02)
        seen.append((task, threading.current_thread().name, numba.get_num_threads(), engine.parallel_here()))
        return task

    monkeypatch.setattr(executors, "fly_chunk", fake_fly_chunk)
    return seen


def _flying_threads():
    return [t for t in threading.enumerate() if t.name.startswith("srtfs-fly")]


@pytest.mark.parametrize("threads", [1, 2])
def test_chunks_in_order_on_a_helper_with_the_requested_threads(recorded, threads):
    threads = min(threads, numba.config.NUMBA_NUM_THREADS)
    assert list(executors.run_serial(range(7), threads)) == list(range(7))
    assert [r[0] for r in recorded] == list(range(7))
    assert all(name.startswith("srtfs-fly") and n == threads and parallel for _, name, n, parallel in recorded)
    assert not _flying_threads()


def test_the_caller_stores_while_the_next_chunk_flies(recorded):
    chunks = executors.run_serial(range(3), 1)
    assert next(chunks) == 0
    time.sleep(0.1)  # the caller busy with chunk 0: chunk 1 flies meanwhile
    assert [r[0] for r in recorded] == [0, 1]
    chunks.close()  # an interruption: chunk 2 never starts, nothing keeps running
    assert [r[0] for r in recorded] == [0, 1] and not _flying_threads()


def test_other_threads_fly_serially(recorded):
    # a thread of the user's (or a Dask worker's) flies serially, and so does a run it starts
    out = []

    def user_thread():
        out.append(engine.parallel_here())
        out.append(list(executors.run_serial(range(2), 1)))

    worker = threading.Thread(target=user_thread)
    worker.start()
    worker.join()
    assert out == [False, [0, 1]] and engine.parallel_here()  # (the test runs on the main thread)
    assert [parallel for *_, parallel in recorded] == [False, False]
