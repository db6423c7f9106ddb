"""Trajectories: the independent pose coordinates and the serial joints as functions of time.

A :class:`Trajectory` evaluates, at times t (n,) s, the values and exact first and second time
derivatives of the robot's independent pose coordinates (``coordinates``, SI: m, rad) and of
the serial chain's movable joints (``serial_joints``), as a :class:`TrajectoryState`.
Subclasses differ in where the functions come from: closed forms (:mod:`.builtin`), a table
interpolated by a quintic spline (:mod:`.table`), a Python callable (:mod:`.function`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ModelError, ModelIssue

__all__ = ["TrajectoryState", "Trajectory", "check_compatible"]


@dataclass(frozen=True)
class TrajectoryState:
    """Values at times ``t`` (n,): ``x``, ``xd``, ``xdd`` (n, n_coord) in ``coordinates``
    order (m or rad, per s, per s^2); ``q``, ``qd``, ``qdd`` (n, n_serial) in
    ``serial_joints`` order."""

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    coordinates: tuple[str, ...]
    serial_joints: tuple[str, ...]

    def coords(self, k: int) -> dict:
        """The pose coordinates at instant k as a dict (for ``robot.pose(**...)``)."""
        return {n: float(v) for n, v in zip(self.coordinates, self.x[k])}


class Trajectory:
    """Base class. Subclasses implement :meth:`_evaluate` (t (n,) -> six arrays)."""

    name: str = "trajectory"
    coordinates: tuple[str, ...] = ()
    serial_joints: tuple[str, ...] = ()
    #: the time interval the trajectory is defined on (s); None: all t
    t_range: tuple[float, float] | None = None

    def _evaluate(self, t: np.ndarray):  # pragma: no cover - abstract
        raise NotImplementedError

    def evaluate(self, t) -> TrajectoryState:
        """Values and derivatives at times ``t`` (scalar or (n,), s)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise ModelError("trajectory times must be finite numbers", path="t",
                             expected="a 1-D array of finite times (s)", got=repr(t[:5]))
        if self.t_range is not None:
            lo, hi = self.t_range
            eps = 1e-9 * max(1.0, abs(lo), abs(hi))
            if t.size and (t.min() < lo - eps or t.max() > hi + eps):
                raise ModelError(f"trajectory {self.name!r} is defined on [{lo:.6g}, {hi:.6g}] s",
                                 path="t", expected=f"times within [{lo:.6g}, {hi:.6g}] s",
                                 got=f"[{t.min():.6g}, {t.max():.6g}] s")
        x, xd, xdd, q, qd, qdd = self._evaluate(t)
        n = t.size
        arrs = [np.asarray(a, dtype=float).reshape(n, -1) if np.size(a) else np.zeros((n, 0))
                for a in (x, xd, xdd, q, qd, qdd)]
        for a in arrs:
            if not np.all(np.isfinite(a)):
                raise ModelError(f"trajectory {self.name!r} gave a non-finite value", path="t",
                                 expected="finite values", got="NaN or inf")
        return TrajectoryState(t, *arrs, coordinates=tuple(self.coordinates),
                               serial_joints=tuple(self.serial_joints))

    def slowed(self, factor: float) -> "Trajectory":
        """The same path traversed ``factor`` times slower: x_s(t) = x(t / factor)."""
        return _Slowed(self, float(factor))

    def __repr__(self) -> str:
        return (f"<{type(self).__name__} {self.name!r}: coordinates {list(self.coordinates)}, "
                f"serial joints {list(self.serial_joints)}>")


class _Slowed(Trajectory):
    def __init__(self, inner: Trajectory, s: float):
        if not s > 0:
            raise ModelError("the slow-down factor must be positive", path="factor",
                             expected="a number > 0", got=repr(s))
        self.inner, self.s = inner, s
        self.name = f"{inner.name} slowed x{s:g}"
        self.coordinates, self.serial_joints = inner.coordinates, inner.serial_joints
        self.t_range = None if inner.t_range is None else (inner.t_range[0] * s, inner.t_range[1] * s)

    def _evaluate(self, t):
        st = self.inner.evaluate(t / self.s)
        s = self.s
        return st.x, st.xd / s, st.xdd / s**2, st.q, st.qd / s, st.qdd / s**2


def _not_among(traj: Trajectory, names, allowed, what: str, among: str) -> list:
    """A ModelIssue per name of the trajectory's ``names`` not in ``allowed``: "trajectory
    {what} {name!r} is not {among}" (file and header line of a table)."""
    return [ModelIssue(f"trajectory {what} {n!r} is not {among}", path=n, file=getattr(traj, "file", None),
                       line=getattr(traj, "header_line", None), expected=f"one of {list(allowed)}",
                       got=repr(n))
            for n in names if n not in allowed]


def check_compatible(robot, traj: Trajectory) -> None:
    """ModelError unless the trajectory's coordinates are exactly the robot's independent
    pose coordinates and its serial joints those of the robot's serial chain."""
    want = tuple(c.name for c in robot.pose_spec.independent)
    chain = getattr(robot, "serial_chain", None)
    want_q = chain.joint_names if chain is not None else ()
    issues = _not_among(traj, traj.coordinates, want, "coordinate",
                        f"an independent pose coordinate of robot {robot.name!r}")
    missing = [n for n in want if n not in traj.coordinates]
    if missing:
        issues.append(ModelIssue(f"trajectory {traj.name!r} lacks pose coordinates {missing}",
                                 file=getattr(traj, "file", None), expected=f"all of {list(want)}",
                                 got=repr(list(traj.coordinates))))
    issues += _not_among(traj, traj.serial_joints, want_q, "joint",
                         f"a movable joint of robot {robot.name!r}'s serial chain")
    if want_q and tuple(traj.serial_joints) != want_q and not any(
            n not in want_q for n in traj.serial_joints):
        issues.append(ModelIssue(f"trajectory {traj.name!r} must drive the serial joints {list(want_q)} "
                                 "in that order", file=getattr(traj, "file", None),
                                 expected=repr(list(want_q)), got=repr(list(traj.serial_joints))))
    if issues:
        raise ModelError(issues)


def reorder(traj: Trajectory, robot):
    """Index arrays mapping the trajectory's columns to the robot's coordinate order."""
    want = [c.name for c in robot.pose_spec.independent]
    return np.array([list(traj.coordinates).index(n) for n in want], dtype=int)
