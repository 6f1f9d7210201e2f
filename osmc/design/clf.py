"""Control Lyapunov function from a Lyapunov equation, used through Sontag's formula
(§3.4, eqs 3.26-3.48, l. 3090-3330; example 3.95-3.100).

Lemma 3.3: the matrix A of (3.8) has distinct eigenvalues in the closed left half plane,
exactly one of them 0, so P A + A' P = -H'H has a symmetric positive semidefinite solution
for a row H that vanishes on A's null direction u0 (H = [h1..hn, 0] U^-1, eq. 3.33). The
solution is not unique: P + alpha w w' solves it too for the left null vector w of A. The
last row of A in (3.8) is zero, so w = e_{n+1} and the free parameter is the corner entry
p_{n+1,n+1} (p33 for n = 2, l. 3870: "we can freely choose p33").

Theorem 3.4: if {B'P, H, C} are linearly independent and P + C'C/2 > 0 then
V = z'Pz + s^2/2 = z' Pcal z, Pcal = P + C'C/2 (3.37), is a CLF for (3.8). Sontag's formula
(3.29, 3.45, 3.100) with the cost ∫ (Lcal + v^2) dt, Lcal = L + fbar^2 (3.44, the cross term
2 fbar v dropped as the text does), gives

    v = -(a + sqrt(a^2 + Lcal b^2)) / b   (b != 0),   v = 0   (b = 0),
    a = Vz A z,  b = Vz B,  Vz = 2 z' Pcal.

Decision: the gradient is that of the CLF V (Pcal), not of z'Pz alone: the formula is
invariant to scaling V, so the factor 2 is immaterial, but a = Vz A z differs between P and
Pcal by -eta s^2 (3.41). The printed 3.100 writes "x'PAx", with the calligraphic P of 3.98
lost in extraction; only Pcal makes V a CLF.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from osmc.design.checks import as_matrix, definiteness_tolerance
from osmc.design.nonlinear_osmc import NonlinearOsmcProblem
from osmc.kernels import F8, kernel

__all__ = [
    "ClfDesign",
    "clf_design",
    "continuous_lyapunov_residual",
    "lyapunov_family",
    "osmc_clf",
    "sontag_formula",
]


@dataclass(frozen=True)
class ClfDesign:
    """A CLF V = z' P_cal z for z' = A z + B v (Theorem 3.4).

    Attributes:
        A (N, N), B (N, 1), C (1, N): the system (3.8) and the surface row (3.31).
        H (1, N): the Lyapunov weight (3.95).
        P: the Lyapunov solution with the chosen free corner ``p_free`` (3.97).
        P_cal: P + C'C/2, the matrix of V (3.98).
        p_free: the chosen p_{N,N} (p33 = 10 in 3.97).
        p_free_min: P > 0 exactly when p_free > p_free_min (3.96).
        p_free_min_cal: P_cal > 0 exactly when p_free > p_free_min_cal.
        independence: singular values of [B'P; H; C] (Theorem 3.4 needs three nonzero).
        problem: the transformed problem (for the law's Lcal and fbar), if built by
            :func:`osmc_clf`.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    H: np.ndarray
    P: np.ndarray
    P_cal: np.ndarray
    p_free: float
    p_free_min: float
    p_free_min_cal: float
    independence: np.ndarray
    problem: NonlinearOsmcProblem | None = None

    def V(self, z: Sequence[float]) -> float:
        z = np.asarray(z, dtype=float)
        return float(z @ self.P_cal @ z)

    def lie_derivatives(self, z: Sequence[float]) -> tuple[float, float]:
        """(a, b) = (Vz A z, Vz B) with Vz = 2 z' P_cal."""
        z = np.asarray(z, dtype=float)
        g = 2.0 * (self.P_cal @ z)
        return float(g @ self.A @ z), float(g @ self.B[:, 0])


@kernel(F8(F8, F8, F8), inline=True)
def sontag_formula(a: float, b: float, q: float) -> float:
    """Sontag's universal formula for scalar input: -(a + sqrt(a^2 + q b^2)) / b, 0 at b = 0.

    Evaluated without cancellation: for a < 0 the algebraically equal form
    -q b / (sqrt(a^2 + q b^2) - a) is used, which is continuous at b = 0 (3.100's two cases
    meet there when a < 0). A kernel (:mod:`osmc.kernels`): the CLF surface rate calls it.
    """
    # b == 0 exactly is a division guard, not a decision: for a < 0 (a CLF's a wherever
    # b = 0, z != 0) the value is continuous through b = 0, |v| <= q |b| / (2 |a|), so a b of
    # rounding size gives a v of rounding size on either side of the test.
    if b == 0.0:
        return 0.0
    r = math.sqrt(a * a + q * b * b)
    if a > 0.0:
        return -(a + r) / b
    denom = r - a
    return -q * b / denom if denom > 0.0 else 0.0


def _check_lemma_3_3(A: np.ndarray) -> np.ndarray:
    """Return the right null vector u0 of A after checking Lemma 3.3's hypotheses."""
    N = A.shape[0]
    lam = np.linalg.eigvals(A)
    scale = max(1.0, float(np.max(np.abs(A))))
    if np.any(lam.real > 1e-9 * scale):
        raise ValueError(
            f"A must have no eigenvalue in the right half plane (Lemma 3.3), got {lam}"
        )
    zero = np.abs(lam) <= 1e-9 * scale
    if int(np.sum(zero)) != 1:
        raise ValueError(f"A must have exactly one eigenvalue at 0 (Lemma 3.3), got {lam}")
    gaps = np.abs(lam[:, None] - lam[None, :]) + np.eye(N) * scale
    if np.min(gaps) <= 1e-7 * scale:
        raise ValueError(
            f"A must have distinct eigenvalues (Lemma 3.3; for n = 2 pick c1 != eta, l. 3150), "
            f"got {lam}"
        )
    if not np.allclose(A[-1], 0.0):
        raise ValueError(
            "the last row of A must be zero (phi' = v, eq. 3.8): the free Lyapunov "
            f"parameter is then the corner entry; got {A[-1].tolist()}"
        )
    _, _, vt = np.linalg.svd(A)
    return vt[-1]


def lyapunov_family(A, H) -> tuple[np.ndarray, np.ndarray]:
    """All symmetric solutions of P A + A' P = -H'H for A of Lemma 3.3: ``P0 + p E``.

    Returns ``(P0, E)`` with P0[-1, -1] = 0 and E = e_N e_N' (the homogeneous solution).

    Raises:
        ValueError: A violates Lemma 3.3, or H does not vanish on A's null direction (then
        no solution exists).
    """
    A = as_matrix("A", A)
    N = A.shape[0]
    H = as_matrix("H", np.reshape(np.asarray(H, dtype=float), (1, -1)), (1, N))
    u0 = _check_lemma_3_3(A)
    Hu0 = float(H[0] @ u0)
    if abs(Hu0) > 1e-9 * max(1.0, float(np.linalg.norm(H))):
        raise ValueError(
            f"H must vanish on the null direction u0={u0.tolist()} of A (Lemma 3.3, "
            f"H = [h, 0] U^-1), got H u0 = {Hu0!r}: the Lyapunov equation has no solution"
        )
    eye = np.eye(N)
    # vec(P A + A' P) = (A' ⊗ I + I ⊗ A') vec(P), column-major vec.
    K = np.kron(A.T, eye) + np.kron(eye, A.T)
    corner = np.zeros(N * N)
    corner[N * N - 1] = 1.0
    lhs = np.vstack([K, corner[None, :]])
    rhs = np.concatenate([-(H.T @ H).ravel(order="F"), [0.0]])
    sol, *_ = np.linalg.lstsq(lhs, rhs, rcond=None)
    P0 = sol.reshape((N, N), order="F")
    P0 = 0.5 * (P0 + P0.T)
    E = np.zeros((N, N))
    E[-1, -1] = 1.0
    res = continuous_lyapunov_residual(A, H, P0)
    if np.max(np.abs(res)) > 1e-9 * max(1.0, float(np.max(np.abs(H.T @ H)))):
        raise ValueError(f"the Lyapunov equation P A + A'P = -H'H has no solution (residual {res})")
    return P0, E


def continuous_lyapunov_residual(A, H, P) -> np.ndarray:
    """P A + A' P + H'H: zero at a solution."""
    A, P = np.asarray(A, dtype=float), np.asarray(P, dtype=float)
    H = np.reshape(np.asarray(H, dtype=float), (1, -1))
    return P @ A + A.T @ P + H.T @ H


# Definiteness of P0 + p E and of its leading block, decided to the accuracy P0 is computed
# with: lyapunov_family accepts the least-squares P0 at a relative residual of 1e-9, so an
# eigenvalue below 1e-9 max |lambda| is not resolved (it is rounding, of either sign: H = C
# gives a singular leading block whose smallest eigenvalue comes out as +-3e-16).
P_DEFINITE_RTOL = 1e-9


def _corner_threshold(M0: np.ndarray, name: str) -> float:
    """The p with M0 + p e_N e_N' > 0 exactly when p > threshold (Schur complement)."""
    top = M0[:-1, :-1]
    lam = np.linalg.eigvalsh(top)
    lo, tol = float(np.min(lam)), definiteness_tolerance(lam, rtol=P_DEFINITE_RTOL)
    if not lo > tol:
        raise ValueError(
            f"no corner entry makes {name} positive definite: its leading block has the "
            f"eigenvalue {lo!r}, expected > {tol:.3g} ({P_DEFINITE_RTOL:g} max |lambda|)"
        )
    r = M0[:-1, -1]
    return float(r @ np.linalg.solve(top, r) - M0[-1, -1])


def clf_design(A, B, C, H, p_free: float) -> ClfDesign:
    """Theorem 3.4's CLF for z' = A z + B v with surface row C, weight H and the free corner
    entry ``p_free`` of P.

    Raises:
        ValueError: Lemma 3.3 fails for A, H is incompatible, ``p_free`` does not make P
        positive semidefinite and P + C'C/2 positive definite, or {B'P, H, C} are dependent.
    """
    A = as_matrix("A", A)
    N = A.shape[0]
    B = as_matrix("B", np.reshape(np.asarray(B, dtype=float), (-1, 1)), (N, 1))
    C = as_matrix("C", np.reshape(np.asarray(C, dtype=float), (1, -1)), (1, N))
    H = as_matrix("H", np.reshape(np.asarray(H, dtype=float), (1, -1)), (1, N))
    p_free = float(p_free)
    if not math.isfinite(p_free):
        raise ValueError(f"p_free must be finite, got {p_free!r}")
    P0, E = lyapunov_family(A, H)
    P = P0 + p_free * E
    # Independence first: a dependent {B'P, H, C} (H = C, say) makes the leading blocks of
    # P0 and P0 + C'C/2 singular as well, and the rank test on the rows decides it with a
    # margin (rows equal bit for bit) where the definiteness tests below see rounding.
    rows = np.vstack([B.T @ P, H, C])
    sv = np.linalg.svd(rows, compute_uv=False)
    if sv.shape[0] < 3 or sv[-1] <= 1e-9 * sv[0]:
        raise ValueError(
            f"B'P, H and C must be linearly independent (Theorem 3.4); singular values "
            f"{sv.tolist()}"
        )
    CC = 0.5 * C.T @ C
    p_min = _corner_threshold(P0, "P")
    p_min_cal = _corner_threshold(P0 + CC, "P + C'C/2")
    if p_free < p_min:
        raise ValueError(
            f"p_free must be >= {p_min!r} for P to be positive semidefinite (Theorem 3.4; "
            f"> {p_min!r} for P > 0, eq. 3.96), got {p_free!r}"
        )
    P_cal = P + CC
    lam_cal = np.linalg.eigvalsh(P_cal)
    tol_cal = definiteness_tolerance(lam_cal, rtol=P_DEFINITE_RTOL)
    if not float(np.min(lam_cal)) > tol_cal:
        raise ValueError(
            f"P + C'C/2 must be positive definite (Theorem 3.4), p_free={p_free!r}: its "
            f"smallest eigenvalue is {float(np.min(lam_cal))!r}, expected > {tol_cal:.3g}"
        )
    return ClfDesign(
        A=A,
        B=B,
        C=C,
        H=H,
        P=P,
        P_cal=P_cal,
        p_free=p_free,
        p_free_min=p_min,
        p_free_min_cal=p_min_cal,
        independence=sv,
    )


def osmc_clf(problem: NonlinearOsmcProblem, H, p_free: float) -> ClfDesign:
    """The CLF design of §3.4 for a transformed problem (3.8): A, B and C = [c, 1] from it."""
    design = clf_design(problem.A, problem.B, problem.C, H, p_free)
    return dataclasses.replace(design, problem=problem)
