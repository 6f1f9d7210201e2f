"""Inverted pendulum of §3.6 (eqs 3.70-3.72, Table 3.1, l. 3640-3700).

Physical model (3.70): a rigid body on a hinge, angle theta from the upright (``x1 = 0 is
upright``, positive either way as long as torque and angle share the sense)::

    theta' = omega
    J omega' = m g l sin(theta) - beta omega + tau + d

With x1 = theta, x2 = omega, u = tau / J and xi = d / J this is (3.71)::

    x1' = x2
    x2' = (m g l / J) sin x1 - (beta / J) x2 + u + xi

and with Table 3.1 (m g l / J = 10 s^-2, beta / J = 10 s^-1) the model (3.72) of the class
(3.1): x2' = f(x) + u + xi, f(x) = 10 sin x1 - 10 x2.

Control-affine form used by the Chapter 3 procedures: x' = F(x) + B (u + xi) with
F(x) = [x2, f(x)] and B = [0, 1]; :meth:`InvertedPendulum.drift` is the scalar f(x) of
(3.1), :meth:`InvertedPendulum.drift_series` its Taylor polynomial (HJB series, §3.3) and
:meth:`InvertedPendulum.drift_factor` the factorisation f(x) = K(x) x of (3.64) with
K(x) = [a sinc(x1 / pi), -b] (3.101-3.102).

Units: u and xi are angular accelerations (rad/s^2) in the reduced model; the MuJoCo twin
applies the torque J u (N m) and the disturbance torque d = J xi (N m).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from osmc.design.polynomial import Polynomial
from osmc.disturbances import BandLimitedNoise
from osmc.kernels import F8, HOLD, RATES, TERMS, Terms, kernel, rk4, vector
from osmc.systems.base import ContinuousPlant, RatesKernel

__all__ = [
    "InvertedPendulum",
    "PendulumParameters",
    "torque_noise",
]


@dataclass(frozen=True)
class PendulumParameters:
    """Table 3.1 (l. 3690-3700).

    Attributes:
        m: mass of the pendulum, kg (m).
        l: distance from the pivot to the centre of mass, m (l).
        J: moment of inertia about the pivot, kg m^2 (J).
        beta: viscous friction coefficient at the pivot, N m s/rad (beta).
        g: gravitational acceleration, m/s^2 (g).
    """

    m: float = 0.1  # kg, Table 3.1
    l: float = 0.1  # m, Table 3.1
    J: float = 0.01  # kg m^2, Table 3.1
    beta: float = 0.1  # N m s/rad, Table 3.1
    g: float = 10.0  # m/s^2, Table 3.1

    def __post_init__(self) -> None:
        for name in ("m", "l", "J", "g"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be > 0, got {value!r}")
        if not (math.isfinite(self.beta) and self.beta >= 0.0):
            raise ValueError(f"beta must be >= 0 N m s/rad, got {self.beta!r}")

    @property
    def a(self) -> float:
        """m g l / J, s^-2: the gravity coefficient of (3.71) (10 for Table 3.1)."""
        return self.m * self.g * self.l / self.J

    @property
    def b(self) -> float:
        """beta / J, s^-1: the damping coefficient of (3.71) (10 for Table 3.1)."""
        return self.beta / self.J


@kernel(F8(F8), inline=True)
def sin_ratio(x: float) -> float:
    """sin(x)/x, 1 at x = 0: by its series 1 - x^2/6 for |x| < 1e-4 (relative error below
    1e-17 there)."""
    return 1.0 - x * x / 6.0 if abs(x) < 1e-4 else math.sin(x) / x


@kernel(F8(F8, F8, F8, F8), inline=True)
def pendulum_drift(a: float, b: float, x1: float, x2: float) -> float:
    """f(x) = a sin x1 - b x2 of (3.1)/(3.72)."""
    return a * math.sin(x1) - b * x2


@kernel(RATES)
def pendulum_rates(t, x, u, d, p, out):
    """(3.71): x1' = x2, x2' = f(x) + u + xi; p = (a, b)."""
    out[0] = x[1]
    out[1] = pendulum_drift(p[0], p[1], x[0], x[1]) + (u[0] + d[0])


@kernel(HOLD)
def pendulum_hold(t, x, u, d, p, rates_at, rows, substeps, h, work, x_next):
    """RK4 across a hold interval (``osmc.kernels.rk4``), ``pendulum_rates`` inlined."""
    rk4(pendulum_rates, t, x, u, d, p, substeps, h, work, x_next)


@kernel(TERMS)
def pendulum_terms(x, p, w):
    """The terms Chapter 3's parts read: w = (f(x), K(x)) with f = K(x) x (3.101):
    ``pendulum_drift`` and a ``sin_ratio``, sharing one sine."""
    a, b, x1 = p[0], p[1], x[0]
    s = math.sin(x1)  # once: pendulum_drift's and sin_ratio's (the same value)
    w[0] = a * s - b * x[1]
    w[1] = a * (1.0 - x1 * x1 / 6.0 if abs(x1) < 1e-4 else s / x1)
    w[2] = -b


@dataclass(frozen=True)
class InvertedPendulum(ContinuousPlant):
    """x1' = x2, x2' = a sin x1 - b x2 + u + xi (3.71); x1 = 0 is upright.

    States: x1 = theta (rad), x2 = omega (rad/s). Input: u = tau / J (rad/s^2).
    Disturbance: xi = d / J (rad/s^2).
    """

    params: PendulumParameters = field(default_factory=PendulumParameters)
    # a = m g l / J and b = beta / J as Python floats (the kernels' parameters).
    _a: float = field(init=False, repr=False, compare=False)
    _b: float = field(init=False, repr=False, compare=False)

    state_names = ("x1", "x2")
    input_names = ("u",)
    disturbance_names = ("xi",)

    def __post_init__(self) -> None:
        if not isinstance(self.params, PendulumParameters):
            raise ValueError(f"params must be PendulumParameters, got {self.params!r}")
        object.__setattr__(self, "_a", float(self.params.a))
        object.__setattr__(self, "_b", float(self.params.b))

    # ------------------------------------------------------------------ model
    def drift(self, x: Sequence[float]) -> float:
        """f(x) = a sin x1 - b x2 of (3.1)/(3.72), rad/s^2."""
        return pendulum_drift(self._a, self._b, float(x[0]), float(x[1]))

    def compiled_rates(self) -> RatesKernel:
        return RatesKernel(pendulum_rates, vector([self._a, self._b]), pendulum_hold)

    def terms(self) -> Terms:
        """f(x) and K(x) for the parts of Chapter 3's laws (``pendulum_terms``)."""
        return Terms(pendulum_terms, (self._a, self._b), 3)

    def linearization(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of the linearisation at the upright equilibrium x = 0."""
        p = self.params
        return np.array([[0.0, 1.0], [p.a, -p.b]]), np.array([[0.0], [1.0]])

    # ------------------------------------------------------- Chapter 3 helpers
    def drift_series(self, degree: int) -> Polynomial:
        """Taylor polynomial of f(x) about 0 up to total ``degree`` (in x1, x2):
        a (x1 - x1^3/3! + x1^5/5! - ...) - b x2."""
        if degree < 1:
            raise ValueError(f"degree must be >= 1, got {degree!r}")
        p = self.params
        coeffs: dict[tuple[int, int], float] = {(0, 1): -p.b}
        for k in range(1, degree + 1, 2):
            coeffs[(k, 0)] = p.a * (-1.0) ** ((k - 1) // 2) / math.factorial(k)
        return Polynomial.from_dict(2, coeffs)

    def drift_factor(self, x: Sequence[float]) -> tuple[float, float]:
        """K(x) with f(x) = K(x) x (3.64, 3.101): [a sinc(x1/pi), -b], where
        sinc(a) = sin(pi a)/(pi a), sinc(0) = 1 (3.102), i.e. a sin(x1)/x1."""
        return (self._a * sin_ratio(float(x[0])), -self._b)

    # --------------------------------------------------------------- units
    def torque(self, u: float) -> float:
        """Control torque tau = J u, N m."""
        return self.params.J * u

    def xi_from_torque(self, d: float) -> float:
        """xi = d / J, rad/s^2, for a disturbance torque d (N m)."""
        return d / self.params.J


def torque_noise(
    plant: InvertedPendulum,
    *,
    seed: int,
    sample_time: float,
    std_torque: float,
    bound_torque: float,
) -> BandLimitedNoise:
    """Band-limited white noise disturbance d (N m) expressed as xi = d / J (rad/s^2).

    The dissertation gives only |d| < 0.05 N m (l. 3660) and one realisation (Fig. 3.2);
    the sample time, standard deviation and seed are the caller's documented choices.
    """
    J = plant.params.J
    return BandLimitedNoise(
        sample_time=sample_time, std=std_torque / J, bound=bound_torque / J, seed=seed
    )
