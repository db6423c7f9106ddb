"""Spatial beam elements: stiffness, consistent mass, consistent loads, frame rotation.

Element frame: x along the beam axis from node 1 (x = 0) to node 2 (x = L); y and z are
the section's principal axes (see :mod:`pkm_ked.elements.sections`). Rotations are
right-handed: without shear, rz = dv/dx and ry = -dw/dx. SI units throughout (m, N, kg,
rad). All matrices are derived symbolically from shape functions and energies in
:mod:`pkm_ked._derive` and evaluated by the generated code in
:mod:`pkm_ked.elements._generated` (regenerate with ``python -m pkm_ked._derive``).

Kinds (:data:`KINDS`):

``"euler-bernoulli"``
    12 dof, node 1 then node 2, each ``(u, v, w, rx, ry, rz)``. Axial u and twist rx
    linear; bending v cubic Hermite in (v, rz = v'), w cubic Hermite in (w, -ry = w').
    Stiffness and consistent mass equal the textbook space-frame matrices (Przemieniecki,
    *Theory of Matrix Structural Analysis*, 1968, ch. 5 space-frame stiffness and ch. 11
    consistent mass without its rotary-inertia terms). The consistent mass contains the torsional (polar) inertia
    rho*Ip; the rotary inertia of the section (rho*Iy, rho*Iz) is added only with
    ``rotary_inertia=True``.

``"timoshenko"``
    12 dof, same order; ry, rz are the section rotations (not the slopes). Shear
    deformable with shear areas kappa_y*A (shear along y) and kappa_z*A (along z).
    Interdependent interpolation: the exact solution of the homogeneous Timoshenko
    equations (cubic deflection, quadratic rotation), so one element is exact for tip
    loads. phi_y = 12 E Iz / (kappa_y G A L^2) and phi_z = 12 E Iy / (kappa_z G A L^2);
    K and M tend to the Euler-Bernoulli ones as phi -> 0. The consistent mass uses the
    same shape functions (translational + polar; rotary inertia optional).

``"curvature-18"``
    18 dof: node 1 then node 2, each ``(u, v, w, rx, ry, rz, kx, ky, kz)`` with the
    elastic "curvatures" kx = d(rx)/dx (twist rate), ky = d(ry)/dx = -w'',
    kz = d(rz)/dx = v''. Interpolation: u linear; rx cubic Hermite in (rx, kx); v quintic
    Hermite in (v, rz, kz); w quintic Hermite in (w, -ry, -ky). Euler-Bernoulli energy
    (no shear). This is the element with 18 generalized coordinates of the 5-DOF
    polishing-robot paper (its Fig. 3 / Section 4.1): its delta1-3 / delta10-12 are our
    (u, v, w) at node 1 / node 2, delta4-6 / delta13-15 the angular displacements
    (rx, ry, rz), delta7-9 / delta16-18 the elastic curvatures (kx, ky, kz); the paper's
    dof numbering is ours plus one. The paper's rule "at a rotating-joint node with axis
    along the beam the elastic curvature along the axis is zero" is the constraint kx = 0
    at such a node (the twist rate vanishes where the torque does), applied at assembly.
    Curvature dof shared between elements make the deflection C2-continuous; they are
    natural (free) at clamped ends, where the bending moment is not zero.

The curvature triple (kx, ky, kz) is the derivative of the rotation vector along the axis
and transforms like a vector under a change of frame, so :func:`rotate` treats every
3-block (translations, rotations, curvatures) with the same R.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ModelError
from ..model.material import Material
from . import _generated as _g
from .sections import Section

__all__ = [
    "KINDS",
    "NODE_DOFS",
    "n_dofs",
    "dof_labels",
    "beam_matrices",
    "beam_matrices_from_properties",
    "shear_parameters",
    "distributed_load",
    "self_weight_load",
    "rotate",
    "rotate_vector",
]

KINDS = ("euler-bernoulli", "timoshenko", "curvature-18")

#: per-node dof names of each kind, in element-vector order (node 1 block, then node 2)
NODE_DOFS = {
    "euler-bernoulli": ("u", "v", "w", "rx", "ry", "rz"),
    "timoshenko": ("u", "v", "w", "rx", "ry", "rz"),
    "curvature-18": ("u", "v", "w", "rx", "ry", "rz", "kx", "ky", "kz"),
}

_FUNCS = {
    "euler-bernoulli": (_g.k_euler_bernoulli, _g.m_euler_bernoulli, _g.f_euler_bernoulli),
    "timoshenko": (_g.k_timoshenko, _g.m_timoshenko, _g.f_timoshenko),
    "curvature-18": (_g.k_curvature_18, _g.m_curvature_18, _g.f_curvature_18),
}


def _check_kind(kind) -> str:
    if kind not in KINDS:
        raise ModelError("unknown beam element kind", path="element.kind",
                         expected="one of " + ", ".join(repr(k) for k in KINDS), got=repr(kind),
                         hint="'euler-bernoulli' is the classic 12-dof frame element")
    return kind


def n_dofs(kind: str) -> int:
    """Number of element dof: 12 or 18."""
    return 2 * len(NODE_DOFS[_check_kind(kind)])


def dof_labels(kind: str) -> tuple[str, ...]:
    """Element dof names in order, e.g. ('u1', 'v1', ..., 'rz2')."""
    names = NODE_DOFS[_check_kind(kind)]
    return tuple(f"{n}{node}" for node in (1, 2) for n in names)


def _as_property(name: str, value, *, allow_zero: bool = False) -> np.ndarray | float:
    """Finite, positive (or non-negative) values: a Python float for a scalar (the generated
    code is then plain float arithmetic, bitwise equal to the array path because it uses
    only + - * /), else a float array."""
    if type(value) is float or type(value) is int:
        v = float(value)
        if math.isfinite(v) and (v >= 0.0 if allow_zero else v > 0.0):
            return v
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"beam property {name} must be a number or an array of numbers",
                         path=f"element.{name}", expected="float or array of floats",
                         got=repr(value)) from None
    bad = ~np.isfinite(arr) | ((arr < 0) if allow_zero else (arr <= 0))
    if not bad.any() and arr.ndim == 0:
        return float(arr)
    if np.any(bad):
        first = arr[bad].ravel()[0] if arr.ndim else arr
        raise ModelError(f"beam property {name} out of range", path=f"element.{name}",
                         expected=f"finite {name} {'>=' if allow_zero else '>'} 0 (SI)",
                         got=f"{first!r}" + (f" ({int(bad.sum())} bad of {arr.size})" if arr.ndim else ""),
                         hint="lengths in m, moduli in Pa, density kg/m^3, areas m^2, second moments m^4")
    return arr


def _broadcast(named: dict) -> tuple[int, ...]:
    shapes = [np.shape(a) for a in named.values() if not isinstance(a, float)]
    if not shapes:
        return ()
    try:
        return np.broadcast_shapes(*shapes)
    except ValueError:
        raise ModelError("beam property arrays do not broadcast to one batch shape",
                         path="element", expected="arrays of one common shape (n,) or scalars",
                         got=", ".join(f"{k}{np.shape(v)}" for k, v in named.items() if np.ndim(v))) from None


def shear_parameters(L, E, G, A, Iy, Iz, kappa_y, kappa_z) -> tuple[np.ndarray, np.ndarray]:
    """Timoshenko shear parameters phi_y = 12 E Iz/(kappa_y G A L^2), phi_z = 12 E Iy/(kappa_z G A L^2).

    Dimensionless; phi_y governs bending in the x-y plane (deflection v), phi_z in x-z."""
    L, E, G, A, Iy, Iz, kappa_y, kappa_z = (
        a if isinstance(a, float) else np.asarray(a, dtype=float)
        for a in (L, E, G, A, Iy, Iz, kappa_y, kappa_z))
    # only * and /: the same bits for floats and arrays (see _generated's printer)
    base = 12.0 * E / (G * A * (L * L))
    return base * Iz / kappa_y, base * Iy / kappa_z


def beam_matrices_from_properties(kind: str, L, E, G, rho, A, Iy, Iz, J, Ip, ky=5.0 / 6.0,
                                  kz=5.0 / 6.0, *, rotary_inertia: bool = False
                                  ) -> tuple[np.ndarray, np.ndarray]:
    """Element-frame (K, M) from raw properties, batched.

    Every property may be a float or an array; all broadcast to one batch shape ``s`` and the
    result has shape ``s + (n, n)`` (n = 12 or 18). L m, E and G Pa, rho kg/m^3, A m^2,
    Iy, Iz, J, Ip m^4; ky, kz are the shear factors kappa_y, kappa_z (used by
    ``"timoshenko"`` only). K in N/m, N/rad, N*m/rad (N*m^2 for curvature dof); M in kg,
    kg*m, kg*m^2 correspondingly.
    """
    _check_kind(kind)
    props = {"length": L, "E": E, "G": G, "A": A, "Iy": Iy, "Iz": Iz, "J": J, "Ip": Ip,
             "shear_factor_y": ky, "shear_factor_z": kz}
    arrs = {k: _as_property(k, v) for k, v in props.items()}
    arrs["rho"] = _as_property("rho", rho, allow_zero=True)
    shape = _broadcast(arrs)
    L, E, G, A, Iy, Iz, J, Ip = (arrs[k] for k in ("length", "E", "G", "A", "Iy", "Iz", "J", "Ip"))
    rho = arrs["rho"]
    n = n_dofs(kind)
    k_fn, m_fn, _ = _FUNCS[kind]
    K = np.zeros(shape + (n, n))
    M = np.zeros(shape + (n, n))
    # Rotary inertia enters through the second moments Iy_r, Iz_r: zero switches it off.
    Iy_r, Iz_r = (Iy, Iz) if rotary_inertia else (0.0, 0.0)
    if kind == "timoshenko":
        phi_y, phi_z = shear_parameters(L, E, G, A, Iy, Iz, arrs["shear_factor_y"], arrs["shear_factor_z"])
        k_fn(L, E, G, A, Iy, Iz, J, phi_y, phi_z, K)
        m_fn(L, rho, A, Ip, Iy_r, Iz_r, phi_y, phi_z, M)
    else:
        k_fn(L, E, G, A, Iy, Iz, J, K)
        m_fn(L, rho, A, Ip, Iy_r, Iz_r, M)
    return K, M


def beam_matrices(kind: str, length, section: Section, material: Material, *,
                  rotary_inertia: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Element-frame stiffness K and consistent mass M of a prismatic beam.

    ``length`` in m: a float gives (n, n) matrices, an array of shape (m,) gives (m, n, n)
    (n = 12, or 18 for ``"curvature-18"``). See the module docstring for the dof order.
    """
    _check_kind(kind)
    if not isinstance(section, Section):
        raise ModelError("section must be a pkm_ked.elements.sections.Section", path="element.section",
                         expected="Section (e.g. sections.tube(...))", got=type(section).__name__)
    if not isinstance(material, Material):
        raise ModelError("material must be a pkm_ked.Material", path="element.material",
                         expected="Material(E, nu, rho)", got=type(material).__name__)
    _check_length(length)
    s, m = section, material
    return beam_matrices_from_properties(kind, length, m.E, m.G, m.rho, s.A, s.Iy, s.Iz, s.J, s.Ip,
                                         s.shear_factor_y, s.shear_factor_z,
                                         rotary_inertia=rotary_inertia)


def _check_length(length) -> np.ndarray:
    if isinstance(length, (str, bytes)) or isinstance(length, bool):
        raise ModelError("element length must be a number in metres", path="element.length",
                         expected="float > 0 m or array (n,) of them", got=repr(length),
                         hint="pass a float such as 0.5, not a string")
    L = _as_property("length", length)
    if np.ndim(L) > 1:
        raise ModelError("element lengths must be a float or a 1-D array", path="element.length",
                         expected="float or array of shape (n,)", got=f"array of shape {np.shape(L)}",
                         hint="flatten the batch; per-element sections go through beam_matrices_from_properties")
    return L


def distributed_load(kind: str, length, q_local) -> np.ndarray:
    """Consistent nodal load of a uniform line load, element frame.

    ``q_local``: (3,) or (m, 3) N/m, components (qx, qy, qz) along the element axes.
    ``length``: float or (m,) m. Returns (n,) or (m, n) with n = 12 or 18: forces N,
    moments N*m, and for curvature dof the work-conjugate N*m^2. The Timoshenko vector
    equals the Euler-Bernoulli one (the derivation proves it does not depend on phi).
    """
    _check_kind(kind)
    L = _check_length(length)
    try:
        q = np.asarray(q_local, dtype=float)
    except (TypeError, ValueError):
        q = None
    if q is None or q.ndim < 1 or q.shape[-1] != 3 or not np.all(np.isfinite(q)):
        raise ModelError("line load must be finite (qx, qy, qz) in N/m", path="element.q_local",
                         expected="array of shape (3,) or (m, 3), finite",
                         got=repr(q_local) if q is None else f"array of shape {q.shape}")
    try:
        shape = np.broadcast_shapes(np.shape(L), q.shape[:-1])
    except ValueError:
        raise ModelError("line loads and lengths do not broadcast", path="element.q_local",
                         expected=f"q_local of shape (3,) or {np.shape(L) + (3,)}",
                         got=f"array of shape {q.shape}") from None
    out = np.zeros(shape + (n_dofs(kind),))
    _FUNCS[kind][2](L, q[..., 0], q[..., 1], q[..., 2], out)
    return out


def self_weight_load(kind: str, length, section: Section, material: Material, gravity_local) -> np.ndarray:
    """Consistent load of the element's own weight: q = rho A g, ``gravity_local`` (3,) m/s^2 in the element frame."""
    g = np.asarray(gravity_local, dtype=float)
    return distributed_load(kind, length, material.rho * section.A * g)


def _check_rotation(R: np.ndarray) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.ndim < 2 or R.shape[-2:] != (3, 3):
        raise ModelError("rotation must be a 3x3 matrix (or a batch of them)", path="element.R",
                         expected="array of shape (..., 3, 3)", got=f"array of shape {R.shape}")
    eye = np.eye(3)
    err = np.max(np.abs(np.swapaxes(R, -1, -2) @ R - eye)) if R.size else 0.0
    if not np.isfinite(err) or err > 1e-9:
        raise ModelError("rotation matrix is not orthonormal", path="element.R",
                         expected="R^T R = I within 1e-9", got=f"max |R^T R - I| = {err:.3g}",
                         hint="normalize the frame's axes; R maps element-frame vectors to the target frame")
    return R


def rotate(K, R) -> np.ndarray:
    """Transform an element matrix (stiffness or mass) from the element frame to a target frame.

    ``K`` (..., n, n) with n a multiple of 3 (12 or 18); ``R`` (..., 3, 3) = R_target_element
    maps element-frame vectors to the target frame. Returns T^T K T with
    T = blockdiag(R^T, R^T, ...) over every 3-block (so d_element = T d_target).
    Batch shapes of K and R broadcast.
    """
    K = np.asarray(K, dtype=float)
    R = _check_rotation(R)
    if K.ndim < 2 or K.shape[-1] != K.shape[-2] or K.shape[-1] % 3:
        raise ModelError("element matrix must be square with a multiple of 3 rows",
                         path="element.K", expected="array of shape (..., n, n), n = 12 or 18",
                         got=f"array of shape {K.shape}")
    nb = K.shape[-1] // 3
    K4 = K.reshape(K.shape[:-2] + (nb, 3, nb, 3))
    # (T^T K T)[a i, b j] = R[i, k] K[a k, b l] R[j, l]
    out = np.einsum("...ik,...akbl,...jl->...aibj", R, K4, R, optimize=True)
    return out.reshape(out.shape[:-4] + (3 * nb, 3 * nb))


def rotate_vector(vec, R, *, inverse: bool = False) -> np.ndarray:
    """Transform an element dof vector (load or displacement) between frames.

    ``vec`` (..., n), n a multiple of 3; ``R`` (..., 3, 3) = R_target_element. Returns
    T^T vec (element frame -> target frame), or T vec with ``inverse=True`` (target ->
    element), consistent with :func:`rotate`: if K d = f in the element frame then
    rotate(K, R) @ rotate_vector(d, R) = rotate_vector(f, R).
    """
    v = np.asarray(vec, dtype=float)
    R = _check_rotation(R)
    if v.ndim < 1 or v.shape[-1] % 3:
        raise ModelError("element vector length must be a multiple of 3", path="element.vector",
                         expected="array of shape (..., n), n = 12 or 18", got=f"array of shape {v.shape}")
    nb = v.shape[-1] // 3
    v3 = v.reshape(v.shape[:-1] + (nb, 3))
    sub = "...ki,...ak->...ai" if inverse else "...ik,...ak->...ai"
    out = np.einsum(sub, R, v3)
    return out.reshape(out.shape[:-2] + (3 * nb,))
