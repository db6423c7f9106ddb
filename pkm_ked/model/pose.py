"""The state of a robot at one pose: what kinematics computes and assembly consumes.

All vectors in the base frame unless the name says otherwise; SI units. Built by
:func:`pkm_ked.kinematics.solve_pose`; immutable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["JointState", "LinkState", "LimbState", "Pose", "Coordinates"]


class Coordinates(dict):
    """A read-only name -> value mapping (a pose's coordinates, SI). A ``dict`` for every
    reader (``json``, ``**coords``, ``==``), but assignment raises TypeError: a pose is
    immutable, and a coordinate changed in place would no longer match its frames. Pickles
    and copies as a new read-only mapping."""

    def _read_only(self, *args, **kwargs):
        raise TypeError("a pose's coordinates are read-only; solve another pose with "
                        "robot.pose(**coords)")

    __setitem__ = __delitem__ = __ior__ = _read_only
    clear = pop = popitem = setdefault = update = _read_only

    def __reduce__(self):
        return (type(self), (dict(self),))


def _freeze(obj) -> None:
    """Make the array fields of a state object read-only and its dict fields
    :class:`Coordinates` (a pose is immutable: a value changed in place would silently change
    every result computed from it later)."""
    for name, value in vars(obj).items():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
        elif type(value) is dict:
            object.__setattr__(obj, name, Coordinates(value))


def _made(cls, **fields):
    """An instance of the frozen state dataclass ``cls`` with ``fields`` (every field, each
    in its final form: arrays, which are made read-only here, and no plain dicts), without
    the dataclass's ``__init__``: the pose builders make thousands of these per second and
    the frozen ``__init__`` costs as much as their arithmetic. The instance is the same as
    ``cls(**fields)`` would give."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    for value in fields.values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return obj


@dataclass(frozen=True)
class JointState:
    """One joint at the pose.

    ``p_base``: the joint's centre, where its springs act and its reaction is reported: the
    child frame's origin, except for a telescopic P joint (its frame origin, the gland).
    ``R_base_parent``: the joint frame before its motion (parent side) -> base.
    ``R_base_child``: after its motion (child side) -> base.
    ``R_base_spring``: the frame its translational springs (tx, ty, tz) act in and
    ``R_base_spring_rot`` the frame of its rotational springs (rx, ry, rz), per
    ``Joint.spring_frames`` (:mod:`pkm_ked.kinematics.spring_frames`; by default both the
    child frame, a U joint's its intermediate frame, after the first rotation, in which both
    axes are coordinate axes); ``R_base_spring_rot`` not given: ``R_base_spring``. ``q``: joint variables (P: (1,) m; R: (1,) rad; U: (2,) rad; S: (3,) rotation vector
    of child relative to parent, rad; fixed: (0,)).
    """

    key: str
    type: str
    p_base: np.ndarray
    R_base_parent: np.ndarray
    R_base_child: np.ndarray
    R_base_spring: np.ndarray
    q: np.ndarray
    R_base_spring_rot: np.ndarray | None = None

    def __post_init__(self):
        if self.R_base_spring_rot is None:
            object.__setattr__(self, "R_base_spring_rot", self.R_base_spring)
        _freeze(self)


@dataclass(frozen=True)
class LinkState:
    """One link at the pose: from the centre of the joint before it to the joint after it.

    ``R_base_link``: for an elastic link, its element frame (x along the beam, start to end);
    for a rigid link, the child frame of the joint before it (its inertia's frame).
    """

    key: str
    p_base_start: np.ndarray
    p_base_end: np.ndarray
    R_base_link: np.ndarray

    def __post_init__(self):
        _freeze(self)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.p_base_end - self.p_base_start))


@dataclass(frozen=True)
class LimbState:
    """A limb at the pose. ``R_base_limb`` is the limb frame (columns u, v, w)."""

    name: str
    joints: tuple[JointState, ...]
    links: tuple[LinkState, ...]
    R_base_limb: np.ndarray

    def __post_init__(self):
        _freeze(self)


@dataclass(frozen=True)
class Pose:
    """A solved pose.

    ``coords``: all six platform coordinates by name (independent and dependent), SI.
    ``p_base_platform``, ``R_base_platform``: the platform frame in the base frame.
    ``p_base_reference``: the platform reference point, base frame.
    ``closure_residual``: max loop-closure error after the solve (m or rad).
    ``robot_fingerprint``: the solving robot's :attr:`Robot.geometry_fingerprint` (empty
    for a pose built by hand); assembly refuses a pose solved for another geometry.
    """

    robot_name: str
    coords: dict
    independent: dict
    p_base_platform: np.ndarray
    R_base_platform: np.ndarray
    p_base_reference: np.ndarray
    limbs: tuple[LimbState, ...]
    closure_residual: float = 0.0
    branch: str = ""
    robot_fingerprint: str = ""

    def __post_init__(self):
        _freeze(self)

    def joint(self, key: str) -> JointState:
        for limb in self.limbs:
            for j in limb.joints:
                if j.key == key:
                    return j
        raise KeyError(f"no joint {key!r} at this pose")

    def limb(self, name: str) -> LimbState:
        for limb in self.limbs:
            if limb.name == name:
                return limb
        raise KeyError(f"no limb {name!r} at this pose")
