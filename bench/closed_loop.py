"""Closed-loop throughput of every scenario against a bare mj_step loop (not a test).

For each scenario: physics steps per second of the MuJoCo backend (controller, adapter,
recording into arrays and the final assembly of the rollout all included), the real-time
factor, and the ratio to a bare ``mj_step`` loop on the same model in the same process.
Rounds are interleaved (bare, closed, bare, closed, ...) and the median of each is taken,
so that a busy neighbour on a shared machine slows both sides alike.

The bare loop does the same physics as the closed loop: from the same initial state it
replays the closed loop's recorded ctrl, one ``data.ctrl[:] = row; mj_step`` per step. The
cost of a step depends on the state where there is contact (the car's four wheels rolling
and steering cost about eight times what a parked car costs), so a bare loop from the
keyframe with ctrl = 0 would measure a different workload.

Also: the CPU time of one 20 s pendulum validation case (MuJoCo rollout, analytic
reference and comparison), by ``time.process_time``.

    python bench/closed_loop.py [--rounds 5] [--duration 2] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco

from sim.comparison import compare
from sim.runner import prepare, run
from sim.scenarios import names


def bare_rate(prepared, rollout) -> float:
    """Steps per second of a bare mj_step loop replaying ``rollout``'s ctrl."""
    model = prepared.model
    data = mujoco.MjData(model)
    adapter = prepared.scenario.adapter(model, nominal=prepared.nominal)
    adapter.set_state(data, prepared.case.x0)
    mujoco.mj_forward(model, data)
    rows = list(rollout.channels["ctrl_applied"])
    ctrl, step = data.ctrl, mujoco.mj_step
    t = time.perf_counter()
    for row in rows:
        ctrl[:] = row
        step(model, data)
    return len(rows) / (time.perf_counter() - t)


def closed_rate(prepared, duration: float):
    t = time.perf_counter()
    r = run(prepared, "mujoco", duration=duration)
    return r.n_intervals / (time.perf_counter() - t), r


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated s per round")
    parser.add_argument("--only", nargs="*", help="scenario names")
    args = parser.parse_args()
    print(f"{'scenario':40s} {'steps/s':>10s} {'bare/s':>10s} {'ratio':>6s} {'RTF':>7s}")
    for name in args.only or names():
        p = prepare(name)
        bare, closed = [], []
        for _ in range(args.rounds):
            rate, rollout = closed_rate(p, args.duration)
            closed.append(rate)
            bare.append(bare_rate(p, rollout))
        b, c = statistics.median(bare), statistics.median(closed)
        rtf = c * p.model.opt.timestep
        print(f"{name:40s} {c:10.0f} {b:10.0f} {c / b:6.2f} {rtf:7.1f}")

    p = prepare("inverted-pendulum/hjb")
    cpu = []
    for _ in range(args.rounds):
        t = time.process_time()
        m = run(p, "mujoco", duration=20.0)
        a = run(p, "analytic", duration=20.0)
        compare(m, a)
        cpu.append(time.process_time() - t)
    print(
        f"\n20 s pendulum validation case (mujoco + analytic + compare): "
        f"{statistics.median(cpu):.3f} s CPU (median of {args.rounds})"
    )


if __name__ == "__main__":
    main()
