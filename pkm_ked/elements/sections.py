"""Beam cross-sections, SI units (m, m^2, m^4).

Axes: the element's local x runs along the beam axis; y and z are the section's principal
axes. ``Iy = ∫ z² dA`` resists bending about y (deflection w, along z); ``Iz = ∫ y² dA``
resists bending about z (deflection v, along y). ``J`` is the Saint-Venant torsion constant
(GJ is the torsional stiffness); ``Ip = Iy + Iz`` is the polar second moment used by the
torsional (polar) inertia of the consistent mass. ``shear_factor_y`` and ``shear_factor_z``
(κ, the Timoshenko shear coefficients, shear area κA) are Cowper's (1966) values for the
given Poisson ratio ``nu`` unless set explicitly.

Stepped links are sequences of elements with one section each. A tapered link is
discretized into ``n`` prismatic elements whose section is the exact section at each
element's mid-length (:func:`tapered`); the discretization error falls as 1/n².
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import ModelError

__all__ = ["Section", "circle", "tube", "rectangle", "hollow_rectangle", "general", "tapered"]


@dataclass(frozen=True)
class Section:
    """A prismatic section. Units: A in m², Iy, Iz, J, Ip in m⁴; shear factors dimensionless."""

    A: float
    Iy: float
    Iz: float
    J: float
    shear_factor_y: float = 5.0 / 6.0
    shear_factor_z: float = 5.0 / 6.0
    kind: str = "general"
    #: outer envelope for drawing: ("circle", D) or ("box", width_y, height_z)
    envelope: tuple = ()

    @property
    def Ip(self) -> float:
        """Polar second moment Iy + Iz, m⁴ (torsional inertia per unit length is rho*Ip)."""
        return self.Iy + self.Iz

    def __post_init__(self):
        for name in ("A", "Iy", "Iz", "J", "shear_factor_y", "shear_factor_z"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ModelError(f"section property {name} must be a positive finite number",
                                 path=f"section.{name}", expected=f"{name} > 0", got=repr(value),
                                 hint="check the section's dimensions (outer larger than inner, wall thinner than half the width)")


def _positive(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ModelError(f"section dimension {name} must be a positive length in metres",
                         path=f"section.{name}", expected=f"{name} > 0 m", got=repr(value))
    return float(value)


def circle(diameter: float, *, nu: float = 0.3) -> Section:
    """Solid circle of the given diameter (m). κ = 6(1+ν)/(7+6ν) (Cowper)."""
    d = _positive("diameter", diameter)
    A = math.pi * d**2 / 4.0
    I = math.pi * d**4 / 64.0
    k = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
    return Section(A=A, Iy=I, Iz=I, J=2.0 * I, shear_factor_y=k, shear_factor_z=k,
                   kind="circle", envelope=("circle", d))


def tube(outer_diameter: float, inner_diameter: float, *, nu: float = 0.3) -> Section:
    """Circular tube (m). κ from Cowper's hollow-circle formula with m = d_i / d_o."""
    D = _positive("outer_diameter", outer_diameter)
    d = float(inner_diameter)
    if not (math.isfinite(d) and 0.0 <= d < D):
        raise ModelError("tube inner diameter must lie in [0, outer diameter)",
                         path="section.inner_diameter", expected=f"0 <= inner_diameter < {D!r} m",
                         got=repr(inner_diameter), hint="inner and outer may be swapped")
    A = math.pi * (D**2 - d**2) / 4.0
    I = math.pi * (D**4 - d**4) / 64.0
    m = d / D
    m2 = (1.0 + m * m) ** 2
    k = 6.0 * (1.0 + nu) * m2 / ((7.0 + 6.0 * nu) * m2 + (20.0 + 12.0 * nu) * m * m)
    return Section(A=A, Iy=I, Iz=I, J=2.0 * I, shear_factor_y=k, shear_factor_z=k,
                   kind="tube", envelope=("circle", D))


def _rect_torsion(a: float, b: float) -> float:
    """Saint-Venant torsion constant of a solid a x b rectangle (Roark, a >= b), m⁴."""
    a, b = max(a, b), min(a, b)
    return a * b**3 * (1.0 / 3.0 - 0.21 * (b / a) * (1.0 - b**4 / (12.0 * a**4)))


def rectangle(width: float, height: float, *, nu: float = 0.3) -> Section:
    """Solid rectangle: width along y, height along z (m). κ = 10(1+ν)/(12+11ν) (Cowper).

    J uses Roark's approximation (error below 0.5 % for every aspect ratio)."""
    b = _positive("width", width)
    h = _positive("height", height)
    k = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)
    return Section(A=b * h, Iy=b * h**3 / 12.0, Iz=h * b**3 / 12.0, J=_rect_torsion(b, h),
                   shear_factor_y=k, shear_factor_z=k, kind="rectangle", envelope=("box", b, h))


def hollow_rectangle(width: float, height: float, wall: float, *, nu: float = 0.3) -> Section:
    """Rectangular box of constant wall thickness (outer width along y, height along z; m).

    J is Bredt's thin-walled value 4 A_m² t / perimeter_m on the wall's mid-line; the shear
    factors are the web-area ratios (2 t h / A for shear along z, 2 t b / A along y), the
    usual engineering values for box sections."""
    b = _positive("width", width)
    h = _positive("height", height)
    t = _positive("wall", wall)
    if not 2.0 * t < min(b, h):
        raise ModelError("hollow rectangle wall too thick", path="section.wall",
                         expected=f"wall < {min(b, h) / 2:g} m (half the smaller side)", got=repr(wall))
    bi, hi = b - 2 * t, h - 2 * t
    A = b * h - bi * hi
    Iy = (b * h**3 - bi * hi**3) / 12.0
    Iz = (h * b**3 - hi * bi**3) / 12.0
    bm, hm = b - t, h - t
    J = 4.0 * (bm * hm) ** 2 * t / (2.0 * (bm + hm))
    ky = min(1.0, 2.0 * t * b / A)
    kz = min(1.0, 2.0 * t * h / A)
    return Section(A=A, Iy=Iy, Iz=Iz, J=J, shear_factor_y=ky, shear_factor_z=kz,
                   kind="hollow_rectangle", envelope=("box", b, h))


def general(A: float, Iy: float, Iz: float, J: float, *, shear_factor_y: float = 5.0 / 6.0,
            shear_factor_z: float = 5.0 / 6.0, envelope: tuple = ()) -> Section:
    """A section given by its properties (m², m⁴)."""
    return Section(A=A, Iy=Iy, Iz=Iz, J=J, shear_factor_y=shear_factor_y,
                   shear_factor_z=shear_factor_z, kind="general", envelope=envelope)


def tapered(section_at: Callable[[float], Section], n: int) -> list[Section]:
    """Discretize a tapered link into ``n`` prismatic elements.

    ``section_at(s)`` gives the exact section at the normalized position s in [0, 1] from
    node 1; element e (0-based) gets the section at its mid-length s = (e + 1/2) / n.
    """
    if not (isinstance(n, int) and n >= 1):
        raise ModelError("a tapered link needs at least one element", path="n_elements",
                         expected="integer >= 1", got=repr(n))
    return [section_at((e + 0.5) / n) for e in range(n)]
