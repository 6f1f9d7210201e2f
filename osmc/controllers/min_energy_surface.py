"""The minimum-energy optimal surface rate (eq. 2.81) for the sliding-mode law.

:class:`MinEnergySurfaceRate` is the ``surface_rate`` (t, x, phi) -> phi' of
:class:`~osmc.controllers.sliding_mode.SlidingModeControl` built from a frozen
:class:`~osmc.design.osmc_min_energy.MinEnergyOsmcDesign`: the open-loop optimal
v*(t) of eq. 2.81 for the design's boundary conditions, evaluated from the design's
Taylor table (one Horner sum per call, kernel ``min_energy_rate``). For t >= t_f it
returns 0 (the surface is frozen at phi = -C x_f). It refuses a start before t0, and a
start at t0 with a state other than the design's x0 (the open-loop rate is optimal only
for that initial state).

:func:`min_energy_sliding_mode` builds the whole law u = -(CB)^-1 [CAx + v*(t) + M
sigma_eps(s)] for the nominal plant of the design.

:class:`ObservedStateController` feeds a law designed on a reduced state (e.g. the
lane change's (y_E, eta)) from a plant with a larger state (the bicycle model), through
a measurement map. It is generic; its natural home is ``osmc/controllers/base.py``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from osmc.controllers.base import ObservedStateController
from osmc.controllers.sliding_mode import LinearForm, Part, SlidingModeControl
from osmc.design.checks import check_non_negative
from osmc.design.osmc_min_energy import MinEnergyOsmcDesign
from osmc.kernels import PART, kernel

__all__ = ["MinEnergySurfaceRate", "ObservedStateController", "min_energy_sliding_mode"]


@kernel(PART)
def min_energy_rate(t, x, phi, w, p):
    """v*(t) of (2.81) from the design's Taylor table: p = (t0, t_f, h, 1/h, rows, width,
    the rows' coefficients, each row reversed for Horner's rule); 0 for t >= t_f."""
    t0, t_f, h, inv_h = p[0], p[1], p[2], p[3]
    rows, width = int(p[4]), int(p[5])
    tau = t - t0
    if tau < 0.0:
        return np.nan  # before the design's t0 (refused by ``check`` and ``__call__``)
    if t >= t_f:
        return 0.0
    j = int(tau * inv_h + 0.5)
    if j > rows - 1:
        j = rows - 1
    d = tau - j * h
    acc = 0.0
    for c in p[6 + j * width : 6 + (j + 1) * width]:
        acc = acc * d + c
    return acc


class MinEnergySurfaceRate(Part):
    """phi' = v*(t), the minimum-energy optimal surface rate of a design.

    Args:
        design: the frozen design result.
        x0_rtol: a start at t0 must see x within x0_rtol (1 + max|x0|) of the design's x0,
            per component (checked when the law is reset, and on a call at t0).
    """

    def __init__(self, design: MinEnergyOsmcDesign, *, x0_rtol: float = 1e-6) -> None:
        self.t0 = float(design.t0)
        self.t_f = float(design.t_f)
        self.h = float(design.taylor_spacing)
        # Reversed rows for Horner's rule.
        rows = [[float(c) for c in row[::-1]] for row in design.taylor_coefficients]
        self.x0 = tuple(float(v) for v in design.x0)
        self.x0_tol = check_non_negative("x0_rtol", x0_rtol) * (1.0 + max(abs(v) for v in self.x0))
        head = [self.t0, self.t_f, self.h, 1.0 / self.h, len(rows), len(rows[0])]
        self._use(min_energy_rate, [*head, *(c for row in rows for c in row)])

    def check(self, x0: Sequence[float], t0: float) -> None:
        if t0 < self.t0:
            raise ValueError(f"t = {t0!r} s is before the design's t0 = {self.t0!r} s")
        if t0 == self.t0:
            for xi, x0i in zip(x0, self.x0, strict=True):
                if abs(xi - x0i) > self.x0_tol:
                    raise ValueError(
                        f"the law starts from x = {list(x0)}, the design's x0 is "
                        f"{list(self.x0)}: redesign for this initial state"
                    )

    def __call__(self, t: float, x: Sequence[float], phi: float) -> float:
        if t <= self.t0:
            self.check(x, t)
        return self.value(t, x, phi)


def min_energy_sliding_mode(
    design: MinEnergyOsmcDesign, *, input_name: str = "u"
) -> SlidingModeControl:
    """The sliding-mode law (2.18/2.20) on s = C x + phi with phi' = v*(t) of ``design``,
    for the design's nominal plant (drift C A x)."""
    C = design.C
    return SlidingModeControl(
        C=C.tolist(),
        CB=design.CB,
        drift=LinearForm((C @ design.A).tolist()),
        M=design.M,
        epsilon=design.epsilon,
        surface_rate=MinEnergySurfaceRate(design),
        input_name=input_name,
    )
