"""Planar slider-crank with a revolute clearance joint at the piston pin (Flores benchmark).

The crank turns at constant speed ω about the origin (θ = θ0 + ω t, a driven input, so its
mass and inertia do not enter the motion); the connecting rod is pinned to the crank at
A = l1 (cos θ, sin θ) by an ideal revolute joint; the slider moves along the x axis (in-line,
ideal prismatic joint) and carries the bearing; the rod's far end B is the journal. With
clearance the mechanism has two degrees of freedom, the rod angle φ and the slider position x,
and the motion is an ODE in these minimal coordinates (no constraint equations):

    (J2 + m2 a²) φ̈ = −m2 a u⊥·Ä − m2 g a cos φ + l2 u⊥·F + τ,      m3 ẍ = −F_x,

with u = (cos φ, sin φ), u⊥ = (−sin φ, cos φ), a the rod's centre of mass from A, F and τ the
contact force and friction moment on the journal (:class:`..bearing.Bearing`), g along −y.
State y = (φ, x, φ̇, ẋ) in rad, m, rad/s, m/s. Frames: the base frame, x along the slider axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from . import jit as J
from .bearing import Bearing, contact_force
from .integrate import ContactKernel, Trajectory, integrate

__all__ = ["SliderCrank", "ideal_slider_acceleration", "WindowStats", "window_stats",
           "simulate"]

OUTPUT_NAMES = ("slider_acceleration", "contact_force", "penetration", "force_x", "force_y")


def ideal_slider_acceleration(theta, omega: float, l1: float, l2: float):
    """ẍ (m/s²) of the ideal in-line slider-crank at crank angle θ (rad), constant ω (rad/s).

    x = l1 cos θ + sqrt(l2² − l1² sin²θ); at top dead centre (θ = 0) ẍ = −ω² l1 (1 + l1/l2).
    """
    th = np.asarray(theta, dtype=float)
    s = l1 * np.sin(th)
    sd = l1 * omega * np.cos(th)
    sdd = -l1 * omega ** 2 * np.sin(th)
    D = np.sqrt(l2 ** 2 - s ** 2)
    return -l1 * omega ** 2 * np.cos(th) - (sd ** 2 + s * sdd) / D - (s * sd) ** 2 / D ** 3


@dataclass(frozen=True)
class SliderCrank:
    """The mechanism's data (SI) and its clearance bearing; implements ContactProblem."""

    l1: float
    l2: float
    m2: float
    J2: float
    m3: float
    omega: float
    bearing: Bearing
    rod_com: float | None = None
    gravity: float = 9.81
    theta0: float = 0.0
    #: crank mass and inertia: kept for the record (the crank is driven, they do not act)
    m1: float = 0.0
    J1: float = 0.0

    n_contacts = 1
    output_names = OUTPUT_NAMES

    @property
    def a(self) -> float:
        return 0.5 * self.l2 if self.rod_com is None else self.rod_com

    @property
    def atol(self) -> np.ndarray:
        # positions to a small fraction of a Hertz penetration (~1e-5 m here), rates alike
        tol = min(1e-9, 1e-4 * self.bearing.radial_clearance)
        tolv = 1e-5
        return np.array([tol / self.l2, tol, tolv / self.l2, tolv])

    @property
    def onset_tolerance(self) -> np.ndarray:
        return np.array([min(2e-8, 1e-3 * self.bearing.radial_clearance)])

    @property
    def v_impact_min(self) -> np.ndarray:
        return np.array([self.bearing.v_impact_min])

    def initial_state(self, dx: float = 0.0, dy: float = 0.0) -> np.ndarray:
        """The ideal joint's position and velocity at θ0, the slider moved by dx (m).

        ``dy`` shifts the journal normal to the slider axis (through the rod angle).
        """
        l1, l2, w, th = self.l1, self.l2, self.omega, self.theta0
        sphi = (-l1 * math.sin(th) + dy) / l2
        phi = math.asin(sphi)
        x = l1 * math.cos(th) + l2 * math.cos(phi)
        dphi = -l1 * w * math.cos(th) / (l2 * math.cos(phi))
        dxs = -l1 * w * math.sin(th) - l2 * math.sin(phi) * dphi
        return np.array([phi, x + dx, dphi, dxs])

    @cached_property
    def params(self) -> np.ndarray:
        """The kernels' parameter vector: l1, l2, a, m2, J2, m3, ω, θ0, g, then the bearing's
        :attr:`Bearing.params` (SI)."""
        return np.concatenate([[self.l1, self.l2, self.a, self.m2, self.J2, self.m3, self.omega,
                                self.theta0, self.gravity], self.bearing.params])

    @property
    def kernel(self) -> ContactKernel:
        """The compiled form of :meth:`rhs`, :meth:`penetrations` and :meth:`outputs`."""
        return ContactKernel(_rhs, _penetrations, _outputs, len(OUTPUT_NAMES), self.params)

    @cached_property
    def _args(self):
        return J.arguments(self.params)[0]

    def rhs(self, t: float, y, v0) -> np.ndarray:
        out = J.output(4)
        _rhs(float(t), *J.arguments(y, v0), self._args, out)
        return np.asarray(out, dtype=float)

    def penetrations(self, t: float, y):
        d, dd = J.output(1), J.output(1)
        _penetrations(float(t), *J.arguments(y), self._args, d, dd)
        return np.asarray(d, dtype=float), np.asarray(dd, dtype=float)

    def outputs(self, t: float, y, v0) -> tuple:
        out = J.output(len(OUTPUT_NAMES))
        _outputs(float(t), *J.arguments(y, v0), self._args, out)
        return tuple(float(v) for v in out)


#: offset of the bearing's parameters in SliderCrank.params
_B = 9


@J.jit("UniTuple(float64, 14)(float64, float64[::1], float64, float64[::1])")
def _contact(t, y, v0, p):
    """The journal's contact (the 10 fields of :func:`.bearing.contact_force`), then cos θ,
    sin θ, cos φ, sin φ."""
    l1, l2, w = p[0], p[1], p[6]
    phi, x, dphi, dx = y[0], y[1], y[2], y[3]
    th = p[7] + w * t
    c, s = math.cos(th), math.sin(th)
    cp, sp = math.cos(phi), math.sin(phi)
    ex = l1 * c + l2 * cp - x
    ey = l1 * s + l2 * sp
    vx = -l1 * w * s - l2 * sp * dphi - dx
    vy = l1 * w * c + l2 * cp * dphi
    d, dd, fn, ft, nx, ny, fx, fy, tj, tb = contact_force(ex, ey, vx, vy, dphi, 0.0, v0, p, _B)
    return d, dd, fn, ft, nx, ny, fx, fy, tj, tb, c, s, cp, sp


@J.jit(J.RHS)
def _rhs(t, y, v0, p, out):
    st = _contact(t, y, v0[0], p)
    fx, fy, tj, c, s, cp, sp = st[6], st[7], st[8], st[10], st[11], st[12], st[13]
    l1, l2, a, m2, w = p[0], p[1], p[2], p[3], p[6]
    # Ä = −ω² A; u⊥·Ä = −ω² l1 (−sp c + cp s)
    uperp_Acc = -w * w * l1 * (-sp * c + cp * s)
    Q = -m2 * a * uperp_Acc - m2 * p[8] * a * cp + l2 * (-sp * fx + cp * fy) + tj
    out[0] = y[2]
    out[1] = y[3]
    out[2] = Q / (p[4] + m2 * a * a)
    out[3] = -fx / p[5]


@J.jit(J.PENETRATIONS)
def _penetrations(t, y, p, d, dd):
    st = _contact(t, y, 1.0, p)
    d[0] = st[0]
    dd[0] = st[1]


@J.jit(J.OUTPUTS)
def _outputs(t, y, v0, p, out):
    st = _contact(t, y, v0[0], p)
    out[0] = -st[6] / p[5]
    out[1] = math.sqrt(st[6] * st[6] + st[7] * st[7])
    out[2] = st[0]
    out[3] = st[6]
    out[4] = st[7]


@dataclass(frozen=True)
class WindowStats:
    """Statistics of one run over a time window [t0, t1] (SI)."""

    peak_acceleration: float
    rms_acceleration: float
    peak_contact_force: float
    contact_fraction: float
    impacts: int

    def as_dict(self) -> dict:
        return dict(peak_acceleration=self.peak_acceleration,
                    rms_acceleration=self.rms_acceleration,
                    peak_contact_force=self.peak_contact_force,
                    contact_fraction=self.contact_fraction, impacts=self.impacts)


def window_stats(t, accel, force, penetration, t0: float, t1: float) -> WindowStats:
    """Peak |ẍ|, RMS ẍ (trapezoid in time), peak contact force, fraction of [t0, t1] with
    penetration > 0 (linear interpolation between samples) and the number of contact onsets
    (samples where the penetration turns positive) inside the window.

    Works on any sampling (adaptive or fixed steps): every series is a function of ``t``.
    """
    t = np.asarray(t, dtype=float)
    a = np.asarray(accel, dtype=float)
    f = np.asarray(force, dtype=float)
    d = np.asarray(penetration, dtype=float)
    sel = (t >= t0) & (t <= t1)
    i0, i1 = np.flatnonzero(sel)[[0, -1]]
    tt, aa, dd = t[i0:i1 + 1], a[i0:i1 + 1], d[i0:i1 + 1]
    span = tt[-1] - tt[0]
    rms = math.sqrt(np.trapezoid(aa * aa, tt) / span)
    closed = 0.0
    for k in range(tt.size - 1):
        h = tt[k + 1] - tt[k]
        d0, d1 = dd[k], dd[k + 1]
        if d0 > 0 and d1 > 0:
            closed += h
        elif (d0 > 0) != (d1 > 0):
            closed += h * max(d0, d1) / abs(d1 - d0)
    onsets = int(np.count_nonzero((dd[1:] > 0) & (dd[:-1] <= 0)))
    return WindowStats(float(np.max(np.abs(aa))), rms, float(np.max(f[i0:i1 + 1])),
                       float(closed / span), onsets)


def simulate(mech: SliderCrank, t_end: float, *, method: str = "implicit", dx0: float = 0.0,
             rtol: float = 1e-6, h_max: float | None = None, **kw) -> Trajectory:
    """Run the slider-crank from the ideal state at θ0 (slider shifted by dx0, m) to t_end (s).

    ``outputs`` columns: :data:`OUTPUT_NAMES` (slider acceleration m/s², contact force N,
    penetration m, force on the journal x and y N).
    """
    if h_max is None:
        h_max = 2.0 * math.pi / mech.omega / 2000.0
    return integrate(mech, mech.initial_state(dx0), 0.0, t_end, method=method, rtol=rtol,
                     h_max=h_max, **kw)
