"""The HTML page in a real browser: headless Chromium (Debian's package, installed by `make
test` when missing) renders the exported page, and the screenshot shows the machine: enough
non-background pixels, the limbs' and the platform's colours both visible, and the drawing
inside the frame, within the bounding box the page's opening camera projects.

Chromium is a test dependency of the system: without it these tests skip, except on CI (env
var CI set), where they fail.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import pkm_ked as pk
from pkm_ked.export.scene import FOV_Y, export_html, viewer_scene

ROOT = Path(__file__).resolve().parent.parent
W, H = 960, 720
CASES = {
    "sprint_z3": ("robots/sprint_z3.yaml", dict(psi=0.3, theta=0.2, p_z=0.875)),
    "polishing_5dof": ("robots/polishing_5dof.yaml", dict(x=0.1, y=0.0, z=1.1)),
}
#: white page background (trimesh's viewer: 0xffffff); a pixel is drawn when a channel is below
BACKGROUND_LEVEL = 245
#: the drawn fraction of the frame the machine must cover, and of the limbs' and platform's
#: colours; the limbs' share of the drawn pixels. The previous page (trimesh's default camera,
#: inertia boxes for payloads) measured limbs 0.26 % / 0.44 % of the frame and 1.7 % / 2.3 % of
#: the drawn pixels (Sprint Z3 top view / polishing robot under its payload boxes); this one
#: measures 3.8 % / 5.4 % and 43 % / 79 %
MIN_DRAWN, MIN_LIMBS, MIN_PLATFORM, MIN_LIMB_SHARE = 0.03, 0.01, 0.0005, 0.2


def _chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("CI"):
            raise RuntimeError("chromium is not installed (Debian: apt-get install chromium; make test does it as root)")
        pytest.skip("chromium not installed")
    return exe


def screenshot(page: Path, png: Path, profile: Path) -> np.ndarray:
    """(H, W, 3) uint8 screenshot of ``page`` by headless Chromium (no network, no GPU)."""
    from PIL import Image

    cmd = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={profile}", f"--window-size={W},{H}", "--virtual-time-budget=15000",
           f"--screenshot={png}", page.resolve().as_uri()]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert png.is_file(), r.stderr[-2000:]
    return np.asarray(Image.open(png).convert("RGB"))


def projected_box(scene) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) pixels: the scene's bounding box seen by its camera in a W x H window
    (three.js: vertical field of view FOV_Y, aspect W / H)."""
    lo, hi = scene.bounds
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    cam = (np.linalg.inv(scene.camera_transform) @ corners.T).T[:, :3]
    assert np.all(cam[:, 2] < 0), "the camera is outside the scene's bounding box"
    f = 1.0 / np.tan(np.radians(FOV_Y) / 2.0)
    x_ndc = f * (H / W) * cam[:, 0] / -cam[:, 2]
    y_ndc = f * cam[:, 1] / -cam[:, 2]
    px, py = (x_ndc + 1.0) * W / 2.0, (1.0 - y_ndc) * H / 2.0
    return float(px.min()), float(py.min()), float(px.max()), float(py.max())


@pytest.fixture(scope="module", params=sorted(CASES))
def shot(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(request.param)
    file, coords = CASES[request.param]
    robot = pk.load_robot(ROOT / file)
    pose = robot.pose(**coords)
    page = export_html(robot, pose, tmp / "page.html")
    img = screenshot(page, tmp / "shot.png", tmp / "profile")
    return request.param, img, viewer_scene(robot, pose, aspect=W / H), tmp / "shot.png"


def test_the_screenshot_shows_the_machine(shot):
    name, img, scene, png = shot
    assert img.shape == (H, W, 3)
    rgb = img.astype(int)
    drawn = rgb.min(axis=2) < BACKGROUND_LEVEL
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    limbs = drawn & (b > r + 25)  # the elastic links' blue (shaded)
    platform = drawn & (r > b + 40) & (r > g)  # the platform's orange (shaded)
    fractions = drawn.mean(), limbs.mean(), platform.mean()
    print(f"{name}: {png}: drawn {fractions[0]:.1%} of the frame, limbs {fractions[1]:.1%}, "
          f"platform {fractions[2]:.2%}")
    assert fractions[0] > MIN_DRAWN and fractions[1] > MIN_LIMBS and fractions[2] > MIN_PLATFORM
    assert fractions[1] / fractions[0] > MIN_LIMB_SHARE  # the machine, not its payloads or a plate


def test_the_machine_is_inside_the_frame(shot):
    name, img, scene, png = shot
    x0, y0, x1, y1 = projected_box(scene)
    drawn = img.astype(int).min(axis=2) < BACKGROUND_LEVEL
    rows, cols = np.nonzero(drawn)
    box = cols.min(), rows.min(), cols.max(), rows.max()
    print(f"{name}: projected bounding box x {x0:.0f}..{x1:.0f}, y {y0:.0f}..{y1:.0f} px; drawn "
          f"x {box[0]}..{box[2]}, y {box[1]}..{box[3]} px of {W} x {H}")
    assert 0 <= x0 and x1 <= W and 0 <= y0 and y1 <= H  # the camera frames the whole scene
    assert box[0] > 0 and box[1] > 0 and box[2] < W - 1 and box[3] < H - 1  # nothing cut at the edges
    slack = 3  # pixels: antialiasing at the silhouette
    assert x0 - slack <= box[0] and box[2] <= x1 + slack and y0 - slack <= box[1] and box[3] <= y1 + slack
    # the drawing spans the frame, not a corner of it
    assert max((box[2] - box[0]) / W, (box[3] - box[1]) / H) > 0.4


def test_deflected_shape_page(tmp_path):
    """--load gravity: the page holds the faint machine and its deflection, the platform moved
    by scale times its rigid displacement, and the screenshot still shows the machine."""
    from typer.testing import CliRunner

    from pkm_ked.cli import app
    from pkm_ked.export.render import deformed_meshes

    robot = pk.load_robot(ROOT / CASES["sprint_z3"][0])
    pose = robot.pose(**CASES["sprint_z3"][1])
    res = pk.solve_static(robot, pose)
    meshes, scale = deformed_meshes(robot, pose, res, 2000.0)
    (plate, _), = [(m, k) for m, k in meshes if k == "platform"]
    (plate0, _), = [(m, k) for m, k in deformed_meshes(robot, pose, res, 0.0)[0] if k == "platform"]
    d = res.platform_displacement
    expected = scale * (d[:3] + np.cross(d[3:], plate0.vertices - pose.p_base_reference))
    assert np.allclose(plate.vertices - plate0.vertices, expected, atol=1e-12)
    page = tmp_path / "page.html"
    r = CliRunner().invoke(app, ["export", str(ROOT / CASES["sprint_z3"][0]), "--pose", "psi=0.3rad,theta=0.2rad",
                                 "--html", str(page), "--load", "gravity"])
    assert r.exit_code == 0, r.output
    assert "deflection under gravity x" in page.read_text(encoding="utf-8")[:200000]
    img = screenshot(page, tmp_path / "shot.png", tmp_path / "profile").astype(int)
    drawn = img.min(axis=2) < BACKGROUND_LEVEL
    limbs = drawn & (img[..., 2] > img[..., 0] + 25)
    print(f"deflected page: drawn {drawn.mean():.1%}, limbs {limbs.mean():.1%}")
    assert drawn.mean() > MIN_DRAWN and limbs.mean() > MIN_LIMBS
