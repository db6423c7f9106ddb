"""Independent finite-element references used as cross-checks in the tests.

:mod:`.opensees_model` builds a general-purpose OpenSees (openseespy) model of a robot at a
pose from nothing but :mod:`pkm_ked.model.robot` and :mod:`pkm_ked.model.pose` (no pkm_ked assembly or
solver code), solves it statically and reports the platform displacement and the joint
reactions in pkm_ked's conventions. :mod:`.hand_3prs` builds the paper's 3-PRS by hand
(robot and pose), so the reference can be exercised without the robot-file loader or the
kinematics.
"""
