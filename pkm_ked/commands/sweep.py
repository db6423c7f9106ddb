"""Sweep commands: ``sweep`` (a workspace grid to netCDF and a polar map) and ``modes``
(the natural frequencies at one pose)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from . import check_bare, friendly, load, out_file

_NUM = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def _coord_kind(robot, name: str) -> str:
    from ..errors import ModelError

    for c in robot.pose_spec.independent:
        if c.name == name:
            return c.kind
    raise ModelError(f"unknown pose coordinate {name!r} for robot {robot.name!r}", path="--grid/--set",
                     expected=f"one of {[c.name for c in robot.pose_spec.independent]}", got=repr(name))


def _si(robot, name: str, text: str, unit: str | None = None, option: str = "--grid") -> float:
    """``text`` (a number with or without unit; a bare number takes ``unit`` if given, else SI)
    in SI, checked against the coordinate's kind (length or angle)."""
    from ..units import ANGLE, LENGTH, to_si

    from dataclasses import replace

    from ..errors import ModelError

    kind = _coord_kind(robot, name)
    dim = LENGTH if kind == "length" else ANGLE
    m = _NUM.match(text)
    value = text
    if m and not m.group(2):  # a bare number: the other bound's unit, else SI (angles: refused)
        if unit:
            value = f"{m.group(1)} {unit}"
        else:
            value = float(m.group(1))
            check_bare(value, text, dim, what=f"{option} {name}")
    try:
        return to_si(value, dim)
    except ModelError as err:  # name the argument
        raise ModelError([replace(i, path=f"{option} {name}") for i in err.issues]) from None


def parse_grid(robot, items: list[str]) -> dict:
    """``name=start:stop[unit]:count`` (a unit on one bound applies to a bare other bound) or
    ``name=v1,v2,...`` -> name -> values (SI). An angle range of one full turn keeps its step
    and drops its last value, which repeats the first (``psi=0:360deg:73`` gives 72 angles)."""
    from ..results.cf import drop_periodic_endpoint
    from ..errors import ModelError

    grid = {}
    for item in items:
        if "=" not in item:
            raise ModelError(f"cannot read the grid {item!r}", path="--grid",
                             expected="name=start:stop:count, e.g. theta=0:40deg:41", got=repr(item))
        name, spec = (s.strip() for s in item.split("=", 1))
        if name in grid:
            raise ModelError(f"the grid coordinate {name!r} is given twice", path="--grid",
                             expected="each coordinate on one --grid", got=item)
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
            if _coord_kind(robot, name) == "angle":
                grid[name] = drop_periodic_endpoint(grid[name])  # 0 and 360 deg are one pose
        else:
            vals = [v for v in spec.split(",") if v.strip()]
            units = [(_NUM.match(v).group(2) if _NUM.match(v) else "") for v in vals]
            unit = next((u for u in units[::-1] if u), None)
            grid[name] = np.array([_si(robot, name, v, unit) for v in vals])
            if np.unique(grid[name]).size != grid[name].size:
                raise ModelError(f"the grid of {name!r} repeats a value", path=f"--grid {name}",
                                 expected="distinct values", got=spec)
    return grid


def parse_set(robot, items: list[str], option: str = "--set") -> dict:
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
            if name in out:
                raise ModelError(f"the coordinate {name!r} is given twice", path=option,
                                 expected="each coordinate once", got=a)
            out[name] = _si(robot, name, value, option=option)
    return out


#: the most poses one sweep takes (beyond, the outputs alone outgrow a workstation's memory)
MAX_POSES = 2_000_000

#: default time to wait for a dask scheduler to answer, s
SCHEDULER_TIMEOUT = 20.0

_OUTPUT_NAMES = {"displacement": "displacement", "reactions": "reactions", "stiffness": "stiffness",
                 "frequencies": "frequencies", "frequency": "frequencies", "modes": "frequencies"}


_VARS = {"displacement": ("displacement_translation", "displacement_rotation"),
         "reactions": ("reaction_force_base", "reaction_moment_base", "reaction_force_joint", "reaction_moment_joint"),
         "stiffness": ("stiffness_ft", "stiffness_fr", "stiffness_mt", "stiffness_mr"), "frequencies": ("frequency",)}


def _progress(bar, task, done: int, total: int) -> None:
    from ..outputs import fault_hook

    bar.update(task, completed=done)
    if done < total:
        fault_hook("computing", f"{done}/{total}")


def check_workers(workers: int | None) -> int | None:
    """``--workers``: at least 1; more than the cores available is clamped (with a warning)."""
    import os
    import warnings

    from ..errors import ModelError, PkmKedWarning

    if workers is None:
        return None
    if workers < 1:
        raise ModelError(f"--workers must be at least 1", path="--workers", expected="1 or more worker processes",
                         got=str(workers))
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    if workers > cores:
        warnings.warn(f"--workers {workers} is more than the {cores} cores available: using {cores}",
                      PkmKedWarning, stacklevel=2)
        return cores
    return workers


def check_scheduler(address: str | None) -> str | None:
    """``--scheduler``: a dask address ``tcp://HOST:PORT`` (or tls://)."""
    from urllib.parse import urlsplit

    from ..errors import ModelError

    if address is None:
        return None
    err = ModelError(f"cannot read the scheduler address {address!r}", path="--scheduler",
                     expected="a dask scheduler address tcp://HOST:PORT (or tls://HOST:PORT)", got=repr(address))
    text = address if "://" in address else "tcp://" + address
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError:
        raise err from None
    if parts.scheme not in ("tcp", "tls") or not parts.hostname or port is None or parts.path not in ("", "/"):
        raise err
    return text


def register(app: typer.Typer) -> None:
    @app.command()
    @friendly
    def sweep(
        file: Path = typer.Argument(..., help="robot file (YAML)"),
        grid: list[str] = typer.Option(..., "--grid", help="name=start:stop:count, e.g. theta=0:40deg:41 (repeatable; a full turn such as psi=0:360deg:73 keeps 0 deg once)"),
        set_: list[str] = typer.Option([], "--set", help="fixed coordinate, e.g. p_z=875mm (repeatable)"),
        out: Path = typer.Option(Path("sweep.nc"), "-o", "--out", help="netCDF file to write"),
        plot: Optional[Path] = typer.Option(None, "--plot", help="polar map PNG to write (needs theta and psi on the grid)"),
        plot_var: Optional[str] = typer.Option(None, "--plot-var", help="variable of the map (default: the first output's)"),
        output: list[str] = typer.Option([], "--output", help="displacement | reactions | stiffness | frequencies (repeatable; default all)"),
        n_modes: int = typer.Option(6, "-n", "--modes", min=1, help="number of natural frequencies"),
        modal: str = typer.Option("reduced", "--modal", help="reduced (Craig-Bampton) | full"),
        cb_modes: int = typer.Option(6, "--cb-modes", min=0, help="fixed-interface modes per limb of the reduced model"),
        method: str = typer.Option("auto", "--method", help="auto | batched | loop"),
        chunk_size: int = typer.Option(4096, "--chunk-size", min=1, help="poses per chunk (whole grid rows)"),
        workers: Optional[int] = typer.Option(None, "--workers", help="local worker processes (at most the cores available)"),
        scheduler: Optional[str] = typer.Option(None, "--scheduler", help="dask scheduler address tcp://HOST:PORT"),
        scheduler_timeout: float = typer.Option(SCHEDULER_TIMEOUT, "--scheduler-timeout", min=0.1,
                                                help="seconds to wait for the dask scheduler to answer"),
        quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
        check_range: bool = typer.Option(True, help="reject grid values outside the file's ranges (with "
                                         "--no-check-range they are swept and marked outside_range)"),
    ):
        """Solve a grid of poses (batched) and write the results as netCDF (and a polar map).

        The output paths are checked before the sweep starts; the netCDF file is written
        atomically once every pose is solved (an interrupted sweep writes nothing)."""
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        from ..errors import ModelError
        from ..results.dataset import save_dataset
        from ..solvers.sweep import sweep as run_sweep

        # ---- every argument and output checked before the work
        out_file(out, "--out", (".nc",))
        out_file(plot, "--plot", (".png",))
        if plot is not None and out.resolve() == plot.resolve():
            raise ModelError("--plot and --out name the same file", path="--plot", got=str(plot))
        outs = []
        for o in output or ["displacement", "reactions", "stiffness", "frequencies"]:
            if o not in _OUTPUT_NAMES:
                raise ModelError(f"unknown output {o!r}", path="--output",
                                 expected="displacement, reactions, stiffness or frequencies", got=repr(o))
            if _OUTPUT_NAMES[o] not in outs:
                outs.append(_OUTPUT_NAMES[o])
        if modal not in ("reduced", "full"):
            raise ModelError(f"unknown modal model {modal!r}", path="--modal", expected="reduced or full", got=repr(modal))
        if method not in ("auto", "batched", "loop"):
            raise ModelError(f"unknown method {method!r}", path="--method", expected="auto, batched or loop",
                             got=repr(method))
        workers = check_workers(workers)
        scheduler = check_scheduler(scheduler)
        if scheduler is not None and workers is not None:
            raise ModelError("--workers and --scheduler exclude each other", path="--workers",
                             hint="the dask cluster's workers do the work")
        available = [v for o in outs for v in _VARS[o]]
        var = None
        if plot is not None:
            var = plot_var or available[0]
            if var not in available:
                raise ModelError(f"unknown --plot-var {var!r}", path="--plot-var",
                                 expected="one of " + ", ".join(available), got=repr(var))
        elif plot_var is not None:
            raise ModelError("--plot-var without --plot", path="--plot-var", hint="add --plot map.png")
        robot = load(file)
        g = parse_grid(robot, grid)
        fixed = parse_set(robot, set_)
        if plot is not None:
            missing = [c for c in ("theta", "psi") if c not in g]
            if missing:
                raise ModelError(f"--plot draws a polar map over theta and psi: {' and '.join(missing)} "
                                 f"{'is' if len(missing) == 1 else 'are'} not on the grid", path="--plot",
                                 expected="--grid theta=... and --grid psi=...", got=", ".join(g) or "no grid")
        n = int(np.prod([v.size for v in g.values()]))
        if n > MAX_POSES:
            raise ModelError(f"the grid has {n} poses", path="--grid", expected=f"at most {MAX_POSES} poses",
                             got=str(n), hint="sweep in several runs, or coarser")
        client = None
        if scheduler is not None:
            from ..solvers.sweep.executors import connect_scheduler

            client = connect_scheduler(scheduler, timeout=scheduler_timeout)
        console = Console(stderr=True)
        try:
            with Progress(TextColumn("[bold]sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("poses"),
                          TimeRemainingColumn(), console=console, disable=quiet, transient=False) as bar:
                task = bar.add_task("sweep", total=n)
                ds = run_sweep(robot, g, fixed, outputs=tuple(outs), n_modes=n_modes, method=method,
                               chunk_size=chunk_size, workers=workers, scheduler=client,
                               progress=lambda done, total: _progress(bar, task, done, total),
                               modal=modal, cb_modes=cb_modes if modal == "reduced" else None,
                               check_range=check_range)
        finally:
            if client is not None:
                client.close()
        save_dataset(ds, out)
        typer.echo(f"wrote {out}: {n} poses ({ds.attrs['n_ok']} ok, {ds.attrs['n_unreachable']} unreachable, "
                   f"{ds.attrs['n_singular']} singular, {ds.attrs['n_joint_limit']} outside a joint limit"
                   + (f"; {ds.attrs['n_outside_range']} outside the declared ranges" if ds.attrs.get('n_outside_range') else "")
                   + (f"; {ds.attrs['n_near_singular']} near-singular" if ds.attrs.get('n_near_singular') else "") + ")")
        if plot is not None:
            from ..results.plots import plot_polar_map

            kw = {}
            if var.startswith("reaction_force"):
                kw = {"select": {"joint": ds.joint.values[-1]}, "magnitude": "force"}
            elif var == "displacement_translation":
                kw = {"magnitude": "translation", "scale": 1e6, "unit_label": "µm"}
            elif var.startswith("stiffness"):
                kw = {"select": {"axis": "z", "axis2": "z"}}
            plot_polar_map(ds, var, path=plot, **kw)
            typer.echo(f"wrote {plot}")
        from ..outputs import fault_hook

        fault_hook("finished", str(out))

    @app.command()
    @friendly
    def modes(
        file: Path = typer.Argument(..., help="robot file (YAML)"),
        pose: str = typer.Option("", "--pose", help="independent pose coordinates, e.g. psi=0,theta=0,p_z=875mm"),
        n: int = typer.Option(6, "-n", min=1, help="number of modes"),
        check_range: bool = typer.Option(True, help="reject coordinates outside the file's ranges"),
    ):
        """Print the lowest natural frequencies (Hz) at a pose."""
        from ..kinematics import solve_pose
        from ..solvers.modal import modes as solve_modes

        robot = load(file)
        coords = parse_set(robot, [pose], option="--pose") if pose.strip() else {}
        p = solve_pose(robot, coords, check_range=check_range)
        res = solve_modes(robot, p, n)
        typer.echo(f"robot: {robot.name}   pose: " + ", ".join(f"{k}={v:.6g}" for k, v in p.coords.items()))
        typer.echo(res.format_table())
