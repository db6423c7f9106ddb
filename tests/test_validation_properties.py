"""Property-based checks of the Sprint Z3 validation's claims (hypothesis, ~20 examples each):
for random springs, sections and load magnitudes the symmetric zeros, eps_pz = 0, the audit's
verdicts on Tables 3-4, the determinacy of the reactions and their linearity in the load hold.
Source of the tables: /work/shared/papers/sprint_z3_3PRS_elastodynamics.txt."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from pkm_ked.validation.audit import audit_reactions, determinate_reactions, platform_load, read_reaction_table
from pkm_ked.solvers.static import solve_static
from pkm_ked.topology import load_robot
from pkm_ked.validation.identify import vary

ROOT = Path(__file__).resolve().parents[1]
ROBOT = load_robot(str(ROOT / "robots" / "sprint_z3_massless_limbs.yaml"))
HOME = ROBOT.pose()
T3 = read_reaction_table(ROOT / "validation" / "sprint_z3" / "table3.csv")
T4 = read_reaction_table(ROOT / "validation" / "sprint_z3" / "table4.csv")

scales = st.floats(min_value=0.1, max_value=10.0)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spring=scales, ei=scales, section=scales, mass=st.floats(min_value=10.0, max_value=1000.0),
       com_z=st.floats(min_value=-0.5, max_value=0.5))
@example(spring=1.0, ei=9.0, section=2.0, mass=10.0, com_z=0.40625)  # ry nearly 0 here
def test_symmetry_determinacy_and_verdicts(spring, ei, section, mass, com_z):
    robot = vary(ROBOT, spring_scale=spring, ei_scale=ei, section_scale=section, mass=mass,
                 center_of_mass=[0.0, 0.0, com_z])
    res = solve_static(robot, HOME)
    d = res.platform_displacement
    # mirror-odd components and eps_pz vanish (D3, load along x)
    scale_t = abs(d[0])
    # round-off in the rotations scales with the whole solution, not with ry alone: ry
    # vanishes at the centre-of-mass height where the load's moment and the limbs' balance
    # (a drawn com_z = 0.406 m gave ry = 6.9e-9 rad with rx = 1.5e-17 rad); r_p, the
    # platform joints' radius, turns the translation into a rotation scale
    r_p = max(float(np.linalg.norm(limb.platform_origin.xyz)) for limb in robot.limbs)
    scale_r = max(abs(d[4]), scale_t / r_p)
    assert abs(d[1]) < 1e-9 * scale_t and abs(d[2]) < 1e-9 * scale_t
    assert abs(d[3]) < 1e-9 * scale_r and abs(d[5]) < 1e-9 * scale_r
    # reactions are the rigid determinate ones, whatever the stiffness
    load = platform_load(robot, HOME)
    det = determinate_reactions(robot, HOME, load)
    for name, F in det.items():
        assert np.allclose(res.reactions[f"{name}.S"].force, F, atol=1e-8 * np.linalg.norm(load.force) + 1e-9)
    # the verdicts on the published tables do not depend on the stiffness or the load magnitude:
    # the z balance defect is the table's own sum, the moment defect the table's own lever
    a3 = audit_reactions(robot, HOME, T3)
    w_z = HOME.limb("limb1").R_base_limb[2, 2]
    assert -a3["platform.F_z"].residual / w_z == pytest.approx(-308.5, abs=0.01)
    assert not a3.passed
    a4 = audit_reactions(robot, HOME, T4, signs=(1, -1))
    assert abs(a4["limb2.M_v"].residual) == pytest.approx(0.55 * 1007.6 - 423.2027, abs=0.01)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(factor=st.floats(min_value=0.05, max_value=20.0), spring=scales,
       psi=st.floats(min_value=0.0, max_value=6.28), theta=st.floats(min_value=0.0, max_value=0.69))
def test_reactions_scale_linearly_with_the_load(factor, spring, psi, theta):
    robot = vary(ROBOT, spring_scale=spring)
    pose = robot.pose(psi=psi, theta=theta, p_z=0.875)
    r1 = solve_static(robot, pose)
    r2 = solve_static(robot, pose, gravity=factor * np.asarray(robot.gravity))
    scale = max(np.linalg.norm(r.wrench) for r in r1.reactions.values())
    for k, r in r1.reactions.items():
        assert np.allclose(r2.reactions[k].wrench, factor * r.wrench, atol=1e-9 * factor * scale + 1e-9)
    assert np.allclose(r2.platform_displacement, factor * r1.platform_displacement,
                       atol=1e-9 * factor * np.abs(r1.platform_displacement).max())
