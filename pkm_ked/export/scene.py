"""3D scenes of a posed robot with trimesh: GLB files and self-contained HTML viewers.

The scene holds every body of the spanning tree (:mod:`pkm_ked.export.tree`) at its pose
frame, in the base frame, metres. The HTML page is trimesh's three.js viewer with the scene
embedded as base64 GLB and three.js inlined from the installed trimesh package: it loads
nothing from the network (the only ``http`` strings left are the XHTML namespace identifier
three.js passes to ``document.createElementNS``, which is a name, not a request).

The page shows the machine as it stands: the scene is turned so that minus gravity (the base
z axis without gravity) is the viewer's up (+Y, three.js' and glTF's up; the viewer's
trackball keeps that up), and it opens with an oblique camera (:data:`ELEVATION` above the
horizontal, :data:`AZIMUTH` about the up axis) at the distance where the scene's bounding
sphere fills the vertical field of view (:func:`oblique_camera`).
"""

from __future__ import annotations

import html as _html
import re
from pathlib import Path

import numpy as np
import trimesh

from ..model.robot import Robot
from ..outputs import write_bytes, write_text
from ..model.pose import Pose
from .tree import COLORS, Tree, build_tree

__all__ = ["build_scene", "export_glb", "export_html", "scene_html", "external_urls", "view_transform", "viewer_scene",
           "oblique_camera", "ELEVATION", "AZIMUTH", "FOV_Y"]

#: the opening camera: degrees above the horizontal, about the up axis, vertical field of view
ELEVATION, AZIMUTH, FOV_Y = 25.0, 35.0, 40.0

#: strings with "http" that are identifiers, not resources
_NAMESPACES = ("http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg")


def _colored(mesh: trimesh.Trimesh, kind: str) -> trimesh.Trimesh:
    m = mesh.copy()
    m.visual.face_colors = (np.array(COLORS.get(kind, COLORS["rigid"])) * 255).astype(np.uint8)
    return m


def build_scene(robot: Robot, pose: Pose, *, segments: int = 48, tree: Tree | None = None) -> trimesh.Scene:
    """A trimesh scene of the robot at the pose (base frame, m); nodes named by link."""
    tree = tree or build_tree(robot, pose, segments=segments)
    scene = trimesh.Scene()
    for body in tree.bodies.values():
        T = tree.T_base[body.name]
        if body.structure is not None:
            scene.add_geometry(_colored(body.structure, body.kind), node_name=body.name,
                               geom_name=f"{body.name}.body", transform=T)
        if body.markers:
            scene.add_geometry(_colored(trimesh.util.concatenate(body.markers), "joint"),
                               node_name=f"{body.name}.joints", geom_name=f"{body.name}.joints", transform=T)
    scene.metadata["robot"] = robot.name
    scene.metadata["pose"] = {k: float(v) for k, v in pose.coords.items()}
    return scene


def export_glb(robot: Robot, pose: Pose, path, *, segments: int = 48) -> Path:
    """Write the posed robot as a binary glTF (GLB) file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_bytes(path, build_scene(robot, pose, segments=segments).export(file_type="glb"))
    return path


def external_urls(text: str) -> list[str]:
    """URLs in ``text`` other than the known namespace identifiers (should be empty)."""
    found = re.findall(r"https?://[^\s\"'<>)]+", text)
    return [u for u in found if u not in _NAMESPACES]


def scene_html(scene: trimesh.Scene, title: str = "pkm_ked scene") -> str:
    """A self-contained HTML page showing ``scene`` (three.js inlined, GLB as base64)."""
    from trimesh.viewer.notebook import scene_to_html

    page = scene_to_html(scene)
    # a warning text in three.js quotes a GitHub address: keep the page free of URLs
    page = re.sub(r"https?://github\.com/[^\s\"'<>)]+", "(three.js pull request 23228)", page)
    page = re.sub(r"<title>.*?</title>", f"<title>{_html.escape(title)}</title>", page, count=1, flags=re.S)
    return page


def view_transform(robot: Robot) -> np.ndarray:
    """(4, 4) base frame -> viewer frame, a rotation taking minus gravity (the base z axis when
    there is no gravity) to +Y and the base x axis (y when x is vertical) towards +X."""
    g = np.asarray(robot.gravity, float)
    up = -g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0.0, 0.0, 1.0])
    x = np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = x - np.dot(x, up) * up
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.vstack([x, up, np.cross(x, up)])  # rows: the viewer's X, Y, Z in base coordinates
    return T


def oblique_camera(bounds: np.ndarray, *, elevation: float = ELEVATION, azimuth: float = AZIMUTH,
                   fov_y: float = FOV_Y) -> np.ndarray:
    """Camera-to-viewer transform (4, 4; OpenGL convention: the camera looks along its -Z, +Y
    up) looking at the centre of ``bounds`` (2, 3; viewer frame, m) from ``elevation`` degrees
    above the horizontal and ``azimuth`` degrees about +Y, at the distance where the bounding
    sphere of ``bounds`` spans the vertical field of view ``fov_y`` (degrees)."""
    lo, hi = np.asarray(bounds, float)
    centre, radius = (lo + hi) / 2.0, float(np.linalg.norm(hi - lo)) / 2.0
    el, az = np.radians(elevation), np.radians(azimuth)
    back = np.array([np.cos(el) * np.sin(az), np.sin(el), np.cos(el) * np.cos(az)])  # centre -> camera
    right = np.cross([0.0, 1.0, 0.0], back)
    right /= np.linalg.norm(right)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = right, np.cross(back, right), back
    T[:3, 3] = centre + back * max(radius, 1e-3) / np.sin(np.radians(fov_y) / 2.0)
    return T


#: the undeformed machine behind a deflected shape: grey, mostly transparent
FAINT = (0.45, 0.45, 0.5, 0.25)


def _faint(scene: trimesh.Scene) -> None:
    material = trimesh.visual.material.PBRMaterial(baseColorFactor=[int(255 * c) for c in FAINT], alphaMode="BLEND",
                                                   doubleSided=True)
    for geom in scene.geometry.values():
        geom.visual = trimesh.visual.TextureVisuals(material=material)


def viewer_scene(robot: Robot, pose: Pose, *, segments: int = 48, aspect: float = 4.0 / 3.0, field=None,
                 scale: float | None = None) -> trimesh.Scene:
    """The scene of :func:`build_scene` turned into the viewer frame (:func:`view_transform`),
    with the opening camera (:func:`oblique_camera`) for a window of width/height ``aspect``.
    With a displacement ``field`` (a static result, a mode shape; see :mod:`pkm_ked.export.render`)
    the machine is drawn faint (:data:`FAINT`) and its deflected shape, magnified ``scale``
    times (None: :func:`pkm_ked.export.render.auto_scale`), in the bodies' colours; the scale is in
    ``scene.metadata["deflection_scale"]``."""
    scene = build_scene(robot, pose, segments=segments)
    if field is not None:
        from .render import deformed_meshes

        _faint(scene)
        meshes, scale = deformed_meshes(robot, pose, field, scale, segments=min(segments, 20))
        for i, (mesh, kind) in enumerate(meshes):
            scene.add_geometry(_colored(mesh, kind), node_name=f"deflected.{i}", geom_name=f"deflected.{i}.{kind}")
        scene.metadata["deflection_scale"] = float(scale)
    scene.apply_transform(view_transform(robot))
    scene.camera.fov = (2.0 * np.degrees(np.arctan(aspect * np.tan(np.radians(FOV_Y) / 2.0))), FOV_Y)
    scene.camera_transform = oblique_camera(scene.bounds)
    return scene


def export_html(robot: Robot, pose: Pose, path, *, segments: int = 48, field=None,
                scale: float | None = None, label: str = "") -> Path:
    """Write a self-contained HTML viewer of the posed robot (upright, oblique opening view,
    see the module docstring), optionally with the deflected shape of ``field`` magnified
    ``scale`` times (``label`` names it in the page title; see :func:`viewer_scene`); no
    network access needed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    coords = ", ".join(f"{k}={v:.6g}" for k, v in pose.coords.items())
    scene = viewer_scene(robot, pose, segments=segments, field=field, scale=scale)
    title = f"{robot.name} at {coords}"
    if field is not None:
        title += f"; {label or 'deflected shape'} x{scene.metadata['deflection_scale']:g}"
    write_text(path, scene_html(scene, title))
    return path
