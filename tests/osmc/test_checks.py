"""The conditioning helpers of osmc.design.checks against closed-form oracles."""

from __future__ import annotations

import numpy as np
import pytest

from osmc.design.checks import (
    EPS,
    check_controllable,
    check_nonzero_product,
    check_positive_definite,
    definiteness_tolerance,
    hurwitz_tolerance,
    is_hurwitz,
    is_schur,
    negligible_product,
    numerical_rank,
    product_rounding_bound,
)


# ------------------------------------------------------------- products near zero
def test_product_rounding_bound_is_inner_dimension_times_eps_times_the_norms():
    # rel 1e-15: the same product of norms formed in another order (and through a sqrt).
    c, g = np.array([[3.0, 4.0]]), np.array([[0.0], [2.0]])
    # k = 2, ||c|| = 5, ||g|| = 2
    assert product_rounding_bound(c, g) == pytest.approx(2 * EPS * 5.0 * 2.0, rel=1e-15)
    P = np.diag([2.0, 0.0])  # ||P||_F = 2; k = 2 + 2
    assert product_rounding_bound(g.T, P, g) == pytest.approx(4 * EPS * 8.0, rel=1e-15)
    a, b = np.array([1.0, 2.0, 2.0]), np.array([2.0, 1.0, 2.0])  # 1-D: k = 3, norms 3 and 3
    assert product_rounding_bound(a, b) == pytest.approx(3 * EPS * 9.0, rel=1e-15)


def test_a_product_zero_in_exact_arithmetic_is_judged_zero():
    # 0.1 * 0.3 - 0.3 * 0.1 + 0.03 - 0.03, or a value of 1e-17 standing for such rounding.
    c, g = np.array([0.1, -0.3]), np.array([0.3, 0.1])  # c . g = 0.03 - 0.03 = 0
    assert negligible_product(c @ g, c, g)
    assert negligible_product(1e-17, c, g)  # bound 2 eps ||c|| ||g|| = 4.4e-17
    assert negligible_product(-1e-17, c, g)
    assert negligible_product(0.0, np.zeros(2), g)  # an exactly zero factor: bound 0
    with pytest.raises(ValueError, match=r"C G must be nonzero, got C G = 1e-17"):
        check_nonzero_product("C G", 1e-17, c, g, detail=" for C=[0.1, -0.3]")


def test_a_product_of_relative_size_1e_8_is_not_zero():
    c, g = np.array([1.0, -1.0]), np.array([1.0, 1.0 - 1e-8])  # c . g = 1e-8
    value = float(c @ g)
    assert value == pytest.approx(1e-8, rel=1e-7)  # 1 - (1 - 1e-8): rounding of 1e-8 is 1e-16
    assert not negligible_product(value, c, g)
    assert check_nonzero_product("C G", value, c, g) == value


def test_a_rank_one_gram_chain_is_judged_zero_on_its_null_vector():
    # G'PG with P = v v' and G orthogonal to v: zero in exact arithmetic.
    v = np.array([1.0, 2.0, 3.0])
    P = np.outer(v, v)
    G = np.array([[3.0], [0.0], [-1.0]])
    value = float((G.T @ P @ G)[0, 0])
    assert abs(value) <= product_rounding_bound(G.T, P, G)
    with pytest.raises(ValueError, match="G'PG must be nonzero"):
        check_nonzero_product("G'PG", value, G.T, P, G)


# ------------------------------------------------------------------ numerical rank
def test_outer_product_plus_noise_has_numerical_rank_one():
    rng = np.random.default_rng(11)
    u, w = np.arange(1.0, 6.0), np.arange(1.0, 5.0)  # ||u w'|| = sqrt(55 * 30) = 40.6
    M = np.outer(u, w) + 1e-15 * rng.normal(size=(5, 4))
    # The noise's singular values are about 1e-15 (sqrt(5) + sqrt(4)) = 4.2e-15 at most, the
    # tolerance is 40.6 * 5 * eps = 4.5e-14.
    assert numerical_rank(M) == 1
    assert numerical_rank(np.outer(u, w)) == 1
    assert numerical_rank(M + 1e-6 * np.eye(5, 4)) == 4  # a clear second direction
    assert numerical_rank(np.zeros((3, 3))) == 0
    assert numerical_rank(np.eye(3)) == 3


def test_numerical_rank_takes_a_stated_relative_tolerance():
    M = np.diag([1.0, 1e-10])
    assert numerical_rank(M) == 2  # 1e-10 > 2 eps
    assert numerical_rank(M, rtol=1e-9) == 1


def test_check_controllable_uses_the_stated_tolerance():
    A = np.diag([1.0, 1.0 + 1e-12])  # two modes 1e-12 apart: rank 2 by eps, 1 by 1e-9
    B = np.array([[1.0], [1.0]])
    with pytest.raises(ValueError, match="not controllable: controllability matrix rank 1"):
        check_controllable(A, B)
    check_controllable(A, B, rtol=1e-14)


# --------------------------------------------------------------------- definiteness
def test_definiteness_tolerance_is_n_eps_times_the_largest_eigenvalue():
    # rel 1e-15: the same product formed in another order.
    assert definiteness_tolerance([-4.0, 1.0, 2.0]) == pytest.approx(3 * EPS * 4.0, rel=1e-15)
    assert definiteness_tolerance([1.0, 2.0], rtol=1e-9) == pytest.approx(2e-9, rel=1e-15)


def test_positive_definite_refuses_a_singular_matrix_with_rounding_of_either_sign():
    # v v' + w w' in R^3 is singular; shifted by +-1e-16 along its null vector it is still
    # singular to working precision (the tolerance is 3 eps * 2 = 1.3e-15).
    v, w = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    null = np.array([0.0, 0.0, 1.0])
    for shift in (-1e-16, 0.0, 1e-16):
        M = 2.0 * np.outer(v, v) + np.outer(w, w) + shift * np.outer(null, null)
        with pytest.raises(ValueError, match="M must be positive definite"):
            check_positive_definite("M", M)
    ok = check_positive_definite("M", np.diag([2.0, 1.0, 1e-8]))
    assert np.array_equal(ok, np.diag([2.0, 1.0, 1e-8]))  # symmetrised: 0.5 (M + M') is M
    with pytest.raises(ValueError, match="positive definite"):
        check_positive_definite("M", np.diag([2.0, 1.0, 1e-8]), rtol=1e-6)


# ------------------------------------------------------------------------ stability
def test_hurwitz_refuses_an_eigenvalue_of_rounding_size():
    A = np.array([[-1.0, 1.0], [0.0, 0.0]])  # eigenvalues -1 and 0
    tol = hurwitz_tolerance(A)
    assert tol == pytest.approx(2 * EPS * np.sqrt(2.0), rel=1e-15)  # n eps ||A||_F
    for lam in (-1e-17, 0.0, 1e-17):
        assert not is_hurwitz(A, np.array([-1.0, lam]))
    assert not is_hurwitz(A)
    assert is_hurwitz(np.array([[-1.0, 1.0], [0.0, -1e-8]]))
    assert is_hurwitz(A, np.array([-1.0, -1e-8]))


def test_schur_refuses_an_eigenvalue_of_rounding_size_off_the_unit_circle():
    F = np.array([[0.5, 1.0], [0.0, 1.0]])  # eigenvalues 0.5 and 1
    assert not is_schur(F)
    assert not is_schur(F, np.array([0.5, 1.0 - 1e-16]))
    assert is_schur(np.array([[0.5, 1.0], [0.0, 1.0 - 1e-8]]))
