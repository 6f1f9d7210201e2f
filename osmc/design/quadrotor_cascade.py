"""Design of the quadrotor flight controller of §5.2.4 (l. 6340-6530, Tables 5.3-5.4).

Three independent laws (l. 6335-6380):

- altitude: the rate-bounded PID 5.24-5.25 on the thrust u1
  (:func:`~osmc.controllers.rate_bounded_pid.rate_bounded_pid_design`);
- yaw: the sliding-mode law 5.28 on s_phi = c_phi (phi - phi_d) + phi'
  (:class:`YawSlidingModeDesign`);
- (x, y, theta, psi): the cascaded-form SMC, Case 1 (§5.2.2) on the cascade form obtained
  with the transformation 5.31 (:class:`~osmc.systems.quadrotor.QuadrotorCascadeForm`,
  :func:`~osmc.design.cascade.cascade_smc_design`).

The disturbance bounds of 5.32-5.34 are computed here from the plant and the thrust law:
|u1'| <= k (5.27) and |u1| >= (g - eta)/|cos theta cos psi| (5.30) give

    d1 = k / (g - eta),   d2 = k / (g - eta) + max(K1, K2)/m,   d3 = 0,
    d4 = max(l K4/I1, l K5/I2),   beta1 = beta2 = 0,   beta3 (printed 2; ||df1/dx3|| <= 1).

Decision (switching gain). Table 5.4 prints a constant M = 5 next to rho = 1; the text's M of
5.6 is (c1 d1 + c2 d2) ||E1|| + beta3 d4 ||x4|| + rho (Case 1 with beta1 = beta2 = d3 = 0).
The published design uses the printed constant (``state_dependent_gain=False``); the
variant with the text's state-dependent M(x) is ``state_dependent_gain=True``. The constant
M = 5 meets the formula only while (c1 d1 + c2 d2) ||E1|| + beta3 d4 ||x4|| <= M - rho = 4,
i.e. ||E1|| <= 0.167 at x4 = 0; at the initial state of Table 5.3 ||E1|| = sqrt(5)/12.8 =
0.175 (``required_switching_gain`` reports the value).

Decision (mu). Table 5.4 prints mu = 10, which no equation of §5.2.4 uses. It is kept in
:class:`QuadrotorControlData` for the record and used nowhere; the published laws use the
discontinuous sign of 5.6 and 5.28. ``switching_epsilon`` gives a boundary-layer variant
(sign(s) -> sat(s / epsilon)) of the cascade law.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from osmc.controllers.rate_bounded_pid import RateBoundedPidDesign, rate_bounded_pid_design
from osmc.design.cascade import CascadeSMCDesign, DisturbanceBounds, cascade_smc_design
from osmc.design.checks import check_positive
from osmc.systems.quadrotor import QuadrotorCascadeForm, QuadrotorParameters, to_cascade

__all__ = [
    "TABLE_5_4",
    "QuadrotorCascadeDesign",
    "QuadrotorControlData",
    "YawSlidingModeDesign",
    "disturbance_bounds",
    "quadrotor_cascade_design",
    "required_switching_gain",
]


@dataclass(frozen=True)
class QuadrotorControlData:
    """The controller parameters of Table 5.4 (problem data, not designed here).

    Attributes (units for u1 in m/s^2, angles in rad):
        kz1, kz2, kz3: PID gains of 5.24 on z (1/s^2, 1/s^3, 1/s).
        k0, k1, k, epsilon: rate loop of 5.25: integral gain (1/s), proportional gain (1),
            the bound k on |u1'| (m/s^3) and the linear band eps of sat (m/s^2).
        c_phi, k_phi, M_phi: yaw law 5.28 (1/s, 1/s, rad/s^2).
        mu: printed in Table 5.4, used by no equation (see the module docstring).
        c: cascade surface coefficients (c1, c2, c3) of Case 1.
        M, rho, lam: switching gain, reaching margin and proportional gain of 5.6.
        beta3: bound on ||df1/dx3|| (Assumption 6, l. 6530).
        eta: the bound of 5.29 on |u1 - g/(cos theta cos psi)| after the transient (m/s^2).
        z_d: desired altitude (m); phi_d: desired yaw (rad).
    """

    kz1: float
    kz2: float
    kz3: float
    k0: float
    k1: float
    k: float
    epsilon: float
    c_phi: float
    k_phi: float
    M_phi: float
    mu: float
    c: tuple[float, float, float]
    M: float
    rho: float
    lam: float
    beta3: float
    eta: float
    z_d: float
    phi_d: float


# Table 5.4 (l. 6514-6521).
TABLE_5_4 = QuadrotorControlData(
    kz1=1.0,
    kz2=0.1,
    kz3=1.0,
    k0=1.0,
    k1=5.0,
    k=5.0,
    epsilon=0.1,
    c_phi=1.0,
    k_phi=0.1,
    M_phi=5.0,
    mu=10.0,
    c=(20.0, 22.0, 8.0),
    M=5.0,
    rho=1.0,
    lam=0.1,
    beta3=2.0,
    eta=1.0,
    z_d=3.0,
    phi_d=math.pi / 3.0,
)


@dataclass(frozen=True)
class YawSlidingModeDesign:
    """The yaw law 5.28: s = c (phi - phi_d) + phi', u4 = -c phi' - M sgn(s) - k s.

    Attributes:
        c: surface slope (1/s); on s = 0, phi - phi_d decays as exp(-c t).
        M: switching gain (rad/s^2).
        k: proportional reaching gain (1/s).
        reference: phi_d (rad).
        reaching_time_bound: |s(0)| / M for the initial yaw error of ``phi0`` (s), the time
            by which s' = -M sgn(s) - k s (drag neglected) reaches s = 0.
    """

    c: float
    M: float
    k: float
    reference: float
    reaching_time_bound: float


def _yaw_design(data: QuadrotorControlData, phi0: float, phi_dot0: float) -> YawSlidingModeDesign:
    c = check_positive("c_phi", data.c_phi)
    M = check_positive("M_phi", data.M_phi)
    k = check_positive("k_phi", data.k_phi)
    s0 = c * (phi0 - data.phi_d) + phi_dot0
    return YawSlidingModeDesign(
        c=c, M=M, k=k, reference=float(data.phi_d), reaching_time_bound=abs(s0) / M
    )


def disturbance_bounds(
    params: QuadrotorParameters, data: QuadrotorControlData
) -> DisturbanceBounds:
    """The constants of 5.32-5.34 (see the module docstring)."""
    g_eta = params.gravity - data.eta
    if not g_eta > 0.0:
        raise ValueError(f"eta={data.eta!r} must be below g={params.gravity!r} (5.30)")
    d1 = data.k / g_eta
    d2 = d1 + max(params.drag_x, params.drag_y) / params.mass
    d4 = max(
        params.arm_length * params.drag_pitch / params.inertia_pitch,
        params.arm_length * params.drag_roll / params.inertia_roll,
    )
    return DisturbanceBounds(d1=d1, d2=d2, d3=0.0, d4=d4, beta_u=float(data.beta3))


def required_switching_gain(
    bounds: DisturbanceBounds, c: Sequence[float], rho: float, cascade_state: Sequence[float]
) -> float:
    """The text's M of 5.6 at a cascade state: (c1 d1 + c2 d2 + c3 b1 d1 + c3 b2 d2) ||E1||
    + beta3 (d3 + d4 ||x4||) + rho, with E1 = (x1, x2, f1(x3))."""
    x = [float(v) for v in cascade_state]
    f1 = (math.sin(x[4]) * math.cos(x[5]), math.sin(x[5]))
    e1 = math.sqrt(sum(v * v for v in (*x[0:4], *f1)))
    c1, c2, c3 = (float(v) for v in c)
    k = c1 * bounds.d1 + c2 * bounds.d2 + c3 * (bounds.beta1 * bounds.d1 + bounds.beta2 * bounds.d2)
    x4 = math.hypot(x[6], x[7])
    return k * e1 + bounds.beta_u * (bounds.d3 + bounds.d4 * x4) + float(rho)


@dataclass(frozen=True)
class QuadrotorCascadeDesign:
    """Everything the composite controller is built from.

    Attributes:
        params: the plant constants.
        data: the problem data (Table 5.4).
        thrust: the rate-bounded PID on u1 (reference z_d, feedforward g).
        yaw: the yaw sliding-mode law.
        form: the cascade form of (x, y, theta, psi).
        bounds: the disturbance bounds 5.32-5.34.
        cascade: the cascaded-form SMC design (Case 1).
        initial_required_gain: the text's M(x) at the initial state (with u1(0) = u1d(0)).
    """

    params: QuadrotorParameters
    data: QuadrotorControlData
    thrust: RateBoundedPidDesign
    yaw: YawSlidingModeDesign
    form: QuadrotorCascadeForm
    bounds: DisturbanceBounds
    cascade: CascadeSMCDesign
    initial_required_gain: float


def _check_initial_state(x0: Sequence[float]) -> np.ndarray:
    arr = np.asarray(x0, dtype=float)
    if arr.shape != (12,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"x0 must be a finite 12-state, got {list(x0)!r}")
    return arr


def quadrotor_cascade_design(
    params: QuadrotorParameters,
    data: QuadrotorControlData,
    x0: Sequence[float],
    *,
    state_dependent_gain: bool = False,
    switching_epsilon: float = 0.0,
) -> QuadrotorCascadeDesign:
    """Build the three laws of §5.2.4 from the plant constants and Table 5.4.

    Args:
        params: the plant (Table 5.3, C chosen).
        data: the controller parameters (Table 5.4).
        x0: the initial 12-state (for u1(0) = u1d(0), the yaw reaching time and the
            switching-gain check at t = 0).
        state_dependent_gain: use the text's M(x) of 5.6 instead of the printed M.
        switching_epsilon: boundary layer of the cascade law's sign (0: sign, as printed).
    """
    x0 = _check_initial_state(x0)
    thrust = rate_bounded_pid_design(
        kp=data.kz1,
        ki=data.kz2,
        kd=data.kz3,
        rate_bound=data.k,
        k0=data.k0,
        k1=data.k1,
        epsilon=data.epsilon,
        reference=data.z_d,
        feedforward=params.gravity,
    )
    yaw = _yaw_design(data, float(x0[5]), float(x0[11]))
    form = QuadrotorCascadeForm(params, yaw=data.phi_d)
    bounds = disturbance_bounds(params, data)
    samples = [
        [0.1, -0.05, 0.02, 0.03, 0.3, -0.2, 0.5, -0.4],
        [-0.2, 0.1, -0.1, 0.05, -0.6, 0.7, -1.0, 0.3],
        [0.0, 0.0, 0.0, 0.0, 1.2, 1.2, 0.2, 0.2],
    ]
    cascade = cascade_smc_design(
        form,
        data.c,
        lam=data.lam,
        rho=data.rho,
        M=None if state_dependent_gain else data.M,
        bounds=bounds,
        epsilon=switching_epsilon,
        samples=samples,
        x3_box=(1.5, 1.5),
    )
    cc = math.cos(x0[3]) * math.cos(x0[4])
    u1_0 = (
        data.kz1 * (data.z_d - x0[2]) - data.kz3 * x0[8] + params.gravity
    ) / cc  # u1(0) = u1d(0), 5.24 with zero integral
    required = required_switching_gain(bounds, data.c, data.rho, to_cascade(x0.tolist(), u1_0))
    return QuadrotorCascadeDesign(
        params=params,
        data=data,
        thrust=thrust,
        yaw=yaw,
        form=form,
        bounds=bounds,
        cascade=cascade,
        initial_required_gain=required,
    )
