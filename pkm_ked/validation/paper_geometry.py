"""The Sprint Z3 paper's own kinematics, Eqs. (1)-(5), written independently of the library.

Used to cross-check the library's kinematics (the loop closure of the robot file must give
the paper's parasitic motion, Eq. (4)) and to audit the tables with geometry that does not
depend on the library's pose solver.

Eq. (1): R_0 = Rz(psi) Rx(theta) Rz(phi); Eq. (2)-(3): B_i = R_0 b_i + p = a_i + d_i n + l s_i
with b_i = r_p (cos beta_i, sin beta_i, 0), a_i = r_b (cos beta_i, sin beta_i, 0), n = z,
beta_i = 2 pi (i - 1) / 3; Eq. (4): p_x = r_p (1 - cos theta) cos(2 psi) / 2,
p_y = -r_p (1 - cos theta) sin(2 psi) / 2, phi = -psi; Eq. (5): |C_i B_i| = l.
Limb frame: u_i along the revolute axis (tangential, (-sin beta_i, cos beta_i, 0)), w_i from
C_i to B_i, v_i = w_i x u_i.
"""

from __future__ import annotations

import numpy as np

from ..model.pose import JointState, LimbState, Pose

__all__ = ["SprintZ3Geometry", "PAPER", "paper_platform", "paper_pose"]


class SprintZ3Geometry:
    def __init__(self, r_p: float = 0.250, r_b: float = 0.350, l: float = 0.550):
        self.r_p, self.r_b, self.l = r_p, r_b, l


PAPER = SprintZ3Geometry()


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def paper_platform(psi: float, theta: float, p_z: float, geo: SprintZ3Geometry = PAPER):
    """(p (3,), R_0 (3, 3), phi) from Eqs. (1) and (4)."""
    phi = -psi
    p = np.array([0.5 * geo.r_p * (1 - np.cos(theta)) * np.cos(2 * psi),
                  -0.5 * geo.r_p * (1 - np.cos(theta)) * np.sin(2 * psi), p_z])
    R0 = _rz(psi) @ _rx(theta) @ _rz(phi)
    return p, R0, phi


def paper_pose(psi: float = 0.0, theta: float = 0.0, p_z: float = 0.875, *,
               branch: str = "lower", geo: SprintZ3Geometry = PAPER) -> Pose:
    """A :class:`~pkm_ked.model.pose.Pose` from the paper's equations (joints P at A_i, R at C_i,
    S at B_i; keys ``limb<i>.P|R|S``). ``branch``: ``"lower"`` (carriage between the base plane
    and the platform) or ``"upper"`` (beyond it)."""
    p, R0, phi = paper_platform(psi, theta, p_z, geo)
    limbs = []
    for i in range(3):
        beta = 2 * np.pi * i / 3
        e = np.array([np.cos(beta), np.sin(beta), 0.0])
        B = R0 @ (geo.r_p * e) + p
        a = geo.r_b * e
        horiz = B[:2] - a[:2]
        h2 = geo.l**2 - horiz @ horiz
        if h2 < 0:
            raise ValueError(f"limb {i + 1}: |C_i B_i| = l has no real solution")
        h = np.sqrt(h2)
        d = B[2] - h if branch == "lower" else B[2] + h
        C = a + d * np.array([0.0, 0.0, 1.0])
        u = np.array([-np.sin(beta), np.cos(beta), 0.0])
        w = (B - C) / geo.l
        # the revolute constraint keeps B_i in the limb plane, so w is orthogonal to u
        w = w - (w @ u) * u
        w /= np.linalg.norm(w)
        v = np.cross(w, u)
        R_limb = np.column_stack([u, v, w])
        name = f"limb{i + 1}"
        joints = (
            JointState(key=f"{name}.P", type="P", p_base=a, R_base_parent=_rz(beta), R_base_child=_rz(beta),
                       R_base_spring=_rz(beta), q=np.array([d])),
            JointState(key=f"{name}.R", type="R", p_base=C, R_base_parent=R_limb, R_base_child=R_limb,
                       R_base_spring=R_limb, q=np.array([0.0])),
            JointState(key=f"{name}.S", type="S", p_base=B, R_base_parent=R_limb, R_base_child=R0,
                       R_base_spring=R_limb, q=np.zeros(3)),
        )
        limbs.append(LimbState(name=name, joints=joints, links=(), R_base_limb=R_limb))
    return Pose(robot_name="Sprint Z3 (paper equations)", coords={"p_x": p[0], "p_y": p[1], "p_z": p[2],
                "psi": psi, "theta": theta, "phi": phi}, independent={"psi": psi, "theta": theta, "p_z": p_z},
                p_base_platform=p, R_base_platform=R0, p_base_reference=p, limbs=tuple(limbs),
                branch=branch)
