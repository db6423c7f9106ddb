"""The coupled clearance KED problem as compiled kernels (:class:`.integrate.ContactKernel`).

The same model as :class:`.ked.KedContactProblem`'s methods, as plain functions of arrays in the
calling convention of :mod:`.jit`: every matrix, contact parameter and load table of one chunk
is packed into the parameter vector ``p`` (:func:`pack`), whose header gives the sizes and the
offsets. Compiled with numba when it is installed (the ``fast`` extra), so that the implicit
integrator's whole run is compiled code; :func:`kernel_of` returns None without numba (the
integrator then calls the problem's methods).
"""

from __future__ import annotations

import math

import numpy as np

from . import jit

__all__ = ["pack", "kernel_of"]

# header: n, nb, friction, rates, k (table pieces), t0, h, then offsets of
# MiK, MiC, Mi_e, Mi_rot, rot, contact params (10 nb), acc table (4 k n), rate table (4 k nb)
_H = 15


def pack(problem) -> np.ndarray:
    """The parameter vector of ``problem`` (a :class:`.ked.KedContactProblem`)."""
    ct = problem.ct
    n, nb = problem.n, problem.nb
    acc, rates = problem.accel, problem.rates
    if acc is None:
        k, t0, h = 1, 0.0, 1.0
        cacc = np.zeros((4, 1, n))
    else:
        k, t0, h = acc.c.shape[1], acc.t0, acc.h
        cacc = acc.c
    crate = np.zeros((4, k, nb)) if rates is None else rates.c
    cparams = np.concatenate([ct.c_r, ct.half_a, ct.K, ct.chi, ct.expo, ct.mu, ct.v_reg, ct.r_j,
                              ct.vmin[:nb], ct.law.astype(float)])
    parts = [problem.MiK, problem.MiC, problem.Mi_e, problem.Mi_rot, problem.model.rot, cparams,
             cacc, crate]
    offs = []
    o = _H
    for a in parts:
        offs.append(o)
        o += a.size
    head = [n, nb, float(problem.friction_torque), float(rates is not None), k, t0, h] + offs
    return np.concatenate([np.array(head, dtype=float)] + [np.ascontiguousarray(a).ravel()
                                                           for a in parts])


@jit.jit("float64[::1](float64, float64[::1], int64, int64, int64, float64, float64)")
def _table(t, p, off, k, m, t0, h):
    """The cubic spline pieces at p[off:] (4, k, m) at time t."""
    i = int((t - t0) / h)
    if i < 0:
        i = 0
    if i > k - 1:
        i = k - 1
    s = t - (t0 + i * h)
    out = np.empty(m)
    for j in range(m):
        c0 = p[off + (0 * k + i) * m + j]
        c1 = p[off + (1 * k + i) * m + j]
        c2 = p[off + (2 * k + i) * m + j]
        c3 = p[off + (3 * k + i) * m + j]
        out[j] = ((c0 * s + c1) * s + c2) * s + c3
    return out


@jit.jit("float64(float64, float64, int64)")
def _mu_hat(vt, v_reg, law):
    sp = abs(vt) / v_reg
    if law == 0:
        return min(sp, 1.0)
    if law == 2:
        return math.tanh(sp)
    return min(max((sp - 0.1) / 0.9, 0.0), 1.0)


@jit.jit("float64(float64, float64, int64)")
def _mu_slope(vt, v_reg, law):
    sp = abs(vt) / v_reg
    if law == 0:
        return (1.0 if sp < 1.0 else 0.0) / v_reg
    if law == 2:
        th = math.tanh(sp)
        return (1.0 - th * th) / v_reg
    return (1.0 / 0.9 if 0.1 < sp < 1.0 else 0.0) / v_reg


@jit.jit("UniTuple(float64, 3)(float64, float64)")
def _radial(ex, ey):
    """(|e|, n_x, n_y) of an eccentricity; n = (1, 0) at the centre."""
    ecc = math.sqrt(ex * ex + ey * ey)
    if ecc > 0.0:
        return ecc, ex / ecc, ey / ecc
    return ecc, 1.0, 0.0


@jit.jit(jit.PENETRATIONS)
def penetrations(t, y, p, d, dd):
    n, nb = int(p[0]), int(p[1])
    oc = int(p[12])
    for b in range(nb):
        ex, ey, z = y[3 * b], y[3 * b + 1], y[3 * b + 2]
        vx, vy, vz = y[n + 3 * b], y[n + 3 * b + 1], y[n + 3 * b + 2]
        ecc, nx, ny = _radial(ex, ey)
        d[b] = ecc - p[oc + b]
        dd[b] = nx * vx + ny * vy
        s = 1.0 if z >= 0.0 else -1.0
        d[nb + b] = abs(z) - p[oc + nb + b]
        dd[nb + b] = s * vz


@jit.jit("float64(float64, float64, float64, float64, float64, float64, float64)")
def _normal(d, dd, v0, vmin, K, chi, ex):
    if d <= 0.0:
        return 0.0
    f = K * d ** ex * (1.0 + chi * dd / max(v0, vmin))
    return f if f > 0.0 else 0.0


@jit.jit("UniTuple(float64[:, ::1], 3)(float64[::1])")
def _linear(p):
    """(M^-1 K, M^-1 C, M^-1 on the journal offsets) from the parameter vector."""
    n, ne = int(p[0]), 3 * int(p[1])
    oK, oC, oE = int(p[7]), int(p[8]), int(p[9])
    return (p[oK:oK + n * n].reshape((n, n)), p[oC:oC + n * n].reshape((n, n)),
            p[oE:oE + n * ne].reshape((n, ne)))


@jit.jit(jit.RHS)
def rhs(t, y, v0, p, out):
    n, nb = int(p[0]), int(p[1])
    friction, has_rates, k = p[2] > 0.0, p[3] > 0.0, int(p[4])
    t0, h = p[5], p[6]
    oR, orot, oc, oa, orate = int(p[10]), int(p[11]), int(p[12]), int(p[13]), int(p[14])
    ne = 3 * nb
    x = y[:n]
    v = y[n:]
    MiK, MiC, Mie = _linear(p)
    a = _table(t, p, oa, k, n, t0, h) - MiC @ v - MiK @ x
    w = np.zeros(nb)
    if friction:
        rot = p[orot:orot + nb * n].reshape((nb, n))
        w = rot @ v
        if has_rates:
            w += _table(t, p, orate, k, nb, t0, h)
    Q = np.zeros(ne)
    tau = np.zeros(nb)
    for b in range(nb):
        ex, ey, z = x[3 * b], x[3 * b + 1], x[3 * b + 2]
        vx, vy, vz = v[3 * b], v[3 * b + 1], v[3 * b + 2]
        K, chi, expo = p[oc + 2 * nb + b], p[oc + 3 * nb + b], p[oc + 4 * nb + b]
        vmin = p[oc + 8 * nb + b]
        ecc, nx, ny = _radial(ex, ey)
        fr = _normal(ecc - p[oc + b], nx * vx + ny * vy, v0[b], vmin, K, chi, expo)
        ft = 0.0
        if friction and fr > 0.0:
            mu = p[oc + 5 * nb + b]
            if mu > 0.0:
                vt = -ny * vx + nx * vy + p[oc + 7 * nb + b] * w[b]
                sg = 1.0 if vt > 0.0 else (-1.0 if vt < 0.0 else 0.0)
                ft = -mu * _mu_hat(vt, p[oc + 6 * nb + b], int(p[oc + 9 * nb + b])) * fr * sg
        Q[3 * b] = -fr * nx - ft * ny
        Q[3 * b + 1] = -fr * ny + ft * nx
        s = 1.0 if z >= 0.0 else -1.0
        fa = _normal(abs(z) - p[oc + nb + b], s * vz, v0[nb + b], vmin, K, chi, expo)
        Q[3 * b + 2] = -s * fa
        tau[b] = p[oc + 7 * nb + b] * ft
    a += Mie @ Q
    if friction:
        Mir = p[oR:oR + n * nb].reshape((n, nb))
        a += Mir @ tau
    out[:n] = v
    out[n:] = a


@jit.jit(jit.OUTPUTS)
def outputs(t, y, v0, p, out):
    nb = int(p[1])
    oc = int(p[12])
    m = 2 * nb
    d = np.empty(m)
    dd = np.empty(m)
    penetrations(t, y, p, d, dd)
    for i in range(m):
        b = i % nb
        out[i] = _normal(d[i], dd[i], v0[i], p[oc + 8 * nb + b], p[oc + 2 * nb + b],
                         p[oc + 3 * nb + b], p[oc + 4 * nb + b])
        out[m + i] = v0[i]


@jit.jit(jit.JACOBIAN)
def jacobian(t, y, v0, p, J):
    n, nb = int(p[0]), int(p[1])
    friction, has_rates, k = p[2] > 0.0, p[3] > 0.0, int(p[4])
    t0, h = p[5], p[6]
    oR, orot, oc, orate = int(p[10]), int(p[11]), int(p[12]), int(p[14])
    ne = 3 * nb
    x = y[:n]
    v = y[n:]
    MiK, MiC, Mie = _linear(p)
    Mir = p[oR:oR + n * nb].reshape((n, nb))
    rot = p[orot:orot + nb * n].reshape((nb, n))
    J[:, :] = 0.0
    for i in range(n):
        J[i, n + i] = 1.0
    Jx = -MiK.copy()
    Jv = -MiC.copy()
    dKx = np.zeros((ne, ne))
    dKv = np.zeros((ne, ne))
    w = np.zeros(nb)
    if friction:
        w = rot @ v
        if has_rates:
            w += _table(t, p, orate, k, nb, t0, h)
    for b in range(nb):
        i = 3 * b
        ex, ey, z = x[i], x[i + 1], x[i + 2]
        vx, vy, vz = v[i], v[i + 1], v[i + 2]
        K, chi, expo = p[oc + 2 * nb + b], p[oc + 3 * nb + b], p[oc + 4 * nb + b]
        vmin = p[oc + 8 * nb + b]
        ecc, nx, ny = _radial(ex, ey)
        dr = ecc - p[oc + b]
        ddr = nx * vx + ny * vy
        fr = _normal(dr, ddr, v0[b], vmin, K, chi, expo)
        if fr > 0.0:
            vv = max(v0[b], vmin)
            # P = (I - n n^T) / |e|
            p00, p01, p11 = (1.0 - nx * nx) / ecc, -nx * ny / ecc, (1.0 - ny * ny) / ecc
            base = K * expo * dr ** (expo - 1.0) * (1.0 + chi * ddr / vv)
            cd = K * dr ** expo * chi / vv
            dFx = base * nx + cd * (p00 * vx + p01 * vy)
            dFy = base * ny + cd * (p01 * vx + p11 * vy)
            dvx, dvy = cd * nx, cd * ny
            dKx[i, i] = -nx * dFx - fr * p00
            dKx[i, i + 1] = -nx * dFy - fr * p01
            dKx[i + 1, i] = -ny * dFx - fr * p01
            dKx[i + 1, i + 1] = -ny * dFy - fr * p11
            dKv[i, i] = -nx * dvx
            dKv[i, i + 1] = -nx * dvy
            dKv[i + 1, i] = -ny * dvx
            dKv[i + 1, i + 1] = -ny * dvy
            mu = p[oc + 5 * nb + b]
            if friction and mu > 0.0:
                rj, vreg, law = p[oc + 7 * nb + b], p[oc + 6 * nb + b], int(p[oc + 9 * nb + b])
                vt = -ny * vx + nx * vy + rj * w[b]
                sg = 1.0 if vt > 0.0 else (-1.0 if vt < 0.0 else 0.0)
                mh = mu * _mu_hat(vt, vreg, law)
                sl = mu * _mu_slope(vt, vreg, law)
                ft = -mh * fr * sg
                tx, ty = -ny, nx
                # d vt / d e = (vy, -vx) P
                dve_x = vy * p00 - vx * p01
                dve_y = vy * p01 - vx * p11
                dfe_x = -mh * sg * dFx - sl * fr * dve_x
                dfe_y = -mh * sg * dFy - sl * fr * dve_y
                # ft * J90 P: J90 = [[0, -1], [1, 0]]
                dKx[i, i] += ft * (-p01)
                dKx[i, i + 1] += ft * (-p11)
                dKx[i + 1, i] += ft * p00
                dKx[i + 1, i + 1] += ft * p01
                col = Mie[:, i] * tx + Mie[:, i + 1] * ty + Mir[:, b] * rj
                dfv = -sl * fr * rj * rot[b]
                dfv[i] += -mh * sg * dvx - sl * fr * tx
                dfv[i + 1] += -mh * sg * dvy - sl * fr * ty
                for r in range(n):
                    Jx[r, i] += col[r] * dfe_x
                    Jx[r, i + 1] += col[r] * dfe_y
                    for c in range(n):
                        Jv[r, c] += col[r] * dfv[c]
        s = 1.0 if z >= 0.0 else -1.0
        da = abs(z) - p[oc + nb + b]
        fa = _normal(da, s * vz, v0[nb + b], vmin, K, chi, expo)
        if fa > 0.0:
            vv = max(v0[nb + b], vmin)
            dKx[i + 2, i + 2] = -K * expo * da ** (expo - 1.0) * (1.0 + chi * s * vz / vv)
            dKv[i + 2, i + 2] = -K * da ** expo * chi / vv
    Jx[:, :ne] += Mie @ dKx
    Jv[:, :ne] += Mie @ dKv
    J[n:, :n] = Jx
    J[n:, n:] = Jv


def kernel_of(problem):
    """The problem's :class:`.integrate.ContactKernel`, or None without numba."""
    from .integrate import ContactKernel

    if not jit.ENABLED:
        return None
    return ContactKernel(rhs=rhs, penetrations=penetrations, outputs=outputs,
                         n_outputs=4 * problem.nb, params=pack(problem), jacobian=jacobian)
