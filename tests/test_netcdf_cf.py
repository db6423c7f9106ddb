"""The sweep's NetCDF file as xarray / CF users read it: every units attribute parses with pint
(and UDUNITS, through cfunits), every variable has a long_name, the file declares its
Conventions and passes the CF checker (cfchecker), periodic grids hold each angle once.

pint and cfchecker are test dependencies: without them these tests skip, except on CI (env var
CI set). cfchecker needs the UDUNITS-2 C library (Debian's libudunits2-0, installed by
``make test`` when missing). It downloads the CF standard-name, area-type and region tables
unless given local ones; the tests give it empty tables (this machine has no network, and the
files use no standard_name: the CF table has none for structural mechanics quantities).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from peers import require

import pkm_ked as pk
from pkm_ked.results.cf import CONVENTIONS
from pkm_ked.results.dataset import load_dataset, save_dataset, stacked

ROOT = Path(__file__).resolve().parent.parent


def _need(module: str):
    return require(module)  # cfunits raises OSError without libudunits2: also a skip locally


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    robot = pk.load_robot(ROOT / "robots/sprint_z3.yaml")
    ds = pk.sweep(robot, {"theta": np.radians([0.0, 20.0]), "psi": np.radians([0.0, 120.0, 240.0])},
                  {"p_z": 0.875}, n_modes=3)
    path = save_dataset(ds, tmp_path_factory.mktemp("cf") / "map.nc")
    return robot, ds, path


def _variables(ds):
    return {**{k: v for k, v in ds.coords.items()}, **{k: v for k, v in ds.data_vars.items()}}


def test_every_units_attribute_parses_with_pint(saved):
    pint = _need("pint")
    robot, ds, path = saved
    ureg = pint.UnitRegistry()
    back = load_dataset(path)
    parsed = {}
    for name, v in _variables(back).items():
        assert v.attrs.get("long_name"), name
        if v.dtype.kind in "fiu" and "flag_values" not in v.attrs and "flag_masks" not in v.attrs:
            assert "units" in v.attrs, name  # every number has a unit
        if "units" in v.attrs:
            parsed[name] = ureg.parse_units(v.attrs["units"])
    print(f"{len(parsed)} units attributes parsed by pint: "
          + ", ".join(f"{k} [{back[k].attrs['units']}]" for k in parsed))
    assert parsed["displacement_translation"] == ureg.meter and parsed["displacement_rotation"] == ureg.radian
    assert parsed["stiffness_mr"] == ureg.newton * ureg.meter / ureg.radian
    assert parsed["stiffness_mt"] == ureg.newton and parsed["frequency"] == ureg.hertz
    assert back.attrs["Conventions"] == CONVENTIONS


def test_units_are_udunits_units(saved):
    cfunits = _need("cfunits")
    robot, ds, path = saved
    for name, v in _variables(load_dataset(path)).items():
        if "units" in v.attrs:
            assert cfunits.Units(v.attrs["units"]).isvalid, (name, v.attrs["units"])


def test_file_passes_the_cf_checker(saved, tmp_path):
    _need("cfchecker")
    _need("cfunits")
    robot, ds, path = saved
    tables = {"-s": ("standard_name_table", "last_modified"), "-a": ("area_type_table", "date"),
              "-r": ("standard_region_list", "date")}
    args = []
    for flag, (root, date) in tables.items():
        f = tmp_path / f"{root}.xml"
        f.write_text(f'<?xml version="1.0"?>\n<{root}><version_number>0</version_number>'
                     f"<{date}>none</{date}></{root}>\n")
        args += [flag, str(f)]
    r = subprocess.run([sys.executable, "-c", "from cfchecker.cfchecks import main; main()", *args, str(path)],
                       capture_output=True, text=True, timeout=300)
    summary = [line for line in r.stdout.splitlines() if line.startswith(("ERRORS", "WARNINGS", "INFORMATION"))]
    print("cfchecker:", "; ".join(summary))
    assert "ERRORS detected: 0" in r.stdout, r.stdout[-3000:] + r.stderr[-2000:]
    assert "WARNINGS given: 0" in r.stdout, r.stdout[-3000:]


def test_round_trip_keeps_the_sixes(saved):
    robot, ds, path = saved
    back = load_dataset(path)
    assert back.identical(ds)
    assert back.reaction_force_base.sel(joint="limb1.S", axis="x").shape == (2, 3)
    pose = robot.pose(theta=np.radians(20.0), psi=np.radians(120.0), p_z=0.875)
    res = pk.solve_static(robot, pose)
    u = stacked(back, "displacement")[1, 1]
    assert np.max(np.abs(u - res.platform_displacement)) <= 1e-10 * np.max(np.abs(res.platform_displacement))
    K = stacked(back, "stiffness")[1, 1]
    K_ref = pk.cartesian_stiffness(robot, pose)
    assert np.max(np.abs(K - K_ref)) <= 1e-9 * np.max(np.abs(K_ref))
    W = stacked(back, "reaction_base")[1, 1, list(back.joint.values).index("limb2.S")]
    ref = np.concatenate([res.reactions["limb2.S"].force, res.reactions["limb2.S"].moment])
    assert np.max(np.abs(W - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_periodic_grid_holds_each_angle_once():
    from pkm_ked.commands.sweep import parse_grid

    robot = pk.load_robot(ROOT / "robots/sprint_z3.yaml")
    g = parse_grid(robot, ["psi=0:360deg:73", "theta=0:40deg:41"])
    assert g["psi"].size == 72 and np.isclose(np.degrees(g["psi"][1]), 5.0)
    wrapped = np.round(np.mod(g["psi"], 2 * np.pi), 12)
    assert np.unique(wrapped).size == g["psi"].size
    assert g["theta"].size == 41  # not a full turn: both ends kept
    assert parse_grid(robot, ["psi=-180:180deg:5"])["psi"].size == 4
