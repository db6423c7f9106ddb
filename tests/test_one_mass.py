"""One mass per body: gravity, the mass matrix and the exported URDF count the same masses.

* The rigid-body part of the assembled mass matrix, T^T M T with T the rigid motion of every
  node (platform, limb links, the telescopic rods' inner parts) about the base origin, equals
  the spatial inertia of the exported URDF summed by Pinocchio (``pin.buildModelFromUrdf``,
  every joint's inertia placed by forward kinematics at the exported joint values): total
  mass, centre of mass and inertia, to 1e-12 relative.
* The static gravity reactions of the actuators equal the actuator forces that Pinocchio's
  generalized gravity of the exported spanning tree needs, by the principle of virtual work:
  g(q) = S_a^T f_a + J_c^T lambda, with S_a selecting the actuated tree joints and J_c the
  cut joints' closure Jacobian (the position of each cut S joint's limb-side frame minus its
  platform-side frame, ``pin.getFrameJacobian`` LOCAL_WORLD_ALIGNED), solved for (f_a,
  lambda). The library's actuator force is its reaction at the actuated joint along the
  joint axis (the parent on the child). The mechanisms here have as many actuators as degrees
  of freedom, so the actuator forces follow from equilibrium alone, whatever the stiffness:
  the elastic solution equals the rigid (massless-stiffness limit) one to round-off; the
  test checks it at the file's stiffness and with every spring 1000 times stiffer, to 1e-9
  relative. Our own virtual-work mapping on the URDF only (the closures sidecar is not read).

pin (Pinocchio) is a test extra: these tests skip without it, except on CI (env var CI set).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from peers import require

import pkm_ked as pk
from pkm_ked.assembly import assemble
from pkm_ked.export import export_urdf
from pkm_ked.export.closures import read_joint_values
from pkm_ked.model.robot import SpringSet

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
CASES = {
    "sprint_z3": ("sprint_z3.yaml", [dict(psi=0.8, theta=0.3, p_z=0.86), dict(psi=2.5, theta=0.6, p_z=0.8),
                                     dict(psi=4.0, theta=0.1, p_z=0.95)]),
    "hexapod": ("hexapod_6ups.yaml", [dict(x=0.02, y=-0.015, z=0.82, a=math.radians(2), b=math.radians(-1.5),
                                           c=math.radians(2.5)),
                                      dict(x=-0.03, y=0.03, z=0.77, a=math.radians(-3), b=math.radians(3))]),
}


@pytest.fixture(scope="module")
def pin():
    return require("pinocchio")


def _hat(p):
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def rigid_modes(asm, origin) -> np.ndarray:
    """T (n, 6): every node's displacement (translation, small rotation; curvature dof 0) for
    a rigid twist [v at ``origin``, omega], base frame."""
    T = np.zeros((asm.n_dofs, 6))
    for b in asm.bodies:
        for i in range(b.n_nodes):
            d = b.node_dof(i)
            T[d[:3], :3] = np.eye(3)
            T[d[:3], 3:] = -_hat(b.nodes[i] - origin)
            T[d[3:6], 3:] = np.eye(3)
    return T


def _urdf(pin, robot, pose, tmp_path):
    ex = export_urdf(robot, pose, tmp_path / "robot.urdf")
    model = pin.buildModelFromUrdf(str(tmp_path / "robot.urdf"))
    model.gravity.linear = np.asarray(robot.gravity, float)
    data = model.createData()
    values = read_joint_values(ex.joint_values)
    q = pin.neutral(model)
    for jid in range(1, model.njoints):
        q[model.joints[jid].idx_q] = values[model.names[jid]]
    return ex, model, data, q


@pytest.mark.parametrize("name", sorted(CASES))
def test_urdf_inertia_equals_the_mass_matrix(pin, name, tmp_path):
    robot = pk.load_robot(ROBOTS / CASES[name][0])
    for i, coords in enumerate(CASES[name][1]):
        pose = robot.pose(**coords)
        asm = assemble(robot, pose)
        T = rigid_modes(asm, np.zeros(3))
        M_rb = T.T @ asm.M.toarray() @ T
        _, model, data, q = _urdf(pin, robot, pose, tmp_path / str(i))
        pin.forwardKinematics(model, data, q)
        Y = model.inertias[0]
        for jid in range(1, model.njoints):
            Y = Y + data.oMi[jid].act(model.inertias[jid])
        m = M_rb[0, 0]
        c = np.array([M_rb[5, 1], M_rb[3, 2], M_rb[4, 0]]) / m   # m hat(c) block
        I_c = M_rb[3:, 3:] + m * _hat(c) @ _hat(c)               # about the centre of mass
        rel_m = abs(m - Y.mass) / Y.mass
        rel_c = float(np.linalg.norm(c - Y.lever)) / float(np.linalg.norm(Y.lever))
        rel_I = float(np.max(np.abs(I_c - Y.inertia)) / np.max(np.abs(Y.inertia)))
        rel_6 = float(np.max(np.abs(M_rb - Y.matrix())) / np.max(np.abs(Y.matrix())))
        print(f"{name} pose {i}: mass {m:.6f} kg (URDF {Y.mass:.6f}), rel {rel_m:.1e}; CoM rel {rel_c:.1e}; "
              f"inertia about CoM rel {rel_I:.1e}; 6x6 rel {rel_6:.1e}")
        assert rel_m <= 1e-12 and rel_c <= 1e-12 and rel_I <= 1e-12 and rel_6 <= 1e-12
        # gravity counts the same mass: the weight's resultant is m g at the centre of mass
        F = asm.F_gravity
        W = T.T @ F
        np.testing.assert_allclose(W[:3], m * robot.gravity, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(W[3:], np.cross(c, m * robot.gravity), rtol=1e-10, atol=1e-9)


def stiffer(robot, factor: float):
    """Every joint spring ``factor`` times stiffer (the rigid limit is approached)."""
    limbs = []
    for limb in robot.limbs:
        joints = [dataclasses.replace(j, springs=SpringSet(status=j.springs.status,
                                                           stiffness=j.springs.stiffness * factor))
                  for j in limb.joints]
        limbs.append(dataclasses.replace(limb, joints=tuple(joints)))
    return dataclasses.replace(robot, limbs=tuple(limbs))


def virtual_work_actuator_forces(pin, ex, model, data, q) -> dict[str, float]:
    """Actuator forces (N or N*m, by tree joint name) from g(q) = S_a^T f + J_c^T lambda."""
    tau_g = pin.computeGeneralizedGravity(model, data, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    rows = []
    for cut in ex.tree.cuts:
        assert cut.type == "S", "these robots close their cut loops with spherical joints"
        Ja = pin.getFrameJacobian(model, data, model.getFrameId(cut.limb_frame), pin.LOCAL_WORLD_ALIGNED)
        Jb = pin.getFrameJacobian(model, data, model.getFrameId(cut.platform_frame), pin.LOCAL_WORLD_ALIGNED)
        rows.append((Ja - Jb)[:3])
    Jc = np.vstack(rows)
    act = ex.tree.actuated
    S = np.zeros((len(act), model.nv))
    for k, name in enumerate(act):
        S[k, model.joints[model.getJointId(name)].idx_v] = 1.0
    A = np.hstack([S.T, Jc.T])
    assert np.linalg.matrix_rank(A) == A.shape[1] == A.shape[0]
    sol = np.linalg.solve(A, tau_g)
    return dict(zip(act, sol[:len(act)]))


@pytest.mark.parametrize("name", sorted(CASES))
def test_gravity_reactions_equal_pinocchio_virtual_work(pin, name, tmp_path):
    base = pk.load_robot(ROBOTS / CASES[name][0])
    for i, coords in enumerate(CASES[name][1]):
        pose = base.pose(**coords)
        ex, model, data, q = _urdf(pin, base, pose, tmp_path / str(i))
        f_pin = virtual_work_actuator_forces(pin, ex, model, data, q)
        for factor in (1.0, 1e3):
            robot = stiffer(base, factor)
            res = pk.solve_static(robot, robot.pose(**coords), gravity=True)
            worst = 0.0
            scale = max(abs(v) for v in f_pin.values())
            for key, f in f_pin.items():
                limb = key.split(".")[0]
                joint = next(j for j in robot.limb(limb).joints if j.key == key)
                js = pose.joint(key)
                axis = js.R_base_parent @ joint.axis
                f_lib = float(res.reactions[key].force @ axis) if joint.type == "P" else \
                    float(res.reactions[key].moment @ axis)
                worst = max(worst, abs(f_lib - f) / scale)
            print(f"{name} pose {i} springs x{factor:g}: actuator forces "
                  f"{np.round(list(f_pin.values()), 3)} N; max |library - Pinocchio| / max |f| = {worst:.1e}")
            assert worst <= 1e-9
