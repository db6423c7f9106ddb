"""Rendered pictures: size, extent, and that poses, scales and fields change the image."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from pkm_ked.export.render import NodalField, as_field, auto_scale, mode_field, render
from viz_fixtures import fixture_field, fixture_pose, toy_3prs, toy_mixed


@pytest.fixture(scope="module")
def robot():
    return toy_3prs()


@pytest.fixture(scope="module")
def poses(robot):
    return fixture_pose(robot, theta=0.0), fixture_pose(robot, theta=0.25, psi=0.7, p_z=0.66)


def pixels(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"), dtype=float)


def test_size_and_extent(tmp_path, robot, poses):
    pose = poses[1]
    info = render(robot, pose, tmp_path / "a.png", size_px=(640, 480), dpi=100)
    img = Image.open(info.path)
    assert img.size == (640, 480) and img.format == "PNG"
    centres = np.array([j.p_base for l in pose.limbs for j in l.joints]) * 1e3
    lo, hi = info.limits_mm[:, 0], info.limits_mm[:, 1]
    assert np.all(lo <= centres.min(axis=0)) and np.all(hi >= centres.max(axis=0))
    spans = hi - lo
    assert np.allclose(spans, spans[0])  # equal aspect: one span for the three axes
    assert "toy 3-PRS" in info.caption and "theta=14.32°" in info.caption


def test_two_poses_differ(tmp_path, robot, poses):
    a = render(robot, poses[0], tmp_path / "p0.png", size_px=(400, 300), dpi=100)
    b = render(robot, poses[1], tmp_path / "p1.png", size_px=(400, 300), dpi=100)
    assert np.abs(pixels(a.path) - pixels(b.path)).sum() > 0


def test_scale_changes_the_picture(tmp_path, robot, poses):
    pose = poses[1]
    field = fixture_field(robot, pose, 1e-4)
    a = render(robot, pose, tmp_path / "s0.png", field=field, scale=0.0, size_px=(400, 300), dpi=100)
    b = render(robot, pose, tmp_path / "s1.png", field=field, scale=300.0, size_px=(400, 300), dpi=100)
    assert np.abs(pixels(a.path)[:250] - pixels(b.path)[:250]).sum() > 0  # above the caption
    assert "×300" in b.caption and "max 100 µm" in b.caption
    assert b.node_gap_m < 1e-12  # every element end found its field node


def test_deflected_extent_covers_machine(tmp_path):
    robot = toy_mixed()
    pose = fixture_pose(robot, y=0.01, a=0.04, b=0.01)
    field = fixture_field(robot, pose, 2e-4)
    info = render(robot, pose, tmp_path / "m.png", field=field, scale=500.0, size_px=(500, 400), dpi=100)
    centres = np.array([j.p_base for l in pose.limbs for j in l.joints]) * 1e3
    assert np.all(info.limits_mm[:, 0] <= centres.min(axis=0))
    assert np.all(info.limits_mm[:, 1] >= centres.max(axis=0))
    assert Image.open(info.path).size == (500, 400)


def test_auto_scale_is_round(robot, poses):
    field = as_field(fixture_field(robot, poses[0], 1e-4))
    s = auto_scale(field, poses[0])
    mant = s / 10 ** np.floor(np.log10(s))
    assert round(mant, 9) in (1.0, 2.0, 5.0)


def test_mode_field_accepts_a_modal_result(robot, poses):
    shape = fixture_field(robot, poses[0], 1e-3)

    class Modes:
        frequencies_hz = np.array([12.5, 40.0])
        shapes = [shape, shape]

    f = mode_field(Modes(), 1)
    assert isinstance(f, NodalField) and f.label.startswith("mode 2: 40 Hz")
    # a mode shape has no amplitude: it is drawn normalized to 1 mm largest translation
    assert f.max_translation == pytest.approx(1e-3, rel=1e-12)


def test_up_axis_follows_gravity(tmp_path, robot, poses):
    from pkm_ked.export.render import _up_axis

    assert _up_axis(robot, "gravity") == ("z", False)  # g along -z: z drawn upwards
    import dataclasses

    sideways = dataclasses.replace(robot, gravity=np.array([9.81, 0, 0]))
    assert _up_axis(sideways, "gravity") == ("x", True)
    info = render(sideways, poses[0], tmp_path / "x.png", size_px=(300, 300), dpi=100)
    assert info.path.is_file()
