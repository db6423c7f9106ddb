"""Integrators (pkm_ked.dynamics): Newmark and generalized-alpha against closed forms (SDOF and
2-dof, free, step, harmonic, Rayleigh-damped with mass-only and stiffness-only damping),
measured orders, discrete energy, the spectral radius rho_inf, the fast modal path against the
plain loop, and scipy's solve_ivp as an independent integrator."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from pkm_ked.dynamics import (ModalPropagator, gen_alpha_parameters, generalized_alpha, integrate,
                              modal_basis, newmark, newmark_parameters, rayleigh, step_matrices)
from pkm_ked.dynamics.integrators import _Step
from pkm_ked.errors import ModelError

M1, K1 = 2.0, 800.0  # single dof: omega = 20 rad/s
W1 = np.sqrt(K1 / M1)
METHODS = {"newmark": lambda *a, **k: newmark(*a, **k),
           "gen-alpha": lambda *a, **k: generalized_alpha(*a, rho_inf=0.7, **k)}


def _order(errs):
    return np.log2(np.array(errs[:-1]) / np.array(errs[1:]))


# ------------------------------------------------------------------ closed forms, SDOF

def _sdof_cases():
    """name -> (c, F(t), u0, v0, exact(t)): SDOF with M1, K1 (closed forms)."""
    F0, Om = 10.0, 7.0
    r = Om / W1
    zeta = 0.05
    c = 2 * zeta * W1 * M1
    wd = W1 * np.sqrt(1 - zeta**2)
    return {
        "free": (0.0, lambda t: 0.0 * t, 1e-3, 0.02,
                 lambda t: 1e-3 * np.cos(W1 * t) + 0.02 / W1 * np.sin(W1 * t)),
        "step": (0.0, lambda t: F0 + 0.0 * t, 0.0, 0.0,
                 lambda t: F0 / K1 * (1 - np.cos(W1 * t))),
        "harmonic": (0.0, lambda t: F0 * np.sin(Om * t), 0.0, 0.0,
                     lambda t: F0 / (K1 * (1 - r**2)) * (np.sin(Om * t) - r * np.sin(W1 * t))),
        "damped step": (c, lambda t: F0 + 0.0 * t, 0.0, 0.0,
                        lambda t: F0 / K1 * (1 - np.exp(-zeta * W1 * t) * (
                            np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t)))),
    }


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("case", list(_sdof_cases()))
def test_sdof_second_order(method, case):
    c, F, u0, v0, exact = _sdof_cases()[case]
    errs = []
    for n in (400, 800, 1600):
        t = np.linspace(0.0, 2.0, n + 1)
        res = METHODS[method](np.array([[M1]]), np.array([[c]]), np.array([[K1]]),
                              F(t)[:, None], t, u0=[u0], v0=[v0])
        errs.append(np.max(np.abs(res.u[:, 0] - exact(t))))
    order = _order(errs)
    assert np.all(np.abs(order - 2.0) < 0.1), (case, method, errs, order)


# ------------------------------------------------------------------ 2-dof, Rayleigh damping

def _two_dof():
    M = np.array([[2.0, 0.3], [0.3, 1.0]])
    K = np.array([[3000.0, -1200.0], [-1200.0, 1800.0]])
    return M, K


def _modal_free_exact(M, K, C, u0, v0, t):
    """Free decay of a classically damped 2-dof system by its modes (each an SDOF closed
    form): the reference for mass-only and stiffness-only Rayleigh damping."""
    w2, Phi = sla.eigh(K, M)
    w = np.sqrt(w2)
    zeta = np.diag(Phi.T @ C @ Phi) / (2 * w)
    assert np.allclose(Phi.T @ C @ Phi, np.diag(np.diag(Phi.T @ C @ Phi)), atol=1e-10)
    q0, qd0 = Phi.T @ M @ u0, Phi.T @ M @ v0
    wd = w * np.sqrt(1 - zeta**2)
    e = np.exp(-np.outer(t, zeta * w))
    q = e * (q0 * np.cos(np.outer(t, wd)) + (qd0 + zeta * w * q0) / wd * np.sin(np.outer(t, wd)))
    return q @ Phi.T


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("lam", [(3.0, 0.0), (0.0, 2e-3), (1.0, 1e-3)],
                         ids=["mass-only", "stiffness-only", "both"])
def test_two_dof_rayleigh_damped_second_order(method, lam):
    M, K = _two_dof()
    C = rayleigh(M, K, *lam)
    # each part of the damping acts: it is not zero and not the other part
    assert np.allclose(C, lam[0] * M + lam[1] * K) and np.any(C)
    u0, v0 = np.array([1e-3, -2e-3]), np.array([0.05, 0.0])
    errs = []
    for n in (500, 1000, 2000):
        t = np.linspace(0.0, 1.0, n + 1)
        res = METHODS[method](M, C, K, np.zeros((t.size, 2)), t, u0=u0, v0=v0)
        errs.append(np.max(np.abs(res.u - _modal_free_exact(M, K, C, u0, v0, t))))
    assert np.all(np.abs(_order(errs) - 2.0) < 0.1), (errs, _order(errs))
    # and the damping decays the motion as the closed form says (not a lost term)
    ex = _modal_free_exact(M, K, C, u0, v0, t)
    assert np.abs(ex[-200:]).max() < 0.8 * np.abs(ex[:200]).max()


# ------------------------------------------------------------------ energy, spectral radius

def test_newmark_undamped_energy_conserved():
    rng = np.random.default_rng(1)
    n = 6
    A = rng.normal(size=(n, n))
    M = A @ A.T + n * np.eye(n)
    B = rng.normal(size=(n, n))
    K = 1e3 * (B @ B.T + n * np.eye(n))
    t = np.linspace(0.0, 2.0, 2001)
    u0, v0 = rng.normal(size=n), rng.normal(size=n)
    u, v, _ = newmark(M, np.zeros((n, n)), K, np.zeros((t.size, n)), t, u0=u0, v0=v0)
    E = 0.5 * np.einsum("ti,ij,tj->t", v, M, v) + 0.5 * np.einsum("ti,ij,tj->t", u, K, u)
    assert np.max(np.abs(E - E[0])) <= 1e-12 * E[0]


def _amplification(par, omega_dt):
    """The one-step map of the plain loop's step on (u, v, a) for a unit-mass undamped
    oscillator, measured by stepping the three unit states (F = 0)."""
    dt = 1.0
    step = _Step(np.array([[1.0]]), np.array([[0.0]]), np.array([[omega_dt**2]]), dt, par)
    cols = []
    for x in np.eye(3):
        un, vn, an = step(x[:1], x[1:2], x[2:], np.zeros(1), np.zeros(1))
        cols.append([un[0], vn[0], an[0]])
    return np.array(cols).T


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.6, 0.9, 1.0])
def test_gen_alpha_spectral_radius_at_high_frequency(rho):
    par = gen_alpha_parameters(rho)
    # the radius approaches rho_inf like (omega dt)^(-2/3) (a near-triple eigenvalue): at
    # omega dt = 1e6 within 3e-4, and closer at each decade
    gaps = [abs(np.max(np.abs(np.linalg.eigvals(_amplification(par, wdt)))) - rho)
            for wdt in (1e4, 1e5, 1e6)]
    assert gaps[-1] < 3e-4, gaps
    assert rho == 1.0 or gaps[0] > gaps[1] > gaps[2], gaps
    A = _amplification(par, 1e4)
    # at low frequency the scheme is accurate: spectral radius near 1
    r_low = np.max(np.abs(np.linalg.eigvals(_amplification(par, 1e-2))))
    assert abs(r_low - 1.0) < 1e-5
    # the fast path's per-mode step is the same map
    A_f, _, _ = step_matrices(np.array([1e4]), np.array([0.0]), 1.0, par)
    assert np.allclose(A_f[0], A, rtol=1e-12, atol=1e-12 * np.abs(A).max())


def test_newmark_spectral_radius_is_one():
    A = _amplification(newmark_parameters(), 1e4)
    assert abs(np.max(np.abs(np.linalg.eigvals(A))) - 1.0) < 1e-9


# ------------------------------------------------------------------ fast path vs plain loop

def _random_system(n, seed=0):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    M = A @ A.T + n * np.eye(n)
    B = rng.normal(size=(n, n))
    K = 1e4 * (B @ B.T + n * np.eye(n))
    return rng, M, K


def _fast(M, K, lam, par, F, t, u0, v0, block=7919):
    mb = modal_basis(M, K, rayleigh=lam)
    prop = ModalPropagator(mb.omega, mb.zeta, float(t[1] - t[0]), par)
    Phi = mb.Phi
    fm = Phi.T @ F.T
    q0, qd0 = Phi.T @ M @ u0, Phi.T @ M @ v0
    x = np.stack([q0, qd0, fm[:, 0] - 2 * mb.zeta * mb.omega * qd0 - mb.omega**2 * q0], axis=1)
    out = [Phi @ q0[:, None]]
    N = t.size - 1
    for s in range(0, N, block):
        e = min(s + block, N)
        q, qd, qdd = prop.run(x, fm[:, s:e + 1])
        out.append(Phi @ q)
        x = np.stack([q[:, -1], qd[:, -1], qdd[:, -1]], axis=1)
    return np.concatenate(out, axis=1).T


@pytest.mark.parametrize("method,n_steps", [("newmark", 100_000), ("gen-alpha", 20_000)])
def test_fast_path_equals_plain_loop(method, n_steps):
    rng, M, K = _random_system(4)
    lam = (0.5, 1e-4)
    C = rayleigh(M, K, *lam)
    par = newmark_parameters() if method == "newmark" else gen_alpha_parameters(0.6)
    dt = 1e-3
    t = np.arange(n_steps + 1) * dt
    F = np.outer(np.sin(7 * t) + 0.3 * np.sign(np.sin(1.3 * t)), rng.normal(size=4))
    u0, v0 = 1e-3 * rng.normal(size=4), 1e-2 * rng.normal(size=4)
    ref = integrate(M, C, K, F, t, u0, v0, par).u
    fast = _fast(M, K, lam, par, F, t, u0, v0)
    assert np.max(np.abs(fast - ref)) <= 1e-9 * np.max(np.abs(ref))


@pytest.mark.parametrize("method", ["newmark", "gen-alpha"])
@pytest.mark.parametrize("compiled", [True, False])
def test_run_kept_equals_run_at_the_kept_instants(method, compiled, monkeypatch):
    """ModalPropagator.run_kept (the compiled step loop, or without numba through run) keeps
    the states of run at instants first, first + stride, ... and returns the last state."""
    import pkm_ked.dynamics.modal as modal

    if compiled and not modal._JIT:
        pytest.skip("numba not available")
    monkeypatch.setattr(modal, "_JIT", compiled)
    rng, M, K = _random_system(5)
    mb = modal_basis(M, K, rayleigh=(0.5, 1e-4))
    par = newmark_parameters() if method == "newmark" else gen_alpha_parameters(0.6)
    prop = ModalPropagator(mb.omega, mb.zeta, 1e-3, par)
    L = 2_345
    f = rng.normal(size=(mb.omega.size, L + 1))
    x0 = rng.normal(size=(mb.omega.size, 3))
    q, qd, qdd = prop.run(x0, f)
    for first, stride in ((1, 1), (3, 10), (7, 7), (L, 5), (L + 1, 3)):
        kept, last = prop.run_kept(x0, np.ascontiguousarray(f.T), first, stride)
        j = np.arange(first, L + 1, stride) - 1
        assert kept.shape == (j.size, 3, mb.omega.size)
        for c, ref in enumerate((q, qd, qdd)):
            scale = np.max(np.abs(ref))
            assert np.max(np.abs(kept[:, c].T - ref[:, j]), initial=0.0) <= 1e-12 * scale
            assert np.max(np.abs(last[:, c] - ref[:, -1])) <= 1e-12 * scale


def test_truncated_modes_with_static_correction_keep_the_static_response():
    _, M, K = _random_system(8, seed=3)
    full = modal_basis(M, K)
    part = modal_basis(M, K, n_modes=3)
    F = np.arange(1.0, 9.0)
    u_static = np.linalg.solve(K, F)
    u_modes = part.Phi @ ((part.Phi.T @ F) / part.omega**2)
    assert np.allclose(u_modes + part.residual @ F, u_static, rtol=1e-10)
    assert not np.allclose(u_modes, u_static, rtol=1e-3)
    assert full.residual is None and np.allclose(full.Phi.T @ M @ full.Phi, np.eye(8), atol=1e-10)


# ------------------------------------------------------------------ solve_ivp

@pytest.mark.parametrize("method", list(METHODS))
def test_agrees_with_solve_ivp_to_second_order(method):
    """The same damped, harmonically loaded 2-dof system by scipy's DOP853 (rtol 1e-12):
    the difference falls like dt^2 and is below the closed-form phase-error estimate."""
    M, K = _two_dof()
    C = rayleigh(M, K, 1.0, 1e-3)
    f_amp = np.array([5.0, -3.0])
    F = lambda s: np.multiply.outer(np.sin(11.0 * np.asarray(s)), f_amp)  # noqa: E731
    Minv = np.linalg.inv(M)

    def rhs(s, y):
        u, v = y[:2], y[2:]
        return np.concatenate([v, Minv @ (F(s) - C @ v - K @ u)])

    T = 1.0
    errs = []
    for n in (250, 500, 1000):
        t = np.linspace(0.0, T, n + 1)
        ivp = solve_ivp(rhs, (0.0, T), np.zeros(4), method="DOP853", t_eval=t, rtol=1e-12,
                        atol=1e-15)
        res = METHODS[method](M, C, K, F(t), t)
        errs.append(np.max(np.abs(res.u - ivp.y[:2].T)) / np.max(np.abs(ivp.y[:2])))
    assert np.all(np.abs(_order(errs) - 2.0) < 0.15), errs
    w_max = np.sqrt(sla.eigh(K, M, eigvals_only=True)[-1])
    dt = T / 1000
    # relative phase error (omega dt)^2/12 per radian over omega_max * T radians, times a
    # factor 2 for gen-alpha's larger error constant
    assert errs[-1] <= 2.0 * (w_max * dt) ** 2 / 12 * w_max * T


# ------------------------------------------------------------------ bad input

def test_bad_input():
    M, K = np.eye(2), 4 * np.eye(2)
    C = np.zeros((2, 2))
    t = np.linspace(0, 1, 11)
    with pytest.raises(ModelError):
        generalized_alpha(M, C, K, np.zeros((11, 2)), t, rho_inf=1.5)
    with pytest.raises(ModelError):
        gen_alpha_parameters(-0.1)
    with pytest.raises(ModelError):
        newmark(M, C, K, np.zeros((11, 2)), np.zeros(11))  # dt = 0
    with pytest.raises(ModelError):
        modal_basis(M, K, ratios=[-0.1])
    with pytest.raises(ModelError):
        modal_basis(M, K, n_modes=3)
