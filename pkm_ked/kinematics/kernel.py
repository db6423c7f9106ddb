"""The loop closure as one compiled kernel (numba): residuals, analytic Jacobian and Newton
iteration of many poses, looping over the batch inside the kernel.

The same unknowns, residuals and Jacobian as :mod:`.closure` (x = [dependent pose coordinates,
joint variables]; closing S joints 3 equations, U 4, R 5, fixed 6; chain joints P, R, U, S,
fixed; Euler conventions ZXZ and XYZ), on the compiled robot (:mod:`.chain`) flattened once
into plain arrays (:func:`kernel_spec`, cached per :class:`.chain.RobotSpec`).

Newton step control (:func:`newton`): the full step, halved up to 6 times while it does not
reduce the pose's max |residual|; a pose stops when that is below ``tol`` (converged), when no
step reduces it (stalled) or after ``iters`` steps. The linear solve is an LU factorization with
partial pivoting; an exactly singular (or non-square) Jacobian takes the least-squares step.

Every pose is computed on its own (no decision depends on another pose of the batch), so a
pose gets bit-identical results in any chunk.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from ..jit import njit
from ..rotations import euler_matrix
from ..tolerances import tolerances as _tol
from .chain import RobotSpec, cached_per_object
from .spring_frames import limb_frame_index
from .telescopic import telescopic_joints

__all__ = ["KernelSpec", "KernelFrames", "kernel_spec", "residuals", "newton", "dependent_guess",
           "frames", "release_buffers", "TYPE_CODE", "SPRING_CODE"]

#: joint type codes of the flattened spec
TYPE_CODE = {"P": 0, "R": 1, "U": 2, "S": 3, "fixed": 4}
#: spring frame codes (pkm_ked.model.robot.SPRING_FRAMES), and the KernelFrames field of each
SPRING_CODE = {"parent": 0, "child": 1, "intermediate": 2, "limb": 3}
_SPRING_FIELD = ("R_parent", "R_child", "R_mid", None)
_CONV = {"ZXZ": 0, "XYZ": 1}

_jit = njit(cache=True, error_model="numpy")
#: the evaluation is inlined into its callers at the Numba IR level (each kernel calls it from
#: one place): a call passing its ~26 arrays costs ~0.3 us of the ~1 us evaluation
_jit_inline = njit(cache=True, error_model="numpy", inline="always")


@dataclass(frozen=True)
class KernelSpec:
    """A :class:`.chain.RobotSpec` as plain arrays (``args``, the kernels' leading arguments).

    ``joint_range`` (n_limbs, 2): each limb's joints [start, stop) in the flattened joint
    arrays (closing joint last); ``n_joints`` their total; ``R_ref`` (3, 3) the platform
    orientation at the home independent values with the dependent angles 0 (the target of
    :func:`dependent_guess`).

    ``limb_args``: what the limb frames (``limb_frames=True``) need: ``sint`` (n_joints, 3)
    per joint [telescopic, translational spring frame, rotational spring frame] (codes of
    :data:`SPRING_CODE`), ``kl`` (n_limbs,) the flattened index of each limb's limb-frame
    joint; ``alias`` the frames that equal another output at every pose, so are not
    written: ``{"R_mid": "R_child"}`` without U joints, ``R_spring`` / ``R_spring_rot`` the
    name of the frames every joint's springs use when they are the same for all joints."""

    spec: RobotSpec
    args: tuple
    joint_range: np.ndarray
    n_joints: int
    R_ref: np.ndarray
    limb_args: tuple = ()
    alias: dict | None = None


def _flatten(spec: RobotSpec) -> KernelSpec:
    joints = [js for ls in spec.limbs for js in ls.joints]
    nJ, nL = len(joints), len(spec.limbs)
    jint = np.zeros((nJ, 4), np.int64)  # type, offset, n_vars, flags (1: zero_p, 2: identity_R)
    R_or = np.zeros((nJ, 3, 3))
    p_or = np.zeros((nJ, 3))
    ax1 = np.zeros((nJ, 3))
    ax2 = np.zeros((nJ, 3))
    for j, js in enumerate(joints):
        jint[j] = (TYPE_CODE[js.type], js.offset, js.n_vars, int(js.zero_p) + 2 * int(js.identity_R))
        R_or[j], p_or[j] = js.R_origin, js.p_origin
        if js.axis is not None:
            ax1[j] = js.axis
        if js.axis2 is not None:
            ax2[j] = js.axis2
    lint = np.zeros((nL, 6), np.int64)  # joint start, stop, x_offset, r_offset, n_vars, n_closure
    R_mount = np.zeros((nL, 3, 3))
    p_mount = np.zeros((nL, 3))
    R_po = np.zeros((nL, 3, 3))
    p_po = np.zeros((nL, 3))
    E_perp = np.zeros((2 * nL, 3))  # rows 2i, 2i + 1: limb i's
    j0 = 0
    for i, ls in enumerate(spec.limbs):
        lint[i] = (j0, j0 + len(ls.joints), ls.x_offset, ls.r_offset, ls.n_vars, ls.n_closure)
        j0 += len(ls.joints)
        js = ls.joints[0]  # the mount and the first joint's origin composed (as chain.limb_frames)
        p_mount[i] = ls.p_mount if js.zero_p else ls.p_mount + ls.R_mount @ js.p_origin
        R_mount[i] = ls.R_mount if js.identity_R else ls.R_mount @ js.R_origin
        R_po[i], p_po[i] = ls.R_po, ls.p_po
        if ls.E_perp is not None:
            E_perp[2 * i:2 * i + 2] = ls.E_perp
    conv = _CONV[spec.robot.pose_spec.convention]
    dims = np.array([conv, len(spec.ind_index), spec.n_dep, spec.n_x, spec.n_res], np.int64)
    args = (dims, np.array(spec.ind_index, np.int64), np.array(spec.dep_index, np.int64), lint,
            R_mount, p_mount, R_po, p_po, E_perp, jint, R_or, p_or, ax1, ax2)
    ps = spec.robot.pose_spec
    home = np.zeros(6)
    home[list(spec.ind_index)] = [c.home for c in ps.independent]
    R_ref = euler_matrix(ps.convention, home[3:])
    # the limb frames: telescopic centres, spring frames, limb frames
    sint = np.zeros((nJ, 3), np.int64)
    kl = np.zeros(nL, np.int64)
    j0 = 0
    for i, ls in enumerate(spec.limbs):
        tele = telescopic_joints(ls.limb)
        for k, js in enumerate(ls.joints):
            t, r = js.joint.spring_frames
            sint[j0 + k] = (int(k in tele), SPRING_CODE[t], SPRING_CODE[r])
        kl[i] = j0 + limb_frame_index(ls.limb)
        j0 += len(ls.joints)
    alias = {}
    if not any(js.type == "U" for ls in spec.limbs for js in ls.joints):
        alias["R_mid"] = "R_child"  # P, R, S, fixed and the closing non-U joints: R_mid = R_child
    for col, name in ((1, "R_spring"), (2, "R_spring_rot")):
        codes = set(sint[:, col].tolist())
        field = _SPRING_FIELD[codes.pop()] if len(codes) == 1 else None
        if field is not None:
            alias[name] = alias.get(field, field)
    return KernelSpec(spec=spec, args=args, joint_range=lint[:, :2].copy(), n_joints=nJ, R_ref=R_ref,
                      limb_args=(sint, kl), alias=alias)


_CACHE: dict = {}


def kernel_spec(spec: RobotSpec) -> KernelSpec:
    """The flattened form of ``spec`` (cached per RobotSpec object)."""
    return cached_per_object(_CACHE, spec, _flatten)


# --------------------------------------------------------------------------- 3x3 helpers
# Matrices are addressed as (3-D array, index) and vectors as (2-D array, row): element
# access only, no array views in the inner loops (each view costs a reference count).

@_jit
def _mm(A, a, B, b, O, o):
    """O[o] = A[a] @ B[b] (3x3; O[o] must not alias the others)."""
    for i in range(3):
        for k in range(3):
            O[o, i, k] = A[a, i, 0] * B[b, 0, k] + A[a, i, 1] * B[b, 1, k] + A[a, i, 2] * B[b, 2, k]


@_jit
def _mv(A, a, v, i, out, k):
    """out[k] = A[a] @ v[i]."""
    for r in range(3):
        out[k, r] = A[a, r, 0] * v[i, 0] + A[a, r, 1] * v[i, 1] + A[a, r, 2] * v[i, 2]


@_jit
def _copy(A, a, O, o):
    for i in range(3):
        for k in range(3):
            O[o, i, k] = A[a, i, k]


@_jit
def _rot_axis(ax, j, q, O, o):
    """O[o]: rotation about the unit axis ax[j] by q (Rodrigues, as rotations.rot_axis)."""
    x, y, z = ax[j, 0], ax[j, 1], ax[j, 2]
    c, s = math.cos(q), math.sin(q)
    C = 1.0 - c
    O[o, 0, 0] = c + x * x * C
    O[o, 0, 1] = x * y * C - z * s
    O[o, 0, 2] = x * z * C + y * s
    O[o, 1, 0] = y * x * C + z * s
    O[o, 1, 1] = c + y * y * C
    O[o, 1, 2] = y * z * C - x * s
    O[o, 2, 0] = z * x * C - y * s
    O[o, 2, 1] = z * y * C + x * s
    O[o, 2, 2] = c + z * z * C


@_jit
def _hat_poly(w0, w1, w2, a0, a1, a2, O, o):
    """O[o] = a0 I + a1 [w]x + a2 [w]x^2."""
    K = ((0.0, -w2, w1), (w2, 0.0, -w0), (-w1, w0, 0.0))
    for i in range(3):
        for k in range(3):
            kk = K[i][0] * K[0][k] + K[i][1] * K[1][k] + K[i][2] * K[2][k]
            O[o, i, k] = (a0 if i == k else 0.0) + a1 * K[i][k] + a2 * kk


@_jit
def _exp_so3(w0, w1, w2, O, o):
    t = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if t < 1e-8:
        _hat_poly(w0, w1, w2, 1.0, 1.0, 0.5, O, o)
    else:
        _hat_poly(w0, w1, w2, 1.0, math.sin(t) / t, (1.0 - math.cos(t)) / t ** 2, O, o)


@_jit
def _left_jacobian(w0, w1, w2, O, o):
    t = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if t < 1e-6:
        _hat_poly(w0, w1, w2, 1.0, 0.5, 1.0 / 6.0, O, o)
    else:
        _hat_poly(w0, w1, w2, 1.0, (1.0 - math.cos(t)) / t ** 2, (t - math.sin(t)) / t ** 3, O, o)


@_jit
def _left_jacobian_inv(w0, w1, w2, O, o):
    t = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if t < 1e-6:
        _hat_poly(w0, w1, w2, 1.0, -0.5, 1.0 / 12.0, O, o)
    else:
        coef = (1.0 / t ** 2) * (1.0 - (t * math.sin(t)) / (2.0 * (1.0 - math.cos(t))))
        _hat_poly(w0, w1, w2, 1.0, -0.5, coef, O, o)


@_jit
def _log_so3(A, a, out, k):
    """out[k]: rotation vector of A[a] (as rotations.log_so3, near-pi branch included)."""
    c = 0.5 * (A[a, 0, 0] + A[a, 1, 1] + A[a, 2, 2] - 1.0)
    c = min(1.0, max(-1.0, c))
    v0 = 0.5 * (A[a, 2, 1] - A[a, 1, 2])
    v1 = 0.5 * (A[a, 0, 2] - A[a, 2, 0])
    v2 = 0.5 * (A[a, 1, 0] - A[a, 0, 1])
    s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    t = math.atan2(s, c)
    if t < 1e-6:
        f = 1.0 + t ** 2 / 6.0
        out[k, 0], out[k, 1], out[k, 2] = v0 * f, v1 * f, v2 * f
        return
    if t < math.pi - 1e-6:
        f = t / s
        out[k, 0], out[k, 1], out[k, 2] = v0 * f, v1 * f, v2 * f
        return
    # near pi: the axis from the symmetric part, R + R^T - 2c I = 2 (1 - c) n n^T
    m = 0
    for i in range(1, 3):
        if A[a, i, i] - c > A[a, m, m] - c:
            m = i
    n0 = 0.5 * (A[a, 0, m] + A[a, m, 0]) - (c if m == 0 else 0.0)
    n1 = 0.5 * (A[a, 1, m] + A[a, m, 1]) - (c if m == 1 else 0.0)
    n2 = 0.5 * (A[a, 2, m] + A[a, m, 2]) - (c if m == 2 else 0.0)
    d = math.sqrt(max((n0, n1, n2)[m], 1e-300))
    n0, n1, n2 = n0 / d, n1 / d, n2 / d
    d = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    n0, n1, n2 = n0 / d, n1 / d, n2 / d
    if n0 * v0 + n1 * v1 + n2 * v2 < 0:
        n0, n1, n2 = -n0, -n1, -n2
    out[k, 0], out[k, 1], out[k, 2] = n0 * t, n1 * t, n2 * t


@_jit
def _euler(conv, a0, a1, a2, S, r, e):
    """S[r]: platform rotation, S[e]: Euler rate matrix (as rotations.euler_matrix /
    euler_rate_matrix)."""
    _euler_cs(conv, math.cos(a0), math.sin(a0), math.cos(a1), math.sin(a1), math.cos(a2), math.sin(a2),
              S, r, e)


@_jit
def _euler_cs(conv, c0, s0, c1, s1, c2, s2, S, r, e):
    """:func:`_euler` from the angles' cosines and sines."""
    if conv == 0:  # ZXZ
        S[r, 0, 0], S[r, 0, 1], S[r, 0, 2] = c0 * c2 - s0 * c1 * s2, -c0 * s2 - s0 * c1 * c2, s0 * s1
        S[r, 1, 0], S[r, 1, 1], S[r, 1, 2] = s0 * c2 + c0 * c1 * s2, -s0 * s2 + c0 * c1 * c2, -c0 * s1
        S[r, 2, 0], S[r, 2, 1], S[r, 2, 2] = s1 * s2, s1 * c2, c1
        S[e, 0, 0], S[e, 0, 1], S[e, 0, 2] = 0.0, c0, s0 * s1
        S[e, 1, 0], S[e, 1, 1], S[e, 1, 2] = 0.0, s0, -c0 * s1
        S[e, 2, 0], S[e, 2, 1], S[e, 2, 2] = 1.0, 0.0, c1
    else:  # XYZ: Rz(a2) Ry(a1) Rx(a0)
        S[r, 0, 0], S[r, 0, 1], S[r, 0, 2] = c2 * c1, c2 * s1 * s0 - s2 * c0, c2 * s1 * c0 + s2 * s0
        S[r, 1, 0], S[r, 1, 1], S[r, 1, 2] = s2 * c1, s2 * s1 * s0 + c2 * c0, s2 * s1 * c0 - c2 * s0
        S[r, 2, 0], S[r, 2, 1], S[r, 2, 2] = -s1, c1 * s0, c1 * c0
        S[e, 0, 0], S[e, 0, 1], S[e, 0, 2] = c2 * c1, -s2, 0.0
        S[e, 1, 0], S[e, 1, 1], S[e, 1, 2] = s2 * c1, c2, 0.0
        S[e, 2, 0], S[e, 2, 1], S[e, 2, 2] = -s1, 0.0, 1.0


@_jit
def _copy2(A, O):
    """O[:, :] = A, element by element (a slice assignment costs a view and a generic loop)."""
    for i in range(A.shape[0]):
        for k in range(A.shape[1]):
            O[i, k] = A[i, k]


@_jit
def _copy1(a, o):
    """o[:] = a, element by element."""
    for i in range(a.shape[0]):
        o[i] = a[i]


@_jit
def _fill1(o, v):
    """o[:] = v, element by element."""
    for i in range(o.shape[0]):
        o[i] = v


@_jit
def _fill2(O, v):
    """O[:, :] = v, element by element."""
    for i in range(O.shape[0]):
        for k in range(O.shape[1]):
            O[i, k] = v


# ------------------------------------------------------------------------ one evaluation

#: scratch slots: vectors V (5, 3) and matrices S (6, 3, 3)
_V_T, _V_U, _V_W, _V_ARM = 0, 1, 2, 3
_S_M, _S_RA, _S_C, _S_W, _S_R, _S_E = 0, 1, 2, 3, 4, 5


@_jit_inline
def _eval(dims, ind_index, dep_index, lint, R_mount, p_mount, R_po, p_po, E_perp,
          jint, R_or, p_or, ax1, ax2, ind, x, jac, F, J, pp, pc, Rp, Rc, Rm, c6, V, S):
    """Residuals F (n_res,) and, if ``jac``, J (n_res, n_x) at one pose (ind, x); the frames
    pp, pc (nJ, 3), Rp, Rc, Rm (nJ, 3, 3) (closing joints: the chain end), c6 (6,), and in
    the scratch S the platform rotation (S[4]) and Euler rate matrix (S[5])."""
    n_dep = dims[2]
    for k in range(ind_index.shape[0]):
        c6[ind_index[k]] = ind[k]
    for k in range(n_dep):
        c6[dep_index[k]] = x[k]
    _euler(dims[0], c6[3], c6[4], c6[5], S, 4, 5)
    if jac:
        _fill2(J, 0.0)
    for li in range(lint.shape[0]):
        j0, j1, xo, r0, n_cl = lint[li, 0], lint[li, 1], lint[li, 2], lint[li, 3], lint[li, 5]
        for j in range(j0, j1):
            t, o, fl = jint[j, 0], jint[j, 1], jint[j, 3]
            if j == j0:  # the mount times the first joint's origin, composed once
                _copy(R_mount, li, Rp, j)
                for i in range(3):
                    pp[j, i] = p_mount[li, i]
            else:
                if fl & 1:
                    for i in range(3):
                        pp[j, i] = pc[j - 1, i]
                else:
                    _mv(Rc, j - 1, p_or, j, V, 0)
                    for i in range(3):
                        pp[j, i] = pc[j - 1, i] + V[0, i]
                if fl & 2:
                    _copy(Rc, j - 1, Rp, j)
                else:
                    _mm(Rc, j - 1, R_or, j, Rp, j)
            for i in range(3):
                pc[j, i] = pp[j, i]
            if j == j1 - 1 or t == 4:  # closing joint (its parent frame is the chain end), fixed
                _copy(Rp, j, Rc, j)
                _copy(Rp, j, Rm, j)
                continue
            q = x[xo + o]
            if t == 0:  # P
                for i in range(3):
                    V[0, i] = ax1[j, i] * q
                _mv(Rp, j, V, 0, V, 1)
                for i in range(3):
                    pc[j, i] = pp[j, i] + V[1, i]
                _copy(Rp, j, Rc, j)
                _copy(Rp, j, Rm, j)
            elif t == 1:  # R
                _rot_axis(ax1, j, q, S, 0)
                _mm(Rp, j, S, 0, Rc, j)
                _copy(Rc, j, Rm, j)
            elif t == 2:  # U
                _rot_axis(ax1, j, q, S, 0)
                _mm(Rp, j, S, 0, Rm, j)
                _rot_axis(ax2, j, x[xo + o + 1], S, 0)
                _mm(Rm, j, S, 0, Rc, j)
            else:  # S
                _exp_so3(q, x[xo + o + 1], x[xo + o + 2], S, 0)
                _mm(Rp, j, S, 0, Rc, j)
                _copy(Rc, j, Rm, j)
        je = j1 - 1
        _mm(S, 4, R_po, li, S, 1)  # R_A
        _mv(S, 4, p_po, li, V, 3)  # r_arm
        for i in range(3):
            F[r0 + i] = pp[je, i] - (c6[i] + V[3, i])
        tc = jint[je, 0]
        n_or = n_cl - 3
        if tc == 2:  # U: the axes keep their angle; C = u x w
            _mv(Rp, je, ax1, je, V, 1)
            _mv(S, 1, ax2, je, V, 2)
            a12 = ax1[je, 0] * ax2[je, 0] + ax1[je, 1] * ax2[je, 1] + ax1[je, 2] * ax2[je, 2]
            F[r0 + 3] = (V[1, 0] * V[2, 0] + V[1, 1] * V[2, 1] + V[1, 2] * V[2, 2]) - a12
            S[2, 0, 0] = V[1, 1] * V[2, 2] - V[1, 2] * V[2, 1]
            S[2, 0, 1] = V[1, 2] * V[2, 0] - V[1, 0] * V[2, 2]
            S[2, 0, 2] = V[1, 0] * V[2, 1] - V[1, 1] * V[2, 0]
        elif tc == 1:  # R: the axis is one line; C rows (R_E e_j) x w
            _mv(S, 1, ax1, je, V, 2)
            for a in range(2):
                _mv(Rp, je, E_perp, 2 * li + a, V, 1)
                F[r0 + 3 + a] = V[1, 0] * V[2, 0] + V[1, 1] * V[2, 1] + V[1, 2] * V[2, 2]
                S[2, a, 0] = V[1, 1] * V[2, 2] - V[1, 2] * V[2, 1]
                S[2, a, 1] = V[1, 2] * V[2, 0] - V[1, 0] * V[2, 2]
                S[2, a, 2] = V[1, 0] * V[2, 1] - V[1, 1] * V[2, 0]
        elif tc == 4:  # fixed: log(R_E^T R_A); C = -J_l^-1 R_E^T
            for i in range(3):
                for k in range(3):
                    S[0, i, k] = Rp[je, 0, i] * S[1, 0, k] + Rp[je, 1, i] * S[1, 1, k] + Rp[je, 2, i] * S[1, 2, k]
            _log_so3(S, 0, V, 1)
            for i in range(3):
                F[r0 + 3 + i] = V[1, i]
            _left_jacobian_inv(V[1, 0], V[1, 1], V[1, 2], S, 0)
            for i in range(3):
                for k in range(3):
                    S[2, i, k] = -(S[0, i, 0] * Rp[je, k, 0] + S[0, i, 1] * Rp[je, k, 1] + S[0, i, 2] * Rp[je, k, 2])
        if not jac:
            continue
        # chain-end twists of the chain joints' variables: lin = (p_k - p_E) x W, ang = W
        for j in range(j0, je):
            t, o, nv = jint[j, 0], jint[j, 1], jint[j, 2]
            if nv == 0:
                continue
            col = xo + o
            if t == 0:
                _mv(Rp, j, ax1, j, V, 1)
                for i in range(3):
                    J[r0 + i, col] = V[1, i]
                continue
            if t == 1:
                _mv(Rp, j, ax1, j, V, 2)
                for i in range(3):
                    S[3, i, 0] = V[2, i]
            elif t == 2:
                _mv(Rp, j, ax1, j, V, 2)
                _mv(Rm, j, ax2, j, V, 1)
                for i in range(3):
                    S[3, i, 0] = V[2, i]
                    S[3, i, 1] = V[1, i]
            else:
                _left_jacobian(x[col], x[col + 1], x[col + 2], S, 0)
                _mm(Rp, j, S, 0, S, 3)
            d0, d1, d2 = pc[j, 0] - pp[je, 0], pc[j, 1] - pp[je, 1], pc[j, 2] - pp[je, 2]
            for m in range(nv):
                W0, W1, W2 = S[3, 0, m], S[3, 1, m], S[3, 2, m]
                J[r0, col + m] = d1 * W2 - d2 * W1
                J[r0 + 1, col + m] = d2 * W0 - d0 * W2
                J[r0 + 2, col + m] = d0 * W1 - d1 * W0
                for a in range(n_or):
                    J[r0 + 3 + a, col + m] = S[2, a, 0] * W0 + S[2, a, 1] * W1 + S[2, a, 2] * W2
        # dependent pose coordinates: position rows [-I, hat(r_arm) E], orientation [0, -C E]
        for kd in range(n_dep):
            ci = dep_index[kd]
            if ci < 3:
                J[r0 + ci, kd] = -1.0
                continue
            e0, e1, e2 = S[5, 0, ci - 3], S[5, 1, ci - 3], S[5, 2, ci - 3]
            J[r0, kd] = V[3, 1] * e2 - V[3, 2] * e1
            J[r0 + 1, kd] = V[3, 2] * e0 - V[3, 0] * e2
            J[r0 + 2, kd] = V[3, 0] * e1 - V[3, 1] * e0
            for a in range(n_or):
                J[r0 + 3 + a, kd] = -(S[2, a, 0] * e0 + S[2, a, 1] * e1 + S[2, a, 2] * e2)


# ---------------------------------------------------------------------------- linear algebra

@_jit
def _lu(A, piv):
    """In-place LU with partial pivoting of the square A; False at an exactly zero (or not
    finite) pivot."""
    n = A.shape[0]
    for k in range(n):
        m, amax = k, abs(A[k, k])
        for i in range(k + 1, n):
            a = abs(A[i, k])
            if a > amax:
                m, amax = i, a
        if not (amax > 0.0) or not math.isfinite(amax):
            return False
        piv[k] = m
        if m != k:
            for c in range(n):
                A[k, c], A[m, c] = A[m, c], A[k, c]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            lik = A[i, k] * inv
            A[i, k] = lik
            if lik != 0.0:
                for c in range(k + 1, n):
                    A[i, c] -= lik * A[k, c]
    return True


@_jit
def _lu_solve(A, piv, b):
    """Solve in place with the factors of :func:`_lu`."""
    n = A.shape[0]
    for k in range(n):
        m = piv[k]
        if m != k:
            b[k], b[m] = b[m], b[k]
    for i in range(n):
        s = b[i]
        for c in range(i):
            s -= A[i, c] * b[c]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for c in range(i + 1, n):
            s -= A[i, c] * b[c]
        b[i] = s / A[i, i]


@_jit
def _lu_inv_sq(A, piv, B):
    """Sum of squares of the entries of A^-1 with the factors of :func:`_lu`: the columns of
    the identity solved together in B (n, n) (the same operations per column as
    :func:`_lu_solve`, so the same bits; independent columns in the inner loop), summed
    column by column."""
    n = A.shape[0]
    for i in range(n):
        for c in range(n):
            B[i, c] = 1.0 if i == c else 0.0
    for k in range(n):
        m = piv[k]
        if m != k:
            for c in range(n):
                B[k, c], B[m, c] = B[m, c], B[k, c]
    for i in range(n):
        for k in range(i):
            a = A[i, k]
            for c in range(n):
                B[i, c] -= a * B[k, c]
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            a = A[i, k]
            for c in range(n):
                B[i, c] -= a * B[k, c]
        d = A[i, i]
        for c in range(n):
            B[i, c] = B[i, c] / d
    ni = 0.0
    for c in range(n):
        for i in range(n):
            ni += B[i, c] * B[i, c]
    return ni


@_jit
def _step(J, F, A, piv, dx):
    """dx with J dx = F (least squares if J is singular or not square)."""
    n_res, n_x = J.shape
    if n_res == n_x:
        _copy2(J, A)
        if _lu(A, piv):
            _copy1(F, dx)
            _lu_solve(A, piv, dx)
            return
    for i in range(n_res):
        for k in range(n_x):
            if not math.isfinite(J[i, k]):
                _fill1(dx, np.nan)
                return
    dx[:] = np.linalg.lstsq(J, F)[0]


@_jit
def _fmax(F):
    """max |F| (NaN if any entry is NaN)."""
    f = 0.0
    for i in range(F.shape[0]):
        a = abs(F[i])
        if a > f or a != a:
            f = a
            if a != a:
                return a
    return f


# ------------------------------------------------------------------------------ batch kernels

@_jit
def _residuals_kernel(dims, ind_index, dep_index, lint, R_mount, p_mount, R_po, p_po, E_perp,
                      jint, R_or, p_or, ax1, ax2, IND, X, jac, FF, JJ):
    nJ = jint.shape[0]
    pp, pc = np.empty((nJ, 3)), np.empty((nJ, 3))
    Rp, Rc, Rm = np.empty((nJ, 3, 3)), np.empty((nJ, 3, 3)), np.empty((nJ, 3, 3))
    c6, V, S = np.empty(6), np.empty((5, 3)), np.zeros((6, 3, 3))
    for n in range(IND.shape[0]):
        _eval(dims, ind_index, dep_index, lint, R_mount, p_mount, R_po, p_po, E_perp, jint, R_or,
              p_or, ax1, ax2, IND[n], X[n], jac, FF[n], JJ[n], pp, pc, Rp, Rc, Rm, c6, V, S)


@_jit
def _limb_out(n, lint, R_po, p_po, jint, ax1, ax2, sint, kl, c6, pp, pc, Rp, Rc, Rm, V, S, wS, wR, RS, RSR,
              RL, BB):
    """The limb frames in place of the chain ends in the scratch frames (as the sweep's limb
    states): a closing joint's child frame and centre the platform attachment (R_A = R_P R_po,
    p_A = p + R_P p_po; S[4] the platform rotation), its middle frame (a U: the parent frame
    turned by the first angle, q1 = signed_angle(axis, axis2, (Rp^T R_A) axis2), as
    state.closing_q; else R_A); a telescopic joint's centre its gland (its parent frame's
    origin). Then pose n's spring frames RS, RSR (n_joints, 3, 3; those not aliased: ``wS``,
    ``wR``), limb frames RL (n_limbs, 3, 3) and closing joint centres BB (n_limbs, 3). One
    function: each compiled function adds to the cold compile."""
    for li in range(lint.shape[0]):
        j0, j1 = lint[li, 0], lint[li, 1]
        je = j1 - 1
        for j in range(j0, j1):
            if sint[j, 0]:
                for i in range(3):
                    pc[j, i] = pp[j, i]
        _mm(S, 4, R_po, li, Rc, je)
        _mv(S, 4, p_po, li, V, 0)
        for i in range(3):
            pc[je, i] = c6[i] + V[0, i]
        if jint[je, 0] != 2:
            _copy(Rc, je, Rm, je)
            continue
        # v = (Rp^T R_A) axis2 = Rp^T (R_A axis2); u = axis2; projections off the axis
        _mv(Rc, je, ax2, je, V, 1)
        for i in range(3):
            V[2, i] = Rp[je, 0, i] * V[1, 0] + Rp[je, 1, i] * V[1, 1] + Rp[je, 2, i] * V[1, 2]
        a0, a1, a2 = ax1[je, 0], ax1[je, 1], ax1[je, 2]
        ua = ax2[je, 0] * a0 + ax2[je, 1] * a1 + ax2[je, 2] * a2
        va = V[2, 0] * a0 + V[2, 1] * a1 + V[2, 2] * a2
        u0, u1, u2 = ax2[je, 0] - ua * a0, ax2[je, 1] - ua * a1, ax2[je, 2] - ua * a2
        v0, v1, v2 = V[2, 0] - va * a0, V[2, 1] - va * a1, V[2, 2] - va * a2
        cr = (u1 * v2 - u2 * v1) * a0 + (u2 * v0 - u0 * v2) * a1 + (u0 * v1 - u1 * v0) * a2
        q1 = math.atan2(cr, u0 * v0 + u1 * v1 + u2 * v2)
        _rot_axis(ax1, je, q1, S, 0)
        _mm(Rp, je, S, 0, Rm, je)
    for li in range(lint.shape[0]):
        j0, j1 = lint[li, 0], lint[li, 1]
        k = kl[li]
        for i in range(3):
            BB[n, li, i] = pc[j1 - 1, i]
            for c in range(3):
                RL[n, li, i, c] = Rc[k, i, c]
        for j in range(j0, j1):
            for w in range(2):
                if (wS if w == 0 else wR) == 0:
                    continue
                code = sint[j, 1 + w]
                O = RS if w == 0 else RSR
                for i in range(3):
                    for c in range(3):
                        if code == 0:
                            O[n, j, i, c] = Rp[j, i, c]
                        elif code == 1:
                            O[n, j, i, c] = Rc[j, i, c]
                        elif code == 2:
                            O[n, j, i, c] = Rm[j, i, c]
                        else:
                            O[n, j, i, c] = Rc[k, i, c]


@_jit
def _emit(n, F, J, pp, pc, Rp, Rc, Rm, c6, S, A, piv, B, PP, PC, RP, RC, RM, C6, RPL, FF, RCOND, wmid):
    """Pose n's outputs from one evaluation: frames (RM only with ``wmid``), coordinates,
    platform rotation, residuals and rcond = 1 / (|J|_F |J^-1|_F) (0 where J is singular, not
    square or not finite). Evaluated into scratch arrays and copied out: views into the
    outputs would alias for the compiler."""
    n_res, n_x = J.shape
    for j in range(pp.shape[0]):
        for i in range(3):
            PP[n, j, i] = pp[j, i]
            PC[n, j, i] = pc[j, i]
            for k in range(3):
                RP[n, j, i, k] = Rp[j, i, k]
                RC[n, j, i, k] = Rc[j, i, k]
                if wmid:
                    RM[n, j, i, k] = Rm[j, i, k]
    for i in range(3):
        for k in range(3):
            RPL[n, i, k] = S[4, i, k]
    for i in range(6):
        C6[n, i] = c6[i]
    for i in range(n_res):
        FF[n, i] = F[i]
    RCOND[n] = 0.0
    if n_res != n_x:
        return
    _copy2(J, A)
    if not _lu(A, piv):
        return
    nj = 0.0
    for i in range(n_res):
        for c in range(n_x):
            nj += J[i, c] * J[i, c]
    ni = _lu_inv_sq(A, piv, B)
    r = 1.0 / (math.sqrt(nj) * math.sqrt(ni))
    RCOND[n] = r if math.isfinite(r) else 0.0


@_jit
def _newton_kernel(dims, ind_index, dep_index, lint, R_mount, p_mount, R_po, p_po, E_perp,
                   jint, R_or, p_or, ax1, ax2, IND, X, iters, tol, f_out, n_out, emit,
                   PP, PC, RP, RC, RM, C6, RPL, FF, RCOND, sint, kl, lflags, RS, RSR, RL, BB):
    """Newton per pose (see the module doc); with ``emit`` the outputs of :func:`_emit` at the
    last iterate (from the evaluation that accepted it, or a fresh one after a stall), and
    with ``lflags`` [limb frames, write RM, write RS, write RSR] [0] set the limb frames
    (:func:`_limb_out`)."""
    n_x, n_res = dims[3], dims[4]
    nJ = jint.shape[0]
    pp, pc = np.empty((nJ, 3)), np.empty((nJ, 3))
    Rp, Rc, Rm = np.empty((nJ, 3, 3)), np.empty((nJ, 3, 3)), np.empty((nJ, 3, 3))
    c6, V, S = np.empty(6), np.empty((5, 3)), np.zeros((6, 3, 3))
    F, Ft = np.empty(n_res), np.empty(n_res)
    J, Jt = np.empty((n_res, n_x)), np.empty((n_res, n_x))
    A = np.empty((n_x, n_x))
    piv = np.empty(n_x, np.int64)
    dx, xt = np.empty(n_x), np.empty(n_x)
    B = np.empty((n_x, n_x))
    for n in range(IND.shape[0]):
        ind, x = IND[n], X[n]
        # one evaluation call site (at xt) for the three evaluations: phase 0 the start x,
        # phase 1 a trial step, phase 2 x again after a stall (for the outputs)
        _copy1(x, xt)
        phase, k, h = 0, 0, 0
        f, step = 0.0, 1.0
        fresh = True  # the scratch frames are those of x
        while True:
            _eval(dims, ind_index, dep_index, lint, R_mount, p_mount, R_po, p_po, E_perp, jint,
                  R_or, p_or, ax1, ax2, ind, xt, True, Ft, Jt, pp, pc, Rp, Rc, Rm, c6, V, S)
            if phase == 1:
                ft = _fmax(Ft)
                if math.isfinite(ft) and ft < f:
                    _copy1(xt, x)
                    F, Ft = Ft, F
                    J, Jt = Jt, J
                    f = ft
                    fresh = True
                    go = f > tol
                else:
                    step *= 0.5
                    h += 1
                    if h < 7:
                        for i in range(n_x):
                            xt[i] = x[i] - step * dx[i]
                        continue
                    fresh = False
                    go = False  # no step reduced the residual: stalled
            else:
                F, Ft = Ft, F
                J, Jt = Jt, J
                if phase == 2:
                    fresh = True
                    break
                f = _fmax(F)
                go = math.isfinite(f) and f > tol
            if go and k < iters:
                k += 1
                _step(J, F, A, piv, dx)
                step, h = 1.0, 0
                for i in range(n_x):
                    xt[i] = x[i] - step * dx[i]
                phase = 1
                continue
            if emit and not fresh:
                _copy1(x, xt)
                phase = 2
                continue
            break
        f_out[n] = f
        n_out[n] = k
        if emit:
            if lflags[0]:
                _limb_out(n, lint, R_po, p_po, jint, ax1, ax2, sint, kl, c6, pp, pc, Rp, Rc, Rm, V, S,
                          lflags[2], lflags[3], RS, RSR, RL, BB)
            _emit(n, F, J, pp, pc, Rp, Rc, Rm, c6, S, A, piv, B, PP, PC, RP, RC, RM, C6, RPL, FF, RCOND,
                  lflags[1])


@_jit
def _dep_guess_kernel(conv, cols, R_ref, C6, out):
    """Dependent angles (columns ``cols`` of the Euler angles) closest to R_ref: the grid of
    8 values per angle, then up to 8 Gauss-Newton steps (stopping below 1e-12 rad)."""
    k = cols.shape[0]
    S = np.empty((2, 3, 3))
    R, E = S[0], S[1]
    a = np.empty(3)
    D = np.empty((k, 3, 3))
    JtJ = np.empty((k, k))
    g = np.empty(k)
    piv = np.empty(k, np.int64)
    n_grid = 8 ** k
    cg, sg = np.empty(8), np.empty(8)  # the grid's cosines and sines, the same at every pose
    for v in range(8):
        cg[v], sg[v] = math.cos(v * (math.pi / 4) - math.pi), math.sin(v * (math.pi / 4) - math.pi)
    cs = np.empty((3, 2))
    for n in range(C6.shape[0]):
        for i in range(3):  # the independent angles' (the dependent ones overwritten below)
            cs[i, 0], cs[i, 1] = math.cos(C6[n, 3 + i]), math.sin(C6[n, 3 + i])
        best, best_g = np.inf, 0
        for gi in range(n_grid):
            r = gi
            for m in range(k - 1, -1, -1):
                cs[cols[m], 0], cs[cols[m], 1] = cg[r % 8], sg[r % 8]
                r //= 8
            _euler_cs(conv, cs[0, 0], cs[0, 1], cs[1, 0], cs[1, 1], cs[2, 0], cs[2, 1], S, 0, 1)
            cost = 0.0
            for i in range(3):
                for c in range(3):
                    d = R[i, c] - R_ref[i, c]
                    cost += d * d
            if cost < best:
                best, best_g = cost, gi
        a[0], a[1], a[2] = C6[n, 3], C6[n, 4], C6[n, 5]
        r = best_g
        for m in range(k - 1, -1, -1):
            a[cols[m]] = (r % 8) * (math.pi / 4) - math.pi
            r //= 8
        for _it in range(8):
            for m in range(k):
                cs[cols[m], 0], cs[cols[m], 1] = math.cos(a[cols[m]]), math.sin(a[cols[m]])
            _euler_cs(conv, cs[0, 0], cs[0, 1], cs[1, 0], cs[1, 1], cs[2, 0], cs[2, 1], S, 0, 1)
            for m in range(k):  # dR/da = hat(E[:, col]) R
                e0, e1, e2 = E[0, cols[m]], E[1, cols[m]], E[2, cols[m]]
                for c in range(3):
                    D[m, 0, c] = -e2 * R[1, c] + e1 * R[2, c]
                    D[m, 1, c] = e2 * R[0, c] - e0 * R[2, c]
                    D[m, 2, c] = -e1 * R[0, c] + e0 * R[1, c]
            for m in range(k):
                s = 0.0
                for i in range(3):
                    for c in range(3):
                        s += D[m, i, c] * (R[i, c] - R_ref[i, c])
                g[m] = s
                for m2 in range(k):
                    s = 0.0
                    for i in range(3):
                        for c in range(3):
                            s += D[m, i, c] * D[m2, i, c]
                    JtJ[m, m2] = s
            if not _lu(JtJ, piv):
                break
            _lu_solve(JtJ, piv, g)
            big = 0.0
            for m in range(k):
                a[cols[m]] -= g[m]
                big = max(big, abs(g[m]))
            if big < 1e-12:
                break
        for m in range(k):
            out[n, m] = a[cols[m]]


# ---------------------------------------------------------------------------- Python API

def _batch(a, width: int) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=float).reshape(-1, width))


def residuals(ks: KernelSpec, ind, x, jac: bool = True):
    """Residuals F (N, n_res) and, if ``jac``, the Jacobian J (N, n_res, n_x) w.r.t. x, at the
    independent coordinates ``ind`` (N, n_ind) and unknowns ``x`` (N, n_x)."""
    spec = ks.spec
    ind, x = _batch(ind, len(spec.ind_index)), _batch(x, spec.n_x)
    N = ind.shape[0]
    F = np.empty((N, spec.n_res))
    J = np.empty((N, spec.n_res, spec.n_x))  # written only if jac
    _residuals_kernel(*ks.args, ind, x, jac, F, J)
    return (F, J) if jac else F


def newton(ks: KernelSpec, ind, x0, iters: int = 30, tol: float | None = None, with_frames: bool = False,
           limb_frames: bool = False, reuse: bool = False):
    """Newton iteration of N poses (see the module doc) from ``x0`` (N, n_x), at ``ind`` (N,
    n_ind). Returns (x (N, n_x), converged (N,) bool: max |F| <= tol, f (N,) max |F|, steps (N,)
    int), and with ``with_frames`` also the :class:`KernelFrames` at x (as :func:`frames`,
    ``limb_frames`` likewise). ``tol`` defaults to 1e-3 ``tolerances.closure_position_m``.
    ``reuse``: the frames in this thread's kept arrays, overwritten by the next call with
    ``reuse`` in this thread (for a caller that keeps nothing of them past that)."""
    spec = ks.spec
    tol = 1e-3 * _tol.closure_position_m if tol is None else float(tol)
    ind = _batch(ind, len(spec.ind_index))
    x = np.array(_batch(x0, spec.n_x))
    N = ind.shape[0]
    f = np.empty(N)
    steps = np.empty(N, np.int64)
    out = _frames_out(ks, N if with_frames else 1, limb_frames and with_frames, reuse and with_frames)
    _newton_kernel(*ks.args, ind, x, int(iters), tol, f, steps, with_frames, *_out_args(ks, out))
    if with_frames:
        out.p = out.coords[:, :3].copy()
        return x, f <= tol, f, steps, out
    return x, f <= tol, f, steps


@dataclass
class KernelFrames:
    """Frames at N poses (base frame), per flattened joint (``KernelSpec.joint_range`` gives
    each limb's): ``p_parent``, ``p_child`` (N, nJ, 3), ``R_parent``, ``R_child``, ``R_mid``
    (N, nJ, 3, 3) as :class:`.chain.LimbFrames` (closing joints: the chain end); platform
    ``p`` (N, 3), ``R`` (N, 3, 3); ``coords`` (N, 6); ``F`` (N, n_res); ``rcond`` (N,).

    With ``limb_frames`` (the sweep's limb states): a closing joint's ``p_child``, ``R_child``
    and ``R_mid`` are the platform attachment's (centre, frame, a U's intermediate frame), a
    telescopic joint's ``p_child`` its gland; per joint the spring frames ``R_spring``,
    ``R_spring_rot`` (N, nJ, 3, 3) (:func:`pkm_ked.kinematics.spring_frames.spring_rotations`),
    per limb its frame ``R_limb`` (N, n_limbs, 3, 3) and closing centre ``B`` (N, n_limbs, 3).
    Frames equal at every pose are one array (``KernelSpec.alias``: ``R_mid`` is ``R_child``
    without U joints)."""

    p_parent: np.ndarray
    p_child: np.ndarray
    R_parent: np.ndarray
    R_child: np.ndarray
    R_mid: np.ndarray
    p: np.ndarray
    R: np.ndarray
    coords: np.ndarray
    F: np.ndarray
    rcond: np.ndarray
    limb_frames: bool = False
    R_spring: np.ndarray | None = None
    R_spring_rot: np.ndarray | None = None
    R_limb: np.ndarray | None = None
    B: np.ndarray | None = None

    def put(self, rows: np.ndarray, other: "KernelFrames") -> None:
        """Replace the poses ``rows`` by those of ``other`` (len(rows) poses, the same kind)."""
        for name in ("p_parent", "p_child", "R_parent", "R_child", "R_mid", "p", "R", "coords", "F", "rcond",
                     "R_spring", "R_spring_rot", "R_limb", "B"):
            a = getattr(self, name)
            if a is not None:
                a[rows] = getattr(other, name)

    def limb(self, ks: KernelSpec, i: int):
        """Limb ``i``'s frames (pp, pc, Rp, Rc, Rm), lists per joint of (N, 3) / (N, 3, 3)."""
        a, b = ks.joint_range[i]
        return tuple([arr[:, k] for k in range(a, b)]
                     for arr in (self.p_parent, self.p_child, self.R_parent, self.R_child, self.R_mid))


_NONE4 = np.zeros((1, 1, 3, 3))
_NONE3 = np.zeros((1, 1, 3))


class _Buffers(threading.local):
    """This thread's output arrays of :func:`newton` with ``reuse``: the arrays of the last
    KernelSpec (``key`` = (spec, limb_frames)) and output kind, grown to the largest batch
    asked for (about 3.5 kB a pose for the Sprint Z3's nine joints).
    Fresh arrays of a few MB per chunk cost more in page faults (the kernel writes every
    page once) than the kernel spends filling them."""

    key = None
    arrays: dict = {}


_BUFFERS = _Buffers()


def release_buffers() -> None:
    """Drop this thread's reused output arrays (see :func:`newton`'s ``reuse``)."""
    _BUFFERS.key, _BUFFERS.arrays = None, {}


def _frames_out(ks: KernelSpec, N: int, limb_frames: bool = False, reuse: bool = False) -> KernelFrames:
    nJ, nL, n_res = ks.n_joints, len(ks.spec.limbs), ks.spec.n_res
    al = ks.alias if limb_frames else {}
    if reuse:
        key = _BUFFERS.key
        if key is None or key[0] is not ks or key[1] != limb_frames:
            _BUFFERS.key, _BUFFERS.arrays = (ks, limb_frames), {}
        pool = _BUFFERS.arrays

        def empty(name, shape):  # the first N rows of this thread's array (C-contiguous)
            a = pool.get(name)
            if a is None or a.shape[0] < shape[0] or a.shape[1:] != shape[1:]:
                a = pool[name] = np.empty(shape)
            return a[:shape[0]]
    else:
        def empty(name, shape):
            return np.empty(shape)
    out = KernelFrames(p_parent=empty("pp", (N, nJ, 3)), p_child=empty("pc", (N, nJ, 3)),
                       R_parent=empty("Rp", (N, nJ, 3, 3)), R_child=empty("Rc", (N, nJ, 3, 3)),
                       R_mid=None if "R_mid" in al else empty("Rm", (N, nJ, 3, 3)), p=None,
                       R=empty("R", (N, 3, 3)), coords=empty("c6", (N, 6)), F=empty("F", (N, n_res)),
                       rcond=empty("rcond", (N,)), limb_frames=limb_frames)
    if limb_frames:
        out.R_limb, out.B = empty("RL", (N, nL, 3, 3)), empty("B", (N, nL, 3))
    for name in ("R_mid", "R_spring", "R_spring_rot"):  # one array for frames that are another's
        if name in al:
            setattr(out, name, getattr(out, al[name]))
        elif limb_frames and getattr(out, name) is None:
            setattr(out, name, empty(name, (N, nJ, 3, 3)))
    return out


def _out_args(ks: KernelSpec, out: KernelFrames) -> tuple:
    """The kernels' output arguments: the frames, then the limb frames' (dummies without)."""
    al = ks.alias if out.limb_frames else {}
    wm, ws, wr = ("R_mid" not in al), ("R_spring" not in al), ("R_spring_rot" not in al)
    lflags = np.array([out.limb_frames, wm, out.limb_frames and ws, out.limb_frames and wr], np.int64)
    four = lambda a, w: a if w and a is not None else _NONE4  # noqa: E731
    return (out.p_parent, out.p_child, out.R_parent, out.R_child, four(out.R_mid, wm), out.coords, out.R, out.F,
            out.rcond, *(ks.limb_args), lflags, four(out.R_spring, lflags[2]),
            four(out.R_spring_rot, lflags[3]), four(out.R_limb, out.limb_frames),
            out.B if out.limb_frames else _NONE3)


def frames(ks: KernelSpec, ind, x, limb_frames: bool = False) -> KernelFrames:
    """Frames, residuals and rcond (1 / (|J|_F |J^-1|_F)) at ``ind`` (N, n_ind), ``x`` (N, n_x);
    ``limb_frames``: the limb frames (see :class:`KernelFrames`)."""
    # the Newton kernel with no step: one evaluation at x and its outputs (one compiled kernel
    # for both)
    spec = ks.spec
    ind, x = _batch(ind, len(spec.ind_index)), _batch(x, spec.n_x)
    N = ind.shape[0]
    out = _frames_out(ks, N, limb_frames)
    _newton_kernel(*ks.args, ind, x, 0, 0.0, np.empty(N), np.empty(N, np.int64), True, *_out_args(ks, out))
    out.p = out.coords[:, :3].copy()
    return out


def dependent_guess(ks: KernelSpec, ind) -> np.ndarray:
    """Initial dependent coordinates (N, n_dep) at ``ind`` (N, n_ind): positions 0; angles
    bringing the platform orientation closest (Frobenius) to the home one, ``ks.R_ref`` — a
    grid of 8 values per dependent angle, then Gauss-Newton. For the 3-PRS this gives
    phi = -psi, the zero-twist orientation that Eq. (4) confirms."""
    spec = ks.spec
    ind = _batch(ind, len(spec.ind_index))
    N = ind.shape[0]
    out = np.zeros((N, spec.n_dep))
    dep_ang = [k for k, i in enumerate(spec.dep_index) if i >= 3]
    if not dep_ang:
        return out
    c6 = np.zeros((N, 6))
    c6[:, list(spec.ind_index)] = ind
    cols = np.array([spec.dep_index[k] - 3 for k in dep_ang], np.int64)
    ang = np.empty((N, len(dep_ang)))
    _dep_guess_kernel(ks.args[0][0], cols, ks.R_ref, c6, ang)
    out[:, dep_ang] = ang
    return out
