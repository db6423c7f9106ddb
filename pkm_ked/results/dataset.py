"""Sweep results as an :class:`xarray.Dataset`: build, save (netCDF4 via h5netcdf), load.

The dataset follows the CF-style rules of :mod:`pkm_ked.results.cf` (one pint/UDUNITS-parseable unit
per variable, ``long_name`` everywhere, ``Conventions``). Dimensions: the grid's coordinate
names (in the grid's order), ``axis`` (``"x" "y" "z"``: the components of every 3-vector),
``axis2`` (the stiffness's displacement components), ``joint`` (``"<limb>.<joint>"`` keys)
and ``mode`` (1..n). Variables (those computed):

* ``status`` (grid) int8: 0 ok, 1 unreachable, 2 singular, 3 stroke, 4 joint_limit (CF ``flag_values``
  / ``flag_meanings``, each explained in ``flag_descriptions``, :data:`STATUS_MEANINGS`); the
  other variables are NaN where status is not 0 (unreachable poses: the dependent
  coordinates too);
* ``limit_joint`` (grid) int16: the first joint outside its limits, an index into the
  attribute ``joint_keys`` (-1 none);
* ``condition_number`` (grid): 1 / rcond of the loop-closure Jacobian;
* ``pose_flags`` (grid) int8, CF ``flag_masks`` (:data:`FLAGS`): 1 outside_range (a
  coordinate outside its declared range, swept with ``check_range=False``), 2 near_singular;
* the dependent pose coordinates (e.g. ``p_x``, ``p_y``, ``phi``) found by loop closure;
* ``displacement_translation`` (grid, axis) m and ``displacement_rotation`` (grid, axis) rad:
  the platform reference point under the robot's weights, base frame;
* ``stiffness_ft`` (N/m), ``stiffness_fr`` (N/rad), ``stiffness_mt`` (N), ``stiffness_mr``
  (N*m/rad), each (grid, axis, axis2): the blocks of the 6x6 Cartesian stiffness at the
  reference point, force (f) or moment (m) component ``axis`` per translation (t) or rotation
  (r) component ``axis2``, base frame;
* ``reaction_force_base`` (N) / ``reaction_moment_base`` (N*m) and ``reaction_force_joint`` /
  ``reaction_moment_joint``, each (grid, joint, axis): every joint reaction (the wrench of the
  base-side body on the platform-side body at the joint centre) in the base frame and in the
  joint's spring frame;
* ``frequency`` (grid, mode): the lowest natural frequencies, Hz.

:func:`stacked` puts the pieces back together as the library's 6-vectors and 6x6 matrices
(dx dy dz rx ry rz; Fx Fy Fz Mx My Mz).

Attributes: ``Conventions``, ``title``, ``source``, ``history``, ``robot_name``,
``robot_file`` (the robot file's content, text), ``robot_path``, ``pkm_ked_version``,
``modal_model``, ``method``, ``notes`` — strings and numbers only (netCDF attributes cannot
be dicts or booleans).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .cf import axis_coord, dataset_attrs, variable_attrs

__all__ = ["build_dataset", "save_dataset", "load_dataset", "stacked", "DOF", "COMPONENTS", "STATUS",
           "STATUS_MEANINGS", "FLAGS", "STIFFNESS_BLOCKS"]

DOF = ("dx", "dy", "dz", "rx", "ry", "rz")
COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
#: pose status codes, index = value (the sweep's own list, pkm_ked.solvers.sweep.core.STATUS)
from ..solvers.sweep.core import STATUS  # noqa: E402
#: what each status code means (the dataset's ``status`` attribute ``flag_descriptions``)
STATUS_MEANINGS = {
    "ok": "solved; every output computed",
    "unreachable": "the loops do not close: no output, dependent coordinates NaN",
    "singular": "a singular pose (closure Jacobian rcond below tolerances.singular_rcond) or a "
                "Cartesian stiffness that is not positive definite: no output",
    "stroke": "a telescopic joint outside its stroke (a negative stroke or the rod pulled out): no output",
    "joint_limit": "a joint outside its limits (variable limit_joint names it): no output",
}
#: bits of the ``pose_flags`` variable (CF flag_masks): set on poses that were computed
FLAGS = {"outside_range": 1, "near_singular": 2}
FLAG_MEANINGS = {
    "outside_range": "a coordinate outside its declared range (swept with check_range=False)",
    "near_singular": "closure Jacobian rcond below tolerances.near_singular_rcond: outputs "
                     "computed but sensitive (see condition_number)",
}
#: stiffness block variable -> (row slice, column slice of the 6x6, units, what it maps)
STIFFNESS_BLOCKS = {
    "stiffness_ft": (slice(0, 3), slice(0, 3), "N/m", "force per translation"),
    "stiffness_fr": (slice(0, 3), slice(3, 6), "N/rad", "force per rotation"),
    "stiffness_mt": (slice(3, 6), slice(0, 3), "N", "moment per translation (N*m/m)"),
    "stiffness_mr": (slice(3, 6), slice(3, 6), "N*m/rad", "moment per rotation"),
}
#: 6-vector outputs -> their (first three, last three) variables
_PAIRS = {
    "displacement": ("displacement_translation", "displacement_rotation"),
    "reaction_base": ("reaction_force_base", "reaction_moment_base"),
    "reaction_joint": ("reaction_force_joint", "reaction_moment_joint"),
}


def _kind_units(robot, name: str) -> str:
    ps = robot.pose_spec
    for c in ps.independent:
        if c.name == name:
            return "m" if c.kind == "length" else "rad"
    return "m" if name in ps.position_names else "rad"


def build_dataset(robot, grid: dict, fixed: dict, arrays: dict, *, n_modes: int = 0,
                  attrs: dict | None = None):
    """The Dataset of a sweep. ``grid``: name -> 1-D values (SI) in order; ``fixed``: name ->
    value; ``arrays``: the merged chunk outputs (flat over the grid, C order)."""
    import xarray as xr

    from .. import __version__

    names = list(grid)
    shape = tuple(len(np.atleast_1d(grid[n])) for n in names)
    coords = {}
    for n in names:
        coords[n] = xr.Variable((n,), np.asarray(grid[n], float),
                                attrs=variable_attrs(_kind_units(robot, n), f"pose coordinate {n}"))
    for n, v in fixed.items():
        coords[n] = xr.Variable((), float(v), attrs=variable_attrs(_kind_units(robot, n),
                                                                   f"pose coordinate {n} (fixed)"))
    data = {}
    gdims = tuple(names)
    status = np.asarray(arrays["status"], np.int8).reshape(shape)
    data["status"] = xr.Variable(gdims, status, attrs=variable_attrs(
        None, "pose status", flag_values=np.arange(len(STATUS), dtype=np.int8), flag_meanings=" ".join(STATUS),
        flag_descriptions=json.dumps(STATUS_MEANINGS)))
    keys = [j.key for limb in robot.limbs for j in limb.joints]
    if "limit_joint" in arrays:
        data["limit_joint"] = xr.Variable(gdims, np.asarray(arrays["limit_joint"], np.int16).reshape(shape),
                                          attrs=variable_attrs("1", "first joint outside its limits (index into "
                                                               "joint_keys; -1 none)", joint_keys=json.dumps(keys)))
    if "rcond" in arrays:
        with np.errstate(divide="ignore"):
            cn = 1.0 / np.asarray(arrays["rcond"], float)
        data["condition_number"] = xr.Variable(gdims, cn.reshape(shape), attrs=variable_attrs(
            "1", "condition number of the loop-closure Jacobian (1 / rcond, |J|_F |J^-1|_F; m and rad mixed); "
            "NaN where unreachable"))
    if "flags" in arrays:
        data["pose_flags"] = xr.Variable(gdims, np.asarray(arrays["flags"], np.int8).reshape(shape), attrs=variable_attrs(
            None, "warnings on computed poses", flag_masks=np.array(list(FLAGS.values()), np.int8),
            flag_meanings=" ".join(FLAGS), flag_descriptions=json.dumps(FLAG_MEANINGS)))
    pose_names = robot.pose_spec.names
    dep = [n for n in pose_names if n not in grid and n not in fixed]
    c6 = np.asarray(arrays["coords"], float)
    for n in dep:
        data[n] = xr.Variable(gdims, c6[:, pose_names.index(n)].reshape(shape),
                              attrs=variable_attrs(_kind_units(robot, n), f"pose coordinate {n} (loop closure)"))
    vec = gdims + ("axis",)
    if any(k in arrays for k in ("displacement", "stiffness", "reaction_base")):
        coords["axis"] = axis_coord()
    if "displacement" in arrays:
        u = arrays["displacement"].reshape(shape + (6,))
        what = "platform {} at the reference point under the weights, base frame"
        data["displacement_translation"] = xr.Variable(vec, u[..., :3], attrs=variable_attrs("m", what.format("translation")))
        data["displacement_rotation"] = xr.Variable(vec, u[..., 3:], attrs=variable_attrs("rad", what.format("rotation")))
    if "stiffness" in arrays:
        coords["axis2"] = axis_coord("axis2", "base frame axes of the displacement")
        K = arrays["stiffness"].reshape(shape + (6, 6))
        for var, (rows, cols, units, what) in STIFFNESS_BLOCKS.items():
            data[var] = xr.Variable(vec + ("axis2",), K[..., rows, cols], attrs=variable_attrs(
                units, f"Cartesian stiffness at the reference point, {what}, base frame"))
    if "reaction_base" in arrays:
        keys = [j.key for limb in robot.limbs for j in limb.joints]
        coords["joint"] = xr.Variable(("joint",), keys, attrs=variable_attrs(None, "joint key"))
        nj = len(keys)
        jdims = gdims + ("joint", "axis")
        what = "joint reaction {} (base-side body on platform-side body, at the joint centre), {}"
        for frame, label in (("base", "base frame"), ("joint", "joint's spring frame")):
            W = arrays[f"reaction_{frame}"].reshape(shape + (nj, 6))
            data[f"reaction_force_{frame}"] = xr.Variable(jdims, W[..., :3], attrs=variable_attrs(
                "N", what.format("force", label)))
            data[f"reaction_moment_{frame}"] = xr.Variable(jdims, W[..., 3:], attrs=variable_attrs(
                "N*m", what.format("moment", label)))
    if "frequencies" in arrays:
        n = arrays["frequencies"].shape[-1]
        coords["mode"] = xr.Variable(("mode",), np.arange(1, n + 1), attrs=variable_attrs("1", "mode number"))
        data["frequency"] = xr.Variable(gdims + ("mode",), arrays["frequencies"].reshape(shape + (n,)),
                                        attrs=variable_attrs("Hz", "natural frequency"))
    base_attrs = dataset_attrs(
        f"pkm_ked workspace sweep: {robot.name}", source=f"pkm_ked {__version__} (kineto-elastostatic model)",
        robot_name=robot.name, robot_file=robot.text or "", robot_path=robot.file or "",
        pkm_ked_version=__version__,
        grid=json.dumps({n: [float(np.min(grid[n])), float(np.max(grid[n])), len(np.atleast_1d(grid[n]))]
                         for n in names}),
        fixed=json.dumps({k: float(v) for k, v in fixed.items()}),
        n_ok=int(np.sum(status == 0)), n_unreachable=int(np.sum(status == 1)), n_singular=int(np.sum(status == 2)),
        n_joint_limit=int(np.sum(status == STATUS.index("joint_limit"))))
    if "flags" in arrays:
        fl = np.asarray(arrays["flags"])
        base_attrs.update({f"n_{k}": int(np.sum((fl & b) != 0)) for k, b in FLAGS.items()})
    for k, v in (attrs or {}).items():
        if isinstance(v, bool):
            v = int(v)
        elif isinstance(v, (dict, list, tuple)):
            v = json.dumps(v)
        elif v is None:
            v = ""
        base_attrs[k] = v
    return xr.Dataset(data_vars=data, coords=coords, attrs=base_attrs)


def stacked(ds, name: str) -> np.ndarray:
    """A sweep output as the library's arrays: ``"displacement"`` (grid..., 6), ``"reaction_base"``
    / ``"reaction_joint"`` (grid..., joint, 6), ``"stiffness"`` (grid..., 6, 6)."""
    if name == "stiffness":
        first = ds["stiffness_ft"].values
        K = np.empty(first.shape[:-2] + (6, 6), first.dtype)
        for var, (rows, cols, _, _) in STIFFNESS_BLOCKS.items():
            K[..., rows, cols] = ds[var].values
        return K
    if name not in _PAIRS:
        raise KeyError(f"no stacked output {name!r} (one of {sorted(_PAIRS) + ['stiffness']})")
    a, b = _PAIRS[name]
    return np.concatenate([ds[a].values, ds[b].values], axis=-1)


#: suffix of the character-array variable that stores a string coordinate in the file
_LABEL = "_name"


def save_dataset(ds, path) -> Path:
    """Write ``ds`` as netCDF4 (``engine="h5netcdf"``), atomically (:mod:`pkm_ked.outputs`);
    returns the path.

    Strings follow CF's classic form, which every CF reader knows (the CF checker rejects
    variable-length strings): a string coordinate such as ``joint`` is written as the
    character-array auxiliary coordinate ``joint_name`` (joint, string<n>) of the dimension
    ``joint``; :func:`load_dataset` turns it back into the ``joint`` coordinate."""
    from ..outputs import atomic_output

    path = Path(path)
    labels = [d for d in ds.dims if d in ds.coords and ds[d].dtype.kind in "UO"]
    out = ds.reset_index(labels).rename_vars({d: d + _LABEL for d in labels})
    encoding = {name: {"dtype": "S1"} for name, v in out.variables.items() if v.dtype.kind in "UO"}
    with atomic_output(path) as tmp:
        out.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)
    return path


def load_dataset(path):
    """Read a saved sweep fully into memory (the file is closed afterwards), string
    coordinates restored as indexes (``ds.sel(joint="limb1.S")``)."""
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as f:
        ds = f.load()
    labels = [d for d in ds.dims if d + _LABEL in ds.coords and d not in ds.coords]
    ds = ds.rename_vars({d + _LABEL: d for d in labels})
    for d in labels:
        ds = ds.set_xindex(d)
    return ds
