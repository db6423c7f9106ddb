"""Batched sweeps against the single-pose API (solve_static, cartesian_stiffness, modes),
unreachable poses, the reduced modal model, netCDF round trip, maps, local processes.

The batched-vs-loop comparison runs at 100 random reachable poses of the Sprint Z3 and 20 of
the polishing robot in the quick tests, 1,000 of each in the slow ones (the per-pose
reference loop costs ~0.04 s a pose for the 3-PRS and ~0.1 s for the polishing robot)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pkm_ked.kinematics import solve_pose
from pkm_ked.solvers.modal import modes
from pkm_ked.results.dataset import load_dataset, save_dataset, stacked
from pkm_ked.solvers.static import solve_static
from pkm_ked.solvers.sweep import grid_poses, make_plan, solve_chunk, sweep
from pkm_ked.solvers.sweep.batch_kinematics import solve_batch
from pkm_ked.solvers.sweep.reduced import reduced_frequency_error, working_plane
from pkm_ked.topology import load_robot

from sweep_helpers import loop_differences, random_ind

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
REL = 1e-10


@pytest.fixture(scope="module")
def z3():
    return load_robot(str(ROBOTS / "sprint_z3.yaml"))


@pytest.fixture(scope="module")
def polish():
    return load_robot(str(ROBOTS / "polishing_5dof.yaml"))


def _compare(robot, n, seed, with_modes):
    ind = random_ind(robot, n, seed)
    outputs = ("displacement", "reactions", "stiffness") + (("frequencies",) if with_modes else ())
    plan = make_plan(robot, outputs, 6)
    out = solve_chunk(plan, ind)
    assert np.all(out["status"] == 0)
    return loop_differences(robot, plan, out, ind, with_modes)


def test_batched_equals_loop_sprint_z3(z3):
    w = _compare(z3, 100, 11, with_modes=False)
    assert w["u"] <= REL and w["r"] <= REL and w["K"] <= REL, w
    w = _compare(z3, 20, 12, with_modes=True)
    assert w["u"] <= REL and w["r"] <= REL and w["K"] <= REL and w["f"] <= 1e-9, w


def test_batched_equals_loop_polishing(polish):
    w = _compare(polish, 20, 21, with_modes=True)
    assert w["u"] <= REL and w["r"] <= REL and w["K"] <= REL and w["f"] <= 1e-9, w


@pytest.mark.slow
@pytest.mark.parametrize("name,n", [("z3", 1000), ("polish", 1000)])
def test_batched_equals_loop_1000(name, n, request):
    """1,000 random reachable poses of each robot: the Sprint Z3's limbs are condensed once;
    the polishing robot's are re-condensed per pose."""
    robot = request.getfixturevalue(name)
    w = _compare(robot, n, 31, with_modes=False)
    assert w["u"] <= REL and w["r"] <= REL and w["K"] <= REL, w


def test_invariance_detection(z3, polish):
    assert all(lp.invariant for lp in make_plan(z3, ("displacement",)).limbs)
    assert not any(lp.invariant for lp in make_plan(polish, ("displacement",)).limbs)


def test_batch_kinematics_matches_solve_pose(z3, polish):
    for robot in (z3, polish):
        ind = random_ind(robot, 30, 5)
        bp = solve_batch(robot, ind)
        assert bp.reached.all()
        names = [c.name for c in robot.pose_spec.independent]
        for i in range(0, 30, 3):
            p = solve_pose(robot, dict(zip(names, ind[i])))
            for ls, bl in zip(p.limbs, bp.limbs):
                for j, js in enumerate(ls.joints):
                    assert np.allclose(js.p_base, bl.p_child[i, j], atol=1e-12)
                    assert np.allclose(js.R_base_spring, bl.R_spring[i, j], atol=1e-12)
                for j, lk in enumerate(ls.links):
                    assert np.allclose(lk.R_base_link, bl.R_link[i, j], atol=1e-12)
                assert np.allclose(ls.R_base_limb, bl.R_limb[i], atol=1e-12)


def test_unreachable_poses_marked_rest_correct(z3):
    theta = np.radians([0.0, 30.0, 150.0, 170.0])
    psi = np.radians([0.0, 90.0])
    ds = sweep(z3, {"theta": theta, "psi": psi}, {"p_z": 0.875}, outputs=("displacement", "reactions"),
               check_range=False)
    st = ds.status.values
    assert np.all(st[:2] == 0) and np.all(st[3] == 1) and st[2, 1] == 1
    bad = st != 0
    assert np.all(np.isnan(stacked(ds, "displacement")[bad])) and np.all(np.isnan(stacked(ds, "reaction_base")[bad]))
    # nothing of the failed solve is left in the dependent coordinates of an unreachable pose
    for n in ("p_x", "p_y", "phi", "condition_number"):
        assert np.all(np.isnan(ds[n].values[st == 1])) and np.all(np.isfinite(ds[n].values[st == 0]))
    # theta beyond its declared 40 deg is marked outside_range; inside is not
    assert np.all(ds.pose_flags.values[2:] & 1) and not np.any(ds.pose_flags.values[:2] & 1)
    for a, t in enumerate(theta[:2]):
        for b, p in enumerate(psi):
            s = solve_static(z3, z3.pose(theta=t, psi=p, p_z=0.875))
            u = s.platform_displacement
            assert np.max(np.abs(stacked(ds, "displacement")[a, b] - u)) <= 1e-10 * np.max(np.abs(u))
    assert ds.attrs["n_unreachable"] == int(bad.sum())


def test_reduced_model_within_0p1_percent_on_working_plane(z3):
    err = reduced_frequency_error(z3, working_plane(z3, 5, 7), cb_modes=6)
    assert err.max < 1e-3, err.per_mode
    assert err.n_reduced_dof == 6 + 3 * 6


def test_loop_method_equals_batched(z3):
    g = {"theta": np.radians([5.0, 35.0]), "psi": np.radians([10.0, 200.0])}
    a = sweep(z3, g, {"p_z": 0.9}, method="batched")
    b = sweep(z3, g, {"p_z": 0.9}, method="loop")
    for v in ("displacement", "stiffness", "reaction_base", "reaction_joint"):
        x, y = stacked(a, v), stacked(b, v)
        assert np.allclose(x, y, rtol=1e-9, atol=1e-9 * np.abs(y).max())
    assert np.allclose(a.frequency.values, b.frequency.values, rtol=1e-9)


def test_netcdf_round_trip_and_attributes(z3, tmp_path):
    ds = sweep(z3, {"theta": np.radians([0.0, 20.0, 40.0]), "psi": np.radians([0.0, 120.0, 240.0])},
               {"p_z": 0.875}, modal="reduced", cb_modes=6)
    assert ds.displacement_translation.dims == ds.displacement_rotation.dims == ("theta", "psi", "axis")
    assert ds.reaction_force_base.dims == ("theta", "psi", "joint", "axis")
    assert ds.stiffness_fr.dims == ("theta", "psi", "axis", "axis2")
    assert ds.frequency.dims == ("theta", "psi", "mode")
    for name in ("theta", "psi", "mode", "p_z", "frequency", "displacement_rotation", "stiffness_mt"):
        assert "units" in ds[name].attrs
    assert ds.attrs["Conventions"].startswith("CF-")
    assert ds.attrs["robot_file"] == z3.text and ds.attrs["pkm_ked_version"]
    path = save_dataset(ds, tmp_path / "map.nc")
    back = load_dataset(path)
    assert back.identical(ds)


def test_polar_map_png(z3, tmp_path):
    from pkm_ked.results.plots import plot_polar_map

    ds = sweep(z3, {"theta": np.radians(np.linspace(0, 40, 5)), "psi": np.radians(np.linspace(0, 360, 9))},
               {"p_z": 0.875}, outputs=("reactions", "displacement"))
    p1 = tmp_path / "r.png"
    plot_polar_map(ds, "reaction_force_base", select={"joint": "limb1.S"}, magnitude="force", path=p1)
    p2 = tmp_path / "d.png"
    plot_polar_map(ds, "displacement_translation", select={"axis": "x"}, scale=1e6, unit_label="µm", path=p2)
    for p in (p1, p2):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_processes_equal_in_process(z3):
    g = {"theta": np.radians(np.linspace(0, 40, 4)), "psi": np.radians(np.linspace(0, 360, 5))}
    a = sweep(z3, g, {"p_z": 0.875}, chunk_size=5, outputs=("displacement", "reactions"))
    b = sweep(z3, g, {"p_z": 0.875}, chunk_size=5, workers=2, outputs=("displacement", "reactions"))
    for v in ("displacement_translation", "displacement_rotation", "reaction_force_base", "reaction_moment_base",
              "status"):
        assert np.array_equal(a[v].values, b[v].values, equal_nan=True)


def test_grid_errors(z3):
    from pkm_ked.errors import ModelError

    with pytest.raises(ModelError):
        grid_poses(z3, {"phi": [0.0]})
    with pytest.raises(ModelError):
        grid_poses(z3, {"theta": [0.0]}, {"theta": 0.1})


def test_cli_sweep_and_modes(tmp_path):
    from typer.testing import CliRunner

    from pkm_ked.cli import app

    runner = CliRunner()
    out = tmp_path / "m.nc"
    png = tmp_path / "m.png"
    r = runner.invoke(app, ["sweep", str(ROBOTS / "sprint_z3.yaml"), "--grid", "theta=0:40deg:3",
                            "--grid", "psi=0:360deg:5", "--set", "p_z=875mm", "-o", str(out),
                            "--plot", str(png), "--output", "reactions", "--quiet"])
    assert r.exit_code == 0, r.output
    ds = load_dataset(out)
    # psi=0:360deg:5 is one turn: 360 deg is 0 deg again, kept once
    assert ds.theta.size == 3 and ds.psi.size == 4 and "reaction_force_base" in ds
    assert np.allclose(np.degrees(ds.psi.values), [0, 90, 180, 270])
    assert np.isclose(float(ds.p_z), 0.875) and np.isclose(ds.theta.values[-1], np.radians(40))
    assert png.exists()
    r = runner.invoke(app, ["modes", str(ROBOTS / "sprint_z3.yaml"), "--pose", "psi=0,theta=0,p_z=875mm", "-n", "6"])
    assert r.exit_code == 0, r.output
    robot = load_robot(str(ROBOTS / "sprint_z3.yaml"))
    f1 = modes(robot, robot.pose(psi=0.0, theta=0.0, p_z=0.875), n=6).frequencies_hz[0]
    first = r.output.splitlines()[2].split()
    assert first[0] == "1" and float(first[1]) == pytest.approx(f1, rel=1e-7)  # the library's lowest
    r = runner.invoke(app, ["sweep", str(ROBOTS / "sprint_z3.yaml"), "--grid", "phi=0:1:2", "-o", str(out)])
    assert r.exit_code == 2


@pytest.mark.parametrize("name", ["z3", "polish"])
def test_batch_kinematics_equals_closure(name, request):
    """The batched solve's frames, residuals and rcond at its solution against the reference
    Python closure (pkm_ked.kinematics.closure.evaluate) and the Frobenius rcond of its Jacobian."""
    from pkm_ked.kinematics.closure import coords6, evaluate
    from pkm_ked.solvers.sweep.batch_kinematics import _rcond_frobenius

    robot = request.getfixturevalue(name)
    ind = random_ind(robot, 200, 41)
    bp = solve_batch(robot, ind)
    assert bp.reached.all() and np.all(bp.residual <= 1e-15)
    spec = bp.spec
    for i in range(0, 200, 19):
        ev = evaluate(spec, coords6(spec, ind[i], bp.x[i]), bp.x[i, spec.n_dep:])
        assert np.max(np.abs(ev.F)) <= 1e-14
        assert np.allclose(bp.coords[i], coords6(spec, ind[i], bp.x[i]), rtol=0, atol=0)
        assert np.allclose(bp.R_platform[i], ev.R, rtol=0, atol=1e-15)
        assert np.isclose(bp.rcond[i], _rcond_frobenius(ev.Jx(spec)[None])[0], rtol=1e-9)
        for lf, bl in zip(ev.frames, bp.limbs):
            assert np.allclose(np.array(lf.R_parent), bl.R_parent[i], rtol=0, atol=1e-14)
            assert np.allclose(np.array(lf.p_parent), bl.p_parent[i], rtol=0, atol=1e-14)
