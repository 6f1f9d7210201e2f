"""Scenarios: one per dissertation example and controller, run the same on every backend.

A :class:`Scenario` names an MJCF model, its adapter, and a ``build`` function that turns
the reduced plant *read from the compiled nominal model* and the scenario's parameter
values into a :class:`Case`: the controller factory (a fresh controller per run: laws hold
state), the initial state, the duration, the control period and the disturbance factory
(seed -> disturbance). Both backends run the same Case; a perturbed MuJoCo model changes
the physics, never the design.

Parameters: ``Scenario.parameters`` maps a name to a :class:`~osmc.parameters.Parameter`
(default, unit, description), defined with the example in its ``osmc.published`` module:
the initial state as ``x0.<state name>``, ``duration``, ``control_dt`` where the law allows
another period, and the main design parameters of the law (switching gain ``M``, boundary
layer ``epsilon``, weights ``Q11``, ``R``, ...). The defaults are the published problem
data, so ``build(plant, scenario.resolve())`` is the published example; ``resolve({"M":
20})`` (or ``{"M": "20"}``, text as the CLI's ``--set`` gives it) overrides some, and
raises :class:`ParameterError` (a ValueError with a one-line message)
for an unknown name (the valid ones listed) or a value that is not a finite number.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from osmc.controllers.base import Controller
from osmc.disturbances import Disturbance
from osmc.parameters import Parameter, defaults, initial_state, state_parameters

__all__ = [
    "NO_CONTACT",
    "Case",
    "Ladder",
    "Parameter",
    "ParameterError",
    "Scenario",
    "Target",
    "TimestepStudy",
    "defaults",
    "initial_state",
    "parse_assignments",
    "state_parameters",
]


class ParameterError(ValueError):
    """An unknown parameter name or a value that is not a number (one-line message)."""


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

    @classmethod
    def of(
        cls,
        plant: Any,
        params: Mapping[str, float],
        make_controller: Callable[[], Controller],
        *,
        make_disturbance: Callable[[int], Disturbance] | None = None,
        analytic_method: str = "auto",
    ) -> Case:
        """The Case of the resolved parameter values ``params``: x0 from their
        ``x0.<state>`` entries (in the order of ``plant.state_names``), the duration and
        the control period from ``duration`` and ``control_dt``. ParameterError names those
        the scenario's parameter table lacks (``state_parameters`` makes the ``x0`` ones)."""
        needed = [f"x0.{n}" for n in plant.state_names] + ["duration", "control_dt"]
        missing = [n for n in needed if n not in params]
        if missing:
            raise ParameterError(
                f"Case.of needs the parameters {', '.join(missing)}: declare them in the "
                "scenario's parameters (state_parameters(names, x0, units) makes the x0 ones)"
            )
        return cls(
            plant=plant,
            make_controller=make_controller,
            x0=initial_state(params, plant.state_names),
            duration=params["duration"],
            control_dt=params["control_dt"],
            make_disturbance=make_disturbance,
            analytic_method=analytic_method,
        )


@dataclass(frozen=True)
class Target:
    """The goal of a model's scenarios. ``state(params)``: the reduced state the law drives
    the system to, from the scenario's resolved parameter values; the positions of the
    named sites or bodies ``points`` at that state (set through the scenario's adapter) are
    marked by spheres of ``radius`` m; ``heading`` > 0 adds an arrow of that length (m)
    along the first point's frame x axis (a vehicle's heading at its goal)."""

    state: Callable[[Mapping[str, float]], Sequence[float]]
    points: tuple[str, ...]
    radius: float
    heading: float = 0.0


NO_CONTACT = "no contact: no geom of the twin can collide (contype 0)"


@dataclass(frozen=True)
class Ladder:
    """A scenario's place in the fidelity ladder (:mod:`sim.study.ladder`): it climbs the
    ladder for its system (one scenario per system).

    ``noslip``: MuJoCo's noslip solver on in the rigid and limits rungs (a vehicle on
    wheels, whose tires would otherwise creep sideways). ``contact``: why the contact rung
    does not apply, or None where it does (the twin touches the world)."""

    noslip: bool = False
    contact: str | None = NO_CONTACT


_STEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)  # s: each divides the 1 ms control periods


@dataclass(frozen=True)
class TimestepStudy:
    """A scenario's place in the integrator and timestep study (:mod:`sim.study.timestep`)
    for its system (one scenario per system): the horizon (s) of the full and quick
    studies, the physics timesteps (s, largest first; each must divide the control period)
    and the quick study's subset (default: all but the smallest); ``note`` is the table's
    remark on the system."""

    horizon: float = 2.0
    quick_horizon: float = 0.5
    timesteps: tuple[float, ...] = _STEPS
    quick_timesteps: tuple[float, ...] | None = None
    note: str = ""

    def __post_init__(self) -> None:
        steps = tuple(float(h) for h in self.timesteps)
        if len(steps) < 2 or any(h <= 0 for h in steps) or list(steps) != sorted(steps)[::-1]:
            raise ValueError(
                f"TimestepStudy: timesteps must be two or more positive steps, largest first; "
                f"got {self.timesteps!r}"
            )
        if self.quick_timesteps is None:
            object.__setattr__(self, "quick_timesteps", steps[:-1])
        elif not self.quick_timesteps or not set(self.quick_timesteps) <= set(steps):
            raise ValueError(
                f"TimestepStudy: quick_timesteps {self.quick_timesteps!r} must be a non-empty "
                f"subset of timesteps {steps!r}"
            )


@dataclass(frozen=True)
class Scenario:
    """A named, tagged example: ``model`` is the stem of ``models/<stem>/<stem>.xml``,
    ``adapter`` its adapter class, ``build(plant, params)`` maps the nominal reduced plant
    and the resolved parameter values (every name of ``parameters``) to a Case.
    ``short_duration`` (s) is the length of the quick variant the tests run.

    What the rest of the suite reads from a scenario, so that a new system is its MJCF
    folder and one scenario module, with no table elsewhere to extend:

    - ``units``: the unit of every signal (states, inputs, diagnostics, disturbances) by
      name, for the logs' metadata, the overlays and the report's axis labels;
    - ``target``: the goal the law drives the system to, marked in every video;
    - ``clip``: the scene camera of the report's clip of this scenario (None: no clip);
    - ``ladder`` / ``timestep``: its place in the two studies (None: not in them).
    """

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
    units: Mapping[str, str] = field(default_factory=dict, hash=False)
    target: Target | None = None
    clip: str | None = None
    ladder: Ladder | None = None
    timestep: TimestepStudy | None = None

    @property
    def system(self) -> str:
        """The ``<system>`` part of the name."""
        return self.name.split("/", 1)[0]

    def defaults(self) -> dict[str, float]:
        """Every parameter at its default, in declaration order."""
        return defaults(self.parameters)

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
