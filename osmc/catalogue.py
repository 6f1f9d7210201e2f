"""The whole catalogue: every entry of every ``osmc.published`` module, in one table.

A module of its own rather than part of ``osmc.published``, whose modules import their
judging helpers from that package: the package importing them back, to collect them, would
make each of its modules an import cycle.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Sequence

import osmc.published
from osmc.published import Entry

__all__ = ["collect", "modules"]


def modules() -> list[str]:
    """The published modules, by name, sorted (found without importing them)."""
    path = osmc.published.__path__
    return sorted(m.name for m in pkgutil.iter_modules(path) if not m.name.startswith("_"))


def collect(only: Sequence[str] | None = None) -> list[Entry]:
    """Run every ``osmc.published.<module>.entries()`` (or those named in ``only``) and
    return their entries in module order; keys must be unique."""
    names = modules()
    if only is not None:
        unknown = sorted(set(only) - set(names))
        if unknown:
            raise ValueError(f"unknown published module(s) {unknown}; valid: {names}")
        names = [n for n in names if n in only]
    entries: list[Entry] = []
    seen: set[str] = set()
    for name in names:
        module = importlib.import_module(f"osmc.published.{name}")
        for entry in module.entries():
            if entry.key in seen:
                raise ValueError(f"duplicate published key {entry.key!r} (module {name})")
            seen.add(entry.key)
            entries.append(entry)
    return entries
