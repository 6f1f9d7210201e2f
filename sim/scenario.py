"""Scenarios: one per dissertation example and controller, run the same on every backend.

A :class:`Scenario` names an MJCF model, its adapter, and a ``build`` function that turns
the reduced plant *read from the compiled nominal model* and the scenario's parameter
values into a :class:`Case`: the controller factory (a fresh controller per run: laws hold
state), the initial state, the duration, the control period and the disturbance factory
(seed -> disturbance). Both backends run the same Case; a perturbed MuJoCo model changes
the physics, never the design.

Parameters: ``Scenario.parameters`` maps a name to a :class:`Parameter` (default, unit,
description): the initial state as ``x0.<state name>``, ``duration``, ``control_dt`` where
the law allows another period, and the main design parameters of the law (switching gain
``M``, boundary layer ``epsilon``, weights ``Q11``, ``R``, ...). The defaults are the
``osmc.published`` problem data, so ``build(plant, scenario.resolve())`` is the published
example; ``resolve({"M": 20})`` (or ``{"M": "20"}``, text as the CLI's ``--set`` gives it)
overrides some, and raises :class:`ParameterError` (a ValueError with a one-line message)
for an unknown name (the valid ones listed) or a value that is not a finite number.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from osmc.controllers.base import Controller
from osmc.disturbances import Disturbance

__all__ = [
    "Case",
    "Parameter",
    "ParameterError",
    "Scenario",
    "initial_state",
    "parse_assignments",
    "state_parameters",
]


class ParameterError(ValueError):
    """An unknown parameter name or a value that is not a number (one-line message)."""


@dataclass(frozen=True)
class Parameter:
    """One scenario parameter: its ``default`` (the published problem data), its ``unit``
    (``""`` for a pure number) and a one-line ``description``."""

    default: float
    unit: str = ""
    description: str = ""


def state_parameters(
    names: Iterable[str], x0: Iterable[float], units: Iterable[str] | None = None
) -> dict[str, Parameter]:
    """``x0.<name>`` parameters for the initial state ``x0`` (one per state name)."""
    names, x0 = list(names), [float(v) for v in x0]
    if len(names) != len(x0):
        raise ValueError(f"{len(names)} state names for an initial state of {len(x0)}")
    units = list(units) if units is not None else [""] * len(names)
    return {
        f"x0.{n}": Parameter(v, u, f"initial {n}") for n, v, u in zip(names, x0, units, strict=True)
    }


def initial_state(params: Mapping[str, float], names: Iterable[str]) -> tuple[float, ...]:
    """The initial state from the ``x0.<name>`` entries of resolved ``params``."""
    return tuple(float(params[f"x0.{n}"]) for n in names)


def parse_assignments(items: Iterable[str]) -> dict[str, str]:
    """``["M=20", "x0.x1=1.5"]`` -> ``{"M": "20", "x0.x1": "1.5"}`` (the CLI's ``--set``);
    a later assignment of the same name wins. ParameterError for an item without ``=``."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = str(item).partition("=")
        if not sep or not name.strip():
            raise ParameterError(f"--set expects NAME=VALUE, got {item!r}")
        out[name.strip()] = value.strip()
    return out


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
    ``adapter`` its adapter class, ``build(plant, params)`` maps the nominal reduced plant
    and the resolved parameter values (every name of ``parameters``) to a Case.
    ``short_duration`` (s) is the length of the quick variant the tests run."""

    name: str
    description: str
    tags: tuple[str, ...]
    model: str
    adapter: type
    build: Callable[[Any, Mapping[str, float]], Case]
    short_duration: float = 1.0
    default_seed: int = 0
    exact_twin: bool = False
    observables: Callable[[Any], dict[str, float]] | None = None
    parameters: Mapping[str, Parameter] = field(default_factory=dict, hash=False)

    def defaults(self) -> dict[str, float]:
        """Every parameter at its default, in declaration order."""
        return {name: float(p.default) for name, p in self.parameters.items()}

    def resolve(self, overrides: Mapping[str, float | str] | None = None) -> dict[str, float]:
        """The defaults with ``overrides`` (numbers, or text parsed as a float) applied.

        Raises ParameterError naming the scenario and the valid names for an unknown name,
        or the parameter and the text for a value that is not a finite number."""
        values = self.defaults()
        for name, raw in (overrides or {}).items():
            if name not in self.parameters:
                valid = ", ".join(self.parameters) or "none"
                raise ParameterError(
                    f"unknown parameter {name!r} of scenario {self.name}; valid parameters: {valid}"
                )
            try:
                value = float(raw.strip() if isinstance(raw, str) else raw)
            except (TypeError, ValueError):
                raise ParameterError(
                    f"parameter {name!r} of scenario {self.name}: {raw!r} is not a number"
                ) from None
            if not math.isfinite(value):
                raise ParameterError(
                    f"parameter {name!r} of scenario {self.name}: {raw!r} is not a finite number"
                )
            values[name] = value
        return values

    def make_case(self, plant: Any, overrides: Mapping[str, float | str] | None = None) -> Case:
        """``build(plant, resolve(overrides))``."""
        return self.build(plant, self.resolve(overrides))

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
