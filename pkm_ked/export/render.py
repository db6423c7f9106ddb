"""Pictures of a posed machine, its deflection or a mode shape, drawn headless with matplotlib.

The machine is drawn from trimesh meshes of its bodies (:mod:`pkm_ked.export.meshes`) as one
shaded :class:`~mpl_toolkits.mplot3d.art3d.Poly3DCollection` (Agg backend, no display). With a
displacement field (a static result, a mode shape) the undeformed machine is drawn faint and
the deformed one solid, displacements multiplied by ``scale``: beam element ends move with
their nodes (translation + small rotation about the node), rigid links and joint markers with
the nearest node, the platform and payloads with the platform's rigid motion about its
reference point. Axes in mm, equal aspect; a caption gives the robot, the pose, the load or
mode and the scale.

A displacement field is anything with ``nodes`` (limb name -> an object with ``positions``
(n, 3) m and ``displacements`` (n, 6): u v w m, rx ry rz rad, base frame; or a pair of such
arrays) and ``platform_displacement`` (6,) (at the reference point, base frame): a
:class:`pkm_ked.results.static.StaticResult` is one, and so is a mode shape giving the same fields.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import meshes as M
from .tree import COLORS
from ..model.robot import ElasticLink, Robot
from ..model.pose import Pose

__all__ = ["NodalField", "as_field", "mode_field", "RenderInfo", "render", "auto_scale", "caption",
           "render_readme_images", "README_POSES", "deformed_meshes"]

#: (robot file, pose coordinates SI) of the README pictures
README_POSES = {
    "sprint_z3": ("robots/sprint_z3.yaml", {"psi": 0.0, "theta": math.radians(15.0), "p_z": 0.875}),
    "polishing_5dof": ("robots/polishing_5dof.yaml", {"x": 0.1, "y": 0.0, "z": 1.1}),
}


@dataclass(frozen=True)
class NodalField:
    """Displacements to draw: ``nodes`` limb -> (positions (n, 3) m, displacements (n, 6)),
    ``platform`` (6,) at the reference point; base frame. ``label`` names it in the caption."""

    nodes: dict
    platform: np.ndarray
    label: str = ""

    @property
    def max_translation(self) -> float:
        """The largest nodal or platform translation, m."""
        vals = [float(np.max(np.linalg.norm(d[:, :3], axis=1), initial=0.0)) for _, d in self.nodes.values()]
        return max(vals + [float(np.linalg.norm(self.platform[:3]))])


def _pair(n):
    if isinstance(n, (tuple, list)):
        return np.asarray(n[0], float), np.asarray(n[1], float)
    return np.asarray(n.positions, float), np.asarray(n.displacements, float)


def as_field(obj, label: str = "") -> NodalField:
    """A :class:`NodalField` from a static result or any object with ``nodes`` and
    ``platform_displacement`` (see the module docstring)."""
    if isinstance(obj, NodalField):
        return obj
    nodes = {name: _pair(n) for name, n in dict(obj.nodes).items()}
    return NodalField(nodes=nodes, platform=np.asarray(obj.platform_displacement, float), label=label)


#: largest translation of a drawn mode shape (before the drawing scale), m
MODE_AMPLITUDE_M = 1e-3


def mode_field(modes, index: int) -> NodalField:
    """Mode ``index`` (0-based) of a modal result as a field labelled with its frequency.

    Accepted: ``modes.shapes[index]`` with ``nodes`` and ``platform_displacement``, or
    ``modes.shape(index)`` / ``modes.field(index)`` returning one; ``modes.frequencies_hz``."""
    shape = None
    for attr in ("shape", "field"):
        if callable(getattr(modes, attr, None)):
            shape = getattr(modes, attr)(index)
            break
    if shape is None:
        shape = modes.shapes[index]
    f = float(np.asarray(modes.frequencies_hz)[index])
    field = as_field(shape)
    # a mode shape has no physical amplitude: draw it normalized to 1 mm largest translation
    s = MODE_AMPLITUDE_M / (field.max_translation or 1.0)
    return NodalField(nodes={k: (p, d * s) for k, (p, d) in field.nodes.items()},
                      platform=field.platform * s,
                      label=f"mode {index + 1}: {f:.4g} Hz, shape normalized to 1 mm largest translation")


@dataclass(frozen=True)
class RenderInfo:
    """What :func:`render` drew: ``path``; ``size_px`` (width, height); ``limits_mm`` (3, 2)
    axis limits; ``scale``; ``max_displacement_m`` (unscaled); ``node_gap_m`` the largest
    distance between a drawn element end and the field node it took its motion from;
    ``caption``; ``n_faces`` triangles drawn."""

    path: Path
    size_px: tuple[int, int]
    limits_mm: np.ndarray
    scale: float
    max_displacement_m: float
    node_gap_m: float
    caption: str
    n_faces: int


# --- geometry ------------------------------------------------------------------------------

@dataclass
class _Part:
    vertices: np.ndarray  # (k, 3) base frame, m
    faces: np.ndarray  # (f, 3)
    kind: str
    u: np.ndarray | None = None  # (k, 3) displacement at scale 1


def _rigid(d6: np.ndarray, about: np.ndarray, V: np.ndarray) -> np.ndarray:
    return d6[:3] + np.cross(d6[3:], V - about)


class _Lookup:
    """Nearest field node of a limb to a point."""

    def __init__(self, field: NodalField | None):
        self.field = field
        self.gap = 0.0

    def node(self, limb: str, p: np.ndarray):
        if self.field is None or limb not in self.field.nodes:
            return p, np.zeros(6)
        P, D = self.field.nodes[limb]
        if len(P) == 0:
            return p, np.zeros(6)
        i = int(np.argmin(np.linalg.norm(P - p, axis=1)))
        self.gap = max(self.gap, float(np.linalg.norm(P[i] - p)))
        return P[i], D[i]


def _parts(robot: Robot, pose: Pose, field: NodalField | None, segments: int) -> tuple[list[_Part], float]:
    """The drawn pieces (base frame) with their displacements, and the largest node gap (m)."""
    size = M.typical_size(robot)
    look = _Lookup(field)
    parts: list[_Part] = []

    def add(mesh, kind, u=None):
        parts.append(_Part(np.asarray(mesh.vertices, float), np.asarray(mesh.faces), kind, u))

    for limb, ls in zip(robot.limbs, pose.limbs):
        for link, st in zip(limb.links, ls.links):
            p0, p1 = np.asarray(st.p_base_start), np.asarray(st.p_base_end)
            if isinstance(link, ElasticLink):
                n = link.n_elements
                L_e = float(np.linalg.norm(p1 - p0)) / n
                R = np.asarray(st.R_base_link)
                for e, s in enumerate(link.sections):
                    m = M.section_mesh(s, L_e, segments=segments)
                    xi = np.clip(m.vertices[:, 0] / L_e, 0.0, 1.0)
                    a = p0 + (p1 - p0) * (e / n)
                    b = p0 + (p1 - p0) * ((e + 1) / n)
                    V = a + m.vertices @ R.T
                    pa, da = look.node(limb.name, a)
                    pb, db = look.node(limb.name, b)
                    u = (1 - xi)[:, None] * _rigid(da, pa, V) + xi[:, None] * _rigid(db, pb, V)
                    parts.append(_Part(V, np.asarray(m.faces), "elastic", u))
            else:
                m = M.rigid_link_mesh(np.asarray(st.R_base_link).T @ (p1 - p0), size)
                V = p0 + m.vertices @ np.asarray(st.R_base_link).T
                pn, dn = look.node(limb.name, p0)
                parts.append(_Part(V, np.asarray(m.faces), "rigid", _rigid(dn, pn, V)))
        for joint, js in zip(limb.joints, ls.joints):
            R = np.asarray(js.R_base_parent if joint.type in ("P", "U") else js.R_base_child)
            m = M.joint_mesh(joint.type, joint.axis, joint.axis2, size, segments=16)
            c = np.asarray(js.p_base)
            V = c + m.vertices @ R.T
            u = None
            if joint.type != "P" or joint is not limb.joints[0]:
                pn, dn = look.node(limb.name, c)
                u = _rigid(dn, pn, V)
            parts.append(_Part(V, np.asarray(m.faces), "joint", u))
    Rp, pp = np.asarray(pose.R_base_platform), np.asarray(pose.p_base_platform)
    ref = np.asarray(pose.p_base_reference)
    up = np.zeros(6) if field is None else np.asarray(field.platform, float)
    bodies = [(M.platform_mesh(robot, 0.6 * size), "platform")] + [(M.payload_mesh(p, max_diameter=1.5 * size), "payload") for p in robot.payloads]
    for mesh, kind in bodies:
        V = pp + mesh.vertices @ Rp.T
        parts.append(_Part(V, np.asarray(mesh.faces), kind, _rigid(up, ref, V)))
    return parts, look.gap


def deformed_meshes(robot: Robot, pose: Pose, field, scale: float | None = None, *,
                    segments: int = 20) -> tuple[list, float]:
    """([(trimesh.Trimesh, kind)], scale): the machine's drawn pieces (base frame, m) moved by
    ``scale`` times the displacement ``field`` (None: :func:`auto_scale`), as :func:`render`
    draws them; ``kind`` a key of the colour table."""
    import trimesh

    fld = as_field(field)
    scale = auto_scale(fld, pose) if scale is None else float(scale)
    parts, _ = _parts(robot, pose, fld, segments)
    out = [(trimesh.Trimesh(p.vertices + (0.0 if p.u is None else scale * p.u), p.faces, process=False), p.kind)
           for p in parts]
    return out, scale


# --- drawing -------------------------------------------------------------------------------

def auto_scale(field: NodalField, pose: Pose, fraction: float = 0.08) -> float:
    """A round magnification (1, 2 or 5 times a power of ten) that draws the largest
    displacement at about ``fraction`` of the machine's size (the joint centres' extent)."""
    d = field.max_translation
    if d <= 0:
        return 1.0
    pts = np.array([j.p_base for l in pose.limbs for j in l.joints])
    size = float(np.max(np.ptp(pts, axis=0)))
    raw = fraction * size / d
    e = math.floor(math.log10(raw))
    for k in (5, 2, 1):
        if k * 10**e <= raw:
            return float(k * 10**e)
    return float(10**e)


def _fmt_coord(robot: Robot, name: str, value: float) -> str:
    kinds = {c.name: c.kind for c in robot.pose_spec.independent}
    angle = kinds.get(name) == "angle" or name in robot.pose_spec.angle_names
    return f"{name}={math.degrees(value):.4g}°" if angle else f"{name}={value * 1e3:.5g} mm"


def caption(robot: Robot, pose: Pose, field: NodalField | None, scale: float) -> str:
    """The picture's caption: robot, pose (independent coordinates), load or mode, scale."""
    names = [c.name for c in robot.pose_spec.independent] or list(pose.coords)
    coords = ", ".join(_fmt_coord(robot, n, pose.coords[n]) for n in names if n in pose.coords)
    lines = [robot.name, f"pose: {coords}"]
    if field is not None:
        what = field.label or "displacements"
        lines.append(f"{what}; max {field.max_translation * 1e6:.4g} µm, drawn ×{scale:g} "
                     "(undeformed faint)")
    return "\n".join(lines)


def _up_axis(robot: Robot, up: str) -> tuple[str, bool]:
    """(matplotlib vertical axis name, whether it is drawn reversed) for ``up``."""
    if up == "gravity":
        g = np.asarray(robot.gravity, float)
        if not np.any(g):
            return "z", False
        k = int(np.argmax(np.abs(g)))
        return "xyz"[k], bool(g[k] > 0)
    name = up.lstrip("+-")
    if name not in ("x", "y", "z"):
        from ..errors import ModelError

        raise ModelError("unknown up direction", path="up", expected="x, y, z, -x, -y, -z or gravity", got=repr(up))
    return name, up.startswith("-")


def _shade(tri: np.ndarray, rgba, light: np.ndarray) -> np.ndarray:
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(n, axis=1)
    n = n / np.where(norm > 0, norm, 1.0)[:, None]
    k = 0.45 + 0.55 * np.abs(n @ light)
    c = np.tile(np.asarray(rgba, float), (len(tri), 1))
    c[:, :3] *= k[:, None]
    return c


def render(robot: Robot, pose: Pose, path, *, field=None, scale: float | None = None,
           size_px: tuple[int, int] = (1600, 1200), dpi: int = 200, segments: int = 20,
           elev: float = 22.0, azim: float = -55.0, up: str = "gravity", label: str = "") -> RenderInfo:
    """Draw the machine at ``pose`` into the PNG ``path`` (see the module docstring).

    ``field``: a displacement field or None (the pose alone); ``scale``: magnification of the
    displacements (None: :func:`auto_scale`; 0 draws the undeformed shape solid);
    ``size_px``: image size (width, height) in pixels; ``elev``/``azim``: the view (degrees, as
    matplotlib's ``view_init``); ``up``: the axis drawn upwards, ``"x"``, ``"y"``, ``"z"``, ``"-x"``,
    ... or ``"gravity"`` (the base axis closest to minus gravity); ``label``: the field's caption
    text if it has none.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fld = None if field is None else as_field(field, label)
    if fld is not None and label and not fld.label:
        fld = NodalField(fld.nodes, fld.platform, label)
    if fld is not None and scale is None:
        scale = auto_scale(fld, pose)
    scale = 0.0 if scale is None else float(scale)
    parts, gap = _parts(robot, pose, fld, segments)

    el, az = math.radians(elev), math.radians(azim)
    view = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    light = view + np.array([0.3, -0.2, 0.4])
    light /= np.linalg.norm(light)
    tris, colors = [], []
    deformed = fld is not None and scale != 0.0
    for p in parts:
        base_rgba = COLORS.get(p.kind, COLORS["rigid"])
        if deformed:
            tri0 = p.vertices[p.faces]
            faint = np.array([0.45, 0.45, 0.5, 0.16])
            tris.append(tri0)
            colors.append(np.tile(faint, (len(tri0), 1)))
        V = p.vertices + (scale * p.u if (deformed and p.u is not None) else 0.0)
        tri = V[p.faces]
        tris.append(tri)
        colors.append(_shade(tri, base_rgba, light))
    tri_all = np.concatenate(tris) * 1e3
    col_all = np.concatenate(colors)

    w, h = size_px
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes([0.0, 0.13, 1.0, 0.85], projection="3d")
    ax.add_collection3d(Poly3DCollection(tri_all, facecolors=col_all, edgecolors="none", linewidths=0.0))
    pts = tri_all.reshape(-1, 3)
    centres = np.array([j.p_base for l in pose.limbs for j in l.joints]) * 1e3
    lo = np.minimum(pts.min(axis=0), centres.min(axis=0))
    hi = np.maximum(pts.max(axis=0), centres.max(axis=0))
    mid, half = (lo + hi) / 2.0, float(np.max(hi - lo)) / 2.0 * 1.05
    limits = np.column_stack([mid - half, mid + half])
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_zlim(*limits[2])
    ax.set_box_aspect((1, 1, 1))
    axis, flip = _up_axis(robot, up)
    ax.view_init(elev=elev, azim=azim, vertical_axis=axis)
    if flip:
        getattr(ax, f"invert_{axis}axis")()
    for setter, name in ((ax.set_xlabel, "x"), (ax.set_ylabel, "y"), (ax.set_zlabel, "z")):
        setter(f"{name} (mm)", fontsize=7)
    ax.tick_params(labelsize=6)
    g = np.asarray(robot.gravity, float)
    if np.linalg.norm(g) > 0:
        start = limits[:, 0] + 0.1 * (limits[:, 1] - limits[:, 0])
        vec = g / np.linalg.norm(g) * half * 0.25
        start = start - np.minimum(vec, 0.0)
        ax.quiver(*start, *vec, color="k", linewidth=1.2, arrow_length_ratio=0.3)
        ax.text(*(start + vec * 1.15), "g", fontsize=8)
    text = caption(robot, pose, fld, scale)
    fig.text(0.02, 0.02, text, fontsize=7, va="bottom", ha="left", family="DejaVu Sans")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    from ..outputs import save_figure

    save_figure(fig, path, dpi=dpi, format="png")
    return RenderInfo(path=path, size_px=(w, h), limits_mm=limits, scale=scale,
                      max_displacement_m=0.0 if fld is None else fld.max_translation, node_gap_m=gap,
                      caption=text, n_faces=len(tri_all))


def render_readme_images(out_dir="docs/images", *, root=None) -> list[RenderInfo]:
    """Render the README pictures: each bundled robot (:data:`README_POSES`) deflected under
    gravity (static solution), auto-magnified, into ``out_dir/<name>.png``. ``root``: the
    repository root holding ``robots/`` (default: this package's parent directory)."""
    from ..solvers.static import solve_static
    from ..topology import load_robot

    root = Path(root) if root is not None else Path(__file__).resolve().parents[2]
    out = Path(out_dir)
    if not out.is_absolute():
        out = root / out
    out.mkdir(parents=True, exist_ok=True)
    infos = []
    for name, (file, coords) in README_POSES.items():
        robot = load_robot(str(root / file))
        pose = robot.pose(**coords)
        res = solve_static(robot, pose)
        infos.append(render(robot, pose, out / f"{name}.png", field=res, label="static deflection under gravity"))
    return infos
