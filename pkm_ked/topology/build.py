"""Build the immutable :class:`pkm_ked.model.robot.Robot` from a checked robot file.

Springs: a direction the joint type frees is ``free``; a direction given a spring is
``spring`` (N/m or N*m/rad); every other direction, including an actuated joint's locked
motion, is ``rigid``. Sections are built per link with its material's Poisson ratio (the
shear factors depend on it).
"""

from __future__ import annotations

import math

import numpy as np

from ..elements import sections as sec
from ..errors import ModelError, ModelIssue
from ..model.material import Material
from ..model.robot import (DIRECTIONS, ElasticLink, Joint, Limb, Origin, Payload, Platform,
                     PoseCoordinate, PoseSpec, RigidLink, Robot, SpringSet, Telescopic)
from . import schema as S
from .checks import pose_values
from .expand import FlatLimb, FlatLink
from .spring_frames import free_directions, resolved_frames
from .yaml_io import Document

__all__ = ["build_robot", "spring_set", "make_section"]


def spring_set(limb: FlatLimb, k: int) -> SpringSet:
    """The six spring directions of joint ``k`` of ``limb``, in its spring frames (free: the
    joint's free axes named in those frames, :mod:`.spring_frames`)."""
    j = limb.joints[k]
    free = set().union(*(free_directions(limb, k, part, frame)[0] for part, frame in
                         zip(("translations", "rotations"), resolved_frames(j))))
    status, k = [], []
    for d in DIRECTIONS:
        value = getattr(j.springs, d)
        if d in free:
            status.append("free")
            k.append(0.0)
        elif value is not None:
            status.append("spring")
            k.append(float(value))
        else:
            status.append("rigid")
            k.append(math.inf)
    return SpringSet(status=tuple(status), stiffness=np.array(k))


def _origin(o: S.OriginSpec) -> Origin:
    return Origin(xyz=np.array(o.xyz, dtype=float), rpy=np.array(o.rpy, dtype=float))


def make_section(spec, nu: float) -> sec.Section:
    """A :class:`pkm_ked.elements.sections.Section` from its file entry (SI)."""
    if isinstance(spec, S.Circle):
        return sec.circle(spec.diameter, nu=nu)
    if isinstance(spec, S.Tube):
        return sec.tube(spec.outer_diameter, spec.inner_diameter, nu=nu)
    if isinstance(spec, S.Rectangle):
        return sec.rectangle(spec.width, spec.height, nu=nu)
    if isinstance(spec, S.HollowRectangle):
        return sec.hollow_rectangle(spec.width, spec.height, spec.wall, nu=nu)
    kw = {k: getattr(spec, k) for k in ("shear_factor_y", "shear_factor_z")
          if getattr(spec, k) is not None}
    return sec.general(spec.A, spec.Iy, spec.Iz, spec.J, **kw)


def _relocate(doc: Document, err: ModelError, path: tuple) -> list[ModelIssue]:
    """A ModelError raised by a library constructor, moved to the file position ``path``."""
    out = []
    for i in err.issues:
        sub = i.path.split(".", 1)[1] if "." in i.path else ""
        full = path + ((sub,) if sub else ())
        value = doc.value(full)
        got = repr(value) if value is not None else i.got
        located = doc.issue(full, i.message, expected=i.expected, got=got, hint=i.hint)
        out.append(located)
    return out


class _Builder:
    def __init__(self, doc: Document, spec: S.RobotFile):
        self.doc, self.spec = doc, spec
        self.issues: list[ModelIssue] = []
        self.materials: dict[str, Material] = {}
        for name, m in spec.materials.items():
            try:
                self.materials[name] = Material(E=m.E, nu=m.nu, rho=m.rho, G=m.G)
            except ModelError as err:
                self.issues += _relocate(doc, err, ("materials", name))
        self._sections: dict[tuple[str, float], sec.Section] = {}
        self._bad: set[str] = set()
        for name in spec.sections:  # every section is checked, used or not
            self.section(name, 0.3, ("sections", name))

    def section(self, name: str, nu: float, path: tuple) -> sec.Section | None:
        key = (name, nu)
        if name in self._bad:
            return None
        if key not in self._sections:
            try:
                self._sections[key] = make_section(self.spec.sections[name], nu)
            except ModelError as err:
                self.issues += _relocate(self.doc, err, ("sections", name))
                self._bad.add(name)
                return None
        return self._sections[key]

    def link(self, limb: str, link: FlatLink):
        s = link.spec
        key = f"{limb}.{s.name}"
        if s.rigid is not None:
            r = s.rigid
            return RigidLink(name=s.name, key=key, mass=r.mass, center_of_mass=np.array(
                r.center_of_mass), inertia=np.array(r.inertia, dtype=float))
        e = s.elastic
        material = self.materials.get(e.material)
        if material is None:
            return None
        names = [e.section] * (e.elements or 1) if e.section is not None else list(e.sections)
        sections = [self.section(n, material.nu, link.path) for n in names]
        if any(x is None for x in sections):
            return None
        return ElasticLink(name=s.name, key=key, material=material, sections=tuple(sections),
                           element=e.element,
                           y_axis=None if e.y_axis is None else np.array(e.y_axis, dtype=float))

    def joint(self, fl: FlatLimb, k: int) -> Joint:
        j = fl.joints[k]
        frame_t, frame_r = resolved_frames(j)
        return Joint(name=j.name, key=f"{fl.name}.{j.name}", type=j.type, origin=_origin(j.origin),
                     axis=None if j.axis is None else np.array(j.axis, dtype=float),
                     axis2=None if j.axis2 is None else np.array(j.axis2, dtype=float),
                     actuated=j.actuated, springs=spring_set(fl, k), spring_frame=frame_t,
                     spring_frame_rotations=frame_r,
                     initial=tuple(j.initial), limits=tuple(j.limits), cone=j.cone,
                     telescopic=None if j.telescopic is None else Telescopic(
                         rod_length=j.telescopic.rod_length, overlap=j.telescopic.overlap))

    def limb(self, fl: FlatLimb) -> Limb:
        joints = tuple(self.joint(fl, k) for k in range(len(fl.joints)))
        links = tuple(self.link(fl.name, ln) for ln in fl.links)
        return Limb(name=fl.name, mount=_origin(fl.mount), joints=joints, links=links,
                    platform_origin=_origin(fl.platform_origin), frame_joint=fl.frame_joint)


def build_robot(doc: Document, spec: S.RobotFile, limbs: list[FlatLimb]) -> Robot:
    """The Robot of a checked file; raises ModelError for problems found while building."""
    b = _Builder(doc, spec)
    built = [b.limb(fl) for fl in limbs]
    if b.issues:
        raise ModelError(b.issues)
    p = spec.platform
    platform = Platform(mass=p.mass, center_of_mass=np.array(p.center_of_mass),
                        inertia=np.array(p.inertia, dtype=float),
                        reference_point=np.array(p.reference_point))
    payloads = tuple(Payload(name=q.name, mass=q.mass, center_of_mass=np.array(q.center_of_mass),
                             inertia=np.array(q.inertia, dtype=float)) for q in spec.payloads)
    from .build_serial import build_damping, build_serial_chain

    chain, chain_payloads, issues = build_serial_chain(doc, spec)
    if issues:
        raise ModelError(issues)
    payloads = payloads + chain_payloads  # the chain at rest, for statics (see build_serial)
    values, issues = pose_values(doc, spec)
    if issues:  # pragma: no cover - checked before building
        raise ModelError(issues)
    coords = tuple(PoseCoordinate(name=n, kind=k, lower=lo, upper=hi, home=h)
                   for n, (k, lo, hi, h) in values.items())
    pose = PoseSpec(convention=spec.pose.convention, position_names=tuple(spec.pose.position),
                    angle_names=tuple(spec.pose.angles), independent=coords)
    return Robot(name=spec.name, limbs=tuple(built), platform=platform, payloads=payloads,
                 gravity=np.array(spec.gravity, dtype=float), pose_spec=pose,
                 branch=spec.branch, source=doc.data.get("source", {}), file=doc.file,
                 text=doc.text, serial_chain=chain, damping=build_damping(spec))
