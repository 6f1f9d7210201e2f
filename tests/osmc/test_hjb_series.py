"""§3.3 / §3.6.1: the HJB power series (eqs 3.10-3.22, 3.80-3.94) and its polynomials."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osmc.design.hjb_series import hjb_residual, hjb_series, osmc_hjb_series
from osmc.design.lqr import lqr, riccati_residual
from osmc.design.nonlinear_osmc import nonlinear_osmc_problem
from osmc.design.polynomial import Polynomial, evaluate_packed, monomials
from osmc.published import judge_printed
from osmc.systems.inverted_pendulum import InvertedPendulum

Q_3_73 = np.diag([1.0, 10.0])  # eq. 3.73


def _problem(plant=None):
    plant = plant or InvertedPendulum()
    # c1 = 1, M = 5, eps = 0.1 (l. 3743)
    return nonlinear_osmc_problem(plant, c=[1.0], M=5.0, epsilon=0.1, Q=Q_3_73)


@pytest.fixture(scope="module")
def design5():
    return osmc_hjb_series(_problem(), 5)


class _QuadraticDriftPendulum(InvertedPendulum):
    """f = 10 sin x1 - 10 x2 + 3 x1^2: not odd, so every J_l is nonzero (test plant)."""

    def drift(self, x):
        return super().drift(x) + 3.0 * x[0] ** 2

    def drift_series(self, degree):
        return super().drift_series(degree) + Polynomial.from_dict(2, {(2, 0): 3.0})


# ---------------------------------------------------------------------- polynomials
def test_polynomial_algebra_matches_pointwise_arithmetic():
    rng = np.random.default_rng(0)
    p = Polynomial.from_dict(3, {(2, 0, 1): 1.5, (0, 1, 0): -2.0, (1, 1, 1): 0.25})
    q = Polynomial.linear([1.0, -3.0, 0.5]) + Polynomial.quadratic(np.diag([1.0, 2.0, 3.0]))
    for z in rng.normal(size=(5, 3)):
        assert (p * q)(z) == pytest.approx(p(z) * q(z), rel=1e-12)
        assert (p - q)(z) == pytest.approx(p(z) - q(z), rel=1e-12, abs=1e-12)
        h = 1e-6
        e0 = np.array([h, 0.0, 0.0])
        assert p.diff(0)(z) == pytest.approx((p(z + e0) - p(z - e0)) / (2 * h), rel=1e-7)
        assert evaluate_packed(np.array(p.packed()), z[:2].copy(), z[2]) == pytest.approx(
            p(z), rel=1e-15
        )
    assert p.evaluate(rng.normal(size=(4, 3))).shape == (4,)
    assert len(monomials(3, 4)) == math.comb(6, 2)


def test_polynomial_refuses_mixed_variable_counts():
    with pytest.raises(ValueError, match="do not mix"):
        Polynomial.linear([1.0, 2.0]) + Polynomial.linear([1.0, 2.0, 3.0])


# ------------------------------------------------------------------ order 2 (3.87)
def test_hjb_series_order2_equals_riccati(design5):
    d2 = osmc_hjb_series(_problem(), 2)
    # The same P_bar solves (3.87): zero residual, equal to the order-5 design's J2.
    assert np.abs(riccati_residual(d2.A_bar, d2.B, d2.Q2, np.eye(1), d2.P_bar)).max() < 1e-10
    assert d2.P_bar == pytest.approx(design5.P_bar, abs=1e-12)
    # It is the LQR of the linearised pendulum x1' = x2, x2' = 10 x1 - 10 x2 + u (x3 drops out).
    A2, B2 = InvertedPendulum().linearization()
    assert d2.P_bar[:2, :2] == pytest.approx(lqr(A2, B2, Q_3_73, [[1.0]]).P, rel=1e-10)
    assert np.abs(d2.P_bar[2]).max() < 1e-12
    assert np.all(np.linalg.eigvals(d2.A_hat).real < 0)


def test_abar_and_fbar1_are_eqs_3_80_3_82(design5):
    assert design5.fbar.coefficients(1) == pytest.approx([60.0, 41.0, 50.0], abs=1e-12)
    expected = [[0, 1, 0], [10, -10, 0], [-60, -41, -50]]
    assert design5.A_bar == pytest.approx(np.array(expected, dtype=float), abs=1e-12)


def test_P_bar_and_P_print_as_eq_3_88(design5):
    Pb = design5.P_bar
    assert judge_printed(["223.1263", "20.0499", "2.2515"], [Pb[0, 0], Pb[0, 1], Pb[1, 1]])
    P = design5.P
    assert judge_printed(["40.0998", "4.5030"], [P[0, 1], P[1, 1]])
    # Printed P11 = 446.2526 is 2 x the rounded 223.1263; 2 P_bar11 rounds to 446.2525.
    assert not judge_printed("446.2526", P[0, 0])
    assert judge_printed("446.2525", P[0, 0])


def test_J2_x1x2_coefficient_of_eq_3_89_is_a_typo(design5):
    J2 = design5.term(2)
    assert judge_printed("223.1263", J2.coefficient((2, 0, 0)))
    assert judge_printed("2.2515", J2.coefficient((0, 2, 0)))
    c12 = J2.coefficient((1, 1, 0))
    assert c12 == pytest.approx(2 * design5.P_bar[0, 1], rel=1e-14)
    assert judge_printed("40.0998", c12) and not judge_printed("40.0988", c12)


# ------------------------------------------------------------- higher orders (3.15)
def test_J3_and_J5_vanish_and_J4_prints_as_eq_3_91(design5):
    for k in (3, 5):
        assert max((abs(c) for _, c in design5.term(k).terms), default=0.0) < 1e-12
    J4 = design5.term(4)
    printed = {
        (3, 1, 0): "-6.6501",
        (2, 2, 0): "-0.7642",
        (1, 3, 0): "-0.0407",
        (0, 4, 0): "-0.0008",
    }
    for e, p in printed.items():
        assert judge_printed(p, J4.coefficient(e)), e
    # x1^4: the unique solution is -22.332088, printed -22.3320 (rounds to -22.3321).
    c = J4.coefficient((4, 0, 0))
    assert c == pytest.approx(-22.3320876, abs=5e-8)
    assert not judge_printed("-22.3320", c) and judge_printed("-22.3321", c)


def test_no_Ji_involves_x3_as_the_remark_says(design5):
    biggest = max(abs(c) for t in design5.terms for _, c in t.terms)
    x3 = max((abs(c) for t in design5.terms for e, c in t.terms if e[2] > 0), default=0.0)
    assert x3 < 1e-14 * biggest


def test_v_star_prints_as_eq_3_94(design5):
    fb = design5.feedback()  # v* + fbar = -(1/2) B' dJ5/dz
    for e, p in {
        (1, 0, 0): "20.0499",
        (0, 1, 0): "2.2515",
        (3, 0, 0): "-3.3251",
        (2, 1, 0): "-0.7642",
    }.items():
        assert judge_printed(p, fb.coefficient(e)), e
    # Printed -0.0611 and -0.0016 are the derivatives of the rounded J4 (1.5 x 0.0407 and
    # 2 x 0.0008); the exact ones round to -0.0610 and -0.0017.
    assert fb.coefficient((1, 2, 0)) == pytest.approx(1.5 * design5.term(4).coefficient((1, 3, 0)))
    assert judge_printed("-0.0610", fb.coefficient((1, 2, 0)))
    assert judge_printed("-0.0017", fb.coefficient((0, 3, 0)))
    assert 1.5 * -0.0407 == pytest.approx(-0.06105) and 2 * -0.0008 == pytest.approx(-0.0016)
    # v* itself keeps fbar exact (10 sin x1, l. 3836).
    z = (0.4, -0.2, 0.1)
    fbar = 10 * math.sin(0.4) + 50 * 0.4 + 41 * -0.2 + 50 * 0.1
    assert design5.v_star(z) == pytest.approx(-fbar + fb(z), rel=1e-13)


def test_hjb_residual_vanishes_order_by_order_in_its_taylor_coefficients():
    """With fbar and L as polynomials, the residual of (3.12) has no term of degree <= l."""
    for plant in (InvertedPendulum(), _QuadraticDriftPendulum()):
        for order in (2, 3, 4, 5, 6):
            d = osmc_hjb_series(_problem(plant), order)
            b = d.B[:, 0]
            field = [Polynomial.linear(d.A[i]) - d.fbar.scale(float(b[i])) for i in range(3)]
            BJ = d.value.directional(b)
            drift_part = d.value.along(field)
            residual = drift_part + d.L - (BJ * BJ).scale(0.25)
            assert residual.min_degree >= 2
            scale = max(abs(c) for _, c in drift_part.terms)  # size of the cancelling terms
            low = [abs(c) for e, c in residual.terms if sum(e) <= order]
            assert max(low, default=0.0) < 1e-10 * scale, (type(plant).__name__, order)


@pytest.mark.parametrize(
    ("plant", "orders_and_exponents"),
    [
        # odd f, even L: J_odd = 0, so truncating at l leaves the next *even* degree.
        (InvertedPendulum(), [(2, 4), (3, 4), (4, 6), (5, 6), (6, 8)]),
        # f with an x1^2 term: the residual of J^l is exactly O(|z|^(l+1)).
        (_QuadraticDriftPendulum(), [(2, 3), (3, 4), (4, 5), (5, 6)]),
    ],
    ids=["pendulum", "quadratic-drift"],
)
def test_hjb_residual_scales_as_the_first_neglected_degree(plant, orders_and_exponents):
    rng = np.random.default_rng(1)
    directions = rng.normal(size=(3, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    hs = np.array([0.2, 0.1, 0.05])
    for order, expected in orders_and_exponents:
        d = osmc_hjb_series(_problem(plant), order)
        assert expected >= order + 1
        for u in directions:
            r = np.array([abs(hjb_residual(d, h * u)) for h in hs])
            slopes = np.log2(r[:-1] / r[1:])
            assert slopes == pytest.approx(expected, abs=0.35), (order, slopes)


def test_J5_is_positive_on_the_region_the_pendulum_visits(design5):
    x1, x2 = np.meshgrid(np.linspace(-1.6, 1.6, 41), np.linspace(-1.5, 1.5, 41))
    Z = np.column_stack([x1.ravel(), x2.ravel(), np.zeros(x1.size)])
    Z = Z[np.linalg.norm(Z, axis=1) > 0]
    assert np.min(design5.value.evaluate(Z)) > 0.0


# -------------------------------------------------------------------- bad input
def test_hjb_series_refuses_bad_input():
    problem = _problem()
    with pytest.raises(ValueError, match="order must be an integer >= 2"):
        osmc_hjb_series(problem, 1)
    with pytest.raises(ValueError, match="order must be an integer >= 2"):
        osmc_hjb_series(problem, 2.5)
    A, B = problem.A, problem.B
    fbar, L = problem.fbar_series(3), problem.L_series()
    with pytest.raises(ValueError, match=r"fbar\(0\) must be 0"):
        hjb_series(A, B, fbar + Polynomial.from_dict(3, {(0, 0, 0): 1.0}), L, 3)
    with pytest.raises(ValueError, match="no constant or linear terms"):
        hjb_series(A, B, fbar, L + Polynomial.linear([1.0, 0.0, 0.0]), 3)
    indefinite = Polynomial.quadratic(np.diag([1.0, -10.0, 0.0]))
    with pytest.raises(ValueError, match="positive semidefinite"):
        hjb_series(A, B, fbar, indefinite, 3)
    with pytest.raises(ValueError, match="Q must be positive semidefinite"):
        nonlinear_osmc_problem(
            InvertedPendulum(), c=[1.0], M=5.0, epsilon=0.1, Q=np.diag([1.0, -1.0])
        )
    with pytest.raises(ValueError, match="variables"):
        hjb_series(A, B, Polynomial.linear([1.0, 2.0]), L, 3)
