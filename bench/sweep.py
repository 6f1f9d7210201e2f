"""Sweep throughput: a 1000-case, 10 s pendulum sweep and a 200-case MuJoCo sweep (not a test).

Cases: ``inverted-pendulum/hjb`` for 10 s with seeds 0..N-1, each scored by the cost of
eq. 3.73 (``osmc.published.ch3_inverted_pendulum.costs``), through
``run_sweep(cases, Evaluate(cost))``. Every case is the compiled run of its solo run.
Printed, side by side in this process:

- the baseline: ``--baseline`` cases with the law run from Python (its kernel hidden, as a
  law a user writes in Python runs: the interpreted loops), serially;
- the analytic sweep serially (one core) and on ``--workers`` fork workers;
- the MuJoCo sweep (``--mujoco-cases`` cases, 1 s each by default) on 1 and on
  ``--workers`` workers;
- for each, wall time, cases per second, the CPU seconds used (this process and its reaped
  workers: on a shared machine, wall time alone mixes in the neighbours' load), the
  speed-up in cases per CPU second over the baseline, the pool's scaling, and whether the
  runs gave the same metrics bit for bit (serial against pool; compiled against the
  baseline on the baseline's cases).

One warm-up case first (imports and the HJB design, which every later case reuses) is not
timed. Targets: the 1000 analytic cases in <= 3 s on one core; the MuJoCo sweep >= 1.8x
from 1 to 2 workers.

The machine's own scaling is printed beside the MuJoCo sweep's, as its limit: the same
number of bare physics steps of the pendulum twin (``mujoco.mj_step(model, data, nstep)``,
no law, no Python between the steps) in one process, then split over ``--workers`` fork
processes, in each of ``--rounds`` rounds (serial sweep, pool sweep, the bare steps):
the neighbours' load moves within seconds, so each figure is a median over rounds. Where
the cores are shared (hyperthreads, or neighbours), no pool of processes scales better
than that.

    python bench/sweep.py [--cases 1000] [--workers 2] [--duration 10] [--baseline 50]
                          [--mujoco-cases 200] [--mujoco-duration 1] [--rounds 3]
"""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing
import os
import statistics
import time

import mujoco

from osmc.published.ch3_inverted_pendulum import costs as cost
from sim.doctor import _Interpreted
from sim.sweep import CaseSpec, Evaluate, _prepared, run_sweep


def _cpu() -> float:
    """CPU seconds of this process and of its reaped children (the pool's workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timed(cases, executor, workers):
    t, c = time.perf_counter(), _cpu()
    results = run_sweep(cases, Evaluate(cost), executor=executor, workers=workers)
    return time.perf_counter() - t, _cpu() - c, results


def _bare_steps(task):
    """``task`` = (scenario, steps): that many bare physics steps of its twin."""
    model = _prepared(task[0], ()).model
    data = mujoco.MjData(model)
    for _ in range(task[1] // 1000):
        mujoco.mj_step(model, data, 1000)
    return task[1]


def machine_scaling(name: str, steps: int, workers: int, rounds: int = 3) -> list[float]:
    """Per round, the wall time of ``steps`` bare physics steps in this process over that
    of the same steps split over ``workers`` fork processes (the two interleaved)."""
    ratios = []
    with multiprocessing.get_context("fork").Pool(workers) as pool:
        pool.map(_bare_steps, [(name, 1000)] * workers)  # started before the timing
        for _ in range(rounds):
            t = time.perf_counter()
            _bare_steps((name, steps))
            one = time.perf_counter() - t
            t = time.perf_counter()
            pool.map(_bare_steps, [(name, steps // workers)] * workers, chunksize=1)
            ratios.append(one / (time.perf_counter() - t))
    return ratios


def _bits(results):
    return [(r.status, {k: float(v).hex() for k, v in r.metrics.items()}) for r in results]


@contextlib.contextmanager
def interpreted(name: str):
    """The scenario's laws with their kernels hidden (the loops that run a law written in
    Python), in this process: each run builds its law (no compiled prototype to copy)."""
    prepared = _prepared(name, ())
    case = prepared.case
    make = case.make_controller
    object.__setattr__(case, "make_controller", lambda: _Interpreted(make()))
    prepared.__dict__["_prototype"] = None  # (Prepared.controller: built anew each run)
    try:
        yield
    finally:
        object.__setattr__(case, "make_controller", make)
        del prepared.__dict__["_prototype"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--duration", type=float, default=10.0, help="simulated s per case")
    parser.add_argument("--baseline", type=int, default=50, help="interpreted cases")
    parser.add_argument("--mujoco-cases", type=int, default=200)
    parser.add_argument("--mujoco-duration", type=float, default=1.0)
    parser.add_argument("--rounds", type=int, default=3, help="rounds of the MuJoCo sweep")
    args = parser.parse_args()
    name = "inverted-pendulum/hjb"
    cases = [CaseSpec(name, "analytic", seed=s, duration=args.duration) for s in range(args.cases)]
    twin = [
        CaseSpec(name, "mujoco", seed=s, duration=args.mujoco_duration)
        for s in range(args.mujoco_cases)
    ]
    timed(cases[:1] + twin[:1], "serial", None)  # warm-up: imports, design, prepared model
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    n_base = min(args.baseline, args.cases)
    rows = []
    with interpreted(name):
        dt, cpu, base = timed(cases[:n_base], "serial", None)
    rows.append((f"analytic, interpreted law ({n_base} cases)", n_base, dt, cpu))
    dt, cpu, serial = timed(cases, "serial", None)
    rows.append((f"analytic {args.cases} x {args.duration:g} s, serial", args.cases, dt, cpu))
    dt, cpu, pooled = timed(cases, "process", args.workers)
    rows.append((f"analytic, process x {args.workers}", args.cases, dt, cpu))
    m1 = m2 = []
    steps = round(len(twin) * args.mujoco_duration / _prepared(name, ()).model.opt.timestep)
    scalings, limits = [], []
    if twin:
        one, two = [], []
        for _ in range(args.rounds):  # interleaved: the neighbours' load moves within seconds
            dt, cpu, m1 = timed(twin, "serial", None)
            one.append((dt, cpu))
            dt, cpu, m2 = timed(twin, "process", args.workers)
            two.append((dt, cpu))
            scalings.append(one[-1][0] / two[-1][0])
            limits += machine_scaling(name, steps, args.workers, rounds=1)
        label = f"mujoco {len(twin)} x {args.mujoco_duration:g} s, serial (median)"
        rows.append((label, len(twin), *(statistics.median(v) for v in zip(*one, strict=True))))
        label = f"mujoco, process x {args.workers} (median)"
        rows.append((label, len(twin), *(statistics.median(v) for v in zip(*two, strict=True))))
    base_rate = rows[0][1] / rows[0][3]
    print(f"{'run':44s}{'wall s':>9s}{'cases/s':>10s}{'CPU s':>9s}{'/CPU s':>9s}{'x base':>8s}")
    for label, n, dt, cpu in rows:
        print(
            f"{label:44s}{dt:9.2f}{n / dt:10.1f}{cpu:9.2f}{n / cpu:9.1f}{n / cpu / base_rate:8.1f}"
        )
    print(f"analytic pool / serial (wall): {rows[1][2] / rows[2][2]:.2f}x")
    if twin:
        scaling, limit = statistics.median(scalings), statistics.median(limits)
        print(
            f"mujoco {args.workers} workers / 1 (wall, median of {args.rounds} rounds): "
            f"{scaling:.2f}x (range {min(scalings):.2f}-{max(scalings):.2f}); the machine's "
            f"({steps} bare steps in 1 and {args.workers} processes, each round): "
            f"{limit:.2f}x (range {min(limits):.2f}-{max(limits):.2f}); the sweep at "
            f"{scaling / limit:.2f} of it"
        )
    print(
        f"serial == pool, bit for bit: analytic {_bits(serial) == _bits(pooled)}, "
        f"mujoco {_bits(m1) == _bits(m2)}"
    )
    print(
        f"compiled == interpreted on {n_base} cases, bit for bit: "
        f"{_bits(serial[:n_base]) == _bits(base)}"
    )
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
