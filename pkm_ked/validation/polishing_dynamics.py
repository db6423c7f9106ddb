"""The polishing robot's dynamic validation: Fig. 10 (the serial chain's equivalent load and its
spectral lines) and Fig. 11 (the six motion errors over Eq. (38)) against the paper's Section 6.

Source: the polishing-robot paper (3UPS/UP parallel manipulator with a 2R serial chain and a
dual-rotor grinding head), Section 6, Eq. (38), Tables II-III, Figs. 10-11 (text only; the
figures are not in the text copy). Verdicts follow the validation notes: amplitudes (half the
range of a quantity over the run) within a factor of three of the published bands while the
geometry is assumed; the ordering and the spectral lines exactly.

``run(t_end, dt)`` integrates the KED (:func:`pkm_ked.simulate`) along Eq. (38) and returns
``(result, Dataset)``: the result holds the lines, the bands' verdicts and the paper's claims
one by one, each with the number that decides it; where the model contradicts a claim on the
z axis, :mod:`.polishing_zmoment` computes why. The report is written by
:mod:`.polishing_dynamics_report`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["BANDS", "LINES_HZ", "FAST_HZ", "FLOOR_HZ", "DEFAULT_T_END", "line_amplitudes",
           "window_phasors", "verdict", "evaluate", "run"]

#: the paper's run: Eq. (38) over one period of the whole motion (theta_6's 400 s)
DEFAULT_T_END = 400.0
#: the lines the report names (Hz): orbital omega_orb = 12 pi, rotational omega_rot = 14 pi
#: (7 Hz; relative to the orbital frame the rotor's absolute spin is 13 Hz), the platform
#: circle and theta_5 (200 s), theta_6 (400 s)
LINES_HZ = {"orbital 6 Hz": 6.0, "rotational 7 Hz": 7.0, "circle 1/200 Hz": 1 / 200,
            "theta_6 1/400 Hz": 1 / 400}
#: fast lines fitted in windows: the named ones, the orbital second harmonic and the rotor's
#: absolute spin under the file's reading
FAST_HZ = {"orbital 6 Hz": 6.0, "rotational 7 Hz": 7.0, "orbital x2 12 Hz": 12.0,
           "rotor spin 13 Hz": 13.0}
#: control frequencies with no line expected: their fitted amplitudes are the floor a line
#: must clear to count as present (the skirt of the modulated 6 Hz line, numerical noise)
FLOOR_HZ = (6.5, 7.5)
#: a line is present when its amplitude exceeds this multiple of the floor
PRESENT = 10.0
SLOW = ("circle 1/200 Hz", "theta_6 1/400 Hz")
#: the Fig. 11 quantities: report name -> (Dataset variable, component)
ERRORS = {f"{c} {kind}": (var, i) for kind, var in (("position", "platform_translation"),
                                                    ("angle", "platform_rotation"))
          for i, c in enumerate("xyz")}
WRENCH = {f"{var}_{c}": (var, i) for var in ("wrench_force", "wrench_moment")
          for i, c in enumerate("xyz")}


def _read_bands() -> dict:
    """The published bands (SI, (min, max)) from motion_errors.csv, keyed like ERRORS."""
    from .polishing import read_motion_errors

    raw = read_motion_errors()
    return {f"{q.split()[-1]} {q.split()[0]}": v for q, v in raw.items()}


#: the published motion-error bands (Section 6 text; validation/polishing_5dof/motion_errors.csv)
BANDS = _read_bands()


def line_amplitudes(t, x, freqs) -> np.ndarray:
    """Amplitudes (len(freqs),) of the sinusoids at ``freqs`` (Hz) in the signal x(t), by one
    least-squares fit of a constant and a cosine and sine per line (exact for a signal made
    of those lines; a record of whole periods separates lines 1 / duration apart)."""
    t = np.asarray(t, dtype=float)
    cols = [np.ones_like(t)]
    for f in freqs:
        cols += [np.cos(2 * math.pi * f * t), np.sin(2 * math.pi * f * t)]
    A = np.stack(cols, axis=1)
    c, *_ = np.linalg.lstsq(A, np.asarray(x, dtype=float), rcond=None)
    return np.hypot(c[1::2], c[2::2])


def window_phasors(t, X, freqs, window: float = 10.0):
    """Cosine and sine coefficients of the lines ``freqs`` (Hz) at the centre of each
    ``window`` s of the signals X (n, m): (t_mid (W,), coef (W, m, len(freqs), 2)). Each
    window fits a quadratic trend and, per line, a carrier whose cosine and sine coefficients
    vary quadratically across the window: the slow joint motions modulate the lines, and a
    fixed-amplitude fit would leak that modulation into the neighbouring frequencies."""
    t = np.asarray(t, dtype=float)
    X = np.asarray(X, dtype=float).reshape(t.size, -1)
    span = t[-1] - t[0] + (t[1] - t[0])  # the record's duration, the last sample's step included
    n_win = max(int(math.floor(span / window + 1e-9)), 1)
    window = span / n_win if n_win == 1 else window
    mids, out = [], []
    for k in range(n_win):
        a = t[0] + k * window
        sel = (t >= a) & ((t < a + window) if k < n_win - 1 else (t <= t[-1]))
        tt = t[sel]
        s = (tt - tt.mean()) / window
        cols = [s**0, s, s**2]
        for f in freqs:
            c, sn = np.cos(2 * math.pi * f * tt), np.sin(2 * math.pi * f * tt)
            for p in range(3):
                cols += [s**p * c, s**p * sn]
        c, *_ = np.linalg.lstsq(np.stack(cols, axis=1), X[sel], rcond=None)
        # rows 3 + 6 j (+1): the carrier j's cosine (sine) coefficient at the centre (s = 0)
        j = 3 + 6 * np.arange(len(freqs))
        out.append(np.stack([c[j], c[j + 1]], axis=-1).transpose(1, 0, 2))
        mids.append(float(tt.mean()))
    return np.array(mids), np.array(out)


def verdict(model_range, band) -> tuple[float, str]:
    """The factor-of-three rule on amplitudes (half ranges): (ratio model / paper, verdict)."""
    half_paper = 0.5 * (band[1] - band[0])
    half_model = 0.5 * (model_range[1] - model_range[0])
    ratio = half_model / half_paper
    return float(ratio), ("consistent" if 1 / 3 <= ratio <= 3 else "not reproduced")


def _lines(t, X, names) -> dict:
    """{name: {"lines": {line: amplitude or None}, "floor": float, "windows": (W, n_fast)}}
    for the columns of X: the slow lines fitted over the whole record (None when it is shorter
    than the 400 s that separates them), the fast ones the largest over the windows."""
    full = t[-1] - t[0] >= 400.0 - 1e-6
    sel = t < t[0] + 400.0 - 1e-9 if full else slice(None)  # whole periods: orthogonal lines
    fast = list(FAST_HZ.values()) + list(FLOOR_HZ)
    t_mid, coef = window_phasors(t, X, fast)
    amp = np.hypot(coef[..., 0], coef[..., 1])  # (W, m, n_fast)
    out = {}
    for j, name in enumerate(names):
        slow = (line_amplitudes(t[sel], X[sel, j], [LINES_HZ[n] for n in SLOW]) if full
                else [None] * len(SLOW))
        lines = {n: float(a) for n, a in zip(FAST_HZ, amp[:, j, :len(FAST_HZ)].max(axis=0))}
        lines.update({n: (None if a is None else float(a)) for n, a in zip(SLOW, slow)})
        out[name] = {"lines": lines, "floor": float(amp[:, j, len(FAST_HZ):].max())}
    return out, t_mid, coef


def _present(entry, line) -> bool:
    return entry["lines"][line] > PRESENT * entry["floor"]


def evaluate(ds, *, robot=None) -> dict:
    """The verdicts and claims from a :func:`pkm_ked.simulate` Dataset along Eq. (38). With
    ``robot`` also the computation that decides the z-axis claims
    (:func:`.polishing_zmoment.z_moment_decision`)."""
    t = ds.time.values
    out = {"t_end_s": float(t[-1]), "dt_s": float(ds.attrs.get("dt_s", float("nan"))),
           "save_every_s": float(t[1] - t[0]), "n_knots": int(ds.attrs["n_knots"]),
           "knot_tol": float(ds.attrs.get("knot_tol", float("nan"))),
           "full_period": bool(t[-1] - t[0] >= 400.0 - 1e-6)}
    W = np.stack([ds[v].values[:, i] for v, i in WRENCH.values()], axis=1)
    wl, t_mid, wcoef = _lines(t, W, list(WRENCH))
    fig10 = {}
    for j, (k, (var, _)) in enumerate(WRENCH.items()):
        x = W[:, j]
        fig10[k] = {"mean": float(x.mean()), "min": float(x.min()), "max": float(x.max()),
                    "unit": "N" if var == "wrench_force" else "N m", **wl[k]}
    out["fig10"] = fig10
    E = np.stack([ds[v].values[:, i] for v, i in ERRORS.values()], axis=1)
    el, _, ecoef = _lines(t, E, list(ERRORS))
    fig11 = {}
    for j, k in enumerate(ERRORS):
        rng = (float(E[:, j].min()), float(E[:, j].max()))
        ratio, v = verdict(rng, BANDS[k])
        fig11[k] = {"min": rng[0], "max": rng[1], "mean": float(E[:, j].mean()),
                    "amplitude": 0.5 * (rng[1] - rng[0]), "band": BANDS[k],
                    "band_amplitude": 0.5 * (BANDS[k][1] - BANDS[k][0]), "ratio": ratio,
                    "verdict": v, **el[k]}
    out["fig11"] = fig11
    out["z_halves"] = _z_halves(t, E[:, [2, 5]])
    # the orbital line's moment vector in every window (for the closed form check)
    i6 = list(FAST_HZ).index("orbital 6 Hz")
    out["_windows"] = {"t_mid": t_mid, "wrench_6hz": wcoef[:, :, i6, :],
                       "errors_6hz": ecoef[:, :, i6, :]}
    if robot is not None:
        from .polishing_zmoment import z_moment_decision

        out["z_moment"] = z_moment_decision(robot, out)
    out["claims"] = _claims(out)
    return out


def _z_halves(t, Z) -> dict | None:
    """Half ranges of the z position and z angle errors over 0-200 s and 200-400 s (theta_6
    positive, then negative): the paper's "two different amplitudes"."""
    if t[-1] - t[0] < 400.0 - 1e-6:
        return None
    a, b = t < t[0] + 200.0, (t >= t[0] + 200.0) & (t < t[0] + 400.0)
    h = lambda s, j: 0.5 * float(Z[s, j].max() - Z[s, j].min())  # noqa: E731
    return {"position": (h(a, 0), h(b, 0)), "angle": (h(a, 1), h(b, 1))}


def _claims(r: dict) -> list:
    """The paper's qualitative claims (Section 6), each with the computed numbers that decide
    it: [{"claim", "computed", "criterion", "holds" (True / False / None: not decidable)}]."""
    f10, f11, C = r["fig10"], r["fig11"], []

    def add(claim, computed, criterion, holds):
        C.append({"claim": claim, "computed": computed, "criterion": criterion,
                  "holds": None if holds is None else bool(holds)})

    Fz = abs(f10["wrench_force_z"]["mean"])
    Fxy = max(max(abs(f10[f"wrench_force_{c}"]["min"]), abs(f10[f"wrench_force_{c}"]["max"]))
              for c in "xy")
    add("Fig. 10(a): the equivalent force along z is much greater than along x and y",
        f"mean |F_z| = {Fz:.5g} N; largest |F_x|, |F_y| over the run = {Fxy:.4g} N "
        f"(ratio {Fz / Fxy:.4g})", "ratio > 10", Fz > 10 * Fxy)
    fast_f = max(f10[f"wrench_force_{c}"]["lines"][n] for c in "xyz"
                 for n in ("orbital 6 Hz", "rotational 7 Hz", "rotor spin 13 Hz"))
    add("Fig. 10 text: the force on the PM is not affected by the rotational and orbital motions",
        f"largest 6, 7 or 13 Hz line in F_x, F_y, F_z = {fast_f:.3g} N (the orbital and rotor "
        "centroids lie on their axes, so m e omega^2 = 0)", "below 1e-6 |F_z|", fast_f < 1e-6 * Fz)
    if r["full_period"]:
        s200 = max(f10[f"wrench_force_{c}"]["lines"]["circle 1/200 Hz"] for c in "xy")
        s400 = max(f10[f"wrench_force_{c}"]["lines"]["theta_6 1/400 Hz"] for c in "xy")
        circle = 137.661 * 0.3 * (0.01 * math.pi) ** 2
        add("Fig. 10(a): the smaller force amplitude comes from the platform's motion, the larger "
            "from the 2R joints",
            f"x/y force lines: 1/200 Hz (platform circle, theta_5) {s200:.4g} N, 1/400 Hz (theta_6 "
            f"only) {s400:.4g} N; the circle's centripetal force m r Omega^2 = 137.661 kg x 0.3 m x "
            f"(0.01 pi /s)^2 = {circle:.4g} N", "1/400 Hz line > 1/200 Hz line", s400 > s200)
    else:
        add("Fig. 10(a): the smaller force amplitude comes from the platform's motion, the larger "
            "from the 2R joints", f"record of {r['t_end_s']:g} s < 400 s: the slow lines are not "
            "resolved", "needs the 400 s run", None)
    m6 = {c: f10[f"wrench_moment_{c}"]["lines"]["orbital 6 Hz"] for c in "xyz"}
    m7 = max(f10[f"wrench_moment_{c}"]["lines"][n] for c in "xy"
             for n in ("rotational 7 Hz", "rotor spin 13 Hz"))
    floor = max(f10[f"wrench_moment_{c}"]["floor"] for c in "xy")
    add("Fig. 10(b): the equivalent moment is the superposition of two trigonometric functions, "
        "the larger from the orbital motion, the smaller from the rotational motion",
        f"x/y moment lines: 6 Hz {max(m6['x'], m6['y']):.4g} N m, largest 7 or 13 Hz {m7:.3g} N m, "
        f"floor (6.5, 7.5 Hz) {floor:.3g} N m: the rotor's Table II inertia diag(0.05, 0.05, 0) is "
        "symmetric about its spin axis and its centroid is on it, so it exerts no moment at its "
        "spin frequency", f"6 Hz and a 7 or 13 Hz line above {PRESENT:g} x the floor, 6 Hz larger",
        m6["x"] > PRESENT * floor and m7 > PRESENT * floor and max(m6["x"], m6["y"]) > m7)
    zm = r.get("z_moment")
    extra = ""
    if zm:
        extra = (f"; closed form omega_orb^2 |(I_xz, I_yz)| sin(tilt) = "
                 f"{zm['closed_form_Nm']:.4g} x {zm['sin_tilt_at_max']:.4g} = "
                 f"{zm['closed_form_Nm'] * zm['sin_tilt_at_max']:.4g} N m (section 'z axis')")
    add("Fig. 10(b): the moment components along x and y vary strongly, the one along z is small",
        f"6 Hz lines: M_x {m6['x']:.4g}, M_y {m6['y']:.4g}, M_z {m6['z']:.4g} N m{extra}",
        "M_z 6 Hz line < 0.1 x the x, y ones", m6["z"] < 0.1 * min(m6["x"], m6["y"]))
    e6 = max(f11[f"{c} position"]["lines"]["orbital 6 Hz"] for c in "xy")
    e7 = max(f11[f"{c} position"]["lines"][n] for c in "xy" for n in ("rotational 7 Hz", "rotor spin 13 Hz"))
    efl = max(f11[f"{c} position"]["floor"] for c in "xy")
    add("Fig. 11: the errors superpose two high-frequency deformations, the larger from the orbital "
        "motion, the smaller from the rotational motion",
        f"x/y position lines: 6 Hz {e6:.3g} m, largest 7 or 13 Hz {e7:.3g} m, floor {efl:.3g} m "
        "(no rotational line in the load, see Fig. 10(b))",
        f"6 Hz and a 7 or 13 Hz line above {PRESENT:g} x the floor, 6 Hz larger",
        e6 > PRESENT * efl and e7 > PRESENT * efl and e6 > e7)
    paper_ratio = {"position": 12.7 / 60.0, "angle": 13.78e-7 / 5.48e-5}
    for kind in ("position", "angle"):
        z = 2 * f11[f"z {kind}"]["amplitude"]
        xy = min(2 * f11[f"{c} {kind}"]["amplitude"] for c in "xy")
        add(f"Fig. 11: the z {kind} error is much smaller than the x and y ones",
            f"range z {z:.3g} vs smallest of x, y {xy:.3g} (ratio {z / xy:.3g}; the paper's bands: "
            f"{paper_ratio[kind]:.3g})" + (" — decided by the 6 Hz moment about z, section 'z axis'"
                                           if kind == "angle" and zm else ""),
            "ratio < 0.5", z < 0.5 * xy)
    h = r["z_halves"]
    if h is None:
        add("Fig. 11(c1, c2): the z errors have two different amplitudes (theta_6's period is twice "
            "the platform's)", f"record of {r['t_end_s']:g} s < 400 s", "needs the 400 s run", None)
    else:
        rp, ra = (max(h[k]) / min(h[k]) for k in ("position", "angle"))
        why = ""
        if zm:
            rows = zm["windows"]
            c1 = max((w["closed_form_Mz_Nm"] for w in rows if w["t_s"] < 200.0), default=0.0)
            c2 = max((w["closed_form_Mz_Nm"] for w in rows if w["t_s"] >= 200.0), default=0.0)
            why = (f"; the 6 Hz M_z behind the z angle, A sin(tilt), peaks at {c1:.4g} / {c2:.4g} N m "
                   "in the two halves: the tilt depends on |theta_6|, the same in both")
        add("Fig. 11(c1, c2): the z errors have two different amplitudes (theta_6's period is twice "
            "the platform's)",
            f"half ranges 0-200 s / 200-400 s: z position {h['position'][0]:.3g} / "
            f"{h['position'][1]:.3g} m (ratio {rp:.3g}), z angle {h['angle'][0]:.3g} / "
            f"{h['angle'][1]:.3g} rad (ratio {ra:.3g}){why}", "larger / smaller > 1.1 for both",
            rp > 1.1 and ra > 1.1)
    return C


def run(t_end: float = DEFAULT_T_END, dt: float = 1e-3, *, save_every: float = 0.01,
        load_dt: float = 2e-3, rigid_dt: float = 1.0, robot_file=None, progress=None):
    """Simulate Eq. (38) on the polishing robot and evaluate it: (result dict, Dataset).
    ``rigid_dt`` 1 s: the rigid-motion grid fine enough for the knot tolerance 0.02 (at the
    default 2 s the matrices change by 0.0202 between knots)."""
    from .polishing import ROBOT_FILE
    from ..dynamics.simulate import simulate
    from ..topology import load_robot
    from ..trajectory import builtin

    robot = load_robot(str(robot_file or ROBOT_FILE))
    ds = simulate(robot, builtin("polishing-eq38"), t_end, dt, save_every=save_every,
                  load_dt=load_dt, rigid_dt=min(rigid_dt, t_end / 16), outputs=("platform", "wrench"),
                  progress=progress)
    res = evaluate(ds, robot=robot)
    res["dt_s"] = float(dt)
    return res, ds
