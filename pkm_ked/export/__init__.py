"""Export of a posed robot: spanning-tree URDF with loop closures, meshes, 3D scenes.

* :func:`export_urdf` (:mod:`.urdf`): URDF + ``.closures.yaml`` + ``.joint_values.yaml`` +
  STL meshes, built with yourdfpy's data classes;
* :func:`build_tree` (:mod:`.tree`): the spanning tree itself (bodies, joints, cuts, frames);
* :func:`build_scene`, :func:`export_glb`, :func:`export_html` (:mod:`.scene`): trimesh scenes;
* :mod:`.meshes`: trimesh primitives for sections, joints, platform and payloads.
"""

from __future__ import annotations

from .tree import Body, Cut, Tree, TreeJoint, build_tree
from .urdf import UrdfExport, export_urdf

__all__ = ["Body", "Cut", "Tree", "TreeJoint", "build_tree", "UrdfExport", "export_urdf",
           "build_scene", "export_glb", "export_html"]


def __getattr__(name):  # the scene functions load lazily (they are not needed for URDF export)
    if name in ("build_scene", "export_glb", "export_html"):
        from . import scene

        return getattr(scene, name)
    raise AttributeError(name)
