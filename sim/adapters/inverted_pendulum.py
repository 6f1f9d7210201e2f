"""Inverted pendulum twin: x1 = hinge qpos (rad, 0 = upright), x2 = hinge qvel (rad/s).

u (rad/s^2) -> actuator ``torque`` ctrl = J u / gear, with J the *nominal* inertia about the
pivot (the controller's belief: a perturbed model keeps the nominal conversion);
xi (rad/s^2) -> qfrc_applied = J xi (N m) on the hinge dof.
"""

from __future__ import annotations

import mujoco

from osmc.systems.inverted_pendulum import InvertedPendulum, PendulumParameters
from sim.adapters.inertia import axis_inertia, com_offset_from_axis
from sim.adapters.one_joint import OneJointAdapter

__all__ = ["InvertedPendulumAdapter"]


class InvertedPendulumAdapter(OneJointAdapter):
    stem = "inverted_pendulum"
    joint = "hinge"
    actuator = "torque"

    @classmethod
    def inertia(cls, model: mujoco.MjModel) -> float:
        """J, the pole's inertia about the pivot, kg m^2."""
        return cls.reduced_plant(model).params.J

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
