"""``results/README.md`` from the summary that :mod:`sim.reproduce` computed.

Every number in the text comes from the summary (itself written to ``summary.json``): this
module formats, it computes nothing but the per-item verdict, which is the most serious
status among the item's published entries (mismatch, then the error classes thesis-error,
typo, rounding, convention, then not-reproducible, figure-only, match), the entry that
decides it (:func:`deciding_entry`), and, in the sensitivity subsections, how many verdicts
another reading changes.

The report opens with a summary: one row per figure or table of the dissertation with a
verdict (and per chapter, its loose equations), linked to its section. Table cells hold
each reason's first clause (:func:`short_reason`); the full reasons follow each table in a
``<details>`` block. Citations of the reference text's lines are given their printed page
(:mod:`sim.report.citations`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

from osmc.published import ERROR_CLASSES, READING, parse_reading
from sim.report.catalogue import CATALOGUE, Item
from sim.report.citations import cite, pages

__all__ = [
    "REASON_LENGTH",
    "SEVERITY",
    "anchor",
    "deciding_entry",
    "divergence_text",
    "item_entries",
    "render",
    "sensitivity_section",
    "short_reason",
    "summary_section",
    "verdict",
]

REASON_LENGTH = 140  # characters of a reason in a table cell; the rest in <details>

SEVERITY = (
    "mismatch",
    "thesis-error",
    "typo",
    "rounding",
    "convention",
    "not-reproducible",
    "figure-only",
    "match",
)

_STATUS_TEXT = {
    "match": "our number agrees with the printed one within half a unit of its last digit "
    "(or the stated tolerance)",
    "mismatch": "our number disagrees with the printed one and the text's own data explain neither",
    "thesis-error": "the printed number or claim is substantively wrong (wrong equation solved, "
    "unstable loop, bound not a certificate, cost below the noise-free floor, ...)",
    "typo": "the printed number is ours with one digit wrong or two adjacent digits swapped",
    "rounding": "the printed number is a last-digit slip of ours (one unit off, or derived from "
    "a rounded intermediate)",
    "convention": "the printed number is ours under a sign or scaling convention the text uses "
    "elsewhere",
    "not-reproducible": "the number depends on something the text does not give",
    "figure-only": "read off a figure; the reading tolerance is stated",
}


def verdict(entries: Sequence[Mapping[str, Any]]) -> str | None:
    """The most serious status among ``entries`` (None when there are none)."""
    statuses = {e["status"] for e in entries}
    return next((s for s in SEVERITY if s in statuses), None)


def _discrepancy(entry: Mapping[str, Any]) -> float:
    """|ours - printed| / |printed| of a scalar entry (inf where printed is 0 and ours is
    not; -1 where either is not a number, so that such an entry decides only by order)."""
    a, b = entry.get("printed"), entry.get("ours")
    scalar = (int, float)
    if isinstance(a, bool) or isinstance(b, bool):
        return -1.0
    if not (isinstance(a, scalar) and isinstance(b, scalar)):
        return -1.0
    if not (math.isfinite(a) and math.isfinite(b)):
        return -1.0
    if a == 0:
        return 0.0 if b == 0 else math.inf
    return abs(b - a) / abs(a)


def deciding_entry(entries: Sequence[Mapping[str, Any]]) -> Mapping[str, Any] | None:
    """The entry that decides the verdict of ``entries``: among those whose status is the
    verdict, the one whose number is furthest from the printed one (relative), the first
    of them on a tie or where none is a scalar; None without entries."""
    v = verdict(entries)
    if v is None:
        return None
    mine = [e for e in entries if e["status"] == v]
    return max(mine, key=_discrepancy)  # max keeps the first of equals


def item_entries(item_id: str, entries: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The published entries of a figure or table: keys ``<id>.<...>`` or ``<id>``, less
    the sensitivity rows (``<key>.reading.<name>``: other readings of a choice the text
    leaves open, which :func:`sensitivity_section` shows), so that an item's verdict is
    that of the project's readings."""
    return [
        e
        for e in entries
        if (e["key"] == item_id or e["key"].startswith(item_id + ".")) and not _is_reading(e)
    ]


def _is_reading(entry: Mapping[str, Any]) -> bool:
    return READING in entry["key"]


def _chapter(key: str) -> int | None:
    """The chapter a key belongs to: the number after its leading letters (``fig5.8.F1_max``,
    ``thm3.1.hjb.s_bound``, ``sec2.5.3.control_period``)."""
    head = key.split(".")[0].lstrip("abcdefghijklmnopqrstuvwxyz")
    return int(head) if head.isdigit() else None


def sensitivity_section(entries: Sequence[Mapping[str, Any]], chapter: int) -> list[str]:
    """The chapter's "Sensitivity to choices the text leaves open" subsection: per choice
    (a pair of readings), what each reading is, the reading the text supports with its
    evidence, and per base row its verdict and ours under each reading (a changed verdict in
    bold); then the chapter's summary rows (``*.control_period``). Empty when the chapter
    has no sensitivity row."""
    by_key = {e["key"]: e for e in entries}
    groups: dict[tuple[str, str], list[tuple[dict[str, str], Mapping[str, Any]]]] = {}
    for e in entries:
        parts = parse_reading(e["key"], e["reason"])
        if parts is None or _chapter(parts["base"]) != chapter:
            continue
        groups.setdefault((parts["reading"], parts["base_reading"]), []).append((parts, e))
    summaries = [
        e for e in entries if e["key"].endswith(".control_period") and _chapter(e["key"]) == chapter
    ]
    if not groups and not summaries:
        return []
    lines = [
        f"### Sensitivity to choices the text leaves open (Chapter {chapter})",
        "",
        "Where a verdict may depend on a choice the text leaves open, the rows built from the "
        "affected runs are recomputed under the other reading by the same code and judge "
        "(keys `<base key>.reading.<name>`, in [published.md](published.md)); the base rows "
        "above keep the project's reading.",
        "",
    ]
    for (name, base_name), rows in groups.items():
        first = rows[0][0]
        changed = 0
        table = [
            f"| base row | verdict, {base_name} | verdict, {name} | ours, {base_name} | "
            f"ours, {name} |",
            "|---|---|---|---|---|",
        ]
        for parts, e in rows:
            base = by_key.get(parts["base"])
            base_status = base["status"] if base is not None else "-"
            base_ours = base["ours"] if base is not None else None
            flip = base is not None and base_status != e["status"]
            changed += flip
            unit = f" {e['unit']}" if e.get("unit") else ""
            status = f"**{e['status']}**" if flip else e["status"]
            table.append(
                f"| `{parts['base']}` | {base_status} | {status} | {_num(base_ours)}{unit} | "
                f"{_num(e['ours'])}{unit} |"
            )
        lines += [
            f"**{name} vs {base_name}.** {name}: {_cell(first['what'])}; {base_name} (the base "
            f"rows): {_cell(first['base_what'])}. The text supports **{first['supported']}**: "
            f"{_cell(cite(first['evidence'], prose=True))}. Verdicts changed: {changed} of "
            f"{len(rows)}.",
            "",
            *table,
            "",
        ]
    for e in summaries:
        lines += [
            f"Summary `{e['key']}` ({e['status']}, ours {_num(e['ours'])}): "
            f"{_cell(cite(e['reason'], prose=True))}",
            "",
        ]
    return lines


def _loose_chapter(key: str) -> int | None:
    """The chapter of an entry that is not a figure's or a table's (``eq2.54.k1``,
    ``sec2.7.a_eta``, ``thm4.2.bound``), else None."""
    if key.startswith(("fig", "table")):
        return None
    head = key.split(".")[0].lstrip("abcdefghijklmnopqrstuvwxyz")
    return int(head) if head.isdigit() else None


def _num(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(_num(x) for x in v) + "]"
    return str(v)


def _cell(text: str) -> str:
    # "|" would end the cell; "[" could open a link ("[F1..F4](0)" in a reason).
    return str(text).replace("|", "\\|").replace("[", "\\[").replace("\n", " ")


def _prose(text: str) -> str:
    # "[" could open a link; "<" a tag inside <details>.
    return str(text).replace("[", "\\[").replace("<", "&lt;").replace("\n", " ")


_CLAUSE_END = re.compile(r"[;:] |\. (?=[A-Z(])")


def short_reason(text: str, limit: int = REASON_LENGTH) -> tuple[str, bool]:
    """(the reason as a table shows it, whether it was shortened): the whole reason when it
    has at most ``limit`` characters; else its first clause (up to the first ``;``, ``:``
    or sentence end outside brackets, at least 30 characters in) when that fits, else its
    first ``limit`` characters to a word boundary; a shortened reason ends with " …"."""
    text = " ".join(str(text).split())
    if len(text) <= limit:
        return text, False
    depth = 0
    opens, closes = "([{", ")]}"
    for k, ch in enumerate(text[: limit + 1]):
        if ch in opens:
            depth += 1
        elif ch in closes:
            depth = max(0, depth - 1)
        elif depth == 0 and k >= 30 and _CLAUSE_END.match(text, k):
            return text[:k].rstrip(" .;:") + " …", True
    cut = text.rfind(" ", 0, limit)
    return text[: cut if cut > 0 else limit].rstrip(" .;:,") + " …", True


def _details(title: str, rows: Sequence[tuple[str, str]]) -> list[str]:
    """A collapsed block of ``rows`` (key, full text) below a table; empty without rows."""
    if not rows:
        return []
    return [
        "<details>",
        f"<summary>{title}</summary>",
        "",
        *(f"- `{key}`: {_prose(text)}" for key, text in rows),
        "",
        "</details>",
    ]


def _entries_table(entries: Sequence[Mapping[str, Any]]) -> list[str]:
    """The entries' table (each reason shortened, each source with its page), then the
    full reasons that were shortened in a <details> block."""
    if not entries:
        return []
    lines = [
        "| key | printed | ours | verdict | reason | source |",
        "|---|---|---|---|---|---|",
    ]
    full: list[tuple[str, str]] = []
    for e in entries:
        unit = f" {e['unit']}" if e.get("unit") else ""
        reason = cite(e["reason"], prose=True)
        shown, cut = short_reason(reason)
        if cut:
            full.append((e["key"], reason))
        lines.append(
            f"| `{e['key']}` | {_num(e['printed'])}{unit} | {_num(e['ours'])}{unit} | "
            f"{e['status']} | {_cell(shown)} | {_cell(cite(e.get('source') or ''))} |"
        )
    if full:
        n = len(full)
        lines += ["", *_details(f"Full reasons ({n} shortened above)", full)]
    return lines


def anchor(heading: str) -> str:
    """The fragment GitHub gives a Markdown heading (``"### Table 2.2: I1"`` ->
    ``"table-22-i1"``): lower case, every character but letters, digits, ``_``, ``-`` and
    spaces dropped, spaces as hyphens (the report's headings are unique, so no ``-1``)."""
    text = heading.lstrip("#").strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _heading(item: Item) -> str:
    return f"### {item.kind} {item.number}: {item.caption}"


def _loose_heading(chapter: int) -> str:
    return f"### Equations and sections of Chapter {chapter}"


def _brief(v: Any) -> str:
    """A number for the summary: lists of more than three shortened."""
    if isinstance(v, list) and len(v) > 3:
        return "[" + ", ".join(_num(x) for x in v[:3]) + ", …]"
    return _num(v)


def _summary_row(chapter: int, heading: str, entries: Sequence[Mapping[str, Any]]) -> str:
    v = verdict(entries)
    e = deciding_entry(entries)
    assert v is not None and e is not None
    n = sum(x["status"] == v for x in entries)
    unit = f" {e['unit']}" if e.get("unit") else ""
    claim = heading.lstrip("#").strip()
    printed = "none printed" if e["printed"] is None else f"printed {_brief(e['printed'])}{unit}"
    ours = "none computed" if e["ours"] is None else f"ours {_brief(e['ours'])}{unit}"
    return (
        f"| {chapter} | [{_cell(claim)}](#{anchor(heading)}) | {v} ({n} of {len(entries)}) | "
        f"`{e['key']}`: {printed}, {ours} |"
    )


def summary_section(summary: Mapping[str, Any]) -> list[str]:
    """The report's opening table: per chapter, each figure or table of the dissertation
    that has published entries, then the chapter's loose equations and sections; per row
    its verdict (with how many of its entries have that status), the entry that decides it
    (:func:`deciding_entry`) and a link to its section. Then one line on the twins: the
    signal that diverges first in each scenario that diverges."""
    entries = summary["published"]["entries"]
    lines = [
        "## Summary",
        "",
        "One row per figure or table of the dissertation with recomputed numbers (and per "
        "chapter its other equations and sections); the verdict is the most serious status "
        "among the row's entries, the number the entry that decides it (of those with that "
        "status, the furthest from the printed value). Each claim links to its section.",
        "",
        "| chapter | claim | verdict | the number that decides it |",
        "|---|---|---|---|",
    ]
    for chapter in (2, 3, 4, 5):
        for item in CATALOGUE:
            if item.chapter != chapter:
                continue
            mine = item_entries(item.id, entries)
            if mine:
                lines.append(_summary_row(chapter, _heading(item), mine))
        rest = [e for e in entries if _loose_chapter(e["key"]) == chapter and not _is_reading(e)]
        if rest:
            lines.append(_summary_row(chapter, _loose_heading(chapter), rest))
    twins = summary.get("twins", {})
    diverging = []
    for name, t in twins.items():
        first, names = _first_divergence(t["comparison"]["signals"])
        if first is not None:
            diverging.append(f"{name} ({', '.join(names)} at {first:g} s)")
    if twins:
        lines += [
            "",
            f"MuJoCo twins ([section](#{anchor('## The MuJoCo twins against the reduced models')})"
            f"): {len(twins) - len(diverging)} of {len(twins)} scenarios stay within every "
            "threshold; the first signal to diverge in the others: "
            + ("; ".join(diverging) or "none")
            + ".",
        ]
    return [*lines, ""]


def _item_section(
    item: Item, entries: Sequence[Mapping[str, Any]], figures: Mapping[str, Mapping[str, Any]]
) -> list[str]:
    mine = item_entries(item.id, entries)
    ours = [f for fid, f in figures.items() if fid == item.id or fid.startswith(item.id + ".")]
    lines = [_heading(item), ""]
    where = f"dissertation {pages(item.line)}, caption at l. {item.line} of the text"
    if not item.data:
        lines += [f"A drawing ({where}): no data to recompute.", ""]
        return lines
    lines += [f"*In the {where}.*", ""]
    v = verdict(mine)
    if v is None and not ours:
        note = item.note or "Not recomputed: no scenario or published module covers it."
        lines += [cite(note, prose=True), ""]
        return lines
    if v is not None:
        counts = {s: sum(e["status"] == s for e in mine) for s in SEVERITY}
        spread = ", ".join(f"{n} {s}" for s, n in counts.items() if n)
        lines += [f"**Verdict: {v}** ({spread}; {_STATUS_TEXT[v]}).", ""]
    for f in ours:
        image = f"![{f['id']}]({f['png']})" if f["png"] else "(not drawn in quick mode)"
        lines += [image, "", f"*{f['title']}.* {f['what']}", ""]
    lines += _entries_table(mine)
    if mine:
        lines.append("")
    return lines


def _time(value: Any) -> float | None:
    """A time to divergence, None where there is none (null or nan)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    return float(value)


def _first_divergence(
    signals: Mapping[str, Mapping[str, Any]], names: Sequence[str] | None = None
) -> tuple[float | None, list[str]]:
    """(the earliest time to divergence among ``signals`` (those in ``names``), the
    signals that diverge at it, in their order)."""
    times = {
        k: t
        for k, s in signals.items()
        if (names is None or k in names) and (t := _time(s["time_to_divergence"])) is not None
    }
    if not times:
        return None, []
    first = min(times.values())
    return first, [k for k, t in times.items() if t == first]


def divergence_text(comparison: Mapping[str, Any], state_names: Sequence[str]) -> str:
    """The sentence naming the signal(s) that diverge first and when, and the first state
    to diverge where that is a later one: ``"Earliest divergence: v2, u2 at 0.333 s (of
    15 signals compared; first state: y at 2.079 s)."``"""
    signals = comparison["signals"]
    first, names = _first_divergence(signals)
    if first is None:
        return f"No signal diverges (of {len(signals)} compared)."
    text = f"Earliest divergence: {', '.join(names)} at {first:g} s (of {len(signals)} compared"
    t_state, states = _first_divergence(signals, state_names)
    if t_state is not None and not set(states) & set(names):
        text += f"; first state: {', '.join(states)} at {t_state:g} s"
    elif t_state is None:
        text += "; no state diverges"
    return text + ")."


def _twins_section(twins: Mapping[str, Mapping[str, Any]], clips: Mapping[str, Any]) -> list[str]:
    lines = [
        "## The MuJoCo twins against the reduced models",
        "",
        "Each scenario runs on the reduced model (analytic backend, solid lines) and on its "
        "MJCF twin (MuJoCo, dashed), with the same controller object, initial state and "
        "noise realisation. The table gives, per state, the largest and final |difference| "
        "and the time to divergence (the first time the difference exceeds the threshold "
        "shown; `-` when it never does). Exact twins (double integrator, pendulum, TORA) "
        "agree to rounding; the quadrotor, car and lane change differ by the terms their "
        "model READMEs name.",
        "",
    ]
    for name, t in twins.items():
        comp = t["comparison"]
        states = [k for k in comp["signals"] if k in t["state_names"]]
        backs = comp.get("backends", {})
        ends = "; ".join(
            f"{b}: {v['status']}" + ("" if v["status"] == "completed" else f" at {v['t_end']:g} s")
            for b, v in backs.items()
        )
        lines += [
            f"### {name}",
            "",
            f"![{name}]({t['overlay']})" if t["overlay"] else "(not drawn in quick mode)",
            "",
            f"Runs ({t['duration']:g} s): {ends}. {divergence_text(comp, t['state_names'])}",
            "",
            "| state | max abs diff | final abs diff | threshold | diverges at (s) |",
            "|---|---|---|---|---|",
        ]
        for k in states:
            s = comp["signals"][k]
            tt = _time(s["time_to_divergence"])
            tt = "-" if tt is None else f"{tt:g}"
            lines.append(
                f"| {k} | {s['max_abs']:.3g} | {s['final']:.3g} | {s['threshold']:g} | {tt} |"
            )
        if name in clips:
            c = clips[name]
            lines += [
                "",
                f"Clip from its MCAP log (MuJoCo solid, reduced model as the ghost): "
                f"[{c['file']}]({c['file']}) ({c['frames']} frames, {c['bytes'] / 1e3:.0f} kB).",
            ]
        lines.append("")
    return lines


def _sweeps_section(sweeps: Mapping[str, Any]) -> list[str]:
    lines = [
        "## Monte-Carlo sweeps",
        "",
        "Each case is a pure function of its specification (scenario, backend, seed, "
        "perturbation), seeded per case, so the numbers do not depend on how the cases are "
        "scheduled (serial, a process pool or a Dask cluster give them bit for bit): each "
        "case is the same compiled run as its solo run.",
        "",
    ]
    for name, s in sweeps.items():
        lines += [f"### {s.get('title', name)}", ""]
        if s.get("description"):
            lines += [s["description"], ""]
        table = s.get("table_markdown")
        if table:
            lines += [cite(table, prose=True), ""]
    return lines


def render(summary: Mapping[str, Any]) -> str:
    """The whole ``results/README.md``."""
    entries = summary["published"]["entries"]
    figures = summary["figures"]
    counts = summary["published"]["counts"]
    quick = summary["quick"]
    lines = [
        "# Results: the dissertation and its physics validation, regenerated",
        "",
        "Generated by `python -m sim reproduce" + (" --quick" if quick else "") + "` "
        f"in {summary['timings']['total']:.0f} s; do not edit by hand. Every number here is in "
        "`summary.json`.",
        "",
        "Sources: R. Xu, *Optimal Sliding Mode Control and Stabilization of Underactuated "
        "Systems*, Ohio State, 2007 (its reduced models, recomputed by `osmc`), and the "
        "MuJoCo twins of `models/` (driven by `sim`). The dissertation is cited by printed "
        "page, with the line of the project's text extraction of it as a second key "
        "(`p. 34 (l. 1965)`; the extraction is not shipped).",
        "",
        *summary_section(summary),
        f"Published numbers: {len(entries)} entries: "
        + ", ".join(f"{counts.get(s, 0)} {s}" for s in SEVERITY)
        + ". Errors of the dissertation by class: "
        + ", ".join(f"{counts.get(s, 0)} {s}" for s in ERROR_CLASSES)
        + f" ({sum(counts.get(s, 0) for s in ERROR_CLASSES)} in all; "
        + "; ".join(f"{s}: {_STATUS_TEXT[s]}" for s in ERROR_CLASSES)
        + "). The verdict of a figure or table is the most serious status among its entries; "
        "every entry's reason names its evidence. The full table, with the equations and "
        "sections that belong to no figure, is [published.md](published.md).",
        "",
        "Colours: the reduced model (analytic backend) solid, the MuJoCo twin dashed, the "
        "dissertation's printed axis ranges dotted grey.",
        "",
        "Contents: [Summary](#summary) · [Chapter 2](#chapter-2) · [Chapter 3](#chapter-3) "
        "· [Chapter 4](#chapter-4) · [Chapter 5](#chapter-5) · "
        "[Noise of Tables 2.2-2.3](#noise-of-tables-22-23) · "
        "[MuJoCo twins](#the-mujoco-twins-against-the-reduced-models)"
        " · [Fidelity ladder](#fidelity-ladder) · "
        "[Timestep and integrator study](#timestep-and-integrator-study) · "
        "[Monte-Carlo sweeps](#monte-carlo-sweeps) · "
        "[Robustness](#robustness-to-matched-mismatch-mujoco) · [Timings](#timings)",
        "",
    ]
    for chapter in (2, 3, 4, 5):
        lines += [f"## Chapter {chapter}", ""]
        for item in CATALOGUE:
            if item.chapter == chapter:
                lines += _item_section(item, entries, figures)
        rest = [e for e in entries if _loose_chapter(e["key"]) == chapter and not _is_reading(e)]
        if rest:
            lines += [
                _loose_heading(chapter),
                "",
                "The published numbers of this chapter that belong to no figure or table.",
                "",
                *_entries_table(rest),
                "",
            ]
        lines += sensitivity_section(entries, chapter)
    if "noise" in summary:
        lines += [
            "## Noise of Tables 2.2-2.3",
            "",
            "The text gives only 'band-limited white noise' with |xi| < 15 "
            f"{cite('(l. 1965-1970)', prose=True)} and "
            "Fig. 2.2. Over the family of held noises (Gaussian, Gaussian clipped at 15, "
            "uniform; hold times 0.1-100 ms; any intensity), the two printed mean I2s fix the "
            "hold time (through their ratio: the SMC's fast loop sees the held noise's "
            "spectral roll-off) and the intensity; the distribution then decides the bound "
            "and the look of Fig. 2.2 (`osmc/published/ch2_noise.py`).",
            "",
            f"![noise family]({summary['noise']['plot']})",
            "",
            cite(summary["noise"]["table_markdown"], prose=True),
            "",
        ]
    lines += _twins_section(summary["twins"], summary.get("clips", {}))
    lines += [
        "## Fidelity ladder",
        "",
        "Each physical system climbs from the reduced model to the MuJoCo rigid body, then "
        "adds the actuator limits, contact and friction (the car), and a model mismatch "
        "(every mass and inertia x1.15, the design nominal). Each rung is the named scenario "
        "variant `<scenario>@<rung>`; the columns say which rung introduces which part of "
        "the difference.",
        "",
        cite(summary["ladder"]["table_markdown"], prose=True),
        "",
        "## Timestep and integrator study",
        "",
        "MuJoCo's Euler, implicitfast and RK4 at three or four timesteps per twin, against a "
        "reference (the exact or DOP853 solution of the reduced model for the exact twins, "
        "MuJoCo RK4 at a finer step otherwise). 'Closed loop' runs the law on the twin; "
        "'replay' feeds the reference's control samples open loop, which isolates the "
        "integration error.",
        "",
    ]
    for png in summary["timestep"]["plots"]:
        lines += [f"![timestep study]({png})", ""]
    lines += [cite(summary["timestep"]["table_markdown"], prose=True), ""]
    lines += _sweeps_section(summary["sweeps"])
    if "robustness" in summary:
        table = cite(summary["robustness"]["table_markdown"], prose=True).splitlines()
        lines += [
            "## Robustness to matched mismatch (MuJoCo)",
            "",
            *(("##" + ln) if ln.startswith("#") else ln for ln in table[1:]),
            "",
        ]
    lines += ["## Timings", "", "| step | wall s |", "|---|---|"]
    for step, t in summary["timings"].items():
        lines.append(f"| {step} | {t:.1f} |")
    return "\n".join(lines) + "\n"
