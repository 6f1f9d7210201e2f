"""The public API of ``sim``: what a user of the package calls, and what the CLI calls.

Each name is the object of the module it lives in (named below), not a copy or a wrapper:
``sim.api.prepare is sim.runner.prepare``. Nothing is imported with this module; a name is
looked up in its module each time it is read, so that ``import sim.api`` costs nothing
and reading ``prepare`` costs what ``import sim.runner`` does, not what the log writer,
the renderer or the report need. This module imports nothing of :mod:`sim.cli`.

Scenarios (:mod:`sim.scenarios`, :mod:`sim.scenario`, :mod:`sim.generic`)
    ``names(tag=None)``: the registered scenario names, sorted.
    ``all_scenarios()``: every registered Scenario.
    ``load(name)``: the Scenario called ``name`` (KeyError lists the valid ones).
    ``register(*scenarios, replace=False)``: add Scenarios of one's own.
    ``load_controller("module:name")``: a controller factory named as ``--controller``.
    ``Scenario``, ``Case``: what a scenario of one's own is made of.
    ``scenario_for(path, controller="lqr", keyframe=None)``: a Scenario for an MJCF file,
    designed on its linearisation; ``register_mjcf(...)``: the same, registered.

Running (:mod:`sim.runner`, :mod:`sim.prepared`)
    ``prepare(scenario, perturb=, timestep=, integrator=, params=, controller=)``: a
    ``Prepared`` (the models, the Case, the parameters used).
    ``run(scenario, backend="mujoco", seed=, duration=)``: one backend's Rollout.
    ``stream(scenario, backends, on_piece=, keep=, ...)``: backends in lockstep, piece by
    piece; ``lean``: a ``keep`` that holds only t, x and u.
    ``validate(scenario, thresholds=, ...)``: both backends, compared as they go;
    returns ``(comparison, {backend: rollout})``.
    ``RunInterrupted``: what an interrupted ``stream``/``validate`` raises, with what ran.
    ``BACKENDS``: the backend names.

Comparing (:mod:`sim.comparison`)
    ``compare(a, b, thresholds=, observables=)``: two rollouts, signal by signal.

Logs (:mod:`sim.log`, :mod:`sim.log_reader`, :mod:`sim.replay`)
    ``LogWriter(path, prepared=, seed=)``: an MCAP log written as a run goes
    (``on_piece=log.write_piece``); ``write_log(path, rollouts=, prepared=, ...)``: one
    written from finished rollouts.
    ``open_log(path)``: a log read and validated.
    ``summary(log)``: what the run was and how it ended.
    ``replay_check(log)``: the logged states replayed and re-stepped, checked bit for bit.
    ``compare_logs(a, b, topics=, threshold=)``: two logs, channel by channel.
    ``LogError``: a log that cannot be written or read.

Video (:mod:`sim.video`)
    ``render_rollout(path, prepared, rollout, ghost=, camera=, ...)``: a run's video.
    ``render_video(path, model=, qpos=, times=, ...)``: recorded qpos rendered.
    ``VideoError``: bad options, no OpenGL, an encoder failure.

Results (:mod:`sim.reproduce`)
    ``reproduce(out="results", quick=False, steps=None, ...)``: ``results/`` regenerated.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the same names, for type checkers and the import graph's test
    from sim.comparison import compare
    from sim.generic import register_mjcf, scenario_for
    from sim.log import LogError, LogWriter, write_log
    from sim.log_reader import open_log
    from sim.prepared import Prepared
    from sim.replay import compare_logs, replay_check, summary
    from sim.reproduce import reproduce
    from sim.runner import BACKENDS, RunInterrupted, lean, prepare, run, stream, validate
    from sim.scenario import Case, Scenario
    from sim.scenarios import all_scenarios, load, load_controller, names, register
    from sim.video import VideoError, render_rollout, render_video

# Where each name lives: the module it is read from.
_HOMES = {
    "sim.scenarios": ("names", "all_scenarios", "load", "register", "load_controller"),
    "sim.scenario": ("Scenario", "Case"),
    "sim.generic": ("scenario_for", "register_mjcf"),
    "sim.runner": ("prepare", "run", "stream", "validate", "lean", "RunInterrupted", "BACKENDS"),
    "sim.prepared": ("Prepared",),
    "sim.comparison": ("compare",),
    "sim.log": ("LogWriter", "write_log", "LogError"),
    "sim.log_reader": ("open_log",),
    "sim.replay": ("summary", "replay_check", "compare_logs"),
    "sim.video": ("render_rollout", "render_video", "VideoError"),
    "sim.reproduce": ("reproduce",),
}
_HOME = {name: module for module, names_ in _HOMES.items() for name in names_}

__all__ = [
    "BACKENDS",
    "Case",
    "LogError",
    "LogWriter",
    "Prepared",
    "RunInterrupted",
    "Scenario",
    "VideoError",
    "all_scenarios",
    "compare",
    "compare_logs",
    "lean",
    "load",
    "load_controller",
    "names",
    "open_log",
    "prepare",
    "register",
    "register_mjcf",
    "render_rollout",
    "render_video",
    "replay_check",
    "reproduce",
    "run",
    "scenario_for",
    "stream",
    "summary",
    "validate",
    "write_log",
]


def __getattr__(name: str) -> Any:
    """``name`` read from its module at each access (not kept here), so that it is always
    that module's object, including one a test has replaced there."""
    module = _HOME.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
