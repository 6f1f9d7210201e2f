"""The quadrotor as a full rigid body (Newton-Euler), and what the reduced model 5.20 drops.

The body (mass m, principal inertia I_b = diag(Ixx, Iyy, Izz) = diag(I2, I1, I3) about the
body axes x, y, z, COM at the body origin) moves under gravity, the four rotor thrusts, linear
drag and optional disturbance forces::

    m a        = R e3 (F1 + F2 + F3 + F4) - m g e3 - K_t v + f_d            (world frame)
    I_b w'     = tau(F) - w x (I_b w) - D_b w + tau_d                      (body frame)
    R'         = R [w]x          (quaternion form: q' = q (x) (0, w) / 2)

with v the world velocity of the COM, w = (p, q, r) the body angular velocity, and

    tau(F) = (l (-F1 + F2 + F3 - F4), l (-F1 - F2 + F3 + F4), C (F1 - F2 + F3 - F4))

(rotor i at body (x, y) = ROTOR_POSITIONS[i] l pushes F_i along body z: r x F_i e3 =
(y F_i, -x F_i, 0); its yaw moment is ROTOR_YAW_SIGNS[i] C F_i).

Drag placement (the choice the MJCF twin makes, :mod:`sim.adapters.quadrotor`): translational
drag K_t = diag(K1, K2, K3) on the world velocity, exactly the reduced model's term;
rotational drag D_b = diag(l K5, l K4, K6) on the *body* rates (p, q, r), i.e. the reduced
model's moments l K4 theta', l K5 psi', K6 phi' with the Euler rates replaced by the body
rates about the same axes (a moment opposing the body's rotation, as air drag does).

Euler angles (the reduced model's, :mod:`osmc.systems.quadrotor`): yaw phi about z, pitch
theta about y, roll psi about x, R = Rz(phi) Ry(theta) Rx(psi). With e' = (theta', psi', phi')
in the reduced state's order, the body rates are w = W(theta, psi) e' with::

    p = psi' - sin(theta) phi'
    q = cos(psi) theta' + sin(psi) cos(theta) phi'
    r = -sin(psi) theta' + cos(psi) cos(theta) phi'

(W is singular at cos theta = 0, the reduced model's domain boundary). Differentiating,
e'' = W^-1 (w' - W' e').

What the reduced model drops. Its angular rows are e'' = P I_b^-1 tau(F) - P I_b^-1 D_b P' e'
+ d_e, where P maps body (x, y, z) components to the state's (theta, psi, phi) order (P' = W
at theta = psi = 0). Its translational rows are the rigid body's exactly. The rigid body's
Euler accelerations minus the reduced model's are the sum of four terms (``dropped_terms``):

- ``input_mapping``: (W^-1 P' - 1)(u_a + d_e), u_a = (u2, u3, u4): body moments are not
  Euler-angle accelerations once the body is tilted;
- ``euler_kinematics``: -W^-1 W' e', the velocity-product terms of Euler-angle kinematics;
- ``gyroscopic``: -W^-1 I_b^-1 (w x I_b w), with I1 = I2 equal to
  ((I2 - I3) q r / I2, (I3 - I1) p r / I1, 0) in body axes;
- ``drag_placement``: P I_b^-1 D_b P' e' - W^-1 I_b^-1 D_b W e', drag on body rates rather
  than on Euler rates.

Disturbances: the reduced model's d = (d_x, d_y, d_z, d_theta, d_psi, d_phi) are
accelerations added to each second-order row; the rigid body receives them as the world force
m (d_x, d_y, d_z) and the body moment I_b P' (d_theta, d_psi, d_phi) (the way u2..u4 enter).

Numbers are SI: m, kg, s, N, rad. numpy only.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from osmc.systems.base import ContinuousPlant, check_vector
from osmc.systems.quadrotor import (
    ROTOR_POSITIONS,
    ROTOR_YAW_SIGNS,
    STATE_NAMES,
    Quadrotor,
    QuadrotorParameters,
    inputs_to_rotor_forces,
    rotor_forces_to_inputs,
)

__all__ = [
    "DROPPED_TERMS",
    "QuadrotorRigidBody",
    "ReducedPlusDroppedTerms",
    "body_inertia",
    "body_rates_to_euler_rates",
    "dropped_terms",
    "dropped_terms_along",
    "euler_from_quaternion",
    "euler_rate_matrix",
    "euler_rates_to_body_rates",
    "limit_rotor_forces",
    "quaternion_derivative",
    "quaternion_from_euler",
    "rigid_body_accelerations",
    "rotation_matrix_from_quaternion",
    "rotational_drag",
    "rotor_wrench",
]

DROPPED_TERMS = ("input_mapping", "euler_kinematics", "gyroscopic", "drag_placement")


# ----------------------------------------------------------------------- parameters
def body_inertia(params: QuadrotorParameters) -> tuple[float, float, float]:
    """(Ixx, Iyy, Izz) = (I2, I1, I3), kg m^2: roll, pitch, yaw axes."""
    return (params.inertia_roll, params.inertia_pitch, params.inertia_yaw)


def rotational_drag(params: QuadrotorParameters) -> tuple[float, float, float]:
    """D_b = (l K5, l K4, K6) about body (x, y, z), N m s/rad (module docstring)."""
    return (
        params.arm_length * params.drag_roll,
        params.arm_length * params.drag_pitch,
        params.drag_yaw,
    )


# ------------------------------------------------------------------ attitude maps
def quaternion_from_euler(
    phi: float, theta: float, psi: float
) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of R = Rz(phi) Ry(theta) Rx(psi), angles in rad."""
    cf, sf = math.cos(0.5 * phi), math.sin(0.5 * phi)
    ct, st = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cp, sp = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (
        cf * ct * cp + sf * st * sp,
        cf * ct * sp - sf * st * cp,
        cf * st * cp + sf * ct * sp,
        sf * ct * cp - cf * st * sp,
    )


def rotation_matrix_from_quaternion(quat: Sequence[float]) -> np.ndarray:
    """R (body -> world) of a quaternion (w, x, y, z); normalised first."""
    w, x, y, z = (float(v) for v in quat)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def euler_from_quaternion(quat: Sequence[float]) -> tuple[float, float, float]:
    """(theta, psi, phi) of a quaternion (w, x, y, z) for R = Rz(phi) Ry(theta) Rx(psi).

    Branch: theta in [-pi/2, pi/2], psi and phi in (-pi, pi] (atan2). Plain floats (the
    adapter's hot path); the quaternion is normalised first.
    """
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    n2 = w * w + x * x + y * y + z * z
    # R[2,0] = -sin theta, R[2,1] = cos theta sin psi, R[2,2] = cos theta cos psi,
    # R[1,0] = sin phi cos theta, R[0,0] = cos phi cos theta (each scaled by |q|^2).
    s = 2.0 * (w * y - x * z) / n2
    theta = math.asin(1.0 if s > 1.0 else -1.0 if s < -1.0 else s)
    psi = math.atan2(2.0 * (y * z + w * x), n2 - 2.0 * (x * x + y * y))
    phi = math.atan2(2.0 * (x * y + w * z), n2 - 2.0 * (y * y + z * z))
    return theta, psi, phi


def euler_rate_matrix(theta: float, psi: float) -> np.ndarray:
    """W with (p, q, r) = W (theta', psi', phi') (module docstring), shape (3, 3)."""
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array([[0.0, 1.0, -st], [cp, 0.0, sp * ct], [-sp, 0.0, cp * ct]])


def euler_rates_to_body_rates(
    theta: float, psi: float, theta_dot: float, psi_dot: float, phi_dot: float
) -> tuple[float, float, float]:
    """(p, q, r), rad/s, from the Euler rates (plain floats)."""
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return (
        psi_dot - st * phi_dot,
        cp * theta_dot + sp * ct * phi_dot,
        -sp * theta_dot + cp * ct * phi_dot,
    )


def body_rates_to_euler_rates(
    theta: float, psi: float, p: float, q: float, r: float
) -> tuple[float, float, float]:
    """(theta', psi', phi'), rad/s, from the body rates: W^-1 in closed form.

    Raises ZeroDivisionError at cos theta = 0 (the Euler-angle singularity).
    """
    cp, sp = math.cos(psi), math.sin(psi)
    phi_dot = (sp * q + cp * r) / math.cos(theta)
    return (cp * q - sp * r, p + math.sin(theta) * phi_dot, phi_dot)


def quaternion_derivative(quat: Sequence[float], omega: Sequence[float]) -> np.ndarray:
    """q' = q (x) (0, w) / 2 for the body angular velocity w (rad/s); (w, x, y, z) order."""
    w, x, y, z = (float(v) for v in quat)
    p, q, r = (float(v) for v in omega)
    return 0.5 * np.array(
        [
            -x * p - y * q - z * r,
            w * p + y * r - z * q,
            w * q + z * p - x * r,
            w * r + x * q - y * p,
        ]
    )


# ------------------------------------------------------------------ Newton-Euler
def rotor_wrench(forces: Sequence[float], params: QuadrotorParameters) -> tuple[float, np.ndarray]:
    """(total thrust along body z in N, body moment (3,) in N m) of the rotor forces."""
    F = check_vector("forces", forces, 4)
    l_arm, C = params.arm_length, params.moment_factor
    moment = np.zeros(3)
    for (px, py), sgn, Fi in zip(ROTOR_POSITIONS, ROTOR_YAW_SIGNS, F, strict=True):
        moment += (l_arm * py * Fi, -l_arm * px * Fi, sgn * C * Fi)
    return float(F.sum()), moment


def rigid_body_accelerations(
    params: QuadrotorParameters,
    quat: Sequence[float],
    velocity: Sequence[float],
    omega: Sequence[float],
    forces: Sequence[float],
    *,
    force_disturbance: Sequence[float] | None = None,
    torque_disturbance: Sequence[float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Newton-Euler: (world COM acceleration (3,) in m/s^2, body angular acceleration (3,)
    in rad/s^2) at attitude ``quat`` (w, x, y, z), world velocity ``velocity`` (m/s), body
    rates ``omega`` (rad/s) and rotor forces ``forces`` (N).

    ``force_disturbance`` is a world force (N), ``torque_disturbance`` a body moment (N m).
    These are what MuJoCo's free joint calls qacc[0:3] and qacc[3:6].
    """
    p = params
    R = rotation_matrix_from_quaternion(quat)
    v = check_vector("velocity", velocity, 3)
    w = check_vector("omega", omega, 3)
    thrust, moment = rotor_wrench(forces, p)
    f = thrust * R[:, 2] - np.array([p.drag_x, p.drag_y, p.drag_z]) * v
    if force_disturbance is not None:
        f = f + check_vector("force_disturbance", force_disturbance, 3)
    a = f / p.mass - np.array([0.0, 0.0, p.gravity])
    inertia = np.array(body_inertia(p))
    tau = moment - np.array(rotational_drag(p)) * w - np.cross(w, inertia * w)
    if torque_disturbance is not None:
        tau = tau + check_vector("torque_disturbance", torque_disturbance, 3)
    return a, tau / inertia


def _euler_rate_matrix_dot(theta: float, psi: float, theta_dot: float, psi_dot: float):
    """dW/dt along (theta', psi')."""
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [0.0, 0.0, -ct * theta_dot],
            [-sp * psi_dot, 0.0, cp * ct * psi_dot - sp * st * theta_dot],
            [-cp * psi_dot, 0.0, -sp * ct * psi_dot - cp * st * theta_dot],
        ]
    )


@dataclass(frozen=True)
class QuadrotorRigidBody(ContinuousPlant):
    """The rigid body of the module docstring, in the reduced model's state and inputs.

    State, inputs and disturbances are those of :class:`osmc.systems.quadrotor.Quadrotor`
    (so the same controller and the same backends drive both); ``f`` maps u to the rotor
    forces by the inverse of 5.21, runs Newton-Euler in body rates, and returns the Euler
    accelerations e'' = W^-1 (w' - W' e'). Valid for |theta| < pi/2 (W invertible).

    ``f`` is the equations of :func:`rigid_body_accelerations` written out in plain floats
    (it runs four times per RK4 step); the tests hold it to that function and to MuJoCo.
    """

    params: QuadrotorParameters = field(default_factory=QuadrotorParameters)

    state_names = STATE_NAMES
    input_names = ("u1", "u2", "u3", "u4")
    disturbance_names = ("d_x", "d_y", "d_z", "d_theta", "d_psi", "d_phi")

    @functools.cached_property
    def _constants(self) -> tuple:
        p = self.params
        columns = [
            inputs_to_rotor_forces([1.0 if j == k else 0.0 for j in range(4)], p) for k in range(4)
        ]
        unmix = tuple(tuple(float(columns[k][i]) for k in range(4)) for i in range(4))
        return (
            p.mass,
            body_inertia(p),
            rotational_drag(p),
            (p.drag_x, p.drag_y, p.drag_z),
            p.gravity,
            p.arm_length,
            p.moment_factor,
            unmix,
        )

    def f(self, t: float, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        m, (Ixx, Iyy, Izz), (Dx, Dy, Dz), (K1, K2, K3), g, l_arm, C, W = self._constants
        _, _, _, th, ps, ph, vx, vy, vz, th_d, ps_d, ph_d = (float(v) for v in x)
        u1, u2, u3, u4 = (float(v) for v in u)
        d0, d1, d2, d3, d4, d5 = (float(v) for v in d)
        ct, st = math.cos(th), math.sin(th)
        cp, sp = math.cos(ps), math.sin(ps)
        cf, sf = math.cos(ph), math.sin(ph)
        # Body rates w = W e'.
        p = ps_d - st * ph_d
        q = cp * th_d + sp * ct * ph_d
        r = -sp * th_d + cp * ct * ph_d
        # Rotor forces (inverse of 5.21) and their wrench.
        F1, F2, F3, F4 = (Wi[0] * u1 + Wi[1] * u2 + Wi[2] * u3 + Wi[3] * u4 for Wi in W)
        thrust = F1 + F2 + F3 + F4
        Mx = l_arm * (-F1 + F2 + F3 - F4)
        My = l_arm * (-F1 - F2 + F3 + F4)
        Mz = C * (F1 - F2 + F3 - F4)
        # Newton (world frame): thrust along R e3, drag, gravity, disturbance m d.
        ax = (thrust * (cf * st * cp + sf * sp) - K1 * vx) / m + d0
        ay = (thrust * (sf * st * cp - cf * sp) - K2 * vy) / m + d1
        az = (thrust * ct * cp - K3 * vz) / m - g + d2
        # Euler (body frame): I w' = M - D w - w x I w + I P' (d_theta, d_psi, d_phi).
        wx = (Mx - Dx * p - (Izz - Iyy) * q * r) / Ixx + d4
        wy = (My - Dy * q - (Ixx - Izz) * r * p) / Iyy + d3
        wz = (Mz - Dz * r - (Iyy - Ixx) * p * q) / Izz + d5
        # e'' = W^-1 (w' - W' e').
        b0 = -ct * th_d * ph_d
        b1 = -sp * ps_d * th_d + (cp * ct * ps_d - sp * st * th_d) * ph_d
        b2 = -cp * ps_d * th_d - (sp * ct * ps_d + cp * st * th_d) * ph_d
        e_dd = body_rates_to_euler_rates(th, ps, wx - b0, wy - b1, wz - b2)
        return np.array([vx, vy, vz, th_d, ps_d, ph_d, ax, ay, az, *e_dd])

    def domain_violation(self, x: Sequence[float]) -> str | None:
        theta = float(x[3])
        if abs(theta) >= 0.5 * math.pi:
            return f"|theta| = {abs(theta):.6g} rad >= pi/2 (Euler-angle singularity)"
        return None


def dropped_terms(
    params: QuadrotorParameters,
    x: Sequence[float],
    u: Sequence[float],
    d: Sequence[float] | None = None,
) -> dict[str, np.ndarray]:
    """The rigid body's state derivative minus the reduced model's, split by term.

    Returns a dict over ``DROPPED_TERMS`` of (12,) arrays (rows of the reduced state; the
    position, velocity and translational rows are zero: there the two models agree). Their
    sum is ``QuadrotorRigidBody(params).f - Quadrotor(params).f`` at (x, u, d).
    """
    x = check_vector("x", x, 12)
    u = check_vector("u", u, 4)
    d = np.zeros(6) if d is None else check_vector("d", d, 6)
    theta, psi = float(x[3]), float(x[4])
    e_dot = x[9:12]
    W = euler_rate_matrix(theta, psi)
    W_inv = np.linalg.inv(W)
    P_T = euler_rate_matrix(0.0, 0.0)  # P' : state order -> body axes
    inertia = np.array(body_inertia(params))
    drag = np.array(rotational_drag(params))
    omega = W @ e_dot
    body_ang = P_T @ (u[1:4] + d[3:6])  # body angular accelerations commanded (rad/s^2)
    W_dot = _euler_rate_matrix_dot(theta, psi, float(e_dot[0]), float(e_dot[1]))
    rows = {
        "input_mapping": W_inv @ body_ang - (u[1:4] + d[3:6]),
        "euler_kinematics": -W_inv @ (W_dot @ e_dot),
        "gyroscopic": -W_inv @ (np.cross(omega, inertia * omega) / inertia),
        "drag_placement": P_T.T @ (drag * (P_T @ e_dot) / inertia)
        - W_inv @ (drag * omega / inertia),
    }
    out = {}
    for name in DROPPED_TERMS:
        full = np.zeros(12)
        full[9:12] = rows[name]
        out[name] = full
    return out


def dropped_terms_along(
    params: QuadrotorParameters, x: np.ndarray, u: np.ndarray
) -> dict[str, np.ndarray]:
    """``dropped_terms`` at each row of a trajectory: x (n, 12) states, u (n, 4) inputs
    held there; returns (n, 3) arrays of the (theta, psi, phi) rows per term (rad/s^2)."""
    x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
    if x.ndim != 2 or x.shape[1] != 12 or u.shape != (x.shape[0], 4):
        raise ValueError(f"x must be (n, 12) and u (n, 4), got {x.shape} and {u.shape}")
    out = {name: np.empty((x.shape[0], 3)) for name in DROPPED_TERMS}
    for i in range(x.shape[0]):
        for name, row in dropped_terms(params, x[i], u[i]).items():
            out[name][i] = row[9:12]
    return out


@dataclass(frozen=True)
class ReducedPlusDroppedTerms(ContinuousPlant):
    """The reduced model plus the chosen ``terms`` of ``dropped_terms`` (all of them: the
    rigid body). For attributing the reduced-vs-rigid-body difference to each term."""

    params: QuadrotorParameters = field(default_factory=QuadrotorParameters)
    terms: tuple[str, ...] = DROPPED_TERMS

    state_names = STATE_NAMES
    input_names = ("u1", "u2", "u3", "u4")
    disturbance_names = ("d_x", "d_y", "d_z", "d_theta", "d_psi", "d_phi")

    def __post_init__(self) -> None:
        unknown = sorted(set(self.terms) - set(DROPPED_TERMS))
        if unknown:
            raise ValueError(f"unknown terms {unknown}; valid: {', '.join(DROPPED_TERMS)}")

    def f(self, t: float, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        out = Quadrotor(self.params).f(t, x, u, d)
        extra = dropped_terms(self.params, x, u, d)
        for name in self.terms:
            out = out + extra[name]
        return out

    def domain_violation(self, x: Sequence[float]) -> str | None:
        return Quadrotor(self.params).domain_violation(x)


# ------------------------------------------------------------------ rotor limits
def limit_rotor_forces(
    u: Sequence[float],
    params: QuadrotorParameters,
    lower: float = 0.0,
    upper: float = math.inf,
) -> tuple[float, float, float, float]:
    """The inputs (5.21) of the rotor forces of ``u`` clipped to [lower, upper] N each.

    A fixed-pitch rotor cannot push (F_i >= 0); ``lower = 0`` models that. Returns Python
    floats.
    """
    F = np.clip(inputs_to_rotor_forces(u, params), lower, upper)
    return tuple(rotor_forces_to_inputs(F, params).tolist())
