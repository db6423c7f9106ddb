"""KED with clearance bearings: ``pk.simulate(..., clearance=True | {name: {radial, axial}})``.

The robot's elastic motion along a trajectory (the KED model of :mod:`pkm_ked.dynamics.simulate`)
with every bearing of the robot file free inside its clearance:

    M x'' + C x' + K x = f(t) + Q_c(x, x'),

x the Craig-Bampton coordinates of :mod:`.ked_model` (the bearings' journal offsets, physical,
and the low modes of the robot with its clearances closed), f(t) the weights, the serial
chain's (or a given) wrench and the inertia of the rigid motion projected on them, Q_c the
bearings' contact forces: per bearing, the radial contact in its plane (penetration
|e_xy| - c_r) and the axial one (|z| - c_a / 2, c_a the total axial play), each with the normal
law of the bearing (Lankarani-Nikravesh, Hunt-Crossley or Flores; the pin-in-hole K for both)
and, radially, the regularized Coulomb friction of its slip: the tangential relative velocity
plus r_j times the relative rotation rate about the axis (rigid joint rate from the
kinematics plus the elastic one). The axial faces are frictionless. Integrated by
:func:`pkm_ked.clearance.integrate` (the implicit trapezoidal Newton scheme with onset
location, or DOP853 with events) in chunks of at most ``CHUNK`` output steps, the loads
tabulated at the output step and interpolated by cubic splines.

Initial state ``"static"``: the static equilibrium with clearance at t = 0 (Newton from the
rigid joints' reactions: each journal pushed against its ring by the joint's load), at rest;
``"centred"``: every journal centred, the structure in its clearance-free static deflection,
at rest (the journals then fall into contact). The matrices are refreshed at the knots of
the clearance-free KED (same tolerance); at a knot the interior's quasi-static part is the new
model's and its dynamic remainder is projected, the journal offsets carry over.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import ModelError, SolverError
from .integrate import RunStats, integrate
from .ked_model import CBModel, build_model, joint_bearings

__all__ = ["bearing_names", "resolve_clearance", "ClearanceOptions", "KedContactProblem",
           "static_state", "simulate_clearance", "problem_at", "CHUNK"]

CHUNK = 500  # output steps per integration chunk (loads tabulated per chunk)


def _bearings_of(robot):
    from .robot_bearings import robot_bearings

    src = robot.file if robot.file else robot.text
    if not src:
        raise ModelError("the robot has no file or text to read its clearances from",
                         expected="a robot loaded with pk.load_robot", got="neither")
    return robot_bearings(src)


def bearing_names(robot) -> tuple[str, ...]:
    """The names of the robot's bearings with clearance, ``limb.joint.axis_key`` (e.g.
    ``leg1.U.axis2``, ``leg1.S.axis3``), in file order (limb by limb, a pattern's copies
    each): the keys of the ``clearance`` mapping of :func:`pk.simulate` and the order of
    its ``bearing`` dimension."""
    return tuple(b.key for b in _bearings_of(robot))


@dataclass(frozen=True)
class ClearanceOptions:
    """Settings of the coupled run (``pk.simulate(..., clearance_options={...})``).

    ``method``: "implicit" | "explicit"; ``rtol``; ``atol`` (m) on the journal offsets (the
    modal coordinates get the same platform displacement, velocities ``atol`` times
    ``atol_rate`` 1/s); ``h_max`` (s, default the output step); ``cutoff_hz``: interior modes
    kept; ``initial``: "static" | "centred"; ``v_impact_min`` (m/s): floor of the onset
    velocity of the normal laws' damping, also the onset velocity of a contact closed from the
    start (1e-2 m/s: a journal in static contact had no impact to define it; 1e-4 m/s gives a
    preloaded journal 24 times its critical damping and costs four times the steps);
    ``onset_tolerance`` (m); ``stiffness_scale``: multiplies every contact stiffness K;
    ``cross_mass`` (kg, None: :func:`.ked_model.default_cross_mass`); ``friction``: False
    drops the friction of every bearing; ``restitution``: replaces every bearing's."""

    method: str = "implicit"
    rtol: float = 1e-5
    atol: float = 1e-9
    atol_rate: float = 1e3
    h_max: float | None = None
    cutoff_hz: float = 1000.0
    initial: str = "static"
    v_impact_min: float = 1e-2
    onset_tolerance: float = 2e-8
    stiffness_scale: float = 1.0
    cross_mass: float | None = None
    friction: bool = True
    restitution: float | None = None

    @classmethod
    def of(cls, value) -> "ClearanceOptions":
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if not isinstance(value, Mapping):
            raise ModelError("clearance_options must be a mapping", expected="{option: value}",
                             got=type(value).__name__)
        names = set(cls.__dataclass_fields__)
        bad = [k for k in value if k not in names]
        if bad:
            raise ModelError(f"unknown clearance option {bad[0]!r}", expected=", ".join(sorted(names)),
                             got=repr(bad[0]))
        opt = cls(**dict(value))
        if opt.method not in ("implicit", "explicit"):
            raise ModelError("unknown clearance integration method", expected="implicit or explicit",
                             got=repr(opt.method))
        if opt.initial not in ("static", "centred"):
            raise ModelError("unknown initial state with clearance", expected="static or centred",
                             got=repr(opt.initial))
        for k in ("rtol", "atol", "atol_rate", "cutoff_hz", "v_impact_min", "onset_tolerance",
                  "stiffness_scale"):
            v = getattr(opt, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ModelError(f"clearance option {k} must be positive", expected=f"{k} > 0",
                                 got=repr(v))
        return opt


@dataclass(frozen=True)
class _Resolved:
    """The bearings of a run: names, their contact models (:class:`.bearing.Bearing`) and
    axial plays (m)."""

    names: tuple[str, ...]
    bearings: tuple
    axial: np.ndarray


def _length(value, name, what):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"clearance of bearing {name!r}: the {what} clearance is not a number",
                         path=f"clearance.{name}.{what}", expected="a length in m (>= 0)",
                         got=repr(value)) from None
    if not math.isfinite(v) or v < 0.0:
        raise ModelError(f"clearance of bearing {name!r}: negative or non-finite {what} "
                         "clearance", path=f"clearance.{name}.{what}",
                         expected="a length in m, >= 0", got=repr(value))
    return v


def resolve_clearance(robot, clearance, *, stiffness_scale: float = 1.0,
                      v_impact_min: float = 1e-4, friction: bool = True,
                      restitution: float | None = None) -> _Resolved:
    """The bearings' contact models: ``clearance`` True (the file's values, the mean of a
    statistical one) or a mapping {bearing name: {"radial": m, "axial": m}} overriding some
    of them (either key may be left out). ModelError names an unknown bearing, an unknown key,
    a negative clearance or a radial clearance not below the bearing radius."""
    from .bearing import Bearing

    found = _bearings_of(robot)
    if not found:
        raise ModelError("the robot file declares no bearing with clearance",
                         file=robot.file, expected="a clearance block on an R, U or composite "
                         "S joint (docs/robot_file.md)", got="none")
    names = tuple(b.key for b in found)
    over: dict = {}
    if clearance is not True:
        if not isinstance(clearance, Mapping):
            raise ModelError("clearance must be True or a mapping {bearing name: {radial, axial}}",
                             expected="True, False or {name: {'radial': m, 'axial': m}}",
                             got=type(clearance).__name__)
        for name, val in clearance.items():
            if name not in names:
                raise ModelError(f"unknown bearing {name!r} in the clearance mapping",
                                 path=f"clearance.{name}", expected="one of " + ", ".join(names),
                                 got=repr(name), hint="pkm_ked.clearance.bearing_names(robot) "
                                 "lists them")
            if not isinstance(val, Mapping) or any(k not in ("radial", "axial") for k in val):
                raise ModelError(f"clearance of bearing {name!r} must be a mapping with radial "
                                 "and/or axial", path=f"clearance.{name}",
                                 expected="{'radial': m, 'axial': m}", got=repr(val))
            over[name] = {k: _length(v, name, k) for k, v in val.items()}
    out, axial = [], []
    for rb in found:
        o = over.get(rb.key, {})
        s = rb.spec
        b0 = rb.bearing()
        radial = o.get("radial", b0.radial_clearance)
        if radial >= s.bearing_radius:
            raise ModelError(f"clearance of bearing {rb.key!r}: the radial clearance must be "
                             "smaller than the bearing radius", path=f"clearance.{rb.key}.radial",
                             expected=f"radial < {s.bearing_radius:g} m", got=f"{radial:g} m")
        b = Bearing(radius_bearing=s.bearing_radius, radius_journal=s.bearing_radius - radial,
                    E_bearing=b0.E_bearing, nu_bearing=b0.nu_bearing, E_journal=b0.E_journal,
                    nu_journal=b0.nu_journal, restitution=b0.restitution if restitution is None else restitution,
                    friction=b0.friction if friction else 0.0, law=b0.law,
                    friction_law=b0.friction_law, v_reg=b0.v_reg, v_impact_min=v_impact_min,
                    stiffness=None if stiffness_scale == 1.0 else stiffness_scale * b0.K)
        out.append(b)
        axial.append(o.get("axial", b0.axial_play or 0.0))
    return _Resolved(names=names, bearings=tuple(out), axial=np.array(axial, dtype=float))


_FRICTION_CODE = {"linear": 0, "ambrosio": 1, "tanh": 2}


class _Contacts:
    """The bearings' parameters as arrays, and their forces on the journal offsets."""

    def __init__(self, res: _Resolved):
        bs = res.bearings
        self.n_b = len(bs)
        f = lambda k: np.array([getattr(b, k) for b in bs], dtype=float)  # noqa: E731
        self.c_r = f("radial_clearance")
        self.half_a = 0.5 * res.axial
        self.K = f("K")
        self.chi = f("chi")
        self.expo = f("exponent")
        self.mu = f("friction")
        self.v_reg = f("v_reg")
        self.r_j = f("radius_journal")
        self.vmin = np.concatenate([f("v_impact_min")] * 2)
        self.K2 = np.concatenate([self.K, self.K])
        self.chi2 = np.concatenate([self.chi, self.chi])
        self.ex2 = np.concatenate([self.expo, self.expo])
        self.law = np.array([_FRICTION_CODE[b.friction_law] for b in bs])
        self.any_friction = bool(np.any(self.mu > 0.0))

    def penetrations(self, E, Ed):
        """δ (2 n_b,) and δ̇ (2 n_b,): radial then axial (m, m/s)."""
        ecc = np.hypot(E[:, 0], E[:, 1])
        safe = np.where(ecc > 0.0, ecc, 1.0)
        nx = np.where(ecc > 0.0, E[:, 0] / safe, 1.0)
        ny = np.where(ecc > 0.0, E[:, 1] / safe, 0.0)
        s = np.where(E[:, 2] >= 0.0, 1.0, -1.0)
        d = np.concatenate([ecc - self.c_r, np.abs(E[:, 2]) - self.half_a])
        dd = np.concatenate([nx * Ed[:, 0] + ny * Ed[:, 1], s * Ed[:, 2]])
        return d, dd, nx, ny, s

    def normal(self, d, dd, v0):
        """F_N (2 n_b,) of the normal laws (N, >= 0)."""
        dp = np.maximum(d, 0.0)
        fn = self.K2 * dp ** self.ex2 * (1.0 + self.chi2 * dd / np.maximum(v0, self.vmin))
        return np.maximum(fn, 0.0)

    def forces(self, E, Ed, w_rel, v0):
        """(Q (n_b, 3) force on each journal in its bearing frame (N), friction force along
        the tangent (n_b,) (N), F_N (2 n_b,))."""
        d, dd, nx, ny, s = self.penetrations(E, Ed)
        fn = self.normal(d, dd, v0)
        nb = self.n_b
        fr, fa = fn[:nb], fn[nb:]
        ft = np.zeros(nb)
        if self.any_friction:
            vt = -ny * Ed[:, 0] + nx * Ed[:, 1] + self.r_j * w_rel
            sp = np.abs(vt) / self.v_reg
            mu = np.where(self.law == 0, np.minimum(sp, 1.0),
                          np.where(self.law == 2, np.tanh(sp),
                                   np.clip((sp - 0.1) / 0.9, 0.0, 1.0))) * self.mu
            ft = -mu * fr * np.sign(vt)
        Q = np.empty((nb, 3))
        Q[:, 0] = -fr * nx - ft * ny
        Q[:, 1] = -fr * ny + ft * nx
        Q[:, 2] = -s * fa
        return Q, ft, fn

    def energy(self, E):
        """Elastic energy stored in the contacts (J): K δ^(n+1) / (n+1) per closed contact."""
        d, _, _, _, _ = self.penetrations(E, np.zeros_like(E))
        dp = np.maximum(d, 0.0)
        return float(np.sum(self.K2 * dp ** (self.ex2 + 1.0) / (self.ex2 + 1.0)))


class _Table:
    """Cubic-spline pieces of time series on a grid (evaluated by Horner, no scipy call)."""

    def __init__(self, t, values):
        from scipy.interpolate import CubicSpline

        cs = CubicSpline(t, values, axis=0)
        self.x, self.c = cs.x, cs.c          # (k+1,), (4, k, n)
        self.h = float(t[1] - t[0])
        self.t0 = float(t[0])
        self.last = self.x.size - 2

    def __call__(self, t):
        i = min(max(int((t - self.t0) / self.h), 0), self.last)
        s = t - self.x[i]
        c = self.c
        return ((c[0, i] * s + c[1, i]) * s + c[2, i]) * s + c[3, i]


class KedContactProblem:
    """The coupled model on one chunk, as :class:`pkm_ked.clearance.integrate.ContactProblem`.

    State y = [x (n), x' (n)]; contacts: the bearings' radial contacts, then their axial ones.
    ``accel_table(t)`` gives M^-1 f(t) (n,) and ``rate_table(t)`` the rigid relative rotation
    rate about each bearing axis (n_b,) rad/s (None: zero)."""

    def __init__(self, model: CBModel, contacts: _Contacts, accel_table, rate_table, opt):
        self.model, self.ct = model, contacts
        n, nb = model.n, model.n_b
        self.n, self.ne, self.nb = n, 3 * nb, nb
        Minv = np.linalg.inv(model.M)
        self.MiK, self.MiC = Minv @ model.K, Minv @ model.C
        self.Mi_e = np.ascontiguousarray(Minv[:, :3 * nb])
        self.Mi_rot = Minv @ model.rot.T        # (n, n_b): friction moments about the axes
        self.accel, self.rates = accel_table, rate_table
        self.n_contacts = 2 * nb
        # tolerances: journal offsets atol m; modal coordinates the same platform motion
        plat = np.abs(model.Phi[:3]).max(axis=0) if model.Phi.shape[1] else np.zeros(0)
        ax = np.concatenate([np.full(3 * nb, opt.atol),
                             opt.atol / np.maximum(plat, 1e-12)])
        self.atol = np.concatenate([ax, ax * opt.atol_rate])
        self.onset_tolerance = np.full(2 * nb, opt.onset_tolerance)
        self.v_impact_min = contacts.vmin.copy()
        self.friction_torque = contacts.any_friction
        try:  # the compiled kernels need the integrator's kernel protocol and numba
            from .ked_kernel import kernel_of
        except ImportError:
            kernel_of = None
        self.kernel = None if kernel_of is None else kernel_of(self)

    def _w_rel(self, t, x_dot):
        w = self.model.rot @ x_dot
        if self.rates is not None:
            w = w + self.rates(t)
        return w

    def rhs(self, t, y, v0):
        n, ne = self.n, self.ne
        x, v = y[:n], y[n:]
        E = x[:ne].reshape(-1, 3)
        Ed = v[:ne].reshape(-1, 3)
        Q, ft, _ = self.ct.forces(E, Ed, self._w_rel(t, v) if self.friction_torque else 0.0, v0)
        a = self.Mi_e @ Q.ravel() - self.MiC @ v - self.MiK @ x
        if self.accel is not None:
            a += self.accel(t)
        if self.friction_torque:
            a += self.Mi_rot @ (self.ct.r_j * ft)  # the friction moment on the journal side
        return np.concatenate([v, a])

    def jacobian(self, t, y, v0):
        """∂y'/∂y (2n, 2n), analytic: the linear part, each closed contact's normal force
        (stiffness, damping and the turning of its normal) and the friction force (through
        F_N, the slip's slope in the regularization zone and the turning tangent)."""
        n, ne, nb = self.n, self.ne, self.nb
        ct = self.ct
        x, v = y[:n], y[n:]
        E = x[:ne].reshape(-1, 3)
        Ed = v[:ne].reshape(-1, 3)
        d, dd, nx, ny, s = ct.penetrations(E, Ed)
        fn = ct.normal(d, dd, v0)
        vv = np.maximum(v0, ct.vmin)
        Jx = -self.MiK.copy()
        Jv = -self.MiC.copy()
        dKx = np.zeros((ne, ne))   # ∂Q/∂e per bearing block
        dKv = np.zeros((ne, ne))   # ∂Q/∂e'
        J90 = np.array([[0.0, -1.0], [1.0, 0.0]])
        if self.friction_torque:
            w = self._w_rel(t, v)
            vt = -ny * Ed[:, 0] + nx * Ed[:, 1] + ct.r_j * w
            sp = np.abs(vt) / ct.v_reg
            mu_hat = ct.mu * np.where(ct.law == 0, np.minimum(sp, 1.0), np.where(
                ct.law == 2, np.tanh(sp), np.clip((sp - 0.1) / 0.9, 0.0, 1.0)))
            slope = ct.mu * np.where(ct.law == 0, (sp < 1.0) * 1.0, np.where(
                ct.law == 2, 1.0 - np.tanh(sp) ** 2, ((sp > 0.1) & (sp < 1.0)) / 0.9)) / ct.v_reg
        for b in range(nb):
            i = 3 * b
            if fn[b] > 0.0:
                dr = d[b]
                K, ch, ex = ct.K[b], ct.chi[b], ct.expo[b]
                nvec = np.array([nx[b], ny[b]])
                P = (np.eye(2) - np.outer(nvec, nvec)) / (dr + ct.c_r[b])
                dF_de = K * ex * dr ** (ex - 1.0) * (1.0 + ch * dd[b] / vv[b]) * nvec \
                    + K * dr ** ex * ch / vv[b] * (P @ Ed[b, :2])
                dF_dv = K * dr ** ex * ch / vv[b] * nvec
                dKx[i:i + 2, i:i + 2] = -np.outer(nvec, dF_de) - fn[b] * P
                dKv[i:i + 2, i:i + 2] = -np.outer(nvec, dF_dv)
                if self.friction_torque and ct.mu[b] > 0.0:
                    sg = np.sign(vt[b])
                    ft = -mu_hat[b] * fn[b] * sg
                    tvec = J90 @ nvec
                    dvt_de = np.array([Ed[b, 1], -Ed[b, 0]]) @ P
                    dft_de = -mu_hat[b] * sg * dF_de - slope[b] * fn[b] * dvt_de
                    dft_dv = np.zeros(n)
                    dft_dv[i:i + 2] = -mu_hat[b] * sg * dF_dv - slope[b] * fn[b] * tvec
                    dft_dv -= slope[b] * fn[b] * ct.r_j[b] * self.model.rot[b]
                    dKx[i:i + 2, i:i + 2] += ft * (J90 @ P)
                    col = self.Mi_e[:, i:i + 2] @ tvec + self.Mi_rot[:, b] * ct.r_j[b]
                    Jx[:, i:i + 2] += np.outer(col, dft_de)
                    Jv += np.outer(col, dft_dv)
            ba = nb + b
            if fn[ba] > 0.0:
                da = d[ba]
                K, ch, ex = ct.K[b], ct.chi[b], ct.expo[b]
                dKx[i + 2, i + 2] = -K * ex * da ** (ex - 1.0) * (1.0 + ch * dd[ba] / vv[ba])
                dKv[i + 2, i + 2] = -K * da ** ex * ch / vv[ba]
        Jx[:, :ne] += self.Mi_e @ dKx
        Jv[:, :ne] += self.Mi_e @ dKv
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        J[n:, :n] = Jx
        J[n:, n:] = Jv
        return J

    def penetrations(self, t, y):
        n, ne = self.n, self.ne
        d, dd, _, _, _ = self.ct.penetrations(y[:ne].reshape(-1, 3), y[n:n + ne].reshape(-1, 3))
        return d, dd

    def outputs(self, t, y, v0):
        n, ne = self.n, self.ne
        d, dd, _, _, _ = self.ct.penetrations(y[:ne].reshape(-1, 3), y[n:n + ne].reshape(-1, 3))
        return tuple(self.ct.normal(d, dd, v0)) + tuple(v0)

    def energy(self, y) -> float:
        """Kinetic + elastic (structure and contacts) energy of a state (J)."""
        n = self.n
        x, v = y[:n], y[n:]
        m = self.model
        return float(0.5 * v @ m.M @ v + 0.5 * x @ m.K @ x
                     + self.ct.energy(x[:self.ne].reshape(-1, 3)))


def static_state(model: CBModel, contacts: _Contacts, f, *, max_iter: int = 200):
    """Static equilibrium K x = f + Q_c(x) at rest (x (n,)); f the generalized load (n,).

    The interior is decoupled from the journal offsets in K (Craig-Bampton): q = f_q / omega^2.
    The journal offsets minimize the potential energy 1/2 e^T K_ee e + sum K delta^(n+1)/(n+1)
    - f_e^T e, which is convex (|e| is convex, the Hertz energy convex and increasing in it):
    Newton steps with the exact Hessian, a step bound of the largest clearance and an Armijo
    line search, from the rigid joints' loads (each journal pushed along the load it carries,
    by its clearance plus the Hertz penetration). A journal without load in a direction stays
    centred in it (friction does not act at rest)."""
    nb, ne = model.n_b, 3 * model.n_b
    x = np.zeros(model.n)
    x[ne:] = f[ne:] / model.omega ** 2
    fe = f[:ne] - model.K[:ne, ne:] @ x[ne:]
    Kee = 0.5 * (model.K[:ne, :ne] + model.K[:ne, :ne].T)
    c_r, ha, K, ex = contacts.c_r, contacts.half_a, contacts.K, contacts.expo
    scale = max(float(np.abs(fe).max()), 1e-30)
    cap = 2.0 * max(float(c_r.max()), float(ha.max()), 1e-9)

    def parts(e):
        """(potential, gradient, Hessian) of the contacts and the structure."""
        E = e.reshape(nb, 3)
        ecc = np.hypot(E[:, 0], E[:, 1])
        dr = np.maximum(ecc - c_r, 0.0)
        da = np.maximum(np.abs(E[:, 2]) - ha, 0.0)
        pot = float(np.sum(K * (dr ** (ex + 1) + da ** (ex + 1)) / (ex + 1)))
        g = np.zeros((nb, 3))
        H = np.zeros((nb, 3, 3))
        on = dr > 0.0
        n = np.zeros((nb, 2))
        n[on] = E[on, :2] / ecc[on, None]
        fr = K * dr ** ex
        kr = K * ex * dr ** (ex - 1.0) * on
        g[:, :2] = fr[:, None] * n
        tt = np.stack([-n[:, 1], n[:, 0]], axis=1)
        geo = np.where(on, fr / np.where(on, ecc, 1.0), 0.0)
        H[:, :2, :2] = (kr[:, None, None] * n[:, :, None] * n[:, None, :]
                        + geo[:, None, None] * tt[:, :, None] * tt[:, None, :])
        s = np.sign(E[:, 2])
        g[:, 2] = K * da ** ex * s
        H[:, 2, 2] = K * ex * da ** (ex - 1.0) * (da > 0.0)
        Hf = np.zeros((ne, ne))
        for i in range(nb):
            Hf[3 * i:3 * i + 3, 3 * i:3 * i + 3] = H[i]
        Pi = 0.5 * e @ Kee @ e + pot - fe @ e
        return Pi, Kee @ e + g.ravel() - fe, Kee + Hf

    # start: every journal pushed along the load it carries
    Fe = fe.reshape(nb, 3)
    E = np.zeros((nb, 3))
    fr = np.hypot(Fe[:, 0], Fe[:, 1])
    on = fr > 1e-9 * scale
    r0 = c_r[on] + (fr[on] / K[on]) ** (1.0 / ex[on])
    E[on, :2] = Fe[on, :2] / fr[on, None] * r0[:, None]
    fa = np.abs(Fe[:, 2])
    la = fa > 1e-9 * scale
    E[la, 2] = np.sign(Fe[la, 2]) * (ha[la] + (fa[la] / K[la]) ** (1.0 / ex[la]))
    e = E.ravel()
    Pi, g, H = parts(e)
    reg = 1e-12 * max(float(np.abs(np.diag(H)).max()), 1.0)
    for _ in range(max_iter):
        if np.abs(g).max() <= 1e-9 * scale:
            break
        step = np.linalg.solve(H + reg * np.eye(ne), -g)
        big = np.abs(step).max()
        if big > cap:
            step *= cap / big
        lam, slope = 1.0, float(g @ step)
        while True:
            Pn, gn, Hn = parts(e + lam * step)
            if Pn <= Pi + 1e-4 * lam * slope or lam < 1e-10:
                break
            lam *= 0.5
        if lam < 1e-10:
            break  # no descent left: round-off (the structural terms are ~1e9 N/m x offsets)
        e, Pi, g, H = e + lam * step, Pn, gn, Hn
    if not np.abs(g).max() <= 1e-6 * scale:
        raise SolverError("no static equilibrium with clearance found at t = 0 (force residual "
                          f"{np.abs(g).max():.3g} N of {scale:.3g} N); pass "
                          "clearance_options={'initial': 'centred'}")
    x[:ne] = e
    return x


# ------------------------------------------------------------------ the run


@dataclass
class _Segment:
    """One knot's model and its load maps (generalized and residual)."""

    model: CBModel
    g: np.ndarray        # (n,) weights
    W: np.ndarray        # (n, 6) unit wrench at the reference point
    H: np.ndarray        # (n, n_feat) inertia of the rigid-motion features
    r_g: np.ndarray      # (6,) residual platform response to the weights
    r_W: np.ndarray      # (6, 6)
    r_H: np.ndarray      # (6, n_feat)
    bodies: list = field(default_factory=list)   # per bearing (child key, parent key | None)

    def load(self, w, phi):
        """Generalized loads (L, n) for wrenches w (L, 6) and features phi (L, n_feat)."""
        return self.g[None, :] + w @ self.W.T - phi @ self.H.T

    def residual(self, w, phi):
        return self.r_g[None, :] + w @ self.r_W.T - phi @ self.r_H.T


def _segment(pm_asm, res, jb, damp, opt, G):
    import scipy.sparse as sp

    model = build_model(pm_asm, jb, [b.radius_bearing for b in res.bearings],
                        damping=None if damp is None else damp[1], cutoff_hz=opt.cutoff_hz,
                        cross_mass=opt.cross_mass)
    T = model.T
    M_full = sp.csr_matrix(pm_asm.M)
    Fg = pm_asm.F_gravity
    MG = np.asarray(M_full @ G)
    joints = {j.key: j for j in pm_asm.joints}
    bodies = [(joints[b.joint].child.key,
               None if joints[b.joint].parent is None else joints[b.joint].parent.key) for b in jb]
    R = model.residual
    return _Segment(model=model, g=T.T @ Fg, W=T[:6].T.copy(), H=T.T @ MG, r_g=R @ Fg,
                    r_W=R[:, :6].copy(), r_H=R @ MG, bodies=bodies)


def simulate_clearance(robot, trajectory, t_end, dt, *, clearance=True, clearance_options=None,
                       damping="file", save_every=None, outputs=None, knot_tol=0.02,
                       rigid_dt=None, frozen=False, wrench=None, serial_model="recursive",
                       initial="static", out=None, progress=None, motion=None, check_range=True,
                       load_dt=None):
    """The coupled run behind ``pk.simulate(..., clearance=...)`` (see the module doc and
    :func:`pkm_ked.simulate` for the shared arguments). Returns the xarray Dataset of the
    linear path's platform, tool and wrench variables plus the bearings' normal forces and
    eccentricities over ``time`` and ``bearing``, and the run statistics (per bearing:
    ``impacts_radial``, ``impacts_axial``, ``contact_fraction_radial``,
    ``contact_fraction_axial``; attributes ``steps``, ``rejected``, ``rejected_error``,
    ``rejected_onset``, ``newton_iterations``, ``jacobians``, ``rhs_evaluations``,
    ``step_min_s``, ``step_mean_s``, ``step_max_s``, ``impacts``)."""
    import xarray as xr
    from scipy.interpolate import CubicHermiteSpline, CubicSpline

    from ..dynamics import simulate as ked

    opt = ClearanceOptions.of(clearance_options)
    if initial not in ("static", "rest"):
        raise ModelError("unknown initial state", expected="'static' or 'rest'", got=repr(initial))
    t_end = ked._positive_time("t_end", t_end)
    dt = ked._positive_time("dt", dt)
    n_steps = int(round(t_end / dt))
    if n_steps < 1 or abs(n_steps * dt - t_end) > 1e-9 * t_end:
        raise ked._bad("t_end must be a whole number of steps", f"t_end / dt an integer "
                       f"(dt = {dt} s)", f"t_end / dt = {t_end / dt:.6g}")
    stride = 1 if save_every is None else int(round(ked._positive_time("save_every", save_every) / dt))
    if stride < 1 or abs(stride * dt - (save_every or dt)) > 1e-9 * (save_every or dt):
        raise ked._bad("save_every must be a whole number of steps", f"a multiple of dt = {dt} s",
                       f"{save_every} s")
    outputs = ("platform", "tool", "wrench") if outputs is None else tuple(outputs)
    for o in outputs:
        if o not in ("platform", "tool", "wrench"):
            raise ked._bad("unknown output with clearance", "some of ('platform', 'tool', "
                           "'wrench') (joint reactions are not computed with clearance; the "
                           "bearing forces are)", repr(o))
    damp = ked._damping(robot, damping)
    if damp is not None and damp[0] != "rayleigh":
        raise ModelError("modal damping ratios are not supported with clearance",
                         expected="Rayleigh damping (lambda1, lambda2) or None", got="ratios")
    res = resolve_clearance(robot, clearance, stiffness_scale=opt.stiffness_scale,
                            v_impact_min=opt.v_impact_min, friction=opt.friction,
                            restitution=opt.restitution)
    jb = joint_bearings(robot, res.names)
    contacts = _Contacts(res)
    nb = contacts.n_b

    # rigid motion, knots and loads: the clearance-free KED's own machinery
    h_r, t_r, motion_at, L = ked._rigid_grid(robot, trajectory, t_end, rigid_dt, motion, check_range)
    rm = motion_at(t_r)
    k_idx, pms, change, met = ked._choose_knots(robot, rm.poses, knot_tol, frozen, L)
    if not met:  # as the clearance-free path (this grid is not refined)
        ked._warn_knot_tol(change, knot_tol, h_r, 0, stacklevel=4)
    keys = [b.key for b in pms[0].asm.bodies]
    feats = CubicSpline(t_r, ked._feature_series(rm, keys), axis=0)
    omega_b = {k: CubicSpline(t_r, np.asarray(rm.bodies[k].omega), axis=0) for k in keys
               if k in rm.bodies}
    r_ref = np.asarray(robot.platform.reference_point, dtype=float)
    if wrench is None and getattr(robot, "serial_chain", None) is not None:
        h_l = dt if load_dt is None else ked._positive_time("load_dt", load_dt)
        chain_loads = ked._ChainLoads(robot, trajectory, t_r, rm.bodies["platform"],
                                      serial_model, r_ref, h_l, dt)
    else:
        chain_loads = ked._given_loads(wrench)
    has_tool = ("tool" in outputs and wrench is None
                and getattr(robot, "serial_chain", None) is not None)
    tk = t_r[k_idx]
    bounds = [0] + [int(round(0.5 * (a + b) / dt)) for a, b in zip(tk[:-1], tk[1:])] + [n_steps]

    def seg_of(j):
        i = k_idx[j]
        p_O = {k: np.asarray(rm.bodies[k].p_O[i]) for k in keys}
        G = ked._features_G(pms[j].asm, p_O)
        return _segment(pms[j].asm, res, jb, damp, opt, G)

    stats = RunStats(method="", impacts=np.zeros(2 * nb, dtype=int), contact_time=np.zeros(2 * nb))
    T_all, X_all, V_all, F_all, seg_id = [], [], [], [], []
    segs = []
    y = v0 = prev = prev_seg = prev_f_end = None
    h0 = 1e-6
    h_max = dt if opt.h_max is None else opt.h_max
    for j in range(len(k_idx)):
        s_a, s_b = bounds[j], bounds[j + 1]
        if s_b <= s_a:
            continue
        seg = seg_of(j)
        m = seg.model
        n = m.n
        s0 = s_a
        while s0 < s_b:
            s1 = min(s0 + CHUNK, s_b)
            # tabulate the loads over the chunk (one step beyond each end for the spline)
            lo, hi = max(s0 - 1, 0), min(s1 + 1, n_steps)
            tg = np.arange(lo, hi + 1) * dt
            w, _, _ = chain_loads(tg)
            f = seg.load(w, feats(tg))
            Minv = np.linalg.inv(m.M)
            acc = _Table(tg, f @ Minv.T)
            rates = None
            if contacts.any_friction:
                wr = np.zeros((tg.size, nb))
                for i, (ck, pk_) in enumerate(seg.bodies):
                    a = m.R_b[i][:, 2]
                    wc = omega_b[ck](tg) if ck in omega_b else np.zeros((tg.size, 3))
                    wp = omega_b[pk_](tg) if pk_ in omega_b else np.zeros((tg.size, 3))
                    wr[:, i] = (wc - wp) @ a
                rates = _Table(tg, wr)
            prob = KedContactProblem(m, contacts, acc, rates, opt)
            t0 = s0 * dt
            if y is None:  # the initial state
                f0 = f[s0 - lo]
                x0 = np.zeros(n)
                if initial == "rest":
                    pass  # journals centred, the structure undeformed
                elif opt.initial == "static":
                    x0 = static_state(m, contacts, f0)
                else:
                    x0[3 * nb:] = f0[3 * nb:] / m.omega ** 2
                y = np.concatenate([x0, np.zeros(n)])
                v0 = contacts.vmin.copy()
            elif prev is not m:  # a knot: hand the state over to the new model
                y = _handover(prev_seg, seg, y, prev_f_end, f[s0 - lo])
            prev, prev_seg = m, seg
            tr = integrate(prob, y, t0, s1 * dt, method=opt.method, rtol=opt.rtol, h0=h0,
                           h_max=h_max, v0_init=v0)
            _merge(stats, tr.stats)
            k0 = 0 if not T_all else 1
            T_all.append(tr.t[k0:])
            X_all.append(tr.y[k0:, :n])
            V_all.append(tr.y[k0:, n:])
            F_all.append(tr.outputs[k0:, :2 * nb])
            seg_id.append(np.full(tr.t.size - k0, len(segs)))
            y = tr.y[-1].copy()
            v0 = tr.outputs[-1, 2 * nb:].copy()
            if tr.t.size >= 2:
                h0 = float(tr.t[-1] - tr.t[-2])
            prev_f_end = f[s1 - lo]
            if progress is not None:
                progress(s1 / n_steps)
            s0 = s1
        segs.append(seg)
    # outputs on the grid, per segment (states are in that segment's coordinates)
    t_acc = np.concatenate(T_all)
    sid = np.concatenate(seg_id)
    t_out = np.arange(0, n_steps + 1, stride) * dt
    vals = {k: [] for k in ("u6", "w_tot", "r_tool", "fn", "ecc")}
    for k, seg in enumerate(segs):
        sel = sid == k
        ts = t_acc[sel]
        idx = np.flatnonzero(sel)
        X = np.concatenate(X_all)[idx]
        V = np.concatenate(V_all)[idx]
        Fn = np.concatenate(F_all)[idx]
        lo_t, hi_t = ts[0], ts[-1]
        mask = (t_out >= lo_t - 1e-12) & (t_out <= hi_t + 1e-12)
        if k > 0:
            mask &= t_out > segs_end
        segs_end = hi_t
        tt = t_out[mask]
        if tt.size == 0:
            continue
        _, keep = np.unique(ts, return_index=True)
        ts, X, V, Fn = ts[keep], X[keep], V[keep], Fn[keep]
        Xo = CubicHermiteSpline(ts, X, V, axis=0)(tt) if ts.size > 1 else X[:1]
        w, w_tot, r_tool = chain_loads(tt)
        u6 = Xo @ seg.model.T[:6].T + seg.residual(w, feats(tt))
        vals["u6"].append(u6)
        vals["w_tot"].append(w_tot)
        vals["r_tool"].append(r_tool)
        vals["fn"].append(np.stack([np.interp(tt, ts, Fn[:, i]) for i in range(2 * nb)], axis=1))
        E = Xo[:, :3 * nb].reshape(tt.size, nb, 3)
        vals["ecc"].append(np.hypot(E[..., 0], E[..., 1]))
    u6 = np.concatenate(vals["u6"])
    data = {}
    if "platform" in outputs:
        data["platform_translation"] = u6[:, :3]
        data["platform_rotation"] = u6[:, 3:]
    if has_tool:
        r_tool = np.concatenate(vals["r_tool"])
        data["tool_translation"] = u6[:, :3] + np.cross(u6[:, 3:], r_tool)
    if "wrench" in outputs:
        w_tot = np.concatenate(vals["w_tot"])
        data["wrench_force"], data["wrench_moment"] = w_tot[:, :3], w_tot[:, 3:]
    fn = np.concatenate(vals["fn"])
    ecc = np.concatenate(vals["ecc"])
    steps = np.diff(t_acc)
    steps = steps[steps > 0]
    ds_vars = {k: (ked.VARS[k][0], v, {"units": ked.VARS[k][1],
                                         "long_name": ked.VARS[k][2] + " (base frame)"})
               for k, v in data.items()}
    bdim = ("time", "bearing")
    ds_vars["bearing_force_radial"] = (bdim, fn[:, :nb], {
        "units": "N", "long_name": "normal force of the radial contact of each bearing"})
    ds_vars["bearing_force_axial"] = (bdim, fn[:, nb:], {
        "units": "N", "long_name": "normal force of the axial contact of each bearing"})
    ds_vars["bearing_eccentricity"] = (bdim, ecc, {
        "units": "m", "long_name": "journal eccentricity in the bearing plane"})
    frac = stats.contact_fraction
    for kind, sl in (("radial", slice(0, nb)), ("axial", slice(nb, 2 * nb))):
        ds_vars[f"impacts_{kind}"] = (("bearing",), stats.impacts[sl].copy(), {
            "units": "1", "long_name": f"contact onsets of the {kind} contact"})
        ds_vars[f"contact_fraction_{kind}"] = (("bearing",), frac[sl].copy(), {
            "units": "1", "long_name": f"fraction of the time the {kind} contact is closed"})
    ds_vars["radial_clearance"] = (("bearing",), contacts.c_r.copy(), {
        "units": "m", "long_name": "radial clearance R_b - r_j"})
    ds_vars["axial_clearance"] = (("bearing",), 2 * contacts.half_a, {
        "units": "m", "long_name": "total axial play"})
    ds_vars["knot_time"] = (("knot",), tk, {"units": "s",
                                            "long_name": "times the matrices were refreshed"})
    coords = {"time": ("time", t_out, {"units": "s", "standard_name": "time"}),
              "axis": ("axis", list(ked.AXES)), "bearing": ("bearing", list(res.names))}
    attrs = {"method": f"clearance {stats.method}", "clearance": 1, "dt_s": dt,
             "t_end_s": t_end, "knot_tol": float(knot_tol), "knot_tol_met": int(met),
             "n_knots": int(tk.size), "frozen": int(bool(frozen)),
             "damping": "none" if damp is None else
             f"rayleigh lambda1={damp[1][0]} 1/s lambda2={damp[1][1]} s",
             "steps": stats.steps, "rejected": stats.rejected,
             "rejected_error": stats.rejected_error, "rejected_onset": stats.rejected_onset,
             "newton_iterations": stats.newton_iterations, "jacobians": stats.jacobians,
             "rhs_evaluations": stats.rhs_evaluations, "impacts": int(stats.impacts.sum()),
             "step_min_s": float(steps.min()) if steps.size else 0.0,
             "step_mean_s": float(steps.mean()) if steps.size else 0.0,
             "step_max_s": float(steps.max()) if steps.size else 0.0,
             "rtol": opt.rtol, "atol_m": opt.atol, "cutoff_hz": opt.cutoff_hz,
             "interior_modes": int(segs[0].model.omega.size), "initial": opt.initial,
             "v_impact_min_m_s": opt.v_impact_min, "stiffness_scale": opt.stiffness_scale,
             "knot_change_max": float(change.max()) if change.size else 0.0,
             "Conventions": "CF-1.8",
             "title": f"elastic motion of {robot.name} with joint clearance along "
                      f"{getattr(trajectory, 'name', 'a trajectory')}"}
    ds = xr.Dataset(ds_vars, coords=coords, attrs=attrs)
    if out is not None:
        from ..outputs import atomic_output

        with atomic_output(out) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf")
    return ds


def problem_at(robot, pose, clearance=True, clearance_options=None, damping=None):
    """The coupled model at one ``pose`` with no load (no weight, wrench or rigid motion),
    as a :class:`KedContactProblem` (``.model``, ``.ct``, ``.energy``): for free-vibration and
    impact studies with :func:`pkm_ked.clearance.integrate`. ``damping``: None or Rayleigh
    (lambda1, lambda2)."""
    from ..assembly import assemble

    opt = ClearanceOptions.of(clearance_options)
    res = resolve_clearance(robot, clearance, stiffness_scale=opt.stiffness_scale,
                            v_impact_min=opt.v_impact_min, friction=opt.friction,
                            restitution=opt.restitution)
    jb = joint_bearings(robot, res.names)
    model = build_model(assemble(robot, pose), jb, [b.radius_bearing for b in res.bearings],
                        damping=damping, cutoff_hz=opt.cutoff_hz, cross_mass=opt.cross_mass)
    return KedContactProblem(model, _Contacts(res), None, None, opt)


def _merge(total: RunStats, part: RunStats) -> None:
    total.method = part.method
    for k in ("steps", "rejected_error", "rejected_onset", "newton_iterations", "jacobians",
              "rhs_evaluations", "t_span"):
        setattr(total, k, getattr(total, k) + getattr(part, k))
    total.impacts += part.impacts
    total.contact_time += part.contact_time


def _handover(old: _Segment, new: _Segment, y, f_old, f_new):
    """The state carried to a new knot's model: the journal offsets and rates as they are; the
    interior's quasi-static part the new model's (f_q / omega^2), its dynamic remainder and
    velocity projected M-orthogonally as fields. The journal offsets keep their base-frame
    values (the bearing frames turn with the pose)."""
    mo, mn = old.model, new.model
    ne = 3 * mo.n_b
    no, nn = mo.n, mn.n
    x, v = y[:no], y[no:]
    qs_old = f_old[ne:] / mo.omega ** 2
    M_full = mn.asm.M
    r = mo.Phi @ (x[ne:] - qs_old)
    rv = mo.Phi @ v[ne:]
    xn = np.zeros(nn)
    vn = np.zeros(nn)
    # the same offsets in the base frame, in the new bearing frames
    Rt = np.einsum("bji,bjk->bik", mn.R_b, mo.R_b)
    xn[:ne] = np.einsum("bij,bj->bi", Rt, x[:ne].reshape(-1, 3)).ravel()
    vn[:ne] = np.einsum("bij,bj->bi", Rt, v[:ne].reshape(-1, 3)).ravel()
    xn[ne:] = f_new[ne:] / mn.omega ** 2 + mn.Phi.T @ (M_full @ r)
    vn[ne:] = mn.Phi.T @ (M_full @ rv)
    return np.concatenate([xn, vn])
