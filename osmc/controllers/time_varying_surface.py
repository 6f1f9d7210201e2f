"""A time-varying linear surface rate phi' = k(t) . [x; phi] (eq. 2.59 with phi' = v).

The finite-time optimal sliding-mode law (§2.6) moves the surface s = C x + phi with a
gain that varies over the horizon. The gains come from the backward solution of the
differential Riccati equation (:func:`osmc.design.osmc_lqr.osmc_lqr_finite`, its
``gain_table``) as a table of knots; this callable plugs into
:class:`~osmc.controllers.sliding_mode.SlidingModeControl` as its ``surface_rate``.

Hot path: the knots and gains are Python floats; a cursor remembers the last interval, so
the usual forward sweep costs O(1) per call. A table built at the control instants
t0 + j control_dt is looked up exactly there (the interpolation weight is 0 or 1); between
knots the gains are interpolated linearly. Outside the table's span the law is undefined
(a finite-horizon design says nothing past tf) and the call raises.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["TimeVaryingSurfaceRate"]


class TimeVaryingSurfaceRate:
    """phi' = sum_i k_i(t) x_i + k_{n+1}(t) phi with k(t) interpolated from a table.

    Args:
        times (N,): strictly increasing knot times, s (N >= 2).
        gains (N, n+1): k(t) at each knot, [k_1..k_n, k_{n+1}] as in
            :class:`~osmc.controllers.sliding_mode.LinearSurfaceRate`.
    """

    def __init__(self, times: Sequence[float], gains) -> None:
        t = np.asarray(times, dtype=float)
        g = np.asarray(gains, dtype=float)
        if t.ndim != 1 or t.shape[0] < 2:
            raise ValueError(f"times must be a vector of >= 2 knots, got shape {t.shape}")
        if not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0.0):
            raise ValueError("times must be finite and strictly increasing")
        if g.ndim != 2 or g.shape[0] != t.shape[0] or g.shape[1] < 2:
            raise ValueError(
                f"gains must have shape ({t.shape[0]}, n+1) with n >= 1, got {g.shape}"
            )
        if not np.all(np.isfinite(g)):
            raise ValueError("gains must be finite")
        self.times = tuple(float(v) for v in t)
        self.gains = tuple(tuple(float(v) for v in row) for row in g)
        self.n_states = g.shape[1] - 1
        span = self.times[-1] - self.times[0]
        self._slack = 1e-9 * span
        self._i = 0

    def gain(self, t: float) -> tuple[float, ...]:
        """k(t) as a tuple of floats (linear interpolation between knots)."""
        times = self.times
        if t < times[0] - self._slack or t > times[-1] + self._slack:
            raise ValueError(
                f"t={t!r} s is outside the gain table's span [{times[0]!r}, {times[-1]!r}] s"
            )
        i = self._i
        last = len(times) - 2
        while i < last and t >= times[i + 1]:
            i += 1
        while i > 0 and t < times[i]:
            i -= 1
        self._i = i
        t_a, t_b = times[i], times[i + 1]
        w = (t - t_a) / (t_b - t_a)
        if w <= 0.0:
            return self.gains[i]
        if w >= 1.0:
            return self.gains[i + 1]
        ga, gb = self.gains[i], self.gains[i + 1]
        return tuple(a + w * (b - a) for a, b in zip(ga, gb, strict=True))

    def __call__(self, t: float, x: Sequence[float], phi: float) -> float:
        k = self.gain(t)
        return sum(ki * xi for ki, xi in zip(k[:-1], x, strict=True)) + k[-1] * phi
