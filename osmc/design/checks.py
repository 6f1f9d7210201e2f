"""Argument checks shared by the design procedures (each raises ValueError naming the value)."""

from __future__ import annotations

import numpy as np

__all__ = [
    "as_matrix",
    "check_controllable",
    "check_positive",
    "check_positive_definite",
    "check_positive_semidefinite",
    "check_stabilizable",
]


def as_matrix(name: str, value, shape: tuple[int, int] | None = None) -> np.ndarray:
    """``value`` as a finite 2-D float array (of ``shape`` when given)."""
    arr = np.atleast_2d(np.asarray(value, dtype=float))
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a matrix, got shape {arr.shape}")
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def check_positive(name: str, value: float) -> float:
    if not (np.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return float(value)


def _symmetric(name: str, M: np.ndarray) -> np.ndarray:
    if M.shape[0] != M.shape[1]:
        raise ValueError(f"{name} must be square, got shape {M.shape}")
    if not np.allclose(M, M.T, rtol=1e-10, atol=1e-12):
        raise ValueError(f"{name} must be symmetric, got {M.tolist()}")
    return 0.5 * (M + M.T)


def check_positive_semidefinite(name: str, M, *, tol: float = 1e-10) -> np.ndarray:
    M = _symmetric(name, as_matrix(name, M))
    lo = float(np.min(np.linalg.eigvalsh(M)))
    if lo < -tol * max(1.0, float(np.max(np.abs(M)))):
        raise ValueError(f"{name} must be positive semidefinite; its smallest eigenvalue is {lo!r}")
    return M


def check_positive_definite(name: str, M) -> np.ndarray:
    M = _symmetric(name, as_matrix(name, M))
    lo = float(np.min(np.linalg.eigvalsh(M)))
    if not lo > 0.0:
        raise ValueError(f"{name} must be positive definite; its smallest eigenvalue is {lo!r}")
    return M


def check_controllable(
    A: np.ndarray, B: np.ndarray, *, names: str = "(A, B)", rtol: float = 1e-9
) -> None:
    """Refuse an uncontrollable pair (rank test on the Kalman matrix, SVD with ``rtol``)."""
    n = A.shape[0]
    blocks = [B]
    for _ in range(n - 1):
        blocks.append(A @ blocks[-1])
    ctrb = np.hstack(blocks)
    sv = np.linalg.svd(ctrb, compute_uv=False)
    rank = int(np.sum(sv > rtol * max(sv[0], 1e-300)))
    if rank < n:
        raise ValueError(
            f"the pair {names} is not controllable: controllability matrix rank {rank} < {n} "
            f"(singular values {sv.tolist()})"
        )


def check_stabilizable(
    A: np.ndarray, B: np.ndarray, *, names: str = "(A, B)", rtol: float = 1e-9
) -> None:
    """Refuse a pair with an uncontrollable mode of Re(lambda) >= 0 (PBH test: the smallest
    singular value of [A - lambda I, B] relative to the pair's scale)."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.atleast_2d(np.asarray(B, dtype=float))
    n = A.shape[0]
    scale = max(1.0, float(np.max(np.abs(A))), float(np.max(np.abs(B))))
    for lam in np.linalg.eigvals(A):
        if lam.real < -1e-12 * scale:
            continue
        sv = np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)
        if sv[-1] <= rtol * scale:
            raise ValueError(
                f"the pair {names} is not stabilizable: the mode lambda={lam!r} "
                f"(Re >= 0) is uncontrollable (PBH singular value {sv[-1]!r})"
            )
