"""CLI command modules; each exposes ``register(app: typer.Typer)``.

Use :func:`friendly` on every command so that the library's typed errors reach the user as
a message and exit code 2, never as a traceback.
"""

from __future__ import annotations

import os
import sys
from functools import wraps

import typer

from ..errors import PkmKedError

__all__ = ["friendly", "parse_assignments", "pose_coords"]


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
        except (typer.Exit, typer.Abort, KeyboardInterrupt):
            raise
        except BrokenPipeError:  # the reader (| head) went away: not an error of ours
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            raise typer.Exit(code=0)
        except Exception as err:  # a bug, not the user's error: say so, without a traceback
            if os.environ.get("PKM_KED_DEBUG"):
                raise
            typer.echo(f"internal error: {type(err).__name__}: {err}\n"
                       "    this is a bug in pkm_ked, not in your input; rerun with PKM_KED_DEBUG=1 "
                       "for the traceback and report it", err=True)
            raise typer.Exit(code=3)

    return wrapper


def parse_assignments(text: str, *, what: str = "pose") -> dict[str, float]:
    """Parse ``"psi=0,theta=10deg,p_z=875mm"`` into SI floats (bare numbers are SI).

    Units are converted but not checked against a dimension; use :func:`pose_coords` where
    the robot is known, which checks each coordinate's kind (length or angle)."""
    return {name: _to_si(value, None, what=f"--{what} {name}") for name, value in _items(text, what)}


def pose_coords(robot, text: str) -> dict[str, float]:
    """``"psi=0,theta=10deg,p_z=875mm"`` -> SI floats, each checked against its coordinate's
    kind (length or angle) in the robot's pose specification; bare numbers are SI."""
    from ..errors import ModelError
    from ..units import ANGLE, LENGTH

    spec = robot.pose_spec
    kinds = {c.name: c.kind for c in spec.independent}
    for n in spec.position_names:
        kinds.setdefault(n, "length")
    for n in spec.angle_names:
        kinds.setdefault(n, "angle")
    out: dict[str, float] = {}
    for name, value in _items(text, "pose"):
        if name not in kinds:
            raise ModelError(f"unknown pose coordinate {name!r}", path="--pose",
                             expected="one of " + ", ".join(c.name for c in spec.independent),
                             got=repr(name))
        out[name] = _to_si(value, LENGTH if kinds[name] == "length" else ANGLE, what=f"--pose {name}")
    return out


def _items(text: str, what: str):
    from ..errors import ModelError

    for item in (s for s in text.split(",") if s.strip()):
        if "=" not in item:
            raise ModelError(f"cannot read the {what} assignment {item!r}", path=f"--{what}",
                             expected="name=value[unit], comma separated (psi=0,theta=10deg,p_z=875mm)",
                             got=repr(item))
        name, value = (s.strip() for s in item.split("=", 1))
        yield name, value


def _to_si(value: str, expected, *, what: str) -> float:
    from dataclasses import replace

    from ..errors import ModelError
    from ..units import parse_quantity, to_si

    try:
        return float(value)  # a bare number is SI
    except ValueError:
        pass
    try:
        if expected is None:
            return float(parse_quantity(value)[0])
        return float(to_si(value, expected))
    except ModelError as err:  # name the argument, not a file node
        raise ModelError([replace(i, path=what) for i in err.issues]) from None
