"""Cross-check of pkm_ked's statics against an independent OpenSees model of the same robot.

The reference (:mod:`fe_reference.opensees_model`) is built from the Robot and the Pose alone
with OpenSees' own beams, zero-length springs and constraints. The library's platform
displacement and S and R joint reactions must equal it to 1e-6 relative:

* displacement: max |u_lib - u_fe| <= 1e-6 max |u_fe| over the six components (m and rad);
* reactions: per joint, the wrench (force N, moment N m) max |w_lib - w_fe| <= 1e-6 s with
  s = max(max |w_fe|, 1e-3 max over the robot's S and R joints of max |w_fe|) (a reaction that
  vanishes by symmetry is compared at a floor of 1e-3 of the largest one).

The reference itself is checked first: a cantilever against the closed forms, the hand-built
3-PRS for platform equilibrium, the agreement of its two reaction recoveries and three-fold
symmetry, and its penalty fallback for convergence (falls tenfold per decade; Richardson).

openseespy is a test dependency: without it these tests skip, except on CI (env var CI set),
where a missing or broken openseespy fails instead of skipping.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from fe_reference import opensees_model as fe  # noqa: E402
from peers import require  # noqa: E402
from fe_reference.fixed_legs import reference_model  # noqa: E402
from fe_reference.hand_3prs import pose_3prs, robot_3prs  # noqa: E402

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
TOL = 1e-6
#: the upper assembly branch of the Sprint Z3: the carriage above the platform at home
P_UPPER = 1.41583


def test_openseespy_imports_on_ci():
    """On CI the cross-check must run: openseespy is in the test extras."""
    if not os.environ.get("CI"):
        pytest.skip("enforced only on CI (env var CI set)")
    ops = fe.import_opensees()
    assert ops.version()


@pytest.fixture(scope="module")
def opensees():
    return require("openseespy", fe.import_opensees)


# ------------------------------------------------------------------ comparison helpers

def rel_diff(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def compare(res, ref, keys) -> dict:
    """Relative differences (see module doc): displacement and the worst joint of ``keys``."""
    w_ref = {k: ref.reactions[k].wrench for k in keys}
    w_lib = {k: np.concatenate([res.reactions[k].force, res.reactions[k].moment]) for k in keys}
    big = max(np.max(np.abs(w)) for w in w_ref.values())
    worst, worst_key = 0.0, None
    for k in keys:
        s = max(np.max(np.abs(w_ref[k])), 1e-3 * big)
        d = float(np.max(np.abs(w_lib[k] - w_ref[k])) / s)
        if d > worst:
            worst, worst_key = d, k
    return {"displacement": rel_diff(res.platform_displacement, ref.platform_displacement),
            "reactions": worst, "worst_joint": worst_key}


# ------------------------------------------------------------------ the reference itself

def test_reference_cantilever_closed_form(opensees):
    """OpenSees' elements as the reference uses them: tip deflection P L^3 / (3 E I)
    (Euler-Bernoulli) plus P L / (kappa G A) (Timoshenko), and beamUniform fixed-end forces."""
    ops = opensees
    L, E, G, A, Iy, Iz, J, P, k = 2.0, 2.1e11, 8.1e10, 1e-3, 2e-6, 3e-6, 4e-6, 1000.0, 0.8
    for kind in ("euler-bernoulli", "timoshenko"):
        ops.wipe()
        ops.model("basic", "-ndm", 3, "-ndf", 6)
        n = 4
        for i in range(n + 1):
            ops.node(i + 1, L * i / n, 0.0, 0.0)
        ops.fix(1, 1, 1, 1, 1, 1, 1)
        ops.geomTransf("Linear", 1, 0.0, 0.0, 1.0)
        for i in range(n):
            if kind == "euler-bernoulli":
                ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, A, E, G, J, Iy, Iz, 1)
            else:
                ops.element("ElasticTimoshenkoBeam", i + 1, i + 1, i + 2, E, G, A, J, Iy, Iz,
                            k * A, k * A, 1)
        ops.timeSeries("Linear", 1)
        ops.pattern("Plain", 1, 1)
        ops.load(n + 1, 0.0, -P, 0.0, 0.0, 0.0, 0.0)
        ops.system("UmfPack")
        ops.numberer("RCM")
        ops.constraints("Transformation")
        ops.algorithm("Linear")
        ops.integrator("LoadControl", 1.0)
        ops.analysis("Static")
        assert ops.analyze(1) == 0
        exact = -P * L**3 / (3 * E * Iz) - (P * L / (k * G * A) if kind == "timoshenko" else 0.0)
        assert ops.nodeDisp(n + 1, 2) == pytest.approx(exact, rel=1e-12)


@pytest.mark.parametrize("branch", ["lower", "upper"])
@pytest.mark.parametrize("psi_deg,theta_deg,p_z", [(0, 0, 0.875), (30, 20, 0.875), (200, 35, 0.8)])
def test_reference_hand_3prs_self_checks(opensees, branch, psi_deg, theta_deg, p_z):
    """Platform equilibrium, the two reaction recoveries agree, the R joint transmits no
    moment about its axis and the S joint none at all; the limb's weight is the difference
    of its R and S forces."""
    robot = robot_3prs()
    pose = pose_3prs(robot, psi=math.radians(psi_deg), theta=math.radians(theta_deg), p_z=p_z,
                     branch=branch)
    ref = fe.solve_opensees(robot, pose, gravity=True, wrench=[300.0, -200.0, 500.0, 40.0, 30.0, -20.0])
    assert ref.exact and ref.constraints == "Transformation"
    assert ref.platform_equilibrium < 1e-10
    assert ref.reaction_consistency < 1e-10
    limb_weight = 7850.0 * robot.limbs[0].links[1].sections[0].A * 0.55 * np.asarray(robot.gravity)
    for ls in pose.limbs:
        rS, rR = ref.reactions[f"{ls.name}.S"], ref.reactions[f"{ls.name}.R"]
        scale = np.max(np.abs(rR.wrench))
        assert np.max(np.abs(rS.moment)) < 1e-10 * scale
        assert abs(rR.moment @ ls.R_base_limb[:, 0]) < 1e-10 * scale
        np.testing.assert_allclose(rR.force - rS.force, -limb_weight, atol=1e-9 * scale)


def test_reference_hand_3prs_symmetry(opensees):
    """Home pose, gravity along -z: the platform only sinks and the reactions are three-fold
    symmetric (limb i's is limb 1's rotated by 120 (i - 1) degrees about z)."""
    robot = robot_3prs()
    pose = pose_3prs(robot)
    ref = fe.solve_opensees(robot, pose)
    u = ref.platform_displacement
    assert np.max(np.abs(np.delete(u, 2))) < 1e-9 * abs(u[2])
    r1 = ref.reactions["limb1.S"].wrench
    for i in (1, 2):
        c, s = math.cos(2 * math.pi * i / 3), math.sin(2 * math.pi * i / 3)
        Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        np.testing.assert_allclose(ref.reactions[f"limb{i + 1}.S"].force, Rz @ r1[:3],
                                   atol=1e-9 * np.max(np.abs(r1)))


def test_reference_penalty_fallback_converges(opensees):
    """limb1's R joint made rigid but for its axis (a revolute without springs): at the home
    pose its axis is the base y axis, so the rigid set has an exact equalDOF form; forcing
    penalty springs instead, the error falls tenfold per decade of the penalty ratio and the
    Richardson extrapolation of two ratios is exact to round-off."""
    from pkm_ked.model.robot import SpringSet

    robot = robot_3prs()
    rigid_R = SpringSet(status=("rigid",) * 3 + ("free",) + ("rigid",) * 2,
                        stiffness=[np.inf] * 3 + [0.0] + [np.inf] * 2)
    l1 = robot.limbs[0]
    l1 = dataclasses.replace(l1, joints=(l1.joints[0], dataclasses.replace(l1.joints[1], springs=rigid_R),
                                         l1.joints[2]))
    robot = dataclasses.replace(robot, limbs=(l1,) + robot.limbs[1:])
    pose = pose_3prs(robot)
    load = dict(gravity=True, wrench=[1000.0, -500.0, 2000.0, 100.0, -200.0, 50.0])
    exact = fe.solve_opensees(robot, pose, **load)
    assert exact.exact
    errors = []
    for ratio in (1e3, 1e4, 1e5):
        pen = fe.solve_opensees(robot, pose, force_penalty=True, penalty_ratio=ratio, **load)
        assert pen.penalized["limb1.R"] == ("ry", "rz")
        errors.append(rel_diff(pen.platform_displacement, exact.platform_displacement))
    assert 8.0 < errors[0] / errors[1] < 12.0 and 8.0 < errors[1] / errors[2] < 12.0
    extrapolated = fe.solve_reference(robot, pose, force_penalty=True, **load)
    assert rel_diff(extrapolated.platform_displacement, exact.platform_displacement) < 1e-8


# ------------------------------------------------------------------ the library against it

def _library():
    from pkm_ked.solvers.static import solve_static
    from pkm_ked.topology import load_robot

    return load_robot, solve_static


def sprint(branch: str, *, element: str | None = None):
    load_robot, _ = _library()
    robot = load_robot(ROBOTS / "sprint_z3.yaml")
    limbs = []
    for limb in robot.limbs:
        joints = list(limb.joints)
        if branch == "upper":
            joints = [dataclasses.replace(j, limits=(), cone=None) for j in joints]  # limits: the lower branch's
            joints[0] = dataclasses.replace(joints[0], initial=(P_UPPER,))
        links = []
        for link in limb.links:
            if hasattr(link, "sections"):
                changes = {}
                if element is not None:
                    changes["element"] = element
                link = dataclasses.replace(link, **changes)
            links.append(link)
        limbs.append(dataclasses.replace(limb, joints=tuple(joints), links=tuple(links)))
    return dataclasses.replace(robot, limbs=tuple(limbs))


SPRINT_POSES = {
    "home": dict(),
    "theta20_psi30": dict(theta=math.radians(20.0), psi=math.radians(30.0)),
    "theta35_psi200_pz0.8": dict(theta=math.radians(35.0), psi=math.radians(200.0), p_z=0.8),
}
LOADS = {
    "gravity": dict(gravity=True),
    "wrench": dict(gravity=False, wrench=[1200.0, -800.0, 2500.0, 150.0, -90.0, 60.0],
                   point="offset"),
}


def _load_args(load: str, pose) -> dict:
    args = dict(LOADS[load])
    if args.get("point") == "offset":
        args["point"] = np.asarray(pose.p_base_reference) + np.array([0.05, -0.03, -0.12])
    return args


def _check(robot, pose, load_args, keys, record=None):
    _, solve_static = _library()
    res = solve_static(robot, pose, **load_args)
    ref = fe.solve_reference(*reference_model(robot, pose), **load_args)
    # the reference's own equilibrium (round-off; larger with penalty springs)
    assert ref.platform_equilibrium < (1e-9 if ref.exact else 1e-7)
    d = compare(res, ref, keys)
    if record is not None:
        record.update(d)
    assert d["displacement"] <= TOL, d
    assert d["reactions"] <= TOL, d
    return res, ref


@pytest.mark.parametrize("load", sorted(LOADS))
@pytest.mark.parametrize("pose_name", list(SPRINT_POSES))
@pytest.mark.parametrize("branch", ["lower", "upper"])
def test_sprint_z3_matches_opensees(opensees, branch, pose_name, load):
    robot = sprint(branch)
    pose = robot.pose(**SPRINT_POSES[pose_name])
    d_P = pose.joint("limb1.P").q[0]
    assert (d_P < pose.joint("limb1.S").p_base[2]) == (branch == "lower")
    keys = [f"{limb.name}.{j}" for limb in robot.limbs for j in ("R", "S")]
    record = {}
    _check(robot, pose, _load_args(load, pose), keys, record)
    print(f"sprint_z3 {branch} {pose_name} {load}: displacement {record['displacement']:.2e}, "
          f"reactions {record['reactions']:.2e} ({record['worst_joint']})")


@pytest.mark.parametrize("variant", ["limb_weight", "timoshenko"])
def test_sprint_z3_variants_match_opensees(opensees, variant):
    """The limbs' own weight along another direction (beamUniform against the library's
    consistent loads, gravity along -z) and Timoshenko elements."""
    robot = sprint("lower", element="timoshenko" if variant == "timoshenko" else None)
    pose = robot.pose(**SPRINT_POSES["theta35_psi200_pz0.8"])
    keys = [f"{limb.name}.{j}" for limb in robot.limbs for j in ("R", "S")]
    for load_args in (dict(gravity=np.array([0.0, 0.0, -9.81])), _load_args("wrench", pose)):
        _check(robot, pose, load_args, keys)


POLISHING_POSES = {"home": dict(), "x0.2_y-0.1_z1.05": dict(x=0.2, y=-0.1, z=1.05),
                   "x-0.3_y0.25_z1.18": dict(x=-0.3, y=0.25, z=1.18)}


@pytest.mark.parametrize("load", sorted(LOADS))
@pytest.mark.parametrize("pose_name", list(POLISHING_POSES))
def test_polishing_robot_matches_opensees(opensees, pose_name, load):
    """The 3UPS/UP robot (home and two off-centre poses): its U joints' rigid rotation about
    the normal of their axes,
    the composite S's rigid bending at D and its rigid translations at A (a rotating rigid
    platform) have no exact OpenSees form, so the reference uses penalty springs at two ratios
    and extrapolates (see fe_reference.opensees_model.solve_reference)."""
    load_robot, _ = _library()
    robot = load_robot(ROBOTS / "polishing_5dof.yaml")
    pose = robot.pose(**POLISHING_POSES[pose_name])
    keys = [j.key for limb in robot.limbs for j in limb.joints]
    record = {}
    _, ref = _check(robot, pose, _load_args(load, pose), keys, record)
    assert not ref.exact
    print(f"polishing {pose_name} {load}: displacement {record['displacement']:.2e}, "
          f"reactions {record['reactions']:.2e} ({record['worst_joint']}); {ref.notes[-1]}")
