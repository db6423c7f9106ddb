"""The export and render commands."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from pkm_ked.cli import app

ROOT = Path(__file__).resolve().parent.parent
SPRINT = str(ROOT / "robots" / "sprint_z3.yaml")
runner = CliRunner()


def test_export_writes_everything(tmp_path):
    r = runner.invoke(app, ["export", SPRINT, "--pose", "psi=0,theta=10deg,p_z=875mm",
                            "--urdf", str(tmp_path / "out.urdf"), "--glb", str(tmp_path / "out.glb"),
                            "--html", str(tmp_path / "out.html"), "--segments", "32"])
    assert r.exit_code == 0, r.output
    for name in ("out.urdf", "out.closures.yaml", "out.joint_values.yaml", "out.glb", "out.html"):
        assert (tmp_path / name).is_file(), name
    assert any((tmp_path / "out_meshes").glob("*.stl"))
    assert "limb2.S (S)" in r.output


def test_render_writes_png(tmp_path):
    r = runner.invoke(app, ["render", SPRINT, "--pose", "theta=5deg", "-o", str(tmp_path / "p.png"),
                            "--size", "320x240"])
    assert r.exit_code == 0, r.output
    from PIL import Image

    assert Image.open(tmp_path / "p.png").size == (320, 240)


@pytest.mark.parametrize("args, text", [
    (["export", SPRINT, "--pose", "theta=10deg"], "nothing to export"),
    (["export", SPRINT, "--pose", "theta=10mm", "--glb", "x.glb"], "angle"),
    (["export", SPRINT, "--pose", "banana=1", "--glb", "x.glb"], "unknown pose coordinate"),
    (["render", SPRINT, "-o", "x.png", "--size", "big"], "image size"),
    (["render", SPRINT, "-o", "x.png", "--load", "wind"], "unknown load"),
])
def test_user_errors_exit_2(tmp_path, args, text):
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    assert text in r.output
