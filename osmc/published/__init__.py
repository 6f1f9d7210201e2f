"""Every number the dissertation prints or plots, recomputed by the code and judged.

Each submodule of this package covers one part of the dissertation and exposes
``entries() -> list[Entry]``; :func:`collect` runs them all (in module-name order) and
returns the table. Nothing here is typed in but the *printed* values (with their source
line); every ``ours`` is computed at run time by the design procedures and simulations.

Statuses:
- ``match``: ours agrees with the printed value to the printed precision (half a unit in
  the last printed digit) or a tolerance stated in ``reason``; for a printed *claim* (an
  inequality, a bound, "converges"), ``match`` means the claim holds for ours, judged by a
  criterion the reason states;
- ``mismatch``: it does not, and we have no evidence the dissertation is wrong;
- ``thesis-error``: it does not, and the evidence (a residual, a derivation, a
  self-inconsistency of the text) shows the printed value is wrong;
- ``not-reproducible``: the dissertation lacks what is needed to recompute it (an
  unstated constant or noise model) and our value depends on our documented choice;
- ``figure-only``: the value is read off a figure (no printed digits); ``printed`` is our
  reading of the plot, and ours lies inside the interval ``reason`` states. A figure
  reading that ours falls *outside* is a ``mismatch`` (or ``thesis-error`` with evidence):
  use :func:`judge_interval`, never a hand-written status.

Every status is computed from the numbers (a verdict typed in as a string cannot fail);
every number quoted in a reason is formatted from a computed value.
"""

from __future__ import annotations

import importlib
import math
import pkgutil
from collections.abc import Sequence
from dataclasses import dataclass
from decimal import Decimal
from typing import Any

__all__ = [
    "STATUSES",
    "Entry",
    "collect",
    "judge_figure",
    "judge_interval",
    "judge_printed",
    "printed_tolerance",
]

STATUSES = ("match", "mismatch", "thesis-error", "not-reproducible", "figure-only")

Number = float | int | None
Value = Number | Sequence[Any]


@dataclass(frozen=True)
class Entry:
    """One published number. ``printed`` and ``ours`` are numbers or (nested) lists of
    numbers of the same shape; ``source`` says where the printed value stands (equation,
    table or figure, and the line of the reference text)."""

    key: str
    printed: Value
    ours: Value
    status: str
    reason: str
    source: str = ""
    unit: str = ""

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(
                f"status of {self.key!r} must be one of {STATUSES}, got {self.status!r}"
            )
        if not self.reason:
            raise ValueError(f"entry {self.key!r} needs a one-line reason")

    def as_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "printed": _plain(self.printed),
            "ours": _plain(self.ours),
            "status": self.status,
            "reason": self.reason,
            "source": self.source,
            "unit": self.unit,
        }


def _plain(value: Value, digits: int = 10) -> Any:
    """JSON-ready: floats rounded to ``digits`` significant digits (so that the committed
    table does not depend on the last bits of a BLAS), nested sequences as lists."""
    if value is None:
        return None
    if isinstance(value, bool):
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return float(f"{value:.{digits}g}")
    if isinstance(value, str):
        return value
    if hasattr(value, "tolist"):
        return _plain(value.tolist(), digits)
    return [_plain(v, digits) for v in value]


def printed_tolerance(printed: str) -> float:
    """Half a unit in the last printed digit of ``printed`` (e.g. '175.0455' -> 5e-5)."""
    exponent = Decimal(printed.strip()).as_tuple().exponent
    if not isinstance(exponent, int):
        raise ValueError(f"not a finite printed number: {printed!r}")
    return 0.5 * 10.0**exponent


def judge_printed(printed: str | Sequence[str], ours: Any, *, slack: float = 1e-9) -> bool:
    """True when every ``ours`` rounds to the printed text: |ours - printed| <= half a unit
    in the printed value's last digit (times ``1 + slack`` for float rounding)."""
    if isinstance(printed, str):
        tol = printed_tolerance(printed)
        return abs(float(ours) - float(printed)) <= tol * (1.0 + slack) + 1e-15
    ours_list = list(ours.tolist() if hasattr(ours, "tolist") else ours)
    if len(ours_list) != len(printed):
        return False
    return all(judge_printed(p, o, slack=slack) for p, o in zip(printed, ours_list, strict=True))


def judge_figure(read_off: float, ours: float, *, abs_tol: float) -> bool:
    """True when ours lies within ``abs_tol`` of the value read off a figure."""
    return abs(float(ours) - float(read_off)) <= abs_tol


def judge_interval(ours: float, lo: float, hi: float, *, fail_status: str = "mismatch") -> str:
    """The status of a figure reading: ``figure-only`` when ``lo <= ours <= hi`` (the
    interval the figure implies, which the entry's reason must state), else
    ``fail_status`` (``mismatch``, or ``thesis-error`` where the reason gives evidence)."""
    if fail_status not in STATUSES or fail_status == "figure-only":
        raise ValueError(f"fail_status must be a failing status, got {fail_status!r}")
    if not lo <= hi:
        raise ValueError(f"the interval must have lo <= hi, got [{lo!r}, {hi!r}]")
    return "figure-only" if lo <= float(ours) <= hi else fail_status


def collect(only: Sequence[str] | None = None) -> list[Entry]:
    """Run every ``osmc.published.<module>.entries()`` (or those named in ``only``) and
    return their entries in module order; keys must be unique."""
    names = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
    if only is not None:
        unknown = sorted(set(only) - set(names))
        if unknown:
            raise ValueError(f"unknown published module(s) {unknown}; valid: {names}")
        names = [n for n in names if n in only]
    entries: list[Entry] = []
    seen: set[str] = set()
    for name in names:
        module = importlib.import_module(f"{__name__}.{name}")
        for entry in module.entries():
            if entry.key in seen:
                raise ValueError(f"duplicate published key {entry.key!r} (module {name})")
            seen.add(entry.key)
            entries.append(entry)
    return entries
