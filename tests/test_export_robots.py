"""Export and render the bundled robots (needs the loader, kinematics and static solver)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from pkm_ked.export import export_urdf
from pkm_ked.export.closures import read_joint_values
from pkm_ked.export.scene import export_html, external_urls
from pkm_ked.model.inertia import mesh_inertia, relative_difference
from pkm_ked.model.robot import ElasticLink
from pkm_ked.export.render import render
from test_export_urdf import check_round_trip

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = {
    "sprint_z3": ("robots/sprint_z3.yaml", [dict(psi=0.0, theta=0.3, p_z=0.875), dict(psi=2.0, theta=0.1, p_z=0.8)]),
    "polishing_5dof": ("robots/polishing_5dof.yaml", [dict(x=0.1, y=0.0, z=1.1), dict(x=-0.2, y=0.15, z=1.05)]),
}


def load(name):
    from pkm_ked.topology import load_robot

    return load_robot(str(ROOT / ROBOTS[name][0]))


@pytest.fixture(scope="module", params=[(n, i) for n in sorted(ROBOTS) for i in range(2)],
                ids=lambda p: f"{p[0]}-{p[1]}")
def exported(request, tmp_path_factory):
    name, i = request.param
    robot = load(name)
    pose = robot.pose(**ROBOTS[name][1][i])
    out = tmp_path_factory.mktemp(f"{name}{i}") / f"{name}.urdf"
    ex = export_urdf(robot, pose, out)
    urdf = yourdfpy.URDF.load(str(out))
    urdf.update_cfg(read_joint_values(ex.joint_values))
    return robot, pose, ex, urdf


def test_round_trip(exported):
    worst_joint, worst_cut, m_urdf, m_model = check_round_trip(*exported)
    assert worst_joint < 1e-9 and worst_cut < 1e-9


def test_inertias_agree(exported):
    robot, pose, ex, urdf = exported
    for limb in robot.limbs:
        for link in limb.links:
            if isinstance(link, ElasticLink):
                body = next(b for b in ex.tree.bodies.values() if b.model_link == link.key)
                d = relative_difference(body.inertial, mesh_inertia(body.structure, link.material.rho))
                assert max(d["mass"], d["inertia"], d["principal"]) < 5e-3, (link.key, d)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_render_and_html(tmp_path, name):
    robot = load(name)
    p0, p1 = (robot.pose(**c) for c in ROBOTS[name][1])
    a = render(robot, p0, tmp_path / "a.png", size_px=(400, 300), dpi=100)
    b = render(robot, p1, tmp_path / "b.png", size_px=(400, 300), dpi=100)
    from PIL import Image

    A = np.asarray(Image.open(a.path).convert("RGB"), float)
    B = np.asarray(Image.open(b.path).convert("RGB"), float)
    assert A.shape == (300, 400, 3) and np.abs(A - B).sum() > 0
    for pose, info in ((p0, a), (p1, b)):
        c = np.array([j.p_base for l in pose.limbs for j in l.joints]) * 1e3
        assert np.all(info.limits_mm[:, 0] <= c.min(axis=0)) and np.all(info.limits_mm[:, 1] >= c.max(axis=0))
    text = export_html(robot, p0, tmp_path / "s.html").read_text(encoding="utf-8")
    assert external_urls(text) == []


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_render_static_deflection(tmp_path, name):
    from pkm_ked.solvers.static import solve_static

    robot = load(name)
    pose = robot.pose(**ROBOTS[name][1][0])
    res = solve_static(robot, pose)
    a = render(robot, pose, tmp_path / "s0.png", field=res, scale=0.0, size_px=(400, 300), dpi=100)
    b = render(robot, pose, tmp_path / "s1.png", field=res, size_px=(400, 300), dpi=100,
               label="static deflection under gravity")
    from PIL import Image

    A = np.asarray(Image.open(a.path).convert("RGB"), float)
    B = np.asarray(Image.open(b.path).convert("RGB"), float)
    assert np.abs(A[:250] - B[:250]).sum() > 0
    assert b.node_gap_m < 1e-9, "every element end has a node of the static result"
    assert b.scale > 1 and "gravity" in b.caption


def test_readme_images(tmp_path):
    from PIL import Image

    from pkm_ked.export.render import README_POSES, render_readme_images

    infos = render_readme_images(tmp_path)
    assert sorted(i.path.name for i in infos) == sorted(f"{n}.png" for n in README_POSES)
    for info in infos:
        assert Image.open(info.path).size == (1600, 1200)
        assert info.max_displacement_m > 0 and info.scale >= 1
