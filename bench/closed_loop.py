"""Closed-loop throughput of every scenario against a bare mj_step loop (not a test).

For each scenario: physics steps per second of the MuJoCo backend (controller, adapter,
recording into arrays and the final assembly of the rollout all included), the real-time
factor, and the ratio to a bare ``mj_step`` loop on the same model in the same process.
Rounds are interleaved (bare, closed, bare, closed, ...) and the median of each is taken,
so that a busy neighbour on a shared machine slows both sides alike.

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


def bare_rate(model: mujoco.MjModel, n_steps: int) -> float:
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    step = mujoco.mj_step
    t = time.perf_counter()
    for _ in range(n_steps):
        step(model, data)
    return n_steps / (time.perf_counter() - t)


def closed_rate(prepared, duration: float) -> float:
    t = time.perf_counter()
    r = run(prepared, "mujoco", duration=duration)
    return r.n_intervals / (time.perf_counter() - t)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated s per round")
    parser.add_argument("--only", nargs="*", help="scenario names")
    args = parser.parse_args()
    print(f"{'scenario':40s} {'steps/s':>10s} {'bare/s':>10s} {'ratio':>6s} {'RTF':>7s}")
    for name in args.only or names():
        p = prepare(name)
        n_steps = round(args.duration / p.model.opt.timestep)
        bare, closed = [], []
        for _ in range(args.rounds):
            bare.append(bare_rate(p.model, n_steps))
            closed.append(closed_rate(p, args.duration))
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
