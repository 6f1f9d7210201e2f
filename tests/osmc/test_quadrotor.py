"""Quadrotor of §5.2.4: reduced model 5.20-5.23, rotor map 5.21, transformation 5.31, the
thrust PID 5.24-5.25, the yaw SMC 5.28 and the composite controller (Figs 5.6-5.9)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from scipy.spatial.transform import Rotation

from osmc.controllers.quadrotor_cascade import QuadrotorCascadeControl
from osmc.controllers.rate_bounded_pid import RateBoundedPid, rate_bounded_pid_design
from osmc.controllers.sliding_mode import LinearForm, SlidingModeControl
from osmc.design.quadrotor_cascade import (
    TABLE_5_4,
    disturbance_bounds,
    quadrotor_cascade_design,
    required_switching_gain,
)
from osmc.parameters import defaults
from osmc.published import ch5_quadrotor, evaluate
from osmc.simulate import simulate
from osmc.systems.quadrotor import (
    ROTOR_POSITIONS,
    ROTOR_YAW_SIGNS,
    Quadrotor,
    QuadrotorCascadeForm,
    QuadrotorParameters,
    cascade_derivative,
    cascade_disturbances,
    cascade_drift,
    from_cascade,
    inputs_to_rotor_forces,
    rotation_matrix,
    rotor_forces_to_inputs,
    thrust_direction,
    to_cascade,
)

P = QuadrotorParameters()
X0 = ch5_quadrotor.X0
RNG_SEED = 20070601


def _random_state(rng: np.random.Generator) -> np.ndarray:
    s = rng.uniform(-1.0, 1.0, 12)
    s[3:5] = rng.uniform(-1.2, 1.2, 2)  # inside (-pi/2, pi/2)
    s[5] = rng.uniform(-math.pi, math.pi)
    return s


# ------------------------------------------------------------------------- the model
def test_thrust_direction_is_body_z_of_zyx_euler_rotation():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        phi, theta, psi = rng.uniform(-1.5, 1.5, 3)
        # Intrinsic z-y'-x'' = Rz(phi) Ry(theta) Rx(psi) (scipy's upper-case sequence).
        R = Rotation.from_euler("ZYX", [phi, theta, psi]).as_matrix()
        np.testing.assert_allclose(rotation_matrix(phi, theta, psi), R, atol=1e-14)
        np.testing.assert_allclose(thrust_direction(phi, theta, psi), R[:, 2], atol=1e-14)


def test_z_row_is_cos_theta_cos_psi_of_eq_5_22_not_the_cos_phi_of_5_20():
    phi, theta, psi = 1.0, 0.2, 0.1
    x = np.zeros(12)
    x[3:6] = theta, psi, phi
    x[8] = 0.4  # z'
    u = np.array([12.0, 0.0, 0.0, 0.0])
    zdd = Quadrotor().f(0.0, x, u, np.zeros(6))[8]
    expected = 12.0 * math.cos(theta) * math.cos(psi) - P.gravity - P.drag_z * 0.4 / P.mass
    assert zdd == pytest.approx(expected, abs=1e-13)
    printed_520 = 12.0 * math.cos(phi) * math.cos(psi) - P.gravity - P.drag_z * 0.4 / P.mass
    assert abs(zdd - printed_520) > 4.0  # the typo would change z'' by 4.5 m/s^2 here


def test_translational_rows_are_thrust_along_body_z_minus_gravity_and_drag():
    rng = np.random.default_rng(RNG_SEED + 1)
    plant = Quadrotor()
    drag = np.array([P.drag_x, P.drag_y, P.drag_z]) / P.mass
    for _ in range(10):
        x, u, d = _random_state(rng), rng.uniform(0.0, 15.0, 4), rng.normal(size=6)
        R = Rotation.from_euler("ZYX", [x[5], x[3], x[4]]).as_matrix()
        acc = u[0] * R[:, 2] - np.array([0.0, 0.0, P.gravity]) - drag * x[6:9] + d[:3]
        xdot = plant.f(0.0, x, u, d)
        np.testing.assert_allclose(xdot[:6], x[6:], atol=0)
        np.testing.assert_allclose(xdot[6:9], acc, atol=1e-12)
        ang = (
            u[1:]
            + d[3:]
            - np.array(
                [
                    P.arm_length * P.drag_pitch / P.inertia_pitch * x[9],
                    P.arm_length * P.drag_roll / P.inertia_roll * x[10],
                    P.drag_yaw / P.inertia_yaw * x[11],
                ]
            )
        )
        np.testing.assert_allclose(xdot[9:], ang, atol=1e-12)


def test_rotor_map_is_the_moments_of_four_thrusts_at_the_arm_positions():
    rng = np.random.default_rng(RNG_SEED + 2)
    for _ in range(10):
        F = rng.uniform(-5.0, 20.0, 4)
        torque = np.zeros(3)
        for (px, py), sgn, Fi in zip(ROTOR_POSITIONS, ROTOR_YAW_SIGNS, F, strict=True):
            r = P.arm_length * np.array([px, py, 0.0])
            torque += np.cross(r, [0.0, 0.0, Fi])
            torque[2] += sgn * P.moment_factor * Fi
        expected = [
            F.sum() / P.mass,
            torque[1] / P.inertia_pitch,  # pitch theta about y
            torque[0] / P.inertia_roll,  # roll psi about x
            torque[2] / P.inertia_yaw,
        ]
        np.testing.assert_allclose(rotor_forces_to_inputs(F), expected, atol=1e-13)


def test_rotor_map_round_trip_and_hover_forces():
    rng = np.random.default_rng(RNG_SEED + 3)
    for _ in range(10):
        F = rng.uniform(-10.0, 20.0, 4)
        np.testing.assert_allclose(inputs_to_rotor_forces(rotor_forces_to_inputs(F)), F, atol=1e-12)
        u = rng.normal(size=4)
        np.testing.assert_allclose(rotor_forces_to_inputs(inputs_to_rotor_forces(u)), u, atol=1e-13)
    hover = inputs_to_rotor_forces(Quadrotor().hover_inputs())
    np.testing.assert_allclose(hover, [P.mass * P.gravity / 4.0] * 4, atol=1e-13)


def test_hover_is_an_equilibrium():
    x = np.zeros(12)
    x[:3], x[5] = (0.3, -1.0, 2.0), 0.7
    xdot = Quadrotor().f(0.0, x, Quadrotor().hover_inputs(), np.zeros(6))
    np.testing.assert_allclose(xdot, 0.0, atol=1e-15)


@pytest.mark.parametrize(
    ("theta", "psi", "bad"),
    [(1.5, 0.0, None), (math.pi / 2, 0.0, "theta"), (0.0, -math.pi / 2, "psi"), (0.2, 2.0, "psi")],
)
def test_domain_violation_at_the_euler_singularity(theta, psi, bad):
    x = np.zeros(12)
    x[3], x[4] = theta, psi
    why = Quadrotor().domain_violation(x)
    assert (why is None) if bad is None else (bad in why)


@pytest.mark.parametrize(("field", "value"), [("mass", 0.0), ("moment_factor", -1.0)])
def test_parameters_refuse_nonpositive_constants(field, value):
    with pytest.raises(ValueError, match=field):
        QuadrotorParameters(**{field: value})


def test_parameters_refuse_negative_drag():
    with pytest.raises(ValueError, match="drag_yaw"):
        QuadrotorParameters(drag_yaw=-0.1)


# ----------------------------------------------------------------- cascade form (5.31)
def test_cascade_transformation_round_trip():
    rng = np.random.default_rng(RNG_SEED + 4)
    for _ in range(10):
        s, u1 = _random_state(rng), rng.uniform(5.0, 15.0)
        back = from_cascade(to_cascade(s.tolist(), u1), u1, s[5])
        np.testing.assert_allclose(back, s[[0, 1, 3, 4, 6, 7, 9, 10]], atol=1e-13)
        xc = rng.normal(size=8)
        again = to_cascade(_embed(from_cascade(xc.tolist(), u1, s[5]), s), u1)
        np.testing.assert_allclose(again, xc, atol=1e-13)


def _embed(part, s: np.ndarray) -> list[float]:
    full = s.copy()
    full[[0, 1, 3, 4, 6, 7, 9, 10]] = part
    return full.tolist()


def test_cascade_transformation_refuses_zero_thrust():
    with pytest.raises(ValueError, match="u1"):
        to_cascade([0.0] * 12, 0.0)


def test_cascade_derivative_is_the_chain_rule_of_the_transformation():
    """d/dt to_cascade(x(t), u1(t)) by central differences along (f(x, u), u1') equals
    cascade_derivative, the phi' J x terms included."""
    rng = np.random.default_rng(RNG_SEED + 5)
    plant = Quadrotor()
    for _ in range(10):
        s, u = _random_state(rng), np.array([rng.uniform(6.0, 14.0), *rng.normal(size=3)])
        u1_dot = rng.normal()
        flow = plant.f(0.0, s, u, np.zeros(6))
        h = 1e-6
        fd = (
            np.array(to_cascade((s + h * flow).tolist(), u[0] + h * u1_dot))
            - np.array(to_cascade((s - h * flow).tolist(), u[0] - h * u1_dot))
        ) / (2 * h)
        np.testing.assert_allclose(cascade_derivative(s, u, u1_dot), fd, atol=1e-8)


def test_cascade_derivative_is_the_book_form_when_the_yaw_rate_vanishes():
    rng = np.random.default_rng(RNG_SEED + 6)
    for _ in range(5):
        s, u = _random_state(rng), np.array([rng.uniform(6.0, 14.0), *rng.normal(size=3)])
        u1_dot = rng.normal()
        xc = np.array(to_cascade(s.tolist(), u[0]))
        f1, _ = cascade_drift(xc[4:6])
        s0 = s.copy()
        s0[11] = 0.0
        d1, d2, d3 = cascade_disturbances(s0.tolist(), u[0], u1_dot)
        book = np.concatenate([xc[2:4] + d1, np.asarray(f1) + d2, xc[6:8], u[1:3] + d3])
        np.testing.assert_allclose(cascade_derivative(s0, u, u1_dot), book, atol=1e-14)
        extra = cascade_derivative(s, u, u1_dot) - book
        J = np.array([[0.0, -1.0], [1.0, 0.0]])
        np.testing.assert_allclose(extra[:2], s[11] * J @ xc[:2], atol=1e-14)
        np.testing.assert_allclose(extra[2:4], s[11] * J @ xc[2:4], atol=1e-14)


def test_cascade_form_e4_drift_matches_finite_differences():
    form = QuadrotorCascadeForm()
    rng = np.random.default_rng(RNG_SEED + 7)
    for _ in range(5):
        x = rng.normal(size=8) * 0.5
        flow = np.concatenate([x[2:4], form.f1(x.tolist()), x[6:8], [0.0, 0.0]])
        h = 1e-6

        def e4(z):
            _, _, J, _ = form.jacobians(z.tolist())
            return np.array(J) @ z[6:8]

        fd = (e4(x + h * flow) - e4(x - h * flow)) / (2 * h)
        np.testing.assert_allclose(form.e4_drift(x.tolist()), fd, atol=1e-8)


def test_design_finds_case_1_and_the_true_sliding_eigenvalues():
    d = quadrotor_cascade_design(P, TABLE_5_4, X0)
    assert d.cascade.case == 1
    # Nominal: s^3 + 8 s^2 + 22 s + 20 = (s + 2)(s^2 + 6 s + 10).
    np.testing.assert_allclose(
        np.sort_complex(np.unique(np.round(d.cascade.eigenvalues, 9))), [-3 - 1j, -3 + 1j, -2]
    )
    # With the drag of d2, d3 (K1 = K2, K4 = K5): per axis x1' = x2, x2' = f - a x2,
    # f' = w, w' = u - b w on s = c1 x1 + c2 x2 + c3 f + w = 0 (linearised, f = theta).
    a = P.drag_x / P.mass
    c1, c2, c3 = TABLE_5_4.c
    A = np.array([[0.0, 1.0, 0.0], [0.0, -a, 1.0], [-c1, -c2, -c3]])
    # w = -(c1 x1 + c2 x2 + c3 f) on the surface, so the drag b drops out.
    expected = np.sort_complex(np.linalg.eigvals(A))
    got = np.sort_complex(np.unique(np.round(d.cascade.actual_sliding_eigenvalues, 6)))
    np.testing.assert_allclose(got, expected, atol=1e-5)


def test_disturbance_bounds_of_eqs_5_32_to_5_34():
    b = disturbance_bounds(P, TABLE_5_4)
    assert b.d1 == pytest.approx(5.0 / 8.8, rel=1e-15)
    assert b.d2 == pytest.approx(5.0 / 8.8 + 0.010 / 2.0, rel=1e-15)
    assert b.d4 == pytest.approx(0.2 * 0.012 / 1.25, rel=1e-15)
    with pytest.raises(ValueError, match="eta"):
        disturbance_bounds(P, dataclasses.replace(TABLE_5_4, eta=10.0))


def test_table_M_is_below_the_texts_switching_gain_at_the_initial_state():
    """Pins table5.4.M: 5.6 with 5.32-5.33 needs M = (c1 d1 + c2 d2) sqrt(5)/12.8 + rho."""
    d = quadrotor_cascade_design(P, TABLE_5_4, X0)
    d1, d2 = 5.0 / 8.8, 5.0 / 8.8 + 0.005
    needed = (20.0 * d1 + 22.0 * d2) * math.sqrt(5.0) / 12.8 + 1.0
    assert d.initial_required_gain == pytest.approx(needed, rel=1e-13)
    assert needed > TABLE_5_4.M
    xc = to_cascade(list(X0), 12.8)
    assert required_switching_gain(d.bounds, TABLE_5_4.c, 1.0, xc) == pytest.approx(needed)


def test_lyapunov_margin_of_the_sliding_matrix_is_below_gamma():
    """Pins sec5.2.4.lyapunov_ratio: with Q = I the proof's bound 1/(2 lambda_max(P)) is
    not lambda_left(-A_n1) = 2 (l. 5993) but 0.119, below gamma = 0.573."""
    c1, c2, c3 = TABLE_5_4.c
    A11 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-c1, -c2, -c3]])
    Pm = scipy.linalg.solve_continuous_lyapunov(A11.T, -np.eye(3))
    margin = 1.0 / (2.0 * np.max(np.linalg.eigvalsh(Pm)))
    d = quadrotor_cascade_design(P, TABLE_5_4, X0)
    assert d.cascade.lyapunov_margin == pytest.approx(margin, rel=1e-9)
    assert d.cascade.lambda_left == pytest.approx(2.0, rel=1e-12)
    assert d.cascade.gamma > margin and d.cascade.text_condition


# ------------------------------------------------------------------ thrust law 5.24-5.25
def _thrust_law(**over) -> RateBoundedPid:
    gains = dict(kp=1.0, ki=0.1, kd=1.0, rate_bound=5.0, k0=1.0, k1=5.0, epsilon=0.1)
    gains.update(over)
    design = rate_bounded_pid_design(**gains, reference=3.0, feedforward=9.8)
    return RateBoundedPid(
        design,
        output_index=2,
        rate_index=8,
        n_states=12,
        input_gain=lambda x: math.cos(x[3]) * math.cos(x[4]),
        input_name="u1",
    )


def test_thrust_starts_at_its_desired_value():
    law = _thrust_law()
    x0 = [0.0] * 12
    x0[3], x0[4] = 0.1, -0.2
    law.reset(x0, 0.0)
    (u1,), diag = law(0.0, x0)
    assert u1 == pytest.approx((3.0 + 9.8) / (math.cos(0.1) * math.cos(0.2)), rel=1e-15)
    assert diag[0] == u1 and diag[1] == 0.0  # u1d, u1' (no tracking error)


def test_thrust_ramps_at_the_rate_bound_when_saturated():
    law = _thrust_law()
    law.reset([0.0] * 12, 0.0)  # u1(0) = 12.8
    x = [0.0] * 12
    x[2] = 3.0  # at the set point: u1d = g = 9.8, tracking error -3 -> sat = -1
    h = 0.01
    out = [law(k * h, x)[0][0] for k in range(1, 31)]
    # First call (t = h) still holds u1(0) (its u1' was computed at the reset state, 0).
    expected = [12.8] + [12.8 - 5.0 * k * h for k in range(1, 30)]
    np.testing.assert_allclose(out, expected, atol=1e-12)


def test_thrust_tracking_inside_the_band_follows_the_linear_rate_loop():
    """Inside sat's band, e = u1d - u1 obeys e'' = -(k/eps)(k1 e' + k0 e) (5.25)."""
    law = _thrust_law()
    delta = 1e-3
    x0 = [0.0] * 12
    x0[2] = 3.0 - delta  # u1(0) = 9.8 + delta
    law.reset(x0, 0.0)
    x = [0.0] * 12
    x[2] = 3.0
    h, n = 1e-5, 2000
    law(0.0, x0)
    e = []
    for k in range(1, n + 1):
        (u1,), _ = law(k * h, x)
        e.append(9.8 - u1)
    # Continuous: state (∫e, e), e(0) = -delta, started at t = h (the first command after
    # the tracking error appears is the held u1(0)); the law's forward Euler is O(h): on the
    # fast mode lambda = -249.8/s its global error is below h |lambda| delta / (2 e).
    kk, eps = 5.0, 0.1
    A = np.array([[0.0, 1.0], [-kk * 1.0 / eps, -kk * 5.0 / eps]])
    t = h * np.arange(n)
    exact = np.array([(scipy.linalg.expm(A * tk) @ np.array([0.0, -delta]))[1] for tk in t])
    assert np.max(np.abs(np.array(e) - exact)) <= h * 250.0 * delta / (2 * math.e)


def test_thrust_law_is_eq_5_24_bit_for_bit_and_refuses_a_vanishing_gain():
    # The law's u_d (one compiled expression) is 5.24 as written, in the same order.
    law = _thrust_law()
    rng = np.random.default_rng(RNG_SEED + 9)
    for _ in range(50):
        x = rng.uniform(-1.0, 1.0, 12).tolist()
        i = float(rng.uniform(-1.0, 1.0))
        pid = 1.0 * (3.0 - x[2]) + 0.1 * i - 1.0 * x[8] + 9.8
        # Bits: the compiled law is this expression, in this order, with the same math.cos.
        assert law.desired(x, i).hex() == (pid / (math.cos(x[3]) * math.cos(x[4]))).hex()
    x = [0.0] * 12
    flat = RateBoundedPid(
        law.design, output_index=2, rate_index=8, n_states=12, input_gain=lambda x: 0.0
    )
    with pytest.raises(ValueError, match="vanished"):
        flat.reset(x, 0.0)
    with pytest.raises(ValueError, match="vanished"):
        flat.desired(x, 0.0)
    flat.u = 0.0
    with pytest.raises(ValueError, match="vanished"):
        flat(0.001, x)
    free = RateBoundedPid(law.design, output_index=2, rate_index=8, n_states=12)
    # Bits: the compiled law is this expression, its terms in this order, in Python floats.
    assert free.desired(x, 0.5) == 1.0 * (3.0 - 0.0) + 0.1 * 0.5 - 1.0 * 0.0 + 9.8


def test_rate_loop_poles_and_design_checks():
    d = rate_bounded_pid_design(kp=1.0, ki=0.1, kd=1.0, rate_bound=5.0, k0=1.0, k1=5.0, epsilon=0.1)
    disc = math.sqrt(250.0**2 - 4 * 50.0)
    np.testing.assert_allclose(
        np.sort(d.rate_loop_poles.real), [(-250.0 - disc) / 2, (-250.0 + disc) / 2], rtol=1e-12
    )
    with pytest.raises(ValueError, match="Hurwitz"):
        rate_bounded_pid_design(kp=1.0, ki=2.0, kd=1.0, rate_bound=5, k0=1, k1=5, epsilon=0.1)
    with pytest.raises(ValueError, match="epsilon"):
        rate_bounded_pid_design(kp=1.0, ki=0.1, kd=1.0, rate_bound=5, k0=1, k1=5, epsilon=0.0)


# ----------------------------------------------------------------------- yaw law 5.28
def test_yaw_law_is_eq_5_28():
    c, M, k = 1.0, 5.0, 0.1
    law = SlidingModeControl(
        C=(c, 1.0), CB=1.0, drift=LinearForm((0.0, c)), M=M, epsilon=0.0, linear_gain=k
    )
    rng = np.random.default_rng(RNG_SEED + 8)
    law.reset((0.0, 0.0), 0.0)
    for _ in range(10):
        e, w = rng.normal(size=2)
        s = c * e + w
        (u4,), diag = law(0.0, (e, w))
        assert u4 == pytest.approx(-c * w - M * math.copysign(1.0, s) - k * s, abs=1e-14)
        assert diag[0] == pytest.approx(s, abs=1e-15)


def test_linear_reaching_refuses_negative_gain():
    with pytest.raises(ValueError, match="linear_gain must be >= 0"):
        SlidingModeControl(
            C=(1.0, 1.0), CB=1.0, drift=LinearForm((0.0, 1.0)), M=5.0, epsilon=0, linear_gain=-1
        )


# ----------------------------------------------------------------- composite controller
def test_composite_control_at_the_initial_state():
    d = quadrotor_cascade_design(P, TABLE_5_4, X0)
    ctrl = QuadrotorCascadeControl(d)
    ctrl.reset(X0, 0.0)
    u, diag = ctrl(0.0, list(X0))
    # u1 = kz1 z_d + g; x1(0) = (2, -1)/12.8 at phi = 0, s = c1 x1, J = I:
    s = (20.0 * 2.0 / 12.8, -20.0 / 12.8)
    expected = (
        12.8,
        -(5.0 + 0.1 * s[0]),
        -(-5.0 + 0.1 * s[1]),
        5.0 + 0.1 * math.pi / 3.0,  # -c phi' - M sgn(-pi/3) - k (-pi/3)
    )
    np.testing.assert_allclose(u, expected, atol=1e-13)
    names = ctrl.diagnostic_names
    F = [diag[names.index(f"F{i}")] for i in range(1, 5)]
    np.testing.assert_allclose(F, np.linalg.solve(P.mixer(), expected), atol=1e-12)
    assert F[3] < 0.0  # negative rotor thrust from t = 0 (Fig. 5.8's F4 < 0)


# ------------------------------------------------------------- closed loop (Figs 5.6-5.9)
@pytest.fixture(scope="module")
def published_run():
    return ch5_quadrotor.closed_loop()


def _entries(rows, design, obs) -> dict:
    """The entries of a group of ch5_quadrotor's rows on ``design`` and the observables
    ``obs`` of its run (edited, to see a verdict change with its evidence), by key."""
    return {e.key: e for e in evaluate(rows, ch5_quadrotor.Runs(design, obs))}


def test_closed_loop_reaches_the_target(published_run):
    design, r = published_run
    xf = r.x[-1]
    assert np.max(np.abs(xf[[0, 1]])) < 1e-4  # x, y (m)
    assert np.max(np.abs(xf[[3, 4]])) < 1e-6  # theta, psi (rad)
    assert xf[5] == pytest.approx(math.pi / 3.0, abs=1e-4)
    # z converges on the slow PID pole (-0.111/s): z(50) - 3 follows the linear loop.
    z_lin = ch5_quadrotor.linear_altitude_step(design, r.t)
    assert xf[2] - 3.0 == pytest.approx(z_lin[-1] - 3.0, abs=2e-4)


def test_altitude_is_the_linear_pid_loop_up_to_the_thrust_lag(published_run):
    """z - z_lin is driven by the acceleration error (u1 - u1d) cos theta cos psi through
    G(s) = s / (s^3 + (kz3 + K3/m) s^2 + kz1 s + kz2): |z - z_lin| <= ||g||_1 max|error|."""
    design, r = published_run
    t = r.t
    X = r.x
    err = (r.signal("u1") - r.signal("u1_d")) * np.cos(X[:-1, 3]) * np.cos(X[:-1, 4])
    den = [1.0, 1.0 + P.drag_z / P.mass, 1.0, 0.1]
    tt = np.linspace(0.0, 200.0, 200001)
    _, g = scipy.signal.impulse(scipy.signal.lti([1.0, 0.0], den), T=tt)
    l1 = float(np.sum(np.abs(g)) * (tt[1] - tt[0]))
    bound = l1 * float(np.max(np.abs(err)))
    gap = float(np.max(np.abs(X[:, 2] - ch5_quadrotor.linear_altitude_step(design, t))))
    assert gap <= bound
    assert float(np.max(X[:, 2])) > 3.8  # the 29 % PID overshoot that Fig. 5.6 lacks


def test_rate_and_thrust_bounds_of_eqs_5_27_and_5_30_hold(published_run):
    _, r = published_run
    u1 = r.signal("u1")
    assert np.max(np.abs(np.diff(u1))) / 1e-3 <= TABLE_5_4.k
    assert np.max(np.abs(r.signal("u1_dot"))) <= TABLE_5_4.k
    tilt = np.cos(r.x[:-1, 3]) * np.cos(r.x[:-1, 4])
    assert np.min(u1 * tilt) >= P.gravity - TABLE_5_4.eta


def test_sliding_variables_stay_in_the_sampled_chattering_band(published_run):
    """After reaching, a sign law held over h = 1 ms moves s by at most (M + D) h per
    interval, D < M the unmatched part of s' (the sliding condition), so |s| < 2 M h."""
    _, r = published_run
    tc = r.t_control
    band = 2.0 * TABLE_5_4.M * 1e-3
    for name in ("s1", "s2"):
        assert np.max(np.abs(r.signal(name)[tc >= 1.0])) <= band
    assert np.max(np.abs(r.signal("s_phi")[tc >= 1.0])) <= 2.0 * TABLE_5_4.M_phi * 1e-3


def test_yaw_does_not_settle_before_x_and_y(published_run):
    """Pins fig5.7.phi_settles_first: the text says phi converges faster than the other
    states (l. 6578); the yaw surface decays as exp(-t) (c_phi = 1), the cascade's sliding
    dynamics as exp(-2 t) or faster, and x, y settle first."""
    design, r = published_run
    obs = ch5_quadrotor.observables(design, r)
    assert obs["phi_settling"] > max(obs["x_settling"], obs["y_settling"])
    assert obs["phi_settling"] < obs["z_settling"]
    assert -design.yaw.c > np.max(design.cascade.eigenvalues.real)
    assert obs["phi_dot_max_after_5s"] < 0.02  # but phi is nearly constant after 5 s


def test_rotor_forces_go_negative(published_run):
    _, r = published_run
    F = np.column_stack([r.signal(f"F{i}") for i in range(1, 5)])
    assert np.min(F) < 0.0
    np.testing.assert_allclose(F[::997], [inputs_to_rotor_forces(u) for u in r.u[::997]], atol=1e-9)
    np.testing.assert_allclose(np.mean(F[-1000:], axis=0), P.mass * P.gravity / 4.0, atol=1e-3)


def test_positions_and_angles_do_not_depend_on_the_control_period():
    """10 s at 1 ms and at 0.5 ms: the tilt extremes agree (the force peaks do not)."""
    d = quadrotor_cascade_design(P, TABLE_5_4, X0)
    runs = [
        simulate(Quadrotor(), QuadrotorCascadeControl(d), X0, duration=10.0, control_dt=dt)
        for dt in (1e-3, 5e-4)
    ]
    theta = [np.degrees(np.min(r.x[:, 3])) for r in runs]
    assert theta[0] == pytest.approx(theta[1], abs=0.01)
    assert np.max(np.abs(runs[0].x[::2][:, :3] - runs[1].x[::4][:, :3])) < 2e-3


def test_state_dependent_gain_variant_starts_at_the_required_gain():
    d = quadrotor_cascade_design(P, TABLE_5_4, X0, state_dependent_gain=True)
    r = simulate(Quadrotor(), QuadrotorCascadeControl(d), X0, duration=8.0, control_dt=1e-3)
    assert r.signal("M")[0] == pytest.approx(d.initial_required_gain, rel=1e-12)
    assert np.max(np.abs(r.x[-1, :2])) < 1e-3


def test_published_entries(published_run):
    design, r = published_run
    es = {e.key: e for e in ch5_quadrotor.entries()}
    assert len(es) == len(ch5_quadrotor.entries())
    # table5.4.M: the gain 5.6 needs at t = 0 exceeds the printed M (a sufficient condition
    # fails until t = 1.84 s), but the loop converges, so M = 5 is not shown wrong; ours
    # depends on where 5.6 is evaluated (the initial state): not-reproducible.
    m = es["table5.4.M"]
    assert m.printed == TABLE_5_4.M and m.ours == pytest.approx(design.initial_required_gain)
    assert m.ours > m.printed
    assert np.max(np.abs(r.x[-1, :2])) < 1e-4
    assert m.status == "not-reproducible"
    assert f"||E1|| = {math.sqrt(5.0) / 12.8:.4f}" in m.reason  # ||x1(0)|| = sqrt(5)/12.8
    assert es["fig5.6.z_max"].status == "mismatch"
    assert es["fig5.6.z_final"].status == "figure-only"
    assert es["eq5.27.u1_rate_max"].status == "match"
    assert es["fig5.8.F_t0"].ours[3] == pytest.approx(
        (2 * 12.8 + 6.25 * (-5.3125) - 6.25 * 5.15625 - 2.5 * (5 + 0.1 * math.pi / 3)) / 4,
        abs=1e-12,
    )


def test_claim_statuses_follow_their_criteria(published_run):
    """eq5.29.eta_time, fig5.7.phi_constant_after_5s and fig5.9.u1_tracking: each status
    is its stated criterion on the run, and changes when the evidence does."""
    design, r = published_run
    obs = ch5_quadrotor.observables(design, r)
    es = _entries(ch5_quadrotor.CLAIM_ROWS, design, obs)
    # 5.29 holds from eta_time to the end (and not just before), within the text's 5 s.
    tc, u1 = r.t_control, r.signal("u1")
    gap = np.abs(u1 - P.gravity / (np.cos(r.x[:-1, 3]) * np.cos(r.x[:-1, 4])))
    i = int(np.searchsorted(tc, obs["eta_time"]))
    assert np.all(gap[i:] <= TABLE_5_4.eta) and gap[i - 1] > TABLE_5_4.eta
    assert obs["eta_time"] <= 5.0 and es["eq5.29.eta_time"].status == "match"
    # phi inside its 2 % band (1.2 deg of the 60 deg step) for t >= 5 s.
    assert obs["phi_error_max_after_5s_deg"] <= 1.2
    assert es["fig5.7.phi_constant_after_5s"].status == "match"
    # u1 within a quarter of Fig. 5.9's 1 m/s^2 tick of u1d.
    assert obs["u1_tracking_max"] <= 0.25 and es["fig5.9.u1_tracking"].status == "match"
    worse = {
        **obs,
        "eta_time": math.nan,  # violated at the last sample: never holds "from then on"
        "phi_error_max_after_5s_deg": 1.3,
        "u1_tracking_max": 0.3,
    }
    flipped = _entries(ch5_quadrotor.CLAIM_ROWS, design, worse)
    for key in ("eq5.29.eta_time", "fig5.7.phi_constant_after_5s", "fig5.9.u1_tracking"):
        assert flipped[key].status == "mismatch"


def test_figure_readings_are_judged_on_their_intervals(published_run):
    # Open ends: ours on the end lies outside (x_max = x(0) = 2 against "(2, 4]").
    assert ch5_quadrotor._judge_reading(2.0, (2.0, 4.0, "(]")) == "mismatch"
    assert ch5_quadrotor._judge_reading(4.0, (2.0, 4.0, "(]")) == "figure-only"
    assert ch5_quadrotor._judge_reading(0.0, (-2.0, 0.0, "[)")) == "mismatch"
    design, r = published_run
    obs = ch5_quadrotor.observables(design, r)

    def f_min(value):
        return _entries(ch5_quadrotor.FIG_5_8_ROWS, design, {**obs, "F_min": value})[
            "fig5.8.F_min"
        ].status

    # F4's axis [-10, 10] N, ticks 10: its minimum read as [-10, 0]; ours is below it.
    assert obs["F_min"] < -10.0 and f_min(obs["F_min"]) == "mismatch"
    assert f_min(-5.0) == "figure-only" and f_min(1.0) == "mismatch"
    # Final rotor means on m g / 4 to a quarter tick (2.5 N; 1.25 N for F3's 5 N ticks).
    es = _entries(ch5_quadrotor.FIG_5_8_ROWS, design, obs)
    hover = P.mass * P.gravity / 4.0
    assert np.max(np.abs(np.array(es["fig5.8.F_final_mean"].ours) - hover)) <= 1.25
    assert es["fig5.8.F_final_mean"].status == "figure-only"
    off = _entries(ch5_quadrotor.FIG_5_8_ROWS, design, {**obs, "F3_final_mean": hover + 1.3})
    assert off["fig5.8.F_final_mean"].status == "mismatch"


def test_leaving_the_euler_chart_stops_with_time_state_and_partial_rollout():
    from osmc.controllers.base import Controller
    from osmc.rollout import RolloutError, Status

    class ConstantPitch(Controller):
        """Hover thrust and a constant pitch acceleration u2 = 1 rad/s^2 (drag aside,
        theta = t^2 / 2 reaches pi/2 at t = sqrt(pi) = 1.77 s)."""

        input_names = ("u1", "u2", "u3", "u4")

        def reset(self, x0, t0=0.0):
            pass

        def __call__(self, t, x):
            return (P.gravity, 1.0, 0.0, 0.0), ()

    with pytest.raises(RolloutError, match=r"left the model's domain at t=") as info:
        simulate(Quadrotor(P), ConstantPitch(), [0.0] * 12, duration=5.0, control_dt=0.01)
    err = info.value
    assert err.rollout.status is Status.DOMAIN
    assert abs(err.x[3]) >= math.pi / 2 > np.max(np.abs(err.rollout.x[:-1, 3]))
    # Pitch drag -l K4 theta'/I1 only slows the rotation: the stop comes at or after 1.77 s.
    assert math.sqrt(math.pi) - 0.01 <= err.t < 5.0


def test_cascade_form_fused_evaluation_equals_its_terms():
    # evaluate(x, case) shares the sines and cosines; it must equal f1, the Jacobians, b
    # and e4_drift (Case 1) / f2 (Case 2), flattened in that order, bit for bit.
    from osmc.published.ch5_tora import _form as tora_form
    from osmc.systems.tora import ToraParameters

    rng = np.random.default_rng(7)
    for form in (QuadrotorCascadeForm(), tora_form(ToraParameters())):
        for _ in range(50):
            x = rng.uniform(-1.2, 1.2, size=4 * form.n).tolist()
            for case in (1, 2):
                extra = form.e4_drift(x) if case == 1 else form.f2(x)
                matrices = (*form.jacobians(x), form.b(x))
                expected = (*form.f1(x), *(v for m in matrices for row in m for v in row), *extra)
                got = form.evaluate(x, case)
                assert len(got) == 2 * form.n + 5 * form.n**2
                assert [v.hex() for v in got] == [float(v).hex() for v in expected]


# ------------------------------------------------------------ table5.4.M's evidence
def test_table_M_meets_the_texts_gain_from_an_early_time_on(published_run):
    """table5.4.M is not-reproducible: 5.6 (evaluated along the run with the held u1)
    exceeds the printed M = 5 at t = 0 and until gain_met_from, below it from then on, and
    the loop converges; the text does not say at which state it took the constant."""
    design, r = published_run
    obs = ch5_quadrotor.observables(design, r)
    tc, u1 = r.t_control, r.signal("u1")

    def needed(k: int) -> float:
        return required_switching_gain(
            design.bounds, TABLE_5_4.c, TABLE_5_4.rho, to_cascade(r.x[k].tolist(), float(u1[k]))
        )

    assert needed(0) == pytest.approx(design.initial_required_gain, rel=1e-12)
    t_met = obs["gain_met_from"]
    k_met = int(np.searchsorted(tc, t_met - 1e-9))
    assert needed(k_met - 10) > TABLE_5_4.M >= max(needed(k) for k in range(k_met, len(tc), 97))
    assert 0.0 < t_met < min(obs["x_settling"], obs["y_settling"])
    assert obs["gain_needed_max"] > design.initial_required_gain > TABLE_5_4.M
    m = _entries(ch5_quadrotor.DESIGN_ROWS, design, obs)["table5.4.M"]
    assert m.status == "not-reproducible" and "not shown wrong" in m.reason
    assert f"holds from t = {t_met:.3g} s" in m.reason
    # The judge: with a constant at or above 5.6's maximum along the run it is a match, and
    # a run that did not converge would make it a mismatch.
    high = dict(obs, gain_needed_max=TABLE_5_4.M - 1.0)
    lifted = dataclasses.replace(design, initial_required_gain=TABLE_5_4.M - 1.0)
    assert _entries(ch5_quadrotor.DESIGN_ROWS, lifted, high)["table5.4.M"].status == "match"
    stuck = dict(obs, x_settling=float("nan"))
    assert _entries(ch5_quadrotor.DESIGN_ROWS, design, stuck)["table5.4.M"].status == "mismatch"


# ------------------------------------------------ sensitivity: the switching law
# Fig. 5.8's axis readings (lo, hi, which ends belong) and the rows inside them under sat10
# (sat(mu s), mu = 10 of Table 5.4, in the cascade law); under the printed sign law at 1 ms
# every one of them lies outside.
_FIG_5_8_READINGS = {
    "fig5.8.F1_max": (10.0, 20.0, "(]"),
    "fig5.8.F1_min": (0.0, 10.0, "[)"),
    "fig5.8.F2_max": (10.0, 20.0, "(]"),
    "fig5.8.F2_min": (0.0, 10.0, "[)"),
    "fig5.8.F3_max": (5.0, 10.0, "(]"),
    "fig5.8.F3_min": (0.0, 5.0, "[)"),
    "fig5.8.F4_max": (0.0, 10.0, "(]"),
    "fig5.8.F4_min": (-10.0, 0.0, "[)"),
    "fig5.8.F_min": (-10.0, 0.0, "[]"),
}
_INSIDE_UNDER_SAT10 = {"fig5.8.F1_max", "fig5.8.F2_max"}


def _inside(v: float, lo: float, hi: float, kind: str) -> bool:
    return (lo < v if kind[0] == "(" else lo <= v) and (v < hi if kind[1] == ")" else v <= hi)


def test_switching_law_rows_pin_each_verdict_under_both_readings():
    from osmc.published import parse_reading

    es = {e.key: e for e in ch5_quadrotor.entries()}
    tail = ".reading.sat10"
    fig58 = [k for k in es if k.startswith("fig5.8.") and ".reading." not in k]
    assert sorted(k for k in es if ".reading." in k) == sorted(k + tail for k in fig58)
    sat_design, sat_run = ch5_quadrotor.switching_law_run()
    assert sat_design.cascade.epsilon == pytest.approx(1.0 / TABLE_5_4.mu)  # 0.1
    for key, (lo, hi, kind) in _FIG_5_8_READINGS.items():
        base, alt = es[key], es[key + tail]
        assert not _inside(base.ours, lo, hi, kind) and base.status == "mismatch", key
        inside = key in _INSIDE_UNDER_SAT10
        assert _inside(alt.ours, lo, hi, kind) == inside, (key, alt.ours)
        assert alt.status == ("figure-only" if inside else "mismatch"), key
    # sat10: F1 peaks at 17.2 N in the transient; F2's maximum is F2(0) = 19.57 N (u(0) is
    # the same under both laws: s(0) = c1 x1(0) is far outside the layer).
    assert es["fig5.8.F1_max" + tail].ours == pytest.approx(17.21, abs=0.01)
    assert es["fig5.8.F2_max" + tail].ours == pytest.approx(es["fig5.8.F_t0"].ours[1])
    assert es["fig5.8.F_t0" + tail].ours == pytest.approx(es["fig5.8.F_t0"].ours, abs=1e-12)
    assert es["fig5.8.F_t0"].status == es["fig5.8.F_t0" + tail].status == "mismatch"
    assert es["fig5.8.F_final_mean"].status == es["fig5.8.F_final_mean" + tail].status
    assert es["fig5.8.F_final_mean" + tail].status == "figure-only"
    # No row outside Fig. 5.8 changes verdict under sat10.
    obs = ch5_quadrotor.observables(sat_design, sat_run)
    q = ch5_quadrotor
    others = _entries(
        q.DESIGN_ROWS + q.CLAIM_ROWS + q.FIG_5_6_5_7_ROWS + q.FIG_5_9_ROWS, sat_design, obs
    )
    assert [k for k, e in others.items() if e.status != es[k].status] == []
    parts = parse_reading("fig5.8.F1_max" + tail, es["fig5.8.F1_max" + tail].reason)
    assert parts["base_reading"] == "sign_1ms" and parts["supported"] == "sign_1ms"
    assert "l. 5921" in parts["evidence"] and "l. 6518" in parts["evidence"]


def test_every_design_parameter_reaches_the_design():
    values = {
        **defaults(ch5_quadrotor.PARAMETERS),
        "M": 6.0,
        "rho": 1.5,
        "lam": 0.2,
        "epsilon": 0.2,
        "M_phi": 4.0,
        "z_d": 2.0,
        "phi_d": 0.5,
    }
    law = ch5_quadrotor.controller_factory(Quadrotor(P), values)()
    d = law.design
    data = (d.data.M, d.data.rho, d.data.lam, d.data.epsilon, d.data.M_phi, d.data.z_d)
    assert data == (6.0, 1.5, 0.2, 0.2, 4.0, 2.0) and d.data.phi_d == 0.5
    assert (d.thrust.reference, d.yaw.M, d.yaw.reference) == (2.0, 4.0, 0.5)
    assert d.params == P and ch5_quadrotor.design(P, values).data == d.data
    assert ch5_quadrotor.design().data == TABLE_5_4  # the published values
