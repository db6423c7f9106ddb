"""Craig-Bampton (pkm_ked.solvers.craig_bampton): exact with every mode, upper bounds with fewer, and the
per-limb reduction equals the plain-matrix one."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pkm_ked.assembly import assemble
from pkm_ked.solvers.craig_bampton import craig_bampton, limb_craig_bampton, reduced_eigenvalues
from pkm_ked.solvers.modal import modes_of, reduced_matrices
from pkm_ked.topology import load_robot

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


def test_craig_bampton_exact_and_upper_bounds():
    robot = load_robot(str(ROBOTS / "sprint_z3.yaml"))
    asm = assemble(robot, robot.pose(theta=np.radians(20), psi=np.radians(45)))
    elim, K_r, M_r = reduced_matrices(asm)
    boundary = np.searchsorted(elim.masters, np.arange(6))  # the platform's dof
    ref = modes_of(asm, 6).omega ** 2
    n_int = K_r.shape[0] - 6
    full = craig_bampton(K_r, M_r, boundary, n_int)
    assert np.allclose(reduced_eigenvalues(full.K, full.M, 6), ref, rtol=1e-9)
    prev = None
    for m in (3, 6, 12):
        cb = craig_bampton(K_r, M_r, boundary, m)
        w2 = reduced_eigenvalues(cb.K, cb.M, 6)
        assert np.all(w2 >= ref * (1 - 1e-10))
        if prev is not None:
            assert np.all(w2 <= prev * (1 + 1e-10))
        prev = w2


def test_limb_reduction_is_pose_invariant_for_the_3prs():
    robot = load_robot(str(ROBOTS / "sprint_z3.yaml"))
    a = limb_craig_bampton(robot, robot.home_pose(), "limb2", 6)
    b = limb_craig_bampton(robot, robot.pose(theta=np.radians(33), psi=np.radians(210), p_z=0.8), "limb2", 6)
    assert np.allclose(a.K_w, b.K_w, rtol=1e-9, atol=1e-9 * np.abs(a.K_w).max())
    assert np.allclose(a.omega2, b.omega2, rtol=1e-9)
    assert np.allclose(a.M_bb, b.M_bb, rtol=1e-9, atol=1e-9 * np.abs(a.M_bb).max())
