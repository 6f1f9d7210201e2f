"""The transformed optimal-control problem of §3.2 (eqs 3.1-3.9, l. 2720-2800).

For the class (3.1) x_i' = x_{i+1} (i < n), x_n' = f(x) + u + xi with the switching
function s = c1 x1 + ... + c_{n-1} x_{n-1} + x_n + phi (3.3) and the boundary-layer law
u = -c1 x2 - ... - c_{n-1} x_n - f - phi' - M sigma_eps(s) (3.4), inside the layer
(|s| <= eps, Theorem 3.1) u = -(fbar(z) + v) (3.6) with z = [x; phi], v = phi' and

    fbar(z) = f(x) + C_hat z,   C_hat z = sum_i c_i x_{i+1} + eta s,   eta = M / eps

and the closed loop is *linear* whatever f is (3.7-3.8):

    z' = A z + B v + e_n xi,   B = [0, ..., 0, -1, 1]'

while the cost ∫ (L(x) + u^2) dt (3.2) becomes ∫ (L + fbar^2 + 2 fbar v + v^2) dt (3.9).
A, B and C_hat are built by :func:`osmc.design.sliding_surface.augmented_system` (the
Chapter 2 construction, eq. 2.21) applied to the chain of integrators x' = A0 x + e_n u
with C = [c1, ..., c_{n-1}, 1] (so C B = 1): the nonlinearity f is carried in fbar only.

The plant must offer the Chapter 3 helpers of :class:`~osmc.systems.inverted_pendulum.
InvertedPendulum`: ``n_states``, ``drift(x)`` (f), ``drift_series(degree)`` (its Taylor
polynomial) and ``drift_factor(x)`` (K(x) with f = K(x) x, eq. 3.64).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from osmc.design.checks import as_matrix, check_positive, check_positive_semidefinite
from osmc.design.polynomial import Polynomial
from osmc.design.sliding_surface import augmented_system

__all__ = ["NonlinearOsmcProblem", "nonlinear_osmc_problem"]


@dataclass(frozen=True)
class NonlinearOsmcProblem:
    """Eqs 3.3-3.9 for one plant, surface and weight (n states, z = [x; phi] of n + 1).

    Attributes:
        plant: the plant of class (3.1) (see the module docstring for its helpers).
        c: (n,) surface row on x, [c1, ..., c_{n-1}, 1] (3.3); C = [c, 1] acts on z (3.31).
        M: switching gain (rad/s^2 for the pendulum); epsilon: boundary layer (> 0).
        eta: M / epsilon (3.7), 1/s.
        A: (n+1, n+1) and B: (n+1, 1) of (3.8).
        C: (1, n+1) = [c, 1]: s = C z (3.31).
        C_hat: (1, n+1): fbar(z) = f(x) + C_hat z (3.9, 3.66).
        Q: (n, n) weight of L(x) = x' Q x (3.65, 3.73).
        xi_bound: the bound |xi| <= xi_bound the gain M was checked against (or None).
    """

    plant: Any
    c: np.ndarray
    M: float
    epsilon: float
    eta: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    C_hat: np.ndarray
    Q: np.ndarray
    xi_bound: float | None

    @property
    def n(self) -> int:
        return int(self.c.shape[0])

    # ---------------------------------------------- pointwise (numpy / floats)
    def fbar(self, z: Sequence[float]) -> float:
        """fbar(z) = f(x) + C_hat z (3.9, 3.78)."""
        n = self.n
        return float(self.plant.drift(list(z[:n])) + self.C_hat[0] @ np.asarray(z, dtype=float))

    def L(self, z: Sequence[float]) -> float:
        """L(x) = x' Q x (3.73, 3.79)."""
        x = np.asarray(z[: self.n], dtype=float)
        return float(x @ self.Q @ x)

    def L_cal(self, z: Sequence[float]) -> float:
        """L + fbar^2, the state weight of the cost without the cross term (3.44, 3.99)."""
        return self.L(z) + self.fbar(z) ** 2

    def control(self, z: Sequence[float], v: float) -> float:
        """u = -(fbar(z) + v), the law (3.6) inside the boundary layer."""
        return -(self.fbar(z) + v)

    def surface(self, z: Sequence[float]) -> float:
        return float(self.C[0] @ np.asarray(z, dtype=float))

    # ------------------------------------------------------------ power series
    def fbar_series(self, degree: int) -> Polynomial:
        """Taylor polynomial of fbar in z up to total ``degree``."""
        n = self.n
        f = self.plant.drift_series(degree)
        if f.nvars != n:
            raise ValueError(f"drift_series must be in {n} variables, got {f.nvars}")
        lifted = Polynomial.from_dict(n + 1, {(*e, 0): c for e, c in f.terms})
        return lifted + Polynomial.linear(self.C_hat[0])

    def L_series(self) -> Polynomial:
        Q = np.zeros((self.n + 1, self.n + 1))
        Q[: self.n, : self.n] = self.Q
        return Polynomial.quadratic(Q)


def nonlinear_osmc_problem(
    plant: Any,
    *,
    c: Sequence[float],
    M: float,
    epsilon: float,
    Q,
    xi_bound: float | None = None,
) -> NonlinearOsmcProblem:
    """Build the transformed problem (3.7)-(3.9).

    Args:
        plant: a plant of class (3.1) with ``n_states`` = n.
        c: [c1, ..., c_{n-1}] of (3.3) (the x_n coefficient is 1).
        M: switching gain (> 0); epsilon: boundary layer (> 0).
        Q: (n, n) positive semidefinite weight of L(x) = x'Qx.
        xi_bound: when given, the disturbance bound (|xi| <= xi_bound); M must not be below
            it (Theorem 3.1: on |s| = eps, V' = s xi - M s^2/eps <= eps (|xi| - M) <= 0, so
            the closed layer is invariant; the text's strict |xi| < 5 with M = 5, l. 3680,
            is the equality case).
    """
    n = int(plant.n_states)
    c = np.asarray(c, dtype=float).ravel()
    if c.shape != (n - 1,):
        raise ValueError(f"c must hold the n-1 = {n - 1} coefficients c1..c_{n - 1}, got {c}")
    if not np.all(np.isfinite(c)):
        raise ValueError(f"c must be finite, got {c.tolist()}")
    M = check_positive("M", M)
    epsilon = check_positive("epsilon", epsilon)
    if xi_bound is not None:
        xi_bound = check_positive("xi_bound", xi_bound)
        if M < xi_bound:
            raise ValueError(
                f"M must not be below the disturbance bound xi_bound={xi_bound!r}, got M={M!r}"
            )
    Q = check_positive_semidefinite("Q", as_matrix("Q", Q, (n, n)))
    A0 = np.eye(n, k=1)
    B0 = np.zeros((n, 1))
    B0[-1, 0] = 1.0
    C_row = np.append(c, 1.0)
    aug = augmented_system(A0, B0, C_row, M, epsilon)
    C = np.append(C_row, 1.0)[None, :]
    return NonlinearOsmcProblem(
        plant=plant,
        c=C_row,
        M=M,
        epsilon=epsilon,
        eta=M / epsilon,
        A=aug.A_bar + 0.0,  # + 0.0 turns -0.0 into 0.0
        B=aug.B_bar + 0.0,
        C=C,
        C_hat=aug.C_hat + 0.0,
        Q=Q,
        xi_bound=xi_bound,
    )
