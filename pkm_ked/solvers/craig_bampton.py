"""Craig-Bampton reduction: static constraint modes plus fixed-interface normal modes.

For a structure with boundary dof b and interior dof i (K, M symmetric, K_ii positive
definite):

    u = T [u_b; eta],   T = [[I, 0], [Psi, Phi]],   Psi = -K_ii^{-1} K_ib,
    K_ii Phi = M_ii Phi diag(omega^2)  (the n lowest, Phi^T M_ii Phi = I),

    K_cb = [[K_bb + K_bi Psi, 0], [0, diag(omega^2)]],
    M_cb = [[M_bb~, M_be^T], [M_be, I]],  M_bb~ = [I; Psi]^T M [I; Psi],
    M_be = Phi^T (M_ib + M_ii Psi).

With every interior mode kept the reduction is exact; with fewer, the eigenvalues of the
reduced pair are upper bounds of the full ones. :func:`craig_bampton` reduces plain
matrices; :func:`limb_craig_bampton` reduces one limb of a robot at a pose onto its platform
interface, in the limb's frame (with its rigid constraints eliminated exactly) — the
per-limb reduction that the modal sweeps use (:mod:`pkm_ked.solvers.sweep.batch_limbs`),
where a pose-invariant limb is reduced once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ..errors import SolverError

__all__ = ["CraigBampton", "craig_bampton", "limb_craig_bampton", "reduced_eigenvalues"]


@dataclass(frozen=True)
class CraigBampton:
    """``K``, ``M`` (n_b + n_m) the reduced matrices; ``T`` (n, n_b + n_m) the full dof in
    terms of [u_b; eta]; ``omega2`` (n_m,) fixed-interface eigenvalues; ``boundary``."""

    K: np.ndarray
    M: np.ndarray
    T: np.ndarray
    omega2: np.ndarray
    boundary: np.ndarray


def craig_bampton(K, M, boundary, n_modes: int) -> CraigBampton:
    """Craig-Bampton reduction of (K, M) (dense or sparse, symmetric) onto the ``boundary``
    dof and ``n_modes`` fixed-interface modes. Raises SolverError when K_ii is singular."""
    K = np.asarray(K.toarray() if sp.issparse(K) else K, float)
    M = np.asarray(M.toarray() if sp.issparse(M) else M, float)
    n = K.shape[0]
    b = np.asarray(boundary, dtype=int)
    i = np.setdiff1d(np.arange(n), b)
    n_modes = int(min(max(n_modes, 0), i.size))
    K_ii, K_ib = K[np.ix_(i, i)], K[np.ix_(i, b)]
    M_ii = M[np.ix_(i, i)]
    try:
        cf = sla.cho_factor(K_ii)
    except np.linalg.LinAlgError:
        raise SolverError("Craig-Bampton: the interior moves freely with the boundary held") from None
    Psi = -sla.cho_solve(cf, K_ib)
    if n_modes:
        mu, Phi = sla.eigh(M_ii, K_ii, subset_by_index=[i.size - n_modes, i.size - 1])
        mu, Phi = mu[::-1], Phi[:, ::-1]
        Phi = Phi / np.sqrt(np.einsum("ij,ij->j", Phi, M_ii @ Phi))
        w2 = 1.0 / mu
    else:
        Phi, w2 = np.zeros((i.size, 0)), np.zeros(0)
    nb = b.size
    T = np.zeros((n, nb + n_modes))
    T[b, np.arange(nb)] = 1.0
    T[np.ix_(i, np.arange(nb))] = Psi
    T[np.ix_(i, nb + np.arange(n_modes))] = Phi
    Kc = T.T @ K @ T
    Mc = T.T @ M @ T
    return CraigBampton(K=0.5 * (Kc + Kc.T), M=0.5 * (Mc + Mc.T), T=T, omega2=w2, boundary=b)


def reduced_eigenvalues(K: np.ndarray, M: np.ndarray, n: int) -> np.ndarray:
    """The ``n`` lowest eigenvalues omega^2 of a (small, dense) reduced pair, from the
    reciprocal problem (full relative accuracy of the low ones)."""
    mu = sla.eigh(M, K, eigvals_only=True, subset_by_index=[K.shape[0] - n, K.shape[0] - 1])
    return 1.0 / mu[::-1]


def limb_craig_bampton(robot, pose, limb: str, n_modes: int | None = None):
    """One limb of ``robot`` at ``pose`` reduced in its frame onto its platform interface
    (the platform's displacement at the closing joint centre, limb frame) plus its
    ``n_modes`` lowest fixed-interface modes (None: all). Returns a
    :class:`pkm_ked.solvers.sweep.batch_limbs.LimbCondensed` (``K_w``, ``M_bb``, ``omega2``,
    ``M_eb``, and the reaction maps)."""
    from ..assembly import assemble
    from .sweep.batch_limbs import condense_limb

    asm = assemble(robot, pose)
    sub = asm.limb(limb)
    return condense_limb(sub, asm.p_ref, pose.limb(limb).R_base_limb, sub.joints[-1].p).truncated(n_modes)
