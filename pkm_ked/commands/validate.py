"""Validation commands: ``validate`` (regenerate the papers' validation reports) and
``audit`` (check a published reaction table against equilibrium)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from . import friendly, load, out_file, pose_coords

CASES = ("sprint-z3", "polishing-5dof", "all")


def _table(read, path):
    """A reaction table read with ``read``; a file that is not one is the user's error."""
    from ..errors import ModelError

    if not Path(path).exists():
        raise ModelError(f"reaction table not found: {path}", file=str(path), expected="an existing CSV file",
                         got=str(path))
    try:
        return read(path)
    except ModelError:
        raise
    except (UnicodeDecodeError, ValueError, KeyError, IndexError) as err:
        raise ModelError(f"cannot read the reaction table: {type(err).__name__}: {err}", file=str(path),
                         expected="a reaction table CSV (see validation/sprint_z3/table3.csv)",
                         got=str(path)) from None


def _length(text: str, option: str) -> float:
    """A run length: 0 or a positive time (s)."""
    from ..errors import ModelError
    from .simulate import _seconds

    s = _seconds(text, option)
    if not (0.0 <= s < float("inf")):
        raise ModelError(f"{option} must be 0 or a positive time, got {text!r}", path=option,
                         expected="0 or a positive time such as 400s", got=repr(text))
    return s


def register(app: typer.Typer) -> None:
    @app.command()
    @friendly
    def validate(
        case: str = typer.Argument("all", help="sprint-z3 | polishing-5dof | all"),
        json_out: Optional[Path] = typer.Option(None, "--json", help="write every entry as JSON here"),
        out_dir: Optional[Path] = typer.Option(None, "--out", help="report directory (default validation/<case>/)"),
        figures: bool = typer.Option(True, "--figures/--no-figures", help="draw the PNG figures"),
        t_end: str = typer.Option("400s", "--t-end", help="polishing-5dof: length of the dynamic run along Eq. (38), e.g. 400s (the paper's; 0 leaves the dynamics out)"),
        clearance_t_end: str = typer.Option("0.2s", "--clearance-t-end", help="polishing-5dof: length of the runs without and with joint clearance (Figs. 12-13; the paper's 0.2s; 0 leaves them out)"),
    ):
        """Regenerate the validation reports (REPORT.md, figures) against the papers."""
        from ..errors import ModelError
        from ..validation.report import run_cases

        t_end_s, clearance_s = (_length(v, o) for v, o in ((t_end, "--t-end"),
                                                           (clearance_t_end, "--clearance-t-end")))

        if case not in CASES:
            raise ModelError(f"unknown validation case {case!r}", path="case",
                             expected=" | ".join(CASES), got=repr(case))
        from ..outputs import check_output_dir

        out_file(json_out, "--json", (".json",))
        if out_dir is not None:
            check_output_dir(out_dir, option="--out", create=True)
        cases = ("sprint-z3", "polishing-5dof") if case == "all" else (case,)
        summary = run_cases(cases, json_path=json_out, out_dir=out_dir, figures=figures, t_end=t_end_s,
                            clearance_t_end=clearance_s, progress=lambda msg: typer.echo(msg, err=True))
        for line in summary:
            typer.echo(line)

    @app.command()
    @friendly
    def audit(
        file: Path = typer.Argument(..., help="robot file (YAML)"),
        reactions: list[Path] = typer.Option(..., "--reactions", help="reaction table CSV (repeatable: S and R tables)"),
        pose: str = typer.Option("", "--pose", help="independent pose coordinates, e.g. psi=0,theta=0,p_z=875mm"),
        frame: Optional[str] = typer.Option(None, "--frame", help="limb | base (default: the table's header)"),
        acting_on: Optional[str] = typer.Option(None, "--acting-on", help="limb | platform (default: the table's header)"),
        tol: Optional[float] = typer.Option(None, "--tol", help="residual tolerance, N and N*m (default pk.tolerances.audit_residual)"),
        signs: str = typer.Option("+1,+1", "--signs", help="signs of the limb frame's u and w in the table's reading, e.g. +1,-1"),
        readings: bool = typer.Option(False, "--readings", help="also try every reading (frames, signs, gravity axis, free centre of mass)"),
    ):
        """Check a published joint-reaction table against platform and limb equilibrium.

        Prints each equation's residual; exits 1 when one exceeds the tolerance plus the
        bound that the table's printed rounding can explain."""
        from ..validation.audit import audit_readings, audit_reactions, read_reaction_table

        robot = load(file)
        coords = pose_coords(robot, pose)
        p = robot.pose(**coords)
        tables = [_table(read_reaction_table, t) for t in reactions]
        try:
            su, sw = (int(float(x)) for x in signs.split(","))
            if {su, sw} - {1, -1}:
                raise ValueError
        except ValueError:
            from ..errors import ModelError

            raise ModelError(f"cannot read --signs {signs!r}", path="--signs", expected="two of +1 / -1, e.g. +1,-1",
                             got=repr(signs))
        res = audit_reactions(robot, p, tables, frame=frame, acting_on=acting_on, tol=tol, signs=(su, sw))
        typer.echo(f"robot: {file}   pose: " + ", ".join(f"{k}={v:.6g}" for k, v in p.independent.items()))
        typer.echo(res.format())
        if readings:
            rr = audit_readings(robot, p, tables, tol=tol)
            typer.echo("\nevery reading (centre of mass of the load chosen to minimise the moment residuals):")
            typer.echo(rr.format())
            typer.echo(f"smallest force residual over all readings: {rr.min_force_residual:.6g} N")
        if not res.passed:
            raise typer.Exit(code=1)
