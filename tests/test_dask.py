"""The same sweep on a dask.distributed LocalCluster (2 worker processes, 1 thread each)
equals the in-process one exactly (same chunks, each pose's numbers depend on that pose
alone)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from pkm_ked.solvers.sweep import sweep
from pkm_ked.topology import load_robot

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from peers import require  # noqa: E402

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


def test_dask_local_cluster_equals_in_process():
    distributed = require("dask.distributed")
    robot = load_robot(str(ROBOTS / "sprint_z3.yaml"))
    grid = {"theta": np.radians(np.linspace(0, 40, 4)), "psi": np.radians(np.linspace(0, 360, 7))}
    kw = dict(chunk_size=7, outputs=("displacement", "reactions", "stiffness", "frequencies"),
              modal="reduced", cb_modes=6)
    local = sweep(robot, grid, {"p_z": 0.875}, **kw)
    seen = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = sweep(robot, grid, {"p_z": 0.875}, scheduler=client,
                       progress=lambda done, total: seen.append(done), **kw)
        by_address = sweep(robot, grid, {"p_z": 0.875}, scheduler=cluster.scheduler_address, **kw)
    assert seen[-1] == 28 and len(seen) == 4
    for ds in (remote, by_address):
        for v in local.data_vars:
            assert np.array_equal(local[v].values, ds[v].values, equal_nan=True), v
    assert remote.attrs["executor"] == "dask"


def test_dask_scheduler_address_without_a_default_client():
    """A scheduler given by its address alone (as `pkm-ked sweep --scheduler` does): no Client
    exists in this process, so the sweep must wait on its own client's loop; the result equals
    the in-process sweep."""
    distributed = require("dask.distributed")
    robot = load_robot(str(ROBOTS / "sprint_z3.yaml"))
    grid = {"theta": np.radians(np.linspace(0, 40, 3)), "psi": np.radians(np.linspace(0, 360, 5))}
    kw = dict(chunk_size=5, outputs=("displacement", "reactions"))
    local = sweep(robot, grid, {"p_z": 0.875}, **kw)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        try:
            distributed.default_client()
            raise AssertionError("a default client exists: the case is not tested")
        except ValueError:
            pass
        remote = sweep(robot, grid, {"p_z": 0.875}, scheduler=cluster.scheduler_address, **kw)
    for v in local.data_vars:
        assert np.array_equal(local[v].values, remote[v].values, equal_nan=True), v
