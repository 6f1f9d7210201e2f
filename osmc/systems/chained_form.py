"""The two-input chained form of eq. 5.35 (l. 6676-6684).

    x1' = u1,  x2' = u2,  x3' = x2 u1,  ...,  xn' = x_{n-1} u1

The states are dimensionless coordinates of whatever system was put into the form (for the
Dubins car of eq. 5.36, see :mod:`osmc.systems.dubins_car`); ``u1`` and ``u2`` are the
transformed inputs. The disturbance channels ``d1``, ``d2`` add to ``u1`` and ``u2``
(matched input errors), so ``f(t, x, u, d)`` is the chained form driven by ``u + d``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from osmc.systems.base import ContinuousPlant

__all__ = ["ChainedForm", "chained_rates"]


def chained_rates(x, u1: float, u2: float) -> list[float]:
    """The right-hand side of eq. 5.35 for the state ``x`` (length n >= 3) and inputs."""
    rates = [u1, u2]
    rates.extend(x[i - 1] * u1 for i in range(2, len(x)))
    return rates


@dataclass(frozen=True)
class ChainedForm(ContinuousPlant):
    """The chained form of eq. 5.35 of order ``order`` (n >= 3; the car of §5.3 has n = 4)."""

    order: int = 4

    def __post_init__(self) -> None:
        if not (isinstance(self.order, int) and self.order >= 3):
            raise ValueError(f"order (n of eq. 5.35) must be an integer >= 3, got {self.order!r}")

    @property
    def state_names(self) -> tuple[str, ...]:  # type: ignore[override]
        return tuple(f"x{i + 1}" for i in range(self.order))

    input_names = ("u1", "u2")
    disturbance_names = ("d1", "d2")

    def f(self, t: float, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        return np.array(chained_rates(x, u[0] + d[0], u[1] + d[1]))
