"""One pose through the batched core, and the whole nodal solution recovered from it.

The core (:mod:`.core`) solves the platform on the limbs' condensations (each limb in its
frame, :mod:`.batch_limbs`). For a single pose the limbs are then recovered from their
interface: limb l's interface displacement is w = P_l u_ref (limb frame, at its closing
joint), its dof u_s = X_w w + X_g g_L, rotated back to the base frame block by block with R_L, and its rigid constraints'
multipliers lambda = L_w w + L_g g_L (frame-free: one per constraint row). Placed in the
order of :func:`pkm_ked.assembly.assemble` — platform dof first, then limb after limb (each
limb's dof in the order of its :class:`pkm_ked.assembly.LimbSubstructure`), the constraint
rows limb after limb (a limb's joint rows in joint and direction order, then its zero-twist
rows) — they are the assembly's u and multipliers, to round-off, without assembling it.
:class:`PoseStructure` carries what the results need of the assembly (bodies, nodes, joint
couplings), built from the pose by the assembly's own functions.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...assembly.dofs import Body, rigid_map
from ...assembly.joints import couple
from ...assembly.synthesis import _limb_bodies
from ...errors import SolverError
from ...kinematics.spring_frames import spring_block
from .batch_limbs import condensed_row
from .core import _platform_load_mass, check_invariance, limb_condensed_at, make_plan, poses_batch, solve_posed

__all__ = ["PoseStructure", "LimbPart", "pose_structure", "single_pose_plan", "recover_limbs", "static_core"]


@dataclass(frozen=True)
class LimbPart:
    """A limb's bodies in the assembly's numbering: dof ``first_dof`` .. + ``n_dofs``."""

    name: str
    first_dof: int
    n_dofs: int
    bodies: tuple


@dataclass(frozen=True)
class PoseStructure:
    """The assembly's structure at a pose without its matrices (the fields of
    :class:`pkm_ked.assembly.Assembly` that the results read): ``platform`` and ``bodies``
    (platform first), ``joints`` (:class:`pkm_ked.assembly.joints.JointCoupling`, limb by limb,
    constraint rows numbered as the assembly's), ``limbs`` (:class:`LimbPart`), ``n_dofs``,
    ``n_rows`` (constraint rows)."""

    pose: object
    n_dofs: int
    n_rows: int
    platform: Body
    bodies: tuple
    joints: tuple
    limbs: tuple

    @property
    def p_ref(self) -> np.ndarray:
        return self.platform.nodes[0]


def pose_structure(robot, pose, limb_rows) -> PoseStructure:
    """The :class:`PoseStructure` of ``robot`` at ``pose``; ``limb_rows[k]``: the constraint
    rows of limb k (its joints' rigid directions first, in joint and direction order, as
    :func:`pkm_ked.assembly.assemble_limb` numbers them, then its zero-twist rows)."""
    platform = Body(key="platform", kind="platform", first_dof=0,
                    nodes=np.asarray(pose.p_base_reference, float)[None, :])
    dof, row0 = 6, 0
    bodies, joints, limbs = [platform], [], []
    for limb, m in zip(robot.limbs, limb_rows):
        ls = pose.limb(limb.name)
        lb = _limb_bodies(limb, ls, dof)
        last = len(limb.joints) - 1
        r = row0
        for k, (joint, js) in enumerate(zip(limb.joints, ls.joints)):
            jc = couple(joint, js, limb.name, k, None if k == 0 else lb[k - 1], platform if k == last else lb[k])
            rows = np.full(6, -1)
            rig = np.flatnonzero(jc.rigid_mask)
            rows[rig] = r + np.arange(rig.size)
            r += rig.size
            joints.append(replace(jc, constraint_rows=rows))
        if r - row0 > m:
            raise SolverError(f"limb {limb.name!r}: {r - row0} rigid joint directions, {m} constraint rows")
        n = sum(b.n_dofs for b in lb)
        limbs.append(LimbPart(limb.name, dof, n, tuple(lb)))
        bodies += lb
        dof += n
        row0 += m
    return PoseStructure(pose=pose, n_dofs=dof, n_rows=row0, platform=platform, bodies=tuple(bodies),
                         joints=tuple(joints), limbs=tuple(limbs))


def single_pose_plan(robot, pose, outputs, n_modes: int = 6):
    """The core's plan and :class:`.batch_kinematics.BatchPoses` for one solved ``pose``, every
    limb's condensation at the pose with its recovery pieces (a limb that is not
    pose-invariant condensed at this pose, so that the plan treats it as a batch of one).
    None when a limb cannot be condensed on its own (the caller assembles the whole robot)."""
    from .batch_recondense import recondense_batch

    modes = "frequencies" in outputs
    plan = make_plan(robot, outputs, n_modes, recovery=True)
    plan.check_limits = False
    bp = poses_batch(robot, [pose])
    check_invariance(plan, bp)
    for j, lp in enumerate(plan.limbs):
        if lp.invariant:
            continue
        try:
            data, done, nz = recondense_batch(robot, lp.index, bp, np.zeros(1, int), modes=modes,
                                              n_modes=lp.n_modes, recovery=True)
            if done[0]:
                limb = robot.limbs[lp.index]
                c = condensed_row(data, 0, limb.name, tuple(jt.key for jt in limb.joints), nz)
            else:  # another structure than the cached one: the limb's own assembly
                c = limb_condensed_at(plan, lp, bp, 0, modes=modes, recovery=True)
        except SolverError:
            return None
        plan.limbs[j] = replace(lp, invariant=True, condensed=c)
        plan.tables = None  # the kernel's tables were of the plan's limbs
    return plan, bp


def _to_base(R_L: np.ndarray, x_local: np.ndarray) -> np.ndarray:
    """Limb-frame dof (n_s,) -> base frame: every 3-block rotated by R_L."""
    return (x_local.reshape(-1, 3) @ R_L.T).ravel()


def recover_limbs(plan, bp, u_ref: np.ndarray, g: np.ndarray):
    """Every limb's dof from the platform displacement ``u_ref`` (6,) at the reference point
    (base frame) under gravity ``g`` (3,) (m/s^2, base frame). Returns per limb the interface
    displacement w (6,) and gravity g_L (3,) (limb frame) and its dof u_s (n_s,) (base frame)."""
    out = []
    for lp in plan.limbs:
        c = lp.condensed
        bl = bp.limbs[lp.index]
        R_L = bl.R_limb[0]
        # the interface of :mod:`.batch_limbs`: w = blockdiag(R_L, R_L)^T rigid_map(B, p_ref) u_ref
        w = spring_block(R_L, R_L).T @ (rigid_map(bl.p_child[0, -1], bp.p_ref[0]) @ u_ref)
        g_l = R_L.T @ g
        out.append((w, g_l, _to_base(R_L, c.X_w @ w + c.X_g @ g_l)))
    return out


def _multipliers(plan, bp, st: PoseStructure, u: np.ndarray, rec) -> np.ndarray:
    """The multipliers (m,) in the assembly's row order. A limb's are L_w w + L_g g_L; for a
    limb condensed at another pose (pose-invariant), the rows of a joint whose spring frame
    turns in the limb frame (a rail's directions against a rod that swings) are not
    invariant: a joint's rigid-direction rows are taken from its reaction instead (the
    pose-invariant H w + E g_L in the limb frame, turned into the joint's spring frames,
    less its springs' part: the definition of :func:`pkm_ked.solvers.static.reactions_from`
    solved for the multipliers); the zero-twist rows keep L_w w + L_g g_L."""
    lam = []
    joints = iter(st.joints)
    row0 = 0
    for lp, (w, g_l, _) in zip(plan.limbs, rec):
        c = lp.condensed
        la = c.L_w @ w + c.L_g @ g_l
        R_L = bp.limbs[lp.index].R_limb[0]
        R6 = spring_block(R_L, R_L)
        for j in range(len(c.joint_keys)):
            jc = next(joints)
            rig = jc.constraint_rows >= 0
            if rig.any():
                local = jc.T().T @ (R6 @ (c.H[j] @ w + c.E[j] @ g_l))
                spring = np.where(jc.spring_mask, jc.stiffness * (jc.G @ u[jc.cols]), 0.0)
                la[jc.constraint_rows[rig] - row0] = (-local - spring)[rig]
        row0 += la.shape[0]
        lam.append(la)
    return np.concatenate([np.zeros(0)] + lam)


def static_core(robot, pose, g: np.ndarray, platform_load: np.ndarray | None):
    """The static solution at ``pose`` by the core: gravity ``g`` (3,) m/s^2 base frame,
    ``platform_load`` (6,) an external wrench on the platform about its reference point (or
    None). Returns ``(structure, u, multipliers, F)`` in the assembly's order, or None where
    the core refuses (a limb it cannot condense, a stiffness it finds singular)."""
    got = single_pose_plan(robot, pose, ("displacement", "stiffness"))
    if got is None:
        return None
    plan, bp = got
    plan.gravity = np.asarray(g, float)
    out = solve_posed(plan, bp, np.zeros(1, np.int8), np.full(1, -1, np.int16))
    if out["status"][0] != 0:
        return None
    u_ref = out["displacement"][0]
    F_p = _platform_load_mass(robot, bp, plan.gravity)[0][0]
    if platform_load is not None:
        u_ref = u_ref + np.linalg.solve(out["stiffness"][0], platform_load)
        F_p = F_p + platform_load
    rec = recover_limbs(plan, bp, u_ref, plan.gravity)
    st = pose_structure(robot, pose, [lp.condensed.L_w.shape[0] for lp in plan.limbs])
    u = np.concatenate([u_ref] + [x for _, _, x in rec])
    if u.size != st.n_dofs:
        raise SolverError(f"the recovered solution has {u.size} dof, the structure {st.n_dofs}")
    F_s = [_to_base(bp.limbs[lp.index].R_limb[0], lp.condensed.F_s @ g_l) for lp, (_, g_l, _) in zip(plan.limbs, rec)]
    F = np.concatenate([F_p] + F_s)
    return st, u, _multipliers(plan, bp, st, u, rec), F

