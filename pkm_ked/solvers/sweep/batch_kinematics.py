"""Vectorized pose solve: the loop closure of many poses at once, on a leading batch axis.

The same unknowns, residuals and analytic Jacobian as :mod:`pkm_ked.kinematics.closure`
(x = [dependent pose coordinates, joint variables]; S closing joints 3 equations, U 4, R 5,
fixed 6), evaluated for N poses with numpy on stacked (N, ...) arrays, and solved by a
batched Newton iteration (``np.linalg.solve`` on (N, n_x, n_x)) with a per-pose
backtracking line search:

1. initial guess: dependent positions 0, dependent angles those closest to the home
   orientation (the vectorized :func:`pkm_ked.kinematics.solve.dependent_guess`), joint
   variables those of the home pose (its assembly branch);
2. poses that do not converge are retried by continuation from home (straight path in the
   independent coordinates, 8 steps, vectorized);
3. any left are solved one by one by :func:`pkm_ked.kinematics.solve_pose` (its closed
   forms and continuation); those it declares out of reach are *unreachable*.

Every step depends on the pose alone (never on its neighbours in the batch), so a pose
gets bit-identical results whatever chunk it is solved in.

The result, :class:`BatchPoses`, holds per pose the platform frame, every joint's frames and
centre (parent, child, intermediate U frame, spring frame), every link's end points and
element frame and each limb's frame, with the conventions of :mod:`pkm_ked.kinematics.state`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import KinematicsError
from ...kinematics.chain import LimbSpec, RobotSpec, compile_robot
from ...kinematics.spring_frames import limb_frame_index, spring_rotations
from ...kinematics.state import PARALLEL_SIN
from ...kinematics.telescopic import stroke_violation, telescopic_joints
from ...model.robot import ElasticLink
from ...rotations import euler_matrix, euler_rate_matrix
from ...tolerances import tolerances as _tol
from . import fastkin as _fastkin

__all__ = ["BatchLimb", "BatchPoses", "solve_batch", "pose_from_batch", "rodrigues", "hat_b"]

#: a pose is accepted when its max closure residual is below this (m, rad)
ACCEPT = 1e3 * _tol.closure_position_m
#: Newton iterations of the direct solve and of each continuation step
MAX_NEWTON = 30
CONT_STEPS = 8


# ------------------------------------------------------------------ batched small-matrix helpers

def hat_b(w: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) skew matrices."""
    H = np.zeros(w.shape[:-1] + (3, 3))
    H[..., 0, 1], H[..., 0, 2] = -w[..., 2], w[..., 1]
    H[..., 1, 0], H[..., 1, 2] = w[..., 2], -w[..., 0]
    H[..., 2, 0], H[..., 2, 1] = -w[..., 1], w[..., 0]
    return H


def rodrigues(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) by ``angle`` (N,) about the fixed unit ``axis`` (3,)."""
    x, y, z = (float(v) for v in axis)
    c, s = np.cos(angle), np.sin(angle)
    C = 1.0 - c
    R = np.empty(angle.shape + (3, 3))
    R[..., 0, 0] = c + x * x * C
    R[..., 0, 1] = x * y * C - z * s
    R[..., 0, 2] = x * z * C + y * s
    R[..., 1, 0] = y * x * C + z * s
    R[..., 1, 1] = c + y * y * C
    R[..., 1, 2] = y * z * C - x * s
    R[..., 2, 0] = z * x * C - y * s
    R[..., 2, 1] = z * y * C + x * s
    R[..., 2, 2] = c + z * z * C
    return R


def _exp_b(w: np.ndarray) -> np.ndarray:
    t = np.linalg.norm(w, axis=-1)
    K = hat_b(w)
    small = t < 1e-8
    ts = np.where(small, 1.0, t)
    a = np.where(small, 1.0, np.sin(ts) / ts)
    b = np.where(small, 0.5, (1.0 - np.cos(ts)) / ts**2)
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def _left_jac_b(w: np.ndarray) -> np.ndarray:
    t = np.linalg.norm(w, axis=-1)
    K = hat_b(w)
    small = t < 1e-6
    ts = np.where(small, 1.0, t)
    a = np.where(small, 0.5, (1.0 - np.cos(ts)) / ts**2)
    b = np.where(small, 1.0 / 6.0, (ts - np.sin(ts)) / ts**3)
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def _log_b(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (N, 3) of rotations (N, 3, 3) (angles below pi - 1e-6)."""
    c = np.clip(0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0), -1.0, 1.0)
    v = 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                        R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    s = np.linalg.norm(v, axis=-1)
    t = np.arctan2(s, c)
    small = t < 1e-6
    f = np.where(small, 1.0 + t**2 / 6.0, t / np.where(small, 1.0, s))
    return v * f[..., None]


def _left_jac_inv_b(w: np.ndarray) -> np.ndarray:
    t = np.linalg.norm(w, axis=-1)
    K = hat_b(w)
    small = t < 1e-6
    ts = np.where(small, 1.0, t)
    coef = np.where(small, 1.0 / 12.0,
                    (1.0 / ts**2) * (1.0 - (ts * np.sin(ts)) / (2.0 * (1.0 - np.cos(ts)))))
    return np.eye(3) - 0.5 * K + coef[..., None, None] * (K @ K)


def _signed_angle_b(axis: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    u_p = u - (u @ axis)[..., None] * axis
    v_p = v - (v @ axis)[..., None] * axis
    return np.arctan2(np.cross(u_p, v_p) @ axis, np.einsum("...i,...i->...", u_p, v_p))


def _mv(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R (N, 3, 3) times v (3,) or (N, 3)."""
    if v.ndim == 1:
        return R @ v
    return np.einsum("nij,nj->ni", R, v)


# ------------------------------------------------------------------------------- results

@dataclass
class BatchLimb:
    """One limb at N poses (base frame). ``nj`` joints (the closing one last), ``nl`` links.

    ``p_parent``, ``p_child`` (N, nj, 3): the joint frame's origin and the joint centre;
    ``R_parent``, ``R_child``, ``R_mid``, ``R_spring`` (N, nj, 3, 3); ``R_spring_rot`` (N, nj,
    3, 3) the rotational springs' frames (``R_spring``: the translational ones'); ``q`` (N, n_vars);
    ``link_start``, ``link_end`` (N, nl, 3), ``R_link`` (N, nl, 3, 3); ``R_limb`` (N, 3, 3)."""

    name: str
    p_parent: np.ndarray
    p_child: np.ndarray
    R_parent: np.ndarray
    R_child: np.ndarray
    R_mid: np.ndarray
    R_spring: np.ndarray
    q: np.ndarray
    link_start: np.ndarray
    link_end: np.ndarray
    R_link: np.ndarray
    R_limb: np.ndarray
    R_spring_rot: np.ndarray


@dataclass
class BatchPoses:
    """N solved poses. ``ind`` (N, n_ind) the independent coordinates (PoseSpec.independent
    order); ``coords`` (N, 6) all six (PoseSpec.names order); ``x`` (N, n_x) the solver's
    unknowns; ``p_platform`` (N, 3), ``R_platform`` (N, 3, 3), ``p_ref`` (N, 3);
    ``reached`` (N,) bool; ``residual`` (N,) max closure residual; ``rcond`` (N,)
    1/(|J|_F |J^-1|_F) of the closure Jacobian J w.r.t. x (an estimate of sigma_min/sigma_max); ``limbs`` per limb
    :class:`BatchLimb` (rows of unreached poses hold the last iterate)."""

    spec: RobotSpec
    ind: np.ndarray
    coords: np.ndarray
    x: np.ndarray
    p_platform: np.ndarray
    R_platform: np.ndarray
    p_ref: np.ndarray
    reached: np.ndarray
    residual: np.ndarray
    rcond: np.ndarray
    limbs: list
    messages: dict
    #: lane frames (see solve_batch(lanes=True)); None otherwise
    lanes: object = None
    #: (N,) True where a telescopic joint is outside its stroke (None: not checked, no limbs)
    stroke: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.ind.shape[0])


# ----------------------------------------------------------------------- forward kinematics

def _limb_fk(ls: LimbSpec, q: np.ndarray, N: int):
    """Frames of limb ``ls`` at joint variables q (N, n_vars): lists per joint."""
    R = np.broadcast_to(ls.R_mount, (N, 3, 3))
    p = np.broadcast_to(ls.p_mount, (N, 3))
    pp, pc, Rp, Rc, Rm = [], [], [], [], []
    for js in ls.joints:
        if not js.zero_p:
            p = p + R @ js.p_origin
        if not js.identity_R:
            R = R @ js.R_origin
        pp.append(p)
        Rp.append(R)
        if js.closing:
            pc.append(p)
            Rc.append(R)
            Rm.append(R)
            break
        qj = q[:, js.offset:js.offset + js.n_vars]
        t = js.type
        if t == "P":
            p_new, R_new, R_mid = p + (R @ js.axis) * qj[:, :1], R, R
        elif t == "R":
            R_new = R @ rodrigues(js.axis, qj[:, 0])
            p_new, R_mid = p, R_new
        elif t == "U":
            R_mid = R @ rodrigues(js.axis, qj[:, 0])
            R_new = R_mid @ rodrigues(js.axis2, qj[:, 1])
            p_new = p
        elif t == "S":
            R_new = R @ _exp_b(qj)
            p_new, R_mid = p, R_new
        else:
            p_new, R_new, R_mid = p, R, R
        pc.append(p_new)
        Rc.append(R_new)
        Rm.append(R_mid)
        R, p = R_new, p_new
    return pp, pc, Rp, Rc, Rm


def _platform(spec: RobotSpec, c6: np.ndarray):
    conv = spec.robot.pose_spec.convention
    return c6[:, :3], euler_matrix(conv, c6[:, 3:]), euler_rate_matrix(conv, c6[:, 3:])


def _coords6(spec: RobotSpec, ind: np.ndarray, x: np.ndarray) -> np.ndarray:
    c = np.empty((ind.shape[0], 6))
    c[:, list(spec.ind_index)] = ind
    c[:, list(spec.dep_index)] = x[:, :spec.n_dep]
    return c


def _evaluate(spec: RobotSpec, ind: np.ndarray, x: np.ndarray, jac: bool):
    """Residuals F (N, n_res) and, if ``jac``, J_x (N, n_res, n_x); plus the frames."""
    N = x.shape[0]
    c6 = _coords6(spec, ind, x)
    p, R, E = _platform(spec, c6)
    F = np.empty((N, spec.n_res))
    J = np.zeros((N, spec.n_res, spec.n_x)) if jac else None
    dep = list(spec.dep_index)
    frames = []
    for ls in spec.limbs:
        q = x[:, ls.x_offset:ls.x_offset + ls.n_vars]
        fr = _limb_fk(ls, q, N)
        frames.append(fr)
        pp, pc, Rp, Rc, Rm = fr
        R_A = R @ ls.R_po
        r_arm = _mv(R, ls.p_po)
        p_E, R_E = pp[-1], Rp[-1]
        js = ls.closing
        r0, r3, r1 = ls.r_offset, ls.r_offset + 3, ls.r_offset + ls.n_closure
        F[:, r0:r3] = p_E - (p + r_arm)
        C = None
        if js.type == "U":
            u, w = R_E @ js.axis, R_A @ js.axis2
            F[:, r3] = np.einsum("ni,ni->n", u, w) - js.axis @ js.axis2
            C = np.cross(u, w)[:, None, :]
        elif js.type == "R":
            w = R_A @ js.axis
            Er = np.einsum("jk,nik->nji", ls.E_perp, R_E)  # rows R_E e_j
            F[:, r3:r1] = np.einsum("nji,ni->nj", Er, w)
            C = np.cross(Er, w[:, None, :])
        elif js.type == "fixed":
            rv = _log_b(np.swapaxes(R_E, -1, -2) @ R_A)
            F[:, r3:r1] = rv
            C = -_left_jac_inv_b(rv) @ np.swapaxes(R_E, -1, -2)
        if not jac:
            continue
        # chain-end twists (N, 6, n_vars)
        T = np.zeros((N, 6, ls.n_vars))
        for k, jsk in enumerate(ls.joints):
            if jsk.closing or jsk.n_vars == 0:
                continue
            o = jsk.offset
            if jsk.type == "P":
                T[:, :3, o] = Rp[k] @ jsk.axis
                continue
            if jsk.type == "R":
                W = (Rp[k] @ jsk.axis)[:, :, None]
            elif jsk.type == "U":
                W = np.stack([Rp[k] @ jsk.axis, Rm[k] @ jsk.axis2], axis=-1)
            else:
                W = Rp[k] @ _left_jac_b(q[:, o:o + 3])
            m = W.shape[-1]
            T[:, 3:, o:o + m] = W
            d = pc[k] - p_E
            T[:, :3, o:o + m] = np.cross(d[:, :, None], W, axisa=1, axisb=1, axisc=1)
        cols = slice(ls.x_offset, ls.x_offset + ls.n_vars)
        J[:, r0:r3, cols] = T[:, :3]
        J6 = np.zeros((N, ls.n_closure, 6))
        J6[:, :3, :3] = -np.eye(3)
        J6[:, :3, 3:] = hat_b(r_arm) @ E
        if C is not None:
            J[:, r3:r1, cols] = C @ T[:, 3:]
            J6[:, 3:, 3:] = -C @ E
        J[:, r0:r1, :spec.n_dep] = J6[:, :, dep]
    return F, J, frames, (p, R, c6)


# --------------------------------------------------------------------------- initial guess

def _dependent_guess(spec: RobotSpec, ind: np.ndarray) -> np.ndarray:
    """Vectorized :func:`pkm_ked.kinematics.solve.dependent_guess` (N, n_dep)."""
    from ...kinematics.solve import _reference_rotation

    N = ind.shape[0]
    out = np.zeros((N, spec.n_dep))
    dep_ang = [k for k, i in enumerate(spec.dep_index) if i >= 3]
    if not dep_ang:
        return out
    conv = spec.robot.pose_spec.convention
    R_ref = _reference_rotation(spec)
    cols = [spec.dep_index[k] - 3 for k in dep_ang]
    grid = np.stack(np.meshgrid(*[np.arange(8) * (np.pi / 4) - np.pi] * len(cols), indexing="ij"),
                    axis=-1).reshape(-1, len(cols))
    base = _coords6(spec, ind, out)[:, 3:]
    angles = np.repeat(base[:, None, :], len(grid), axis=1)
    angles[:, :, cols] = grid[None]
    cost = np.sum((euler_matrix(conv, angles) - R_ref) ** 2, axis=(-2, -1))
    a = angles[np.arange(N), np.argmin(cost, axis=1)]
    from ...rotations import euler_derivatives

    for _ in range(8):
        D = euler_derivatives(conv, a)[:, cols]  # (N, k, 3, 3)
        r = (euler_matrix(conv, a) - R_ref).reshape(N, 9)
        Jm = np.swapaxes(D.reshape(N, len(cols), 9), 1, 2)  # (N, 9, k)
        JtJ = np.swapaxes(Jm, 1, 2) @ Jm
        step = np.linalg.solve(JtJ, np.einsum("nik,ni->nk", Jm, r)[..., None])[..., 0]
        a[:, cols] -= step
        if np.max(np.abs(step)) < 1e-12:
            break
    out[:, dep_ang] = a[:, cols]
    return out


# -------------------------------------------------------------------------------- Newton

def _newton(spec: RobotSpec, ind: np.ndarray, x: np.ndarray, iters: int):
    """Batched Newton: full steps, halved (up to 6 times) for the poses whose residual grew;
    a pose stops when converged or when no step reduces its residual. Returns (x, max |F|)."""
    F, J, _, _ = _evaluate(spec, ind, x, jac=True)
    f = np.max(np.abs(F), axis=1)
    tol = 1e-3 * _tol.closure_position_m
    active = np.isfinite(f) & (f > tol)
    for _ in range(iters):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        try:
            dx = np.linalg.solve(J[idx], F[idx][..., None])[..., 0]
        except np.linalg.LinAlgError:
            dx = np.stack([np.linalg.lstsq(J[i], F[i], rcond=None)[0] for i in idx])
        step = 1.0
        todo = idx
        d_todo = dx
        for _halving in range(7):
            xt = x[todo] - step * d_todo
            Ft, Jt, _, _ = _evaluate(spec, ind[todo], xt, jac=True)
            ft = np.max(np.abs(Ft), axis=1)
            good = np.isfinite(ft) & (ft < f[todo])
            g = todo[good]
            x[g], F[g], J[g], f[g] = xt[good], Ft[good], Jt[good], ft[good]
            todo, d_todo = todo[~good], d_todo[~good]
            if todo.size == 0:
                break
            step *= 0.5
        active[todo] = False  # no step reduced the residual: stalled
        active &= f > tol
    return x, f


def _home_x(spec: RobotSpec):
    from ...kinematics.solve import _x_from_pose, solve_pose

    home = solve_pose(spec.robot, check_stroke=False)  # the Newton start: closure only
    ind = np.array([home.independent[c.name] for c in spec.robot.pose_spec.independent])
    return ind, _x_from_pose(spec, home)


_HOME: dict = {}


def _home(spec: RobotSpec):
    key = id(spec)
    hit = _HOME.get(key)
    if hit is None or hit[0] is not spec:
        hit = (spec, *_home_x(spec))
        _HOME[key] = hit
    return hit[1], hit[2]


def solve_batch(robot, ind: np.ndarray, *, fallback: bool = True, lanes: bool = False) -> BatchPoses:
    """Solve the loop closure of N poses given their independent coordinates ``ind``
    (N, n_ind) in ``robot.pose_spec.independent`` order (SI). See the module doc.

    ``lanes``: on the lane path (:mod:`.fastkin`), skip the per-limb stacked states
    (``limbs`` is then empty) and attach the lane frames as ``bp.lanes`` =
    (frames per limb, platform p, R) instead (None off the lane path)."""
    spec = compile_robot(robot)
    ind = np.ascontiguousarray(np.asarray(ind, dtype=float).reshape(-1, len(spec.ind_index)))
    N = ind.shape[0]
    home_ind, home_x = _home(spec)
    x = np.repeat(home_x[None, :], N, axis=0)
    finite = np.all(np.isfinite(ind), axis=1)
    x[~finite] = home_x
    ind_safe = np.where(finite[:, None], ind, home_ind)
    fast = _fastkin.supported(spec)
    if fast:
        fs = _fastkin.fast_spec(spec, home_ind, home_x)
        from ...kinematics.solve import _reference_rotation

        x[:, :spec.n_dep] = _fastkin.dependent_guess_fast(fs, ind_safe, _reference_rotation(spec))
        x, f = _fastkin.newton_fast(fs, ind_safe, x, MAX_NEWTON, 1e-3 * _tol.closure_position_m)
    else:
        x[:, :spec.n_dep] = _dependent_guess(spec, ind_safe)
        x, f = _newton(spec, ind_safe, x, MAX_NEWTON)
    bad = np.flatnonzero(~(f <= ACCEPT) & finite)
    messages: dict = {}
    if bad.size:  # continuation from home, vectorized
        xb = np.repeat(home_x[None, :], bad.size, axis=0)
        fb = np.zeros(bad.size)
        for s in range(1, CONT_STEPS + 1):
            t = s / CONT_STEPS
            xb, fb = _newton(spec, home_ind + t * (ind[bad] - home_ind), xb, 8 if s < CONT_STEPS else MAX_NEWTON)
        ok = fb <= ACCEPT
        x[bad[ok]], f[bad[ok]] = xb[ok], fb[ok]
        bad = bad[~ok]
    if bad.size and fallback:  # one by one, with the scalar solver's closed forms
        from ...kinematics.solve import _x_from_pose, solve_pose

        names = [c.name for c in robot.pose_spec.independent]
        for i in bad:
            try:
                pose = solve_pose(robot, dict(zip(names, ind[i])), check_range=False)
            except KinematicsError as err:
                messages[int(i)] = str(err).splitlines()[0]
                continue
            xi = _x_from_pose(spec, pose)
            xi, fi = _newton(spec, ind[i:i + 1], xi[None, :], 4)
            x[i], f[i] = xi[0], fi[0]
    reached = (f <= ACCEPT) & finite
    for i in np.flatnonzero(~reached):
        messages.setdefault(int(i), "pose out of reach: the loops do not close")
    if fast:
        frames, (p, R, c6), rcond, lane = _final_fast(fs, ind_safe, x, stacked=not lanes)
        if lanes:
            p_ref = p + _mv(R, np.asarray(robot.platform.reference_point, float))
            bp = BatchPoses(spec=spec, ind=ind, coords=c6, x=x, p_platform=p, R_platform=R, p_ref=p_ref,
                            reached=reached, residual=f, rcond=rcond, limbs=[], messages=messages)
            bp.lanes = lane
            return bp
    else:
        F, J, frames, (p, R, c6) = _evaluate(spec, ind_safe, x, jac=True)
        rcond = _rcond_frobenius(J)
    limbs = [_limb_state(ls, fr, x[:, ls.x_offset:ls.x_offset + ls.n_vars], p, R)
             for ls, fr in zip(spec.limbs, frames)]
    p_ref = p + _mv(R, np.asarray(robot.platform.reference_point, float))
    stroke = _stroke_check(spec, limbs, reached, messages)
    return BatchPoses(spec=spec, ind=ind, coords=c6, x=x, p_platform=p, R_platform=R, p_ref=p_ref,
                      reached=reached, residual=f, rcond=rcond, limbs=limbs, messages=messages,
                      stroke=stroke)


def _stroke_check(spec, limbs, reached, messages) -> np.ndarray:
    """(N,) True where a reached pose puts a telescopic joint outside its stroke; the first
    such joint's condition goes into ``messages`` (see :mod:`pkm_ked.kinematics.telescopic`)."""
    bad = np.zeros(reached.shape[0], bool)
    for ls, bl in zip(spec.limbs, limbs):
        for k in telescopic_joints(ls.limb):
            s = np.linalg.norm(bl.link_end[:, k] - bl.link_start[:, k], axis=-1)
            L_c = np.linalg.norm(bl.link_end[:, k - 1] - bl.link_start[:, k - 1], axis=-1)
            joint = ls.limb.joints[k]
            viol = stroke_violation(joint, s, L_c) & reached & ~bad
            for i in np.flatnonzero(viol):
                messages[int(i)] = f"limb {ls.name!r}: " + stroke_violation(joint, float(s[i]), float(L_c[i]))
            bad |= viol
    return bad


def _final_fast(fs, ind: np.ndarray, x: np.ndarray, stacked: bool = True):
    """Frames (stacked (N, ...) arrays), platform and rcond at the solution, lane layout."""
    from . import lanes as L

    N = x.shape[0]
    F, J, frames_l, (p_l, R_l, c6_l) = _fastkin.evaluate_fast(fs, L.lanes_of(ind), L.lanes_of(x), True)
    rcond = _rcond_lanes(fs, J, N)
    frames = []
    for fr in (frames_l if stacked else ()):
        pp, pc, Rp, Rc, Rm = fr
        frames.append(([L.stack_vec([L.full(a, N) for a in v], N) for v in pp],
                       [L.stack_vec([L.full(a, N) for a in v], N) for v in pc],
                       [L.stack_mat([[L.full(a, N) for a in r] for r in M], N) for M in Rp],
                       [L.stack_mat([[L.full(a, N) for a in r] for r in M], N) for M in Rc],
                       [L.stack_mat([[L.full(a, N) for a in r] for r in M], N) for M in Rm]))
    p = L.stack_vec([L.full(a, N) for a in p_l], N)
    R = L.stack_mat([[L.full(a, N) for a in r] for r in R_l], N)
    c6 = L.stack_vec([L.full(a, N) for a in c6_l], N)
    return frames, (p, R, c6), rcond, (frames_l, p_l, R_l)


def _rcond_lanes(fs, J: list, N: int) -> np.ndarray:
    """:func:`_rcond_frobenius` of a lane Jacobian: the inverse by the fixed-pivot
    elimination; poses with small pivots (or not finite) recomputed the stacked way."""
    from . import lanes as L

    inv, worst = L.ge_inverse(J, fs.seq, fs.piv_ref)
    nj = np.zeros(N)
    for row in J:
        for a in row:
            if a.__class__ is float:
                nj += a * a
            else:
                nj += a * a
    ni = np.zeros(N)
    for row in inv:
        for a in row:
            ni += a * a if a.__class__ is not float else a * a
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 1.0 / np.sqrt(nj * ni)
    redo = np.flatnonzero(~(worst >= _fastkin.PIVOT_RATIO) | ~np.isfinite(out))
    if redo.size:
        Jm = L.stack_mat([[L.full(a, N)[redo] for a in row] for row in J], redo.size)
        out[redo] = _rcond_frobenius(Jm)
    return np.nan_to_num(out)


def _rcond_frobenius(J: np.ndarray) -> np.ndarray:
    """1 / (|J|_F |J^-1|_F) per pose (0 where singular or not finite): a cheap estimate of
    sigma_min / sigma_max, smaller than it by at most the factor n (n = J's size)."""
    N = J.shape[0]
    out = np.zeros(N)
    fin = np.all(np.isfinite(J), axis=(1, 2))
    idx = np.flatnonzero(fin)
    if idx.size == 0:
        return out
    Ji = J[idx]
    try:
        inv = np.linalg.inv(Ji)
        out[idx] = 1.0 / (np.linalg.norm(Ji, axis=(1, 2)) * np.linalg.norm(inv, axis=(1, 2)))
    except np.linalg.LinAlgError:
        for k, i in enumerate(idx):
            try:
                out[i] = 1.0 / (np.linalg.norm(Ji[k]) * np.linalg.norm(np.linalg.inv(Ji[k])))
            except np.linalg.LinAlgError:
                out[i] = 0.0
    return np.nan_to_num(out)


# ---------------------------------------------------------------------------- joint/link state

def _closing_mid(js, R_par: np.ndarray, R_A: np.ndarray) -> np.ndarray:
    if js.type != "U":
        return R_A
    M = np.swapaxes(R_par, -1, -2) @ R_A
    q1 = _signed_angle_b(js.axis, np.broadcast_to(js.axis2, (M.shape[0], 3)), M @ js.axis2)
    return R_par @ rodrigues(js.axis, q1)


def _element_frame_b(start, end, R_child, y_axis):
    x = end - start
    L = np.linalg.norm(x, axis=-1)
    x = x / np.where(L > 1e-12, L, 1.0)[:, None]
    ref = R_child @ (np.asarray(y_axis, float) if y_axis is not None else np.array([1.0, 0.0, 0.0]))
    ref = ref / np.linalg.norm(ref, axis=-1, keepdims=True)
    par = np.linalg.norm(np.cross(ref, x), axis=-1) < PARALLEL_SIN
    ref = np.where(par[:, None], R_child[:, :, 1], ref)
    y = ref - np.einsum("ni,ni->n", ref, x)[:, None] * x
    y /= np.linalg.norm(y, axis=-1, keepdims=True)
    out = np.stack([x, y, np.cross(x, y)], axis=-1)
    return np.where((L > 1e-12)[:, None, None], out, R_child)


def _limb_state(ls: LimbSpec, fr, q: np.ndarray, p: np.ndarray, R: np.ndarray) -> BatchLimb:
    pp, pc, Rp, Rc, Rm = (list(a) for a in fr)
    R_A = R @ ls.R_po
    p_A = p + _mv(R, ls.p_po)
    last = len(ls.joints) - 1
    for k in telescopic_joints(ls.limb):
        pc[k] = pp[k]  # a telescopic joint's centre is its gland (see kinematics.telescopic)
    js = ls.closing
    pc[last], Rc[last] = p_A, R_A
    Rm[last] = _closing_mid(js, Rp[last], R_A)
    k_l = limb_frame_index(ls.limb)
    R_spring, R_spring_rot = zip(*(spring_rotations(jsk.joint, Rp[k], Rc[k], Rm[k], Rc[k_l])
                                   for k, jsk in enumerate(ls.joints)))
    starts, ends, Rl = [], [], []
    for k, link in enumerate(ls.limb.links):
        start = pc[k]
        end = pc[k + 1] if k + 1 == last else pp[k + 1]
        starts.append(start)
        ends.append(end)
        if isinstance(link, ElasticLink):
            Rl.append(_element_frame_b(start, end, Rc[k], link.y_axis))
        else:
            Rl.append(Rc[k])
    st = lambda a: np.ascontiguousarray(np.stack(a, axis=1))  # noqa: E731
    N = p.shape[0]
    Rs = st(R_spring)
    Rs_rot = Rs if all(a is b for a, b in zip(R_spring, R_spring_rot)) else st(R_spring_rot)
    return BatchLimb(name=ls.name, p_parent=st(pp), p_child=st(pc), R_parent=st(Rp), R_child=st(Rc),
                     R_mid=st(Rm), R_spring=Rs, R_spring_rot=Rs_rot, q=q.copy(),
                     link_start=st(starts) if starts else np.zeros((N, 0, 3)),
                     link_end=st(ends) if ends else np.zeros((N, 0, 3)),
                     R_link=st(Rl) if Rl else np.zeros((N, 0, 3, 3)), R_limb=np.array(Rc[k_l]))


def pose_from_batch(robot, bp: BatchPoses, i: int):
    """The :class:`pkm_ked.model.pose.Pose` of pose ``i`` of a batch (for the per-pose path)."""
    from ...kinematics.chain import LimbFrames
    from ...kinematics.solve import _build_pose

    spec = bp.spec
    ind = bp.ind[i]
    values = {c.name: float(v) for c, v in zip(robot.pose_spec.independent, ind)}
    from ...kinematics.closure import coords6, evaluate

    x = bp.x[i]
    ev = evaluate(spec, coords6(spec, ind, x), x[spec.n_dep:], jac=False)
    del LimbFrames
    return _build_pose(spec, ind, values, x, ev)
