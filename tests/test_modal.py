"""Modal analysis at one pose (pkm_ked.solvers.modal.modes): orthonormality, Rayleigh
quotients, dense = sparse, mesh convergence, and the sweep's batched frequencies."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pkm_ked.assembly import assemble
from pkm_ked.solvers.modal import modes, modes_of, reduced_matrices
from pkm_ked.topology import load_robot

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


@pytest.fixture(scope="module")
def z3():
    return load_robot(str(ROBOTS / "sprint_z3.yaml"))


@pytest.fixture(scope="module")
def polish():
    return load_robot(str(ROBOTS / "polishing_5dof.yaml"))


def _refined(robot, n_el: int):
    """The robot with every elastic link meshed into n_el elements."""
    limbs = []
    for limb in robot.limbs:
        links = tuple(dataclasses.replace(l, sections=(l.sections[0],) * n_el) if hasattr(l, "sections") else l
                      for l in limb.links)
        limbs.append(dataclasses.replace(limb, links=links))
    return dataclasses.replace(robot, limbs=tuple(limbs))


@pytest.mark.parametrize("name", ["z3", "polish"])
def test_mass_orthonormal_and_rayleigh(name, request):
    robot = request.getfixturevalue(name)
    pose = robot.pose(**({"theta": np.radians(25), "psi": np.radians(70)} if name == "z3" else {"x": 0.1, "y": -0.05}))
    asm = assemble(robot, pose)
    res = modes_of(asm, 8)
    Phi = res.shapes
    M = asm.M.toarray()
    K = asm.K.toarray()
    assert np.allclose(Phi.T @ M @ Phi, np.eye(8), atol=1e-10)
    KK = Phi.T @ K @ Phi
    w2 = res.omega**2
    assert np.allclose(np.diag(KK), w2, rtol=1e-9)  # Rayleigh quotients of the shapes
    assert np.max(np.abs(KK - np.diag(np.diag(KK)))) <= 1e-9 * w2.max()
    assert np.all(np.diff(res.frequencies_hz) >= 0)
    # the shapes satisfy the constraints
    assert np.max(np.abs(asm.C @ Phi)) <= 1e-10 * np.max(np.abs(Phi))
    # nodal shapes per limb, like StaticResult.nodes
    for limb in robot.limbs:
        ns = res.nodes[limb.name]
        assert ns.shapes.shape == (8, ns.positions.shape[0], 6)


@pytest.mark.parametrize("name", ["z3", "polish"])
def test_dense_equals_sparse(name, request):
    robot = request.getfixturevalue(name)
    pose = robot.home_pose()
    d = modes(robot, pose, 6, solver="dense")
    s = modes(robot, pose, 6, solver="sparse")
    assert np.allclose(d.frequencies_hz, s.frequencies_hz, rtol=1e-9)


def test_rayleigh_quotient_bounds_the_first_frequency(z3):
    """The Rayleigh quotient of any admissible vector bounds omega_1^2 from above."""
    asm = assemble(z3, z3.home_pose())
    _, K_r, M_r = reduced_matrices(asm)
    w1 = modes_of(asm, 1).omega[0] ** 2
    rng = np.random.default_rng(3)
    for _ in range(5):
        y = rng.standard_normal(K_r.shape[0])
        assert (y @ (K_r @ y)) / (y @ (M_r @ y)) >= w1 * (1 - 1e-12)


def test_convergence_under_mesh_refinement(z3):
    """Frequencies fall monotonically (consistent mass, conforming elements: upper bounds) and
    converge: the change from 8 to 16 elements is far smaller than from 2 to 4."""
    pose = z3.home_pose()
    f = {n: modes(_refined(z3, n), pose, 6).frequencies_hz for n in (2, 4, 8, 16)}
    assert np.all(f[2] >= f[4] * (1 - 1e-9)) and np.all(f[4] >= f[8] * (1 - 1e-9))
    d1 = np.max(np.abs(f[4] - f[2]) / f[4])
    d3 = np.max(np.abs(f[16] - f[8]) / f[16])
    assert d3 < 0.05 * d1 + 1e-9
    assert d3 < 1e-4


def test_massless_limbs_platform_on_springs(z3):
    """Limbs of negligible mass: the platform's rz mode is a rigid body on the limbs'
    torsional stiffness, omega^2 = K_rz,rz (condensed) / I_zz (the platform alone moves)."""
    from pkm_ked.solvers.condense import cartesian_stiffness

    limbs = []
    for limb in z3.limbs:
        links = tuple(dataclasses.replace(l, material=dataclasses.replace(l.material, rho=1e-9))
                      if hasattr(l, "material") else l for l in limb.links)
        limbs.append(dataclasses.replace(limb, links=links))
    light = dataclasses.replace(z3, limbs=tuple(limbs))
    pose = light.home_pose()
    K = cartesian_stiffness(light, pose)
    f = modes(light, pose, 6)
    I_zz = light.platform.inertia[2, 2]
    # at home the rz direction decouples from the others by symmetry
    assert abs(K[5, :5]).max() <= 1e-6 * K[5, 5]
    f_rz = np.sqrt(K[5, 5] / I_zz) / (2 * np.pi)
    assert np.min(np.abs(f.frequencies_hz - f_rz)) / f_rz < 1e-8
