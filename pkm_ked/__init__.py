"""pkm_ked: kineto-elastodynamics of parallel kinematic machines.

The public API is listed in ``__all__``; see the README and DESIGN notes for examples.
SI units throughout; frames are named in variable names (``R_base_limb``, ``p_base_B1``).
"""

from __future__ import annotations

from . import errors
from .errors import KinematicsError, ModelError, PkmKedError, SolverError
from .model.material import Material
from .tolerances import Tolerances, tolerances
from . import elements
from .topology import load_robot
from .kinematics import solve_pose
from .solvers.static import solve_static
from .solvers.condense import cartesian_stiffness
from .assembly import assemble
from .solvers.modal import modes
from .solvers.sweep import sweep
from .solvers.matrices import Matrices, matrices
from . import trajectory
from .serial import serial_wrench
from .dynamics.simulate import simulate
from .clearance.robot_monte_carlo import monte_carlo

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "errors",
    "KinematicsError",
    "ModelError",
    "PkmKedError",
    "SolverError",
    "Material",
    "elements",
    "load_robot",
    "solve_pose",
    "solve_static",
    "cartesian_stiffness",
    "assemble",
    "modes",
    "sweep",
    "matrices",
    "Matrices",
    "trajectory",
    "serial_wrench",
    "simulate",
    "monte_carlo",
    "Tolerances",
    "tolerances",
]
