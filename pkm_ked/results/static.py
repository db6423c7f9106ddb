"""Result objects of the solvers (static for now): plain data with JSON and text views.

Units are SI in every field (m, rad, N, N*m); frames are the base frame unless the name says
``_local`` (the joint's spring frame, ``R_base_joint`` maps it to the base frame).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Reaction", "BodyResidual", "LimbNodes", "StaticResult"]

#: the length (m) that turns a moment residual into the force-like equilibrium residual
RESIDUAL_LENGTH_M = 1.0


def _list(a):
    return np.asarray(a, dtype=float).tolist()


@dataclass(frozen=True)
class Reaction:
    """The wrench that a joint's base-side (parent) body exerts on its platform-side (child)
    body, at the joint centre. ``force`` N and ``moment`` N*m in the base frame;
    ``force_local``, ``moment_local`` in the joint's spring frames (translations' and
    rotations'); ``R_base_joint`` and ``R_base_joint_rot`` map them to the base frame
    (``force = R_base_joint @ force_local``, ``moment = R_base_joint_rot @ moment_local``;
    the two are one frame unless the file gives the rotations their own). ``spring`` and
    ``constraint`` split the local wrench (6,) into the part carried by springs and by rigid
    directions (Lagrange multipliers)."""

    key: str
    point: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    force_local: np.ndarray
    moment_local: np.ndarray
    R_base_joint: np.ndarray
    spring: np.ndarray = field(default_factory=lambda: np.zeros(6))
    constraint: np.ndarray = field(default_factory=lambda: np.zeros(6))
    R_base_joint_rot: np.ndarray | None = None

    def __post_init__(self):
        if self.R_base_joint_rot is None:
            object.__setattr__(self, "R_base_joint_rot", self.R_base_joint)

    @property
    def wrench(self) -> np.ndarray:
        """(6,) force and moment, base frame."""
        return np.concatenate([self.force, self.moment])

    def to_dict(self) -> dict:
        return {"force": _list(self.force), "moment": _list(self.moment),
                "force_local": _list(self.force_local), "moment_local": _list(self.moment_local)}


@dataclass(frozen=True)
class BodyResidual:
    """A body's out-of-balance wrench (applied loads + reactions on it), about ``point``
    (base frame): ``force`` N, ``moment`` N*m. Zero to round-off for a solved equilibrium."""

    key: str
    point: np.ndarray
    force: np.ndarray
    moment: np.ndarray

    @property
    def norm(self) -> float:
        """max(|force|, |moment| / 1 m), N."""
        return max(float(np.linalg.norm(self.force)),
                   float(np.linalg.norm(self.moment)) / RESIDUAL_LENGTH_M)


@dataclass(frozen=True)
class LimbNodes:
    """A limb's nodes, base to platform: ``positions`` (n, 3) m, ``displacements`` (n, 6)
    (u v w m, rx ry rz rad; base frame), ``labels`` ``"<link key>[i]"``; for curvature-18
    links ``curvatures`` (n, 3) 1/m (NaN on nodes without curvature dof)."""

    limb: str
    labels: tuple[str, ...]
    positions: np.ndarray
    displacements: np.ndarray
    curvatures: np.ndarray | None = None


@dataclass(frozen=True)
class StaticResult:
    """A quasi-static solution.

    ``platform_displacement`` (6,): dx dy dz (m) and rx ry rz (rad, small rotation) of the
    platform reference point, base frame. ``reactions``: joint key -> :class:`Reaction`.
    ``nodes``: limb name -> :class:`LimbNodes`. ``applied_wrench`` (6,): the total load on
    the platform (weights of the platform and payloads, external wrench) about the reference
    point, N and N*m. ``equilibrium_residual``: N, the platform's out-of-balance wrench
    (applied + closing-joint reactions, about the reference point) as
    max(|force| N, |moment| N*m / 1 m); ``equilibrium_force_residual`` N and
    ``equilibrium_moment_residual`` N*m separately. ``body_residuals``: every body's
    out-of-balance wrench (:class:`BodyResidual`, about the body's first node).
    ``u`` (n,): every dof; ``multipliers`` (m,): the rigid constraints' Lagrange multipliers.
    """

    pose: object
    platform_displacement: np.ndarray
    reactions: dict
    nodes: dict
    applied_wrench: np.ndarray
    equilibrium_residual: float
    equilibrium_force_residual: float
    equilibrium_moment_residual: float
    body_residuals: dict
    u: np.ndarray
    multipliers: np.ndarray
    load_scale: float = 0.0

    @property
    def max_body_residual(self) -> float:
        """The largest :attr:`BodyResidual.norm` over all bodies, N."""
        return max((r.norm for r in self.body_residuals.values()), default=0.0)

    def to_dict(self) -> dict:
        """JSON-ready (SI units): platform_displacement, reactions, residuals, pose."""
        pose = self.pose
        return {
            "platform_displacement": _list(self.platform_displacement),
            "platform_displacement_units": ["m", "m", "m", "rad", "rad", "rad"],
            "applied_wrench": _list(self.applied_wrench),
            "reactions": {k: r.to_dict() for k, r in self.reactions.items()},
            "equilibrium_residual_N": float(self.equilibrium_residual),
            "equilibrium_force_residual_N": float(self.equilibrium_force_residual),
            "equilibrium_moment_residual_Nm": float(self.equilibrium_moment_residual),
            "max_body_residual_N": float(self.max_body_residual),
            "pose": {k: float(v) for k, v in getattr(pose, "coords", {}).items()},
        }

    def format_table(self) -> str:
        """A text summary with units (µm, µrad, N, N·m) for the command line."""
        d = self.platform_displacement
        lines = ["Platform displacement at the reference point (base frame)"]
        lines.append("  " + "  ".join(f"{n} = {v * 1e6:11.4f} µm" for n, v in zip(("dx", "dy", "dz"), d[:3])))
        lines.append("  " + "  ".join(f"{n} = {v * 1e6:11.4f} µrad" for n, v in zip(("rx", "ry", "rz"), d[3:])))
        w = self.applied_wrench
        lines.append("Applied load on the platform (about the reference point)")
        lines.append(f"  F = [{w[0]:.6g}, {w[1]:.6g}, {w[2]:.6g}] N   M = [{w[3]:.6g}, {w[4]:.6g}, {w[5]:.6g}] N·m")
        lines.append("Joint reactions: wrench of the base-side body on the platform-side body at the joint centre")
        hdr = f"  {'joint':<18}{'frame':<7}{'Fx/N':>13}{'Fy/N':>13}{'Fz/N':>13}{'Mx/N·m':>13}{'My/N·m':>13}{'Mz/N·m':>13}"
        lines.append(hdr)
        for k, r in self.reactions.items():
            for frame, f, m in (("base", r.force, r.moment), ("joint", r.force_local, r.moment_local)):
                vals = "".join(f"{x:13.5g}" for x in np.concatenate([f, m]))
                lines.append(f"  {k if frame == 'base' else '':<18}{frame:<7}{vals}")
        lines.append(f"Equilibrium residual of the platform: {self.equilibrium_force_residual:.3g} N, "
                     f"{self.equilibrium_moment_residual:.3g} N·m; worst body: {self.max_body_residual:.3g} N")
        return "\n".join(lines)
