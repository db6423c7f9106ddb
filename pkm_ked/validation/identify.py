"""Identification of what a paper leaves out, by least squares on published numbers.

The Sprint Z3 paper does not give the limb body's cross-sections (Fig. 5 omits them), the
centre of mass of the 178.65 kg it loads the platform with, nor the assembly branch. Table 2's
eps_px and xi_py depend on them; this module fits

* ``log_ei_scale``: log of a common factor s on both bending second moments (Iy, Iz) of the
  limb body's section (EI -> s EI; A and J kept), and
* ``com_z``: the height of the load's centre of mass above the platform centre B (platform
  frame w; an offset in the x-z plane is the only one that keeps the paper's mirror symmetry,
  and along x it has no moment under a load along x),

to (eps_px, xi_py), for each assembly branch. Two parameters, two numbers: the problem is
exactly determined, so there is no residual to speak of and no covariance; the uncertainty
stated is the sensitivity (the inverse Jacobian d parameter / d published number) times the
half unit of the last printed digit of each number, and the spread over the branch choice.

Why these two: with the load at B, every symmetric linear model gives
eps_px / xi_py = a fixed lever set by the geometry alone (the reactions are statically
determinate and the platform's compliant motion under F_x is along the limbs' constraint
forces; Castigliano): no stiffness can change it, so the published ratio can only be met by
moving the load (``com_z``) — see :func:`ratio_is_stiffness_independent`.

Functions build variants of a :class:`~pkm_ked.model.robot.Robot` with ``dataclasses.replace``;
:func:`write_identified_robot` writes the robot-file copy with the identified values and a
``source:`` block naming exactly what was fitted to what.
"""

from __future__ import annotations

import dataclasses as dc
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.robot import ElasticLink, Robot
from ..outputs import write_text

__all__ = ["vary", "other_branch", "IdentificationResult", "identify_sprint_z3",
           "write_identified_robot", "ratio_is_stiffness_independent"]


def vary(robot: Robot, *, ei_scale: float | None = None, ei_scale_y: float | None = None,
         ei_scale_z: float | None = None, section_scale: float | None = None,
         spring_scale: float | None = None, center_of_mass=None, mass: float | None = None,
         gravity=None) -> Robot:
    """A copy of ``robot`` with changed parameters.

    ``ei_scale``: factor on Iy and Iz of every elastic link's sections (``ei_scale_y`` /
    ``ei_scale_z`` one of them); ``section_scale``: factor on A, Iy, Iz and J (every beam
    stiffness); ``spring_scale``: factor on every joint spring; ``center_of_mass`` (platform
    frame, m), ``mass`` (kg) of the platform; ``gravity`` (base frame, m/s^2).
    """
    sy = (ei_scale or 1.0) * (ei_scale_y or 1.0) * (section_scale or 1.0)
    sz = (ei_scale or 1.0) * (ei_scale_z or 1.0) * (section_scale or 1.0)
    sa = section_scale or 1.0
    limbs = []
    for limb in robot.limbs:
        links = []
        for link in limb.links:
            if isinstance(link, ElasticLink) and (sy != 1.0 or sz != 1.0 or sa != 1.0):
                link = dc.replace(link, sections=tuple(
                    dc.replace(s, A=s.A * sa, Iy=s.Iy * sy, Iz=s.Iz * sz, J=s.J * sa)
                    for s in link.sections))
            links.append(link)
        joints = []
        for j in limb.joints:
            if spring_scale is not None:
                k = np.where(j.springs.spring, j.springs.stiffness * spring_scale, j.springs.stiffness)
                j = dc.replace(j, springs=dc.replace(j.springs, stiffness=k))
            joints.append(j)
        limbs.append(dc.replace(limb, links=tuple(links), joints=tuple(joints)))
    platform = robot.platform
    if center_of_mass is not None or mass is not None:
        platform = dc.replace(platform,
                              center_of_mass=platform.center_of_mass if center_of_mass is None
                              else np.asarray(center_of_mass, dtype=float),
                              mass=platform.mass if mass is None else float(mass))
    out = dc.replace(robot, limbs=tuple(limbs), platform=platform)
    if gravity is not None:
        out = dc.replace(out, gravity=np.asarray(gravity, dtype=float))
    return out


def other_branch(robot: Robot, p_z_home: float | None = None) -> Robot:
    """The Sprint Z3 robot on its other assembly branch: each prismatic joint's initial value
    mirrored about the home platform height (d -> 2 p_z - d) and each revolute joint's initial
    tilt negated, so the pose solver converges to the carriage on the other side of the
    platform. The file's joint limits (which contain its own branch's workspace) are dropped:
    this is the hypothetical other assembly."""
    if p_z_home is None:
        p_z_home = next(c.home for c in robot.pose_spec.independent if c.name == "p_z")
    limbs = []
    for limb in robot.limbs:
        joints = []
        for j in limb.joints:
            j = dc.replace(j, limits=(), cone=None)
            if j.type == "P" and j.initial:
                j = dc.replace(j, initial=(2 * p_z_home - j.initial[0],))
            elif j.type == "R" and j.initial:
                j = dc.replace(j, initial=(-j.initial[0],))
            joints.append(j)
        limbs.append(dc.replace(limb, joints=tuple(joints)))
    return dc.replace(robot, limbs=tuple(limbs), branch="the other branch (carriage beyond the platform)")


def _home_displacement(robot: Robot, coords: dict) -> np.ndarray:
    from ..solvers.static import solve_static

    pose = robot.pose(**coords)
    return solve_static(robot, pose).platform_displacement


def ratio_is_stiffness_independent(robot: Robot, coords: dict, factors=(0.25, 1.0, 4.0)) -> dict:
    """eps_px / xi_py at ``coords`` with the load at the platform centre, for the limb EI,
    every beam section and every spring scaled by ``factors``: the lever is the same for all
    (statically determinate reactions, symmetric limbs). Returns the levers (m) and their
    spread."""
    base = vary(robot, center_of_mass=[0.0, 0.0, 0.0])
    levers = {}
    for f in factors:
        for name, kw in (("ei", {"ei_scale": f}), ("sections", {"section_scale": f}),
                         ("springs", {"spring_scale": f})):
            d = _home_displacement(vary(base, **kw), coords)
            levers[f"{name} x{f:g}"] = float(d[0] / d[4])
    vals = np.array(list(levers.values()))
    return {"levers_m": levers, "spread_m": float(vals.max() - vals.min()),
            "lever_m": float(np.mean(vals))}


@dataclass
class IdentificationResult:
    """The fit of ``parameters`` (name -> value) to ``data`` (name -> published value)."""

    branch: str
    parameters: dict
    data: dict
    model: dict
    residual: dict
    jacobian: np.ndarray
    sensitivity: np.ndarray
    uncertainty: dict
    determined: str
    iterations: int
    robot: Robot = field(repr=False, default=None)
    notes: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"branch": self.branch, "parameters": self.parameters, "data": self.data,
                "model": self.model, "residual": self.residual,
                "jacobian": self.jacobian.tolist(), "parameter_names": list(self.parameters),
                "data_names": list(self.data), "sensitivity": self.sensitivity.tolist(),
                "uncertainty": self.uncertainty, "determined": self.determined,
                "iterations": self.iterations, "notes": self.notes}


#: published numbers of Table 2 used for the identification (SI), with half a unit of their
#: last printed digit
TABLE2_FIT = {"eps_px": (363.67e-6, 0.005e-6), "xi_py": (-3.0686e-4, 0.00005e-4)}


def _residual_text(residual: dict, key: str, unit: str) -> str:
    """A fit residual for the robot file: its value, or "0 to round-off" below 1e-12 of the
    target (where the digits printed would be those of the last bits of the solve, and the
    file would change with them)."""
    r = float(residual[key])
    if abs(r) <= 1e-12 * abs(TABLE2_FIT[key][0]):
        return f"0 {unit} to round-off (below 1e-12 of the target)"
    return f"{r:.1e} {unit}"


def _responses(robot: Robot, coords: dict, s: float, pose=None):
    """Platform displacement (6,) at the reference point under the gravity load at B and
    under its moment per metre of centre-of-mass height ((0, 0, 1 m) x F, platform w axis),
    for the limb EI scaled by ``s``: the compliance (inverse Cartesian stiffness) applied to
    both wrenches. Linear in the load, so the displacement for a centre of mass at height z is
    d0 + z d1."""
    from ..solvers.condense import cartesian_stiffness

    r = vary(robot, ei_scale=s, center_of_mass=[0.0, 0.0, 0.0])
    pose = r.pose(**coords) if pose is None else pose
    K = cartesian_stiffness(r, pose)
    F = r.platform.mass * np.asarray(r.gravity, dtype=float)
    M = np.cross(pose.R_base_platform[:, 2], F)
    d0 = np.linalg.solve(K, np.r_[F, 0.0, 0.0, 0.0])
    d1 = np.linalg.solve(K, np.r_[0.0, 0.0, 0.0, M])
    return d0, d1


def identify_sprint_z3(robot: Robot, *, coords: dict | None = None, data: dict | None = None,
                       mode: str = "com", bracket=(1e-3, 1e3)) -> IdentificationResult:
    """Fit the limb EI scale s and a height z to Table 2's eps_px and xi_py (exactly
    determined).

    ``mode="com"``: z is the load's centre of mass above B (platform w axis), displacements
    reported at B (the robot's reference point). ``mode="report_point"``: the load stays at B
    and z is the height above B of the point whose displacement the paper reports.

    Method: the response is linear in the load, so for a given s one condensation gives the
    displacement for every z (:func:`_responses`); xi_py (mode com) or eps_px (mode
    report_point) fixes z in closed form, and a bracketing root search in log s matches the
    other number. Roots with |z| > 10 m are rejected. The Jacobian of
    (eps_px, xi_py) with respect to (log s, z) is then taken by central differences; its
    inverse is the sensitivity, and with half a unit of the printed digits it bounds the
    parameters.
    """
    from scipy.optimize import brentq

    if mode not in ("com", "report_point"):
        raise ValueError(f"mode must be 'com' or 'report_point', not {mode!r}")
    coords = dict(coords or {"psi": 0.0, "theta": 0.0, "p_z": 0.875})
    data = dict(data or TABLE2_FIT)
    (e_t, e_h), (x_t, x_h) = data["eps_px"], data["xi_py"]
    pose = robot.pose(**coords)  # the section and the load do not change the pose
    cache: dict = {}

    def responses(log_s: float):
        if log_s not in cache:
            cache[log_s] = _responses(robot, coords, math.exp(log_s), pose)
        return cache[log_s]

    def displacement(log_s: float, z: float) -> np.ndarray:
        d0, d1 = responses(log_s)
        if mode == "com":
            return d0 + z * d1
        d = d0.copy()
        d[:3] += np.cross(d0[3:], [0.0, 0.0, z])
        return d

    def z_of(log_s: float) -> float:
        d0, d1 = responses(log_s)
        if mode == "com":
            # xi_py = x0 + z x1 = x_t; x1 is the rotational compliance times |F| x 1 m, never 0
            return float((x_t - d0[4]) / d1[4])
        # eps(P) = e0 + x0 z with the rotation x0 = x_t at the root
        return float((e_t - d0[0]) / d0[4])

    def g(log_s: float) -> float:
        if mode == "com":
            d = displacement(log_s, z_of(log_s))
            return d[0] / e_t - 1.0
        d0, _ = responses(log_s)
        return d0[4] / x_t - 1.0

    lo, hi = math.log(bracket[0]), math.log(bracket[1])
    grid = np.linspace(lo, hi, 7)
    vals = []
    for x in grid:
        try:
            vals.append(g(x))
        except Exception:  # noqa: BLE001 - a failed solve at an extreme scale
            vals.append(np.nan)
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if np.isfinite(fa) and np.isfinite(fb) and fa * fb < 0:
            x = brentq(g, a, b, xtol=1e-12, rtol=1e-12)
            if abs(g(x)) < 1e-9 and abs(z_of(x)) < 10.0:
                roots.append(x)
    notes = []
    if not roots:
        raise ValueError(f"no EI scale in [{bracket[0]:g}, {bracket[1]:g}] matches both eps_px and xi_py (|z| < 10 m) "
                         f"on branch {robot.branch!r}")
    if len(roots) > 1:
        notes.append(f"{len(roots)} roots in log s: {[math.exp(r) for r in roots]}; the first is kept")
    x_log_s = roots[0]
    z = z_of(x_log_s)
    f = displacement(x_log_s, z)
    J = np.zeros((2, 2))
    for k, h in enumerate((1e-4, 1e-4)):
        xp = np.array([x_log_s, z])
        xm = xp.copy()
        xp[k] += h
        xm[k] -= h
        dp, dm = displacement(*xp), displacement(*xm)
        J[:, k] = [(dp[0] - dm[0]) / (2 * h), (dp[4] - dm[4]) / (2 * h)]
    sens = np.linalg.inv(J)
    half = np.array([e_h, x_h])
    unc = np.abs(sens) @ half
    s = math.exp(x_log_s)
    zname = "com_z_m" if mode == "com" else "report_point_z_m"
    params = {"ei_scale": s, zname: z}
    uncertainty = {
        "ei_scale": float(s * unc[0]), zname: float(unc[1]),
        "basis": "exactly determined (2 parameters, 2 published numbers): no residual, no covariance; "
                 "bound = |d parameter / d number| x half a unit of the last printed digit, summed",
        "sensitivity_rows": ["d log(ei_scale)", f"d {zname}"],
        "sensitivity_cols": ["per m of eps_px", "per rad of xi_py"],
        "ei_scale_change_per_1pct_eps_px": float(s * sens[0, 0] * 0.01 * e_t),
        "ei_scale_change_per_1pct_xi_py": float(s * sens[0, 1] * 0.01 * x_t),
        f"{zname}_change_per_1pct_eps_px": float(sens[1, 0] * 0.01 * e_t),
        f"{zname}_change_per_1pct_xi_py": float(sens[1, 1] * 0.01 * x_t),
    }
    if mode == "com":
        r = vary(robot, ei_scale=s, center_of_mass=[0.0, 0.0, z])
    else:
        r = vary(robot, ei_scale=s, center_of_mass=[0.0, 0.0, 0.0])
    return IdentificationResult(
        branch=robot.branch, parameters=params, data={"eps_px": e_t, "xi_py": x_t},
        model={"eps_px": float(f[0]), "xi_py": float(f[4])},
        residual={"eps_px": float(f[0] - e_t), "xi_py": float(f[4] - x_t)}, jacobian=J,
        sensitivity=sens, uncertainty=uncertainty, determined="exactly determined (2 x 2)",
        iterations=len(cache), robot=r, notes=notes)


# --------------------------------------------------------------------------- robot file copy


def _fmt(x: float) -> str:
    return f"{x:.10g}"


def write_identified_robot(source_file: str | Path, out_file: str | Path, ident: IdentificationResult,
                           base_robot: Robot, *, alternatives: list[IdentificationResult] = ()) -> str:
    """Write a copy of ``source_file`` with the identified limb section (a ``general``
    section with s Iy, s Iz; A, J and the shear factors kept) and centre of mass, and a
    ``source:`` block that says what was fitted to what (the superseded assumptions on the
    same paths are removed). Round-trip YAML: the file's comments are kept. Returns the text."""
    import io

    from ruamel.yaml import YAML
    from ruamel.yaml.comments import CommentedMap, CommentedSeq
    from ruamel.yaml.scalarstring import FoldedScalarString

    src = Path(source_file)
    yaml = YAML()
    yaml.width = 100
    data = yaml.load(src.read_text())
    sec = next(l for l in base_robot.limbs[0].links if isinstance(l, ElasticLink)).sections[0]
    s = ident.parameters["ei_scale"]
    zc = ident.parameters["com_z_m"]
    u = ident.uncertainty
    section_name = next(iter(data["sections"]))
    new_sec = CommentedMap([("shape", "general"), ("A", f"{_fmt(sec.A)} m^2"), ("Iy", f"{_fmt(s * sec.Iy)} m^4"),
                            ("Iz", f"{_fmt(s * sec.Iz)} m^4"), ("J", f"{_fmt(sec.J)} m^4"),
                            ("shear_factor_y", float(_fmt(sec.shear_factor_y))),
                            ("shear_factor_z", float(_fmt(sec.shear_factor_z)))])
    new_sec.fa.set_flow_style()
    data["sections"][section_name] = new_sec
    com = CommentedSeq([0, 0, f"{_fmt(zc)} m"])
    com.fa.set_flow_style()
    data["platform"]["center_of_mass"] = com
    rel = src.as_posix()
    try:
        rel = src.resolve().relative_to(Path(__file__).resolve().parents[2]).as_posix()
    except ValueError:
        pass
    alt = "; ".join(f"{a.branch.split('(')[0].strip()}: {a.parameters}" for a in alternatives)
    entries = [
        (f"sections.{section_name}",
         f"general section: Iy and Iz of the assumed section ({sec.kind}) times ei_scale = {s:.6g} "
         f"(+- {u['ei_scale']:.2g}); A, J kept",
         f"IDENTIFIED by pkm_ked.validation.identify.identify_sprint_z3 (mode com): fitted, together with "
         f"platform.center_of_mass, to Table 2's eps_px = 363.67 um and xi_py = -3.0686e-4 rad at the home "
         f"pose (p_z = 875 mm, theta = psi = 0), on this file's branch. Exactly determined (2 parameters, "
         f"2 numbers): residuals {_residual_text(ident.residual, 'eps_px', 'm')} and "
         f"{_residual_text(ident.residual, 'xi_py', 'rad')}; the "
         f"+- is the effect of the printed digits only. These two numbers therefore do not count as "
         f"reproduced. Supersedes the assumed section of {rel}."),
        ("platform.center_of_mass",
         f"[0, 0, {zc:.6g} m] (+- {u['com_z_m']:.2g} m from the printed digits)",
         "IDENTIFIED with the limb section above, from the same two numbers. The paper gives no centre of "
         "mass; with the load at B every symmetric model has eps_px / xi_py fixed by the geometry (-1.352 m "
         "here, whatever the stiffnesses) against the paper's -1.1851 m, so only the load's height can "
         f"match both. Supersedes the assumed centre of mass B of {rel}." + (f" Alternatives: {alt}." if alt else "")),
    ]
    assumed = data["source"]["assumed"]
    keep = [a for a in assumed if a["path"] not in {p for p, _, _ in entries}]
    new = CommentedSeq()
    for path, value, reason in entries:
        new.append(CommentedMap([("path", path), ("value", value), ("reason", FoldedScalarString(reason))]))
    for a in keep:
        new.append(a)
    data["source"]["assumed"] = new
    data["name"] = str(data["name"]) + " (identified from Table 2)"
    buf = io.StringIO()
    yaml.dump(data, buf)
    header = (f"# GENERATED by `pkm-ked validate sprint-z3` (pkm_ked/validation/identify.py) from {rel}:\n"
              "# do not edit. The IDENTIFIED entries of source.assumed say what was fitted to what.\n")
    text = header + buf.getvalue()
    write_text(out_file, text)
    return text
