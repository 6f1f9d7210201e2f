"""Double integrator twin: x1 = slide qpos (m), x2 = slide qvel (m/s).

u (m/s^2) -> actuator ``force`` ctrl = m u / gear (N); xi (m/s^2) -> qfrc_applied = m xi (N)
on the slide dof, with m the *nominal* block mass (see ``sim.adapters.one_joint``).
"""

from __future__ import annotations

import mujoco

from osmc.systems.double_integrator import DoubleIntegrator
from sim.adapters.one_joint import OneJointAdapter

__all__ = ["DoubleIntegratorAdapter"]


class DoubleIntegratorAdapter(OneJointAdapter):
    stem = "double_integrator"
    joint = "slide"
    actuator = "force"

    @classmethod
    def inertia(cls, model: mujoco.MjModel) -> float:
        """The block mass, kg."""
        return float(model.body("block").mass[0])

    @classmethod
    def reduced_plant(cls, model: mujoco.MjModel) -> DoubleIntegrator:
        """The unit-mass double integrator; refuses a model whose block is not 1 kg (the
        reduced model has no mass parameter: u is the acceleration)."""
        mass = cls.inertia(model)
        if abs(mass - 1.0) > 1e-12:
            raise ValueError(f"the double integrator's block must be 1 kg, got {mass!r} kg")
        return DoubleIntegrator()
