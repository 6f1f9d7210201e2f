"""Array forms of hot-path callables: one law evaluated over a whole ensemble of cases.

A Monte-Carlo sweep runs the same design many times (other noise realisations, other
initial states). Run one case at a time, each control period costs a dozen microseconds of
interpreter work per case; run N cases in lockstep, the same operations on arrays of N
values cost about the same dozen microseconds for all N together. :func:`vectorised` gives
the array form of a law, a plant or one of their parts, *from the same code*: in the array
form every state component ``x[i]`` is a numpy array over the cases, and each operation of
the law is applied elementwise in the order the float code applies it. ``+ - * /`` on
float64 arrays round exactly as on Python floats (IEEE 754 arithmetic, correctly rounded, on
every CPU), and so do ``numpy.sqrt`` and ``numpy.abs``; the transcendental functions are the
C library's own over arrays (:mod:`osmc.libm`), never numpy's, whose SIMD kernels differ
from libm by CPU. So an ensemble reproduces the case-by-case runs bit for bit on any
machine: :func:`array_functions` maps each float function to its array form
(``tests/osmc/test_ensemble.py`` checks every entry on the machine that runs it). A float
function not in that map (``math.tanh``, ``math.log``) has no array form.

What has an array form:

- a function made by :func:`osmc.compiled.function`: the same expression compiled again with
  its bound names replaced by their array forms (``math.sin`` -> ``numpy.sin``, another
  compiled function -> its array form, a plant's method -> the method of the plant's array
  form);
- an object with a ``vectorised()`` method (a law, a plant, a surface rate): it returns a
  copy whose hot-path parts are array forms. A law written in plain arithmetic on ``x[i]``
  (``LinearStateFeedback``) returns itself or a copy; one with branches on values routes
  them through an elementwise function (``SlidingModeControl``'s saturation);
- numbers, ``None``, the functions of :func:`array_functions`, and a float function with
  branches that names its elementwise counterpart with :func:`has_array_form` (the
  counterpart takes every branch with ``numpy.where`` and the same float operations:
  tested bit for bit against the float function).

Anything else raises :class:`NotVectorisable`, and the caller runs its cases one by one.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from types import FunctionType, MethodType
from typing import Any

import numpy as np

from osmc.compiled import SOURCE, function

__all__ = [
    "NotVectorisable",
    "array_functions",
    "array_sat",
    "array_sign",
    "has_array_form",
    "unit_sat",
    "unit_sign",
    "vectorised",
]

_ARRAY_FORM = "__osmc_array_form__"


class NotVectorisable(TypeError):
    """The object has no array form (its cases must run one at a time)."""


def has_array_form(array_fn: Callable[..., Any]):
    """Decorator: the decorated float function's array form is ``array_fn``."""

    def mark(fn):
        setattr(fn, _ARRAY_FORM, array_fn)
        return fn

    return mark


def array_sat(v: np.ndarray) -> np.ndarray:
    """:func:`unit_sat` elementwise, with the same comparisons (NaN stays NaN)."""
    return np.where(v > 1.0, 1.0, np.where(v < -1.0, -1.0, v))


@has_array_form(array_sat)
def unit_sat(v: float) -> float:
    """sat(v) = v clipped to [-1, 1] on a float (NaN stays NaN)."""
    return 1.0 if v > 1.0 else (-1.0 if v < -1.0 else v)


def array_sign(v: np.ndarray) -> np.ndarray:
    """:func:`unit_sign` elementwise, with the same comparisons."""
    return np.where(v > 0.0, 1.0, np.where(v < 0.0, -1.0, 0.0))


@has_array_form(array_sign)
def unit_sign(v: float) -> float:
    """sign(v) in {-1, 0, 1} on a float (NaN gives 0, as the comparisons do)."""
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


@functools.cache
def array_functions() -> dict[Callable[..., Any], Callable[..., Any]]:
    """Float functions and their elementwise array forms, equal bit for bit on every CPU:
    ``sqrt`` and ``abs`` are exact in IEEE arithmetic (numpy's are), the transcendental ones
    are libm's own through :mod:`osmc.libm` (imported here, on first use: numba's import
    costs about half a second)."""
    from osmc import libm

    return {**libm.FUNCTIONS, math.sqrt: np.sqrt, abs: np.abs}


def vectorised(obj: Any) -> Any:
    """The array form of ``obj`` (see the module docstring); raises NotVectorisable."""
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    try:
        mapped = array_functions().get(obj)
    except TypeError:  # unhashable
        mapped = None
    if mapped is not None:
        return mapped
    if isinstance(obj, FunctionType):
        form = getattr(obj, _ARRAY_FORM, None)
        if form is not None:
            return form
        source = getattr(obj, SOURCE, None)
        if source is None:
            raise NotVectorisable(
                f"function {obj.__qualname__} has no array form: only functions made by "
                "osmc.compiled.function (which keep their source) can be recompiled over arrays"
            )
        args, expression, name, bound = source
        return function(args, expression, name, **{k: vectorised(v) for k, v in bound.items()})
    if isinstance(obj, MethodType):
        return getattr(vectorised(obj.__self__), obj.__func__.__name__)
    if isinstance(obj, tuple):
        return tuple(vectorised(v) for v in obj)
    method = getattr(obj, "vectorised", None)
    if method is None or not callable(method):
        raise NotVectorisable(
            f"{type(obj).__name__} has no array form (no vectorised() method): its cases "
            "run one at a time"
        )
    return method()
