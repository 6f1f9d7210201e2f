"""§3.5 / §3.6.3: the SDRE factorisation and its online solution (3.60-3.69, 3.101-3.104)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osmc.controllers.nonlinear_surface import SdreSurfaceRate
from osmc.design.hjb_series import osmc_hjb_series
from osmc.design.lqr import lqr
from osmc.design.nonlinear_osmc import nonlinear_osmc_problem
from osmc.design.sdre import (
    chain2_riccati,
    osmc_sdre,
    sdre_closed_form,
    sdre_matrices,
    sdre_rate,
    sdre_residual,
    sdre_solve,
)
from osmc.systems.inverted_pendulum import InvertedPendulum

Q_3_73 = np.diag([1.0, 10.0])


def _problem(plant=None):
    plant = plant or InvertedPendulum()
    return nonlinear_osmc_problem(plant, c=[1.0], M=5.0, epsilon=0.1, Q=Q_3_73)


@pytest.fixture(scope="module")
def design():
    return osmc_sdre(_problem())


def _states(n=25, seed=4):
    return np.random.default_rng(seed).uniform([-3.0, -3.0], [3.0, 3.0], size=(n, 2))


def test_sdre_matrices_are_eq_3_104(design):
    for x in _states(5):
        A, B, Qz, Nz = sdre_matrices(design, x)
        mu = 50.0 + 10.0 * math.sin(x[0]) / x[0]  # 50 + 10 sinc(x1/pi), 3.102
        assert A == pytest.approx(np.array([[0, 1, 0], [-50, -51, -50], [0, 0, 0]]), abs=0)
        assert B[:, 0] == pytest.approx([0.0, -1.0, 1.0], abs=0)
        assert Nz[:, 0] == pytest.approx([mu, 41.0, 50.0], rel=1e-14)
        expected = [[1 + mu**2, 41 * mu, 50 * mu], [41 * mu, 1691, 2050], [50 * mu, 2050, 2500]]
        assert Qz == pytest.approx(np.array(expected), rel=1e-14)


def test_sdre_at_zero_equals_lqr(design):
    hjb2 = osmc_hjb_series(design.problem, 2)
    A2, B2 = InvertedPendulum().linearization()
    lq = lqr(A2, B2, Q_3_73, [[1.0]])
    for Pi in (sdre_solve(design, [0.0, 0.0]), sdre_closed_form(design, [0.0, 0.0])):
        assert Pi[:2, :2] == pytest.approx(lq.P, rel=1e-9)
        assert Pi == pytest.approx(hjb2.P_bar, rel=1e-9, abs=1e-9)
    # The law at x = 0 ... small x equals the linear OSMC v = -fbar1 - B'P_bar z.
    z = np.array([1e-4, -2e-4, 3e-5])
    v_lin = -(hjb2.fbar.coefficients(1) @ z) - design.B[:, 0] @ hjb2.P_bar @ z
    assert sdre_rate(design, z[:2], z[2]) == pytest.approx(v_lin, rel=1e-6)


def test_closed_form_solves_eq_3_104_and_equals_the_numerical_solution(design):
    for x in _states():
        Pi = sdre_closed_form(design, x)
        A, B, Qz, Nz = sdre_matrices(design, x)
        assert np.abs(sdre_residual(A, B, Qz, Nz, Pi)).max() < 1e-8 * np.abs(Qz).max()
        assert Pi == pytest.approx(sdre_solve(design, x), rel=1e-8, abs=1e-8)
        # Stabilising: A - B N' - B B' Pi is Hurwitz.
        assert np.all(np.linalg.eigvals(A - B @ Nz.T - B @ B.T @ Pi).real < 0)


def test_chain2_riccati_solves_the_two_state_equation():
    rng = np.random.default_rng(5)
    for k1, k2, q11, q12, q22 in rng.normal(size=(20, 5)) * [10, 10, 1, 0.2, 3]:
        q11, q22 = abs(q11) + 0.1, abs(q22) + 1.0
        p11, p12, p22 = chain2_riccati(k1, k2, q11, q12, q22)
        P = np.array([[p11, p12], [p12, p22]])
        A = np.array([[0.0, 1.0], [k1, k2]])
        Q = np.array([[q11, q12], [q12, q22]])
        B = np.array([[0.0], [1.0]])
        res = P @ A + A.T @ P + Q - P @ B @ B.T @ P
        assert np.abs(res).max() < 1e-9 * max(1.0, np.abs(P).max())
        assert np.all(np.linalg.eigvals(A - B @ B.T @ P).real < 0)
    with pytest.raises(ValueError, match="no stabilising"):
        chain2_riccati(0.0, -1.0, 0.0, 0.0, 1.0)


def test_online_law_solvers_agree(design):
    rate = SdreSurfaceRate(design)  # the compiled closed form against scipy's CARE
    rng = np.random.default_rng(6)
    for x1, x2, phi in rng.normal(size=(20, 3)):
        assert rate(0.0, (x1, x2), phi) == pytest.approx(
            rate.care_value(0.0, (x1, x2), phi), rel=1e-8, abs=1e-8
        )


def test_sdre_plant_input_is_phi_free_state_feedback(design):
    """u = -(fbar + v) = -(p12 x1 + p22 x2): the SDRE control of the original problem."""
    rate = SdreSurfaceRate(design)
    problem = design.problem
    x = (0.9, -0.4)
    k1, k2 = InvertedPendulum().drift_factor(x)
    _, p12, p22 = chain2_riccati(k1, k2, 1.0, 0.0, 10.0)
    for phi in (-1.0, 0.0, 2.0):
        u = problem.control((*x, phi), rate(0.0, x, phi))
        assert u == pytest.approx(-(p12 * x[0] + p22 * x[1]), rel=1e-12)


def test_sdre_solution_depends_on_the_factorisation_contrary_to_theorem_3_6(design):
    """Pins the finding: f = (K + K0) x with K0 x = 0 changes A - B N' but not Q - N N', so
    the SDRE solution (and v*) change; Lemma 3.5's 'same generalized SDRE' is false."""
    x, phi = (0.8, -0.5), 0.2
    K0 = (3.0 * x[1], -3.0 * x[0])
    _, _, Q1, N1 = sdre_matrices(design, x)
    _, _, Q2, N2 = sdre_matrices(design, x, K_extra=K0)
    z = np.array([*x, phi])
    assert z @ Q1 @ z == pytest.approx(z @ Q2 @ z) and N1[:, 0] @ z == pytest.approx(N2[:, 0] @ z)
    assert (Q1 - N1 @ N1.T) == pytest.approx(Q2 - N2 @ N2.T, abs=1e-9)
    v1, v2 = sdre_rate(design, x, phi), sdre_rate(design, x, phi, K_extra=K0)
    assert abs(v1 - v2) > 1.0  # -23.32 vs -25.43
    with pytest.raises(ValueError, match=r"K_extra \. x = 0"):
        sdre_matrices(design, x, K_extra=(1.0, 1.0))


def test_sdre_design_refuses_a_wrong_factorisation():
    class WrongFactor(InvertedPendulum):
        def drift_factor(self, x):
            return (10.0, -10.0)  # 10 x1 - 10 x2 != 10 sin x1 - 10 x2

    with pytest.raises(ValueError, match=r"K\(x\) x = f\(x\)"):
        osmc_sdre(_problem(WrongFactor()))
