"""`pkm-ked export --matrices` read by another code: Exudyn's ObjectGenericODE2 built from the
file has the first six natural frequencies of pk.modes and the step response of the library's
Newmark integrator.

exudyn is a test dependency: without it these tests skip, except on CI (env var CI set).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import pkm_ked as pk
from pkm_ked.cli import app
from pkm_ked.export.matrices_file import read_matrices
from pkm_ked.solvers.dynamics import newmark

from peers import require

exu = require("exudyn")

ROOT = Path(__file__).resolve().parent.parent
CASES = {
    "sprint_z3": ("robots/sprint_z3.yaml", "psi=30deg,theta=20deg,p_z=900mm", dict(psi=np.radians(30.0),
                  theta=np.radians(20.0), p_z=0.9)),
    "polishing_5dof": ("robots/polishing_5dof.yaml", "x=100mm,y=50mm,z=1100mm", dict(x=0.1, y=0.05, z=1.1)),
}
DAMPING = (2.0, 2e-5)  # Rayleigh lambda1 1/s, lambda2 s: a few per cent on the lowest modes
DT, N_STEPS = 2e-4, 300


@pytest.fixture(scope="module", params=sorted(CASES))
def exported(request, tmp_path_factory):
    file, pose_text, coords = CASES[request.param]
    out = tmp_path_factory.mktemp(request.param) / "m.npz"
    r = CliRunner().invoke(app, ["export", str(ROOT / file), "--pose", pose_text, "--matrices", str(out),
                                 "--damping", ",".join(map(str, DAMPING)), "--cb-modes", "4"])
    assert r.exit_code == 0, r.output
    robot = pk.load_robot(ROOT / file)
    return request.param, robot, robot.pose(**coords), read_matrices(out)


def _exudyn_system(data, force):
    """An Exudyn system of one NodeGenericODE2 and one ObjectGenericODE2 with the file's M, C, K."""
    n = data["M"].shape[0]
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    node = mbs.AddNode(exu.itemInterface.NodeGenericODE2(referenceCoordinates=[0.0] * n,
                                                         initialCoordinates=[0.0] * n,
                                                         initialCoordinates_t=[0.0] * n,
                                                         numberOfODE2Coordinates=n))
    mbs.AddObject(exu.itemInterface.ObjectGenericODE2(nodeNumbers=[node], massMatrix=data["M"],
                                                      stiffnessMatrix=data["K"], dampingMatrix=data["C"],
                                                      forceVector=force))
    sensor = mbs.AddSensor(exu.itemInterface.SensorNode(nodeNumber=node, storeInternal=True,
                                                        outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    return SC, mbs, sensor


def test_layout(exported):
    name, robot, pose, data = exported
    n = data["M"].shape[0]
    assert list(data["labels"][:6]) == [f"platform.{d}" for d in ("dx", "dy", "dz", "rx", "ry", "rz")]
    assert data["units"].shape == (n,) and set(data["units"]) <= {"m", "rad", "1/m"}
    assert np.allclose(data["C"], DAMPING[0] * data["M"] + DAMPING[1] * data["K"], rtol=0, atol=1e-12 * np.abs(data["K"]).max())
    assert data["Z"].shape == (len(data["full_labels"]), n) and data["wrench_map"].shape == (n, 6)
    assert data["cb_Phi"].shape == (n - 6, 4) and data["cb_M"].shape == (10, 10)
    coords = dict(zip(data["coordinate_names"], data["coordinates"]))
    for k, v in pose.coords.items():
        assert coords[k] == pytest.approx(v, abs=1e-12)


def test_exudyn_frequencies_equal_pk_modes(exported):
    name, robot, pose, data = exported
    SC, mbs, _ = _exudyn_system(data, [0.0] * data["M"].shape[0])
    f_exu, _ = mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=False, useAbsoluteValues=True,
                                          convert2Frequencies=True, useSparseSolver=False)
    f_exu = np.sort(np.asarray(f_exu))[:6]
    f_lib = pk.modes(robot, pose, n=6).frequencies_hz
    rel = np.abs(f_exu - f_lib) / f_lib
    # the bound: machine epsilon times the condition number of M (3.5e7 for the Sprint Z3:
    # its 179 kg platform beside light beam nodes), the accuracy any eigen-solver has
    bound = 2.0 * np.finfo(float).eps * np.linalg.cond(data["M"])
    print(f"{name}: Exudyn {np.round(f_exu, 6)} Hz, pk.modes {np.round(f_lib, 6)} Hz, max rel. diff "
          f"{rel.max():.1e} (bound {bound:.1e})")
    assert rel.max() < max(bound, 1e-12)


def test_exudyn_step_response_equals_newmark(exported):
    """The robot's weight applied at t = 0 to the machine at rest: Exudyn's generalized-alpha
    solver with spectral radius 1 (the trapezoidal rule, Newmark's average acceleration) against
    pkm_ked.solvers.dynamics.newmark (beta 1/4, gamma 1/2), same steps. Newton's relative
    tolerance is tightened from Exudyn's default (1e-8: a 4e-10 difference) to 1e-10."""
    name, robot, pose, data = exported
    g = data["gravity"]
    SC, mbs, sensor = _exudyn_system(data, g)
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.numberOfSteps, ti.endTime = N_STEPS, N_STEPS * DT
    ti.generalizedAlpha.spectralRadius = 1.0
    ti.generalizedAlpha.computeInitialAccelerations = True  # M a0 = F - C v0 - K u0, as newmark
    ti.newton.relativeTolerance = 1e-10  # 1e-12 is below round-off for the Sprint Z3: no convergence
    ti.verboseMode = 0
    s.solution.file.write = False
    s.solution.sensors.writePeriod = DT
    mbs.SolveDynamic(s, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    hist = mbs.GetSensorStoredData(sensor)
    t = np.arange(N_STEPS + 1) * DT
    res = newmark(data["M"], data["C"], data["K"], lambda _t: g, t)
    rows = [int(round(tt / DT)) for tt in hist[:, 0]]
    y_exu, y_lib = hist[:, 1:7], res.u[rows, :6]
    diff = np.abs(y_exu - y_lib).max() / np.abs(y_lib).max()
    static = np.linalg.solve(data["K"], g)[:6]
    print(f"{name}: platform step response over {N_STEPS} steps of {DT} s: Exudyn vs newmark max diff "
          f"{diff:.1e} of the peak {np.abs(y_lib).max():.3e}; static {np.abs(static).max():.3e}")
    assert len(rows) >= N_STEPS and rows[-1] == N_STEPS
    assert np.abs(y_lib).max() > 0.5 * np.abs(static).max()  # the response is not trivial
    assert diff < 1e-8


def test_bad_damping_is_a_user_error(tmp_path):
    r = CliRunner().invoke(app, ["export", str(ROOT / "robots/sprint_z3.yaml"), "--matrices", str(tmp_path / "m.npz"),
                                 "--damping", "two"])
    assert r.exit_code == 2 and "lambda1,lambda2" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "m.npz").exists()


def test_file_damping_missing_names_the_file_and_a_command_line(tmp_path):
    """--damping file on a file without a damping section: exit 2, the file named, and a hint
    that is a command line (not Python arguments)."""
    r = CliRunner().invoke(app, ["export", str(ROOT / "robots/hexapod_6ups.yaml"), "--matrices",
                                 str(tmp_path / "m.npz"), "--damping", "file"])
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert "hexapod_6ups.yaml" in r.output and "--damping 1e-3,1e-5" in r.output
    assert "damping=(" not in r.output
    assert not (tmp_path / "m.npz").exists()
