"""Monte Carlo over stochastic clearances: samples run locally or on dask.distributed.

:func:`run_samples` evaluates ``task(index, seed)`` for every sample index, serially, on local
worker processes or on a dask cluster (``scheduler="local"`` starts a ``LocalCluster`` with
``workers`` processes; an address or a ``Client`` uses that cluster). Every evaluation runs
with one BLAS thread (threadpoolctl), wherever it runs, so that no reduction is split
differently in one place than in another. A task returns a dict of arrays per sample;
:func:`assemble` stacks them by sample index into an ``xarray.Dataset`` and adds, for every
series (a variable with a ``time`` dimension), the statistics over the samples: mean, std,
min/max envelopes and percentiles (5, 50, 95 by default). A task draws its random numbers from
:func:`.sampling.sample_rng` (seed, index): the dataset is identical for any number of workers
and for local or dask execution.

A task may describe its variables (``task.variables``: name -> (dims of one sample's value,
units, long_name)) and extra coordinates (``task.coords``); without them a scalar is a
per-sample value and a 1-D array a series on ``task.time``.

:class:`SliderCrankTask` is the benchmark mechanism with a truncated-normal radial clearance.
"""

from __future__ import annotations

from concurrent.futures import as_completed
from dataclasses import dataclass

import numpy as np

from ..errors import SolverError
from .sampling import sample_rng, sample_truncated_normal

__all__ = ["run_samples", "assemble", "monte_carlo_samples", "SliderCrankTask", "PERCENTILES"]

#: the percentiles over samples that :func:`assemble` adds for every series, %
PERCENTILES = (5.0, 50.0, 95.0)


@dataclass(frozen=True)
class _OneThread:
    """``task(i, seed)`` with BLAS limited to one thread during the call (in the parent as in
    every worker: the same arithmetic everywhere)."""

    task: object

    def __call__(self, index: int, seed: int):
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1, user_api="blas"):
            return self.task(index, seed)


def run_samples(task, n_samples: int, seed: int, *, workers: int = 1, scheduler=None,
                progress=None) -> list[dict]:
    """[task(i, seed) for i in range(n_samples)], computed where asked; ``progress(done, n)``.

    ``workers`` local processes (at most the cores available), or ``scheduler``: ``"local"``
    (a LocalCluster of ``workers`` processes), a dask address ``tcp://HOST:PORT`` or a
    ``dask.distributed.Client``. An interrupt ends the local workers at once."""
    from ..solvers.sweep.executors import _clamp_workers, _Pool, _worker_setup

    if n_samples < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples}")
    call = _OneThread(task)
    out: list = [None] * n_samples
    done = 0

    def got(i, res):
        nonlocal done
        out[i] = res
        done += 1
        if progress is not None:
            progress(done, n_samples)

    if scheduler is not None:
        _run_dask(call, n_samples, seed, workers, scheduler, got)
    elif _clamp_workers(workers) > 1 and n_samples > 1:
        with _Pool(_clamp_workers(workers), _worker_setup) as ex:
            futs = {ex.submit(call, i, seed): i for i in range(n_samples)}
            for fut in as_completed(futs):
                got(futs[fut], fut.result())
    else:
        for i in range(n_samples):
            got(i, call(i, seed))
    return out


def _run_dask(call, n, seed, workers, scheduler, got):
    try:
        from dask.distributed import Client, LocalCluster, as_completed as dask_completed
    except ImportError as err:  # pragma: no cover - the optional extra
        raise SolverError("a dask scheduler was asked for but dask.distributed is not "
                          "installed (pip install 'pkm-ked[dask]')") from err
    from ..solvers.sweep.executors import connect_scheduler

    cluster = None
    if isinstance(scheduler, Client):
        client = scheduler
    elif scheduler == "local":
        cluster = LocalCluster(n_workers=max(1, int(workers)), threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster, set_as_default=False)
    else:
        client = connect_scheduler(str(scheduler))
    try:
        futs = client.map(call, list(range(n)), [seed] * n, pure=False)
        index = {f.key: i for i, f in enumerate(futs)}
        for fut in dask_completed(futs, loop=client.loop):  # not the default client's loop
            got(index[fut.key], fut.result())
    finally:
        if client is not scheduler:
            client.close()
        if cluster is not None:
            cluster.close()


def _stat_attrs(attrs: dict, what: str) -> dict:
    out = dict(attrs)
    if "long_name" in out:
        out["long_name"] = f"{what} over the samples of: {out['long_name']}"
    return out


def assemble(results: list[dict], time: np.ndarray, seed: int, attrs: dict | None = None, *,
             variables: dict | None = None, coords: dict | None = None,
             keep_series: bool = True, statistics: bool = True, percentiles=PERCENTILES):
    """The per-sample results as an ``xarray.Dataset`` (dim ``sample`` first) with, for every
    series (a variable with a ``time`` dimension), the statistics over the samples:
    ``<name>_mean``, ``_std`` (ddof 1; 0 for one sample), ``_min``, ``_max`` and
    ``<name>_percentile`` (dim ``percentile`` first). ``variables``: name -> (dims, units,
    long_name) of one sample's value (default: () for scalars, ("time",) for 1-D);
    ``keep_series=False`` keeps the statistics of the series but not the series;
    ``statistics=False`` leaves the statistics out."""
    import xarray as xr

    n = len(results)
    variables = variables or {}
    q = np.asarray(percentiles, dtype=float)
    data = {}
    for key in results[0]:
        vals = np.array([r[key] for r in results], dtype=float)
        if key in variables:
            dims, units, long_name = variables[key]
            va = {"units": units, "long_name": long_name} if units is not None else {
                "long_name": long_name}
        else:
            dims, va = ((), {}) if vals.ndim == 1 else (("time",), {})
        dims = tuple(dims)
        if vals.ndim != len(dims) + 1:
            raise SolverError(f"the Monte Carlo task's {key!r} has {vals.ndim - 1} dimensions "
                              f"per sample, its description {dims}")
        if "time" not in dims or keep_series:
            data[key] = (("sample",) + dims, vals, va)
        if "time" not in dims or not statistics:
            continue
        data[f"{key}_mean"] = (dims, vals.mean(axis=0), _stat_attrs(va, "mean"))
        std = vals.std(axis=0, ddof=1) if n > 1 else np.zeros_like(vals[0])
        data[f"{key}_std"] = (dims, std, _stat_attrs(va, "standard deviation"))
        data[f"{key}_min"] = (dims, vals.min(axis=0), _stat_attrs(va, "minimum"))
        data[f"{key}_max"] = (dims, vals.max(axis=0), _stat_attrs(va, "maximum"))
        data[f"{key}_percentile"] = (("percentile",) + dims, np.percentile(vals, q, axis=0),
                                     _stat_attrs(va, "percentiles"))
    co = {"sample": ("sample", np.arange(n), {"units": "1", "long_name": "sample index"}),
          "time": ("time", np.asarray(time, float), {"units": "s", "standard_name": "time",
                                                     "long_name": "time"}),
          "percentile": ("percentile", q, {"units": "percent",
                                           "long_name": "percentile over the samples"})}
    co.update(coords or {})
    ds = xr.Dataset(data, coords=co)
    ds.attrs.update({"seed": int(seed), "n_samples": n, **(attrs or {})})
    return ds


def monte_carlo_samples(task, n_samples: int, seed: int, *, workers: int = 1, scheduler=None,
                        progress=None, keep_series: bool = True):
    """Run ``task`` (with ``time`` and optionally ``attrs``, ``variables``, ``coords``) and
    assemble the Dataset."""
    res = run_samples(task, n_samples, seed, workers=workers, scheduler=scheduler,
                      progress=progress)
    return assemble(res, task.time, seed, getattr(task, "attrs", None),
                    variables=getattr(task, "variables", None),
                    coords=getattr(task, "coords", None), keep_series=keep_series)


@dataclass(frozen=True)
class SliderCrankTask:
    """One Monte Carlo sample of the slider-crank: radial clearance ~ truncated normal (m).

    Returns the sampled clearance, the run's statistics over [0, t_end] and the slider
    acceleration (m/s²) and contact force (N) on ``time`` (linear interpolation of the steps).
    """

    mechanism: str
    t_end: float
    n_out: int
    mean: float
    std: float
    truncation: tuple[float, float]
    rtol: float = 1e-6

    @property
    def time(self) -> np.ndarray:
        return np.linspace(0.0, self.t_end, self.n_out)

    @property
    def attrs(self) -> dict:
        return {"mechanism": str(self.mechanism), "radial_mean_m": self.mean,
                "radial_std_m": self.std, "radial_truncation_m": list(self.truncation)}

    @property
    def variables(self) -> dict:
        t = ("time",)
        return {"radial_clearance": ((), "m", "radial clearance of the piston-pin bearing"),
                "peak_acceleration": ((), "m/s^2", "largest |slider acceleration|"),
                "peak_contact_force": ((), "N", "largest contact force"),
                "rms_acceleration": ((), "m/s^2", "RMS slider acceleration"),
                "contact_fraction": ((), "1", "fraction of the time in contact"),
                "impacts": ((), "1", "number of impacts"),
                "steps": ((), "1", "integration steps taken"),
                "slider_acceleration": (t, "m/s^2", "slider acceleration"),
                "contact_force": (t, "N", "contact force in the piston-pin bearing")}

    def __call__(self, index: int, seed: int) -> dict:
        from .mechanism_file import load_slider_crank
        from .slider_crank import simulate, window_stats

        rng = sample_rng(seed, index)
        c = sample_truncated_normal(rng, self.mean, self.std, *self.truncation)
        m = load_slider_crank(self.mechanism, radial_clearance=c)
        tr = simulate(m, self.t_end, rtol=self.rtol)
        o = tr.outputs
        w = window_stats(tr.t, o[:, 0], o[:, 1], o[:, 2], 0.0, self.t_end)
        t = self.time
        return {"radial_clearance": c, "peak_acceleration": w.peak_acceleration,
                "peak_contact_force": w.peak_contact_force,
                "rms_acceleration": w.rms_acceleration, "contact_fraction": w.contact_fraction,
                "impacts": float(w.impacts), "steps": float(tr.stats.steps),
                "slider_acceleration": np.interp(t, tr.t, o[:, 0]),
                "contact_force": np.interp(t, tr.t, o[:, 1])}
