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

Both are compiled (:mod:`osmc.kernels`): the law is the kernel ``chained_smc_law``, its
state (t0, sgn x1(0), stage, phase, t_last_switch, the previous call's time) the vector
``z``; ``InChainedCoordinates`` runs it through a transformation's kernels (``to_chained``,
``input_from_chained``) where the transformation has them (:class:`ChainedTransform`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from osmc.controllers.base import CompiledController, Controller
from osmc.design.chained_form import ChainedFormSmcDesign
from osmc.kernels import LAW, address, as_input, as_law, as_map, kernel, vector
from osmc.signals import odd_power, odd_root, real_root, sign

__all__ = ["ChainedFormSlidingModeControl", "ChainedTransform", "InChainedCoordinates"]

_TIME_TOL = 1e-9  # s
_T0, _SIGN0, _STAGE, _PHASE, _T_SWITCH, _T_PREV = range(6)  # the law's state z


@kernel(LAW)
def chained_smc_law(t, x, p, z, u, g, parts):
    """Eqs 5.37-5.48 on the chained state x = (x1, x2, x3, x4): u = (u1, u2), g = (stage,
    sigma, s1, s2, u1, u2, u2_eq). p = (Delta, T, c1, c2, r1, r2, M, k, epsilon, then
    (r, odd, floor) of x4^(r1 - 1), x4^(r1 - 2), s1^(r2 - 1)); z as the module says."""
    delta, t_stage, c1, c2, r1, r2, m, k, eps = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8]
    z[_T_PREV] = t
    x1, x2, x3, x4 = x[0], x[1], x[2], x[3]
    if z[_STAGE] == 1.0 and t >= z[_T0] + t_stage - _TIME_TOL:
        z[_STAGE] = 2.0
    if z[_STAGE] == 1.0:
        while t >= z[_T_SWITCH] + delta - _TIME_TOL:
            z[_PHASE] += 1.0
            z[_T_SWITCH] = z[_T0] + z[_PHASE] * delta
        u1 = -z[_SIGN0] if z[_PHASE] % 2.0 == 0.0 else z[_SIGN0]
        active = True
    else:
        u1 = -k * x1
        active = abs(u1) > eps
    sigma = -1.0 if u1 < 0.0 else 1.0

    x4_r1m1 = real_root(x4, p[9], p[10], p[11])  # x4^(r1 - 1)
    s1 = x3 + sigma * c1 * odd_root(x4, r1)
    ds1 = sigma * x2 + c1 * r1 * x4_r1m1 * x3
    s2 = ds1 + c2 * odd_root(s1, r2)
    if active:
        x4_r1m2 = real_root(x4, p[12], p[13], p[14])  # x4^(r1 - 2)
        s1_r2m1 = real_root(s1, p[15], p[16], p[17])  # s1^(r2 - 1)
        u2_eq = (
            -c1 * r1 * ((r1 - 1.0) * x4_r1m2 * x3 * x3 + x4_r1m1 * x2)
            - sigma * c2 * r2 * s1_r2m1 * ds1
        )
        u2 = u2_eq - sigma * m * sign(s2)
    else:
        u2_eq = u2 = 0.0
    u[0], u[1] = u1, u2
    g[0], g[1], g[2], g[3] = z[_STAGE], sigma, s1, s2
    g[4], g[5], g[6] = u1, u2, u2_eq


def _root(num: int, den: int, floor: float) -> tuple[float, float, float]:
    """(r, odd, floor) of x^(num / den) for ``real_root``."""
    return num / den, 1.0 if num % 2 == 1 else 0.0, floor


class ChainedFormSlidingModeControl(CompiledController):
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
        p1, q1, p2, q2 = int(design.p1), int(design.q1), int(design.p2), int(design.q2)
        odd_power(1.0, p1, q1), odd_power(1.0, p2, q2)  # the checks of the exponents
        x4_floor, s1_floor = float(design.x4_floor), float(design.s1_floor)
        p = [
            float(design.switching_interval),
            float(design.first_stage_duration),
            float(design.c1),
            float(design.c2),
            p1 / q1,
            p2 / q2,
            float(design.switching_gain),
            float(design.second_stage_gain),
            float(design.dead_zone),
            *_root(p1 - q1, q1, x4_floor),  # x4^(r1 - 1)
            *_root(p1 - 2 * q1, q1, x4_floor),  # x4^(r1 - 2)
            *_root(p2 - q2, q2, s1_floor),  # s1^(r2 - 1)
        ]
        self._use(chained_smc_law, vector(p), np.zeros(6), n_x=4)
        self.reset((1.0, 0.0, 0.0, 0.0), 0.0)

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != 4:
            raise ValueError(f"x0 must be the chained state (x1, x2, x3, x4), got {list(x0)}")
        if not all(math.isfinite(v) for v in x0):
            raise ValueError(f"x0 must be finite, got {list(x0)}")
        t0 = float(t0)
        self._kernel.z[:] = (t0, -1.0 if x0[0] < 0.0 else 1.0, 1.0, 0.0, t0, t0)

    @property
    def t0(self) -> float:
        return float(self._kernel.z[_T0])

    @property
    def first_sign(self) -> float:
        return float(self._kernel.z[_SIGN0])

    @property
    def stage(self) -> int:
        return int(self._kernel.z[_STAGE])

    @property
    def phase(self) -> int:
        return int(self._kernel.z[_PHASE])

    @property
    def t_last_switch(self) -> float:
        return float(self._kernel.z[_T_SWITCH])

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        before = float(self._kernel.z[_T_PREV])
        if t < before - _TIME_TOL:
            raise ValueError(f"time went back from {before!r} s to {t!r} s; call reset")
        return super().__call__(t, x)


class ChainedTransform(Protocol):
    """A state transformation to the chained form and the matching input change.

    A transformation with kernels also has ``chained_kernel`` (``osmc.kernels.MAP``: state
    -> chained state), ``input_kernel`` (``INPUT``: (state, chained state, (u1, u2), p,
    plant input)) and their parameters ``p``; the law then runs compiled."""

    plant_input_names: tuple[str, ...]

    def to_chained(self, state: Sequence[float]) -> tuple[float, ...]: ...

    def input_from_chained(
        self, state: Sequence[float], u: Sequence[float]
    ) -> tuple[float, ...]: ...


@kernel(LAW)
def _in_chained(t, x, p, z, u, g, parts):
    """y = to_chained(x) (the MAP at parts[:2]) kept in z[:n], the chained law (parts[4:6],
    its parts parts[6:], its parameters p[o:], its state z[n + 2:]) writing (u1, u2) to
    z[n:n + 2], then u = input_from_chained(x, y, (u1, u2)) (the INPUT at parts[2:4]) with
    the transformation's parameters p[2:o]; p = (n, o, ...)."""
    n, o = int(p[0]), int(p[1])
    y, v = z[:n], z[n : n + 2]
    as_map(parts[0], parts[1])(x, p[2:o], y)
    as_law(parts[4], parts[5])(t, y, p[o:], z[n + 2 :], v, g, parts[6:])
    as_input(parts[2], parts[3])(x, y, v, p[2:o], u)


class InChainedCoordinates(CompiledController):
    """Runs a law written for the chained form on a plant: z = to_chained(x), (u1, u2) =
    law(t, z), plant input = input_from_chained(x, u). Diagnostics and period are the law's.

    Compiled (kernel ``_in_chained``) when the law is and the transformation has kernels;
    the law's state then lives in this law's ``z``. Otherwise it runs from Python.
    """

    def __init__(self, law: Controller, transform: ChainedTransform) -> None:
        self.law = law
        self.transform = transform
        self.input_names = tuple(transform.plant_input_names)
        self.diagnostic_names = law.diagnostic_names
        self.control_dt = law.control_dt
        inside = law.compiled()
        chained: Any = getattr(transform, "chained_kernel", None)
        if inside is None or chained is None:
            self._kernel = None
            return
        n = int(transform.n_chained)
        tp = vector(transform.p)
        z = vector([*np.zeros(n + 2), *inside.z])
        self._use(
            _in_chained,
            vector([n, 2 + len(tp), *tp, *inside.p]),
            z,
            [*address(chained), *address(transform.input_kernel), *inside.address,
             *inside.parts],
            n_x=n,  # a diffeomorphism: as many chained states as plant states
        )  # fmt: skip
        law._share(z[n + 2 :])

    def compiled(self) -> Any:
        return self._kernel

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        self.law.reset(self.transform.to_chained(x0), t0)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        if self._kernel is None:
            u, diag = self.law(t, self.transform.to_chained(x))
            return self.transform.input_from_chained(x, u), diag
        self.transform.to_chained(x)  # raises outside the chart (the loops test the domain)
        return super().__call__(t, x)
