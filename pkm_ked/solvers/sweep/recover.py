"""One pose through the batched core, and the whole nodal solution recovered from it.

The core (:mod:`.core`) solves the platform on the limbs' condensations (each limb in its
frame, :mod:`.batch_limbs`). For a single pose the limbs are then recovered from their
interface: limb l's interface displacement is w = P_l u_ref (limb frame, at its closing
joint), its dof u_s = X_w w + X_g g_L, rotated back to the base frame block by block with R_L, and its rigid constraints'
multipliers lambda = L_w w + L_g g_L (frame-free: one per constraint row). Placed in the
order of :func:`pkm_ked.assembly.assemble` — platform dof first, then limb after limb (each
limb's dof in the order of its :class:`pkm_ked.assembly.LimbSubstructure`), the constraint
rows limb after limb (a limb's joint rows in joint and direction order, then its zero-twist
rows) — they are the assembly's u and multipliers, to round-off, without assembling it.
:class:`PoseStructure` carries what the results need of the assembly (bodies, nodes, joint
couplings) as stacked arrays (:mod:`pkm_ked.assembly.tables`): what does not depend on the
pose (dof numbering, springs, constraint rows, which nodes a joint can attach to) is built
once per robot (:func:`topology`), the frames, nodes and rigid arms per pose.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...assembly.dofs import NODE_TOL_M
from ...assembly.synthesis import check_pose
from ...assembly.tables import JointTable, NodeLayout, coupling_maps, layout_index
from ...errors import SolverError
from ...kinematics.chain import cached_per_object
from ...kinematics.state import PoseArrays
from ...model.robot import ElasticLink, RigidLink
from ...rotations import cross3, hat
from .batch_kinematics import BatchPoses
from .batch_limbs import condensed_row
from .core import check_invariance, limb_condensed_at, make_plan, pose_frames, poses_batch, solve_posed

__all__ = ["PoseStructure", "LimbPart", "pose_structure", "topology", "single_pose_plan", "recover_limbs", "static_core"]


@dataclass(frozen=True)
class LimbPart:
    """A limb's bodies in the assembly's numbering: dof ``first_dof`` .. + ``n_dofs``."""

    name: str
    first_dof: int
    n_dofs: int
    bodies: tuple


@dataclass(frozen=True)
class PoseStructure:
    """The assembly's structure at a pose without its matrices (what the results read of
    :class:`pkm_ked.assembly.Assembly`): ``table`` every joint coupling
    (:class:`pkm_ked.assembly.tables.JointTable`, limb by limb, constraint rows numbered as the
    assembly's), ``layout`` every body's nodes (:class:`pkm_ked.assembly.tables.NodeLayout`,
    platform first), ``n_dofs``, ``n_rows`` (constraint rows)."""

    pose: object
    n_dofs: int
    n_rows: int
    table: JointTable
    layout: NodeLayout

    @property
    def p_ref(self) -> np.ndarray:
        return self.layout.nodes[0]


@dataclass(frozen=True)
class _Topology:
    """The pose-independent part of a :class:`PoseStructure` of one robot (its bodies' dof
    and nodes, its joints' bodies, springs and constraint rows): per link (limb index, link
    index, node fractions along the link (n, 1) for an elastic link, None for a rigid one);
    the joints' candidate nodes for the point maps (:func:`pkm_ked.assembly.dofs.point_map`),
    one group per joint side (children first, then the parents of the joints that have one)."""

    n_dofs: int
    n_rows: int
    links: tuple
    layout: tuple
    keys: tuple
    k: np.ndarray
    spring: np.ndarray
    rows: np.ndarray
    child: np.ndarray
    parent: np.ndarray
    node_dof0: np.ndarray
    pair_node: np.ndarray
    pair_group: np.ndarray
    group_start: np.ndarray
    group_joint: np.ndarray
    group_elastic: np.ndarray


def _topology(robot, limb_rows) -> _Topology:
    """The :class:`_Topology` of ``robot`` whose limb k has ``limb_rows[k]`` constraint rows."""
    bodies = [("platform", 0, 1, 6)]
    kinds = ["platform"]
    links, limbs = [], []
    keys, k_all, spring, rows, child, parent = [], [], [], [], [], []
    dof, row0 = 6, 0
    for li, (limb, m) in enumerate(zip(robot.limbs, limb_rows)):
        b0 = len(bodies)
        for i, link in enumerate(limb.links):
            if isinstance(link, ElasticLink):
                n = link.n_elements
                nd = 9 if link.element == "curvature-18" else 6
                bodies.append((link.key, dof, n + 1, nd))
                kinds.append("elastic")
                links.append((li, i, np.linspace(0.0, 1.0, n + 1)[:, None]))
                dof += (n + 1) * nd
            elif isinstance(link, RigidLink):
                bodies.append((link.key, dof, 1, 6))
                kinds.append("rigid")
                links.append((li, i, None))
                dof += 6
            else:  # pragma: no cover - the model has only these two
                raise SolverError(f"link {getattr(link, 'key', link)!r} is neither elastic nor rigid")
        limbs.append((limb.name, b0, len(limb.links)))
        last = len(limb.joints) - 1
        r = row0
        for k, joint in enumerate(limb.joints):
            keys.append(joint.key)
            status = tuple(joint.springs.status)
            st = np.array([s == "spring" for s in status])
            spring.append(st)
            k_all.append(np.where(st, np.asarray(joint.springs.stiffness, dtype=float), 0.0))
            rj = np.full(6, -1)
            rig = np.flatnonzero([s == "rigid" for s in status])
            rj[rig] = r + np.arange(rig.size)
            r += rig.size
            rows.append(rj)
            child.append(0 if k == last else b0 + k)
            parent.append(-1 if k == 0 else b0 + k - 1)
        if r - row0 > m:
            raise SolverError(f"limb {limb.name!r}: {r - row0} rigid joint directions, {m} constraint rows")
        row0 += m
    layout = layout_index(bodies, limbs)
    start = layout[2]
    stop = np.append(start[1:], layout[0].shape[0])
    child, parent = np.array(child, int), np.array(parent, int)
    sides = [(j, b) for j, b in enumerate(child)] + [(j, b) for j, b in enumerate(parent) if b >= 0]
    pair_node, pair_group, group_start = [], [], []
    for g, (j, b) in enumerate(sides):
        group_start.append(len(pair_node))
        pair_node += list(range(start[b], stop[b]))
        pair_group += [g] * int(stop[b] - start[b])
    return _Topology(n_dofs=dof, n_rows=row0, links=tuple(links), layout=layout, keys=tuple(keys),
                     k=np.array(k_all, float).reshape(-1, 6), spring=np.array(spring, bool).reshape(-1, 6),
                     rows=np.array(rows, int).reshape(-1, 6), child=child, parent=parent,
                     node_dof0=layout[0][:, 0].copy(), pair_node=np.array(pair_node, int),
                     pair_group=np.array(pair_group, int), group_start=np.array(group_start, int),
                     group_joint=np.array([j for j, _ in sides], int),
                     group_elastic=np.array([kinds[b] == "elastic" for _, b in sides], bool))


#: the robots' :class:`_Topology` per tuple of limb row counts (Robots are immutable)
_TOPOLOGY: dict = {}


def topology(robot, limb_rows) -> _Topology:
    """The cached :class:`_Topology` of ``robot`` with ``limb_rows`` (a limb's row count is its
    condensation's; a structure that does not fit raises SolverError, uncached)."""
    per_robot = cached_per_object(_TOPOLOGY, robot, lambda _: {})
    key = tuple(int(m) for m in limb_rows)
    top = per_robot.get(key)
    if top is None:
        top = per_robot[key] = _topology(robot, key)
    return top


def pose_structure(robot, pose, limb_rows, frames: PoseArrays | None = None) -> PoseStructure:
    """The :class:`PoseStructure` of ``robot`` at ``pose``; ``limb_rows[k]``: the constraint
    rows of limb k (its joints' rigid directions first, in joint and direction order, as
    :func:`pkm_ked.assembly.assemble_limb` numbers them, then its zero-twist rows). The
    nodes, couplings and point maps are those of :func:`pkm_ked.assembly.assemble` (a node
    within :data:`pkm_ked.assembly.dofs.NODE_TOL_M` of an elastic link's joint centre takes
    it directly, any other point is carried by a rigid arm from the nearest node). ``frames``:
    the pose's :class:`PoseArrays`, if gathered already."""
    top = topology(robot, limb_rows)
    fr = pose_frames(robot, pose) if frames is None else frames
    nodes = [np.asarray(pose.p_base_reference, float)[None, :]]
    for n, (_, _, s) in enumerate(top.links):
        start = fr.start[n]
        # the assembly's own expression (the nodes are compared bit for bit)
        nodes.append(start[None, :] if s is None else start[None, :] * (1.0 - s) + fr.end[n][None, :] * s)
    nodes = np.concatenate(nodes)
    P, R_t, R_r = fr.P, fr.R_t, fr.R_r
    # point maps: the nearest node of each side's body (the first of equals, as argmin)
    diff = nodes[top.pair_node] - P[top.group_joint[top.pair_group]]
    d = np.sqrt(np.add.reduce(diff * diff, axis=1))
    n_pairs = d.shape[0]
    dmin = np.minimum.reduceat(d, top.group_start)
    first = np.minimum.reduceat(np.where(d == dmin[top.pair_group], np.arange(n_pairs), n_pairs), top.group_start)
    first = np.where(first < n_pairs, first, top.group_start)  # NaN distances: the first node
    node = top.pair_node[first]
    arm = P[top.group_joint] - nodes[node]
    arm[top.group_elastic & (d[first] <= NODE_TOL_M)] = 0.0
    nj = P.shape[0]
    has = top.parent >= 0
    arm_p = np.zeros((nj, 3))
    arm_p[has] = arm[nj:]
    T, G = coupling_maps(R_t, R_r, arm[:nj], arm_p, ~has)
    cols = np.full((nj, 12), top.n_dofs)
    cols[:, :6] = top.node_dof0[node[:nj], None] + np.arange(6)
    cols[has, 6:] = top.node_dof0[node[nj:], None] + np.arange(6)
    table = JointTable(keys=top.keys, p=P, R_t=R_t, R_r=R_r, T=T, G=G, cols=cols, k=top.k, spring=top.spring,
                       rows=top.rows, child=top.child, parent=top.parent)
    dof6, body, start, keys, limbs = top.layout
    layout = NodeLayout(nodes=nodes, dof6=dof6, body=body, start=start, keys=keys, limbs=limbs)
    return PoseStructure(pose=pose, n_dofs=top.n_dofs, n_rows=top.n_rows, table=table, layout=layout)


def single_pose_plan(robot, pose, outputs, n_modes: int = 6, bp: BatchPoses | None = None):
    """The core's plan and :class:`.batch_kinematics.BatchPoses` for one solved ``pose``, every
    limb's condensation at the pose with its recovery pieces (a limb that is not
    pose-invariant condensed at this pose, so that the plan treats it as a batch of one).
    None when a limb cannot be condensed on its own (the caller assembles the whole robot).
    ``bp``: the pose's BatchPoses, if made already."""
    from .batch_recondense import recondense_batch

    modes = "frequencies" in outputs
    plan = make_plan(robot, outputs, n_modes, recovery=True)
    plan.check_limits = False
    bp = poses_batch(robot, [pose]) if bp is None else bp
    check_invariance(plan, bp)
    for j, lp in enumerate(plan.limbs):
        if lp.invariant:
            continue
        try:
            data, done, nz = recondense_batch(robot, lp.index, bp, np.zeros(1, int), modes=modes,
                                              n_modes=lp.n_modes, recovery=True)
            if done[0]:
                limb = robot.limbs[lp.index]
                c = condensed_row(data, 0, limb.name, tuple(jt.key for jt in limb.joints), nz)
            else:  # another structure than the cached one: the limb's own assembly
                c = limb_condensed_at(plan, lp, bp, 0, modes=modes, recovery=True)
        except SolverError:
            return None
        plan.limbs[j] = replace(lp, invariant=True, condensed=c)
        plan.tables = None  # the kernel's tables were of the plan's limbs
    return plan, bp


def _to_base(R_L: np.ndarray, x_local: np.ndarray) -> np.ndarray:
    """Limb-frame dof (n_s,) or (n_s, n) (a column per vector) -> base frame: every 3-block
    rotated by R_L."""
    if x_local.ndim == 1:
        return (x_local.reshape(-1, 3) @ R_L.T).ravel()
    n_s, n = x_local.shape
    return np.einsum("ij,bjn->bin", R_L, x_local.reshape(n_s // 3, 3, n)).reshape(n_s, n)


def recover_limbs(plan, bp, u_ref: np.ndarray, g: np.ndarray):
    """Every limb's dof from the platform displacement ``u_ref`` (6,) at the reference point
    (base frame) under gravity ``g`` (3,) (m/s^2, base frame). Returns per limb the interface
    displacement w (6,) and gravity g_L (3,) (limb frame) and its dof u_s (n_s,) (base frame)."""
    out = []
    p_ref = bp.p_ref[0]
    u_t, u_r = u_ref[:3], u_ref[3:]
    for lp in plan.limbs:
        c = lp.condensed
        bl = bp.limbs[lp.index]
        R_L = bl.R_limb[0]
        # the interface of :mod:`.batch_limbs`: w = blockdiag(R_L, R_L)^T rigid_map(B, p_ref) u_ref,
        # block by block: rigid_map(B, p_ref) u_ref = (u_t - hat(B - p_ref) u_r, u_r)
        w = np.concatenate([(u_t - hat(bl.p_child[0, -1] - p_ref) @ u_r) @ R_L, u_r @ R_L])
        g_l = g @ R_L
        out.append((w, g_l, _to_base(R_L, c.X_w @ w + c.X_g @ g_l)))
    return out


def _platform_weight(robot, bp, g: np.ndarray) -> np.ndarray:
    """The weight wrench (6,) of the platform and its payloads about the reference point of
    pose 0 of ``bp`` (as the force half of :func:`.core._platform_load_mass`)."""
    R, o, p_ref = bp.R_platform[0], bp.p_platform[0], bp.p_ref[0]
    F = np.zeros(6)
    for part in [robot.platform] + list(robot.payloads):
        r = o + R @ np.asarray(part.center_of_mass, float) - p_ref
        f = part.mass * g
        F[:3] += f
        F[3:] += cross3(r, f)
    return F


def _multipliers(plan, bp, st: PoseStructure, u: np.ndarray, rec) -> np.ndarray:
    """The multipliers (m,) in the assembly's row order. A limb's are L_w w + L_g g_L; for a
    limb condensed at another pose (pose-invariant), the rows of a joint whose spring frame
    turns in the limb frame (a rail's directions against a rod that swings) are not
    invariant: a joint's rigid-direction rows are taken from its reaction instead (the
    pose-invariant H w + E g_L in the limb frame, turned into the joint's spring frames,
    less its springs' part: the definition of :func:`pkm_ked.solvers.static.reactions_from`
    solved for the multipliers); the zero-twist rows keep L_w w + L_g g_L."""
    tab = st.table
    spring = np.where(tab.spring, tab.k * tab.deltas(u), 0.0)
    conds = [lp.condensed for lp in plan.limbs]
    counts = [len(c.joint_keys) for c in conds]
    # every joint's H w + E g_L (limb frame), turned into the base frame, then into its
    # spring frames: all joints at once
    H, E = ((plan.tables[2], plan.tables[3]) if plan.tables is not None
            else (np.concatenate([c.H for c in conds]), np.concatenate([c.E for c in conds])))
    W = np.repeat(np.array([w for w, _, _ in rec]), counts, axis=0)
    G = np.repeat(np.array([g_l for _, g_l, _ in rec]), counts, axis=0)
    R_L = np.repeat(np.array([bp.limbs[lp.index].R_limb[0] for lp in plan.limbs]), counts, axis=0)
    x = np.einsum("jab,jb->ja", H, W) + np.einsum("jab,jb->ja", E, G)
    base = (x.reshape(-1, 2, 3) @ np.swapaxes(R_L, 1, 2)).reshape(-1, 6)
    value = -np.einsum("jba,jb->ja", tab.T, base) - spring
    lam = []
    j0 = row0 = 0
    for c, n, (w, g_l, _) in zip(conds, counts, rec):
        la = c.L_w @ w + c.L_g @ g_l
        rows = tab.rows[j0:j0 + n]
        rig = rows >= 0
        la[rows[rig] - row0] = value[j0:j0 + n][rig]
        row0 += la.shape[0]
        j0 += n
        lam.append(la)
    return np.concatenate([np.zeros(0)] + lam)


def static_core(robot, pose, g: np.ndarray, platform_load: np.ndarray | None):
    """The static solution at ``pose`` by the core: gravity ``g`` (3,) m/s^2 base frame,
    ``platform_load`` (6,) an external wrench on the platform about its reference point (or
    None). Returns ``(structure, u, multipliers, F)`` in the assembly's order, or None where
    the core refuses (a limb it cannot condense, a stiffness it finds singular)."""
    check_pose(robot, pose)
    fr = pose_frames(robot, pose)
    got = single_pose_plan(robot, pose, ("displacement", "stiffness"), bp=poses_batch(robot, [pose], [fr], checked=True))
    if got is None:
        return None
    plan, bp = got
    plan.gravity = np.asarray(g, float)
    out = solve_posed(plan, bp, np.zeros(1, np.int8), np.full(1, -1, np.int16))
    if out["status"][0] != 0:
        return None
    u_ref = out["displacement"][0]
    F_p = _platform_weight(robot, bp, plan.gravity)
    if platform_load is not None:
        u_ref = u_ref + np.linalg.solve(out["stiffness"][0], platform_load)
        F_p = F_p + platform_load
    rec = recover_limbs(plan, bp, u_ref, plan.gravity)
    st = pose_structure(robot, pose, [lp.condensed.L_w.shape[0] for lp in plan.limbs], fr)
    u = np.concatenate([u_ref] + [x for _, _, x in rec])
    if u.size != st.n_dofs:
        raise SolverError(f"the recovered solution has {u.size} dof, the structure {st.n_dofs}")
    F_s = [_to_base(bp.limbs[lp.index].R_limb[0], lp.condensed.F_s @ g_l) for lp, (_, g_l, _) in zip(plan.limbs, rec)]
    F = np.concatenate([F_p] + F_s)
    return st, u, _multipliers(plan, bp, st, u, rec), F

