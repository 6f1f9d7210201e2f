"""The fidelity ladder: one scenario per physical system, run at rising levels of fidelity.

Each rung is a named variant of the system's scenario, ``<scenario>@<rung>`` (e.g.
``"quadrotor/published@limits"``), and adds one thing to the rung before it:

1. ``reduced``: the reduced model (``osmc``) on the analytic backend;
2. ``rigid``: the MuJoCo rigid body with the actuator limits off (a copy of the compiled
   MjModel with ``actuator_ctrllimited = 0``; the XML is never edited);
3. ``limits``: plus the actuator limits, the MJCF's ctrlrange (the model as compiled);
4. ``contact``: plus contact and friction, where the system has any;
5. ``mismatch``: plus model mismatch, every body's mass and inertia x1.15
   (``sim.perturb``), with the controller keeping its nominal design.

The car is the only twin with contacts, and it has no contact-free variant: its wheels
carry it. Its ``rigid`` and ``limits`` rungs therefore run the wheeled car with MuJoCo's
noslip solver (``opt.noslip_iterations``, the closest the model allows to its no-slip
ideal), and its ``contact`` rung is MuJoCo's own soft contact as the MJCF sets it (noslip
off). The rungs that do not apply to a system are skipped with the reason (:func:`rungs`):
no other twin has a geom that can collide, and no scenario drives the wheeled car through
the lane change.

Which scenario climbs the ladder of a system, and how, is the scenario's own declaration
(:class:`sim.scenario.Ladder`): a registered system of one's own joins by declaring one.

For every system :func:`ladder` gives each rung's difference from the rung before and from
the reduced model (max and final state differences, :func:`sim.comparison.compare`) and its
dissertation observables (:meth:`Scenario.figures`), so the table shows which rung
introduces which part of the difference between the reduced model and the twin.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import mujoco
import numpy as np

from osmc.rollout import Rollout, RolloutError
from sim.comparison import compare
from sim.runner import Prepared, prepare, run
from sim.scenario import Scenario
from sim.scenarios import declaring, load
from sim.study import json_ready, ticker

__all__ = [
    "LADDER",
    "MISMATCH",
    "NOSLIP_ITERATIONS",
    "Rung",
    "collidable_geom_pairs",
    "ladder",
    "prepare_rung",
    "run_rung",
    "rungs",
    "systems",
    "table_markdown",
]

LADDER = ("reduced", "rigid", "limits", "contact", "mismatch")
MISMATCH = {"mass": 1.15}
NOSLIP_ITERATIONS = 20


@dataclass(frozen=True)
class Rung:
    """One rung: ``name`` is ``<scenario>@<rung>``; ``backend`` one of sim.runner.BACKENDS;
    ``prepare_options`` go to :func:`sim.runner.prepare` (``perturb``, ``timestep``,
    ``integrator``, ``params``); ``model_edit``, when given, edits a copy of the prepared
    (compiled, possibly perturbed) MjModel in place before the run."""

    name: str
    backend: str
    prepare_options: Mapping[str, Any] = field(default_factory=dict)
    model_edit: Callable[[mujoco.MjModel], None] | None = None
    description: str = ""

    @property
    def scenario(self) -> str:
        return self.name.rsplit("@", 1)[0]

    @property
    def rung(self) -> str:
        return self.name.rsplit("@", 1)[1]


def limits_off(model: mujoco.MjModel) -> None:
    """Turn every actuator's ctrlrange off (``actuator_ctrllimited = 0``)."""
    model.actuator_ctrllimited[:] = 0


def noslip(model: mujoco.MjModel) -> None:
    """MuJoCo's noslip solver on (:data:`NOSLIP_ITERATIONS` iterations)."""
    model.opt.noslip_iterations = NOSLIP_ITERATIONS


def noslip_limits_off(model: mujoco.MjModel) -> None:
    """:func:`noslip` and :func:`limits_off`."""
    noslip(model)
    limits_off(model)


def _rungs(sc: Scenario) -> tuple[list[Rung], dict[str, str]]:
    spec = sc.ladder
    wheels = spec.noslip
    n = f"{sc.name}@"
    rungs = [
        Rung(n + "reduced", "analytic", {}, None, "reduced model, analytic backend"),
        Rung(
            n + "rigid",
            "mujoco",
            {},
            noslip_limits_off if wheels else limits_off,
            "MuJoCo wheeled car, noslip solver, ctrlrange off"
            if wheels
            else "MuJoCo rigid body, ctrlrange off",
        ),
        Rung(
            n + "limits",
            "mujoco",
            {},
            noslip if wheels else None,
            "+ the MJCF's ctrlrange" + (" (noslip solver)" if wheels else ""),
        ),
    ]
    skipped: dict[str, str] = {}
    if spec.contact is None:
        rungs.append(
            Rung(n + "contact", "mujoco", {}, None, "+ MuJoCo's own soft contact (noslip off)")
        )
    else:
        skipped[n + "contact"] = spec.contact
    rungs.append(
        Rung(
            n + "mismatch",
            "mujoco",
            {"perturb": dict(MISMATCH)},
            None,
            "+ mass and inertia x1.15, nominal design",
        )
    )
    return rungs, skipped


def systems() -> dict[str, str]:
    """The physical systems and the scenario each ladder climbs: every registered scenario
    that declares a :class:`~sim.scenario.Ladder`, by its system (one each)."""
    return {system: sc.name for system, sc in declaring("ladder").items()}


def rungs() -> tuple[dict[str, Rung], dict[str, str]]:
    """Every rung by name, and the rungs that do not apply with the reason."""
    found: dict[str, Rung] = {}
    skipped: dict[str, str] = {}
    for name in systems().values():
        r, s = _rungs(load(name))
        found.update({x.name: x for x in r})
        skipped.update(s)
    return found, skipped


def _lookup(name: str) -> Rung:
    found, skipped = rungs()
    if name in found:
        return found[name]
    valid = ", ".join(found)
    if name in skipped:
        raise KeyError(f"rung {name!r} does not apply: {skipped[name]}; valid rungs: {valid}")
    raise KeyError(f"unknown rung {name!r}; valid rungs: {valid}")


def prepare_rung(rung: str | Rung) -> Prepared:
    """The rung's scenario prepared with its options, its model edit applied to a copy."""
    rung = _lookup(rung) if isinstance(rung, str) else rung
    p = prepare(rung.scenario, **rung.prepare_options)
    if rung.model_edit is not None:
        model = copy.deepcopy(p.model)
        rung.model_edit(model)
        p = replace(p, model=model)
    return p


def run_rung(name: str, duration: float | None = None, *, seed: int | None = None) -> Rollout:
    """Run the rung called ``name`` (a key of :func:`rungs`; a KeyError lists them) for
    ``duration`` s (default: the scenario's). Raises RolloutError (with the partial rollout)
    when the run stops early."""
    rung = _lookup(name)
    return run(prepare_rung(rung), rung.backend, duration=duration, seed=seed)


def collidable_geom_pairs(model: mujoco.MjModel) -> int:
    """The number of geom pairs of different bodies that can collide (contype/conaffinity
    compatible), plus the explicit ``<pair>`` entries."""
    ct, ca, body = model.geom_contype, model.geom_conaffinity, model.geom_bodyid
    n = 0
    for i in range(model.ngeom):
        for j in range(i + 1, model.ngeom):
            if body[i] != body[j] and ((ct[i] & ca[j]) or (ct[j] & ca[i])):
                n += 1
    return n + int(model.npair)


# -------------------------------------------------------------------------------- ladder
def _difference(a: Rollout, b: Rollout, against: str) -> dict[str, Any]:
    c = compare(a, b, thresholds=math.inf)
    per = {s: {"max": c[s].max_abs, "final": c[s].final} for s in a.state_names}
    worst_max = max(per, key=lambda s: per[s]["max"])
    worst_final = max(per, key=lambda s: per[s]["final"])
    return {
        "against": against,
        "max": per[worst_max]["max"],
        "max_state": worst_max,
        "final": per[worst_final]["final"],
        "final_state": worst_final,
        "per_state": per,
        "t_shared": float(a.t[min(len(a.t), len(b.t)) - 1]) if len(a.t) and len(b.t) else 0.0,
    }


def _at_range(rollout: Rollout, nominal: mujoco.MjModel) -> dict[str, float] | None:
    """Per limited actuator of the nominal model: the fraction of physics steps whose
    applied ctrl is at or beyond the MJCF's ctrlrange (MuJoCo rollouts only)."""
    ctrl = rollout.channels.get("ctrl_applied")
    if ctrl is None or not len(ctrl):
        return None
    out = {}
    for i in np.nonzero(nominal.actuator_ctrllimited)[0]:
        lo, hi = nominal.actuator_ctrlrange[i]
        tol = 1e-12 * (hi - lo)
        c = ctrl[:, i]
        out[mujoco.mj_id2name(nominal, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or str(i)] = float(
            np.mean((c >= hi - tol) | (c <= lo + tol))
        )
    return out


def _system_ladder(
    scenario: str, quick: bool, tick: Callable[[], None] = lambda: None
) -> dict[str, Any]:
    found, skipped = rungs()
    p0 = prepare(scenario)
    duration = p0.scenario.short_duration if quick else p0.case.duration
    rows: list[dict[str, Any]] = []
    reduced: Rollout | None = None
    previous: tuple[str, Rollout] | None = None
    for label in LADDER:
        name = f"{scenario}@{label}"
        if name in skipped:
            row = {"rung": label, "name": name, "skipped": skipped[name]}
            if label == "contact":
                row["collidable_geom_pairs"] = collidable_geom_pairs(p0.nominal)
            rows.append(row)
            tick()
            continue
        rung = found[name]
        t = time.process_time()
        status, message = "completed", ""
        try:
            rollout = run_rung(name, duration)
        except RolloutError as err:
            rollout, status, message = err.rollout, str(err.rollout.status), str(err)
        row = {
            "rung": label,
            "name": name,
            "backend": rung.backend,
            "description": rung.description,
            "status": status,
            "message": message,
            "t_end": float(rollout.t[-1]),
            "cpu_s": time.process_time() - t,
            "vs_previous": None
            if previous is None
            else _difference(rollout, previous[1], previous[0]),
            "vs_reduced": None
            if reduced is None
            else _difference(rollout, reduced, rows[0]["name"]),
            "ctrl_at_range": _at_range(rollout, p0.nominal),
            "observables": p0.scenario.figures(rollout),
        }
        rows.append(row)
        tick()
        if reduced is None:
            reduced = rollout
        previous = (name, rollout)
    return {
        "system": scenario.split("/", 1)[0],
        "scenario": scenario,
        "duration": duration,
        "rungs": rows,
    }


def ladder(
    system: str | None = None,
    *,
    quick: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """The ladder of ``system`` (a key of :func:`systems`), or of every system; quick mode
    runs each scenario's short variant. ``progress(done, total)`` is called with the rungs
    done (skipped ones included) of every system's :data:`LADDER`. JSON-ready."""
    climbs = systems()
    if system is not None and system not in climbs:
        raise KeyError(f"unknown system {system!r}; valid systems: {', '.join(climbs)}")
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    names = list(climbs) if system is None else [system]
    tick = ticker(progress, len(names) * len(LADDER))
    results = {s: _system_ladder(climbs[s], quick, tick) for s in names}
    return json_ready(
        {
            "quick": quick,
            "mismatch": dict(MISMATCH),
            "noslip_iterations": NOSLIP_ITERATIONS,
            "systems": results,
            "elapsed_s": time.perf_counter() - t_wall,
            "cpu_s": time.process_time() - t_cpu,
        }
    )


# ------------------------------------------------------------------------------- output
def _g(v: float | None) -> str:
    return "-" if v is None else f"{v:.3g}"


def _diff_cell(d: dict[str, Any] | None, key: str) -> str:
    if d is None:
        return "-"
    return f"{_g(d[key])} ({d[key + '_state']})"


def table_markdown(result: dict[str, Any]) -> str:
    """One table per system: each rung's difference from the rung before and from the
    reduced model (the largest over the states, the state named), the share of steps at
    the ctrlrange, and the scenario's own observables and input peaks."""
    lines: list[str] = []
    for name, s in result["systems"].items():
        own = []
        for row in s["rungs"]:
            for k in row.get("observables") or {}:
                if not k.endswith("_final") and k not in own:
                    own.append(k)
        lines += [
            f"**{name}** ({s['scenario']}, {s['duration']:g} s)",
            "",
            "| rung | adds | status | vs previous: max (state) | final (state) | "
            "vs reduced: max (state) | final (state) | steps at ctrlrange | "
            + " | ".join(own)
            + " |",
            "|---" * (8 + len(own)) + "|",
        ]
        for row in s["rungs"]:
            if "skipped" in row:
                lines.append(
                    f"| {row['rung']} | skipped: {row['skipped']} |" + " |" * (6 + len(own))
                )
                continue
            at = row["ctrl_at_range"]
            at_cell = "-" if at is None else ", ".join(f"{k} {v:.1%}" for k, v in at.items())
            status = row["status"] + (
                "" if row["status"] == "completed" else f" at {row['t_end']:.3g} s"
            )
            obs = row["observables"]
            lines.append(
                f"| {row['rung']} | {row['description']} | {status} | "
                f"{_diff_cell(row['vs_previous'], 'max')} | "
                f"{_diff_cell(row['vs_previous'], 'final')} | "
                f"{_diff_cell(row['vs_reduced'], 'max')} | "
                f"{_diff_cell(row['vs_reduced'], 'final')} | {at_cell} | "
                + " | ".join(_g(obs.get(k)) for k in own)
                + " |"
            )
        lines.append("")
    return "\n".join(lines)
