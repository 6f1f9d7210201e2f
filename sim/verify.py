"""``reproduce --verify``: a fresh summary against the committed one, with a tolerance per
kind of quantity, each derived below; every verdict exactly.

What is byte for byte and what is not. On one machine, a rerun gives the same bits (the
same code path, the same libraries). Across machines, the last bits of libm, of numpy's SIMD
kernels and of the BLAS kernels (chosen by CPU) differ, so a computed number may differ in
its last digits; a verdict must not. :func:`verify` compares with these tolerances:

``verdict``
    statuses, booleans, names, counts, the set of keys: exactly.
``number``
    every deterministic number (the published numbers, the noise identification, the twin
    comparisons, the ladder's observables, the noise-driven costs of fixed seeds): ``|a - b|
    <= 1e-9 max(|a|, |b|) + 1e-11``. Derivation: the same code and the same inputs (the
    noise samples are PCG64 bits through numpy's ziggurat, the same on every platform); only
    last-bit rounding differs, 1e-16 relative per operation, accumulated over at most 50,000
    steps and amplified by the conditioning of the solves (Riccati, eigen: condition numbers
    below 1e3 here) to below 1e-11 relative; the published numbers are stored to 10
    significant digits (5e-11 relative). 1e-9 leaves a factor 20 over the storage rounding.
    The absolute floor is for quantities that are round-off themselves (an exact twin's
    difference, measured <= 4e-12; a residual; the difference of two equal curves, 2.2e-13
    on one CPU and 2.2e-14 on another): two such values agree when both are below 1e-11.
``map-cell``
    a robustness-map cell's convergence error (the largest |x - target| / tolerance over
    the last second of a 40-50 s MuJoCo run of a switching law): relative 1e-2. The law's
    sign decisions turn a last-bit difference into a different chattering pattern, which
    the maximum over the window samples: moving the initial state by 1-3 ulp moves a TORA
    cell by up to 8.3e-4 relative (``bench/roundoff_sensitivity.py``; one cell moved by
    8.2e-5 between an AVX2 and an AVX-512 machine); 1e-2 is ten times the largest spread
    measured. The cell's verdict (error <= 1) is compared exactly unless the error lies
    within that tolerance of 1.
``order``
    a measured order of convergence of the timestep study: 0.1 absolute (full run; an
    order fitted through errors a decade above the 2e-13 floor moves in its second
    decimal when the errors move by round-off: 3.73 on one CPU, 3.74 on another), 0.3 for
    the quick run's shorter horizon (the spread of the full study's halving-by-halving
    orders).
``statistic``
    a quick run's mean over the first n noise realisations against the full run's mean
    over all of them: within 4 full-run standard deviations (a 2-sample mean has sd
    sigma/sqrt 2: 4 sigma is 5.7 of its own sd, a chance below 1e-7 under normality).

Free text written for a reader (reasons, tables rendered to markdown, titles) is not
compared: it quotes the numbers above, formatted. A status message inside a compared
structure (``the state left the domain at t=6.467 s: x=[...]``) is: its words exactly, each
number it quotes by the kind's tolerance plus half a unit of the digit it is printed to.
Timings, versions, file sizes and the git commit differ by nature and are not compared
either.

A quick run is checked as a sample of the full one: its published numbers and twin
comparisons are computed identically; its noise realisations are the full run's first
seeds; its robustness-map cells and robustness cases are cells and cases of the full run;
its study horizons are shorter (orders within 0.3, ladder statuses equal).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["TOLERANCES", "Finding", "Tolerance", "format_findings", "verify"]


@dataclass(frozen=True)
class Tolerance:
    """``|a - b| <= rel * max(|a|, |b|) + abs`` (``rel = abs = 0``: equal)."""

    kind: str
    rel: float = 0.0
    abs: float = 0.0

    def holds(self, a: float, b: float) -> bool:
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        if math.isinf(a) or math.isinf(b):
            return a == b
        return abs(a - b) <= self.rel * max(abs(a), abs(b)) + self.abs

    def describe(self) -> str:
        if self.rel == 0.0 and self.abs == 0.0:
            return "exact"
        parts = [f"rel {self.rel:g}"] if self.rel else []
        return " + ".join([*parts, f"abs {self.abs:g}"] if self.abs else parts)


TOLERANCES: dict[str, Tolerance] = {
    "verdict": Tolerance("verdict"),
    "number": Tolerance("number", rel=1e-9, abs=1e-11),
    "map-cell": Tolerance("map-cell", rel=1e-2),
    "order": Tolerance("order", abs=0.1),
    "order-quick": Tolerance("order-quick", abs=0.3),
}
"""The tolerance of each kind of quantity (the module docstring derives each)."""


@dataclass(frozen=True)
class Finding:
    """One quantity out of tolerance: where, ours, the committed value, the rule."""

    path: str
    ours: Any
    committed: Any
    rule: str

    def as_row(self) -> tuple[str, str, str, str]:
        return (self.path, _short(self.ours), _short(self.committed), self.rule)


def _short(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.12g}"
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _compare(path: str, ours: Any, theirs: Any, kind: str) -> Iterator[Finding]:
    """Recursively: numbers by ``kind``'s tolerance (None for a non-finite number on both
    sides), everything else exactly."""
    tol = TOLERANCES[kind]
    if _is_number(ours) and _is_number(theirs):
        if isinstance(ours, int) and isinstance(theirs, int):
            if ours != theirs:
                yield Finding(path, ours, theirs, "exact (an integer)")
        elif not tol.holds(float(ours), float(theirs)):
            yield Finding(path, ours, theirs, f"{kind}: {tol.describe()}")
    elif isinstance(ours, Mapping) and isinstance(theirs, Mapping):
        if set(ours) != set(theirs):
            yield Finding(f"{path} (keys)", sorted(ours), sorted(theirs), "verdict: exact")
        for k in [k for k in ours if k in theirs]:
            yield from _compare(f"{path}.{k}", ours[k], theirs[k], kind)
    elif isinstance(ours, list) and isinstance(theirs, list):
        if len(ours) != len(theirs):
            yield Finding(f"{path} (length)", len(ours), len(theirs), "verdict: exact")
        for i, (a, b) in enumerate(zip(ours, theirs, strict=False)):
            yield from _compare(f"{path}[{i}]", a, b, kind)
    elif isinstance(ours, str) and isinstance(theirs, str) and ours != theirs:
        if not _same_text(ours, theirs, tol):
            quotes = _NUMBER.search(ours) or _NUMBER.search(theirs)
            rule = f"text exact, its numbers {kind}: {tol.describe()}" if quotes else ""
            yield Finding(path, ours, theirs, rule or "verdict: exact")
    elif ours != theirs:
        yield Finding(path, ours, theirs, "verdict: exact")


_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def _last_digit(token: str) -> float:
    """Half a unit of the last digit ``token`` prints (``6.467`` -> 5e-4, ``1e-10`` -> 5e-11)."""
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (int(exponent or 0) - decimals)


def _same_text(a: str, b: str, tol: Tolerance) -> bool:
    """A message that quotes numbers (``diverged at t=6.467 s: x=[...]``): the words equal,
    each number within ``tol`` plus half a unit of the last digit it is printed to."""
    if _NUMBER.sub("#", a) != _NUMBER.sub("#", b):
        return False
    na, nb = _NUMBER.findall(a), _NUMBER.findall(b)
    return all(
        Tolerance(tol.kind, tol.rel, tol.abs + max(_last_digit(x), _last_digit(y))).holds(
            float(x), float(y)
        )
        for x, y in zip(na, nb, strict=True)
    )


def _same_names(path: str, ours: Mapping, theirs: Mapping) -> Iterator[Finding]:
    missing, extra = sorted(theirs.keys() - ours.keys()), sorted(ours.keys() - theirs.keys())
    if missing:
        yield Finding(f"{path} (missing)", "absent", missing, "verdict: exact")
    if extra:
        yield Finding(f"{path} (not committed)", extra, "absent", "verdict: exact")


def _without_text(step: Mapping) -> dict:
    """A step's numbers without what it wrote for a reader (markdown) or as a file name."""
    return {k: v for k, v in step.items() if k not in ("table_markdown", "plot")}


def _published(ours: dict, theirs: dict) -> Iterator[Finding]:
    a = {e["key"]: e for e in ours["entries"]}
    b = {e["key"]: e for e in theirs["entries"]}
    yield from _same_names("published", a, b)
    for key in [k for k in a if k in b]:
        yield from _compare(
            f"published.{key}.status", a[key]["status"], b[key]["status"], "verdict"
        )
        yield from _compare(f"published.{key}.ours", a[key]["ours"], b[key]["ours"], "number")
    yield from _compare("published.counts", ours["counts"], theirs["counts"], "verdict")


def _twins(ours: dict, theirs: dict) -> Iterator[Finding]:
    yield from _same_names("twins", ours, theirs)
    for name in [n for n in ours if n in theirs]:
        a, b = ours[name], theirs[name]
        yield from _compare(f"twins.{name}.exact_twin", a["exact_twin"], b["exact_twin"], "verdict")
        yield from _compare(f"twins.{name}.comparison", a["comparison"], b["comparison"], "number")


def _noise_tables(ours: dict, theirs: dict, quick: bool) -> Iterator[Finding]:
    q, f = ours["results"], theirs["results"]
    for backend, rows in q.items():
        for ctrl, row in rows.items():
            for metric, m in row.items():
                path = f"sweeps.tables-2.2-2.3.{backend}.{ctrl}.{metric}"
                full = f.get(backend, {}).get(ctrl, {}).get(metric)
                if full is None:
                    yield Finding(path, "present", "absent", "verdict: exact")
                    continue
                if not isinstance(m, Mapping):  # "failed": the seeds that did not complete
                    yield from (_failed_seeds if quick else _compare)(path, m, full, "verdict")
                    continue
                for size, block in m.items():  # "table" (10 realisations), "large" (200)
                    fb = full.get(size)
                    if block is None or fb is None:  # "large" runs on some backends only
                        yield from _compare(f"{path}.{size}", block, fb, "verdict")
                    elif not quick:
                        yield from _compare(f"{path}.{size}", block, fb, "number")
                    elif "values" in block:  # the first seeds of the same sweep
                        n = len(block["values"])
                        yield from _compare(
                            f"{path}.{size}.values", block["values"], fb["values"][:n], "number"
                        )
                    else:
                        yield from _statistic(f"{path}.{size}", block, fb)


def _failed_seeds(path: str, quick: list, full: list, kind: str = "verdict") -> Iterator[Finding]:
    """A quick run's failed realisations are the full run's among its first seeds."""
    if not set(map(repr, quick)) <= set(map(repr, full)):
        yield Finding(path, quick, full, "verdict: the full run's failures")


def _statistic(path: str, quick: Mapping, full: Mapping) -> Iterator[Finding]:
    if not abs(quick["mean"] - full["mean"]) <= 4.0 * full["std"]:
        yield Finding(
            f"{path}.mean", quick["mean"], full["mean"], "statistic: 4 std of the full run"
        )


def _pendulum_costs(ours: dict, theirs: dict, quick: bool) -> Iterator[Finding]:
    q, f = ours["results"], theirs["results"]
    for backend, rows in q.items():
        for approach, row in rows.items():
            for metric, m in row.items():
                path = f"sweeps.pendulum-costs.{backend}.{approach}.{metric}"
                full = f[backend][approach][metric]
                if not quick:
                    yield from _compare(path, m, full, "number")
                elif isinstance(m, Mapping):
                    yield from _statistic(path, m, full)
                else:
                    yield from _failed_seeds(path, m, full)


def _robustness_map(ours: dict, theirs: dict) -> Iterator[Finding]:
    tol = TOLERANCES["map-cell"]
    for name, m in ours["systems"].items():
        full = theirs["systems"].get(name)
        if full is None:
            yield Finding(f"sweeps.robustness-map.{name}", "present", "absent", "verdict: exact")
            continue
        for i, x0 in enumerate(m["initial_states"]):
            if x0 not in full["initial_states"]:
                yield Finding(f"sweeps.robustness-map.{name}.x0", x0, "absent", "verdict: exact")
                continue
            fi = full["initial_states"].index(x0)
            for j, factor in enumerate(m["factors"]):
                fj = full["factors"].index(factor)
                path = f"sweeps.robustness-map.{name}[x0={x0}, factor={factor}]"
                a, b = m["error"][i][j], full["error"][fi][fj]
                if (a is None) != (b is None) or (a is not None and not tol.holds(a, b)):
                    yield Finding(f"{path}.error", a, b, f"map-cell: {tol.describe()}")
                near_one = a is not None and tol.holds(a, 1.0)
                ca, cb = m["converged"][i][j], full["converged"][fi][fj]
                if ca != cb and not near_one:
                    yield Finding(f"{path}.converged", ca, cb, "verdict: exact")


def _robustness(ours: dict, theirs: dict, quick: bool) -> Iterator[Finding]:
    cases = {(c["scenario"], c["factor"], c["seed"]): c for c in theirs["cases"]}
    for c in ours["cases"]:
        key = (c["scenario"], c["factor"], c["seed"])
        path = f"robustness.cases[{c['scenario']}, factor={c['factor']}, seed={c['seed']}]"
        full = cases.get(key)
        if full is None:
            yield Finding(path, "present", "absent", "verdict: exact")
            continue
        yield from _compare(f"{path}.status", c["status"], full["status"], "verdict")
        yield from _compare(f"{path}.costs", c["costs"], full["costs"], "number")
    if not quick:
        yield from _compare("robustness.rows", ours["rows"], theirs["rows"], "number")


def _orders(ours: dict, theirs: dict, quick: bool) -> Iterator[Finding]:
    kind = "order-quick" if quick else "order"
    tol = TOLERANCES[kind]
    # The quick horizon is checked on the pendulum, whose orders are clean (RK4 about 4,
    # Euler 1); the double integrator's RK4 is exact to rounding and has none.
    systems = ("inverted-pendulum",) if quick else tuple(theirs["systems"])
    for system in systems:
        qs, fs = ours["systems"].get(system), theirs["systems"][system]
        if qs is None:
            yield Finding(f"timestep.{system}", "absent", "present", "verdict: exact")
            continue
        for integ, by_ref in fs["orders"].items():
            for ref, by_metric in by_ref.items():
                for metric, f in by_metric.items():
                    q = qs["orders"].get(integ, {}).get(ref, {}).get(metric, {})
                    path = f"timestep.{system}.{integ}.{ref}.{metric}.order"
                    a, b = q.get("order"), f.get("order")
                    if a is None or b is None:
                        if (a is None) != (b is None) and not quick:
                            yield Finding(path, a, b, "verdict: exact")
                    elif not tol.holds(a, b):
                        yield Finding(path, a, b, f"{kind}: {tol.describe()}")


def _ladder(ours: dict, theirs: dict, quick: bool) -> Iterator[Finding]:
    for system, s in ours["systems"].items():
        full = theirs["systems"].get(system)
        if full is None:
            yield Finding(f"ladder.{system}", "present", "absent", "verdict: exact")
            continue
        rungs = [r["rung"] for r in s["rungs"]]
        yield from _compare(
            f"ladder.{system}.rungs", rungs, [r["rung"] for r in full["rungs"]], "verdict"
        )
        for r, fr in zip(s["rungs"], full["rungs"], strict=False):
            path = f"ladder.{system}.{r['rung']}"
            yield from _compare(f"{path}.status", r.get("status"), fr.get("status"), "verdict")
            if not quick:
                yield from _compare(
                    f"{path}.observables", r.get("observables"), fr.get("observables"), "number"
                )


def verify(ours: Mapping[str, Any], committed: Mapping[str, Any]) -> list[Finding]:
    """Every quantity of ``ours`` (a summary, quick or full) out of tolerance against
    ``committed`` (a full run's summary), in the order of the report. Steps missing from
    ``ours`` are skipped; a step missing from ``committed`` is a finding."""
    if committed.get("quick") is not False:
        raise ValueError(
            f"committed must be a full run's summary (quick = false), got quick = "
            f"{committed.get('quick')!r}"
        )
    quick = bool(ours.get("quick"))
    if not quick and ours.get("quick") is not False:
        raise ValueError(f"ours must be a summary (quick true or false), got {ours.get('quick')!r}")
    checks = {
        "published": lambda a, b: _published(a, b),
        "noise": lambda a, b: _compare("noise", _without_text(a), _without_text(b), "number"),
        "twins": lambda a, b: _twins(a, b),
        "ladder": lambda a, b: _ladder(a, b, quick),
        "timestep": lambda a, b: _orders(a, b, quick),
        "sweeps": lambda a, b: [
            *_noise_tables(a["tables-2.2-2.3"], b["tables-2.2-2.3"], quick),
            *_pendulum_costs(a["pendulum-costs"], b["pendulum-costs"], quick),
            *_robustness_map(a["robustness-map"], b["robustness-map"]),
        ],
        "robustness": lambda a, b: _robustness(a, b, quick),
    }
    findings: list[Finding] = []
    for step, check in checks.items():
        if step not in ours:
            continue
        if step not in committed:
            findings.append(Finding(step, "present", "absent", "verdict: exact"))
            continue
        findings.extend(check(ours[step], committed[step]))
    return findings


def format_findings(findings: list[Finding], *, limit: int = 50) -> str:
    """A plain-text table of the findings (at most ``limit`` rows, then a count)."""
    if not findings:
        return "every quantity within its tolerance"
    header = ("quantity", "ours", "committed", "tolerance")
    rows = [f.as_row() for f in findings[:limit]]
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(4)]
    lines = [
        "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
        for r in (header, *rows)
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    if len(findings) > limit:
        lines.append(f"... and {len(findings) - limit} more")
    lines.append(f"{len(findings)} quantit{'y' if len(findings) == 1 else 'ies'} out of tolerance")
    return "\n".join(lines)
