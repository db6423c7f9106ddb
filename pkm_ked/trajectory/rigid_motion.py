"""Rigid-body motion of every body along a trajectory, from the kinematics.

The first time's pose is solved by :func:`pkm_ked.kinematics.solve_pose` (warm from
``initial`` if given), the others' all at once by the batched loop closure
(:func:`pkm_ked.solvers.sweep.batch_kinematics.solve_batch`; not with ``initial`` or fewer
than three times). A time takes that solution where it continues the previous time's branch
(near the second-order predictor from that time's rates), else it is solved on its own from
that predictor (the compiled Newton, :func:`pkm_ked.kinematics.kernel.newton`, then
``solve_pose`` warm from the previous pose). Then, with F(x, c) = 0 the loop-closure equations
(:mod:`pkm_ked.kinematics.closure`; x the dependent coordinates and joint variables, c the
independent coordinates):

* rates: J_x xd = -J_c cd (the closure Jacobian; :func:`pkm_ked.kinematics.rate_jacobian`);
* accelerations: J_x xdd = -J_c cdd - gamma, with gamma the velocity-product (bias) term
  d^2F/dt^2 at xdd = 0, cdd = 0: the limbs' forward recursion with qdd = 0 gives the chain
  ends' bias accelerations, the platform's is alpha = dE/dt * angle rates (E the Euler rate
  matrix) — no finite differences of poses;

all times' at once (a time solved on its own: a batch of one).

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
from ..kinematics import kernel as _kernel
from ..kinematics.chain import compile_robot
from ..kinematics.closure import coords6, evaluate
from ..kinematics.solve import ACCEPT_FACTOR, _build_pose, _x_from_pose, solve_pose, validate_coords
from ..rotations import euler_matrix, euler_rate_matrix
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
        return self.frame_motion().point(r_body)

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
        alpha = np.einsum("nij,nj->ni", E, cdd[:, 3:]) + _euler_bias(conv, E, cd[:, 3:])
        return BodyMotion(R=R, p_O=c[:, :3], v_O=cd[:, :3], a_O=cdd[:, :3], omega=omega, alpha=alpha)


def _euler_bias(conv: str, E: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """dE/dt @ rates (n, 3) for E (n, 3, 3), angle rates (n, 3): for rotations applied in
    sequence, sum_{i before j} r_i r_j e_i x e_j."""
    w = np.zeros((E.shape[0], 3))
    out = np.zeros_like(w)
    for k in _ORDER[conv]:
        e = E[:, :, k] * rates[:, k:k + 1]
        out += np.cross(w, e)
        w = w + e
    return out


def _limb_recursion(ls, q, qd, qdd):
    """Forward recursion along a limb, base fixed, at n samples (joint values q, rates qd,
    accelerations qdd (n, n_vars)): per non-closing joint its child frame's (R (n, 3, 3), p,
    v, a, omega, alpha (n, 3)), and the chain end's. The joints' steps are the serial chain's
    (:func:`pkm_ked.serial.kinematics.offset_motion` and the revolute and prismatic ones)."""
    from ..serial.kinematics import mat_vec, offset_motion, prismatic_motion, revolute_motion

    n = q.shape[0]
    R = np.broadcast_to(np.asarray(ls.R_mount, float), (n, 3, 3))
    p = np.broadcast_to(np.asarray(ls.p_mount, float), (n, 3))
    v, a, w, al = (np.zeros((n, 3)) for _ in range(4))
    out = []
    for js in ls.joints:
        R, p, v, a = offset_motion(R, p, v, a, w, al, js.R_origin, js.p_origin)
        if js.closing:
            return out, (R, p, v, a, w, al)
        o, t = js.offset, js.type
        if t == "S":
            raise ModelError(f"rigid_motion: a spherical joint inside a limb ({js.joint.key}) is not "
                             "supported", path=js.joint.key, expected="S joints only as closing joints",
                             got="S inside the chain")
        if t == "P":
            p, v, a = prismatic_motion(p, v, a, w, al, mat_vec(R, js.axis), q[:, o], qd[:, o], qdd[:, o])
        elif t in ("R", "U"):  # U: about its first axis, then its second in the frame after
            for k, axis in enumerate((js.axis, js.axis2) if t == "U" else (js.axis,)):
                R, w, al = revolute_motion(R, w, al, mat_vec(R, axis), axis, q[:, o + k], qd[:, o + k],
                                           qdd[:, o + k])
        out.append((R, p, v, a, w, al))
    return out, None  # pragma: no cover - a limb always ends with its closing joint


def _bias(spec, R, C6, C6d, Q, Qd, evs):
    """gamma (n, n_res): d^2F/dt^2 at zero second derivatives, at n samples: R (n, 3, 3) the
    platform rotations, C6, C6d (n, 6) the pose coordinates and rates, Q, Qd (n, n_q) the
    joint values and rates, ``evs`` the samples' closure evaluations (for fixed closing
    joints)."""
    from ..serial.kinematics import cross, mat_const, mat_vec

    def dot(a, b):
        return np.einsum("ni,ni->n", a, b)

    conv = spec.robot.pose_spec.convention
    n = C6.shape[0]
    E = euler_rate_matrix(conv, C6[:, 3:])
    wP = np.einsum("nij,nj->ni", E, C6d[:, 3:])
    alP = _euler_bias(conv, E, C6d[:, 3:])
    g = np.zeros((n, spec.n_res))
    for ls in spec.limbs:
        q0 = ls.x_offset - spec.n_dep
        sl = slice(q0, q0 + ls.n_vars)
        _, (R_E, _, _, a_E, wE, al_E) = _limb_recursion(ls, Q[:, sl], Qd[:, sl], np.zeros_like(Q[:, sl]))
        r = mat_vec(R, ls.p_po)
        aA = cross(alP, r) + cross(wP, cross(wP, r))
        r0 = ls.r_offset
        g[:, r0:r0 + 3] = a_E - aA
        js = ls.closing
        R_A = mat_const(R, ls.R_po)
        dal = al_E - alP
        if js.type in ("U", "R"):
            pairs = ([(mat_vec(R_E, js.axis), mat_vec(R_A, js.axis2))] if js.type == "U" else
                     [(mat_vec(R_E, e), mat_vec(R_A, js.axis)) for e in ls.E_perp])
            for k, (u, w) in enumerate(pairs):
                wu, ww = cross(wE, u), cross(wP, w)
                g[:, r0 + 3 + k] = (dot(cross(u, w), dal) + dot(cross(wE, wu), w)
                                    + 2.0 * dot(wu, ww) + dot(u, cross(wP, ww)))
        elif js.type == "fixed":
            from ..kinematics.closure import limb_residual

            for i in range(n):
                fr = evs[i].frames[ls.index]
                _, C = limb_residual(ls, fr, fr.p_end, R_A[i])
                g[i, r0 + 3:r0 + 6] = C @ dal[i]
    return g


def _solve_lin(A, b):
    """x (n, c) with A x = b for A (n, r, c), b (n, r): LU where square and regular, else
    least squares (per sample)."""
    if A.shape[1] == A.shape[2]:
        try:
            return np.linalg.solve(A, b[..., None])[..., 0]
        except np.linalg.LinAlgError:
            pass
    return np.stack([np.linalg.lstsq(a, v, rcond=None)[0] for a, v in zip(A, b)])


def _rates(spec, X, Xd, Xdd, x, evs):
    """Rates and accelerations of n closed samples: independent coordinates X and their
    rates Xd, Xdd (n, n_ind), unknowns x (n, n_x), the closure evaluations ``evs`` (with the
    Jacobians). Returns xd, xdd (n, n_x) and the six pose coordinates C6, C6d, C6dd (n, 6)."""
    n, nd = x.shape[0], spec.n_dep
    ind_i, dep_i = list(spec.ind_index), list(spec.dep_index)
    Jx = np.stack([ev.Jx(spec) for ev in evs])
    Jc = np.stack([ev.J6[:, ind_i] for ev in evs])
    xd = -_solve_lin(Jx, np.einsum("nij,nj->ni", Jc, Xd))
    C6, C6d, C6dd = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    C6[:, ind_i], C6[:, dep_i] = X, x[:, :nd]
    C6d[:, ind_i], C6d[:, dep_i] = Xd, xd[:, :nd]
    g = _bias(spec, np.stack([ev.R for ev in evs]), C6, C6d, x[:, nd:], xd[:, nd:], evs)
    xdd = -_solve_lin(Jx, np.einsum("nij,nj->ni", Jc, Xdd) + g)
    C6dd[:, ind_i], C6dd[:, dep_i] = Xdd, xdd[:, :nd]
    return xd, xdd, C6, C6d, C6dd


#: the batched loop closure's solution of a sample is taken when it is nearer the previous
#: sample's predictor than half its distance to the previous solution plus this (m, rad):
#: a branch change or a wrapped angle jumps farther
CONTINUATION_SLACK = 1e-6


def _batch_x(robot, X):
    """The unknowns x (n, n_x) of the poses at the independent coordinates X (n, n_ind) by
    the batched loop closure (:func:`pkm_ked.solvers.sweep.batch_kinematics.solve_batch`,
    no per-pose fallback); NaN rows where it did not close; None if it refuses the robot."""
    from ..solvers.sweep.batch_kinematics import solve_batch

    try:
        bp = solve_batch(robot, X, fallback=False, limbs="none")
    except Exception:  # noqa: BLE001 - the per-sample Newton decides, as without the batch
        return None
    x = np.array(bp.x, dtype=float)
    x[~np.asarray(bp.reached, bool)] = np.nan
    return x


def _continues(xk, x_prev, pred) -> bool:
    """Whether the batched solution ``xk`` continues the branch of the previous sample
    ``x_prev``: closer to its predictor ``pred`` than half the step plus the slack."""
    if not np.all(np.isfinite(xk)):
        return False
    return float(np.max(np.abs(xk - pred))) <= (0.5 * float(np.max(np.abs(xk - x_prev)))
                                                + CONTINUATION_SLACK)


def _validated(robot, names, X, t, check_range):
    """validate_coords of every sample's independent values X (n, n_ind) in time order, up
    to the first that fails: [(ind, values)] and that one's error naming its time (or None)."""
    out = []
    for xk, tk in zip(X, t):
        try:
            out.append(validate_coords(robot, dict(zip(names, xk)), check_range))
        except KinematicsError as err:
            return out, _at_time(err, float(tk))
    return out, None


def _pose_at(spec, ind, values, x, ev, tk):
    """The Pose of a closed sample, its error naming the time: a closed loop can still leave
    a telescopic joint's stroke."""
    try:
        return _build_pose(spec, ind, values, x, ev)
    except KinematicsError as err:
        raise _at_time(err, tk) from None


def _evaluation(spec, ind, x):
    """The closure evaluation (with the Jacobians) of a closed sample."""
    return evaluate(spec, coords6(spec, ind, x), x[spec.n_dep:], jac=True)


#: Newton steps from a sample's predictor before the sample is solved from scratch
NEWTON_STEPS = 12


def _solved(robot, spec, ind, values, tk, check_range, prev, start):
    """A sample the batched closure does not continue: the compiled Newton
    (:func:`pkm_ked.kinematics.kernel.newton`) from the predictor ``start`` (n_x,) if given,
    else (or where it does not close the loops) :func:`pkm_ked.kinematics.solve_pose`, warm
    from the Pose ``prev`` first if given. (pose, x, its evaluation); the error names the time."""
    if start is not None and np.all(np.isfinite(start)):
        xs, _, f, _ = _kernel.newton(_kernel.kernel_spec(spec), ind[None], start[None], NEWTON_STEPS)
        if f[0] <= ACCEPT_FACTOR * _tol.closure_position_m:
            x = xs[0]
            ev = _evaluation(spec, ind, x)
            return _pose_at(spec, ind, values, x, ev, tk), x, ev
    try:
        pose = solve_pose(robot, values, check_range=check_range, initial=prev)
    except KinematicsError:
        try:
            pose = solve_pose(robot, values, check_range=check_range)
        except KinematicsError as err:
            raise _at_time(err, tk) from None
    x = _x_from_pose(spec, pose)
    return pose, x, _evaluation(spec, ind, x)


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
    tt = np.asarray(st.t, dtype=float)
    names = [c.name for c in robot.pose_spec.independent]
    # samples are taken in time order: the first failing one's error is raised, after every
    # earlier sample is solved (one of those may fail first)
    samples, range_error = _validated(robot, names, X, tt, check_range)
    n = len(samples)
    x, xd, xdd = (np.empty((n, spec.n_x)) for _ in range(3))
    C6, C6d, C6dd = (np.empty((n, 6)) for _ in range(3))
    poses, evs = [None] * n, [None] * n
    if n:
        ind, values = samples[0]
        poses[0], x[0], evs[0] = _solved(robot, spec, ind, values, float(tt[0]), check_range, initial, None)
    # every sample's loop closure at once: a sample takes it where it continues the previous
    # sample's branch (its predictor), else it is solved on its own from that predictor
    xb = _batch_x(robot, X[:n]) if initial is None and len(X) > 2 and n else None
    # the samples whose x is known before the loop: the first, and every one the batch closed
    # (the loop below keeps those that continue the previous sample's branch)
    known = np.zeros(n, bool)
    known[:1] = True
    if xb is not None:
        known[1:] = np.all(np.isfinite(xb[1:]), axis=1)
        for k in np.flatnonzero(known)[1:]:
            x[k] = xb[k]
            evs[k] = _evaluation(spec, samples[k][0], x[k])
    rows = np.flatnonzero(known)
    if rows.size:  # their rates, bias and accelerations at once
        xd[rows], xdd[rows], C6[rows], C6d[rows], C6dd[rows] = _rates(
            spec, X[rows], Xd[rows], Xdd[rows], x[rows], [evs[k] for k in rows])
    for k in range(1, n):
        tk = float(tt[k])
        ind, values = samples[k]
        h = tk - float(tt[k - 1])
        pred = x[k - 1] + h * xd[k - 1] + 0.5 * h * h * xdd[k - 1]
        if known[k] and _continues(x[k], x[k - 1], pred):
            poses[k] = _pose_at(spec, ind, values, x[k], evs[k], tk)
            continue
        poses[k], x[k], evs[k] = _solved(robot, spec, ind, values, tk, check_range, poses[k - 1], pred)
        r = slice(k, k + 1)
        xd[r], xdd[r], C6[r], C6d[r], C6dd[r] = _rates(spec, X[r], Xd[r], Xdd[r], x[r], [evs[k]])
    if range_error is not None:
        raise range_error
    nd = spec.n_dep
    R_P = np.stack([ev.R for ev in evs]) if n else np.zeros((0, 3, 3))
    return _bodies(robot, spec, st, poses, R_P, C6, C6d, C6dd, x[:, nd:], xd[:, nd:], xdd[:, nd:])


def _bodies(robot, spec, st, poses, R_P, C6, C6d, C6dd, Q, Qd, Qdd) -> RigidMotion:
    """The RigidMotion of the solved samples: every body's motion at all samples at once from
    the platform's coordinates and the joint values, rates and accelerations (n, n_q)."""
    conv = robot.pose_spec.convention
    E = euler_rate_matrix(conv, C6[:, 3:])
    wP = np.einsum("nij,nj->ni", E, C6d[:, 3:])
    alP = np.einsum("nij,nj->ni", E, C6dd[:, 3:]) + _euler_bias(conv, E, C6d[:, 3:])
    bodies = {PLATFORM: BodyMotion(R_P, C6[:, :3].copy(), C6d[:, :3].copy(), C6dd[:, :3].copy(),
                                   wP, alP)}
    jr, ja = {}, {}
    for ls in spec.limbs:
        q0 = ls.x_offset - spec.n_dep
        sl = slice(q0, q0 + ls.n_vars)
        frames, _ = _limb_recursion(ls, Q[:, sl], Qd[:, sl], Qdd[:, sl])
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
