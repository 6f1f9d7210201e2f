"""Optimal sliding-mode control for linear quadratic regulators (§2.5-2.6, eqs 2.15-2.61).

The plant x' = A x + B (u + xi) (2.15) runs the sliding-mode law on s = C x + phi
(2.17-2.20, :class:`~osmc.controllers.sliding_mode.SlidingModeControl`). Inside the boundary
layer the augmented state z = [x; phi] obeys z' = Abar z + Bbar v + Bxi xi with v = phi'
(2.21), and the cost (1/2) ∫ (x'Qx + R u^2) dt becomes the cost (2.23) in (z, v)
(:func:`osmc.design.sliding_surface.augmented_system`). This module designs v:

- :func:`osmc_lqr`, the infinite-time problem (2.22-2.26): the generalized Riccati
  equation (2.25), the phi-rate gains K = [k1, ..., kn, k_{n+1}] of (2.26);
- :func:`expected_state_cost` and :func:`optimal_parameter_search`, the stochastic cost
  (2.48-2.51) and the iterative search of §2.5.2 (Steps 1-4);
- :func:`osmc_lqr_finite`, the finite-time problem (2.58-2.61): the differential Riccati
  equation (2.60) integrated backward from P(tf) = Nt (§2.6 gives no numerical example;
  the law runs through :class:`~osmc.controllers.time_varying_surface.TimeVaryingSurfaceRate`).

Conventions (decisions; the text is garbled or self-contradictory here):

- **Cost scale.** P is the Riccati solution of the cost *without* the factor 1/2 (as
  :func:`osmc.design.lqr.lqr`), so the optimal cost of (2.22) is (1/2) z0' P z0. Gains do
  not depend on the factor.
- **Sign of P and of the gain.** The text writes v* = Rbar^-1 (Bbar' P - Nbar') z (2.24)
  with the Riccati equation -(P Bbar - Nbar) Rbar^-1 (Bbar' P - Nbar') - P Abar - Abar' P
  + Qbar = 0 (2.25). Substituting P = -P_std turns (2.25) into the standard equation
  Abar' P_std + P_std Abar - (P_std Bbar + Nbar) Rbar^-1 (Bbar' P_std + Nbar') + Qbar = 0
  and (2.24) into v* = -Rbar^-1 (Bbar' P_std + Nbar') z, the standard LQR solution of the
  transformed problem. So the text's P is the negative (semidefinite) of the usual one and
  both forms give the same law. Here ``P`` is the usual, positive semidefinite P_std,
  ``K_bar`` = Rbar^-1 (Bbar' P + Nbar') is the standard gain of v = -K_bar z, and ``k`` =
  -K_bar is the text's K of (2.26): phi' = k . [x; phi] with s = C x + phi. This is the
  convention of :class:`~osmc.controllers.sliding_mode.LinearSurfaceRate`.
- **Table 2.1's signs.** For the double integrator (c1 = 0, c2 = 1, M = 18.6, eps = 0.1)
  this gives k = [10, -175.0455, -186]; Table 2.1 prints [-10, 175.0455, -186], which is
  the gain of phĩ' = -k_x . x + k_{n+1} phĩ for the negated variable phĩ = -phi (surface
  s = C x - phĩ): see :meth:`OsmcLqrDesign.negated_phi_gains`. Read in the text's own
  convention (2.17, 2.26) the printed triple gives u = 10 x1 - 361.05 x2, an unstable loop.
- **What the design is.** Because u = -(CB)^-1 (Chat z + v) is a bijection between u and v
  for each z, the transformed problem is the original LQR problem in disguise: P =
  blkdiag(P_lqr, 0), k_x = CB K_lqr - (C A + (M/eps) C), k_{n+1} = -M/eps, and inside the
  boundary layer the applied control is u = -K_lqr x *identically* (for every M, eps, C
  with CB != 0). The uncontrollable mode of (Abar, Bbar) is s itself (s' = -(M/eps) s),
  so (Abar, Bbar) is stabilizable for every such C when (A, B) is: the extra condition on C
  the text asks for (l. 1616) is always met.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.integrate
import scipy.linalg
import scipy.optimize

from osmc.design.checks import (
    as_matrix,
    check_nonzero_product,
    check_positive,
    check_positive_semidefinite,
    check_stabilizable,
    is_hurwitz,
)
from osmc.design.lqr import riccati_residual
from osmc.design.sliding_surface import AugmentedSystem, augmented_system

__all__ = [
    "OsmcLqrDesign",
    "OsmcLqrFiniteDesign",
    "ParameterSearchResult",
    "closed_loop_matrix",
    "expected_state_cost",
    "finite_horizon_cost",
    "on_surface_rate_gains",
    "optimal_parameter_search",
    "osmc_lqr",
    "osmc_lqr_finite",
    "stationary_cost_rate",
]


# --------------------------------------------------------------------------- checks
def _plant(A, B, C) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    A = as_matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    B = as_matrix("B", np.reshape(np.asarray(B, dtype=float), (-1, 1)), (n, 1))
    C = np.asarray(C, dtype=float).reshape(-1)
    if C.shape != (n,) or not np.all(np.isfinite(C)):
        raise ValueError(f"C must be a finite vector of length {n}, got {C.tolist()}")
    # Zero to working precision, not exactly zero: |CB| <= n eps ||C|| ||B|| (checks.py).
    CB = check_nonzero_product(
        "C B",
        C @ B[:, 0],
        C,
        B[:, 0],
        detail=f" (the surface must see the input) for C={C.tolist()}, B={B[:, 0].tolist()}",
    )
    return A, B, C, CB


def _check_M(M: float, CB: float, disturbance_bound: float | None) -> float:
    M = check_positive("M", M)
    if disturbance_bound is not None:
        rho = float(disturbance_bound)
        if not (math.isfinite(rho) and rho >= 0.0):
            raise ValueError(f"disturbance_bound must be finite and >= 0, got {rho!r}")
        if not M > rho * abs(CB):
            raise ValueError(
                f"M={M!r} must exceed the disturbance bound times |CB| = {rho!r} * "
                f"{abs(CB)!r} = {rho * abs(CB)!r} (eq. 2.18)"
            )
    return M


# ---------------------------------------------------------------- infinite time
@dataclass(frozen=True)
class OsmcLqrDesign:
    """The infinite-time LQR optimal sliding-mode design (eqs 2.22-2.26).

    Attributes (n plant states, augmented dimension n + 1, z = [x; phi]):
        C (n,): surface row of s = C x + phi; CB: the scalar C B.
        M: switching gain (plant input units); epsilon: boundary-layer width (units of s).
        Q (n, n), R: the weights of (2.22) (cost scale: see the module docstring).
        system: the augmented matrices of (2.21) and (2.23).
        P (n+1, n+1): stabilizing solution of the Riccati equation (2.25), positive
            semidefinite convention (the text's P is -P); optimal cost (1/2) z0' P z0.
        K_bar (1, n+1): v = -K_bar z, the standard LQR gain of the transformed problem.
        k (n+1,): the text's K of (2.26), phi' = k[:n] . x + k[n] phi (= -K_bar).
        residual (n+1, n+1): the Riccati equation evaluated at P.
        E (n+1,): eigenvalues of Abar - Bbar K_bar (the LQR poles and -M/eps).
    """

    C: np.ndarray
    CB: float
    M: float
    epsilon: float
    Q: np.ndarray
    R: float
    system: AugmentedSystem
    P: np.ndarray
    K_bar: np.ndarray
    k: np.ndarray
    residual: np.ndarray
    E: np.ndarray

    @property
    def n_states(self) -> int:
        return int(self.C.shape[0])

    @property
    def residual_norm(self) -> float:
        """max |entry| of the Riccati residual (2.25)."""
        return float(np.max(np.abs(self.residual)))

    @property
    def drift_row(self) -> np.ndarray:
        """C A (n,): the surface's derivative along the unforced plant (``LinearForm``)."""
        n = self.n_states
        return self.system.C_hat[0, :n] - (self.M / self.epsilon) * self.C

    @property
    def control_row(self) -> np.ndarray:
        """L (n+1,) with u = -L z inside the boundary layer: (Chat + k) / CB.

        For the optimal design L = [K_lqr, 0] (the module docstring's identity)."""
        return (self.system.C_hat[0] + self.k) / self.CB

    def negated_phi_gains(self) -> np.ndarray:
        """The gains in the variable phĩ = -phi (surface s = C x - phĩ):
        phĩ' = -k[:n] . x + k[n] phĩ. Table 2.1 prints these."""
        return np.concatenate([-self.k[:-1], self.k[-1:]])

    def cost(self, x0: Sequence[float]) -> float:
        """Optimal value (1/2) z0' P z0 of (2.22) from x0 with phi(0) = -C x0."""
        x0 = np.asarray(x0, dtype=float)
        z0 = np.concatenate([x0, [-float(self.C @ x0)]])
        return 0.5 * float(z0 @ self.P @ z0)


def osmc_lqr(
    A,
    B,
    C,
    *,
    M: float,
    epsilon: float,
    Q,
    R: float = 1.0,
    disturbance_bound: float | None = None,
) -> OsmcLqrDesign:
    """Design the infinite-time LQR OSMC of eqs 2.22-2.26.

    Args:
        A (n, n), B (n,) or (n, 1): the plant x' = Ax + B(u + xi) (2.15).
        C (n,): surface row, C B != 0.
        M: switching gain (> 0; > disturbance_bound |CB| when the bound is given, 2.18).
        epsilon: boundary-layer width (> 0).
        Q (n, n) PSD, R > 0: the weights of (2.22).
        disturbance_bound: rho of |xi| <= rho, or ``None`` to skip the check of M.

    Raises:
        ValueError: on a bad argument (each message names it), an unstabilizable (A, B),
            or a Riccati solution that is not stabilizing.
    """
    A, B, C, CB = _plant(A, B, C)
    n = A.shape[0]
    M = _check_M(M, CB, disturbance_bound)
    epsilon = check_positive("epsilon", epsilon)
    R = check_positive("R", R)
    Q = check_positive_semidefinite("Q", as_matrix("Q", Q, (n, n)))
    check_stabilizable(A, B)
    aug = augmented_system(A, B, C, M, epsilon, Q=Q, R=R)
    # (Abar, Bbar) is only stabilizable (its uncontrollable mode is s, eigenvalue -M/eps);
    # scipy's Schur method handles that, and the result is checked below.
    P = scipy.linalg.solve_continuous_are(aug.A_bar, aug.B_bar, aug.Q_bar, aug.R_bar, s=aug.N_bar)
    P = 0.5 * (P + P.T)
    K_bar = np.linalg.solve(aug.R_bar, aug.B_bar.T @ P + aug.N_bar.T)
    E = np.linalg.eigvals(aug.A_bar - aug.B_bar @ K_bar)
    # Clearly stable: Re lambda < -n eps ||A_cl||_F (checks.is_hurwitz), not Re lambda < 0.
    if not is_hurwitz(aug.A_bar - aug.B_bar @ K_bar, E):
        raise ValueError(f"the Riccati solution is not stabilizing: closed-loop eigenvalues {E}")
    residual = riccati_residual(aug.A_bar, aug.B_bar, aug.Q_bar, aug.R_bar, P, N=aug.N_bar)
    return OsmcLqrDesign(
        C=C,
        CB=CB,
        M=M,
        epsilon=epsilon,
        Q=Q,
        R=R,
        system=aug,
        P=P,
        K_bar=K_bar,
        k=-K_bar[0],
        residual=residual,
        E=E,
    )


def on_surface_rate_gains(design: OsmcLqrDesign) -> np.ndarray:
    """A corrected variant (not in the dissertation): the phi-rate law evaluated on s = 0.

    The published law phi' = k . [x; phi] feeds x_n back into phi; x_n carries the
    disturbance (through s), and the gain k_n ~ -M/eps cancels the layer's rejection, so
    that inside the boundary layer the loop is exactly the LQR loop u = -K_lqr x (module
    docstring) and none of the robustness §2.5.3 claims can appear. Replacing x_n by its
    value on the surface, x_n = -(sum_{i<n} c_i x_i + phi) / c_n, gives

        k'_i = k_i - k_n c_i / c_n (i < n),   k'_n = 0,   k'_{n+1} = k_{n+1} - k_n / c_n,

    a law that equals the optimal one wherever s = 0 (so the nominal response, where
    s(t) = 0 exactly, is unchanged) but sees the disturbance only through s, which the
    boundary layer attenuates by M/eps. Requires c_n != 0.
    """
    k = np.asarray(design.k, dtype=float)
    C = design.C
    n = C.shape[0]
    cn = float(C[n - 1])
    if cn == 0.0:
        raise ValueError(f"on_surface_rate_gains needs c_n != 0, got C={C.tolist()}")
    out = k.copy()
    out[: n - 1] = k[: n - 1] - k[n - 1] * C[: n - 1] / cn
    out[n - 1] = 0.0
    out[n] = k[n] - k[n - 1] / cn
    return out


# ------------------------------------------------------------ stochastic cost
def closed_loop_matrix(A, B, C, *, M: float, epsilon: float, k) -> tuple[np.ndarray, np.ndarray]:
    """(Ahat, Bhat) of eq. 2.27: z' = Ahat z + Bhat xi for phi' = k . z inside the layer."""
    A, B, C, _ = _plant(A, B, C)
    aug = augmented_system(A, B, C, M, epsilon)
    k = np.asarray(k, dtype=float).reshape(1, -1)
    if k.shape[1] != A.shape[0] + 1:
        raise ValueError(f"k must have {A.shape[0] + 1} entries, got {k.shape[1]}")
    return aug.A_bar + aug.B_bar @ k, aug.B_xi


def _check_hurwitz(A_cl: np.ndarray) -> None:
    lam = np.linalg.eigvals(A_cl)
    if not is_hurwitz(A_cl, lam):  # Re lambda < -n eps ||A_cl||_F (checks.py)
        raise ValueError(f"the closed loop is not asymptotically stable: eigenvalues {lam}")


def stationary_cost_rate(A_cl, E, Q_w, *, intensity: float = 1.0) -> float:
    """lim_{T->inf} E[I]/T of I = (1/2) ∫ z'Q_w z dt for dz = A_cl z dt + E dW:
    (1/2) W tr(Q_w Sigma), A_cl Sigma + Sigma A_cl' + E E' = 0 (2.49-2.51).

    ``intensity`` W is the two-sided power spectral density of the white noise xi (dW has
    variance W dt); W = 1 is the standard Brownian motion of eq. 2.28."""
    A_cl = as_matrix("A_cl", A_cl)
    E = np.reshape(np.asarray(E, dtype=float), (A_cl.shape[0], -1))
    _check_hurwitz(A_cl)
    sigma = scipy.linalg.solve_continuous_lyapunov(A_cl, -E @ E.T)
    return 0.5 * float(intensity) * float(np.trace(np.asarray(Q_w, dtype=float) @ sigma))


def finite_horizon_cost(A_cl, E, Q_w, *, horizon: float, intensity: float = 1.0) -> float:
    """E[I] = (1/2) ∫_0^T E[z'Q_w z] dt from z(0) = 0 (eq. 2.51 with T = ``horizon``).

    Exact for a Hurwitz A_cl: with Sigma(t) = Sigma_inf - e^{At} Sigma_inf e^{A't} (the
    solution of Sigma' = A Sigma + Sigma A' + EE', Sigma(0) = 0),
    ∫_0^T Sigma dt = T Sigma_inf - Y, where A Y + Y A' = e^{AT} Sigma_inf e^{A'T} - Sigma_inf.
    """
    T = check_positive("horizon", horizon)
    A_cl = as_matrix("A_cl", A_cl)
    E = np.reshape(np.asarray(E, dtype=float), (A_cl.shape[0], -1))
    _check_hurwitz(A_cl)
    s_inf = scipy.linalg.solve_continuous_lyapunov(A_cl, -E @ E.T)
    eT = scipy.linalg.expm(A_cl * T)
    Y = scipy.linalg.solve_continuous_lyapunov(A_cl, eT @ s_inf @ eT.T - s_inf)
    integral = T * s_inf - Y
    return 0.5 * float(intensity) * float(np.trace(np.asarray(Q_w, dtype=float) @ integral))


def expected_state_cost(
    A,
    B,
    C,
    *,
    M: float,
    epsilon: float,
    k,
    Q,
    intensity: float = 1.0,
    horizon: float | None = None,
    R: float | None = None,
) -> float:
    """The expected cost (2.51) of the OSMC loop (2.27) under white noise of ``intensity``.

    Qhat = blkdiag(Q, 0) weighs the plant states only (2.51); with ``R`` given the control
    term R u^2 (u = -L z, L = (Chat + k)/CB) is added, the criterion of (2.22) (a variant the
    text does not use). ``horizon=None`` gives the rate lim E[I]/T (the minimiser of (2.51)
    for a "long enough" T), a number gives E[I] over [0, T] from z(0) = 0. Returns ``inf``
    when the loop is not asymptotically stable (an inadmissible design).
    """
    A, B, C, CB = _plant(A, B, C)
    n = A.shape[0]
    Q = check_positive_semidefinite("Q", as_matrix("Q", Q, (n, n)))
    A_cl, E = closed_loop_matrix(A, B, C, M=M, epsilon=epsilon, k=k)
    if not is_hurwitz(A_cl):  # Re lambda < -n eps ||A_cl||_F (checks.py)
        return math.inf
    Q_w = np.zeros((n + 1, n + 1))
    Q_w[:n, :n] = Q
    if R is not None:
        aug = augmented_system(A, B, C, M, epsilon)
        L = (aug.C_hat + np.asarray(k, dtype=float).reshape(1, -1)) / CB
        Q_w = Q_w + check_positive("R", R) * (L.T @ L)
    if horizon is None:
        return stationary_cost_rate(A_cl, E, Q_w, intensity=intensity)
    return finite_horizon_cost(A_cl, E, Q_w, horizon=horizon, intensity=intensity)


@dataclass(frozen=True)
class ParameterSearchResult:
    """The outcome of the iterative search of §2.5.2.

    Attributes:
        M: the M the procedure gives out (M^(k-1) of Step 4, the M the returned gains were
            designed with).
        design: the OSMC design at that M (its ``k`` are the c_i^(k) of Step 4).
        cost: min E[I] of the last Step 3.
        history: (M^(j), min E[I]^(j)) of each Step 3, j = 1, 2, ...; entry 0 is (M^(0), cost
            of the design at M^(0)).
        converged: Step 4's test passed within ``max_iter``.
        at_bound: the last Step 3 minimiser lies on the end of the search interval (no
            interior minimiser: the criterion keeps decreasing there).
        message: a one-line account.
    """

    M: float
    design: OsmcLqrDesign
    cost: float
    history: tuple[tuple[float, float], ...]
    converged: bool
    at_bound: bool
    message: str


def optimal_parameter_search(
    A,
    B,
    C,
    *,
    epsilon: float,
    Q,
    R: float = 1.0,
    M0: float,
    M_bounds: tuple[float, float],
    Q_hat=None,
    intensity: float = 1.0,
    horizon: float | None = None,
    include_control: bool = False,
    tol_M: float = 1e-6,
    tol_cost: float = 1e-9,
    max_iter: int = 50,
) -> ParameterSearchResult:
    """Steps 1-4 of §2.5.2 (l. 1880-1900) for M at fixed epsilon.

    Step 1: M^(0) = ``M0``. Step 2: gains c^(k) = k of (2.24) designed with M^(k-1).
    Step 3: M^(k) = argmin over ``M_bounds`` of E[I] (2.51) with the gains of Step 2 held.
    Step 4: stop when |M^(k) - M^(k-1)| < tol_M max(1, M) or the minimum costs of two
    successive Step 3 differ by less than tol_cost max(1, cost); give out c^(k), M^(k-1).

    Only g = M/eps enters (2.27), so searching epsilon at fixed M is the same search. The
    minimiser does not depend on ``intensity`` (E[I] is proportional to it). ``Q_hat``
    defaults to Q (the text's q_i are not given for the example). With
    ``include_control=True`` the criterion adds R u^2 (the cost of (2.22)).

    Step 3 is a bounded scalar minimisation in log M (Brent), with both interval ends
    also evaluated, so a criterion that decreases to an end returns that end.
    """
    A, B, C, _ = _plant(A, B, C)
    n = A.shape[0]
    lo, hi = (float(v) for v in M_bounds)
    if not (0.0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"M_bounds must satisfy 0 < low < high < inf, got {M_bounds!r}")
    M0 = check_positive("M0", M0)
    if not lo <= M0 <= hi:
        raise ValueError(f"M0={M0!r} must lie in M_bounds={M_bounds!r}")
    if max_iter < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter!r}")
    Q_hat = Q if Q_hat is None else Q_hat
    Q_hat = check_positive_semidefinite("Q_hat", as_matrix("Q_hat", Q_hat, (n, n)))
    R_ctrl = R if include_control else None

    def criterion(M: float, k: np.ndarray) -> float:
        return expected_state_cost(
            A,
            B,
            C,
            M=M,
            epsilon=epsilon,
            k=k,
            Q=Q_hat,
            intensity=intensity,
            horizon=horizon,
            R=R_ctrl,
        )

    def step3(k: np.ndarray) -> tuple[float, float]:
        res = scipy.optimize.minimize_scalar(
            lambda logm: criterion(math.exp(logm), k),
            bounds=(math.log(lo), math.log(hi)),
            method="bounded",
            options={"xatol": 1e-10},
        )
        candidates = [(float(res.fun), math.exp(float(res.x))), (criterion(lo, k), lo)]
        candidates.append((criterion(hi, k), hi))
        cost, M = min(candidates)
        return M, cost

    M_prev = M0
    design = osmc_lqr(A, B, C, M=M_prev, epsilon=epsilon, Q=Q, R=R)
    history: list[tuple[float, float]] = [(M_prev, criterion(M_prev, design.k))]
    cost_prev = math.nan
    converged = False
    M_k, cost_k = M_prev, history[0][1]
    for it in range(1, max_iter + 1):
        design = osmc_lqr(A, B, C, M=M_prev, epsilon=epsilon, Q=Q, R=R)  # Step 2
        M_k, cost_k = step3(design.k)  # Step 3
        history.append((M_k, cost_k))
        small_step = abs(M_k - M_prev) < tol_M * max(1.0, abs(M_prev))
        small_cost = it >= 2 and abs(cost_k - cost_prev) < tol_cost * max(1.0, abs(cost_k))
        if small_step or small_cost:  # Step 4
            converged = True
            break
        M_prev, cost_prev = M_k, cost_k
    at_bound = min(abs(M_k - lo), abs(M_k - hi)) <= 1e-6 * M_k
    message = (
        f"{'converged' if converged else 'not converged'} after {len(history) - 1} "
        f"iteration(s): M = {M_prev!r}, min E[I] = {cost_k!r}"
        + (f"; Step 3 minimiser on the search bound {M_bounds!r}" if at_bound else "")
    )
    return ParameterSearchResult(
        M=M_prev,
        design=design,
        cost=cost_k,
        history=tuple(history),
        converged=converged,
        at_bound=at_bound,
        message=message,
    )


# ------------------------------------------------------------------ finite time
@dataclass(frozen=True)
class OsmcLqrFiniteDesign:
    """The finite-time LQR optimal sliding-mode design (eqs 2.58-2.61).

    The cost (2.61) (1/2){x(tf)' Nt x(tf) + ∫_{t0}^{tf} (x'Qx + R u^2) dt} is (2.58) in
    (z, v) with terminal weight blkdiag(Nt, 0); P(t) solves the differential Riccati
    equation (2.60), -P' = P Atil + Atil' P - P Bbar Rbar^-1 Bbar' P + Qtil with
    Atil = Abar - Bbar Rbar^-1 Nbar', Qtil = Qbar - Nbar Rbar^-1 Nbar', P(tf) = blkdiag(Nt, 0),
    integrated backward with ``solve_ivp``. The law (2.59) is v = -K_bar(t) z with
    K_bar(t) = Rbar^-1 (Bbar' P(t) + Nbar'); ``k(t)`` = -K_bar(t) are the phi-rate gains of
    phi' = k(t) . [x; phi] (same conventions as :class:`OsmcLqrDesign`).

    Attributes: C, CB, M, epsilon, Q, R, Nt, system as in :class:`OsmcLqrDesign`;
    t0, tf (s); knots (N,) the solver's time points (decreasing from tf to t0) and
    P_knots (N, n+1, n+1) the solution there; ``solution`` the dense output.
    """

    C: np.ndarray
    CB: float
    M: float
    epsilon: float
    Q: np.ndarray
    R: float
    Nt: np.ndarray
    system: AugmentedSystem
    t0: float
    tf: float
    knots: np.ndarray
    P_knots: np.ndarray
    solution: Any = field(repr=False, compare=False)

    @property
    def n_states(self) -> int:
        return int(self.C.shape[0])

    def _check_time(self, t: np.ndarray) -> None:
        span = self.tf - self.t0
        if np.any(t < self.t0 - 1e-9 * span) or np.any(t > self.tf + 1e-9 * span):
            raise ValueError(
                f"t must lie in the design horizon [{self.t0!r}, {self.tf!r}] s, got "
                f"{np.min(t)!r}..{np.max(t)!r}"
            )

    def P(self, t: float) -> np.ndarray:
        """P(t) (n+1, n+1), positive semidefinite convention."""
        t_arr = np.asarray([t], dtype=float)
        self._check_time(t_arr)
        m = self.n_states + 1
        p = self.solution(float(np.clip(t, self.t0, self.tf))).reshape(m, m)
        return 0.5 * (p + p.T)

    def K_bar(self, t: float) -> np.ndarray:
        """(1, n+1): v = -K_bar(t) z (eq. 2.59)."""
        aug = self.system
        return np.linalg.solve(aug.R_bar, aug.B_bar.T @ self.P(t) + aug.N_bar.T)

    def k(self, t: float) -> np.ndarray:
        """(n+1,): phi' = k(t) . [x; phi]."""
        return -self.K_bar(t)[0]

    def gain_table(self, times: Sequence[float]) -> np.ndarray:
        """k(t) at each of ``times`` (len, n+1): the table a sampled law looks up."""
        t_arr = np.asarray(times, dtype=float)
        self._check_time(t_arr)
        return np.array([self.k(float(t)) for t in t_arr])

    def cost(self, x0: Sequence[float], t: float | None = None) -> float:
        """Optimal value (1/2) z0' P(t) z0 of (2.61) from x0 at time t (default t0)."""
        x0 = np.asarray(x0, dtype=float)
        z0 = np.concatenate([x0, [-float(self.C @ x0)]])
        return 0.5 * float(z0 @ self.P(self.t0 if t is None else t) @ z0)


def osmc_lqr_finite(
    A,
    B,
    C,
    *,
    M: float,
    epsilon: float,
    Q,
    R: float = 1.0,
    Nt=None,
    t0: float = 0.0,
    tf: float,
    disturbance_bound: float | None = None,
    method: str = "DOP853",
    rtol: float = 1e-11,
    atol: float = 1e-11,
) -> OsmcLqrFiniteDesign:
    """Design the finite-time LQR OSMC of §2.6 on [t0, tf] (s).

    Args: as :func:`osmc_lqr`, plus ``Nt`` (n, n) PSD terminal weight (default 0),
    ``t0 < tf`` the horizon (s), and the ``solve_ivp`` ``method``/``rtol``/``atol`` of the
    backward integration (``atol`` in the units of P).
    """
    A, B, C, CB = _plant(A, B, C)
    n = A.shape[0]
    M = _check_M(M, CB, disturbance_bound)
    epsilon = check_positive("epsilon", epsilon)
    R = check_positive("R", R)
    Q = check_positive_semidefinite("Q", as_matrix("Q", Q, (n, n)))
    Nt = np.zeros((n, n)) if Nt is None else as_matrix("Nt", Nt, (n, n))
    Nt = check_positive_semidefinite("Nt", Nt)
    t0, tf = float(t0), float(tf)
    if not (math.isfinite(t0) and math.isfinite(tf) and tf > t0):
        raise ValueError(f"the horizon needs finite t0 < tf, got t0={t0!r}, tf={tf!r}")
    aug = augmented_system(A, B, C, M, epsilon, Q=Q, R=R)
    m = n + 1
    R_inv = np.linalg.inv(aug.R_bar)
    A_til = aug.A_bar - aug.B_bar @ R_inv @ aug.N_bar.T
    Q_til = aug.Q_bar - aug.N_bar @ R_inv @ aug.N_bar.T
    S = aug.B_bar @ R_inv @ aug.B_bar.T

    def rhs(t: float, p: np.ndarray) -> np.ndarray:
        P = p.reshape(m, m)
        dP = -(P @ A_til + A_til.T @ P - P @ S @ P + Q_til)
        return (0.5 * (dP + dP.T)).ravel()

    P_tf = np.zeros((m, m))
    P_tf[:n, :n] = Nt
    sol = scipy.integrate.solve_ivp(
        rhs,
        (tf, t0),
        P_tf.ravel(),
        method=method,
        rtol=rtol,
        atol=atol,
        dense_output=True,
    )
    if not sol.success:
        raise ValueError(f"the backward Riccati integration failed: {sol.message}")
    P_knots = sol.y.T.reshape(-1, m, m)
    return OsmcLqrFiniteDesign(
        C=C,
        CB=CB,
        M=M,
        epsilon=epsilon,
        Q=Q,
        R=R,
        Nt=Nt,
        system=aug,
        t0=t0,
        tf=tf,
        knots=sol.t.copy(),
        P_knots=P_knots,
        solution=sol.sol,
    )
