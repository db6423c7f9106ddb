"""The single-pose modes through the batched core (:mod:`pkm_ked.solvers.sweep.recover_modes`)
against the whole assembly's (:func:`pkm_ked.solvers.modal.modes_of`), field by field, at random
poses of every bundled robot: frequencies, the shapes over every dof of the assembly (its order,
mass-normalized, the same sign convention), the platform rows, the limbs' nodes, the solver;
and the cases where the core refuses and the whole assembly decides (the same errors).

Every fixed-interface mode of every limb is kept, so the core's Craig-Bampton model is the
whole model in other coordinates (exact): the frequencies agree to round-off, and each shape
to round-off over its relative eigenvalue gap (a mode's shape is determined only to that,
Davis-Kahan): modes closer than ``CLUSTER_GAP`` in omega^2 are compared as a subspace (the
orthogonal Procrustes fit, as tests/test_reference.py), every other mode per column."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import pkm_ked.solvers.modal as modal
from pkm_ked.assembly import assemble
from pkm_ked.errors import SolverError
from pkm_ked.topology import load_robot

from test_static_core import _no_assembly, _poses  # the patch that fails on assembling; random poses

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = sorted(p.stem for p in (ROOT / "robots").glob("*.yaml"))
REL = 1e-10
CLUSTER_GAP = 1e-2
N = 8  # modes solved (or as many as the model has with mass)


def _core(robot, pose, n, monkeypatch, **kw):
    with monkeypatch.context() as m:
        m.setattr(modal, "assemble", _no_assembly)
        return modal.modes(robot, pose, n, **kw)


def _clusters(w2: np.ndarray) -> list[np.ndarray]:
    cut = np.flatnonzero(np.diff(w2) > CLUSTER_GAP * w2[1:]) + 1
    return np.split(np.arange(w2.size), cut)


def _n_modes(asm) -> tuple[int, bool]:
    """The modes to compare: N, or all the model's modes with mass (then the last cluster
    is complete; else the last mode solved is only the neighbour that may complete one)."""
    n_mass = int(np.linalg.matrix_rank(modal.reduced_matrices(asm)[2].toarray()))
    return min(N, n_mass), n_mass <= N


def _compare_modes(core, ref, asm, complete: bool = False) -> float:
    """Every field of two ModalResults of ``asm``'s robot; returns the worst shape difference
    (relative to each mode's largest entry)."""
    n = ref.n_modes
    assert core.pose is ref.pose and core.solver == ref.solver == "dense"
    assert core.shapes.shape == ref.shapes.shape == (asm.n_dofs, n)
    assert np.all(np.abs(core.frequencies_hz - ref.frequencies_hz) <= REL * ref.frequencies_hz)
    assert np.all(np.abs(core.omega - ref.omega) <= REL * ref.omega)
    # the core's shapes against the assembly's matrices: mass-normalized, admissible
    Phi = core.shapes
    assert np.max(np.abs(Phi.T @ (asm.M @ Phi) - np.eye(n))) <= REL
    if asm.C.shape[0]:
        assert np.max(np.abs(asm.C @ Phi)) <= REL * np.max(np.abs(Phi))
    worst = 0.0
    for c in _clusters(ref.omega**2):
        if c[-1] == n - 1 and not complete:  # may go on past the last mode solved
            continue
        g, r = core.shapes[:, c], ref.shapes[:, c]
        if c.size > 1:
            U, _, Vt = np.linalg.svd(r.T @ g)
            r = r @ (U @ Vt)
        else:  # one mode: the sign convention too
            np.testing.assert_array_equal(np.sign(g[np.argmax(np.abs(r))]), np.sign(r[np.argmax(np.abs(r))]))
        err = float(np.max(np.abs(g - r) / np.max(np.abs(ref.shapes[:, c]), axis=0)))
        assert err <= REL, (c, err)
        worst = max(worst, err)
    np.testing.assert_array_equal(core.platform, core.shapes[:6])
    assert list(core.nodes) == list(ref.nodes)
    for name, r in ref.nodes.items():
        c = core.nodes[name]
        assert c.limb == r.limb and c.labels == r.labels
        np.testing.assert_array_equal(c.positions, r.positions)
        assert c.shapes.shape == r.shapes.shape
    for limb in asm.limbs:  # the nodes are the shapes' rows of the limb's bodies
        rows = np.concatenate([b.dofs.reshape(b.n_nodes, b.node_dofs)[:, :6].ravel() for b in limb.bodies])
        np.testing.assert_array_equal(core.nodes[limb.name].shapes.reshape(n, -1), core.shapes[rows].T)
    return worst


@pytest.mark.parametrize("name", ROBOTS)
def test_core_modes_equal_assembly(name, monkeypatch):
    robot = load_robot(str(ROOT / "robots" / f"{name}.yaml"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for pose in _poses(robot, 4, 13):
            asm = assemble(robot, pose)
            n, complete = _n_modes(asm)
            ref = modal.modes_of(asm, n)
            core = _core(robot, pose, n, monkeypatch)
            worst = _compare_modes(core, ref, asm, complete)
            print(f"{name}: {n} modes, frequencies {np.max(np.abs(core.omega / ref.omega - 1)):.1e}, "
                  f"shapes {worst:.1e}")
            dense = _core(robot, pose, n, monkeypatch, solver="dense")
            np.testing.assert_array_equal(dense.shapes, core.shapes)


@pytest.mark.parametrize("element", ["euler-bernoulli", "timoshenko", "curvature-18"])
def test_core_modes_at_a_pose_of_another_branch(element, monkeypatch):
    """A hand-made pose on another assembly branch (the 3-PRS fixture's closed-form lower
    branch): the pose-invariant limbs are condensed at that pose (as the statics); every
    element kind (curvature-18: nine dof a node, its curvatures recovered too). At a pose the
    fixture's kinematics solves that is a mechanism, the core refuses and the assembly's
    error is raised."""
    from asm_fixtures import pose_3prs, robot_3prs

    robot = robot_3prs(n_elements=4, element=element, carriage_mass=6.0)
    pose = pose_3prs(robot, 0.8, 0.3, 0.86)
    asm = assemble(robot, pose)
    _compare_modes(_core(robot, pose, N, monkeypatch), modal.modes_of(asm, N), asm)
    _same_error(robot, robot.pose(theta=0.3, psi=0.8), N)


def _same_error(robot, pose, n, **kw):
    with pytest.raises(SolverError) as ref:
        modal.modes_of(assemble(robot, pose), n, **kw)
    with pytest.raises(SolverError) as got:
        modal.modes(robot, pose, n, **kw)
    assert str(got.value) == str(ref.value)


def test_where_the_core_refuses_the_assembly_decides(monkeypatch):
    """More modes than dof, more than dof with mass (the assembly names the massless
    bodies), an unknown solver: the same errors as the whole assembly's. ``"sparse"`` and a
    model over DENSE_MAX dof: the assembly's sparse solve."""
    z3 = load_robot(str(ROOT / "robots" / "sprint_z3.yaml"))
    pose = z3.pose(theta=np.radians(20), psi=np.radians(45))
    n_r = modal.reduced_matrices(assemble(z3, pose))[1].shape[0]
    _same_error(z3, pose, n_r + 1)
    _same_error(z3, pose, 6, solver="lanczos")
    for bad in (0, 2.5, True, "6"):
        _same_error(z3, pose, bad)
    massless = load_robot(str(ROOT / "tests" / "check_robots" / "massless_body.yaml"))
    mp = massless.pose()
    asm = assemble(massless, mp)
    M_r = modal.reduced_matrices(asm)[2].toarray()
    n_mass = int(np.linalg.matrix_rank(M_r))
    _same_error(massless, mp, n_mass + 1)
    n, complete = _n_modes(asm)
    _compare_modes(_core(massless, mp, n, monkeypatch), modal.modes_of(asm, n), asm, complete)
    sparse = modal.modes(z3, pose, 6, solver="sparse")
    assert sparse.solver == "sparse"
    monkeypatch.setattr(modal, "DENSE_MAX", 10)
    auto = modal.modes(z3, pose, 6)
    assert auto.solver == "sparse"
    assert np.allclose(auto.frequencies_hz, sparse.frequencies_hz, rtol=1e-9)  # ARPACK's random start
    # within one of the model's dof the assembly solves dense whatever its size: so does the core
    got = _core(z3, pose, n_r - 1, monkeypatch)
    assert got.solver == "dense" and got.n_modes == n_r - 1


def test_core_modes_of_a_limb_with_massless_interior(monkeypatch):
    """The Sprint Z3 with massless limbs: the limbs' fixed-interface modes of zero mass
    carry no inertia and are left out of the core's model; the rest is exact."""
    robot = load_robot(str(ROOT / "robots" / "sprint_z3_massless_limbs.yaml"))
    pose = robot.pose(theta=np.radians(30), psi=np.radians(100))
    asm = assemble(robot, pose)
    n, complete = _n_modes(asm)
    assert complete  # the platform's six modes alone have mass
    _compare_modes(_core(robot, pose, n, monkeypatch), modal.modes_of(asm, n), asm, complete)
    _same_error(robot, pose, n + 1)


@pytest.mark.parametrize("name", ROBOTS)
def test_cartesian_stiffness_through_the_core(name, monkeypatch):
    """``cartesian_stiffness`` takes the same batched core (the whole assembly patched out),
    equal to the assembly's Guyan condensation onto the platform, at its reference point and
    at another point."""
    import pkm_ked.solvers.condense as condense
    from pkm_ked.assembly import reduce

    robot = load_robot(str(ROOT / "robots" / f"{name}.yaml"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for pose in _poses(robot, 2, 17):
            ref = condense.platform_stiffness(reduce(assemble(robot, pose)))
            point = pose.p_base_reference + np.array([0.03, -0.02, 0.1])
            with monkeypatch.context() as m:
                m.setattr(condense, "assemble", _no_assembly)
                K = condense.cartesian_stiffness(robot, pose)
                K_p = condense.cartesian_stiffness(robot, pose, point)
            assert np.max(np.abs(K - ref)) <= REL * np.max(np.abs(ref))
            ref_p = condense._move(ref, pose.p_base_reference, point)
            assert np.max(np.abs(K_p - ref_p)) <= REL * np.max(np.abs(ref_p))
