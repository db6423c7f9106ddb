"""Time integration of a system with clearance contacts.

Two methods on the first-order form y' = f(t, y; δ̇₀) of a small nonlinear system whose
contact forces depend on the penetrations δ_i(t, y) and on the onset velocities δ̇₀_i (the
only history of the normal laws):

* ``"implicit"``: the trapezoidal rule (Newmark average acceleration on the first-order form),
  solved by Newton iterations with a finite-difference Jacobian that is reused while Newton
  converges fast. The local error is estimated from the difference to Heun's explicit
  trapezoid (both second order: LTE_trap ≈ (y_trap − y_heun)/3) and the step adapted to it.
  Contact onset is located by step control on penetration: a step that ends with a new contact
  deeper than ``onset_tolerance`` is rejected and retried with the step that reaches δ = 0 (by
  linear interpolation of the gap), so δ̇₀ is taken at the onset.
  With ``h_fixed`` the same scheme runs at fixed steps (no error control, no onset location: a
  step that closes a contact is solved again with the onset velocity interpolated in the gap),
  to compare with codes run at a fixed step.
* ``"explicit"``: scipy's DOP853 (or RK45) with terminal events at every contact onset and
  separation; δ̇₀ is the penetration rate at the located onset.

Speed: a problem may offer a :class:`ContactKernel` (its ``kernel`` attribute), the same model
as plain functions of arrays; when they are compiled (:mod:`.jit`, numba) the whole implicit
run is compiled code. Without a kernel, or without numba, the same algorithm runs in Python on
the problem's methods.

Every run returns :class:`RunStats`: accepted and rejected steps, Newton iterations, impacts and
time in contact per contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, NamedTuple, Protocol

import numpy as np

from ..errors import SolverError
from . import jit

__all__ = ["ContactKernel", "ContactProblem", "RunStats", "Trajectory", "integrate"]


class ContactKernel(NamedTuple):
    """A problem's model as functions of arrays, in the calling convention of :mod:`.jit`
    (signatures ``jit.RHS``, ``jit.PENETRATIONS``, ``jit.OUTPUTS``, ``jit.JACOBIAN``), computing
    what the problem's methods compute. ``params`` (float64 (m,)) is passed to every call;
    ``n_outputs`` is the length of ``outputs``; ``jacobian`` (optional, ∂y'/∂y) replaces the
    finite differences. Used when every function is compiled (``@jit.jit(signature)`` with
    numba installed); otherwise the implicit method calls the problem's methods."""

    rhs: Callable
    penetrations: Callable
    outputs: Callable
    n_outputs: int
    params: np.ndarray
    jacobian: Callable | None = None


class ContactProblem(Protocol):
    """What the integrator needs from a model (all arrays are float64 numpy arrays)."""

    n_contacts: int
    #: absolute error tolerance per state (n,)
    atol: np.ndarray
    #: deepest acceptable penetration at the end of a step that starts a contact (m), per contact
    onset_tolerance: np.ndarray
    #: lower bound of δ̇₀ (m/s) per contact
    v_impact_min: np.ndarray

    def rhs(self, t: float, y: np.ndarray, v0: np.ndarray) -> np.ndarray: ...

    def penetrations(self, t: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(δ (m), δ̇ (m/s)) per contact; δ > 0 is penetration."""
        ...

    def outputs(self, t: float, y: np.ndarray, v0: np.ndarray) -> tuple[float, ...]:
        """Quantities recorded at every accepted step (see the model's ``output_names``)."""
        ...

    # Optional: ``kernel`` (a ContactKernel), the compiled fast path of the implicit method;
    # ``jacobian(t, y, v0) -> (n, n)`` (∂y'/∂y) instead of the finite-difference Jacobian.


@dataclass
class RunStats:
    """Per-run statistics. ``contact_time`` (s) and ``impacts`` per contact."""

    method: str
    steps: int = 0
    rejected_error: int = 0
    rejected_onset: int = 0
    newton_iterations: int = 0
    jacobians: int = 0
    rhs_evaluations: int = 0
    t_span: float = 0.0
    impacts: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    contact_time: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def rejected(self) -> int:
        return self.rejected_error + self.rejected_onset

    @property
    def contact_fraction(self) -> np.ndarray:
        """Fraction of the simulated time each contact was closed."""
        return self.contact_time / self.t_span if self.t_span > 0 else self.contact_time * 0.0

    def as_dict(self) -> dict:
        return {"method": self.method, "steps": self.steps, "rejected": self.rejected,
                "rejected_error": self.rejected_error, "rejected_onset": self.rejected_onset,
                "newton_iterations": self.newton_iterations, "jacobians": self.jacobians,
                "rhs_evaluations": self.rhs_evaluations, "t_span": self.t_span,
                "impacts": self.impacts.tolist(), "contact_fraction": self.contact_fraction.tolist()}


@dataclass
class Trajectory:
    """Accepted steps: ``t`` (N,), states ``y`` (N, n), recorded ``outputs`` (N, k)."""

    t: np.ndarray
    y: np.ndarray
    outputs: np.ndarray
    stats: RunStats


def integrate(problem: ContactProblem, y0, t0: float, t_end: float, *, method: str = "implicit",
              rtol: float = 1e-6, h0: float = 1e-6, h_max: float = 1e-4, h_min: float = 1e-13,
              v0_init=None, max_steps: int = 10_000_000,
              h_fixed: float | None = None) -> Trajectory:
    """Integrate ``problem`` from (t0, y0) to t_end; see the module docstring for the methods.

    ``v0_init``: initial onset velocities (m/s, per contact; default the problem's minimum),
    relevant when the run starts in contact. ``h_fixed`` (s, implicit only): fixed steps,
    round((t_end − t0)/h_fixed) of them, instead of adaptive ones.
    """
    y0 = np.array(y0, dtype=float)
    v0 = (np.array(problem.v_impact_min, dtype=float) if v0_init is None
          else np.maximum(np.asarray(v0_init, dtype=float), problem.v_impact_min))
    if h_fixed is not None and (method != "implicit" or not h_fixed > 0.0):
        raise ValueError(f"h_fixed must be > 0 and needs method='implicit', got {h_fixed!r} "
                         f"with {method!r}")
    if method == "implicit":
        return _implicit(problem, y0, t0, t_end, rtol, h0, h_max, h_min, h_fixed or 0.0, v0,
                         max_steps)
    if method in ("explicit", "DOP853", "RK45"):
        return _explicit(problem, y0, t0, t_end, rtol, h_max, v0,
                         "DOP853" if method == "explicit" else method)
    raise ValueError(f"unknown method {method!r}; expected 'implicit' or 'explicit'")


def _implicit(problem, y, t, t_end, rtol, h, h_max, h_min, h_fixed, v0, max_steps) -> Trajectory:
    atol = np.ascontiguousarray(problem.atol, dtype=float)
    onset_tol = np.ascontiguousarray(problem.onset_tolerance, dtype=float)
    vmin = np.ascontiguousarray(problem.v_impact_min, dtype=float)
    kernel = getattr(problem, "kernel", None)
    fns = None if kernel is None else (kernel.rhs, kernel.jacobian, kernel.penetrations,
                                       kernel.outputs)
    compiled = fns is not None and all(f is None or jit.is_compiled(f) for f in fns)
    if compiled:
        rhs, jac, pen = fns[:3]
        p = np.ascontiguousarray(kernel.params, dtype=float)
        core, has_jac = _implicit_core, jac is not None
        jac = jac if has_jac else _no_jacobian
    else:  # the same algorithm in Python, on the problem's methods
        rhs, jac, pen = _method_kernels(problem)
        p = np.zeros(0)
        core, has_jac = getattr(_implicit_core, "py_func", _implicit_core), jac is not None
    ts, ys, vs, counts, impacts, ctime, status, t_at = core(
        rhs, jac, pen, has_jac, p, y, float(t), float(t_end), float(rtol), float(h),
        float(h_max), float(h_min), float(h_fixed), v0, int(max_steps), atol, onset_tol, vmin)
    if status != _OK:
        raise SolverError(_FAILURES[status].format(t=t_at, t_end=t_end, max_steps=max_steps,
                                                   h_min=h_min, h=h_fixed))
    stats = RunStats(method="implicit" if h_fixed <= 0 else f"implicit (fixed step {h_fixed:g} s)",
                     steps=int(counts[0]), rejected_error=int(counts[1]),
                     rejected_onset=int(counts[2]), newton_iterations=int(counts[3]),
                     jacobians=int(counts[4]), rhs_evaluations=int(counts[5]),
                     t_span=float(ts[-1] - ts[0]), impacts=impacts.astype(int),
                     contact_time=ctime)
    if compiled:
        outs = np.empty((ts.size, kernel.n_outputs))
        _outputs_all(kernel.outputs, ts, ys, vs, p, outs)
    else:
        outs = np.array([problem.outputs(ts[k], ys[k], vs[k]) for k in range(ts.size)],
                        dtype=float)
    return Trajectory(ts, ys, outs, stats)


def _method_kernels(problem):
    """(rhs, jacobian or None, penetrations) in the kernel calling convention, calling the
    problem's methods; a failing evaluation gives NaN, which the integrator treats as a
    rejected step."""

    def rhs(t, y, v0, p, out):
        try:
            out[:] = problem.rhs(t, y, v0)
        except (OverflowError, ValueError, ZeroDivisionError):
            out[:] = np.nan

    def pen(t, y, p, d, dd):
        d[:], dd[:] = problem.penetrations(t, y)

    def jac(t, y, v0, p, J):
        J[:] = problem.jacobian(t, y, v0)

    return rhs, (jac if getattr(problem, "jacobian", None) is not None else None), pen


@jit.jit(jit.JACOBIAN)
def _no_jacobian(t, y, v0, p, J):  # pragma: no cover - never called (has_jac is False)
    J[:] = np.nan


_OK, _MAX_STEPS, _NEWTON, _STEP_MIN, _ONSET, _NONFINITE, _FIXED_NEWTON = range(7)
_FAILURES = {
    _MAX_STEPS: "clearance integration: more than {max_steps} steps before t_end={t_end} "
                "(at t={t:.6g})",
    _NEWTON: "clearance integration: Newton fails at t={t:.9g} down to the minimum step "
             "{h_min:g} s",
    _STEP_MIN: "clearance integration: step below {h_min:g} s at t={t:.9g}",
    _ONSET: "clearance integration: cannot locate a contact onset at t={t:.9g}",
    _NONFINITE: "clearance integration: non-finite state at t={t:.9g}",
    _FIXED_NEWTON: "clearance integration: Newton fails at t={t:.9g} with the fixed step "
                   "{h:g} s (use a smaller step or adaptive steps)",
}


@jit.jit("void(FunctionType(" + jit.OUTPUTS + "), float64[::1], float64[:, ::1], float64[:, ::1], "
         "float64[::1], float64[:, ::1])")
def _outputs_all(outputs, ts, ys, vs, p, out):
    row = np.empty(out.shape[1])
    for k in range(ts.size):
        outputs(ts[k], ys[k], vs[k], p, row)
        out[k] = row


@jit.jit("Tuple((float64[::1], float64[:, ::1], float64[:, ::1], int64[::1], int64[::1], "
         "float64[::1], int64, float64))(FunctionType(" + jit.RHS + "), FunctionType("
         + jit.JACOBIAN + "), FunctionType(" + jit.PENETRATIONS + "), boolean, float64[::1], "
         "float64[::1], float64, float64, float64, float64, float64, float64, float64, "
         "float64[::1], int64, float64[::1], float64[::1], float64[::1])")
def _implicit_core(rhs, jac, pen, has_jac, p, y, t, t_end, rtol, h, h_max, h_min, h_fixed, v0,
                   max_steps, atol, onset_tol, vmin):
    """The implicit method (module docstring) on kernel functions; compiled when numba is.

    ``h_fixed`` > 0: fixed steps of that length, round((t_end − t)/h_fixed) of them, no error
    control nor onset location: a step that closes a contact is solved with the approach rate
    at its start as δ̇₀, then again with the rate at the onset interpolated in the gap.

    Returns (t (N,), y (N, n), v0 (N, nc) at the accepted steps, counts (steps, rejected for
    error, rejected at onset, Newton iterations, Jacobians, rhs evaluations), impacts (nc,),
    contact time (nc,), status (_OK or a failure code), t at the failure).
    """
    n = y.size
    nc = v0.size
    fixed = h_fixed > 0.0
    n_fixed = int(round((t_end - t) / h_fixed)) if fixed else 0
    steps = rej_err = rej_onset = newton = jacs = evals = 0
    impacts = np.zeros(nc, dtype=np.int64)
    ctime = np.zeros(nc)
    cap = 1024 if not fixed else n_fixed + 1
    T = np.empty(cap)
    Y = np.empty((cap, n))
    V = np.empty((cap, nc))
    y = y.copy()
    v0 = v0.copy()
    T[0], Y[0], V[0] = t, y, v0
    k = 1
    f0, f1, fp, fj, fc = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    d0, dd0, d1, dd1 = np.empty(nc), np.empty(nc), np.empty(nc), np.empty(nc)
    J = np.empty((n, n))
    eye = np.eye(n)
    rhs(t, y, v0, p, f0)
    evals += 1
    pen(t, y, p, d0, dd0)
    have_jac = False
    t_start = t
    status = 0
    if fixed:
        h = h_fixed
    while (steps < n_fixed) if fixed else (t < t_end):
        if steps + rej_err + rej_onset >= max_steps:
            status = 1
            break
        if fixed:
            t1 = t_start + (steps + 1) * h_fixed
        else:
            h = min(h, h_max, t_end - t)
            t1 = t_end if t + h >= t_end else t + h
        h = t1 - t
        # Heun's explicit trapezoid: the Newton start and the error reference
        yp = y + h * f0
        rhs(t1, yp, v0, p, fp)
        evals += 1
        if not math.isfinite(fp.sum()):
            if fixed:
                status = 6
                break
            rej_err += 1
            h *= 0.25
            continue
        yh = y + 0.5 * h * (f0 + fp)
        scale = atol + rtol * np.abs(y)
        onset_solves = 0
        if fixed:
            # a contact that closes within this step: its onset velocity, first estimated by
            # the approach rate at the step's start (an open contact feels no force)
            for i in range(nc):
                if d0[i] <= 0.0:
                    v0[i] = max(dd0[i], vmin[i])
        while True:  # more than once only at a fixed step that closes a contact
            converged = False
            y1 = yh.copy()
            for attempt in range(2):
                if not have_jac:
                    if has_jac:
                        jac(t1, yh, v0, p, J)
                    else:  # forward differences
                        rhs(t1, yh, v0, p, fj)
                        for j in range(n):
                            dy = max(1e-7 * abs(yh[j]), 1e-3 * atol[j], 1e-12)
                            yj = yh.copy()
                            yj[j] += dy
                            rhs(t1, yj, v0, p, fc)
                            J[:, j] = (fc - fj) / dy
                        evals += n + 1
                    have_jac = True
                    jacs += 1
                # one inverse per step: Newton's 2-4 solves become products (the system is small)
                Ginv = np.linalg.inv(eye - 0.5 * h * J)
                y1 = yh.copy()
                prev = math.inf
                for it in range(8):
                    rhs(t1, y1, v0, p, f1)
                    evals += 1
                    if not math.isfinite(f1.sum()):
                        break
                    r = y1 - y - 0.5 * h * (f0 + f1)
                    dy1 = Ginv @ -r
                    y1 += dy1
                    newton += 1
                    size = (np.abs(dy1) / scale).max()
                    if size < 1e-3:
                        converged = True
                        break
                    if not (size < 0.9 * prev or it == 0):
                        break  # diverging or stalling: refresh the Jacobian
                    prev = size
                if converged:
                    break
                have_jac = False  # refresh the Jacobian and try again
            if not converged:
                break
            rhs(t1, y1, v0, p, f1)
            evals += 1
            pen(t1, y1, p, d1, dd1)
            if not fixed or onset_solves > 0:
                break
            # a fixed step that closes a contact is solved again with the rate at the onset,
            # interpolated linearly in the gap between the step's ends
            again = False
            for i in range(nc):
                if d0[i] <= 0.0 and d1[i] > 0.0:
                    s = -d0[i] / (d1[i] - d0[i])
                    v0[i] = max(dd0[i] + s * (dd1[i] - dd0[i]), vmin[i])
                    again = True
            if not again:
                break
            onset_solves += 1
        if not converged:
            if fixed:
                status = 6
                break
            rej_err += 1
            h *= 0.25
            if h < h_min:
                status = 2
                break
            continue
        err = (np.abs(y1 - yh) / (3.0 * (atol + rtol * np.abs(y1)))).max()
        if not math.isfinite(err) or not math.isfinite(f1.sum()):
            status = 5
            t = t1
            break
        if not fixed:
            if err > 1.0:
                rej_err += 1
                h *= max(0.2, 0.9 * err ** (-1.0 / 3.0))
                if h < h_min:
                    status = 3
                    break
                continue
            # a step that ends with a new contact deeper than the tolerance lands at the first
            # onset instead: linear interpolation of the gap, a little beyond zero
            frac = math.inf
            for i in range(nc):
                if d0[i] <= 0.0 and d1[i] > onset_tol[i]:
                    frac = min(frac, (-d0[i] + 0.5 * onset_tol[i]) / (d1[i] - d0[i]))
            if frac < math.inf:
                rej_onset += 1
                h *= min(max(frac, 1e-3), 0.999)
                if h < h_min:
                    status = 4
                    break
                continue
        # accept
        new = False
        for i in range(nc):
            if d0[i] <= 0.0 and d1[i] > 0.0:
                impacts[i] += 1
                if onset_solves == 0:
                    v0[i] = max(dd1[i], vmin[i])
                new = True
            # time in contact within the step, δ linear between d0 and d1
            if d0[i] > 0.0 and d1[i] > 0.0:
                ctime[i] += h
            elif d0[i] > 0.0 or d1[i] > 0.0:
                ctime[i] += h * max(d0[i], d1[i]) / abs(d1[i] - d0[i])
        steps += 1
        t, y = t1, y1
        f0, f1 = f1, f0
        d0, d1 = d1, d0
        dd0, dd1 = dd1, dd0
        if new and onset_solves == 0:
            rhs(t, y, v0, p, f0)  # the onset velocity changed the damping term
            evals += 1
        if k == T.size:
            T2, Y2, V2 = np.empty(2 * k), np.empty((2 * k, n)), np.empty((2 * k, nc))
            T2[:k], Y2[:k], V2[:k] = T, Y, V
            T, Y, V = T2, Y2, V2
        T[k], Y[k], V[k] = t, y, v0
        k += 1
        if not fixed:
            h *= min(4.0, max(0.2, 0.9 * max(err, 1e-12) ** (-1.0 / 3.0)))
    counts = np.array([steps, rej_err, rej_onset, newton, jacs, evals], dtype=np.int64)
    return T[:k].copy(), Y[:k].copy(), V[:k].copy(), counts, impacts, ctime, status, t


def _explicit(problem, y, t, t_end, rtol, h_max, v0, scheme) -> Trajectory:
    from scipy.integrate import solve_ivp

    nc = problem.n_contacts
    stats = RunStats(method=f"explicit ({scheme})", impacts=np.zeros(nc, dtype=int),
                     contact_time=np.zeros(nc))
    atol = np.asarray(problem.atol, dtype=float)
    vmin = np.asarray(problem.v_impact_min, dtype=float)
    d, _ = problem.penetrations(t, y)
    closed = d > 0.0
    ts, ys = [np.array([t])], [y[None, :].copy()]
    outs = [problem.outputs(t, y, v0)]
    t_start = t

    def make_event(i):
        def ev(tt, yy):
            return problem.penetrations(tt, yy)[0][i]
        ev.terminal = True
        ev.direction = -1.0 if closed[i] else 1.0
        return ev

    while t < t_end:
        events = [make_event(i) for i in range(nc)]
        vv = v0.copy()
        sol = solve_ivp(lambda tt, yy: problem.rhs(tt, yy, vv), (t, t_end), y, method=scheme,
                        rtol=rtol, atol=atol, max_step=h_max, events=events)
        if sol.status == -1:
            raise SolverError(f"clearance integration ({scheme}) failed at t={t:.9g}: "
                              f"{sol.message}")
        stats.steps += sol.t.size - 1
        stats.rhs_evaluations += sol.nfev
        seg_t, seg_y = sol.t[1:], sol.y.T[1:]
        if sol.status == 1 and sol.t.size >= 3:
            # the last step straddled the contact switch, where the force has a kink its error
            # estimate does not see: redo it up to the located event in small smooth steps
            ta, tb = float(sol.t[-2]), float(sol.t[-1])
            if tb > ta:
                redo = solve_ivp(lambda tt, yy: problem.rhs(tt, yy, vv), (ta, tb), sol.y[:, -2],
                                 method=scheme, rtol=rtol, atol=atol, max_step=(tb - ta) / 16)
                stats.rhs_evaluations += redo.nfev
                seg_y = seg_y.copy()
                seg_y[-1] = redo.y[:, -1]
        for k in range(seg_t.size):
            outs.append(problem.outputs(seg_t[k], seg_y[k], v0))
        ts.append(seg_t)
        ys.append(seg_y)
        # time in contact on this segment: the contact state is constant between events
        for i in range(nc):
            if closed[i]:
                stats.contact_time[i] += sol.t[-1] - t
        t, y = float(seg_t[-1]) if seg_t.size else t, (seg_y[-1] if seg_t.size else y).copy()
        if sol.status == 1:
            for i in range(nc):
                if sol.t_events[i].size:
                    _, dd = problem.penetrations(t, y)
                    if not closed[i]:
                        stats.impacts[i] += 1
                        v0[i] = max(dd[i], vmin[i])
                    closed[i] = not closed[i]
    stats.t_span = t - t_start
    return Trajectory(np.concatenate(ts), np.concatenate(ys), np.array(outs, dtype=float), stats)
