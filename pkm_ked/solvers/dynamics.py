"""Time integration of the elastic motion along a trajectory (kineto-elastodynamics, KED).

At each instant the robot is the *instantaneous structure* at its rigid-body pose (the
polishing-robot paper, papers/polishing_robot_3UPS-UP_clearance.txt, Eqs. (25)-(26)); its
small elastic motion u about that pose obeys

    M u'' + C u' + K u = F + G,   G = -M u_r'',   C = lambda1 M + lambda2 K   (Rayleigh),

with u_r'' the acceleration of the rigid-body motion at every dof. Here:

* :func:`newmark` integrates a linear system with constant matrices by the Newmark-beta
  method (average acceleration, beta = 1/4, gamma = 1/2 by default: unconditionally stable,
  second order, no numerical damping; free undamped vibration conserves the discrete energy
  1/2 v^T M v + 1/2 u^T K u to round-off).
* :func:`rayleigh` / :func:`rayleigh_damping_ratios` build C and the modal damping ratios
  zeta(omega) = lambda1 / (2 omega) + lambda2 omega / 2.
* :func:`elastodynamics_along` runs the KED on the constrained system (null-space reduced
  K_r = Z^T K Z, M_r = Z^T M Z as :func:`pkm_ked.solvers.modal.reduced_matrices`) along a
  sequence of solved poses, one per time step.

Conventions: SI units; displacements of the platform are those of its reference point
(dx dy dz rx ry rz, base frame), the first six dof of the assembly.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..errors import ModelError, SolverError

__all__ = ["NewmarkResult", "KEDResult", "newmark", "rayleigh", "rayleigh_damping_ratios",
           "elastodynamics_along", "rigid_accelerations"]


# --------------------------------------------------------------------------------- helpers

def _bad(message: str, expected: str, got) -> ModelError:
    return ModelError(message, expected=expected, got=str(got))


def _square(name: str, A, n: int | None = None):
    """A as a CSC sparse matrix or a float ndarray, checked square (n, n) and finite."""
    if sp.issparse(A):
        A = sp.csc_matrix(A, dtype=float)
        data = A.data
    else:
        try:
            A = np.asarray(A, dtype=float)
        except (TypeError, ValueError):
            raise _bad(f"{name} must be a numeric matrix", "a dense or sparse (n, n) array",
                       type(A).__name__) from None
        data = A
    if A.ndim != 2 or A.shape[0] != A.shape[1] or (n is not None and A.shape[0] != n):
        want = f"({n}, {n})" if n is not None else "(n, n)"
        raise _bad(f"{name} has the wrong shape", f"a square matrix {want}", f"shape {A.shape}")
    if not np.all(np.isfinite(data)):
        raise _bad(f"{name} has non-finite entries", "finite numbers", "NaN or inf")
    return A


def _vector(name: str, x, n: int) -> np.ndarray:
    if x is None:
        return np.zeros(n)
    x = np.asarray(x, dtype=float)
    if x.shape != (n,) or not np.all(np.isfinite(x)):
        raise _bad(f"{name} is not a finite vector of the system's size",
                   f"{n} finite numbers, shape ({n},)", f"shape {x.shape}"
                   + ("" if np.all(np.isfinite(x)) else ", non-finite entries"))
    return x


def _time_grid(t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise _bad("the time grid must be 1-D with at least two instants",
                   "shape (n_t,), n_t >= 2", f"shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise _bad("the time grid has non-finite entries", "finite times (s)", "NaN or inf")
    if np.any(np.diff(t) <= 0.0):
        raise _bad("the time grid must be strictly increasing", "t[k+1] > t[k]",
                   f"a step {float(np.min(np.diff(t))):.3g} s")
    return t


class _Factor:
    """A factorization of a square (dense or sparse) matrix with ``solve``; SolverError if
    singular."""

    def __init__(self, A, what: str):
        self.what = what
        try:
            if sp.issparse(A):
                self._lu = splu(sp.csc_matrix(A))
                self.solve = self._lu.solve
            else:
                try:
                    c = sla.cho_factor(A)
                    self.solve = lambda b: sla.cho_solve(c, b)
                except np.linalg.LinAlgError:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", sla.LinAlgWarning)
                        lu = sla.lu_factor(A, check_finite=True)
                    if np.any(np.diag(lu[0]) == 0.0):
                        raise RuntimeError("singular")
                    self.solve = lambda b: sla.lu_solve(lu, b)
        except (RuntimeError, np.linalg.LinAlgError, ValueError):
            raise SolverError(f"the {what} is singular (a mechanism, or a massless dof without "
                              "stiffness); it cannot be factorized") from None


def _initial_acceleration(M, r: np.ndarray) -> np.ndarray:
    """a0 with M a0 = r. A singular M (massless dof) is allowed when r is in its range: the
    minimum-norm least-squares solution is taken (dense, small systems only)."""
    if not np.any(r):
        return np.zeros_like(r)
    try:
        a = _Factor(M, "mass matrix").solve(r)
        if np.all(np.isfinite(a)):
            return a
    except SolverError:
        pass
    n = r.size
    if n > 5000:
        raise SolverError("the mass matrix is singular and the initial state is not in "
                          "equilibrium: give an initial state with M a0 = F0 - C v0 - K u0 "
                          "solvable (e.g. start at rest under zero load)")
    Md = M.toarray() if sp.issparse(M) else M
    a, *_ = np.linalg.lstsq(Md, r, rcond=None)
    if np.linalg.norm(Md @ a - r) > 1e-8 * max(np.linalg.norm(r), 1e-300):
        raise SolverError("the mass matrix is singular and the initial load acts on a "
                          "massless dof: no finite initial acceleration")
    return a


class _NewmarkStep:
    """One Newmark-beta step of fixed size dt with fixed matrices (K_eff factorized once)."""

    def __init__(self, M, C, K, dt: float, beta: float, gamma: float):
        self.M, self.C, self.dt, self.beta, self.gamma = M, C, dt, beta, gamma
        self.a0 = 1.0 / (beta * dt * dt)
        self.a1 = gamma / (beta * dt)
        self.a2 = 1.0 / (beta * dt)
        self.a3 = 1.0 / (2.0 * beta) - 1.0
        self.a4 = gamma / beta - 1.0
        self.a5 = dt * (gamma / (2.0 * beta) - 1.0)
        Keff = K + self.a0 * M + self.a1 * C
        self.lu = _Factor(sp.csc_matrix(Keff) if sp.issparse(Keff) else Keff,
                          "effective stiffness K + M/(beta dt^2) + gamma C/(beta dt)")

    def __call__(self, u, v, a, F_next):
        rhs = (F_next + self.M @ (self.a0 * u + self.a2 * v + self.a3 * a)
               + self.C @ (self.a1 * u + self.a4 * v + self.a5 * a))
        un = self.lu.solve(rhs)
        an = self.a0 * (un - u) - self.a2 * v - self.a3 * a
        vn = v + self.dt * ((1.0 - self.gamma) * a + self.gamma * an)
        return un, vn, an


# --------------------------------------------------------------------------------- Newmark

@dataclass(frozen=True)
class NewmarkResult:
    """``t`` (n_t,); ``u``, ``v``, ``a`` (n_t, n): displacements, velocities, accelerations."""

    t: np.ndarray
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray

    def __iter__(self):  # u, v, a = newmark(...)
        return iter((self.u, self.v, self.a))


def _loads(F_of_t, t: np.ndarray, n: int):
    """A function k -> F(t_k) (n,) from a callable F(t) or an array (n_t, n)."""
    if callable(F_of_t):
        def get(k):
            f = np.asarray(F_of_t(float(t[k])), dtype=float)
            if f.shape != (n,) or not np.all(np.isfinite(f)):
                raise _bad(f"the load at t = {t[k]:.6g} s is not a finite vector of the "
                           "system's size", f"shape ({n},), finite", f"shape {f.shape}"
                           + ("" if np.all(np.isfinite(f)) else ", non-finite entries"))
            return f
        return get
    F = np.asarray(F_of_t, dtype=float)
    if F.shape != (t.size, n) or not np.all(np.isfinite(F)):
        raise _bad("the load history must be a callable F(t) or a finite array (n_t, n)",
                   f"shape ({t.size}, {n}), finite", f"shape {F.shape}")
    return lambda k: F[k]


def newmark(M, C, K, F_of_t, t, u0=None, v0=None, beta: float = 0.25,
            gamma: float = 0.5) -> NewmarkResult:
    """Integrate M u'' + C u' + K u = F(t) by the linear Newmark-beta method.

    ``M``, ``C``, ``K``: dense or sparse (n, n), symmetric (not checked), constant.
    ``F_of_t``: a callable t -> (n,) or an array (n_t, n) of the loads at ``t``. ``t``: the
    strictly increasing time grid (n_t,), s. ``u0``, ``v0``: initial displacement and
    velocity (default zero); the initial acceleration solves M a0 = F(t0) - C v0 - K u0.
    ``beta``, ``gamma``: the Newmark parameters; the default average acceleration (1/4, 1/2)
    is unconditionally stable and second-order accurate, without numerical damping;
    gamma > 1/2 adds numerical damping (first order), beta < 1/4 (with gamma = 1/2) is only
    conditionally stable (e.g. beta = 0: central differences; not allowed here, beta > 0).

    The effective stiffness K + M/(beta dt^2) + gamma C/(beta dt) is factorized once per
    distinct step size (once on a uniform grid). Returns :class:`NewmarkResult` (t, u, v,
    a), unpackable as ``u, v, a``. Raises ModelError for invalid inputs and SolverError for a
    singular effective stiffness or a non-finite result.
    """
    for name, val in (("beta", beta), ("gamma", gamma)):
        if not isinstance(val, (int, float, np.floating)) or not np.isfinite(val):
            raise _bad(f"the Newmark parameter {name} must be a finite number", "a float",
                       repr(val))
    if not 0.0 < beta <= 0.5 or not 0.0 <= gamma <= 1.0:
        raise _bad("the Newmark parameters are outside their range",
                   "0 < beta <= 1/2 and 0 <= gamma <= 1 (average acceleration: 1/4, 1/2)",
                   f"beta = {beta}, gamma = {gamma}")
    M = _square("M", M)
    n = M.shape[0]
    C = _square("C", C, n)
    K = _square("K", K, n)
    if len({sp.issparse(A) for A in (M, C, K)}) > 1:  # mixed: use sparse throughout
        M, C, K = (sp.csc_matrix(A) for A in (M, C, K))
    t = _time_grid(t)
    u = _vector("u0", u0, n)
    v = _vector("v0", v0, n)
    load = _loads(F_of_t, t, n)
    a = _initial_acceleration(M, load(0) - C @ v - K @ u)
    U = np.empty((t.size, n))
    V = np.empty((t.size, n))
    A = np.empty((t.size, n))
    U[0], V[0], A[0] = u, v, a
    steps: dict[float, _NewmarkStep] = {}
    dts = np.diff(t)
    tol = 1e-9 * float(np.max(dts))
    for k in range(1, t.size):
        dt = float(dts[k - 1])
        key = next((d for d in steps if abs(d - dt) <= tol), None)
        if key is None:
            steps[dt] = step = _NewmarkStep(M, C, K, dt, beta, gamma)
        else:
            step = steps[key]
        u, v, a = step(u, v, a, load(k))
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(v)) and np.all(np.isfinite(a))):
            raise SolverError(f"the Newmark solution is not finite at t = {t[k]:.6g} s (an "
                              "unstable scheme for this step or an ill-conditioned system)")
        U[k], V[k], A[k] = u, v, a
    return NewmarkResult(t=t, u=U, v=V, a=A)


# --------------------------------------------------------------------------------- damping

def rayleigh(M, K, lambda1: float, lambda2: float):
    """The Rayleigh damping matrix C = lambda1 M + lambda2 K (dense or sparse like M, K)."""
    for name, val in (("lambda1", lambda1), ("lambda2", lambda2)):
        if not np.isfinite(val) or val < 0.0:
            raise _bad(f"the Rayleigh coefficient {name} must be finite and non-negative",
                       "a number >= 0 (lambda1 in 1/s, lambda2 in s)", repr(val))
    M = _square("M", M)
    K = _square("K", K, M.shape[0])
    if sp.issparse(M) != sp.issparse(K):
        M, K = sp.csc_matrix(M), sp.csc_matrix(K)
    C = lambda1 * M + lambda2 * K
    return sp.csc_matrix(C) if sp.issparse(C) else C


def rayleigh_damping_ratios(omega, lambda1: float, lambda2: float):
    """Modal damping ratios zeta = lambda1 / (2 omega) + lambda2 omega / 2 of Rayleigh
    damping at the natural circular frequencies ``omega`` (rad/s, > 0)."""
    w = np.asarray(omega, dtype=float)
    if not np.all(np.isfinite(w)) or np.any(w <= 0.0):
        raise _bad("natural circular frequencies must be finite and positive", "omega > 0 rad/s",
                   repr(omega))
    return lambda1 / (2.0 * w) + lambda2 * w / 2.0


# --------------------------------------------------------------------------------- KED

@dataclass(frozen=True)
class KEDResult:
    """Elastic motion along a trajectory.

    ``t`` (n_t,) s; ``platform`` (n_t, 6): the platform's elastic displacement at the
    reference point (dx dy dz m, rx ry rz rad, base frame); ``platform_velocity``,
    ``platform_acceleration`` (n_t, 6); ``u`` (n_t, n_dofs): every dof of the assembly;
    ``update``: ``"frozen"`` or ``"per_step"``."""

    t: np.ndarray
    platform: np.ndarray
    platform_velocity: np.ndarray
    platform_acceleration: np.ndarray
    u: np.ndarray
    update: str


def _body_rotation(pose, body) -> np.ndarray | None:
    if body.kind == "platform":
        return np.asarray(pose.R_base_platform, dtype=float)
    for limb in pose.limbs:
        for link in limb.links:
            if link.key == body.key:
                return np.asarray(link.R_base_link, dtype=float)
    return None


def rigid_accelerations(asms, t: np.ndarray) -> np.ndarray:
    """Rigid-body accelerations (n_t, n_dofs) of every dof along assemblies ``asms`` (one
    per instant of ``t``, the same dof layout), by finite differences of the pose sequence.

    Translation dof: the second difference of the node's position (three-point formula on
    a non-uniform grid; centripetal terms included). Rotation dof: the body's angular
    acceleration, the difference of the angular velocities of consecutive steps
    (log(R_{k+1} R_k^T) / dt, base frame). Curvature dof: zero (a rigid motion has none).
    Second order in the interior on a uniform grid; the first and last instants take the
    value of their neighbour (first order). Zero when n_t < 3.
    """
    from scipy.spatial.transform import Rotation

    n_t, n = len(asms), asms[0].n_dofs
    acc = np.zeros((n_t, n))
    if n_t < 3:
        return acc
    for ib, b0 in enumerate(asms[0].bodies):
        X = np.stack([a.bodies[ib].nodes for a in asms])  # (n_t, n_nodes, 3)
        R = [_body_rotation(a.pose, a.bodies[ib]) for a in asms]
        dt = np.diff(t)
        vel = np.diff(X, axis=0) / dt[:, None, None]  # (n_t-1, n_nodes, 3), at half steps
        tr = np.zeros_like(X)
        tr[1:-1] = np.diff(vel, axis=0) / (0.5 * (t[2:] - t[:-2]))[:, None, None]
        tr[0], tr[-1] = tr[1], tr[-2]
        rot = np.zeros((n_t, 3))
        if all(r is not None for r in R):
            w = np.stack([Rotation.from_matrix(R[k + 1] @ R[k].T).as_rotvec() / dt[k]
                          for k in range(n_t - 1)])
            rot[1:-1] = np.diff(w, axis=0) / (0.5 * (t[2:] - t[:-2]))[:, None]
            rot[0], rot[-1] = rot[1], rot[-2]
        for i in range(b0.n_nodes):
            d = b0.node_dof(i)
            acc[:, d[:3]] = tr[:, i]
            acc[:, d[3:]] = rot
    return acc


def _reduced(asm, damping):
    from .modal import reduced_matrices

    elim, K_r, M_r = reduced_matrices(asm)
    C_r = rayleigh(M_r, K_r, *damping)
    return elim.Z, K_r, M_r, C_r


def _load_at(asm, gravity, wrench_of_t, tk, acc_k):
    from .static import load_vector

    wrench = point = None
    if wrench_of_t is not None:
        w = wrench_of_t(float(tk))
        if isinstance(w, tuple) and len(w) == 2:
            wrench, point = w
        else:
            wrench = w
        wrench = np.asarray(wrench, dtype=float).reshape(-1)
        if wrench.shape != (6,) or not np.all(np.isfinite(wrench)):
            raise _bad(f"the wrench at t = {tk:.6g} s is not 6 finite numbers",
                       "[Fx, Fy, Fz, Mx, My, Mz] (N, N*m, base frame), or (wrench, point)",
                       f"shape {wrench.shape}")
    F = load_vector(asm, gravity=gravity if gravity is not None else False, wrench=wrench,
                    point=point)
    if acc_k is not None:
        F = F - asm.M @ acc_k
    return F


def _lstsq_factor(Z):
    """Least-squares projection x -> argmin_y ||Z y - x|| via the normal equations."""
    f = _Factor(sp.csc_matrix(Z.T @ Z), "null-space Gram matrix Z^T Z")
    return lambda x: f.solve(Z.T @ x)


def elastodynamics_along(robot, poses, t, wrench_of_t=None, gravity=True,
                         damping=(2e-3, 3e-4), update: str = "frozen",
                         rigid_inertia: bool = True, initial: str = "static",
                         beta: float = 0.25, gamma: float = 0.5) -> KEDResult:
    """The elastic motion of ``robot`` along solved ``poses`` (one per instant of ``t``).

    The constrained system is integrated on the null space of the rigid constraints
    (u = Z y, K_r = Z^T K Z, M_r = Z^T M Z, C_r = lambda1 M_r + lambda2 K_r with
    ``damping`` = (lambda1, lambda2), Table III of the polishing-robot paper) by
    :func:`newmark`. The load at instant k is, at pose k: the weights (``gravity`` True, a
    3-vector m/s^2, or False), the wrench ``wrench_of_t(t_k)`` ([Fx Fy Fz Mx My Mz], base
    frame, at the reference point; or a tuple (wrench, point)), and with ``rigid_inertia``
    the inertial load G = -M u_r'' of the rigid motion (:func:`rigid_accelerations`: finite
    differences of the pose sequence, so the pose sequence must be sampled finely enough to
    resolve the motion; first order at the ends).

    ``update``: ``"frozen"``: the matrices (and Z) of the first pose throughout, the loads
    of each pose projected on it (fast; for small motions); ``"per_step"``: re-assemble at
    every pose and take each Newmark step with the matrices of its end instant. The null
    space changes with the pose, so the state (displacement, velocity, acceleration) is
    carried across as full-dof fields u = Z_k y_k and re-projected on the new basis by least
    squares, y_{k+1} = argmin ||Z_{k+1} y - u||: the part of the old field that violates the
    new rigid constraints (the rotation of the joints' rigid directions) is dropped. That
    needs one dof layout for every pose (a fixed robot and mesh; checked).

    ``initial``: ``"static"`` starts at the static deflection under the first instant's load
    at rest; ``"rest"`` at u = 0, v = 0.

    Limitations: the KED of the paper, not a nonlinear flexible multibody model: no
    Coriolis, centrifugal or gyroscopic coupling between elastic and rigid motion, no
    geometric (stress) stiffening, no feedback of the elastic motion on the trajectory;
    the rigid accelerations are finite differences; the projection in ``"per_step"`` is not
    energy-conserving. Returns :class:`KEDResult`.
    """
    from ..assembly import assemble

    if update not in ("frozen", "per_step"):
        raise _bad("unknown update mode", "'frozen' or 'per_step'", repr(update))
    if initial not in ("static", "rest"):
        raise _bad("unknown initial state", "'static' or 'rest'", repr(initial))
    t = _time_grid(t)
    poses = list(poses)
    if len(poses) != t.size:
        raise _bad("one pose per instant is needed", f"{t.size} poses", f"{len(poses)} poses")
    try:
        lam1, lam2 = (float(x) for x in damping)
    except (TypeError, ValueError):
        raise _bad("damping must be the two Rayleigh coefficients", "(lambda1, lambda2)",
                   repr(damping)) from None
    cache: dict[int, object] = {}
    asms = []
    for p in poses:
        if id(p) not in cache:
            cache[id(p)] = assemble(robot, p)
        asms.append(cache[id(p)])
    n = asms[0].n_dofs
    for k, a in enumerate(asms):
        if a.n_dofs != n or [b.n_nodes for b in a.bodies] != [b.n_nodes for b in asms[0].bodies]:
            raise _bad(f"the dof layout changes along the trajectory (pose {k})",
                       f"{n} dof at every pose (a fixed robot and mesh)", f"{a.n_dofs} dof")
    acc = rigid_accelerations(asms, t) if rigid_inertia else None
    F = np.stack([_load_at(a, gravity, wrench_of_t, t[k], None if acc is None else acc[k])
                  for k, a in enumerate(asms)])

    if update == "frozen":
        Z, K_r, M_r, C_r = _reduced(asms[0], (lam1, lam2))
        Fr = np.asarray((Z.T @ F.T).T)
        y0 = _Factor(K_r, "reduced stiffness").solve(Fr[0]) if initial == "static" else None
        res = newmark(M_r, C_r, K_r, Fr, t, u0=y0, beta=beta, gamma=gamma)
        U = np.asarray((Z @ res.u.T).T)
        V = np.asarray((Z @ res.v.T).T)
        A = np.asarray((Z @ res.a.T).T)
    else:
        U, V, A = (np.empty((t.size, n)) for _ in range(3))
        Z, K_r, M_r, C_r = _reduced(asms[0], (lam1, lam2))
        Fr = Z.T @ F[0]
        y = _Factor(K_r, "reduced stiffness").solve(Fr) if initial == "static" \
            else np.zeros(K_r.shape[0])
        v = np.zeros_like(y)
        a = _initial_acceleration(M_r, Fr - K_r @ y)
        U[0], V[0], A[0] = Z @ y, Z @ v, Z @ a
        prev = (id(asms[0]), Z)
        for k in range(1, t.size):
            if id(asms[k]) != prev[0]:
                Z, K_r, M_r, C_r = _reduced(asms[k], (lam1, lam2))
                proj = _lstsq_factor(Z)
                y, v, a = proj(U[k - 1]), proj(V[k - 1]), proj(A[k - 1])
                prev = (id(asms[k]), Z)
            step = _NewmarkStep(M_r, C_r, K_r, float(t[k] - t[k - 1]), beta, gamma)
            y, v, a = step(y, v, a, Z.T @ F[k])
            U[k], V[k], A[k] = Z @ y, Z @ v, Z @ a
    for X in (U, V, A):
        if not np.all(np.isfinite(X)):
            raise SolverError("the elastodynamic solution is not finite (an ill-conditioned "
                              "stiffness or mass along the trajectory)")
    return KEDResult(t=t, platform=U[:, :6].copy(), platform_velocity=V[:, :6].copy(),
                     platform_acceleration=A[:, :6].copy(), u=U, update=update)
