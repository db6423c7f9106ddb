"""A readable summary of a robot (``pkm-ked check``) and the robot file's JSON schema.

Lengths are shown in mm, angles in deg, stiffnesses in N/um and N*m/rad (the units of the
papers' tables); the model itself is SI.
"""

from __future__ import annotations

import math

from ..model.robot import DIRECTIONS, ElasticLink, Joint, Robot
from ..topology.checks import CLOSURE_EQUATIONS

__all__ = ["describe_robot", "robot_json_schema", "dof_counts"]


def robot_json_schema() -> dict:
    """JSON Schema of the robot file (for ``pkm-ked schema``)."""
    from ..topology import robot_json_schema as schema

    return schema()


def dof_counts(robot: Robot) -> dict[str, int]:
    """Loop-closure bookkeeping: joint variables of the non-closing joints, closure equations
    of the closing joints, independent and dependent pose coordinates, and the mobility
    (independent coordinates when the closure problem is square)."""
    variables = sum(j.n_variables for limb in robot.limbs for j in limb.joints[:-1])
    equations = sum(CLOSURE_EQUATIONS.get(limb.joints[-1].type, 0) for limb in robot.limbs)
    independent = len(robot.pose_spec.independent)
    dependent = len(robot.pose_spec.dependent)
    return {"joint_variables": variables, "closure_equations": equations,
            "independent": independent, "dependent": dependent,
            "actuated": sum(j.actuated for limb in robot.limbs for j in limb.joints)}


def _spring_text(j: Joint) -> str:
    parts = []
    for d, status, k in zip(DIRECTIONS, j.springs.status, j.springs.stiffness):
        if status == "spring":
            value = f"{k / 1e6:g} N/um" if d[0] == "t" else f"{k / 1e6:g} MN*m/rad"
            parts.append(f"{d} {value}")
        else:
            parts.append(f"{d} {status}")
    return ", ".join(parts)


def _frame_name(limb, frame: str) -> str:
    if frame != "limb":
        return f"{frame} frame"
    from ..kinematics.spring_frames import limb_frame_index

    return f"limb frame (u, v, w: the child frame of joint {limb.joints[limb_frame_index(limb)].name!r})"


def _frames_text(limb, j: Joint) -> str:
    """Which frames a joint's springs act in (docs/robot_file.md, "Spring frames")."""
    t, r = j.spring_frames
    if t == r:
        return f"springs in {_frame_name(limb, t)}"
    return f"springs: translations in {_frame_name(limb, t)}, rotations in {_frame_name(limb, r)}"


def _coord_text(c) -> str:
    if c.kind == "angle":
        f, unit = 180.0 / math.pi, "deg"
    else:
        f, unit = 1e3, "mm"
    return (f"{c.name}: {c.lower * f:g} .. {c.upper * f:g} {unit}, home {c.home * f:g} {unit}")


def _serial_lines(robot: Robot) -> list[str]:
    """The serial chain (joints, bodies, tool and process force) and the damping."""
    lines = []
    c = getattr(robot, "serial_chain", None)
    if c is not None:
        src = f" from {c.urdf}" if c.urdf else " (inline)"
        lines.append(f"serial chain{src}: {c.mass:g} kg, mount at {[float(x) for x in c.mount.xyz]} m "
                     f"in the platform frame; driven joints {', '.join(c.joint_names) or 'none'}")
        for j in c.joints:
            axis = "" if j.type == "fixed" else f" axis {[round(float(a), 6) for a in j.axis]}"
            lines.append(f"  joint {j.name} [{j.type}] {j.parent} -> {j.child}{axis}")
        for b in c.bodies:
            if b.mass > 0:
                lines.append(f"  body  {b.name}: {b.mass:g} kg, centre of mass "
                             f"{[round(float(x), 6) for x in b.center_of_mass]} m")
        t = c.tool
        lines.append(f"  tool on {t.body} at {[float(x) for x in t.xyz]} m, process force "
                     f"{t.force:.6g} N along -{[float(a) for a in t.axis]}; at rest its bodies are "
                     f"the payloads {', '.join(c.payload_names)}")
    d = getattr(robot, "damping", None)
    if d is not None:
        lines.append(f"damping: Rayleigh lambda1 = {d.lambda1:g} 1/s, lambda2 = {d.lambda2:g} s"
                     if d.kind == "rayleigh" else
                     f"damping: modal ratios {', '.join(f'{r:g}' for r in d.ratios)}")
    return lines


def describe_robot(robot: Robot) -> str:
    """A multi-line summary: limbs, joints (type, actuation, springs), links, dof counts,
    pose coordinates with ranges and units, masses and gravity."""
    lines = [f"robot: {robot.name}"]
    if robot.file:
        lines.append(f"file: {robot.file}")
    lines.append(f"limbs: {len(robot.limbs)} ({', '.join(l.name for l in robot.limbs)})")
    for limb in robot.limbs:
        closing = limb.joints[-1]
        lines.append(f"  {limb.name}: " + "-".join(j.type for j in limb.joints)
                     + f" (closes with {closing.type} {closing.name!r}"
                     + (f", limb frame at {limb.frame_joint!r}" if limb.frame_joint else "") + ")")
        for k, j in enumerate(limb.joints):
            flags = []
            if j.actuated:
                flags.append("actuated, locked")
            if k == len(limb.joints) - 1:
                flags.append("closing")
            axis = ""
            if j.axis is not None:
                axis = f" axis {[float(a) for a in j.axis]}"
                if j.axis2 is not None:
                    axis += f" then {[float(a) for a in j.axis2]}"
            lines.append(f"    joint {j.key} [{j.type}]{axis}"
                         + (f" ({', '.join(flags)})" if flags else "")
                         + f"; {_frames_text(limb, j)}: {_spring_text(j)}")
            if k < len(limb.links):
                link = limb.links[k]
                if isinstance(link, ElasticLink):
                    s = link.sections[0]
                    lines.append(f"    link  {link.key}: elastic, {link.n_elements} "
                                 f"{link.element} element(s), {s.kind} A = {s.A * 1e6:.4g} mm^2"
                                 f", E = {link.material.E / 1e9:g} GPa"
                                 + ("" if link.material.rho > 0 else ", massless"))
                else:
                    lines.append(f"    link  {link.key}: rigid, {link.mass:g} kg")
    n = dof_counts(robot)
    lines.append(f"dof: {n['joint_variables']} joint variables + {n['dependent']} dependent "
                 f"pose coordinates = {n['joint_variables'] + n['dependent']}, closure "
                 f"equations {n['closure_equations']}; {n['independent']} independent "
                 f"coordinates, {n['actuated']} actuated joints")
    ps = robot.pose_spec
    lines.append(f"pose: {ps.convention}, position ({', '.join(ps.position_names)}), angles "
                 f"({', '.join(ps.angle_names)}); dependent: {', '.join(ps.dependent) or 'none'}")
    for c in ps.independent:
        lines.append("  " + _coord_text(c))
    payload = sum(p.mass for p in robot.payloads)
    lines.append(f"platform: {robot.platform.mass:g} kg; payloads: {len(robot.payloads)} "
                 f"({payload:g} kg); gravity {[float(g) for g in robot.gravity]} m/s^2")
    lines += _serial_lines(robot)
    if robot.branch:
        lines.append(f"branch: {robot.branch}")
    assumed = robot.source.get("assumed", []) if isinstance(robot.source, dict) else []
    lines.append(f"assumed values: {len(assumed)} (see source.assumed)")
    return "\n".join(lines)
