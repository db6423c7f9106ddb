"""The frames a joint's lumped springs act in at a pose, and the limb frame: one place for the
single-pose kinematics (:mod:`.state`) and the sweeps' batched kinematics.

A joint's translational springs (tx, ty, tz) act in one frame and its rotational springs
(rx, ry, rz) in another, ``Joint.spring_frames`` = (translations, rotations), each one of
:data:`pkm_ked.model.robot.SPRING_FRAMES`:

* ``parent``: the joint frame before its motion (on the base-side body);
* ``child``: the joint frame after its motion (on the platform-side body);
* ``intermediate``: a U joint's frame after its first rotation (both axes are coordinate
  axes there); for the other types it is the child frame;
* ``limb``: the limb frame (u, v, w), the child frame of the limb's ``frame_joint`` (by
  default its first R joint, else its first joint) at the pose.

Which frames are allowed for which joint (a direction that is not orthogonal to the joint's
free motion is refused on loading) is decided in :mod:`pkm_ked.topology.spring_frames`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["spring_rotations", "spring_block", "limb_frame_index"]


def limb_frame_index(limb) -> int:
    """Index of the joint whose child frame is the limb frame of ``limb`` (a
    :class:`pkm_ked.model.robot.Limb`): ``frame_joint``, else the first R joint, else 0."""
    names = [j.name for j in limb.joints]
    if limb.frame_joint is not None and limb.frame_joint in names:
        return names.index(limb.frame_joint)
    return next((k for k, j in enumerate(limb.joints) if j.type == "R"), 0)


def spring_rotations(joint, R_parent, R_child, R_mid, R_limb):
    """(R_base_spring, R_base_spring_rot): the frames of ``joint``'s translational and
    rotational springs (columns the frame's axes in the base frame).

    ``R_parent``, ``R_child``, ``R_mid`` (the U's intermediate frame), ``R_limb``: the joint's
    frames and the limb frame at the pose(s), any batch layout on the leading axes — arrays
    (..., 3, 3), or the sweep's lane matrices — each returned as given (a choice, no
    arithmetic: every path gets the same numbers)."""
    frames = {"parent": R_parent, "child": R_child, "intermediate": R_mid, "limb": R_limb}
    t, r = joint.spring_frames
    return frames[t], frames[r]


def spring_block(R_t: np.ndarray, R_r: np.ndarray) -> np.ndarray:
    """blockdiag(R_t, R_r) (..., 6, 6): spring-frame displacement or wrench (translations,
    rotations) -> base frame, for frames (..., 3, 3)."""
    T = np.zeros(np.broadcast_shapes(R_t.shape, R_r.shape)[:-2] + (6, 6))
    T[..., :3, :3] = R_t
    T[..., 3:, 3:] = R_r
    return T
