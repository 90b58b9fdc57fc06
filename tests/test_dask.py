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
