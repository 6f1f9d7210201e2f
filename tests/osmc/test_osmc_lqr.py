"""LQR optimal sliding-mode design (eqs 2.15-2.61): Riccati, closed forms, cost-to-go,
the stochastic cost and parameter search of §2.5.2, the finite-time design of §2.6."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from osmc.controllers.sliding_mode import LinearForm, LinearSurfaceRate, SlidingModeControl
from osmc.controllers.time_varying_surface import TimeVaryingSurfaceRate
from osmc.design.lqr import lqr, riccati_residual
from osmc.design.osmc_lqr import (
    closed_loop_matrix,
    expected_state_cost,
    finite_horizon_cost,
    on_surface_rate_gains,
    optimal_parameter_search,
    osmc_lqr,
    osmc_lqr_finite,
    stationary_cost_rate,
)
from osmc.metrics import quadratic_cost
from osmc.published import judge_printed
from osmc.simulate import simulate
from osmc.systems.double_integrator import DoubleIntegrator

Q2 = np.diag([100.0, 100.0])  # eq. 2.53 (l. 1929)
A2, B2, _ = DoubleIntegrator().matrices()


def _table_2_1():
    # Table 2.1 inputs: c1 = 0, c2 = 1, M = 18.6, eps = 0.1 (l. 1903-1932).
    return osmc_lqr(A2, B2, [0.0, 1.0], M=18.6, epsilon=0.1, Q=Q2, R=1.0, disturbance_bound=15)


# Cases for the closed forms: (name, A, B, C, M, eps, Q, R); each a source comment.
_CASES = [
    # Table 2.1 of the dissertation.
    ("table2.1", A2, B2[:, 0], [0.0, 1.0], 18.6, 0.1, Q2, 1.0),
    # Same plant, the SMC surface of eq. 2.55 (c1 = 2), another M/eps.
    ("di-c1=2", A2, B2[:, 0], [2.0, 1.0], 15.0, 0.05, Q2, 1.0),
    # CB != 1 and a negative c_n.
    ("di-CB=-2", A2, B2[:, 0], [1.0, -2.0], 3.0, 0.5, np.diag([1.0, 4.0]), 0.3),
    # Third-order unstable plant, non-diagonal PSD Q.
    (
        "3rd-order",
        np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, -2.0, 0.5]]),
        np.array([0.0, 0.0, 2.0]),
        [1.0, 3.0, 0.5],
        5.0,
        0.2,
        np.array([[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 0.0]]),
        2.0,
    ),
]


# ------------------------------------------------------------------ Table 2.1
def test_table_2_1_gains_match_printed_digits_in_negated_phi_convention():
    d = _table_2_1()
    # Printed k1 = -10, k2 = 175.0455, k3 = -186 (l. 1905-1906): the gains of phĩ = -phi.
    assert judge_printed(["-10", "175.0455", "-186"], d.negated_phi_gains())
    # Our convention (eq. 2.26 with s = C x + phi): k = [10, -175.0455, -186].
    assert judge_printed(["10", "-175.0455", "-186"], d.k)


def test_printed_gains_read_in_eq_2_26_convention_give_an_unstable_loop():
    # Pins the sign finding: with s = C x + phi, phi' = -10 x1 + 175.0455 x2 - 186 phi gives
    # u = 10 x1 - 361.0455 x2, characteristic polynomial l^2 + 361.0455 l - 10.
    A_cl, _ = closed_loop_matrix(A2, B2, [0.0, 1.0], M=18.6, epsilon=0.1, k=[-10, 175.0455, -186])
    root = (-361.0455 + math.sqrt(361.0455**2 + 40.0)) / 2.0
    lam = np.linalg.eigvals(A_cl)
    assert np.max(lam.real) == pytest.approx(root, rel=1e-9)
    assert root > 0.0


@pytest.mark.parametrize("case", _CASES, ids=[c[0] for c in _CASES])
def test_osmc_gains_equal_the_lqr_closed_form(case):
    _, A, B, C, M, eps, Q, R = case
    d = osmc_lqr(A, B, C, M=M, epsilon=eps, Q=Q, R=R)
    base = lqr(A, np.reshape(B, (-1, 1)), Q, [[R]])
    n = A.shape[0]
    C = np.asarray(C)
    g = M / eps
    CB = float(C @ B)
    # u <-> v is a bijection per z, so the transformed problem is the LQR problem:
    # P = blkdiag(P_lqr, 0), k_x = CB K_lqr - (C A + g C), k_phi = -g.
    P_expected = np.zeros((n + 1, n + 1))
    P_expected[:n, :n] = base.P
    scale = max(1.0, np.max(np.abs(base.P)))
    assert np.max(np.abs(d.P - P_expected)) <= 1e-8 * scale
    k_expected = np.concatenate([CB * base.K[0] - (C @ A + g * C), [-g]])
    assert d.k == pytest.approx(k_expected, rel=1e-8, abs=1e-8 * g)
    assert d.control_row == pytest.approx(np.concatenate([base.K[0], [0.0]]), abs=1e-7)
    # Closed-loop eigenvalues: the LQR poles and the surface mode -M/eps.
    expected_E = np.sort_complex(np.concatenate([base.E, [-g]]))
    assert np.sort_complex(d.E) == pytest.approx(expected_E, rel=1e-7)


@pytest.mark.parametrize("case", _CASES, ids=[c[0] for c in _CASES])
def test_generalized_riccati_residual_vanishes_in_both_sign_forms(case):
    _, A, B, C, M, eps, Q, R = case
    d = osmc_lqr(A, B, C, M=M, epsilon=eps, Q=Q, R=R)
    s = d.system
    scale = max(1.0, float(np.max(np.abs(s.Q_bar))))
    assert d.residual_norm <= 1e-10 * scale
    again = riccati_residual(s.A_bar, s.B_bar, s.Q_bar, s.R_bar, d.P, N=s.N_bar)
    assert np.max(np.abs(again)) <= 1e-10 * scale
    # The text's (2.25) with its P = -P_std: -(P B - N) R^-1 (B'P - N') - P A - A'P + Q = 0,
    # and its (2.24) v* = R^-1 (B'P - N') z gives our k.
    Pt = -d.P
    text_25 = (
        -(Pt @ s.B_bar - s.N_bar) @ np.linalg.solve(s.R_bar, s.B_bar.T @ Pt - s.N_bar.T)
        - Pt @ s.A_bar
        - s.A_bar.T @ Pt
        + s.Q_bar
    )
    assert np.max(np.abs(text_25)) <= 1e-10 * scale
    text_24 = np.linalg.solve(s.R_bar, s.B_bar.T @ Pt - s.N_bar.T)[0]
    assert text_24 == pytest.approx(d.k, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize(
    "a, b, c, M, eps, q, r",
    [(0.0, 1.0, 1.0, 2.0, 0.1, 4.0, 1.0), (1.5, -2.0, 0.5, 7.0, 0.3, 3.0, 0.25)],
)
def test_scalar_plant_closed_form(a, b, c, M, eps, q, r):
    # x' = a x + b u: p = r (a + sqrt(a^2 + b^2 q / r)) / b^2, K = b p / r (scalar ARE).
    p = r * (a + math.sqrt(a * a + b * b * q / r)) / (b * b)
    K = b * p / r
    g = M / eps
    d = osmc_lqr([[a]], [b], [c], M=M, epsilon=eps, Q=[[q]], R=r)
    assert d.P[0, 0] == pytest.approx(p, rel=1e-10)
    assert d.k == pytest.approx([c * b * K - c * a - g * c, -g], rel=1e-10)
    assert d.cost([2.0]) == pytest.approx(0.5 * p * 4.0, rel=1e-10)


def test_on_surface_gains_agree_with_the_law_on_the_surface():
    _, A, B, C, M, eps, Q, R = _CASES[3]
    d = osmc_lqr(A, B, C, M=M, epsilon=eps, Q=Q, R=R)
    kv = on_surface_rate_gains(d)
    assert kv[2] == 0.0  # x_n no longer fed back
    rng = np.random.default_rng(5)
    for _ in range(10):
        x = rng.normal(size=3)
        z = np.concatenate([x, [-float(np.asarray(C) @ x)]])  # s = C x + phi = 0
        assert kv @ z == pytest.approx(d.k @ z, rel=1e-12, abs=1e-9)
    # Table 2.1's variant: phi' = 10 x1 - 10.9545 phi (the LQR law in (x1, -phi)).
    kt = on_surface_rate_gains(_table_2_1())
    assert judge_printed(["10", "0", "-10.9545"], kt)


# ------------------------------------------------------------- cost-to-go
def _sampled_cost_h2_coefficient(A, B, Q, R, gain, gain_dot, x0, t0, tf):
    """Leading error coefficient c2 of the sampled-data cost, J(h) = J0 + c2 h^2 + O(h^3).

    For u_k = -K(t_k) x_k held over h, completing the square gives exactly
    J(h) - J0 = ∫ (u_k - u*(t, x))' R (u_k - u*(t, x)) dt, and u_k - u*(t) = -(t - t_k) u*'
    to first order, so the sum is (h^2/3) ∫ R u*'^2 dt. The trapezoid rule of
    ``quadratic_cost`` on f = x'Qx adds (h^2/12)(f'(tf) - f'(t0)) minus (h^2/12) times the
    jumps of f' at the samples, f' jumping by 2 x'QB (u_k - u_{k-1}) ~ 2 h x'QB u*'. Here
    everything is integrated along the continuous closed loop u* = -K(t) x.
    """
    n = A.shape[0]

    def udot(t, x):
        return -(gain_dot(t) @ x + gain(t) @ (A @ x - B @ (gain(t) @ x)))

    def rhs(t, w):
        x = w[:n]
        ud = udot(t, x)
        return np.concatenate(
            [A @ x - B @ (gain(t) @ x), [float(ud @ (R @ ud)) / 3.0 - float(x @ Q @ B @ ud) / 6.0]]
        )

    sol = scipy.integrate.solve_ivp(
        rhs, (t0, tf), np.concatenate([x0, [0.0]]), method="DOP853", rtol=1e-11, atol=1e-12
    )

    def fdot(t, x):
        return 2.0 * float(x @ Q @ (A @ x - B @ (gain(t) @ x)))

    return float(sol.y[n, -1]) + (fdot(tf, sol.y[:n, -1]) - fdot(t0, x0)) / 12.0


def _osmc_controller(d, rate):
    A = A2
    return SlidingModeControl(
        C=d.C, CB=d.CB, drift=LinearForm(d.C @ A), M=d.M, epsilon=d.epsilon, surface_rate=rate
    )


def test_sampled_osmc_cost_to_go_matches_value_function():
    d = _table_2_1()
    h, T, x0 = 1e-3, 12.0, np.array([3.0, 0.0])
    r = simulate(
        DoubleIntegrator(),
        _osmc_controller(d, LinearSurfaceRate(d.k)),
        x0,
        duration=T,
        control_dt=h,
    )
    assert np.max(np.abs(r.signal("s"))) < d.epsilon  # inside the layer throughout
    J = quadratic_cost(r, Q2, [[1.0]])  # the transformed cost equals x'Qx + R u^2 pointwise
    z0 = np.concatenate([x0, [-float(d.C @ x0)]])
    J0 = float(z0 @ d.P @ z0)  # cost without 1/2
    K = d.control_row[:2][None, :]
    c2 = _sampled_cost_h2_coefficient(
        A2, B2, Q2, np.eye(1), lambda t: K, lambda t: np.zeros_like(K), x0, 0.0, T
    )
    # Remainder O(h^3): relative size h |lambda_fast| (fastest LQR pole 9.95 rad/s) ~ 1%.
    lam_fast = float(np.max(np.abs(lqr(A2, B2, Q2, [[1.0]]).E)))
    assert abs(J - J0 - c2 * h * h) <= h * lam_fast * c2 * h * h
    assert c2 > 0.0 and c2 * h * h < 1e-5 * J0


# ---------------------------------------------------------- stochastic cost
def test_stationary_cost_of_the_optimal_gains_is_the_lqr_closed_form():
    # x1'' + a x1' + b x1 = xi, white of intensity W: var x1 = W/(2ab), var x2 = W/(2a).
    d = _table_2_1()
    a, b = 2.0 * math.sqrt(30.0), 10.0  # K_lqr = [10, 10.9545] = [b, a]: a = sqrt(120)
    assert d.control_row[:2] == pytest.approx([b, a], rel=1e-10)
    W = 0.37
    expected = 0.5 * W * (100.0 / (2 * a * b) + 100.0 / (2 * a))
    got = expected_state_cost(A2, B2, d.C, M=d.M, epsilon=d.epsilon, k=d.k, Q=Q2, intensity=W)
    assert got == pytest.approx(expected, rel=1e-10)


def test_finite_horizon_expected_cost_matches_the_covariance_ode():
    d = _table_2_1()
    A_cl, E = closed_loop_matrix(A2, B2, d.C, M=25.0, epsilon=0.1, k=d.k)  # a mismatched M
    Qw = np.zeros((3, 3))
    Qw[:2, :2] = Q2
    T = 3.0

    def rhs(t, w):
        S = w[:9].reshape(3, 3)
        dS = A_cl @ S + S @ A_cl.T + E @ E.T
        return np.concatenate([dS.ravel(), [0.5 * float(np.trace(Qw @ S))]])

    sol = scipy.integrate.solve_ivp(
        rhs, (0.0, T), np.zeros(10), method="Radau", rtol=1e-10, atol=1e-13
    )
    got = finite_horizon_cost(A_cl, E, Qw, horizon=T)
    assert got == pytest.approx(sol.y[9, -1], rel=1e-7)
    # E[I]/T tends to the stationary rate (the transient is O(1)).
    long = finite_horizon_cost(A_cl, E, Qw, horizon=2000.0) / 2000.0
    assert long == pytest.approx(stationary_cost_rate(A_cl, E, Qw), rel=2e-3)


def test_expected_cost_is_proportional_to_the_intensity():
    d = _table_2_1()
    args = dict(M=30.0, epsilon=0.1, k=d.k, Q=Q2)
    one = expected_state_cost(A2, B2, d.C, **args)
    assert expected_state_cost(A2, B2, d.C, intensity=0.1, **args) == pytest.approx(
        0.1 * one, rel=1e-12
    )


def test_fixed_point_cost_is_independent_of_M_and_c1():
    # At the optimal gains the OSMC loop is the LQR loop: E[I] is the same for every M, c1.
    values = []
    for c1, M in [(0.0, 18.6), (0.0, 40.0), (1.0, 18.6), (-1.0, 200.0), (5.0, 16.0)]:
        d = osmc_lqr(A2, B2, [c1, 1.0], M=M, epsilon=0.1, Q=Q2)
        values.append(expected_state_cost(A2, B2, d.C, M=M, epsilon=0.1, k=d.k, Q=Q2))
    assert max(values) - min(values) <= 1e-9 * values[0]


def test_step3_criterion_decreases_strictly_in_M():
    # Pins the finding on Table 2.1's M: with the Step-2 gains held, (2.51) has no interior
    # minimiser on M in [1, 1e5].
    k = _table_2_1().k
    grid = np.geomspace(1.0, 1e5, 61)
    costs = [expected_state_cost(A2, B2, [0, 1], M=m, epsilon=0.1, k=k, Q=Q2) for m in grid]
    assert np.all(np.diff(costs) < 0.0)
    # At M = 18.6 it equals the fixed-point value (the LQR loop).
    at = expected_state_cost(A2, B2, [0, 1], M=18.6, epsilon=0.1, k=k, Q=Q2)
    assert at == pytest.approx(0.5 * (100 / (2 * 10 * 120**0.5) + 100 / (2 * 120**0.5)))


def test_parameter_search_runs_to_the_upper_bound():
    for horizon in (None, 20.0):
        res = optimal_parameter_search(
            A2, B2, [0, 1], epsilon=0.1, Q=Q2, M0=18.6, M_bounds=(15.0, 500.0), horizon=horizon
        )
        assert res.converged and res.at_bound
        assert res.M == pytest.approx(500.0, rel=1e-9)
        assert res.design.k[2] == pytest.approx(-500.0 / 0.1, rel=1e-12)


def test_parameter_search_with_control_cost_stops_at_M0():
    # With R u^2 in the criterion the LQR gains are optimal for their own M: every M is a
    # fixed point and Step 3 returns M0 (to the minimiser's tolerance).
    for M0 in (18.6, 60.0):
        res = optimal_parameter_search(
            A2,
            B2,
            [0, 1],
            epsilon=0.1,
            Q=Q2,
            M0=M0,
            M_bounds=(15.0, 500.0),
            include_control=True,
        )
        assert res.converged and not res.at_bound
        assert res.M == pytest.approx(M0, rel=1e-6)
        # (1/2) tr((Q + K'K) Sigma) = (1/2) W p22 for the LQR loop (P B B' = its noise term).
        p22 = lqr(A2, B2, Q2, [[1.0]]).P[1, 1]
        assert res.cost == pytest.approx(0.5 * p22, rel=1e-8)


# ------------------------------------------------------------------ finite time
def test_finite_time_scalar_riccati_closed_form():
    # -p' = q + 2 a p - beta p^2, beta = b^2/r, p(tf) = pT: with roots p1 > 0 > p2 of
    # beta p^2 - 2 a p - q, (p - p1)/(p - p2) = w_T exp(-beta (p1 - p2)(tf - t)).
    a, b, c, q, r, pT, tf = 0.5, 2.0, 1.0, 3.0, 0.5, 4.0, 1.5
    beta = b * b / r
    p1 = (a + math.sqrt(a * a + beta * q)) / beta
    p2 = (a - math.sqrt(a * a + beta * q)) / beta
    wT = (pT - p1) / (pT - p2)
    d = osmc_lqr_finite([[a]], [b], [c], M=4.0, epsilon=0.2, Q=[[q]], R=r, Nt=[[pT]], tf=tf)
    g = 4.0 / 0.2
    for t in (0.0, 0.4, 1.0, 1.5):
        w = wT * math.exp(-beta * (p1 - p2) * (tf - t))
        p = (p1 - w * p2) / (1.0 - w)
        P = d.P(t)
        assert P[0, 0] == pytest.approx(p, rel=1e-9)
        assert abs(P[0, 1]) < 1e-9 and abs(P[1, 1]) < 1e-9  # blkdiag(p, 0)
        K = b * p / r
        assert d.k(t) == pytest.approx([c * b * K - c * a - g * c, -g], rel=1e-9)


def test_finite_time_with_terminal_are_weight_is_stationary():
    inf = _table_2_1()
    base = lqr(A2, B2, Q2, [[1.0]])
    d = osmc_lqr_finite(A2, B2, [0, 1], M=18.6, epsilon=0.1, Q=Q2, Nt=base.P, tf=2.0)
    for t in (0.0, 0.7, 2.0):
        assert np.max(np.abs(d.P(t) - inf.P)) < 1e-8
        assert d.k(t) == pytest.approx(inf.k, abs=1e-8)


def test_finite_time_tends_to_infinite_time_at_long_horizons():
    inf = _table_2_1()
    # Convergence rate of the DRE: exp(-2 |slowest LQR pole| (tf - t)) = exp(-2.01 (tf - t)).
    d = osmc_lqr_finite(A2, B2, [0, 1], M=18.6, epsilon=0.1, Q=Q2, tf=20.0)
    assert d.k(0.0) == pytest.approx(inf.k, abs=1e-8)
    assert np.max(np.abs(d.P(0.0) - inf.P)) < 1e-8
    gap = np.max(np.abs(d.P(15.0) - inf.P)) / np.max(np.abs(inf.P))
    assert 1e-6 < gap < 1e-3  # exp(-2.01 * 5) = 4.3e-5 times an O(1) constant
    # Near tf (Nt = 0) the gains differ: k1(tf) = CB K1(tf) = 0.
    assert d.k(20.0)[0] == pytest.approx(0.0, abs=1e-9)


def test_sampled_finite_time_osmc_cost_to_go_matches_value_function():
    tf, h, x0 = 2.0, 1e-3, np.array([3.0, 0.0])
    Nt = np.diag([50.0, 5.0])
    d = osmc_lqr_finite(A2, B2, [0, 1], M=18.6, epsilon=0.1, Q=Q2, Nt=Nt, tf=tf)
    times = h * np.arange(round(tf / h) + 1)  # the control instants of simulate
    rate = TimeVaryingSurfaceRate(times, d.gain_table(times))
    r = simulate(DoubleIntegrator(), _osmc_controller(d, rate), x0, duration=tf, control_dt=h)
    xf = r.x[-1]
    J = quadratic_cost(r, Q2, [[1.0]]) + float(xf @ Nt @ xf)
    J0 = 2.0 * d.cost(x0)

    def gain(t):  # u* = -R^-1 B' P_x(t) x
        return B2.T @ d.P(t)[:2, :2]

    def gain_dot(t):  # -P_x' = A'P + PA - P B B' P + Q
        P = d.P(t)[:2, :2]
        return B2.T @ (-(A2.T @ P + P @ A2 - P @ B2 @ B2.T @ P + Q2))

    c2 = _sampled_cost_h2_coefficient(A2, B2, Q2, np.eye(1), gain, gain_dot, x0, 0.0, tf)
    lam_fast = float(np.max(np.abs(lqr(A2, B2, Q2, [[1.0]]).E)))
    assert abs(J - J0 - c2 * h * h) <= h * lam_fast * c2 * h * h


# ------------------------------------------------------- time-varying surface
def test_time_varying_rate_is_exact_at_knots_and_linear_between():
    rate = TimeVaryingSurfaceRate([0.0, 1.0, 3.0], [[1.0, 2.0, 3.0], [3.0, 2.0, 1.0], [0, 0, 0]])
    x, phi = [1.0, -1.0], 2.0
    assert rate(1.0, x, phi) == pytest.approx(3.0 - 2.0 + 2.0)
    assert rate(0.5, x, phi) == pytest.approx(2.0 - 2.0 + 4.0)
    assert rate(2.0, x, phi) == pytest.approx(1.5 - 1.0 + 1.0)
    assert rate(0.25, x, phi) == pytest.approx(1.5 - 2.0 + 5.0)  # cursor moves back
    with pytest.raises(ValueError, match="outside the gain table"):
        rate(3.5, x, phi)


def test_constant_table_reproduces_the_infinite_time_law():
    d = _table_2_1()
    h, T = 1e-3, 1.0
    times = h * np.arange(round(T / h) + 1)
    table = np.tile(d.k, (times.size, 1))
    runs = [
        simulate(
            DoubleIntegrator(), _osmc_controller(d, rate), [3.0, 0.0], duration=T, control_dt=h
        )
        for rate in (LinearSurfaceRate(d.k), TimeVaryingSurfaceRate(times, table))
    ]
    assert np.max(np.abs(runs[0].x - runs[1].x)) <= 1e-12
    assert np.max(np.abs(runs[0].diagnostics - runs[1].diagnostics)) <= 1e-9


# ------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(M=0.0), "M must be > 0"),
        (dict(M=-1.0), "M must be > 0"),
        (dict(epsilon=0.0), "epsilon must be > 0"),
        (dict(C=[1.0, 0.0]), "C B must be nonzero"),
        (dict(Q=np.diag([1.0, -1.0])), "Q must be positive semidefinite"),
        (dict(R=0.0), "R must be > 0"),
        (dict(M=14.0, disturbance_bound=15.0), "must exceed the disturbance bound"),
        (dict(C=[0.0, 1.0, 0.0]), "C must be a finite vector of length 2"),
    ],
)
def test_osmc_lqr_refuses_bad_input(kwargs, match):
    args = dict(C=[0.0, 1.0], M=18.6, epsilon=0.1, Q=Q2, R=1.0)
    args.update(kwargs)
    C = args.pop("C")
    with pytest.raises(ValueError, match=match):
        osmc_lqr(A2, B2, C, **args)


def test_osmc_lqr_refuses_an_unstabilizable_plant():
    A = np.diag([1.0, -1.0])  # unstable mode x1 not reached by B
    with pytest.raises(ValueError, match="not stabilizable"):
        osmc_lqr(A, [0.0, 1.0], [0.0, 1.0], M=1.0, epsilon=0.1, Q=np.eye(2))


def test_finite_time_and_search_refuse_bad_input():
    base = dict(M=18.6, epsilon=0.1, Q=Q2)
    with pytest.raises(ValueError, match="t0 < tf"):
        osmc_lqr_finite(A2, B2, [0, 1], tf=0.0, **base)
    with pytest.raises(ValueError, match="Nt must be positive semidefinite"):
        osmc_lqr_finite(A2, B2, [0, 1], tf=1.0, Nt=-np.eye(2), **base)
    d = osmc_lqr_finite(A2, B2, [0, 1], tf=1.0, **base)
    with pytest.raises(ValueError, match="design horizon"):
        d.k(1.5)
    with pytest.raises(ValueError, match="M_bounds"):
        optimal_parameter_search(A2, B2, [0, 1], epsilon=0.1, Q=Q2, M0=18.6, M_bounds=(20, 10))
    with pytest.raises(ValueError, match="M0"):
        optimal_parameter_search(A2, B2, [0, 1], epsilon=0.1, Q=Q2, M0=5.0, M_bounds=(10, 20))
    # B = [1, 1], C = [1, 0]: CB = 1 but c_n = 0, so x_n cannot be solved from s = 0.
    d_cn0 = osmc_lqr(A2, [1.0, 1.0], [1.0, 0.0], **base)
    with pytest.raises(ValueError, match="c_n != 0"):
        on_surface_rate_gains(d_cn0)
    with pytest.raises(ValueError, match="not asymptotically stable"):
        stationary_cost_rate(np.eye(2), np.ones((2, 1)), np.eye(2))


def test_time_varying_rate_refuses_bad_tables():
    with pytest.raises(ValueError, match="strictly increasing"):
        TimeVaryingSurfaceRate([0.0, 0.0, 1.0], np.zeros((3, 3)))
    with pytest.raises(ValueError, match="gains must have shape"):
        TimeVaryingSurfaceRate([0.0, 1.0], np.zeros((3, 3)))
    with pytest.raises(ValueError, match=">= 2 knots"):
        TimeVaryingSurfaceRate([0.0], np.zeros((1, 3)))


def test_drift_row_is_C_A():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])  # a plant with a nonzero drift C A
    d = osmc_lqr(A, [0.0, 1.0], [2.0, 1.0], M=5.0, epsilon=0.1, Q=np.eye(2))
    assert d.drift_row == pytest.approx(np.array([2.0, 1.0]) @ A, abs=1e-12)
    assert scipy.linalg.norm(d.residual) < 1e-9
