"""Joint limits over a chunk of solved poses (status ``joint_limit``).

The joint variables come from the batched loop closure (``BatchPoses.x``, and the frames of
every limb from the compiled kernel, ``BatchPoses.frames``); a closing joint's from its parent frame (the chain end) and the platform
attachment frame, as :func:`pkm_ked.kinematics.state.closing_q` does for one pose. The limits
themselves are checked by :func:`pkm_ked.kinematics.limits.limit_masks`, the same code as the
single-pose check.
"""

from __future__ import annotations

import numpy as np

from ...kinematics.limits import has_limits, limit_masks
from ...kinematics.kernel import frames, kernel_spec

__all__ = ["mark_joint_limits"]


def _signed_angle(axis: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Batched :func:`pkm_ked.rotations.signed_angle`: ``u`` (3,), ``v`` (N, 3)."""
    u_p = u - (u @ axis) * axis
    v_p = v - (v @ axis)[:, None] * axis
    return np.arctan2(np.cross(u_p, v_p) @ axis, v_p @ u_p)


def _values(bp) -> dict:
    """{(limb index, joint index): (q (N, n_vars), R_rel (N, 3, 3) or None)} of the joints with
    limits; R_rel = R_parent^T R_child where a check reads it (a cone angle of a joint other
    than a U; a closing joint's angles), else None."""
    spec = bp.spec
    N = bp.n
    ks = kernel_spec(spec)
    fr = bp.frames
    if fr is None:
        fr = frames(ks, bp.coords[:, list(spec.ind_index)], bp.x)
    out = {}
    for li, ls in enumerate(spec.limbs):
        if not any(js.joint.limits or js.joint.cone is not None for js in ls.joints):
            continue
        q = bp.x[:, ls.x_offset:ls.x_offset + ls.n_vars]
        pp, pc, Rp, Rc, Rm = fr.limb(ks, li)
        for k, js in enumerate(ls.joints):
            j = js.joint
            if not j.limits and j.cone is None:
                continue
            if js.closing:
                # the kernel's limb frames hold the platform attachment frame (R_P R_po)
                R_child = Rc[k] if getattr(fr, "limb_frames", False) else bp.R_platform @ ls.R_po
                M = np.swapaxes(Rp[k], -1, -2) @ R_child
                if js.type == "U":
                    a1, a2 = js.axis, js.axis2
                    qj = np.stack([_signed_angle(a1, a2, M @ a2),
                                   -_signed_angle(a2, a1, np.swapaxes(M, -1, -2) @ a1)], axis=1)
                elif js.type == "R":
                    e = np.cross(js.axis, np.eye(3)[int(np.argmin(np.abs(js.axis)))])
                    e /= np.linalg.norm(e)
                    qj = _signed_angle(js.axis, e, M @ e)[:, None]
                else:
                    qj = np.zeros((N, 0))
            else:
                qj = q[:, js.offset:js.offset + js.n_vars]
                M = np.swapaxes(Rp[k], -1, -2) @ Rc[k] if j.cone is not None and js.type != "U" else None
            out[(li, k)] = (qj, M)
    return out


def mark_joint_limits(plan, bp, status: np.ndarray, messages: dict, code: int) -> np.ndarray:
    """Set ``status`` to ``code`` (``joint_limit``) where a pose with status 0 is outside a
    joint limit, add the limb and joint to ``messages``; returns ``limit_joint`` (N,) int16,
    the index into ``plan.joint_keys`` of the first violated joint (-1 where none)."""
    first = np.full(bp.n, -1, np.int16)
    robot = plan.robot
    if not getattr(plan, "check_limits", True) or not has_limits(robot):
        return first
    ok = status == 0
    if not ok.any():
        return first
    bad, joint, msgs = limit_masks(robot, _values(bp))
    hit = bad & ok
    status[hit] = code
    first[hit] = joint[hit]
    for i in np.flatnonzero(hit):
        messages[int(i)] = "pose outside a joint limit: " + msgs[int(i)]
    return first
