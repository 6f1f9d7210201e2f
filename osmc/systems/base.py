"""The plant interface shared by every reduced model.

A plant is a frozen description of a dynamical system with named states, inputs and
disturbance channels. Continuous-time plants give ``f(t, x, u, d)``; discrete-time plants
give ``step(x, u, d)`` with their sample time. Linear plants also give their matrices, so
the analytic backend can use the exact zero-order-hold discretisation.

Conventions (all plants):
- ``x``, ``u``, ``d`` are 1-D sequences of floats of lengths ``n_states``, ``n_inputs``
  and ``n_disturbances`` (the analytic backend's RK4 passes lists, the scipy method
  arrays: ``f`` indexes them elementwise and returns a 1-D list, tuple or array); ``u`` is
  in the reduced model's own units (the unit the dissertation's control law is written in,
  e.g. the pendulum's u is an angular acceleration, rad/s^2).
- ``domain_violation(x)`` returns a message when x (a sequence of floats: the backends
  pass a list) leaves the set on which the model is valid (e.g. the quadrotor's Euler-angle
  singularity), ``None`` otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from osmc.kernels import HOLD, RATES, address, entry, everywhere, kernel, rk4, vector

__all__ = [
    "ContinuousPlant",
    "DiscretePlant",
    "DomainKernel",
    "LinearPlant",
    "RatesKernel",
    "check_vector",
]


@dataclass(frozen=True)
class RatesKernel:
    """A plant's x' as the compiled integrators run it: ``kernel`` (signature
    ``osmc.kernels.RATES``) with parameters ``p``; ``hold``, where the plant has one, its
    RK4 hold interval (signature ``osmc.kernels.HOLD``: ``osmc.kernels.rk4`` with the rates
    called by name, inlined: about half the time of an RK4 step that calls them by address,
    ``rk4_by_address``, with the same bits)."""

    kernel: Any
    p: np.ndarray
    hold: Any = None

    def __call__(self, t: float, x: Sequence[float], u: Sequence[float], d: Sequence[float]):
        out = np.empty(len(x))
        entry(self.kernel)(float(t), vector(x), vector(u), vector(d), self.p, out)
        return tuple(out.tolist())


def check_vector(name: str, value: Sequence[float] | np.ndarray, length: int) -> np.ndarray:
    """Return ``value`` as a finite float vector of ``length``, or raise a ValueError naming it."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or arr.shape[0] != length:
        raise ValueError(f"{name} must be a vector of length {length}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


@dataclass(frozen=True)
class DomainKernel:
    """A plant's domain test as the compiled loops run it: ``kernel`` (signature
    ``osmc.kernels.DOMAIN``: 0 inside) with parameters ``p``."""

    kernel: Any
    p: np.ndarray

    @property
    def address(self) -> tuple[int, int]:
        """The kernel's addresses for the compiled loops (``osmc.kernels.address``), or
        (0, 0) for ``everywhere``: the loops then make no call."""
        return (0, 0) if self.kernel is everywhere else address(self.kernel)


EVERYWHERE = DomainKernel(everywhere, vector([]))


class _PlantNames:
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    disturbance_names: tuple[str, ...] = ()

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    @property
    def n_disturbances(self) -> int:
        return len(self.disturbance_names)

    def domain_violation(self, x: Sequence[float]) -> str | None:
        """A message when ``x`` is outside the model's valid domain, else ``None``."""
        del x
        return None

    def compiled_domain(self) -> DomainKernel | None:
        """The domain test as a kernel (``EVERYWHERE`` for a plant without a domain), or
        None where ``domain_violation`` is written in Python only: the backends then run
        the plant's periods from Python."""
        if type(self).domain_violation is _PlantNames.domain_violation:
            return EVERYWHERE
        return None


class ContinuousPlant(_PlantNames):
    """x' = f(t, x, u, d).

    A plant implements ``compiled_rates`` (x' written once as a kernel, which the compiled
    integrators run and ``rates`` calls), ``rates`` (x' as a tuple of Python floats from
    sequences of floats) or ``f`` (numpy in, numpy out). Where ``rates`` is implemented,
    ``f`` is ``np.array(rates(...))``.
    """

    def rates(self, t: float, x: Sequence[float], u: Sequence[float], d: Sequence[float]):
        compiled = self.compiled_rates()
        if compiled is None:
            raise NotImplementedError
        for name, v, n in (("x", x, self.n_states), ("u", u, self.n_inputs)):
            if len(v) != n:  # the kernel indexes without bounds checks
                raise ValueError(f"{name} must have {n} values, got {len(v)}")
        if len(d) != self.n_disturbances:
            raise ValueError(f"d must have {self.n_disturbances} values, got {len(d)}")
        return compiled(t, x, u, d)

    def compiled_rates(self) -> RatesKernel | None:
        """The compiled form of x' (a plant written once as a kernel), or ``None``: the
        analytic backend then integrates ``rates`` or ``f`` from Python."""
        return None

    def f(self, t: float, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        if type(self).rates is ContinuousPlant.rates and self.compiled_rates() is None:
            raise NotImplementedError(f"{type(self).__name__} implements neither f nor rates")
        return np.array(self.rates(t, x, u, d), dtype=float)


class DiscretePlant(_PlantNames):
    """x[k+1] = step(x[k], u[k], d[k]) with a fixed ``sample_time`` (seconds)."""

    sample_time: float

    def step(self, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        raise NotImplementedError


@kernel(RATES)
def linear_rates(t, x, u, d, p, out):
    """x' = A x + B u + E d, each row summed left to right over (x, u, d), zeros included;
    p = (n, m, q, A, B, E), row-major."""
    n, m, q = int(p[0]), int(p[1]), int(p[2])
    a, b, e = 3, 3 + n * n, 3 + n * n + n * m
    for i in range(n):
        acc = p[a + i * n] * x[0]
        for j in range(1, n):
            acc += p[a + i * n + j] * x[j]
        for j in range(m):
            acc += p[b + i * m + j] * u[j]
        for j in range(q):
            acc += p[e + i * q + j] * d[j]
        out[i] = acc


@kernel(HOLD)
def linear_hold(t, x, u, d, p, rates_at, rows, substeps, h, work, x_next):
    """RK4 across a hold interval (``osmc.kernels.rk4``), ``linear_rates`` inlined."""
    rk4(linear_rates, t, x, u, d, p, substeps, h, work, x_next)


@dataclass(frozen=True)
class LinearPlant(ContinuousPlant):
    """x' = A x + B u + E d, with ``A`` (n, n), ``B`` (n, m) and ``E`` (n, p).

    Subclasses (frozen dataclasses of physical parameters) implement ``matrices()``; this
    base gives the rates from them (kernel ``linear_rates``).
    """

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def compiled_rates(self) -> RatesKernel:
        A, B, E = (np.atleast_2d(np.asarray(m, dtype=float)) for m in self.matrices())
        n, m, q = A.shape[0], B.shape[1], E.shape[1]
        p = vector([n, m, q, *A.ravel(), *B.ravel(), *E.ravel()])
        return RatesKernel(linear_rates, p, linear_hold)
