"""Core commands: version, verify-elements, demo."""

from __future__ import annotations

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
        from ..verification import element_verification, format_verification_table

        typer.echo(format_verification_table(element_verification()))

    @app.command()
    @friendly
    def demo():
        """The main job on the bundled robots (what `make demo` runs)."""
        from ..verification import element_verification, format_verification_table

        typer.echo("Beam-element verification (cantilever, closed forms)")
        typer.echo(format_verification_table(element_verification()))
