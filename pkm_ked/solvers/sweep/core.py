"""The batched quasi-static and modal solution of many poses (one chunk of a sweep).

Per chunk of N poses (a leading batch axis everywhere):

1. kinematics, vectorized (:mod:`.batch_kinematics`): platform frames, joint centres and
   frames, limb frames; unreachable poses are flagged;
2. every limb condensed in its own frame onto its platform interface
   (:mod:`.batch_limbs`): a *pose-invariant* limb (its condensed data equal at three
   reference poses — detected by :func:`make_plan`, once per sweep) reuses the condensation
   made at the home pose, only rotated; any other limb (a UPS leg: its internal geometry
   changes with the pose) is re-condensed at every pose, batched over the chunk
   (:mod:`.batch_recondense`), with the per-pose :func:`pkm_ked.assembly.assemble_limb`
   path as the fallback for a pose whose structure differs from the reference;
3. per pose, in one compiled kernel over the chunk (:mod:`.platform_kernel`): the Cartesian
   stiffness K = sum_l P_l^T K_w,l P_l (P_l = blockdiag(R_L, R_L)^T rigid_map(B_l, p_ref)),
   its positive-definiteness test, the platform displacement under the weights
   K u = F_platform - sum_l P_l^T f0_l g_l (g_l the gravity in limb l's frame), every joint
   reaction from the limbs' reaction maps (limb frame, then base and joint frames); then,
   batched, the lowest natural frequencies of the Craig-Bampton model of the limbs (all
   fixed-interface modes: the exact full model; fewer: the reduced model), from the
   reciprocal eigenproblem so that the low frequencies keep full relative accuracy.

For a single pose (:func:`solve_poses`, a batch of one, and :mod:`.recover`, which also
recovers every limb's dof and multipliers from its interface), a pose-invariant limb's
condensation is used only where the limb's geometry in its frame (:func:`limb_signature`) is
the reference's; a given pose on another assembly branch has its limb condensed at that pose.

Status per pose: 0 ``ok``, 1 ``unreachable`` (the loops do not close), 2 ``singular`` (the
closure Jacobian's sigma_min/sigma_max below ``tolerances.singular_rcond``, or the Cartesian
stiffness not positive definite), 3 ``stroke`` (a telescopic joint outside its stroke: a
negative stroke or the rod pulled out; ``message`` names the limb and joint), 4
``joint_limit`` (a joint outside its limits, :mod:`.limits`; ``limit_joint`` names it);
outputs of non-ok poses are NaN.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field, replace

import numpy as np

from ...assembly import assemble, assemble_limb
from ...assembly.dofs import Body
from ...errors import KinematicsError, SolverError
from ...kinematics.state import PoseArrays, pose_arrays
from ...kinematics.telescopic import telescopic_joints
from ...model.robot import DIRECTIONS, RigidLink
from ...model.pose import JointState, LimbState, LinkState
from ...tolerances import tolerances as _tol
from .batch_kinematics import BatchLimb, BatchPoses, hat_b, solve_batch, stacked_joint_frames
from .batch_limbs import FIELDS, LimbCondensed, condense_limb, same_condensed
from .limits import mark_joint_limits

__all__ = ["SweepPlan", "LimbPlan", "make_plan", "solve_chunk", "solve_poses", "solve_posed", "poses_batch", "pose_frames",
           "check_invariance", "limb_signature", "cb_reciprocal",
           "STATUS", "OUTPUTS", "reference_poses"]

STATUS = ("ok", "unreachable", "singular", "stroke", "joint_limit")
OUTPUTS = ("displacement", "reactions", "stiffness", "frequencies")


@dataclass
class LimbPlan:
    """How a limb is treated: ``invariant`` (condensed once, ``condensed`` at home) or
    ``per_pose`` (rebuilt and condensed at every pose); ``n_modes``: fixed-interface modes
    kept (None: all); ``reason``: why per-pose; ``signature``: the invariant limb's
    :func:`limb_signature` at the pose it was condensed at (a pose with another signature,
    e.g. a hand-made pose on another assembly branch, is condensed at that pose)."""

    name: str
    index: int
    invariant: bool
    condensed: LimbCondensed | None
    n_modes: int | None
    reason: str = ""
    signature: np.ndarray | None = None


@dataclass
class SweepPlan:
    """What every chunk needs (picklable: it is sent to worker processes)."""

    robot: object
    limbs: list
    outputs: tuple
    n_modes: int
    joint_keys: tuple
    gravity: np.ndarray
    modal: str
    cb_modes: int | None
    notes: list = field(default_factory=list)
    #: mark poses outside a joint limit (status ``joint_limit``)
    check_limits: bool = True
    #: the platform kernel's tables of the limbs' condensations when all are pose-invariant
    #: (:func:`_tables`; None: built per chunk)
    tables: tuple | None = None


def reference_poses(robot, n: int = 3):
    """Up to ``n`` deterministic reachable poses: home, then points at fixed fractions of
    every independent coordinate's range (the invariance check's poses)."""
    from ...kinematics import solve_pose

    out = []
    try:
        out.append(solve_pose(robot))
    except KinematicsError:  # e.g. a home pose outside a telescopic joint's stroke
        pass
    ps = robot.pose_spec.independent
    for frac in (0.31, 0.67, 0.13, 0.87, 0.5):
        if len(out) >= n:
            break
        coords = {c.name: c.lower + frac * (c.upper - c.lower) for c in ps}
        try:
            out.append(solve_pose(robot, coords))
        except KinematicsError:
            continue
    return out


def make_plan(robot, outputs=OUTPUTS, n_modes: int = 6, *, modal: str = "full",
              cb_modes: int | None = None, invariance: str = "auto", recovery: bool = False) -> SweepPlan:
    """Decide per limb between the condense-once and the per-pose path (see the module doc).

    ``modal``: ``"full"`` (every fixed-interface mode: exact) or ``"reduced"`` (Craig-Bampton
    with ``cb_modes`` fixed-interface modes per limb). ``invariance``: ``"auto"`` (compare the
    condensations at three reference poses), ``"never"`` (always per pose). ``recovery``: the
    pose-invariant limbs' condensations keep their recovery pieces (a single pose's
    nodal solution, :mod:`.recover`; a sweep leaves them out)."""
    outputs = tuple(outputs)
    bad = [o for o in outputs if o not in OUTPUTS]
    if bad:
        raise SolverError(f"unknown sweep outputs {bad}; expected some of {list(OUTPUTS)}")
    if modal not in ("full", "reduced"):
        raise SolverError(f"modal must be 'full' or 'reduced'; got {modal!r}")
    if modal == "reduced" and (cb_modes is None or cb_modes < 0):
        raise SolverError("a reduced modal model needs cb_modes >= 0 fixed-interface modes per limb")
    key = (id(robot), modal, cb_modes, invariance)
    hit = _PLAN_CACHE.get(key)
    if hit is not None and hit[0]() is robot:
        limbs, notes, tables = hit[1]
    else:
        limbs, notes = _plan_limbs(robot, modal, cb_modes, invariance)
        tables = _tables(limbs, [None] * len(limbs)) if all(lp.invariant for lp in limbs) else None
        _PLAN_CACHE[key] = (weakref.ref(robot), (limbs, notes, tables))
    if not recovery:
        limbs = [lp if lp.condensed is None else replace(lp, condensed=lp.condensed.without_recovery())
                 for lp in limbs]
    keys = tuple(j.key for limb in robot.limbs for j in limb.joints)
    return SweepPlan(robot=robot, limbs=list(limbs), outputs=outputs, n_modes=int(n_modes), joint_keys=keys,
                     gravity=np.asarray(robot.gravity, float), modal=modal, cb_modes=cb_modes,
                     notes=list(notes), tables=tables)


#: the limbs' plans per (robot object, modal, cb_modes, invariance): Robots are immutable
#: (like :func:`pkm_ked.kinematics.chain.compile_robot`'s cache), so a second sweep of the same
#: robot reuses its condensations instead of re-assembling the reference poses
_PLAN_CACHE: dict = {}


def _signature_constants(limb):
    """The pose-independent parts of :func:`limb_signature` for ``limb`` (cached per limb
    object: limbs are immutable): per joint its spring stiffness over its largest and its
    rigid and free directions (nj, 3, 6); per rigid link its centre of mass (None if
    massless) and its inertia over its largest (None if zero)."""
    hit = _SIG_CACHE.get(id(limb))
    if hit is not None and hit[0]() is limb:
        return hit[1]
    st = np.array([j.springs.status for j in limb.joints])                      # (nj, 6)
    k = np.where(st == "spring", np.array([j.springs.stiffness for j in limb.joints], float), 0.0)
    ks = np.maximum(np.max(k, axis=1, keepdims=True), 1e-300)
    V = np.stack([k / ks, st == "rigid", st == "free"], axis=1).astype(float)
    rigid = []
    for n, link in enumerate(limb.links):
        if isinstance(link, RigidLink):
            I = np.asarray(link.inertia, float)
            rigid.append((n, np.asarray(link.center_of_mass, float) if link.mass else None,
                          I / float(np.max(np.abs(I))) if np.any(I) else None))
    elastic = np.array([n for n, link in enumerate(limb.links) if not isinstance(link, RigidLink)], int)
    const = (V, rigid, elastic)
    _SIG_CACHE[id(limb)] = (weakref.ref(limb), const)
    return const


_SIG_CACHE: dict = {}


def limb_signature(limb, bl: BatchLimb, i: int) -> np.ndarray:
    """What limb ``limb``'s condensation depends on, in its frame at pose ``i`` of ``bl``, as
    one vector of dimensionless numbers (equal at two poses: the same condensed data): joint
    centres and link ends about the closing joint centre B (over the limb's length), every
    joint's spring, rigid and free subspaces (spring stiffness over the joint's largest,
    which a frame turning within equal directions leaves alone), the elastic links' frames
    (their sections), the rigid links' centre of mass and inertia."""
    V, rigid, elastic = _signature_constants(limb)
    R_L = bl.R_limb[i]
    Rt = R_L.T
    pts = (np.concatenate([bl.p_child[i], bl.link_start[i], bl.link_end[i]]) - bl.p_child[i, -1]) @ R_L
    L = max(float(np.abs(pts).max()) if pts.size else 0.0, 1e-300)
    parts = [pts.ravel() / L]
    # the translational then the rotational springs' R diag(v) R^T, both in one pass
    R = (Rt @ np.concatenate([bl.R_spring[i], bl.R_spring_rot[i]]))[:, None]    # (2 nj, 1, 3, 3)
    Vs = np.concatenate([V[:, :, None, 0:3], V[:, :, None, 3:6]])
    parts.append(((R * Vs) @ np.swapaxes(R, -1, -2)).ravel())
    R_link = Rt @ bl.R_link[i]                                                    # (nl, 3, 3)
    parts.append(R_link[elastic].ravel())  # elastic links: their sections' frames
    for n, com, I in rigid:
        if com is not None:
            parts.append(R_link[n] @ com / L)
        if I is not None:
            parts.append((R_link[n] @ I @ R_link[n].T).ravel())
    return np.concatenate(parts)


#: a pose-invariant limb's condensation is used at a pose whose :func:`limb_signature`
#: (dimensionless) is within this of the plan's: round-off of the pose's frames is ~1e-15,
#: another geometry (another assembly branch of a hand-made pose) differs by O(0.01)
SIGNATURE_TOL = 1e-9


def check_invariance(plan: SweepPlan, bp: BatchPoses) -> None:
    """Make the plan's pose-invariant limbs per-pose (in place) where their
    :func:`limb_signature` at some pose of ``bp`` is not the plan's: given poses (not solved
    by the sweep's kinematics) may lie on another assembly branch than the reference poses."""
    for j, lp in enumerate(plan.limbs):
        if not lp.invariant:
            continue
        limb = plan.robot.limbs[lp.index]
        if not all(np.max(np.abs(limb_signature(limb, bp.limbs[lp.index], i) - lp.signature)) <= SIGNATURE_TOL
                   for i in range(bp.n)):
            plan.limbs[j] = replace(lp, invariant=False, condensed=None,
                                    reason="a given pose has another geometry in the limb's frame")
            plan.tables = None  # the kernel's tables of the plan's limbs: rebuilt per chunk


def _skewed_poses(robot, n: int = 1):
    """Up to ``n`` deterministic reachable poses with every independent coordinate at another
    fraction of its range (golden-ratio steps): reference poses that move all coordinates by
    the same fraction can leave a limb's geometry in its frame unchanged by symmetry (a 3-PRS
    limb whose rod keeps its angle to the rail) while other poses change it."""
    from ...kinematics import solve_pose

    ps = robot.pose_spec.independent
    out = []
    for start in (0.21, 0.43, 0.77):
        if len(out) >= n:
            break
        coords = {c.name: c.lower + ((start + 0.618034 * i) % 1.0) * (c.upper - c.lower) for i, c in enumerate(ps)}
        try:
            out.append(solve_pose(robot, coords))
        except KinematicsError:
            continue
    return out


def _plan_limbs(robot, modal, cb_modes, invariance):
    refs = reference_poses(robot, 3)
    if len(refs) >= 3:
        refs += _skewed_poses(robot)
    limbs = []
    notes = []
    asms = []  # one assembly per reference pose, shared by the limbs
    for p in refs:
        try:
            asms.append((p, assemble(robot, p)))
        except SolverError as err:
            asms.append((p, err))

    def condense_ref(pose, asm, k):
        if isinstance(asm, SolverError):
            raise asm
        sub = asm.limbs[k]
        return condense_limb(sub, asm.p_ref, pose.limb(sub.name).R_base_limb, sub.joints[-1].p, modes=True,
                             recovery=True)

    for k, limb in enumerate(robot.limbs):
        kept = cb_modes if modal == "reduced" else None
        if telescopic_joints(limb):
            # element lengths and the overlap's mass follow the stroke: never pose-invariant
            reason = "telescopic: its element lengths follow the stroke"
            limbs.append(LimbPlan(limb.name, k, False, None, kept, reason))
            notes.append(f"limb {limb.name}: condensed per pose ({reason})")
            continue
        try:
            cond = [condense_ref(p, a, k) for p, a in asms]
        except SolverError as err:
            limbs.append(LimbPlan(limb.name, k, False, None, kept, reason=str(err).splitlines()[0]))
            continue
        inv = invariance == "auto" and len(refs) >= 3 and all(same_condensed(cond[0], c) for c in cond[1:])
        reason = "" if inv else ("its geometry in its frame changes with the pose" if invariance == "auto"
                                 else "invariance detection off")
        sig = limb_signature(limb, poses_batch(robot, refs[:1]).limbs[k], 0) if inv else None
        limbs.append(LimbPlan(limb.name, k, inv, cond[0].truncated(kept) if inv else None, kept, reason, sig))
        notes.append(f"limb {limb.name}: " + ("condensed once in its frame (pose-invariant)" if inv
                                              else f"condensed per pose ({reason})"))
    return limbs, notes


# ------------------------------------------------------------------------------ per pose data

def _limb_state(robot, bp: BatchPoses, k: int, i: int) -> LimbState:
    limb = robot.limbs[k]
    bl = bp.limbs[k]
    joints = tuple(JointState(key=j.key, type=j.type, p_base=bl.p_child[i, n], R_base_parent=bl.R_parent[i, n],
                              R_base_child=bl.R_child[i, n], R_base_spring=bl.R_spring[i, n],
                              R_base_spring_rot=bl.R_spring_rot[i, n], q=np.zeros(0)) for n, j in enumerate(limb.joints))
    links = tuple(LinkState(key=l.key, p_base_start=bl.link_start[i, n], p_base_end=bl.link_end[i, n],
                            R_base_link=bl.R_link[i, n]) for n, l in enumerate(limb.links))
    return LimbState(name=limb.name, joints=joints, links=links, R_base_limb=bl.R_limb[i])


def _stack(items: list[LimbCondensed], N: int, idx: np.ndarray, template: LimbCondensed):
    """Per-pose condensations into arrays (N, ...), NaN where not computed."""
    def arr(name):
        ref = getattr(template, name)
        out = np.full((N,) + ref.shape, np.nan)
        for i, c in zip(idx, items):
            out[i] = getattr(c, name)
        return out

    return {n: arr(n) for n in FIELDS}


#: re-condense the limbs that are not pose-invariant batched (False: the per-pose loop)
BATCHED_RECONDENSE = True


def _recondensed(plan: SweepPlan, lp: LimbPlan, bp: BatchPoses, ok: np.ndarray):
    """The per-pose condensations of a limb that is not pose-invariant, batched
    (:func:`.batch_recondense.recondense_batch`); the poses it leaves (another structure than
    the reference, a factorization it cannot do batched) go through :func:`_per_pose_condensed`.
    Same return values as that."""
    from .batch_recondense import recondense_batch

    rows = np.flatnonzero(ok)
    if rows.size == 0 or not BATCHED_RECONDENSE:
        return _per_pose_condensed(plan, lp, bp, ok)
    try:
        data, done, _ = recondense_batch(plan.robot, lp.index, bp, rows,
                                         modes="frequencies" in plan.outputs, n_modes=lp.n_modes)
    except SolverError:
        return _per_pose_condensed(plan, lp, bp, ok)
    rest = np.zeros_like(ok)
    rest[rows[~done]] = True
    N = bp.n
    out = {}
    for f in FIELDS:
        a = np.full((N,) + data[f].shape[1:], np.nan)
        a[rows[done]] = data[f][done]
        out[f] = a
    if not rest.any():
        return out, np.zeros(0, dtype=int)
    c, failed = _per_pose_condensed(plan, lp, bp, rest)
    if c is not None:
        got = rest.copy()
        got[failed] = False
        for f in FIELDS:
            if c[f].shape[1:] != out[f].shape[1:]:  # pragma: no cover - same truncation both ways
                return _per_pose_condensed(plan, lp, bp, ok)
            out[f][got] = c[f][got]
    if not done.any() and c is None:
        return None, failed
    return out, failed


def limb_condensed_at(plan: SweepPlan, lp: LimbPlan, bp: BatchPoses, i: int, *, modes: bool,
                      recovery: bool = False) -> LimbCondensed:
    """Limb ``lp`` condensed at pose ``i`` of ``bp`` by its own assembly
    (:func:`pkm_ked.assembly.assemble_limb`), truncated to the plan's modes; SolverError
    where it cannot be condensed."""
    robot = plan.robot
    platform = Body(key="platform", kind="platform", first_dof=0, nodes=bp.p_ref[i][None, :])
    sub = assemble_limb(robot, robot.limbs[lp.index], _limb_state(robot, bp, lp.index, i), platform, 6)
    c = condense_limb(sub, bp.p_ref[i], bp.limbs[lp.index].R_limb[i], sub.joints[-1].p, modes=modes,
                      recovery=recovery)
    return c.truncated(lp.n_modes)


def _per_pose_condensed(plan: SweepPlan, lp: LimbPlan, bp: BatchPoses, ok: np.ndarray):
    items, idx, failed = [], [], []
    for i in np.flatnonzero(ok):
        try:
            items.append(limb_condensed_at(plan, lp, bp, i, modes="frequencies" in plan.outputs))
        except SolverError:
            failed.append(i)
            continue
        idx.append(i)
    if not items:
        return None, np.array(failed, dtype=int)
    return _stack(items, bp.n, np.array(idx), items[0]), np.array(failed, dtype=int)


# --------------------------------------------------------------------------------- platform

def _platform_load_mass(robot, bp: BatchPoses, g: np.ndarray):
    """Weight wrench (N, 6) of platform and payloads at p_ref, and their mass (N, 6, 6)."""
    N = bp.n
    R, o, p_ref = bp.R_platform, bp.p_platform, bp.p_ref
    F = np.zeros((N, 6))
    M = np.zeros((N, 6, 6))
    parts = [(robot.platform.mass, robot.platform.center_of_mass, robot.platform.inertia)]
    parts += [(p.mass, p.center_of_mass, p.inertia) for p in robot.payloads]
    for mass, com_local, inertia in parts:
        com = o + np.einsum("nij,j->ni", R, np.asarray(com_local, float))
        r = com - p_ref
        f = mass * g
        F[:, :3] += f
        F[:, 3:] += np.cross(r, f)
        H = hat_b(r)
        I_c = R @ np.asarray(inertia, float) @ np.swapaxes(R, -1, -2)
        M[:, :3, :3] += mass * np.eye(3)
        M[:, :3, 3:] += -mass * H
        M[:, 3:, :3] += mass * H
        rr = np.einsum("ni,ni->n", r, r)
        M[:, 3:, 3:] += I_c + mass * (rr[:, None, None] * np.eye(3) - r[:, :, None] * r[:, None, :])
    return F, M


_COND = ("K_w", "f0", "H", "E", "M_bb", "omega2", "M_eb")


def _broadcast(c: LimbCondensed, N: int) -> dict:
    """A pose-invariant limb's condensation as per-pose (N, ...) read-only views."""
    return {n: np.broadcast_to(getattr(c, n), (N,) + getattr(c, n).shape) for n in _COND}


def _tables(limbs: list, cond: list):
    """The condensed data of the limbs (their :class:`LimbPlan`) as the platform kernel's
    stacked tables (see :mod:`.platform_kernel`): a pose-invariant limb (``cond`` entry None)
    contributes one row, a re-condensed one a row per pose."""
    data = [{n: getattr(lp.condensed, n)[None] for n in ("K_w", "f0", "H", "E")} if c is None else c
            for lp, c in zip(limbs, cond)]
    m = np.array([c["K_w"].shape[0] for c in data])  # rows: 1 or N
    n_l = np.array([c["H"].shape[1] for c in data])
    cat = lambda k, s: np.ascontiguousarray(np.concatenate([c[k].reshape(s) for c in data]), float)  # noqa: E731
    row0 = np.concatenate([[0], np.cumsum(m)[:-1]])
    jrow0 = np.concatenate([[0], np.cumsum(m * n_l)[:-1]])
    return (cat("K_w", (-1, 6, 6)), cat("f0", (-1, 6, 3)), cat("H", (-1, 6, 6)), cat("E", (-1, 6, 3)),
            *(np.asarray(a, np.int64) for a in (row0, (m > 1), jrow0, n_l)))


def _platform(plan: SweepPlan, bp: BatchPoses, cond: list, status: np.ndarray):
    """K (N, 6, 6), u (N, 6), P (N, n_limbs, 6, 6; with frequencies only), reactions in the
    base and spring frames (N, n_joints, 6; None if not asked for) by the compiled kernel
    (:func:`.platform_kernel.platform_solve`); the poses whose K fails the
    positive-definiteness test get status 2 (in place); every pose not ok is NaN."""
    from .platform_kernel import platform_solve

    N, robot = bp.n, plan.robot
    limbs = [bp.limbs[lp.index] for lp in plan.limbs]
    parts = [robot.platform] + list(robot.payloads)
    reactions = "reactions" in plan.outputs
    nj = len(plan.joint_keys) if reactions else 0
    frames = stacked_joint_frames(bp, [lp.index for lp in plan.limbs], springs=reactions)
    keep_P = "frequencies" in plan.outputs
    K, u, P = np.empty((N, 6, 6)), np.empty((N, 6)), np.empty((N if keep_P else 0, len(limbs), 6, 6))
    rb, rj, amb = np.empty((N, nj, 6)), np.empty((N, nj, 6)), np.empty(N, np.bool_)
    st = np.array(status, np.int8)
    tables = plan.tables if plan.tables is not None and all(c is None for c in cond) else _tables(plan.limbs, cond)
    # fresh writable arrays (stack, concatenate, copies): a read-only one would be another
    # compiled signature
    copy = lambda a: np.array(a, float)  # noqa: E731
    platform_solve(st, copy(bp.p_ref), copy(bp.R_platform), copy(bp.p_platform), copy([p.mass for p in parts]),
                   copy([p.center_of_mass for p in parts]).reshape(-1, 3),
                   *frames[:2], copy(plan.gravity), *tables, *frames[2:],
                   float(_tol.zero_eigenvalue_rel), reactions, keep_P, K, u, P, rb, rj, amb)
    amb = np.flatnonzero(amb)
    if amb.size:  # between the two LDL^T bounds: the eigenvalue test itself decides
        st[amb[~_spd_ok(K[amb])]] = 2
    status[:] = st
    for a in (K, u, P, rb, rj):
        if a.shape[0]:
            a[status != 0] = np.nan
    return K, u, P, (rb if reactions else None), (rj if reactions else None)


def _spd_ok(K: np.ndarray) -> np.ndarray:
    d = np.einsum("nii->ni", K)
    good = np.all(d > 0, axis=1) & np.all(np.isfinite(K), axis=(1, 2))
    s = 1.0 / np.sqrt(np.where(d > 0, d, 1.0))
    S = s[:, :, None] * np.where(np.isfinite(K), K, 0.0) * s[:, None, :]
    w = np.linalg.eigvalsh(S)
    return good & (w[:, 0] > _tol.zero_eigenvalue_rel * np.maximum(w[:, -1], 1e-300))


def cb_reciprocal(K: np.ndarray, M_p: np.ndarray, P: list, cond: list, rows: np.ndarray):
    """The Craig-Bampton model of the poses ``rows`` as the reciprocal standard eigenproblem
    A y = mu y (mu = 1/omega^2): with the Cartesian stiffness K = L L^T (N, 6, 6), the
    platform's mass ``M_p`` (N, 6, 6) at the reference point, the interface maps ``P`` (per
    limb (N, 6, 6)) and the limbs' Craig-Bampton data ``cond`` (per limb ``M_bb``, ``omega2``,
    ``M_eb`` with a leading pose axis), in the coordinates x = [L^T u_ref; sqrt(omega2) eta]:

        A = [[L^-1 M00 L^-T, L^-1 M_eb^T / sqrt(omega2)], [., diag(1/omega2)]],
        M00 = M_p + sum_l P_l^T M_bb,l P_l,  M_eb = [M_eb,l P_l]_l.

    Returns ``(A (Nr, n_tot, n_tot), L^-1 (Nr, 6, 6), sizes)`` (``sizes``: the limbs' modes
    kept, n_tot = 6 + sum(sizes))."""
    Nr = rows.size
    sizes = [c["omega2"].shape[-1] for c in cond]
    n_tot = 6 + sum(sizes)
    M00 = M_p[rows].copy()
    for Pl, c in zip(P, cond):
        Pr = Pl[rows]
        M00 += np.swapaxes(Pr, -1, -2) @ c["M_bb"][rows] @ Pr
    L = np.linalg.cholesky(K[rows])
    Li = np.linalg.inv(L)
    A = np.zeros((Nr, n_tot, n_tot))
    A[:, :6, :6] = Li @ M00 @ np.swapaxes(Li, -1, -2)
    o = 6
    for Pl, c, m in zip(P, cond, sizes):
        if m == 0:
            continue
        w = np.sqrt(c["omega2"][rows])  # (Nr, m)
        Meb = c["M_eb"][rows] @ Pl[rows]  # (Nr, m, 6)
        B = Li @ np.swapaxes(Meb, -1, -2) / w[:, None, :]  # (Nr, 6, m)
        A[:, :6, o:o + m] = B
        A[:, o:o + m, :6] = np.swapaxes(B, -1, -2)
        A[:, np.arange(o, o + m), np.arange(o, o + m)] = 1.0 / c["omega2"][rows]
        o += m
    return A, Li, sizes


#: mu / mu_max of the reciprocal problem at or below which a mode is massless (an infinite
#: frequency)
MASSLESS_MU_REL = 1e-12


def _frequencies(plan: SweepPlan, K: np.ndarray, M_p: np.ndarray, P: list, cond: list, rows: np.ndarray):
    """Lowest plan.n_modes frequencies (len(rows), n) of the Craig-Bampton model."""
    n_out = plan.n_modes
    Nr = rows.size
    out = np.full((Nr, n_out), np.nan)
    if Nr == 0:
        return out
    A, _, sizes = cb_reciprocal(K, M_p, P, cond, rows)
    n_tot = 6 + sum(sizes)
    if n_out > n_tot:
        raise SolverError(f"{n_out} natural frequencies asked for, but the sweep's modal model has only "
                          f"{n_tot} dof (6 platform + {n_tot - 6} limb modes); ask for at most {n_tot}"
                          + (" or keep more fixed-interface modes per limb (cb_modes)" if plan.modal == "reduced" else ""))
    mu = np.linalg.eigvalsh(A)[:, ::-1][:, :n_out]
    massive = mu > MASSLESS_MU_REL * np.maximum(mu[:, :1], 1e-300)
    if not massive.all():
        n_have = int(massive.sum(axis=1).min())
        raise SolverError(f"{n_out} natural frequencies asked for, but at some poses the model has only "
                          f"{n_have} dof with mass (the others are massless: their frequencies are infinite); "
                          f"ask for at most {n_have} or give the massless bodies a mass (pkm-ked check names them)")
    out[:, :] = np.sqrt(1.0 / mu) / (2.0 * np.pi)
    return out


def base_outputs(bp: BatchPoses, status: np.ndarray, limit_joint: np.ndarray) -> dict:
    """The per-pose outputs every chunk has: status, coordinates, limit joint, rcond, messages;
    an unreachable pose keeps nothing of its failed solve (NaN coordinates and rcond)."""
    out = {"status": status, "coords": bp.coords.copy(), "message": bp.messages,
           "limit_joint": limit_joint, "rcond": bp.rcond.copy()}
    out["coords"][status == 1] = np.nan
    out["rcond"][status == 1] = np.nan
    return out


def _nothing_solved(plan: SweepPlan, bp: BatchPoses, status: np.ndarray, limit_joint: np.ndarray) -> dict:
    """The outputs of a chunk in which no pose is ok: every output NaN."""
    from .executors import output_layout

    out = base_outputs(bp, status, limit_joint)
    for key, (shape, dtype) in output_layout(plan, bp.n).items():
        if key not in out:
            out[key] = np.full(shape, np.nan, dtype)
    return out


def solve_chunk(plan: SweepPlan, ind: np.ndarray) -> dict:
    """Solve N poses (independent coordinates ``ind`` (N, n_ind), SI) batched. Returns arrays:
    ``status`` (N,) int8 (index into :data:`STATUS`), ``coords`` (N, 6), ``displacement``
    (N, 6), ``stiffness`` (N, 6, 6), ``reaction_base`` / ``reaction_joint`` (N, n_joints, 6),
    ``frequencies`` (N, n_modes) — those asked for in ``plan.outputs``."""
    # the links' states only where a limb is rebuilt per pose (the condense-once limbs and the
    # platform read the joints' frames alone); the chunk's outputs keep nothing of bp's frames
    bp = solve_batch(plan.robot, ind, limbs="joints" if all(lp.invariant for lp in plan.limbs) else "all",
                     reuse=True)
    status = np.where(bp.reached, 0, 1).astype(np.int8)
    status[(status == 0) & ~(bp.rcond >= _tol.singular_rcond)] = 2
    if bp.stroke is not None:
        status[(status == 0) & bp.stroke] = STATUS.index("stroke")
    limit_joint = mark_joint_limits(plan, bp, status, bp.messages, STATUS.index("joint_limit"))
    return solve_posed(plan, bp, status, limit_joint)


def pose_frames(robot, pose) -> PoseArrays:
    """The stacked states (:class:`pkm_ked.kinematics.state.PoseArrays`) of ``pose``: those
    its solve left, else gathered from its limbs' states (SolverError where a limb's state
    does not have the robot's joints and links)."""
    arrays = pose_arrays(robot, pose)
    if arrays is not None:
        return arrays
    states = [pose.limb(limb.name) for limb in robot.limbs]
    joints, links, jr, lr = [], [], [], []
    for limb, ls in zip(robot.limbs, states):
        if len(ls.links) != len(limb.links) or len(ls.joints) != len(limb.joints):
            raise SolverError(f"limb {limb.name!r}: the pose has {len(ls.joints)} joints and {len(ls.links)} "
                              f"links, the robot {len(limb.joints)} and {len(limb.links)}")
        jr.append((len(joints), len(joints) + len(ls.joints)))
        lr.append((len(links), len(links) + len(ls.links)))
        joints += ls.joints
        links += ls.links
    nj, nl = len(joints), len(links)
    arr = lambda items, f, shape: np.array([f(x) for x in items], float).reshape(shape)  # noqa: E731
    return PoseArrays(names=tuple(limb.name for limb in robot.limbs), P=arr(joints, lambda j: j.p_base, (nj, 3)), R_parent=arr(joints, lambda j: j.R_base_parent, (nj, 3, 3)),
                   R_child=arr(joints, lambda j: j.R_base_child, (nj, 3, 3)),
                   R_t=arr(joints, lambda j: j.R_base_spring, (nj, 3, 3)),
                   R_r=arr(joints, lambda j: j.R_base_spring_rot, (nj, 3, 3)),
                   start=arr(links, lambda k: k.p_base_start, (nl, 3)), end=arr(links, lambda k: k.p_base_end, (nl, 3)),
                   R_link=arr(links, lambda k: k.R_base_link, (nl, 3, 3)),
                   R_limb=arr(states, lambda s: s.R_base_limb, (len(states), 3, 3)), joint_range=tuple(jr),
                   link_range=tuple(lr))


def poses_batch(robot, poses, frames: list | None = None, checked: bool = False) -> BatchPoses:
    """The :class:`.batch_kinematics.BatchPoses` of solved single poses (a list of
    :class:`pkm_ked.pose.Pose`): the frames the core takes, on a leading axis of len(poses)
    (writable copies of each pose's :func:`pose_frames`, or of ``frames``, one per pose, where
    the caller has them); the loop-closure unknowns and joint variables, which the core does
    not use, are left out (empty). ``checked``: the poses were checked against the robot
    (:func:`pkm_ked.assembly.synthesis.check_pose`) by the caller."""
    from ...assembly.synthesis import check_pose
    from ...kinematics.chain import compile_robot

    if not checked:
        for pose in poses:
            check_pose(robot, pose)
    frs = [pose_frames(robot, p) for p in poses] if frames is None else frames
    N = len(poses)
    P, R_parent, R_child, R_t, R_r, start, end, R_link, R_limb = (
        np.stack([getattr(fr, f) for fr in frs]) for f in ("P", "R_parent", "R_child", "R_t", "R_r", "start", "end", "R_link", "R_limb"))
    limbs = []
    for li, (limb, (a, b), (c, d)) in enumerate(zip(robot.limbs, frs[0].joint_range, frs[0].link_range)):
        p_child, R_s = P[:, a:b], R_t[:, a:b]
        limbs.append(BatchLimb(name=limb.name, p_parent=np.full_like(p_child, np.nan), p_child=p_child,
                               R_parent=R_parent[:, a:b], R_child=R_child[:, a:b],
                               R_mid=np.full_like(R_s, np.nan), R_spring=R_s, R_spring_rot=R_r[:, a:b],
                               q=np.zeros((N, 0)), link_start=start[:, c:d], link_end=end[:, c:d],
                               R_link=R_link[:, c:d], R_limb=R_limb[:, li]))
    ps = robot.pose_spec
    st = lambda f: np.array([f(p) for p in poses], float)  # noqa: E731
    return BatchPoses(spec=compile_robot(robot), ind=st(lambda p: [p.coords[c.name] for c in ps.independent]),
                      coords=st(lambda p: [p.coords[n] for n in ps.names]), x=np.zeros((N, 0)),
                      p_platform=st(lambda p: p.p_base_platform), R_platform=st(lambda p: p.R_base_platform),
                      p_ref=st(lambda p: p.p_base_reference), reached=np.ones(N, bool),
                      residual=np.array([p.closure_residual for p in poses], float), rcond=np.ones(N),
                      limbs=limbs, messages={})


def solve_poses(robot, poses, outputs=OUTPUTS, n_modes: int = 6) -> dict:
    """The core's outputs (see :func:`solve_chunk`) at solved poses (a list of
    :class:`pkm_ked.pose.Pose`): the single-pose API's road into the batched core. The poses
    were checked by their solve (reach, limits, stroke); status 2 marks a pose whose
    structure the core cannot solve (a mechanism, a condensation that fails)."""
    plan = make_plan(robot, outputs, n_modes)
    plan.check_limits = False
    bp = poses_batch(robot, poses)
    check_invariance(plan, bp)
    return solve_posed(plan, bp, np.zeros(bp.n, np.int8), np.full(bp.n, -1, np.int16))


def solve_posed(plan: SweepPlan, bp: BatchPoses, status: np.ndarray, limit_joint: np.ndarray) -> dict:
    """The statics, stiffness, reactions and frequencies of the poses ``bp`` whose ``status``
    (N,) is 0 (updated in place where a pose turns out singular); see :func:`solve_chunk`."""
    robot = plan.robot
    N = bp.n
    ok = status == 0
    if not ok.any():  # nothing to assemble (and no condensation to take shapes from)
        return _nothing_solved(plan, bp, status, limit_joint)
    cond = []
    for lp in plan.limbs:
        if lp.invariant:
            cond.append(None)  # the plan's condensation, the same for every pose
            continue
        c, failed = _recondensed(plan, lp, bp, ok)
        if failed.size:
            status[failed] = 2
            ok = status == 0
        if c is None:  # no pose of the chunk condensed: NaN data of the right shapes
            nj = len(robot.limbs[lp.index].joints)
            c = {"K_w": np.full((N, 6, 6), np.nan), "f0": np.full((N, 6, 3), np.nan),
                 "H": np.full((N, nj, 6, 6), np.nan), "E": np.full((N, nj, 6, 3), np.nan),
                 "M_bb": np.full((N, 6, 6), np.nan), "omega2": np.zeros((N, 0)),
                 "M_eb": np.zeros((N, 0, 6))}
            status[ok] = 2
            ok = status == 0
        cond.append(c)
    K, u, P, rb, rj = _platform(plan, bp, cond, status)
    ok = status == 0
    rows = np.flatnonzero(ok)
    out = base_outputs(bp, status, limit_joint)
    if "displacement" in plan.outputs:
        out["displacement"] = u
    if "stiffness" in plan.outputs:
        out["stiffness"] = K
    if "reactions" in plan.outputs:
        out["reaction_base"] = rb
        out["reaction_joint"] = rj
    if "frequencies" in plan.outputs:
        f = np.full((N, plan.n_modes), np.nan)
        M_p = _platform_load_mass(robot, bp, plan.gravity)[1]
        data = [_broadcast(lp.condensed, N) if c is None else c for lp, c in zip(plan.limbs, cond)]
        f[rows] = _frequencies(plan, K, M_p, [P[:, l] for l in range(len(data))], data, rows)
        out["frequencies"] = f
    return out


__all__ += ["DIRECTIONS"]
