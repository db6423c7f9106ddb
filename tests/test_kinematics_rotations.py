"""Rotation helpers: Euler matrices against Eq. (1) of the Sprint Z3 paper and URDF rpy,
rate matrices and SO(3) Jacobians against finite differences, exp/log round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pkm_ked.model.robot import Origin
from pkm_ked.rotations import (cross3, euler_derivatives, euler_from_matrix, euler_matrix,
                               euler_rate_matrix, exp_so3, hat, left_jacobian, left_jacobian_inv,
                               log_so3, rot_axis, rot_x, rot_y, rot_z, signed_angle)

RNG = np.random.default_rng(20240601)


def _R0_paper(psi, theta, phi):
    """R_0 of Eq. (1), typed in from the paper."""
    cps, sps, cth, sth, cph, sph = (math.cos(psi), math.sin(psi), math.cos(theta), math.sin(theta),
                                    math.cos(phi), math.sin(phi))
    return np.array([
        [cps * cph - sps * cth * sph, -cps * sph - sps * cth * cph, sps * sth],
        [sps * cph + cps * cth * sph, -sps * sph + cps * cth * cph, -cps * sth],
        [sth * sph, sth * cph, cth],
    ])


@pytest.mark.parametrize("k", range(20))
def test_zxz_is_eq1(k):
    a = RNG.uniform(-math.pi, math.pi, 3)
    np.testing.assert_allclose(euler_matrix("ZXZ", a), _R0_paper(*a), atol=1e-15)
    np.testing.assert_allclose(euler_matrix("ZXZ", a), rot_z(a[0]) @ rot_x(a[1]) @ rot_z(a[2]), atol=1e-15)


@pytest.mark.parametrize("k", range(10))
def test_xyz_is_urdf_rpy(k):
    a = RNG.uniform(-math.pi, math.pi, 3)
    np.testing.assert_allclose(euler_matrix("XYZ", a), Origin(rpy=a).R, atol=1e-15)
    np.testing.assert_allclose(euler_matrix("XYZ", a), rot_z(a[2]) @ rot_y(a[1]) @ rot_x(a[0]), atol=1e-15)


def test_batched_matches_single():
    a = RNG.uniform(-3, 3, (5, 3))
    for conv in ("ZXZ", "XYZ"):
        Rb = euler_matrix(conv, a)
        Eb = euler_rate_matrix(conv, a)
        for i in range(5):
            np.testing.assert_allclose(Rb[i], euler_matrix(conv, a[i]), atol=1e-15)
            np.testing.assert_allclose(Eb[i], euler_rate_matrix(conv, a[i]), atol=1e-15)


@pytest.mark.parametrize("conv", ["ZXZ", "XYZ"])
def test_rate_matrix_fd(conv):
    """hat(E[:, k]) = dR/da_k R^T, central differences (error O(h^2) ~ 1e-10)."""
    h = 1e-5
    for _ in range(10):
        a = RNG.uniform(-3, 3, 3)
        R = euler_matrix(conv, a)
        E = euler_rate_matrix(conv, a)
        D = euler_derivatives(conv, a)
        for k in range(3):
            da = np.zeros(3)
            da[k] = h
            dR = (euler_matrix(conv, a + da) - euler_matrix(conv, a - da)) / (2 * h)
            np.testing.assert_allclose(dR @ R.T, hat(E[:, k]), atol=1e-9)
            np.testing.assert_allclose(D[k], dR, atol=1e-9)


@pytest.mark.parametrize("conv", ["ZXZ", "XYZ"])
def test_euler_from_matrix_round_trip(conv):
    for _ in range(20):
        a = RNG.uniform(-3, 3, 3)
        R = euler_matrix(conv, a)
        np.testing.assert_allclose(euler_matrix(conv, euler_from_matrix(conv, R)), R, atol=1e-12)


def test_exp_log_round_trip_including_near_pi_and_zero():
    for t in [0.0, 1e-9, 1e-4, 0.5, 2.0, math.pi - 1e-7, math.pi]:
        n = RNG.normal(size=3)
        n /= np.linalg.norm(n)
        w = t * n
        R = exp_so3(w)
        np.testing.assert_allclose(R, rot_axis(n, t), atol=1e-14)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(exp_so3(log_so3(R)), R, atol=1e-12)
        if t < math.pi - 1e-3:
            np.testing.assert_allclose(log_so3(R), w, atol=1e-12)


def test_left_jacobian_fd_and_inverse():
    h = 1e-6
    for _ in range(10):
        w = RNG.normal(size=3) * 1.2
        J = left_jacobian(w)
        np.testing.assert_allclose(J @ left_jacobian_inv(w), np.eye(3), atol=1e-12)
        R = exp_so3(w)
        for k in range(3):
            dw = np.zeros(3)
            dw[k] = h
            dR = (exp_so3(w + dw) - exp_so3(w - dw)) / (2 * h)
            np.testing.assert_allclose(dR @ R.T, hat(J[:, k]), atol=1e-8)


def test_small_helpers():
    a, b = RNG.normal(size=3), RNG.normal(size=3)
    np.testing.assert_allclose(cross3(a, b), np.cross(a, b), atol=1e-15)
    np.testing.assert_allclose(hat(a) @ b, np.cross(a, b), atol=1e-15)
    z = np.array([0.0, 0.0, 1.0])
    assert signed_angle(z, np.array([1.0, 0, 0]), np.array([0, 1.0, 0])) == pytest.approx(math.pi / 2)
    assert signed_angle(z, np.array([1.0, 0, 5]), np.array([0, -1.0, 2])) == pytest.approx(-math.pi / 2)
