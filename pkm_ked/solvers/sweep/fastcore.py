"""The quasi-static chunk solve in the batch-last (lane) layout, for robots whose limbs are
all pose-invariant and whose loop closure runs on the lane path (:mod:`.fastkin`).

The same quantities as :func:`.core.solve_chunk` — K = sum_l P_l^T K_w,l P_l, the
displacement K u = F_platform - sum_l P_l^T f0_l g_l, every joint's reaction from the
limbs' reaction maps — with every matrix entry a length-n vector (:mod:`.lanes`): the
condensed limb data are constants folded into the products, K is built on its upper
triangle, the displacement is an unrolled symmetric elimination of the 6x6 K, and the
positive-definiteness test (smallest over largest eigenvalue of the diagonally scaled K
above ``tolerances.zero_eigenvalue_rel``) is decided by two LDL^T factorizations
(S - 6 eps I positive definite: passes; S - eps I not: fails; ``eigvalsh`` on the few poses
in between), with the same outcome as the eigenvalue test.
"""

from __future__ import annotations

import numpy as np

from ...kinematics.chain import compile_robot
from ...kinematics.spring_frames import limb_frame_index, spring_rotations
from ...tolerances import tolerances as _tol
from . import fastkin
from . import lanes as L
from .lanes import add, dot, mm, mul, mv, sub

__all__ = ["applicable", "solve_chunk_lanes", "limb_lanes"]


def applicable(plan) -> bool:
    spec = compile_robot(plan.robot)
    if not fastkin.supported(spec):
        return False
    if any(ls.closing.type == "U" for ls in spec.limbs):
        return False
    return all(lp.invariant and lp.condensed is not None for lp in plan.limbs)


def limb_lanes(spec, lane):
    """Per limb: (R_L lanes, B lanes (closing joint centre), (R_spring, R_spring_rot) per
    joint: the translational and rotational springs' frames), mirroring
    :func:`.batch_kinematics._limb_state` (closing joints S and R)."""
    frames_l, p, R = lane
    out = []
    for ls, fr in zip(spec.limbs, frames_l):
        pp, pc, Rp, Rc, Rm = (list(a) for a in fr)
        last = len(ls.joints) - 1
        R_A = mm(R, L.cmat(ls.R_po))
        p_A = [add(p[i], v) for i, v in enumerate(mv(R, L.cvec(ls.p_po)))]
        pc[last], Rc[last], Rm[last] = p_A, R_A, R_A
        k_l = limb_frame_index(ls.limb)
        R_spring = [spring_rotations(jsk.joint, Rp[k], Rc[k], Rm[k], Rc[k_l])
                    for k, jsk in enumerate(ls.joints)]
        out.append((Rc[k_l], p_A, R_spring))
    return out


def _interface(R_L, d):
    """P (6x6 lanes) = blockdiag(R_L, R_L)^T [[I, -hat(d)], [0, I]]."""
    Rt = [[R_L[j][i] for j in range(3)] for i in range(3)]
    Hd = [[0.0, L._neg(d[2]), d[1]], [d[2], 0.0, L._neg(d[0])], [L._neg(d[1]), d[0], 0.0]]
    RH = mm(Rt, Hd)
    P = [[0.0] * 6 for _ in range(6)]
    for i in range(3):
        for j in range(3):
            P[i][j] = Rt[i][j]
            P[i][3 + j] = L._neg(RH[i][j])
            P[3 + i][3 + j] = Rt[i][j]
    return P


def _ldl_min_pivot(S, tau):
    """Smallest pivot of the LDL^T elimination of S - tau I (lane 6x6, symmetric; lower
    triangle used); NaN propagates."""
    n = len(S)
    A = [[S[i][j] for j in range(i + 1)] for i in range(n)]
    for i in range(n):
        A[i][i] = A[i][i] - tau
    mn = None
    for k in range(n):
        p = A[k][k]
        mn = p if mn is None else np.minimum(mn, p)
        ip = 1.0 / p
        col = [A[i][k] for i in range(k + 1, n)]
        for a, i in enumerate(range(k + 1, n)):
            lik = mul(col[a], ip)
            for j in range(k + 1, i + 1):
                A[i][j] = sub(A[i][j], mul(lik, col[j - k - 1]))
    return mn


def _sym_solve(K, F):
    """K u = F for a symmetric positive definite lane matrix (elimination, diagonal pivots)."""
    n = len(K)
    A = [[K[i][j] for j in range(n)] for i in range(n)]
    b = list(F)
    for k in range(n):
        ip = 1.0 / A[k][k]
        A[k][k] = ip
        for i in range(k + 1, n):
            lik = mul(A[i][k], ip)
            for j in range(k + 1, n):
                A[i][j] = sub(A[i][j], mul(lik, A[k][j]))
            b[i] = sub(b[i], mul(lik, b[k]))
    u = [0.0] * n
    for k in range(n - 1, -1, -1):
        s = b[k]
        for j in range(k + 1, n):
            s = sub(s, mul(A[k][j], u[j]))
        u[k] = mul(s, A[k][k])
    return u


def _spd_lanes(K, N):
    """The outcome of :func:`.core._spd_ok` per pose (see the module doc)."""
    eps = _tol.zero_eigenvalue_rel
    d = [L.full(K[i][i], N) for i in range(6)]
    good = np.ones(N, bool)
    for i in range(6):
        good &= d[i] > 0
        for j in range(6):
            good &= np.isfinite(K[i][j])
    s = [1.0 / np.sqrt(np.where(di > 0, di, 1.0)) for di in d]
    S = [[np.where(np.isfinite(K[i][j]), K[i][j], 0.0) * (s[i] * s[j]) for j in range(6)] for i in range(6)]
    sure = _ldl_min_pivot(S, 6.0 * eps) > 0
    fail = _ldl_min_pivot(S, eps) <= 0
    ok = good & sure
    amb = np.flatnonzero(good & ~sure & ~fail)
    if amb.size:
        Sm = L.stack_mat([[a[amb] for a in row] for row in S], amb.size)
        w = np.linalg.eigvalsh(Sm)
        ok[amb] = w[:, 0] > eps * np.maximum(w[:, -1], 1e-300)
    return ok


def solve_chunk_lanes(plan, ind: np.ndarray) -> dict:
    from .batch_kinematics import solve_batch
    from .core import STATUS, _frequencies, _platform_load_mass, base_outputs
    from .limits import mark_joint_limits

    robot = plan.robot
    bp = solve_batch(robot, ind, lanes=True)
    N = bp.n
    status = np.where(bp.reached, 0, 1).astype(np.int8)
    status[(status == 0) & ~(bp.rcond >= _tol.singular_rcond)] = 2
    limit_joint = mark_joint_limits(plan, bp, status, bp.messages, STATUS.index("joint_limit"))
    g = plan.gravity
    gc = L.cvec(g)
    F_p, M_p = _platform_load_mass(robot, bp, g)
    p_ref = L.lanes_of(bp.p_ref)
    geo = limb_lanes(bp.spec, bp.lanes)
    out = base_outputs(bp, status, limit_joint)
    with np.errstate(all="ignore"):
        K = [[0.0] * 6 for _ in range(6)]
        F = L.lanes_of(F_p)
        Ps, gls = [], []
        for lp, (R_L, B, _) in zip(plan.limbs, geo):
            c = lp.condensed
            P = _interface(R_L, [sub(B[i], p_ref[i]) for i in range(3)])
            KP = mm(L.cmat(c.K_w), P)
            for i in range(6):
                Pi = [P[k][i] for k in range(6)]
                for j in range(i, 6):
                    K[i][j] = add(K[i][j], dot(Pi, [KP[k][j] for k in range(6)]))
            g_l = L.mtv(R_L, gc)
            v = mv(L.cmat(c.f0), g_l)
            for i in range(6):
                F[i] = sub(F[i], dot([P[k][i] for k in range(6)], v))
            Ps.append(P)
            gls.append(g_l)
        for i in range(6):
            for j in range(i):
                K[i][j] = K[j][i]
        K = [[L.full(a, N) for a in row] for row in K]
        ok = status == 0
        spd = _spd_lanes(K, N)
        status[ok & ~spd] = 2
        ok = status == 0
        bad = ~ok
        u = _sym_solve(K, F)
        if "displacement" in plan.outputs:
            U = L.stack_vec([L.full(a, N) for a in u], N)
            U[bad] = np.nan
            out["displacement"] = U
        if "stiffness" in plan.outputs:
            Km = L.stack_mat(K, N)
            Km[bad] = np.nan
            out["stiffness"] = Km
        if "reactions" in plan.outputs:
            nj = len(plan.joint_keys)
            rb = np.empty((N, nj, 6))
            rj = np.empty((N, nj, 6))
            j0 = 0
            for lp, (R_L, B, R_sp), P, g_l in zip(plan.limbs, geo, Ps, gls):
                c = lp.condensed
                w = mv(P, u)
                for k in range(c.H.shape[0]):
                    loc = [add(dot(L.cvec(c.H[k, i]), w), dot(L.cvec(c.E[k, i]), g_l)) for i in range(6)]
                    base = mv(R_L, loc[:3]) + mv(R_L, loc[3:])
                    Rs, Rs_rot = R_sp[k]
                    joint = L.mtv(Rs, base[:3]) + L.mtv(Rs_rot, base[3:])
                    for i in range(6):
                        rb[:, j0 + k, i] = base[i]
                        rj[:, j0 + k, i] = joint[i]
                j0 += c.H.shape[0]
            rb[bad] = np.nan
            rj[bad] = np.nan
            out["reaction_base"] = rb
            out["reaction_joint"] = rj
    if "frequencies" in plan.outputs:
        rows = np.flatnonzero(ok)
        Kst = L.stack_mat(K, N)
        Pst = [L.stack_mat([[L.full(a, N) for a in row] for row in P], N) for P in Ps]
        cond = [{n: np.broadcast_to(getattr(lp.condensed, n), (N,) + getattr(lp.condensed, n).shape)
                 for n in ("M_bb", "omega2", "M_eb")} for lp in plan.limbs]
        f = np.full((N, plan.n_modes), np.nan)
        f[rows] = _frequencies(plan, Kst, M_p, Pst, cond, rows)
        out["frequencies"] = f
    return out
