"""A run on a Dask cluster gives the store a local run gives, byte for byte."""

from __future__ import annotations

import json

import pytest

import srtfs
from mckit import config, datasets

distributed = pytest.importorskip("distributed", reason="the dask extra (distributed) is not installed")



@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as c:
        yield c


def test_dask_equals_local(tmp_path, cluster):
    cfg = config(flights=8, chunk_size=4)
    local = srtfs.run(cfg, tmp_path / "local.h5", workers=1)
    remote = srtfs.run(cfg, tmp_path / "dask.h5", scheduler=cluster.scheduler_address)
    a, b = datasets(local), datasets(remote)
    assert "events/apogee_agl_m" in a and a.keys() == b.keys()
    assert [k for k in a if a[k] != b[k]] == []
    assert srtfs.open_results(remote).attrs["complete"]


def test_a_worker_with_another_kernel_is_refused(tmp_path, cluster, monkeypatch):
    """Workers whose flight kernel differs from this process's (another srtfs, numba or numpy
    installed there) would mix two kernels' flights in one store: the run stops before flying,
    naming a worker and both kernels, and before any store is opened."""
    from srtfs.errors import RunError
    from srtfs.montecarlo import executors

    monkeypatch.setattr(executors, "engine_label", lambda: "srtfs-kernel 0 (source 000000000000, numba 0.0)")
    with pytest.raises(RunError, match=r"worker tcp://127\.0\.0\.1:\d+ runs srtfs-kernel \d+ .*this srtfs runs "
                                       r"srtfs-kernel 0 .*\(2 differ\)"):
        srtfs.run(config(flights=8, chunk_size=4), tmp_path / "dask.h5", scheduler=cluster.scheduler_address)
    assert list(tmp_path.iterdir()) == []


def test_a_run_holds_one_connection(tmp_path, cluster, monkeypatch):
    """The kernel check and every round of a run in rounds (``--until``) share one connection
    to the scheduler, which is closed when the run ends."""
    from srtfs.analysis.convergence import Until

    made = []

    class Counting(distributed.Client):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(distributed, "Client", Counting)
    out = srtfs.run(config(flights=24, chunk_size=4), tmp_path / "rounds.h5", scheduler=cluster.scheduler_address,
                    workers=1, until=Until(["apogee_agl_m.mean:1e-9%"]))
    rounds = srtfs.open_results(out).attrs.get("convergence_rounds")
    assert rounds and len(json.loads(rounds)["flights"]) >= 3  # flown in several rounds
    assert len(made) == 1 and made[0].status == "closed"


@pytest.mark.parametrize("address", ["garbage", "tcp://127.0.0.1", 18786])
def test_the_api_checks_the_scheduler_address_as_the_command(tmp_path, address):
    # (it tried to connect, and said that "what answers there is no Dask scheduler")
    with pytest.raises(srtfs.errors.InputError, match=r"^scheduler: expected an address tcp://HOST:PORT"):
        srtfs.run(config(flights=4), tmp_path / "s.h5", scheduler=address)
    assert list(tmp_path.iterdir()) == []


def test_a_cluster_without_workers_is_refused(tmp_path, monkeypatch):
    # its chunks would wait for ever, silently
    from srtfs.montecarlo import executors

    monkeypatch.setattr(executors, "WORKERS_TIMEOUT_S", 1.0)
    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=None) as empty, \
            pytest.raises(srtfs.errors.RunError, match=r"the cluster has no workers \(no worker joined within 1 s\)"):
        srtfs.run(config(flights=4), tmp_path / "s.h5", scheduler=empty.scheduler_address)
    assert list(tmp_path.iterdir()) == []


def test_a_worker_that_cannot_load_the_engine_is_named(tmp_path, monkeypatch):
    # (numba missing there: it was an internal error that read as if this machine lacked numba)
    from srtfs.montecarlo import executors

    def unavailable():
        raise ImportError("No module named numba")

    monkeypatch.setattr(executors, "_worker_kernel", unavailable)
    with distributed.LocalCluster(n_workers=1, processes=False, protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=None) as c, \
            pytest.raises(srtfs.errors.RunError, match=r"worker .* cannot load the flight engine \(No module named "
                                                      r"numba\); install srtfs with numba on every worker"):
        srtfs.run(config(flights=4), tmp_path / "s.h5", scheduler=c.scheduler_address)


def test_a_cluster_whose_workers_are_all_gone_stops_the_run(monkeypatch):
    # a run waited for ever once every worker had died: it now stops after NO_WORKERS_S
    from srtfs.montecarlo import executors

    class Empty:
        def nthreads(self):
            return {}

    clock = iter([100.0, 100.0 + executors.NO_WORKERS_S + 1.0])
    monkeypatch.setattr(executors.time, "monotonic", lambda: next(clock))
    since = executors._still_served(Empty(), None)
    assert since == 100.0
    with pytest.raises(executors.WorkerLost, match=r"every worker of the cluster is gone \(none for 60 s\)"):
        executors._still_served(Empty(), since)


def test_a_scheduler_lost_while_its_workers_are_asked_is_one_line():
    # (its CommClosedError had been an internal error, exit 1 with a Python class name)
    from distributed.comm.core import CommClosedError

    from srtfs.montecarlo import executors

    class Closing:
        def wait_for_workers(self, n, timeout):
            return None

        def run(self, function, on_error):
            raise CommClosedError("in <TCP (closed) ConnectionPool.broadcast>: Stream is closed")

    with pytest.raises(srtfs.errors.RunError, match=r"tcp://127.0.0.1:8786: lost the Dask scheduler while asking "
                                                    r"its workers .*Stream is closed\); nothing was written"):
        executors.check_cluster(Closing(), "tcp://127.0.0.1:8786")


def test_dask_s_own_loggers_are_quiet_while_a_run_holds_the_cluster(monkeypatch):
    # distributed.client has a level of its own (Dask's config): silencing "distributed" alone
    # left its "ERROR" line and tracebacks of a lost scheduler on stderr
    import logging

    from srtfs.montecarlo import executors

    class Client:
        def __init__(self, *args, **kwargs):
            self.levels = {n: logging.getLogger(n).getEffectiveLevel() for n in ("distributed.client", "asyncio")}

        def close(self):
            pass

    monkeypatch.setattr(distributed, "Client", Client)
    before = logging.getLogger("distributed.client").level
    with executors.cluster("tcp://127.0.0.1:8786") as client:
        assert all(level > logging.CRITICAL for level in client.levels.values()), client.levels
    assert logging.getLogger("distributed.client").level == before
