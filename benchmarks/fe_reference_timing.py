"""Time the library's static solve against the OpenSees reference on the bundled robots.

Run: ``.venv/bin/python benchmarks/fe_reference_timing.py``. Prints, per robot, the median
wall time of one solve (pose given) of each and their ratio, measured in this one run.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def _median_time(fn, repeat: int = 15) -> float:
    fn()  # warm up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    from fe_reference.opensees_model import solve_reference
    from pkm_ked.solvers.static import solve_static
    from pkm_ked.topology import load_robot

    for name in ("sprint_z3", "polishing_5dof"):
        robot = load_robot(ROOT / "robots" / f"{name}.yaml")
        pose = robot.pose()
        t_lib = _median_time(lambda: solve_static(robot, pose, gravity=True))
        t_fe = _median_time(lambda: solve_reference(robot, pose, gravity=True))
        print(f"{name:16s} library {t_lib * 1e3:8.2f} ms   OpenSees reference {t_fe * 1e3:8.2f} ms"
              f"   ratio {t_fe / t_lib:6.2f}")


if __name__ == "__main__":
    main()
