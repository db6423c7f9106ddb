"""Joint limits: stroke of P joints, angles of R and U joints, cone angles of S (and U) joints.

The limits are the file's (``Joint.limits``: [lower, upper] per joint variable, SI;
``Joint.cone``: rad). A joint value is inside when ``lower <= q <= upper``; an R or U angle is
compared modulo 2 pi (the pose wraps it to (-pi, pi]). Cone angles: for an S joint the angle
between the joint frame's z axis on the parent side and on the child side,
arccos((R_parent^T R_child)[2, 2]); for a U joint (the Hooke part of a composite_S) the tilt
of its third axis, arccos(cos q1 cos q2).

:func:`joint_limit_violations` lists what a solved pose violates, :func:`check_joint_limits`
raises :class:`~pkm_ked.errors.KinematicsError` for the first; both are what
:func:`pkm_ked.kinematics.solve_pose` and the trajectory solver call per pose.
:func:`limit_masks` is the batched check (N poses) used by the sweep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import KinematicsError

__all__ = ["LimitViolation", "joint_limit_violations", "check_joint_limits", "limit_masks",
           "has_limits", "cone_angle"]

#: slack on a limit, relative to max(1, |bound|): a value exactly at its limit is inside
_EPS = 1e-12


@dataclass(frozen=True)
class LimitViolation:
    """One joint outside one of its limits: ``quantity`` (``stroke``, ``angle``, ``q1``,
    ``q2``, ``cone angle``), its ``value`` and the bounds ``lower``, ``upper`` (m or rad)."""

    limb: str
    joint: str
    quantity: str
    value: float
    lower: float
    upper: float

    @property
    def unit(self) -> str:
        return "m" if self.quantity == "stroke" else "rad"

    def _fmt(self, v: float) -> str:
        return f"{v:.6g} m" if self.unit == "m" else f"{v:.6g} rad ({math.degrees(v):.4g} deg)"

    def describe(self) -> str:
        return (f"joint {self.joint!r}: {self.quantity} {self._fmt(self.value)} outside its limits "
                f"[{self._fmt(self.lower)}, {self._fmt(self.upper)}]")


def has_limits(robot) -> bool:
    return any(j.limits or j.cone is not None for limb in robot.limbs for j in limb.joints)


def cone_angle(joint_type: str, q: np.ndarray, R_rel: np.ndarray | None) -> np.ndarray:
    """Cone angle (N,) of an S joint (from R_rel (N, 3, 3) = R_parent^T R_child) or a U joint
    (from q (N, 2))."""
    if joint_type == "U":
        c = np.cos(q[:, 0]) * np.cos(q[:, 1])
    else:
        c = R_rel[:, 2, 2]
    return np.arccos(np.clip(c, -1.0, 1.0))


def _angle_in(q: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """(inside (N,), the value shown: q moved by 2 pi k next to [lo, hi])."""
    if hi - lo >= 2.0 * np.pi:
        return np.ones(q.shape, bool), q
    shifted = lo + np.mod(q - lo, 2.0 * np.pi)  # in [lo, lo + 2 pi)
    eps = _EPS * max(1.0, abs(lo), abs(hi))
    inside = (shifted <= hi + eps) | (shifted >= lo + 2.0 * np.pi - eps)
    # outside: show the representative nearest to the interval
    below = shifted - 2.0 * np.pi
    shown = np.where(shifted - hi < lo - below, shifted, below)
    return inside, np.where(inside, q, shown)


def _checks(joint, q: np.ndarray, R_rel: np.ndarray | None):
    """Per limit of ``joint``: (quantity, inside (N,), value (N,), lower, upper)."""
    out = []
    names = {"P": ("stroke",), "R": ("angle",), "U": ("q1", "q2")}.get(joint.type, ())
    for k, (lo, hi) in enumerate(joint.limits):
        v = q[:, k]
        if joint.type == "P":
            eps = _EPS * max(1.0, abs(lo), abs(hi))
            out.append((names[k], (v >= lo - eps) & (v <= hi + eps), v, lo, hi))
        else:
            inside, shown = _angle_in(v, lo, hi)
            out.append((names[k] if k < len(names) else f"q{k + 1}", inside, shown, lo, hi))
    if joint.cone is not None:
        a = cone_angle(joint.type, q, R_rel)
        out.append(("cone angle", a <= joint.cone + _EPS, a, 0.0, float(joint.cone)))
    return out


def limit_masks(robot, values) -> tuple[np.ndarray, np.ndarray, dict]:
    """Batched check. ``values[(limb index, joint index)] = (q (N, n_vars), R_rel (N, 3, 3) or
    None)`` for the joints with limits. Returns ``violated`` (N,) bool, ``joint`` (N,) int16
    (index into the robot's joint keys in limb order, -1 where none: the first violated) and
    ``messages`` {pose index: description of the first violation}."""
    N = None
    flat = 0
    first = None
    messages: dict = {}
    for li, limb in enumerate(robot.limbs):
        for ji, joint in enumerate(limb.joints):
            idx = flat
            flat += 1
            if (li, ji) not in values:
                continue
            q, R_rel = values[(li, ji)]
            if N is None:
                N = q.shape[0]
                first = np.full(N, -1, np.int16)
            for quantity, inside, v, lo, hi in _checks(joint, q, R_rel):
                new = np.flatnonzero(~inside & (first < 0))
                first[new] = idx
                for i in new:
                    messages[int(i)] = f"limb {limb.name!r}: " + LimitViolation(
                        limb.name, joint.key, quantity, float(v[i]), lo, hi).describe()
    if first is None:
        return np.zeros(0, bool), np.zeros(0, np.int16), {}
    return first >= 0, first, messages


def joint_limit_violations(robot, pose) -> list[LimitViolation]:
    """Every limit the solved ``pose`` violates, in limb and joint order."""
    out = []
    for limb in robot.limbs:
        state = pose.limb(limb.name)
        for joint, js in zip(limb.joints, state.joints):
            if not joint.limits and joint.cone is None:
                continue
            q = np.asarray(js.q, float).reshape(1, -1)
            R_rel = (np.asarray(js.R_base_parent).T @ np.asarray(js.R_base_child))[None]
            for quantity, inside, v, lo, hi in _checks(joint, q, R_rel):
                if not inside[0]:
                    out.append(LimitViolation(limb.name, joint.key, quantity, float(v[0]), lo, hi))
    return out


#: the cone test's margin in the quick check below: its cosine and arccos may differ from the
#: batched check's in the last bits
_CONE_MARGIN = 1e-12


def _limited(robot) -> tuple:
    """The joints with limits, as (limb index, joint index, joint)."""
    return tuple((li, ji, j) for li, limb in enumerate(robot.limbs) for ji, j in enumerate(limb.joints)
                 if j.limits or j.cone is not None)


_LIMITED: dict = {}


def _clearly_inside(robot, pose) -> bool:
    """True when every joint of ``pose`` is inside its limits by the tests of :func:`_checks`
    on scalars (the same arithmetic for strokes and angles; cone angles with a margin):
    False means "maybe outside", for :func:`joint_limit_violations` to decide."""
    from .chain import cached_per_object

    two_pi = 2.0 * np.pi
    for li, ji, joint in cached_per_object(_LIMITED, robot, _limited):
        js = pose.limbs[li].joints[ji] if li < len(pose.limbs) and ji < len(pose.limbs[li].joints) else None
        if js is None or js.key != joint.key or pose.limbs[li].name != robot.limbs[li].name:
            return False
        q = np.asarray(js.q, float).reshape(-1).tolist()
        if len(q) < len(joint.limits):
            return False
        for k, (lo, hi) in enumerate(joint.limits):
            v = q[k]
            eps = _EPS * max(1.0, abs(lo), abs(hi))
            if joint.type == "P":
                if not (v >= lo - eps and v <= hi + eps):
                    return False
            elif hi - lo < two_pi:
                shifted = lo + (v - lo) % two_pi
                if not (shifted <= hi + eps or shifted >= lo + two_pi - eps):
                    return False
        if joint.cone is not None:
            if joint.type == "U":
                c = math.cos(q[0]) * math.cos(q[1])
            else:
                c = float(np.asarray(js.R_base_parent)[:, 2] @ np.asarray(js.R_base_child)[:, 2])
            if not math.acos(min(1.0, max(-1.0, c))) <= joint.cone + _EPS - _CONE_MARGIN:
                return False
    return True


def check_joint_limits(robot, pose) -> None:
    """Raise KinematicsError (limb, joint, value, limit) if ``pose`` violates a joint limit."""
    if _clearly_inside(robot, pose):
        return
    bad = joint_limit_violations(robot, pose)
    if bad:
        v = bad[0]
        more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
        raise KinematicsError(
            "pose outside a joint limit: " + v.describe() + more, limb=v.limb,
            constraint=f"{v.lower:.6g} <= {v.quantity} <= {v.upper:.6g} {v.unit}",
            pose=dict(pose.independent),
            hint="move the pose back inside the workspace, or change the joint's limits in the "
                 "robot file (check_range=False / --no-check-range skips this check)")
