"""pk.matrices batched over poses (pkm_ked/solvers/matrices_batch.py) against the pose-by-pose
reference (pk.solvers.matrices.matrices_loop: one full assembly and elimination per pose), on
every bundled robot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pkm_ked as pk
from pkm_ked.assembly import assemble, eliminate
from pkm_ked.solvers.matrices import matrices, matrices_loop
from pkm_ked.solvers.matrices_batch import assemble_batch, eliminate_batch
from pkm_ked.solvers.sweep.core import reference_poses

ROBOTS = sorted((Path(__file__).resolve().parents[1] / "robots").glob("*.yaml"))


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize("path", ROBOTS, ids=[p.stem for p in ROBOTS])
def test_batched_matrices_equal_the_per_pose_loop(path):
    robot = pk.load_robot(str(path))
    poses = reference_poses(robot, 3)
    assert len(poses) >= 2
    # the batched kernels take every one of these poses (no silent fallback to the loop)
    assert assemble_batch(robot, poses).ok.all()
    a = matrices(robot, poses, damping=(2e-3, 3e-4), with_inertia=True)
    b = matrices_loop(robot, poses, damping=(2e-3, 3e-4), with_inertia=True)
    assert a.dof_labels == b.dof_labels
    assert np.array_equal(a.masters, b.masters)
    for key in ("M", "K", "C", "Z", "gravity", "wrench_map", "inertia_map"):
        got, ref = getattr(a, key), getattr(b, key)
        assert got.shape == ref.shape, key
        assert _rel(got, ref) <= 1e-10, key


def test_batched_elimination_is_the_per_pose_one():
    robot = pk.load_robot(str(ROBOTS[[p.stem for p in ROBOTS].index("polishing_5dof")]))
    poses = [robot.pose(x=0.3 * np.cos(a), y=0.3 * np.sin(a), z=1.1) for a in (0.0, 2.0)]
    asms = [assemble(robot, p) for p in poses]
    C = np.stack([a.C.toarray() for a in asms])
    Z, masters, slaves, ok = eliminate_batch(C)
    assert ok.all()
    for i, a in enumerate(asms):
        e = eliminate(a.C, n_protected=6)
        assert np.array_equal(masters[i], e.masters) and np.array_equal(slaves[i], e.slaves)
        assert _rel(Z[i], e.Z.toarray()) <= 1e-14
        assert np.max(np.abs(C[i] @ Z[i])) <= 1e-12 * np.max(np.abs(C[i]))


def test_assembly_views_reproduce_the_assembly():
    robot = pk.load_robot(str(ROBOTS[[p.stem for p in ROBOTS].index("polishing_5dof")]))
    poses = [robot.pose(x=0.2, y=0.1, z=1.1), robot.pose(x=-0.1, y=0.25, z=1.1)]
    views = []
    matrices(robot, poses, assemblies=views)
    for v, p in zip(views, poses):
        a = assemble(robot, p)
        assert _rel(v.K.toarray(), a.K.toarray()) <= 1e-12
        assert _rel(v.C.toarray(), a.C.toarray()) <= 1e-12
        assert _rel(v.F_gravity, a.F_gravity) <= 1e-12
        for bv, ba in zip(v.bodies, a.bodies):
            assert bv.key == ba.key and np.allclose(bv.nodes, ba.nodes, rtol=0, atol=1e-15)
        for jv, ja in zip(v.joints, a.joints):
            assert jv.key == ja.key and np.array_equal(jv.cols, ja.cols)
            assert np.allclose(jv.G, ja.G, rtol=0, atol=1e-13 * np.abs(ja.G).max())
            assert np.array_equal(jv.constraint_rows, ja.constraint_rows)
