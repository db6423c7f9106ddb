"""Structural properties of every element kind: symmetry, rigid-body null space, positive
mass, frame rotation, batching, load resultants, input validation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pkm_ked import Material, ModelError, tolerances
from pkm_ked.elements import (KINDS, beam_matrices, beam_matrices_from_properties, distributed_load,
                              dof_labels, n_dofs, rotate, rotate_vector, sections)

settings.register_profile("elements", max_examples=60, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("elements")

fl = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)  # noqa: E731

props = st.fixed_dictionaries({
    "L": fl(0.05, 5.0), "E": fl(1e10, 4e11), "G": fl(1e10, 2e11), "rho": fl(1e3, 2e4),
    "A": fl(1e-5, 1e-2), "Iy": fl(1e-10, 1e-5), "Iz": fl(1e-10, 1e-5), "J": fl(1e-10, 1e-5),
    "Ip": fl(1e-10, 2e-5), "ky": fl(0.3, 1.0), "kz": fl(0.3, 1.0),
})
kinds = st.sampled_from(KINDS)


def _km(kind, p, rotary=False):
    return beam_matrices_from_properties(kind, p["L"], p["E"], p["G"], p["rho"], p["A"], p["Iy"], p["Iz"],
                                         p["J"], p["Ip"], p["ky"], p["kz"], rotary_inertia=rotary)


def rigid_body_modes(kind: str, L: float) -> np.ndarray:
    """Six rigid motions (rows) as element dof vectors, built analytically.

    Translation t: (u, v, w) = t at both nodes. Small rotation theta about the origin
    (node 1): displacement theta x r with r = (x, 0, 0) gives v = theta_z x,
    w = -theta_y x; every node rotates by theta (rx, ry, rz); curvatures (d rotation/dx)
    are zero for a rigid motion.
    """
    labels = dof_labels(kind)
    modes = np.zeros((6, len(labels)))
    for node, x in ((1, 0.0), (2, L)):
        idx = {name[:-1]: i for i, name in enumerate(labels) if name.endswith(str(node))}
        modes[0, idx["u"]] = modes[1, idx["v"]] = modes[2, idx["w"]] = 1.0
        modes[3, idx["rx"]] = 1.0
        modes[4, idx["ry"]], modes[4, idx["w"]] = 1.0, -x
        modes[5, idx["rz"]], modes[5, idx["v"]] = 1.0, x
    return modes


def _scaled(K):
    """D K D with D = diag(K)^(-1/2): dimensionless, so that dof of different units (m, rad,
    1/m) do not make a genuine small eigenvalue look like a zero one."""
    d = 1 / np.sqrt(np.diag(K))
    return K * np.outer(d, d)


@given(kinds, props, st.booleans())
def test_symmetric_psd_six_rigid_modes_and_positive_mass(kind, p, rotary):
    K, M = _km(kind, p, rotary)
    n = n_dofs(kind)
    assert K.shape == M.shape == (n, n)
    np.testing.assert_array_equal(K, K.T)  # written symmetric by construction: exact
    np.testing.assert_array_equal(M, M.T)
    ev = np.linalg.eigvalsh(_scaled(K))
    zero = np.abs(ev) <= tolerances.zero_eigenvalue_rel * ev.max()
    assert zero.sum() == 6, f"{zero.sum()} zero eigenvalues: {ev[:8]}"
    assert ev.min() > -tolerances.zero_eigenvalue_rel * ev.max()  # PSD
    # The analytic rigid motions are in the null space and independent, so (nullity 6)
    # they span it.
    R = rigid_body_modes(kind, p["L"])
    assert np.linalg.matrix_rank(R) == 6
    res = np.abs(K @ R.T).max(axis=0) / (np.abs(K).max() * np.abs(R).max(axis=1))
    assert res.max() < 1e-13
    # M positive definite: Cholesky succeeds, and the smallest eigenvalue of the scaled mass
    # is bounded away from zero by what the physics allows. Measured over wide scans:
    # min >= c / ((1 + s) (1 + phi)^2) with c = 0.0389 (EB, Timoshenko) and 0.00132
    # (curvature-18), s = max(I) / (A L^2) when rotary inertia is on (0 otherwise), phi the
    # Timoshenko shear parameter (0 for the others). Why: without rotary inertia the scaled
    # EB and curvature-18 masses do not depend on the properties at all; as s -> infinity the
    # mass tends to its rotary part, singular for translation; as phi -> infinity the
    # Timoshenko mass loses the kinetic energy of the motion theta1 = theta2.
    np.linalg.cholesky(M)
    s = max(p["Iy"], p["Iz"]) / (p["A"] * p["L"] ** 2) if rotary else 0.0
    phi = 0.0
    if kind == "timoshenko":
        phi = 12 * p["E"] * max(p["Iz"] / p["ky"], p["Iy"] / p["kz"]) / (p["G"] * p["A"] * p["L"] ** 2)
    c = {"euler-bernoulli": 0.03, "curvature-18": 1e-3, "timoshenko": 0.03}[kind]
    floor = c / ((1 + s) * (1 + phi) ** 2)
    assert np.linalg.eigvalsh(_scaled(M)).min() > floor


def _random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


@given(kinds, props, st.integers(0, 2**32 - 1))
def test_rotated_cantilever_gives_the_same_deflection(kind, p, seed):
    """Clamp node 1 (translations and rotations; curvatures stay free), load node 2. Solving
    in a rotated frame with the rotated load and rotating the answer back must reproduce
    the element-frame solution."""
    rng = np.random.default_rng(seed)
    R = _random_rotation(rng)  # R_target_element
    K, _ = _km(kind, p)
    n = n_dofs(kind)
    free = np.array([i for i in range(n) if i >= 6])  # node 1's first 6 dof clamped
    f = np.zeros(n)
    f[n // 2: n // 2 + 6] = rng.normal(size=6) * np.array([1e3, 1e3, 1e3, 1e2, 1e2, 1e2])
    d = np.zeros(n)
    d[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    Kg = rotate(K, R)
    fg = rotate_vector(f, R)
    # The clamped set is frame independent (whole 3-blocks), so the same indices apply.
    dg = np.zeros(n)
    dg[free] = np.linalg.solve(Kg[np.ix_(free, free)], fg[free])
    back = rotate_vector(dg, R, inverse=True)
    # Forward-error bound of a backward-stable solve, in variables scaled by one factor per
    # 3-block (translations, rotations, curvatures have different units; a scalar per block
    # commutes with the rotation, so both frames share the scaled condition number):
    # ||D^-1 error|| <= n kappa(D K D) eps ||D^-1 d||. A wrong transformation errs by O(1).
    D = np.repeat(1 / np.sqrt(np.diag(K).reshape(-1, 3).mean(axis=1)), 3)
    kappa = np.linalg.cond((K * np.outer(D, D))[np.ix_(free, free)])
    bound = n * kappa * np.finfo(float).eps
    err = np.linalg.norm((back - d) / D) / np.linalg.norm(d / D)
    assert err <= bound, (err, bound)
    assert bound < 1e-3  # the bound is informative for these properties
    # and the rotated matrix is the same operator: Kg (T^T d) = T^T (K d)
    np.testing.assert_allclose(Kg @ rotate_vector(d, R), rotate_vector(K @ d, R),
                               atol=1e-12 * np.abs(K).max() * np.abs(d).max())


def test_rotate_matches_explicit_transformation_and_batches():
    rng = np.random.default_rng(1)
    sec = sections.rectangle(0.04, 0.07)
    mat = Material(E=7e10, nu=0.33, rho=2700.0)
    for kind in KINDS:
        K, _ = beam_matrices(kind, np.array([0.3, 0.7, 1.1]), sec, mat)
        Rs = np.stack([_random_rotation(rng) for _ in range(3)])
        Kg = rotate(K, Rs)
        for i in range(3):
            nb = K.shape[-1] // 3
            T = np.kron(np.eye(nb), Rs[i].T)  # blockdiag(R^T, ...)
            np.testing.assert_allclose(Kg[i], T.T @ K[i] @ T, rtol=0, atol=1e-12 * np.abs(K[i]).max())
        # one R for the whole batch broadcasts
        np.testing.assert_allclose(rotate(K, Rs[0])[2], rotate(K[2], Rs[0]), rtol=0,
                                   atol=1e-12 * np.abs(K).max())
        # identity rotation changes nothing
        np.testing.assert_array_equal(rotate(K, np.eye(3)), K)


def test_batched_call_equals_loop_of_single_calls():
    """10^5 elements with per-element properties in one call; 500 random ones recomputed
    singly must agree exactly (same generated arithmetic on scalars)."""
    rng = np.random.default_rng(7)
    n = 100_000
    cols = dict(L=rng.uniform(0.05, 2, n), E=rng.uniform(5e10, 3e11, n), G=rng.uniform(2e10, 1e11, n),
                rho=rng.uniform(1e3, 9e3, n), A=rng.uniform(1e-4, 1e-2, n), Iy=rng.uniform(1e-9, 1e-5, n),
                Iz=rng.uniform(1e-9, 1e-5, n), J=rng.uniform(1e-9, 1e-5, n), Ip=rng.uniform(1e-9, 2e-5, n),
                ky=rng.uniform(0.5, 1, n), kz=rng.uniform(0.5, 1, n))
    picks = rng.choice(n, size=500, replace=False)
    for kind in KINDS:
        K, M = beam_matrices_from_properties(kind, *cols.values(), rotary_inertia=True)
        assert K.shape == M.shape == (n, n_dofs(kind), n_dofs(kind))
        for i in picks:
            Ki, Mi = beam_matrices_from_properties(kind, *(c[i] for c in cols.values()), rotary_inertia=True)
            np.testing.assert_array_equal(K[i], Ki)
            np.testing.assert_array_equal(M[i], Mi)


def test_example_from_the_brief():
    sec = sections.tube(outer_diameter=0.108, inner_diameter=0.092)
    mat = Material(E=1.96e11, nu=0.3, rho=7900.0)
    K, M = beam_matrices("euler-bernoulli", length=0.5, section=sec, material=mat)
    assert K.shape == (12, 12) and M.shape == (12, 12)
    # axial entry E A / L with A = pi (D^2 - d^2) / 4
    assert K[0, 0] == pytest.approx(1.96e11 * np.pi * (0.108**2 - 0.092**2) / 4 / 0.5, rel=1e-14)
    K3, M3 = beam_matrices("curvature-18", length=[0.5, 0.25], section=sec, material=mat)
    assert K3.shape == M3.shape == (2, 18, 18)


@given(kinds, fl(0.05, 5.0), fl(-1e4, 1e4), fl(-1e4, 1e4), fl(-1e4, 1e4))
def test_load_resultants(kind, L, qx, qy, qz):
    """The work of the consistent load on each rigid motion equals that of the line load:
    forces q L, moment about node 1 of (qx, qy, qz) at x: M_y = -qz L^2/2, M_z = qy L^2/2
    (integral of x e_x cross q dx), M_x = 0 (load on the axis)."""
    f = distributed_load(kind, L, [qx, qy, qz])
    modes = rigid_body_modes(kind, L)
    expect = np.array([qx * L, qy * L, qz * L, 0.0, -qz * L**2 / 2, qy * L**2 / 2])
    scale = max(abs(qx), abs(qy), abs(qz)) * max(L, L**2)
    np.testing.assert_allclose(modes @ f, expect, rtol=0, atol=1e-14 * scale + 1e-300)


def test_distributed_load_batches():
    L = np.array([0.2, 0.5, 1.0])
    q = np.array([[1.0, 2.0, 3.0], [0.0, -1.0, 0.5], [4.0, 0.0, 0.0]])
    for kind in KINDS:
        fb = distributed_load(kind, L, q)
        assert fb.shape == (3, n_dofs(kind))
        for i in range(3):
            np.testing.assert_array_equal(fb[i], distributed_load(kind, L[i], q[i]))
        assert distributed_load(kind, L, q[0]).shape == (3, n_dofs(kind))


@pytest.mark.parametrize("call", [
    lambda: beam_matrices("euler", 0.5, sections.circle(0.01), Material(2e11, 0.3, 7800)),
    lambda: distributed_load("eb", 0.5, [0, 0, 1]),
])
def test_unknown_kind_raises_model_error_with_expected_list(call):
    with pytest.raises(ModelError) as err:
        call()
    assert all(k in err.value.expected for k in KINDS)
    assert err.value.got is not None and err.value.hint


@pytest.mark.parametrize("length", [-0.5, 0.0, float("nan"), float("inf"), "0.5", [[0.5, 0.2]], [0.3, -0.1]])
def test_bad_length_raises_model_error(length):
    with pytest.raises(ModelError) as err:
        beam_matrices("euler-bernoulli", length, sections.circle(0.01), Material(2e11, 0.3, 7800))
    assert err.value.expected and err.value.got and err.value.hint


def test_bad_inputs_raise_model_error():
    sec, mat = sections.circle(0.01), Material(2e11, 0.3, 7800)
    with pytest.raises(ModelError):
        beam_matrices("timoshenko", 0.5, "not a section", mat)
    with pytest.raises(ModelError):
        beam_matrices("timoshenko", 0.5, sec, {"E": 2e11})
    with pytest.raises(ModelError):
        beam_matrices_from_properties("timoshenko", [0.5, 0.4], 2e11, 8e10, 7800, [1e-3, 1e-3, 1e-3],
                                      1e-8, 1e-8, 2e-8, 2e-8)
    with pytest.raises(ModelError):
        distributed_load("euler-bernoulli", 0.5, [1.0, 2.0])
    with pytest.raises(ModelError):
        rotate(np.eye(12), np.diag([1.0, 1.0, 2.0]))  # not orthonormal
    with pytest.raises(ModelError):
        rotate(np.eye(10), np.eye(3))
    with pytest.raises(ModelError):
        rotate_vector(np.zeros(12), np.eye(2))
