"""The two-stage sliding-mode law for the chained form (eqs 5.37-5.48), and the adapter
that runs a chained-form law on a plant through its state transformation and input change.

:class:`ChainedFormSlidingModeControl` takes the chained state z = (x1, x2, x3, x4) of
eq. 5.35 and returns (u1, u2); see :mod:`osmc.design.chained_form` for the law's formulas
and the decisions the text leaves open (dead zone, negative powers at zero, floors).

Internal state, set by ``reset(z0, t0)`` and advanced by each call:

- ``stage``: 1 on [t0, t0 + T), 2 from t0 + T on (never back);
- ``phase``: the number m of sign changes of u1 so far in stage 1 (eq. 5.37: u1 =
  -sgn x1(0) for even m, +sgn x1(0) for odd m), with ``t_last_switch`` = t0 + m Delta;
- ``first_sign``: sgn x1(0) from z0 (+1 when x1(0) = 0, a decision: the text's sgn 0
  would give u1 = 0 and no motion of x3, x4).

Switch instants are compared with a tolerance of 1e-9 s, so that a control grid
t_k = t0 + k control_dt that lands on t0 + m Delta to rounding switches there.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

from osmc.controllers.base import Controller
from osmc.design.chained_form import ChainedFormSmcDesign
from osmc.signals import odd_power_function, real_power_function

__all__ = ["ChainedFormSlidingModeControl", "ChainedTransform", "InChainedCoordinates"]

_TIME_TOL = 1e-9  # s


class ChainedFormSlidingModeControl(Controller):
    """Two-stage chained-form SMC: u1 of 5.37 then 5.47, u2 of 5.44-5.46 and 5.48.

    Diagnostics: ``stage`` (1 or 2), ``sigma`` (the sign of u1 that selects the surfaces
    s^+ or s^-; +1 at u1 = 0), ``s1``, ``s2`` (eqs 5.38-5.43 for that sign), ``u1``, ``u2``
    and ``u2_eq`` (u2 without its switching part -sigma M sgn(s2); 0 in the dead zone).
    """

    input_names = ("u1", "u2")
    diagnostic_names = ("stage", "sigma", "s1", "s2", "u1", "u2", "u2_eq")

    def __init__(self, design: ChainedFormSmcDesign) -> None:
        self.design = design
        self.control_dt = design.control_dt
        self._delta = float(design.switching_interval)
        self._t_stage = float(design.first_stage_duration)
        self._p1, self._q1 = int(design.p1), int(design.q1)
        self._p2, self._q2 = int(design.p2), int(design.q2)
        self._c1, self._c2 = float(design.c1), float(design.c2)
        self._r1, self._r2 = self._p1 / self._q1, self._p2 / self._q2
        self._m = float(design.switching_gain)
        self._k = float(design.second_stage_gain)
        self._eps = float(design.dead_zone)
        self._x4_floor = float(design.x4_floor)
        self._s1_floor = float(design.s1_floor)
        # The four fractional powers of the law, checked and bound once (osmc.signals).
        p1, q1, p2, q2 = self._p1, self._q1, self._p2, self._q2
        self._x4_r1 = odd_power_function(p1, q1)  # x4^r1
        self._s1_r2 = odd_power_function(p2, q2)  # s1^r2
        self._x4_r1m1 = real_power_function(p1 - q1, q1, self._x4_floor)  # x4^(r1 - 1)
        self._x4_r1m2 = real_power_function(p1 - 2 * q1, q1, self._x4_floor)  # x4^(r1 - 2)
        self._s1_r2m1 = real_power_function(p2 - q2, q2, self._s1_floor)  # s1^(r2 - 1)
        self.reset((1.0, 0.0, 0.0, 0.0), 0.0)

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != 4:
            raise ValueError(f"x0 must be the chained state (x1, x2, x3, x4), got {list(x0)}")
        if not all(math.isfinite(v) for v in x0):
            raise ValueError(f"x0 must be finite, got {list(x0)}")
        self.t0 = float(t0)
        self.first_sign = -1.0 if x0[0] < 0.0 else 1.0
        self.stage = 1
        self.phase = 0
        self.t_last_switch = self.t0
        self._t_prev = self.t0

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        if t < self._t_prev - _TIME_TOL:
            raise ValueError(f"time went back from {self._t_prev!r} s to {t!r} s; call reset")
        self._t_prev = t
        x1, x2, x3, x4 = x
        stage = self.stage
        if stage == 1 and t >= self.t0 + self._t_stage - _TIME_TOL:
            stage = self.stage = 2
        if stage == 1:
            while t >= self.t_last_switch + self._delta - _TIME_TOL:
                self.phase += 1
                self.t_last_switch = self.t0 + self.phase * self._delta
            u1 = -self.first_sign if self.phase % 2 == 0 else self.first_sign
            active = True
        else:
            u1 = -self._k * x1
            active = abs(u1) > self._eps
        sigma = -1.0 if u1 < 0.0 else 1.0

        c1, c2, r1, r2 = self._c1, self._c2, self._r1, self._r2
        x4_r1m1 = self._x4_r1m1(x4)  # x4^(r1 - 1)
        s1 = x3 + sigma * c1 * self._x4_r1(x4)
        ds1 = sigma * x2 + c1 * r1 * x4_r1m1 * x3
        s2 = ds1 + c2 * self._s1_r2(s1)
        if active:
            x4_r1m2 = self._x4_r1m2(x4)  # x4^(r1 - 2)
            s1_r2m1 = self._s1_r2m1(s1)  # s1^(r2 - 1)
            u2_eq = (
                -c1 * r1 * ((r1 - 1.0) * x4_r1m2 * x3 * x3 + x4_r1m1 * x2)
                - sigma * c2 * r2 * s1_r2m1 * ds1
            )
            # sign(s2), inlined
            u2 = u2_eq - sigma * self._m * (1.0 if s2 > 0.0 else (-1.0 if s2 < 0.0 else 0.0))
        else:
            u2_eq = u2 = 0.0
        return (u1, u2), (1.0 if stage == 1 else 2.0, sigma, s1, s2, u1, u2, u2_eq)


class ChainedTransform(Protocol):
    """A state transformation to the chained form and the matching input change."""

    plant_input_names: tuple[str, ...]

    def to_chained(self, state: Sequence[float]) -> tuple[float, ...]: ...

    def input_from_chained(
        self, state: Sequence[float], u: Sequence[float]
    ) -> tuple[float, ...]: ...


class InChainedCoordinates(Controller):
    """Runs a law written for the chained form on a plant: z = to_chained(x), (u1, u2) =
    law(t, z), plant input = input_from_chained(x, u). Diagnostics and period are the law's.
    """

    def __init__(self, law: Controller, transform: ChainedTransform) -> None:
        self.law = law
        self.transform = transform
        self.input_names = tuple(transform.plant_input_names)
        self.diagnostic_names = law.diagnostic_names
        self.control_dt = law.control_dt
        # Hot path: the bound methods, looked up once.
        self._law = law.__call__
        self._to_chained = transform.to_chained
        self._input_from_chained = transform.input_from_chained

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        self.law.reset(self.transform.to_chained(x0), t0)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        u, diag = self._law(t, self._to_chained(x))
        return self._input_from_chained(x, u), diag
