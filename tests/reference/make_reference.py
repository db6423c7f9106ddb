"""Regenerate the reference numbers of the single-pose API (tests/reference/<robot>.npz).

For every bundled robot (robots/*.yaml), 1,000 random poses (independent coordinates
uniform in the file's declared ranges, seeded by the robot file's name) through the public
single-pose API: ``robot.pose``, ``solve_static`` (platform displacement, every joint's
reaction in the base and the spring frame, the limbs' nodal displacements of the first
``N_NODES`` poses), ``cartesian_stiffness`` and ``modes(n=6)`` (frequencies; the platform
rows of the mode shapes of the first ``N_NODES`` poses). Each file records the commit and
the tree of ``pkm_ked/`` it was made from (``commit``: the last one that changed
``pkm_ked/`` or ``robots/``; ``tree``; ``dirty``: uncommitted changes in ``pkm_ked/``), so a later change of the
library is checked against the numbers of an earlier release (tests/test_reference.py).

Status per pose: 0 solved, 1 ``robot.pose`` raised KinematicsError (unreachable, a joint
outside its limits, a telescopic joint outside its stroke), 2 a solver raised SolverError;
``modes_ok`` is False where ``modes`` raised (a pose solved statically but with fewer than 6
finite frequencies); outputs not computed are NaN.

Run (about ten minutes): ``PYTHONPATH=. python tests/reference/make_reference.py [robot ...]``;
with ``PYTHONPATH`` naming a clean worktree of another commit, that commit's library is used
and recorded.
"""

from __future__ import annotations

import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
N_POSES = 1000
N_NODES = 20
N_MODES = 6


def robot_files() -> list[Path]:
    return sorted((ROOT / "robots").glob("*.yaml"))


def seed_of(path: Path) -> int:
    """A seed fixed by the robot file's name (crc32 of its stem)."""
    return zlib.crc32(path.stem.encode())


def random_ind(robot, n: int, seed: int) -> np.ndarray:
    """(n, n_independent) independent coordinates uniform in the declared ranges."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(c.lower, c.upper, n) for c in robot.pose_spec.independent])


def _git(*args) -> str:
    """git in the checkout the library is imported from (PYTHONPATH may name another one,
    e.g. a clean worktree of an earlier commit)."""
    import pkm_ked

    lib = Path(pkm_ked.__file__).resolve().parents[1]
    return subprocess.run(["git", "-C", str(lib), *args], capture_output=True, text=True).stdout.strip()


def single_pose_outputs(robot, ind: np.ndarray, n_nodes: int = N_NODES) -> dict:
    """The single-pose API's outputs at the independent coordinates ``ind`` (N, n_ind): the
    arrays of a reference file but its identification (see the module doc); nodal
    displacements and the modes' platform rows for the first ``n_nodes`` solved poses
    (``nodes_pose``: their rows)."""
    import warnings

    from pkm_ked import cartesian_stiffness, modes, solve_static
    from pkm_ked.errors import KinematicsError, SolverError

    names = [c.name for c in robot.pose_spec.independent]
    keys = [j.key for limb in robot.limbs for j in limb.joints]
    N, nj = ind.shape[0], len(keys)
    nan = lambda *s: np.full((N,) + s, np.nan)  # noqa: E731
    out = {"ind": ind, "status": np.zeros(N, np.int8), "modes_ok": np.zeros(N, bool),
           "coords": nan(len(robot.pose_spec.names)), "displacement": nan(6),
           "reaction_base": nan(nj, 6), "reaction_joint": nan(nj, 6), "stiffness": nan(6, 6),
           "frequencies": nan(N_MODES)}
    nodes = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # near-singular poses warn; their numbers are kept
        for i in range(N):
            try:
                pose = robot.pose(**dict(zip(names, ind[i])))
            except KinematicsError:
                out["status"][i] = 1
                continue
            out["coords"][i] = [pose.coords[n] for n in robot.pose_spec.names]
            try:
                s = solve_static(robot, pose)
                K = cartesian_stiffness(robot, pose)
            except SolverError:
                out["status"][i] = 2
                continue
            out["displacement"][i] = s.platform_displacement
            out["reaction_base"][i] = [s.reactions[k].wrench for k in keys]
            out["reaction_joint"][i] = [np.concatenate([s.reactions[k].force_local, s.reactions[k].moment_local])
                                        for k in keys]
            out["stiffness"][i] = K
            try:
                m = modes(robot, pose, N_MODES)
                out["frequencies"][i] = m.frequencies_hz
                out["modes_ok"][i] = True
            except SolverError:
                m = None
            if len(nodes) < n_nodes:
                nodes.append((i, np.vstack([s.nodes[l.name].displacements for l in robot.limbs]),
                              np.full((6, N_MODES), np.nan) if m is None else m.platform))
    out["nodes_pose"] = np.array([i for i, _, _ in nodes], int)
    out["nodes"] = np.array([d for _, d, _ in nodes])
    out["mode_platform"] = np.array([p for _, _, p in nodes])
    return out


def generate(path: Path) -> dict:
    """The reference arrays of one robot file."""
    from pkm_ked.topology import load_robot

    robot = load_robot(str(path))
    out = single_pose_outputs(robot, random_ind(robot, N_POSES, seed_of(path)))
    out["joint_keys"] = np.array([j.key for limb in robot.limbs for j in limb.joints])
    out["names"] = np.array([c.name for c in robot.pose_spec.independent])
    out["commit"] = np.array(_git("log", "-1", "--format=%H", "--", "pkm_ked", "robots"))
    out["tree"] = np.array(_git("rev-parse", "HEAD:pkm_ked"))
    out["dirty"] = np.array(bool(_git("status", "--porcelain", "--", "pkm_ked")))
    return out


def main(argv=None) -> None:
    want = set(argv if argv is not None else sys.argv[1:])
    for path in robot_files():
        if want and path.stem not in want:
            continue
        data = generate(path)
        np.savez_compressed(HERE / f"{path.stem}.npz", **data)
        ok = int((data["status"] == 0).sum())
        print(f"{path.stem}: {ok} of {N_POSES} poses solved, commit {data['commit']}", flush=True)


if __name__ == "__main__":
    main()
