"""``pkm-ked check`` finds what solve, modes and sweep would refuse: one file per failure in
tests/check_robots/ (each derived from a bundled robot, the failure in its first comment
line), every one exit 2 with the named limb and joint (or the file line and YAML path for
what the loader rejects); the bundled robots pass. Also: modes and sweep never return
NaN-padded or infinite frequencies."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import pkm_ked as pk
from pkm_ked.cli import app
from pkm_ked.diagnostics.check import check_robot

ROOT = Path(__file__).resolve().parents[1]
FILES = ROOT / "tests" / "check_robots"
runner = CliRunner()

# file -> (text the message must contain, limb, joint) for the home-pose analysis, or
# (text, line, YAML path) for what the loader rejects (limb/joint None then)
HOME = {
    "passive_prismatic": ("mechanism", "leg2", "leg2.P"),
    "rigid_loops": ("statically indeterminate loop", "center", "center.A"),
    "massless_body": ("dof without mass", "limb1", "limb1.R"),
    "singular_home": ("inverse (limb) singularity", "limb1", None),
    "limit_at_home": ("stroke 0.113941 m outside its limits", "leg1", "leg1.P"),
    "cone_at_home": ("cone angle 0.39331 rad (22.54 deg) outside its limits", "leg1", "leg1.S"),
}
LOADER = {
    "key_collision": ("joint key 'leg1.S.A' collides", "limbs[3].chain[4].joint.name"),
    "y_axis_parallel": ("parallel to the beam", "limbs[0].chain[1].link.elastic.y_axis"),
    "y_axis_not_finite": ("finite number", "limbs[0].chain[3].link.elastic.y_axis[1]"),
    "elements_bool": ("an integer expected", "limbs[0].chain[3].link.elastic.elements"),
    "actuated_string": ("true or false expected", "limbs[0].chain[2].joint.actuated"),
    "self_weight_number": ("self_weight is not a key of an elastic link", "limbs[0].chain[3].link.elastic"),
    "limits_reversed": ("empty joint limits", "limbs[0].chain[2].joint.limits"),
    "limits_wrong_unit": ("where length (m) is expected", "limbs[0].chain[2].joint.limits[1]"),
    "cone_too_wide": ("at most 180 deg", "limbs[0].chain[4].joint.cone"),
    "initial_outside_limits": ("initial value of joint 'R' is outside its limits",
                               "limbs[0].chain[2].joint.initial"),
    "u_limits_one_pair": ("a list expected", "limbs[0].chain[0].joint.limits[0]"),
    "mesh_too_fine": ("too fine a mesh", "limbs[0].chain[3].link.elastic.elements"),
    "spring_frame_u_rotations": ("ambiguous spring frame of U joint 'U'", "limbs[0].chain[0].joint.spring_frame"),
    "spring_frame_across_s": ("turns relative to the limb frame with joint 'S'",
                              "limbs[0].chain[2].joint.spring_frame"),
}


def test_every_file_is_covered():
    names = {p.stem for p in FILES.glob("*.yaml")}
    assert names == set(HOME) | set(LOADER) and len(names) >= 15


@pytest.mark.parametrize("name", sorted(HOME))
def test_home_pose_failures_exit_2_naming_limb_and_joint(name):
    text, limb, joint = HOME[name]
    r = runner.invoke(app, ["check", str(FILES / f"{name}.yaml")])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output and text in r.output
    findings = [f for f in check_robot(pk.load_robot(FILES / f"{name}.yaml")) if f.severity == "error"]
    hit = [f for f in findings if text in f.message]
    assert hit and hit[0].limb == limb and hit[0].joint == joint, findings
    assert f"limb {limb!r}" in r.output and (joint is None or f"joint {joint!r}" in r.output)


@pytest.mark.parametrize("name", sorted(LOADER))
def test_loader_failures_exit_2_with_file_line_and_path(name):
    text, path = LOADER[name]
    f = FILES / f"{name}.yaml"
    r = runner.invoke(app, ["check", str(f)])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output and text in r.output
    with pytest.raises(pk.ModelError) as err:
        pk.load_robot(f)
    issue = next(i for i in err.value.issues if text in str(i))
    assert issue.path == path and issue.line is not None and issue.file == str(f)


@pytest.mark.parametrize("name", ["sprint_z3", "polishing_5dof", "hexapod_6ups", "rps_3", "tricept"])
def test_bundled_robots_pass(name):
    r = runner.invoke(app, ["check", str(ROOT / "robots" / f"{name}.yaml")])
    assert r.exit_code == 0, r.output
    assert "home pose: 0 error(s), 0 warning(s)" in r.output


def test_modes_refuse_more_modes_than_dof_with_mass():
    robot = pk.load_robot(FILES / "massless_body.yaml")
    pose = robot.pose()
    m = pk.modes(robot, pose, n=6)
    assert np.all(np.isfinite(m.frequencies_hz))
    asm = pk.assemble(robot, pose)
    from pkm_ked.solvers.modal import reduced_matrices

    _, K_r, M_r = reduced_matrices(asm)
    n_mass = int(np.linalg.matrix_rank(M_r.toarray()))
    assert n_mass < K_r.shape[0]
    with pytest.raises(pk.SolverError, match=f"only {n_mass} dof with mass"):
        pk.modes(robot, pose, n=n_mass + 1)
    r = runner.invoke(app, ["modes", str(FILES / "massless_body.yaml"), "-n", str(n_mass + 1)])
    assert r.exit_code == 2 and "dof with mass" in r.output


def test_sweep_never_pads_frequencies_with_nan():
    z3 = pk.load_robot(ROOT / "robots" / "sprint_z3.yaml")
    g = {"theta": [0.0, 0.2]}
    ds = pk.sweep(z3, g, outputs=("frequencies",), n_modes=6, modal="reduced", cb_modes=2)
    assert np.all(np.isfinite(ds.frequency.values)) and np.all(ds.status.values == 0)
    with pytest.raises(pk.SolverError, match="only 12 dof"):
        pk.sweep(z3, g, outputs=("frequencies",), n_modes=13, modal="reduced", cb_modes=2)
