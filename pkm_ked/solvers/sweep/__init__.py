"""Workspace sweeps: quasi-static and modal solutions over many poses at once.

``sweep(robot, grid, fixed)`` solves every combination of the grid's coordinate values
(the robot's independent pose coordinates, SI) and returns an :class:`xarray.Dataset`
(:mod:`pkm_ked.results.dataset`). The poses are cut into chunks of whole grid rows; each chunk
is solved on a leading batch axis (:mod:`.core`): vectorized loop closure
(:mod:`.batch_kinematics`), limbs condensed in their own frames onto the platform
interface (:mod:`.batch_limbs`; a pose-invariant limb once per sweep), batched 6x6 solves
for the displacement, reaction maps for every joint, Craig-Bampton frequencies
(:mod:`.reduced`). ``method="loop"`` solves each pose with the single-pose API instead
(:mod:`.loop`), the reference. Chunks run in process, on local processes (``workers``) or
on a dask cluster (``scheduler``) (:mod:`.executors`), with identical results.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ...errors import ModelError, PkmKedWarning
from .core import OUTPUTS, STATUS, SweepPlan, make_plan, solve_chunk
from .executors import run_chunks

__all__ = ["sweep", "sweep_arrays", "grid_poses", "pose_flags", "outside_range", "make_plan", "solve_chunk", "SweepPlan",
           "OUTPUTS", "STATUS", "DEFAULT_CHUNK"]

#: default number of poses per chunk (rounded to whole grid rows)
DEFAULT_CHUNK = 4096


def _check_ranges(robot, grid: dict, fixed: dict) -> None:
    """ModelError naming the first coordinate whose grid or fixed values leave its declared
    range (what :func:`pkm_ked.kinematics.solve_pose` refuses for one pose)."""
    for c in robot.pose_spec.independent:
        for where, vals in (("grid", grid.get(c.name)), ("fixed", fixed.get(c.name))):
            if vals is None:
                continue
            v = np.atleast_1d(np.asarray(vals, float))
            eps = 1e-12 * max(1.0, abs(c.lower), abs(c.upper))
            out = v[(v < c.lower - eps) | (v > c.upper + eps)]
            if out.size:
                unit = "m" if c.kind == "length" else "rad"
                raise ModelError(
                    f"{where} values of {c.name} outside its declared range", path=f"{where}.{c.name}",
                    expected=f"{c.lower:.6g} <= {c.name} <= {c.upper:.6g} {unit}",
                    got=f"{out.size} of {v.size} values outside, e.g. {float(out[0]):.6g} {unit}",
                    hint="sweep outside the declared range with check_range=False (CLI: --no-check-range); "
                         "those poses are then marked outside_range in pose_flags")


def outside_range(robot, ind: np.ndarray) -> np.ndarray:
    """(N,) bool: poses ``ind`` (N, n_ind) with a coordinate outside its declared range."""
    out = np.zeros(ind.shape[0], bool)
    for j, c in enumerate(robot.pose_spec.independent):
        eps = 1e-12 * max(1.0, abs(c.lower), abs(c.upper))
        out |= (ind[:, j] < c.lower - eps) | (ind[:, j] > c.upper + eps)
    return out


def grid_poses(robot, grid: Mapping, fixed: Mapping | None = None, *, check_range: bool = False):
    """(grid dict of 1-D float arrays, fixed dict, ind (N, n_ind)): every combination of the
    grid values (C order, the last name fastest), the other independent coordinates at
    their ``fixed`` values or home. ``check_range``: refuse values outside the declared
    ranges (ModelError)."""
    ps = robot.pose_spec
    valid = [c.name for c in ps.independent]
    fixed = dict(fixed or {})
    grid = {k: _real_values(v, f"grid.{k}") for k, v in grid.items()}
    for name in list(grid) + list(fixed):
        if name not in valid:
            hint = (f"{name} is a dependent coordinate (found by loop closure)" if name in ps.names else None)
            raise ModelError(f"unknown pose coordinate {name!r} for robot {robot.name!r}", path="grid",
                             expected=f"one of the independent coordinates {valid}", got=repr(name), hint=hint)
    for k, v in fixed.items():
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise ModelError(f"fixed value of {k} is not a number", path=f"fixed.{k}",
                             expected="a finite number (SI: m or rad)", got=repr(v)) from None
        if not np.isfinite(fv):
            raise ModelError(f"fixed value of {k} is not a finite number", path=f"fixed.{k}",
                             expected="a finite number (SI: m or rad)", got=repr(v))
    both = set(grid) & set(fixed)
    if both:
        raise ModelError(f"coordinates {sorted(both)} are both on the grid and fixed", path="grid")
    for k, v in grid.items():
        if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v)):
            raise ModelError(f"grid values of {k} must be a non-empty 1-D array of finite numbers",
                             path=f"grid.{k}", got=repr(v))
    if check_range:
        _check_ranges(robot, grid, fixed)
    home = ps.home()
    full_fixed = {c.name: float(fixed.get(c.name, home[c.name])) for c in ps.independent if c.name not in grid}
    names = list(grid)
    mesh = np.meshgrid(*[grid[n] for n in names], indexing="ij") if names else []
    N = int(np.prod([grid[n].size for n in names])) if names else 1
    ind = np.empty((N, len(valid)))
    for j, c in enumerate(ps.independent):
        ind[:, j] = mesh[names.index(c.name)].ravel() if c.name in grid else full_fixed[c.name]
    return grid, full_fixed, ind


def _real_values(v, what: str) -> np.ndarray:
    """Grid values as a 1-D float array; strings, complex numbers, None: a ModelError."""
    try:
        raw = np.atleast_1d(np.asarray(v))
    except Exception:  # noqa: BLE001 - ragged nesting
        raw = np.array([object()])
    if raw.dtype.kind not in "iuf":
        raise ModelError(f"{what} must be real numbers (SI: m, rad)", path=what, got=repr(v)[:80])
    return raw.astype(float)


def sweep_arrays(robot, ind: np.ndarray, *, outputs=("displacement", "reactions", "stiffness", "frequencies"),
                 n_modes: int = 6, method: str = "auto", chunk_size: int = DEFAULT_CHUNK, workers=None,
                 scheduler=None, progress=None, modal: str = "full", cb_modes: int | None = None,
                 plan: SweepPlan | None = None, row: int = 1) -> tuple[dict, SweepPlan]:
    """The flat chunk outputs (see :func:`.core.solve_chunk`) of poses ``ind`` (N, n_ind)."""
    if method not in ("auto", "batched", "loop"):
        raise ModelError(f"unknown sweep method {method!r}", path="method", expected="auto, batched or loop")
    if plan is None:
        plan = make_plan(robot, outputs, n_modes, modal=modal, cb_modes=cb_modes,
                         invariance="auto" if method != "loop" else "never")
    per = max(row, (max(1, int(chunk_size)) // row) * row)
    from .executors import _clamp_workers

    nproc = _clamp_workers(workers) if workers is not None and scheduler is None else 1
    if nproc > 1 and ind.shape[0] > per:
        # balance: a multiple of the workers' number of chunks, of whole rows
        n_ch = -(-ind.shape[0] // per)
        n_ch = -(-n_ch // nproc) * nproc
        per = max(row, -(-(-(-ind.shape[0] // n_ch)) // row) * row)
    chunks = [ind[k:k + per] for k in range(0, ind.shape[0], per)]
    if nproc > 1 and len(chunks) > 1:
        from .executors import run_chunks_shared

        out = run_chunks_shared(plan, chunks, method="loop" if method == "loop" else "batched",
                                workers=nproc, progress=progress)
        return out, plan
    offsets = np.concatenate([[0], np.cumsum([len(c) for c in chunks])])
    out: dict = {}

    def sink(k, res):  # write each chunk into the preallocated outputs and drop it
        for key, val in res.items():
            if key == "message":
                out.setdefault("message", {}).update({int(offsets[k] + i): m for i, m in val.items()})
                continue
            if key not in out:
                out[key] = np.empty((int(offsets[-1]),) + val.shape[1:], dtype=val.dtype)
            out[key][offsets[k]:offsets[k + 1]] = val

    run_chunks(plan, chunks, method="loop" if method == "loop" else "batched",
               workers=workers, scheduler=scheduler, progress=progress, sink=sink)
    out.setdefault("message", {})
    return out, plan


def pose_flags(robot, ind: np.ndarray, arrays: dict) -> np.ndarray:
    """(N,) int8 bits of :data:`pkm_ked.results.dataset.FLAGS` for the poses ``ind``; warns
    (:class:`~pkm_ked.errors.PkmKedWarning`) about near-singular computed poses."""
    from ...results.dataset import FLAGS
    from ...tolerances import tolerances

    flags = np.where(outside_range(robot, ind), FLAGS["outside_range"], 0).astype(np.int8)
    rcond = np.asarray(arrays.get("rcond", np.full(ind.shape[0], np.nan)), float)
    near = (np.asarray(arrays["status"]) == 0) & (rcond < tolerances.near_singular_rcond)
    flags[near] |= FLAGS["near_singular"]
    if near.any():
        import warnings

        warnings.warn(f"{int(near.sum())} of {near.size} poses are near-singular (condition number of "
                      f"the loop-closure Jacobian up to {1.0 / float(rcond[near].min()):.3g}; marked "
                      "near_singular in pose_flags): their outputs are sensitive to the pose",
                      PkmKedWarning, stacklevel=3)
    return flags


def sweep(robot, grid: Mapping, fixed: Mapping | None = None, *,
          outputs=("displacement", "reactions", "stiffness", "frequencies"), n_modes: int = 6,
          method: str = "auto", chunk_size: int = DEFAULT_CHUNK, workers: int | None = None,
          scheduler=None, progress=None, modal: str = "full", cb_modes: int | None = None,
          check_range: bool = True, check_limits: bool = True):
    """Solve ``robot`` at every combination of ``grid`` (name -> values, SI: m, rad) with the
    other independent coordinates at ``fixed`` (or home), returning an xarray.Dataset.

    ``outputs``: any of ``displacement`` (platform, under the robot's weights),
    ``reactions`` (every joint, base and joint frames), ``stiffness`` (6x6 Cartesian),
    ``frequencies`` (the ``n_modes`` lowest). ``method``: ``"auto"``/``"batched"`` (the
    batched path) or ``"loop"`` (single-pose solves, the reference). ``chunk_size``: poses
    per chunk (whole grid rows). ``workers``: local processes; ``scheduler``: a dask
    ``Client`` or ``"tcp://host:port"``. ``progress(done, total)``: called per chunk.
    ``modal``: ``"full"`` (exact) or ``"reduced"`` (Craig-Bampton, ``cb_modes``
    fixed-interface modes per limb). Poses whose loops do not close are marked
    ``unreachable``, singular ones ``singular`` and those with a joint outside its limits
    ``joint_limit`` (``check_limits``; variable ``status``, meanings in its attributes), their
    outputs NaN. ``check_range``: grid or fixed values outside the declared ranges raise
    ModelError; with False they are swept and marked ``outside_range`` in ``pose_flags``.
    Computed poses whose closure Jacobian is near singular (rcond below
    ``tolerances.near_singular_rcond``) are marked ``near_singular`` in ``pose_flags`` and a
    :class:`~pkm_ked.errors.PkmKedWarning` with the worst condition number is issued.
    """
    from ...results.dataset import build_dataset

    grid, full_fixed, ind = grid_poses(robot, grid, fixed, check_range=check_range)
    row = int(list(grid.values())[-1].size) if grid else 1
    plan = make_plan(robot, outputs, n_modes, modal=modal, cb_modes=cb_modes,
                     invariance="auto" if method != "loop" else "never") if method in ("auto", "batched", "loop") else None
    if plan is not None:
        plan.check_limits = bool(check_limits)
    arrays, plan = sweep_arrays(robot, ind, outputs=outputs, n_modes=n_modes, method=method,
                                chunk_size=chunk_size, workers=workers, scheduler=scheduler,
                                progress=progress, modal=modal, cb_modes=cb_modes, row=row, plan=plan)
    arrays["flags"] = pose_flags(robot, ind, arrays)
    modal_txt = ("full (every fixed-interface mode)" if plan.modal == "full"
                 else f"reduced (Craig-Bampton, {plan.cb_modes} fixed-interface modes per limb)")
    attrs = {"method": "loop" if method == "loop" else "batched",
             "modal_model": modal_txt if "frequencies" in plan.outputs else "",
             "notes": "; ".join(plan.notes),
             "executor": ("dask" if scheduler is not None else
                          f"processes ({workers})" if workers and int(workers) > 1 else "in-process")}
    return build_dataset(robot, grid, full_fixed, arrays, n_modes=n_modes, attrs=attrs)

