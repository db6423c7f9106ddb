"""The fast linear path: the step schemes of :mod:`.integrators` run mode by mode.

With constant M, K and classical damping (Rayleigh C = lambda1 M + lambda2 K, or modal
damping ratios) the M-orthonormal modes Phi (Phi^T M Phi = I, Phi^T K Phi = diag omega^2)
decouple the system into oscillators q'' + 2 zeta omega q' + omega^2 q = Phi^T F(t). A step
of Newmark or generalized-alpha is linear in the state x = (q, q', q'') and the loads:

    x_{n+1} = A x_n + b0 f_n + b1 f_{n+1}      (per mode: A 3x3, b0, b1 3-vectors),

so each component of x is the output of a third-order linear recurrence (an IIR filter) fed
by the load history: with det(zI - A) = z^3 + p1 z^2 + p2 z + p3 and the adjugate
adj(zI - A) = z^2 I + z P1 + P2 (P1 = A + p1 I, P2 = A^2 + p1 A + p2 I), the samples
y_k = x_{k+1} satisfy

    y = [b1 + (b0 + P1 b1) z^-1 + (P1 b0 + P2 b1) z^-2 + P2 b0 z^-3] / D(z^-1) [f_1, f_2, ...]
        + [xi + P1 xi z^-1 + P2 xi z^-2] / D(z^-1) [impulse],   xi = A x_0 + b0 f_0,

which ``scipy.signal.lfilter`` evaluates (a compiled loop; the free response enters as its
initial state ``zi``). It is algebraically the same recurrence as the plain step loop, so it
equals it to round-off. :meth:`ModalPropagator.run_kept` runs the step itself for every mode
at once, compiled with numba (the modes innermost), and keeps only the instants asked for. Truncated to the lowest modes, the static correction (mode
acceleration method) adds the residual flexibility's quasi-static response
(K^-1 - Phi_k diag(omega_k^-2) Phi_k^T) F(t) to the displacement.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.signal import lfilter

try:  # the compiled kernel behind lfilter, without its per-call argument checks (~5 us)
    from scipy.signal._sigtools import _linear_filter
except ImportError:  # pragma: no cover - another scipy layout: the public function
    _linear_filter = None

from ..jit import ENABLED as _JIT, jit as _jit
from ..errors import ModelError, SolverError
from .integrators import StepParameters

__all__ = ["ModalBasis", "modal_basis", "step_matrices", "ModalPropagator"]


@dataclass(frozen=True)
class ModalBasis:
    """``Phi`` (n, m) M-orthonormal modes, ``omega`` (m,) rad/s ascending, ``zeta`` (m,)
    damping ratios; ``residual`` (n, n) the residual flexibility K^-1 - Phi diag(omega^-2)
    Phi^T of the modes left out (None when all are kept)."""

    Phi: np.ndarray
    omega: np.ndarray
    zeta: np.ndarray
    residual: np.ndarray | None = None


def modal_basis(M, K, *, rayleigh=None, ratios=None, n_modes: int | None = None) -> ModalBasis:
    """The modes of dense (n, n) ``M``, ``K`` (M positive definite) with damping ratios from
    ``rayleigh`` = (lambda1, lambda2) or ``ratios`` (per mode, the last one repeated; None:
    undamped). ``n_modes``: keep the lowest ones (None: all) and return the residual
    flexibility for the static correction."""
    M = np.asarray(M, dtype=float)
    K = np.asarray(K, dtype=float)
    n = M.shape[0]
    m = n if n_modes is None else int(n_modes)
    if not 1 <= m <= n:
        raise ModelError("the number of modes kept is outside its range", expected=f"1..{n}",
                         got=str(n_modes))
    try:
        w2, Phi = sla.eigh(K, M, subset_by_index=[0, m - 1])
    except np.linalg.LinAlgError:
        raise SolverError("the mass matrix is not positive definite (a massless dof): the "
                          "modal path needs M > 0; use the plain step loop") from None
    if np.any(w2 <= 0.0):
        raise SolverError("the stiffness is not positive definite: a mechanism")
    omega = np.sqrt(w2)
    if rayleigh is not None and ratios is not None:
        raise ModelError("give Rayleigh coefficients or modal damping ratios, not both",
                         expected="one of them", got="both")
    if rayleigh is not None:
        zeta = rayleigh[0] / (2.0 * omega) + rayleigh[1] * omega / 2.0
    elif ratios is not None:
        r = np.atleast_1d(np.asarray(ratios, dtype=float))
        if r.size == 0 or np.any(~np.isfinite(r)) or np.any(r < 0):
            raise ModelError("modal damping ratios must be finite and non-negative",
                             expected="zeta >= 0 per mode", got=repr(ratios))
        zeta = np.concatenate([r, np.full(max(m - r.size, 0), r[-1])])[:m]
    else:
        zeta = np.zeros(m)
    residual = None
    if m < n:
        residual = np.linalg.inv(K) - (Phi / w2) @ Phi.T
        residual = 0.5 * (residual + residual.T)
    return ModalBasis(Phi=Phi, omega=omega, zeta=zeta, residual=residual)


def step_matrices(omega, zeta, dt: float, par: StepParameters):
    """The per-mode step x_{n+1} = A x_n + b0 f_n + b1 f_{n+1} of the scheme ``par`` for
    unit-mass oscillators: A (m, 3, 3), b0, b1 (m, 3); x = (q, q', q'')."""
    w = np.asarray(omega, dtype=float)
    c, k = 2.0 * np.asarray(zeta, dtype=float) * w, w * w
    beta, gamma, am, af = par.beta, par.gamma, par.alpha_m, par.alpha_f
    a0, a1, a2 = 1.0 / (beta * dt * dt), gamma / (beta * dt), 1.0 / (beta * dt)
    a3, a4, a5 = 1.0 / (2.0 * beta) - 1.0, gamma / beta - 1.0, dt * (gamma / (2.0 * beta) - 1.0)
    keff = (1.0 - af) * k + (1.0 - am) * a0 + (1.0 - af) * a1 * c
    # u_{n+1} = (cu u + cv v + ca a + af f_n + (1 - af) f_{n+1}) / keff (as _Step)
    cu = ((1.0 - am) * a0 + (1.0 - af) * a1 * c - af * k) / keff
    cv = ((1.0 - am) * a2 + (1.0 - af) * a4 * c - af * c) / keff
    ca = ((1.0 - am) * a3 + (1.0 - af) * a5 * c - am) / keff
    m = w.size
    A = np.zeros((m, 3, 3))
    b0, b1 = np.zeros((m, 3)), np.zeros((m, 3))
    A[:, 0] = np.stack([cu, cv, ca], axis=1)
    b0[:, 0], b1[:, 0] = af / keff, (1.0 - af) / keff
    # a_{n+1} = a0 (u_{n+1} - u) - a2 v - a3 a
    A[:, 2] = a0 * A[:, 0] - np.array([a0, a2, a3])
    b0[:, 2], b1[:, 2] = a0 * b0[:, 0], a0 * b1[:, 0]
    # v_{n+1} = v + dt (1 - gamma) a + dt gamma a_{n+1}
    A[:, 1] = dt * gamma * A[:, 2] + np.array([0.0, 1.0, dt * (1.0 - gamma)])
    b0[:, 1], b1[:, 1] = dt * gamma * b0[:, 2], dt * gamma * b1[:, 2]
    return A, b0, b1


class ModalPropagator:
    """Runs the per-mode recurrence of :func:`step_matrices` over blocks of load samples.

    ``prop.run(x0, f)``: ``x0`` (m, 3) the state (q, q', q'') at the block's first instant,
    ``f`` (m, L + 1) the modal loads at that instant and the next L; returns
    ``(q, qd, qdd)`` each (m, L) at the L later instants. Blocks chain: pass the last
    column as the next block's x0 and its load as the next f[:, 0]."""

    def __init__(self, omega, zeta, dt: float, par: StepParameters):
        A, b0, b1 = step_matrices(omega, zeta, dt, par)
        self.A, self.b0 = A, b0
        # the step's coefficients component-major, A (9, m), b0 and b1 (3, m), for the
        # compiled loop (over the modes innermost: vectorized, the loads read in time order)
        self._coef = (np.ascontiguousarray(A.reshape(-1, 9).T), np.ascontiguousarray(b0.T),
                      np.ascontiguousarray(b1.T))
        self._b1 = b1
        self._filters = None

    def _filter_coefficients(self):
        """The IIR form of the step (module doc): P1, P2 (m, 3, 3), den (m, 4), num (m, 3, 4);
        formed on the first :meth:`run` (the compiled :meth:`run_kept` steps x directly)."""
        if self._filters is not None:
            return self._filters
        A, b0, b1 = self.A, self.b0, self._b1
        I = np.eye(3)
        p1 = -np.trace(A, axis1=1, axis2=2)
        A2 = A @ A
        p2 = 0.5 * (p1 * p1 - np.trace(A2, axis1=1, axis2=2))
        p3 = -np.linalg.det(A)
        P1 = A + p1[:, None, None] * I
        P2 = A2 + p1[:, None, None] * A + p2[:, None, None] * I
        den = np.stack([np.ones_like(p1), p1, p2, p3], axis=1)  # (m, 4)
        P1b1 = np.einsum("mij,mj->mi", P1, b1)
        P1b0 = np.einsum("mij,mj->mi", P1, b0)
        P2b1 = np.einsum("mij,mj->mi", P2, b1)
        P2b0 = np.einsum("mij,mj->mi", P2, b0)
        num = np.stack([b1, b0 + P1b1, P1b0 + P2b1, P2b0], axis=2)  # (m, 3 comp, 4)
        self._filters = (P1, P2, den, num)
        return self._filters

    def run(self, x0: np.ndarray, f: np.ndarray):
        m, L = f.shape[0], f.shape[1] - 1
        P1, P2, den, num = self._filter_coefficients()
        xi = np.einsum("mij,mj->mi", self.A, x0) + self.b0 * f[:, :1]
        zi = np.stack([xi, np.einsum("mij,mj->mi", P1, xi),
                       np.einsum("mij,mj->mi", P2, xi)], axis=2)  # (m, 3 comp, 3)
        out = np.empty((3, m, L))
        s = np.ascontiguousarray(f[:, 1:], dtype=float)
        for i in range(m):
            d = den[i]
            for c in range(3):
                if _linear_filter is not None:  # same arguments as lfilter passes it (a[0] = 1)
                    out[c, i], _ = _linear_filter(num[i, c], d, s[i], -1, zi[i, c])
                else:  # pragma: no cover
                    out[c, i], _ = lfilter(num[i, c], d, s[i], zi=zi[i, c])
        return out[0], out[1], out[2]

    def run_kept(self, x0: np.ndarray, f: np.ndarray, first: int, stride: int):
        """The same recurrence, keeping only some instants: ``x0`` (m, 3) as in :meth:`run`,
        ``f`` (L + 1, m) the modal loads time-major; returns the states (n_keep, 3, m) at
        the instants first, first + stride, ... <= L (1 the block's second instant) and
        the last state (m, 3). Compiled (numba), the plain step x_{n+1} = A x_n + b0 f_n +
        b1 f_{n+1} of every mode at once, step by step (nothing of length L but the loads
        is formed); without numba through :meth:`run`."""
        L = f.shape[0] - 1
        first, stride = int(first), int(stride)
        n_keep = max((L - first) // stride + 1, 0) if first <= L else 0
        if not _JIT:
            q, qd, qdd = self.run(x0, np.ascontiguousarray(f.T))
            j = first - 1 + stride * np.arange(n_keep)
            kept = np.stack([q[:, j], qd[:, j], qdd[:, j]], axis=0).transpose(2, 0, 1)
            return kept, np.stack([q[:, -1], qd[:, -1], qdd[:, -1]], axis=1)
        kept = np.empty((n_keep, 3, f.shape[1]))
        x = np.ascontiguousarray(np.asarray(x0, dtype=float).T)  # (3, m), advanced in place
        _steps(*self._coef, x, np.ascontiguousarray(f, dtype=float), first,
               stride, kept)
        return kept, np.ascontiguousarray(x.T)


@_jit("void(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1], "
      "float64[:, ::1], int64, int64, float64[:, :, ::1])")
def _steps(A, b0, b1, x, f, first, stride, kept):
    """x_{n+1} = A x_n + b0 f_n + b1 f_{n+1} per mode (A (9, m) row-major 3x3 per mode, b0,
    b1 (3, m), x (3, m) in place, f (L + 1, m)); states at steps first, first + stride, ...
    into ``kept`` (n_keep, 3, m)."""
    m = x.shape[1]
    L = f.shape[0] - 1
    k = 0
    nxt = first
    for s in range(1, L + 1):
        for i in range(m):
            u, v, a = x[0, i], x[1, i], x[2, i]
            fp, fn = f[s - 1, i], f[s, i]
            x[0, i] = A[0, i] * u + A[1, i] * v + A[2, i] * a + b0[0, i] * fp + b1[0, i] * fn
            x[1, i] = A[3, i] * u + A[4, i] * v + A[5, i] * a + b0[1, i] * fp + b1[1, i] * fn
            x[2, i] = A[6, i] * u + A[7, i] * v + A[8, i] * a + b0[2, i] * fp + b1[2, i] * fn
        if s == nxt:
            for c in range(3):
                for i in range(m):
                    kept[k, c, i] = x[c, i]
            k += 1
            nxt += stride
