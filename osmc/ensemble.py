"""Lockstep ensembles: many cases of one design simulated together, over arrays.

``simulate_ensemble`` runs N cases that share a plant, a controller design, a control
period and a duration, and differ in their initial states and disturbance realisations. It
is :func:`osmc.simulate.simulate` with every state component an array over the cases: the
law and the plant are the same code in their array forms (:mod:`osmc.vectorised`), the
steppers are the same functions, and the time grid, the held controls and the
disturbance samples are the same. Each case's rollout therefore equals the rollout
``simulate`` gives for that case alone, bit for bit, on any CPU (the array forms use IEEE
arithmetic and libm's own transcendental functions, never numpy's SIMD ones:
:mod:`osmc.libm`, ``tests/osmc/test_ensemble.py``), while a control period costs about what
one case's period costs, for all N cases.

Early stops are per case. The arrays run on (the operations are elementwise, so a case that
diverges cannot disturb another); afterwards each case's rollout is cut where ``simulate``
would have stopped it, at the first sample beyond ``divergence_bound`` or not finite, with
the same status and message. Differences from ``simulate``, by construction:

- a law or plant that raises on one case's state (a float ``ZeroDivisionError``) gives inf
  or NaN over arrays instead: that case ends as ``diverged`` at the first non-finite sample,
  where ``simulate`` would report ``failed`` one sample earlier;
- plants with a validity domain (``domain_violation``), discrete-time plants, the
  ``scipy`` method and state-dependent disturbances are refused (NotVectorisable): their
  cases run one at a time.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from osmc.controllers.base import Controller
from osmc.disturbances import Disturbance
from osmc.rollout import Rollout, Status
from osmc.simulate import (
    _check_run,
    _checked_disturbance,
    _resolve_method,
    _rollout,
    _run_metadata,
    _stepper,
)
from osmc.systems.base import ContinuousPlant, check_vector
from osmc.vectorised import NotVectorisable, vectorised

__all__ = ["simulate_ensemble"]

_PROGRESS_EVERY = 1000  # control periods


def simulate_ensemble(
    plant: ContinuousPlant,
    controller: Controller,
    x0s: Sequence[Sequence[float]] | np.ndarray,
    *,
    duration: float,
    control_dt: float,
    disturbances: Sequence[Disturbance | None] | None = None,
    t0: float = 0.0,
    method: str = "auto",
    integration_dt: float | None = None,
    divergence_bound: float = 1e8,
    metadata: Sequence[Mapping[str, Any]] | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[Rollout]:
    """Simulate ``controller`` on ``plant`` from each row of ``x0s``, in lockstep.

    Args:
        plant, controller, duration, control_dt, t0, method, integration_dt,
            divergence_bound: as in :func:`osmc.simulate.simulate` (``method``: ``auto``,
            ``exact`` or ``rk4``). The controller is the one design every case shares; its
            array form is made here and reset with all the initial states.
        x0s: initial states, shape (N, n_states), N >= 1.
        disturbances: one per case (``None``: zero), state-independent; default all zero.
        metadata: one mapping per case, stored with its rollout.
        progress: called with the completed fraction every 1000 control periods.

    Returns:
        N rollouts in the order of ``x0s``; a case that stopped early has its status
        (``diverged``) and message, and holds what was recorded up to the stop.

    Raises:
        ValueError: bad arguments (each message names the parameter and value).
        NotVectorisable: the plant, the law or a disturbance has no array form.
    """
    X0 = np.array(x0s, dtype=float)
    if X0.ndim != 2 or X0.shape[0] < 1 or X0.shape[1] != plant.n_states:
        raise ValueError(
            f"x0s must have shape (N >= 1, {plant.n_states}) (one initial state per case), "
            f"got {X0.shape}"
        )
    for i, row in enumerate(X0):
        check_vector(f"x0s[{i}]", row, plant.n_states)
    N = X0.shape[0]
    n_steps = _check_run(plant, controller, duration, control_dt, method)
    method = _resolve_method(plant, method)
    if method not in ("exact", "rk4"):
        raise NotVectorisable(f"method {method!r} has no ensemble form (exact and rk4 have)")
    if type(plant).domain_violation is not ContinuousPlant.domain_violation:
        raise NotVectorisable(
            f"{type(plant).__name__} has a validity domain, checked per case: no ensemble form"
        )
    if disturbances is None:
        disturbances = [None] * N
    if len(disturbances) != N:
        raise ValueError(
            f"disturbances must have one entry per case ({N}), got {len(disturbances)}"
        )
    if metadata is not None and len(metadata) != N:
        raise ValueError(f"metadata must have one mapping per case ({N}), got {len(metadata)}")
    checked = [_checked_disturbance(plant, d, control_dt) for d in disturbances]
    dependent = [type(d).__name__ for d in checked if d.state_dependent]
    if dependent:
        raise NotVectorisable(
            f"state-dependent disturbances ({dependent[0]}) have no ensemble form"
        )

    used_method, used_dt, advance = _stepper(
        plant if method == "exact" else vectorised(plant),
        method,
        control_dt,
        integration_dt,
        0.0,  # rtol, atol: of the scipy method only
        0.0,
    )
    law = vectorised(controller)
    n_x, n_u = plant.n_states, plant.n_inputs
    n_g = len(controller.diagnostic_names)
    t_rec = (t0 + control_dt * np.arange(n_steps + 1)).tolist()
    # Recorded as (sample, component, case): each period writes whole rows of cases.
    X = np.empty((n_steps + 1, n_x, N))
    U = np.empty((n_steps, n_u, N))
    G = np.empty((n_steps, n_g, N))
    D = np.stack([d.schedule_array(t_rec[:n_steps]) for d in checked], axis=-1)  # (T, p, N)
    X[0] = X0.T
    xl = list(X0.T.copy())
    law.reset(list(xl), t0)
    done = n_steps
    try:
        with np.errstate(all="ignore"):  # a diverging case overflows; it is cut below
            for k in range(n_steps):
                if progress is not None and not k % _PROGRESS_EVERY:
                    progress(k / n_steps)
                tk = t_rec[k]
                u, diag = law(tk, xl)
                if len(diag) != n_g or len(u) != n_u:
                    raise ValueError(
                        f"{type(controller).__name__} returned {len(u)} inputs and {len(diag)} "
                        f"diagnostics, expected {n_u} and {n_g}"
                    )
                # Per component: a law may return a constant (a float) beside arrays.
                for j in range(n_u):
                    U[k, j] = u[j]
                for j in range(n_g):
                    G[k, j] = diag[j]
                xl = advance(tk, xl, u, D[k])
                X[k + 1] = xl
    except KeyboardInterrupt:
        done = k
    if progress is not None:
        progress(1.0)

    meta = _run_metadata(plant, controller, control_dt, used_method, used_dt)
    # The first sample (after x0) beyond the bound or not finite, per case.
    bad = ~(np.abs(X[1 : done + 1]) <= divergence_bound).all(axis=1)  # (done, N)
    first_bad = np.where(bad.any(axis=0), bad.argmax(axis=0) + 1, -1)
    # Case-major copies, so that each rollout's arrays are contiguous slices.
    # One at a time, so that each original is freed before the next copy is made.
    X = np.ascontiguousarray(X.transpose(2, 0, 1))
    U = np.ascontiguousarray(U.transpose(2, 0, 1))
    D = np.ascontiguousarray(D.transpose(2, 0, 1))
    G = np.ascontiguousarray(G.transpose(2, 0, 1))
    t_arr = np.array(t_rec)
    rollouts = []
    for i in range(N):
        j = int(first_bad[i])
        if j > 0:
            x_j = X[i, j].tolist()
            status, message = Status.DIVERGED, f"the state diverged at t={t_rec[j]:.6g} s: x={x_j}"
        elif done < n_steps:
            j, status, message = done, Status.INTERRUPTED, f"interrupted at t={t_rec[done]:.6g} s"
        else:
            j, status, message = n_steps, Status.COMPLETED, ""
        case_meta = {**meta, **(metadata[i] if metadata is not None else {})}
        rollouts.append(
            _rollout(
                plant,
                controller,
                t_arr[: j + 1],
                X[i, : j + 1],
                U[i, :j],
                D[i, :j],
                G[i, :j],
                status,
                message,
                case_meta,
            )
        )
    return rollouts
