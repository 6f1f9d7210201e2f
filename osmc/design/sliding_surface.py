"""The closed loop of the sliding-mode law in the coordinates (x, phi) (eqs 2.21 and 2.23).

With s = C x + phi and the boundary-layer control u = -(CB)^-1 [CAx + v + (M/eps) s]
(2.20) on x' = Ax + Bu + B xi (2.15), the augmented state z = [x; phi] obeys

    z' = Abar z + Bbar v + Bxi xi                                            (2.21)
    Abar = [[A - B (CB)^-1 (CA + (M/eps) C), -B (CB)^-1 M/eps], [0, 0]]
    Bbar = [[-B (CB)^-1], [1]],  Bxi = [[B], [0]]

and the cost (1/2) ∫ (x'Qx + R u^2) dt becomes (1/2) ∫ (z'Qbar z + 2 z'Nbar v + Rbar v^2) dt
(2.23), with u = -(CB)^-1 [Ĉ z + v], Ĉ = [CA + (M/eps) C, M/eps]:

    Qbar = [[Q, 0], [0, 0]] + R (CB)^-2 Ĉ'Ĉ,  Nbar = R (CB)^-2 Ĉ',  Rbar = R (CB)^-2.

These matrices are derived here from u(z, v) rather than typed from the (garbled) printed
2.23; a test checks that z'Qbar z + 2 z'Nbar v + Rbar v^2 equals x'Qx + R u^2 pointwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from osmc.design.checks import as_matrix, check_nonzero_product, check_positive

__all__ = ["AugmentedSystem", "augmented_system"]


@dataclass(frozen=True)
class AugmentedSystem:
    """The (x, phi) closed loop of eq. 2.21 and the transformed cost of eq. 2.23.

    Attributes (n states, augmented dimension n + 1):
        A_bar (n+1, n+1), B_bar (n+1, 1), B_xi (n+1, 1): eq. 2.21.
        Q_bar (n+1, n+1), N_bar (n+1, 1), R_bar (1, 1): eq. 2.23 (cost without the 1/2).
        C_hat (1, n+1): u = -(CB)^-1 (C_hat z + v).
        CB: the scalar C B.
    """

    A_bar: np.ndarray
    B_bar: np.ndarray
    B_xi: np.ndarray
    Q_bar: np.ndarray
    N_bar: np.ndarray
    R_bar: np.ndarray
    C_hat: np.ndarray
    CB: float

    def control(self, z: np.ndarray, v: float) -> float:
        """The plant input u for augmented state z and surface rate v (eq. 2.20)."""
        return float(-(self.C_hat @ z + v)[0] / self.CB)


def augmented_system(A, B, C, M: float, epsilon: float, Q=None, R: float = 1.0) -> AugmentedSystem:
    """Build eqs 2.21 and 2.23 for the single-input pair (A, B), surface row C, gain M and
    boundary layer epsilon. ``Q`` (n, n) and ``R`` > 0 are the original cost's weights
    (default Q = 0)."""
    A = as_matrix("A", A)
    n = A.shape[0]
    B = as_matrix("B", np.reshape(np.asarray(B, dtype=float), (n, 1)), (n, 1))
    C = as_matrix("C", np.reshape(np.asarray(C, dtype=float), (1, n)), (1, n))
    check_positive("M", M)
    check_positive("epsilon", epsilon)
    check_positive("R", R)
    # Zero to working precision, not exactly zero: |CB| <= n eps ||C|| ||B|| (checks.py).
    CB = check_nonzero_product(
        "C B", (C @ B)[0, 0], C, B, detail=f" for C={C.tolist()}, B={B.ravel().tolist()}"
    )
    Q = np.zeros((n, n)) if Q is None else as_matrix("Q", Q, (n, n))
    g = M / epsilon
    C_hat = np.hstack([C @ A + g * C, [[g]]])
    A_bar = np.zeros((n + 1, n + 1))
    A_bar[:n, :] = -(B / CB) @ C_hat
    A_bar[:n, :n] += A
    B_bar = np.vstack([-B / CB, [[1.0]]])
    B_xi = np.vstack([B, [[0.0]]])
    w = R / CB**2
    Q_bar = np.zeros((n + 1, n + 1))
    Q_bar[:n, :n] = Q
    Q_bar += w * C_hat.T @ C_hat
    return AugmentedSystem(
        A_bar=A_bar,
        B_bar=B_bar,
        B_xi=B_xi,
        Q_bar=Q_bar,
        N_bar=w * C_hat.T,
        R_bar=np.array([[w]]),
        C_hat=C_hat,
        CB=CB,
    )
