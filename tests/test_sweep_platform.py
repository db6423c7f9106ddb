"""The compiled platform solve of the sweep core (pkm_ked.solvers.sweep.platform_kernel):
chunk-size independence, symmetry of K, the platform's balance, and its positive-definiteness
test against the eigenvalue test it stands for."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pkm_ked.kinematics import solve_pose
from pkm_ked.solvers.sweep import core
from pkm_ked.solvers.sweep.core import make_plan, solve_chunk
from pkm_ked.topology import load_robot

from sweep_helpers import random_ind

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
ALL = ("displacement", "reactions", "stiffness", "frequencies")
# Sprint Z3: every limb pose-invariant; polishing: some re-condensed per pose
NAMES = ("sprint_z3", "polishing_5dof")


@pytest.fixture(scope="module", params=NAMES)
def robot(request):
    return load_robot(str(ROBOTS / f"{request.param}.yaml"))


def test_a_pose_gets_the_same_bits_in_any_chunk(robot):
    ind = random_ind(robot, 100, 5)
    plan = make_plan(robot, ALL, 6)
    big = solve_chunk(plan, ind)
    assert np.all(big["status"] == 0)
    for i in (0, 37, 99):
        one = solve_chunk(plan, ind[i:i + 1])
        for k in ("displacement", "stiffness", "reaction_base", "reaction_joint"):
            assert np.array_equal(one[k][0], big[k][i]), (k, i)


def test_stiffness_symmetric_and_reactions_balance_the_platform(robot):
    """K == K^T exactly; the platform-side joints' reactions (the wrench of each limb's last
    link on the platform, at the joint centre) moved to the reference point, plus the weights
    of platform and payloads there, sum to zero (the platform's equilibrium at the
    undeformed pose: the linear theory)."""
    ind = random_ind(robot, 20, 11)
    out = solve_chunk(make_plan(robot, ("displacement", "reactions", "stiffness"), 6), ind)
    assert np.all(out["status"] == 0)
    K = out["stiffness"]
    assert np.array_equal(K, np.swapaxes(K, -1, -2))
    names = [c.name for c in robot.pose_spec.independent]
    g = np.asarray(robot.gravity, float)
    last = np.cumsum([len(limb.joints) for limb in robot.limbs]) - 1
    for i in range(len(ind)):
        pose = solve_pose(robot, dict(zip(names, ind[i])))
        p_ref, R, o = pose.p_base_reference, pose.R_base_platform, pose.p_base_platform
        total = np.zeros(6)
        f_scale = m_scale = 0.0
        for mass, com in [(robot.platform.mass, robot.platform.center_of_mass)] + \
                [(p.mass, p.center_of_mass) for p in robot.payloads]:
            f = mass * g
            total += np.concatenate([f, np.cross(o + R @ np.asarray(com, float) - p_ref, f)])
        for limb, j in zip(robot.limbs, last):
            w = out["reaction_base"][i, j]
            B = pose.limb(limb.name).joints[-1].p_base
            total += np.concatenate([w[:3], w[3:] + np.cross(B - p_ref, w[:3])])
            f_scale = max(f_scale, np.linalg.norm(w[:3]))
            m_scale = max(m_scale, np.linalg.norm(w[3:]), np.linalg.norm(B - p_ref) * np.linalg.norm(w[:3]))
        # round-off (measured: 7e-15 of the force scale, 4e-15 of the moment scale)
        assert np.max(np.abs(total[:3])) <= 1e-12 * f_scale, (total, f_scale)
        assert np.max(np.abs(total[3:])) <= 1e-12 * m_scale, (total, m_scale)


def test_positive_definite_test_equals_the_eigenvalue_test(monkeypatch):
    """With the zero-eigenvalue tolerance moved onto the poses' own eigenvalue ratios (so that
    some pass, some fail and some fall between the kernel's two LDL^T bounds), the kernel's
    status is the eigenvalue test's (core._spd_ok) on the same K, and failing poses are NaN."""
    robot = load_robot(str(ROBOTS / "sprint_z3.yaml"))
    ind = random_ind(robot, 200, 17)
    plan = make_plan(robot, ("displacement", "reactions", "stiffness"), 6)
    K = solve_chunk(plan, ind)["stiffness"]
    d = np.sqrt(np.einsum("nii->ni", K))
    w = np.linalg.eigvalsh(K / d[:, :, None] / d[:, None, :])
    ratio = w[:, 0] / w[:, -1]
    for q in (0.2, 0.5, 0.8):
        eps = float(np.quantile(ratio, q))
        monkeypatch.setattr(core, "_tol", dataclasses.replace(core._tol, zero_eigenvalue_rel=eps))
        expect = core._spd_ok(K)
        out = solve_chunk(plan, ind)
        assert 0 < expect.sum() < len(ind)
        assert np.array_equal(out["status"] == 0, expect)
        assert np.all(out["status"][~expect] == core.STATUS.index("singular"))
        for k in ("displacement", "stiffness", "reaction_base", "reaction_joint"):
            assert np.all(np.isnan(out[k][~expect])) and not np.any(np.isnan(out[k][expect])), k


def test_pure_python_kernels_give_the_compiled_numbers(tmp_path):
    """PKM_KED_JIT=0 (a fresh process) runs the loop-closure kernel's and platform_kernel's
    source as plain Python: the same scalar operations in the same order as the compiled
    kernels, so the same outputs to round-off (Sprint Z3: every limb condense-once; polishing:
    limbs re-condensed per pose)."""
    import os
    import subprocess
    import sys

    from pkm_ked.solvers.sweep import platform_kernel

    if not platform_kernel.JIT:
        pytest.skip("the compiled kernel is disabled here (PKM_KED_JIT=0)")
    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "python.npz"
    code = (
        "import sys, numpy as np\n"
        f"sys.path.insert(0, {str(Path(__file__).resolve().parent)!r})\n"
        "from pkm_ked.solvers.sweep import platform_kernel\n"
        "from pkm_ked.solvers.sweep.core import make_plan, solve_chunk\n"
        "from pkm_ked.topology import load_robot\n"
        "from sweep_helpers import random_ind\n"
        "from pkm_ked.kinematics import kernel\n"
        "assert not platform_kernel.JIT and not hasattr(kernel._newton_kernel, 'py_func')\n"
        "res = {}\n"
        f"for name in {NAMES!r}:\n"
        f"    robot = load_robot({str(ROBOTS)!r} + '/' + name + '.yaml')\n"
        f"    r = solve_chunk(make_plan(robot, {ALL!r}, 6), random_ind(robot, 6, 11))\n"
        "    res.update({name + '/' + k: v for k, v in r.items() if k != 'message'})\n"
        f"np.savez({str(out)!r}, **res)\n")
    env = dict(os.environ, PKM_KED_JIT="0", PYTHONPATH=str(root), OPENBLAS_NUM_THREADS="1")
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=str(root))
    ref = np.load(out)
    for name in NAMES:
        robot = load_robot(str(ROBOTS / f"{name}.yaml"))
        ours = solve_chunk(make_plan(robot, ALL, 6), random_ind(robot, 6, 11))
        assert np.all(ours["status"] == 0)
        for k in ("status", "displacement", "stiffness", "reaction_base", "reaction_joint", "frequencies"):
            a, b = ours[k], ref[f"{name}/{k}"]
            scale = np.max(np.abs(a), axis=tuple(range(1, a.ndim)), keepdims=True) if a.ndim > 1 else 1.0
            np.testing.assert_allclose(a / scale, b / scale, rtol=0, atol=1e-13, err_msg=f"{name} {k}")
