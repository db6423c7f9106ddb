"""CF-style metadata for the library's NetCDF outputs (sweeps, time series).

The rules every dataset follows (checked by tests with pint and the CF checker):

* each numeric variable and coordinate has a ``units`` attribute that UDUNITS and pint parse,
  one unit per variable: translations and rotations, forces and moments live in separate
  variables over a component coordinate (:data:`AXIS`, ``"x" "y" "z"``), never one variable
  with a unit per component;
* each variable has a ``long_name``; a ``standard_name`` only where the CF standard-name
  table has one (``time``): the table has none for structural mechanics quantities, and an
  invented one is an error for CF readers;
* the dataset carries ``Conventions`` (:data:`CONVENTIONS`), ``title``, ``source``, ``history``;
* a periodic coordinate (a full turn of an angle) holds each angle once: no 0 and 2π both.

:func:`variable_attrs` builds a variable's attributes, :func:`dataset_attrs` the global ones,
:func:`axis_coord` the component coordinate.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["CONVENTIONS", "AXIS", "variable_attrs", "dataset_attrs", "axis_coord", "full_turn",
           "drop_periodic_endpoint"]

#: the CF version the outputs follow (the newest the CF checker of PyPI, cfchecker 4.1, knows)
CONVENTIONS = "CF-1.8"
#: component coordinate of every 3-vector (base or joint frame axes)
AXIS = ("x", "y", "z")


def variable_attrs(units: str | None, long_name: str, *, standard_name: str | None = None, **extra) -> dict:
    """A variable's attributes: ``units`` (None for strings and flags), ``long_name``,
    ``standard_name`` when given, and ``extra`` (e.g. ``comment``)."""
    out = {"long_name": long_name}
    if standard_name:
        out["standard_name"] = standard_name
    if units is not None:
        out["units"] = units
    out.update(extra)
    return out


def dataset_attrs(title: str, *, source: str, history: str = "", **extra) -> dict:
    """Global attributes: ``Conventions``, ``title``, ``source``, ``history`` and ``extra``."""
    return {"Conventions": CONVENTIONS, "title": title, "source": source, "history": history, **extra}


def axis_coord(name: str = "axis", frame: str = "base frame"):
    """The component coordinate (``"x" "y" "z"``) of 3-vectors, as an :class:`xarray.Variable`."""
    import xarray as xr

    return xr.Variable((name,), list(AXIS), attrs=variable_attrs(None, f"vector component ({frame} axes)"))


def full_turn(start: float, stop: float) -> bool:
    """True when [start, stop] (rad) spans exactly one turn (to round-off)."""
    return math.isclose(abs(stop - start), 2.0 * math.pi, rel_tol=0.0, abs_tol=1e-9)


def drop_periodic_endpoint(values: np.ndarray) -> np.ndarray:
    """``values`` (rad, increasing or decreasing) without their last entry when it repeats the
    first a full turn later (0 and 2π are one angle)."""
    v = np.asarray(values, float)
    if v.size > 1 and full_turn(float(v[0]), float(v[-1])):
        return v[:-1]
    return v
