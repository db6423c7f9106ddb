"""The immutable robot model that every algorithm reads (``Robot`` and its parts).

A robot file (YAML) is validated by :mod:`pkm_ked.topology.schema` and built into these
objects by :mod:`pkm_ked.topology.build`; algorithms are free functions of a ``Robot``
(kinematics, assembly, solvers), in the manner of Pinocchio's Model / algorithm split.

Geometry is described as in URDF, one serial chain per limb from the base to the moving
platform:

* Each joint has an ``origin`` (``xyz`` in m, ``rpy`` in rad, fixed-axis roll-pitch-yaw as in
  URDF: R = Rz(yaw) Ry(pitch) Rx(roll)) relative to the *child frame of the previous joint*
  (for the first joint: relative to the limb's ``mount`` frame, itself given in the base frame).
* Joint motion acts in the joint frame: P translates by q along ``axis``; R rotates by q about
  ``axis``; U rotates by q1 about ``axis`` then by q2 about ``axis2`` (``axis2`` expressed in
  the frame after the first rotation); S rotates freely; ``fixed`` does not move.
* The **last joint of each limb closes the loop**: its centre coincides with the platform point
  ``Limb.platform_origin`` (given in the platform frame), and its child frame is the platform's
  attachment frame. Its freedoms are therefore the loop-closure constraints, not unknowns:
  S imposes 3 position equations, U adds 1 (its two axes stay perpendicular), R adds 2 and
  ``fixed`` adds 3 orientation equations.
* A link is the body between two consecutive joints of a limb. An elastic link is a straight
  beam from the centre of the joint before it to the centre of the joint after it, meshed into
  ``n_elements`` elements; a rigid link is a rigid body with mass and inertia (a carriage).
  Element frame of an elastic link: x along the beam (start to end); y is the start joint's
  child-frame x axis made orthogonal to the beam (its y axis where x is nearly parallel to the
  beam, or ``Link.y_axis`` when given, in that child frame); z = x × y. A section's width runs
  along element y (see :mod:`pkm_ked.elements.sections`).

Joint springs are lumped springs in the joint's spring frames, six directions ordered tx,
ty, tz, rx, ry, rz: the translations act in one frame and the rotations in another
(``Joint.spring_frames``), each one of :data:`SPRING_FRAMES`: ``"parent"`` (the base-side
body's frame at the joint), ``"child"`` (the platform-side body's), ``"intermediate"`` (a U
joint's frame after its first rotation, where both its axes are coordinate axes) or
``"limb"`` (the limb frame u, v, w at the pose, :attr:`Limb.frame_joint`); by default both
are the child frame, a U joint's the intermediate frame (see docs/robot_file.md, "Spring
frames"). Each direction is one of:
``free`` (a freedom of the joint type that is not actuated: no stiffness), a spring of given
stiffness (N/m or N·m/rad), or ``rigid`` (a direction given no spring). An actuated joint's
motion direction is locked: rigid, or the actuator's spring when one is given.

Units are SI everywhere; frames are named in attribute names where they are not obvious.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Literal

import numpy as np

from ..elements.sections import Section
from .material import Material
from ..rotations import euler_matrix

if TYPE_CHECKING:  # pragma: no cover
    from .serial_chain import Damping, SerialChain

__all__ = [
    "JOINT_TYPES",
    "DIRECTIONS",
    "SPRING_FRAMES",
    "Origin",
    "SpringSet",
    "Telescopic",
    "Joint",
    "ElasticLink",
    "RigidLink",
    "Limb",
    "Platform",
    "Payload",
    "PoseCoordinate",
    "PoseSpec",
    "Robot",
]

JointType = Literal["P", "R", "U", "S", "fixed"]
JOINT_TYPES: tuple[str, ...] = ("P", "R", "U", "S", "fixed")
#: order of the six lumped-spring directions in a joint's spring frame
DIRECTIONS: tuple[str, ...] = ("tx", "ty", "tz", "rx", "ry", "rz")
#: the frames a joint's springs can act in (see the module doc and docs/robot_file.md)
SPRING_FRAMES: tuple[str, ...] = ("parent", "child", "intermediate", "limb")


def _ro(a) -> np.ndarray:
    """A read-only float copy (models are immutable)."""
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Origin:
    """A rigid transform: translation ``xyz`` (m) and URDF roll-pitch-yaw ``rpy`` (rad)."""

    xyz: np.ndarray = field(default_factory=lambda: _ro([0.0, 0.0, 0.0]))
    rpy: np.ndarray = field(default_factory=lambda: _ro([0.0, 0.0, 0.0]))

    def __post_init__(self):
        object.__setattr__(self, "xyz", _ro(self.xyz))
        object.__setattr__(self, "rpy", _ro(self.rpy))

    @property
    def R(self) -> np.ndarray:
        """Rotation matrix Rz(yaw) Ry(pitch) Rx(roll), (3, 3)."""
        return euler_matrix("XYZ", self.rpy)

    @property
    def T(self) -> np.ndarray:
        """Homogeneous transform (4, 4)."""
        T = np.eye(4)
        T[:3, :3] = self.R
        T[:3, 3] = self.xyz
        return T


@dataclass(frozen=True)
class SpringSet:
    """Lumped springs of a joint, in its spring frame, directions :data:`DIRECTIONS`.

    ``stiffness[k]`` is the stiffness of direction k (N/m for tx..tz, N·m/rad for rx..rz)
    where ``status[k] == "spring"``; it is 0 where ``status[k]`` is ``"free"`` and inf where
    it is ``"rigid"``.
    """

    status: tuple[str, str, str, str, str, str]
    stiffness: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "stiffness", _ro(self.stiffness))

    @property
    def free(self) -> np.ndarray:
        return np.array([s == "free" for s in self.status])

    @property
    def rigid(self) -> np.ndarray:
        return np.array([s == "rigid" for s in self.status])

    @property
    def spring(self) -> np.ndarray:
        return np.array([s == "spring" for s in self.status])


@dataclass(frozen=True)
class Telescopic:
    """A telescopic prismatic joint: a cylinder (the elastic link before the joint) and a rod
    (the elastic link after it) that slides inside it, coaxial with the joint axis.

    Geometry (see docs/robot_file.md, "Telescopic legs"): the joint's centre is the gland G,
    the joint frame's origin (the cylinder's open end). The cylinder runs from the joint
    before it to G, a fixed length; the rod's *free* part runs from G to the joint after it,
    its length s (the stroke, m) following the pose; the rod's whole length is
    ``rod_length`` (m), so its part inside the cylinder, the overlap, is
    ``rod_length - s``. ``overlap`` says how the overlap is modelled: ``"rigid"`` — the
    rod's inner part adds no compliance and is a rigid body (its mass and inertia, from the
    section of the rod's first element) fixed to the rod at G. A pose needs
    0 < s <= rod_length and rod_length - s <= the cylinder's length (the rod's inner end
    inside the cylinder); otherwise it is refused (``KinematicsError``; sweep status
    ``stroke``).
    """

    rod_length: float
    overlap: Literal["rigid"] = "rigid"


@dataclass(frozen=True)
class Joint:
    """A joint of a limb. ``key`` is ``"<limb>.<joint>"``, the name reactions are keyed by."""

    name: str
    key: str
    type: JointType
    origin: Origin
    #: motion axis in the joint frame (P, R, U's first axis), unit vector; None for S, fixed
    axis: np.ndarray | None
    #: U's second axis, in the frame after the first rotation; None otherwise
    axis2: np.ndarray | None
    actuated: bool
    springs: SpringSet
    #: frame of the translational springs (tx, ty, tz), one of SPRING_FRAMES; None: the
    #: default (child; a U joint's intermediate frame)
    spring_frame: str | None = None
    #: frame of the rotational springs (rx, ry, rz); None: as ``spring_frame``
    spring_frame_rotations: str | None = None
    #: joint value(s) used to pick the assembly branch (initial guess of the IK), SI
    initial: tuple[float, ...] = ()
    #: a telescopic P joint's cylinder-and-rod data (None: the stroke is a rigid gap)
    telescopic: Telescopic | None = None
    #: ((lower, upper), ...) per joint variable (P m, R rad, U q1 and q2 rad); () for none
    limits: tuple[tuple[float, float], ...] = ()
    #: S: the largest angle between the joint frame's z axis on the parent and on the child
    #: side; U: the largest tilt arccos(cos q1 cos q2) of its third axis (rad); None for none
    cone: float | None = None

    def __post_init__(self):
        # what needs no limb (the loader checks the rest, topology/spring_frames.py)
        t, r = self.spring_frames
        bad = [f for f in (t, r) if f not in SPRING_FRAMES or (f == "intermediate" and self.type != "U")]
        if self.type == "U" and r != "intermediate":
            bad.append(r)
        if bad:
            from ..errors import ModelError

            raise ModelError(f"joint {self.key!r}: spring frames (translations {t!r}, rotations {r!r}) "
                             f"are not possible for a{'n' if self.type in ('R', 'S') else ''} {self.type} joint", path=self.key,
                             expected="one of " + ", ".join(SPRING_FRAMES) + "; a U joint's rotations "
                             "in its intermediate frame, which belongs to U joints",
                             got=f"{(t, r)}", hint="see docs/robot_file.md, Spring frames")

    @property
    def spring_frames(self) -> tuple[str, str]:
        """(translations' frame, rotations' frame), defaults resolved (see ``spring_frame``)."""
        t = self.spring_frame or ("intermediate" if self.type == "U" else "child")
        return t, self.spring_frame_rotations or t

    @property
    def n_variables(self) -> int:
        return {"P": 1, "R": 1, "U": 2, "S": 3, "fixed": 0}[self.type]


@dataclass(frozen=True)
class ElasticLink:
    """A straight elastic beam between two consecutive joints' centres.

    ``sections`` has one entry per element (stepped or tapered links), ordered from the
    base-side joint; ``element`` is a kind of :data:`pkm_ked.elements.KINDS`. One mass per
    body: the link's mass (``material.rho`` times its volume) is its weight under gravity and
    its inertia in modal analysis, dynamics and the URDF alike (a massless link has rho 0).
    """

    name: str
    key: str
    material: Material
    sections: tuple[Section, ...]
    element: str = "euler-bernoulli"
    #: element y axis in the start joint's child frame (None: that frame's x, see module doc)
    y_axis: np.ndarray | None = None

    @property
    def n_elements(self) -> int:
        return len(self.sections)


@dataclass(frozen=True)
class RigidLink:
    """A rigid body between two consecutive joints (a carriage, a slider).

    ``mass`` kg; ``center_of_mass`` m and ``inertia`` kg·m² about the centre of mass, both in
    the child frame of the joint before it.
    """

    name: str
    key: str
    mass: float = 0.0
    center_of_mass: np.ndarray = field(default_factory=lambda: _ro([0.0, 0.0, 0.0]))
    inertia: np.ndarray = field(default_factory=lambda: _ro(np.zeros((3, 3))))

    def __post_init__(self):
        object.__setattr__(self, "center_of_mass", _ro(self.center_of_mass))
        object.__setattr__(self, "inertia", _ro(self.inertia))


@dataclass(frozen=True)
class Limb:
    """One kinematic chain from the base to the platform.

    ``joints[k]`` is followed by ``links[k]`` (the body between joint k and joint k+1), so
    ``len(links) == len(joints) - 1``; the last joint closes the loop at ``platform_origin``.
    ``mount`` places the limb's first joint frame chain in the base frame.
    """

    name: str
    mount: Origin
    joints: tuple[Joint, ...]
    links: tuple[ElasticLink | RigidLink, ...]
    #: the closing joint's child frame relative to the platform frame
    platform_origin: Origin
    #: the joint whose child frame is the limb frame (u, v, w): for reporting and for springs
    #: in the ``"limb"`` frame; None: the first R joint, else the first joint
    frame_joint: str | None = None


@dataclass(frozen=True)
class Platform:
    """The rigid moving platform. Vectors in the platform frame (m, kg, kg·m²).

    ``reference_point`` is where platform displacements, Cartesian stiffness and applied
    wrenches are referred to (default the platform frame's origin). The pose coordinates
    p_x, p_y, p_z are always the platform frame's origin (see :class:`PoseSpec`); the two
    coincide unless the file sets a reference point elsewhere. ``inertia`` is about the
    centre of mass.
    """

    mass: float
    center_of_mass: np.ndarray
    inertia: np.ndarray
    reference_point: np.ndarray = field(default_factory=lambda: _ro([0.0, 0.0, 0.0]))

    def __post_init__(self):
        object.__setattr__(self, "center_of_mass", _ro(self.center_of_mass))
        object.__setattr__(self, "inertia", _ro(self.inertia))
        object.__setattr__(self, "reference_point", _ro(self.reference_point))


@dataclass(frozen=True)
class Payload:
    """A rigid payload carried by the platform: mass (kg), centre of mass (platform frame, m),
    inertia about its centre of mass (platform frame, kg·m²)."""

    name: str
    mass: float
    center_of_mass: np.ndarray
    inertia: np.ndarray = field(default_factory=lambda: _ro(np.zeros((3, 3))))

    def __post_init__(self):
        object.__setattr__(self, "center_of_mass", _ro(self.center_of_mass))
        object.__setattr__(self, "inertia", _ro(self.inertia))


@dataclass(frozen=True)
class PoseCoordinate:
    """A named platform pose coordinate (SI: m or rad) with its range and home value."""

    name: str
    kind: Literal["length", "angle"]
    lower: float
    upper: float
    home: float


@dataclass(frozen=True)
class PoseSpec:
    """How a platform pose is parameterized.

    The platform pose is six numbers: the position of the platform frame's origin in the
    base frame, named ``position_names`` (default p_x, p_y, p_z), and three Euler angles of
    ``convention`` (``"ZXZ"``: intrinsic z-x-z, psi precession / theta nutation / phi spin;
    ``"XYZ"``: fixed-axis x then y then z, as URDF rpy), named ``angle_names``. ``independent``
    lists the coordinates the user sets; the others are found by loop closure.
    """

    convention: Literal["ZXZ", "XYZ"]
    position_names: tuple[str, str, str]
    angle_names: tuple[str, str, str]
    independent: tuple[PoseCoordinate, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return self.position_names + self.angle_names

    @property
    def dependent(self) -> tuple[str, ...]:
        ind = {c.name for c in self.independent}
        return tuple(n for n in self.names if n not in ind)

    def home(self) -> dict[str, float]:
        return {c.name: c.home for c in self.independent}


@dataclass(frozen=True)
class Robot:
    """A parallel kinematic machine: limbs, platform, payloads, gravity, pose coordinates.

    Immutable; build it with :func:`pkm_ked.load_robot`. ``gravity`` is the acceleration of
    gravity in the base frame (m/s², e.g. (0, 0, -9.81)); ``source`` keeps the file's citation
    and assumptions verbatim; ``text`` the robot file's content (for result attributes).
    """

    name: str
    limbs: tuple[Limb, ...]
    platform: Platform
    payloads: tuple[Payload, ...]
    gravity: np.ndarray
    pose_spec: PoseSpec
    branch: str = ""
    source: dict = field(default_factory=dict)
    file: str | None = None
    text: str = ""
    #: the tool-side serial chain on the platform (:mod:`pkm_ked.model.serial_chain`), or None
    serial_chain: "SerialChain | None" = None
    #: damping of the elastic motion (the file's ``dynamics.damping``), or None
    damping: "Damping | None" = None

    def __post_init__(self):
        object.__setattr__(self, "gravity", _ro(self.gravity))

    @cached_property
    def geometry_fingerprint(self) -> str:
        """A digest of everything in a Pose that changes the answer: what decides the loop
        closure (limb chains: joint types, origins and axes, mounts, platform attachments; the
        pose parameterization) and the frames a pose carries (the platform reference point,
        spring frames, limb frames, element y axes) — not stiffness, mass or limits: a pose
        solved for one robot is valid for another with the same fingerprint."""
        h = hashlib.sha256()
        h.update(repr((self.pose_spec.convention, self.pose_spec.names)).encode())
        h.update(np.ascontiguousarray(self.platform.reference_point, dtype=float).tobytes())

        def put(*arrays):
            for a in arrays:
                h.update(b"-" if a is None else np.ascontiguousarray(a, dtype=float).tobytes())

        for limb in self.limbs:
            h.update(limb.name.encode())
            put(limb.mount.xyz, limb.mount.rpy, limb.platform_origin.xyz, limb.platform_origin.rpy)
            h.update(f"frame:{limb.frame_joint}".encode())
            for j in limb.joints:
                h.update(f"{j.name}:{j.type}:{j.spring_frames}".encode())
                put(j.origin.xyz, j.origin.rpy, j.axis, j.axis2)
            for link in limb.links:
                put(getattr(link, "y_axis", None))
        return h.hexdigest()[:16]

    def limb(self, name: str) -> Limb:
        for limb in self.limbs:
            if limb.name == name:
                return limb
        raise KeyError(f"no limb {name!r}; limbs: {[l.name for l in self.limbs]}")

    @property
    def joint_keys(self) -> tuple[str, ...]:
        return tuple(j.key for limb in self.limbs for j in limb.joints)

    def pose(self, **coords: float):
        """Solve the pose for the given independent coordinates (SI); see
        :func:`pkm_ked.kinematics.solve_pose`. Missing coordinates take their home values."""
        from ..kinematics import solve_pose

        return solve_pose(self, coords)

    def home_pose(self):
        return self.pose()
