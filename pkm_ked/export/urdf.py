"""URDF export of a robot at a pose: the spanning tree (see :mod:`pkm_ked.export.tree`) written
with yourdfpy's data classes, its meshes, the loop closures and the joint values.

``export_urdf(robot, pose, "out.urdf")`` writes

* ``out.urdf``: links with visual and collision meshes and inertials (mass kg, centre of mass m
  and inertia kg·m² about it, link frame), joints with the model's origins;
* ``out_meshes/<link>.stl`` (the body, visual and collision) and ``out_meshes/<link>.joints.stl``
  (joint markers, visual only), referenced by relative path;
* ``out.closures.yaml``: the cut loops (:mod:`pkm_ked.export.closures`);
* ``out.joint_values.yaml``: the value of every movable joint at the pose (m, rad); forward
  kinematics at these values reproduces the pose.

Joint limits are the robot file's (``limits``; a cone angle as the box that holds it, see
:func:`pkm_ked.export.tree.build_tree`); a joint without limits gets ±2π (revolute) or ±10 m
(prismatic). Effort and velocity are placeholders of 1e6 (the URDF format requires them).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy

from ..model.robot import Robot
from ..outputs import atomic_output
from ..model.pose import Pose
from . import closures as C
from .meshes import DEFAULT_SEGMENTS
from .tree import COLORS, Tree, build_tree

__all__ = ["UrdfExport", "export_urdf", "to_yourdfpy", "mesh_dir_for"]

_LIMITS = {"revolute": (-2.0 * np.pi, 2.0 * np.pi), "prismatic": (-10.0, 10.0)}
_PLACEHOLDER = 1e6


@dataclass(frozen=True)
class UrdfExport:
    """What :func:`export_urdf` wrote (paths) and the tree it wrote."""

    urdf: Path
    closures: Path
    joint_values: Path
    meshes: tuple[Path, ...]
    tree: Tree


def mesh_dir_for(urdf_path: Path) -> Path:
    """The mesh directory beside a URDF file: ``<stem>_meshes``."""
    urdf_path = Path(urdf_path)
    return urdf_path.with_name(urdf_path.stem + "_meshes")


def _material(kind: str) -> yourdfpy.Material:
    rgba = COLORS.get(kind, COLORS["rigid"])
    return yourdfpy.Material(name=kind, color=yourdfpy.Color(rgba=np.array(rgba)))


def _origin(xyz) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = xyz
    return T


def to_yourdfpy(tree: Tree, mesh_files: dict[str, dict[str, str]]) -> yourdfpy.Robot:
    """yourdfpy data classes for ``tree``; ``mesh_files[link]`` maps ``"structure"`` and
    ``"markers"`` to mesh file names relative to the URDF."""
    links = []
    for body in tree.bodies.values():
        files = mesh_files.get(body.name, {})
        visuals, collisions = [], []
        if "structure" in files:
            geom = yourdfpy.Geometry(mesh=yourdfpy.Mesh(filename=files["structure"]))
            visuals.append(yourdfpy.Visual(name=f"{body.name}.body", origin=np.eye(4), geometry=geom,
                                           material=_material(body.kind)))
            collisions.append(yourdfpy.Collision(name=f"{body.name}.body", origin=np.eye(4), geometry=geom))
        if "markers" in files:
            geom = yourdfpy.Geometry(mesh=yourdfpy.Mesh(filename=files["markers"]))
            visuals.append(yourdfpy.Visual(name=f"{body.name}.joints", origin=np.eye(4), geometry=geom,
                                           material=_material("joint")))
        inertial = None
        if body.inertial is not None:
            inertial = yourdfpy.Inertial(origin=_origin(body.inertial.center_of_mass), mass=float(body.inertial.mass),
                                         inertia=np.asarray(body.inertial.inertia, float))
        links.append(yourdfpy.Link(name=body.name, inertial=inertial, visuals=visuals, collisions=collisions))
    joints = []
    for j in tree.joints:
        limit = None
        if j.type in _LIMITS:
            lo, hi = j.limits if j.limits is not None else _LIMITS[j.type]
            limit = yourdfpy.Limit(effort=_PLACEHOLDER, velocity=_PLACEHOLDER, lower=lo, upper=hi)
        joints.append(yourdfpy.Joint(name=j.name, type=j.type, parent=j.parent, child=j.child,
                                     origin=np.asarray(j.origin, float),
                                     axis=None if j.axis is None else np.asarray(j.axis, float), limit=limit))
    materials = [_material(k) for k in COLORS]
    return yourdfpy.Robot(name=tree.name, links=links, joints=joints, materials=materials)


def export_urdf(robot: Robot, pose: Pose, path, *, segments: int = DEFAULT_SEGMENTS,
                tree_limb: int = 0) -> UrdfExport:
    """Write the URDF, meshes, closures and joint values of ``robot`` at ``pose`` (see the
    module docstring); ``segments`` sides per circle in the meshes."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tree = build_tree(robot, pose, segments=segments, tree_limb=tree_limb)
    mesh_dir = mesh_dir_for(path)
    mesh_dir.mkdir(parents=True, exist_ok=True)
    written, files = [], {}
    for body in tree.bodies.values():
        entry = {}
        if body.structure is not None:
            f = mesh_dir / f"{body.name}.stl"
            with atomic_output(f) as tmp:
                body.structure.export(tmp)
            written.append(f)
            entry["structure"] = f"{mesh_dir.name}/{f.name}"
        if body.markers:
            import trimesh

            f = mesh_dir / f"{body.name}.joints.stl"
            with atomic_output(f) as tmp:
                trimesh.util.concatenate(body.markers).export(tmp)
            written.append(f)
            entry["markers"] = f"{mesh_dir.name}/{f.name}"
        if entry:
            files[body.name] = entry
    urdf = yourdfpy.URDF(robot=to_yourdfpy(tree, files), build_scene_graph=False, load_meshes=False,
                         filename_handler=yourdfpy.filename_handler_null)
    with atomic_output(path) as tmp:
        urdf.write_xml_file(str(tmp))
    closures_path = path.with_suffix(".closures.yaml")
    values_path = path.with_suffix(".joint_values.yaml")
    C.write_closures(closures_path, tree, urdf_name=path.name)
    C.write_joint_values(values_path, tree, pose)
    return UrdfExport(urdf=path, closures=closures_path, joint_values=values_path, meshes=tuple(written), tree=tree)
