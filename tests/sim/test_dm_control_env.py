"""The dm_control environment of a scenario reproduces the MuJoCo backend bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from sim.adapters.inverted_pendulum import InvertedPendulumAdapter
from sim.backends.mujoco import simulate
from sim.runner import prepare

dm_control_env = pytest.importorskip("sim.dm_control_env")


def test_environment_reproduces_the_mujoco_backend():
    env = dm_control_env.load("inverted-pendulum/clf")
    p = prepare("inverted-pendulum/clf")
    ts = env.reset()
    x = ts.observation["state"].tolist()
    assert x == list(p.case.x0)
    law = p.case.make_controller()
    law.reset(x, 0.0)
    states = [x]
    for k in range(500):
        u, _ = law(k * p.case.control_dt, x)
        ts = env.step(np.array(u))
        x = ts.observation["state"].tolist()
        states.append(x)
    plant = p.case.plant
    ref = simulate(
        p.model,
        InvertedPendulumAdapter(p.model),
        p.case.make_controller(),
        p.case.x0,
        duration=0.5,
        control_dt=p.case.control_dt,
        plant=plant,
    )
    assert np.array_equal(np.array(states), ref.x)  # same model, steps and controls
    assert ts.reward == pytest.approx(-(x[0] ** 2 + x[1] ** 2 + u[0] ** 2), rel=1e-12)
    assert env.action_spec().shape == (1,)
