"""The lane-change twin (models/lane_change) against the bicycle model of eqs 2.83-2.92.

Oracles: Table 2.4 (the parameters read from the compiled model), the osmc model's f(x, u)
(derivative level, 100 seeded random states and steering angles), the analytic backend's
trajectory (trajectory level, with the error predicted by the order of MuJoCo's force hold)
and the published figure readings y_E(3) = 5 m, eta(3) = 0 (Figs 2.9/2.11).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from osmc.published import ch2_lane_change as ch2
from osmc.systems.lane_change import LaneChangeVehicle, VehicleParameters
from sim.adapters.lane_change import LaneChangeAdapter
from sim.models import load_model
from sim.runner import prepare, run
from sim.scenarios.lane_change import SCENARIOS

SCENARIO = SCENARIOS[0]
CONTROL_DT = ch2.CONTROL_DT  # 1 ms
# The fastest rate of the closed loop: the boundary-layer gain M/epsilon = 150 1/s.
FASTEST_RATE = ch2.GAIN_M / ch2.EPSILON


def _all_warnings(data: mujoco.MjData) -> dict[str, int]:
    return {
        name: int(data.warning[int(v)].number)
        for name, v in mujoco.mjtWarning.__members__.items()
        if name != "mjNWARNING"
    }


def _random_states(rng: np.random.Generator, n: int) -> np.ndarray:
    """Seeded states spanning the tire law's three branches (|alpha| up to ~30 deg)."""
    return np.column_stack(
        [
            rng.uniform(-100.0, 100.0, n),  # x_E, m
            rng.uniform(-10.0, 10.0, n),  # y_E, m
            rng.uniform(-math.pi, math.pi, n),  # theta_r, rad
            rng.uniform(5.0, 40.0, n),  # U, m/s (> 0: the slip angles divide by U)
            rng.uniform(-3.0, 3.0, n),  # V, m/s
            rng.uniform(-1.0, 1.0, n),  # r, rad/s
        ]
    )


# ---------------------------------------------------------------- the model
@pytest.mark.parametrize("scene", [False, True])
def test_model_steps_one_second_under_random_steering_without_warnings(scene):
    model = load_model("lane_change", scene=scene)
    data = mujoco.MjData(model)
    adapter = LaneChangeAdapter(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("straight_running").id)
    rng = np.random.default_rng(7)
    lo, hi = model.actuator_ctrlrange[model.actuator("steering").id]
    n = round(1.0 / model.opt.timestep)
    for k in range(n):
        if k % 10 == 0:  # a new random steering angle every 10 ms
            adapter.apply(data, [rng.uniform(lo, hi)], [])
        adapter.before_step(data)
        mujoco.mj_step(model, data)
    assert data.time == pytest.approx(1.0, abs=1e-12)
    assert _all_warnings(data) == dict.fromkeys(_all_warnings(data), 0)
    x = adapter.state(data)
    assert all(math.isfinite(v) for v in x)
    assert x[3] > 0.0  # U stays in the tire law's domain (the slip angles divide by U)


def test_parameters_read_from_the_model_are_table_2_4():
    vehicle = LaneChangeAdapter.reduced_plant(load_model("lane_change"))
    p = vehicle.params
    # Table 2.4, l. 2622-2632; g = 9.81 m/s^2 (the osmc model's choice).
    assert (p.m, p.I_z, p.a, p.b) == (1300.2, 1969.0, 1.258, 1.612)
    assert p.g == 9.81
    assert p == VehicleParameters()  # tire-law constants: the osmc defaults
    assert vehicle == LaneChangeVehicle()
    nominal = ch2.lane_change_runs().nominal
    assert (nominal.a_eta, nominal.b_v) == (
        pytest.approx(-3.7471, abs=5e-5),
        pytest.approx(-63.389, abs=5e-4),
    )  # printed, l. 2638


def test_mass_matrix_is_diag_m_m_iz():
    model = load_model("lane_change")
    data = mujoco.MjData(model)
    data.qpos[:] = (3.0, -2.0, 0.7)
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    np.testing.assert_array_equal(M, np.diag([1300.2, 1300.2, 1969.0]))
    np.testing.assert_array_equal(data.qfrc_bias, 0.0)  # no Coriolis term in world axes


def test_adapter_round_trip_and_body_sensors():
    model = load_model("lane_change")
    data = mujoco.MjData(model)
    adapter = LaneChangeAdapter(model)
    rng = np.random.default_rng(1)
    vel = model.sensor("body_velocity")
    rate = model.sensor("body_rate")
    for x in _random_states(rng, 50):
        adapter.set_state(data, x.tolist())
        np.testing.assert_allclose(adapter.state(data), x, rtol=1e-14, atol=1e-13)
        mujoco.mj_forward(model, data)
        # MuJoCo's own body-frame velocity of the CG site: (U, V, 0), gyro z = r.
        sv = data.sensordata[vel.adr[0] : vel.adr[0] + 3]
        sr = data.sensordata[rate.adr[0] : rate.adr[0] + 3]
        np.testing.assert_allclose(sv, [x[3], x[4], 0.0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(sr, [0.0, 0.0, x[5]], rtol=0, atol=1e-14)


def test_steering_is_clamped_to_the_ctrlrange_like_mujoco():
    model = load_model("lane_change")
    data = mujoco.MjData(model)
    adapter = LaneChangeAdapter(model)
    hi = float(model.actuator_ctrlrange[model.actuator("steering").id, 1])
    assert hi == pytest.approx(math.radians(30.0), rel=1e-15)
    adapter.apply(data, [1.0], [])
    assert adapter.steering(data) == hi
    adapter.apply(data, [-0.1], [])
    assert adapter.steering(data) == -0.1


# --------------------------------------------------------- derivative level
def test_mujoco_acceleration_matches_bicycle_model():
    """qacc under the applied tire/drive/drag wrench, converted to (U', V', r'), equals the
    osmc model's f(x, delta) to 1e-9 relative for 100 seeded random (x, delta)."""
    model = load_model("lane_change")
    data = mujoco.MjData(model)
    adapter = LaneChangeAdapter(model)
    plant = LaneChangeAdapter.reduced_plant(model)
    rng = np.random.default_rng(2024)
    lo, hi = model.actuator_ctrlrange[model.actuator("steering").id]
    worst = 0.0
    saturated = 0
    for x in _random_states(rng, 100):
        delta = float(rng.uniform(lo, hi))
        adapter.set_state(data, x.tolist())
        adapter.apply(data, [delta], [])
        adapter.before_step(data)
        mujoco.mj_forward(model, data)
        got = np.array(adapter.state_derivative(data))
        want = plant.f(0.0, x, np.array([delta]), np.zeros(0))
        scale = np.maximum(np.abs(want), 1e-6 * np.abs(want).max())
        worst = max(worst, float(np.max(np.abs(got - want) / scale)))
        alpha_f, alpha_r = plant.slip_angles(x, delta)
        saturated += max(abs(alpha_f), abs(alpha_r)) > math.radians(8.0)
    assert worst < 1e-9
    assert saturated >= 20  # the samples reach the saturated branch of f (eq. 2.87)


# --------------------------------------------------------- trajectory level
@pytest.fixture(scope="module")
def runs():
    analytic = run(SCENARIO, "analytic")
    mujoco_runs = {}
    for h in (CONTROL_DT, CONTROL_DT / 2):
        rollout = run(prepare(SCENARIO, timestep=h), "mujoco")
        every = round(CONTROL_DT / h)
        mujoco_runs[h] = (rollout, rollout.x[::every], rollout.u[::every])
    return analytic, mujoco_runs


def test_trajectory_difference_is_the_first_order_force_hold(runs):
    """MuJoCo holds the tire wrench over each physics step (before_step), RK4 integrates
    the held motion exactly (constant qacc), so the difference to the analytic RK4 run
    (global error O(h^4), negligible) is the hold's global error C h + O(h^2): halving h
    halves it, and the Richardson estimate 2 (x_h - x_{h/2}) predicts e(h) up to the next
    term, smaller by a factor of order h (M/epsilon) = 0.15."""
    analytic, mj = runs
    h = CONTROL_DT
    (_, x_h, u_h), (_, x_h2, u_h2) = mj[h], mj[h / 2]
    # States and the steering the law computed from them, side by side.
    x_h, x_h2 = np.column_stack([x_h[:-1], u_h]), np.column_stack([x_h2[:-1], u_h2])
    reference = np.column_stack([analytic.x[:-1], analytic.u])
    e_h = x_h - reference
    e_h2 = x_h2 - reference
    max_h, max_h2 = np.abs(e_h).max(axis=0), np.abs(e_h2).max(axis=0)
    ratio = max_h / max_h2
    order_slack = h * FASTEST_RATE  # the O(h^2) term relative to the O(h) one
    np.testing.assert_array_less(np.abs(ratio - 2.0), 2.0 * order_slack)
    predicted = 2.0 * (x_h - x_h2)
    residual = np.abs(e_h - predicted).max(axis=0)
    np.testing.assert_array_less(residual, order_slack * np.abs(predicted).max(axis=0))
    # The difference itself (recorded in models/lane_change/README.md), within the
    # first-order estimate.
    np.testing.assert_array_less(max_h, (1.0 + order_slack) * np.abs(predicted).max(axis=0))


def test_published_observables_agree_on_both_backends(runs):
    analytic, mj = runs
    h = CONTROL_DT
    rollout, _, _ = mj[h]
    plant = LaneChangeAdapter.reduced_plant(load_model("lane_change"))
    y_a, eta_a = plant.lateral_state(analytic.x[-1])
    y_m, eta_m = plant.lateral_state(rollout.x[-1])
    # The published run is this scenario's analytic run.
    published = ch2.lane_change_runs().nonlinear_run
    assert (y_a, eta_a) == plant.lateral_state(published.x[-1])
    # Both pass the figure readings (fig2.9.yE_final: 5 +- 0.05 m, fig2.9.eta_final: 0 +- 0.1).
    for y, eta in ((y_a, eta_a), (y_m, eta_m)):
        assert abs(y - 5.0) <= 0.05
        assert abs(eta) <= 0.1
    # And differ by the force hold's error at t = 3 s: e(h) ~ 2 (x_h - x_{h/2}).
    x_h2 = mj[h / 2][0].x[-1]
    y_h2, eta_h2 = plant.lateral_state(x_h2)
    slack = 1.0 + h * FASTEST_RATE
    assert abs(y_m - y_a) <= slack * 2.0 * abs(y_m - y_h2)
    assert abs(eta_m - eta_a) <= slack * 2.0 * abs(eta_m - eta_h2)
