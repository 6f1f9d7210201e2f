"""Quadrotor twin (§5.2.4): one free body ``quadrotor`` on the free joint ``root``, four site
actuators ``rotor1``..``rotor4`` and six passive drag actuators (Table 5.3's K1..K6).

Conventions (MuJoCo's free joint; see also :mod:`osmc.systems.quadrotor_rigid_body`):

- qpos = (x, y, z, qw, qx, qy, qz): world position of the body origin (= the COM; the model
  is refused otherwise) and the body -> world quaternion in the order w, x, y, z;
- qvel = (vx, vy, vz, p, q, r): linear velocity in the WORLD frame, angular velocity in the
  BODY frame (about body x, y, z);
- the reduced state (x, y, z, theta, psi, phi, x', y', z', theta', psi', phi') uses the ZYX
  Euler angles of the reduced model, R = Rz(phi) Ry(theta) Rx(psi): yaw phi about z, pitch
  theta about y, roll psi about x; branch theta in [-pi/2, pi/2], psi and phi in (-pi, pi]
  (no unwrapping: ``state_from`` depends on (qpos, qvel) only). Euler rates come from the
  body rates by W^-1, singular at cos theta = 0;
- u = (u1, u2, u3, u4) (eq. 5.21 units) -> rotor forces F = A^-1 u by
  ``inputs_to_rotor_forces`` with the NOMINAL parameters (the controller's belief: a
  perturbed model keeps the nominal conversion) -> ctrl_i = F_i / gear_z (N per ctrl unit);
  negative F_i are passed on (the reduced model allows them, the ctrlrange is wide);
- d = (d_x, d_y, d_z, d_theta, d_psi, d_phi) (accelerations, as in the reduced model) ->
  qfrc_applied: world force m d_xyz on the translational dofs and body moments
  (I2 d_psi, I1 d_theta, I3 d_phi) about body (x, y, z) on the rotational dofs (the way
  u2..u4 enter), nominal m and I;
- drag: in the MJCF, not here: six passive zero-gain actuators ``drag_x``, ``drag_y``,
  ``drag_z``, ``drag_roll``, ``drag_pitch``, ``drag_yaw`` on the free joint, bias force
  -k (gear . qvel), i.e. (-K1 vx, -K2 vy, -K3 vz, -l K5 p, -l K4 q, -K6 r) on the six dofs,
  evaluated by MuJoCo at every RK4 stage. On a free joint the rotational dofs are body rates,
  so this is body-frame rotational drag; the reduced model puts the same coefficients on the
  Euler rates (the ``drag_placement`` term of :mod:`osmc.systems.quadrotor_rigid_body`).
  MuJoCo's joint damping is one value for all six dofs of a free joint and cannot express
  this. The adapter never writes their ctrl (their gain is 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco

from osmc.kernels import READ, WRITE, kernel, vector
from osmc.systems.quadrotor import (
    ROTOR_POSITIONS,
    ROTOR_YAW_SIGNS,
    Quadrotor,
    QuadrotorParameters,
    inputs_to_rotor_forces,
)
from osmc.systems.quadrotor_rigid_body import euler_rates_to_body_rates, quaternion_from_euler
from sim.adapters.base import Adapter, AdapterKernel

__all__ = ["BODY", "DRAG_ACTUATORS", "JOINT", "ROTORS", "QuadrotorAdapter"]

BODY = "quadrotor"
JOINT = "root"
ROTORS = ("rotor1", "rotor2", "rotor3", "rotor4")  # actuator and site names, i = 1..4
# Passive drag actuators, one per free-joint dof (x, y, z world; x, y, z body).
DRAG_ACTUATORS = ("drag_x", "drag_y", "drag_z", "drag_roll", "drag_pitch", "drag_yaw")

_TOL = 1e-12


def _check(ok: bool, what: str) -> None:
    if not ok:
        raise ValueError(f"quadrotor model: {what}")


# The adapter's kernel parameters p (one vector for both kernels): the free joint's qpos
# and dof addresses, the rotor actuators, their ctrl per newton, the rows of F = W u, and
# per dof of the free joint its disturbance gain and the d it takes.
_Q, _V, _ACT, _CTRL, _UNMIX, _GAIN, _INDEX = 0, 1, 2, 6, 10, 26, 32


@kernel(READ)
def quadrotor_read(qpos, qvel, p, x):
    """x = (x, y, z, theta, psi, phi, x', y', z', theta', psi', phi') from the free joint:
    the ZYX Euler angles of the normalised quaternion (``euler_from_quaternion``) and the
    Euler rates W^-1 of the body rates (``body_rates_to_euler_rates``), their formulas."""
    q, v = int(p[_Q]), int(p[_V])
    w, qx, qy, qz = qpos[q + 3], qpos[q + 4], qpos[q + 5], qpos[q + 6]
    pr, qr, r = qvel[v + 3], qvel[v + 4], qvel[v + 5]
    n2 = w * w + qx * qx + qy * qy + qz * qz
    s = 2.0 * (w * qy - qx * qz) / n2
    theta = math.asin(1.0 if s > 1.0 else -1.0 if s < -1.0 else s)
    psi = math.atan2(2.0 * (qy * qz + w * qx), n2 - 2.0 * (qx * qx + qy * qy))
    phi = math.atan2(2.0 * (qx * qy + w * qz), n2 - 2.0 * (qy * qy + qz * qz))
    cp, sp = math.cos(psi), math.sin(psi)
    phi_dot = (sp * qr + cp * r) / math.cos(theta)
    x[0], x[1], x[2] = qpos[q], qpos[q + 1], qpos[q + 2]
    x[3], x[4], x[5] = theta, psi, phi
    x[6], x[7], x[8] = qvel[v], qvel[v + 1], qvel[v + 2]
    x[9] = cp * qr - sp * r
    x[10] = pr + math.sin(theta) * phi_dot
    x[11] = phi_dot


@kernel(WRITE)
def quadrotor_write(u, d, p, ctrl, qfrc):
    """ctrl_i = F_i / gear_z with F = W u (the inverse of 5.21, nominal parameters);
    qfrc_applied on the free joint's dofs: gain * d (m d_xyz, I2 d_psi, I1 d_theta,
    I3 d_phi)."""
    u1, u2, u3, u4 = u[0], u[1], u[2], u[3]
    for i in range(4):
        w = _UNMIX + 4 * i
        force = p[w] * u1 + p[w + 1] * u2 + p[w + 2] * u3 + p[w + 3] * u4
        ctrl[int(p[_ACT + i])] = p[_CTRL + i] * force
    v = int(p[_V])
    for i in range(6):
        qfrc[v + i] = p[_GAIN + i] * d[int(p[_INDEX + i])]


class QuadrotorAdapter(Adapter):
    stem = "quadrotor"
    has_step_forces = False

    def __init__(self, model: mujoco.MjModel, nominal: mujoco.MjModel | None = None) -> None:
        super().__init__(model)
        joint = model.joint(JOINT)
        _check(
            int(model.jnt_type[joint.id]) == int(mujoco.mjtJoint.mjJNT_FREE),
            f"joint {JOINT!r} must be free",
        )
        self._q = int(joint.qposadr[0])
        self._v = int(joint.dofadr[0])
        _check(
            model.nq == 7 and model.nv == 6 and self._q == 0 and self._v == 0,
            f"joint {JOINT!r} must be the only joint (qpos and qvel are its 7 and 6 values)",
        )
        self._act = tuple(int(model.actuator(name).id) for name in ROTORS)
        nominal_params = self.reduced_plant(nominal if nominal is not None else model).params
        self.nominal_params = nominal_params
        # F = W u (inverse of 5.21, nominal parameters), as float rows; W's columns are the
        # forces of the unit inputs.
        columns = [
            inputs_to_rotor_forces([1.0 if j == k else 0.0 for j in range(4)], nominal_params)
            for k in range(4)
        ]
        self._unmix = tuple(tuple(float(columns[k][i]) for k in range(4)) for i in range(4))
        self._ctrl_per_newton = tuple(1.0 / float(model.actuator_gear[a, 2]) for a in self._act)
        p = nominal_params
        # d (reduced order) -> generalised force per free-joint dof (x, y, z, wx, wy, wz).
        self._dist_gain = (p.mass, p.mass, p.mass, p.inertia_roll, p.inertia_pitch, p.inertia_yaw)
        self._dist_index = (0, 1, 2, 4, 3, 5)  # dof i takes d[_dist_index[i]]
        self._p = vector(
            [
                self._q,
                self._v,
                *self._act,
                *self._ctrl_per_newton,
                *(w for row in self._unmix for w in row),
                *self._dist_gain,
                *self._dist_index,
            ]
        )

    # ------------------------------------------------------------------ parameters
    @classmethod
    def reduced_plant(cls, model: mujoco.MjModel) -> Quadrotor:
        """The reduced model 5.20-5.23 with m, I, l, C, K1..K6 and g read from ``model``.

        Refuses a model that is not the rigid body the reduced model describes: COM off the
        body origin, principal axes not the body axes, rotor sites not at (+-l, +-l, 0) in
        the order of 5.21, thrust not along body z, yaw signs not +,-,+,-, unequal C, drag
        actuators that are not linear drag on one dof each.
        """
        body = model.body(BODY)
        b = body.id
        _check(model.nbody == 2 and model.nv == 6, "must be one free body (nbody 2, nv 6)")
        _check(
            all(abs(float(v)) <= _TOL for v in model.body_ipos[b]),
            "the COM (inertial pos) must be the body origin",
        )
        iquat = [float(v) for v in model.body_iquat[b]]
        _check(abs(abs(iquat[0]) - 1.0) <= _TOL, "principal inertia axes must be the body axes")
        joint = model.joint(JOINT)
        adr = int(joint.dofadr[0])
        _check(
            all(float(model.dof_damping[adr + i]) == 0.0 for i in range(6))
            and all(float(model.dof_armature[adr + i]) == 0.0 for i in range(6)),
            f"joint {JOINT!r} must have zero damping and armature (drag is the drag actuators')",
        )
        arms, factors = [], []
        for name, (px, py), sign in zip(ROTORS, ROTOR_POSITIONS, ROTOR_YAW_SIGNS, strict=True):
            act = model.actuator(name)
            a = act.id
            _check(
                int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_SITE),
                f"actuator {name!r} must have a site transmission",
            )
            site = int(model.actuator_trnid[a, 0])
            _check(model.site(site).name == name, f"actuator {name!r} must act on site {name!r}")
            _check(int(model.site_bodyid[site]) == b, f"site {name!r} must be on body {BODY!r}")
            sq = [float(v) for v in model.site_quat[site]]
            _check(abs(abs(sq[0]) - 1.0) <= _TOL, f"site {name!r} must be aligned with the body")
            sx, sy, sz = (float(v) for v in model.site_pos[site])
            _check(abs(sz) <= _TOL, f"site {name!r} must lie in the body's z = 0 plane")
            _check(
                sx * px > 0.0 and sy * py > 0.0 and abs(abs(sx) - abs(sy)) <= _TOL,
                f"site {name!r} at ({sx:g}, {sy:g}) is not at ({px:+g} l, {py:+g} l) (eq. 5.21)",
            )
            arms.append(abs(sx))
            _check(
                int(model.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
                and float(model.actuator_gainprm[a, 0]) == 1.0
                and int(model.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_NONE)
                and int(model.actuator_dyntype[a]) == int(mujoco.mjtDyn.mjDYN_NONE),
                f"actuator {name!r} must be a plain force actuator (gain 1, no bias, no dynamics)",
            )
            gear = [float(v) for v in model.actuator_gear[a]]
            _check(
                gear[2] > 0.0 and all(gear[k] == 0.0 for k in (0, 1, 3, 4)),
                f"actuator {name!r} gear must be (0, 0, g, 0, 0, +-C g) with g > 0",
            )
            _check(
                gear[5] * sign > 0.0,
                f"actuator {name!r} yaw moment sign must be {sign:+g} (eq. 5.21, u4 row)",
            )
            factors.append(abs(gear[5]) / gear[2])
        _check(max(arms) - min(arms) <= _TOL, f"rotor arm lengths differ: {arms}")
        _check(max(factors) - min(factors) <= _TOL, f"rotor moment factors C differ: {factors}")
        gravity = [float(v) for v in model.opt.gravity]
        _check(gravity[0] == 0.0 and gravity[1] == 0.0, "gravity must be along -z")
        drag = []  # generalised damping per dof (N s/m, N m s/rad)
        for k, name in enumerate(DRAG_ACTUATORS):
            a = model.actuator(name).id
            gear = [float(v) for v in model.actuator_gear[a]]
            bias = [float(v) for v in model.actuator_biasprm[a, :3]]
            _check(
                int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT)
                and int(model.actuator_trnid[a, 0]) == joint.id
                and gear == [1.0 if i == k else 0.0 for i in range(6)],
                f"actuator {name!r} must act on joint {JOINT!r} with gear e_{k + 1}",
            )
            _check(
                float(model.actuator_gainprm[a, 0]) == 0.0
                and int(model.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE)
                and bias[0] == 0.0
                and bias[1] == 0.0
                and bias[2] <= 0.0,
                f"actuator {name!r} must be passive linear drag (gain 0, bias 0 0 -k)",
            )
            drag.append(-bias[2])
        l_arm = arms[0]
        inertia = [float(v) for v in model.body_inertia[b]]
        return Quadrotor(
            QuadrotorParameters(
                mass=float(model.body_mass[b]),
                inertia_pitch=inertia[1],
                inertia_roll=inertia[0],
                inertia_yaw=inertia[2],
                arm_length=l_arm,
                drag_x=drag[0],
                drag_y=drag[1],
                drag_z=drag[2],
                drag_pitch=drag[4] / l_arm,  # K4: pitch moment l K4 about body y
                drag_roll=drag[3] / l_arm,  # K5: roll moment l K5 about body x
                drag_yaw=drag[5],
                gravity=-gravity[2],
                moment_factor=factors[0],
            )
        )

    @classmethod
    def rotor_force_range(cls, model: mujoco.MjModel) -> tuple[float, float]:
        """(lowest, highest) rotor force in N that the rotors' ctrlrange lets through (the
        intersection over the four rotors; (-inf, inf) where a rotor is not limited)."""
        lo, hi = -math.inf, math.inf
        for name in ROTORS:
            a = model.actuator(name).id
            if model.actuator_ctrllimited[a]:
                gear = float(model.actuator_gear[a, 2])
                lo = max(lo, float(model.actuator_ctrlrange[a, 0]) * gear)
                hi = min(hi, float(model.actuator_ctrlrange[a, 1]) * gear)
        return lo, hi

    # ------------------------------------------------------------------ state maps
    def compiled(self) -> AdapterKernel:
        return AdapterKernel(quadrotor_read, quadrotor_write, self._p, n_x=12, n_u=4, n_d=6)

    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        if len(x) != 12:
            raise ValueError(f"x must have the 12 reduced states, got {len(x)}")
        theta, psi, phi = float(x[3]), float(x[4]), float(x[5])
        if not abs(theta) < 0.5 * math.pi:
            raise ValueError(f"|theta| = {abs(theta)!r} rad must be < pi/2 (Euler chart)")
        q, v = self._q, self._v
        data.qpos[q : q + 3] = x[0:3]
        data.qpos[q + 3 : q + 7] = quaternion_from_euler(phi, theta, psi)
        data.qvel[v : v + 3] = x[6:9]
        data.qvel[v + 3 : v + 6] = euler_rates_to_body_rates(
            theta, psi, float(x[9]), float(x[10]), float(x[11])
        )
