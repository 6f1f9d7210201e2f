"""Our version of every figure of Chapters 2-5 that a scenario or a published module
reproduces, laid out like the dissertation's: the same signals, axes and time span, the
panels stacked where the dissertation stacks them.

:data:`FIGURES` maps a figure id to its :class:`FigureSpec`. The id is the dissertation's
figure number (``"fig2.3"``), or that number and a variant for a corrected or limited
design the project adds beside the printed one (``"fig5.3.corrected"``: the same layout for
the scenario ``tora/corrected``). Each figure plots the reduced model (the ``analytic``
backend, solid) and overlays the MuJoCo twin dashed where the scenario has one; figures that
compare controllers (Figs 2.6, 3.15) overlay the controllers. The dissertation's own axis
range (its outermost tick labels, the only part of a plot the reference text keeps) is drawn
as dotted grey guides, so that a curve leaving the printed axes is visible at once.
Colours, styles and sizes: :mod:`sim.report.style`.

Everything runs through :func:`sim.runner.run` (scenarios) or a rollout function of an
``osmc.published`` module (Figs 4.10-4.12, which no scenario covers); a run that stops
early (RolloutError) is plotted as far as it went, with the reason in the figure's title.

Every plotted signal line carries a ``gid`` ``"<backend>|<source>|<signal>|<transform>"``
(transform ``""``, ``"deg"``, ``"abs"``, ``"torque"``, ``"eta"``, or ``"vs:<signal>"`` for a
trajectory plotted against another signal), so a test can tie each line back to the
rollout it came from. A signal that chatters (Fig. 5.8's rotor forces) is drawn as its
range over each pixel column, a band with gid ``"band|<the line's gid>"``, and the line is
its mean over each column (:func:`sim.report.style.line`); every other line holds the
rollout's own samples.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Mapping, MutableMapping, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MultipleLocator

from osmc.published import ch2_double_integrator as ch2
from osmc.published import ch2_lane_change as ch2_lane
from osmc.published import ch3_inverted_pendulum as ch3
from osmc.published import ch4_discrete as ch4
from osmc.published import ch5_dubins_car as ch5_car
from osmc.published import ch5_quadrotor as ch5_quad
from osmc.published import ch5_tora as ch5_tora
from osmc.rollout import Rollout, RolloutError
from sim.report import style

__all__ = [
    "FIGURES",
    "FigureSpec",
    "Panel",
    "Trace",
    "collect_rollouts",
    "describe",
    "render_all",
    "render_figure",
    "run_cached",
    "series",
]

Key = tuple[str, str]  # (scenario name or published rollout function, backend)
Rollouts = Mapping[Key, Rollout]
REDUCED = "analytic"
TWIN = ("analytic", "mujoco")


@dataclass(frozen=True)
class FigureSpec:
    """One report figure.

    Attributes:
        id: ``"fig2.3"``, or ``"fig5.3.corrected"`` for a variant of the printed figure.
        title: the dissertation's caption (short), plus the variant where there is one.
        scenarios: the scenario names it runs (through :func:`sim.runner.run`).
        backends: the backends it runs them on.
        duration: the time span of the dissertation's figure, s (the runs' duration).
        plot: ``plot(rollouts, *, span=None) -> Figure``: rollouts maps (scenario or source,
            backend) to a Rollout; ``span`` (s) the time axis, ``duration`` when None.
        what: one sentence saying what the figure shows.
        sources: ``"module:function"`` rollout functions of ``osmc.published`` modules (no
            argument, reduced model) for figures no scenario covers; keyed with backend
            ``"analytic"``.
    """

    id: str
    title: str
    scenarios: tuple[str, ...]
    backends: tuple[str, ...]
    duration: float
    plot: Callable[..., Figure]
    what: str
    sources: tuple[str, ...] = ()

    @property
    def number(self) -> str:
        """The dissertation's figure number, ``"2.3"``."""
        return ".".join(self.id.removeprefix("fig").split(".")[:2])

    @property
    def needs(self) -> tuple[Key, ...]:
        runs = tuple((s, b) for s in self.scenarios for b in self.backends)
        return runs + tuple((s, REDUCED) for s in self.sources)


@dataclass(frozen=True)
class Trace:
    """One plotted signal: a state, input, disturbance or diagnostic of the rollout by name,
    or a derived one (``transform``): ``"deg"`` (rad -> degree), ``"abs"`` (|signal|),
    ``"torque"`` (the pendulum's xi times J: the disturbance torque d = J xi, N m) or
    ``"eta"`` (the lane change's cross-range velocity U sin(theta_r) + V cos(theta_r), from
    the state). ``name`` is the display name (default: the signal's)."""

    signal: str
    name: str | None = None
    transform: str = ""
    label: str | None = None  # the legend's text (default: the display name)

    @property
    def display(self) -> str:
        return self.name or self.signal

    @property
    def legend(self) -> str:
        return self.label or self.display


@dataclass(frozen=True)
class Panel:
    """One axes: its traces, the panel title (the dissertation's, e.g. ``"x1(t)"``), the
    y label with its unit (computed from the traces when None), the dissertation's y axis
    range (lo, hi) from its outermost tick labels (None: not drawn) and a fixed y range
    where a diverging signal would hide the rest (``ylim``)."""

    traces: tuple[Trace, ...]
    title: str | None = None
    ylabel: str | None = None
    printed: tuple[float, float] | None = None
    ylim: tuple[float, float] | None = None  # a fixed y range (None: autoscaled)


# ------------------------------------------------------------------ signals
@cache
def _pendulum_inertia(scenario: str) -> float:
    """J (kg m^2) of the reduced pendulum the scenario is designed on (read from the MJCF
    by the runner's prepare)."""
    from sim.runner import prepare

    return float(prepare(scenario).case.plant.params.J)


def series(rollout: Rollout, trace: Trace, source: str = "") -> tuple[np.ndarray, np.ndarray, bool]:
    """(time, values, held) of ``trace`` in ``rollout``: states at every sample time, inputs,
    disturbances and diagnostics at the control instants ``t[:-1]`` (held: drawn as steps)."""
    if trace.transform == "eta":
        names = rollout.state_names
        th, U, V = (rollout.x[:, names.index(n)] for n in ("theta_r", "U", "V"))
        return rollout.t, U * np.sin(th) + V * np.cos(th), False
    held = trace.signal not in rollout.state_names
    t = rollout.t_control if held else rollout.t
    y = np.asarray(rollout.signal(trace.signal), dtype=float)
    if trace.transform == "deg":
        y = np.degrees(y)
    elif trace.transform == "abs":
        y = np.abs(y)
    elif trace.transform == "torque":
        y = _pendulum_inertia(source) * y
    elif trace.transform:
        raise ValueError(f"unknown transform {trace.transform!r}")
    return t, y, held


def _trace_unit(model: str, trace: Trace) -> str:
    if trace.transform == "deg":
        return "deg"
    if trace.transform == "torque":
        return style.unit(model, "d")
    if trace.transform == "eta":
        return style.unit(model, "eta")
    return style.unit(model, trace.signal)


def _ylabel(model: str, panel: Panel) -> str:
    if panel.ylabel is not None:
        return panel.ylabel
    names = ", ".join(t.display for t in panel.traces)
    units = list(dict.fromkeys(_trace_unit(model, t) for t in panel.traces))
    return f"{names} ({', '.join(units)})"


_TICKS = {3.0: 0.5, 5.0: 0.5, 8.0: 1.0, 10.0: 1.0, 20.0: 2.0, 50.0: 5.0}


def _time_axis(ax, span: float) -> None:
    """[0, span] with the dissertation's tick spacing for its spans (0, 2, ..., 20 s)."""
    ax.set_xlim(0.0, span)
    step = _TICKS.get(float(span))
    if step is not None:
        ax.xaxis.set_major_locator(MultipleLocator(step))


def _stop_notes(rollouts: Rollouts, keys: Iterable[Key]) -> list[str]:
    notes = []
    for key in keys:
        r = rollouts.get(key)
        if r is not None and not r.ok:
            who = style.BACKENDS[key[1]]["label"]
            notes.append(f"{who} stopped at t = {r.t[-1]:.3g} s ({r.status.value})")
    return notes


def _present(rollouts: Rollouts, source: str, backends: Sequence[str]) -> list[str]:
    return [b for b in backends if (source, b) in rollouts]


# ------------------------------------------------------------- figure kinds
def _time_plot(
    *,
    model: str,
    sources: Sequence[tuple[str, str | None]],
    panels: Sequence[Panel],
    backends: Sequence[str],
    duration: float,
    suptitle: str,
) -> Callable[..., Figure]:
    """Stacked time panels: every panel's traces for every source and backend. Colours: the
    backend's when an axes has one trace of one source, else one per (source, trace), at
    most :data:`sim.report.style.MAX_SERIES_PER_AXES` of them. A trace that chatters is
    drawn as its range and mean per pixel column (:func:`sim.report.style.line`)."""
    for panel in panels:
        if len(sources) * len(panel.traces) > style.MAX_SERIES_PER_AXES:
            raise ValueError(
                f"{suptitle}: {len(sources) * len(panel.traces)} series in one axes; at most "
                f"{style.MAX_SERIES_PER_AXES} keep their colours apart (sim.report.style)"
            )

    def plot(rollouts: Rollouts, *, span: float | None = None) -> Figure:
        span = duration if span is None else float(span)
        fig, axes = style.figure(len(panels))
        several = len(sources) > 1
        for ax, panel in zip(axes, panels, strict=True):
            multi = several or len(panel.traces) > 1
            k = 0
            for source, controller in sources:
                for trace in panel.traces:
                    color = style.series_color(k) if multi else None
                    k += 1
                    parts = [controller] if several else []
                    if len(panel.traces) > 1:
                        parts.append(trace.legend)
                    name = ", ".join(p for p in parts if p)
                    for backend in _present(rollouts, source, backends):
                        t, y, held = series(rollouts[(source, backend)], trace, source)
                        if not multi:
                            label = style.BACKENDS[backend]["label"]
                        else:  # the series' colour in the legend, the backends' styles apart
                            label = name if backend == backends[0] else "_nolegend_"
                        style.line(
                            ax,
                            t,
                            y,
                            backend,
                            color=color,
                            label=label,
                            step=held,
                            gid=f"{backend}|{source}|{trace.signal}|{trace.transform}",
                            dense=True,
                            xspan=(0.0, span),
                            yspan=panel.ylim,
                        )
            if panel.printed is not None:
                style.printed_range(ax, *panel.printed)
            style.label(ax, y=_ylabel(model, panel), title=panel.title)
            if panel.ylim is not None:
                ax.set_ylim(*panel.ylim)
            _time_axis(ax, span)
        style.label(axes[-1], x="time (s)")
        first_multi = several or len(panels[0].traces) > 1
        used = [b for b in backends if any((s, b) in rollouts for s, _ in sources)]
        style.legend(axes[0], backends=used if first_multi else (), loc="best")
        notes = _stop_notes(rollouts, ((s, b) for s, _ in sources for b in backends))
        style.title(fig, suptitle, notes)
        return fig

    return plot


def _xy_plot(
    *,
    model: str,
    source: str,
    x: str,
    y: str,
    backends: Sequence[str],
    printed_x: tuple[float, float] | None,
    printed_y: tuple[float, float] | None,
    suptitle: str,
) -> Callable[..., Figure]:
    """A trajectory: state ``y`` against state ``x`` (Figs 2.11, 5.13)."""

    def plot(rollouts: Rollouts, *, span: float | None = None) -> Figure:
        fig, (ax,) = style.figure(1)
        for backend in _present(rollouts, source, backends):
            r = rollouts[(source, backend)]
            style.line(
                ax,
                r.signal(x),
                r.signal(y),
                backend,
                gid=f"{backend}|{source}|{y}|vs:{x}",
            )
        if printed_y is not None:
            style.printed_range(ax, *printed_y)
        if printed_x is not None:
            style.printed_xrange(ax, *printed_x)
        style.label(ax, x=style.signal_label(model, x), y=style.signal_label(model, y))
        style.legend(ax, loc="best")
        notes = _stop_notes(rollouts, ((source, b) for b in backends))
        style.title(fig, suptitle, notes)
        return fig

    return plot


# ------------------------------------------------------------- the registry
FIGURES: dict[str, FigureSpec] = {}


def _register(
    fig_id: str,
    title: str,
    what: str,
    *,
    model: str,
    scenarios: Sequence[str] = (),
    controllers: Sequence[str | None] | None = None,
    panels: Sequence[Panel] = (),
    duration: float,
    backends: Sequence[str] = TWIN,
    sources: Sequence[str] = (),
    xy: tuple[str, str] | None = None,
    printed_x: tuple[float, float] | None = None,
    printed_y: tuple[float, float] | None = None,
) -> None:
    if fig_id in FIGURES:
        raise ValueError(f"figure {fig_id!r} registered twice")
    number = ".".join(fig_id.removeprefix("fig").split(".")[:2])
    suptitle = f"Fig. {number} (ours): {title}"
    backends = tuple(backends)
    names = tuple(scenarios) + tuple(sources)
    if xy is not None:
        plot = _xy_plot(
            model=model,
            source=names[0],
            x=xy[0],
            y=xy[1],
            backends=backends if scenarios else (REDUCED,),
            printed_x=printed_x,
            printed_y=printed_y,
            suptitle=suptitle,
        )
    else:
        labels = list(controllers) if controllers is not None else [None] * len(names)
        plot = _time_plot(
            model=model,
            sources=list(zip(names, labels, strict=True)),
            panels=panels,
            backends=backends if scenarios else (REDUCED,),
            duration=duration,
            suptitle=suptitle,
        )
    FIGURES[fig_id] = FigureSpec(
        id=fig_id,
        title=title,
        scenarios=tuple(scenarios),
        backends=backends if scenarios else (REDUCED,),
        duration=float(duration),
        plot=plot,
        what=what,
        sources=tuple(sources),
    )


def _p(*signals: str | Trace, title=None, ylabel=None, printed=None, ylim=None) -> Panel:
    traces = tuple(s if isinstance(s, Trace) else Trace(s) for s in signals)
    return Panel(traces, title=title, ylabel=ylabel, printed=printed, ylim=ylim)


# The dissertation's y axis ranges (its outermost tick labels in the reference text) are
# the published modules' FIGURE_AXES, where their readings are judged; here they are drawn
# as visual guides.
# ---- Chapter 2, §2.5.3 (double integrator, 0-20 s)
_DI = "double_integrator"
_2_5_3 = {
    "optimal": "The simulation results of the optimal control",
    "smc": "The simulation results of the conventional sliding mode control",
    "osmc": "The simulation results of the optimal sliding mode control",
}
_U_NAME = {"optimal": "u_opt", "smc": "u_smc", "osmc": "u_opt_smc"}
_WHAT_2_5_3 = {
    "optimal": "the LQR u = -Kx of eq. 2.54",
    "smc": "the conventional SMC of eq. 2.55",
    "osmc": "the OSMC of Table 2.1",
}

_register(
    "fig2.2",
    "One realization of the white noise",
    "The band-limited white noise xi (|xi| < 15, our noise model) of realisation 1, the "
    "disturbance every run of Figs 2.3-2.6 sees.",
    model=_DI,
    scenarios=("double-integrator/optimal",),
    backends=(REDUCED,),
    panels=(_p("xi", printed=ch2.FIGURE_AXES["fig2.2"]["xi"]),),
    duration=ch2.DURATION,
)
for _name, _title in _2_5_3.items():
    (_id,) = ch2.FIGURES[_name]
    _ax = ch2.FIGURE_AXES[_id]
    _register(
        _id,
        _title,
        f"x1, x2 and u of {_WHAT_2_5_3[_name]} from x(0) = (3, 0) under noise realisation 1, "
        "reduced model and MuJoCo twin (an exact twin).",
        model=_DI,
        scenarios=(f"double-integrator/{_name}",),
        panels=(
            _p("x1", title="x1(t)", printed=_ax["x1"]),
            _p("x2", title="x2(t)", printed=_ax["x2"]),
            _p(Trace("u", _U_NAME[_name]), title=f"{_U_NAME[_name]}(t)", printed=_ax["u"]),
        ),
        duration=ch2.DURATION,
    )
_register(
    "fig2.6",
    "Comparison of three controls",
    "x1 of the optimal control, the conventional SMC and the OSMC under the same noise, with "
    "the project's corrected OSMC variant (phi-rate evaluated on s = 0) beside them.",
    model=_DI,
    scenarios=(
        "double-integrator/optimal",
        "double-integrator/smc",
        "double-integrator/osmc",
        "double-integrator/osmc-on-surface",
    ),
    controllers=(
        "optimal control",
        "sliding mode control",
        "optimal sliding mode control",
        "OSMC on s = 0 (corrected)",
    ),
    panels=(_p("x1", printed=ch2.FIGURE_AXES["fig2.6"]["x1"]),),
    duration=ch2.DURATION,
)

# ---- Chapter 2, §2.7.2 (lane change, 0-3 s)
_LC = "lane_change"
_LANE = "lane-change/min-energy-osmc"
_register(
    "fig2.9",
    "Time responses of cross range yE(t) and cross range velocity eta(t)",
    "The lateral offset y_E and its rate eta of the minimum-energy OSMC lane change (0 -> 5 m "
    "in 3 s at 30 m/s) on the nonlinear bicycle model and on the planar rigid-body twin.",
    model=_LC,
    scenarios=(_LANE,),
    panels=(
        _p(
            Trace("y_E", label="cross range y_E (m)"),
            Trace("eta", transform="eta", label="cross range velocity eta (m/s)"),
            printed=ch2_lane.FIGURE_AXES["fig2.9"]["y_E"],
        ),
    ),
    duration=ch2_lane.T_FINAL,
)
_register(
    "fig2.10",
    "Time response of the longitudinal velocity U(t)",
    "The forward speed U of the centre of gravity during the 3 s lane change, bicycle model "
    "and rigid-body twin.",
    model=_LC,
    scenarios=(_LANE,),
    panels=(
        _p(
            "U",
            ylabel="longitudinal velocity U (m/s)",
            printed=ch2_lane.FIGURE_AXES["fig2.10"]["U"],
        ),
    ),
    duration=ch2_lane.T_FINAL,
)
_register(
    "fig2.11",
    "Trajectory of the automatic steering controlled vehicle: xE vs. yE",
    "The path of the centre of gravity (down range x_E against cross range y_E) during the 3 s "
    "lane change, bicycle model and rigid-body twin.",
    model=_LC,
    scenarios=(_LANE,),
    xy=("x_E", "y_E"),
    printed_x=ch2_lane.FIGURE_AXES["fig2.11"]["x_E"],
    printed_y=ch2_lane.FIGURE_AXES["fig2.11"]["y_E"],
    duration=ch2_lane.T_FINAL,
)

# ---- Chapter 3, §3.6 (inverted pendulum, 0-20 s)
_IP = "inverted_pendulum"
_APPROACH = {
    "hjb": ("HJB equation approach", "the HJB power series (order 5)"),
    "clf": ("CLF approach", "the CLF with Sontag's formula"),
    "sdre": ("SDRE approach", "the SDRE solved online"),
}
_SIG_3 = (("x1", "Response of x1(t)"), ("x2", "Response of x2(t)"))
_SIG_3 += (("s", "Response of s(t)"), ("u", "Control input u(t)"))
_WHAT_3 = {
    "x1": "the pendulum angle x1 (0 = upright)",
    "x2": "the angular rate x2",
    "s": "the sliding variable s = x1 + x2 + phi of eq. 3.74",
    "u": "the control u (torque / J)",
}
_register(
    "fig3.2",
    "The exogenous disturbance",
    "The disturbance torque d = J xi (|d| < 0.05 N m, our band-limited noise model) the §3.6 "
    "runs see.",
    model=_IP,
    scenarios=("inverted-pendulum/hjb",),
    backends=(REDUCED,),
    panels=(_p(Trace("xi", "d", transform="torque"), printed=ch3.FIGURE_AXES["fig3.2"]["d"]),),
    duration=ch3.DURATION,
)
for _a, (_label, _how) in _APPROACH.items():
    for _id, (_sig, _cap) in zip(ch3.FIGURES[_a][:4], _SIG_3, strict=True):
        _register(
            _id,
            f"{_cap} using {_label}",
            f"{_WHAT_3[_sig][0].upper()}{_WHAT_3[_sig][1:]} of the OSMC with {_how} from "
            "x(0) = (pi/2, 0) under the noise, reduced model and MuJoCo twin (an exact twin).",
            model=_IP,
            scenarios=(f"inverted-pendulum/{_a}",),
            panels=(_p(_sig, title=f"{_sig}(t)", printed=ch3.FIGURE_AXES[_id][_sig]),),
            duration=ch3.DURATION,
        )
_register(
    "fig3.15",
    "Responses of x1(t) of three approaches",
    "x1 of the three OSMC designs (HJB, CLF, SDRE surfaces) overlaid, reduced model and MuJoCo "
    "twin.",
    model=_IP,
    scenarios=tuple(f"inverted-pendulum/{a}" for a in ("hjb", "sdre", "clf")),
    controllers=("HJB", "SDRE", "CLF"),
    panels=(_p("x1", printed=ch3.FIGURE_AXES["fig3.15"]["x1"]),),
    duration=ch3.DURATION,
)

# ---- Chapter 4, §4.2.3 (sampled double integrator, 0-10 s) and §4.3.4 (0-5 s)
for _i, (_fx, _fs, _fu) in ch4.FIGURES.items():
    _c = ch4.CONTROLLERS[_i]
    _when = f"using Controller {_i} when T = {_c.T:g}"
    _sc = f"double-integrator/odsmc-controller{_i}"
    _how = (
        f"the discrete ODSMC controller {_i} of Table 4.1 (T = {_c.T:g} s, zero-order hold) "
        "under the disturbance 4.38"
    )
    _ax_x = ch4.FIGURE_AXES[_fx]["x1"]  # one axis for x1 and x2
    _ax_s, _ax_u = ch4.FIGURE_AXES[_fs]["s"], ch4.FIGURE_AXES[_fu]["u"]
    _register(
        _fx,
        f"Response of the system state x {_when}",
        f"x1 and x2 of {_how}, reduced model and MuJoCo twin (an exact twin).",
        model=_DI,
        scenarios=(_sc,),
        panels=(_p("x1", "x2", printed=_ax_x),),
        duration=ch4.DURATION_FIGS_4_1_TO_4_9,
    )
    _register(
        _fs,
        f"Response of the switching function s {_when}",
        f"The switching function s_k = C x_k of {_how}, held over each period.",
        model=_DI,
        scenarios=(_sc,),
        panels=(_p(Trace("s", "s_k"), printed=_ax_s),),
        duration=ch4.DURATION_FIGS_4_1_TO_4_9,
    )
    _register(
        _fu,
        f"Control input of Controller {_i} when T = {_c.T:g}",
        f"The control u_k of {_how}, held over each period.",
        model=_DI,
        scenarios=(_sc,),
        panels=(_p(Trace("u", "u_k"), printed=_ax_u),),
        duration=ch4.DURATION_FIGS_4_1_TO_4_9,
    )
_DSO = "discrete_second_order"
_SRC_4_10 = "osmc.published.ch4_discrete:fig_4_10_to_4_12_rollout"
_HOW_4_10 = (
    "the switched-gain ODSMC (4.74) on the discrete system 4.87 with d_k = [0.09, -0.05] x_k "
    "from x(0) = (1, 0) (reduced model only: no physical twin)"
)
_register(
    "fig4.10",
    "Response of the system state x",
    f"x1 and x2 of {_HOW_4_10}.",
    model=_DSO,
    sources=(_SRC_4_10,),
    panels=(_p("x1", "x2", printed=ch4.FIGURE_AXES["fig4.10"]["x1"]),),
    duration=ch4.DURATION_FIGS_4_10_TO_4_12,
)
_register(
    "fig4.11",
    "|sk| and deltak(xk)",
    f"|s_k| against the boundary layer delta_k(x_k) of 4.76 for {_HOW_4_10}.",
    model=_DSO,
    sources=(_SRC_4_10,),
    panels=(
        _p(
            Trace("delta", "delta_k"),
            Trace("s", "|s_k|", transform="abs"),
            printed=ch4.FIGURE_AXES["fig4.11"]["s"],
        ),
    ),
    duration=ch4.DURATION_FIGS_4_10_TO_4_12,
)
_register(
    "fig4.12",
    "Control input uk",
    f"The control u_k of {_HOW_4_10}.",
    model=_DSO,
    sources=(_SRC_4_10,),
    panels=(_p(Trace("u", "u_k"), printed=ch4.FIGURE_AXES["fig4.12"]["u"]),),
    duration=ch4.DURATION_FIGS_4_10_TO_4_12,
)

# ---- Chapter 5, §5.2.3 (TORA, 0-10 s)
_TORA = {
    "published": ("", "the cascade SMC of Table 5.2"),
    "text_gain": (" (the text's gain M(x))", "the Table 5.2 surface with the text's M(x)"),
    "corrected": (
        " (corrected surface)",
        "the corrected cascade SMC (true sliding poles -2, -0.15 +- 1j)",
    ),
}
for _v, (_suffix, _how) in _TORA.items():
    _tail = "" if _v == "published" else f".{_v}"
    _sc = f"tora/{_v.replace('_', '-')}"
    _register(
        f"fig5.3{_tail}",
        f"The response of position z1 and angle theta1{_suffix}",
        f"The platform position z1 and rotor angle theta1 of {_how} from the Table 5.1 initial "
        "state, reduced model and MuJoCo twin (an exact twin).",
        model="tora",
        scenarios=(_sc,),
        panels=(
            _p("z1", title="z1(t)", printed=ch5_tora.FIGURE_AXES["fig5.3"]["z1"]),
            _p("theta1", title="theta1(t)", printed=ch5_tora.FIGURE_AXES["fig5.3"]["theta1"]),
        ),
        duration=ch5_tora.FIGURE_DURATION,
    )
    _register(
        f"fig5.4{_tail}",
        f"The control input v{_suffix}",
        f"The rotor torque v of {_how}, reduced model and MuJoCo twin.",
        model="tora",
        scenarios=(_sc,),
        panels=(_p("v", title="v(t)", printed=ch5_tora.FIGURE_AXES["fig5.4"]["v"]),),
        duration=ch5_tora.FIGURE_DURATION,
    )

# ---- Chapter 5, §5.2.4 (quadrotor, 0-50 s)
_QUAD = {
    "published": ("", "the published flight controller (Table 5.4)"),
    "nonnegative_thrust": (
        " (rotors that only push)",
        "the published flight controller behind rotors clipped to 0 <= F_i <= F_max",
    ),
}
for _v, (_suffix, _how) in _QUAD.items():
    _tail = "" if _v == "published" else f".{_v}"
    _sc = f"quadrotor/{_v.replace('_', '-')}"
    _q = {"model": "quadrotor", "scenarios": (_sc,), "duration": ch5_quad.DURATION}
    _from = "from the Table 5.3 initial state, reduced model and rigid-body twin"
    _qa = ch5_quad.FIGURE_AXES
    _register(
        f"fig5.6{_tail}",
        f"Position outputs x, y, z{_suffix}",
        f"The position of the centre of mass under {_how} {_from}.",
        panels=tuple(_p(n, title=f"{n}(t)", printed=_qa["fig5.6"][n]) for n in ("x", "y", "z")),
        **_q,
    )
    _register(
        f"fig5.7{_tail}",
        f"Angle outputs theta, psi, phi{_suffix}",
        f"Pitch theta, roll psi and yaw phi (degrees) under {_how} {_from}.",
        panels=tuple(
            _p(Trace(n, transform="deg"), title=f"{n}(t)", printed=_qa["fig5.7"][n])
            for n in ("theta", "psi", "phi")
        ),
        **_q,
    )
    if _v == "published":
        _forces = "The rotor forces F1..F4"
        _traces = [(f"F{i}",) for i in range(1, 5)]
        _f_lim = None
    else:  # the law's command and what the clipped rotors produce
        _forces = (
            "The rotor forces F1..F4 the law commands and the clipped rotors apply (the "
            "commands leave the axis as the vehicle is lost)"
        )
        _traces = [
            (Trace(f"F{i}", label="commanded"), Trace(f"F{i}_applied", label="applied"))
            for i in range(1, 5)
        ]
        _f_lim = (-30.0, 110.0)  # N: the rotors' range 0..100 N and some of the commands'

    _register(
        f"fig5.8{_tail}",
        f"Control inputs F1, F2, F3, F4{_suffix}",
        f"{_forces} under {_how} {_from}.",
        panels=tuple(
            _p(
                *_traces[i - 1],
                title=f"F{i}(t)",
                ylabel=f"F{i} (N)",
                printed=_qa["fig5.8"][f"F{i}"],
                ylim=_f_lim,
            )
            for i in range(1, 5)
        ),
        **_q,
    )
    if _v == "published":
        _register(
            "fig5.9",
            "Rate bounded control u1 and its reference u1d",
            f"The rate-bounded thrust input u1 and the PID reference u1d it tracks under {_how} "
            f"{_from}.",
            panels=(_p("u1", Trace("u1_d", "u1d"), printed=_qa["fig5.9"]["u1"]),),
            **_q,
        )

# ---- Chapter 5, §5.3.3 (Dubins car, 0-8 s)
_CAR = {
    "published": ("", "the two-stage chained-form SMC of Table 5.5"),
    "single_interval": (
        " (corrected: one interval, Delta = T)",
        "the corrected single-interval chained-form SMC",
    ),
}
for _v, (_suffix, _how) in _CAR.items():
    _tail = "" if _v == "published" else f".{_v}"
    _sc = f"dubins-car/{_v.replace('_', '-')}"
    _from = "from (3, 1, 0, 0), kinematic car (eq. 5.36) and wheeled MuJoCo car"
    _c = {"model": "car", "scenarios": (_sc,), "duration": ch5_car.DURATION}
    _ca = ch5_car.FIGURE_AXES
    _register(
        f"fig5.11{_tail}",
        f"Time evolution of x(t), y(t), theta(t), phi(t){_suffix}",
        f"The car's pose and steering angle under {_how} {_from}.",
        panels=(
            _p(
                "x",
                "y",
                "theta",
                "phi",
                ylabel="x, y (m); theta, phi (rad)",
                printed=_ca["fig5.11"]["x"],
            ),
        ),
        **_c,
    )
    _register(
        f"fig5.12{_tail}",
        f"Time evolution of the forward velocity control v1(t) and the steering velocity "
        f"control v2(t){_suffix}",
        f"The two velocity inputs commanded by {_how} {_from}.",
        panels=(
            _p("v1", title="v1(t)", printed=_ca["fig5.12"]["v1"]),
            _p("v2", title="v2(t)", printed=_ca["fig5.12"]["v2"]),
        ),
        **_c,
    )
    _register(
        f"fig5.13{_tail}",
        f"The x-y trajectory of the Dubin's car{_suffix}",
        f"The path of the rear-axle midpoint in the plane under {_how} {_from}.",
        xy=("x", "y"),
        printed_x=_ca["fig5.13"]["x"],
        printed_y=_ca["fig5.13"]["y"],
        **_c,
    )
    _register(
        f"fig5.14{_tail}",
        f"Time evolution of the two switching functions s1(t) and s2(t){_suffix}",
        f"The switching functions s1 and s2 of {_how} {_from}.",
        panels=(_p("s1", "s2", printed=_ca["fig5.14"]["s1"]),),
        **_c,
    )


def _sort_key(fig_id: str) -> tuple:
    parts = fig_id.removeprefix("fig").split(".")
    return (int(parts[0]), int(parts[1]), ".".join(parts[2:]))


FIGURES = dict(sorted(FIGURES.items(), key=lambda kv: _sort_key(kv[0])))


# ------------------------------------------------------------------ running
@cache
def _source_function(path: str) -> Callable[[], Rollout]:
    module, _, name = path.partition(":")
    if not module.startswith("osmc.published.") or not name:
        raise ValueError(f"a figure source must be 'osmc.published.<module>:<function>': {path!r}")
    return getattr(importlib.import_module(module), name)


def run_cached(
    scenario: str, backend: str, duration: float, cache: MutableMapping | None = None
) -> Rollout:
    """:func:`sim.runner.run` of ``scenario`` on ``backend`` for ``duration`` s, kept in
    ``cache`` under (scenario, backend, duration); a run that stops early (RolloutError)
    gives its partial rollout (plotted as far as it went, the stop noted in the figure's title)."""
    from sim.runner import run

    key = (scenario, backend, float(duration))
    if cache is not None and key in cache:
        return cache[key]
    try:
        rollout = run(scenario, backend, duration=float(duration))
    except RolloutError as err:
        rollout = err.rollout
    if cache is not None:
        cache[key] = rollout
    return rollout


def collect_rollouts(
    spec: FigureSpec,
    *,
    quick: bool = False,
    duration: float | None = None,
    cache: MutableMapping | None = None,
) -> dict[Key, Rollout]:
    """Every rollout ``spec`` needs: its scenarios on its backends for the figure's span (or
    ``min(duration, span)`` when ``duration`` is given: a shortened figure, for tests) and
    its published rollout functions. ``cache`` (a dict) shares runs between figures.
    ``quick`` may only reduce realisations; no figure here averages realisations, so it
    changes nothing today."""
    del quick
    span = spec.duration if duration is None else min(float(duration), spec.duration)
    store: MutableMapping = {} if cache is None else cache
    out: dict[Key, Rollout] = {}
    for name in spec.scenarios:
        for backend in spec.backends:
            out[(name, backend)] = run_cached(name, backend, span, store)
    for source in spec.sources:
        key = (source, REDUCED, None)
        if key not in store:
            store[key] = _source_function(source)()
        out[(source, REDUCED)] = store[key]
    return out


def _span(spec: FigureSpec, duration: float | None) -> float:
    if duration is None or not spec.scenarios:
        return spec.duration
    return min(float(duration), spec.duration)


def render_figure(
    fig_id: str,
    out_dir: str | Path,
    *,
    quick: bool = False,
    duration: float | None = None,
    cache: MutableMapping | None = None,
) -> Path:
    """Run what figure ``fig_id`` needs and write ``<out_dir>/<fig_id>.png``.

    ``quick`` may reduce realisations only (it changes nothing here: see
    :func:`collect_rollouts`); ``duration`` (s) shortens the runs and the time axis, which
    changes the figure: for tests only. ``cache`` shares runs between calls."""
    if fig_id not in FIGURES:
        raise KeyError(f"unknown figure {fig_id!r}; valid figures: {', '.join(FIGURES)}")
    spec = FIGURES[fig_id]
    rollouts = collect_rollouts(spec, quick=quick, duration=duration, cache=cache)
    fig = spec.plot(rollouts, span=_span(spec, duration))
    return style.save(fig, Path(out_dir) / f"{fig_id}.png")


def render_all(
    out_dir: str | Path,
    *,
    quick: bool = False,
    only: Iterable[str] | None = None,
    duration: float | None = None,
    cache: MutableMapping | None = None,
) -> dict[str, Path]:
    """Render every figure of :data:`FIGURES` (or those in ``only``) into ``out_dir``,
    each scenario run once per backend (``cache``, a dict, keeps the runs: pass the same to
    :func:`sim.report.overlay.render_overlay` to reuse them); returns id -> PNG path in
    figure order."""
    ids = list(FIGURES) if only is None else list(dict.fromkeys(only))
    unknown = [i for i in ids if i not in FIGURES]
    if unknown:
        raise KeyError(f"unknown figure(s) {unknown}; valid figures: {', '.join(FIGURES)}")
    shared: MutableMapping = {} if cache is None else cache
    return {
        i: render_figure(i, out_dir, quick=quick, duration=duration, cache=shared)
        for i in sorted(ids, key=_sort_key)
    }


def describe() -> list[dict[str, object]]:
    """One row per figure (id, title, what, scenarios, sources, backends, duration): the
    report's index."""
    return [
        {
            "id": s.id,
            "title": s.title,
            "what": s.what,
            "scenarios": list(s.scenarios),
            "sources": list(s.sources),
            "backends": list(s.backends),
            "duration": s.duration,
        }
        for s in FIGURES.values()
    ]
