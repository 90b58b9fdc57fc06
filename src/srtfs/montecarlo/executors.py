"""Where chunks are flown: in this process (``workers`` threads), or on a Dask cluster.

Local runs fly one chunk at a time, its flights spread over ``workers`` threads by the kernel's
parallel loop (threads, not processes: no start-up, no pickling, one compiled engine; measured
in docs/performance.md), on a helper thread one chunk ahead of the caller's store writes. A Dask cluster gets at most ``2 × workers`` chunks at once, so memory
stays flat however many flights the batch has; chunks come back in the order they finish and
the store places them by flight index, so the order does not matter. Every worker must run the
kernel this process runs (the same srtfs, numba and numpy): a store holds one kernel's flights.
A run holds one connection to the scheduler (``cluster``) for its check and all its rounds.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import os
import re
import time
from collections.abc import Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor

from srtfs._version import __version__
from srtfs.core._jit import engine_label, set_threads
from srtfs.core.engine import flies_local_runs, parallel_here
from srtfs.core.records import ChunkResult
from srtfs.errors import InputError, RunError, said
from srtfs.montecarlo.chunk import ChunkTask, fly_chunk


class WorkerLost(RunError):
    """A Dask worker died (killed, out of memory) before its chunk came back."""


def default_workers() -> int:
    """The CPU cores this process may use."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


FLYING_THREAD = "srtfs-fly"


def _flying_thread(threads: int, parallel: bool) -> None:
    """The helper thread's set-up: the parallel block loop on ``threads`` threads (numba's
    thread count is per calling thread) when the run was started on the main thread; a run
    started on another thread (a user's, a Dask worker's) flies serially, as it would there."""
    if parallel:
        flies_local_runs()
    set_threads(threads)


def run_serial(tasks: Iterable[ChunkTask], threads: int = 1) -> Iterator[ChunkResult]:
    """Chunks one after the other in this process, in order; each chunk's flights on ``threads``
    threads (the kernel's parallel loop: no process start-up, no second copy of the compiled
    engine). The chunks fly on one helper thread, one ahead of the caller: while the caller
    stores a chunk (the kept trajectories' compression is most of a store's write), the next
    one flies (the kernel releases the GIL). Closing the iterator (an interruption) lets the
    chunk in flight finish, as a kernel cannot be stopped mid-chunk, and drops it."""
    set_threads(threads)
    tasks = iter(tasks)
    first = next(tasks, None)
    if first is None:
        return
    parallel = parallel_here()
    pool = ThreadPoolExecutor(1, thread_name_prefix=FLYING_THREAD, initializer=_flying_thread,
                              initargs=(threads, parallel))
    ahead = pool.submit(fly_chunk, first)
    try:
        for task in tasks:
            done = ahead.result()
            ahead = pool.submit(fly_chunk, task)
            yield done
        yield ahead.result()
    finally:  # (not waiting for a chunk still in flight: its results are dropped anyway)
        if ahead.done():
            pool.shutdown(wait=True)  # an idle helper: gone at once
        else:
            _dropped.append(ahead)
            pool.shutdown(wait=False, cancel_futures=True)


_dropped: list = []  # futures of chunks an interruption left in flight


def still_flying() -> bool:
    """Whether a chunk dropped by an interruption is still being flown (or the engine compiled
    for it: minutes on a cold cache) on the helper thread; the ``srtfs`` process then ends
    without waiting for it."""
    _dropped[:] = [f for f in _dropped if not f.done()]
    return bool(_dropped)


def _worker_kernel() -> str:
    """The flight kernel a Dask worker runs (called there by ``client.run``, which ships this
    function by name: ``engine_label`` is looked up in the worker's own srtfs)."""
    from srtfs.core import _jit

    return _with_version(_jit.engine_label())


def _with_version(kernel: str) -> str:
    return f"{kernel} (srtfs {__version__})"


_ADDRESS = re.compile(r"^(?:(tcp|tls|ucx|ws|wss)://)?(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.\-]+):(\d{1,5})$")
QUIET_LOGGERS = ("distributed", "asyncio", "tornado")  # their tracebacks of a lost scheduler or worker


def _quiet_loggers() -> list[str]:
    """``QUIET_LOGGERS`` and every logger below them that sets its own level (Dask's config
    gives ``distributed.client`` one: the parent's level alone left its lines and tracebacks)."""
    known = [name for name, logger in logging.root.manager.loggerDict.items()
             if isinstance(logger, logging.Logger) and name.startswith(tuple(f"{q}." for q in QUIET_LOGGERS))
             and logger.level != logging.NOTSET]
    return [*QUIET_LOGGERS, *sorted(known)]


def scheduler_address(address: str | None) -> None:
    """A Dask scheduler address: [tcp://]HOST:PORT (InputError otherwise)."""
    if address is None:
        return
    m = _ADDRESS.match(address.strip()) if isinstance(address, str) else None
    if not m or not 0 < int(m.group(3)) < 65536:
        raise InputError(f"{said('--scheduler', 'scheduler')}: expected an address tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786), "
                         f"got {address!r}")


@contextlib.contextmanager
def cluster(address: str):
    """One connection to the Dask scheduler at ``address`` for a whole run: its kernel check
    and every round of chunks (``run --until`` flies in rounds). Not made the session's default
    Dask client, so a Python caller's own Dask work is not sent there. Dask's own logs of a lost
    scheduler or worker are held back (the run says what happened in one line)."""
    scheduler_address(address)
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - the dask extra is not installed
        raise InputError(f"{said('--scheduler', 'scheduler')} needs Dask: pip install 'srtfs[dask]'") from None
    levels = {name: logging.getLogger(name).level for name in _quiet_loggers()}
    for name in levels:
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    try:
        client = _connect(Client, address)
        try:
            yield client
        finally:
            client.close()
    finally:
        for name, level in levels.items():
            logging.getLogger(name).setLevel(level)


CONNECT_TIMEOUT_S = 30.0  # a server that accepts the connection but never answers as Dask does


def _connect(client_class, address: str):
    """A ``Client`` of the scheduler at ``address``, or a one-line RunError: nobody listening,
    something else listening (an HTTP server's reply is no Dask message), or no answer at all."""
    import threading

    got: dict = {}

    def connect() -> None:
        try:
            got["client"] = client_class(address, timeout="10s", set_as_default=False)
        except Exception as exc:  # noqa: BLE001 - whatever the other end made of it
            got["error"] = exc

    thread = threading.Thread(target=connect, daemon=True)
    thread.start()
    thread.join(CONNECT_TIMEOUT_S)
    if "client" in got:
        return got["client"]
    if "error" in got:
        exc = got["error"]
        why = str(exc) if isinstance(exc, OSError) else \
            f"what answers there is no Dask scheduler: its reply gave {type(exc).__name__}"
        raise RunError(f"{said('--scheduler', 'scheduler')} {address}: cannot reach the Dask scheduler ({why.splitlines()[0][:200]})")
    raise RunError(f"{said('--scheduler', 'scheduler')} {address}: no Dask scheduler answered within {CONNECT_TIMEOUT_S:g} s "
                   "(is it a Dask scheduler's address?)")


WORKERS_TIMEOUT_S = 30.0  # for a first worker to join a cluster that has none
NO_WORKERS_S = 60.0  # a run stops when its cluster has had no worker this long
POLL_S = 5.0  # how often a run waiting on its chunks looks at the cluster
WAIT_S = 0.02  # between looks at the chunks in flight


def check_cluster(client, address: str) -> None:
    """Before a store is opened: the cluster has a worker (one joining within
    ``WORKERS_TIMEOUT_S``), and every worker loads this process's flight kernel and srtfs (a
    store holds one kernel's flights), else a one-line error naming the worker."""
    try:
        client.wait_for_workers(1, timeout=WORKERS_TIMEOUT_S)
    except (TimeoutError, OSError) as exc:
        why = f"no worker joined within {WORKERS_TIMEOUT_S:g} s" if isinstance(exc, TimeoutError) else str(exc)
        raise RunError(f"{said('--scheduler', 'scheduler')} {address}: the cluster has no workers ({why}); start some with "
                       f"`dask worker {address}`") from None
    here = _with_version(engine_label())  # (what ``_worker_kernel`` gives on a worker)
    try:
        found = client.run(_worker_kernel, on_error="return")
    except (OSError, TimeoutError) as exc:  # (distributed's CommClosedError is an OSError)
        why = str(exc).splitlines()[0][:200] if str(exc) else type(exc).__name__
        raise RunError(f"{said('--scheduler', 'scheduler')} {address}: lost the Dask scheduler while "
                       f"asking its workers which flight engine they load ({why}); nothing was written") from None
    broken = {w: k for w, k in found.items() if isinstance(k, BaseException)}
    if broken:
        worker, exc = sorted(broken.items(), key=lambda kv: kv[0])[0]
        why = str(exc).splitlines()[0][:200] if str(exc) else type(exc).__name__
        raise RunError(f"{said('--scheduler', 'scheduler')} {address}: worker {worker} cannot load the flight engine ({why}); "
                       f"install srtfs with numba on every worker ({len(broken)} cannot)")
    other = {w: k for w, k in found.items() if k != here}
    if other:
        worker, kernel = sorted(other.items())[0]
        raise RunError(f"{said('--scheduler', 'scheduler')} {address}: worker {worker} runs {kernel}, this srtfs runs {here}; "
                       f"install the same srtfs, numba and numpy on every worker ({len(other)} differ)")


def run_dask(tasks: Iterable[ChunkTask], client) -> Iterator[ChunkResult]:
    """The tasks on the cluster of ``client`` (``cluster``), at most 2 chunks per worker at once;
    WorkerLost when a worker dies, the scheduler goes, or the cluster has had no worker for
    ``NO_WORKERS_S`` (its chunks would wait for ever)."""
    from concurrent.futures import CancelledError  # (distributed's FutureCancelledError is one)

    from distributed import KilledWorker

    workers = max(1, len(client.scheduler_info().get("workers", {})))
    tasks = iter(tasks)
    order = itertools.count()
    pending = {client.submit(fly_chunk, t, pure=False): next(order) for t in itertools.islice(tasks, 2 * workers)}
    alone_since, looked = None, time.monotonic()
    while pending:  # (an interrupted run's chunks in flight are dropped when ``cluster`` closes)
        done = [fut for fut in pending if fut.done()]
        if not done:  # (a future's state is local: looking costs nothing; the cluster, every POLL_S)
            if time.monotonic() - looked >= POLL_S:
                alone_since, looked = _still_served(client, alone_since), time.monotonic()
            time.sleep(WAIT_S)
            continue
        alone_since = None
        for fut in sorted(done, key=pending.get):
            del pending[fut]
            try:
                result = fut.result()
            except KilledWorker:
                raise WorkerLost("a worker process died (killed or out of memory)") from None
            except (CancelledError, OSError) as exc:  # the scheduler went away (its connection lost)
                why = getattr(exc, "reason", None) or type(exc).__name__
                raise WorkerLost(f"lost the Dask scheduler ({why})") from None
            yield result
            task = next(tasks, None)
            if task is not None:
                pending[client.submit(fly_chunk, task, pure=False)] = next(order)


def _still_served(client, alone_since: float | None) -> float | None:
    """When the cluster has no worker: since when (WorkerLost past ``NO_WORKERS_S``); else None."""
    try:
        if client.nthreads():
            return None
    except (OSError, TimeoutError) as exc:
        raise WorkerLost(f"lost the Dask scheduler ({type(exc).__name__})") from None
    now = time.monotonic()
    if alone_since is not None and now - alone_since > NO_WORKERS_S:
        raise WorkerLost(f"every worker of the cluster is gone (none for {NO_WORKERS_S:g} s)")
    return now if alone_since is None else alone_since


def execute(tasks: list[ChunkTask], workers: int = 1, client=None) -> Iterator[ChunkResult]:
    """Fly the tasks on the chosen executor (a Dask ``client``, else local threads); chunks come
    back in the order they finish."""
    if client is not None:
        return run_dask(tasks, client)
    return run_serial(tasks, workers)
