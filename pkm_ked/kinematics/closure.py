"""Loop-closure residuals and their analytic Jacobians.

For each limb, the chain end E (the closing joint's parent frame, by forward kinematics) must
meet the platform attachment frame A (platform frame times ``Limb.platform_origin``):

* position (all types): r = p_E - p_A (3 rows, m);
* U (1 row): r = (R_E a1) . (R_A a2) - a1 . a2 — the first axis, fixed in the parent, keeps
  its angle to the second, fixed in the child (perpendicular for a proper Hooke joint);
* R (2 rows): r_j = (R_E e_j) . (R_A a), e_1, e_2 perpendicular to the axis a — the axis is
  the same line seen from both sides;
* fixed (3 rows): r = log(R_E^T R_A) (rad).

Linearized, every residual block is ``G (t_E - t_A)`` with t = (v, omega) the twist of the
respective frame (v the velocity of its origin, base frame) and G = diag(I3, C): C rows are
(R_E a1) x (R_A a2) for U, (R_E e_j) x (R_A a) for R, and -J_l^-1(r) R_E^T for fixed. The
chain-end twists come from the joints' screw axes (:func:`.chain.chain_end_twists`); the
attachment twists from the pose parameterization (position rates and the Euler rate matrix).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..rotations import cross3, euler_matrix, euler_rate_matrix, hat, left_jacobian_inv, log_so3
from .chain import LimbFrames, LimbSpec, RobotSpec, chain_end_twists, limb_frames

__all__ = ["Evaluation", "platform_frame", "coords6", "evaluate", "limb_residual", "kernel_evaluation"]


def coords6(spec: RobotSpec, ind_values: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The six pose coordinates (PoseSpec.names order) from the independent values and the
    dependent part of x."""
    c = np.empty(6)
    c[list(spec.ind_index)] = ind_values
    c[list(spec.dep_index)] = x[:spec.n_dep]
    return c


def platform_frame(spec: RobotSpec, c6: np.ndarray):
    """Platform origin p (3,) m, rotation R (3, 3) platform->base and the Euler rate matrix
    E (3, 3) (omega_base = E @ angle rates) at the six coordinates ``c6``."""
    conv = spec.robot.pose_spec.convention
    return c6[:3].copy(), euler_matrix(conv, c6[3:]), euler_rate_matrix(conv, c6[3:])


@dataclass
class Evaluation:
    """Residuals and Jacobians at one point.

    ``F`` (n_res,); ``J6`` (n_res, 6) w.r.t. the six pose coordinates; ``Jtw`` (n_res, 6)
    w.r.t. the platform twist (v of the platform origin, omega; base frame); ``Jq``
    (n_res, n_joint_vars) w.r.t. the joint variables (x without the dependent coordinates);
    ``frames`` the limbs' :class:`.chain.LimbFrames`; ``p``/``R`` the platform frame.
    """

    F: np.ndarray
    J6: np.ndarray | None
    Jtw: np.ndarray | None
    Jq: np.ndarray | None
    frames: list
    p: np.ndarray
    R: np.ndarray
    #: the compiled kernel's frames stacked over the joints (limb after limb): (p_parent,
    #: p_child, R_parent, R_child, R_mid), None when evaluated here
    stacked: tuple | None = None

    def Jx(self, spec: RobotSpec) -> np.ndarray:
        """Jacobian w.r.t. the unknown vector x = [dependent coordinates, joint variables]."""
        return np.hstack([self.J6[:, list(spec.dep_index)], self.Jq])


def limb_residual(ls: LimbSpec, fr: LimbFrames, p_A: np.ndarray, R_A: np.ndarray):
    """Closure residual (n_closure,) and the orientation rows' C (n_closure - 3, 3) of one
    limb, chain end from ``fr``, attachment frame (p_A, R_A)."""
    js = ls.closing
    R_E = fr.R_end
    r_pos = fr.p_end - p_A
    if js.type == "S":
        return r_pos, _NO_ROWS
    if js.type == "U":
        u, w = R_E @ js.axis, R_A @ js.axis2
        r = np.array([u @ w - js.axis @ js.axis2])
        return np.concatenate([r_pos, r]), cross3(u, w)[None, :]
    if js.type == "R":
        w = R_A @ js.axis
        E = ls.E_perp @ R_E.T  # rows R_E e_j
        C = np.array([cross3(E[0], w), cross3(E[1], w)])
        return np.concatenate([r_pos, E @ w]), C
    rv = log_so3(R_E.T @ R_A)
    return np.concatenate([r_pos, rv]), -left_jacobian_inv(rv) @ R_E.T


_NO_ROWS = np.zeros((0, 3))
_I3 = np.eye(3)


def evaluate(spec: RobotSpec, c6: np.ndarray, q_all: np.ndarray, jac: bool = True) -> Evaluation:
    """Residuals (and Jacobians if ``jac``) at pose coordinates ``c6`` (6,) and joint
    variables ``q_all`` (all limbs, in x order without the dependent coordinates)."""
    p, R, E = platform_frame(spec, c6)
    F = np.empty(spec.n_res)
    n_q = spec.n_x - spec.n_dep
    J6 = np.zeros((spec.n_res, 6)) if jac else None
    Jtw = np.zeros((spec.n_res, 6)) if jac else None
    Jq = np.zeros((spec.n_res, n_q)) if jac else None
    frames = []
    for ls in spec.limbs:
        q0 = ls.x_offset - spec.n_dep
        q = q_all[q0:q0 + ls.n_vars]
        fr = limb_frames(ls, q)
        frames.append(fr)
        R_A = R @ ls.R_po
        r_arm = R @ ls.p_po
        res, C = limb_residual(ls, fr, p + r_arm, R_A)
        r0, r3, r1 = ls.r_offset, ls.r_offset + 3, ls.r_offset + ls.n_closure
        F[r0:r1] = res
        if not jac:
            continue
        T = chain_end_twists(ls, fr, q)
        Jq[r0:r3, q0:q0 + ls.n_vars] = T[:3]
        # residual rate per platform twist (v of the platform origin, omega):
        # position rows -(v + omega x r_arm), orientation rows -C omega
        H = hat(r_arm)
        Jtw[r0:r3, :3] = -_I3
        Jtw[r0:r3, 3:] = H
        J6[r0:r3, :3] = -_I3
        J6[r0:r3, 3:] = H @ E
        if r1 > r3:
            Jq[r3:r1, q0:q0 + ls.n_vars] = C @ T[3:]
            Jtw[r3:r1, 3:] = -C
            J6[r3:r1, 3:] = -C @ E
    return Evaluation(F=F, J6=J6, Jtw=Jtw, Jq=Jq, frames=frames, p=p, R=R)


def kernel_evaluation(spec: RobotSpec, kf, n: int = 0, J: np.ndarray | None = None,
                      with_frames: bool = True) -> Evaluation:
    """The :class:`Evaluation` of pose ``n`` of the compiled kernel's frames ``kf``
    (:class:`.kernel.KernelFrames`: the limbs' frames, platform frame and residuals, the
    same quantities as :func:`evaluate`'s to round-off) without re-evaluating the chains;
    with the kernel's Jacobian ``J`` (n_res, n_x) w.r.t. x also ``Jq`` and the twist and
    coordinate Jacobians ``Jtw``, ``J6`` (the attachment side, as :func:`evaluate`).
    ``with_frames`` False leaves ``frames`` empty (the Jacobians alone)."""
    from .kernel import kernel_spec

    ranges = kernel_spec(spec).joint_range
    frames = []
    if with_frames:
        for a, b in ranges:
            frames.append(LimbFrames(list(kf.p_parent[n, a:b]), list(kf.p_child[n, a:b]),
                                     list(kf.R_parent[n, a:b]), list(kf.R_child[n, a:b]), list(kf.R_mid[n, a:b])))
    p, R = kf.coords[n, :3].copy(), kf.R[n].copy()
    stacked = (kf.p_parent[n], kf.p_child[n], kf.R_parent[n], kf.R_child[n], kf.R_mid[n])
    if J is None:
        return Evaluation(F=kf.F[n].copy(), J6=None, Jtw=None, Jq=None, frames=frames, p=p, R=R, stacked=stacked)
    Jtw = np.zeros((spec.n_res, 6))
    for ls, (a, b) in zip(spec.limbs, ranges):
        r0, r3, r1 = ls.r_offset, ls.r_offset + 3, ls.r_offset + ls.n_closure
        r_arm = R @ ls.p_po
        Jtw[r0:r3, :3] = -_I3
        Jtw[r0:r3, 3:] = hat(r_arm)
        if r1 > r3:  # the chain end's frame: the closing joint's parent frame
            end = LimbFrames([kf.p_parent[n, b - 1]], [], [kf.R_parent[n, b - 1]], [], [])
            Jtw[r3:r1, 3:] = -limb_residual(ls, end, p + r_arm, R @ ls.R_po)[1]
    J6 = np.empty((spec.n_res, 6))
    J6[:, :3] = Jtw[:, :3]
    J6[:, 3:] = Jtw[:, 3:] @ euler_rate_matrix(spec.robot.pose_spec.convention, kf.coords[n, 3:])
    return Evaluation(F=kf.F[n].copy(), J6=J6, Jtw=Jtw, Jq=np.array(J[:, spec.n_dep:]), frames=frames, p=p, R=R,
                      stacked=stacked)
