"""The reduced (Craig-Bampton) model for modal sweeps and its error against the full model.

Each limb is reduced onto its six platform-interface dof (in its own frame, at the closing
joint) plus its ``cb_modes`` lowest fixed-interface modes (:mod:`.batch_limbs`; computed
once for a pose-invariant limb). The platform (rigid, six dof at the reference point)
couples the limbs' interfaces; the reduced model has 6 + sum of the limbs' kept modes dof.
Keeping every fixed-interface mode gives the full model exactly.

:func:`reduced_frequency_error` compares the two at given poses; the Sprint Z3's working
plane (p_z = 875 mm, theta 0..40 deg, psi 0..360 deg) is the reference case.
"""

from __future__ import annotations

import numpy as np

from .core import make_plan, solve_chunk

__all__ = ["reduced_frequency_error", "ReducedError", "working_plane"]


class ReducedError(dict):
    """``max`` (worst relative error over poses and modes), ``per_mode`` (n,) worst per
    mode, ``errors`` (N, n) all, ``full`` and ``reduced`` (N, n) frequencies (Hz),
    ``cb_modes``, ``n_reduced_dof``."""

    def __getattr__(self, k):
        try:
            return self[k]
        except KeyError:
            raise AttributeError(k) from None


def working_plane(robot, n_theta: int = 5, n_psi: int = 7, p_z: float = 0.875,
                  theta_max_deg: float = 40.0):
    """Independent coordinates (N, 3) of a coarse grid over the Sprint Z3's working plane."""
    from . import grid_poses

    _, _, ind = grid_poses(robot, {"theta": np.radians(np.linspace(0.0, theta_max_deg, n_theta)),
                                   "psi": np.radians(np.linspace(0.0, 360.0, n_psi))}, {"p_z": p_z})
    return ind


def reduced_frequency_error(robot, ind: np.ndarray, cb_modes: int, n: int = 6) -> ReducedError:
    """Relative error |f_reduced - f_full| / f_full of the ``n`` lowest frequencies of the
    Craig-Bampton model with ``cb_modes`` fixed-interface modes per limb, at the poses
    ``ind`` (N, n_ind) (unreachable or singular poses left out)."""
    full = solve_chunk(make_plan(robot, ("frequencies",), n, modal="full"), ind)
    plan_r = make_plan(robot, ("frequencies",), n, modal="reduced", cb_modes=cb_modes)
    red = solve_chunk(plan_r, ind)
    ok = (full["status"] == 0) & (red["status"] == 0)
    f_full, f_red = full["frequencies"][ok], red["frequencies"][ok]
    err = np.abs(f_red - f_full) / f_full
    n_red = 6 + sum(min(cb_modes, lp.condensed.omega2.size if lp.condensed is not None else cb_modes)
                    for lp in plan_r.limbs)
    return ReducedError(max=float(np.max(err)) if err.size else float("nan"),
                        per_mode=np.max(err, axis=0) if err.size else np.full(n, np.nan),
                        errors=err, full=f_full, reduced=f_red, cb_modes=int(cb_modes),
                        n_reduced_dof=int(n_red))
