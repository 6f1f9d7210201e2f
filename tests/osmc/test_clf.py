"""§3.4 / §3.6.2: the CLF from the Lyapunov equation and Sontag's formula (3.29-3.48,
3.95-3.100)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osmc.controllers.nonlinear_surface import SontagSurfaceRate
from osmc.design.clf import (
    _corner_threshold,
    clf_design,
    continuous_lyapunov_residual,
    lyapunov_family,
    osmc_clf,
    sontag_formula,
)
from osmc.design.nonlinear_osmc import nonlinear_osmc_problem
from osmc.published import judge_printed
from osmc.systems.inverted_pendulum import InvertedPendulum

H_3_95 = [1.0, 3.0, 1.0]  # eq. 3.95
P33 = 10.0  # l. 3967


def _problem(c1=1.0, M=5.0, epsilon=0.1):
    return nonlinear_osmc_problem(
        InvertedPendulum(), c=[c1], M=M, epsilon=epsilon, Q=np.diag([1.0, 10.0])
    )


@pytest.fixture(scope="module")
def design():
    return osmc_clf(_problem(), H_3_95, P33)


def test_lyapunov_solution_prints_as_eq_3_97_and_solves_the_equation(design):
    P = design.P
    assert np.abs(continuous_lyapunov_residual(design.A, design.H, P)).max() < 1e-12
    printed = ["1.93", "0.01", "1.93", "0.0884", "0.01", "10"]
    ours = [P[0, 0], P[0, 1], P[0, 2], P[1, 1], P[1, 2], P[2, 2]]
    assert judge_printed(printed, ours)
    # The six scalar equations of l. 3947-3957, with their closed-form solution.
    p11, p12, p13, p22, p23 = P[0, 0], P[0, 1], P[0, 2], P[1, 1], P[1, 2]
    assert -100 * p12 == pytest.approx(-1.0)
    assert p11 - 51 * p12 - 50 * p22 == pytest.approx(-3.0)
    assert -50 * p12 - 50 * p23 == pytest.approx(-1.0)
    assert 2 * (p12 - 51 * p22) == pytest.approx(-9.0)
    assert -50 * p22 + p13 - 51 * p23 == pytest.approx(-3.0)
    assert -100 * p23 == pytest.approx(-1.0)
    assert p22 == pytest.approx(4.51 / 51, rel=1e-13)
    assert p11 == pytest.approx(p13) and p11 == pytest.approx(-3 + 0.51 + 50 * 4.51 / 51)


def test_p33_is_free(design):
    P0, E = lyapunov_family(design.A, design.H)
    for p in (0.0, 3.0, 100.0):
        assert np.abs(continuous_lyapunov_residual(design.A, design.H, P0 + p * E)).max() < 1e-12
    assert E[2, 2] == 1.0 and np.count_nonzero(E) == 1


def test_p33_bound_of_eq_3_96_is_wrong(design):
    # P > 0 exactly for p33 > p11 (rows 1 and 3 coincide at p33 = p11).
    p_min = design.p_free_min
    assert p_min == pytest.approx(design.P[0, 0], rel=1e-12)
    P_at = design.P + (p_min - P33) * np.diag([0.0, 0.0, 1.0])
    assert abs(np.linalg.det(P_at)) < 1e-12
    above = design.P + (p_min + 1e-6 - P33) * np.diag([0.0, 0.0, 1.0])
    assert np.min(np.linalg.eigvalsh(above)) > 0
    # The printed bound 1.9302 admits p33 = 1.931, where P is indefinite.
    bad = design.P + (1.931 - P33) * np.diag([0.0, 0.0, 1.0])
    assert np.min(np.linalg.eigvalsh(bad)) < 0
    assert not judge_printed("1.9302", p_min)
    # With the rounded entries of 3.97 the bound is 1.9300, not 1.9302 either.
    Pr = np.array([[1.93, 0.01, 1.93], [0.01, 0.0884, 0.01], [1.93, 0.01, 0.0]])
    r = Pr[:2, 2]
    assert r @ np.linalg.solve(Pr[:2, :2], r) == pytest.approx(1.93, abs=1e-12)


def test_clf_matrix_prints_as_eq_3_98(design):
    Pc = design.P_cal
    assert Pc == pytest.approx(design.P + 0.5 * np.ones((3, 3)), abs=1e-15)
    printed = ["2.43", "0.51", "2.43", "0.5884", "0.51", "10.50"]
    assert judge_printed(printed, [Pc[0, 0], Pc[0, 1], Pc[0, 2], Pc[1, 1], Pc[1, 2], Pc[2, 2]])
    assert np.min(np.linalg.eigvalsh(Pc)) > 0


def test_theorem_3_4_independence_holds(design):
    rows = np.vstack([design.B.T @ design.P, design.H, design.C])
    assert abs(np.linalg.det(rows)) > 0.1
    assert design.independence[-1] == pytest.approx(np.linalg.svd(rows, compute_uv=False)[-1])


def test_sontag_formula_makes_V_decrease_on_random_states(design):
    """V' = a + b v = -sqrt(a^2 + Lcal b^2) < 0 along z' = A z + B v (3.41, 3.100)."""
    rate = SontagSurfaceRate(design)
    problem = design.problem
    rng = np.random.default_rng(2)
    for z in rng.normal(scale=[1.0, 2.0, 1.5], size=(300, 3)):
        v = rate(0.0, (z[0], z[1]), z[2])
        a, b = design.lie_derivatives(z)
        Vdot = float(2 * z @ design.P_cal @ (design.A @ z + design.B[:, 0] * v))
        assert Vdot < 0.0
        assert Vdot == pytest.approx(-math.sqrt(a * a + problem.L_cal(z) * b * b), rel=1e-9)
    # On B'Pz = 0 (b = 0) the formula gives v = 0 and V' = a < 0 (the CLF property).
    z = np.linalg.svd((design.P_cal @ design.B).T)[2][-1]
    a, b = design.lie_derivatives(z)
    assert abs(b) < 1e-12 and a < 0.0


def test_sontag_formula_stable_form_equals_the_printed_form():
    rng = np.random.default_rng(3)
    for a, b, q in rng.normal(size=(200, 3)) * [5.0, 2.0, 1.0]:
        q = abs(q) + 0.1
        printed = -(a + math.sqrt(a * a + q * b * b)) / b
        assert sontag_formula(a, b, q) == pytest.approx(printed, rel=1e-9, abs=1e-12)
    assert sontag_formula(-1.0, 0.0, 2.0) == 0.0
    assert abs(sontag_formula(-1.0, 1e-12, 2.0)) < 1e-11  # continuous at b = 0 when a < 0


def test_clf_refuses_bad_input():
    problem = _problem()
    with pytest.raises(ValueError, match="null direction"):
        osmc_clf(problem, [1.0, 0.0, 0.0], P33)  # H u0 != 0 with u0 = (1, 0, -1)
    with pytest.raises(ValueError, match="positive semidefinite"):
        osmc_clf(problem, H_3_95, 1.0)
    # H = C: the rows H and C are equal bit for bit, so the rank test fires on every machine;
    # it runs before the definiteness tests, to which H = C is a singular leading block of P0
    # (an eigenvalue that is rounding, +-3e-16).
    with pytest.raises(ValueError, match="linearly independent"):
        osmc_clf(problem, [1.0, 1.0, 1.0], P33)
    with pytest.raises(ValueError, match="distinct eigenvalues"):
        osmc_clf(_problem(c1=50.0), H_3_95, P33)  # c1 = eta = 50 (l. 3150)
    with pytest.raises(ValueError, match="exactly one eigenvalue at 0"):
        clf_design(np.diag([-1.0, -2.0, -3.0]), [0.0, -1.0, 1.0], [1.0, 1.0, 1.0], H_3_95, P33)
    with pytest.raises(ValueError, match="epsilon must be > 0"):
        _problem(epsilon=0.0)
    with pytest.raises(ValueError, match="M must not be below"):
        nonlinear_osmc_problem(
            InvertedPendulum(), c=[1.0], M=4.0, epsilon=0.1, Q=np.eye(2), xi_bound=5.0
        )


@pytest.mark.parametrize("noise", [-3.3e-16, 0.0, 3.7e-16])
def test_singular_leading_block_is_refused_whatever_the_rounding(noise):
    # H = C gives P0 = [[.01, .01, .01], [.01, .01, .01], [.01, .01, 0]] (lyapunov_family):
    # its leading block is singular in exact arithmetic, and its smallest eigenvalue comes
    # out as rounding of either sign. Shifted by +-3e-16 along the null direction (the
    # values two machines gave), the block is refused the same way.
    P0, _ = lyapunov_family(_problem().A, [1.0, 1.0, 1.0])
    np.testing.assert_allclose(P0, [[0.01] * 3, [0.01] * 3, [0.01, 0.01, 0.0]], atol=1e-15)
    w = np.array([1.0, -1.0, 0.0]) / math.sqrt(2.0)
    with pytest.raises(ValueError, match="no corner entry makes P positive definite"):
        _corner_threshold(P0 + noise * np.outer(w, w), "P")
    # A clearly definite block (the design's P0, smallest eigenvalue 0.088) passes.
    P0_design, _ = lyapunov_family(_problem().A, H_3_95)
    assert _corner_threshold(P0_design, "P") == pytest.approx(P0_design[0, 0], rel=1e-9)
