"""Beam elements and cross-sections.

``beam_matrices(kind, length, section, material)`` gives the element-frame stiffness and
consistent mass of one of :data:`KINDS`; ``rotate`` / ``rotate_vector`` move element
matrices and vectors to another frame; ``distributed_load`` is the consistent nodal load of
a uniform line load. See :mod:`pkm_ked.elements.beam` for frames and dof order.
"""

from . import sections
from .beam import (
    KINDS,
    NODE_DOFS,
    beam_matrices,
    beam_matrices_from_properties,
    distributed_load,
    dof_labels,
    n_dofs,
    rotate,
    rotate_vector,
    self_weight_load,
    shear_parameters,
)
from .sections import Section

__all__ = [
    "sections",
    "Section",
    "KINDS",
    "NODE_DOFS",
    "beam_matrices",
    "beam_matrices_from_properties",
    "distributed_load",
    "dof_labels",
    "n_dofs",
    "rotate",
    "rotate_vector",
    "self_weight_load",
    "shear_parameters",
]
