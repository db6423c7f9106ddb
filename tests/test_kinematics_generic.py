"""Robots other than the paper's: a 6-UPS hexapod, a 3-RPS, a 3-RRS (no closed form), a
3-PRS with horizontal guideways, a 3UPS/UP; the robot files; sweeps; state conventions.

Expected numbers: closed-form leg lengths (|B_i A_i| = fixed lengths + stroke); the
revolute-plane argument behind Eq. (4) of the Sprint Z3 paper, which holds for any 3-xRS
whose R axes stay tangential and fixed in direction (B_i confined to the radial vertical
plane of limb i): p_x = 0.5 r_p (1 - cos theta) cos 2psi, p_y = -0.5 r_p (1 - cos theta)
sin 2psi, phi = -psi.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import kin_robots as kr
from pkm_ked.errors import KinematicsError
from pkm_ked.kinematics import element_frame, limb_ik, limb_pattern, compile_robot, solve_pose, solve_poses
from pkm_ked.model.pose import Pose
from pkm_ked.rotations import rot_axis, rot_x, rot_y

ROOT = Path(__file__).resolve().parents[1]
RNG = np.random.default_rng(7)


def eq4(psi, theta, r_p):
    k = 0.5 * r_p * (1.0 - math.cos(theta))
    return k * math.cos(2 * psi), -k * math.sin(2 * psi), -psi


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _uniform_coords(robot, scale=0.8):
    out = {}
    for c in robot.pose_spec.independent:
        mid, half = 0.5 * (c.lower + c.upper), 0.5 * (c.upper - c.lower)
        out[c.name] = mid + scale * half * RNG.uniform(-1, 1)
    return out


# ---------------------------------------------------------------- 6-UPS hexapod


@pytest.fixture(scope="module")
def hexapod():
    return kr.hexapod()


def test_hexapod_numeric_agrees_with_closed_form(hexapod):
    """Numeric solve warm-started from home (so LM does the work), vs closed-form UPS."""
    home = hexapod.home_pose()
    for _ in range(10):
        coords = _uniform_coords(hexapod)
        pose = solve_pose(hexapod, coords, initial=home)
        assert pose.closure_residual < 1e-12
        for lim in pose.limbs:
            sol = limb_ik(hexapod, lim.name, pose.p_base_platform, pose.R_base_platform)
            np.testing.assert_allclose(sol.q, np.concatenate([lim.joints[0].q, lim.joints[1].q]), atol=1e-10)
            # leg length = l_cyl + q + l_rod (the P stroke is the leg length minus fixed lengths)
            U, P, S = lim.joints
            assert np.linalg.norm(S.p_base - U.p_base) == pytest.approx(0.4 + P.q[0] + 0.3, abs=1e-12)


def test_hexapod_all_coordinates_independent(hexapod):
    coords = dict(x=0.05, y=-0.03, z=0.85, rx=0.1, ry=-0.05, rz=0.2)
    pose = solve_pose(hexapod, coords)
    assert pose.coords == pytest.approx(coords, abs=1e-15)
    np.testing.assert_allclose(pose.p_base_platform, [0.05, -0.03, 0.85], atol=0)
    for lim, limb in zip(pose.limbs, hexapod.limbs):
        np.testing.assert_allclose(lim.joints[-1].p_base,
                                   pose.p_base_platform + pose.R_base_platform @ limb.platform_origin.xyz, atol=1e-15)


def test_hexapod_u_joint_frames(hexapod):
    pose = solve_pose(hexapod, dict(x=0.05, rx=0.2, rz=-0.1))
    for lim in pose.limbs:
        U = lim.joints[0]
        q1, q2 = U.q
        np.testing.assert_allclose(U.R_base_spring, U.R_base_parent @ rot_x(q1), atol=1e-14)
        np.testing.assert_allclose(U.R_base_child, U.R_base_spring @ rot_y(q2), atol=1e-14)
        # no R joint and no frame_joint: the limb frame is the first joint's child frame
        np.testing.assert_allclose(lim.R_base_limb, U.R_base_child, atol=0)
        # elastic links start and end at the joint centres (cylinder ends at the P frame origin)
        cyl, rod = lim.links
        np.testing.assert_allclose(cyl.p_base_start, U.p_base, atol=0)
        np.testing.assert_allclose(rod.p_base_end, lim.joints[2].p_base, atol=1e-15)
        np.testing.assert_allclose(rod.p_base_start, lim.joints[1].p_base, atol=0)
        assert cyl.length == pytest.approx(0.4, abs=1e-12)
        assert rod.length == pytest.approx(0.3, abs=1e-12)


# ---------------------------------------------------------------- 3-RPS, 3-RRS, 3-PRS horizontal


@pytest.mark.parametrize("make,r_p", [(kr.rps3, 0.2), (kr.rrs3, 0.2), (kr.prs3_horizontal, 0.2)])
def test_eq4_holds_for_other_3xRS(make, r_p):
    robot = make()
    for _ in range(6):
        c = _uniform_coords(robot)
        c["psi"] = RNG.uniform(0, 2 * math.pi)
        pose = solve_pose(robot, c)
        px, py, phi = eq4(c["psi"], c["theta"], r_p)
        assert abs(pose.coords["p_x"] - px) < 1e-10
        assert abs(pose.coords["p_y"] - py) < 1e-10
        assert abs(_wrap(pose.coords["phi"] - phi)) < 1e-10
        assert pose.closure_residual < 1e-12


def test_rrs_has_no_closed_form_and_solves_numerically():
    robot = kr.rrs3()
    spec = compile_robot(robot)
    assert all(limb_pattern(ls) is None for ls in spec.limbs)
    pose = solve_pose(robot, dict(psi=0.3, theta=0.25, p_z=0.65))
    for lim in pose.limbs:
        R1, R2, S = lim.joints
        assert np.linalg.norm(R2.p_base - R1.p_base) == pytest.approx(0.4, abs=1e-12)
        assert np.linalg.norm(S.p_base - R2.p_base) == pytest.approx(0.5, abs=1e-12)
        assert R2.q[0] < 0  # elbow-out branch from Joint.initial
        # the limb frame is the first R joint's child frame
        np.testing.assert_allclose(lim.R_base_limb, R1.R_base_child, atol=0)


def test_rps_closed_form_matches_numeric():
    robot = kr.rps3()
    for _ in range(5):
        pose = solve_pose(robot, _uniform_coords(robot))
        for lim in pose.limbs:
            sol = limb_ik(robot, lim.name, pose.p_base_platform, pose.R_base_platform)
            np.testing.assert_allclose(sol.q, np.concatenate([lim.joints[0].q, lim.joints[1].q]), atol=1e-10)


def test_horizontal_prs_pz_out_of_reach_names_limb():
    robot = kr.prs3_horizontal()
    with pytest.raises(KinematicsError) as exc:
        solve_pose(robot, dict(p_z=0.9), check_range=False)
    err = exc.value
    assert err.limb in {"limb1", "limb2", "limb3"}
    assert "|C_iB_i| = l" in err.constraint and "0.9 m > l = 0.55 m" in err.constraint
    assert "limb" in str(err) and err.hint


# ---------------------------------------------------------------- 3UPS/UP (dataclasses and the robot file)


def _check_ups_up(robot, pose, fixed_lengths, up_fixed):
    names = [l.name for l in robot.limbs]
    up_name = names[-1]
    assert pose.closure_residual < 1e-12
    for lim, limb in zip(pose.limbs, robot.limbs):
        if lim.name == up_name:
            U, P, A = lim.joints
            # fixed to the platform: the platform frame is the chain's end frame
            np.testing.assert_allclose(A.R_base_parent, pose.R_base_platform, atol=1e-12)
            np.testing.assert_allclose(U.R_base_child, pose.R_base_platform, atol=1e-12)
            assert np.linalg.norm(pose.p_base_platform - U.p_base) == pytest.approx(up_fixed + P.q[0], abs=1e-12)
            continue
        U, P, R, C = lim.joints
        # leg length = fixed lengths + stroke; the composite joint's Hooke centre is on the leg axis
        assert np.linalg.norm(C.p_base - U.p_base) == pytest.approx(sum(fixed_lengths) + P.q[0], abs=1e-12)
        lengths = list(fixed_lengths)
        if limb.joints[1].telescopic is not None:  # the rod's free part starts at the gland
            lengths[1] += P.q[0]
            np.testing.assert_allclose(P.p_base, P.R_base_parent @ np.zeros(3) + lim.links[0].p_base_end, atol=0)
        for link, length in zip(lim.links, lengths):
            assert link.length == pytest.approx(length, abs=1e-12)
        # closing Hooke joint: first axis (fixed in DA) perpendicular to the second (in the platform)
        a1 = C.R_base_parent @ limb.joints[3].axis
        a2 = C.R_base_child @ limb.joints[3].axis2
        assert abs(a1 @ a2) < 1e-12
        q1, q2 = C.q
        M = rot_axis(limb.joints[3].axis, q1) @ rot_axis(limb.joints[3].axis2, q2)
        np.testing.assert_allclose(C.R_base_parent.T @ C.R_base_child, M, atol=1e-12)
        np.testing.assert_allclose(C.R_base_spring, C.R_base_parent @ rot_axis(limb.joints[3].axis, q1), atol=1e-12)
        # composite closed form = numeric
        sol = limb_ik(robot, lim.name, pose.p_base_platform, pose.R_base_platform)
        q_num = np.concatenate([U.q, P.q, R.q])
        np.testing.assert_allclose(np.cos(sol.q - q_num), 1.0, atol=1e-12)
        np.testing.assert_allclose(sol.q[2], q_num[2], atol=1e-9)


def test_ups_up_dataclasses():
    robot = kr.ups3_up()
    spec = compile_robot(robot)
    assert [limb_pattern(ls) for ls in spec.limbs] == ["UPRU", "UPRU", "UPRU", "xPS"]
    for _ in range(5):
        pose = solve_pose(robot, _uniform_coords(robot))
        _check_ups_up(robot, pose, (0.3, 0.2, 0.05), 0.5)
        # the UP leg's U: platform orientation Rx(q1) Ry(q2) (its axes x then y), so the
        # dependent yaw c follows from a, b
        q1, q2 = pose.limb("up").joints[0].q
        np.testing.assert_allclose(pose.R_base_platform, rot_x(q1) @ rot_y(q2), atol=1e-12)


def test_polishing_robot_file():
    from pkm_ked.topology import load_robot

    robot = load_robot(ROOT / "robots" / "polishing_5dof.yaml")
    home = robot.home_pose()
    # the file's assumption: gap q = |A_i B_i| - 0.95 m = 0.17805 m at home
    for name in ("leg1", "leg2", "leg3"):
        assert home.joint(f"{name}.P").q[0] == pytest.approx(
            np.linalg.norm(home.joint(f"{name}.S").p_base - home.joint(f"{name}.U").p_base) - 0.95, abs=1e-12)
    assert home.joint("leg1.P").q[0] == pytest.approx(0.17805, abs=1e-5)
    assert home.joint("center.P").q[0] == pytest.approx(0.2, abs=1e-12)
    for _ in range(5):
        pose = solve_pose(robot, _uniform_coords(robot))
        _check_ups_up(robot, pose, (0.55, 0.3, 0.1), 0.9)


# ---------------------------------------------------------------- sweeps


def test_solve_poses_marks_unreachable_and_warm_starts():
    robot = kr.sprint_z3()
    seq = [dict(theta=0.1 * k) for k in range(4)] + [dict(theta=2.5, psi=0.0)] + [dict(theta=0.2, psi=1.0)]
    out = solve_poses(robot, seq, check_range=False)
    assert len(out) == 6
    assert all(isinstance(p, Pose) for i, p in enumerate(out) if i != 4)
    assert isinstance(out[4], KinematicsError) and out[4].limb
    for c, p in zip(seq, out):
        if isinstance(p, Pose):
            cold = solve_pose(robot, c, check_range=False)
            for k in cold.coords:
                assert p.coords[k] == pytest.approx(cold.coords[k], abs=1e-12)
    # out-of-range entries are marked too, not raised
    marked = solve_poses(robot, [dict(theta=0.1), dict(p_z=3.0)])
    assert isinstance(marked[0], Pose) and isinstance(marked[1], KinematicsError)


# ---------------------------------------------------------------- element frame rule


def test_element_frame_rules():
    R_child = rot_axis(np.array([0.0, 0, 1]), 0.3)
    start, end = np.zeros(3), np.array([0.0, 0.0, 2.0])
    # child x is perpendicular to the beam: y = child x
    R = element_frame(start, end, R_child)
    np.testing.assert_allclose(R[:, 0], [0, 0, 1], atol=0)
    np.testing.assert_allclose(R[:, 1], R_child[:, 0], atol=1e-15)
    np.testing.assert_allclose(R[:, 2], np.cross(R[:, 0], R[:, 1]), atol=1e-15)
    # child x along the beam: y falls back to the child frame's y
    R = element_frame(np.zeros(3), R_child[:, 0] * 0.5, R_child)
    np.testing.assert_allclose(R[:, 1], R_child[:, 1], atol=1e-15)
    # ElasticLink.y_axis given in the child frame, made orthogonal to the beam
    R = element_frame(start, end, R_child, y_axis=np.array([0.0, 1.0, 1.0]))
    np.testing.assert_allclose(R[:, 1], R_child[:, 1], atol=1e-15)


def test_unreachable_without_closed_form_names_limb():
    """3-RRS: |R1 B_i| <= l1 + l2 = 0.9 m is violated at p_z = 1.0 m (|R1 B_i| >= 1.0 m);
    the numeric solver's error names a limb and the closing S joint."""
    robot = kr.rrs3()
    with pytest.raises(KinematicsError) as exc:
        solve_pose(robot, dict(p_z=1.0), check_range=False)
    err = exc.value
    assert err.limb in {"arm1", "arm2", "arm3"}
    assert "closing S joint" in err.constraint and "position gap" in err.constraint
    assert err.hint
