"""The MuJoCo backend's compiled control periods, one way for every model.

A run's arrays (MjData's views, the law's and the adapter's parameters and state, the
recording) reach the kernels as one int64 context vector of addresses and sizes
(:class:`Context`): no argument is converted at a call, and a C callback's signature
carries nothing else. Between two control periods, :func:`boundary` records the state the
last period ended in, checks MuJoCo's warning counters for that period, then begins the
next one: state read, the reduced model's domain, the law, the ctrl write, the period's
``ctrl`` and ``qacc_warmstart`` rows. The physics steps of a period are taken one of two
ways:

- by address (:func:`by_address`): the whole loop compiled, ``mj_step`` of libmujoco
  called by its address, each step recorded after it (and the step forces applied
  before it); only for a model whose step cannot raise ``mju_error``
  (``sim.backends.mujoco.steps_safely``), since outside the bindings MuJoCo would end the
  process;
- by the bindings (``sim.backends.mujoco``): one ``mujoco.mj_step(model, data, n_sub)`` a
  period from Python, where an ``mju_error`` raises ``mujoco.FatalError``, with the steps
  after a period's first recorded (and step forces applied) from inside ``mj_step`` by a
  native ``mjcb_control`` (:mod:`sim.backends.callback`).

Either way the arithmetic and MuJoCo's calls are the interpreted loop's, and so are the
bits.
"""

from __future__ import annotations

import numpy as np
from numba import carray, njit
from numba import types as nt
from numba.extending import intrinsic

from osmc.kernels import (
    as_domain,
    as_forces,
    as_law,
    as_read,
    as_step,
    as_write,
    data_address,
    kernel,
)

__all__ = [
    "COMPLETED", "DIVERGED", "DOMAIN", "LOST", "Context", "boundary", "by_address", "record",
]  # fmt: skip

COMPLETED, DIVERGED, DOMAIN, LOST = 0, 1, 2, 3  # how :func:`boundary` ended

# The context vector: each name an index (an address, a size or a counter).
_FIELDS = (
    "step", "n_sub", "row", "per_step", "callback", "count", "rows", "nw", "warn_stride", "k0",
    "qpos", "nq", "qvel", "nv", "act", "na", "ctrl", "nu", "qfrc", "xfrc", "nxfrc",
    "warm", "warnings", "seen", "fatal",
    "Q", "V", "A", "W", "C", "U", "n_u", "G", "n_g", "D", "n_d", "x", "n_x", "xs", "T",
    "f", "lo", "hi",
    "law_c", "law_j", "parts", "n_parts", "p", "n_p", "z", "n_z",
    "read_c", "read_j", "write_c", "write_j", "forces_c", "forces_j", "ap", "n_ap",
    "domain_c", "domain_j", "dp", "n_dp",
)  # fmt: skip
_I = {name: i for i, name in enumerate(_FIELDS)}
N_FIELDS = len(_FIELDS)
(STEP, N_SUB, ROW, PER_STEP, CALLBACK, COUNT, ROWS, NW, WARN_STRIDE, K0, QPOS, NQ, QVEL,
 NV, ACT, NA, CTRL, NU, QFRC, XFRC, NXFRC, WARM, WARNINGS, SEEN, FATAL, Q, V, A, W, C, U,
 N_U, G, N_G, D, N_D, X, N_X, XS, T, F, LO, HI, LAW_C, LAW_J, PARTS, N_PARTS, P, N_P, Z,
 N_Z, READ_C, READ_J, WRITE_C, WRITE_J, FORCES_C, FORCES_J, AP, N_AP, DOMAIN_C, DOMAIN_J,
 DP, N_DP) = (
    range(N_FIELDS)
)  # fmt: skip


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


@njit(cache=True, inline="always")
def _vec(c, k, n):
    """The float64 vector at address c[k] of c[n] values."""
    return carray(_f8(c[k]), (c[n],))


@kernel(nt.void(nt.int64[::1], nt.int64), inline=True, runtime=True)
def record(c, r):
    """Row r of the recording: the time, MjData's qpos, qvel and act, and the reduced state
    the adapter reads from them (the same read as the law's at a period's start). The time
    of physics step i of the run is t0 + timestep i, f = (t0, control_dt, timestep)."""
    f = carray(_f8(c[F]), (3,))
    carray(_f8(c[T]), (c[ROWS],))[r] = f[0] + f[2] * (c[K0] * c[N_SUB] + r)
    qpos, qvel = _vec(c, QPOS, NQ), _vec(c, QVEL, NV)
    carray(_f8(c[Q]), (c[ROWS], c[NQ]))[r] = qpos
    carray(_f8(c[V]), (c[ROWS], c[NV]))[r] = qvel
    carray(_f8(c[A]), (c[ROWS], c[NA]))[r] = _vec(c, ACT, NA)
    xs = carray(_f8(c[XS]), (c[ROWS], c[N_X]))
    as_read(c[READ_C], c[READ_J])(qpos, qvel, _vec(c, AP, N_AP), xs[r])


@kernel(nt.int64(nt.int64[::1], nt.int64), inline=True, runtime=True)
def boundary(c, j):
    """Between the periods j - 1 and j of a piece: row j n_sub
    recorded (:func:`record`: the state period j - 1 ended in); for j > 0, the warning
    counters checked
    (a change of a fatal one: DIVERGED, period j - 1 not done; of another: ``seen``
    moves; a period whose steps the callback did not all see: LOST); then, for j <
    count, period j begun (outside the reduced model's domain: DOMAIN, before the law),
    ``c[STEP]`` = 0 and ``c[ROW]`` = j n_sub. COMPLETED otherwise."""
    n_sub = c[N_SUB]
    r = j * n_sub
    record(c, r)  # (row 0: the values the piece began with, again)
    if j > 0:
        nw, stride = c[NW], c[WARN_STRIDE]
        warnings = carray(_i4(c[WARNINGS]), (nw * stride,))
        seen, fatal = carray(_i4(c[SEEN]), (nw,)), carray(_b1(c[FATAL]), (nw,))
        for w in range(nw):
            now = warnings[w * stride]
            if now != seen[w]:
                if fatal[w]:
                    return DIVERGED
                seen[w] = now
        if c[CALLBACK] != 0 and c[STEP] < n_sub:
            return LOST
    if j == c[COUNT]:
        return COMPLETED
    x, read = _vec(c, X, N_X), carray(_f8(c[XS]), (c[ROWS], c[N_X]))[r]
    for i in range(x.shape[0]):
        x[i] = read[i]  # the law's own vector (the row stays as read)
    if c[DOMAIN_C] != 0 and as_domain(c[DOMAIN_C], c[DOMAIN_J])(x, _vec(c, DP, N_DP)) != 0:
        return DOMAIN  # (DOMAIN_C 0: valid everywhere, no call)
    u = carray(_f8(c[U]), (c[COUNT], c[N_U]))[j]
    g = carray(_f8(c[G]), (c[COUNT], c[N_G]))[j]
    parts = carray(_i8(c[PARTS]), (c[N_PARTS],))
    law = as_law(c[LAW_C], c[LAW_J])
    f = carray(_f8(c[F]), (3,))
    law(f[0] + f[1] * (c[K0] + j), x, _vec(c, P, N_P), _vec(c, Z, N_Z), u, g, parts)
    ctrl = _vec(c, CTRL, NU)
    d = carray(_f8(c[D]), (c[COUNT], c[N_D]))[j]
    as_write(c[WRITE_C], c[WRITE_J])(u, d, _vec(c, AP, N_AP), ctrl, _vec(c, QFRC, NV))
    # ctrl as MuJoCo applies it: clamped to [lo, hi] (-inf and inf where unlimited), a NaN
    # left as it is, a value on a bound kept with its sign of zero (numpy's clip, too)
    applied, lo, hi = carray(_f8(c[C]), (c[COUNT], c[NU]))[j], _vec(c, LO, NU), _vec(c, HI, NU)
    for i in range(ctrl.shape[0]):
        v = ctrl[i]
        if v < lo[i]:
            v = lo[i]
        elif v > hi[i]:
            v = hi[i]
        applied[i] = v
    carray(_f8(c[W]), (c[COUNT], c[NV]))[j] = _vec(c, WARM, NV)
    c[STEP] = 0
    c[ROW] = r
    return COMPLETED


@kernel(nt.UniTuple(nt.int64, 2)(nt.int64[::1], nt.int64[::1], nt.int64, nt.int64, nt.int64,
        nt.int64), runtime=True)  # fmt: skip
def by_address(c, step_at, model, data, j0, count):
    """Control periods j0 .. j0 + count - 1 of a piece, each begun by :func:`boundary`,
    its steps by libmujoco's ``mj_step`` at ``step_at`` (each after the step forces), the
    steps after its first recorded. Returns (the period :func:`boundary` stopped at, how;
    or j0 + count, COMPLETED): the caller's :func:`boundary` of the piece's end then
    records its last row and checks its last period."""
    step = as_step(step_at[0], step_at[1])
    n_sub = c[N_SUB]
    qpos, qvel = _vec(c, QPOS, NQ), _vec(c, QVEL, NV)
    for j in range(j0, j0 + count):
        ended = boundary(c, j)
        if ended != COMPLETED:
            return j, ended
        for i in range(n_sub):
            if c[PER_STEP] != 0:
                forces = as_forces(c[FORCES_C], c[FORCES_J])
                forces(qpos, qvel, _vec(c, CTRL, NU), _vec(c, AP, N_AP), _vec(c, XFRC, NXFRC))
            step(model, data)
            if i < n_sub - 1:
                record(c, j * n_sub + i + 1)
    return j0 + count, COMPLETED


def _address_of(name: str, value: np.ndarray) -> int:
    """The address of ``value``, an array of a type the kernels read
    (``osmc.kernels.data_address``), C-contiguous (but for MjData's warning counters, an
    int32 vector read with its stride)."""
    got = data_address(value)
    if got is None or (name != "warnings" and not value.flags.c_contiguous):
        raise ValueError(
            f"{name} must be a C-contiguous float64 vector or matrix, or an int64, int32 or "
            f"bool vector, got {value.dtype} of shape {value.shape}"
            f"{'' if value.flags.c_contiguous else ', not C-contiguous'}"
        )
    return got


class Context:
    """The int64 context vector of a run (:data:`_FIELDS`), holding the arrays whose
    addresses it lists (alive as long as the context is). ``piece(**arrays)`` points it at
    the next piece's recording arrays."""

    def __init__(self, **fields) -> None:
        self.vector = np.zeros(N_FIELDS, dtype=np.int64)
        self._keep: dict[str, np.ndarray] = {}
        self.piece(**fields)
        self._own = frozenset(self._keep)  # the arrays it was made with

    def release(self) -> None:
        """Forget the arrays set since it was made (a run's law and recording: a context
        kept with its MjData would otherwise keep the last run's rows alive), their
        addresses zeroed."""
        for name in [n for n in self._keep if n not in self._own]:
            del self._keep[name]
            self.vector[_I[name]] = 0

    def __getitem__(self, name: str) -> np.ndarray:
        """The array the vector points at as ``name``."""
        return self._keep[name]

    def piece(self, **fields) -> np.ndarray:
        """Set ``fields`` (arrays by their address, numbers as they are); the vector."""
        vector, keep = self.vector, self._keep
        for name, value in fields.items():
            if isinstance(value, np.ndarray):
                keep[name] = value
                value = _address_of(name, value)
            vector[_I[name]] = value
        return vector
