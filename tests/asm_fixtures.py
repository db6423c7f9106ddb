"""Hand-built robots and poses for the assembly and static-solver tests.

The 3-PRS is the Sprint Z3 of papers/sprint_z3_3PRS_elastodynamics.txt: r_p = 0.25 m,
r_b = 0.35 m, l = 0.55 m (Table 1), beta_i = 2 pi (i - 1) / 3, guideways along base z
(Eq. (3)); ZXZ angles (Eq. (1)) with the parasitic motion of Eq. (4):
p_x = r_p (1 - cos theta) cos(2 psi) / 2, p_y = -r_p (1 - cos theta) sin(2 psi) / 2,
phi = -psi. B_i = p + R_0 b_i; C_i = (r_b cos b_i, r_b sin b_i, z_i) below B_i with
|C_i B_i| = l. Limb frame: u tangential (the R axis), w from C to B, v = w x u. Springs of
Table 1: R 280/330/330 N/um along u/v/w, 20 MN m/rad about v and w, free about u; S 23/23/623
N/um along u/v/w, free rotations; P locked (rigid). The limb section and material are not
in the paper (validation_notes item 6): an assumed steel box.

Built from the model dataclasses and a closed-form pose, with no loader or kinematics code,
so the tests of the assembly do not depend on them.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pkm_ked.elements import sections
from pkm_ked.model.material import Material
from pkm_ked.model.robot import (ElasticLink, Joint, Limb, Origin, Platform, Payload, PoseCoordinate,
                           PoseSpec, RigidLink, Robot, SpringSet)
from pkm_ked.model.pose import JointState, LimbState, LinkState, Pose

R_P, R_B, L_LIMB = 0.25, 0.35, 0.55
N_PER_UM = 1e6
BETAS = tuple(2.0 * np.pi * i / 3.0 for i in range(3))

#: Table 1 springs, (status, stiffness) per direction tx ty tz rx ry rz
R_SPRINGS = (("spring", "spring", "spring", "free", "spring", "spring"),
             (280 * N_PER_UM, 330 * N_PER_UM, 330 * N_PER_UM, 0.0, 20e6, 20e6))
S_SPRINGS = (("spring", "spring", "spring", "free", "free", "free"),
             (23 * N_PER_UM, 23 * N_PER_UM, 623 * N_PER_UM, 0.0, 0.0, 0.0))
P_SPRINGS = (("rigid",) * 6, (np.inf,) * 6)

STEEL = Material(E=210e9, nu=0.3, rho=7850.0)
BOX = sections.hollow_rectangle(0.100, 0.080, 0.010)


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def zxz(psi, theta, phi):
    """R_0 of Eq. (1)."""
    return rz(psi) @ rx(theta) @ rz(phi)


def springs(spec, scale=1.0, override=None):
    status, k = list(spec[0]), np.array(spec[1], dtype=float)
    for d, (st, val) in (override or {}).items():
        i = ("tx", "ty", "tz", "rx", "ry", "rz").index(d)
        status[i], k[i] = st, val
    k = np.where(np.array(status) == "spring", k * scale, np.where(np.array(status) == "rigid", np.inf, 0.0))
    return SpringSet(status=tuple(status), stiffness=k)


def robot_3prs(*, n_elements=4, element="euler-bernoulli", section=BOX, material=STEEL,
               gravity=(9.81, 0.0, 0.0), platform_mass=178.65, platform_com=(0.0, 0.0, 0.0),
               platform_inertia=(2.7914, 2.7914, 5.5828), self_weight=True, carriage_mass=0.0,
               k_scale_R=1.0, k_scale_S=1.0, R_override=None, S_override=None, P_override=None,
               payloads=(), sections_per_element=None, reference_point=(0.0, 0.0, 0.0)) -> Robot:
    """The 3-PRS (module docstring). ``*_override``: {direction: (status, stiffness)} per
    joint type, e.g. ``R_override={"rz": ("free", 0.0)}``; ``sections_per_element``: a list
    of sections (stepped / tapered body) instead of ``n_elements`` copies of ``section``."""
    limbs = []
    secs = tuple(sections_per_element) if sections_per_element is not None else (section,) * n_elements
    for i, b in enumerate(BETAS):
        name = f"limb{i + 1}"
        jP = Joint(name="P", key=f"{name}.P", type="P", origin=Origin(xyz=[R_B, 0, 0]),
                   axis=np.array([0.0, 0.0, 1.0]), axis2=None, actuated=True,
                   springs=springs(P_SPRINGS, override=P_override), initial=(0.334,))
        jR = Joint(name="R", key=f"{name}.R", type="R", origin=Origin(rpy=[0, 0, np.pi / 2]),
                   axis=np.array([1.0, 0.0, 0.0]), axis2=None, actuated=False,
                   springs=springs(R_SPRINGS, k_scale_R, R_override), initial=(-0.183,))
        jS = Joint(name="S", key=f"{name}.S", type="S", origin=Origin(xyz=[0, 0, L_LIMB]),
                   axis=None, axis2=None, actuated=False,
                   springs=springs(S_SPRINGS, k_scale_S, S_override), spring_frame="parent")
        carriage = RigidLink(name="carriage", key=f"{name}.carriage", mass=carriage_mass,
                             center_of_mass=[0.02, 0.0, -0.03],
                             inertia=np.diag([0.01, 0.02, 0.015]) if carriage_mass else np.zeros((3, 3)))
        # self_weight=False: the limb bodies are massless (their mass lumped elsewhere)
        mat = material if self_weight else dataclasses.replace(material, rho=0.0)
        body = ElasticLink(name="body", key=f"{name}.body", material=mat, sections=secs,
                           element=element)
        limbs.append(Limb(name=name, mount=Origin(rpy=[0, 0, b]), joints=(jP, jR, jS),
                          links=(carriage, body), platform_origin=Origin(xyz=[R_P, 0, 0], rpy=[0, 0, b]),
                          frame_joint="R"))
    spec = PoseSpec(convention="ZXZ", position_names=("p_x", "p_y", "p_z"),
                    angle_names=("psi", "theta", "phi"),
                    independent=(PoseCoordinate("psi", "angle", 0.0, 2 * np.pi, 0.0),
                                 PoseCoordinate("theta", "angle", 0.0, np.radians(40), 0.0),
                                 PoseCoordinate("p_z", "length", 0.775, 0.975, 0.875)))
    platform = Platform(mass=platform_mass, center_of_mass=np.asarray(platform_com, float),
                        inertia=np.diag(platform_inertia), reference_point=np.asarray(reference_point, float))
    return Robot(name="fixture 3-PRS", limbs=tuple(limbs), platform=platform,
                 payloads=tuple(payloads), gravity=np.asarray(gravity, float), pose_spec=spec)


def pose_3prs(robot: Robot, psi=0.0, theta=0.0, p_z=0.875) -> Pose:
    """Closed-form pose: Eq. (4) parasitic motion, lower branch (carriage below B_i)."""
    px = 0.5 * R_P * (1 - np.cos(theta)) * np.cos(2 * psi)
    py = -0.5 * R_P * (1 - np.cos(theta)) * np.sin(2 * psi)
    phi = -psi
    R0 = zxz(psi, theta, phi)
    p = np.array([px, py, p_z])
    ref = p + R0 @ np.asarray(robot.platform.reference_point, float)
    limbs = []
    closure = 0.0
    for i, (b, limb) in enumerate(zip(BETAS, robot.limbs)):
        e = np.array([np.cos(b), np.sin(b), 0.0])
        u = np.array([-np.sin(b), np.cos(b), 0.0])
        B = p + R0 @ (R_P * e)
        closure = max(closure, abs(float(B @ u)))  # B_i in the limb's radial plane
        rho = float(B @ e)
        zc = B[2] - np.sqrt(L_LIMB**2 - (rho - R_B) ** 2)
        C = np.array([R_B * np.cos(b), R_B * np.sin(b), zc])
        w = (B - C) / np.linalg.norm(B - C)
        v = np.cross(w, u)
        R_limb = np.column_stack([u, v, w])
        R_mount = rz(b)
        R_r0 = R_mount @ rz(np.pi / 2)
        q_r = float(np.arctan2(-(w @ (R_r0[:, 1])), w @ R_r0[:, 2]))
        R_plat_att = R0 @ rz(b)
        jP = JointState(key=limb.joints[0].key, type="P", p_base=C.copy(), R_base_parent=R_mount,
                        R_base_child=R_mount, R_base_spring=R_mount, q=np.array([zc]))
        jR = JointState(key=limb.joints[1].key, type="R", p_base=C.copy(), R_base_parent=R_r0,
                        R_base_child=R_limb, R_base_spring=R_limb, q=np.array([q_r]))
        jS = JointState(key=limb.joints[2].key, type="S", p_base=B.copy(), R_base_parent=R_limb,
                        R_base_child=R_plat_att, R_base_spring=R_limb, q=np.zeros(3))
        lc = LinkState(key=limb.links[0].key, p_base_start=C.copy(), p_base_end=C.copy(), R_base_link=R_mount)
        lb = LinkState(key=limb.links[1].key, p_base_start=C.copy(), p_base_end=B.copy(),
                       R_base_link=np.column_stack([w, u, v]))
        limbs.append(LimbState(name=limb.name, joints=(jP, jR, jS), links=(lc, lb), R_base_limb=R_limb))
    return Pose(robot_name=robot.name, coords=dict(p_x=px, p_y=py, p_z=p_z, psi=psi, theta=theta, phi=phi),
                independent=dict(psi=psi, theta=theta, p_z=p_z), p_base_platform=p, R_base_platform=R0,
                p_base_reference=ref, limbs=tuple(limbs), closure_residual=closure, branch="lower")


def random_poses(rng, n):
    """n reachable (psi, theta, p_z) within the file's ranges (theta <= 40 deg)."""
    return [(float(rng.uniform(0, 2 * np.pi)), float(rng.uniform(0, np.radians(40))),
             float(rng.uniform(0.775, 0.975))) for _ in range(n)]


def rigid_statics_3prs(pose: Pose, applied_wrench) -> np.ndarray:
    """The statically determinate S reactions of the rigid 3-PRS (validation_notes item 1).

    Each limb transmits at S_i a force f_u u_i + f_w w_i on the platform (its v component is
    zero: the free R axis carries no moment, massless limb). The six unknowns solve the
    platform's six equilibrium equations about the reference point:
    applied + sum_i [f_i; (B_i - ref) x f_i] = 0. Returns (3, 3): the force on the platform
    at each S, base frame."""
    ref = np.asarray(pose.p_base_reference, float)
    A = np.zeros((6, 6))
    for i, ls in enumerate(pose.limbs):
        B = ls.joints[-1].p_base
        for k, d in enumerate((ls.R_base_limb[:, 0], ls.R_base_limb[:, 2])):
            A[:3, 2 * i + k] = d
            A[3:, 2 * i + k] = np.cross(B - ref, d)
    x = np.linalg.solve(A, -np.asarray(applied_wrench, float))
    return np.array([x[2 * i] * ls.R_base_limb[:, 0] + x[2 * i + 1] * ls.R_base_limb[:, 2]
                     for i, ls in enumerate(pose.limbs)])


__all__ = ["robot_3prs", "pose_3prs", "random_poses", "rigid_statics_3prs", "zxz", "Payload",
           "STEEL", "BOX", "R_P", "R_B", "L_LIMB"]
