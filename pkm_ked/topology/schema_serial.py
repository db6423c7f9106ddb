"""Schema of the robot file's ``serial_chain:`` and ``dynamics:`` sections (pydantic v2).

``serial_chain`` describes a rigid tool-side chain mounted on the platform (see
:mod:`pkm_ked.model.serial_chain` for the frames): either inline (``bodies``, ``joints``) or as
``urdf: path`` (relative to the robot file), plus the ``tool`` point with its process force
and the rest configuration ``home``. ``dynamics.damping`` is Rayleigh (lambda1, lambda2) or
modal damping ratios. Checks that need the whole chain (names, topology) are in
:mod:`pkm_ked.topology.build_serial`.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import AfterValidator, BeforeValidator, Field, model_validator
from pydantic_core import PydanticCustomError

from .schema_types import (Base, Inertia, NonNegMass, OriginSpec, PosLength, PosPressure, RawQuantity,
                     Vec3Length, _axis_before, _quantity, exactly_one)
from .. import units as U

__all__ = ["SerialChainSpec", "SerialBodySpec", "SerialJointSpec", "ToolSpec", "DynamicsSpec",
           "DampingSpec", "RayleighSpec", "ModalSpec"]

NonNegForce = _quantity(U.FORCE, nonnegative=True)


def _free_axis_after(v):
    a = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(a))
    if a.shape != (3,) or not np.isfinite(n) or n < 1e-12:
        raise PydanticCustomError("axis", "{message}", {
            "message": "an axis must be a nonzero 3-vector", "expected": "3 finite numbers, not "
            "all 0 (or x, y, z, -x, ...)", "got": repr(v), "hint": ""})
    return tuple(float(c) for c in a / n)


FreeAxis = Annotated[tuple[float, float, float], BeforeValidator(_axis_before),
                     AfterValidator(_free_axis_after)]


class SerialBodySpec(Base):
    """A rigid body: kg, centre of mass (m) and inertia about it (kg*m^2), body frame."""

    name: str
    mass: NonNegMass = 0.0
    center_of_mass: Vec3Length = (0.0, 0.0, 0.0)
    inertia: Inertia = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


class SerialJointSpec(Base):
    """R (rotates q rad about axis), P (translates q m along axis) or fixed; origin in the
    parent frame (``mount`` or a body)."""

    name: str
    type: Annotated[str, AfterValidator(lambda t: _joint_type(t))]
    parent: str = "mount"
    child: str
    origin: OriginSpec = OriginSpec()
    axis: FreeAxis | None = None


def _joint_type(t: str) -> str:
    if t not in ("R", "P", "fixed"):
        raise PydanticCustomError("joint_type", "{message}", {
            "message": f"unknown serial-chain joint type {t!r}", "expected": "R, P or fixed",
            "got": repr(t), "hint": ""})
    return t


class ToolSpec(Base):
    """The tool point (body frame) and its process force along ``-axis``: ``force`` in N, or
    ``pressure`` times the tool area pi ``diameter``^2 / 4 (Eq. (4) of the polishing paper)."""

    body: str
    xyz: Vec3Length = (0.0, 0.0, 0.0)
    axis: FreeAxis = (0.0, 0.0, 1.0)
    force: NonNegForce | None = None
    pressure: PosPressure | None = None
    diameter: PosLength | None = None

    @model_validator(mode="after")
    def _one_force(self):
        by_p = self.pressure is not None or self.diameter is not None
        if self.force is not None and by_p:
            raise PydanticCustomError("tool_force", "{message}", {
                "message": "give the process force either as force or as pressure and diameter",
                "expected": "force: N, or pressure: Pa and diameter: m", "got": "both", "hint": ""})
        if by_p and (self.pressure is None or self.diameter is None):
            raise PydanticCustomError("tool_force", "{message}", {
                "message": "pressure and diameter go together", "expected": "both pressure and "
                "diameter", "got": "only " + ("pressure" if self.pressure is not None else "diameter"),
                "hint": "F = pressure * pi * diameter^2 / 4"})
        return self


class SerialChainSpec(Base):
    """A tool-side chain on the platform: inline bodies and joints, or a URDF file."""

    mount: OriginSpec = OriginSpec()
    urdf: str | None = None
    bodies: list[SerialBodySpec] | None = None
    joints: list[SerialJointSpec] | None = None
    tool: ToolSpec
    #: rest joint values by joint name (rad or m; default 0): statics see the chain there
    home: dict[str, RawQuantity] = {}

    @model_validator(mode="after")
    def _one_source(self):
        inline = self.bodies is not None or self.joints is not None
        exactly_one("serial_source", inline, self.urdf is not None,
                    "a serial chain is either a urdf file or inline bodies and joints",
                    "urdf: path, or bodies: [...] and joints: [...]")
        if inline and (not self.bodies or not self.joints):
            raise PydanticCustomError("serial_source", "{message}", {
                "message": "an inline serial chain needs bodies and joints",
                "expected": "non-empty bodies: [...] and joints: [...]",
                "got": "bodies" if self.bodies else "joints" if self.joints else "neither",
                "hint": ""})
        return self


class RayleighSpec(Base):
    """C = lambda1 M + lambda2 K: lambda1 in 1/s, lambda2 in s (numbers, SI)."""

    lambda1: Annotated[float, Field(ge=0.0)]
    lambda2: Annotated[float, Field(ge=0.0)]


class ModalSpec(Base):
    """Damping ratios per mode, lowest first; the last applies to every higher mode."""

    ratios: Annotated[list[Annotated[float, Field(ge=0.0, lt=1.0)]], Field(min_length=1)]


class DampingSpec(Base):
    rayleigh: RayleighSpec | None = None
    modal: ModalSpec | None = None

    @model_validator(mode="after")
    def _one(self):
        exactly_one("damping", self.rayleigh is not None, self.modal is not None,
                    "damping is either rayleigh or modal",
                    "exactly one of rayleigh: {lambda1, lambda2}, modal: {ratios}")
        return self


class DynamicsSpec(Base):
    damping: DampingSpec | None = None

