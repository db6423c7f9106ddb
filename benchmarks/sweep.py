"""Sweep throughput on this machine, measured in one run.

(a) statics (platform displacement and every joint reaction, Sprint Z3, 10 elements per
    limb): poses per second of the batched sweep, of a loop of single-pose solve_static
    calls, and of the same structure rebuilt and solved per pose in OpenSees (the
    independent model builder of tests/fe_reference/opensees_model.py), with the ratios;
(b) the six lowest natural frequencies: batched reduced (Craig-Bampton) and full models, and
    a loop of single-pose ``modes`` calls;
(c) peak memory (resource.getrusage maxrss of a child process) of a 10^6-pose sweep done in
    chunks (displacement and reactions);
(d) against another commit (``--against REV``, default ``HEAD~1``): that commit checked out in
    a temporary ``git worktree`` and the same batched statics sweep run by both trees in child
    processes, alternately, the best of ``--repeats`` runs each; the ratio this tree / REV
    (both runs in the same minutes on the same machine, so the load affects both alike).

Run: ``python benchmarks/sweep.py [--quick] [--skip-memory] [--workers N] [--against REV]
[--only-against]``.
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


_CHILD = """
import sys, time
import numpy as np
import pkm_ked as pk
n_t, n_p, chunk, reps = (int(a) for a in sys.argv[1:5])
robot = pk.load_robot("robots/sprint_z3.yaml")
g = {"theta": np.radians(np.linspace(0.0, 40.0, n_t)), "psi": np.radians(np.linspace(0.0, 360.0, n_p))}
pk.sweep(robot, {"theta": g["theta"][:3], "psi": g["psi"][:5]}, {"p_z": 0.875},
         outputs=("displacement", "reactions"))
best = 0.0
for _ in range(reps):
    t = time.perf_counter()
    pk.sweep(robot, g, {"p_z": 0.875}, outputs=("displacement", "reactions"), chunk_size=chunk)
    best = max(best, n_t * n_p / (time.perf_counter() - t))
print("RATE", best, pk.__file__)
"""


def _rate_of_tree(tree: Path, n_t, n_p, chunk, reps) -> tuple[float, str]:
    """Best poses/s of the batched statics sweep run by the package in ``tree`` (a child
    process with that tree first on the path, one BLAS thread)."""
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    res = subprocess.run([sys.executable, "-c", _CHILD, str(n_t), str(n_p), str(chunk), str(reps)],
                         capture_output=True, text=True, cwd=str(tree), env=env)
    line = [ln for ln in res.stdout.splitlines() if ln.startswith("RATE")]
    if not line:
        raise RuntimeError(f"sweep run in {tree} failed:\n{res.stderr[-2000:]}")
    _, rate, where = line[0].split(maxsplit=2)
    if not Path(where).resolve().is_relative_to(tree.resolve()):
        raise RuntimeError(f"the child imported pkm_ked from {where}, not from {tree}")
    return float(rate), where


def against(rev: str, quick: bool, chunk: int, rounds: int = 3, reps: int = 2) -> None:
    """(d): this tree vs commit ``rev`` from a temporary git worktree, alternating runs."""
    import tempfile

    sha = subprocess.run(["git", "rev-parse", "--short", rev], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout.strip()
    n_t, n_p = (41, 73) if quick else (101, 181)
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / f"pkm_ked-{sha}"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(old), sha], cwd=ROOT, check=True)
        try:
            new_r, old_r = [], []
            for _ in range(rounds):  # alternate, so that a change of load hits both trees
                old_r.append(_rate_of_tree(old, n_t, n_p, chunk, reps)[0])
                new_r.append(_rate_of_tree(ROOT, n_t, n_p, chunk, reps)[0])
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(old)], cwd=ROOT, check=False)
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                          text=True).stdout.strip()
    print(f"\n(d) batched statics sweep, {n_t * n_p} poses, chunks of {chunk}, 1 process, best of "
          f"{rounds} x {reps} alternating runs")
    print(f"    this tree ({head}{' + changes' if _dirty() else ''}) {max(new_r):10.0f} poses/s   "
          f"runs: {', '.join(f'{r:.0f}' for r in new_r)}")
    print(f"    {sha:<24s} {max(old_r):10.0f} poses/s   runs: {', '.join(f'{r:.0f}' for r in old_r)}")
    print(f"    ratio this tree / {sha} = {max(new_r) / max(old_r):.3f}")


def _dirty() -> bool:
    out = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                         capture_output=True, text=True).stdout
    return bool(out.strip())


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller samples")
    ap.add_argument("--skip-memory", action="store_true")
    ap.add_argument("--workers", type=int, default=None,
                    help="local processes for the batched sweeps (default: report 1 and 2)")
    ap.add_argument("--memory-child", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--chunk", type=int, default=8192)
    ap.add_argument("--against", default="HEAD~1", help="commit to compare the sweep throughput with "
                    "(section d; '' to skip)")
    ap.add_argument("--only-against", action="store_true", help="run section (d) only")
    args = ap.parse_args(argv)
    if args.memory_child:
        _memory_child(args.memory_child, args.chunk)
        return
    if args.only_against:
        against(args.against, args.quick, args.chunk)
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
    if args.against:
        against(args.against, args.quick, args.chunk)


if __name__ == "__main__":
    main()
