"""Shared fixtures: a small Dask cluster for the executor tests of ``foma sweep`` and ``foma tune``."""

from __future__ import annotations

import pytest


@pytest.fixture
def dask_cluster():
    """A ``LocalCluster`` on 127.0.0.1 with one in-process worker thread (light on 2 cores); clients
    connect over TCP to its ``scheduler_address``."""
    distributed = pytest.importorskip(
        "distributed", reason="dask distributed is not installed (pip install dask distributed)"
    )
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://", host="127.0.0.1", dashboard_address=None
    ) as cluster:
        yield cluster
