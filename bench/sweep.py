"""Sweep throughput: a 1000-case, 10 s pendulum sweep, serially and on a local pool (not a test).

The cases are ``inverted-pendulum/hjb`` on the analytic backend for 10 s with seeds
0..999, each scored by the cost of eq. 3.73 (``sim.scenarios.inverted_pendulum.cost``).
Printed: wall time and cases per second serially (one core) and on ``--workers`` fork
workers, the CPU seconds they used (this process and its reaped workers: on a shared
machine, wall time alone mixes in the neighbours' load), the speed-up, and whether both
gave the same metrics bit for bit. One warm-up
case first (imports and the HJB design, which every later case reuses) is not timed.
The target is < 30 s on one core.

    python bench/sweep.py [--cases 1000] [--workers 2] [--duration 10] [--executor ...]
"""

from __future__ import annotations

import argparse
import os
import time
from functools import partial

from sim.scenarios.inverted_pendulum import cost
from sim.sweep import CaseSpec, evaluate, run_sweep


def _cpu() -> float:
    """CPU seconds of this process and of its reaped children (the pool's workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timed(cases, executor, workers):
    fn = partial(evaluate, metrics=cost)
    t, c = time.perf_counter(), _cpu()
    results = run_sweep(cases, fn, executor=executor, workers=workers)
    return time.perf_counter() - t, _cpu() - c, results


def _bits(results):
    return [(r.status, {k: float(v).hex() for k, v in r.metrics.items()}) for r in results]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--duration", type=float, default=10.0, help="simulated s per case")
    parser.add_argument(
        "--executor",
        default="process",
        help="the parallel run's executor: process (default) or dask://HOST:PORT",
    )
    parser.add_argument("--skip-serial", action="store_true")
    args = parser.parse_args()
    cases = [
        CaseSpec("inverted-pendulum/hjb", "analytic", seed=s, duration=args.duration)
        for s in range(args.cases)
    ]
    timed(cases[:1], "serial", None)  # warm-up: imports, the design, the prepared model
    print(f"{args.cases} cases of {args.duration:g} s (inverted-pendulum/hjb, analytic)")
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    rows = []
    serial = None
    if not args.skip_serial:
        dt, cpu, serial = timed(cases, "serial", None)
        rows.append(("serial", dt, cpu))
    dt, cpu, pooled = timed(cases, args.executor, args.workers)
    rows.append((f"{args.executor} x {args.workers}", dt, cpu))
    print(f"{'':24s} {'wall':>10s} {'cases/s':>9s} {'CPU':>10s} {'cases/CPU-s':>12s}")
    for name, dt, cpu in rows:
        print(
            f"{name:24s} {dt:8.2f} s {args.cases / dt:9.2f} {cpu:8.2f} s {args.cases / cpu:12.2f}"
        )
    if serial is not None:
        print(f"speed-up {rows[0][1] / rows[1][1]:.2f}x")
        same = _bits(serial) == _bits(pooled)
        print(f"identical metrics: {same}")
        failed = sum(not r.ok for r in serial)
        print(f"failed cases: {failed}")


if __name__ == "__main__":
    main()
