"""The reaction-table audit (pkm_ked.validation.audit) on self-consistent tables and on the Sprint Z3
paper's Tables 3 and 4 (/work/shared/papers/sprint_z3_3PRS_elastodynamics.txt).

The geometry here is the paper's own (Eqs. (1)-(5), pkm_ked.validation.paper_geometry), so
these tests do not depend on the library's pose solver; test_validation_sprint_z3.py repeats
the key checks with the library's kinematics and static solver.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pkm_ked.validation.audit import (audit_reactions, audit_readings,
                           determinate_reactions, platform_load, read_reaction_table,
                           table_from_reactions)
from pkm_ked.topology import load_robot
from pkm_ked.validation.paper_geometry import paper_pose

ROOT = Path(__file__).resolve().parents[1]
TABLES = ROOT / "validation" / "sprint_z3"


@pytest.fixture(scope="module")
def robot():
    return load_robot(str(ROOT / "robots" / "sprint_z3_massless_limbs.yaml"))


@pytest.fixture(scope="module")
def home():
    return paper_pose(0.0, 0.0, 0.875)


def test_read_tables_keep_labels_and_rounding():
    t3 = read_reaction_table(TABLES / "table3.csv")
    assert t3.joint == "S" and t3.frame == "limb" and t3.acting_on == "limb"
    assert t3.limbs == ("limb1", "limb2", "limb3")
    assert t3.labels[:3] == ("f_Bix", "f_Biy", "f_Biz")
    assert t3.force[0, 2] == 4240.5 and t3.force[1, 0] == -1007.6
    assert t3.half_ulp[0, 2] == pytest.approx(0.05)
    t4 = read_reaction_table(TABLES / "table4.csv")
    assert t4.joint == "R" and t4.moment[1, 1] == -423.2027
    assert not t4.given[:, 3].any() and t4.given[:, 4].all()


@pytest.mark.parametrize("frame", ["limb", "base"])
@pytest.mark.parametrize("acting_on", ["limb", "platform"])
@pytest.mark.parametrize("pose_args", [(0.0, 0.0, 0.875), (0.7, 0.5, 0.80), (4.0, 0.3, 0.95)])
def test_self_consistent_tables_pass(robot, frame, acting_on, pose_args):
    pose = paper_pose(*pose_args)
    load = platform_load(robot, pose, center_of_mass=[0.01, -0.02, -0.15])
    F = determinate_reactions(robot, pose, load)
    reactions = {}
    for name, f in F.items():
        ls = pose.limb(name)
        pS, pR = ls.joints[-1].p_base, ls.joints[1].p_base
        reactions[f"{name}.S"] = SimpleNamespace(force=f, moment=np.zeros(3))
        reactions[f"{name}.R"] = SimpleNamespace(force=f, moment=np.cross(pS - pR, f))
    tS = table_from_reactions(reactions, pose, "S", frame=frame, acting_on=acting_on)
    tR = table_from_reactions(reactions, pose, "R", frame=frame, acting_on=acting_on)
    for tables in ([tS], [tR], [tS, tR]):
        res = audit_reactions(robot, pose, tables, load=load)
        assert res.passed, res.format()
        assert res.max_residual() < 1e-9 * np.linalg.norm(load.force) * 10
    # a wrong reading of a consistent table fails
    other = "platform" if acting_on == "limb" else "limb"
    assert not audit_reactions(robot, pose, [tS], acting_on=other, load=load).passed


def test_table3_violates_platform_equilibrium(robot, home):
    t3 = read_reaction_table(TABLES / "table3.csv")
    res = audit_reactions(robot, home, t3)
    assert not res.passed
    w_z = home.limb("limb1").R_base_limb[2, 2]
    # z balance: sum of the S forces on the platform along z; divided by the limb axes'
    # common z component it is minus the axial balance f_w1 + f_w2 + f_w3 of the table
    axial_defect = -res["platform.F_z"].residual / w_z
    assert axial_defect == pytest.approx(4240.5 - 2 * 2274.5, abs=0.01)  # -308.5 N
    assert abs(res["platform.F_z"].residual) > 100 * res["platform.F_z"].rounding_bound
    # the x balance fails too, by more
    assert abs(res["platform.F_x"].residual) > 1000.0
    # the symmetric equations hold (the table is mirror symmetric)
    for name in ("platform.F_y", "platform.M_x", "platform.M_z"):
        assert not res[name].violated(res.tol)


def test_table3_inconsistent_under_every_reading(robot, home):
    t3 = read_reaction_table(TABLES / "table3.csv")
    rr = audit_readings(robot, home, t3)
    assert len(rr.readings) == (8 + 2) * 6
    # whatever the frame, signs, side, gravity axis and centre of mass: > 1 kN
    assert rr.min_force_residual > 1000.0


def test_table4_moment_violates_limb_equilibrium(robot, home):
    t4 = read_reaction_table(TABLES / "table4.csv")
    res = audit_reactions(robot, home, t4)
    l = 0.55
    lever_moment = l * 1007.6  # 554.18 N*m: what a massless limb's R joint must carry
    assert abs(res["limb2.M_v"].residual) == pytest.approx(423.2027 + lever_moment, abs=0.01)
    rr = audit_readings(robot, home, t4)
    best = min(abs(r.audit["limb2.M_v"].residual) for r in rr.readings)
    assert best == pytest.approx(lever_moment - 423.2027, abs=0.01)  # 131.0 N*m at best
    # torsion about the limb axis and the moment about u vanish, as the table says
    assert not res["limb2.M_w"].violated(res.tol) and not res["limb1.M_v"].violated(res.tol)


def test_tables_3_and_4_agree_with_each_other(robot, home):
    """Table 4's forces are minus Table 3's: the limb force balance holds."""
    t3 = read_reaction_table(TABLES / "table3.csv")
    t4 = read_reaction_table(TABLES / "table4.csv")
    res = audit_reactions(robot, home, [t3, t4])
    for limb in ("limb1", "limb2", "limb3"):
        for ax in "uvw":
            assert not res[f"{limb}.F_{ax}"].violated(res.tol)


def test_determinate_reactions_are_the_rigid_solution(robot, home):
    load = platform_load(robot, home)
    F = determinate_reactions(robot, home, load)
    # on the limb, limb frame: f_u = -+ m g / sqrt(3) on limbs 2, 3; no axial force
    f2 = -(home.limb("limb2").R_base_limb.T @ F["limb2"])
    assert f2[0] == pytest.approx(-178.65 * 9.81 / np.sqrt(3), rel=1e-12)
    assert abs(f2[2]) < 1e-9
    total = sum(F.values()) + load.force
    assert np.allclose(total, 0, atol=1e-9)


def test_load_scaling_is_linear(robot, home):
    load = platform_load(robot, home, center_of_mass=[0, 0, -0.1])
    F1 = determinate_reactions(robot, home, load)
    F3 = determinate_reactions(robot, home, load.scaled(3.0))
    for k in F1:
        assert np.allclose(F3[k], 3.0 * F1[k], rtol=1e-12, atol=1e-9)
