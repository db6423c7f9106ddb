"""Batched re-condensation of a limb whose internal geometry changes with the pose.

The per-pose path (:func:`.core._per_pose_condensed`) calls
:func:`pkm_ked.assembly.assemble_limb` and :func:`.batch_limbs.condense_limb` once per pose.
Here the same data are computed for a chunk of poses at once, on a leading pose axis:

1. the *structure* of the limb is taken from one ``assemble_limb`` call at a reference pose
   of the chunk: its dof layout (bodies, nodes, dof per node), the element index arrays,
   every joint's coupled columns, the node each side of a joint is attached to (and whether
   it is the node itself or a rigid arm), the status (spring / rigid / free) of every joint
   direction and the constraint rows' labels (including the zero-twist rows of
   curvature-18 links);
2. the pose-dependent values are rebuilt per pose from the :class:`.BatchPoses`: nodes on
   the links' end points, element matrices (batched
   :func:`pkm_ked.elements.beam_matrices_from_properties`, lengths per pose) rotated by the
   element frames, rigid-link mass and weight, the joint couplings G = T_s^T [A_c, -A_p],
   the spring stiffness G^T k G and the constraint rows; all scattered into dense
   (n, N, N) limb matrices (N = 6 + limb dof);
3. the steps of :func:`.batch_limbs.condense_limb`, batched: the limb-frame transform Q, a
   complete QR of the constraint's limb-dof part per pose (its null space Z, the
   minimum-norm particular solution and the Lagrange multipliers), the condensation onto
   the interface, the reaction maps and the fixed-interface modes (generalized symmetric
   eigenproblem by Cholesky of the mass).

A pose whose structure differs from the reference (a joint side attached to another node, a
zero-twist row appearing or vanishing, a zero-length or inconsistent element frame), or
where a batched factorization is not possible (a rank-deficient constraint, a stiffness or
mass that is not positive definite), is *not* computed here: it is returned in the
``fallback`` set, and the caller condenses it with the per-pose path (which also raises the
per-pose errors). The results equal the per-pose path to round-off (the null-space basis
may differ, every returned quantity is basis independent; mode shapes up to sign).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ... import elements
from ...assembly import assemble_limb
from ...assembly.bodies import ROTARY_INERTIA
from ...assembly.dofs import NODE_TOL_M, Body
from ...model.inertia import overlap_inertia
from ...kinematics.spring_frames import spring_block

__all__ = ["LimbStructure", "limb_structure", "recondense_batch", "FIELDS"]

FIELDS = ("K_w", "f0", "H", "E", "M_bb", "omega2", "M_eb")


def _hat(w: np.ndarray) -> np.ndarray:
    H = np.zeros(w.shape[:-1] + (3, 3))
    H[..., 0, 1], H[..., 0, 2] = -w[..., 2], w[..., 1]
    H[..., 1, 0], H[..., 1, 2] = w[..., 2], -w[..., 0]
    H[..., 2, 0], H[..., 2, 1] = -w[..., 1], w[..., 0]
    return H


def _rigid_map_b(p: np.ndarray, p_n: np.ndarray) -> np.ndarray:
    """Batched :func:`pkm_ked.assembly.dofs.rigid_map`: (..., 6, 6)."""
    d = p - p_n
    A = np.zeros(d.shape[:-1] + (6, 6))
    A[..., np.arange(6), np.arange(6)] = 1.0
    A[..., :3, 3:] = -_hat(d)
    return A


def _block_rot(R: np.ndarray) -> np.ndarray:
    T = np.zeros(R.shape[:-2] + (6, 6))
    T[..., :3, :3] = R
    T[..., 3:, 3:] = R
    return T


@dataclass
class _Side:
    """One side of a joint: the body (index into the limb's bodies, -1 the platform), the
    node it attaches to and whether that node is the point itself (identity map)."""

    body: int
    node: int
    identity: bool


@dataclass
class _JointS:
    cols: np.ndarray          # extended indices (len 6 or 12)
    child: _Side
    parent: _Side | None
    k: np.ndarray             # (6,) spring stiffness, 0 where not a spring
    rigid: np.ndarray         # rigid direction indices
    rows: np.ndarray          # (6,) constraint row per direction, -1 none
    free_rot: np.ndarray      # (3,) bool, free rotational directions


@dataclass
class LimbStructure:
    """The pose-independent structure of one limb (see the module doc)."""

    limb_index: int
    n_ext: int
    bodies: list              # per link: dict(kind, first (ext), n_nodes, nd, ...)
    joints: list              # _JointS per joint
    curvature: list           # (row, body index, node (0 / -1), joint index)
    m: int                    # constraint rows
    joint_keys: tuple
    name: str


def limb_structure(robot, limb_index: int, sub) -> LimbStructure:
    """The structure of limb ``limb_index`` from one assembled substructure ``sub`` (built
    by ``assemble_limb(..., first_dof=6)``)."""
    limb = robot.limbs[limb_index]
    if sub.first_dof != 6:
        raise ValueError("the reference substructure must start at extended dof 6")
    bodies = []
    for link, b in zip(limb.links, sub.bodies):
        d = {"kind": b.kind, "first": b.first_dof, "n_nodes": b.n_nodes, "nd": b.node_dofs, "key": b.key}
        if b.kind == "elastic":
            n_el = link.n_elements
            nd = b.node_dofs
            d["idx"] = b.first_dof + nd * np.arange(n_el)[:, None] + np.arange(2 * nd)[None, :]
            d["n_el"] = n_el
            d["element"] = link.element
            mat = link.material
            d["mat"] = (mat.E, mat.G, mat.rho)
            props = {n: np.array([getattr(s, n) for s in link.sections], float)
                     for n in ("A", "Iy", "Iz", "J", "Ip", "shear_factor_y", "shear_factor_z")}
            d["props"] = props
            d["weight"] = mat.rho > 0.0
            tele = limb.joints[b.link_index].telescopic
            d["overlap"] = None if tele is None else (tele.rod_length, link)
        else:
            d["mass"] = float(link.mass)
            d["com"] = np.asarray(link.center_of_mass, float)
            d["inertia"] = np.asarray(link.inertia, float)
        bodies.append(d)
    body_index = {b.key: i for i, b in enumerate(sub.bodies)}

    def side(body, p):
        if body.kind == "platform":
            return _Side(-1, 0, False)
        dist = np.linalg.norm(body.nodes - p, axis=1)
        n = int(np.argmin(dist))
        return _Side(body_index[body.key], n, bool(body.kind == "elastic" and dist[n] <= NODE_TOL_M))

    joints = []
    for jc in sub.joints:
        joints.append(_JointS(cols=np.asarray(jc.cols), child=side(jc.child, jc.p),
                              parent=None if jc.parent is None else side(jc.parent, jc.p),
                              k=np.where(jc.spring_mask, jc.stiffness, 0.0),
                              rigid=np.flatnonzero(jc.rigid_mask), rows=np.asarray(jc.constraint_rows),
                              free_rot=np.asarray(jc.free_mask[3:])))
    curv = []
    keys = [j.key for j in sub.joints]
    for r, lab in enumerate(sub.labels):
        if lab.kind == "joint":
            continue
        bi = body_index[lab.body]
        ji = keys.index(lab.joint)
        # the link's start joint is link_index, its end joint link_index + 1
        node = 0 if ji == bi else -1
        curv.append((r, bi, node, ji))
    return LimbStructure(limb_index=limb_index, n_ext=6 + sub.n_dofs, bodies=bodies, joints=joints,
                         curvature=curv, m=sub.C.shape[0], joint_keys=tuple(keys), name=sub.name)


#: structures per (robot, limb index), built once (robots are immutable)
_STRUCT_CACHE: dict = {}


def _structure_for(robot, limb_index, make_sub):
    key = (id(robot), limb_index)
    hit = _STRUCT_CACHE.get(key)
    if hit is not None and hit[0]() is robot:
        return hit[1]
    st = limb_structure(robot, limb_index, make_sub())
    _STRUCT_CACHE[key] = (weakref.ref(robot), st)
    return st


# ---------------------------------------------------------------------- pose-dependent matrices

def _assemble_batch(robot, st: LimbStructure, bp, rows: np.ndarray):
    """Dense base-frame K, M (n, N, N), Fg (n, N, 3), C (n, m, N), the joint maps G (list of
    (n, 6, len(cols))) and a mask (n,) of the poses whose structure matches ``st``."""
    limb = robot.limbs[st.limb_index]
    bl = bp.limbs[st.limb_index]
    n = rows.size
    N = st.n_ext
    good = np.ones(n, bool)
    K = np.zeros((n, N, N))
    M = np.zeros((n, N, N))
    Fg = np.zeros((n, N, 3))
    C = np.zeros((n, st.m, N))
    start = bl.link_start[rows]
    end = bl.link_end[rows]
    R_link = bl.R_link[rows]
    nodes = []
    for li, (link, b) in enumerate(zip(limb.links, st.bodies)):
        s0, s1, R = start[:, li], end[:, li], R_link[:, li]
        if b["kind"] == "elastic":
            s = np.linspace(0.0, 1.0, b["n_nodes"])[:, None]
            nodes.append(s0[:, None, :] * (1.0 - s) + s1[:, None, :] * s)
            d = s1 - s0
            L = np.linalg.norm(d, axis=-1)
            ok_l = L > 0.0
            Ls = np.where(ok_l, L, 1.0)
            axis = d / Ls[:, None]
            ok_l &= np.abs(np.einsum("ni,ni->n", axis, R[:, :, 0]) - 1.0) <= 1e-9
            good &= ok_l
            n_el = b["n_el"]
            Le = np.repeat((Ls / n_el)[:, None], n_el, axis=1)       # (n, n_el)
            E_, G_, rho = b["mat"]
            p = b["props"]
            K_loc, M_loc = elements.beam_matrices_from_properties(
                b["element"], Le, E_, G_, rho, p["A"], p["Iy"], p["Iz"], p["J"], p["Ip"],
                p["shear_factor_y"], p["shear_factor_z"], rotary_inertia=ROTARY_INERTIA)
            Rr = np.where(ok_l[:, None, None], R, np.eye(3))[:, None]
            K_e = elements.rotate(K_loc, Rr)
            M_e = elements.rotate(M_loc, Rr)
            idx = b["idx"]
            for e in range(n_el):
                ix = idx[e]
                K[:, ix[:, None], ix[None, :]] += K_e[:, e]
                M[:, ix[:, None], ix[None, :]] += M_e[:, e]
            if b["weight"]:
                nd2 = idx.shape[1]
                rhoA = rho * p["A"]
                for c in range(3):
                    # g = e_c: g_local = R^T e_c = R[c, :]
                    q = rhoA[None, :, None] * Rr[:, :, c, :]            # (n, n_el, 3)
                    q = np.broadcast_to(q, (n, n_el, 3))
                    W = elements.distributed_load(b["element"], Le.reshape(-1), q.reshape(-1, 3))
                    W = elements.rotate_vector(W.reshape(n, n_el, nd2), Rr)
                    for e in range(n_el):
                        Fg[:, idx[e], c] += W[:, e]
            if b["overlap"] is not None:  # telescopic rod's inner part (rigid), at node 0
                rod_length, link_ = b["overlap"]
                m_o, c_o, I_o = overlap_inertia(link_, rod_length - Ls)
                com = s0 + np.einsum("nij,nj->ni", Rr[:, 0], c_o)
                I_c = Rr[:, 0] @ I_o @ np.swapaxes(Rr[:, 0], -1, -2)
                ix = b["first"] + np.arange(6)
                _add_rigid(M, Fg, ix, m_o, com, I_c, s0)
        else:
            node = s0
            nodes.append(node[:, None, :])
            com = node + np.einsum("nij,j->ni", R, b["com"])
            I_c = R @ b["inertia"] @ np.swapaxes(R, -1, -2)
            ix = b["first"] + np.arange(6)
            if b["mass"] or np.any(I_c):
                _add_rigid(M, Fg, ix, np.full(n, b["mass"]), com, I_c, node)
    p_ref = bp.p_ref[rows]
    p_j = bl.p_child[rows]
    R_s, R_s_rot = bl.R_spring[rows], bl.R_spring_rot[rows]
    Gs = []

    def side_map(sd: _Side, p):
        if sd.body < 0:
            return _rigid_map_b(p, p_ref), np.ones(n, bool)
        nd_ = nodes[sd.body]
        dist = np.linalg.norm(nd_ - p[:, None, :], axis=-1)
        nn = np.argmin(dist, axis=1)
        ident = (st.bodies[sd.body]["kind"] == "elastic") & (dist[np.arange(n), nn] <= NODE_TOL_M)
        same = (nn == (sd.node % nd_.shape[1])) & (ident == sd.identity)
        if sd.identity:
            A = np.broadcast_to(np.eye(6), (n, 6, 6))
        else:
            A = _rigid_map_b(p, nd_[:, sd.node])
        return A, same

    for j, js in enumerate(st.joints):
        p = p_j[:, j]
        A_c, same = side_map(js.child, p)
        good &= same
        if js.parent is not None:
            A_p, same = side_map(js.parent, p)
            good &= same
            A = np.concatenate([A_c, -A_p], axis=-1)
        else:
            A = A_c
        G = np.swapaxes(spring_block(R_s[:, j], R_s_rot[:, j]), -1, -2) @ A  # (n, 6, nc)
        Gs.append(G)
        cols = js.cols
        if np.any(js.k):
            Ks = np.swapaxes(G, -1, -2) @ (js.k[None, :, None] * G)
            K[:, cols[:, None], cols[None, :]] += Ks
        for d in js.rigid:
            C[:, js.rows[d], cols] = G[:, d]
    # zero-twist rows of curvature-18 links: exactly where the reference has them
    for bi, b in enumerate(st.bodies):
        if b["nd"] != 9:
            continue
        ax = R_link[:, bi, :, 0]
        for ji, node in ((bi, 0), (bi + 1, -1)):
            js = st.joints[ji]
            if js.free_rot.any():
                Af = R_s_rot[:, ji][:, :, js.free_rot]                  # (n, 3, n_free)
                spans = np.sum(np.einsum("nij,ni->nj", Af, ax) ** 2, axis=-1) >= 1.0 - 1e-9
            else:
                spans = np.zeros(n, bool)
            have = [r for (r, bb, nn, jj) in st.curvature if bb == bi and jj == ji]
            if have:
                good &= spans
                nn_ = node % b["n_nodes"]
                cdof = b["first"] + nn_ * 9 + 6 + np.arange(3)
                C[:, have[0], cdof] = ax
            else:
                good &= ~spans
    return K, M, Fg, C, Gs, good


def _add_rigid(M, Fg, ix, mass, com, I_c, node):
    """Add rigid bodies' 6x6 mass at ``node`` (n, 3) and their weight per unit gravity
    component to M (n, N, N) and Fg (n, N, 3) at dof ``ix`` (6,); ``mass`` (n,), ``com``
    (n, 3), ``I_c`` (n, 3, 3) about the CoM, base frame (batched
    :func:`pkm_ked.assembly.bodies.rigid_body_mass` and ``rigid_body_weight``)."""
    n = mass.shape[0]
    r = com - node
    H = _hat(r)
    m = mass[:, None, None]
    Mb = np.zeros((n, 6, 6))
    Mb[:, :3, :3] = m * np.eye(3)
    Mb[:, :3, 3:] = -m * H
    Mb[:, 3:, :3] = m * H
    rr = np.einsum("ni,ni->n", r, r)
    Mb[:, 3:, 3:] = I_c + m * (rr[:, None, None] * np.eye(3) - r[:, :, None] * r[:, None, :])
    M[:, ix[:, None], ix[None, :]] += Mb
    for c in range(3):
        f = np.zeros((n, 3))
        f[:, c] = mass
        Fg[:, ix[:3], c] += f
        Fg[:, ix[3:], c] += np.cross(r, f)


# ------------------------------------------------------------------------------ condensation

def _local_Q(st, p_ref, R_L, B):
    n = R_L.shape[0]
    N = st.n_ext
    Q = np.zeros((n, N, N))
    Q[:, :6, :6] = _rigid_map_b(p_ref, B) @ _block_rot(R_L)
    for k in range(6, N, 3):
        Q[:, k:k + 3, k:k + 3] = R_L
    return Q


def _chol_ok(A: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
    """Batched Cholesky factors and a mask of the poses where it succeeds."""
    n = A.shape[0]
    try:
        return np.linalg.cholesky(A), np.ones(n, bool)
    except np.linalg.LinAlgError:
        pass
    ok = np.zeros(n, bool)
    Lf = np.zeros_like(A)
    for i in range(n):
        try:
            Lf[i] = np.linalg.cholesky(A[i])
            ok[i] = True
        except np.linalg.LinAlgError:
            pass
    return Lf, ok


def recondense_batch(robot, limb_index: int, bp, rows: np.ndarray, *, modes: bool,
                     n_modes: int | None, structure: LimbStructure | None = None):
    """Condense limb ``limb_index`` at the poses ``rows`` of ``bp`` batched.

    Returns ``(data, done, n_internal)``: ``data`` a dict of arrays (len(rows), ...) with the fields of
    :class:`.batch_limbs.LimbCondensed` (``omega2``/``M_eb`` truncated to ``n_modes``; NaN
    rows where not done) and ``done`` (len(rows),) bool — the poses not done are for the
    per-pose path (see the module doc); ``n_internal`` the reduced internal dof (all
    fixed-interface modes)."""
    rows = np.asarray(rows, dtype=int)
    n = rows.size
    if structure is None:
        def make_sub():
            from .core import _limb_state
            i = int(rows[0])
            platform = Body(key="platform", kind="platform", first_dof=0, nodes=bp.p_ref[i][None, :])
            return assemble_limb(robot, robot.limbs[limb_index], _limb_state(robot, bp, limb_index, i),
                                 platform, 6)
        structure = _structure_for(robot, limb_index, make_sub)
    st = structure
    bl = bp.limbs[limb_index]
    K0, M0, Fg0, C0, Gs, good = _assemble_batch(robot, st, bp, rows)
    p_ref = bp.p_ref[rows]
    R_L = bl.R_limb[rows]
    B = bl.p_child[rows, -1]
    Q = _local_Q(st, p_ref, R_L, B)
    Qt = np.swapaxes(Q, -1, -2)
    K = Qt @ K0 @ Q
    M = Qt @ M0 @ Q
    C = C0 @ Q
    Fg = Qt @ Fg0 @ R_L
    K = 0.5 * (K + np.swapaxes(K, -1, -2))
    M = 0.5 * (M + np.swapaxes(M, -1, -2))
    i_, s_ = slice(0, 6), slice(6, None)
    N = st.n_ext
    n_s = N - 6
    m = st.m
    C_i, C_s = C[:, :, i_], C[:, :, s_]
    if m:
        Qf, Rf = np.linalg.qr(np.swapaxes(C_s, -1, -2), mode="complete")
        R1 = Rf[:, :m, :m]
        d = np.abs(np.einsum("nii->ni", R1))
        scale = np.maximum(np.max(np.abs(C_s), axis=(1, 2)), 1e-300)
        good &= np.all(d > 1e-10 * scale[:, None], axis=1)
        R1 = np.where(good[:, None, None], R1, np.eye(m))
        Q1, Z = Qf[:, :, :m], Qf[:, :, m:]
        U_p = -Q1 @ np.linalg.solve(np.swapaxes(R1, -1, -2), C_i)
    else:
        Q1 = np.zeros((n, n_s, 0))
        R1 = np.zeros((n, 0, 0))
        Z = np.broadcast_to(np.eye(n_s), (n, n_s, n_s))
        U_p = np.zeros((n, n_s, 6))
    Zt = np.swapaxes(Z, -1, -2)
    K_ss, K_si, K_ii, K_is = K[:, s_, s_], K[:, s_, i_], K[:, i_, i_], K[:, i_, s_]
    F_s, F_i = Fg[:, s_], Fg[:, i_]
    Kzz = Zt @ K_ss @ Z
    Kzz = 0.5 * (Kzz + np.swapaxes(Kzz, -1, -2))
    eye_z = np.eye(Kzz.shape[-1])
    Kzz = np.where(good[:, None, None], Kzz, eye_z)
    _, ok_k = _chol_ok(Kzz)
    good &= ok_k
    Kzz = np.where(good[:, None, None], Kzz, eye_z)
    Y_w = -np.linalg.solve(Kzz, Zt @ (K_ss @ U_p + K_si))
    Y_g = np.linalg.solve(Kzz, Zt @ F_s)
    X_w = Z @ Y_w + U_p
    X_g = Z @ Y_g

    def lam(r):
        if not m:
            return np.zeros((n, 0, r.shape[-1]))
        return np.linalg.solve(R1, np.swapaxes(Q1, -1, -2) @ r)

    L_w = lam(-(K_ss @ X_w + K_si))
    L_g = lam(F_s - K_ss @ X_g)
    C_it = np.swapaxes(C_i, -1, -2)
    K_w = K_ii + K_is @ X_w + C_it @ L_w
    K_w = 0.5 * (K_w + np.swapaxes(K_w, -1, -2))
    f0 = K_is @ X_g + C_it @ L_g - F_i
    U_w = np.concatenate([np.broadcast_to(np.eye(6), (n, 6, 6)), X_w], axis=1)
    U_g = np.concatenate([np.zeros((n, 6, 3)), X_g], axis=1)
    T6t = np.swapaxes(_block_rot(R_L), -1, -2)
    R_s, R_s_rot = bl.R_spring[rows], bl.R_spring_rot[rows]
    H, E = [], []
    for j, js in enumerate(st.joints):
        Gq = Gs[j] @ Q[:, js.cols, :]
        sw = js.k[None, :, None] * (Gq @ U_w)
        sg = js.k[None, :, None] * (Gq @ U_g)
        if js.rigid.size:
            sw[:, js.rigid] += L_w[:, js.rows[js.rigid]]
            sg[:, js.rigid] += L_g[:, js.rows[js.rigid]]
        A = T6t @ spring_block(R_s[:, j], R_s_rot[:, j])
        H.append(-A @ sw)
        E.append(-A @ sg)
    H = np.stack(H, axis=1)
    E = np.stack(E, axis=1)
    nz = Kzz.shape[-1]
    if modes and nz:
        M_ss, M_si, M_ii, M_is = M[:, s_, s_], M[:, s_, i_], M[:, i_, i_], M[:, i_, s_]
        Mzz = Zt @ M_ss @ Z
        Mzz = 0.5 * (Mzz + np.swapaxes(Mzz, -1, -2))
        Mzz = np.where(good[:, None, None], Mzz, eye_z)
        Lm, ok_m = _chol_ok(Mzz)
        good &= ok_m
        Lm = np.where(good[:, None, None], Lm, eye_z)
        # Lm^-1 Kzz Lm^-T
        Li = np.linalg.solve(Lm, np.broadcast_to(eye_z, Lm.shape))
        Asym = Li @ Kzz @ np.swapaxes(Li, -1, -2)
        Asym = 0.5 * (Asym + np.swapaxes(Asym, -1, -2))
        w2, V = np.linalg.eigh(Asym)
        Phi = np.swapaxes(Li, -1, -2) @ V
        Psi = Z @ Phi
        M_bb = M_ii + M_is @ X_w + np.swapaxes(X_w, -1, -2) @ M_si + np.swapaxes(X_w, -1, -2) @ M_ss @ X_w
        M_bb = 0.5 * (M_bb + np.swapaxes(M_bb, -1, -2))
        M_eb = np.swapaxes(Psi, -1, -2) @ (M_ss @ X_w + M_si)
        if n_modes is not None and n_modes < nz:
            w2 = w2[:, :n_modes]
            M_eb = M_eb[:, :n_modes]
    else:
        w2 = np.zeros((n, 0))
        M_bb = np.zeros((n, 6, 6))
        M_eb = np.zeros((n, 0, 6))
    data = {"K_w": K_w, "f0": f0, "H": H, "E": E, "M_bb": M_bb, "omega2": w2, "M_eb": M_eb}
    for v in data.values():
        v[~good] = np.nan
    return data, good, nz
