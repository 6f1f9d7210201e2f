"""Cost functionals and the observables the dissertation's figures show.

Small pure functions of a :class:`~osmc.rollout.Rollout` (or of arrays), each with its own
test. Integrals over the hold grid: the control part is exact for a piecewise-constant
control (sum of u_k^2 h_k); the state part uses the trapezoidal rule on the recorded samples
(error O(h^2) in the sample spacing h).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from osmc.rollout import Rollout

__all__ = [
    "final_value",
    "peak_abs",
    "quadratic_cost",
    "settling_time",
]


def quadratic_cost(
    rollout: Rollout,
    Q: Sequence[Sequence[float]] | np.ndarray,
    R: Sequence[Sequence[float]] | np.ndarray | None = None,
    *,
    t_start: float | None = None,
    t_end: float | None = None,
) -> float:
    """∫ (x' Q x + u' R u) dt over the rollout, from ``t_start`` to ``t_end`` (s) when given.

    Both ends must be sample times of the rollout (to 1e-9 s) or beyond its span. I1 of
    eq. 2.56 is ``0.5 * quadratic_cost(r, diag(100, 100), [[1]], t_end=20)`` and I2 of
    eq. 2.57 is ``0.5 * quadratic_cost(r, diag(100, 100), t_start=10, t_end=20)`` (the
    printed magnitudes fix the factor 1/2 and I2's window, see
    ``osmc.published.ch2_double_integrator``). A window starting late is computed on its
    own samples, not as a difference of two costs from t = 0 (which would lose a small
    late cost to cancellation).
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    n = rollout.x.shape[1]
    if Q.shape != (n, n):
        raise ValueError(f"Q must be ({n}, {n}) for states {rollout.state_names}, got {Q.shape}")
    t, x, u = rollout.t, rollout.x, rollout.u
    if t_end is not None:
        keep = int(np.searchsorted(t, t_end + 1e-9, side="right"))
        t, x, u = t[:keep], x[:keep], u[: keep - 1]
    if t_start is not None:
        first = int(np.searchsorted(t, t_start - 1e-9, side="left"))
        if first >= t.shape[0] - 1:
            raise ValueError(f"t_start={t_start!r} s leaves no interval before {t[-1]!r} s")
        if first > 0 and abs(t[first] - t_start) > 1e-9:
            raise ValueError(f"t_start={t_start!r} s is not a sample time of the rollout")
        t, x, u = t[first:], x[first:], u[first:]
    h = np.diff(t)
    qx = _quadratic_form(x, Q)
    cost = float(np.sum(0.5 * (qx[:-1] + qx[1:]) * h))
    if R is not None:
        R = np.atleast_2d(np.asarray(R, dtype=float))
        m = rollout.u.shape[1]
        if R.shape != (m, m):
            raise ValueError(
                f"R must be ({m}, {m}) for inputs {rollout.input_names}, got {R.shape}"
            )
        cost += float(np.sum(_quadratic_form(u, R) * h))
    return cost


def _quadratic_form(v: np.ndarray, M: np.ndarray) -> np.ndarray:
    """v_k' M v_k for every row k, as sum_i sum_j M_ij v_ki v_kj in that order, by
    elementwise operations over the rows: the same bits on every CPU (einsum's and BLAS's
    summation orders depend on the build and the CPU), and ~10x faster than einsum for
    the small M of a reduced model."""
    columns = np.ascontiguousarray(v.T)  # each column's values side by side
    out = np.zeros(v.shape[0])
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            out += M[i, j] * columns[i] * columns[j]
    return out


def final_value(rollout: Rollout, name: str) -> float:
    """The last recorded value of a signal."""
    return float(rollout.signal(name)[-1])


def peak_abs(rollout: Rollout, name: str, *, t_start: float = 0.0) -> tuple[float, float]:
    """(max |signal|, time of that peak) from ``t_start`` on."""
    sig = rollout.signal(name)
    t = rollout.t[: sig.shape[0]]
    mask = t >= t_start
    if not np.any(mask):
        raise ValueError(f"t_start={t_start!r} s is after the rollout's end {t[-1]!r} s")
    idx = int(np.argmax(np.abs(np.where(mask, sig, 0.0))))
    return float(abs(sig[idx])), float(t[idx])


def settling_time(t: np.ndarray, y: np.ndarray, *, band: float, final: float = 0.0) -> float:
    """The first time after which |y - final| stays within ``band`` to the end.

    Returns ``nan`` when the signal is outside the band at its last sample.
    """
    if not band > 0.0:
        raise ValueError(f"band must be > 0, got {band!r}")
    t = np.asarray(t, dtype=float)[: len(y)]
    outside = np.abs(np.asarray(y, dtype=float) - final) > band
    if outside[-1]:
        return float("nan")
    if not np.any(outside):
        return float(t[0])
    last_out = int(np.nonzero(outside)[0][-1])
    return float(t[last_out + 1])
