"""The paper's 3-PRS built by hand: a Robot and its Pose without the loader or kinematics.

Geometry (Sprint Z3 paper): r_p = 0.25 m, r_b = 0.35 m, l = 0.55 m, limb i at
beta_i = 2 pi (i - 1) / 3, guideways along z; S at B_i = p + R b_i, R at C_i on the
guideway, R axis tangential (u), w along the limb from C to B, v = w x u. R springs
280/330/330 N/um (u, v, w), 20 MN m/rad about v and w, free about u; S springs
23/23/623 N/um in the limb frame, rotations free; P locked (rigid); massless carriage.
Limb body: hollow rectangle 80 x 120 x 10 mm, steel, 10 elements (element y along u).

The pose: ZXZ angles (psi, theta, phi); p_x, p_y, phi solved so that every B_i lies in its
limb's radial plane (the R axis is normal to it); carriage height below B_i ("lower"
branch, the carriage between the base plane and the platform) or above it ("upper").
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import fsolve

from pkm_ked.elements import sections
from pkm_ked.model.material import Material
from pkm_ked.model.robot import (ElasticLink, Joint, Limb, Origin, Platform, PoseCoordinate, PoseSpec,
                           RigidLink, Robot, SpringSet)
from pkm_ked.model.pose import JointState, LimbState, LinkState, Pose

R_P, R_B, L_LIMB = 0.25, 0.35, 0.55
N_UM = 1e6  # N/um in N/m


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def zxz(psi, theta, phi):
    return _rz(psi) @ _rx(theta) @ _rz(phi)


def betas():
    return [2.0 * np.pi * i / 3.0 for i in range(3)]


def robot_3prs(*, n_elements: int = 10, element: str = "euler-bernoulli",
               gravity=(0.0, 0.0, -9.81), platform_mass: float = 178.65,
               platform_com=(0.0, 0.0, 0.0), stiffness_scale=None, E_scale: float = 1.0) -> Robot:
    """The hand-built 3-PRS. ``stiffness_scale``: optional dict joint name -> factor."""
    steel = Material(E=206e9 * E_scale, nu=0.3, rho=7850.0)
    sec = sections.hollow_rectangle(0.080, 0.120, 0.010)
    scale = stiffness_scale or {}
    limbs = []
    for i, b in enumerate(betas()):
        name = f"limb{i + 1}"
        sP = SpringSet(status=("rigid",) * 6, stiffness=[np.inf] * 6)
        kR = scale.get("R", 1.0)
        sR = SpringSet(status=("spring", "spring", "spring", "free", "spring", "spring"),
                       stiffness=np.array([280 * N_UM, 330 * N_UM, 330 * N_UM, 0.0, 20e6, 20e6]) * kR)
        kS = scale.get("S", 1.0)
        sS = SpringSet(status=("spring", "spring", "spring", "free", "free", "free"),
                       stiffness=np.array([23 * N_UM, 23 * N_UM, 623 * N_UM, 0.0, 0.0, 0.0]) * kS)
        jP = Joint(name="P", key=f"{name}.P", type="P", origin=Origin(xyz=[R_B, 0, 0]),
                   axis=np.array([0.0, 0.0, 1.0]), axis2=None, actuated=True, springs=sP,
                   initial=(0.334,))
        jR = Joint(name="R", key=f"{name}.R", type="R", origin=Origin(rpy=[0, 0, np.pi / 2]),
                   axis=np.array([1.0, 0.0, 0.0]), axis2=None, actuated=False, springs=sR)
        jS = Joint(name="S", key=f"{name}.S", type="S", origin=Origin(xyz=[0, 0, L_LIMB]),
                   axis=None, axis2=None, actuated=False, springs=sS, spring_frame="parent")
        carriage = RigidLink(name="carriage", key=f"{name}.carriage", mass=0.0)
        body = ElasticLink(name="body", key=f"{name}.body", material=steel,
                           sections=(sec,) * n_elements, element=element)
        limbs.append(Limb(name=name, mount=Origin(rpy=[0, 0, b]), joints=(jP, jR, jS),
                          links=(carriage, body), platform_origin=Origin(xyz=[R_P * np.cos(b), R_P * np.sin(b), 0]),
                          frame_joint="R"))
    spec = PoseSpec(convention="ZXZ", position_names=("p_x", "p_y", "p_z"),
                    angle_names=("psi", "theta", "phi"),
                    independent=(PoseCoordinate("psi", "angle", 0.0, 2 * np.pi, 0.0),
                                 PoseCoordinate("theta", "angle", 0.0, np.radians(40), 0.0),
                                 PoseCoordinate("p_z", "length", 0.775, 0.975, 0.875)))
    platform = Platform(mass=platform_mass, center_of_mass=np.asarray(platform_com, float),
                        inertia=np.diag([1.2, 1.2, 2.0]))
    return Robot(name="hand 3-PRS", limbs=tuple(limbs), platform=platform, payloads=(),
                 gravity=np.asarray(gravity, float), pose_spec=spec)


def pose_3prs(robot: Robot, *, psi=0.0, theta=0.0, p_z=0.875, branch="lower") -> Pose:
    """Closed-form-plus-Newton pose of the hand-built 3-PRS (see module doc)."""
    bs = betas()
    b_plat = [R_P * np.array([np.cos(b), np.sin(b), 0.0]) for b in bs]
    t_dir = [np.array([-np.sin(b), np.cos(b), 0.0]) for b in bs]
    e_dir = [np.array([np.cos(b), np.sin(b), 0.0]) for b in bs]

    def residual(x):
        px, py, phi = x
        R = zxz(psi, theta, phi)
        p = np.array([px, py, p_z])
        return [float((p + R @ b_plat[i]) @ t_dir[i]) for i in range(3)]

    sol, info, ier, msg = fsolve(residual, [0.0, 0.0, -psi], full_output=True, xtol=1e-15)
    if ier != 1 and max(abs(np.array(residual(sol)))) > 1e-13:
        raise RuntimeError(msg)
    px, py, phi = sol
    R_bp = zxz(psi, theta, phi)
    p_bp = np.array([px, py, p_z])
    limbs = []
    for i, limb in enumerate(robot.limbs):
        B = p_bp + R_bp @ b_plat[i]
        rho = B @ e_dir[i]
        h = np.sqrt(L_LIMB**2 - (rho - R_B) ** 2)
        zc = B[2] - h if branch == "lower" else B[2] + h
        A = R_B * e_dir[i]
        Cpt = A + np.array([0.0, 0.0, zc])
        u = t_dir[i]
        w = (B - Cpt) / np.linalg.norm(B - Cpt)
        v = np.cross(w, u)
        R_limb = np.column_stack([u, v, w])
        R_mount = _rz(bs[i])
        R_rframe0 = R_mount @ _rz(np.pi / 2)  # R joint frame before its rotation: x = u
        jP = JointState(key=limb.joints[0].key, type="P", p_base=A + np.array([0, 0, zc]),
                        R_base_parent=R_mount, R_base_child=R_mount, R_base_spring=R_mount,
                        q=np.array([zc]))
        jR = JointState(key=limb.joints[1].key, type="R", p_base=Cpt, R_base_parent=R_rframe0,
                        R_base_child=R_limb, R_base_spring=R_limb, q=np.array([0.0]))
        jS = JointState(key=limb.joints[2].key, type="S", p_base=B, R_base_parent=R_limb,
                        R_base_child=R_bp, R_base_spring=R_limb, q=np.zeros(3))
        l_car = LinkState(key=limb.links[0].key, p_base_start=jP.p_base, p_base_end=Cpt,
                          R_base_link=R_mount)
        l_body = LinkState(key=limb.links[1].key, p_base_start=Cpt, p_base_end=B,
                           R_base_link=np.column_stack([w, u, v]))
        limbs.append(LimbState(name=limb.name, joints=(jP, jR, jS), links=(l_car, l_body),
                               R_base_limb=R_limb))
    coords = dict(p_x=px, p_y=py, p_z=p_z, psi=psi, theta=theta, phi=phi)
    return Pose(robot_name=robot.name, coords=coords, independent=dict(psi=psi, theta=theta, p_z=p_z),
                p_base_platform=p_bp, R_base_platform=R_bp, p_base_reference=p_bp.copy(),
                limbs=tuple(limbs), branch=branch)
