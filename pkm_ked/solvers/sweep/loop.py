"""The reference path of a sweep: every pose solved on its own with the single-pose API
(:func:`pkm_ked.kinematics.solve_pose`, :func:`pkm_ked.solvers.static.solve_load`,
:func:`pkm_ked.solvers.condense.platform_stiffness`, :func:`pkm_ked.solvers.modal.modes_of`), one
assembly and one factorization per pose. Same output arrays as :func:`.core.solve_chunk`."""

from __future__ import annotations

import numpy as np

from ...errors import KinematicsError, SolverError

__all__ = ["solve_chunk_loop"]


def solve_chunk_loop(plan, ind: np.ndarray) -> dict:
    from ...assembly import assemble, reduce
    from ..condense import platform_stiffness
    from ...kinematics import compile_robot, joint_limit_violations, solve_pose
    from ...kinematics.jacobian import _at
    from ...tolerances import tolerances as _tol
    from .batch_kinematics import _rcond_frobenius
    from .core import STATUS
    from ..modal import modes_of
    from ..static import load_vector, solve_load

    robot = plan.robot
    names = [c.name for c in robot.pose_spec.independent]
    ind = np.asarray(ind, float).reshape(-1, len(names))
    N = ind.shape[0]
    nj = len(plan.joint_keys)
    status = np.zeros(N, np.int8)
    coords = np.full((N, 6), np.nan)
    u = np.full((N, 6), np.nan)
    K = np.full((N, 6, 6), np.nan)
    rb = np.full((N, nj, 6), np.nan)
    rj = np.full((N, nj, 6), np.nan)
    f = np.full((N, plan.n_modes), np.nan)
    messages = {}
    limit_joint = np.full(N, -1, np.int16)
    rcond = np.full(N, np.nan)
    pose_names = robot.pose_spec.names
    spec = compile_robot(robot)
    for i in range(N):
        try:
            pose = solve_pose(robot, dict(zip(names, ind[i])), check_range=False)
        except KinematicsError as err:
            status[i] = STATUS.index(err.code) if err.code in STATUS else 1
            messages[i] = str(err).splitlines()[0]
            continue
        coords[i] = [pose.coords[n] for n in pose_names]
        rcond[i] = _rcond_frobenius(_at(spec, pose)[1].Jx(spec)[None])[0]
        if not rcond[i] >= _tol.singular_rcond:
            status[i] = 2
            messages[i] = f"singular: closure Jacobian rcond {rcond[i]:.3g}"
            continue
        bad = joint_limit_violations(robot, pose) if getattr(plan, "check_limits", True) else []
        if bad:
            status[i] = STATUS.index("joint_limit")
            limit_joint[i] = plan.joint_keys.index(bad[0].joint)
            messages[i] = f"pose outside a joint limit: limb {bad[0].limb!r}: " + bad[0].describe()
            continue
        try:
            asm = assemble(robot, pose)
            system = reduce(asm)
            if "displacement" in plan.outputs or "reactions" in plan.outputs:
                res = solve_load(asm, load_vector(asm), system=system)
                u[i] = res.platform_displacement
                for k, key in enumerate(plan.joint_keys):
                    r = res.reactions[key]
                    rb[i, k] = r.wrench
                    rj[i, k] = np.concatenate([r.force_local, r.moment_local])
            if "stiffness" in plan.outputs:
                K[i] = platform_stiffness(system)
            if "frequencies" in plan.outputs:
                f[i] = modes_of(asm, plan.n_modes).frequencies_hz
        except SolverError as err:
            status[i] = 2
            messages[i] = str(err).splitlines()[0]
            u[i], K[i], rb[i], rj[i], f[i] = np.nan, np.nan, np.nan, np.nan, np.nan
    out = {"status": status, "coords": coords, "message": messages, "limit_joint": limit_joint,
           "rcond": rcond}
    if "displacement" in plan.outputs:
        out["displacement"] = u
    if "stiffness" in plan.outputs:
        out["stiffness"] = K
    if "reactions" in plan.outputs:
        out["reaction_base"], out["reaction_joint"] = rb, rj
    if "frequencies" in plan.outputs:
        out["frequencies"] = f
    return out
