"""0.2 s of the polishing robot on Eq. (38) with every Table IV clearance active (issue target:
<= 10 s wall on this machine), the step-size statistics, and the ratio to the clearance-free
KED run (the linear path) in the same run.

Run: ``python benchmarks/clearance_polishing.py [t_end_s] [method]`` (defaults 0.2, implicit).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pkm_ked as pk  # noqa: E402


def main() -> int:
    t_end = float(sys.argv[1]) if len(sys.argv) > 1 else 0.2
    method = sys.argv[2] if len(sys.argv) > 2 else "implicit"
    robot = pk.load_robot(ROOT / "robots" / "polishing_5dof.yaml")
    traj = pk.trajectory.load("polishing-eq38", robot)
    t0 = time.perf_counter()
    lin = pk.simulate(robot, traj, t_end, 1e-3)
    w_lin = time.perf_counter() - t0
    t0 = time.perf_counter()
    ds = pk.simulate(robot, traj, t_end, 1e-3, clearance=True,
                     clearance_options={"method": method})
    w_cl = time.perf_counter() - t0
    a = ds.attrs
    print(f"{t_end} s of Eq. (38), dt 1 ms, {ds.sizes['bearing']} bearings (Table IV), "
          f"{method}, rtol {a['rtol']}, {a['interior_modes']} interior modes below "
          f"{a['cutoff_hz']} Hz")
    print(f"wall: clearance-free KED {w_lin:.2f} s, with clearance {w_cl:.2f} s "
          f"(ratio {w_cl / w_lin:.1f}; target <= 10 s: {'met' if w_cl <= 10.0 else 'NOT met'})")
    print(f"steps {a['steps']} (rejected {a['rejected']}: error {a['rejected_error']}, onset "
          f"{a['rejected_onset']}), Newton iterations {a['newton_iterations']}, Jacobians "
          f"{a['jacobians']}, rhs evaluations {a['rhs_evaluations']}")
    print(f"step size: min {a['step_min_s']:.3g} s, mean {a['step_mean_s']:.3g} s, max "
          f"{a['step_max_s']:.3g} s; {a['steps'] / w_cl:.0f} steps/s")
    print(f"impacts {a['impacts']} (radial {int(ds.impacts_radial.sum())}, axial "
          f"{int(ds.impacts_axial.sum())})")
    for name, fr, fa, ir, ia in zip(ds.bearing.values, ds.contact_fraction_radial.values,
                                    ds.contact_fraction_axial.values, ds.impacts_radial.values,
                                    ds.impacts_axial.values):
        print(f"  {name:16s} contact radial {fr:5.3f} axial {fa:5.3f}, impacts {ir} / {ia}")
    d = (ds.platform_translation - lin.platform_translation).values * 1e6
    print("platform translation with clearance minus without (um): mean "
          + ", ".join(f"{c} {d[:, i].mean():.2f}" for i, c in enumerate("xyz"))
          + "; peak-to-peak " + ", ".join(f"{c} {np.ptp(d[:, i]):.2f}" for i, c in enumerate("xyz")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
