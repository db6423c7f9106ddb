"""The KED model with clearance bearings: Craig-Bampton coordinates at one pose.

Every joint that carries at least one bearing with clearance (:func:`bearing_names`) loses
its rigid relative *translation*: the child may move by d (3,, base frame) relative to the
parent at the joint centre, and d is the sum of its bearings' journal offsets,
d = sum_b R_b e_b. Each bearing b has three coordinates e_b = (e_x, e_y, z) in its own frame
R_b = [x_b y_b a_b] (a_b its axis in the base frame at the pose): the eccentricity in the
bearing plane and the axial offset. A Hooke joint with both axes in clearance has two
bearings in series (yoke - cross - yoke): e_1 is the cross relative to the parent yoke, e_2
the child yoke relative to the cross. The joint's rotational directions keep their status
(no tilting of a journal in its bearing, as in the polishing paper's Eqs. (27)-(29)).

Coordinates x = [e (3 n_b); q (n_m)] and the full dof field u = T x (Craig-Bampton):

* the interface: the bearings' e; Psi (n_full, 3 n_j) are the static constraint modes, the
  least-energy field with the joints' relative translations D u = d and the other joints'
  rigid directions kept, so u = Psi S e + ...;
* the interior: the n_m lowest modes (below ``cutoff_hz``) of the *fixed-interface* model,
  the robot with every clearance closed (D u = 0) -- the clearance-free KED model when the
  file makes those translations rigid; the truncated modes enter the outputs as their
  quasi-static response to the loads (``residual``, the mode-acceleration correction).

The cross of a two-bearing Hooke joint has no coordinate of its own in the structure; its
mass (``cross_mass``, kg) is counted in its motion relative to the parent yoke, 1/2 m |e_1'|^2:
it keeps the mass matrix regular and vanishes when the clearance closes (so the
clearance-free limit is the KED model itself).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ..errors import ModelError, SolverError

__all__ = ["JointBearing", "CBModel", "build_model", "joint_bearings", "bearing_frame",
           "default_cross_mass"]

STEEL_DENSITY = 7850.0  # kg/m^3, for the default cross mass


def default_cross_mass(bearing_radius: float) -> float:
    """Mass (kg) assumed for the cross of a Hooke joint: two solid steel trunnion arms of the
    bearing's radius R_b and four radii long, 8 pi rho R_b^3 (a 20 mm bearing: 1.6 kg)."""
    return 8.0 * np.pi * STEEL_DENSITY * bearing_radius ** 3


@dataclass(frozen=True)
class JointBearing:
    """One bearing of a joint in the assembly: ``name`` (``limb.joint.axis_key``),
    ``joint`` (the assembly's joint key), ``index`` (0 parent side, 1 child side of a
    two-bearing Hooke joint), ``axis_local`` (the joint's axis in its frame) and whether it
    is fixed in the parent (``True``) or the child frame."""

    name: str
    joint: str
    index: int
    axis_local: tuple[float, float, float]
    parent_frame: bool


def joint_bearings(robot, names) -> list[JointBearing]:
    """Map bearing names (``limb.joint.axis_key`` of :func:`robot_bearings`) to the joints of
    the assembly: an R joint's axis, a U joint's axis (parent frame) and axis2 (child frame),
    a composite S's axis (its revolute part ``<name>_R``), axis2 and axis3 (its Hooke part)."""
    out = []
    for name in names:
        limb_name, jname, key = name.rsplit(".", 2)
        limb = robot.limb(limb_name)
        keys = {j.key: j for j in limb.joints}
        composite = f"{limb_name}.{jname}_R" in keys
        if composite and key == "axis":
            j, use, parent = keys[f"{limb_name}.{jname}_R"], "axis", True
        elif composite:
            j = keys[f"{limb_name}.{jname}"]
            use, parent = ("axis", True) if key == "axis2" else ("axis2", False)
        else:
            j = keys[f"{limb_name}.{jname}"]
            use, parent = (key, key == "axis")
        out.append(JointBearing(name=name, joint=j.key, index=0, parent_frame=parent,
                                axis_local=tuple(float(v) for v in getattr(j, use))))
    # the index of each bearing within its joint (parent side first)
    by_joint: dict[str, list[int]] = {}
    for i, b in enumerate(out):
        by_joint.setdefault(b.joint, []).append(i)
    for idx in by_joint.values():
        if len(idx) > 2:
            raise ModelError(f"joint {out[idx[0]].joint!r} has {len(idx)} bearings",
                             expected="at most two bearings per joint", got=str(len(idx)))
        idx.sort(key=lambda i: not out[i].parent_frame)
        for k, i in enumerate(idx):
            out[i] = JointBearing(**{**out[i].__dict__, "index": k})
    return out


def bearing_frame(axis) -> np.ndarray:
    """R (3, 3) = [x y a]: a the unit axis, x the unit vector normal to a closest to the
    base axis least aligned with a, y = a x x."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    x = np.cross(a, np.eye(3)[int(np.argmin(np.abs(a)))])
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(a, x), a])


@dataclass
class CBModel:
    """The reduced model at one pose (see the module doc). n = 3 n_b + n_m coordinates.

    ``M``, ``K``, ``C`` (n, n); ``T`` (n_full, n); ``Psi_e`` (n_full, 3 n_b) = Psi S;
    ``Phi`` (n_full, n_m) the fixed-interface modes as dof fields, ``omega`` (n_m,);
    ``residual`` (6, n_full): the truncated modes' static response of the platform dof to a
    full load vector; ``R_b`` (n_b, 3, 3) bearing frames; ``rot`` (n_b, n): the relative
    rotation of each bearing's two sides about its axis (rad per unit x); ``asm``."""

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    T: np.ndarray
    Psi_e: np.ndarray
    Phi: np.ndarray
    omega: np.ndarray
    residual: np.ndarray
    R_b: np.ndarray
    rot: np.ndarray
    asm: object
    n_b: int
    cross: np.ndarray  # (n_b,) the cross mass on each bearing's coordinates (kg)

    @property
    def n(self) -> int:
        return int(self.M.shape[0])


def _joint_rows(jc, n_full):
    """D (3, n_full): the joint's relative translation child - parent at its centre, base frame."""
    D = np.zeros((3, n_full))
    D[:, jc.cols] = jc.R_base_spring @ jc.G[:3]
    return D


def build_model(asm, bearings: list[JointBearing], radii, *, damping=None,
                cutoff_hz: float = 1000.0, cross_mass=None) -> CBModel:
    """The Craig-Bampton model of ``asm`` (:func:`pkm_ked.assembly.assemble`) with the
    ``bearings`` free in translation. ``radii`` (n_b,) bearing radii (m, for the default
    cross mass); ``damping``: None or Rayleigh (lambda1, lambda2) of the structure;
    ``cutoff_hz``: keep the fixed-interface modes below it; ``cross_mass``: kg per
    two-bearing joint, None for :func:`default_cross_mass`."""
    from ..assembly import eliminate

    n_full = asm.n_dofs
    joints = {j.key: j for j in asm.joints}
    jkeys = list(dict.fromkeys(b.joint for b in bearings))
    released = []
    D_rows = []
    for k in jkeys:
        jc = joints[k]
        released += [int(r) for r in jc.constraint_rows[:3] if r >= 0]
        D_rows.append(_joint_rows(jc, n_full))
    D = np.vstack(D_rows)                       # (3 n_j, n_full)
    C = asm.C.toarray()
    keep = np.setdiff1d(np.arange(C.shape[0]), released)
    C_kept = C[keep]
    el_fix = eliminate(sp.csr_matrix(np.vstack([C_kept, D])), n_protected=6)
    el_rel = eliminate(sp.csr_matrix(C_kept), n_protected=6)
    Z_fix, Z_rel = el_fix.Z.toarray(), el_rel.Z.toarray()
    K_full, M_full = asm.K, asm.M
    K_fix = Z_fix.T @ (K_full @ Z_fix)
    M_fix = Z_fix.T @ (M_full @ Z_fix)
    K_fix, M_fix = 0.5 * (K_fix + K_fix.T), 0.5 * (M_fix + M_fix.T)
    # static constraint modes: a right inverse of D on the released model, then the part in
    # the fixed-interface space removed K-orthogonally (least elastic energy)
    A = D @ Z_rel
    if np.linalg.matrix_rank(A) < A.shape[0]:
        raise SolverError("the joints with clearance cannot move independently in translation "
                          "(their relative translations are tied by the rigid directions of "
                          "other joints)")
    U_p = Z_rel @ np.linalg.pinv(A)
    try:
        cho = sla.cho_factor(K_fix)
    except np.linalg.LinAlgError:
        raise SolverError("the robot with its clearances closed is a mechanism") from None
    Psi = U_p - Z_fix @ sla.cho_solve(cho, Z_fix.T @ (K_full @ U_p))
    # bearing frames and the sum map S: d_joint = sum_b R_b e_b
    n_b = len(bearings)
    R_b = np.empty((n_b, 3, 3))
    S = np.zeros((3 * len(jkeys), 3 * n_b))
    cross = np.zeros(n_b)
    two = {k: sum(1 for b in bearings if b.joint == k) == 2 for k in jkeys}
    for i, b in enumerate(bearings):
        jc = joints[b.joint]
        st = asm.pose.limb(jc.limb).joints[jc.index]
        R = np.asarray(st.R_base_parent if b.parent_frame else st.R_base_child, float)
        R_b[i] = bearing_frame(R @ np.asarray(b.axis_local))
        j = jkeys.index(b.joint)
        S[3 * j:3 * j + 3, 3 * i:3 * i + 3] = R_b[i]
        if two[b.joint] and b.index == 0:
            cross[i] = default_cross_mass(radii[i]) if cross_mass is None else float(cross_mass)
    Psi_e = Psi @ S                             # (n_full, 3 n_b)
    # fixed-interface modes
    w2, V = sla.eigh(K_fix, M_fix)
    if np.any(w2 <= 0.0):
        raise SolverError("the fixed-interface model is not positive definite")
    omega_all = np.sqrt(w2)
    m = int(np.sum(omega_all < 2.0 * np.pi * cutoff_hz))
    V_k = V[:, :m]
    Phi = Z_fix @ V_k
    omega = omega_all[:m]
    # residual flexibility of the truncated modes at the platform dof (mode acceleration)
    flex = sla.cho_solve(cho, np.eye(K_fix.shape[0])) - (V_k / w2[:m]) @ V_k.T
    residual = Z_fix[:6] @ flex @ Z_fix.T     # (6, n_full)
    T = np.hstack([Psi_e, Phi])
    M = T.T @ (M_full @ T)
    K = T.T @ (K_full @ T)
    M, K = 0.5 * (M + M.T), 0.5 * (K + K.T)
    C = np.zeros_like(M)
    if damping is not None:
        C = damping[0] * M + damping[1] * K
    ne = 3 * n_b
    M[:ne, :ne] += np.kron(np.diag(cross), np.eye(3))
    # relative rotation about each bearing's axis: sum over the joint's rotational part
    rot = np.zeros((n_b, T.shape[1]))
    for i, b in enumerate(bearings):
        jc = joints[b.joint]
        Rrow = R_b[i][:, 2] @ (jc.R_base_spring @ jc.G[3:6])   # (len(cols),)
        rot[i] = Rrow @ T[jc.cols]
    return CBModel(M=M, K=K, C=C, T=T, Psi_e=Psi_e, Phi=Phi, omega=omega, residual=residual,
                   R_b=R_b, rot=rot, asm=asm, n_b=n_b, cross=cross)
