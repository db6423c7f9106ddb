"""The constrained M, K of many poses at once (the batched path of :func:`pkm_ked.matrices`).

Per batch of N solved poses (a leading pose axis everywhere):

1. the limbs' base-frame matrices [platform (6) | limb dof] are assembled batched by the
   sweep's limb kernel (:func:`pkm_ked.solvers.sweep.batch_recondense` — the structure of
   each limb from one reference ``assemble_limb``, the pose-dependent values per pose), the
   platform's and payloads' mass and weight by the sweep's platform kernel
   (:mod:`pkm_ked.solvers.sweep.core`); they are scattered into dense full-dof arrays
   K, M (N, n_full, n_full), weight (N, n_full), constraints C (N, m, n_full), in the dof
   and row order of :func:`pkm_ked.assembly.assemble`;
2. the rigid constraints are eliminated by the Gauss-Jordan elimination of
   :func:`pkm_ked.assembly.eliminate` run batched (the same threshold pivoting per pose, the
   same arithmetic), u = Z y;
3. M_r = Z^T M Z, K_r = Z^T K Z (symmetrized), the reduced weight and wrench and inertia maps.

A pose the limb kernel does not take (its structure differs from the reference: see
:mod:`~pkm_ked.solvers.sweep.batch_recondense`) or whose elimination needs attention (a
dependent constraint row) is left to the per-pose path, which raises the per-pose errors.
The results equal the per-pose path to round-off (tests/test_matrices_batch.py).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..assembly.constraints import DEPENDENT_REL, PIVOT_THRESHOLD

__all__ = ["BatchAssembly", "assemble_batch", "eliminate_batch", "PoseArrays"]


@dataclass
class _LimbArrays:
    """One limb's joint and link states stacked over poses (the fields the limb kernel
    reads, named as :class:`pkm_ked.solvers.sweep.batch_kinematics.BatchLimb`)."""

    p_child: np.ndarray
    R_spring: np.ndarray
    R_spring_rot: np.ndarray
    link_start: np.ndarray
    link_end: np.ndarray
    R_link: np.ndarray
    R_limb: np.ndarray


@dataclass
class PoseArrays:
    """Solved :class:`pkm_ked.pose.Pose` objects stacked on a leading axis (N poses)."""

    p_platform: np.ndarray
    R_platform: np.ndarray
    p_ref: np.ndarray
    limbs: list

    @property
    def n(self) -> int:
        return int(self.p_ref.shape[0])

    @classmethod
    def of(cls, robot, poses) -> "PoseArrays":
        limbs = []
        for limb in robot.limbs:
            states = [p.limb(limb.name) for p in poses]

            def st(f, items):
                return np.array([[f(x) for x in getattr(s, items)] for s in states], float)

            nl = len(limb.links)
            limbs.append(_LimbArrays(
                p_child=st(lambda j: j.p_base, "joints"), R_spring=st(lambda j: j.R_base_spring, "joints"),
                R_spring_rot=st(lambda j: j.R_base_spring_rot, "joints"),
                link_start=st(lambda l: l.p_base_start, "links").reshape(len(poses), nl, 3),
                link_end=st(lambda l: l.p_base_end, "links").reshape(len(poses), nl, 3),
                R_link=st(lambda l: l.R_base_link, "links").reshape(len(poses), nl, 3, 3),
                R_limb=np.array([s.R_base_limb for s in states], float)))
        return cls(p_platform=np.array([p.p_base_platform for p in poses], float),
                   R_platform=np.array([p.R_base_platform for p in poses], float),
                   p_ref=np.array([p.p_base_reference for p in poses], float), limbs=limbs)


@dataclass
class BatchAssembly:
    """The full-dof model at N poses, dense, dof and constraint-row order of the per-pose
    :class:`pkm_ked.assembly.Assembly` ``ref`` (its structure): ``K``, ``M`` (N, n, n),
    ``F_gravity`` (N, n) under the robot's gravity, ``C`` (N, m, n); ``G[j]`` (N, 6,
    len(cols_j)) joint j's coupling map (``ref.joints`` order); ``ok`` (N,) the poses done
    here (the others are for the per-pose path)."""

    ref: object
    K: np.ndarray
    M: np.ndarray
    F_gravity: np.ndarray
    C: np.ndarray
    G: list
    ok: np.ndarray
    arrays: PoseArrays

    def view(self, i: int, pose):
        """A :class:`pkm_ked.assembly.Assembly` of pose ``i`` (dense K, M, C as sparse
        matrices; bodies and joints at this pose; no limb substructures)."""
        from ..assembly.synthesis import Assembly

        ref = self.ref
        a = self.arrays
        if getattr(self, "_sparse", None) is None:  # every pose's K, M, C at once
            self._sparse = [_csr_batch(A) for A in (self.K, self.M, self.C)]
            self._limb_index = {lb.name: k for k, lb in enumerate(ref.robot.limbs)}
            self._node_s = {}  # the elastic links' node abscissae by node count
        bodies = {}
        for b in ref.bodies:
            if b.kind == "platform":
                nodes = a.p_ref[i][None, :]
            else:
                k = self._limb_index[b.limb]
                s0, s1 = a.limbs[k].link_start[i, b.link_index], a.limbs[k].link_end[i, b.link_index]
                if b.kind == "elastic":
                    s = self._node_s.get(b.n_nodes)
                    if s is None:
                        s = self._node_s[b.n_nodes] = np.linspace(0.0, 1.0, b.n_nodes)[:, None]
                    nodes = s0[None, :] * (1.0 - s) + s1[None, :] * s
                else:
                    nodes = s0[None, :]
            bodies[b.key] = replace(b, nodes=nodes)
        joints, jn = [], 0
        for k, limb in enumerate(ref.robot.limbs):
            for n_, _ in enumerate(limb.joints):
                jc = ref.joints[jn]
                joints.append(replace(jc, p=a.limbs[k].p_child[i, n_], R_base_spring=a.limbs[k].R_spring[i, n_],
                                      R_base_spring_rot=a.limbs[k].R_spring_rot[i, n_],
                                      G=self.G[jn][i], child=bodies[jc.child.key],
                                      parent=None if jc.parent is None else bodies[jc.parent.key]))
                jn += 1
        Fu = np.zeros((ref.n_dofs, 3))  # only the weight under the robot's gravity is known here
        g = np.asarray(ref.robot.gravity, float)
        gg = float(g @ g)
        if gg > 0:
            Fu = np.outer(self.F_gravity[i], g / gg)
        return Assembly(robot=ref.robot, pose=pose, n_dofs=ref.n_dofs, platform=bodies["platform"],
                        bodies=tuple(bodies[b.key] for b in ref.bodies), joints=tuple(joints), limbs=(),
                        K=self._sparse[0][i], M=self._sparse[1][i], F_gravity_unit=Fu,
                        C=self._sparse[2][i], constraints=ref.constraints)


def _csr_batch(A: np.ndarray) -> list:
    """``scipy.sparse.csr_matrix(A[i])`` for every i of A (N, r, c), with one scan of the
    whole stack for its nonzeros (the same matrices: row-major order, explicit zeros
    dropped)."""
    import scipy.sparse as sp

    N, r, c = A.shape
    nz = A != 0.0
    counts = nz.sum(axis=2)  # (N, r)
    ii, rr, cc = np.nonzero(nz)
    data = A[ii, rr, cc]
    cc = cc.astype(np.int32)
    ends = np.concatenate([[0], np.cumsum(counts.sum(axis=1))])
    out = []
    for i in range(N):
        indptr = np.zeros(r + 1, dtype=np.int32)
        np.cumsum(counts[i], out=indptr[1:])
        m = sp.csr_matrix((data[ends[i]:ends[i + 1]], cc[ends[i]:ends[i + 1]], indptr),
                          shape=(r, c))
        m.has_sorted_indices = True  # np.nonzero is row-major: sorted within each row
        out.append(m)
    return out


def assemble_batch(robot, poses, ref=None) -> BatchAssembly:
    """Assemble ``robot`` at the solved ``poses`` (a sequence of Pose) batched (see the module
    doc). ``ref``: the per-pose Assembly giving the structure (default: the first pose's)."""
    from ..assembly import assemble
    from ..assembly.dofs import Body
    from ..assembly.synthesis import assemble_limb
    from .sweep.batch_recondense import _assemble_batch, _structure_for
    from .sweep.core import _platform_load_mass

    poses = list(poses)
    if ref is None:
        ref = assemble(robot, poses[0])
    a = PoseArrays.of(robot, poses)
    N, n = a.n, ref.n_dofs
    g = np.asarray(robot.gravity, float)
    K = np.zeros((N, n, n))
    M = np.zeros((N, n, n))
    F = np.zeros((N, n))
    m_tot = ref.C.shape[0]
    C = np.zeros((N, m_tot, n))
    ok = np.ones(N, bool)
    F_p, M_p = _platform_load_mass(robot, a, g)
    M[:, :6, :6] = M_p
    F[:, :6] = F_p
    rows = np.arange(N)
    G = []
    row0 = 0
    p0 = poses[0]
    for k, sub in enumerate(ref.limbs):
        def make_sub(k=k):
            platform = Body(key="platform", kind="platform", first_dof=0, nodes=a.p_ref[0][None, :])
            return assemble_limb(robot, robot.limbs[k], p0.limb(robot.limbs[k].name), platform, 6)

        st = _structure_for(robot, k, make_sub)
        Kl, Ml, Fl, Cl, Gs, good = _assemble_batch(robot, st, a, rows)
        ok &= good
        gix = sub.ext_to_global
        K[:, gix[:, None], gix[None, :]] += Kl
        M[:, gix[:, None], gix[None, :]] += Ml
        F[:, gix] += Fl @ g
        C[:, row0:row0 + st.m, gix] = Cl
        row0 += st.m
        for jc, Gj in zip(sub.joints, Gs):
            G.append(Gj)
    if row0 != m_tot:  # pragma: no cover - the kernel's rows are the per-pose assembly's
        ok[:] = False
    return BatchAssembly(ref=ref, K=K, M=M, F_gravity=F, C=C, G=G, ok=ok, arrays=a)


def eliminate_batch(C: np.ndarray, n_protected: int = 6):
    """:func:`pkm_ked.assembly.eliminate` of N dense constraint matrices C (N, m, n) at once,
    with per-pose pivots. Returns (Z (N, n, n - m), masters (N, n - m), slaves (N, m), ok
    (N,)): ``ok`` False where a row is dependent (the per-pose path reports it)."""
    N, m, n = C.shape
    ar = np.arange(N)
    if m == 0:
        return (np.broadcast_to(np.eye(n), (N, n, n)).copy(), np.tile(np.arange(n), (N, 1)),
                np.zeros((N, 0), int), np.ones(N, bool))
    A = C.copy()
    size0 = np.max(np.abs(A), axis=2)
    available = np.ones((N, n), bool)
    pivots = np.empty((N, m), int)
    protected = np.zeros(n, bool)
    protected[:n_protected] = True
    ok = np.ones(N, bool)
    for i in range(m):
        row = A[:, i]
        mag = np.abs(row) * available
        big = mag.max(axis=1)
        ok &= (size0[:, i] > 0.0) & (big > DEPENDENT_REL * size0[:, i])
        cand_any = mag >= PIVOT_THRESHOLD * big[:, None]
        cand = cand_any & ~protected
        none = ~cand.any(axis=1)
        cand[none] = cand_any[none]
        p = n - 1 - np.argmax(cand[:, ::-1], axis=1)  # the highest candidate dof
        piv = row[ar, p]
        piv = np.where(ok, piv, 1.0)
        A[:, i] /= piv[:, None]
        col = A[ar, :, p]  # (N, m)
        col[:, i] = 0.0
        # only the rows holding the pivot column and the pivot row's nonzero columns change
        # (the constraints are block-sparse by limb): x - 0 * y = x leaves the others as they are
        r = np.flatnonzero(np.any(col != 0.0, axis=0))
        if r.size:
            c = np.flatnonzero(np.any(A[:, i] != 0.0, axis=0))
            sub = A[:, r[:, None], c[None, :]]
            sub -= col[:, r, None] * A[:, i, c][:, None, :]
            A[:, r[:, None], c[None, :]] = sub
            A[ar[:, None], r[None, :], p[:, None]] = 0.0
        pivots[:, i] = p
        available[ar, p] = False
    nr = n - m
    masters = np.nonzero(available)[1].reshape(N, nr)
    Z = np.zeros((N, n, nr))
    Z[ar[:, None], masters, np.arange(nr)[None, :]] = 1.0
    Z[ar[:, None], pivots, :] = -np.take_along_axis(A, masters[:, None, :], axis=2)
    return Z, masters, pivots, ok
