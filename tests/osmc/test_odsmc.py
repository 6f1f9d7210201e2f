"""Design procedures of Chapter 4 (osmc.design.odsmc): Table 4.1, eqs 4.87-4.90."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.linalg

from osmc.design.odsmc import (
    common_lyapunov_box_bound,
    controllable_canonical_transform,
    dare_residual,
    dare_residual_eq_4_32,
    discrete_lyapunov_residual,
    discrete_lyapunov_solution,
    odsmc_rate_bounded,
    odsmc_state_dependent,
    sampled_pair,
    theorem_4_8_bound,
    vertex_spectral_radius,
)
from osmc.parameters import defaults
from osmc.published import judge_printed
from osmc.published.ch4_discrete import (
    CONTROLLERS,
    DELTA_D_4_39,
    K_TABLE_4_1,
    Q_4_40,
    Q_4_87,
    controller_factory,
    fig_4_1_to_4_9_rollout,
    parameters,
    state_dependent_design,
    table_4_1_design,
)
from osmc.systems.double_integrator import DoubleIntegrator

F_4_87 = np.array([[1.2, 0.1], [1.0, 0.6]])  # eq. 4.87
G_4_87 = np.array([[0.0], [1.0]])  # eq. 4.87


def _dlqr(F, G, Q, R=1.0):
    P = scipy.linalg.solve_discrete_are(F, G, Q, np.array([[R]]))
    return np.linalg.solve(G.T @ P @ G + R, G.T @ P @ F), P


# ------------------------------------------------------------------------ eqs 4.35-4.37
@pytest.mark.parametrize("T", [0.05, 0.01, 0.3])
def test_zoh_of_double_integrator_is_the_closed_form(T):
    F, G, Gd = sampled_pair(DoubleIntegrator(), T)
    np.testing.assert_allclose(F, [[1.0, T], [0.0, 1.0]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(G.ravel(), [T**2 / 2, T], rtol=1e-14, atol=0)
    # The disturbance is matched: G and G_d are two equal columns of one expm, which the BLAS
    # kernels may round differently (rel 1e-14: a few roundings of the Pade products).
    np.testing.assert_allclose(Gd, G, rtol=1e-14, atol=0)


@pytest.mark.parametrize(
    ("T", "F_printed", "G_printed"),
    [
        (0.05, ["1", "0.05", "0", "1"], ["0.00125", "0.05"]),  # eq. 4.36, l. 4655
        (0.01, ["1", "0.01", "0", "1"], ["0.00005", "0.01"]),  # eq. 4.37, l. 4663
    ],
)
def test_zoh_matches_printed_eq_4_36_and_4_37(T, F_printed, G_printed):
    F, G, _ = sampled_pair(DoubleIntegrator(), T)
    assert judge_printed(F_printed, F.ravel())
    assert judge_printed(G_printed, G.ravel())


@pytest.mark.parametrize("T", [0.0, -0.05, float("nan")])
def test_sampled_pair_refuses_nonpositive_period(T):
    with pytest.raises(ValueError, match="T \\(sampling period\\) must be > 0"):
        sampled_pair(DoubleIntegrator(), T)


# --------------------------------------------------------------------------- Table 4.1
@pytest.mark.parametrize("i", [1, 2, 3])
def test_table_4_1_gain_matches_printed_digits(i):
    assert judge_printed(list(K_TABLE_4_1[i]), table_4_1_design(i).K.ravel())


@pytest.mark.parametrize("i", [1, 2, 3])
def test_table_4_1_riccati_residual_vanishes_in_both_forms(i):
    d = table_4_1_design(i)
    scale = np.max(np.abs(d.P))
    res = dare_residual(d.F_bar, d.G_bar, d.Q_bar, d.R_bar, d.P, d.H)
    assert np.max(np.abs(res)) < 1e-9 * scale
    res_printed = dare_residual_eq_4_32(d.F_bar, d.G_bar, d.Q_bar, d.H, d.R_bar, d.P)
    assert np.max(np.abs(res_printed)) < 1e-9 * scale


@pytest.mark.parametrize("i", [1, 2, 3])
def test_optimal_surface_reproduces_discrete_lqr(i):
    # With s == 0 the cost 4.25 does not see s, so the optimum is u = -K_lqr x:
    # K = [C F - r C - CG K_lqr, 1 - r] and P_bar's x-block carries x'P_lqr x.
    d = table_4_1_design(i)
    K_lqr, P_lqr = _dlqr(d.F, d.G, d.Q)
    expected = np.hstack([d.C @ d.F - d.r * d.C - d.CG * K_lqr, [[1.0 - d.r]]])
    np.testing.assert_allclose(d.K, expected, rtol=1e-10, atol=1e-12)
    y0 = np.array([1.0, 0.0, -float((d.C @ np.array([1.0, 0.0]))[0])])  # phi_0 = -C x_0
    assert y0 @ d.P @ y0 == pytest.approx(P_lqr[0, 0], rel=1e-10)


@pytest.mark.parametrize("i", [1, 2, 3])
def test_closed_loop_poles_are_r_and_the_lqr_poles(i):
    d = table_4_1_design(i)
    K_lqr, _ = _dlqr(d.F, d.G, d.Q)
    expected = np.concatenate([[d.r], np.linalg.eigvals(d.F - d.G @ K_lqr)])
    np.testing.assert_allclose(np.sort_complex(d.E), np.sort_complex(expected), atol=1e-10)


def test_nominal_cost_equals_value_function():
    # (1/2) sum (y'Qbar y + 2 y'H v + Rbar v^2) along y_{k+1} = (Fbar - Gbar K) y equals
    # (1/2) y0'P y0 (4.29-4.32), and each stage equals x'Qx + u^2 with u from 4.26.
    d = table_4_1_design(1)
    y = np.array([1.0, 0.0, -1.0])  # x0 = (1, 0), phi_0 = -C x0
    value = float(y @ d.P @ y)
    cost = 0.0
    for _ in range(2000):  # slowest pole 0.948: the tail after 2000 steps is < 1e-90
        v = float(-(d.K @ y)[0])
        x, phi = y[:2], y[2]
        s = float((d.C @ x)[0]) + phi
        u = -(float((d.C @ d.F @ x)[0]) + phi + v - d.r * s) / d.CG  # 4.26
        stage = float(y @ d.Q_bar @ y + 2 * (y @ d.H)[0] * v + d.R_bar[0, 0] * v**2)
        assert stage == pytest.approx(float(x @ d.Q @ x) + u**2, rel=1e-9, abs=1e-300)
        cost += stage
        y = d.F_bar @ y + d.G_bar[:, 0] * v
    assert cost == pytest.approx(value, rel=1e-12)


def test_scaling_c_and_epsilon_leaves_state_and_control_unchanged():
    # Controller 2 = controller 1 with C and eps times 0.1 (Table 4.1): the law 4.15 with the
    # optimal surface is invariant, so the text's claims (l. 4694-4699) that Controller 2
    # gives a smaller state deviation and a larger initial control cannot hold; only s
    # (and its band) scales by 0.1.
    r1, r2 = fig_4_1_to_4_9_rollout(1), fig_4_1_to_4_9_rollout(2)
    np.testing.assert_allclose(r2.x, r1.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r2.u, r1.u, rtol=0, atol=1e-11)
    np.testing.assert_allclose(r2.signal("s"), 0.1 * r1.signal("s"), rtol=0, atol=1e-14)
    d1, d2 = table_4_1_design(1), table_4_1_design(2)
    assert d2.band == pytest.approx(0.1 * d1.band, rel=1e-12)
    np.testing.assert_allclose(d2.K[0, :2], 0.1 * d1.K[0, :2], rtol=1e-10)


@pytest.mark.parametrize("i", sorted(CONTROLLERS))
def test_parameters_default_to_the_table_4_1_column(i):
    c, p = CONTROLLERS[i], defaults(parameters(i))
    assert (p["control_dt"], p["r"], p["epsilon"], (p["c1"], p["c2"])) == (c.T, c.r, c.epsilon, c.C)
    assert (p["x0.x1"], p["x0.x2"], p["Q11"], p["Q22"]) == (1.0, 0.0, 10.0, 10.0)
    law = controller_factory(DoubleIntegrator(), p)()
    d = table_4_1_design(i)
    assert law.control_dt == d.T and law.eps_T == d.epsilon * d.T


def test_controller_factory_designs_with_the_parameter_values():
    p = defaults(parameters(1))
    over = {**p, "control_dt": 0.02, "epsilon": 0.3, "Q11": 20.0}
    law = controller_factory(DoubleIntegrator(), over)()
    F, G, _ = sampled_pair(DoubleIntegrator(), 0.02)
    Q = np.diag([20.0, 10.0])
    d = odsmc_rate_bounded(F, G, (1.0, 1.0), T=0.02, r=0.5, epsilon=0.3, delta_d=DELTA_D_4_39, Q=Q)
    assert law.control_dt == 0.02 and law.eps_T == pytest.approx(0.3 * 0.02, rel=1e-15)
    assert (*law.Kx, law.Kphi) == tuple(d.K.ravel())


def test_reaching_steps_bound_is_eq_4_21():
    d = table_4_1_design(3)
    s0 = 0.01005  # s_1 of controller 3 (CG d_0)
    assert d.reaching_steps_bound(s0) == pytest.approx(
        np.log(d.band / s0) / np.log(d.r) + 1.0, rel=1e-12
    )
    assert d.reaching_steps_bound(0.5 * d.band) == 0.0


def _design_kwargs(**over):
    c = CONTROLLERS[1]
    F, G, _ = sampled_pair(DoubleIntegrator(), c.T)
    kw = dict(T=c.T, r=c.r, epsilon=c.epsilon, delta_d=DELTA_D_4_39, Q=Q_4_40)
    kw.update(over)
    return F, G, c.C, kw


@pytest.mark.parametrize(
    ("over", "match"),
    [
        ({"T": 0.0}, "T \\(sampling period\\) must be > 0"),
        ({"T": -0.05}, "T \\(sampling period\\) must be > 0"),
        ({"r": 1.0}, "r must satisfy 0 < r < 1"),
        ({"r": 0.0}, "r must satisfy 0 < r < 1"),
        ({"epsilon": 0.5}, "epsilon must exceed \\|CG\\| delta_d = 0.5125"),
        ({"delta_d": -1.0}, "delta_d must be > 0"),
        ({"Q": np.diag([10.0, -1.0])}, "Q must be positive semidefinite"),
    ],
)
def test_rate_bounded_design_refuses_bad_input(over, match):
    F, G, C, kw = _design_kwargs(**over)
    with pytest.raises(ValueError, match=match):
        odsmc_rate_bounded(F, G, C, **kw)


def test_rate_bounded_design_refuses_zero_cg_and_uncontrollable_pair():
    F, G, _, kw = _design_kwargs()
    g = np.asarray(G, dtype=float).ravel()
    # C orthogonal to the stored G: C G = g1 g0 - g0 g1 = 0 in exact arithmetic, and at most
    # an ulp of g0 g1 (1e-20) in floats, far below the bound n eps ||C|| ||G|| = 1.1e-18.
    with pytest.raises(ValueError, match="C G must be nonzero"):
        odsmc_rate_bounded(F, G, [g[1], -g[0]], **kw)
    # The printed numbers: C G = 0.00125 - 0.025 * 0.05 is 1.0e-19 off zero from the decimal
    # rounding of 0.025, 0.05 and G, 1/200 of the bound 2 eps ||C|| ||G|| = 2.2e-17.
    with pytest.raises(ValueError, match="C G must be nonzero"):
        odsmc_rate_bounded(F, G, [1.0, -0.025], **kw)
    with pytest.raises(ValueError, match="\\(F, G\\) is not controllable"):
        odsmc_rate_bounded(np.eye(2), [1.0, 0.0], [1.0, 1.0], **kw)


# ------------------------------------------------------------------- §4.3, eq. 4.87
def test_canonical_transform_of_eq_4_87_is_printed_n():
    N = controllable_canonical_transform(F_4_87, G_4_87)
    assert judge_printed(["10", "0", "12", "1"], N.ravel())  # l. 5445-5447
    F_hat = N @ F_4_87 @ np.linalg.inv(N)
    # Companion form: last row [-det F, trace F] (characteristic polynomial z^2 - 1.8z + 0.62).
    np.testing.assert_allclose(F_hat, [[0.0, 1.0], [-0.62, 1.8]], atol=1e-13)
    np.testing.assert_allclose(N @ G_4_87, [[0.0], [1.0]], atol=1e-15)


def test_canonical_transform_gives_companion_form_for_random_pairs():
    rng = np.random.default_rng(7)
    for n in (3, 4):
        F = rng.standard_normal((n, n))
        G = rng.standard_normal((n, 1))
        N = controllable_canonical_transform(F, G)
        F_hat = N @ F @ np.linalg.inv(N)
        np.testing.assert_allclose(F_hat[:-1], np.eye(n, k=1)[:-1], atol=1e-9)
        np.testing.assert_allclose(N @ G, np.eye(n)[:, -1:], atol=1e-9)
        # The free last row holds the characteristic polynomial's coefficients.
        np.testing.assert_allclose(np.poly(F)[1:][::-1], -F_hat[-1], rtol=1e-8, atol=1e-9)


def test_q_hat_k_and_c_star_match_printed():
    d = state_dependent_design()
    assert judge_printed(["14.41", "-12", "-12", "10"], d.Q_hat.ravel())  # l. 5463-5465
    assert judge_printed("-0.8315", d.K[0, 0])  # l. 5466
    assert judge_printed(["3.6855", "1"], d.C_star.ravel())  # l. 5468
    assert judge_printed(["1.2", "0.1", "-4.4226", "-0.3685"], d.Psi.ravel())  # eq. 4.88


def test_reduced_riccati_has_the_scalar_closed_form():
    # n = 2: W = 0, V = 1, so (4.70) is P = a^2 Q22 P / (P + Q22) + (Q11 - Q12^2/Q22) with
    # a = -Q12/Q22, i.e. P^2 + (Q22 - a^2 Q22 - c) P - c Q22 = 0, c = Q11 - Q12^2/Q22.
    d = state_dependent_design()
    Q11, Q12, Q22 = d.Q_hat[0, 0], d.Q_hat[0, 1], d.Q_hat[1, 1]
    a, c = -Q12 / Q22, Q11 - Q12**2 / Q22
    b = Q22 - a**2 * Q22 - c
    P = (-b + np.sqrt(b**2 + 4 * c * Q22)) / 2
    assert d.P_reduced[0, 0] == pytest.approx(P, rel=1e-12)
    assert d.K[0, 0] == pytest.approx(Q12 / (P + Q22), rel=1e-12)
    res = dare_residual(d.W, d.V, d.Q_hat[:1, :1], d.Q_hat[1:, 1:], d.P_reduced, d.Q_hat[:1, 1:])
    assert abs(res[0, 0]) < 1e-12


def test_psi_eigenvalues_are_zero_and_minus_k():
    # On s = 0, z_{k+1,1} = z_{k,2} = -K z_{k,1}; off it s_{k+1} = 0 (deadbeat).
    d = state_dependent_design()
    np.testing.assert_allclose(
        np.sort(np.linalg.eigvals(d.Psi).real), np.sort([0.0, -d.K[0, 0]]), atol=1e-12
    )


def test_lyapunov_solution_residual_vanishes():
    d = state_dependent_design()
    assert np.max(np.abs(discrete_lyapunov_residual(d.Psi, d.P))) < 1e-12 * np.max(np.abs(d.P))


def test_discrete_lyapunov_solution_solves_either_equation():
    d = state_dependent_design()
    for transposed in (False, True):
        P = discrete_lyapunov_solution(d.Psi, transposed=transposed)
        np.testing.assert_array_equal(P, P.T)  # bits: 0.5 (P + P') is symmetric exactly
        res = discrete_lyapunov_residual(d.Psi, P, transposed=transposed)
        assert np.max(np.abs(res)) < 1e-12 * np.max(np.abs(P))
    # Bits: the design stores this very call's result (same code path, same machine).
    np.testing.assert_array_equal(discrete_lyapunov_solution(d.Psi), d.P)
    # the transposed solution is MATLAB's dlyap(Psi, I)
    P_t = scipy.linalg.solve_discrete_lyapunov(d.Psi, np.eye(2))
    np.testing.assert_allclose(discrete_lyapunov_solution(d.Psi, transposed=True), P_t, rtol=1e-13)


def test_vertex_spectral_radius_is_the_worst_box_vertex():
    d = state_dependent_design()
    for q in (0.0, 0.1, d.q_bound):
        radii = [
            np.max(np.abs(np.linalg.eigvals(d.Psi + d.G @ (q * np.array([v])))))
            for v in itertools.product((-1.0, 1.0), repeat=2)
        ]
        # rel 1e-12: the same eigenvalues of the same matrices, by another call to LAPACK.
        assert vertex_spectral_radius(d.Psi, d.G, q) == pytest.approx(max(radii), rel=1e-12)
    assert vertex_spectral_radius(d.Psi, d.G, 0.0) < 1.0


def test_printed_p_solves_the_transposed_lyapunov_equation():
    # eq. 4.89 (l. 5485) is the solution of Psi P Psi' - P = -I, not of the stated
    # Psi'P Psi - P = -I: a thesis-error, pinned here.
    d = state_dependent_design()
    P_printed = np.array([[5.6973, -17.3119], [-17.3119, 64.8024]])
    # Rounding P to 4 decimals moves the residual by at most |Psi|^2 * 5e-5 * 4 ~ 4e-3.
    assert np.max(np.abs(discrete_lyapunov_residual(d.Psi, P_printed, transposed=True))) < 4e-3
    assert np.max(np.abs(discrete_lyapunov_residual(d.Psi, P_printed))) > 1000.0
    P_t = scipy.linalg.solve_discrete_lyapunov(d.Psi, np.eye(2))
    assert judge_printed(["5.6973", "-17.3119", "-17.3119", "64.8024"], P_t.ravel())
    assert judge_printed("0.1242", theorem_4_8_bound(P_t, d.G))  # eq. 4.90
    assert not judge_printed(["5.6973", "-17.3119", "-17.3119", "64.8024"], d.P.ravel())
    assert d.q_bound == pytest.approx(1.0 / np.sqrt(d.P[1, 1]), rel=1e-14)  # 0.8241


def test_theorem_4_8_formula_is_not_a_stability_certificate():
    # With the stated P the formula gives q = 0.8241, but a constant q at a vertex of the
    # box |q_i| <= 0.8241 makes Psi + G q' unstable: the proof (4.86) drops 2 x'Psi'P G d_k.
    d = state_dependent_design()
    q = d.q_bound
    radii = [
        np.max(np.abs(np.linalg.eigvals(d.Psi + d.G @ (q * np.array([v])))))
        for v in itertools.product((-1.0, 1.0), repeat=2)
    ]
    assert max(radii) > 1.03


def test_certified_box_bound_by_monte_carlo():
    # Below q_certified, x'Px decreases for every (x, q) in the box; just above it, the
    # worst vertex has an x along which it increases.
    d = state_dependent_design()
    qc = common_lyapunov_box_bound(d.Psi, d.G, d.P)
    assert qc == pytest.approx(d.q_certified, rel=1e-12)
    assert 0.1 < qc < d.q_bound  # certifies the example (q = 0.1), not the formula
    rng = np.random.default_rng(0)
    x = rng.standard_normal((20_000, 2))
    q = rng.uniform(-qc, qc, size=(20_000, 2))
    x_next = x @ d.Psi.T + (np.sum(q * x, axis=1)[:, None]) * d.G.T
    dV = np.einsum("ki,ij,kj->k", x_next, d.P, x_next) - np.einsum("ki,ij,kj->k", x, d.P, x)
    assert np.all(dV < 0.0)
    q_hi = 1.01 * qc
    worst = -np.inf
    for v in itertools.product((-1.0, 1.0), repeat=2):
        A = d.Psi + d.G @ (q_hi * np.array([v]))
        worst = max(worst, float(np.max(np.linalg.eigvalsh(A.T @ d.P @ A - d.P))))
    assert worst > 0.0


def test_printed_p_is_no_lyapunov_matrix_of_psi():
    d = state_dependent_design()
    P_printed = np.array([[5.6973, -17.3119], [-17.3119, 64.8024]])
    assert common_lyapunov_box_bound(d.Psi, d.G, P_printed) == 0.0


@pytest.mark.parametrize(
    ("over", "match"),
    [
        ({"r": -0.5}, "r must satisfy 0 < r < 1"),
        ({"r": 1.0}, "r must satisfy 0 < r < 1"),
        ({"M": 0.05}, "M must be >= the disturbance bound q=0.1"),
        ({"q": 0.0}, "q must be > 0"),
        ({"Q": np.diag([1.0, 0.0])}, "Q must be positive definite"),
    ],
)
def test_state_dependent_design_refuses_bad_input(over, match):
    kw = dict(r=0.5, M=0.1, q=0.1)
    Q = over.pop("Q", Q_4_87)
    kw.update(over)
    with pytest.raises(ValueError, match=match):
        odsmc_state_dependent(F_4_87, G_4_87, Q, **kw)


def test_state_dependent_design_refuses_uncontrollable_pair():
    with pytest.raises(ValueError, match="\\(F, G\\) is not controllable"):
        odsmc_state_dependent(np.diag([1.2, 0.6]), [0.0, 1.0], Q_4_87, r=0.5, M=0.1, q=0.1)


def test_negative_r_breaks_the_reaching_argument():
    # Why r > 0 is required (the text allows |r| < 1, r != 0): outside the layer,
    # s_{k+1} = r s_k - CG M sign(CG s_k) sum|x_i| (d = 0); for r < 0 both terms have the
    # same sign, so |s_{k+1}| > |r||s_k|, contradicting (4.53).
    d = state_dependent_design()
    x = np.array([1.0, 0.0])
    s = float((d.C_star @ x)[0])
    for r in (0.5, -0.5):
        s_next = r * s - abs(d.CG) * d.M * np.sign(d.CG * s) * np.sum(np.abs(x))
        if r > 0:
            assert abs(s_next) < abs(r) * abs(s)
        else:
            assert abs(s_next) > abs(r) * abs(s)
