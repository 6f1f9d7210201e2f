"""One way to run anything: scenario -> backend -> rollout.

``run(scenario, backend)`` returns the same :class:`~osmc.rollout.Rollout` type for every
backend; backends are modules selected by a string key with the same ``run(prepared, *,
duration, seed)`` function, and this module never switches on their type.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import mujoco

from osmc.rollout import Rollout
from sim.models import load_model
from sim.perturb import perturb_model
from sim.scenario import Case, Scenario

__all__ = ["BACKENDS", "Prepared", "prepare", "run", "validate"]

BACKENDS = ("analytic", "mujoco")


@dataclass(frozen=True)
class Prepared:
    """A scenario made ready: the nominal model (the design's source of parameters), the
    model MuJoCo steps (a perturbed copy, or the nominal one), the Case, and ``params``,
    the scenario's parameter values it was built with (defaults and overrides resolved)."""

    scenario: Scenario
    nominal: mujoco.MjModel
    model: mujoco.MjModel
    case: Case
    model_metadata: Mapping[str, Any] = field(default_factory=dict)
    params: Mapping[str, float] = field(default_factory=dict)


def prepare(
    scenario: str | Scenario,
    *,
    perturb: Mapping[str, float] | None = None,
    timestep: float | None = None,
    integrator: str | None = None,
    params: Mapping[str, float | str] | None = None,
) -> Prepared:
    """Load the scenario's model, read the reduced plant from it, build the Case with the
    scenario's parameters (``params`` overrides some defaults: numbers, or text parsed as a
    float; :class:`sim.scenario.ParameterError` for an unknown name or a bad value); then
    perturb a copy of the model and set its timestep/integrator (``"Euler"``,
    ``"implicitfast"``, ``"implicit"``, ``"RK4"``) when asked."""
    from sim.scenarios import load

    sc = load(scenario) if isinstance(scenario, str) else scenario
    values = sc.resolve(params)  # before any loading: a bad name fails at once
    nominal = load_model(sc.model)
    case = sc.build(sc.adapter.reduced_plant(nominal), values)
    model = perturb_model(nominal, perturb or {})
    if timestep is not None:
        if not timestep > 0.0:
            raise ValueError(f"timestep must be > 0 s, got {timestep!r}")
        model.opt.timestep = timestep
    if integrator is not None:
        names = {m.removeprefix("mjINT_"): v for m, v in mujoco.mjtIntegrator.__members__.items()}
        lookup = {k.lower(): v for k, v in names.items()}
        if integrator.lower() not in lookup:
            raise ValueError(f"unknown integrator {integrator!r}; valid: {', '.join(names)}")
        model.opt.integrator = lookup[integrator.lower()]
    meta = {"model": sc.model, "perturbation": dict(perturb or {}), "parameters": dict(values)}
    return Prepared(
        scenario=sc, nominal=nominal, model=model, case=case, model_metadata=meta, params=values
    )


def run(
    scenario: str | Scenario | Prepared,
    backend: str = "mujoco",
    *,
    seed: int | None = None,
    duration: float | None = None,
    progress: Callable[[float], None] | None = None,
    **prepare_options: Any,
) -> Rollout:
    """Run ``scenario`` on ``backend`` (one of BACKENDS); raises RolloutError (with the
    partial rollout) when the run stops early. ``progress(fraction)`` is called every
    1000 control periods."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
    prepared = scenario if isinstance(scenario, Prepared) else prepare(scenario, **prepare_options)
    module = importlib.import_module(f"sim.backends.{backend}")
    return module.run(
        prepared,
        duration=prepared.case.duration if duration is None else duration,
        seed=prepared.scenario.default_seed if seed is None else seed,
        progress=progress,
    )


def validate(
    scenario: str | Scenario | Prepared,
    *,
    seed: int | None = None,
    duration: float | None = None,
    thresholds: float | Mapping[str, float] = 1e-6,
    **prepare_options: Any,
):
    """Run both backends on one prepared scenario and compare them (MuJoCo as ``a``,
    analytic as ``b``), with the scenario's observables on each side. A backend that stops
    early contributes its partial rollout; the comparison then covers the shared span."""
    from osmc.rollout import RolloutError
    from sim.comparison import compare

    prepared = scenario if isinstance(scenario, Prepared) else prepare(scenario, **prepare_options)
    rollouts = {}
    for backend in ("mujoco", "analytic"):
        try:
            rollouts[backend] = run(prepared, backend, seed=seed, duration=duration)
        except RolloutError as err:
            rollouts[backend] = err.rollout
    comparison = compare(
        rollouts["mujoco"],
        rollouts["analytic"],
        thresholds=thresholds,
        observables=prepared.scenario.figures,
    )
    return comparison, rollouts
