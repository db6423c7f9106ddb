"""Why the polishing robot's z-angle error exceeds the paper's band: the orbital body's
products of inertia, spinning at omega_orb, exert a moment of constant magnitude
omega_orb^2 |(I_xz, I_yz)| perpendicular to the orbital axis, rotating with it at 6 Hz; once
theta_6 tilts the head, that moment gets a component about the base z axis, and the platform's
torsional compliance turns it into a 6 Hz z-angle error.

:func:`z_moment_decision` checks each link of that chain of reasoning on the simulated record
with numbers from independent sources: Table II (the products of inertia), Table I's D-H chain
(:func:`pkm_ked.validation.polishing.dh_chain`, not the library's serial kinematics) for the
tilt, and the Cartesian stiffness at the pose for the quasi-static response.
"""

from __future__ import annotations

import json
import math

import numpy as np

__all__ = ["orbital_moment_amplitude", "orbital_axis_tilt", "z_moment_decision"]


def orbital_moment_amplitude(I_orb, omega_orb: float) -> float:
    """|omega x I omega| (N m) of a body spinning at ``omega_orb`` (rad/s) about its z axis with
    body-frame inertia ``I_orb`` (3, 3) kg m^2: omega^2 |(I_xz, I_yz)|, perpendicular to z."""
    I_orb = np.asarray(I_orb, dtype=float)
    return float(omega_orb**2 * math.hypot(I_orb[0, 2], I_orb[1, 2]))


def orbital_axis_tilt(robot, t) -> np.ndarray:
    """sin of the angle between the orbital axis z7 and the base z axis at times ``t`` (n,) s
    along Eq. (38): the platform's orientation from the robot's kinematics, frame 7 from
    Table I (modified D-H, Table II lengths)."""
    from .polishing import dh_chain, read_table2, trajectory

    t2 = read_table2()
    out = []
    for ti in np.atleast_1d(np.asarray(t, dtype=float)):
        q = trajectory(float(ti))
        R = np.asarray(robot.pose(x=q["x"], y=q["y"], z=q["z"]).R_base_platform, dtype=float)
        T = dh_chain(q["theta_5"], q["theta_6"], d4=t2["d_4"], a6=t2["a_6"], d7=t2["d_7"])
        z7 = R @ T[7][:3, 2]
        out.append(math.sqrt(max(0.0, 1.0 - z7[2] ** 2)))
    return np.array(out)


def z_moment_decision(robot, res: dict) -> dict:
    """The numbers deciding the z-axis claims, from ``res["_windows"]`` of
    :func:`.polishing_dynamics.evaluate` (the 6 Hz coefficients of the wrench and the errors
    in each window). SI; see the module doc."""
    from ..solvers.condense import cartesian_stiffness
    from ..solvers.modal import modes
    from ..trajectory.builtin import OMEGA_ORB
    from .polishing import read_table2, trajectory

    w = res["_windows"]
    t_mid, W6, E6 = w["t_mid"], np.asarray(w["wrench_6hz"]), np.asarray(w["errors_6hz"])
    I_orb = np.array(json.loads(read_table2()["I_orb0"]))
    A = orbital_moment_amplitude(I_orb, OMEGA_ORB)
    amp = np.hypot(W6[..., 0], W6[..., 1])  # (W, 6): F_x..M_z 6 Hz amplitudes per window
    # a vector of magnitude A rotating in the plane normal to z7 has component amplitudes
    # A sqrt(1 - z7_c^2), whose squares sum to 2 A^2 whatever the tilt
    magnitude = np.sqrt(0.5 * np.sum(amp[:, 3:] ** 2, axis=1))
    sin_tilt = orbital_axis_tilt(robot, t_mid)
    closed_z = A * sin_tilt
    k = int(np.argmax(amp[:, 5]))
    q = trajectory(float(t_mid[k]))
    pose = robot.pose(x=q["x"], y=q["y"], z=q["z"])
    C = np.linalg.inv(cartesian_stiffness(robot, pose))
    rz_pred = C[5] @ W6[k]  # quasi-static: the 6 Hz wrench's cosine and sine parts through C
    rz_pred_amp = float(np.hypot(*rz_pred))
    rz_from_mz = float(C[5, 5] * amp[k, 5])
    rz_sim = float(np.hypot(*E6[k, 5]))
    f1 = float(modes(robot, pose, 1).frequencies_hz[0])
    from .polishing_dynamics import BANDS

    band = 0.5 * (BANDS["z angle"][1] - BANDS["z angle"][0])
    rows = [{"t_s": float(t_mid[i]), "theta_6_rad": float(trajectory(float(t_mid[i]))["theta_6"]),
             "sin_tilt": float(sin_tilt[i]), "closed_form_Mz_Nm": float(closed_z[i]),
             "simulated_Mz_Nm": float(amp[i, 5]), "moment_magnitude_Nm": float(magnitude[i])}
            for i in range(t_mid.size)]
    return {
        "omega_orb_rad_s": OMEGA_ORB, "I_xz": float(I_orb[0, 2]), "I_yz": float(I_orb[1, 2]),
        "closed_form_Nm": A,
        "magnitude_max_rel_diff": float(np.max(np.abs(magnitude - A)) / A),
        "Mz_max_abs_diff_Nm": float(np.max(np.abs(amp[:, 5] - closed_z))),
        "t_at_max_s": float(t_mid[k]), "theta_6_at_max_rad": float(q["theta_6"]),
        "sin_tilt_at_max": float(sin_tilt[k]), "sin_tilt_max": float(sin_tilt.max()),
        "Mz_simulated_at_max_Nm": float(amp[k, 5]),
        "compliance_rz_Mz_rad_per_Nm": float(C[5, 5]),
        "rz_quasi_static_rad": rz_pred_amp, "rz_from_Mz_alone_rad": rz_from_mz,
        "rz_simulated_rad": rz_sim, "first_mode_hz": f1,
        "dynamic_amplification": 1.0 / (1.0 - (6.0 / f1) ** 2),
        "band_amplitude_rad": band, "Mz_allowed_by_band_Nm": band / C[5, 5],
        "stiffness_rz_model_Nm_per_rad": 1.0 / C[5, 5],
        "stiffness_rz_needed_Nm_per_rad": amp[k, 5] / band,
        "windows": rows,
    }
