"""Quasi-static validation of the polishing robot (pkm_ked.validation.polishing): the checks of
/work/shared/validation_notes.md that apply to statics (paper:
/work/shared/papers/polishing_robot_3UPS-UP_clearance.txt, Table II, Eqs. (4), (38))."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pkm_ked.validation.polishing import dh_chain, read_table2, run_polishing, trajectory
from pkm_ked.validation.status import Status


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return run_polishing(out_dir=tmp_path_factory.mktemp("pol"), figures=False)


def test_statuses(result):
    E = {e.id: e for e in result.entries}
    assert E["polishing.F_gri"].model == pytest.approx(1.5708, abs=5e-5)
    assert E["polishing.serial_weight"].model == pytest.approx(137.661 * 9.81, rel=1e-12)
    for e in result.entries:
        assert e.status == Status.REPRODUCED, e.id


def test_static_solution(result):
    s = result.sections
    assert s["displacement"]["equilibrium_residual_N"] < 1e-6
    assert s["displacement"]["max_body_residual_N"] < 1e-6
    assert s["stiffness"]["compliance_check_rel"] < 1e-9
    assert np.all(s["stiffness"]["eig_translation_N_per_m"] > 0)
    # the applied force on the platform is the weights of the platform and payloads + F_gri
    F = s["displacement"]["applied_wrench_on_platform"][:3]
    assert F[2] == pytest.approx((137.661 + 30.0) * 9.81 - 20e3 * math.pi * 0.01**2 / 4 * math.cos(s["pose"]["coords"]["beta"]), rel=1e-9)
    # y = 0 at t = 0 (sin reading): the pose and the deflection are mirror symmetric
    d = s["displacement"]["platform_displacement"]
    assert abs(d[1]) < 1e-12 and abs(d[3]) < 1e-12 and abs(d[5]) < 1e-12


def test_trajectory_reading():
    q = trajectory(0.0)
    assert q["x"] == pytest.approx(0.3) and q["y"] == 0.0 and q["z"] == 1.1
    assert trajectory(0.0, y_reading="cos")["y"] == pytest.approx(0.3)
    # the sin reading is a circle of radius 300 mm
    for t in (13.0, 50.0, 170.0):
        q = trajectory(t)
        assert math.hypot(q["x"], q["y"]) == pytest.approx(0.3)


def test_dh_chain_at_zero():
    t2 = read_table2()
    T = dh_chain(0.0, 0.0, d4=t2["d_4"], a6=t2["a_6"], d7=t2["d_7"])
    assert np.allclose(T[8][:3, 3], [0.228, 0.0, 0.452])
    assert np.allclose(T[8][:3, 2], [0.0, 0.0, 1.0])


def test_cli_validate_writes_report_and_json(tmp_path):
    import json

    from typer.testing import CliRunner

    from pkm_ked.cli import app

    out = tmp_path / "rep"
    js = tmp_path / "out.json"
    r = CliRunner().invoke(app, ["validate", "polishing-5dof", "--out", str(out), "--json", str(js), "--no-figures",
                                  "--t-end", "0"])
    assert r.exit_code == 0, r.output
    text = (out / "REPORT.md").read_text()
    assert text.startswith("<!-- GENERATED") and "Do not edit" in text.splitlines()[0]
    data = json.loads(js.read_text())
    ids = {e["id"]: e for e in data["polishing-5dof"]["entries"]}
    assert ids["polishing.F_gri"]["status"] == "reproduced"
    bad = CliRunner().invoke(app, ["validate", "nonsense"])
    assert bad.exit_code == 2
