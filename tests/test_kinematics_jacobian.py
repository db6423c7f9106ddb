"""Analytic Jacobians against finite differences; kinematic Jacobian and singularities.

Residual Jacobians are checked at points that do *not* close the loops (the formulas hold
everywhere), by central differences with h = 1e-6 (truncation error ~h^2, rounding ~1e-10).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import kin_robots as kr
from pkm_ked.errors import KinematicsError
from pkm_ked.kinematics import (actuated_joints, compile_robot, is_singular, jacobian, rate_jacobian,
                                singularity, solve_pose)
from pkm_ked.kinematics.closure import coords6, evaluate
from pkm_ked.kinematics.solve import _x_from_pose
from pkm_ked.rotations import euler_from_matrix, exp_so3

ROOT = Path(__file__).resolve().parents[1]
RNG = np.random.default_rng(11)


def _yaml(name):
    def make():
        from pkm_ked.topology import load_robot

        return load_robot(ROOT / "robots" / name)
    return make


ROBOTS = {
    "sprint_z3": kr.sprint_z3,
    "sprint_z3_above": lambda: kr.sprint_z3("above"),
    "rps3": kr.rps3,
    "prs3_horizontal": kr.prs3_horizontal,
    "hexapod": kr.hexapod,
    "ups3_up": kr.ups3_up,
    "sprint_z3.yaml": _yaml("sprint_z3.yaml"),
    "polishing_5dof.yaml": _yaml("polishing_5dof.yaml"),
}


@pytest.fixture(scope="module", params=list(ROBOTS))
def robot(request):
    return ROBOTS[request.param]()


def _random_pose_coords(robot, scale=0.6):
    out = {}
    for c in robot.pose_spec.independent:
        mid, half = 0.5 * (c.lower + c.upper), 0.5 * (c.upper - c.lower)
        if c.name == "psi":
            out[c.name] = RNG.uniform(0, 2 * math.pi)
        else:
            out[c.name] = mid + scale * half * RNG.uniform(-1, 1)
    return out


def _perturbed_point(robot):
    """A solved pose's (c6, q) perturbed off closure."""
    spec = compile_robot(robot)
    pose = solve_pose(robot, _random_pose_coords(robot))
    x = _x_from_pose(spec, pose) + RNG.normal(scale=0.02, size=spec.n_x)
    ind = np.array([pose.coords[spec.names[i]] for i in spec.ind_index]) + RNG.normal(scale=0.02, size=len(spec.ind_index))
    return spec, ind, x


def _F(spec, ind, x):
    return evaluate(spec, coords6(spec, ind, x), x[spec.n_dep:], jac=False).F


def test_residual_jacobian_wrt_unknowns_fd(robot):
    h = 1e-6
    for _ in range(3):
        spec, ind, x = _perturbed_point(robot)
        ev = evaluate(spec, coords6(spec, ind, x), x[spec.n_dep:], jac=True)
        Jx = ev.Jx(spec)
        J_fd = np.empty_like(Jx)
        for k in range(spec.n_x):
            dx = np.zeros(spec.n_x)
            dx[k] = h
            J_fd[:, k] = (_F(spec, ind, x + dx) - _F(spec, ind, x - dx)) / (2 * h)
        np.testing.assert_allclose(Jx, J_fd, atol=1e-8, rtol=1e-7)


def test_residual_jacobian_wrt_pose_coordinates_fd(robot):
    h = 1e-6
    for _ in range(3):
        spec, ind, x = _perturbed_point(robot)
        c6 = coords6(spec, ind, x)
        q = x[spec.n_dep:]
        ev = evaluate(spec, c6, q, jac=True)
        J_fd = np.empty_like(ev.J6)
        for k in range(6):
            dc = np.zeros(6)
            dc[k] = h
            J_fd[:, k] = (evaluate(spec, c6 + dc, q, False).F - evaluate(spec, c6 - dc, q, False).F) / (2 * h)
        np.testing.assert_allclose(ev.J6, J_fd, atol=1e-8, rtol=1e-7)


def test_residual_jacobian_wrt_platform_twist_fd(robot):
    """Jtw: perturb the platform by a twist (p + h v, exp(h omega) R) and re-read its angles."""
    h = 1e-6
    conv = robot.pose_spec.convention
    spec, ind, x = _perturbed_point(robot)
    c6 = coords6(spec, ind, x)
    q = x[spec.n_dep:]
    ev = evaluate(spec, c6, q, jac=True)

    def F_tw(t):
        R = exp_so3(t[3:]) @ ev.R
        c = np.concatenate([ev.p + t[:3], euler_from_matrix(conv, R)])
        return evaluate(spec, c, q, False).F

    J_fd = np.empty_like(ev.Jtw)
    for k in range(6):
        dt = np.zeros(6)
        dt[k] = h
        J_fd[:, k] = (F_tw(dt) - F_tw(-dt)) / (2 * h)
    np.testing.assert_allclose(ev.Jtw, J_fd, atol=1e-8, rtol=1e-7)


def test_kinematic_jacobian_fd(robot):
    """d(actuated joints)/d(independent coordinates) against differences of solved poses."""
    h = 1e-6
    coords = _random_pose_coords(robot, 0.4)
    pose = solve_pose(robot, coords)
    J = jacobian(robot, pose)
    keys = actuated_joints(robot)
    assert J.shape == (len(keys), len(robot.pose_spec.independent))

    def act(c):
        p = solve_pose(robot, c, initial=pose, check_range=False)
        return np.concatenate([p.joint(k.split("[")[0]).q for k in dict.fromkeys(k.split("[")[0] for k in keys)])

    for j, c in enumerate(robot.pose_spec.independent):
        cp, cm = dict(coords), dict(coords)
        cp[c.name] += h
        cm[c.name] -= h
        np.testing.assert_allclose(J[:, j], (act(cp) - act(cm)) / (2 * h), atol=1e-7)


def test_rate_jacobian_dependent_coordinates_fd(robot):
    h = 1e-6
    spec = compile_robot(robot)
    coords = _random_pose_coords(robot, 0.4)
    pose = solve_pose(robot, coords)
    D = rate_jacobian(robot, pose)[:spec.n_dep]
    for j, c in enumerate(robot.pose_spec.independent):
        cp, cm = dict(coords), dict(coords)
        cp[c.name] += h
        cm[c.name] -= h
        pp = solve_pose(robot, cp, initial=pose, check_range=False)
        pm = solve_pose(robot, cm, initial=pose, check_range=False)
        fd = [(pp.coords[spec.names[i]] - pm.coords[spec.names[i]]) / (2 * h) for i in spec.dep_index]
        np.testing.assert_allclose(D[:, j], fd, atol=1e-7)


def test_sprint_jacobian_at_home_closed_form():
    """At home, from Eqs. (1)-(5): d_i = B_iz - sqrt(l^2 - rho_i^2) with
    B_iz = p_z + r_p sin(theta) sin(phi + beta_i) (third row of R_0 times b_i) and rho_i
    stationary at theta = 0 (p_x, p_y and the horizontal part of R_0 b_i change at second
    order): dd_i/dp_z = 1, dd_i/dpsi = 0, dd_i/dtheta = r_p sin(beta_i)."""
    robot = kr.sprint_z3()
    pose = robot.home_pose()
    J = jacobian(robot, pose)
    names = [c.name for c in robot.pose_spec.independent]
    np.testing.assert_allclose(J[:, names.index("p_z")], 1.0, atol=1e-12)
    np.testing.assert_allclose(J[:, names.index("psi")], 0.0, atol=1e-12)
    for i in range(3):
        assert J[i, names.index("theta")] == pytest.approx(kr.R_P * math.sin(2 * math.pi * i / 3), abs=1e-12)


# ---------------------------------------------------------------- singularities


def test_home_not_singular(robot):
    pose = robot.home_pose()
    s = singularity(robot, pose)
    assert not s.singular and not is_singular(robot, pose)
    assert s.rcond_forward > 1e-3 and s.rcond_inverse > 1e-3


def test_prs_limb_perpendicular_to_guideway_is_inverse_singular():
    """r_b - r_p = l: at home each body is horizontal (the two branches of Eq. (5) meet)."""
    robot = kr.sprint_z3(r_b=kr.R_P + kr.L_BODY)
    pose = solve_pose(robot, {}, check_range=False)
    s = singularity(robot, pose)
    assert s.rcond_inverse < 1e-12 and s.singular and s.limb in {"limb1", "limb2", "limb3"}
    assert "level with the S joint" in pose.branch
    with pytest.raises(KinematicsError, match="singular") as exc:
        solve_pose(robot, {}, check_singular=True)
    assert exc.value.limb in {"limb1", "limb2", "limb3"}


def test_flat_hexapod_is_forward_singular():
    """Platform in the base plane: the legs are horizontal and the platform can move along z
    with all legs locked (a forward / parallel singularity)."""
    robot = kr.hexapod()
    pose = solve_pose(robot, dict(z=0.0), check_range=False)
    assert is_singular(robot, pose)
    assert singularity(robot, pose).rcond_forward < 1e-12
    with pytest.raises(KinematicsError, match="singular"):
        solve_pose(robot, dict(z=0.0), check_range=False, check_singular=True)
    assert not is_singular(robot, solve_pose(robot, dict(z=0.05), check_range=False))
