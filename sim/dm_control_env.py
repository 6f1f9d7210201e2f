"""Every scenario as a dm_control ``control.Environment``.

So that dm_control's viewer, its RL tooling (``dm_env`` agents, wrappers) and the
suite's conventions can drive the twins. The environment's action is the reduced control
(the scenario's input names and units), written through the same adapter the MuJoCo
backend uses; the observation is the reduced state; the reward is minus the running cost
x'x + u'u (a generic regulation reward: scenarios differ in their printed costs). The
episode starts from the scenario's initial state and lasts its duration; the control
timestep is the scenario's control period, with ``control_dt / timestep`` physics steps
per action, as in the MuJoCo backend, whose rollout this environment reproduces.

``import sim.dm_control_env`` imports dm_control (half a second, and it configures the root
logger through absl); nothing else in the project does.
"""

from __future__ import annotations

import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from osmc.simulate import whole_multiple
from sim.runner import Prepared, prepare

__all__ = ["ScenarioTask", "load"]


class ScenarioTask(base.Task):
    """The reduced control in, the reduced state out, through the scenario's adapter."""

    def __init__(self, prepared: Prepared, physics: dm_mujoco.Physics) -> None:
        super().__init__(random=np.random.RandomState(prepared.scenario.default_seed))
        self.prepared = prepared
        self.adapter = prepared.scenario.adapter(physics.model.ptr, nominal=prepared.nominal)
        self.n_inputs = prepared.case.plant.n_inputs
        self.n_disturbances = prepared.case.plant.n_disturbances
        self._zero_d = (0.0,) * self.n_disturbances

    def initialize_episode(self, physics: dm_mujoco.Physics) -> None:
        with physics.reset_context():
            self.adapter.set_state(physics.data.ptr, list(self.prepared.case.x0))

    def action_spec(self, physics: dm_mujoco.Physics) -> specs.Array:
        names = "\t".join(self.prepared.case.plant.input_names)
        return specs.Array(shape=(self.n_inputs,), dtype=float, name=names)

    def before_step(self, action, physics: dm_mujoco.Physics) -> None:
        self.adapter.apply(physics.data.ptr, [float(a) for a in action], self._zero_d)

    def get_observation(self, physics: dm_mujoco.Physics) -> dict[str, np.ndarray]:
        return {"state": np.array(self.adapter.state(physics.data.ptr))}

    def get_reward(self, physics: dm_mujoco.Physics) -> float:
        x = np.array(self.adapter.state(physics.data.ptr))
        u = np.array(physics.data.ctrl)
        return -float(x @ x + u @ u)


def load(name: str, **prepare_options) -> control.Environment:
    """The scenario ``name`` as a dm_control environment (options as ``sim.runner.prepare``:
    ``perturb``, ``timestep``, ``integrator``)."""
    prepared = prepare(name, **prepare_options)
    physics = dm_mujoco.Physics.from_model(dm_mujoco.wrapper.MjModel(prepared.model))
    task = ScenarioTask(prepared, physics)
    case = prepared.case
    n_sub = whole_multiple("control_dt", case.control_dt, prepared.model.opt.timestep, "timestep")
    return control.Environment(
        physics,
        task,
        time_limit=case.duration,
        n_sub_steps=n_sub,
    )
