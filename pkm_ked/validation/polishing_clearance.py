"""The polishing robot with joint clearance: Figs. 12-13 of the paper (Section 6, Table IV).

The first ``t_end`` s (the paper's 0.2 s) of Eq. (38) twice: elasticity only (the linear KED,
Fig. 12) and elasticity plus every Table IV bearing clearance of the robot file
(``pk.simulate(..., clearance=True)``, Fig. 13), and their difference. The paper's claims about
it are checked one by one with the numbers that decide them; where the model contradicts them,
:func:`lever_decomposition` shows where the difference comes from: the platform's rotation
inside the legs' plays, carried to the reference point A by the UP chain fixed to the
platform (its base Hooke joint at the base origin).
"""

from __future__ import annotations

import numpy as np

__all__ = ["DEFAULT_T_END", "run_clearance", "evaluate_clearance", "lever_decomposition"]

#: the paper's clearance run: "the first 0.2 s of the simulation motion time"
DEFAULT_T_END = 0.2
AXES = "xyz"


def lever_decomposition(robot, ds_el, ds_cl) -> dict:
    """The translation difference at A (with minus without clearance) against the rigid
    rotation of the UP chain about its base joint: d_rot = dtheta x (p_A - p_U), dtheta the
    platform's rotation difference, p_U the centre limb's first joint. At t = 0 (the static
    take-up of the plays) and as the largest over the run. SI, base frame."""
    from .polishing import trajectory

    centre = next(lb for lb in robot.limbs if lb.name == "center")
    q = trajectory(0.0)
    pose = robot.pose(x=q["x"], y=q["y"], z=q["z"])
    p_U = np.asarray(next(ls for ls in pose.limbs if ls.name == centre.name).joints[0].p_base, float)
    r = np.asarray(pose.p_base_reference, float) - p_U
    dtr = ds_cl.platform_translation.values - ds_el.platform_translation.values
    drot = ds_cl.platform_rotation.values - ds_el.platform_rotation.values
    pred = np.cross(drot, r)
    return {"lever_m": r, "lever_length_m": float(np.linalg.norm(r)),
            "dtheta_t0_rad": drot[0], "d_t0_m": dtr[0], "d_rot_t0_m": pred[0],
            "share_t0": [float(pred[0, i] / dtr[0, i]) if dtr[0, i] != 0 else None for i in range(3)],
            "residual_max_m": np.abs(dtr - pred).max(axis=0)}


def _stats(x) -> dict:
    return {"mean": float(x.mean()), "min": float(x.min()), "max": float(x.max()),
            "ptp": float(np.ptp(x)), "max_abs": float(np.abs(x).max())}


def evaluate_clearance(ds_el, ds_cl, robot=None) -> dict:
    """The Figs. 12-13 comparison: per axis the position errors without and with clearance and
    their difference (m), the clearance run's statistics, the paper's claims."""
    t = ds_el.time.values
    el, cl = ds_el.platform_translation.values, ds_cl.platform_translation.values
    d = cl - el
    out = {"t_end_s": float(t[-1]), "dt_s": float(ds_cl.attrs["dt_s"]),
           "save_every_s": float(t[1] - t[0]), "n_bearings": int(ds_cl.sizes["bearing"]),
           "axes": {c: {"elastic": _stats(el[:, i]), "clearance": _stats(cl[:, i]),
                        "difference": {**_stats(d[:, i]), "t0": float(d[0, i])}}
                    for i, c in enumerate(AXES)}}
    a = ds_cl.attrs
    out["run"] = {k: (a[k].item() if hasattr(a[k], "item") else a[k]) for k in (
        "method", "steps", "rejected", "rejected_error", "rejected_onset", "impacts",
        "step_min_s", "step_mean_s", "step_max_s", "interior_modes", "cutoff_hz", "rtol",
        "atol_m", "initial")}
    fr, fa = ds_cl.bearing_force_radial.values, ds_cl.bearing_force_axial.values
    out["bearings"] = [{"name": str(n), "radial_clearance_m": float(cr), "axial_clearance_m": float(ca),
                        "impacts_radial": int(ir), "impacts_axial": int(ia),
                        "contact_fraction_radial": float(cfr), "contact_fraction_axial": float(cfa),
                        "force_radial_max_N": float(fr[:, j].max()), "force_radial_ptp_N": float(np.ptp(fr[:, j])),
                        "force_axial_ptp_N": float(np.ptp(fa[:, j]))}
                       for j, (n, cr, ca, ir, ia, cfr, cfa) in enumerate(zip(
                           ds_cl.bearing.values, ds_cl.radial_clearance.values,
                           ds_cl.axial_clearance.values, ds_cl.impacts_radial.values,
                           ds_cl.impacts_axial.values, ds_cl.contact_fraction_radial.values,
                           ds_cl.contact_fraction_axial.values))]
    F = ds_el.wrench_force.values
    M = ds_el.wrench_moment.values
    out["wrench"] = {"F_max_abs_N": np.abs(F).max(axis=0), "M_max_abs_Nm": np.abs(M).max(axis=0),
                     "F_norm_mean_N": float(np.linalg.norm(F, axis=1).mean())}
    if robot is not None:
        out["lever"] = lever_decomposition(robot, ds_el, ds_cl)
    out["claims"] = _claims(out)
    return out


def _claims(r: dict) -> list:
    ax, C = r["axes"], []

    def add(claim, computed, criterion, holds):
        C.append({"claim": claim, "computed": computed, "criterion": criterion, "holds": bool(holds)})

    um = lambda x: f"{x * 1e6:.4g} µm"  # noqa: E731
    ratio = {c: ax[c]["difference"]["max_abs"] / ax[c]["elastic"]["max_abs"] for c in AXES}
    lev = r.get("lever")
    why = ""
    if lev:
        why = (f"; at t = 0 the platform's rotation difference ({', '.join(f'{v * 1e6:.4g}' for v in lev['dtheta_t0_rad'])}) "
               f"µrad times the {lev['lever_length_m']:.3g} m lever from the UP chain's base joint to A gives "
               f"{', '.join(um(v) for v in lev['d_rot_t0_m'])} of the difference {', '.join(um(v) for v in lev['d_t0_m'])} "
               "(section 'where the difference comes from')")
    add("Fig. 13: the position error is mainly the elastic deformation's, its trend similar to "
        "elasticity only",
        "largest |difference| / largest |elastic error|: " + ", ".join(
            f"{c} {um(ax[c]['difference']['max_abs'])} / {um(ax[c]['elastic']['max_abs'])} = {ratio[c]:.3g}"
            for c in AXES) + why, "ratio < 1 on x, y and z", all(v < 1 for v in ratio.values()))
    osc = {c: ax[c]["difference"]["ptp"] for c in AXES}
    add("Fig. 13: the joint clearances lead to a small-amplitude oscillation of the error",
        f"{r['run']['impacts']} contact onsets; peak-to-peak of the difference: " + ", ".join(
            f"{c} {um(osc[c])} (elastic error up to {um(ax[c]['elastic']['max_abs'])})" for c in AXES),
        "an oscillation (contact onsets > 0) whose peak-to-peak is below the elastic error on x, y, z",
        r["run"]["impacts"] > 0 and all(osc[c] < ax[c]["elastic"]["max_abs"] for c in AXES))
    mx = {c: ax[c]["clearance"]["max_abs"] for c in AXES}
    add("Fig. 13: the x error is larger than the y and z errors",
        "largest |error| with clearance: " + ", ".join(f"{c} {um(mx[c])}" for c in AXES)
        + "; elasticity only: " + ", ".join(f"{c} {um(ax[c]['elastic']['max_abs'])}" for c in AXES),
        "x > y and x > z (with clearance)", mx["x"] > mx["y"] and mx["x"] > mx["z"])
    w = r["wrench"]
    add("Fig. 13 text: the equivalent force and moment along x are relatively large in this time",
        f"largest |F| x {w['F_max_abs_N'][0]:.4g}, y {w['F_max_abs_N'][1]:.4g} N; largest |M| x "
        f"{w['M_max_abs_Nm'][0]:.4g}, y {w['M_max_abs_Nm'][1]:.4g} N m (the moment about y tilts the "
        "platform about y, which moves A along x)",
        "F_x > F_y and M_x > M_y", w["F_max_abs_N"][0] > w["F_max_abs_N"][1]
        and w["M_max_abs_Nm"][0] > w["M_max_abs_Nm"][1])
    fl = max(max(b["force_radial_ptp_N"], b["force_axial_ptp_N"]) for b in r["bearings"])
    add("Fig. 13 text: the equivalent load of the grinding system is larger than the impact "
        "forces of the clearances",
        f"largest peak-to-peak of a bearing's normal force {fl:.4g} N; mean |equivalent force| "
        f"{w['F_norm_mean_N']:.4g} N", "bearing force fluctuation < |equivalent force|",
        fl < w["F_norm_mean_N"])
    return C


def run_clearance(t_end: float = DEFAULT_T_END, dt: float = 1e-3, *, robot_file=None, progress=None):
    """Both runs of Eq. (38) over [0, t_end] (outputs every step), the matrices frozen at
    t = 0, and their evaluation: (result, Dataset elasticity only, Dataset with clearance).
    Over 0.2 s the matrices hardly change; the refreshed elasticity-only run measures what
    freezing them costs (``result["frozen"]``). Frozen, because the clearance run is not smooth
    where it hands over between refreshed segments (the platform steps there), and that step
    would pass for an oscillation caused by the clearances."""
    from ..dynamics.simulate import simulate
    from ..topology import load_robot
    from ..trajectory import builtin
    from .polishing import ROBOT_FILE

    robot = load_robot(str(robot_file or ROBOT_FILE))
    traj = builtin("polishing-eq38")
    kw = dict(outputs=("platform", "wrench"), save_every=dt)
    ds_ref = simulate(robot, traj, t_end, dt, **kw)
    ds_el = simulate(robot, traj, t_end, dt, frozen=True, **kw)
    ds_cl = simulate(robot, traj, t_end, dt, clearance=True, frozen=True, progress=progress, **kw)
    res = evaluate_clearance(ds_el, ds_cl, robot)
    res["frozen"] = {"knot_change_max": float(ds_ref.attrs["knot_change_max"]),
                     "n_knots_refreshed": int(ds_ref.attrs["n_knots"]),
                     "elastic_diff_max_m": float(np.abs(ds_el.platform_translation.values
                                                        - ds_ref.platform_translation.values).max())}
    return res, ds_el, ds_cl
