"""Monte Carlo throughput with 1 and 2 local worker processes, measured in one run.

(a) ``--case robot`` (default): ``pk.monte_carlo`` on the polishing robot along Eq. (38), every
    Table IV clearance a truncated normal (mean Table IV's value, std 20 % of it, truncated to
    [0.5, 1.5] x the mean: Table III's "standard deviation 1" has no unit, so the spread here
    is an assumption of this benchmark, not the paper's); the journals start centred
    (``clearance_options={"initial": "centred"}``): the static start with clearance stops at
    round-off for some samples (sample 0 of seed 1 at t_end 5 ms: "no static equilibrium ...
    force residual 2.5e-06 N of 1.5e+03 N");
(b) ``--case slider-crank``: the slider-crank benchmark with a truncated-normal radial
    clearance (``SliderCrankTask``), the same engine.

Prints samples per second with 1 and 2 workers, their ratio (target >= 1.6 on two cores),
the CPU time per sample (this process and its workers: what the load of other processes
does not change), the cores the run got (CPU time / wall time) and the load average, and
checks that both runs gave the identical dataset. Every sample runs with one BLAS
thread (the engine limits it).

Run: ``python benchmarks/monte_carlo.py [--case robot|slider-crank] [-n SAMPLES]
[--t-end S] [--dt S]``.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "robots" / "polishing_5dof.yaml"
MECH = ROOT / "mechanisms" / "slider_crank_flores2004.yaml"
_FIXED = re.compile(r"radial: ([0-9.]+) mm, axial: ([0-9.]+) mm")


def _normal(mm: float) -> str:
    """A Table IV value (mm) as {mean, std 20 %, truncation [0.5, 1.5] x mean}."""
    return (f"{{mean: {mm} mm, std: {0.2 * mm:.6g} mm, truncation: [{0.5 * mm:.6g} mm, "
            f"{1.5 * mm:.6g} mm]}}")


def stochastic_polishing(path: Path) -> Path:
    """The polishing robot file with every fixed clearance replaced by a truncated normal."""
    text, n = _FIXED.subn(lambda m: f"radial: {_normal(float(m[1]))}, axial: "
                                    f"{_normal(float(m[2]))}", ROBOT.read_text())
    assert n == 7, n  # Table IV: H_i1..H_i5, H_41, H_42
    path.write_text(text)
    shutil.copy(ROBOT.parent / "polishing_serial_chain.urdf", path.parent)  # its serial chain
    return path


def _robot_runner(n, t_end, dt):
    import pkm_ked as pk

    tmp = Path(tempfile.mkdtemp(prefix="pkm_ked_mc_bench_"))
    robot = pk.load_robot(stochastic_polishing(tmp / "polishing_stochastic.yaml"))

    def run(workers, n=n):
        return pk.monte_carlo(robot, "polishing-eq38", n, 1, t_end=t_end, dt=dt,
                              workers=workers,
                              simulate_options={"clearance_options": {"initial": "centred"}})
    return run, f"polishing robot, Eq. (38), {t_end:g} s at dt {dt:g} s"


def _crank_runner(n, t_end, dt):
    from pkm_ked.clearance import SliderCrankTask, load_slider_crank, monte_carlo_samples

    T = 2 * math.pi / load_slider_crank(str(MECH)).omega
    t_end = t_end if t_end is not None else T / 4
    task = SliderCrankTask(str(MECH), t_end=t_end, n_out=201, mean=5e-4, std=5e-5,
                           truncation=(4e-4, 6e-4))

    def run(workers, n=n):
        return monte_carlo_samples(task, n, 1, workers=workers)
    return run, f"slider-crank, c ~ N(0.5 mm, 0.05 mm) in [0.4, 0.6] mm, {t_end:g} s"


def _autogroup() -> bool:
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip() == "1"
    except OSError:
        return False


def _cpu() -> float:
    """CPU seconds of this process and its finished children (the worker processes)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=("robot", "slider-crank"), default="robot")
    ap.add_argument("-n", "--samples", type=int, default=None, help="robot: 6; crank: 32")
    ap.add_argument("--t-end", type=float, default=None, help="s (robot: 0.005; crank: T/4)")
    ap.add_argument("--dt", type=float, default=1e-3, help="s, the robot's output step")
    a = ap.parse_args(argv)
    import xarray as xr

    a.samples = a.samples or (6 if a.case == "robot" else 32)
    if a.case == "robot":
        run, what = _robot_runner(a.samples, a.t_end or 0.005, a.dt)
    else:
        run, what = _crank_runner(a.samples, a.t_end, a.dt)
    print(f"Monte Carlo throughput: {what}; {a.samples} samples per run; {os.cpu_count()} "
          f"cores, load average {os.getloadavg()[0]:.1f} (other processes share the cores)")
    run(1, n=1)  # warm-up, untimed: imports, caches and compiled kernels, before the fork
    rates, results = {}, {}
    for workers in (1, 2):
        t0, c0 = time.perf_counter(), _cpu()
        results[workers] = run(workers)
        s, c = time.perf_counter() - t0, _cpu() - c0
        rates[workers] = a.samples / s
        print(f"  {workers} worker{'s' if workers > 1 else ' '}: {s:7.2f} s wall, "
              f"{rates[workers]:.3f} samples/s; CPU {c / a.samples:.3f} s per sample, "
              f"{c / s:.2f} cores used")
    xr.testing.assert_identical(results[1], results[2])
    ratio = rates[2] / rates[1]
    print(f"  ratio 2 workers / 1: {ratio:.2f} (target >= 1.6); datasets identical: yes")
    if _autogroup():
        print("  note: the kernel shares the CPU between sessions (sched_autogroup_enabled = 1):"
              " all processes of this run share one session's part of a loaded machine, so "
              "'cores used' bounds the ratio, whatever the number of workers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
