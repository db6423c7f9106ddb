"""The dynamic part of the polishing robot's REPORT.md (Figs. 10-11) and its two figures, from
the result of :func:`.polishing_dynamics.evaluate` and the simulated Dataset."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .polishing_dynamics import FAST_HZ, FLOOR_HZ, LINES_HZ, PRESENT

__all__ = ["format_markdown", "plot_figures", "claims_table", "FIGURES"]

#: the figures :func:`plot_figures` writes, in the report's directory
FIGURES = ("fig10_wrench.png", "fig11_errors.png")
_LINES = list(LINES_HZ) + [n for n in FAST_HZ if n not in LINES_HZ]


def _g(x, d=4) -> str:
    return "—" if x is None else f"{x:.{d}g}"


def _e(x) -> str:
    return "—" if x is None else f"{x:.3e}"


def _cell(text: str) -> str:
    """Text for a Markdown table cell (a bare | would end the cell)."""
    return text.replace("|", "\\|")


def _holds(h) -> str:
    return {True: "**holds**", False: "**does not hold**", None: "not decidable"}[h]


def claims_table(claims) -> list:
    """Markdown lines of the claims' table: claim, verdict, deciding numbers, criterion."""
    return ["| claim | verdict | deciding numbers | criterion |", "|---|---|---|---|",
            *[f"| {_cell(c['claim'])} | {_holds(c['holds'])} | {_cell(c['computed'])} | "
              f"{_cell(c['criterion'])} |" for c in claims]]


def format_markdown(res: dict, *, heading: str = "##") -> str:
    """The dynamic section (Markdown): run, Fig. 10 lines, Fig. 11 verdicts, the claims, and
    the z-axis computation when present."""
    h2, h3 = heading, heading + "#"
    L = [f"{h2} Dynamics along Eq. (38): Figs. 10–11",
         "",
         f"KED (`pk.simulate`) along Eq. (38) for **t_end = {res['t_end_s']:g} s** "
         f"(`--t-end`; the paper's run is 400 s, one period of the whole motion), dt = "
         f"{res['dt_s'] * 1e3:g} ms, Newmark average acceleration, Rayleigh damping of Table III, "
         f"initial state the quasi-static deflection at t = 0, {res['n_knots']} matrix knots "
         f"(tolerance {res['knot_tol']:g}), outputs every {res['save_every_s'] * 1e3:g} ms; the "
         "serial chain's load by the full Newton–Euler recursion (`pk.serial_wrench`).",
         ""]
    if not res["full_period"]:
        L += ["The record is shorter than 400 s: the slow lines (1/200, 1/400 Hz) are not resolved "
              "(—) and the ranges cover part of the motion only; the verdicts below are those of a "
              "partial run.", ""]
    L += ["Line amplitudes: the slow lines fitted over the whole record (400 s of whole periods); "
          "the fast ones in 10 s windows, each a carrier whose amplitude varies quadratically "
          "across the window (the slow joint motions modulate it), the largest over the windows. "
          f"A line is *present* when it exceeds {PRESENT:g} × the floor, the largest amplitude "
          f"fitted at the control frequencies {', '.join(f'{f:g}' for f in FLOOR_HZ)} Hz where no "
          "line is expected.",
          "",
          f"{h3} Fig. 10: equivalent load of the serial chain (base frame, about the reference point A)",
          "",
          "The paper prints no numbers for Fig. 10: its verdicts are the claims below.",
          "",
          "| component | mean | min | max | " + " | ".join(_LINES) + " | floor |",
          "|---|---:|---:|---:|" + "---:|" * (len(_LINES) + 1)]
    for k, v in res["fig10"].items():
        L.append(f"| {k} ({v['unit']}) | {_g(v['mean'])} | {_g(v['min'])} | {_g(v['max'])} | "
                 + " | ".join(_g(v["lines"][n], 3) for n in _LINES) + f" | {_g(v['floor'], 3)} |")
    L += ["",
          "![Fig. 10 analogue: equivalent force and moment, and their spectra](fig10_wrench.png)",
          "",
          f"{h3} Fig. 11: motion errors of the platform reference point A (base frame)",
          "",
          "Verdict: the amplitude (half the range over the run) within a factor of three of the "
          "published band's (validation notes: the geometry is partly assumed).",
          "",
          "| quantity | model min | model max | model mean | amplitude | paper band | band amplitude "
          "| ratio | verdict | 6 Hz | 7 Hz | 1/200 Hz | 1/400 Hz | floor |",
          "|---|---:|---:|---:|---:|---|---:|---:|---|---:|---:|---:|---:|---:|"]
    for k, v in res["fig11"].items():
        li = v["lines"]
        L.append(f"| {k} | {_e(v['min'])} | {_e(v['max'])} | {_e(v['mean'])} | {_e(v['amplitude'])} "
                 f"| {v['band'][0]:.3g} … {v['band'][1]:.3g} | {_e(v['band_amplitude'])} | "
                 f"{v['ratio']:.3g} | **{v['verdict']}** | {_e(li['orbital 6 Hz'])} | "
                 f"{_e(li['rotational 7 Hz'])} | {_e(li['circle 1/200 Hz'])} | "
                 f"{_e(li['theta_6 1/400 Hz'])} | {_e(v['floor'])} |")
    L += ["",
          "Units: m and rad. The z position's mean is the quasi-static sag under the weights, which "
          "the amplitude leaves out.",
          "",
          "![Fig. 11 analogue: the six motion errors, whole run and first 2 s](fig11_errors.png)",
          "",
          f"{h3} The paper's claims (Section 6), one by one",
          "",
          *claims_table(res["claims"])]
    zm = res.get("z_moment")
    if zm:
        L += ["", *_z_section(zm, res, h3)]
    return "\n".join(L) + "\n"


def _z_section(zm: dict, res: dict, h3: str) -> list:
    za = res["fig11"]["z angle"]
    rows = zm["windows"]
    pick = sorted({0, len(rows) - 1, *range(0, len(rows), max(len(rows) // 8, 1))})
    return [
        f"{h3} z axis: why the z-angle error is {za['ratio']:.3g} × the band",
        "",
        "The paper says the equivalent moment about z is very small, so the z-angle error is small. "
        "Its own data say otherwise once the head tilts:",
        "",
        f"1. The orbital component's Table II inertia has products I_xz = {zm['I_xz']:g}, I_yz = "
        f"{zm['I_yz']:g} kg·m² (body frame). Spinning at ω_orb = 12π = {zm['omega_orb_rad_s']:.5g} "
        "rad/s about its z axis it exerts ω×Iω = ω_orb²(−I_yz, I_xz, 0): a moment of constant "
        f"magnitude ω_orb² √(I_xz² + I_yz²) = {zm['omega_orb_rad_s'] ** 2:.5g} × "
        f"{np.hypot(zm['I_xz'], zm['I_yz']):.5g} = **{zm['closed_form_Nm']:.4g} N·m**, normal to the "
        "orbital axis z7 and turning with it at 6 Hz.",
        "2. Such a vector's base components have 6 Hz amplitudes A √(1 − z7_c²), whose squares sum "
        "to 2A² at any tilt. In every 10 s window the simulated moment gives √(ΣA_c²/2) within "
        f"{100 * zm['magnitude_max_rel_diff']:.2g} % of {zm['closed_form_Nm']:.4g} N·m.",
        "3. Its z component is A sin(tilt), the tilt of z7 from the base z axis (Table I's D-H chain "
        "with Eq. (38)'s θ5, θ6 and the platform's orientation). θ6 swings by ±2(π/2 − atan(1/3)) = "
        f"±{2 * (np.pi / 2 - np.arctan(1 / 3)):.4g} rad over the 400 s, so the tilt passes 90°; over "
        f"this run the largest sin(tilt) is {zm['sin_tilt_max']:.6g}. The simulated 6 Hz M_z equals A sin(tilt) within "
        f"{zm['Mz_max_abs_diff_Nm']:.3g} N·m in every window; largest at t = {zm['t_at_max_s']:.4g} s "
        f"(θ6 = {zm['theta_6_at_max_rad']:.4g} rad): **{zm['Mz_simulated_at_max_Nm']:.4g} N·m**.",
        f"4. There the platform's compliance about z is C_rz,Mz = {zm['compliance_rz_Mz_rad_per_Nm']:.4g} "
        f"rad/(N·m) (torsional stiffness {zm['stiffness_rz_model_Nm_per_rad']:.4g} N·m/rad, "
        "`pk.cartesian_stiffness`). The first natural frequency is "
        f"{zm['first_mode_hz']:.4g} Hz, so 6 Hz is quasi-static (amplification 1/(1 − (6/f1)²) = "
        f"{zm['dynamic_amplification']:.4g}): C times the window's 6 Hz wrench gives an rz amplitude "
        f"of {zm['rz_quasi_static_rad']:.4g} rad ({zm['rz_from_Mz_alone_rad']:.4g} rad from M_z alone); "
        f"the simulation gives {zm['rz_simulated_rad']:.4g} rad.",
        f"5. The paper's band (amplitude {zm['band_amplitude_rad']:.3g} rad) allows a 6 Hz M_z of "
        f"at most {zm['Mz_allowed_by_band_Nm']:.3g} N·m at this stiffness: the run's "
        f"{zm['Mz_simulated_at_max_Nm']:.4g} N·m is "
        f"{zm['Mz_simulated_at_max_Nm'] / zm['Mz_allowed_by_band_Nm']:.3g} × that (equivalently it "
        f"would need a torsional stiffness of {zm['stiffness_rz_needed_Nm_per_rad']:.3g} N·m/rad; the "
        "UP chain's section behind the model's is assumed). The moment itself uses stated data only "
        "(Table II, ω_orb, Eq. (38)). The paper's pattern — a 6 Hz strip in M_x and M_y, a small "
        "M_z — is what step 3 gives with the orbital axis kept vertical (sin(tilt) = 0); with "
        "Eq. (38)'s θ6 the axis tilts by up to 90° and M_z carries the whole 6 Hz moment.",
        "",
        "| t (s) | θ6 (rad) | sin(tilt) | A sin(tilt) (N·m) | simulated 6 Hz M_z (N·m) | √(ΣA_c²/2) (N·m) |",
        "|---:|---:|---:|---:|---:|---:|",
        *[f"| {rows[i]['t_s']:.4g} | {rows[i]['theta_6_rad']:.4g} | {rows[i]['sin_tilt']:.4g} | "
          f"{rows[i]['closed_form_Mz_Nm']:.4g} | {rows[i]['simulated_Mz_Nm']:.4g} | "
          f"{rows[i]['moment_magnitude_Nm']:.4g} |" for i in pick],
    ]


def _spectrum(t, x):
    """One-sided amplitude spectrum of x - mean (rectangular window: 400 s of whole periods)."""
    x = x - x.mean()
    f = np.fft.rfftfreq(t.size, t[1] - t[0])
    return f, 2.0 * np.abs(np.fft.rfft(x)) / t.size


def plot_figures(ds, out_dir: Path) -> list[Path]:
    """fig10_wrench.png (the equivalent force and moment over the run and their amplitude
    spectra, the named lines marked) and fig11_errors.png (the six motion errors, the whole
    run and the first 2 s) in ``out_dir``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..outputs import save_figure

    out_dir = Path(out_dir)
    t = ds.time.values
    full = t[-1] - t[0] >= 400.0 - 1e-6
    sel = t < t[0] + 400.0 - 1e-9 if full else slice(None)
    fig, ax = plt.subplots(2, 2, figsize=(11, 6))
    for r, (var, unit) in enumerate((("wrench_force", "N"), ("wrench_moment", "N m"))):
        for i, c in enumerate("xyz"):
            ax[r, 0].plot(t, ds[var].values[:, i], lw=0.4, label=c)
            f, a = _spectrum(t[sel], ds[var].values[sel, i])
            ax[r, 1].loglog(f[1:], np.maximum(a[1:], 1e-12), lw=0.6, label=c)
        for f0 in LINES_HZ.values():
            ax[r, 1].axvline(f0, color="k", lw=0.4, ls=":")
        ax[r, 0].set_ylabel(f"{var.split('_')[1]} / {unit}")
        ax[r, 1].set_ylabel(f"amplitude / {unit}")
        ax[r, 0].legend(fontsize=7)
    ax[1, 0].set_xlabel("time / s")
    ax[1, 1].set_xlabel("frequency / Hz")
    fig.suptitle("Fig. 10 analogue: equivalent load of the serial chain (dotted: 1/400, 1/200, 6, 7 Hz)")
    fig.tight_layout()
    paths = [save_figure(fig, out_dir / FIGURES[0], dpi=100)]
    plt.close(fig)
    fig, ax = plt.subplots(3, 4, figsize=(13, 7))
    zoom = t <= t[0] + min(2.0, t[-1] - t[0])
    for i, c in enumerate("xyz"):
        for j, (var, scale, unit) in enumerate((("platform_translation", 1e3, "mm"),
                                                ("platform_rotation", 1.0, "rad"))):
            x = ds[var].values[:, i] * scale
            ax[i, 2 * j].plot(t, x, lw=0.3)
            ax[i, 2 * j + 1].plot(t[zoom], x[zoom], lw=0.6)
            ax[i, 2 * j].set_ylabel(f"{c} {'position' if j == 0 else 'angle'} / {unit}")
    for a in ax[-1]:
        a.set_xlabel("time / s")
    fig.suptitle("Fig. 11 analogue: motion errors of the platform at A (whole run | first 2 s)")
    fig.tight_layout()
    paths.append(save_figure(fig, out_dir / FIGURES[1], dpi=100))
    plt.close(fig)
    return paths
