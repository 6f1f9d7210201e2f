"""Inverted pendulum twin: x1 = hinge qpos (rad, 0 = upright), x2 = hinge qvel (rad/s).

u (rad/s^2) -> actuator ``torque`` ctrl = J u / gear, with J the *nominal* inertia about the
pivot (the controller's belief: a perturbed model keeps the nominal conversion);
xi (rad/s^2) -> qfrc_applied = J xi (N m) on the hinge dof.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from osmc.systems.inverted_pendulum import InvertedPendulum, PendulumParameters
from sim.adapters.base import Adapter
from sim.adapters.inertia import axis_inertia, com_offset_from_axis

__all__ = ["InvertedPendulumAdapter"]


class InvertedPendulumAdapter(Adapter):
    stem = "inverted_pendulum"

    def __init__(self, model: mujoco.MjModel, nominal: mujoco.MjModel | None = None) -> None:
        super().__init__(model)
        joint = model.joint("hinge")
        self._qpos = int(joint.qposadr[0])
        self._dof = int(joint.dofadr[0])
        self._act = int(model.actuator("torque").id)
        J = self.reduced_plant(nominal if nominal is not None else model).params.J
        self._ctrl_per_u = J / float(model.actuator_gear[self._act, 0])
        self._torque_per_xi = J

    @classmethod
    def reduced_plant(cls, model: mujoco.MjModel) -> InvertedPendulum:
        m = float(model.body("pole").mass[0])
        return InvertedPendulum(
            PendulumParameters(
                m=m,
                l=com_offset_from_axis(model, "pole", "hinge"),
                J=axis_inertia(model, "pole", "hinge"),
                beta=float(model.dof_damping[model.joint("hinge").dofadr[0]]),
                g=float(-model.opt.gravity[2]),
            )
        )

    def state_from(self, qpos, qvel) -> list[float]:
        return [float(qpos[self._qpos]), float(qvel[self._dof])]

    def states_from(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        return np.column_stack([qpos[:, self._qpos], qvel[:, self._dof]])

    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        data.qpos[self._qpos] = x[0]
        data.qvel[self._dof] = x[1]

    def apply(self, data: mujoco.MjData, u: Sequence[float], d: Sequence[float]) -> None:
        data.ctrl[self._act] = self._ctrl_per_u * u[0]
        data.qfrc_applied[self._dof] = self._torque_per_xi * d[0]
