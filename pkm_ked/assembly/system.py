"""The constrained system on its null space, factorized once, with the mechanism check.

K_r = Z^T K Z is symmetric positive semi-definite; it is singular exactly when the robot
has a zero-energy mode (a mechanism). Because beams, rigid links and the platform have no
zero-energy deformation other than rigid motion, a zero-energy mode is a rigid motion of
every body that leaves every spring and every rigid joint direction unstretched: the null
space of the small *kinematic* matrix J = G_joints R_bodies (joint relative displacements of
the bodies' rigid motions, rotations scaled by the model's size so that J is dimensionless).
That test (:func:`mechanism_modes`) does not depend on stiffness values or on the mesh, so
it separates a mechanism from a stiff or finely meshed structure; its singular values are
compared with ``tolerances.singular_rcond``. The modes found name the limb and the body that
carry them, with a hint (:func:`diagnose_mechanism`).

K_r is then factorized by sparse LU (:func:`scipy.sparse.linalg.splu`) in symmetric mode
without pivoting (an LDL^T factorization for a positive definite matrix); ``pivot_ratio``,
the smallest pivot over its diagonal entry, is kept as a conditioning indicator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..errors import SolverError
from ..model.robot import DIRECTIONS
from ..tolerances import tolerances as _tol
from .constraints import Elimination, eliminate
from .dofs import rigid_map

__all__ = ["ReducedSystem", "reduce", "mechanism_modes", "rigid_motion_basis", "diagnose_mechanism",
           "DENSE_DIAGNOSIS_MAX"]

#: up to this many reduced dof the zero-energy modes are computed densely
DENSE_DIAGNOSIS_MAX = 4000


@dataclass
class ReducedSystem:
    """The assembly's stiffness on the constraints' null space, factorized.

    ``elim``: u = Z y; ``K_r`` (n_r, n_r) CSC; ``lu``: its factorization; ``pivot_ratio``:
    the smallest LDL^T pivot over its diagonal entry.
    """

    asm: object
    elim: Elimination
    K_r: sp.csc_matrix
    lu: object
    pivot_ratio: float

    @property
    def Z(self) -> sp.csr_matrix:
        return self.elim.Z

    def solve(self, F: np.ndarray, *, refine: int = 2) -> np.ndarray:
        """Displacements u (n,) or (n, k) under loads F (n,) or (n, k): K_r y = Z^T F, u = Z y,
        with up to ``refine`` steps of iterative refinement."""
        F = np.asarray(F, dtype=float)
        Fr = self.Z.T @ F
        y = self.lu.solve(Fr)
        scale = np.linalg.norm(Fr) or 1.0
        for _ in range(refine):
            r = Fr - self.K_r @ y
            if np.linalg.norm(r) <= 1e-14 * scale:
                break
            y = y + self.lu.solve(r)
        u = self.Z @ y
        if not np.all(np.isfinite(u)):
            raise SolverError("the solution is not finite (an ill-conditioned or singular "
                              "stiffness); check the springs and sections for extreme values")
        return u


def reduce(asm, *, tol: float | None = None) -> ReducedSystem:
    """Eliminate the rigid constraints of ``asm`` and factorize; raise SolverError for a
    mechanism (naming the limb and body) or for dependent rigid constraints."""
    tol = _tol.singular_rcond if tol is None else tol
    elim = eliminate(asm.C, n_protected=6, labels=asm.constraints)
    modes = mechanism_modes(asm, tol)
    if modes.shape[1]:
        raise diagnose_mechanism(asm, [m for m in modes.T])
    Z = elim.Z
    K_r = sp.csc_matrix(Z.T @ asm.K @ Z)
    K_r = sp.csc_matrix((K_r + K_r.T) * 0.5)
    diag = K_r.diagonal()
    try:
        if np.any(diag <= 0.0):
            raise RuntimeError("zero diagonal")
        lu = splu(K_r, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    except RuntimeError:
        raise diagnose_mechanism(asm, _dense_modes(asm, elim, K_r)) from None
    order = np.argsort(lu.perm_c)
    ratio = lu.U.diagonal() / diag[order]
    worst = float(np.min(ratio)) if ratio.size else 1.0
    if not np.isfinite(worst) or worst <= 0.0:
        raise diagnose_mechanism(asm, _dense_modes(asm, elim, K_r))
    return ReducedSystem(asm=asm, elim=elim, K_r=K_r, lu=lu, pivot_ratio=worst)


def rigid_motion_basis(asm) -> tuple[np.ndarray, float]:
    """R (n, 6 n_bodies): column 6 b + k is body b's rigid motion (translation k < 3 of 1 m,
    or rotation k - 3 of 1/L rad about its origin, L = :func:`_char_length`) as a dof field
    (curvatures zero). Returns (R, L)."""
    L = _char_length(asm)
    R = np.zeros((asm.n_dofs, 6 * len(asm.bodies)))
    for ib, b in enumerate(asm.bodies):
        for i, x in enumerate(b.nodes):
            A = rigid_map(x, b.origin)
            A[:, 3:] /= L
            R[b.node_dof(i), 6 * ib:6 * ib + 6] = A
    return R, L


def mechanism_modes(asm, tol: float | None = None) -> np.ndarray:
    """Zero-energy modes (n, k) of the assembly (k = 0: none), from the kinematic matrix of
    the module docstring: rigid body motions with every spring and rigid direction of every
    joint unstretched, to a relative singular value ``tol`` (``tolerances.singular_rcond``)."""
    tol = _tol.singular_rcond if tol is None else tol
    R, L = rigid_motion_basis(asm)
    rows = []
    for j in asm.joints:
        used = j.rigid_mask | (j.spring_mask & (j.stiffness > 0))
        G = j.G * np.where(np.arange(6) >= 3, L, 1.0)[:, None]
        rows.append(G[used] @ R[j.cols])
    J = np.vstack(rows) if rows else np.zeros((0, R.shape[1]))
    if J.shape[0] == 0:
        return R
    _, sv, Vt = np.linalg.svd(J, full_matrices=True)
    smax = sv[0] if sv.size and sv[0] > 0 else 1.0
    rank = int(np.sum(sv > tol * smax))
    null = Vt[rank:].T
    if null.shape[1] > 1:
        # localize the basis: unit value at one pivot coordinate per mode, zero at the others'
        _, _, piv = sla.qr(null.T, pivoting=True, mode="economic")
        null = null @ np.linalg.inv(null[piv[:null.shape[1]]])
    return R @ null


# --------------------------------------------------------------------------------- diagnosis

def _char_length(asm) -> float:
    pts = np.vstack([b.nodes for b in asm.bodies])
    span = float(np.max(np.linalg.norm(pts - pts.mean(axis=0), axis=1))) if len(pts) > 1 else 0.0
    return span if span > 0 else 1.0


def _body_shares(asm, u: np.ndarray, L: float) -> dict[str, float]:
    """Share of |mode|^2 (rotations times L, curvatures times L^2) carried by each body."""
    shares = {}
    for b in asm.bodies:
        x = u[b.dofs].reshape(b.n_nodes, b.node_dofs).copy()
        x[:, 3:6] *= L
        if b.node_dofs == 9:
            x[:, 6:] *= L * L
        shares[b.key] = float(np.sum(x * x))
    tot = sum(shares.values()) or 1.0
    return {k: v / tot for k, v in shares.items()}


def _body_motion(b, u: np.ndarray):
    """Mean translation and rotation (3,), (3,) of a body in a mode."""
    x = u[b.dofs].reshape(b.n_nodes, b.node_dofs)
    return x[:, :3].mean(axis=0), x[:, 3:6].mean(axis=0)


def _joints_of(asm, body_key):
    return [j for j in asm.joints
            if j.child.key == body_key or (j.parent is not None and j.parent.key == body_key)]


def _closest_direction(jc, axis, rotational: bool) -> str:
    d = (jc.R_base_spring_rot if rotational else jc.R_base_spring).T @ axis
    k = int(np.argmax(np.abs(d)))
    return DIRECTIONS[3 * rotational + k]


def _hint(asm, body, u, L, moving=()) -> tuple[str, str]:
    """(description, hint) of a body's motion in a zero-energy mode; ``moving``: the keys of
    every body the mode moves (their joints are listed in the hint)."""
    t, r = _body_motion(body, u)
    joints = _joints_of(asm, body.key)
    jnames = ", ".join(j.key for j in joints)
    nr, nt = np.linalg.norm(r), np.linalg.norm(t)
    if body.kind != "platform" and body.n_nodes >= 1 and nr * L > 1e-3 * nt and nr > 0:
        axis_r = r / nr
        nodes = body.nodes
        if nodes.shape[0] > 1 or body.kind == "rigid":
            # the link's axis: its first and last joint centres
            pts = [j.p for j in joints]
            if len(pts) >= 2 and np.linalg.norm(pts[-1] - pts[0]) > 0:
                link_axis = (pts[-1] - pts[0]) / np.linalg.norm(pts[-1] - pts[0])
                if abs(float(axis_r @ link_axis)) > 0.99:
                    dirs = ", ".join(f"{j.key} {_closest_direction(j, link_axis, True)}"
                                     for j in joints)
                    return ("spins freely about its own axis (the line through its joints "
                            f"{jnames})",
                            "no joint restrains that rotation: give one of its joints a spring "
                            f"or a rigid direction about the axis ({dirs}; e.g. the U joint's "
                            "locked rotation of a leg, or the revolute joint's torsion spring)")
    what = []
    if nt > 1e-3 * nr * L:
        what.append(f"translates along {np.round(t / nt, 3).tolist()}")
    if nr * L > 1e-3 * nt:
        what.append(f"rotates about {np.round(r / nr, 3).tolist()}")
    seen: dict[str, object] = {}
    for k in (body.key, *moving):
        for j in _joints_of(asm, k):
            seen.setdefault(j.key, j)
    around = list(seen.values())
    free = "; ".join(f"{j.key} free: {' '.join(j.directions(j.free_mask))}"
                     for j in around if j.free_mask.any())
    return (" and ".join(what) or "moves",
            "a freedom of the joints of the moving bodies is restrained by no spring, rigid "
            f"direction or elastic link ({free or 'none is free'}): give one of them a "
            "spring or make it rigid")


def _dense_modes(asm, elim: Elimination, K_r, tol: float = 1e-12) -> list[np.ndarray]:
    """Zero-energy modes of K_r computed densely (Jacobi-scaled eigenvalues), as dof fields;
    the softest one when none is below ``tol`` (small models only)."""
    n_r = K_r.shape[0]
    if n_r > DENSE_DIAGNOSIS_MAX:
        return []
    Kd = K_r.toarray()
    dg = np.diag(Kd).copy()
    s = 1.0 / np.sqrt(np.where(dg > 0.0, dg, 1.0))
    w, V = sla.eigh(s[:, None] * Kd * s[None, :])
    big = max(float(w[-1]), 1.0)
    idx = np.flatnonzero(w < tol * big)
    if idx.size == 0:
        idx = np.array([0])
    return [np.asarray(elim.Z @ (s * V[:, i])).ravel() for i in idx[:6]]


def diagnose_mechanism(asm, modes) -> SolverError:
    """A SolverError that names the limb and body carrying each zero-energy mode (dof fields
    (n,)), with a hint; ``err.limbs`` lists the limbs."""
    L = _char_length(asm)
    if not modes:
        return SolverError("the stiffness matrix is singular (a mechanism), but its zero-energy "
                           "mode could not be isolated; check the joints' free directions")
    lines = []
    named: list[str] = []
    for u in modes[:6]:
        shares = _body_shares(asm, u, L)
        moving = {k: v for k, v in shares.items() if v > 0.05}
        limbs = list(dict.fromkeys(asm.body(k).limb for k in moving if asm.body(k).limb))
        others = {k: v for k, v in moving.items() if k != "platform"}
        key = max(others, key=others.get) if others else "platform"
        body = asm.body(key)
        carried = ", ".join(f"{k} {100 * v:.0f}%" for k, v in
                            sorted(moving.items(), key=lambda kv: -kv[1]))
        if "platform" in moving and moving["platform"] >= max(moving.values()) - 1e-12:
            desc, hint = _hint(asm, asm.platform, u, L, moving)
            where = "the platform" + (" with limb" + ("s " if len(limbs) > 1 else " ")
                                      + ", ".join(repr(x) for x in limbs) if limbs else "")
        else:
            desc, hint = _hint(asm, body, u, L, moving)
            where = f"limb {body.limb!r}, body {body.key!r}"
        lines.append(f"{where} {desc} (mode carried by: {carried})\n    hint:     {hint}")
        named.extend(limbs)
    n = len(modes)
    head = (f"the robot is a mechanism at this pose: {n} zero-energy mode{'s' if n > 1 else ''} "
            "of the stiffness (a load along it finds no resistance)")
    err = SolverError(head + "\n  " + "\n  ".join(lines))
    err.limbs = tuple(dict.fromkeys(named))
    return err
