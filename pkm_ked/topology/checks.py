"""Semantic checks of a validated robot file (after the schema): each returns ModelIssues.

Names that must exist (materials, sections, joints), chain structure, spring frames that
are not ambiguous and springs on free directions (:mod:`.spring_frames`), axes, pose coordinates, and the mobility count: the unknowns of the loop-closure
problem (every non-closing joint variable plus the dependent pose coordinates) must equal its
equations (S 3, U 4, R 5, fixed 6 per closing joint).
"""

from __future__ import annotations

import numpy as np

from .. import units as U
from ..errors import ModelIssue
from . import schema as S
from ..rotations import euler_matrix
from ..model.robot import SPRING_FRAMES
from .expand import FlatJoint, FlatLimb, FlatLink
from .spring_frames import free_directions, resolved_frames
from .yaml_io import Document

__all__ = ["check", "CLOSURE_EQUATIONS", "element_kinds"]

#: loop-closure equations imposed by each closing joint type
CLOSURE_EQUATIONS = {"S": 3, "U": 4, "R": 5, "fixed": 6}
#: elements per elastic link above which a file is refused (see _link)
MAX_ELEMENTS_PER_LINK = 400
_VARIABLES = {"P": 1, "R": 1, "U": 2, "S": 3, "fixed": 0}


def element_kinds() -> tuple[str, ...]:
    """The beam element kinds the elements package offers."""
    try:
        from ..elements.beam import KINDS
        return tuple(KINDS)
    except Exception:  # the elements package is not importable yet
        return ("euler-bernoulli", "timoshenko", "curvature-18")


def _fmt(value) -> str:
    return repr(value)


def _names(doc: Document, spec: S.RobotFile) -> list[ModelIssue]:
    out = []
    for name, m in spec.materials.items():
        if not -1.0 < m.nu < 0.5:
            out.append(doc.issue(("materials", name, "nu"), "Poisson's ratio out of range",
                                 expected="-1 < nu < 0.5", got=_fmt(m.nu)))
    seen = {}
    for k, p in enumerate(spec.payloads):
        if p.name in seen:
            out.append(doc.issue(("payloads", k, "name"), f"duplicate payload name {p.name!r}",
                                 expected="unique payload names",
                                 got=f"{p.name!r} again (first payloads[{seen[p.name]}])"))
        seen.setdefault(p.name, k)
    return out


def _link(doc: Document, spec: S.RobotFile, link: FlatLink) -> list[ModelIssue]:
    out = []
    e = link.spec.elastic
    if e is None:
        return out
    p = link.path + ("elastic",)
    if e.material not in spec.materials:
        out.append(doc.issue(p + ("material",), f"unknown material {e.material!r}",
                             expected="one of " + (", ".join(spec.materials) or "(no materials "
                             "defined)"), got=repr(e.material),
                             hint="define it under materials:"))
    names = [e.section] if e.section is not None else list(e.sections or [])
    for k, name in enumerate(names):
        if name not in spec.sections:
            where = p + (("section",) if e.section is not None else ("sections", k))
            out.append(doc.issue(where, f"unknown section {name!r}",
                                 expected="one of " + (", ".join(spec.sections) or
                                                       "(no sections defined)"),
                                 got=repr(name), hint="define it under sections:"))
    n_el = e.elements if e.sections is None else len(e.sections)
    if n_el is not None and n_el > MAX_ELEMENTS_PER_LINK:
        out.append(doc.issue(p + ("elements" if e.sections is None else "sections",),
                             f"{n_el} elements in one link: too fine a mesh to solve accurately",
                             expected=f"at most {MAX_ELEMENTS_PER_LINK} elements per link",
                             got=str(n_el), hint="round-off in the static solution grows like n^4 "
                             "with n elements per link (measured on the Sprint Z3: 3e-7 of the "
                             "displacement at 400, 1.5e-5 at 1000, refused at 3000); a straight "
                             "beam of constant section is exact with one Euler-Bernoulli element "
                             "under joint loads, and a few tens converge any load or taper"))
    if e.element not in element_kinds():
        out.append(doc.issue(p + ("element",), f"unknown element kind {e.element!r}",
                             expected="one of " + ", ".join(element_kinds()),
                             got=repr(e.element)))
    if e.y_axis is not None and not np.linalg.norm(e.y_axis) > 0:
        out.append(doc.issue(p + ("y_axis",), "y_axis must be a non-zero vector",
                             expected="a non-zero vector", got=repr(list(e.y_axis))))
    return out


def _spring_frames(doc: Document, limb: FlatLimb, k: int) -> tuple[set[str], list[ModelIssue]]:
    """(the free directions of joint k in its spring frames, the issues of ambiguous frames)."""
    j = limb.joints[k]
    free, out = set(), []
    for part, frame, given in zip(("translations", "rotations"), resolved_frames(j), j.spring_frames):
        f, why = free_directions(limb, k, part, frame)
        free |= f
        if why is None:
            continue
        default = "intermediate" if j.type == "U" else "child"
        ok = sorted((c for c in SPRING_FRAMES if free_directions(limb, k, part, c)[1] is None),
                    key=lambda c: c != default)  # the default first: the hint's suggestion
        path = doc.node(j.path + (j.spring_frame_key, part))[2]
        pair = resolved_frames(j)
        fix = {"translations": ok[0] if part == "translations" else pair[0],
               "rotations": ok[0] if part == "rotations" else pair[1]} if ok else None
        composite = (j.spring_frame_key == "spring_frame" and j.axis_keys[0] != "axis")
        out.append(doc.issue(
            path, f"ambiguous spring frame of {j.type} joint {j.name!r}: {why}, so a spring or "
            f"rigid direction of that frame would act partly on the joint's free motion",
            expected=f"{part} in a frame where the joint's free motion is along coordinate "
            f"axes: {' or '.join(f'the {c} frame' for c in ok) if ok else 'none of ' + ', '.join(SPRING_FRAMES)}",
            got=f"{part}: {frame}" + (" (the default)" if given is None else ""),
            hint=(f"write {j.spring_frame_key}: {{translations: {fix['translations']}, rotations: "
                  f"{fix['rotations']}}} (docs/robot_file.md, Spring frames)" if fix else
                  "give the springs of this joint in another frame")
            + ("; the revolute part's springs_R take spring_frame_R" if composite else "")))
    return free, out


def _joint(doc: Document, limb: FlatLimb, k: int) -> list[ModelIssue]:
    j = limb.joints[k]
    closing = k == len(limb.joints) - 1
    out = []
    if j.type == "U" and j.axis is not None and j.axis2 is not None:
        if abs(float(np.dot(j.axis, j.axis2))) > 0.5:
            out.append(doc.issue(j.path + (j.axis_keys[1],), "the two axes of a U joint must be "
                                 "perpendicular", expected=f"an axis other than ±{list(j.axis)}",
                                 got=repr(list(j.axis2))))
    out += _joint_limits(doc, j)
    if j.actuated and closing:
        out.append(doc.issue(j.path + ("actuated",), "the closing joint cannot be actuated",
                             expected="actuated: false on the last joint of a chain", got="true"))
    free, issues = _spring_frames(doc, limb, k)
    if issues:
        return out + issues
    for d in ("tx", "ty", "tz", "rx", "ry", "rz"):
        value = getattr(j.springs, d)
        if value is not None and d in free:
            axis = f" with axis {list(j.axis)}" if j.axis is not None else ""
            out.append(doc.issue(
                j.springs_path + (d,), f"{d} is free on a{'n' if j.type in 'RSU' else ''} "
                f"{j.type} joint{axis}: it cannot carry a spring",
                expected="springs only on the directions the joint does not free "
                f"(free: {', '.join(sorted(free))})",
                got=f"{d}: {doc.value(j.springs_path + (d,))!r}",
                hint="remove this spring; a free direction has no stiffness"))
    return out


def _along(xyz, axis) -> bool:
    """True when the offset ``xyz`` lies on the positive half of ``axis`` (or is zero)."""
    v = np.asarray(xyz, float)
    a = np.asarray(axis, float)
    return bool(np.linalg.norm(v - (v @ a) * a) <= 1e-12 * max(1.0, float(np.linalg.norm(v)))
                and v @ a >= 0.0)


def _telescopic(doc: Document, limb: FlatLimb, k: int) -> list[ModelIssue]:
    """A telescopic P joint sits between two elastic links (cylinder, rod) on its axis."""
    j = limb.joints[k]
    p = j.path + ("telescopic",)
    links = limb.links
    before = links[k - 1] if k >= 1 else None
    after = links[k] if k < len(links) else None
    out = []
    for link, what in ((before, "cylinder (the link before it)"), (after, "rod (the link after it)")):
        if link is None or link.spec.elastic is None:
            out.append(doc.issue(p, f"a telescopic P joint needs an elastic {what}",
                                 expected="elastic links on both sides of the joint",
                                 got="none" if link is None else f"rigid link {link.spec.name!r}",
                                 hint="remove telescopic: for a carriage on a rail"))
    axis_prev = euler_matrix("XYZ", j.origin.rpy) @ np.asarray(j.axis, float)
    if not (_along(j.origin.xyz, axis_prev) and np.linalg.norm(j.origin.xyz) > 0):
        out.append(doc.issue(j.path + ("origin",), "the cylinder of a telescopic P joint must "
                             "run along the joint axis: its origin is the cylinder's open end",
                             expected=f"origin.xyz a positive multiple of the axis "
                             f"{axis_prev.round(12).tolist()} (in the previous joint's frame)",
                             got=repr(list(j.origin.xyz))))
    nxt = limb.joints[k + 1] if k + 1 < len(limb.joints) else None
    if nxt is not None and not _along(nxt.origin.xyz, j.axis):
        out.append(doc.issue(nxt.path + ("origin",), f"the rod of telescopic joint {j.name!r} "
                             "must run along its axis", expected=f"origin.xyz a non-negative "
                             f"multiple of {list(j.axis)}", got=repr(list(nxt.origin.xyz))))
    return out


def _joint_limits(doc: Document, j: FlatJoint) -> list[ModelIssue]:
    """Joint limits: lower < upper per variable; a cone angle up to 180 deg; the initial value
    (the assembly branch) inside the limits."""
    out = []
    for k, (lo, hi) in enumerate(j.limits):
        where = j.path + ((j.limits_key, k) if len(j.limits) > 1 else (j.limits_key,))
        if not lo < hi:
            out.append(doc.issue(where, f"empty joint limits on joint {j.name!r}",
                                 expected="[lower, upper] with lower < upper",
                                 got=repr(doc.value(where))))
        elif len(j.initial) == len(j.limits) and not lo <= j.initial[k] <= hi:
            out.append(doc.issue(j.path + ("initial",), f"the initial value of joint {j.name!r} is "
                                 "outside its limits", expected=f"{lo:.6g} <= initial <= {hi:.6g} (SI)",
                                 got=repr(doc.value(j.path + ("initial",)))))
    if j.cone is not None and not j.cone <= np.pi + 1e-12:
        out.append(doc.issue(j.path + ("cone",), "a cone angle is at most 180 deg",
                             expected="0 < cone <= 180 deg", got=repr(doc.value(j.path + ("cone",)))))
    return out


def _y_axes(doc: Document, limb: FlatLimb) -> list[ModelIssue]:
    """An elastic link's y_axis (in its start joint's child frame) must not be parallel to the
    beam, which runs along the next joint's origin in that frame."""
    out = []
    items = limb.items
    for k, item in enumerate(items):
        if not isinstance(item, FlatLink) or item.spec.elastic is None or item.spec.elastic.y_axis is None:
            continue
        if k + 1 >= len(items) or not isinstance(items[k + 1], FlatJoint):
            continue
        d = np.asarray(items[k + 1].origin.xyz, float)
        y = np.asarray(item.spec.elastic.y_axis, float)
        ny, nd = np.linalg.norm(y), np.linalg.norm(d)
        if ny > 0 and nd > 0 and np.linalg.norm(np.cross(y, d)) < 1e-6 * ny * nd:
            out.append(doc.issue(item.path + ("elastic", "y_axis"), f"y_axis of link "
                                 f"{item.spec.name!r} is parallel to the beam", expected="a vector "
                                 f"not parallel to the beam direction {np.round(d / nd, 6).tolist()} "
                                 "(the next joint's origin, start joint's child frame)",
                                 got=repr(list(item.spec.elastic.y_axis)),
                                 hint="y_axis fixes the section's width direction across the beam"))
    return out


def _limb(doc: Document, spec: S.RobotFile, limb: FlatLimb) -> list[ModelIssue]:
    out = []
    chain_path = limb.path + ("chain",)
    for k, item in enumerate(spec.limbs[limb.path[1]].chain):
        want = "joint" if k % 2 == 0 else "link"
        got = "joint" if item.joint is not None else "link"
        if got != want:
            out.append(doc.issue(chain_path + (k,), f"chain[{k}] is a {got}; a chain alternates "
                                 "joint, link, joint, ..., joint", expected=f"a {want}",
                                 got=f"a {got}", hint="links sit between two joints"))
            return out
    chain = spec.limbs[limb.path[1]].chain
    if chain[-1].joint is None:
        out.append(doc.issue(chain_path + (len(chain) - 1,), "a chain must end with a joint "
                             "(the joint that closes the loop at the platform)",
                             expected="a joint as the last chain entry", got="a link"))
        return out
    joints = limb.joints
    last = joints[-1]
    if last.type == "P":
        out.append(doc.issue(last.path + ("type",), "a prismatic joint cannot close a loop",
                             expected="S, U, R, fixed or composite_S as the last joint",
                             got="P", hint="add a link and a closing joint after it"))
    seen: dict[str, tuple] = {}
    for j in joints:
        if j.name in seen:
            out.append(doc.issue(j.path + ("name",), f"duplicate joint name {j.name!r} in limb "
                                 f"{limb.name!r}", expected="unique joint names within a limb",
                                 got=f"{j.name!r} again", hint="composite_S also defines "
                                 "<name>_R"))
        seen.setdefault(j.name, j.path)
    out += _y_axes(doc, limb)
    lseen: set[str] = set()
    for link in limb.links:
        if link.spec.name in lseen:
            out.append(doc.issue(link.path + ("name",), f"duplicate link name "
                                 f"{link.spec.name!r} in limb {limb.name!r}",
                                 expected="unique link names within a limb",
                                 got=f"{link.spec.name!r} again"))
        lseen.add(link.spec.name)
        out += _link(doc, spec, link)
    for k, j in enumerate(joints):
        out += _joint(doc, limb, k)
        if getattr(j, "telescopic", None) is not None:
            out += _telescopic(doc, limb, k)
    if limb.frame_joint is not None and limb.frame_joint not in seen:
        out.append(doc.issue(limb.path + ("frame_joint",), f"unknown joint "
                             f"{limb.frame_joint!r}", expected="one of " + ", ".join(seen),
                             got=repr(limb.frame_joint)))
    return out


def _key_collisions(doc: Document, limbs: list[FlatLimb]) -> list[ModelIssue]:
    """Joint and link keys ``<limb>.<name>`` must be unique across limbs: limb ``a`` with joint
    ``R.S`` and limb ``a.R`` with joint ``S`` would both give ``a.R.S`` (reactions, sweep
    variables and bodies are keyed by it)."""
    out = []
    seen: dict[str, str] = {}
    for limb in limbs:
        for kind, items in (("joint", limb.joints), ("link", limb.links)):
            for item in items:
                name = item.name if kind == "joint" else item.spec.name
                key = f"{limb.name}.{name}"
                if key in seen and seen[key] != f"{limb.name}/{name}":
                    out.append(doc.issue(item.path + ("name",), f"{kind} key {key!r} collides with "
                                         f"another limb's", expected="unique <limb>.<name> keys",
                                         got=f"limb {limb.name!r} + {kind} {name!r} and {seen[key]}",
                                         hint="avoid '.' in limb and joint names"))
                seen.setdefault(key, f"{limb.name}/{name}")
    return out


def _limb_names(doc: Document, spec: S.RobotFile, limbs: list[FlatLimb]) -> list[ModelIssue]:
    out = []
    for i, ls in enumerate(spec.limbs):
        if (ls.name is None) == (ls.pattern is None):
            out.append(doc.issue(("limbs", i), "a limb has a name or a pattern",
                                 expected="exactly one of name, pattern",
                                 got="both" if ls.name else "neither"))
        if ls.pattern is not None and len(ls.pattern.names) != len(ls.pattern.rotate_z):
            out.append(doc.issue(("limbs", i, "pattern", "rotate_z"), "one rotation per name",
                                 expected=f"{len(ls.pattern.names)} angles (as many as names)",
                                 got=f"{len(ls.pattern.rotate_z)} angles"))
    seen: dict[str, int] = {}
    for limb in limbs:
        if limb.name in seen:
            out.append(doc.issue(limb.name_path, f"duplicate limb name {limb.name!r}",
                                 expected="unique limb names", got=f"{limb.name!r} again"))
        seen.setdefault(limb.name, limb.path[1])
    out += _key_collisions(doc, limbs)
    if len(limbs) < 2:
        out.append(doc.issue(("limbs",), "a parallel machine needs at least 2 limbs",
                             expected=">= 2 limbs", got=f"{len(limbs)} limb(s)"))
    return out


def pose_values(doc: Document, spec: S.RobotFile) -> tuple[dict, list[ModelIssue]]:
    """Independent coordinates as {name: (kind, lower, upper, home)} in SI, and issues."""
    out: list[ModelIssue] = []
    pose = spec.pose
    names = list(pose.position) + list(pose.angles)
    for k, n in enumerate(names):
        if n in names[:k]:
            part = ("position", k) if k < 3 else ("angles", k - 3)
            out.append(doc.issue(("pose",) + part, f"duplicate pose coordinate name {n!r}",
                                 expected="six distinct names", got=f"{n!r} twice"))
    values = {}
    for n, c in pose.independent.items():
        p = ("pose", "independent", n)
        if n not in names:
            out.append(doc.issue(p, f"unknown pose coordinate {n!r}",
                                 expected="one of " + ", ".join(names), got=repr(n),
                                 hint="independent coordinates are named in position/angles"))
            continue
        kind = "length" if n in pose.position else "angle"
        dim = U.LENGTH if kind == "length" else U.ANGLE
        parsed = []
        for sub, raw in ((("range", 0), c.range[0]), (("range", 1), c.range[1]),
                         (("home",), c.home)):
            try:
                parsed.append(U.to_si(raw, dim))
            except U.UnitError as err:
                out.append(doc.issue(p + sub, f"{n}: {err.message}", expected=err.expected,
                                     got=err.got, hint=err.hint))
                parsed.append(None)
        lo, hi, home = parsed
        if lo is not None and hi is not None and not lo < hi:
            out.append(doc.issue(p + ("range",), f"empty range for {n}",
                                 expected="[lower, upper] with lower < upper",
                                 got=repr(list(c.range))))
        elif None not in parsed and not lo <= home <= hi:
            out.append(doc.issue(p + ("home",), f"home of {n} outside its range",
                                 expected=f"{c.range[0]} <= home <= {c.range[1]}",
                                 got=repr(c.home)))
        values[n] = (kind, lo, hi, home)
    if len(pose.independent) == 0:
        out.append(doc.issue(("pose", "independent"), "no independent pose coordinate",
                             expected="at least one coordinate the user sets", got="{}"))
    return values, out


def _mobility(doc: Document, spec: S.RobotFile, limbs: list[FlatLimb]) -> list[ModelIssue]:
    unknowns = 0
    equations = 0
    parts = []
    for limb in limbs:
        joints = limb.joints
        if not joints or joints[-1].type not in CLOSURE_EQUATIONS:
            return []  # reported by the chain checks
        n = sum(_VARIABLES[j.type] for j in joints[:-1])
        e = CLOSURE_EQUATIONS[joints[-1].type]
        unknowns += n
        equations += e
        parts.append(f"{limb.name}: {n} joint variables, {joints[-1].type} closing "
                     f"{e} equations")
    names = list(spec.pose.position) + list(spec.pose.angles)
    dependent = [n for n in names if n not in spec.pose.independent]
    unknowns += len(dependent)
    if unknowns != equations:
        return [doc.issue(("limbs",), "mobility mismatch: the loop-closure problem is not "
                          "square", expected=f"joint variables + dependent pose coordinates "
                          f"== closure equations ({equations})",
                          got=f"{unknowns - len(dependent)} joint variables + {len(dependent)} "
                          f"dependent coordinates ({', '.join(dependent) or 'none'}) = "
                          f"{unknowns}; " + "; ".join(parts),
                          hint="too few unknowns: make a pose coordinate dependent or free a "
                          "joint; too many: make one independent" )]
    return []


def _reach(doc: Document, spec: S.RobotFile, limbs: list[FlatLimb], values: dict) -> list[ModelIssue]:
    """A cheap reachability bound at the home pose, for limbs without a prismatic joint and
    position coordinates that are all independent: the chain's length (the sum of its joint
    offsets) must be at least |first joint centre - platform origin| - |platform point|,
    whatever the platform orientation."""
    if any(n not in values for n in spec.pose.position):
        return []
    p_home = np.array([values[n][3] for n in spec.pose.position])
    out = []
    seen = set()
    for limb in limbs:
        joints = limb.joints
        if any(j.type == "P" for j in joints) or limb.path in seen:
            continue
        R0 = euler_matrix("XYZ", limb.mount.rpy)
        start = np.asarray(limb.mount.xyz) + R0 @ np.asarray(joints[0].origin.xyz)
        reach = sum(float(np.linalg.norm(j.origin.xyz)) for j in joints[1:])
        need = float(np.linalg.norm(p_home - start)) - float(np.linalg.norm(
            limb.platform_origin.xyz))
        if reach < need - 1e-9:
            out.append(doc.issue(limb.path + ("platform_origin",), f"limb {limb.name!r} cannot "
                                 "reach the platform at the home pose",
                                 expected=f"chain length >= {need:.6g} m (distance from its "
                                 "first joint to the platform point, any orientation)",
                                 got=f"chain length {reach:.6g} m",
                                 hint="check the joint origins, platform_origin and the home "
                                 "pose"))
            seen.add(limb.path)  # pattern copies: report the file's limb once
    return out


def check(doc: Document, spec: S.RobotFile, limbs: list[FlatLimb]) -> list[ModelIssue]:
    """Every semantic issue of the file (empty when it is consistent)."""
    out = _names(doc, spec) + _limb_names(doc, spec, limbs)
    done = set()
    for limb in limbs:
        if limb.path in done:  # pattern copies share their chain: check it once
            continue
        done.add(limb.path)
        out += _limb(doc, spec, limb)
    out += pose_values(doc, spec)[1]
    if not out:  # the count is meaningful only for an otherwise consistent file
        out += _mobility(doc, spec, limbs)
    if not out:
        out += _reach(doc, spec, limbs, pose_values(doc, spec)[0])
    out.sort(key=lambda i: (i.line or 0, i.column or 0))
    return out
