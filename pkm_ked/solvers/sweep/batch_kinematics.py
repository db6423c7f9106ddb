"""Vectorized pose solve: the loop closure of many poses at once, on a leading batch axis.

The same unknowns, residuals and analytic Jacobian as :mod:`pkm_ked.kinematics.closure`
(x = [dependent pose coordinates, joint variables]; S closing joints 3 equations, U 4, R 5,
fixed 6), solved by the compiled Newton kernel of :mod:`pkm_ked.kinematics.kernel` (full
steps, halved while they do not reduce the residual):

1. initial guess: dependent positions 0, dependent angles those closest to the home
   orientation (:func:`pkm_ked.kinematics.kernel.dependent_guess`), joint
   variables those of the home pose (its assembly branch);
2. poses that do not converge are retried by continuation from home (straight path in the
   independent coordinates, 8 steps);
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

from ...errors import KinematicsError, ModelError
from ...kinematics.chain import LimbSpec, RobotSpec, compile_robot
from ...kinematics.state import PARALLEL_SIN
from ...kinematics.telescopic import stroke_violation, telescopic_joints
from ...model.robot import ElasticLink
from ...tolerances import tolerances as _tol
from ...kinematics import kernel as _kernel
from ...kinematics.kernel import kernel_spec

__all__ = ["BatchLimb", "BatchPoses", "solve_batch", "pose_from_batch", "hat_b", "stacked_joint_frames",
           "LIMBS"]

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
    ``link_start``, ``link_end`` (N, nl, 3), ``R_link`` (N, nl, 3, 3) (None when solved
    without links, see :func:`solve_batch`); ``R_limb`` (N, 3, 3)."""

    name: str
    p_parent: np.ndarray
    p_child: np.ndarray
    R_parent: np.ndarray
    R_child: np.ndarray
    R_mid: np.ndarray
    R_spring: np.ndarray
    q: np.ndarray
    link_start: np.ndarray | None
    link_end: np.ndarray | None
    R_link: np.ndarray | None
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
    #: (N,) True where a telescopic joint is outside its stroke (None: not checked, no limbs)
    stroke: np.ndarray | None = None
    #: the kernel's frames at the solution (:class:`pkm_ked.kinematics.kernel.KernelFrames`,
    #: ``limb_frames``: the limbs' fields are views of its arrays)
    frames: object = None

    @property
    def n(self) -> int:
        return int(self.ind.shape[0])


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


#: what :func:`solve_batch` builds per limb (its ``limbs`` keyword)
LIMBS = ("none", "joints", "all")


def solve_batch(robot, ind: np.ndarray, *, fallback: bool = True, limbs: str = "all",
                reuse: bool = False) -> BatchPoses:
    """Solve the loop closure of N poses given their independent coordinates ``ind``
    (N, n_ind) in ``robot.pose_spec.independent`` order (SI). See the module doc.

    ``limbs``: ``"all"`` the per-limb states :class:`BatchLimb` with every field; ``"joints"``
    without the link fields (``link_start``, ``link_end``, ``R_link`` None), for callers that
    read only the joints' frames (a robot with a telescopic joint still gets them: its stroke
    check reads them); ``"none"`` no limb states (``limbs`` empty, ``stroke`` None) for callers
    that need the solution only. The kernel's frames are in ``frames`` in every case.

    ``reuse``: the frames (and the limbs' views of them) in arrays this thread keeps and
    overwrites at its next ``solve_batch(..., reuse=True)``: for a caller that keeps nothing
    of the result past that call (the sweep's chunks), saving the page faults of fresh
    arrays of a few MB per chunk."""
    if limbs not in LIMBS:
        raise ModelError(f"solve_batch: limbs must be one of {list(LIMBS)}, got {limbs!r}", path="limbs",
                         expected=" or ".join(LIMBS), got=repr(limbs))
    spec = compile_robot(robot)
    ks = kernel_spec(spec)
    ind = np.ascontiguousarray(np.asarray(ind, dtype=float).reshape(-1, len(spec.ind_index)))
    N = ind.shape[0]
    home_ind, home_x = _home(spec)
    x = np.repeat(home_x[None, :], N, axis=0)
    finite = np.all(np.isfinite(ind), axis=1)
    ind_safe = np.where(finite[:, None], ind, home_ind)
    x[:, :spec.n_dep] = _kernel.dependent_guess(ks, ind_safe)
    x[~finite] = home_x
    x, _, f, _, fr = _kernel.newton(ks, ind_safe, x, MAX_NEWTON, with_frames=True, limb_frames=True,
                                    reuse=reuse)
    bad = np.flatnonzero(~(f <= ACCEPT) & finite)
    changed = bad  # the poses whose x the retries below may change
    messages: dict = {}
    if bad.size:  # continuation from home
        xb = np.repeat(home_x[None, :], bad.size, axis=0)
        fb = np.zeros(bad.size)
        for s in range(1, CONT_STEPS + 1):
            t = s / CONT_STEPS
            xb, _, fb, _ = _kernel.newton(ks, home_ind + t * (ind[bad] - home_ind), xb,
                                          8 if s < CONT_STEPS else MAX_NEWTON)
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
            xi, _, fi, _ = _kernel.newton(ks, ind[i:i + 1], _x_from_pose(spec, pose)[None, :], 4)
            x[i], f[i] = xi[0], fi[0]
    reached = (f <= ACCEPT) & finite
    for i in np.flatnonzero(~reached):
        messages.setdefault(int(i), "pose out of reach: the loops do not close")
    if changed.size:
        fr.put(changed, _kernel.frames(ks, ind_safe[changed], x[changed], limb_frames=True))
    p, R, c6 = fr.p, fr.R, fr.coords
    p_ref = p + _mv(R, np.asarray(robot.platform.reference_point, float))
    if limbs == "none":
        return BatchPoses(spec=spec, ind=ind, coords=c6, x=x, p_platform=p, R_platform=R, p_ref=p_ref,
                          reached=reached, residual=f, rcond=fr.rcond, limbs=[], messages=messages,
                          frames=fr)
    links = limbs == "all" or any(telescopic_joints(ls.limb) for ls in spec.limbs)
    states = [_limb_state(ls, fr, i, ks.joint_range[i], x[:, ls.x_offset:ls.x_offset + ls.n_vars], links)
              for i, ls in enumerate(spec.limbs)]
    stroke = _stroke_check(spec, states, reached, messages)
    return BatchPoses(spec=spec, ind=ind, coords=c6, x=x, p_platform=p, R_platform=R, p_ref=p_ref,
                      reached=reached, residual=f, rcond=fr.rcond, limbs=states, messages=messages,
                      stroke=stroke, frames=fr)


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


def _limb_state(ls: LimbSpec, fr, i: int, rows: tuple, q: np.ndarray, links: bool = True) -> BatchLimb:
    """Limb ``i``'s stacked state from the kernel's limb frames ``fr``
    (:class:`pkm_ked.kinematics.kernel.KernelFrames` with ``limb_frames``; the limb's joints
    ``rows`` = [start, stop) of the flattened joints) and its joint variables q; ``links``
    False: without the link fields (None). The frames are views of the kernel's arrays."""
    a, b = rows
    pp, pc = fr.p_parent[:, a:b], fr.p_child[:, a:b]
    Rc = fr.R_child[:, a:b]
    last = len(ls.joints) - 1
    starts, ends, Rl = [], [], []
    for k, link in enumerate(ls.limb.links if links else ()):
        start = pc[:, k]
        end = pc[:, k + 1] if k + 1 == last else pp[:, k + 1]
        starts.append(start)
        ends.append(end)
        if isinstance(link, ElasticLink):
            Rl.append(_element_frame_b(start, end, Rc[:, k], link.y_axis))
        else:
            Rl.append(Rc[:, k])
    st = lambda a: np.ascontiguousarray(np.stack(a, axis=1))  # noqa: E731
    N = pp.shape[0]
    return BatchLimb(name=ls.name, p_parent=pp, p_child=pc, R_parent=fr.R_parent[:, a:b], R_child=Rc,
                     R_mid=fr.R_mid[:, a:b], R_spring=fr.R_spring[:, a:b], R_spring_rot=fr.R_spring_rot[:, a:b],
                     q=q.copy(),
                     link_start=(st(starts) if starts else np.zeros((N, 0, 3))) if links else None,
                     link_end=(st(ends) if ends else np.zeros((N, 0, 3))) if links else None,
                     R_link=(st(Rl) if Rl else np.zeros((N, 0, 3, 3))) if links else None,
                     R_limb=fr.R_limb[:, i])


def stacked_joint_frames(bp: BatchPoses, order: list, springs: bool = True) -> tuple:
    """(R_limb (N, n, 3, 3), B (N, n, 3), R_spring, R_spring_rot (N, n_joints, 3, 3)) of the
    limbs ``order`` (their indices; the joints in limb order): the kernel's arrays themselves
    when ``order`` is every limb in the robot's order and ``bp`` was solved here, else stacked
    copies. ``springs`` False: the spring frames (N, 0, 3, 3)."""
    fr = bp.frames
    if fr is not None and getattr(fr, "limb_frames", False) and list(order) == list(range(len(bp.limbs))):
        RL, B, RS, RSR = fr.R_limb, fr.B, fr.R_spring, fr.R_spring_rot
    else:
        ls = [bp.limbs[k] for k in order]
        RL = np.stack([bl.R_limb for bl in ls], axis=1)
        B = np.stack([bl.p_child[:, -1] for bl in ls], axis=1)
        RS = np.concatenate([bl.R_spring for bl in ls], axis=1) if springs else None
        RSR = np.concatenate([bl.R_spring_rot for bl in ls], axis=1) if springs else None
    if not springs:
        RS = RSR = np.zeros((bp.n, 0, 3, 3))
    return RL, B, RS, RSR


def pose_from_batch(robot, bp: BatchPoses, i: int):
    """The :class:`pkm_ked.model.pose.Pose` of pose ``i`` of a batch (for the per-pose path)."""
    from ...kinematics.solve import _build_pose

    spec = bp.spec
    ind = bp.ind[i]
    values = {c.name: float(v) for c, v in zip(robot.pose_spec.independent, ind)}
    from ...kinematics.closure import coords6, evaluate

    x = bp.x[i]
    ev = evaluate(spec, coords6(spec, ind, x), x[spec.n_dep:], jac=False)
    return _build_pose(spec, ind, values, x, ev)
