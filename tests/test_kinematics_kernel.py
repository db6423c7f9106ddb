"""The compiled loop-closure kernel (pkm_ked.kinematics.kernel) against the reference Python
closure (pkm_ked.kinematics.closure.evaluate): residuals and analytic Jacobian at random
unknowns for every bundled robot and for a synthetic robot with every chain joint type
(P, R, U, S, fixed) and every closing type (S, U, R, fixed) in both Euler conventions; frames
and rcond; the Newton iteration's independence from the chunk a pose is solved in."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pkm_ked.kinematics import kernel as K
from pkm_ked.kinematics.chain import compile_robot
from pkm_ked.kinematics.closure import coords6, evaluate
from pkm_ked.model.robot import Limb, Origin, PoseCoordinate, PoseSpec, Robot
from pkm_ked.solvers.sweep.batch_kinematics import _rcond_frobenius, solve_batch
from pkm_ked.topology import load_robot

from kin_robots import elastic, joint, platform
from sweep_helpers import random_ind

ROBOTS = sorted((Path(__file__).resolve().parents[1] / "robots").glob("*.yaml"))


def every_joint(convention: str) -> Robot:
    """Four limbs, joint origins off every axis: P-U-S(chain)-fixed(closing), R-fixed-P-R(closing),
    U-P-U(closing), R-P-S(closing); three independent coordinates (18 equations, 16 unknowns)."""
    def o(k):  # generic origins
        return dict(xyz=(0.1 + 0.01 * k, -0.05 * k, 0.2), rpy=(0.1 * k, -0.2, 0.3 + 0.05 * k))

    chains = [
        [("P", (0.2, 0.3, 0.9), None), ("U", (1, 0.2, 0), (0, 1, 0.1)), ("S", None, None), ("fixed", None, None)],
        [("R", (0, 0.1, 1), None), ("fixed", None, None), ("P", (0.3, 0, 1), None), ("R", (1, 0.3, 0.2), None)],
        [("U", (1, 0, 0.1), (0.1, 1, 0)), ("P", (0, 0.2, 1), None), ("U", (0.2, 1, 0), (1, 0, 0.3))],
        [("R", (1, 0.1, 0), None), ("P", (0, 0, 1), None), ("S", None, None)],
    ]
    limbs = []
    for i, chain in enumerate(chains):
        name = f"l{i}"
        joints = tuple(joint(name, f"j{k}", t, axis=a, axis2=a2, **o(i + k)) for k, (t, a, a2) in enumerate(chain))
        links = tuple(elastic(name, f"b{k}") for k in range(len(joints) - 1))
        limbs.append(Limb(name=name, mount=Origin(xyz=(0.3 * i, 0.1, -0.1 * i), rpy=(0.2 * i, 0.1, -0.3)),
                          joints=joints, links=links,
                          platform_origin=Origin(xyz=(0.1, -0.2 * i, 0.05), rpy=(-0.1, 0.2 * i, 0.4))))
    names = ("p_x", "p_y", "p_z") if convention == "ZXZ" else ("x", "y", "z")
    angles = ("psi", "theta", "phi") if convention == "ZXZ" else ("a", "b", "c")
    ind = (PoseCoordinate(names[2], "length", 0.0, 1.0, 0.5),
           PoseCoordinate(angles[0], "angle", -1.0, 1.0, 0.1),
           PoseCoordinate(angles[1], "angle", -1.0, 1.0, 0.2))
    spec = PoseSpec(convention=convention, position_names=names, angle_names=angles, independent=ind)
    return Robot(name=f"every joint ({convention})", limbs=tuple(limbs), platform=platform(), payloads=(),
                 gravity=np.array([0, 0, -9.81]), pose_spec=spec)


def _robots():
    return [(p.stem, lambda p=p: load_robot(str(p))) for p in ROBOTS] + [
        ("every_joint_ZXZ", lambda: every_joint("ZXZ")), ("every_joint_XYZ", lambda: every_joint("XYZ"))]


@pytest.mark.parametrize("name,make", _robots(), ids=[n for n, _ in _robots()])
def test_residuals_and_jacobian_equal_closure(name, make):
    robot = make()
    spec = compile_robot(robot)
    ks = K.kernel_spec(spec)
    rng = np.random.default_rng(7)
    N = 25
    ind = rng.uniform(-1.0, 1.0, (N, len(spec.ind_index)))
    x = rng.uniform(-1.5, 1.5, (N, spec.n_x))
    x[0, :] = 0.0  # the small-angle branches of exp / log / J_l
    F, J = K.residuals(ks, ind, x)
    fr = K.frames(ks, ind, x)
    for n in range(N):
        ev = evaluate(spec, coords6(spec, ind[n], x[n]), x[n, spec.n_dep:])
        assert np.allclose(F[n], ev.F, rtol=0, atol=1e-12)
        assert np.allclose(J[n], ev.Jx(spec), rtol=0, atol=1e-12)
        assert np.allclose(fr.F[n], ev.F, rtol=0, atol=1e-12)
        assert np.allclose(fr.p[n], ev.p, rtol=0, atol=1e-12) and np.allclose(fr.R[n], ev.R, rtol=0, atol=1e-12)
        for i, lf in enumerate(ev.frames):
            got = fr.limb(ks, i)
            for a, b in zip(got, (lf.p_parent, lf.p_child, lf.R_parent, lf.R_child, lf.R_mid)):
                assert np.allclose(np.array([g[n] for g in a]), np.array(b), rtol=0, atol=1e-12)
    rc = _rcond_frobenius(J)
    assert np.allclose(fr.rcond, rc, rtol=1e-9, atol=0)
    assert np.allclose(K.residuals(ks, ind, x, jac=False), F, rtol=0, atol=0)


def test_so3_helpers_equal_rotations():
    """exp, log (small, generic and near-pi angles), J_l and J_l^-1 against pkm_ked.rotations."""
    from pkm_ked import rotations as rot

    rng = np.random.default_rng(3)
    S, V = np.empty((1, 3, 3)), np.empty((1, 3))
    for t in (0.0, 1e-9, 1e-7, 1e-5, 0.3, 2.0, math.pi - 1e-5, math.pi - 1e-7, math.pi):
        for _ in range(5):
            n = rng.standard_normal(3)
            w = t * n / np.linalg.norm(n)
            K._exp_so3(w[0], w[1], w[2], S, 0)
            assert np.allclose(S[0], rot.exp_so3(w), rtol=0, atol=1e-15)
            K._log_so3(rot.exp_so3(w)[None], 0, V, 0)
            assert np.allclose(V[0], rot.log_so3(rot.exp_so3(w)), rtol=0, atol=1e-12)
            K._left_jacobian(w[0], w[1], w[2], S, 0)
            assert np.allclose(S[0], rot.left_jacobian(w), rtol=0, atol=1e-15)
            if t < math.pi - 1e-3:  # J_l^-1 is singular at 2 pi only, but ill-conditioned near pi
                K._left_jacobian_inv(w[0], w[1], w[2], S, 0)
                assert np.allclose(S[0], rot.left_jacobian_inv(w), rtol=0, atol=1e-14)


@pytest.mark.parametrize("name", ["sprint_z3", "polishing_5dof", "hexapod_6ups", "tricept"])
def test_newton_same_bits_in_any_chunk(name):
    """A pose gets the same bits alone and among 100 (Newton, frames, rcond, the solve)."""
    robot = load_robot(str(ROBOTS[0].parent / f"{name}.yaml"))
    spec = compile_robot(robot)
    ks = K.kernel_spec(spec)
    ind = random_ind(robot, 100, 17)
    bp = solve_batch(robot, ind)
    assert bp.reached.all()
    x0 = np.repeat(bp.x[:1], 100, axis=0) + 1e-3  # a start off the solution for every pose
    x, conv, f, _ = K.newton(ks, ind, x0)
    fr = K.frames(ks, ind, bp.x)
    for i in (0, 37, 99):
        xi, ci, fi, _ = K.newton(ks, ind[i:i + 1], x0[i:i + 1])
        assert np.array_equal(xi[0], x[i]) and ci[0] == conv[i] and fi[0] == f[i]
        one = solve_batch(robot, ind[i:i + 1])
        assert np.array_equal(one.x[0], bp.x[i]) and one.rcond[0] == bp.rcond[i]
        assert np.array_equal(one.limbs[0].R_spring[0], bp.limbs[0].R_spring[i])
        fi1 = K.frames(ks, ind[i:i + 1], bp.x[i:i + 1])
        assert np.array_equal(fi1.R_child[0], fr.R_child[i]) and fi1.rcond[0] == fr.rcond[i]


@pytest.mark.parametrize("name", ["sprint_z3", "polishing_5dof", "tricept"])
def test_dependent_guess_is_the_closest_orientation(name):
    """The dependent-angle guess (the one start of every loop closure, single pose and batch)
    is what its doc says: dependent positions 0, and dependent angles at a stationary point of
    the Frobenius distance to the home orientation that is no farther than any point of the
    8-per-angle grid; for the 3-PRS, phi = -psi."""
    from pkm_ked.rotations import euler_derivatives, euler_matrix

    robot = load_robot(str(ROBOTS[0].parent / f"{name}.yaml"))
    spec = compile_robot(robot)
    ks = K.kernel_spec(spec)
    conv = robot.pose_spec.convention
    ind = random_ind(robot, 20, 5)
    got = K.dependent_guess(ks, ind)
    ang = [k for k, i in enumerate(spec.dep_index) if i >= 3]
    cols = [spec.dep_index[k] - 3 for k in ang]
    assert np.all(got[:, [k for k in range(spec.n_dep) if k not in ang]] == 0.0)
    grid = np.stack(np.meshgrid(*[np.arange(8) * (np.pi / 4) - np.pi] * len(cols), indexing="ij"),
                    axis=-1).reshape(-1, len(cols))
    for n in range(20):
        x = np.zeros(spec.n_x)
        x[:spec.n_dep] = got[n]
        a = coords6(spec, ind[n], x)[3:]
        D = euler_matrix(conv, a) - ks.R_ref
        grad = 2.0 * np.einsum("ij,kij->k", D, euler_derivatives(conv, a))[cols]
        # a stationary point (the Gauss-Newton iteration stops after 8 steps, converging
        # linearly where the distance is not zero: the gradient is 2e-9 at worst here)
        assert np.max(np.abs(grad), initial=0.0) <= 1e-8
        trial = np.repeat(a[None], len(grid), axis=0)
        trial[:, cols] = grid
        cost_grid = np.sum((euler_matrix(conv, trial) - ks.R_ref) ** 2, axis=(1, 2))
        assert np.sum(D ** 2) <= cost_grid.min() + 1e-12
        if name == "sprint_z3":  # phi = -psi, the zero-twist orientation
            c = dict(zip(spec.names, coords6(spec, ind[n], x)))
            assert math.isclose(math.remainder(c["phi"] + c["psi"], 2 * math.pi), 0.0, abs_tol=1e-8)


def test_newton_converges_to_closure():
    """From the sweep's start, Newton closes the loops to 1e-15 at random reachable poses,
    and its residual is the closure's at the solution."""
    robot = load_robot(str(ROBOTS[0].parent / "sprint_z3.yaml"))
    spec = compile_robot(robot)
    ks = K.kernel_spec(spec)
    ind = random_ind(robot, 50, 9)
    bp = solve_batch(robot, ind)
    x, conv, f, steps = K.newton(ks, ind, bp.x + 1e-4)
    assert conv.all() and np.all(steps >= 1) and np.all(f <= 1e-15)
    for n in range(0, 50, 7):
        ev = evaluate(spec, coords6(spec, ind[n], x[n]), x[n, spec.n_dep:], jac=False)
        assert np.max(np.abs(ev.F)) <= 1e-14
        assert np.allclose(x[n], bp.x[n], rtol=0, atol=1e-12)


@pytest.mark.parametrize("path", ROBOTS, ids=[p.stem for p in ROBOTS])
def test_limb_frames_equal_the_single_pose_states(path):
    """The kernel's limb frames (solve_batch's limb states: closing joints at the platform
    attachment, telescopic centres at the gland, spring and limb frames, closing centres)
    against the single-pose states of pkm_ked.kinematics.state (solve_pose) at the same
    unknowns, every bundled robot."""
    from pkm_ked.kinematics import solve_pose

    robot = load_robot(str(path))
    ind = random_ind(robot, 12, 8)
    bp = solve_batch(robot, ind)
    fr = bp.frames
    assert fr.limb_frames
    names = [c.name for c in robot.pose_spec.independent]
    checked = 0
    for i in np.flatnonzero(bp.reached)[:6]:
        pose = solve_pose(robot, dict(zip(names, ind[i])), check_range=False, check_stroke=False)
        assert np.allclose(pose_x(bp.spec, pose), bp.x[i], rtol=0, atol=1e-9)  # the same branch
        for k, (ls, bl) in enumerate(zip(pose.limbs, bp.limbs)):
            for j, js in enumerate(ls.joints):
                for want, got in ((js.p_base, bl.p_child[i, j]), (js.R_base_parent, bl.R_parent[i, j]),
                                  (js.R_base_child, bl.R_child[i, j]), (js.R_base_spring, bl.R_spring[i, j]),
                                  (js.R_base_spring_rot, bl.R_spring_rot[i, j])):
                    assert np.allclose(want, got, rtol=0, atol=1e-9), (path.stem, k, j)
            assert np.allclose(ls.R_base_limb, bl.R_limb[i], rtol=0, atol=1e-9)
            assert np.array_equal(fr.B[i, k], bl.p_child[i, -1]) and np.array_equal(fr.R_limb[i, k], bl.R_limb[i])
        checked += 1
    assert checked >= 3


def pose_x(spec, pose):
    from pkm_ked.kinematics.solve import _x_from_pose

    return _x_from_pose(spec, pose)


def test_reused_frames_equal_fresh_ones_and_limbs_keyword():
    """solve_batch(reuse=True) gives the numbers of fresh arrays (its arrays are overwritten by
    the next such call, as documented); an unknown ``limbs`` is a ModelError."""
    from pkm_ked.errors import ModelError

    robot = load_robot(str(ROBOTS[0].parent / "sprint_z3.yaml"))
    ind = random_ind(robot, 50, 2)
    fresh = solve_batch(robot, ind, limbs="joints")
    a = solve_batch(robot, ind, limbs="joints", reuse=True)
    for name in ("p_child", "R_child", "R_spring", "R_spring_rot", "R_limb"):
        assert np.array_equal(getattr(a.limbs[1], name), getattr(fresh.limbs[1], name)), name
    assert np.array_equal(a.rcond, fresh.rcond) and np.array_equal(a.coords, fresh.coords)
    b = solve_batch(robot, ind[::-1], limbs="joints", reuse=True)
    assert np.shares_memory(a.frames.R_child, b.frames.R_child)  # the same thread's arrays
    assert np.array_equal(b.limbs[0].R_spring, fresh.limbs[0].R_spring[::-1])
    other = load_robot(str(ROBOTS[0].parent / "hexapod_6ups.yaml"))  # another robot: other arrays
    ind_o = random_ind(other, 20, 4)
    c = solve_batch(other, ind_o, limbs="joints", reuse=True)
    assert np.array_equal(c.limbs[5].R_spring, solve_batch(other, ind_o, limbs="joints").limbs[5].R_spring)
    none = solve_batch(robot, ind, limbs="none")
    assert none.limbs == [] and np.array_equal(none.x, fresh.x)
    assert fresh.limbs[0].link_start is None and solve_batch(robot, ind[:2]).limbs[0].link_start is not None
    with pytest.raises(ModelError):
        solve_batch(robot, ind, limbs="links")
