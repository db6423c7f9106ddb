"""Test robots for the kinematics tests, built directly from the :mod:`pkm_ked.model.robot`
dataclasses (independent of the robot-file loader).

* :func:`sprint_z3` — the 3-PRS of the Sprint Z3 paper (Section 2: r_p = 0.25, r_b = 0.35,
  l = 0.55 m, beta_i = 2 pi (i-1)/3, guideways along z, ZXZ angles, independent psi, theta,
  p_z; home p_z = 0.875 m).
* :func:`rps3` — a 3-RPS (revolute at the base, tangential axis; actuated leg; S at the
  platform): the same R-plane constraints as the 3-PRS, so Eq. (4) holds for it too.
* :func:`prs3_horizontal` — a 3-PRS with radial horizontal guideways and fixed-length legs:
  p_z > l is out of reach.
* :func:`hexapod` — a 6-UPS Stewart platform, all six XYZ coordinates independent.
* :func:`ups3_up` — a 3UPS/UP like the polishing robot's parallel module: UPS limbs with a
  composite spherical joint (U P R U-closing) and a passive UP leg fixed to the platform.
"""

from __future__ import annotations

import math

import numpy as np

from pkm_ked.elements.sections import circle
from pkm_ked.model.material import Material
from pkm_ked.model.robot import (DIRECTIONS, ElasticLink, Joint, Limb, Origin, Platform, PoseCoordinate,
                           PoseSpec, RigidLink, Robot, SpringSet)

STEEL = Material(E=206e9, nu=0.3, rho=7850.0)
SECTION = circle(0.05)

# Sprint Z3 geometry (paper Section 2)
R_P, R_B, L_BODY = 0.25, 0.35, 0.55
PZ_HOME = 0.875


def springs(type_: str, actuated: bool) -> SpringSet:
    """All directions rigid except the joint's rotational freedoms (kinematics ignores them)."""
    free = {"S": {"rx", "ry", "rz"}}.get(type_, set())
    status = tuple("free" if d in free else "rigid" for d in DIRECTIONS)
    stiff = [0.0 if s == "free" else math.inf for s in status]
    return SpringSet(status=status, stiffness=stiff)


def joint(limb: str, name: str, type_: str, *, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=None, axis2=None,
          actuated=False, initial=(), spring_frame=None) -> Joint:
    return Joint(name=name, key=f"{limb}.{name}", type=type_, origin=Origin(xyz=xyz, rpy=rpy),
                 axis=None if axis is None else np.array(axis, float),
                 axis2=None if axis2 is None else np.array(axis2, float), actuated=actuated,
                 springs=springs(type_, actuated), spring_frame=spring_frame,
                 initial=tuple(float(v) for v in initial))


def elastic(limb: str, name: str, n: int = 4, y_axis=None) -> ElasticLink:
    return ElasticLink(name=name, key=f"{limb}.{name}", material=STEEL, sections=(SECTION,) * n,
                       y_axis=None if y_axis is None else np.array(y_axis, float))


def rigid(limb: str, name: str, mass: float = 0.0) -> RigidLink:
    return RigidLink(name=name, key=f"{limb}.{name}", mass=mass)


def platform() -> Platform:
    return Platform(mass=100.0, center_of_mass=np.zeros(3), inertia=np.eye(3))


def zxz_spec(pz_range=(0.775, 0.975), pz_home=PZ_HOME, theta_max=math.radians(40)) -> PoseSpec:
    return PoseSpec(
        convention="ZXZ", position_names=("p_x", "p_y", "p_z"), angle_names=("psi", "theta", "phi"),
        independent=(PoseCoordinate("psi", "angle", 0.0, 2 * math.pi, 0.0),
                     PoseCoordinate("theta", "angle", 0.0, theta_max, 0.0),
                     PoseCoordinate("p_z", "length", pz_range[0], pz_range[1], pz_home)))


def beta(i: int, n: int = 3) -> float:
    return 2 * math.pi * i / n


def _rz(xy: tuple[float, float, float], angle: float) -> tuple[float, float, float]:
    c, s = math.cos(angle), math.sin(angle)
    return (c * xy[0] - s * xy[1], s * xy[0] + c * xy[1], xy[2])


def sprint_z3(branch: str = "below", r_p=R_P, r_b=R_B, l=L_BODY) -> Robot:
    """The Sprint Z3 3-PRS. ``branch``: "below" (carriage between the base plane and the
    platform, d < p_z; Joint.initial d = 0.334 m) or "above" (beyond it, d = 1.416 m), or
    None (no Joint.initial: the solver's default branch)."""
    init = {"below": (0.334,), "above": (1.416,), None: ()}[branch]
    limbs = []
    for i in range(3):
        name, b = f"limb{i + 1}", beta(i)
        joints = (joint(name, "P", "P", xyz=(r_b, 0, 0), axis=(0, 0, 1), actuated=True, initial=init),
                  joint(name, "R", "R", rpy=(0, 0, math.pi / 2), axis=(1, 0, 0)),
                  joint(name, "S", "S", xyz=(0, 0, l), spring_frame="parent"))
        links = (rigid(name, "carriage", 10.0), elastic(name, "body"))
        limbs.append(Limb(name=name, mount=Origin(rpy=(0, 0, b)), joints=joints, links=links,
                          platform_origin=Origin(xyz=_rz((r_p, 0, 0), b), rpy=(0, 0, b)),
                          frame_joint="R"))
    return Robot(name="Sprint Z3 3-PRS (test)", limbs=tuple(limbs), platform=platform(), payloads=(),
                 gravity=np.array([0, 0, -9.81]), pose_spec=zxz_spec(), branch=str(branch))


def rps3(r_p=0.2, r_b=0.3, l_lower=0.3, l_upper=0.35) -> Robot:
    """A 3-RPS: R at the base (tangential axis), actuated P along the leg, S at the platform.
    The leg is R -> (P centre at l_lower + q) -> S at l_upper beyond it."""
    limbs = []
    for i in range(3):
        name, b = f"leg{i + 1}", beta(i)
        joints = (joint(name, "R", "R", xyz=(r_b, 0, 0), rpy=(0, 0, math.pi / 2), axis=(1, 0, 0),
                        initial=(-0.15,)),
                  joint(name, "P", "P", xyz=(0, 0, l_lower), axis=(0, 0, 1), actuated=True, initial=(0.1,)),
                  joint(name, "S", "S", xyz=(0, 0, l_upper)))
        links = (elastic(name, "cylinder"), elastic(name, "rod"))
        limbs.append(Limb(name=name, mount=Origin(rpy=(0, 0, b)), joints=joints, links=links,
                          platform_origin=Origin(xyz=_rz((r_p, 0, 0), b), rpy=(0, 0, b))))
    return Robot(name="3-RPS (test)", limbs=tuple(limbs), platform=platform(), payloads=(),
                 gravity=np.array([0, 0, -9.81]),
                 pose_spec=zxz_spec(pz_range=(0.6, 0.9), pz_home=0.75, theta_max=math.radians(30)))


def prs3_horizontal(r_p=0.2, r_b=0.45, l=0.55, pz_home=0.4) -> Robot:
    """A 3-PRS with radial horizontal guideways (P along the mount x) and legs of length l;
    Joint.initial picks the carriage outside the platform radius."""
    d0 = r_p - r_b + math.sqrt(l * l - pz_home * pz_home)
    limbs = []
    for i in range(3):
        name, b = f"limb{i + 1}", beta(i)
        joints = (joint(name, "P", "P", xyz=(r_b, 0, 0), axis=(1, 0, 0), actuated=True, initial=(d0,)),
                  joint(name, "R", "R", rpy=(0, 0, math.pi / 2), axis=(1, 0, 0)),
                  joint(name, "S", "S", xyz=(0, 0, l)))
        links = (rigid(name, "carriage", 5.0), elastic(name, "body"))
        limbs.append(Limb(name=name, mount=Origin(rpy=(0, 0, b)), joints=joints, links=links,
                          platform_origin=Origin(xyz=_rz((r_p, 0, 0), b), rpy=(0, 0, b))))
    return Robot(name="3-PRS horizontal guideways (test)", limbs=tuple(limbs), platform=platform(),
                 payloads=(), gravity=np.array([0, 0, -9.81]),
                 pose_spec=zxz_spec(pz_range=(0.1, 0.54), pz_home=pz_home, theta_max=math.radians(30)))


def hexapod(r_b=0.5, r_p=0.3, l_cyl=0.4, l_rod=0.3, pz_home=0.8) -> Robot:
    """A 6-UPS Stewart platform: base U joints at r_b, angles 120 k +/- 10 deg; platform S
    joints at r_p, angles 60 + 120 k -/+ 50 deg (hence 120 k +/- 10 + ... pairing); legs
    U -> P centre (l_cyl + q) -> S (l_rod beyond). XYZ angles; all six independent."""
    base = [120 * k + s for k in range(3) for s in (-10, 10)]
    plat = [120 * k + s for k in range(3) for s in (-50, 50)]
    limbs = []
    for i in range(6):
        name = f"leg{i + 1}"
        a = math.radians(base[i])
        joints = (joint(name, "U", "U", xyz=(r_b, 0, 0), axis=(1, 0, 0), axis2=(0, 1, 0)),
                  joint(name, "P", "P", xyz=(0, 0, l_cyl), axis=(0, 0, 1), actuated=True),
                  joint(name, "S", "S", xyz=(0, 0, l_rod)))
        links = (elastic(name, "cylinder"), elastic(name, "rod"))
        pa = math.radians(plat[i])
        limbs.append(Limb(name=name, mount=Origin(rpy=(0, 0, a)), joints=joints, links=links,
                          platform_origin=Origin(xyz=(r_p * math.cos(pa), r_p * math.sin(pa), 0))))
    lim, ang = 0.3, math.radians(25)
    coords = (PoseCoordinate("x", "length", -lim, lim, 0.0),
              PoseCoordinate("y", "length", -lim, lim, 0.0),
              PoseCoordinate("z", "length", pz_home - lim, pz_home + lim, pz_home),
              PoseCoordinate("rx", "angle", -ang, ang, 0.0),
              PoseCoordinate("ry", "angle", -ang, ang, 0.0),
              PoseCoordinate("rz", "angle", -ang, ang, 0.0))
    spec = PoseSpec(convention="XYZ", position_names=("x", "y", "z"), angle_names=("rx", "ry", "rz"),
                    independent=coords)
    return Robot(name="6-UPS hexapod (test)", limbs=tuple(limbs), platform=platform(), payloads=(),
                 gravity=np.array([0, 0, -9.81]), pose_spec=spec)


def ups3_up(r_b=0.3, r_p=0.15, l_bc=0.3, l_cd=0.2, offset=0.05, l_up=0.5, pz_home=0.6) -> Robot:
    """A 3UPS/UP module like the polishing robot's (paper Section 2): three UPS limbs
    B_i (U, axes x then y) -> C_i (P, actuated, along the leg) -> D_i (R about the leg) -> A_i
    (Hooke joint closing on the platform, ``offset`` beyond D_i along the R axis), and a
    passive UP leg from the base centre B (U) with a P along it, fixed to the platform at A.
    XYZ angles (a, b, c); independent a, b and z; x, y and c follow from the UP leg."""
    limbs = []
    for i in range(3):
        name, b = f"ups{i + 1}", beta(i)
        joints = (joint(name, "U", "U", xyz=(r_b, 0, 0), axis=(1, 0, 0), axis2=(0, 1, 0)),
                  joint(name, "P", "P", xyz=(0, 0, l_bc), axis=(0, 0, 1), actuated=True),
                  joint(name, "S_R", "R", xyz=(0, 0, l_cd), axis=(0, 0, 1)),
                  joint(name, "S", "U", xyz=(0, 0, offset), axis=(1, 0, 0), axis2=(0, 1, 0)))
        links = (elastic(name, "BC"), elastic(name, "CD"), elastic(name, "DA", 2))
        limbs.append(Limb(name=name, mount=Origin(rpy=(0, 0, b)), joints=joints, links=links,
                          platform_origin=Origin(xyz=_rz((r_p, 0, 0), b), rpy=(0, 0, b))))
    up = (joint("up", "U", "U", axis=(1, 0, 0), axis2=(0, 1, 0)),
          joint("up", "P", "P", xyz=(0, 0, l_up), axis=(0, 0, 1)),
          joint("up", "A", "fixed"))
    limbs.append(Limb(name="up", mount=Origin(), joints=up, links=(elastic("up", "BA"), rigid("up", "slider")),
                      platform_origin=Origin()))
    ang = math.radians(20)
    spec = PoseSpec(convention="XYZ", position_names=("x", "y", "z"), angle_names=("a", "b", "c"),
                    independent=(PoseCoordinate("a", "angle", -ang, ang, 0.0),
                                 PoseCoordinate("b", "angle", -ang, ang, 0.0),
                                 PoseCoordinate("z", "length", pz_home - 0.1, pz_home + 0.1, pz_home)))
    return Robot(name="3UPS/UP (test)", limbs=tuple(limbs), platform=platform(), payloads=(),
                 gravity=np.array([0, 0, -9.81]), pose_spec=spec)


def rrs3(r_b=0.4, r_p=0.2, l1=0.4, l2=0.5, pz_home=0.6) -> Robot:
    """A 3-RRS (no closed form: the numeric solver alone): actuated R at the base with a
    tangential axis, a passive R elbow parallel to it, S at the platform. Joint.initial picks
    the elbow-out branch."""
    limbs = []
    for i in range(3):
        name, b = f"arm{i + 1}", beta(i)
        joints = (joint(name, "R1", "R", xyz=(r_b, 0, 0), rpy=(0, 0, math.pi / 2), axis=(1, 0, 0),
                        actuated=True, initial=(0.5,)),
                  joint(name, "R2", "R", xyz=(0, 0, l1), axis=(1, 0, 0), initial=(-1.0,)),
                  joint(name, "S", "S", xyz=(0, 0, l2)))
        links = (elastic(name, "upper"), elastic(name, "lower"))
        limbs.append(Limb(name=name, mount=Origin(rpy=(0, 0, b)), joints=joints, links=links,
                          platform_origin=Origin(xyz=_rz((r_p, 0, 0), b), rpy=(0, 0, b))))
    return Robot(name="3-RRS (test)", limbs=tuple(limbs), platform=platform(), payloads=(),
                 gravity=np.array([0, 0, -9.81]),
                 pose_spec=zxz_spec(pz_range=(0.5, 0.7), pz_home=pz_home, theta_max=math.radians(20)))
