"""Assembly: dof map, symmetry and definiteness of K and M, mass and weight consistency,
exact constraint elimination, joint couplings, limb substructures.

Expected values come from the definitions in pkm_ked/model/robot.py and pkm_ked/assembly (dof
order, rigid maps), from mechanics (the consistent mass reproduces rigid translations, so
the weight load equals M times the rigid gravity field; the total mass is the sum of the
bodies' masses), and from the fixture's geometry (tests/asm_fixtures.py, the paper's 3-PRS).
"""

from __future__ import annotations

import dataclasses

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from asm_fixtures import BOX, L_LIMB, STEEL, Payload, pose_3prs, robot_3prs
from pkm_ked.assembly import assemble, eliminate, point_map, reduce, rigid_map
from pkm_ked.assembly.dofs import move_wrench
from pkm_ked.solvers.condense import cartesian_stiffness, limb_interface_stiffness
from pkm_ked.errors import SolverError


@pytest.fixture(scope="module")
def asm():
    robot = robot_3prs(n_elements=4, carriage_mass=12.0,
                       payloads=(Payload("spindle", 20.0, [0.01, -0.02, -0.1], np.diag([0.1, 0.1, 0.05])),))
    return assemble(robot, pose_3prs(robot, psi=0.4, theta=0.3, p_z=0.85))


def test_dof_layout(asm):
    # platform 6, then per limb: carriage node (6) + 5 beam nodes (6 each)
    assert asm.n_dofs == 6 + 3 * (6 + 5 * 6)
    assert asm.platform.first_dof == 0 and asm.bodies[0].key == "platform"
    expect = 6
    for b in asm.bodies[1:]:
        assert b.first_dof == expect
        expect += b.n_dofs
    assert expect == asm.n_dofs
    body = asm.body("limb2.body")
    assert body.kind == "elastic" and body.n_nodes == 5
    ls = asm.pose.limb("limb2").links[1]
    np.testing.assert_allclose(body.nodes[0], ls.p_base_start)
    np.testing.assert_allclose(body.nodes[-1], ls.p_base_end)
    assert asm.body("limb2.carriage").n_nodes == 1


def test_curvature18_nodes_have_nine_dof():
    robot = robot_3prs(n_elements=3, element="curvature-18")
    a = assemble(robot, pose_3prs(robot))
    assert a.n_dofs == 6 + 3 * (6 + 4 * 9)
    # kx = 0 at the S end (all rotations free, so no torque about the beam axis); not at the
    # R end, whose rotation about w (the beam axis) has a spring
    curv = [c for c in a.constraints if c.kind == "curvature"]
    assert sorted(c.joint for c in curv) == ["limb1.S", "limb2.S", "limb3.S"]
    b = a.body("limb1.body")
    row = a.C.toarray()[list(a.constraints).index(curv[0])]
    cols = np.flatnonzero(row)
    assert set(cols) <= set(b.curvature_dof(-1))
    axis = a.pose.limb("limb1").links[1].R_base_link[:, 0]
    np.testing.assert_allclose(row[b.curvature_dof(-1)], axis)


def test_K_M_symmetric_semidefinite(asm):
    K, M = asm.K.toarray(), asm.M.toarray()
    assert np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max()
    assert np.abs(M - M.T).max() <= 1e-12 * np.abs(M).max()
    wK = np.linalg.eigvalsh(K)
    wM = np.linalg.eigvalsh(M)
    assert wK.min() >= -1e-9 * wK.max()
    assert wM.min() >= -1e-9 * wM.max()


def _rigid_field(asm, translation=None, rotation=None, about=None):
    """A rigid displacement field of the whole model: translation t and small rotation r about
    point ``about`` (base frame) at every node; curvatures zero."""
    t = np.zeros(3) if translation is None else np.asarray(translation, float)
    r = np.zeros(3) if rotation is None else np.asarray(rotation, float)
    o = np.zeros(3) if about is None else np.asarray(about, float)
    u = np.zeros(asm.n_dofs)
    for b in asm.bodies:
        for i, x in enumerate(b.nodes):
            u[b.node_dof(i)] = np.concatenate([t + np.cross(r, x - o), r])
    return u


def test_weight_equals_mass_times_rigid_gravity_field(asm):
    # consistent mass reproduces a rigid translation exactly, so F_g = M @ (rigid field g)
    for c in range(3):
        e = np.eye(3)[c]
        np.testing.assert_allclose(asm.F_gravity_unit[:, c], asm.M @ _rigid_field(asm, e),
                                   atol=1e-12 * np.abs(asm.F_gravity_unit).max())


def test_total_mass(asm):
    robot = asm.robot
    beam = STEEL.rho * BOX.A * L_LIMB * 3
    expect = robot.platform.mass + sum(p.mass for p in robot.payloads) + 3 * 12.0 + beam
    for c in range(3):
        t = _rigid_field(asm, np.eye(3)[c])
        assert t @ asm.M @ t == pytest.approx(expect, rel=1e-12)


def test_one_mass_per_body_weight_equals_rigid_body_mass():
    """The weight load per unit gravity is the mass matrix applied to a rigid translation:
    F_gravity_unit[:, c] = M t_c for every body (one mass for gravity and inertia)."""
    for sw in (True, False):
        robot = robot_3prs(n_elements=2, self_weight=sw, carriage_mass=6.0)
        a = assemble(robot, pose_3prs(robot))
        for c in range(3):
            t = _rigid_field(a, np.eye(3)[c])
            np.testing.assert_allclose(a.F_gravity_unit[:, c] @ t, t @ a.M @ t, rtol=1e-12)
        m_limbs = 3 * STEEL.rho * BOX.A * L_LIMB if sw else 0.0
        t = _rigid_field(a, [1.0, 0, 0])
        assert t @ a.M @ t == pytest.approx(robot.platform.mass + 3 * 6.0 + m_limbs, rel=1e-12)


def test_self_weight_key_is_refused():
    from pkm_ked.errors import ModelError
    from pkm_ked.topology import load_robot

    text = (Path(__file__).resolve().parents[1] / "robots" / "sprint_z3.yaml").read_text()
    bad = text.replace("elements: 10}", "elements: 10, self_weight: false}")
    assert bad != text
    with pytest.raises(ModelError) as exc:
        load_robot(bad)
    assert "self_weight" in str(exc.value) and "rho: 0" in str(exc.value)


def test_rigid_motion_of_everything_costs_no_energy_but_violates_ground(asm):
    # springs and beams: a rigid motion of every body (ground included would be zero) has
    # zero elastic energy in the beams; only joints to the ground (P) see it
    u = _rigid_field(asm, [1e-3, -2e-3, 5e-4], [1e-3, 2e-3, -1e-3], about=[0.1, 0.2, 0.3])
    for limb in asm.limbs:
        for j in limb.joints[1:]:
            delta = j.G @ u[j.cols]
            np.testing.assert_allclose(delta, 0.0, atol=1e-15)
        # the P joint couples the carriage to the ground: delta is the rigid motion itself
        j = limb.joints[0]
        assert np.linalg.norm(j.G @ u[j.cols]) > 1e-4


def test_point_map_and_move_wrench_are_dual():
    rng = np.random.default_rng(0)
    p, q = rng.normal(size=3), rng.normal(size=3)
    A = rigid_map(p, q)
    w = rng.normal(size=6)
    np.testing.assert_allclose(move_wrench(w, p, q), A.T @ w, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(rigid_map(q, p) @ A, np.eye(6), atol=1e-14)


def test_joint_G_is_spring_frame_relative_displacement(asm):
    j = asm.joint("limb2.S")
    rng = np.random.default_rng(1)
    u = rng.normal(size=asm.n_dofs)
    cc, Ac = point_map(j.child, j.p)
    cp, Ap = point_map(j.parent, j.p)
    Delta = Ac @ u[cc] - Ap @ u[cp]
    np.testing.assert_allclose(j.G @ u[j.cols], j.T().T @ Delta, rtol=1e-13)
    # the parent of S is the beam's last node: identity map
    np.testing.assert_array_equal(cp, j.parent.node_dof(-1))
    np.testing.assert_allclose(Ap, np.eye(6))


def test_constraint_elimination_is_exact(asm):
    el = eliminate(asm.C, 6, asm.constraints)
    Z = el.Z
    assert Z.shape == (asm.n_dofs, asm.n_dofs - asm.C.shape[0])
    assert abs(asm.C @ Z).max() <= 1e-14
    assert np.linalg.matrix_rank(Z.toarray()) == Z.shape[1]
    # the platform dof stay masters (needed for condensation onto them)
    assert set(range(6)) <= set(el.masters)
    # the elimination stays inside each limb: no slave depends on another limb's dof
    for limb in asm.limbs:
        own = set(range(6)) | set(range(limb.first_dof, limb.first_dof + limb.n_dofs))
        for s in el.slaves:
            if limb.first_dof <= s < limb.first_dof + limb.n_dofs:
                deps = el.masters[Z[s].indices]
                assert set(deps) <= own


def test_dependent_rigid_constraints_are_an_error():
    # every joint rigid in all six directions: with the beam, each limb is an elastic chain
    # (fine); with the beam replaced by a rigid link, each limb alone holds the platform
    # rigidly and the second and third limbs' constraints are implied by the first's
    from pkm_ked.model.robot import RigidLink

    rig = {d: ("rigid", np.inf) for d in ("tx", "ty", "tz", "rx", "ry", "rz")}
    robot = robot_3prs(n_elements=1, R_override=rig, S_override=rig)
    pose = pose_3prs(robot)
    reduce(assemble(robot, pose))
    limbs = tuple(dataclasses.replace(l, links=(l.links[0], RigidLink(name="body", key=l.name + ".body")))
                  for l in robot.limbs)
    with pytest.raises(SolverError, match="implied by the other rigid constraints") as err:
        reduce(assemble(dataclasses.replace(robot, limbs=limbs), pose))
    assert "limb2" in str(err.value)


def test_limb_interface_stiffness_sums_to_cartesian_stiffness():
    robot = robot_3prs(n_elements=3)
    pose = pose_3prs(robot, psi=1.0, theta=0.4, p_z=0.8)
    a = assemble(robot, pose)
    total = sum(limb_interface_stiffness(l) for l in a.limbs)
    K = cartesian_stiffness(robot, pose)
    np.testing.assert_allclose(total, K, rtol=1e-9, atol=1e-9 * np.abs(K).max())


def test_limb_substructure_embeds_in_global(asm):
    K = sp.csr_matrix((asm.n_dofs, asm.n_dofs))
    for limb in asm.limbs:
        g = limb.ext_to_global
        P = sp.csr_matrix((np.ones(g.size), (g, np.arange(g.size))), shape=(asm.n_dofs, g.size))
        K = K + P @ limb.K @ P.T
    assert abs(K - asm.K).max() <= 1e-14 * abs(asm.K).max()


def test_dof_labels(asm):
    labels = asm.dof_labels()
    assert len(labels) == asm.n_dofs
    assert labels[:6] == ["platform.dx", "platform.dy", "platform.dz", "platform.rx", "platform.ry", "platform.rz"]
    b = asm.body("limb3.body")
    assert labels[b.node_dof(-1)[5]] == f"limb3.body[{b.n_nodes - 1}].rz"
