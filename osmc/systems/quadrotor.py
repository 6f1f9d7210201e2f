"""Quadrotor helicopter, reduced model of §5.2.4 (eqs 5.20-5.23), and the cascade form (5.31).

State (12, SI units, angles in rad)::

    x = (x, y, z, theta, psi, phi, x', y', z', theta', psi', phi')

(x, y, z) is the position of the centre of mass in the world frame (z up); the Euler angles
are yaw phi about z, pitch theta about y and roll psi about x, composed as

    R = Rz(phi) Ry(theta) Rx(psi)      (body -> world)

Inputs are the virtual controls of eq. 5.21 in the reduced model's own units: u1 the total
thrust per unit mass (m/s^2), u2, u3, u4 the pitch, roll and yaw angular accelerations
(rad/s^2). Disturbances are six additive generalised accelerations, one per second-order
row (m/s^2 for x, y, z; rad/s^2 for theta, psi, phi); the dissertation uses none.

Reduced model (eq. 5.20, with the z row corrected)::

    x''     = u1 (cos phi sin theta cos psi + sin phi sin psi) - K1 x'/m
    y''     = u1 (sin phi sin theta cos psi - cos phi sin psi) - K2 y'/m
    z''     = u1 cos theta cos psi - g - K3 z'/m
    theta'' = u2 - l K4 theta'/I1
    psi''   = u3 - l K5 psi'/I2
    phi''   = u4 - K6 phi'/I3

Decision (the z row). Eq. 5.20 prints z'' = u1 cos(phi) cos(psi) - g - K3 z'/m, eq. 5.22
prints u1 cos(theta) cos(psi). The thrust m u1 acts along the body z axis, so the world
acceleration is u1 R e3, and for R = Rz(phi) Ry(theta) Rx(psi)::

    Rx(psi) e3 = (0, -sin psi, cos psi)
    Ry(theta) . = (sin theta cos psi, -sin psi, cos theta cos psi)
    Rz(phi) .   = (cos phi sin theta cos psi + sin phi sin psi,
                   sin phi sin theta cos psi - cos phi sin psi,
                   cos theta cos psi)

The x and y rows match 5.20 and 5.23 exactly; the z row is cos(theta) cos(psi) (yaw about
the thrust axis cannot change the vertical thrust component), as in 5.22 and in the thrust
law 5.24, which divides by cos(theta) cos(psi). 5.20's z row is a typo; this module uses
5.22. ``thrust_direction`` returns R e3 and a test checks it against the matrix product.

The angular rows are the dissertation's: Euler-angle accelerations driven directly by the
body moments divided by the principal inertias (no gyroscopic or Euler-rate kinematic
terms); drag K4, K5 act at the arm l (l K4 theta' is a moment), K6 directly (Table 5.3 gives
K4 = K5 = K6 in N s/rad). These are the reduced model's approximations of the rigid body.

Rotor forces (eq. 5.21), rotors 1-4 at body (x, y) = (+l, -l), (+l, +l), (-l, +l),
(-l, -l), thrust F_i along body z, yaw moment C F_i with alternating signs::

    u1 = (F1 + F2 + F3 + F4)/m
    u2 = l (-F1 - F2 + F3 + F4)/I1     (moment about y of forces at x = +-l)
    u3 = l (-F1 + F2 + F3 - F4)/I2     (moment about x of forces at y = +-l)
    u4 = C (F1 - F2 + F3 - F4)/I3

The sign pattern is a Hadamard matrix H (H H' = 4 I), so the inverse is exact:
F = H' diag(m, I1/l, I2/l, I3/C) u / 4.

Decision (negative thrust). The reduced model is linear in F and allows any real F_i,
negative ones included (Fig. 5.8 shows F4 < 0). A fixed-pitch rotor cannot push; nothing
here clips, and the closed-loop minimum F_i is reported as a published entry.

Decision (C). The force-to-moment factor C (m, yaw moment per newton of rotor thrust) is not
given (Table 5.3 omits it). C = 1 m is used. At t = 0 the published laws fix
u(0) = (12.8, -5.3125, 5.15625, 5.1047) whatever C is, and the inverse of 5.21 gives
F_i(0) = a_i + b_i / C; the tick labels of Fig. 5.8 (F1, F2 in [0, 20] N, F3 in [0, 10] N)
hold F1(0)..F3(0) only for C in [0.83, 1.16] m, and C = 1 m is the round value inside
(F(0) = (9.83, 19.57, 9.35, -13.15) N; no C > 0 puts F4(0) inside its [-10, 10] N axis, see
the published entry fig5.8.F_t0). A physical propeller has C of order 0.01-0.05 m; with
such a C the yaw law 5.28 would need rotor forces of hundreds of newtons. Positions and
angles do not depend on C (the laws command u, not F); only F does.

Cascade form (eq. 5.31). With T = u1 T^(phi), T^ = [[cos phi, sin phi], [sin phi, -cos phi]]
(T^ is a reflection: T^^-1 = T^, det T = -u1^2)::

    x1 = T^-1 (x, y),  x2 = T^-1 (x', y'),  x3 = (theta, psi),  x4 = (theta', psi')

and, for constant u1 and phi, (5.23) becomes the cascaded normal form (5.2)::

    x1' = x2 + d1,            d1 = -(u1'/u1) x1
    x2' = f1(x3) + d2,        f1 = (sin theta cos psi, sin psi),
                              d2 = -(u1'/u1) x2 - T^ diag(K1/m, K2/m) T^ x2
    x3' = x4
    x4' = u + d3,             u = (u2, u3), d3 = -diag(l K4/I1, l K5/I2) x4

The dissertation assumes phi constant (it converges first); the exact derivative has one
more term per block, phi' J x1 and phi' J x2 with J = [[0, -1], [1, 0]] (because
T^'(phi) T^(phi) = J). ``cascade_derivative`` gives the exact derivative and
``cascade_disturbances`` the book's split; tests check both against finite differences.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numba import types as nt

from osmc.design.cascade import CascadeForm
from osmc.design.checks import check_positive
from osmc.kernels import DOMAIN, F8, FORM, HOLD, MAP, RATES, VEC, entry, kernel, rk4, vector
from osmc.systems.base import ContinuousPlant, DomainKernel, RatesKernel, check_vector

__all__ = [
    "ROTOR_POSITIONS",
    "ROTOR_YAW_SIGNS",
    "Quadrotor",
    "QuadrotorCascadeForm",
    "QuadrotorParameters",
    "cascade_derivative",
    "cascade_disturbances",
    "cascade_drift",
    "from_cascade",
    "inputs_to_rotor_forces",
    "rotation_matrix",
    "rotor_forces_to_inputs",
    "thrust_direction",
    "to_cascade",
]

# Rotor i sits at body (x, y) = ROTOR_POSITIONS[i] * l (SPEC; consistent with eq. 5.21).
ROTOR_POSITIONS = ((1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0))
# Yaw moment of rotor i is ROTOR_YAW_SIGNS[i] * C * F_i (eq. 5.21, u4 row).
ROTOR_YAW_SIGNS = (1.0, -1.0, 1.0, -1.0)

STATE_NAMES = (
    "x",
    "y",
    "z",
    "theta",
    "psi",
    "phi",
    "x_dot",
    "y_dot",
    "z_dot",
    "theta_dot",
    "psi_dot",
    "phi_dot",
)

_HALF_PI = 0.5 * math.pi
_isfinite = math.isfinite  # bound once for the hot path


@dataclass(frozen=True)
class QuadrotorParameters:
    """Physical constants of the quadrotor (Table 5.3, l. 6503-6512, except C).

    Attributes:
        mass: m, total mass, kg.
        inertia_pitch: I1, moment of inertia about the body y axis (pitch theta), kg m^2.
        inertia_roll: I2, moment of inertia about the body x axis (roll psi), kg m^2.
        inertia_yaw: I3, moment of inertia about the body z axis (yaw phi), kg m^2.
        arm_length: l, "half length of the helicopter": rotors at (+-l, +-l), m.
        drag_x, drag_y, drag_z: K1, K2, K3, linear translational drag, N s/m.
        drag_pitch, drag_roll: K4, K5, drag at the arm (moment l K theta'), N s/rad.
        drag_yaw: K6, yaw drag (moment K6 phi'), N m s/rad (Table 5.3 prints N s/rad).
        gravity: g, m/s^2.
        moment_factor: C, yaw moment per newton of rotor thrust, m. Not given by the
            dissertation; 1 m is this project's choice (see the module docstring).
    """

    mass: float = 2.0  # m, kg (Table 5.3)
    inertia_pitch: float = 1.25  # I1, kg m^2 (Table 5.3: "1.25 N s^2/rad")
    inertia_roll: float = 1.25  # I2, kg m^2 (Table 5.3)
    inertia_yaw: float = 2.5  # I3, kg m^2 (Table 5.3)
    arm_length: float = 0.2  # l, m (Table 5.3)
    drag_x: float = 0.010  # K1, N s/m (Table 5.3)
    drag_y: float = 0.010  # K2, N s/m (Table 5.3)
    drag_z: float = 0.010  # K3, N s/m (Table 5.3)
    drag_pitch: float = 0.012  # K4, N s/rad (Table 5.3)
    drag_roll: float = 0.012  # K5, N s/rad (Table 5.3)
    drag_yaw: float = 0.012  # K6, N m s/rad (Table 5.3)
    gravity: float = 9.8  # g, m/s^2 (Table 5.3)
    moment_factor: float = 1.0  # C, m: not in the dissertation (see module docstring)

    def __post_init__(self) -> None:
        for name in (
            "mass",
            "inertia_pitch",
            "inertia_roll",
            "inertia_yaw",
            "arm_length",
            "gravity",
            "moment_factor",
        ):
            check_positive(name, getattr(self, name))
        for name in ("drag_x", "drag_y", "drag_z", "drag_pitch", "drag_roll", "drag_yaw"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be >= 0, got {value!r}")

    def mixer(self) -> np.ndarray:
        """The (4, 4) matrix A of eq. 5.21: (u1, u2, u3, u4) = A (F1, F2, F3, F4)."""
        m, l_arm, C = self.mass, self.arm_length, self.moment_factor
        return np.array(
            [
                [1.0 / m] * 4,
                [-l_arm / self.inertia_pitch * px for px, _ in ROTOR_POSITIONS],
                [l_arm / self.inertia_roll * py for _, py in ROTOR_POSITIONS],
                [C / self.inertia_yaw * sgn for sgn in ROTOR_YAW_SIGNS],
            ]
        )


@kernel(nt.void(VEC, VEC, VEC), inline=True)
def forces_to_inputs(F, p, u):
    """Eq. 5.21: u = A F, each row summed left to right from 0; p = A row by row."""
    for i in range(4):
        acc = 0.0
        for j in range(4):
            acc += p[4 * i + j] * F[j]
        u[i] = acc


_H = ((1.0, 1.0, 1.0, 1.0), (-1.0, -1.0, 1.0, 1.0), (-1.0, 1.0, 1.0, -1.0), (1.0, -1.0, 1.0, -1.0))


@kernel(nt.void(VEC, VEC, VEC), inline=True)
def inputs_to_forces(u, p, F):
    """The inverse of 5.21 by H H' = 4 I (exact, no matrix inversion): the generalised
    forces g = (m u1, I1/l u2, I2/l u3, I3/C u4) (N), then F_j = sum_i H_ij g_i / 4, summed
    left to right from 0; p = (m, I1/l, I2/l, I3/C)."""
    g0, g1, g2, g3 = p[0] * u[0], p[1] * u[1], p[2] * u[2], p[3] * u[3]
    for j in range(4):
        F[j] = (0.0 + _H[0][j] * g0 + _H[1][j] * g1 + _H[2][j] * g2 + _H[3][j] * g3) / 4.0


def rotor_forces_to_inputs(
    forces: Sequence[float], params: QuadrotorParameters | None = None
) -> np.ndarray:
    """Eq. 5.21: rotor thrusts (F1, F2, F3, F4) in N -> (u1, u2, u3, u4)
    (:func:`forces_to_inputs`)."""
    params = params or QuadrotorParameters()
    u = np.empty(4)
    forces_to_inputs(vector(check_vector("forces", forces, 4)), mixing(params), u)
    return u


def inputs_to_rotor_forces(
    inputs: Sequence[float], params: QuadrotorParameters | None = None
) -> np.ndarray:
    """Inverse of eq. 5.21: (u1, u2, u3, u4) -> rotor thrusts (F1, F2, F3, F4) in N
    (:func:`inputs_to_forces`). Negative thrusts are returned as they are (the reduced
    model allows them).
    """
    params = params or QuadrotorParameters()
    F = np.empty(4)
    inputs_to_forces(vector(check_vector("inputs", inputs, 4)), unmixing(params), F)
    return F


def mixing(params: QuadrotorParameters) -> np.ndarray:
    """The parameters of :func:`forces_to_inputs`: A of 5.21, row by row."""
    return vector(params.mixer())


def unmixing(params: QuadrotorParameters) -> np.ndarray:
    """The parameters of :func:`inputs_to_forces`: (m, I1/l, I2/l, I3/C)."""
    p = params
    pitch, roll = p.inertia_pitch / p.arm_length, p.inertia_roll / p.arm_length
    return vector([p.mass, pitch, roll, p.inertia_yaw / p.moment_factor])


def rotation_matrix(phi: float, theta: float, psi: float) -> np.ndarray:
    """R = Rz(phi) Ry(theta) Rx(psi) (body -> world): yaw phi, pitch theta, roll psi (rad)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    Rz = np.array([[cf, -sf, 0.0], [sf, cf, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    return Rz @ Ry @ Rx


@kernel(nt.UniTuple(F8, 3)(F8, F8, F8), inline=True)
def thrust_axis(phi, theta, psi):
    """R e3 (:func:`thrust_direction`), the helper of ``quadrotor_rates``."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return (cf * st * cp + sf * sp, sf * st * cp - cf * sp, ct * cp)


def thrust_direction(phi: float, theta: float, psi: float) -> tuple[float, float, float]:
    """R e3, the world direction of the body z axis (the thrust), in closed form (kernel
    ``thrust_axis``)."""
    return entry(thrust_axis)(float(phi), float(theta), float(psi))


@kernel(RATES)
def quadrotor_rates(t, x, u, d, p, out):
    """Eq. 5.20 (z row as in 5.22) with the additive disturbances d; p = (m, K1, K2, K3,
    g, l, K4, K5, K6, I1, I2, I3) (:meth:`Quadrotor.compiled_rates`)."""
    m, k1, k2, k3, g = p[0], p[1], p[2], p[3], p[4]
    l_arm, k4, k5, k6, i1, i2, i3 = p[5], p[6], p[7], p[8], p[9], p[10], p[11]
    theta, psi, phi = x[3], x[4], x[5]
    vx, vy, vz, wt, wp, wf = x[6], x[7], x[8], x[9], x[10], x[11]
    u1 = u[0]
    ax, ay, az = thrust_axis(phi, theta, psi)
    out[0], out[1], out[2], out[3], out[4], out[5] = vx, vy, vz, wt, wp, wf
    out[6] = u1 * ax - k1 * vx / m + d[0]
    out[7] = u1 * ay - k2 * vy / m + d[1]
    out[8] = u1 * az - g - k3 * vz / m + d[2]
    out[9] = u[1] - l_arm * k4 * wt / i1 + d[3]
    out[10] = u[2] - l_arm * k5 * wp / i2 + d[4]
    out[11] = u[3] - k6 * wf / i3 + d[5]


@kernel(HOLD)
def quadrotor_hold(t, x, u, d, p, rates_at, rows, substeps, h, work, x_next):
    """RK4 across a hold interval (``osmc.kernels.rk4``), ``quadrotor_rates`` inlined."""
    rk4(quadrotor_rates, t, x, u, d, p, substeps, h, work, x_next)


@kernel(DOMAIN)
def quadrotor_domain(x, p):
    """0 inside (theta, psi) in (-pi/2, pi/2)^2, 1 for |theta| >= pi/2, 2 for |psi| >= pi/2
    (:meth:`Quadrotor.domain_violation`: a NaN angle counts as inside, as there)."""
    theta, psi = x[3], x[4]
    if -_HALF_PI < theta < _HALF_PI and -_HALF_PI < psi < _HALF_PI:
        return 0
    if abs(theta) >= _HALF_PI:
        return 1
    if abs(psi) >= _HALF_PI:
        return 2
    return 0


@dataclass(frozen=True)
class Quadrotor(ContinuousPlant):
    """The reduced quadrotor model, eqs 5.20 (z row as in 5.22) with u of eq. 5.21."""

    params: QuadrotorParameters = field(default_factory=QuadrotorParameters)

    state_names = STATE_NAMES
    input_names = ("u1", "u2", "u3", "u4")
    disturbance_names = ("d_x", "d_y", "d_z", "d_theta", "d_psi", "d_phi")

    def compiled_rates(self) -> RatesKernel:
        """x' as the kernel ``quadrotor_rates`` (``rates`` and ``f`` call it)."""
        p = self.params
        return RatesKernel(
            quadrotor_rates,
            vector(
                [
                    p.mass,
                    p.drag_x,
                    p.drag_y,
                    p.drag_z,
                    p.gravity,
                    p.arm_length,
                    p.drag_pitch,
                    p.drag_roll,
                    p.drag_yaw,
                    p.inertia_pitch,
                    p.inertia_roll,
                    p.inertia_yaw,
                ]
            ),
            quadrotor_hold,
        )

    def compiled_domain(self) -> DomainKernel:
        """The test of ``domain_violation`` as the kernel ``quadrotor_domain``."""
        return DomainKernel(quadrotor_domain, vector([]))

    def domain_violation(self, x: np.ndarray) -> str | None:
        """Outside (theta, psi) in (-pi/2, pi/2)^2 the Euler angles and the cascade form
        (det df1/dx3 = cos theta cos^2 psi > 0, l. 6526) are singular. The same test as the
        kernel ``quadrotor_domain`` (:meth:`compiled_domain`), here with the message."""
        if -_HALF_PI < x[3] < _HALF_PI and -_HALF_PI < x[4] < _HALF_PI:
            return None  # inside the chart (the common case, without a float or abs)
        theta, psi = float(x[3]), float(x[4])
        if abs(theta) >= 0.5 * math.pi:
            return f"|theta| = {abs(theta):.6g} rad >= pi/2 (Euler-angle singularity)"
        if abs(psi) >= 0.5 * math.pi:
            return f"|psi| = {abs(psi):.6g} rad >= pi/2 (Euler-angle singularity)"
        return None

    def hover_inputs(self) -> np.ndarray:
        """The equilibrium inputs at any position and yaw: u = (g, 0, 0, 0)."""
        return np.array([self.params.gravity, 0.0, 0.0, 0.0])


# ------------------------------------------------------------------ cascade form (5.31)
def _reflection(phi: float) -> tuple[float, float]:
    """(cos phi, sin phi): T^(phi) = [[c, s], [s, -c]] = T^(phi)^-1."""
    return math.cos(phi), math.sin(phi)


def _check_thrust(u1: float) -> float:
    u1 = float(u1)
    if not (math.isfinite(u1) and u1 != 0.0):
        raise ValueError(f"u1 must be finite and nonzero (det T = -u1^2), got {u1!r}")
    return u1


@kernel(nt.void(VEC, F8, VEC), inline=True)
def quadrotor_to_cascade(state, u1, out):
    """Eq. 5.31: out = (x1, x2, x3, x4) (8) from the 12-state and the thrust u1 (nonzero:
    :func:`to_cascade` checks it)."""
    px, py, yaw, vx, vy = state[0], state[1], state[5], state[6], state[7]
    c, sn = math.cos(yaw), math.sin(yaw)  # _reflection(yaw)
    out[0] = (c * px + sn * py) / u1
    out[1] = (sn * px - c * py) / u1
    out[2] = (c * vx + sn * vy) / u1
    out[3] = (sn * vx - c * vy) / u1
    out[4], out[5], out[6], out[7] = state[3], state[4], state[9], state[10]


def to_cascade(state: Sequence[float], u1: float) -> tuple[float, ...]:
    """Eq. 5.31: the cascade state (x1, x2, x3, x4), each block a 2-vector, as 8 floats.

    ``state`` is the 12-state of :class:`Quadrotor` (Python floats on the hot path);
    ``u1`` (m/s^2, nonzero) is the thrust in T = u1 T^(phi) (the rate-bounded thrust of eq.
    5.25 in the closed loop). The kernel ``quadrotor_to_cascade``, after the checks.
    """
    state = vector(state)
    if state.shape[0] != 12:
        raise ValueError(f"state must have 12 components, got {state.shape[0]}")
    if not (u1 != 0.0 and _isfinite(u1)):
        _check_thrust(u1)  # raises, naming the value
    out = np.empty(8)
    entry(quadrotor_to_cascade)(state, float(u1), out)
    return tuple(out.tolist())


def from_cascade(cascade: Sequence[float], u1: float, phi: float) -> tuple[float, ...]:
    """Inverse of eq. 5.31: (x, y, theta, psi, x', y', theta', psi') from the cascade state,
    the thrust u1 and the yaw phi (z, z', phi, phi' are not part of the transformation)."""
    if len(cascade) != 8:
        raise ValueError(f"cascade must have 8 components, got {len(cascade)}")
    u1 = _check_thrust(u1)
    c, sn = _reflection(phi)
    xc = cascade
    return (
        u1 * (c * xc[0] + sn * xc[1]),
        u1 * (sn * xc[0] - c * xc[1]),
        float(xc[4]),
        float(xc[5]),
        u1 * (c * xc[2] + sn * xc[3]),
        u1 * (sn * xc[2] - c * xc[3]),
        float(xc[6]),
        float(xc[7]),
    )


@kernel(FORM)
def quadrotor_form(case, x, p, out):
    """The cascade form 5.31 (:class:`QuadrotorCascadeForm`; p unused, empty): f1 = (st cp,
    sp), J1 = J2 = J4 = 0, J3 = [[ct cp, -st sp], [0, cp]], b = I (row by row), then Case 1
    (case == 1.0): e4_drift = (dJ3/dt) x4 along x3' = x4, or f2 = 0 (Case 2)."""
    theta, psi = x[4], x[5]
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    out[0], out[1] = st * cp, sp  # f1
    for i in range(2, 10):  # J1, J2
        out[i] = 0.0
    out[10], out[11], out[12], out[13] = ct * cp, -st * sp, 0.0, cp  # J3
    for i in range(14, 18):  # J4
        out[i] = 0.0
    out[18], out[19], out[20], out[21] = 1.0, 0.0, 0.0, 1.0  # b
    if case == 1.0:
        wt, wp = x[6], x[7]
        # d/dt of [[ct cp, -st sp], [0, cp]] times (wt, wp).
        out[22] = (-st * cp * wt - ct * sp * wp) * wt + (-ct * sp * wt - st * cp * wp) * wp
        out[23] = -sp * wp * wp
    else:
        out[22], out[23] = 0.0, 0.0  # f2


@kernel(MAP)
def quadrotor_xi(x, p, out):
    """xi(x) = x4 = (theta', psi'), the field of Assumption 8 (5.34)."""
    out[0], out[1] = x[6], x[7]


def cascade_drift(x3: Sequence[float]) -> tuple[tuple[float, float], tuple[tuple[float, ...], ...]]:
    """f1(x3) = (sin theta cos psi, sin psi) and df1/dx3 = [[ct cp, -st sp], [0, cp]]
    (l. 6476 and l. 6496), as Python floats (read from the kernel ``quadrotor_form``)."""
    x = vector([0.0, 0.0, 0.0, 0.0, float(x3[0]), float(x3[1]), 0.0, 0.0])
    out = np.empty(24)
    entry(quadrotor_form)(2.0, x, vector([]), out)
    v = out.tolist()
    return (v[0], v[1]), ((v[10], v[11]), (v[12], v[13]))


def _reflection_matrix(phi: float) -> np.ndarray:
    c, sn = _reflection(phi)
    return np.array([[c, sn], [sn, -c]])


def cascade_disturbances(
    state: Sequence[float],
    u1: float,
    u1_dot: float,
    params: QuadrotorParameters | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The dissertation's disturbances (d1, d2, d3) of the cascade form (l. 6478-6486).

    d1 = -(u1'/u1) x1, d2 = -(u1'/u1) x2 - T^ diag(K1/m, K2/m) T^ x2,
    d3 = -diag(l K4/I1, l K5/I2) x4, for phi constant (phi' = 0).
    """
    p = params or QuadrotorParameters()
    xc = np.asarray(to_cascade(state, u1))
    rate = float(u1_dot) / float(u1)
    x1, x2, x4 = xc[0:2], xc[2:4], xc[6:8]
    T_hat = _reflection_matrix(float(state[5]))
    drag = np.diag([p.drag_x / p.mass, p.drag_y / p.mass])
    d1 = -rate * x1
    d2 = -rate * x2 - T_hat @ drag @ T_hat @ x2
    d3 = -np.array(
        [
            p.arm_length * p.drag_pitch / p.inertia_pitch * x4[0],
            p.arm_length * p.drag_roll / p.inertia_roll * x4[1],
        ]
    )
    return d1, d2, d3


def cascade_derivative(
    state: Sequence[float],
    inputs: Sequence[float],
    u1_dot: float,
    params: QuadrotorParameters | None = None,
) -> np.ndarray:
    """The exact time derivative of ``to_cascade(state, u1)`` along the reduced model, when
    the thrust u1 = inputs[0] (the u1 in T) changes at rate ``u1_dot`` (m/s^3).

    Equals the cascade form with the book's (d1, d2, d3) plus phi' J x1 and phi' J x2
    (J = [[0, -1], [1, 0]]), which the dissertation drops by taking phi constant.
    """
    u = check_vector("inputs", inputs, 4)
    s = check_vector("state", state, 12)
    xc = np.asarray(to_cascade(s.tolist(), u[0]))
    f1, _ = cascade_drift(xc[4:6])
    d1, d2, d3 = cascade_disturbances(s.tolist(), u[0], u1_dot, params)
    wf = s[11]
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    x1, x2, x4 = xc[0:2], xc[2:4], xc[6:8]
    return np.concatenate(
        [
            x2 + d1 + wf * (J @ x1),
            np.asarray(f1) + d2 + wf * (J @ x2),
            x4,
            u[1:3] + d3,
        ]
    )


class QuadrotorCascadeForm(CascadeForm):
    """The underactuated subsystem 5.23 in the cascade form 5.2 (n = 2, l. 6474-6478).

    Cascade state x = [x1 (2), x2 (2), x3 = (theta, psi), x4 = (theta', psi')];
    f1 = (sin theta cos psi, sin psi), f2 = 0, b = I, J1 = J2 = J4 = 0 and
    J3 = df1/dx3 = [[cos theta cos psi, -sin theta sin psi], [0, cos psi]] (Case 1).
    e4 = J3 x4, and along the nominal flow (x3' = x4, x4' = 0) e4' = (dJ3/dt) x4.

    ``known_disturbance`` returns the drag parts of d2 and d3 (the state-dependent, known
    part of the book's disturbances at hover, where u1' = 0), so that the design can check
    the true linearised sliding dynamics; T^(phi) enters d2 only through
    T^ diag(K1/m, K2/m) T^, which is (K1/m) I when K1 = K2 (Table 5.3) and is otherwise
    evaluated at ``yaw`` (rad). ``xi(x) = x4`` is the field of Assumption 8 (5.34).
    The law never uses the disturbances.

    f1, f2, b, the Jacobians, e4_drift, ``evaluate`` and ``xi`` are the base class's, read
    from the kernels ``quadrotor_form`` and ``quadrotor_xi``.
    """

    n = 2

    def __init__(self, params: QuadrotorParameters | None = None, yaw: float = 0.0) -> None:
        self.params = params or QuadrotorParameters()
        p = self.params
        T_hat = _reflection_matrix(yaw)
        drag = T_hat @ np.diag([p.drag_x / p.mass, p.drag_y / p.mass]) @ T_hat
        self._drag_xy = tuple(tuple(float(v) for v in row) for row in drag)
        self._drag_pitch = p.arm_length * p.drag_pitch / p.inertia_pitch
        self._drag_roll = p.arm_length * p.drag_roll / p.inertia_roll
        self._use(quadrotor_form, (), xi_kernel=quadrotor_xi)

    def known_disturbance(self, x: Sequence[float]):
        D = self._drag_xy
        x2 = (x[2], x[3])
        d2 = (-(D[0][0] * x2[0] + D[0][1] * x2[1]), -(D[1][0] * x2[0] + D[1][1] * x2[1]))
        d3 = (-self._drag_pitch * x[6], -self._drag_roll * x[7])
        return (0.0, 0.0), d2, d3
