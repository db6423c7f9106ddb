"""Three new robot files through the public API, with no code of their own:
``robots/hexapod_6ups.yaml`` (6-UPS Stewart-Gough platform, six independent XYZ coordinates),
``robots/rps_3.yaml`` (3-RPS, independent psi, theta, p_z) and ``robots/tricept.yaml``
(Tricept-like 3UPS/UP with a passive central leg, independent x, y, z).

For each file: ``pkm-ked check`` exits 0; the home pose and random poses in the ranges close
(the library's closure residual, and an independent check that every closing joint's centre
is the platform point it names); ``solve_static`` under gravity and under a random wrench
balances the load (platform and every body); the Cartesian compliance is symmetric positive
definite; the six lowest frequencies are positive, finite and ascending; the OpenSees model
of tests/fe_reference agrees to 1e-6 (displacement and every joint's reaction, the helpers of
tests/test_crosscheck_opensees.py); a 3x3 sweep equals per-pose solves to 1e-10. For the
hexapod, the three-fold symmetry at home. See docs/more_robots.md for the measured figures
(run with ``-s`` to print them).
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import pkm_ked as pk
from pkm_ked.model.robot import SpringSet
from pkm_ked.results.dataset import stacked

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from peers import require  # noqa: E402

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
FILES = ["hexapod_6ups.yaml", "rps_3.yaml", "tricept.yaml"]
CLOSURE = 1e-10
EQ = 1e-9
FE_TOL = 1e-6
SWEEP_TOL = 1e-10


@pytest.fixture(scope="module", params=FILES)
def robot(request):
    return pk.load_robot(ROBOTS / request.param)


def random_coords(robot, n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    ind = robot.pose_spec.independent
    return [{c.name: float(rng.uniform(c.lower, c.upper)) for c in ind} for _ in range(n)]


def corner_coords(robot) -> list[dict]:
    ind = robot.pose_spec.independent
    corners = np.array(np.meshgrid(*[[0, 1]] * len(ind), indexing="ij")).reshape(len(ind), -1).T
    return [{c.name: (c.upper if k else c.lower) for c, k in zip(ind, row)} for row in corners]


def closing_gap(robot, pose) -> float:
    """Max distance between each limb's closing-joint centre (from its chain) and the platform
    point it closes on (from the platform pose), m: independent of the closure residual."""
    worst = 0.0
    for limb, ls in zip(robot.limbs, pose.limbs):
        target = pose.p_base_platform + pose.R_base_platform @ limb.platform_origin.xyz
        worst = max(worst, float(np.linalg.norm(ls.joints[-1].p_base - target)))
    return worst


def random_wrench(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(scale=[500, 500, 2000, 50, 50, 20])


def check_equilibrium(res) -> tuple[float, float]:
    w = res.applied_wrench
    scale = max(np.linalg.norm(w[:3]), np.linalg.norm(w[3:]))
    eq = res.equilibrium_residual / scale
    body = res.max_body_residual / res.load_scale
    assert eq <= EQ, eq
    assert body <= EQ, body
    assert res.body_residuals, "no body residuals reported"
    return eq, body


# ------------------------------------------------------------------ loading

@pytest.mark.parametrize("name", FILES)
def test_cli_check_exits_0(name):
    from typer.testing import CliRunner

    from pkm_ked.cli import app

    r = CliRunner().invoke(app, ["check", str(ROBOTS / name)])
    assert r.exit_code == 0, r.output
    assert "dof:" in r.output


def test_source_lists_assumptions(robot):
    """Generic machines: the citation says so and the assumed values are listed."""
    assert "generic example" in robot.text
    assert robot.text.count("- path:") >= 8


# ------------------------------------------------------------------ kinematics

def test_home_and_random_poses_close(robot):
    worst = 0.0
    for coords in [{}] + random_coords(robot, 6, 7) + corner_coords(robot)[:8]:
        pose = robot.pose(**coords)
        assert pose.closure_residual < CLOSURE, (coords, pose.closure_residual)
        gap = closing_gap(robot, pose)
        assert gap < CLOSURE, (coords, gap)
        for k, v in coords.items():
            assert pose.coords[k] == pytest.approx(v, abs=1e-12)
        # the branch the files describe: every prismatic gap positive
        for ls in pose.limbs:
            for js in ls.joints:
                if js.type == "P":
                    assert js.q[0] > 0.0, (coords, js.key, js.q)
        worst = max(worst, pose.closure_residual, gap)
    print(f"{robot.name}: worst closure residual {worst:.1e}")


def test_rps_dependent_coordinates_follow_3prs_relation():
    """The 3-RPS has the 3-PRS's R-plane constraints: phi = -psi (Sprint Z3 paper, Eq. (4))."""
    robot = pk.load_robot(ROBOTS / "rps_3.yaml")
    for coords in random_coords(robot, 5, 3):
        pose = robot.pose(**coords)
        d = (pose.coords["phi"] + coords["psi"] + math.pi) % (2 * math.pi) - math.pi
        assert abs(d) < 1e-9


def test_tricept_platform_axis_along_central_leg():
    """The platform is welded to the passive leg: its z axis points from B to A."""
    robot = pk.load_robot(ROBOTS / "tricept.yaml")
    for coords in random_coords(robot, 5, 4):
        pose = robot.pose(**coords)
        p = np.array([coords["x"], coords["y"], coords["z"]])
        np.testing.assert_allclose(pose.R_base_platform[:, 2], p / np.linalg.norm(p), atol=1e-10)


# ------------------------------------------------------------------ statics

def test_static_equilibrium(robot):
    worst = [0.0, 0.0]
    for i, coords in enumerate([{}] + random_coords(robot, 3, 11)):
        pose = robot.pose(**coords)
        for args in (dict(), dict(gravity=False, wrench=random_wrench(i),
                                  point=np.asarray(pose.p_base_reference) + [0.05, -0.03, 0.1])):
            eq, body = check_equilibrium(pk.solve_static(robot, pose, **args))
            worst = [max(worst[0], eq), max(worst[1], body)]
    print(f"{robot.name}: equilibrium residual / load {worst[0]:.1e}, worst body {worst[1]:.1e}")


def test_cartesian_compliance_spd(robot):
    for coords in [{}] + random_coords(robot, 2, 13):
        pose = robot.pose(**coords)
        K = pk.cartesian_stiffness(robot, pose)
        C = np.linalg.inv(K)
        assert np.all(np.isfinite(C))
        assert np.max(np.abs(C - C.T)) <= 1e-10 * np.max(np.abs(C))
        assert np.linalg.eigvalsh((C + C.T) / 2).min() > 0.0
        # the compliance predicts the static deflection under a wrench at the reference point
        w = random_wrench(5)
        res = pk.solve_static(robot, pose, gravity=False, wrench=w)
        np.testing.assert_allclose(res.platform_displacement, C @ w,
                                   atol=1e-9 * np.max(np.abs(C @ w)))


def test_modes_positive_ascending(robot):
    m = pk.modes(robot, robot.pose(), 6)
    f = np.asarray(m.frequencies_hz)
    assert f.shape == (6,)
    assert np.all(np.isfinite(f)) and np.all(f > 0.0)
    assert np.all(np.diff(f) >= 0.0)
    print(f"{robot.name}: frequencies at home (Hz) " + ", ".join(f"{v:.2f}" for v in f))


# ------------------------------------------------------------------ hexapod symmetry

def _rz(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def test_hexapod_three_fold_symmetry_at_home():
    """Legs at 120 k -/+ 10 deg (base) and 120 k -/+ 50 deg (platform): a load rotated by
    120 deg about z rotates the platform displacement and maps leg i's reactions onto
    leg i+2's, rotated."""
    robot = pk.load_robot(ROBOTS / "hexapod_6ups.yaml")
    pose = robot.pose()
    w = random_wrench(21)
    R = _rz(120.0)
    a = pk.solve_static(robot, pose, gravity=False, wrench=w)
    b = pk.solve_static(robot, pose, gravity=False, wrench=np.concatenate([R @ w[:3], R @ w[3:]]))
    u = a.platform_displacement
    expect = np.concatenate([R @ u[:3], R @ u[3:]])
    scale = np.max(np.abs(u))
    np.testing.assert_allclose(b.platform_displacement, expect, atol=1e-10 * scale)
    fmax = max(np.max(np.abs(r.force)) for r in a.reactions.values())
    for i in range(1, 7):
        j = (i + 1) % 6 + 1  # leg1 -> leg3, leg2 -> leg4, ..., leg5 -> leg1, leg6 -> leg2
        for jn in ("U", "P", "S"):
            ra, rb = a.reactions[f"leg{i}.{jn}"], b.reactions[f"leg{j}.{jn}"]
            np.testing.assert_allclose(rb.force, R @ ra.force, atol=1e-9 * fmax)
    # gravity at home: the platform only sinks (three-fold symmetry plus the xz mirror plane)
    g = pk.solve_static(robot, pose).platform_displacement
    assert np.max(np.abs(np.delete(g, 2))) < 1e-10 * abs(g[2])
    K = pk.cartesian_stiffness(robot, pose)
    T = np.zeros((6, 6))
    T[:3, :3] = T[3:, 3:] = R
    np.testing.assert_allclose(T @ K @ T.T, K, atol=1e-9 * np.max(np.abs(K)))


# ------------------------------------------------------------------ OpenSees cross-check

@pytest.fixture(scope="module")
def opensees():
    from fe_reference import opensees_model as fe

    require("openseespy", fe.import_opensees)
    return fe.import_opensees()


OTHER_POSE = {
    "hexapod_6ups.yaml": dict(x=0.02, y=-0.015, z=0.82, a=math.radians(2), b=math.radians(-1.5),
                              c=math.radians(2.5)),
    "rps_3.yaml": dict(psi=math.radians(200), theta=math.radians(8), p_z=0.77),
    "tricept.yaml": dict(x=0.08, y=-0.06, z=0.93),
}


def _crosscheck(robot, pose, opensees):
    from fe_reference import opensees_model as fe
    from fe_reference.fixed_legs import fixed_leg_robot, section_specs
    from test_crosscheck_opensees import compare

    keys = [j.key for limb in robot.limbs for j in limb.joints]
    # telescopic legs: the reference is the fixed-length-leg model of the same data at this pose
    ref_robot = fixed_leg_robot(robot, pose, section_specs(robot.file))
    ref_pose = ref_robot.pose(**pose.independent) if ref_robot is not robot else pose
    out = []
    for args in (dict(gravity=True),
                 dict(gravity=False, wrench=[1200.0, -800.0, 2500.0, 150.0, -90.0, 60.0],
                      point=np.asarray(pose.p_base_reference) + np.array([0.05, -0.03, -0.12]))):
        res = pk.solve_static(robot, pose, **args)
        ref = fe.solve_reference(ref_robot, ref_pose, **args)
        assert ref.platform_equilibrium < (1e-9 if ref.exact else 1e-7)
        d = compare(res, ref, keys)
        assert d["displacement"] <= FE_TOL, d
        assert d["reactions"] <= FE_TOL, d
        out.append((d, ref.exact))
    return out


@pytest.mark.parametrize("which", ["home", "other"])
@pytest.mark.parametrize("name", FILES)
def test_matches_opensees(opensees, name, which):
    robot = pk.load_robot(ROBOTS / name)
    pose = robot.pose(**(OTHER_POSE[name] if which == "other" else {}))
    for d, exact in _crosscheck(robot, pose, opensees):
        print(f"{name} {which}: displacement {d['displacement']:.1e}, reactions {d['reactions']:.1e} "
              f"({d['worst_joint']}), {'exact' if exact else 'penalty + Richardson'}")


def ideal_joints(robot):
    """The same robot with every spring removed (ideal joints: every direction the joint
    type does not free is rigid) -- the polishing robot's kind of file."""
    limbs = []
    for limb in robot.limbs:
        joints = []
        for j in limb.joints:
            st = tuple("free" if s == "free" else "rigid" for s in j.springs.status)
            k = [0.0 if s == "free" else math.inf for s in st]
            joints.append(dataclasses.replace(j, springs=SpringSet(status=st, stiffness=k)))
        limbs.append(dataclasses.replace(limb, joints=tuple(joints)))
    return dataclasses.replace(robot, limbs=tuple(limbs))


@pytest.mark.slow
@pytest.mark.parametrize("name", FILES)
def test_ideal_joint_variants_match_opensees(opensees, name):
    """Rigid joints instead of springs (OpenSees: exact ties or penalty + Richardson)."""
    robot = ideal_joints(pk.load_robot(ROBOTS / name))
    pose = robot.pose(**OTHER_POSE[name])
    for d, exact in _crosscheck(robot, pose, opensees):
        print(f"{name} ideal joints: displacement {d['displacement']:.1e}, "
              f"reactions {d['reactions']:.1e}, {'exact' if exact else 'penalty + Richardson'}")


# ------------------------------------------------------------------ sweep

SWEEP_GRID = {
    "hexapod_6ups.yaml": ("x", "c"),
    "rps_3.yaml": ("theta", "psi"),
    "tricept.yaml": ("x", "z"),
}


def _grid(robot, names):
    ind = {c.name: c for c in robot.pose_spec.independent}
    return {n: np.linspace(ind[n].lower + 0.1 * (ind[n].upper - ind[n].lower),
                           ind[n].upper, 3) for n in names}


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize("name", FILES)
def test_sweep_equals_single_pose(name):
    robot = pk.load_robot(ROBOTS / name)
    names = SWEEP_GRID[name]
    grid = _grid(robot, names)
    ds = pk.sweep(robot, grid)
    assert np.all(ds.status.values == 0)
    joints = list(ds.joint.values)
    worst = {"displacement": 0.0, "reactions": 0.0, "stiffness": 0.0, "frequencies": 0.0}
    for a, va in enumerate(grid[names[0]]):
        for b, vb in enumerate(grid[names[1]]):
            pose = robot.pose(**{names[0]: va, names[1]: vb})
            res = pk.solve_static(robot, pose)
            worst["displacement"] = max(worst["displacement"],
                                        _rel(stacked(ds, "displacement")[a, b], res.platform_displacement))
            lib = np.array([np.concatenate([res.reactions[k].force, res.reactions[k].moment])
                            for k in joints])
            worst["reactions"] = max(worst["reactions"], _rel(stacked(ds, "reaction_base")[a, b], lib))
            K = pk.cartesian_stiffness(robot, pose)
            worst["stiffness"] = max(worst["stiffness"], _rel(stacked(ds, "stiffness")[a, b], K))
            f = pk.modes(robot, pose, 6).frequencies_hz
            worst["frequencies"] = max(worst["frequencies"], _rel(ds.frequency.values[a, b], f))
    print(f"{name} sweep vs single pose: " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    for k, v in worst.items():
        assert v <= SWEEP_TOL, (k, v)


# ------------------------------------------------------------------ a problem these files found

def test_u_joint_spring_frame_is_rejected_not_ignored():
    """A U joint's springs act in its intermediate frame (pkm_ked.model.pose.JointState): a
    spring_frame key on a U joint would be silently ignored, so the loader rejects it."""
    from pkm_ked.errors import ModelError

    text = (ROBOTS / "hexapod_6ups.yaml").read_text()
    old = "          springs: {tx: 280 N/um, ty: 330 N/um, tz: 330 N/um, rz: 20 MN*m/rad}"
    assert text.count(old) == 2
    text = text.replace(old, "          spring_frame: parent\n" + old)
    with pytest.raises(ModelError) as info:
        pk.load_robot(text)
    assert len(info.value.issues) == 2
    assert all(i.path.endswith("joint.spring_frame") and i.line is not None for i in info.value.issues)
    assert "intermediate frame" in str(info.value)
