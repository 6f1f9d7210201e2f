"""Adapters of the one-joint twins: reduced state (q, q') of one named joint.

The reduced control u and the disturbance are accelerations of that joint; the adapter turns
them into the actuator's ctrl and a generalised force with the *nominal* inertia about the
joint (the controller's belief: a perturbed model keeps the nominal conversion, so a heavier
body really does accelerate less).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco

from osmc.kernels import READ, WRITE, kernel, vector
from sim.adapters.base import Adapter, AdapterKernel

__all__ = ["OneJointAdapter"]


@kernel(READ)
def one_joint_read(qpos, qvel, p, x):
    """x = (qpos[p0], qvel[p1])."""
    x[0] = qpos[int(p[0])]
    x[1] = qvel[int(p[1])]


@kernel(WRITE)
def one_joint_write(u, d, p, ctrl, qfrc):
    """ctrl[p2] = (I / gear) u, qfrc[p1] = I d; p = (qpos address, dof, actuator, I / gear, I)."""
    ctrl[int(p[2])] = p[3] * u[0]
    qfrc[int(p[1])] = p[4] * d[0]


class OneJointAdapter(Adapter):
    """x = (qpos, qvel) of ``joint``; u -> ``actuator`` ctrl = I u / gear; d -> qfrc = I d.

    Subclasses name ``joint`` and ``actuator`` and give ``inertia(model)``: the generalised
    inertia (kg or kg m^2) converting the reduced accelerations to forces or torques.
    """

    joint: str = ""
    actuator: str = ""

    @classmethod
    def inertia(cls, model: mujoco.MjModel) -> float:
        raise NotImplementedError

    def __init__(self, model: mujoco.MjModel, nominal: mujoco.MjModel | None = None) -> None:
        super().__init__(model)
        joint = model.joint(self.joint)
        self._qpos = int(joint.qposadr[0])
        self._dof = int(joint.dofadr[0])
        self._act = int(model.actuator(self.actuator).id)
        inertia = self.inertia(nominal if nominal is not None else model)
        self._ctrl_per_u = inertia / float(model.actuator_gear[self._act, 0])
        self._force_per_d = inertia

    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        data.qpos[self._qpos] = x[0]
        data.qvel[self._dof] = x[1]

    def compiled(self) -> AdapterKernel:
        p = vector([self._qpos, self._dof, self._act, self._ctrl_per_u, self._force_per_d])
        return AdapterKernel(one_joint_read, one_joint_write, p, n_x=2, n_u=1, n_d=1)
