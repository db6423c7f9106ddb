"""Modal analysis: natural frequencies and mass-normalized mode shapes at one pose.

The undamped free vibration of the assembled robot about a pose, K u = omega^2 M u subject to
the rigid constraints C u = 0, is solved on the constraints' null space u = Z y
(:func:`pkm_ked.assembly.eliminate`, the same exact elimination as the statics):

    K_r y = omega^2 M_r y,   K_r = Z^T K Z,   M_r = Z^T M Z.

Small models (up to :data:`DENSE_MAX` reduced dof) use the dense symmetric-definite solver
``scipy.linalg.eigh`` (only the ``n`` lowest pairs); large ones the Lanczos solver
``scipy.sparse.linalg.eigsh`` in shift-invert mode about sigma = 0 (one sparse factorization
of K_r). Mode shapes are mass-normalized: Phi^T M Phi = I, Phi^T K Phi = diag(omega^2).

The dense path solves the reciprocal problem M_r y = mu K_r y (mu = 1/omega^2, K_r positive
definite): the lowest frequencies are then the largest mu and keep full relative accuracy
(eigh(K_r, M_r) would give them only to eps * omega_max^2 / omega^2), and a massless dof (a
rigid link of zero mass that is free to move, M_r singular) simply drops out as an
infinite frequency.
"""

from __future__ import annotations

from types import SimpleNamespace
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh

from ..assembly import assemble, eliminate
from ..assembly.synthesis import check_pose
from ..errors import SolverError

__all__ = ["ModalResult", "LimbModeShapes", "modes", "modes_of", "reduced_matrices", "DENSE_MAX"]

#: up to this many reduced dof the dense eigensolver is used
DENSE_MAX = 1500


@dataclass(frozen=True)
class LimbModeShapes:
    """A limb's nodes, base to platform, and their motion in each mode.

    ``positions`` (n_nodes, 3) m, base frame; ``shapes`` (n_modes, n_nodes, 6): u v w (m)
    and rx ry rz (rad) per unit modal coordinate (mass-normalized modes, so per
    sqrt(kg*m^2)), base frame; ``labels`` ``"<link key>[i]"`` as in StaticResult.nodes."""

    limb: str
    labels: tuple[str, ...]
    positions: np.ndarray
    shapes: np.ndarray


@dataclass(frozen=True)
class ModalResult:
    """The lowest natural frequencies and mode shapes at a pose.

    ``frequencies_hz`` (n,) ascending; ``omega`` (n,) rad/s; ``shapes`` (n_dof, n): every
    dof of the assembly (its dof order, :mod:`pkm_ked.assembly.dofs`) per mode,
    mass-normalized (``shapes.T @ M @ shapes = I``); ``platform`` (6, n): the platform rows
    (dx dy dz rx ry rz of the reference point); ``nodes``: limb name -> LimbModeShapes;
    ``pose`` the Pose; ``solver`` ``"dense"`` or ``"sparse"``."""

    pose: object
    frequencies_hz: np.ndarray
    omega: np.ndarray
    shapes: np.ndarray
    platform: np.ndarray
    nodes: dict
    solver: str

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_hz.size)

    def field(self, index: int) -> SimpleNamespace:
        """Mode ``index`` (0-based) as a displacement field like a static result's:
        ``nodes`` limb -> (positions (n, 3), displacements (n, 6)) and
        ``platform_displacement`` (6,), base frame, per unit modal coordinate."""
        if not 0 <= index < self.n_modes:
            raise IndexError(f"mode index {index} outside 0..{self.n_modes - 1}")
        nodes = {name: (n.positions, n.shapes[index]) for name, n in self.nodes.items()}
        return SimpleNamespace(nodes=nodes, platform_displacement=self.platform[:, index].copy())

    def to_dict(self) -> dict:
        return {"frequencies_hz": self.frequencies_hz.tolist(),
                "pose": {k: float(v) for k, v in getattr(self.pose, "coords", {}).items()}}

    def format_table(self) -> str:
        lines = [f"{'mode':>4}  {'f / Hz':>12}  {'omega / (rad/s)':>16}  dominant platform motion"]
        names = ("dx", "dy", "dz", "rx", "ry", "rz")
        for i, (f, w) in enumerate(zip(self.frequencies_hz, self.omega)):
            p = self.platform[:, i].copy()
            p[3:] *= 0.25  # rotations weighted by a quarter metre against translations
            k = int(np.argmax(np.abs(p)))
            lines.append(f"{i + 1:>4}  {f:12.5f}  {w:16.5f}  {names[k]}")
        return "\n".join(lines)


def reduced_matrices(asm):
    """(elimination, K_r, M_r): the assembly's stiffness and mass on the null space of its
    rigid constraints, both sparse CSC and symmetrized."""
    elim = eliminate(asm.C, n_protected=6, labels=asm.constraints)
    Z = elim.Z
    K_r = sp.csc_matrix(Z.T @ asm.K @ Z)
    M_r = sp.csc_matrix(Z.T @ asm.M @ Z)
    return elim, sp.csc_matrix((K_r + K_r.T) * 0.5), sp.csc_matrix((M_r + M_r.T) * 0.5)


#: mu / mu_max below which a mode of the reciprocal problem is a massless dof
MASSLESS_MU_REL = 1e-14


class _Massless(SolverError):
    pass


def _dense(K: np.ndarray, M: np.ndarray, n: int):
    """The n lowest pairs from the reciprocal problem M y = mu K y (mu = 1/omega^2, the
    largest mu): K is positive definite for a structure that is no mechanism, M may be
    singular, and the low frequencies keep full relative accuracy (the error of each mu is
    relative to the largest, which is the one wanted)."""
    try:
        mu, Y = sla.eigh(M, K, subset_by_index=[K.shape[0] - n, K.shape[0] - 1])
    except (np.linalg.LinAlgError, ValueError):
        raise SolverError("the modal problem has no positive definite stiffness: the robot is "
                          "a mechanism at this pose") from None
    mu, Y = mu[::-1], Y[:, ::-1]
    # mu = 1/omega^2 of a massless dof is 0 up to round-off (~1e-16 of the largest): a ratio
    # of 1e-14 is a frequency ratio of 1e7, far beyond any physical spread of the lowest modes
    if not mu[0] > 0.0 or np.any(mu <= MASSLESS_MU_REL * mu[0]):
        raise _Massless(f"fewer than {n} finite natural frequencies: the model has only "
                        f"{int(np.sum(mu > MASSLESS_MU_REL * max(mu[0], 0.0)))} dof with mass")
    m = np.einsum("ij,ij->j", Y, M @ Y)
    return 1.0 / mu, Y / np.sqrt(m)


def _limb_shapes(asm, Phi: np.ndarray) -> dict:
    out = {}
    for limb in asm.limbs:
        labels, pos, disp = [], [], []
        for b in limb.bodies:
            x = Phi[b.dofs].reshape(b.n_nodes, b.node_dofs, -1)
            labels += [f"{b.key}[{i}]" for i in range(b.n_nodes)]
            pos.append(b.nodes)
            disp.append(x[:, :6, :])
        d = np.concatenate(disp, axis=0)  # (n_nodes, 6, n)
        out[limb.name] = LimbModeShapes(limb=limb.name, labels=tuple(labels), positions=np.vstack(pos),
                                        shapes=np.ascontiguousarray(np.moveaxis(d, -1, 0)))
    return out


def _massless_error(asm, elim, M_r, n: int, n_r: int) -> SolverError:
    """More modes asked for than the model has dof with mass: name the massless bodies."""
    from ..diagnostics.check import massless_bodies

    n_massless, keys = massless_bodies(asm, elim, M_r)
    return SolverError(f"{n} modes asked for, but the model has only {n_r - n_massless} dof with "
                       f"mass ({n_massless} massless dof, infinite frequencies, in "
                       f"{', '.join(keys) or 'bodies without mass'}); ask for at most "
                       f"{n_r - n_massless} or give those bodies a mass")


def modes_of(asm, n: int = 6, *, solver: str = "auto") -> ModalResult:
    """The ``n`` lowest modes of an assembled robot (:func:`pkm_ked.assembly.assemble`).
    ``solver``: ``"auto"`` (dense up to :data:`DENSE_MAX` reduced dof), ``"dense"`` or
    ``"sparse"``."""
    n = _check_n(n)
    elim, K_r, M_r = reduced_matrices(asm)
    n_r = K_r.shape[0]
    if n > n_r:
        raise SolverError(f"{n} modes asked for, but the model has only {n_r} dof after the "
                          "rigid constraints")
    if solver not in ("auto", "dense", "sparse"):
        raise SolverError(f"unknown modal solver {solver!r}; expected auto, dense or sparse")
    use_dense = solver == "dense" or (solver == "auto" and (n_r <= DENSE_MAX or n >= n_r - 1))

    if use_dense:
        try:
            w2, Y = _dense(K_r.toarray(), M_r.toarray(), n)
        except _Massless:
            raise _massless_error(asm, elim, M_r, n, n_r) from None
        kind = "dense"
    else:
        try:
            w2, Y = eigsh(K_r, k=n, M=M_r, sigma=0.0, which="LM")
        except RuntimeError:
            raise SolverError("the sparse modal solve failed (a singular stiffness: the robot "
                              "is a mechanism at this pose)") from None
        order = np.argsort(w2)
        w2, Y = w2[order], Y[:, order]
        m = np.einsum("ij,ij->j", Y, M_r @ Y)
        Y = Y / np.sqrt(m)
        kind = "sparse"
    if np.any(np.isposinf(w2)):
        raise _massless_error(asm, elim, M_r, n, n_r)
    if not np.all(np.isfinite(w2)) or np.any(w2 <= 0.0):
        raise SolverError("a natural frequency is zero or not real: the robot is a mechanism at "
                          "this pose (a zero-energy mode)")
    return _result(asm, w2, np.asarray(elim.Z @ Y), kind)


def _result(asm, w2: np.ndarray, Phi: np.ndarray, kind: str) -> ModalResult:
    """The :class:`ModalResult` of eigenvalues ``w2`` (n,) rad^2/s^2 and mass-normalized
    shapes ``Phi`` (n_dof, n) in the dof order of ``asm`` (an Assembly, or what
    :func:`pkm_ked.solvers.sweep.recover_modes.modal_structure` gives of it); ``Phi`` is
    changed in place."""
    # sign convention: the largest platform (else overall) component of each mode positive
    for i in range(Phi.shape[1]):
        col = Phi[:6, i] if np.any(Phi[:6, i]) else Phi[:, i]
        if col[int(np.argmax(np.abs(col)))] < 0:
            Phi[:, i] = -Phi[:, i]
    omega = np.sqrt(w2)
    return ModalResult(pose=asm.pose, frequencies_hz=omega / (2.0 * np.pi), omega=omega,
                       shapes=Phi, platform=Phi[:6].copy(), nodes=_limb_shapes(asm, Phi),
                       solver=kind)


def _check_n(n) -> int:
    """``n`` as a positive int; SolverError otherwise."""
    try:
        ok = not isinstance(n, (bool, str)) and int(n) == n and n >= 1
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise SolverError(f"the number of modes must be a positive integer; got {n!r}")
    return int(n)


def modes(robot, pose, n: int = 6, *, solver: str = "auto") -> ModalResult:
    """The ``n`` lowest natural frequencies (Hz) and mass-normalized mode shapes of
    ``robot`` at ``pose`` (a solved :class:`pkm_ked.model.pose.Pose`). Raises SolverError for a
    mechanism.

    ``solver`` ``"auto"`` and ``"dense"``: by the batched core with a batch of one
    (:func:`pkm_ked.solvers.sweep.recover_modes.modal_core`: each limb condensed in its frame
    with all its fixed-interface modes, which is the whole model exactly, and its dof
    recovered from the platform's motion and its modal coordinates); the same result as the
    whole assembly's (:func:`modes_of`) to round-off. Where the core refuses (a limb it cannot
    condense, a mechanism, fewer modes with mass than asked for, a model for the sparse
    solver) and with ``"sparse"``, the whole assembly is solved, which names the cause."""
    from .sweep.recover_modes import modal_core

    n = _check_n(n)
    if solver in ("auto", "dense"):
        check_pose(robot, pose)
        try:
            got = modal_core(robot, pose, n, DENSE_MAX if solver == "auto" else None)
        except SolverError:
            got = None
        if got is not None:
            return _result(*got, "dense")
    return modes_of(assemble(robot, pose), n, solver=solver)
