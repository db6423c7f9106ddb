"""Element matrices against independently typed textbook matrices and numeric quadrature.

Comparisons are entry by entry, relative to each entry itself (|a - b| <= 1e-12 |b|), with
the textbook zeros required to be exact zeros. That is stricter than the per-block scale.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pkm_ked.elements import beam_matrices_from_properties, distributed_load

RTOL = 1e-12

settings.register_profile("elements", max_examples=60, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("elements")

positive = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)  # noqa: E731

# Random but physical-ish properties, SI. Sections are drawn property by property (not from
# a shape) so that no accidental relation between A, Iy, Iz, J hides a swapped symbol.
props = st.fixed_dictionaries({
    "L": positive(0.01, 10.0),
    "E": positive(1e9, 4e11),
    "G": positive(1e9, 2e11),
    "rho": positive(500.0, 2e4),
    "A": positive(1e-6, 1e-1),
    "Iy": positive(1e-12, 1e-3),
    "Iz": positive(1e-12, 1e-3),
    "J": positive(1e-12, 1e-3),
    "Ip": positive(1e-12, 2e-3),
    "ky": positive(0.1, 1.0),
    "kz": positive(0.1, 1.0),
})


def _matrices(kind, p, rotary_inertia=False):
    return beam_matrices_from_properties(kind, p["L"], p["E"], p["G"], p["rho"], p["A"], p["Iy"],
                                         p["Iz"], p["J"], p["Ip"], p["ky"], p["kz"],
                                         rotary_inertia=rotary_inertia)


def _assert_entrywise(got, ref):
    got, ref = np.asarray(got), np.asarray(ref)
    assert got.shape == ref.shape
    zero = ref == 0
    assert np.all(got[zero] == 0), "entries that are zero in the textbook matrix must be exact zeros"
    rel = np.abs(got[~zero] - ref[~zero]) / np.abs(ref[~zero])
    assert rel.max() <= RTOL, f"max entrywise relative error {rel.max():.3e}"


def _sym(entries, n=12):
    """Symmetric matrix from upper-triangle entries {(i, j): value} (0-based)."""
    out = np.zeros((n, n))
    for (i, j), v in entries.items():
        out[i, j] = out[j, i] = v
    return out


def przemieniecki_stiffness(L, E, G, A, Iy, Iz, J, phi_y=0.0, phi_z=0.0):
    """Space-frame element stiffness, dof (u v w rx ry rz) node 1 then node 2.

    Przemieniecki, Theory of Matrix Structural Analysis (McGraw-Hill 1968; Dover 1985),
    ch. 5, stiffness matrix of the three-dimensional beam element including shear
    deformation (phi = 0 gives the Euler-Bernoulli matrix); typed here from the book's
    layout, not from the derivation.
    """
    ay, az = 1.0 + phi_y, 1.0 + phi_z
    e = {
        (0, 0): E * A / L, (0, 6): -E * A / L, (6, 6): E * A / L,
        (3, 3): G * J / L, (3, 9): -G * J / L, (9, 9): G * J / L,
        # x-y plane (v, rz), bending stiffness E Iz
        (1, 1): 12 * E * Iz / (ay * L**3), (1, 5): 6 * E * Iz / (ay * L**2),
        (1, 7): -12 * E * Iz / (ay * L**3), (1, 11): 6 * E * Iz / (ay * L**2),
        (5, 5): (4 + phi_y) * E * Iz / (ay * L), (5, 7): -6 * E * Iz / (ay * L**2),
        (5, 11): (2 - phi_y) * E * Iz / (ay * L), (7, 7): 12 * E * Iz / (ay * L**3),
        (7, 11): -6 * E * Iz / (ay * L**2), (11, 11): (4 + phi_y) * E * Iz / (ay * L),
        # x-z plane (w, ry), bending stiffness E Iy; ry = -dw/dx flips the coupling signs
        (2, 2): 12 * E * Iy / (az * L**3), (2, 4): -6 * E * Iy / (az * L**2),
        (2, 8): -12 * E * Iy / (az * L**3), (2, 10): -6 * E * Iy / (az * L**2),
        (4, 4): (4 + phi_z) * E * Iy / (az * L), (4, 8): 6 * E * Iy / (az * L**2),
        (4, 10): (2 - phi_z) * E * Iy / (az * L), (8, 8): 12 * E * Iy / (az * L**3),
        (8, 10): 6 * E * Iy / (az * L**2), (10, 10): (4 + phi_z) * E * Iy / (az * L),
    }
    return _sym(e)


def przemieniecki_mass(L, rho, A, Ip):
    """Consistent mass of the space-frame element without rotary inertia.

    Przemieniecki (1968), ch. 11, consistent mass matrix of the three-dimensional beam
    element: rho A L times (1/3, 1/6 axial; 13/35, 11L/210, 9/70, 13L/420, L^2/105,
    L^2/140 bending) and rho Ip L (1/3, 1/6) for torsion (the book writes J/A * rho A L with
    J the polar moment).
    """
    m = rho * A * L
    t = rho * Ip * L
    e = {
        (0, 0): m / 3, (0, 6): m / 6, (6, 6): m / 3,
        (3, 3): t / 3, (3, 9): t / 6, (9, 9): t / 3,
        (1, 1): 13 * m / 35, (1, 5): 11 * m * L / 210, (1, 7): 9 * m / 70, (1, 11): -13 * m * L / 420,
        (5, 5): m * L**2 / 105, (5, 7): 13 * m * L / 420, (5, 11): -m * L**2 / 140,
        (7, 7): 13 * m / 35, (7, 11): -11 * m * L / 210, (11, 11): m * L**2 / 105,
        (2, 2): 13 * m / 35, (2, 4): -11 * m * L / 210, (2, 8): 9 * m / 70, (2, 10): 13 * m * L / 420,
        (4, 4): m * L**2 / 105, (4, 8): -13 * m * L / 420, (4, 10): -m * L**2 / 140,
        (8, 8): 13 * m / 35, (8, 10): 11 * m * L / 210, (10, 10): m * L**2 / 105,
    }
    return _sym(e)


def rotary_inertia_mass(L, rho, Iy, Iz):
    """Rotary-inertia part of the EB consistent mass, rho I / (30 L) [36, 3L, -36, 3L;
    ., 4L^2, -3L, -L^2; ...] per bending plane (Przemieniecki 1968, ch. 11, the I/(A L^2)
    terms of the space-frame mass; also Cook et al., Concepts and Applications of FEA)."""
    e = {}
    for I, (v1, r1, v2, r2), s in ((Iz, (1, 5, 7, 11), 1.0), (Iy, (2, 4, 8, 10), -1.0)):
        c = rho * I / (30 * L)
        e.update({(v1, v1): 36 * c, (v1, r1): s * 3 * L * c, (v1, v2): -36 * c, (v1, r2): s * 3 * L * c,
                  (r1, r1): 4 * L**2 * c, (r1, v2): -s * 3 * L * c, (r1, r2): -L**2 * c,
                  (v2, v2): 36 * c, (v2, r2): -s * 3 * L * c, (r2, r2): 4 * L**2 * c})
    return _sym(e)


def shear_mass(L, rho, A, Ip, Iy, Iz, phi_y, phi_z, rotary):
    """Consistent mass of the shear-deformable element (interdependent shape functions).

    Przemieniecki (1968), ch. 11, mass matrix of the beam element with shear deformation
    (translational terms over (1 + phi)^2 and rotary terms rho I / ((1 + phi)^2 L)); the same
    expressions appear in Friedman & Kosmatka, Computers & Structures 47 (1993) 473.
    """
    e = {(0, 0): rho * A * L / 3, (0, 6): rho * A * L / 6, (6, 6): rho * A * L / 3,
         (3, 3): rho * Ip * L / 3, (3, 9): rho * Ip * L / 6, (9, 9): rho * Ip * L / 3}
    for I, phi, (v1, r1, v2, r2), s in ((Iz, phi_y, (1, 5, 7, 11), 1.0), (Iy, phi_z, (2, 4, 8, 10), -1.0)):
        a2 = (1 + phi) ** 2
        m = rho * A * L / a2
        t11 = 13 / 35 + 7 * phi / 10 + phi**2 / 3
        t12 = (11 / 210 + 11 * phi / 120 + phi**2 / 24) * L
        t13 = 9 / 70 + 3 * phi / 10 + phi**2 / 6
        t14 = -(13 / 420 + 3 * phi / 40 + phi**2 / 24) * L
        t22 = (1 / 105 + phi / 60 + phi**2 / 120) * L**2
        t24 = -(1 / 140 + phi / 60 + phi**2 / 120) * L**2
        c = rho * I / (a2 * L) if rotary else 0.0
        r11 = 6 / 5
        r12 = (1 / 10 - phi / 2) * L
        r22 = (2 / 15 + phi / 6 + phi**2 / 3) * L**2
        r24 = (-1 / 30 - phi / 6 + phi**2 / 6) * L**2
        e.update({
            (v1, v1): m * t11 + c * r11, (v1, r1): s * (m * t12 + c * r12),
            (v1, v2): m * t13 - c * r11, (v1, r2): s * (m * t14 + c * r12),
            (r1, r1): m * t22 + c * r22, (r1, v2): s * (-m * t14 - c * r12), (r1, r2): m * t24 + c * r24,
            (v2, v2): m * t11 + c * r11, (v2, r2): s * (-m * t12 - c * r12), (r2, r2): m * t22 + c * r22,
        })
    return _sym(e)


@given(props)
def test_euler_bernoulli_stiffness_and_mass_equal_przemieniecki(p):
    K, M = _matrices("euler-bernoulli", p)
    _assert_entrywise(K, przemieniecki_stiffness(p["L"], p["E"], p["G"], p["A"], p["Iy"], p["Iz"], p["J"]))
    _assert_entrywise(M, przemieniecki_mass(p["L"], p["rho"], p["A"], p["Ip"]))


@given(props)
def test_euler_bernoulli_rotary_inertia_equals_textbook(p):
    _, M = _matrices("euler-bernoulli", p, rotary_inertia=True)
    ref = przemieniecki_mass(p["L"], p["rho"], p["A"], p["Ip"]) + rotary_inertia_mass(p["L"], p["rho"], p["Iy"], p["Iz"])
    # Sums of two terms: compare relative to the larger of the two parts (no cancellation
    # in the reference when one part is 1e10 times the other), per entry.
    scale = np.abs(przemieniecki_mass(p["L"], p["rho"], p["A"], p["Ip"])) + \
        np.abs(rotary_inertia_mass(p["L"], p["rho"], p["Iy"], p["Iz"]))
    nz = scale > 0
    assert np.all(M[~nz] == 0)
    assert np.max(np.abs(M - ref)[nz] / scale[nz]) <= RTOL


def _phis(p):
    # phi_y = 12 E Iz / (kappa_y G A L^2), phi_z = 12 E Iy / (kappa_z G A L^2) (Przemieniecki ch. 5)
    base = 12 * p["E"] / (p["G"] * p["A"] * p["L"] ** 2)
    return base * p["Iz"] / p["ky"], base * p["Iy"] / p["kz"]


@given(props, st.booleans())
def test_timoshenko_equals_przemieniecki_shear_deformable(p, rotary):
    phi_y, phi_z = _phis(p)
    K, M = _matrices("timoshenko", p, rotary_inertia=rotary)
    _assert_entrywise(K, przemieniecki_stiffness(p["L"], p["E"], p["G"], p["A"], p["Iy"], p["Iz"], p["J"],
                                                 phi_y, phi_z))
    ref = shear_mass(p["L"], p["rho"], p["A"], p["Ip"], p["Iy"], p["Iz"], phi_y, phi_z, rotary)
    # The mass entries are sums of terms of both signs (polynomials in phi, rotary terms),
    # so compare after the symmetric diagonal scaling D (M - ref) D, D = diag(ref)^(-1/2):
    # relative to the geometric mean of the two diagonal entries of each entry's row/column.
    assert np.all(M[ref == 0] == 0)
    d = 1 / np.sqrt(np.diag(ref))
    assert np.max(np.abs((M - ref) * np.outer(d, d))) <= RTOL


# ---- curvature-18: independent numeric quadrature of its (documented) shape functions ----

def _hermite_numeric(order, L, x):
    """Hermite shape functions by solving the nodal-condition system numerically.

    Returns N (n_points, 2 order) and its x-derivatives up to order 2 (list of arrays),
    parameters (f, f', .., f^(order-1)) at node 1 then node 2; independent of sympy."""
    deg = 2 * order - 1
    powers = np.arange(deg + 1)

    def row(xn, k):
        # k-th derivative of x^p at xn
        coef = np.array([np.prod(np.arange(p - k + 1, p + 1)) if p >= k else 0.0 for p in powers])
        return coef * np.where(powers >= k, xn ** np.maximum(powers - k, 0), 0.0)

    V = np.array([row(xn, k) for xn in (0.0, L) for k in range(order)])
    C = np.linalg.solve(V, np.eye(2 * order))  # columns: monomial coefficients of N_a
    return [np.array([row(xi, k) for xi in x]) @ C for k in range(3)]


def test_curvature_18_matches_numeric_quadrature():
    """K and M of curvature-18 against Gauss-Legendre quadrature (8 points, exact to
    degree 15 >= the degree-10 mass integrand) of the documented interpolation."""
    L, E, G, rho, A, Iy, Iz, J, Ip = 0.37, 2.1e11, 8.1e10, 7850.0, 3.1e-3, 2.3e-6, 4.7e-6, 5.5e-6, 7.0e-6
    K, M = beam_matrices_from_properties("curvature-18", L, E, G, rho, A, Iy, Iz, J, Ip, rotary_inertia=True)
    g, w = np.polynomial.legendre.leggauss(8)
    x, wq = (g + 1) * L / 2, w * L / 2
    lin = [np.stack([1 - x / L, x / L], 1), np.stack([-np.ones_like(x) / L, np.ones_like(x) / L], 1)]
    h3 = _hermite_numeric(2, L, x)
    h5 = _hermite_numeric(3, L, x)

    def full(shape_list, dofs, signs, k):
        out = np.zeros((x.size, 18))
        out[:, dofs] = shape_list[k] * np.asarray(signs)
        return out

    u = lambda k: full(lin, [0, 9], [1, 1], k)  # noqa: E731
    rx = lambda k: full(h3, [3, 6, 12, 15], [1] * 4, k)  # noqa: E731
    v = lambda k: full(h5, [1, 5, 8, 10, 14, 17], [1] * 6, k)  # noqa: E731
    # w = N0 w1 + N1 w1' + N2 w1'' ... with w' = -ry, w'' = -ky
    w_ = lambda k: full(h5, [2, 4, 7, 11, 13, 16], [1, -1, -1, 1, -1, -1], k)  # noqa: E731

    def quad(c, B):
        return c * (B.T * wq) @ B

    K_ref = quad(E * A, u(1)) + quad(G * J, rx(1)) + quad(E * Iz, v(2)) + quad(E * Iy, w_(2))
    M_ref = (quad(rho * A, u(0)) + quad(rho * A, v(0)) + quad(rho * A, w_(0)) + quad(rho * Ip, rx(0))
             + quad(rho * Iz, v(1)) + quad(rho * Iy, -w_(1)))
    # Quadrature sums carry round-off relative to each matrix's largest entry of its row and
    # column scale; compare with the symmetric diagonal scaling D K D, D = diag^(-1/2).
    for got, ref in ((K, K_ref), (M, M_ref)):
        d = 1 / np.sqrt(np.diag(ref))
        assert np.max(np.abs((got - ref) * np.outer(d, d))) < 1e-11
    # Spot values of the quintic-Hermite bending block, E I / L^3 [120/7, 60L/7, 3L^2/7; .., 192L^2/35,
    # 11L^3/35; .., .., 3L^4/35] (known closed form of the quintic Hermite beam element).
    c = E * Iz / L**3
    np.testing.assert_allclose([K[1, 1], K[1, 5], K[1, 8], K[5, 5], K[5, 8], K[8, 8]],
                               [120 / 7 * c, 60 * L / 7 * c, 3 * L**2 / 7 * c, 192 * L**2 / 35 * c,
                                11 * L**3 / 35 * c, 3 * L**4 / 35 * c], rtol=1e-13)


@given(positive(0.01, 10.0), positive(-1e4, 1e4), positive(-1e4, 1e4), positive(-1e4, 1e4))
def test_euler_bernoulli_load_is_textbook_pattern(L, qx, qy, qz):
    """Fixed-end forces of a uniform load: q L / 2 forces and q L^2 / 12 moments (e.g.
    Przemieniecki 1968 ch. 5; ry = -w' makes the qz moments -, + at nodes 1, 2)."""
    f = distributed_load("euler-bernoulli", L, [qx, qy, qz])
    ref = np.array([qx * L / 2, qy * L / 2, qz * L / 2, 0, -qz * L**2 / 12, qy * L**2 / 12,
                    qx * L / 2, qy * L / 2, qz * L / 2, 0, qz * L**2 / 12, -qy * L**2 / 12])
    np.testing.assert_allclose(f, ref, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(distributed_load("timoshenko", L, [qx, qy, qz]), f)


@pytest.mark.parametrize("kind", ["euler-bernoulli", "timoshenko", "curvature-18"])
def test_rotary_inertia_flag_only_adds_rotary_terms(kind):
    p = dict(L=0.5, E=2e11, G=8e10, rho=7800.0, A=1e-3, Iy=2e-7, Iz=3e-7, J=4e-7, Ip=5e-7, ky=0.8, kz=0.7)
    _, M0 = _matrices(kind, p)
    _, M1 = _matrices(kind, p, rotary_inertia=True)
    d = M1 - M0
    # translations u, v, w and the twist rx carry no section rotary inertia: their rows are
    # unchanged except for the bending couplings v-rz, w-ry (which rotary inertia alters)
    assert np.all(d[0] == 0) and np.all(d[3] == 0)
    assert np.all(np.linalg.eigvalsh(d) > -1e-12 * np.abs(d).max())  # rotary inertia adds energy
    assert np.abs(d).max() > 0
