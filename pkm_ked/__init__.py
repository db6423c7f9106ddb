"""pkm_ked: kineto-elastodynamics of parallel kinematic machines.

The public API is listed in ``__all__``; see the README and DESIGN notes for examples.
SI units throughout; frames are named in variable names (``R_base_limb``, ``p_base_B1``).
"""

from __future__ import annotations

from . import errors
from .errors import KinematicsError, ModelError, PkmKedError, SolverError
from .material import Material
from .tolerances import Tolerances, tolerances

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "errors",
    "KinematicsError",
    "ModelError",
    "PkmKedError",
    "SolverError",
    "Material",
    "Tolerances",
    "tolerances",
]
