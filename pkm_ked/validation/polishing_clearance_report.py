"""The clearance part of the polishing robot's REPORT.md (Figs. 12-13) and its figure, from
:func:`.polishing_clearance.evaluate_clearance` and the two simulated Datasets."""

from __future__ import annotations

from pathlib import Path

from .polishing_dynamics_report import claims_table

__all__ = ["format_clearance_markdown", "plot_clearance", "FIGURE"]

FIGURE = "fig12_13_clearance.png"


def _um(x) -> str:
    return f"{x * 1e6:.4g}"


def format_clearance_markdown(res: dict, *, heading: str = "##") -> str:
    """The clearance section (Markdown): the runs, the per-axis table, the claims, the lever."""
    h2, h3 = heading, heading + "#"
    run = res["run"]
    L = [f"{h2} Joint clearance: Figs. 12–13 (the first {res['t_end_s']:g} s)",
         "",
         f"Eq. (38) over [0, {res['t_end_s']:g}] s twice, outputs every {res['save_every_s'] * 1e3:g} ms: "
         "**elasticity only** (the linear KED of §5, Fig. 12) and **elasticity + clearance** "
         f"(`pk.simulate(..., clearance=True)`: the {res['n_bearings']} bearings of the robot file with "
         "Table IV's radial and axial clearances, Table III's restitution 0.9 and friction 0.01; "
         f"{run['method']}, rtol {run['rtol']:g}, atol {run['atol_m']:g} m, {run['interior_modes']} "
         f"interior modes below {run['cutoff_hz']:g} Hz, initial state {run['initial']} — the static "
         f"equilibrium with clearance at t = 0). Steps {run['steps']} (rejected {run['rejected']}: "
         f"error {run['rejected_error']}, contact onset {run['rejected_onset']}), step "
         f"{run['step_min_s']:.3g} … {run['step_max_s']:.3g} s (mean {run['step_mean_s']:.3g} s), "
         f"{run['impacts']} contact onsets.",
         ""]
    fz = res.get("frozen")
    if fz:
        L += [f"Both runs keep the matrices of t = 0 (`frozen=True`): over this time they change by at most "
              f"{100 * fz['knot_change_max']:.3g} % (the refreshed run's knot measure, "
              f"{fz['n_knots_refreshed']} knots), and freezing them moves the elasticity-only error by at "
              f"most {fz['elastic_diff_max_m'] * 1e6:.3g} µm. Refreshed, the clearance run is not smooth "
              "where it hands over from one segment to the next (the platform steps there), and that step "
              "would pass for an oscillation caused by the clearances.",
              ""]
    L += ["Position errors at A (µm, base frame):",
         "",
         "| axis | elasticity only: mean | min | max | with clearance: mean | min | max | difference at t = 0 "
         "| difference peak-to-peak | largest \\|difference\\| |",
         "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for c, v in res["axes"].items():
        e, k, d = v["elastic"], v["clearance"], v["difference"]
        L.append(f"| {c} | {_um(e['mean'])} | {_um(e['min'])} | {_um(e['max'])} | {_um(k['mean'])} | "
                 f"{_um(k['min'])} | {_um(k['max'])} | {_um(d['t0'])} | {_um(d['ptp'])} | {_um(d['max_abs'])} |")
    L += ["",
          f"![Figs. 12-13 analogue: position errors without and with clearance, and their difference]({FIGURE})",
          "",
          f"{h3} The paper's claims about Figs. 12–13, one by one",
          "",
          *claims_table(res["claims"])]
    lev = res.get("lever")
    if lev:
        L += ["",
              f"{h3} Where the difference comes from",
              "",
              "The legs' bearing plays let the small platform (joint circle 0.3 m) tilt: at t = 0 the "
              "static equilibrium with clearance turns it by Δθ = ("
              + ", ".join(f"{v * 1e6:.4g}" for v in lev["dtheta_t0_rad"]) + ") µrad against the "
              "clearance-free one. The UP chain is fixed to the platform and turns with it about its base "
              f"Hooke joint; A sits r = ({', '.join(f'{v:.3g}' for v in lev['lever_m'])}) m "
              f"({lev['lever_length_m']:.3g} m) from that joint, so the rotation alone moves A by "
              "Δθ × r = (" + ", ".join(_um(v) for v in lev["d_rot_t0_m"]) + ") µm, against the "
              "simulated difference (" + ", ".join(_um(v) for v in lev["d_t0_m"]) + ") µm (shares "
              + ", ".join("—" if s is None else f"{s:.2f}" for s in lev["share_t0"]) + "); the rest "
              "is the plays' translation. Over the whole run \\|difference − Δθ × r\\| stays below ("
              + ", ".join(_um(v) for v in lev["residual_max_m"]) + ") µm. Plays of a few tens of µm "
              "over the platform's radius give a rotation of the order of 0.1 mrad per 15 µm, and the "
              "lever to A is over a metre; both the platform radius and the UP chain's length are "
              "assumed here (the paper gives neither), so this size of the clearance effect is the "
              "model's, not a measurement of the paper's machine.",
              ]
    L += ["", "| bearing | radial / axial clearance (mm) | contact onsets radial / axial | contact fraction "
          "radial / axial | largest radial force (N) |", "|---|---|---|---|---:|"]
    for b in res["bearings"]:
        L.append(f"| {b['name']} | {b['radial_clearance_m'] * 1e3:.3g} / {b['axial_clearance_m'] * 1e3:.3g} | "
                 f"{b['impacts_radial']} / {b['impacts_axial']} | {b['contact_fraction_radial']:.3f} / "
                 f"{b['contact_fraction_axial']:.3f} | {b['force_radial_max_N']:.4g} |")
    return "\n".join(L) + "\n"


def plot_clearance(ds_el, ds_cl, out_dir: Path) -> Path:
    """fig12_13_clearance.png: per axis (rows) the position error with elasticity only
    (Fig. 12), with elasticity and clearance (Fig. 13), and their difference, in µm."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..outputs import save_figure

    t = ds_el.time.values
    el, cl = ds_el.platform_translation.values * 1e6, ds_cl.platform_translation.values * 1e6
    fig, ax = plt.subplots(3, 3, figsize=(12, 7), sharex=True)
    for i, c in enumerate("xyz"):
        for j, (y, title) in enumerate(((el[:, i], "elasticity only (Fig. 12)"),
                                        (cl[:, i], "elasticity + clearance (Fig. 13)"),
                                        (cl[:, i] - el[:, i], "difference"))):
            ax[i, j].plot(t, y, lw=0.8)
            ax[i, j].set_ylabel(f"{c} position / µm")
            if i == 0:
                ax[i, j].set_title(title, fontsize=9)
    for a in ax[-1]:
        a.set_xlabel("time / s")
    fig.suptitle("Figs. 12-13 analogue: position error of the platform at A (Table IV clearances)")
    fig.tight_layout()
    path = save_figure(fig, Path(out_dir) / FIGURE, dpi=100)
    plt.close(fig)
    return path
