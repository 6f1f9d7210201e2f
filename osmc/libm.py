"""The C library's transcendental functions over numpy arrays: the values ``math`` gives.

An ensemble (:mod:`osmc.ensemble`) evaluates a law over arrays of cases and promises each
case the bits its solo run gets from Python floats. Python's ``math.sin`` calls the C
library's ``sin``; numpy's ``np.sin`` does not always: numpy dispatches its float64
transcendental loops to SIMD kernels of its own by CPU (on AVX-512 machines ``np.sin``,
``np.exp``, ``np.tan``, ``np.arctan2`` differ from libm on up to 8 % of inputs), and the
dispatch changes between numpy releases. So the array forms never call numpy for these
functions: each one here is a loop compiled by numba whose body is a call of the same
``math`` function, which numba lowers to a call of the C library's symbol (the one Python's
``math`` module resolves in the same process). The values are therefore libm's by
construction, on every CPU; ``tests/osmc/test_ensemble.py`` checks each against ``math`` on
50,000 arguments on whatever machine runs it. (A compiled loop over the elements, not a
numba ufunc: a cached ufunc still costs a fraction of a second per function to wrap at
import, a cached loop milliseconds.)

One premise is checked here rather than assumed: numba vectorises such loops with Intel's
SVML (other values) when the optional ``icc_rt`` package is installed. Then, and when numba
is missing, the functions fall back to calling ``math`` per element (``numpy.frompyfunc``:
the same values, about 8x slower).

Import this module lazily (numba's import costs about half a second); the loops are
compiled on first use and cached on disk (numba's cache: ``__pycache__`` beside this file,
or the user's cache folder on a read-only install).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["BACKEND", "FUNCTIONS", "atan", "atan2", "cos", "exp", "sin", "tan"]


_NAMES = ("sin", "cos", "tan", "exp", "atan")  # unary, in the order of ``_unary``'s codes


def _numba_kernels():
    try:
        import numba
    except ImportError:
        return None
    if numba.config.USING_SVML:
        return None

    @numba.njit(cache=True, nogil=True)
    def unary(code, x, out):
        # One loop per function (a branch per element costs a third more than the call).
        n = x.size
        if code == 0:
            for i in range(n):
                out[i] = math.sin(x[i])
        elif code == 1:
            for i in range(n):
                out[i] = math.cos(x[i])
        elif code == 2:
            for i in range(n):
                out[i] = math.tan(x[i])
        elif code == 3:
            for i in range(n):
                out[i] = math.exp(x[i])
        else:
            for i in range(n):
                out[i] = math.atan(x[i])

    @numba.njit(cache=True, nogil=True)
    def binary(y, x, out):
        for i in range(x.size):
            out[i] = math.atan2(y[i], x[i])

    return unary, binary


_KERNELS = _numba_kernels()
BACKEND = "numba" if _KERNELS is not None else "math per element"
"""How the functions are evaluated here: ``numba`` (compiled loops) or ``math per element``."""


def _as_array(v) -> np.ndarray:
    # C-contiguous float64 of the same shape (np.ascontiguousarray would make a scalar 1-d).
    a = np.asarray(v, dtype=np.float64)
    return a if a.flags.c_contiguous else a.copy()


def _unary_form(code: int) -> Callable[[np.ndarray], np.ndarray]:
    name = _NAMES[code]
    if _KERNELS is None:
        ufunc = np.frompyfunc(getattr(math, name), 1, 1)

        def fn(x):
            return np.asarray(ufunc(x), dtype=np.float64)

    else:
        kernel = _KERNELS[0]

        def fn(x):
            a = _as_array(x)
            out = np.empty_like(a)
            kernel(code, a.reshape(-1), out.reshape(-1))
            return out

    fn.__name__ = fn.__qualname__ = name
    fn.__doc__ = f"math.{name} elementwise (libm's values)."
    return fn


def atan2(y, x) -> np.ndarray:
    """math.atan2 elementwise, with numpy broadcasting (libm's values)."""
    b, a = np.broadcast_arrays(_as_array(y), _as_array(x))
    if _KERNELS is None:
        return np.asarray(np.frompyfunc(math.atan2, 2, 1)(b, a), dtype=np.float64)
    b, a = _as_array(b), _as_array(a)
    out = np.empty_like(a)
    _KERNELS[1](b.reshape(-1), a.reshape(-1), out.reshape(-1))
    return out


sin, cos, tan, exp, atan = (_unary_form(code) for code in range(len(_NAMES)))

FUNCTIONS: dict[Callable[..., float], Callable[..., np.ndarray]] = {
    math.sin: sin,
    math.cos: cos,
    math.tan: tan,
    math.exp: exp,
    math.atan: atan,
    math.atan2: atan2,
}
"""Each ``math`` function and its array form here, equal bit for bit by construction."""
