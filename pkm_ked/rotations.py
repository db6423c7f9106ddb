"""Rotation helpers: elementary rotations, Euler angles (ZXZ, XYZ), their rate matrices,
and the SO(3) exponential / logarithm with their Jacobians.

Conventions (all right-handed, active rotations, matrices map child coordinates to parent):

* ``ZXZ`` (psi, theta, phi): intrinsic z-x-z, R = Rz(psi) Rx(theta) Rz(phi) — psi
  precession, theta nutation, phi spin; this is R_0 of Eq. (1) of the Sprint Z3 paper.
* ``XYZ`` (a, b, c): fixed-axis x then y then z, R = Rz(c) Ry(b) Rx(a) — URDF rpy.

``euler_rate_matrix(conv, angles)`` is E (3, 3) with omega_parent = E @ d(angles)/dt, the
angular velocity in the parent (base) frame. The functions taking ``angle`` accept a scalar
or an array of shape (...,) and return (..., 3, 3) (batched where cheap).

SO(3): ``exp_so3(w)`` (rotation vector w, rad, shape (3,)) -> R; ``log_so3(R)`` -> w with
|w| in [0, pi]; ``left_jacobian(w)`` J_l with exp(w + dw) = exp(J_l dw) exp(w) to first order,
``left_jacobian_inv(w)`` its inverse.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "hat",
    "rot_x",
    "rot_y",
    "rot_z",
    "rot_axis",
    "euler_matrix",
    "euler_rate_matrix",
    "euler_derivatives",
    "euler_from_matrix",
    "exp_so3",
    "log_so3",
    "left_jacobian",
    "left_jacobian_inv",
    "signed_angle",
    "cross3",
]

CONVENTIONS = ("ZXZ", "XYZ")


def hat(w: np.ndarray) -> np.ndarray:
    """Skew matrix [w]x (3, 3) with [w]x v = w x v."""
    x, y, z = w.tolist() if isinstance(w, np.ndarray) else (float(v) for v in w)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _elementary(angle, i: int, j: int) -> np.ndarray:
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    k = 3 - i - j
    R[..., k, k] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def rot_x(angle) -> np.ndarray:
    """Rotation about x by ``angle`` (rad), (..., 3, 3)."""
    return _elementary(angle, 1, 2)


def rot_y(angle) -> np.ndarray:
    """Rotation about y by ``angle`` (rad), (..., 3, 3)."""
    return _elementary(angle, 2, 0)


def rot_z(angle) -> np.ndarray:
    """Rotation about z by ``angle`` (rad), (..., 3, 3)."""
    return _elementary(angle, 0, 1)


def rot_axis(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the unit vector ``axis`` (3,), Rodrigues, (3, 3)."""
    x, y, z = axis.tolist() if isinstance(axis, np.ndarray) else (float(v) for v in axis)
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for two 3-vectors (faster than np.cross for single vectors)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _check(convention: str) -> None:
    if convention not in CONVENTIONS:
        raise ValueError(f"unknown Euler convention {convention!r}; expected one of {CONVENTIONS}")


def euler_matrix(convention: str, angles) -> np.ndarray:
    """Rotation matrix of Euler ``angles`` (..., 3) (rad), platform -> base, (..., 3, 3).

    ZXZ: Rz(psi) Rx(theta) Rz(phi) (Eq. (1) of the Sprint Z3 paper); XYZ: Rz(c) Ry(b) Rx(a).
    """
    _check(convention)
    a = np.asarray(angles, dtype=float)
    if a.shape == (3,):
        return _euler_matrix_single(convention, *a.tolist())
    if convention == "ZXZ":
        return rot_z(a[..., 0]) @ rot_x(a[..., 1]) @ rot_z(a[..., 2])
    return rot_z(a[..., 2]) @ rot_y(a[..., 1]) @ rot_x(a[..., 0])


def _euler_matrix_single(convention: str, a0: float, a1: float, a2: float) -> np.ndarray:
    """One Euler matrix, written out (ZXZ: Eq. (1) of the Sprint Z3 paper)."""
    c0, s0, c1, s1, c2, s2 = (math.cos(a0), math.sin(a0), math.cos(a1), math.sin(a1),
                              math.cos(a2), math.sin(a2))
    if convention == "ZXZ":  # psi, theta, phi
        return np.array([[c0 * c2 - s0 * c1 * s2, -c0 * s2 - s0 * c1 * c2, s0 * s1],
                         [s0 * c2 + c0 * c1 * s2, -s0 * s2 + c0 * c1 * c2, -c0 * s1],
                         [s1 * s2, s1 * c2, c1]])
    # XYZ: Rz(a2) Ry(a1) Rx(a0)
    return np.array([[c2 * c1, c2 * s1 * s0 - s2 * c0, c2 * s1 * c0 + s2 * s0],
                     [s2 * c1, s2 * s1 * s0 + c2 * c0, s2 * s1 * c0 - c2 * s0],
                     [-s1, c1 * s0, c1 * c0]])


def euler_rate_matrix(convention: str, angles) -> np.ndarray:
    """E (..., 3, 3) with omega_base = E @ angle rates; column k is the base-frame axis of
    the k-th rotation. ZXZ: [z, Rz(psi) x, Rz(psi) Rx(theta) z]; XYZ: [Rz(c) Ry(b) x,
    Rz(c) y, z]."""
    _check(convention)
    a = np.asarray(angles, dtype=float)
    if a.shape == (3,):
        c0, s0, c1, s1 = math.cos(a[0]), math.sin(a[0]), math.cos(a[1]), math.sin(a[1])
        c2, s2 = math.cos(a[2]), math.sin(a[2])
        if convention == "ZXZ":
            return np.array([[0.0, c0, s0 * s1], [0.0, s0, -c0 * s1], [1.0, 0.0, c1]])
        return np.array([[c2 * c1, -s2, 0.0], [s2 * c1, c2, 0.0], [-s1, 0.0, 1.0]])
    E = np.zeros(a.shape[:-1] + (3, 3))
    if convention == "ZXZ":
        psi, theta = a[..., 0], a[..., 1]
        E[..., 2, 0] = 1.0
        E[..., 0, 1] = np.cos(psi)
        E[..., 1, 1] = np.sin(psi)
        E[..., 0, 2] = np.sin(psi) * np.sin(theta)
        E[..., 1, 2] = -np.cos(psi) * np.sin(theta)
        E[..., 2, 2] = np.cos(theta)
    else:
        b, c = a[..., 1], a[..., 2]
        E[..., 0, 0] = np.cos(c) * np.cos(b)
        E[..., 1, 0] = np.sin(c) * np.cos(b)
        E[..., 2, 0] = -np.sin(b)
        E[..., 0, 1] = -np.sin(c)
        E[..., 1, 1] = np.cos(c)
        E[..., 2, 2] = 1.0
    return E


def euler_derivatives(convention: str, angles) -> np.ndarray:
    """dR/d(angle_k), shape (..., 3, 3, 3) with the angle index first after the batch axes:
    out[..., k, :, :] = hat(E[:, k]) @ R."""
    R = euler_matrix(convention, angles)
    E = euler_rate_matrix(convention, angles)
    out = np.empty(R.shape[:-2] + (3, 3, 3))
    for k in range(3):
        w = E[..., :, k]
        W = np.zeros(w.shape[:-1] + (3, 3))
        W[..., 0, 1], W[..., 0, 2] = -w[..., 2], w[..., 1]
        W[..., 1, 0], W[..., 1, 2] = w[..., 2], -w[..., 0]
        W[..., 2, 0], W[..., 2, 1] = -w[..., 1], w[..., 0]
        out[..., k, :, :] = W @ R
    return out


def euler_from_matrix(convention: str, R: np.ndarray) -> np.ndarray:
    """Euler angles (3,) of a rotation matrix (3, 3); the inverse of :func:`euler_matrix`.

    ZXZ: theta in [0, pi]; at theta = 0 (or pi) psi + phi (psi - phi) is determined and
    phi is set to 0. XYZ: b in [-pi/2, pi/2]; at the gimbal lock c = 0.
    """
    _check(convention)
    R = np.asarray(R, dtype=float)
    if convention == "ZXZ":
        theta = np.arccos(np.clip(R[2, 2], -1.0, 1.0))
        if np.hypot(R[0, 2], R[1, 2]) > 1e-12:
            psi = np.arctan2(R[0, 2], -R[1, 2])
            phi = np.arctan2(R[2, 0], R[2, 1])
        else:
            psi = np.arctan2(R[1, 0], R[0, 0])  # psi + phi (theta = 0) or psi - phi (pi)
            phi = 0.0
        return np.array([psi, theta, phi])
    b = np.arcsin(np.clip(-R[2, 0], -1.0, 1.0))
    if np.hypot(R[0, 0], R[1, 0]) > 1e-12:
        a = np.arctan2(R[2, 1], R[2, 2])
        c = np.arctan2(R[1, 0], R[0, 0])
    else:
        a = np.arctan2(-R[1, 2], R[1, 1])
        c = 0.0
    return np.array([a, b, c])


def exp_so3(w: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of the rotation vector ``w`` (3,) (rad)."""
    w = np.asarray(w, dtype=float)
    t = float(np.linalg.norm(w))
    K = hat(w)
    if t < 1e-8:
        return np.eye(3) + K + 0.5 * (K @ K)
    return np.eye(3) + (np.sin(t) / t) * K + ((1.0 - np.cos(t)) / t**2) * (K @ K)


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) (rad, norm in [0, pi]) of the rotation matrix ``R`` (3, 3).

    Accurate near 0 (first-order series) and near pi (from the symmetric part)."""
    R = np.asarray(R, dtype=float)
    # the trace, norm and arctan2 written out on floats (the same values: np.trace sums the
    # diagonal in order, the norm is the square root of v . v)
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    c = min(1.0, max(-1.0, c))
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = math.sqrt(float(v @ v))
    t = math.atan2(s, c)
    if t < 1e-6:
        return v * (1.0 + t**2 / 6.0)
    if t < np.pi - 1e-6:
        return v * (t / s)
    # near pi: axis from R + I = 2 n n^T (1 - cos t) approximately
    B = 0.5 * (R + R.T) - c * np.eye(3)
    k = int(np.argmax(np.diag(B)))
    n = B[:, k] / np.sqrt(max(B[k, k], 1e-300))
    n /= np.linalg.norm(n)
    if np.dot(n, v) < 0:
        n = -n
    return n * t


def left_jacobian(w: np.ndarray) -> np.ndarray:
    """Left Jacobian of SO(3) (3, 3): d/dt exp(w) = hat(J_l(w) dw/dt) exp(w)."""
    w = np.asarray(w, dtype=float)
    t = float(np.linalg.norm(w))
    K = hat(w)
    if t < 1e-6:
        return np.eye(3) + 0.5 * K + (K @ K) / 6.0
    return (np.eye(3) + ((1.0 - np.cos(t)) / t**2) * K
            + ((t - np.sin(t)) / t**3) * (K @ K))


def left_jacobian_inv(w: np.ndarray) -> np.ndarray:
    """Inverse of :func:`left_jacobian` (3, 3); singular at |w| = 2 pi (not reached by log)."""
    w = np.asarray(w, dtype=float)
    t = float(np.linalg.norm(w))
    K = hat(w)
    if t < 1e-6:
        return np.eye(3) - 0.5 * K + (K @ K) / 12.0
    coef = (1.0 / t**2) * (1.0 - (t * np.sin(t)) / (2.0 * (1.0 - np.cos(t))))
    return np.eye(3) - 0.5 * K + coef * (K @ K)


def signed_angle(axis: np.ndarray, u: np.ndarray, v: np.ndarray) -> float:
    """Angle (rad, in (-pi, pi]) of the rotation about the unit ``axis`` taking the
    projection of ``u`` onto the plane normal to the axis to that of ``v``."""
    u_p = u - np.dot(u, axis) * axis
    v_p = v - np.dot(v, axis) * axis
    return float(np.arctan2(np.dot(axis, cross3(u_p, v_p)), np.dot(u_p, v_p)))
