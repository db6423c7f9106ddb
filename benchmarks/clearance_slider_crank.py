"""The slider-crank clearance benchmark: pkm_ked's integrators against Exudyn, one run.

Same mechanism (mechanisms/slider_crank_flores2004.yaml, c = 0.5 mm, mu = 0), same contact law
and K, same simulated time (one crank revolution from top dead centre). Exudyn runs at fixed
steps (its trapezoidal rule, index-2 DAE; its recommended-step reduction aborts at the first
impact); a step is one output sample of a fixed-step run, one accepted step of an adaptive one.
Two comparisons are printed:

* the same step: pkm_ked's implicit trapezoidal rule at Exudyn's fixed steps (``h_fixed``),
  steps per second of each and their ratio;
* the same accuracy: pkm_ked's adaptive implicit method (rtol 1e-7) against Exudyn at 0.5 µs
  (the step of the transient-window test), steps per second and wall-time ratios.

Every row also prints the statistics of the first quarter revolution (peak |a|, peak contact
force, RMS a, contact fraction, impacts) and their differences to Exudyn at 0.5 µs, so that
speed is compared at a stated agreement. Wall times are the best of three runs of each row
after one warm-up run; the one-time cost of importing (and loading the compiled kernels) is
printed apart. ``PKM_KED_JIT=0`` measures the pure-Python path.

Run: ``python benchmarks/clearance_slider_crank.py``.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

_t_import = time.perf_counter()
from pkm_ked.clearance import jit, load_slider_crank, simulate, window_stats  # noqa: E402

IMPORT_WALL = time.perf_counter() - _t_import
REPEATS = 3
KEYS = ("peak_acceleration", "peak_contact_force", "rms_acceleration", "contact_fraction")


def _best(run):
    """(best wall time of REPEATS runs after a warm-up, the last run's result)."""
    out = run()
    best = math.inf
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        out = run()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _fmt(w, ref) -> str:
    s = (f"peak a {w.peak_acceleration:.5g} m/s^2, peak F {w.peak_contact_force:.5g} N, "
         f"RMS a {w.rms_acceleration:.5g} m/s^2, contact {w.contact_fraction:.4f}, "
         f"impacts {w.impacts}")
    if ref is not None:
        s += " | vs Exudyn 0.5 us: " + ", ".join(
            f"{(getattr(w, k) - getattr(ref, k)) / getattr(ref, k):+.2%}" for k in KEYS)
    return s


def main() -> int:
    m = load_slider_crank(ROOT / "mechanisms" / "slider_crank_flores2004.yaml")
    T = 2 * math.pi / m.omega
    rows = {}

    def ours(name, **kw):
        wall, tr = _best(lambda: simulate(m, T, **kw))
        w = window_stats(tr.t, tr.outputs[:, 0], tr.outputs[:, 1], tr.outputs[:, 2], 0, T / 4)
        rows[name] = (tr.stats.steps, tr.stats.rejected, wall, w)

    for h in (1e-6, 5e-7):
        ours(f"pkm_ked implicit fixed h={h:g}", h_fixed=h)
    for rtol in (1e-6, 1e-7):
        ours(f"pkm_ked implicit rtol={rtol:g}", rtol=rtol)
    ours("pkm_ked explicit rtol=1e-09", method="explicit", rtol=1e-9)
    try:
        from exudyn_slider_crank import run_exudyn
    except ImportError:  # pragma: no cover
        run_exudyn = None
    if run_exudyn is not None:
        for h in (1e-6, 5e-7):
            wall, (t, a, f, d) = _best(lambda: run_exudyn(m, T, h))
            rows[f"Exudyn trapezoidal h={h:g}"] = (len(t) - 1, 0, wall,
                                                   window_stats(t, a, f, d, 0, T / 4))
    ref = rows.get("Exudyn trapezoidal h=5e-07", (None,) * 4)[3]
    print(f"one revolution ({T * 1e3:.3f} ms) of the Flores slider-crank, c = 0.5 mm, mu = 0; "
          f"compiled kernels: {'yes (numba)' if jit.ENABLED else 'no (pure Python)'}; import "
          f"of pkm_ked.clearance {IMPORT_WALL:.2f} s (once per process)")
    for name, (steps, rej, wall, w) in rows.items():
        print(f"{name:34s} steps {steps:7d} rejected {rej:5d} wall {wall:7.3f} s "
              f"-> {steps / wall:9.0f} steps/s, {T / wall * 1e3:7.2f} ms simulated per s")
        print(f"{'':34s} first quarter: {_fmt(w, ref)}")

    def rate(name):
        steps, _, wall, _ = rows[name]
        return steps / wall

    if run_exudyn is not None:
        for h in (1e-6, 5e-7):
            print(f"same step h={h:g}: steps/s ratio pkm_ked / Exudyn "
                  f"{rate(f'pkm_ked implicit fixed h={h:g}') / rate(f'Exudyn trapezoidal h={h:g}'):.2f}")
        a, e = "pkm_ked implicit rtol=1e-07", "Exudyn trapezoidal h=5e-07"
        print(f"same accuracy (adaptive rtol 1e-7 vs Exudyn h=5e-7): steps/s ratio pkm_ked / "
              f"Exudyn {rate(a) / rate(e):.2f}; wall ratio Exudyn / pkm_ked "
              f"{rows[e][2] / rows[a][2]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
