"""Limbs condensed onto their interface with the platform, in the limb's own frame.

A limb substructure (:class:`pkm_ked.assembly.LimbSubstructure`, extended dof
``[platform (6) | limb dof]``) is expressed in *local* coordinates: the interface dof are the
platform's displacement at the limb's closing-joint centre B, in the limb frame
(w = blockdiag(R_L, R_L)^T rigid_map(B, p_ref) u_ref), the limb's nodal dof are rotated into
the limb frame (every 3-block by R_L^T), and gravity is taken per unit component in the limb
frame. With the limb's rigid constraints C u = 0 eliminated exactly on the null space of their
limb-dof part (an orthonormal basis from a complete QR factorization of C_s^T), the limb is
condensed onto w:

* the interface stiffness ``K_w`` (6, 6) and the interface force ``f0`` (6, 3) per unit local
  gravity with w = 0: the limb pushes on the platform with -(K_w w + f0 g_L);
* the *reaction maps*: the reaction (force, moment; limb frame) of joint j is
  ``H[j] @ w + E[j] @ g_L`` — the wrench its base-side body exerts on its platform-side body,
  the convention of :func:`pkm_ked.solvers.static.reactions_from`;
* the Craig-Bampton data: the Guyan interface mass ``M_bb`` (6, 6), the fixed-interface
  eigenvalues ``omega2`` (ascending) and their mass coupling to the interface ``M_eb``
  (n_modes, 6) with mass-normalized modes.

A limb whose internal geometry does not change with the pose (in its frame) has the same
condensed data at every pose: it is condensed once and only rotated per pose (see
:mod:`pkm_ked.solvers.sweep.core`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ...assembly.dofs import rigid_map
from ...errors import SolverError

__all__ = ["LimbCondensed", "condense_limb", "local_transform", "same_condensed"]


@dataclass
class LimbCondensed:
    """One limb condensed in its frame (see the module doc). ``joint_keys`` in limb order;
    ``n_internal``: reduced internal dof (all fixed-interface modes)."""

    name: str
    joint_keys: tuple
    K_w: np.ndarray
    f0: np.ndarray
    H: np.ndarray
    E: np.ndarray
    M_bb: np.ndarray
    omega2: np.ndarray
    M_eb: np.ndarray
    n_internal: int

    def truncated(self, n_modes: int | None) -> "LimbCondensed":
        """The same with only the ``n_modes`` lowest fixed-interface modes (None: all)."""
        if n_modes is None or n_modes >= self.omega2.shape[-1]:
            return self
        return LimbCondensed(self.name, self.joint_keys, self.K_w, self.f0, self.H, self.E,
                             self.M_bb, self.omega2[..., :n_modes], self.M_eb[..., :n_modes, :],
                             self.n_internal)


def local_transform(sub, p_ref: np.ndarray, R_L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Q (n_ext, n_ext) with u_ext(base) = Q @ u_local (see the module doc)."""
    n_ext = 6 + sub.n_dofs
    Q = np.zeros((n_ext, n_ext))
    T6 = np.zeros((6, 6))
    T6[:3, :3] = T6[3:, 3:] = R_L
    Q[:6, :6] = rigid_map(p_ref, B) @ T6
    for k in range(6, n_ext, 3):
        Q[k:k + 3, k:k + 3] = R_L
    return Q


def _ext(sub, cols: np.ndarray) -> np.ndarray:
    cols = np.asarray(cols)
    return np.where(cols < 6, cols, cols - sub.first_dof + 6)


def condense_limb(sub, p_ref, R_L, B, *, modes: bool = True) -> LimbCondensed:
    """Condense limb substructure ``sub`` (base frame, platform dof at ``p_ref``) in its frame
    ``R_L`` onto the interface at ``B`` (its closing joint centre). Raises SolverError when
    the limb's constraints cannot be eliminated on its own dof (a rigid constraint acting on
    the platform alone) or the limb moves freely with its interface held."""
    Q = local_transform(sub, p_ref, R_L, B)
    K = Q.T @ sub.K.toarray() @ Q
    M = Q.T @ sub.M.toarray() @ Q
    C = sub.C.toarray() @ Q
    Fg = Q.T @ sub.F_gravity_unit @ R_L
    K = 0.5 * (K + K.T)
    M = 0.5 * (M + M.T)
    i, s = slice(0, 6), slice(6, None)
    n_s = K.shape[0] - 6
    m = C.shape[0]
    C_i, C_s = C[:, i], C[:, s]
    if m:
        Qf, Rf = sla.qr(C_s.T, mode="full")
        d = np.abs(np.diag(Rf[:m, :m]))
        scale = max(float(np.max(np.abs(C_s), initial=0.0)), 1e-300)
        if np.any(d <= 1e-10 * scale):
            raise SolverError(f"limb {sub.name!r}: a rigid constraint does not involve the "
                              "limb's own dof; it cannot be condensed on its own")
        Q1, Z = Qf[:, :m], Qf[:, m:]
        R1 = Rf[:m, :m]
        U_p = -Q1 @ sla.solve_triangular(R1, C_i, trans="T")  # (n_s, 6)
    else:
        Q1 = np.zeros((n_s, 0))
        R1 = np.zeros((0, 0))
        Z = np.eye(n_s)
        U_p = np.zeros((n_s, 6))
    K_ss, K_si, K_ii = K[s, s], K[s, i], K[i, i]
    F_s, F_i = Fg[s], Fg[i]
    Kzz = Z.T @ K_ss @ Z
    Kzz = 0.5 * (Kzz + Kzz.T)
    try:
        cf = sla.cho_factor(Kzz)
    except np.linalg.LinAlgError:
        raise SolverError(f"limb {sub.name!r} moves freely with its platform interface held "
                          "(a mechanism inside the limb)") from None
    Y_w = -sla.cho_solve(cf, Z.T @ (K_ss @ U_p + K_si))
    Y_g = sla.cho_solve(cf, Z.T @ F_s)
    X_w = Z @ Y_w + U_p
    X_g = Z @ Y_g

    def lam(r):
        return sla.solve_triangular(R1, Q1.T @ r) if m else np.zeros((0, r.shape[1]))

    L_w = lam(-(K_ss @ X_w + K_si))
    L_g = lam(F_s - K_ss @ X_g)
    K_w = K_ii + K[i, s] @ X_w + C_i.T @ L_w
    K_w = 0.5 * (K_w + K_w.T)
    f0 = K[i, s] @ X_g + C_i.T @ L_g - F_i
    # reaction maps
    U_w = np.vstack([np.eye(6), X_w])
    U_g = np.vstack([np.zeros((6, 3)), X_g])
    T6 = np.zeros((6, 6))
    T6[:3, :3] = T6[3:, 3:] = R_L
    H, E = [], []
    for jc in sub.joints:
        Qc = Q[_ext(sub, jc.cols)]
        Gq = jc.G @ Qc
        k = np.where(jc.spring_mask, jc.stiffness, 0.0)
        rig = np.flatnonzero(jc.constraint_rows >= 0)
        sw = k[:, None] * (Gq @ U_w)
        sg = k[:, None] * (Gq @ U_g)
        if rig.size:
            sw[rig] += L_w[jc.constraint_rows[rig]]
            sg[rig] += L_g[jc.constraint_rows[rig]]
        Ts = jc.T()
        A = T6.T @ Ts
        H.append(-A @ sw)
        E.append(-A @ sg)
    if modes and Z.shape[1]:
        M_ss, M_si, M_ii = M[s, s], M[s, i], M[i, i]
        Mzz = Z.T @ M_ss @ Z
        Mzz = 0.5 * (Mzz + Mzz.T)
        try:
            w2, Phi = sla.eigh(Kzz, Mzz)
        except np.linalg.LinAlgError:
            mu, Phi = sla.eigh(Mzz, Kzz)
            keep = mu > 0
            mu, Phi = mu[keep][::-1], Phi[:, keep][:, ::-1]
            Phi = Phi / np.sqrt(np.einsum("ij,ij->j", Phi, Mzz @ Phi))
            w2 = 1.0 / mu
        Psi = Z @ Phi
        M_bb = M_ii + M[i, s] @ X_w + X_w.T @ M_si + X_w.T @ M_ss @ X_w
        M_bb = 0.5 * (M_bb + M_bb.T)
        M_eb = Psi.T @ (M_ss @ X_w + M_si)
    else:
        w2 = np.zeros(0)
        M_bb = np.zeros((6, 6))
        M_eb = np.zeros((0, 6))
    return LimbCondensed(name=sub.name, joint_keys=tuple(j.key for j in sub.joints), K_w=K_w, f0=f0,
                         H=np.array(H), E=np.array(E), M_bb=M_bb, omega2=np.asarray(w2),
                         M_eb=M_eb, n_internal=int(Z.shape[1]))


def _rel(a: np.ndarray, b: np.ndarray, floor: float) -> float:
    scale = max(float(np.max(np.abs(a), initial=0.0)), float(np.max(np.abs(b), initial=0.0)), floor)
    return float(np.max(np.abs(a - b), initial=0.0)) / scale


def same_condensed(a: LimbCondensed, b: LimbCondensed, rtol: float = 1e-9) -> bool:
    """True when two condensations of a limb (at two poses) agree: interface stiffness,
    load, reaction maps, Guyan mass, fixed-interface eigenvalues and the basis-free coupling
    invariants M_eb^T M_eb and M_eb^T diag(1/omega2) M_eb."""
    if a.H.shape != b.H.shape or a.omega2.shape != b.omega2.shape:
        return False
    tiny = 1e-300
    checks = [
        _rel(a.K_w, b.K_w, tiny),
        _rel(a.f0, b.f0, tiny),
        _rel(a.M_bb, b.M_bb, tiny),
        _rel(a.omega2, b.omega2, tiny),
    ]
    # reaction maps per joint (scaled per joint: a joint carrying nothing compares at the floor)
    hs = max(float(np.max(np.abs(a.H), initial=0.0)), tiny)
    es = max(float(np.max(np.abs(a.E), initial=0.0)), tiny)
    checks.append(float(np.max(np.abs(a.H - b.H), initial=0.0)) / hs)
    checks.append(float(np.max(np.abs(a.E - b.E), initial=0.0)) / es)
    if a.omega2.size:
        for f in (np.ones_like(a.omega2), 1.0 / a.omega2):
            Ia = a.M_eb.T @ (f[:, None] * a.M_eb)
            fb = np.ones_like(b.omega2) if f is not None and np.all(f == 1.0) else 1.0 / b.omega2
            Ib = b.M_eb.T @ (fb[:, None] * b.M_eb)
            checks.append(_rel(Ia, Ib, tiny))
    return max(checks) <= rtol
