"""KED speed: the integrator on constant M, C, K vs Exudyn, and the full Eq. (38) run.

    .venv/bin/python benchmarks/ked.py [--steps 100000] [--exudyn-steps 20000] [--t-end 400]

1. Steps per second on the polishing robot's constrained M, C, K (Table III Rayleigh damping)
   under a constant load from rest, dt = 1 ms: the library's fast modal path, its plain
   prefactored step loop (subsampled) and Exudyn's ObjectGenericODE2 (the same matrices, the
   same method: Newmark beta 1/4, gamma 1/2), measured in this run; the ratio is printed.
2. The full 400 s of Eq. (38) (the polishing robot's built-in trajectory) at dt = 1 ms with
   the file's damping, knots by the default tolerance, the serial chain's wrench evaluated
   every ``--load-dt`` (5 ms) and interpolated (6-point Lagrange): wall time, the real-time
   factor (wall and process CPU, with the machine's load average: a shared machine stretches
   the wall time), knots and whether the tolerance was met, the process's peak RSS; then what
   that sampling changes over the first 4 s against the wrench at every step (the wrench
   itself and the motion errors). ``--profile N`` runs it under cProfile and prints the N top
   entries; ``--skip-constant`` skips part 1; ``--t-end 20`` a shorter run.
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla

import pkm_ked as pk
from pkm_ked.dynamics import ModalPropagator, integrate, newmark_parameters

ROBOT = Path(__file__).resolve().parents[1] / "robots" / "polishing_5dof.yaml"
#: the serial chain's wrench sampling of the full run (6-point Lagrange in between)
LOAD_DT = 5e-3


def constant_matrices(n_steps: int, n_exudyn: int, n_plain: int) -> None:
    robot = pk.load_robot(str(ROBOT))
    mats = pk.matrices(robot, robot.pose(x=0.3, y=0.0, z=1.1), damping=(2e-3, 3e-4))
    M, C, K = mats.M[0], mats.C[0], mats.K[0]
    n = M.shape[0]
    F = mats.wrench_map[0] @ np.array([0.0, 0.0, 1000.0, 0.0, 50.0, 0.0])
    dt = 1e-3
    t0 = time.perf_counter()
    w2, Phi = sla.eigh(K, M)
    om = np.sqrt(w2)
    prop = ModalPropagator(om, 2e-3 / (2 * om) + 3e-4 * om / 2, dt, newmark_parameters())
    fm = np.repeat((Phi.T @ F)[:, None], n_steps + 1, axis=1)
    x0 = np.stack([np.zeros(n), np.zeros(n), fm[:, 0]], axis=1)
    q, _, _ = prop.run(x0, fm)
    u = Phi @ q[:, -1]
    fast = n_steps / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    integrate(M, C, K, np.tile(F, (n_plain + 1, 1)), np.arange(n_plain + 1) * dt, None, None,
              newmark_parameters())
    plain = n_plain / (time.perf_counter() - t0)
    print(f"constant M, C, K (n = {n}), dt = 1 ms, Newmark:")
    print(f"  fast modal path   {fast:12.0f} steps/s  ({n_steps} steps, all {n} modes)")
    print(f"  plain step loop   {plain:12.0f} steps/s  ({n_plain} steps)")
    try:
        from pkm_ked.dynamics._exudyn import exudyn_step_response
    except ImportError:  # pragma: no cover
        print("  exudyn not installed")
        return
    t0 = time.perf_counter()
    _, u_exu = exudyn_step_response(M, C, K, F, dt, n_exudyn, "newmark")
    exu = n_exudyn / (time.perf_counter() - t0)
    print(f"  Exudyn GenericODE2 {exu:11.0f} steps/s  ({n_exudyn} steps)")
    print(f"  ratio fast / Exudyn = {fast / exu:.1f}, plain / Exudyn = {plain / exu:.2f}")
    same = min(n_exudyn, n_steps)
    print(f"  agreement at step {same}: "
          f"{np.max(np.abs(u_exu[same] - Phi @ q[:, same - 1])) / np.abs(u).max():.2e} (relative)")


def full_run(t_end: float, load_dt: float, profile: int) -> None:
    import xarray as xr

    from pkm_ked.trajectory import builtin

    xr.Dataset({"a": ("t", np.zeros(3))}, coords={"t": np.arange(3.0)})  # import-time work
    robot = pk.load_robot(str(ROBOT))
    traj = builtin("polishing-eq38")
    pk.simulate(robot, traj, 0.1, 1e-3, save_every=0.01, load_dt=load_dt)  # lazy imports, caches
    prof = None
    if profile:
        import cProfile

        prof = cProfile.Profile()
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t0, c0 = time.perf_counter(), time.process_time()
    if prof is not None:
        prof.enable()
    ds = pk.simulate(robot, traj, t_end, 1e-3, save_every=0.01, load_dt=load_dt)
    if prof is not None:
        prof.disable()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"Eq. (38), {t_end:g} s at dt = 1 ms ({int(round(t_end / 1e-3))} steps), serial "
          f"wrench every {load_dt * 1e3:g} ms{' (under cProfile)' if prof else ''}: wall {wall:.2f} s, "
          f"{t_end / wall:.1f}x real time (process CPU {cpu:.2f} s, {t_end / cpu:.1f}x; the "
          f"machine's load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores); knots "
          f"{ds.attrs['n_knots']} (tol {ds.attrs['knot_tol']}, met: {bool(ds.attrs['knot_tol_met'])}, "
          f"largest change {ds.attrs['knot_change_max']:.4g}); peak RSS of the process {rss:.0f} MB "
          f"({rss0:.0f} MB before the run)")
    if prof is not None:
        import pstats

        pstats.Stats(prof).sort_stats("cumulative").print_stats(profile)
    tr, rot = ds.platform_translation.values, ds.platform_rotation.values
    for i, c in enumerate("xyz"):
        print(f"  {c}: translation {tr[:, i].min() * 1e3:+.5f}..{tr[:, i].max() * 1e3:+.5f} mm, "
              f"rotation {rot[:, i].min():+.3e}..{rot[:, i].max():+.3e} rad")
    # what sampling the serial wrench costs in accuracy: 4 s saved at every step, the wrench
    # evaluated at every step vs every load_dt (interpolated)
    short = [pk.simulate(robot, traj, 4.0, 1e-3, load_dt=h, outputs=("platform", "wrench"))
             for h in (None, load_dt)]
    for name in ("wrench_force", "wrench_moment", "platform_translation", "platform_rotation"):
        a, b = (d[name].values for d in short)
        print(f"  {name}: serial wrench every {load_dt * 1e3:g} ms vs every step (first 4 s, "
              f"every step): max difference {np.abs(a - b).max():.2e} "
              f"({np.abs(a - b).max() / np.ptp(a, axis=0).max():.1e} of its range)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--exudyn-steps", type=int, default=20_000)
    ap.add_argument("--plain-steps", type=int, default=5_000)
    ap.add_argument("--t-end", type=float, default=400.0)
    ap.add_argument("--load-dt", type=float, default=LOAD_DT)
    ap.add_argument("--profile", type=int, default=0, metavar="N",
                    help="run the full run under cProfile and print its N top entries (cumulative)")
    ap.add_argument("--skip-constant", action="store_true", help="only the full run")
    a = ap.parse_args()
    if not a.skip_constant:
        constant_matrices(a.steps, a.exudyn_steps, a.plain_steps)
    if a.t_end > 0:
        full_run(a.t_end, a.load_dt, a.profile)
