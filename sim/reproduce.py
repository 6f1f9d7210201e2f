"""``python -m sim reproduce``: regenerate ``results/`` (the report, its figures, clips and
tables, and ``summary.json``) from nothing but the code and the models.

Steps, in order (each timed; the summary keeps the wall times):

1. ``published``: every number of ``osmc.published`` recomputed (``published.json``/``.md``);
   ``noise``: the identification of Tables 2.2-2.3's noise (``noise/``,
   ``osmc.published.ch2_noise``);
   ``quickstart``: the README's quick start, command for command (``quickstart/``);
2. ``figures``: our version of every data figure of Chapters 2-5 (``figures/``);
3. ``twins``: every scenario on both backends, overlaid and compared (``twins/``);
4. ``clips``: one short clip per physical system, rendered from its MCAP log (``clips/``);
5. ``ladder``: the fidelity ladder per physical system;
6. ``timestep``: the timestep and integrator study (``timestep/``);
7. ``sweeps``: the Monte-Carlo sweeps (Tables 2.2-2.3 over 10 and 200 realisations, the
   pendulum's costs over 200, the TORA and quadrotor robustness maps);
8. ``robustness``: the matched-mismatch sweep of LQR, SMC and OSMC in MuJoCo (double
   integrator and pendulum; ``robustness.json``/``.md``);

then ``summary.json`` (every number the report shows) and ``README.md``.

``quick`` keeps every deterministic number identical to the full run (the published
numbers, the twin comparisons at the scenarios' full durations) and shrinks what is
expensive and statistical: fewer realisations (a prefix of the same seeds, so each quick
realisation equals the full run's), coarser robustness grids, shorter study horizons and
clips. ``--verify`` (:mod:`sim.verify`) checks a fresh run, quick or full, against the
committed summary with a tolerance per kind of quantity; ``tests/sim/test_reproduce.py``
runs it.

The runs go through :mod:`sim.api`, as the CLI's do (the job is built on that API and not
part of it, so there is no cycle); the report's own machinery (figures, studies, sweeps)
is imported from its modules, and the quick start runs the CLI as a user does, in
processes of its own.
"""

from __future__ import annotations

import json
import platform
import shutil
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from sim.files import write_atomic
from sim.study import json_ready

__all__ = ["RESULTS", "STEPS", "Meter", "reproduce"]

# The committed results of a checkout (what ``--verify`` compares against from the
# repository root); outputs go to the folder given, by default ``results`` in the cwd.
RESULTS = Path(__file__).resolve().parents[1] / "results"
STEPS = (
    "published",
    "noise",
    "quickstart",
    "figures",
    "twins",
    "clips",
    "ladder",
    "timestep",
    "sweeps",
    "robustness",
)
# The README's quick start, command for command (``python -m sim ...``); its outputs are
# the frames the README shows.
QUICKSTART = (
    (
        "run",
        "inverted-pendulum/hjb",
        "--duration",
        "5",
        "--log",
        "run.mcap",
        "--video",
        "run.mp4",
        "--camera",
        "side",
    ),
    ("replay", "run.mcap", "--summary", "--check"),
    ("replay", "run.mcap", "--plot", "/mujoco/state", "x1", "x2", "--out", "state.png"),
    (
        "replay",
        "run.mcap",
        "--video",
        "pendulum.gif",
        "--camera",
        "side",
        "--fps",
        "10",
        "--width",
        "320",
        "--height",
        "240",
    ),
)
ROBUSTNESS_SEEDS = {False: 10, True: 2}  # noise realisations per (controller, factor)
CLIP_SECONDS = {False: 10.0, True: 2.0}  # simulated seconds per clip, full / quick
# Divergence thresholds of the twin comparisons. An exact twin agrees to rounding (measured
# <= 4e-12): anything above 1e-6 is a difference in the physics. A twin that is not exact
# differs from its first steps by the terms its README names, so there the time to
# divergence is the first time the difference exceeds 5 % of the signal's largest value on
# the reduced model (the twin's response visibly leaving the reduced model's).
EXACT_THRESHOLD = 1e-6
VISIBLE_FRACTION = 0.05


Count = Callable[[int, int], None]
"""``count(done, total)``: how much of a step's work is done, in the step's own unit."""


class Meter(Protocol):
    """What :func:`reproduce` reports progress to (:class:`sim.cli.Progress` is one)."""

    def start(self, label: str) -> Any: ...

    def count(self, done: int, total: int) -> None: ...

    def done(self, note: str = "") -> None: ...


class _NoMeter:
    def start(self, label: str) -> None:
        pass

    def count(self, done: int, total: int) -> None:
        pass

    def done(self, note: str = "") -> None:
        pass


def _each(items: Iterable[Any], count: Count) -> Iterator[Any]:
    """``items``, counting them: ``count(0, n)`` first, then ``count(k, n)`` as the loop
    comes back for the next item after the k-th (its work done)."""
    items = list(items)
    count(0, len(items))
    for k, item in enumerate(items, 1):
        yield item
        count(k, len(items))


def _relative(path: str | Path, root: Path) -> str:
    return Path(path).resolve().relative_to(root.resolve()).as_posix()


def _published(out: Path, count: Count) -> dict[str, Any]:
    from collections import Counter

    from osmc.catalogue import collect, modules
    from sim.published import write_table

    # Module by module (collect's modules, in its order), so that progress counts them.
    entries = []
    for name in _each(modules(), count):
        entries += collect([name])
    twice = sorted(k for k, n in Counter(e.key for e in entries).items() if n > 1)
    if twice:
        raise ValueError(f"published keys given by two modules: {twice}")
    write_table(entries, out)
    rows = [e.as_dict() for e in entries]
    return {"counts": dict(Counter(e["status"] for e in rows)), "entries": rows}


def _noise(out: Path) -> dict[str, Any]:
    from sim.report.noise import noise_identification

    shutil.rmtree(out / "noise", ignore_errors=True)
    return noise_identification(out)


def _quickstart(out: Path, count: Count) -> dict[str, Any]:
    """Run the README's quick start in a scratch folder as a user does, each command a
    process of its own (``python -m sim <command> ... --quiet`` there, on this checkout's
    code); keep its plot and GIF. RuntimeError, with the command and the end of its
    stderr, at the first command that fails."""
    import os
    import subprocess
    import sys
    import tempfile

    target = out / "quickstart"
    shutil.rmtree(target, ignore_errors=True)
    target.mkdir(parents=True)
    # The child imports the ``sim`` this process runs, wherever the scratch folder is.
    root = str(Path(__file__).resolve().parents[1])
    path = os.environ.get("PYTHONPATH")
    env = {**os.environ, "PYTHONPATH": root if not path else os.pathsep.join((root, path))}
    with tempfile.TemporaryDirectory() as tmp:
        for argv in _each(QUICKSTART, count):
            command = [sys.executable, "-m", "sim", *argv, "--quiet"]
            proc = subprocess.run(command, cwd=tmp, env=env, capture_output=True, text=True)
            if proc.returncode != 0:
                tail = "\n".join(proc.stderr.strip().splitlines()[-20:])  # its last lines
                raise RuntimeError(
                    f"the quick start's command `python -m sim {' '.join(argv)} --quiet` "
                    f"exited {proc.returncode}:\n{tail}"
                )
        for name in ("state.png", "pendulum.gif"):
            shutil.copy(Path(tmp) / name, target / name)
    return {
        "commands": [" ".join(("python -m sim", *a)) for a in QUICKSTART],
        "files": [f"quickstart/{n}" for n in ("state.png", "pendulum.gif")],
    }


def _figures(out: Path, quick: bool, cache: dict, count: Count) -> dict[str, Any]:
    # Quick mode draws nothing (a figure save costs ~0.6 s of matplotlib layout); the
    # figures' runs are the twins' runs, which it still computes.
    from sim.report.figures import FIGURES, render_all

    paths: dict[str, Path] = {}
    if not quick:  # render_all of every figure, one at a time so that progress counts them
        for fid in _each(FIGURES, count):
            paths.update(render_all(out / "figures", only=[fid], cache=cache))
    return {
        fid: {
            "id": fid,
            "png": _relative(paths[fid], out) if fid in paths else None,
            "title": spec.title,
            "what": spec.what,
            "scenarios": list(spec.scenarios),
        }
        for fid, spec in FIGURES.items()
    }


def _thresholds(scenario: Any, reduced: Any) -> dict[str, float] | float:
    if scenario.exact_twin:
        return EXACT_THRESHOLD
    signals = {
        **dict(zip(reduced.state_names, reduced.x.T, strict=True)),
        **dict(zip(reduced.input_names, reduced.u.T, strict=True)),
        **dict(zip(reduced.diagnostic_names, reduced.diagnostics.T, strict=True)),
    }
    return {
        name: max(EXACT_THRESHOLD, VISIBLE_FRACTION * float(np.max(np.abs(v), initial=0.0)))
        for name, v in signals.items()
    }


def _twins(out: Path, quick: bool, cache: dict, count: Count) -> dict[str, Any]:
    from sim.api import all_scenarios, compare, prepare
    from sim.report.figures import run_cached
    from sim.report.overlay import render_overlay

    twins = {}
    for sc in _each(all_scenarios(), count):
        case = prepare(sc).case
        reduced = run_cached(sc.name, "analytic", case.duration, cache)
        thresholds = _thresholds(sc, reduced)
        if quick:  # the same comparison, without the overlay figure
            twin = run_cached(sc.name, "mujoco", case.duration, cache)
            comparison = compare(twin, reduced, thresholds=thresholds, observables=sc.figures)
            path, comparison = None, comparison.as_dict()
            comparison["backends"] = {
                n: {"status": r.status.value, "message": r.message, "t_end": float(r.t[-1])}
                for n, r in (("mujoco", twin), ("analytic", reduced))
            }
        else:
            path, comparison = render_overlay(
                sc.name, out / "twins", thresholds=thresholds, cache=cache
            )
        twins[sc.name] = {
            "overlay": None if path is None else _relative(path, out),
            "duration": case.duration,
            "exact_twin": sc.exact_twin,
            "state_names": list(case.plant.state_names),
            "comparison": comparison,
        }
    return twins


def _clips(out: Path, quick: bool, count: Count) -> dict[str, Any]:
    from sim.report.clips import clip_scenarios, render_clip

    clips = {}
    for name in _each(clip_scenarios(), count):
        path = out / "clips" / f"{name.replace('/', '--')}.mp4"
        path.parent.mkdir(parents=True, exist_ok=True)
        info = render_clip(name, path, duration=CLIP_SECONDS[quick])
        clips[name] = {**info, "file": _relative(path, out), "path": _relative(path, out)}
    return clips


def _ladder(quick: bool, count: Count) -> dict[str, Any]:
    from sim.study.ladder import ladder, table_markdown

    result = ladder(quick=quick, progress=count)
    return {**result, "table_markdown": table_markdown(result)}


def _timestep(out: Path, quick: bool, count: Count) -> dict[str, Any]:
    from sim.study.timestep import plot_timestep_study, table_markdown, timestep_study

    result = timestep_study(quick=quick, progress=count)
    plots = plot_timestep_study(result, out / "timestep")
    return {
        **result,
        "plots": [_relative(p, out) for p in plots],
        "table_markdown": table_markdown(result),
    }


def _sweeps(quick: bool, executor: Any, part: Callable[[str], Count]) -> dict[str, Any]:
    from sim.monte_carlo import all_sweeps
    from sim.report.sweep_tables import sweep_markdown

    sweeps = all_sweeps(quick=quick, executor=executor, progress=part)
    return {name: {**s, "table_markdown": sweep_markdown(s)} for name, s in sweeps.items()}


def _robustness(out: Path, quick: bool, executor: Any, count: Count) -> dict[str, Any]:
    from sim.robustness import DOUBLE_INTEGRATOR, FACTORS, PENDULUM, summarise, sweep, write_table

    results = sweep(
        (*DOUBLE_INTEGRATOR, *PENDULUM),
        FACTORS,
        range(ROBUSTNESS_SEEDS[quick]),
        executor=executor,
        progress=count,
    )
    _, md_path = write_table(results, out)
    text = md_path.read_text()
    return {
        "seeds": ROBUSTNESS_SEEDS[quick],
        "factors": list(FACTORS),
        "rows": summarise(results),
        "cases": [
            {
                "scenario": r.case.scenario,
                "factor": r.case.factor,
                "seed": r.case.seed,
                "status": r.status,
                "costs": r.costs,
            }
            for r in results
        ],
        "table_markdown": text,
    }


def _versions() -> dict[str, str]:
    import mujoco
    import scipy

    from sim.log import git_commit

    return {
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "git_commit": git_commit() or "",
    }


def reproduce(
    out: str | Path = "results",
    *,
    quick: bool = False,
    executor: Any = None,
    steps: Iterable[str] | None = None,
    progress: Callable[[str], None] | None = None,
    meter: Meter | None = None,
) -> dict[str, Any]:
    """Regenerate ``out`` (default ``results/`` in the current folder); returns the summary
    (also written as ``summary.json``). ``steps`` runs a subset of :data:`STEPS`, which
    updates those steps in an existing ``summary.json`` of the same mode (and the README,
    once every step is there). ``executor`` goes to the sweeps (:func:`sim.sweep.run_sweep`:
    None for a local process pool, ``"serial"``, or ``"dask://host:port"``).

    ``progress(step)`` is called as each step begins. ``meter`` (a :class:`Meter`, e.g.
    :class:`sim.cli.Progress`) is told what each step has done of its work as it goes:
    ``start(step)``, then ``count(done, total)`` with the step's own unit (published
    modules, quick-start commands, figures, scenarios, clips, ladder rungs, timestep-study
    runs, sweep cases; the sweeps step starts one line per sweep), then ``done()``.

    Only this package's scenarios take part (:func:`sim.scenarios.only_builtin`): the
    results do not depend on what a user's environment registers."""
    from sim.scenarios import only_builtin

    with only_builtin():
        return _reproduce(out, quick, executor, steps, progress, meter)


def _reproduce(out, quick, executor, steps, progress, meter) -> dict[str, Any]:
    out = Path(out)
    chosen = list(STEPS) if steps is None else list(dict.fromkeys(steps))
    unknown = [s for s in chosen if s not in STEPS]
    if unknown:
        raise ValueError(f"unknown step(s) {unknown}; valid steps: {', '.join(STEPS)}")
    out.mkdir(parents=True, exist_ok=True)
    for sub in ("figures", "twins", "clips", "timestep"):
        if sub in chosen:  # a step's folder holds only what this run writes
            shutil.rmtree(out / sub, ignore_errors=True)
    cache: dict = {}
    summary: dict[str, Any] = {"quick": quick, "versions": _versions(), "timings": {}}
    t_all = time.perf_counter()
    bar = _NoMeter() if meter is None else meter
    count = bar.count

    def part(name: str) -> Count:  # one line per sweep of the sweeps step
        bar.start(f"sweeps: {name}")
        return count

    runners: dict[str, Callable[[], Any]] = {
        "published": lambda: _published(out, count),
        "noise": lambda: _noise(out),
        "quickstart": lambda: _quickstart(out, count),
        "figures": lambda: _figures(out, quick, cache, count),
        "twins": lambda: _twins(out, quick, cache, count),
        "clips": lambda: _clips(out, quick, count),
        "ladder": lambda: _ladder(quick, count),
        "timestep": lambda: _timestep(out, quick, count),
        "sweeps": lambda: _sweeps(quick, executor, part),
        "robustness": lambda: _robustness(out, quick, executor, count),
    }
    for step in chosen:
        if progress is not None:
            progress(step)
        t = time.perf_counter()
        if step != "sweeps":  # which starts a line per sweep (part)
            bar.start(step)
        try:
            summary[step] = runners[step]()
        finally:
            bar.done()
        summary["timings"][step] = time.perf_counter() - t
    summary["timings"]["total"] = time.perf_counter() - t_all
    summary = json_ready(summary)
    path = out / "summary.json"
    if set(chosen) != set(STEPS) and path.is_file():
        # A subset of the steps updates their entries of the existing summary (of the same
        # mode); the total is then the sum of the steps' times.
        previous = json.loads(path.read_text())
        if previous.get("quick") == quick:
            timings = {**previous.get("timings", {}), **summary["timings"]}
            timings.pop("total", None)
            timings["total"] = sum(timings.values())
            summary = {**previous, **summary, "timings": timings}
    write_atomic(path, json.dumps(summary, indent=1, sort_keys=False) + "\n")
    if all(step in summary for step in STEPS):
        from sim.report.readme import render

        write_atomic(out / "README.md", render(summary))
    return summary
