"""Car twin of the kinematic car of eq. 5.36 (``models/car/car.xml``).

Reduced state (x, y, theta, phi), the order and units of
:class:`osmc.systems.dubins_car.DubinsCar`:

- x, y (m): the world position of the chassis frame's origin, which the model places at the
  rear-axle midpoint (``reduced_plant`` refuses a model where it is not): the free joint
  ``root``'s qpos[0:2];
- theta (rad): the heading of the chassis x axis projected on the ground,
  atan2(R[1, 0], R[0, 0]) of the free joint's quaternion (w, x, y, z), in (-pi, pi] (the
  chained form needs |theta| < pi/2, so no unwrapping is needed);
- phi (rad): the angle of the virtual bicycle steering joint ``steer`` at the front-axle
  midpoint; the knuckles ``steer_left``/``steer_right`` follow it through the model's
  Ackermann equalities ``ackermann_left``/``ackermann_right``.

The free joint's qvel is (linear velocity in the world frame, angular velocity in the body
frame); the reduced state holds no velocity: the kinematic model has none.

``set_state`` puts the car at rest: the chassis at (x, y) with heading theta, at the height
and pitch of the keyframe ``rest`` (the settled contact, turned by theta about the world z
axis), the knuckles on the Ackermann polynomials of phi, the steering servo's integrated
setpoint (the activation of ``steer_angle``) at phi, every velocity zero.

Inputs: ``drive`` ctrl = (v1 + d_v1) / r (rad/s), the mean spin rate of the rear wheels (a
velocity servo on the open differential), r the rear wheels' radius; ``steer_angle`` and
``steer_rate`` ctrl = v2 + d_v2 (rad/s), the steering rate (eq. 5.36: phi' = v2). The
disturbances d_v1 (m/s) and d_v2 (rad/s) are input errors of the reduced model, so they
enter through the same controls. r comes from the *nominal* model.

``set_rolling_state`` (tests and open-loop checks, not the control path) adds the velocities
of rolling without slip at a given v1 and v2; ``wheel_geometry`` and ``drive_response`` read
the wheelbase, track, radius and the drive's time constant and acceleration limit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from osmc.kernels import READ, WRITE, kernel, vector
from osmc.systems.dubins_car import DubinsCar, DubinsCarParameters
from sim.adapters.base import Adapter, AdapterKernel
from sim.adapters.inertia import axis_inertia

__all__ = ["CarAdapter", "DriveResponse", "drive_response", "wheel_geometry"]

_CHASSIS = "chassis"
_REAR = ("rear_left", "rear_right")
_FRONT = ("front_left", "front_right")
_GEOMETRY_TOL = 1e-9  # m


def _body_positions_in_chassis(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Positions (m) of the wheel centres and the steering joint in the chassis frame, at
    qpos0 (every joint angle zero)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    c = model.body(_CHASSIS).id
    R = data.xmat[c].reshape(3, 3)
    out = {}
    for name in (*_REAR, *_FRONT, "steering"):
        out[name] = R.T @ (data.xpos[model.body(name).id] - data.xpos[c])
    return out


def wheel_geometry(model: mujoco.MjModel) -> dict[str, float]:
    """The car's geometry read from the compiled model (m): ``wheelbase`` l (rear-axle
    midpoint to front-axle midpoint), ``track`` (rear wheel centres' distance), ``radius``
    (the rear contact spheres' radius) and ``front_radius``.

    Raises:
        ValueError: the chassis origin is not the rear-axle midpoint, the axles are not
            perpendicular to the chassis x axis, the steering joint is not at the front-axle
            midpoint, or the wheels' radii differ.
    """
    pos = _body_positions_in_chassis(model)
    rear = 0.5 * (pos[_REAR[0]] + pos[_REAR[1]])
    front = 0.5 * (pos[_FRONT[0]] + pos[_FRONT[1]])
    if np.max(np.abs(rear)) > _GEOMETRY_TOL:
        raise ValueError(
            f"the chassis frame's origin must be the rear-axle midpoint; the midpoint is at "
            f"{rear.tolist()} m in the chassis frame"
        )
    if abs(front[1]) > _GEOMETRY_TOL or abs(front[2]) > _GEOMETRY_TOL:
        raise ValueError(f"the front-axle midpoint {front.tolist()} m is off the chassis x axis")
    for a, b in (_REAR, _FRONT):
        d = pos[a] - pos[b]
        if abs(d[0]) > _GEOMETRY_TOL or abs(d[2]) > _GEOMETRY_TOL:
            raise ValueError(f"the axle {a}-{b} is not along the chassis y axis: {d.tolist()}")
    if np.max(np.abs(pos["steering"] - front)) > _GEOMETRY_TOL:
        raise ValueError("the steering joint must sit at the front-axle midpoint")
    radii = [float(model.geom_size[model.geom(n).id, 0]) for n in (*_REAR, *_FRONT)]
    if max(radii) - min(radii) > _GEOMETRY_TOL:
        raise ValueError(f"the wheels' radii differ: {radii} m")
    return {
        "wheelbase": float(front[0]),
        "track": float(pos[_REAR[0]][1] - pos[_REAR[1]][1]),
        "radius": radii[0],
        "front_radius": radii[2],
    }


@dataclass(frozen=True)
class DriveResponse:
    """The rear-axle speed response of the drive, read from the model (rolling without slip).

    Attributes:
        inertia: J, kg m^2, the inertia on the differential's coordinate (the mean rear-wheel
            angle): m r^2 of the whole car plus every wheel's spin inertia.
        time_constant: J / kv, s, of the velocity servo below its torque limit.
        max_acceleration: F_max r / J, m/s^2, at the drive's torque limit F_max (N m).
        max_speed: r times the drive's ctrlrange bound, m/s.
    """

    inertia: float
    time_constant: float
    max_acceleration: float
    max_speed: float


def drive_response(model: mujoco.MjModel) -> DriveResponse:
    """The drive's first-order time constant and acceleration limit on level ground."""
    r = wheel_geometry(model)["radius"]
    mass = float(model.body_subtreemass[model.body(_CHASSIS).id])
    spin = sum(axis_inertia(model, w, f"{w}_spin") for w in (*_REAR, *_FRONT))
    inertia = mass * r * r + spin
    a = model.actuator("drive").id
    kv = float(model.actuator_gainprm[a, 0])
    if not model.actuator_forcelimited[a]:
        raise ValueError("the drive actuator must have a torque limit (forcerange)")
    f_max = float(min(-model.actuator_forcerange[a, 0], model.actuator_forcerange[a, 1]))
    w_max = float(min(-model.actuator_ctrlrange[a, 0], model.actuator_ctrlrange[a, 1]))
    return DriveResponse(
        inertia=inertia,
        time_constant=inertia / kv,
        max_acceleration=f_max * r / inertia,
        max_speed=w_max * r,
    )


def _quartic(coef, x: float) -> float:
    a0, a1, a2, a3, a4 = coef
    return a0 + x * (a1 + x * (a2 + x * (a3 + x * a4)))


def _quartic_slope(coef, x: float) -> float:
    _, a1, a2, a3, a4 = coef
    return a1 + x * (2.0 * a2 + x * (3.0 * a3 + x * 4.0 * a4))


@kernel(READ)
def car_read(qpos, qvel, p, x):
    """x = (x, y, theta, phi): the free joint's position, its heading atan2(R[1, 0], R[0, 0])
    from the quaternion (w, x, y, z), the steering joint; p = (root qpos address, steer qpos
    address, ...)."""
    a = int(p[0])
    w, qx, qy, qz = qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]
    x[0], x[1] = qpos[a], qpos[a + 1]
    x[2] = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    x[3] = qpos[int(p[1])]


@kernel(WRITE)
def car_write(u, d, p, ctrl, qfrc):
    """drive = (v1 + d_v1) / r, steer_angle = steer_rate = v2 + d_v2; p = (..., drive,
    steer_angle, steer_rate actuators, 1 / r)."""
    ctrl[int(p[2])] = p[5] * (u[0] + d[0])
    rate = u[1] + d[1]
    ctrl[int(p[3])] = rate
    ctrl[int(p[4])] = rate


class CarAdapter(Adapter):
    stem = "car"

    def __init__(self, model: mujoco.MjModel, nominal: mujoco.MjModel | None = None) -> None:
        super().__init__(model)
        root = model.joint("root")
        if int(model.jnt_type[root.id]) != int(mujoco.mjtJoint.mjJNT_FREE):
            raise ValueError("joint 'root' must be the chassis free joint")
        self._q = int(root.qposadr[0])
        self._v = int(root.dofadr[0])
        self._q_steer = int(model.joint("steer").qposadr[0])
        self._q_knuckles = (
            int(model.joint("steer_left").qposadr[0]),
            int(model.joint("steer_right").qposadr[0]),
        )
        self._poly = []
        for name, joint in (("ackermann_left", "steer_left"), ("ackermann_right", "steer_right")):
            eq = model.equality(name)
            if int(model.eq_type[eq.id]) != int(mujoco.mjtEq.mjEQ_JOINT):
                raise ValueError(f"equality {name!r} must be a joint coupling")
            if model.eq_obj1id[eq.id] != model.joint(joint).id:
                raise ValueError(f"equality {name!r} must couple {joint!r} to 'steer'")
            if model.eq_obj2id[eq.id] != model.joint("steer").id:
                raise ValueError(f"equality {name!r} must couple {joint!r} to 'steer'")
            self._poly.append(tuple(float(c) for c in model.eq_data[eq.id, :5]))
        self._drive = int(model.actuator("drive").id)
        self._steer_angle = int(model.actuator("steer_angle").id)
        self._steer_rate = int(model.actuator("steer_rate").id)
        self._act_steer = int(model.actuator_actadr[self._steer_angle])
        key = model.key("rest")
        self._rest_z = float(key.qpos[self._q + 2])
        self._rest_quat = np.array(key.qpos[self._q + 3 : self._q + 7], dtype=float)
        w, qx, qy, qz = self._rest_quat
        if abs(math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))) > 1e-12:
            raise ValueError("the keyframe 'rest' must have heading 0")
        self._quat = np.empty(4)
        self._yaw = np.empty(4)
        reference = nominal if nominal is not None else model
        self.reduced_plant(reference)
        self._ctrl_per_v1 = 1.0 / wheel_geometry(reference)["radius"]
        geometry = wheel_geometry(model)
        self._l, self._radius = geometry["wheelbase"], geometry["radius"]
        self._half_track = 0.5 * geometry["track"]
        self._v_spin = tuple(int(model.joint(f"{w}_spin").dofadr[0]) for w in (*_REAR, *_FRONT))
        self._v_steer = int(model.joint("steer").dofadr[0])
        self._v_knuckles = (
            int(model.joint("steer_left").dofadr[0]),
            int(model.joint("steer_right").dofadr[0]),
        )

    @classmethod
    def reduced_plant(cls, model: mujoco.MjModel) -> DubinsCar:
        return DubinsCar(DubinsCarParameters(wheelbase=wheel_geometry(model)["wheelbase"]))

    def compiled(self) -> AdapterKernel:
        p = vector(
            [self._q, self._q_steer, self._drive, self._steer_angle, self._steer_rate,
             self._ctrl_per_v1]
        )  # fmt: skip
        return AdapterKernel(car_read, car_write, p, n_x=4, n_u=2, n_d=2)

    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        a = self._q
        x_pos, y_pos, theta, phi = (float(v) for v in x)
        data.qpos[a] = x_pos
        data.qpos[a + 1] = y_pos
        data.qpos[a + 2] = self._rest_z
        half = 0.5 * theta
        self._yaw[:] = (math.cos(half), 0.0, 0.0, math.sin(half))
        mujoco.mju_mulQuat(self._quat, self._yaw, self._rest_quat)
        data.qpos[a + 3 : a + 7] = self._quat
        data.qpos[self._q_steer] = phi
        for adr, coef in zip(self._q_knuckles, self._poly, strict=True):
            data.qpos[adr] = _quartic(coef, phi)
        data.qvel[:] = 0.0
        data.act[self._act_steer] = phi

    def set_rolling_state(
        self, data: mujoco.MjData, x: Sequence[float], v1: float, v2: float = 0.0
    ) -> None:
        """``set_state`` plus the velocities of rolling without slip at rear-axle speed ``v1``
        (m/s) and steering rate ``v2`` (rad/s), eq. 5.36: the chassis moves at v1 along its
        heading and turns at v1 tan(phi) / l; each wheel spins at the speed of its centre
        along its own heading over r; the knuckles turn at the Ackermann polynomials' slope
        times v2. Not on the control path (tests and open-loop checks)."""
        self.set_state(data, x)
        theta, phi = float(x[2]), float(x[3])
        omega = v1 * math.tan(phi) / self._l
        a = self._v
        data.qvel[a] = v1 * math.cos(theta)
        data.qvel[a + 1] = v1 * math.sin(theta)
        data.qvel[a + 5] = omega  # body-frame z = world z for the level chassis
        h, r = self._half_track, self._radius
        data.qvel[self._v_spin[0]] = (v1 - omega * h) / r
        data.qvel[self._v_spin[1]] = (v1 + omega * h) / r
        for i, (side, coef) in enumerate(zip((h, -h), self._poly, strict=True)):
            angle = _quartic(coef, phi)
            centre = (v1 - omega * side, omega * self._l)  # front wheel centre, chassis frame
            along = centre[0] * math.cos(angle) + centre[1] * math.sin(angle)
            data.qvel[self._v_spin[2 + i]] = along / r
            data.qvel[self._v_knuckles[i]] = _quartic_slope(coef, phi) * v2
        data.qvel[self._v_steer] = v2
