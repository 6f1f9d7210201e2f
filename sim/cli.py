"""The headless command line: ``python -m sim`` or ``osmc-sim``.

``main()`` only parses, calls and writes; the work is in library functions.
Exit codes: 0 ok, 1 the run failed, 2 bad usage.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["main"]

REPO_ROOT = Path(__file__).resolve().parent.parent


def _cmd_published(args: argparse.Namespace) -> int:
    from osmc.published import collect
    from sim.published import render_markdown, write_table

    try:
        entries = collect(args.only)
    except ValueError as exc:
        print(f"osmc-sim published: {exc}", file=sys.stderr)
        return 2
    json_path, md_path = write_table(entries, Path(args.out))
    if not args.quiet:
        print(render_markdown(entries))
        print(f"wrote {json_path} and {md_path}")
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    from sim.scenarios import all_scenarios

    for sc in all_scenarios():
        if args.tag and args.tag not in sc.tags:
            continue
        print(f"{sc.name:40s} {' '.join(sc.tags)}\n    {sc.description}")
    return 0


def _cmd_robustness(args: argparse.Namespace) -> int:
    from concurrent.futures import ProcessPoolExecutor

    from sim.robustness import DOUBLE_INTEGRATOR, FACTORS, PENDULUM, sweep, write_table

    scenarios = args.scenarios or (*DOUBLE_INTEGRATOR, *PENDULUM)
    seeds = range(args.seeds)
    if args.workers > 1:
        import multiprocessing

        with ProcessPoolExecutor(
            args.workers, mp_context=multiprocessing.get_context("fork")
        ) as ex:
            results = sweep(scenarios, FACTORS, seeds, executor=ex)
    else:
        results = sweep(scenarios, FACTORS, seeds)
    json_path, md_path = write_table(results, Path(args.out))
    if not args.quiet:
        print(md_path.read_text())
        print(f"wrote {json_path} and {md_path}")
    return 0


def _summary(name: str, rollouts: dict, comparison) -> dict:
    out = {"scenario": name, "backends": {}}
    for backend, r in rollouts.items():
        out["backends"][backend] = {
            "status": r.status.value,
            "message": r.message,
            "t_end": float(r.t[-1]),
            "final_state": dict(zip(r.state_names, r.x[-1].tolist(), strict=True)),
        }
    if comparison is not None:
        out["comparison"] = comparison.as_dict()
    return out


def _cmd_run(args: argparse.Namespace) -> int:
    import json
    from dataclasses import replace

    from osmc.rollout import RolloutError
    from sim.comparison import compare
    from sim.perturb import parse_perturbation
    from sim.runner import prepare, run

    try:
        prepared = prepare(
            args.scenario,
            perturb=parse_perturbation(args.perturb),
            timestep=args.timestep,
            integrator=args.integrator,
        )
        if args.control_period is not None:
            prepared = replace(
                prepared, case=replace(prepared.case, control_dt=args.control_period)
            )
        backends = ("mujoco", "analytic") if args.backend == "both" else (args.backend,)
        rollouts, failed = {}, False
        for backend in backends:
            try:
                rollouts[backend] = run(prepared, backend, seed=args.seed, duration=args.duration)
            except RolloutError as err:
                rollouts[backend], failed = err.rollout, True
    except (KeyError, ValueError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"osmc-sim run: {message}", file=sys.stderr)
        return 2
    comparison = None
    if len(rollouts) == 2:
        comparison = compare(
            rollouts["mujoco"],
            rollouts["analytic"],
            thresholds=args.threshold,
            observables=prepared.scenario.figures,
        )
    summary = _summary(prepared.scenario.name, rollouts, comparison)
    if args.json:
        print(json.dumps(summary, indent=1, default=float))
    else:
        for backend, info in summary["backends"].items():
            final = ", ".join(f"{k}={v:.6g}" for k, v in info["final_state"].items())
            print(f"{backend:9s} {info['status']:12s} t_end={info['t_end']:g} s  {final}")
            if info["message"]:
                print(f"          {info['message']}")
        if comparison is not None:
            print(
                f"time to divergence (threshold {args.threshold:g}): "
                f"{comparison.time_to_divergence:g} s"
            )
            for name, sig in comparison.signals.items():
                print(
                    f"  {name:14s} max {sig.max_abs:10.3g}  rms {sig.rms:10.3g}  "
                    f"final {sig.final:10.3g}"
                )
    return 1 if failed else 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="osmc-sim",
        description="Optimal sliding-mode control: recompute the dissertation's numbers and "
        "validate its controllers.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  python -m sim published            # recompute every printed "
        "number\n  python -m sim published --only ch2_double_integrator",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser(
        "published",
        help="recompute every number the dissertation prints; write results/published.*",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example:\n  python -m sim published --out results",
    )
    p.add_argument("--out", default=str(REPO_ROOT / "results"), help="output folder")
    p.add_argument("--only", nargs="+", metavar="MODULE", help="only these osmc.published modules")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=_cmd_published)

    p = sub.add_parser(
        "run",
        help="run a scenario on one or both backends and compare them",
        epilog="examples:\n  python -m sim run inverted-pendulum/hjb --backend both\n"
        "  python -m sim run tora/published --duration 2 --json\n"
        "  python -m sim run double-integrator/smc --perturb mass=1.3",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", help="a name from `python -m sim list`")
    p.add_argument("--backend", choices=("mujoco", "analytic", "both"), default="both")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    p.add_argument("--seed", type=int, help="disturbance realisation (default: the scenario's)")
    p.add_argument("--control-period", type=float, help="s; a sampled-data law refuses others")
    p.add_argument("--timestep", type=float, help="MuJoCo timestep, s")
    p.add_argument("--integrator", help="MuJoCo integrator: Euler, implicitfast, implicit, RK4")
    p.add_argument(
        "--perturb",
        nargs="*",
        metavar="KEY=FACTOR",
        help="model mismatch, e.g. mass=1.3 joint.hinge.damping=0.5",
    )
    p.add_argument(
        "--threshold", type=float, default=1e-6, help="divergence threshold of the comparison"
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser(
        "list",
        help="the scenarios with their tags and descriptions",
        epilog="example:\n  python -m sim list --tag exact-twin",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--tag", help="only scenarios with this tag")
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser(
        "robustness",
        help="mass/inertia mismatch sweep in MuJoCo; write results/robustness.*",
        epilog="example:\n  python -m sim robustness --seeds 10 --workers 2",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--out", default=str(REPO_ROOT / "results"), help="output folder")
    p.add_argument("--seeds", type=int, default=10, help="noise realisations per case")
    p.add_argument("--workers", type=int, default=2, help="processes (fork)")
    p.add_argument("--scenarios", nargs="+", help="scenario names (default: all swept)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_robustness)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    return int(args.func(args))
