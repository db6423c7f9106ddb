"""Loop closures of an exported spanning tree, and the joint values of the exported pose.

The closures file is the YAML companion of the tree URDF read by the loader of the Pinocchio
team's example-parallel-robots (``completeRobotLoader`` in ``example_parallel_robots/
loader_tools.py``; the actuation model of toolbox-parallel-robots). It carries the keys that
loader reads:

* ``closed_loop``: the frame pairs ``[limb_side, platform_side]`` of each cut (URDF link
  names, so Pinocchio BODY frames);
* ``type``: each cut's rigid constraint, ``3D`` (the two frame origins coincide: a cut S
  joint) or ``6D`` (the frames coincide: a cut fixed joint, or the weld behind a closing R, U
  or P joint that the tree keeps reversed, see :mod:`pkm_ked.export.tree`);
* ``name_mot``: the actuated joints (exact URDF joint names);
* ``joint_name`` / ``joint_type``: joints the loader should rebuild as another joint type
  (always empty: every tree joint is already a URDF revolute, prismatic or fixed joint);

and for other readers ``passive_joints`` (every other movable joint), ``mobility`` (the
robot's degrees of freedom: tree dofs minus the rank of the constraints) and ``cuts``, one
entry per cut: the joint it closes (``<limb>.<joint>``), its type and Pinocchio constraint,
its axes in the limb-side frame, its variables at the exported pose (rad; S: the rotation
vector of the platform side relative to the limb side).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq

from ..model.pose import Pose
from .tree import Cut, Tree

__all__ = ["CONSTRAINT", "closures_document", "write_closures", "read_closures",
           "write_joint_values", "read_joint_values", "cut_residual"]

#: Pinocchio's rigid constraints: description and number of equations
CONSTRAINT = {
    "3D": ("point coincidence", 3),
    "6D": ("frame coincidence", 6),
}


def _flow(values) -> CommentedSeq:
    seq = CommentedSeq([float(v) if isinstance(v, (float, np.floating, int, np.integer)) else v for v in values])
    seq.fa.set_flow_style()
    return seq


def _yaml() -> YAML:
    y = YAML()
    y.default_flow_style = False
    y.width = 120
    return y


def closures_document(tree: Tree, urdf_name: str = "") -> CommentedMap:
    """The closures file's content (see the module docstring)."""
    doc = CommentedMap()
    doc["robot"] = tree.name
    if urdf_name:
        doc["urdf"] = urdf_name
    doc["tree_limb"] = tree.tree_limb
    doc["closed_loop"] = CommentedSeq([_flow([c.limb_frame, c.platform_frame]) for c in tree.cuts])
    doc["type"] = _flow([c.constraint for c in tree.cuts])
    doc["name_mot"] = _flow(tree.actuated)
    doc["joint_name"] = _flow([])
    doc["joint_type"] = _flow([])
    doc["passive_joints"] = _flow(tree.passive)
    doc["mobility"] = int(tree.mobility)
    cuts = CommentedSeq()
    for c in tree.cuts:
        entry = CommentedMap()
        entry["joint"] = c.joint
        entry["type"] = c.type
        entry["constraint"] = c.constraint
        entry["equations"] = CONSTRAINT[c.constraint][1]
        entry["limb_frame"] = c.limb_frame
        entry["platform_frame"] = c.platform_frame
        if c.axis is not None:
            entry["axis"] = _flow(c.axis)
        if c.axis2 is not None:
            entry["axis2"] = _flow(c.axis2)
        entry["q"] = _flow(c.q)
        cuts.append(entry)
    doc["cuts"] = cuts
    doc.yaml_set_start_comment(
        "Loop closures of the spanning-tree URDF (pkm_ked export). Frames are URDF link names;\n"
        "closed_loop/type/name_mot/joint_name/joint_type are read by example-parallel-robots' loader\n"
        "(3D: point, 6D: frame coincidence).")
    return doc


def write_closures(path, tree: Tree, *, urdf_name: str = "") -> Path:
    """Write the closures file; returns its path."""
    return _dump(path, closures_document(tree, urdf_name))


def _dump(path, doc) -> Path:
    """Write the YAML document ``doc`` to ``path`` atomically."""
    import io

    from ..outputs import write_text

    buf = io.StringIO()
    _yaml().dump(doc, buf)
    return write_text(path, buf.getvalue())


def read_closures(path) -> dict:
    """The closures file as plain Python data."""
    with open(path, encoding="utf-8") as f:
        return YAML(typ="safe").load(f)


def write_joint_values(path, tree: Tree, pose: Pose) -> Path:
    """Write the movable tree joints' values at the pose (m, rad) and the pose coordinates."""
    doc = CommentedMap()
    doc["robot"] = tree.name
    doc["pose"] = CommentedMap((k, float(v)) for k, v in pose.coords.items())
    doc["joints"] = CommentedMap((k, float(v)) for k, v in tree.joint_values.items())
    doc.yaml_set_start_comment("Joint values (m, rad) of the exported pose; forward kinematics of the URDF\n"
                               "at these values reproduces the pose.")
    return _dump(path, doc)


def read_joint_values(path) -> dict[str, float]:
    """The ``joints`` mapping of a joint-values file."""
    with open(path, encoding="utf-8") as f:
        return {k: float(v) for k, v in YAML(typ="safe").load(f)["joints"].items()}


def cut_residual(cut: Cut | dict, T_limb: np.ndarray, T_platform: np.ndarray) -> tuple[float, float]:
    """(position residual m, orientation residual) of a cut's constraint, given the two frames
    (4, 4, same reference frame): 3D constrains the origins, 6D also the orientations
    (|R_limb^T R_platform - 1|, Frobenius; 0 for 3D)."""
    kind = cut["constraint"] if isinstance(cut, dict) else cut.constraint
    pos = float(np.linalg.norm(T_platform[:3, 3] - T_limb[:3, 3]))
    if kind == "3D":
        return pos, 0.0
    return pos, float(np.linalg.norm(T_limb[:3, :3].T @ T_platform[:3, :3] - np.eye(3)))
