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


# ------------------------------------------------------------------ pk.monte_carlo (robot level)

T_END, DT = 2e-3, 1e-3   # the first 2 ms of Eq. (38) with every bearing active: test time


@pytest.fixture(scope="module")
def stochastic_robot(tmp_path_factory):
    import shutil

    import pkm_ked as pk

    path = tmp_path_factory.mktemp("mc") / "polishing_stochastic.yaml"
    path.write_text(stochastic_text())
    shutil.copy(ROBOT.parent / "polishing_serial_chain.urdf", path.parent)  # its serial chain
    return pk.load_robot(path)


def _mc(robot, n=3, **kw):
    import pkm_ked as pk

    kw.setdefault("outputs", ("envelopes", "statistics", "series"))
    return pk.monte_carlo(robot, "polishing-eq38", n, 42, t_end=T_END, dt=DT, **kw)


@pytest.fixture(scope="module")
def one(stochastic_robot):
    """Three samples, seed 42, in this process, with everything."""
    seen = []
    ds = _mc(stochastic_robot, workers=1, progress=lambda d, n: seen.append((d, n)))
    assert seen == [(1, 3), (2, 3), (3, 3)]
    return ds


def test_robot_monte_carlo_identical_for_workers_and_local_cluster(stochastic_robot, one):
    """1 and 2 local workers, and a LocalCluster of 2 reached by its address alone (no
    default client in this process: scheduler="local" is the slider-crank test's)."""
    xr = pytest.importorskip("xarray")
    xr.testing.assert_identical(one, _mc(stochastic_robot, workers=2))
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask = _mc(stochastic_robot, scheduler=cluster.scheduler_address)
    xr.testing.assert_identical(one, dask)


def test_robot_monte_carlo_dataset(stochastic_robot, one):
    import pkm_ked as pk

    # the clearances are the sampler's, per sample and bearing, in pk's bearing order
    assert tuple(one.bearing.values) == pk.clearance.bearing_names(stochastic_robot)
    for i in range(3):
        m = sample_robot_clearances(stochastic_robot, 42, i)
        np.testing.assert_array_equal(one.radial_clearance.values[i], [v["radial"] for v in m.values()])
        np.testing.assert_array_equal(one.axial_clearance.values[i], [v["axial"] for v in m.values()])
    # each sample's run is pk.simulate with its mapping (sample 1 redone here)
    run = pk.simulate(stochastic_robot, pk.trajectory.load("polishing-eq38", stochastic_robot),
                      T_END, DT, clearance=sample_robot_clearances(stochastic_robot, 42, 1),
                      outputs=("platform",))
    np.testing.assert_array_equal(one.platform_translation.values[1], run.platform_translation.values)
    np.testing.assert_array_equal(one.impacts_radial.values[1], run.impacts_radial.values)
    assert one.steps.values[1] == run.attrs["steps"]
    # the clearances change the motion: three samples, three envelopes
    assert len(set(one.platform_translation_max_abs.values[:, 0].tolist())) == 3
    # the envelopes and statistics are those of the series (sample, time, axis)
    for name in ("platform_translation", "platform_rotation"):
        s = one[name].values
        assert s.shape == (3, round(T_END / DT) + 1, 3) and np.all(np.isfinite(s))
        np.testing.assert_array_equal(one[f"{name}_max_abs"].values, np.abs(s).max(axis=1))
        np.testing.assert_array_equal(one[f"{name}_mean"].values, s.mean(axis=0))
        np.testing.assert_array_equal(one[f"{name}_max"].values, s.max(axis=0))
        np.testing.assert_array_equal(one[f"{name}_percentile"].sel(percentile=50).values,
                                      np.median(s, axis=0))
    # units and long_name on every variable and coordinate with numbers
    for k, v in one.variables.items():
        assert "long_name" in v.attrs or k == "axis", k
        if v.dtype.kind in "fi":
            assert "units" in v.attrs, k


def test_robot_monte_carlo_outputs_and_bad_input(stochastic_robot, one):
    import pkm_ked as pk

    small = _mc(stochastic_robot, n=2, outputs=("envelopes",))
    assert "platform_translation" not in small and "platform_translation_mean" not in small
    np.testing.assert_array_equal(small.platform_translation_max_abs.values,
                                  one.platform_translation_max_abs.values[:2])
    for kw, what in ((dict(n_samples=0), "samples"), (dict(seed=-2), "seed"),
                     (dict(outputs=("histogram",)), "output"),
                     (dict(simulate_options={"clearance": False}), "set by monte_carlo"),
                     (dict(simulate_options={"clearance_options": {"method": "rk4"}}),
                      "clearance integration method")):
        args = dict(n_samples=2, seed=1) | kw
        n, s = args.pop("n_samples"), args.pop("seed")
        with pytest.raises(ModelError, match=what):
            pk.monte_carlo(stochastic_robot, "polishing-eq38", n, s, t_end=T_END, dt=DT, **args)
    hexapod = pk.load_robot(ROBOT.parent / "hexapod_6ups.yaml")
    with pytest.raises(ModelError, match="no bearing with clearance"):
        pk.monte_carlo(hexapod, "polishing-eq38", 2, 1, t_end=T_END, dt=DT)
    with pytest.warns(pk.errors.PkmKedWarning, match="every sample is the same"):
        pk.monte_carlo(ROBOT, "polishing-eq38", 1, 1, t_end=DT, dt=DT, outputs=("envelopes",))


def test_cli_monte_carlo(stochastic_robot, one, tmp_path):
    from typer.testing import CliRunner

    from pkm_ked.cli import app
    from pkm_ked.results.dataset import load_dataset

    out, png = tmp_path / "mc.nc", tmp_path / "mc.png"
    args = ["monte-carlo", stochastic_robot.file, "--trajectory", "polishing-eq38", "--t-end",
            "2ms", "--dt", "1ms", "-n", "2", "--seed", "42", "--quiet"]
    r = CliRunner().invoke(app, args + ["-o", str(out), "--plot", str(png)])
    assert r.exit_code == 0, r.output
    assert out.exists() and png.exists() and "2 samples" in r.output
    ds = load_dataset(out)
    assert list(ds.bearing.values) == list(one.bearing.values)
    for name in ("radial_clearance", "platform_translation_max_abs", "impacts_axial"):
        np.testing.assert_array_equal(ds[name].values, one[name].values[:2])
    # outputs checked before the run; bad numbers and files: exit 2 naming the option
    for extra, option in ((["-o", str(tmp_path / "no" / "mc.nc")], "--out"),
                          (["-o", str(out), "--plot", str(tmp_path / "mc.pdf")], "--plot"),
                          (["-o", str(out), "--seed", "-1"], "--seed"),
                          (["-o", str(out), "--clearance-method", "rk4"], "--clearance-method"),
                          (["-o", str(out), "--scheduler", "nowhere"], "--scheduler")):
        r = CliRunner().invoke(app, args + extra)
        assert r.exit_code == 2 and option in r.output and "Traceback" not in r.output, r.output


def test_clearance_argument_replaces_the_files_descriptions():
    """The shipped file with clearance= gives the same draws as a file that says the same."""
    import pkm_ked as pk
    from pkm_ked.clearance.robot_monte_carlo import _replace

    d = {"radial": {"mean": "0.05 mm", "std": "0.01 mm", "truncation": ["0.03 mm", "0.06 mm"]},
         "axial": {"mean": "0.04 mm", "std": "0.01 mm", "truncation": ["0.02 mm", "0.05 mm"]}}
    over = {f"leg{i}.U.{a}": d for i in (1, 2, 3) for a in ("axis", "axis2")}
    mine = _replace(tuple(robot_bearings(ROBOT)), over)
    for i in range(3):
        assert sample_bearings(mine, 42, i) == sample_robot_clearances(stochastic_text(), 42, i)
    for bad, what in (({"leg9.U.axis": d}, "unknown bearing"),
                      ({"leg1.U.axis": {"radius": "1 mm"}}, "unknown key"),
                      ({"leg1.U.axis": {"radial": "25 mm"}}, "smaller than the bearing radius"),
                      ({"leg1.U.axis": {"radial": {"mean": "0.05 mm", "std": "0.01 mm"}}},
                       "needs its truncation")):
        with pytest.raises(ModelError, match=what):
            pk.monte_carlo(ROBOT, "polishing-eq38", 2, 1, t_end=T_END, dt=DT, clearance=bad)


def test_docs_example_runs(monkeypatch):
    """docs/clearance.md's pk.monte_carlo example, as written (from the repository root)."""
    import re

    root = ROBOT.parents[1]
    text = (root / "docs" / "clearance.md").read_text()
    section = text.split("## Monte Carlo of the robot", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1
    monkeypatch.chdir(root)
    exec(compile(blocks[0], "docs/clearance.md[Monte Carlo of the robot]", "exec"), {})


def test_warnings_of_the_runs_are_said_once(stochastic_robot):
    """A run's warning (here: the LN law at a restitution it does not represent, from every
    bearing of every run) is said once with the samples that gave it, from workers too."""
    import warnings

    import pkm_ked as pk

    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        pk.monte_carlo(stochastic_robot, "polishing-eq38", 2, 3, t_end=DT, dt=DT, workers=2,
                       outputs=("envelopes",),
                       simulate_options={"clearance_options": {"restitution": 0.5}})
    law = [w for w in said if "valid only for a restitution" in str(w.message)]
    assert len(law) == 1 and str(law[0].message).startswith("sample 0 and 1 more: ")
    assert law[0].category is UserWarning
