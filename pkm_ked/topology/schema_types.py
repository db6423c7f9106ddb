"""The robot file's shared schema types: quantities parsed to SI with their dimension and sign
(:mod:`pkm_ked.units`), axes, inertia tensors, the strict base model and an origin. Both the
limbs' schema (:mod:`.schema`) and the serial chain's (:mod:`.schema_serial`) build on them.
"""

from __future__ import annotations

import warnings
from typing import Annotated, Union

import numpy as np
from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, WithJsonSchema)
from pydantic_core import PydanticCustomError

from .. import units as U
from ..errors import PkmKedWarning

# ----------------------------------------------------------------------------- quantities

#: a bare number for a length larger than this (m) is probably millimetres: a warning
BARE_LENGTH_WARNING = 20.0

def _quantity(dim: U.Dim, *, positive: bool = False, nonnegative: bool = False):
    """An annotated float field that reads a quantity of dimension ``dim`` to SI."""

    def parse(value):
        try:
            x = U.to_si(value, dim)
        except U.UnitError as err:
            raise PydanticCustomError("quantity", "{message}", {
                "message": err.message, "expected": err.expected or "", "got": err.got or "",
                "hint": err.hint or ""}) from None
        if abs(x) > U.MAX_MAGNITUDE:
            raise PydanticCustomError("quantity", "{message}", {
                "message": f"the value {x:g} {U.format_dim(dim)} is out of range",
                "expected": f"a magnitude of at most {U.MAX_MAGNITUDE:g} (SI) -- no machine comes near",
                "got": repr(value), "hint": "check the exponent and the unit"})
        if dim == U.LENGTH and abs(x) > BARE_LENGTH_WARNING and U.parse_quantity(value)[1] is None:
            warnings.warn(f"{x:g} is read as {x:g} m (a bare length is in metres): "
                          f"write '{x:g} mm' if millimetres were meant", PkmKedWarning, stacklevel=2)
        if positive and not x > 0:
            raise PydanticCustomError("quantity", "{message}", {
                "message": "must be positive", "expected": f"a {U.format_dim(dim)} > 0",
                "got": repr(value), "hint": ""})
        if nonnegative and not x >= 0:
            raise PydanticCustomError("quantity", "{message}", {
                "message": "must not be negative", "expected": f"a {U.format_dim(dim)} >= 0",
                "got": repr(value), "hint": ""})
        return x

    desc = f"{U.format_dim(dim)}: a number (SI) or a string '<number> <unit>'"
    if positive:
        desc += ", > 0"
    elif nonnegative:
        desc += ", >= 0"
    schema = {"anyOf": [{"type": "number"}, {"type": "string"}], "description": desc}
    return Annotated[float, BeforeValidator(parse), WithJsonSchema(schema)]


Length = _quantity(U.LENGTH)
PosLength = _quantity(U.LENGTH, positive=True)
NonNegLength = _quantity(U.LENGTH, nonnegative=True)
Angle = _quantity(U.ANGLE)
PosMass = _quantity(U.MASS, positive=True)
NonNegMass = _quantity(U.MASS, nonnegative=True)
Stiffness = _quantity(U.STIFFNESS, positive=True)
RotStiffness = _quantity(U.ROT_STIFFNESS, positive=True)
PosPressure = _quantity(U.PRESSURE, positive=True)
NonNegDensity = _quantity(U.DENSITY, nonnegative=True)
Acceleration = _quantity(U.ACCELERATION)
NonNegInertia = _quantity(U.INERTIA, nonnegative=True)
PosArea = _quantity(U.LENGTH**2, positive=True)
PosSecondMoment = _quantity(U.LENGTH**4, positive=True)
Number = _quantity(U.DIMENSIONLESS)
#: a pose coordinate's value: its dimension (length or angle) follows from its name
RawQuantity = Annotated[Union[float, str], WithJsonSchema(
    {"anyOf": [{"type": "number"}, {"type": "string"}],
     "description": "length or angle, by the coordinate it belongs to"})]

Vec3Length = tuple[Length, Length, Length]
Vec3Angle = tuple[Angle, Angle, Angle]
Vec3Accel = tuple[Acceleration, Acceleration, Acceleration]
#: joint limits: [lower, upper] of one joint variable (m for P, rad for R, U)
LengthRange = tuple[Length, Length]
AngleRange = tuple[Angle, Angle]
#: a cone angle in (0, 180 deg]
ConeAngle = _quantity(U.ANGLE, positive=True)

_AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


def _axis_before(value):
    """``"x"``, ``"-z"`` ... as vectors; lists pass through."""
    if isinstance(value, str):
        v = value.strip().lower()
        sign = -1.0 if v.startswith("-") else 1.0
        v = v.lstrip("+-")
        if v in _AXES:
            return tuple(sign * c for c in _AXES[v])
        raise PydanticCustomError("axis", "{message}", {
            "message": f"unknown axis {value!r}", "expected": "x, y, z, -x, -y, -z or a "
            "list of 3 numbers", "got": repr(value), "hint": ""})
    return value


def _axis_after(v):
    a = np.asarray(v, dtype=float)
    hits = np.flatnonzero(np.abs(a) > 1e-12)
    if not (len(hits) == 1 and abs(abs(a[hits[0]]) - 1.0) < 1e-12):
        raise PydanticCustomError("axis", "{message}", {
            "message": "an axis must be a unit coordinate axis of the joint frame",
            "expected": "±[1,0,0], ±[0,1,0] or ±[0,0,1] (or x, y, z, -x, ...)",
            "got": repr(list(v)), "hint": "rotate the joint's origin (rpy) so that its axis "
            "is a coordinate axis"})
    return tuple(float(c) for c in v)


Axis = Annotated[tuple[float, float, float], BeforeValidator(_axis_before),
                 AfterValidator(_axis_after)]


def _inertia_err(message, expected, got, hint=""):
    return PydanticCustomError("inertia", "{message}", {
        "message": message, "expected": expected, "got": got, "hint": hint})


def _inertia_before(v):
    """3 numbers (principal, about the CoM) or a 3x3 matrix: symmetric, PSD, triangle rule."""
    shape_msg = "3 quantities (diagonal) or a 3x3 matrix, kg*m^2"
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise _inertia_err("inertia must be 3 numbers or a 3x3 matrix", shape_msg, repr(v))
    try:
        if all(isinstance(r, (list, tuple)) for r in v):
            if any(len(r) != 3 for r in v):
                raise _inertia_err("inertia must be 3 numbers or a 3x3 matrix", shape_msg, repr(v))
            I = np.array([[U.to_si(x, U.INERTIA) for x in r] for r in v])
        else:
            I = np.diag([U.to_si(x, U.INERTIA) for x in v])
    except U.UnitError as err:
        raise _inertia_err(err.message, err.expected or shape_msg, err.got or repr(v),
                           err.hint or "") from None
    if not np.allclose(I, I.T, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(I).max())):
        raise _inertia_err("the inertia matrix is not symmetric", "I[i][j] == I[j][i]", repr(v))
    w = np.linalg.eigvalsh(I)
    scale = max(1.0, float(np.abs(w).max()))
    if w.min() < -1e-12 * scale or w.sum() - 2 * w.max() < -1e-9 * scale:
        raise _inertia_err("not the inertia of a physical body", "positive semi-definite "
                           "principal moments obeying the triangle inequality (I1 + I2 >= I3)",
                           f"{v!r}, principal moments {[float(x) for x in w]!r}",
                           "inertia is about the centre of mass, in kg*m^2")
    return I.tolist()


Inertia = Annotated[list[list[float]], BeforeValidator(_inertia_before), WithJsonSchema(
    {"description": "kg*m^2 about the centre of mass: 3 quantities (diagonal) or a 3x3 matrix",
     "type": "array", "minItems": 3, "maxItems": 3})]


class Base(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def exactly_one(code: str, first: bool, second: bool, message: str, expected: str) -> None:
    """The validation error ``code`` of a mapping that must give exactly one of two
    alternatives, given (``first``, ``second``): got "both" or "neither"."""
    if first == second:
        raise PydanticCustomError(code, "{message}", {
            "message": message, "expected": expected, "got": "both" if first else "neither", "hint": ""})


class OriginSpec(Base):
    """xyz (m) and URDF rpy (rad) relative to the previous joint's child frame."""

    xyz: Vec3Length = (0.0, 0.0, 0.0)
    rpy: Vec3Angle = (0.0, 0.0, 0.0)
