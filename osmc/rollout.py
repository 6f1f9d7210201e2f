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

A run can also be produced in pieces (the backends' ``chunks``: the log streams them, and
a fault keeps every piece made before it). A piece is a rollout of whole control periods
whose first sample is the previous piece's last; :func:`join` puts pieces back together
into the rollout of the whole run.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

__all__ = ["Joiner", "Rollout", "RolloutError", "Status", "collect", "join", "stack_rows"]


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


def _frozen(arr: Any) -> bool:
    """Whether ``arr`` is a float array that nothing can write: read-only, and so is every
    array it is a view of (such an array is kept without a copy)."""
    if not (isinstance(arr, np.ndarray) and arr.dtype == np.float64):
        return False
    while arr is not None:
        if not isinstance(arr, np.ndarray) or arr.flags.writeable:
            return False
        arr = arr.base
    return True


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
            arr = getattr(self, name)
            if not _frozen(arr):  # copied, so that no caller can change it afterwards
                arr = np.array(arr, dtype=float)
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
        if t.shape[0] > 1 and not (t[1:] > t[:-1]).all():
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


def _ending(last: Rollout, status: Status | str | None, message: str) -> tuple[Status, str]:
    """The status and message of a joined run: the last piece's, unless ``status`` is given
    (with ``message``, or the last piece's when it has the same status)."""
    if status is None or Status(status) is last.status:
        return last.status, message or last.message
    return Status(status), message


class Joiner:
    """The pieces of one run (a backend's ``chunks``; each piece's first sample is the
    previous piece's last, kept once) appended into arrays for the whole run.

    ``capacity``: the samples the run will have, when known (the arrays are then made once,
    at that size; otherwise, or when exceeded, they grow by doubling): joining a long run
    then costs its size once, not the pieces and the whole together. Channels with one row
    per sample (N+1 rows, e.g. qpos) lose each later piece's shared first row; every other
    channel (one row per interval or per control period) is appended whole. Names and
    metadata are the first piece's."""

    def __init__(self, capacity: int | None = None) -> None:
        self.capacity = capacity
        self.first: Rollout | None = None
        self.last: Rollout | None = None
        self._buffers: dict[str, np.ndarray] = {}
        self._rows: dict[str, int] = {}
        self._samples: dict[str, bool] = {}

    def _append(self, key: str, rows: np.ndarray, samples: bool, hint: int) -> None:
        buf = self._buffers.get(key)
        n = self._rows.get(key, 0)
        need = n + rows.shape[0]
        if buf is None or need > buf.shape[0]:
            size = max(need, hint if buf is None else 2 * buf.shape[0])
            grown = np.empty((size, *rows.shape[1:]), dtype=float)
            if buf is not None:
                grown[:n] = buf[:n]
            buf = self._buffers[key] = grown
        buf[n:need] = rows
        self._rows[key] = need
        self._samples[key] = samples

    def add(self, piece: Rollout) -> None:
        if self.first is None:
            self.first, skip = piece, 0
        else:
            if piece.n_intervals == 0:
                self.last = piece
                return
            if piece.t[0] != self.last.t[-1]:
                raise ValueError(
                    f"pieces do not join: one ends at t={self.last.t[-1]!r} s, the next starts "
                    f"at {piece.t[0]!r} s"
                )
            skip = 1
        self.last = piece
        cap = self.capacity or 0
        hint_samples = max(cap, piece.n_intervals + 1)
        hint_intervals = max(cap - 1, piece.n_intervals)
        for key in ("t", "x"):
            self._append(key, getattr(piece, key)[skip:], True, hint_samples)
        for key in ("u", "d", "diagnostics"):
            self._append(key, getattr(piece, key), False, hint_intervals)
        for key, arr in piece.channels.items():
            arr = np.asarray(arr, dtype=float)
            samples = self._samples.get(f"channel:{key}")
            if samples is None:
                samples = arr.shape[0] == piece.n_intervals + 1
            self._append(
                f"channel:{key}",
                arr[skip:] if samples else arr,
                samples,
                hint_samples if samples else max(arr.shape[0], 1),
            )

    def rollout(self, *, status: Status | None = None, message: str = "") -> Rollout:
        """The run so far; the status and message are the last piece's unless ``status``
        is given."""
        if self.first is None:
            raise ValueError("join needs at least one piece")
        first, last = self.first, self.last

        def done(key: str) -> np.ndarray:
            buf = self._buffers[key]
            buf.setflags(write=False)  # the rollout owns it from here (no copy)
            return buf[: self._rows[key]]

        status, message = _ending(last, status, message)
        return Rollout(
            t=done("t"),
            x=done("x"),
            u=done("u"),
            d=done("d"),
            diagnostics=done("diagnostics"),
            state_names=first.state_names,
            input_names=first.input_names,
            disturbance_names=first.disturbance_names,
            diagnostic_names=first.diagnostic_names,
            status=status,
            message=message,
            metadata=first.metadata,
            channels={
                key.removeprefix("channel:"): done(key)
                for key in self._buffers
                if key.startswith("channel:")
            },
        )


def join(pieces: Sequence[Rollout], *, status: Status | None = None, message: str = "") -> Rollout:
    """The rollout made of consecutive ``pieces`` of one run (:class:`Joiner`); a single
    piece is returned as it is (with ``status`` and ``message`` when given)."""
    if not pieces:
        raise ValueError("join needs at least one piece")
    if len(pieces) == 1:
        (piece,) = pieces
        status, message = _ending(piece, status, message)
        if status is piece.status and message == piece.message:
            return piece
        return dataclasses.replace(piece, status=status, message=message)
    joiner = Joiner(capacity=sum(p.n_intervals for p in pieces) + 1)
    for piece in pieces:
        joiner.add(piece)
    return joiner.rollout(status=status, message=message)


def collect(pieces: Iterable[Rollout]) -> Rollout:
    """The rollout of a run given in pieces (a backend's ``chunks``): :func:`join` of them.
    A run that stops early raises RolloutError from its last piece; it is raised again here
    with the rollout of every piece recorded up to the stop."""
    done: list[Rollout] = []
    try:
        done.extend(pieces)
    except RolloutError as err:
        done.append(err.rollout)
        raise RolloutError(str(err), join(done), err.t, err.x) from err.__cause__
    return join(done)


class RolloutError(RuntimeError):
    """A simulation that stopped early. ``rollout`` holds everything recorded before the stop;
    ``t`` and ``x`` are the time and state at which it stopped."""

    def __init__(self, message: str, rollout: Rollout, t: float, x: np.ndarray) -> None:
        super().__init__(message)
        self.rollout = rollout
        self.t = t
        self.x = np.asarray(x, dtype=float)
