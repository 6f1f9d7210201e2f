"""The kinematic car of eq. 5.36 (§5.3.1, l. 6703-6721) and its chained form (l. 6723-6758).

State (rear-axle pose and steering), SI units::

    x      m    position of the centre of the rear axle along the world X axis
    y      m    position of the centre of the rear axle along the world Y axis
    theta  rad  heading of the car body from the X axis
    phi    rad  steering angle of the front wheels relative to the body

Inputs: ``v1`` (m/s), the forward velocity of the rear wheels, and ``v2`` (rad/s), the
steering rate. Eq. 5.36::

    x' = v1 cos(theta),  y' = v1 sin(theta),  theta' = (v1 / l) tan(phi),  phi' = v2

The disturbance channels ``d_v1`` (m/s) and ``d_v2`` (rad/s) add to the two inputs (a
velocity error of the drive and of the steering servo, e.g. the wheel slip of the rigid-body
car); the dissertation simulates the car without disturbance.

Chained form (eq. 5.35 with n = 4) by the local state transformation below eq. 5.36::

    x1 = x,  x2 = sec(theta)^3 tan(phi) / l,  x3 = tan(theta),  x4 = y

and the input change (l. 6750-6756)::

    v1 = u1 / cos(theta)
    v2 = -(3 / l) sin(phi)^2 tan(theta) sec(theta) u1 + l cos(phi)^2 cos(theta)^3 u2

Both are diffeomorphisms on |theta| < pi/2, |phi| < pi/2 (the principal branches; the
inverse uses arctan); at |theta| = pi/2 the transformation (sec, tan) and at |phi| = pi/2
the model 5.36 itself (tan phi) are singular, which ``domain_violation`` reports.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from osmc.design.checks import check_positive
from osmc.kernels import DOMAIN, HOLD, INPUT, MAP, RATES, entry, kernel, rk4, vector
from osmc.systems.base import ContinuousPlant, DomainKernel, RatesKernel

__all__ = ["DubinsCar", "DubinsCarChainedTransform", "DubinsCarParameters"]

_HALF_PI = 0.5 * math.pi


@dataclass(frozen=True)
class DubinsCarParameters:
    """Constants of eq. 5.36.

    Attributes:
        wheelbase: l, m, the distance from the rear axle to the front axle (§5.3.3 takes
            l = 1, l. 6953).
    """

    wheelbase: float = 1.0

    def __post_init__(self) -> None:
        check_positive("wheelbase (l of eq. 5.36, m)", self.wheelbase)


def _singularity(theta: float, phi: float) -> str | None:
    if not abs(theta) < _HALF_PI:
        return (
            f"|theta| = {abs(theta):.6g} rad >= pi/2: the chained-form transformation "
            "(sec theta, tan theta) is singular"
        )
    if not abs(phi) < _HALF_PI:
        return f"|phi| = {abs(phi):.6g} rad >= pi/2: tan(phi) of eq. 5.36 is singular"
    return None


@kernel(RATES)
def dubins_rates(t, x, u, d, p, out):
    """Eq. 5.36 driven by u + d; p = (l,)."""
    theta, phi = x[2], x[3]
    v1 = u[0] + d[0]
    v2 = u[1] + d[1]
    out[0] = v1 * math.cos(theta)
    out[1] = v1 * math.sin(theta)
    out[2] = v1 * math.tan(phi) / p[0]
    out[3] = v2


@kernel(HOLD)
def dubins_hold(t, x, u, d, p, rates_at, rows, substeps, h, work, x_next):
    """RK4 across a hold interval (``osmc.kernels.rk4``), ``dubins_rates`` inlined."""
    rk4(dubins_rates, t, x, u, d, p, substeps, h, work, x_next)


@kernel(DOMAIN)
def dubins_domain(x, p):
    """0 inside |theta| < pi/2, |phi| < pi/2; else 1 (theta outside, or NaN) or 2 (phi), as
    ``domain_violation`` tests it."""
    theta, phi = x[2], x[3]
    if -_HALF_PI < theta < _HALF_PI and -_HALF_PI < phi < _HALF_PI:
        return 0
    if not abs(theta) < _HALF_PI:
        return 1
    return 2


@dataclass(frozen=True)
class DubinsCar(ContinuousPlant):
    """The kinematic car of eq. 5.36 (no-slip rear-wheel drive, front-wheel steering)."""

    parameters: DubinsCarParameters = field(default_factory=DubinsCarParameters)

    state_names = ("x", "y", "theta", "phi")
    input_names = ("v1", "v2")
    disturbance_names = ("d_v1", "d_v2")

    def compiled_rates(self) -> RatesKernel:
        return RatesKernel(dubins_rates, vector([self.parameters.wheelbase]), dubins_hold)

    def compiled_domain(self) -> DomainKernel:
        return DomainKernel(dubins_domain, vector([]))

    def domain_violation(self, x: np.ndarray) -> str | None:
        theta, phi = x[2], x[3]
        if -_HALF_PI < theta < _HALF_PI and -_HALF_PI < phi < _HALF_PI:
            return None
        return _singularity(float(theta), float(phi))


# The powers of the chained form are C's pow, as Python's ``**`` computes them, not
# products: sec^3 is pow(sec, 3.0) (x * x * x differs in the last bit for 1 argument in 4),
# and the squares are pow(x, 2.0) with the 2.0 read from p, since LLVM folds a literal
# pow(x, 2.0) into x * x (which differs for 1 argument in 1000). The law switches on
# sgn(s2): a last-bit change of v2 grows into a different chattering sequence and a car
# 5 cm away at 8 s, so these bits are the ones the figures were computed with.
_SQUARE = 2.0


@kernel(MAP)
def dubins_to_chained(state, p, out):
    """(x, y, theta, phi) -> (x1, x2, x3, x4) = (x, sec^3 theta tan phi / l, tan theta, y);
    p = (l, 2.0), the powers as Python's ``**`` takes them (``_SQUARE``)."""
    theta = state[2]
    sec = 1.0 / math.cos(theta)
    out[0] = state[0]
    out[1] = math.pow(sec, 3.0) * math.tan(state[3]) / p[0]
    out[2] = math.tan(theta)
    out[3] = state[1]


@kernel(INPUT)
def dubins_input(state, z, u, p, out):
    """(u1, u2) of eq. 5.35 -> (v1, v2) of eq. 5.36 at ``state`` (l. 6750-6756); p = (l,
    2.0), the powers as Python's ``**`` takes them (``_SQUARE``)."""
    theta, phi = state[2], state[3]
    u1, u2 = u[0], u[1]
    l, two = p[0], p[1]  # l: the dissertation's symbol
    c, s = math.cos(theta), math.sin(theta)
    cphi, sphi = math.cos(phi), math.sin(phi)
    out[0] = u1 / c
    out[1] = (
        -(3.0 / l) * math.pow(sphi, two) * (s / c) / c * u1
        + l * math.pow(cphi, two) * math.pow(c, 3.0) * u2
    )


@dataclass(frozen=True)
class DubinsCarChainedTransform:
    """The state transformation and input change that put eq. 5.36 into eq. 5.35 (n = 4):
    the kernels ``dubins_to_chained`` and ``dubins_input`` (``chained_kernel``,
    ``input_kernel``, parameters ``p``), which the methods call. Each method raises
    ValueError on a state outside |theta| < pi/2, |phi| < pi/2, where the map is not a
    diffeomorphism.
    """

    parameters: DubinsCarParameters = field(default_factory=DubinsCarParameters)

    plant_input_names = ("v1", "v2")
    n_chained = 4

    @property
    def chained_kernel(self) -> Any:
        return dubins_to_chained

    @property
    def input_kernel(self) -> Any:
        return dubins_input

    @property
    def p(self) -> np.ndarray:
        return vector([self.parameters.wheelbase, _SQUARE])

    def _check(self, theta: float, phi: float) -> None:
        if -_HALF_PI < theta < _HALF_PI and -_HALF_PI < phi < _HALF_PI:
            return  # inside the chart (the common case, without a call)
        why = _singularity(theta, phi)
        if why is not None:
            raise ValueError(f"state outside the chained-form chart: {why}")

    def _chart(self, state: Sequence[float]) -> np.ndarray:
        """``state`` as a vector of 4, checked to lie in the chart (the kernels do not check)."""
        state = vector(state)
        if state.shape[0] != 4:
            raise ValueError(f"state must be (x, y, theta, phi), got {state.tolist()}")
        self._check(float(state[2]), float(state[3]))  # raises, naming the singularity
        return state

    def to_chained(self, state: Sequence[float]) -> tuple[float, float, float, float]:
        """(x, y, theta, phi) -> (x1, x2, x3, x4)."""
        state = self._chart(state)
        out = np.empty(4)
        entry(dubins_to_chained)(state, self.p, out)
        return tuple(out.tolist())

    def from_chained(self, z: Sequence[float]) -> tuple[float, float, float, float]:
        """(x1, x2, x3, x4) -> (x, y, theta, phi), the exact inverse of ``to_chained``."""
        x1, x2, x3, x4 = z
        theta = math.atan(x3)
        phi = math.atan(self.parameters.wheelbase * x2 * math.cos(theta) ** 3)
        return (x1, x4, theta, phi)

    def input_from_chained(self, state: Sequence[float], u: Sequence[float]) -> tuple[float, float]:
        """(u1, u2) of eq. 5.35 -> (v1, v2) of eq. 5.36 at ``state`` (l. 6750-6756)."""
        state = self._chart(state)
        out = np.empty(2)
        entry(dubins_input)(state, state, vector(u).reshape(2), self.p, out)
        return tuple(out.tolist())

    def input_to_chained(self, state: Sequence[float], v: Sequence[float]) -> tuple[float, float]:
        """(v1, v2) -> (u1, u2), the exact inverse of ``input_from_chained``."""
        _, _, theta, phi = state
        self._check(theta, phi)
        v1, v2 = v
        l = self.parameters.wheelbase
        c, s = math.cos(theta), math.sin(theta)
        cphi, sphi = math.cos(phi), math.sin(phi)
        u1 = v1 * c
        u2 = (v2 + (3.0 / l) * sphi**2 * (s / c) / c * u1) / (l * cphi**2 * c**3)
        return (u1, u2)
