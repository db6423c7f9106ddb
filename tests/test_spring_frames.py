"""Spring frames (docs/robot_file.md, "Spring frames"): a joint's translational and rotational
springs in named frames (parent, child, intermediate, limb).

The reference is an independent model of the same machine: the hexapod's U joint with its
translations in the leg frame and its rotation spring in the intermediate frame is, by
construction, an R joint about the first axis, an R joint about the second axis carrying the
rotation spring about the normal of the two axes (its parent frame is the U's intermediate
frame), and a fixed joint after them carrying the translational springs in its frame (the
U's child frame, which is the leg frame: the cylinder runs along its z); the two massless
rigid bodies between them have no size. The lumped compliances in series at one point add, so
the two models have the same stiffness and loads, and their solutions agree to round-off.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import pkm_ked as pk
from pkm_ked.cli import app
from pkm_ked.errors import ModelError
from pkm_ked.rotations import rot_axis
from pkm_ked.solvers.sweep.core import make_plan, solve_chunk

from sweep_helpers import loop_differences, random_ind

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
HEX = (ROBOTS / "hexapod_6ups.yaml").read_text()
Z3 = (ROBOTS / "sprint_z3.yaml").read_text()
#: the two models differ only by round-off (two assemblies of the same stiffness)
TOL = 1e-12
#: batched sweep vs single-pose solves (as tests/test_sweep.py)
SWEEP_TOL = 1e-10

U_BLOCK = re.compile(
    r"      - joint:\n          name: U\n          type: U\n"
    r"          origin: \{xyz: \[500 mm, 0, 0\]\}.*\n"
    r"          axis: \[1, 0, 0\]\n          axis2: \[0, 1, 0\]\n"
    r"          initial: \[(?P<q1>[-0-9.]+), (?P<q2>[-0-9.]+)\]\n"
    r"          limits: .*\n"
    r"          springs: \{tx: 280 N/um, ty: 330 N/um, tz: 330 N/um, rz: 20 MN\*m/rad\}\n")


def _hexapod_leg_frame() -> str:
    """The hexapod with its U joints' translational springs in the leg (limb) frame."""
    text, n = U_BLOCK.subn(lambda m: m.group(0).replace(
        "          springs:", "          spring_frame: {translations: limb, rotations: intermediate}\n"
        "          springs:"), HEX)
    assert n == 2
    return text


def _hexapod_rr_fixed() -> str:
    """The same machine with each U joint written as R-R plus a fixed joint with the springs."""
    def rr(m):
        return (f"      - joint: {{name: R1, type: R, origin: {{xyz: [500 mm, 0, 0]}}, axis: [1, 0, 0], "
                f"initial: {m['q1']}}}\n"
                f"      - link: {{name: cross, rigid: {{mass: 0 kg}}}}\n"
                f"      - joint: {{name: R2, type: R, axis: [0, 1, 0], initial: {m['q2']}, "
                f"spring_frame: parent, springs: {{rz: 20 MN*m/rad}}}}\n"
                f"      - link: {{name: yoke, rigid: {{mass: 0 kg}}}}\n"
                f"      - joint: {{name: F, type: fixed, springs: {{tx: 280 N/um, ty: 330 N/um, "
                f"tz: 330 N/um}}}}\n")
    text, n = U_BLOCK.subn(rr, HEX)
    assert n == 2
    return text.replace("    frame_joint: U\n", "    frame_joint: F\n")


@pytest.fixture(scope="module")
def pair():
    return pk.load_robot(_hexapod_leg_frame()), pk.load_robot(_hexapod_rr_fixed())


#: poses away from home (x, y, z m; a, b, c rad), inside the file's ranges
POSES = [dict(x=0.02, y=-0.015, z=0.82, a=0.03, b=-0.02, c=0.04),
         dict(x=-0.025, y=0.02, z=0.78, a=-0.04, b=0.035, c=-0.01),
         dict(x=0.01, y=0.028, z=0.805, a=0.05, b=0.02, c=-0.045),
         dict(x=-0.03, y=-0.03, z=0.775, a=0.0, b=-0.05, c=0.02),
         dict(x=0.028, y=0.005, z=0.828, a=-0.02, b=-0.04, c=0.05)]
WRENCH = np.array([310.0, -520.0, 870.0, -45.0, 60.0, -38.0])  # N, N*m, base frame


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def test_the_leg_frame_is_the_u_joints_child_frame_and_the_leg_axis(pair):
    """The premise of the reference: with frame_joint U, the limb frame is the U's child
    frame (w from the U centre to the S centre), and the intermediate frame is not it."""
    leg, _ = pair
    pose = leg.pose(**POSES[0])
    for limb in pose.limbs:
        U, S = limb.joints[0], limb.joints[-1]
        w = (S.p_base - U.p_base) / np.linalg.norm(S.p_base - U.p_base)
        assert np.abs(limb.R_base_limb[:, 2] - w).max() < 1e-12
        assert np.abs(U.R_base_spring - limb.R_base_limb).max() == 0.0
        R_mid = U.R_base_parent @ rot_axis(np.array([1.0, 0, 0]), U.q[0])
        assert np.abs(U.R_base_spring_rot - R_mid).max() < 1e-14
        assert np.abs(U.R_base_spring - U.R_base_spring_rot).max() > 0.1  # q2 about -18 deg


@pytest.mark.parametrize("pose", POSES)
def test_u_leg_with_leg_frame_springs_equals_rr_pair_and_fixed_joint(pair, pose):
    leg, rr = pair
    for kw in ({"gravity": True}, {"gravity": True, "wrench": WRENCH}, {"gravity": False, "wrench": WRENCH}):
        a = pk.solve_static(leg, leg.pose(**pose), **kw)
        b = pk.solve_static(rr, rr.pose(**pose), **kw)
        for sl in (slice(0, 3), slice(3, 6)):
            assert _rel(a.platform_displacement[sl], b.platform_displacement[sl]) <= TOL
        for limb in leg.limbs:
            na, nb = a.nodes[limb.name], b.nodes[limb.name]
            for i, lab in enumerate(na.labels):
                j = nb.labels.index(lab)
                assert np.abs(na.displacements[i] - nb.displacements[j]).max() <= TOL * np.abs(na.displacements).max()
            n = limb.name
            scale = max(np.abs(r.wrench).max() for r in a.reactions.values())
            for k in ("P", "S"):
                assert np.abs(a.reactions[f"{n}.{k}"].wrench - b.reactions[f"{n}.{k}"].wrench).max() <= TOL * scale
            U = a.reactions[f"{n}.U"]
            for k in ("R1", "R2", "F"):  # massless bodies between: one wrench through all three
                assert np.abs(U.wrench - b.reactions[f"{n}.{k}"].wrench).max() <= TOL * scale
            # local components: the force in the leg frame (F's frame), the moment in the
            # intermediate frame (R2's parent frame)
            assert np.abs(U.force_local - b.reactions[f"{n}.F"].force_local).max() <= TOL * scale
            assert np.abs(U.moment_local - b.reactions[f"{n}.R2"].moment_local).max() <= TOL * scale
            np.testing.assert_allclose(U.R_base_joint @ U.force_local, U.force, atol=TOL * scale, rtol=0)
            np.testing.assert_allclose(U.R_base_joint_rot @ U.moment_local, U.moment, atol=TOL * scale, rtol=0)
        assert a.max_body_residual <= 1e-6 and b.max_body_residual <= 1e-6


def test_leg_frame_springs_change_the_hexapod(pair):
    """The frame matters (the reason for the key): the U joints' translational springs in the
    leg frame rather than the intermediate frame change the stiffness well beyond round-off."""
    leg, _ = pair
    hexa = pk.load_robot(HEX)
    pose = dict(x=0.0, y=0.0, z=0.8, a=0.0, b=0.0, c=0.0)
    K_leg = pk.cartesian_stiffness(leg, leg.pose(**pose))
    K_mid = pk.cartesian_stiffness(hexa, hexa.pose(**pose))
    assert abs(K_leg[2, 2] / K_mid[2, 2] - 1.0) > 1e-3


def test_sweep_of_the_two_models_agree_and_equal_single_pose(pair):
    leg, rr = pair
    ind = random_ind(leg, 6, 5)
    outputs = ("displacement", "reactions", "stiffness")
    res = {}
    for name, robot in (("leg", leg), ("rr", rr)):
        plan = make_plan(robot, outputs, 6)
        out = solve_chunk(plan, ind)
        assert np.all(out["status"] == 0)
        w = loop_differences(robot, plan, out, ind)
        assert w["u"] <= SWEEP_TOL and w["r"] <= SWEEP_TOL and w["K"] <= SWEEP_TOL, (name, w)
        res[name] = (plan, out)
    (pa, a), (pb, b) = res["leg"], res["rr"]
    for sl in (slice(0, 3), slice(3, 6)):
        assert _rel(a["displacement"][:, sl], b["displacement"][:, sl]) <= SWEEP_TOL
    assert _rel(a["stiffness"], b["stiffness"]) <= SWEEP_TOL
    ka, kb = list(pa.joint_keys), list(pb.joint_keys)
    scale = np.abs(a["reaction_base"]).max()  # the U moments are round-off zeros under gravity
    for limb in leg.limbs:
        pairs = [("reaction_base", "U", "R1", slice(0, 6)), ("reaction_base", "S", "S", slice(0, 6)),
                 ("reaction_joint", "U", "F", slice(0, 3)), ("reaction_joint", "U", "R2", slice(3, 6))]
        for var, ja, jb, sl in pairs:
            xa = a[var][:, ka.index(f"{limb.name}.{ja}"), sl]
            xb = b[var][:, kb.index(f"{limb.name}.{jb}"), sl]
            assert np.abs(xa - xb).max() <= SWEEP_TOL * scale, (var, ja, jb)


def _z3_split() -> str:
    """The Sprint Z3 with its R joints' translations in the parent frame, rotations in the
    child frame (the limb frame)."""
    old = "          spring_frame: child          # the limb frame (u, v, w)\n"
    assert Z3.count(old) == 1
    return Z3.replace(old, "          spring_frame: {translations: parent, rotations: limb}\n")


def test_split_frames_of_invariant_limbs_equal_single_pose_and_the_isotropic_reading():
    """The Sprint Z3's limbs are pose-invariant (condensed once, rotated per pose). Its R joints'
    radial springs are equal (ty = tz = 330 N/um), so the same springs in the parent frame
    (turned about the R axis x by q) give the same stiffness: the displacements and base-frame
    reactions equal the file's; the joint-frame forces are the parent-frame components."""
    z3, split = pk.load_robot(Z3), pk.load_robot(_z3_split())
    ind = random_ind(split, 12, 7)
    outputs = ("displacement", "reactions", "stiffness")
    plan = make_plan(split, outputs, 6)
    assert all(lp.invariant for lp in plan.limbs)
    out = solve_chunk(plan, ind)
    assert np.all(out["status"] == 0)
    w = loop_differences(split, plan, out, ind)
    assert w["u"] <= SWEEP_TOL and w["r"] <= SWEEP_TOL and w["K"] <= SWEEP_TOL, w
    ref = solve_chunk(make_plan(z3, outputs, 6), ind)
    for sl in (slice(0, 3), slice(3, 6)):
        assert _rel(out["displacement"][:, sl], ref["displacement"][:, sl]) <= SWEEP_TOL
    assert _rel(out["reaction_base"], ref["reaction_base"]) <= SWEEP_TOL
    names = [c.name for c in split.pose_spec.independent]
    pose = split.pose(**dict(zip(names, ind[0])))
    r = pk.solve_static(split, pose).reactions["limb1.R"]
    js = pose.joint("limb1.R")
    np.testing.assert_allclose(r.force_local, js.R_base_parent.T @ r.force, atol=1e-9 * np.abs(r.force).max())
    np.testing.assert_allclose(r.moment_local, pose.limb("limb1").R_base_limb.T @ r.moment,
                               atol=1e-9 * np.abs(r.moment).max())
    assert np.abs(js.R_base_parent - js.R_base_child).max() > 1e-3  # the frames differ here


@pytest.mark.parametrize("name", sorted(p.stem for p in ROBOTS.glob("*.yaml")))
def test_default_frames_are_todays(name):
    """Every bundled file keeps today's frames (so today's numbers): a U joint's springs in its
    intermediate frame R_parent Rot(a1, q1), the others' in the frame its file names (child
    unless spring_frame: parent), translations and rotations alike."""
    robot = pk.load_robot(ROBOTS / f"{name}.yaml")
    ind = random_ind(robot, 1, 3)[0]
    pose = robot.pose(**{c.name: float(v) for c, v in zip(robot.pose_spec.independent, ind)})
    for limb in robot.limbs:
        for j in limb.joints:
            js = pose.joint(j.key)
            if j.type == "U":
                want = js.R_base_parent @ rot_axis(j.axis, js.q[0])
                assert j.spring_frames == ("intermediate", "intermediate")
            else:
                want = js.R_base_parent if j.spring_frame == "parent" else js.R_base_child
                assert j.spring_frames[0] == j.spring_frames[1] in ("parent", "child")
            assert np.abs(js.R_base_spring - want).max() < 1e-13
            assert np.array_equal(js.R_base_spring, js.R_base_spring_rot)


# ------------------------------------------------------------------------------ rejected


def _issues(text):
    with pytest.raises(ModelError) as info:
        pk.load_robot(text)
    return info.value.issues


@pytest.mark.parametrize("frame", ["parent", "child", "limb"])
def test_u_joint_rotations_outside_the_intermediate_frame_are_ambiguous(frame):
    """A U joint's second axis turns relative to its parent frame (with q1), its first axis
    relative to its child frame (with q2, and so relative to the leg frame): rx, ry, rz there
    are not orthogonal to its free rotations."""
    text = U_BLOCK.sub(lambda m: m.group(0).replace(
        "          springs:", f"          spring_frame: {{translations: limb, rotations: {frame}}}\n"
        "          springs:"), HEX, count=1)
    issues = _issues(text)
    assert len(issues) == 1
    i = issues[0]
    line = text.splitlines().index(f"          spring_frame: {{translations: limb, rotations: {frame}}}") + 1
    assert i.path == "limbs[0].chain[0].joint.spring_frame.rotations" and i.line == line
    assert "ambiguous spring frame of U joint 'U'" in i.message
    assert i.expected.endswith("the intermediate frame") and i.got == f"rotations: {frame}"
    assert "{translations: limb, rotations: intermediate}" in i.hint


def test_one_frame_name_for_a_u_joint_is_rejected_at_the_key():
    text = HEX.replace("          springs: {tx: 280 N/um, ty: 330 N/um, tz: 330 N/um, rz: 20 MN*m/rad}",
                       "          spring_frame: limb\n"
                       "          springs: {tx: 280 N/um, ty: 330 N/um, tz: 330 N/um, rz: 20 MN*m/rad}", 1)
    (i,) = _issues(text)
    assert i.path == "limbs[0].chain[0].joint.spring_frame" and i.got == "rotations: limb"


def test_intermediate_frame_on_another_joint_type_is_rejected():
    text = HEX.replace("          spring_frame: parent\n          springs: {tx: 23 N/um",
                       "          spring_frame: intermediate\n          springs: {tx: 23 N/um", 1)
    issues = _issues(text)
    assert {i.path for i in issues} == {"limbs[0].chain[4].joint.spring_frame"}
    assert all("intermediate frame is a U joint's" in i.message for i in issues)


def test_r_joint_rotations_in_a_limb_frame_across_the_s_joint_are_ambiguous():
    """Sprint Z3 with frame_joint S: the limb frame is the platform side of the S joint, which
    turns freely relative to the R axis."""
    text = _z3_split().replace("    frame_joint: R\n", "    frame_joint: S\n")
    (i,) = _issues(text)
    assert i.path == "limbs[0].chain[2].joint.spring_frame.rotations"
    assert "turns relative to the limb frame with joint 'S' (S)" in i.message
    assert "the child frame or the parent frame" in i.expected


def test_free_direction_is_named_in_the_limb_frame():
    """Sprint Z3 with frame_joint P: the R axis (x of the R frame, rotated 90 deg about z by
    its origin) is the carriage frame's y, so in the limb frame the free direction is ry and
    the file's ry spring sits on it."""
    text = _z3_split().replace("    frame_joint: R\n", "    frame_joint: P\n")
    (i,) = _issues(text)
    assert i.path == "limbs[0].chain[2].joint.springs.ry" and "ry is free" in i.message
    fixed = text.replace("springs: {tx: 280 N/um, ty: 330 N/um, tz: 330 N/um, ry: 20 MN*m/rad, rz: 20 MN*m/rad}",
                         "springs: {tx: 280 N/um, ty: 330 N/um, tz: 330 N/um, rx: 20 MN*m/rad, rz: 20 MN*m/rad}")
    robot = pk.load_robot(fixed)
    R = robot.limbs[0].joints[1]
    assert R.springs.status[3:] == ("spring", "free", "spring")
    # the rotations in the carriage frame equal the file's in the R child frame (rx, rz of the
    # carriage frame are the child frame's rz and ry turned about the axis: 20 MN*m/rad each)
    pose = robot.pose(theta=0.3, psi=1.1)
    z3 = pk.load_robot(Z3)
    np.testing.assert_allclose(pk.cartesian_stiffness(robot, pose), pk.cartesian_stiffness(z3, z3.pose(theta=0.3, psi=1.1)),
                               rtol=1e-12, atol=1e-12 * np.abs(pk.cartesian_stiffness(z3, z3.pose(theta=0.3, psi=1.1))).max())


def test_unknown_frame_name_is_a_schema_error():
    text = HEX.replace("          spring_frame: parent\n", "          spring_frame: leg\n", 1)
    (i,) = _issues(text)
    assert i.path.startswith("limbs[0].chain[4].joint.spring_frame") and i.message == "not an allowed value"
    assert "'limb'" in i.expected


# ------------------------------------------------------------------------------ check output


def test_check_names_each_spring_sets_frames(tmp_path):
    p = tmp_path / "hexapod_leg_frame.yaml"
    p.write_text(_hexapod_leg_frame())
    r = CliRunner().invoke(app, ["check", str(p)])
    assert r.exit_code == 0, r.output
    line = next(l for l in r.output.splitlines() if "joint leg1.U " in l)
    assert ("springs: translations in limb frame (u, v, w: the child frame of joint 'U'), "
            "rotations in intermediate frame: tx 280 N/um") in line
    assert "joint leg1.S [S] (closing); springs in parent frame" in r.output
    assert "joint leg1.P [P] axis [0.0, 0.0, 1.0] (actuated, locked); springs in child frame" in r.output


def test_passive_prismatic_axis_in_the_limb_frame():
    """The Tricept's passive central P joint after its U joint (frame_joint U): its axis is
    the limb frame's w at every pose (no joint turns between them), so its free direction is
    tz there; the frames coincide with its own child frame, and so do the answers."""
    text = (ROBOTS / "tricept.yaml").read_text()
    old = "          springs: {tx: 300 N/um, ty: 300 N/um, rx: 5 MN*m/rad, ry: 5 MN*m/rad, rz: 2 MN*m/rad}"
    assert text.count(old) == 1
    limb = pk.load_robot(text.replace(old, "          spring_frame: limb\n" + old))
    P = limb.limb("center").joints[1]
    assert P.spring_frames == ("limb", "limb") and P.springs.status[2] == "free"
    tri = pk.load_robot(text)
    pose = dict(x=0.05, y=-0.04, z=1.05)
    a, b = pk.solve_static(limb, limb.pose(**pose)), pk.solve_static(tri, tri.pose(**pose))
    assert np.array_equal(a.platform_displacement, b.platform_displacement)
    bad = text.replace(old, "          spring_frame: limb\n" + old.replace("{tx:", "{tz: 1 N/um, tx:"))
    (i,) = _issues(bad)
    assert i.path.endswith("joint.springs.tz") and "tz is free" in i.message


def test_a_model_joint_refuses_impossible_frames():
    """Built in Python (no file): a U joint's rotations outside its intermediate frame, the
    intermediate frame on another type, an unknown name."""
    from pkm_ked.model.robot import Joint, Origin, SpringSet

    rigid = SpringSet(status=("rigid",) * 6, stiffness=[np.inf] * 6)
    kw = dict(name="J", key="a.J", origin=Origin(), actuated=False, springs=rigid)
    u = dict(type="U", axis=np.array([1.0, 0, 0]), axis2=np.array([0, 1.0, 0]))
    assert Joint(**kw, **u).spring_frames == ("intermediate", "intermediate")
    assert Joint(**kw, **u, spring_frame="limb", spring_frame_rotations="intermediate").spring_frames == ("limb", "intermediate")
    for frames in ({"spring_frame": "child"}, {"spring_frame": "intermediate", "spring_frame_rotations": "parent"}):
        with pytest.raises(ModelError, match="not possible for a U joint"):
            Joint(**kw, **u, **frames)
    with pytest.raises(ModelError, match="not possible for an R joint"):
        Joint(**kw, type="R", axis=np.array([1.0, 0, 0]), axis2=None, spring_frame="intermediate")
    with pytest.raises(ModelError):
        Joint(**kw, type="S", axis=None, axis2=None, spring_frame="leg")
