"""Shape functions of the beam elements, as sympy expressions in the normalized coordinate.

All functions are written in xi = x / L in [0, 1] (node 1 at xi = 0, node 2 at xi = 1);
a derivative with respect to x is (1/L) d/dxi. Each function returns the list of shape
functions N_a(xi) so that a field is f(xi) = sum_a N_a(xi) q_a, where the q_a are the
field's own nodal parameters in the order stated. Slope and curvature parameters are
derivatives with respect to x (not xi), so the shape functions carry the matching powers
of L.
"""

from __future__ import annotations

import sympy as sp

xi = sp.Symbol("xi", real=True)
L = sp.Symbol("L", positive=True)


def linear() -> list[sp.Expr]:
    """Linear Lagrange pair, parameters (f1, f2)."""
    return [1 - xi, xi]


def hermite(order: int) -> list[sp.Expr]:
    """Hermite interpolation of C^(order-1) continuity in x.

    order 2: cubic, parameters (f1, f1', f2, f2').
    order 3: quintic, parameters (f1, f1', f1'', f2, f2', f2'').
    Solved from the nodal conditions rather than typed, so the typing cannot be wrong.
    """
    degree = 2 * order - 1
    coeffs = sp.symbols(f"c0:{degree + 1}")
    poly = sum(c * xi**k for k, c in enumerate(coeffs))
    # Conditions: the k-th x-derivative at each node; d^k/dx^k = L^-k d^k/dxi^k.
    conditions = []
    for node_xi in (0, 1):
        for k in range(order):
            conditions.append(sp.diff(poly, xi, k).subs(xi, node_xi) / L**k)
    shapes = []
    for target in range(2 * order):
        equations = [cond - (1 if i == target else 0) for i, cond in enumerate(conditions)]
        solution = sp.solve(equations, coeffs, dict=True)[0]
        shapes.append(sp.expand(poly.subs(solution)))
    return shapes


def timoshenko_interdependent(phi: sp.Symbol) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """Interdependent interpolation of a shear-deformable beam in the x-y plane.

    Fields: deflection v(x) and section rotation theta(x) (positive about +z, so that
    theta = v' without shear); shear strain gamma = v' - theta. Parameters
    (v1, theta1, v2, theta2). The homogeneous Timoshenko equations
        EI theta'' + kGA (v' - theta) = 0,   (kGA (v' - theta))' = 0
    are solved exactly: gamma is constant, theta is quadratic, v cubic, and
    gamma = -(EI / kGA) theta'' with EI / kGA = phi L^2 / 12. Returns (N_v, N_theta).
    As phi -> 0 these are the cubic Hermite functions and their x-derivatives.
    """
    a = sp.symbols("a0:4")
    x = L * xi
    X = sp.Symbol("X")
    v = a[0] + a[1] * X + a[2] * X**2 + a[3] * X**3
    ratio = phi * L**2 / 12  # EI / (kappa G A)
    # theta = v' - gamma, gamma = -(EI/kGA) theta''; theta'' = v''' (gamma constant) = 6 a3.
    theta = sp.diff(v, X) + ratio * 6 * a[3]
    # Check both homogeneous equations hold identically (the derivation's own proof).
    gamma = sp.diff(v, X) - theta
    if sp.simplify(sp.diff(theta, X, 2) + gamma / ratio) != 0 or sp.diff(gamma, X) != 0:
        raise RuntimeError("interdependent interpolation does not solve the Timoshenko equations")
    conditions = [v.subs(X, 0), theta.subs(X, 0), v.subs(X, L), theta.subs(X, L)]
    n_v, n_t = [], []
    for target in range(4):
        equations = [cond - (1 if i == target else 0) for i, cond in enumerate(conditions)]
        solution = sp.solve(equations, a, dict=True)[0]
        n_v.append(sp.factor(v.subs(solution).subs(X, x)))
        n_t.append(sp.factor(theta.subs(solution).subs(X, x)))
    return n_v, n_t
