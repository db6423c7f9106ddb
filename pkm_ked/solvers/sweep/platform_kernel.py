"""The platform solve of a chunk of poses, compiled (numba), one pose at a time.

Per pose i whose status is 0, with the limbs l condensed in their frames (:mod:`.batch_limbs`):

- the interface maps P_l = blockdiag(R_L, R_L)^T [[I, -hat(B_l - p_ref)], [0, I]] (6, 6):
  w_l = P_l u, w_l the motion of limb l's platform joint in its limb frame, u the
  platform's (translation, rotation) at p_ref in the base frame;
- the Cartesian stiffness K = sum_l P_l^T K_w,l P_l (N/m, N, N*m/rad; base frame at p_ref),
  symmetrized as 0.5 (K + K^T);
- the positive-definiteness test of :func:`.core._spd_ok` (smallest over largest eigenvalue
  of the diagonally scaled S = D^-1/2 K D^-1/2 above ``eps``), decided by two LDL^T
  eliminations: S has unit diagonal, so 1 <= lambda_max <= 6; S - 6 eps I positive definite
  passes (lambda_min > 6 eps >= eps lambda_max), S - eps I not positive definite fails
  (lambda_min <= eps <= eps lambda_max). The poses in between are flagged ``ambiguous`` and
  decided by the caller with the eigenvalue test itself, so the outcome is that test's;
- the displacement K u = F_p - sum_l P_l^T f0_l g_l (Cholesky), F_p the weights of
  platform and payloads at p_ref, g_l = R_L^T g the gravity in limb l's frame;
- every joint's reaction loc = H_lk w_l + E_lk g_l (limb frame), turned into the base frame
  (force and moment by R_L) and into the joint's spring frames (force by R_spring^T, moment
  by R_spring_rot^T).

Every pose is computed by the same scalar code whatever the others hold, so a pose gets the
same bits in any chunk. The condensed data of a limb are rows of stacked tables: limb l's
row for pose i is ``row0[l] + step[l] * i`` (``step`` 0: one row for every pose, a
pose-invariant limb; 1: one row per pose, a re-condensed limb); joint k's is
``jrow0[l] + step[l] * i * n_l + k``.

``PKM_KED_JIT=0`` in the environment (read at import) runs the same source as plain Python
(slow; the reference for the compiled code, tests/test_sweep_platform.py).
"""

from __future__ import annotations

import numpy as np

from ...jit import ENABLED as JIT, njit  # JIT: whether the kernel is compiled (else PKM_KED_JIT=0)

__all__ = ["platform_solve", "JIT"]


@njit(cache=True, error_model="numpy")
def _ldl_positive(S, tau, A):
    """Whether every pivot of the LDL^T elimination of S - tau I (6x6, lower triangle used;
    ``A`` scratch) is > 0 (a NaN pivot is not)."""
    n = 6
    for i in range(n):
        for j in range(i + 1):
            A[i, j] = S[i, j]
        A[i, i] -= tau
    for k in range(n):
        p = A[k, k]
        if not p > 0.0:
            return False
        ip = 1.0 / p
        for i in range(k + 1, n):
            lik = A[i, k] * ip
            for j in range(k + 1, i + 1):
                A[i, j] -= lik * A[j, k]
    return True


@njit(cache=True, error_model="numpy")
def platform_solve(status, p_ref, R_P, o_P, mass, com, R_L, B, g, K_tab, f0_tab, H_tab, E_tab, row0, step, jrow0, jn,
                   R_spring, R_spring_rot, eps, reactions, keep_P, K, u, P, r_base, r_joint, ambiguous):
    """Fill K (N, 6, 6), u (N, 6), P (N, n_limbs, 6, 6), r_base / r_joint (N, n_joints, 6)
    and ambiguous (N,) bool for the poses of ``status`` (N,) int8 == 0 (see the module doc);
    a pose whose K fails the test gets status 2. The outputs of poses whose status is not 0
    are left as given.

    Inputs: p_ref (N, 3) m, the platform frame R_P (N, 3, 3) and origin o_P (N, 3) m, the
    masses (n_parts,) kg and centres of mass com (n_parts, 3) m (platform frame) of platform
    and payloads, R_L (N, n_limbs, 3, 3) limb frames, B (N, n_limbs, 3) m the limbs' platform
    joint centres, g (3,) m/s^2; tables K_tab (., 6, 6), f0_tab (., 6, 3), H_tab (., 6, 6), E_tab (., 6, 3) with
    row0, step, jrow0, jn (n_limbs,) int64; R_spring, R_spring_rot (N, n_joints, 3, 3) the
    joints' spring frames (base frame); all frames base frame. ``reactions``: fill r_base and
    r_joint (else left as given); ``keep_P``: fill P (else left as given)."""
    N = status.shape[0]
    nl = R_L.shape[1]
    Ki = np.empty((6, 6))
    KP = np.empty((6, 6))
    Pa = np.empty((nl, 6, 6))
    S = np.empty((6, 6))
    A = np.empty((6, 6))
    L = np.empty((6, 6))
    Fi = np.empty(6)
    y = np.empty(6)
    s = np.empty(6)
    v = np.empty(6)
    w = np.empty(6)
    loc = np.empty(6)
    base = np.empty(6)
    gl = np.empty((nl, 3))
    for i in range(N):
        ambiguous[i] = False
        if status[i] != 0:
            continue
        for a in range(6):
            Fi[a] = 0.0
            for b in range(6):
                Ki[a, b] = 0.0
        for m in range(mass.shape[0]):  # the weights of platform and payloads, at p_ref
            for a in range(3):
                v[a] = (o_P[i, a] + R_P[i, a, 0] * com[m, 0] + R_P[i, a, 1] * com[m, 1] + R_P[i, a, 2] * com[m, 2]
                        - p_ref[i, a])
                Fi[a] += mass[m] * g[a]
            Fi[3] += mass[m] * (v[1] * g[2] - v[2] * g[1])
            Fi[4] += mass[m] * (v[2] * g[0] - v[0] * g[2])
            Fi[5] += mass[m] * (v[0] * g[1] - v[1] * g[0])
        for l in range(nl):
            r = row0[l] + step[l] * i
            d0 = B[i, l, 0] - p_ref[i, 0]
            d1 = B[i, l, 1] - p_ref[i, 1]
            d2 = B[i, l, 2] - p_ref[i, 2]
            # P = [[R^T, -R^T hat(d)], [0, R^T]]; row a of R^T hat(d) is (R[:, a] x ...)
            Pl = Pa[l]
            for a in range(3):
                r0 = R_L[i, l, 0, a]
                r1 = R_L[i, l, 1, a]
                r2 = R_L[i, l, 2, a]
                Pl[a, 0] = r0
                Pl[a, 1] = r1
                Pl[a, 2] = r2
                # (R^T hat(d))[a, :] = [r1 d2 - r2 d1, r2 d0 - r0 d2, r0 d1 - r1 d0]
                Pl[a, 3] = -(r1 * d2 - r2 * d1)
                Pl[a, 4] = -(r2 * d0 - r0 * d2)
                Pl[a, 5] = -(r0 * d1 - r1 * d0)
                for b in range(3):
                    Pl[3 + a, b] = 0.0
                    Pl[3 + a, 3 + b] = R_L[i, l, b, a]
            if keep_P:
                for a in range(6):
                    for b in range(6):
                        P[i, l, a, b] = Pl[a, b]
            # K += P^T (K_w P)
            for a in range(6):
                for b in range(6):
                    acc = 0.0
                    for c in range(6):
                        acc += K_tab[r, a, c] * Pl[c, b]
                    KP[a, b] = acc
            for a in range(6):
                for b in range(6):
                    acc = 0.0
                    for c in range(6):
                        acc += Pl[c, a] * KP[c, b]
                    Ki[a, b] += acc
            # F -= P^T f0 g_l, g_l = R_L^T g
            for a in range(3):
                gl[l, a] = R_L[i, l, 0, a] * g[0] + R_L[i, l, 1, a] * g[1] + R_L[i, l, 2, a] * g[2]
            for a in range(6):
                v[a] = f0_tab[r, a, 0] * gl[l, 0] + f0_tab[r, a, 1] * gl[l, 1] + f0_tab[r, a, 2] * gl[l, 2]
            for a in range(6):
                acc = 0.0
                for c in range(6):
                    acc += Pl[c, a] * v[c]
                Fi[a] -= acc
        for a in range(6):
            for b in range(a + 1):
                h = 0.5 * (Ki[a, b] + Ki[b, a])
                Ki[a, b] = h
                Ki[b, a] = h
        # the positive-definiteness test (module doc)
        good = True
        for a in range(6):
            if not Ki[a, a] > 0.0:
                good = False
            for b in range(6):
                if not np.isfinite(Ki[a, b]):
                    good = False
        if good:
            for a in range(6):
                s[a] = 1.0 / np.sqrt(Ki[a, a])
            for a in range(6):
                for b in range(6):
                    S[a, b] = Ki[a, b] * (s[a] * s[b])
            if not _ldl_positive(S, 6.0 * eps, A):
                if _ldl_positive(S, eps, A):
                    ambiguous[i] = True
                else:
                    good = False
        if not good:
            status[i] = 2
            continue
        # K u = F: Cholesky K = L L^T (K passed the test above)
        for a in range(6):
            for b in range(a + 1):
                acc = Ki[a, b]
                for c in range(b):
                    acc -= L[a, c] * L[b, c]
                if a == b:
                    L[a, a] = np.sqrt(acc)
                else:
                    L[a, b] = acc / L[b, b]
        for a in range(6):
            acc = Fi[a]
            for c in range(a):
                acc -= L[a, c] * y[c]
            y[a] = acc / L[a, a]
        for a in range(5, -1, -1):
            acc = y[a]
            for c in range(a + 1, 6):
                acc -= L[c, a] * u[i, c]
            u[i, a] = acc / L[a, a]
        for a in range(6):
            for b in range(6):
                K[i, a, b] = Ki[a, b]
        if not reactions:
            continue
        j0 = 0
        for l in range(nl):
            # w = P u: the limb's platform joint motion in its frame
            for a in range(6):
                acc = 0.0
                for c in range(6):
                    acc += Pa[l, a, c] * u[i, c]
                w[a] = acc
            n_l = jn[l]
            for k in range(n_l):
                q = jrow0[l] + step[l] * i * n_l + k
                for a in range(6):
                    acc = E_tab[q, a, 0] * gl[l, 0] + E_tab[q, a, 1] * gl[l, 1] + E_tab[q, a, 2] * gl[l, 2]
                    for c in range(6):
                        acc += H_tab[q, a, c] * w[c]
                    loc[a] = acc
                for a in range(3):
                    base[a] = R_L[i, l, a, 0] * loc[0] + R_L[i, l, a, 1] * loc[1] + R_L[i, l, a, 2] * loc[2]
                    base[3 + a] = R_L[i, l, a, 0] * loc[3] + R_L[i, l, a, 1] * loc[4] + R_L[i, l, a, 2] * loc[5]
                jk = j0 + k
                for a in range(6):
                    r_base[i, jk, a] = base[a]
                for a in range(3):
                    r_joint[i, jk, a] = (R_spring[i, jk, 0, a] * base[0] + R_spring[i, jk, 1, a] * base[1]
                                         + R_spring[i, jk, 2, a] * base[2])
                    r_joint[i, jk, 3 + a] = (R_spring_rot[i, jk, 0, a] * base[3] + R_spring_rot[i, jk, 1, a] * base[4]
                                             + R_spring_rot[i, jk, 2, a] * base[5])
            j0 += n_l
    return status
