"""Every number the dissertation prints or plots, recomputed by the code and judged.

Each submodule of this package covers one part of the dissertation and exposes
``entries() -> list[Entry]``; :func:`osmc.catalogue.collect` runs them all (in
module-name order) and returns the table. Nothing here is typed in but the *printed*
values (with their source line); every ``ours`` is computed at run time by the design
procedures and simulations.

A submodule reads as the catalogue its table is: its problem data, the runs its rows
share, the named functions that compute ours and judge it, then its rows (:class:`Row`:
key, the value as printed, its source, and those two functions); ``entries()`` is
:func:`evaluate` of the rows on the runs they share (computed once). The same rows
evaluated on the runs of another reading of the text are its sensitivity rows
(:func:`reading_entries`).

Statuses:
- ``match``: ours agrees with the printed value to the printed precision (half a unit in
  the last printed digit) or a tolerance stated in ``reason``; for a printed *claim* (an
  inequality, a bound, "converges"), ``match`` means the claim holds for ours, judged by a
  criterion the reason states;
- ``mismatch``: it does not, and we have no evidence the dissertation is wrong;
- ``convention``: it does not as printed, but the printed value is right under a sign or
  scaling convention the text also uses elsewhere: a named transform of ours reproduces the
  printed digits (:func:`holds_under`; e.g. Table 2.1's k, which are those of -phi, the
  form s = Cx - phi of eq. 2.28);
- ``rounding``: a last-digit slip (:func:`is_rounding_slip`): the printed value is ours
  off by one unit in its last digit (truncation or double rounding), ours rounded at one
  decimal fewer and padded with a 0, or a value the text derived from an intermediate it
  rounded to its printed precision (e.g. 2 x the 4-decimal P_bar11 = 223.1263; the rules
  are :data:`ROUNDING_RULES`);
- ``typo``: ours, printed to the same digits, differs from the printed text in exactly one
  digit or by the transposition of two adjacent digits (:func:`is_typo`; 40.0988 for
  40.0998);
- ``thesis-error``: a substantive error: the evidence (a residual, a derivation, a
  counterexample, a self-inconsistency of the text) shows the printed value or claim is
  wrong, and none of the three classes above explains it; the reason names its kind, one
  of :data:`SUBSTANTIVE_KINDS` (wrong equation solved, unstable loop, bound not a
  certificate, cost below the noise-free floor, ...);
- ``not-reproducible``: the dissertation lacks what is needed to recompute it (an
  unstated constant or noise model) and our value depends on our documented choice;
- ``figure-only``: the value is read off a figure (no printed digits); ``printed`` is our
  reading of the plot, and ours lies inside the interval ``reason`` states. A figure
  reading that ours falls *outside* is a ``mismatch`` (or ``thesis-error`` with evidence):
  use :func:`judge_interval`, never a hand-written status.

The four error classes (:data:`ERROR_CLASSES`, most serious first) are decided by
:func:`error_class` from the printed text and ours, tested in the order convention,
rounding, typo; ``thesis-error`` when none applies. A printed claim or a figure reading has
no digits to slip, so where its evidence stands it is a ``thesis-error`` of a named kind.

Every status is computed from the numbers (a verdict typed in as a string cannot fail);
every number quoted in a reason is formatted from a computed value.

Sensitivity rows. Where a verdict may depend on a choice the text leaves open (the control
period of the continuous-time laws, sign(0), the quadrotor's switching law), the rows built
from the runs that choice acts on are recomputed under each other reading *by the same code
and the same judge* and added as ``<base key>.reading.<name>`` (:func:`reading_entry`): the
base row keeps the project's reading, the reading row carries ours and the status under
the alternative, judged on the interval or criterion the base row's reason states (so a
reading row's reason need not repeat it). Each choice covers the rows of the figures it
acts on, and any other row of the same runs whose verdict it changes. A reading row's
reason has a fixed form that :func:`parse_reading` reads back (the report's sensitivity
subsection is built from it):
``reading <name>: <what>; base reading <name>: <what>; ours <v> (<status>) vs <v> (<status>)
under the base reading[; <detail>]; the text supports <name>: <evidence with its line>``,
where the supported name is a reading's name or ``both`` (the text backs each). A
choice may add a summary row (``sec2.5.3.control_period``, ``sec3.6.control_period``: the
largest trajectory difference of the 1 ms hold and its order in the period). Reading
names: ``continuous`` (the law evaluated at every integrator stage, no hold) vs
``hold_1ms``; ``sign0_is_1`` vs ``sign0_is_0``; ``sat10`` (sat(10 s), the boundary layer
1/mu of Table 5.4's mu = 10) vs ``sign_1ms`` (the printed sign law, held 1 ms).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from decimal import ROUND_HALF_UP, Decimal
from typing import Any

import numpy as np

__all__ = [
    "ERROR_CLASSES",
    "READING",
    "ROUNDING_RULES",
    "STATUSES",
    "SUBSTANTIVE_KINDS",
    "Entry",
    "RoundedIntermediate",
    "Row",
    "Verdict",
    "control_period_entry",
    "error_class",
    "evaluate",
    "explain",
    "holds_under",
    "is_rounding_slip",
    "is_typo",
    "judge_figure",
    "judge_interval",
    "judge_printed",
    "most_serious_error",
    "printed_tolerance",
    "round_half_away",
    "rounding_rule",
    "substantive_kind",
    "typo_kind",
]

STATUSES = (
    "match",
    "mismatch",
    "thesis-error",
    "typo",
    "rounding",
    "convention",
    "not-reproducible",
    "figure-only",
)

# The statuses that say the dissertation is wrong, most serious first.
ERROR_CLASSES = ("thesis-error", "typo", "rounding", "convention")

# The kinds of substantive error a ``thesis-error`` reason must name: each kind with the
# other phrasings of it that a reason may use instead of the kind itself.
SUBSTANTIVE_KINDS: dict[str, tuple[str, ...]] = {
    # the printed value solves another equation than the one stated (eq. 4.89's P)
    "wrong equation solved": (),
    # the stated design's (sliding or closed) loop has an eigenvalue with Re >= 0
    "unstable loop": (),
    # a printed bound that the stated test refutes inside it (eq. 3.96, eq. 4.90)
    "bound not a certificate": (),
    # a printed expected cost below the least cost of any control without noise (Table 2.2)
    "cost below the noise-free floor": ("the minimum of the noise-free I1",),
    # two results printed as different of laws that are the same loop (the OSMC and LQR)
    "same loop": (
        "rollouts equal the optimal control's",
        "the OSMC control is u = -K_lqr x exactly",
    ),
    # a run printed as converged that the stated design cannot bring to the target
    "does not converge": (),
    # a design assumption the stated data violate (stage 1 within Delta, M above 5.6)
    "premise fails": (),
    # a stated identity, lemma or inequality refuted by a computed counterexample
    "false claim": (),
    # printed data that contradict each other (a law and its coefficients, a figure and x0)
    "self-inconsistent data": (),
    # a figure that no control input can produce from the printed initial state
    "impossible for any control": (),
    # a printed value the stated procedure cannot return (Table 2.1's M)
    "procedure cannot give it": (),
    # a formula that needs the inverse of a matrix singular for every choice (eq. 2.78)
    "singular formula": (),
}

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


Verdict = tuple[str, str]  # (status, reason)


@dataclass(frozen=True)
class Row:
    """One row of a chapter's catalogue: a number the dissertation prints (or a claim, or
    a figure reading) and how ours is computed and judged.

    ``printed`` is the value as printed: text keeps its digits (``"482.4"``, a list of
    them for a printed vector); a claim or a figure reading is the number it states or
    implies. ``ours(runs)`` computes our value from the runs the chapter's rows share (the
    argument of :func:`evaluate`); ``judge(printed, ours, runs)`` returns the status and
    the one-line reason, every number in it formatted from a computed value. Both are
    named functions of the chapter module (``functools.partial`` of one where rows differ
    only in a signal or a band)."""

    key: str
    printed: Any
    source: str
    ours: Callable[[Any], Value]
    judge: Callable[[Any, Any, Any], Verdict]
    unit: str = ""


def _printed_value(printed: Any) -> Value:
    """The Entry's ``printed``: printed text as numbers, nested sequences as lists."""
    if isinstance(printed, str):
        return float(printed)
    if isinstance(printed, Sequence):
        return [_printed_value(p) for p in printed]
    return printed


def evaluate(rows: Iterable[Row], runs: Any) -> list[Entry]:
    """The Entry of each row, its ours computed and judged on ``runs``."""
    out = []
    for row in rows:
        ours = row.ours(runs)
        status, reason = row.judge(row.printed, ours, runs)
        out.append(
            Entry(
                key=row.key,
                printed=_printed_value(row.printed),
                ours=ours,
                status=status,
                reason=reason,
                source=row.source,
                unit=row.unit,
            )
        )
    return out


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


def substantive_kind(reason: str) -> str | None:
    """The first of :data:`SUBSTANTIVE_KINDS` that ``reason`` names (the kind itself or one
    of its phrasings), else None."""
    for kind, phrases in SUBSTANTIVE_KINDS.items():
        if any(p in reason for p in (kind, *phrases)):
            return kind
    return None


def _decimals(printed: str) -> int:
    exponent = Decimal(printed.strip()).as_tuple().exponent
    if not isinstance(exponent, int):
        raise ValueError(f"not a finite printed number: {printed!r}")
    return -exponent


def round_half_away(value: float, decimals: int) -> Decimal:
    """``value`` rounded to ``decimals`` decimals, halves away from zero, as an exact
    Decimal (of the float's shortest repr, so 0.06105 is a half and rounds to 0.0611)."""
    return Decimal(repr(float(value))).quantize(Decimal(1).scaleb(-decimals), ROUND_HALF_UP)


@dataclass(frozen=True)
class RoundedIntermediate:
    """A value the text derives from an intermediate it prints rounded: ``derive`` maps the
    intermediate to the value (``derive(exact)`` is the exact value), ``decimals`` is the
    precision the text prints the intermediate to, ``name`` says which it is."""

    name: str
    exact: float
    decimals: int
    derive: Callable[[float], float]

    def rounded(self) -> Decimal:
        return round_half_away(self.exact, self.decimals)

    def value(self) -> float:
        """The derivation applied to the intermediate rounded to its printed precision."""
        return float(self.derive(float(self.rounded())))


ROUNDING_RULES = ("rounded intermediate", "one unit", "one decimal fewer")


def rounding_rule(
    printed: str, exact: float, *, via: RoundedIntermediate | None = None
) -> str | None:
    """The first of :data:`ROUNDING_RULES` by which ``printed`` (which does not round from
    ``exact``) is a last-digit slip of ``exact``, else None; d is the printed number of
    decimals:

    - ``rounded intermediate``: ``via`` names an intermediate the text prints to
      ``via.decimals`` decimals, and the printed value agrees to its digits with
      ``via.derive`` applied to that rounded intermediate (``via.derive(via.exact)`` must
      equal ``exact`` to a relative 1e-9);
    - ``one unit``: the printed value and ``exact`` rounded to d decimals differ by exactly
      one unit in the d-th decimal (a truncation instead of a rounding, a double rounding
      through d + 1 decimals, a slipped last digit);
    - ``one decimal fewer``: the printed value equals ``exact`` rounded to d - 1 decimals
      (its last printed digit a padding 0; only for d >= 1).
    """
    if judge_printed(printed, exact):
        return None
    if via is not None:
        derived = float(via.derive(via.exact))
        if not math.isclose(derived, float(exact), rel_tol=1e-9, abs_tol=1e-15):
            raise ValueError(
                f"{via.name}: derive(exact) = {derived!r} is not the exact value {exact!r}"
            )
        if judge_printed(printed, via.value()):
            return "rounded intermediate"
    d = _decimals(printed)
    shown = Decimal(printed.strip())
    if abs(shown - round_half_away(exact, d)) == Decimal(1).scaleb(-d):
        return "one unit"
    if d >= 1 and shown == round_half_away(exact, d - 1):
        return "one decimal fewer"
    return None


def is_rounding_slip(printed: str, exact: float, *, via: RoundedIntermediate | None = None) -> bool:
    """True when ``printed`` is a last-digit slip of ``exact`` by one of the rules of
    :func:`rounding_rule`."""
    return rounding_rule(printed, exact, via=via) is not None


def typo_kind(printed: str, ours: float) -> str | None:
    """``one digit`` when ``printed`` (which does not round from ``ours``) differs from ours
    rounded to the printed decimals (halves away from zero) in exactly one digit,
    ``adjacent transposition`` when it differs by swapping two adjacent digits, else None;
    both need the same sign and the same number of digits (a sign is a convention's
    business, a lost or extra digit is no typo of this kind), at least three significant
    digits and the same leading digit."""
    if judge_printed(printed, ours):
        return None
    text = printed.strip()
    mine = round_half_away(ours, _decimals(text))
    shown = Decimal(text)
    if shown.is_signed() != mine.is_signed() and shown != 0 and mine != 0:
        return None
    a = text.lstrip("+-").replace(".", "")
    b = f"{abs(mine):f}".replace(".", "")
    if len(a) != len(b):
        return None
    # A slip of the pen needs digits around it: the digits up to the first significant one
    # and that one must agree (a 1-2 digit number, or a wrong leading digit, is another
    # number, not a typo of ours).
    lead = len(a) - len(a.lstrip("0"))
    if len(a) - lead < 3:
        return None
    diff = [i for i, (x, y) in enumerate(zip(a, b, strict=True)) if x != y]
    if diff and diff[0] <= lead:
        return None
    if len(diff) == 1:
        return "one digit"
    swapped = (
        len(diff) == 2
        and diff[1] == diff[0] + 1
        and a[diff[0]] == b[diff[1]]
        and a[diff[1]] == b[diff[0]]
    )
    return "adjacent transposition" if swapped else None


def is_typo(printed: str, ours: float) -> bool:
    """True when ``printed`` is a typo of ``ours`` by :func:`typo_kind`: one digit wrong,
    or two adjacent digits swapped, in ours printed to the same digits."""
    return typo_kind(printed, ours) is not None


def holds_under(printed: str | Sequence[str], ours: Any, transform: Callable[[Any], Any]) -> bool:
    """True when ``printed`` does not round from ``ours`` but does from ``transform(ours)``
    (:func:`judge_printed`): the printed value is ours under another convention (a sign
    flip, a scaling), which the caller names together with where the text uses it."""
    return not judge_printed(printed, ours) and judge_printed(printed, transform(ours))


def error_class(
    printed: str,
    ours: float,
    *,
    conventions: Iterable[Callable[[float], float]] = (),
    via: RoundedIntermediate | None = None,
) -> str:
    """The class of a printed number that does not round from ``ours``: ``convention``
    when one of ``conventions`` (transforms of ours into a convention the text uses
    elsewhere) reproduces it (:func:`holds_under`), else ``rounding``
    (:func:`is_rounding_slip`, with ``via``), else ``typo`` (:func:`is_typo`), else
    ``thesis-error``. Only for a printed value shown wrong: a value that rounds from ours
    is a match, which this refuses."""
    if judge_printed(printed, ours):
        raise ValueError(f"printed {printed!r} rounds from ours {ours!r}: a match, not an error")
    if any(holds_under(printed, ours, t) for t in conventions):
        return "convention"
    if is_rounding_slip(printed, ours, via=via):
        return "rounding"
    if is_typo(printed, ours):
        return "typo"
    return "thesis-error"


def explain(
    printed: str,
    ours: float,
    *,
    conventions: Mapping[str, Callable[[float], float]] | None = None,
    via: RoundedIntermediate | None = None,
) -> tuple[str, str]:
    """:func:`error_class` with the clause a reason gives for it, which starts with the
    class: ``conventions`` maps a description of each convention (what it is and where the
    text uses it) to its transform of ours. For ``thesis-error`` the clause is the class
    alone: the caller names the substantive kind (:data:`SUBSTANTIVE_KINDS`)."""
    conventions = dict(conventions or {})
    cls = error_class(printed, ours, conventions=conventions.values(), via=via)
    d = _decimals(printed)
    if cls == "convention":
        name = next(n for n, t in conventions.items() if holds_under(printed, ours, t))
        return cls, f"convention: the printed {printed} is ours ({ours:.{d + 2}f}) under {name}"
    if cls == "rounding":
        rule = rounding_rule(printed, ours, via=via)
        if rule == "rounded intermediate" and via is not None:
            why = (
                f"derived from {via.name} rounded to {via.decimals} decimals ({via.rounded()}), "
                f"which gives {via.value():.{d + 1}f}"
            )
        elif rule == "one unit":
            why = f"one unit of its last digit from ours rounded, {round_half_away(ours, d)}"
        else:
            why = f"ours rounded to {d - 1} decimals, {round_half_away(ours, d - 1)}, padded with 0"
        return cls, f"rounding ({rule}): the printed {printed} is {why}"
    if cls == "typo":
        kind = typo_kind(printed, ours)
        return cls, (
            f"typo ({kind}): ours to the printed {d} decimals is {round_half_away(ours, d)}, "
            f"the printed {printed}"
        )
    return cls, cls


def most_serious_error(classes: Iterable[str]) -> str:
    """The most serious of some :data:`ERROR_CLASSES` (the class of a row of several
    printed numbers)."""
    found = set(classes)
    unknown = found - set(ERROR_CLASSES)
    if unknown or not found:
        raise ValueError(f"need classes among {ERROR_CLASSES}, got {sorted(found)}")
    return next(c for c in ERROR_CLASSES if c in found)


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


READING = ".reading."
_READING_REASON = re.compile(
    r"^reading (?P<reading>[a-z0-9_]+): (?P<what>.*?); base reading "
    r"(?P<base_reading>[a-z0-9_]+): (?P<base_what>.*?); ours .*; the text supports "
    r"(?P<supported>[a-z0-9_]+): (?P<evidence>.*)$"
)


def _brief(value: Value) -> str:
    """A value as a reason quotes it: 4 significant digits, lists bracketed."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int | float):
        return f"{value:.4g}"
    return "[" + ", ".join(_brief(v) for v in value) + "]"


def reading_entries(
    base: Sequence[Entry],
    alternatives: Sequence[Entry],
    name: str,
    *,
    detail_format: str = ".2g",
    unit: str = "",
    **reading: str,
) -> list[Entry]:
    """:func:`reading_entry` for every row of ``base``, each against the row of the same key
    in ``alternatives``; ``detail`` is ``|difference| <value><unit>`` where both values are
    finite floats (``detail_format`` formats it). ``reading`` holds the keyword arguments
    of :func:`reading_entry` (``reading``, ``base_name``, ``base_reading``, ``supported``,
    ``evidence``)."""
    alt = {e.key: e for e in alternatives}
    out = []
    for e in base:
        a = alt[e.key]
        numeric = all(isinstance(v, float) and math.isfinite(v) for v in (e.ours, a.ours))
        diff = f"|difference| {abs(a.ours - e.ours):{detail_format}}{unit}" if numeric else ""
        out.append(reading_entry(e, name, a, detail=diff, **reading))
    return out


def control_period_entry(
    key: str,
    *,
    section: str,
    pairs: Mapping[str, tuple[Any, Any]],
    state_names: Sequence[str],
    resolution: Sequence[float],
    resolution_text: str,
    control_dt: float,
    fit: Mapping[float, float],
    fit_window: float,
    flips: int,
    n_rows: int,
    reading: str,
    evidence: str,
    source: str,
    note: str = "",
) -> Entry:
    """The summary row of a control-period sensitivity: ``pairs`` maps each run's name to
    its (held, continuous) rollouts; the largest state difference, judged against the
    figures' ``resolution`` per state (``resolution_text`` says where it comes from), and
    its order of convergence in the period from ``fit`` (period -> difference, over
    [0, ``fit_window``] s). ``flips`` of the ``n_rows`` figure rows change verdict."""
    from osmc.continuous import convergence_order, trajectory_difference

    diffs = {n: trajectory_difference(h, c) for n, (h, c) in pairs.items()}
    worst = max(diffs, key=lambda n: diffs[n][0])
    d_max, j, t_max = diffs[worst]
    per_state = [
        max(float(np.max(np.abs(h.x[:, i] - c.x[:, i]))) for h, c in pairs.values())
        for i in range(len(state_names))
    ]
    ok = all(d <= r for d, r in zip(per_state, resolution, strict=True))
    order = convergence_order(dict(fit))
    maxima = ", ".join(f"{n} {d:.2g}" for n, d in zip(state_names, per_state, strict=True))
    return Entry(
        key=key,
        printed=None,
        ours=[d_max, order],
        status="match" if ok else "mismatch",
        reason=(
            f"[largest |x_hold - x_cont|, its order in the period]: the "
            f"{control_dt * 1e3:g} ms hold against the continuous-time evaluation of "
            f"{section}'s laws ({reading}) differs by at most {d_max:.2g} "
            f"({state_names[j]} of the {worst} run at t = {t_max:.3g} s; max over the runs: "
            f"{maxima}), judged against the figures' resolution (a quarter tick: "
            f"{resolution_text}): "
            + ("below it" if ok else "above it")
            + f"; it converges with order {order:.2f} in the period (fit over "
            + ", ".join(f"{dt * 1e3:g} ms: {v:.2g}" for dt, v in fit.items())
            + f", on [0, {fit_window:g}] s); {flips} of the {n_rows} figure rows change "
            f"verdict (their .reading.continuous rows); {note}the text supports continuous: "
            + evidence
        ),
        source=source,
    )


def reading_entry(
    base: Entry,
    name: str,
    alternative: Entry,
    *,
    reading: str,
    base_name: str,
    base_reading: str,
    supported: str,
    evidence: str,
    detail: str = "",
) -> Entry:
    """The sensitivity row of ``base`` under the reading ``name``: ``alternative`` is the
    base row as the same code computes it under that reading (same key, same judge), so
    its ``ours`` and ``status`` are carried over, never typed. ``reading`` and
    ``base_reading`` say what each reading is (``base_name`` names the base row's),
    ``supported`` is the reading the text supports (a name, or ``both``) and ``evidence``
    quotes the text with its line; ``detail`` adds computed numbers."""
    if alternative.key != base.key:
        raise ValueError(f"alternative {alternative.key!r} is not a recomputation of {base.key!r}")
    for label, token in (("name", name), ("base_name", base_name), ("supported", supported)):
        if not re.fullmatch(r"[a-z0-9_]+", token):
            raise ValueError(f"{label} must be a lower-case token, got {token!r}")
    reason = (
        f"reading {name}: {reading}; base reading {base_name}: {base_reading}; ours "
        f"{_brief(alternative.ours)} ({alternative.status}) vs {_brief(base.ours)} "
        f"({base.status}) under the base reading"
        + (f"; {detail}" if detail else "")
        + f"; the text supports {supported}: {evidence}"
    )
    return Entry(
        key=base.key + READING + name,
        printed=base.printed,
        ours=alternative.ours,
        status=alternative.status,
        reason=reason,
        source=base.source,
        unit=base.unit,
    )


def parse_reading(key: str, reason: str) -> dict[str, str] | None:
    """``{base, reading, what, base_reading, base_what, supported, evidence}`` of a
    sensitivity row (its key and reason as :func:`reading_entry` writes them: the base
    row's key, the two readings' names and descriptions, the reading the text supports and
    its evidence), or None for any other row."""
    if READING not in key:
        return None
    base, _, name = key.rpartition(READING)
    m = _READING_REASON.match(reason)
    if m is None or m["reading"] != name:
        raise ValueError(f"{key!r} is a reading row whose reason does not have the fixed form")
    return {"base": base, **m.groupdict()}
