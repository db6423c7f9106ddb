"""The joints and nodes of an assembled robot stacked into arrays, for results computed over
all joints (bodies, nodes) at once instead of one small matrix product per joint.

:class:`JointTable` holds every joint coupling (:mod:`.joints`), limb by limb:
``G`` (nj, 6, 12) maps the padded dof ``u_pad[cols]`` (``cols`` (nj, 12): the child's six
dof, then the parent's; a joint on the ground has the index ``n_dofs`` there, the zero
appended to u) to the relative displacement in the spring frames, as
``JointCoupling.G @ u[JointCoupling.cols]``. :class:`NodeLayout` holds every body's nodes
(platform first, then limb after limb) with their six displacement dof, for the applied
loads' resultants and the limbs' nodal tables. Both are built from an
:class:`pkm_ked.assembly.Assembly` (:func:`joint_table`, :func:`node_layout`) or directly
by the single-pose recovery (:mod:`pkm_ked.solvers.sweep.recover`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["JointTable", "NodeLayout", "joint_table", "node_layout", "layout_index", "coupling_maps", "cross_rows"]


@dataclass(frozen=True)
class JointTable:
    """Every joint of an assembly (see the module doc). ``p`` (nj, 3) joint centres, m;
    ``R_t``, ``R_r`` (nj, 3, 3) spring frames (translations', rotations'; base frame);
    ``T`` (nj, 6, 6) blockdiag(R_t, R_r); ``k`` (nj, 6) spring stiffness (0 off springs);
    ``spring`` (nj, 6) bool; ``rows`` (nj, 6) constraint row of each rigid direction (-1:
    none); ``child``, ``parent`` (nj,) body indices into the assembly's bodies (-1: ground)."""

    keys: tuple
    p: np.ndarray
    R_t: np.ndarray
    R_r: np.ndarray
    T: np.ndarray
    G: np.ndarray
    cols: np.ndarray
    k: np.ndarray
    spring: np.ndarray
    rows: np.ndarray
    child: np.ndarray
    parent: np.ndarray

    def deltas(self, u: np.ndarray) -> np.ndarray:
        """Relative displacements (nj, 6), spring frames, of the dof field ``u`` (n,)."""
        u_pad = np.concatenate([u, np.zeros(1)])
        return np.einsum("jab,jb->ja", self.G, u_pad[self.cols])


@dataclass(frozen=True)
class NodeLayout:
    """Every body's nodes (platform first, then limb after limb, node-major as the dof).
    ``nodes`` (nn, 3) m base frame; ``dof6`` (nn, 6) each node's displacement dof;
    ``body`` (nn,) its body's index; ``start`` (nb,) each body's first node; ``keys`` the
    bodies' keys; per limb ``limbs`` = (name, first node, stop node, labels, curvature dof
    (n, 3) of its nodes, -1 where a node has none; None if the limb has no curvature dof)."""

    nodes: np.ndarray
    dof6: np.ndarray
    body: np.ndarray
    start: np.ndarray
    keys: tuple
    limbs: tuple

    @property
    def origins(self) -> np.ndarray:
        """Each body's origin (nb, 3): its first node."""
        return self.nodes[self.start]


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b for (n, 3) arrays (the products of :func:`pkm_ked.rotations.cross3`)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def coupling_maps(R_t: np.ndarray, R_r: np.ndarray, arm_c: np.ndarray, arm_p: np.ndarray,
                  grounded: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """T (nj, 6, 6) and G (nj, 6, 12) of joints with spring frames ``R_t``, ``R_r`` whose
    child and parent displacements at the joint centre are their nodes' dof carried by the
    rigid arms ``arm_c``, ``arm_p`` (nj, 3) (joint centre minus node; zero where the node is
    at the centre): G = T^T [A_c, -A_p], A = [[I, -hat(arm)], [0, I]]
    (:func:`pkm_ked.assembly.dofs.rigid_map`); the parent half is zero for ``grounded``
    (nj,) joints."""
    nj = R_t.shape[0]
    T = np.zeros((nj, 6, 6))
    T[:, :3, :3] = R_t
    T[:, 3:, 3:] = R_r
    # the blocks of T^T [A_c, -A_p]: [[R_t^T, -R_t^T hat(arm_c), -R_t^T, R_t^T hat(arm_p)],
    #                                 [0, R_r^T, 0, -R_r^T]]
    Rt_T, Rr_T = np.swapaxes(R_t, 1, 2), np.swapaxes(R_r, 1, 2)
    arms = np.concatenate([arm_c, arm_p])
    H = np.zeros((2 * nj, 3, 3))
    H[:, 0, 1], H[:, 0, 2], H[:, 1, 2] = -arms[:, 2], arms[:, 1], -arms[:, 0]
    H[:, 1, 0], H[:, 2, 0], H[:, 2, 1] = arms[:, 2], -arms[:, 1], arms[:, 0]
    RH = np.concatenate([Rt_T, Rt_T]) @ H
    G = np.zeros((nj, 6, 12))
    G[:, :3, 0:3] = Rt_T
    G[:, :3, 3:6] = -RH[:nj]
    G[:, 3:, 3:6] = Rr_T
    G[:, :3, 6:9] = -Rt_T
    G[:, :3, 9:12] = RH[nj:]
    G[:, 3:, 9:12] = -Rr_T
    G[grounded, :, 6:] = 0.0
    return T, G


def joint_table(asm) -> JointTable:
    """The :class:`JointTable` of an assembly (an :class:`pkm_ked.assembly.Assembly`, or an
    object with its own ``table``)."""
    own = getattr(asm, "table", None)
    if own is not None:
        return own
    joints = asm.joints
    nj = len(joints)
    index = {id(b): i for i, b in enumerate(asm.bodies)}
    G = np.zeros((nj, 6, 12))
    cols = np.full((nj, 12), asm.n_dofs)
    for j, jc in enumerate(joints):
        n = jc.cols.size
        G[j, :, :n] = jc.G
        cols[j, :n] = jc.cols
    st = np.array([[s == "spring" for s in jc.status] for jc in joints], bool).reshape(nj, 6)
    R_t = np.array([jc.R_base_spring for jc in joints], float).reshape(nj, 3, 3)
    R_r = np.array([jc.R_base_spring_rot for jc in joints], float).reshape(nj, 3, 3)
    T = np.zeros((nj, 6, 6))
    T[:, :3, :3] = R_t
    T[:, 3:, 3:] = R_r
    return JointTable(keys=tuple(jc.key for jc in joints),
                      p=np.array([jc.p for jc in joints], float).reshape(nj, 3), R_t=R_t, R_r=R_r, T=T,
                      G=G, cols=cols, k=np.array([jc.stiffness for jc in joints], float).reshape(nj, 6),
                      spring=st, rows=np.array([jc.constraint_rows for jc in joints], int).reshape(nj, 6),
                      child=np.array([index[id(jc.child)] for jc in joints], int),
                      parent=np.array([-1 if jc.parent is None else index[id(jc.parent)] for jc in joints], int))


def layout_index(bodies_spec, limbs_spec) -> tuple:
    """The pose-independent part of a :class:`NodeLayout`: ``bodies_spec`` per body (key,
    first_dof, n_nodes, node_dofs), platform first; ``limbs_spec`` per limb (name, index of
    its first body, number of bodies). Returns (dof6, body, start, keys, limbs)."""
    dof6, body, start, curv = [], [], [], []
    n0 = 0
    for ib, (key, first, n_nodes, nd) in enumerate(bodies_spec):
        start.append(n0)
        node_first = first + nd * np.arange(n_nodes)
        dof6.append(node_first[:, None] + np.arange(6))
        curv.append(node_first[:, None] + 6 + np.arange(3) if nd == 9 else np.full((n_nodes, 3), -1))
        body += [ib] * n_nodes
        n0 += n_nodes
    start = np.array(start, int)
    stops = np.append(start[1:], n0)
    curv_all = np.concatenate(curv) if curv else np.zeros((0, 3), int)
    limbs = []
    for name, b0, nb in limbs_spec:
        a, b = int(start[b0]) if nb else 0, int(stops[b0 + nb - 1]) if nb else 0
        labels = tuple(f"{bodies_spec[i][0]}[{n}]" for i in range(b0, b0 + nb) for n in range(bodies_spec[i][2]))
        has_curv = any(bodies_spec[i][3] == 9 for i in range(b0, b0 + nb))
        limbs.append((name, a, b, labels, curv_all[a:b] if has_curv else None))
    return (np.concatenate(dof6) if dof6 else np.zeros((0, 6), int), np.array(body, int), start,
            tuple(s[0] for s in bodies_spec), tuple(limbs))


def node_layout(asm) -> NodeLayout:
    """The :class:`NodeLayout` of an assembly (or an object with its own ``layout``)."""
    own = getattr(asm, "layout", None)
    if own is not None:
        return own
    index = {id(b): i for i, b in enumerate(asm.bodies)}
    spec = [(b.key, b.first_dof, b.n_nodes, b.node_dofs) for b in asm.bodies]
    limbs = [(sub.name, index[id(sub.bodies[0])] if sub.bodies else 0, len(sub.bodies)) for sub in asm.limbs]
    dof6, body, start, keys, lspec = layout_index(spec, limbs)
    return NodeLayout(nodes=np.concatenate([b.nodes for b in asm.bodies]), dof6=dof6, body=body, start=start,
                      keys=keys, limbs=lspec)

