"""Cost functionals and the observables the dissertation's figures show.

Small pure functions of a :class:`~osmc.rollout.Rollout` (or of arrays), each with its own
test. Integrals over the hold grid: the control part is exact for a piecewise-constant
control (sum of u_k^2 h_k); the state part uses the trapezoidal rule on the recorded samples
(error O(h^2) in the sample spacing h).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import types as nt

from osmc.kernels import F8, VEC, kernel
from osmc.rollout import Rollout

_MAT = nt.float64[:, ::1]
# a rollout's arrays are read-only (a writable array passes too)
_T, _ROWS = nt.Array(nt.float64, 1, "C", readonly=True), nt.Array(nt.float64, 2, "C", readonly=True)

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
    # x and u against the sample times: float64 and C-contiguous for the kernels (no copy
    # for a rollout's own arrays)
    t, x, u = (np.ascontiguousarray(a, dtype=float) for a in (t, x, u))
    cost = _sampled_cost(t, x, Q)
    if R is not None:
        R = np.atleast_2d(np.asarray(R, dtype=float))
        m = rollout.u.shape[1]
        if R.shape != (m, m):
            raise ValueError(
                f"R must be ({m}, {m}) for inputs {rollout.input_names}, got {R.shape}"
            )
        cost += _held_cost(t, u, R)
    return cost


# The integrals as compiled loops over the samples: per sample, v' M v as
# sum_i sum_j (M_ij v_i) v_j in that order, and the sum of the intervals' terms as numpy's
# np.sum computes it (its pairwise summation, :func:`pairwise_sum`): the same bits on every
# CPU (einsum's and BLAS's summation orders depend on the build and the CPU) and on every
# numpy, in one pass over the rows (the numpy form cost ~15 array operations, 180 us for a
# 10 s pendulum run, where this costs ~20 us).
@kernel(F8(_ROWS, nt.int64, _MAT), inline=True)
def _form(v, k, M):
    """v_k' M v_k, as sum_i sum_j (M_ij v_ki) v_kj in that order."""
    n = M.shape[0]
    acc = 0.0
    for i in range(n):
        for j in range(n):
            acc += M[i, j] * v[k, i] * v[k, j]
    return acc


@kernel(F8(VEC, nt.int64, nt.int64), inline=True)
def _block(a, i0, n):
    """np.sum's sum of a block of at most 128 values: under 8 one by one from 0, else 8
    partial sums, combined pairwise, then the remainder one by one."""
    if n < 8:
        res = 0.0
        for i in range(i0, i0 + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[i0], a[i0 + 1], a[i0 + 2], a[i0 + 3]
    r4, r5, r6, r7 = a[i0 + 4], a[i0 + 5], a[i0 + 6], a[i0 + 7]
    i = 8
    while i < n - (n % 8):
        j = i0 + i
        r0, r1, r2, r3 = r0 + a[j], r1 + a[j + 1], r2 + a[j + 2], r3 + a[j + 3]
        r4, r5, r6, r7 = r4 + a[j + 4], r5 + a[j + 5], r6 + a[j + 6], r7 + a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[i0 + i]
        i += 1
    return res


@kernel(F8(VEC, nt.int64, nt.int64), runtime=True)
def pairwise_sum(a, i0, n):
    """a[i0] + ... + a[i0 + n - 1] summed as numpy's ``np.sum`` of a float64 vector sums
    (its pairwise summation: a block of at most 128 by :func:`_block`, a longer run halved
    at a multiple of 8 and its halves' sums added), so that the bits are numpy's. The
    halving runs on an explicit stack (numba's cache does not reload a recursive kernel)."""
    start, size = np.empty(64, np.int64), np.empty(64, np.int64)
    stage, left = np.zeros(64, np.int64), np.empty(64)
    top, ret, returned = 0, 0.0, False
    start[0], size[0], stage[0] = i0, n, 0
    while True:
        if returned:  # ret: the sum of the run at top + 1
            if top < 0:
                return ret
            if stage[top] == 1:  # its left half: on to the right half
                left[top], stage[top], returned = ret, 2, False
                half = size[top] // 2 - (size[top] // 2) % 8
                top += 1
                start[top], size[top], stage[top] = start[top - 1] + half, size[top - 1] - half, 0
            else:  # its right half: the run's sum
                ret = left[top] + ret
                top -= 1
            continue
        m = size[top]
        if m <= 128:
            ret, returned = _block(a, start[top], m), True
            top -= 1
            continue
        stage[top] = 1
        half = m // 2 - (m // 2) % 8
        top += 1
        start[top], size[top], stage[top] = start[top - 1], half, 0


@kernel(F8(_T, _ROWS, _MAT), runtime=True)
def _sampled_cost(t, x, Q):
    """The trapezoidal sum of x' Q x over the samples, (0.5 (q_k + q_k+1)) h_k."""
    n = t.shape[0] - 1
    terms = np.empty(max(n, 0))
    q_prev = _form(x, 0, Q) if n >= 0 else 0.0
    for k in range(n):
        q = _form(x, k + 1, Q)
        terms[k] = 0.5 * (q_prev + q) * (t[k + 1] - t[k])
        q_prev = q
    return pairwise_sum(terms, 0, n)


@kernel(F8(_T, _ROWS, _MAT), runtime=True)
def _held_cost(t, u, R):
    """The sum of u_k' R u_k h_k over the intervals (u held over each)."""
    n = t.shape[0] - 1
    terms = np.empty(max(n, 0))
    for k in range(n):
        terms[k] = _form(u, k, R) * (t[k + 1] - t[k])
    return pairwise_sum(terms, 0, n)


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
