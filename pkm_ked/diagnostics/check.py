"""What ``pkm-ked check`` finds at the reference (home) pose beyond the file's own checks:
everything that ``solve``, ``modes`` or ``sweep`` would refuse or get wrong there.

:func:`check_robot` runs, at the home pose: the pose solve (a limb out of reach), the joint
limits, the singularity measures (singular: an error; near-singular, forward or inverse rcond
below ``tolerances.near_singular_rcond``: a warning with the condition number), the mobility
and rank analysis of the assembled structure (a mechanism, i.e. a zero-energy mode, or
dependent rigid constraints, i.e. an over-constrained assembly: errors naming the limb, body
and joints, from :func:`pkm_ked.assembly.reduce`'s diagnosis) and the mass matrix (dof
without mass, whose frequencies would be infinite: an error naming the bodies). Each finding
is a :class:`Finding` with its severity, limb and joint (where one is to blame).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..errors import KinematicsError, SolverError
from ..tolerances import tolerances as _tol

__all__ = ["Finding", "check_robot", "massless_bodies"]


@dataclass(frozen=True)
class Finding:
    """``severity`` ``"error"`` (solve would refuse or be wrong) or ``"warning"``."""

    severity: str
    message: str
    limb: str | None = None
    joint: str | None = None

    def __str__(self) -> str:
        where = ""
        if self.limb:
            where = f"limb {self.limb!r}" + (f", joint {self.joint!r}" if self.joint else "") + ": "
        return f"{self.severity}: {where}{self.message}"


def massless_bodies(asm, elim=None, M_r=None) -> tuple[int, list[str]]:
    """(number of massless dof, keys of the bodies that carry them): the null space of the
    reduced mass matrix (dense, models up to a few thousand dof)."""
    from ..assembly.system import _body_shares, _char_length
    from ..solvers.modal import reduced_matrices

    if M_r is None:
        elim, _, M_r = reduced_matrices(asm)
    Md = M_r.toarray()
    if Md.shape[0] == 0:
        return 0, []
    w, V = np.linalg.eigh(Md)
    null = V[:, w <= 1e-12 * max(float(w[-1]), 1e-300)]
    if null.shape[1] == 0:
        return 0, []
    L = _char_length(asm)
    keys: list[str] = []
    for y in null.T:
        u = np.asarray(elim.Z @ y).ravel()
        shares = _body_shares(asm, u, L)
        keys += [k for k, v in shares.items() if v > 0.05 and k not in keys]
    return null.shape[1], keys


def _joints_of_body(robot, key: str) -> tuple[str | None, str | None]:
    """(limb, the joints at both ends of link ``key``)."""
    for limb in robot.limbs:
        for k, link in enumerate(limb.links):
            if link.key == key:
                return limb.name, f"{limb.joints[k].key}, {limb.joints[k + 1].key}"
    return None, None


def _blamed(robot, err: SolverError) -> tuple[str | None, str | None]:
    """(limb, joint) to name for a mechanism or over-constraint error: the first limb the
    diagnosis names and, of its joints listed as free (a mechanism) or as the implied rigid
    direction (over-constraint), a prismatic one first (an unactuated stroke is the usual
    cause), else the first."""
    text = str(err)
    m = re.search(r"of joint '([^']+)' is implied", text)
    if m:
        key = m.group(1)
        limb = next((l.name for l in robot.limbs for j in l.joints if j.key == key), None)
        return limb, key
    limbs = list(getattr(err, "limbs", ()))
    for name in limbs:
        limb = next(l for l in robot.limbs if l.name == name)
        free = [j for j in limb.joints if f"{j.key} free" in text]
        if free:
            pick = next((j for j in free if j.type == "P"), free[0])
            return name, pick.key
    return (limbs[0] if limbs else None), None


def check_robot(robot) -> list[Finding]:
    """The findings at the home pose (see the module doc), errors first."""
    from ..assembly import assemble, reduce
    from ..kinematics import singularity, solve_pose
    from ..kinematics.limits import joint_limit_violations

    out: list[Finding] = []
    try:
        pose = solve_pose(robot, check_limits=False)
    except KinematicsError as err:
        return [Finding("error", "the home pose cannot be solved: " + str(err), limb=err.limb)]
    for v in joint_limit_violations(robot, pose):
        out.append(Finding("error", "at the home pose " + v.describe(), limb=v.limb, joint=v.joint))
    s = singularity(robot, pose)
    for kind, rc, limb in (("forward (platform)", s.rcond_forward, None),
                           ("inverse (limb)", s.rcond_inverse, s.limb_inverse)):
        cond = math.inf if rc <= 0 else 1.0 / rc
        if rc < _tol.singular_rcond:
            out.append(Finding("error", f"the home pose is {'an' if kind[0] == 'i' else 'a'} {kind} singularity (condition number "
                               f"{cond:.3g}, rcond {rc:.3g} < {_tol.singular_rcond:.3g})",
                               limb=limb if kind.startswith("inverse") else None))
        elif rc < _tol.near_singular_rcond:
            out.append(Finding("warning", f"the home pose is near a {kind} singularity (condition "
                               f"number {cond:.3g}, rcond {rc:.3g} < {_tol.near_singular_rcond:.3g})",
                               limb=limb if kind.startswith("inverse") else None))
    try:
        asm = assemble(robot, pose)
        reduce(asm)
    except SolverError as err:
        limb, joint = _blamed(robot, err)
        out.append(Finding("error", str(err), limb=limb, joint=joint))
        return sorted(out, key=lambda f: f.severity != "error")
    n_massless, keys = massless_bodies(asm)
    if n_massless:
        for key in keys or ["?"]:
            limb, joints = _joints_of_body(robot, key)
            out.append(Finding("error", f"{n_massless} dof without mass (infinite natural "
                               f"frequencies: modes and sweep would refuse them): body "
                               f"{key!r} moves without inertia" + (f" between joints {joints}" if joints else ""),
                               limb=limb, joint=joints.split(", ")[0] if joints else None))
    return sorted(out, key=lambda f: f.severity != "error")
