"""The analytic backend: the scenario's reduced model through ``osmc.simulate``, and many
seeds or initial states of one scenario at once through ``osmc.ensemble``."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence

import numpy as np

from osmc.ensemble import simulate_ensemble
from osmc.rollout import Rollout, collect
from osmc.simulate import chunks
from sim.prepared import Prepared

__all__ = ["ensemble_size", "run", "run_chunks", "run_ensemble"]

ENSEMBLE_BYTES = 384 * 2**20
"""Memory an ensemble records into at most (its arrays of every sample, signal and case).
The rollouts made from them are copies, so a process peaks at about 2.4 times this (0.94 GB
for 559 pendulum cases of 10 s): 384 MiB holds a 1000-case 10 s pendulum sweep's half on
each of 2 workers in one ensemble (a period's fixed cost, ~0.2 ms, then paid once)."""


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
        case.make_controller(),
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


def ensemble_size(prepared: Prepared, duration: float) -> int:
    """The most cases of ``prepared`` one ensemble may hold within ``ENSEMBLE_BYTES``."""
    case = prepared.case
    plant, n_g = case.plant, len(case.make_controller().diagnostic_names)
    signals = plant.n_states + plant.n_inputs + plant.n_disturbances + n_g
    samples = round(duration / case.control_dt) + 1
    return max(1, ENSEMBLE_BYTES // (8 * signals * samples))


def run_ensemble(
    prepared: Prepared,
    *,
    duration: float,
    seeds: Sequence[int],
    x0s: Sequence[Sequence[float] | None] | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[Rollout]:
    """The rollouts of ``run(prepared, seed=s, duration=duration)`` for every seed (and
    initial state, ``None`` for the scenario's), simulated together
    (:func:`osmc.ensemble.simulate_ensemble`: the same rollouts bit for bit on any CPU, its
    array forms using IEEE arithmetic and libm's functions, :mod:`osmc.libm`). A case that
    stops early has its status and message instead of raising. Raises NotVectorisable when
    the scenario's law or plant has no array form."""
    case = prepared.case
    x0s = [None] * len(seeds) if x0s is None else list(x0s)
    if len(x0s) != len(seeds):
        raise ValueError(f"x0s must have one entry per seed ({len(seeds)}), got {len(x0s)}")
    n = len(case.x0)
    for x0 in x0s:
        if x0 is not None and len(x0) != n:
            raise ValueError(f"x0 of {prepared.scenario.name} has {n} states, got {len(x0)}")
    starts = np.array([case.x0 if x0 is None else x0 for x0 in x0s], dtype=float)
    return simulate_ensemble(
        case.plant,
        case.make_controller(),
        starts,
        duration=duration,
        control_dt=case.control_dt,
        disturbances=[_disturbance(prepared, s) for s in seeds],
        method=case.analytic_method,
        metadata=[_metadata(prepared, s) for s in seeds],
        progress=progress,
    )
