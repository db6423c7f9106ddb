"""Helpers shared by the sweep tests: random poses and the batched-vs-per-pose comparison."""

from __future__ import annotations

import numpy as np

from pkm_ked.solvers.condense import cartesian_stiffness
from pkm_ked.kinematics import solve_pose
from pkm_ked.solvers.modal import modes
from pkm_ked.solvers.static import solve_static


def random_ind(robot, n, seed):
    """(n, n_independent) uniform random independent coordinates within the file's ranges."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(c.lower, c.upper, n) for c in robot.pose_spec.independent])


def loop_differences(robot, plan, out, ind, with_modes=False) -> dict:
    """Worst relative differences between a batched chunk result ``out`` (of ``plan`` at the
    coordinates ``ind``) and the single-pose API: displacement ``u`` (translations and
    rotations on their own scales), reactions ``r`` (base and joint frames), stiffness ``K``,
    frequencies ``f``."""
    names = [c.name for c in robot.pose_spec.independent]
    worst = {"u": 0.0, "r": 0.0, "K": 0.0, "f": 0.0}
    for i in range(len(ind)):
        pose = solve_pose(robot, dict(zip(names, ind[i])))
        s = solve_static(robot, pose)
        u = s.platform_displacement
        for sl in (slice(0, 3), slice(3, 6)):
            worst["u"] = max(worst["u"], np.max(np.abs(out["displacement"][i, sl] - u[sl])) / np.max(np.abs(u[sl])))
        W = np.array([s.reactions[k].wrench for k in plan.joint_keys])
        Wj = np.array([np.concatenate([s.reactions[k].force_local, s.reactions[k].moment_local])
                       for k in plan.joint_keys])
        for a, b in ((out["reaction_base"][i], W), (out["reaction_joint"][i], Wj)):
            for sl in (slice(0, 3), slice(3, 6)):
                scale = max(np.max(np.abs(W[:, sl])), 1e-300)
                worst["r"] = max(worst["r"], np.max(np.abs(a[:, sl] - b[:, sl])) / scale)
        K = cartesian_stiffness(robot, pose)
        worst["K"] = max(worst["K"], np.max(np.abs(out["stiffness"][i] - K)) / np.max(np.abs(K)))
        if with_modes:
            f = modes(robot, pose, 6).frequencies_hz
            worst["f"] = max(worst["f"], np.max(np.abs(out["frequencies"][i] - f) / f))
    return worst
