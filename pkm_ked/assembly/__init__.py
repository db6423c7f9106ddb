"""Substructure assembly of a robot at a pose: dof map, K, M, weight loads, rigid constraints.

``assemble(robot, pose) -> Assembly`` builds every limb substructure (beams in their element
frames rotated to the base frame, rigid links, lumped joint springs in their spring frames,
rigid joint directions as exact constraints) and couples them to the rigid platform; see
:mod:`pkm_ked.assembly.dofs` for the dof order and :mod:`pkm_ked.assembly.joints` for the
joint model. ``reduce(assembly)`` eliminates the constraints and factorizes, raising
:class:`pkm_ked.errors.SolverError` for a mechanism.
"""

from .constraints import Elimination, eliminate
from .dofs import Body, move_wrench, point_map, rigid_map
from .joints import JointCoupling
from .synthesis import Assembly, ConstraintLabel, LimbSubstructure, assemble, assemble_limb
from .system import ReducedSystem, diagnose_mechanism, reduce

__all__ = [
    "Assembly",
    "Body",
    "ConstraintLabel",
    "Elimination",
    "JointCoupling",
    "LimbSubstructure",
    "ReducedSystem",
    "assemble",
    "assemble_limb",
    "diagnose_mechanism",
    "eliminate",
    "move_wrench",
    "point_map",
    "reduce",
    "rigid_map",
]
