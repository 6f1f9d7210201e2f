"""Sweep throughput: a 1000-case, 10 s pendulum sweep, serially and on a local pool (not a test).

The cases are ``inverted-pendulum/hjb`` on the analytic backend for 10 s with seeds
0..999, each scored by the cost of eq. 3.73 (``osmc.published.ch3_inverted_pendulum.costs``),
through ``run_sweep(cases, Evaluate(cost))``: the cases run as lockstep ensembles
(``osmc.ensemble``). Printed, side by side in this process:

- the baseline: ``--baseline`` of the cases run one at a time (``partial(evaluate, ...)``),
  serially, and its cases per second;
- the whole sweep serially (one core) and on ``--workers`` fork workers;
- for each, wall time, cases per second, the CPU seconds used (this process and its reaped
  workers: on a shared machine, wall time alone mixes in the neighbours' load) and cases
  per CPU second; the ensemble's speed-up over the baseline in cases per CPU second; the
  pool's speed-up over serial; and whether the three gave the same metrics bit for bit
  (on the baseline's cases).

One warm-up case first (imports and the HJB design, which every later case reuses) is not
timed. The target is < 30 s on one core for the 1000 cases.

    python bench/sweep.py [--cases 1000] [--workers 2] [--duration 10] [--baseline 50]
                          [--executor process|dask://HOST:PORT]
"""

from __future__ import annotations

import argparse
import os
import time
from functools import partial

from osmc.published.ch3_inverted_pendulum import costs as cost
from sim.sweep import CaseSpec, Evaluate, evaluate, run_sweep


def _cpu() -> float:
    """CPU seconds of this process and of its reaped children (the pool's workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timed(cases, fn, executor, workers):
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
        "--baseline", type=int, default=50, help="cases run one at a time, for the ratio"
    )
    parser.add_argument(
        "--executor",
        default="process",
        help="the parallel run's executor: process (default) or dask://HOST:PORT",
    )
    args = parser.parse_args()
    cases = [
        CaseSpec("inverted-pendulum/hjb", "analytic", seed=s, duration=args.duration)
        for s in range(args.cases)
    ]
    ensemble, alone = Evaluate(cost), partial(evaluate, metrics=cost)
    timed(cases[:1], alone, "serial", None)  # warm-up: imports, the design, the prepared model
    print(f"{args.cases} cases of {args.duration:g} s (inverted-pendulum/hjb, analytic)")
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    n_base = min(args.baseline, args.cases)
    rows = []
    dt, cpu, base = timed(cases[:n_base], alone, "serial", None)
    rows.append((f"one at a time ({n_base} cases)", n_base, dt, cpu))
    dt, cpu, serial = timed(cases, ensemble, "serial", None)
    rows.append(("ensembles, serial", args.cases, dt, cpu))
    dt, cpu, pooled = timed(cases, ensemble, args.executor, args.workers)
    rows.append((f"ensembles, {args.executor} x {args.workers}", args.cases, dt, cpu))
    print(f"{'':34s} {'wall':>10s} {'cases/s':>9s} {'CPU':>10s} {'cases/CPU-s':>12s}")
    for name, n, dt, cpu in rows:
        print(f"{name:34s} {dt:8.2f} s {n / dt:9.2f} {cpu:8.2f} s {n / cpu:12.2f}")
    per_cpu = [n / cpu for _, n, _, cpu in rows]
    print(f"ensemble over one at a time (cases per CPU s): {per_cpu[1] / per_cpu[0]:.1f}x")
    print(f"pool over serial (wall): {rows[1][2] / rows[2][2]:.2f}x")
    same = _bits(base) == _bits(serial[:n_base]) and _bits(serial) == _bits(pooled)
    print(f"identical metrics (one at a time, serial ensembles, pool): {same}")
    print(f"failed cases: {sum(not r.ok for r in serial)}")


if __name__ == "__main__":
    main()
