"""The two robot files load into the model with the papers' values, and the loader's rules.

Sources of the numbers: Sprint Z3 paper Table 1 (springs, r_p, r_b, l, s), Section 4.2
(178.65 kg, gravity along x); polishing paper Table II (diameters, masses, inertias, E, rho).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pkm_ked.diagnostics.describe import describe_robot, dof_counts, robot_json_schema
from pkm_ked.errors import ModelError
from pkm_ked.model.robot import ElasticLink, RigidLink
from pkm_ked.topology import load_robot
from pkm_ked.topology.yaml_io import read

ROBOTS = Path(__file__).parent.parent / "robots"
SPRINT = ROBOTS / "sprint_z3.yaml"
POLISH = ROBOTS / "polishing_5dof.yaml"


@pytest.fixture(scope="module")
def sprint():
    return load_robot(SPRINT)


@pytest.fixture(scope="module")
def polish():
    return load_robot(POLISH)


def _rpy(rpy):
    r, p, y = rpy
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _axis_angle(axis, q):
    a = np.asarray(axis, float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * K @ K


def _chain_points(limb, q):
    """Joint centres (base frame) of a limb for joint values q (P, R only; others at 0)."""
    R, p = _rpy(limb.mount.rpy), np.array(limb.mount.xyz)
    pts = []
    for j, qj in zip(limb.joints, q):
        p = p + R @ j.origin.xyz
        R = R @ _rpy(j.origin.rpy)
        pts.append(p.copy())
        if j.type == "P":
            p = p + R @ (j.axis * qj)
        elif j.type == "R":
            R = R @ _axis_angle(j.axis, qj)
    return pts, R


# ---------------------------------------------------------------------------- Sprint Z3

def test_sprint_structure(sprint):
    assert [l.name for l in sprint.limbs] == ["limb1", "limb2", "limb3"]
    for limb in sprint.limbs:
        assert [j.type for j in limb.joints] == ["P", "R", "S"]
        assert isinstance(limb.links[0], RigidLink) and isinstance(limb.links[1], ElasticLink)
        assert limb.links[1].n_elements == 10
        assert limb.links[1].material.rho > 0  # the physical machine: steel limbs, weight and inertia
        assert limb.frame_joint == "R"
    assert sprint.joint_keys[:3] == ("limb1.P", "limb1.R", "limb1.S")


def test_sprint_springs_table1(sprint):
    P, R, S = sprint.limb("limb2").joints
    # P: actuated, locked and rigid
    assert P.actuated and P.springs.status == ("rigid",) * 6
    # R: Table 1 k_rx, k_ry, k_rz = 280, 330, 330 N/um; k_rv = k_rw = 20 MN*m/rad; free about u
    assert R.springs.status == ("spring", "spring", "spring", "free", "spring", "spring")
    np.testing.assert_allclose(R.springs.stiffness, [280e6, 330e6, 330e6, 0, 20e6, 20e6])
    assert R.spring_frame == "child"
    # S: k_su, k_sv, k_sw = 23, 23, 623 N/um in the limb frame; rotations free
    assert S.springs.status == ("spring",) * 3 + ("free",) * 3
    np.testing.assert_allclose(S.springs.stiffness[:3], [23e6, 23e6, 623e6])
    assert S.spring_frame == "parent"


def test_sprint_geometry(sprint):
    """a_i = r_b (cos b, sin b, 0) and b_i = r_p (cos b, sin b, 0), b = 2 pi (i-1)/3 (Eq. (3))."""
    for i, limb in enumerate(sprint.limbs):
        beta = 2 * math.pi * i / 3
        u = np.array([math.cos(beta), math.sin(beta), 0.0])
        pts, _ = _chain_points(limb, (0.0, 0.0, 0.0))
        np.testing.assert_allclose(pts[0], 0.350 * u, atol=1e-12)        # A_i
        np.testing.assert_allclose(limb.platform_origin.xyz, 0.250 * u, atol=1e-12)  # b_i
        assert np.linalg.norm(limb.joints[2].origin.xyz) == pytest.approx(0.550)  # l


def test_sprint_home_branch(sprint):
    """With the file's initial P and R values, B_i meets the platform point at home
    (p = (0, 0, 875 mm), R0 = I), to the rounding of the initial values (0.01 mm, 0.01 deg)."""
    home = sprint.pose_spec.home()
    p = np.array([0.0, 0.0, home["p_z"]])
    for limb in sprint.limbs:
        q = [j.initial[0] if j.initial else 0.0 for j in limb.joints]
        pts, R = _chain_points(limb, q)
        assert np.linalg.norm(pts[2] - (p + limb.platform_origin.xyz)) < 1e-4
        # the R joint's child frame: x = u tangential, z = w along C->B
        w = (pts[2] - pts[1]) / np.linalg.norm(pts[2] - pts[1])
        np.testing.assert_allclose(R[:, 2], w, atol=1e-12)
    # the branch value from |C B| = l: d = 0.875 - sqrt(0.55^2 - 0.1^2)
    d = 0.875 - math.sqrt(0.55**2 - 0.1**2)
    assert sprint.limb("limb1").joints[0].initial[0] == pytest.approx(d, abs=1e-5)


def test_sprint_pose_load_and_gravity(sprint):
    ps = sprint.pose_spec
    assert ps.convention == "ZXZ" and ps.dependent == ("p_x", "p_y", "phi")
    coords = {c.name: c for c in ps.independent}
    assert coords["p_z"].upper - coords["p_z"].lower == pytest.approx(0.200)  # stroke s
    assert coords["theta"].upper == pytest.approx(math.radians(40))
    # the paper's 178.65 kg (Section 4.2) = platform + three steel limb bodies (source block)
    limbs = sum(l.links[1].material.rho * l.links[1].sections[0].A * 0.55 for l in sprint.limbs)
    assert sprint.platform.mass + limbs == pytest.approx(178.65, abs=1e-9)
    np.testing.assert_array_equal(sprint.gravity, [9.81, 0.0, 0.0])  # along +x


def test_sprint_source(sprint):
    assert sprint.text == SPRINT.read_text()
    assert sprint.file == str(SPRINT)
    notes = " ".join(sprint.source["notes"])
    for k in ("k_lu = 112", "k_lv = 214", "k_lw = 100", "k_cu = 676", "k_cv = 446", "k_cw = 348"):
        assert k in notes


# ----------------------------------------------------------------------- polishing robot

def test_polishing_structure(polish):
    assert [l.name for l in polish.limbs] == ["leg1", "leg2", "leg3", "center"]
    for name in ("leg1", "leg2", "leg3"):
        limb = polish.limb(name)
        assert [(j.name, j.type) for j in limb.joints] == [("U", "U"), ("P", "P"), ("S_R", "R"),
                                                           ("S", "U")]
        assert [l.name for l in limb.links] == ["BC", "CD", "DA"]
        # composite S: the U sits `offset` along the R axis
        np.testing.assert_allclose(limb.joints[3].origin.xyz, [0, 0, 0.1])
    center = polish.limb("center")
    assert [j.type for j in center.joints] == ["U", "P", "fixed"]
    assert "center.U" in polish.joint_keys and "center.A" in polish.joint_keys
    assert center.joints[1].actuated


def test_polishing_table2(polish):
    leg = polish.limb("leg1")
    bc, cd, da = leg.links
    # Table II: BC 92/108 mm, CD 45/69 mm, DA 36 mm
    assert bc.sections[0].A == pytest.approx(math.pi * (0.108**2 - 0.092**2) / 4)
    assert cd.sections[0].A == pytest.approx(math.pi * (0.069**2 - 0.045**2) / 4)
    assert da.sections[0].A == pytest.approx(math.pi * 0.036**2 / 4)
    assert bc.material.E == 1.96e11 and bc.material.rho == 7900.0
    # Table II masses: 71.661 + 45.449 + 19.015 + 1.536 = 137.661 kg
    assert sum(p.mass for p in polish.payloads) == pytest.approx(137.661)
    # the serial chain's bodies at rest are the payloads serial.<body>; frame 7 is parallel to
    # the platform frame at theta_5..8 = 0 (Table I), so Table II's products appear unchanged
    orb = [p for p in polish.payloads if p.name == "serial.orbital_component"][0]
    assert orb.inertia[0, 1] == pytest.approx(-0.004, abs=1e-15) and orb.inertia[1, 0] == pytest.approx(-0.004, abs=1e-15)
    assert polish.serial_chain.body("orbital_component").inertia[0, 1] == -0.004
    # circles: static 0.8 m, moving 0.3 m in diameter
    for name in ("leg1", "leg2", "leg3"):
        limb = polish.limb(name)
        assert np.linalg.norm(limb.mount.xyz) == pytest.approx(0.4, abs=1e-7)
        assert np.linalg.norm(limb.platform_origin.xyz) == pytest.approx(0.15, abs=1e-7)


def test_polishing_home_leg_lengths(polish):
    """The P initial value is the prismatic gap |A_i B_i| - (BC + CD + DA) at home."""
    home = polish.pose_spec.home()
    pA = np.array([home["x"], home["y"], home["z"]])
    for limb in polish.limbs:
        L = np.linalg.norm(pA + limb.platform_origin.xyz - limb.mount.xyz)
        fixed = sum(np.linalg.norm(j.origin.xyz) for j in limb.joints[1:])
        assert limb.joints[1].initial[0] == pytest.approx(L - fixed, abs=1e-5)


def test_polishing_pose(polish):
    ps = polish.pose_spec
    assert ps.convention == "XYZ" and ps.dependent == ps.angle_names
    assert polish.pose_spec.home() == {"x": 0.0, "y": 0.0, "z": 1.1}


# ------------------------------------------------------------------ both files, the rules

@pytest.mark.parametrize("path", [SPRINT, POLISH])
def test_assumed_paths_exist(path):
    """Every source.assumed entry names a path of the file, a value and a reason."""
    doc = read(path)
    for entry in doc.data["source"]["assumed"]:
        assert entry["reason"] and entry["value"] is not None
        parts = []
        for token in entry["path"].replace("]", "").split("."):
            name, *idx = token.split("[")
            parts.append(name)
            parts += [int(i) for i in idx]
        assert doc.value(tuple(parts)) is not None, entry["path"]


@pytest.mark.parametrize("path", [SPRINT, POLISH])
def test_mobility_square(path):
    n = dof_counts(load_robot(path))
    assert n["joint_variables"] + n["dependent"] == n["closure_equations"]


@pytest.mark.parametrize("path", [SPRINT, POLISH])
def test_describe(path):
    robot = load_robot(path)
    text = describe_robot(robot)
    assert robot.name in text
    for limb in robot.limbs:
        for j in limb.joints:
            assert j.key in text
    for c in robot.pose_spec.independent:
        assert c.name + ":" in text
    assert "closure equations" in text


def test_load_from_text_and_path_string():
    a = load_robot(SPRINT.read_text())
    b = load_robot(str(SPRINT))
    assert a.file is None and b.file == str(SPRINT)
    assert a.text == b.text


def test_rejected_types():
    with pytest.raises(ModelError):
        load_robot(42)


def test_json_schema():
    s = robot_json_schema()
    assert s["additionalProperties"] is False
    assert set(s["required"]) >= {"name", "source", "platform", "pose", "limbs"}
    assert "JointCompositeS" in s["$defs"]


def _edit(old, new):
    text = SPRINT.read_text()
    assert old in text
    return text.replace(old, new, 1)


def test_actuator_spring_is_kept():
    """An actuated direction with a spring is that spring (the actuator's stiffness)."""
    r = load_robot(_edit("actuated: true               # ball screw: locked and rigid",
                         "actuated: true\n          springs: {tz: 100 N/um}"))
    P = r.limb("limb1").joints[0]
    assert P.springs.status[2] == "spring" and P.springs.stiffness[2] == 100e6


def test_unactuated_p_motion_is_free_and_refuses_a_spring():
    text = _edit("actuated: true               # ball screw: locked and rigid",
                 "actuated: false\n          springs: {tz: 100 N/um}")
    with pytest.raises(ModelError) as info:
        load_robot(text)
    assert "tz is free" in str(info.value)


def test_axis_shorthand():
    r = load_robot(_edit("axis: [0, 0, 1]", "axis: z"))
    np.testing.assert_array_equal(r.limb("limb1").joints[0].axis, [0, 0, 1])


def test_per_element_sections():
    r = load_robot(_edit("elastic: {material: steel, section: limb_body, elements: 10}",
                         "elastic: {material: steel, sections: [limb_body, limb_body]}"))
    assert r.limb("limb3").links[1].n_elements == 2


def test_pattern_rotates_mount_orientation():
    r = load_robot(_edit("mount: {xyz: [0, 0, 0], rpy: [0, 0, 0]}",
                         "mount: {xyz: [0, 0, 0], rpy: [10 deg, 0, 0]}"))
    for i, limb in enumerate(r.limbs):
        beta = 2 * math.pi * i / 3
        Rz = _rpy((0.0, 0.0, beta))
        np.testing.assert_allclose(_rpy(limb.mount.rpy), Rz @ _rpy((math.radians(10), 0, 0)),
                                   atol=1e-12)
