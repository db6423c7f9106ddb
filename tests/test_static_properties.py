"""Property tests (hypothesis) of the static solver over random 3-PRS variants, poses and
loads: equilibrium of every body, statically determinate reactions of massless limbs
(validation_notes.md item 1), Maxwell-Betti reciprocity, compliance = inverse stiffness.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from asm_fixtures import Payload, pose_3prs, rigid_statics_3prs, robot_3prs
from pkm_ked.assembly import assemble, reduce
from pkm_ked.solvers.condense import platform_stiffness
from pkm_ked.elements import sections
from pkm_ked.solvers.static import load_vector, solve_load
from pkm_ked.tolerances import tolerances

SETTINGS = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])

poses = st.tuples(st.floats(0.0, 2 * np.pi), st.floats(0.0, np.radians(40)), st.floats(0.775, 0.975))
factors = st.floats(-1.0, 1.0).map(lambda x: 10.0 ** x)
wrenches = st.lists(st.floats(-2000.0, 2000.0), min_size=6, max_size=6).map(np.array)
kinds = st.sampled_from(["euler-bernoulli", "timoshenko", "curvature-18"])


@st.composite
def robots(draw, massless=False):
    kind = draw(kinds)
    n = draw(st.integers(1, 5))
    width, height = draw(st.floats(0.05, 0.15)), draw(st.floats(0.05, 0.15))
    wall = draw(st.floats(0.004, 0.02))
    sec = sections.hollow_rectangle(width, height, min(wall, 0.45 * min(width, height)))
    kw = dict(n_elements=n, element=kind, section=sec, k_scale_R=draw(factors), k_scale_S=draw(factors))
    if massless:
        kw.update(platform_mass=0.0, self_weight=False, carriage_mass=0.0)
    else:
        kw.update(platform_mass=draw(st.floats(0.0, 300.0)), carriage_mass=draw(st.floats(0.0, 20.0)),
                  platform_com=draw(st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3)),
                  payloads=(Payload("p", draw(st.floats(0.0, 50.0)),
                                    draw(st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3))),))
    return robot_3prs(**kw)


@SETTINGS
@given(robot=robots(), pose=poses, wrench=wrenches,
       g=st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3))
def test_every_body_in_equilibrium(robot, pose, wrench, g):
    p = pose_3prs(robot, *pose)
    a = assemble(robot, p)
    res = solve_load(a, load_vector(a, gravity=np.array(g), wrench=wrench))
    assert res.max_body_residual <= tolerances.equilibrium_rel * max(res.load_scale, 1e-300)


@SETTINGS
@given(robot=robots(massless=True), pose=poses, wrench=wrenches)
def test_massless_limbs_statically_determinate(robot, pose, wrench):
    p = pose_3prs(robot, *pose)
    a = assemble(robot, p)
    res = solve_load(a, load_vector(a, gravity=False, wrench=wrench))
    expect = rigid_statics_3prs(p, wrench)
    scale = max(np.abs(expect).max(), 1e-9)
    for i in range(3):
        np.testing.assert_allclose(res.reactions[f"limb{i + 1}.S"].force, expect[i], atol=1e-6 * scale)


@SETTINGS
@given(robot=robots(), pose=poses, seed=st.integers(0, 2**31 - 1))
def test_reciprocity_and_compliance(robot, pose, seed):
    rng = np.random.default_rng(seed)
    a = assemble(robot, pose_3prs(robot, *pose))
    s = reduce(a)
    bodies = [b for b in a.bodies]
    F = []
    for _ in range(3):
        b = bodies[rng.integers(len(bodies))]
        F.append(a.nodal_load(b.key, int(rng.integers(b.n_nodes)), rng.normal(size=6)))
    U = [s.solve(f) for f in F]
    W = np.array([[fi @ uj for uj in U] for fi in F])
    assert np.abs(W - W.T).max() <= 1e-9 * np.abs(W).max()
    K = platform_stiffness(s)
    C = np.column_stack([s.solve(a.wrench_load(np.eye(6)[k]))[:6] for k in range(6)])
    np.testing.assert_allclose(K @ C, np.eye(6), atol=1e-7)
