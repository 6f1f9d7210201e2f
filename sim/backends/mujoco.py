"""The MuJoCo backend: the MJCF twin stepped by MuJoCo, driven by the same controller.

At each control instant t_k the adapter reads the reduced state from MjData, the law
returns u_k, the disturbance d_k is sampled, the adapter writes ``ctrl`` and
``qfrc_applied``, and MuJoCo takes ``control_dt / timestep`` physics steps with both held
(a control period that is not a whole multiple of the timestep is an error, not a
rounding). Every physics step's qpos, qvel and ctrl go into preallocated arrays; the
reduced states, the applied (ctrlrange-clamped) controls and the rollout are assembled from
them after the loop.

NaN and MuJoCo's warnings (bad qacc/qvel/qpos/ctrl, after which MuJoCo would silently
reset the state and carry on) stop the run at once with a RolloutError naming the time and
state, holding everything recorded up to the step before.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np

from osmc.controllers.base import Controller, check_period
from osmc.disturbances import Disturbance, ZeroDisturbance
from osmc.rollout import Rollout, RolloutError, Status
from osmc.simulate import whole_multiple
from osmc.systems.base import ContinuousPlant, check_vector
from sim.adapters.base import Adapter

__all__ = ["FATAL_WARNINGS", "simulate"]

FATAL_WARNINGS = tuple(
    int(mujoco.mjtWarning.__members__[name])
    for name in ("mjWARN_BADQACC", "mjWARN_BADQVEL", "mjWARN_BADQPOS", "mjWARN_BADCTRL")
)


_QPOS_QVEL = int(mujoco.mjtState.mjSTATE_QPOS) | int(mujoco.mjtState.mjSTATE_QVEL)


def simulate(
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
) -> Rollout:
    """Run ``controller`` on the twin; the rollout has one interval per physics step.

    ``plant`` is the reduced model the adapter reports the state of (its names, and its
    ``domain_violation``, checked every control period as the analytic backend does).

    ``u``, ``d`` and ``diagnostics`` are the values held over each physics step (repeated
    across the substeps of a control period); ``channels`` holds ``qpos``, ``qvel`` (N+1
    rows) and ``ctrl_applied`` (N rows, after ctrlrange clamping) and ``control_index``
    (the control period each physics step belongs to).
    """
    check_period(controller, control_dt)
    state_names, input_names = plant.state_names, plant.input_names
    disturbance_names = plant.disturbance_names
    # Only plants with a validity domain pay for the check.
    domain_violation = (
        plant.domain_violation
        if type(plant).domain_violation is not ContinuousPlant.domain_violation
        else None
    )
    timestep = float(model.opt.timestep)
    n_sub = whole_multiple("control_dt", control_dt, timestep, "timestep")
    n_ctrl = whole_multiple("duration", duration, control_dt, "control_dt")
    x0 = check_vector("x0", x0, len(state_names))
    disturbance = (
        disturbance
        if disturbance is not None
        else ZeroDisturbance(n_channels=len(disturbance_names))
    )
    if disturbance.sample_time is not None:
        whole_multiple("disturbance.sample_time", disturbance.sample_time, control_dt, "control_dt")

    n_phys = n_ctrl * n_sub
    n_u, n_d, n_g = len(input_names), len(disturbance_names), len(controller.diagnostic_names)
    nq, nv = model.nq, model.nv
    # One mj_getState row (qpos, qvel) per physics step; the rest once per control period,
    # into lists (cheaper per step than numpy row writes).
    spec = _QPOS_QVEL
    buf = np.empty((n_phys + 1, mujoco.mj_stateSize(model, spec)))
    u_rec: list[Sequence[float]] = []
    d_rec: list[Sequence[float]] = []
    g_rec: list[Sequence[float]] = []
    c_rec: list[list[float]] = []
    meta = {
        "backend": "mujoco",
        "controller": type(controller).__name__,
        "control_dt": control_dt,
        "timestep": timestep,
        "integrator": mujoco.mjtIntegrator(model.opt.integrator).name,
        **(metadata or {}),
    }

    data = mujoco.MjData(model)
    data.time = t0
    adapter.set_state(data, x0.tolist())
    mujoco.mj_forward(model, data)
    mujoco.mj_getState(model, data, buf[0], spec)
    w_qacc, w_qvel, w_qpos, w_ctrl = (data.warning[i] for i in FATAL_WARNINGS)
    warned0 = w_qacc.number + w_qvel.number + w_qpos.number + w_ctrl.number
    # Adapters that only define state_from read cached views (no MjData attribute lookups).
    fast_state = type(adapter).state is Adapter.state
    qpos_view, qvel_view, ctrl_view = data.qpos, data.qvel, data.ctrl
    state_from = adapter.state_from
    controller.reset(adapter.state(data), t0)

    def finish(n_done_phys: int, status: Status, message: str) -> Rollout:
        k_done = -(-n_done_phys // n_sub)  # control periods touched
        idx = np.arange(n_done_phys) // n_sub
        qp, qv = buf[: n_done_phys + 1, :nq], buf[: n_done_phys + 1, nq : nq + nv]
        lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
        limited = model.actuator_ctrllimited.astype(bool)
        applied = np.array(c_rec[:k_done], dtype=float).reshape(k_done, model.nu)[idx]
        applied[:, limited] = np.clip(applied[:, limited], lo[limited], hi[limited])

        def per_period(rows: list, width: int) -> np.ndarray:
            return np.array(rows[:k_done], dtype=float).reshape(k_done, width)[idx]

        return Rollout(
            t=t0 + timestep * np.arange(n_done_phys + 1),
            x=adapter.states_from(qp, qv).reshape(n_done_phys + 1, len(state_names)),
            u=per_period(u_rec, n_u),
            d=per_period(d_rec, n_d),
            diagnostics=per_period(g_rec, n_g),
            state_names=state_names,
            input_names=input_names,
            disturbance_names=disturbance_names,
            diagnostic_names=controller.diagnostic_names,
            status=status,
            message=message,
            metadata=meta,
            channels={
                "qpos": qp.copy(),
                "qvel": qv.copy(),
                "ctrl_applied": applied,
                "control_index": idx.astype(float),
            },
        )

    step_forces = adapter.has_step_forces
    step, get_state = mujoco.mj_step, mujoco.mj_getState
    rows = list(buf)  # row views made once, not per step
    i = 0
    try:
        for k in range(n_ctrl):
            tk = t0 + k * control_dt
            x = state_from(qpos_view, qvel_view) if fast_state else adapter.state(data)
            if domain_violation is not None:
                why = domain_violation(x)
                if why is not None:
                    why = (
                        f"the state left the reduced model's domain at t={tk:.6g} s ({why}): x={x}"
                    )
                    raise RolloutError(why, finish(i, Status.DOMAIN, why), tk, np.array(x))
            try:
                u, diag = controller(tk, x)
                d = disturbance(tk, x)
            except Exception as exc:
                why = f"the controller raised at t={tk:.6g} s, x={x}: {type(exc).__name__}: {exc}"
                raise RolloutError(why, finish(i, Status.FAILED, why), tk, np.array(x)) from exc
            u_rec.append(u)
            d_rec.append(d)
            g_rec.append(diag)
            adapter.apply(data, u, d)
            c_rec.append(ctrl_view.tolist())
            if n_sub == 1 and not step_forces:
                step(model, data)
                i += 1
                get_state(model, data, rows[i], spec)
            else:
                for _ in range(n_sub):
                    if step_forces:
                        adapter.before_step(data)
                    step(model, data)
                    i += 1
                    get_state(model, data, rows[i], spec)
            # With autoreset on, MuJoCo resets a state with bad qpos/qvel/qacc (and zeroes a bad
            # ctrl) and counts a warning: the counters are the complete divergence test.
            if w_qacc.number + w_qvel.number + w_qpos.number + w_ctrl.number != warned0:
                why = (
                    f"a MuJoCo warning (bad qacc/qvel/qpos/ctrl) in the control period from "
                    f"t={tk:.6g} s (u={list(u)}); last good state x={x}"
                )
                # Keep only the control periods before the failing one.
                raise RolloutError(why, finish(k * n_sub, Status.DIVERGED, why), tk, np.array(x))
    except KeyboardInterrupt:
        done = (i // n_sub) * n_sub  # whole control periods only
        why = f"interrupted at t={t0 + done * timestep:.6g} s"
        x_last = adapter.states_from(buf[done : done + 1, :nq], buf[done : done + 1, nq : nq + nv])
        raise RolloutError(
            why, finish(done, Status.INTERRUPTED, why), t0 + done * timestep, x_last[0]
        ) from None
    return finish(n_phys, Status.COMPLETED, "")


def run(prepared, *, duration: float, seed: int) -> Rollout:
    """The scenario on its (possibly perturbed) MJCF twin."""
    case, scenario = prepared.case, prepared.scenario
    adapter = scenario.adapter(prepared.model, nominal=prepared.nominal)
    return simulate(
        prepared.model,
        adapter,
        case.make_controller(),
        case.x0,
        duration=duration,
        control_dt=case.control_dt,
        disturbance=None if case.make_disturbance is None else case.make_disturbance(seed),
        plant=case.plant,
        metadata={"scenario": scenario.name, "seed": seed, **prepared.model_metadata},
    )
