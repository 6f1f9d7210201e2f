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
