"""Infinite-horizon LQR, like python-control's ``lqr -> (K, S, E)``.

Minimises ∫ (x'Qx + 2x'Nu + u'Ru) dt subject to x' = Ax + Bu; u = -K x with
K = R^-1 (B'P + N'), P the stabilising solution of the algebraic Riccati equation
A'P + PA - (PB + N) R^-1 (B'P + N') + Q = 0. A factor 1/2 in front of the cost (eq. 2.53)
does not change K or P's role up to that factor: here P is for the cost *without* 1/2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from osmc.design.checks import (
    as_matrix,
    check_controllable,
    check_positive_definite,
    check_positive_semidefinite,
    check_stabilizable,
)

__all__ = ["LqrDesign", "lqr", "riccati_residual"]


@dataclass(frozen=True)
class LqrDesign:
    """K (m, n) gain of u = -Kx; P (n, n) Riccati solution (value x'Px); E closed-loop
    eigenvalues of A - BK."""

    K: np.ndarray
    P: np.ndarray
    E: np.ndarray


def lqr(A, B, Q, R, N=None, *, require: str = "controllable") -> LqrDesign:
    """Solve the continuous LQR problem; refuses indefinite weights and, by ``require``,
    uncontrollable (``"controllable"``) or unstabilizable (``"stabilizable"``) pairs."""
    if require not in ("controllable", "stabilizable"):
        raise ValueError(f"require must be 'controllable' or 'stabilizable', got {require!r}")
    A = as_matrix("A", A)
    n = A.shape[0]
    B = as_matrix("B", B)
    if B.shape[0] != n:
        raise ValueError(f"B must have {n} rows (one per state of A), got shape {B.shape}")
    m = B.shape[1]
    Q = check_positive_semidefinite("Q", as_matrix("Q", Q, (n, n)))
    R = check_positive_definite("R", as_matrix("R", R, (m, m)))
    N = np.zeros((n, m)) if N is None else as_matrix("N", N, (n, m))
    # The joint weight [[Q, N], [N', R]] must be PSD for the problem to be well posed.
    check_positive_semidefinite("[[Q, N], [N', R]]", np.block([[Q, N], [N.T, R]]))
    if require == "controllable":
        check_controllable(A, B)
    else:
        check_stabilizable(A, B)
    P = scipy.linalg.solve_continuous_are(A, B, Q, R, s=N)
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(R, B.T @ P + N.T)
    E = np.linalg.eigvals(A - B @ K)
    return LqrDesign(K=K, P=P, E=E)


def riccati_residual(A, B, Q, R, P, N=None) -> np.ndarray:
    """A'P + PA - (PB + N) R^-1 (B'P + N') + Q: zero at the solution."""
    A, B, Q, R, P = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (A, B, Q, R, P))
    N = np.zeros(B.shape) if N is None else np.atleast_2d(np.asarray(N, dtype=float))
    return A.T @ P + P @ A - (P @ B + N) @ np.linalg.solve(R, B.T @ P + N.T) + Q
