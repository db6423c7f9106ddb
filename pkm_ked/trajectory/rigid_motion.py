"""Rigid-body motion of every body along a trajectory, from the kinematics.

At each time the pose is solved (warm-started from the previous one, with a second-order
predictor from its rates); then, with F(x, c) = 0 the loop-closure equations
(:mod:`pkm_ked.kinematics.closure`; x the dependent coordinates and joint variables, c the
independent coordinates):

* rates: J_x xd = -J_c cd (the closure Jacobian; :func:`pkm_ked.kinematics.rate_jacobian`);
* accelerations: J_x xdd = -J_c cdd - gamma, with gamma the velocity-product (bias) term
  d^2F/dt^2 at xdd = 0, cdd = 0: the limbs' forward recursion with qdd = 0 gives the chain
  ends' bias accelerations, the platform's is alpha = dE/dt * angle rates (E the Euler rate
  matrix) — no finite differences of poses.

Then a forward recursion along each limb with the joint rates and accelerations gives every
joint's child frame motion. Bodies (keys of :attr:`RigidMotion.bodies`): ``"platform"``
(frame: the platform frame, origin = the pose coordinates' point) and every limb link, keyed
``pose.limbs[i].links[j].key``, whose frame is the child frame of the joint before it: its
origin ``p_O`` is that child frame's origin — the joint's centre ``LinkState.p_base_start``,
where the link's beam nodes start, except after a telescopic P joint, whose rod's beam
starts at the gland, q before that origin — and its rotation ``R`` that child frame. Any point rigidly attached to a body
(a link's beam nodes) moves with a = a_O + alpha x r + omega x (omega x r), r = p - p_O.
Everything in the base frame, SI.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import KinematicsError, ModelError
from ..kinematics.chain import compile_robot
from ..kinematics.closure import coords6, evaluate
from ..kinematics.solve import ACCEPT_FACTOR, _build_pose, _x_from_pose, solve_pose, validate_coords
from ..rotations import cross3, euler_matrix, euler_rate_matrix, rot_axis
from ..tolerances import tolerances as _tol
from .base import Trajectory, TrajectoryState, check_compatible, reorder

__all__ = ["BodyMotion", "RigidMotion", "rigid_motion", "PLATFORM"]

PLATFORM = "platform"
# application order of the three Euler rotations (indices into the angles), base side first
_ORDER = {"ZXZ": (0, 1, 2), "XYZ": (2, 1, 0)}


@dataclass
class BodyMotion:
    """One body over n instants, base frame: frame rotation ``R`` (n, 3, 3), origin ``p_O``,
    its velocity ``v_O`` and acceleration ``a_O`` (n, 3; m, m/s, m/s^2), ``omega`` (rad/s)
    and ``alpha`` (rad/s^2) (n, 3)."""

    R: np.ndarray
    p_O: np.ndarray
    v_O: np.ndarray
    a_O: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray

    def point(self, r_body) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration (n, 3) of the point ``r_body`` (3,) given in
        the body frame."""
        r = self.R @ np.asarray(r_body, float)
        wr = np.cross(self.omega, r)
        return self.p_O + r, self.v_O + wr, self.a_O + np.cross(self.alpha, r) + np.cross(self.omega, wr)

    def frame_motion(self):
        """As a :class:`pkm_ked.serial.kinematics.FrameMotion`."""
        from ..serial.kinematics import FrameMotion

        return FrameMotion(self.R, self.p_O, self.v_O, self.a_O, self.omega, self.alpha)


@dataclass
class RigidMotion:
    """The rigid motion along a trajectory: ``t`` (n,), ``state`` (the trajectory's values),
    ``poses`` (n solved Poses), ``bodies`` {key: BodyMotion}; ``coords``/``coords_d``/
    ``coords_dd`` (n, 6) all six pose coordinates (PoseSpec.names order) and their rates;
    ``joint_rates``/``joint_accelerations`` {joint key: (n, n_vars)} (closing joints absent)."""

    t: np.ndarray
    state: TrajectoryState
    poses: list
    bodies: dict
    coords: np.ndarray
    coords_d: np.ndarray
    coords_dd: np.ndarray
    joint_rates: dict = field(default_factory=dict)
    joint_accelerations: dict = field(default_factory=dict)
    #: the robot's Euler convention (for :meth:`platform_at`)
    convention: str | None = None

    @property
    def platform(self) -> BodyMotion:
        return self.bodies[PLATFORM]

    def platform_at(self, t) -> BodyMotion:
        """The platform's motion at other times ``t`` (within ``self.t``), from the six pose
        coordinates interpolated by piecewise quintic Hermite polynomials through their
        values, rates and accelerations at ``self.t`` (exact there; C2): R from the Euler
        angles (orthonormal), omega = E c', alpha = E c'' + E' c'. For a fine time grid
        (the serial chain's load at every step) from a coarse rigid-motion grid."""
        from scipy.interpolate import BPoly

        if self.convention is None or self.coords is None:
            raise ModelError("this rigid motion has no pose coordinates to interpolate",
                             path="motion", expected="a RigidMotion from rigid_motion()", got="none")
        t = np.atleast_1d(np.asarray(t, float))
        lo, hi = float(self.t[0]), float(self.t[-1])
        if t.size and (t.min() < lo - 1e-12 * max(1.0, abs(lo)) or t.max() > hi + 1e-12 * max(1.0, abs(hi))):
            raise ModelError("platform_at: times outside the rigid motion's", path="t",
                             expected=f"times within [{lo:.6g}, {hi:.6g}] s",
                             got=f"[{t.min():.6g}, {t.max():.6g}] s")
        c, cd, cdd = (np.empty((t.size, 6)) for _ in range(3))
        for k in range(6):
            bp = BPoly.from_derivatives(self.t, np.stack([self.coords[:, k], self.coords_d[:, k],
                                                          self.coords_dd[:, k]], axis=1))
            c[:, k], cd[:, k], cdd[:, k] = bp(t), bp(t, 1), bp(t, 2)
        conv = self.convention
        R = euler_matrix(conv, c[:, 3:])
        E = euler_rate_matrix(conv, c[:, 3:])
        omega = np.einsum("nij,nj->ni", E, cd[:, 3:])
        alpha = np.einsum("nij,nj->ni", E, cdd[:, 3:]) + _euler_bias_batch(conv, E, cd[:, 3:])
        return BodyMotion(R=R, p_O=c[:, :3], v_O=cd[:, :3], a_O=cdd[:, :3], omega=omega, alpha=alpha)


def _euler_bias(conv: str, E: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """dE/dt @ rates: for rotations applied in sequence, sum_{i before j} r_i r_j e_i x e_j."""
    o = _ORDER[conv]
    w = np.zeros(3)
    out = np.zeros(3)
    for k in o:
        e = E[:, k] * rates[k]
        out += cross3(w, e)
        w = w + e
    return out


def _euler_bias_batch(conv: str, E: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """:func:`_euler_bias` on a leading axis: E (n, 3, 3), rates (n, 3)."""
    w = np.zeros((E.shape[0], 3))
    out = np.zeros_like(w)
    for k in _ORDER[conv]:
        e = E[:, :, k] * rates[:, k:k + 1]
        out += np.cross(w, e)
        w = w + e
    return out


class _Frame:
    __slots__ = ("R", "p", "v", "a", "w", "al")

    def __init__(self, R, p, v, a, w, al):
        self.R, self.p, self.v, self.a, self.w, self.al = R, p, v, a, w, al


def _turn(R, w, al, axis, q, qd, qdd):
    """A rotation by q about ``axis`` (in frame R) with rate qd and acceleration qdd."""
    s = R @ axis
    sq = s * qd
    return R @ rot_axis(axis, q), w + sq, al + s * qdd + cross3(w, sq)


def _limb_recursion(ls, q, qd, qdd):
    """Child frames of every non-closing joint (list of _Frame) and the chain end (_Frame),
    base fixed; joint values q, rates qd, accelerations qdd (n_vars,)."""
    z = np.zeros(3)
    R, p, v, a, w, al = ls.R_mount, ls.p_mount, z, z, z, z
    out = []
    for js in ls.joints:
        r = R @ js.p_origin
        wr = cross3(w, r)
        a = a + cross3(al, r) + cross3(w, wr)
        v = v + wr
        p = p + r
        R = R @ js.R_origin
        if js.closing:
            return out, _Frame(R, p, v, a, w, al)
        o, t = js.offset, js.type
        if t == "P":
            s = R @ js.axis
            d = s * q[o]
            wd = cross3(w, d)
            sq = s * qd[o]
            a = a + cross3(al, d) + cross3(w, wd) + 2.0 * cross3(w, sq) + s * qdd[o]
            v = v + wd + sq
            p = p + d
        elif t == "R":
            R, w, al = _turn(R, w, al, js.axis, q[o], qd[o], qdd[o])
        elif t == "U":
            R, w, al = _turn(R, w, al, js.axis, q[o], qd[o], qdd[o])
            R, w, al = _turn(R, w, al, js.axis2, q[o + 1], qd[o + 1], qdd[o + 1])
        elif t == "S":
            raise ModelError(f"rigid_motion: a spherical joint inside a limb ({js.joint.key}) is not "
                             "supported", path=js.joint.key, expected="S joints only as closing joints",
                             got="S inside the chain")
        out.append(_Frame(R, p, v, a, w, al))
    return out, None  # pragma: no cover - a limb always ends with its closing joint


def _rot_axis_batch(axis, q):
    """Rotations (n, 3, 3) by the angles q (n,) about the unit ``axis`` (3,): the entries of
    :func:`pkm_ked.rotations.rot_axis`."""
    x, y, z = (float(v) for v in axis)
    c, s = np.cos(q), np.sin(q)
    C = 1.0 - c
    R = np.empty(q.shape + (3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = c + x * x * C, x * y * C - z * s, x * z * C + y * s
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = y * x * C + z * s, c + y * y * C, y * z * C - x * s
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = z * x * C - y * s, z * y * C + x * s, c + z * z * C
    return R


def _limb_recursion_batch(ls, q, qd, qdd):
    """:func:`_limb_recursion` at n samples at once (q, qd, qdd (n, n_vars)): per non-closing
    joint the child frame's (R (n, 3, 3), p, v, a, omega, alpha (n, 3)), and the chain end's."""
    from ..serial.kinematics import cross, mat_const, mat_vec

    n = q.shape[0]
    R = np.broadcast_to(np.asarray(ls.R_mount, float), (n, 3, 3))
    p = np.broadcast_to(np.asarray(ls.p_mount, float), (n, 3))
    v, a, w, al = (np.zeros((n, 3)) for _ in range(4))

    def turn(R, w, al, axis, o):
        s = mat_vec(R, axis)
        sq = s * qd[:, o, None]
        return (R @ _rot_axis_batch(axis, q[:, o]), w + sq,
                al + s * qdd[:, o, None] + cross(w, sq))

    out = []
    for js in ls.joints:
        r = mat_vec(R, js.p_origin)
        wr = cross(w, r)
        a = a + cross(al, r) + cross(w, wr)
        v = v + wr
        p = p + r
        R = mat_const(np.ascontiguousarray(R), js.R_origin)
        if js.closing:
            return out, (R, p, v, a, w, al)
        o, t = js.offset, js.type
        if t == "P":
            s = mat_vec(R, js.axis)
            d = s * q[:, o, None]
            wd = cross(w, d)
            sq = s * qd[:, o, None]
            a = a + cross(al, d) + cross(w, wd) + 2.0 * cross(w, sq) + s * qdd[:, o, None]
            v = v + wd + sq
            p = p + d
        elif t == "R":
            R, w, al = turn(R, w, al, js.axis, o)
        elif t == "U":
            R, w, al = turn(R, w, al, js.axis, o)
            R, w, al = turn(R, w, al, js.axis2, o + 1)
        elif t == "S":
            raise ModelError(f"rigid_motion: a spherical joint inside a limb ({js.joint.key}) is not "
                             "supported", path=js.joint.key, expected="S joints only as closing joints",
                             got="S inside the chain")
        out.append((R, p, v, a, w, al))
    return out, None  # pragma: no cover - a limb always ends with its closing joint


def _bias(spec, ev, c6, c6d, q_all, qd_all):
    """gamma (n_res,): d^2F/dt^2 at zero second derivatives."""
    conv = spec.robot.pose_spec.convention
    E = euler_rate_matrix(conv, c6[3:])
    wP = E @ c6d[3:]
    alP = _euler_bias(conv, E, c6d[3:])
    R = ev.R
    g = np.zeros(spec.n_res)
    zero = np.zeros(spec.n_x - spec.n_dep)
    for ls in spec.limbs:
        q0 = ls.x_offset - spec.n_dep
        sl = slice(q0, q0 + ls.n_vars)
        _, end = _limb_recursion(ls, q_all[sl], qd_all[sl], zero[sl])
        r = R @ ls.p_po
        aA = cross3(alP, r) + cross3(wP, cross3(wP, r))
        r0 = ls.r_offset
        g[r0:r0 + 3] = end.a - aA
        js = ls.closing
        R_A = R @ ls.R_po
        wE, dal = end.w, end.al - alP
        if js.type in ("U", "R"):
            pairs = ([(end.R @ js.axis, R_A @ js.axis2)] if js.type == "U" else
                     [(end.R @ e, R_A @ js.axis) for e in ls.E_perp])
            for k, (u, w) in enumerate(pairs):
                wu, ww = cross3(wE, u), cross3(wP, w)
                g[r0 + 3 + k] = (cross3(u, w) @ dal + cross3(wE, wu) @ w + 2.0 * wu @ ww
                                 + u @ cross3(wP, ww))
        elif js.type == "fixed":
            _, C = _closure_C(ls, ev, R_A)
            g[r0 + 3:r0 + 6] = C @ dal
    return g


def _bias_batch(spec, R, C6, C6d, Q, Qd, evs):
    """:func:`_bias` at n samples at once: R (n, 3, 3) the platform rotations, C6, C6d (n, 6)
    the pose coordinates and rates, Q, Qd (n, n_q) the joint values and rates, ``evs`` the
    samples' closure evaluations (for fixed closing joints); gamma (n, n_res)."""
    from ..serial.kinematics import cross, mat_const

    def dot(a, b):
        return np.einsum("ni,ni->n", a, b)

    def rot(M, v):
        return np.einsum("nij,j->ni", M, np.asarray(v, float))

    conv = spec.robot.pose_spec.convention
    n = C6.shape[0]
    E = euler_rate_matrix(conv, C6[:, 3:])
    wP = np.einsum("nij,nj->ni", E, C6d[:, 3:])
    alP = _euler_bias_batch(conv, E, C6d[:, 3:])
    g = np.zeros((n, spec.n_res))
    for ls in spec.limbs:
        q0 = ls.x_offset - spec.n_dep
        sl = slice(q0, q0 + ls.n_vars)
        _, (R_E, _, _, a_E, wE, al_E) = _limb_recursion_batch(ls, Q[:, sl], Qd[:, sl],
                                                              np.zeros_like(Q[:, sl]))
        r = rot(R, ls.p_po)
        aA = cross(alP, r) + cross(wP, cross(wP, r))
        r0 = ls.r_offset
        g[:, r0:r0 + 3] = a_E - aA
        js = ls.closing
        R_A = mat_const(R, ls.R_po)
        dal = al_E - alP
        if js.type in ("U", "R"):
            pairs = ([(rot(R_E, js.axis), rot(R_A, js.axis2))] if js.type == "U" else
                     [(rot(R_E, e), rot(R_A, js.axis)) for e in ls.E_perp])
            for k, (u, w) in enumerate(pairs):
                wu, ww = cross(wE, u), cross(wP, w)
                g[:, r0 + 3 + k] = (dot(cross(u, w), dal) + dot(cross(wE, wu), w)
                                    + 2.0 * dot(wu, ww) + dot(u, cross(wP, ww)))
        elif js.type == "fixed":
            for i in range(n):
                _, C = _closure_C(ls, evs[i], R_A[i])
                g[i, r0 + 3:r0 + 6] = C @ dal[i]
    return g


def _solve_lin_batch(A, b):
    """:func:`_solve_lin` of A (n, r, c) x = b (n, r) for every sample."""
    if A.shape[1] == A.shape[2]:
        try:
            return np.linalg.solve(A, b[..., None])[..., 0]
        except np.linalg.LinAlgError:
            pass
    return np.stack([_solve_lin(a, v) for a, v in zip(A, b)])


def _closure_C(ls, ev, R_A):
    from ..kinematics.closure import limb_residual

    fr = ev.frames[ls.index]
    return limb_residual(ls, fr, fr.p_end, R_A)


def _solve_lin(A, b):
    if A.shape[0] == A.shape[1]:
        try:
            return np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            pass
    return np.linalg.lstsq(A, b, rcond=None)[0]


def _newton(spec, ind, x0, n_iter=12):
    """Newton on the closure from x0; (x, ev) or None when it does not converge."""
    x = x0
    tol = 1e-3 * _tol.closure_position_m
    for _ in range(n_iter):
        ev = evaluate(spec, coords6(spec, ind, x), x[spec.n_dep:], jac=True)
        f = float(np.max(np.abs(ev.F), initial=0.0))
        if not np.isfinite(f):
            return None
        if f <= tol:
            return x, ev
        x = x - _solve_lin(ev.Jx(spec), ev.F)
    ev = evaluate(spec, coords6(spec, ind, x), x[spec.n_dep:], jac=True)
    f = float(np.max(np.abs(ev.F), initial=0.0))
    return (x, ev) if f <= ACCEPT_FACTOR * _tol.closure_position_m else None


#: the batched loop closure's solution of a sample is taken as its Newton start when it is
#: nearer the previous sample's predictor than half its distance to the previous solution
#: plus this (m, rad): a branch change or a wrapped angle jumps farther
CONTINUATION_SLACK = 1e-6


def _batch_x(robot, X):
    """The unknowns x (n, n_x) of the poses at the independent coordinates X (n, n_ind) by
    the batched loop closure (:func:`pkm_ked.solvers.sweep.batch_kinematics.solve_batch`,
    no per-pose fallback); NaN rows where it did not close; None if it refuses the robot."""
    from ..solvers.sweep.batch_kinematics import solve_batch

    try:
        bp = solve_batch(robot, X, fallback=False, lanes=True)
    except Exception:  # noqa: BLE001 - the per-sample Newton decides, as without the batch
        return None
    x = np.array(bp.x, dtype=float)
    x[~np.asarray(bp.reached, bool)] = np.nan
    return x


def _continues(xk, x_prev, pred) -> bool:
    """Whether the batched solution ``xk`` continues the branch of the previous sample
    ``x_prev``: closer to its predictor ``pred`` than half the step plus the slack."""
    if xk.shape != x_prev.shape or not np.all(np.isfinite(xk)):
        return False
    return float(np.max(np.abs(xk - pred))) <= (0.5 * float(np.max(np.abs(xk - x_prev)))
                                                + CONTINUATION_SLACK)


def _validated(robot, names, xk, tk, check_range):
    """validate_coords of one sample's independent values ``xk``, its error naming the time."""
    try:
        return validate_coords(robot, dict(zip(names, xk)), check_range)
    except KinematicsError as err:
        raise _at_time(err, tk) from None


def _pose_at(spec, ind, values, x, ev, tk):
    """The Pose of a closed sample, its error naming the time: a closed loop can still leave
    a telescopic joint's stroke."""
    try:
        return _build_pose(spec, ind, values, x, ev)
    except KinematicsError as err:
        raise _at_time(err, tk) from None


def _solved(robot, spec, ind, values, tk, check_range, prev):
    """A sample solved from scratch (:func:`pkm_ked.kinematics.solve_pose`, warm from the
    Pose ``prev`` first if given): (pose, x, its evaluation with the Jacobian); the error
    names the time."""
    try:
        pose = solve_pose(robot, values, check_range=check_range, initial=prev)
    except KinematicsError:
        try:
            pose = solve_pose(robot, values, check_range=check_range)
        except KinematicsError as err:
            raise _at_time(err, tk) from None
    x = _x_from_pose(spec, pose)
    return pose, x, evaluate(spec, coords6(spec, ind, x), x[spec.n_dep:], jac=True)


def _batched(robot, spec, st, X, Xd, Xdd, xb, check_range):
    """:func:`rigid_motion` when every sample's batched closure ``xb`` continues the previous
    sample's branch (the test of the per-sample loop, :func:`_continues`, on the predictors
    from the rates): each sample's Newton from ``xb``, then the rates, the bias and the
    accelerations of all samples at once; the same poses and rates as the per-sample loop.
    None when a sample does not continue (the per-sample loop decides)."""
    n = st.t.size
    names = [c.name for c in robot.pose_spec.independent]
    ind_i, dep_i = list(spec.ind_index), list(spec.dep_index)
    poses, evs = [], []
    x_all = np.empty((n, spec.n_x))
    for k in range(n):
        tk = float(st.t[k])
        ind, values = _validated(robot, names, X[k], tk, check_range)
        if k == 0:  # the first pose as the per-sample loop solves it (its branch)
            pose, x, ev = _solved(robot, spec, ind, values, tk, check_range, None)
        else:
            got = _newton(spec, ind, xb[k]) if np.all(np.isfinite(xb[k])) else None
            if got is None:
                return None
            x, ev = got
            pose = _pose_at(spec, ind, values, x, ev, tk)
        poses.append(pose)
        evs.append(ev)
        x_all[k] = x
    nd = spec.n_dep
    Jx = np.stack([ev.Jx(spec) for ev in evs])
    Jc = np.stack([ev.J6[:, ind_i] for ev in evs])
    xd = -_solve_lin_batch(Jx, np.einsum("nij,nj->ni", Jc, Xd))
    C6, C6d, C6dd = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    C6[:, ind_i], C6[:, dep_i] = X, x_all[:, :nd]
    C6d[:, ind_i], C6d[:, dep_i] = Xd, xd[:, :nd]
    R_P = np.stack([ev.R for ev in evs])
    g = _bias_batch(spec, R_P, C6, C6d, x_all[:, nd:], xd[:, nd:], evs)
    xdd = -_solve_lin_batch(Jx, np.einsum("nij,nj->ni", Jc, Xdd) + g)
    C6dd[:, ind_i], C6dd[:, dep_i] = Xdd, xdd[:, :nd]
    h = np.diff(np.asarray(st.t, dtype=float))[:, None]
    pred = x_all[:-1] + h * xd[:-1] + 0.5 * h * h * xdd[:-1]
    if not all(_continues(xb[k], x_all[k - 1], pred[k - 1]) for k in range(1, n)):
        return None
    return _bodies(robot, spec, st, poses, R_P, C6, C6d, C6dd, x_all[:, nd:], xd[:, nd:],
                   xdd[:, nd:])


def _at_time(err: KinematicsError, t: float) -> KinematicsError:
    msg = str(err).split("\n")[0]
    if err.limb is not None and msg.startswith(f"limb {err.limb!r}: "):
        msg = msg[len(f"limb {err.limb!r}: "):]
    return KinematicsError(f"at t = {t:.6g} s: {msg}", limb=err.limb, constraint=err.constraint,
                           pose=err.pose, hint=err.hint)


def rigid_motion(robot, trajectory: Trajectory, t, *, check_range: bool = True,
                 initial=None) -> RigidMotion:
    """The rigid motion of the platform and every limb link at times ``t`` (n,) s (see the
    module doc). Raises KinematicsError naming the time and the limb for a pose out of
    reach or a coordinate out of its range, ModelError for a trajectory that does not fit
    the robot."""
    check_compatible(robot, trajectory)
    spec = compile_robot(robot)
    st = trajectory.evaluate(t)
    idx = reorder(trajectory, robot)
    X, Xd, Xdd = st.x[:, idx], st.xd[:, idx], st.xdd[:, idx]
    n = st.t.size
    names = [c.name for c in robot.pose_spec.independent]
    ind_i, dep_i = list(spec.ind_index), list(spec.dep_index)
    nq = spec.n_x - spec.n_dep
    C6, C6d, C6dd = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
    poses = []
    prev = initial
    x_prev = xd_prev = xdd_prev = None
    # every sample's loop closure at once; each one still starts from the previous sample
    # (its predictor) unless the batched solution continues that sample's branch
    xb = _batch_x(robot, X) if initial is None and n > 2 else None
    if xb is not None:
        got = _batched(robot, spec, st, X, Xd, Xdd, xb, check_range)
        if got is not None:
            return got
    R_P = np.zeros((n, 3, 3))
    Q, Qd, Qdd = np.zeros((n, nq)), np.zeros((n, nq)), np.zeros((n, nq))
    for k in range(n):
        tk = float(st.t[k])
        ind, values = _validated(robot, names, X[k], tk, check_range)
        got = None
        if x_prev is not None:
            h = tk - float(st.t[k - 1])
            start = x_prev + h * xd_prev + 0.5 * h * h * xdd_prev
            if xb is not None and _continues(xb[k], x_prev, start):
                start = xb[k]
            got = _newton(spec, ind, start)
        if got is not None:
            x, ev = got
            pose = _pose_at(spec, ind, values, x, ev, tk)
        else:
            pose, x, ev = _solved(robot, spec, ind, values, tk, check_range, prev)
        poses.append(pose)
        prev = pose
        Jx, Jc = ev.Jx(spec), ev.J6[:, ind_i]
        xd = -_solve_lin(Jx, Jc @ Xd[k])
        c6 = coords6(spec, ind, x)
        c6d = coords6(spec, Xd[k], xd)
        g = _bias(spec, ev, c6, c6d, x[spec.n_dep:], xd[spec.n_dep:])
        xdd = -_solve_lin(Jx, Jc @ Xdd[k] + g)
        c6dd = coords6(spec, Xdd[k], xdd)
        C6[k], C6d[k], C6dd[k] = c6, c6d, c6dd
        x_prev, xd_prev, xdd_prev = x, xd, xdd
        R_P[k] = ev.R
        Q[k], Qd[k], Qdd[k] = x[spec.n_dep:], xd[spec.n_dep:], xdd[spec.n_dep:]
    return _bodies(robot, spec, st, poses, R_P, C6, C6d, C6dd, Q, Qd, Qdd)


def _bodies(robot, spec, st, poses, R_P, C6, C6d, C6dd, Q, Qd, Qdd) -> RigidMotion:
    """The RigidMotion of the solved samples: every body's motion at all samples at once from
    the platform's coordinates and the joint values, rates and accelerations (n, n_q)."""
    conv = robot.pose_spec.convention
    E = euler_rate_matrix(conv, C6[:, 3:])
    wP = np.einsum("nij,nj->ni", E, C6d[:, 3:])
    alP = np.einsum("nij,nj->ni", E, C6dd[:, 3:]) + _euler_bias_batch(conv, E, C6d[:, 3:])
    bodies = {PLATFORM: BodyMotion(R_P, C6[:, :3].copy(), C6d[:, :3].copy(), C6dd[:, :3].copy(),
                                   wP, alP)}
    jr, ja = {}, {}
    for ls in spec.limbs:
        q0 = ls.x_offset - spec.n_dep
        sl = slice(q0, q0 + ls.n_vars)
        frames, _ = _limb_recursion_batch(ls, Q[:, sl], Qd[:, sl], Qdd[:, sl])
        for js in ls.joints[:-1]:
            if js.n_vars:
                o = q0 + js.offset
                jr[js.joint.key] = Qd[:, o:o + js.n_vars].copy()
                ja[js.joint.key] = Qdd[:, o:o + js.n_vars].copy()
        for j, link in enumerate(ls.limb.links):
            bodies[link.key] = BodyMotion(*(np.array(f) for f in frames[j]))  # own arrays
    return RigidMotion(t=st.t, state=st, poses=poses, bodies=bodies, coords=C6, coords_d=C6d,
                       coords_dd=C6dd, joint_rates=jr, joint_accelerations=ja,
                       convention=robot.pose_spec.convention)
