"""Telescopic prismatic legs: the cylinder keeps its length, the rod's free length follows the
stroke (leg length - cylinder), the rod's part inside the cylinder is a rigid body at the gland.

References, built in the test from the robot file's data and the pose's joint centres only
(tests/fe_reference/fixed_legs.py): at each pose, the *fixed-length-leg* model — a cylinder of
its length, a rod of length (leg length - cylinder) and the rod's inner part as a rigid link
with closed-form tube mass and inertia, all written with the non-telescopic format — solved
(a) by OpenSees (tests/fe_reference/opensees_model.py: OpenSees' own beams, springs and
constraints; exact ties for the hexapod) and (b) by the library's own non-telescopic path.
Displacement and every joint reaction agree to 1e-8 (relative, the helpers of
tests/test_crosscheck_opensees.py) at five poses away from home, under gravity and a general
wrench, for the hexapod and the polishing robot; the natural frequencies agree too (the mass
distribution follows the stroke). The axial stiffness of an ideal-jointed hexapod leg equals
the closed form of two tubes in series, 1 / (L_c / (E A_c) + s / (E A_r)), as s varies. The
batched sweep equals per-pose solves, and a pose outside the stroke is refused by name.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import pkm_ked as pk
from pkm_ked.errors import KinematicsError, ModelError
from pkm_ked.solvers.sweep import STATUS
from pkm_ked.results.dataset import stacked

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from fe_reference.fixed_legs import reference_model  # noqa: E402
from test_crosscheck_opensees import compare  # noqa: E402
from test_more_robots import ideal_joints, opensees  # noqa: E402,F401 (opensees: the fixture)

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
TOL = 1e-8

HEXAPOD_POSES = [dict(x=0.02, y=-0.015, z=0.82, a=math.radians(2), b=math.radians(-1.5), c=math.radians(2.5)),
                 dict(x=-0.03, y=0.03, z=0.77, a=math.radians(-3), b=math.radians(3), c=0.0),
                 dict(x=0.03, y=0.03, z=0.83, a=math.radians(3), b=math.radians(3), c=math.radians(-3)),
                 dict(x=-0.01, y=-0.025, z=0.79, a=0.0, b=math.radians(-2), c=math.radians(3)),
                 dict(x=0.0, y=0.0, z=0.775, a=math.radians(1), b=0.0, c=math.radians(-1))]
POLISHING_POSES = [dict(x=0.2, y=-0.1, z=1.05), dict(x=-0.3, y=0.25, z=1.18), dict(x=0.35, y=0.35, z=1.0),
                   dict(x=-0.35, y=-0.35, z=1.2), dict(x=0.1, y=-0.3, z=1.12)]


def _loads(pose):
    return (dict(gravity=True),
            dict(gravity=False, wrench=[1200.0, -800.0, 2500.0, 150.0, -90.0, 60.0],
                 point=np.asarray(pose.p_base_reference) + np.array([0.05, -0.03, -0.12])))


def _lib_vs_fixed(robot, pose, args):
    """(telescopic result, fixed-leg result by the library, the reference pose)."""
    ref_robot, ref_pose = reference_model(robot, pose)
    assert ref_robot is not robot
    return pk.solve_static(robot, pose, **args), pk.solve_static(ref_robot, ref_pose, **args), ref_pose


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def _reactions_rel(res, ref, keys):
    big = max(np.max(np.abs(ref.reactions[k].wrench)) for k in keys)
    return max(float(np.max(np.abs(res.reactions[k].wrench - ref.reactions[k].wrench)))
               / max(float(np.max(np.abs(ref.reactions[k].wrench))), 1e-3 * big) for k in keys)


@pytest.mark.parametrize("i", range(len(HEXAPOD_POSES)))
def test_hexapod_equals_fixed_leg_models(opensees, i):
    from fe_reference import opensees_model as fe

    robot = pk.load_robot(ROBOTS / "hexapod_6ups.yaml")
    pose = robot.pose(**HEXAPOD_POSES[i])
    keys = [j.key for limb in robot.limbs for j in limb.joints]
    strokes = [ls.links[1].length for ls in pose.limbs]
    assert max(strokes) - min(strokes) > 1e-3  # the legs' free lengths differ: away from home
    for args in _loads(pose):
        res, fixed, ref_pose = _lib_vs_fixed(robot, pose, args)
        ref_robot, _ = reference_model(robot, pose)
        ops = fe.solve_reference(ref_robot, ref_pose, **args)
        assert ops.exact
        d = compare(res, ops, keys)
        print(f"hexapod pose {i} {'gravity' if args['gravity'] else 'wrench'}: vs OpenSees "
              f"displacement {d['displacement']:.1e}, reactions {d['reactions']:.1e}; vs library "
              f"fixed legs {_rel(res.platform_displacement, fixed.platform_displacement):.1e}, "
              f"{_reactions_rel(res, fixed, keys):.1e}")
        assert d["displacement"] <= TOL and d["reactions"] <= TOL, d
        assert _rel(res.platform_displacement, fixed.platform_displacement) <= TOL
        assert _reactions_rel(res, fixed, keys) <= TOL


@pytest.mark.parametrize("i", range(len(POLISHING_POSES)))
def test_polishing_equals_fixed_leg_model(i):
    """The polishing robot's joints are ideal: the OpenSees reference needs penalty springs
    there (not 1e-8; tests/test_crosscheck_opensees.py checks it to 1e-6), so the 1e-8
    reference is the fixed-leg model solved by the library's non-telescopic path."""
    robot = pk.load_robot(ROBOTS / "polishing_5dof.yaml")
    pose = robot.pose(**POLISHING_POSES[i])
    keys = [j.key for limb in robot.limbs for j in limb.joints]
    for args in _loads(pose):
        res, fixed, _ = _lib_vs_fixed(robot, pose, args)
        dd = _rel(res.platform_displacement, fixed.platform_displacement)
        dr = _reactions_rel(res, fixed, keys)
        print(f"polishing pose {i} {'gravity' if args['gravity'] else 'wrench'}: displacement {dd:.1e}, "
              f"reactions {dr:.1e}")
        assert dd <= TOL and dr <= TOL


@pytest.mark.parametrize("name, coords", [("hexapod_6ups.yaml", HEXAPOD_POSES[1]),
                                          ("polishing_5dof.yaml", POLISHING_POSES[2])])
def test_modes_equal_fixed_leg_model(name, coords):
    """The mass distribution follows the stroke: same frequencies as the fixed-leg model."""
    robot = pk.load_robot(ROBOTS / name)
    pose = robot.pose(**coords)
    ref_robot, ref_pose = reference_model(robot, pose)
    f = pk.modes(robot, pose, n=8).frequencies_hz
    f_ref = pk.modes(ref_robot, ref_pose, n=8).frequencies_hz
    print(f"{name}: modes {np.round(f, 3)} Hz; max rel. difference {_rel(f, f_ref):.1e}")
    assert _rel(f, f_ref) <= TOL


def test_axial_stiffness_is_the_series_tubes():
    """Ideal joints, rigid actuator: the leg condensed onto its platform point has axial
    stiffness 1 / (L_c / (E A_c) + s / (E A_r)) (cylinder and rod's free part in series),
    s = leg length - L_c from the pose's joint centres, at poses of different strokes."""
    from pkm_ked.assembly import assemble
    from pkm_ked.solvers.sweep.batch_limbs import condense_limb

    robot = ideal_joints(pk.load_robot(ROBOTS / "hexapod_6ups.yaml"))
    limb = robot.limbs[0]
    cyl, rod = limb.links[0], limb.links[1]
    E = cyl.material.E
    L_c = float(np.linalg.norm(limb.joints[1].origin.xyz))
    seen = []
    for z in (0.77, 0.785, 0.8, 0.815, 0.83):
        pose = robot.pose(z=z)
        ls = pose.limb(limb.name)
        leg = float(np.linalg.norm(ls.joints[2].p_base - ls.joints[0].p_base))
        s = leg - L_c
        asm = assemble(robot, pose)
        sub = asm.limbs[0]
        axis = (ls.joints[2].p_base - ls.joints[0].p_base) / leg
        # the limb frame: rotate so that its z is the leg axis, then the axial entry
        R_L = ls.R_base_limb
        np.testing.assert_allclose(R_L[:, 2], axis, atol=1e-12)
        c = condense_limb(sub, asm.p_ref, R_L, sub.joints[-1].p, modes=False)
        k_closed = 1.0 / (L_c / (E * cyl.sections[0].A) + s / (E * rod.sections[0].A))
        rel = abs(c.K_w[2, 2] - k_closed) / k_closed
        print(f"z = {z}: s = {s:.5f} m, k_axial = {c.K_w[2, 2]:.6e} N/m, closed form {k_closed:.6e}, rel {rel:.1e}")
        assert rel <= 1e-10
        seen.append(c.K_w[2, 2])
    assert max(seen) / min(seen) > 1.01  # the stiffness does follow the stroke


def test_sweep_batched_equals_per_pose_with_telescopic_legs():
    robot = pk.load_robot(ROBOTS / "hexapod_6ups.yaml")
    grid = {"z": np.array([0.77, 0.8, 0.83]), "a": np.radians([-3.0, 0.0, 2.0])}
    fixed = {"x": 0.02, "b": math.radians(1.0)}
    outs = ("displacement", "reactions", "frequencies")
    b = pk.sweep(robot, grid, fixed, outputs=outs, n_modes=6)
    lp = pk.sweep(robot, grid, fixed, outputs=outs, n_modes=6, method="loop")
    assert "telescopic" in b.attrs["notes"]
    assert (b.status.values == 0).all() and (lp.status.values == 0).all()
    for v in ("displacement", "reaction_base", "frequency"):
        a, r = (b[v].values, lp[v].values) if v == "frequency" else (stacked(b, v), stacked(lp, v))
        assert np.max(np.abs(a - r)) <= 1e-10 * np.max(np.abs(r)), v


def _with_rod_length(text: str, value: str) -> str:
    out = text.replace("telescopic: {rod_length: 550 mm", f"telescopic: {{rod_length: {value}")
    assert out != text
    return out


@pytest.mark.parametrize("rod, word", [("900 mm", "negative stroke"), ("380 mm", "pulled out")])
def test_outside_the_stroke_is_refused_by_name(rod, word):
    """Rod 900 mm: 484 mm of it would be inside the 450 mm cylinder at home (its inner end
    beyond the cylinder's end: a negative stroke); rod 380 mm: shorter than the 416 mm free
    length (pulled out)."""
    robot = pk.load_robot(_with_rod_length((ROBOTS / "hexapod_6ups.yaml").read_text(), rod))
    with pytest.raises(KinematicsError) as exc:
        robot.pose()
    err = exc.value
    assert err.code == "stroke" and err.limb == "leg1" and err.joint == "leg1.P"
    assert word in str(err) and "leg1" in str(err)
    ds = pk.sweep(robot, {"z": np.array([0.8])}, outputs=("displacement",))
    dl = pk.sweep(robot, {"z": np.array([0.8])}, outputs=("displacement",), method="loop")
    for d in (ds, dl):
        assert d.status.values.tolist() == [3]
        assert np.isnan(stacked(d, "displacement")).all()
    assert STATUS[3] == "stroke"


def test_sweep_marks_poses_outside_the_stroke():
    """Rod 470 mm at x = y = -30 mm, a = b = c = -3 deg: the longest free length is 0.432 m at
    z = 770 mm (inside), 0.486 m at z = 830 mm (pulled out): status ``stroke`` there, in the
    batched and the per-pose sweeps alike."""
    robot = pk.load_robot(_with_rod_length((ROBOTS / "hexapod_6ups.yaml").read_text(), "470 mm"))
    grid = {"z": np.array([0.77, 0.8, 0.83])}
    fixed = {"x": -0.03, "y": -0.03, "a": math.radians(-3.0), "b": math.radians(-3.0), "c": math.radians(-3.0)}
    ds = pk.sweep(robot, grid, fixed, outputs=("displacement",))
    dl = pk.sweep(robot, grid, fixed, outputs=("displacement",), method="loop")
    assert ds.status.values.tolist() == dl.status.values.tolist()
    assert ds.status.values[0] == 0 and ds.status.values[-1] == STATUS.index("stroke")


def test_file_checks():
    text = (ROBOTS / "sprint_z3.yaml").read_text()
    bad = text.replace("          initial: 334.17 mm\n",
                       "          initial: 334.17 mm\n          telescopic: {rod_length: 1 m, overlap: rigid}\n")
    assert bad != text
    with pytest.raises(ModelError) as exc:
        pk.load_robot(bad)
    assert "telescopic P joint needs an elastic cylinder" in str(exc.value)
    hexa = (ROBOTS / "hexapod_6ups.yaml").read_text()
    no_overlap = hexa.replace("rod_length: 550 mm, overlap: rigid", "rod_length: 550 mm")
    with pytest.raises(ModelError):
        pk.load_robot(no_overlap)
    tilted = hexa.replace("          origin: {xyz: [0, 0, 300 mm]}", "          origin: {xyz: [10 mm, 0, 300 mm]}", 1)
    assert tilted != hexa
    with pytest.raises(ModelError) as exc:
        pk.load_robot(tilted)
    assert "must run along its axis" in str(exc.value)
