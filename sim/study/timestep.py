"""Timestep and integrator study: MuJoCo's Euler, implicitfast and RK4 on every twin.

For each physical system one representative scenario is run closed loop on its MuJoCo twin
with each integrator at 3-4 physics timesteps, over a fixed horizon, and compared with a
reference rollout of the same scenario:

- exact twins (double integrator, pendulum, TORA): the analytic backend on the reduced
  model, the zero-order-hold solution (``exact``) for a linear plant and DOP853
  (``scipy``, rtol 1e-12, atol 1e-13) otherwise;
- the other twins (quadrotor, car, lane change): MuJoCo itself, RK4 at half the smallest
  timestep studied (:func:`reference_timestep`).

Every control period is 1 ms and the control stays the scenario's (held over the period),
so a timestep must divide 1 ms: 1, 0.5, 0.25, 0.125 ms (the car: 0.5, 0.25, 0.125 ms,
because its contacts' time constant solref = 1 ms is raised to 2 h by MuJoCo above h = 0.5
ms, which changes the physics rather than its integration).

Two errors are measured, each as the max and the final state difference over the horizon
(per state, in the state's unit; the summary is the largest over the states):

- ``closed_loop``: the twin's own closed loop against the reference's. The control samples
  are the law evaluated on each side's state, so they differ by the state error; for a law
  that is smooth in the state this error converges at the integrator's order, but a
  discontinuous law (sign(s), a dead zone) can flip a sample and break smooth convergence.
- ``replay``: the reference's control and disturbance samples replayed open loop into the
  twin (the same control samples on both sides), which isolates the integration error.

The measured order of convergence is the least-squares slope of log(error) against
log(timestep) over the points above :data:`ERROR_FLOOR` (rounding and the reference's own
accuracy), with the order of each halving beside it. The cost is the CPU time
(``time.process_time``) of a closed-loop run per simulated second, the median of a few runs;
``physics_cost`` is the same for a bare ``mj_step`` loop on the same model.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from osmc.controllers.base import Controller
from osmc.disturbances import Disturbance
from osmc.rollout import Rollout, RolloutError
from osmc.simulate import simulate
from osmc.systems.base import LinearPlant
from sim.comparison import compare
from sim.files import replacing
from sim.runner import Prepared, prepare, run
from sim.scenario import TimestepStudy
from sim.scenarios import declaring
from sim.study import json_ready, ticker

__all__ = [
    "ERROR_FLOOR",
    "INTEGRATORS",
    "StudySystem",
    "convergence_order",
    "plot_timestep_study",
    "reference_rollout",
    "reference_timestep",
    "study_size",
    "study_system",
    "systems",
    "table_markdown",
    "timestep_study",
]

INTEGRATORS = ("Euler", "implicitfast", "RK4")
# Below this (in the states' units) an error is rounding, not the integrator's: such a
# point is left out of the order fit. The level is measured on these runs: RK4 integrates
# the double integrator's held motion exactly and its error stays at 0.9-3.9e-14 at every
# timestep; where the RK4 error of the pendulum, TORA and the quadrotor stops falling it
# sits at 3e-14 to 1.5e-13. The DOP853 reference (rtol 1e-12, atol 1e-13) is at least that
# accurate: the pendulum's RK4 error falls 16-fold per halving down to 1e-13.
ERROR_FLOOR = 2e-13
_REF_RTOL, _REF_ATOL = 1e-12, 1e-13
_BARE_STEPS = 2000


# Euler and implicitfast coincide on the models without velocity-dependent actuator forces:
# the larger marker keeps both visible.
_MARKER_SIZE = {"Euler": 6.5, "implicitfast": 4.0, "RK4": 4.0}


def _integrator_styles() -> dict[str, dict[str, Any]]:
    """Colour per integrator (the report's series colours, :mod:`sim.report.style`, where
    it is importable) and the MuJoCo backend's line style: every run here is MuJoCo's."""
    colors = ("#0072B2", "#009E73", "#CC79A7")
    linestyle = "--"
    try:
        from sim.report import style
    except ImportError:  # pragma: no cover - the report package is optional here
        pass
    else:
        colors = tuple(style.series_color(i) for i in range(len(INTEGRATORS)))
        linestyle = style.BACKENDS["mujoco"]["linestyle"]
    return {
        name: {"color": c, "linestyle": linestyle}
        for name, c in zip(INTEGRATORS, colors, strict=True)
    }


@dataclass(frozen=True)
class StudySystem:
    """One system of the study: its representative scenario and that scenario's
    :class:`~sim.scenario.TimestepStudy` (horizons, timesteps, note)."""

    system: str
    scenario: str
    spec: TimestepStudy

    @property
    def horizon(self) -> float:
        return self.spec.horizon

    @property
    def quick_horizon(self) -> float:
        return self.spec.quick_horizon

    @property
    def timesteps(self) -> tuple[float, ...]:
        return self.spec.timesteps

    @property
    def quick_timesteps(self) -> tuple[float, ...]:
        return self.spec.quick_timesteps

    @property
    def note(self) -> str:
        return self.spec.note


def systems() -> dict[str, StudySystem]:
    """Every registered scenario that declares a :class:`~sim.scenario.TimestepStudy`, by
    its system (one each)."""
    return {
        system: StudySystem(system, sc.name, sc.timestep)
        for system, sc in declaring("timestep").items()
    }


def reference_timestep(spec: StudySystem) -> float:
    """The MuJoCo reference's RK4 timestep for a non-exact twin: half the smallest studied."""
    return min(spec.timesteps) / 2.0


class _ReplayControl(Controller):
    """Returns recorded control samples by control instant (open loop, no diagnostics)."""

    def __init__(self, samples: Sequence[Sequence[float]], input_names, dt: float, t0=0.0):
        self.samples = [tuple(float(v) for v in row) for row in samples]
        self.input_names = tuple(input_names)
        self.diagnostic_names = ()
        self._dt, self._t0 = float(dt), float(t0)

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        pass

    def __call__(self, t: float, x: Sequence[float]):
        return self.samples[round((t - self._t0) / self._dt)], ()


class _ReplayDisturbance(Disturbance):
    def __init__(self, samples: Sequence[Sequence[float]], dt: float, t0: float = 0.0):
        self.samples = [tuple(float(v) for v in row) for row in samples]
        self.n_channels = len(self.samples[0]) if self.samples else 0
        self.sample_time = None
        self._dt, self._t0 = float(dt), float(t0)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[float, ...]:
        return self.samples[round((t - self._t0) / self._dt)]


def _control_samples(rollout: Rollout, control_dt: float, n: int) -> tuple[np.ndarray, ...]:
    """The rollout's u and d at the control instants k control_dt, k < n."""
    tc = rollout.t_control
    idx = np.searchsorted(tc, rollout.t[0] + control_dt * np.arange(n) - 1e-9)
    return rollout.u[idx], rollout.d[idx]


def _replayed(prepared: Prepared, reference: Rollout, horizon: float) -> Prepared:
    case = prepared.case
    n = round(horizon / case.control_dt)
    u, d = _control_samples(reference, case.control_dt, n)
    names = case.plant.input_names
    return replace(
        prepared,
        case=replace(
            case,
            make_controller=lambda: _ReplayControl(u, names, case.control_dt),
            make_disturbance=lambda seed: _ReplayDisturbance(d, case.control_dt),
        ),
    )


def reference_rollout(spec: StudySystem, horizon: float) -> tuple[Rollout, dict[str, Any]]:
    """The study's reference for ``spec`` over ``horizon`` s, and its description."""
    p = prepare(spec.scenario)
    if p.scenario.exact_twin:
        case = p.case
        method = "exact" if isinstance(case.plant, LinearPlant) else "scipy"
        noise = (
            None
            if case.make_disturbance is None
            else case.make_disturbance(p.scenario.default_seed)
        )
        ref = simulate(
            case.plant,
            case.make_controller(),
            case.x0,
            duration=horizon,
            control_dt=case.control_dt,
            disturbance=noise,
            method=method,
            rtol=_REF_RTOL,
            atol=_REF_ATOL,
        )
        what = (
            "analytic backend, zero-order-hold solution (exact)"
            if method == "exact"
            else f"analytic backend, DOP853 rtol {_REF_RTOL:g} atol {_REF_ATOL:g}"
        )
        return ref, {"kind": "analytic", "method": method, "description": what}
    h = reference_timestep(spec)
    ref = run(prepare(spec.scenario, timestep=h, integrator="RK4"), "mujoco", duration=horizon)
    return ref, {
        "kind": "mujoco",
        "method": "RK4",
        "timestep": h,
        "description": f"MuJoCo RK4 at h = {h * 1e3:g} ms (half the smallest studied)",
    }


def _errors(rollout: Rollout, reference: Rollout) -> dict[str, Any]:
    c = compare(rollout, reference, thresholds=math.inf)
    per_max = {s: c[s].max_abs for s in reference.state_names}
    per_final = {s: c[s].final for s in reference.state_names}
    worst = max(per_max, key=per_max.get)
    return {
        "max": per_max[worst],
        "max_state": worst,
        "final": max(per_final.values()),
        "per_state_max": per_max,
        "per_state_final": per_final,
    }


def convergence_order(timesteps: Sequence[float], errors: Sequence[float]) -> dict[str, Any]:
    """The least-squares slope of log(error) on log(timestep) over the points above
    :data:`ERROR_FLOOR` (None with fewer than two), and the order of each halving,
    log(e_i / e_i+1) / log(h_i / h_i+1), over every pair (None where an error is zero or
    not finite; ``at_floor`` flags the points left out of the fit)."""
    h = np.asarray(timesteps, dtype=float)
    e = np.asarray(errors, dtype=float)
    good = np.isfinite(e) & (e > ERROR_FLOOR)
    halvings: list[float | None] = []
    for i in range(len(h) - 1):
        pair = e[i : i + 2]
        if np.all(np.isfinite(pair)) and np.all(pair > 0.0):
            halvings.append(float(np.log(e[i] / e[i + 1]) / np.log(h[i] / h[i + 1])))
        else:
            halvings.append(None)
    if good.sum() >= 2:
        slope = float(np.polyfit(np.log(h[good]), np.log(e[good]), 1)[0])
        note = "" if good.all() else f"{int((~good).sum())} point(s) at the floor left out"
    else:
        slope = None
        note = f"errors at the {ERROR_FLOOR:g} floor: exact to rounding, no order"
    return {
        "order": slope,
        "halvings": halvings,
        "n_points": int(good.sum()),
        "at_floor": [bool(not g) for g in good],
        "note": note,
    }


def _bare_step_cost(prepared: Prepared, n_steps: int, repeats: int) -> float:
    """CPU s per simulated s of a bare mj_step loop of ``n_steps`` from the scenario's
    initial state (ctrl zero), the median of ``repeats`` loops."""
    model = prepared.model
    adapter = prepared.scenario.adapter(model, nominal=prepared.nominal)
    data = mujoco.MjData(model)
    step = mujoco.mj_step
    costs = []
    for _ in range(repeats):
        mujoco.mj_resetData(model, data)
        adapter.set_state(data, list(prepared.case.x0))
        t = time.process_time()
        for _ in range(n_steps):
            step(model, data)
        costs.append((time.process_time() - t) / (n_steps * model.opt.timestep))
    return statistics.median(costs)


def study_system(
    system: str,
    *,
    quick: bool = False,
    repeats: int | None = None,
    integrators: Sequence[str] = INTEGRATORS,
    tick: Callable[[], None] = lambda: None,
) -> dict[str, Any]:
    """The study of one system (a key of :func:`systems`) with ``integrators`` (default all
    three), each timed ``repeats`` times (default 3, quick mode 1); JSON-ready. ``tick()``
    is called once the reference run is made and after each (integrator, timestep) row
    (:func:`study_size` of them in all)."""
    known = systems()
    if system not in known:
        raise KeyError(f"unknown system {system!r}; valid systems: {', '.join(known)}")
    for integrator in integrators:
        if integrator not in INTEGRATORS:
            raise KeyError(f"unknown integrator {integrator!r}; valid: {', '.join(INTEGRATORS)}")
    spec = known[system]
    horizon = spec.quick_horizon if quick else spec.horizon
    timesteps = spec.quick_timesteps if quick else spec.timesteps
    repeats = (1 if quick else 3) if repeats is None else repeats
    ref, ref_desc = reference_rollout(spec, horizon)
    tick()
    runs: dict[str, list[dict[str, Any]]] = {}
    orders: dict[str, dict[str, Any]] = {}
    for integrator in integrators:
        rows = []
        for h in timesteps:
            p = prepare(spec.scenario, timestep=h, integrator=integrator)
            costs, status, message = [], "completed", ""
            rollout = None
            for _ in range(repeats):
                t = time.process_time()
                try:
                    r = run(p, "mujoco", duration=horizon)
                except RolloutError as err:
                    r, status, message = err.rollout, str(err.rollout.status), str(err)
                costs.append((time.process_time() - t) / horizon)
                if rollout is None:
                    rollout = r
            try:
                replay = run(_replayed(p, ref, horizon), "mujoco", duration=horizon)
            except RolloutError as err:
                replay = err.rollout
            rows.append(
                {
                    "timestep": h,
                    "steps_per_control_period": round(p.case.control_dt / h),
                    "status": status,
                    "message": message,
                    "closed_loop": _errors(rollout, ref),
                    "replay": _errors(replay, ref),
                    "cost": statistics.median(costs),
                    "cost_runs": costs,
                    "physics_cost": _bare_step_cost(p, _BARE_STEPS, repeats),
                }
            )
            tick()
        runs[integrator] = rows
        orders[integrator] = {
            kind: {
                metric: convergence_order(
                    [r["timestep"] for r in rows], [r[kind][metric] for r in rows]
                )
                for metric in ("max", "final")
            }
            for kind in ("closed_loop", "replay")
        }
    p0 = prepare(spec.scenario)
    return json_ready(
        {
            "system": system,
            "scenario": spec.scenario,
            "note": spec.note,
            "horizon": horizon,
            "control_dt": p0.case.control_dt,
            "model_timestep": float(p0.nominal.opt.timestep),
            "model_integrator": mujoco.mjtIntegrator(p0.nominal.opt.integrator).name.removeprefix(
                "mjINT_"
            ),
            "exact_twin": bool(p0.scenario.exact_twin),
            "timesteps": list(timesteps),
            "integrators": list(integrators),
            "reference": ref_desc,
            "repeats": repeats,
            "runs": runs,
            "orders": orders,
        }
    )


def study_size(system: str, *, quick: bool = False, n_integrators: int = len(INTEGRATORS)) -> int:
    """The ``tick()`` calls of :func:`study_system`: the reference run and every
    (integrator, timestep) row."""
    spec = systems()[system]
    return 1 + n_integrators * len(spec.quick_timesteps if quick else spec.timesteps)


def timestep_study(
    *, quick: bool = False, progress: Callable[[int, int], None] | None = None
) -> dict[str, Any]:
    """The study of every system of :func:`systems` (JSON-ready): quick mode shortens the
    horizons, drops the smallest timestep and times each run once. ``progress(done,
    total)`` counts the runs of :func:`study_size` over every system."""
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    names = list(systems())
    tick = ticker(progress, sum(study_size(name, quick=quick) for name in names))
    results = {name: study_system(name, quick=quick, tick=tick) for name in names}
    return json_ready(
        {
            "quick": quick,
            "integrators": list(INTEGRATORS),
            "error_floor": ERROR_FLOOR,
            "systems": results,
            "elapsed_s": time.perf_counter() - t_wall,
            "cpu_s": time.process_time() - t_cpu,
        }
    )


# ------------------------------------------------------------------------------ output
def _fmt(v: float | None, spec: str = ".2e") -> str:
    return "-" if v is None or not math.isfinite(v) else format(v, spec)


def _order(o: dict[str, Any]) -> str:
    fit = "-" if o["order"] is None else f"{o['order']:.2f}"
    halvings = ", ".join(_fmt(v, ".2f") for v in o["halvings"])
    return f"{fit} ({halvings})"


def table_markdown(result: dict[str, Any]) -> str:
    """Markdown: an order summary over the systems, then one table per system."""
    lines = [
        "Order of convergence: the least-squares fit over the points above the "
        f"{result['error_floor']:g} floor (in brackets: each halving's order).",
        "",
        "| system | integrator | closed loop, max error | closed loop, final | "
        "replay, max error | replay, final | CPU s per s, largest / smallest h |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, s in result["systems"].items():
        for integ in s["integrators"]:
            o, rows = s["orders"][integ], s["runs"][integ]
            lines.append(
                f"| {name} | {integ} | {_order(o['closed_loop']['max'])} | "
                f"{_order(o['closed_loop']['final'])} | {_order(o['replay']['max'])} | "
                f"{_order(o['replay']['final'])} | "
                f"{_fmt(rows[0]['cost'], '.3f')} / {_fmt(rows[-1]['cost'], '.3f')} |"
            )
    for name, s in result["systems"].items():
        lines += [
            "",
            f"**{name}** ({s['scenario']}, {s['horizon']:g} s; model default "
            f"{s['model_integrator']} at {s['model_timestep'] * 1e3:g} ms; reference: "
            f"{s['reference']['description']}). {s['note']}.",
            "",
            "| integrator | h (ms) | closed loop: max error (state) | final | "
            "replay: max | final | CPU s per s | mj_step CPU s per s |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for integ in s["integrators"]:
            for r in s["runs"][integ]:
                cl, rp = r["closed_loop"], r["replay"]
                flag = "" if r["status"] == "completed" else f" ({r['status']})"
                lines.append(
                    f"| {integ}{flag} | {r['timestep'] * 1e3:g} | {_fmt(cl['max'])} "
                    f"({cl['max_state']}) | {_fmt(cl['final'])} | {_fmt(rp['max'])} | "
                    f"{_fmt(rp['final'])} | {_fmt(r['cost'], '.4f')} | "
                    f"{_fmt(r['physics_cost'], '.4f')} |"
                )
    return "\n".join(lines) + "\n"


def _floored(error: float | None, floor: float) -> float:
    """An error for a log axis: NaN when missing, at least a tenth of the floor."""
    return math.nan if error is None else max(error, floor / 10.0)


def plot_timestep_study(result: dict[str, Any], out_dir: str | Path) -> list[Path]:
    """Two PNGs in ``out_dir``, one panel per system: ``timestep_error.png``, the max state
    error against the timestep (log-log, one colour per integrator; circles: closed loop,
    crosses: replay of the reference's control samples; dotted: the order-fit floor), and
    ``timestep_cost.png``, the closed-loop run's CPU time per simulated second against its
    max error (each point labelled with h in ms). Returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    styles = _integrator_styles()
    systems = result["systems"]
    n = len(systems)
    cols = min(3, n)
    rows_n = -(-n // cols)
    floor = result["error_floor"]
    paths = []

    def panels() -> tuple[Figure, list]:
        fig = Figure(figsize=(4.3 * cols, 3.4 * rows_n), dpi=100, layout="constrained")
        axes = fig.subplots(rows_n, cols, squeeze=False).flat
        axes = list(axes)
        for ax in axes[n:]:
            ax.set_visible(False)
        return fig, axes

    fig, axes = panels()
    for ax, (name, s) in zip(axes, systems.items(), strict=False):
        for integ in s["integrators"]:
            rows = s["runs"][integ]
            h = np.array([r["timestep"] for r in rows]) * 1e3
            for kind, marker in (("closed_loop", "o"), ("replay", "x")):
                e = np.array([_floored(r[kind]["max"], floor) for r in rows])
                o = s["orders"][integ][kind]["max"]["order"]
                what = "closed loop" if kind == "closed_loop" else "replay"
                order = f"p = {o:.2f}" if o is not None else "at floor"
                ax.loglog(
                    h,
                    e,
                    marker=marker,
                    ms=_MARKER_SIZE[integ],
                    lw=1.0,
                    label=f"{integ}, {what} ({order})",
                    **styles[integ],
                )
        ticks = sorted({r["timestep"] * 1e3 for i in s["integrators"] for r in s["runs"][i]})
        ax.set_xticks(ticks, [f"{v:g}" for v in ticks])
        ax.minorticks_off()
        ax.axhline(floor, color="0.5", lw=0.8, ls=":")
        ax.set_title(f"{name}: {s['scenario']}, {s['horizon']:g} s", fontsize=8.5)
        ax.set_xlabel("timestep h (ms)")
        ax.set_ylabel("max state error (the state's unit)")
        ax.legend(fontsize=6)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("MuJoCo's error against the reference vs the timestep (dotted: the fit's floor)")
    path = out / "timestep_error.png"
    with replacing(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    paths.append(path)

    fig, axes = panels()
    for ax, (name, s) in zip(axes, systems.items(), strict=False):
        for integ in s["integrators"]:
            rows = s["runs"][integ]
            e = [_floored(r["closed_loop"]["max"], floor) for r in rows]
            c = [r["cost"] for r in rows]
            ax.loglog(
                e, c, marker="o", ms=_MARKER_SIZE[integ], lw=1.0, label=integ, **styles[integ]
            )
            for r, ei, ci in zip(rows, e, c, strict=True):
                ax.annotate(f"{r['timestep'] * 1e3:g}", (ei, ci), fontsize=6)
        ax.set_title(f"{name} (labels: h in ms)", fontsize=8.5)
        ax.set_xlabel("max state error, closed loop (the state's unit)")
        ax.set_ylabel("cost (CPU s per simulated s)")
        ax.legend(fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Cost of the closed-loop MuJoCo run vs its error")
    path = out / "timestep_cost.png"
    with replacing(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    paths.append(path)
    return paths
