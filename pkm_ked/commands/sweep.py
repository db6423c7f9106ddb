"""Sweep commands: ``sweep`` (a workspace grid to netCDF and a polar map) and ``modes``
(the natural frequencies at one pose)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from . import friendly

_NUM = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def _coord_kind(robot, name: str) -> str:
    from ..errors import ModelError

    for c in robot.pose_spec.independent:
        if c.name == name:
            return c.kind
    raise ModelError(f"unknown pose coordinate {name!r} for robot {robot.name!r}", path="--grid/--set",
                     expected=f"one of {[c.name for c in robot.pose_spec.independent]}", got=repr(name))


def _si(robot, name: str, text: str, unit: str | None = None) -> float:
    """``text`` (a number with or without unit; a bare number takes ``unit`` if given, else SI)
    in SI, checked against the coordinate's kind (length or angle)."""
    from ..units import ANGLE, LENGTH, to_si

    kind = _coord_kind(robot, name)
    m = _NUM.match(text)
    value = text
    if m and not m.group(2):  # a bare number: the other bound's unit, else SI
        value = f"{m.group(1)} {unit}" if unit else float(m.group(1))
    return to_si(value, LENGTH if kind == "length" else ANGLE)


def parse_grid(robot, items: list[str]) -> dict:
    """``name=start:stop[unit]:count`` (a unit on one bound applies to a bare other bound) or
    ``name=v1,v2,...`` -> name -> values (SI)."""
    from ..errors import ModelError

    grid = {}
    for item in items:
        if "=" not in item:
            raise ModelError(f"cannot read the grid {item!r}", path="--grid",
                             expected="name=start:stop:count, e.g. theta=0:40deg:41", got=repr(item))
        name, spec = (s.strip() for s in item.split("=", 1))
        if ":" in spec:
            parts = spec.split(":")
            if len(parts) != 3:
                raise ModelError(f"cannot read the grid {item!r}", path=f"--grid {name}",
                                 expected="start:stop:count", got=repr(spec))
            units = [(_NUM.match(p).group(2) if _NUM.match(p) else "") for p in parts[:2]]
            unit = units[1] or units[0] or None
            start, stop = (_si(robot, name, p, unit) for p in parts[:2])
            try:
                count = int(parts[2])
            except ValueError:
                raise ModelError(f"the grid count {parts[2]!r} is not an integer", path=f"--grid {name}",
                                 expected="a positive integer", got=repr(parts[2])) from None
            if count < 1:
                raise ModelError("the grid count must be at least 1", path=f"--grid {name}", got=str(count))
            grid[name] = np.linspace(start, stop, count)
        else:
            vals = [v for v in spec.split(",") if v.strip()]
            units = [(_NUM.match(v).group(2) if _NUM.match(v) else "") for v in vals]
            unit = next((u for u in units[::-1] if u), None)
            grid[name] = np.array([_si(robot, name, v, unit) for v in vals])
    return grid


def parse_set(robot, items: list[str]) -> dict:
    """``name=value[unit]`` (comma-separated or repeated) -> name -> SI value."""
    from ..errors import ModelError

    out = {}
    for item in items:
        for a in item.split(","):
            if not a.strip():
                continue
            if "=" not in a:
                raise ModelError(f"cannot read the assignment {a!r}", path="--set/--pose",
                                 expected="name=value[unit], e.g. p_z=875mm", got=repr(a))
            name, value = (s.strip() for s in a.split("=", 1))
            out[name] = _si(robot, name, value)
    return out


_OUTPUT_NAMES = {"displacement": "displacement", "reactions": "reactions", "stiffness": "stiffness",
                 "frequencies": "frequencies", "frequency": "frequencies", "modes": "frequencies"}


def register(app: typer.Typer) -> None:
    @app.command()
    @friendly
    def sweep(
        file: Path = typer.Argument(..., help="robot file (YAML)"),
        grid: list[str] = typer.Option(..., "--grid", help="name=start:stop:count, e.g. theta=0:40deg:41 (repeatable)"),
        set_: list[str] = typer.Option([], "--set", help="fixed coordinate, e.g. p_z=875mm (repeatable)"),
        out: Path = typer.Option(Path("sweep.nc"), "-o", "--out", help="netCDF file to write"),
        plot: Optional[Path] = typer.Option(None, "--plot", help="polar map PNG to write (needs theta and psi on the grid)"),
        plot_var: Optional[str] = typer.Option(None, "--plot-var", help="variable of the map (default: the first output's)"),
        output: list[str] = typer.Option([], "--output", help="displacement | reactions | stiffness | frequencies (repeatable; default all)"),
        n_modes: int = typer.Option(6, "-n", "--modes", help="number of natural frequencies"),
        modal: str = typer.Option("reduced", "--modal", help="reduced (Craig-Bampton) | full"),
        cb_modes: int = typer.Option(6, "--cb-modes", help="fixed-interface modes per limb of the reduced model"),
        method: str = typer.Option("auto", "--method", help="auto | batched | loop"),
        chunk_size: int = typer.Option(4096, "--chunk-size", help="poses per chunk (whole grid rows)"),
        workers: Optional[int] = typer.Option(None, "--workers", help="local worker processes"),
        scheduler: Optional[str] = typer.Option(None, "--scheduler", help="dask scheduler address tcp://HOST:PORT"),
        quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
    ):
        """Solve a grid of poses (batched) and write the results as netCDF (and a polar map)."""
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        from ..errors import ModelError
        from ..results_xr import save_dataset
        from ..solvers.sweep import sweep as run_sweep
        from ..topology import load_robot

        robot = load_robot(str(file))
        g = parse_grid(robot, grid)
        fixed = parse_set(robot, set_)
        outs = []
        for o in output or ["displacement", "reactions", "stiffness", "frequencies"]:
            if o not in _OUTPUT_NAMES:
                raise ModelError(f"unknown output {o!r}", path="--output",
                                 expected="displacement, reactions, stiffness or frequencies", got=repr(o))
            if _OUTPUT_NAMES[o] not in outs:
                outs.append(_OUTPUT_NAMES[o])
        if modal not in ("reduced", "full"):
            raise ModelError(f"unknown modal model {modal!r}", path="--modal", expected="reduced or full")
        n = int(np.prod([v.size for v in g.values()]))
        console = Console(stderr=True)
        with Progress(TextColumn("[bold]sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("poses"),
                      TimeRemainingColumn(), console=console, disable=quiet, transient=False) as bar:
            task = bar.add_task("sweep", total=n)
            ds = run_sweep(robot, g, fixed, outputs=tuple(outs), n_modes=n_modes, method=method,
                           chunk_size=chunk_size, workers=workers, scheduler=scheduler,
                           progress=lambda done, total: bar.update(task, completed=done),
                           modal=modal, cb_modes=cb_modes if modal == "reduced" else None)
        save_dataset(ds, out)
        typer.echo(f"wrote {out}: {n} poses ({ds.attrs['n_ok']} ok, {ds.attrs['n_unreachable']} unreachable, "
                   f"{ds.attrs['n_singular']} singular)")
        if plot is not None:
            from ..plots import plot_polar_map

            var = plot_var or {"displacement": "displacement", "reactions": "reaction_base",
                               "stiffness": "stiffness", "frequencies": "frequency"}[outs[0]]
            kw = {}
            if var.startswith("reaction"):
                kw = {"select": {"joint": ds.joint.values[-1]}, "magnitude": "force"}
            elif var == "displacement":
                kw = {"magnitude": "translation", "scale": 1e6, "unit_label": "µm"}
            plot_polar_map(ds, var, path=plot, **kw)
            typer.echo(f"wrote {plot}")

    @app.command()
    @friendly
    def modes(
        file: Path = typer.Argument(..., help="robot file (YAML)"),
        pose: str = typer.Option("", "--pose", help="independent pose coordinates, e.g. psi=0,theta=0,p_z=875mm"),
        n: int = typer.Option(6, "-n", help="number of modes"),
        check_range: bool = typer.Option(True, help="reject coordinates outside the file's ranges"),
    ):
        """Print the lowest natural frequencies (Hz) at a pose."""
        from ..solvers.modal import modes as solve_modes
        from ..topology import load_robot

        robot = load_robot(str(file))
        coords = parse_set(robot, [pose]) if pose.strip() else {}
        from ..kinematics import solve_pose

        p = solve_pose(robot, coords, check_range=check_range)
        res = solve_modes(robot, p, n)
        typer.echo(f"robot: {robot.name}   pose: " + ", ".join(f"{k}={v:.6g}" for k, v in p.coords.items()))
        typer.echo(res.format_table())
