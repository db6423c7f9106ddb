"""Bodies and their degrees of freedom; the rigid map from a body's dof to a point.

Dof numbering of an assembled robot (all displacements small, base frame, SI):

* dof 0..5: the platform, ``(dx, dy, dz, rx, ry, rz)`` of its reference point;
* then limb after limb, link after link: an elastic link with n elements has n + 1 nodes
  of 6 dof ``(u, v, w, rx, ry, rz)`` each (9 for ``"curvature-18"``: ``+ (kx, ky, kz)``, the
  curvature triple, also in the base frame), node-major from the link's start joint; a
  rigid link has one node of 6 dof at its start joint's centre.

The ground has no dof. A body's displacement field is evaluated at a point ``p`` by
:func:`point_map`: a node at ``p`` contributes the identity on its six displacement dof; a
rigid body (platform, rigid link), or an elastic link at a point that is not one of its
nodes (the nearest node then carries a rigid arm), gives u(p) = u_n + theta_n x (p - p_n).
The rigid arm occurs at a prismatic joint whose stroke is the gap between the cylinder's
end and the piston's start (the kinematics ends the links at the P joint's frame origins):
the overlap of cylinder and piston is taken as rigid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..rotations import cross3, hat

__all__ = ["Body", "hat", "rigid_map", "point_map", "move_wrench", "NODE_TOL_M"]

#: a point within this distance (m) of a node is that node
NODE_TOL_M = 1e-9


def rigid_map(p, p_n) -> np.ndarray:
    """(6, 6) map of a rigid body's node dof at ``p_n`` to the displacement at ``p``:
    [[I, -hat(p - p_n)], [0, I]] (u(p) = u_n + theta x (p - p_n)); base frame."""
    A = np.eye(6)
    A[:3, 3:] = -hat(np.asarray(p, float) - np.asarray(p_n, float))
    return A


def move_wrench(w, p_from, p_to) -> np.ndarray:
    """A wrench (force, moment) acting at ``p_from`` as the equivalent wrench about ``p_to``:
    the moment gains (p_from - p_to) x force. Equals ``rigid_map(p_from, p_to).T @ w``."""
    w = np.asarray(w, dtype=float)
    out = w.copy()
    # cross3: every body's equilibrium moves each joint's wrench, where np.cross's set-up
    # dominates for one 3-vector
    out[3:] = w[3:] + cross3(np.asarray(p_from, float) - np.asarray(p_to, float), w[:3])
    return out


@dataclass(frozen=True)
class Body:
    """One body of the assembled model.

    ``key``: ``"platform"`` or the link's key (``"<limb>.<link>"``). ``kind``: ``"platform"``,
    ``"rigid"`` or ``"elastic"``. ``first_dof``: its first global dof; its dof are
    ``first_dof + arange(n_nodes * node_dofs)``, node-major. ``nodes``: (n_nodes, 3) node
    positions, base frame, m. ``element``: the beam kind of an elastic link, else None.
    ``limb``: the limb's name (None for the platform); ``link_index``: index in ``limb.links``.
    """

    key: str
    kind: Literal["platform", "rigid", "elastic"]
    first_dof: int
    nodes: np.ndarray
    node_dofs: int = 6
    limb: str | None = None
    link_index: int | None = None
    element: str | None = None

    @property
    def n_nodes(self) -> int:
        return int(self.nodes.shape[0])

    @property
    def n_dofs(self) -> int:
        return self.n_nodes * self.node_dofs

    @property
    def dofs(self) -> np.ndarray:
        return self.first_dof + np.arange(self.n_dofs)

    def node_dof(self, node: int) -> np.ndarray:
        """Global indices of the six displacement dof (u v w rx ry rz) of ``node``."""
        if node < 0:
            node += self.n_nodes
        return self.first_dof + node * self.node_dofs + np.arange(6)

    def curvature_dof(self, node: int) -> np.ndarray:
        """Global indices of the curvature dof (kx ky kz, base frame) of ``node`` (9-dof nodes)."""
        if self.node_dofs != 9:
            raise ValueError(f"body {self.key!r} has no curvature dof")
        if node < 0:
            node += self.n_nodes
        return self.first_dof + node * 9 + 6 + np.arange(3)

    @property
    def origin(self) -> np.ndarray:
        """The point this body's residual wrenches are reported about: its first node (for the
        platform: the reference point)."""
        return self.nodes[0]


def point_map(body: Body, p) -> tuple[np.ndarray, np.ndarray]:
    """The displacement (6,) of ``body`` at point ``p`` (base frame) as ``A @ u[cols]``.

    Returns ``(cols, A)`` with ``cols`` six global dof indices and ``A`` (6, 6).
    """
    p = np.asarray(p, dtype=float)
    dist = np.linalg.norm(body.nodes - p, axis=1)
    n = int(np.argmin(dist))
    cols = body.node_dof(n)
    if body.kind == "elastic" and dist[n] <= NODE_TOL_M:
        return cols, np.eye(6)
    return cols, rigid_map(p, body.nodes[n])
