"""Quasi-static validation of the 5-DOF hybrid polishing robot (3UPS/UP manipulator).

Paper: *Rigid-flexible coupling dynamics analysis with joint clearance for a 5-DOF hybrid
polishing robot* (§2, §4, §6; Tables I–II). Only the
quasi-static part is validated here: at the start (t = 0) of the Eq. (38) trajectory, the
manipulator's deflection under the serial chain's weight and the polishing force, its
Cartesian stiffness and its joint reactions, with the checks of the validation notes that
apply to statics. The dynamic results (Figs. 10-13, motion-error bands) are only set beside
the static deflection as context.

Eq. (38) at t = 0: x = 300 cos(0) = 300 mm; y = 300 cos(0) as printed, read as
y = 300 sin(0.01 pi t) = 0 (the printed cos would make the platform move on a line, not the
circle the text describes: "moves in a circle"); z = 1100 mm; theta_5 = 0; theta_6 = 0.
The orbital and rotational phases theta_7, theta_8 at t = 0 are taken as 0.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass
from typing import ClassVar
from pathlib import Path

import numpy as np

from ..outputs import save_figure
from .status import CaseResult, Entry, Status, Tolerance

__all__ = ["CASE_DIR", "ROBOT_FILE", "run_polishing", "PolishingResult", "dh_chain", "trajectory",
           "equivalent_static_load", "format_report", "read_table2", "read_motion_errors"]

ROOT = Path(__file__).resolve().parents[2]
CASE_DIR = ROOT / "validation" / "polishing_5dof"
ROBOT_FILE = ROOT / "robots" / "polishing_5dof.yaml"
G = 9.81


def read_table2(path: Path | None = None) -> dict:
    """Table II as {symbol: SI value} (numbers only; the inertia matrices are kept as text)."""
    path = Path(path or CASE_DIR / "table2.csv")
    lines = [l for l in path.read_text().splitlines() if l.strip() and not l.startswith("#")]
    out = {}
    for row in csv.DictReader(lines):
        try:
            out[row["symbol"]] = float(row["si_value"])
        except ValueError:
            out[row["symbol"]] = row["si_value"]
    return out


def trajectory(t: float, *, y_reading: str = "sin") -> dict:
    """Eq. (38) in SI (m, rad): x, y, z of A and theta_5, theta_6. ``y_reading``: "sin" (the
    likely intended circle) or "cos" (as printed)."""
    x = 0.300 * math.cos(0.01 * math.pi * t)
    y = 0.300 * (math.sin(0.01 * math.pi * t) if y_reading == "sin" else math.cos(0.01 * math.pi * t))
    return {"x": x, "y": y, "z": 1.100, "theta_5": math.pi * t / 100.0,
            "theta_6": 2.0 * (math.pi / 2.0 - math.atan(1.0 / 3.0)) * math.sin(math.pi * t / 200.0)}


def _dh(alpha, a, theta, d) -> np.ndarray:
    """Modified (Craig) D-H: Rx(alpha) Tx(a) Rz(theta) Tz(d)."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0.0, a],
                     [st * ca, ct * ca, -sa, -sa * d],
                     [st * sa, ct * sa, ca, ca * d],
                     [0.0, 0.0, 0.0, 1.0]])


def dh_chain(theta5: float, theta6: float, theta7: float = 0.0, theta8: float = 0.0, *,
             d4: float, a6: float, d7: float) -> dict:
    """Frames 5..8 in frame 4 (platform frame at A) from Table I: {i: T_4_i (4, 4)}."""
    T45 = _dh(0.0, 0.0, theta5, d4)
    T56 = _dh(math.pi / 2, 0.0, theta6, 0.0)
    T67 = _dh(-math.pi / 2, a6, theta7, 0.0)
    T78 = _dh(0.0, 0.0, theta8, d7)
    T46 = T45 @ T56
    T47 = T46 @ T67
    return {5: T45, 6: T46, 7: T47, 8: T47 @ T78}


def equivalent_static_load(robot, pose, table2: dict, q: dict) -> dict:
    """The static part of Eqs. (4)-(5) at a pose: F_gri, F_ser = F_gri + sum(m) g, the polishing
    force's point N and moment about A, and the weight's moment about A with the centroids of
    the robot file (the paper does not give d_c*). Base frame, SI."""
    T = dh_chain(q["theta_5"], q["theta_6"], d4=table2["d_4"], a6=table2["a_6"], d7=table2["d_7"])
    R04 = np.asarray(pose.R_base_platform, dtype=float)
    pA = np.asarray(pose.p_base_reference, dtype=float)
    area = math.pi * table2["D_tool"] ** 2 / 4.0
    F_gri_mag = table2["P_gri"] * area
    e_z8 = R04 @ T[8][:3, 2]
    F_gri = -F_gri_mag * e_z8
    p_N = pA + R04 @ T[8][:3, 3]
    masses = {k: table2[k] for k in ("m_rot", "m_orb", "m_sec", "m_fir")}
    m_tot = sum(masses.values())
    g = np.asarray(robot.gravity, dtype=float)
    F_ser = F_gri + m_tot * g
    M_gri = np.cross(p_N - pA, F_gri)
    # weights at the payload centres of mass of the robot file (platform frame)
    M_g = np.zeros(3)
    for pl in robot.payloads:
        pc = np.asarray(pose.p_base_platform) + R04 @ np.asarray(pl.center_of_mass, dtype=float)
        M_g += np.cross(pc - pA, pl.mass * g)
    return {"F_gri_magnitude_N": F_gri_mag, "F_gri_N": F_gri, "p_N_base_m": p_N, "e_z8": e_z8,
            "masses_kg": masses, "m_total_kg": m_tot, "serial_weight_N": m_tot * float(np.linalg.norm(g)),
            "F_ser_N": F_ser, "M_gri_Nm": M_gri, "M_g_Nm": M_g, "M_ser_static_Nm": M_gri + M_g,
            "p_H_base_m": pA + R04 @ T[7][:3, 3], "p_P_base_m": pA + R04 @ T[5][:3, 3]}


@dataclass
class PolishingResult(CaseResult):
    CASE: ClassVar[str] = "polishing-5dof"


def _static_at(robot, q: dict, table2: dict):
    from ..solvers.condense import cartesian_stiffness
    from ..solvers.static import solve_static

    pose = robot.pose(x=q["x"], y=q["y"], z=q["z"])
    load = equivalent_static_load(robot, pose, table2, q)
    res = solve_static(robot, pose, gravity=True, wrench=np.r_[load["F_gri_N"], 0.0, 0.0, 0.0],
                       point=load["p_N_base_m"])
    K = cartesian_stiffness(robot, pose)
    return pose, load, res, K


def run_polishing(*, out_dir: Path | None = None, figures: bool = True, robot_file: Path | None = None,
                  progress=None, t_end: float | None = None, dt: float = 1e-3,
                  clearance_t_end: float | None = None) -> PolishingResult:
    """The quasi-static validation at t = 0 and, when ``t_end`` (s) is given, the dynamic one
    along Eq. (38) over [0, t_end] at step ``dt`` (:mod:`.polishing_dynamics`: Figs. 10-11,
    their verdicts as ``fig11.*`` entries, the claims in ``sections["dynamics"]``); when
    ``clearance_t_end`` (s) is given, the first ``clearance_t_end`` s without and with joint
    clearance (:mod:`.polishing_clearance`: Figs. 12-13, ``sections["clearance"]``)."""
    from ..solvers.static import solve_static
    from ..topology import load_robot

    say = progress or (lambda m: None)
    t0 = time.time()
    out_dir = Path(out_dir or Path.cwd() / "validation" / CASE_DIR.name)  # never the installed tree
    robot_file = Path(robot_file or ROBOT_FILE)
    robot = load_robot(str(robot_file))
    t2 = read_table2()
    q = trajectory(0.0, y_reading="sin")
    pose, load, res, K = _static_at(robot, q, t2)
    say("polishing-5dof: static solve at t = 0 done")
    C = np.linalg.inv(K)
    # cross-check: the compliance applied to the platform wrench of the external force alone
    W = np.r_[load["F_gri_N"], np.cross(load["p_N_base_m"] - pose.p_base_reference, load["F_gri_N"])]
    r_w = solve_static(robot, pose, gravity=False, wrench=np.r_[load["F_gri_N"], 0, 0, 0], point=load["p_N_base_m"])
    k_check = float(np.linalg.norm(C @ W - r_w.platform_displacement) / np.linalg.norm(r_w.platform_displacement))
    # the printed cos reading, for sensitivity
    q_cos = trajectory(0.0, y_reading="cos")
    pose_c, load_c, res_c, K_c = _static_at(robot, q_cos, t2)
    # the payload weight as the library applies it
    payload_mass = sum(p.mass for p in robot.payloads)
    g = float(np.linalg.norm(robot.gravity))
    entries = [
        Entry(id="polishing.F_gri", paper=20e3 * math.pi * 0.010**2 / 4.0, model=float(np.linalg.norm(load["F_gri_N"])),
              status=Status.NOT_REPRODUCED, unit="N", label="polishing force P_gri pi D_tool^2 / 4 (Eq. (4))",
              evidence={"why": "an input check, not an independent prediction: Eq. (4) on P_gri and D_tool as "
                                "the library reads them from table2.csv (units kPa, mm), against the "
                                "validation notes' 1.5708 N; the force is the one the solve applies at N",
                        "paper": "Eq. (4) with Table II: P_gri = 20 kPa, D_tool = 10 mm (read from table2.csv)",
                        "model": "the force the solve applies at N, along -e_z8",
                        "point_N_base_m": load["p_N_base_m"], "direction_e_z8": load["e_z8"]}),
        Entry(id="polishing.serial_weight", paper=137.661 * G, model=payload_mass * g, status=Status.NOT_REPRODUCED,
              unit="N", label="serial chain's weight (m_rot + m_orb + m_sec + m_fir) g",
              evidence={"why": "Table II masses x 9.81 vs the robot file's payloads as the library loads them","paper": "Table II masses 1.536 + 19.015 + 45.449 + 71.661 = 137.661 kg, g = 9.81 m/s^2",
                        "model": f"payloads of {robot_file.name}: {[(p.name, p.mass) for p in robot.payloads]}",
                        "table2_sum_kg": load["m_total_kg"]}),
    ]
    tol = Tolerance(rtol=1e-9, atol=0.0, why="exact arithmetic on the paper's data")
    for e in entries:
        e.status = Status.REPRODUCED if tol.accepts(e.model, e.paper) else Status.NOT_REPRODUCED
        e.evidence["tolerance"] = tol.text(e.unit)
    F = load["F_ser_N"]
    ratio = float(abs(F[2]) / max(abs(F[0]), abs(F[1]), 1e-300))
    entries.append(Entry(id="polishing.F_ser_z_dominant", paper=1.0, model=ratio,
                         status=Status.REPRODUCED if ratio > 10.0 else Status.NOT_REPRODUCED, unit="-",
                         zero_level=math.inf,
                         label="|F_ser,z| / max(|F_ser,x|, |F_ser,y|) at t = 0 (paper: z much greater)",
                         evidence={"why": "F_ser of Eq. (4) at t = 0: z is the weight, x the tilted polishing force",
                                   "statement": "Section 6: 'the equivalent force in the z-axis is much greater than "
                                                "that in the x-axis and y-axis'", "F_ser_N": F,
                                   "criterion": "ratio > 10 (the paper's 'much greater'; 'paper' = 1 is the boundary "
                                                "of 'greater')"}))
    d = res.platform_displacement
    bands = read_motion_errors()
    context = []
    for name, k in (("position error x", 0), ("position error y", 1), ("position error z", 2),
                    ("angle error x", 3), ("angle error y", 4), ("angle error z", 5)):
        lo, hi = bands[name]
        half = max(abs(lo), abs(hi))
        context.append({"quantity": name, "band_min": lo, "band_max": hi, "static_t0": float(d[k]),
                        "within_band": bool(lo <= d[k] <= hi),
                        "within_factor_3": bool(abs(d[k]) <= 3 * half)})
    sections = {
        "pose": {"trajectory_t0": q, "coords": pose.coords, "branch": pose.branch,
                 "y_reading": "sin (the printed cos is taken as a typo: the text says the reference point moves in a circle)"},
        "load": load,
        "displacement": {"platform_displacement": d, "units": ["m", "m", "m", "rad", "rad", "rad"],
                         "equilibrium_residual_N": res.equilibrium_residual,
                         "max_body_residual_N": res.max_body_residual,
                         "applied_wrench_on_platform": res.applied_wrench},
        "stiffness": {"K": K, "diag": np.diag(K), "eig_translation_N_per_m": np.linalg.eigvalsh(K[:3, :3]),
                      "eig_rotation_Nm_per_rad": np.linalg.eigvalsh(K[3:, 3:]),
                      "compliance_check_rel": k_check},
        "reactions": {k: {"force": r.force, "moment": r.moment, "|F|": float(np.linalg.norm(r.force)),
                          "|M|": float(np.linalg.norm(r.moment))} for k, r in res.reactions.items()},
        "cos_reading": {"coords": pose_c.coords, "platform_displacement": res_c.platform_displacement,
                        "F_ser_N": load_c["F_ser_N"]},
        "context_bands": context,
        "dynamic_hint": {
            "orbital_gyroscopic_moment_Nm": float((12 * math.pi) ** 2 * math.hypot(0.011, 0.010)),
            "note": "omega_orb^2 x the orbital component's products of inertia (0.011, 0.010 kg*m^2): the "
                    "steady moment of Eq. (5)'s omega x I omega term, rotating at 6 Hz in the base frame; "
                    "left to the dynamic validation"},
        "assumptions": _assumptions(robot),
    }
    figs = []
    if figures:
        figs = [_plot(sections, out_dir)]
    if t_end is not None:
        entries += _dynamics(sections, figs, out_dir=out_dir, figures=figures, robot_file=robot_file,
                             t_end=t_end, dt=dt, say=say)
    if clearance_t_end is not None:
        from .polishing_clearance import run_clearance
        from .polishing_clearance_report import plot_clearance

        say(f"polishing-5dof: Eq. (38) with joint clearance, {clearance_t_end:g} s at dt = {dt:g} s")
        res_c, ds_el, ds_cl = run_clearance(clearance_t_end, dt, robot_file=robot_file)
        sections["clearance"] = res_c
        if figures:
            figs.append(plot_clearance(ds_el, ds_cl, out_dir))
    say("polishing-5dof: done")
    return PolishingResult(entries=entries, sections=sections, figures=figs,
                           timings={"total": time.time() - t0})


def _dynamics(sections, figs, *, out_dir, figures, robot_file, t_end, dt, say) -> list:
    """Run the dynamic validation into ``sections["dynamics"]`` (and its figures into
    ``figs``); returns the Fig. 11 verdicts as entries."""
    from .polishing_dynamics import run
    from .polishing_dynamics_report import plot_figures

    say(f"polishing-5dof: KED along Eq. (38), {t_end:g} s at dt = {dt:g} s")
    res, ds = run(t_end, dt, robot_file=robot_file)
    if figures:
        figs += plot_figures(ds, out_dir)
    res.pop("_windows")
    sections["dynamics"] = res
    out = []
    for k, v in res["fig11"].items():
        out.append(Entry(
            id="fig11." + k.replace(" ", "_"), paper=v["band_amplitude"], model=v["amplitude"],
            status=Status.REPRODUCED if v["verdict"] == "consistent" else Status.NOT_REPRODUCED,
            unit="m" if "position" in k else "rad", label=f"Fig. 11 {k} error amplitude over {t_end:g} s",
            evidence={"why": f"half range over {t_end:g} s vs the band's: ratio {v['ratio']:.3g} "
                             "(factor-of-three rule)",
                      "tolerance": "1/3 <= model / paper <= 3 (validation notes: geometry assumed)",
                      "band": v["band"], "range": [v["min"], v["max"]], "ratio": v["ratio"]}))
    return out


def read_motion_errors() -> dict:
    """The published motion-error bands (motion_errors.csv): {quantity: (si_min, si_max)}."""
    lines = [l for l in (CASE_DIR / "motion_errors.csv").read_text().splitlines() if l.strip() and not l.startswith("#")]
    return {r["quantity"]: (float(r["si_min"]), float(r["si_max"])) for r in csv.DictReader(lines)}


def _assumptions(robot) -> list:
    out = [{"path": a.get("path") if isinstance(a, dict) else getattr(a, "path", ""),
            "value": a.get("value") if isinstance(a, dict) else getattr(a, "value", ""),
            "reason": a.get("reason") if isinstance(a, dict) else getattr(a, "reason", "")}
           for a in (robot.source.get("assumed", []) if isinstance(robot.source, dict) else [])]
    out += [
        {"path": "validation: trajectory", "value": "t = 0 of Eq. (38), y = 300 sin(0.01 pi t) mm",
         "reason": "the printed y = 300 cos(0.01 pi t) would move A on a straight line, the text says a circle"},
        {"path": "validation: theta_7, theta_8", "value": "0 at t = 0",
         "reason": "the orbital and rotational phases are not given; they do not change the polishing force, "
                   "which is along the rotation axes (parallel, Section 6)"},
        {"path": "validation: polishing force", "value": "-P_gri pi D_tool^2 / 4 e_z8 at N (origin of frame 8)",
         "reason": "Eq. (4); the tool contact point is not given: N (Table I with Table II's d_4, a_6, d_7)"},
        {"path": "validation: load", "value": "quasi-static: weights (platform, payloads, the legs' own elements) + F_gri",
         "reason": "the inertia terms M_I of Eq. (5) and the platform's accelerations belong to the dynamic part"},
    ]
    return out


def _plot(sections: dict, out_dir: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    ctx = sections["context_bands"]
    names = [c["quantity"].replace(" error", "") for c in ctx]
    vals = [abs(c["static_t0"]) for c in ctx]
    floor = 1e-10
    zero = [v < 1e-15 for v in vals]
    vals = [floor if z else v for v, z in zip(vals, zero)]
    bands = [max(abs(c["band_min"]), abs(c["band_max"])) for c in ctx]
    x = np.arange(len(names))
    a1.bar(x - 0.2, vals, 0.4, label="|static deflection| at t = 0 (model)")
    a1.bar(x + 0.2, bands, 0.4, label="published dynamic band (half width)")
    a1.set_yscale("log")
    a1.set_ylim(floor, 1e-3)
    for xi, z in zip(x, zero):
        if z:
            a1.text(xi - 0.2, floor * 2, "0 (sym.)", rotation=90, fontsize=7, ha="center", va="bottom")
    a1.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
    a1.set_ylabel("m or rad")
    a1.legend(fontsize=7)
    a1.set_title("Deflection of A vs the paper's motion-error bands (context)", fontsize=9)
    rea = sections["reactions"]
    keys = list(rea)
    a2.barh(np.arange(len(keys)), [rea[k]["|F|"] for k in keys])
    a2.set_yticks(np.arange(len(keys)), keys, fontsize=7)
    a2.set_xlabel("|force| N")
    a2.set_title("Joint reactions at t = 0 (robots/polishing_5dof.yaml)", fontsize=9)
    fig.tight_layout()
    path = Path(out_dir) / "static_t0.png"
    save_figure(fig, path, dpi=90)
    plt.close(fig)
    return path


def format_report(result: PolishingResult) -> str:
    from .report import entries_table, fmt

    s = result.sections
    ld = s["load"]
    d = s["displacement"]["platform_displacement"]
    K = s["stiffness"]["K"]
    dyn = s.get("dynamics")
    lines = [
        "# 5-DOF hybrid polishing robot (3UPS/UP) — validation report"
        + (" (quasi-static and dynamic)" if dyn else " (quasi-static)"),
        "",
        "Paper: *Rigid–flexible coupling dynamics analysis with joint clearance for a 5-DOF hybrid polishing "
        "robot*: §2 (description and coordinate systems, Table I D-H parameters), §4 (rigid–flexible model of "
        "the parallel module, Table II structure parameters), §6 (dynamic simulation: the motion-error bands). "
        "Tables as CSV beside this file "
        "(`table1.csv` D-H, `table2.csv` structure parameters, `motion_errors.csv` the published error bands). "
        "Model: **`robots/polishing_5dof.yaml`** (every value the paper does not give is an assumption listed "
        "in its `source:` block, repeated in §7). Solver: `pkm_ked.solvers.static.solve_static`, stiffness "
        "`pkm_ked.solvers.condense.cartesian_stiffness`.",
        "",
        "Scope: the **quasi-static** state at the start (t = 0) of the Eq. (38) trajectory under the weights and "
        "the polishing force (§2–4), and "
        + (f"the **dynamics** along Eq. (38) over {dyn['t_end_s']:g} s: Figs. 10–11 (§5). " if dyn else
           "not the dynamics (run with `--t-end 0`). ")
        + (f"and the first {s['clearance']['t_end_s']:g} s without and with joint clearance: Figs. 12–13 (§6). "
           if s.get("clearance") else "")
        + "Eq. (38) prints y = 300 cos(0.01πt); read here as **y = 300 sin(0.01πt)** (with "
        "cos the reference point would move on a straight line, the text says a circle), so at t = 0: "
        f"A = ({fmt(s['pose']['trajectory_t0']['x'])}, {fmt(s['pose']['trajectory_t0']['y'])}, "
        f"{fmt(s['pose']['trajectory_t0']['z'])}) m, θ5 = θ6 = 0 (θ7, θ8 = 0 assumed).",
        "",
        "## 1. Verdicts",
        "",
        entries_table(result.entries),
        "",
        "## 2. Load at t = 0 (base frame B-xyz, SI)",
        "",
        f"- Polishing force F_gri = −P_gri π D_tool²/4 e_z8 = {fmt(ld['F_gri_magnitude_N'])} N along −e_z8 = "
        f"`{[round(float(v), 6) for v in ld['F_gri_N']]}` N at N = `{[round(float(v), 5) for v in ld['p_N_base_m']]}` m "
        "(Table I with d_4 = 0.432 m, a_6 = 0.228 m, d_7 = 0.020 m).",
        f"- Serial chain: {fmt(ld['m_total_kg'])} kg, weight {fmt(ld['serial_weight_N'])} N; F_ser = F_gri + Σm g = "
        f"`{[round(float(v), 4) for v in ld['F_ser_N']]}` N (Eq. (4)).",
        f"- Static moment about A: M_gri = `{[round(float(v), 5) for v in ld['M_gri_Nm']]}` N·m, M_g (the centroids of "
        f"the robot file's serial chain at rest) = `{[round(float(v), 3) for v in ld['M_g_Nm']]}` N·m. The inertial M_I of Eq. (5) is "
        f"left out (dynamic): the orbital component's products of inertia alone give a steady ω×Iω of "
        f"{fmt(s['dynamic_hint']['orbital_gyroscopic_moment_Nm'])} N·m rotating at 6 Hz.",
        f"- Everything the solve applies to the platform (platform 30 kg, payloads, F_gri), about A: "
        f"`{[round(float(v), 3) for v in s['displacement']['applied_wrench_on_platform']]}`; the legs' own weights act on "
        "their elements.",
        "",
        "## 3. Deflection, stiffness, reactions",
        "",
        f"Pose solved: {s['pose']['coords']} ({s['pose']['branch']}).",
        "",
        "Platform displacement at A (m, rad, base frame): `" + ", ".join(fmt(x) for x in d) + "`; equilibrium "
        f"residual {fmt(s['displacement']['equilibrium_residual_N'])} N, largest body residual "
        f"{fmt(s['displacement']['max_body_residual_N'])} N.",
        "",
        "Cartesian stiffness at A (rows/columns dx dy dz rx ry rz; N/m, N/rad, N·m/rad):",
        "",
        "```",
        *["  " + " ".join(f"{v:>11.4e}" for v in row) for row in K],
        "```",
        "",
        f"Eigenvalues, translational block: `{[fmt(v) for v in s['stiffness']['eig_translation_N_per_m']]}` N/m; "
        f"rotational block: `{[fmt(v) for v in s['stiffness']['eig_rotation_Nm_per_rad']]}` N·m/rad. Check: K⁻¹ "
        f"applied to the polishing force's wrench equals the solver's displacement to {fmt(s['stiffness']['compliance_check_rel'])} "
        "(relative).",
        "",
        "| joint | F_x | F_y | F_z | M_x | M_y | M_z | abs F (N) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
        *[f"| {k} | " + " | ".join(fmt(float(x), 4) for x in np.r_[v['force'], v['moment']]) + f" | {fmt(v['|F|'])} |"
          for k, v in s["reactions"].items()],
        "",
        "Reactions: the wrench each joint's base-side body exerts on its platform-side body, at the joint centre, "
        "base frame (N, N·m).",
        "",
        f"Printed-cos reading (A at {[round(v, 4) for v in s['cos_reading']['coords'].values()][:3]}): displacement `"
        + ", ".join(fmt(x) for x in s["cos_reading"]["platform_displacement"]) + "`.",
        "",
        "## 4. Context: the published motion errors (dynamic, whole trajectory)",
        "",
        "Not verdicts (those are §5's): the paper's bands come from the dynamic model along the whole trajectory; "
        "here they are set beside the static deflection at t = 0. With the missing geometry assumed, agreement within a factor of "
        "three is what can be expected (validation notes).",
        "",
        "| quantity | published band | static deflection at t = 0 | within band | within ×3 |",
        "|---|---|---:|---|---|",
        *[f"| {c['quantity']} | {fmt(c['band_min'])} … {fmt(c['band_max'])} | {fmt(c['static_t0'])} | "
          f"{'yes' if c['within_band'] else 'no'} | {'yes' if c['within_factor_3'] else 'no'} |" for c in s["context_bands"]],
        "",
        f"Ordering: |dz| / max(|dx|, |dy|) = {fmt(abs(d[2]) / max(abs(d[0]), abs(d[1])))} for the static deflection "
        "(the paper's dynamic errors: z about 0.2 of x, y).",
        "",
        "![static deflection and reactions](static_t0.png)",
        "",
        *(_dynamic_section(dyn) if dyn else ["## 5. Dynamics", "", "Not run (`--t-end 0`).", ""]),
        *(_clearance_section(s["clearance"]) if s.get("clearance") else
          ["## 6. Joint clearance: Figs. 12–13", "", "Not run (`--clearance-t-end 0`).", ""]),
        "## 7. Assumptions",
        "",
        *[f"- `{a['path']}`: {a['value']} — {' '.join(str(a['reason']).split())}" for a in s["assumptions"]],
        "",
    ]
    return "\n".join(lines)


def _dynamic_section(dyn: dict) -> list:
    from .polishing_dynamics_report import format_markdown

    text = format_markdown(dyn).replace("## Dynamics along", "## 5. Dynamics along", 1)
    return text.splitlines() + [""]


def _clearance_section(res: dict) -> list:
    from .polishing_clearance_report import format_clearance_markdown

    text = format_clearance_markdown(res).replace("## Joint clearance", "## 6. Joint clearance", 1)
    return text.splitlines() + [""]
