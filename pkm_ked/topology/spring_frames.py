"""Which frames a joint's springs may act in, and its free directions named in them.

A joint's translational springs (tx, ty, tz) act in one frame and its rotational springs
(rx, ry, rz) in another (parent, child, intermediate or limb; their rotations at a pose are
:mod:`pkm_ked.kinematics.spring_frames`). A direction of such a frame is *free* when it is
one of the joint's free axes; every other direction of that frame carries a spring or is
rigid, so it must be orthogonal to the joint's free motion at every pose. A frame in which a
free axis is not a fixed coordinate axis would put a spring, or the rigid default, partly on
the free motion: it is ambiguous and refused on loading.

Free axes: a P joint's translation axis and an R joint's rotation axis (unless actuated),
fixed in both their parent and child frames; a U joint's first axis (fixed in its parent and
intermediate frames) and second axis (fixed in its intermediate and child frames); an S
joint's three rotations (free in any frame); none for fixed and actuated joints. The limb
frame is the child frame of the limb's frame joint: a free axis is fixed in it when every
joint between the two rotates, if at all, about that axis (P and fixed joints do not rotate).
"""

from __future__ import annotations

import numpy as np

from ..kinematics.spring_frames import limb_frame_index
from ..rotations import euler_matrix
from .expand import FlatJoint, FlatLimb

__all__ = ["resolved_frames", "free_directions"]

#: |cross| or 1 - |component| below which an axis counts as parallel to a direction
_TOL = 1e-9
_PART = {"translations": "t", "rotations": "r"}


def resolved_frames(j: FlatJoint) -> tuple[str, str]:
    """(translations' frame, rotations' frame) of ``j`` with the defaults filled in: the
    child frame, a U joint's intermediate frame."""
    default = "intermediate" if j.type == "U" else "child"
    t, r = j.spring_frames
    return t or default, r or default


def _free_axes(j: FlatJoint, part: str) -> list[tuple[str, np.ndarray, set[str]]]:
    """(name, unit axis in the joint frame, frames the axis is fixed in) per free axis."""
    if part == "translations":
        if j.type == "P" and not j.actuated:
            return [("axis", np.asarray(j.axis, float), {"parent", "child"})]
        return []
    if j.type == "R" and not j.actuated:
        return [("axis", np.asarray(j.axis, float), {"parent", "child"})]
    if j.type == "U":
        k1, k2 = j.axis_keys
        return [(k1, np.asarray(j.axis, float), {"parent", "intermediate"}),
                (k2, np.asarray(j.axis2, float), {"intermediate", "child"})]
    return []


def _axis_name(v: np.ndarray) -> str | None:
    i = int(np.argmax(np.abs(v)))
    return "xyz"[i] if abs(abs(v[i]) - 1.0) < _TOL else None


def _moves(m: FlatJoint, v: np.ndarray) -> bool:
    """Whether joint ``m``'s motion turns a vector ``v`` given in its frame."""
    if m.type in ("P", "fixed"):
        return False
    if m.type == "R":
        return float(np.linalg.norm(np.cross(v, m.axis))) > _TOL
    return True  # U, S: rotations about two or three axes


def _in_limb_frame(limb: FlatLimb, k: int, name: str, v: np.ndarray, fixed_in: set[str]):
    """(``v``, a free axis of joint k, in the limb frame) or (None, why it is not fixed there)."""
    joints = limb.joints
    k_l = limb_frame_index(limb)  # a FlatLimb has the names, types and frame_joint it reads
    R0 = lambda j: euler_matrix("XYZ", j.origin.rpy)  # noqa: E731
    if k_l >= k:  # walk from joint k's child frame to joint k_l's
        if "child" not in fixed_in:
            return None, "turns relative to the limb frame (on the joint's child side) with the joint's own motion"
        for m in joints[k + 1:k_l + 1]:
            v = R0(m).T @ v
            if _moves(m, v):
                return None, f"turns relative to the limb frame with joint {m.name!r} ({m.type})"
    else:  # walk from joint k's parent frame back to joint k_l's child frame
        if "parent" not in fixed_in:
            return None, "turns relative to the limb frame (on the joint's parent side) with the joint's own motion"
        v = R0(joints[k]) @ v
        for m in reversed(joints[k_l + 1:k]):
            if _moves(m, v):
                return None, f"turns relative to the limb frame with joint {m.name!r} ({m.type})"
            v = R0(m) @ v
    return v, None


def free_directions(limb: FlatLimb, k: int, part: str, frame: str) -> tuple[set[str], str | None]:
    """(free directions of joint ``k`` of ``limb`` among the ``part`` ("translations" or
    "rotations") of ``frame``, e.g. {"tz"}; None) or (set(), why the frame is ambiguous)."""
    j = limb.joints[k]
    p = _PART[part]
    if frame == "intermediate" and j.type != "U":
        return set(), "the intermediate frame is a U joint's (after its first rotation)"
    if part == "rotations" and j.type == "S":
        return {"rx", "ry", "rz"}, None
    free = set()
    for name, v, fixed_in in _free_axes(j, part):
        what = f"its free {'translation along' if p == 't' else 'rotation about'} {name} {[float(c) for c in v]}"
        if frame == "limb":
            v, why = _in_limb_frame(limb, k, name, v, fixed_in)
            if why:
                return set(), f"{what} {why}"
        elif frame not in fixed_in:
            return set(), f"{what} turns relative to its {frame} frame with the joint's motion"
        axis = _axis_name(v)
        if axis is None:
            return set(), f"{what} is not a coordinate axis of the {frame} frame ({np.round(v, 9).tolist()})"
        free.add(p + axis)
    return free, None
