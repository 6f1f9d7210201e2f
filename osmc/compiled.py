"""Plain-float functions generated once from design results, for the per-step hot path.

A control law runs once per control period on both backends; in CPython a call through an
object's ``__call__`` costs several times a plain function call, and ``sum(map(mul, c, x))``
on two floats costs about three times the unrolled ``c0 * x[0] + c1 * x[1]``. The helpers
here turn coefficient tuples into one compiled expression each (coefficients written with
``repr``, so every float is exact and the terms are summed in order: the result is bit for
bit the loop it replaces).

Hot-path protocol: an object used inside a law (a surface rate, a drift) may expose ``fn``,
a plain function with the same signature as its ``__call__``; laws call ``fast(obj)``, which
returns ``obj.fn`` when there is one and ``obj`` otherwise.

A function made by :func:`function` keeps its source and bound names (``SOURCE``), so that
:mod:`osmc.vectorised` can compile the same expression a second time over arrays: one copy
of each law, evaluated on floats in a run and on arrays of cases in a lockstep ensemble.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from types import CodeType
from typing import Any

__all__ = ["SOURCE", "dot_source", "fast", "function", "linear_function"]

SOURCE = "__osmc_source__"  # attribute of a compiled function: (args, expression, name, bound)


def fast(obj: Callable[..., Any]) -> Callable[..., Any]:
    """``obj.fn`` when ``obj`` offers a plain-function twin of its call, else ``obj``."""
    return getattr(obj, "fn", obj)


@functools.lru_cache(maxsize=1024)
def _code(source: str, name: str) -> CodeType:
    # Controllers are rebuilt for every run from the same design: compile each source once.
    return compile(source, name, "eval")


def function(args: str, expression: str, name: str = "<compiled>", **bound: Any):
    """``lambda <args>: <expression>`` compiled once; ``bound`` names are its globals (other
    functions it calls, e.g. ``sin=math.sin``)."""
    fn = eval(_code(f"lambda {args}: {expression}", name), dict(bound), {})
    setattr(fn, SOURCE, (args, expression, name, bound))
    return fn


def dot_source(c: Sequence[float], var: str = "x", offset: int = 0) -> str:
    """Source of c . var[offset:], unrolled, left to right (``0.0`` for no terms)."""
    terms = [f"{float(v)!r} * {var}[{offset + i}]" for i, v in enumerate(c)]
    return " + ".join(terms) if terms else "0.0"


def linear_function(c: Sequence[float]) -> Callable[[Sequence[float]], float]:
    """x -> c . x as one compiled expression (every coefficient kept, zeros included, so the
    value equals ``sum(map(mul, c, x))`` bit for bit)."""
    return function("x", dot_source(c), "<linear>")
