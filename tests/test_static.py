"""Quasi-static solver: equilibrium, rigid statics, symmetry, reciprocity, condensation,
mesh convergence, mechanisms.

Sources of the expected values:
* equilibrium of every body (Newton's laws) to tolerances.equilibrium_rel of the load;
* the statically determinate reactions of the 3-PRS (validation_notes.md item 1): each
  massless PRS limb transmits at S a force along w and u only, 6 unknowns solved from the
  6 platform equations (tests/asm_fixtures.rigid_statics_3prs, built independently);
* mirror symmetry of the home pose about the base x-z plane and three-fold symmetry
  (validation_notes.md item 5);
* Maxwell-Betti reciprocity of a linear elastic structure; positive definiteness of the
  stiffness of a structure without mechanisms;
* Tong's theorem: Euler-Bernoulli (Hermite cubic) elements with consistent loads give exact
  nodal displacements for end loads, so one element per link already gives the converged
  platform deflection; a tapered link discretized into prismatic elements converges as 1/n^2
  (pkm_ked.elements.sections.tapered).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from asm_fixtures import Payload, pose_3prs, random_poses, rigid_statics_3prs, robot_3prs
from pkm_ked.assembly import assemble, reduce
from pkm_ked.solvers.condense import cartesian_stiffness, guyan, platform_stiffness
from pkm_ked.elements import sections
from pkm_ked.errors import SolverError
from pkm_ked.model.material import Material
from pkm_ked.model.robot import SpringSet
from pkm_ked.solvers.static import body_equilibrium, load_vector, solve_load, solve_static
from pkm_ked.tolerances import tolerances

EQ = tolerances.equilibrium_rel


def _load_norm(res):
    w = res.applied_wrench
    return max(np.linalg.norm(w[:3]), np.linalg.norm(w[3:]))


# ------------------------------------------------------------------------------ equilibrium

@pytest.mark.parametrize("pose_args", [(0.0, 0.0, 0.875), (0.7, 0.35, 0.80), (2.5, 0.6, 0.95),
                                       (4.0, 0.2, 0.78)])
def test_equilibrium_gravity_and_random_wrench(pose_args):
    rng = np.random.default_rng(abs(hash(pose_args)) % 2**32)
    robot = robot_3prs(n_elements=5, carriage_mass=8.0, gravity=(9.81, 0.0, 0.0),
                       payloads=(Payload("tool", 15.0, [0.02, 0.01, -0.12], np.diag([0.2, 0.2, 0.1])),))
    pose = pose_3prs(robot, *pose_args)
    for kw in (dict(gravity=True),
               dict(gravity=False, wrench=rng.normal(scale=[500, 500, 2000, 50, 50, 20])),
               dict(gravity=[0.0, 3.0, -9.81], wrench=rng.normal(scale=300, size=6),
                    point=pose.p_base_reference + rng.normal(scale=0.1, size=3))):
        res = solve_static(robot, pose, **kw)
        scale = _load_norm(res)
        assert res.equilibrium_residual <= EQ * scale
        assert res.equilibrium_force_residual <= EQ * scale
        assert res.equilibrium_moment_residual <= EQ * scale * 1.0
        # every body, limbs included
        assert res.max_body_residual <= EQ * res.load_scale
        assert set(res.body_residuals) == {"platform"} | {f"limb{i}.{n}" for i in (1, 2, 3)
                                                          for n in ("carriage", "body")}


def test_applied_wrench_is_platform_load_about_reference():
    robot = robot_3prs(n_elements=2, platform_com=(0.01, 0.02, -0.05),
                       payloads=(Payload("tool", 20.0, [0.0, 0.0, -0.1]),))
    pose = pose_3prs(robot, 0.3, 0.2, 0.9)
    g = np.array([0.0, 0.0, -9.81])
    w_ext = np.array([10.0, -20.0, 30.0, 1.0, 2.0, 3.0])
    point = pose.p_base_reference + np.array([0.0, 0.1, -0.2])
    res = solve_static(robot, pose, gravity=g, wrench=w_ext, point=point)
    R0, o, ref = pose.R_base_platform, pose.p_base_platform, pose.p_base_reference
    expect = np.zeros(6)
    for m, c in ((robot.platform.mass, robot.platform.center_of_mass), (20.0, [0.0, 0.0, -0.1])):
        f = m * g
        expect += np.concatenate([f, np.cross(o + R0 @ np.asarray(c) - ref, f)])
    expect += np.concatenate([w_ext[:3], w_ext[3:] + np.cross(point - ref, w_ext[:3])])
    np.testing.assert_allclose(res.applied_wrench, expect, rtol=1e-13, atol=1e-10)


# --------------------------------------------------------------------------- rigid statics

def _massless(**kw):
    return robot_3prs(platform_mass=0.0, self_weight=False, carriage_mass=0.0, **kw)


def _scale_stiffness(robot, rng):
    """Every spring and the beams' EA, EI (both), GJ multiplied by independent random factors
    in [0.1, 10], per limb and per direction."""
    limbs = []
    for limb in robot.limbs:
        joints = []
        for j in limb.joints:
            f = 10.0 ** rng.uniform(-1, 1, size=6)
            k = np.where(np.array(j.springs.status) == "spring", j.springs.stiffness * f, j.springs.stiffness)
            joints.append(dataclasses.replace(j, springs=SpringSet(status=j.springs.status, stiffness=k)))
        links = []
        for link in limb.links:
            if hasattr(link, "sections"):
                secs = []
                for s in link.sections:
                    a, iy, iz, jj = 10.0 ** rng.uniform(-1, 1, size=4)
                    secs.append(sections.general(A=s.A * a, Iy=s.Iy * iy, Iz=s.Iz * iz, J=s.J * jj))
                e = 10.0 ** rng.uniform(-1, 1)
                mat = Material(E=link.material.E * e, nu=0.3, rho=link.material.rho)
                link = dataclasses.replace(link, sections=tuple(secs), material=mat)
            links.append(link)
        limbs.append(dataclasses.replace(limb, joints=tuple(joints), links=tuple(links)))
    return dataclasses.replace(robot, limbs=tuple(limbs))


@pytest.mark.parametrize("pose_args", [(0.0, 0.0, 0.875), (1.1, 0.5, 0.82), (3.7, 0.25, 0.93)])
def test_rigid_statics_reactions_are_statically_determinate(pose_args):
    rng = np.random.default_rng(7)
    robot = _massless(n_elements=3)
    pose = pose_3prs(robot, *pose_args)
    wrench = rng.normal(scale=[800, 800, 3000, 100, 100, 40])
    res = solve_static(robot, pose, gravity=False, wrench=wrench)
    expect = rigid_statics_3prs(pose, wrench)
    scale = np.abs(expect).max()
    for i in range(3):
        r = res.reactions[f"limb{i + 1}.S"]
        np.testing.assert_allclose(r.force, expect[i], rtol=0, atol=1e-6 * scale)
        np.testing.assert_allclose(r.moment, 0.0, atol=1e-9 * scale)
        # no force along v in the limb frame (the free R axis carries no moment)
        assert abs(r.force_local[1]) <= 1e-9 * scale
        # the limb is massless: R transmits the same force, and the moment of it about C
        rR = res.reactions[f"limb{i + 1}.R"]
        B, C = r.point, rR.point
        np.testing.assert_allclose(rR.force, r.force, atol=1e-9 * scale)
        np.testing.assert_allclose(rR.moment, np.cross(B - C, r.force), atol=1e-9 * scale)
    # scale every spring and EA, EI, GJ randomly: the same reactions, other deflections
    for trial in range(3):
        scaled = _scale_stiffness(robot, rng)
        res2 = solve_static(scaled, pose, gravity=False, wrench=wrench)
        for key, r in res.reactions.items():
            np.testing.assert_allclose(res2.reactions[key].force, r.force, rtol=0, atol=1e-6 * scale)
            np.testing.assert_allclose(res2.reactions[key].moment, r.moment, rtol=0, atol=1e-6 * scale)
        d1, d2 = res.platform_displacement, res2.platform_displacement
        assert np.linalg.norm(d1 - d2) > 0.05 * np.linalg.norm(d1)


# ---------------------------------------------------------------------------------- symmetry

MIRROR_T = np.diag([1.0, -1.0, 1.0])        # reflection y -> -y of a vector
MIRROR_R = -MIRROR_T                         # of a pseudo-vector (rotation, moment)


def test_home_pose_mirror_symmetry_and_zero_components():
    # gravity along x at the home pose; limbs 2 and 3 are mirror images about the x-z plane
    robot = robot_3prs(n_elements=6, gravity=(9.81, 0.0, 0.0), carriage_mass=5.0)
    pose = pose_3prs(robot, 0.0, 0.0, 0.875)
    res = solve_static(robot, pose)
    d = res.platform_displacement
    # validation_notes item 5: eps_py = xi_px = xi_pz = 0 (mirror) and eps_pz = 0 (three-fold)
    assert d[0] > 0 and abs(d[4]) > 0
    for k in (1, 2):
        assert abs(d[k]) <= 1e-10 * abs(d[0]), (k, d)
    for k in (3, 5):
        assert abs(d[k]) <= 1e-10 * abs(d[4]), (k, d)
    n2, n3 = res.nodes["limb2"], res.nodes["limb3"]
    np.testing.assert_allclose(n3.positions, n2.positions @ MIRROR_T, atol=1e-15)
    scale_t = np.abs(n2.displacements[:, :3]).max()
    scale_r = np.abs(n2.displacements[:, 3:]).max()
    np.testing.assert_allclose(n3.displacements[:, :3], n2.displacements[:, :3] @ MIRROR_T, atol=1e-10 * scale_t)
    np.testing.assert_allclose(n3.displacements[:, 3:], n2.displacements[:, 3:] @ MIRROR_R, atol=1e-10 * scale_r)
    fs = max(np.abs(r.force).max() for r in res.reactions.values())
    for j in ("P", "R", "S"):
        r2, r3 = res.reactions[f"limb2.{j}"], res.reactions[f"limb3.{j}"]
        np.testing.assert_allclose(r3.force, MIRROR_T @ r2.force, atol=1e-10 * fs)
        np.testing.assert_allclose(r3.moment, MIRROR_R @ r2.moment, atol=1e-10 * fs)
    # limb 1 lies in the mirror plane: its y forces and x, z moments vanish
    r1 = res.reactions["limb1.S"]
    assert abs(r1.force[1]) <= 1e-10 * fs


def test_three_fold_symmetry_rotating_the_load():
    # at the home pose, rotating the load by 120 deg about z rotates the response
    robot = robot_3prs(n_elements=3, gravity=(0, 0, 0))
    pose = pose_3prs(robot)
    w = np.array([300.0, -120.0, 900.0, 40.0, -25.0, 10.0])
    c, s = np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    r1 = solve_static(robot, pose, gravity=False, wrench=w)
    r2 = solve_static(robot, pose, gravity=False, wrench=np.concatenate([Rz @ w[:3], Rz @ w[3:]]))
    d1, d2 = r1.platform_displacement, r2.platform_displacement
    np.testing.assert_allclose(d2[:3], Rz @ d1[:3], atol=1e-10 * np.abs(d1[:3]).max())
    np.testing.assert_allclose(d2[3:], Rz @ d1[3:], atol=1e-10 * np.abs(d1[3:]).max())
    np.testing.assert_allclose(r2.reactions["limb2.S"].force, Rz @ r1.reactions["limb1.S"].force,
                               atol=1e-9 * np.abs(r1.reactions["limb1.S"].force).max())


# ------------------------------------------------------------ compliance, reciprocity, Guyan

@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cartesian_compliance_symmetric_positive_definite(seed):
    rng = np.random.default_rng(seed)
    robot = robot_3prs(n_elements=3)
    for psi, theta, pz in random_poses(rng, 2):
        pose = pose_3prs(robot, psi, theta, pz)
        a = assemble(robot, pose)
        sysr = reduce(a)
        U = np.column_stack([sysr.solve(a.wrench_load(np.eye(6)[k]))[:6] for k in range(6)])
        # Maxwell-Betti: displacement dof i under unit load j = displacement j under load i
        assert np.abs(U - U.T).max() <= 1e-10 * np.abs(U).max()
        assert np.linalg.eigvalsh(0.5 * (U + U.T)).min() > 0
        K = cartesian_stiffness(robot, pose)
        np.testing.assert_allclose(K @ U, np.eye(6), atol=1e-8)
        assert np.linalg.eigvalsh(K).min() > 0


def test_maxwell_betti_with_loads_on_limb_nodes():
    rng = np.random.default_rng(3)
    robot = robot_3prs(n_elements=4)
    pose = pose_3prs(robot, 0.9, 0.45, 0.83)
    a = assemble(robot, pose)
    sysr = reduce(a)
    # two loads on limb nodes and one on the platform away from the reference point
    loads = [("limb1.body", 2), ("limb3.body", 4), ("limb2.carriage", 0), ("platform", 0)]
    Fs, dofs = [], []
    for key, node in loads:
        w = rng.normal(size=6)
        Fs.append(a.nodal_load(key, node, w))
        dofs.append(a.body(key).node_dof(node))
    Fs.append(a.wrench_load(rng.normal(size=6), pose.p_base_reference + [0.1, -0.05, 0.02]))
    U = [sysr.solve(F) for F in Fs]
    W = np.array([[Fs[i] @ U[j] for j in range(len(Fs))] for i in range(len(Fs))])
    # work of load i on the displacements of load j equals work of j on those of i
    assert np.abs(W - W.T).max() <= 1e-10 * np.abs(W).max()


def test_cartesian_stiffness_at_a_point_is_inverse_of_compliance_there():
    robot = robot_3prs(n_elements=2)
    pose = pose_3prs(robot, 0.4, 0.3, 0.9)
    point = pose.p_base_reference + np.array([0.05, -0.1, -0.25])   # a tool tip
    K_p = cartesian_stiffness(robot, pose, point=point)
    C = np.zeros((6, 6))
    for k in range(6):
        res = solve_static(robot, pose, gravity=False, wrench=np.eye(6)[k], point=point)
        d = res.platform_displacement
        # displacement of the platform at the point: u_p = u_ref + theta x (p - ref)
        C[:, k] = np.concatenate([d[:3] + np.cross(d[3:], point - pose.p_base_reference), d[3:]])
    np.testing.assert_allclose(K_p @ C, np.eye(6), atol=1e-8)
    np.testing.assert_allclose(K_p, K_p.T, rtol=0, atol=1e-10 * np.abs(K_p).max())


def test_guyan_exact_for_statics_and_mass_reduction():
    robot = robot_3prs(n_elements=3)
    pose = pose_3prs(robot, 2.0, 0.3, 0.85)
    a = assemble(robot, pose)
    sysr = reduce(a)
    K_ref = platform_stiffness(sysr)
    g = guyan(sysr.K_r, np.arange(6), M=sysr.Z.T @ a.M @ sysr.Z)
    np.testing.assert_allclose(g.K, K_ref, rtol=1e-12, atol=1e-12 * np.abs(K_ref).max())
    # T maps a platform displacement to the statically consistent field: applying K_r T gives
    # loads on the masters only
    r = sysr.K_r @ g.T
    assert np.abs(r[6:]).max() <= 1e-8 * np.abs(r[:6]).max()
    assert np.linalg.eigvalsh(g.M).min() > 0


# ---------------------------------------------------------------------------- convergence

def test_one_euler_bernoulli_element_is_exact_for_end_loads():
    wrench = np.array([400.0, -300.0, 2500.0, 60.0, -40.0, 15.0])
    pose_args = (0.8, 0.4, 0.86)
    ref = None
    for n in (1, 2, 5, 12):
        robot = _massless(n_elements=n)
        d = solve_static(robot, pose_3prs(robot, *pose_args), gravity=False, wrench=wrench).platform_displacement
        ref = d if ref is None else ref
        np.testing.assert_allclose(d, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_euler_bernoulli_nodal_exact_under_self_weight_too():
    # consistent loads of a uniform line load: EB nodal values are exact (Tong), so the
    # platform deflection under the limbs' own weight does not depend on the mesh either
    ds = []
    for n in (1, 3, 8):
        robot = robot_3prs(n_elements=n, platform_mass=0.0, gravity=(9.81, 0, 0))
        ds.append(solve_static(robot, pose_3prs(robot, 0.5, 0.3, 0.9)).platform_displacement)
    for d in ds[1:]:
        np.testing.assert_allclose(d, ds[0], rtol=1e-9, atol=1e-12 * np.abs(ds[0]).max())


def _tapered_robot(n):
    # limb body tapering from a 140 x 110 mm box at C to 80 x 60 mm at B (wall 8 mm)
    def sec(s):
        return sections.hollow_rectangle(0.140 - 0.06 * s, 0.110 - 0.05 * s, 0.008)
    return robot_3prs(sections_per_element=sections.tapered(sec, n), platform_mass=0.0,
                      self_weight=False)


def test_tapered_link_converges_quadratically():
    wrench = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    wrench[:3] = [1500.0, 500.0, -2000.0]
    wrench[3:] = [50.0, 80.0, 10.0]
    pose_args = (0.3, 0.5, 0.85)
    ds = {}
    for n in (2, 4, 8, 16, 32):
        robot = _tapered_robot(n)
        ds[n] = solve_static(robot, pose_3prs(robot, *pose_args), gravity=False, wrench=wrench).platform_displacement
    errs = [np.linalg.norm(ds[n] - ds[2 * n]) for n in (2, 4, 8, 16)]
    rates = [np.log2(errs[i] / errs[i + 1]) for i in range(3)]
    assert all(1.8 < r < 2.2 for r in rates), rates
    # Richardson: the error of the 32-element mesh is about errs[-1] / 3, below 1e-3 relative
    assert errs[-1] / 3 < 1e-3 * np.linalg.norm(ds[32])


def test_curvature18_and_timoshenko_close_to_euler_bernoulli():
    # the three element kinds model the same slender box; they agree to the shear effect
    # (Timoshenko) and to the mesh error of the curvature element
    wrench = np.array([600.0, -200.0, 1800.0, 30.0, 20.0, -10.0])
    out = {}
    for kind in ("euler-bernoulli", "timoshenko", "curvature-18"):
        robot = _massless(n_elements=4, element=kind)
        res = solve_static(robot, pose_3prs(robot, 0.6, 0.3, 0.9), gravity=False, wrench=wrench)
        assert res.max_body_residual <= EQ * res.load_scale
        out[kind] = res.platform_displacement
    eb = out["euler-bernoulli"]
    np.testing.assert_allclose(out["curvature-18"], eb, rtol=1e-6, atol=1e-6 * np.abs(eb).max())
    assert np.linalg.norm(out["timoshenko"] - eb) < 0.05 * np.linalg.norm(eb)
    assert np.linalg.norm(out["timoshenko"]) > np.linalg.norm(eb)   # shear adds compliance


# ------------------------------------------------------------------------------ mechanisms

def test_mechanism_spinning_limb_names_the_limb():
    # free the R joint's rotation about w (the limb axis) in limb 2: with the S rotations
    # free, limb 2's body spins about C2B2 with no resistance
    robot = robot_3prs(n_elements=3)
    limbs = list(robot.limbs)
    jR = limbs[1].joints[1]
    st = list(jR.springs.status)
    st[5] = "free"
    k = np.array(jR.springs.stiffness)
    k[5] = 0.0
    jR = dataclasses.replace(jR, springs=SpringSet(status=tuple(st), stiffness=k))
    limbs[1] = dataclasses.replace(limbs[1], joints=(limbs[1].joints[0], jR, limbs[1].joints[2]))
    robot = dataclasses.replace(robot, limbs=tuple(limbs))
    with pytest.raises(SolverError) as err:
        solve_static(robot, pose_3prs(robot, 0.3, 0.2, 0.9))
    msg = str(err.value)
    assert "limb 'limb2'" in msg and "limb2.body" in msg
    assert "spins freely about its own axis" in msg
    assert "limb2.R rz" in msg      # the hint names the spring direction about the axis
    assert err.value.limbs == ("limb2",)


def test_mechanism_every_limb_spinning():
    robot = robot_3prs(n_elements=2, R_override={"rz": ("free", 0.0)})
    with pytest.raises(SolverError) as err:
        cartesian_stiffness(robot, pose_3prs(robot))
    assert set(err.value.limbs) == {"limb1", "limb2", "limb3"}


def test_mechanism_platform_free_translation():
    # P joints free along their axis (z): the carriages and the platform slide along z
    robot = robot_3prs(n_elements=2, P_override={"tz": ("free", 0.0)})
    with pytest.raises(SolverError, match="mechanism") as err:
        solve_static(robot, pose_3prs(robot))
    assert "hint" in str(err.value)


def test_bad_inputs_raise_not_nan():
    robot = robot_3prs(n_elements=2)
    pose = pose_3prs(robot)
    with pytest.raises(SolverError):
        solve_static(robot, pose, wrench=[1.0, np.nan, 0, 0, 0, 0])
    with pytest.raises(SolverError):
        solve_static(robot, pose, wrench=[1.0, 2.0])
    with pytest.raises(SolverError):
        solve_static(robot, pose, gravity=[0, 0, np.inf])
    a = assemble(robot, pose)
    with pytest.raises(SolverError):
        solve_load(a, np.full(a.n_dofs, np.nan))


# ------------------------------------------------------------------------- result objects

def test_result_views():
    robot = robot_3prs(n_elements=2)
    res = solve_static(robot, pose_3prs(robot, 0.2, 0.1, 0.9))
    d = json.loads(json.dumps(res.to_dict()))
    assert set(d) >= {"platform_displacement", "reactions", "equilibrium_residual_N"}
    assert set(d["reactions"]["limb1.S"]) == {"force", "moment", "force_local", "moment_local"}
    txt = res.format_table()
    for unit in ("µm", "µrad", "N·m", "limb3.S"):
        assert unit in txt
    r = res.reactions["limb2.R"]
    np.testing.assert_allclose(r.R_base_joint @ r.force_local, r.force, atol=1e-9)
    np.testing.assert_allclose(r.R_base_joint @ r.moment_local, r.moment, atol=1e-9)
    nodes = res.nodes["limb1"]
    assert nodes.positions.shape == (1 + 3, 3) and nodes.displacements.shape == (4, 6)
    assert nodes.labels[0] == "limb1.carriage[0]" and nodes.labels[-1] == "limb1.body[2]"


def test_body_equilibrium_audits_given_reactions():
    # the solver's reactions balance every body; perturbing one S reaction unbalances
    # exactly the platform and that limb's body by the perturbation
    robot = robot_3prs(n_elements=2)
    pose = pose_3prs(robot)
    a = assemble(robot, pose)
    F = load_vector(a, gravity=True)
    res = solve_load(a, F)
    table = {k: r.wrench for k, r in res.reactions.items()}
    table["limb1.S"] = table["limb1.S"] + np.array([0, 0, 100.0, 0, 0, 0])
    out = body_equilibrium(a, table, F)
    assert out["platform"].force[2] == pytest.approx(100.0)
    assert out["limb1.body"].force[2] == pytest.approx(-100.0)
    assert out["limb2.body"].norm < 1e-6


def test_fine_mesh_is_not_a_mechanism():
    # the mechanism test is kinematic (rigid body motions leaving every joint unstretched),
    # so a fine mesh (small LDL^T pivots, ~1/n^3) is not mistaken for one
    robot = _massless(n_elements=400)
    pose = pose_3prs(robot, 0.5, 0.3, 0.9)
    a = assemble(robot, pose)
    s = reduce(a)
    assert s.pivot_ratio < 1e-8          # small pivots, yet no zero-energy mode
    w = np.array([300.0, 200.0, -1000.0, 10.0, 20.0, 5.0])
    res = solve_load(a, load_vector(a, gravity=False, wrench=w), s)
    ref = solve_static(_massless(n_elements=1), pose_3prs(_massless(n_elements=1), 0.5, 0.3, 0.9),
                       gravity=False, wrench=w)
    # round-off grows with the condition number (~n^4 for n elements per link): 1e-6 here
    np.testing.assert_allclose(res.platform_displacement, ref.platform_displacement, rtol=0,
                               atol=1e-6 * np.abs(ref.platform_displacement).max())
    # the equilibrium residual carries the same round-off (measured 1e-7 of the load here)
    assert res.max_body_residual <= 1e-6 * res.load_scale


def test_mechanism_s_s_link_spins():
    # all three rotations of the R joint free: the body hangs between two spherical joints
    # and spins about its axis in every limb (three modes, one per limb); and the platform on
    # three S-S links of fixed length keeps 6 - 3 = 3 freedoms: six modes in all
    free = {d: ("free", 0.0) for d in ("rx", "ry", "rz")}
    robot = robot_3prs(n_elements=2, R_override=free)
    with pytest.raises(SolverError) as err:
        solve_static(robot, pose_3prs(robot, 0.2, 0.3, 0.9))
    msg = str(err.value)
    assert "6 zero-energy modes" in msg
    assert msg.count("spins freely about its own axis") == 3
    assert set(err.value.limbs) == {"limb1", "limb2", "limb3"}
