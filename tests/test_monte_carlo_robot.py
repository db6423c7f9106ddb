"""Monte Carlo of the robot's clearances: sampling the robot file's statistical descriptions.

* the mapping lists every bearing the file declares, in file order, with the fixed values as
  written (the polishing robot as shipped: Table IV) and the statistical ones drawn inside
  their truncation;
* the draws of one bearing follow the truncated normal of its description (mean and standard
  deviation against scipy.stats.truncnorm's closed forms, an independent implementation,
  within 4 standard errors) and are uncorrelated between bearings;
* seeded: the same (seed, index) gives the same mapping, in this process or in any worker;
  a bearing's draws do not move when another bearing gets a distribution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from pkm_ked.clearance import (robot_bearings, run_samples, sample_bearings,
                               sample_robot_clearances, stochastic_bearings)
from pkm_ked.errors import ModelError

ROBOT = Path(__file__).resolve().parents[1] / "robots" / "polishing_5dof.yaml"
FIXED = "radial: 0.05 mm, axial: 0.04 mm"   # Table IV's H_i1, H_i2 (the legs' U joints)
#: H_i1, H_i2 as truncated normals (mean Table IV's value; spread and bounds chosen here)
RADIAL = dict(mean=0.05e-3, std=0.01e-3, lo=0.03e-3, hi=0.06e-3)
AXIAL = dict(mean=0.04e-3, std=0.01e-3, lo=0.02e-3, hi=0.05e-3)


def stochastic_text(extra: str | None = None) -> str:
    """The polishing robot with its legs' U bearings (H_i1, H_i2) statistical; ``extra``: the
    composite S joints' first bearing (H_i3) statistical too."""
    text = ROBOT.read_text()
    assert text.count(FIXED) == 2
    text = text.replace(FIXED, (
        "radial: {mean: 0.05 mm, std: 0.01 mm, truncation: [0.03 mm, 0.06 mm]}, "
        "axial: {mean: 0.04 mm, std: 0.01 mm, truncation: [0.02 mm, 0.05 mm]}"))
    if extra:
        h3 = "axis: {radial: 0.03 mm, axial: 0.02 mm,"
        assert text.count(h3) == 1
        text = text.replace(h3, "axis: {radial: {mean: 0.03 mm, std: 0.005 mm, truncation: "
                                "[0.02 mm, 0.04 mm]}, axial: 0.02 mm,")
    return text


def test_shipped_robot_samples_its_fixed_table_iv_values():
    m = sample_robot_clearances(ROBOT, seed=1, index=0)
    assert list(m) == [b.key for b in robot_bearings(ROBOT)]
    assert len(m) == 17 and stochastic_bearings(ROBOT) == []
    # Table IV (mm): H_i1..H_i5 radial 0.05 0.05 0.03 0.03 0.03, axial 0.04 0.04 0.02 0.03 0.03
    assert m["leg2.U.axis2"] == {"radial": 0.05e-3, "axial": 0.04e-3}
    assert m["leg3.S.axis"] == {"radial": 0.03e-3, "axial": 0.02e-3}
    assert m["center.U.axis"] == {"radial": 0.07e-3, "axial": 0.05e-3}
    assert sample_robot_clearances(ROBOT, seed=2, index=5) == m


def test_statistical_bearings_drawn_in_their_truncation_fixed_ones_kept():
    text = stochastic_text()
    sto = stochastic_bearings(text)
    assert sto == [f"leg{i}.U.{a}" for i in (1, 2, 3) for a in ("axis", "axis2")]
    a = sample_robot_clearances(text, seed=7, index=0)
    b = sample_robot_clearances(text, seed=7, index=1)
    fixed = sample_robot_clearances(ROBOT, seed=7, index=0)
    for key in a:
        if key in sto:
            for k, d in (("radial", RADIAL), ("axial", AXIAL)):
                assert d["lo"] <= a[key][k] <= d["hi"]
            assert a[key] != b[key]
        else:
            assert a[key] == b[key] == fixed[key]
    # every stochastic value its own draw (the legs share one YAML anchor, not one sample)
    assert len({a[k]["radial"] for k in sto}) == len(sto)


def test_draws_follow_the_truncated_normal_and_are_independent():
    from scipy.stats import truncnorm

    bearings = robot_bearings(stochastic_text())
    n = 1000
    draws = [sample_bearings(bearings, 11, i) for i in range(n)]
    for key, kind, d in (("leg1.U.axis", "radial", RADIAL), ("leg3.U.axis2", "axial", AXIAL)):
        x = np.array([s[key][kind] for s in draws])
        assert x.min() >= d["lo"] and x.max() <= d["hi"]
        ref = truncnorm((d["lo"] - d["mean"]) / d["std"], (d["hi"] - d["mean"]) / d["std"],
                        loc=d["mean"], scale=d["std"])
        assert abs(x.mean() - ref.mean()) < 4 * ref.std() / math.sqrt(n)
        assert abs(x.std() - ref.std()) < 4 * ref.std() / math.sqrt(2 * n)
    # uncorrelated: radial vs axial of one bearing, and one leg's vs another's (|r| < 4/sqrt(n))
    r1 = np.array([s["leg1.U.axis"]["radial"] for s in draws])
    for other in ([s["leg1.U.axis"]["axial"] for s in draws],
                  [s["leg2.U.axis"]["radial"] for s in draws]):
        assert abs(np.corrcoef(r1, np.array(other))[0, 1]) < 4 / math.sqrt(n)


def test_a_bearings_draws_do_not_move_when_another_gets_a_distribution():
    one, two = stochastic_text(), stochastic_text(extra="H_i3")
    assert "leg1.S.axis" in stochastic_bearings(two)
    for i in range(3):
        a, b = sample_robot_clearances(one, 5, i), sample_robot_clearances(two, 5, i)
        assert a["leg1.U.axis"] == b["leg1.U.axis"] and a["leg2.U.axis2"] == b["leg2.U.axis2"]
        assert a["leg1.S.axis"] != b["leg1.S.axis"]


@dataclass(frozen=True)
class _Draw:
    """A Monte Carlo task that only samples the robot file (picklable for worker processes)."""

    text: str

    def __call__(self, index, seed):
        return sample_robot_clearances(self.text, seed, index)


def test_samples_independent_of_worker_count_and_seeded():
    task = _Draw(stochastic_text())
    one = run_samples(task, 6, seed=42, workers=1)
    assert run_samples(task, 6, seed=42, workers=2) == one
    assert run_samples(task, 3, seed=42) == one[:3]       # sample i depends on (seed, i) alone
    other = run_samples(task, 6, seed=43)
    assert all(o["leg1.U.axis"] != s["leg1.U.axis"] for o, s in zip(other, one))


@pytest.mark.parametrize("seed", [-1, 1.5, "7", True])
def test_bad_seed_is_a_model_error(seed):
    with pytest.raises(ModelError, match="seed"):
        sample_robot_clearances(ROBOT, seed, 0)
