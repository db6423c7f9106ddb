"""Mass properties of links: analytic for elastic links from their sections, and from meshes.

An elastic link is a chain of prismatic elements of equal length L_e = L / n along the beam
from the start joint's centre to the end joint's centre. Element e (section A, Iy, Iz, density
rho) has mass m_e = rho A L_e and, about its own centre of mass, in its element frame
(x along the beam):

    Ixx = rho L_e (Iy + Iz)                   (the section's polar term)
    Iyy = rho L_e Iy + m_e L_e² / 12          (section term + thin-rod term)
    Izz = rho L_e Iz + m_e L_e² / 12

(``Iy = ∫ z² dA``, so rho L_e Iy is the section's share of ∫ (x² + z²) dm.) The link's
inertia is the sum of the elements' rotated into the link frame and moved to the link's centre
of mass by the parallel-axis theorem. Units: kg, m, kg·m².
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .robot import ElasticLink, RigidLink

__all__ = ["MassProperties", "elastic_link_inertia", "rigid_link_inertia", "mesh_inertia", "combine",
           "relative_difference", "overlap_inertia"]


@dataclass(frozen=True)
class MassProperties:
    """``mass`` kg; ``center_of_mass`` (3,) m and ``inertia`` (3, 3) kg·m² about the centre of
    mass, both in the frame the properties were computed in (named by the caller)."""

    mass: float
    center_of_mass: np.ndarray
    inertia: np.ndarray


def _parallel_axis(m: float, d: np.ndarray) -> np.ndarray:
    """Inertia of a point mass m at offset d about the origin: m (|d|² 1 - d dᵀ)."""
    return m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))


def combine(parts: list[MassProperties]) -> MassProperties:
    """Mass properties of rigidly joined parts given in one frame."""
    m = sum(p.mass for p in parts)
    if m <= 0.0:
        return MassProperties(0.0, np.zeros(3), np.zeros((3, 3)))
    c = sum(p.mass * np.asarray(p.center_of_mass) for p in parts) / m
    I = sum(np.asarray(p.inertia) + _parallel_axis(p.mass, np.asarray(p.center_of_mass) - c) for p in parts)
    return MassProperties(float(m), np.asarray(c, float), np.asarray(I, float))


def elastic_link_inertia(link: ElasticLink, end: np.ndarray, R_link_elem: np.ndarray) -> MassProperties:
    """Analytic mass properties of an elastic link, in its link frame.

    ``end`` (3,): the end joint's centre in the link frame (m), the beam starting at the origin;
    ``R_link_elem`` (3, 3): the element frame (x along the beam) in the link frame.
    """
    end = np.asarray(end, float)
    R = np.asarray(R_link_elem, float)
    n = link.n_elements
    L_e = float(np.linalg.norm(end)) / n
    rho = link.material.rho
    parts = []
    for e, s in enumerate(link.sections):
        m = rho * s.A * L_e
        rod = m * L_e * L_e / 12.0
        I_elem = np.diag([rho * L_e * (s.Iy + s.Iz), rho * L_e * s.Iy + rod, rho * L_e * s.Iz + rod])
        parts.append(MassProperties(m, end * ((e + 0.5) / n), R @ I_elem @ R.T))
    return combine(parts)


def overlap_inertia(link: ElasticLink, overlap):
    """Mass properties of the part of a telescopic rod inside its cylinder (rigid overlap).

    ``link``: the rod (its first element's section and its material); ``overlap``: the
    length inside the cylinder, m (scalar or array (n,)). The part is a prismatic body on the
    element x axis from -overlap to 0 (the gland at the origin). Returns ``(mass, c, I)``:
    kg (n,), centre of mass (n, 3) m and inertia about it (n, 3, 3) kg·m², element frame
    (the same formulas as :func:`elastic_link_inertia`); scalars give (), (3,), (3, 3)."""
    L = np.asarray(overlap, float)
    s = link.sections[0]
    rho = link.material.rho
    m = rho * s.A * L
    c = np.zeros(L.shape + (3,))
    c[..., 0] = -0.5 * L
    rod = m * L * L / 12.0
    I = np.zeros(L.shape + (3, 3))
    I[..., 0, 0] = rho * L * (s.Iy + s.Iz)
    I[..., 1, 1] = rho * L * s.Iy + rod
    I[..., 2, 2] = rho * L * s.Iz + rod
    return m, c, I


def rigid_link_inertia(link: RigidLink) -> MassProperties:
    """A rigid link's given mass properties (child frame of the joint before it = link frame)."""
    return MassProperties(float(link.mass), np.asarray(link.center_of_mass, float), np.asarray(link.inertia, float))


def mesh_inertia(mesh, density: float) -> MassProperties:
    """Mass properties of a closed triangle mesh of uniform ``density`` (kg/m³), mesh frame
    (trimesh's volume integrals)."""
    mp = mesh.mass_properties
    scale = density / mp.density if mp.density else density
    return MassProperties(float(mp.mass * scale), np.asarray(mp.center_mass, float),
                          np.asarray(mp.inertia, float) * scale)


def relative_difference(a: MassProperties, b: MassProperties) -> dict[str, float]:
    """Relative differences of b from a: ``mass``; ``inertia``, the largest entry difference
    over the largest principal moment of a; ``principal``, the largest relative difference of
    the sorted principal moments (each over its own size, so the small axial moment of a
    slender beam counts fully); ``center_of_mass``, the offset over the size sqrt(tr I / m)."""
    dm = abs(b.mass - a.mass) / a.mass
    wa = np.linalg.eigvalsh(a.inertia)
    wb = np.linalg.eigvalsh(b.inertia)
    dI = float(np.max(np.abs(b.inertia - a.inertia))) / float(np.max(np.abs(wa)))
    dp = float(np.max(np.abs(wb - wa) / np.abs(wa)))
    size = float(np.sqrt(np.trace(a.inertia) / a.mass))
    dc = float(np.linalg.norm(np.asarray(b.center_of_mass) - a.center_of_mass)) / size
    return {"mass": dm, "inertia": dI, "principal": dp, "center_of_mass": dc}
