"""The parameters of an example: what a user may vary, with its default, unit and meaning.

An example of the dissertation is defined once, in its ``osmc.published`` module: its
problem data, its :class:`Parameter` table (the initial state as ``x0.<state name>``,
``duration``, ``control_dt`` and the main design parameters of the law, each defaulting to
the printed problem data) and its controller factory ``controller_factory([variant,]
plant, values) -> () -> Controller``.
The published tables run the factory at :func:`defaults`; the MuJoCo scenarios
(``sim.scenarios``) run the same factory at the values a user sets.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

__all__ = ["Parameter", "defaults", "initial_state", "state_parameters"]


@dataclass(frozen=True)
class Parameter:
    """One parameter: its ``default`` (the published problem data), its ``unit`` (``""``
    for a pure number) and a one-line ``description``."""

    default: float
    unit: str = ""
    description: str = ""


def defaults(parameters: Mapping[str, Parameter]) -> dict[str, float]:
    """Every parameter of ``parameters`` at its default, in declaration order."""
    return {name: float(p.default) for name, p in parameters.items()}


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
