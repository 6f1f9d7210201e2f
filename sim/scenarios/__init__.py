"""The scenario registry: every dissertation example and controller, by name and tag.

Like dm_control's suite: tiny factory modules (one per plant stem) register their
scenarios; :func:`load` is the one entry point.
"""

from __future__ import annotations

import importlib

from sim.scenario import Scenario

__all__ = ["MODULES", "all_scenarios", "load", "names"]

# One module per plant stem, each exposing SCENARIOS: tuple[Scenario, ...].
MODULES = ("car", "double_integrator", "inverted_pendulum", "lane_change", "quadrotor", "tora")

_REGISTRY: dict[str, Scenario] | None = None


def _registry() -> dict[str, Scenario]:
    global _REGISTRY
    if _REGISTRY is None:
        reg: dict[str, Scenario] = {}
        for module in MODULES:
            for sc in importlib.import_module(f"{__name__}.{module}").SCENARIOS:
                if sc.name in reg:
                    raise ValueError(f"duplicate scenario name {sc.name!r} (module {module})")
                reg[sc.name] = sc
        _REGISTRY = reg
    return _REGISTRY


def names(tag: str | None = None) -> tuple[str, ...]:
    """Scenario names (with ``tag`` among their tags, when given), sorted."""
    return tuple(sorted(n for n, s in _registry().items() if tag is None or tag in s.tags))


def all_scenarios() -> tuple[Scenario, ...]:
    return tuple(_registry()[n] for n in names())


def load(name: str) -> Scenario:
    """The scenario called ``name``; a KeyError lists the valid names."""
    reg = _registry()
    if name not in reg:
        raise KeyError(f"unknown scenario {name!r}; valid scenarios: {', '.join(sorted(reg))}")
    return reg[name]
