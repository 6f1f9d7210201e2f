"""Scenarios: one per dissertation example and controller, run the same on every backend.

A :class:`Scenario` names an MJCF model, its adapter, and a ``build`` function that turns
the reduced plant *read from the compiled nominal model* into a :class:`Case`: the
controller factory (a fresh controller per run: laws hold state), the initial state, the
duration, the control period and the disturbance factory (seed -> disturbance). Both
backends run the same Case; a perturbed MuJoCo model changes the physics, never the design.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from osmc.controllers.base import Controller
from osmc.disturbances import Disturbance

__all__ = ["Case", "Scenario"]


@dataclass(frozen=True)
class Case:
    """Everything a run needs, built from the nominal reduced plant.

    Attributes:
        plant: the reduced model (an ``osmc`` plant) the controller is designed on.
        make_controller: () -> a fresh controller.
        x0: initial reduced state.
        duration: simulated time, s.
        control_dt: control period, s.
        make_disturbance: seed -> disturbance, or ``None`` for none.
        analytic_method: the ``osmc.simulate`` method of the analytic backend.

    The MuJoCo adapter reports the same state as ``plant`` (names and order).
    """

    plant: Any
    make_controller: Callable[[], Controller]
    x0: tuple[float, ...]
    duration: float
    control_dt: float
    make_disturbance: Callable[[int], Disturbance] | None = None
    analytic_method: str = "auto"


@dataclass(frozen=True)
class Scenario:
    """A named, tagged example: ``model`` is the stem of ``models/<stem>/<stem>.xml``,
    ``adapter`` its adapter class, ``build`` maps the nominal reduced plant to a Case.
    ``short_duration`` (s) is the length of the quick variant the tests run."""

    name: str
    description: str
    tags: tuple[str, ...]
    model: str
    adapter: type
    build: Callable[[Any], Case]
    short_duration: float = 1.0
    default_seed: int = 0
    exact_twin: bool = False
    observables: Callable[[Any], dict[str, float]] | None = None

    def figures(self, rollout: Any) -> dict[str, float]:
        """The observables the dissertation reports for this example (costs, peaks, final
        values), evaluated on ``rollout``: the scenario's own, plus every state's final
        value and every input's peak magnitude."""
        out = {f"{n}_final": float(rollout.x[-1, i]) for i, n in enumerate(rollout.state_names)}
        for i, n in enumerate(rollout.input_names):
            out[f"{n}_peak"] = float(abs(rollout.u[:, i]).max()) if rollout.u.size else 0.0
        if self.observables is not None:
            out.update(self.observables(rollout))
        return out
