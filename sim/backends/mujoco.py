"""The MuJoCo backend: the MJCF twin stepped by MuJoCo, driven by the same controller.

At each control instant t_k the adapter reads the reduced state from MjData, the law
returns u_k, the disturbance d_k is sampled, the adapter writes ``ctrl`` and
``qfrc_applied``, and MuJoCo takes ``control_dt / timestep`` physics steps with both held
(a control period that is not a whole multiple of the timestep is an error, not a
rounding). Every physics step's qpos and qvel, and every period's ctrl, are recorded; the
reduced states, the applied (ctrlrange-clamped) controls and the rollout are assembled from
them after each piece.

NaN and MuJoCo's warnings (bad qacc/qvel/qpos/ctrl, after which MuJoCo would silently
reset the state and carry on) stop the run at once with a RolloutError naming the time and
state, holding everything recorded up to the period before; so does an ``mju_error``
(``mujoco.FatalError``, e.g. an arena too small for the contacts).

Two loops run a control period, with the same arithmetic (the same floats in, the same
calls of MuJoCo, so the same bits out):

- compiled (:mod:`sim.backends.periods`), where the law, the adapter and the plant have
  kernels (:mod:`osmc.kernels`): state read, law, ctrl write, the adapter's step forces
  and the recording into arrays made once a piece run in machine code without the GIL.
  The physics steps are libmujoco's ``mj_step`` called by address, the whole loop
  compiled and back in Python every 1000 periods (Ctrl-C, progress) and at the end of
  each piece, for a model whose step cannot raise an ``mju_error`` (outside the bindings
  MuJoCo would end the process): no constraint (no contact, limit, equality or friction
  loss: ``nefc = 0`` at every state, so a step's stack and arena use is the same at every
  state), no plugin, no flex, no actuator activation, no global callback, after one step
  through the bindings has been seen to fit (:func:`steps_safely`). Every other model
  (the car: contacts) is stepped by the bindings, one ``mujoco.mj_step(model, data,
  n_sub)`` a control period (an ``mju_error`` raises ``mujoco.FatalError``), with the
  steps inside a period recorded by a native ``mjcb_control`` (:mod:`sim.backends.callback`;
  not with an RK4 integrator or another ``mjcb_control`` where the callback is needed:
  several steps a period, or step forces).
- interpreted: every other run (a law written in Python): the same period, each call from
  Python, ``mujoco.mj_step`` through the bindings.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import sys
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from osmc.controllers.base import Controller, LawKernel, check_period
from osmc.disturbances import Disturbance, ZeroDisturbance
from osmc.kernels import (
    entry,
    no_forces,
)
from osmc.rollout import Rollout, RolloutError, Status, collect, stack_rows
from osmc.simulate import piece_periods, whole_multiple
from osmc.systems.base import ContinuousPlant, check_vector
from sim.adapters.base import Adapter, AdapterKernel
from sim.backends import periods

__all__ = ["FATAL_WARNINGS", "chunks", "run", "run_chunks", "simulate", "steps_safely"]

FATAL_WARNINGS = tuple(
    int(mujoco.mjtWarning.__members__[name])
    for name in ("mjWARN_BADQACC", "mjWARN_BADQVEL", "mjWARN_BADQPOS", "mjWARN_BADCTRL")
)


_CONSTRAINED: dict[int, tuple[mujoco.MjModel, bool]] = {}


def uses_constraint_solver(model: mujoco.MjModel) -> bool:
    """:func:`_uses_constraint_solver`, remembered per model (a model is not changed after
    it is compiled here)."""
    known = _CONSTRAINED.get(id(model))
    if known is not None and known[0] is model:
        return known[1]
    if len(_CONSTRAINED) >= 64:
        _CONSTRAINED.clear()
    answer = _uses_constraint_solver(model)
    _CONSTRAINED[id(model)] = (model, answer)
    return answer


def _uses_constraint_solver(model: mujoco.MjModel) -> bool:
    """Whether MuJoCo's constraint solver can run for ``model`` (equalities, explicit
    contact pairs, joint or tendon limits, friction loss, or two geoms of different bodies
    that may collide), so that a step depends on ``qacc_warmstart``."""
    disabled = int(model.opt.disableflags)
    if disabled & int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT):
        return False
    if (
        model.neq
        or model.npair
        or model.jnt_limited.any()
        or model.tendon_limited.any()
        or (model.dof_frictionloss > 0).any()
        or (model.tendon_frictionloss > 0).any()
    ):
        return True
    if disabled & int(mujoco.mjtDisableBit.mjDSBL_CONTACT):
        return False
    ct, ca, body = model.geom_contype, model.geom_conaffinity, model.geom_bodyid
    may = ((ct[:, None] & ca[None, :]) | (ca[:, None] & ct[None, :])) != 0
    return bool(np.any(may & (body[:, None] != body[None, :])))


class _DataPool:
    """MjData per model and thread, reused: building one costs ~0.65 ms (as much as 60
    physics steps), ``mj_resetData`` 5 us (it restores every field a new MjData has: state,
    warnings, time). A data held by an unfinished run (a suspended ``chunks`` generator) is
    not handed out again: a second run of the same model gets its own. Each data comes with
    the compiled loop's context vector pointed at its arrays (:class:`periods.Context`,
    made by the first compiled run on it, or None), since those addresses live as long as
    the data."""

    def __init__(self) -> None:
        self.local = threading.local()

    def take(self, model: mujoco.MjModel) -> tuple[mujoco.MjData, periods.Context | None]:
        free = getattr(self.local, "free", None)
        if free is None:
            free = self.local.free = {}
        entry = free.pop(id(model), None)
        if entry is not None and entry[0] is model:
            mujoco.mj_resetData(model, entry[1])
            return entry[1], entry[2]
        return mujoco.MjData(model), None

    def give_back(self, model, data, context: periods.Context | None) -> None:
        free = self.local.free
        if len(free) >= 8:
            free.clear()
        free[id(model)] = (model, data, context)


_POOL = _DataPool()


def _mj_step_address() -> np.ndarray | None:
    """libmujoco's ``mj_step`` (the library the bindings loaded) as a kernel address, or
    None where the library file is not found beside the bindings."""
    folder = Path(mujoco.__file__).parent
    found = sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib"))
    found += sorted(folder.glob("mujoco.dll"))
    if not found:
        return None
    step = ctypes.CDLL(str(found[0])).mj_step
    return np.array([ctypes.cast(step, ctypes.c_void_p).value, 0], dtype=np.int64)


_MJ_STEP = _mj_step_address()  # (C address, 0): called as a C function


_SAFE: dict[int, mujoco.MjModel] = {}


def _callback():
    """:mod:`sim.backends.callback`, imported by the first run that needs it (its callback
    costs ~0.1 s to load)."""
    from sim.backends import callback

    return callback


def _ours(callback) -> bool:
    """Whether ``callback`` is the compiled periods' own (which acts on its runs only)."""
    module = sys.modules.get("sim.backends.callback")
    return module is not None and module.is_ours(callback)


def steps_safely(model: mujoco.MjModel) -> bool:
    """Whether ``mj_step`` of ``model`` can be called outside the bindings: no ``mju_error``
    is possible (the module docstring's conditions), checked once per model by one step of
    a fresh MjData through the bindings. A model whose first step already fails is not safe
    (its run takes the interpreted loop, which reports MuJoCo's error)."""
    callbacks = ("control", "passive", "act_bias", "act_dyn", "act_gain", "sensor")
    for name in callbacks:  # set at any time: asked at every run
        callback = getattr(mujoco, f"get_mjcb_{name}")()
        if callback is not None and not _ours(callback):
            return False  # (the compiled periods' callback leaves other runs' data alone)
    if _SAFE.get(id(model)) is model:
        return True
    if _MJ_STEP is None or uses_constraint_solver(model) or model.nplugin or model.nflex:
        return False
    try:
        mujoco.mj_step(model, mujoco.MjData(model))
    except mujoco.FatalError:
        return False
    if len(_SAFE) >= 64:
        _SAFE.clear()
    _SAFE[id(model)] = model
    return True


_COMPLETED, _DIVERGED, _DOMAIN = periods.COMPLETED, periods.DIVERGED, periods.DOMAIN
_FAILED = 4  # how a compiled piece ended: those, or failed
_STRIDE = 1000
"""Control periods per call of the compiled loop (between calls: Ctrl-C, progress)."""


def _frozen(a: np.ndarray) -> np.ndarray:
    """``a``, made read-only with every array it is a view of (the piece is done)."""
    b = a
    while isinstance(b, np.ndarray):
        b.setflags(write=False)
        b = b.base
    return a


class _Run:
    """What every piece of one run shares: the model, its MjData, the adapter, the law and
    the names, and how a piece is assembled from what a loop recorded."""

    def __init__(
        self, model, data, adapter, controller, plant, *, n_sub, control_dt, t0, meta, context
    ) -> None:
        self.model, self.data, self.adapter, self.controller = model, data, adapter, controller
        self.plant, self.n_sub, self.control_dt, self.t0 = plant, n_sub, control_dt, t0
        self.meta, self.context = meta, context
        self.timestep = float(model.opt.timestep)
        self.record_act, self.record_warm = model.na > 0, uses_constraint_solver(model)

    def piece(self, k_start, n_done, qp, qv, applied, u, d, g, act=None, warm=None,
              states=None, times=None, status=Status.COMPLETED, message="") -> Rollout:  # fmt: skip
        """The piece of the first ``n_done`` physics steps from control period ``k_start``:
        ``qp``, ``qv`` (and ``act``, and the reduced ``states`` the compiled loop read
        from them, and the ``times``) with at least n_done + 1 rows, the ``applied`` ctrl
        (clamped to the ctrlrange: :func:`_bounds`), ``u``, ``d``, ``g`` (and ``warm``) one
        row per control period touched."""
        n_sub, plant = self.n_sub, self.plant
        i0 = k_start * n_sub  # physics steps before the piece
        k_done = -(-n_done // n_sub)  # control periods touched
        idx = np.arange(n_done) // n_sub if n_sub > 1 else None
        qp, qv = qp[: n_done + 1], qv[: n_done + 1]

        def held(rows: np.ndarray) -> np.ndarray:
            rows = rows[:k_done]
            return rows[idx] if n_sub > 1 else rows

        channels = {"qpos": qp, "qvel": qv, "ctrl_applied": held(applied)}
        channels["control_index"] = (
            (idx + k_start).astype(float) if n_sub > 1
            else np.arange(k_start, k_start + n_done, dtype=float)
        )  # fmt: skip
        if self.record_act:
            channels["act"] = act[: n_done + 1]
        if self.record_warm:
            channels["qacc_warmstart"] = warm[:k_done]
        # Frozen, with the arrays they are views of: the rollout keeps them without a copy.
        t = _frozen(
            times[: n_done + 1]
            if times is not None
            else self.t0 + self.timestep * np.arange(i0, i0 + n_done + 1)
        )
        x = (
            states[: n_done + 1]
            if states is not None
            else self.adapter.states_from(qp, qv).reshape(n_done + 1, plant.n_states)
        )
        x = _frozen(x)
        return Rollout(
            t=t,
            x=x,
            u=_frozen(held(u)),
            d=_frozen(held(d)),
            diagnostics=_frozen(held(g)),
            state_names=plant.state_names,
            input_names=plant.input_names,
            disturbance_names=plant.disturbance_names,
            diagnostic_names=self.controller.diagnostic_names,
            status=status,
            message=message,
            metadata=self.meta,
            channels=channels,
        )

    def state_at(self, qp: np.ndarray, qv: np.ndarray) -> list[float]:
        return self.adapter.state_from(qp, qv)


def simulate(
    model: mujoco.MjModel, adapter: Adapter, controller: Controller, x0, **options
) -> Rollout:
    """The whole run of :func:`chunks` as one rollout (one interval per physics step).

    Raises RolloutError with the rollout of everything recorded when the run stops early."""
    return collect(chunks(model, adapter, controller, x0, **options))


def chunks(
    model: mujoco.MjModel,
    adapter: Adapter,
    controller: Controller,
    x0: Sequence[float],
    *,
    duration: float,
    control_dt: float,
    disturbance: Disturbance | None = None,
    t0: float = 0.0,
    plant: Any,
    metadata: Mapping[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
    chunk_periods: int | None = None,
) -> Iterator[Rollout]:
    """Run ``controller`` on the twin, yielding the run in pieces of ``chunk_periods``
    control periods (all of it in one piece when None); :func:`osmc.rollout.join` of the
    pieces is the rollout of the run, with one interval per physics step. The arguments are
    checked here, before the first piece is asked for.

    ``plant`` is the reduced model the adapter reports the state of (its names, and its
    ``domain_violation``, checked every control period as the analytic backend does).

    ``u``, ``d`` and ``diagnostics`` are the values held over each physics step (repeated
    across the substeps of a control period); ``channels`` holds ``qpos``, ``qvel`` (N+1
    rows) and ``ctrl_applied`` (N rows, after ctrlrange clamping) and ``control_index``
    (the control period of the run each physics step belongs to); for a model with actuator
    activations ``act`` (N+1 rows), and for one whose constraint solver can run
    (:func:`uses_constraint_solver`) ``qacc_warmstart`` at the start of each control period
    (one row per period): with qpos and qvel, the whole integration state, so that a log
    re-steps bit for bit. ``progress(fraction)`` is called every 1000 control periods.

    A run that stops early (a MuJoCo warning or error, NaN, the reduced model's domain
    left, the law raising, KeyboardInterrupt) raises RolloutError from the generator,
    holding the piece from the last one yielded up to the stop (whole control periods).
    """
    check_period(controller, control_dt)
    timestep = float(model.opt.timestep)
    n_sub = whole_multiple("control_dt", control_dt, timestep, "timestep")
    n_ctrl = whole_multiple("duration", duration, control_dt, "control_dt")
    x0 = check_vector("x0", x0, len(plant.state_names))
    disturbance = (
        disturbance
        if disturbance is not None
        else ZeroDisturbance(n_channels=len(plant.disturbance_names))
    )
    if disturbance.sample_time is not None:
        whole_multiple("disturbance.sample_time", disturbance.sample_time, control_dt, "control_dt")
    chunk_periods = piece_periods(chunk_periods, n_ctrl)
    meta = {
        "backend": "mujoco",
        "controller": type(controller).__name__,
        "control_dt": control_dt,
        "timestep": timestep,
        "integrator": mujoco.mjtIntegrator(model.opt.integrator).name,
        **(metadata or {}),
    }
    law, kernels = controller.compiled(), adapter.compiled()
    compiled = (
        law is not None
        and kernels is not None
        and plant.compiled_domain() is not None
        and not disturbance.state_dependent
        and (not adapter.has_step_forces or kernels.forces is not no_forces)
    )
    loop = _interpreted_chunks
    if compiled and model.na == 0 and steps_safely(model):
        loop = functools.partial(_compiled_chunks, by_address=True)
    elif compiled and (
        (n_sub == 1 and not adapter.has_step_forces) or _callback().callback_usable(model)
    ):
        loop = functools.partial(_compiled_chunks, by_address=False)
    return _pieces(
        loop,
        model,
        adapter,
        controller,
        x0,
        law=law,
        kernels=kernels,
        n_ctrl=n_ctrl,
        n_sub=n_sub,
        control_dt=control_dt,
        disturbance=disturbance,
        t0=t0,
        plant=plant,
        meta=meta,
        progress=progress,
        chunk_periods=chunk_periods,
    )


def _pieces(loop, model, adapter, controller, x0, *, n_sub, control_dt, t0, plant, meta,
            **options) -> Iterator[Rollout]:  # fmt: skip
    """The run's MjData (from the pool, given back when the run ends), set to x0; the
    pieces of ``loop``."""
    data, context = _POOL.take(model)
    ctx = None
    try:
        data.time = t0
        adapter.set_state(data, x0.tolist())
        mujoco.mj_forward(model, data)
        controller.reset(adapter.state(data), t0)
        ctx = _Run(model, data, adapter, controller, plant, n_sub=n_sub, control_dt=control_dt,
                   t0=t0, meta=meta, context=context)  # fmt: skip
        yield from loop(ctx, **options)
    finally:
        if ctx is not None and ctx.context is not None:
            ctx.context.release()  # the run's rows stay with its rollout only
        _POOL.give_back(model, data, context if ctx is None else ctx.context)


def _bounds(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Each ctrl's bounds as MuJoCo clamps it: its ctrlrange where limited, -inf and inf
    (which leave every value, NaN included) where not."""
    limited = model.actuator_ctrllimited.astype(bool)
    lo = np.where(limited, model.actuator_ctrlrange[:, 0], -np.inf)
    return lo, np.where(limited, model.actuator_ctrlrange[:, 1], np.inf)


def _data_context(model: mujoco.MjModel, data: mujoco.MjData) -> periods.Context:
    """The context vector pointed at ``data``'s arrays (and the model's ctrl bounds: -inf
    and inf where a ctrl is unlimited), kept with the data in the pool."""
    warnings, xfrc = data.warning.number, data.xfrc_applied.reshape(-1)
    fatal = np.zeros(len(warnings), dtype=bool)
    fatal[list(FATAL_WARNINGS)] = True
    lo, hi = _bounds(model)
    return periods.Context(
        nw=len(warnings),
        warn_stride=warnings.strides[0] // warnings.itemsize,
        warnings=warnings,
        seen=np.zeros(len(warnings), dtype=np.int32),
        fatal=fatal,
        qpos=data.qpos,
        nq=model.nq,
        qvel=data.qvel,
        nv=model.nv,
        act=data.act,
        na=model.na,
        ctrl=data.ctrl,
        nu=model.nu,
        qfrc=data.qfrc_applied,
        xfrc=xfrc,
        nxfrc=len(xfrc),
        warm=data.qacc_warmstart,
        lo=lo,
        hi=hi,
    )


def _compiled_chunks(
    ctx: _Run, *, law: LawKernel, kernels: AdapterKernel, n_ctrl, disturbance, progress,
    chunk_periods, by_address: bool,
) -> Iterator[Rollout]:  # fmt: skip
    """The compiled periods (:mod:`sim.backends.periods`), stepped by address (the whole
    loop compiled, returning to Python every 1000 periods) or by the bindings (one
    ``mj_step(model, data, n_sub)`` a period, the inner steps recorded by the callback of
    :mod:`sim.backends.callback` where a period has several or step forces)."""
    model, data, n_sub = ctx.model, ctx.data, ctx.n_sub
    nq, nv, na, nu = model.nq, model.nv, model.na, model.nu
    n_x, n_u, n_d = ctx.plant.n_states, ctx.plant.n_inputs, ctx.plant.n_disturbances
    n_g = len(ctx.controller.diagnostic_names)
    per_step = ctx.adapter.has_step_forces
    callback = not by_address and (n_sub > 1 or per_step)
    domain = ctx.plant.compiled_domain()
    if ctx.context is None:  # the first compiled run on this MjData: its arrays
        ctx.context = _data_context(model, data)
    context = ctx.context
    context["seen"][:] = data.warning.number  # the counters the run begins with
    law_at, read_at, write_at = law.address, kernels.read_address, kernels.write_address
    forces_at, domain_at = kernels.forces_address, domain.address
    context.piece(
        n_sub=n_sub,
        per_step=int(per_step),
        callback=int(callback),
        f=np.array([ctx.t0, ctx.control_dt, ctx.timestep]),
        x=np.empty(n_x),
        n_x=n_x,
        n_u=n_u,
        n_g=n_g,
        n_d=n_d,
        law_c=law_at[0],
        law_j=law_at[1],
        parts=law.parts,
        n_parts=len(law.parts),
        p=law.p,
        n_p=len(law.p),
        z=law.z,
        n_z=len(law.z),
        read_c=read_at[0],
        read_j=read_at[1],
        write_c=write_at[0],
        write_j=write_at[1],
        forces_c=forces_at[0],
        forces_j=forces_at[1],
        ap=kernels.p,
        n_ap=len(kernels.p),
        domain_c=domain_at[0],
        domain_j=domain_at[1],
        dp=domain.p,
        n_dp=len(domain.p),
    )  # fmt: skip (and the piece's arrays, below)
    boundary, record, step = entry(periods.boundary), entry(periods.record), mujoco.mj_step
    compiled_loop = entry(periods.by_address)
    registered = _callback().registered if callback else None
    for k_start in range(0, n_ctrl, chunk_periods):
        count = min(chunk_periods, n_ctrl - k_start)
        times = ctx.t0 + ctx.control_dt * np.arange(k_start, k_start + count)
        D = np.ascontiguousarray(disturbance.schedule_array(times), dtype=float)
        D = D.reshape(count, n_d)
        rows = count * n_sub + 1
        Q, V, A = np.empty((rows, nq)), np.empty((rows, nv)), np.empty((rows, na))
        C, U, G = np.empty((count, nu)), np.empty((count, n_u)), np.empty((count, n_g))
        W, XS, T = np.empty((count, nv)), np.empty((rows, n_x)), np.empty(rows)
        recorded = (Q, V, C, U, D, G, A, W, XS, T)
        c = context.piece(
            count=count, rows=rows, k0=k_start, Q=Q, V=V, A=A, W=W, C=C, U=U, G=G, D=D, xs=XS,
            T=T,
        )  # fmt: skip
        # Row 0 (the time, MjData's state and the reduced state the piece begins with)
        # recorded before the loop runs, which records it again: an interrupt before the
        # piece's first period keeps a piece of that one sample.
        record(c, 0)
        done, ended, why = 0, _COMPLETED, ""
        with registered(data, c) if callback else contextlib.nullcontext():
            try:
                if by_address:
                    while done < count and ended == _COMPLETED:
                        if progress is not None:
                            progress((k_start + done) / n_ctrl)
                        j, ended = compiled_loop(
                            c, _MJ_STEP, model._address, data._address, done,
                            min(_STRIDE, count - done),
                        )  # fmt: skip
                        done = j
                    if ended == _COMPLETED:  # the last period's row and warnings
                        ended = boundary(c, count)
                        j = count
                else:
                    for j in range(count + 1):
                        if progress is not None and j < count and not (k_start + j) % 1000:
                            progress((k_start + j) / n_ctrl)
                        ended = boundary(c, j)
                        if ended != _COMPLETED:
                            break
                        done = j
                        if j < count:
                            step(model, data, n_sub)
                if ended != _COMPLETED:
                    done = j if ended == _DOMAIN else j - 1  # (else: period j - 1 failed)
            except KeyboardInterrupt:
                raise _interrupted(ctx, k_start, done, recorded) from None
            except mujoco.FatalError as exc:
                tk = ctx.t0 + (k_start + done) * ctx.control_dt
                why = f"MuJoCo failed in the control period from t={tk:.6g} s: {exc}"
                ended = _FAILED
        if ended == periods.LOST:
            ended = _FAILED
            why = (
                "the control callback did not run every physics step (another mjcb_control "
                "was set during the run)"
            )
        if ended != _COMPLETED:
            raise _stopped(ctx, k_start, done, ended, recorded, why)
        yield ctx.piece(k_start, count * n_sub, *recorded)


def _stopped(ctx: _Run, k_start, done, ended, rows, why="") -> RolloutError:
    """The RolloutError of a compiled piece that ended ``ended`` (``_DOMAIN``,
    ``_DIVERGED``, or failed with the message ``why``) after ``done`` whole periods;
    ``rows`` = (Q, V, C, U, D, G[, A, W, the reduced states]), as :meth:`_Run.piece` takes them."""
    Q, V, U = rows[0], rows[1], rows[3]
    n = done * ctx.n_sub
    tk = ctx.t0 + (k_start + done) * ctx.control_dt
    x_now = ctx.state_at(Q[n], V[n])
    if ended == _DOMAIN:
        status = Status.DOMAIN
        why = (
            f"the state left the reduced model's domain at t={tk:.6g} s "
            f"({ctx.plant.domain_violation(x_now)}): x={x_now}"
        )
    elif ended == _DIVERGED:
        status = Status.DIVERGED
        why = (
            f"a MuJoCo warning (bad qacc/qvel/qpos/ctrl) in the control period "
            f"from t={tk:.6g} s (u={U[done].tolist()}); last good state x={x_now}"
        )
    else:
        status = Status.FAILED
    piece = ctx.piece(k_start, n, *rows, status=status, message=why)
    return RolloutError(why, piece, tk, np.array(x_now))


def _interrupted(ctx: _Run, k_start, done, rows) -> RolloutError:
    n = done * ctx.n_sub
    t = ctx.t0 + (k_start * ctx.n_sub + n) * ctx.timestep
    why = f"interrupted at t={t:.6g} s"
    piece = ctx.piece(k_start, n, *rows, status=Status.INTERRUPTED, message=why)
    return RolloutError(why, piece, t, np.array(ctx.state_at(rows[0][n], rows[1][n])))


def _interpreted_chunks(
    ctx: _Run, *, law, kernels, n_ctrl, disturbance, progress, chunk_periods
) -> Iterator[Rollout]:
    """The periods run from Python: a law written in Python, a model with contacts."""
    del law, kernels
    model, data, adapter, controller, plant = (
        ctx.model, ctx.data, ctx.adapter, ctx.controller, ctx.plant
    )  # fmt: skip
    n_sub, nq, nv, na = ctx.n_sub, model.nq, model.nv, model.na
    n_u, n_d, n_g = plant.n_inputs, plant.n_disturbances, len(controller.diagnostic_names)
    domain_violation = (
        plant.domain_violation
        if type(plant).domain_violation is not ContinuousPlant.domain_violation
        else None
    )
    # MjData's arrays as views bound once (each attribute lookup builds a new view).
    qpos, qvel, act, ctrl, warm = data.qpos, data.qvel, data.act, data.ctrl, data.qacc_warmstart
    counters = data.warning.number
    warned = counters.tolist()
    write = adapter.writer(data)
    step, before_step, per_step = mujoco.mj_step, adapter.before_step, adapter.has_step_forces
    lo, hi = _bounds(model)

    def clamp(rows: np.ndarray) -> np.ndarray:  # ctrl as MuJoCo applies it
        return np.clip(rows, lo, hi)

    for k_start in range(0, n_ctrl, chunk_periods):
        k_stop = min(k_start + chunk_periods, n_ctrl)
        count = k_stop - k_start
        Q, V = np.empty((count * n_sub + 1, nq)), np.empty((count * n_sub + 1, nv))
        A = np.empty((count * n_sub + 1, na))
        W = np.empty((count, nv))
        C = np.empty((count, model.nu))
        u_rows: list = []
        d_rows: list = []
        g_rows: list = []
        Q[0], V[0], A[0] = qpos, qvel, act
        times = [ctx.t0 + k * ctx.control_dt for k in range(k_start, k_stop)]
        schedule = None if disturbance.state_dependent else disturbance.schedule(times)
        i = 0  # physics steps of this piece

        def stop(
            n_done: int, status: Status, why: str, t: float, x, rec=(Q, V, A, W, C), k0=k_start,
            rows=(u_rows, d_rows, g_rows),
        ) -> RolloutError:  # fmt: skip
            q, v, a, w, c = rec
            n = len(rows[0])
            u, d, g = (stack_rows(r, m) for r, m in zip(rows, (n_u, n_d, n_g), strict=True))
            piece = ctx.piece(
                k0, n_done, q, v, clamp(c[:n]), u, d, g, a, w[:n], status=status, message=why
            )
            return RolloutError(why, piece, t, np.array(x))

        try:
            for j, tk in enumerate(times):
                k = k_start + j
                if progress is not None and not k % 1000:
                    progress(k / n_ctrl)
                x = adapter.state_from(qpos.tolist(), qvel.tolist())
                if domain_violation is not None:
                    why = domain_violation(x)
                    if why is not None:
                        why = (
                            f"the state left the reduced model's domain at t={tk:.6g} s "
                            f"({why}): x={x}"
                        )
                        raise stop(i, Status.DOMAIN, why, tk, x)
                try:
                    u, diag = controller(tk, x)
                    d = disturbance(tk, x) if schedule is None else schedule[j]
                except Exception as exc:
                    why = (
                        f"the controller raised at t={tk:.6g} s, x={x}: {type(exc).__name__}: {exc}"
                    )
                    raise stop(i, Status.FAILED, why, tk, x) from exc
                u_rows.append(u)
                d_rows.append(d)
                g_rows.append(diag)
                W[j] = warm
                write(u, d)
                C[j] = ctrl
                try:
                    for _ in range(n_sub):
                        if per_step:
                            before_step(data)
                        step(model, data)
                        i += 1
                        Q[i], V[i], A[i] = qpos, qvel, act
                except mujoco.FatalError as exc:
                    why = f"MuJoCo failed in the control period from t={tk:.6g} s: {exc}"
                    raise stop(j * n_sub, Status.FAILED, why, tk, x) from exc
                # With autoreset on, MuJoCo resets a state with bad qpos/qvel/qacc (and
                # zeroes a bad ctrl) and counts a warning: the counters are the complete
                # divergence test.
                now = counters.tolist()
                if now != warned:
                    if all(now[w] == warned[w] for w in FATAL_WARNINGS):
                        warned = now
                        continue
                    why = (
                        f"a MuJoCo warning (bad qacc/qvel/qpos/ctrl) in the control period "
                        f"from t={tk:.6g} s (u={list(u)}); last good state x={x}"
                    )
                    # Keep only the control periods before the failing one.
                    del u_rows[-1], d_rows[-1], g_rows[-1]
                    raise stop(j * n_sub, Status.DIVERGED, why, tk, x)
        except KeyboardInterrupt:
            done = min(i // n_sub, len(u_rows))  # whole control periods only
            del u_rows[done:], d_rows[done:], g_rows[done:]
            n = done * n_sub
            t = ctx.t0 + (k_start * n_sub + n) * ctx.timestep
            raise stop(n, Status.INTERRUPTED, f"interrupted at t={t:.6g} s", t,
                       ctx.state_at(Q[n], V[n])) from None  # fmt: skip
        yield ctx.piece(
            k_start, i, Q, V, clamp(C), stack_rows(u_rows, n_u), stack_rows(d_rows, n_d),
            stack_rows(g_rows, n_g), A, W,
        )  # fmt: skip


def run_chunks(
    prepared,
    *,
    duration: float,
    seed: int,
    chunk_periods: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> Iterator[Rollout]:
    """The scenario on its (possibly perturbed) MJCF twin, in pieces (:func:`chunks`)."""
    case, scenario = prepared.case, prepared.scenario
    adapter = prepared.adapter
    return chunks(
        prepared.model,
        adapter,
        prepared.controller(),
        case.x0,
        duration=duration,
        control_dt=case.control_dt,
        disturbance=None if case.make_disturbance is None else case.make_disturbance(seed),
        plant=case.plant,
        metadata={"scenario": scenario.name, "seed": seed, **prepared.model_metadata},
        progress=progress,
        chunk_periods=chunk_periods,
    )


def run(
    prepared, *, duration: float, seed: int, progress: Callable[[float], None] | None = None
) -> Rollout:
    """The scenario on its (possibly perturbed) MJCF twin, as one rollout."""
    return collect(run_chunks(prepared, duration=duration, seed=seed, progress=progress))
