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


def _server(reply: bytes | None):
    """A local TCP server that answers every connection with ``reply`` (None: never answers)."""
    import socket
    import threading

    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(8)
    held = []

    def serve():
        while True:
            try:
                conn, _ = sock.accept()
            except OSError:
                return
            held.append(conn)
            if reply is not None:
                conn.sendall(reply)

    threading.Thread(target=serve, daemon=True).start()
    return sock, f"tcp://127.0.0.1:{sock.getsockname()[1]}"


def test_an_address_that_is_no_dask_scheduler_is_one_line(monkeypatch):
    pytest.importorskip("distributed")
    from srtfs.errors import RunError
    from srtfs.montecarlo import executors

    sock, address = _server(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
    with pytest.raises(RunError, match="cannot reach the Dask scheduler"):
        with executors.cluster(address):
            pass
    sock.close()
    monkeypatch.setattr(executors, "CONNECT_TIMEOUT_S", 2.0)
    sock, address = _server(None)
    with pytest.raises(RunError, match="no Dask scheduler answered within 2 s"):
        with executors.cluster(address):
            pass
    sock.close()
