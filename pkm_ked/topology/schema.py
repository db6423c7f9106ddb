"""The robot file's schema: pydantic v2 models, one per YAML mapping (see docs/robot_file.md).

Validation parses every quantity to SI (:mod:`pkm_ked.units`) and checks its dimension and
sign; unknown keys are errors (``extra="forbid"``); joints and sections are discriminated
unions on ``type`` and ``shape``. Checks that need more than one field (names that must
exist, mobility, springs on free directions) are in :mod:`pkm_ked.topology.checks`.
"""

from __future__ import annotations

import typing
from typing import Annotated, Any, Literal, Union

from pydantic import (BeforeValidator, Field, FiniteFloat, StrictBool, StrictInt, WithJsonSchema, model_validator)
from pydantic_core import PydanticCustomError

from .schema_types import (Angle, AngleRange, Axis, Base, ConeAngle, Inertia, Length, LengthRange,
                           NonNegDensity, NonNegLength, NonNegMass, Number, OriginSpec, PosArea,
                           PosLength, PosMass, PosPressure, PosSecondMoment, RawQuantity,
                           RotStiffness, Stiffness, Vec3Accel, Vec3Angle, Vec3Length, exactly_one)
from .schema_clearance import BearingSpec, CompositeSClearance, UClearance
from .schema_serial import DynamicsSpec, SerialChainSpec

__all__ = ["RobotFile", "Joint", "JointP", "JointR", "JointU", "JointS", "JointFixed",
           "JointCompositeS", "LinkSpec", "ChainItem", "LimbSpec", "Springs", "OriginSpec"]


# ------------------------------------------------------------------------ file-level parts

class Assumed(Base):
    """One assumed value: where it is used, what it is, why."""

    path: str
    value: Any = None
    reason: str


class Source(Base):
    citation: str
    assumed: list[Assumed] = []
    notes: Union[str, list[str]] = ""


class MaterialSpec(Base):
    E: PosPressure
    nu: Number
    rho: NonNegDensity
    G: PosPressure | None = None


class Circle(Base):
    shape: Literal["circle"]
    diameter: PosLength


class Tube(Base):
    shape: Literal["tube"]
    outer_diameter: PosLength
    inner_diameter: NonNegLength


class Rectangle(Base):
    shape: Literal["rectangle"]
    width: PosLength
    height: PosLength


class HollowRectangle(Base):
    shape: Literal["hollow_rectangle"]
    width: PosLength
    height: PosLength
    wall: PosLength


class General(Base):
    shape: Literal["general"]
    A: PosArea
    Iy: PosSecondMoment
    Iz: PosSecondMoment
    J: PosSecondMoment
    shear_factor_y: Number | None = None
    shear_factor_z: Number | None = None


SectionSpec = Annotated[Union[Circle, Tube, Rectangle, HollowRectangle, General],
                        Field(discriminator="shape")]


class PlatformSpec(Base):
    """The rigid moving platform, platform frame: kg, m, kg*m^2 about the centre of mass."""

    mass: PosMass
    center_of_mass: Vec3Length = (0.0, 0.0, 0.0)
    inertia: Inertia
    reference_point: Vec3Length = (0.0, 0.0, 0.0)


class PayloadSpec(Base):
    name: str
    mass: PosMass
    center_of_mass: Vec3Length
    inertia: Inertia = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


class Coordinate(Base):
    """An independent pose coordinate: range [lower, upper] and home (length or angle)."""

    range: tuple[RawQuantity, RawQuantity]
    home: RawQuantity


class PoseSpecFile(Base):
    convention: Literal["ZXZ", "XYZ"]
    position: tuple[str, str, str] = ("p_x", "p_y", "p_z")
    angles: tuple[str, str, str]
    independent: dict[str, Coordinate]



class Springs(Base):
    """Lumped springs in the spring frame; an absent direction is rigid unless the joint frees it."""

    tx: Stiffness | None = None
    ty: Stiffness | None = None
    tz: Stiffness | None = None
    rx: RotStiffness | None = None
    ry: RotStiffness | None = None
    rz: RotStiffness | None = None


# ------------------------------------------------------------------------------ links

class RigidSpec(Base):
    mass: NonNegMass = 0.0
    center_of_mass: Vec3Length = (0.0, 0.0, 0.0)
    inertia: Inertia = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


class ElasticSpec(Base):
    material: str
    section: str | None = None
    sections: list[str] | None = None
    #: strict: ``elements: true`` is a type error, not 1
    elements: Annotated[StrictInt, Field(ge=1, le=10000)] | None = None
    element: str = "euler-bernoulli"
    y_axis: tuple[FiniteFloat, FiniteFloat, FiniteFloat] | None = None

    @model_validator(mode="before")
    @classmethod
    def _no_weightless_mass(cls, data):
        # one mass per body: a mass that gravity skips but inertia counts is not a body
        if isinstance(data, dict) and "self_weight" in data:
            raise PydanticCustomError("self_weight", "{message}", {
                "message": "self_weight is not a key of an elastic link: a link's mass is its "
                "weight under gravity and its inertia in modal analysis, dynamics and the URDF",
                "expected": "no self_weight key", "got": f"self_weight: {data['self_weight']!r}",
                "hint": "for a link whose mass is counted elsewhere (lumped on the platform) give "
                "it a material with rho: 0 (see robots/sprint_z3_massless_limbs.yaml)"})
        return data

    @model_validator(mode="after")
    def _one_section(self):
        exactly_one("sections", self.section is not None, self.sections is not None,
                    "an elastic link needs either section (with elements) or sections (one per element)",
                    "exactly one of section, sections")
        if self.sections is not None and not self.sections:
            raise PydanticCustomError("sections", "{message}", {
                "message": "sections is empty", "expected": "one section name per element",
                "got": "[]", "hint": ""})
        if (self.sections is not None and self.elements is not None
                and self.elements != len(self.sections)):
            raise PydanticCustomError("sections", "{message}", {
                "message": "elements does not match the number of sections",
                "expected": f"elements == len(sections) == {len(self.sections)}",
                "got": f"elements = {self.elements}", "hint": "omit elements with sections"})
        return self


class LinkSpec(Base):
    name: str
    rigid: RigidSpec | None = None
    elastic: ElasticSpec | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        exactly_one("link_kind", self.rigid is not None, self.elastic is not None,
                    "a link is either rigid or elastic", "exactly one of rigid: {...}, elastic: {...}")
        return self


# ----------------------------------------------------------------------------- joints

#: the frames a joint's springs can act in (pkm_ked.model.SPRING_FRAMES)
FrameName = Literal["parent", "child", "intermediate", "limb"]


class SpringFrameSpec(Base):
    """The frames of a joint's translational (tx, ty, tz) and rotational (rx, ry, rz) springs;
    a key left out takes the default (child; a U joint's intermediate frame)."""

    translations: FrameName | None = None
    rotations: FrameName | None = None


def _spring_frame_before(value):
    """``spring_frame: limb`` (one frame for all six directions) as the mapping form."""
    if isinstance(value, str):
        if value not in typing.get_args(FrameName):
            raise PydanticCustomError("spring_frame", "{message}", {
                "message": "not an allowed value", "expected": "'parent', 'child', "
                "'intermediate' or 'limb'", "got": repr(value), "hint": ""})
        return {"translations": value, "rotations": value}
    if value is not None and not isinstance(value, dict):
        raise PydanticCustomError("spring_frame", "{message}", {
            "message": "a spring frame is a frame name or a mapping", "expected": "parent, "
            "child, intermediate, limb, or {translations: <frame>, rotations: <frame>}",
            "got": repr(value), "hint": ""})
    return value


SpringFrame = Annotated[SpringFrameSpec, BeforeValidator(_spring_frame_before), WithJsonSchema(
    {"description": "the frame of the joint's springs: one frame name, or one for the "
     "translations and one for the rotations",
     "anyOf": [{"enum": ["parent", "child", "intermediate", "limb"]},
               {"type": "object", "additionalProperties": False, "properties": {
                   "translations": {"enum": ["parent", "child", "intermediate", "limb"]},
                   "rotations": {"enum": ["parent", "child", "intermediate", "limb"]}}}]})]


class JointBase(Base):
    name: str
    origin: OriginSpec = OriginSpec()
    springs: Springs = Springs()
    #: the springs' frames (docs/robot_file.md, "Spring frames"); None: child, a U joint's
    #: intermediate frame
    spring_frame: SpringFrame | None = None


class TelescopicSpec(Base):
    """A telescopic P joint: the rod's whole length and how the overlap is modelled."""

    rod_length: PosLength
    overlap: Literal["rigid"]


class JointP(JointBase):
    """Prismatic: translates by q (m) along ``axis``."""

    type: Literal["P"]
    axis: Axis
    actuated: StrictBool = False
    initial: Length | None = None
    telescopic: TelescopicSpec | None = None
    #: stroke limits [lower, upper] of q, m
    limits: LengthRange | None = None


class JointR(JointBase):
    """Revolute: rotates by q (rad) about ``axis``."""

    type: Literal["R"]
    axis: Axis
    actuated: StrictBool = False
    initial: Angle | None = None
    clearance: BearingSpec | None = None
    #: angle limits [lower, upper] of q, rad
    limits: AngleRange | None = None


class JointU(JointBase):
    """Hooke joint: q1 about ``axis``, then q2 about ``axis2`` (in the frame after q1)."""

    type: Literal["U"]
    axis: Axis
    axis2: Axis
    initial: tuple[Angle, Angle] | None = None
    clearance: UClearance | None = None
    #: angle limits of (q1, q2): [[lower, upper], [lower, upper]], rad
    limits: tuple[AngleRange, AngleRange] | None = None


class JointS(JointBase):
    """Spherical joint: three free rotations."""

    type: Literal["S"]
    initial: Vec3Angle | None = None
    #: cone angle: the largest angle between the joint frame's z axis on the parent side
    #: and on the child side, rad
    cone: ConeAngle | None = None


class JointFixed(JointBase):
    type: Literal["fixed"]


class JointCompositeS(Base):
    """R about ``axis`` (named ``<name>_R``, springs ``springs_R``), ``link`` of length
    ``offset`` along ``axis``, then a U (``axis2``, ``axis3``; named ``<name>``, ``springs``)."""

    type: Literal["composite_S"]
    name: str
    origin: OriginSpec = OriginSpec()
    axis: Axis
    axis2: Axis
    axis3: Axis
    offset: PosLength
    link: LinkSpec
    springs: Springs = Springs()
    springs_R: Springs = Springs()
    #: the frames of ``springs`` (the Hooke part's; default its intermediate frame) and of
    #: ``springs_R`` (the revolute part's; default its child frame)
    spring_frame: SpringFrame | None = None
    spring_frame_R: SpringFrame | None = None
    #: (R angle, U q1, U q2), rad
    initial: Vec3Angle | None = None
    clearance: CompositeSClearance | None = None
    #: angle limits [lower, upper] of the revolute part, rad
    limits_R: AngleRange | None = None
    #: cone angle of the Hooke part: the largest angle between its third axis (axis2 x axis3)
    #: on the parent side and on the child side, arccos(cos q1 cos q2), rad
    cone: ConeAngle | None = None


Joint = Annotated[Union[JointP, JointR, JointU, JointS, JointFixed, JointCompositeS],
                  Field(discriminator="type")]


class ChainItem(Base):
    """One chain entry: ``{joint: ...}`` or ``{link: ...}``."""

    joint: Joint | None = None
    link: LinkSpec | None = None

    @model_validator(mode="after")
    def _one(self):
        exactly_one("chain_item", self.joint is not None, self.link is not None,
                    "a chain entry is a joint or a link", "exactly one of joint: {...}, link: {...}")
        return self


class Pattern(Base):
    """Copies of one limb rotated about the base z axis (mount) and platform z (platform_origin)."""

    names: Annotated[list[str], Field(min_length=1)]
    rotate_z: Annotated[list[Angle], Field(min_length=1)]


class LimbSpec(Base):
    name: str | None = None
    pattern: Pattern | None = None
    mount: OriginSpec = OriginSpec()
    chain: Annotated[list[ChainItem], Field(min_length=1)]
    platform_origin: OriginSpec
    frame_joint: str | None = None


class RobotFile(Base):
    """A whole robot file."""

    name: str
    source: Source
    gravity: Vec3Accel = (0.0, 0.0, -9.81)
    materials: dict[str, MaterialSpec] = {}
    sections: dict[str, SectionSpec] = {}
    platform: PlatformSpec
    payloads: list[PayloadSpec] = []
    pose: PoseSpecFile
    branch: str = ""
    limbs: list[LimbSpec]
    serial_chain: SerialChainSpec | None = None
    dynamics: DynamicsSpec | None = None
