"""Triangle meshes of a robot's bodies, built from trimesh primitives (SI units, metres).

Every mesh is returned in the frame of the body it belongs to:

* a beam element or a whole elastic link: in the **link frame** (the child frame of the joint
  before the link, see :mod:`pkm_ked.model.robot`), the beam running from the link-frame origin (the
  start joint's centre) to ``end`` (the end joint's centre, link frame);
* a section prism (:func:`section_mesh`): in the **element frame** (x along the beam from
  x = 0 to x = length, y along the section width, z along its height, as in
  :mod:`pkm_ked.elements.sections`);
* a joint marker: in the joint frame (its centre at the origin);
* the platform plate and payload markers: in the platform frame.

Sections are drawn exactly where their shape is known (``kind`` circle, tube, rectangle,
hollow_rectangle): tubes as trimesh annuli, solid circles as cylinders, rectangles as boxes,
hollow rectangles as four wall boxes. A ``general`` section is drawn in its envelope as a
hollow shape of the same area (so the mesh mass is right, its second moments only roughly),
or as a solid circle of the same area when it has no envelope. Circular sections use
``segments`` sides on the circle: the polygon loses (2π/N)²/6 of the area, 0.04 % at the
default N = 128.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from ..elements.sections import Section
from ..model.robot import ElasticLink, Payload, Robot

__all__ = [
    "DEFAULT_SEGMENTS",
    "SectionShape",
    "section_shape",
    "section_mesh",
    "element_frames",
    "elastic_link_meshes",
    "elastic_link_mesh",
    "rigid_link_mesh",
    "joint_mesh",
    "platform_mesh",
    "payload_mesh",
    "typical_size",
    "rotation_to_x",
    "frame_about",
]

#: sides of the polygon that stands for a circle in the exported meshes
DEFAULT_SEGMENTS = 128


@dataclass(frozen=True)
class SectionShape:
    """The drawn shape of a section: ``kind`` one of ``"circle"`` (dims (D,)), ``"tube"``
    ((D, d)), ``"box"`` ((width_y, height_z)), ``"hollow_box"`` ((width_y, height_z, wall));
    all in m. ``exact`` is True when the shape is the section itself (its area and second
    moments are those of the section), False for a stand-in of a ``general`` section."""

    kind: str
    dims: tuple[float, ...]
    exact: bool

    @property
    def extent(self) -> float:
        """The largest outer dimension, m."""
        return float(max(self.dims[:2] if self.kind in ("box", "hollow_box") else self.dims[:1]))


def section_shape(section: Section) -> SectionShape:
    """The shape to draw for ``section`` (see the module docstring)."""
    env = tuple(section.envelope or ())
    A = section.A
    exact = section.kind in ("circle", "tube", "rectangle", "hollow_rectangle")
    if env and env[0] == "circle":
        D = float(env[1])
        full = math.pi * D * D / 4.0
        if A >= full * (1.0 - 1e-12):
            return SectionShape("circle", (D,), exact)
        d = math.sqrt(max(D * D - 4.0 * A / math.pi, 0.0))
        return SectionShape("tube", (D, d), exact)
    if env and env[0] == "box":
        b, h = float(env[1]), float(env[2])
        if A >= b * h * (1.0 - 1e-12):
            return SectionShape("box", (b, h), exact)
        # wall t with A = 2 t (b + h) - 4 t², the smaller root
        disc = max((b + h) ** 2 - 4.0 * A, 0.0)
        t = ((b + h) - math.sqrt(disc)) / 4.0
        return SectionShape("hollow_box", (b, h, t), exact)
    return SectionShape("circle", (math.sqrt(4.0 * A / math.pi),), False)


def rotation_to_x() -> np.ndarray:
    """Rotation (4, 4) taking a primitive built along z to run along x (Ry(+90°))."""
    return trimesh.transformations.rotation_matrix(math.pi / 2.0, [0.0, 1.0, 0.0])


def section_mesh(section: Section, length: float, *, segments: int = DEFAULT_SEGMENTS) -> trimesh.Trimesh:
    """A prism of ``section`` from x = 0 to x = ``length`` (m), element frame."""
    shape = section_shape(section)
    L = float(length)
    along_x = trimesh.transformations.translation_matrix([L / 2.0, 0.0, 0.0]) @ rotation_to_x()
    if shape.kind == "circle":
        return trimesh.creation.cylinder(radius=shape.dims[0] / 2.0, height=L, sections=segments,
                                         transform=along_x)
    if shape.kind == "tube":
        D, d = shape.dims
        return trimesh.creation.annulus(r_min=d / 2.0, r_max=D / 2.0, height=L, sections=segments,
                                        transform=along_x)
    if shape.kind == "box":
        b, h = shape.dims
        return trimesh.creation.box(extents=[L, b, h],
                                    transform=trimesh.transformations.translation_matrix([L / 2.0, 0, 0]))
    b, h, t = shape.dims
    walls = []
    # top and bottom walls span the full width; the side walls fill the height between them
    for y, z, ey, ez in ((0.0, (h - t) / 2.0, b, t), (0.0, -(h - t) / 2.0, b, t),
                         ((b - t) / 2.0, 0.0, t, h - 2.0 * t), (-(b - t) / 2.0, 0.0, t, h - 2.0 * t)):
        walls.append(trimesh.creation.box(
            extents=[L, ey, ez], transform=trimesh.transformations.translation_matrix([L / 2.0, y, z])))
    return trimesh.util.concatenate(walls)


def frame_about(x_axis: np.ndarray, y_hint: np.ndarray) -> np.ndarray:
    """Right-handed frame (3, 3), columns x, y, z: x = ``x_axis`` normalized, y = ``y_hint`` made
    orthogonal to x."""
    x = np.asarray(x_axis, float)
    x = x / np.linalg.norm(x)
    y = np.asarray(y_hint, float) - np.dot(y_hint, x) * x
    y = y / np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def element_frames(link: ElasticLink, end: np.ndarray, R_link_elem: np.ndarray | None = None) -> list[np.ndarray]:
    """Homogeneous transforms (4, 4) link frame <- element e's frame, one per element.

    ``end``: the end joint's centre in the link frame (m); elements have equal lengths
    |end| / n_elements. ``R_link_elem``: the element frame in the link frame (from the pose's
    ``LinkState.R_base_link``); None builds it by the rule of :mod:`pkm_ked.model.robot`.
    """
    end = np.asarray(end, float)
    if R_link_elem is None:
        x = end / np.linalg.norm(end)
        if link.y_axis is not None:
            hint = np.asarray(link.y_axis, float)
        else:
            hint = np.array([1.0, 0.0, 0.0]) if abs(x[0]) < 0.99 else np.array([0.0, 1.0, 0.0])
        R_link_elem = frame_about(x, hint)
    n = link.n_elements
    out = []
    for e in range(n):
        T = np.eye(4)
        T[:3, :3] = R_link_elem
        T[:3, 3] = end * (e / n)
        out.append(T)
    return out


def elastic_link_meshes(link: ElasticLink, end: np.ndarray, R_link_elem: np.ndarray | None = None, *,
                        segments: int = DEFAULT_SEGMENTS, merge: bool = False) -> list[trimesh.Trimesh]:
    """Meshes of an elastic link's elements, link frame (one per element, or one per run of
    equal consecutive sections when ``merge``)."""
    end = np.asarray(end, float)
    L_e = float(np.linalg.norm(end)) / link.n_elements
    frames = element_frames(link, end, R_link_elem)
    meshes = []
    e = 0
    while e < link.n_elements:
        run = 1
        if merge:
            while e + run < link.n_elements and link.sections[e + run] == link.sections[e]:
                run += 1
        m = section_mesh(link.sections[e], L_e * run, segments=segments)
        m.apply_transform(frames[e])
        meshes.append(m)
        e += run
    return meshes


def elastic_link_mesh(link: ElasticLink, end: np.ndarray, R_link_elem: np.ndarray | None = None, *,
                      segments: int = DEFAULT_SEGMENTS) -> trimesh.Trimesh:
    """The whole elastic link as one mesh, link frame (equal consecutive sections merged)."""
    return trimesh.util.concatenate(elastic_link_meshes(link, end, R_link_elem, segments=segments, merge=True))


def rigid_link_mesh(end: np.ndarray, size: float) -> trimesh.Trimesh:
    """A rigid link (carriage) drawn as a block of side ``size`` (m) at the link-frame origin,
    with a bar of half that width to the end joint's centre ``end`` (link frame) when it is apart."""
    parts = [trimesh.creation.box(extents=[size, size, size])]
    end = np.asarray(end, float)
    L = float(np.linalg.norm(end))
    if L > 1e-9:
        bar = trimesh.creation.cylinder(radius=size / 4.0, segment=[np.zeros(3), end], sections=16)
        parts.append(bar)
    return trimesh.util.concatenate(parts)


def joint_mesh(joint_type: str, axis: np.ndarray | None, axis2: np.ndarray | None, size: float,
               *, segments: int = 32) -> trimesh.Trimesh:
    """A marker for a joint, joint frame, ``size`` (m) its diameter: a sphere for S, a cylinder
    along the axis for R, two crossed cylinders for U, a square rail along the axis for P, a
    small cube for fixed."""
    r = size / 2.0
    if joint_type == "S":
        return trimesh.creation.icosphere(subdivisions=2, radius=r)
    if joint_type == "R":
        a = np.asarray(axis, float)
        return trimesh.creation.cylinder(radius=r * 0.8, segment=[-a * size * 0.7, a * size * 0.7], sections=segments)
    if joint_type == "U":
        a1 = np.asarray(axis, float)
        a2 = np.asarray(axis2, float)
        return trimesh.util.concatenate([
            trimesh.creation.cylinder(radius=r * 0.5, segment=[-a1 * size * 0.7, a1 * size * 0.7], sections=segments),
            trimesh.creation.cylinder(radius=r * 0.5, segment=[-a2 * size * 0.7, a2 * size * 0.7], sections=segments),
        ])
    if joint_type == "P":
        a = np.asarray(axis, float)
        return trimesh.creation.cylinder(radius=r * 0.4, segment=[-a * size * 2.0, a * size * 2.0], sections=4)
    return trimesh.creation.box(extents=[size * 0.6] * 3)


def _attachment_points(robot: Robot) -> np.ndarray:
    pts = [np.asarray(l.platform_origin.xyz, float) for l in robot.limbs]
    pts.append(np.asarray(robot.platform.reference_point, float))
    return np.array(pts)


def platform_mesh(robot: Robot, size: float) -> trimesh.Trimesh:
    """The platform drawn as the convex hull of balls of diameter ``size`` (m) about its limb
    attachment points and reference point, platform frame (the model gives no platform shape)."""
    ball = trimesh.creation.icosphere(subdivisions=1, radius=size / 2.0).vertices
    pts = np.vstack([p + ball for p in _attachment_points(robot)])
    return trimesh.convex.convex_hull(pts)


def payload_mesh(payload: Payload, *, density: float = 7850.0, max_diameter: float | None = None) -> trimesh.Trimesh:
    """A payload drawn as a ball at its centre of mass, platform frame: the ball of its mass in
    ``density`` (kg/m³, steel by default), no wider than ``max_diameter`` (m) when given. A
    payload is a lumped mass, not a shape: a marker keeps it from hiding the machine (its
    inertia is in the URDF's inertial, not in the mesh)."""
    m = max(float(payload.mass), 1e-6)
    r = (3.0 * m / (4.0 * math.pi * density)) ** (1.0 / 3.0)
    if max_diameter is not None:
        r = min(r, max_diameter / 2.0)
    ball = trimesh.creation.icosphere(subdivisions=2, radius=r)
    ball.apply_translation(np.asarray(payload.center_of_mass, float))
    return ball


def typical_size(robot: Robot) -> float:
    """A drawing size for joint markers and carriages, m: the median outer section dimension
    of the elastic links (0.03 m without elastic links)."""
    dims = [section_shape(s).extent for limb in robot.limbs for link in limb.links
            if isinstance(link, ElasticLink) for s in link.sections]
    return float(np.median(dims)) if dims else 0.03
