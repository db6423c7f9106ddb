"""The constrained (null-space reduced) mass, stiffness and damping matrices along poses.

``pk.matrices(robot, pose | poses, damping=None, cb_modes=None)`` is the one function through
which the time integration (and the export to other codes) takes the structure's matrices.
At every pose the assembly (:func:`pkm_ked.assembly.assemble`) is reduced onto the null space
of its rigid constraints, u = Z y (:func:`pkm_ked.assembly.eliminate`: the reduced
coordinates y are a subset of the full dof, the *masters*, so they carry the full dof's
labels and units):

    M_r = Z^T M Z,   K_r = Z^T K Z,   C_r = lambda1 M_r + lambda2 K_r   (Rayleigh).

Optionally the Craig-Bampton reduction of that constrained model onto the platform's six
dof (the interface, the first six masters: dx dy dz rx ry rz of the reference point, base
frame) plus the ``cb_modes`` lowest fixed-interface modes is returned as well.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from ..errors import ModelError, SolverError

__all__ = ["Matrices", "CraigBampton", "matrices", "matrices_loop", "damping_coefficients"]


@dataclass(frozen=True)
class CraigBampton:
    """The Craig-Bampton reduction of the constrained model, per pose (leading axis N).

    y = T q with q = [the platform's six dof (interface, m and rad); ``n_modes`` modal
    amplitudes]. ``T`` (N, n, 6 + n_modes): [[I, 0], [Psi, Phi]] in the reduced coordinates'
    order with the interface first; ``Psi`` (N, n - 6, 6) the static constraint modes;
    ``Phi`` (N, n - 6, n_modes) the fixed-interface modes, mass-normalized
    (Phi^T M_ii Phi = I); ``omega`` (N, n_modes) their circular frequencies, rad/s;
    ``M``, ``K`` (N, 6 + n_modes, 6 + n_modes) the reduced matrices T^T M_r T, T^T K_r T
    (the interface block of K is the platform's Cartesian stiffness at the reference point)."""

    T: np.ndarray
    Psi: np.ndarray
    Phi: np.ndarray
    omega: np.ndarray
    M: np.ndarray
    K: np.ndarray

    @property
    def n_modes(self) -> int:
        return int(self.Phi.shape[-1])


@dataclass(frozen=True)
class Matrices:
    """The constrained model at N poses (leading axis), dof order of the assembly.

    Shapes (n_full: every dof of the assembly, n: the constrained model's):

    - ``M`` (N, n, n): reduced mass Z^T M Z; entries kg, kg*m or kg*m^2 by the dof pair
      (translations m, rotations rad, curvature dof 1/m).
    - ``K`` (N, n, n): reduced stiffness Z^T K Z; N/m, N or N*m/rad by the dof pair.
    - ``C`` (N, n, n) or None: Rayleigh damping lambda1 M + lambda2 K (kg/s and the like).
    - ``Z`` (N, n_full, n): the null-space basis, u_full = Z y (dimensionless: masters map
      to themselves, slaves are combinations of masters).
    - ``masters`` (N, n) int: the full dof index of every reduced coordinate (the platform's
      six first); ``reduced_labels(i)`` their names at pose i.
    - ``dof_labels`` (n_full,): ``"platform.dx"``, ``"leg1.BC[0].rz"``, ... (full dof).
    - ``gravity`` (N, n): the reduced weight load Z^T F_g (robot's gravity), N or N*m.
    - ``wrench_map`` (N, n, 6): the reduced load of a unit wrench [Fx Fy Fz Mx My Mz] on the
      platform at its reference point, base frame (Z^T B).
    - ``coordinates``: independent coordinate name -> (N,) values (SI).
    - ``damping``: (lambda1 1/s, lambda2 s) or None. ``cb``: :class:`CraigBampton` or None.
    - ``inertia_map`` (N, n, n_full) or None (``with_inertia=True``): Z^T M_full, the reduced
      inertial load of a full-dof acceleration field a is ``-inertia_map @ a`` (kg, kg*m).
    """

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray | None
    Z: np.ndarray
    masters: np.ndarray
    dof_labels: tuple[str, ...]
    gravity: np.ndarray
    wrench_map: np.ndarray
    coordinates: dict = field(default_factory=dict)
    damping: tuple[float, float] | None = None
    cb: CraigBampton | None = None
    inertia_map: np.ndarray | None = None

    @property
    def n_poses(self) -> int:
        return int(self.M.shape[0])

    @property
    def n(self) -> int:
        return int(self.M.shape[-1])

    def reduced_labels(self, i: int = 0) -> tuple[str, ...]:
        return tuple(self.dof_labels[j] for j in self.masters[i])


def damping_coefficients(robot, damping):
    """(lambda1, lambda2) from ``damping``: None -> None; ``"file"`` -> the robot file's
    Rayleigh coefficients (ModelError when it has none); a pair of numbers -> checked."""
    if damping is None:
        return None
    if isinstance(damping, str):
        if damping != "file":
            raise ModelError("unknown damping", expected="None, 'file' or (lambda1, lambda2)",
                             got=repr(damping))
        dm = getattr(robot, "damping", None)
        if dm is not None and getattr(dm, "kind", "rayleigh") != "rayleigh":
            raise ModelError("the robot file gives modal damping ratios, not Rayleigh "
                             "coefficients", path="dynamics.damping",
                             expected="rayleigh: {lambda1, lambda2}", got=str(dm.kind),
                             hint="pass damping=(lambda1, lambda2)")
        lam = None if dm is None else (dm.lambda1, dm.lambda2)
        if lam is None:
            raise ModelError("the robot file has no damping section",
                             expected="dynamics: {damping: {rayleigh: {lambda1: ..., lambda2: ...}}}",
                             got="no damping", hint="pass damping=(lambda1, lambda2)")
        damping = lam
    try:
        lam1, lam2 = (float(x) for x in damping)
    except (TypeError, ValueError):
        raise ModelError("damping must be the two Rayleigh coefficients",
                         expected="(lambda1 in 1/s, lambda2 in s)", got=repr(damping)) from None
    if not (np.isfinite(lam1) and np.isfinite(lam2)) or lam1 < 0.0 or lam2 < 0.0:
        raise ModelError("the Rayleigh coefficients must be finite and non-negative",
                         expected="lambda1 >= 0 (1/s), lambda2 >= 0 (s)",
                         got=f"({lam1}, {lam2})")
    return lam1, lam2


def _as_poses(robot, poses):
    from ..model.pose import Pose

    if isinstance(poses, Pose):
        return [poses]
    if isinstance(poses, dict):  # name -> array of coordinates
        from ..kinematics.solve import solve_poses

        names = list(poses)
        cols = np.broadcast_arrays(*(np.atleast_1d(np.asarray(poses[k], dtype=float))
                                     for k in names))
        out = solve_poses(robot, [dict(zip(names, row)) for row in zip(*cols)])
        for p in out:
            if isinstance(p, Exception):
                raise p
        return out
    out = list(poses)
    if not out or not all(isinstance(p, Pose) for p in out):
        raise ModelError("pk.matrices needs solved poses",
                         expected="a Pose, a sequence of Poses or {name: values}",
                         got=type(poses).__name__)
    return out


def _craig_bampton(M: np.ndarray, K: np.ndarray, n_modes: int) -> CraigBampton:
    N, n, _ = K.shape
    ni = n - 6
    if not 0 <= n_modes <= ni:
        raise ModelError("too many Craig-Bampton modes", expected=f"0..{ni}", got=str(n_modes))
    Kii, Kib = K[:, 6:, 6:], K[:, 6:, :6]
    Mii = M[:, 6:, 6:]
    Psi = -np.linalg.solve(Kii, Kib)
    Phi = np.empty((N, ni, n_modes))
    omega = np.empty((N, n_modes))
    for i in range(N):
        if n_modes:
            w2, V = sla.eigh(Kii[i], Mii[i], subset_by_index=[0, n_modes - 1])
            Phi[i], omega[i] = V, np.sqrt(np.maximum(w2, 0.0))
    T = np.zeros((N, n, 6 + n_modes))
    T[:, :6, :6] = np.eye(6)
    T[:, 6:, :6] = Psi
    T[:, 6:, 6:] = Phi
    Tt = np.swapaxes(T, 1, 2)
    Mc, Kc = Tt @ M @ T, Tt @ K @ T
    return CraigBampton(T=T, Psi=Psi, Phi=Phi, omega=omega, M=0.5 * (Mc + np.swapaxes(Mc, 1, 2)),
                        K=0.5 * (Kc + np.swapaxes(Kc, 1, 2)))


def matrices(robot, poses, damping=None, *, cb_modes: int | None = None,
             with_inertia: bool = False, assemblies: list | None = None) -> Matrices:
    """The constrained M, K (and Rayleigh C) of ``robot`` at ``poses``: a Pose, a sequence of
    Poses or a mapping {independent coordinate: values} (solved here; KinematicsError if one
    is unreachable). ``damping``: None, ``"file"`` (the robot file's Rayleigh coefficients)
    or (lambda1 1/s, lambda2 s). ``cb_modes``: also return the Craig-Bampton reduction with
    that many fixed-interface modes. ``with_inertia``: also ``inertia_map``. ``assemblies``:
    a list that receives each pose's :class:`pkm_ked.assembly.Assembly` (for callers that
    need the nodes and joints; poses assembled batched give a view with dense-built sparse
    K, M, C and no limb substructures). Returns :class:`Matrices` (leading axis: poses).
    Computed batched over the poses (:mod:`.matrices_batch`), pose by pose where the batched
    kernels do not apply (:func:`matrices_loop`, the reference).
    Raises SolverError when the constrained model changes size between poses or the
    platform's six dof are not reduced coordinates."""
    from ..assembly import assemble
    from .matrices_batch import assemble_batch, eliminate_batch

    lam = damping_coefficients(robot, damping)
    plist = _as_poses(robot, poses)
    N = len(plist)
    parts = []  # (pose indices, Matrices) in pieces, merged in pose order below
    views = [None] * N
    try:
        ref = assemble(robot, plist[0])
        per = int(np.clip(CHUNK_ENTRIES // ref.n_dofs**2, 8, 512))
    except SolverError:  # the per-pose path raises it with its context
        ref, per = None, N
    for c0 in range(0, N, per):
        idx = np.arange(c0, min(c0 + per, N))
        chunk = [plist[i] for i in idx]
        try:
            ba = None if ref is None else assemble_batch(robot, chunk, ref if c0 == 0 else None)
        except Exception:  # noqa: BLE001 - any pose the kernels refuse: the per-pose path decides
            ba = None
        if ba is None or not ba.ok.any():
            parts.append((idx, None))
            continue
        Z, masters, _, ok = eliminate_batch(ba.C)
        ok &= ba.ok & np.all(np.isfinite(ba.K), axis=(1, 2)) & np.all(np.isfinite(ba.M), axis=(1, 2))
        good = np.flatnonzero(ok)
        if good.size:
            Zg = Z[good]
            Zt = np.swapaxes(Zg, 1, 2)
            K_r, M_r = Zt @ ba.K[good] @ Zg, Zt @ ba.M[good] @ Zg
            K_r = 0.5 * (K_r + np.swapaxes(K_r, 1, 2))
            M_r = 0.5 * (M_r + np.swapaxes(M_r, 1, 2))
            im = Zt @ np.swapaxes(ba.M[good], 1, 2) if with_inertia else None
            part = dict(M=M_r, K=K_r, Z=Zg, masters=masters[good],
                        gravity=np.einsum("nji,nj->ni", Zg, ba.F_gravity[good]),
                        wrench_map=np.swapaxes(Zg[:, :6], 1, 2), inertia_map=im)
            parts.append((idx[good], part))
            if assemblies is not None:
                for j in good:
                    views[idx[j]] = ba.view(int(j), chunk[j])
            labels = tuple(ba.ref.dof_labels())
        bad = np.flatnonzero(~ok)
        if bad.size:
            parts.append((idx[bad], None))
    pieces = []
    for idx, part in parts:
        if part is None:
            asms = [] if assemblies is not None else None
            m = matrices_loop(robot, [plist[i] for i in idx], with_inertia=with_inertia,
                              assemblies=asms)
            part = dict(M=m.M, K=m.K, Z=m.Z, masters=m.masters, gravity=m.gravity,
                        wrench_map=m.wrench_map, inertia_map=m.inertia_map)
            labels = m.dof_labels
            if asms is not None:
                for i, a in zip(idx, asms):
                    views[i] = a
        pieces.append((idx, part))
    n_r = {p["K"].shape[-1] for _, p in pieces}
    if len(n_r) > 1:
        raise SolverError("the constrained model changes size between poses "
                          f"({' and '.join(map(str, sorted(n_r)))} dof): matrices of one "
                          "layout are needed along a trajectory")
    order = np.argsort(np.concatenate([idx for idx, _ in pieces]), kind="stable")

    def merged(key):
        if pieces[0][1][key] is None:
            return None
        if len(pieces) == 1:  # already in pose order
            return pieces[0][1][key]
        return np.concatenate([p[key] for _, p in pieces], axis=0)[order]

    out = {k: merged(k) for k in ("M", "K", "Z", "masters", "gravity", "wrench_map", "inertia_map")}
    if not np.all(out["masters"][:, :6] == np.arange(6)):
        raise SolverError("the platform's six dof are not independent coordinates of the "
                          "constrained model at this pose (a rigid joint fixes them)")
    if assemblies is not None:
        assemblies.extend(views)
    M, K = out["M"], out["K"]
    C = None if lam is None else lam[0] * M + lam[1] * K
    coords = {}
    for name in getattr(plist[0], "coords", {}):
        coords[name] = np.array([float(p.coords[name]) for p in plist])
    cb = None if cb_modes is None else _craig_bampton(M, K, int(cb_modes))
    return Matrices(M=M, K=K, C=C, Z=out["Z"], masters=out["masters"], dof_labels=labels,
                    gravity=out["gravity"], wrench_map=out["wrench_map"], coordinates=coords,
                    damping=lam, cb=cb, inertia_map=out["inertia_map"])


#: entries of one dense (poses, n_full, n_full) array per batch of :func:`matrices` (8 bytes
#: each; a batch holds a few such arrays)
CHUNK_ENTRIES = 2_500_000


def matrices_loop(robot, poses, damping=None, *, cb_modes: int | None = None,
                  with_inertia: bool = False, assemblies: list | None = None) -> Matrices:
    """:func:`matrices` pose by pose (one full assembly and elimination each): the reference
    of the batched path, and its fallback."""
    from ..assembly import assemble
    from .modal import reduced_matrices

    lam = damping_coefficients(robot, damping)
    plist = _as_poses(robot, poses)
    Ms, Ks, Zs, ms, gs, ws, ims = [], [], [], [], [], [], []
    labels = None
    for p in plist:
        asm = assemble(robot, p)
        if assemblies is not None:
            assemblies.append(asm)
        elim, K_r, M_r = reduced_matrices(asm)
        Z = elim.Z.toarray()
        if labels is None:
            labels = tuple(asm.dof_labels())
        elif len(labels) != asm.n_dofs or K_r.shape[0] != Ms[0].shape[0]:
            raise SolverError("the constrained model changes size between poses "
                              f"({Ms[0].shape[0]} and {K_r.shape[0]} dof): matrices of one "
                              "layout are needed along a trajectory")
        if not np.array_equal(elim.masters[:6], np.arange(6)):
            raise SolverError("the platform's six dof are not independent coordinates of the "
                              "constrained model at this pose (a rigid joint fixes them)")
        Ms.append(M_r.toarray())
        Ks.append(K_r.toarray())
        Zs.append(Z)
        ms.append(elim.masters)
        gs.append(Z.T @ asm.F_gravity)
        ws.append(Z[:6].T)  # a wrench at the reference point loads the platform's six dof
        if with_inertia:
            ims.append(np.asarray((asm.M.T @ Z).T))
    M, K = np.stack(Ms), np.stack(Ks)
    C = None if lam is None else lam[0] * M + lam[1] * K
    coords = {}
    for name in getattr(plist[0], "coords", {}):
        coords[name] = np.array([float(p.coords[name]) for p in plist])
    cb = None if cb_modes is None else _craig_bampton(M, K, int(cb_modes))
    return Matrices(M=M, K=K, C=C, Z=np.stack(Zs), masters=np.stack(ms), dof_labels=labels,
                    gravity=np.stack(gs), wrench_map=np.stack(ws), coordinates=coords,
                    damping=lam, cb=cb, inertia_map=np.stack(ims) if with_inertia else None)
