"""One revolute bearing with clearance: its data and its planar contact force.

A :class:`Bearing` holds the bearing (outer ring) radius R_b, the journal (inner ring) radius
r_j, the axial play, both rings' materials, the restitution and friction coefficients and the
contact and friction laws. :meth:`Bearing.radial_force` evaluates the contact in the bearing
plane for one state with plain floats; it evaluates :func:`contact_force`, the compiled kernel
(see :mod:`.jit`) that problems call in the integrator's inner loop with the bearing's parameter
vector :attr:`Bearing.params`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from .friction import FRICTION_LAWS
from .jit import arguments, jit
from .normal import LAWS, check_law, hysteresis_factor
from .stiffness import pin_in_hole_stiffness

__all__ = ["Bearing", "ContactState", "contact_force", "N_PARAMS"]

#: length of a bearing's parameter vector (:attr:`Bearing.params`)
N_PARAMS = 10


class ContactState(NamedTuple):
    """Result of one contact evaluation; forces act on the journal, bearing frame.

    ``delta`` penetration (m, < 0 is a gap), ``delta_dot`` its rate (m/s), ``fn`` normal
    force magnitude (N), ``ft`` friction force along the tangent t = ẑ × n (N), ``n`` normal
    (2,), ``force`` total force on the journal (2,) (N), ``torque_journal`` about the journal
    centre and ``torque_bearing`` about the bearing centre (N m, along ẑ).
    """

    delta: float
    delta_dot: float
    fn: float
    ft: float
    n: tuple[float, float]
    force: tuple[float, float]
    torque_journal: float
    torque_bearing: float


@dataclass(frozen=True)
class Bearing:
    """A revolute joint with radial (R_b − r_j) and axial clearance.

    Lengths in m, moduli in Pa. ``law``: normal law (see :mod:`.normal`); ``friction_law`` and
    ``v_reg`` (m/s): friction regularization (see :mod:`.friction`); ``v_impact_min`` (m/s):
    lower bound of the onset velocity δ̇₀ in the damping term (keeps grazing contacts from an
    unbounded damping coefficient). ``stiffness`` overrides the pin-in-hole K (N/m^1.5).
    """

    radius_bearing: float
    radius_journal: float
    E_bearing: float = 207e9
    nu_bearing: float = 0.3
    E_journal: float = 207e9
    nu_journal: float = 0.3
    restitution: float = 0.9
    friction: float = 0.0
    law: str = "lankarani-nikravesh"
    friction_law: str = "linear"
    v_reg: float = 1e-3
    axial_play: float | None = None
    exponent: float = 1.5
    v_impact_min: float = 1e-4
    stiffness: float | None = None
    chi: float = field(init=False, repr=False)
    K: float = field(init=False, repr=False)

    def __post_init__(self):
        if not (self.radius_bearing > self.radius_journal > 0.0):
            raise ValueError("a bearing needs radius_bearing > radius_journal > 0, got "
                             f"R_b={self.radius_bearing!r}, r_j={self.radius_journal!r}")
        if self.law not in LAWS:
            raise ValueError(f"unknown contact law {self.law!r}; expected one of {LAWS}")
        if self.friction_law not in FRICTION_LAWS:
            raise ValueError(f"unknown friction law {self.friction_law!r}; expected one of "
                             f"{FRICTION_LAWS}")
        if self.friction < 0.0:
            raise ValueError(f"friction coefficient must be >= 0, got {self.friction!r}")
        if self.v_reg <= 0.0 or self.v_impact_min <= 0.0:
            raise ValueError("v_reg and v_impact_min must be > 0")
        check_law(self.law, self.restitution)
        object.__setattr__(self, "chi", hysteresis_factor(self.law, self.restitution))
        K = self.stiffness if self.stiffness is not None else pin_in_hole_stiffness(
            self.radius_bearing, self.radius_journal, self.E_bearing, self.nu_bearing,
            self.E_journal, self.nu_journal)
        object.__setattr__(self, "K", float(K))

    @property
    def radial_clearance(self) -> float:
        """c_r = R_b − r_j (m)."""
        return self.radius_bearing - self.radius_journal

    @cached_property
    def params(self) -> np.ndarray:
        """The parameter vector of :func:`contact_force` (N_PARAMS,): c_r, K, χ, exponent,
        v_impact_min, μ, v_reg, friction law index (in FRICTION_LAWS), r_j, R_b (SI)."""
        return np.array([self.radial_clearance, self.K, self.chi, self.exponent,
                         self.v_impact_min, self.friction, self.v_reg,
                         float(FRICTION_LAWS.index(self.friction_law)), self.radius_journal,
                         self.radius_bearing])

    @cached_property
    def _args(self):
        return arguments(self.params)[0]

    def friction_mu(self, speed: float) -> float:
        """μ(|v_t|) of the regularized law, plain floats."""
        return _friction_mu(float(speed), self._args, 0)

    def normal(self, delta: float, delta_dot: float, delta_dot0: float) -> float:
        """F_N (N, ≥ 0); δ̇₀ is floored at v_impact_min."""
        return _normal(float(delta), float(delta_dot), float(delta_dot0), self._args, 0)

    def radial_force(self, ex: float, ey: float, vx: float, vy: float, w_journal: float,
                     w_bearing: float, delta_dot0: float) -> ContactState:
        """Contact of the journal at eccentricity (ex, ey) moving at (vx, vy) relative to the
        bearing (bearing frame, m and m/s), ring angular velocities w (rad/s, along ẑ).

        The friction slip is the relative velocity of the two contact points, the journal's at
        r_j n and the bearing's at R_b n from their centres.
        """
        d, dd, fn, ft, nx, ny, fx, fy, tj, tb = contact_force(
            float(ex), float(ey), float(vx), float(vy), float(w_journal), float(w_bearing),
            float(delta_dot0), self._args, 0)
        return ContactState(d, dd, fn, ft, (nx, ny), (fx, fy), tj, tb)


@jit("float64(float64, float64[::1], int64)")
def _friction_mu(speed, bp, k):
    """μ(|v_t|) of the regularized law of the bearing at ``bp[k:k + N_PARAMS]``."""
    mu, vr, law = bp[k + 5], bp[k + 6], bp[k + 7]
    if law == 0.0:  # linear
        return mu * min(speed / vr, 1.0)
    if law == 2.0:  # tanh
        return mu * math.tanh(speed / vr)
    lo = 0.1 * vr  # ambrosio
    return mu * min(max((speed - lo) / (vr - lo), 0.0), 1.0)


@jit("float64(float64, float64, float64, float64[::1], int64)")
def _normal(delta, delta_dot, delta_dot0, bp, k):
    """F_N (N, ≥ 0) of the bearing at ``bp[k:k + N_PARAMS]``; δ̇₀ is floored at v_impact_min."""
    if delta <= 0.0:
        return 0.0
    K, chi, exponent, v_min = bp[k + 1], bp[k + 2], bp[k + 3], bp[k + 4]
    f = K * delta ** exponent * (1.0 + chi * delta_dot / max(delta_dot0, v_min))
    return f if f > 0.0 else 0.0


@jit("UniTuple(float64, 10)(float64, float64, float64, float64, float64, float64, float64, "
     "float64[::1], int64)")
def contact_force(ex, ey, vx, vy, w_journal, w_bearing, delta_dot0, bp, k):
    """The planar contact of the bearing whose parameters are ``bp[k:k + N_PARAMS]``
    (:attr:`Bearing.params`), journal at eccentricity (ex, ey) moving at (vx, vy) relative to
    the bearing (bearing frame, m, m/s), ring angular velocities w (rad/s, along ẑ), onset
    velocity δ̇₀ (m/s).

    Returns (δ, δ̇, F_N, f_t, n_x, n_y, F_x, F_y, τ_journal, τ_bearing): the fields of
    :class:`ContactState` in order, the normal and the force unpacked.
    """
    ecc = math.sqrt(ex * ex + ey * ey)
    if ecc > 0.0:
        nx, ny = ex / ecc, ey / ecc
    else:
        nx, ny = 1.0, 0.0
    delta = ecc - bp[k]
    ddot = nx * vx + ny * vy
    if delta <= 0.0:
        return delta, ddot, 0.0, 0.0, nx, ny, 0.0, 0.0, 0.0, 0.0
    fn = _normal(delta, ddot, delta_dot0, bp, k)
    ft = 0.0
    r_j, r_b = bp[k + 8], bp[k + 9]
    if bp[k + 5] > 0.0 and fn > 0.0:
        # slip of the journal's contact point relative to the bearing's, along t = z x n
        vt = (-ny * vx + nx * vy) + r_j * w_journal - r_b * w_bearing
        ft = -_friction_mu(abs(vt), bp, k) * fn * (1.0 if vt > 0.0 else -1.0 if vt < 0.0 else 0.0)
    fx = -fn * nx - ft * ny
    fy = -fn * ny + ft * nx
    return delta, ddot, fn, ft, nx, ny, fx, fy, r_j * ft, -r_b * ft
