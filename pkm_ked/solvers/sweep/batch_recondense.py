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
3. the condensation itself, :func:`.batch_limbs.condense_batch` (the one every limb
   condensation goes through): the limb-frame transform Q, a complete QR of the
   constraint's limb-dof part per pose, the condensation onto the interface, the reaction
   maps, the fixed-interface modes and, on request, the recovery pieces.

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
from .batch_limbs import FIELDS, JointMap, condense_batch, local_transforms
from .batch_kinematics import hat_b

__all__ = ["LimbStructure", "limb_structure", "recondense_batch", "FIELDS"]



def _rigid_map_b(p: np.ndarray, p_n: np.ndarray) -> np.ndarray:
    """Batched :func:`pkm_ked.assembly.dofs.rigid_map`: (..., 6, 6)."""
    d = p - p_n
    A = np.zeros(d.shape[:-1] + (6, 6))
    A[..., np.arange(6), np.arange(6)] = 1.0
    A[..., :3, 3:] = -hat_b(d)
    return A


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
    H = hat_b(r)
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

def recondense_batch(robot, limb_index: int, bp, rows: np.ndarray, *, modes: bool,
                     n_modes: int | None, structure: LimbStructure | None = None,
                     recovery: bool = False):
    """Condense limb ``limb_index`` at the poses ``rows`` of ``bp`` batched.

    Returns ``(data, done, n_internal)``: ``data`` a dict of arrays (len(rows), ...) with the fields of
    :class:`.batch_limbs.LimbCondensed` (``omega2``/``M_eb`` truncated to ``n_modes``; NaN
    rows where not done; the recovery pieces too with ``recovery``) and ``done`` (len(rows),) bool — the poses not done are for the
    per-pose path (see the module doc); ``n_internal`` the reduced internal dof (all
    fixed-interface modes)."""
    rows = np.asarray(rows, dtype=int)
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
    R_L = bl.R_limb[rows]
    Q = local_transforms(st.n_ext, bp.p_ref[rows], R_L, bl.p_child[rows, -1])
    R_s, R_s_rot = bl.R_spring[rows], bl.R_spring_rot[rows]
    joints = [JointMap(cols=js.cols, G=Gs[j], k=js.k, rigid=js.rigid, rows=js.rows,
                       T=spring_block(R_s[:, j], R_s_rot[:, j])) for j, js in enumerate(st.joints)]
    data, status = condense_batch(K0, M0, C0, Fg0, Q, R_L, joints, modes=modes, n_modes=n_modes,
                                  recovery=recovery)
    good &= status == 0
    for v in data.values():
        v[~good] = np.nan
    return data, good, st.n_ext - 6 - st.m
