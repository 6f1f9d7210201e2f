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
from osmc.systems.base import check_vector
from sim.adapters.base import Adapter

__all__ = ["FATAL_WARNINGS", "simulate"]

FATAL_WARNINGS = tuple(
    int(mujoco.mjtWarning.__members__[name])
    for name in ("mjWARN_BADQACC", "mjWARN_BADQVEL", "mjWARN_BADQPOS", "mjWARN_BADCTRL")
)


def _warning_count(data: mujoco.MjData) -> int:
    return sum(data.warning[i].number for i in FATAL_WARNINGS)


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
    state_names: Sequence[str],
    input_names: Sequence[str],
    disturbance_names: Sequence[str],
    metadata: Mapping[str, Any] | None = None,
) -> Rollout:
    """Run ``controller`` on the twin; the rollout has one interval per physics step.

    ``u``, ``d`` and ``diagnostics`` are the values held over each physics step (repeated
    across the substeps of a control period); ``channels`` holds ``qpos``, ``qvel`` (N+1
    rows) and ``ctrl_applied`` (N rows, after ctrlrange clamping) and ``control_index``
    (the control period each physics step belongs to).
    """
    check_period(controller, control_dt)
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
    qpos = np.empty((n_phys + 1, model.nq))
    qvel = np.empty((n_phys + 1, model.nv))
    ctrl = np.empty((n_phys, model.nu))
    u_ctrl = np.empty((n_ctrl, n_u))
    d_ctrl = np.empty((n_ctrl, n_d))
    g_ctrl = np.empty((n_ctrl, n_g))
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
    qpos[0] = data.qpos
    qvel[0] = data.qvel
    warnings0 = _warning_count(data)
    controller.reset(adapter.state(data), t0)

    def finish(n_done_phys: int, status: Status, message: str) -> Rollout:
        k_done = -(-n_done_phys // n_sub)  # control periods touched
        idx = np.arange(n_done_phys) // n_sub
        qp, qv = qpos[: n_done_phys + 1], qvel[: n_done_phys + 1]
        lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
        limited = model.actuator_ctrllimited.astype(bool)
        applied = ctrl[:n_done_phys].copy()
        applied[:, limited] = np.clip(applied[:, limited], lo[limited], hi[limited])
        x = np.array([adapter.state_from(q, v) for q, v in zip(qp, qv, strict=True)])
        return Rollout(
            t=t0 + timestep * np.arange(n_done_phys + 1),
            x=x.reshape(n_done_phys + 1, len(state_names)),
            u=u_ctrl[:k_done][idx],
            d=d_ctrl[:k_done][idx],
            diagnostics=g_ctrl[:k_done][idx],
            state_names=state_names,
            input_names=input_names,
            disturbance_names=disturbance_names,
            diagnostic_names=controller.diagnostic_names,
            status=status,
            message=message,
            metadata=meta,
            channels={
                "qpos": qp,
                "qvel": qv,
                "ctrl_applied": applied,
                "control_index": idx.astype(float),
            },
        )

    step_forces = adapter.has_step_forces
    i = 0
    for k in range(n_ctrl):
        tk = t0 + k * control_dt
        x = adapter.state(data)
        try:
            u, diag = controller(tk, x)
            d = disturbance(tk, x)
        except Exception as exc:
            why = f"the controller raised at t={tk:.6g} s, x={x}: {type(exc).__name__}: {exc}"
            raise RolloutError(why, finish(i, Status.FAILED, why), tk, np.array(x)) from exc
        u_ctrl[k] = u
        d_ctrl[k] = d
        g_ctrl[k] = diag
        adapter.apply(data, u, d)
        for _ in range(n_sub):
            if step_forces:
                adapter.before_step(data)
            mujoco.mj_step(model, data)
            i += 1
            qpos[i] = data.qpos
            qvel[i] = data.qvel
            ctrl[i - 1] = data.ctrl
        bad = _warning_count(data) != warnings0
        if bad or not (np.all(np.isfinite(qpos[i])) and np.all(np.isfinite(qvel[i]))):
            what = "a MuJoCo warning (bad qacc/qvel/qpos/ctrl)" if bad else "NaN"
            why = (
                f"{what} in the control period from t={tk:.6g} s (u={list(u)}); "
                f"last good state x={x}"
            )
            # Keep only the control periods before the failing one.
            i_ok = k * n_sub
            raise RolloutError(why, finish(i_ok, Status.DIVERGED, why), tk, np.array(x))
    return finish(n_phys, Status.COMPLETED, "")


def run(prepared, *, duration: float, seed: int) -> Rollout:
    """The scenario on its (possibly perturbed) MJCF twin."""
    case, scenario = prepared.case, prepared.scenario
    adapter = scenario.adapter(prepared.model, nominal=prepared.nominal)
    plant = case.plant
    return simulate(
        prepared.model,
        adapter,
        case.make_controller(),
        case.x0,
        duration=duration,
        control_dt=case.control_dt,
        disturbance=None if case.make_disturbance is None else case.make_disturbance(seed),
        state_names=plant.state_names,
        input_names=plant.input_names,
        disturbance_names=plant.disturbance_names,
        metadata={"scenario": scenario.name, "seed": seed, **prepared.model_metadata},
    )
