"""The HJB equation solved as a power series, order by order (§3.3, eqs 3.10-3.22).

Problem (3.8)-(3.9): minimise ∫ (L + fbar^2 + 2 fbar v + v^2) dt subject to z' = A z + B v.
Minimising the Hamiltonian gives (3.11) v* = -fbar - (1/2) B' ∂J/∂z and the HJB equation

    (∂J/∂z)' (A z - B fbar) + L - (1/4) (B' ∂J/∂z)^2 = 0                          (3.12)

With J = J2 + J3 + ..., fbar = fbar1 + fbar2 + ..., L = L2 + L3 + ... (subscript = total
degree), the degree-2 part (3.13) is the Riccati equation (3.87)

    Pbar Abar + Abar' Pbar + Q2 - Pbar B B' Pbar = 0,   Abar = A - B F1  (3.81-3.82)

for J2 = z' Pbar z = (1/2) z' P z (P = 2 Pbar, eq. 3.88), fbar1 = F1 z, L2 = z' Q2 z; it
is the LQR problem (3.16)-(3.19) and the stabilising solution is the one meant (3.20).
The degree-l part (3.15), l >= 3, is linear in the unknown J_l:

    (∂J_l/∂z)' Ahat z = sum_{i=2}^{l-1} (B'∂J_i/∂z) fbar_{l-i+1} - L_l
                        + (1/4) sum_{i=3}^{l-1} (B'∂J_i/∂z)(B'∂J_{l-i+2}/∂z)

with Ahat = Abar - B B' Pbar (3.20). The operator J ↦ ∇J · Ahat z on homogeneous
polynomials of degree l has the eigenvalues sum_k lambda_{i_k} (l eigenvalues of Ahat with
repetition), all in the open left half plane, so each J_l is unique; it is solved here as a
dense linear system in the monomial basis (C(l + N - 1, N - 1) unknowns).

The l-th order approximation J^l = J2 + ... + J_l (3.21) gives the control (3.22)
v* = -fbar - (1/2) B' ∂J^l/∂z; the control law keeps fbar exact (3.94 keeps 10 sin x1).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from osmc.design.checks import (
    as_matrix,
    check_positive_semidefinite,
    check_stabilizable,
    is_hurwitz,
)
from osmc.design.nonlinear_osmc import NonlinearOsmcProblem
from osmc.design.polynomial import Polynomial, monomials

__all__ = [
    "HjbSeriesDesign",
    "hjb_residual",
    "hjb_series",
    "osmc_hjb_series",
]


@dataclass(frozen=True)
class HjbSeriesDesign:
    """The power-series solution J^l of (3.12) to order ``order``.

    Attributes:
        order: l of (3.21) (>= 2).
        A, B: the linear system (3.8), (N, N) and (N, 1).
        fbar, L: the polynomials used (fbar up to degree ``order``, L up to ``order``).
        A_bar: A - B F1 (3.82); Q2: the quadratic weight of L2 (3.83).
        P_bar: the stabilising Riccati solution of (3.87), J2 = z' P_bar z.
        P: 2 P_bar, the matrix of J2 = (1/2) z' P z (the second matrix of 3.88).
        A_hat: A_bar - B B' P_bar, the linearised closed loop (3.20).
        terms: (J2, J3, ..., J_order) as homogeneous polynomials.
        value: J^l = sum of ``terms`` (3.21, 3.93).
        B_grad: B' ∂J^l/∂z, so that v* = -fbar - B_grad / 2 (3.22, 3.94).
        problem: the transformed problem it was built from, when built by
            :func:`osmc_hjb_series` (the law uses its exact fbar).
    """

    order: int
    A: np.ndarray
    B: np.ndarray
    fbar: Polynomial
    L: Polynomial
    A_bar: np.ndarray
    Q2: np.ndarray
    P_bar: np.ndarray
    P: np.ndarray
    A_hat: np.ndarray
    terms: tuple[Polynomial, ...]
    value: Polynomial
    B_grad: Polynomial
    problem: NonlinearOsmcProblem | None = None

    def term(self, degree: int) -> Polynomial:
        """J_degree (2 <= degree <= order)."""
        if not 2 <= degree <= self.order:
            raise ValueError(f"degree must be in [2, {self.order}], got {degree!r}")
        return self.terms[degree - 2]

    def feedback(self) -> Polynomial:
        """-(1/2) B' ∂J^l/∂z: the part of v* beyond -fbar (3.94 after -fbar)."""
        return self.B_grad.scale(-0.5)

    def v_star(self, z: Sequence[float], fbar_value: float | None = None) -> float:
        """v* = -fbar(z) - (1/2) B' ∂J^l/∂z (3.22); ``fbar_value`` defaults to the
        problem's exact fbar, else to the design's polynomial."""
        if fbar_value is None:
            fbar_value = self.problem.fbar(z) if self.problem is not None else self.fbar(z)
        return -fbar_value - 0.5 * self.B_grad(z)


def _operator_matrix(A_hat: np.ndarray, degree: int) -> np.ndarray:
    """Matrix of J ↦ ∇J · A_hat z on homogeneous polynomials of ``degree``."""
    N = A_hat.shape[0]
    basis = monomials(N, degree)
    index = {e: k for k, e in enumerate(basis)}
    D = np.zeros((len(basis), len(basis)))
    for col, e in enumerate(basis):
        for i in range(N):
            if e[i] == 0:
                continue
            for j in range(N):
                if A_hat[i, j] == 0.0:
                    continue
                k = list(e)
                k[i] -= 1
                k[j] += 1
                D[index[tuple(k)], col] += e[i] * A_hat[i, j]
    return D


def _quadratic_matrix(p: Polynomial) -> np.ndarray:
    """The symmetric Q with p(z) = z' Q z for a quadratic form p."""
    N = p.nvars
    Q = np.zeros((N, N))
    for e, c in p.terms:
        idx = [i for i in range(N) for _ in range(e[i])]
        i, j = idx
        if i == j:
            Q[i, i] += c
        else:
            Q[i, j] += 0.5 * c
            Q[j, i] += 0.5 * c
    return Q


def hjb_series(A, B, fbar: Polynomial, L: Polynomial, order: int) -> HjbSeriesDesign:
    """Solve (3.12) as a power series up to degree ``order`` (eqs 3.13-3.15, 3.21).

    Args:
        A: (N, N), B: (N, 1): the linear system z' = A z + B v (3.8).
        fbar: polynomial in N variables, fbar(0) = 0, with all terms up to degree
            ``order - 1`` (higher terms are ignored).
        L: polynomial in N variables with L0 = L1 = 0 and a positive semidefinite
            quadratic part (terms above ``order`` are ignored).
        order: l >= 2 of the approximation J^l.

    Raises:
        ValueError: order < 2, shapes, fbar(0) != 0, L with constant/linear terms or an
            indefinite L2, (A - B F1, B) not stabilizable, no stabilising Riccati solution.
    """
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 2:
        raise ValueError(f"order must be an integer >= 2 (J2 is the lowest term), got {order!r}")
    order = int(order)
    A = as_matrix("A", A)
    N = A.shape[0]
    if A.shape != (N, N):
        raise ValueError(f"A must be square, got shape {A.shape}")
    B = as_matrix("B", np.reshape(np.asarray(B, dtype=float), (-1, 1)), (N, 1))
    for name, p in (("fbar", fbar), ("L", L)):
        if p.nvars != N:
            raise ValueError(f"{name} must be a polynomial in {N} variables, got {p.nvars}")
    if fbar.homogeneous(0).terms:
        raise ValueError(f"fbar(0) must be 0 (f(0) = 0), got {fbar.coefficient((0,) * N)!r}")
    if L.truncate(1).terms:
        raise ValueError(
            f"L must have no constant or linear terms (L0 = L1 = 0), got {L.truncate(1)}"
        )
    fbar = fbar.truncate(order)
    L = L.truncate(order)
    F1 = fbar.coefficients(1)  # monomials(N, 1) lists z1, z2, ... in order
    Q2 = check_positive_semidefinite(
        "Q2 (the quadratic part of L)", _quadratic_matrix(L.homogeneous(2))
    )
    A_bar = A - B @ F1[None, :]
    check_stabilizable(A_bar, B, names="(A - B F1, B)")
    R = np.eye(1)
    try:
        P_bar = scipy.linalg.solve_continuous_are(A_bar, B, Q2, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(f"the Riccati equation (3.87) has no stabilising solution: {exc}") from exc
    P_bar = 0.5 * (P_bar + P_bar.T)
    A_hat = A_bar - B @ B.T @ P_bar
    if not is_hurwitz(A_hat):  # Re lambda < -n eps ||A_hat||_F (checks.py)
        raise ValueError(
            f"the Riccati solution is not stabilising: eig(A_hat) = {np.linalg.eigvals(A_hat)}"
        )
    b = B[:, 0]
    J = {2: Polynomial.quadratic(P_bar)}
    BJ = {2: J[2].directional(b)}
    fparts = {k: fbar.homogeneous(k) for k in range(1, order + 1)}
    for m in range(3, order + 1):
        rhs = L.homogeneous(m).scale(-1.0)
        for i in range(2, m):
            rhs = rhs + BJ[i] * fparts[m - i + 1]
        for i in range(3, m):
            rhs = rhs + (BJ[i] * BJ[m - i + 2]).scale(0.25)
        D = _operator_matrix(A_hat, m)
        coeffs = np.linalg.solve(D, rhs.coefficients(m))
        J[m] = Polynomial.from_coefficients(N, m, coeffs)
        BJ[m] = J[m].directional(b)
    terms = tuple(J[m] for m in range(2, order + 1))
    value = Polynomial.zero(N)
    for t in terms:
        value = value + t
    return HjbSeriesDesign(
        order=order,
        A=A,
        B=B,
        fbar=fbar,
        L=L,
        A_bar=A_bar,
        Q2=Q2,
        P_bar=P_bar,
        P=2.0 * P_bar,
        A_hat=A_hat,
        terms=terms,
        value=value,
        B_grad=value.directional(b),
    )


def osmc_hjb_series(problem: NonlinearOsmcProblem, order: int) -> HjbSeriesDesign:
    """The HJB-series design of §3.3 for a transformed problem (3.8)-(3.9): fbar's Taylor
    polynomial to degree ``order`` and L = x'Qx; the result keeps ``problem`` so that the
    law and :func:`hjb_residual` use the exact fbar."""
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 2:
        raise ValueError(f"order must be an integer >= 2 (J2 is the lowest term), got {order!r}")
    design = hjb_series(
        problem.A, problem.B, problem.fbar_series(int(order)), problem.L_series(), int(order)
    )
    return dataclasses.replace(design, problem=problem)


def hjb_residual(design: HjbSeriesDesign, z: Sequence[float], *, exact: bool = True) -> float:
    """The left side of (3.12) for J = J^l at z: zero to O(|z|^(l+1)).

    With ``exact`` (and a design from :func:`osmc_hjb_series`) fbar and L are the exact
    functions of the problem; otherwise the design's truncated polynomials.
    """
    z = np.asarray(z, dtype=float)
    grad = np.array([g(z) for g in design.value.gradient()])
    if exact and design.problem is not None:
        fb, Lv = design.problem.fbar(z), design.problem.L(z)
    else:
        fb, Lv = design.fbar(z), design.L(z)
    bJ = float(design.B[:, 0] @ grad)
    return float(grad @ (design.A @ z - design.B[:, 0] * fb) + Lv - 0.25 * bJ * bJ)
