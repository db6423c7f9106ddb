"""Energy-based derivation of the element matrices (stiffness, consistent mass, load).

For each element the displacement fields along the axis are written as shape functions
times the element's dof vector q (see :mod:`pkm_ked._derive.shapes`). Then

    strain energy   U = 1/2 sum_t c_t int_0^L s_t(x)^2 dx        = 1/2 q^T K q
    kinetic energy  T = 1/2 sum_t m_t int_0^L n_t(x)^2 dx (rates) = 1/2 qdot^T M qdot
    load work       W = int_0^L (qx u + qy v + qz w) dx           = f^T q

with s_t the generalized strains (u', rx', curvatures, shear strains) and n_t the
velocity fields (translations, torsion, section rotations). Every integrand is a
polynomial in xi = x/L (with coefficients rational in the shear parameters), integrated
exactly term by term with sympy.Poly, which keeps the derivation to a few seconds.

Element frame: x along the axis from node 1 (x = 0) to node 2 (x = L); rotations are
right-handed, so without shear rz = dv/dx and ry = -dw/dx.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .shapes import L, hermite, linear, timoshenko_interdependent, xi

# Property symbols (SI). Iy_r, Iz_r are the second moments used for the rotary inertia of
# the section: the caller passes Iy, Iz to include it, zeros to leave it out.
E, G, A, Iy, Iz, J = sp.symbols("E G A Iy Iz J", positive=True)
rho, Ip = sp.symbols("rho Ip", positive=True)
Iy_r, Iz_r = sp.symbols("Iy_r Iz_r", nonnegative=True)
phi_y, phi_z = sp.symbols("phi_y phi_z", nonnegative=True)
qx, qy, qz = sp.symbols("qx qy qz", real=True)

K_ARGS = (L, E, G, A, Iy, Iz, J)
M_ARGS = (L, rho, A, Ip, Iy_r, Iz_r)
F_ARGS = (L, qx, qy, qz)


@dataclass(frozen=True)
class ElementForms:
    """The derived matrices of one element kind and the argument lists of their functions."""

    kind: str
    slug: str
    ndof: int
    K: sp.Matrix
    M: sp.Matrix
    f: sp.Matrix
    k_args: tuple
    m_args: tuple
    f_args: tuple


def _field(ndof: int, shapes: list[sp.Expr], dofs: tuple[int, ...],
           signs: tuple[int, ...] | None = None) -> list[sp.Expr]:
    """A field over the full dof vector: sum_i shapes[i] * signs[i] * q[dofs[i]]."""
    row = [sp.Integer(0)] * ndof
    signs = signs or (1,) * len(dofs)
    for shape, dof, sign in zip(shapes, dofs, signs):
        row[dof] += sign * shape
    return row


def _dx(row: list[sp.Expr], order: int = 1) -> list[sp.Expr]:
    """d^order/dx^order of a field row; x = L xi."""
    return [sp.diff(e, xi, order) / L**order for e in row]


def _lin(*rows: tuple[sp.Expr, list[sp.Expr]]) -> list[sp.Expr]:
    """Linear combination sum_k c_k row_k of field rows."""
    out = [sp.Integer(0)] * len(rows[0][1])
    for c, row in rows:
        out = [o + c * e for o, e in zip(out, row)]
    return out


def _integrate01(expr: sp.Expr) -> sp.Expr:
    """Exact int_0^1 expr dxi for an expression polynomial in xi over a xi-free denominator."""
    num, den = sp.fraction(sp.together(sp.expand(expr)))
    if den.has(xi):
        raise RuntimeError(f"integrand is not polynomial in xi: {expr}")
    poly = sp.Poly(sp.expand(num), xi).integrate()
    return poly.eval(1) / den


def _quadratic_form(ndof: int, terms: list[tuple[sp.Expr, list[sp.Expr]]]) -> sp.Matrix:
    """sum_t c_t L int_0^1 s_t s_t^T dxi (the 1/2 of the energy is the 1/2 of q^T K q)."""
    out = sp.zeros(ndof, ndof)
    for coeff, row in terms:
        nz = [i for i, e in enumerate(row) if e != 0]
        for ia, a in enumerate(nz):
            for b in nz[ia:]:
                value = coeff * L * _integrate01(row[a] * row[b])
                out[a, b] += value
                if a != b:
                    out[b, a] += value
    return out.applyfunc(sp.factor)


def _load_vector(ndof: int, u: list, v: list, w: list) -> sp.Matrix:
    """f_a = L int_0^1 (qx N^u_a + qy N^v_a + qz N^w_a) dxi."""
    f = sp.zeros(ndof, 1)
    for a in range(ndof):
        integrand = qx * u[a] + qy * v[a] + qz * w[a]
        if integrand != 0:
            f[a] = sp.factor(L * _integrate01(integrand))
    return f


def _no_shear_forms(n: int, u: list, v: list, w: list, rx: list):
    """K, M, f of a beam without shear from its interpolated fields: axial EA u'^2, torsion
    GJ rx'^2, bending EI v''^2 and EI w''^2; translational, polar and (optional) rotary
    inertia with rz = v', ry = -w'."""
    theta_z, theta_y = _dx(v), [-e for e in _dx(w)]
    K = _quadratic_form(n, [(E * A, _dx(u)), (G * J, _dx(rx)),
                            (E * Iz, _dx(v, 2)), (E * Iy, _dx(w, 2))])
    M = _quadratic_form(n, [(rho * A, u), (rho * A, v), (rho * A, w), (rho * Ip, rx),
                            (rho * Iz_r, theta_z), (rho * Iy_r, theta_y)])
    return K, M, _load_vector(n, u, v, w)


def euler_bernoulli() -> ElementForms:
    """12 dof: per node (u, v, w, rx, ry, rz); node 1 then node 2.

    u, rx linear; v cubic Hermite in (v, rz = v'); w cubic Hermite in (w, -ry = w').
    """
    n = 12
    h3 = hermite(2)
    u = _field(n, linear(), (0, 6))
    rx = _field(n, linear(), (3, 9))
    v = _field(n, h3, (1, 5, 7, 11))
    w = _field(n, h3, (2, 4, 8, 10), (1, -1, 1, -1))
    K, M, f = _no_shear_forms(n, u, v, w, rx)
    return ElementForms("euler-bernoulli", "euler_bernoulli", n, K, M, f, K_ARGS, M_ARGS, F_ARGS)


def timoshenko() -> ElementForms:
    """12 dof, same order as Euler-Bernoulli; rz, ry are the section rotations.

    x-y plane: v, theta_z from the interdependent interpolation with phi_y; shear strain
    v' - theta_z, shear stiffness kappa_y G A = 12 E Iz / (phi_y L^2).
    x-z plane: the x-y plane with (v, theta_z) -> (w, -theta_y), phi_z; shear strain
    w' + theta_y, shear stiffness kappa_z G A = 12 E Iy / (phi_z L^2).
    """
    n = 12
    nv_y, nt_y = timoshenko_interdependent(phi_y)
    nv_z, nt_z = timoshenko_interdependent(phi_z)
    u = _field(n, linear(), (0, 6))
    rx = _field(n, linear(), (3, 9))
    v = _field(n, nv_y, (1, 5, 7, 11))
    theta_z = _field(n, nt_y, (1, 5, 7, 11))
    signs = (1, -1, 1, -1)
    w = _field(n, nv_z, (2, 4, 8, 10), signs)
    theta_y = [-e for e in _field(n, nt_z, (2, 4, 8, 10), signs)]
    shear_y = _lin((1, _dx(v)), (-1, theta_z))
    shear_z = _lin((1, _dx(w)), (1, theta_y))
    K = _quadratic_form(n, [(E * A, _dx(u)), (G * J, _dx(rx)),
                            (E * Iz, _dx(theta_z)), (12 * E * Iz / (phi_y * L**2), shear_y),
                            (E * Iy, _dx(theta_y)), (12 * E * Iy / (phi_z * L**2), shear_z)])
    M = _quadratic_form(n, [(rho * A, u), (rho * A, v), (rho * A, w), (rho * Ip, rx),
                            (rho * Iz_r, theta_z), (rho * Iy_r, theta_y)])
    f = _load_vector(n, u, v, w)
    # The uniform-load vector of the interdependent interpolation does not depend on the
    # shear parameters (it is the Euler-Bernoulli one); distributed_load() relies on this.
    if f.has(phi_y) or f.has(phi_z):
        raise RuntimeError("Timoshenko load vector unexpectedly depends on phi")
    return ElementForms("timoshenko", "timoshenko", n, K, M, f,
                        K_ARGS + (phi_y, phi_z), M_ARGS + (phi_y, phi_z), F_ARGS)


def curvature_18() -> ElementForms:
    """18 dof: per node (u, v, w, rx, ry, rz, kx, ky, kz); node 1 then node 2.

    u linear; rx cubic Hermite in (rx, kx = rx'); v quintic Hermite in
    (v, rz = v', kz = v''); w quintic Hermite in (w, -ry = w', -ky = w'').
    """
    n = 18
    h3, h5 = hermite(2), hermite(3)
    u = _field(n, linear(), (0, 9))
    rx = _field(n, h3, (3, 6, 12, 15))
    v = _field(n, h5, (1, 5, 8, 10, 14, 17))
    w = _field(n, h5, (2, 4, 7, 11, 13, 16), (1, -1, -1, 1, -1, -1))
    K, M, f = _no_shear_forms(n, u, v, w, rx)
    return ElementForms("curvature-18", "curvature_18", n, K, M, f, K_ARGS, M_ARGS, F_ARGS)


def all_elements() -> list[ElementForms]:
    """Every element kind, in the order of pkm_ked.elements.KINDS."""
    return [euler_bernoulli(), timoshenko(), curvature_18()]
