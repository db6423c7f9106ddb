"""The compiled path of the clearance integrator (pkm_ked.clearance.jit, numba) against the
pure-Python one, the fixed-step mode and the optional Jacobian hooks.

Expected numbers: the compiled kernels run the same source as the Python path, so the runs must
take the same steps and agree to round-off (measured over one revolution of the slider-crank:
the largest state difference 7e-18 rad/s, from the linear algebra of numba vs numpy); a fixed
step h gives round(t/h) steps on the grid k h; a Jacobian supplied by the problem replaces the
n + 1 right-hand-side evaluations of each finite-difference Jacobian.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from clearance_helpers import FreeJournal  # noqa: E402
from peers import require  # noqa: E402

from pkm_ked.clearance import Bearing, integrate, jit, load_slider_crank, simulate  # noqa: E402
from pkm_ked.clearance.integrate import ContactKernel  # noqa: E402
from pkm_ked.clearance.slider_crank import _rhs as slider_crank_rhs  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MECH = ROOT / "mechanisms" / "slider_crank_flores2004.yaml"


class MethodsOnly:
    """A problem seen through the ContactProblem methods alone (its kernel hidden)."""

    def __init__(self, problem):
        self._p = problem

    def __getattr__(self, name):
        if name == "kernel":
            raise AttributeError(name)
        return getattr(self._p, name)


def _quarter(mu=0.0):
    m = load_slider_crank(MECH, friction=mu)
    return m, 0.25 * 2 * math.pi / m.omega


def _require_compiled():
    require("numba")
    if not jit.ENABLED:
        pytest.skip("compiled kernels disabled by PKM_KED_JIT=0")


def _same_run(a, b):
    assert a.stats.as_dict() == b.stats.as_dict()
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_allclose(a.y, b.y, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(a.outputs, b.outputs, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("mu", [0.0, 0.03])
def test_kernel_and_methods_take_the_same_steps(mu):
    """The kernel path (compiled when numba is) and the generic path on the problem's methods
    are one algorithm: same steps, same states to round-off, friction included."""
    m, tq = _quarter(mu)
    a = simulate(m, tq, rtol=1e-7)
    b = integrate(MethodsOnly(m), m.initial_state(), 0.0, tq, rtol=1e-7,
                  h_max=2 * math.pi / m.omega / 2000)
    assert a.stats.impacts[0] > 0
    _same_run(a, b)


def test_pure_python_fallback_matches_compiled(tmp_path):
    """Without numba (PKM_KED_JIT=0 in a fresh process) the same source runs in Python and gives
    the compiled run's steps and states."""
    _require_compiled()
    m, tq = _quarter()
    ours = simulate(m, tq, rtol=1e-7)
    out = tmp_path / "run.npz"
    code = (
        "import math, sys, numpy as np\n"
        "from pkm_ked.clearance import jit, load_slider_crank, simulate\n"
        "assert not jit.ENABLED\n"
        f"m = load_slider_crank({str(MECH)!r})\n"
        f"tr = simulate(m, {tq!r}, rtol=1e-7)\n"
        f"np.savez({str(out)!r}, t=tr.t, y=tr.y, outputs=tr.outputs, steps=tr.stats.steps,\n"
        "         rejected=tr.stats.rejected, newton=tr.stats.newton_iterations)\n")
    env = dict(os.environ, PKM_KED_JIT="0", PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1")
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=str(ROOT))
    ref = np.load(out)
    assert (int(ref["steps"]), int(ref["rejected"]), int(ref["newton"])) == (
        ours.stats.steps, ours.stats.rejected, ours.stats.newton_iterations)
    np.testing.assert_array_equal(ours.t, ref["t"])
    np.testing.assert_allclose(ours.y, ref["y"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ours.outputs, ref["outputs"], rtol=1e-9, atol=1e-9)


def test_fixed_step_grid_and_agreement():
    """h_fixed: round(t/h) steps exactly on the grid, nothing rejected, the same impacts as the
    adaptive run and its transient statistics within the transient test's 1 %."""
    from pkm_ked.clearance import window_stats

    m, tq = _quarter()
    h = 5e-7
    fx = simulate(m, tq, h_fixed=h)
    n = round(tq / h)
    assert fx.stats.steps == n and fx.stats.rejected == 0
    np.testing.assert_allclose(fx.t, np.arange(n + 1) * h, rtol=0, atol=1e-15)
    ad = simulate(m, tq, rtol=1e-7)
    a = window_stats(fx.t, *fx.outputs[:, :3].T, 0, tq)
    b = window_stats(ad.t, *ad.outputs[:, :3].T, 0, tq)
    assert a.impacts == b.impacts == fx.stats.impacts[0] == 8
    for k in ("peak_acceleration", "peak_contact_force", "rms_acceleration", "contact_fraction"):
        assert abs(getattr(a, k) - getattr(b, k)) <= 0.01 * abs(getattr(b, k)), k
    # the same in the generic path
    g = integrate(MethodsOnly(m), m.initial_state(), 0.0, tq, h_fixed=h)
    _same_run(fx, g)


@pytest.mark.parametrize("kw", [dict(h_fixed=0.0), dict(h_fixed=-1e-6),
                                dict(h_fixed=1e-6, method="explicit")])
def test_fixed_step_rejects_bad_input(kw):
    m, tq = _quarter()
    with pytest.raises(ValueError, match="h_fixed"):
        simulate(m, tq, **kw)


class JournalWithJacobian(FreeJournal):
    """FreeJournal with ∂y'/∂y supplied by the problem (central differences of its rhs)."""

    calls = 0

    def jacobian(self, t, y, v0):
        JournalWithJacobian.calls += 1
        J = np.empty((4, 4))
        for j in range(4):
            e = np.zeros(4)
            e[j] = 1e-6 * max(abs(y[j]), self.atol[j] * 1e3)
            J[:, j] = (self.rhs(t, y + e, v0) - self.rhs(t, y - e, v0)) / (2 * e[j])
        return J


def test_problem_jacobian_method_replaces_finite_differences():
    JournalWithJacobian.calls = 0
    b = Bearing(0.010, 0.0095, restitution=0.9)
    y0 = [b.radial_clearance - 1e-6, 0.0, 1.0, 0.0]
    runs = [integrate(cls(b, 0.2), y0, 0.0, 2e-4, rtol=1e-9, h_max=1e-6)
            for cls in (FreeJournal, JournalWithJacobian)]
    fd, an = runs
    assert JournalWithJacobian.calls == an.stats.jacobians > 0
    # the same rebound (the single-impact test's quantity) to the integration tolerance
    assert abs(an.y[-1, 2] - fd.y[-1, 2]) < 1e-6
    assert an.stats.impacts[0] == fd.stats.impacts[0] == 1


@jit.jit(jit.JACOBIAN)
def _slider_crank_jacobian(t, y, v0, p, J):
    """∂y'/∂y of the slider-crank kernel by central differences (a test of the hook)."""
    n = y.size
    fp, fm = np.empty(n), np.empty(n)
    for j in range(n):
        e = 1e-7 * max(abs(y[j]), 1e-3)
        yp, ym = y.copy(), y.copy()
        yp[j] += e
        ym[j] -= e
        slider_crank_rhs(t, yp, v0, p, fp)
        slider_crank_rhs(t, ym, v0, p, fm)
        J[:, j] = (fp - fm) / (2 * e)


class SliderCrankWithJacobian:
    def __init__(self, m):
        self._m = m

    def __getattr__(self, name):
        return getattr(self._m, name)

    @property
    def kernel(self):
        return self._m.kernel._replace(jacobian=_slider_crank_jacobian)


def test_kernel_jacobian_replaces_finite_differences():
    _require_compiled()  # the kernel (and so its Jacobian) is used only when compiled
    m, tq = _quarter()
    fd = simulate(m, tq, rtol=1e-7)
    an = integrate(SliderCrankWithJacobian(m), m.initial_state(), 0.0, tq, rtol=1e-7,
                   h_max=2 * math.pi / m.omega / 2000)
    assert isinstance(m.kernel, ContactKernel)
    assert an.stats.impacts[0] == fd.stats.impacts[0] == 8
    # no finite-difference evaluations: the rhs count falls by (n + 1) per Jacobian
    assert an.stats.rhs_evaluations < fd.stats.rhs_evaluations
    assert abs(an.outputs[:, 1].max() - fd.outputs[:, 1].max()) < 1e-3 * fd.outputs[:, 1].max()
