"""Optional compilation of the clearance kernels with numba, with a pure-Python fallback.

``@jit(signature)`` compiles a function ahead of its first call (:func:`pkm_ked.jit.jit`: numba
``njit`` with the given signature string, cached on disk, the numpy error model so that a
division by zero gives inf instead of an exception) unless the environment variable
``PKM_KED_JIT`` is ``0``; then it returns the function unchanged. Both run the
same source, so results agree (to round-off: tests/test_clearance_jit.py).

The signatures of the problem kernels that :func:`.integrate.integrate` calls from compiled code
(see :class:`.integrate.ContactKernel`) are :data:`RHS`, :data:`PENETRATIONS`, :data:`OUTPUTS`
and :data:`JACOBIAN`: ``t`` (s), the state ``y`` (n,), the onset velocities ``v0`` (m/s, per
contact), the problem's parameter vector ``p`` and the output array written in place.
"""

from __future__ import annotations

import numpy as np

from ..jit import ENABLED, jit

__all__ = ["ENABLED", "jit", "is_compiled", "arguments", "output", "RHS", "PENETRATIONS", "OUTPUTS", "JACOBIAN"]

#: rhs(t, y, v0, p, out): out[:] = y'  (n,)
RHS = "void(float64, float64[::1], float64[::1], float64[::1], float64[::1])"
#: penetrations(t, y, p, delta, delta_dot): per contact, m and m/s, δ > 0 is penetration
PENETRATIONS = "void(float64, float64[::1], float64[::1], float64[::1], float64[::1])"
#: outputs(t, y, v0, p, out): the recorded quantities (k,)
OUTPUTS = RHS
#: jacobian(t, y, v0, p, J): J[i, j] = ∂y'_i/∂y_j  (n, n)
JACOBIAN = "void(float64, float64[::1], float64[::1], float64[::1], float64[:, ::1])"

if ENABLED:
    from numba.core.registry import CPUDispatcher as _Dispatcher
else:
    _Dispatcher = ()


def is_compiled(f) -> bool:
    """Whether ``f`` is a numba-compiled function (callable from compiled code)."""
    return ENABLED and isinstance(f, _Dispatcher)


def arguments(*arrays):
    """A problem method's array arguments for its kernel: contiguous float64 arrays for the
    compiled kernel, lists of floats for the Python one (element access on a list gives Python
    floats, several times faster to compute with than numpy scalars). Kernels written for both
    read and write their arrays by index only."""
    if ENABLED:
        return [np.ascontiguousarray(a, dtype=float) for a in arrays]
    return [a.tolist() if type(a) is np.ndarray else np.asarray(a, dtype=float).tolist()
            for a in arrays]


def output(n: int):
    """An output buffer of length n for a kernel called through :func:`arguments`."""
    return np.empty(n) if ENABLED else [0.0] * n
