"""Kinematics of parallel kinematic machines: pose solve, closed-form limb IK, Jacobians.

``solve_pose(robot, coords)`` (what ``Robot.pose(**coords)`` calls) finds the dependent
platform coordinates and every joint variable from the independent coordinates by loop
closure (:mod:`.closure`: S joints 3 equations, U 4, R 5, fixed 6), solved numerically with
an analytic Jacobian (:mod:`.solve`) from closed-form limb initial guesses
(:mod:`.closed_form`), and fills a :class:`~pkm_ked.model.pose.Pose` (:mod:`.state`).
``jacobian`` / ``is_singular`` (:mod:`.jacobian`) give the actuated-joint rate map and the
singularity check; ``solve_poses`` sweeps a list of poses with warm starts.

Frames: base frame unless named; a joint's centre is its child frame's origin (for a P joint
the moving body's point — the carriage); the chain end is the closing joint's parent frame.
A link runs from the centre of the joint before it to the joint after it; a link ending at a
P joint ends at that joint's frame origin (its parent side), so the stroke is the gap inside
the P joint and a cylinder and its rod keep their lengths.
Pose coordinates p_x, p_y, p_z are the platform frame's origin (``PoseSpec``); the reference
point is reported separately (``Pose.p_base_reference``).
"""

from __future__ import annotations

from .chain import RobotSpec, compile_robot
from .closed_form import LimbIK, LimbUnreachable, closed_form_ik, limb_pattern
from .jacobian import Singularity, actuated_joints, is_singular, jacobian, rate_jacobian, singularity
from .limits import LimitViolation, check_joint_limits, joint_limit_violations
from .solve import solve_pose, solve_poses
from .state import element_frame

__all__ = [
    "solve_pose",
    "solve_poses",
    "jacobian",
    "rate_jacobian",
    "actuated_joints",
    "singularity",
    "is_singular",
    "Singularity",
    "limb_ik",
    "closed_form_ik",
    "limb_pattern",
    "LimbIK",
    "LimbUnreachable",
    "compile_robot",
    "RobotSpec",
    "element_frame",
    "check_joint_limits",
    "joint_limit_violations",
    "LimitViolation",
]


def limb_ik(robot, limb: str, p_base_platform, R_base_platform) -> LimbIK | None:
    """Closed-form joint variables of one limb (by name) for a given platform frame
    (origin ``p_base_platform`` (3,) m, rotation ``R_base_platform`` (3, 3)); None if the
    limb's chain has no closed form. Raises KinematicsError if out of reach."""
    import numpy as np

    spec = compile_robot(robot)
    ls = next((l for l in spec.limbs if l.name == limb), None)
    if ls is None:
        raise KeyError(f"no limb {limb!r}; limbs: {[l.name for l in spec.limbs]}")
    p = np.asarray(p_base_platform, float)
    R = np.asarray(R_base_platform, float)
    return closed_form_ik(ls, p + R @ ls.p_po, R @ ls.R_po)
