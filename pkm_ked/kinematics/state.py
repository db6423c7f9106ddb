"""Building the :class:`~pkm_ked.model.pose.Pose` state from a converged solution.

Per joint (:class:`~pkm_ked.model.pose.JointState`): the centre (child-frame origin), parent and
child frames, the spring frames (``Joint.spring_frames``, chosen by
:func:`.spring_frames.spring_rotations`; by default the child frame, a U joint's
intermediate frame, after the first rotation) and q. The closing joint's parent frame is the
chain end, its child frame the platform attachment frame; its q is S: the rotation vector of
child relative to parent; U: (q1, q2) with R_parent^T R_child = Rot(a1, q1) Rot(a2, q2); R:
the angle about the axis; fixed: ().

Per link (:class:`~pkm_ked.model.pose.LinkState`): from the centre of the joint before to the
centre of the joint after it — except that a link ending at a P joint ends at that joint's
frame origin (its parent side), so that the stroke q is the gap between the link before and
the P joint's centre (the moving body's point): a cylinder and its rod keep their lengths.
A *telescopic* P joint's centre is its frame origin, the gland (:mod:`.telescopic`): the rod
link starts there, so its free length follows the stroke, and a pose outside the stroke
raises KinematicsError (code ``"stroke"``). Elastic: element frame x along the beam; y the start joint's
child-frame x (or ``ElasticLink.y_axis`` in that frame) made orthogonal to x, or the child
frame's y where that x is nearly parallel to the beam; z = x cross y. Rigid: the start
joint's child frame.

Limb frame ``R_base_limb``: the child frame of ``Limb.frame_joint`` (a joint name), else of
the first R joint, else of the first joint (:func:`.spring_frames.limb_frame_index`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import KinematicsError, ModelError
from ..model.robot import ElasticLink
from ..model.pose import JointState, LimbState, LinkState
from ..rotations import cross3, log_so3, rot_axis, signed_angle
from .chain import JointSpec, LimbFrames, LimbSpec
from .spring_frames import limb_frame_index, spring_rotations
from .telescopic import stroke_violation, telescopic_joints

__all__ = ["limb_state", "element_frame", "closing_q", "PARALLEL_SIN"]

#: |sin| of the angle between the reference axis and the beam below which the element
#: frame's y falls back to the start joint's child-frame y
PARALLEL_SIN = 1e-6


_X = np.array([1.0, 0.0, 0.0])


def _norm(v: np.ndarray) -> float:
    """|v| of a 3-vector (np.linalg.norm's value: the square root of v . v)."""
    return math.sqrt(float(v @ v))


def element_frame(p_start: np.ndarray, p_end: np.ndarray, R_child_start: np.ndarray,
                  y_axis: np.ndarray | None = None) -> np.ndarray:
    """Element frame (3, 3) (columns x, y, z; base frame) of a straight beam from ``p_start``
    to ``p_end`` whose start joint's child frame is ``R_child_start``."""
    x = p_end - p_start
    L = _norm(x)
    if L < 1e-12:
        return R_child_start.copy()
    x = x / L
    ref = R_child_start @ (np.asarray(y_axis, float) if y_axis is not None else _X)
    ref = ref / _norm(ref)
    if _norm(cross3(ref, x)) < PARALLEL_SIN:
        ref = R_child_start[:, 1]
    y = ref - (ref @ x) * x
    y /= _norm(y)
    R = np.empty((3, 3))
    R[:, 0], R[:, 1], R[:, 2] = x, y, cross3(x, y)
    return R


def closing_q(js: JointSpec, R_parent: np.ndarray, R_child: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint variables of a closing joint and its intermediate frame (U) from its frames."""
    M = R_parent.T @ R_child
    if js.type == "S":
        return log_so3(M), R_child
    if js.type == "U":
        a1, a2 = js.axis, js.axis2
        q1 = signed_angle(a1, a2, M @ a2)
        q2 = -signed_angle(a2, a1, M.T @ a1)
        return np.array([q1, q2]), R_parent @ rot_axis(a1, q1)
    if js.type == "R":
        e = np.cross(js.axis, np.eye(3)[int(np.argmin(np.abs(js.axis)))])
        e /= np.linalg.norm(e)
        return np.array([signed_angle(js.axis, e, M @ e)]), R_child
    return np.zeros(0), R_child


def _wrap_q(js: JointSpec, q: np.ndarray) -> np.ndarray:
    if js.type in ("R", "U"):
        return (q + np.pi) % (2.0 * np.pi) - np.pi
    return q.copy()


def _joint_states(ls: LimbSpec, fr: LimbFrames, q: np.ndarray, p_A, R_A):
    qs = []
    for k, js in enumerate(ls.joints):
        if js.closing:
            qj, R_mid = closing_q(js, fr.R_parent[k], R_A)
            fr.R_child[k], fr.R_mid[k], fr.p_child[k] = R_A, R_mid, p_A
        else:
            qj = _wrap_q(js, q[js.offset:js.offset + js.n_vars])
        qs.append(qj)
    R_limb = fr.R_child[limb_frame_index(ls.limb)]
    out = []
    for k, js in enumerate(ls.joints):
        p = fr.p_parent[k] if js.joint.telescopic is not None else fr.p_child[k]  # the gland
        R_t, R_r = spring_rotations(js.joint, fr.R_parent[k], fr.R_child[k], fr.R_mid[k], R_limb)
        out.append(JointState(key=js.joint.key, type=js.type, p_base=np.array(p),
                              R_base_parent=np.array(fr.R_parent[k]),
                              R_base_child=np.array(fr.R_child[k]), R_base_spring=np.array(R_t),
                              R_base_spring_rot=np.array(R_r), q=np.asarray(qs[k], float)))
    return tuple(out)


def _link_states(ls: LimbSpec, fr: LimbFrames, joints: tuple[JointState, ...]):
    """Link k runs from joint k's centre (its child-frame origin) to joint k+1's frame origin
    (its parent side); the two differ only at a P joint, whose stroke is the gap between the
    link before it and its centre (bridged by the joint itself)."""
    out = []
    for k, link in enumerate(ls.limb.links):
        a = joints[k]
        start = a.p_base.copy()
        end = joints[k + 1].p_base.copy() if k + 1 == len(ls.joints) - 1 else np.array(fr.p_parent[k + 1])
        if isinstance(link, ElasticLink):
            R = element_frame(start, end, a.R_base_child, link.y_axis)
        else:
            R = a.R_base_child.copy()
        out.append(LinkState(key=link.key, p_base_start=start, p_base_end=end, R_base_link=R))
    return tuple(out)


def _limb_frame(ls: LimbSpec, joints: tuple[JointState, ...]) -> np.ndarray:
    names = [js.joint.name for js in ls.joints]
    fj = ls.limb.frame_joint
    if fj is not None and fj not in names:
        raise ModelError(f"limb {ls.name!r}: frame_joint {fj!r} is not one of its joints {names}",
                         path=f"limbs[{ls.index}].frame_joint", expected=f"one of {names}", got=fj)
    return joints[limb_frame_index(ls.limb)].R_base_child.copy()


def limb_state(ls: LimbSpec, fr: LimbFrames, q: np.ndarray, p_A: np.ndarray,
               R_A: np.ndarray, check_stroke: bool = True) -> LimbState:
    """The :class:`LimbState` of a solved limb (joint variables ``q`` (n_vars,), frames
    ``fr``, attachment frame ``p_A``, ``R_A``); KinematicsError (code ``"stroke"``) for a
    telescopic joint outside its stroke when ``check_stroke``."""
    joints = _joint_states(ls, fr, q, p_A, R_A)
    links = _link_states(ls, fr, joints)
    for k in telescopic_joints(ls.limb) if check_stroke else ():
        why = stroke_violation(ls.limb.joints[k], links[k].length, links[k - 1].length)
        if why:
            raise KinematicsError(why, limb=ls.name, joint=ls.limb.joints[k].key, code="stroke",
                                  constraint="0 < s <= rod_length, rod_length - s <= cylinder length",
                                  hint="keep the pose inside the legs' strokes")
    return LimbState(name=ls.name, joints=joints, links=links, R_base_limb=_limb_frame(ls, joints))
