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

from osmc.controllers.base import Controller
from osmc.controllers.cascade_sliding_mode import CascadeSlidingModeLaw
from osmc.controllers.rate_bounded_pid import RateBoundedPid
from osmc.controllers.sliding_mode import LinearForm, SlidingModeControl
from osmc.design.quadrotor_cascade import QuadrotorCascadeDesign
from osmc.systems.quadrotor import STATE_NAMES, to_cascade

__all__ = ["QuadrotorCascadeControl"]

_Z, _Z_DOT = STATE_NAMES.index("z"), STATE_NAMES.index("z_dot")
_PHI, _PHI_DOT = STATE_NAMES.index("phi"), STATE_NAMES.index("phi_dot")


def _tilt_cosine(x: Sequence[float]) -> float:
    """cos(theta) cos(psi), the divisor of 5.24."""
    return math.cos(x[3]) * math.cos(x[4])


class QuadrotorCascadeControl(Controller):
    """u = (u1, u2, u3, u4) for the reduced quadrotor model from a :class:`QuadrotorCascadeDesign`.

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
            input_gain=_tilt_cosine,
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
        self._cascade = self.cascade.fn
        unmix = np.linalg.inv(design.params.mixer())
        self._unmix = tuple(tuple(float(v) for v in row) for row in unmix)

    def _yaw_state(self, x: Sequence[float]) -> tuple[float, float]:
        return (x[_PHI] - self.yaw_reference, x[_PHI_DOT])

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != len(STATE_NAMES):
            raise ValueError(f"x0 must have length {len(STATE_NAMES)}, got {len(x0)}")
        x0 = [float(v) for v in x0]
        self.thrust.reset(x0, t0)
        self.yaw.reset(self._yaw_state(x0), t0)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        (u1,), thrust_diag = self.thrust(t, x)
        (u4,), yaw_diag = self.yaw(t, (x[_PHI] - self.yaw_reference, x[_PHI_DOT]))  # _yaw_state
        xc = to_cascade(x, u1)
        (u2, u3), s, u_eq, u_sw, M = self._cascade(xc)
        u = (u1, u2, u3, u4)
        w1, w2, w3, w4 = self._unmix
        forces = (
            w1[0] * u1 + w1[1] * u2 + w1[2] * u3 + w1[3] * u4,
            w2[0] * u1 + w2[1] * u2 + w2[2] * u3 + w2[3] * u4,
            w3[0] * u1 + w3[1] * u2 + w3[2] * u3 + w3[3] * u4,
            w4[0] * u1 + w4[1] * u2 + w4[2] * u3 + w4[3] * u4,
        )
        # SlidingModeControl diagnostics: (s, phi, phi_dot, u_eq, u_sw); u_sw holds -k s too.
        yaw_out = (yaw_diag[0], yaw_diag[3], yaw_diag[4])
        return u, (*thrust_diag, *yaw_out, *xc[:4], *s, *u_eq, *u_sw, M, *forces)
