"""Reaction maps over the Sprint Z3 working plane (Figs. 9-10 analogues) on a coarse grid:
smoothness, the mirror symmetry about the base x-z plane the paper mentions ("symmetrical about
the x axis"), the three-fold relation between the limbs, the zero components (f_v, tau_u, tau_w),
and the solver against the rigid determinate solution at every grid pose."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pkm_ked.validation.audit import determinate_reactions, platform_load
from pkm_ked.topology import load_robot
from pkm_ked.validation.sprint_z3 import (map_smoothness, map_symmetry_errors, reaction_maps,
                                          threefold_check)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def robot():
    return load_robot(str(ROOT / "robots" / "sprint_z3_massless_limbs.yaml"))


@pytest.fixture(scope="module")
def maps(robot):
    return reaction_maps(robot, thetas_deg=[0.0, 20.0, 40.0], psis_deg=np.arange(0.0, 360.0, 30.0))


def test_maps_reachable_and_smooth(maps):
    assert maps["status"].sum() == 0
    assert np.isfinite(maps["limb1"]["S_force"]).all()
    # a 30 deg grid: second differences stay well below the range
    assert map_smoothness(maps) < 0.8
    # theta = 0 is one pose whatever psi: the ring is constant
    for comp in ("S_force", "R_force", "R_moment"):
        ring = maps["limb1"][comp][0]
        assert np.abs(ring - ring[0]).max() < 1e-8


def test_mirror_symmetry(maps):
    err = map_symmetry_errors(maps)
    scale = np.abs(maps["limb1"]["S_force"]).max()
    for comp, v in err.items():
        assert v["mirror_xz"] < 1e-9 * scale, comp


def test_mirror_is_about_psi_90_not_psi_0(maps):
    """The mirror y -> -y maps psi to 180 deg - psi; psi -> -psi is not a symmetry."""
    a = maps["limb1"]["S_force"][..., 2]
    n = a.shape[1]
    other = a[:, (-np.arange(n)) % n]
    assert np.abs(a - other).max() > 1.0


def test_zero_components(maps):
    for name in ("limb1", "limb2", "limb3"):
        scale = np.abs(maps[name]["S_force"]).max()
        assert np.abs(maps[name]["S_force"][..., 1]).max() < 1e-9 * scale
        assert np.abs(maps[name]["R_moment"][..., 0]).max() < 1e-9 * scale
        assert np.abs(maps[name]["R_moment"][..., 2]).max() < 1e-9 * scale
        # massless limb: the R joint carries minus the S force (Table 4 = - Table 3)
        assert np.allclose(maps[name]["R_force"], -maps[name]["S_force"], atol=1e-8 * scale)
        # and the moment l f_u about v
        assert np.allclose(maps[name]["R_moment"][..., 1], -0.55 * maps[name]["S_force"][..., 0],
                           atol=1e-8 * scale)


def test_sweep_equals_single_pose_solves(robot):
    kw = dict(thetas_deg=[0.0, 40.0], psis_deg=np.arange(0.0, 360.0, 60.0))
    a = reaction_maps(robot, method="sweep", **kw)
    b = reaction_maps(robot, method="loop", **kw)
    for name in ("limb1", "limb2", "limb3"):
        for comp in ("S_force", "R_force", "R_moment"):
            assert np.allclose(a[name][comp], b[name][comp], atol=1e-7), (name, comp)


def test_three_fold_relation(robot):
    out = threefold_check(robot, ((10.0, 0.0), (25.0, 75.0), (40.0, 200.0)))
    assert out["max_diff"] < 1e-9 * out["scale"]


def test_with_gravity_fixed_the_limbs_differ(maps):
    """The brief's relation needs the load rotated too: with g along x, limb 2 at psi + 120 deg
    is not limb 1 at psi."""
    a1 = maps["limb1"]["S_force"]
    a2 = np.roll(maps["limb2"]["S_force"], -4, axis=1)  # psi + 120 deg on a 30 deg grid
    assert np.abs(a1 - a2).max() > 1.0


def test_solver_equals_rigid_solution_on_the_grid(robot):
    from pkm_ked.solvers.static import solve_static

    for th, ps in ((20.0, 30.0), (40.0, 250.0)):
        pose = robot.pose(psi=math.radians(ps), theta=math.radians(th), p_z=0.875)
        res = solve_static(robot, pose)
        det = determinate_reactions(robot, pose, platform_load(robot, pose))
        for name, F in det.items():
            assert np.allclose(res.reactions[f"{name}.S"].force, F, atol=1e-7)
