"""The adapters' maps against each other: ``states_from`` (over recorded rows, used to
assemble a rollout) against ``state_from`` row by row, and ``writer(data)`` against
``apply``; and the backend's MjData reuse against a fresh MjData."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.runner import prepare, run
from sim.scenarios import all_scenarios

SCENARIOS = [sc.name for sc in all_scenarios()]


@pytest.mark.parametrize("name", SCENARIOS)
def test_recorded_states_equal_row_by_row_states(name):
    p = prepare(name)
    r = run(p, "mujoco", duration=min(0.3, p.scenario.short_duration))
    adapter = p.scenario.adapter(p.model, nominal=p.nominal)
    qpos, qvel = r.channels["qpos"], r.channels["qvel"]
    rows = np.array([adapter.state_from(q, v) for q, v in zip(qpos, qvel, strict=True)])
    if adapter.compiled() is not None:  # the read kernel both ways: the same bits
        np.testing.assert_array_equal(adapter.states_from(qpos, qvel), rows)
    # Otherwise the same formulas by numpy's ufuncs and by math: equal to rounding (a few
    # ulp at most where numpy's SIMD kernels differ from libm).
    np.testing.assert_allclose(adapter.states_from(qpos, qvel), rows, rtol=4e-16, atol=4e-16)
    np.testing.assert_array_equal(r.x, adapter.states_from(qpos, qvel))


@pytest.mark.parametrize("name", SCENARIOS)
def test_writer_has_the_effect_of_apply(name):
    p = prepare(name)
    adapter = p.scenario.adapter(p.model, nominal=p.nominal)
    rng = np.random.default_rng(3)
    n_u, n_d = len(p.case.plant.input_names), len(p.case.plant.disturbance_names)
    a, b = mujoco.MjData(p.model), mujoco.MjData(p.model)
    write = adapter.writer(b)
    for _ in range(5):
        u = tuple(rng.uniform(-1.0, 1.0, n_u).tolist())
        for d in ((0.0,) * n_d, tuple(rng.uniform(-0.5, 0.5, n_d).tolist())):
            adapter.apply(a, u, d)
            write(u, d)
            np.testing.assert_array_equal(a.ctrl, b.ctrl)
            np.testing.assert_array_equal(a.qfrc_applied, b.qfrc_applied)


def test_reused_mjdata_gives_the_rollout_of_a_fresh_one():
    # The backend keeps one MjData per model and thread and resets it (mj_resetData): a run
    # after another run (another seed, another length) equals the first run bit for bit.
    p = prepare("inverted-pendulum/hjb")
    first = run(p, "mujoco", duration=0.5)
    run(p, "mujoco", duration=0.2, seed=5)
    again = run(p, "mujoco", duration=0.5)
    np.testing.assert_array_equal(first.x, again.x)
    np.testing.assert_array_equal(first.channels["qvel"], again.channels["qvel"])


@pytest.mark.parametrize("name", SCENARIOS)
def test_a_compiled_adapter_states_its_sizes_and_refuses_others(name):
    # The kernels index without bounds checks: the Python side checks the lengths.
    p = prepare(name)
    kernels = p.adapter.compiled()
    if kernels is None:
        pytest.skip("an adapter written in Python")
    plant = p.case.plant
    assert (kernels.n_x, kernels.n_u, kernels.n_d) == (
        plant.n_states,
        plant.n_inputs,
        plant.n_disturbances,
    )
    data = mujoco.MjData(p.model)
    write = p.adapter.writer(data)
    with pytest.raises(ValueError, match="u and d must have"):
        write((0.0,) * (plant.n_inputs + 1), (0.0,) * plant.n_disturbances)
    with pytest.raises(ValueError, match="qpos and qvel must have"):
        p.adapter.state_from(data.qpos[:-1], data.qvel)
