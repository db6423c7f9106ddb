"""Per-pose latency of the single-pose API against OpenSees, measured in one run.

On robots/sprint_z3.yaml, at ``--poses`` random reachable poses (seeded, uniform in the
declared coordinate ranges), the mean wall time per pose of

* ``robot.pose(**coords)`` (loop closure, frames),
* ``solve_static(robot, pose)`` (displacements, reactions, every body's equilibrium),
* ``cartesian_stiffness(robot, pose)`` and ``modes(robot, pose, 6)``,
* the OpenSees model of the same structure (tests/fe_reference/opensees_model.py), rebuilt
  from the pose and solved per pose (``solve_reference``; the pose itself comes from the
  library and is not counted on the OpenSees side),

and the ratio OpenSees / (``robot.pose`` + ``solve_static``). Each time is the best of
several passes over the same poses; the two sides of the ratio take turns in the same rounds,
so that a load on the machine weighs on both alike. ``--baseline COMMIT`` also runs
the same measurement on that commit, checked out in a temporary ``git worktree``, in a
child process of this run, and prints the library's speed-up against it.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/single_pose.py [--poses 40] [--baseline d64ed42]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "robots" / "sprint_z3.yaml"


def _opensees(root: Path):
    import importlib.util

    path = root / "tests" / "fe_reference" / "opensees_model.py"
    spec = importlib.util.spec_from_file_location("opensees_model", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["opensees_model"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    mod.import_opensees()
    return mod


def _sample(robot, n: int, seed: int = 0) -> list[dict]:
    """``n`` reachable poses' coordinates, uniform in the declared ranges."""
    from pkm_ked.errors import KinematicsError

    rng = np.random.default_rng(seed)
    spec = robot.pose_spec.independent
    out = []
    while len(out) < n:
        c = {s.name: float(rng.uniform(s.lower, s.upper)) for s in spec}
        try:
            robot.pose(**c)
        except KinematicsError:
            continue
        out.append(c)
    return out


def _per_pose(fn, items, repeat: int = 3) -> float:
    """Mean seconds per item of ``fn(item)``, the best of ``repeat`` passes over the items."""
    fn(items[0])  # warm up (imports, caches of the robot's compiled chains)
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        for it in items:
            fn(it)
        best = min(best, (time.perf_counter() - t) / len(items))
    return best


def _taking_turns(fns: dict, items: dict, rounds: int = 5) -> dict:
    """Mean seconds per item of each ``fns[k](item)`` over ``items[k]``, the best of ``rounds``
    rounds in which the functions take turns (a load that comes and goes then hits them alike:
    the ratio of two of them is measured in the same moments)."""
    for k, fn in fns.items():
        fn(items[k][0])  # warm up
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(rounds):
        for k, fn in fns.items():
            t = time.perf_counter()
            for it in items[k]:
                fn(it)
            best[k] = min(best[k], (time.perf_counter() - t) / len(items[k]))
    return best


def measure(n: int, with_opensees: bool = True) -> dict:
    """Seconds per pose of each call (see the module doc)."""
    import warnings

    from pkm_ked import cartesian_stiffness, modes, solve_static
    from pkm_ked.topology import load_robot

    warnings.simplefilter("ignore")  # near-singular warnings are not what is timed
    robot = load_robot(str(ROBOT))
    coords = _sample(robot, n)
    poses = [robot.pose(**c) for c in coords]
    t = {"pose": _per_pose(lambda c: robot.pose(**c), coords),
         "solve_static": _per_pose(lambda p: solve_static(robot, p), poses),
         "cartesian_stiffness": _per_pose(lambda p: cartesian_stiffness(robot, p), poses),
         "modes6": _per_pose(lambda p: modes(robot, p, 6), poses)}
    both = {"pose+solve_static": lambda c: solve_static(robot, robot.pose(**c))}
    items = {"pose+solve_static": coords}
    if with_opensees:
        fe = _opensees(ROOT)
        both["opensees"] = lambda p: fe.solve_reference(robot, p)
        items["opensees"] = poses
    t.update(_taking_turns(both, items))
    return t


def _baseline(commit: str, n: int) -> dict:
    """The library's timings at ``commit`` (a temporary worktree, a child process)."""
    tmp = Path(tempfile.mkdtemp(prefix="pkm_ked_bench_"))
    wt = tmp / "wt"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(wt), commit],
                   check=True, capture_output=True)
    try:
        env = dict(os.environ, PYTHONPATH=str(wt), OPENBLAS_NUM_THREADS="1")
        # this file run from the old tree, so that the old robot file and library are used
        script = (f"import sys, json; sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); import single_pose as b; "
                  f"b.ROBOT = b.Path({str(wt / 'robots' / 'sprint_z3.yaml')!r}); "
                  f"print('JSON', json.dumps(b.measure({n}, with_opensees=False)))")
        res = subprocess.run([sys.executable, "-c", script], env=env, cwd=str(wt), capture_output=True, text=True)
        line = [ln for ln in res.stdout.splitlines() if ln.startswith("JSON ")]
        if not line:
            raise RuntimeError("baseline run failed:\n" + res.stderr[-2000:])
        return json.loads(line[0][5:])
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)], capture_output=True)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--poses", type=int, default=40, help="random poses timed (the same for OpenSees)")
    ap.add_argument("--baseline", default=None, help="a commit to time too (temporary git worktree)")
    args = ap.parse_args(argv)
    print(f"machine: {os.cpu_count()} cores; {ROBOT.name}, {args.poses} random poses (seed 0)")
    base = _baseline(args.baseline, args.poses) if args.baseline else None
    t = measure(args.poses)
    ms = lambda s: f"{s * 1e3:9.3f} ms"  # noqa: E731
    rows = [("robot.pose", "pose"), ("solve_static (pose given)", "solve_static"),
            ("robot.pose + solve_static", "pose+solve_static"),
            ("cartesian_stiffness (pose given)", "cartesian_stiffness"), ("modes(n=6) (pose given)", "modes6")]
    head = f"{'per pose':34s} {'this tree':>12s}" + (f" {args.baseline:>12s} {'speed-up':>9s}" if base else "")
    print(head)
    for label, key in rows:
        line = f"{label:34s} {ms(t[key]):>12s}"
        if base:
            line += f" {ms(base[key]):>12s} {base[key] / t[key]:8.2f}x"
        print(line)
    print(f"{'OpenSees rebuilt + solved per pose':34s} {ms(t['opensees']):>12s}")
    print(f"ratio OpenSees / (robot.pose + solve_static): {t['opensees'] / t['pose+solve_static']:.2f}"
          + (f"   (at {args.baseline}: {t['opensees'] / base['pose+solve_static']:.2f})" if base else ""))


if __name__ == "__main__":
    main()
