"""The pose solve: independent coordinates -> dependent coordinates and every joint variable.

Unknowns x = [dependent pose coordinates, joint variables of every limb's non-closing
joints]; residuals: every limb's loop-closure equations (:mod:`.closure`). Solved by the
compiled Newton iteration the sweeps use (:mod:`.kernel`); where it does not converge, by
``scipy.optimize.least_squares`` (Levenberg-Marquardt, analytic Jacobian), then polished by
Gauss-Newton steps to the ``tolerances.closure_position_m`` level.

Initial guess: a previous :class:`~pkm_ked.model.pose.Pose` (``initial=``, a warm start: it keeps
that pose's assembly branch); otherwise dependent positions 0, dependent angles those closest
to the home orientation (:func:`.kernel.dependent_guess`), and each limb's joints from its closed
form (:mod:`.closed_form`, branch picked by ``Joint.initial``) where the chain is recognized,
else ``Joint.initial`` values, else 0. If that cold start does not close the loops, the pose
is reached by continuation from home (:func:`_continuation`) before it is declared out of
reach; the error then describes the least-squares compromise at the requested pose.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np
from scipy.optimize import least_squares

from ..errors import KinematicsError, ModelError
from ..model.robot import Robot
from ..model.pose import Pose
from ..rotations import euler_matrix
from ..tolerances import tolerances as _tol
from .chain import LimbSpec, RobotSpec, compile_robot
from .closed_form import LimbUnreachable, closed_form_ik, limb_pattern
from . import kernel as _kernel
from .closure import Evaluation, coords6, evaluate, kernel_evaluation
from .state import limb_states

__all__ = ["solve_pose", "solve_poses", "ACCEPT_FACTOR"]

#: a solve is accepted when its max closure residual is below this many times the closure
#: tolerance (the polish normally reaches ~1e-15; the margin covers ill-conditioned poses)
ACCEPT_FACTOR = 1000.0


def _fmt(name: str, kind: str, v: float) -> str:
    return f"{v:.6g} rad ({math.degrees(v):.4g} deg)" if kind == "angle" else f"{v:.6g} m"


def validate_coords(robot: Robot, coords: Mapping[str, float] | None, check_range: bool = True):
    """Independent coordinate values (in PoseSpec.independent order) and their dict.

    Missing coordinates take their home values; unknown names raise ModelError; values
    outside a coordinate's range raise KinematicsError when ``check_range``."""
    ps = robot.pose_spec
    valid = [c.name for c in ps.independent]
    from ..guards import coords_mapping

    coords = coords_mapping(coords)
    for name in coords:
        if name not in valid:
            hint = (f"{name} is a dependent coordinate (found by loop closure)" if name in ps.names
                    else None)
            raise ModelError(f"unknown pose coordinate {name!r} for robot {robot.name!r}",
                             path="pose", expected=f"one of the independent coordinates {valid}",
                             got=repr(name), hint=hint)
    values = {}
    for c in ps.independent:
        v = float(coords.get(c.name, c.home))
        if not math.isfinite(v):
            raise KinematicsError(f"coordinate {c.name} = {v} is not a finite number",
                                  pose={**values}, hint="pass finite SI values (m, rad)")
        values[c.name] = v
    if check_range:
        for c in ps.independent:
            v, eps = values[c.name], 1e-12 * max(1.0, abs(c.lower), abs(c.upper))
            if not (c.lower - eps <= v <= c.upper + eps):
                raise KinematicsError(
                    f"coordinate {c.name} = {_fmt(c.name, c.kind, v)} is outside its range "
                    f"[{_fmt(c.name, c.kind, c.lower)}, {_fmt(c.name, c.kind, c.upper)}]",
                    constraint=f"{c.lower:.6g} <= {c.name} <= {c.upper:.6g}", pose=values,
                    hint="solve outside the declared range with check_range=False (CLI: --no-check-range)")
    return np.array([values[c.name] for c in ps.independent]), values


def _fallback_q(ls: LimbSpec) -> np.ndarray:
    q = np.zeros(ls.n_vars)
    for js in ls.joints:
        if js.n_vars and len(js.joint.initial) == js.n_vars:
            q[js.offset:js.offset + js.n_vars] = js.joint.initial
    return q


def _x_from_pose(spec: RobotSpec, pose: Pose) -> np.ndarray:
    x = np.zeros(spec.n_x)
    for k, i in enumerate(spec.dep_index):
        x[k] = pose.coords[spec.names[i]]
    for ls in spec.limbs:
        try:
            states = pose.limb(ls.name).joints
        except KeyError:
            states = ()
        for k, js in enumerate(ls.joints):
            if js.n_vars:
                o = ls.x_offset + js.offset
                # the pose's limbs list their joints in the robot's order; a pose made
                # otherwise is searched by key
                st = states[k] if k < len(states) and states[k].key == js.joint.key else pose.joint(js.joint.key)
                x[o:o + js.n_vars] = st.q
    return x


def initial_x(spec: RobotSpec, ind: np.ndarray, values: dict, initial: Pose | None = None) -> np.ndarray:
    """The initial guess x0 (n_x,) (see the module doc)."""
    if initial is not None:
        return _x_from_pose(spec, initial)
    x = np.zeros(spec.n_x)
    x[:spec.n_dep] = _kernel.dependent_guess(_kernel.kernel_spec(spec), ind[None])[0]
    c6 = coords6(spec, ind, x)
    p, R = c6[:3], euler_matrix(spec.robot.pose_spec.convention, c6[3:])  # as platform_frame's
    for ls in spec.limbs:
        p_A, R_A = p + R @ ls.p_po, R @ ls.R_po
        try:
            sol = closed_form_ik(ls, p_A, R_A)
        except LimbUnreachable as err:
            if spec.n_dep == 0:  # the platform pose is known: the closed form is decisive
                raise err.with_pose(values, "pose out of reach: ") from None
            sol = None
        q = sol.q if sol is not None else _fallback_q(ls)
        x[ls.x_offset:ls.x_offset + ls.n_vars] = q
    return x


class _Problem:
    """Residual and Jacobian callbacks sharing one evaluation per x."""

    def __init__(self, spec: RobotSpec, ind: np.ndarray):
        self.spec, self.ind = spec, ind
        self._x, self._ev = None, None

    def eval(self, x: np.ndarray) -> Evaluation:
        if self._x is None or not np.array_equal(x, self._x):
            spec = self.spec
            self._ev = evaluate(spec, coords6(spec, self.ind, x), x[spec.n_dep:], jac=True)
            self._x = x.copy()
        return self._ev

    def fun(self, x):
        return self.eval(x).F

    def jac(self, x):
        return self.eval(x).Jx(self.spec)


def _polish(prob: _Problem, x: np.ndarray, n_iter: int = 4) -> np.ndarray:
    """Gauss-Newton steps while they reduce the residual."""
    ev = prob.eval(x)
    f = float(np.max(np.abs(ev.F)))
    for _ in range(n_iter):
        if f <= 1e-3 * _tol.closure_position_m:
            break
        dx = np.linalg.lstsq(ev.Jx(prob.spec), ev.F, rcond=None)[0]
        x_new = x - dx
        ev_new = prob.eval(x_new)
        f_new = float(np.max(np.abs(ev_new.F)))
        if not f_new < f:
            break
        x, ev, f = x_new, ev_new, f_new
    return x


def _solve_x(spec: RobotSpec, ind: np.ndarray, x0: np.ndarray,
             max_nfev: int | None = None) -> tuple[np.ndarray, Evaluation]:
    """Levenberg-Marquardt from x0 (analytic Jacobian), then the Gauss-Newton polish."""
    prob = _Problem(spec, ind)
    x = x0
    if np.max(np.abs(prob.fun(x0))) > _tol.closure_position_m:
        method = "lm" if spec.n_res >= spec.n_x else "trf"
        res = least_squares(prob.fun, x0, jac=prob.jac, method=method, xtol=1e-15, ftol=1e-15,
                            gtol=1e-15, max_nfev=max_nfev or 50 * (spec.n_x + 1))
        x = res.x
    x = _polish(prob, x)
    return x, prob.eval(x)


def _solve_kernel(spec: RobotSpec, ind: np.ndarray, x0: np.ndarray) -> tuple[np.ndarray, Evaluation] | None:
    """Newton from x0 by the compiled loop-closure kernel (:mod:`.kernel`, the sweeps' own),
    to :func:`_polish`'s tolerance: (x, ev), or None where it does not converge (then the
    least-squares path decides)."""
    x, converged, _, _, kf = _kernel.newton(_kernel.kernel_spec(spec), ind[None], x0[None], with_frames=True)
    if not converged[0]:
        return None
    # the frames and residuals at the converged x, as the kernel evaluated them
    return x[0], kernel_evaluation(spec, kf, with_frames=False)


def _closed(ev: Evaluation) -> bool:
    return bool(np.all(np.isfinite(ev.F))
                and np.max(np.abs(ev.F), initial=0.0) <= ACCEPT_FACTOR * _tol.closure_position_m)


def _continuation(spec: RobotSpec, ind: np.ndarray, values: dict):
    """Solve from the home pose along the straight path to ``ind`` in independent-coordinate
    space (steps of 1/8, halved on failure down to 1/128), warm-starting each step. Returns
    (x, ev) at the target — the last attempt, closed or not — or None if home fails."""
    home = np.array([c.home for c in spec.robot.pose_spec.independent])
    try:
        x, ev = _solve_x(spec, home, initial_x(spec, home, values))
    except LimbUnreachable:
        return None
    if not _closed(ev):
        return None
    t, step = 0.0, 0.125
    while t < 1.0:
        t_new = min(1.0, t + step)
        x_new, ev_new = _solve_x(spec, home + t_new * (ind - home), x, max_nfev=20 * (spec.n_x + 1))
        if _closed(ev_new):
            t, x, ev = t_new, x_new, ev_new
            step = min(0.25, 2.0 * step)
        elif step > 1.0 / 128:
            step *= 0.5
        else:
            break
    if t < 1.0:  # stuck: the best least-squares compromise at the target from the last good x
        return _solve_x(spec, ind, x)
    return x, ev


def _limb_gap(ls: LimbSpec, F: np.ndarray) -> tuple[float, float]:
    r = F[ls.r_offset:ls.r_offset + ls.n_closure]
    return float(np.linalg.norm(r[:3])), float(np.max(np.abs(r[3:]))) if ls.n_closure > 3 else 0.0


def _diagnose(spec: RobotSpec, ev: Evaluation, values: dict) -> KinematicsError:
    """The error for a failed solve: the limb whose own closed form is unreachable at the
    best platform pose found, else the limb with the largest closure residual."""
    gaps = [sum(_limb_gap(ls, ev.F)) for ls in spec.limbs]
    order = sorted(range(len(spec.limbs)), key=lambda i: -gaps[i])
    for i in order:
        ls = spec.limbs[i]
        try:
            closed_form_ik(ls, ev.p + ev.R @ ls.p_po, ev.R @ ls.R_po)
        except LimbUnreachable as err:
            return err.with_pose(values, "pose out of reach: ")
    ls = spec.limbs[order[0]]
    gap, ang = _limb_gap(ls, ev.F)
    js = ls.closing
    return KinematicsError(
        "pose out of reach: the loop does not close",
        limb=ls.name,
        constraint=(f"chain end = platform attachment at the closing {js.type} joint {js.joint.key!r}: "
                    f"position gap {gap:.4g} m" + (f", orientation error {ang:.3g}" if ls.n_closure > 3 else "")),
        pose=values,
        hint="the pose is probably outside the workspace: move it towards home, or check this limb's "
             "lengths and joint origins")


def _prs_label(ls: LimbSpec, lstate) -> str:
    jP = ls.joints[0]
    n = ls.R_mount @ jP.R_origin @ jP.axis
    C, B = lstate.joints[1].p_base, lstate.joints[2].p_base
    if abs(B[2] - C[2]) < 1e-9:
        return "carriage level with the S joint: the two branches meet"
    if abs(n[2]) >= 0.5:
        return "carriage below the platform" if B[2] > C[2] else "carriage above the platform"
    return ("carriage on the base side of the S joint" if n @ (B - C) > 0
            else "carriage beyond the S joint")


def branch_text(spec: RobotSpec, limbs) -> str:
    """Per limb: the actuated joint values and, for PRS limbs, which side of the platform the
    carriage is on."""
    parts = []
    for ls, st in zip(spec.limbs, limbs):
        vals = []
        for js, jst in zip(ls.joints, st.joints):
            if js.joint.actuated and js.n_vars:
                unit = "m" if js.type == "P" else "rad"
                vals.append(f"{js.joint.name}=" + ",".join(f"{v:.4g}" for v in jst.q) + f" {unit}")
        text = f"{ls.name}: " + ", ".join(vals)
        if limb_pattern(ls) == "PRS":
            text += f" ({_prs_label(ls, st)})"
        parts.append(text)
    return "; ".join(parts)


def _build_pose(spec: RobotSpec, ind: np.ndarray, values: dict, x: np.ndarray, ev: Evaluation,
                check_stroke: bool = True) -> Pose:
    c6 = coords6(spec, ind, x)
    limbs, arrays = limb_states(spec, x, ev.frames if ev.stacked is None else ev.stacked, ev.p, ev.R,
                                check_stroke=check_stroke)
    robot = spec.robot
    pose = Pose(robot_name=robot.name, coords={n: float(v) for n, v in zip(spec.names, c6)},
                independent=dict(values), p_base_platform=ev.p.copy(), R_base_platform=ev.R.copy(),
                p_base_reference=ev.p + ev.R @ robot.platform.reference_point,
                limbs=limbs, closure_residual=float(np.max(np.abs(ev.F), initial=0.0)),
                branch=branch_text(spec, limbs), robot_fingerprint=robot.geometry_fingerprint)
    pose.__dict__["_arrays"] = arrays  # the stacked states, for the solvers (state.pose_arrays)
    return pose


def solve_pose(robot: Robot, coords: Mapping[str, float] | None = None, *, check_range: bool = True,
               check_singular: bool = False, initial: Pose | None = None,
               check_stroke: bool = True, check_limits: bool | None = None) -> Pose:
    """Solve the pose of ``robot`` at the independent coordinates ``coords`` (SI: m, rad).

    Missing independent coordinates take their home values. ``initial``: a solved Pose to
    start from (warm start; keeps its branch). Raises ModelError for unknown coordinate
    names, KinematicsError (naming the limb and the violated condition) for an unreachable
    pose, an out-of-range coordinate (``check_range``), a joint outside its limits
    (``check_limits``, default ``check_range``; :mod:`.limits`) or, with ``check_singular``, a
    singular pose (:func:`.jacobian.singularity`); with ``check_stroke`` (default) a pose
    that puts a telescopic joint outside its stroke (code ``"stroke"``, limb and joint named).
    """
    spec = compile_robot(robot)
    ind, values = validate_coords(robot, coords, check_range)
    x0 = initial_x(spec, ind, values, initial)
    x, ev = _solve_kernel(spec, ind, x0) or _solve_x(spec, ind, x0)
    closed = _closed(ev)
    if not closed and initial is None:
        alt = _continuation(spec, ind, values)
        if alt is not None:
            x, ev = alt
            closed = _closed(ev)
    if not closed:
        raise _diagnose(spec, ev, values)
    pose = _build_pose(spec, ind, values, x, ev, check_stroke=check_stroke)
    if check_range if check_limits is None else check_limits:
        from .limits import check_joint_limits

        check_joint_limits(robot, pose)
    if check_singular:
        from .jacobian import singularity

        s = singularity(robot, pose)
        if s.singular:
            raise KinematicsError("singular", limb=s.limb, constraint=s.describe(), pose=values,
                                  hint="move away from the singular configuration")
    return pose


def _solve_warm(robot, coords, check_range, check_singular, prev):
    """Warm start from ``prev``; if that fails to close, a cold start (Joint.initial branch)."""
    try:
        return solve_pose(robot, coords, check_range=check_range, check_singular=check_singular,
                          initial=prev)
    except KinematicsError:
        if prev is None:
            raise
    return solve_pose(robot, coords, check_range=check_range, check_singular=check_singular)


def solve_poses(robot: Robot, coords_list: Iterable[Mapping[str, float]], *, check_range: bool = True,
                check_singular: bool = False, initial: Pose | None = None) -> list:
    """Solve a sequence of poses, warm-starting each from the previous solved one.

    Returns one entry per input: a Pose, or the KinematicsError of an unreachable (or
    out-of-range / singular) entry — never raised. ModelError (unknown names) still raises.
    """
    out, prev = [], initial
    for coords in coords_list:
        try:
            pose = _solve_warm(robot, coords, check_range, check_singular, prev)
        except KinematicsError as err:
            out.append(err)
            continue
        out.append(pose)
        prev = pose
    return out
