"""``monte-carlo``: the elastic motion with sampled joint clearances (pk.monte_carlo) to NetCDF."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from . import friendly, out_file
from .sweep import SCHEDULER_TIMEOUT


def plot_monte_carlo(ds, path: Path) -> None:
    """The six motion errors over time: mean, 5-95 % band and min/max of the samples."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..outputs import save_figure

    rows = [("platform_translation", 1e3, "mm"), ("platform_rotation", 1.0, "rad")]
    fig, axes = plt.subplots(2, 3, figsize=(11, 5), sharex=True)
    t = ds.time.values
    p = list(ds.percentile.values)
    lo, hi = p.index(min(p)), p.index(max(p))
    for r, (name, scale, unit) in enumerate(rows):
        for c, comp in enumerate(ds.axis.values):
            ax = axes[r, c]
            band = ds[f"{name}_percentile"].values[..., c] * scale
            ax.fill_between(t, band[lo], band[hi], alpha=0.3, lw=0,
                            label=f"{p[lo]:g}-{p[hi]:g} %")
            for stat, style in (("min", ":"), ("max", ":")):
                ax.plot(t, ds[f"{name}_{stat}"].values[:, c] * scale, "k" + style, lw=0.5)
            ax.plot(t, ds[f"{name}_mean"].values[:, c] * scale, lw=0.8, label="mean")
            ax.set_title(f"{'d' if r == 0 else 'r'}{comp} / {unit}", fontsize=9)
            if r == 1:
                ax.set_xlabel("time / s")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{ds.attrs.get('title', '')}: {ds.attrs.get('n_samples')} samples, "
                 f"seed {ds.attrs.get('seed')}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def register(app: typer.Typer) -> None:
    @app.command("monte-carlo")
    @friendly
    def monte_carlo(
        file: Path = typer.Argument(..., help="robot file (YAML) whose clearances have {mean, std, truncation}"),
        trajectory: str = typer.Option(..., "--trajectory", help="built-in name (e.g. polishing-eq38) or a table (CSV / NetCDF)"),
        t_end: str = typer.Option(..., "--t-end", help="end time of every run, e.g. 0.2s"),
        dt: str = typer.Option("1ms", "--dt", help="time step, e.g. 0.1ms"),
        n_samples: int = typer.Option(..., "-n", "--samples", help="number of samples"),
        seed: int = typer.Option(0, "--seed", help="seed (an integer >= 0): the same seed gives the same file"),
        workers: Optional[int] = typer.Option(None, "--workers", help="local worker processes (at most the cores available), or the LocalCluster's with --scheduler local"),
        scheduler: Optional[str] = typer.Option(None, "--scheduler", help="local (a dask LocalCluster) or a dask scheduler address tcp://HOST:PORT"),
        scheduler_timeout: float = typer.Option(SCHEDULER_TIMEOUT, "--scheduler-timeout", min=0.1, help="seconds to wait for the dask scheduler to answer"),
        out: Path = typer.Option(Path("monte_carlo.nc"), "-o", "--out", help="NetCDF file to write"),
        plot: Optional[Path] = typer.Option(None, "--plot", help="PNG of the statistics of the motion errors over time"),
        series: bool = typer.Option(False, "--series", help="keep every sample's series (sample x time x axis)"),
        save_every: Optional[str] = typer.Option(None, "--save-every", help="output interval, e.g. 1ms (default every step)"),
        clearance_method: str = typer.Option("implicit", "--clearance-method", help="implicit (trapezoidal + Newton) | explicit (DOP853 with events)"),
        clearance_initial: str = typer.Option("static", "--clearance-initial", help="static (the equilibrium with clearance at t = 0) | centred (journals centred, at rest)"),
        quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
    ):
        """Run the elastic motion along a trajectory once per sample of the joint clearances
        (Eq. (28) truncated normals of the robot file) and write the envelopes and statistics."""
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        from ..clearance.robot_monte_carlo import monte_carlo as run
        from ..errors import ModelError
        from ..results.dataset import save_dataset
        from .simulate import _seconds, _trajectory
        from .sweep import check_scheduler, check_workers
        from . import load

        out_file(out, "--out", (".nc",))  # before the work, not after it
        out_file(plot, "--plot", (".png",))
        if n_samples < 1:
            raise ModelError("the number of samples must be at least 1", path="--samples",
                             expected="an integer >= 1", got=str(n_samples))
        if seed < 0:
            raise ModelError("the seed must be an integer >= 0", path="--seed",
                             expected="an integer >= 0", got=str(seed))
        for value, option, allowed in ((clearance_method, "--clearance-method", ("implicit", "explicit")),
                                       (clearance_initial, "--clearance-initial", ("static", "centred"))):
            if value not in allowed:
                raise ModelError(f"unknown {option} {value!r}", path=option,
                                 expected=" or ".join(allowed), got=repr(value))
        workers = check_workers(workers)
        client = None
        if scheduler is not None and scheduler != "local":
            if workers is not None:
                raise ModelError("--workers and a scheduler address exclude each other",
                                 path="--workers", hint="the dask cluster's workers do the work")
            from ..solvers.sweep.executors import connect_scheduler

            client = connect_scheduler(check_scheduler(scheduler), timeout=scheduler_timeout)
        robot = load(file)
        traj = _trajectory(trajectory, robot)
        T, h = _seconds(t_end, "--t-end"), _seconds(dt, "--dt")
        se = None if save_every is None else _seconds(save_every, "--save-every")
        outputs = ("envelopes", "statistics") + (("series",) if series else ())
        if scheduler == "local" and workers is None:
            from ..solvers.sweep.executors import available_cores

            workers = available_cores()
        console = Console(stderr=True)
        try:
            with Progress(TextColumn("[bold]monte-carlo"), BarColumn(), MofNCompleteColumn(),
                          TextColumn("samples"), TimeRemainingColumn(), console=console,
                          disable=quiet) as bar:
                task = bar.add_task("monte-carlo", total=n_samples)
                ds = run(robot, traj, n_samples, seed, t_end=T, dt=h, workers=workers or 1,
                         scheduler=client if client is not None else scheduler, outputs=outputs,
                         save_every=se,
                         simulate_options={"clearance_options": {"method": clearance_method,
                                                                 "initial": clearance_initial}},
                         progress=lambda done, n: bar.update(task, completed=done))
        finally:
            if client is not None:
                client.close()
        save_dataset(ds, out)
        env = ds.platform_translation_max_abs.values * 1e3
        n_sampled = len([b for b in ds.attrs["sampled_bearings"].split(",") if b])
        typer.echo(f"wrote {out}: {n_samples} samples (seed {seed}), {ds.time.size} instants, "
                   f"{n_sampled} of {ds.bearing.size} bearings sampled; max |translation error| over time, "
                   f"mean over samples x {env[:, 0].mean():.4g} y {env[:, 1].mean():.4g} "
                   f"z {env[:, 2].mean():.4g} mm (largest {env.max():.4g} mm)")
        if plot is not None:
            plot_monte_carlo(ds, plot)
            typer.echo(f"wrote {plot}")
