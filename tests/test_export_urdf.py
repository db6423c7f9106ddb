"""URDF export round trip: load with yourdfpy, validate, forward kinematics reproduces the pose,
every cut closes, masses add up, analytic and mesh inertias agree."""

from __future__ import annotations

import numpy as np
import pytest
import yourdfpy

from pkm_ked.export import export_urdf
from pkm_ked.export.closures import cut_residual, read_closures, read_joint_values
from pkm_ked.export.tree import xyz_angles
from pkm_ked.model.inertia import mesh_inertia, relative_difference
from pkm_ked.model.robot import ElasticLink
from viz_fixtures import fixture_pose, toy_3prs, toy_mixed

CASES = {
    "3prs": (toy_3prs, dict(psi=0.5, theta=0.2, p_z=0.68)),
    "mixed": (toy_mixed, dict(y=0.01, a=0.04, b=0.01)),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def exported(request, tmp_path_factory):
    make, coords = CASES[request.param]
    robot = make()
    pose = fixture_pose(robot, **coords)
    out = tmp_path_factory.mktemp(request.param) / "robot.urdf"
    ex = export_urdf(robot, pose, out)
    urdf = yourdfpy.URDF.load(str(out))
    urdf.update_cfg(read_joint_values(ex.joint_values))
    return robot, pose, ex, urdf


def check_round_trip(robot, pose, ex, urdf, tol=1e-9):
    """The assertions shared with the bundled-robot tests; returns the largest errors."""
    assert urdf.validate(), urdf.errors
    worst_joint = 0.0
    for limb in pose.limbs:
        for joint, js in zip(robot.limb(limb.name).joints, limb.joints):
            T = urdf.get_transform(ex.tree.joint_link[js.key], "base")
            p_child = np.asarray(js.p_base, float)
            if joint.telescopic is not None:  # its centre is the gland; the child frame is q along the axis
                p_child = p_child + js.R_base_parent @ joint.axis * js.q[0]
            worst_joint = max(worst_joint, float(np.linalg.norm(T[:3, 3] - p_child)))
            assert np.allclose(T[:3, :3], js.R_base_child, atol=tol), js.key
    assert worst_joint < tol
    T = urdf.get_transform("platform", "base")
    assert np.allclose(T[:3, 3], pose.p_base_platform, atol=tol)
    assert np.allclose(T[:3, :3], pose.R_base_platform, atol=tol)
    doc = read_closures(ex.closures)
    cut_joints = {c["joint"] for c in doc["cuts"]}
    tree_limb = doc["tree_limb"]
    expected = {limb.joints[-1].key for limb in robot.limbs if limb.name != tree_limb}
    assert cut_joints == expected
    assert len(doc["closed_loop"]) == len(doc["type"]) == len(expected)
    worst_cut = 0.0
    for c in doc["cuts"]:
        pos, ang = cut_residual(c, urdf.get_transform(c["limb_frame"], "base"),
                                urdf.get_transform(c["platform_frame"], "base"))
        worst_cut = max(worst_cut, pos)
        assert pos < tol and ang < tol, c["joint"]
    mass_urdf = sum(l.inertial.mass for l in urdf.robot.links if l.inertial is not None and l.name != "base")
    def link_mass(joint, l, ls):  # a telescopic rod: its whole length, inside the cylinder too
        if not isinstance(l, ElasticLink):
            return l.mass
        length = joint.telescopic.rod_length if joint.telescopic is not None else ls.length
        return l.material.rho * sum(s.A for s in l.sections) * length / l.n_elements

    mass_model = robot.platform.mass + sum(p.mass for p in robot.payloads) + sum(
        link_mass(j, l, ls) for limb, lstate in zip(robot.limbs, pose.limbs)
        for j, l, ls in zip(limb.joints, limb.links, lstate.links))
    assert mass_urdf == pytest.approx(mass_model, rel=1e-12)
    return worst_joint, worst_cut, mass_urdf, mass_model


def test_round_trip(exported):
    check_round_trip(*exported)


def test_closures_file_names_every_cut(exported):
    robot, pose, ex, urdf = exported
    doc = read_closures(ex.closures)
    for pair, cut in zip(doc["closed_loop"], doc["cuts"]):
        assert pair == [cut["limb_frame"], cut["platform_frame"]]
        assert pair[0] in urdf.link_map and pair[1] in urdf.link_map
        assert cut["type"] in ("S", "U", "R", "P", "fixed")
    assert set(doc["name_mot"]) <= set(urdf.joint_map)
    assert doc["name_mot"], "actuated joints listed"


def test_meshes_are_relative_and_exist(exported):
    robot, pose, ex, urdf = exported
    for link in urdf.robot.links:
        for v in link.visuals:
            name = v.geometry.mesh.filename
            assert not name.startswith("/")
            assert (ex.urdf.parent / name).is_file()


def test_urdf_scene_loads_meshes(exported):
    robot, pose, ex, urdf = exported
    assert len(urdf.scene.geometry) >= len(robot.limbs)


def test_analytic_and_mesh_inertia_agree(exported):
    robot, pose, ex, urdf = exported
    checked = 0
    for limb in robot.limbs:
        for link in limb.links:
            if not isinstance(link, ElasticLink) or any(s.kind == "general" for s in link.sections):
                continue
            body = next(b for b in ex.tree.bodies.values() if b.model_link == link.key)
            mesh = mesh_inertia(body.structure, link.material.rho)
            d = relative_difference(body.inertial, mesh)
            assert d["mass"] < 5e-3 and d["inertia"] < 5e-3 and d["principal"] < 5e-3, (link.key, d)
            assert d["center_of_mass"] < 1e-6
            checked += 1
    assert checked


def test_general_section_mesh_keeps_the_mass(exported):
    robot, pose, ex, urdf = exported
    for limb in robot.limbs:
        for link in limb.links:
            if isinstance(link, ElasticLink) and all(s.kind == "general" for s in link.sections):
                body = next(b for b in ex.tree.bodies.values() if b.model_link == link.key)
                assert mesh_inertia(body.structure, link.material.rho).mass == pytest.approx(body.inertial.mass, rel=5e-3)


def test_xyz_angles_round_trip():
    rng = np.random.default_rng(1)
    from scipy.spatial.transform import Rotation

    for _ in range(20):
        R = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
        a, b, c = xyz_angles(R)
        R2 = Rotation.from_euler("XYZ", [a, b, c]).as_matrix()
        assert np.allclose(R, R2, atol=1e-12)
