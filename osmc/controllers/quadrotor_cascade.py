"""The quadrotor flight controller of §5.2.4: thrust PID + yaw SMC + cascaded SMC (Case 1).

A composition of three laws, each the project's one copy of that law::

    u1          = RateBoundedPid on z                          (5.24-5.25)
    u4          = yaw sliding mode, s_phi = c_phi (phi - phi_d) + phi'     (5.28)
    (u2, u3)    = CascadeSlidingModeLaw on x = to_cascade(state, u1)        (5.31, 5.5-5.7)

At each control instant the thrust law runs first: its held command u1 is the u1 in
T = u1 T^(phi) of the transformation 5.31 (the thrust the plant actually receives over the
interval), then the yaw law and the cascade law. The rotor forces F1..F4 of the inverse of
5.21 are returned among the diagnostics (Fig. 5.8), negative ones included.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from osmc.controllers.base import CompiledController
from osmc.controllers.cascade_sliding_mode import CascadeSlidingModeLaw, _work, cascade_law
from osmc.controllers.rate_bounded_pid import RateBoundedPid, rate_bounded_pid
from osmc.controllers.sliding_mode import LinearForm, Part, SlidingModeControl, sliding_mode
from osmc.design.quadrotor_cascade import QuadrotorCascadeDesign
from osmc.kernels import LAW, PART, kernel, vector
from osmc.systems.quadrotor import STATE_NAMES, quadrotor_form, quadrotor_to_cascade

__all__ = ["QuadrotorCascadeControl", "TiltCosine"]

_Z, _Z_DOT = STATE_NAMES.index("z"), STATE_NAMES.index("z_dot")
_PHI, _PHI_DOT = STATE_NAMES.index("phi"), STATE_NAMES.index("phi_dot")


@kernel(PART)
def tilt_cosine(t, x, phi, w, p):
    """cos(theta) cos(psi), the divisor of 5.24."""
    return math.cos(x[3]) * math.cos(x[4])


class TiltCosine(Part):
    """x -> cos(theta) cos(psi) (kernel ``tilt_cosine``)."""

    def __init__(self) -> None:
        self._use(tilt_cosine, ())

    def __call__(self, x: Sequence[float]) -> float:
        return self.value(0.0, x, 0.0)


# The vectors of the three laws inside the controller's own: p = (yaw reference, the sizes
# of the thrust law's and the yaw law's p, the inverse of 5.21 row by row (16), the thrust
# law's p, the yaw law's p, the cascade law's p (10), the form's p); z = (the thrust law's
# z, the yaw law's z, scratch); parts = (the thrust law's parts, the yaw law's parts).
_P_HEAD = 19
_Z_PID, _Z_YAW = 7, 3  # the thrust law's z (its gain has no terms), the yaw law's (none)


@kernel(LAW)
def quadrotor_cascade(t, x, p, z, u, g, parts):
    """5.24-5.25 (thrust), 5.28 (yaw), then the cascade law on to_cascade(x, u1) (5.31),
    the rotor forces by the inverse of 5.21: u = (u1, u2, u3, u4), g as the class says."""
    n_pid, n_yaw = int(p[1]), int(p[2])
    p_pid = p[_P_HEAD : _P_HEAD + n_pid]
    p_yaw = p[_P_HEAD + n_pid : _P_HEAD + n_pid + n_yaw]
    p_law = p[_P_HEAD + n_pid + n_yaw : _P_HEAD + n_pid + n_yaw + 10]
    p_form = p[_P_HEAD + n_pid + n_yaw + 10 :]
    z_pid, z_yaw, s = z[:_Z_PID], z[_Z_PID : _Z_PID + _Z_YAW], z[_Z_PID + _Z_YAW :]
    yaw_x, pid_u, pid_g, yaw_u, yaw_g = s[0:2], s[2:3], s[3:7], s[7:8], s[8:13]
    xc, ev, law_g, work = s[13:21], s[21:45], s[45:54], s[54:]
    rate_bounded_pid(t, x, p_pid, z_pid, pid_u, pid_g, parts[:2])
    u1 = pid_u[0]
    yaw_x[0], yaw_x[1] = x[_PHI] - p[0], x[_PHI_DOT]
    sliding_mode(t, yaw_x, p_yaw, z_yaw, yaw_u, yaw_g, parts[2:])
    quadrotor_to_cascade(x, u1, xc)
    quadrotor_form(1.0, xc, p_form, ev)
    xi_sq = 0.0
    if p_law[7] != 0.0:
        xi_sq += xc[6] * xc[6]  # xi(x) = x4 (5.34), summed from 0 as the Python law does
        xi_sq += xc[7] * xc[7]
    cascade_law(xc, ev, xi_sq, p_law, work, law_g)
    u2, u3, u4 = law_g[7], law_g[8], yaw_u[0]
    u[0], u[1], u[2], u[3] = u1, u2, u3, u4
    g[0], g[1], g[2], g[3] = pid_g[0], pid_g[1], pid_g[2], pid_g[3]
    g[4], g[5], g[6] = yaw_g[0], yaw_g[3], yaw_g[4]  # s_phi, u4_eq, u4_sw
    g[7], g[8], g[9], g[10] = xc[0], xc[1], xc[2], xc[3]
    for i in range(7):  # s1, s2, u_eq1, u_eq2, u_sw1, u_sw2, M
        g[11 + i] = law_g[i]
    for i in range(4):  # F1..F4: the inverse of 5.21
        w = p[3 + 4 * i : 7 + 4 * i]
        g[18 + i] = w[0] * u1 + w[1] * u2 + w[2] * u3 + w[3] * u4


class QuadrotorCascadeControl(CompiledController):
    """u = (u1, u2, u3, u4) for the reduced quadrotor model from a :class:`QuadrotorCascadeDesign`
    (kernel ``quadrotor_cascade``, calling the three laws' kernels).

    Diagnostics: the thrust law's (u1_d, u1_dot, z_error_integral, thrust_error_integral),
    the yaw law's (s_phi, u4_eq, u4_sw; u4_sw includes the -k_phi s_phi term), the cascade
    coordinates x1, x2 (x1_1, x1_2, x2_1, x2_2), the cascade law's (s1, s2, u_eq1, u_eq2,
    u_sw1, u_sw2, M) and the rotor forces F1..F4 (N).
    """

    input_names = ("u1", "u2", "u3", "u4")
    diagnostic_names = (
        "u1_d",
        "u1_dot",
        "z_error_integral",
        "thrust_error_integral",
        "s_phi",
        "u4_eq",
        "u4_sw",
        "x1_1",
        "x1_2",
        "x2_1",
        "x2_2",
        "s1",
        "s2",
        "u_eq1",
        "u_eq2",
        "u_sw1",
        "u_sw2",
        "M",
        "F1",
        "F2",
        "F3",
        "F4",
    )

    def __init__(self, design: QuadrotorCascadeDesign) -> None:
        self.design = design
        self.thrust = RateBoundedPid(
            design.thrust,
            output_index=_Z,
            rate_index=_Z_DOT,
            n_states=len(STATE_NAMES),
            input_gain=TiltCosine(),
            input_name="u1",
        )
        yaw = design.yaw
        self.yaw = SlidingModeControl(
            C=(yaw.c, 1.0),
            CB=1.0,
            drift=LinearForm((0.0, yaw.c)),  # C A x on (phi - phi_d, phi')
            M=yaw.M,
            epsilon=0.0,  # sgn(s_phi), as printed in 5.28
            linear_gain=yaw.k,  # the -k_phi s_phi reaching term of 5.28
            input_name="u4",
        )
        self.yaw_reference = float(yaw.reference)
        self.cascade = CascadeSlidingModeLaw(design.cascade, design.form)
        unmix = np.linalg.inv(design.params.mixer())
        self._unmix = tuple(tuple(float(v) for v in row) for row in unmix)
        pid, yaw_law = self.thrust.compiled(), self.yaw.compiled()
        p = vector(
            [self.yaw_reference, len(pid.p), len(yaw_law.p)]
            + [v for row in self._unmix for v in row]
            + [*pid.p, *yaw_law.p, *self.cascade.p, *design.form.p]
        )
        z = np.zeros(_Z_PID + _Z_YAW + 54 + len(_work(2)))
        self._use(quadrotor_cascade, p, z, [*pid.parts, *yaw_law.parts], n_x=len(STATE_NAMES))
        # The thrust and yaw laws keep their state in this controller's z (shared views).
        self.thrust._share(z[:_Z_PID])
        self.yaw._share(z[_Z_PID : _Z_PID + _Z_YAW])

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != len(STATE_NAMES):
            raise ValueError(f"x0 must have length {len(STATE_NAMES)}, got {len(x0)}")
        x0 = [float(v) for v in x0]
        self.thrust.reset(x0, t0)
        self.yaw.reset((x0[_PHI] - self.yaw_reference, x0[_PHI_DOT]), t0)
