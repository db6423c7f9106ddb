"""Trajectories (builtin, table, callable) and the rigid motion of every body along them.

The rigid motion comes from the closure Jacobian and its bias term; here it is checked against
8th-order central finite differences of the solved pose sequence (an independent check only)
and the platform part against the trajectory's analytic derivatives.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import pkm_ked as pk
from pkm_ked.errors import KinematicsError, ModelError

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
# 8th-order central differences, offsets -4..4
D1 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
D2 = np.array([-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560])


@pytest.fixture(scope="module")
def polishing():
    return pk.load_robot(ROBOTS / "polishing_5dof.yaml")


@pytest.fixture(scope="module")
def sprint():
    return pk.load_robot(ROBOTS / "sprint_z3.yaml")


def test_eq38_values_and_derivatives():
    tr = pk.trajectory.builtin("polishing-eq38")
    t = np.array([0.0, 37.0, 123.4])
    st = tr.evaluate(t)
    assert st.coordinates == ("x", "y", "z") and st.serial_joints == ("theta_5", "theta_6", "theta_7", "theta_8")
    w = 0.01 * math.pi
    assert np.allclose(st.x[:, 0], 0.3 * np.cos(w * t)) and np.allclose(st.x[:, 1], 0.3 * np.sin(w * t))
    A = 2 * (math.pi / 2 - math.atan(1 / 3))
    assert np.allclose(st.q[:, 1], A * np.sin(math.pi * t / 200))
    assert np.allclose(st.qd[:, 2], 12 * math.pi) and np.allclose(st.qd[:, 3], 14 * math.pi)
    # derivatives against differences of the values (smooth closed forms)
    h = 0.05
    vals = np.stack([np.hstack([s.x, s.q]) for s in (tr.evaluate(t + k * h) for k in range(-4, 5))])
    d1 = np.tensordot(D1, vals, axes=1) / h
    d2 = np.tensordot(D2, vals, axes=1) / h**2
    assert np.allclose(np.hstack([st.xd, st.qd]), d1, atol=1e-9)
    assert np.allclose(np.hstack([st.xdd, st.qdd]), d2, atol=1e-7)
    assert pk.trajectory.builtin("polishing-eq38", y_reading="cos").evaluate(0.0).x[0, 1] == pytest.approx(0.3)
    with pytest.raises(ModelError, match="unknown built-in"):
        pk.trajectory.builtin("nope")


def _fast_function(robot):
    """A fast smooth motion of the polishing robot (analytic derivatives): x, y, z about a
    point, serial joints moving too."""
    a = np.array([0.08, 0.06, 0.05])
    w = np.array([2.0, 3.0, 1.7])
    c = np.array([0.1, -0.05, 1.1])

    def f(t):
        return np.column_stack([c[i] + a[i] * np.sin(w[i] * t) for i in range(3)] + [np.sin(t + k) for k in range(4)])

    def df(t):
        return np.column_stack([a[i] * w[i] * np.cos(w[i] * t) for i in range(3)] + [np.cos(t + k) for k in range(4)])

    def ddf(t):
        return np.column_stack([-a[i] * w[i]**2 * np.sin(w[i] * t) for i in range(3)] + [-np.sin(t + k) for k in range(4)])

    return pk.trajectory.from_function(robot, f, df, ddf, name="fast")


def _fd_check(robot, tr, times, h):
    """max relative errors (v, a, omega, alpha) of rigid_motion against 8th-order differences
    of the solved poses' body frames, over every body."""
    offs = np.arange(-4, 5)
    worst = {"v": 0.0, "a": 0.0, "omega": 0.0, "alpha": 0.0}
    for t0 in times:
        m = pk.trajectory.rigid_motion(robot, tr, t0 + offs * h)
        for key, b in m.bodies.items():
            p, R = b.p_O, b.R
            v_fd = np.tensordot(D1, p, axes=1) / h
            a_fd = np.tensordot(D2, p, axes=1) / h**2
            Rd = np.tensordot(D1, R, axes=1) / h
            Rdd = np.tensordot(D2, R, axes=1) / h**2
            W = Rd @ R[4].T
            w_fd = np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2
            # d/dt(Rd R^T) = Rdd R^T + Rd Rd^T = hat(alpha)
            A = Rdd @ R[4].T + Rd @ Rd.T
            al_fd = np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]]) / 2
            for name, got, ref in (("v", b.v_O[4], v_fd), ("a", b.a_O[4], a_fd),
                                   ("omega", b.omega[4], w_fd), ("alpha", b.alpha[4], al_fd)):
                scale = max(1e-3, np.abs(ref).max())
                worst[name] = max(worst[name], float(np.abs(got - ref).max() / scale))
    return worst


def test_rigid_motion_against_finite_differences(polishing):
    """Every body's velocity, acceleration, angular velocity and acceleration against
    8th-order differences of the pose sequence, at random times of a fast motion."""
    tr = _fast_function(polishing)
    rng = np.random.default_rng(3)
    worst = _fd_check(polishing, tr, rng.uniform(0, 5, size=3), h=2e-3)
    assert max(worst.values()) < 1e-6, worst


def _oscillating(robot):
    """Each independent coordinate oscillating about home over a tenth of its range (its
    derivatives by the callable's finite differences)."""
    ind = robot.pose_spec.independent
    home = np.array([c.home for c in ind])
    span = np.array([c.upper - c.lower for c in ind])

    def f(t):
        return np.column_stack([home[i] + 0.1 * span[i] * np.sin((i + 1) * 0.7 * t) for i in range(len(ind))])

    return pk.trajectory.from_function(robot, f, h=1e-3)


@pytest.mark.parametrize("name", ["sprint_z3", "hexapod_6ups", "rps_3", "tricept"])
def test_rigid_motion_fd_other_robots(name):
    """The same on the other bundled robots (ZXZ and XYZ angles; PRS, UPS, RPS, UP(S) limbs;
    dependent angles and positions), each independent coordinate oscillating over a tenth of
    its range; derivatives of the callable by its finite differences."""
    robot = pk.load_robot(ROBOTS / f"{name}.yaml")
    worst = _fd_check(robot, _oscillating(robot), [0.4, 1.1], h=2e-3)
    assert max(worst.values()) < 1e-6, worst


def test_platform_motion_is_the_trajectory_derivative(polishing):
    """The platform origin's velocity and acceleration equal the trajectory's analytic xd,
    xdd (the pose coordinates are the platform origin's position)."""
    tr = _fast_function(polishing)
    t = np.array([0.4, 1.3, 2.9])
    m = pk.trajectory.rigid_motion(polishing, tr, t)
    st = tr.evaluate(t)
    assert np.max(np.abs(m.platform.p_O - st.x)) < 1e-12
    assert np.max(np.abs(m.platform.v_O - st.xd)) < 1e-12
    assert np.max(np.abs(m.platform.a_O - st.xdd)) < 1e-12
    # link frames: origin at the link's start joint's child frame, where its beam nodes
    # start (after a telescopic P joint the beam starts at the gland, q before that origin)
    pose = m.poses[1]
    for limb, model_limb in zip(pose.limbs, polishing.limbs):
        for k, link in enumerate(limb.links):
            start = np.asarray(link.p_base_start, float)
            js, joint = limb.joints[k], model_limb.joints[k]
            if joint.telescopic is not None:
                start = start + js.R_base_parent @ joint.axis * js.q[0]
            assert np.allclose(m.bodies[link.key].p_O[1], start, atol=1e-12)


def test_out_of_range_names_the_time(polishing):
    def f(t):
        return np.column_stack([0.2 * t, 0 * t, 1.1 + 0 * t, 0 * t, 0 * t, 0 * t, 0 * t])

    tr = pk.trajectory.from_function(polishing, f, name="ramp")
    with pytest.raises(KinematicsError, match=r"at t = 2 s: coordinate x"):
        pk.trajectory.rigid_motion(polishing, tr, np.array([0.0, 1.0, 2.0]))


def test_unreachable_names_the_time_and_limb(sprint):
    def f(t):
        return np.column_stack([0 * t, 0.3 * t, 0.875 + 0 * t])

    tr = pk.trajectory.from_function(sprint, f, name="tilt")
    with pytest.raises(KinematicsError, match=r"at t = ") as err:
        pk.trajectory.rigid_motion(sprint, tr, np.linspace(0.0, 20.0, 11), check_range=False)
    assert err.value.limb is not None


# ---------------------------------------------------------------------------------- tables

def _write(tmp_path, text, name="traj.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _table_text(rows=12, nan_row=None, back_row=None, extra=""):
    lines = ["# a test table", f"t, x [mm], y [mm], z [mm], theta_5, theta_6, theta_7, theta_8{extra}"]
    for k in range(rows):
        t = 0.1 * k
        if back_row == k:
            t = 0.05
        vals = [t, 300 * math.cos(t), 300 * math.sin(t), 1100, t, 0, 12 * t, 14 * t]
        cells = ["nan" if (nan_row == k and i == 2) else repr(v) for i, v in enumerate(vals)]
        lines.append(", ".join(cells + (["1"] if extra else [])))
    return "\n".join(lines) + "\n"


def test_table_spline(polishing, tmp_path):
    p = _write(tmp_path, _table_text(rows=40))
    tr = pk.trajectory.table(p, polishing)
    assert tr.coordinates == ("x", "y", "z") and tr.serial_joints == polishing.serial_chain.joint_names
    t = np.array([0.55, 1.23, 2.5])
    st = tr.evaluate(t)
    # quintic spline of 0.3 cos t on a 0.1 s grid: values, velocity, acceleration close to exact
    assert np.allclose(st.x[:, 0], 0.3 * np.cos(t), atol=1e-8)
    assert np.allclose(st.xd[:, 0], -0.3 * np.sin(t), atol=1e-6)
    assert np.allclose(st.xdd[:, 0], -0.3 * np.cos(t), atol=1e-4)
    assert tr.spacing == pytest.approx(0.1)
    with pytest.raises(ModelError, match="defined on"):
        tr.evaluate(10.0)


def test_table_nan_has_file_and_line(polishing, tmp_path):
    p = _write(tmp_path, _table_text(nan_row=4))
    with pytest.raises(ModelError) as err:
        pk.trajectory.table(p, polishing)
    assert err.value.file == str(p) and err.value.line == 2 + 4 + 1


def test_table_time_not_increasing(polishing, tmp_path):
    p = _write(tmp_path, _table_text(back_row=5))
    with pytest.raises(ModelError, match="not strictly increasing") as err:
        pk.trajectory.table(p, polishing)
    assert err.value.file == str(p) and err.value.line == 2 + 5 + 1


def test_table_unknown_column_named(polishing, tmp_path):
    p = _write(tmp_path, _table_text(extra=", gamma"))
    with pytest.raises(ModelError, match="'gamma'") as err:
        pk.trajectory.table(p, polishing)
    assert err.value.line == 2


def test_table_netcdf(polishing, tmp_path):
    import xarray as xr

    t = np.linspace(0, 2, 30)
    ds = xr.Dataset({"x": ("time", 300 * np.cos(t), {"units": "mm"}), "y": ("time", 0.3 * np.sin(t)),
                     "z": ("time", np.full_like(t, 1.1)),
                     **{f"theta_{k}": ("time", k * t) for k in (5, 6, 7, 8)}}, coords={"time": t})
    p = tmp_path / "traj.nc"
    ds.to_netcdf(p)
    tr = pk.trajectory.table(p, polishing)
    assert tr.evaluate(1.0).x[0, 0] == pytest.approx(0.3 * math.cos(1.0), abs=1e-6)
    ds["y"][3] = np.nan
    q = tmp_path / "bad.nc"
    ds.to_netcdf(q)
    with pytest.raises(ModelError, match="NaN") as err:
        pk.trajectory.table(q, polishing)
    assert err.value.file == str(q) and "[3]" in err.value.path


def test_function_finite_differences_default(polishing):
    """Without derivatives, 6th-order differences of the callable (stated accuracy)."""
    def f(t):
        return {"x": 0.1 * np.sin(2 * t), "y": 0 * t, "z": 1.1 + 0 * t, "theta_5": t, "theta_6": 0 * t,
                "theta_7": 12 * math.pi * t, "theta_8": 14 * math.pi * t}

    st = pk.trajectory.from_function(polishing, f).evaluate(np.array([0.3, 1.0]))
    assert np.allclose(st.xd[:, 0], 0.2 * np.cos(2 * np.array([0.3, 1.0])), atol=1e-12)
    assert np.allclose(st.xdd[:, 0], -0.4 * np.sin(2 * np.array([0.3, 1.0])), atol=1e-7)
    with pytest.raises(ModelError, match="did not return"):
        pk.trajectory.from_function(polishing, lambda t: {"x": t}).evaluate(0.0)


def test_slowed():
    tr = pk.trajectory.builtin("polishing-eq38")
    s = tr.slowed(4.0)
    a, b = tr.evaluate(2.0), s.evaluate(8.0)
    assert np.allclose(a.x, b.x) and np.allclose(a.xd / 4, b.xd) and np.allclose(a.xdd / 16, b.xdd)


def test_link_nodes_move_with_their_body(polishing):
    """The KED's node rule: a link's end point (its last beam node) moves as a point of its
    body, a = a_O + alpha x r + omega x (omega x r), r = p_end - p_O; checked against 8th-order
    differences of the solved poses' link end points (the end is fixed in the body frame, also
    for a telescopic rod, whose beam start slides with the stroke)."""
    tr = _fast_function(polishing)
    h, t0 = 2e-3, 1.3
    m = pk.trajectory.rigid_motion(polishing, tr, t0 + np.arange(-4, 5) * h)
    worst = 0.0
    for i, limb in enumerate(m.poses[4].limbs):
        for j, link in enumerate(limb.links):
            ends = np.array([p.limbs[i].links[j].p_base_end for p in m.poses])
            b = m.bodies[link.key]
            r_body = b.R[4].T @ (ends[4] - b.p_O[4])
            _, v, a = b.point(r_body)
            a_fd = np.tensordot(D2, ends, axes=1) / h**2
            v_fd = np.tensordot(D1, ends, axes=1) / h
            worst = max(worst, np.abs(a[4] - a_fd).max() / max(1e-3, np.abs(a_fd).max()),
                        np.abs(v[4] - v_fd).max() / max(1e-3, np.abs(v_fd).max()))
    assert worst < 1e-6, worst


def test_platform_at_interpolates_the_rigid_motion(polishing):
    """platform_at: exact at the samples; between them the quintic Hermite interpolation of the
    coordinates through values, rates and accelerations converges like h^6 in position and
    h^4 in acceleration (halving the spacing: ratios 64 and 16; asserted > 40 and > 12, the
    coarsest grid being pre-asymptotic)."""
    tr = _fast_function(polishing)
    fine = np.linspace(0.0, 2.0, 41)
    ref = pk.trajectory.rigid_motion(polishing, tr, fine)
    errs = []
    for n in (5, 9, 17):
        m = pk.trajectory.rigid_motion(polishing, tr, np.linspace(0.0, 2.0, n))
        at = m.platform_at(m.t)
        for f in ("R", "p_O", "v_O", "a_O", "omega", "alpha"):
            assert np.allclose(getattr(at, f), getattr(m.platform, f), atol=1e-12), f
        P = m.platform_at(fine)
        errs.append({f: float(np.abs(getattr(P, f) - getattr(ref.platform, f)).max())
                     for f in ("R", "p_O", "v_O", "a_O", "omega", "alpha")})
        assert np.allclose(np.einsum("nij,nkj->nik", P.R, P.R), np.eye(3), atol=1e-13)
    for a, b in zip(errs[:-1], errs[1:]):
        assert a["p_O"] / b["p_O"] > 40 and a["R"] / b["R"] > 40, errs
        assert a["a_O"] / b["a_O"] > 12 and a["alpha"] / b["alpha"] > 12, errs
    with pytest.raises(ModelError, match="outside"):
        m.platform_at(3.0)


def _assert_same_motion(got, ref, tol):
    """Every body's motion, joint rate and acceleration and pose coordinate of ``got`` equals
    ``ref``'s to ``tol`` relative to the field's largest magnitude (at least 1)."""
    assert list(got.bodies) == list(ref.bodies)
    for key, b in ref.bodies.items():
        for field in ("R", "p_O", "v_O", "a_O", "omega", "alpha"):
            a, r = getattr(got.bodies[key], field), getattr(b, field)
            assert np.abs(a - r).max() <= tol * max(np.abs(r).max(), 1.0), (key, field)
    for g, want in ((got.joint_rates, ref.joint_rates), (got.joint_accelerations, ref.joint_accelerations)):
        assert list(g) == list(want)
        for key in want:
            assert np.abs(g[key] - want[key]).max() <= tol * max(np.abs(want[key]).max(), 1.0), key
    for a, r in ((got.coords, ref.coords), (got.coords_d, ref.coords_d), (got.coords_dd, ref.coords_dd)):
        assert np.abs(a - r).max() <= tol * max(np.abs(r).max(), 1.0)


def _robot_and_trajectory(name):
    robot = pk.load_robot(ROBOTS / f"{name}.yaml")
    if name == "polishing_5dof":  # its own trajectory (it drives the serial chain too)
        return robot, pk.trajectory.load("polishing-eq38", robot), np.linspace(0.0, 40.0, 13)
    # as test_rigid_motion_fd_other_robots, within the coordinates' ranges
    return robot, _oscillating(robot), np.linspace(0.4, 1.1, 13)


@pytest.mark.parametrize("name", ["polishing_5dof", "sprint_z3", "hexapod_6ups", "rps_3", "tricept"])
def test_batched_rigid_motion_equals_the_per_sample_path(name, monkeypatch):
    """The rates, bias and accelerations of all samples at once against the same samples one
    at a time (the batch of one a re-solved sample takes): the same to round-off; with no
    batched closure at all (each sample's Newton from the previous sample's predictor) the
    same to the closure's tolerance."""
    import importlib

    rmod = importlib.import_module("pkm_ked.trajectory.rigid_motion")  # the module, not the function
    robot, tr, t = _robot_and_trajectory(name)
    fast = rmod.rigid_motion(robot, tr, t)
    rates = rmod._rates

    def one_at_a_time(spec, X, Xd, Xdd, x, evs):
        parts = [rates(spec, X[i:i + 1], Xd[i:i + 1], Xdd[i:i + 1], x[i:i + 1], evs[i:i + 1])
                 for i in range(len(evs))]
        return tuple(np.concatenate(p) for p in zip(*parts))

    with monkeypatch.context() as m:
        m.setattr(rmod, "_rates", one_at_a_time)
        loop = rmod.rigid_motion(robot, tr, t)
    with monkeypatch.context() as m:
        m.setattr(rmod, "_batch_x", lambda *a, **k: None)
        cold = rmod.rigid_motion(robot, tr, t)
    _assert_same_motion(fast, loop, 1e-12)
    _assert_same_motion(fast, cold, 1e-8)


@pytest.mark.parametrize("name", ["polishing_5dof", "hexapod_6ups"])
def test_batched_sample_off_the_branch_is_solved_from_its_predictor(name, monkeypatch):
    """A sample whose batched closure jumps away from the previous sample's branch (here a
    joint angle wrapped by 2 pi, or a sample the batch did not close) is solved on its own
    from the previous sample's predictor: the motion is the continuous one, to the closure's
    tolerance, and the later samples still take the batched closure."""
    import importlib

    rmod = importlib.import_module("pkm_ked.trajectory.rigid_motion")
    robot, tr, t = _robot_and_trajectory(name)
    ref = rmod.rigid_motion(robot, tr, t)
    from pkm_ked.kinematics.chain import compile_robot

    spec = compile_robot(robot)
    ls = next(ls for ls in spec.limbs if any(js.type in ("R", "U") for js in ls.joints[:-1]))
    js = next(js for js in ls.joints[:-1] if js.type in ("R", "U"))
    col = ls.x_offset + js.offset
    batch_x = rmod._batch_x
    solved = []

    def jumping(robot, X):
        xb = batch_x(robot, X)
        xb[4, col] += 2.0 * np.pi  # the same pose, another value of the angle
        xb[7] = np.nan  # not closed by the batch
        return xb

    def counted(*args):
        solved.append(args[4])
        return rmod_solved(*args)

    rmod_solved = rmod._solved
    with monkeypatch.context() as m:
        m.setattr(rmod, "_batch_x", jumping)
        m.setattr(rmod, "_solved", counted)
        got = rmod.rigid_motion(robot, tr, t)
    assert solved == [float(t[0]), float(t[4]), float(t[7])]  # the first sample and the two off the batch
    _assert_same_motion(got, ref, 1e-8)
    assert abs(got.poses[4].joint(js.joint.key).q[0] - ref.poses[4].joint(js.joint.key).q[0]) < 1e-8
