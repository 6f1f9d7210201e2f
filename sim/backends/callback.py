"""The native ``mjcb_control`` that records a control period's inner physics steps.

Where MuJoCo must step a model itself (``sim.backends.periods``: by the bindings, one
``mujoco.mj_step(model, data, n_sub)`` a period), the steps after a period's first are
recorded, and an adapter's step forces applied before every step, by :func:`on_step`,
which the callback :data:`_CONTROL` (a numba ``cfunc``) calls from inside ``mj_step``: it
runs after the velocity stage and before the actuators read ``ctrl``, so the arithmetic and
MuJoCo's calls are the interpreted loop's.

``mjcb_control`` is MuJoCo's one global: the callback is installed while some run uses it
(counted under a lock) and finds its run by the MjData it is called with, in a table of
(MjData address, context address) slots; an MjData not in the table (another thread's run,
a dm_control physics) is left alone. A run needing it is refused where another
``mjcb_control`` is set, and where the integrator is RK4 (which calls the callback at every
stage of a step).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

import llvmlite.binding as llvm
import mujoco
import numpy as np
from llvmlite import ir
from numba import carray, cfunc
from numba import types as nt
from numba.core import cgutils
from numba.extending import intrinsic

from osmc.kernels import as_forces, kernel
from sim.backends.periods import (
    AP,
    CTRL,
    FORCES_C,
    FORCES_J,
    N_AP,
    N_FIELDS,
    N_SUB,
    NQ,
    NU,
    NV,
    NXFRC,
    PER_STEP,
    QPOS,
    QVEL,
    ROW,
    STEP,
    XFRC,
    _i8,
    _vec,
    record,
)  # fmt: skip

__all__ = ["callback_usable", "is_ours", "on_step", "registered"]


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


@kernel(nt.void(nt.int64), runtime=True)
def on_step(context):
    """One physics step of a period, from inside ``mj_step`` (the context at ``context``):
    the state after the period's previous step recorded (``record``, the row of the
    step's index), then the step forces. A step's second call (MuJoCo's reset of a bad
    acceleration runs the forward pass again) records nothing past the period."""
    c = carray(_i8(context), (N_FIELDS,))
    i = c[STEP]
    c[STEP] = i + 1
    if 0 < i < c[N_SUB]:
        record(c, c[ROW] + i)
    if c[PER_STEP] != 0:
        forces = as_forces(c[FORCES_C], c[FORCES_J])
        qpos, qvel = _vec(c, QPOS, NQ), _vec(c, QVEL, NV)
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
    """Whether ``callback`` (what ``mujoco.get_mjcb_control`` returned) is this one."""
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
