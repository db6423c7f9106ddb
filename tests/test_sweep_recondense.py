"""Batched re-condensation of pose-dependent limbs (:mod:`pkm_ked.solvers.sweep.batch_recondense`)
against the per-pose ``assemble_limb`` + ``condense_limb`` path, and the sweep that uses it
against the single-pose solvers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pkm_ked.solvers.sweep.batch_recondense as brc
import pkm_ked.solvers.sweep.core as core
from pkm_ked.assembly import assemble_limb
from pkm_ked.assembly.dofs import Body
from pkm_ked.solvers.sweep import make_plan, solve_chunk
from pkm_ked.solvers.sweep.batch_kinematics import solve_batch
from pkm_ked.solvers.sweep.batch_limbs import condense_limb
from pkm_ked.topology import load_robot

from sweep_helpers import loop_differences, random_ind

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
REL = 1e-10


@pytest.fixture(scope="module")
def polish():
    return load_robot(str(ROBOTS / "polishing_5dof.yaml"))


@pytest.fixture(scope="module")
def hexapod():
    return load_robot(str(ROBOTS / "hexapod_6ups.yaml"))


def _rel(a, b):
    return float(np.max(np.abs(a - b))) / max(float(np.max(np.abs(b))), 1e-300)


def _per_pose(robot, bp, k, i, modes):
    platform = Body(key="platform", kind="platform", first_dof=0, nodes=bp.p_ref[i][None, :])
    sub = assemble_limb(robot, robot.limbs[k], core._limb_state(robot, bp, k, i), platform, 6)
    return condense_limb(sub, bp.p_ref[i], bp.limbs[k].R_limb[i], sub.joints[-1].p, modes=modes)


def _check_robot(robot, n, seed):
    bp = solve_batch(robot, random_ind(robot, n, seed))
    rows = np.flatnonzero(bp.reached)
    assert rows.size == n
    for k, limb in enumerate(robot.limbs):
        data, done, nz = brc.recondense_batch(robot, k, bp, rows, modes=True, n_modes=None)
        assert np.all(done), limb.name
        worst = {}
        for a, i in enumerate(rows):
            c = _per_pose(robot, bp, k, i, True)
            assert nz == c.n_internal
            for f in ("K_w", "f0", "H", "E", "M_bb", "omega2"):
                assert data[f][a].shape == getattr(c, f).shape
                worst[f] = max(worst.get(f, 0.0), _rel(data[f][a], getattr(c, f)))
            # mode shapes up to sign (and within degenerate clusters): basis-free invariants
            for wa, wb in ((np.ones_like(c.omega2), np.ones_like(c.omega2)),
                           (1.0 / c.omega2, 1.0 / data["omega2"][a])):
                Ia = c.M_eb.T @ (wa[:, None] * c.M_eb)
                Ib = data["M_eb"][a].T @ (wb[:, None] * data["M_eb"][a])
                worst["M_eb"] = max(worst.get("M_eb", 0.0), _rel(Ib, Ia))
        assert max(worst.values()) <= REL, (limb.name, worst)


def test_batched_recondense_equals_per_pose_polishing(polish):
    _check_robot(polish, 50, 21)


def test_batched_recondense_equals_per_pose_hexapod(hexapod):
    _check_robot(hexapod, 50, 22)


def test_batched_recondense_no_modes_and_truncation(polish):
    bp = solve_batch(polish, random_ind(polish, 5, 23))
    rows = np.arange(5)
    for k in range(len(polish.limbs)):
        d0, done, _ = brc.recondense_batch(polish, k, bp, rows, modes=False, n_modes=None)
        d3, _, _ = brc.recondense_batch(polish, k, bp, rows, modes=True, n_modes=3)
        assert np.all(done)
        for a, i in enumerate(rows):
            c = _per_pose(polish, bp, k, i, False)
            for f in ("K_w", "f0", "H", "E", "M_bb", "omega2", "M_eb"):
                assert d0[f][a].shape == getattr(c, f).shape
                assert _rel(d0[f][a], getattr(c, f)) <= REL if getattr(c, f).size else True
            c3 = _per_pose(polish, bp, k, i, True).truncated(3)
            assert d3["omega2"][a].shape == c3.omega2.shape and d3["M_eb"][a].shape == c3.M_eb.shape
            assert _rel(d3["omega2"][a], c3.omega2) <= REL


def test_sweep_batched_recondense_equals_solve_static(polish, monkeypatch):
    plan = make_plan(polish, ("displacement", "reactions", "stiffness"), 6)
    assert not any(lp.invariant for lp in plan.limbs)

    def no_loop(*a, **k):  # the batched path must do every pose
        raise AssertionError("per-pose path used")

    monkeypatch.setattr(core, "_per_pose_condensed", no_loop)
    n = 20
    ind = random_ind(polish, n, 24)
    out = solve_chunk(plan, ind)
    assert np.all(out["status"] == 0)
    monkeypatch.undo()
    worst = loop_differences(polish, plan, out, ind)
    assert max(worst.values()) <= REL, worst


def test_fallback_poses_go_through_the_per_pose_path(polish, monkeypatch):
    """Poses the batched path leaves are condensed per pose and merged in place."""
    outputs = ("displacement", "reactions", "stiffness", "frequencies")
    plan = make_plan(polish, outputs, 6)
    ind = random_ind(polish, 8, 25)
    ref = solve_chunk(plan, ind)
    monkeypatch.setattr(core, "BATCHED_RECONDENSE", False)
    loop = solve_chunk(plan, ind)
    monkeypatch.setattr(core, "BATCHED_RECONDENSE", True)
    real = brc.recondense_batch

    def partial(*a, **k):
        data, done, nz = real(*a, **k)
        done = done.copy()
        done[::3] = False
        return data, done, nz

    monkeypatch.setattr(brc, "recondense_batch", partial)
    mixed = solve_chunk(plan, ind)
    for key in ("displacement", "stiffness", "reaction_base", "frequencies"):
        assert _rel(ref[key], loop[key]) <= REL, key
        assert _rel(mixed[key], loop[key]) <= REL, key
    assert np.array_equal(mixed["status"], loop["status"])
