"""Comparing two rollouts of one scenario (two backends, two runs, two versions).

The rollouts may be recorded at different resolutions (the MuJoCo backend records every
physics step, the analytic one every control period): states are compared on the sample
times the two share, controls, disturbances and diagnostics on the control instants they
share. Per signal: max and RMS of |a - b|, the final difference, and the time to
divergence, the first shared time at which |a - b| exceeds that signal's threshold.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from osmc.rollout import Rollout

__all__ = ["Comparison", "SignalDifference", "compare"]

_TIME_TOL = 1e-9


@dataclass(frozen=True)
class SignalDifference:
    """|a - b| statistics of one signal on the shared times (unit: the signal's)."""

    name: str
    max_abs: float
    rms: float
    final: float
    threshold: float
    time_to_divergence: float  # nan when |a - b| never exceeds the threshold

    def as_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class Comparison:
    signals: dict[str, SignalDifference]
    n_shared_states: int
    n_shared_controls: int
    observables: dict[str, dict[str, float]] = field(default_factory=dict)

    def __getitem__(self, name: str) -> SignalDifference:
        if name not in self.signals:
            raise KeyError(f"unknown signal {name!r}; compared: {', '.join(self.signals)}")
        return self.signals[name]

    @property
    def time_to_divergence(self) -> float:
        """The earliest divergence time over all signals (nan when none diverged)."""
        times = [s.time_to_divergence for s in self.signals.values()]
        times = [t for t in times if not math.isnan(t)]
        return min(times) if times else float("nan")

    def as_dict(self) -> dict[str, Any]:
        return {
            "signals": {k: v.as_dict() for k, v in self.signals.items()},
            "time_to_divergence": self.time_to_divergence,
            "n_shared_states": self.n_shared_states,
            "n_shared_controls": self.n_shared_controls,
            "observables": self.observables,
        }


def _shared(ta: np.ndarray, tb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices (ia, ib) of the times the two grids share (to 1e-9 s)."""
    j = np.searchsorted(tb, ta - _TIME_TOL)
    j = np.clip(j, 0, len(tb) - 1)
    hit = np.abs(tb[j] - ta) <= _TIME_TOL
    return np.nonzero(hit)[0], j[hit]


def _difference(name: str, t: np.ndarray, a: np.ndarray, b: np.ndarray, threshold: float):
    diff = np.abs(a - b)
    over = np.nonzero(~(diff <= threshold))[0]  # NaN counts as over
    return SignalDifference(
        name=name,
        max_abs=float(np.max(diff)) if diff.size else 0.0,
        rms=float(np.sqrt(np.mean(diff**2))) if diff.size else 0.0,
        final=float(diff[-1]) if diff.size else 0.0,
        threshold=float(threshold),
        time_to_divergence=float(t[over[0]]) if over.size else float("nan"),
    )


def compare(
    a: Rollout,
    b: Rollout,
    *,
    thresholds: float | Mapping[str, float] = 1e-6,
    observables: Callable[[Rollout], Mapping[str, float]] | None = None,
) -> Comparison:
    """Compare rollout ``a`` with ``b`` signal by signal (names must match).

    Args:
        thresholds: the divergence threshold of every signal, or a mapping name ->
            threshold (signals not named get the default 1e-6).
        observables: a function of one rollout returning the scenario's figures (costs,
            settling, peaks), evaluated on both sides.
    """
    for attr in ("state_names", "input_names", "disturbance_names"):
        if getattr(a, attr) != getattr(b, attr):
            raise ValueError(
                f"the rollouts' {attr} differ: {getattr(a, attr)} vs {getattr(b, attr)}"
            )

    def thr(name: str) -> float:
        if isinstance(thresholds, Mapping):
            return float(thresholds.get(name, 1e-6))
        return float(thresholds)

    out: dict[str, SignalDifference] = {}
    ia, ib = _shared(a.t, b.t)
    t = a.t[ia]
    for i, name in enumerate(a.state_names):
        out[name] = _difference(name, t, a.x[ia, i], b.x[ib, i], thr(name))
    ca, cb = _shared(a.t_control, b.t_control)
    tc = a.t_control[ca]
    for names, arr_a, arr_b in (
        (a.input_names, a.u, b.u),
        (a.disturbance_names, a.d, b.d),
    ):
        for i, name in enumerate(names):
            out[name] = _difference(name, tc, arr_a[ca, i], arr_b[cb, i], thr(name))
    for name in a.diagnostic_names:
        if name in b.diagnostic_names:
            j = b.diagnostic_names.index(name)
            i = a.diagnostic_names.index(name)
            out[name] = _difference(name, tc, a.diagnostics[ca, i], b.diagnostics[cb, j], thr(name))
    obs = {}
    if observables is not None:
        obs = {"a": dict(observables(a)), "b": dict(observables(b))}
    return Comparison(
        signals=out, n_shared_states=len(ia), n_shared_controls=len(ca), observables=obs
    )
