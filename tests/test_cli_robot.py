"""The robot-file commands: check, schema, solve — exit codes, no tracebacks, JSON output."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import pkm_ked as pk
from pkm_ked.cli import app

ROOT = Path(__file__).resolve().parents[1]
BAD = sorted((ROOT / "tests" / "bad_robots").glob("*.yaml"))
runner = CliRunner()


@pytest.mark.parametrize("name", ["sprint_z3.yaml", "polishing_5dof.yaml"])
def test_check_accepts_the_bundled_robots(name):
    r = runner.invoke(app, ["check", str(ROOT / "robots" / name)])
    assert r.exit_code == 0, r.output
    assert "closure equations" in r.output


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_check_reports_bad_files_without_traceback(path):
    r = runner.invoke(app, ["check", str(path)])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    # the message names the file and a line number
    assert f"{path.name}:" in r.output


def test_check_missing_file_exits_2():
    r = runner.invoke(app, ["check", "no/such/robot.yaml"])
    assert r.exit_code == 2 and "Traceback" not in r.output


def test_schema_is_json():
    r = runner.invoke(app, ["schema"])
    assert r.exit_code == 0
    schema = json.loads(r.output)
    assert "properties" in schema and "limbs" in schema["properties"]


def test_solve_json_matches_the_library(tmp_path):
    out = tmp_path / "res.json"
    f = str(ROOT / "robots" / "sprint_z3.yaml")
    r = runner.invoke(app, ["solve", f, "--pose", "psi=30deg,theta=10deg,p_z=850mm", "--json", str(out)])
    assert r.exit_code == 0, r.output
    data = json.loads(out.read_text())
    robot = pk.load_robot(f)
    res = pk.solve_static(robot, robot.pose(psi=np.radians(30), theta=np.radians(10), p_z=0.85))
    np.testing.assert_allclose(data["platform_displacement"], res.platform_displacement, rtol=1e-12, atol=0)
    assert set(data["reactions"]) == set(res.reactions)
    for key, rx in res.reactions.items():
        np.testing.assert_allclose(data["reactions"][key]["force"], rx.force, rtol=1e-12, atol=1e-12)
    assert data["equilibrium_residual_N"] < 1e-9 * np.linalg.norm(res.applied_wrench[:3])


def test_solve_bad_pose_exits_2():
    f = str(ROOT / "robots" / "sprint_z3.yaml")
    for bad in ("psi=10mm", "nosuch=1", "theta"):
        r = runner.invoke(app, ["solve", f, "--pose", bad])
        assert r.exit_code == 2, (bad, r.output)
        assert "Traceback" not in r.output


def test_solve_unreachable_pose_exits_2_naming_the_limb():
    f = str(ROOT / "robots" / "sprint_z3.yaml")
    r = runner.invoke(app, ["solve", f, "--pose", "p_z=3m"])
    assert r.exit_code == 2 and "outside its range" in r.output
    r = runner.invoke(app, ["solve", f, "--pose", "theta=150deg", "--no-check-range"])
    assert r.exit_code == 2
    assert "limb" in r.output and "Traceback" not in r.output


@pytest.mark.parametrize("name", ["sprint_z3.yaml", "polishing_5dof.yaml"])
def test_render_mode_uses_the_modal_solver(name, tmp_path):
    f = str(ROOT / "robots" / name)
    a, b = tmp_path / "m1.png", tmp_path / "m3.png"
    for mode, out in ((1, a), (3, b)):
        r = runner.invoke(app, ["render", f, "--mode", str(mode), "--size", "320x240", "-o", str(out)])
        assert r.exit_code == 0, r.output
        robot = pk.load_robot(f)
        hz = pk.modes(robot, robot.pose(), n=mode).frequencies_hz[mode - 1]
        assert f"mode {mode}: {hz:.4g} Hz" in r.output
    assert a.read_bytes() != b.read_bytes()


def test_a_bug_reaches_the_user_as_a_message_not_a_traceback(monkeypatch):
    import pkm_ked.solvers.static as static

    def broken(*args, **kwargs):
        raise ZeroDivisionError("simulated bug")

    monkeypatch.setattr(static, "solve_static", broken)
    monkeypatch.delenv("PKM_KED_DEBUG", raising=False)
    r = runner.invoke(app, ["solve", str(ROOT / "robots" / "sprint_z3.yaml")])
    assert r.exit_code == 3
    assert "internal error: ZeroDivisionError: simulated bug" in r.output
    assert "Traceback" not in r.output
