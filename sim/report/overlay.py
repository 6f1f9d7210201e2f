"""The reduced-vs-MuJoCo overlay of one twin scenario: every state, control and sliding
variable of the two backends on shared time axes, and their difference on a log scale
against the comparison's divergence threshold.

The numbers (max, RMS and final |difference|, time to divergence, the scenario's
observables on both sides) are :func:`sim.comparison.compare`'s, with the MuJoCo rollout as
``a`` and the reduced model as ``b`` (as :func:`sim.runner.validate`). A backend that stops
early (RolloutError) contributes its partial rollout; the figure notes where it stopped.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, MutableMapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from osmc.rollout import Rollout
from sim.comparison import compare
from sim.report import style
from sim.report.figures import run_cached
from sim.scenario import Scenario

__all__ = ["DIFFERENCE_FLOOR", "overlay_figure", "render_overlay", "sliding_variables"]

# |difference| values below this are drawn at it: a log axis cannot show the exact zeros of
# an exact twin (the axis label says so).
DIFFERENCE_FLOOR = 1e-16
_SLIDING = re.compile(r"^s(\d+|_[a-z]+)?$")  # s, s1, s2, s_phi: the laws' sliding variables
_MAX_ROWS_ONE_COLUMN = 6


def sliding_variables(rollout: Rollout) -> tuple[str, ...]:
    """The diagnostics that are a law's sliding variable (``s``, ``s1``, ``s2``, ``s_phi``)."""
    return tuple(n for n in rollout.diagnostic_names if _SLIDING.match(n))


def _shared(ta: np.ndarray, tb: np.ndarray, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Indices (ia, ib) of the sample times two grids share (to ``tol`` s)."""
    j = np.clip(np.searchsorted(tb, ta - tol), 0, max(len(tb) - 1, 0))
    hit = np.abs(tb[j] - ta) <= tol if len(tb) else np.zeros(len(ta), bool)
    return np.nonzero(hit)[0], j[hit]


def _threshold(thresholds: float | Mapping[str, float], name: str) -> float:
    if isinstance(thresholds, Mapping):
        return float(thresholds.get(name, 1e-6))
    return float(thresholds)


def overlay_figure(
    scenario: Scenario,
    mujoco: Rollout,
    analytic: Rollout,
    *,
    thresholds: float | Mapping[str, float] = 1e-6,
    span: float | None = None,
):
    """The overlay figure of two rollouts of ``scenario`` (see the module docstring)."""
    model = scenario.model
    signals: list[tuple[str, str]] = [(n, "state") for n in analytic.state_names]
    signals += [(n, "input") for n in analytic.input_names]
    signals += [(n, "sliding") for n in sliding_variables(analytic) if n in mujoco.diagnostic_names]
    ncols = 1 if len(signals) <= _MAX_ROWS_ONE_COLUMN else 2
    nrows = math.ceil(len(signals) / ncols)
    width = style.PANEL_WIDTH if ncols == 1 else 1.6 * style.PANEL_WIDTH
    height = 1.45 * nrows + 2.4
    fig = Figure(figsize=(width, height), dpi=style.DPI, layout="constrained")
    grid = fig.add_gridspec(nrows + 1, ncols, height_ratios=[1.0] * nrows + [1.5])
    span = float(max(analytic.t[-1], mujoco.t[-1])) if span is None else float(span)
    axes = []
    for k, (name, kind) in enumerate(signals):
        ax = fig.add_subplot(grid[k // ncols, k % ncols], sharex=axes[0] if axes else None)
        style.style_axes(ax)
        axes.append(ax)
        for backend, r in (("analytic", analytic), ("mujoco", mujoco)):
            if kind == "state":
                t, y, step = r.t, r.x[:, r.state_names.index(name)], False
            else:
                t, y, step = r.t_control, r.signal(name), True
            style.line(ax, t, y, backend, step=step, gid=f"{backend}|{scenario.name}|{name}|")
        style.label(ax, y=style.signal_label(model, name))
        ax.set_xlim(0.0, span)
        if k // ncols < nrows - 1 and k + ncols < len(signals):
            ax.tick_params(labelbottom=False)
    style.legend(axes[0], loc="best")
    dax = fig.add_subplot(grid[nrows, :], sharex=axes[0])
    style.style_axes(dax)
    ia, ib = _shared(mujoco.t, analytic.t)
    ca, cb = _shared(mujoco.t_control, analytic.t_control)
    thresholds_drawn: dict[float, list[str]] = {}
    compared = [(n, kind) for n, kind in signals if kind != "input"]
    for k, (name, kind) in enumerate(compared):
        if kind == "state":
            j = analytic.state_names.index(name)
            t = mujoco.t[ia]
            diff = np.abs(mujoco.x[ia, j] - analytic.x[ib, j])
        else:
            t = mujoco.t_control[ca]
            diff = np.abs(mujoco.signal(name)[ca] - analytic.signal(name)[cb])
        dax.semilogy(
            t,
            np.maximum(diff, DIFFERENCE_FLOOR),
            color=style.series_color(k),
            linewidth=0.9,
            label=name,
            gid=f"difference|{scenario.name}|{name}|",
        )
        thresholds_drawn.setdefault(_threshold(thresholds, name), []).append(name)
    for value in thresholds_drawn:
        if value > 0 and math.isfinite(value):
            dax.axhline(value, color="#B00000", linestyle="-.", linewidth=0.9, gid="threshold")
    values = ", ".join(f"{v:g}" for v in thresholds_drawn)
    dax.plot([], [], color="#B00000", linestyle="-.", linewidth=0.9, label=f"threshold {values}")
    style.label(
        dax,
        x="time (s)",
        y="|difference| (signal's unit)",
        title=f"|MuJoCo - reduced model| of the states and s on the shared sample times "
        f"(drawn at {DIFFERENCE_FLOOR:g} where below)",
    )
    dax.set_xlim(0.0, span)
    dax.legend(
        fontsize=style.FONT_SIZE - 1.5,
        ncols=min(8, len(compared) + 1),
        loc="lower left",
        framealpha=0.85,
    )
    notes = []
    for backend, r in (("analytic", analytic), ("mujoco", mujoco)):
        if not r.ok:
            notes.append(
                f"{style.BACKENDS[backend]['label']} stopped at t = {r.t[-1]:.3g} s "
                f"({r.status.value})"
            )
    style.title(fig, f"{scenario.name}: reduced model vs MuJoCo twin", notes)
    return fig


def render_overlay(
    scenario: str | Scenario,
    out_dir: str | Path,
    *,
    duration: float | None = None,
    thresholds: float | Mapping[str, float] = 1e-6,
    cache: MutableMapping | None = None,
) -> tuple[Path, dict[str, Any]]:
    """Run ``scenario`` on both backends (``duration`` s, the scenario's own when None),
    compare them and write ``<out_dir>/overlay-<scenario with '/' as '--'>.png``.

    Returns the PNG's path and the comparison (:meth:`sim.comparison.Comparison.as_dict`,
    thresholds ``thresholds``: one for every signal or a mapping name -> threshold), with
    ``"backends"`` added: each backend's status, message and last sample time. ``cache``
    (a dict) shares the runs with :func:`sim.report.figures.render_all`."""
    from sim.runner import prepare
    from sim.scenarios import load, names

    sc = load(scenario) if isinstance(scenario, str) else scenario
    if sc.name not in names():
        raise KeyError(f"{sc.name!r} is not a registered scenario (the runs go by name)")
    span = prepare(sc).case.duration if duration is None else float(duration)
    mujoco = run_cached(sc.name, "mujoco", span, cache)
    analytic = run_cached(sc.name, "analytic", span, cache)
    comparison = compare(mujoco, analytic, thresholds=thresholds, observables=sc.figures)
    fig = overlay_figure(sc, mujoco, analytic, thresholds=thresholds, span=span)
    path = style.save(fig, Path(out_dir) / f"overlay-{sc.name.replace('/', '--')}.png")
    out = comparison.as_dict()
    out["backends"] = {
        name: {"status": r.status.value, "message": r.message, "t_end": float(r.t[-1])}
        for name, r in (("mujoco", mujoco), ("analytic", analytic))
    }
    return path, out
