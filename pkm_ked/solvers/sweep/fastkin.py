"""Loop closure of many poses in the batch-last layout (:mod:`.lanes`).

The same unknowns, residuals, analytic Jacobian and Newton iteration (full steps, halved up
to 6 times for the poses whose residual grew, a pose stopping when converged or stalled) as
:mod:`.batch_kinematics`, with every matrix entry a length-n vector: the residuals and the
Jacobian are written entry by entry (the model's constant frames and axes folded in, the
Jacobian's structural zeros skipped), and the Newton step is an unrolled Gaussian
elimination with a pivot sequence chosen once at the home pose (complete pivoting). A pose
whose pivots fall far below the home ones (ratio < 1e-3) takes the step from
``np.linalg.solve`` instead, so the fixed sequence never costs accuracy.

Supported: chain joints P, R, U and fixed (no variables); closing joints S, U, R; Euler
conventions ZXZ and XYZ. :func:`supported` says whether a robot qualifies;
:func:`.batch_kinematics.solve_batch` uses the generic stacked code otherwise.
"""

from __future__ import annotations

import numpy as np

from . import lanes as L
from .lanes import add, cross, dot, mm, mul, mv, sub

__all__ = ["supported", "FastSpec", "fast_spec", "newton_fast", "evaluate_fast", "dependent_guess_fast"]

PIVOT_RATIO = 1e-3
#: switch for tests and comparisons: False sends every robot down the generic stacked path
ENABLED = True


def supported(spec) -> bool:
    if not ENABLED:
        return False
    if spec.robot.pose_spec.convention not in ("ZXZ", "XYZ"):
        return False
    for ls in spec.limbs:
        for js in ls.joints:
            if js.closing:
                if js.type not in ("S", "U", "R"):
                    return False
            elif js.type not in ("P", "R", "U", "fixed") or (js.type == "fixed" and js.n_vars):
                return False
    return True


def _sc(a):
    return np.sin(a), np.cos(a)


def euler_lanes(conv: str, a0, a1, a2, rate: bool):
    """R (and E if ``rate``) of Euler angles given as lane entries."""
    def sc(a):
        if a.__class__ is float:
            return L.const(np.sin(a)), L.const(np.cos(a))
        return _sc(a)
    s0, c0 = sc(a0)
    s1, c1 = sc(a1)
    s2, c2 = sc(a2)
    if conv == "ZXZ":
        s0c1, c0c1 = mul(s0, c1), mul(c0, c1)
        R = [[sub(mul(c0, c2), mul(s0c1, s2)), sub(_neg(mul(c0, s2)), mul(s0c1, c2)),
              mul(s0, s1)],
             [add(mul(s0, c2), mul(c0c1, s2)), sub(mul(c0c1, c2), mul(s0, s2)), _neg(mul(c0, s1))],
             [mul(s1, s2), mul(s1, c2), c1]]
        E = [[0.0, c0, mul(s0, s1)], [0.0, s0, _neg(mul(c0, s1))], [1.0, 0.0, c1]] if rate else None
    else:  # Rz(a2) Ry(a1) Rx(a0)
        s1s0, s1c0 = mul(s1, s0), mul(s1, c0)
        R = [[mul(c2, c1), sub(mul(c2, s1s0), mul(s2, c0)), add(mul(c2, s1c0), mul(s2, s0))],
             [mul(s2, c1), add(mul(s2, s1s0), mul(c2, c0)), sub(mul(s2, s1c0), mul(c2, s0))],
             [_neg(s1), mul(c1, s0), mul(c1, c0)]]
        E = [[mul(c2, c1), _neg(s2), 0.0], [mul(s2, c1), c2, 0.0], [_neg(s1), 0.0, 1.0]] if rate else None
    return R, E


def _z(a):
    return a.__class__ is float and a == 0.0


def _neg(a):
    if a.__class__ is float:
        return -a if a != 0.0 else 0.0
    return -a


def rod_lanes(axis, s, c):
    """Rotation about the constant unit ``axis`` by an angle with sine s and cosine c:
    a a^T + c (I - a a^T) + s [a]x, constant parts folded."""
    a = np.asarray(axis, float)
    A = np.outer(a, a)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    out = []
    for i in range(3):
        row = []
        for j in range(3):
            e = L.const(A[i, j])
            e = add(e, mul(L.const((1.0 if i == j else 0.0) - A[i, j]), c))
            e = add(e, mul(L.const(K[i, j]), s))
            row.append(e)
        out.append(row)
    return out


class FastSpec:
    """Per robot constants of the fast path (pivot sequence at home, constant frames)."""

    def __init__(self, spec, home_ind, home_x):
        self.spec = spec
        self.conv = spec.robot.pose_spec.convention
        self.limbs = []
        for ls in spec.limbs:
            joints = []
            for js in ls.joints:
                joints.append(dict(type=js.type, closing=js.closing, offset=js.offset, n_vars=js.n_vars,
                                   p_origin=None if js.zero_p else L.cvec(js.p_origin),
                                   R_origin=None if js.identity_R else L.cmat(js.R_origin),
                                   axis=None if js.axis is None else L.cvec(js.axis),
                                   axis2=None if js.axis2 is None else L.cvec(js.axis2),
                                   axis_np=js.axis, axis2_np=js.axis2))
            self.limbs.append(dict(ls=ls, joints=joints, R_mount=L.cmat(ls.R_mount), p_mount=L.cvec(ls.p_mount),
                                   R_po=L.cmat(ls.R_po), p_po=L.cvec(ls.p_po),
                                   E_perp=None if ls.E_perp is None else L.cmat(ls.E_perp)))
        # pivot sequence from the home Jacobian (structural pattern from the lane build)
        F, J, _, _ = evaluate_fast(self, [np.array([v]) for v in home_ind],
                                   [np.array([v]) for v in home_x], True, plan=False)
        n = spec.n_x
        pattern = np.array([[not _z(J[i][j]) for j in range(n)] for i in range(n)])
        J0 = np.array([[float(np.asarray(J[i][j]).reshape(-1)[0]) if pattern[i, j] else 0.0
                        for j in range(n)] for i in range(n)])
        self.seq = L.ge_plan(J0, pattern)
        self.piv_ref = L.pivots_of(J0, self.seq)


_FS: dict = {}


def fast_spec(spec, home_ind, home_x) -> FastSpec:
    key = id(spec)
    hit = _FS.get(key)
    if hit is None or hit[0] is not spec:
        hit = (spec, FastSpec(spec, home_ind, home_x))
        _FS[key] = hit
    return hit[1]


def _limb_fk(lf, q, n):
    """Lane frames of one limb at joint variables q (list of lane entries, limb order)."""
    R = lf["R_mount"]
    p = lf["p_mount"]
    pp, pc, Rp, Rc, Rm = [], [], [], [], []
    for jd in lf["joints"]:
        if jd["p_origin"] is not None:
            p = [add(p[i], v) for i, v in enumerate(mv(R, jd["p_origin"]))]
        if jd["R_origin"] is not None:
            R = mm(R, jd["R_origin"])
        pp.append(p)
        Rp.append(R)
        if jd["closing"]:
            pc.append(p)
            Rc.append(R)
            Rm.append(R)
            break
        o = jd["offset"]
        t = jd["type"]
        if t == "P":
            d = mv(R, jd["axis"])
            qj = q[o]
            p_new = [add(p[i], mul(d[i], qj)) for i in range(3)]
            R_new = R_mid = R
        elif t == "R":
            s, c = _sc(q[o])
            R_new = mm(R, rod_lanes(jd["axis_np"], s, c))
            p_new, R_mid = p, R_new
        elif t == "U":
            s, c = _sc(q[o])
            R_mid = mm(R, rod_lanes(jd["axis_np"], s, c))
            s, c = _sc(q[o + 1])
            R_new = mm(R_mid, rod_lanes(jd["axis2_np"], s, c))
            p_new = p
        else:
            p_new, R_new, R_mid = p, R, R
        pc.append(p_new)
        Rc.append(R_new)
        Rm.append(R_mid)
        R, p = R_new, p_new
    return pp, pc, Rp, Rc, Rm


def evaluate_fast(fs: FastSpec, ind: list, x: list, jac: bool, plan: bool = True):
    """Residuals F (list n_res), Jacobian J (lists n_res x n_x, entries 0.0 where zero) or
    None, the limbs' lane frames and the platform (p, R, c6) at lanes ``ind``, ``x``."""
    spec = fs.spec
    n = x[0].shape[0]
    c6 = [None] * 6
    for k, i in enumerate(spec.ind_index):
        c6[i] = ind[k]
    for k, i in enumerate(spec.dep_index):
        c6[i] = x[k]
    p = c6[:3]
    R, E = euler_lanes(fs.conv, c6[3], c6[4], c6[5], jac)
    F = [None] * spec.n_res
    J = [[0.0] * spec.n_x for _ in range(spec.n_res)] if jac else None
    dep = list(spec.dep_index)
    frames = []
    for lf in fs.limbs:
        ls = lf["ls"]
        q = x[ls.x_offset:ls.x_offset + ls.n_vars]
        fr = _limb_fk(lf, q, n)
        frames.append(fr)
        pp, pc, Rp, Rc, Rm = fr
        R_A = mm(R, lf["R_po"])
        r_arm = mv(R, lf["p_po"])
        p_E, R_E = pp[-1], Rp[-1]
        jd_c = lf["joints"][-1]
        r0, r3 = ls.r_offset, ls.r_offset + 3
        for i in range(3):
            F[r0 + i] = sub(p_E[i], add(p[i], r_arm[i]))
        C = None
        if jd_c["type"] == "U":
            u, w = mv(R_E, jd_c["axis"]), mv(R_A, jd_c["axis2"])
            F[r3] = sub(dot(u, w), float(np.dot(jd_c["axis_np"], jd_c["axis2_np"])))
            C = [cross(u, w)]
        elif jd_c["type"] == "R":
            w = mv(R_A, jd_c["axis"])
            Er = [[dot(R_E[i], lf["E_perp"][j]) for i in range(3)] for j in range(2)]  # R_E e_j
            for j in range(2):
                F[r3 + j] = dot(Er[j], w)
            C = [cross(Er[j], w) for j in range(2)]
        if not jac:
            continue
        # chain-end twists: columns (lin (3), ang (3)) per variable
        T = {}
        for k, jd in enumerate(lf["joints"]):
            if jd["closing"] or jd["n_vars"] == 0:
                continue
            o = jd["offset"]
            if jd["type"] == "P":
                T[o] = (mv(Rp[k], jd["axis"]), [0.0, 0.0, 0.0])
                continue
            if jd["type"] == "R":
                Ws = [mv(Rp[k], jd["axis"])]
            else:
                Ws = [mv(Rp[k], jd["axis"]), mv(Rm[k], jd["axis2"])]
            d = [sub(pc[k][i], p_E[i]) for i in range(3)]
            for m, W in enumerate(Ws):
                T[o + m] = (cross(d, W), W)
        for o, (lin, ang) in T.items():
            col = ls.x_offset + o
            for i in range(3):
                J[r0 + i][col] = lin[i]
            if C is not None:
                for a, Crow in enumerate(C):
                    J[r3 + a][col] = dot(Crow, ang)
        # platform part: position rows [-I, hat(r_arm) E]; orientation rows [0, -C E]
        Ecols = [[E[i][k] for i in range(3)] for k in range(3)]
        for kd, ci in enumerate(dep):
            if ci < 3:
                J[r0 + ci][kd] = -1.0
                continue
            e = Ecols[ci - 3]
            rc = cross(r_arm, e)
            for i in range(3):
                J[r0 + i][kd] = rc[i]
            if C is not None:
                for a, Crow in enumerate(C):
                    J[r3 + a][kd] = _neg(dot(Crow, e))
    return F, J, frames, (p, R, c6)


def _fmax(F):
    f = np.abs(F[0])
    for a in F[1:]:
        f = np.maximum(f, np.abs(a))
    return f


def _take(lst, idx):
    return [a[idx] if a.__class__ is not float else a for a in lst]


def _step(fs, J, F, n):
    """Newton step dx (lanes) solving J dx = F; poses with small pivots use np.linalg.solve."""
    dx, worst = L.ge_solve(J, F, fs.seq, fs.piv_ref)
    dx = [L.full(a, n) for a in dx]
    bad = ~(worst >= PIVOT_RATIO)
    for a in dx:
        bad |= ~np.isfinite(a)
    idx = np.flatnonzero(bad)
    if idx.size:
        Jm = L.stack_mat([[L.full(a, n)[idx] if a.__class__ is not float else np.full(idx.size, a) for a in row]
                          for row in J], idx.size)
        Fm = L.stack_vec([L.full(a, n)[idx] for a in F], idx.size)
        try:
            d = np.linalg.solve(Jm, Fm[..., None])[..., 0]
        except np.linalg.LinAlgError:
            d = np.stack([np.linalg.lstsq(Jm[i], Fm[i], rcond=None)[0] for i in range(idx.size)])
        for k in range(len(dx)):
            dx[k][idx] = d[:, k]
    return dx


def newton_fast(fs: FastSpec, ind: np.ndarray, x: np.ndarray, iters: int, tol: float):
    """Batched Newton (see the module doc) on x (N, n_x) in place; returns (x, max |F|)."""
    N = x.shape[0]
    ind_l = L.lanes_of(ind)
    xl = L.lanes_of(x)
    F, J, _, _ = evaluate_fast(fs, ind_l, xl, True)
    F = [L.full(a, N) for a in F]
    f = _fmax(F)
    active = np.isfinite(f) & (f > tol)
    for _ in range(iters):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        full_set = idx.size == N
        if full_set:
            Ji, Fi, xi, indi = J, F, xl, ind_l
        else:
            Ji = [_take(row, idx) for row in J]
            Fi, xi, indi = _take(F, idx), _take(xl, idx), _take(ind_l, idx)
        dx = _step(fs, Ji, Fi, idx.size)
        step = 1.0
        todo = np.arange(idx.size)
        for _halving in range(7):
            if todo.size == idx.size:
                xt = [a - step * d for a, d in zip(xi, dx)]
                it = indi
            else:
                xt = [a[todo] - step * d[todo] for a, d in zip(xi, dx)]
                it = _take(indi, todo)
            Ft, Jt, _, _ = evaluate_fast(fs, it, xt, True)
            Ft = [L.full(a, todo.size) for a in Ft]
            ft = _fmax(Ft)
            g_rows = idx[todo]
            good = np.isfinite(ft) & (ft < f[g_rows])
            if good.all():
                gsel = slice(None)
                g = g_rows
            else:
                gsel = np.flatnonzero(good)
                g = g_rows[gsel]
            whole = good.all() and g.size == N
            for k in range(len(xl)):
                if whole:
                    xl[k] = xt[k]
                else:
                    xl[k][g] = xt[k][gsel]
            for k in range(len(F)):
                if whole:
                    F[k] = Ft[k]
                else:
                    F[k][g] = Ft[k][gsel]
            for r in range(len(J)):
                for c in range(len(J[r])):
                    a = Jt[r][c]
                    if a.__class__ is float:
                        continue  # structural constant, the same at every pose
                    if whole:
                        J[r][c] = a
                    else:
                        if J[r][c].__class__ is float:
                            J[r][c] = np.full(N, J[r][c])
                        J[r][c][g] = a[gsel]
            f[g] = ft[gsel]
            todo = todo[~good]
            if todo.size == 0:
                break
            step *= 0.5
        active[idx[todo]] = False  # no step reduced the residual: stalled
        active &= f > tol
        # keep the lanes contiguous copies (updated in place above)
    for k in range(x.shape[1]):
        x[:, k] = xl[k]
    return x, f


def dependent_guess_fast(fs: FastSpec, ind: np.ndarray, R_ref: np.ndarray, iters: int = 4) -> np.ndarray:
    """Dependent coordinates (N, n_dep): positions 0; angles bringing the platform
    orientation closest (Frobenius) to ``R_ref`` — a grid of 8 values per dependent angle,
    then ``iters`` Gauss-Newton steps (the vectorized solve.dependent_guess, lane layout)."""
    spec = fs.spec
    N = ind.shape[0]
    out = np.zeros((N, spec.n_dep))
    dep_ang = [k for k, i in enumerate(spec.dep_index) if i >= 3]
    if not dep_ang:
        return out
    cols = [spec.dep_index[k] - 3 for k in dep_ang]
    ang = [0.0, 0.0, 0.0]
    for k, i in enumerate(spec.ind_index):
        if i >= 3:
            ang[i - 3] = np.ascontiguousarray(ind[:, k])
    Rr = L.cmat(R_ref)
    grid = np.stack(np.meshgrid(*[np.arange(8) * (np.pi / 4) - np.pi] * len(cols), indexing="ij"),
                    axis=-1).reshape(-1, len(cols))
    best = None
    best_k = np.zeros(N, dtype=np.intp)
    for g_i, gv in enumerate(grid):
        a = list(ang)
        for c, v in zip(cols, gv):
            a[c] = float(v)
        R, _ = euler_lanes(fs.conv, a[0], a[1], a[2], False)
        cost = 0.0
        for i in range(3):
            for j in range(3):
                d = sub(R[i][j], Rr[i][j])
                cost = add(cost, mul(d, d))
        cost = L.full(cost, N)
        if best is None:
            best = cost
        else:
            better = cost < best
            best = np.where(better, cost, best)
            best_k[better] = g_i
    cur = [L.full(a, N) if not isinstance(a, float) else np.full(N, a) for a in ang]
    for m, c in enumerate(cols):
        cur[c] = grid[best_k, m].astype(float)
    for _ in range(iters):
        R, E = euler_lanes(fs.conv, cur[0], cur[1], cur[2], True)
        r = [[sub(R[i][j], Rr[i][j]) for j in range(3)] for i in range(3)]
        # dR/da_k = hat(E[:, k]) R
        D = []
        for c in cols:
            w = [E[0][c], E[1][c], E[2][c]]
            H = [[0.0, _neg(w[2]), w[1]], [w[2], 0.0, _neg(w[0])], [_neg(w[1]), w[0], 0.0]]
            D.append(mm(H, R))
        k = len(cols)
        JtJ = [[0.0] * k for _ in range(k)]
        Jtr = [0.0] * k
        for a in range(k):
            for b in range(k):
                s = 0.0
                for i in range(3):
                    for j in range(3):
                        s = add(s, mul(D[a][i][j], D[b][i][j]))
                JtJ[a][b] = L.full(s, N)
            s = 0.0
            for i in range(3):
                for j in range(3):
                    s = add(s, mul(D[a][i][j], r[i][j]))
            Jtr[a] = L.full(s, N)
        if k == 1:
            steps = [Jtr[0] / JtJ[0][0]]
        else:
            steps, _ = L.ge_solve(JtJ, Jtr, [(i, i) for i in range(k)])
        for m, c in enumerate(cols):
            cur[c] = cur[c] - steps[m]
    for m, kd in enumerate(dep_ang):
        out[:, kd] = cur[cols[m]]
    return out
