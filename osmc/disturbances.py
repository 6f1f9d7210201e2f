"""Seeded disturbance generators, held piecewise constant over each control period.

A disturbance is called as ``d(t, x) -> tuple of floats`` (one value per disturbance channel
of the plant) at the start of each control period and held over it, on both backends, so
that the analytic and MuJoCo rollouts see the same realisation. Randomness comes only from
an explicit seed: a generator's value at time t depends on the seed and t alone, never on
how often or in which order it was queried.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "BandLimitedNoise",
    "Disturbance",
    "FunctionDisturbance",
    "ZeroDisturbance",
]


class Disturbance:
    """Base class. ``sample_time`` (s) is the period on which the value may change, or
    ``None`` when it may change at every control period; the backends require it to be a
    whole multiple of the control period.

    A disturbance whose value does not depend on the state (``state_dependent = False``)
    gives the values at all the control instants of a run at once, ``schedule(times)``
    (each equal to ``d(t, x)`` bit for bit): the backends then read a list in the loop
    instead of making a call per control period.
    """

    sample_time: float | None
    n_channels: int
    state_dependent: bool = True

    def __call__(self, t: float, x: Sequence[float]) -> tuple[float, ...]:
        raise NotImplementedError

    def schedule(self, times: Sequence[float]) -> list[tuple[float, ...]]:
        """``[d(t, None) for t in times]`` for a state-independent disturbance."""
        if self.state_dependent:
            raise TypeError(f"{type(self).__name__} depends on the state: it has no schedule")
        return [self(t, ()) for t in times]

    def schedule_array(self, times: Sequence[float]) -> np.ndarray:
        """:meth:`schedule` as an array of shape (len(times), n_channels), the same floats."""
        rows = self.schedule(times)
        return np.array(rows, dtype=float).reshape(len(rows), self.n_channels)


@dataclass(frozen=True)
class ZeroDisturbance(Disturbance):
    n_channels: int = 1
    sample_time: float | None = None

    state_dependent = False

    def __call__(self, t: float, x: Sequence[float]) -> tuple[float, ...]:
        return (0.0,) * self.n_channels

    def schedule(self, times: Sequence[float]) -> list[tuple[float, ...]]:
        return [(0.0,) * self.n_channels] * len(times)

    def schedule_array(self, times: Sequence[float]) -> np.ndarray:
        return np.zeros((len(times), self.n_channels))


@dataclass(frozen=True)
class FunctionDisturbance(Disturbance):
    """A deterministic disturbance ``fn(t, x) -> tuple`` (e.g. eq. 4.38, or the
    state-dependent one of eq. 4.87). ``name`` says where it comes from;
    ``state_dependent=False`` promises that ``fn`` ignores x (the backends then read its
    schedule, and a compiled loop can run the case)."""

    fn: Callable[[float, Sequence[float]], tuple[float, ...]]
    name: str
    n_channels: int = 1
    sample_time: float | None = None
    state_dependent: bool = True

    def __call__(self, t: float, x: Sequence[float]) -> tuple[float, ...]:
        return tuple(float(v) for v in self.fn(t, x))


DISTRIBUTIONS = ("gaussian", "uniform")  # of BandLimitedNoise's samples


@dataclass
class BandLimitedNoise(Disturbance):
    """Band-limited white noise: a zero-order-held sequence of independent samples.

    The model of Simulink's Band-Limited White Noise block, which the dissertation's
    §2.5.3 and §3.6 figures look like: every ``sample_time`` seconds a new sample
    ``std * N(0, 1)``, clipped to [-bound, bound] (the text only says the magnitude stays
    below the bound). Its power spectral density below 1/(2 sample_time) Hz is
    ``std**2 * sample_time`` (the intensity of the white noise it approximates).
    ``distribution="uniform"`` draws ``std * sqrt(3) * U(-1, 1)`` instead (the same
    variance, magnitude at most ``sqrt(3) std``), then clips the same way.

    Args:
        sample_time: hold time of each sample, s (> 0).
        std: standard deviation of a sample before clipping, in the disturbance's unit.
        bound: clipping bound, same unit (> 0); ``math.inf`` disables clipping.
        seed: the realisation's seed (an int: realisation k of a study uses seed k).
        n_channels: independent channels, each its own stream of the same generator.
        t0: the time of sample index 0, s.
        distribution: ``gaussian`` (default) or ``uniform``.
    """

    sample_time: float
    std: float
    bound: float
    seed: int
    n_channels: int = 1
    t0: float = 0.0
    distribution: str = "gaussian"
    _values: np.ndarray = field(init=False, repr=False)
    _rows: list[tuple[float, ...]] = field(init=False, repr=False)
    _rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.sample_time > 0.0:
            raise ValueError(f"sample_time must be > 0 s, got {self.sample_time!r}")
        if not self.std >= 0.0:
            raise ValueError(f"std must be >= 0, got {self.std!r}")
        if not self.bound > 0.0:
            raise ValueError(f"bound must be > 0, got {self.bound!r}")
        if not isinstance(self.seed, int | np.integer):
            raise ValueError(f"seed must be an int, got {self.seed!r}")
        if self.distribution not in DISTRIBUTIONS:
            raise ValueError(
                f"distribution must be one of {DISTRIBUTIONS}, got {self.distribution!r}"
            )
        self._rng = np.random.default_rng(int(self.seed))
        self._values = np.empty((0, self.n_channels))
        self._rows = []

    @property
    def intensity(self) -> float:
        """Two-sided PSD of the approximated white noise, unit^2 s (clipping ignored)."""
        return self.std**2 * self.sample_time

    def index(self, t: float) -> int:
        # The 1e-9 guard keeps t = k * sample_time on index k despite rounding.
        return math.floor((t - self.t0) / self.sample_time + 1e-9)

    def values(self, n: int) -> np.ndarray:
        """The first ``n`` held samples, shape (n, n_channels)."""
        if n > self._values.shape[0]:
            shape = (n - self._values.shape[0], self.n_channels)
            if self.distribution == "uniform":
                extra = (self.std * math.sqrt(3.0)) * self._rng.uniform(-1.0, 1.0, shape)
            else:
                extra = self.std * self._rng.standard_normal(shape)
            extra = np.clip(extra, -self.bound, self.bound)
            self._values = np.concatenate([self._values, extra])
        return self._values[:n]

    def _row_list(self) -> list[tuple[float, ...]]:
        """The samples as tuples of floats (what a call returns), made when first needed."""
        if len(self._rows) != self._values.shape[0]:
            self._rows = [tuple(row) for row in self._values.tolist()]
        return self._rows

    state_dependent = False

    def _indices(self, times: Sequence[float]) -> np.ndarray:
        # The index of each time computed as ``index`` does (the same float operations,
        # vectorised), with the samples generated up to the last one.
        t = np.asarray(times, dtype=float)
        k = np.floor((t - self.t0) / self.sample_time + 1e-9).astype(np.int64)
        if k.size and k.min() < 0:
            bad = float(t[int(np.argmin(k))])
            raise ValueError(f"t={bad!r} s is before the noise's start t0={self.t0!r} s")
        if k.size and int(k.max()) >= self._values.shape[0]:
            # Grown by doubling: a run asking chunk by chunk costs linear time.
            self.values(max(int(k.max()) + 1, 2 * self._values.shape[0], 1024))
        return k

    def schedule(self, times: Sequence[float]) -> list[tuple[float, ...]]:
        """The held samples at ``times`` as tuples (made for these times only, so that a
        long run asking chunk by chunk keeps 8 bytes a sample, not a tuple)."""
        k = self._indices(times)
        return [tuple(row) for row in self._values[k].tolist()] if k.size else []

    def schedule_array(self, times: Sequence[float]) -> np.ndarray:
        """:meth:`schedule` as an array (len(times), n_channels): the held samples indexed
        directly, without the rows of tuples."""
        k = self._indices(times)
        return self._values[k] if k.size else np.zeros((0, self.n_channels))

    def __call__(self, t: float, x: Sequence[float]) -> tuple[float, ...]:
        k = math.floor((t - self.t0) / self.sample_time + 1e-9)  # self.index(t), inlined
        if k < 0:
            raise ValueError(f"t={t!r} s is before the noise's start t0={self.t0!r} s")
        if k >= len(self._rows):
            self.values(max(k + 1, 2 * len(self._rows), 1024))
            self._row_list()
        return self._rows[k]
