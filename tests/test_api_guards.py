"""Guards at the public API: a pose belongs to its robot's geometry; load points are checked."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import pkm_ked as pk
from pkm_ked.errors import SolverError

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def z3():
    return pk.load_robot(ROOT / "robots" / "sprint_z3.yaml")


def test_pose_of_another_geometry_is_refused(z3):
    pose = z3.pose(theta=0.1)
    other = pk.load_robot(ROOT / "robots" / "polishing_5dof.yaml")
    with pytest.raises(SolverError, match="another robot geometry"):
        pk.solve_static(other, pose)
    # a longer limb body (S joint moved along the limb): the loops no longer close
    limb = z3.limbs[0]
    S = limb.joints[-1]
    longer = dataclasses.replace(S, origin=dataclasses.replace(S.origin, xyz=S.origin.xyz + [0, 0, 0.05]))
    moved = dataclasses.replace(z3, limbs=(dataclasses.replace(limb, joints=limb.joints[:-1] + (longer,)),)
                                + z3.limbs[1:])
    assert moved.geometry_fingerprint != z3.geometry_fingerprint
    with pytest.raises(SolverError, match="another robot geometry"):
        pk.cartesian_stiffness(moved, pose)


def test_pose_is_valid_for_a_robot_differing_only_in_stiffness(z3):
    # the identified file changes a section and the load's centre of mass, not the geometry
    ident = pk.load_robot(ROOT / "robots" / "sprint_z3_identified.yaml")
    assert ident.geometry_fingerprint == z3.geometry_fingerprint
    res = pk.solve_static(ident, z3.pose(theta=0.1))
    assert res.equilibrium_residual < 1e-9 * np.linalg.norm(res.applied_wrench[:3])


@pytest.mark.parametrize("point", [[0, 0, np.nan], [0, 0], [0, 0, 1, 2], "abc"])
def test_bad_load_point_is_a_typed_error(z3, point):
    pose = z3.pose()
    with pytest.raises(SolverError, match="point must be 3 finite coordinates"):
        pk.solve_static(z3, pose, gravity=False, wrench=[0, 0, -500, 0, 0, 0], point=point)
    with pytest.raises(SolverError, match="point must be 3 finite coordinates"):
        pk.cartesian_stiffness(z3, pose, point=point)


def test_pose_coordinates_are_read_only_and_pickle():
    """A pose is immutable: its coordinate mappings refuse assignment (a changed value would
    no longer match the pose's frames) yet stay dicts for readers and survive pickling."""
    import copy
    import json
    import pickle

    import pkm_ked as pk
    from pkm_ked.model.pose import Coordinates

    robot = pk.load_robot(ROOT / "robots" / "sprint_z3.yaml")
    pose = robot.pose()
    for mapping in (pose.coords, pose.independent):
        assert isinstance(mapping, Coordinates) and isinstance(mapping, dict)
        key = next(iter(mapping))
        with pytest.raises(TypeError, match="read-only"):
            mapping[key] = 0.0
        with pytest.raises(TypeError):
            mapping.update({key: 0.0})
        with pytest.raises(TypeError):
            del mapping[key]
    back = pickle.loads(pickle.dumps(pose))
    assert back.coords == pose.coords and isinstance(back.coords, Coordinates)
    assert copy.deepcopy(pose).independent == pose.independent
    assert json.loads(json.dumps(pose.coords)) == pose.coords
    assert robot.pose(**pose.independent).coords == pose.coords
