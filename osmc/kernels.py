"""Compiled kernels: each law, plant and adapter map written once, compiled by numba.

A law (a plant's rates, an adapter's map) is one function in plain float arithmetic that
reads against its equation, decorated with :func:`kernel` and one of the signatures below.
numba compiles it to machine code (nopython, ``nogil``) and caches the code on disk, so a
later process loads it in milliseconds: in ``__pycache__`` beside the source, or, where
that folder is read-only (an installed package), in the user's cache folder
(``$NUMBA_CACHE_DIR`` when set, else numba's user-wide folder, ``~/.cache/numba`` on Linux).
The cached code is valid while every source it can have compiled in is unchanged
(:mod:`osmc.kernel_cache`: a digest of osmc's files, not only the kernel's own file).

The same compiled function runs everywhere:

- the backends' loops (:mod:`osmc.simulate`, ``sim.backends.mujoco``) receive a law and its
  parts by address (:func:`address`) and call them as first-class functions: one compiled
  loop serves every law, and each call is an indirect call of a few nanoseconds;
- a law object's ``__call__`` (a test, a figure, a law written in Python that uses it)
  calls the same kernel through :func:`entry`, about 1 us a call.

Arithmetic: no fast-math, so every operation is IEEE 754 double as written, in the order
written (LLVM neither reassociates nor fuses a multiply and an add without it), and
``math.sin`` and its kin call the C library's functions, the ones Python's ``math``
calls. A kernel computes the same bits as the same expression in Python floats, with one
exception to write around: numba computes ``x ** 2`` as ``x * x`` where Python calls the
C library's ``pow`` (1 argument in 1000 rounds otherwise here); the kernels write squares
as products.

Errors: the numpy error model (a division by zero gives inf or NaN): a kernel called
through a function pointer cannot raise. A law that has no value (no stabilising Riccati
solution) returns NaN; the run then ends at the first non-finite state (the analytic
loop's test) or MuJoCo bad-value warning, with the time and state.

Signatures (``x``, ``p``, ... are C-contiguous float64 vectors; ``p`` holds a kernel's
parameters, written once when its object is built, ``z`` a law's internal state, advanced
in place):

- ``TERMS(x, p, w)``: the terms of a plant that a law's parts read, written to ``w`` (for
  Chapter 3's chain: w[0] = f(x), w[1:] = K(x) with f = K(x) x);
- ``PART(t, x, phi, w, p) -> float``: a scalar part of a law (a surface's drift C F(x),
  its rate phi');
- ``LAW(t, x, p, z, u, g, parts)``: a control law writing the controls ``u`` and the
  diagnostics ``g``; ``parts`` the addresses of the kernels it calls (:func:`address`: an
  int64 vector; a sliding-mode law's plant terms, drift and surface rate), empty for none;
- ``MAP(x, p, out)``: a vector map (a coordinate change, a measurement; TERMS is one);
- ``FORM(case, x, p, out)``: a cascade form's f1, Jacobians, b and e4_drift or f2;
- ``INPUT(state, x, u, p, out)``: a plant's input from the control a law computed on the
  plant's transformed state x;
- ``RATES(t, x, u, d, p, out)``: a plant's x' = f(t, x, u, d);
- ``READ(qpos, qvel, p, x)``, ``WRITE(u, d, p, ctrl, qfrc)``: an adapter's state read and
  its ctrl and generalised-force write;
- ``DOMAIN(x, p) -> int``: 0 where x lies in a plant's domain of validity, else a code
  (the plant's ``domain_violation`` says why, from Python);
- ``FORCES(qpos, qvel, ctrl, p, xfrc)``: an adapter's forces that depend on the state
  within a control period, written into ``xfrc_applied`` (flat) before each physics step;
- ``STEP(model, data)``: MuJoCo's ``mj_step``, by the structs' addresses (a C function:
  its address with no jit address).
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numba import errors, njit
from numba import types as nt
from numba.core import cgutils
from numba.experimental.function_type import _get_jit_address, _get_wrapper_address
from numba.extending import intrinsic

from osmc import kernel_cache

__all__ = [
    "DOMAIN",
    "F8",
    "FORCES",
    "FORM",
    "HOLD",
    "INPUT",
    "LAW",
    "MAP",
    "NO_TERMS",
    "PART",
    "RATES",
    "READ",
    "STEP",
    "TERMS",
    "VEC",
    "WRITE",
    "Terms",
    "address",
    "as_domain",
    "as_forces",
    "as_form",
    "as_hold",
    "as_input",
    "as_law",
    "as_map",
    "as_part",
    "as_rates",
    "as_read",
    "as_step",
    "as_terms",
    "as_write",
    "data_address",
    "dot",
    "entry",
    "everywhere",
    "kernel",
    "no_forces",
    "no_rates",
    "no_terms",
    "rk4",
    "rk4_by_address",
    "signature_of",
    "vector",
]

kernel_cache.install()  # before the first kernel below compiles

# First-class function values are the backbone here (numba 0.68, pinned).
warnings.filterwarnings("ignore", category=errors.NumbaExperimentalFeatureWarning)

F8, VEC = nt.float64, nt.float64[::1]  # for the signatures of helper kernels
_F, _V, _A = F8, VEC, nt.int64[::1]
TERMS = nt.void(_V, _V, _V)
MAP = TERMS  # a vector map out = f(x; p): a coordinate change, a measurement
FORM = nt.void(_F, _V, _V, _V)  # (case, x, p, out): a cascade form's terms (osmc.design.cascade)
INPUT = nt.void(_V, _V, _V, _V, _V)  # (state, x, u, p, out): a plant's input from a law's u
PART = _F(_F, _V, _F, _V, _V)
LAW = nt.void(_F, _V, _V, _V, _V, _V, _A)
RATES = nt.void(_F, _V, _V, _V, _V, _V)
READ = nt.void(_V, _V, _V, _V)
WRITE = nt.void(_V, _V, _V, _V, _V)
FORCES = nt.void(_V, _V, _V, _V, _V)  # (qpos, qvel, ctrl, p, xfrc_applied flat): per step
STEP = nt.void(nt.int64, nt.int64)  # mj_step(const mjModel*, mjData*), by address
DOMAIN = nt.int64(_V, _V)  # (x, p): 0 inside a plant's domain of validity
# (t, x, u, d, p, rates address, exact-step rows, substeps, h, work, x_next): a plant
# across one hold interval (osmc.simulate; :func:`rk4` with the rates inlined, for a plant)
HOLD = nt.void(_F, _V, _V, _V, _V, _A, nt.float64[:, ::1], nt.int64, _F, _V, _V)


def kernel(
    signature, *, inline: bool = False, runtime: bool = False
) -> Callable[[Callable[..., Any]], Any]:
    """Decorator: the function, to be compiled for ``signature`` and cached on disk (module
    doc). Compiled when first used (:func:`entry`, :func:`address`, a kernel that calls it
    by name, a call), not when its module is imported: a run compiles, or loads from the
    cache, only the kernels it runs (an interrupt that numba's loading swallows is
    delivered again: ``sim.signals``). ``inline``: also inlined into every kernel that
    calls it by name (numba's ``inline="always"``, before LLVM sees the caller; the same
    operations, no call and no array arguments to pass: for the small helpers a loop calls
    every period).

    ``runtime``: the kernel makes arrays (``np.empty``; a slice assignment ``a[:] = b``
    makes one; ``carray`` views of raw pointers), so it needs numba's reference-counted
    runtime. Every other kernel is compiled without it (numba's ``_nrt=False``): its views
    (``X[j]``, ``p[o:]``) then cost no atomic increment and decrement of their owner's
    count (the pendulum's analytic loop made 24 a period). Its arrays are its caller's,
    alive for the call. A kernel without it that makes an array fails to compile, naming
    the line.
    """
    compile_ = njit(
        cache=True, nogil=True, error_model="numpy",
        inline="always" if inline else "never", _nrt=runtime,
    )  # fmt: skip

    def decorate(fn: Callable[..., Any]) -> Any:
        setattr(fn, kernel_cache.MARK, True)  # its cache stamped with osmc's sources too
        dispatcher = compile_(fn)
        dispatcher.osmc_signature = signature
        return dispatcher

    return decorate


def signature_of(dispatcher) -> Any:
    """The signature a kernel is declared with (None for anything else)."""
    return getattr(dispatcher, "osmc_signature", None)


@functools.cache
def _compiled(dispatcher) -> Any:
    """``dispatcher`` compiled (or loaded from the cache) for its declared signature."""
    signature = dispatcher.osmc_signature
    dispatcher.compile(signature)
    return signature


@functools.cache
def entry(dispatcher) -> Callable[..., Any]:
    """The compiled entry point of a kernel for its signature: a call from Python skips
    numba's dispatch (the typing of every argument)."""
    return dispatcher.overloads[_compiled(dispatcher).args].entry_point


@functools.cache
def address(dispatcher) -> tuple[int, int]:
    """The two addresses by which compiled code calls ``dispatcher`` (a kernel) as a
    first-class function: its C wrapper's and its own. A law receives its parts, and a
    loop its law, as these addresses in an int64 vector (unboxing function objects at
    every call from Python would cost ~25 us; a vector costs nothing), turned back into
    callable values by the ``as_*`` functions below."""
    signature = _compiled(dispatcher)
    return _get_wrapper_address(dispatcher, signature), _get_jit_address(dispatcher, signature)


def _from_address(signature):
    """An intrinsic: (c address, jit address) -> a first-class function of ``signature``
    (numba's FunctionType value: the two addresses and no Python object)."""
    fn_type = nt.FunctionType(signature)

    @intrinsic
    def make(typingctx, c_address, jit_address):
        def codegen(context, builder, sig, args):
            fn = cgutils.create_struct_proxy(fn_type)(context, builder)
            pointer = context.get_value_type(nt.voidptr)
            fn.c_addr = builder.inttoptr(args[0], pointer)
            fn.py_addr = cgutils.get_null_value(pointer)
            fn.jit_addr = builder.inttoptr(args[1], pointer)
            return fn._getvalue()

        return fn_type(nt.int64, nt.int64), codegen

    return make


as_terms, as_part, as_law = (_from_address(s) for s in (TERMS, PART, LAW))
as_rates, as_read, as_write = (_from_address(s) for s in (RATES, READ, WRITE))
as_step, as_domain, as_forces = (_from_address(s) for s in (STEP, DOMAIN, FORCES))
as_map, as_form, as_input = (_from_address(s) for s in (MAP, FORM, INPUT))
as_hold = _from_address(HOLD)


# The arrays whose data addresses Python reads through compiled code (0.4 us an array;
# numpy's ``__array_interface__`` or ``.ctypes`` build an object each time: 3-8 us).
_ADDRESSED = (nt.float64[::1], nt.float64[:, ::1], nt.int64[::1], nt.int32[:], nt.boolean[::1])


@njit([nt.int64(t) for t in _ADDRESSED], cache=True, nogil=True)
def _data_address(a):
    return a.ctypes.data


_DATA_ADDRESS = {
    (np.dtype(t.dtype.name).kind, np.dtype(t.dtype.name).itemsize, t.ndim): (
        _data_address.overloads[(t,)].entry_point
    )
    for t in _ADDRESSED
}


def data_address(value: np.ndarray) -> int | None:
    """The address of ``value``'s first element, for a C-contiguous float64 vector or
    matrix, an int64 or bool vector, or an int32 vector of any stride; None for another
    array (the caller says what it needs)."""
    dtype = value.dtype
    got = _DATA_ADDRESS.get((dtype.kind, dtype.itemsize, value.ndim))
    if got is None or (value.ndim and dtype.itemsize != 4 and not value.flags.c_contiguous):
        return None
    return got(value)


def vector(values: Sequence[float] | np.ndarray) -> np.ndarray:
    """A new C-contiguous float64 vector (a kernel's ``p``, ``z``, ``x``)."""
    return np.array(values, dtype=np.float64).reshape(-1)


@kernel(F8(VEC, VEC), inline=True)
def dot(c, x):
    """c . x = c0 x0 + c1 x1 + ..., summed left to right (0 for no terms)."""
    if c.shape[0] == 0:
        return 0.0
    acc = c[0] * x[0]
    for i in range(1, c.shape[0]):
        acc += c[i] * x[i]
    return acc


@njit(cache=True, inline="always")
def rk4(rates, t, x, u, d, p, substeps, h, work, x_next):
    """``substeps`` classical RK4 steps of h from (t, x) with u and d held, into x_next;
    ``rates`` a RATES kernel (called by name: a plant's HOLD kernel, compiled with its
    rates inlined, makes no call at all; or a function value from :func:`as_rates`).
    ``work``: 5 n floats."""
    n = x.shape[0]
    k1, k2, k3, k4 = work[:n], work[n : 2 * n], work[2 * n : 3 * n], work[3 * n : 4 * n]
    xs = work[4 * n : 5 * n]
    hh, h6 = 0.5 * h, h / 6.0
    for c in range(n):
        x_next[c] = x[c]
    for i in range(substeps):
        ti = t + i * h
        rates(ti, x_next, u, d, p, k1)
        for c in range(n):
            xs[c] = x_next[c] + hh * k1[c]
        rates(ti + hh, xs, u, d, p, k2)
        for c in range(n):
            xs[c] = x_next[c] + hh * k2[c]
        rates(ti + hh, xs, u, d, p, k3)
        for c in range(n):
            xs[c] = x_next[c] + h * k3[c]
        rates(ti + h, xs, u, d, p, k4)
        for c in range(n):
            x_next[c] = x_next[c] + h6 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c])


@kernel(HOLD)
def rk4_by_address(t, x, u, d, p, rates_at, rows, substeps, h, work, x_next):
    """:func:`rk4` of the rates kernel at ``rates_at`` (a plant without a hold of its own)."""
    rk4(as_rates(rates_at[0], rates_at[1]), t, x, u, d, p, substeps, h, work, x_next)


@kernel(TERMS)
def no_terms(x, p, w):
    """A plant without terms for its laws' parts."""


@kernel(RATES)
def no_rates(t, x, u, d, p, out):
    """No rates (a loop that does not integrate them)."""


@kernel(FORCES)
def no_forces(qpos, qvel, ctrl, p, xfrc):
    """No forces within a control period."""


@kernel(DOMAIN)
def everywhere(x, p):
    """A plant valid at every state."""
    return 0


class Terms:
    """The terms of a plant that a law's parts read (``osmc.kernels.TERMS``): ``kernel``
    writes ``size`` values from x with parameters ``p`` (the pendulum's f(x) and K(x))."""

    def __init__(self, kernel_: Any, p: Sequence[float], size: int) -> None:
        self.kernel, self.p, self.size = kernel_, vector(p), int(size)

    @property
    def key(self) -> tuple:
        """What makes two terms the same: the kernel and its parameters."""
        return self.kernel, self.size, tuple(self.p.tolist())

    def __call__(self, x: Sequence[float]) -> np.ndarray:
        w = np.zeros(self.size)
        entry(self.kernel)(vector(x), self.p, w)
        return w


NO_TERMS = Terms(no_terms, (), 0)
