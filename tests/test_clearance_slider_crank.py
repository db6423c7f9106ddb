"""The slider-crank clearance benchmark (Flores and Ambrósio 2004) against its closed form and
against an independent Exudyn model (tests/exudyn_slider_crank.py) of the same mechanism.

Sources of the expected numbers:
* ideal joint: ẍ at top dead centre = −ω² l1 (1 + l1/l2) = −1.942e4 m/s² (closed form); as the
  clearance goes to zero the peak slider acceleration near TDC must converge to it;
* c = 0.5 mm: the first quarter revolution (the transient window, the first ~8 impacts) of one
  run must match Exudyn's run of the same mechanism: peak |ẍ|, peak contact force and RMS ẍ
  within 1 %, contact fraction within 2 %, the same number of impacts (the issue's bounds);
* revolutions 2-4 are chaotic: ensemble means over 30 runs (initial slider offset k·0.2 µm)
  within 10 % of Exudyn's ensemble means (slow). With friction (μ = 0.03) only the transient
  window is asserted; benchmarks/clearance_ensemble.py reports the friction ensemble.

Exudyn is a test dependency: without it the cross-checks skip, except on CI (env var CI set),
where a missing exudyn fails instead.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from pkm_ked.clearance import (ideal_slider_acceleration, load_slider_crank, simulate,  # noqa: E402
                               window_stats)
from pkm_ked.errors import ModelError  # noqa: E402

MECH = Path(__file__).resolve().parents[1] / "mechanisms" / "slider_crank_flores2004.yaml"
#: Exudyn's fixed step in the transient window (0.5 µs: its statistics move < 0.1 % from 1 µs)
H_EXUDYN = 5e-7

from peers import require  # noqa: E402


def _exudyn():
    require("exudyn")
    from exudyn_slider_crank import run_exudyn
    return run_exudyn


def test_ci_has_exudyn():
    if not os.environ.get("CI"):
        pytest.skip("enforced only on CI (env var CI set)")
    import exudyn  # noqa: F401


def _tdc_peak(c: float, rtol: float) -> float:
    """Peak |ẍ| within 0.3 rad of top dead centre, started (journal centred, ideal velocities)
    at θ0 = 1.25 π so that the first impacts have died down by TDC."""
    m = dataclasses.replace(load_slider_crank(MECH, radial_clearance=c), theta0=1.25 * math.pi)
    tr = simulate(m, (0.75 * math.pi + 0.3) / m.omega, rtol=rtol)
    near = np.abs(m.theta0 + m.omega * tr.t - 2 * math.pi) < 0.3
    return float(np.max(np.abs(tr.outputs[near, 0])))


def test_closed_form_at_top_dead_centre():
    m = load_slider_crank(MECH)
    a = ideal_slider_acceleration(0.0, m.omega, m.l1, m.l2)
    assert abs(a + m.omega ** 2 * m.l1 * (1 + m.l1 / m.l2)) < 1e-9 * abs(a)
    assert round(abs(a), -1) == 19420.0  # 1.942e4 m/s² at 5000 rpm
    # and the closed form is the second derivative of the ideal slider position
    th = np.linspace(0, 2 * math.pi, 7)
    h = 1e-4
    x = lambda t: m.l1 * np.cos(t) + np.sqrt(m.l2 ** 2 - (m.l1 * np.sin(t)) ** 2)  # noqa: E731
    fd = (x(th + h) - 2 * x(th) + x(th - h)) / h ** 2 * m.omega ** 2
    np.testing.assert_allclose(ideal_slider_acceleration(th, m.omega, m.l1, m.l2), fd,
                               rtol=1e-5, atol=1e-3)


def test_slider_acceleration_converges_to_ideal_joint():
    m = load_slider_crank(MECH)
    ideal = m.omega ** 2 * m.l1 * (1 + m.l1 / m.l2)
    errs = [abs(_tdc_peak(c, 1e-5) - ideal) / ideal for c in (5e-5, 5e-6)]
    assert errs[1] < errs[0] / 3, errs
    assert errs[1] < 1e-2, errs  # measured 0.65 % at 5 µm (9.1 % at 50 µm)


@pytest.mark.slow
def test_slider_acceleration_converges_to_ideal_joint_fine():
    m = load_slider_crank(MECH)
    ideal = m.omega ** 2 * m.l1 * (1 + m.l1 / m.l2)
    errs = [abs(_tdc_peak(c, 1e-6) - ideal) / ideal for c in (5e-5, 5e-6, 5e-7)]
    assert errs[0] > errs[1] > errs[2], errs
    assert errs[2] < 5e-4, errs


@pytest.mark.parametrize("h_fixed", [None, H_EXUDYN], ids=["adaptive", "fixed_step"])
@pytest.mark.parametrize("mu", [0.0, 0.03])
def test_transient_window_matches_exudyn(mu, h_fixed):
    """Adaptive steps (rtol 1e-7), and fixed steps at Exudyn's step (the speed benchmark's
    same-step comparison), against Exudyn at its fixed step."""
    run_exudyn = _exudyn()
    m = load_slider_crank(MECH, friction=mu)
    tq = 0.25 * 2 * math.pi / m.omega
    tr = simulate(m, tq, rtol=1e-7, h_fixed=h_fixed)
    ours = window_stats(tr.t, tr.outputs[:, 0], tr.outputs[:, 1], tr.outputs[:, 2], 0.0, tq)
    t, a, f, d = run_exudyn(m, tq, H_EXUDYN)
    ref = window_stats(t, a, f, d, 0.0, tq)
    assert ours.impacts == ref.impacts, (ours, ref)
    for k in ("peak_acceleration", "peak_contact_force", "rms_acceleration"):
        x, y = getattr(ours, k), getattr(ref, k)
        assert abs(x - y) <= 0.01 * abs(y), (k, x, y)
    assert abs(ours.contact_fraction - ref.contact_fraction) <= 0.02 * ref.contact_fraction


def test_explicit_and_implicit_agree_in_transient_window():
    m = load_slider_crank(MECH)
    tq = 0.25 * 2 * math.pi / m.omega
    s = []
    for method in ("implicit", "explicit"):
        tr = simulate(m, tq, method=method, rtol=1e-7 if method == "implicit" else 1e-9)
        s.append(window_stats(tr.t, tr.outputs[:, 0], tr.outputs[:, 1], tr.outputs[:, 2], 0, tq))
        assert tr.stats.steps > 0 and tr.stats.impacts[0] == s[-1].impacts
    assert s[0].impacts == s[1].impacts
    for k in ("peak_acceleration", "peak_contact_force", "rms_acceleration", "contact_fraction"):
        assert abs(getattr(s[0], k) - getattr(s[1], k)) <= 0.01 * abs(getattr(s[1], k)), k


def _ensemble(mu: float, n_runs: int):
    run_exudyn = _exudyn()
    T = 2 * math.pi / load_slider_crank(MECH).omega
    keys = ("peak_acceleration", "peak_contact_force", "contact_fraction", "rms_acceleration")
    ours, ref = {k: [] for k in keys}, {k: [] for k in keys}
    for k in range(n_runs):
        m = load_slider_crank(MECH, friction=mu)
        dx0 = k * 0.2e-6
        tr = simulate(m, 4 * T, dx0=dx0, rtol=1e-6)
        w = window_stats(tr.t, tr.outputs[:, 0], tr.outputs[:, 1], tr.outputs[:, 2], T, 4 * T)
        t, a, f, d = run_exudyn(m, 4 * T, 1e-6, dx0=dx0)
        v = window_stats(t, a, f, d, T, 4 * T)
        for key in keys:
            ours[key].append(getattr(w, key))
            ref[key].append(getattr(v, key))
    return {k: (np.array(ours[k]), np.array(ref[k])) for k in keys}


@pytest.mark.slow
def test_ensemble_revolutions_2_to_4_match_exudyn():
    res = _ensemble(0.0, 30)
    for k, (ours, ref) in res.items():
        print(f"{k}: pkm_ked mean {ours.mean():.6g} (std {ours.std(ddof=1):.3g}), "
              f"Exudyn mean {ref.mean():.6g} (std {ref.std(ddof=1):.3g}), "
              f"difference {(ours.mean() - ref.mean()) / ref.mean():+.2%}")
        assert abs(ours.mean() - ref.mean()) <= 0.10 * abs(ref.mean()), k


BAD = [
    ("journal_radius: 0.0095", "journal_radius: 0.0100", "smaller than the bearing"),
    ("journal_radius: 0.0095", "journal_radius: 0.0105", "smaller than the bearing"),
    ("restitution: 0.9", "restitution: 1.5", "clearance.restitution"),
    ("restitution: 0.9", "restitution: 0.0", "clearance.restitution"),
    ("friction: 0.0", "friction: -0.01", "clearance.friction"),
    ("law: lankarani-nikravesh", "law: kelvin", "clearance.law"),
    ("bearing_radius: 0.0100", "bearing_radius: -0.01", "clearance.bearing_radius"),
]


@pytest.mark.parametrize("old,new,what", BAD)
def test_bad_mechanism_file(tmp_path, old, new, what):
    text = MECH.read_text()
    assert old in text
    p = tmp_path / "bad.yaml"
    p.write_text(text.replace(old, new))
    with pytest.raises(ModelError) as err:
        load_slider_crank(p)
    line = next(i for i, s in enumerate(p.read_text().splitlines(), 1) if new in s)
    assert err.value.file == str(p)
    assert any(i.line == line for i in err.value.issues), (line, str(err.value))
    assert what in str(err.value)
