"""Checks of values handed to the public API, so that a wrong Python type (a string wrench,
complex numbers, ``gravity="yes"``, ``pose=None``, a dict where a Pose is expected) raises
the library's typed errors naming the argument, never a raw TypeError or ValueError."""

from __future__ import annotations

import numbers

import numpy as np

from .errors import ModelError, SolverError
from .units import MAX_MAGNITUDE

__all__ = ["real_vector", "real_number", "require_pose", "coords_mapping"]


def _describe(value) -> str:
    text = repr(value)
    return f"{type(value).__name__} {text if len(text) <= 60 else text[:57] + '...'}"


def real_vector(value, n: int, what: str, meaning: str, *, error=SolverError) -> np.ndarray:
    """``value`` as a float array (n,) of finite real numbers of magnitude at most
    :data:`pkm_ked.units.MAX_MAGNITUDE`, else ``error`` saying ``what`` should be."""
    bad = error(f"{what} must be {n} finite real numbers ({meaning}); got {_describe(value)}")
    if isinstance(value, (str, bytes, dict)) or value is None or isinstance(value, bool):
        raise bad
    try:
        raw = np.asarray(value)
    except Exception:  # noqa: BLE001 - ragged nesting and the like
        raise bad from None
    if raw.dtype.kind not in "biuf" or raw.dtype.kind == "b":
        raise bad
    arr = raw.astype(float).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise bad
    if np.any(np.abs(arr) > MAX_MAGNITUDE):
        raise error(f"{what} value {float(np.max(np.abs(arr))):g} is out of range ({meaning}); "
                    f"at most {MAX_MAGNITUDE:g} in magnitude")
    return arr


def real_number(value, what: str, *, error=ModelError) -> float:
    """``value`` as a float: a real number (not bool, complex, string or None)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iuf":
            return float(value)
        raise error(f"{what} must be a real number; got {_describe(value)}")
    return float(value)


def require_pose(pose, what: str = "pose") -> None:
    """``pose`` must be a solved :class:`pkm_ked.model.pose.Pose`."""
    from .model.pose import Pose

    if not isinstance(pose, Pose):
        raise SolverError(f"{what} must be a Pose (robot.pose(theta=...) or pk.solve_pose(robot, coords)); "
                          f"got {_describe(pose)}")


def coords_mapping(coords, what: str = "coords") -> dict:
    """``coords`` (None or a mapping name -> real number) as a dict of floats."""
    from collections.abc import Mapping

    if coords is None:
        return {}
    if not isinstance(coords, Mapping):
        raise ModelError(f"{what} must be a mapping of coordinate names to values (SI), e.g. "
                         f"{{'theta': 0.1}}; got {_describe(coords)}", path=what)
    return {k: real_number(v, f"{what}[{k!r}]") for k, v in coords.items()}
