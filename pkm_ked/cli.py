"""The ``pkm-ked`` command line. It prints; the library does not.

Every command turns a :class:`pkm_ked.errors.PkmKedError` into a message on stderr and
exit code 2: no traceback reaches the user for an error the user caused.
"""

from __future__ import annotations

import sys
from functools import wraps

import typer

from .errors import PkmKedError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Kineto-elastodynamics of parallel kinematic machines.")


def _friendly(func):
    """Map the library's typed errors to exit code 2 with the message, no traceback."""

    @wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except PkmKedError as err:
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(code=2)

    return wrapper


@app.command()
@_friendly
def version():
    """Print the package version."""
    from . import __version__

    typer.echo(__version__)


def main() -> None:  # pragma: no cover - console entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
