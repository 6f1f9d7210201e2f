"""Markdown tables of the Monte-Carlo sweeps (:mod:`sim.monte_carlo`'s dicts)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["sweep_markdown"]


def _g(v: Any, fmt: str = ".4g") -> str:
    return "-" if v is None else format(v, fmt)


def _stat(d: Mapping[str, Any]) -> str:
    """mean ± sem [ci_low, ci_high] (n)."""
    if d is None:
        return "-"
    if d.get("mean") is None:
        return "-"
    if d.get("sem") is None:
        return f"{_g(d['mean'])} (n = {d['n']})"
    return (
        f"{_g(d['mean'])} ± {_g(d['sem'], '.2g')} "
        f"[{_g(d['ci_low'])}, {_g(d['ci_high'])}] (n = {d['n']})"
    )


def _costs(s: Mapping[str, Any], metrics: tuple[str, ...], groups: tuple[str, ...]) -> list[str]:
    lines = []
    for backend, rows in s["results"].items():
        head = (
            "| controller | "
            + " | ".join(f"{m} {g}".strip() for m in metrics for g in groups)
            + " |"
        )
        lines += [f"*{backend} backend*", "", head, "|---" * (1 + len(metrics) * len(groups)) + "|"]
        for name, row in rows.items():
            cells = []
            for m in metrics:
                for g in groups:
                    cells.append(_stat(row[m][g] if g else row[m]))
            failed = f" ({len(row['failed'])} failed)" if row.get("failed") else ""
            lines.append(f"| {name}{failed} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


def _map(s: Mapping[str, Any]) -> list[str]:
    lines = []
    for name, m in s["systems"].items():
        factors = m["factors"]
        lines += [
            f"*{name}* (MuJoCo, {m['duration']:g} s; converged: {m['convergence']['description']}"
            f"; overall {m['fraction']:.0%})",
            "",
            "| x(0) ("
            + ", ".join(m["state_names"])
            + ") | "
            + " | ".join(f"mass x{f:g}" for f in factors)
            + " |",
            "|---" * (1 + len(factors)) + "|",
        ]
        for x0, conv, err in zip(m["initial_states"], m["converged"], m["error"], strict=True):
            cells = [
                ("yes" if c else "no") + ("" if e is None else f" ({e:.2g})")
                for c, e in zip(conv, err, strict=True)
            ]
            lines.append(
                "| (" + ", ".join(f"{v:.3g}" for v in x0) + ") | " + " | ".join(cells) + " |"
            )
        lines.append("")
    return lines


def sweep_markdown(s: Mapping[str, Any]) -> str:
    """The table(s) of one sweep: mean ± standard error [95 % CI] (n) per controller and
    backend, or the robustness map's converged/not (error) per initial state and factor."""
    kind = s["sweep"]
    lines = [s["what"][0].upper() + s["what"][1:] + ".", ""]
    if "statistics" in s:
        s = {**s, "statistics": s["statistics"][0].upper() + s["statistics"][1:]}
    if kind == "tables-2.2-2.3":
        r = s["realisations"]
        lines += [
            f"Over the dissertation's {r['table']} realisations (seeds {s['seeds']['table'][0]}-"
            f"{s['seeds']['table'][1]}) and over {r['large']} (seeds {s['seeds']['large'][0]}-"
            f"{s['seeds']['large'][1]}) on the {', '.join(s.get('large_backends', []))} "
            f"backend. {s['statistics']}.",
            "",
            *_costs(s, ("I1", "I2"), ("table", "large")),
        ]
    elif kind == "pendulum-costs":
        per = s.get("realisations_per_backend", {})
        counts = ", ".join(f"{n} on the {b} backend" for b, n in per.items())
        lines += [
            f"Realisations (seeds from 0): {counts or s['realisations']}. {s['statistics']}.",
            "",
            *_costs(s, ("I_3_73", "x1_settling"), ("",)),
        ]
    elif kind == "robustness-map":
        lines += ["Each cell: converged or not (the convergence error; <= 1 converged).", ""]
        lines += _map(s)
    return "\n".join(lines).rstrip() + "\n"
