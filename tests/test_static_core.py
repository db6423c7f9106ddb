"""The single-pose statics through the batched core (:mod:`pkm_ked.solvers.sweep.recover`)
against the whole-assembly path (:func:`pkm_ked.solvers.static.solve_load`), field by field,
at random poses of every bundled robot and three loads (the file's gravity; an external
wrench alone; another gravity vector and a wrench at another point): u and the multipliers in
the assembly's order, every reaction (base and joint frames, spring and constraint parts),
every body's residual, the limbs' nodes, the load scale."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import pkm_ked.solvers.static as static
from pkm_ked import solve_static
from pkm_ked.assembly import assemble
from pkm_ked.results.static import RESIDUAL_LENGTH_M
from pkm_ked.topology import load_robot

from sweep_helpers import random_ind

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = sorted(p.stem for p in (ROOT / "robots").glob("*.yaml"))
REL = 1e-10


def _poses(robot, n, seed):
    names = [c.name for c in robot.pose_spec.independent]
    out = []
    for ind in random_ind(robot, 4 * n, seed):
        try:
            out.append(robot.pose(**dict(zip(names, ind))))
        except Exception:  # unreachable in the ranges
            continue
        if len(out) == n:
            break
    return out


def _no_assembly(*args, **kwargs):
    raise AssertionError("the whole assembly was built: the core path was not taken")


def _close(a, b, scale, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, what
    err = float(np.max(np.abs(a - b), initial=0.0))
    assert err <= REL * scale, (what, err, scale)


def _blocks(a, b, what):
    """Translations and rotations (forces and moments) each on their own scale, not below the
    other half's over 1 m (as tests/test_reference.py)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    t = np.max(np.abs(b[..., :3]), initial=0.0)
    r = np.max(np.abs(b[..., 3:]), initial=0.0)
    _close(a[..., :3], b[..., :3], max(t, r * RESIDUAL_LENGTH_M, 1e-300), what + " translations")
    _close(a[..., 3:], b[..., 3:], max(r, t / RESIDUAL_LENGTH_M, 1e-300), what + " rotations")


def _compare_static(core, ref):
    assert core.pose is ref.pose
    _blocks(core.platform_displacement, ref.platform_displacement, "platform displacement")
    assert core.u.shape == ref.u.shape
    scale_u = float(np.max(np.abs(ref.u)))
    _close(core.u, ref.u, scale_u, "u")
    lam_scale = max(float(np.max(np.abs(ref.multipliers), initial=0.0)), ref.load_scale)
    _close(core.multipliers, ref.multipliers, lam_scale, "multipliers")
    assert list(core.reactions) == list(ref.reactions)
    rs = ref.load_scale
    for key, r in ref.reactions.items():
        c = core.reactions[key]
        for f in ("point", "R_base_joint", "R_base_joint_rot"):
            _close(getattr(c, f), getattr(r, f), 1.0, f"{key}.{f}")
        _close(c.force, r.force, rs, f"{key}.force")
        _close(c.moment, r.moment, rs * RESIDUAL_LENGTH_M, f"{key}.moment")
        _close(c.force_local, r.force_local, rs, f"{key}.force_local")
        _close(c.moment_local, r.moment_local, rs * RESIDUAL_LENGTH_M, f"{key}.moment_local")
        _close(c.spring, r.spring, rs, f"{key}.spring")
        _close(c.constraint, r.constraint, rs, f"{key}.constraint")
    assert list(core.body_residuals) == list(ref.body_residuals)
    for key, b in ref.body_residuals.items():
        c = core.body_residuals[key]
        _close(c.point, b.point, 0.0, f"{key}.point")
        _close(c.force, b.force, rs, f"{key} residual force")
        _close(c.moment, b.moment, rs * RESIDUAL_LENGTH_M, f"{key} residual moment")
    assert core.max_body_residual <= 1e-9 * rs
    assert abs(core.load_scale - ref.load_scale) <= REL * ref.load_scale
    _close(core.applied_wrench, ref.applied_wrench, rs, "applied wrench")
    for f in ("equilibrium_residual", "equilibrium_force_residual", "equilibrium_moment_residual"):
        assert abs(getattr(core, f) - getattr(ref, f)) <= REL * rs, f
    assert list(core.nodes) == list(ref.nodes)
    for name, n in ref.nodes.items():
        c = core.nodes[name]
        assert c.labels == n.labels
        _close(c.positions, n.positions, 0.0, f"{name} positions")
        _blocks(c.displacements, n.displacements, f"{name} displacements")
        assert (c.curvatures is None) == (n.curvatures is None)
        if n.curvatures is not None:
            np.testing.assert_array_equal(np.isnan(c.curvatures), np.isnan(n.curvatures))
            _close(np.nan_to_num(c.curvatures), np.nan_to_num(n.curvatures),
                   max(float(np.nanmax(np.abs(n.curvatures), initial=0.0)), 1e-300), f"{name} curvatures")


@pytest.mark.parametrize("name", ROBOTS)
def test_core_static_equals_assembly(name, monkeypatch):
    robot = load_robot(str(ROOT / "robots" / f"{name}.yaml"))
    rng = np.random.default_rng(7)
    loads = [dict(), dict(gravity=False, wrench=rng.normal(scale=300.0, size=6)),
             dict(gravity=[1.5, -2.0, -9.0], wrench=rng.normal(scale=100.0, size=6), point=[0.05, -0.02, 0.3])]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for pose in _poses(robot, 4, 11):
            for kw in loads:
                kw = dict(kw)
                if "point" in kw:
                    kw["point"] = pose.p_base_reference + np.asarray(kw["point"])
                asm = assemble(robot, pose)
                ref = static.solve_load(asm, static.load_vector(asm, **kw))
                with monkeypatch.context() as m:
                    m.setattr(static, "assemble", _no_assembly)
                    core = solve_static(robot, pose, **kw)
                _compare_static(core, ref)



def test_core_static_at_a_pose_of_another_branch(monkeypatch):
    """A hand-made pose on another assembly branch than the one the kinematics solves (the
    3-PRS fixture's closed-form lower branch): the limbs that are pose-invariant on the
    solver's branch (their rod keeps its angle to the rail) have another geometry in their
    frame there, so the core condenses them at that pose (:func:`.core.check_invariance`)."""
    from asm_fixtures import pose_3prs, robot_3prs

    robot = robot_3prs(n_elements=4, carriage_mass=6.0)
    pose = pose_3prs(robot, 0.8, 0.3, 0.86)
    asm = assemble(robot, pose)
    ref = static.solve_load(asm, static.load_vector(asm))
    with monkeypatch.context() as m:
        m.setattr(static, "assemble", _no_assembly)
        core = solve_static(robot, pose)
    _compare_static(core, ref)
