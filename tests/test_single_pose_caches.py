"""What the single-pose path caches or builds on stacked arrays, against the objects it
stands for: the pose's stacked states (kept by its solve) against its joint and link states;
the core's single-pose BatchPoses against :func:`core.poses_batch`; the recovery's joint and
node tables (their pose-independent part cached per robot) against the whole assembly's;
the compiled kernel's evaluation against :func:`closure.evaluate`; the singularity warning's
measures against :func:`singularity`; the quick joint-limit test against the full one."""

from __future__ import annotations

import gc
import importlib
import types
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pkm_ked import solve_pose
from pkm_ked.assembly import assemble
from pkm_ked.assembly.tables import joint_table, node_layout
from pkm_ked.kinematics import compile_robot, singularity
from pkm_ked.kinematics import kernel as K
from pkm_ked.kinematics.closure import coords6, evaluate, kernel_evaluation
from pkm_ked.kinematics.limits import _clearly_inside, joint_limit_violations
from pkm_ked.kinematics.state import pose_arrays
from pkm_ked.solvers.sweep import core, recover
from pkm_ked.topology import load_robot

from sweep_helpers import random_ind
from test_static_core import _poses

jacobian = importlib.import_module("pkm_ked.kinematics.jacobian")

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = sorted(p.stem for p in (ROOT / "robots").glob("*.yaml"))


def _robot(name):
    return load_robot(str(ROOT / "robots" / f"{name}.yaml"))


def _unstashed(pose):
    """The same pose without the stacked states its solve kept (a new Pose of its fields)."""
    p = replace(pose)
    assert "_arrays" not in p.__dict__
    return p


@pytest.mark.parametrize("name", ROBOTS)
def test_stacked_states_are_the_pose_states(name):
    robot = _robot(name)
    for pose in _poses(robot, 3, 5):
        kept = pose_arrays(robot, pose)
        assert kept is not None
        gathered = core.pose_frames(robot, _unstashed(pose))
        for f in ("P", "R_parent", "R_child", "R_t", "R_r", "start", "end", "R_link", "R_limb"):
            np.testing.assert_array_equal(getattr(kept, f), getattr(gathered, f), err_msg=f)
            assert not getattr(kept, f).flags.writeable
        assert kept.joint_range == gathered.joint_range and kept.link_range == gathered.link_range
        # the states' arrays are views of the stacked ones: a pose stays immutable
        j = pose.limbs[0].joints[0]
        assert not j.R_base_child.flags.writeable and not j.q.flags.writeable


def test_stacked_states_only_for_the_robots_limbs():
    robot = _robot("sprint_z3")
    pose = robot.pose()
    other = types.SimpleNamespace(limbs=list(reversed(robot.limbs)))
    assert pose_arrays(robot, pose) is not None
    assert pose_arrays(other, pose) is None
    assert pose_arrays(robot, _unstashed(pose)) is None


@pytest.mark.parametrize("name", ROBOTS)
def test_single_pose_batch_equals_poses_batch(name):
    """poses_batch from the stacked states a pose's solve kept equals it from the pose's limb
    states, and a batch of several poses is their batches of one, row by row."""
    robot = _robot(name)
    poses = _poses(robot, 2, 9)
    both = core.poses_batch(robot, poses)
    for k, pose in enumerate(poses):
        row = core.poses_batch(robot, [pose], [core.pose_frames(robot, pose)], checked=True)
        for got, ref in ((row, core.poses_batch(robot, [_unstashed(pose)])),
                         (row, _row_of(both, k))):
            for f in ("ind", "coords", "x", "p_platform", "R_platform", "p_ref", "reached", "residual", "rcond"):
                np.testing.assert_array_equal(getattr(got, f), getattr(ref, f), err_msg=f)
            for a, b in zip(got.limbs, ref.limbs):
                assert a.name == b.name
                for f in ("p_parent", "p_child", "R_parent", "R_child", "R_mid", "R_spring", "R_spring_rot", "q",
                          "link_start", "link_end", "R_link", "R_limb"):
                    x, y = getattr(a, f), getattr(b, f)
                    assert x.shape == y.shape, f
                    np.testing.assert_array_equal(x, y, err_msg=f)
                    assert x.flags.writeable, f


def _row_of(bp, k):
    """Pose ``k`` of a BatchPoses as a batch of one (its arrays sliced k:k+1)."""
    import dataclasses

    cut = lambda a: a[k:k + 1]  # noqa: E731
    limbs = [dataclasses.replace(bl, **{f.name: cut(getattr(bl, f.name)) for f in dataclasses.fields(bl)
                                         if isinstance(getattr(bl, f.name), np.ndarray)}) for bl in bp.limbs]
    return dataclasses.replace(bp, limbs=limbs, **{f: cut(getattr(bp, f)) for f in
                                                    ("ind", "coords", "x", "p_platform", "R_platform", "p_ref",
                                                     "reached", "residual", "rcond")})


@pytest.mark.parametrize("name", ROBOTS)
def test_pose_structure_tables_equal_the_assembly(name):
    robot = _robot(name)
    for pose in _poses(robot, 2, 13):
        asm = assemble(robot, pose)
        rows = [sub.C.shape[0] for sub in asm.limbs]
        st = recover.pose_structure(robot, pose, rows)
        a, b = st.table, joint_table(asm)
        assert a.keys == b.keys
        for f in ("cols", "rows", "spring", "child", "parent"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
        for f in ("p", "R_t", "R_r", "T", "k", "G"):
            np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=1e-12, err_msg=f)
        la, lb = st.layout, node_layout(asm)
        assert la.keys == lb.keys and st.n_dofs == asm.n_dofs and st.n_rows == asm.C.shape[0]
        for f in ("dof6", "body", "start"):
            np.testing.assert_array_equal(getattr(la, f), getattr(lb, f), err_msg=f)
        np.testing.assert_allclose(la.nodes, lb.nodes, rtol=0, atol=1e-15)
        assert [x[:4] for x in la.limbs] == [x[:4] for x in lb.limbs]


def test_topology_cached_per_robot_and_row_counts():
    r1, r2 = _robot("sprint_z3"), _robot("sprint_z3")
    rows = [9, 9, 9]
    t1 = recover.topology(r1, rows)
    assert recover.topology(r1, rows) is t1
    assert recover.topology(r2, rows) is not t1  # not shared across robot objects
    assert recover.topology(r1, [8, 9, 9]) is not t1  # nor across row counts
    n = len(recover._TOPOLOGY)
    del r2
    gc.collect()
    assert len(recover._TOPOLOGY) == n - 1  # a collected robot's entry is dropped


def test_topology_refuses_too_few_rows():
    from pkm_ked.errors import SolverError

    robot = _robot("sprint_z3")
    with pytest.raises(SolverError, match="rigid joint directions"):
        recover.topology(robot, [0, 0, 0])
    assert recover.topology(robot, [9, 9, 9]) is not None


@pytest.mark.parametrize("name", ROBOTS)
def test_kernel_evaluation_equals_evaluate(name):
    """At random x (loops not closed: the formulas hold everywhere)."""
    robot = _robot(name)
    spec = compile_robot(robot)
    ks = K.kernel_spec(spec)
    rng = np.random.default_rng(3)
    for ind in random_ind(robot, 3, 21):
        x = rng.normal(scale=0.3, size=spec.n_x)
        kf = K.frames(ks, ind[None], x[None])
        J = K.residuals(ks, ind[None], x[None], jac=True)[1][0]
        got = kernel_evaluation(spec, kf, 0, J)
        ref = evaluate(spec, coords6(spec, ind, x), x[spec.n_dep:], jac=True)
        for f in ("F", "J6", "Jtw", "Jq", "p", "R"):
            np.testing.assert_allclose(getattr(got, f), getattr(ref, f), rtol=0, atol=1e-12, err_msg=f)
        for a, b in zip(got.frames, ref.frames):
            for f in ("p_parent", "p_child", "R_parent", "R_child", "R_mid"):
                np.testing.assert_allclose(np.array(getattr(a, f)), np.array(getattr(b, f)), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["sprint_z3", "hexapod_6ups", "tricept", "polishing_5dof"])
def test_near_singular_warning_measures_are_singularity(name, monkeypatch):
    """The warning's own (cheaper) measures are those of :func:`singularity`: with the
    threshold raised above every pose's rcond, it warns everywhere and returns them."""
    from pkm_ked.tolerances import tolerances

    robot = _robot(name)
    monkeypatch.setattr(jacobian, "_tol", replace(tolerances, near_singular_rcond=2.0))
    for pose in _poses(robot, 3, 17):
        ref = singularity(robot, pose)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            got = jacobian.warn_near_singular(robot, pose)
        assert got == ref and len(w) == 1


@pytest.mark.parametrize("name", ["sprint_z3", "hexapod_6ups", "rps_3", "tricept"])
def test_quick_limit_test_never_passes_a_violation(name):
    """Poses solved without the range and limit checks, many outside some limit: the quick
    test says "inside" only where the full test finds no violation, and every pose without
    a violation away from the cone margin passes it."""
    robot = _robot(name)
    rng = np.random.default_rng(2)
    n_in = n_out = 0
    for _ in range(60):
        c = {}
        for s in robot.pose_spec.independent:
            mid, half = 0.5 * (s.lower + s.upper), 0.5 * (s.upper - s.lower)
            c[s.name] = float(mid + 1.3 * half * rng.uniform(-1, 1))
        try:
            pose = solve_pose(robot, c, check_range=False)
        except Exception:
            continue
        bad = joint_limit_violations(robot, pose)
        quick = _clearly_inside(robot, pose)
        assert not (quick and bad)
        if not bad:
            assert quick
        n_in += not bad
        n_out += bool(bad)
    assert n_in > 0


@pytest.mark.parametrize("name", ROBOTS)
def test_singularity_from_the_solve_equals_from_the_pose(name):
    """The measures at the x the solve kept equal those at the pose's own joint variables
    (a pose without the kept arrays) to round-off, the worst limb the same."""
    robot = _robot(name)
    for pose in _poses(robot, 3, 23):
        a, b = singularity(robot, pose), singularity(robot, _unstashed(pose))
        assert a.limb_inverse == b.limb_inverse and a.singular == b.singular
        for f in ("rcond_forward", "rcond_inverse", "rcond_parameterization"):
            assert abs(getattr(a, f) - getattr(b, f)) <= 1e-12 * max(getattr(b, f), 1e-300), f
