"""Joint couplings: relative displacement in the spring frame, springs, rigid constraints.

Joint k of a limb connects its parent body (the ground for the first joint, else link k-1)
to its child body (link k, or the platform for the closing joint) at the joint centre p.
The relative displacement (6,) of the child with respect to the parent at p, in the spring
frame, is

    delta = blockdiag(R_t^T, R_r^T) (u_child(p) - u_parent(p)) = G @ u[cols]

with R_t = ``JointState.R_base_spring`` (the translations' frame) and R_r =
``JointState.R_base_spring_rot`` (the rotations'). Direction k (tx, ty, tz, rx, ry, rz) is a spring
(energy 1/2 k_k delta_k^2), rigid (the exact constraint delta_k = 0, a Lagrange multiplier
lambda_k), or free (nothing). The wrench the parent exerts on the child at p is
``-(k * delta + lambda)`` in the spring frames, ``blockdiag(R_t, R_r)`` times that in the
base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics.spring_frames import spring_block
from ..model.robot import DIRECTIONS
from .dofs import Body, point_map

__all__ = ["JointCoupling", "couple"]


@dataclass(frozen=True)
class JointCoupling:
    """One joint of the assembled model (see the module docstring).

    ``cols``: global dof the relative displacement depends on; ``G`` (6, len(cols)) its map,
    spring frames (``R_base_spring`` the translations', ``R_base_spring_rot`` the rotations'). ``status`` and ``stiffness`` per direction (as ``SpringSet``).
    ``constraint_rows[k]``: the row of the global constraint matrix that holds rigid
    direction k, -1 for spring and free directions (set by the assembly).
    """

    key: str
    limb: str
    index: int
    type: str
    parent: Body | None
    child: Body
    p: np.ndarray
    R_base_spring: np.ndarray
    R_base_spring_rot: np.ndarray
    status: tuple[str, ...]
    stiffness: np.ndarray
    cols: np.ndarray
    G: np.ndarray
    constraint_rows: np.ndarray

    @property
    def closing(self) -> bool:
        return self.child.kind == "platform"

    @property
    def spring_mask(self) -> np.ndarray:
        return np.array([s == "spring" for s in self.status])

    @property
    def rigid_mask(self) -> np.ndarray:
        return np.array([s == "rigid" for s in self.status])

    @property
    def free_mask(self) -> np.ndarray:
        return np.array([s == "free" for s in self.status])

    def T(self) -> np.ndarray:
        """blockdiag(R_t, R_r): spring-frame wrench or displacement -> base frame."""
        return spring_block(self.R_base_spring, self.R_base_spring_rot)

    def stiffness_matrix(self) -> np.ndarray:
        """G^T diag(k) G over ``cols`` (springs only)."""
        k = np.where(self.spring_mask, self.stiffness, 0.0)
        return self.G.T @ (k[:, None] * self.G)

    def rigid_rows(self) -> np.ndarray:
        """The constraint rows (n_rigid, len(cols)): delta_k = 0 for each rigid k."""
        return self.G[self.rigid_mask]

    def directions(self, mask) -> list[str]:
        return [d for d, m in zip(DIRECTIONS, mask) if m]


def couple(joint, joint_state, limb_name: str, index: int, parent: Body | None,
           child: Body) -> JointCoupling:
    """Build the coupling of ``joint`` (a :class:`pkm_ked.model.robot.Joint`) at its pose state."""
    p = np.asarray(joint_state.p_base, dtype=float)
    R_t = np.asarray(joint_state.R_base_spring, dtype=float)
    R_r = np.asarray(joint_state.R_base_spring_rot, dtype=float)
    T = spring_block(R_t, R_r)
    c_cols, A_c = point_map(child, p)
    if parent is None:
        cols, A = c_cols, A_c
    else:
        p_cols, A_p = point_map(parent, p)
        cols = np.concatenate([c_cols, p_cols])
        A = np.hstack([A_c, -A_p])
    G = T.T @ A
    status = tuple(joint.springs.status)
    k = np.asarray(joint.springs.stiffness, dtype=float)
    return JointCoupling(key=joint.key, limb=limb_name, index=index, type=joint.type,
                         parent=parent, child=child, p=p, R_base_spring=R_t, R_base_spring_rot=R_r, status=status,
                         stiffness=np.where(np.array([s == "spring" for s in status]), k, 0.0),
                         cols=cols, G=G, constraint_rows=np.full(6, -1))
