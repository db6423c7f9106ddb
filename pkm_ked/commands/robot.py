"""Commands on one robot file: ``check``, ``schema``, ``solve``."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional

import typer

from ..outputs import write_text
from . import friendly, load, out_file, pose_coords


#: largest magnitude of a number in --wrench / --point: far beyond any machine (1e12 N, 1e12 m)
#: and far below where squares of the results overflow
MAX_LOAD = 1e12


def _floats(text: str | None, n: int, option: str, expected: str) -> list[float] | None:
    """``"1,2,3"`` -> [1.0, 2.0, 3.0], exactly ``n`` numbers (SI), or None when not given."""
    from ..errors import ModelError

    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != n:
        raise ModelError(f"cannot read {option}", path=option, expected=expected, got=repr(text))
    for v in values:
        if not math.isfinite(v) or abs(v) > MAX_LOAD:
            raise ModelError(f"{option} value {v:g} is out of range", path=option,
                             expected=f"finite numbers of magnitude at most {MAX_LOAD:g}", got=repr(text))
    return values


def register(app: typer.Typer) -> None:
    @app.command()
    @friendly
    def check(file: Path = typer.Argument(..., help="robot file (YAML)")):
        """Validate a robot file; print its limbs, joints, dof counts and pose coordinates, and
        what solve would refuse at the home pose (mechanism, over-constraint, singularity, joint
        limits, massless dof); exit 2 on errors."""
        from ..diagnostics.describe import describe_robot
        from ..diagnostics.check import check_robot

        robot = load(file)
        typer.echo(describe_robot(robot))
        findings = check_robot(robot)
        for f in findings:
            typer.echo(str(f), err=f.severity == "error")
        n_err = sum(f.severity == "error" for f in findings)
        typer.echo(f"home pose: {n_err} error(s), {len(findings) - n_err} warning(s)")
        if n_err:
            raise typer.Exit(code=2)

    @app.command()
    @friendly
    def schema():
        """Print the JSON Schema of robot files (for editors)."""
        from ..diagnostics.describe import robot_json_schema

        typer.echo(json.dumps(robot_json_schema(), indent=2))

    @app.command()
    @friendly
    def solve(
        file: Path = typer.Argument(..., help="robot file (YAML)"),
        pose: str = typer.Option("", help="independent pose coordinates, e.g. psi=0,theta=10deg,p_z=875mm "
                                          "(missing ones take their home values)"),
        gravity: bool = typer.Option(True, help="apply the file's gravity"),
        wrench: Optional[str] = typer.Option(None, help="external wrench Fx,Fy,Fz,Mx,My,Mz (N, N*m, base frame)"),
        point: Optional[str] = typer.Option(None, help="where the wrench acts: x,y,z (m, base frame; "
                                                       "default the platform reference point)"),
        json_out: Optional[Path] = typer.Option(None, "--json", help="write the result as JSON"),
        check_range: bool = typer.Option(True, help="reject coordinates outside the file's ranges"),
    ):
        """Quasi-static deflection and joint reactions at one pose."""
        from ..kinematics import solve_pose
        from ..solvers.static import solve_static

        out_file(json_out, "--json")
        w = _floats(wrench, 6, "--wrench", "six numbers Fx,Fy,Fz,Mx,My,Mz in N and N*m (base frame)")
        pt = _floats(point, 3, "--point", "three numbers x,y,z in m (base frame)")
        robot = load(file)
        p = solve_pose(robot, pose_coords(robot, pose), check_range=check_range)
        res = solve_static(robot, p, gravity=gravity, wrench=w, point=pt)
        typer.echo(f"{robot.name} at " + ", ".join(f"{k}={v:.6g}" for k, v in p.coords.items()) + " (SI)")
        typer.echo(res.format_table())
        if json_out is not None:
            write_text(json_out, json.dumps(res.to_dict(), indent=2))
            typer.echo(f"wrote {json_out}")
