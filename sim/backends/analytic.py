"""The analytic backend: the scenario's reduced model through ``osmc.simulate``."""

from __future__ import annotations

from collections.abc import Callable, Iterator

from osmc.rollout import Rollout, collect
from osmc.simulate import chunks
from sim.prepared import Prepared

__all__ = ["run", "run_chunks"]


def _metadata(prepared: Prepared, seed: int) -> dict:
    return {"scenario": prepared.scenario.name, "seed": seed, **prepared.model_metadata}


def _disturbance(prepared: Prepared, seed: int):
    make = prepared.case.make_disturbance
    return None if make is None else make(seed)


def run_chunks(
    prepared: Prepared,
    *,
    duration: float,
    seed: int,
    chunk_periods: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> Iterator[Rollout]:
    """The scenario on its reduced model, in pieces (:func:`osmc.simulate.chunks`)."""
    case = prepared.case
    return chunks(
        case.plant,
        prepared.controller(),
        case.x0,
        duration=duration,
        control_dt=case.control_dt,
        disturbance=_disturbance(prepared, seed),
        method=case.analytic_method,
        metadata=_metadata(prepared, seed),
        progress=progress,
        chunk_periods=chunk_periods,
    )


def run(
    prepared: Prepared,
    *,
    duration: float,
    seed: int,
    progress: Callable[[float], None] | None = None,
) -> Rollout:
    """The scenario on its reduced model, as one rollout."""
    return collect(run_chunks(prepared, duration=duration, seed=seed, progress=progress))
