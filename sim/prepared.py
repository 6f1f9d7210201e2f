""":class:`Prepared`: a scenario made ready to run, what :func:`sim.runner.prepare` returns
and every backend (:mod:`sim.backends`) takes.

A module of its own so that the backends need nothing of the runner, which imports them.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import mujoco

    from sim.scenario import Case, Scenario

__all__ = ["Prepared"]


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

    @functools.cached_property
    def adapter(self) -> Any:
        """The scenario's adapter on ``model`` (with the nominal model's conversions), made
        once: an adapter holds no state of a run."""
        return self.scenario.adapter(self.model, nominal=self.nominal)

    def controller(self) -> Any:
        """A controller for one run: a fresh copy of the case's compiled law, built once
        (``CompiledController.fresh``: its own state, the build's checks and packing not
        repeated: 0.1-0.6 ms a run), or, for a law that cannot be copied (one written in
        Python), ``case.make_controller()`` again."""
        prototype = self._prototype
        law = prototype.fresh() if prototype is not None else None
        return law if law is not None else self.case.make_controller()

    @functools.cached_property
    def _prototype(self) -> Any:
        """The case's law, built once and never run (None where it is not compiled)."""
        from osmc.controllers.base import CompiledController

        law = self.case.make_controller()
        return law if isinstance(law, CompiledController) and law.fresh() is not None else None
