"""Statics of the bundled robot files (robots/sprint_z3.yaml, robots/polishing_5dof.yaml)
through the loader and the kinematics, and a cross-check against the independent OpenSees
model (tests/fe_reference).

Expected values: equilibrium of every body (to tolerances.equilibrium_rel); the statically
determinate S reactions of the 3-PRS with massless limbs (validation_notes.md item 1; the
paper's reading robots/sprint_z3_massless_limbs.yaml lumps the 178.65 kg on the platform);
mirror symmetry at the home pose (item 5); the OpenSees model of the same robot and pose,
built from the model and pose only (no pkm_ked assembly code).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from asm_fixtures import pose_3prs, rigid_statics_3prs, robot_3prs
from pkm_ked.solvers.condense import cartesian_stiffness
from pkm_ked.solvers.static import solve_static
from pkm_ked.tolerances import tolerances

ROOT = Path(__file__).resolve().parents[1]
EQ = tolerances.equilibrium_rel


def _load(name):
    try:
        from pkm_ked.topology import load_robot
        robot = load_robot(ROOT / "robots" / name)
        robot.pose()
    except (ImportError, FileNotFoundError) as err:  # pragma: no cover - until they land
        pytest.skip(f"{name}: loader or kinematics not available ({err})")
    return robot


@pytest.fixture(scope="module")
def z3():
    return _load("sprint_z3_massless_limbs.yaml")  # the paper's reading: all the load on the platform


@pytest.fixture(scope="module")
def polishing():
    return _load("polishing_5dof.yaml")


def _check_equilibrium(res):
    w = res.applied_wrench
    scale = max(np.linalg.norm(w[:3]), np.linalg.norm(w[3:]))
    assert res.equilibrium_residual <= EQ * scale
    assert res.max_body_residual <= EQ * res.load_scale


Z3_POSES = [dict(), dict(psi=0.7, theta=0.35, p_z=0.80), dict(psi=2.5, theta=0.6, p_z=0.95),
            dict(psi=5.0, theta=0.15, p_z=0.78)]


@pytest.mark.parametrize("coords", Z3_POSES)
def test_sprint_z3_equilibrium(z3, coords):
    pose = z3.pose(**coords)
    rng = np.random.default_rng(len(coords))
    _check_equilibrium(solve_static(z3, pose))
    _check_equilibrium(solve_static(z3, pose, gravity=False,
                                    wrench=rng.normal(scale=[500, 500, 2000, 50, 50, 20])))


@pytest.mark.parametrize("coords", Z3_POSES)
def test_sprint_z3_gravity_reactions_statically_determinate(z3, coords):
    pose = z3.pose(**coords)
    res = solve_static(z3, pose)
    expect = rigid_statics_3prs(pose, res.applied_wrench)
    scale = np.abs(expect).max()
    for i, limb in enumerate(z3.limbs):
        np.testing.assert_allclose(res.reactions[f"{limb.name}.S"].force, expect[i], atol=1e-6 * scale)


def test_sprint_z3_home_symmetry(z3):
    res = solve_static(z3, z3.pose())
    d = res.platform_displacement
    for k in (1, 2):                  # eps_py, eps_pz (m)
        assert abs(d[k]) <= 1e-10 * abs(d[0])
    for k in (3, 5):                  # xi_px, xi_pz (rad)
        assert abs(d[k]) <= 1e-10 * abs(d[4])
    M = np.diag([1.0, -1.0, 1.0])
    f2, f3 = res.reactions["limb2.S"].force, res.reactions["limb3.S"].force
    np.testing.assert_allclose(f3, M @ f2, atol=1e-9 * np.abs(f2).max())


def test_sprint_z3_file_matches_fixture(z3):
    # the fixture (built by hand from the paper) and the file describe the same robot: same
    # Cartesian stiffness at a pose
    fx = robot_3prs(n_elements=10, self_weight=False)
    for coords in (dict(), dict(psi=1.2, theta=0.4, p_z=0.85)):
        K_file = cartesian_stiffness(z3, z3.pose(**coords))
        K_fix = cartesian_stiffness(fx, pose_3prs(fx, coords.get("psi", 0.0), coords.get("theta", 0.0),
                                                  coords.get("p_z", 0.875)))
        np.testing.assert_allclose(K_file, K_fix, rtol=1e-6, atol=1e-6 * np.abs(K_fix).max())


@pytest.mark.parametrize("coords", [dict(), dict(x=0.2, y=-0.1, z=1.05), dict(x=-0.3, y=0.25, z=1.18),
                                    dict(x=0.1, y=0.3, z=1.12)])
def test_polishing_equilibrium(polishing, coords):
    pose = polishing.pose(**coords)
    rng = np.random.default_rng(3)
    _check_equilibrium(solve_static(polishing, pose))
    _check_equilibrium(solve_static(polishing, pose, gravity=False, wrench=rng.normal(scale=200, size=6),
                                    point=pose.p_base_reference + [0.0, 0.0, 0.432]))
    K = cartesian_stiffness(polishing, pose)
    assert np.abs(K - K.T).max() <= 1e-10 * np.abs(K).max()
    assert np.linalg.eigvalsh(K).min() > 0


# ----------------------------------------------------------------- OpenSees cross-check

def _opensees():
    try:
        from fe_reference.opensees_model import solve_opensees
        from fe_reference.opensees_model import import_opensees
        import_opensees()
    except Exception as err:  # pragma: no cover - optional dependency
        pytest.skip(f"openseespy not usable: {err}")
    return solve_opensees


@pytest.mark.parametrize("case", ["fixture_gravity", "fixture_wrench", "z3_file", "polishing_file"])
def test_against_opensees(case, request):
    solve_opensees = _opensees()
    if case.startswith("fixture"):
        robot = robot_3prs(n_elements=4, carriage_mass=6.0)
        pose = pose_3prs(robot, 0.8, 0.3, 0.86)
    elif case == "z3_file":
        robot = request.getfixturevalue("z3")
        pose = robot.pose(psi=0.8, theta=0.3, p_z=0.86)
    else:
        robot = request.getfixturevalue("polishing")
        pose = robot.pose(x=0.15, y=-0.1, z=1.1)
    kw = dict(gravity=False, wrench=[300.0, -200.0, 1500.0, 40.0, -30.0, 12.0]) \
        if case == "fixture_wrench" else dict(gravity=True)
    from fe_reference.fixed_legs import reference_model

    try:
        ref = solve_opensees(*reference_model(robot, pose), **kw)
    except ValueError as err:  # the reference refuses some geometries (e.g. a P joint's gap)
        pytest.skip(f"the OpenSees reference cannot model this robot: {err}")
    # exact couplings: agreement to round-off (1e-6 allows for OpenSees' own conditioning);
    # where the reference needs penalty springs (ratio 1e7 to the model's stiffest spring),
    # its error is of order 1e-7 of the response: compare to 1e-5
    tol = 1e-6 if ref.exact else 1e-5
    res = solve_static(robot, pose, **kw)
    d, dr = res.platform_displacement, ref.platform_displacement
    np.testing.assert_allclose(d[:3], dr[:3], rtol=0, atol=tol * np.abs(dr[:3]).max())
    np.testing.assert_allclose(d[3:], dr[3:], rtol=0, atol=tol * np.abs(dr[3:]).max())
    scale = max(np.abs(r.force).max() for r in res.reactions.values())
    for key, r in ref.reactions.items():
        if key not in res.reactions:  # the reference's own joints (a fixed-length leg's rod base)
            continue
        np.testing.assert_allclose(res.reactions[key].force, r.force, atol=tol * scale, err_msg=key)
        np.testing.assert_allclose(res.reactions[key].moment, r.moment, atol=tol * scale, err_msg=key)


def test_polishing_leg_spin_is_a_named_mechanism(polishing):
    # free the base U joint's rotation about the leg axis (rz of its spring frame) in leg 1:
    # the leg (cylinder and piston) spins freely about its axis
    import dataclasses

    from pkm_ked.errors import SolverError
    from pkm_ked.model.robot import SpringSet

    limbs = list(polishing.limbs)
    leg = limbs[0]
    jU = leg.joints[0]
    st = list(jU.springs.status)
    st[5] = "free"
    k = np.array(jU.springs.stiffness)
    k[5] = 0.0
    jU = dataclasses.replace(jU, springs=SpringSet(status=tuple(st), stiffness=k))
    limbs[0] = dataclasses.replace(leg, joints=(jU,) + leg.joints[1:])
    robot = dataclasses.replace(polishing, limbs=tuple(limbs))
    with pytest.raises(SolverError) as err:
        solve_static(robot, robot.pose())
    assert err.value.limbs == (leg.name,)
    assert "spins freely about its own axis" in str(err.value)
    assert f"{leg.name}.U rz" in str(err.value)
