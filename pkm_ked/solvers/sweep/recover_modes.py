"""The modes of one pose through the batched core, and their shapes over every dof.

The core (:mod:`.core`) condenses each limb in its frame onto its platform interface with all
its fixed-interface modes (:mod:`.batch_limbs`, ``modal="full"``): the Craig-Bampton basis of
a limb, its constraint modes ``X_w`` and every fixed-interface mode ``Psi`` (those of zero
mass left out: they carry no inertia and are decoupled from the rest), spans the limb's
whole null space of its rigid constraints, so the Craig-Bampton model of the robot is the
whole assembly's modal problem in other coordinates — exact, not a reduction. Its lowest
modes come from the reciprocal problem (:func:`.core.cb_reciprocal`, the same problem the
sweeps' frequencies solve); the shapes are recovered over the assembly's dof: the platform's
u_ref, and per limb u_s = X_w w + Psi eta (w = P_l u_ref, limb frame), rotated back to the
base frame block by block, placed in the order of :func:`pkm_ked.assembly.assemble`.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import scipy.linalg as sla

from ...assembly.dofs import rigid_map
from ...assembly.synthesis import _limb_bodies
from ...kinematics.spring_frames import spring_block
from .core import MASSLESS_MU_REL, _platform_load_mass, cb_reciprocal, solve_posed
from .recover import LimbPart, _to_base, single_pose_plan

__all__ = ["modal_core", "modal_structure"]


def modal_structure(robot, pose) -> SimpleNamespace:
    """What a modal result reads of the assembly at ``pose``: ``pose``, ``limbs`` (a
    :class:`.recover.LimbPart` per limb: its bodies in the assembly's dof numbering, by the
    assembly's own function) and ``n_dofs`` (the joints' couplings, which the statics' results
    need, are left out)."""
    dof, limbs = 6, []
    for limb in robot.limbs:
        bodies = tuple(_limb_bodies(limb, pose.limb(limb.name), dof))
        n = sum(b.n_dofs for b in bodies)
        limbs.append(LimbPart(limb.name, dof, n, bodies))
        dof += n
    return SimpleNamespace(pose=pose, limbs=tuple(limbs), n_dofs=dof)


def modal_core(robot, pose, n: int, dense_max: int | None):
    """The ``n`` lowest modes of ``robot`` at ``pose`` by the core's exact Craig-Bampton model
    (see the module doc). ``dense_max``: the core is used only when the whole assembly's
    reduced problem has at most this many dof (None: any size) or ``n`` is within one of it
    (where :func:`pkm_ked.solvers.modal.modes_of` solves it dense too).

    Returns ``(structure, omega2 (n,) rad^2/s^2, Phi (n_dof, n))``: mass-normalized shapes
    (Phi^T M Phi = I) in the assembly's dof order, base frame, structure
    :func:`modal_structure`'s; or None where the core refuses and the whole assembly
    decides: a limb it cannot condense, a stiffness it finds singular, more modes asked for
    than the model has dof, a model for the sparse solver, a mode of (nearly) zero mass
    among the lowest."""
    got = single_pose_plan(robot, pose, ("stiffness", "frequencies"), n)
    if got is None:
        return None
    plan, bp = got
    n_r = 6 + sum(lp.condensed.n_internal for lp in plan.limbs)  # the assembly's reduced dof
    if n > n_r or (dense_max is not None and n_r > dense_max and n < n_r - 1):
        return None
    plan.outputs = ("stiffness",)  # the modes are solved below, with their vectors
    out = solve_posed(plan, bp, np.zeros(1, np.int8), np.full(1, -1, np.int16))
    if out["status"][0] != 0:
        return None
    P = []
    for lp in plan.limbs:
        bl = bp.limbs[lp.index]
        R_L = bl.R_limb[0]
        # the interface of :mod:`.batch_limbs`: w = blockdiag(R_L, R_L)^T rigid_map(B, p_ref) u_ref
        P.append((spring_block(R_L, R_L).T @ rigid_map(bl.p_child[0, -1], bp.p_ref[0]))[None])
    cond = [{f: getattr(lp.condensed, f)[None] for f in ("M_bb", "omega2", "M_eb")} for lp in plan.limbs]
    M_p = _platform_load_mass(robot, bp, plan.gravity)[1]
    A, Li, sizes = cb_reciprocal(out["stiffness"], M_p, P, cond, np.zeros(1, int))
    n_tot = A.shape[-1]
    if n > n_tot:  # fewer dof with mass than asked for
        return None
    mu, Y = sla.eigh(A[0], subset_by_index=[n_tot - n, n_tot - 1])
    mu, Y = mu[::-1], Y[:, ::-1]
    if not mu[0] > 0.0 or np.any(mu <= MASSLESS_MU_REL * mu[0]):
        return None
    # x = [L^T u_ref; sqrt(omega2) eta] has x^T M x = mu for orthonormal y: mass-normalized
    # shapes are y / sqrt(mu) in those coordinates
    Y = Y / np.sqrt(mu)
    u_ref = Li[0].T @ Y[:6]
    parts, o = [u_ref], 6
    for lp, m, Pl in zip(plan.limbs, sizes, P):
        c = lp.condensed
        eta = Y[o:o + m] / np.sqrt(c.omega2)[:, None]
        o += m
        parts.append(_to_base(bp.limbs[lp.index].R_limb[0], c.X_w @ (Pl[0] @ u_ref) + c.Psi @ eta))
    st = modal_structure(robot, pose)
    Phi = np.concatenate(parts)
    if Phi.shape[0] != st.n_dofs:
        return None
    return st, 1.0 / mu, Phi
