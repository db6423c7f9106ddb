"""An independent OpenSees model of a robot at a pose: the cross-check of pkm_ked's statics.

Built from :class:`pkm_ked.model.robot.Robot` and :class:`pkm_ked.model.pose.Pose` alone (no pkm_ked
assembly, element or solver code), with OpenSees' own elements and constraints:

* **Elastic links**: one OpenSees element per ``ElasticLink.sections`` entry, nodes evenly
  spaced from the link's start to its end; ``elasticBeamColumn`` (Euler-Bernoulli) or
  ``ElasticTimoshenkoBeam`` (shear area kappa*A), each with a ``Linear`` geometric
  transformation whose vecxz is the element z axis ``R_base_link[:, 2]`` (so OpenSees' local
  y is ``R_base_link[:, 1]``, the section's y axis). Self weight: ``eleLoad -beamUniform`` of
  rho*A*g in the element's local axes (OpenSees' fixed-end forces). OpenSees has no
  curvature-18 element: such links are refused unless ``curvature18="euler-bernoulli"``.
* **Joints**: a pair of coincident nodes, the base-side (parent) node and the platform-side
  (child) node. Spring directions: a ``zeroLength`` element with ``Elastic`` uniaxial
  materials and ``-orient`` from ``R_base_spring`` (x = column 0, yp = column 1), so its
  directions 1..6 are the spring frame's tx ty tz rx ry rz. Free directions: nothing. Rigid
  directions, exactly, with no penalty, where OpenSees allows it:

  - all six rigid: the two nodes are one node;
  - a block (translations or rotations) whose rigid directions span a set of base axes (all
    three, or single directions along base axes, or e.g. v and w when u is a base axis):
    ``equalDOF`` of those global dofs (which is frame independent for a whole block), or
    ``fix`` of them where the other side is the ground; where one side is a rigid body's
    slave node, the other side's rotations are tied to the body's master instead
    (``equalDOF``: a rigid body's rotation is uniform), since OpenSees 3.7's Transformation
    handler takes no constraint chains (and its Lagrange handler rejects partial equalDOF).
    Its translations can be tied so only where the master is at the joint centre: OpenSees'
    ``rigidLink bar`` sets u_slave = u_master, without the theta_master x r of a rigid body.

  Any other rigid set (a partial block in a rotated frame; the translations between an elastic
  link and a rigid body at a point other than its master) falls back to a penalty spring of
  ``penalty_ratio`` times the model's largest stiffness of that kind; the result says which
  directions were penalized (``FEResult.penalized``) and is then not ``exact``.
* **Rigid bodies** (the platform, rigid links, the ground), joined into clusters by
  all-rigid joints: a cluster containing the ground has all its nodes fixed; any other has a
  master node (the platform's at its reference point, a rigid link's at its start joint)
  with ``rigidLink beam`` to each of its nodes. Platform and payload weights and the
  external wrench are nodal loads at the platform master (with the moment of their offset),
  a rigid link's weight a nodal load at its master.

Linear static analysis: ``UmfPack``, ``RCM``, ``Transformation``, ``Linear``,
``LoadControl 1``.

**Reactions**, in pkm_ked's convention (force and moment that the joint's base-side body
exerts on its platform-side body, at the joint centre, base frame), are recovered from the
elements on one side of the joint: if the child body is an elastic link, the resisting force
of its first element at the joint node (what the joint pushes into it); else if the parent is
an elastic link, minus that of its last element; else, for a joint with springs only, minus
the zeroLength element's force on the child node; else from the equilibrium of the rigid
link next to it (chain propagation from an already known reaction of the same limb). For
joints with both a spring and an element recovery, the two are compared
(``FEResult.reaction_consistency``, relative; a check on OpenSees' solution).
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
from dataclasses import dataclass, field

import numpy as np

__all__ = ["import_opensees", "FEReaction", "FEResult", "solve_opensees", "solve_reference", "DIRECTIONS"]

DIRECTIONS = ("tx", "ty", "tz", "rx", "ry", "rz")

_OPS = None


def import_opensees():
    """Import ``openseespy.opensees``, preloading the wheel's own BLAS first.

    The Linux wheel (package ``openseespylinux``) ships ``lib/libblas.so.3`` but its LAPACK
    does not find it; loading it globally before the import fixes that. The package is
    located at run time (no hard-coded path)."""
    global _OPS
    if _OPS is not None:
        return _OPS
    spec = importlib.util.find_spec("openseespylinux")
    if spec is not None and spec.submodule_search_locations:
        blas = os.path.join(list(spec.submodule_search_locations)[0], "lib", "libblas.so.3")
        if os.path.exists(blas):
            ctypes.CDLL(blas, mode=ctypes.RTLD_GLOBAL)
    import openseespy.opensees as ops  # noqa: PLC0415

    _OPS = ops
    return ops


@dataclass(frozen=True)
class FEReaction:
    """Force (N) and moment (N m) that the joint's base-side body exerts on its platform-side
    body, at the joint centre, base frame. ``method``: how it was recovered (see module doc)."""

    force: np.ndarray
    moment: np.ndarray
    method: str

    @property
    def wrench(self) -> np.ndarray:
        return np.concatenate([self.force, self.moment])


@dataclass
class FEResult:
    """The OpenSees solution. Vectors in the base frame, SI."""

    #: dx dy dz rx ry rz of the platform reference point
    platform_displacement: np.ndarray
    reactions: dict[str, FEReaction]
    #: joint key -> (parent node displacement (6,), child node displacement (6,))
    joint_displacements: dict[str, tuple[np.ndarray, np.ndarray]]
    #: joint key -> directions modelled by penalty springs (empty: all rigid ones exact)
    penalized: dict[str, tuple[str, ...]]
    constraints: str
    #: max over joints of |spring recovery - element recovery| / max |reaction component|
    reaction_consistency: float
    #: |sum of closing-joint reactions on the platform + platform loads| / max load, force and moment
    platform_equilibrium: float
    n_nodes: int
    n_elements: int
    notes: list[str] = field(default_factory=list)

    @property
    def exact(self) -> bool:
        return not any(self.penalized.values())


def _skew_cross(a, b):
    return np.cross(np.asarray(a, float), np.asarray(b, float))


class _UnionFind:
    def __init__(self):
        self.parent = {}

    def add(self, x):
        self.parent.setdefault(x, x)

    def find(self, x):
        self.add(x)
        while self.parent[x] != x:
            self.parent[x] = self.parent[self.parent[x]]
            x = self.parent[x]
        return x

    def union(self, a, b):
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            # keep "ground" / "platform" as the representative when present
            if rb in ("ground", "platform"):
                ra, rb = rb, ra
            self.parent[rb] = ra


def _gravity_vector(robot, gravity) -> np.ndarray:
    if gravity is True:
        return np.asarray(robot.gravity, float)
    if gravity is False or gravity is None:
        return np.zeros(3)
    g = np.asarray(gravity, float)
    if g.shape != (3,):
        raise ValueError(f"gravity must be True, False or a (3,) vector, got shape {g.shape}")
    return g


def solve_opensees(robot, pose, *, gravity=True, wrench=None, point=None,
                   penalty_ratio: float = 1e7, curvature18: str = "error",
                   constraints: str | None = None, force_penalty: bool = False) -> FEResult:
    """Build and solve the OpenSees model of ``robot`` at ``pose``.

    ``gravity``: True (the robot's), False, or a (3,) acceleration vector, base frame.
    ``wrench``: (6,) force and moment applied to the platform at ``point`` (base frame;
    default the platform reference point), base frame. ``penalty_ratio``: stiffness ratio
    of the penalty springs used where no exact constraint exists (see module doc).
    ``curvature18``: "error" or "euler-bernoulli" (model such links with EB elements).
    ``constraints``: the constraint handler (default "Transformation").
    ``force_penalty``: model every partial rigid block (not all three translations or
    rotations) with penalty springs, even where an exact coupling exists (to test the two
    against each other).
    """
    from pkm_ked.model.robot import ElasticLink, RigidLink  # model only: no pkm_ked algorithms

    ops = import_opensees()
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)

    g = _gravity_vector(robot, gravity)
    notes: list[str] = []

    # ---------------------------------------------------------------- nodes and bodies
    coords: dict[int, np.ndarray] = {}
    counter = {"node": 0, "ele": 0, "mat": 0, "transf": 0}

    def new_node(p) -> int:
        counter["node"] += 1
        tag = counter["node"]
        p = np.asarray(p, float)
        ops.node(tag, *map(float, p))
        coords[tag] = p
        return tag

    def new_tag(kind: str) -> int:
        counter[kind] += 1
        return counter[kind]

    # joint record: key -> dict(limb index, k, parent body, child body, P node, C node, state)
    joints: dict[str, dict] = {}
    body_nodes: dict[object, list[int]] = {}
    rigid_bodies: set = {"ground", "platform"}
    uf = _UnionFind()
    uf.add("ground")
    uf.add("platform")

    for li, limb in enumerate(robot.limbs):
        limb_state = pose.limb(limb.name)
        n_j = len(limb.joints)
        if len(limb.links) != n_j - 1:
            raise ValueError(f"limb {limb.name}: {len(limb.links)} links for {n_j} joints")
        for k, link in enumerate(limb.links):
            body = (li, k)
            if isinstance(link, RigidLink):
                rigid_bodies.add(body)
                uf.add(body)
            elif not isinstance(link, ElasticLink):
                raise TypeError(f"unknown link type {type(link).__name__}")
        for k, joint in enumerate(limb.joints):
            js = pose.joint(joint.key)
            parent = "ground" if k == 0 else (li, k - 1)
            child = "platform" if k == n_j - 1 else (li, k)
            status = tuple(joint.springs.status)
            all_rigid = all(s == "rigid" for s in status)
            P = new_node(js.p_base)
            C = P if all_rigid else new_node(js.p_base)
            joints[joint.key] = dict(li=li, k=k, joint=joint, state=js, parent=parent,
                                     child=child, P=P, C=C, all_rigid=all_rigid)
            body_nodes.setdefault(parent, []).append(P)
            body_nodes.setdefault(child, []).append(C)
            if all_rigid and parent in rigid_bodies and child in rigid_bodies:
                uf.union(parent, child)
        del limb_state

    # every node belongs to at most one rigid cluster; nodes shared by two rigid bodies
    # (all-rigid joints) were united above
    node_cluster: dict[int, object] = {}
    for body, nodes in body_nodes.items():
        if body in rigid_bodies:
            root = uf.find(body)
            for n in nodes:
                if n in node_cluster and node_cluster[n] != root:
                    raise RuntimeError("node attached to two rigid clusters")  # pragma: no cover
                node_cluster[n] = root

    cluster_members: dict[object, list] = {}
    for body in rigid_bodies:
        cluster_members.setdefault(uf.find(body), []).append(body)
    grounded = uf.find("ground")

    # constraint bookkeeping (to choose the handler)
    mp_constrained: dict[int, int] = {}
    mp_retained: set[int] = set()
    sp_fixed: dict[int, set[int]] = {}  # node -> fixed dofs (1-based)

    slave_master: dict[int, int] = {}

    def rigid_link(master: int, slave: int):
        ops.rigidLink("beam", master, slave)
        mp_constrained[slave] = mp_constrained.get(slave, 0) + 1
        mp_retained.add(master)
        slave_master[slave] = master

    def constrained(n: int) -> bool:
        return n in mp_constrained or n in sp_fixed

    def couple(P: int, C: int, block: int, axes: np.ndarray) -> bool:
        """Tie the relative motion of P and C along ``axes`` (3 x m, unit columns in the base
        frame; block 0 translations, 3 rotations) exactly, without constraint chains
        (OpenSees 3.7's Transformation handler accepts no constrained node that is retained
        or constrained elsewhere; its Lagrange handler rejects partial equalDOF). Returns
        False when no exact option exists."""
        m = axes.shape[1]
        if m == 3:
            gdofs = [0, 1, 2]
        else:
            # the rigid subspace must be spanned by global axes
            Q, _ = np.linalg.qr(axes)
            diag = np.einsum("ij,ij->i", Q, Q)
            if not np.all((np.abs(diag) < 1e-12) | (np.abs(diag - 1.0) < 1e-12)):
                return False
            gdofs = [k for k in range(3) if diag[k] > 0.5]
            if len(gdofs) != m:
                return False
        dofs = [block + k + 1 for k in gdofs]
        grounded_P, grounded_C = len(sp_fixed.get(P, ())) == 6, len(sp_fixed.get(C, ())) == 6
        if grounded_P and grounded_C:
            return True
        for fixed_node, other, grounded in ((P, C, grounded_P), (C, P, grounded_C)):
            if grounded:
                if other in mp_constrained or other in mp_retained:
                    return False
                todo = [d for d in dofs if d not in sp_fixed.get(other, set())]
                if todo:
                    ops.fix(other, *[1 if d in todo else 0 for d in range(1, 7)])
                    sp_fixed.setdefault(other, set()).update(todo)
                return True
        for keep, tie in ((P, C), (C, P)):
            if not constrained(keep) and not constrained(tie) and tie not in mp_retained:
                ops.equalDOF(keep, tie, *dofs)
                mp_constrained[tie] = 1
                mp_retained.add(keep)
                return True
        # one side is a rigid body's slave: tie the other side to that body's master
        for slave, other in ((C, P), (P, C)):
            M = slave_master.get(slave)
            if M is None or constrained(other) or other in mp_retained:
                continue
            if block == 0 and np.linalg.norm(coords[other] - coords[M]) > 1e-12:
                # the body's translation at the point is u_M + theta_M x r: no OpenSees
                # constraint gives that for the translations alone (rigidLink bar ties
                # u_other = u_M, which ignores theta_M)
                return False
            ops.equalDOF(M, other, *dofs)  # rotations of a rigid body are uniform
            mp_constrained[other] = 1
            return True
        return False

    masters: dict[object, int] = {}
    platform_root = uf.find("platform")
    for root, members in cluster_members.items():
        nodes = sorted({n for n, r in node_cluster.items() if r == root})
        if root == grounded:
            for n in nodes:
                ops.fix(n, 1, 1, 1, 1, 1, 1)
                sp_fixed[n] = {1, 2, 3, 4, 5, 6}
            if "platform" in members:
                notes.append("the platform is grounded by all-rigid joints")
            continue
        if root == platform_root:
            p_master = np.asarray(pose.p_base_reference, float)
        else:
            first = sorted((m for m in members if isinstance(m, tuple)))[0]
            p_master = np.asarray(pose.limb(robot.limbs[first[0]].name).links[first[1]].p_base_start, float)
        M = new_node(p_master)
        masters[root] = M
        for n in nodes:
            rigid_link(M, n)

    # ---------------------------------------------------------------- elastic links
    link_elements: dict[tuple[int, int], list[tuple[int, int, int]]] = {}  # (ele, node i, node j)
    arms: dict[str, int] = {}  # joint key -> end node of the link before it, where not its centre
    link_weights: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}  # (W, point)
    beam_k_t, beam_k_r = [], []
    for li, limb in enumerate(robot.limbs):
        limb_state = pose.limb(limb.name)
        for k, link in enumerate(limb.links):
            if not isinstance(link, ElasticLink):
                continue
            ls = limb_state.links[k]
            start = joints[limb.joints[k].key]["C"]
            end = joints[limb.joints[k + 1].key]["P"]
            p0 = np.asarray(ls.p_base_start, float)
            p1 = np.asarray(ls.p_base_end, float)
            if np.linalg.norm(coords[start] - p0) > 1e-9:
                raise ValueError(f"link {link.key}: its start is not its joint's centre")
            if np.linalg.norm(coords[end] - p1) > 1e-9:
                # the link ends short of the next joint's centre (a P joint's stroke): a rigid
                # arm from the link's end node to the joint's parent-side node
                joint_node = end
                end = new_node(p1)
                arms[limb.joints[k + 1].key] = end
                if len(sp_fixed.get(joint_node, ())) == 6:
                    ops.fix(end, 1, 1, 1, 1, 1, 1)
                    sp_fixed[end] = {1, 2, 3, 4, 5, 6}
                elif joint_node in slave_master:
                    rigid_link(slave_master[joint_node], end)
                elif not constrained(joint_node) and joint_node not in mp_retained:
                    rigid_link(end, joint_node)
                else:
                    raise NotImplementedError(f"link {link.key}: no chain-free rigid arm to its end joint")
            R = np.asarray(ls.R_base_link, float)
            xdir = (p1 - p0) / np.linalg.norm(p1 - p0)
            if np.linalg.norm(R[:, 0] - xdir) > 1e-9:
                raise ValueError(f"link {link.key}: R_base_link x is not along the beam")
            kind = link.element
            if kind == "curvature-18":
                if curvature18 != "euler-bernoulli":
                    raise NotImplementedError(
                        f"link {link.key}: OpenSees has no curvature-18 element "
                        "(pass curvature18='euler-bernoulli' to model it with EB elements)")
                notes.append(f"{link.key}: curvature-18 modelled with elasticBeamColumn (EB)")
                kind = "euler-bernoulli"
            transf = new_tag("transf")
            ops.geomTransf("Linear", transf, *map(float, R[:, 2]))
            n_e = len(link.sections)
            nodes = [start] + [new_node(p0 + (p1 - p0) * (e / n_e)) for e in range(1, n_e)] + [end]
            mat = link.material
            E, G, rho = float(mat.E), float(mat.G), float(mat.rho)
            self_weight = bool(getattr(link, "self_weight", True))
            Le = np.linalg.norm(p1 - p0) / n_e
            elems = []
            W_total = np.zeros(3)
            W_moment_point = np.zeros(3)
            for e, sec in enumerate(link.sections):
                tag = new_tag("ele")
                if kind == "euler-bernoulli":
                    ops.element("elasticBeamColumn", tag, nodes[e], nodes[e + 1],
                                sec.A, E, G, sec.J, sec.Iy, sec.Iz, transf)
                elif kind == "timoshenko":
                    ops.element("ElasticTimoshenkoBeam", tag, nodes[e], nodes[e + 1],
                                E, G, sec.A, sec.J, sec.Iy, sec.Iz,
                                sec.shear_factor_y * sec.A, sec.shear_factor_z * sec.A, transf)
                else:
                    raise NotImplementedError(f"link {link.key}: element kind {kind!r}")
                elems.append((tag, nodes[e], nodes[e + 1]))
                beam_k_t.append(E * sec.A / Le)
                beam_k_r.append(E * max(sec.Iy, sec.Iz) / Le)
                if self_weight:
                    w = rho * sec.A * g  # N/m, base frame
                    W = w * Le
                    W_total += W
                    W_moment_point += np.cross(p0 + (p1 - p0) * ((e + 0.5) / n_e), W)
            link_elements[(li, k)] = elems
            link_weights[(li, k)] = (W_total, W_moment_point)  # force and its moment about 0

    # ---------------------------------------------------------------- joint springs
    spring_k_t = [float(s) for j in joints.values() for d, s in enumerate(j["joint"].springs.stiffness)
                  if j["joint"].springs.status[d] == "spring" and d < 3]
    spring_k_r = [float(s) for j in joints.values() for d, s in enumerate(j["joint"].springs.stiffness)
                  if j["joint"].springs.status[d] == "spring" and d >= 3]
    k_ref_t = max(spring_k_t + beam_k_t + [1.0])
    k_ref_r = max(spring_k_r + beam_k_r + [1.0])

    zero_length: dict[str, int] = {}
    penalized: dict[str, tuple[str, ...]] = {}
    for key, jr in joints.items():
        if jr["all_rigid"]:
            penalized[key] = ()
            continue
        joint, js = jr["joint"], jr["state"]
        P, C = jr["P"], jr["C"]
        Rs = np.asarray(js.R_base_spring, float)
        status = joint.springs.status
        kvals = np.asarray(joint.springs.stiffness, float)
        rigid = [s == "rigid" for s in status]
        mats, dirs, pen = [], [], []
        for d in range(6):
            if status[d] == "spring":
                m = new_tag("mat")
                ops.uniaxialMaterial("Elastic", m, float(kvals[d]))
                mats.append(m)
                dirs.append(d + 1)
        # exact rigid couplings, block by block (translations, rotations); see _couple
        for block in (0, 3):
            rb = rigid[block:block + 3]
            if not any(rb):
                continue
            local = [block + i for i in range(3) if rb[i]]
            if not force_penalty or all(rb):
                if couple(P, C, block, Rs[:, [d - block for d in local]]):
                    continue
            # no exact option: penalty springs
            for d in local:
                m = new_tag("mat")
                kp = penalty_ratio * (k_ref_t if d < 3 else k_ref_r)
                ops.uniaxialMaterial("Elastic", m, kp)
                mats.append(m)
                dirs.append(d + 1)
                pen.append(DIRECTIONS[d])
        penalized[key] = tuple(pen)
        if mats:
            tag = new_tag("ele")
            ops.element("zeroLength", tag, P, C, "-mat", *mats, "-dir", *dirs,
                        "-orient", *map(float, Rs[:, 0]), *map(float, Rs[:, 1]))
            zero_length[key] = tag

    # ---------------------------------------------------------------- loads
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    platform_load = np.zeros(6)  # about the reference point
    p_ref = np.asarray(pose.p_base_reference, float)
    R_bp = np.asarray(pose.R_base_platform, float)
    p_bp = np.asarray(pose.p_base_platform, float)
    if np.any(g != 0.0):
        pf = robot.platform
        bodies = [(pf.mass, pf.center_of_mass)] + [(pl.mass, pl.center_of_mass) for pl in robot.payloads]
        for mass, com in bodies:
            c = p_bp + R_bp @ np.asarray(com, float)
            F = float(mass) * g
            platform_load[:3] += F
            platform_load[3:] += np.cross(c - p_ref, F)
    if wrench is not None:
        wr = np.asarray(wrench, float).reshape(6)
        q = p_ref if point is None else np.asarray(point, float)
        platform_load[:3] += wr[:3]
        platform_load[3:] += wr[3:] + np.cross(q - p_ref, wr[:3])
    if platform_root in masters:
        ops.load(masters[platform_root], *map(float, platform_load))

    rigid_link_weights: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
    for li, limb in enumerate(robot.limbs):
        limb_state = pose.limb(limb.name)
        for k, link in enumerate(limb.links):
            if isinstance(link, RigidLink):
                ls = limb_state.links[k]
                c = np.asarray(ls.p_base_start, float) + np.asarray(ls.R_base_link, float) @ np.asarray(link.center_of_mass, float)
                W = float(link.mass) * g
                rigid_link_weights[(li, k)] = (W, np.cross(c, W))
                root = uf.find((li, k))
                if root in masters and np.any(W != 0.0):
                    Mn = masters[root]
                    ops.load(Mn, *map(float, W), *map(float, np.cross(c - coords[Mn], W)))
            elif np.any(g != 0.0) and getattr(link, "self_weight", True):
                for tag, ni, nj in link_elements[(li, k)]:
                    e_index = [t for t, _, _ in link_elements[(li, k)]].index(tag)
                    sec = link.sections[e_index]
                    R = np.asarray(limb_state.links[k].R_base_link, float)
                    w_local = R.T @ (float(link.material.rho) * sec.A * g)
                    ops.eleLoad("-ele", tag, "-type", "-beamUniform",
                                float(w_local[1]), float(w_local[2]), float(w_local[0]))

    # ---------------------------------------------------------------- analysis
    if constraints is None:
        constraints = "Transformation"
    ops.system("UmfPack")
    ops.numberer("RCM")
    ops.constraints(constraints)
    ops.algorithm("Linear")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    ok = ops.analyze(1)
    if ok != 0:
        raise RuntimeError(f"OpenSees analysis failed (code {ok})")

    def disp(n) -> np.ndarray:
        return np.array(ops.nodeDisp(n), float)

    if platform_root in masters:
        u_platform = disp(masters[platform_root])
    else:
        u_platform = np.zeros(6)

    # ---------------------------------------------------------------- reactions
    def ele_force(tag) -> np.ndarray:
        return np.array(ops.eleResponse(tag, "force"), float)

    reactions: dict[str, FEReaction] = {}
    consistency = 0.0
    for key, jr in joints.items():
        li, k = jr["li"], jr["k"]
        P, C = jr["P"], jr["C"]
        candidates = []
        if jr["child"] in link_elements:
            tag, ni, _ = link_elements[jr["child"]][0]
            assert ni == C
            candidates.append(("element", ele_force(tag)[:6]))
        if jr["parent"] in link_elements:
            tag, _, nj = link_elements[jr["parent"]][-1]
            assert nj == arms.get(key, P)
            w_end = -ele_force(tag)[6:]
            # move it from the link's end node to the joint centre (across the rigid arm)
            w_end[3:] += np.cross(coords[nj] - coords[P], w_end[:3])
            candidates.append(("element", w_end))
        rigid_dirs = {DIRECTIONS[d] for d, s in enumerate(jr["joint"].springs.status) if s == "rigid"}
        if key in zero_length and rigid_dirs <= set(penalized[key]):
            candidates.append(("spring", -ele_force(zero_length[key])[6:]))
        if not candidates:
            continue
        method, w = candidates[0]
        scale = max(np.max(np.abs(w)), 1e-300)
        for _, w2 in candidates[1:]:
            consistency = max(consistency, float(np.max(np.abs(w2 - w)) / scale))
        reactions[key] = FEReaction(force=w[:3].copy(), moment=w[3:].copy(), method=method)

    # chain propagation through rigid links for the rest
    def link_load(li, k):
        """(force, moment about the base origin) of the gravity load on link k of limb li."""
        if (li, k) in rigid_link_weights:
            return rigid_link_weights[(li, k)]
        return link_weights.get((li, k), (np.zeros(3), np.zeros(3)))

    changed = True
    while changed:
        changed = False
        for li, limb in enumerate(robot.limbs):
            keys = [j.key for j in limb.joints]
            for k, key in enumerate(keys):
                if key in reactions:
                    continue
                p_k = coords[joints[key]["P"]]
                if k + 1 < len(keys) and keys[k + 1] in reactions:
                    # link k between joint k and k+1: f_k = f_{k+1} - W
                    nxt = reactions[keys[k + 1]]
                    W, MW0 = link_load(li, k)
                    p_n = coords[joints[keys[k + 1]]["P"]]
                    f = nxt.force - W
                    m = nxt.moment + np.cross(p_n - p_k, nxt.force) - (MW0 - np.cross(p_k, W))
                elif k > 0 and keys[k - 1] in reactions:
                    prv = reactions[keys[k - 1]]
                    W, MW0 = link_load(li, k - 1)
                    p_p = coords[joints[keys[k - 1]]["P"]]
                    f = prv.force + W
                    m = prv.moment + np.cross(p_p - p_k, prv.force) + (MW0 - np.cross(p_k, W))
                else:
                    continue
                reactions[key] = FEReaction(force=f, moment=m, method="chain")
                changed = True

    missing = [k for k in joints if k not in reactions]
    if missing:
        notes.append(f"reactions not recovered: {missing}")

    # platform equilibrium: closing-joint reactions act on the platform
    total = platform_load.copy()
    for limb in robot.limbs:
        key = limb.joints[-1].key
        if key in reactions:
            r = reactions[key]
            p = coords[joints[key]["C"]]
            total[:3] += r.force
            total[3:] += r.moment + np.cross(p - p_ref, r.force)
    load_scale = max(np.max(np.abs(platform_load)), 1e-300)
    eq = float(np.max(np.abs(total)) / load_scale) if np.any(platform_load) else float(np.max(np.abs(total)))

    joint_disp = {key: (disp(jr["P"]), disp(jr["C"])) for key, jr in joints.items()}
    return FEResult(
        platform_displacement=u_platform,
        reactions=reactions,
        joint_displacements=joint_disp,
        penalized=penalized,
        constraints=constraints,
        reaction_consistency=consistency,
        platform_equilibrium=eq,
        n_nodes=counter["node"],
        n_elements=counter["ele"],
        notes=notes,
    )


def solve_reference(robot, pose, *, ratios=(1e4, 1e5), **kwargs) -> FEResult:
    """:func:`solve_opensees`, exact where possible; where penalty springs were needed, the
    Richardson extrapolation of two solves at penalty ratios ``ratios`` (r2 = 10 r1): the
    penalty error is c / ratio to first order (checked: it falls tenfold per decade until
    round-off sets in near 1e6..1e7 for the bundled robots), so x = x2 + (x2 - x1) / 9.
    ``notes`` then carries the size of the correction relative to the result."""
    first = solve_opensees(robot, pose, penalty_ratio=ratios[1], **kwargs)
    if first.exact:
        return first
    r1, r2 = ratios
    if abs(r2 / r1 - 10.0) > 1e-12:
        raise ValueError("ratios must be (r, 10 r)")
    lo = solve_opensees(robot, pose, penalty_ratio=r1, **kwargs)
    hi = solve_opensees(robot, pose, penalty_ratio=r2, **kwargs)

    def extrapolate(a, b):
        return b + (b - a) / 9.0

    u = extrapolate(lo.platform_displacement, hi.platform_displacement)
    reactions = {}
    for key, rh in hi.reactions.items():
        rl = lo.reactions[key]
        reactions[key] = FEReaction(force=extrapolate(rl.force, rh.force),
                                    moment=extrapolate(rl.moment, rh.moment), method=rh.method)
    corr = float(np.max(np.abs(u - hi.platform_displacement)) / max(np.max(np.abs(u)), 1e-300))
    hi.notes.append(f"penalty springs at ratios {r1:g} and {r2:g}, Richardson-extrapolated; "
                    f"displacement correction {corr:.2e} relative")
    return FEResult(platform_displacement=u, reactions=reactions,
                    joint_displacements=hi.joint_displacements, penalized=hi.penalized,
                    constraints=hi.constraints, reaction_consistency=hi.reaction_consistency,
                    platform_equilibrium=hi.platform_equilibrium, n_nodes=hi.n_nodes,
                    n_elements=hi.n_elements, notes=hi.notes)
