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

import numpy as np

from osmc.design.checks import check_positive
from osmc.systems.base import ContinuousPlant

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


@dataclass(frozen=True)
class DubinsCar(ContinuousPlant):
    """The kinematic car of eq. 5.36 (no-slip rear-wheel drive, front-wheel steering)."""

    parameters: DubinsCarParameters = field(default_factory=DubinsCarParameters)

    state_names = ("x", "y", "theta", "phi")
    input_names = ("v1", "v2")
    disturbance_names = ("d_v1", "d_v2")

    def rates(self, t: float, x: Sequence[float], u: Sequence[float], d: Sequence[float]):
        theta, phi = x[2], x[3]
        v1 = u[0] + d[0]
        v2 = u[1] + d[1]
        return (
            v1 * math.cos(theta),
            v1 * math.sin(theta),
            v1 * math.tan(phi) / self.parameters.wheelbase,
            v2,
        )

    def domain_violation(self, x: np.ndarray) -> str | None:
        theta, phi = x[2], x[3]
        if -_HALF_PI < theta < _HALF_PI and -_HALF_PI < phi < _HALF_PI:
            return None
        return _singularity(float(theta), float(phi))


@dataclass(frozen=True)
class DubinsCarChainedTransform:
    """The state transformation and input change that put eq. 5.36 into eq. 5.35 (n = 4).

    Plain-float methods (they run on the control hot path). Each raises ValueError on a
    state outside |theta| < pi/2, |phi| < pi/2, where the map is not a diffeomorphism.
    """

    parameters: DubinsCarParameters = field(default_factory=DubinsCarParameters)

    plant_input_names = ("v1", "v2")

    def _check(self, theta: float, phi: float) -> None:
        if -_HALF_PI < theta < _HALF_PI and -_HALF_PI < phi < _HALF_PI:
            return  # inside the chart (the common case, without a call)
        why = _singularity(theta, phi)
        if why is not None:
            raise ValueError(f"state outside the chained-form chart: {why}")

    def to_chained(self, state: Sequence[float]) -> tuple[float, float, float, float]:
        """(x, y, theta, phi) -> (x1, x2, x3, x4)."""
        x, y, theta, phi = state
        if not (-_HALF_PI < theta < _HALF_PI and -_HALF_PI < phi < _HALF_PI):
            self._check(theta, phi)  # raises, naming the singularity
        sec = 1.0 / math.cos(theta)
        return (x, sec**3 * math.tan(phi) / self.parameters.wheelbase, math.tan(theta), y)

    def from_chained(self, z: Sequence[float]) -> tuple[float, float, float, float]:
        """(x1, x2, x3, x4) -> (x, y, theta, phi), the exact inverse of ``to_chained``."""
        x1, x2, x3, x4 = z
        theta = math.atan(x3)
        phi = math.atan(self.parameters.wheelbase * x2 * math.cos(theta) ** 3)
        return (x1, x4, theta, phi)

    def input_from_chained(self, state: Sequence[float], u: Sequence[float]) -> tuple[float, float]:
        """(u1, u2) of eq. 5.35 -> (v1, v2) of eq. 5.36 at ``state`` (l. 6750-6756)."""
        _, _, theta, phi = state
        if not (-_HALF_PI < theta < _HALF_PI and -_HALF_PI < phi < _HALF_PI):
            self._check(theta, phi)  # raises, naming the singularity
        u1, u2 = u
        l = self.parameters.wheelbase  # the dissertation's symbol
        c, s = math.cos(theta), math.sin(theta)
        cphi, sphi = math.cos(phi), math.sin(phi)
        v1 = u1 / c
        v2 = -(3.0 / l) * sphi**2 * (s / c) / c * u1 + l * cphi**2 * c**3 * u2
        return (v1, v2)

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
