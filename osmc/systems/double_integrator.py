"""Double integrator (eq. 2.52): x1' = x2, x2' = u + xi.

x1 is a position (m), x2 a velocity (m/s), u a commanded acceleration (m/s^2) and xi a
matched disturbance acceleration (m/s^2). The MuJoCo twin is a 1 kg block on a
frictionless slide joint, so u and xi are also forces in newtons there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from osmc.systems.base import LinearPlant

__all__ = ["DoubleIntegrator"]


@dataclass(frozen=True)
class DoubleIntegrator(LinearPlant):
    """The double integrator of eq. 2.52 (and, sampled, of eqs 4.35-4.37)."""

    state_names = ("x1", "x2")
    input_names = ("u",)
    disturbance_names = ("xi",)

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        A = np.array([[0.0, 1.0], [0.0, 0.0]])
        B = np.array([[0.0], [1.0]])
        return A, B, B.copy()
