"""``simulate``: the elastic motion along a trajectory (pk.simulate) to NetCDF, with a plot."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from . import friendly, out_file


def _seconds(text: str, option: str) -> float:
    """'400s', '1ms', '0.01' (a bare number: seconds) -> s."""
    from ..errors import ModelError
    from ..units import TIME, to_si

    try:
        return float(text)
    except ValueError:
        pass
    try:
        return to_si(text, TIME)
    except Exception as err:
        raise ModelError(f"cannot read the time {text!r}", path=option,
                         expected="a time such as 400s, 1ms or 0.01", got=repr(text)) from err


def _trajectory(spec: str, robot):
    from ..errors import ModelError

    try:
        from .. import trajectory as tr
    except ImportError:  # pragma: no cover - trajectories not in this version
        raise ModelError("trajectories are not available", path="--trajectory",
                         expected="a built-in name or a table", got=spec) from None
    return tr.load(spec, robot)


def plot_run(ds, path: Path) -> None:
    """Platform translation (mm) and rotation (rad) errors over time, and the wrench."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [("platform_translation", 1e3, "translation error / mm"),
            ("platform_rotation", 1.0, "rotation error / rad"),
            ("wrench_force", 1.0, "force / N"), ("wrench_moment", 1.0, "moment / (N m)")]
    rows = [r for r in rows if r[0] in ds]
    fig, axes = plt.subplots(len(rows), 1, figsize=(8, 2.2 * len(rows)), sharex=True)
    axes = [axes] if len(rows) == 1 else axes
    t = ds.time.values
    for ax, (name, scale, label) in zip(axes, rows):
        for i, c in enumerate(ds.axis.values):
            ax.plot(t, ds[name].values[:, i] * scale, lw=0.6, label=str(c))
        ax.set_ylabel(label)
        ax.legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("time / s")
    fig.suptitle(ds.attrs.get("title", ""), fontsize=9)
    fig.tight_layout()
    from ..outputs import save_figure

    save_figure(fig, path, dpi=120)
    plt.close(fig)


def register(app: typer.Typer) -> None:
    @app.command()
    @friendly
    def simulate(
        file: Path = typer.Argument(..., help="robot file (YAML)"),
        trajectory: str = typer.Option(..., "--trajectory", help="built-in name (e.g. polishing-eq38) or a table (CSV / NetCDF)"),
        t_end: str = typer.Option(..., "--t-end", help="end time, e.g. 400s"),
        dt: str = typer.Option("1ms", "--dt", help="time step, e.g. 1ms"),
        out: Path = typer.Option(Path("simulate.nc"), "-o", "--out", help="NetCDF file to write (block by block)"),
        plot: Optional[Path] = typer.Option(None, "--plot", help="PNG of the motion errors and the wrench"),
        method: str = typer.Option("newmark", "--method", help="newmark | gen-alpha"),
        rho_inf: float = typer.Option(0.8, "--rho-inf", help="generalized-alpha spectral radius"),
        save_every: Optional[str] = typer.Option(None, "--save-every", help="output interval, e.g. 10ms (default every step)"),
        knot_tol: float = typer.Option(0.02, "--knot-tol", help="allowed change of the matrices between refreshes"),
        rigid_dt: Optional[str] = typer.Option(None, "--rigid-dt", help="rigid-motion sampling step, e.g. 1s (default min(t_end / 16, 2 s); halved where the knot tolerance needs it)"),
        quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
        clearance: bool = typer.Option(False, "--clearance", help="the robot file's bearing clearances active (nonlinear contact dynamics)"),
        clearance_method: str = typer.Option("implicit", "--clearance-method", help="with --clearance: implicit (trapezoidal, Newton) | explicit (DOP853)"),
    ):
        """Integrate the elastic motion along a trajectory (KED) and write it as NetCDF."""
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

        from ..dynamics.simulate import simulate as run
        from ..topology import load_robot

        out_file(out, "--out", (".nc",))  # before the work, not after it
        out_file(plot, "--plot", (".png",))
        robot = load_robot(str(file))
        traj = _trajectory(trajectory, robot)
        T, h = _seconds(t_end, "--t-end"), _seconds(dt, "--dt")
        se = None if save_every is None else _seconds(save_every, "--save-every")
        rdt = None if rigid_dt is None else _seconds(rigid_dt, "--rigid-dt")
        console = Console(stderr=True)
        with Progress(TextColumn("[bold]simulate"), BarColumn(), TextColumn("{task.percentage:>5.1f} %"),
                      TimeRemainingColumn(), console=console, disable=quiet) as bar:
            task = bar.add_task("simulate", total=1.0)
            extra = ({"clearance": True, "clearance_options": {"method": clearance_method}}
                     if clearance else {})
            ds = run(robot, traj, T, h, method=method, rho_inf=rho_inf, save_every=se,
                     knot_tol=knot_tol, rigid_dt=rdt, out=out,
                     progress=lambda f: bar.update(task, completed=f), **extra)
        tr = ds.platform_translation.values * 1e3
        typer.echo(f"wrote {out}: {ds.time.size} instants, {ds.attrs['n_knots']} knots "
                   f"(tolerance {knot_tol}, met: {bool(ds.attrs['knot_tol_met'])}); platform "
                   f"translation error x {tr[:, 0].min():.4g}..{tr[:, 0].max():.4g} mm, "
                   f"z {tr[:, 2].min():.4g}..{tr[:, 2].max():.4g} mm")
        if clearance:
            a = ds.attrs
            typer.echo(f"clearance: {ds.sizes['bearing']} bearings, {a['impacts']} impacts; "
                       f"{a['steps']} steps ({a['rejected']} rejected), step "
                       f"{a['step_min_s']:.3g}..{a['step_max_s']:.3g} s (mean {a['step_mean_s']:.3g} s)")
        if plot is not None:
            plot_run(ds, plot)
            typer.echo(f"wrote {plot}")
