"""The quadrotor twin (§5.2.4): the MJCF model, its adapter, the rigid-body model it must equal,
the terms the reduced model 5.20 drops, and the closed loop on both backends.

Oracles: Table 5.3 (parameters), scipy's rotations and finite differences (attitude maps), the
Newton-Euler model of ``osmc.systems.quadrotor_rigid_body`` (derivative level, step level and
closed loop), closed forms of each dropped term, and bounds derived from the measured size of
the dropped terms along the trajectory (trajectory level).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from osmc.published import ch5_quadrotor as ch5
from osmc.rollout import RolloutError, Status
from osmc.simulate import simulate
from osmc.systems.quadrotor import Quadrotor, QuadrotorParameters, inputs_to_rotor_forces
from osmc.systems.quadrotor_rigid_body import (
    DROPPED_TERMS,
    QuadrotorRigidBody,
    ReducedPlusDroppedTerms,
    body_rates_to_euler_rates,
    dropped_terms,
    dropped_terms_along,
    euler_from_quaternion,
    euler_rate_matrix,
    limit_rotor_forces,
    quaternion_from_euler,
    rigid_body_accelerations,
    rotation_matrix_from_quaternion,
)
from sim.adapters.quadrotor import DRAG_ACTUATORS, ROTORS, QuadrotorAdapter
from sim.models import load_model, model_path
from sim.runner import prepare, run
from sim.scenarios.quadrotor import SCENARIOS

SEED = 20070602
TABLE_5_3 = QuadrotorParameters()  # Table 5.3 with the project's C = 1 m
H = 1e-3  # s: the model's timestep and the scenario's control period
M_SWITCH = 5.0  # rad/s^2: M of the cascade law and M_phi of the yaw law (Table 5.4)
COMPARE_DURATION = 20.0  # s: the transient and the settling (Figs 5.6-5.9 run to 50 s)
SCENARIO = {sc.name: sc for sc in SCENARIOS}


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {
        name: int(data.warning[int(value)].number)
        for name, value in mujoco.mjtWarning.__members__.items()
        if name != "mjNWARNING" and int(data.warning[int(value)].number)
    }


def _random_state(rng: np.random.Generator) -> np.ndarray:
    x = rng.uniform(-2.0, 2.0, 12)
    x[3] = rng.uniform(-1.4, 1.4)  # theta inside (-pi/2, pi/2)
    x[4:6] = rng.uniform(-3.1, 3.1, 2)  # psi, phi inside (-pi, pi)
    x[9:12] = rng.uniform(-3.0, 3.0, 3)
    return x


def _random_inputs(rng: np.random.Generator) -> np.ndarray:
    return np.array([9.8, 0.0, 0.0, 0.0]) + rng.uniform(-1.0, 1.0, 4) * (8.0, 10.0, 10.0, 5.0)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return load_model("quadrotor")


@pytest.fixture(scope="module")
def adapter(model) -> QuadrotorAdapter:
    return QuadrotorAdapter(model)


# ------------------------------------------------------------------------- the model
@pytest.mark.parametrize("scene", [False, True])
def test_model_steps_one_second_under_random_ctrl_without_warnings(scene):
    m = load_model("quadrotor", scene=scene)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert m.opt.timestep == pytest.approx(H, rel=0, abs=0)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(SEED)
    rotors = [m.actuator(name).id for name in ROTORS]
    drags = [m.actuator(name).id for name in DRAG_ACTUATORS]
    lo, hi = m.actuator_ctrlrange[rotors, 0], m.actuator_ctrlrange[rotors, 1]
    for _ in range(round(1.0 / m.opt.timestep)):
        d.ctrl[rotors] = rng.uniform(lo, hi)
        d.ctrl[drags] = rng.normal(0.0, 100.0, len(drags))  # zero gain: must do nothing
        mujoco.mj_step(m, d)
    assert _warnings(d) == {}
    assert d.time == pytest.approx(1.0)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert np.linalg.norm(d.qpos[3:7]) == pytest.approx(1.0, abs=1e-12)


def test_scene_has_named_cameras_and_offscreen_buffer():
    m = load_model("quadrotor", scene=True)
    assert m.ncam >= 2 and all(m.camera(i).name for i in range(m.ncam))
    assert m.vis.quality.offsamples == 0
    assert "scene.xml" in str(model_path("quadrotor", scene=True))


def test_hover_keyframe_is_an_equilibrium(model):
    # m g / 4 = 4.9 N per rotor holds the body still: qacc = 0 to rounding.
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key("hover").id)
    mujoco.mj_forward(model, d)
    np.testing.assert_allclose(d.ctrl[:4], TABLE_5_3.mass * TABLE_5_3.gravity / 4.0)
    assert np.max(np.abs(d.qacc)) < 1e-14


def test_parameters_read_from_the_model_equal_table_5_3(model):
    p = QuadrotorAdapter.reduced_plant(model).params
    for name in (
        "mass",
        "inertia_pitch",
        "inertia_roll",
        "inertia_yaw",
        "arm_length",
        "drag_x",
        "drag_y",
        "drag_z",
        "drag_pitch",
        "drag_roll",
        "drag_yaw",
        "gravity",
        "moment_factor",
    ):
        assert getattr(p, name) == pytest.approx(getattr(TABLE_5_3, name), rel=1e-12), name
    assert (p.mass, p.inertia_pitch, p.inertia_yaw, p.arm_length) == (2.0, 1.25, 2.5, 0.2)
    assert p.gravity == 9.8 and p.moment_factor == 1.0


@pytest.mark.parametrize(
    "old, new, message",
    [
        ('name="rotor2" pos="0.2 0.2 0"', 'name="rotor2" pos="-0.2 0.2 0"', "is not at"),
        ('site="rotor2" gear="0 0 1 0 0 -1"', 'site="rotor2" gear="0 0 1 0 0 1"', "sign"),
        ('site="rotor3" gear="0 0 1 0 0 1"', 'site="rotor3" gear="0 0 1 0 0 2"', "differ"),
        ('<inertial pos="0 0 0"', '<inertial pos="0.01 0 0"', "COM"),
        ('name="drag_yaw" class="drag"', 'name="drag_yaw" class="drag" gainprm="1"', "passive"),
        ('gear="0 0 0 0 0 1" biasprm', 'gear="0 0 0 0 1 1" biasprm', "gear e_6"),
        (
            '<freejoint name="root"/>',
            '<joint name="root" type="free" damping="0.1"/>',
            "zero damping",
        ),
    ],
)
def test_reduced_plant_refuses_a_model_that_is_not_the_described_rigid_body(old, new, message):
    text = model_path("quadrotor").read_text()
    assert old in text
    m = mujoco.MjModel.from_xml_string(text.replace(old, new))
    with pytest.raises(ValueError, match=message):
        QuadrotorAdapter.reduced_plant(m)


def test_rotor_actuators_produce_the_moments_of_eq_5_21(model, adapter):
    # At rest and level (no drag, no gyroscopic term): MuJoCo's actuator generalised force
    # is the rotor wrench; u of 5.21 comes back through the inverse mixer.
    rng = np.random.default_rng(SEED)
    d = mujoco.MjData(model)
    p, l_arm, C = TABLE_5_3, TABLE_5_3.arm_length, TABLE_5_3.moment_factor
    for _ in range(10):
        u = _random_inputs(rng)
        adapter.set_state(d, np.zeros(12))
        adapter.apply(d, u, np.zeros(6))
        mujoco.mj_forward(model, d)
        F = d.ctrl[:4].copy()
        np.testing.assert_allclose(F, inputs_to_rotor_forces(u, p), rtol=1e-14, atol=1e-13)
        F1, F2, F3, F4 = F
        expected = [
            0.0,
            0.0,
            F.sum(),
            l_arm * (-F1 + F2 + F3 - F4),
            l_arm * (-F1 - F2 + F3 + F4),
            C * (F1 - F2 + F3 - F4),
        ]
        np.testing.assert_allclose(d.qfrc_actuator, expected, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(
            [
                F.sum() / p.mass,
                expected[4] / p.inertia_pitch,
                expected[3] / p.inertia_roll,
                expected[5] / p.inertia_yaw,
            ],
            u,
            rtol=1e-13,
            atol=1e-12,
        )


def test_disturbances_enter_as_generalised_forces(model, adapter):
    d = mujoco.MjData(model)
    dist = np.array([0.1, -0.2, 0.3, 0.4, -0.5, 0.6])
    adapter.apply(d, [0.0, 0.0, 0.0, 0.0], dist)
    p = TABLE_5_3
    np.testing.assert_allclose(
        d.qfrc_applied,
        [
            p.mass * 0.1,
            p.mass * -0.2,
            p.mass * 0.3,
            p.inertia_roll * -0.5,  # body x: roll psi
            p.inertia_pitch * 0.4,  # body y: pitch theta
            p.inertia_yaw * 0.6,
        ],
        rtol=1e-15,
    )


# ------------------------------------------------------------------------- adapter maps
def test_euler_quaternion_maps_are_scipys_intrinsic_zyx():
    rng = np.random.default_rng(SEED)
    for _ in range(200):
        phi, psi = rng.uniform(-math.pi, math.pi, 2)
        theta = rng.uniform(-1.5, 1.5)
        q = quaternion_from_euler(phi, theta, psi)
        R = Rotation.from_euler("ZYX", [phi, theta, psi]).as_matrix()
        np.testing.assert_allclose(rotation_matrix_from_quaternion(q), R, atol=1e-14)
        np.testing.assert_allclose(euler_from_quaternion(q), (theta, psi, phi), atol=1e-12)
        # -q is the same rotation.
        np.testing.assert_allclose(
            euler_from_quaternion([-v for v in q]), (theta, psi, phi), atol=1e-12
        )


def test_body_rates_are_the_derivative_of_the_rotation():
    # w = vee(R' R_dot), R_dot by central differences along the Euler rates.
    rng = np.random.default_rng(SEED)
    eps = 1e-6
    for _ in range(50):
        theta, psi, phi = rng.uniform(-1.4, 1.4), *rng.uniform(-3.0, 3.0, 2)
        rates = rng.uniform(-2.0, 2.0, 3)  # theta', psi', phi'

        def R(s, theta=theta, psi=psi, phi=phi, rates=rates):
            q = quaternion_from_euler(phi + s * rates[2], theta + s * rates[0], psi + s * rates[1])
            return rotation_matrix_from_quaternion(q)

        S = R(0.0).T @ (R(eps) - R(-eps)) / (2 * eps)
        omega = np.array([S[2, 1], S[0, 2], S[1, 0]])
        np.testing.assert_allclose(euler_rate_matrix(theta, psi) @ rates, omega, atol=1e-8)
        np.testing.assert_allclose(
            body_rates_to_euler_rates(theta, psi, *omega), rates, rtol=1e-7, atol=1e-7
        )


def test_adapter_round_trip(model, adapter):
    rng = np.random.default_rng(SEED)
    d = mujoco.MjData(model)
    for _ in range(200):
        x = _random_state(rng)
        adapter.set_state(d, x)
        np.testing.assert_allclose(adapter.state(d), x, rtol=1e-12, atol=1e-12)
        # Conventions: world-frame linear velocity, body-frame angular velocity.
        mujoco.mj_forward(model, d)
        R = d.xmat[model.body("quadrotor").id].reshape(3, 3)
        np.testing.assert_allclose(
            R, Rotation.from_euler("ZYX", [x[5], x[3], x[4]]).as_matrix(), atol=1e-14
        )
        np.testing.assert_allclose(d.qvel[:3], x[6:9], rtol=0, atol=0)
        np.testing.assert_allclose(d.sensor("velocity").data, x[6:9], atol=1e-12)
        np.testing.assert_allclose(d.sensor("body_rate").data, d.qvel[3:6], atol=1e-12)
    with pytest.raises(ValueError, match="pi/2"):
        adapter.set_state(d, [0.0, 0.0, 0.0, 1.6, *[0.0] * 8])


def test_state_from_is_the_euler_maps_bit_for_bit(adapter):
    # state_from inlines euler_from_quaternion and body_rates_to_euler_rates (the hot path):
    # the same floats, for lists (the backend's rows) and numpy arrays alike, un-normalised
    # quaternions and the chart's edge included.
    rng = np.random.default_rng(SEED + 1)
    quats = [rng.normal(size=4) for _ in range(300)]
    quats += [np.array([1.0, 0.0, 0.0, 0.0]), np.array([0.5, 0.5, 0.5, -0.5])]
    for quat in quats:
        qpos = np.concatenate([rng.normal(size=3), quat])
        qvel = rng.normal(size=6)
        theta, psi, phi = euler_from_quaternion(qpos[3:].tolist())
        rates = body_rates_to_euler_rates(theta, psi, *qvel[3:].tolist())
        expected = [*qpos[:3].tolist(), theta, psi, phi, *qvel[:3].tolist(), *rates]
        for got in (
            adapter.state_from(qpos.tolist(), qvel.tolist()),
            adapter.state_from(qpos, qvel),
        ):
            assert all(type(v) is float for v in got)
            assert [v.hex() for v in got] == [v.hex() for v in expected]


# ------------------------------------------------------------------------- derivative level
def test_mujoco_qacc_matches_the_rigid_body_model(model, adapter):
    # Newton-Euler with w x I w, thrust along body z, the rotor moments, drag on world
    # velocity and body rates, the disturbances as forces: to 1e-9 relative at 100 states.
    rng = np.random.default_rng(SEED)
    d = mujoco.MjData(model)
    p = TABLE_5_3
    worst = 0.0
    for _ in range(100):
        x, u, dist = _random_state(rng), _random_inputs(rng), rng.uniform(-1.0, 1.0, 6)
        adapter.set_state(d, x)
        adapter.apply(d, u, dist)
        mujoco.mj_forward(model, d)
        a, w_dot = rigid_body_accelerations(
            p,
            d.qpos[3:7],
            d.qvel[:3],
            d.qvel[3:6],
            d.ctrl[:4],
            force_disturbance=p.mass * dist[:3],
            torque_disturbance=(
                p.inertia_roll * dist[4],
                p.inertia_pitch * dist[3],
                p.inertia_yaw * dist[5],
            ),
        )
        ref = np.concatenate([a, w_dot])
        worst = max(worst, float(np.max(np.abs(d.qacc - ref)) / np.max(np.abs(ref))))
    assert worst < 1e-9


def _euler_accelerations_from_qacc(x, qacc):
    """e'' = W^-1 (w' - W' e'), W' by central differences (independent of the model's W')."""
    theta, psi, e_dot = x[3], x[4], x[9:12]
    eps = 1e-6
    W_dot = (
        euler_rate_matrix(theta + eps * e_dot[0], psi + eps * e_dot[1])
        - euler_rate_matrix(theta - eps * e_dot[0], psi - eps * e_dot[1])
    ) / (2 * eps)
    return np.linalg.solve(euler_rate_matrix(theta, psi), qacc[3:6] - W_dot @ e_dot)


def test_rigid_body_plant_in_euler_coordinates_is_mujocos_qacc(model, adapter):
    rng = np.random.default_rng(SEED + 1)
    d = mujoco.MjData(model)
    plant = QuadrotorRigidBody(TABLE_5_3)
    for _ in range(100):
        x, u, dist = _random_state(rng), _random_inputs(rng), rng.uniform(-1.0, 1.0, 6)
        adapter.set_state(d, x)
        adapter.apply(d, u, dist)
        mujoco.mj_forward(model, d)
        f = plant.f(0.0, x, u, dist)
        np.testing.assert_allclose(f[:6], x[6:12], rtol=0, atol=0)
        np.testing.assert_allclose(f[6:9], d.qacc[:3], rtol=1e-12, atol=1e-12)
        scale = max(1.0, float(np.max(np.abs(f[9:12]))))
        np.testing.assert_allclose(
            f[9:12], _euler_accelerations_from_qacc(x, d.qacc), atol=1e-7 * scale
        )


def test_one_mujoco_step_is_one_rk4_step_of_the_rigid_body_model(model, adapter):
    # Both are 4th-order one-step maps of the same ODE (MuJoCo's on the quaternion, this one
    # on Euler angles): they differ by O(h^5 |x^(5)|), about 1e-15 * (3 rad/s)^5 < 1e-12 for
    # the rates sampled here.
    rng = np.random.default_rng(SEED + 2)
    d = mujoco.MjData(model)
    plant = QuadrotorRigidBody(TABLE_5_3)
    z = np.zeros(6)
    worst = 0.0
    for _ in range(100):
        x, u = _random_state(rng), _random_inputs(rng)
        x[3] = rng.uniform(-1.0, 1.0)
        adapter.set_state(d, x)
        adapter.apply(d, u, z)
        mujoco.mj_step(model, d)
        k1 = plant.f(0, x, u, z)
        k2 = plant.f(0, x + H / 2 * k1, u, z)
        k3 = plant.f(0, x + H / 2 * k2, u, z)
        k4 = plant.f(0, x + H * k3, u, z)
        x_next = x + H / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        got = np.array(adapter.state(d))
        got[5] = x_next[5] + math.remainder(got[5] - x_next[5], 2 * math.pi)  # yaw branch
        got[4] = x_next[4] + math.remainder(got[4] - x_next[4], 2 * math.pi)
        worst = max(worst, float(np.max(np.abs(got - x_next))))
    assert worst < 1e-11


# ------------------------------------------------------------------------- dropped terms
def test_dropped_terms_sum_to_rigid_body_minus_reduced_model():
    rng = np.random.default_rng(SEED)
    rigid, reduced = QuadrotorRigidBody(TABLE_5_3), Quadrotor(TABLE_5_3)
    for _ in range(100):
        x, u, dist = _random_state(rng), _random_inputs(rng), rng.uniform(-1.0, 1.0, 6)
        terms = dropped_terms(TABLE_5_3, x, u, dist)
        diff = rigid.f(0.0, x, u, dist) - reduced.f(0.0, x, u, dist)
        np.testing.assert_allclose(diff[:9], 0.0, atol=1e-13)  # translation: nothing dropped
        np.testing.assert_allclose(sum(terms.values()), diff, atol=1e-11)
        both = ReducedPlusDroppedTerms(TABLE_5_3).f(0.0, x, u, dist)
        np.testing.assert_allclose(both, rigid.f(0.0, x, u, dist), atol=1e-11)


def test_mujocos_acceleration_minus_the_reduced_model_is_the_sum_of_the_terms(model, adapter):
    # The measured difference at the same state: MuJoCo's qacc (as Euler accelerations)
    # minus 5.20, against the closed forms of the four terms.
    rng = np.random.default_rng(SEED + 3)
    d = mujoco.MjData(model)
    reduced = Quadrotor(TABLE_5_3)
    for _ in range(100):
        x, u = _random_state(rng), _random_inputs(rng)
        adapter.set_state(d, x)
        adapter.apply(d, u, np.zeros(6))
        mujoco.mj_forward(model, d)
        measured = _euler_accelerations_from_qacc(x, d.qacc) - reduced.f(0.0, x, u, np.zeros(6))[9:]
        split = sum(dropped_terms(TABLE_5_3, x, u).values())[9:]
        scale = max(1.0, float(np.max(np.abs(measured))))
        np.testing.assert_allclose(measured, split, atol=1e-7 * scale)


def test_each_dropped_term_against_its_closed_form():
    rng = np.random.default_rng(SEED)
    p = TABLE_5_3
    Ixx, Iyy, Izz = p.inertia_roll, p.inertia_pitch, p.inertia_yaw
    Dx, Dy, Dz = p.arm_length * p.drag_roll, p.arm_length * p.drag_pitch, p.drag_yaw
    P_T = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # (th, ps, ph) -> xyz
    for _ in range(100):
        x, u = _random_state(rng), _random_inputs(rng)
        theta, psi, e_dot = x[3], x[4], x[9:12]
        W = euler_rate_matrix(theta, psi)
        wp, wq, wr = W @ e_dot
        t = {k: v[9:] for k, v in dropped_terms(p, x, u).items()}
        # Gyroscopic: -I^-1 (w x I w) in body axes, written out component by component.
        gyro_body = [(Iyy - Izz) * wq * wr / Ixx, (Izz - Ixx) * wr * wp / Iyy, 0.0]
        np.testing.assert_allclose(W @ t["gyroscopic"], gyro_body, atol=1e-12)
        # Input mapping: the commanded body accelerations P' u are w', not e''.
        np.testing.assert_allclose(W @ (u[1:] + t["input_mapping"]), P_T @ u[1:], atol=1e-12)
        # Euler kinematics: -W^-1 W' e' with W' by central differences.
        eps = 1e-6
        W_dot = (
            euler_rate_matrix(theta + eps * e_dot[0], psi + eps * e_dot[1])
            - euler_rate_matrix(theta - eps * e_dot[0], psi - eps * e_dot[1])
        ) / (2 * eps)
        np.testing.assert_allclose(W @ t["euler_kinematics"], -W_dot @ e_dot, atol=1e-7)
        # Drag placement: body-rate drag -D w / I minus the reduced model's Euler-rate drag.
        reduced_drag = -np.array(
            [Dy * e_dot[0] / Iyy, Dx * e_dot[1] / Ixx, Dz * e_dot[2] / Izz]
        )  # -(l K4 theta'/I1, l K5 psi'/I2, K6 phi'/I3)
        body_drag = -np.array([Dx * wp / Ixx, Dy * wq / Iyy, Dz * wr / Izz])
        np.testing.assert_allclose(W @ (t["drag_placement"] + reduced_drag), body_drag, atol=1e-14)


@pytest.mark.parametrize(
    "state",
    [
        np.zeros(12),  # at rest, level
        np.array([1.0, 2.0, 3.0, 0.0, 0.0, 0.7, 0.5, -0.4, 0.3, 0.0, 0.0, 1.3]),  # level, yawing
    ],
)
def test_dropped_terms_vanish_where_the_reduced_model_is_exact(state):
    # Level (theta = psi = 0) with at most a yaw rate: W = P', W' e' = 0, w x I w = 0.
    terms = dropped_terms(TABLE_5_3, state, [9.8, 1.0, -2.0, 0.5])
    for name in DROPPED_TERMS:
        np.testing.assert_allclose(terms[name], 0.0, atol=1e-15, err_msg=name)


def test_gyroscopic_term_vanishes_for_a_spherical_body():
    rng = np.random.default_rng(SEED)
    sphere = QuadrotorParameters(inertia_pitch=2.5, inertia_roll=2.5, inertia_yaw=2.5)
    for _ in range(20):
        terms = dropped_terms(sphere, _random_state(rng), _random_inputs(rng))
        np.testing.assert_allclose(terms["gyroscopic"], 0.0, atol=1e-13)  # rounding of w x I w


# ------------------------------------------------------------------------- closed loop
@pytest.fixture(scope="module")
def published_runs():
    """The published scenario for COMPARE_DURATION on MuJoCo, the reduced model and the
    rigid-body model (the same controller object type, fresh per run)."""
    prepared = prepare(SCENARIO["quadrotor/published"])
    params = prepared.case.plant.params
    mj = run(prepared, "mujoco", duration=COMPARE_DURATION)
    reduced = run(prepared, "analytic", duration=COMPARE_DURATION)
    rigid = simulate(
        QuadrotorRigidBody(params),
        prepared.case.make_controller(),
        prepared.case.x0,
        duration=COMPARE_DURATION,
        control_dt=prepared.case.control_dt,
        method="rk4",
    )
    terms = dropped_terms_along(params, mj.x[:-1], mj.u)
    return {"mujoco": mj, "reduced": reduced, "rigid": rigid, "terms": terms, "params": params}


def _report(title, rows):
    print(f"\n{title}")
    for name, values in rows.items():
        print(f"  {name:18s} " + " ".join(f"{v:10.3g}" for v in values))


def test_published_scenario_builds_from_the_model_and_runs_50_s_at_1_ms():
    for sc in SCENARIOS:
        prepared = prepare(sc)
        assert prepared.case.duration == ch5.DURATION == 50.0
        assert prepared.case.control_dt == H == prepared.model.opt.timestep
        assert prepared.case.x0 == ch5.X0
        assert prepared.case.plant.params == QuadrotorAdapter.reduced_plant(prepared.nominal).params


def test_mujoco_closed_loop_is_the_rigid_body_model(published_runs):
    # The step maps agree to rounding (test above), so the closed loops can differ only by
    # rounding amplified by the loop. A single sample where the sampled sign laws disagree
    # would move a rate by 2 M h = 1e-2 rad/s and an angle by about 2 M h^2 = 1e-5 rad: the
    # bounds assert that no such sample occurs in 20 s.
    mj, rigid = published_runs["mujoco"], published_runs["rigid"]
    diff = np.max(np.abs(mj.x - rigid.x), axis=0)
    _report("MuJoCo - rigid-body model, max |diff|", {"state": diff})
    flip_rate, flip_angle = 2 * M_SWITCH * H, 2 * M_SWITCH * H**2
    assert np.all(diff[9:12] < flip_rate / 100)
    assert np.all(diff[3:6] < flip_angle / 100)
    assert np.all(diff[0:3] < flip_angle / 100)
    assert np.max(np.abs(mj.u - rigid.u)) < 1e-6  # the same control sequence
    # Every commanded force stays inside the ctrlrange (+-100 N): MuJoCo never clamps.
    forces = np.column_stack([mj.signal(f"F{i}") for i in range(1, 5)])
    assert np.max(np.abs(forces)) < 100.0
    np.testing.assert_allclose(mj.channels["ctrl_applied"][:, :4], forces, atol=1e-9)


def _double_integral(signal: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(int_0^t |s|, int_0^t int_0^tau |s|) at the sample times, s held per period."""
    first = np.concatenate([[0.0], np.cumsum(np.abs(signal)) * h])
    second = np.concatenate([[0.0], np.cumsum(first[:-1]) * h + 0.5 * np.abs(signal) * h**2])
    return first, second


def test_mujoco_vs_reduced_differences_are_bounded_by_the_dropped_terms(published_runs):
    """The reduced model and the rigid body differ only by the dropped terms delta (the
    translational rows are the same, tested above), which are matched: they enter the
    (theta, psi, phi) rows that u2, u3, u4 drive.

    Reaching phase (t <= t_r, before every sliding variable s1, s2, s_phi first enters the
    band |s| <= 2 M h of the sampled sign laws): both runs apply the same -M sgn(s), so the
    angles separate by at most the open-loop accumulation of delta, int int |delta|, and the
    rates by int |delta|. Sliding phase: on s = 0 the motion is invariant to matched terms
    (the equivalent control absorbs delta); the differences only decay, plus one chattering
    jump 2 M h per rate. Hence, over the whole run,
        max |d angle_i| <= int_0^t_r int |delta_i|,   max |d rate_i| <= int_0^t_r |delta_i| + 2 M h.
    Positions: x'' = u1 (R e3)_x - K1 x'/m in both models, so the position difference is at most
    the double integral of |d(u1 R e3)| <= u1 sum_i |d angle_i| + |d u1| over the run (R e3 is
    1-Lipschitz in each Euler angle; drag only shrinks it).
    """
    mj, red, terms = published_runs["mujoco"], published_runs["reduced"], published_runs["terms"]
    delta = sum(terms.values())  # (n, 3): theta, psi, phi rows
    tc = mj.t_control
    band = 2 * M_SWITCH * H
    reach = []
    for name in ("s1", "s2", "s_phi"):
        inside = np.abs(mj.signal(name)) <= band
        assert inside.any(), name
        reach.append(float(tc[np.argmax(inside)]))
    t_r = max(reach)
    k_r = round(t_r / H)
    diff = mj.x - red.x
    angle_bound, rate_bound = [], []
    for j in range(3):
        first, second = _double_integral(delta[:k_r, j], H)
        angle_bound.append(second[-1])
        rate_bound.append(first[-1] + band)
    angle_diff = np.max(np.abs(diff[:, 3:6]), axis=0)
    rate_diff = np.max(np.abs(diff[:, 9:12]), axis=0)
    # Positions from the exact translational identity.
    u1_mj, u1_red = mj.signal("u1"), red.signal("u1")
    # |d angle| over each period is bounded by its larger end value (the runs are smooth on a
    # period); 1e-11 m covers the rounding of positions of order 1 m over 2e4 steps.
    angle_gap = np.maximum(np.abs(diff[:-1, 3:6]), np.abs(diff[1:, 3:6])).sum(axis=1)
    thrust_gap = np.max(u1_mj) * angle_gap + np.abs(u1_mj - u1_red)
    position_bound = _double_integral(thrust_gap, H)[1] + 1e-11
    position_diff = np.abs(diff[:, 0:3])
    _report(
        f"MuJoCo - reduced (t_r = {t_r:.3f} s; reaching {reach})",
        {
            "max |d angle|": angle_diff,
            "bound": angle_bound,
            "max |d rate|": rate_diff,
            "bound ": rate_bound,
            "max |d pos|": np.max(position_diff, axis=0),
            "bound  ": [position_bound[-1]] * 3,
            "|d x(T)|": np.abs(diff[-1]),
        },
    )
    assert 0.1 < t_r < 2.0  # the reaching phase the published run shows (s1 at 0.73 s)
    assert np.all(angle_diff <= angle_bound)
    assert np.all(rate_diff <= rate_bound)
    assert np.all(position_diff <= position_bound[:, None])
    # The dropped terms are a real effect, not noise: well above the rigid-body/MuJoCo floor.
    assert np.all(angle_diff > 1e-4)


def test_dropped_terms_along_the_trajectory_are_below_the_switching_gains(published_runs):
    # The sliding-mode laws reject matched terms smaller than their switching gains (M = 5
    # rad/s^2 for (theta, psi) and M_phi = 5 rad/s^2 for phi): the measured size explains
    # why MuJoCo flies the published controller like the reduced model.
    terms = published_runs["terms"]
    total = sum(terms.values())
    rows = {f"{k} max": np.max(np.abs(v), axis=0) for k, v in terms.items()}
    rows |= {f"{k} rms": np.sqrt(np.mean(v**2, axis=0)) for k, v in terms.items()}
    rows["total max"] = np.max(np.abs(total), axis=0)
    _report("dropped terms along the MuJoCo run, (theta, psi, phi) rows, rad/s^2", rows)
    assert np.max(np.abs(total)) < M_SWITCH
    # Drag placement is (K/I) times a rate difference: below l K4 / I1 * max rate gap.
    p = published_runs["params"]
    drag_scale = max(p.drag_yaw / p.inertia_yaw, p.arm_length * p.drag_pitch / p.inertia_pitch)
    x = published_runs["mujoco"].x[:-1]
    assert np.max(np.abs(terms["drag_placement"])) <= 2 * drag_scale * np.max(np.abs(x[:, 9:12]))


def test_both_backends_settle_on_the_published_targets(published_runs):
    # The same qualitative outcome: x, y -> 0, z -> z_d = 3 m, phi -> pi/3, level attitude,
    # within the 2 % settling bands of the published module, by 20 s.
    for name in ("mujoco", "reduced"):
        x_end = published_runs[name].x[-1]
        assert abs(x_end[0]) < 0.04 and abs(x_end[1]) < 0.02, name
        assert abs(x_end[2] - 3.0) < 0.06, name
        assert abs(x_end[5] - math.pi / 3) < math.radians(1.2), name
        assert abs(x_end[3]) < 1e-4 and abs(x_end[4]) < 1e-4, name


# ------------------------------------------------------------------------- F >= 0 rotors
U0 = (12.8, -5.3125, 5.15625, 5.1047197551196598)  # u(0) of the published run (l. 6364)


def test_limit_rotor_forces_clips_each_rotor():
    u = U0
    F = inputs_to_rotor_forces(u, TABLE_5_3)
    np.testing.assert_allclose(F, (9.834590472, 19.56697203, 9.346309222, -13.14787172), atol=1e-8)
    assert F[3] < 0.0
    limited = limit_rotor_forces(u, TABLE_5_3)
    np.testing.assert_allclose(
        inputs_to_rotor_forces(limited, TABLE_5_3), np.maximum(F, 0.0), atol=1e-12
    )


def test_nonnegative_thrust_loses_the_vehicle_on_both_backends():
    """With 0 <= F_i <= 100 N the printed law cannot fly: the sign law's switch of u2 by
    2 M = 10 rad/s^2 asks for a differential of I1 2M / (4 l) = 15.6 N per rotor, three times
    the hover thrust m g / 4 = 4.9 N, so the rotors are clipped at 0 from t = 0 (F4(0) =
    -13.1 N) and in 22-65 % of the samples; the clipped forces add thrust (the vehicle
    climbs to about 21 m) and lose the moments. Both models lose the vehicle in the same way:
    the tilt reaches 90 deg (the Euler chart ends; both backends stop with status DOMAIN,
    MuJoCo checking the reduced state every control period) at about 6.5 s, 12 ms apart as
    measured; the bound 0.1 s is a tenth of the final tumble's duration. Both backends
    apply the same clipped forces (the limits come from the ctrlrange, so MuJoCo never
    clamps on top of them)."""
    sc = SCENARIO["quadrotor/nonnegative-thrust"]
    prepared = prepare(sc)
    runs = {}
    for backend in ("analytic", "mujoco"):
        with pytest.raises(RolloutError) as err:
            run(prepared, backend, duration=10.0)
        assert err.value.rollout.status == Status.DOMAIN  # both stop at the Euler chart
        runs[backend] = err.value
    t_reduced, t_mujoco = float(runs["analytic"].t), float(runs["mujoco"].t)
    mj = runs["mujoco"].rollout
    print(f"\nF >= 0: reduced leaves its chart at {t_reduced:.3f} s, MuJoCo at {t_mujoco:.3f} s")
    assert 5.0 < t_reduced < 10.0 and 5.0 < t_mujoco < 10.0
    assert abs(t_reduced - t_mujoco) < 0.1
    assert abs(runs["mujoco"].x[3]) >= math.pi / 2 or abs(runs["mujoco"].x[4]) >= math.pi / 2
    applied = np.column_stack([mj.signal(f"F{i}_applied") for i in range(1, 5)])
    commanded = np.column_stack([mj.signal(f"F{i}") for i in range(1, 5)])
    k = round(t_reduced / H)  # while flying (the commands blow up as the tilt nears 90 deg)
    np.testing.assert_allclose(applied[:k], np.clip(commanded[:k], 0.0, 100.0), atol=1e-9)
    np.testing.assert_allclose(mj.channels["ctrl_applied"][:k, :4], applied[:k], atol=1e-9)
    assert np.mean(applied[:k] <= 1e-9) > 0.2  # clipped at 0 in a large share of samples
    # At t = 0 the commanded forces are fig5.8.F_t0 (F4 < 0); the applied ones are clipped.
    np.testing.assert_allclose(commanded[0], inputs_to_rotor_forces(U0, TABLE_5_3), atol=1e-9)
    np.testing.assert_allclose(applied[0], np.maximum(commanded[0], 0.0), atol=1e-9)
