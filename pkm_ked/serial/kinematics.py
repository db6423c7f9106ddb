"""Forward kinematics of a serial chain, batched over time (leading axis n).

:func:`chain_motion` runs the forward half of the Newton-Euler recursion (Featherstone,
*Rigid Body Dynamics Algorithms*, ch. 5, written with classical accelerations): from the
mount frame's motion (a floating base: the platform's rigid motion) and the joint values,
rates and accelerations, every body frame's rotation, origin, angular velocity and
acceleration and the classical acceleration of its origin, base frame. Per joint (parent
frame values with subscript p, r = origin offset in the base frame, s = axis in the base frame):

* R: omega = omega_p + s qd; alpha = alpha_p + s qdd + omega_p x s qd;
  a = a_p + alpha_p x r + omega_p x (omega_p x r);
* P: omega, alpha unchanged; r grows by s q;
  a = a_p + alpha_p x r + omega_p x (omega_p x r) + 2 omega_p x s qd + s qdd.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.serial_chain import SerialChain

__all__ = ["FrameMotion", "ChainMotion", "chain_motion", "body_frames_platform", "offset_motion",
           "revolute_motion", "prismatic_motion", "MOUNT"]

MOUNT = "mount"


def _skew(axis) -> np.ndarray:
    return np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])


# Small fixed-size products on a long leading axis, written as one BLAS product or as
# column arithmetic: numpy's batched matmul and np.cross loop over the batch.

def mat_const(R: np.ndarray, B: np.ndarray) -> np.ndarray:
    """R @ B for R (n, 3, 3) and a constant B (3, 3)."""
    return (R.reshape(-1, 3) @ B).reshape(R.shape)


def mat_vec(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R @ v (n, 3) for R (n, 3, 3) and a constant v (3,)."""
    return R.reshape(-1, 3).dot(v).reshape(R.shape[0], 3)


def mat_vecs(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R[k] @ v[k] (n, 3) for R (n, 3, 3) and v (n, 3)."""
    return R[:, :, 0] * v[:, :1] + R[:, :, 1] * v[:, 1:2] + R[:, :, 2] * v[:, 2:]


def matT_vecs(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R[k]^T @ v[k] (n, 3)."""
    return R[:, 0, :] * v[:, :1] + R[:, 1, :] * v[:, 1:2] + R[:, 2, :] * v[:, 2:]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for (n, 3) arrays (either may be a constant (3,))."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def rotate_about(R: np.ndarray, axis: np.ndarray, q: np.ndarray) -> np.ndarray:
    """R @ Rot(axis, q) (n, 3, 3), with Rot = I + sin q K + (1 - cos q) K^2."""
    K = _skew(axis)
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    return R + s * mat_const(R, K) + (1.0 - c) * mat_const(R, K @ K)


@dataclass
class FrameMotion:
    """A frame's motion over n instants, base frame: ``R`` (n, 3, 3) frame -> base, origin
    ``p`` (n, 3) m, its velocity ``v`` and classical acceleration ``a`` (n, 3), angular
    velocity ``omega`` and acceleration ``alpha`` (n, 3)."""

    R: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray

    def point(self, r_frame: np.ndarray):
        """Position, velocity, classical acceleration (each (n, 3)) of the point with
        coordinates ``r_frame`` (3,) in this frame."""
        r = mat_vec(self.R, np.asarray(r_frame, float))
        w, al = self.omega, self.alpha
        wr = cross(w, r)
        return self.p + r, self.v + wr, self.a + cross(al, r) + cross(w, wr)


@dataclass
class ChainMotion:
    """Every frame of the chain: ``frames[name]`` for ``"mount"`` and each body; ``joint_axis``
    / ``joint_point`` the base-frame axis (n, 3) and joint-frame origin (n, 3) of each joint."""

    frames: dict
    joint_axis: dict
    joint_point: dict


# One joint of the forward recursion (the module doc's formulas), shared with the limbs of
# the parallel mechanism (pkm_ked.trajectory.rigid_motion).

_I3 = np.eye(3)


def offset_motion(R, p, v, a, w, al, R_origin, p_origin):
    """A frame fixed to a moving frame (R (n, 3, 3), p, v, a, omega w, alpha al (n, 3), base
    frame) at the offset ``p_origin`` (3,) and rotation ``R_origin`` (3, 3) given in the moving
    frame: its (R, p, v, a); its omega and alpha are the moving frame's."""
    r = mat_vec(R, p_origin)
    wr = cross(w, r)
    R_o = R if np.array_equal(R_origin, _I3) else mat_const(R, R_origin)
    return R_o, p + r, v + wr, a + cross(al, r) + cross(w, wr)


def revolute_motion(R, w, al, s, axis, q, qd, qdd):
    """The child frame of a revolute joint about ``axis`` (3,) of the frame R (n, 3, 3), ``s``
    (n, 3) that axis in the base frame, by the angles q, rates qd, accelerations qdd (n,):
    its (R, omega, alpha)."""
    sq = s * qd[:, None]
    return rotate_about(R, axis, q), w + sq, al + s * qdd[:, None] + cross(w, sq)


def prismatic_motion(p, v, a, w, al, s, q, qd, qdd):
    """The child origin of a prismatic joint sliding by q (n,) along ``s`` (n, 3, base frame)
    with rates qd and accelerations qdd, on a frame with origin p, v, a and omega w, alpha al
    (n, 3): its (p, v, a)."""
    d = s * q[:, None]
    wd = cross(w, d)
    sq = s * qd[:, None]
    return p + d, v + wd + sq, a + cross(al, d) + cross(w, wd) + 2.0 * cross(w, sq) + s * qdd[:, None]


def chain_motion(chain: SerialChain, mount: FrameMotion, q, qd, qdd) -> ChainMotion:
    """The chain's motion from the mount frame's ``mount`` and the movable joints' values,
    rates and accelerations ``q``, ``qd``, ``qdd`` (n, n_movable) (:attr:`SerialChain.joint_names`
    order)."""
    q, qd, qdd = (np.asarray(x, float) for x in (q, qd, qdd))
    frames = {MOUNT: mount}
    if chain.root_body is not None:
        frames[chain.root_body] = mount
    axes, points = {}, {}
    m = 0
    for j in chain.joints:
        par = frames[j.parent]
        w, al = par.omega, par.alpha
        Rj, pj, v, a = offset_motion(par.R, par.p, par.v, par.a, w, al, j.origin.R,
                                     np.asarray(j.origin.xyz, float))
        if j.type == "fixed":
            frames[j.child] = FrameMotion(Rj, pj, v, a, w, al)
            axes[j.name], points[j.name] = np.zeros_like(pj), pj
            continue
        s = mat_vec(Rj, j.axis)
        axes[j.name], points[j.name] = s, pj
        if j.type == "R":
            Rc, wc, alc = revolute_motion(Rj, w, al, s, j.axis, q[:, m], qd[:, m], qdd[:, m])
            frames[j.child] = FrameMotion(Rc, pj, v, a, wc, alc)
        else:  # P: the child origin slides by q along s
            pc, vc, ac = prismatic_motion(pj, v, a, w, al, s, q[:, m], qd[:, m], qdd[:, m])
            frames[j.child] = FrameMotion(Rj, pc, vc, ac, w, al)
        m += 1
    return ChainMotion(frames=frames, joint_axis=axes, joint_point=points)


def _still(n: int) -> FrameMotion:
    z = np.zeros((n, 3))
    return FrameMotion(np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), z, z, z, z, z)


def body_frames_platform(chain: SerialChain, q) -> list:
    """(R, p) of every body of ``chain.bodies`` in the platform frame at joint values ``q``
    (n_movable,): the mount placed by ``chain.mount``."""
    q = np.asarray(q, float)[None, :] if len(chain.movable) else np.zeros((1, 0))
    mount = _still(1)
    mount.R = chain.mount.R[None]
    mount.p = np.asarray(chain.mount.xyz, float)[None]
    cm = chain_motion(chain, mount, q, np.zeros_like(q), np.zeros_like(q))
    return [(cm.frames[b.name].R[0], cm.frames[b.name].p[0]) for b in chain.bodies]
