"""Round-off sensitivity of the robustness-map cells (not a test): the tolerance of
``sim.verify``'s ``map-cell`` kind comes from what this prints.

A map cell is the convergence error of a 40-50 s MuJoCo run of a switching law (the
largest |x - target| / tolerance over the last second). On another CPU the last bits of a
few operations differ; a sign decision of the law can then go the other way at some step,
and the chattering that follows differs. This script stands in for that: it moves the
first component of each initial state by 1..``--ulps`` ulp (a last-bit difference) and
prints, per cell, the errors and their relative spread (max - min) / mean. The largest
spread over the cells bounds how far a correct run on another machine may land from the
committed cell.

    python bench/roundoff_sensitivity.py [--system tora/corrected] [--states 2] [--ulps 3]

Measured (2-core AMD EPYC, AVX2; 2 initial states x 5 factors of tora/corrected, 1-3 ulp):
largest relative spread 8.3e-4 (factor 0.7), 7e-5 at the nominal mass, 9e-7 at 1.15 and
1.3; between an AVX2 and an AVX-512 machine one cell moved by 8.2e-5.
"""

from __future__ import annotations

import argparse
import math
from functools import partial

import numpy as np

from sim.monte_carlo import FACTORS, MAP_SYSTEMS, convergence_metrics
from sim.sweep import CaseSpec, evaluate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    names = [s.scenario for s in MAP_SYSTEMS]
    ap.add_argument("--system", default=names[0], choices=names)
    ap.add_argument("--states", type=int, default=2, help="the first N initial states")
    ap.add_argument("--ulps", type=int, default=3, help="perturbations of 1..N ulp")
    args = ap.parse_args()
    system = next(s for s in MAP_SYSTEMS if s.scenario == args.system)
    metric = partial(convergence_metrics, convergence=system.convergence)
    worst = 0.0
    for x0 in system.initial_states[: args.states]:
        for factor in FACTORS:
            errors = []
            for k in range(args.ulps + 1):
                x = list(x0)
                for _ in range(k):
                    x[0] = math.nextafter(x[0], math.inf)
                spec = CaseSpec(
                    system.scenario,
                    "mujoco",
                    seed=0,
                    perturbation={} if factor == 1.0 else {"mass": factor},
                    x0=tuple(x),
                    duration=system.duration,
                )
                errors.append(evaluate(spec, metric).metrics["error"])
            e = np.array(errors)
            spread = float((e.max() - e.min()) / e.mean())
            worst = max(worst, spread)
            print(
                f"x0={x0} factor={factor:<5g} errors={np.round(e, 8).tolist()} "
                f"relative spread {spread:.2g}",
                flush=True,
            )
    print(f"largest relative spread: {worst:.2g}")


if __name__ == "__main__":
    main()
