"""A time-varying linear surface rate phi' = k(t) . [x; phi] (eq. 2.59 with phi' = v).

The finite-time optimal sliding-mode law (§2.6) moves the surface s = C x + phi with a
gain that varies over the horizon. The gains come from the backward solution of the
differential Riccati equation (:func:`osmc.design.osmc_lqr.osmc_lqr_finite`, its
``gain_table``) as a table of knots; this callable plugs into
:class:`~osmc.controllers.sliding_mode.SlidingModeControl` as its ``surface_rate``.

The kernel finds the knot interval by bisection (the same interval at every call from
any state: no cursor to carry between calls). A table built at the control instants
t0 + j control_dt is looked up exactly there (the interpolation weight is 0 or 1); between
knots the gains are interpolated linearly. Outside the table's span the law is undefined
(a finite-horizon design says nothing past tf): a start there, or a call from Python,
raises; the kernel gives NaN, which stops a run as diverged.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from osmc.controllers.sliding_mode import Part
from osmc.kernels import PART, kernel

__all__ = ["TimeVaryingSurfaceRate"]


@kernel(PART)
def time_varying_rate(t, x, phi, w, p):
    """phi' = k(t)[:n] . x + k(t)[n] phi (the products summed from 0, left to right), k(t)
    interpolated linearly between the knots: p = (N knots, n + 1 gains, slack, times,
    gains row-major). NaN outside the table's span."""
    n_knots, m, slack = int(p[0]), int(p[1]), p[2]
    times = p[3 : 3 + n_knots]
    gains = p[3 + n_knots :]
    if t < times[0] - slack or t > times[n_knots - 1] + slack:
        return np.nan
    # the knot interval: the last i <= N - 2 with times[i] <= t (0 before the first knot)
    lo, hi = 0, n_knots - 2
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if t >= times[mid]:
            lo = mid
        else:
            hi = mid - 1
    i = lo
    t_a, t_b = times[i], times[i + 1]
    s = (t - t_a) / (t_b - t_a)
    a, b = gains[i * m : (i + 1) * m], gains[(i + 1) * m : (i + 2) * m]
    acc = 0.0
    for j in range(m - 1):
        kj = a[j] if s <= 0.0 else (b[j] if s >= 1.0 else a[j] + s * (b[j] - a[j]))
        acc += kj * x[j]
    k_phi = (
        a[m - 1] if s <= 0.0 else (b[m - 1] if s >= 1.0 else a[m - 1] + s * (b[m - 1] - a[m - 1]))
    )
    return acc + k_phi * phi


class TimeVaryingSurfaceRate(Part):
    """phi' = sum_i k_i(t) x_i + k_{n+1}(t) phi with k(t) interpolated from a table
    (kernel ``time_varying_rate``).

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
        self._slack = 1e-9 * (self.times[-1] - self.times[0])
        head = [len(self.times), g.shape[1], self._slack]
        self._use(time_varying_rate, [*head, *self.times, *(v for row in self.gains for v in row)])

    def _check_time(self, t: float) -> None:
        times = self.times
        if t < times[0] - self._slack or t > times[-1] + self._slack:
            raise ValueError(
                f"t={t!r} s is outside the gain table's span [{times[0]!r}, {times[-1]!r}] s"
            )

    def check(self, x0: Sequence[float], t0: float) -> None:
        self._check_time(t0)

    def __call__(self, t: float, x: Sequence[float], phi: float) -> float:
        self._check_time(t)
        return self.value(t, x, phi)
