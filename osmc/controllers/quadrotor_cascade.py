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
        unmix = np.linalg.inv(design.params.mixer())
        self._unmix = tuple(tuple(float(v) for v in row) for row in unmix)
        # Hot path: the three laws' calls as bound methods (calling an object goes through
        # its type's __call__ slot, a bound method does not) and the inverse of 5.21 as 16
        # floats, looked up once.
        self._thrust = self.thrust.__call__
        self._yaw = self.yaw.__call__
        self._cascade = self.cascade
        self._unmix_flat = tuple(v for row in self._unmix for v in row)

    def _yaw_state(self, x: Sequence[float]) -> tuple[float, float]:
        return (x[_PHI] - self.yaw_reference, x[_PHI_DOT])

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != len(STATE_NAMES):
            raise ValueError(f"x0 must have length {len(STATE_NAMES)}, got {len(x0)}")
        x0 = [float(v) for v in x0]
        self.thrust.reset(x0, t0)
        self.yaw.reset(self._yaw_state(x0), t0)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        (u1,), (u1_d, u1_dot, z_int, thrust_int) = self._thrust(t, x)
        # _yaw_state; SlidingModeControl diagnostics: (s, phi, phi_dot, u_eq, u_sw), u_sw
        # holding -k s too.
        (u4,), (s_phi, _, _, u4_eq, u4_sw) = self._yaw(
            t, (x[_PHI] - self.yaw_reference, x[_PHI_DOT])
        )
        xc = to_cascade(x, u1)
        (u2, u3), (s1, s2), (u_eq1, u_eq2), (u_sw1, u_sw2), M = self._cascade(xc)
        x1_1, x1_2, x2_1, x2_2, _, _, _, _ = xc
        w10, w11, w12, w13, w20, w21, w22, w23, w30, w31, w32, w33, w40, w41, w42, w43 = (
            self._unmix_flat
        )
        return (u1, u2, u3, u4), (
            u1_d,
            u1_dot,
            z_int,
            thrust_int,
            s_phi,
            u4_eq,
            u4_sw,
            x1_1,
            x1_2,
            x2_1,
            x2_2,
            s1,
            s2,
            u_eq1,
            u_eq2,
            u_sw1,
            u_sw2,
            M,
            w10 * u1 + w11 * u2 + w12 * u3 + w13 * u4,  # F1..F4: the inverse of 5.21
            w20 * u1 + w21 * u2 + w22 * u3 + w23 * u4,
            w30 * u1 + w31 * u2 + w32 * u3 + w33 * u4,
            w40 * u1 + w41 * u2 + w42 * u3 + w43 * u4,
        )
