"""The scenario registry: every dissertation example and controller, by name and tag.

Like dm_control's suite: tiny factory modules (one per plant stem) register their
scenarios; :func:`load` is the one entry point.
"""

from __future__ import annotations

import importlib

from sim.scenario import Scenario

__all__ = ["MODULES", "all_scenarios", "load", "names"]

# One module per plant stem, each exposing SCENARIOS: tuple[Scenario, ...], keyed by the
# prefix of its scenario names (so that ``load`` imports only the module it needs: each
# pulls in its chapter's design code).
MODULES = {
    "dubins-car": "car",
    "double-integrator": "double_integrator",
    "inverted-pendulum": "inverted_pendulum",
    "lane-change": "lane_change",
    "quadrotor": "quadrotor",
    "tora": "tora",
}

_LOADED: dict[str, dict[str, Scenario]] = {}


def _module(prefix: str) -> dict[str, Scenario]:
    if prefix not in _LOADED:
        module = MODULES[prefix]
        scenarios: dict[str, Scenario] = {}
        for sc in importlib.import_module(f"{__name__}.{module}").SCENARIOS:
            if not sc.name.startswith(prefix + "/") or sc.name in scenarios:
                raise ValueError(
                    f"scenario {sc.name!r} of module {module} must be unique "
                    f"and start with {prefix + '/'!r}"
                )
            scenarios[sc.name] = sc
        _LOADED[prefix] = scenarios
    return _LOADED[prefix]


def _registry() -> dict[str, Scenario]:
    reg: dict[str, Scenario] = {}
    for prefix in MODULES:
        reg.update(_module(prefix))
    return reg


def names(tag: str | None = None) -> tuple[str, ...]:
    """Scenario names (with ``tag`` among their tags, when given), sorted."""
    return tuple(sorted(n for n, s in _registry().items() if tag is None or tag in s.tags))


def all_scenarios() -> tuple[Scenario, ...]:
    return tuple(_registry()[n] for n in names())


def load(name: str) -> Scenario:
    """The scenario called ``name``; a KeyError lists the valid names."""
    prefix = name.split("/", 1)[0]
    if prefix in MODULES and name in _module(prefix):
        return _module(prefix)[name]
    reg = _registry()
    if name not in reg:
        raise KeyError(f"unknown scenario {name!r}; valid scenarios: {', '.join(sorted(reg))}")
    return reg[name]
