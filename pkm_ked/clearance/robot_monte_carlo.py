"""``pk.monte_carlo``: the robot's elastic motion along a trajectory with sampled clearances.

Sample i draws every bearing's radial and axial clearance from the robot file's statistical
description (Eq. (28) of the polishing paper, a truncated normal; fixed values are kept;
:func:`.sampling.sample_robot_clearances`, streams by (seed, i) alone) and runs
``pk.simulate(robot, trajectory, t_end, dt, clearance=<the sample's mapping>)``. The samples
run serially, on local processes or on dask (:func:`.monte_carlo.run_samples`); the result is
identical for any number of workers and for local or dask execution with the same seed.

The dataset (dims ``sample``, ``bearing``, ``time``, ``axis``, ``percentile``):

* ``radial_clearance``, ``axial_clearance`` (sample, bearing), m: the sampled clearances;
* ``platform_translation_max_abs`` (sample, axis), m, and ``platform_rotation_max_abs``
  (sample, axis), rad: each sample's envelope, max over time of |motion error| (the elastic
  displacement of the platform's reference point, base frame);
* ``platform_translation_mean`` / ``_std`` / ``_min`` / ``_max`` (time, axis) and
  ``_percentile`` (percentile, time, axis), the same for ``platform_rotation``: statistics over
  the samples at each instant;
* with ``outputs`` containing ``"series"``: ``platform_translation`` and ``platform_rotation``
  (sample, time, axis) of every sample;
* the runs' contact statistics, per sample and bearing (``impacts_radial``, ``impacts_axial``,
  ``contact_fraction_radial``, ``contact_fraction_axial``) and per sample (``steps``,
  ``rejected``, ``newton_iterations``, ``impacts``, ``step_min_s``, ``step_max_s``).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ModelError, PkmKedWarning, SolverError
from .monte_carlo import PERCENTILES, assemble, run_samples
from .sampling import _bearings, _seed, is_stochastic, sample_bearings

__all__ = ["monte_carlo", "RobotTask", "MC_OUTPUTS"]

#: what :func:`monte_carlo` can return: per-sample envelopes, statistics over the samples of
#: the series, the per-sample series
MC_OUTPUTS = ("envelopes", "statistics", "series")
#: the motion errors (simulate's platform outputs): name -> (units, long_name)
ERRORS = {"platform_translation": ("m", "elastic translation error of the platform's reference "
                                   "point (base frame)"),
          "platform_rotation": ("rad", "elastic rotation error of the platform (base frame)")}
#: per-bearing run statistics of pk.simulate with clearance, kept per sample when present
BEARING_STATS = {"impacts_radial": ("1", "impacts in the radial contact"),
                 "impacts_axial": ("1", "impacts in the axial contact"),
                 "contact_fraction_radial": ("1", "fraction of the time in radial contact"),
                 "contact_fraction_axial": ("1", "fraction of the time in axial contact")}
#: per-run statistics (pk.simulate's attributes with clearance), kept per sample when present
RUN_STATS = {"steps": ("1", "integration steps accepted"),
             "rejected": ("1", "integration steps rejected"),
             "newton_iterations": ("1", "Newton iterations"),
             "impacts": ("1", "impacts, all bearings"),
             "step_min_s": ("s", "smallest integration step"),
             "step_max_s": ("s", "largest integration step")}
#: the key of a sample's result that carries the warnings of its run, (category, message) pairs
WARNINGS = "_warnings"
#: pk.simulate's keywords that monte_carlo sets itself
_OWN = ("clearance", "outputs", "out", "progress", "save_every")


@dataclass(frozen=True)
class RobotTask:
    """One Monte Carlo sample of a robot: ``task(index, seed)`` -> dict of arrays (see the
    module doc). ``bearings``: the robot file's bearings with clearance, in file order;
    ``options``: further pk.simulate keywords, as (name, value) pairs."""

    robot: object
    trajectory: object
    t_end: float
    dt: float
    save_every: float | None
    bearings: tuple
    options: tuple = ()

    @property
    def time(self) -> np.ndarray:
        """The saved instants (s), as pk.simulate computes them (step number times dt)."""
        n = int(round(self.t_end / self.dt))
        stride = 1 if self.save_every is None else int(round(self.save_every / self.dt))
        return np.arange(0, n + 1, stride) * self.dt

    @property
    def coords(self) -> dict:
        from ..results.cf import axis_coord, variable_attrs

        return {"bearing": ("bearing", [b.key for b in self.bearings], variable_attrs(
                    None, "bearing with clearance (limb.joint.axis of the robot file)")),
                "axis": axis_coord()}

    @property
    def variables(self) -> dict:
        out = {"radial_clearance": (("bearing",), "m", "radial clearance R_H - r_h, sampled"),
               "axial_clearance": (("bearing",), "m", "axial clearance (total play), sampled")}
        for name, (units, long_name) in ERRORS.items():
            out[name] = (("time", "axis"), units, long_name)
            out[f"{name}_max_abs"] = (("axis",), units, f"max over time of |{long_name}|")
        out.update({k: (("bearing",), u, ln) for k, (u, ln) in BEARING_STATS.items()})
        out.update({k: ((), u, ln) for k, (u, ln) in RUN_STATS.items()})
        return out

    def clearances(self, index: int, seed: int) -> dict:
        """The sample's mapping for ``pk.simulate(..., clearance=...)``."""
        return sample_bearings(self.bearings, seed, index)

    def __call__(self, index: int, seed: int) -> dict:
        from ..dynamics.simulate import simulate

        m = self.clearances(index, seed)
        with warnings.catch_warnings(record=True) as said:  # handed to the parent (workers!)
            warnings.simplefilter("always")
            try:
                ds = simulate(self.robot, self.trajectory, self.t_end, self.dt,
                              outputs=("platform",), save_every=self.save_every, clearance=m,
                              **dict(self.options))
            except SolverError as err:  # say which sample, and how to get its clearances
                raise SolverError(f"Monte Carlo sample {index} of seed {seed} (its clearances: "
                                  f"pkm_ked.clearance.sample_robot_clearances(robot, {seed}, "
                                  f"{index})): {err}") from err
        t = ds.time.values
        if t.shape != self.time.shape or not np.array_equal(t, self.time):
            raise SolverError(f"sample {index}: pk.simulate saved {t.size} instants, the Monte "
                              f"Carlo expected {self.time.size} (t_end / dt / save_every)")
        out = {"radial_clearance": np.array([m[b.key]["radial"] for b in self.bearings]),
               "axial_clearance": np.array([m[b.key]["axial"] for b in self.bearings])}
        for name in ERRORS:
            v = ds[name].values
            if not np.all(np.isfinite(v)):
                raise SolverError(f"sample {index}: the {name} is not finite (seed {seed})")
            out[name] = v
            out[f"{name}_max_abs"] = np.abs(v).max(axis=0)
        for k in BEARING_STATS:
            if k in ds:
                if list(ds[k].bearing.values) != [b.key for b in self.bearings]:
                    raise SolverError(f"sample {index}: pk.simulate's bearings are not the "
                                      "Monte Carlo's (order or names)")
                out[k] = ds[k].values
        out.update({k: float(ds.attrs[k]) for k in RUN_STATS if k in ds.attrs})
        out[WARNINGS] = tuple(dict.fromkeys((w.category, str(w.message)) for w in said))
        return out


def monte_carlo(robot, trajectory, n_samples: int, seed: int, *, t_end, dt, scheduler=None,
                workers: int = 1, outputs=("envelopes", "statistics"), progress=None,
                save_every=None, percentiles=PERCENTILES, clearance=None,
                simulate_options=None):
    """``n_samples`` runs of ``pk.simulate`` along ``trajectory`` (an object, a built-in name or
    a table path) over [0, ``t_end``] with step ``dt`` (s), each with its own clearances drawn
    from the robot file (see the module doc); returns an ``xarray.Dataset``.

    ``scheduler``: None (``workers`` local processes; 1: in this process), ``"local"`` (a dask
    LocalCluster of ``workers`` processes), a dask address ``tcp://HOST:PORT`` or a
    ``dask.distributed.Client``. ``outputs``: some of ``MC_OUTPUTS``. ``progress``: a
    callable(done, n_samples). ``save_every``: the output interval of every run (s; default
    every step). ``clearance``: per-bearing replacements of the file's descriptions,
    ``{"leg1.U.axis": {"radial": ..., "axial": ...}}``, each a length (m, or a string with
    its unit) or ``{"mean", "std", "truncation": [lo, hi]}`` as in the file (checked as the
    file is). ``simulate_options``: further pk.simulate keywords (``clearance_options``,
    ``damping``, ``knot_tol``, ...)."""
    from ..dynamics.simulate import _positive_time
    from ..trajectory import load as load_trajectory

    if isinstance(robot, (str, Path)):
        from ..topology import load_robot

        robot = load_robot(robot)
    seed = _seed(seed)
    if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 1:
        raise ModelError("the number of samples must be an integer >= 1", path="n_samples",
                         expected="an integer >= 1", got=repr(n_samples))
    outputs = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    bad = [o for o in outputs if o not in MC_OUTPUTS]
    if bad or not outputs:
        raise ModelError("unknown Monte Carlo output", path="outputs",
                         expected=f"some of {MC_OUTPUTS}", got=repr(bad or outputs))
    options = dict(simulate_options or {})
    own = sorted(set(options) & set(_OWN))
    if own:
        raise ModelError("these pk.simulate keywords are set by monte_carlo", path="simulate_options",
                         expected=f"none of {_OWN}", got=repr(own))
    from .ked import ClearanceOptions

    ClearanceOptions.of(options.get("clearance_options"))  # bad options: before the runs
    t_end, dt = _positive_time("t_end", t_end), _positive_time("dt", dt)
    if save_every is not None:
        save_every = _positive_time("save_every", save_every)
    bearings = tuple(_bearings(robot))
    if clearance is not None:
        bearings = _replace(bearings, clearance)
    if not bearings:
        raise ModelError("the robot declares no bearing with clearance: nothing to sample",
                         file=getattr(robot, "file", None), path="clearance",
                         expected="a clearance on an R, U or composite-S joint axis",
                         got="no clearance", hint="see docs/robot_file.md, Joint clearance")
    sampled = [b.key for b in bearings if is_stochastic(b)]
    if not sampled:
        warnings.warn(PkmKedWarning(
            "no bearing has a statistical clearance ({mean, std, truncation}) in the robot file "
            "or in clearance=: every sample is the same run"), stacklevel=2)
    traj = load_trajectory(trajectory, robot)
    task = RobotTask(robot, traj, t_end, dt, save_every, bearings, tuple(sorted(options.items())))
    _check_picklable(task, workers, scheduler)
    res = run_samples(task, int(n_samples), seed, workers=workers, scheduler=scheduler,
                      progress=progress)
    _say_once([r.pop(WARNINGS) for r in res])
    if "envelopes" not in outputs:
        res = [{k: v for k, v in r.items() if not k.endswith("_max_abs")} for r in res]
    ds = assemble(res, task.time, seed, variables=task.variables, coords=task.coords,
                  keep_series="series" in outputs, statistics="statistics" in outputs,
                  percentiles=percentiles)
    ds.attrs = _attrs(robot, traj, task, seed, int(n_samples), sampled, options)
    return ds


def _say_once(said: list) -> None:
    """Each distinct warning of the samples' runs once, with the samples that gave it."""
    where: dict = {}
    for i, messages in enumerate(said):
        for key in messages:  # (category, message)
            where.setdefault(key, []).append(i)
    for (category, m), samples in where.items():
        which = f"sample {samples[0]}" + (f" and {len(samples) - 1} more" if len(samples) > 1
                                           else "")
        warnings.warn(f"{which}: {m}", category, stacklevel=3)


def _replace(bearings: tuple, clearance) -> tuple:
    """``bearings`` with the radial / axial descriptions of ``clearance`` (see monte_carlo)."""
    from dataclasses import replace

    from pydantic import ValidationError

    from ..topology.schema_clearance import BearingSpec

    if not isinstance(clearance, Mapping):
        raise ModelError("clearance must map bearing names to their clearances", path="clearance",
                         expected='{"limb.joint.axis": {"radial": ..., "axial": ...}}',
                         got=type(clearance).__name__)
    names = [b.key for b in bearings]
    unknown = [k for k in clearance if k not in names]
    if unknown:
        raise ModelError(f"unknown bearing {unknown[0]!r}", path="clearance",
                         expected="one of " + ", ".join(names), got=repr(unknown[0]))
    out = []
    for b in bearings:
        new = clearance.get(b.key)
        if new is None:
            out.append(b)
            continue
        bad = [k for k in (new if isinstance(new, Mapping) else [None]) if k not in ("radial", "axial")]
        if bad:
            raise ModelError(f"unknown key {bad[0]!r}",
                             path=f"clearance.{b.key}", expected="radial and/or axial",
                             got=repr(new))
        try:
            spec = BearingSpec.model_validate({**b.spec.model_dump(), **new})
        except ValidationError as err:
            e = err.errors(include_url=False)[0]
            ctx = e.get("ctx") or {}
            loc = ".".join(str(x) for x in e["loc"])
            raise ModelError(str(ctx.get("message", e["msg"])),
                             path=f"clearance.{b.key}" + (f".{loc}" if loc else ""),
                             expected=str(ctx.get("expected", "")) or None,
                             got=str(ctx.get("got", "")) or repr(new)) from None
        out.append(replace(b, spec=spec))
    return tuple(out)


def _check_picklable(task, workers, scheduler) -> None:
    """Local worker processes receive the task by pickle: say so before starting them."""
    if scheduler is not None or int(workers) <= 1:
        return  # dask uses cloudpickle (lambdas pass); one worker runs in this process
    import pickle

    try:
        pickle.dumps(task)
    except Exception as err:  # noqa: BLE001 - any pickling failure
        raise SolverError(f"the robot or trajectory cannot be sent to worker processes "
                          f"({type(err).__name__}: {err}); use workers=1, or a dask scheduler "
                          "(cloudpickle), or a trajectory defined at module level") from None


def _attrs(robot, traj, task, seed, n, sampled, options) -> dict:
    import json

    from .. import __version__
    from ..results.cf import dataset_attrs

    return dataset_attrs(
        f"pkm_ked Monte Carlo over the joint clearances: {robot.name}",
        source=f"pkm_ked {__version__} (kineto-elastodynamics with joint clearance)",
        robot_name=robot.name, robot_file=robot.text or "", robot_path=robot.file or "",
        trajectory=str(getattr(traj, "name", type(traj).__name__)), seed=int(seed), n_samples=n,
        t_end_s=float(task.t_end), dt_s=float(task.dt),
        save_every_s=float(task.save_every or task.dt),
        sampled_bearings=",".join(sampled), n_bearings=len(task.bearings),
        simulate_options=json.dumps({k: repr(v) for k, v in options.items()}),
        sampling="Eq. (28) truncated normals of the robot file; sample i, bearing k: streams "
                 "SeedSequence(seed, spawn_key=(i, k, 0 radial | 1 axial))")
