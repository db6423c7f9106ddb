"""Build the robot file's ``serial_chain`` (inline or URDF) and ``dynamics.damping``.

URDF files are read with yourdfpy (``urdf:`` relative to the robot file): revolute and
continuous joints become R, prismatic P, fixed fixed; a link's ``<inertial>`` (origin and
inertia) is turned into the centre of mass and the inertia about it in the link frame. The
URDF's root link is the chain's root frame, placed by ``serial_chain.mount`` in the platform
frame; a root link with mass is a body fixed to the mount.

The chain's bodies at the rest joint values ``home`` also become payloads of the robot,
named ``serial.<body>`` (:attr:`SerialChain.payload_names`): statics, modes and sweeps see the
chain's weight and its locked inertia in the rest configuration. Every problem is a
:class:`pkm_ked.errors.ModelIssue` at the YAML node it comes from.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import ModelIssue
from ..model.robot import Origin, Payload
from ..model.serial_chain import Damping, SerialBody, SerialChain, SerialJoint, ToolPoint
from ..rotations import euler_from_matrix
from .. import units as U
from . import schema_serial as SS
from .yaml_io import Document

__all__ = ["build_serial_chain", "build_damping", "chain_payloads", "PAYLOAD_PREFIX"]

#: prefix of the payload names the chain's bodies get
PAYLOAD_PREFIX = "serial."
_URDF_TYPES = {"revolute": "R", "continuous": "R", "prismatic": "P", "fixed": "fixed"}


class _Bad(Exception):
    def __init__(self, path: tuple, message: str, expected=None, got=None, hint=None):
        super().__init__(message)
        self.path, self.message, self.expected, self.got, self.hint = path, message, expected, got, hint


def _origin_from_T(T: np.ndarray) -> Origin:
    T = np.asarray(T, dtype=float)
    return Origin(xyz=T[:3, 3].copy(), rpy=euler_from_matrix("XYZ", T[:3, :3]))


def _read_urdf(doc: Document, rel: str, where: tuple):
    """(bodies, joints, root link name) of a URDF file, as SerialBody / SerialJoint."""
    import yourdfpy

    base = Path(doc.file).parent if doc.file else Path.cwd()
    path = (base / rel).resolve()
    if not path.is_file():
        raise _Bad(where, f"URDF file not found: {path}", expected="a URDF file, relative to the "
                   "robot file", got=repr(rel))
    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False, load_collision_meshes=False)
    except Exception as err:  # yourdfpy/lxml raise many types for a malformed file
        raise _Bad(where, f"cannot read the URDF file {path.name}: {err}", expected="a valid URDF "
                   "file", got=repr(rel)) from None
    r = urdf.robot
    children = {j.child for j in r.joints}
    roots = [l.name for l in r.links if l.name not in children]
    if len(roots) != 1:
        raise _Bad(where, f"the URDF {path.name} has {len(roots)} root links {roots}",
                   expected="one root link (a tree)", got=repr(roots))
    bodies = []
    for link in r.links:
        m, c, I = 0.0, np.zeros(3), np.zeros((3, 3))
        if link.inertial is not None:
            m = float(link.inertial.mass or 0.0)
            To = np.eye(4) if link.inertial.origin is None else np.asarray(link.inertial.origin, float)
            Ic = np.zeros((3, 3)) if link.inertial.inertia is None else np.asarray(link.inertial.inertia, float)
            c, I = To[:3, 3].copy(), To[:3, :3] @ Ic @ To[:3, :3].T
        bodies.append(SerialBody(name=link.name, mass=m, center_of_mass=c, inertia=I))
    joints = []
    for j in r.joints:
        t = _URDF_TYPES.get(j.type)
        if t is None:
            raise _Bad(where, f"URDF {path.name}: joint {j.name!r} has type {j.type!r}",
                       expected="revolute, continuous, prismatic or fixed", got=repr(j.type))
        if j.mimic is not None:
            raise _Bad(where, f"URDF {path.name}: joint {j.name!r} mimics another joint",
                       expected="independent joints (the trajectory drives each)", got="mimic")
        axis = np.zeros(3)
        if t != "fixed":
            axis = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), float)
            axis = axis / np.linalg.norm(axis)
        T = np.eye(4) if j.origin is None else j.origin
        joints.append(SerialJoint(name=j.name, type=t, parent=j.parent, child=j.child,
                                  origin=_origin_from_T(T), axis=axis))
    return bodies, _topological(joints, roots[0], where), roots[0], str(path)


def _topological(joints: list, root: str, where: tuple) -> list:
    """Joints ordered so that each parent body is reached before its children."""
    out, known, rest = [], {root}, list(joints)
    while rest:
        ready = [j for j in rest if j.parent in known]
        if not ready:
            raise _Bad(where, "serial-chain joints do not form a tree from the mount",
                       expected="every parent is 'mount' or the child of an earlier joint",
                       got=repr([(j.name, j.parent) for j in rest]))
        for j in ready:
            out.append(j)
            known.add(j.child)
            rest.remove(j)
    return out


def _inline(spec: SS.SerialChainSpec):
    bodies = [SerialBody(name=b.name, mass=b.mass, center_of_mass=np.array(b.center_of_mass),
                         inertia=np.array(b.inertia, dtype=float)) for b in spec.bodies]
    names = [b.name for b in bodies]
    for k, n in enumerate(names):
        if names.index(n) != k:
            raise _Bad(("serial_chain", "bodies", k, "name"), f"duplicate body name {n!r}",
                       expected="unique body names", got=repr(n))
    joints, children = [], set()
    for k, j in enumerate(spec.joints):
        p = ("serial_chain", "joints", k)
        if j.child not in names:
            raise _Bad(p + ("child",), f"joint {j.name!r}: unknown child body {j.child!r}",
                       expected=f"one of {names}", got=repr(j.child))
        if j.parent != "mount" and j.parent not in names:
            raise _Bad(p + ("parent",), f"joint {j.name!r}: unknown parent {j.parent!r}",
                       expected=f"'mount' or one of {names}", got=repr(j.parent))
        if j.child in children:
            raise _Bad(p + ("child",), f"body {j.child!r} is the child of two joints",
                       expected="one parent joint per body", got=repr(j.child))
        children.add(j.child)
        if j.type != "fixed" and j.axis is None:
            raise _Bad(p, f"joint {j.name!r} ({j.type}) needs an axis", expected="axis: x, y, z "
                       "or 3 numbers", got="no axis")
        axis = np.zeros(3) if j.type == "fixed" else np.array(j.axis, dtype=float)
        joints.append(SerialJoint(name=j.name, type=j.type, parent=j.parent, child=j.child,
                                  origin=Origin(xyz=np.array(j.origin.xyz), rpy=np.array(j.origin.rpy)),
                                  axis=axis))
    for k, n in enumerate(names):
        if n not in children:
            raise _Bad(("serial_chain", "bodies", k, "name"), f"body {n!r} is no joint's child",
                       expected="each body the child of one joint (fixed to attach it rigidly)",
                       got=repr(n))
    return bodies, _topological(joints, "mount", ("serial_chain", "joints")), None


def _home(spec: SS.SerialChainSpec, joints: list) -> tuple[float, ...]:
    movable = [j for j in joints if j.type != "fixed"]
    names = [j.name for j in movable]
    for n in spec.home:
        if n not in names:
            raise _Bad(("serial_chain", "home", n), f"home: {n!r} is not a movable joint of the chain",
                       expected=f"one of {names}", got=repr(n))
    out = []
    for j in movable:
        v = spec.home.get(j.name, 0.0)
        try:
            out.append(U.to_si(v, U.ANGLE if j.type == "R" else U.LENGTH))
        except U.UnitError as err:
            raise _Bad(("serial_chain", "home", j.name), err.message, expected=err.expected,
                       got=err.got or repr(v), hint=err.hint) from None
    return tuple(out)


def chain_payloads(chain: SerialChain, q=None) -> tuple[Payload, ...]:
    """The chain's bodies as rigid payloads (platform frame) at joint values ``q`` (default
    the rest configuration ``chain.home``); massless bodies are skipped."""
    from ..serial.kinematics import body_frames_platform

    q = np.asarray(chain.home if q is None else q, dtype=float)
    out = []
    for b, (R, p) in zip(chain.bodies, body_frames_platform(chain, q)):
        if b.mass <= 0.0:
            continue
        out.append(Payload(name=PAYLOAD_PREFIX + b.name, mass=b.mass, center_of_mass=p + R @ b.center_of_mass,
                           inertia=R @ b.inertia @ R.T))
    return tuple(out)


def build_serial_chain(doc: Document, spec) -> tuple[SerialChain | None, tuple, list[ModelIssue]]:
    """(chain, its rest payloads, issues) of the file's ``serial_chain`` (None if absent)."""
    sc = spec.serial_chain
    if sc is None:
        return None, (), []
    try:
        if sc.urdf is not None:
            bodies, joints, root, urdf = _read_urdf(doc, sc.urdf, ("serial_chain", "urdf"))
        else:
            (bodies, joints, root), urdf = _inline(sc), None
        names = [b.name for b in bodies]
        t = sc.tool
        if t.body not in names:
            raise _Bad(("serial_chain", "tool", "body"), f"tool body {t.body!r} is not a body of the chain",
                       expected=f"one of {names}", got=repr(t.body))
        force = t.force if t.force is not None else (
            t.pressure * math.pi * t.diameter ** 2 / 4.0 if t.pressure is not None else 0.0)
        tool = ToolPoint(body=t.body, xyz=np.array(t.xyz), axis=np.array(t.axis), force=float(force))
        home = _home(sc, joints)
    except _Bad as b:
        return None, (), [doc.issue(b.path, b.message, expected=b.expected, got=b.got, hint=b.hint)]
    # bodies in joint order (the root body first), the order the recursion uses
    order = ([root] if root is not None else []) + [j.child for j in joints]
    by_name = {b.name: b for b in bodies}
    ordered = tuple(by_name[n] for n in order if n in by_name)
    mount = Origin(xyz=np.array(sc.mount.xyz), rpy=np.array(sc.mount.rpy))
    chain = SerialChain(mount=mount, joints=tuple(joints), bodies=ordered, tool=tool, home=home,
                        root_body=root, urdf=urdf)
    payloads = chain_payloads(chain)
    object.__setattr__(chain, "payload_names", tuple(p.name for p in payloads))
    return chain, payloads, []


def build_damping(spec) -> Damping | None:
    d = spec.dynamics.damping if spec.dynamics is not None else None
    if d is None:
        return None
    if d.rayleigh is not None:
        return Damping(kind="rayleigh", lambda1=d.rayleigh.lambda1, lambda2=d.rayleigh.lambda2)
    return Damping(kind="modal", ratios=tuple(d.modal.ratios))
