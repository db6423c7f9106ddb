"""Clearance of the revolute axes of R, U and composite-S joints in the robot file.

A bearing is written under the joint's ``clearance`` key: an R joint takes one bearing
mapping, a U joint ``{axis: ..., axis2: ...}``, a composite-S joint ``{axis: ..., axis2: ...,
axis3: ...}`` (each optional: only the axes given have clearance)::

    clearance:
      radial: 0.05 mm                # R_H - r_h: a value, or {mean, std, truncation: [lo, hi]}
      axial: 0.04 mm                 # total axial play (same forms); default 0
      bearing_radius: 20 mm          # R_H (the outer ring)
      E: 207 GPa                     # both rings, unless E_journal / nu_journal are given
      nu: 0.3
      restitution: 0.9               # 0 < e <= 1
      friction: 0.01                 # >= 0
      law: lankarani-nikravesh       # | hunt-crossley | flores
      friction_law: linear           # | ambrosio | tanh
      v_reg: 1.0e-3                  # m/s, friction regularization velocity

A statistical clearance (Eq. (28) of the polishing paper, a truncated normal) needs its
truncation: a standard deviation without bounds is an error, as are a negative clearance, a
radial clearance not smaller than the bearing radius, a restitution outside (0, 1] and a
negative friction coefficient (ModelErrors with file and line, through the loader).
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import (BaseModel, BeforeValidator, ConfigDict, ValidationError, WithJsonSchema,
                      model_validator)
from pydantic_core import PydanticCustomError

from .. import units as U
from .schema_types import _quantity as schema_quantity

__all__ = ["ClearanceDistribution", "BearingSpec", "UClearance", "CompositeSClearance",
           "clearance_bounds"]


def _err(message, expected, got, hint=""):
    return PydanticCustomError("clearance", "{message}", {
        "message": message, "expected": expected, "got": got, "hint": hint})


def _to_si(value, dim):
    """The robot file's own quantity parser."""
    return schema_quantity(dim).__metadata__[0].func(value)


def _quantity(dim, what: str, *, lo=None, lo_open=False, hi=None, hi_open=False):
    def parse(value):
        x = _to_si(value, dim)
        bad = ((lo is not None and (x < lo or (lo_open and x == lo)))
               or (hi is not None and (x > hi or (hi_open and x == hi))))
        if bad:
            rng = (("(" if lo_open else "[") + (f"{lo:g}" if lo is not None else "-inf") + ", "
                   + (f"{hi:g}" if hi is not None else "inf") + (")" if hi_open else "]"))
            raise _err(f"{what} out of range", f"a value in {rng}", repr(value))
        return x

    return Annotated[float, BeforeValidator(parse), WithJsonSchema(
        {"anyOf": [{"type": "number"}, {"type": "string"}], "description": what})]


ClearanceLength = _quantity(U.LENGTH, "a clearance (length >= 0)", lo=0.0)
PosLength = _quantity(U.LENGTH, "a length > 0", lo=0.0, lo_open=True)
Modulus = _quantity(U.PRESSURE, "an elastic modulus > 0", lo=0.0, lo_open=True)
Poisson = _quantity(U.DIMENSIONLESS, "a Poisson ratio in [0, 0.5)", lo=0.0, hi=0.5,
                    hi_open=True)
Restitution = _quantity(U.DIMENSIONLESS, "a restitution coefficient in (0, 1]", lo=0.0,
                        lo_open=True, hi=1.0)
Friction = _quantity(U.DIMENSIONLESS, "a friction coefficient >= 0", lo=0.0)
Velocity = _quantity(U.LENGTH / U.TIME, "a velocity > 0", lo=0.0, lo_open=True)


class _Base(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ClearanceDistribution(_Base):
    """A truncated normal clearance: mean, standard deviation, truncation [lo, hi] (m)."""

    mean: ClearanceLength
    std: ClearanceLength = 0.0
    truncation: tuple[ClearanceLength, ClearanceLength] | None = None

    @model_validator(mode="after")
    def _check(self):
        if self.std > 0 and self.truncation is None:
            raise _err("a clearance with a standard deviation needs its truncation",
                       "truncation: [lower, upper] (Eq. (28): the clearance stays in a finite "
                       "interval)", f"std={self.std!r} and no truncation",
                       "add e.g. truncation: [0 mm, <largest clearance>]")
        if self.truncation is not None:
            lo, hi = self.truncation
            if not lo <= self.mean <= hi:
                raise _err("the mean clearance lies outside its truncation",
                           f"lower <= mean <= upper", f"mean={self.mean!r}, truncation="
                           f"{list(self.truncation)!r}")
        return self


def _clearance_before(value):
    """A mapping is a distribution, anything else a fixed length (one error, not one per form)."""
    if isinstance(value, dict):
        try:
            return ClearanceDistribution.model_validate(value)
        except ValidationError as err:
            e = err.errors(include_url=False)[0]
            ctx = e.get("ctx") or {}
            where = ".".join(str(x) for x in e.get("loc", ()))
            raise _err((f"{where}: " if where else "") + str(ctx.get("message", e["msg"])),
                       str(ctx.get("expected", "mean, std, truncation: [lo, hi] (lengths)")),
                       str(ctx.get("got", repr(value))), str(ctx.get("hint", ""))) from None
    return _parse_clearance(value)


_parse_clearance = ClearanceLength.__metadata__[0].func

ClearanceValue = Annotated[Union[float, ClearanceDistribution], BeforeValidator(_clearance_before),
                           WithJsonSchema({"description": "a clearance (length >= 0) or "
                                           "{mean, std, truncation: [lo, hi]}"})]


def clearance_bounds(value) -> tuple[float, float]:
    """(smallest, largest) clearance a value can take (m)."""
    if isinstance(value, ClearanceDistribution):
        return value.truncation if value.truncation is not None else (value.mean, value.mean)
    return (float(value), float(value))


class BearingSpec(_Base):
    """One revolute axis with clearance (see the module docstring for the keys)."""

    radial: ClearanceValue
    axial: ClearanceValue = 0.0
    bearing_radius: PosLength
    E: Modulus
    nu: Poisson
    E_journal: Modulus | None = None
    nu_journal: Poisson | None = None
    restitution: Restitution
    friction: Friction = 0.0
    law: Literal["lankarani-nikravesh", "hunt-crossley", "flores"] = "lankarani-nikravesh"
    friction_law: Literal["linear", "ambrosio", "tanh"] = "linear"
    v_reg: Velocity = 1e-3

    @model_validator(mode="after")
    def _check(self):
        hi = clearance_bounds(self.radial)[1]
        if hi >= self.bearing_radius:
            raise _err("the radial clearance must be smaller than the bearing radius",
                       f"radial < bearing_radius = {self.bearing_radius:g} m",
                       f"radial up to {hi:g} m", "the radial clearance is R_H - r_h: the "
                       "journal radius must stay positive")
        return self


class UClearance(_Base):
    """Clearance of a Hooke joint's two axes."""

    axis: BearingSpec | None = None
    axis2: BearingSpec | None = None


class CompositeSClearance(_Base):
    """Clearance of a composite spherical joint's three axes (R ``axis``, U ``axis2, axis3``)."""

    axis: BearingSpec | None = None
    axis2: BearingSpec | None = None
    axis3: BearingSpec | None = None
