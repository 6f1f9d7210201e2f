"""The scenario registry: every dissertation example and controller, by name and tag.

Like dm_control's suite: one small module per system, found by its name (every module of
this package; none is listed anywhere), defines ``SCENARIOS``, a tuple of Scenario whose
names all read ``<system>/<variant>`` with ``<system>`` the module's name with ``_`` read as
``-`` (``tora.py``: ``tora/published``, ...; ``dubins_car.py``: ``dubins-car/...``), so that
:func:`load` imports only the module it needs (each pulls in its chapter's design code).
:func:`load` is the one entry point.

A system of one's own joins the registry in one of three ways, and from then on the CLI,
logs, replay, sweeps and every registry-wide test cover it like a built-in one:

- :func:`register` (``register(Scenario(...))``), in the process that uses it;
- a module named in the environment variable ``OSMC_SCENARIOS`` (module names or paths to
  ``.py`` files, separated by ``os.pathsep``), which defines ``SCENARIOS`` (a tuple of
  Scenario) or calls :func:`register` on import: read by every process, so a subprocess,
  a process pool or ``replay`` of a log made with it finds the scenario too;
- an installed package's entry point in the group ``osmc.scenarios`` naming such a
  module.

A scenario's name is ``<system>/<variant>``; a name that is already taken is refused
unless ``replace=True``.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.metadata
import importlib.util
import os
import pkgutil
import re
from collections.abc import Iterator
from pathlib import Path

from sim.scenario import Scenario

__all__ = [
    "ENTRY_POINTS",
    "PLUGINS_ENV",
    "all_scenarios",
    "declaring",
    "import_module_or_file",
    "load",
    "load_controller",
    "modules",
    "names",
    "only_builtin",
    "register",
]

PLUGINS_ENV = "OSMC_SCENARIOS"
ENTRY_POINTS = "osmc.scenarios"
_NAME = re.compile(r"[a-z0-9][a-z0-9_.-]*/[A-Za-z0-9][A-Za-z0-9_.-]*")

_LOADED: dict[str, dict[str, Scenario]] = {}
_REGISTERED: dict[str, Scenario] = {}
_PLUGINS_READ: set[str] = set()
_ONLY_BUILTIN = False
_ENTRY_POINTS_READ = "entry points"


def register(*scenarios: Scenario, replace: bool = False) -> None:
    """Add ``scenarios`` to the registry. A name must read ``<system>/<variant>`` (letters,
    digits, ``_ . -``) and be new, unless ``replace``; ValueError otherwise, naming it."""
    for sc in scenarios:
        if not isinstance(sc, Scenario):
            raise TypeError(f"register takes Scenario objects, got {type(sc).__name__}")
        if not _NAME.fullmatch(sc.name):
            raise ValueError(
                f"scenario name {sc.name!r} must read <system>/<variant> (lower-case system; "
                "letters, digits, _ . -)"
            )
        taken = sc.name in _REGISTERED or sc.name in _builtin(sc.name)
        if taken and not replace:
            raise ValueError(f"scenario {sc.name!r} is registered already (replace=True to swap)")
        _REGISTERED[sc.name] = sc


def import_module_or_file(spec: str):
    """The module ``spec`` names: an importable module name, or a path to a ``.py`` file
    (imported under a private name). KeyError when the file does not exist."""
    return _import_plugin(spec)


def _import_plugin(spec: str):
    if spec.endswith(".py"):
        path = Path(spec).expanduser().resolve()
        if not path.is_file():
            raise KeyError(f"{PLUGINS_ENV}: {spec!r} is not a file")
        name = f"osmc_scenarios_{abs(hash(str(path)))}"
        loader = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(loader)
        loader.loader.exec_module(module)
        return module
    return importlib.import_module(spec)


def _read_plugins() -> None:
    """Import the modules of ``OSMC_SCENARIOS`` and of the ``osmc.scenarios`` entry points
    not imported yet, and register their ``SCENARIOS``."""
    specs = [s for s in os.environ.get(PLUGINS_ENV, "").split(os.pathsep) if s.strip()]
    for spec in specs:
        spec = spec.strip()
        if spec in _PLUGINS_READ:
            continue
        module = _import_plugin(spec)
        register(*getattr(module, "SCENARIOS", ()), replace=True)
        _PLUGINS_READ.add(spec)  # once it registered: a module that failed is tried again
    if _ENTRY_POINTS_READ in _PLUGINS_READ:
        return
    # Read once per process: the installed distributions do not change while it runs, and
    # scanning them costs ~90 ms (every registry-wide call would pay it).
    _PLUGINS_READ.add(_ENTRY_POINTS_READ)
    for ep in importlib.metadata.entry_points(group=ENTRY_POINTS):
        module = ep.load()
        register(*getattr(module, "SCENARIOS", ()), replace=True)


def modules() -> tuple[str, ...]:
    """The scenario modules of this package, by name (found without importing them)."""
    return tuple(sorted(m.name for m in pkgutil.iter_modules(__path__) if m.name[0] != "_"))


def _module(module: str) -> dict[str, Scenario]:
    if module not in _LOADED:
        prefix = module.replace("_", "-") + "/"
        scenarios: dict[str, Scenario] = {}
        found = getattr(importlib.import_module(f"{__name__}.{module}"), "SCENARIOS", None)
        if found is None:
            raise ValueError(
                f"module {__name__}.{module} defines no SCENARIOS: every module of the "
                "package is a scenario module (name a helper module with a leading _)"
            )
        for sc in found:
            if not sc.name.startswith(prefix) or sc.name in scenarios:
                raise ValueError(
                    f"scenario {sc.name!r} of module {module} must be unique "
                    f"and start with {prefix!r}"
                )
            scenarios[sc.name] = sc
        _LOADED[module] = scenarios
    return _LOADED[module]


def _builtin(name: str) -> dict[str, Scenario]:
    """The scenarios of the module that ``name`` would belong to ({} when there is none)."""
    module = name.split("/", 1)[0].replace("-", "_")
    if module in _LOADED:  # imported already: no scan of the package (a sweep asks per case)
        return _LOADED[module]
    return _module(module) if module in modules() else {}


def _registry() -> dict[str, Scenario]:
    reg: dict[str, Scenario] = {}
    for module in modules():
        reg.update(_module(module))
    if not _ONLY_BUILTIN:
        _read_plugins()
        reg.update(_REGISTERED)
    return reg


def _builtin_load(name: str) -> Scenario:
    scenarios = _builtin(name)
    if name not in scenarios:
        valid = ", ".join(sorted(_registry()))
        raise KeyError(f"unknown scenario {name!r}; valid built-in scenarios: {valid}")
    return scenarios[name]


@contextlib.contextmanager
def only_builtin() -> Iterator[None]:
    """Within it, the registry holds this package's scenarios alone: no registered
    scenario and no plugin (``reproduce`` regenerates the dissertation's results, which
    must not depend on what a user's environment adds)."""
    global _ONLY_BUILTIN
    before, _ONLY_BUILTIN = _ONLY_BUILTIN, True
    try:
        yield
    finally:
        _ONLY_BUILTIN = before


def names(tag: str | None = None) -> tuple[str, ...]:
    """Scenario names (with ``tag`` among their tags, when given), sorted."""
    return tuple(sorted(n for n, s in _registry().items() if tag is None or tag in s.tags))


def all_scenarios() -> tuple[Scenario, ...]:
    return tuple(_registry()[n] for n in names())


def declaring(field: str) -> dict[str, Scenario]:
    """The scenarios that declare ``field`` (``"ladder"``, ``"timestep"``: not None), by
    their system, in name order; a ValueError names both where two of one system do (each
    system has one representative in a study)."""
    out: dict[str, Scenario] = {}
    for sc in all_scenarios():
        if getattr(sc, field) is None:
            continue
        if sc.system in out:
            raise ValueError(
                f"two scenarios of {sc.system} declare {field}: {out[sc.system].name}, {sc.name}"
            )
        out[sc.system] = sc
    return out


def load(name: str) -> Scenario:
    """The scenario called ``name``; a KeyError lists the valid names. A plugin's scenario
    wins over a built-in one of the same name (it registers with ``replace``), so the
    plugins are read first."""
    if _ONLY_BUILTIN:
        return _builtin_load(name)
    _read_plugins()
    if name in _REGISTERED:
        return _REGISTERED[name]
    if name in _builtin(name):
        return _builtin(name)[name]
    reg = _registry()
    if name not in reg:
        raise KeyError(f"unknown scenario {name!r}; valid scenarios: {', '.join(sorted(reg))}")
    return reg[name]


def load_controller(spec: str):
    """The controller factory ``spec`` names, as ``module:name`` or ``path/to/file.py:name``
    (the CLI's ``--controller``): ``name`` is a Controller subclass or a function, called
    with no arguments for each run. ValueError in one line for a malformed spec, a module
    that does not import, or a missing name."""
    module_spec, sep, name = str(spec).rpartition(":")
    if not sep or not module_spec or not name.isidentifier():
        raise ValueError(
            f"--controller {spec!r}: expected module:factory or path/to/file.py:factory"
        )
    try:
        module = import_module_or_file(module_spec)
    except Exception as exc:  # a user's module may raise anything while it imports
        raise ValueError(
            f"--controller {spec!r}: cannot import {module_spec!r}: {type(exc).__name__}: {exc}"
        ) from None
    factory = getattr(module, name, None)
    if not callable(factory):
        raise ValueError(f"--controller {spec!r}: {module_spec} has no callable {name!r}")
    return factory
