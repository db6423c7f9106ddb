"""The fixed-length-leg model of a robot with telescopic legs, at one pose (test reference).

Built from the robot file's data and the pose's joint centres only, without pkm_ked's
telescopic code: each telescopic leg becomes, at this pose, a cylinder of its fixed length
L_c (the P joint's origin offset), the P joint at zero stroke, a rigid body for the part of
the rod inside the cylinder (length L_o = rod_length - (leg - L_c), mass and inertia of a
hollow or solid circular tube in closed form: m = rho pi (r_o^2 - r_i^2) L_o, about its
centre I_axial = m (r_o^2 + r_i^2) / 2, I_transverse = m (3 (r_o^2 + r_i^2) + L_o^2) / 12),
a fixed joint, and the rod as an elastic link of length leg - L_c (the next joint's origin
moved to it). ``leg`` is the distance from the cylinder's start joint centre to the rod's end
joint centre at the pose. The resulting robot has no telescopic joint: its P stroke is a
rigid gap of length 0 at this pose.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pkm_ked.model.robot import Joint, Limb, Origin, RigidLink, SpringSet


def _tube_radii(section, spec) -> tuple[float, float]:
    if spec.get("shape") == "tube":
        return 0.5 * spec["outer_diameter"], 0.5 * spec["inner_diameter"]
    if spec.get("shape") == "circle":
        return 0.5 * spec["diameter"], 0.0
    raise ValueError(f"rod section {spec!r}: only tube or circle in this reference")


def _inner_part(rod, rod_spec: dict, L_o: float, axis: np.ndarray):
    r_o, r_i = _tube_radii(rod.sections[0], rod_spec)
    m = rod.material.rho * np.pi * (r_o**2 - r_i**2) * L_o
    I_ax = m * (r_o**2 + r_i**2) / 2.0
    I_tr = m * (3.0 * (r_o**2 + r_i**2) + L_o**2) / 12.0
    a = axis / np.linalg.norm(axis)
    inertia = I_tr * np.eye(3) + (I_ax - I_tr) * np.outer(a, a)
    return m, -0.5 * L_o * a, inertia


def fixed_leg_robot(robot, pose, section_specs: dict):
    """The fixed-length-leg equivalent of ``robot`` at ``pose`` (see the module doc).

    ``section_specs``: the file's ``sections`` mapping with SI numbers (name -> dict), to
    read the rods' radii (the rod's section is the one of the same area)."""
    limbs = []
    for limb in robot.limbs:
        ks = [k for k, j in enumerate(limb.joints) if j.telescopic is not None]
        if not ks:
            limbs.append(limb)
            continue
        (k,) = ks
        state = pose.limb(limb.name)
        A = np.asarray(state.joints[k - 1].p_base, float)   # the cylinder's start joint centre
        E = np.asarray(state.joints[k + 1].p_base, float)   # the rod's end joint centre
        P = limb.joints[k]
        L_c = float(np.linalg.norm(P.origin.xyz))
        leg = float(np.linalg.norm(E - A))
        free = leg - L_c
        L_o = P.telescopic.rod_length - free
        assert free > 0 and 0 <= L_o <= L_c, (limb.name, free, L_o)
        rod = limb.links[k]
        rod_spec = next(v for v in section_specs.values() if _same_area(v, rod.sections[0].A))
        axis = np.asarray(P.axis, float)
        m, com, inertia = _inner_part(rod, rod_spec, L_o, axis)
        inner = RigidLink(name="rod_inner", key=f"{limb.name}.rod_inner", mass=m,
                          center_of_mass=com, inertia=inertia)
        fixed = Joint(name="rod_base", key=f"{limb.name}.rod_base", type="fixed", origin=Origin(),
                      axis=None, axis2=None, actuated=False,
                      springs=SpringSet(status=("rigid",) * 6, stiffness=np.full(6, np.inf)))
        nxt = limb.joints[k + 1]
        nxt = dataclasses.replace(nxt, origin=Origin(xyz=axis * free, rpy=nxt.origin.rpy))
        P0 = dataclasses.replace(P, telescopic=None, initial=(0.0,))
        joints = limb.joints[:k] + (P0, fixed, nxt) + limb.joints[k + 2:]
        links = limb.links[:k] + (inner, rod) + limb.links[k + 1:]
        limbs.append(Limb(name=limb.name, mount=limb.mount, joints=joints, links=links,
                          platform_origin=limb.platform_origin, frame_joint=limb.frame_joint))
    if all(a is b for a, b in zip(limbs, robot.limbs)):
        return robot
    return dataclasses.replace(robot, limbs=tuple(limbs))


def _same_area(spec: dict, A: float) -> bool:
    try:
        r_o, r_i = _tube_radii(None, spec)
    except ValueError:
        return False
    return abs(np.pi * (r_o**2 - r_i**2) - A) <= 1e-12 * A


def section_specs(path) -> dict:
    """The ``sections`` of a robot file with lengths in SI (mm strings parsed)."""
    from pkm_ked import units
    from ruamel.yaml import YAML

    data = YAML(typ="safe").load(open(path))
    out = {}
    for name, sec in data["sections"].items():
        out[name] = {k: (v if k == "shape" else units.to_si(v, units.LENGTH)) for k, v in sec.items()}
    return out


def reference_model(robot, pose):
    """``(robot, pose)`` of the fixed-length-leg model at this pose (the inputs themselves for
    a robot without telescopic legs)."""
    ref = fixed_leg_robot(robot, pose, section_specs(robot.file)) if robot.file else robot
    if ref is robot:
        return robot, pose
    return ref, ref.pose(**pose.independent)
