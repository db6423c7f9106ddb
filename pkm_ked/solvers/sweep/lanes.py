"""Batch-last small-matrix algebra: every matrix entry a length-n vector (one lane per pose).

numpy's stacked small-matrix routines (``(n, 3, 3) @ (n, 3, 3)``, ``np.linalg.solve`` on
``(n, 9, 9)``) pay a per-matrix overhead that dominates for matrices this small. Here a 3x3
matrix is a list of rows of *entries*, each entry either a Python float (a constant, the
same for every pose) or a contiguous float64 array (n,): every arithmetic step is one
elementwise numpy operation on length-n vectors, and constant zeros and ones are skipped
symbolically (so products with the model's constant frames and axes cost only their
non-zero terms, and structurally zero blocks of a Jacobian are never touched).

Each pose's numbers are computed by the same sequence of elementwise operations whatever
the other lanes hold, so a pose gets the same results in any chunk.
"""

from __future__ import annotations

import numpy as np

__all__ = ["const", "mul", "add", "sub", "neg", "dot", "mm", "mv", "mtv", "cross",
           "lanes_of", "stack_mat", "stack_vec", "ge_plan", "ge_solve", "ge_inverse"]

_SNAP = 1e-15


def const(v) -> float:
    """A model constant as a Python float, |v| < 1e-15 snapped to 0 and |v -+ 1| to +-1
    (e.g. cos 90 deg = 6e-17: a structural zero of a frame)."""
    v = float(v)
    if abs(v) < _SNAP:
        return 0.0
    if abs(v - 1.0) < _SNAP:
        return 1.0
    if abs(v + 1.0) < _SNAP:
        return -1.0
    return v


def cmat(A) -> list:
    A = np.asarray(A, float)
    return [[const(A[i, j]) for j in range(A.shape[1])] for i in range(A.shape[0])]


def cvec(v) -> list:
    return [const(a) for a in np.asarray(v, float)]


def mul(a, b):
    if a.__class__ is float:
        if a == 0.0:
            return 0.0
        if b.__class__ is float:
            return a * b
        if a == 1.0:
            return b
        if a == -1.0:
            return -b
        return a * b
    if b.__class__ is float:
        if b == 0.0:
            return 0.0
        if b == 1.0:
            return a
        if b == -1.0:
            return -a
    return a * b


def add(a, b):
    if a.__class__ is float and a == 0.0:
        return b
    if b.__class__ is float and b == 0.0:
        return a
    return a + b


def sub(a, b):
    if b.__class__ is float and b == 0.0:
        return a
    if a.__class__ is float and a == 0.0:
        return -b
    return a - b


def neg(a):
    if a.__class__ is float:
        return -a if a != 0.0 else 0.0
    return -a


_neg = neg


def dot(a, b):
    """sum_k a[k] * b[k] (lists of entries)."""
    s = 0.0
    for x, y in zip(a, b):
        t = mul(x, y)
        if t.__class__ is float and t == 0.0:
            continue
        s = add(s, t)
    return s


def mm(A, B):
    n, m = len(A), len(B[0])
    Bt = [[B[k][j] for k in range(len(B))] for j in range(m)]
    return [[dot(A[i], Bt[j]) for j in range(m)] for i in range(n)]


def mv(A, v):
    return [dot(row, v) for row in A]


def mtv(A, v):
    return [dot([A[k][i] for k in range(len(A))], v) for i in range(len(A[0]))]


def cross(a, b):
    return [sub(mul(a[1], b[2]), mul(a[2], b[1])), sub(mul(a[2], b[0]), mul(a[0], b[2])),
            sub(mul(a[0], b[1]), mul(a[1], b[0]))]


def full(a, n: int) -> np.ndarray:
    """An entry as an array (n,)."""
    if a.__class__ is float:
        return np.full(n, a)
    return a


def stack_vec(v, n: int) -> np.ndarray:
    """A lane vector (list of k entries) as an array (n, k)."""
    out = np.empty((n, len(v)))
    for i, a in enumerate(v):
        out[:, i] = a
    return out


def stack_mat(A, n: int) -> np.ndarray:
    """A lane matrix as an array (n, r, c)."""
    out = np.empty((n, len(A), len(A[0])))
    for i, row in enumerate(A):
        for j, a in enumerate(row):
            out[:, i, j] = a
    return out


def lanes_of(a: np.ndarray) -> list:
    """An array (n, r, c) or (n, k) as lane entries (contiguous copies)."""
    if a.ndim == 2:
        return [np.ascontiguousarray(a[:, i]) for i in range(a.shape[1])]
    return [[np.ascontiguousarray(a[:, i, j]) for j in range(a.shape[2])] for i in range(a.shape[1])]


def _nz(a) -> bool:
    return not (a.__class__ is float and a == 0.0)


# ------------------------------------------------------------------ Gaussian elimination

def ge_plan(A0: np.ndarray, pattern=None) -> list:
    """A pivot sequence [(row, col), ...] for :func:`ge_solve`: complete pivoting on a
    representative matrix ``A0`` (n, n) (e.g. the home pose's), restricted to the
    structurally non-zero entries of ``pattern`` (bool (n, n)) if given."""
    A = np.array(A0, float)
    n = A.shape[0]
    rows, cols = list(range(n)), list(range(n))
    seq = []
    for _ in range(n):
        sub_ = np.abs(A[np.ix_(rows, cols)])
        if pattern is not None:
            sub_ = np.where(np.asarray(pattern)[np.ix_(rows, cols)], sub_, -1.0)
        i, j = np.unravel_index(int(np.argmax(sub_)), sub_.shape)
        r, c = rows[i], cols[j]
        seq.append((r, c))
        piv = A[r, c]
        for rr in rows:
            if rr != r and A[rr, c] != 0.0 and piv != 0.0:
                A[rr] -= (A[rr, c] / piv) * A[r]
        rows.remove(r)
        cols.remove(c)
    return seq


def _eliminate(A: list, B: list, seq: list, piv_ref: np.ndarray | None):
    """In place on copies: forward elimination with the fixed pivot sequence; returns
    (A, B, inverse pivots, worst |pivot| / |reference pivot| per lane)."""
    A = [list(r) for r in A]
    B = [list(r) for r in B]
    done = set()
    inv = {}
    worst = None
    for k, (r, c) in enumerate(seq):
        p = A[r][c]
        ip = 1.0 / p
        inv[r] = ip
        if piv_ref is not None:
            ratio = np.abs(p) * (1.0 / abs(piv_ref[k])) if piv_ref[k] != 0 else np.zeros_like(p)
            worst = ratio if worst is None else np.minimum(worst, ratio)
        done.add(r)
        Ar, Br = A[r], B[r]
        cols = [j for j, a in enumerate(Ar) if j != c and _nz(a)]
        bcols = [j for j, a in enumerate(Br) if _nz(a)]
        for i in range(len(A)):
            if i in done:
                continue
            a = A[i][c]
            if not _nz(a):
                continue
            lam = mul(a, ip)
            Ai = A[i]
            for j in cols:
                Ai[j] = sub(Ai[j], mul(lam, Ar[j]))
            Ai[c] = 0.0
            Bi = B[i]
            for j in bcols:
                Bi[j] = sub(Bi[j], mul(lam, Br[j]))
    return A, B, inv, worst


def _back(A, B, inv, seq, n_rhs):
    X = [[0.0] * n_rhs for _ in range(len(A))]
    for r, c in reversed(seq):
        Ar = A[r]
        for m in range(n_rhs):
            s = B[r][m]
            for j, a in enumerate(Ar):
                if j == c or not _nz(a):
                    continue
                xj = X[j][m]
                if _nz(xj):
                    s = sub(s, mul(a, xj))
            X[c][m] = mul(s, inv[r])
    return X


def ge_solve(A: list, b: list, seq: list, piv_ref=None):
    """x with A x = b (lane matrices/vectors) by Gaussian elimination with the fixed pivot
    sequence ``seq`` (:func:`ge_plan`). Returns (x, worst pivot ratio per lane or None)."""
    A2, B2, inv, worst = _eliminate(A, [[v] for v in b], seq, piv_ref)
    X = _back(A2, B2, inv, seq, 1)
    return [row[0] for row in X], worst


def ge_inverse(A: list, seq: list, piv_ref=None):
    """A^-1 (lane matrix) with the fixed pivot sequence; (inverse, worst pivot ratio)."""
    n = len(A)
    eye = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
    A2, B2, inv, worst = _eliminate(A, eye, seq, piv_ref)
    return _back(A2, B2, inv, seq, n), worst


def pivots_of(A0: np.ndarray, seq: list) -> np.ndarray:
    """The pivots of the fixed sequence on one matrix (the reference for the ratio test)."""
    A = np.array(A0, float)
    out = []
    done = set()
    for r, c in seq:
        p = A[r, c]
        out.append(p)
        done.add(r)
        for i in range(A.shape[0]):
            if i not in done and A[i, c] != 0.0 and p != 0.0:
                A[i] -= (A[i, c] / p) * A[r]
    return np.array(out)
