"""Double integrator twin: x1 = slide qpos (m), x2 = slide qvel (m/s).

u (m/s^2) -> actuator ``force`` ctrl = m u / gear (N); xi (m/s^2) -> qfrc_applied = m xi (N)
on the slide dof, with m read from the compiled block mass.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco

from sim.adapters.base import Adapter

__all__ = ["DoubleIntegratorAdapter"]


class DoubleIntegratorAdapter(Adapter):
    stem = "double_integrator"

    def __init__(self, model: mujoco.MjModel) -> None:
        super().__init__(model)
        joint = model.joint("slide")
        self._qpos = int(joint.qposadr[0])
        self._dof = int(joint.dofadr[0])
        self._act = int(model.actuator("force").id)
        self.mass = float(model.body("block").mass[0])
        self._gear = float(model.actuator_gear[self._act, 0])

    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        data.qpos[self._qpos] = x[0]
        data.qvel[self._dof] = x[1]

    def apply(self, data: mujoco.MjData, u: Sequence[float], d: Sequence[float]) -> None:
        data.ctrl[self._act] = self.mass * u[0] / self._gear
        data.qfrc_applied[self._dof] = self.mass * d[0]

    def state_from(self, qpos, qvel) -> list[float]:
        return [float(qpos[self._qpos]), float(qvel[self._dof])]
