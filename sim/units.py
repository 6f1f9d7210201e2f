"""The unit of every signal, per model stem (the twin's folder name): the reduced model's
own units (``osmc.systems`` docstrings, ``models/<stem>/README.md``). One table for the
report's axis labels and the MCAP schemas' field descriptions. "-" marks a dimensionless or
normalised quantity.
"""

from __future__ import annotations

__all__ = ["UNITS"]

UNITS: dict[str, dict[str, str]] = {
    "double_integrator": {
        "x1": "m",
        "x2": "m/s",
        "u": "m/s^2",
        "xi": "m/s^2",
        "s": "m/s",
        "phi": "m/s",
        "phi_dot": "m/s^2",
        "u_eq": "m/s^2",
        "u_sw": "m/s^2",
        "d_hat": "m/s^2",
    },
    "inverted_pendulum": {
        "x1": "rad",
        "x2": "rad/s",
        "u": "rad/s^2",
        "xi": "rad/s^2",
        "d": "N m",
        "s": "rad/s",
        "phi": "rad/s",
        "phi_dot": "rad/s^2",
        "u_eq": "rad/s^2",
        "u_sw": "rad/s^2",
    },
    "lane_change": {
        "x_E": "m",
        "y_E": "m",
        "eta": "m/s",
        "theta_r": "rad",
        "U": "m/s",
        "V": "m/s",
        "r": "rad/s",
        "delta": "rad",
        "s": "m/s",
        "phi": "m/s",
        "phi_dot": "m/s^2",
        "u_eq": "rad",
        "u_sw": "rad",
    },
    "tora": {
        "z1": "m",
        "z2": "m/s",
        "theta1": "rad",
        "theta2": "rad/s",
        "v": "N m",
        "w_z": "m/s^2",
        "w_theta": "rad/s^2",
        "s": "-",
        "u_eq": "N m",
        "u_sw": "N m",
        "u_cascade": "N m",
        "M": "N m",
    },
    "quadrotor": {
        **{n: "m" for n in ("x", "y", "z")},
        **{n: "rad" for n in ("theta", "psi", "phi")},
        **{f"{n}_dot": "m/s" for n in ("x", "y", "z")},
        **{f"{n}_dot": "rad/s" for n in ("theta", "psi", "phi")},
        "u1": "m/s^2",
        "u1_d": "m/s^2",
        **{n: "rad/s^2" for n in ("u2", "u3", "u4")},
        **{f"F{i}": "N" for i in range(1, 5)},
        **{f"F{i}_applied": "N" for i in range(1, 5)},
        "s_phi": "rad/s",
        "s1": "-",
        "s2": "-",
    },
    "car": {
        "x": "m",
        "y": "m",
        "theta": "rad",
        "phi": "rad",
        "v1": "m/s",
        "v2": "rad/s",
        "s1": "-",
        "s2": "-",
    },
    # §4.3.4's abstract discrete-time system (eq. 4.87): no physical units.
    "discrete_second_order": {"x1": "-", "x2": "-", "u": "-", "s": "-", "delta": "-"},
}
