"""Cantilever natural frequencies under mesh refinement: convergence to closed forms and
measured convergence rates.

Expected orders (Rayleigh-Ritz with consistent mass; Strang & Fix, An Analysis of the
Finite Element Method, ch. 6: eigenvalue error ~ h^(2(p + 1 - m)) for degree-p elements
and energy of order m = 2): cubic Hermite (EB) omega error ~ h^4; quintic Hermite
(curvature-18) ~ h^8. The interdependent Timoshenko element has a constant shear strain
per element, so on a shear-deformable beam its energy error is O(h) in the shear term and
the frequency error ~ h^2 (coefficient proportional to phi; h^4 in the slender limit).

Round-off: frequencies come from M x = mu K x (mu = 1/omega^2, largest mu first), whose
lowest modes are accurate to ~1e-12 (the usual K x = omega^2 M x loses eps * omega_max^2 /
omega_1^2, up to 1e-8 on curvature-18 meshes). A pair of meshes (n, 2n) counts as
asymptotic for mode k when n >= 2 k (coarser meshes are pre-asymptotic: curvature-18 mode
4 measures 6.6 on 4 -> 8 but 8.2 on 8 -> 16) and the fine-mesh error exceeds 1e-11 (so
that the round-off floor changes the measured rate by less than 0.15).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq

from pkm_ked import Material
from pkm_ked.elements import beam_matrices, n_dofs, sections
from pkm_ked.validation.elements_table import timoshenko_cantilever_frequencies

STEEL = Material(E=1.96e11, nu=0.3, rho=7900.0)
TUBE = sections.tube(outer_diameter=0.108, inner_diameter=0.092)   # the example tube, L/r = 14
RECT = sections.rectangle(0.04, 0.07)                               # Iy != Iz: planes differ
WIRE = sections.circle(diameter=2e-4)                               # slender rod, L/r = 1e4 at 0.5 m


def beta_l(n_modes=4):
    """Roots of cos(bL) cosh(bL) = -1, the clamped-free EB frequency equation (Blevins,
    Formulas for Natural Frequency and Mode Shape, table 8-1: 1.87510, 4.69409, 7.85476,
    10.99554)."""
    f = lambda x: math.cos(x) + 1 / math.cosh(x)  # noqa: E731
    return np.array([brentq(f, (k - 1) * math.pi, k * math.pi, xtol=1e-15) for k in range(1, n_modes + 1)])


def test_beta_l_roots_match_the_tabulated_values():
    np.testing.assert_allclose(beta_l(), [1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349], atol=1e-9)


def frequencies(kind, n_el, L, sec, plane="xy", rotary_inertia=False, n_modes=4):
    """First bending frequencies (rad/s) of a clamped-free beam of n_el equal elements,
    assembled here independently of pkm_ked.validation.elements_table."""
    Ke, Me = beam_matrices(kind, L / n_el, sec, STEEL, rotary_inertia=rotary_inertia)
    d = n_dofs(kind) // 2
    size = (n_el + 1) * d
    K, M = np.zeros((size, size)), np.zeros((size, size))
    for e in range(n_el):
        K[e * d:(e + 2) * d, e * d:(e + 2) * d] += Ke
        M[e * d:(e + 2) * d, e * d:(e + 2) * d] += Me
    # bending dof of one plane: x-y (v, rz[, kz]) or x-z (w, ry[, ky]); the clamp fixes the
    # displacement and rotation of node 0 but not its curvature
    local = {"xy": (1, 5, 8), "xz": (2, 4, 7)}[plane][: 3 if kind == "curvature-18" else 2]
    keep = [i * d + j for i in range(n_el + 1) for j in local if not (i == 0 and j < 6)]
    mu = scipy.linalg.eigh(M[np.ix_(keep, keep)], K[np.ix_(keep, keep)], eigvals_only=True)
    return np.sqrt(1.0 / mu[::-1][:n_modes])


def eb_exact(L, sec, plane="xy"):
    I = sec.Iz if plane == "xy" else sec.Iy
    return beta_l() ** 2 * np.sqrt(STEEL.E * I / (STEEL.rho * sec.A * L**4))


def relative_errors(kind, meshes, L, sec, exact, **kw):
    return np.array([(frequencies(kind, n, L, sec, **kw) - exact) / exact for n in meshes])


def asymptotic_rates(meshes, errors):
    """{mode: [rates on asymptotic pairs]} (see the module docstring for the rule)."""
    out = {}
    for k in range(errors.shape[1]):
        out[k + 1] = [math.log2(abs(errors[i, k] / errors[i + 1, k])) for i in range(len(meshes) - 1)
                      if meshes[i] >= 2 * (k + 1) and abs(errors[i + 1, k]) > 1e-11]
    return out


# finest: bound on the finest mesh's largest error over the 4 modes (measured: EB 32
# elements 9.6e-6, curvature-18 16 elements 1.05e-9, Timoshenko rod 16 elements 1.5e-4)
@pytest.mark.parametrize("kind, meshes, expected, L, sec, plane, finest", [
    ("euler-bernoulli", (2, 4, 8, 16, 32), 4, 0.5, TUBE, "xy", 2e-5),
    ("euler-bernoulli", (2, 4, 8, 16, 32), 4, 0.8, RECT, "xz", 2e-5),
    ("curvature-18", (2, 4, 8, 16), 8, 0.5, TUBE, "xy", 2e-9),
    ("curvature-18", (2, 4, 8, 16), 8, 0.8, RECT, "xz", 2e-9),
    # Timoshenko on a slender rod (phi = 3.5e-7): its own exact frequencies, h^4 regime
    ("timoshenko", (2, 4, 8, 16), 4, 0.5, WIRE, "xy", 2e-4),
])
def test_frequencies_converge_at_the_expected_rate(kind, meshes, expected, L, sec, plane, finest):
    if kind == "timoshenko":
        exact = timoshenko_cantilever_frequencies(L, sec, STEEL)
    else:
        exact = eb_exact(L, sec, plane)
    err = relative_errors(kind, meshes, L, sec, exact, plane=plane)
    # consistent mass + conforming elements: Rayleigh-Ritz upper bounds, decreasing with h
    assert np.all(err > -1e-11)
    assert np.all(np.diff(err, axis=0)[err[1:] > 1e-11] < 0)
    rates = asymptotic_rates(meshes, err)
    for mode, r in rates.items():
        assert r, f"mode {mode}: no mesh pair in the asymptotic range"
        assert min(r) > expected - 0.5, f"mode {mode}: rates {np.round(r, 2)} vs expected {expected}"
        assert max(r) < expected + 1.0, f"mode {mode}: rates {np.round(r, 2)} vs expected {expected}"
    assert abs(err[-1]).max() < finest


@pytest.mark.parametrize("rotary", [False, True])
def test_timoshenko_thick_beam_converges_at_second_order(rotary):
    """The thick example tube (phi = 0.3 per 0.5 m): against the Timoshenko frequency
    equation (shear beam without, Timoshenko beam with rotary inertia), error ~ h^2."""
    L, meshes = 0.5, (2, 4, 8, 16, 32)
    exact = timoshenko_cantilever_frequencies(L, TUBE, STEEL, rotary_inertia=rotary)
    err = relative_errors("timoshenko", meshes, L, TUBE, exact, rotary_inertia=rotary)
    assert np.all(err > 0)
    rates = asymptotic_rates(meshes, err)
    for mode, r in rates.items():
        assert r and min(r) > 1.5 and max(r) < 2.5, (mode, r)
    assert err[-1, 0] < 2e-5  # 32 elements, fundamental: measured 1.1e-5
    # shear matters here: the exact fundamental is 5 % below the EB one
    assert exact[0] < 0.96 * eb_exact(L, TUBE)[0]


def test_timoshenko_frequency_equation_has_the_slender_limit():
    """The reference itself: for the slender rod (phi = 3.5e-7) the Timoshenko frequencies
    agree with the EB closed form to the shear effect ~phi (beta L)^2 / 12."""
    L = 0.5
    t = timoshenko_cantilever_frequencies(L, WIRE, STEEL, rotary_inertia=True)
    e = eb_exact(L, WIRE)
    assert np.all(t < e)
    np.testing.assert_allclose(t, e, rtol=5e-6)


def test_curvature_18_is_more_accurate_than_euler_bernoulli_at_equal_dof():
    """curvature-18 with n elements has 3n + 1 free bending dof per plane; EB with
    m = ceil((3n + 1)/2) elements has 2m >= 3n + 1. Measured: for n = 4 and 8 curvature-18
    is more accurate in all four modes by factors of 100 (mode 4) to 1e4-1e6 (mode 1); at
    n = 2 it is better by 2700x, 150x, 3.6x in modes 1-3 and equal within 4 % in mode 4
    (1.40e-2 vs 1.45e-2), where two quintic elements barely resolve 1.75 wavelengths."""
    L = 0.5
    exact = eb_exact(L, TUBE)
    for n in (2, 4, 8):
        m = math.ceil((3 * n + 1) / 2)
        e18 = np.abs(frequencies("curvature-18", n, L, TUBE) - exact) / exact
        eeb = np.abs(frequencies("euler-bernoulli", m, L, TUBE) - exact) / exact
        if n >= 4:
            assert np.all(e18 < eeb / 100), (n, e18, eeb)
        else:
            assert np.all(e18[:3] < eeb[:3] / 3), (n, e18, eeb)
            assert e18[3] == pytest.approx(eeb[3], rel=0.1)
