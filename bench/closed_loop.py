"""Closed-loop throughput of every scenario against a bare mj_step loop (not a test).

For each scenario: physics steps per second of the MuJoCo backend (controller, adapter,
recording into arrays and the final assembly of the rollout all included), the real-time
factor, and the ratios to two bare loops on the same model in the same process: a Python
loop of ``mujoco.mj_step``, and the limit, a compiled loop (numba, ``nogil``) that writes
the same ctrl rows and calls libmujoco's ``mj_step`` through ctypes with the model's and
data's addresses: nothing steps a MuJoCo model faster than that.
Rounds are interleaved (closed, bare, limit, closed, ...) and the median of each is taken,
so that a busy neighbour on a shared machine slows both sides alike; ``paired`` is the
median over rounds of each round's closed/limit ratio (a burst of load that slows one
round, all three loops in it, moves the ratio of medians but not the paired ratio).

The bare loop does the same physics as the closed loop: from the same initial state it
replays the closed loop's recorded ctrl, one ``data.ctrl[:] = row; mj_step`` per step (and,
for a twin with forces recomputed every physics step, the lane change's tires, the
xfrc_applied rows the closed loop applied, recomputed from its recorded states). The
cost of a step depends on the state where there is contact (the car's four wheels rolling
and steering cost about eight times what a parked car costs), so a bare loop from the
keyframe with ctrl = 0 would measure a different workload.

Also: the CPU time of one 20 s pendulum validation case (MuJoCo rollout, analytic
reference and comparison), by ``time.process_time``.

    python bench/closed_loop.py [--rounds 5] [--duration 2] [--only NAME ...]

The limit loop calls ``mj_step`` outside the bindings, where an ``mju_error`` ends the
process; it only replays ctrl that the closed loop (through the bindings) ran without one.
"""

from __future__ import annotations

import argparse
import ctypes
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np
from numba import njit

from osmc.rollout import RolloutError
from sim.comparison import compare
from sim.runner import prepare, run
from sim.scenarios import names

_LIB = ctypes.CDLL(str(Path(mujoco.__file__).parent / f"libmujoco.so.{mujoco.__version__}"))
_MJ_STEP = _LIB.mj_step
_MJ_STEP.argtypes = (ctypes.c_void_p, ctypes.c_void_p)
_MJ_STEP.restype = None


@njit(nogil=True, cache=False)
def _limit_loop(model_address, data_address, ctrl, rows, xfrc, forces):
    for i in range(rows.shape[0]):
        for j in range(rows.shape[1]):
            ctrl[j] = rows[i, j]
        if forces.shape[0]:
            for j in range(forces.shape[1]):
                xfrc[j] = forces[i, j]
        _MJ_STEP(model_address, data_address)


def _step_forces(prepared, rollout) -> np.ndarray:
    """The xfrc_applied rows the closed loop applied before each physics step (an adapter
    with step forces: the lane change's tires), recomputed from the recorded states and
    ctrl by the adapter's own kernel; (0, 0) for a model without. The bare loops replay
    them like ctrl, so that they step the same physics (MuJoCo applies a nonzero
    xfrc_applied at a cost of its own)."""
    adapter = prepared.adapter
    if not adapter.has_step_forces:
        return np.zeros((0, 0))
    model, data = prepared.model, mujoco.MjData(prepared.model)
    q, v = rollout.channels["qpos"], rollout.channels["qvel"]
    c = rollout.channels["ctrl_applied"]
    rows = np.empty((len(c), model.nbody * 6))
    for i in range(len(c)):
        data.qpos[:], data.qvel[:], data.ctrl[:] = q[i], v[i], c[i]
        adapter.before_step(data)
        rows[i] = data.xfrc_applied.reshape(-1)
    return rows


def _start(prepared):
    """A fresh MjData at the scenario's initial state, through its adapter."""
    model = prepared.model
    data = mujoco.MjData(model)
    adapter = prepared.scenario.adapter(model, nominal=prepared.nominal)
    adapter.set_state(data, prepared.case.x0)
    mujoco.mj_forward(model, data)
    return model, data


def limit_rate(prepared, rollout, forces) -> float:
    """Steps per second of the compiled loop replaying ``rollout``'s ctrl (and step
    forces), compiled once, outside the timing, on the first call."""
    model, data = _start(prepared)
    rows = np.ascontiguousarray(rollout.channels["ctrl_applied"], dtype=np.float64)
    xfrc = data.xfrc_applied.reshape(-1)
    t = time.perf_counter()
    _limit_loop(model._address, data._address, data.ctrl, rows, xfrc, forces)
    return len(rows) / (time.perf_counter() - t)


def bare_rate(prepared, rollout, forces) -> float:
    """Steps per second of a bare mj_step loop replaying ``rollout``'s ctrl (and step
    forces)."""
    model, data = _start(prepared)
    rows = list(rollout.channels["ctrl_applied"])
    ctrl, step, xfrc = data.ctrl, mujoco.mj_step, data.xfrc_applied.reshape(-1)
    per_step = list(forces) if len(forces) else None
    t = time.perf_counter()
    if per_step is None:
        for row in rows:
            ctrl[:] = row
            step(model, data)
    else:
        for row, f in zip(rows, per_step, strict=True):
            ctrl[:] = row
            xfrc[:] = f
            step(model, data)
    return len(rows) / (time.perf_counter() - t)


def closed_rate(prepared, duration: float):
    """Steps per second of the closed loop and its rollout (a run that stops early, as the
    quadrotor whose rotors only push does at 6.5 s, is measured over the steps it ran)."""
    t = time.perf_counter()
    try:
        r = run(prepared, "mujoco", duration=duration)
    except RolloutError as err:
        r = err.rollout
    return r.n_intervals / (time.perf_counter() - t), r


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated s per round")
    parser.add_argument("--only", nargs="*", help="scenario names")
    args = parser.parse_args()
    head = (
        "scenario", "steps/s", "bare/s", "limit/s", "/bare", "/limit", "paired", "bare/limit",
        "RTF",
    )  # fmt: skip
    print(f"{head[0]:36s}" + "".join(f"{h:>11s}" for h in head[1:]))
    for name in args.only or names():
        p = prepare(name)
        bare, closed, limit = [], [], []
        for i in range(args.rounds + 1):  # the first round compiles the limit loop: dropped
            rate, rollout = closed_rate(p, args.duration)
            forces = _step_forces(p, rollout)
            rates = (rate, bare_rate(p, rollout, forces), limit_rate(p, rollout, forces))
            if i:
                for kept, value in zip((closed, bare, limit), rates, strict=True):
                    kept.append(value)
        c, b, lim = (statistics.median(v) for v in (closed, bare, limit))
        paired = statistics.median(x / y for x, y in zip(closed, limit, strict=True))
        rtf = c * p.model.opt.timestep
        print(
            f"{name:36s}{c:11.0f}{b:11.0f}{lim:11.0f}{c / b:11.2f}{c / lim:11.2f}"
            f"{paired:11.2f}{b / lim:11.2f}{rtf:11.1f}"
        )

    p = prepare("inverted-pendulum/hjb")
    cpu, bare_cpu = [], []
    for _ in range(args.rounds):
        t = time.process_time()
        m = run(p, "mujoco", duration=20.0)
        a = run(p, "analytic", duration=20.0)
        compare(m, a)
        cpu.append(time.process_time() - t)
        model, data = _start(p)
        rows = np.ascontiguousarray(m.channels["ctrl_applied"], dtype=np.float64)
        t = time.process_time()
        _limit_loop(
            model._address, data._address, data.ctrl, rows, data.xfrc_applied.reshape(-1),
            np.zeros((0, 0)),
        )  # fmt: skip
        bare_cpu.append(time.process_time() - t)
    c, b = statistics.median(cpu), statistics.median(bare_cpu)
    print(
        f"\n20 s pendulum validation case (mujoco + analytic + compare): {c:.3f} s CPU; its "
        f"{len(rows)} bare mj_step calls (compiled): {b:.3f} s; ratio {c / b:.2f} "
        f"(medians of {args.rounds})"
    )


if __name__ == "__main__":
    main()
