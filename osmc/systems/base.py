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

import numpy as np

__all__ = [
    "ContinuousPlant",
    "DiscretePlant",
    "LinearPlant",
    "check_vector",
]


def check_vector(name: str, value: Sequence[float] | np.ndarray, length: int) -> np.ndarray:
    """Return ``value`` as a finite float vector of ``length``, or raise a ValueError naming it."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or arr.shape[0] != length:
        raise ValueError(f"{name} must be a vector of length {length}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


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


class ContinuousPlant(_PlantNames):
    """x' = f(t, x, u, d).

    A plant implements either ``rates`` (x' as a tuple of Python floats from sequences of
    floats: the model written once for the hot path, which the RK4 integrator calls
    directly) or ``f`` (numpy in, numpy out). Where ``rates`` is implemented, ``f`` is
    ``np.array(rates(...))``.
    """

    def rates(self, t: float, x: Sequence[float], u: Sequence[float], d: Sequence[float]):
        raise NotImplementedError

    def f(self, t: float, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        if type(self).rates is ContinuousPlant.rates:
            raise NotImplementedError(f"{type(self).__name__} implements neither f nor rates")
        return np.array(self.rates(t, x, u, d), dtype=float)


class DiscretePlant(_PlantNames):
    """x[k+1] = step(x[k], u[k], d[k]) with a fixed ``sample_time`` (seconds)."""

    sample_time: float

    def step(self, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        raise NotImplementedError


@dataclass(frozen=True)
class LinearPlant(ContinuousPlant):
    """x' = A x + B u + E d, with ``A`` (n, n), ``B`` (n, m) and ``E`` (n, p).

    Subclasses (frozen dataclasses of physical parameters) implement ``matrices()``; this
    base gives ``f`` from them and caches nothing (the matrices are tiny).
    """

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def f(self, t: float, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
        A, B, E = self.matrices()
        return A @ x + B @ u + E @ d
