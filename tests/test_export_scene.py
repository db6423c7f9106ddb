"""GLB and HTML scenes: they load back, hold every body, and the HTML needs no network."""

from __future__ import annotations

import re

import numpy as np
import trimesh

from pkm_ked.export.scene import build_scene, export_glb, export_html, external_urls
from viz_fixtures import fixture_pose, toy_3prs


def test_glb_round_trip(tmp_path):
    robot = toy_3prs()
    pose = fixture_pose(robot, theta=0.2, psi=0.4)
    path = export_glb(robot, pose, tmp_path / "s.glb")
    assert path.read_bytes()[:4] == b"glTF"
    back = trimesh.load(path)
    scene = build_scene(robot, pose)
    assert len(back.geometry) == len(scene.geometry)
    assert np.allclose(back.bounds, scene.bounds, atol=1e-6)
    centres = np.array([j.p_base for l in pose.limbs for j in l.joints])
    assert np.all(back.bounds[0] <= centres.min(axis=0) + 1e-9)
    assert np.all(back.bounds[1] >= centres.max(axis=0) - 1e-9)


def test_html_is_self_contained(tmp_path):
    robot = toy_3prs()
    pose = fixture_pose(robot)
    text = export_html(robot, pose, tmp_path / "s.html").read_text(encoding="utf-8")
    assert external_urls(text) == []
    assert not re.search(r"<script[^>]*\bsrc\s*=", text, re.I)
    assert not re.search(r"""(href|src)\s*=\s*["']?\s*(https?:)?//""", text, re.I)
    assert not re.search(r"""import\s*(\(|[^;]*from)\s*["']https?:""", text)
    assert "THREE" in text and "base64" in text
    assert "<title>toy 3-PRS at" in text
