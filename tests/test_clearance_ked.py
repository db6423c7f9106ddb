"""KED with the bearings' clearance (pk.simulate(..., clearance=...), pkm_ked.clearance.ked).

Independent references: the clearance-free KED (the linear path, pk.simulate) as the limit of a
vanishing clearance with stiff contacts; the linear KED of a robot-file variant whose joint
direction is carried by its spring alone, for a bearing whose clearance never closes; the
conservation of energy of the undamped, frictionless, elastic (e = 1) model with no load.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import pkm_ked as pk
from pkm_ked.clearance import bearing_names, integrate, problem_at
from pkm_ked.errors import ModelError

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "robots" / "polishing_5dof.yaml"


@pytest.fixture(scope="module")
def robot():
    return pk.load_robot(ROBOT)


@pytest.fixture(scope="module")
def eq38(robot):
    return pk.trajectory.load("polishing-eq38", robot)


def _without_clearance(text: str) -> str:
    """The robot file with every ``clearance:`` block removed."""
    out, skip = [], None
    for ln in text.splitlines():
        ind = len(ln) - len(ln.lstrip())
        if skip is not None and (not ln.strip() or ind > skip):
            continue
        skip = None
        if ln.lstrip().startswith("clearance:"):
            skip = ind
            continue
        out.append(ln)
    return "\n".join(out) + "\n"


def spring_variant(tmp_path, radial: str, axial: str, springs: str = "2.0e8 N/m",
                   clearance: bool = True):
    """The polishing robot with one bearing only, on the centre U joint's first axis, whose
    translations are springs (``springs`` each) instead of rigid; ``clearance=False``: the same
    file without that bearing (its translation carried by the springs alone)."""
    text = _without_clearance(ROBOT.read_text())
    block = ("          name: U\n          type: U\n          axis: [0, 1, 0]\n"
             "          axis2: [1, 0, 0]\n          limits: [[-45 deg, 45 deg], [-45 deg, 45 deg]]\n")
    j = text.index(block, text.index("  - name: center")) + len(block)
    extra = f"          springs: {{tx: {springs}, ty: {springs}, tz: {springs}}}\n"
    if clearance:
        extra += (f"          clearance:\n            axis: {{radial: {radial}, axial: {axial}, "
                  "bearing_radius: 30 mm, E: 207 GPa, nu: 0.3, restitution: 0.9, "
                  "friction: 0.01}\n")
    name = "variant_clearance.yaml" if clearance else "variant_springs.yaml"
    shutil.copy(ROOT / "robots" / "polishing_serial_chain.urdf", tmp_path)
    path = tmp_path / name
    path.write_text(text[:j] + extra + text[j:])
    return pk.load_robot(path)


# ------------------------------------------------------------------ bearing names, bad input


def test_bearing_names_are_the_files_axes_in_order(robot):
    names = bearing_names(robot)
    # Table IV: H_i1..H_i5 on each leg, H_41, H_42 on the UP chain (robot file's source)
    assert len(names) == 3 * 5 + 2
    assert names[:5] == ("leg1.U.axis", "leg1.U.axis2", "leg1.S.axis", "leg1.S.axis2",
                         "leg1.S.axis3")
    assert names[-2:] == ("center.U.axis", "center.U.axis2")


@pytest.mark.parametrize("mapping, named", [
    ({"leg9.U.axis": {"radial": 1e-5}}, "leg9.U.axis"),
    ({"leg1.U.axis": {"radial": -1e-5}}, "leg1.U.axis"),
    ({"leg2.S.axis3": {"axial": -2e-5}}, "leg2.S.axis3"),
    ({"leg1.U.axis2": {"radial": 0.03}}, "leg1.U.axis2"),     # not below R_b = 20 mm
    ({"center.U.axis": {"radius": 1e-5}}, "center.U.axis"),   # unknown key
    ({"leg3.S.axis": {"radial": float("nan")}}, "leg3.S.axis"),
])
def test_bad_clearance_mapping_is_a_model_error_naming_the_bearing(robot, eq38, mapping, named):
    with pytest.raises(ModelError) as err:
        pk.simulate(robot, eq38, 2e-3, 1e-3, clearance=mapping)
    assert named in str(err.value)


def test_clearance_on_a_robot_without_bearings_is_a_model_error():
    hexa = pk.load_robot(ROOT / "robots" / "hexapod_6ups.yaml")
    with pytest.raises(ModelError, match="no bearing with clearance"):
        pk.simulate(hexa, None, 2e-3, 1e-3, clearance=True)


def test_unknown_clearance_option_is_a_model_error(robot, eq38):
    with pytest.raises(ModelError, match="unknown clearance option"):
        pk.simulate(robot, eq38, 2e-3, 1e-3, clearance=True, clearance_options={"rtoll": 1e-6})


# ------------------------------------------------------------------ limits


def _limit_difference(robot, eq38, c, scale, t_end=2e-3):
    names = bearing_names(robot)
    ref = pk.simulate(robot, eq38, t_end, 1e-3).platform_translation.values
    ds = pk.simulate(robot, eq38, t_end, 1e-3, clearance={n: {"radial": c, "axial": c}
                                                          for n in names},
                     clearance_options={"stiffness_scale": scale, "friction": False})
    return float(np.abs(ds.platform_translation.values - ref).max()), float(np.abs(ref).max())


def test_vanishing_clearance_and_stiff_contact_approach_the_clearance_free_ked(robot, eq38):
    """A clearance c and contact stiffness s K: the platform differs from the clearance-free
    KED by the journals' play and their Hertz penetrations delta = (F / (s K))^(2/3), so c / 10
    and s * 100 (delta / 21.5) must shrink the difference by about ten. Measured: 3.73 and
    0.268 um (ratio 13.9), against a clearance-free deflection of 22.6 um."""
    d1, ref = _limit_difference(robot, eq38, 1e-7, 1e2)
    d2, _ = _limit_difference(robot, eq38, 1e-8, 1e4)
    assert d1 / d2 > 8.0
    assert d2 < 0.02 * ref


@pytest.mark.slow
def test_vanishing_clearance_sequence(robot, eq38):
    """The same limit over three levels, the first at the file's stiffness (measured 30.6, 3.73,
    0.268 um)."""
    d = [_limit_difference(robot, eq38, c, s, t_end=4e-3)[0]
         for c, s in ((1e-6, 1.0), (1e-7, 1e2), (1e-8, 1e4))]
    assert d[0] / d[1] > 5.0 and d[1] / d[2] > 8.0


def test_a_bearing_that_never_closes_is_its_joint_without_the_constraint(tmp_path):
    """The centre U joint's translations are springs (2e8 N/m) and its bearing's clearance
    (2 mm radial, 4 mm axial play) is far beyond the springs' deflection (~10 um): the coupled
    run has no contact and must equal the linear KED of the same file without the bearing.
    What remains is the integration tolerance (rtol 1e-5) and the interior modes above 1 kHz
    taken quasi-statically (measured: 1.0e-5 of the translation, 5.6e-4 of the rotation)."""
    with_cl = spring_variant(tmp_path, "2 mm", "4 mm")
    plain = spring_variant(tmp_path, "2 mm", "4 mm", clearance=False)
    assert bearing_names(with_cl) == ("center.U.axis",)
    traj = pk.trajectory.load("polishing-eq38", plain)
    ref = pk.simulate(plain, traj, 0.02, 1e-3)
    ds = pk.simulate(with_cl, traj, 0.02, 1e-3, clearance=True)
    assert ds.attrs["impacts"] == 0
    assert float(ds.contact_fraction_radial.max()) == 0.0
    assert float(ds.bearing_force_radial.max()) == 0.0
    for k, tol in (("platform_translation", 1e-4), ("platform_rotation", 2e-3)):
        a, b = ref[k].values, ds[k].values
        assert np.abs(b - a).max() <= tol * np.abs(a).max(), k
    np.testing.assert_allclose(ds.wrench_force.values, ref.wrench_force.values, rtol=1e-12)


# ------------------------------------------------------------------ energy, statistics


def _free_run(tmp_path, method, rtol, t_end=0.02, atol=1e-9):
    """The spring variant with a 5 um bearing, no load, no damping, frictionless and elastic
    (e = 1); the journal launched at 0.05 m/s in its plane and 0.02 m/s along its axis."""
    rb = spring_variant(tmp_path, "5 um", "10 um")
    pose = pk.solve_pose(rb, {"x": 0.0, "y": 0.0, "z": 1.1})
    prob = problem_at(rb, pose, clearance_options={"friction": False, "restitution": 1.0,
                                                   "atol": atol}, damping=None)
    y0 = np.zeros(2 * prob.n)
    y0[prob.n:prob.n + 3] = [0.05, 0.0, 0.02]
    run = integrate(prob, y0, 0.0, t_end, method=method, rtol=rtol, h_max=1e-4)
    E = np.array([prob.energy(y) for y in run.y])
    return prob, run, E


def test_no_energy_created_without_friction_damping_or_load(tmp_path):
    """Explicit DOP853 with events at every onset and separation: the energy of the elastic
    (e = 1), frictionless, undamped, unloaded model never rises above its start by more than
    the integration error, over 50 impacts (measured at rtol 1e-10, atol 1e-14 m: no rise,
    final change -4.1e-8 of E0; at atol 1e-12 m -3.5e-6: the positions' tolerance must be a
    small fraction of the ~3 um Hertz penetration)."""
    prob, run, E = _free_run(tmp_path, "explicit", 1e-10, atol=1e-14)
    assert run.stats.impacts.sum() >= 40
    assert E.max() <= E[0] * (1.0 + 1e-9)
    assert abs(E[-1] - E[0]) <= 1e-6 * E[0]


def test_run_statistics_are_consistent(tmp_path):
    """Impacts counted by the integrator equal the onsets of the recorded normal forces; the
    contact fractions lie in [0, 1] and match the recorded forces' share of the time."""
    prob, run, E = _free_run(tmp_path, "implicit", 1e-6, t_end=0.01)
    nb = prob.nb
    fn = run.outputs[:, :2 * nb]
    closed = fn > 0.0
    onsets = np.sum(closed[1:] & ~closed[:-1], axis=0)
    np.testing.assert_array_equal(run.stats.impacts, onsets)
    frac = run.stats.contact_fraction
    assert np.all((frac >= 0.0) & (frac <= 1.0))
    dt = np.diff(run.t)
    share = np.sum(dt[:, None] * (closed[1:] & closed[:-1]), axis=0) / run.stats.t_span
    assert np.all(share <= frac + 1e-12)
    assert run.stats.impacts[0] > 0 and frac[0] > 0.0


def test_polishing_run_reports_its_statistics(robot, eq38):
    ds = pk.simulate(robot, eq38, 2e-3, 1e-3, clearance=True)
    nb = len(bearing_names(robot))
    assert ds.sizes["bearing"] == nb and ds.sizes["time"] == 3
    for kind in ("radial", "axial"):
        f = ds[f"contact_fraction_{kind}"].values
        assert np.all((f >= 0.0) & (f <= 1.0))
        assert ds[f"impacts_{kind}"].dtype.kind == "i"
    assert ds.attrs["impacts"] == int(ds.impacts_radial.sum() + ds.impacts_axial.sum())
    assert ds.attrs["steps"] > 0 and ds.attrs["rejected"] == (
        ds.attrs["rejected_error"] + ds.attrs["rejected_onset"])
    assert 0.0 < ds.attrs["step_min_s"] <= ds.attrs["step_mean_s"] <= ds.attrs["step_max_s"]
    # the journals start in static contact under the preload: the loaded bearings are closed
    assert float(ds.contact_fraction_radial.max()) == 1.0
    assert np.all(np.isfinite(ds.platform_translation.values))


def test_cli_simulate_with_clearance(tmp_path):
    import xarray as xr
    from typer.testing import CliRunner

    from pkm_ked.cli import app

    out = tmp_path / "run.nc"
    r = CliRunner().invoke(app, ["simulate", str(ROBOT), "--trajectory", "polishing-eq38",
                                 "--t-end", "2ms", "--dt", "1ms", "--clearance", "-o", str(out),
                                 "--quiet"])
    assert r.exit_code == 0, r.output
    assert "17 bearings" in r.output and "steps" in r.output
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds.sizes["bearing"] == 17 and ds.attrs["clearance"] == 1
        assert "impacts_radial" in ds and ds.time.size == 3


def test_knots_hand_the_journals_over_without_a_jump(robot, eq38):
    """Over 6 ms the matrices are refreshed twice (knots at 0, 3 and 6 ms, segments changing at
    1.5 and 4.5 ms); the journals stay in their static contact, so the platform moves smoothly
    through the hand-overs. The bearing frames turn with the pose (one frame's in-plane axes
    swap between these knots): the offsets are carried in the base frame. Measured: the largest
    change between two outputs 0.012 um; carried in the old frames' coordinates it was 127 um."""
    ds = pk.simulate(robot, eq38, 6e-3, 1e-3, clearance=True)
    assert ds.sizes["knot"] == 3
    u = ds.platform_translation.values
    assert np.abs(np.diff(u, axis=0)).max() < 1e-7
    assert ds.attrs["impacts"] == 0


def test_analytic_jacobian_matches_finite_differences(tmp_path):
    """The problem's jacobian (used by the integrator instead of finite differences) against
    central differences of its rhs, at a state with the journal in contact, sliding and
    moving (measured on the polishing robot at its static state with random rates: 1.7e-5 of
    the largest entry for the positions, 3e-10 for the rates)."""
    rb = spring_variant(tmp_path, "5 um", "10 um")
    pose = pk.solve_pose(rb, {"x": 0.0, "y": 0.0, "z": 1.1})
    prob = problem_at(rb, pose, damping=(2e-3, 3e-4))
    n = prob.n
    y = np.zeros(2 * n)
    y[:3] = [6e-6, 1e-6, 6e-6]          # both contacts closed (delta ~1 um)
    y[n:n + 3] = [1e-3, 2e-4, -1e-3]
    v0 = np.array([2e-2, 3e-2])
    J = prob.jacobian(0.0, y, v0)
    Jf = np.empty_like(J)
    for j in range(2 * n):
        h = 1e-12 if j < n else 1e-8
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        Jf[:, j] = (prob.rhs(0.0, yp, v0) - prob.rhs(0.0, ym, v0)) / (2 * h)
    for part in (slice(0, n), slice(n, 2 * n)):
        assert np.abs(J[:, part] - Jf[:, part]).max() <= 1e-4 * np.abs(Jf[:, part]).max()


def test_compiled_kernel_equals_the_methods(tmp_path):
    """With numba and the integrator's kernel protocol, the problem carries compiled kernels
    (pkm_ked.clearance.ked_kernel) that must compute what its methods compute."""
    rb = spring_variant(tmp_path, "5 um", "10 um")
    pose = pk.solve_pose(rb, {"x": 0.0, "y": 0.0, "z": 1.1})
    prob = problem_at(rb, pose, damping=(2e-3, 3e-4))
    if getattr(prob, "kernel", None) is None:
        pytest.skip("no compiled kernels (numba or the integrator's kernel protocol missing)")
    k, n = prob.kernel, prob.n
    y = np.zeros(2 * n)
    y[:3] = [6e-6, 1e-6, 6e-6]
    y[n:n + 3] = [1e-3, 2e-4, -1e-3]
    v0 = np.array([2e-2, 3e-2])
    out = np.empty(2 * n)
    k.rhs(0.0, y, v0, k.params, out)
    ref = prob.rhs(0.0, y, v0)
    assert np.abs(out - ref).max() <= 1e-12 * np.abs(ref).max()
    J = np.empty((2 * n, 2 * n))
    k.jacobian(0.0, y, v0, k.params, J)
    Jr = prob.jacobian(0.0, y, v0)
    assert np.abs(J - Jr).max() <= 1e-12 * np.abs(Jr).max()
    d, dd = np.empty(2 * prob.nb), np.empty(2 * prob.nb)
    k.penetrations(0.0, y, k.params, d, dd)
    np.testing.assert_allclose(np.concatenate([d, dd]), np.concatenate(prob.penetrations(0.0, y)),
                               rtol=0, atol=1e-18)
    o = np.empty(k.n_outputs)
    k.outputs(0.0, y, v0, k.params, o)
    np.testing.assert_allclose(o, prob.outputs(0.0, y, v0), rtol=1e-12)


def test_unmet_knot_tolerance_warns_with_clearance(robot, eq38):
    """As the clearance-free path: a knot tolerance the rigid grid cannot keep is said (and
    recorded), a kept one gives no warning."""
    import warnings

    from pkm_ked.errors import PkmKedWarning

    with pytest.warns(PkmKedWarning, match="knot tolerance"):
        tight = pk.simulate(robot, eq38, 2e-3, 1e-3, clearance=True, knot_tol=1e-12)
    assert tight.attrs["knot_tol_met"] == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error", PkmKedWarning)
        kept = pk.simulate(robot, eq38, 2e-3, 1e-3, clearance=True)
    assert kept.attrs["knot_tol_met"] == 1
