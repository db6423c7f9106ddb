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
from dataclasses import dataclass

import numpy as np

from ..errors import KinematicsError, ModelError
from ..model.robot import ElasticLink
from ..model.pose import JointState, LimbState, LinkState, _made
from ..rotations import cross3, log_so3, rot_axis, signed_angle
from .chain import JointSpec
from .spring_frames import limb_frame_index, spring_rotations
from .telescopic import stroke_violation, telescopic_joints

__all__ = ["limb_states", "PoseArrays", "pose_arrays", "element_frame", "closing_q", "PARALLEL_SIN"]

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


@dataclass(frozen=True)
class PoseArrays:
    """A pose's joint and link states stacked, limb after limb (read-only; the states' fields
    are views of these where the pose was built by :func:`limb_states`): joint centres ``P``
    (nj, 3), frames ``R_parent``, ``R_child``, ``R_t`` (translational springs), ``R_r``
    (rotational springs) (nj, 3, 3); links' ``start``, ``end`` (nl, 3), ``R_link``
    (nl, 3, 3); limb frames ``R_limb`` (n_limbs, 3, 3); per limb its ``names`` and
    ``joint_range``, ``link_range`` [start, stop)."""

    names: tuple
    P: np.ndarray
    R_parent: np.ndarray
    R_child: np.ndarray
    R_t: np.ndarray
    R_r: np.ndarray
    start: np.ndarray
    end: np.ndarray
    R_link: np.ndarray
    R_limb: np.ndarray
    joint_range: tuple
    link_range: tuple
    #: the solve's unknowns (n_x,) and the closing joints' global indices (None: gathered
    #: from a pose's states)
    x: np.ndarray | None = None
    closing: tuple | None = None


@dataclass(frozen=True)
class _StatePlan:
    """The pose-independent part of :func:`limb_states` for one compiled robot (joints and
    links flattened limb after limb)."""

    joint_range: tuple
    link_range: tuple
    gland: np.ndarray        # (nj,) telescopic P joints: the centre is the frame origin
    limb_of: np.ndarray      # (nj,) each joint's limb
    frame_joint: np.ndarray  # (n_limbs,) the limb frame's joint (global index)
    closing: tuple           # global index of each limb's closing joint
    chain_vars: tuple        # (global joint index, (offset in x, n)) of the chain joints
    wrapped: np.ndarray      # indices in x of the R and U joints' variables
    link_start: np.ndarray   # (nl,) joint whose centre a link starts at
    link_end: np.ndarray     # (nl,) joint at whose centre (or frame origin) it ends
    end_centre: np.ndarray   # (nl,) the link ends at that joint's centre (else its frame origin)
    elastic: tuple           # (link index, y_axis) of the elastic links
    rigid: np.ndarray        # (nl,) bool
    telescopic: tuple        # (limb, joint index in limb, global joint index)


def _state_plan(spec) -> _StatePlan:
    jr, lr, gland, limb_of, fj, closing, chain_vars, wrapped = [], [], [], [], [], [], [], []
    l_start, l_end, centre, elastic, rigid, tele = [], [], [], [], [], []
    j0 = n0 = 0
    for li, ls in enumerate(spec.limbs):
        names = [js.joint.name for js in ls.joints]
        f = ls.limb.frame_joint
        if f is not None and f not in names:
            raise ModelError(f"limb {ls.name!r}: frame_joint {f!r} is not one of its joints {names}",
                             path=f"limbs[{ls.index}].frame_joint", expected=f"one of {names}", got=f)
        jr.append((j0, j0 + len(ls.joints)))
        fj.append(j0 + limb_frame_index(ls.limb))
        for k, js in enumerate(ls.joints):
            gland.append(js.joint.telescopic is not None)
            limb_of.append(li)
            if js.closing:
                closing.append(j0 + k)
            else:
                o = ls.x_offset + js.offset
                chain_vars.append((j0 + k, (o, js.n_vars)))
                if js.type in ("R", "U"):
                    wrapped += range(o, o + js.n_vars)
        links = ls.limb.links
        lr.append((n0, n0 + len(links)))
        for k, link in enumerate(links):
            l_start.append(j0 + k)
            l_end.append(j0 + k + 1)
            centre.append(k + 1 == len(ls.joints) - 1)
            if isinstance(link, ElasticLink):
                elastic.append((n0 + k, link.y_axis))
            rigid.append(not isinstance(link, ElasticLink))
        tele += [(li, k, j0 + k) for k in telescopic_joints(ls.limb)]
        j0 += len(ls.joints)
        n0 += len(links)
    return _StatePlan(joint_range=tuple(jr), link_range=tuple(lr), gland=np.array(gland, bool),
                      limb_of=np.array(limb_of, int),
                      frame_joint=np.array(fj, int), closing=tuple(closing), chain_vars=tuple(chain_vars),
                      wrapped=np.array(wrapped, int),
                      link_start=np.array(l_start, int), link_end=np.array(l_end, int),
                      end_centre=np.array(centre, bool), elastic=tuple(elastic), rigid=np.array(rigid, bool),
                      telescopic=tuple(tele))


_STATE_PLANS: dict = {}


def limb_states(spec, x: np.ndarray, frames, p: np.ndarray, R: np.ndarray,
                check_stroke: bool = True) -> tuple[tuple, PoseArrays]:
    """Every limb's :class:`LimbState` at the solution
    ``x`` (n_x,) with the limbs' chain frames ``frames`` (stacked (Pp, Pc, Rp, Rc, Rm) over
    the joints, limb after limb, as the compiled kernel gives them, or a list of
    :class:`.chain.LimbFrames`) and the platform frame ``p``, ``R``; built on stacked arrays
    (returned too: the states' arrays are views of them). KinematicsError (code
    ``"stroke"``) for a telescopic joint outside its stroke when ``check_stroke``."""
    from .chain import cached_per_object

    plan = cached_per_object(_STATE_PLANS, spec, _state_plan)
    if isinstance(frames, tuple):
        Pp, Pc, Rp, Rc, Rm = (np.array(a, float) for a in frames)
    else:
        Pp, Pc, Rp, Rc, Rm = (np.array([a for fr in frames for a in getattr(fr, f)], float)
                              for f in ("p_parent", "p_child", "R_parent", "R_child", "R_mid"))
    nj = Pp.shape[0]
    qs = [None] * nj
    # the closing joints: child frame the attachment frame, variables from the frames
    for ls, j in zip(spec.limbs, plan.closing):
        R_A, p_A = R @ ls.R_po, p + R @ ls.p_po
        qj, R_mid = closing_q(ls.closing, Rp[j], R_A)
        Rc[j], Rm[j], Pc[j] = R_A, R_mid, p_A
        qs[j] = np.asarray(qj, float)
    # the chain joints' variables, R and U angles wrapped to [-pi, pi), all at once
    xq = np.array(x, float)
    xq[plan.wrapped] = (xq[plan.wrapped] + np.pi) % (2.0 * np.pi) - np.pi
    for j, (o, n) in plan.chain_vars:
        qs[j] = xq[o:o + n]
    P = np.where(plan.gland[:, None], Pp, Pc)
    R_limb = Rc[plan.frame_joint]
    joints = [js.joint for ls in spec.limbs for js in ls.joints]
    springs = [spring_rotations(joints[j], Rp[j], Rc[j], Rm[j], R_limb[plan.limb_of[j]]) for j in range(nj)]
    R_t = np.array([t for t, _ in springs]).reshape(nj, 3, 3)
    R_r = np.array([r for _, r in springs]).reshape(nj, 3, 3)
    start = P[plan.link_start]
    end = np.where(plan.end_centre[:, None], P[plan.link_end], Pp[plan.link_end])
    R_link = Rc[plan.link_start]
    for n, y_axis in plan.elastic:
        R_link[n] = element_frame(start[n], end[n], Rc[plan.link_start[n]], y_axis)
    for a in (P, Rp, Rc, R_t, R_r, start, end, R_link, R_limb):
        a.setflags(write=False)
    arrays = PoseArrays(names=tuple(ls.name for ls in spec.limbs), P=P, R_parent=Rp, R_child=Rc, R_t=R_t, R_r=R_r,
                        start=start, end=end, R_link=R_link, R_limb=R_limb, joint_range=plan.joint_range,
                        link_range=plan.link_range, x=_read_only(x), closing=plan.closing)
    limbs = []
    for li, (ls, (a, b), (c, d)) in enumerate(zip(spec.limbs, plan.joint_range, plan.link_range)):
        joints = tuple(_made(JointState, key=js.joint.key, type=js.type, p_base=P[a + k], R_base_parent=Rp[a + k],
                             R_base_child=Rc[a + k], R_base_spring=R_t[a + k], q=qs[a + k],
                             R_base_spring_rot=R_r[a + k])
                       for k, js in enumerate(ls.joints))
        links = tuple(_made(LinkState, key=link.key, p_base_start=start[c + k], p_base_end=end[c + k],
                            R_base_link=R_link[c + k])
                      for k, link in enumerate(ls.limb.links))
        limbs.append(_made(LimbState, name=ls.name, joints=joints, links=links, R_base_limb=R_limb[li]))
    if check_stroke:
        for li, k, _ in plan.telescopic:
            ls, links = spec.limbs[li], limbs[li].links
            why = stroke_violation(ls.limb.joints[k], links[k].length, links[k - 1].length)
            if why:
                raise KinematicsError(why, limb=ls.name, joint=ls.limb.joints[k].key, code="stroke",
                                      constraint="0 < s <= rod_length, rod_length - s <= cylinder length",
                                      hint="keep the pose inside the legs' strokes")
    return tuple(limbs), arrays


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a, float)
    a.setflags(write=False)
    return a


def pose_arrays(robot, pose) -> PoseArrays | None:
    """The stacked states of ``pose`` (:class:`PoseArrays`) as its solve left them (None for
    a pose made otherwise, or whose limbs are not ``robot``'s in order)."""
    arr = pose.__dict__.get("_arrays")
    if arr is None or arr.names != tuple(limb.name for limb in robot.limbs):
        return None
    return arr
