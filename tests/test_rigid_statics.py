"""The 3-PRS's joint reactions follow from rigid-body statics alone (validation_notes.md, item 1).

A PRS limb with its actuator locked, massless, transmits at its S joint a force along the
limb axis w and along the revolute axis u only: the R joint is free about u, so the limb's
moment about u at C_i, l (w x f) . u = -l f . v, must vanish. Three limbs give six unknowns
(a_i, b_i), f_i = a_i w_i + b_i u_i the force of limb i on the platform at B_i, for the six
equations of the platform's equilibrium. This file builds that 6x6 system from the pose's
geometry (joint centres and the R axis; no stiffness), solves it, and checks:

* the library's S and R reactions equal it to 1e-6 relative (S: f_i, no moment; R, the
  carriage on the massless limb: f_i and the moment (B_i - C_i) x f_i), for both assembly
  branches and several poses, under an external wrench and under the platform's weight;
* scaling every joint spring (per direction) and the limbs' E and G by random factors leaves
  the library's reactions unchanged to 1e-6 and changes the platform deflection by more than
  1e-3 relative (hypothesis);
* the independent OpenSees reference (fe_reference) agrees with the rigid solution too, on the
  hand-built 3-PRS, with its own geometry (no pkm_ked kinematics).
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from peers import require  # noqa: E402

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
TOL = 1e-6
P_UPPER = 1.41583  # the Sprint Z3's other assembly branch: carriage above the platform


def rigid_prs_reactions(pose, joint_axis_R, applied_wrench, ref_point):
    """Rigid-body statics of a 3-PRS platform.

    ``joint_axis_R[limb]``: the revolute axis u_i (base frame); ``applied_wrench``: (6,) force
    and moment about ``ref_point`` applied to the platform (base frame). Returns
    {limb: (f_i, C_i, B_i)} with f_i the force of limb i on the platform at B_i."""
    A = np.zeros((6, 6))
    geo = {}
    for i, ls in enumerate(pose.limbs):
        B = np.asarray(pose.joint(f"{ls.name}.S").p_base, float)
        C = np.asarray(pose.joint(f"{ls.name}.R").p_base, float)
        w = (B - C) / np.linalg.norm(B - C)
        u = np.asarray(joint_axis_R[ls.name], float)
        u = u / np.linalg.norm(u)
        assert abs(u @ w) < 1e-9, "the R axis must be normal to the limb"
        r = B - np.asarray(ref_point, float)
        for col, e in ((2 * i, w), (2 * i + 1, u)):
            A[:3, col] = e
            A[3:, col] = np.cross(r, e)
        geo[ls.name] = (u, w, C, B)
    assert np.linalg.cond(A) < 1e8, "singular rigid statics (a constraint singularity)"
    x = np.linalg.solve(A, -np.asarray(applied_wrench, float))
    out = {}
    for i, ls in enumerate(pose.limbs):
        u, w, C, B = geo[ls.name]
        out[ls.name] = (x[2 * i] * w + x[2 * i + 1] * u, C, B)
    return out


def _rel(a, b, scale):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / scale)


def check_against_rigid(reactions, rigid, tol=TOL):
    """Library (or reference) reactions against the rigid solution; returns the max
    relative difference (relative to the largest force component of the robot, moments
    over the limb length)."""
    big = max(np.max(np.abs(f)) for f, _, _ in rigid.values())
    worst = 0.0
    for name, (f, C, B) in rigid.items():
        l = np.linalg.norm(B - C)
        rS, rR = reactions[f"{name}.S"], reactions[f"{name}.R"]
        worst = max(worst, _rel(rS.force, f, big), _rel(rS.moment, np.zeros(3), big * l),
                    _rel(rR.force, f, big), _rel(rR.moment, np.cross(B - C, f), big * l))
    assert worst <= tol, worst
    return worst


# ------------------------------------------------------------------ the library

def _library():
    from pkm_ked.solvers.static import solve_static
    from pkm_ked.topology import load_robot

    return load_robot, solve_static


def unlimited(robot):
    """``robot`` without joint limits: the file's limits are the lower branch's (the upper
    branch, carriage above the platform and limbs turned over, is another machine)."""
    limbs = tuple(dataclasses.replace(l, joints=tuple(dataclasses.replace(j, limits=(), cone=None)
                                                      for j in l.joints)) for l in robot.limbs)
    return dataclasses.replace(robot, limbs=limbs)


def sprint(branch="lower"):
    load_robot, _ = _library()
    robot = load_robot(ROBOTS / "sprint_z3_massless_limbs.yaml")
    if branch == "lower":
        return robot
    limbs = tuple(dataclasses.replace(l, joints=(dataclasses.replace(l.joints[0], initial=(P_UPPER,)),)
                                      + l.joints[1:]) for l in unlimited(robot).limbs)
    return dataclasses.replace(robot, limbs=limbs)


def r_axes(robot, pose):
    """The R joints' axes in the base frame, from the joint's frame and its axis."""
    out = {}
    for limb in robot.limbs:
        jR = next(j for j in limb.joints if j.name == "R")
        out[limb.name] = np.asarray(pose.joint(jR.key).R_base_child, float) @ np.asarray(jR.axis, float)
    return out


POSES = [dict(), dict(theta=math.radians(20.0), psi=math.radians(30.0)),
         dict(theta=math.radians(35.0), psi=math.radians(200.0), p_z=0.8),
         dict(theta=math.radians(10.0), psi=math.radians(100.0), p_z=0.95)]
WRENCH = np.array([1500.0, -700.0, 2200.0, 120.0, -80.0, 45.0])


@pytest.mark.parametrize("branch", ["lower", "upper"])
@pytest.mark.parametrize("pose_index", range(len(POSES)))
def test_library_reactions_are_the_rigid_statics(branch, pose_index):
    _, solve_static = _library()
    robot = sprint(branch)
    pose = robot.pose(**POSES[pose_index])
    ref = np.asarray(pose.p_base_reference, float)
    axes = r_axes(robot, pose)
    # external wrench at a point off the reference point
    q = ref + np.array([0.04, 0.02, -0.15])
    res = solve_static(robot, pose, gravity=False, wrench=WRENCH, point=q)
    applied = np.concatenate([WRENCH[:3], WRENCH[3:] + np.cross(q - ref, WRENCH[:3])])
    worst_w = check_against_rigid(res.reactions, rigid_prs_reactions(pose, axes, applied, ref))
    # the file's gravity: the paper's reading has massless limbs, so only the platform's weight acts
    assert all(l.material.rho == 0.0 for limb in robot.limbs for l in limb.links if hasattr(l, "sections"))
    res = solve_static(robot, pose, gravity=True)
    pf = robot.platform
    c = np.asarray(pose.p_base_platform) + np.asarray(pose.R_base_platform) @ pf.center_of_mass
    assert not robot.payloads
    W = pf.mass * np.asarray(robot.gravity)
    applied = np.concatenate([W, np.cross(c - ref, W)])
    worst_g = check_against_rigid(res.reactions, rigid_prs_reactions(pose, axes, applied, ref))
    print(f"rigid statics {branch} pose {pose_index}: wrench {worst_w:.2e}, gravity {worst_g:.2e}")


def scaled(robot, spring_factors, e_factors, g_factors):
    """Every spring direction of every joint and each limb's E and G scaled independently."""
    from pkm_ked.model.material import Material
    from pkm_ked.model.robot import SpringSet

    limbs, it = [], iter(spring_factors)
    for li, limb in enumerate(robot.limbs):
        joints = []
        for j in limb.joints:
            k = np.array(j.springs.stiffness, float)
            for d, s in enumerate(j.springs.status):
                if s == "spring":
                    k[d] *= next(it)
            joints.append(dataclasses.replace(j, springs=SpringSet(status=j.springs.status, stiffness=k)))
        links = []
        for link in limb.links:
            if hasattr(link, "material"):
                m = link.material
                link = dataclasses.replace(link, material=Material(E=m.E * e_factors[li], nu=m.nu, rho=m.rho,
                                                                   G=m.G * g_factors[li]))
            links.append(link)
        limbs.append(dataclasses.replace(limb, joints=tuple(joints), links=tuple(links)))
    return dataclasses.replace(robot, limbs=tuple(limbs))


@pytest.fixture(scope="module")
def sprint_case():
    robot = sprint("lower")
    pose = robot.pose(theta=math.radians(25.0), psi=math.radians(70.0), p_z=0.85)
    _, solve_static = _library()
    base = solve_static(robot, pose, gravity=True, wrench=WRENCH)
    return robot, pose, base


N_SPRINGS = 3 * (5 + 3)  # R: 5 springs, S: 3, per limb
factor = st.floats(min_value=0.05, max_value=20.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(springs=st.lists(factor, min_size=N_SPRINGS, max_size=N_SPRINGS),
       e=st.lists(factor, min_size=3, max_size=3), g=st.lists(factor, min_size=3, max_size=3))
def test_reactions_do_not_depend_on_stiffness(sprint_case, springs, e, g):
    robot, pose, base = sprint_case
    _, solve_static = _library()
    assert sum(s == "spring" for limb in robot.limbs for j in limb.joints for s in j.springs.status) == N_SPRINGS
    factors = np.array(springs + e + g)
    res = solve_static(scaled(robot, springs, e, g), pose, gravity=True, wrench=WRENCH)
    big = max(np.max(np.abs(np.concatenate([r.force, r.moment]))) for r in base.reactions.values())
    for key, r0 in base.reactions.items():
        r1 = res.reactions[key]
        assert _rel(np.concatenate([r1.force, r1.moment]), np.concatenate([r0.force, r0.moment]), big) <= TOL, key
    if np.max(np.abs(np.log(factors))) > 0.05:  # some stiffness really changed
        d0, d1 = base.platform_displacement, res.platform_displacement
        assert np.max(np.abs(d1 - d0)) > 1e-3 * np.max(np.abs(d0))


# ------------------------------------------------------------------ the OpenSees reference

@pytest.fixture(scope="module")
def opensees():
    from fe_reference import opensees_model as fe

    require("openseespy", fe.import_opensees)
    return fe


@pytest.mark.parametrize("branch", ["lower", "upper"])
def test_opensees_reference_is_the_rigid_statics(opensees, branch):
    """The reference on the hand-built 3-PRS (its own closed-form geometry) with massless
    limbs: reactions equal the rigid solution, for any stiffness."""
    from fe_reference.hand_3prs import pose_3prs, robot_3prs

    applied = np.array([900.0, 400.0, -1800.0, 60.0, 110.0, -35.0])
    for scale in ({}, {"R": 7.0, "S": 0.2}):
        robot = robot_3prs(stiffness_scale=scale, E_scale=3.0 if scale else 1.0)
        pose = pose_3prs(robot, psi=math.radians(140.0), theta=math.radians(30.0), p_z=0.9, branch=branch)
        res = opensees.solve_opensees(robot, pose, gravity=False, wrench=applied)
        axes = {ls.name: ls.R_base_limb[:, 0] for ls in pose.limbs}
        check_against_rigid(res.reactions, rigid_prs_reactions(pose, axes, applied, pose.p_base_reference),
                            tol=1e-9)
