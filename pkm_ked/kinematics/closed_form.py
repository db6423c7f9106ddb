"""Closed-form inverse kinematics of single limbs, for a given platform attachment frame.

Used as initial guesses of the numeric solve (they pick the assembly branch) and as
cross-checks. Recognized chains (``*`` marks the closing joint):

* ``P R S*`` (PRS): the R centre C moves on the line C(d) = C0 + d n; |C B| = l with
  l = |S origin| gives d = n.D -/+ sqrt(l^2 - |D - (n.D) n|^2), D = B - C0 (two branches:
  "-" the carriage on the base side of B along n, "+" beyond it); the R angle is the
  rotation about its axis taking the S origin to C B.
* ``U P S*``, ``R P S*``, ``U P fixed*``, ``R P fixed*`` (UPS, RPS, UP fixed to the platform):
  the closing centre in the first joint's child frame is f + q g (g the P direction), so
  |f + q g| = |v| (v the closing centre seen from the first joint) gives the stroke
  q = -f.g + sqrt((f.g)^2 - |f|^2 + |v|^2) (the other root flips the leg through the
  first joint); the first joint's angles rotate f + q g onto v (Paden-Kahan subproblems).
* ``U P R U*`` (the composite spherical joint: revolute + Hooke joint whose centre lies on
  the revolute axis): U and P as for UPS; the R angle from the closing U's axis condition,
  A cos(t) + B sin(t) = C.

Branches are chosen by the joints' ``Joint.initial`` values when given (the root nearest to
them), else by the defaults above. A limb whose pose is out of reach raises
:class:`~pkm_ked.errors.KinematicsError` naming the limb and the violated condition.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import KinematicsError
from ..rotations import rot_axis, signed_angle
from .chain import LimbSpec, cached_per_object

__all__ = ["LimbIK", "LimbUnreachable", "limb_pattern", "closed_form_ik"]

_TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class LimbIK:
    """A closed-form limb solution: ``q`` (n_vars,) in the limb's variable order; ``branch``
    a short text; ``side`` +1/-1 the root taken for the stroke (see module doc)."""

    q: np.ndarray
    branch: str
    side: int


def limb_pattern(ls: LimbSpec) -> str | None:
    """The recognized chain pattern of a limb ("PRS", "xPS", "UPRU") or None."""
    types = tuple(js.type for js in ls.joints)
    if types == ("P", "R", "S"):
        return "PRS"
    if len(types) == 3 and types[0] in ("U", "R") and types[1] == "P" and types[2] in ("S", "fixed"):
        return "xPS"
    if types == ("U", "P", "R", "U"):
        p_c = ls.joints[3].p_origin
        a_R = ls.joints[2].axis
        if np.linalg.norm(np.cross(p_c, a_R)) <= 1e-12 * max(1.0, np.linalg.norm(p_c)):
            return "UPRU"
    return None


def _initial(js, n: int):
    init = tuple(js.joint.initial)
    return np.array(init, dtype=float) if len(init) == n else None


def _near_angle(a: float, ref: float | None) -> float:
    """``a`` shifted by a multiple of 2 pi to lie nearest ``ref`` (or in (-pi, pi])."""
    ref = 0.0 if ref is None else ref
    # round(): half to even, as np.round, on a Python float
    return float(a - _TWO_PI * round((a - ref) / _TWO_PI))


def _pick(roots, init):
    """Index of the root nearest to ``init`` (None: the first)."""
    if init is None:
        return 0
    d = [abs(r - init) for r in roots]
    for i, v in enumerate(d):  # np.argmin's answer: the first NaN, else the first smallest
        if v != v:
            return i
    return d.index(min(d))


class LimbUnreachable(KinematicsError):
    """A limb cannot reach its platform attachment; ``message`` is the bare message."""

    def __init__(self, message: str, **kw):
        self.message = message
        super().__init__(message, **kw)

    def with_pose(self, pose: dict, prefix: str = "") -> "LimbUnreachable":
        return LimbUnreachable(prefix + self.message, limb=self.limb, constraint=self.constraint,
                               pose=pose, hint=self.hint)


def _unreachable(ls: LimbSpec, msg: str, constraint: str, hint: str) -> LimbUnreachable:
    return LimbUnreachable(msg, limb=ls.name, constraint=constraint, hint=hint)


def _stroke_roots(b: float, c: float, ls: LimbSpec, what: str, constraint, hint: str):
    """Real roots of q^2 - 2 b q + c = 0 as (minus root, plus root); raises if none
    (``constraint``: the error's text, or a function making it)."""
    disc = b * b - c
    if disc < 0.0:
        tol = 1e-12 * max(1.0, abs(c), b * b)
        if disc < -tol:
            raise _unreachable(ls, f"{what} has no real solution", constraint() if callable(constraint) else constraint,
                               hint)
        disc = 0.0
    s = math.sqrt(disc)
    return b - s, b + s


def _harmonic_roots(A: float, B: float, C: float, ls: LimbSpec, msg: str, constraint: str,
                    hint: str) -> tuple[float, float]:
    """The roots q = base ± delta of A cos q + B sin q = C; unreachable when |C| > hypot(A, B).
    ``constraint`` is formatted with the values of |C| and hypot(A, B)."""
    rho = float(np.hypot(A, B))
    if rho < 1e-14 or abs(C) > rho * (1.0 + 1e-12):
        raise _unreachable(ls, msg, constraint.format(C=abs(C), rho=rho), hint)
    return float(np.arctan2(B, A)), float(np.arccos(np.clip(C / rho, -1.0, 1.0)))


def _prs_constants(ls: LimbSpec):
    """The pose-independent part of :func:`_prs` for limb ``ls``: the rail's frame R_P, its
    direction n, the R centre at zero stroke C0, the R joint frame R_R (base frame), the
    rod length l, the joints' initial values."""
    jP, jR, jS = ls.joints
    R_P = ls.R_mount @ jP.R_origin
    p_P = ls.p_mount + ls.R_mount @ jP.p_origin
    n = R_P @ jP.axis
    C0 = p_P + R_P @ jR.p_origin
    R_R = R_P @ jR.R_origin
    return n, C0, R_R.T.copy(), float(np.linalg.norm(jS.p_origin)), _initial(jP, 1), _initial(jR, 1)


_PRS: dict = {}


def _prs(ls: LimbSpec, p_A: np.ndarray) -> LimbIK:
    jP, jR, jS = ls.joints
    n, C0, R_Rt, l, init_P, init_R = cached_per_object(_PRS, ls, _prs_constants)
    D = p_A - C0
    nD = float(n @ D)

    def constraint():
        dist = float(np.linalg.norm(D - nD * n))
        return (f"|C_iB_i| = l has no real solution: distance of B_i from the guideway {dist:.6g} m > "
                f"l = {l:.6g} m")

    roots = _stroke_roots(
        nD, float(D @ D) - l * l, ls, "|C_iB_i| = l", constraint,
        "the S centre is too far from the guideway line: reduce the tilt, or bring the pose back into the workspace")
    side = _pick(roots, None if init_P is None else init_P[0])
    d = roots[side]
    v = R_Rt @ (p_A - (C0 + d * n))
    theta = signed_angle(jR.axis, jS.p_origin, v)
    theta = _near_angle(theta, None if init_R is None else init_R[0])
    q = np.zeros(ls.n_vars)
    q[jP.offset], q[jR.offset] = d, theta
    return LimbIK(q=q, branch=f"{jP.joint.name}={d:.4g} m", side=(-1, 1)[side])


def _rotate_onto(js, w: np.ndarray, v: np.ndarray, ls: LimbSpec) -> np.ndarray:
    """Angles of the first joint (R: (1,); U: (2,)) rotating w onto v (its child->parent)."""
    if js.type == "R":
        ref = _initial(js, 1)
        return np.array([_near_angle(signed_angle(js.axis, w, v), None if ref is None else ref[0])])
    a1, a2 = js.axis, js.axis2
    w_par = (a2 @ w) * a2
    w_perp = w - w_par
    A, B = float(a1 @ w_perp), float(a1 @ np.cross(a2, w_perp))
    C = float(a1 @ v - a1 @ w_par)
    base, delta = _harmonic_roots(A, B, C, ls, "the U joint cannot point the leg at the platform point",
                                  "|a1.v - a1.w_par| = {C:.4g} <= {rho:.4g} violated",
                                  "the leg direction is outside the U joint's reach")
    ref = _initial(js, 2)
    cands = []
    for q2 in (base + delta, base - delta):
        q2 = _near_angle(q2, None if ref is None else ref[1])
        u = rot_axis(a2, q2) @ w
        q1 = _near_angle(signed_angle(a1, u, v), None if ref is None else ref[0])
        cands.append(np.array([q1, q2]))
    if ref is None:
        return min(cands, key=lambda c: float(np.abs(c).sum()))
    return min(cands, key=lambda c: float(np.abs(c - ref).sum()))


def _xps(ls: LimbSpec, p_A: np.ndarray, R_A: np.ndarray) -> LimbIK:
    """U/R - P - closing: stroke from the distance, first joint's angles from the direction."""
    j1, jP = ls.joints[0], ls.joints[1]
    tail = ls.joints[2:]
    p_1 = ls.p_mount + ls.R_mount @ j1.p_origin
    R_1 = ls.R_mount @ j1.R_origin
    v = R_1.T @ (p_A - p_1)
    # closing centre in the P child frame (tail joints' origins; R joints on-axis)
    t, R_t = np.zeros(3), np.eye(3)
    for js in tail:
        t = t + R_t @ js.p_origin
        R_t = R_t @ js.R_origin
    f = jP.p_origin + jP.R_origin @ t
    g = jP.R_origin @ jP.axis
    fg = float(f @ g)
    L = float(np.linalg.norm(v))
    roots = _stroke_roots(
        -fg, float(f @ f) - L * L, ls, "leg length",
        f"the leg cannot reach: distance {L:.4g} m from the first joint is less than the fixed "
        f"offset {float(np.linalg.norm(f - fg * g)):.4g} m off the prismatic axis",
        "move the platform point away from the limb's first joint")
    init_P = _initial(jP, 1)
    side = 1 if init_P is None else _pick(roots, init_P[0])
    s = roots[side]
    ang = _rotate_onto(j1, f + s * g, v, ls)
    q = np.zeros(ls.n_vars)
    q[j1.offset:j1.offset + j1.n_vars] = ang
    q[jP.offset] = s
    return LimbIK(q=q, branch=f"{jP.joint.name}={s:.4g} m", side=(-1, 1)[side])


def _uprU(ls: LimbSpec, p_A: np.ndarray, R_A: np.ndarray) -> LimbIK:
    """Composite S: U P as UPS, then the revolute angle from the closing U's axis condition."""
    sol = _xps(ls, p_A, R_A)
    jU, jP, jR, jC = ls.joints
    q = sol.q.copy()
    R_1 = ls.R_mount @ jU.R_origin
    R_par = R_1 @ rot_axis(jU.axis, q[0]) @ rot_axis(jU.axis2, q[1]) @ jP.R_origin @ jR.R_origin
    m = jC.R_origin @ jC.axis
    nvec = R_par.T @ (R_A @ jC.axis2)
    a = jR.axis
    m_par = (a @ m) * a
    A = float((m - m_par) @ nvec)
    B = float(np.cross(a, m) @ nvec)
    C = float(jC.axis @ jC.axis2 - m_par @ nvec)
    base, delta = _harmonic_roots(A, B, C, ls, "the composite spherical joint cannot align its Hooke axes",
                                  "|C| = {C:.4g} <= {rho:.4g} violated",
                                  "the platform orientation is outside the composite joint's reach")
    ref = _initial(jR, 1)
    cands = [_near_angle(base + delta, None if ref is None else ref[0]),
             _near_angle(base - delta, None if ref is None else ref[0])]
    target = 0.0 if ref is None else ref[0]
    q[jR.offset] = min(cands, key=lambda c: abs(c - target))
    return LimbIK(q=q, branch=sol.branch, side=sol.side)


def closed_form_ik(ls: LimbSpec, p_A: np.ndarray, R_A: np.ndarray) -> LimbIK | None:
    """Closed-form joint variables of limb ``ls`` whose closing joint sits at the platform
    attachment frame (``p_A`` (3,) m, ``R_A`` (3, 3), base frame); None if the chain is not a
    recognized pattern. Raises KinematicsError (naming the limb) if out of reach.

    Only the joint variables are computed: conditions the platform pose itself must satisfy
    (the PRS plane condition, the UP-fixed orientation) are left to the numeric solver.
    """
    pat = limb_pattern(ls)
    if pat == "PRS":
        return _prs(ls, p_A)
    if pat == "xPS":
        return _xps(ls, p_A, R_A)
    if pat == "UPRU":
        return _uprU(ls, p_A, R_A)
    return None
