"""A sweep never returns a silently wrong number: declared ranges are checked like solve does
(or the poses are marked), NaN in ``fixed=`` is an error, unreachable poses keep nothing of
the failed solve, near-singular poses are flagged; a pose belongs to its robot (reference
point, frames) and its arrays are read-only."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import pkm_ked as pk
from pkm_ked.errors import PkmKedWarning, SolverError
from pkm_ked.solvers.sweep import pose_flags, sweep
from pkm_ked.results.dataset import stacked


@pytest.fixture(scope="module")
def z3():
    return pk.load_robot("robots/sprint_z3.yaml")


def test_out_of_range_grid_refused_like_solve(z3):
    with pytest.raises(pk.KinematicsError, match="outside its range"):
        z3.pose(theta=np.radians(41))
    with pytest.raises(pk.ModelError, match="theta outside its declared range") as err:
        sweep(z3, {"theta": [0.0, 40.0]}, outputs=("displacement",))  # 40 rad, a missing unit
    assert err.value.path == "grid.theta" and "--no-check-range" in err.value.hint
    with pytest.raises(pk.ModelError, match="p_z outside its declared range"):
        sweep(z3, {"theta": [0.0]}, {"p_z": 0.5}, outputs=("displacement",))


def test_out_of_range_swept_only_on_request_and_marked(z3):
    ds = sweep(z3, {"p_z": [0.80, 0.875, 0.99]}, outputs=("displacement",), check_range=False)
    flags = ds.pose_flags.values
    assert list(flags & 1) == [0, 0, 1] and ds.attrs["n_outside_range"] == 1
    assert "outside_range" in ds.pose_flags.attrs["flag_meanings"].split()
    u = pk.solve_static(z3, pk.solve_pose(z3, {"p_z": 0.99}, check_range=False)).platform_displacement
    assert np.allclose(stacked(ds, "displacement")[2], u, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("bad", [np.nan, np.inf, "abc", None])
def test_non_finite_fixed_value_is_an_error(z3, bad):
    with pytest.raises(pk.ModelError, match="fixed value of p_z") as err:
        sweep(z3, {"theta": [0.0]}, {"p_z": bad}, outputs=("displacement",))
    assert err.value.path == "fixed.p_z"


def test_near_singular_pose_flagged_with_condition_number(z3):
    """pose_flags from the chunk outputs: a computed pose whose closure-Jacobian rcond is
    below tolerances.near_singular_rcond is flagged and warned about with its condition
    number; one below it but not computed (status != 0) is not."""
    ind = np.zeros((3, 3))
    rc = np.array([0.05, 0.5 * pk.tolerances.near_singular_rcond, 1e-6])
    with pytest.warns(PkmKedWarning, match=r"1 of 3 poses are near-singular .* up to 2e\+04"):
        flags = pose_flags(z3, ind + [0, 0, 0.875], {"status": np.array([0, 0, 2]), "rcond": rc})
    assert list(flags) == [0, 2, 0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = sweep(z3, {"theta": [0.0, 0.3]}, outputs=("displacement",))
    assert not ds.pose_flags.values.any() and np.all(ds.condition_number.values < 1e3)


def test_pose_of_another_reference_point_is_refused(z3):
    pose = z3.pose(theta=0.1)
    moved = dataclasses.replace(z3, platform=dataclasses.replace(
        z3.platform, reference_point=np.array([0.0, 0.0, -0.1])))
    assert moved.geometry_fingerprint != z3.geometry_fingerprint
    with pytest.raises(SolverError, match="another robot geometry"):
        pk.solve_static(moved, pose)
    limb = z3.limbs[0]
    R = limb.joints[1]
    other = dataclasses.replace(limb, joints=(limb.joints[0], dataclasses.replace(R, spring_frame="parent"))
                                + limb.joints[2:])
    flipped = dataclasses.replace(z3, limbs=(other,) + z3.limbs[1:])
    assert flipped.geometry_fingerprint != z3.geometry_fingerprint


def test_pose_arrays_are_read_only(z3):
    pose = z3.pose(theta=0.1)
    arrays = [pose.p_base_platform, pose.R_base_platform, pose.p_base_reference]
    for limb in pose.limbs:
        arrays.append(limb.R_base_limb)
        for j in limb.joints:
            arrays += [j.p_base, j.R_base_parent, j.R_base_child, j.R_base_spring, j.q]
        for ln in limb.links:
            arrays += [ln.p_base_start, ln.p_base_end, ln.R_base_link]
    for a in arrays:
        with pytest.raises(ValueError, match="read-only"):
            a[...] = 0.0


def test_single_pose_near_singular_warns_with_condition_number(z3, monkeypatch):
    """solve_static warns when the forward or inverse rcond is below the near-singular
    threshold (here raised above the Sprint Z3's home forward rcond, 0.16, to trigger it),
    and not otherwise; check reports the same as a warning, not an error."""
    import sys

    import pkm_ked.diagnostics.check as RC

    J = sys.modules["pkm_ked.kinematics.jacobian"]  # the package exports a function of that name
    from pkm_ked.kinematics import singularity

    pose = z3.pose()
    s = singularity(z3, pose)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pk.solve_static(z3, pose)
    high = dataclasses.replace(pk.tolerances, near_singular_rcond=0.2)
    monkeypatch.setattr(J, "_tol", high)
    with pytest.warns(PkmKedWarning, match=f"condition number {1 / s.rcond_forward:.3g}"):
        pk.solve_static(z3, pose)
    monkeypatch.setattr(RC, "_tol", high)
    found = RC.check_robot(z3)
    assert [f.severity for f in found] == ["warning"] and "near a forward (platform) singularity" in found[0].message


def _worker_with_recorded_parent(parent: int, shared: str) -> None:
    """A pool worker's set-up in a forked child whose pool parent was ``parent``."""
    import os
    import time

    from pkm_ked.solvers.sweep import executors

    executors._PARENT = parent
    executors._worker_setup(shared)
    time.sleep(30)  # a worker waiting for work
    os._exit(0)


@pytest.mark.parametrize("recorded", ["gone", "alive"])
def test_a_worker_ends_itself_when_its_pools_parent_is_gone(tmp_path, recorded):
    """A worker compares its parent with the pid its pool's parent had before the fork: when the
    parent is killed while the worker starts, the worker (already re-parented, so getppid()
    at its set-up no longer names the dead parent) still notices, removes the shared outputs
    and exits; while the parent lives, it stays. Simulated by recording another pid than the
    child's parent (the grandparent) as the pool's parent."""
    import multiprocessing as mp
    import os

    shared = tmp_path / "shared"
    shared.mkdir()
    parent = os.getppid() if recorded == "gone" else os.getpid()
    proc = mp.get_context("fork").Process(target=_worker_with_recorded_parent, args=(parent, str(shared)))
    proc.start()
    proc.join(10)
    try:
        if recorded == "gone":
            assert proc.exitcode == 1 and not shared.exists()
        else:
            assert proc.exitcode is None and shared.exists()
    finally:
        if proc.is_alive():
            proc.kill()
            proc.join()
