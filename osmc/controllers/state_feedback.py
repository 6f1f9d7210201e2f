"""Linear state feedback u = -K x (the optimal control u_opt of eq. 2.54 and its kin)."""

from __future__ import annotations

from collections.abc import Sequence

from osmc.controllers.base import CompiledController
from osmc.design.checks import as_matrix
from osmc.kernels import LAW, dot, kernel, vector

__all__ = ["LinearStateFeedback"]


@kernel(LAW)
def linear_feedback(t, x, p, z, u, g, parts):
    """u = -K x; p = K row-major, one row per input."""
    n = x.shape[0]
    for i in range(u.shape[0]):
        u[i] = -dot(p[i * n : (i + 1) * n], x)


class LinearStateFeedback(CompiledController):
    """u = -K x with K of shape (m, n), finite and non-empty (a vector is one row);
    continuous law (any control period). Kernel: ``linear_feedback``."""

    diagnostic_names = ()

    def __init__(self, K, *, input_names: Sequence[str] = ("u",)) -> None:
        K = as_matrix("K", K)
        if K.shape[0] != len(input_names):
            raise ValueError(
                f"K must have one row per input {tuple(input_names)}, got shape {K.shape}"
            )
        self.input_names = tuple(input_names)
        self._rows = [tuple(float(v) for v in row) for row in K]
        self._use(linear_feedback, vector(K), vector([]))

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != len(self._rows[0]):
            raise ValueError(f"x0 must have length {len(self._rows[0])}, got {len(x0)}")

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        if len(x) != len(self._rows[0]):  # the kernel reads len(x) as the row length
            raise ValueError(f"x must have length {len(self._rows[0])}, got {len(x)}")
        return super().__call__(t, x)
