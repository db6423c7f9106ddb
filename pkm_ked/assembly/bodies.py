"""Mass, stiffness and weight of the bodies: beams of elastic links, rigid links, platform.

Everything is returned in the base frame, in the dof order of :mod:`pkm_ked.assembly.dofs`.
"""

from __future__ import annotations

import numpy as np

from .. import elements
from ..errors import SolverError
from .dofs import hat

__all__ = ["rigid_body_mass", "rigid_body_weight", "beam_link_matrices", "beam_link_weight",
           "element_lengths", "ROTARY_INERTIA"]


def rigid_body_mass(mass: float, p_base_com, inertia_base_com, p_base_node) -> np.ndarray:
    """6x6 consistent mass of a rigid body at a node (translation of the node, small rotation).

    With r = com - node: [[m I, -m hat(r)], [m hat(r), I_c + m (r.r I - r r^T)]], from the
    kinetic energy 1/2 m |v_n + omega x r|^2 + 1/2 omega^T I_c omega. kg, kg*m, kg*m^2.
    """
    r = np.asarray(p_base_com, float) - np.asarray(p_base_node, float)
    H = hat(r)
    M = np.zeros((6, 6))
    M[:3, :3] = mass * np.eye(3)
    M[:3, 3:] = -mass * H
    M[3:, :3] = mass * H
    M[3:, 3:] = np.asarray(inertia_base_com, float) + mass * (r @ r * np.eye(3) - np.outer(r, r))
    return M


def rigid_body_weight(mass: float, p_base_com, p_base_node, gravity) -> np.ndarray:
    """The weight of a rigid body as a wrench at the node: (m g, r x m g), N and N*m."""
    f = mass * np.asarray(gravity, float)
    r = np.asarray(p_base_com, float) - np.asarray(p_base_node, float)
    return np.concatenate([f, np.cross(r, f)])


#: the links' consistent mass includes the sections' rotary inertia (rho Iy, rho Iz), so that
#: a rigid motion of a link has the link's whole rigid-body inertia (one mass per body: the
#: same inertia as the URDF's and :func:`pkm_ked.model.inertia.elastic_link_inertia`)
ROTARY_INERTIA = True


def element_lengths(link, length: float) -> np.ndarray:
    """Equal element lengths of an elastic link meshed into ``link.n_elements`` elements, m."""
    return np.full(link.n_elements, length / link.n_elements)


def _beam_geometry(link, link_state):
    R = np.asarray(link_state.R_base_link, dtype=float)
    start = np.asarray(link_state.p_base_start, float)
    end = np.asarray(link_state.p_base_end, float)
    length = float(np.linalg.norm(end - start))
    if not length > 0.0:
        raise SolverError(f"elastic link {link.key!r} has zero length at this pose "
                          f"(start = end = {start.tolist()}); make it a rigid link")
    axis = (end - start) / length
    if abs(float(axis @ R[:, 0]) - 1.0) > 1e-9:
        raise SolverError(f"elastic link {link.key!r}: the element frame's x axis "
                          f"{R[:, 0].tolist()} does not run from the start to the end joint "
                          f"({axis.tolist()}); the pose is inconsistent")
    return R, element_lengths(link, length)


def _props(link, name) -> np.ndarray:
    return np.array([getattr(s, name) for s in link.sections], dtype=float)


def beam_link_matrices(link, link_state) -> tuple[np.ndarray, np.ndarray]:
    """Element matrices of an elastic link, base frame.

    Returns ``(K_e, M_e)``: (n_el, nd, nd) stiffness and consistent mass of every element
    (nd = 12, or 18 for curvature-18); element e couples nodes e and e + 1, so its dof are
    the link's local dof ``e * nd/2 ... (e + 2) * nd/2``.
    """
    R, Le = _beam_geometry(link, link_state)
    mat = link.material
    K_loc, M_loc = elements.beam_matrices_from_properties(
        link.element, Le, mat.E, mat.G, mat.rho, _props(link, "A"), _props(link, "Iy"),
        _props(link, "Iz"), _props(link, "J"), _props(link, "Ip"),
        _props(link, "shear_factor_y"), _props(link, "shear_factor_z"), rotary_inertia=ROTARY_INERTIA)
    return elements.rotate(K_loc, R), elements.rotate(M_loc, R)


def beam_link_weight(link, link_state, gravity) -> np.ndarray:
    """Consistent weight loads (..., n_el, nd) of an elastic link's elements under ``gravity``
    (..., 3) m/s^2, base frame: the uniform line load q = rho A g of each element."""
    R, Le = _beam_geometry(link, link_state)
    g = np.asarray(gravity, float)
    g_local = g @ R                     # (..., 3): R^T g for each gravity vector
    q = (link.material.rho * _props(link, "A"))[:, None] * g_local[..., None, :]
    return elements.rotate_vector(elements.distributed_load(link.element, Le, q), R)
