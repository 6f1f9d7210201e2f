"""The abstract second-order discrete-time system of §4.3.4 (eq. 4.87, l. ~5420).

    x[k+1] = F x[k] + G u[k] + G d[k],   F = [[1.2, 0.1], [1, 0.6]],  G = [0, 1]'

with the state-dependent matched disturbance d[k] = q' x[k], |q_i| < 0.1, simulated with
q = [0.09, -0.05] (l. ~5480). The states, input and disturbance are dimensionless.

Sample time (a decision): eq. 4.87 is a discrete map with no sampling period, but
Figs 4.10-4.12 plot it against "time (sec)" from 0 to 5 s. ``sample_time`` defaults to 0.1 s
(50 steps on the figures' axis); it changes only the time axis, never the sequence of
states, controls or switching-function values, which depend on the step index alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from osmc.disturbances import Disturbance
from osmc.systems.base import DiscretePlant, check_vector

__all__ = ["DiscreteSecondOrder", "LinearStateDisturbance"]


@dataclass(frozen=True)
class DiscreteSecondOrder(DiscretePlant):
    """x[k+1] = F x[k] + G (u[k] + d[k]) (eq. 4.87).

    Fields:
        F: the 2x2 state matrix F (dimensionless), eq. 4.87.
        G: the input column G (dimensionless), eq. 4.87.
        sample_time: the period T of one step, s (> 0); 0.1 s by default (module docstring).
    """

    F: tuple[tuple[float, float], tuple[float, float]] = ((1.2, 0.1), (1.0, 0.6))  # eq. 4.87
    G: tuple[float, float] = (0.0, 1.0)  # eq. 4.87
    sample_time: float = 0.1  # s; not given by the dissertation (module docstring)

    state_names = ("x1", "x2")
    input_names = ("u",)
    disturbance_names = ("d",)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.sample_time) and self.sample_time > 0.0):
            raise ValueError(f"sample_time must be > 0 s, got {self.sample_time!r}")
        F = np.asarray(self.F, dtype=float)
        if F.shape != (2, 2) or not np.all(np.isfinite(F)):
            raise ValueError(f"F must be a finite 2x2 matrix, got {self.F!r}")
        check_vector("G", self.G, 2)

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(F (2, 2), G (2, 1), G_d (2, 1)); the disturbance is matched, G_d = G."""
        G = np.asarray(self.G, dtype=float).reshape(2, 1)
        return np.asarray(self.F, dtype=float), G, G.copy()

    def step(self, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        (f11, f12), (f21, f22) = self.F
        g1, g2 = self.G
        w = float(u[0]) + float(d[0])
        x1, x2 = float(x[0]), float(x[1])
        return np.array([f11 * x1 + f12 * x2 + g1 * w, f21 * x1 + f22 * x2 + g2 * w])


@dataclass(frozen=True)
class LinearStateDisturbance(Disturbance):
    """The state-dependent matched disturbance d[k] = q' x[k] of eq. 4.73.

    Fields:
        q: the coefficients q_i (dimensionless); eq. 4.87's simulation uses (0.09, -0.05).
    """

    q: tuple[float, ...] = (0.09, -0.05)  # l. ~5480: d_k = [0.09, -0.05] x_k
    n_channels: int = 1
    sample_time: float | None = None

    def __post_init__(self) -> None:
        check_vector("q", self.q, len(self.q))
        object.__setattr__(self, "q", tuple(float(v) for v in self.q))

    def __call__(self, t: float, x: Sequence[float]) -> tuple[float, ...]:
        if len(x) != len(self.q):
            raise ValueError(f"x must have length {len(self.q)} (one per q_i), got {len(x)}")
        return (sum(qi * xi for qi, xi in zip(self.q, x, strict=True)),)
