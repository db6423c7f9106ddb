"""The constrained system on its null space, factorized once, with the mechanism check.

K_r = Z^T K Z is symmetric positive semi-definite; it is singular exactly when the robot
has a zero-energy mode (a mechanism). It is factorized by sparse LU
(:func:`scipy.sparse.linalg.splu`) in symmetric mode without pivoting, which for a positive
definite matrix is an LDL^T factorization: pivot d_i over the matrix's diagonal entry
K_ii (scale-free: the ratio is invariant under a change of units of any dof) falls to
round-off for a zero-energy mode. A ratio below ``tolerances.zero_eigenvalue_rel`` is a
mechanism: :func:`diagnose_mechanism` then finds the zero-energy modes (densely, when the
model is small) and names the limb and the body that carry them, with a hint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..errors import SolverError
from ..model import DIRECTIONS
from ..tolerances import tolerances as _tol
from .constraints import Elimination, eliminate

__all__ = ["ReducedSystem", "reduce", "diagnose_mechanism", "DENSE_DIAGNOSIS_MAX"]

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
    tol = _tol.zero_eigenvalue_rel if tol is None else tol
    elim = eliminate(asm.C, n_protected=6, labels=asm.constraints)
    Z = elim.Z
    K_r = sp.csc_matrix(Z.T @ asm.K @ Z)
    K_r = sp.csc_matrix((K_r + K_r.T) * 0.5)
    diag = K_r.diagonal()
    if np.any(diag <= 0.0):
        raise diagnose_mechanism(asm, elim, K_r, tol)
    try:
        lu = splu(K_r, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    except RuntimeError:
        raise diagnose_mechanism(asm, elim, K_r, tol) from None
    order = np.argsort(lu.perm_c)
    d = lu.U.diagonal()
    ratio = d / diag[order]
    worst = float(np.min(ratio)) if ratio.size else 1.0
    if not np.isfinite(worst) or worst < tol:
        raise diagnose_mechanism(asm, elim, K_r, tol, suspect=int(order[int(np.argmin(ratio))]))
    return ReducedSystem(asm=asm, elim=elim, K_r=K_r, lu=lu, pivot_ratio=worst)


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
    d = jc.R_base_spring.T @ axis
    k = int(np.argmax(np.abs(d)))
    return DIRECTIONS[3 * rotational + k]


def _hint(asm, body, u, L) -> tuple[str, str]:
    """(description, hint) of a body's motion in a zero-energy mode."""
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
    if nt > 0:
        what.append(f"translates along {np.round(t / nt, 3).tolist()}")
    if nr > 0:
        what.append(f"rotates about {np.round(r / nr, 3).tolist()}")
    free = "; ".join(f"{j.key} free: {' '.join(j.directions(j.free_mask)) or '-'}" for j in joints)
    return (" and ".join(what) or "moves",
            "a freedom of its joints is restrained by no spring, rigid direction or elastic "
            f"link ({free}): give one of them a spring or make it rigid")


def diagnose_mechanism(asm, elim: Elimination, K_r, tol: float, suspect: int | None = None
                       ) -> SolverError:
    """A SolverError that names the limb and body carrying the zero-energy mode(s)."""
    Z = elim.Z
    n_r = K_r.shape[0]
    L = _char_length(asm)
    modes = []
    if n_r <= DENSE_DIAGNOSIS_MAX:
        Kd = K_r.toarray()
        dg = np.diag(Kd).copy()
        zero = dg <= 0.0
        s = np.where(zero, 1.0, 1.0 / np.sqrt(np.where(zero, 1.0, dg)))
        S = s[:, None] * Kd * s[None, :]
        w, V = sla.eigh(S)
        big = max(float(w[-1]), 1.0)
        idx = np.flatnonzero(w < max(tol, 1e3 * np.finfo(float).eps) * big)
        for i in idx[:6]:
            modes.append(np.asarray(Z @ (s * V[:, i])).ravel())
    elif suspect is not None:
        y = np.zeros(n_r)
        y[suspect] = 1.0
        modes.append(np.asarray(Z @ y).ravel())
    if not modes:
        return SolverError("the stiffness matrix is singular (a mechanism), but its zero-energy "
                           "mode could not be isolated; check the joints' free directions")
    lines = []
    named = []
    for u in modes:
        shares = _body_shares(asm, u, L)
        key = max(shares, key=shares.get)
        body = asm.body(key)
        if body.kind == "platform":
            # name the limb body that moves most with the platform
            others = {k: v for k, v in shares.items() if k != "platform"}
            if others and max(others.values()) > 0.05:
                key = max(others, key=others.get)
                body = asm.body(key)
        desc, hint = _hint(asm, body, u, L)
        carried = ", ".join(f"{k} {100 * v:.0f}%" for k, v in
                            sorted(shares.items(), key=lambda kv: -kv[1]) if v > 0.05)
        where = f"limb {body.limb!r}, body {body.key!r}" if body.limb else "the platform"
        lines.append(f"{where} {desc} (mode carried by: {carried})\n    hint:     {hint}")
        named.append(body.limb)
    n = len(modes)
    head = (f"the robot is a mechanism at this pose: {n} zero-energy mode{'s' if n > 1 else ''} "
            "of the stiffness (a load along it finds no resistance)")
    err = SolverError(head + "\n  " + "\n  ".join(lines))
    err.limbs = tuple(dict.fromkeys(x for x in named if x))
    return err
