"""The audit (pkm_ked.validation.audit) on reaction tables produced by the library's own static solver
(self-consistent: residuals at round-off) and the `pkm-ked audit` command's exit codes on those
and on the Sprint Z3 paper's Table 3 (/work/shared/papers/sprint_z3_3PRS_elastodynamics.txt)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pkm_ked.validation.audit import audit_reactions, platform_load, table_from_reactions
from pkm_ked.cli import app
from pkm_ked.solvers.static import solve_static
from pkm_ked.topology import load_robot
from pkm_ked.validation.identify import vary

ROOT = Path(__file__).resolve().parents[1]
TABLES = ROOT / "validation" / "sprint_z3"


@pytest.fixture(scope="module")
def robot():
    return load_robot(str(ROOT / "robots" / "sprint_z3_massless_limbs.yaml"))


@pytest.mark.parametrize("coords", [dict(psi=0.0, theta=0.0, p_z=0.875),
                                    dict(psi=1.1, theta=0.5, p_z=0.80),
                                    dict(psi=4.4, theta=0.69, p_z=0.95)])
@pytest.mark.parametrize("frame,acting_on", [("limb", "limb"), ("base", "platform")])
def test_solver_tables_pass(robot, coords, frame, acting_on):
    r = vary(robot, center_of_mass=[0.02, -0.01, -0.2])
    pose = r.pose(**coords)
    res = solve_static(r, pose, wrench=[10.0, -20.0, 300.0, 5.0, 0.0, -7.0])
    tS = table_from_reactions(res.reactions, pose, "S", frame=frame, acting_on=acting_on)
    tR = table_from_reactions(res.reactions, pose, "R", frame=frame, acting_on=acting_on)
    load = platform_load(r, pose, wrench=[10.0, -20.0, 300.0, 5.0, 0.0, -7.0])
    for tables in ([tS], [tR], [tS, tR]):
        a = audit_reactions(r, pose, tables, load=load)
        assert a.passed, a.format()
        assert a.max_residual() < 1e-8
    # the wrong load fails
    assert not audit_reactions(r, pose, [tS], load=platform_load(r, pose)).passed


def _write_csv(path: Path, table, header_joint: str):
    lines = [f"# joint: {header_joint}", f"# frame: {table.frame}", f"# acting_on: {table.acting_on}",
             "limb,f_x,f_y,f_z,tau_x,tau_y,tau_z"]
    for name, row in zip(table.limbs, table.values):
        lines.append(name.replace("limb", "") + "," + ",".join(repr(float(x)) for x in row))
    path.write_text("\n".join(lines) + "\n")


def test_cli_audit_exit_codes(robot, tmp_path):
    runner = CliRunner()
    bad = runner.invoke(app, ["audit", str(ROOT / "robots" / "sprint_z3_massless_limbs.yaml"), "--reactions",
                              str(TABLES / "table3.csv"), "--pose", "psi=0,theta=0,p_z=875mm"])
    assert bad.exit_code == 1, bad.output
    assert "platform.F_z" in bad.output and "VIOLATED" in bad.output
    pose = robot.pose(psi=0.3, theta=math.radians(25), p_z=0.9)
    res = solve_static(robot, pose)
    path = tmp_path / "consistent.csv"
    _write_csv(path, table_from_reactions(res.reactions, pose, "S"), "S")
    good = runner.invoke(app, ["audit", str(ROOT / "robots" / "sprint_z3_massless_limbs.yaml"), "--reactions", str(path),
                               "--pose", "psi=0.3rad,theta=25deg,p_z=900mm"])
    assert good.exit_code == 0, good.output
    # the same table read on the platform fails
    flipped = runner.invoke(app, ["audit", str(ROOT / "robots" / "sprint_z3_massless_limbs.yaml"), "--reactions", str(path),
                                  "--pose", "psi=0.3rad,theta=25deg,p_z=900mm", "--acting-on", "platform"])
    assert flipped.exit_code == 1
    # a typed error for a bad option: exit 2, no traceback
    err = runner.invoke(app, ["audit", str(ROOT / "robots" / "sprint_z3_massless_limbs.yaml"), "--reactions", str(path),
                              "--frame", "sideways"])
    assert err.exit_code == 2 and "Traceback" not in err.output
