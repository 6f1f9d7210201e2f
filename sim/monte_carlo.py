"""The report's Monte-Carlo sweeps, as functions returning plain JSON-ready dicts.

- :func:`tables_2_2_and_2_3`: I1 and I2 (eqs 2.56-2.57) of the double integrator's LQR,
  SMC, OSMC and corrected OSMC variant over the 10 noise realisations of Tables 2.2-2.3
  (seeds 0-9, ``ch2.SEEDS``) and over 200 (seeds 0-199: the ten are its first ten), on
  the analytic backend (the reduced model, as the dissertation computed them) and on MuJoCo.
  A case is the scenario ``double-integrator/<controller>`` with the seed of its
  realisation; its rollout is the one ``ch2.cost_study`` simulates (the same plant,
  controller factory, noise and method) and its metrics are
  :func:`osmc.published.ch2_double_integrator.costs`, bit for bit ``ch2.i1``/``ch2.i2`` on a
  completed run, so the analytic 10-realisation means are the published module's.
- :func:`pendulum_costs`: the cost of eq. 3.73 (and x1's settling time into 0.05 rad) of
  the §3.6 HJB, CLF and SDRE designs over 200 realisations (seeds 0-199; seed 0 is the
  figures' realisation), both backends; metrics :func:`osmc.published.ch3_inverted_pendulum.costs`.
- :func:`robustness_map`: for TORA (corrected design) and the quadrotor (published
  controller), the fraction of MuJoCo runs that converge over a grid of initial states x
  matched mass/inertia factors (``mass`` of :mod:`sim.perturb`: every body's mass and
  inertia scaled, the design nominal); the convergence criterion of each system is in its
  :class:`Convergence` (and in the returned dict).

Statistics (:func:`describe`): over the completed cases, the mean, the sample standard
deviation (n - 1), the standard error std/sqrt(n) and a 95 % confidence interval of the
mean, mean +- q std/sqrt(n), with q the Student-t quantile with n - 1 degrees of freedom
for n <= 30 (2.262 for n = 10: the normal 1.960 would understate the interval by 13 %) and
the normal quantile above (n = 200: the t quantile, 1.972, differs by 0.6 %). The dict says
which (``ci_method``). Undefined values (std of one case) are ``None``.

``quick=True`` shrinks every sweep (fewer realisations, a coarser grid; durations and
criteria unchanged, so each quick number estimates the same quantity as the full one) to
seconds. Every function takes ``executor``/``workers``/``chunksize``/``progress`` of
:func:`sim.sweep.run_sweep`. Nothing here plots or writes files.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from osmc.design.quadrotor_cascade import TABLE_5_4
from osmc.published import ch2_double_integrator as ch2
from osmc.published import ch3_inverted_pendulum as ch3
from osmc.published import ch5_quadrotor as ch5q
from osmc.published import ch5_tora as ch5t
from osmc.published.ch2_double_integrator import costs as di_costs
from osmc.published.ch3_inverted_pendulum import costs as pendulum_cost
from osmc.rollout import Rollout
from sim.runner import BACKENDS, prepare
from sim.sweep import CaseResult, CaseSpec, Evaluate, evaluate, run_sweep

__all__ = [
    "FACTORS",
    "MAP_SYSTEMS",
    "STATISTICS",
    "SWEEPS",
    "Convergence",
    "MapSystem",
    "all_sweeps",
    "convergence_metrics",
    "describe",
    "pendulum_costs",
    "robustness_map",
    "tables_2_2_and_2_3",
]

CONFIDENCE = 0.95
STUDENT_T_MAX_N = 30  # Student t up to this n, the normal quantile above
STATISTICS = (
    "over completed cases: mean, sample std (ddof 1), sem = std/sqrt(n), 95 % CI of the "
    f"mean = mean +- q sem, q Student-t (n - 1 dof) for n <= {STUDENT_T_MAX_N}, normal above"
)

TABLE_REALISATIONS = len(ch2.SEEDS)  # 10: Tables 2.2-2.3
REALISATIONS = 200
QUICK_TABLE_REALISATIONS = 2
QUICK_REALISATIONS = 3
QUICK_PENDULUM_REALISATIONS = 2

FACTORS = (0.7, 0.85, 1.0, 1.15, 1.3)
QUICK_FACTORS = (0.7, 1.3)
# The backends of the large (200-realisation) statistics: the reduced model, as the
# dissertation computed them. The MuJoCo twins run the table's 10 realisations (exact twins:
# their numbers equal the reduced model's to rounding, which the report shows); 200 of
# them would double the report's time for numbers known in advance.
LARGE_BACKENDS = ("analytic",)


def _cost_sweep(
    scenarios: Sequence[str], n_for: dict[str, int], metrics, **sweep_options
) -> dict[tuple[str, str], list[CaseResult]]:
    """Every scenario on every backend of ``n_for`` with seeds 0..n_for[backend]-1, scored by
    ``metrics``; the results keyed by (backend, controller or approach), in seed order."""
    cases = [
        CaseSpec(name, b, seed=s) for b, n in n_for.items() for name in scenarios for s in range(n)
    ]
    results = run_sweep(cases, Evaluate(metrics), **sweep_options)
    groups: dict[tuple[str, str], list[CaseResult]] = {}
    for r in results:
        name = r.spec.scenario.split("/", 1)[1].replace("-", "_")
        groups.setdefault((r.spec.backend, name), []).append(r)
    return groups


# ------------------------------------------------------------------ statistics
def describe(values: Sequence[float], *, confidence: float = CONFIDENCE) -> dict[str, Any]:
    """n, mean, std, sem and the confidence interval of the mean (module docstring)."""
    from scipy import stats  # lazily: importing scipy.stats costs about 0.5 s

    values = [float(v) for v in values]
    n = len(values)
    out: dict[str, Any] = {"n": n, "mean": statistics.fmean(values) if n else None}
    if n < 2:
        out.update(std=None, sem=None, ci_low=None, ci_high=None, ci_method=None, q=None)
        return out
    std = statistics.stdev(values)
    sem = std / math.sqrt(n)
    p = 0.5 + 0.5 * confidence
    if n <= STUDENT_T_MAX_N:
        q, method = float(stats.t.ppf(p, n - 1)), f"student-t ({n - 1} dof)"
    else:
        q, method = float(stats.norm.ppf(p)), "normal"
    out.update(
        std=std,
        sem=sem,
        ci_low=out["mean"] - q * sem,
        ci_high=out["mean"] + q * sem,
        ci_method=method,
        q=q,
        confidence=confidence,
    )
    return out


def _failures(results: Sequence[CaseResult]) -> list[dict[str, Any]]:
    return [
        {"seed": r.spec.seed, "status": r.status, "message": r.message} for r in results if not r.ok
    ]


def _scenario_name(prefix: str, name: str) -> str:
    return f"{prefix}/{name.replace('_', '-')}"


def _check_count(name: str, n: int, minimum: int = 1) -> int:
    if isinstance(n, bool) or int(n) != n or n < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {n!r}")
    return int(n)


def _check_backends(backends: Sequence[str]) -> tuple[str, ...]:
    backends = tuple(backends)
    unknown = [b for b in backends if b not in BACKENDS]
    if unknown or not backends:
        raise ValueError(f"backends must be among {', '.join(BACKENDS)}, got {backends!r}")
    return backends


# --------------------------------------------------------- Tables 2.2 and 2.3
def tables_2_2_and_2_3(
    *,
    quick: bool = False,
    realisations: int | None = None,
    table_realisations: int | None = None,
    controllers: Sequence[str] = ch2.CONTROLLERS,
    backends: Sequence[str] = BACKENDS,
    large_backends: Sequence[str] = LARGE_BACKENDS,
    executor=None,
    workers: int | None = None,
    chunksize: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """I1 and I2 per controller and backend: ``table`` over seeds 0..table_realisations-1
    (10: the dissertation's realisations, with the values), ``large`` over seeds
    0..realisations-1 (200) on ``large_backends`` (None on the others). ``quick``: 2 and 3."""
    n_table = table_realisations or (QUICK_TABLE_REALISATIONS if quick else TABLE_REALISATIONS)
    n_large = realisations or (QUICK_REALISATIONS if quick else REALISATIONS)
    n_table = _check_count("table_realisations", n_table)
    n_large = _check_count("realisations", n_large)
    if n_table > n_large:
        raise ValueError(f"table_realisations={n_table} exceeds realisations={n_large}")
    unknown = [c for c in controllers if c not in ch2.CONTROLLERS]
    if unknown:
        raise ValueError(f"controllers must be among {ch2.CONTROLLERS}, got {unknown}")
    backends = _check_backends(backends)
    n_for = {b: n_large if b in large_backends else n_table for b in backends}
    groups = _cost_sweep(
        [_scenario_name("double-integrator", c) for c in controllers],
        n_for,
        di_costs,
        executor=executor,
        workers=workers,
        chunksize=chunksize,
        progress=progress,
    )
    out: dict[str, dict[str, Any]] = {b: {} for b in backends}
    for (b, c), group in groups.items():
        row: dict[str, Any] = {"failed": _failures(group)}
        for metric in ("I1", "I2"):
            done = [r for r in group if r.ok]
            table = [r.metrics[metric] for r in done if r.spec.seed < n_table]
            large = [r.metrics[metric] for r in done] if b in large_backends else None
            row[metric] = {
                "table": {**describe(table), "values": table},
                "large": None if large is None else describe(large),
            }
        out[b][c] = row
    return {
        "sweep": "tables-2.2-2.3",
        "what": "I1 (eq. 2.56) and I2 (eq. 2.57), with the 1/2, per noise realisation of the "
        "§2.5.3 double integrator from x(0) = (3, 0) over 20 s",
        "statistics": STATISTICS,
        "quick": bool(quick),
        "realisations": {"table": n_table, "large": n_large},
        "large_backends": [b for b in backends if b in large_backends],
        "seeds": {"table": [0, n_table - 1], "large": [0, n_large - 1]},
        "controllers": list(controllers),
        "backends": list(backends),
        "results": out,
    }


# ----------------------------------------------------------- pendulum costs
def pendulum_costs(
    *,
    quick: bool = False,
    realisations: int | None = None,
    approaches: Sequence[str] = ch3.APPROACHES,
    backends: Sequence[str] = BACKENDS,
    large_backends: Sequence[str] = LARGE_BACKENDS,
    table_realisations: int | None = None,
    executor=None,
    workers: int | None = None,
    chunksize: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """The cost of eq. 3.73 (``I_3_73``) and x1's settling time into 0.05 rad
    (``x1_settling``, s) of §3.6 per approach and backend over seeds 0..realisations-1
    (200; ``quick``: 2) on ``large_backends``, over the first ``table_realisations`` (10;
    ``quick``: 2) on the others."""
    n = _check_count(
        "realisations",
        realisations or (QUICK_PENDULUM_REALISATIONS if quick else REALISATIONS),
    )
    unknown = [a for a in approaches if a not in ch3.APPROACHES]
    if unknown:
        raise ValueError(f"approaches must be among {ch3.APPROACHES}, got {unknown}")
    backends = _check_backends(backends)
    n_table = min(n, table_realisations or TABLE_REALISATIONS)
    n_for = {b: n if b in large_backends else n_table for b in backends}
    groups = _cost_sweep(
        [f"inverted-pendulum/{a}" for a in approaches],
        n_for,
        pendulum_cost,
        executor=executor,
        workers=workers,
        chunksize=chunksize,
        progress=progress,
    )
    out: dict[str, dict[str, Any]] = {b: {} for b in backends}
    for (b, a), group in groups.items():
        done = [r for r in group if r.ok]
        out[b][a] = {
            "failed": _failures(group),
            **{m: describe([r.metrics[m] for r in done]) for m in ("I_3_73", "x1_settling")},
        }
    return {
        "sweep": "pendulum-costs",
        "what": "cost of eq. 3.73, ∫_0^20 (x1^2 + 10 x2^2 + u^2) dt, and the settling time "
        "of x1 into |x1| <= 0.05 rad, of the §3.6 OSMC from x(0) = (pi/2, 0) under the "
        "torque noise |d| < 0.05 N m",
        "statistics": STATISTICS,
        "quick": bool(quick),
        "realisations": n,
        "realisations_per_backend": n_for,
        "seeds": [0, n - 1],
        "approaches": list(approaches),
        "backends": list(backends),
        "results": out,
    }


# ----------------------------------------------------------- robustness map
@dataclass(frozen=True)
class Convergence:
    """A run converged when it completed and, over its last ``window`` seconds, every
    state of ``states`` stayed within ``tolerance`` (its unit) of its ``target``.

    ``error`` is the largest |x_i - target_i| / tolerance_i over that window: converged
    means completed and error <= 1.
    """

    states: tuple[str, ...]
    target: tuple[float, ...]
    tolerance: tuple[float, ...]
    window: float = 1.0
    description: str = ""

    def __post_init__(self) -> None:
        if not len(self.states) == len(self.target) == len(self.tolerance):
            raise ValueError("states, target and tolerance must have the same length")
        if not all(t > 0.0 for t in self.tolerance) or not self.window > 0.0:
            raise ValueError("tolerances and the window must be > 0")

    def error(self, rollout: Rollout) -> float:
        t_end = float(rollout.t[-1])
        mask = rollout.t >= t_end - self.window - 1e-12
        cols = [rollout.state_names.index(s) for s in self.states]
        dev = np.abs(rollout.x[np.ix_(mask, cols)] - np.asarray(self.target))
        err = float(np.max(dev / np.asarray(self.tolerance)))
        return err if math.isfinite(err) else math.inf

    def to_dict(self) -> dict[str, Any]:
        return {
            "states": list(self.states),
            "target": list(self.target),
            "tolerance": list(self.tolerance),
            "window_s": self.window,
            "description": self.description,
        }


def convergence_metrics(rollout: Rollout, convergence: Convergence) -> dict[str, float]:
    """``error`` (see :class:`Convergence`) and ``t_end``, the time the run reached."""
    return {"error": convergence.error(rollout), "t_end": float(rollout.t[-1])}


@dataclass(frozen=True)
class MapSystem:
    """One system of the map: a scenario, its initial states, its duration, the criterion.

    An initial state replaces the Case's x0 only: the controller keeps the scenario's
    design (the quadrotor's, whose thrust feedforward and yaw reaching bound are computed
    from Table 5.3's x(0), included), as the mismatch keeps the nominal design."""

    scenario: str
    initial_states: tuple[tuple[float, ...], ...]
    duration: float
    convergence: Convergence
    quick_initial_states: tuple[tuple[float, ...], ...]
    why: str = ""


_TORA_STATES = ("z1", "z2", "theta1", "theta2")
_TORA = MapSystem(
    scenario="tora/corrected",
    initial_states=tuple((z1, 0.0, th, 0.0) for z1 in (0.5, 1.0, 1.5) for th in (0.0, math.pi)),
    duration=40.0,
    convergence=Convergence(
        states=_TORA_STATES,
        target=(0.0, 0.0, 0.0, 0.0),
        tolerance=(0.1, 0.1, 0.1, 0.1),
        description="|z1| <= 0.1 m, |z2| <= 0.1 m/s, |theta1| <= 0.1 rad, "
        "|theta2| <= 0.1 rad/s over the last 1 s of 40 s",
    ),
    quick_initial_states=(ch5t.TABLE_5_1_X0,),
    why="the corrected design (the published surface has unstable true sliding dynamics and "
    "converges from none of these states); z1(0) in {0.5, 1, 1.5} m, theta1(0) in {0, pi} "
    "(Table 5.1: (1, 0, pi, 0)); 40 s, four times the figures' span, because the slowest "
    "sliding poles -0.15 +- 1j decay as exp(-0.15 t)",
)
_QUAD_TILT = (0.0, 0.25, 0.5)  # rad, theta(0) = psi(0)
_QUAD = MapSystem(
    scenario="quadrotor/published",
    initial_states=tuple(
        (2.0, 1.0, 0.0, a, a, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) for a in _QUAD_TILT
    ),
    duration=ch5q.DURATION,
    convergence=Convergence(
        states=("x", "y", "z", "theta", "psi", "phi"),
        target=(0.0, 0.0, TABLE_5_4.z_d, 0.0, 0.0, TABLE_5_4.phi_d),
        tolerance=(0.1, 0.1, 0.1, 0.05, 0.05, 0.05),
        description=f"|x|, |y|, |z - {TABLE_5_4.z_d:g}| <= 0.1 m and |theta|, |psi|, "
        f"|phi - {TABLE_5_4.phi_d:.4g}| <= 0.05 rad over the last 1 s of "
        f"{ch5q.DURATION:g} s",
    ),
    quick_initial_states=(ch5q.X0,),
    why="the published controller from Table 5.3's position (2, 1, 0) m with the initial "
    "tilt theta(0) = psi(0) in {0, 0.25, 0.5} rad (Table 5.3: 0); the 50 s of Figs 5.6-5.9",
)
MAP_SYSTEMS = (_TORA, _QUAD)


def robustness_map(
    *,
    quick: bool = False,
    systems: Sequence[MapSystem] = MAP_SYSTEMS,
    factors: Sequence[float] | None = None,
    executor=None,
    workers: int | None = None,
    chunksize: int | None = 1,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Per system: ``converged[i][j]`` (initial state i, factor j), the convergence
    ``error``, the status, and the fractions overall, per factor and per initial state, on
    MuJoCo. ``quick``: factors 0.7 and 1.3 and the published initial state only.

    One case per task (``chunksize=1``): the cases are few and long (2-7 s), and the
    quadrotor's go first so that the long ones do not end the sweep on one worker.
    """
    factors = tuple(float(f) for f in (factors or (QUICK_FACTORS if quick else FACTORS)))
    grids = [(sys, sys.quick_initial_states if quick else sys.initial_states) for sys in systems]
    cases, fns = [], []
    for sys, states in grids:
        for x0 in states:
            for f in factors:
                cases.append(
                    CaseSpec(
                        sys.scenario,
                        "mujoco",
                        seed=0,
                        perturbation={} if f == 1.0 else {"mass": f},
                        x0=x0,
                        duration=sys.duration,
                    )
                )
                fns.append(sys.convergence)
    # Longest first (by simulated time x state size as a proxy); results go back in order.
    order = sorted(
        range(len(cases)),
        key=lambda i: -cases[i].duration * len(cases[i].x0),
    )
    results_sorted = run_sweep(
        [(cases[i], fns[i]) for i in order],
        _map_case,
        executor=executor,
        workers=workers,
        chunksize=chunksize,
        progress=progress,
    )
    results: list[CaseResult] = [None] * len(cases)  # type: ignore[list-item]
    for i, r in zip(order, results_sorted, strict=True):
        results[i] = r
    out: dict[str, Any] = {}
    k = 0
    for sys, states in grids:
        conv, err, status = [], [], []
        for _ in states:
            row = results[k : k + len(factors)]
            k += len(factors)
            conv.append([bool(r.ok and r.metrics.get("error", math.inf) <= 1.0) for r in row])
            err.append([_json_float(r.metrics.get("error")) for r in row])
            status.append([r.status for r in row])
        flat = [c for row in conv for c in row]
        out[sys.scenario] = {
            "initial_states": [list(x) for x in states],
            "state_names": list(_state_names(sys)),
            "factors": list(factors),
            "duration": sys.duration,
            "convergence": sys.convergence.to_dict(),
            "why": sys.why,
            "converged": conv,
            "error": err,
            "status": status,
            "fraction": sum(flat) / len(flat),
            "fraction_by_factor": [
                sum(row[j] for row in conv) / len(conv) for j in range(len(factors))
            ],
            "fraction_by_initial_state": [sum(row) / len(row) for row in conv],
        }
    return {
        "sweep": "robustness-map",
        "what": "fraction of MuJoCo runs that converge, over initial states x matched "
        "mass/inertia factors (every body's mass and inertia scaled; the design nominal)",
        "backend": "mujoco",
        "perturbation": "mass",
        "quick": bool(quick),
        "factors": list(factors),
        "systems": out,
    }


def _map_case(item: tuple[CaseSpec, Convergence]) -> CaseResult:
    spec, conv = item
    return evaluate(spec, partial(convergence_metrics, convergence=conv))


def _state_names(sys: MapSystem) -> tuple[str, ...]:
    return tuple(prepare(sys.scenario).case.plant.state_names)


def _json_float(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


# -------------------------------------------------------------------- all
SWEEPS = {
    "tables-2.2-2.3": tables_2_2_and_2_3,
    "pendulum-costs": pendulum_costs,
    "robustness-map": robustness_map,
}
"""The sweeps of :func:`all_sweeps`, by their ``sweep`` names, in the order they run."""


def all_sweeps(
    *,
    quick: bool = False,
    executor=None,
    workers: int | None = None,
    progress: Callable[[str], Callable[[int, int], None] | None] | None = None,
) -> dict[str, dict[str, Any]]:
    """The sweeps of :data:`SWEEPS`, keyed by their ``sweep`` names. ``progress(name)``,
    called as each sweep begins, gives that sweep's ``progress(done, total)`` hook (cases,
    :func:`sim.sweep.run_sweep`), or None."""
    out = {}
    for name, fn in SWEEPS.items():
        hook = None if progress is None else progress(name)
        d = fn(quick=quick, executor=executor, workers=workers, progress=hook)
        out[d["sweep"]] = d
    return out
