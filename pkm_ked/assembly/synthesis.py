"""Substructure synthesis: limb substructures coupled to the rigid platform.

Each limb is assembled on its own (:func:`assemble_limb`) in its *extended* dof space
``[platform (6) | limb dof]`` — beams, rigid links, the springs and rigid constraints of its
joints, including the closing joint that couples it to the platform — and the limbs are
then added into the global system (:func:`assemble`), platform dof first. A sweep can
therefore rebuild (or condense) one limb at a time onto its interface with the platform.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import SolverError
from ..model.inertia import overlap_inertia
from ..model.robot import DIRECTIONS, ElasticLink, RigidLink
from .bodies import beam_link_matrices, beam_link_weight, rigid_body_mass, rigid_body_weight
from .dofs import Body, rigid_map
from .joints import JointCoupling, couple

__all__ = ["ConstraintLabel", "LimbSubstructure", "Assembly", "assemble", "assemble_limb", "check_pose"]

_EYE3 = np.eye(3)


@dataclass(frozen=True)
class ConstraintLabel:
    """What row of the constraint matrix holds: the rigid direction ``direction`` of joint
    ``joint`` (``kind="joint"``), or the zero twist rate kx = 0 of a curvature-18 link at a
    joint that transmits no torque about the beam axis (``kind="curvature"``, ``body`` the
    link's key)."""

    joint: str
    direction: str
    kind: str = "joint"
    body: str | None = None


class _Triplets:
    """COO accumulator."""

    def __init__(self):
        self.rows: list[np.ndarray] = []
        self.cols: list[np.ndarray] = []
        self.vals: list[np.ndarray] = []

    def add(self, idx_r, idx_c, block):
        block = np.asarray(block, dtype=float)
        r, c = np.meshgrid(np.asarray(idx_r), np.asarray(idx_c), indexing="ij")
        self.rows.append(r.ravel())
        self.cols.append(c.ravel())
        self.vals.append(block.ravel())

    def add_batch(self, idx, blocks):
        """Blocks (b, k, k) at index sets idx (b, k)."""
        idx = np.asarray(idx)
        k = idx.shape[1]
        self.rows.append(np.repeat(idx, k, axis=1).ravel())
        self.cols.append(np.tile(idx, (1, k)).ravel())
        self.vals.append(np.asarray(blocks, dtype=float).ravel())

    def matrix(self, shape, index_map=None) -> sp.csr_matrix:
        if not self.rows:
            return sp.csr_matrix(shape)
        r = np.concatenate(self.rows)
        c = np.concatenate(self.cols)
        if index_map is not None:
            r, c = index_map(r), index_map(c)
        return sp.csr_matrix((np.concatenate(self.vals), (r, c)), shape=shape)


@dataclass(frozen=True)
class LimbSubstructure:
    """One limb's contribution, in its extended dof space ``[platform (6) | limb dof]``.

    ``first_dof``, ``n_dofs``: the limb's global dof range. ``K``, ``M`` (n_ext, n_ext)
    sparse; ``F_gravity_unit`` (n_ext, 3): the weight load per unit gravity component (the
    load is ``F_gravity_unit @ g``); ``C`` (m, n_ext): rigid constraints; ``labels``: what
    each row of C is. ``ext_to_global`` maps extended indices to global dof.
    """

    name: str
    first_dof: int
    n_dofs: int
    bodies: tuple[Body, ...]
    joints: tuple[JointCoupling, ...]
    K: sp.csr_matrix
    M: sp.csr_matrix
    F_gravity_unit: np.ndarray
    C: sp.csr_matrix
    labels: tuple[ConstraintLabel, ...]

    @property
    def ext_to_global(self) -> np.ndarray:
        return np.concatenate([np.arange(6), self.first_dof + np.arange(self.n_dofs)])

    @property
    def interface_dofs(self) -> np.ndarray:
        """Extended indices of the platform dof (the limb's interface): 0..5."""
        return np.arange(6)


@dataclass(frozen=True)
class Assembly:
    """The assembled robot at one pose (see :mod:`pkm_ked.assembly.dofs` for the dof order).

    ``K``, ``M`` (n, n) sparse CSR: stiffness (beams and joint springs) and consistent mass,
    base frame; ``C`` (m, n): rigid constraints C u = 0 (rows labelled by ``constraints``);
    ``F_gravity`` (n,): weight under ``robot.gravity``; ``F_gravity_unit`` (n, 3) per unit
    gravity component. ``bodies`` platform first; ``joints`` every joint, limb by limb.
    """

    robot: object
    pose: object
    n_dofs: int
    platform: Body
    bodies: tuple[Body, ...]
    joints: tuple[JointCoupling, ...]
    limbs: tuple[LimbSubstructure, ...]
    K: sp.csr_matrix
    M: sp.csr_matrix
    F_gravity_unit: np.ndarray
    C: sp.csr_matrix
    constraints: tuple[ConstraintLabel, ...]

    @property
    def F_gravity(self) -> np.ndarray:
        return self.F_gravity_unit @ np.asarray(self.robot.gravity, dtype=float)

    @property
    def p_ref(self) -> np.ndarray:
        """The platform reference point, base frame, m."""
        return self.platform.nodes[0]

    def body(self, key: str) -> Body:
        for b in self.bodies:
            if b.key == key:
                return b
        raise KeyError(f"no body {key!r}; bodies: {[b.key for b in self.bodies]}")

    def joint(self, key: str) -> JointCoupling:
        for j in self.joints:
            if j.key == key:
                return j
        raise KeyError(f"no joint {key!r}; joints: {[j.key for j in self.joints]}")

    def limb(self, name: str) -> LimbSubstructure:
        for limb in self.limbs:
            if limb.name == name:
                return limb
        raise KeyError(f"no limb {name!r}; limbs: {[l.name for l in self.limbs]}")

    def dof_labels(self) -> list[str]:
        """A name for every dof: ``"platform.dx"``, ``"limb1.body[3].rz"``, ``"...kx"``."""
        names6 = ("dx", "dy", "dz", "rx", "ry", "rz")
        out = list(f"platform.{n}" for n in names6)
        for b in self.bodies[1:]:
            per = ("u", "v", "w", "rx", "ry", "rz", "kx", "ky", "kz")[:b.node_dofs]
            out += [f"{b.key}[{i}].{n}" for i in range(b.n_nodes) for n in per]
        return out

    def body_of_dof(self, dof: int) -> Body:
        for b in self.bodies:
            if b.first_dof <= dof < b.first_dof + b.n_dofs:
                return b
        raise IndexError(dof)

    def gravity_load(self, gravity=None) -> np.ndarray:
        """Weight load vector (n,) for ``gravity`` (3,) m/s^2, base frame (default the robot's)."""
        g = self.robot.gravity if gravity is None else gravity
        return self.F_gravity_unit @ np.asarray(g, dtype=float)

    def platform_map(self, point=None) -> np.ndarray:
        """A (6, 6): the platform's displacement at ``point`` (base frame; default the
        reference point) is ``A @ u[:6]``."""
        if point is None:
            return np.eye(6)
        return rigid_map(point3(point), self.p_ref)

    def wrench_load(self, wrench, point=None) -> np.ndarray:
        """Load vector (n,) of a wrench [Fx, Fy, Fz, Mx, My, Mz] (N, N*m, base frame) on the
        platform at ``point`` (base frame, default the reference point)."""
        w = _vector6(wrench, "wrench")
        F = np.zeros(self.n_dofs)
        F[:6] = self.platform_map(point).T @ w
        return F

    def nodal_load(self, body_key: str, node: int, load) -> np.ndarray:
        """Load vector (n,) of a wrench (6,) (force N, moment N*m, base frame) at ``node`` of
        body ``body_key`` (the platform: node 0 is the reference point)."""
        b = self.body(body_key)
        F = np.zeros(self.n_dofs)
        F[b.node_dof(node)] = _vector6(load, "load")
        return F


def point3(point, name: str = "point") -> np.ndarray:
    """A point as 3 finite coordinates (m, base frame), else SolverError."""
    try:
        arr = np.asarray(point, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        arr = np.full(0, np.nan)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise SolverError(f"{name} must be 3 finite coordinates (m, base frame); got {point!r}")
    return arr


def _vector6(v, name) -> np.ndarray:
    from ..guards import real_vector

    return real_vector(v, 6, name, "[Fx, Fy, Fz, Mx, My, Mz], N and N*m, base frame")


def _limb_bodies(limb, limb_state, first_dof: int) -> list[Body]:
    bodies = []
    dof = first_dof
    for i, (link, ls) in enumerate(zip(limb.links, limb_state.links)):
        start = np.asarray(ls.p_base_start, float)
        end = np.asarray(ls.p_base_end, float)
        if isinstance(link, ElasticLink):
            n = link.n_elements
            s = np.linspace(0.0, 1.0, n + 1)[:, None]
            nodes = start[None, :] * (1.0 - s) + end[None, :] * s
            nd = 9 if link.element == "curvature-18" else 6
            b = Body(key=link.key, kind="elastic", first_dof=dof, nodes=nodes, node_dofs=nd,
                     limb=limb.name, link_index=i, element=link.element)
        elif isinstance(link, RigidLink):
            b = Body(key=link.key, kind="rigid", first_dof=dof, nodes=start[None, :],
                     limb=limb.name, link_index=i)
        else:  # pragma: no cover - the model has only these two
            raise SolverError(f"link {getattr(link, 'key', link)!r} is neither elastic nor rigid")
        bodies.append(b)
        dof += b.n_dofs
    return bodies


def _overlap(limb, link_index: int, link_state):
    """(mass, centre of mass (3,), inertia about it (3, 3)), base frame, of the inner part of
    a telescopic rod (link ``link_index`` after a telescopic joint; rigid overlap), or None.
    Its length is ``rod_length`` minus the rod's free length at the pose."""
    joint = limb.joints[link_index]
    if getattr(joint, "telescopic", None) is None:
        return None
    link = limb.links[link_index]
    m, c, I = overlap_inertia(link, joint.telescopic.rod_length - link_state.length)
    R = np.asarray(link_state.R_base_link, float)
    return float(m), np.asarray(link_state.p_base_start, float) + R @ c, R @ I @ R.T


def _free_rotation_spans(coupling: JointCoupling, axis: np.ndarray) -> bool:
    """True when the joint's free rotational directions span ``axis`` (no torque about it)."""
    free = coupling.free_mask[3:]
    if not free.any():
        return False
    A = coupling.R_base_spring_rot[:, free]
    return float(np.sum((A.T @ axis) ** 2)) >= 1.0 - 1e-9


def assemble_limb(robot, limb, limb_state, platform: Body, first_dof: int, *,
                  curvature_bc: bool = True) -> LimbSubstructure:
    """Assemble one limb (see the module docstring); ``first_dof``: its first global dof."""
    if len(limb_state.links) != len(limb.links) or len(limb_state.joints) != len(limb.joints):
        raise SolverError(f"limb {limb.name!r}: the pose has {len(limb_state.joints)} joints and "
                          f"{len(limb_state.links)} links, the robot {len(limb.joints)} and "
                          f"{len(limb.links)}")
    bodies = _limb_bodies(limb, limb_state, first_dof)
    n = sum(b.n_dofs for b in bodies)
    n_ext = 6 + n

    def to_ext(g):
        g = np.asarray(g)
        return np.where(g < 6, g, g - first_dof + 6)

    Kt, Mt = _Triplets(), _Triplets()
    Fg = np.zeros((n_ext, 3))
    # bodies: beams and rigid links
    for link, ls, b in zip(limb.links, limb_state.links, bodies):
        if b.kind == "elastic":
            K_e, M_e = beam_link_matrices(link, ls)
            nd = b.node_dofs
            idx = b.first_dof + nd * np.arange(link.n_elements)[:, None] + np.arange(2 * nd)[None, :]
            Kt.add_batch(idx, K_e)
            Mt.add_batch(idx, M_e)
            if link.material.rho > 0.0:
                ext = to_ext(idx).ravel()
                W = beam_link_weight(link, ls, _EYE3)          # (3, n_el, 2 nd)
                for c in range(3):
                    np.add.at(Fg[:, c], ext, W[c].ravel())
            overlap = _overlap(limb, b.link_index, ls)
            if overlap is not None:  # a telescopic rod's inner part: rigid, fixed at the gland
                m_o, com, I_c = overlap
                node = b.nodes[0]
                Mt.add(b.node_dof(0), b.node_dof(0), rigid_body_mass(m_o, com, I_c, node))
                if m_o:
                    idx = to_ext(b.node_dof(0))
                    for c in range(3):
                        Fg[idx, c] += rigid_body_weight(m_o, com, node, _EYE3[c])
        else:
            R = np.asarray(ls.R_base_link, float)
            node = b.nodes[0]
            com = node + R @ np.asarray(link.center_of_mass, float)
            I_c = R @ np.asarray(link.inertia, float) @ R.T
            if link.mass or np.any(I_c):
                Mt.add(b.node_dof(0), b.node_dof(0), rigid_body_mass(link.mass, com, I_c, node))
            if link.mass:
                idx = to_ext(b.node_dof(0))
                for c in range(3):
                    Fg[idx, c] += rigid_body_weight(link.mass, com, node, _EYE3[c])
    # joints
    joints: list[JointCoupling] = []
    C_rows: list[tuple[np.ndarray, np.ndarray]] = []
    labels: list[ConstraintLabel] = []
    last = len(limb.joints) - 1
    for k, (joint, js) in enumerate(zip(limb.joints, limb_state.joints)):
        parent = None if k == 0 else bodies[k - 1]
        child = platform if k == last else bodies[k]
        jc = couple(joint, js, limb.name, k, parent, child)
        Ks = jc.stiffness_matrix()
        if np.any(Ks):
            Kt.add(jc.cols, jc.cols, Ks)
        rows = np.full(6, -1)
        for d in np.flatnonzero(jc.rigid_mask):
            rows[d] = len(C_rows)
            C_rows.append((jc.cols, jc.G[d]))
            labels.append(ConstraintLabel(joint=jc.key, direction=DIRECTIONS[d]))
        jc = JointCoupling(**{**jc.__dict__, "constraint_rows": rows})
        joints.append(jc)
    # curvature-18: zero twist rate where the joint transmits no torque about the beam axis
    if curvature_bc:
        for b, ls in zip(bodies, limb_state.links):
            if b.node_dofs != 9:
                continue
            axis = np.asarray(ls.R_base_link, float)[:, 0]
            for jc, node in ((joints[b.link_index], 0), (joints[b.link_index + 1], -1)):
                if _free_rotation_spans(jc, axis):
                    C_rows.append((b.curvature_dof(node), axis))
                    labels.append(ConstraintLabel(joint=jc.key, direction="kx", kind="curvature",
                                                  body=b.key))
    # local (limb-relative) constraint row numbers; the assembly offsets them
    if C_rows:
        r = np.concatenate([np.full(len(c), i) for i, (c, _) in enumerate(C_rows)])
        c = to_ext(np.concatenate([c for c, _ in C_rows]))
        v = np.concatenate([g for _, g in C_rows])
        C = sp.csr_matrix((v, (r, c)), shape=(len(C_rows), n_ext))
    else:
        C = sp.csr_matrix((0, n_ext))
    return LimbSubstructure(name=limb.name, first_dof=first_dof, n_dofs=n, bodies=tuple(bodies),
                            joints=tuple(joints), K=Kt.matrix((n_ext, n_ext), to_ext),
                            M=Mt.matrix((n_ext, n_ext), to_ext), F_gravity_unit=Fg, C=C,
                            labels=tuple(labels))


def _platform(robot, pose) -> tuple[Body, np.ndarray, np.ndarray]:
    """The platform body, its 6x6 mass (platform + payloads at the reference point) and its
    weight per unit gravity component (6, 3)."""
    p_ref = np.asarray(pose.p_base_reference, float)
    R = np.asarray(pose.R_base_platform, float)
    o = np.asarray(pose.p_base_platform, float)
    body = Body(key="platform", kind="platform", first_dof=0, nodes=p_ref[None, :])
    M = np.zeros((6, 6))
    Fg = np.zeros((6, 3))
    parts = [(robot.platform.mass, robot.platform.center_of_mass, robot.platform.inertia)]
    parts += [(p.mass, p.center_of_mass, p.inertia) for p in robot.payloads]
    for mass, com_local, inertia in parts:
        com = o + R @ np.asarray(com_local, float)
        M += rigid_body_mass(mass, com, R @ np.asarray(inertia, float) @ R.T, p_ref)
        for c in range(3):
            Fg[:, c] += rigid_body_weight(mass, com, p_ref, _EYE3[c])
    return body, M, Fg


def check_pose(robot, pose) -> None:
    """SolverError unless ``pose`` is a Pose solved for ``robot``'s geometry, with a state for
    every limb (TypeError-like guard errors for other objects)."""
    from ..guards import require_pose

    require_pose(pose)
    fp = getattr(pose, "robot_fingerprint", "")
    if fp and fp != robot.geometry_fingerprint:
        raise SolverError(f"the pose was solved for another robot geometry (pose of "
                          f"{pose.robot_name!r}, fingerprint {fp}; robot {robot.name!r}, "
                          f"{robot.geometry_fingerprint}): its loops do not close for this robot; "
                          "solve the pose with this robot: robot.pose(**coords)")
    for limb in robot.limbs:
        try:
            pose.limb(limb.name)
        except KeyError:
            raise SolverError(f"the pose has no state for limb {limb.name!r}; was it solved for "
                              f"robot {robot.name!r}?") from None


def assemble(robot, pose, *, curvature_bc: bool = True) -> Assembly:
    """Assemble ``robot`` at ``pose`` (a :class:`pkm_ked.model.pose.Pose`): global K, M, weight
    loads, rigid constraints, dof map. ``curvature_bc``: impose kx = 0 on curvature-18 links
    at joints that transmit no torque about the beam axis (see :mod:`pkm_ked.elements.beam`).
    """
    check_pose(robot, pose)
    platform, M_p, Fg_p = _platform(robot, pose)
    limbs = []
    dof = 6
    for limb in robot.limbs:
        sub = assemble_limb(robot, limb, pose.limb(limb.name), platform, dof, curvature_bc=curvature_bc)
        limbs.append(sub)
        dof += sub.n_dofs
    n = dof
    Kt, Mt = _Triplets(), _Triplets()
    Mt.add(np.arange(6), np.arange(6), M_p)
    Fg = np.zeros((n, 3))
    Fg[:6] = Fg_p
    C_blocks = []
    labels: list[ConstraintLabel] = []
    joints: list[JointCoupling] = []
    row0 = 0
    for sub in limbs:
        g = sub.ext_to_global
        for acc, mat in ((Kt, sub.K), (Mt, sub.M)):
            coo = mat.tocoo()
            acc.rows.append(g[coo.row])
            acc.cols.append(g[coo.col])
            acc.vals.append(coo.data)
        Fg[g] += sub.F_gravity_unit
        coo = sub.C.tocoo()
        C_blocks.append(sp.csr_matrix((coo.data, (coo.row, g[coo.col])), shape=(sub.C.shape[0], n)))
        labels.extend(sub.labels)
        for jc in sub.joints:
            rows = np.where(jc.constraint_rows >= 0, jc.constraint_rows + row0, -1)
            joints.append(JointCoupling(**{**jc.__dict__, "constraint_rows": rows}))
        row0 += sub.C.shape[0]
    K = Kt.matrix((n, n))
    M = Mt.matrix((n, n))
    C = sp.vstack(C_blocks, format="csr") if C_blocks else sp.csr_matrix((0, n))
    if not (np.all(np.isfinite(K.data)) and np.all(np.isfinite(M.data)) and np.all(np.isfinite(Fg))):
        raise SolverError("the assembled stiffness, mass or weight is not finite; check the "
                          "robot's springs, sections and materials")
    bodies = (platform,) + tuple(b for sub in limbs for b in sub.bodies)
    return Assembly(robot=robot, pose=pose, n_dofs=n, platform=platform, bodies=bodies,
                    joints=tuple(joints), limbs=tuple(limbs), K=K, M=M, F_gravity_unit=Fg,
                    C=C, constraints=tuple(labels))

