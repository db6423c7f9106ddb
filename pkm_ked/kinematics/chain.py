"""Compiled limb chains: forward kinematics of a limb and the twists of its chain end.

A limb of :mod:`pkm_ked.model.robot` is compiled once into plain arrays (``LimbSpec``): each joint's
origin rotation/translation relative to the previous joint's child frame, its unit axes and
where its variables sit in the limb's variable vector. The closing (last) joint has no
variables: its freedoms are the loop-closure equations (see :mod:`.closure`).

Frames (all in the base frame): for joint k, the *parent* (joint) frame is the previous child
frame times the joint origin; the *child* frame is the parent frame after the joint's motion
(P: translated by q along the axis; R: rotated by q about the axis; U: rotated by q1 about
``axis`` then by q2 about ``axis2``; S: rotated by exp(q), q a rotation vector in the parent
frame; fixed: unchanged). The joint's centre is the child frame's origin (for a P joint the
moving body's point at the joint — the carriage; for the others parent and child origins
coincide). The *chain end* is the closing joint's parent frame.

Variable ordering within a limb: joints in chain order, each joint's variables in its own
order (U: q1, q2; S: rotation vector components).
"""

from __future__ import annotations

import functools
import weakref
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError
from ..model.robot import Joint, Limb, Robot
from ..rotations import exp_so3, hat, left_jacobian, rot_axis

__all__ = ["JointSpec", "LimbSpec", "RobotSpec", "LimbFrames", "compile_robot", "limb_frames",
           "chain_end_twists", "N_CLOSURE"]

#: number of loop-closure equations a closing joint of each type imposes
N_CLOSURE = {"S": 3, "U": 4, "R": 5, "fixed": 6}


@dataclass(frozen=True)
class JointSpec:
    """One joint, compiled. ``R_origin`` (3, 3) and ``p_origin`` (3,) m: joint frame in the
    previous child frame; ``axis``/``axis2`` unit (3,) in the joint frame (None if unused);
    ``offset``: index of its first variable in the limb vector; ``n_vars`` (0 if closing)."""

    joint: Joint
    type: str
    R_origin: np.ndarray
    p_origin: np.ndarray
    axis: np.ndarray | None
    axis2: np.ndarray | None
    offset: int
    n_vars: int
    closing: bool
    #: shortcuts for forward kinematics: the origin has no translation / no rotation
    zero_p: bool = False
    identity_R: bool = False


@dataclass(frozen=True)
class LimbSpec:
    """One limb, compiled. ``R_mount``/``p_mount``: mount frame in the base frame;
    ``R_po``/``p_po``: the closing joint's child frame in the platform frame; ``n_vars``:
    number of unknown joint variables; ``n_closure``: number of closure equations;
    ``x_offset``/``r_offset``: where its variables / residuals sit in the global vectors."""

    limb: Limb
    index: int
    R_mount: np.ndarray
    p_mount: np.ndarray
    joints: tuple[JointSpec, ...]
    R_po: np.ndarray
    p_po: np.ndarray
    n_vars: int
    n_closure: int
    x_offset: int
    r_offset: int
    #: two unit vectors perpendicular to a closing R joint's axis (joint frame), (2, 3)
    E_perp: np.ndarray | None = None

    @property
    def name(self) -> str:
        return self.limb.name

    @property
    def closing(self) -> JointSpec:
        return self.joints[-1]


@dataclass(frozen=True)
class RobotSpec:
    """The whole robot, compiled for the solver.

    Global unknown vector x = [dependent pose coordinates (n_dep, in PoseSpec.names order),
    joint variables of limb 0, limb 1, ...]; residual vector = [closure equations of limb 0,
    limb 1, ...]. ``ind_index``/``dep_index``: positions of the independent/dependent
    coordinates among the six ``PoseSpec.names``.
    """

    robot: Robot
    limbs: tuple[LimbSpec, ...]
    names: tuple[str, ...]
    ind_index: tuple[int, ...]
    dep_index: tuple[int, ...]
    n_x: int
    n_res: int

    @property
    def n_dep(self) -> int:
        return len(self.dep_index)


def _unit(v, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(a))
    if a.shape != (3,) or not np.isfinite(n) or n < 1e-12:
        raise ModelError(f"{what} must be a nonzero 3-vector", expected="3 finite numbers, not all 0",
                         got=repr(v))
    return a / n


def _perp_pair(a: np.ndarray) -> np.ndarray:
    """Two unit vectors (2, 3) completing ``a`` to an orthonormal basis."""
    t = np.eye(3)[int(np.argmin(np.abs(a)))]
    e1 = np.cross(a, t)
    e1 /= np.linalg.norm(e1)
    return np.array([e1, np.cross(a, e1)])


def _compile_joint(joint: Joint, offset: int, closing: bool) -> JointSpec:
    needs_axis = joint.type in ("P", "R", "U")
    axis = _unit(joint.axis, f"joint {joint.key}: axis") if needs_axis else None
    axis2 = _unit(joint.axis2, f"joint {joint.key}: axis2") if joint.type == "U" else None
    n_vars = 0 if closing else joint.n_variables
    R_origin = np.array(joint.origin.R)
    p_origin = np.array(joint.origin.xyz, dtype=float)
    return JointSpec(joint=joint, type=joint.type, R_origin=R_origin, p_origin=p_origin, axis=axis,
                     axis2=axis2, offset=offset, n_vars=n_vars, closing=closing,
                     zero_p=not np.any(p_origin), identity_R=bool(np.array_equal(R_origin, np.eye(3))))


def _compile_limb(limb: Limb, index: int, x_offset: int, r_offset: int) -> LimbSpec:
    if not limb.joints:
        raise ModelError(f"limb {limb.name!r} has no joints", path=f"limbs[{index}]")
    specs, offset = [], 0
    for k, joint in enumerate(limb.joints):
        closing = k == len(limb.joints) - 1
        js = _compile_joint(joint, offset, closing)
        specs.append(js)
        offset += js.n_vars
    closing = specs[-1]
    if closing.type not in N_CLOSURE:
        raise ModelError(f"limb {limb.name!r}: the closing joint type {closing.type!r} cannot close a loop",
                         path=f"limbs[{index}].joints[-1]", expected="S, U, R or fixed", got=closing.type)
    E_perp = _perp_pair(closing.axis) if closing.type == "R" else None
    return LimbSpec(limb=limb, index=index, R_mount=np.array(limb.mount.R),
                    p_mount=np.array(limb.mount.xyz, dtype=float), joints=tuple(specs),
                    R_po=np.array(limb.platform_origin.R),
                    p_po=np.array(limb.platform_origin.xyz, dtype=float), n_vars=offset,
                    n_closure=N_CLOSURE[closing.type], x_offset=x_offset, r_offset=r_offset,
                    E_perp=E_perp)


def _build(robot: Robot) -> RobotSpec:
    ps = robot.pose_spec
    names = ps.names
    ind_names = [c.name for c in ps.independent]
    unknown = [n for n in ind_names if n not in names]
    if unknown:
        raise ModelError(f"independent pose coordinates {unknown} are not among the pose names {list(names)}",
                         path="pose.independent")
    ind_index = tuple(names.index(n) for n in ind_names)
    dep_index = tuple(i for i in range(6) if i not in ind_index)
    limbs, x_off, r_off = [], len(dep_index), 0
    for i, limb in enumerate(robot.limbs):
        ls = _compile_limb(limb, i, x_off, r_off)
        limbs.append(ls)
        x_off += ls.n_vars
        r_off += ls.n_closure
    if r_off < x_off:
        raise ModelError(
            f"robot {robot.name!r}: {x_off} unknowns ({len(dep_index)} dependent pose coordinates and "
            f"{x_off - len(dep_index)} joint variables) but only {r_off} loop-closure equations: "
            "the independent coordinates do not determine the mechanism",
            path="pose.independent",
            hint="declare more pose coordinates independent, or check the limbs' joint types")
    return RobotSpec(robot=robot, limbs=tuple(limbs), names=names, ind_index=ind_index,
                     dep_index=dep_index, n_x=x_off, n_res=r_off)


_CACHE: dict[int, tuple[weakref.ref, RobotSpec]] = {}


def compile_robot(robot: Robot) -> RobotSpec:
    """The compiled form of ``robot`` (cached per Robot object; Robots are immutable)."""
    return cached_per_object(_CACHE, robot, _build)


def cached_per_object(cache: dict, obj, build):
    """``build(obj)``, cached in ``cache`` per object (by identity; the entry is dropped
    when ``obj`` is collected)."""
    hit = cache.get(id(obj))
    if hit is not None and hit[0]() is obj:
        return hit[1]
    value = build(obj)
    key = id(obj)
    cache[key] = (weakref.ref(obj, functools.partial(_forget, key=key, cache=cache)), value)
    return value


def _forget(ref: weakref.ref, key: int, cache: dict) -> None:
    """Drop a collected robot's entry (not a newer robot's that reused the id)."""
    entry = cache.get(key)
    if entry is not None and entry[0] is ref:
        del cache[key]


@dataclass
class LimbFrames:
    """Frames of one limb at given joint variables, base frame.

    ``p_child[k]`` (3,) joint k's centre; ``R_parent[k]``, ``R_child[k]`` (3, 3); ``R_mid[k]``
    the U joint's intermediate frame (after its first rotation; equal to ``R_child`` for
    other types). The closing joint's entries are the chain end: parent frame only
    (``R_child``/``R_mid`` hold the parent frame until :mod:`.state` fills them).
    ``p_parent[k]`` is the joint frame's origin (differs from ``p_child`` for P only).
    """

    p_parent: list
    p_child: list
    R_parent: list
    R_child: list
    R_mid: list

    @property
    def p_end(self) -> np.ndarray:
        return self.p_parent[-1]

    @property
    def R_end(self) -> np.ndarray:
        return self.R_parent[-1]


def _motion(js: JointSpec, R: np.ndarray, p: np.ndarray, q: np.ndarray):
    """Child frame (R, p) and intermediate rotation after joint ``js`` with variables q."""
    t = js.type
    if t == "P":
        return R, p + R @ (js.axis * q[0]), R
    if t == "R":
        Rc = R @ rot_axis(js.axis, q[0])
        return Rc, p, Rc
    if t == "U":
        Rm = R @ rot_axis(js.axis, q[0])
        return Rm @ rot_axis(js.axis2, q[1]), p, Rm
    if t == "S":
        Rc = R @ exp_so3(q)
        return Rc, p, Rc
    return R, p, R


def limb_frames(ls: LimbSpec, q: np.ndarray) -> LimbFrames:
    """Forward kinematics of limb ``ls`` at its joint variables ``q`` (n_vars,)."""
    R, p = ls.R_mount, ls.p_mount
    fr = LimbFrames([], [], [], [], [])
    for js in ls.joints:
        if not js.zero_p:
            p = p + R @ js.p_origin
        if not js.identity_R:
            R = R @ js.R_origin
        fr.p_parent.append(p)
        fr.R_parent.append(R)
        if js.closing:
            fr.p_child.append(p)
            fr.R_child.append(R)
            fr.R_mid.append(R)
            break
        Rc, pc, Rm = _motion(js, R, p, q[js.offset:js.offset + js.n_vars])
        fr.p_child.append(pc)
        fr.R_child.append(Rc)
        fr.R_mid.append(Rm)
        R, p = Rc, pc
    return fr


def chain_end_twists(ls: LimbSpec, fr: LimbFrames, q: np.ndarray) -> np.ndarray:
    """Twists of the chain end per joint variable, (6, n_vars): rows 0-2 the velocity of the
    chain-end point (m per unit rate), rows 3-5 the angular velocity (rad per unit rate),
    base frame — the screw axes of the chain joints referred to the chain end."""
    T = np.zeros((6, ls.n_vars))
    p_end = fr.p_end
    for k, js in enumerate(ls.joints):
        if js.closing or js.n_vars == 0:
            continue
        o, Rp = js.offset, fr.R_parent[k]
        if js.type == "P":
            T[:3, o] = Rp @ js.axis
            continue
        if js.type == "R":
            W = (Rp @ js.axis)[:, None]
        elif js.type == "U":
            W = np.column_stack([Rp @ js.axis, fr.R_mid[k] @ js.axis2])
        else:  # S: omega = R_parent J_l(q) dq
            W = Rp @ left_jacobian(q[o:o + 3])
        m = W.shape[1]
        T[3:, o:o + m] = W
        T[:3, o:o + m] = hat(fr.p_child[k] - p_end) @ W  # omega x (p_end - p_k)
    return T
