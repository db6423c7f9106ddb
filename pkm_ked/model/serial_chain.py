"""Model parts for dynamics: the tool-side serial chain on the platform and the damping.

A :class:`SerialChain` is a rigid tree of bodies mounted on the moving platform (the
polishing robot's 2R joints and grinding head): it is not part of the elastic structure; it
loads the platform with the wrench of :func:`pkm_ked.serial_wrench` (gravity, the process
force at the tool, inertial forces of its own joint motion and of the platform's motion).

Frames, as in URDF: ``SerialChain.mount`` places the chain's root frame in the platform frame.
A joint's ``origin`` places its joint frame in its parent's frame (the root frame for parent
``"mount"``, else the parent body's frame); the child body's frame is the joint frame after
the motion (R: rotated by q about ``axis``; P: translated by q along ``axis``; fixed: none).
A body's centre of mass and its inertia (about the centre of mass) are in the body frame.
Units SI (kg, m, kg·m², rad).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from .robot import Origin, _ro

__all__ = ["SerialBody", "SerialJoint", "ToolPoint", "SerialChain", "Damping"]


@dataclass(frozen=True)
class SerialBody:
    """A rigid body of the chain: ``mass`` kg, ``center_of_mass`` (3,) m and ``inertia``
    (3, 3) kg·m² about the centre of mass, both in the body frame."""

    name: str
    mass: float
    center_of_mass: np.ndarray
    inertia: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "center_of_mass", _ro(self.center_of_mass))
        object.__setattr__(self, "inertia", _ro(self.inertia))


@dataclass(frozen=True)
class SerialJoint:
    """A joint of the chain. ``parent``: ``"mount"`` or a body name; ``child``: a body name;
    ``origin``: joint frame in the parent frame; ``axis``: unit (3,) in the joint frame
    (zeros for fixed). ``type``: ``"R"``, ``"P"`` or ``"fixed"``."""

    name: str
    type: Literal["R", "P", "fixed"]
    parent: str
    child: str
    origin: Origin
    axis: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "axis", _ro(self.axis))


@dataclass(frozen=True)
class ToolPoint:
    """Where the process force acts: point ``xyz`` (m) and unit ``axis`` in the frame of
    ``body``. The process force on the tool is ``-force * axis`` (the workpiece pushes the
    tool back along its axis, Eq. (4) of the polishing paper: F_gri = -P_gri pi D^2/4 e_z8)."""

    body: str
    xyz: np.ndarray
    axis: np.ndarray
    #: magnitude of the process force, N (P * pi D^2 / 4 when given as pressure and diameter)
    force: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "xyz", _ro(self.xyz))
        object.__setattr__(self, "axis", _ro(self.axis))


@dataclass(frozen=True)
class SerialChain:
    """A rigid tool-side chain on the platform (see the module doc).

    ``joints`` are in topological order (a joint's parent is ``"mount"`` or the child of an
    earlier joint); ``bodies`` maps body names to :class:`SerialBody` (the root frame may carry
    a body named by ``root_body``, fixed to the mount). ``home``: joint values (rad, m) of the
    rest configuration, in which the chain's bodies are also the robot's payloads named
    ``payload_names`` (so statics, modes and sweeps see its weight and locked inertia).
    ``urdf``: the URDF file it was read from (None if inline).
    """

    mount: Origin
    joints: tuple[SerialJoint, ...]
    bodies: tuple[SerialBody, ...]
    tool: ToolPoint
    home: tuple[float, ...] = ()
    root_body: str | None = None
    payload_names: tuple[str, ...] = ()
    urdf: str | None = None

    @property
    def movable(self) -> tuple[SerialJoint, ...]:
        """The R and P joints, in order: the joints a trajectory drives."""
        return tuple(j for j in self.joints if j.type != "fixed")

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the movable joints (``Trajectory.serial_joints`` order)."""
        return tuple(j.name for j in self.movable)

    def body(self, name: str) -> SerialBody:
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(f"no serial-chain body {name!r}; bodies: {[b.name for b in self.bodies]}")

    @property
    def mass(self) -> float:
        return float(sum(b.mass for b in self.bodies))


@dataclass(frozen=True)
class Damping:
    """Damping of the elastic motion (the file's ``dynamics.damping``).

    ``kind == "rayleigh"``: C = lambda1 M + lambda2 K (lambda1 1/s, lambda2 s), as Table III
    of the polishing paper. ``kind == "modal"``: damping ratios ``ratios`` per mode (the last
    one applies to every higher mode).
    """

    kind: Literal["rayleigh", "modal"]
    lambda1: float = 0.0
    lambda2: float = 0.0
    ratios: tuple[float, ...] = field(default_factory=tuple)
