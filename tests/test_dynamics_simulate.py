"""pk.simulate on the polishing robot: the quasi-static limit (error falling like 1/s^2 when
the motion is slowed by s), frozen vs refreshed matrices (the difference falls as the knot
tolerance tightens), the output layout (units parse with pint) and bad input.

The rigid motion here comes from a test-only provider: poses solved along a straight line
and differentiated by central differences (a cross-check path independent of the
kinematics' own rates)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import pkm_ked as pk
from pkm_ked.dynamics.simulate import simulate
from pkm_ked.errors import ModelError
from pkm_ked.kinematics.solve import solve_poses

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


@pytest.fixture(scope="module")
def polish():
    return pk.load_robot(str(ROBOTS / "polishing_5dof.yaml"))


def _line(T, A=0.05):
    """x(t) = A (1 - cos(pi t / T)) / 2 on the polishing robot (y = 0, z = 1.1 m): starts and
    ends at rest."""
    return lambda t: dict(x=A * 0.5 * (1 - np.cos(np.pi * t / T)), y=0.0, z=1.1)


def _fd_motion(robot, coords_of_t, h):
    """A rigid-motion provider: poses at t, and every body's origin acceleration, angular
    velocity and acceleration by central differences with step h."""

    def frames(p):
        out = {"platform": (np.asarray(p.p_base_reference), np.asarray(p.R_base_platform))}
        for limb in p.limbs:
            for link in limb.links:
                out[link.key] = (np.asarray(link.p_base_start), np.asarray(link.R_base_link))
        return out

    def motion(t):
        t = np.asarray(t, dtype=float)
        poses = solve_poses(robot, [coords_of_t(s) for s in t])
        fr = [[frames(p) for p in solve_poses(robot, [coords_of_t(s + d * h) for s in t])]
              for d in (-1, 1)]
        f0 = [frames(p) for p in poses]
        bodies = {}
        for key in f0[0]:
            p_m, p_0, p_p = (np.array([f[key][0] for f in F]) for F in (fr[0], f0, fr[1]))
            a = (p_p - 2 * p_0 + p_m) / h**2
            R_m, R_0, R_p = (np.array([f[key][1] for f in F]) for F in (fr[0], f0, fr[1]))
            w_b = Rotation.from_matrix(R_0 @ np.swapaxes(R_m, 1, 2)).as_rotvec() / h
            w_f = Rotation.from_matrix(R_p @ np.swapaxes(R_0, 1, 2)).as_rotvec() / h
            bodies[key] = SimpleNamespace(p_O=p_0, a_O=a, omega=0.5 * (w_b + w_f),
                                          alpha=(w_f - w_b) / h)
        return SimpleNamespace(poses=poses, bodies=bodies)

    return motion


def _run(robot, T, n_steps=2000, **kw):
    traj = SimpleNamespace(name="line")
    kw.setdefault("knot_tol", 1e-3)
    return simulate(robot, traj, T, T / n_steps, motion=_fd_motion(robot, _line(T), 1e-4 * T),
                    wrench=lambda t: np.zeros((t.size, 6)), rigid_dt=T / 16,
                    save_every=T / 16, **kw)


def test_quasi_static_limit_error_falls_like_one_over_s_squared(polish):
    """Slowed by s, the motion's inertial load falls like 1/s^2, and so does the distance of
    the elastic deflection from solve_static's at the same poses (undamped, started at the
    static deflection, at rest at both ends)."""
    T0 = 0.1
    errs = []
    for s in (2, 4, 8):
        T = s * T0
        ds = _run(polish, T, damping=None)
        u = np.concatenate([ds.platform_translation.values, ds.platform_rotation.values], axis=1)
        t = ds.time.values
        assert t.size == 17 and np.isclose(t[-1], T)
        st = np.array([pk.solve_static(polish, p).platform_displacement
                       for p in solve_poses(polish, [_line(T)(x) for x in t])])
        errs.append(np.max(np.abs(u[:, :3] - st[:, :3])) / np.max(np.abs(st[:, :3])))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 3.3) & (ratios < 4.7)), (errs, ratios)


def test_frozen_vs_refreshed(polish):
    """The difference to a tightly refreshed run falls as the knot tolerance tightens; the
    frozen run (one knot) is the farthest."""
    T = 0.4
    kw = dict(damping=(2e-3, 3e-4), n_steps=1600)
    ref = _run(polish, T, knot_tol=1e-4, **kw)
    u_ref = ref.platform_translation.values
    diffs, n_knots = [], []
    for tol in (4e-2, 1e-2, 2.5e-3):
        ds = _run(polish, T, knot_tol=tol, **kw)
        diffs.append(np.max(np.abs(ds.platform_translation.values - u_ref)))
        n_knots.append(int(ds.attrs["n_knots"]))
    frozen = _run(polish, T, frozen=True, **kw)
    d_frozen = np.max(np.abs(frozen.platform_translation.values - u_ref))
    assert frozen.attrs["n_knots"] == 1 and n_knots == sorted(n_knots)
    assert d_frozen > diffs[0] > diffs[1] > diffs[2], (d_frozen, diffs, n_knots)
    assert ref.attrs["n_knots"] >= n_knots[-1]


def test_outputs_units_and_netcdf(polish, tmp_path):
    pint = pytest.importorskip("pint")
    import xarray as xr

    ureg = pint.UnitRegistry()
    T = 0.05
    path = tmp_path / "out.nc"
    ds = simulate(polish, SimpleNamespace(name="line"), T, T / 200,
                  motion=_fd_motion(polish, _line(T, 0.0), 1e-4),
                  wrench=lambda t: np.tile([0.0, 0.0, 100.0, 0.0, 0.0, 0.0], (t.size, 1)),
                  out=path, save_every=T / 20, method="gen-alpha", rho_inf=0.5,
                  damping=(2e-3, 3e-4))
    on_disk = xr.open_dataset(path)
    for name in ("platform_translation", "platform_rotation", "wrench_force", "wrench_moment",
                 "time", "knot_time"):
        for d in (ds, on_disk):
            ureg.parse_units(d[name].attrs["units"])
    assert np.allclose(on_disk.platform_translation.values, ds.platform_translation.values)
    assert ds.time.size == 21 and ds.platform_translation.dims == ("time", "axis")
    # a constant load applied from a static start at rest: the run stays static
    st = pk.solve_static(polish, polish.pose(x=0.0, y=0.0, z=1.1),
                         wrench=[0, 0, 100.0, 0, 0, 0]).platform_displacement
    assert np.allclose(ds.platform_translation.values, st[:3], rtol=1e-7,
                       atol=1e-7 * np.abs(st[:3]).max())
    on_disk.close()


def test_bad_input(polish):
    traj = SimpleNamespace(name="line", spacing=0.01)
    mo = _fd_motion(polish, _line(1.0), 1e-4)
    for kw in (dict(dt=0.0), dict(dt=-1e-3), dict(dt=0.02), dict(t_end=0.0),
               dict(method="euler"), dict(save_every=1.5e-3), dict(knot_tol=0.0)):
        args = dict(t_end=1.0, dt=1e-3)
        args.update(kw)
        with pytest.raises(ModelError):
            simulate(polish, traj, args.pop("t_end"), args.pop("dt"), motion=mo, **args)


# ------------------------------------------------------------------ with the library's trajectories

def test_polishing_trajectory_short_run(polish):
    """The first 0.5 s of Eq. (38) with the serial chain's wrench: the mean wrench is the
    chain's weight less the polishing force (the platform barely moves), the platform's
    motion error is near the static deflection under that load, and the tool point's
    differs from it by the platform rotation times the lever."""
    traj = pk.trajectory.builtin("polishing-eq38")
    ds = simulate(polish, traj, 0.5, 1e-3)
    chain = polish.serial_chain
    W = ds.wrench_force.values
    weight = chain.mass * np.linalg.norm(polish.gravity)
    # bound well below the polishing force (1.57 N) so that a dropped or doubled tool force
    # fails; what remains is the inertial oscillation not averaging to zero over 0.5 s
    assert abs(W[:, 2].mean() - (weight - chain.tool.force)) < 0.1 * chain.tool.force
    # the start is static under the model's weights (the chain's rest payloads included) plus
    # the chain's wrench less its rest payloads' weight (nearly at rest: accelerations of
    # 3e-4 m/s^2 against 9.81)
    pose = polish.pose(x=0.3, y=0.0, z=1.1)
    g = np.asarray(polish.gravity)
    rest = np.zeros(6)
    for pl in polish.payloads:
        c = pose.R_base_platform @ np.asarray(pl.center_of_mass)
        rest += np.concatenate([pl.mass * g, np.cross(c, pl.mass * g)])
    W0 = np.concatenate([ds.wrench_force.values[0], ds.wrench_moment.values[0]])
    st = pk.solve_static(polish, pose, wrench=W0 - rest).platform_displacement
    u = ds.platform_translation.values
    assert np.allclose(u[0], st[:3], rtol=0, atol=1e-3 * np.abs(st[:3]).max())
    assert ds.tool_translation.shape == u.shape
    assert not np.allclose(ds.tool_translation.values, u)


def test_trajectory_leaving_the_workspace_names_time_and_limb(polish):
    from pkm_ked.errors import KinematicsError

    traj = pk.trajectory.from_function(
        polish, lambda t: np.stack([0.05 + 0.2 * t, 0 * t, 1.1 + 0 * t]
                                   + [0 * t] * len(polish.serial_chain.joint_names), axis=1))
    with pytest.raises(KinematicsError) as e:
        simulate(polish, traj, 2.0, 1e-3)
    # the first instant of the rigid sampling grid (every 0.125 s) past x = 0.35 m
    msg = str(e.value)
    assert "at t = 1.625 s" in msg and "x = 0.375 m" in msg, msg


def test_cli_simulate(tmp_path):
    from typer.testing import CliRunner

    from pkm_ked.cli import app

    out, png = tmp_path / "run.nc", tmp_path / "run.png"
    r = CliRunner().invoke(app, ["simulate", str(ROBOTS / "polishing_5dof.yaml"), "--trajectory",
                                 "polishing-eq38", "--t-end", "0.2s", "--dt", "1ms", "-o", str(out),
                                 "--plot", str(png), "--save-every", "10ms", "--quiet"])
    assert r.exit_code == 0, r.output
    assert out.exists() and png.exists() and "knots" in r.output
    bad = CliRunner().invoke(app, ["simulate", str(ROBOTS / "polishing_5dof.yaml"), "--trajectory",
                                   "polishing-eq38", "--t-end", "0.2s", "--dt", "0ms", "--quiet"])
    assert bad.exit_code == 2 and "Traceback" not in bad.output
    # outputs are checked before the run: a missing directory or a wrong suffix is exit 2
    # naming the option, and nothing is computed
    for args, option in (([ "-o", str(tmp_path / "no" / "run.nc")], "--out"),
                         (["-o", str(out), "--plot", str(tmp_path / "run.pdf")], "--plot")):
        r = CliRunner().invoke(app, ["simulate", str(ROBOTS / "polishing_5dof.yaml"), "--trajectory",
                                     "polishing-eq38", "--t-end", "400s", "--dt", "1ms", "--quiet",
                                     *args])
        assert r.exit_code == 2 and option in r.output, r.output


def test_reactions_static_start_and_dynamic_part(polish):
    """Under a constant load from a static start the reactions equal solve_static's and their
    dynamic part is zero; the loads applied suddenly (a start at rest) give a dynamic part."""
    T = 0.05
    W = np.array([0.0, 0.0, 500.0, 0.0, 20.0, 0.0])
    kw = dict(motion=_fd_motion(polish, _line(T, 0.0), 1e-4),
              wrench=lambda t: np.tile(W, (t.size, 1)), save_every=T / 10,
              damping=(2e-3, 3e-4), outputs=("platform", "reactions"))
    ds = simulate(polish, SimpleNamespace(name="still"), T, T / 500, **kw)
    pose = polish.pose(x=0.0, y=0.0, z=1.1)
    st = pk.solve_static(polish, pose, wrench=W)
    for k, r in st.reactions.items():
        f = ds.reaction_force.sel(joint=k).values
        scale = max(np.abs(r.force).max(), 1.0)
        assert np.allclose(f, r.force, rtol=0, atol=1e-6 * scale), k
        assert np.abs(ds.reaction_force_dynamic.sel(joint=k).values).max() <= 1e-6 * scale
    jump = simulate(polish, SimpleNamespace(name="still"), T, T / 500, initial="rest", **kw)
    dyn = np.abs(jump.reaction_force_dynamic.values).max()
    assert dyn > 0.1 * max(np.abs(r.force).max() for r in st.reactions.values())


def test_dt_larger_than_a_table_spacing_names_the_file(polish, tmp_path):
    t = np.arange(0.0, 1.0 + 1e-9, 0.01)
    rows = ["t [s],x [m],y [m],z [m],theta_5,theta_6,theta_7,theta_8"]
    rows += [f"{s:.2f},{0.3 * np.cos(0.01 * np.pi * s):.9f},{0.3 * np.sin(0.01 * np.pi * s):.9f},1.1,"
             f"0,0,{12 * np.pi * s:.9f},{14 * np.pi * s:.9f}" for s in t]
    path = tmp_path / "table.csv"
    path.write_text("\n".join(rows) + "\n")
    traj = pk.trajectory.load(str(path), polish)
    with pytest.raises(ModelError) as e:
        simulate(polish, traj, 0.5, 0.02)
    assert e.value.file == str(path) and e.value.line == 1
    ds = simulate(polish, traj, 0.1, 0.01, outputs=("platform",))
    assert ds.time.size == 11


def test_unmet_knot_tolerance_warns(polish):
    """A knot tolerance the rigid-motion grid cannot keep is said, not only recorded in an
    attribute; a tolerance that is kept gives no warning."""
    import warnings

    from pkm_ked.errors import PkmKedWarning

    with pytest.warns(PkmKedWarning, match="knot tolerance"):
        tight = _run(polish, 0.4, knot_tol=1e-9)
    assert tight.attrs["knot_tol_met"] == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error", PkmKedWarning)
        loose = _run(polish, 0.4, knot_tol=0.5)
    assert loose.attrs["knot_tol_met"] == 1


def test_time_coordinate_and_rigid_sampling_attributes(polish, tmp_path):
    """The time coordinate carries its CF attributes (units, standard and long name) in memory
    and on disk; the rigid sampling the limits and the knots are checked on is recorded."""
    import xarray as xr

    T = 0.4
    path = tmp_path / "run.nc"
    ds = _run(polish, T, out=path)
    with xr.open_dataset(path, engine="h5netcdf") as on_disk:
        for d in (ds, on_disk):
            assert d.time.attrs["units"] == "s" and d.time.attrs["long_name"] == "time"
            assert d.time.attrs["standard_name"] == "time"
            assert d.attrs["rigid_dt_s"] == pytest.approx(T / 16)
            # the grid (17 samples over 16 steps) and any midpoints the refinement added
            assert d.attrs["n_rigid_samples"] >= 17
            assert d.attrs["n_knots"] <= d.attrs["n_rigid_samples"]

def test_knots_see_a_change_between_two_equal_ends():
    """A change periodic at the knot spacing (the matrices equal at two samples, different
    between them) is seen: the change is measured at every rigid sample, not only at the
    ends of an interval."""
    from pkm_ked.dynamics.simulate import _greedy_knots

    n = 9
    bump = 1.0 + 0.2 * np.sin(np.pi * np.arange(n) / (n - 1)) ** 2  # equal at 0 and 8
    G = bump[:, None, None] * np.eye(6)
    om = np.ones((n, 6))
    knots, bad = _greedy_knots(G, om, 0.1)
    assert not bad and knots[0] == 0 and knots[-1] == n - 1
    assert len(knots) > 2, knots  # the ends alone would have change 0
    # every sample is within the tolerance of the knot whose segment (midpoint to midpoint)
    # holds it, and neighbouring knots of each other
    def change(a, b):
        return max(np.linalg.norm(G[a] - G[b]) / np.linalg.norm(G[b]), np.abs(om[a] / om[b] - 1).max())

    bounds = [0.5 * (a + b) for a, b in zip(knots[:-1], knots[1:])]
    for s_ in range(n):
        k = knots[int(np.searchsorted(bounds, s_, side="left"))]
        assert change(k, s_) <= 0.1, (s_, k, knots)
    assert all(change(a, b) <= 0.1 for a, b in zip(knots[:-1], knots[1:]))
    G[4] *= 1.5  # neighbours 3-4 and 4-5 now differ by more than the tolerance
    knots, bad = _greedy_knots(G, om, 0.1)
    assert bad == [3, 4]


def test_cli_simulate_rigid_dt(tmp_path):
    """--rigid-dt (the option the unmet-tolerance warning names) reaches the solver."""
    from typer.testing import CliRunner

    from pkm_ked.cli import app

    out = tmp_path / "run.nc"
    args = ["simulate", str(ROBOTS / "polishing_5dof.yaml"), "--trajectory", "polishing-eq38",
            "--t-end", "0.2s", "--dt", "1ms", "-o", str(out), "--save-every", "10ms", "--quiet"]
    r = CliRunner().invoke(app, args + ["--rigid-dt", "0.05s"])
    assert r.exit_code == 0, r.output
    import xarray as xr

    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds.sizes["knot"] >= 1
    bad = CliRunner().invoke(app, args + ["--rigid-dt", "0s"])
    assert bad.exit_code == 2 and "rigid_dt" in bad.output, bad.output


def test_trajectory_out_of_reach_names_time_and_limb(polish):
    """Past the declared ranges (check_range=False) the trajectory leaves the workspace: the
    pose at that instant cannot be solved, and the error names the instant and the limb."""
    from pkm_ked.errors import KinematicsError

    traj = pk.trajectory.from_function(
        polish, lambda t: np.stack([0.5 + 0.2 * t, 0 * t, 1.1 + 0 * t]
                                   + [0 * t] * len(polish.serial_chain.joint_names), axis=1))
    with pytest.raises(KinematicsError) as e:
        simulate(polish, traj, 2.0, 1e-3, check_range=False)
    # x = 0.7 m (t = 1 s, a sample of the 0.125 s grid) is the first out of reach (leg3's
    # rod would leave its cylinder; x = 0.5 m is reachable)
    with pytest.raises(KinematicsError) as direct:
        pk.kinematics.solve_pose(polish, dict(x=0.7, y=0.0, z=1.1), check_range=False)
    assert e.value.limb == direct.value.limb == "leg3"
    msg = str(e.value)
    t_bad = float(msg.split("at t = ")[1].split(" s")[0])
    assert 0.0 < t_bad <= 1.0 and "leg3" in msg, msg
    pk.kinematics.solve_pose(polish, dict(x=0.5 + 0.2 * (t_bad - 0.125), y=0.0, z=1.1),
                             check_range=False)  # the sample before is reachable


def _tight_stroke_robot(tmp_path):
    """The polishing robot with the UPS legs' stroke limited to 250 mm (the file's first
    ``limits: [0 mm, 550 mm]``, the legs' shared chain), its URDF beside it."""
    import shutil

    text = (ROBOTS / "polishing_5dof.yaml").read_text()
    i = text.index("limits: [0 mm, 550 mm]")
    path = tmp_path / "polishing_tight.yaml"
    path.write_text(text[:i] + "limits: [0 mm, 250 mm]" + text[i + len("limits: [0 mm, 550 mm]"):])
    shutil.copy(ROBOTS / "polishing_serial_chain.urdf", tmp_path / "polishing_serial_chain.urdf")
    return path


def test_trajectory_outside_a_joint_limit_names_time_and_limb(tmp_path):
    """Inside the declared coordinate ranges but outside a joint's limits of the file: the
    first rigid sample past it stops the run, naming the time and the limb (leg3's stroke
    grows with x); the CLI exits 2 with the same message."""
    from pkm_ked.errors import KinematicsError
    from pkm_ked.kinematics import joint_limit_violations

    path = _tight_stroke_robot(tmp_path)
    robot = pk.load_robot(str(path))
    n_s = len(robot.serial_chain.joint_names)
    traj = pk.trajectory.from_function(
        robot, lambda t: np.stack([0.1 * t, 0 * t, 1.1 + 0 * t] + [0 * t] * n_s, axis=1))
    with pytest.raises(KinematicsError) as e:
        simulate(robot, traj, 3.0, 1e-3)
    # expected: the first instant of the rigid grid (every 3 / 16 s) whose pose violates a limit
    grid = np.linspace(0.0, 3.0, 17)
    first = next(t for t in grid if joint_limit_violations(
        robot, pk.kinematics.solve_pose(robot, dict(x=0.1 * t, y=0.0, z=1.1), check_limits=False)))
    msg = str(e.value)
    assert e.value.limb == "leg3" and f"at t = {first:.6g} s" in msg and "stroke" in msg, msg
    from typer.testing import CliRunner

    from pkm_ked.cli import app

    r = CliRunner().invoke(app, ["simulate", str(path), "--trajectory", "polishing-eq38",
                                 "--t-end", "0.2s", "--dt", "1ms", "-o", str(tmp_path / "r.nc"),
                                 "--quiet"])
    assert r.exit_code == 2 and "leg3" in r.output and "at t = 0 s" in r.output, r.output
    assert "Traceback" not in r.output
