"""The adapter interface between a reduced model and its MJCF twin.

An adapter is built from a compiled ``MjModel``; it resolves every joint, actuator and
dof by name once (MuJoCo's own KeyError lists the valid names on a typo) and then maps:

- ``state(data)``: MjData -> the reduced state, a list of Python floats;
- ``set_state(data, x)``: the reduced state -> qpos/qvel (a right inverse of ``state``);
- ``apply(data, u, d)``: the reduced control -> ``ctrl`` and the disturbance (in the reduced
  model's units) -> ``qfrc_applied`` (a generalised force).

``reduced_parameters()`` reads the parameters the controller is designed with from the
compiled model (masses, inertias, COM offsets, damping, gear): one source of truth.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco

__all__ = ["Adapter"]


class Adapter:
    stem: str = ""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model

    def state(self, data: mujoco.MjData) -> list[float]:
        return self.state_from(data.qpos, data.qvel)

    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        raise NotImplementedError

    def apply(self, data: mujoco.MjData, u: Sequence[float], d: Sequence[float]) -> None:
        raise NotImplementedError

    def state_from(self, qpos, qvel) -> list[float]:
        """The reduced state from one recorded (qpos, qvel) row; used after the loop."""
        raise NotImplementedError
