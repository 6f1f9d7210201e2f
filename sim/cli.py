"""The headless command line: ``python -m sim`` or ``osmc-sim``.

``main()`` only parses, calls and writes; the work is in library functions, reached
through :mod:`sim.api` where it names them (the rest, errors and presentation helpers of
one module, from that module).
Exit codes: 0 ok, 1 the run failed (or a replay check found a difference), 2 bad usage.

Progress: :class:`Progress` draws one line per task on stderr (a bar, the items done of
the total where they are counted, the elapsed time and an estimate of the time left), only
when stderr is a capable terminal (:func:`capable_terminal`) and never with ``--quiet``.
A library loop reports through it by calling ``progress(fraction)`` or
``progress.count(done, total)``, which return at once unless ``interval`` (0.1 s) of wall
time has passed since the last redraw: a hot loop calls it once per block (e.g. every 1000
control periods), not per step.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from sim import arguments as checks
from sim.arguments import check_run, one_line

__all__ = ["Progress", "build_parser", "main"]


def _version_line() -> str:
    """``osmc 0.1.0 (git <commit>) mujoco 4.0.1``: what a bug report needs to name the code.

    The commit is read only when ``sim`` is imported from a checkout: an installed wheel
    has none, and asking git from inside site-packages would name whatever repository the
    virtualenv happens to sit in."""
    from importlib.metadata import PackageNotFoundError, version

    import mujoco

    from sim.log import git_commit
    from sim.models import checkout_root

    try:
        osmc = version("osmc")
    except PackageNotFoundError:  # a checkout on sys.path that was never installed
        osmc = "unknown"
    commit = git_commit() if checkout_root() is not None else None
    return f"osmc {osmc} (git {commit or 'unknown'}) mujoco {mujoco.__version__}"


class _VersionAction(argparse.Action):
    """``--version``: unlike argparse's own version action, whose text is fixed when the
    parser is built (before every command), this imports mujoco and runs git only when
    asked."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=argparse.SUPPRESS, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(_version_line())
        parser.exit()


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser whose usage errors are one line, ``<prog>: <option> <value>:
    <what is expected>`` (no usage block), exit 2; the subcommands' parsers are of this
    class too (``add_subparsers`` makes them of the parent's class)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        head, sep, rest = message.partition(": ")
        if sep and head.startswith("argument "):  # "argument --fps: '0': expected ..."
            name = head.removeprefix("argument ")
            message = f"{name} {rest}" if rest.startswith("'") else f"{name}: {rest}"
        self.exit(2, one_line(f"{self.prog}: {message}") + "\n")

    def parse_args(self, args=None, namespace=None):  # type: ignore[override]
        # argparse reports unknown arguments from the top parser: name the command.
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            command = getattr(parsed, "command", None)
            prog = f"{self.prog} {command}" if command else self.prog
            self.exit(2, one_line(f"{prog}: unrecognized arguments: {' '.join(extras)}") + "\n")
        return parsed


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Epilogs as written, and every option's default in its help (where it has one and the
    help does not already say it)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            not action.option_strings
            or "default" in text
            or action.default in (None, False, argparse.SUPPRESS)
        ):
            return text
        return f"{text} (default: %(default)s)"


def capable_terminal(stream: IO[str]) -> bool:
    """Whether ``stream`` is a terminal that understands the control sequences a progress
    line redraws with (``\r`` and erase-line): a tty, with ``TERM`` set and not ``dumb``."""
    import os

    isatty = getattr(stream, "isatty", None)
    term = os.environ.get("TERM", "")
    return bool(isatty and isatty()) and term not in ("", "dumb")


class Progress:
    """A one-line progress display on ``stream`` (default stderr) for a sequence of tasks.

    ``start(label)`` begins a task (ending the previous one's line if it is still open),
    ``progress(fraction)`` (``fraction`` in [0, 1]) or ``progress.count(done, total)`` (items
    done of ``total``: cases, figures, frames) redraws it at most every ``interval`` seconds,
    ``done()`` draws its end (100 %, elapsed time) and ends the line. A line reads
    ``label [#####...]  40% 12/30   8.0 s, ETA 12 s``: the estimate of the time left is the
    elapsed time scaled by what is left of what is done, ``elapsed (1 - f) / f``, so it
    assumes the items left take as long as those done. Disabled (every call returns at
    once) unless ``enabled`` is true, which by default it is exactly when ``stream`` is a
    capable terminal (:func:`capable_terminal`)."""

    def __init__(
        self,
        *,
        stream: IO[str] | None = None,
        enabled: bool | None = None,
        interval: float = 0.1,
        width: int = 24,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.stream = sys.stderr if stream is None else stream
        if enabled is None:
            enabled = capable_terminal(self.stream)
        self.enabled = enabled
        self.interval, self.width, self.clock = float(interval), int(width), clock
        self.label, self._t0, self._last, self._fraction = "", 0.0, 0.0, None
        self._count: tuple[int, int] | None = None

    def start(self, label: str) -> Progress:
        if self.enabled:
            if self.label:
                self.done()
            self.label, self._fraction, self._count = label, None, None
            self._t0 = self._last = self.clock()
            self._draw()
        return self

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        now = self.clock()
        if now - self._last >= self.interval:
            self._fraction, self._last = min(max(float(fraction), 0.0), 1.0), now
            self._draw(now)

    def count(self, done: int, total: int) -> None:
        """``done`` items of ``total`` finished (the sweeps' and the studies' hook)."""
        if not self.enabled:
            return
        now = self.clock()
        if now - self._last >= self.interval:
            self._count, self._last = (int(done), int(total)), now
            self._fraction = min(max(done / total, 0.0), 1.0) if total > 0 else 1.0
            self._draw(now)

    def done(self, note: str = "") -> None:
        if self.enabled and self.label:
            self._fraction = 1.0
            if self._count is not None:
                self._count = (self._count[1], self._count[1])
            self._draw(suffix=f" {note}" if note else "")
            self.stream.write("\n")
            self.stream.flush()
            self.label = ""

    def _draw(self, now: float | None = None, suffix: str = "") -> None:
        elapsed = (self.clock() if now is None else now) - self._t0
        f = self._fraction
        body = ""
        if f is not None:
            n = round(f * self.width)
            body = f" [{'#' * n}{'.' * (self.width - n)}] {100 * f:3.0f}%"
        if self._count is not None:
            body += f" {self._count[0]}/{self._count[1]}"
        eta = ""
        if f is not None and 0.0 < f < 1.0:
            eta = f", ETA {_seconds(elapsed * (1.0 - f) / f)}"
        self.stream.write(f"\r{self.label}{body} {elapsed:6.1f} s{eta}{suffix}\x1b[K")
        self.stream.flush()

    def frames(self, done: int, total: int) -> None:
        """``progress(done, total)`` of :func:`sim.video.render_video`."""
        self.count(done, total)


def _seconds(seconds: float) -> str:
    """``0.4 s``, ``17 s``, ``4 min 05 s``, ``1 h 02 min``: a time left."""
    if seconds < 9.95:
        return f"{seconds:.1f} s"
    s = round(seconds)
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def _progress(args: argparse.Namespace) -> Progress:
    return Progress(enabled=False) if getattr(args, "quiet", False) else Progress()


def _cmd_published(args: argparse.Namespace) -> int:
    from osmc.catalogue import collect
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


def _cmd_compare(args: argparse.Namespace) -> int:
    import json

    from sim.api import LogError, compare_logs, open_log
    from sim.replay import LogMismatch

    # --threshold: a finite number >= 0 (the parser's type, sim.arguments.finite_non_negative)
    try:
        out = compare_logs(
            open_log(args.a),
            open_log(args.b),
            topics=args.topics,
            threshold=args.threshold,
            force=args.force,
        )
    except (LogError, LogMismatch, KeyError, OSError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"osmc-sim compare: {message}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(out, indent=1, default=str))
    else:
        n_fields = 0
        for topic, ch in out["channels"].items():
            for name, f in ch["fields"].items():
                n_fields += 1
                print(
                    f"{topic:26s} {name:14s} {f['n_shared']:7d} shared  max |a - b| "
                    f"{f['max_abs']:.3g}  rms {f['rms']:.3g}"
                )
        for side in ("only_in_a", "only_in_b"):
            if out[side]:
                print(f"{side}: {', '.join(out[side])}")
        print(
            f"{len(out['exceeding'])} of {n_fields} fields differ by more than the threshold "
            f"{out['threshold']:g}"
            + (f": {', '.join(out['exceeding'])}" if out["exceeding"] else "")
        )
    return 1 if out["exceeding"] else 0


def _cmd_render(args: argparse.Namespace) -> int:
    # A run that writes only its video: the MuJoCo rollout, with the reduced model as the
    # ghost unless --no-ghost. It prints what it made, one line (nothing with --quiet); a
    # backend that stopped early is an error line on stderr (exit 1), the video made still.
    args.video, args.log = args.out, None
    args.backend = "mujoco" if args.no_ghost else "both"
    args.threshold, args.json, args.video_only = "auto", False, True
    return _cmd_run(args)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    import time

    from sim.reproduce import STEPS, reproduce

    if args.steps:
        unknown = [s for s in args.steps if s not in STEPS]
        if unknown:
            print(
                f"osmc-sim reproduce: unknown step(s) {unknown}; valid: {', '.join(STEPS)}",
                file=sys.stderr,
            )
            return 2
    executor = args.executor  # its form checked by the parser (sim.arguments.executor_form)
    try:
        checks.check_executor("--executor", executor)
        if args.out is not None or not args.verify:
            checks.check_writable_folder("--out", args.out or "results")
    except checks.UsageError as exc:
        print(checks.refusal("reproduce", exc), file=sys.stderr)
        return 2
    start = time.perf_counter()
    meter = _progress(args)  # a line per step with its count and ETA, on a terminal

    def say(step: str) -> None:  # elsewhere (a log file, a pipe) a line as each step begins
        if not args.quiet and not meter.enabled:
            print(f"[{time.perf_counter() - start:6.1f} s] {step}", file=sys.stderr, flush=True)

    if args.full and not args.verify:
        print(
            "osmc-sim reproduce: --full goes with --verify (a plain run is full unless --quick)",
            file=sys.stderr,
        )
        return 2
    if not args.verify:
        out = Path(args.out or "results")
        summary = reproduce(
            out,
            quick=args.quick,
            executor=executor,
            steps=args.steps,
            progress=say,
            meter=meter,
        )
        if not args.quiet:
            for step, seconds in summary["timings"].items():
                print(f"{step:12s} {seconds:7.1f} s")
            if all(step in summary for step in STEPS):  # the report needs every step
                print(f"wrote {out / 'summary.json'} and {out / 'README.md'}")
            else:
                print(f"wrote {out / 'summary.json'} (the README once every step is in it)")
        return 0
    return _verify(args, executor, say, meter)


def _verify(args: argparse.Namespace, executor: str | None, say, meter: Progress) -> int:
    """``reproduce --verify``: recompute (quick unless --full) and compare with the
    committed summary (sim.verify); exit 1 with a table when anything is out of tolerance."""
    import json
    import tempfile

    from sim.reproduce import reproduce
    from sim.verify import format_findings, verify

    against = Path(args.against)
    try:
        committed = json.loads(against.read_text())
        if not isinstance(committed, dict) or committed.get("quick") is not False:
            raise ValueError('not a full run\'s summary.json (expected "quick": false)')
    except (OSError, ValueError) as exc:
        print(f"osmc-sim reproduce: --against {against}: {exc}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="osmc-verify-") as scratch:
        out = Path(args.out) if args.out else Path(scratch)
        summary = reproduce(
            out,
            quick=not args.full,
            executor=executor,
            steps=args.steps,
            progress=say,
            meter=meter,
        )
        findings = verify(summary, committed)
    mode = "full" if args.full else "quick"
    steps = ", ".join(
        s for s in summary if s in committed and s not in ("quick", "versions", "timings")
    )
    if findings:
        print(format_findings(findings))
        print(f"reproduce --verify ({mode}: {steps}) against {against}: FAILED")
        return 1
    if not args.quiet:
        print(
            f"reproduce --verify ({mode}: {steps}) against {against}: every quantity "
            "within its tolerance (sim/verify.py states each)"
        )
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    import functools

    from sim.api import all_scenarios
    from sim.models import load_model

    scenarios = all_scenarios()
    tags = sorted({t for sc in scenarios for t in sc.tags})
    if args.tag and args.tag not in tags:
        print(
            f"osmc-sim list: --tag {args.tag!r}: no scenario has it; tags: {', '.join(tags)}",
            file=sys.stderr,
        )
        return 2

    @functools.cache
    def cameras(stem: str) -> str:
        m = load_model(stem, scene=True)
        return ", ".join(m.camera(i).name for i in range(m.ncam)) or "none (the free camera)"

    for sc in scenarios:
        if args.tag and args.tag not in sc.tags:
            continue
        print(f"{sc.name:40s} {' '.join(sc.tags)}\n    {sc.description}")
        print(f"    cameras: {cameras(sc.model)}")
        if args.parameters:
            for name, p in sc.parameters.items():
                setting = f"{name}={p.default:.10g}"
                print(f"      {setting:26s} {p.unit:8s} {p.description}")
    return 0


def _cmd_robustness(args: argparse.Namespace) -> int:
    from sim.robustness import DOUBLE_INTEGRATOR, FACTORS, PENDULUM, sweep, write_table

    swept = (*DOUBLE_INTEGRATOR, *PENDULUM)  # the families the sweep scores
    scenarios = args.scenarios or swept
    try:
        checks.check_names("--scenarios", scenarios, swept, "a scenario the sweep scores:")
        checks.check_executor("--executor", args.executor)
    except checks.UsageError as exc:
        print(checks.refusal("robustness", exc), file=sys.stderr)
        return 2
    seeds = range(args.seeds)
    bar = _progress(args)
    n_cases = len(scenarios) * len(FACTORS) * len(seeds)
    bar.start(f"robustness, {n_cases} cases")
    # A fork pool of --workers unless --executor names another (each case counted as it ends).
    executor = args.executor or ("process" if args.workers > 1 else "serial")
    try:
        results = sweep(
            scenarios,
            FACTORS,
            seeds,
            executor=executor,
            workers=args.workers,
            progress=bar.count if bar.enabled else None,
        )
    except (ValueError, OSError) as exc:  # OSError: a Dask scheduler that stopped answering
        bar.done()
        print(checks.refusal("robustness", exc), file=sys.stderr)
        return 2
    bar.done()
    json_path, md_path = write_table(results, Path(args.out))
    if not args.quiet:
        print(md_path.read_text())
        print(f"wrote {json_path} and {md_path}")
    return 0


AUTO_RELATIVE = 1e-3
AUTO_FLOOR = 1e-6
THRESHOLD_RULE = (
    f"auto: {AUTO_RELATIVE:g} x each signal's scale, at least {AUTO_FLOOR:g}; "
    "scale = max(|signal at t = 0|, max_j |x0_j|)"
)


def auto_thresholds(
    prepared,
    *,
    seed: int | None = None,
    relative: float = AUTO_RELATIVE,
    floor: float = AUTO_FLOOR,
) -> dict[str, float]:
    """The divergence threshold of every signal a run compares (``run --threshold auto``),
    known before the run, from the scenario alone (the comparison is fed as the run goes,
    so the finished rollout cannot set it).

    The threshold of a signal is ``max(relative * scale, floor)`` in the signal's unit, its
    scale ``max(|v(0)|, max_j |x0_j|)``: its own magnitude at t = 0 (a state's from the
    initial state x0; an input's and a diagnostic's from a fresh controller's first call,
    ``u, g = law(0, x0)``, the one both backends make; a disturbance's from the
    realisation's first value ``d(0, x0)`` of ``seed``), and never below the initial
    state's largest magnitude, so that a signal that starts at zero (a velocity from rest,
    an integrator's state) is measured on the scale the run starts from. ``relative`` 1e-3:
    a difference of a thousandth of what moves; ``floor`` 1e-6: the old fixed threshold,
    so that auto is never stricter than it (an exact twin agrees to about 1e-12). A law
    whose first call fails (ValueError, ArithmeticError), or a value that is not finite,
    leaves the inputs and diagnostics on the initial state's scale."""
    import numpy as np

    case = prepared.case
    plant = case.plant
    x0 = np.abs(np.asarray(case.x0, dtype=float))
    base = float(np.max(x0, initial=0.0))
    values = dict(zip(plant.state_names, x0.tolist(), strict=True))
    law = case.make_controller()
    try:
        law.reset(case.x0)
        u, g = law(0.0, case.x0)
    except (ValueError, ArithmeticError):
        u, g = (0.0,) * len(plant.input_names), (0.0,) * len(law.diagnostic_names)
    values.update(zip(plant.input_names, (abs(float(v)) for v in u), strict=True))
    names = plant.disturbance_names
    d = (0.0,) * len(names)
    if case.make_disturbance is not None:
        first = prepared.scenario.default_seed if seed is None else seed
        d = case.make_disturbance(first)(0.0, case.x0)
    values.update(zip(names, (abs(float(v)) for v in d), strict=True))
    values.update(zip(law.diagnostic_names, (abs(float(v)) for v in g), strict=True))
    return {
        name: max(floor, relative * max(v if math.isfinite(v) else 0.0, base))
        for name, v in values.items()
    }


def _threshold_argument(text: str) -> str | float:
    """``--threshold``: ``auto`` (:func:`auto_thresholds`) or a finite number >= 0."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        return checks.finite_non_negative()(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected auto or a finite number >= 0"
        ) from None


def _end(backend: str, r) -> str:
    return f"{backend} {r.status.value} at t={float(r.t[-1]):g} s"


def _reconciled(rollouts: dict) -> dict:
    """How the backends ended, side by side: ``agree`` when they end with one status, and
    one ``line`` that names every end (with the message of each that stopped early)."""
    statuses = {r.status for r in rollouts.values()}
    ends = ", ".join(_end(b, r) for b, r in rollouts.items())
    why = "; ".join(f"{b}: {r.message}" for b, r in rollouts.items() if r.message)
    agree = len(statuses) == 1
    if len(rollouts) == 1:
        line = ends
    elif agree:
        line = f"the backends agree: {ends}"
    else:
        line = f"the backends disagree: {ends}"
    return {
        "agree": agree,
        "ok": all(r.ok for r in rollouts.values()),
        "line": one_line(line + (f" ({why})" if why else "")),
    }


def _observables(prepared, rollouts: dict, comparison) -> dict[str, dict[str, float]]:
    """The scenario's observables (:meth:`sim.scenario.Scenario.figures`: costs, settling
    times, peaks, final values) per backend: the comparison's where it has them (MuJoCo as
    ``a``), else evaluated here; a partial rollout too short for them gets none."""
    if comparison is not None and comparison.observables:
        return {"mujoco": comparison.observables["a"], "analytic": comparison.observables["b"]}
    out = {}
    for backend, r in rollouts.items():
        try:
            out[backend] = dict(prepared.scenario.figures(r))
        except Exception:  # as sim.sweep._score: a metric undefined on a short partial run
            if r.ok:
                raise
            out[backend] = {}
    return out


def _own_figures(rollout, figures: dict[str, float]) -> dict[str, float]:
    """``figures`` without the generic ones every scenario has (``<state>_final``,
    ``<input>_peak``): the scenario's own costs, settling times and peaks."""
    generic = {f"{n}_final" for n in rollout.state_names}
    generic |= {f"{n}_peak" for n in rollout.input_names}
    return {k: v for k, v in figures.items() if k not in generic}


def _first_diverged(comparison, names=None) -> tuple[float, list[str]]:
    """The earliest time of divergence among the signals ``names`` (default: all) and the
    signals whose |a - b| exceeded their threshold then; (nan, []) when none did."""
    signals = {n: s for n, s in comparison.signals.items() if names is None or n in names}
    times = [s.time_to_divergence for s in signals.values() if math.isfinite(s.time_to_divergence)]
    if not times:
        return math.nan, []
    ttd = min(times)
    return ttd, [n for n, s in signals.items() if s.time_to_divergence == ttd]


def _summary(prepared, rollouts: dict, comparison, overrides: dict, threshold) -> dict:
    observables = _observables(prepared, rollouts, comparison)
    out: dict = {"scenario": prepared.scenario.name, "backends": {}}
    for backend, r in rollouts.items():
        out["backends"][backend] = {
            "status": r.status.value,
            "message": r.message,
            "t_end": float(r.t[-1]),
            "final_state": dict(zip(r.state_names, r.x[-1].tolist(), strict=True)),
            "observables": observables.get(backend, {}),
        }
    out["reconciled"] = _reconciled(rollouts)
    out["parameters"] = dict(prepared.params)
    out["overrides"] = overrides
    out["perturbation"] = dict(prepared.model_metadata.get("perturbation", {}))
    if comparison is not None:
        out["comparison"] = comparison.as_dict()
        out["comparison"]["threshold_rule"] = (
            THRESHOLD_RULE if threshold == "auto" else f"{threshold:g} for every signal"
        )
        out["comparison"]["first_diverged"] = _first_diverged(comparison)[1]
        ttd, first = _first_diverged(comparison, next(iter(rollouts.values())).state_names)
        out["comparison"]["states_time_to_divergence"] = ttd
        out["comparison"]["states_first_diverged"] = first
    return out


def _write_video(args, prepared, rollouts, bar: Progress):
    """The video a run asked for: ``(VideoInfo, None)``, or ``(None, a one-line problem)``."""
    from sim.api import VideoError, render_rollout

    main = rollouts.get("mujoco") or rollouts["analytic"]
    ghost = rollouts.get("analytic") if "mujoco" in rollouts else None
    bar.start(f"video    {args.video}")
    try:
        info = render_rollout(
            args.video,
            prepared,
            main,
            ghost=ghost,
            camera=args.camera,
            fps=args.fps,
            speedup=args.speedup,
            width=args.width,
            height=args.height,
            progress=bar.frames,
        )
    except (VideoError, OSError, KeyError) as exc:
        return None, str(exc.args[0] if isinstance(exc, KeyError) else exc)
    finally:
        bar.done()
    return info, None


def _cmd_replay(args: argparse.Namespace) -> int:
    import json

    from sim.api import LogError, open_log, replay_check, summary
    from sim.replay import model_from_log, plot

    bar = _progress(args)
    png = Path(args.out or f"{Path(args.log).stem}.png") if args.plot else None
    outputs = {
        ("--out" if args.out else "--plot"): png,
        "--video": args.video,
        "--layout": args.layout,
    }
    try:  # before the log is read: no output may overwrite it or another output
        checks.check_output_paths({"log": args.log}, outputs)
        for name, path in outputs.items():
            if path is not None:
                checks.check_writable_file(name, path)
    except checks.UsageError as exc:
        print(checks.refusal("replay", exc), file=sys.stderr)
        return 2
    try:
        log = open_log(args.log)
        for warning in log.warnings:
            print(f"osmc-sim replay: warning: {warning}", file=sys.stderr)
        if args.video:  # the camera, size and frames against the log's own scene
            t = log["/mujoco/qpos_qvel"].t
            span = float(t[-1] - t[0]) if len(t) else 0.0
            checks.check_video_options(args, model_from_log(log), duration=span)
        out: dict = {}
        if args.summary or not (args.plot or args.video or args.check or args.layout):
            out["summary"] = summary(log)
        if args.layout:
            from sim import foxglove
            from sim.files import write_atomic

            write_atomic(args.layout, json.dumps(foxglove.layout(log), indent=1) + "\n")
            out["layout"] = str(args.layout)
        if args.check:
            bar.start(f"check    {args.log}")
            try:
                out["check"] = replay_check(log, progress=bar)
            finally:
                bar.done()
        if args.plot:
            channel, *fields = args.plot
            plot(log, channel, fields, png)
            out["plot"] = str(png)
        if args.video:
            bar.start(f"video    {args.video}")
            try:
                out["video"] = _replay_video(log, args, bar)
            finally:
                bar.done()
    except (LogError, KeyError, ValueError, OSError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"osmc-sim replay: {message}", file=sys.stderr)
        return 2
    print(json.dumps(out, indent=1, default=str) if args.json else _plain(out))
    if "check" in out and not out["check"]["ok"]:
        print(f"osmc-sim replay: {args.log}: the replay check found differences", file=sys.stderr)
        return 1
    return 0


def _plain(out: dict) -> str:
    """``replay``'s results for a reader: the summary and the check as text
    (:func:`sim.replay.format_summary`, :func:`sim.replay.format_check`), the rest a line
    each."""
    from sim.replay import format_check, format_summary

    parts = []
    for key, value in out.items():
        if key == "summary":
            parts.append(format_summary(value))
        elif key == "check":
            parts.append(format_check(value))
        else:
            parts.append(f"{key}: {value}")
    return "\n".join(parts)


def _replay_video(log, args, bar: Progress) -> str:
    """Re-render the logged MuJoCo qpos (no re-simulation) on the model from the log, with
    the overlay (scenario, t, the logged MuJoCo states with the log's units) and the
    target marker of ``run --video``."""
    import numpy as np

    from sim.api import render_video
    from sim.replay import model_from_log
    from sim.video import log_overlay, log_target_markers

    model = model_from_log(log)
    channel = log["/mujoco/qpos_qvel"]
    qpos = np.column_stack([channel.field(f"qpos[{i}]") for i in range(model.nq)])
    info = render_video(
        args.video,
        model=model,
        qpos=qpos,
        times=channel.t,
        camera=args.camera,
        fps=args.fps,
        speedup=args.speedup,
        width=args.width,
        height=args.height,
        overlay=log_overlay(log),
        markers=log_target_markers(log, model),
        progress=bar.frames,
    )
    return f"{info.path} ({info.frames} frames)"


def _cmd_doctor(args: argparse.Namespace) -> int:
    import json

    from sim.doctor import doctor, format_report

    report = doctor()
    print(json.dumps(report, indent=1, default=str) if args.json else format_report(report))
    problems = [k for k, v in report.items() if not v.get("ok") and not v.get("optional")]
    return 1 if problems else 0


def _add_duration_and_seed(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--duration",
        type=checks.finite_positive(checks.DURATION_CAP_S, "s"),
        help=f"simulated seconds, at most {checks.DURATION_CAP_S:g} s and what the memory "
        "available holds (default: the scenario's)",
    )
    p.add_argument(
        "--seed",
        type=checks.non_negative_int(checks.SEED_CAP),
        help="disturbance realisation, a whole number >= 0 (default: the scenario's)",
    )


def _add_video_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--camera",
        help="a named camera of the scene, checked before the run (default: the free camera)",
    )
    p.add_argument(
        "--fps",
        type=checks.finite_positive(checks.FPS_CAP),
        default=30.0,
        help=f"video frames per second, at most {checks.FPS_CAP:g}",
    )
    p.add_argument(
        "--speedup",
        type=checks.finite_positive(checks.SPEEDUP_CAP),
        default=1.0,
        help=f"simulated s per video s; duration * fps / speedup at most {checks.MAX_FRAMES} "
        "frames",
    )
    pixels = checks.positive_int(checks.PIXELS_CAP)
    limit = "at most the scene's offscreen buffer"
    p.add_argument("--width", type=pixels, default=640, help=f"video width, pixels, {limit}")
    p.add_argument("--height", type=pixels, default=480, help=f"video height, pixels, {limit}")


def _parameter_overrides(args: argparse.Namespace, sc) -> dict[str, float | str]:
    """The scenario parameters ``args`` set: ``--control-period`` and ``--duration`` where
    the scenario declares them (so that the log's metadata, case and parameters, records
    the run actually made), then every ``--set`` (text, as given)."""
    from sim.scenario import ParameterError, parse_assignments

    overrides: dict[str, float | str] = {}
    if args.control_period is not None and "control_dt" in sc.parameters:
        overrides["control_dt"] = args.control_period
    duration = getattr(args, "duration", None)
    if duration is not None and "duration" in sc.parameters:
        overrides["duration"] = duration
    x0 = getattr(args, "x0", None)
    if x0 is not None:
        names = [n for n in sc.parameters if n.startswith("x0.")]
        if len(x0) != len(names):
            states = ", ".join(n[3:] for n in names) or "none"
            raise ParameterError(
                f"--x0: {len(x0)} values for the {len(names)} states of {sc.name} ({states})"
            )
        overrides.update(zip(names, x0, strict=True))
    overrides.update(parse_assignments(args.set or ()))
    return overrides


def _overrides(args: argparse.Namespace, prepared) -> dict[str, Any]:
    """Everything ``args`` changed of the scenario's run, for the summary: each parameter
    given (its resolved value), then the run options given (a control period or duration
    the scenario has no parameter for, the MuJoCo timestep and integrator, the seed)."""
    sc = prepared.scenario
    out: dict[str, Any] = {k: prepared.params[k] for k in _parameter_overrides(args, sc)}
    options = {
        "control_dt": args.control_period if "control_dt" not in sc.parameters else None,
        "duration": getattr(args, "duration", None) if "duration" not in sc.parameters else None,
        "timestep": args.timestep,
        "integrator": args.integrator,
        "seed": args.seed,
    }
    out.update({k: v for k, v in options.items() if v is not None})
    return out


def _prepare(args: argparse.Namespace):
    """The scenario of ``args`` prepared with its ``--set`` values (``--control-period P``
    is ``--set control_dt=P`` where the scenario declares control_dt: the design follows)."""
    from dataclasses import replace

    from sim.api import load, load_controller, prepare
    from sim.perturb import parse_perturbation

    spec = getattr(args, "controller", None)
    if str(args.scenario).endswith(".xml"):
        # An MJCF file of one's own: a scenario built from its linearisation (sim.generic),
        # with a design by name (lqr, smc, osmc-lqr) or a law of one's own (module:name).
        from sim.api import register_mjcf
        from sim.generic import CONTROLLERS

        design = spec if spec in CONTROLLERS else "lqr"
        sc = register_mjcf(args.scenario, design, keyframe=getattr(args, "keyframe", None))
        own = None if spec is None or spec in CONTROLLERS else load_controller(spec)
    else:
        from sim.generic import CONTROLLERS

        if spec in CONTROLLERS:
            raise ValueError(
                f"--controller {spec} designs on the linearisation of an MJCF file: give "
                "path/to/model.xml; on a scenario, a law of one's own is module:factory"
            )
        sc = load(args.scenario)
        own = None if spec is None else load_controller(spec)
    overrides = _parameter_overrides(args, sc)
    duration = getattr(args, "duration", None)
    prepared = prepare(
        sc,
        perturb=parse_perturbation(args.perturb),
        timestep=args.timestep,
        integrator=args.integrator,
        params=overrides,
        controller=own,
    )
    if args.control_period is not None and "control_dt" not in sc.parameters:
        prepared = replace(prepared, case=replace(prepared.case, control_dt=args.control_period))
    if duration is not None and "duration" not in sc.parameters:
        prepared = replace(prepared, case=replace(prepared.case, duration=duration))
    return prepared


def _cmd_run(args: argparse.Namespace) -> int:
    """Both backends (or one) in lockstep, the log written as the run goes
    (:func:`sim.runner.stream`); each rollout kept lean (t, x, u, d: what the summary, the
    figures and the video read), so a long run costs the memory of one piece."""
    import contextlib
    import functools
    import json

    from osmc.rollout import Status
    from sim import signals
    from sim.api import LogError, LogWriter, RunInterrupted, lean, stream, validate

    bar = _progress(args)
    try:
        prepared = _prepare(args)
        check_run(args, prepared)
        backends = ("mujoco", "analytic") if args.backend == "both" else (args.backend,)
        writer = None
        if args.log:
            seed = prepared.scenario.default_seed if args.seed is None else args.seed
            writer = LogWriter(args.log, prepared=prepared, seed=seed)
    except (KeyError, ValueError, TypeError, LogError) as exc:  # TypeError: a bad --controller
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"osmc-sim {args.command}: {message}", file=sys.stderr)
        return 2
    keep = functools.partial(lean, channels=("qpos",) if args.video else ())
    comparison = None
    thresholds = args.threshold
    if len(backends) == 2 and thresholds == "auto":
        thresholds = auto_thresholds(prepared, seed=args.seed)
    bar.start(f"{'+'.join(backends):8s} {prepared.scenario.name}")
    stopped = False
    try:
        with signals.interruptible(), writer or contextlib.nullcontext() as log:
            on_piece = None if log is None else log.write_piece
            options = dict(
                seed=args.seed,
                duration=args.duration,
                on_piece=on_piece,
                keep=keep,
                progress=bar if bar.enabled else None,
            )
            try:
                if len(backends) == 2:
                    comparison, rollouts = validate(prepared, thresholds=thresholds, **options)
                else:
                    rollouts = stream(prepared, backends, **options)
            except RunInterrupted as stop:  # what every backend made, to the log and below
                comparison, rollouts = stop.comparison, stop.rollouts
                stopped = True  # (with no rollout at all when it came before the first piece)
            if log is not None:
                for backend, r in rollouts.items():
                    log.set_backend_status(backend, r.status.value, r.message)
                if comparison is not None:
                    log.write_comparison(comparison)
                worst = next((r for r in rollouts.values() if not r.ok), None)
                if worst is not None:
                    log.set_status(worst.status.value, worst.message)
                elif stopped:
                    log.set_status(Status.INTERRUPTED.value, "interrupted before the first piece")
    except (LogError, OSError) as exc:
        bar.done()
        print(f"osmc-sim {args.command}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # after the run, while finishing the log
        bar.done()
        print(f"osmc-sim {args.command}: {signals.signal_name()}: stopped", file=sys.stderr)
        return signals.exit_code()
    bar.done()
    failed = any(not r.ok for r in rollouts.values())
    interrupted = stopped or any(r.status is Status.INTERRUPTED for r in rollouts.values())
    video = None
    if args.video and not interrupted:
        video, problem = _write_video(args, prepared, rollouts, bar)
        if problem:
            print(f"osmc-sim {args.command}: {problem}", file=sys.stderr)
            return 1
    if getattr(args, "video_only", False):  # render: what it made, and errors
        if video is not None and not args.quiet:
            print(f"wrote {video.path} ({video.frames} frames)")
        if failed and not interrupted:
            line = _reconciled(rollouts)["line"]
            print(f"osmc-sim {args.command}: {line}", file=sys.stderr)
    else:
        summary = _summary(
            prepared, rollouts, comparison, _overrides(args, prepared), args.threshold
        )
        if args.log:
            summary["log"] = str(args.log)
        if video is not None:
            summary["video"] = {"path": str(video.path), "frames": video.frames}
        if args.json:
            print(json.dumps(summary, indent=1, default=float))
        else:
            print(_run_text(summary, rollouts, comparison))
    if interrupted:
        # One line on stderr; the log (finished, status interrupted) holds what ran.
        where = ", ".join(f"{b} at t={r.t[-1]:g} s" for b, r in rollouts.items())
        where = where or "before the first piece"
        print(
            f"osmc-sim {args.command}: {signals.signal_name()}: stopped ({where})", file=sys.stderr
        )
        return signals.exit_code()  # 130 for SIGINT, 143 for SIGTERM
    return 1 if failed else 0


def _names(names: list[str], most: int = 3) -> str:
    """``x3``, ``u2, u3``, ``u4, u4_sw, F1 and 4 more``."""
    if len(names) <= most:
        return ", ".join(names)
    return f"{', '.join(names[:most])} and {len(names) - most} more"


def _run_text(summary: dict, rollouts: dict, comparison) -> str:
    """The human form of a run's summary: what was changed, how each backend ended (its
    final state, its message, the scenario's own figures), whether the backends agree, the
    video made, and the comparison with each signal's threshold and time of divergence."""
    lines = []
    if summary["overrides"]:
        lines.append(
            "overrides: "
            + ", ".join(
                f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                for k, v in summary["overrides"].items()
            )
        )
    if summary["perturbation"]:
        lines.append(
            "perturbation: " + ", ".join(f"{k}={v:g}" for k, v in summary["perturbation"].items())
        )
    for backend, info in summary["backends"].items():
        final = ", ".join(f"{k}={v:.6g}" for k, v in info["final_state"].items())
        lines.append(f"{backend:9s} {info['status']:12s} t_end={info['t_end']:g} s  {final}")
        if info["message"]:
            lines.append(f"          {info['message']}")
        own = _own_figures(rollouts[backend], info["observables"])
        if own:
            lines.append(
                "          observables: " + ", ".join(f"{k}={v:.6g}" for k, v in own.items())
            )
    if not summary["reconciled"]["agree"]:
        lines.append(summary["reconciled"]["line"])
    if "video" in summary:
        lines.append(f"video: {summary['video']['path']} ({summary['video']['frames']} frames)")
    if comparison is not None:
        c = summary["comparison"]
        ttd, first = comparison.time_to_divergence, c["first_diverged"]
        line = "time to divergence " + (
            f"{ttd:g} s ({_names(first)})" if math.isfinite(ttd) else "never"
        )
        ttd_x, first_x = c["states_time_to_divergence"], c["states_first_diverged"]
        if math.isfinite(ttd) and set(first) != set(first_x):
            when = f"{ttd_x:g} s ({_names(first_x)})" if math.isfinite(ttd_x) else "never"
            line += f"; of the states {when}"
        lines.append(f"thresholds: {c['threshold_rule']}")
        lines.append(line)
        head = ("threshold", "max |a-b|", "rms", "final")
        lines.append(f"  {'signal':22s} " + " ".join(f"{h:>10s}" for h in head) + "  diverged at")
        for name, sig in comparison.signals.items():
            at = sig.time_to_divergence
            lines.append(
                f"  {name:22s} {sig.threshold:10.3g} {sig.max_abs:10.3g} {sig.rms:10.3g} "
                f"{sig.final:10.3g}  " + (f"{at:g} s" if math.isfinite(at) else "never")
            )
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(
        prog="osmc-sim",
        description="Optimal sliding-mode control: recompute the dissertation's numbers and "
        "validate its controllers.",
        formatter_class=HelpFormatter,
        epilog="examples:\n  python -m sim published            # recompute every printed "
        "number\n  python -m sim published --only ch2_double_integrator",
    )
    parser.add_argument(
        "--version", action=_VersionAction, help="print the osmc, git and mujoco versions"
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser(
        "published",
        help="recompute every number the dissertation prints; write results/published.*",
        formatter_class=HelpFormatter,
        epilog="example:\n  python -m sim published --out results",
    )
    p.add_argument(
        "--out",
        type=checks.writable_folder,
        default="results",
        help="output folder, checked writable first (default: ./results)",
    )
    p.add_argument("--only", nargs="+", metavar="MODULE", help="only these osmc.published modules")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=_cmd_published)

    p = sub.add_parser(
        "run",
        help="run a scenario on one or both backends and compare them",
        epilog="examples:\n  python -m sim run inverted-pendulum/hjb --backend both\n"
        "  python -m sim run tora/published --duration 2 --json\n"
        "  python -m sim run double-integrator/smc --perturb mass=1.3\n"
        "  python -m sim run inverted-pendulum/hjb --set M=8 epsilon=0.05 x0.x1=1.2\n"
        "  python -m sim run inverted-pendulum/hjb --log run.mcap --video run.mp4\n"
        "parameters: `python -m sim list --parameters` shows every scenario's names,\n"
        "defaults and units\n"
        "exit codes: 0 every backend completed; 1 a backend stopped early (diverged, left its\n"
        "domain, failed), also when the other completed (the summary's `reconciled` line\n"
        "names how each ended), or an output could not be written; 2 bad usage; 130 or 143\n"
        "stopped by SIGINT or SIGTERM",
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "scenario", help="a name from `python -m sim list`, or path/to/model.xml (any MJCF)"
    )
    p.add_argument(
        "--backend",
        choices=("mujoco", "analytic", "both"),
        default="both",
        help="the MuJoCo twin, the reduced model, or both, compared",
    )
    _add_duration_and_seed(p)
    p.add_argument(
        "--control-period",
        "--control-dt",
        dest="control_period",
        type=checks.finite_positive(checks.DURATION_CAP_S, "s"),
        help="s; the same as --set control_dt=... where the scenario declares it",
    )
    p.add_argument(
        "--x0",
        type=checks.state_vector,
        metavar="V1,V2,...",
        help="the initial state, every state in the scenario's order: a scenario's x0.<state> "
        "entries of `list --parameters`; for a model.xml, qpos then qvel in joint order "
        "(e.g. 0,0.1,0,0; a wrong length is refused with the state names); the same as "
        "--set x0.<state>=... for each",
    )
    p.add_argument(
        "--timestep", type=checks.finite_positive(1.0, "s"), help="MuJoCo timestep, s (at most 1)"
    )
    p.add_argument("--integrator", help="MuJoCo integrator: Euler, implicitfast, implicit, RK4")
    p.add_argument(
        "--perturb",
        nargs="*",
        type=checks.perturbation,
        metavar="KEY=FACTOR",
        help="model mismatch, e.g. mass=1.3 joint.hinge.damping=0.5 (factors in [1e-6, 1e6])",
    )
    p.add_argument(
        "--threshold",
        type=_threshold_argument,
        default="auto",
        help=f"divergence threshold of the comparison: auto ({AUTO_RELATIVE:g} x each "
        f"signal's scale, at least {AUTO_FLOOR:g}; the scale is the larger of the signal's "
        "|value| at t = 0 and the initial state's largest |x0_j|, known before the run), or a "
        "finite number >= 0 for every signal (default: auto)",
    )
    p.add_argument(
        "--set",
        nargs="+",
        action="extend",
        metavar="NAME=VALUE",
        help="scenario/design parameters, e.g. M=8 x0.x1=1.2 (see `list --parameters`)",
    )
    p.add_argument(
        "--controller",
        metavar="LAW",
        help="a law of your own instead of the scenario's: module:name or "
        "path/to/file.py:name (a Controller subclass or a function returning one); for a "
        "model.xml, lqr (default), smc or osmc-lqr, designed on its linearisation",
    )
    p.add_argument(
        "--keyframe",
        metavar="NAME",
        help="for a model.xml: the keyframe to linearise about (default: qpos0, at rest)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--log", metavar="PATH", help="write an MCAP log of the run(s)")
    p.add_argument(
        "--video",
        metavar="PATH",
        type=checks.video_path,
        help="render an MP4 or a GIF (the analytic run as a ghost)",
    )
    _add_video_options(p)
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser(
        "replay",
        help="summary, plots, video and an exact replay check from an MCAP log alone",
        epilog="examples:\n  python -m sim replay run.mcap --summary\n"
        "  python -m sim replay run.mcap --plot /mujoco/state x1 x2 --out x.png\n"
        "  python -m sim replay run.mcap --video replay.mp4 --check\n"
        "  python -m sim replay run.mcap --layout run-layout.json   # for Foxglove",
        formatter_class=HelpFormatter,
    )
    p.add_argument("log", help="an .mcap written by `run --log`")
    p.add_argument("--summary", action="store_true", help="scenario, how it ended, figures")
    p.add_argument("--plot", nargs="+", metavar=("CHANNEL", "FIELD"), help="plot fields to PNG")
    p.add_argument("--out", help="PNG path of --plot")
    p.add_argument(
        "--layout",
        metavar="PATH",
        help="write a Foxglove layout for the log's topics (3D view, state and s plots, "
        "the comparison) to PATH (.json; Foxglove: Layouts > Import)",
    )
    p.add_argument(
        "--video", metavar="PATH", type=checks.video_path, help="re-render the logged qpos"
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="replay through mj_forward and mj_step, bit for bit (exit 1 on a difference)",
    )
    p.add_argument("--json", action="store_true", help="print JSON for machines")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_video_options(p)
    p.set_defaults(func=_cmd_replay)

    p = sub.add_parser(
        "doctor",
        help="OpenGL backend, ffmpeg, versions, write permissions",
        epilog="examples:\n  python -m sim doctor\n  python -m sim doctor --json",
        formatter_class=HelpFormatter,
    )
    p.add_argument("--json", action="store_true", help="print JSON for machines")
    p.set_defaults(func=_cmd_doctor)

    p = sub.add_parser(
        "list",
        help="the scenarios with their tags and descriptions",
        epilog="examples:\n  python -m sim list --tag exact-twin\n"
        "  python -m sim list --tag chapter3 --parameters",
        formatter_class=HelpFormatter,
    )
    p.add_argument("--tag", help="only scenarios with this tag")
    p.add_argument(
        "--parameters", action="store_true", help="also each scenario's --set names and defaults"
    )
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser(
        "compare",
        help="compare two logs channel by channel (two backends, runs or versions)",
        epilog="examples:\n  python -m sim compare old.mcap new.mcap\n"
        "  python -m sim compare a.mcap b.mcap --topics /mujoco/state --json",
        formatter_class=HelpFormatter,
    )
    p.add_argument("a", help="an .mcap log")
    p.add_argument("b", help="another .mcap log")
    p.add_argument("--topics", nargs="+", help="channels to compare (default: every shared one)")
    p.add_argument(
        "--threshold",
        type=checks.finite_non_negative(),
        default=0.0,
        help="exit 1 when any field's max |a - b| exceeds it, a finite number >= 0 (default: "
        "0, any difference: the same run gives the same log)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="compare logs of different scenarios or state layouts (the shared fields)",
    )
    p.add_argument("--json", action="store_true", help="print JSON for machines")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser(
        "render",
        help="run a scenario and render its video (the reduced model as a ghost)",
        epilog="examples:\n  python -m sim render quadrotor/published quad.mp4 --camera chase\n"
        "  python -m sim render tora/corrected tora.gif --duration 5 --fps 15 --no-ghost\n"
        "prints one line, the video and its frame count (nothing with --quiet); exit 1, with\n"
        "a line on stderr naming how each backend ended, when one stopped early (the video of\n"
        "what ran is written)",
        formatter_class=HelpFormatter,
    )
    p.add_argument("scenario", help="a name from `python -m sim list`")
    p.add_argument("out", type=checks.video_path, help="the video file (.mp4 or .gif)")
    _add_duration_and_seed(p)
    p.add_argument("--no-ghost", action="store_true", help="the MuJoCo run alone")
    p.add_argument("--set", nargs="+", action="extend", metavar="NAME=VALUE")
    p.add_argument(
        "--perturb",
        nargs="*",
        type=checks.perturbation,
        metavar="KEY=FACTOR",
        help="model mismatch, factors in [1e-6, 1e6]",
    )
    p.add_argument(
        "--quiet",
        action="store_true",
        help="print nothing but errors (no progress bar, not the video's line)",
    )
    _add_video_options(p)
    p.set_defaults(func=_cmd_render, control_period=None, timestep=None, integrator=None)

    p = sub.add_parser(
        "reproduce",
        help="regenerate results/: the report, its figures, clips, tables and summary.json",
        epilog="examples:\n"
        "  python -m sim reproduce                 # everything\n"
        "  python -m sim reproduce --quick         # numbers only, fewer realisations\n"
        "  python -m sim reproduce --out /tmp/r --steps published twins\n"
        "  python -m sim reproduce --verify        # quick run against results/summary.json\n"
        "  python -m sim reproduce --verify --full # everything against it\n"
        "  python -m sim reproduce --executor dask://scheduler:8786\n"
        "time: everything 287 s, --quick 78 s, on the shared 2-core x86_64 machine (AMD\n"
        "EPYC) that made the committed results: the wall time of each step, which reproduce\n"
        "writes to summary.json's timings (results/summary.json has the committed run's);\n"
        "250 s with that machine quieter, 16 min with its two cores busy. On a terminal\n"
        "each step draws a line with its count (cases, figures, runs) and an ETA",
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "--out",
        help="output folder (default: ./results; with --verify a temporary folder)",
    )
    p.add_argument(
        "--verify",
        action="store_true",
        help="recompute (quick unless --full) and compare with --against, a tolerance per "
        "kind of quantity (sim/verify.py); exit 1 with a table when any is out of it",
    )
    p.add_argument("--full", action="store_true", help="with --verify: the full run")
    p.add_argument(
        "--against",
        default="results/summary.json",
        help="with --verify: the committed summary (default: ./results/summary.json)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="fewer realisations, coarser grids, shorter study horizons and clips, no figures",
    )
    p.add_argument(
        "--steps", nargs="+", help="run only these steps (updating an existing summary.json)"
    )
    p.add_argument(
        "--executor",
        type=checks.executor_form,
        help="the sweeps' executor: serial, process (default: a local fork pool) or "
        "dask://HOST:PORT (needs the dask extra; refused unless the scheduler accepts a "
        "connection within 5 s)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser(
        "robustness",
        help="mass/inertia mismatch sweep in MuJoCo; write results/robustness.*",
        epilog="example:\n  python -m sim robustness --seeds 10 --workers 2",
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "--out",
        type=checks.writable_folder,
        default="results",
        help="output folder, checked writable before the sweep (default: ./results)",
    )
    p.add_argument(
        "--seeds",
        type=checks.positive_int(checks.SEEDS_CAP),
        default=10,
        help=f"noise realisations per case, 1 to {checks.SEEDS_CAP}",
    )
    p.add_argument(
        "--workers",
        type=checks.positive_int(checks.WORKERS_CAP),
        default=2,
        help=f"processes (fork), 1 to {checks.WORKERS_CAP}",
    )
    p.add_argument(
        "--scenarios",
        nargs="+",
        help="scenario names (default: all swept; only the double-integrator and pendulum "
        "ones the sweep scores)",
    )
    p.add_argument(
        "--executor",
        type=checks.executor_form,
        help="serial, process (a fork pool of --workers) or dask://HOST:PORT (refused unless "
        "the scheduler accepts a connection within 5 s)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing but errors, no progress")
    p.set_defaults(func=_cmd_robustness)
    return parser


def _warning_line(command: str) -> Callable[..., None]:
    """A ``warnings.showwarning`` that prints one line, ``osmc-sim <command>: warning:
    <message> (<file>:<line>)``, instead of the message and the source line (NumPy's
    overflow and invalid-value warnings of a run that diverges, for one)."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        where = f"{Path(filename).name}:{lineno}"
        print(one_line(f"osmc-sim {command}: warning: {message} ({where})"), file=sys.stderr)

    return show


def main(argv: list[str] | None = None) -> int:
    from sim.video import select_gl_backend

    select_gl_backend()  # MUJOCO_GL is read at the first `import mujoco`
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    try:
        with warnings.catch_warnings():  # restores showwarning when the command ends
            warnings.showwarning = _warning_line(args.command)
            return int(args.func(args))
    except KeyboardInterrupt:  # Ctrl-C outside a backend's loop: one line, the convention
        print(f"osmc-sim {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `python -m sim list | head`: stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
