"""Exact elimination of the rigid constraints C u = 0 (no penalty stiffness).

The constraint matrix is brought to reduced row-echelon form by Gauss-Jordan elimination
with threshold pivoting: each row picks one *slave* dof, among the entries of at least
:data:`PIVOT_THRESHOLD` times the row's largest, preferring the highest dof index (the body
farthest from the ground in its limb, never the platform unless nothing else is left), so
the elimination stays inside each limb. Then

    u = Z y,   Z = [[-C_rref[:, masters]] on the slave rows; I on the master rows],

and C Z = 0 exactly (to round-off); y are the master dof. A row that vanishes during the
elimination is a rigid constraint implied by the others (a statically indeterminate rigid
loop): the reactions would not be unique, so it is an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import SolverError

__all__ = ["Elimination", "eliminate", "PIVOT_THRESHOLD"]

#: a slave's coefficient must be at least this fraction of its row's largest one
PIVOT_THRESHOLD = 0.1
#: a row whose remaining entries are below this fraction of its original size is dependent
DEPENDENT_REL = 1e-10


@dataclass(frozen=True)
class Elimination:
    """u = Z @ y. ``masters`` (n_r,) and ``slaves`` (m,) are global dof indices;
    ``Z`` (n, n_r) sparse CSR, the columns ordered like ``masters``."""

    Z: sp.csr_matrix
    masters: np.ndarray
    slaves: np.ndarray

    @property
    def n_reduced(self) -> int:
        return int(self.masters.size)


def eliminate(C: sp.spmatrix, n_protected: int = 6, labels=None) -> Elimination:
    """Null-space basis of C (m, n) by Gauss-Jordan elimination (see the module docstring).

    ``n_protected``: the first dof (the platform's) are chosen as slaves only when a row has
    no other candidate. ``labels``: per row, for error messages (``ConstraintLabel``).
    """
    m, n = C.shape
    if m == 0:
        return Elimination(Z=sp.identity(n, format="csr"), masters=np.arange(n),
                           slaves=np.zeros(0, dtype=int))
    A = np.asarray(C.toarray(), dtype=float)
    size0 = np.max(np.abs(A), axis=1)
    available = np.ones(n, dtype=bool)
    pivots = np.empty(m, dtype=int)
    protected = np.zeros(n, dtype=bool)
    protected[:n_protected] = True
    for i in range(m):
        row = A[i]
        mag = np.abs(row) * available
        big = mag.max()
        if not size0[i] > 0.0 or big <= DEPENDENT_REL * size0[i]:
            what = f"constraint row {i}"
            if labels is not None:
                lab = labels[i]
                what = (f"rigid direction {lab.direction} of joint {lab.joint!r}"
                        if lab.kind == "joint" else
                        f"the zero-twist condition of link {lab.body!r} at joint {lab.joint!r}")
            raise SolverError(
                f"{what} is implied by the other rigid constraints: the rigid joints form a "
                f"statically indeterminate loop and the reactions are not unique"
                "\n    hint:     give that direction (or another one in the same loop) a "
                "spring stiffness instead of 'rigid'")
        ok = mag >= PIVOT_THRESHOLD * big
        cand = np.flatnonzero(ok & ~protected)
        if cand.size == 0:
            cand = np.flatnonzero(ok)
        p = int(cand[-1])
        A[i] /= row[p]
        others = np.flatnonzero(A[:, p])
        others = others[others != i]
        if others.size:
            A[others] -= np.outer(A[others, p], A[i])
            A[others, p] = 0.0
        pivots[i] = p
        available[p] = False
    masters = np.flatnonzero(available)
    slaves = pivots
    nr = masters.size
    # Z: master rows identity; slave rows -A[:, masters]
    S = -A[:, masters]
    r_s, c_s = np.nonzero(S)
    rows = np.concatenate([masters, slaves[r_s]])
    cols = np.concatenate([np.arange(nr), c_s])
    vals = np.concatenate([np.ones(nr), S[r_s, c_s]])
    Z = sp.csr_matrix((vals, (rows, cols)), shape=(n, nr))
    return Elimination(Z=Z, masters=masters, slaves=slaves)
