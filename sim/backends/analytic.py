"""The analytic backend: the scenario's reduced model through ``osmc.simulate``."""

from __future__ import annotations

from collections.abc import Callable

from osmc.rollout import Rollout
from osmc.simulate import simulate
from sim.runner import Prepared

__all__ = ["run"]


def run(
    prepared: Prepared,
    *,
    duration: float,
    seed: int,
    progress: Callable[[float], None] | None = None,
) -> Rollout:
    case = prepared.case
    return simulate(
        case.plant,
        case.make_controller(),
        case.x0,
        duration=duration,
        control_dt=case.control_dt,
        disturbance=None if case.make_disturbance is None else case.make_disturbance(seed),
        method=case.analytic_method,
        metadata={"scenario": prepared.scenario.name, "seed": seed, **prepared.model_metadata},
        progress=progress,
    )
