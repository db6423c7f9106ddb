"""``pk.simulate``: the elastic motion of a robot along a trajectory (kineto-elastodynamics).

The constrained model (:func:`pkm_ked.matrices`, u = Z y) at the rigid pose q(t) obeys the
polishing paper's Eqs. (25)-(26):

    M(q) y'' + C(q) y' + K(q) y = F(t) - Z^T M_full(q) u_r''(t),   C = lambda1 M + lambda2 K,

F the weights and the wrench on the platform (the serial chain's, :func:`pkm_ked.serial_wrench`,
or a given one), u_r'' the rigid acceleration of every dof: a_node = a_O + alpha x r +
omega x (omega x r) for translations, alpha for rotations, 0 for curvature dof, from the
kinematics (:func:`pkm_ked.trajectory.rigid_motion`, sampled every ``rigid_dt`` and
interpolated by cubic splines, C^2 in time).

**Knots.** The matrices are refreshed at knots, a subset of the rigid sampling grid. The
*change* between two samples is the larger of the relative change of the platform's
compliance (Frobenius norm, rotations scaled by the robot's size) and of the six lowest
natural frequencies. It is measured at every sample (the matrices of the whole grid are
computed in batches by :func:`pkm_ked.matrices`), and the knots are chosen greedily so that
every sample is within ``knot_tol`` of the knot whose segment holds it and neighbouring knots
are within ``knot_tol`` of each other: a change between two knots is seen even when their own
matrices agree (no aliasing down to the grid step). Where two neighbouring samples already
differ by more than ``knot_tol`` the grid is refined there (their midpoint added, up to
:data:`REFINE_LEVELS` halvings); if that is not enough ``met`` is False and a warning names
``rigid_dt``. Knot k's matrices hold from the midpoint before it to the midpoint after it;
``frozen=True`` keeps the first pose's for the whole run. Only the knots' models are kept
past the choice, and each only for its segment.

**Stepping.** Between knots the system is linear time-invariant: in its M-orthonormal modes
(classical damping) the Newmark or generalized-alpha step runs for every mode at once as a
compiled loop over blocks of steps, keeping only the saved instants
(:meth:`pkm_ked.dynamics.modal.ModalPropagator.run_kept`; without numba the per-mode filter
of :meth:`~pkm_ked.dynamics.modal.ModalPropagator.run`), equal to the plain step loop to
round-off. At a knot the state is carried over to the new modes: the
quasi-static part of the displacement is the new model's (K^-1 F at that instant), the
dynamic remainder u - K_old^-1 F and the velocity are projected as fields, M-orthogonally
(q = Psi^T M_full u, Psi = Z Phi), and the acceleration restarts from the new equilibrium;
so a refresh does not put the structure out of equilibrium (no spurious vibration), and the
displacement jumps by the change of the static deflection between the knots' matrices. All modes are kept. Memory: the model, one
block of loads and the saved outputs.

Limitations (the paper's KED): no Coriolis or centrifugal coupling of elastic and rigid motion,
no stress stiffening, no feedback of the elastic motion on the trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
from scipy.interpolate import CubicSpline

from ..jit import ENABLED as _JIT, jit as _jit
from ..errors import ModelError, SolverError
from .integrators import gen_alpha_parameters, newmark_parameters
from .modal import ModalPropagator

__all__ = ["simulate", "Knots", "METHODS", "OUTPUTS"]

METHODS = ("newmark", "gen-alpha")
OUTPUTS = ("platform", "tool", "wrench", "reactions")
BLOCK = 20_000  # steps per block of loads (memory: n_modes * BLOCK * 8 bytes per array)
AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Knots:
    """Where the matrices were refreshed: ``t`` (n_knots,) s; ``change`` (n_knots - 1,) the
    change measure between neighbours; ``tol`` the tolerance; ``met`` False when the rigid
    sampling grid was too coarse to meet it."""

    t: np.ndarray
    change: np.ndarray
    tol: float
    met: bool


def _bad(msg, expected, got, hint=None):
    return ModelError(msg, expected=expected, got=str(got), hint=hint)


def _positive_time(name, v):
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise _bad(f"{name} must be a time in seconds", "a number > 0 (s)", repr(v)) from None
    if not np.isfinite(v) or v <= 0.0:
        raise _bad(f"{name} must be positive", f"{name} > 0 s", f"{v!r} s")
    return v


def _damping(robot, damping):
    """('rayleigh', (l1, l2)) | ('ratios', array) | None."""
    from ..solvers.matrices import damping_coefficients

    if damping == "file":
        dm = getattr(robot, "damping", None)
        if dm is not None and getattr(dm, "kind", "rayleigh") == "modal":
            return ("ratios", np.asarray(dm.ratios, dtype=float))
        if dm is None:
            return None
    if isinstance(damping, dict) and "ratios" in damping:
        return ("ratios", np.asarray(damping["ratios"], dtype=float))
    lam = damping_coefficients(robot, damping)
    return None if lam is None else ("rayleigh", lam)


# ------------------------------------------------------------------ knots


class _PoseModel:
    """One pose's constrained model (a row of :func:`pkm_ked.matrices`), its modes and its
    assembly (for the nodes of the rigid-acceleration map)."""

    def __init__(self, mats, i, asm, w2, Phi):
        self.M, self.K = mats.M[i], mats.K[i]
        self.Z, self.gravity = mats.Z[i], mats.gravity[i]
        self.wrench_map = mats.wrench_map[i]
        self.asm = asm
        self.Phi, self.omega = Phi, np.sqrt(w2)


class _KnotModel:
    """The modal model at one knot: Psi = Z Phi (n_full, m), omega, zeta, the modal loads'
    constant part and maps, and the inertia map for projections."""

    def __init__(self, pm: _PoseModel, damp, feats_G, par, dt, feats, span):
        Phi = pm.Phi
        self.omega = pm.omega
        if damp is None:
            self.zeta = np.zeros_like(self.omega)
        elif damp[0] == "rayleigh":
            l1, l2 = damp[1]
            self.zeta = l1 / (2 * self.omega) + l2 * self.omega / 2
        else:
            r = damp[1]
            m = self.omega.size
            self.zeta = np.concatenate([r, np.full(max(m - r.size, 0), r[-1])])[:m]
        self.Psi = pm.Z @ Phi  # (n_full, m)
        # (m, n_full): Psi^T M_full, from the sparse M_full (symmetric)
        self.PhiT_inertia = np.ascontiguousarray(np.asarray(pm.asm.M.T @ self.Psi).T)
        self.g = Phi.T @ pm.gravity
        self.W = Phi.T @ pm.wrench_map  # (m, 6)
        H = self.PhiT_inertia @ feats_G  # (m, n_feat)
        # the features are a cubic spline in time, so is their modal inertial load -H phi(t)
        # only the spline pieces over this knot's segment ``span`` (s)
        x = feats.x
        lo = max(int(np.searchsorted(x, span[0], side="right")) - 1, 0)
        hi = min(int(np.searchsorted(x, span[1], side="left")), x.size - 1)
        hi = max(hi, lo + 1)
        self.x, self.feats_c = x[lo:hi + 1], feats.c[:, lo:hi]
        self.B = _pieces(-H, self.feats_c, self.g, self.W)
        self.prop = ModalPropagator(self.omega, self.zeta, dt, par)

    def loads(self, w, t):
        """Modal loads (L, m), time-major: weights + wrench w (L, 6) at the reference point -
        inertia of the rigid motion at times t (L,), sorted, within the segment."""
        return _piecewise(self.x, self.B, t, w)


def _pieces(A, c, const, Aw):
    """B (pieces, 10, k) of :func:`_piecewise` for A phi(t) + const + Aw w: A (k, n_feat) on
    the features' cubic pieces c (4, pieces, n_feat) (scipy's PPoly layout), const (k,), Aw
    (k, 6) on the wrench."""
    B = np.empty((c.shape[1], 10, A.shape[0]))
    B[:, :4] = np.swapaxes(np.einsum("jf,kif->kij", A, c), 0, 1)
    B[:, 3] += const
    B[:, 4:] = Aw.T
    return B


def _piecewise(x, B, t, w):
    """(L, k) at the sorted times t (L,): per spline piece p (breakpoints x) the row
    [dx^3, dx^2, dx, 1, w] @ B[p], dx = t - x_p, w (L, 6) the wrench: a linear map of the
    features' cubic spline, a constant and the wrench in one BLAS product per piece (the
    pieces beyond the ends extrapolated, as scipy's PPoly)."""
    piece = np.clip(np.searchsorted(x, t, side="right") - 1, 0, B.shape[0] - 1)
    cut = np.concatenate([[0], np.flatnonzero(np.diff(piece)) + 1, [t.size]])
    f = np.empty((t.size, B.shape[2]))
    A = np.empty((t.size, 10))
    dx = t - x[piece]
    A[:, 2] = dx
    A[:, 1] = dx * dx
    A[:, 0] = A[:, 1] * dx
    A[:, 3] = 1.0
    A[:, 4:] = w
    for a, b in zip(cut[:-1], cut[1:]):
        np.matmul(A[a:b], B[piece[a]], out=f[a:b])
    return f


def _modes_batch(M, K):
    """All modes of N pencils (K, M) (N, n, n) at once: w2 (N, n) ascending and Phi (N, n, n)
    M-orthonormal, from the symmetric problem L^-1 K L^-T (M = L L^T). SolverError when a
    stiffness is not positive definite (a mechanism)."""
    L = np.linalg.cholesky(M)
    Li = np.linalg.inv(L)
    A = Li @ K @ np.swapaxes(Li, 1, 2)
    w2, V = np.linalg.eigh(0.5 * (A + np.swapaxes(A, 1, 2)))
    if np.any(w2 <= 0.0):
        raise SolverError("the constrained stiffness is not positive definite: a mechanism")
    return w2, np.swapaxes(Li, 1, 2) @ V


class _Samples:
    """The change measure's ingredients at every rigid sample (batched :func:`pkm_ked.matrices`):
    the platform's scaled compliance G (N, 6, 6) and the six lowest frequencies (N, 6); the
    matrices, modes and assembly views are kept for the knots' models."""

    def __init__(self, robot, poses, L, loop=False):
        from ..solvers.matrices import matrices, matrices_loop

        views = []
        self.mats = (matrices_loop if loop else matrices)(robot, poses, assemblies=views)
        self.views = views
        self.w2, self.Phi = _modes_batch(self.mats.M, self.mats.K)
        S = np.array([1.0, 1.0, 1.0, L, L, L])
        E6 = np.zeros((self.mats.n, 6))
        E6[:6] = np.eye(6)
        G = np.linalg.solve(self.mats.K, np.broadcast_to(E6, self.mats.K.shape[:1] + E6.shape))[:, :6]
        self.G = S[:, None] * G * S[None, :]
        self.omega6 = np.sqrt(self.w2[:, :6])

    def model(self, i) -> _PoseModel:
        return _PoseModel(self.mats, i, self.views[i], self.w2[i], self.Phi[i])


def _change(G, om, i, j):
    """The knot change measure (see the module doc) between samples i and the samples j."""
    j = np.atleast_1d(j)
    dG = np.linalg.norm(G[i] - G[j], axis=(1, 2)) / np.linalg.norm(G[j], axis=(1, 2))
    df = np.max(np.abs(om[i] / om[j] - 1.0), axis=1)
    return np.maximum(dG, df)


#: a knot at least every this many rigid samples, however little the matrices change (the
#: first knot grid of the earlier bisection: a slowly changing model is still refreshed)
MAX_SPAN = 8


def _greedy_knots(G, om, tol):
    """Knots (sample indices, first and last included, at most :data:`MAX_SPAN` samples
    apart) such that every sample is within ``tol`` of the knot whose segment (midpoint to
    midpoint) holds it, and neighbouring knots are within ``tol`` of each other; ``bad`` the sample intervals (a, a + 1) whose ends are
    already farther apart than ``tol`` (the grid is too coarse there)."""
    n = G.shape[0]
    knots, bad = [0], []
    k = 0
    while k < n - 1:
        best = None
        j = k + 1
        while j < n and j - k <= MAX_SPAN:
            cj = _change(G, om, k, j)[0]
            if cj > tol:
                break
            mid = 0.5 * (k + j)
            inner = np.arange(k + 1, j)
            ok = True
            if inner.size:
                first, second = inner[inner <= mid], inner[inner > mid]
                ok = ((first.size == 0 or _change(G, om, k, first).max() <= tol)
                      and (second.size == 0 or _change(G, om, j, second).max() <= tol))
            if ok:
                best = j
            j += 1
        if best is None:  # even the next sample is too far: take it, mark the interval
            bad.append(k)
            best = k + 1
        knots.append(best)
        k = best
    return knots, bad


def _merge_motion(a, b):
    """Two rigid motions (``t``, ``poses`` and ``bodies`` of per-time arrays) as one, sorted
    by time."""
    from ..trajectory.rigid_motion import BodyMotion

    t = np.concatenate([np.asarray(a.t), np.asarray(b.t)])
    order = np.argsort(t, kind="stable")
    poses = [(list(a.poses) + list(b.poses))[i] for i in order]
    bodies = {}
    for key, ba in a.bodies.items():
        bb = b.bodies[key]
        attrs = {f: np.concatenate([np.asarray(getattr(ba, f)), np.asarray(getattr(bb, f))])[order]
                 for f in ("R", "p_O", "v_O", "a_O", "omega", "alpha") if hasattr(ba, f)}
        bodies[key] = BodyMotion(**attrs) if isinstance(ba, BodyMotion) else SimpleNamespace(**attrs)
    return SimpleNamespace(t=t[order], poses=poses, bodies=bodies)


#: halvings of the rigid grid allowed where the knot tolerance needs it
REFINE_LEVELS = 3


def _rigid_grid(robot, trajectory, t_end, rigid_dt, motion, check_range):
    """The rigid-motion step ``h_r`` (s; ``rigid_dt``, default t_end/16 capped at 2 s), its
    grid ``t_r`` (at least 3 intervals), the sampler ``motion_at(t)`` (the file's joint limits checked
    at every sample when ``check_range``) and the length ``L`` (m) that scales the knot change."""
    h_r = min(t_end / 16, 2.0) if rigid_dt is None else _positive_time("rigid_dt", rigid_dt)
    n_r = max(int(np.ceil(t_end / h_r - 1e-9)), 3)
    t_r = np.linspace(0.0, t_end, n_r + 1)

    def motion_at(t):
        if motion is None:
            from ..trajectory import rigid_motion

            m = rigid_motion(robot, trajectory, t, check_range=check_range)
        else:
            m = motion(t)
        if check_range:
            _check_limits(robot, t, m.poses)
        return m

    L = float(max(np.linalg.norm(np.asarray(limb.mount.xyz)) for limb in robot.limbs) or 1.0)
    return h_r, t_r, motion_at, L


def _warn_knot_tol(change, tol, h_r, levels, stacklevel=3):
    """PkmKedWarning: the knots could not keep the tolerance ``tol`` on the rigid grid
    (step ``h_r`` s, halved up to ``levels`` times where needed); ``change`` between knots."""
    # the refresh tolerance is a promise on the result: say when the grid could not keep it
    import warnings

    from ..errors import PkmKedWarning

    refined = f", halved up to {levels} times where needed" if levels else ""
    warnings.warn(PkmKedWarning(
        f"the matrices change by up to {float(np.max(change)):.3g} between neighbouring knots, "
        f"more than the knot tolerance {tol:g}, on the rigid-motion grid (every "
        f"{h_r:.3g} s{refined}): pass a smaller rigid_dt (CLI: --rigid-dt), or a larger "
        "knot_tol (--knot-tol)"), stacklevel=stacklevel)


def _choose_knots(robot, poses, tol, frozen, L):
    """(knots, their pose models, change, met) on the given rigid samples ``poses``, without
    refining the grid (the clearance KED's entry, :mod:`pkm_ked.clearance.ked`; see
    :func:`_choose_knots_refined`)."""
    rm = SimpleNamespace(t=np.arange(len(poses), dtype=float), poses=list(poses), bodies={})
    knots, pms, change, met, _ = _choose_knots_refined(robot, rm, None, tol, frozen, L, levels=0,
                                                       loop=True)
    return knots, pms, change, met


def _choose_knots_refined(robot, rm, motion_at, tol, frozen, L, levels=None, loop=False):
    """The knots (indices into the rigid samples), their pose models, the change measure
    between neighbours, whether the tolerance was met, and the rigid motion (refined: where
    two neighbouring samples differ by more than ``tol``, their midpoint is added, up to
    ``levels`` (default :data:`REFINE_LEVELS`) halvings; ``motion_at(t)`` gives the rigid
    motion at new times)."""
    levels = REFINE_LEVELS if levels is None else int(levels)
    if frozen or len(rm.poses) == 1:
        sm = _Samples(robot, rm.poses[:1], L, loop)
        return [0], [sm.model(0)], np.zeros(0), True, rm
    sm = _Samples(robot, rm.poses, L, loop)
    G, om = sm.G, sm.omega6
    for level in range(levels + 1):
        knots, bad = _greedy_knots(G, om, tol)
        if not bad or level == levels:
            break
        t = np.asarray(rm.t)
        t_new = 0.5 * (t[bad] + t[np.asarray(bad) + 1])
        extra = motion_at(t_new)
        sx = _Samples(robot, extra.poses, L, loop)
        order = np.argsort(np.concatenate([t, t_new]), kind="stable")
        rm = _merge_motion(SimpleNamespace(t=t, poses=rm.poses, bodies=rm.bodies),
                           SimpleNamespace(t=t_new, poses=extra.poses, bodies=extra.bodies))
        G, om = np.concatenate([G, sx.G])[order], np.concatenate([om, sx.omega6])[order]
        sm = _Merged(sm, sx, order)
    change = np.array([_change(G, om, a, b)[0] for a, b in zip(knots[:-1], knots[1:])])
    return knots, [sm.model(i) for i in knots], change, not bad, rm


class _Merged:
    """Two :class:`_Samples` seen as one, in the order ``order`` of their concatenation."""

    def __init__(self, a, b, order):
        self.parts = [(a, i) for i in range(_n(a))] + [(b, i) for i in range(_n(b))]
        self.parts = [self.parts[i] for i in order]

    def model(self, i):
        src, j = self.parts[i]
        return src.model(j)


def _n(sm):
    return len(sm.parts) if isinstance(sm, _Merged) else sm.mats.n_poses


def _check_limits(robot, t, poses):
    """KinematicsError naming the time and the limb at the first rigid sample whose pose is
    outside a joint limit of the robot file (:func:`pkm_ked.kinematics.check_joint_limits`)."""
    from ..errors import KinematicsError
    from ..kinematics import check_joint_limits
    from ..trajectory.rigid_motion import _at_time

    for tk, p in zip(np.asarray(t, dtype=float), poses):
        try:
            check_joint_limits(robot, p)
        except KinematicsError as err:
            raise _at_time(err, float(tk)) from None


# ------------------------------------------------------------------ rigid motion


def _features_G(asm, p_O):
    """G (n_full, 12 * n_bodies): rigid-dof accelerations from the per-body features
    [a_O (3), alpha (3), S (6) = sym(omega omega^T - |omega|^2 I) as xx yy zz xy xz yz], with r
    the node positions relative to each body's origin ``p_O[key]`` at this pose."""
    G = np.zeros((asm.n_dofs, 12 * len(asm.bodies)))
    # every node of every body at once: its translation dof rows t (N, 3), rotation dof rows
    # rr (N, 3), its body's first feature column c (N,), r (N, 3)
    t, rr, c, r = [], [], [], []
    for ib, b in enumerate(asm.bodies):
        first = b.first_dof + b.node_dofs * np.arange(b.n_nodes)
        t.append(first[:, None] + np.arange(3))
        rr.append(first[:, None] + np.arange(3, 6))
        c.append(np.full(b.n_nodes, 12 * ib))
        r.append(np.asarray(b.nodes, dtype=float) - np.asarray(p_O[b.key], dtype=float))
    t, rr, c, r = np.concatenate(t), np.concatenate(rr), np.concatenate(c), np.concatenate(r)
    rx, ry, rz = r[:, 0], r[:, 1], r[:, 2]
    for k in range(3):  # a_O: identity on the translations; alpha: identity on the rotations
        G[t[:, k], c + k] = 1.0
        G[rr[:, k], c + 3 + k] = 1.0
    # alpha x r = -hat(r) alpha on the translations
    G[t[:, 0], c + 4], G[t[:, 0], c + 5] = rz, -ry
    G[t[:, 1], c + 3], G[t[:, 1], c + 5] = -rz, rx
    G[t[:, 2], c + 3], G[t[:, 2], c + 4] = ry, -rx
    # (omega omega^T - |omega|^2 I) r from the six entries xx yy zz xy xz yz
    G[t[:, 0], c + 6], G[t[:, 0], c + 9], G[t[:, 0], c + 10] = rx, ry, rz
    G[t[:, 1], c + 7], G[t[:, 1], c + 9], G[t[:, 1], c + 11] = ry, rx, rz
    G[t[:, 2], c + 8], G[t[:, 2], c + 10], G[t[:, 2], c + 11] = rz, rx, ry
    return G


def _feature_series(motion, keys):
    """(n, 12 * n_bodies) features along the rigid grid."""
    cols = []
    for k in keys:
        b = motion.bodies[k]
        w = np.asarray(b.omega)
        ww = np.einsum("ni,nj->nij", w, w) - np.einsum("ni,ni->n", w, w)[:, None, None] * np.eye(3)
        S = np.stack([ww[:, 0, 0], ww[:, 1, 1], ww[:, 2, 2], ww[:, 0, 1], ww[:, 0, 2],
                      ww[:, 1, 2]], axis=1)
        cols += [np.asarray(b.a_O), np.asarray(b.alpha), S]
    return np.concatenate(cols, axis=1)


class _Platform:
    """Cubic-spline interpolants of the platform's motion (for the serial chain's load)."""

    def __init__(self, t, body):
        self.s = {k: CubicSpline(t, np.asarray(getattr(body, k)), axis=0)
                  for k in ("R", "p_O", "v_O", "a_O", "omega", "alpha")}

    def at(self, t):
        from ..trajectory.rigid_motion import BodyMotion

        return BodyMotion(**{k: s(t) for k, s in self.s.items()})


class _ChainLoads:
    """The serial chain's loads on the platform, base frame, moments about the reference
    point: ``loads(t)`` -> ``(W_load, more)``. W_load (L, 6) at every instant t is the
    chain's full wrench W_total (gravity, process force, inertia: the equivalent load of the
    paper's Fig. 10) minus what the chain's rest payloads already put in the model's weights
    and mass (that part moves with the platform only, so it is taken on the rigid sampling
    grid and interpolated like the rigid motion); ``more(idx)`` gives W_total (k, 6) and the
    tool point relative to the reference point r_tool (k, 3) at the instants t[idx] only (the
    saved ones). The chain is evaluated at every instant, or, when ``load_dt`` > dt, every
    ``load_dt`` on a fixed grid and interpolated by :data:`LOAD_POINTS`-point Lagrange
    polynomials (the nearest nodes of that grid: the same interpolant whatever the block;
    error O(load_dt^6 d^6W/dt^6), measured by benchmarks/ked.py)."""

    def __init__(self, robot, trajectory, t_r, body, serial_model, r_ref, load_dt, dt):
        from ..serial.kinematics import chain_motion
        from ..serial.rnea import chain_wrench
        from ..serial.wrench import mount_motion, rest_payload_wrench

        self.robot, self.trajectory, self.chain = robot, trajectory, robot.serial_chain
        self.model, self.r_ref = serial_model, r_ref
        self.load_dt, self.dt, self.t_end = load_dt, dt, float(t_r[-1])
        self.platform = _Platform(t_r, body)
        self._fns = chain_motion, chain_wrench, mount_motion
        st = trajectory.evaluate(t_r[:1])
        if tuple(st.serial_joints) != self.chain.joint_names:
            raise ModelError(f"the trajectory drives {list(st.serial_joints)}, the serial chain "
                             f"has {list(self.chain.joint_names)}", path="serial_chain",
                             expected=repr(list(self.chain.joint_names)),
                             got=repr(list(st.serial_joints)))
        mount = mount_motion(robot, body)
        rest = rest_payload_wrench(robot, body)
        rest[:, 3:] += np.cross(mount.p - self._p_ref(body), rest[:, :3])
        self.rest = CubicSpline(t_r, rest, axis=0)
        # the load_dt grid: nodes k load_dt, k = 0..K, and t_end when it is off the grid
        self._K = K = int(np.floor(self.t_end / load_dt + 1e-9))
        self._n_nodes = K + 1 + int(self.t_end - K * load_dt > 1e-9 * load_dt)
        self._chunks = {}

    def _p_ref(self, pm):
        return np.asarray(pm.p_O) + np.asarray(pm.R) @ self.r_ref

    def _exact(self, t):
        chain_motion, chain_wrench, mount_motion = self._fns
        st = self.trajectory.evaluate(t)
        pm = self.platform.at(t)
        mount = mount_motion(self.robot, pm)
        cm = chain_motion(self.chain, mount, st.q, st.qd, st.qdd)
        W = np.array(chain_wrench(self.chain, cm, self.robot.gravity, model=self.model),
                     dtype=float)
        p_ref = self._p_ref(pm)
        W[:, 3:] += np.cross(mount.p - p_ref, W[:, :3])
        fr = cm.frames[self.chain.tool.body]
        return W, fr.p + fr.R @ np.asarray(self.chain.tool.xyz, float) - p_ref

    def __call__(self, t):
        """(W_load, W_total, r_tool) at every instant t: with ``load_dt`` > dt by cubic
        splines through the chain evaluated every ``load_dt`` over t's span (the clearance
        path's tabulation; :meth:`block` is the linear path's)."""
        if self.load_dt > self.dt * (1 + 1e-9):
            h = self.load_dt
            lo, hi = max(t[0] - 2 * h, 0.0), min(t[-1] + 2 * h, self.t_end)
            tc = np.linspace(lo, hi, max(int(np.ceil((hi - lo) / h)) + 1, 4))
            Wc, rc = self._exact(tc)
            W, r_tool = CubicSpline(tc, Wc, axis=0)(t), CubicSpline(tc, rc, axis=0)(t)
        else:
            W, r_tool = self._exact(t)
        return W - self.rest(t), W, r_tool

    def _nodes(self, k0, k1):
        """Times (s), W_load and r_tool at the nodes k0..k1 of the ``load_dt`` grid (k h,
        and t_end last when it is off the grid), evaluated :data:`LOAD_CHUNK` nodes at a
        time (one call of the vectorized chain per chunk, not per block) and kept while
        the blocks, which run forward in time, still need them."""
        C = LOAD_CHUNK
        for c in [c for c in self._chunks if c < k0 // C]:
            del self._chunks[c]
        parts = []
        for c in range(k0 // C, k1 // C + 1):
            if c not in self._chunks:
                a, b = c * C, min((c + 1) * C, self._n_nodes) - 1
                tc = np.arange(a, min(b, self._K) + 1) * self.load_dt
                if b > self._K:  # t_end, off the grid
                    tc = np.append(tc, self.t_end)
                Wc, rc = self._exact(tc)
                self._chunks[c] = (tc, Wc - self.rest(tc), rc)
            parts.append(self._chunks[c])
        lo, hi = k0 - (k0 // C) * C, k1 - (k1 // C) * C + 1
        if len(parts) == 1:
            return tuple(a[lo:hi] for a in parts[0])
        return tuple(np.concatenate([parts[0][i][lo:]] + [p[i] for p in parts[1:-1]]
                                    + [parts[-1][i][:hi]]) for i in range(3))

    def block(self, t):
        """(W_load at every instant t, more(idx) -> (W_total, r_tool) at t[idx])."""
        h, K = self.load_dt, self._K
        if h > self.dt * (1 + 1e-9) and K + 1 >= LOAD_POINTS:
            k0 = max(int(np.floor(t[0] / h)) - LOAD_POINTS // 2, 0)
            k1 = min(int(np.floor(t[-1] / h)) + LOAD_POINTS // 2 + 1, K)
            if k1 == K:
                k1 = self._n_nodes - 1
            tc, Wc_load, rc = self._nodes(k0, k1)
            Wr = _lagrange_interp(tc, np.hstack([Wc_load, rc]), t, LOAD_POINTS)
            W_load, r_tool = Wr[:, :6], Wr[:, 6:]

            def more(idx):
                return W_load[idx] + self.rest(t[idx]), r_tool[idx]
        else:
            W, r_tool = self._exact(t)
            W_load = W - self.rest(t)

            def more(idx):
                return W[idx], r_tool[idx]
        return W_load, more


#: nodes of the Lagrange interpolation of the serial chain's wrench (load_dt > dt)
LOAD_POINTS = 6
#: nodes of the ``load_dt`` grid per evaluation of the serial chain (its (n, 3, 3) temporaries
#: stay in cache: 2.5 us a node against 3.8 us at 16k)
LOAD_CHUNK = 4096


def _lagrange(x, t, n):
    """First node j0 (L,) and weights (L, n) of the n-point Lagrange interpolation at times t
    (L,) from the sorted nodes x: the n nodes around each t (n/2 on each side, fewer at the
    ends)."""
    j0 = np.clip(np.searchsorted(x, t, side="right") - n // 2, 0, x.size - n)
    X = x[j0[:, None] + np.arange(n)]
    d = t[:, None] - X
    w = np.ones_like(X)
    for j in range(n):
        for m in range(n):
            if m != j:
                w[:, j] *= d[:, m] / (X[:, j] - X[:, m])
    return j0, w


def _interp(vals, j0, w):
    """sum_j w[:, j] vals[j0 + j]: (L, ...) from node values (n_nodes, ...)."""
    out = w[:, 0, None] * vals[j0]
    for j in range(1, w.shape[1]):
        out += w[:, j, None] * vals[j0 + j]
    return out


def _lagrange_interp(x, vals, t, n):
    """:func:`_interp` of the node values ``vals`` (n_nodes, k) with the :func:`_lagrange`
    weights at times t (L,): (L, k); compiled (numba: the same arithmetic point by point,
    without the (L, n) temporaries), else through those two."""
    if not _JIT:
        j0, w = _lagrange(x, t, n)
        return _interp(vals, j0, w)
    t = np.ascontiguousarray(t, dtype=float)
    j0 = np.clip(np.searchsorted(x, t, side="right") - n // 2, 0, x.size - n).astype(np.int64)
    out = np.empty((t.size, vals.shape[1]))
    _lagrange_kernel(np.ascontiguousarray(x, dtype=float), t, j0,
                     np.ascontiguousarray(vals, dtype=float), n, out)
    return out


@_jit("void(float64[::1], float64[::1], int64[::1], float64[:, ::1], int64, float64[:, ::1])")
def _lagrange_kernel(x, t, j0, vals, n, out):
    """out[l] = sum_j w_j vals[j0[l] + j], w_j = prod_{m != j} (t - x_m) / (x_j - x_m) over
    the n nodes from j0[l] (the operations of :func:`_lagrange` and :func:`_interp`)."""
    k = vals.shape[1]
    w = np.empty(n)
    for i in range(t.size):
        a = j0[i]
        for j in range(n):
            w[j] = 1.0
        for j in range(n):
            for m in range(n):
                if m != j:
                    w[j] *= (t[i] - x[a + m]) / (x[a + j] - x[a + m])
        for c in range(k):
            out[i, c] = w[0] * vals[a, c]
        for j in range(1, n):
            for c in range(k):
                out[i, c] += w[j] * vals[a + j, c]


def _given_loads(wrench):
    """Loads from a callable t (L,) -> (L, 6) wrench at the reference point (or none)."""

    def loads(t):
        if wrench is None:
            w = np.zeros((t.size, 6))
        else:
            w = np.asarray(wrench(t), dtype=float).reshape(t.size, 6)
            if not np.all(np.isfinite(w)):
                raise _bad("the wrench is not finite", "finite [F, M] (N, N m)", "NaN or inf")
        return w, lambda idx: (w[idx], None)

    return _GivenLoads(loads)


class _GivenLoads:
    """A given wrench as :class:`_ChainLoads`: ``block(t)`` -> (w, more), ``(t)`` -> (w, w, None)."""

    def __init__(self, block):
        self.block = block

    def __call__(self, t):
        w, _ = self.block(t)
        return w, w, None


# ------------------------------------------------------------------ output


_JOINT = ("time", "joint", "axis")
VARS = {
    "platform_translation": (("time", "axis"), "m",
                             "elastic displacement of the platform reference point"),
    "platform_rotation": (("time", "axis"), "rad",
                          "elastic rotation of the platform (small rotation vector)"),
    "tool_translation": (("time", "axis"), "m",
                         "elastic displacement of the tool point (rigid serial chain)"),
    "wrench_force": (("time", "axis"), "N", "equivalent force on the platform"),
    "wrench_moment": (("time", "axis"), "N m",
                      "equivalent moment on the platform about the reference point"),
    "reaction_force": (_JOINT, "N", "joint reaction force, parent on child, total"),
    "reaction_moment": (_JOINT, "N m", "joint reaction moment about the joint centre, total"),
    "reaction_force_dynamic": (_JOINT, "N", "joint reaction force, dynamic part (total minus "
                               "the static reaction under the same external loads)"),
    "reaction_moment_dynamic": (_JOINT, "N m", "joint reaction moment, dynamic part"),
}


def _abandon_output(atomic) -> None:
    """An unfinished output (the writer dropped by an exception): remove its temporary file."""
    try:
        atomic.__exit__(KeyboardInterrupt, KeyboardInterrupt(), None)
    except BaseException:  # noqa: BLE001 - best effort while unwinding
        pass


class _Writer:
    """Saved outputs in memory, and appended to a NetCDF file when ``path`` is given."""

    def __init__(self, path, names, joints, n_hint: int = 0):
        self.names, self.joints = names, tuple(joints)
        # preallocated for the ``n_hint`` instants expected (grown if more come): the
        # dataset takes the arrays as they are, no concatenation at the end (peak memory)
        self.n, self.cap = 0, max(int(n_hint), 1)
        self.buf = None
        self.t = np.empty(self.cap)
        self.f = None
        if path is not None:
            import weakref

            import h5netcdf

            from ..outputs import atomic_output

            # written to a temporary file beside ``path``, renamed when complete (dataset());
            # an interrupted run leaves the old file, and removes the temporary one
            self._atomic = atomic_output(path)
            tmp = self._atomic.__enter__()
            self._abandon = weakref.finalize(self, _abandon_output, self._atomic)
            self.f = h5netcdf.File(str(tmp), "w")
            self.f.dimensions = {"time": None, "axis": 3, "joint": len(self.joints)}
            v = self.f.create_variable("time", ("time",), float, chunks=(4096,))
            v.attrs.update(units="s", standard_name="time", long_name="time")
            a = self.f.create_variable("axis", ("axis",), "S1")
            a[:] = np.array([b"x", b"y", b"z"])
            if self.joints:
                w = max(len(j) for j in self.joints)
                jv = self.f.create_variable("joint", ("joint",), f"S{w}")
                jv[:] = np.array([j.encode() for j in self.joints])
            for k in names:
                dims, u, ln = VARS[k]
                shape = tuple(4096 if d == "time" else self.f.dimensions[d].size for d in dims)
                v = self.f.create_variable(k, dims, float, chunks=shape)
                v.attrs.update(units=u, long_name=ln + " (base frame)")

    def add(self, t, values):
        if t.size == 0:
            return
        n0, n1 = self.n, self.n + t.size
        if self.buf is None:
            self.buf = {k: np.empty((self.cap,) + np.shape(values[k])[1:]) for k in self.names}
        if n1 > self.cap:
            self.cap = max(n1, 2 * self.cap)
            self.t = np.resize(self.t, self.cap)
            self.buf = {k: np.resize(v, (self.cap,) + v.shape[1:]) for k, v in self.buf.items()}
        self.t[n0:n1] = t
        for k in self.names:
            self.buf[k][n0:n1] = values[k]
        self.n = n1
        if self.f is not None:
            n0 = self.f.dimensions["time"].size
            n1 = n0 + t.size
            self.f.resize_dimension("time", n1)
            self.f.variables["time"][n0:n1] = t
            for k in self.names:
                self.f.variables[k][n0:n1, ...] = values[k]

    def dataset(self, attrs, knots):
        import xarray as xr

        t = self.t[:self.n]
        data = {}
        for k in self.names:
            dims, u, ln = VARS[k]
            v = (self.buf[k][:self.n] if self.buf is not None else
                 np.zeros((0,) + tuple(3 if d == "axis" else len(self.joints) for d in dims[1:])))
            data[k] = (dims, v, {"units": u, "long_name": ln + " (base frame)"})
        data["knot_time"] = (("knot",), knots.t, {"units": "s",
                                                  "long_name": "times the matrices were refreshed"})
        coords = {"time": ("time", t, {"units": "s", "standard_name": "time", "long_name": "time"}),
                  "axis": ("axis", list(AXES))}
        if self.joints:
            coords["joint"] = ("joint", list(self.joints))
        ds = xr.Dataset(data, coords=coords, attrs=attrs)
        if self.f is not None:
            self.f.dimensions["knot"] = knots.t.size
            v = self.f.create_variable("knot_time", ("knot",), float)
            v[:] = knots.t
            v.attrs.update(units="s", long_name="times the matrices were refreshed")
            self.f.attrs.update(attrs)
            self.f.close()
            self._abandon.detach()
            self._atomic.__exit__(None, None, None)
        return ds


# ------------------------------------------------------------------ reactions


class _Reactions:
    """Linear maps from the modal state and the loads to every joint's reaction at a knot.

    With r = F_ext - M_full u_r'' - K u - f_damp - M u'' (the out-of-balance force every dof
    carries, which the rigid constraints take), the multipliers are lambda = (C C^T)^-1 C r
    (as :func:`pkm_ked.solvers.static.reactions_from`) and each joint's wrench, parent on
    child, base frame, is its springs' and constraints' share. The dynamic part is the total
    minus the static reaction under the same external loads F_ext (weights and wrench) at that
    pose."""

    def __init__(self, pm, km, damp, feats_G):
        import scipy.sparse as sp

        asm = pm.asm
        n = asm.n_dofs
        Cc = sp.csr_matrix(asm.C)
        Cd = Cc.toarray()
        K, M = sp.csr_matrix(asm.K), sp.csr_matrix(asm.M)
        Psi = km.Psi
        # static reaction map under F_ext: u_s = Z K_r^-1 Z^T F_ext, applied to the only two
        # external loads it meets (the weights and a wrench at the reference point)
        FB = np.zeros((n, 7))
        FB[:, 0], FB[:6, 1:] = asm.F_gravity, np.eye(6)
        Ys = pm.Z @ np.linalg.solve(pm.K, pm.Z.T @ FB)  # (n, 7)
        # every force field the multipliers lambda = (C C^T)^-1 C r meet, projected on the
        # constraints before the solve (C is sparse): Lam (m, ...) per field
        nm = Psi.shape[1]
        Y = np.hstack([np.asarray(K @ Psi), np.asarray(M @ Psi), np.asarray(K @ Ys), FB,
                       np.asarray(M @ feats_G)])
        Lam = np.linalg.solve(Cd @ Cd.T, np.asarray(Cc @ Y)) if Cd.shape[0] else None
        # per joint, parent on child: its springs' share Ru (nonzero on its cols only) and the
        # multipliers of its rigid directions
        Ru = np.zeros((6 * len(asm.joints), n))
        RY = np.zeros((Ru.shape[0], Y.shape[1]))
        for k, j in enumerate(asm.joints):
            T = j.T()
            Ru[6 * k:6 * k + 6, j.cols] = -T @ (np.where(j.spring_mask, j.stiffness, 0.0)[:, None]
                                                * j.G)
            rig = np.flatnonzero(j.constraint_rows >= 0)
            if rig.size:
                RY[6 * k:6 * k + 6] = -T[:, rig] @ Lam[j.constraint_rows[rig]]
        RKPsi, RMPsi = RY[:, :nm], RY[:, nm:2 * nm]
        RKYs, RFB, RMG = RY[:, 2 * nm:2 * nm + 7], RY[:, 2 * nm + 7:2 * nm + 14], RY[:, 2 * nm + 14:]
        if damp is not None and damp[0] == "rayleigh":
            RDPsi = damp[1][0] * RMPsi + damp[1][1] * RKPsi
        else:
            RDPsi = RMPsi * (2.0 * km.zeta * km.omega)[None, :]
        # [Aq | Aqd | Aqdd] on the states (q, qd, qdd) stacked as the propagator keeps them
        self.AxT = np.ascontiguousarray(np.hstack([Ru @ Psi - RKPsi, -RDPsi, -RMPsi]).T)
        QsFB = Ru @ Ys - RKYs + RFB
        # the rigid inertia -RS M G phi(t), the weights and the wrench, on the segment's pieces
        self.x, self.B = km.x, _pieces(-RMG, km.feats_c, RFB[:, 0], RFB[:, 1:])
        self.r0_s, self.AwT_s = QsFB[:, 0].copy(), np.ascontiguousarray(QsFB[:, 1:].T)

    def __call__(self, kept, w, t):
        """Total and dynamic reactions (L, J, 6) at L instants t (s) of the segment: ``kept``
        (L, 3, m) the modal states there (q, qd, qdd), ``w`` (L, 6) the wrench."""
        L = kept.shape[0]
        tot = kept.reshape(L, -1) @ self.AxT
        tot += _piecewise(self.x, self.B, t, w)
        st = w @ self.AwT_s
        st += self.r0_s
        return tot.reshape(L, -1, 6), (tot - st).reshape(L, -1, 6)


# ------------------------------------------------------------------ simulate


def simulate(robot, trajectory, t_end, dt, *, damping="file", method: str = "newmark",
             rho_inf: float = 0.8, outputs=OUTPUTS, save_every=None, knot_tol: float = 0.02,
             rigid_dt=None, frozen: bool = False, wrench=None, serial_model: str = "recursive",
             initial: str = "static", out=None, progress=None, motion=None,
             check_range: bool = True, load_dt=None, clearance=False, clearance_options=None):
    """The elastic motion of ``robot`` along ``trajectory`` from t = 0 to ``t_end`` with step
    ``dt`` (s); see the module doc. Returns an ``xarray.Dataset`` with a ``time`` dimension
    (every ``save_every`` s, default every step) and an ``axis`` (x, y, z) dimension:
    ``platform_translation`` (m) and ``platform_rotation`` (rad) of the reference point
    (``outputs`` has "platform"), ``wrench_force`` (N) and ``wrench_moment`` (N m, about the
    reference point) ("wrench"); ``knot_time`` (s); attributes with the method, step, knots'
    tolerance and whether it was met. Written to NetCDF at ``out`` block by block.

    ``damping``: ``"file"`` (the robot file's, none if it has none), None, (lambda1, lambda2)
    or {"ratios": [...]} (modal damping ratios, the last repeated). ``method``: "newmark"
    (average acceleration) or "gen-alpha" (``rho_inf``). ``knot_tol``: the allowed change of
    the matrices between knots; ``frozen``: one knot at t = 0. ``rigid_dt``: the rigid-motion
    sampling step (default min(t_end / 16, 2 s); halved where the knot tolerance needs it). ``wrench``: a callable t (n,) -> (n, 6)
    [F, M] at the reference point, base frame, instead of the serial chain's.
    ``initial``: "static" (the quasi-static deflection at t = 0, at rest) or "rest".
    ``progress``: a callable(fraction done). ``motion``: a callable t -> rigid motion (as
    :func:`pkm_ked.trajectory.rigid_motion`), for trajectories given another way.
    ``load_dt``: evaluate the serial chain's wrench every ``load_dt`` s and interpolate it
    by 6-point Lagrange polynomials (default: every step, exact).
    ``check_range``: stop (KinematicsError naming the time) where a coordinate leaves its
    declared range, and (naming the time and the limb) at the first rigid sample outside a
    joint limit of the file; an unreachable pose always stops, naming the time and the limb.
    The joint limits and the matrices' change are checked at the rigid samples only (every
    ``rigid_dt``, halved where the knot tolerance needs it; the dataset's attributes
    ``rigid_dt_s`` and ``n_rigid_samples``): what happens between two samples is not seen.
    ``clearance``: True (the robot file's bearing clearances, their nominal values) or a
    mapping {bearing name: {"radial": m, "axial": m}} overriding some: the coupled nonlinear
    run of :func:`pkm_ked.clearance.ked.simulate_clearance` (``clearance_options``: its
    :class:`~pkm_ked.clearance.ked.ClearanceOptions`); False (default): this linear path.
    """
    if clearance is not False and clearance is not None:
        from ..clearance.ked import simulate_clearance

        if method != "newmark":
            raise _bad("with clearance the integrator is chosen by clearance_options['method']",
                       "method='newmark' (the trapezoidal rule)", repr(method))
        return simulate_clearance(
            robot, trajectory, t_end, dt, clearance=clearance, clearance_options=clearance_options,
            damping=damping, save_every=save_every, outputs=None if outputs is OUTPUTS else outputs,
            knot_tol=knot_tol, rigid_dt=rigid_dt, frozen=frozen, wrench=wrench,
            serial_model=serial_model, initial=initial, out=out, progress=progress, motion=motion,
            check_range=check_range, load_dt=load_dt)

    t_end = _positive_time("t_end", t_end)
    dt = _positive_time("dt", dt)
    if method not in METHODS:
        raise _bad("unknown integration method", " or ".join(METHODS), repr(method))
    if initial not in ("static", "rest"):
        raise _bad("unknown initial state", "'static' or 'rest'", repr(initial))
    outputs = tuple(outputs)
    for o in outputs:
        if o not in OUTPUTS:
            raise _bad("unknown output", f"some of {OUTPUTS}", repr(o))
    n_steps = int(round(t_end / dt))
    if n_steps < 1 or abs(n_steps * dt - t_end) > 1e-9 * t_end:
        raise _bad("t_end must be a whole number of steps", f"t_end / dt an integer (dt = {dt} s)",
                   f"t_end / dt = {t_end / dt:.6g}")
    spacing = getattr(trajectory, "spacing", None)
    if spacing is not None and dt > float(spacing) * (1 + 1e-9):
        raise ModelError("the time step is larger than the trajectory table's spacing",
                         file=getattr(trajectory, "file", None),
                         line=getattr(trajectory, "header_line", None), expected=f"dt <= {spacing} s",
                         got=f"dt = {dt} s", hint="interpolating a table needs dt at most its "
                         "row spacing; give a smaller --dt")
    stride = 1 if save_every is None else int(round(_positive_time("save_every", save_every) / dt))
    if stride < 1 or abs(stride * dt - (save_every or dt)) > 1e-9 * (save_every or dt):
        raise _bad("save_every must be a whole number of steps", f"a multiple of dt = {dt} s",
                   f"{save_every} s")
    if not np.isfinite(knot_tol) or knot_tol <= 0:
        raise _bad("the knot tolerance must be positive", "knot_tol > 0", repr(knot_tol))
    par = newmark_parameters() if method == "newmark" else gen_alpha_parameters(rho_inf)
    damp = _damping(robot, damping)

    # rigid motion on the sampling grid (poses, body motion), knots, the knot models
    h_r, t_r, motion_at, L = _rigid_grid(robot, trajectory, t_end, rigid_dt, motion, check_range)
    rm = motion_at(t_r)
    if not hasattr(rm, "t"):
        rm = SimpleNamespace(t=t_r, poses=rm.poses, bodies=rm.bodies)
    k_idx, pms, change, met, rm = _choose_knots_refined(robot, rm, motion_at, knot_tol, frozen, L)
    t_r = np.asarray(rm.t, dtype=float)
    knots = Knots(t=t_r[k_idx], change=change, tol=float(knot_tol), met=bool(met))
    if not met:
        _warn_knot_tol(change, knot_tol, h_r, REFINE_LEVELS)
    asm_keys = [b.key for b in pms[0].asm.bodies]
    feats = CubicSpline(t_r, _feature_series(rm, asm_keys), axis=0)

    def knot_model(j, t_a, t_b):
        """Knot j's modal model for the segment [t_a, t_b] (built when its segment starts
        and dropped after it: memory stays one knot's model, not all of them)."""
        i, pm = k_idx[j], pms[j]
        p_O = {k: np.asarray(rm.bodies[k].p_O[i]) for k in asm_keys}
        G = _features_G(pm.asm, p_O)
        km = _KnotModel(pm, damp, G, par, dt, feats, (t_a, t_b))
        km.reactions = _Reactions(pm, km, damp, G) if "reactions" in outputs else None
        pms[j] = None
        return km
    r_ref = np.asarray(robot.platform.reference_point, dtype=float)
    if wrench is None and getattr(robot, "serial_chain", None) is not None:
        h_l = dt if load_dt is None else _positive_time("load_dt", load_dt)
        chain_loads = _ChainLoads(robot, trajectory, t_r, rm.bodies["platform"], serial_model,
                                  r_ref, h_l, dt)
    else:
        chain_loads = _given_loads(wrench)

    # segment boundaries (step indices): midpoints between knots
    tk = knots.t
    bounds = [0] + [int(round(0.5 * (a + b) / dt)) for a, b in zip(tk[:-1], tk[1:])] + [n_steps]
    has_tool = ("tool" in outputs and wrench is None
                and getattr(robot, "serial_chain", None) is not None)
    names = {"platform": ("platform_translation", "platform_rotation"),
             "tool": ("tool_translation",) if has_tool else (),
             "wrench": ("wrench_force", "wrench_moment"),
             "reactions": ("reaction_force", "reaction_moment", "reaction_force_dynamic",
                           "reaction_moment_dynamic")}
    joints = [j.key for j in pms[0].asm.joints] if "reactions" in outputs else []
    writer = _Writer(out, [k for o in outputs for k in names[o]], joints, n_steps // stride + 1)

    def loads(model, s0, s1):
        t = np.arange(s0, s1 + 1) * dt
        w, more = chain_loads.block(t)
        return model.loads(w, t), dict(w=w, more=more, t=t)

    def save(model, kept, ld, idx):
        """Save the instants ``idx`` (indices into the block ``ld``: its times, wrench and
        ``more``) with the modal states ``kept`` (len(idx), 3, m) there (q, qd, qdd)."""
        if idx.size == 0:
            return
        vals = {}
        w_tot, r_tool = ld["more"](idx)
        u6 = kept[:, 0] @ model.Psi[:6].T
        if "platform" in outputs:
            vals["platform_translation"], vals["platform_rotation"] = u6[:, :3], u6[:, 3:]
        if has_tool:
            vals["tool_translation"] = u6[:, :3] + np.cross(u6[:, 3:], r_tool)
        if "wrench" in outputs:
            w = w_tot
            vals["wrench_force"], vals["wrench_moment"] = w[:, :3], w[:, 3:]
        if model.reactions is not None:
            tot, dyn = model.reactions(kept, ld["w"][idx], ld["t"][idx])
            vals["reaction_force"], vals["reaction_moment"] = tot[..., :3], tot[..., 3:]
            vals["reaction_force_dynamic"], vals["reaction_moment_dynamic"] = (dyn[..., :3],
                                                                               dyn[..., 3:])
        writer.add(ld["t"][idx], vals)

    x = None
    prev = None
    done = 0
    for seg in range(len(k_idx)):
        s_a, s_b = bounds[seg], bounds[seg + 1]
        if s_b <= s_a:
            pms[seg] = None
            continue
        model = knot_model(seg, s_a * dt, s_b * dt)
        s0 = s_a
        while s0 < s_b:
            s1 = min(s0 + BLOCK, s_b)
            f, ld = loads(model, s0, s1)  # f (L + 1, m) at steps s0..s1
            if x is None:  # the initial state, saved as the first instant
                q0 = f[0] / model.omega**2 if initial == "static" else np.zeros(f.shape[1])
                x = np.stack([q0, np.zeros_like(q0), f[0] - model.omega**2 * q0], axis=1)
                save(model, x.T[None], ld, np.array([0]))
            elif model is not prev:  # a knot: carry the state over to the new modes
                # the quasi-static part is the new model's own (K_new^-1 F); the dynamic
                # remainder and the velocity are projected (M-orthogonally) as fields
                f_old = prev_f_end
                r_full = prev.Psi @ (x[:, 0] - f_old / prev.omega**2)
                v_full = prev.Psi @ x[:, 1]
                q = f[0] / model.omega**2 + model.PhiT_inertia @ r_full
                qd = model.PhiT_inertia @ v_full
                x = np.stack([q, qd, f[0] - 2 * model.zeta * model.omega * qd
                              - model.omega**2 * q], axis=1)
            prev = model
            first = (-(s0 + 1)) % stride + 1  # the block's first saved step (1: step s0 + 1)
            kept, x = model.prop.run_kept(x, f, first, stride)
            save(model, kept, ld, first + stride * np.arange(kept.shape[0]))
            prev_f_end = f[-1]
            done += s1 - s0
            if progress is not None:
                progress(done / n_steps)
            s0 = s1
    attrs = {"method": method, "rho_inf": float(rho_inf) if method == "gen-alpha" else -1.0,
             "dt_s": dt, "t_end_s": t_end, "knot_tol": float(knot_tol),
             "knot_tol_met": int(knots.met), "n_knots": int(tk.size), "frozen": int(bool(frozen)),
             "rigid_dt_s": float(h_r), "n_rigid_samples": int(t_r.size),
             "damping": "none" if damp is None else (
                 f"rayleigh lambda1={damp[1][0]} 1/s lambda2={damp[1][1]} s"
                 if damp[0] == "rayleigh" else "modal ratios " + ",".join(map(str, damp[1]))),
             "Conventions": "CF-1.8", "title": f"elastic motion of {robot.name} along "
             f"{getattr(trajectory, 'name', 'a trajectory')}"}
    ds = writer.dataset(attrs, knots)
    ds.attrs["knot_change_max"] = float(change.max()) if change.size else 0.0
    return ds
