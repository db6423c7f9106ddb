"""Kinematic Jacobians and the singularity check.

Differentiating the closure equations F(x, c) = 0 (x: dependent coordinates and joint
variables, c: independent coordinates) gives J_x dx = -J_c dc, so the rates of every unknown
follow from the independent rates; :func:`jacobian` returns the actuated joints' rows.

Singularities (:func:`singularity`), each measured by sigma_min / sigma_max of a matrix and
compared with ``tolerances.singular_rcond``:

* *inverse* (serial, per limb): the limb's closure Jacobian w.r.t. its own joint variables —
  rank-deficient when the limb's joints cannot follow some platform motion (for a PRS limb:
  the body perpendicular to the guideway);
* *forward* (parallel): the closure Jacobian w.r.t. the platform twist and the passive joint
  variables, actuators locked — rank-deficient when the platform can move with the actuators
  locked (or, for fewer independent coordinates than six, when a constraint degenerates).

The rcond of J_x itself is reported too (``rcond_parameterization``): it also drops at
singularities of the Euler parameterization (ZXZ at theta = 0 if psi and phi are both
dependent), which are not singularities of the mechanism and do not count as ``singular``.
Units are mixed (m, rad) as in the residuals; meaningful for metre-sized machines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.robot import Robot
from ..model.pose import Pose
from ..rotations import hat
from ..tolerances import tolerances as _tol
from .chain import RobotSpec, cached_per_object, compile_robot
from . import kernel as _kernel
from .closure import Evaluation, kernel_evaluation
from .solve import _x_from_pose

__all__ = ["actuated_joints", "jacobian", "rate_jacobian", "Singularity", "singularity", "is_singular",
           "warn_near_singular"]


def _rcond(M: np.ndarray) -> float:
    if M.size == 0:
        return 1.0
    s = np.linalg.svd(M, compute_uv=False)
    k = min(M.shape)
    if s[0] == 0.0:
        return 0.0
    return float(s[k - 1] / s[0]) if M.shape[0] >= M.shape[1] else 0.0


def _at(spec: RobotSpec, pose: Pose, with_frames: bool = True) -> tuple[np.ndarray, Evaluation]:
    """x (n_x,) of ``pose`` and the closure's :class:`.closure.Evaluation` there, Jacobians
    included, by the compiled kernel (:func:`.closure.kernel_evaluation`; ``with_frames``
    False: without the limbs' frames)."""
    ind = np.array([pose.coords[spec.names[i]] for i in spec.ind_index])
    x = _x_from_pose(spec, pose)
    ks = _kernel.kernel_spec(spec)
    J = _kernel.residuals(ks, ind[None], x[None], jac=True)[1][0]
    return x, kernel_evaluation(spec, _kernel.frames(ks, ind[None], x[None]), 0, J, with_frames)


def _actuated_columns(spec: RobotSpec) -> tuple[list[int], list[str]]:
    """Indices (into the joint-variable vector) and labels of the actuated joint variables."""
    cols, labels = [], []
    for ls in spec.limbs:
        for js in ls.joints:
            if js.joint.actuated and js.n_vars:
                for k in range(js.n_vars):
                    cols.append(ls.x_offset - spec.n_dep + js.offset + k)
                    labels.append(js.joint.key if js.n_vars == 1 else f"{js.joint.key}[{k}]")
    return cols, labels


def actuated_joints(robot: Robot) -> tuple[str, ...]:
    """Row labels of :func:`jacobian`: actuated joint keys in limb order (``key[k]`` for
    multi-variable joints)."""
    return tuple(_actuated_columns(compile_robot(robot))[1])


def rate_jacobian(robot: Robot, pose: Pose) -> np.ndarray:
    """dx/dc (n_x, n_ind): rates of all unknowns x = [dependent coordinates (PoseSpec.names
    order), joint variables (limb order)] per unit rate of each independent coordinate
    (PoseSpec.independent order)."""
    spec = compile_robot(robot)
    _, ev = _at(spec, pose)
    Jx = ev.Jx(spec)
    Jc = ev.J6[:, list(spec.ind_index)]
    if Jx.shape[0] == Jx.shape[1]:
        try:
            return -np.linalg.solve(Jx, Jc)
        except np.linalg.LinAlgError:
            pass
    return -np.linalg.lstsq(Jx, Jc, rcond=None)[0]


def jacobian(robot: Robot, pose: Pose) -> np.ndarray:
    """The map from independent-coordinate rates to actuated-joint rates,
    (n_actuated, n_independent): rows :func:`actuated_joints` (m/s or rad/s), columns
    ``PoseSpec.independent`` (per m/s or rad/s)."""
    spec = compile_robot(robot)
    cols, _ = _actuated_columns(spec)
    return rate_jacobian(robot, pose)[[spec.n_dep + c for c in cols]]


@dataclass(frozen=True)
class Singularity:
    """Conditioning at a pose: ``rcond_forward``, ``rcond_inverse`` (worst limb, named
    ``limb_inverse``), ``rcond_parameterization`` (J_x), ``threshold``."""

    rcond_forward: float
    rcond_inverse: float
    limb_inverse: str | None
    rcond_parameterization: float
    threshold: float

    @property
    def singular(self) -> bool:
        return self.rcond_forward < self.threshold or self.rcond_inverse < self.threshold

    @property
    def limb(self) -> str | None:
        return self.limb_inverse if self.rcond_inverse < self.threshold else None

    def describe(self) -> str:
        return (f"forward rcond {self.rcond_forward:.3g}, inverse rcond {self.rcond_inverse:.3g} "
                f"(limb {self.limb_inverse}); singular below {self.threshold:.3g}")


def _rconds(mats: list) -> list:
    """:func:`_rcond` of each matrix, those of one shape in one batched SVD (the same
    LAPACK routine per matrix: the same values)."""
    out = [1.0] * len(mats)
    by_shape: dict = {}
    for i, M in enumerate(mats):
        by_shape.setdefault(M.shape, []).append(i)
    for shape, idx in by_shape.items():
        if 0 in shape:
            continue
        s = np.linalg.svd(np.stack([mats[i] for i in idx]), compute_uv=False)
        k = min(shape)
        for i, row in zip(idx, s):
            out[i] = 0.0 if row[0] == 0.0 else (float(row[k - 1] / row[0]) if shape[0] >= shape[1] else 0.0)
    return out


def _blocks(spec: RobotSpec):
    """The passive joint variables' columns of Jq and each limb's (rows, columns) block."""
    act = set(_actuated_columns(spec)[0])
    passive = [c for c in range(spec.n_x - spec.n_dep) if c not in act]
    blocks = []
    for ls in spec.limbs:
        q0 = ls.x_offset - spec.n_dep
        blocks.append((slice(ls.r_offset, ls.r_offset + ls.n_closure), slice(q0, q0 + ls.n_vars)))
    return passive, blocks


_BLOCKS: dict = {}


def _solved_jacobians(robot: Robot, spec: RobotSpec, pose: Pose):
    """The Jacobians the measures take, at the x the pose's solve kept (its stacked states,
    :func:`.state.pose_arrays`): an :class:`.closure.Evaluation` with ``Jtw`` and ``Jq``
    (``J6`` and ``frames`` left out) and the kernel's Jacobian w.r.t. x (= ``Jx``); None for a
    pose without them. The twist rows as :func:`.closure.kernel_evaluation`'s, the chain end
    and attachment frames the closing joints' parent and child frames."""
    from .chain import LimbFrames
    from .closure import limb_residual
    from .state import pose_arrays

    arr = pose_arrays(robot, pose)
    if arr is None or arr.x is None or arr.x.shape != (spec.n_x,):
        return None
    ind = np.array([pose.coords[spec.names[i]] for i in spec.ind_index])
    J = _kernel.residuals(_kernel.kernel_spec(spec), ind[None], arr.x[None], jac=True)[1][0]
    R, p = pose.R_base_platform, pose.p_base_platform
    Jtw = np.zeros((spec.n_res, 6))
    for ls, j in zip(spec.limbs, arr.closing):
        r0, r3, r1 = ls.r_offset, ls.r_offset + 3, ls.r_offset + ls.n_closure
        r_arm = R @ ls.p_po
        Jtw[r0:r3, :3] = -np.eye(3)
        Jtw[r0:r3, 3:] = hat(r_arm)
        if r1 > r3:
            end = LimbFrames([p + r_arm], [], [arr.R_parent[j]], [], [])
            Jtw[r3:r1, 3:] = -limb_residual(ls, end, p + r_arm, arr.R_child[j])[1]
    ev = Evaluation(F=np.zeros(spec.n_res), J6=None, Jtw=Jtw, Jq=J[:, spec.n_dep:], frames=[], p=p, R=R)
    return ev, J


def _evaluation(robot: Robot, spec: RobotSpec, pose: Pose) -> tuple[Evaluation, np.ndarray]:
    """(evaluation with Jtw, Jq; Jx) at ``pose``: from its solve's x where kept, else from
    the pose's joint variables (:func:`_at`)."""
    got = _solved_jacobians(robot, spec, pose)
    if got is not None:
        return got
    _, ev = _at(spec, pose, with_frames=False)
    return ev, ev.Jx(spec)


def _measures(spec: RobotSpec, ev: Evaluation) -> tuple[float, float, str | None]:
    """(forward rcond, worst inverse rcond, its limb) of the evaluation ``ev``."""
    passive, blocks = cached_per_object(_BLOCKS, spec, _blocks)
    mats = [np.hstack([ev.Jtw, ev.Jq[:, passive]])] + [ev.Jq[rows, cols] for rows, cols in blocks]
    r = _rconds(mats)
    worst, worst_limb = 1.0, None
    for ls, ri in zip(spec.limbs, r[1:]):
        if ri < worst:
            worst, worst_limb = ri, ls.name
    return r[0], worst, worst_limb


def singularity(robot: Robot, pose: Pose, rcond: float | None = None) -> Singularity:
    """The :class:`Singularity` measures at ``pose`` (see the module doc)."""
    spec = compile_robot(robot)
    ev, Jx = _evaluation(robot, spec, pose)
    r_fwd, worst, worst_limb = _measures(spec, ev)
    return Singularity(rcond_forward=r_fwd, rcond_inverse=worst, limb_inverse=worst_limb,
                       rcond_parameterization=_rcond(Jx),
                       threshold=_tol.singular_rcond if rcond is None else rcond)


def is_singular(robot: Robot, pose: Pose, rcond: float | None = None) -> bool:
    """True if ``pose`` is an inverse (limb) or forward (platform) singularity."""
    return singularity(robot, pose, rcond).singular


def warn_near_singular(robot: Robot, pose: Pose) -> Singularity | None:
    """Issue a :class:`~pkm_ked.errors.PkmKedWarning` (with the condition number and the limb)
    when ``pose`` is near a forward or inverse singularity: rcond below
    ``tolerances.near_singular_rcond`` (results there are sensitive to the pose: a tiny
    equilibrium residual does not make them right). Returns the measures when it warns."""
    if not getattr(pose, "robot_fingerprint", ""):
        return None  # a pose built by hand carries no closure state to measure
    spec = compile_robot(robot)
    ev, Jx = _evaluation(robot, spec, pose)
    r_fwd, r_inv, limb_inv = _measures(spec, ev)
    worst = min(r_fwd, r_inv)
    if worst >= _tol.near_singular_rcond:
        return None  # the parameterization's rcond is computed only for a warning
    s = Singularity(rcond_forward=r_fwd, rcond_inverse=r_inv, limb_inverse=limb_inv,
                    rcond_parameterization=_rcond(Jx), threshold=_tol.singular_rcond)
    import warnings

    from ..errors import PkmKedWarning

    kind = "forward (platform)" if s.rcond_forward <= s.rcond_inverse else f"inverse (limb {s.limb_inverse!r})"
    cond = float("inf") if worst <= 0 else 1.0 / worst
    warnings.warn(f"the pose is near a {kind} singularity: condition number {cond:.3g} (rcond "
                  f"{worst:.3g} < {_tol.near_singular_rcond:.3g}); results there are sensitive to the pose",
                  PkmKedWarning, stacklevel=3)
    return s
