"""The MuJoCo backend's compiled period for a model that MuJoCo must step itself.

A model with constraints (contacts, limits, equalities) can raise an ``mju_error`` inside
``mj_step`` (an arena too small for the contacts of some state), which only the bindings
turn into an exception: called by address from compiled code it would end the process.
Such a model is stepped by ``mujoco.mj_step(model, data, n_sub)``, one call a control
period, and everything else is compiled:

- between two periods, :func:`boundary` (one kernel call from Python) records the state
  the last period ended in, checks MuJoCo's warning counters for that period, then begins
  the next one: state read, the reduced model's domain, the law, the ctrl write, the
  period's ``ctrl`` and ``qacc_warmstart`` rows;
- inside a period, the steps after its first are recorded (and an adapter's step forces
  applied before every step) by :func:`on_step`, which a native ``mjcb_control`` callback
  (:data:`_CONTROL`, a numba ``cfunc``) calls from inside ``mj_step``: the callback runs
  after the velocity stage and before the actuators read ``ctrl``, so the arithmetic and
  MuJoCo's calls are the interpreted loop's, and so are the bits.

The callback is needed only with several physics steps a period or with step forces; it is
process-wide (``mjcb_control`` is MuJoCo's global), so it is installed while some run
uses it (counted under a lock) and finds its run by the MjData it is called with, in a
table of (MjData address, context address) slots; an MjData not in the table (another
thread's run, a dm_control physics) is left alone. A run needing it is refused this loop
where another ``mjcb_control`` is set, and where the integrator is RK4 (which calls the
callback at every stage of a step).

A run's arrays reach the kernels as one int64 context vector of addresses and sizes
(:class:`Context`): no argument is converted at a call, and the callback's C signature
(``const mjModel*, mjData*``) carries nothing else.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

import llvmlite.binding as llvm
import mujoco
import numpy as np
from llvmlite import ir
from numba import carray, cfunc, njit
from numba import types as nt
from numba.core import cgutils
from numba.extending import intrinsic

from osmc.kernels import as_domain, as_forces, as_law, as_read, as_write, kernel

__all__ = ["Context", "boundary", "callback_usable", "on_step", "registered"]

COMPLETED, DIVERGED, DOMAIN, LOST = 0, 1, 2, 3  # how :func:`boundary` ended

# The context vector: each name an index (an address, a size or a counter).
_FIELDS = (
    "step", "n_sub", "row", "per_step", "count", "rows", "nw", "warn_stride", "k0",
    "qpos", "nq", "qvel", "nv", "act", "na", "ctrl", "nu", "qfrc", "xfrc", "nxfrc",
    "warm", "warnings", "seen", "fatal",
    "Q", "V", "A", "W", "C", "U", "n_u", "G", "n_g", "D", "n_d", "x", "n_x",
    "law_c", "law_j", "parts", "n_parts", "p", "n_p", "z", "n_z",
    "read_c", "read_j", "write_c", "write_j", "forces_c", "forces_j", "ap", "n_ap",
    "domain_c", "domain_j", "dp", "n_dp",
)  # fmt: skip
_I = {name: i for i, name in enumerate(_FIELDS)}
N_FIELDS = len(_FIELDS)
(STEP, N_SUB, ROW, PER_STEP, COUNT, ROWS, NW, WARN_STRIDE, K0, QPOS, NQ, QVEL, NV, ACT, NA,
 CTRL, NU, QFRC, XFRC, NXFRC, WARM, WARNINGS, SEEN, FATAL, Q, V, A, W, C, U, N_U, G, N_G, D,
 N_D, X, N_X, LAW_C, LAW_J, PARTS, N_PARTS, P, N_P, Z, N_Z, READ_C, READ_J, WRITE_C,
 WRITE_J, FORCES_C, FORCES_J, AP, N_AP, DOMAIN_C, DOMAIN_J, DP, N_DP) = range(N_FIELDS)  # fmt: skip


def _pointer(dtype):
    """An intrinsic: an int64 address -> a pointer to ``dtype`` (for ``numba.carray``)."""
    pointer_type = nt.CPointer(dtype)

    @intrinsic
    def at(typingctx, address):
        def codegen(context, builder, sig, args):
            return builder.inttoptr(args[0], context.get_value_type(pointer_type))

        return pointer_type(nt.int64), codegen

    return at


_f8, _i8, _i4, _b1 = (_pointer(t) for t in (nt.float64, nt.int64, nt.int32, nt.boolean))


@intrinsic
def _address_of(typingctx, pointer):
    def codegen(context, builder, sig, args):
        return builder.ptrtoint(args[0], context.get_value_type(nt.int64))

    return nt.int64(nt.voidptr), codegen


# The slots: a process-wide table the callback reads by the symbol below, which compiled
# code links against (the cached callback holds no address of this process).
_SLOTS = 256
_TABLE = np.zeros((_SLOTS, 2), dtype=np.int64)  # (MjData address, context address); 0: free
_SYMBOL = "osmc_mjcb_control_slots"
llvm.add_symbol(_SYMBOL, _TABLE.ctypes.data)


@intrinsic
def _slots(typingctx):
    pointer_type = nt.CPointer(nt.int64)

    def codegen(context, builder, sig, args):
        table = cgutils.add_global_variable(builder.module, ir.IntType(64), _SYMBOL)
        table.linkage = "external"
        return builder.bitcast(table, context.get_value_type(pointer_type))

    return pointer_type(), codegen


@njit(cache=True, inline="always")
def _vec(c, k, n):
    """The float64 vector at address c[k] of c[n] values."""
    return carray(_f8(c[k]), (c[n],))


@kernel(nt.void(nt.int64))
def on_step(context):
    """One physics step of a period, from inside ``mj_step`` (the context at ``context``):
    the state after the period's previous step recorded (rows Q, V, A of the step's
    index), then the step forces. A step's second call (MuJoCo's reset of a bad
    acceleration runs the forward pass again) records nothing past the period."""
    c = carray(_i8(context), (N_FIELDS,))
    i = c[STEP]
    c[STEP] = i + 1
    qpos, qvel, act = _vec(c, QPOS, NQ), _vec(c, QVEL, NV), _vec(c, ACT, NA)
    if 0 < i < c[N_SUB]:
        r = c[ROW] + i
        carray(_f8(c[Q]), (c[ROWS], c[NQ]))[r] = qpos
        carray(_f8(c[V]), (c[ROWS], c[NV]))[r] = qvel
        carray(_f8(c[A]), (c[ROWS], c[NA]))[r] = act
    if c[PER_STEP] != 0:
        forces = as_forces(c[FORCES_C], c[FORCES_J])
        forces(qpos, qvel, _vec(c, CTRL, NU), _vec(c, AP, N_AP), _vec(c, XFRC, NXFRC))


@cfunc(nt.void(nt.voidptr, nt.voidptr), cache=True, nopython=True)
def _control(model, data):
    """``mjcb_control``: :func:`on_step` for a run in the table, nothing for another."""
    table = carray(_slots(), (_SLOTS, 2))
    key = _address_of(data)
    for k in range(_SLOTS):
        if table[k, 0] == key:
            on_step(table[k, 1])
            return


_CONTROL = _control.ctypes
_LOCK = threading.Lock()
_users = 0


def callback_usable(model: mujoco.MjModel) -> bool:
    """Whether a run of ``model`` may use the callback: no other ``mjcb_control`` set, and
    an integrator that calls it once a step (not RK4)."""
    if int(model.opt.integrator) == int(mujoco.mjtIntegrator.mjINT_RK4):
        return False
    return mujoco.get_mjcb_control() in (None, _CONTROL)


def is_ours(callback) -> bool:
    return callback is _CONTROL


@contextmanager
def registered(data: mujoco.MjData, context: np.ndarray) -> Iterator[None]:
    """The callback installed (if no run has it installed) and ``data``'s run in a slot,
    for the duration of the block."""
    global _users
    with _LOCK:
        free = np.flatnonzero(_TABLE[:, 0] == 0)
        if not len(free):
            raise RuntimeError(f"more than {_SLOTS} runs at once need MuJoCo's control callback")
        if mujoco.get_mjcb_control() not in (None, _CONTROL):
            raise RuntimeError("another mjcb_control was set: the run cannot use its own")
        slot = int(free[0])
        _TABLE[slot, 1] = context.ctypes.data
        _TABLE[slot, 0] = data._address
        if _users == 0:
            mujoco.set_mjcb_control(_CONTROL)
        _users += 1
    try:
        yield
    finally:
        with _LOCK:
            _TABLE[slot] = 0
            _users -= 1
            if _users == 0 and mujoco.get_mjcb_control() is _CONTROL:
                mujoco.set_mjcb_control(None)


@kernel(nt.int64(nt.int64[::1], nt.float64[::1], nt.int64))
def boundary(c, f, j):
    """Between the periods j - 1 and j of a piece (f = (t0, control_dt)): for j > 0, row
    j n_sub recorded (the state period j - 1 ended in) and the warning counters checked
    (a change of a fatal one: DIVERGED, period j - 1 not done; of another: ``seen``
    moves; a period whose callback did not run all its steps: LOST); then, for j <
    count, period j begun (outside the reduced model's domain: DOMAIN, before the law),
    ``c[STEP]`` = 0 and ``c[ROW]`` = j n_sub. COMPLETED otherwise."""
    n_sub = c[N_SUB]
    qpos, qvel, act = _vec(c, QPOS, NQ), _vec(c, QVEL, NV), _vec(c, ACT, NA)
    r = j * n_sub
    if j > 0:
        carray(_f8(c[Q]), (c[ROWS], c[NQ]))[r] = qpos
        carray(_f8(c[V]), (c[ROWS], c[NV]))[r] = qvel
        carray(_f8(c[A]), (c[ROWS], c[NA]))[r] = act
        nw, stride = c[NW], c[WARN_STRIDE]
        warnings = carray(_i4(c[WARNINGS]), (nw * stride,))
        seen, fatal = carray(_i4(c[SEEN]), (nw,)), carray(_b1(c[FATAL]), (nw,))
        for w in range(nw):
            now = warnings[w * stride]
            if now != seen[w]:
                if fatal[w]:
                    return DIVERGED
                seen[w] = now
        if (c[PER_STEP] != 0 or n_sub > 1) and c[STEP] < n_sub:
            return LOST
    if j == c[COUNT]:
        return COMPLETED
    x = _vec(c, X, N_X)
    as_read(c[READ_C], c[READ_J])(qpos, qvel, _vec(c, AP, N_AP), x)
    if as_domain(c[DOMAIN_C], c[DOMAIN_J])(x, _vec(c, DP, N_DP)) != 0:
        return DOMAIN
    u = carray(_f8(c[U]), (c[COUNT], c[N_U]))[j]
    g = carray(_f8(c[G]), (c[COUNT], c[N_G]))[j]
    parts = carray(_i8(c[PARTS]), (c[N_PARTS],))
    law = as_law(c[LAW_C], c[LAW_J])
    law(f[0] + f[1] * (c[K0] + j), x, _vec(c, P, N_P), _vec(c, Z, N_Z), u, g, parts)
    ctrl = _vec(c, CTRL, NU)
    d = carray(_f8(c[D]), (c[COUNT], c[N_D]))[j]
    as_write(c[WRITE_C], c[WRITE_J])(u, d, _vec(c, AP, N_AP), ctrl, _vec(c, QFRC, NV))
    carray(_f8(c[C]), (c[COUNT], c[NU]))[j] = ctrl
    carray(_f8(c[W]), (c[COUNT], c[NV]))[j] = _vec(c, WARM, NV)
    c[STEP] = 0
    c[ROW] = r
    return COMPLETED


class Context:
    """The int64 context vector of one piece (:data:`_FIELDS`), holding the arrays whose
    addresses it lists (alive as long as the context is)."""

    def __init__(self, **fields) -> None:
        self.vector = np.zeros(N_FIELDS, dtype=np.int64)
        self._keep = []
        for name, value in fields.items():
            if isinstance(value, np.ndarray):
                if name != "warnings" and not value.flags.c_contiguous:
                    raise ValueError(f"{name} must be C-contiguous")
                self._keep.append(value)
                value = value.ctypes.data
            self.vector[_I[name]] = int(value)
