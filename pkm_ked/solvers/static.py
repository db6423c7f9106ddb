"""Quasi-static solution: deflections, joint reactions, equilibrium residuals.

K u = F subject to the rigid constraints C u = 0 is solved exactly on the constraints' null
space (:mod:`pkm_ked.assembly.system`); the Lagrange multipliers then follow from
C^T lambda = F - K u (least squares on C C^T, exact for a consistent system). The reaction of
joint j (the wrench its parent body exerts on its child at the joint centre) is
``-blockdiag(R_s, R_s) (k * delta + lambda)`` with delta the relative displacement in the
spring frame. Every body's equilibrium (applied loads + reactions of the joints where it is
the child - those where it is the parent) is checked and reported.

:func:`solve_static` solves a pose by the batched sweep core with a batch of one and recovers
the whole solution from it (:mod:`pkm_ked.solvers.sweep.recover`); the same results
(:func:`static_result`) as the whole assembly's (:func:`solve_load`), to round-off.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..assembly import Assembly, assemble, reduce
from ..assembly.dofs import rigid_map
from ..assembly.tables import cross_rows, joint_table, node_layout
from ..assembly.synthesis import _vector6, check_pose, point3
from ..errors import SolverError
from ..tolerances import tolerances as _tol
from ..results.static import RESIDUAL_LENGTH_M, BodyResidual, LimbNodes, Reaction, StaticResult

__all__ = ["solve_static", "solve_load", "load_vector", "static_result", "reactions_from", "body_equilibrium"]


def load_vector(asm: Assembly, *, gravity=True, wrench=None, point=None) -> np.ndarray:
    """The load vector (n,): weights (``gravity`` True: the robot's; a 3-vector: that
    acceleration of gravity, base frame, m/s^2; False/None: none) plus an external wrench
    [Fx, Fy, Fz, Mx, My, Mz] (N, N*m, base frame) on the platform at ``point`` (base frame,
    default the reference point)."""
    F = np.zeros(asm.n_dofs)
    g = _gravity(asm.robot, gravity)
    if g is not None:
        F += asm.gravity_load(g)
    w = _platform_wrench(asm.p_ref, wrench, point)
    if w is not None:
        F[:6] += w
    return F


def _gravity(robot, gravity) -> np.ndarray | None:
    """The acceleration of gravity (3,) (m/s^2, base frame) of ``gravity`` (True: the robot
    file's; False/None: none, returned as None; else a 3-vector)."""
    if gravity is True:
        return np.asarray(robot.gravity, dtype=float)
    if gravity is None or gravity is False:
        return None
    from ..guards import real_vector

    g = real_vector(gravity, 3, "gravity", "True, False or an acceleration vector, m/s^2, base frame")
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise SolverError(f"gravity must be True, False or 3 finite numbers (m/s^2, base "
                          f"frame); got {gravity!r}")
    return g


def _platform_wrench(p_ref, wrench, point) -> np.ndarray | None:
    """The platform's load (6,) about the reference point ``p_ref`` of ``wrench`` at ``point``
    (see :func:`load_vector`), None without a wrench."""
    if wrench is None:
        if point is not None:
            raise SolverError("a point was given without a wrench")
        return None
    w = _vector6(wrench, "wrench")
    return w if point is None else rigid_map(point3(point), p_ref).T @ w


def _multipliers(asm: Assembly, u: np.ndarray, F: np.ndarray) -> np.ndarray:
    C = asm.C
    if C.shape[0] == 0:
        return np.zeros(0)
    r = F - asm.K @ u
    CCt = sp.csc_matrix(C @ C.T)
    lam = splu(CCt).solve(C @ r)
    if not np.all(np.isfinite(lam)):
        raise SolverError("the constraint forces are not finite")
    return lam


def _reaction_parts(tab, u: np.ndarray, lam: np.ndarray):
    """Per joint (nj, 6): the springs' and the rigid directions' parts of the wrench of the
    parent on the child (spring frames, signs as ``-(k * delta + lambda)``'s terms), that
    wrench in the spring frames and in the base frame."""
    spring = np.where(tab.spring, tab.k * tab.deltas(u), 0.0)
    cons = np.zeros_like(spring)
    rig = tab.rows >= 0
    cons[rig] = lam[tab.rows[rig]]
    local = -(spring + cons)
    return spring, cons, local, np.einsum("jab,jb->ja", tab.T, local)


def _reactions(tab, spring, cons, local, base) -> dict:
    P, R_t, R_r = tab.p.copy(), tab.R_t.copy(), tab.R_r.copy()
    spring, cons = -spring, -cons
    return {key: Reaction(key=key, point=P[j], force=base[j, :3], moment=base[j, 3:], force_local=local[j, :3],
                          moment_local=local[j, 3:], R_base_joint=R_t[j], spring=spring[j], constraint=cons[j],
                          R_base_joint_rot=R_r[j])
            for j, key in enumerate(tab.keys)}


def reactions_from(asm: Assembly, u: np.ndarray, lam: np.ndarray) -> dict:
    """Joint key -> :class:`Reaction` for displacements ``u`` and multipliers ``lam``."""
    tab = joint_table(asm)
    return _reactions(tab, *_reaction_parts(tab, u, lam))


def _applied(lay, F: np.ndarray) -> np.ndarray:
    """The resultant (nb, 6) of every body's nodal loads about its origin (curvature loads
    do no work on rigid motions and are left out)."""
    x = F[lay.dof6]
    r = lay.nodes - lay.origins[lay.body]
    f = np.add.reduceat(x[:, :3], lay.start, axis=0)
    m = np.add.reduceat(x[:, 3:6], lay.start, axis=0) + np.add.reduceat(cross_rows(r, x[:, :3]), lay.start, axis=0)
    return np.concatenate([f, m], axis=1)


def _balance(lay, tab, W: np.ndarray, applied: np.ndarray) -> np.ndarray:
    """Every body's out-of-balance wrench (nb, 6) about its origin: ``applied`` (nb, 6) plus
    the joints' wrenches ``W`` (nj, 6) (parent on child, base frame, at the joint centres)
    on their children less those on their parents."""
    o = lay.origins
    nb = o.shape[0]
    # each joint's wrench moved to its child's origin and to its parent's (ground: none),
    # summed per body by the incidence matrices (nb, nj)
    on = np.concatenate([W, W])
    arms = np.concatenate([tab.p - o[tab.child], tab.p - o[np.maximum(tab.parent, 0)]])
    on[:, 3:] += cross_rows(arms, on[:, :3])
    bodies = np.arange(nb)[:, None]
    inc = np.concatenate([bodies == tab.child[None, :], -1.0 * (bodies == tab.parent[None, :])], axis=1)
    return applied + inc @ on


def _residuals(lay, res: np.ndarray) -> dict:
    O = lay.origins
    return {key: BodyResidual(key=key, point=O[i], force=res[i, :3], moment=res[i, 3:])
            for i, key in enumerate(lay.keys)}


def body_equilibrium(asm: Assembly, reactions: dict, F: np.ndarray) -> dict:
    """Every body's out-of-balance wrench for given reactions and loads.

    ``reactions``: joint key -> :class:`Reaction` or a (6,) base-frame wrench (force,
    moment) at the joint centre, of the parent on the child — e.g. a published table, for
    an audit. ``F`` (n,): the applied load vector. Returns body key -> :class:`BodyResidual`
    about the body's origin (the platform: its reference point).
    """
    tab, lay = joint_table(asm), node_layout(asm)
    W = np.array([r.wrench if isinstance(r, Reaction) else np.asarray(r, dtype=float).reshape(6)
                  for r in (reactions[key] for key in tab.keys)], float).reshape(len(tab.keys), 6)
    return _residuals(lay, _balance(lay, tab, W, _applied(lay, F)))


def _limb_nodes(lay, u: np.ndarray) -> dict:
    disp = u[lay.dof6]
    out = {}
    for name, a, b, labels, curv in lay.limbs:
        out[name] = LimbNodes(limb=name, labels=labels, positions=lay.nodes[a:b].copy(), displacements=disp[a:b],
                              curvatures=None if curv is None else np.where(curv >= 0, u[curv], np.nan))
    return out


def _norms(v: np.ndarray) -> np.ndarray:
    """Row norms (n,) of (n, 3) vectors."""
    return np.sqrt(np.einsum("ij,ij->i", v, v))


def solve_load(asm: Assembly, F, system=None) -> StaticResult:
    """Solve the assembled robot under the load vector ``F`` (n,) (see :func:`load_vector`,
    :meth:`Assembly.nodal_load`); ``system``: a :func:`pkm_ked.assembly.reduce` of ``asm`` to
    reuse. Raises SolverError for a mechanism or a non-finite or unbalanced solution."""
    F = np.asarray(F, dtype=float)
    if F.shape != (asm.n_dofs,) or not np.all(np.isfinite(F)):
        raise SolverError(f"the load vector must have {asm.n_dofs} finite entries; got shape {F.shape}")
    system = reduce(asm) if system is None else system
    u = system.solve(F)
    return static_result(asm, u, _multipliers(asm, u, F), F)


def static_result(asm, u: np.ndarray, lam: np.ndarray, F: np.ndarray) -> StaticResult:
    """The :class:`StaticResult` of a solution: displacements ``u`` (n,) and multipliers
    ``lam`` (m,) under loads ``F`` (n,), in the dof and row order of ``asm`` (an
    :class:`Assembly` or a :class:`pkm_ked.solvers.sweep.recover.PoseStructure`): reactions,
    every body's equilibrium, nodal displacements. Raises SolverError for a non-finite or
    unbalanced solution."""
    tab, lay = joint_table(asm), node_layout(asm)
    spring, cons, local, base = _reaction_parts(tab, u, lam)
    reactions = _reactions(tab, spring, cons, local, base)
    applied_all = _applied(lay, F)
    res = _balance(lay, tab, base, applied_all)
    bodies = _residuals(lay, res)
    ip = lay.keys.index("platform")
    fres = math.sqrt(float(res[ip, :3] @ res[ip, :3]))
    mres = math.sqrt(float(res[ip, 3:] @ res[ip, 3:]))
    eq = max(fres, mres / RESIDUAL_LENGTH_M)
    applied = applied_all[ip].copy()
    # the force and moment norms of every reaction and every body's residual at once
    nj = base.shape[0]
    norms = _norms(np.concatenate([base, res]).reshape(-1, 3)).reshape(-1, 2)
    per = np.maximum(norms[:, 0], norms[:, 1] / RESIDUAL_LENGTH_M)
    scale = max(math.sqrt(float(applied[:3] @ applied[:3])),
                math.sqrt(float(applied[3:] @ applied[3:])) / RESIDUAL_LENGTH_M,
                float(np.max(per[:nj], initial=0.0)), float(np.max(np.abs(F), initial=0.0)))
    worst = float(np.max(per[nj:], initial=0.0))
    if not (math.isfinite(fres) and math.isfinite(mres) and math.isfinite(worst) and np.isfinite(u).all()
            and np.isfinite(lam).all()):
        raise SolverError("the static solution is not finite; check the robot's springs and "
                              "sections for extreme values")
    if scale > 0 and worst > _tol.reject_unbalanced_rel * scale:
        bad = max(bodies.values(), key=lambda b: b.norm)
        raise SolverError(f"the static solution does not balance body {bad.key!r}: residual "
                          f"{bad.norm:.3g} N against loads of {scale:.3g} N (an ill-conditioned "
                          "stiffness: check for extreme spring or section values)")
    return StaticResult(pose=asm.pose, platform_displacement=u[:6].copy(), reactions=reactions,
                        nodes=_limb_nodes(lay, u), applied_wrench=applied,
                        equilibrium_residual=eq, equilibrium_force_residual=fres,
                        equilibrium_moment_residual=mres, body_residuals=bodies, u=u,
                        multipliers=lam, load_scale=float(scale))


def solve_static(robot, pose, gravity=True, wrench=None, point=None) -> StaticResult:
    """Quasi-static deflections and joint reactions of ``robot`` at ``pose``.

    ``gravity``: True (the robot file's gravity), False (none), or a 3-vector (m/s^2, base
    frame). ``wrench``: [Fx, Fy, Fz, Mx, My, Mz] (N, N*m, base frame) on the platform at
    ``point`` (base frame, m; default the platform reference point). Returns a
    :class:`pkm_ked.results.static.StaticResult`. A near-singular pose (see
    :func:`pkm_ked.kinematics.jacobian.warn_near_singular`) gets a PkmKedWarning with its
    condition number.

    Solved by the batched core with a batch of one (:mod:`pkm_ked.solvers.sweep.recover`:
    the limbs condensed in their frames, the platform solved on them, every limb recovered
    from its interface); where the core refuses (a limb it cannot condense on its own, a
    stiffness it finds singular, a solution that does not balance), the whole assembly is
    solved instead, which names the mechanism or the ill-conditioning.
    """
    from ..kinematics.jacobian import warn_near_singular
    from .sweep.recover import static_core

    g = _gravity(robot, gravity)
    check_pose(robot, pose)
    load = _platform_wrench(np.asarray(pose.p_base_reference, float), wrench, point)
    res = None
    try:
        got = static_core(robot, pose, np.zeros(3) if g is None else g, load)
        if got is not None:
            res = static_result(*got)
    except SolverError:
        res = None
    if res is None:
        asm = assemble(robot, pose)
        res = solve_load(asm, load_vector(asm, gravity=gravity, wrench=wrench, point=point))
    warn_near_singular(robot, pose)
    return res
