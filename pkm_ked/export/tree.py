"""The spanning tree of a robot at a pose: bodies, tree joints, loop cuts and joint values.

The loops of a parallel machine are cut where Pinocchio's rigid constraints can express the
cut joint: at an S joint (a 3D constraint, point coincidence) or at a fixed joint (6D, frame
coincidence). The platform hangs off the **first limb** (``tree_limb``): that limb's closing
joint stays a real joint of the tree, followed by a fixed joint from its child frame to the
platform frame. Every other limb ends at its closing joint's parent-side link, where a
massless frame link ``<joint>.limb_side`` (the closing joint's parent frame, fixed to that
link) marks the cut. Its partner ``<joint>.platform_side`` depends on the closing joint:

* S or fixed: the joint's child frame, fixed to the platform; the cut is the joint itself
  (``3D`` for S, ``6D`` for fixed);
* R, U or P (which no rigid constraint of Pinocchio expresses): the joint stays in the tree,
  **reversed**, hanging off the platform: the platform carries ``<joint>.child`` (the joint's
  child frame), from which the joint's own tree joints run backwards (U: ``<key>.q2`` about
  ``axis2``, then ``<key>.q1`` about ``axis``; R, P: ``<key>``) to ``<joint>.platform_side``,
  the joint's parent frame seen from the platform. The cut is a 6D weld of the two copies of
  the parent frame. A reversed joint's value is the negative of the model's joint variable.

Model joints become tree joints as follows (URDF types): P -> one prismatic joint, R -> one
revolute joint, U -> two revolute joints (``<key>.q1`` about ``axis``, ``<key>.q2`` about
``axis2``, with a massless link ``<key>.u`` between them), S -> three revolute joints about the
parent frame's x, then the new y, then the new z (``<key>.rx``, ``.ry``, ``.rz``; massless
links ``<key>.sx``, ``<key>.sy``): R_parent_child = Rx(a) Ry(b) Rz(c), which is singular only
at b = ±90°. fixed -> fixed. Single-variable joints keep the model key as their name. The
joint origins are the model's (the first joint's composed with the limb's mount), so the
tree at zero joint values is the model at q = 0, and :attr:`Tree.joint_values` holds the
values of the exported pose (m, rad).

Bodies are named by the model's link keys; ``base`` is the fixed base, ``platform`` the
platform, ``payload.<name>`` each payload (fixed to the platform).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

from ..errors import ModelError
from ..model.inertia import MassProperties, combine, elastic_link_inertia, overlap_inertia, rigid_link_inertia
from ..model.robot import ElasticLink, Joint, RigidLink, Robot
from ..model.pose import Pose
from . import meshes as M

__all__ = ["Body", "TreeJoint", "Cut", "Tree", "build_tree", "xyz_angles", "motion"]

#: colours (RGBA 0..1) of the drawn bodies
COLORS = {
    "elastic": (0.27, 0.51, 0.71, 1.0),
    "rigid": (0.55, 0.55, 0.58, 1.0),
    "platform": (0.93, 0.60, 0.20, 1.0),
    "payload": (0.60, 0.40, 0.70, 1.0),
    "joint": (0.30, 0.30, 0.33, 1.0),
    "base": (0.40, 0.40, 0.40, 1.0),
}


@dataclass
class Body:
    """A tree link. ``structure``: the body's own mesh (link frame; visual and collision);
    ``markers``: joint markers drawn on it (visual only); ``inertial``: mass properties in the
    link frame (None for massless frame links); ``kind`` a key of :data:`COLORS`."""

    name: str
    kind: str = "frame"
    structure: trimesh.Trimesh | None = None
    markers: list = field(default_factory=list)
    inertial: MassProperties | None = None
    model_link: str | None = None


@dataclass(frozen=True)
class TreeJoint:
    """A tree joint: URDF ``type`` (revolute, prismatic, fixed), ``origin`` (4, 4) parent link
    frame -> joint frame, unit ``axis`` in the joint frame, ``value`` at the pose (m or rad),
    the model joint ``model_key`` it belongs to (None for attachments)."""

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray | None = None
    value: float = 0.0
    model_key: str | None = None
    actuated: bool = False
    #: (lower, upper) from the model joint's limits (m or rad), None where it has none
    limits: tuple[float, float] | None = None


@dataclass(frozen=True)
class Cut:
    """A loop cut at a limb's closing joint. ``limb_frame`` (the joint's parent frame, on the
    limb) and ``platform_frame`` (reached from the platform) are tree link names; ``constraint``
    the Pinocchio constraint between them: ``"3D"`` (the origins coincide: a cut S joint) or
    ``"6D"`` (the frames coincide: a cut fixed joint, or the weld behind a reversed R, U or P,
    see the module docstring); ``type`` is the closing joint's type; ``axis``/``axis2`` its axes
    (in the limb frame, and for U's second axis in the frame after the first rotation); ``q``
    its variables at the exported pose."""

    joint: str
    type: str
    limb: str
    limb_frame: str
    platform_frame: str
    axis: np.ndarray | None
    axis2: np.ndarray | None
    q: np.ndarray
    constraint: str = "3D"


@dataclass
class Tree:
    """The spanning tree. ``T_base`` maps each link name to its frame at the exported pose
    (4, 4, base frame), by forward kinematics of the tree at ``joint_values``.
    ``joint_link`` maps each model joint key to the tree link whose frame is the joint's child
    frame (for a cut S or fixed joint: its ``platform_side`` frame; for a reversed joint:
    ``<joint>.child``). ``mobility``: the robot's degrees of freedom (its independent pose
    coordinates), which the tree's dofs less the cuts' independent constraints must equal."""

    name: str
    tree_limb: str
    bodies: dict[str, Body]
    joints: list[TreeJoint]
    cuts: list[Cut]
    joint_link: dict[str, str]
    T_base: dict[str, np.ndarray]
    mobility: int = 0

    @property
    def joint_values(self) -> dict[str, float]:
        """Values of the movable tree joints at the pose, by tree joint name (m, rad)."""
        return {j.name: j.value for j in self.joints if j.type != "fixed"}

    @property
    def actuated(self) -> list[str]:
        """Names of the actuated tree joints."""
        return [j.name for j in self.joints if j.actuated]

    @property
    def passive(self) -> list[str]:
        """Names of the movable tree joints that are not actuated."""
        return [j.name for j in self.joints if j.type != "fixed" and not j.actuated]


def _rot(axis, angle) -> np.ndarray:
    return trimesh.transformations.rotation_matrix(angle, axis)


def motion(tj: TreeJoint, value: float | None = None) -> np.ndarray:
    """The tree joint's motion (4, 4) at ``value`` (its own value when None)."""
    q = tj.value if value is None else value
    if tj.type == "revolute":
        return _rot(tj.axis, q)
    if tj.type == "prismatic":
        return trimesh.transformations.translation_matrix(np.asarray(tj.axis) * q)
    return np.eye(4)


def xyz_angles(R: np.ndarray) -> tuple[float, float, float]:
    """Angles (a, b, c) with R = Rx(a) Ry(b) Rz(c) (rad), b in [-π/2, π/2]."""
    b = np.arctan2(R[0, 2], np.hypot(R[0, 0], R[0, 1]))
    a = np.arctan2(-R[1, 2], R[2, 2])
    c = np.arctan2(-R[0, 1], R[0, 0])
    return float(a), float(b), float(c)


def _unique(name: str, taken: set) -> str:
    out = name
    while out in taken:
        out += "_"
    taken.add(out)
    return out


def _joint_values(joint: Joint, state) -> list[float]:
    """The tree joints' values for a model joint at the pose."""
    q = np.asarray(state.q, float)
    if joint.type in ("P", "R"):
        return [float(q[0])]
    if joint.type == "U":
        return [float(q[0]), float(q[1])]
    if joint.type == "S":
        R_rel = np.asarray(state.R_base_parent).T @ np.asarray(state.R_base_child)
        return list(xyz_angles(R_rel))
    return []


def _sub_limits(joint: Joint) -> list:
    """(lower, upper) or None per tree joint of ``joint`` (see :func:`_sub_joints`). A cone
    angle c (S: Rx(a) Ry(b) Rz(c) has cone angle arccos(cos a cos b); U: arccos(cos q1 cos q2))
    becomes |a|, |b| <= c (resp. |q1|, |q2| <= c): the smallest box that holds the cone."""
    n = {"P": 1, "R": 1, "U": 2, "S": 3}.get(joint.type, 1)
    out = [tuple(lim) for lim in joint.limits] + [None] * (n - len(joint.limits))
    if joint.cone is not None:
        c = float(joint.cone)
        for k in range(2):
            lo, hi = out[k] if out[k] is not None else (-c, c)
            out[k] = (max(lo, -c), min(hi, c))
    return out


def _sub_joints(joint: Joint) -> list[tuple[str, str, np.ndarray | None]]:
    """(name suffix, URDF type, axis) of each tree joint a model joint becomes."""
    t = joint.type
    if t == "P":
        return [("", "prismatic", joint.axis)]
    if t == "R":
        return [("", "revolute", joint.axis)]
    if t == "U":
        return [(".q1", "revolute", joint.axis), (".q2", "revolute", joint.axis2)]
    if t == "S":
        return [(".rx", "revolute", np.array([1.0, 0, 0])), (".ry", "revolute", np.array([0, 1.0, 0])),
                (".rz", "revolute", np.array([0, 0, 1.0]))]
    return [("", "fixed", None)]


def build_tree(robot: Robot, pose: Pose, *, segments: int = M.DEFAULT_SEGMENTS, tree_limb: int = 0) -> Tree:
    """The spanning tree of ``robot`` at ``pose`` with meshes of ``segments`` sides per circle."""
    if not robot.limbs:
        raise ModelError("the robot has no limbs to export", path="limbs")
    size = M.typical_size(robot)
    taken: set[str] = {"base", "platform"}
    bodies: dict[str, Body] = {"base": Body("base", kind="base"), "platform": Body("platform", kind="platform")}
    joints: list[TreeJoint] = []
    cuts: list[Cut] = []
    joint_link: dict[str, str] = {}
    pl = robot.platform
    bodies["platform"].inertial = MassProperties(float(pl.mass), np.asarray(pl.center_of_mass, float),
                                                 np.asarray(pl.inertia, float))
    bodies["platform"].structure = M.platform_mesh(robot, 0.6 * size)
    for payload in robot.payloads:
        name = _unique(f"payload.{payload.name}", taken)
        bodies[name] = Body(name, kind="payload", structure=M.payload_mesh(payload, max_diameter=1.5 * size),
                            inertial=MassProperties(float(payload.mass), np.asarray(payload.center_of_mass, float),
                                                    np.asarray(payload.inertia, float)))
        joints.append(TreeJoint(f"{name}.fixed", "fixed", "platform", name, np.eye(4)))

    for li, limb in enumerate(robot.limbs):
        state = pose.limb(limb.name)
        in_tree = li == tree_limb
        link_names = [_unique(link.key, taken) for link in limb.links]
        for link, name in zip(limb.links, link_names):
            bodies[name] = Body(name, kind="elastic" if isinstance(link, ElasticLink) else "rigid", model_link=link.key)
        prev = "base"
        last = len(limb.joints) - 1
        for k, joint in enumerate(limb.joints):
            origin = joint.origin.T if k else limb.mount.T @ joint.origin.T
            js = state.joints[k]
            if k == last and not in_tree:
                lf = _unique(f"{joint.key}.limb_side", taken)
                pf = _unique(f"{joint.key}.platform_side", taken)
                bodies[lf] = Body(lf)
                bodies[pf] = Body(pf)
                joints.append(TreeJoint(f"{lf}.fixed", "fixed", prev, lf, origin, model_key=joint.key))
                if joint.type in ("S", "fixed"):
                    joints.append(TreeJoint(f"{pf}.fixed", "fixed", "platform", pf, limb.platform_origin.T,
                                            model_key=joint.key))
                    _add_marker(bodies[lf], joint, size)
                    joint_link[joint.key] = pf
                    constraint = "3D" if joint.type == "S" else "6D"
                else:
                    joint_link[joint.key] = _reversed_joint(joint, js, limb.platform_origin.T, pf, bodies, joints,
                                                            taken, size)
                    constraint = "6D"
                cuts.append(Cut(joint=joint.key, type=joint.type, limb=limb.name, limb_frame=lf, platform_frame=pf,
                                axis=None if joint.axis is None else np.asarray(joint.axis, float),
                                axis2=None if joint.axis2 is None else np.asarray(joint.axis2, float),
                                q=np.asarray(js.q, float), constraint=constraint))
                break
            child = link_names[k] if k < last else _unique(f"{joint.key}.child", taken)
            if k == last:
                bodies[child] = Body(child)
            subs = _sub_joints(joint)
            values = _joint_values(joint, js) or [0.0]
            limits = _sub_limits(joint)
            parent = prev
            for s, (suffix, utype, axis) in enumerate(subs):
                is_last = s == len(subs) - 1
                c = child if is_last else _unique(f"{joint.key}.{'u' if joint.type == 'U' else 's' + 'xy'[s]}", taken)
                if not is_last:
                    bodies[c] = Body(c)
                joints.append(TreeJoint(_unique(joint.key + suffix, taken), utype, parent, c,
                                        origin if s == 0 else np.eye(4),
                                        None if axis is None else np.asarray(axis, float),
                                        values[s] if utype != "fixed" else 0.0, joint.key,
                                        actuated=joint.actuated and s == 0,
                                        limits=limits[s] if utype != "fixed" else None))
                parent = c
            if joint.type == "P":
                # the rail stays with the parent body, at the joint frame
                bodies[prev].markers.append(M.joint_mesh("P", joint.axis, None, size).apply_transform(origin))
            elif joint.type == "U":
                bodies[joints[-2].child].markers.append(M.joint_mesh("U", joint.axis, joint.axis2, size))
            else:
                _add_marker(bodies[child], joint, size)
            joint_link[joint.key] = child
            prev = child
            if k == last:
                joints.append(TreeJoint("platform.fixed", "fixed", child, "platform",
                                        np.linalg.inv(limb.platform_origin.T)))
    T_base = forward_kinematics(joints)
    # geometry and inertia of the model links, in their link frames, from the pose
    for limb in robot.limbs:
        state = pose.limb(limb.name)
        for k, link in enumerate(limb.links):
            name = next(b.name for b in bodies.values() if b.model_link == link.key)
            T = T_base[name]
            ls = state.links[k]
            start = T[:3, :3].T @ (np.asarray(ls.p_base_start) - T[:3, 3])
            end = T[:3, :3].T @ (np.asarray(ls.p_base_end) - T[:3, 3])
            body = bodies[name]
            if isinstance(link, ElasticLink):
                R_le = T[:3, :3].T @ np.asarray(ls.R_base_link)
                mp = elastic_link_inertia(link, end - start, R_le)
                parts = [MassProperties(mp.mass, mp.center_of_mass + start, mp.inertia)]
                tele = limb.joints[k].telescopic
                drawn_start, drawn = start, end - start
                if tele is not None:  # the rod's inner part, inside the cylinder (rigid overlap)
                    m_o, c_o, I_o = overlap_inertia(link, tele.rod_length - ls.length)
                    parts.append(MassProperties(float(m_o), start + R_le @ c_o, R_le @ I_o @ R_le.T))
                    # drawn whole: from its inner end inside the cylinder to the joint after it
                    drawn = drawn * (tele.rod_length / ls.length)
                    drawn_start = end - drawn
                shift = trimesh.transformations.translation_matrix(drawn_start)
                body.structure = M.elastic_link_mesh(link, drawn, R_le, segments=segments).apply_transform(shift)
                body.inertial = combine(parts)
            else:
                body.structure = M.rigid_link_mesh(end, size)
                body.inertial = rigid_link_inertia(link) if isinstance(link, RigidLink) else None
    return Tree(name=robot.name, tree_limb=robot.limbs[tree_limb].name, bodies=bodies, joints=joints, cuts=cuts,
                joint_link=joint_link, T_base=T_base, mobility=len(robot.pose_spec.independent))


def _reversed_joint(joint: Joint, state, T_platform_child: np.ndarray, end: str, bodies: dict, joints: list,
                    taken: set, size: float) -> str:
    """Hang a closing R, U or P joint off the platform, reversed, ending at the link ``end``
    (the joint's parent frame); returns the name of the joint's child-frame link.

    T_parent_child = R(a1, q1) R(a2, q2) for a U, so T_child_parent = R(a2, -q2) R(a1, -q1): the
    child frame turns about ``axis2`` by -q2, then about ``axis`` by -q1 (each axis has the same
    coordinates before and after its own rotation). R: -q about ``axis``; P: -s along ``axis``."""
    child = _unique(f"{joint.key}.child", taken)
    bodies[child] = Body(child)
    joints.append(TreeJoint(f"{child}.fixed", "fixed", "platform", child, T_platform_child, model_key=joint.key))
    values = _joint_values(joint, state)
    subs = list(zip(_sub_joints(joint), values))[::-1]
    parent = child
    for s, ((suffix, utype, axis), value) in enumerate(subs):
        c = end if s == len(subs) - 1 else _unique(f"{joint.key}.u", taken)
        if c != end:
            bodies[c] = Body(c)
        joints.append(TreeJoint(_unique(joint.key + suffix, taken), utype, parent, c, np.eye(4),
                                np.asarray(axis, float), -value, joint.key, actuated=joint.actuated and s == len(subs) - 1))
        parent = c
    if joint.type == "U":
        # the cross sits in the intermediate frame, as in the forward U
        bodies[joints[-1].parent].markers.append(M.joint_mesh("U", joint.axis, joint.axis2, size))
    elif joint.type == "R":
        _add_marker(bodies[child], joint, size)
    else:
        bodies[end].markers.append(M.joint_mesh("P", joint.axis, None, size))
    return child


def _add_marker(body: Body, joint: Joint, size: float) -> None:
    body.markers.append(M.joint_mesh(joint.type, joint.axis, joint.axis2, size))


def forward_kinematics(joints: list[TreeJoint], values: dict[str, float] | None = None) -> dict[str, np.ndarray]:
    """Link frames (4, 4, base frame) of a tree whose joints are listed parents first."""
    T = {"base": np.eye(4)}
    pending = list(joints)
    while pending:
        rest = []
        for j in pending:
            if j.parent in T:
                v = None if values is None else values.get(j.name)
                T[j.child] = T[j.parent] @ j.origin @ motion(j, v)
            else:
                rest.append(j)
        if len(rest) == len(pending):
            raise ModelError("the spanning tree is not connected to the base",
                             got=", ".join(j.name for j in rest))
        pending = rest
    return T
