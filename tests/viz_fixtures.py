"""Small robots and closed poses built by hand, for the export and render tests.

``toy_3prs()`` is a small 3-PRS (P carriage, R, tube leg, S closing at the platform);
``toy_mixed()`` has every joint type (R, P, U, S, fixed inside the chains; S, U and R closing
joints), every section shape and a payload. ``fixture_pose(robot, **coords)`` closes the loops
numerically (scipy least squares over all joint variables and the dependent platform
coordinates) and builds a :class:`pkm_ked.model.pose.Pose` by the conventions of
:mod:`pkm_ked.model.robot`; it stands in for the kinematics in tests that must not depend on it.
``fixture_field(robot, pose)`` is a made-up nodal displacement field (a static-result
look-alike) for the render tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from pkm_ked.elements import sections as sec
from pkm_ked.model.material import Material
from pkm_ked.model.robot import (ElasticLink, Joint, Limb, Origin, Payload, Platform, PoseCoordinate, PoseSpec,
                           RigidLink, Robot, SpringSet)
from pkm_ked.model.pose import JointState, LimbState, LinkState, Pose

STEEL = Material(E=210e9, nu=0.3, rho=7850.0)
RIGID = SpringSet(status=("rigid",) * 6, stiffness=[math.inf] * 6)
NVARS = {"P": 1, "R": 1, "U": 2, "S": 3, "fixed": 0}


def _joint(limb, name, type_, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=None, axis2=None, actuated=False, initial=()):
    return Joint(name=name, key=f"{limb}.{name}", type=type_, origin=Origin(xyz, rpy),
                 axis=None if axis is None else np.array(axis, float),
                 axis2=None if axis2 is None else np.array(axis2, float),
                 actuated=actuated, springs=RIGID, initial=tuple(initial))


def _elastic(limb, name, sections, y_axis=None):
    return ElasticLink(name=name, key=f"{limb}.{name}", material=STEEL, sections=tuple(sections),
                       y_axis=None if y_axis is None else np.array(y_axis, float))


def _Rz(a):
    return Rotation.from_euler("z", a).as_matrix()


def toy_3prs() -> Robot:
    """A 3-PRS: carriages on vertical guides at r_b = 0.3 m, legs l = 0.45 m (tube 40/32 mm, 6
    elements), platform r_p = 0.2 m; ZXZ pose with psi, theta, p_z independent."""
    limbs = []
    for i, beta in enumerate((0.0, 2 * math.pi / 3, 4 * math.pi / 3)):
        n = f"leg{i + 1}"
        joints = (
            _joint(n, "P", "P", xyz=(0.3, 0, 0), axis=(0, 0, 1), actuated=True, initial=(0.3,)),
            _joint(n, "R", "R", rpy=(0, 0, math.pi / 2), axis=(1, 0, 0), initial=(-0.22,)),
            _joint(n, "S", "S", xyz=(0, 0, 0.45)),
        )
        links = (RigidLink(name="carriage", key=f"{n}.carriage", mass=2.0, center_of_mass=[0, 0, 0.01],
                           inertia=np.diag([0.01, 0.01, 0.005])),
                 _elastic(n, "leg", [sec.tube(0.040, 0.032)] * 6))
        limbs.append(Limb(name=n, mount=Origin((0, 0, 0), (0, 0, beta)), joints=joints, links=links,
                          platform_origin=Origin(_Rz(beta) @ [0.2, 0, 0], (0, 0, beta)), frame_joint="R"))
    spec = PoseSpec(convention="ZXZ", position_names=("p_x", "p_y", "p_z"), angle_names=("psi", "theta", "phi"),
                    independent=(PoseCoordinate("psi", "angle", 0.0, 2 * math.pi, 0.0),
                                 PoseCoordinate("theta", "angle", 0.0, 0.6, 0.0),
                                 PoseCoordinate("p_z", "length", 0.6, 0.8, 0.7)))
    platform = Platform(mass=30.0, center_of_mass=[0, 0, -0.02], inertia=np.diag([0.3, 0.3, 0.6]))
    payloads = (Payload(name="spindle", mass=12.0, center_of_mass=[0, 0, -0.15],
                        inertia=np.diag([0.09, 0.09, 0.02])),)
    return Robot(name="toy 3-PRS", limbs=tuple(limbs), platform=platform, payloads=payloads,
                 gravity=np.array([0.0, 0.0, -9.81]), pose_spec=spec)


def _chain_end(mount: Origin, joints, q_list) -> np.ndarray:
    T = mount.T
    for j, q in zip(joints, q_list):
        T = T @ j.origin.T @ _motion(j, q)
    return T


def toy_mixed() -> Robot:
    """Three limbs closing with S, R and U joints; 3-DOF platform (y, a, b independent, XYZ; the
    best-conditioned choice at home).

    a: R (actuated, base z) - tube - U - hollow box - S;  b: P (actuated) - carriage - U -
    circle - R;  c: S (base) - rectangle - fixed - general section - U. The platform origins
    are chosen so that every chain closes at q = 0 with the platform at (0, 0, 0.6).
    """
    la = (_joint("a", "R0", "R", xyz=(0.35, 0, 0), axis=(0, 0, 1), actuated=True),
          _joint("a", "U1", "U", xyz=(0.0, 0.05, 0.3), rpy=(0.1, 0, 0), axis=(1, 0, 0), axis2=(0, 1, 0)),
          _joint("a", "S2", "S", xyz=(-0.12, 0.0, 0.3)))
    lb = (_joint("b", "P0", "P", xyz=(-0.2, 0.3, 0), axis=(0, 0, 1), actuated=True),
          _joint("b", "U1", "U", xyz=(0, 0, 0.05), rpy=(0, 0, 0.3), axis=(0, 1, 0), axis2=(1, 0, 0)),
          _joint("b", "R2", "R", xyz=(0.05, -0.1, 0.5), rpy=(0, 0.2, 0), axis=(1, 0, 0)))
    lc = (_joint("c", "S0", "S", xyz=(-0.2, -0.3, 0.0)),
          _joint("c", "F1", "fixed", xyz=(0.0, 0.1, 0.25), rpy=(0.0, 0.0, 0.5)),
          _joint("c", "U2", "U", xyz=(0.1, 0.0, 0.3), rpy=(0.2, 0.0, 0.0), axis=(0, 0, 1), axis2=(0, 1, 0)))
    links_a = (_elastic("a", "lower", [sec.tube(0.05, 0.04)] * 4),
               _elastic("a", "upper", [sec.hollow_rectangle(0.06, 0.04, 0.005)] * 3
                        + [sec.hollow_rectangle(0.05, 0.04, 0.004)] * 2))
    links_b = (RigidLink(name="slider", key="b.slider", mass=1.5, center_of_mass=[0, 0, 0.02],
                         inertia=np.diag([0.004, 0.004, 0.002])),
               _elastic("b", "rod", [sec.circle(0.03)] * 5, y_axis=(0, 0, 1)))
    links_c = (_elastic("c", "bar", [sec.rectangle(0.04, 0.02)] * 3),
               _elastic("c", "strut", [sec.general(A=4e-4, Iy=2e-8, Iz=3e-8, J=4e-8, envelope=("circle", 0.03))] * 4))
    spec = PoseSpec(convention="XYZ", position_names=("x", "y", "z"), angle_names=("a", "b", "c"),
                    independent=(PoseCoordinate("y", "length", -0.1, 0.1, 0.0),
                                 PoseCoordinate("a", "angle", -0.3, 0.3, 0.0),
                                 PoseCoordinate("b", "angle", -0.3, 0.3, 0.0)))
    T_home = np.eye(4)
    T_home[:3, 3] = [0, 0, 0.6]
    limbs = []
    for name, mount, joints, links in (("a", Origin(), la, links_a), ("b", Origin((0, 0, 0), (0, 0, 0.2)), lb, links_b),
                                       ("c", Origin(), lc, links_c)):
        T_end = _chain_end(mount, joints, [np.zeros(NVARS[j.type]) for j in joints])
        T_po = np.linalg.inv(T_home) @ T_end
        po = Origin(T_po[:3, 3], Rotation.from_matrix(T_po[:3, :3]).as_euler("xyz"))
        limbs.append(Limb(name=name, mount=mount, joints=joints, links=links, platform_origin=po))
    platform = Platform(mass=8.0, center_of_mass=[0.01, 0, 0], inertia=np.diag([0.05, 0.06, 0.08]),
                        reference_point=[0, 0, 0.0])
    payloads = (Payload(name="tool", mass=3.0, center_of_mass=[0, 0, -0.08], inertia=np.zeros((3, 3))),)
    return Robot(name="toy mixed", limbs=tuple(limbs), platform=platform, payloads=payloads,
                 gravity=np.array([0.0, 0.0, -9.81]), pose_spec=spec)


# --- kinematics stand-in -------------------------------------------------------------------

def _motion(joint: Joint, q) -> np.ndarray:
    """The joint's motion transform (4, 4), parent -> child frame."""
    T = np.eye(4)
    q = np.atleast_1d(np.asarray(q, float))
    if joint.type == "P":
        T[:3, 3] = joint.axis * q[0]
    elif joint.type == "R":
        T[:3, :3] = Rotation.from_rotvec(joint.axis * q[0]).as_matrix()
    elif joint.type == "U":
        T[:3, :3] = (Rotation.from_rotvec(joint.axis * q[0]) * Rotation.from_rotvec(joint.axis2 * q[1])).as_matrix()
    elif joint.type == "S":
        T[:3, :3] = Rotation.from_rotvec(q).as_matrix()
    return T


def platform_rotation(spec: PoseSpec, angles) -> np.ndarray:
    """R_base_platform from the three angles of the spec's convention."""
    a, b, c = angles
    if spec.convention == "ZXZ":
        return Rotation.from_euler("ZXZ", [a, b, c]).as_matrix()
    return Rotation.from_euler("xyz", [a, b, c]).as_matrix()


def _limb_frames(limb: Limb, qs):
    """Per joint: (T_base_parent, T_base_child)."""
    T = limb.mount.T
    out = []
    for j, q in zip(limb.joints, qs):
        Tp = T @ j.origin.T
        T = Tp @ _motion(j, q)
        out.append((Tp, T))
    return out


def _split(robot, x):
    qs, i = [], 0
    for limb in robot.limbs:
        ql = []
        for j in limb.joints:
            n = NVARS[j.type]
            ql.append(x[i:i + n])
            i += n
        qs.append(ql)
    return qs, i


def fixture_pose(robot: Robot, **coords) -> Pose:
    """Close the loops for the given independent coordinates (SI; missing ones at home)."""
    spec = robot.pose_spec
    given = {**spec.home(), **coords}
    names = spec.names
    free = [n for n in names if n not in given]
    x0 = []
    for limb in robot.limbs:
        for j in limb.joints:
            n = NVARS[j.type]
            x0 += list(j.initial) if len(j.initial) == n else [0.0] * n
    nj = len(x0)
    home_z = {"p_z": 0.7, "z": 0.6}
    x0 += [home_z.get(n, 0.0) for n in free]

    def platform(x):
        vals = dict(given)
        vals.update(zip(free, x[nj:]))
        p = np.array([vals[n] for n in spec.position_names])
        R = platform_rotation(spec, [vals[n] for n in spec.angle_names])
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        return T, vals

    def residual(x):
        qs, _ = _split(robot, x)
        T_p, _ = platform(x)
        res = []
        for limb, ql in zip(robot.limbs, qs):
            T_end = _limb_frames(limb, ql)[-1][1]
            T_att = T_p @ limb.platform_origin.T
            res += list(T_end[:3, 3] - T_att[:3, 3])
            res += list(Rotation.from_matrix(T_att[:3, :3].T @ T_end[:3, :3]).as_rotvec())
        return np.array(res)

    # continuation from home in small steps of the independent coordinates
    home = spec.home()
    target = dict(given)
    x = np.array(x0, float)
    for t in np.linspace(0.0, 1.0, 4):
        for n in target:
            given[n] = home.get(n, target[n]) + t * (target[n] - home.get(n, target[n]))
        x = least_squares(residual, x, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15).x
    sol = type("Sol", (), {"x": x})
    r = float(np.max(np.abs(residual(sol.x))))
    if r > 1e-10:
        raise RuntimeError(f"fixture pose did not close: residual {r:.3g}")
    qs, _ = _split(robot, sol.x)
    T_p, vals = platform(sol.x)
    limbs = []
    for limb, ql in zip(robot.limbs, qs):
        frames = _limb_frames(limb, ql)
        jstates = []
        for j, q, (Tp, Tc) in zip(limb.joints, ql, frames):
            R_spring = Tc[:3, :3] if j.spring_frames[0] == "child" else Tp[:3, :3]
            if j.type == "U":
                R_spring = Tp[:3, :3] @ Rotation.from_rotvec(j.axis * q[0]).as_matrix()
            jstates.append(JointState(key=j.key, type=j.type, p_base=Tc[:3, 3].copy(), R_base_parent=Tp[:3, :3].copy(),
                                      R_base_child=Tc[:3, :3].copy(), R_base_spring=R_spring, q=np.array(q, float)))
        lstates = []
        for k, link in enumerate(limb.links):
            Tc = frames[k][1]
            p0, p1 = Tc[:3, 3], jstates[k + 1].p_base
            R_link = Tc[:3, :3]
            if isinstance(link, ElasticLink):
                x = (p1 - p0) / np.linalg.norm(p1 - p0)
                if link.y_axis is not None:
                    hint = Tc[:3, :3] @ link.y_axis
                else:
                    hint = Tc[:3, 0] if abs(Tc[:3, 0] @ x) < 0.99 else Tc[:3, 1]
                y = hint - (hint @ x) * x
                y /= np.linalg.norm(y)
                R_link = np.column_stack([x, y, np.cross(x, y)])
            lstates.append(LinkState(key=link.key, p_base_start=p0.copy(), p_base_end=p1.copy(), R_base_link=R_link))
        limbs.append(LimbState(name=limb.name, joints=tuple(jstates), links=tuple(lstates), R_base_limb=np.eye(3)))
    return Pose(robot_name=robot.name, coords={n: float(vals[n]) for n in names},
                independent={n: float(given[n]) for n in given}, p_base_platform=T_p[:3, 3].copy(),
                R_base_platform=T_p[:3, :3].copy(),
                p_base_reference=T_p[:3, 3] + T_p[:3, :3] @ robot.platform.reference_point,
                limbs=tuple(limbs), closure_residual=r)


# --- a displacement field stand-in ---------------------------------------------------------

@dataclass(frozen=True)
class FakeNodes:
    """Node positions (n, 3) and displacements (n, 6: ux uy uz rx ry rz), base frame."""

    positions: np.ndarray
    displacements: np.ndarray


@dataclass(frozen=True)
class FakeResult:
    nodes: dict
    platform_displacement: np.ndarray


def fixture_field(robot: Robot, pose: Pose, amplitude: float = 1e-4) -> FakeResult:
    """A smooth made-up field: every beam node sags along gravity in proportion to its
    distance from the base, the platform translates and tilts slightly (m, rad)."""
    g = np.asarray(robot.gravity, float)
    g = g / np.linalg.norm(g) if np.any(g) else np.array([0, 0, -1.0])
    nodes = {}
    for limb, ls in zip(robot.limbs, pose.limbs):
        pts = []
        for link, st in zip(limb.links, ls.links):
            if isinstance(link, ElasticLink):
                n = link.n_elements
                for e in range(n + 1):
                    p = st.p_base_start + (st.p_base_end - st.p_base_start) * (e / n)
                    if not pts or np.linalg.norm(pts[-1] - p) > 1e-12:
                        pts.append(p)
        pts = np.array(pts).reshape(-1, 3)
        h = np.linalg.norm(pts - ls.joints[0].p_base, axis=1)
        d = np.zeros((len(pts), 6))
        d[:, :3] = amplitude * (h / max(h.max(), 1e-9))[:, None] * g
        d[:, 3:] = amplitude * 0.5 * np.cross([0, 0, 1.0], g) if np.linalg.norm(np.cross([0, 0, 1.0], g)) else 0.0
        nodes[limb.name] = FakeNodes(positions=pts, displacements=d)
    u = np.zeros(6)
    u[:3] = amplitude * g
    u[3:] = [amplitude, -amplitude, 0.0]
    return FakeResult(nodes=nodes, platform_displacement=u)
