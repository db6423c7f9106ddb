"""Core commands: version, verify-elements, demo."""

from __future__ import annotations

from pathlib import Path

import typer

from . import friendly


def register(app: typer.Typer) -> None:
    @app.command()
    @friendly
    def version():
        """Print the package version."""
        from .. import __version__

        typer.echo(__version__)

    @app.command("verify-elements")
    @friendly
    def verify_elements():
        """Print the beam-element verification table (cantilever closed forms)."""
        from ..validation.elements_table import element_verification, format_verification_table

        typer.echo(format_verification_table(element_verification()))

    @app.command()
    @friendly
    def demo(
        root: Path = typer.Option(Path("."), help="repository root (reports go to validation/, pictures to docs/images/)"),
    ):
        """The main job on the bundled robots (what `make demo` runs): element verification,
        the validation reports against both papers, and the README pictures."""
        from ..export.render import render_readme_images
        from ..validation.report import run_cases
        from ..validation.elements_table import element_verification, format_verification_table

        typer.echo("== Beam-element verification (cantilever, closed forms)")
        typer.echo(format_verification_table(element_verification()))
        typer.echo("\n== Validation against the papers (validation/*/REPORT.md)")
        for line in run_cases(("sprint-z3", "polishing-5dof"), json_path=root / "validation" / "summary.json",
                              out_dir=None, root=root, figures=True, progress=lambda msg: typer.echo(msg, err=True)):
            typer.echo(line)
        typer.echo("\n== Pictures of the bundled robots (docs/images/)")
        for info in render_readme_images(root / "docs" / "images", root=root.resolve()):
            typer.echo(f"wrote {info.path}: {info.caption}")
        typer.echo("\n== Elastic motion along the polishing trajectory (Eq. (38), first 4 s)")
        from ..dynamics.simulate import simulate
        from ..topology import load_robot
        from ..trajectory import builtin
        from .simulate import plot_run

        robot = load_robot(str(root / "robots" / "polishing_5dof.yaml"))
        ds = simulate(robot, builtin("polishing-eq38"), 4.0, 1e-3, save_every=1e-3)
        png = root / "docs" / "images" / "polishing_simulate.png"
        plot_run(ds, png)
        tr = ds.platform_translation.values * 1e3
        typer.echo(f"{ds.time.size} instants, {ds.attrs['n_knots']} knots; platform translation "
                   f"error x {tr[:, 0].min():.4f}..{tr[:, 0].max():.4f} mm, z "
                   f"{tr[:, 2].min():.4f}..{tr[:, 2].max():.4f} mm; wrote {png}")
