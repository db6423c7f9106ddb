"""Commands ``export`` (URDF + closures, GLB, HTML, constrained matrices) and ``render`` (PNG
pictures)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from . import friendly, load as load_file, out_file, pose_coords
from ..kinematics import solve_pose

__all__ = ["register"]


def _size(text: str) -> tuple[int, int]:
    from ..errors import ModelError

    try:
        w, h = (int(v) for v in text.lower().split("x"))
        if w < 16 or h < 16:
            raise ValueError
    except ValueError:
        raise ModelError("cannot read the image size", path="--size", expected="WIDTHxHEIGHT in pixels, e.g. 1600x1200",
                         got=repr(text)) from None
    return w, h


def _file_damping(robot, file: Path):
    """``--damping file``: the robot file's Rayleigh pair, or a ModelError whose hint is a
    command line (the library's own error speaks of Python arguments)."""
    from ..errors import ModelError
    from ..solvers.matrices import damping_coefficients

    try:
        return damping_coefficients(robot, "file")
    except ModelError as exc:
        raise ModelError(exc.issues[0].message, file=str(file), path="--damping", expected=exc.expected,
                         got=exc.got, hint="give the coefficients on the command line, e.g. "
                         "--damping 1e-3,1e-5 (lambda1 in 1/s, lambda2 in s)") from None


def _damping(text: str):
    """``--damping``: '' -> None, 'file', or 'lambda1,lambda2' -> a pair of floats."""
    from ..errors import ModelError

    text = text.strip()
    if not text or text == "file":
        return text or None
    try:
        lam1, lam2 = (float(v) for v in text.split(","))
    except ValueError:
        raise ModelError("cannot read the damping", path="--damping",
                         expected="'file' or lambda1,lambda2 (1/s, s), e.g. 2,1e-5", got=repr(text)) from None
    return lam1, lam2


def register(app: typer.Typer) -> None:
    @app.command()
    @friendly
    def export(
        file: Path = typer.Argument(..., help="robot file (YAML)"),
        pose: str = typer.Option("", "--pose", help="independent pose coordinates, e.g. psi=0,theta=10deg,p_z=875mm"),
        check_range: bool = typer.Option(True, help="reject coordinates outside the file's ranges"),
        urdf: Optional[Path] = typer.Option(None, "--urdf", help="spanning-tree URDF; writes .closures.yaml, "
                                            ".joint_values.yaml and <stem>_meshes/ beside it"),
        glb: Optional[Path] = typer.Option(None, "--glb", help="3D scene as binary glTF"),
        html: Optional[Path] = typer.Option(None, "--html", help="self-contained HTML 3D viewer (no network)"),
        segments: int = typer.Option(128, "--segments", min=8, help="polygon sides per circle in the URDF meshes"),
        load: str = typer.Option("none", "--load", help="gravity: the --html page also shows the static "
                                 "deflection under gravity (magnified); none"),
        scale: Optional[float] = typer.Option(None, "--scale", min=0.0, help="magnification of the deflection "
                                              "in --html (default: the largest drawn at about 8 % of the machine)"),
        matrices: Optional[Path] = typer.Option(None, "--matrices", help="constrained M, K (C), dof labels, "
                                                "loads and Craig-Bampton data as .npz (layout: docs/matrices.md)"),
        damping: str = typer.Option("", "--damping", help="Rayleigh damping of --matrices: 'file' or "
                                    "lambda1,lambda2 (1/s, s); default none"),
        cb_modes: Optional[int] = typer.Option(None, "--cb-modes", min=0, help="fixed-interface modes of the "
                                               "Craig-Bampton data in --matrices (default: none)"),
    ):
        """Export the machine at a pose: URDF (+ loop closures), GLB scene, HTML viewer, matrices."""
        from ..errors import ModelError

        if urdf is None and glb is None and html is None and matrices is None:
            raise ModelError("nothing to export", path="export",
                             expected="at least one of --urdf, --glb, --html, --matrices")
        out_file(urdf, "--urdf", (".urdf",))
        out_file(glb, "--glb", (".glb",))
        out_file(html, "--html", (".html", ".htm"))
        out_file(matrices, "--matrices", (".npz",))
        lam = _damping(damping)
        if load not in ("none", "gravity"):
            raise ModelError("unknown load", path="--load", expected="gravity or none", got=repr(load))
        robot = load_file(file)
        if lam == "file":
            lam = _file_damping(robot, file)
        p = solve_pose(robot, pose_coords(robot, pose), check_range=check_range)
        typer.echo(f"{robot.name}: " + ", ".join(f"{k}={v:.6g}" for k, v in p.coords.items()) + " (m, rad)")
        if urdf is not None:
            from ..export import export_urdf

            ex = export_urdf(robot, p, urdf, segments=segments)
            typer.echo(f"wrote {ex.urdf} ({len(ex.tree.bodies)} links, {len(ex.tree.joints)} joints; platform on "
                       f"{ex.tree.tree_limb}), {len(ex.meshes)} meshes in {ex.meshes[0].parent if ex.meshes else '-'}")
            cuts = ", ".join(f"{c.joint} ({c.type})" for c in ex.tree.cuts) or "none"
            typer.echo(f"wrote {ex.closures}: cuts {cuts}")
            typer.echo(f"wrote {ex.joint_values}")
        if glb is not None:
            from ..export.scene import export_glb

            typer.echo(f"wrote {export_glb(robot, p, glb)}")
        if html is not None:
            from ..export.scene import export_html

            field = None
            if load == "gravity":
                from ..solvers.static import solve_static

                field = solve_static(robot, p, gravity=True)
            typer.echo(f"wrote {export_html(robot, p, html, field=field, scale=scale, label='deflection under gravity')}")
        if matrices is not None:
            from ..export.matrices_file import write_matrices
            from ..solvers.matrices import matrices as constrained

            mats = constrained(robot, p, damping=lam, cb_modes=cb_modes)
            typer.echo(f"wrote {write_matrices(matrices, mats)}: {mats.n} constrained dof of {len(mats.dof_labels)}"
                       + ("" if lam is None else f", Rayleigh damping {lam[0]:g} 1/s, {lam[1]:g} s")
                       + ("" if cb_modes is None else f", Craig-Bampton with {cb_modes} modes"))

    @app.command()
    @friendly
    def render(
        file: Path = typer.Argument(..., help="robot file (YAML)"),
        pose: str = typer.Option("", "--pose", help="independent pose coordinates, e.g. psi=0,theta=10deg,p_z=875mm"),
        check_range: bool = typer.Option(True, help="reject coordinates outside the file's ranges"),
        output: Path = typer.Option(..., "-o", "--output", help="PNG file to write"),
        load: str = typer.Option("none", "--load", help="gravity: draw the static deflection under gravity; none"),
        mode: Optional[int] = typer.Option(None, "--mode", min=1, help="draw mode shape N (1 = lowest)"),
        scale: Optional[float] = typer.Option(None, "--scale", min=0.0, help="displacement magnification "
                                              "(default: the largest drawn at about 8 % of the machine)"),
        size: str = typer.Option("1600x1200", "--size", help="image size WIDTHxHEIGHT, pixels"),
        elev: float = typer.Option(22.0, "--elev", help="view elevation, degrees"),
        azim: float = typer.Option(-55.0, "--azim", help="view azimuth, degrees"),
        up: str = typer.Option("gravity", "--up", help="axis drawn upwards: x, y, z, -x, -y, -z or gravity"),
    ):
        """Draw the machine at a pose (PNG): undeformed, deflected under gravity, or a mode shape."""
        from ..errors import ModelError
        from ..export.render import mode_field, render as draw

        if load not in ("none", "gravity"):
            raise ModelError("unknown load", path="--load", expected="gravity or none", got=repr(load))
        if mode is not None and load != "none":
            raise ModelError("--mode and --load exclude each other", path="--mode",
                             hint="a mode shape is drawn without a load")
        w_h = _size(size)
        out_file(output, "--output", (".png",))
        robot = load_file(file)
        p = solve_pose(robot, pose_coords(robot, pose), check_range=check_range)
        field, label = None, ""
        if load == "gravity":
            from ..solvers.static import solve_static

            field, label = solve_static(robot, p, gravity=True), "static deflection under gravity"
        elif mode is not None:
            try:
                from .. import modes as modal  # the modal-analysis entry point, when present
            except ImportError:
                modal = None
            compute = getattr(modal, "modes", modal) if modal is not None else None
            if not callable(compute):
                raise ModelError("modal analysis is not available in this version", path="--mode",
                                 hint="draw the static deflection with --load gravity")
            field = mode_field(compute(robot, p, mode), mode - 1)
        info = draw(robot, p, output, field=field, scale=scale, size_px=w_h, elev=elev, azim=azim, up=up, label=label)
        typer.echo(f"wrote {info.path} ({info.size_px[0]}x{info.size_px[1]} px, {info.n_faces} triangles)")
        typer.echo(info.caption)
