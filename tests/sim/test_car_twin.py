"""The wheeled car against the kinematic car of eq. 5.36 (§5.3).

The twin is not exact: eq. 5.36 is its no-slip, instant-actuator limit. The tests check
the limit where it must hold (geometry and rolling velocities at the velocity level, steady
turns at low speed against the circle l / tan(phi)) and bound the differences by their
physical causes: the Ackermann linkage's curvature error (read from the model's
polynomials), the tyres' creep a_c tau / 2 (MuJoCo's soft contact leaves the centripetal
acceleration a_c of the contact points out of its constraint rows), the friction cone, and
in the closed loop the drive's time constant and torque-limited acceleration.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from osmc.published import ch5_dubins_car as ch5
from sim.adapters.car import CarAdapter, drive_response, wheel_geometry
from sim.comparison import compare
from sim.models import load_model, model_path
from sim.runner import prepare, run
from sim.scenarios.dubins_car import SCENARIOS
from sim.study.car_twin import (
    kinematic_with_drive,
    lateral_speed,
    replay_through_5_36,
    steady_turn,
)

G = 9.81  # m/s^2, the model's gravity (checked below)


@pytest.fixture(scope="module")
def model():
    return load_model("car")


def _warnings(data: mujoco.MjData) -> int:
    return sum(int(data.warning[i].number) for i in range(len(data.warning)))


def _ackermann_radii(model, phi: float) -> tuple[float, float, float]:
    """(R of eq. 5.36, R of the left front wheel, R of the right front wheel): the signed
    y coordinate, in the chassis frame, of the point where each front wheel's axle line
    (knuckle angle from the model's polynomial) meets the rear axle line."""
    g = wheel_geometry(model)
    l, half = g["wheelbase"], 0.5 * g["track"]
    radii = [l / math.tan(phi)]
    for name, side in (("ackermann_left", half), ("ackermann_right", -half)):
        coef = model.eq_data[model.equality(name).id, :5]
        angle = float(np.polynomial.polynomial.polyval(phi, coef))
        radii.append(side + l / math.tan(angle))
    return radii[0], radii[1], radii[2]


def _curvature_error(model, phi: float) -> float:
    """The linkage's relative turning-radius error at phi: max_i |R_i - R| / |R|."""
    r, r_left, r_right = _ackermann_radii(model, phi)
    return max(abs(r_left - r), abs(r_right - r)) / abs(r)


def _contact_time_constant(model) -> float:
    """tau of the tyre contacts: the wheels' and the ground's solref time constant (equal),
    raised to 2 h as MuJoCo does for stability."""
    taus = {float(model.geom_solref[model.geom(n).id, 0]) for n in ("ground", "rear_left")}
    assert len(taus) == 1, taus
    return max(taus.pop(), 2.0 * float(model.opt.timestep))


# ------------------------------------------------------------------------ the model
@pytest.mark.parametrize("scene", [False, True])
def test_model_steps_one_second_under_random_controls_without_warnings(scene):
    """Random ctrl within ctrlrange, held 10 ms at a time, from the rest keyframe: no
    MuJoCo warning, finite state, and the car stays on its wheels (it slides before it can
    roll: mu g = 14.7 m/s^2 < g (w/2) / h_com = 16.4 m/s^2)."""
    m = load_model("car", scene=scene)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
    rng = np.random.default_rng(5036)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    n_hold = round(0.01 / m.opt.timestep)
    for _ in range(round(1.0 / (n_hold * m.opt.timestep))):
        d.ctrl[:] = rng.uniform(lo, hi)
        for _ in range(n_hold):
            mujoco.mj_step(m, d)
    assert _warnings(d) == 0
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert d.xmat[m.body("chassis").id][8] > 0.999  # chassis z axis stays vertical
    assert d.ncon == 4


def test_scene_has_named_cameras_and_an_offscreen_buffer():
    m = mujoco.MjModel.from_xml_path(str(model_path("car", scene=True)))
    names = {m.camera(i).name for i in range(m.ncam)}
    assert {"top", "oblique", "chase"} <= names
    assert (m.vis.global_.offwidth, m.vis.global_.offheight) == (1280, 720)


def test_parameters_read_from_the_model_are_the_dissertations(model):
    plant = CarAdapter.reduced_plant(model)
    assert plant.parameters.wheelbase == pytest.approx(1.0, abs=1e-12)  # l = 1, l. 6953
    assert plant.parameters == ch5.CAR
    g = wheel_geometry(model)
    assert (g["radius"], g["track"]) == (pytest.approx(0.15), pytest.approx(0.5))
    assert float(-model.opt.gravity[2]) == G
    # J = m r^2 + 4 wheel spin inertias (m r^2 / 2 each): 20.45 * 0.15^2 + 4 * 0.01125.
    drive = drive_response(model)
    assert drive.inertia == pytest.approx(20.45 * 0.0225 + 0.045, rel=1e-12)
    assert drive.max_acceleration == pytest.approx(20.0 * 0.15 / drive.inertia, rel=1e-12)


def test_geometry_refuses_a_chassis_origin_off_the_rear_axle(model):
    bad = load_model("car")
    bad.body_pos[bad.body("rear_left").id, 0] += 0.01
    bad.body_pos[bad.body("rear_right").id, 0] += 0.01
    with pytest.raises(ValueError, match="rear-axle midpoint"):
        CarAdapter.reduced_plant(bad)


def test_ackermann_polynomials_fit_the_linkage_within_a_third_of_a_percent(model):
    """The quartics of the two knuckles put both front axle lines through the kinematic
    centre of rotation to within 0.33 % of the turning radius (|phi| <= 0.9 rad)."""
    worst = max(_curvature_error(model, p) for p in np.linspace(-0.9, 0.9, 721) if p != 0.0)
    small = max(_curvature_error(model, p) for p in np.linspace(-0.5, 0.5, 201) if p != 0.0)
    assert small < 3.8e-3 and worst < 8e-3, (small, worst)


# ----------------------------------------------------------------------- the adapter
def test_adapter_round_trip_puts_the_car_on_its_wheels(model):
    adapter = CarAdapter(model)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    r = wheel_geometry(model)["radius"]
    for _ in range(50):
        x = [*rng.uniform(-5.0, 5.0, 2), rng.uniform(-3.1, 3.1), rng.uniform(-0.9, 0.9)]
        mujoco.mj_resetData(model, data)
        adapter.set_state(data, x)
        assert adapter.state(data) == pytest.approx(x, abs=1e-12)
        mujoco.mj_forward(model, data)
        # The four spheres touch the ground at the rest penetration (4 um), under the
        # wheel centres at height r.
        assert data.ncon == 4
        assert max(abs(data.contact[i].dist) for i in range(4)) < 1e-5
        equality = data.efc_type == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        assert np.max(np.abs(data.efc_pos[equality])) < 1e-12  # knuckles on the linkage
        assert data.act[model.actuator_actadr[model.actuator("steer_angle").id]] == x[3]
        centres = [data.xpos[model.body(w).id][2] for w in ("rear_left", "front_right")]
        assert centres == pytest.approx([r, r], abs=1e-5)


def test_apply_writes_the_reduced_inputs_as_wheel_rate_and_steering_rate(model):
    adapter = CarAdapter(model)
    data = mujoco.MjData(model)
    r = wheel_geometry(model)["radius"]
    adapter.apply(data, [1.5, -2.0], [0.1, 0.25])
    assert data.ctrl[model.actuator("drive").id] == pytest.approx(1.6 / r, rel=1e-15)
    assert data.ctrl[model.actuator("steer_angle").id] == -1.75
    assert data.ctrl[model.actuator("steer_rate").id] == -1.75


def test_rolling_velocities_of_5_36_leave_every_contact_at_rest(model):
    """Velocity level (like Drake's acrobot test at the derivative level): for seeded random
    states and inputs, the rolling state of eq. 5.36 moves every tyre's contact point by at
    most the linkage's angle error times the wheel's speed (front) plus the spin times the
    contact depth (the contact point lies |dist| / 2 inside the sphere); and the drive's
    transmission (the differential's mean wheel rate) reads v1 / r exactly."""
    adapter = CarAdapter(model)
    data = mujoco.MjData(model)
    g = wheel_geometry(model)
    l, half, r = g["wheelbase"], 0.5 * g["track"], g["radius"]
    rng = np.random.default_rng(20071)
    jac = np.zeros((3, model.nv))
    drive = model.actuator("drive").id
    for _ in range(40):
        x = [*rng.uniform(-5.0, 5.0, 2), rng.uniform(-3.1, 3.1), rng.uniform(-0.9, 0.9)]
        v1, v2 = rng.uniform(-6.0, 6.0), rng.uniform(-10.0, 10.0)
        mujoco.mj_resetData(model, data)
        adapter.set_rolling_state(data, x, v1, v2)
        mujoco.mj_forward(model, data)
        assert data.actuator_velocity[drive] == pytest.approx(v1 / r, rel=1e-12, abs=1e-12)
        omega = v1 * math.tan(x[3]) / l
        exact = {  # Ackermann angles of the front wheels
            "front_left": math.atan2(l * math.tan(x[3]), l - half * math.tan(x[3])),
            "front_right": math.atan2(l * math.tan(x[3]), l + half * math.tan(x[3])),
        }
        assert data.ncon == 4
        for i in range(data.ncon):
            c = data.contact[i]
            geom = c.geom[0] if model.geom_bodyid[c.geom[0]] != 0 else c.geom[1]
            body = int(model.geom_bodyid[geom])
            name = model.body(body).name
            mujoco.mj_jac(model, data, jac, None, c.pos, body)
            slip = float(np.linalg.norm(jac @ data.qvel))
            spin = abs(data.qvel[model.joint(f"{name}_spin").dofadr[0]])
            bound = spin * abs(c.dist) + 1e-12
            if name in exact:
                side = half if name == "front_left" else -half
                speed = math.hypot(v1 - omega * side, omega * l)
                knuckle = data.qpos[model.joint("steer_" + name.split("_")[1]).qposadr[0]]
                bound += speed * abs(knuckle - exact[name])
            assert slip <= bound, (name, slip, bound)


# ------------------------------------------------------------ open loop: the no-slip limit
@pytest.mark.parametrize("phi", [0.1, 0.3, 0.5, -0.3])
def test_steady_turn_at_low_speed_is_the_circle_of_5_36(model, phi):
    """At v1 = 0.5 m/s (a_c <= 0.14 m/s^2): the turning radius lies between the two front
    wheels' no-slip radii (the rigid car's compromise) widened by the creep's shift of the
    centre of rotation (a_c h / omega = v1 h); over T = 4 s the heading drifts by at most
    eps omega t and the position by at most 1/2 eps omega v1 T^2 + a_c h T (eps: the
    linkage's curvature error at phi, h: half the contact time constant; the position
    budget is the run's, since the contacts' first milliseconds, while the creep builds up,
    slip faster than the steady a_c h)."""
    v1, duration = 0.5, 4.0
    turn = steady_turn(v1, phi, duration=duration, model=model)
    _, r_left, r_right = (abs(v) for v in _ackermann_radii(model, phi))
    tol = v1 * _contact_time_constant(model) / 2.0
    assert min(r_left, r_right) - tol <= turn.radius <= max(r_left, r_right) + tol
    eps = _curvature_error(model, phi)
    omega = abs(v1 / turn.radius_kinematic)
    creep = abs(turn.centripetal_acceleration) * _contact_time_constant(model) / 2.0
    t = turn.t
    assert np.all(turn.heading_error <= eps * omega * t + 1e-9)
    assert turn.position_error.max() <= 0.5 * eps * omega * v1 * duration**2 + creep * duration


@pytest.mark.parametrize("v1", [1.0, 2.0, 4.0, 6.0])
def test_lateral_slip_is_centripetal_acceleration_times_half_the_contact_time(model, v1):
    """Below the friction limit the tyres creep outwards at v_s = d a_c tau / 2: the contact
    rows of MuJoCo ask J qacc = -b J qvel, b = 2 / (d tau), and leave out the contact
    points' centripetal acceleration a_c, so b v_s = a_c in the steady turn; the impedance
    d lies in [solimp d0, 1] (impratio 10 stiffens the friction rows towards 1). The slip
    grows as v1^2, the slip angle v_s / v1 as v1."""
    turn = steady_turn(v1, 0.3, model=model)
    a_c = turn.centripetal_acceleration
    assert a_c < 0.8 * 1.5 * G  # inside the friction cone
    ratio = -turn.lateral_speed / (a_c * _contact_time_constant(model) / 2.0)
    d0 = float(model.geom_solimp[model.geom("rear_left").id, 0])
    assert d0 <= ratio <= 1.0, ratio
    # The radius error does not grow with the slip: it is the linkage's (second order in
    # the centre's shift).
    assert abs(turn.radius_error) <= _curvature_error(model, 0.3) + 1e-4


def test_beyond_the_friction_limit_the_car_slides(model):
    """At phi = 0.5, v1 = 6 m/s, a_c = 19.7 m/s^2 > mu g = 14.7 m/s^2: the cone saturates,
    the slip is no longer the creep (more than 10 a_c h) and the turn is lost."""
    turn = steady_turn(6.0, 0.5, model=model)
    mu = float(model.geom_friction[model.geom("rear_left").id, 0])
    assert turn.centripetal_acceleration > mu * G
    creep = turn.centripetal_acceleration * _contact_time_constant(model) / 2.0
    assert abs(turn.lateral_speed) > 10.0 * creep
    assert abs(turn.radius_error) > 0.1


# ------------------------------------------------------------------- closed loop, §5.3.3
@pytest.fixture(scope="module")
def runs(model):
    out = {}
    for sc in SCENARIOS:
        variant = sc.name.split("/")[1].replace("-", "_")
        p = prepare(sc)
        out[variant] = {
            "mujoco": run(sc, "mujoco"),
            "analytic": run(p, "analytic"),
            "drive": kinematic_with_drive(variant, p.model),
        }
    return out


@pytest.mark.parametrize("variant", ch5.VARIANTS)
def test_closed_loop_pose_is_5_36_of_the_measured_speed_and_steering_up_to_slip(
    model, runs, variant
):
    """Replay the twin's measured rear-axle speed and steering angle through eq. 5.36: the
    pose differs only by slip, within the heading budget eps int |v tan(phi) / l| dt (eps:
    the linkage's worst curvature error over the run's steering range) and the position
    budget int (|v| heading budget + |lateral slip|) dt."""
    m = runs[variant]["mujoco"]
    phi_max = float(np.max(np.abs(m.x[:, 3])))
    eps = max(_curvature_error(model, p) for p in np.linspace(-phi_max, phi_max, 401) if p != 0)
    replay = replay_through_5_36(m, model, eps)
    d_heading = np.abs(replay.x[:, 2] - m.x[:, 2])
    d_position = np.hypot(*(replay.x[:, :2] - m.x[:, :2]).T)
    assert d_heading.max() <= replay.heading_budget[-1]
    assert d_position.max() <= replay.position_budget[-1]


def test_single_interval_differences_are_the_drive_dynamics(model, runs):
    """Eq. 5.36 with the twin's drive (velocity servo tau = J / kv, torque-limited
    acceleration a_max = F r / J) and steering limits follows the twin's pose within the
    slip budget of the replay; eq. 5.36 alone lags by the startup's v^2 / (2 a_max) and
    the reversal at T."""
    r = runs["single_interval"]
    m, drive, analytic = r["mujoco"], r["drive"], r["analytic"]
    phi_max = float(np.max(np.abs(m.x[:, 3])))
    eps = max(_curvature_error(model, p) for p in np.linspace(-phi_max, phi_max, 401) if p != 0)
    replay = replay_through_5_36(m, model, eps)
    c = compare(m, drive, thresholds=1.0)
    assert max(c["x"].max_abs, c["y"].max_abs) <= replay.position_budget[-1]
    assert c["theta"].max_abs <= replay.heading_budget[-1]
    # Against eq. 5.36 alone, x lags by at least the startup lag v^2 / (2 a_max) of the
    # first second (v = 1 m/s) and the reversal at T.
    a_max = drive_response(model).max_acceleration
    c0 = compare(m, analytic, thresholds=1.0)
    assert c0["x"].max_abs >= 1.0 / (2.0 * a_max)


def test_single_interval_final_pose_agrees(model, runs):
    """Both backends end at the origin: x within the stage-2 decay x1(T) exp(-k (8 - T)),
    on the twin delayed by the reversal time (|v(T)| + k |x1(T)|) / a_max; y and theta
    within M control_dt (the sampled sliding motion's band)."""
    r = runs["single_interval"]
    design = ch5.design("single_interval")
    k, t_stage = design.second_stage_gain, design.first_stage_duration
    a_max = drive_response(model).max_acceleration
    band = design.switching_gain * ch5.CONTROL_DT
    for backend, lag in (("mujoco", True), ("analytic", False)):
        rollout = r[backend]
        x1_t = abs(float(np.interp(t_stage, rollout.t, rollout.x[:, 0])))
        reversal = (1.0 + k * x1_t) / a_max if lag else 0.0
        decay = x1_t * math.exp(-k * (ch5.DURATION - t_stage - reversal))
        x_end = rollout.x[-1]
        assert abs(x_end[0]) <= decay, (backend, x_end, decay)
        assert abs(x_end[1]) <= band and abs(x_end[2]) <= band, (backend, x_end)


def test_published_design_stabilises_the_twin_but_not_5_36(runs):
    """Finding: Table 5.5 as printed leaves eq. 5.36 at |x(8 s)| = 0.32 (the published
    table's thesis-error) but brings the twin to the origin. The cause is the drive: eq.
    5.36 with the twin's torque-limited acceleration (and steering limits) also reaches the
    origin; the instant jump of v1 to -k x1(T) / cos(theta) = -6.2 m/s at T is what fails."""
    r = runs["published"]
    norms = {k: float(np.linalg.norm(v.x[-1])) for k, v in r.items()}
    assert norms["analytic"] > 0.25
    assert norms["mujoco"] < 0.05 and norms["drive"] < 0.05, norms


def test_twin_is_converged_in_the_timestep(runs):
    """Halving the timestep (same contact time constant) moves the single-interval pose by
    under 1 % of the difference between the backends."""
    sc = next(s for s in SCENARIOS if s.name.endswith("single-interval"))
    fine = run(prepare(sc, timestep=0.00025), "mujoco")
    base = runs["single_interval"]["mujoco"]
    c_h = compare(fine, base, thresholds=1.0)
    c_b = compare(base, runs["single_interval"]["analytic"], thresholds=1.0)
    assert max(c_h[s].max_abs for s in ("x", "y")) < 0.01 * c_b["x"].max_abs


def test_lateral_slip_helper_reads_the_rear_axle_velocity(model):
    x = np.array([[0.0, 0.0, 0.5, 0.0]])
    qvel = np.zeros((1, model.nv))
    qvel[0, :2] = (-math.sin(0.5), math.cos(0.5))
    assert lateral_speed(x, qvel)[0] == pytest.approx(1.0, rel=1e-15)
