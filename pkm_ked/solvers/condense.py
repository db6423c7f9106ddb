"""Static (Guyan) condensation and the Cartesian stiffness of the platform.

Guyan condensation of a stiffness K onto master dof m (slaves s):

    K_c = K_mm - K_ms K_ss^{-1} K_sm,   T = [I; -K_ss^{-1} K_sm],   M_c = T^T M T,

exact for static loads on the masters. The Cartesian stiffness is the condensation of the
constrained system (rigid joint directions eliminated exactly, :mod:`pkm_ked.assembly`)
onto the platform's six dof at its reference point; at another point p (base frame) it is
K_p = A^{-T} K_ref A^{-1}, with A the rigid map u_p = A u_ref = [[I, -hat(p - ref)], [0, I]].
It is the inverse of the compliance found from six unit wrenches.

Each limb can also be condensed on its own onto its interface with the platform
(:func:`limb_interface_stiffness`); the Cartesian stiffness is the sum over the limbs — the
route a pose sweep takes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..assembly import assemble, eliminate, reduce, rigid_map
from ..assembly.synthesis import point3
from ..errors import SolverError

__all__ = ["GuyanReduction", "guyan", "cartesian_stiffness", "limb_interface_stiffness",
           "platform_stiffness"]


@dataclass(frozen=True)
class GuyanReduction:
    """``K`` (n_m, n_m) condensed stiffness; ``T`` (n, n_m) dense: the full dof as functions of
    the masters; ``M`` (n_m, n_m) the condensed mass when a mass was given, else None."""

    K: np.ndarray
    T: np.ndarray
    M: np.ndarray | None
    masters: np.ndarray


def guyan(K, masters, M=None) -> GuyanReduction:
    """Guyan condensation of ``K`` (n, n, sparse or dense, symmetric) onto ``masters``
    (indices); raises SolverError when K_ss is singular (the slaves move freely with the
    masters held)."""
    K = sp.csc_matrix(K)
    n = K.shape[0]
    m = np.asarray(masters, dtype=int)
    s = np.setdiff1d(np.arange(n), m)
    K_mm = K[m][:, m].toarray()
    T = np.zeros((n, m.size))
    T[m, np.arange(m.size)] = 1.0
    if s.size:
        K_ss = sp.csc_matrix(K[s][:, s])
        K_sm = K[s][:, m].toarray()
        try:
            X = splu(K_ss).solve(K_sm)
        except RuntimeError:
            raise SolverError("static condensation failed: the condensed-out dof move freely "
                              "with the master dof held (a mechanism)") from None
        if not np.all(np.isfinite(X)):
            raise SolverError("static condensation gave non-finite values (singular K_ss)")
        K_c = K_mm - K_sm.T @ X
        T[s] = -X
    else:
        K_c = K_mm
    K_c = 0.5 * (K_c + K_c.T)
    M_c = None
    if M is not None:
        Ms = sp.csr_matrix(M)
        M_c = T.T @ (Ms @ T)
        M_c = 0.5 * (M_c + M_c.T)
    return GuyanReduction(K=K_c, T=T, M=M_c, masters=m)


def _platform_masters(elim) -> np.ndarray:
    pos = np.searchsorted(elim.masters, np.arange(6))
    ok = (pos < elim.masters.size) & (elim.masters[np.minimum(pos, elim.masters.size - 1)] == np.arange(6))
    if not np.all(ok):
        raise SolverError("the platform is held rigidly in some direction by rigid joints and "
                          "rigid links alone: its Cartesian stiffness is infinite there"
                          "\n    hint:     give a joint of that chain a spring")
    return pos


def platform_stiffness(system) -> np.ndarray:
    """The Cartesian stiffness (6, 6) at the reference point of a
    :class:`pkm_ked.assembly.ReducedSystem` (checked for mechanisms)."""
    return guyan(system.K_r, _platform_masters(system.elim)).K


def _move(K_ref: np.ndarray, p_ref, point) -> np.ndarray:
    if point is None:
        return K_ref
    point = point3(point)
    A_inv = rigid_map(p_ref, point)  # u_ref = A^{-1} u_p
    return A_inv.T @ K_ref @ A_inv


def cartesian_stiffness(robot, pose, point=None) -> np.ndarray:
    """Cartesian stiffness (6, 6) of the platform at its reference point, or at ``point``
    (base frame, m): [N/m, N/rad; N, N*m/rad] for (dx dy dz rx ry rz) of that point, base
    frame. Raises SolverError for a mechanism.

    Computed by the batched core (:func:`pkm_ked.solvers.sweep.core.solve_poses`, a batch of
    one: the limbs condensed onto the platform in their frames); where the core finds no
    positive definite stiffness, the whole assembly is condensed instead, which names the
    mechanism (or returns the semi-definite stiffness the core refused)."""
    from .sweep.core import solve_poses

    point = None if point is None else point3(point)
    out = solve_poses(robot, [pose], ("stiffness",))
    if out["status"][0] == 0:
        return _move(out["stiffness"][0], pose.p_base_reference, point)
    asm = assemble(robot, pose)
    return _move(platform_stiffness(reduce(asm)), asm.p_ref, point)


def limb_interface_stiffness(sub) -> np.ndarray:
    """One limb condensed onto its interface, the platform's six dof at the reference point
    (6, 6): the limb's stiffness (its springs, beams and rigid constraints, the platform
    held by nothing else). The Cartesian stiffness is the sum over the limbs."""
    elim = eliminate(sub.C, n_protected=6, labels=sub.labels)
    Z = elim.Z
    K_r = Z.T @ sub.K @ Z
    return guyan(K_r, _platform_masters(elim)).K
