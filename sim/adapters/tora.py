"""TORA twin in normalised units (eq. 5.17).

The MJCF's masses make the normalisation the identity (M + m = 1 kg, k = 1 N/m,
I + m e^2 = 1 kg m^2, so 1 normalised time unit = 1 s and z1 = platform displacement in m);
``reduced_plant`` refuses a model where it is not. State (z1, z2, theta1, theta2) =
(slide qpos, slide qvel, hinge qpos, hinge qvel); v -> ``rotor_torque`` ctrl (N m / gear);
disturbances w_z -> qfrc_applied on the slide (N), w_theta -> on the hinge (N m).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco

from osmc.kernels import READ, WRITE, kernel, vector
from osmc.systems.tora import ToraParameters, ToraPlant
from sim.adapters.base import Adapter, AdapterKernel
from sim.adapters.inertia import axis_inertia, com_offset_from_axis

__all__ = ["ToraAdapter"]

_IDENTITY_TOL = 1e-9


@kernel(READ)
def tora_read(qpos, qvel, p, x):
    """x = (slide qpos, slide qvel, hinge qpos, hinge qvel); p = (slide qpos address, hinge
    qpos address, slide dof, hinge dof, actuator, ctrl per v)."""
    x[0], x[1] = qpos[int(p[0])], qvel[int(p[2])]
    x[2], x[3] = qpos[int(p[1])], qvel[int(p[3])]


@kernel(WRITE)
def tora_write(u, d, p, ctrl, qfrc):
    """ctrl = v / gear; w_z on the slide, w_theta on the hinge."""
    ctrl[int(p[4])] = p[5] * u[0]
    qfrc[int(p[2])] = d[0]
    qfrc[int(p[3])] = d[1]


class ToraAdapter(Adapter):
    stem = "tora"

    def __init__(self, model: mujoco.MjModel, nominal: mujoco.MjModel | None = None) -> None:
        super().__init__(model)
        slide, hinge = model.joint("slide"), model.joint("hinge")
        self._q = (int(slide.qposadr[0]), int(hinge.qposadr[0]))
        self._v = (int(slide.dofadr[0]), int(hinge.dofadr[0]))
        self._act = int(model.actuator("rotor_torque").id)
        self.reduced_plant(nominal if nominal is not None else model)  # checks the scaling
        self._ctrl_per_v = 1.0 / float(model.actuator_gear[self._act, 0])

    @classmethod
    def reduced_plant(cls, model: mujoco.MjModel) -> ToraPlant:
        params = ToraParameters(
            total_mass=float(model.body("platform").mass[0] + model.body("rotor").mass[0]),
            spring=float(model.jnt_stiffness[model.joint("slide").id]),
            rotor_inertia=axis_inertia(model, "rotor", "hinge"),
            eccentric_moment=float(model.body("rotor").mass[0])
            * com_offset_from_axis(model, "rotor", "hinge"),
        )
        for name in ("total_mass", "spring", "rotor_inertia"):
            value = getattr(params, name)
            if abs(value - 1.0) > _IDENTITY_TOL:
                raise ValueError(
                    f"the TORA model's {name} is {value!r}; the adapter maps normalised units "
                    "one to one and needs M + m = 1 kg, k = 1 N/m, I + m e^2 = 1 kg m^2"
                )
        return ToraPlant(params)

    def compiled(self) -> AdapterKernel:
        p = vector([*self._q, *self._v, self._act, self._ctrl_per_v])
        return AdapterKernel(tora_read, tora_write, p, n_x=4, n_u=1, n_d=2)

    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        data.qpos[self._q[0]], data.qvel[self._v[0]] = x[0], x[1]
        data.qpos[self._q[1]], data.qvel[self._v[1]] = x[2], x[3]
