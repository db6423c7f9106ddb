"""The wrench a serial chain exerts on its mount: Newton-Euler, batched over time.

Given the chain's motion (:func:`.kinematics.chain_motion`, the forward pass), each body b
needs the force f_b = m_b (a_cb - g) and the moment n_b = I_b alpha_b + omega_b x I_b omega_b
about its centre of mass c_b (I_b in the base frame); the process force F_t acts on the tool
at p_t. The backward pass sums these over the tree: the mount (the platform) supplies
W_sup = sum_b (f_b, n_b + (c_b - O) x f_b) - (F_t, (p_t - O) x F_t) about the mount point O,
and the chain exerts ``-W_sup`` on the platform (``model="recursive"``). Joint efforts are the
same sums over each joint's subtree, projected on its axis about the joint point.

``model="paper"``: the literal Eqs. (4)-(5) of the polishing paper: force = sum m_b g + F_t
(no m a terms), moment = (p_t - O) x F_t + sum (c_b - O) x m_b g + sum (I_b eps_b + omega_b x
I_b omega_b), with the printed ``I omega`` of the first inertia term read as I eps (the text
defines eps as the angular accelerations; I omega is not a moment) and the printed sign of
the inertia moments kept (+; the reaction on the platform is -(I eps + omega x I omega)).
"""

from __future__ import annotations

import numpy as np

from ..model.serial_chain import SerialChain
from .kinematics import MOUNT, ChainMotion, cross, mat_vec, mat_vecs, matT_vecs

__all__ = ["chain_wrench", "MODELS"]

MODELS = ("recursive", "paper")


def _body_terms(chain: SerialChain, cm: ChainMotion, g: np.ndarray):
    """Per body: (name, centre of mass (n,3), m (a_c - g) (n,3), I alpha + w x I w (n,3), m)."""
    out = []
    for b in chain.bodies:
        fr = cm.frames[b.name]
        c, _, a_c = fr.point(b.center_of_mass)
        # I_base x = R I (R^T x), without forming R I R^T
        w = fr.omega
        wb, ab = matT_vecs(fr.R, w), matT_vecs(fr.R, fr.alpha)
        Iom = mat_vecs(fr.R, wb @ b.inertia.T)
        n_b = mat_vecs(fr.R, ab @ b.inertia.T) + cross(w, Iom)
        out.append((b.name, c, b.mass * (a_c - g), n_b, b.mass))
    return out


def _tool(chain: SerialChain, cm: ChainMotion):
    fr = cm.frames[chain.tool.body]
    p_t = fr.p + mat_vec(fr.R, chain.tool.xyz)
    F_t = -chain.tool.force * mat_vec(fr.R, chain.tool.axis)
    return p_t, F_t


def _subtrees(chain: SerialChain) -> dict:
    """For each joint, the set of bodies beyond it (its child and the child's descendants)."""
    below = {}
    for j in reversed(chain.joints):
        s = {j.child}
        for k in chain.joints:
            if k.parent == j.child:
                s |= below[k.name]
        below[j.name] = s
    return below


def chain_wrench(chain: SerialChain, cm: ChainMotion, gravity, *, model: str = "recursive",
                 efforts: bool = False, process: bool = True):
    """The wrench [F; M] (n, 6) the chain exerts on its mount, base frame, moment about the
    mount frame's origin (N, N*m); with ``efforts`` also the joint efforts (n, n_movable) the
    joints' actuators supply (N*m or N), :attr:`SerialChain.joint_names` order. ``process``
    False leaves out the process force at the tool."""
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")
    g = np.asarray(gravity, float)
    O = cm.frames[MOUNT].p
    terms = _body_terms(chain, cm, g)
    p_t, F_t = _tool(chain, cm)
    if not process:
        F_t = np.zeros_like(F_t)
    n = O.shape[0]
    F, M = np.zeros((n, 3)), np.zeros((n, 3))
    if model == "paper":
        for _, c, _, n_b, m in terms:
            F += m * g
            M += cross(c - O, m * g) + n_b
        F += F_t
        M += cross(p_t - O, F_t)
        W = np.hstack([F, M])
        return (W, None) if efforts else W
    for _, c, f_b, n_b, _ in terms:
        F += f_b
        M += n_b + cross(c - O, f_b)
    F -= F_t
    M -= cross(p_t - O, F_t)
    W = -np.hstack([F, M])
    if not efforts:
        return W
    below = _subtrees(chain)
    by = {t[0]: t for t in terms}
    tau = []
    for j in chain.movable:
        s, pj = cm.joint_axis[j.name], cm.joint_point[j.name]
        f, mo = np.zeros((n, 3)), np.zeros((n, 3))
        for name in below[j.name]:
            if name not in by:
                continue
            _, c, f_b, n_b, _ = by[name]
            f += f_b
            mo += n_b + cross(c - pj, f_b)
        if chain.tool.body in below[j.name]:
            f -= F_t
            mo -= cross(p_t - pj, F_t)
        tau.append(np.einsum("ni,ni->n", s, mo if j.type == "R" else f))
    return W, np.stack(tau, axis=1) if tau else np.zeros((n, 0))
