"""Element verification table: cantilever statics and frequencies against closed forms.

:func:`element_verification` returns rows (:class:`VerificationRow`) comparing each beam
element kind with closed-form solutions of a clamped-free beam (clamped at x = 0):

* statics, one element: tip deflection under a tip force P, P L^3 / (3 E I) (plus
  P L / (kappa G A) for Timoshenko), tip rotation under a tip moment M, M L / (E I), axial
  P L / (E A) and twist T L / (G J);
* the first four bending natural frequencies, meshes of 8 and 16 elements, against the
  Euler-Bernoulli closed form omega_n = (beta_n L)^2 sqrt(E I / (rho A L^4)) with beta_n L
  the roots of cos(bL) cosh(bL) = -1 (1.8751, 4.6941, 7.8548, 10.9955, solved here to full
  precision). For Timoshenko that closed form is only the slender limit, so its rows use a
  slender rod (L/r = 10^4), and further rows compare the thick example tube with the
  Timoshenko frequency equation of the clamped-free beam (:func:`timoshenko_cantilever_frequencies`).

:func:`format_verification_table` renders the rows as text; the library never prints.
The example beam is the steel tube D = 108 mm, d = 92 mm, L = 0.5 m, E = 196 GPa, nu = 0.3,
rho = 7900 kg/m^3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from ..elements import beam_matrices, n_dofs, sections
from ..elements.sections import Section
from ..model.material import Material

__all__ = [
    "VerificationRow",
    "element_verification",
    "format_verification_table",
    "assemble_straight_beam",
    "cantilever_static",
    "cantilever_frequencies",
    "euler_bernoulli_cantilever_beta_l",
    "timoshenko_cantilever_frequencies",
]

#: beta_n L of the clamped-free Euler-Bernoulli beam to 4 decimals (the textbook values,
#: e.g. Blevins, Formulas for Natural Frequency and Mode Shape, table 8-1); refined below.
BETA_L_ROUNDED = (1.8751, 4.6941, 7.8548, 10.9955)


@dataclass(frozen=True)
class VerificationRow:
    """One comparison. ``closed_form`` and ``computed`` in SI (m, rad, rad/s)."""

    kind: str
    quantity: str
    closed_form: float
    computed: float
    relative_error: float
    n_elements: int
    note: str = ""


def euler_bernoulli_cantilever_beta_l(n_modes: int = 4) -> np.ndarray:
    """Roots beta_n L of cos(x) cosh(x) + 1 = 0 (clamped-free beam), to machine precision."""
    # cos x + 1/cosh x (the same roots, no overflow) changes sign exactly once in each
    # ((n - 1) pi, n pi): the root lies within 1/cosh of (n - 1/2) pi.
    f = lambda x: np.cos(x) + 1.0 / np.cosh(x)  # noqa: E731
    return np.array([brentq(f, (n - 1) * np.pi, n * np.pi, xtol=1e-15, rtol=1e-15)
                     for n in range(1, n_modes + 1)])


def assemble_straight_beam(kind: str, n_elements: int, length: float, section: Section,
                           material: Material, *, rotary_inertia: bool = False
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Global (K, M) of a straight beam along x of ``n_elements`` equal elements.

    Node i is at x = i L / n; global dof of node i are rows ``i*d .. i*d + d - 1`` with
    d = 6 (or 9 for curvature-18) in the element's per-node order. Dense; small meshes only.
    """
    Ke, Me = beam_matrices(kind, length / n_elements, section, material, rotary_inertia=rotary_inertia)
    d = n_dofs(kind) // 2
    size = (n_elements + 1) * d
    K = np.zeros((size, size))
    M = np.zeros((size, size))
    for e in range(n_elements):
        s = slice(e * d, e * d + 2 * d)
        K[s, s] += Ke
        M[s, s] += Me
    return K, M


def _free_dofs(kind: str, n_elements: int, subset: tuple[int, ...] | None = None) -> np.ndarray:
    """Dof kept after clamping node 0: its translations and rotations (not its curvatures,
    which are free at a clamped end where the bending moment is not zero)."""
    d = n_dofs(kind) // 2
    per_node = range(d) if subset is None else subset
    return np.array([i * d + p for i in range(n_elements + 1) for p in per_node
                     if not (i == 0 and p < 6)])


def cantilever_static(kind: str, n_elements: int, length: float, section: Section,
                      material: Material, tip_load) -> np.ndarray:
    """Tip displacement (u, v, w, rx, ry, rz) of a cantilever clamped at x = 0.

    ``tip_load``: (Fx, Fy, Fz, Mx, My, Mz) at the free end, element frame, N and N*m.
    """
    K, _ = assemble_straight_beam(kind, n_elements, length, section, material)
    d = n_dofs(kind) // 2
    f = np.zeros(K.shape[0])
    f[n_elements * d: n_elements * d + 6] = tip_load
    free = _free_dofs(kind, n_elements)
    x = np.zeros(K.shape[0])
    x[free] = scipy.linalg.solve(K[np.ix_(free, free)], f[free], assume_a="pos")
    return x[n_elements * d: n_elements * d + 6]


def cantilever_frequencies(kind: str, n_elements: int, length: float, section: Section,
                           material: Material, *, n_modes: int = 4, rotary_inertia: bool = False
                           ) -> np.ndarray:
    """First ``n_modes`` bending natural frequencies (rad/s) in the x-y plane (deflection v)."""
    K, M = assemble_straight_beam(kind, n_elements, length, section, material,
                                  rotary_inertia=rotary_inertia)
    # The planes, axial and torsion decouple for a straight beam; keep the x-y bending dof.
    plane = (1, 5, 8) if kind == "curvature-18" else (1, 5)
    keep = _free_dofs(kind, n_elements, plane)
    # Solve M x = mu K x (mu = 1/omega^2) and take the largest mu: the lowest modes are the
    # dominant ones there, so their relative accuracy is ~1e-12 instead of the
    # eps * omega_max^2 / omega_1^2 (up to 1e-8 for curvature-18 meshes) of K x = omega^2 M x.
    mu = scipy.linalg.eigh(M[np.ix_(keep, keep)], K[np.ix_(keep, keep)], eigvals_only=True)
    return np.sqrt(1.0 / mu[::-1][:n_modes])


def _timoshenko_determinant(omega: float, L, EI, kGA, rhoA, rhoI) -> float:
    """Clamped-free Timoshenko frequency determinant (scaled rows), zero at natural frequencies.

    Governing equations (harmonic motion, amplitude v, theta):
        kGA (v'' - theta') + rhoA omega^2 v = 0,
        EI theta'' + kGA (v' - theta) + rhoI omega^2 theta = 0.
    With exp(lambda x): kGA EI l^4 + (kGA r + m EI) l^2 + m (r - kGA) = 0 for
    m = rhoA omega^2, r = rhoI omega^2. For each root l^2 = mu the real basis pair f is
    (cosh, sinh)(sqrt(mu) x) or (cos, sin)(sqrt(-mu) x), with v = (kGA - r - EI mu) f and
    theta = kGA f'. Conditions: v(0) = theta(0) = 0; moment EI theta'(L) = 0 and shear
    force kGA (v' - theta)(L) = 0.
    """
    s, b = kGA, EI
    m, r = rhoA * omega**2, rhoI * omega**2
    p, q = (s * r + m * b) / (s * b), m * (r - s) / (s * b)
    disc = np.sqrt(p * p - 4.0 * q)
    rows = np.zeros((4, 4))
    for k, mu in enumerate(((-p + disc) / 2.0, (-p - disc) / 2.0)):
        V = s - r - b * mu
        a = np.sqrt(abs(mu))
        if mu > 0:
            f = (np.cosh, np.sinh)
            fd = (lambda x: a * np.sinh(a * x), lambda x: a * np.cosh(a * x))
            fdd = (lambda x: a * a * np.cosh(a * x), lambda x: a * a * np.sinh(a * x))
        else:
            f = (np.cos, np.sin)
            fd = (lambda x: -a * np.sin(a * x), lambda x: a * np.cos(a * x))
            fdd = (lambda x: -a * a * np.cos(a * x), lambda x: -a * a * np.sin(a * x))
        for j in range(2):
            c = 2 * k + j
            rows[0, c] = V * f[j](a * 0.0)
            rows[1, c] = s * fd[j](0.0)
            rows[2, c] = s * fdd[j](L)
            rows[3, c] = (V - s) * fd[j](L)
    rows /= np.abs(rows).max(axis=1, keepdims=True)
    return float(np.linalg.det(rows))


def timoshenko_cantilever_frequencies(length: float, section: Section, material: Material, *,
                                      n_modes: int = 4, rotary_inertia: bool = False) -> np.ndarray:
    """Exact bending frequencies (rad/s, x-y plane) of a clamped-free Timoshenko beam.

    Roots of the frequency equation of :func:`_timoshenko_determinant` (the classical
    result, e.g. Han, Benaroya & Wei, J. Sound Vib. 225 (1999) 935, "shear" model without
    rotary inertia, "Timoshenko" model with it), bracketed by a scan from below the
    Euler-Bernoulli fundamental. Valid below the second-spectrum cutoff sqrt(kGA / rhoI)
    when rotary inertia is included.
    """
    L = float(length)
    EI = material.E * section.Iz
    kGA = section.shear_factor_y * material.G * section.A
    rhoA = material.rho * section.A
    rhoI = material.rho * section.Iz if rotary_inertia else 0.0
    args = (L, EI, kGA, rhoA, rhoI)
    w_eb = euler_bernoulli_cantilever_beta_l(n_modes) ** 2 * np.sqrt(EI / (rhoA * L**4))
    upper = 1.2 * w_eb[-1]
    if rhoI > 0:
        upper = min(upper, 0.999 * np.sqrt(kGA / rhoI))
    grid = np.linspace(0.05 * w_eb[0], upper, 4000 * n_modes)
    vals = np.array([_timoshenko_determinant(w, *args) for w in grid])
    roots = []
    for i in np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:])):
        roots.append(brentq(_timoshenko_determinant, grid[i], grid[i + 1], args=args,
                            xtol=1e-13, rtol=1e-15))
        if len(roots) == n_modes:
            break
    if len(roots) < n_modes:
        raise RuntimeError("Timoshenko frequency scan found fewer roots than requested")
    return np.array(roots)


def _example() -> tuple[Section, Material, float]:
    sec = sections.tube(outer_diameter=0.108, inner_diameter=0.092)
    mat = Material(E=1.96e11, nu=0.3, rho=7900.0)
    return sec, mat, 0.5


def _rel(computed: float, exact: float) -> float:
    return abs(computed - exact) / abs(exact)


def element_verification(kinds: tuple[str, ...] = ("euler-bernoulli", "timoshenko", "curvature-18"),
                         meshes: tuple[int, ...] = (8, 16)) -> list[VerificationRow]:
    """Rows comparing every element kind with closed-form cantilever results."""
    sec, mat, L = _example()
    E, G, A, I, J = mat.E, mat.G, sec.A, sec.Iz, sec.J
    P, Mt = 1000.0, 100.0  # N, N*m: any value (linear); these are readable magnitudes
    rows: list[VerificationRow] = []
    beta_l = euler_bernoulli_cantilever_beta_l(4)
    for kind in kinds:
        shear = P * L / (sec.shear_factor_y * G * A) if kind == "timoshenko" else 0.0
        note = "P L^3/(3 E I) + P L/(kappa G A)" if kind == "timoshenko" else "P L^3/(3 E I)"
        cases = [
            ("tip deflection v, tip force Fy", (0, P, 0, 0, 0, 0), 1, P * L**3 / (3 * E * I) + shear, note),
            ("tip rotation rz, tip moment Mz", (0, 0, 0, 0, 0, Mt), 5, Mt * L / (E * I), "M L/(E I)"),
            ("tip axial u, tip force Fx", (P, 0, 0, 0, 0, 0), 0, P * L / (E * A), "P L/(E A)"),
            ("tip twist rx, tip torque Mx", (0, 0, 0, Mt, 0, 0), 3, Mt * L / (G * J), "T L/(G J)"),
        ]
        for quantity, load, idx, exact, cf in cases:
            tip = cantilever_static(kind, 1, L, sec, mat, load)
            rows.append(VerificationRow(kind, quantity, exact, float(tip[idx]),
                                        _rel(tip[idx], exact), 1, f"example tube, L = {L} m; {cf}"))
        if kind == "timoshenko":
            # The EB closed form is the slender limit only: a 0.2 mm steel wire of 0.5 m has
            # L/r = 10^4 and phi = 12 E I/(kappa G A L^2) = 3.5e-7, so shear lowers omega_n
            # by the order of phi (beta_n L)^2 / 24 (2e-6 for omega_4), below the
            # discretization error of these meshes.
            f_sec, f_L = sections.circle(diameter=2e-4), 0.5
            phi = 12 * mat.E * f_sec.Iz / (f_sec.shear_factor_y * mat.G * f_sec.A * f_L**2)
            f_note = (f"slender rod (0.2 mm wire, L = {f_L} m, L/r = 1e4, phi = {phi:.1e}): the EB closed "
                      "form is the slender limit; shear lowers omega_n by ~phi (beta_n L)^2/24")
        else:
            f_sec, f_L, f_note = sec, L, f"example tube, L = {L} m"
        w_exact = beta_l**2 * np.sqrt(E * f_sec.Iz / (mat.rho * f_sec.A * f_L**4))
        for n in meshes:
            w = cantilever_frequencies(kind, n, f_L, f_sec, mat)
            for k in range(4):
                rows.append(VerificationRow(kind, f"omega_{k + 1}, (beta L)^2 sqrt(EI/(rho A L^4)), "
                                            f"beta L = {BETA_L_ROUNDED[k]}", float(w_exact[k]), float(w[k]),
                                            _rel(w[k], w_exact[k]), n, f_note))
        if kind == "timoshenko":
            w_t = timoshenko_cantilever_frequencies(L, sec, mat)
            for n in meshes:
                w = cantilever_frequencies(kind, n, L, sec, mat)
                for k in range(4):
                    rows.append(VerificationRow(kind, f"omega_{k + 1}, Timoshenko frequency equation",
                                                float(w_t[k]), float(w[k]), _rel(w[k], w_t[k]), n,
                                                f"example tube (thick, L/r = {L / np.sqrt(I / A):.0f}); "
                                                "error ~ h^2: shear strain is constant per element"))
    return rows


def format_verification_table(rows: list[VerificationRow]) -> str:
    """Render rows as a fixed-width text table (one line per row, notes at the end)."""
    head = f"{'element':<16} {'n_el':>4}  {'quantity':<58} {'closed form':>13} {'computed':>13} {'rel. error':>10}"
    lines = ["Beam element verification: clamped-free beam vs closed forms", head, "-" * len(head)]
    notes: list[str] = []
    for r in rows:
        if r.note and r.note not in notes:
            notes.append(r.note)
        mark = f"[{notes.index(r.note) + 1}]" if r.note else ""
        lines.append(f"{r.kind:<16} {r.n_elements:>4}  {(r.quantity + ' ' + mark):<58} "
                     f"{r.closed_form:>13.6e} {r.computed:>13.6e} {r.relative_error:>10.2e}")
    lines.append("")
    lines += [f"[{i + 1}] {n}" for i, n in enumerate(notes)]
    return "\n".join(lines)
