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
  (n_modes, 6) with mass-normalized modes;
* on request (``recovery``), the pieces that recover the limb from its interface: its dof
  (limb frame) ``u_s = X_w w + X_g g_L (+ Psi eta`` for modal coordinates eta), its rigid
  constraints' multipliers ``lambda = L_w w + L_g g_L``, its weight per unit local gravity
  ``F_s``.

:func:`condense_batch` does it for N poses at once (a leading pose axis); one pose
(:func:`condense_limb`) is a batch of one. A limb whose internal geometry does not change
with the pose (in its frame) has the same condensed data at every pose: it is condensed once
and only rotated per pose (see :mod:`pkm_ked.solvers.sweep.core`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ...errors import SolverError
from .batch_kinematics import hat_b

__all__ = ["LimbCondensed", "JointMap", "condense_batch", "condense_limb", "condensed_row",
           "local_transform", "same_condensed", "FIELDS", "RECOVERY"]

#: the condensed data every solve uses (arrays with a leading pose axis in a batch)
FIELDS = ("K_w", "f0", "H", "E", "M_bb", "omega2", "M_eb")
#: the recovery pieces, computed on request: X_w (n_s, 6), X_g (n_s, 3), L_w (m, 6),
#: L_g (m, 3), F_s (n_s, 3), Psi (n_s, n_modes); limb frame
RECOVERY = ("X_w", "X_g", "L_w", "L_g", "F_s", "Psi")

#: status of a pose's condensation (:func:`condense_batch`)
OK, CONSTRAINT_ON_PLATFORM, INTERIOR_MECHANISM, SINGULAR_MASS = 0, 1, 2, 3


@dataclass
class LimbCondensed:
    """One limb condensed in its frame (see the module doc). ``joint_keys`` in limb order;
    ``n_internal``: reduced internal dof (all fixed-interface modes); the recovery pieces
    (:data:`RECOVERY`) None unless asked for."""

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
    X_w: np.ndarray | None = None
    X_g: np.ndarray | None = None
    L_w: np.ndarray | None = None
    L_g: np.ndarray | None = None
    F_s: np.ndarray | None = None
    Psi: np.ndarray | None = None

    def truncated(self, n_modes: int | None) -> "LimbCondensed":
        """The same with only the ``n_modes`` lowest fixed-interface modes (None: all)."""
        if n_modes is None or n_modes >= self.omega2.shape[-1]:
            return self
        Psi = None if self.Psi is None else self.Psi[..., :n_modes]
        return LimbCondensed(**{**self.__dict__, "omega2": self.omega2[..., :n_modes],
                                "M_eb": self.M_eb[..., :n_modes, :], "Psi": Psi})

    def without_recovery(self) -> "LimbCondensed":
        """The same without the recovery pieces (what a sweep carries)."""
        return LimbCondensed(**{**self.__dict__, **{f: None for f in RECOVERY}})


@dataclass
class JointMap:
    """A joint of a limb for :func:`condense_batch`: ``cols`` (nc,) extended dof of its
    relative displacement, ``G`` (N, 6, nc) its map (spring frames, base-frame dof), ``k``
    (6,) spring stiffness (0 where none), ``rigid`` its rigid directions, ``rows`` (6,) the
    constraint row of each direction (-1 none), ``T`` (N, 6, 6) blockdiag(R_t, R_r)."""

    cols: np.ndarray
    G: np.ndarray
    k: np.ndarray
    rigid: np.ndarray
    rows: np.ndarray
    T: np.ndarray


def local_transform(sub, p_ref: np.ndarray, R_L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Q (n_ext, n_ext) with u_ext(base) = Q @ u_local (see the module doc)."""
    return local_transforms(6 + sub.n_dofs, p_ref[None], R_L[None], B[None])[0]


def local_transforms(n_ext: int, p_ref, R_L, B) -> np.ndarray:
    """Q (N, n_ext, n_ext) of N poses: ``p_ref``, ``B`` (N, 3), ``R_L`` (N, 3, 3)."""
    N = R_L.shape[0]
    Q = np.zeros((N, n_ext, n_ext))
    for k in range(0, n_ext, 3):
        Q[:, k:k + 3, k:k + 3] = R_L
    A = np.broadcast_to(np.eye(6), (N, 6, 6)).copy()
    A[:, :3, 3:] = -hat_b(np.asarray(p_ref, float) - np.asarray(B, float))  # rigid_map(p_ref, B)
    Q[:, :6, :6] = A @ Q[:, :6, :6]
    return Q


def _ext(sub, cols: np.ndarray) -> np.ndarray:
    cols = np.asarray(cols)
    return np.where(cols < 6, cols, cols - sub.first_dof + 6)


def _chol_ok(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Batched Cholesky factors (identity where it fails) and a mask of the poses where it
    succeeds."""
    n = A.shape[0]
    try:
        return np.linalg.cholesky(A), np.ones(n, bool)
    except np.linalg.LinAlgError:
        pass
    ok = np.zeros(n, bool)
    Lf = np.broadcast_to(np.eye(A.shape[-1]), A.shape).copy()
    for i in range(n):
        try:
            Lf[i] = np.linalg.cholesky(A[i])
            ok[i] = True
        except np.linalg.LinAlgError:
            pass
    return Lf, ok


def _solve_ok(A: np.ndarray, B: np.ndarray, status: np.ndarray) -> np.ndarray:
    """A^-1 B batched (A (N, n, n) where status is 0, else ignored); a pose whose A is
    exactly singular (a semi-definite stiffness that passed its Cholesky factorization at
    round-off) gets status :data:`INTERIOR_MECHANISM`."""
    eye = np.eye(A.shape[-1])
    A = np.where((status == 0)[:, None, None], A, eye)
    try:
        return np.linalg.solve(A, B)
    except np.linalg.LinAlgError:
        pass
    X = np.zeros(B.shape)
    for i in range(A.shape[0]):
        try:
            X[i] = np.linalg.solve(A[i], B[i])
        except np.linalg.LinAlgError:
            status[i] = INTERIOR_MECHANISM
    return X


def _sym(A: np.ndarray) -> np.ndarray:
    return 0.5 * (A + np.swapaxes(A, -1, -2))


def _reciprocal_modes(Kzz: np.ndarray, Mzz: np.ndarray):
    """Fixed-interface modes (omega2 ascending, Phi mass-normalized) of one pose whose
    interior mass is singular (massless dof): from M y = mu K y, keeping mu > 0."""
    mu, Phi = sla.eigh(Mzz, Kzz)
    keep = mu > 0
    mu, Phi = mu[keep][::-1], Phi[:, keep][:, ::-1]
    Phi = Phi / np.sqrt(np.einsum("ij,ij->j", Phi, Mzz @ Phi))
    return 1.0 / mu, Phi


def condense_batch(K, M, C, Fg, Q, R_L, joints, *, modes: bool, n_modes: int | None = None,
                   recovery: bool = False):
    """Condense one limb at N poses (a leading pose axis, see the module doc).

    ``K``, ``M`` (N, n, n): the extended stiffness and mass (base frame, dense); ``C``
    (N, m, n) its rigid constraints; ``Fg`` (N, n, 3) the weight per unit base-frame gravity
    component; ``Q`` (N, n, n) the limb-frame transform (:func:`local_transforms`); ``R_L``
    (N, 3, 3); ``joints``: a :class:`JointMap` per joint. ``n_modes``: fixed-interface modes
    kept (None: all); ``recovery``: also the :data:`RECOVERY` pieces.

    Returns ``(data, status)``: ``data`` field -> array (N, ...) (NaN rows where the status
    is not 0), ``status`` (N,): 0 ok, 1 a rigid constraint that does not involve the limb's
    own dof, 2 the limb moves freely with its interface held, 3 its interior mass is not
    positive definite (with ``modes``; a single pose then gets its modes from the reciprocal
    problem instead, massless dof dropped)."""
    n = K.shape[0]
    Qt = np.swapaxes(Q, -1, -2)
    K = _sym(Qt @ K @ Q)
    M = _sym(Qt @ M @ Q)
    C = C @ Q
    Fg = Qt @ Fg @ R_L
    status = np.zeros(n, np.int8)
    i_, s_ = slice(0, 6), slice(6, None)
    n_s = K.shape[-1] - 6
    m = C.shape[1]
    C_i, C_s = C[:, :, i_], C[:, :, s_]
    if m:
        Qf, Rf = np.linalg.qr(np.swapaxes(C_s, -1, -2), mode="complete")
        R1 = Rf[:, :m, :m]
        d = np.abs(np.einsum("nii->ni", R1))
        scale = np.maximum(np.max(np.abs(C_s), axis=(1, 2)), 1e-300)
        status[~np.all(d > 1e-10 * scale[:, None], axis=1)] = CONSTRAINT_ON_PLATFORM
        R1 = np.where((status == 0)[:, None, None], R1, np.eye(m))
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
    nz = Z.shape[-1]
    eye_z = np.eye(nz)
    Kzz = np.where((status == 0)[:, None, None], _sym(Zt @ K_ss @ Z), eye_z)
    Lk, ok_k = _chol_ok(Kzz)
    status[(status == 0) & ~ok_k] = INTERIOR_MECHANISM
    Y = _solve_ok(Kzz, np.concatenate([-Zt @ (K_ss @ U_p + K_si), Zt @ F_s], axis=-1), status)
    good = status == 0
    Kzz = np.where(good[:, None, None], Kzz, eye_z)
    Y_w, Y_g = Y[..., :6], Y[..., 6:]
    X_w = Z @ Y_w + U_p
    X_g = Z @ Y_g

    def lam(r):
        if not m:
            return np.zeros((n, 0, r.shape[-1]))
        return np.linalg.solve(R1, np.swapaxes(Q1, -1, -2) @ r)

    L_w = lam(-(K_ss @ X_w + K_si))
    L_g = lam(F_s - K_ss @ X_g)
    C_it = np.swapaxes(C_i, -1, -2)
    K_w = _sym(K_ii + K_is @ X_w + C_it @ L_w)
    f0 = K_is @ X_g + C_it @ L_g - F_i
    # reaction maps: spring part k * G (Q U) plus the rigid directions' multipliers
    U_w = np.concatenate([np.broadcast_to(np.eye(6), (n, 6, 6)), X_w], axis=1)
    U_g = np.concatenate([np.zeros((n, 6, 3)), X_g], axis=1)
    T6t = np.zeros((n, 6, 6))
    T6t[:, :3, :3] = T6t[:, 3:, 3:] = np.swapaxes(R_L, -1, -2)
    H, E = [], []
    for js in joints:
        Gq = js.G @ Q[:, js.cols, :]
        sw = js.k[None, :, None] * (Gq @ U_w)
        sg = js.k[None, :, None] * (Gq @ U_g)
        if js.rigid.size:
            sw[:, js.rigid] += L_w[:, js.rows[js.rigid]]
            sg[:, js.rigid] += L_g[:, js.rows[js.rigid]]
        A = T6t @ js.T
        H.append(-A @ sw)
        E.append(-A @ sg)
    data = {"K_w": K_w, "f0": f0, "H": np.stack(H, axis=1), "E": np.stack(E, axis=1)}
    Psi = np.zeros((n, n_s, 0))
    if modes and nz:
        M_ss, M_si, M_ii, M_is = M[:, s_, s_], M[:, s_, i_], M[:, i_, i_], M[:, i_, s_]
        Mzz = np.where(good[:, None, None], _sym(Zt @ M_ss @ Z), eye_z)
        _, ok_m = _chol_ok(Mzz)
        if n == 1 and good[0] and not ok_m[0]:
            w2, Phi = _reciprocal_modes(Kzz[0], Mzz[0])
            w2, Phi = w2[None], Phi[None]
        else:
            status[good & ~ok_m] = SINGULAR_MASS
            good = status == 0
            # the reciprocal problem Mzz y = mu Kzz y (mu = 1/omega2) in standard form by Kzz's
            # factor, Lk^-1 Mzz Lk^-T: the low modes keep full relative accuracy (Lm^-1 Kzz Lm^-T
            # by Mzz's factor gives them only to eps * omega2_max / omega2, and their shapes'
            # error carries into the modes of the whole robot recovered from them)
            Li = np.linalg.solve(np.where(good[:, None, None], Lk, eye_z), np.broadcast_to(eye_z, Lk.shape))
            mu, V = np.linalg.eigh(_sym(Li @ Mzz @ np.swapaxes(Li, -1, -2)))
            mu, V = mu[..., ::-1], V[..., ::-1]
            status[good & ~(mu[:, -1] > 0.0)] = SINGULAR_MASS  # Mzz positive definite only to round-off
            good = status == 0
            mu = np.where(good[:, None], mu, 1.0)
            w2 = 1.0 / mu
            Phi = (np.swapaxes(Li, -1, -2) @ V) / np.sqrt(mu)[:, None, :]  # Phi^T Mzz Phi = I
        Psi = Z @ Phi
        X_wt = np.swapaxes(X_w, -1, -2)
        data["M_bb"] = _sym(M_ii + M_is @ X_w + X_wt @ M_si + X_wt @ M_ss @ X_w)
        M_eb = np.swapaxes(Psi, -1, -2) @ (M_ss @ X_w + M_si)
        if n_modes is not None and n_modes < w2.shape[-1]:
            w2, M_eb, Psi = w2[:, :n_modes], M_eb[:, :n_modes], Psi[..., :n_modes]
        data["omega2"], data["M_eb"] = w2, M_eb
    else:
        data["M_bb"], data["omega2"], data["M_eb"] = np.zeros((n, 6, 6)), np.zeros((n, 0)), np.zeros((n, 0, 6))
    if recovery:
        data.update(X_w=X_w, X_g=X_g, L_w=L_w, L_g=L_g, F_s=np.array(F_s), Psi=Psi)
    bad = status != 0
    if bad.any():
        for v in data.values():
            v[bad] = np.nan
    return data, status


def condensed_row(data: dict, i: int, name: str, joint_keys: tuple, n_internal: int) -> LimbCondensed:
    """Pose ``i`` of :func:`condense_batch`'s ``data`` as a :class:`LimbCondensed`."""
    return LimbCondensed(name=name, joint_keys=tuple(joint_keys), n_internal=int(n_internal),
                         **{f: (np.array(data[f][i]) if f in data else None) for f in FIELDS + RECOVERY})


def condense_limb(sub, p_ref, R_L, B, *, modes: bool = True, recovery: bool = False) -> LimbCondensed:
    """Condense limb substructure ``sub`` (base frame, platform dof at ``p_ref``) in its frame
    ``R_L`` onto the interface at ``B`` (its closing joint centre): :func:`condense_batch`
    with a batch of one. Raises SolverError when the limb's constraints cannot be eliminated
    on its own dof (a rigid constraint acting on the platform alone) or the limb moves freely
    with its interface held."""
    from ...kinematics.spring_frames import spring_block

    n_ext = 6 + sub.n_dofs
    Q = local_transforms(n_ext, np.asarray(p_ref, float)[None], np.asarray(R_L, float)[None],
                         np.asarray(B, float)[None])
    joints = [JointMap(cols=_ext(sub, jc.cols), G=jc.G[None], k=np.where(jc.spring_mask, jc.stiffness, 0.0),
                       rigid=np.flatnonzero(jc.constraint_rows >= 0), rows=np.asarray(jc.constraint_rows),
                       T=spring_block(jc.R_base_spring, jc.R_base_spring_rot)[None]) for jc in sub.joints]
    data, status = condense_batch(sub.K.toarray()[None], sub.M.toarray()[None], sub.C.toarray()[None],
                                  np.asarray(sub.F_gravity_unit, float)[None], Q, np.asarray(R_L, float)[None],
                                  joints, modes=modes, recovery=recovery)
    if status[0] == CONSTRAINT_ON_PLATFORM:
        raise SolverError(f"limb {sub.name!r}: a rigid constraint does not involve the "
                          "limb's own dof; it cannot be condensed on its own")
    if status[0] == INTERIOR_MECHANISM:
        raise SolverError(f"limb {sub.name!r} moves freely with its platform interface held "
                          "(a mechanism inside the limb)")
    n_int = n_ext - 6 - sub.C.shape[0]
    return condensed_row(data, 0, sub.name, tuple(j.key for j in sub.joints), n_int)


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
