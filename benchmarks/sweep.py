"""Sweep throughput on this machine, measured in one run.

(a) statics (platform displacement and every joint reaction, Sprint Z3, 10 elements per
    limb): poses per second of the batched sweep, of a loop of single-pose solve_static
    calls, and of the same structure rebuilt and solved per pose in OpenSees (the
    independent model builder of tests/fe_reference/opensees_model.py), with the ratios;
(b) the six lowest natural frequencies: batched reduced (Craig-Bampton) and full models, and
    a loop of single-pose ``modes`` calls;
(c) peak memory (resource.getrusage maxrss of a child process) of a 10^6-pose sweep done in
    chunks (displacement and reactions).

Run: ``python benchmarks/sweep.py [--quick] [--skip-memory] [--workers N]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "robots" / "sprint_z3.yaml"


def _grid(n_theta, n_psi):
    return {"theta": np.radians(np.linspace(0.0, 40.0, n_theta)),
            "psi": np.radians(np.linspace(0.0, 360.0, n_psi))}


def _rate(n, seconds):
    return n / seconds if seconds > 0 else float("inf")


def _opensees():
    spec = importlib.util.spec_from_file_location("opensees_model", ROOT / "tests" / "fe_reference" / "opensees_model.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["opensees_model"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def _memory_child(n: int, chunk: int):
    """Runs in a subprocess: a 10^6-pose sweep; prints the peak RSS (MB) and the time."""
    import resource

    from pkm_ked.solvers.sweep import sweep
    from pkm_ked.topology import load_robot

    robot = load_robot(str(ROBOT))
    side = int(round(np.sqrt(n)))
    t = time.perf_counter()
    ds = sweep(robot, _grid(side, n // side), {"p_z": 0.875}, outputs=("displacement", "reactions"),
               chunk_size=chunk)
    dt = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"MEM {ds.status.size} {peak:.1f} {dt:.2f} {ds.nbytes / 1e6:.1f}")


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller samples")
    ap.add_argument("--skip-memory", action="store_true")
    ap.add_argument("--workers", type=int, default=None,
                    help="local processes for the batched sweeps (default: report 1 and 2)")
    ap.add_argument("--memory-child", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--chunk", type=int, default=8192)
    args = ap.parse_args(argv)
    if args.memory_child:
        _memory_child(args.memory_child, args.chunk)
        return

    from pkm_ked.kinematics import solve_pose
    from pkm_ked.solvers.modal import modes
    from pkm_ked.solvers.static import solve_static
    from pkm_ked.solvers.sweep import sweep
    from pkm_ked.topology import load_robot

    robot = load_robot(str(ROBOT))
    n_el = robot.limbs[0].links[1].n_elements
    print(f"machine: {os.cpu_count()} cores; robot {robot.name}, {n_el} elements per limb")
    q = args.quick
    # (a) statics -----------------------------------------------------------------------
    g = _grid(41, 73) if q else _grid(101, 361)
    n_b = g["theta"].size * g["psi"].size
    sweep(robot, _grid(3, 5), {"p_z": 0.875}, outputs=("displacement", "reactions"))  # warm up
    procs = [args.workers] if args.workers else [1, 2]
    batched_by = {}
    for w in procs:
        t = time.perf_counter()
        ds = sweep(robot, g, {"p_z": 0.875}, outputs=("displacement", "reactions"), chunk_size=args.chunk,
                   workers=w)
        batched_by[w] = _rate(n_b, time.perf_counter() - t)
    best_w = max(batched_by, key=batched_by.get)
    batched = batched_by[best_w]
    # the kinematics alone
    from pkm_ked.solvers.sweep import grid_poses
    from pkm_ked.solvers.sweep.batch_kinematics import solve_batch

    _, _, ind = grid_poses(robot, g, {"p_z": 0.875})
    t = time.perf_counter()
    for k in range(0, ind.shape[0], args.chunk):
        solve_batch(robot, ind[k:k + args.chunk])
    kin = _rate(ind.shape[0], time.perf_counter() - t)
    rng = np.random.default_rng(0)
    n_loop = 30 if q else 100
    sample = ind[rng.choice(ind.shape[0], n_loop, replace=False)]
    names = [c.name for c in robot.pose_spec.independent]
    t = time.perf_counter()
    for row in sample:
        solve_static(robot, solve_pose(robot, dict(zip(names, row))))
    loop = _rate(n_loop, time.perf_counter() - t)
    fe = _opensees()
    fe.import_opensees()
    n_fe = 20 if q else 50
    t = time.perf_counter()
    for row in sample[:n_fe]:
        fe.solve_reference(robot, solve_pose(robot, dict(zip(names, row))))
    ops = _rate(n_fe, time.perf_counter() - t)
    print("\n(a) statics: displacement + all joint reactions (base and joint frames)")
    for w, r in batched_by.items():
        print(f"    batched sweep      {r:12.0f} poses/s  ({n_b} poses, chunks of {args.chunk}, "
              f"{w} process{'es' if w > 1 else ''}; sweep() end to end: plan, solve, Dataset)")
    print(f"      of which kinematics alone {kin:10.0f} poses/s")
    print(f"    loop solve_static  {loop:12.1f} poses/s  ({n_loop} poses, pose solve included)")
    print(f"    OpenSees per pose  {ops:12.1f} poses/s  ({n_fe} poses, model rebuilt and solved)")
    print(f"    ratios ({best_w} process{'es' if best_w > 1 else ''}): batched/loop = {batched / loop:.0f}x, "
          f"batched/OpenSees = {batched / ops:.0f}x")
    # (b) frequencies ---------------------------------------------------------------------
    gr = _grid(21, 37) if q else _grid(41, 73)
    n_r = gr["theta"].size * gr["psi"].size
    red_by = {}
    for w in procs:
        t = time.perf_counter()
        sweep(robot, gr, {"p_z": 0.875}, outputs=("frequencies",), modal="reduced", cb_modes=6,
              chunk_size=args.chunk, workers=w)
        red_by[w] = _rate(n_r, time.perf_counter() - t)
    red = max(red_by.values())
    from pkm_ked.solvers.sweep.reduced import reduced_frequency_error, working_plane

    cb_err = {m: reduced_frequency_error(robot, working_plane(robot, 9, 37), cb_modes=m).max for m in (4, 5, 6)}
    gf = _grid(3, 10) if q else _grid(5, 20)
    n_f = gf["theta"].size * gf["psi"].size
    t = time.perf_counter()
    sweep(robot, gf, {"p_z": 0.875}, outputs=("frequencies",), modal="full")
    full = _rate(n_f, time.perf_counter() - t)
    n_m = 10 if q else 30
    t = time.perf_counter()
    for row in sample[:n_m]:
        modes(robot, solve_pose(robot, dict(zip(names, row))), 6)
    mloop = _rate(n_m, time.perf_counter() - t)
    print("\n(b) six lowest natural frequencies")
    for w, r in red_by.items():
        print(f"    batched reduced (CB, 6 modes/limb) {r:10.0f} poses/s  ({n_r} poses, {w} process{'es' if w > 1 else ''})")
    print("    CB error over the working plane (9 x 37 poses), worst of 6 modes: "
          + ", ".join(f"{m} modes/limb {e:.2e}" for m, e in cb_err.items()))
    print(f"    batched full (all limb modes)      {full:10.1f} poses/s  ({n_f} poses)")
    print(f"    loop of modes()                    {mloop:10.1f} poses/s  ({n_m} poses)")
    print(f"    ratios: reduced/loop = {red / mloop:.0f}x, full/loop = {full / mloop:.1f}x")
    # (c) memory ---------------------------------------------------------------------------
    if not args.skip_memory:
        n = 10**6
        res = subprocess.run([sys.executable, __file__, "--memory-child", str(n), "--chunk", str(args.chunk)],
                             capture_output=True, text=True, cwd=str(ROOT))
        line = [ln for ln in res.stdout.splitlines() if ln.startswith("MEM")]
        if line:
            _, npose, peak, dt, nbytes = line[0].split()
            print(f"\n(c) {int(npose)} poses in chunks of {args.chunk}: peak RSS {float(peak):.0f} MB "
                  f"(result Dataset {float(nbytes):.0f} MB), {float(dt):.1f} s = {int(npose) / float(dt):.0f} poses/s")
        else:
            print("\n(c) memory run failed:\n" + res.stderr[-2000:])


if __name__ == "__main__":
    main()
