"""Lane-change twin: the bicycle model of eqs 2.83-2.92 as a planar rigid body.

Model (``models/lane_change/lane_change.xml``): one body ``chassis`` on two world slides
``slide_x``, ``slide_y`` and a hinge ``yaw`` about +z through its centre of gravity, so
qpos = (x_E, y_E, theta_r) and qvel = (x_E', y_E', r), all in the world frame of eq. 2.83
(x along the initial direction of travel, y to its left, yaw counter-clockwise).

Reduced state, in :class:`~osmc.systems.lane_change.LaneChangeVehicle`'s order and units::

    x = [x_E, y_E, theta_r, U, V, r]      m, m, rad, m/s, m/s, rad/s

with (U, V) the centre of gravity's velocity in body axes (forward, left)::

    U =  cos(theta_r) x_E' + sin(theta_r) y_E'
    V = -sin(theta_r) x_E' + cos(theta_r) y_E'

Input: delta (rad, > 0 steers clockwise, toward -y: the osmc model's decision 1, the sign
of the printed b_v < 0) -> ``ctrl`` of the zero-gain actuator ``steering``, which applies
no force: ``ctrl`` only carries the held steering angle (clamped to the actuator's
ctrlrange here, as MuJoCo clamps it). No disturbance channel.

Forces (:meth:`LaneChangeAdapter.before_step`, every physics step): MuJoCo does not model
the tires. From the state at the start of the step the adapter evaluates, in body axes,

- at the site ``front_axle`` (a, 0): the side force F_f of the tire law (eqs 2.87-2.92,
  :func:`osmc.systems.lane_change.tire_force`) at the slip angle
  alpha_f = delta + arctan(v_y/v_x) of the site's own velocity (v_x, v_y) = (U, V + a r),
  and the drive force D = T_f/R_f, both rotated by the steering angle to first order as
  eq. 2.84 prints them: (D + delta F_f, F_f - delta D);
- at the site ``rear_axle`` (-b, 0): F_r at alpha_r = arctan((V - b r)/U), and the rear
  drive force T_r/R_r = 0;
- at the centre of gravity: the drag (-A_rho U|U|, 0);

and writes their sum, rotated to the world frame, with the moment of the axle forces about
the centre of gravity (arms from the compiled site positions), to ``xfrc_applied`` of
``chassis`` (a world-frame wrench at the body's centre of mass). MuJoCo holds it over the
step; the rigid-body kinematics (the V r and -U r terms of eq. 2.84) are MuJoCo's.

Parameters: m (``chassis`` mass), I_z (its inertia about the ``yaw`` axis), a and b (the
axle sites' distances from the centre of gravity) and g (``-opt.gravity[2]``, the tire
loads m g b/(a+b), m g a/(a+b)) come from the compiled model; the tire law's C_r, slip
unit and tires per axle, the wheel radii R_f, R_r, the drag coefficient A_rho and the
operating speed (hence T_f = R_f A_rho U_nom^2) are the osmc defaults
(:class:`~osmc.systems.lane_change.VehicleParameters`): MuJoCo has no tire model.

The tire loads follow the model the adapter is built on (a perturbed mass changes the
loads: physics); the drive torque is the nominal model's (the held command).

The state read, the ctrl write and the step forces are kernels (``lane_change_read``,
``lane_change_write``, ``lane_change_forces``: :meth:`LaneChangeAdapter.compiled`), which
``state_from``, ``writer`` and ``before_step`` call.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import mujoco
import numpy as np

from osmc.kernels import FORCES, READ, WRITE, entry, kernel, vector
from osmc.systems.lane_change import _SLIP_UNITS, LaneChangeVehicle, VehicleParameters, axle_force
from sim.adapters.base import Adapter, AdapterKernel
from sim.adapters.inertia import axis_inertia, com_offset_from_axis

__all__ = ["LaneChangeAdapter"]

_GEOMETRY_TOL = 1e-12  # m: sites on the body x axis, hinge through the centre of gravity


@kernel(READ)
def lane_change_read(qpos, qvel, p, x):
    """x = (x_E, y_E, theta_r, U, V, r), (U, V) the world velocity turned into body axes;
    p = (qpos of slide_x, slide_y, yaw; their dofs; the steering actuator)."""
    theta = qpos[int(p[2])]
    c, s = math.cos(theta), math.sin(theta)
    xd, yd = qvel[int(p[3])], qvel[int(p[4])]
    x[0] = qpos[int(p[0])]
    x[1] = qpos[int(p[1])]
    x[2] = theta
    x[3] = c * xd + s * yd
    x[4] = -s * xd + c * yd
    x[5] = qvel[int(p[5])]


@kernel(WRITE)
def lane_change_write(u, d, p, ctrl, qfrc):
    """ctrl[p6] = delta (no disturbance channel, no generalised force)."""
    ctrl[int(p[6])] = u[0]


@kernel(FORCES)
def lane_change_forces(qpos, qvel, ctrl, p, xfrc):
    """Tire, drive and drag forces at the state -> ``xfrc_applied`` of the chassis (eqs
    2.84-2.92 in the body frame, turned into the world's). p = (the read/write addresses
    (7), the chassis body, the steering range, a, b, the axle loads, the drive forces,
    A_rho, tires per axle, C_r, slip unit per rad). U <= 0 (the slip angles divide by U)
    gives NaN forces: MuJoCo's warning then ends the run as diverged."""
    body, lo, hi = int(p[7]), p[8], p[9]
    a, b, front_load, rear_load = p[10], p[11], p[12], p[13]
    drive_front, drive_rear, A_rho, n, C_r, unit = p[14], p[15], p[16], p[17], p[18], p[19]
    theta = qpos[int(p[2])]
    c, s = math.cos(theta), math.sin(theta)
    xd, yd, r = qvel[int(p[3])], qvel[int(p[4])], qvel[int(p[5])]
    U, V = c * xd + s * yd, -s * xd + c * yd
    k = 6 * body
    if not U > 0.0:
        xfrc[k], xfrc[k + 1], xfrc[k + 5] = np.nan, np.nan, np.nan
        return
    delta = ctrl[int(p[6])]  # clamped to the ctrlrange, as MuJoCo applies it
    if delta < lo:
        delta = lo
    elif delta > hi:
        delta = hi
    F_f = axle_force(delta + math.atan((V + a * r) / U), front_load, n, C_r, unit)
    F_r = axle_force(math.atan((V - b * r) / U), rear_load, n, C_r, unit)
    front_x, front_y = drive_front + delta * F_f, F_f - delta * drive_front
    F_x = front_x + drive_rear - A_rho * U * abs(U)
    F_y = front_y + F_r
    xfrc[k] = c * F_x - s * F_y
    xfrc[k + 1] = s * F_x + c * F_y
    xfrc[k + 5] = a * front_y - b * F_r


def _unit(v) -> tuple[float, float, float]:
    n = math.sqrt(sum(float(c) ** 2 for c in v))
    return tuple(float(c) / n for c in v)  # type: ignore[return-value]


class LaneChangeAdapter(Adapter):
    stem = "lane_change"
    has_step_forces = True

    def __init__(self, model: mujoco.MjModel, nominal: mujoco.MjModel | None = None) -> None:
        super().__init__(model)
        vehicle = self.reduced_plant(model)  # checks the structure; physical parameters
        held = self.reduced_plant(nominal) if nominal is not None else vehicle
        jx, jy, jyaw = model.joint("slide_x"), model.joint("slide_y"), model.joint("yaw")
        self._qx, self._qy, self._qyaw = (int(j.qposadr[0]) for j in (jx, jy, jyaw))
        self._vx, self._vy, self._vyaw = (int(j.dofadr[0]) for j in (jx, jy, jyaw))
        self._body = int(model.body("chassis").id)
        self._act = int(model.actuator("steering").id)
        if model.actuator_ctrllimited[self._act]:
            lo, hi = model.actuator_ctrlrange[self._act]
            self._delta_lo, self._delta_hi = float(lo), float(hi)
        else:
            self._delta_lo, self._delta_hi = -math.inf, math.inf
        p = vehicle.params
        self.vehicle = vehicle
        self._params = p
        self._front_load, self._rear_load = p.front_load, p.rear_load
        self._a, self._b = p.a, p.b
        self._A_rho = p.A_rho
        self._drive_front = held.front_torque / held.params.R_f
        self._drive_rear = held.rear_torque / held.params.R_r
        addresses = (self._qx, self._qy, self._qyaw, self._vx, self._vy, self._vyaw, self._act)
        forces = (self._body, self._delta_lo, self._delta_hi, self._a, self._b)
        forces += (self._front_load, self._rear_load, self._drive_front, self._drive_rear)
        forces += (self._A_rho, p.tires_per_axle, p.C_r, _SLIP_UNITS[p.slip_unit])
        self._kernels = AdapterKernel(
            lane_change_read,
            lane_change_write,
            vector([*addresses, *forces]),
            n_x=6,
            n_u=1,
            n_d=0,
            forces=lane_change_forces,
        )

    # ------------------------------------------------------------ parameters
    @classmethod
    def reduced_plant(cls, model: mujoco.MjModel) -> LaneChangeVehicle:
        """The bicycle model with m, I_z, a, b, g read from ``model`` (the rest: osmc
        defaults). Raises ValueError when the model is not the planar body the reduced
        model assumes (slides along world x and y, yaw hinge about z through the centre of
        gravity, axle sites on the body x axis, gravity normal to the plane)."""
        body = model.body("chassis")
        for name, axis in (("slide_x", (1, 0, 0)), ("slide_y", (0, 1, 0)), ("yaw", (0, 0, 1))):
            j = model.joint(name)
            kind = mujoco.mjtJoint.mjJNT_HINGE if name == "yaw" else mujoco.mjtJoint.mjJNT_SLIDE
            got = _unit(model.jnt_axis[j.id])
            if (
                int(model.jnt_type[j.id]) != int(kind)
                or max(abs(g - e) for g, e in zip(got, axis, strict=True)) > _GEOMETRY_TOL
            ):
                raise ValueError(f"joint {name!r} must be a {kind.name} along {axis}, got {got}")
            if int(model.jnt_bodyid[j.id]) != int(body.id):
                raise ValueError(f"joint {name!r} must belong to body 'chassis'")
        if model.nbody != 2:
            raise ValueError(
                f"the planar vehicle is one moving body, the model has {model.nbody - 1}"
            )
        offset = com_offset_from_axis(model, "chassis", "yaw")
        if offset > _GEOMETRY_TOL:
            raise ValueError(f"the yaw hinge must pass through the centre of gravity ({offset} m)")
        com = model.body_ipos[body.id]
        front = model.site_pos[model.site("front_axle").id] - com
        rear = model.site_pos[model.site("rear_axle").id] - com
        for name, r in (("front_axle", front), ("rear_axle", rear)):
            if abs(r[1]) > _GEOMETRY_TOL or abs(r[2]) > _GEOMETRY_TOL:
                raise ValueError(f"site {name!r} must lie on the body x axis through the CG")
        gx, gy, gz = (float(v) for v in model.opt.gravity)
        if abs(gx) > 0.0 or abs(gy) > 0.0 or not gz < 0.0:
            raise ValueError(f"gravity must point along -z, got {(gx, gy, gz)}")
        params = replace(
            VehicleParameters(),
            m=float(body.mass[0]),
            I_z=axis_inertia(model, "chassis", "yaw"),
            a=float(front[0]),
            b=float(-rear[0]),
            g=-gz,
        )
        return LaneChangeVehicle(params=params)

    # ----------------------------------------------------------------- state
    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        theta, U, V = x[2], x[3], x[4]
        c, s = math.cos(theta), math.sin(theta)
        data.qpos[self._qx] = x[0]
        data.qpos[self._qy] = x[1]
        data.qpos[self._qyaw] = theta
        data.qvel[self._vx] = c * U - s * V
        data.qvel[self._vy] = s * U + c * V
        data.qvel[self._vyaw] = x[5]

    def state_derivative(self, data: mujoco.MjData) -> list[float]:
        """x' of the reduced state from MjData's qvel and qacc (after ``mj_forward``):
        (x_E', y_E', r, U', V', r') with U' = cos(theta) x'' + sin(theta) y'' + r V and
        V' = -sin(theta) x'' + cos(theta) y'' - r U (the body axes turn at r)."""
        qpos, qvel, qacc = data.qpos, data.qvel, data.qacc
        theta = float(qpos[self._qyaw])
        c, s = math.cos(theta), math.sin(theta)
        xd, yd, r = float(qvel[self._vx]), float(qvel[self._vy]), float(qvel[self._vyaw])
        xdd, ydd = float(qacc[self._vx]), float(qacc[self._vy])
        U, V = c * xd + s * yd, -s * xd + c * yd
        return [
            xd,
            yd,
            r,
            c * xdd + s * ydd + r * V,
            -s * xdd + c * ydd - r * U,
            float(qacc[self._vyaw]),
        ]

    # -------------------------------------------------------------- controls
    def compiled(self) -> AdapterKernel:
        return self._kernels

    def steering(self, data: mujoco.MjData) -> float:
        """The steering angle the tire law uses, rad: ``ctrl`` clamped to the ctrlrange."""
        delta = float(data.ctrl[self._act])
        if delta < self._delta_lo:
            return self._delta_lo
        if delta > self._delta_hi:
            return self._delta_hi
        return delta

    def before_step(self, data: mujoco.MjData) -> None:
        """Tire, drive and drag forces at the state of ``data`` -> ``xfrc_applied`` (the
        kernel ``lane_change_forces``)."""
        entry(lane_change_forces)(
            data.qpos, data.qvel, data.ctrl, self._kernels.p, data.xfrc_applied.reshape(-1)
        )
