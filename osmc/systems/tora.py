"""TORA: translational oscillator with a rotational actuator (§5.2.3, eqs 5.17-5.18).

Physical model (Lagrange, rotor centre of mass at (x + e sin theta, e cos theta) with the
platform position x along the slide and theta the rotor angle about the vertical hinge):

    (M_p + m) x'' + m e (theta'' cos theta - theta'^2 sin theta) + k x = F
    (I + m e^2) theta'' + m e x'' cos theta = N

Normalisation (l. 6100-6110): z1 = sqrt((M_p + m)/(I + m e^2)) x, tau = sqrt(k/(M_p + m)) t,
v = (M_p + m) N / (k (I + m e^2)), eps = m e / sqrt((I + m e^2)(M_p + m)). With the
parameters of :class:`ToraParameters` (M_p + m = 1 kg, k = 1 N/m, I + m e^2 = 1 kg m^2,
m e = 0.1 kg m) every scale factor is 1, so the normalised model 5.17 *is* the physical one
in SI units (z1 in m, tau in s, v in N m) with eps = 0.1.

Solving the two equations for the accelerations gives eq. 5.17 exactly; with generalised
disturbance forces w_z (on the platform, N) and w_theta (on the rotor, N m):

    z1'' (1 - eps^2 cos^2 th) = -z1 + eps th'^2 sin th - eps cos th (v + w_theta) + w_z
    th'' (1 - eps^2 cos^2 th) = eps cos th (z1 - eps th'^2 sin th - w_z) + v + w_theta

Cascade transformation (5.18): x1 = z1 + eps sin th, x2 = z2 + eps th' cos th, x3 = th,
x4 = th', after which x1' = x2, x2' = -x1 + eps sin x3 (+ w_z), x3' = x4, x4' = u.

**Thesis error (l. 6127-6130).** The text prints the input map as
v = [eps cos x3 (x1 - (1 + x4^2) eps sin x3) + u] / (1 - eps^2 cos^2 x3). That is the map
*from v to u* (u = th'' from 5.17 with the roles of u and v swapped). The map that gives
x4' = u is v = (1 - eps^2 cos^2 x3) u - eps cos x3 (x1 - (1 + x4^2) eps sin x3), used here;
``printed_input_map`` keeps the printed formula so that a test can show it does not give
x4' = u.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from osmc.design.cascade import CascadeForm, CascadeTransformation
from osmc.kernels import F8, FORM, HOLD, INPUT, MAP, RATES, VEC, entry, kernel, rk4, vector
from osmc.systems.base import ContinuousPlant, RatesKernel

__all__ = [
    "ToraCascadeForm",
    "ToraParameters",
    "ToraPlant",
    "ToraTransformation",
    "from_cascade",
    "input_map",
    "printed_input_map",
    "to_cascade",
]


@dataclass(frozen=True)
class ToraParameters:
    """Physical parameters of the TORA (SPEC row 'tora'; Table 5.1 gives eps = 0.1).

    Attributes:
        total_mass: M_p + m, platform plus rotor mass, kg.
        spring: k, spring stiffness to the wall, N/m.
        rotor_inertia: I + m e^2, rotor inertia about the hinge, kg m^2.
        eccentric_moment: m e, rotor mass times eccentricity, kg m.
    """

    total_mass: float = 1.0
    spring: float = 1.0
    rotor_inertia: float = 1.0
    eccentric_moment: float = 0.1

    def __post_init__(self) -> None:
        for name in ("total_mass", "spring", "rotor_inertia", "eccentric_moment"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"ToraParameters.{name} must be finite and > 0, got {v!r}")
        eps = self.epsilon
        if not eps < 1.0:
            raise ValueError(
                f"eps = m e / sqrt((I + m e^2)(M_p + m)) must be < 1, got {eps!r} "
                f"(eccentric_moment={self.eccentric_moment!r} too large)"
            )

    @property
    def epsilon(self) -> float:
        """eps = m e / sqrt((I + m e^2)(M_p + m)) (dimensionless coupling, l. 6105)."""
        return self.eccentric_moment / math.sqrt(self.rotor_inertia * self.total_mass)

    @property
    def length_scale(self) -> float:
        """z1 / x: sqrt((M_p + m) / (I + m e^2)), 1/m."""
        return math.sqrt(self.total_mass / self.rotor_inertia)

    @property
    def time_scale(self) -> float:
        """tau / t: sqrt(k / (M_p + m)), 1/s."""
        return math.sqrt(self.spring / self.total_mass)

    @property
    def torque_scale(self) -> float:
        """v / N: (M_p + m) / (k (I + m e^2)), 1/(N m)."""
        return self.total_mass / (self.spring * self.rotor_inertia)


@kernel(RATES)
def tora_rates(t, x, u, d, p, out):
    """Eq. 5.17 with the disturbances (w_z, w_theta) = d; p = (eps,)."""
    eps = p[0]
    z1, z2, th, om = x[0], x[1], x[2], x[3]
    v = u[0] + d[1]
    wz = d[0]
    c, s = math.cos(th), math.sin(th)
    den = 1.0 - eps * eps * c * c
    out[0] = z2
    out[1] = (-z1 + eps * om * om * s - eps * c * v + wz) / den
    out[2] = om
    out[3] = (eps * c * (z1 - eps * om * om * s - wz) + v) / den


@kernel(HOLD)
def tora_hold(t, x, u, d, p, rates_at, rows, substeps, h, work, x_next):
    """RK4 across a hold interval (``osmc.kernels.rk4``), ``tora_rates`` inlined."""
    rk4(tora_rates, t, x, u, d, p, substeps, h, work, x_next)


@dataclass(frozen=True)
class ToraPlant(ContinuousPlant):
    """Eq. 5.17 in normalised units: states (z1, z2, theta1, theta2), input v, and the
    generalised disturbances (w_z on the platform, w_theta on the rotor)."""

    params: ToraParameters = ToraParameters()

    state_names = ("z1", "z2", "theta1", "theta2")
    input_names = ("v",)
    disturbance_names = ("w_z", "w_theta")

    def compiled_rates(self) -> RatesKernel:
        return RatesKernel(tora_rates, vector([self.params.epsilon]), tora_hold)


# ---------------------------------------------------------------------- 5.18 and inverse
@kernel(MAP)
def tora_to_cascade(z, p, out):
    """(z1, z2, theta1, theta2) -> (x1, x2, x3, x4) of eq. 5.18; p = (eps,)."""
    eps = p[0]
    z1, z2, th, om = z[0], z[1], z[2], z[3]
    out[0] = z1 + eps * math.sin(th)
    out[1] = z2 + eps * om * math.cos(th)
    out[2] = th
    out[3] = om


def to_cascade(z: Sequence[float], eps: float) -> tuple[float, float, float, float]:
    """(z1, z2, theta1, theta2) -> (x1, x2, x3, x4) of eq. 5.18 (``tora_to_cascade``)."""
    out = np.empty(4)
    entry(tora_to_cascade)(vector(z), vector([eps]), out)
    return tuple(out.tolist())


def from_cascade(x: Sequence[float], eps: float) -> tuple[float, float, float, float]:
    """The exact inverse of :func:`to_cascade`: (x1, x2, x3, x4) -> (z1, z2, theta1, theta2)."""
    x1, x2, x3, x4 = (float(v) for v in x)
    return (x1 - eps * math.sin(x3), x2 - eps * x4 * math.cos(x3), x3, x4)


@kernel(F8(VEC, F8, F8), inline=True)
def input_map_kernel(x, u, eps):
    """v such that theta1'' = u (derived from 5.17; the printed map is its inverse)."""
    x1, x3, x4 = x[0], x[2], x[3]
    c = math.cos(x3)
    return (1.0 - eps * eps * c * c) * u - eps * c * (x1 - (1.0 + x4 * x4) * eps * math.sin(x3))


@kernel(INPUT)
def tora_input(state, x, u, p, out):
    """The plant's v from the cascade u (:func:`input_map`); p = (eps,)."""
    out[0] = input_map_kernel(x, u[0], p[0])


def input_map(x: Sequence[float], u: float, eps: float) -> float:
    """v such that theta1'' = u (derived from 5.17; the printed map is its inverse)."""
    return input_map_kernel(vector(x), float(u), float(eps))


def printed_input_map(x: Sequence[float], u: float, eps: float) -> float:
    """The map printed below 5.18 (l. 6127-6130), kept to show it is the inverse map."""
    x1, _, x3, x4 = x
    c = math.cos(x3)
    return (eps * c * (x1 - (1.0 + x4 * x4) * eps * math.sin(x3)) + u) / (1.0 - eps * eps * c * c)


class ToraTransformation(CascadeTransformation):
    """Plant state (z1, z2, theta1, theta2) <-> cascade x (5.18); cascade u -> plant v
    (kernels ``tora_to_cascade`` and ``tora_input``)."""

    def __init__(self, params: ToraParameters = ToraParameters()) -> None:
        self.eps = float(params.epsilon)
        self._use(tora_to_cascade, tora_input, (self.eps,))


@kernel(FORM)
def tora_form(case, x, p, out):
    """f1 = -x1 + eps sin x3 - kappa eps x3, J1 = -1, J2 = 0, J3 = eps (cos x3 - kappa),
    J4 = 0, b = 1, then e4_drift (Case 1: along (x2, f1, x4, 0), e4' = -f1 - eps sin x3 x4^2)
    or f2 = 0 (Case 2); p = (eps, kappa)."""
    eps, kappa = p[0], p[1]
    x3 = x[2]
    s3 = math.sin(x3)
    f1 = -x[0] + eps * s3 - kappa * eps * x3
    out[0] = f1
    out[1], out[2], out[3], out[4], out[5] = -1.0, 0.0, eps * (math.cos(x3) - kappa), 0.0, 1.0
    out[6] = -f1 - eps * s3 * x[3] * x[3] if case == 1.0 else 0.0


class ToraCascadeForm(CascadeForm):
    """The TORA in the form 5.2 (l. 6160-6172): f1 = -x1 + eps sin x3 - kappa eps x3,
    f2 = 0, b = 1, and the fictitious disturbance d2 = kappa eps x3 (kappa = 11 in the text,
    the ``fictitious_gain``), introduced so that df1/dx3 = eps (cos x3 - kappa) never
    vanishes (Assumption 2) and f1(0, 0, x3) = 0 only at x3 = 0 (Assumption 3)."""

    n = 1

    def __init__(self, params: ToraParameters = ToraParameters(), fictitious_gain: float = 11.0):
        if not (math.isfinite(fictitious_gain) and fictitious_gain > 1.0):
            raise ValueError(
                f"fictitious_gain must be > 1 (df1/dx3 = eps (cos x3 - gain) must not vanish), "
                f"got {fictitious_gain!r}"
            )
        self.eps = float(params.epsilon)
        self.kappa = float(fictitious_gain)
        self._use(tora_form, (self.eps, self.kappa))

    def known_disturbance(self, x: Sequence[float]):
        return (0.0,), (self.kappa * self.eps * x[2],), (0.0,)
