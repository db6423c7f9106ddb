"""The polishing robot's dynamic validation (pkm_ked.validation.polishing_dynamics and
polishing_zmoment; paper: /work/shared/papers/polishing_robot_3UPS-UP_clearance.txt, Section 6,
Table II, Eq. (38)): the line fits against signals of known lines (closed forms), the
factor-of-three verdict rule on synthetic records, the claims, the orbital moment's closed form,
and `pkm-ked validate polishing-5dof` writing the dynamic part of REPORT.md."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from pkm_ked.validation.polishing_dynamics import (BANDS, FAST_HZ, LINES_HZ, evaluate,
                                                   line_amplitudes, verdict, window_phasors)
from pkm_ked.validation.polishing_zmoment import orbital_moment_amplitude

TWO_PI = 2 * math.pi


def test_line_amplitudes_recover_known_lines():
    t = np.arange(0.0, 400.0, 0.01)
    x = (3.0 + 2.0 * np.cos(TWO_PI * 6 * t + 0.3) + 0.5 * np.sin(TWO_PI * 7 * t)
         + 1.5 * np.cos(TWO_PI * t / 200) + 0.25 * np.sin(TWO_PI * t / 400 + 1.0))
    amp = line_amplitudes(t, x, list(LINES_HZ.values()))
    assert np.allclose(amp, [2.0, 0.5, 1.5, 0.25], rtol=1e-9, atol=1e-9)


def test_window_phasors_follow_a_modulated_carrier():
    """A 6 Hz carrier whose amplitude grows linearly, on a quadratic trend: the fit's amplitude at
    each window centre is the closed form 2 + 0.5 t_mid / 40, and an absent 7 Hz line is zero."""
    t = np.arange(0.0, 40.0, 0.005)
    x = (2.0 + 0.5 * t / 40.0) * np.cos(TWO_PI * 6 * t + 0.7) + 3.0 + 0.1 * t - 2e-3 * t**2
    t_mid, c = window_phasors(t, x[:, None], [6.0, 7.0], window=10.0)
    amp = np.hypot(c[..., 0], c[..., 1])[:, 0, :]
    assert np.allclose(t_mid, [5.0 - 0.0025, 15.0 - 0.0025, 25.0 - 0.0025, 35.0 - 0.0025])
    assert np.allclose(amp[:, 0], 2.0 + 0.5 * t_mid / 40.0, rtol=1e-9)
    assert np.all(amp[:, 1] < 1e-9)


def test_window_floor_separates_a_small_line_from_a_slowly_modulated_one():
    """A 6 Hz carrier modulated like the head's tilt (smoothly, over 400 s) leaves the control
    frequencies (6.5, 7.5 Hz) below 1e-4 of its amplitude; a 7 Hz line of 1 % of it is
    recovered to within that floor (the leakage the floor measures) and stands above ten times
    it."""
    t = np.arange(0.0, 100.0, 0.01)
    A = 21.0 * np.sin(0.5 + 2.5 * np.sin(TWO_PI * t / 400))
    x = A * np.cos(TWO_PI * 6 * t) + 0.21 * np.sin(TWO_PI * 7 * t + 0.2)
    _, c = window_phasors(t, x[:, None], [6.0, 7.0, 6.5, 7.5])
    amp = np.hypot(c[..., 0], c[..., 1])[:, 0, :].max(axis=0)
    assert max(amp[2:]) < 1e-4 * np.abs(A).max()
    assert abs(amp[1] - 0.21) <= max(amp[2:])
    assert amp[1] > 10 * max(amp[2:])


def test_rotating_moment_components_to_closed_form():
    """A moment of magnitude m turning at 6 Hz in the plane normal to an axis tilted by phi from
    z: the fitted z amplitude is m sin(phi) and sqrt(sum of squared amplitudes / 2) is m."""
    I_orb = np.array([[0.371, -0.004, 0.011], [-0.004, 0.481, 0.010], [0.011, 0.010, 0.193]])
    w = 12 * math.pi
    m0 = np.cross([0, 0, w], I_orb @ [0, 0, w])  # omega x I omega, body frame
    m = orbital_moment_amplitude(I_orb, w)
    assert m == pytest.approx(np.linalg.norm(m0), rel=1e-14)
    assert m == pytest.approx(w**2 * math.hypot(0.011, 0.010), rel=1e-14)
    t = np.arange(0.0, 10.0, 0.002)
    phi = 0.6
    Ry = np.array([[math.cos(phi), 0, math.sin(phi)], [0, 1, 0], [-math.sin(phi), 0, math.cos(phi)]])
    c, s = np.cos(w * t), np.sin(w * t)
    Rz = np.stack([np.stack([c, -s, 0 * t], -1), np.stack([s, c, 0 * t], -1),
                   np.stack([0 * t, 0 * t, 1 + 0 * t], -1)], axis=1)
    M = np.einsum("ij,njk,k->ni", Ry, Rz, m0)
    _, coef = window_phasors(t, M, [6.0])
    amp = np.hypot(coef[..., 0], coef[..., 1])[0, :, 0]
    assert amp[2] == pytest.approx(m * math.sin(phi), rel=1e-9)
    assert math.sqrt(0.5 * np.sum(amp**2)) == pytest.approx(m, rel=1e-9)


@pytest.mark.parametrize("half, expected", [(1e-5, "consistent"), (9e-5, "consistent"),
                                            (3e-5, "consistent"), (0.99e-5, "not reproduced"),
                                            (9.1e-5, "not reproduced")])
def test_verdict_rule_factor_three(half, expected):
    ratio, v = verdict((-half, half), (-3e-5, 3e-5))
    assert ratio == pytest.approx(half / 3e-5, rel=1e-12)
    assert v == expected


def _record(t_end=400.0, dt=0.02, *, rot_line=True, z_angle=5e-7, z_halves=(1.0, 1.0)):
    """A synthetic simulate() Dataset: 6 Hz errors and moments, optionally a 7 Hz line, the
    force dominated by z, slow lines at 1/200 and 1/400 Hz."""
    t = np.arange(0.0, t_end + dt / 2, dt)
    s6, c6, s7 = np.sin(TWO_PI * 6 * t), np.cos(TWO_PI * 6 * t), np.sin(TWO_PI * 7 * t)
    k7 = 1.0 if rot_line else 0.0
    slow = np.sin(TWO_PI * t / 200)
    zmod = np.where(t < 200.0, z_halves[0], z_halves[1])
    tr = np.stack([2e-5 * slow + 1e-6 * s6 + k7 * 1e-7 * s7, 2e-5 * np.cos(TWO_PI * t / 200) + 1e-6 * c6
                   + k7 * 1e-7 * s7, zmod * 1e-6 * s6], axis=1)
    rot = np.stack([2e-5 * slow + 1e-6 * s6, 2e-5 * slow + 1e-6 * c6, zmod * z_angle * s6], axis=1)
    F = np.stack([0.05 * slow + 0.5 * np.sin(TWO_PI * t / 400), 0.05 * slow, 1350.0 + 0 * t], axis=1)
    Mo = np.stack([21 * c6 + k7 * 0.5 * s7, 21 * s6 + k7 * 0.5 * s7, 0.3 * c6], axis=1)
    return xr.Dataset({k: (("time", "axis"), v) for k, v in (("platform_translation", tr),
                                                            ("platform_rotation", rot),
                                                            ("wrench_force", F), ("wrench_moment", Mo))},
                      coords={"time": t}, attrs={"n_knots": 3, "dt_s": 1e-3, "knot_tol": 0.02})


def test_evaluate_synthetic_record_with_the_paper_behaviour():
    """A record built to behave as the paper says: every claim holds, the verdicts follow the
    factor-of-three rule, the line amplitudes are the synthetic ones."""
    res = evaluate(_record(z_halves=(1.0, 0.6)))
    x = res["fig11"]["x position"]
    assert x["ratio"] == pytest.approx((x["max"] - x["min"]) / (BANDS["x position"][1] - BANDS["x position"][0]))
    assert x["verdict"] == "consistent" and res["fig11"]["z angle"]["verdict"] == "consistent"
    assert res["fig11"]["z position"]["verdict"] == "not reproduced"  # 1e-6 vs 6.35e-6: ratio 0.16
    m = res["fig10"]["wrench_moment_x"]["lines"]
    assert m["orbital 6 Hz"] == pytest.approx(21.0, rel=1e-6)
    assert m["rotational 7 Hz"] == pytest.approx(0.5, rel=1e-6)
    f = res["fig10"]["wrench_force_x"]["lines"]
    assert f["theta_6 1/400 Hz"] == pytest.approx(0.5, rel=1e-6)
    assert f["circle 1/200 Hz"] == pytest.approx(0.05, rel=1e-6)
    assert all(c["holds"] for c in res["claims"]), [c for c in res["claims"] if not c["holds"]]


def test_evaluate_synthetic_record_against_the_paper():
    """No rotational line, a large z angle, equal halves: those claims fail, the others hold."""
    ds = _record(rot_line=False, z_angle=2e-5)
    res = evaluate(ds)
    held = {c["claim"]: c["holds"] for c in res["claims"]}
    failed = {c for c, h in held.items() if not h}
    assert any("superposition of two trigonometric" in c for c in failed)
    assert any("superpose two high-frequency" in c for c in failed)
    assert any("z angle error is much smaller" in c for c in failed)
    assert any("two different amplitudes" in c for c in failed)
    assert len(failed) == 4
    assert res["fig11"]["z angle"]["verdict"] == "not reproduced"
    rz = ds.platform_rotation.values[:, 2]
    assert res["fig11"]["z angle"]["ratio"] == pytest.approx(0.5 * np.ptp(rz) / 6.89e-7, rel=1e-12)


def test_short_record_leaves_the_slow_claims_undecided():
    res = evaluate(_record(t_end=30.0))
    assert res["fig10"]["wrench_force_x"]["lines"]["circle 1/200 Hz"] is None
    undecided = [c["claim"] for c in res["claims"] if c["holds"] is None]
    assert len(undecided) == 2
    assert set(FAST_HZ) <= set(res["fig10"]["wrench_moment_x"]["lines"])


def _validate(tmp_path, name, *args):
    from typer.testing import CliRunner

    from pkm_ked.cli import app

    out = tmp_path / name
    js = tmp_path / f"{name}.json"
    r = CliRunner().invoke(app, ["validate", "polishing-5dof", "--out", str(out), "--json", str(js), *args])
    return r, out, js


def test_validate_command_writes_the_dynamic_report(tmp_path):
    r, out, js = _validate(tmp_path, "a", "--t-end", "2s", "--clearance-t-end", "0")
    assert r.exit_code == 0, r.output
    text = (out / "REPORT.md").read_text()
    assert "## 5. Dynamics along Eq. (38)" in text and "**t_end = 2 s**" in text
    assert "### z axis: why the z-angle error" in text
    for fig in ("fig10_wrench.png", "fig11_errors.png", "static_t0.png"):
        assert (out / fig).stat().st_size > 1000
    data = json.loads(js.read_text())["polishing-5dof"]
    ids = {e["id"]: e for e in data["entries"]}
    assert {f"fig11.{c}_{k}" for c in "xyz" for k in ("position", "angle")} <= set(ids)
    claims = data["sections"]["dynamics"]["claims"]
    assert len(claims) == 9 and all(c["claim"] in text for c in claims)
    assert "claim:" in r.output
    # a rerun writes the same bytes (report and figures)
    r2, out2, _ = _validate(tmp_path, "b", "--t-end", "2s", "--clearance-t-end", "0")
    assert r2.exit_code == 0, r2.output
    for f in ("REPORT.md", "fig10_wrench.png", "fig11_errors.png"):
        assert (out / f).read_bytes() == (out2 / f).read_bytes(), f


def test_validate_command_t_end_option(tmp_path):
    r, out, _ = _validate(tmp_path, "none", "--t-end", "0", "--clearance-t-end", "0", "--no-figures")
    assert r.exit_code == 0, r.output
    text = (out / "REPORT.md").read_text()
    assert "## 5. Dynamics\n\nNot run (`--t-end 0`)" in text and "fig11." not in text
    assert "## 6. Joint clearance: Figs. 12–13\n\nNot run (`--clearance-t-end 0`)" in text
    for opt in ("--t-end", "--clearance-t-end"):
        bad, _, _ = _validate(tmp_path, "bad", opt, "-1s", "--no-figures")
        assert bad.exit_code == 2 and opt in bad.output


@pytest.mark.slow
def test_full_run_z_moment_decision():
    """The paper's 400 s: the 6 Hz moment magnitude is omega_orb^2 |(I_xz, I_yz)| (Table II) in
    every window, its z part is that times sin(tilt) (Table I's D-H chain), and the z-angle line
    is the quasi-static response C (cartesian_stiffness) times the 6 Hz wrench."""
    from pkm_ked.validation.polishing_dynamics import run

    res, _ = run(400.0)
    zm = res["z_moment"]
    assert zm["closed_form_Nm"] == pytest.approx((12 * math.pi) ** 2 * math.hypot(0.011, 0.010), rel=1e-12)
    assert zm["magnitude_max_rel_diff"] < 0.01
    assert zm["Mz_max_abs_diff_Nm"] < 0.01 * zm["closed_form_Nm"]
    assert zm["sin_tilt_max"] > 0.99
    # quasi-static within the dynamic amplification of the first mode (1 %) plus the fit
    assert zm["rz_simulated_rad"] == pytest.approx(zm["rz_quasi_static_rad"], rel=0.02)
    assert res["fig11"]["z angle"]["verdict"] == "not reproduced"


# ------------------------------------------------------------------ clearance (Figs. 12-13)


def _pair(offset=0.0, osc=1e-7, force_ptp=10.0):
    """Synthetic elasticity-only and with-clearance Datasets over 0.2 s: the elastic error
    (-20, 1, 7) um with a 6 Hz ripple, the clearance run that plus ``offset`` (m, along x) and
    an oscillation of ``osc`` (m) at 40 Hz; two bearings whose normal forces vary by
    ``force_ptp`` N; the wrench larger along x than y."""
    t = np.arange(0.0, 0.2005, 1e-3)
    el = np.stack([-20e-6 + 1e-7 * np.sin(TWO_PI * 6 * t), 1e-6 + 0 * t, 7e-6 + 0 * t], axis=1)
    o = osc * np.sin(TWO_PI * 40 * t)
    cl = el + np.stack([offset + o, 0.5 * o, 0.5 * o], axis=1)
    F = np.stack([2.0 + 0 * t, 1.0 + 0 * t, 1350.0 + 0 * t], axis=1)
    M = np.stack([30.0 + 0 * t, 20.0 + 0 * t, 0 * t], axis=1)
    v = lambda x: (("time", "axis"), x)  # noqa: E731
    ds_el = xr.Dataset({"platform_translation": v(el), "platform_rotation": v(0 * el),
                        "wrench_force": v(F), "wrench_moment": v(M)}, coords={"time": t})
    fn = np.stack([100.0 + 0.5 * force_ptp * np.sin(TWO_PI * 40 * t), 50.0 + 0 * t], axis=1)
    b = lambda x: (("bearing",), np.asarray(x))  # noqa: E731
    attrs = dict(dt_s=1e-3, method="clearance implicit", steps=400, rejected=3, rejected_error=2,
                 rejected_onset=1, impacts=5, step_min_s=1e-6, step_mean_s=5e-4, step_max_s=1e-3,
                 interior_modes=23, cutoff_hz=1000.0, rtol=1e-5, atol_m=1e-9, initial="static")
    ds_cl = xr.Dataset({"platform_translation": v(cl), "platform_rotation": v(0 * cl),
                        "bearing_force_radial": (("time", "bearing"), fn),
                        "bearing_force_axial": (("time", "bearing"), 0 * fn),
                        "radial_clearance": b([5e-5, 3e-5]), "axial_clearance": b([4e-5, 2e-5]),
                        "impacts_radial": b([3, 2]), "impacts_axial": b([0, 0]),
                        "contact_fraction_radial": b([0.9, 1.0]), "contact_fraction_axial": b([0.0, 0.0])},
                       coords={"time": t, "bearing": ["a.U.axis", "a.U.axis2"]}, attrs=attrs)
    return ds_el, ds_cl


def test_clearance_claims_hold_on_a_record_that_behaves_as_the_paper_says():
    from pkm_ked.validation.polishing_clearance import evaluate_clearance

    res = evaluate_clearance(*_pair())
    assert all(c["holds"] for c in res["claims"]), [c for c in res["claims"] if not c["holds"]]
    d = res["axes"]["x"]["difference"]
    # 2 x 1e-7, less what 1 ms samples of a 40 Hz sine miss at its peaks: at most 1 - cos(pi 0.04)
    assert 2e-7 * math.cos(math.pi * 0.04) <= d["ptp"] <= 2e-7 and d["t0"] == 0.0


def test_clearance_claims_fail_on_a_record_dominated_by_the_plays():
    """An offset of 0.5 mm and an oscillation of 30 um against a 20 um elastic error, bearing
    forces swinging by 3000 N: the first two claims and the impact-force claim fail; x stays
    the largest error."""
    from pkm_ked.validation.polishing_clearance import evaluate_clearance

    res = evaluate_clearance(*_pair(offset=-5e-4, osc=1.5e-5, force_ptp=3000.0))
    held = [c["holds"] for c in res["claims"]]
    assert held == [False, False, True, True, False]


def test_lever_decomposition_to_closed_form():
    """A rotation difference dtheta carried rigidly to A: dtheta x r with r = A - (centre U) =
    (0.3, 0, 1.1) m (Eq. (38) at t = 0, the centre limb's base joint at the origin) explains all
    of the translation difference."""
    import pkm_ked as pk
    from pkm_ked.validation.polishing import ROBOT_FILE
    from pkm_ked.validation.polishing_clearance import lever_decomposition

    ds_el, ds_cl = _pair()
    dth = np.array([3e-5, -6e-4, 1e-5])
    r = np.array([0.3, 0.0, 1.1])
    ds_cl["platform_rotation"] = ds_el.platform_rotation + dth
    ds_cl["platform_translation"] = ds_el.platform_translation + np.cross(dth, r)
    lev = lever_decomposition(pk.load_robot(str(ROBOT_FILE)), ds_el, ds_cl)
    assert np.allclose(lev["lever_m"], r, atol=1e-12)
    assert np.allclose(lev["d_rot_t0_m"], np.cross(dth, r), rtol=1e-12, atol=0)
    assert np.all(lev["residual_max_m"] < 1e-15)


def test_validate_command_writes_the_clearance_report(tmp_path):
    """The command runs both short runs (2 ms) and writes section 6 with its figure and claims;
    a rerun writes the same bytes."""
    r, out, js = _validate(tmp_path, "c", "--t-end", "0", "--clearance-t-end", "2ms")
    assert r.exit_code == 0, r.output
    text = (out / "REPORT.md").read_text()
    assert "## 6. Joint clearance: Figs. 12–13 (the first 0.002 s)" in text
    assert "### Where the difference comes from" in text
    assert (out / "fig12_13_clearance.png").stat().st_size > 1000
    sec = json.loads(js.read_text())["polishing-5dof"]["sections"]["clearance"]
    assert len(sec["claims"]) == 5 and all(c["claim"] in text for c in sec["claims"])
    assert sec["n_bearings"] == 17 and len(sec["bearings"]) == 17
    r2, out2, _ = _validate(tmp_path, "d", "--t-end", "0", "--clearance-t-end", "2ms")
    assert r2.exit_code == 0, r2.output
    for f in ("REPORT.md", "fig12_13_clearance.png"):
        assert (out / f).read_bytes() == (out2 / f).read_bytes(), f
