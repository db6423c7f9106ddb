"""Limb patterns and composite joints expanded into plain chains, keeping each item's YAML path.

A pattern limb becomes one limb per name, its ``mount`` rotated by ``rotate_z`` about the base
z axis and its ``platform_origin`` about the platform z axis. A ``composite_S`` joint becomes an
R joint ``<name>_R``, its short link and a U joint ``<name>`` placed ``offset`` along the R axis.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..rotations import euler_from_matrix, euler_matrix, rot_z

from . import schema as S

__all__ = ["FlatJoint", "FlatLink", "FlatLimb", "expand_limbs", "rotate_origin_z"]


@dataclass
class FlatJoint:
    """A joint after expansion. ``path`` is the YAML path of its mapping."""

    name: str
    type: str
    origin: S.OriginSpec
    axis: tuple | None
    axis2: tuple | None
    actuated: bool
    springs: S.Springs
    #: (translations' frame, rotations' frame) as written; None: not given (the default)
    spring_frames: tuple
    initial: tuple
    path: tuple
    springs_path: tuple
    #: the file keys of axis and axis2 (a composite_S's U uses axis2 and axis3)
    axis_keys: tuple = ("axis", "axis2")
    #: a P joint's telescopic block (schema.TelescopicSpec) or None
    telescopic: object = None
    #: [lower, upper] per joint variable (SI), () for none; cone angle (rad) or None
    limits: tuple = ()
    cone: float | None = None
    #: the file key of limits (a composite_S's R part uses limits_R)
    limits_key: str = "limits"
    #: the file key of the springs' frames (a composite_S's R part uses spring_frame_R)
    spring_frame_key: str = "spring_frame"


@dataclass
class FlatLink:
    spec: S.LinkSpec
    path: tuple


@dataclass
class FlatLimb:
    name: str
    mount: S.OriginSpec
    platform_origin: S.OriginSpec
    frame_joint: str | None
    #: alternating FlatJoint, FlatLink, ..., as in the file (structure checked separately)
    items: list = field(default_factory=list)
    path: tuple = ()
    #: the YAML path of this limb's name (``name``, or its item of ``pattern.names``)
    name_path: tuple = ()

    @property
    def joints(self) -> list[FlatJoint]:
        return [i for i in self.items if isinstance(i, FlatJoint)]

    @property
    def links(self) -> list[FlatLink]:
        return [i for i in self.items if isinstance(i, FlatLink)]


def rotate_origin_z(o: S.OriginSpec, a: float) -> S.OriginSpec:
    """``o`` premultiplied by a rotation ``a`` (rad) about z: xyz and orientation."""
    xyz = tuple(float(v) for v in rot_z(a) @ np.asarray(o.xyz))
    if o.rpy[0] == 0.0 and o.rpy[1] == 0.0:
        rpy = (0.0, 0.0, o.rpy[2] + a)  # exact for the common case
    else:
        rpy = tuple(float(v) for v in euler_from_matrix("XYZ", rot_z(a) @ euler_matrix("XYZ", o.rpy)))
    return S.OriginSpec(xyz=xyz, rpy=rpy)


def _frames(spec) -> tuple:
    """(translations, rotations) of a file's ``spring_frame`` (None where not given)."""
    return (None, None) if spec is None else (spec.translations, spec.rotations)


def _initial(value) -> tuple:
    if value is None:
        return ()
    if isinstance(value, (tuple, list)):
        return tuple(float(v) for v in value)
    return (float(value),)


def _limits(value) -> tuple:
    """((lower, upper), ...) per joint variable from a file's ``limits`` (one pair or pairs)."""
    if value is None:
        return ()
    if isinstance(value[0], (tuple, list)):
        return tuple((float(a), float(b)) for a, b in value)
    return ((float(value[0]), float(value[1])),)


def _flat_items(chain: list[S.ChainItem], path: tuple) -> list:
    items: list = []
    for k, item in enumerate(chain):
        p = path + (k,)
        if item.link is not None:
            items.append(FlatLink(item.link, p + ("link",)))
            continue
        j = item.joint
        jp = p + ("joint",)
        if isinstance(j, S.JointCompositeS):
            init = _initial(j.initial)
            items.append(FlatJoint(
                name=f"{j.name}_R", type="R", origin=j.origin, axis=j.axis, axis2=None,
                actuated=False, springs=j.springs_R, spring_frames=_frames(j.spring_frame_R),
                initial=init[:1], path=jp, springs_path=jp + ("springs_R",),
                limits=_limits(j.limits_R), limits_key="limits_R", spring_frame_key="spring_frame_R"))
            items.append(FlatLink(j.link, jp + ("link",)))
            offset = tuple(j.offset * c for c in j.axis)
            items.append(FlatJoint(
                name=j.name, type="U", origin=S.OriginSpec(xyz=offset), axis=j.axis2,
                axis2=j.axis3, actuated=False, springs=j.springs, spring_frames=_frames(j.spring_frame),
                initial=init[1:], path=jp, springs_path=jp + ("springs",),
                axis_keys=("axis2", "axis3"), cone=j.cone))
            continue
        items.append(FlatJoint(
            name=j.name, type=j.type, origin=j.origin, axis=getattr(j, "axis", None),
            axis2=getattr(j, "axis2", None), actuated=getattr(j, "actuated", False),
            springs=j.springs, spring_frames=_frames(j.spring_frame),
            initial=_initial(getattr(j, "initial", None)), path=jp,
            springs_path=jp + ("springs",), telescopic=getattr(j, "telescopic", None),
            limits=_limits(getattr(j, "limits", None)), cone=getattr(j, "cone", None)))
    return items


def expand_limbs(limbs: list[S.LimbSpec]) -> list[FlatLimb]:
    """Every limb of the file, patterns and composite joints expanded."""
    out = []
    for i, spec in enumerate(limbs):
        path = ("limbs", i)
        items = _flat_items(spec.chain, path + ("chain",))
        if spec.pattern is None:
            out.append(FlatLimb(spec.name or "", spec.mount, spec.platform_origin,
                                spec.frame_joint, items, path, path + ("name",)))
            continue
        for k, (name, a) in enumerate(zip(spec.pattern.names, spec.pattern.rotate_z)):
            out.append(FlatLimb(name, rotate_origin_z(spec.mount, a),
                                rotate_origin_z(spec.platform_origin, a),
                                spec.frame_joint, list(items), path,
                                path + ("pattern", "names", k)))
    return out
