"""Double integrator twin: x1 = slide qpos (m), x2 = slide qvel (m/s).

u (m/s^2) -> actuator ``force`` ctrl = m u / gear (N); xi (m/s^2) -> qfrc_applied = m xi (N)
on the slide dof, with m the *nominal* block mass (the controller's belief: a perturbed model
keeps the nominal conversion, so a heavier block really does accelerate less).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from osmc.systems.double_integrator import DoubleIntegrator
from sim.adapters.base import Adapter

__all__ = ["DoubleIntegratorAdapter"]


class DoubleIntegratorAdapter(Adapter):
    stem = "double_integrator"

    def __init__(self, model: mujoco.MjModel, nominal: mujoco.MjModel | None = None) -> None:
        super().__init__(model)
        joint = model.joint("slide")
        self._qpos = int(joint.qposadr[0])
        self._dof = int(joint.dofadr[0])
        self._act = int(model.actuator("force").id)
        self.mass = float((nominal if nominal is not None else model).body("block").mass[0])
        self._gear = float(model.actuator_gear[self._act, 0])

    def states_from(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        return np.column_stack([qpos[:, self._qpos], qvel[:, self._dof]])

    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        data.qpos[self._qpos] = x[0]
        data.qvel[self._dof] = x[1]

    def apply(self, data: mujoco.MjData, u: Sequence[float], d: Sequence[float]) -> None:
        data.ctrl[self._act] = self.mass * u[0] / self._gear
        data.qfrc_applied[self._dof] = self.mass * d[0]

    @classmethod
    def reduced_plant(cls, model: mujoco.MjModel) -> DoubleIntegrator:
        """The unit-mass double integrator; refuses a model whose block is not 1 kg (the
        reduced model has no mass parameter: u is the acceleration)."""
        mass = float(model.body("block").mass[0])
        if abs(mass - 1.0) > 1e-12:
            raise ValueError(f"the double integrator's block must be 1 kg, got {mass!r} kg")
        return DoubleIntegrator()

    def state_from(self, qpos, qvel) -> list[float]:
        return [float(qpos[self._qpos]), float(qvel[self._dof])]
