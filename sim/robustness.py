"""The robustness claim of sliding-mode control, tested in MuJoCo.

A sweep over matched model mismatch (every body's mass and inertia scaled by the same
factor, 0.7 .. 1.3) with the dissertation's noise: on the double integrator the optimal
control (LQR), the conventional SMC and the OSMC (plus the corrected OSMC variant), scored
by I1 and I2 (eqs 2.56-2.57); on the pendulum the HJB, CLF and SDRE surfaces, scored by the
cost of eq. 3.73. The controllers keep their nominal designs; only the physics changes.

Each case (scenario x factor x seed) is a :class:`sim.sweep.CaseSpec` evaluated by a pure
function of it, so :func:`sweep` runs on :func:`sim.sweep.run_sweep`: serially, on a local
fork pool, on a Dask cluster (``"dask://HOST:PORT"``) or through any
``concurrent.futures.Executor``, with the same results bit for bit.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from osmc.published.ch2_double_integrator import costs as di_costs
from osmc.published.ch3_inverted_pendulum import costs as pendulum_cost
from sim import sweep as sweep_engine
from sim.files import write_atomic
from sim.sweep import CaseSpec, evaluate, run_sweep

__all__ = [
    "FACTORS",
    "CaseResult",
    "RobustnessCase",
    "evaluate_costs",
    "run_case",
    "summarise",
    "sweep",
    "write_table",
]

FACTORS = (0.7, 0.85, 1.0, 1.15, 1.3)
DOUBLE_INTEGRATOR = (
    "double-integrator/optimal",
    "double-integrator/smc",
    "double-integrator/osmc",
    "double-integrator/osmc-on-surface",
)
PENDULUM = ("inverted-pendulum/hjb", "inverted-pendulum/clf", "inverted-pendulum/sdre")


@dataclass(frozen=True)
class RobustnessCase:
    scenario: str
    factor: float
    seed: int
    backend: str = "mujoco"
    duration: float | None = None

    def spec(self) -> CaseSpec:
        """The engine's case: the model's masses and inertias scaled by ``factor``."""
        return CaseSpec(
            self.scenario,
            self.backend,
            seed=self.seed,
            perturbation={} if self.factor == 1.0 else {"mass": self.factor},
            duration=self.duration,
        )


@dataclass(frozen=True)
class CaseResult:
    case: RobustnessCase
    costs: dict[str, float]
    status: str


def _pendulum_costs(rollout) -> dict[str, float]:
    return {"I_3_73": pendulum_cost(rollout)["I_3_73"]}


def evaluate_costs(spec: CaseSpec) -> sweep_engine.CaseResult:
    """The engine's case function: I1, I2 (double integrator) or I_3_73 (pendulum)."""
    family = spec.scenario.startswith("double-integrator/")
    return evaluate(spec, di_costs if family else _pendulum_costs)


def _result(case: RobustnessCase, r: sweep_engine.CaseResult) -> CaseResult:
    return CaseResult(case=case, costs=dict(r.metrics), status=r.status)


def run_case(case: RobustnessCase) -> CaseResult:
    """One case: the scenario on its model with mass and inertia scaled by ``factor``."""
    return _result(case, evaluate_costs(case.spec()))


def sweep(
    scenarios: Sequence[str],
    factors: Sequence[float] = FACTORS,
    seeds: Iterable[int] = range(10),
    *,
    duration: float | None = None,
    executor: Executor | str | None = "serial",
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[CaseResult]:
    """Every scenario x factor x seed, in that order; ``executor``, ``workers`` and
    ``progress(done, total)`` (cases) as in :func:`sim.sweep.run_sweep` (default: serial;
    ``None``: a local fork pool)."""
    cases = [
        RobustnessCase(s, f, seed, duration=duration)
        for s in scenarios
        for f in factors
        for seed in seeds
    ]
    results = run_sweep(
        [c.spec() for c in cases],
        evaluate_costs,
        executor=executor,
        workers=workers,
        progress=progress,
    )
    return [_result(c, r) for c, r in zip(cases, results, strict=True)]


def summarise(results: Sequence[CaseResult]) -> list[dict]:
    """Mean (and standard error) of every cost per scenario and factor."""
    groups: dict[tuple[str, float], list[CaseResult]] = {}
    for r in results:
        groups.setdefault((r.case.scenario, r.case.factor), []).append(r)
    rows = []
    for (scenario, factor), rs in sorted(groups.items()):
        row = {
            "scenario": scenario,
            "factor": factor,
            "n": len(rs),
            "failed": sum(r.status != "completed" for r in rs),
        }
        for cost in rs[0].costs:
            values = [r.costs[cost] for r in rs]
            row[cost] = statistics.fmean(values)
            row[f"{cost}_se"] = (
                statistics.stdev(values) / np.sqrt(len(values)) if len(values) > 1 else float("nan")
            )
        rows.append(row)
    return rows


def write_table(results: Sequence[CaseResult], out_dir: Path) -> tuple[Path, Path]:
    rows = summarise(results)
    out_dir.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out_dir / "robustness.json", out_dir / "robustness.md"
    write_atomic(
        json_path,
        json.dumps(
            {
                "rows": rows,
                "cases": [
                    {**asdict(r.case), "costs": r.costs, "status": r.status} for r in results
                ],
            },
            indent=1,
        )
        + "\n",
    )
    lines = [
        "# Robustness to matched mass/inertia mismatch (MuJoCo)",
        "",
        "Generated by `python -m sim robustness`; do not edit. Every body's mass and inertia",
        "scaled by `factor`; the controllers keep their nominal designs. Means over the seeds",
        "(standard error in brackets). I1, I2: eqs 2.56-2.57 (with the 1/2; I2 over 10-20 s);",
        "I_3_73: the cost of eq. 3.73.",
        "",
    ]
    for family, names in (
        ("Double integrator (§2.5.3)", DOUBLE_INTEGRATOR),
        ("Inverted pendulum (§3.6)", PENDULUM),
    ):
        fam = [r for r in rows if r["scenario"] in names]
        if not fam:
            continue
        costs = [
            k
            for k in fam[0]
            if k not in ("scenario", "factor", "n", "failed") and not k.endswith("_se")
        ]
        lines += [
            f"## {family}",
            "",
            "| scenario | factor | n | failed | " + " | ".join(costs) + " |",
            "|---|---|---|---|" + "---|" * len(costs),
        ]
        for r in fam:
            cells = " | ".join(f"{r[c]:.4g} ({r[c + '_se']:.2g})" for c in costs)
            lines.append(
                f"| {r['scenario']} | {r['factor']} | {r['n']} | {r['failed']} | {cells} |"
            )
        lines.append("")
    write_atomic(md_path, "\n".join(lines))
    return json_path, md_path
