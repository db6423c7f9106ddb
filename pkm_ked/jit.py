"""The project's one switch for compiled kernels (numba), with a plain-Python fallback.

Every compiled kernel of the package (the loop closure, the platform solve, the modal
stepping, the clearance integrator) is decorated through this module. When the environment
variable ``PKM_KED_JIT`` is ``0`` (read at import) the decorators return the function
unchanged, so the same source runs as plain Python: slow, but the reference for the compiled
code and a way to debug it with ordinary tools.
"""

from __future__ import annotations

import os

__all__ = ["ENABLED", "jit", "njit"]

try:
    if os.environ.get("PKM_KED_JIT", "1") == "0":
        raise ImportError("disabled by PKM_KED_JIT=0")
    import numba as _numba
except ImportError:
    _numba = None

#: True when kernels are compiled
ENABLED = _numba is not None


def jit(signature: str):
    """Compile ahead of the first call for ``signature`` (a numba signature string), cached on
    disk, numpy's error model (a division by zero gives inf, not an exception)."""
    if _numba is None:
        return lambda f: f
    return _numba.njit(signature, cache=True, error_model="numpy")


def njit(**options):
    """Compile lazily for the argument types of each call (numba ``njit(**options)``)."""
    if _numba is None:
        return lambda f: f
    return _numba.njit(**options)
