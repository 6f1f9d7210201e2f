"""The result of a closed-loop simulation on any backend: a frozen, time-major record.

Layout (N recorded intervals):
- ``t`` (N+1,): strictly increasing sample times, s;
- ``x`` (N+1, n_states): the reduced state at each ``t``;
- ``u`` (N, n_inputs): the control held on [t[k], t[k+1]);
- ``d`` (N, n_disturbances): the disturbance held on [t[k], t[k+1]);
- ``diagnostics`` (N, n_diagnostics): the controller's diagnostics returned with ``u[k]``;
- ``channels``: backend-specific extra arrays of N or N+1 rows (the MuJoCo backend's qpos,
  qvel and applied ctrl, for example).

A rollout that stopped early (divergence, a domain violation, an exception in the law) has
``status`` other than ``"completed"``, a ``message`` naming the time and state, and holds
everything recorded up to that point. Saved and loaded as ``.npz`` without pickle.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

__all__ = ["Rollout", "RolloutError", "Status", "stack_rows"]


class Status(StrEnum):
    """How a rollout ended."""

    COMPLETED = "completed"
    DIVERGED = "diverged"  # NaN/inf or a state beyond the divergence bound
    DOMAIN = "left-domain"  # the reduced model's validity domain was left
    FAILED = "failed"  # the controller or the plant raised
    INTERRUPTED = "interrupted"  # KeyboardInterrupt (Ctrl-C, SIGINT) during the run


def stack_rows(rows: Sequence[Sequence[float]], width: int) -> np.ndarray:
    """A (len(rows), width) float array from rows of Python floats, as the backends record
    them: through one flat iterator of known length (two to three times faster than
    ``np.array(rows)``, which must discover the nesting). Rows of another width raise
    ValueError."""
    n = len(rows)
    if width == 0:
        return np.empty((n, 0))
    values = itertools.chain.from_iterable(rows)
    try:
        flat = np.fromiter(values, dtype=float, count=n * width)
    except ValueError:
        flat = None  # too few values, or one that is not a number
    if flat is None or next(values, None) is not None:
        total = sum(len(row) for row in rows)
        if total != n * width:
            raise ValueError(f"rows must all have {width} values; got {total} in {n} rows")
        flat = np.fromiter(itertools.chain.from_iterable(rows), dtype=float)  # raises its own
    return flat.reshape(n, width)


def _names(value: Any) -> tuple[str, ...]:
    return tuple(str(v) for v in value)


@dataclass(frozen=True)
class Rollout:
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    d: np.ndarray
    diagnostics: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    disturbance_names: tuple[str, ...]
    diagnostic_names: tuple[str, ...]
    status: Status = Status.COMPLETED
    message: str = ""
    metadata: Mapping[str, Any] = field(default_factory=dict)
    channels: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        arrays = {}
        for name in ("t", "x", "u", "d", "diagnostics"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            arrays[name] = arr
            object.__setattr__(self, name, arr)
        for name in ("state_names", "input_names", "disturbance_names", "diagnostic_names"):
            object.__setattr__(self, name, _names(getattr(self, name)))
        object.__setattr__(self, "status", Status(self.status))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))
        t = arrays["t"]
        if t.ndim != 1 or t.shape[0] < 1:
            raise ValueError(f"t must be a non-empty vector, got shape {t.shape}")
        if t.shape[0] > 1 and not np.all(np.diff(t) > 0):
            raise ValueError("t must be strictly increasing")
        n = t.shape[0] - 1
        expected = {
            "x": (n + 1, len(self.state_names)),
            "u": (n, len(self.input_names)),
            "d": (n, len(self.disturbance_names)),
            "diagnostics": (n, len(self.diagnostic_names)),
        }
        for name, shape in expected.items():
            if arrays[name].shape != shape:
                raise ValueError(
                    f"{name} must have shape {shape} for {n + 1} samples, got {arrays[name].shape}"
                )

    # ------------------------------------------------------------------ access
    @property
    def n_intervals(self) -> int:
        return self.t.shape[0] - 1

    @property
    def t_control(self) -> np.ndarray:
        """Start times of the hold intervals (the times at which ``u`` was computed)."""
        return self.t[:-1]

    @property
    def ok(self) -> bool:
        return self.status is Status.COMPLETED

    def signal(self, name: str) -> np.ndarray:
        """One signal by name: a state (N+1 samples) or an input, disturbance or diagnostic
        (N samples). Raises KeyError listing the valid names."""
        for names, arr in (
            (self.state_names, self.x),
            (self.input_names, self.u),
            (self.disturbance_names, self.d),
            (self.diagnostic_names, self.diagnostics),
        ):
            if name in names:
                return arr[:, names.index(name)]
        valid = self.state_names + self.input_names + self.disturbance_names
        valid += self.diagnostic_names
        raise KeyError(f"unknown signal {name!r}; valid names: {', '.join(valid)}")

    # --------------------------------------------------------------- save/load
    def save(self, path: str | Path) -> None:
        """Write an ``.npz`` (arrays) with the names, status and metadata as JSON."""
        header = {
            "state_names": self.state_names,
            "input_names": self.input_names,
            "disturbance_names": self.disturbance_names,
            "diagnostic_names": self.diagnostic_names,
            "status": self.status.value,
            "message": self.message,
            "metadata": dict(self.metadata),
        }
        np.savez(
            path,
            t=self.t,
            x=self.x,
            u=self.u,
            d=self.d,
            diagnostics=self.diagnostics,
            header=np.array(json.dumps(header, default=_json_default)),
            **{f"channel:{k}": v for k, v in self.channels.items()},
        )

    @classmethod
    def load(cls, path: str | Path) -> Rollout:
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            channels = {
                k.removeprefix("channel:"): data[k] for k in data.files if k.startswith("channel:")
            }
            return cls(
                channels=channels,
                t=data["t"],
                x=data["x"],
                u=data["u"],
                d=data["d"],
                diagnostics=data["diagnostics"],
                **header,
            )


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"metadata value of type {type(value).__name__} is not JSON-serialisable")


class RolloutError(RuntimeError):
    """A simulation that stopped early. ``rollout`` holds everything recorded before the stop;
    ``t`` and ``x`` are the time and state at which it stopped."""

    def __init__(self, message: str, rollout: Rollout, t: float, x: np.ndarray) -> None:
        super().__init__(message)
        self.rollout = rollout
        self.t = t
        self.x = np.asarray(x, dtype=float)
