"""CLI command modules; each exposes ``register(app: typer.Typer)``.

Use :func:`friendly` on every command so that the library's typed errors reach the user as
a message and exit code 2, never as a traceback.
"""

from __future__ import annotations

from functools import wraps

import typer

from ..errors import PkmKedError

__all__ = ["friendly", "parse_assignments"]


def friendly(func):
    """Map the library's typed errors to exit code 2 with the message, no traceback."""

    @wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except PkmKedError as err:
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(code=2)
        except FileNotFoundError as err:
            typer.echo(f"error: file not found: {err.filename}", err=True)
            raise typer.Exit(code=2)

    return wrapper


def parse_assignments(text: str, *, what: str = "pose") -> dict[str, float]:
    """Parse ``"psi=0,theta=10deg,p_z=875mm"`` into SI floats (units via pkm_ked.units)."""
    from ..errors import ModelError

    out: dict[str, float] = {}
    if not text.strip():
        return out
    for item in text.split(","):
        if "=" not in item:
            raise ModelError(f"cannot read the {what} assignment {item!r}", path=f"--{what}",
                             expected="name=value[unit], comma separated (psi=0,theta=10deg,p_z=875mm)",
                             got=repr(item))
        name, value = (s.strip() for s in item.split("=", 1))
        out[name] = _quantity(value, what=f"--{what} {name}")
    return out


def _quantity(value: str, *, what: str) -> float:
    from ..errors import ModelError

    try:
        from ..units import parse_quantity
    except ImportError:  # units module not there yet: plain numbers only
        parse_quantity = None
    if parse_quantity is not None:
        return float(parse_quantity(value, context=what))
    try:
        return float(value)
    except ValueError:
        raise ModelError(f"not a number: {value!r}", path=what, expected="a number (SI)", got=repr(value))
