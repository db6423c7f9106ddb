"""Joint limits: read from the file with units, checked by robot.pose just inside and just
outside every kind of limit (P stroke, R angle, U angles, S cone, composite S), marked by the
sweep (status joint_limit, limb and joint named, the same poses as the single-pose check, on
every sweep path), and written to the URDF as the file's values."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import yourdfpy

import pkm_ked as pk
from pkm_ked.export import export_urdf
from pkm_ked.kinematics import check_joint_limits, joint_limit_violations
from pkm_ked.kinematics.limits import cone_angle
from pkm_ked.solvers.sweep import STATUS, sweep
from pkm_ked.results.dataset import stacked

JL = STATUS.index("joint_limit")
DELTA = 1e-9  # how far inside / outside a limit the tests go (m or rad)


def with_limits(robot, key: str, **fields):
    """A copy of ``robot`` whose joint ``key`` has other ``limits`` / ``cone``."""
    limbs = []
    for limb in robot.limbs:
        joints = tuple(dataclasses.replace(j, **fields) if j.key == key else j for j in limb.joints)
        limbs.append(dataclasses.replace(limb, joints=joints))
    return dataclasses.replace(robot, limbs=tuple(limbs))


def value_of(robot, pose, key: str, what):
    """q[k] (what = k) or the cone angle (what = "cone") of joint ``key`` at ``pose``."""
    js = pose.joint(key)
    if what == "cone":
        R_rel = (js.R_base_parent.T @ js.R_base_child)[None]
        return float(cone_angle(js.type, np.atleast_1d(js.q).reshape(1, -1), R_rel)[0])
    return float(np.atleast_1d(js.q)[what])


# (robot file, joint key, variable index or "cone", a pose away from home)
CASES = {
    "P stroke": ("rps_3", "leg2.P", 0, dict(theta=0.1, psi=0.4, p_z=0.82)),
    "R angle": ("rps_3", "leg1.R", 0, dict(theta=0.1, psi=0.4, p_z=0.82)),
    "S cone": ("rps_3", "leg3.S", "cone", dict(theta=0.1, psi=0.4, p_z=0.82)),
    "U q1": ("hexapod_6ups", "leg4.U", 0, dict(x=0.02, y=-0.01, z=0.81, c=0.05)),
    "U q2": ("hexapod_6ups", "leg4.U", 1, dict(x=0.02, y=-0.01, z=0.81, c=0.05)),
    "composite S, R part": ("polishing_5dof", "leg2.S_R", 0, dict(x=0.1, y=-0.05, z=1.12)),
    "composite S, Hooke cone": ("polishing_5dof", "leg2.S", "cone", dict(x=0.1, y=-0.05, z=1.12)),
}


@pytest.fixture(scope="module")
def robots():
    return {n: pk.load_robot(f"robots/{n}.yaml") for n in ("rps_3", "hexapod_6ups", "polishing_5dof")}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("side", ["upper", "lower"])
def test_just_inside_and_just_outside(robots, case, side):
    name, key, what, coords = CASES[case]
    if what == "cone" and side == "lower":
        pytest.skip("a cone angle has only an upper bound")
    base = robots[name]
    pose = base.pose(**coords)
    v = value_of(base, pose, key, what)
    assert abs(v) > 1e-3  # the pose really moves this joint

    def limited(bound):
        if what == "cone":
            return with_limits(base, key, cone=bound)
        joint = next(j for j in base.limb(key.split(".")[0]).joints if j.key == key)
        lims = [list(lim) for lim in joint.limits]
        while len(lims) <= what:
            lims.append([-np.pi, np.pi])
        lims[what] = [v - 1.0, bound] if side == "upper" else [bound, v + 1.0]
        return with_limits(base, key, limits=tuple(tuple(l) for l in lims))

    sign = 1.0 if side == "upper" else -1.0
    inside = limited(v + sign * DELTA)
    p_in = inside.pose(**coords)
    assert joint_limit_violations(inside, p_in) == []
    outside = limited(v - sign * DELTA)
    with pytest.raises(pk.KinematicsError) as err:
        outside.pose(**coords)
    text = str(err.value)
    assert err.value.limb == key.split(".")[0] and repr(key) in text and "outside its limits" in text
    (bad,) = joint_limit_violations(outside, p_in)
    assert bad.joint == key and abs(bad.value - v) < 1e-12
    # the check that the trajectory solver calls per pose, and the opt-out
    with pytest.raises(pk.KinematicsError):
        check_joint_limits(outside, p_in)
    pk.solve_pose(outside, coords, check_limits=False)


def test_limits_read_with_units():
    z3 = pk.load_robot("robots/sprint_z3.yaml")
    j = {x.name: x for x in z3.limbs[0].joints}
    assert j["P"].limits == ((0.05, 0.65),)
    assert j["R"].limits == ((-np.radians(30), np.radians(30)),)
    assert j["S"].cone == pytest.approx(np.radians(60), abs=1e-15)


def test_negative_stroke_never_passes_silently(robots):
    """The bundled generic robots' strokes start at 0: a pose that would pull a rod through
    the end of its cylinder is refused by robot.pose and marked by the sweep."""
    rps = robots["rps_3"]
    lo = rps.pose_spec.independent
    # a very low platform: found by lowering p_z from home until a stroke would be negative
    for z in np.linspace(0.7, 0.3, 41):
        try:
            p = pk.solve_pose(rps, {"p_z": z}, check_range=False)
        except pk.KinematicsError:
            continue
        if min(p.joint(f"leg{k}.P").q[0] for k in (1, 2, 3)) < 0:
            break
    else:
        pytest.fail("no pose with a negative stroke found")
    assert z < min(c.lower for c in lo if c.name == "p_z")
    with pytest.raises(pk.KinematicsError, match="stroke"):
        pk.solve_pose(rps, {"p_z": z}, check_range=False, check_limits=True)
    ds = sweep(rps, {"p_z": [z]}, outputs=("displacement",), check_range=False)
    assert ds.status.values[0] == JL and np.isnan(stacked(ds, "displacement")[0]).all()


def _status_reference(robot, grid_names, ind):
    """Per pose: 0 / 3 and the violated joint by the single-pose check."""
    st, jk = [], []
    keys = list(robot.joint_keys)
    for row in ind:
        p = pk.solve_pose(robot, dict(zip(grid_names, row)), check_range=False)
        bad = joint_limit_violations(robot, p)
        st.append(JL if bad else 0)
        jk.append(keys.index(bad[0].joint) if bad else -1)
    return np.array(st), np.array(jk)


@pytest.mark.parametrize("method", ["batched", "loop"])
def test_sweep_marks_joint_limits_like_the_single_pose_check(method):
    """Sprint Z3 (pose-invariant limbs, the lane loop closure) with a stroke and an S cone that cut
    through the working plane: status 3 exactly where robot.pose refuses, the joint named."""
    z3 = pk.load_robot("robots/sprint_z3.yaml")
    z3 = with_limits(with_limits(z3, "limb2.P", limits=((0.05, 0.40),)), "limb3.S", cone=np.radians(40))
    theta = np.radians(np.linspace(0, 40, 6))
    psi = np.radians(np.linspace(0, 330, 12))
    ds = sweep(z3, {"theta": theta, "psi": psi}, {"p_z": 0.875}, outputs=("displacement", "reactions"),
               method=method)
    ind = np.array([[p, t, 0.875] for t in theta for p in psi])
    ref, jk = _status_reference(z3, ["psi", "theta", "p_z"], ind)
    st = ds.status.values.ravel()
    assert set(st) == {0, JL}  # both kinds present
    assert np.array_equal(st, ref)
    assert np.array_equal(ds.limit_joint.values.ravel(), jk)
    names = set(np.array(json.loads(ds.limit_joint.attrs["joint_keys"]))[jk[jk >= 0]])
    assert names == {"limb2.P", "limb3.S"}
    assert np.all(np.isnan(stacked(ds, "displacement").reshape(-1, 6)[st == JL]))
    assert np.all(np.isfinite(stacked(ds, "displacement").reshape(-1, 6)[st == 0]))
    assert ds.attrs["n_joint_limit"] == int((st == JL).sum())
    assert "joint_limit" in ds.status.attrs["flag_meanings"].split()
    assert "joint_limit" in ds.status.attrs["flag_descriptions"]


def test_sweep_marks_joint_limits_on_the_recondensed_path():
    """The hexapod (limbs re-condensed per pose) with a tight U limit: same as robot.pose."""
    hx = pk.load_robot("robots/hexapod_6ups.yaml")
    hx = with_limits(hx, "leg1.U", limits=((-0.25, 0.25), (-0.35, 0.0)))
    px = np.linspace(-0.03, 0.03, 5)
    phi = np.radians(np.linspace(-3, 3, 5))
    ds = sweep(hx, {"x": px, "c": phi}, outputs=("displacement",))
    home = hx.pose_spec.home()
    names = [c.name for c in hx.pose_spec.independent]
    ind = []
    for a in px:
        for b in phi:
            c = dict(home, x=a, c=b)
            ind.append([c[n] for n in names])
    ref, jk = _status_reference(hx, names, np.array(ind))
    st = ds.status.values.ravel()
    assert set(st) == {0, JL}
    assert np.array_equal(st, ref) and np.array_equal(ds.limit_joint.values.ravel(), jk)


def test_urdf_limits_equal_the_file(tmp_path):
    robot = pk.load_robot("robots/polishing_5dof.yaml")
    ex = export_urdf(robot, robot.pose(), tmp_path / "p.urdf")
    urdf = yourdfpy.URDF.load(str(ex.urdf), build_scene_graph=False, load_meshes=False)
    lim = {n: (j.limit.lower, j.limit.upper) for n, j in urdf.joint_map.items() if j.limit is not None}
    for limb in robot.limbs:
        for j in limb.joints:
            if j.type == "P" or j.type == "R":
                if j.key in lim:
                    assert lim[j.key] == pytest.approx(j.limits[0], abs=1e-12)
            elif j.type == "U" and f"{j.key}.q1" in lim:
                if j.limits:
                    assert lim[f"{j.key}.q1"] == pytest.approx(j.limits[0], abs=1e-12)
                    assert lim[f"{j.key}.q2"] == pytest.approx(j.limits[1], abs=1e-12)
    assert lim["leg1.P"] == pytest.approx((0.0, 0.55), abs=1e-12)
    assert lim["leg1.U.q1"] == pytest.approx((-np.pi / 4, np.pi / 4), abs=1e-12)
    assert lim["leg1.S_R"] == pytest.approx((-np.pi / 6, np.pi / 6), abs=1e-12)
    # the tree limb's composite S Hooke part: the cone 30 deg as |q1|, |q2| <= 30 deg
    assert lim["leg1.S.q1"] == pytest.approx((-np.pi / 6, np.pi / 6), abs=1e-12)
    z3 = pk.load_robot("robots/sprint_z3.yaml")
    ex = export_urdf(z3, z3.pose(), tmp_path / "z.urdf")
    urdf = yourdfpy.URDF.load(str(ex.urdf), build_scene_graph=False, load_meshes=False)
    lim = {n: (j.limit.lower, j.limit.upper) for n, j in urdf.joint_map.items() if j.limit is not None}
    assert lim["limb1.P"] == pytest.approx((0.05, 0.65), abs=1e-12)
    assert lim["limb1.R"] == pytest.approx((-np.pi / 6, np.pi / 6), abs=1e-12)
    c = np.radians(60)
    assert lim["limb1.S.rx"] == pytest.approx((-c, c), abs=1e-12)
    assert lim["limb1.S.ry"] == pytest.approx((-c, c), abs=1e-12)


@pytest.mark.parametrize("old,new,message", [
    ("limits: [0 mm, 250 mm]", "limits: [250 mm, 0 mm]", "empty joint limits"),
    ("limits: [0 mm, 250 mm]", "limits: [0 mm, 100 mm]", "initial value of joint 'P' is outside its limits"),
    ("limits: [0 mm, 250 mm]", "limits: [0 deg, 250 mm]", "wrong dimension"),
    ("cone: 40 deg", "cone: 200 deg", "at most 180 deg"),
])
def test_file_limits_checked(old, new, message):
    text = open("robots/rps_3.yaml").read()
    assert old in text
    with pytest.raises(pk.ModelError, match=message):
        pk.load_robot(text.replace(old, new))
