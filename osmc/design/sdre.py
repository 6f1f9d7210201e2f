"""State-dependent Riccati equation for the transformed problem (§3.5, eqs 3.49-3.69,
l. 3330-3640; example 3.101-3.104).

With a factorisation f(x) = K(x) x (3.64), L = x'Qx (3.65) and W(x) = [K(x), 0], the law
u = -[C_hat + W(x)] z - v (3.66) turns the problem into (3.67):

    min ∫ (z' Q(z) z + 2 z' N(z) v + v^2) dt,   z' = A z + B v,
    Q(z) = blkdiag(Q, 0) + (C_hat + W)'(C_hat + W),   N(z) = (C_hat + W)',

and v* = -[B' Pi(z) + N(z)'] z (3.62, 3.103) with Pi(z) the stabilising solution of the
generalised SDRE (3.63, 3.104)

    Pi (A - B N') + (A' - N B') Pi + Q - Pi B B' Pi - N N' = 0.

Theorem 3.6 states that the optimal solution does not depend on the factorisation. That
holds for the *exact* optimum (the cost z'Q(z)z + 2z'N(z)v + v^2 is the same function for
every factorisation), but not for the SDRE solution: Lemma 3.5's step "both problems have
the same generalised SDRE" is false, since A - B N' changes with the factorisation while
Q - N N' = blkdiag(Q, 0) does not. :func:`sdre_rate` with ``K_extra`` (K_extra . x = 0)
shows v* changing (tests/osmc/test_sdre.py); the law uses the factorisation of (3.101).

The design (:func:`osmc_sdre`) freezes A, B, C_hat, the weight Q and the plant's
factorisation; the Riccati equation is solved online, at each sample, by the law
(:class:`osmc.controllers.nonlinear_surface.SdreSurfaceRate`), either numerically
(:func:`sdre_solve`, any n) or in closed form for n = 2 (:func:`chain2_riccati`).

Closed form (derived here, not in the text): A - B N' has the rows of the chain x_i' =
x_{i+1} (i < n), the row W(z) = [K(x), 0] for x_n, and -(C_hat + W) for phi; its last
column is (0, ..., 0, -eta). Hence Pi = blkdiag(Pi_n, 0), where Pi_n solves the ordinary
n-state SDRE of x' = A_n(x) x + e_n u (A_n: the chain with last row K(x)) with weights Q, 1;
the phi mode (eigenvalue -eta) is left alone. For n = 2, with A_2 = [[0, 1], [k1, k2]]:

    p12 = k1 + sqrt(k1^2 + q11)
    p22 = k2 + sqrt(k2^2 + 2 p12 + q22)
    p11 = p12 p22 - k2 p12 - k1 p22 - q12

(the roots that make A_2 - e_2 e_2' Pi_2 Hurwitz: p12 > k1, p22 > k2). Then
v* = (p12 x1 + p22 x2) - fbar(z): the SDRE law is u = -(p12 x1 + p22 x2), the SDRE control
of the original pendulum problem, independent of phi.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numba import types as nt

from osmc.design.checks import check_positive_semidefinite
from osmc.design.lqr import riccati_residual
from osmc.design.nonlinear_osmc import NonlinearOsmcProblem
from osmc.kernels import F8, kernel

__all__ = [
    "SdreDesign",
    "chain2_riccati",
    "chain2_solution",
    "osmc_sdre",
    "sdre_closed_form",
    "sdre_matrices",
    "sdre_rate",
    "sdre_residual",
    "sdre_solve",
]


@dataclass(frozen=True)
class SdreDesign:
    """Weights and factorisation of (3.67); the Riccati equation is solved online.

    Attributes:
        problem: the transformed problem (plant, c, M, epsilon, Q).
        A (N, N), B (N, 1): (3.8) / (3.104).
        C_hat (1, N): fbar = f(x) + C_hat z.
        Q (n, n): the weight of L = x'Qx (R = 1).
    """

    problem: NonlinearOsmcProblem
    A: np.ndarray
    B: np.ndarray
    C_hat: np.ndarray
    Q: np.ndarray

    @property
    def n(self) -> int:
        return self.problem.n

    def W(self, x: Sequence[float]) -> np.ndarray:
        """W(x) = [K(x), 0] (3.66), shape (1, N)."""
        return np.append(np.asarray(self.problem.plant.drift_factor(x), dtype=float), 0.0)[None, :]


def osmc_sdre(problem: NonlinearOsmcProblem) -> SdreDesign:
    """Freeze the SDRE data of §3.5 for a transformed problem.

    Raises:
        ValueError: the plant offers no factorisation, or its factorisation does not
        reproduce f (K(x) x != f(x) on test states), or Q is not PSD.
    """
    plant = problem.plant
    if not callable(getattr(plant, "drift_factor", None)):
        raise ValueError(f"{type(plant).__name__} has no drift_factor(x) (f = K(x) x, eq. 3.64)")
    Q = check_positive_semidefinite("Q", problem.Q)
    rng = np.random.default_rng(0)
    for x in [np.zeros(problem.n), *rng.uniform(-3.0, 3.0, size=(8, problem.n))]:
        K = np.asarray(plant.drift_factor(x.tolist()), dtype=float)
        fx = plant.drift(x.tolist())
        if K.shape != (problem.n,) or abs(K @ x - fx) > 1e-9 * max(1.0, abs(fx)):
            raise ValueError(
                f"drift_factor must give K(x) with K(x) x = f(x) (3.64); at x={x.tolist()} "
                f"K(x) x = {float(K @ x)!r}, f(x) = {fx!r}"
            )
    return SdreDesign(problem=problem, A=problem.A, B=problem.B, C_hat=problem.C_hat, Q=Q)


def sdre_matrices(
    design: SdreDesign, x: Sequence[float], *, K_extra: Sequence[float] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, Q(x), N(x)) of (3.67)/(3.104) at the plant state x.

    ``K_extra`` (n,) with K_extra . x = 0 selects the other factorisation
    f(x) = (K(x) + K_extra) x of Theorem 3.6 (W becomes [K(x) + K_extra, 0]).
    """
    n, N_ = design.n, design.n + 1
    W = design.W(x)
    if K_extra is not None:
        K0 = np.asarray(K_extra, dtype=float).ravel()
        xv = np.asarray(x, dtype=float)
        if K0.shape != (n,) or abs(K0 @ xv) > 1e-12 * max(
            1.0, float(np.abs(K0).sum() * np.abs(xv).sum())
        ):
            raise ValueError(
                f"K_extra must be a length-{n} row with K_extra . x = 0, got {K0.tolist()} "
                f"at x={list(x)}"
            )
        W = W + np.append(K0, 0.0)[None, :]
    G = design.C_hat + W
    Qz = np.zeros((N_, N_))
    Qz[:n, :n] = design.Q
    Qz = Qz + G.T @ G
    return design.A, design.B, Qz, G.T


def sdre_solve(
    design: SdreDesign, x: Sequence[float], *, K_extra: Sequence[float] | None = None
) -> np.ndarray:
    """Pi(x), the stabilising solution of the generalised SDRE (3.104), numerically.

    scipy's ``solve_continuous_are(A, B, Q, R, s=N)`` solves
    A'X + XA - (XB + N) R^-1 (B'X + N') + Q = 0, which expands to (3.104) with R = 1.
    """
    A, B, Qz, Nz = sdre_matrices(design, x, K_extra=K_extra)
    Pi = scipy.linalg.solve_continuous_are(A, B, Qz, np.eye(1), s=Nz)
    return 0.5 * (Pi + Pi.T)


def sdre_rate(
    design: SdreDesign,
    x: Sequence[float],
    phi: float,
    *,
    K_extra: Sequence[float] | None = None,
) -> float:
    """v* = -[B' Pi + N'] z (3.103) with Pi from :func:`sdre_solve` (numpy; tests and
    the comparison of factorisations)."""
    z = np.array([*x, phi], dtype=float)
    _, B, _, Nz = sdre_matrices(design, x, K_extra=K_extra)
    Pi = sdre_solve(design, x, K_extra=K_extra)
    return float(-(B[:, 0] @ Pi @ z) - Nz[:, 0] @ z)


def sdre_residual(A, B, Q, N, Pi) -> np.ndarray:
    """Left side of (3.104) with R = 1: zero at a solution. (3.104) is the cross-weighted
    Riccati equation A'Pi + Pi A - (Pi B + N)(B'Pi + N') + Q = 0 regrouped, so this is
    :func:`osmc.design.lqr.riccati_residual` with R = 1."""
    return riccati_residual(A, B, Q, 1.0, Pi, N)


@kernel(nt.UniTuple(F8, 3)(F8, F8, F8, F8, F8), inline=True)
def chain2_solution(k1, k2, q11, q12, q22):
    """(p11, p12, p22) of :func:`chain2_riccati`, NaN where there is no stabilising solution
    (the kernel the SDRE surface rate calls; it cannot raise)."""
    r1 = k1 * k1 + q11
    if not r1 > 0.0:
        return np.nan, np.nan, np.nan
    p12 = k1 + math.sqrt(r1)
    p22 = k2 + math.sqrt(k2 * k2 + 2.0 * p12 + q22)
    p11 = p12 * p22 - k2 * p12 - k1 * p22 - q12
    return p11, p12, p22


def chain2_riccati(
    k1: float, k2: float, q11: float, q12: float, q22: float
) -> tuple[float, float, float]:
    """(p11, p12, p22): the stabilising solution of the 2-state Riccati equation
    Pi A2 + A2' Pi + Q - Pi e2 e2' Pi = 0, A2 = [[0, 1], [k1, k2]], in closed form
    (see the module docstring; :func:`chain2_solution`).

    Raises:
        ValueError: k1 = q11 = 0 (x1 undetectable and marginal: no stabilising solution).
    """
    if not k1 * k1 + q11 > 0.0:
        raise ValueError(f"no stabilising SDRE solution: k1={k1!r} with q11={q11!r}")
    return chain2_solution(float(k1), float(k2), float(q11), float(q12), float(q22))


def sdre_closed_form(design: SdreDesign, x: Sequence[float]) -> np.ndarray:
    """Pi(x) of (3.104) for n = 2 from :func:`chain2_riccati`: blkdiag(Pi_2, 0)."""
    if design.n != 2:
        raise ValueError(f"the closed form is for n = 2 states, this problem has n = {design.n}")
    k1, k2 = design.problem.plant.drift_factor(x)
    Q = design.Q
    p11, p12, p22 = chain2_riccati(k1, k2, Q[0, 0], Q[0, 1], Q[1, 1])
    return np.array([[p11, p12, 0.0], [p12, p22, 0.0], [0.0, 0.0, 0.0]])
