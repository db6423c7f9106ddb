"""Isotropic linear-elastic material, SI units."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ModelError

__all__ = ["Material"]


@dataclass(frozen=True)
class Material:
    """Isotropic material.

    E: Young's modulus, Pa. nu: Poisson's ratio (-1 < nu < 0.5). rho: density, kg/m^3.
    G: shear modulus, Pa; E / (2 (1 + nu)) unless given.
    """

    E: float
    nu: float
    rho: float
    G: float | None = field(default=None)

    def __post_init__(self):
        for name in ("E", "nu", "rho"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ModelError(f"Material.{name} must be a finite number", path=f"material.{name}",
                                 expected="a finite real number", got=repr(value))
        if self.E <= 0:
            raise ModelError("Young's modulus must be positive", path="material.E",
                             expected="E > 0 Pa", got=f"{self.E!r}")
        if not -1.0 < self.nu < 0.5:
            raise ModelError("Poisson's ratio out of range", path="material.nu",
                             expected="-1 < nu < 0.5", got=f"{self.nu!r}")
        if self.rho < 0:
            raise ModelError("density must not be negative", path="material.rho",
                             expected="rho >= 0 kg/m^3", got=f"{self.rho!r}")
        if self.G is None:
            object.__setattr__(self, "G", self.E / (2.0 * (1.0 + self.nu)))
        elif not (isinstance(self.G, (int, float)) and math.isfinite(self.G) and self.G > 0):
            raise ModelError("shear modulus must be positive", path="material.G",
                             expected="G > 0 Pa", got=repr(self.G))
