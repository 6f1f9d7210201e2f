"""The one look of every report figure: colours, line styles, sizes, resolution, labels.

Conventions (every figure of :mod:`sim.report.figures` and :mod:`sim.report.overlay`):

- **Backends by line style, always**: the reduced model (the ``analytic`` backend, ours) is
  drawn solid, the MuJoCo twin dashed; the dissertation's printed reference (the axis range
  its tick labels imply) dotted grey.
- **Colour**: where an axes shows one signal of one controller, the colour is the backend's
  (:data:`BACKENDS`). Where several signals or controllers share an axes (Fig. 2.6's three
  controls, Fig. 4.1's x1 and x2), each gets a colour of :data:`SERIES_COLORS` in order and
  keeps the backend's line style.
- Sizes: 6.4 x 4 in for a single axes, 6.4 in wide and :data:`PANEL_HEIGHT` per stacked
  panel; PNG at :data:`DPI` dots per inch (files of tens of kB).
- Every axis label carries its unit in parentheses (``"time (s)"``, ``"x1 (m)"``; ``(-)``
  for a dimensionless quantity): :func:`label` refuses a label without one.

Colours are the Okabe-Ito palette (distinguishable with the common colour-vision
deficiencies).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from sim.units import UNITS  # the one table of units, shared with the logs

__all__ = [
    "BACKENDS",
    "DPI",
    "PANEL_HEIGHT",
    "PANEL_WIDTH",
    "PRINTED",
    "SERIES_COLORS",
    "SINGLE_SIZE",
    "UNITS",
    "figure",
    "has_unit",
    "label",
    "legend",
    "line",
    "printed_range",
    "printed_xrange",
    "save",
    "series_color",
    "signal_label",
    "style_axes",
    "title",
    "unit",
]

DPI = 100
PANEL_WIDTH = 6.4  # in
PANEL_HEIGHT = 2.0  # in, per stacked panel
SINGLE_SIZE = (6.4, 4.0)  # in, a figure with one axes
FONT_SIZE = 8.5

BACKENDS: dict[str, dict[str, Any]] = {
    "analytic": {"color": "#0072B2", "linestyle": "-", "linewidth": 1.3, "label": "reduced model"},
    "mujoco": {"color": "#D55E00", "linestyle": "--", "linewidth": 1.1, "label": "MuJoCo twin"},
}
PRINTED: dict[str, Any] = {
    "color": "#7F7F7F",
    "linestyle": ":",
    "linewidth": 0.9,
    "label": "dissertation's axis range",
}
SERIES_COLORS = ("#0072B2", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#D55E00", "#000000")

_RC = {
    "font.size": FONT_SIZE,
    "axes.titlesize": FONT_SIZE,
    "axes.labelsize": FONT_SIZE,
    "legend.fontsize": FONT_SIZE - 1,
    "xtick.labelsize": FONT_SIZE - 0.5,
    "ytick.labelsize": FONT_SIZE - 0.5,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "savefig.dpi": DPI,
    "figure.dpi": DPI,
}

_UNIT_RE = re.compile(r"[\(\[][^\(\)\[\]]+[\)\]]")


def has_unit(text: str) -> bool:
    """True when ``text`` carries a unit in parentheses or brackets."""
    return bool(_UNIT_RE.search(text))


def unit(model: str, signal: str) -> str:
    """The unit of ``signal`` of the model ``model`` ("-" when dimensionless); KeyError for a
    signal no table lists (a label without a unit is refused, not guessed)."""
    table = UNITS.get(model, {})
    if signal not in table:
        raise KeyError(f"no unit for signal {signal!r} of model {model!r}; add it to UNITS")
    return table[signal]


def signal_label(model: str, signal: str, *, display: str | None = None) -> str:
    """``"<display or signal> (<unit>)"``."""
    return f"{display or signal} ({unit(model, signal)})"


def figure(
    nrows: int = 1,
    ncols: int = 1,
    *,
    size: tuple[float, float] | None = None,
    sharex: bool = True,
    extra_height: float = 0.0,
) -> tuple[Figure, list[Axes]]:
    """A figure with ``nrows`` x ``ncols`` axes (a flat list, row-major) in the report's
    style; one axes is :data:`SINGLE_SIZE`, stacked panels :data:`PANEL_HEIGHT` each."""
    if size is None:
        if nrows * ncols == 1:
            size = SINGLE_SIZE
        else:
            size = (PANEL_WIDTH * (1 if ncols == 1 else 0.8 * ncols), PANEL_HEIGHT * nrows + 0.6)
    size = (size[0], size[1] + extra_height)
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=size, dpi=DPI, layout="constrained")
        axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    flat = [ax for row in axes for ax in row]
    for ax in flat:
        style_axes(ax)
    return fig, flat


def style_axes(ax: Axes) -> None:
    """Grid, spines and tick sizes of the report on ``ax`` (made outside :func:`figure`)."""
    ax.grid(True, alpha=_RC["grid.alpha"], linewidth=_RC["grid.linewidth"])
    ax.spines["top"].set_visible(False)
    ax.spines["right"].set_visible(False)
    ax.tick_params(labelsize=_RC["xtick.labelsize"])
    ax.title.set_fontsize(_RC["axes.titlesize"])


def label(ax: Axes, *, x: str | None = None, y: str | None = None, title: str | None = None):
    """Set axis labels (each must carry a unit: ValueError otherwise) and a panel title."""
    for which, text in (("x", x), ("y", y)):
        if text is None:
            continue
        if not has_unit(text):
            raise ValueError(f"the {which} label {text!r} has no unit in parentheses")
        getattr(ax, f"set_{which}label")(text, fontsize=_RC["axes.labelsize"])
    if title is not None:
        ax.set_title(title, fontsize=_RC["axes.titlesize"])


def series_color(index: int) -> str:
    return SERIES_COLORS[index % len(SERIES_COLORS)]


def line(
    ax: Axes,
    x,
    y,
    backend: str,
    *,
    color: str | None = None,
    label: str | None = None,
    step: bool = False,
    gid: str | None = None,
    **kwargs: Any,
):
    """Plot one signal in ``backend``'s style (``color`` overrides the backend's colour for
    an axes with several series; ``step`` draws a held signal as steps)."""
    style: Mapping[str, Any] = BACKENDS[backend]
    (artist,) = ax.plot(
        x,
        y,
        color=color or style["color"],
        linestyle=style["linestyle"],
        linewidth=style["linewidth"],
        label=style["label"] if label is None else label,
        drawstyle="steps-post" if step else "default",
        gid=gid,
        **kwargs,
    )
    return artist


def printed_range(ax: Axes, lo: float, hi: float, *, label: str | None = None) -> None:
    """Dotted guides at the dissertation's axis limits (its outermost tick labels)."""
    for k, value in enumerate((lo, hi)):
        ax.axhline(
            value,
            color=PRINTED["color"],
            linestyle=PRINTED["linestyle"],
            linewidth=PRINTED["linewidth"],
            label=(PRINTED["label"] if label is None else label) if k == 0 else "_nolegend_",
            gid="printed",
            zorder=0.5,
        )


def printed_xrange(ax: Axes, lo: float, hi: float) -> None:
    """Dotted vertical guides at the dissertation's x-axis limits (a trajectory plot)."""
    for value in (lo, hi):
        ax.axvline(
            value,
            color=PRINTED["color"],
            linestyle=PRINTED["linestyle"],
            linewidth=PRINTED["linewidth"],
            label="_nolegend_",
            gid="printed",
            zorder=0.5,
        )


def legend(ax: Axes, *, backends: Sequence[str] = (), **kwargs: Any) -> None:
    """The legend in the report's size, without duplicate labels; ``backends`` adds one
    black entry per backend in its line style (for axes whose colours are series)."""
    handles, labels = ax.get_legend_handles_labels()
    seen: dict[str, Any] = {}
    for h, lab in zip(handles, labels, strict=True):
        if lab and not lab.startswith("_") and lab not in seen:
            seen[lab] = h
    printed = seen.pop(PRINTED["label"], None)
    for b in backends:
        st = BACKENDS[b]
        seen[st["label"]] = Line2D(
            [], [], color="#333333", linestyle=st["linestyle"], linewidth=st["linewidth"]
        )
    if printed is not None:
        seen[PRINTED["label"]] = printed
    if seen:
        ax.legend(
            list(seen.values()),
            list(seen),
            fontsize=_RC["legend.fontsize"],
            framealpha=0.85,
            **kwargs,
        )


def title(fig: Figure, text: str, notes: Sequence[str] = ()) -> None:
    """The figure's title; ``notes`` (a run that stopped early, say) as a second line."""
    if notes:
        text = f"{text}\n{'; '.join(notes)}"
    fig.suptitle(text, fontsize=FONT_SIZE + 0.5)


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as PNG at :data:`DPI` and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with matplotlib.rc_context(_RC):
        fig.savefig(path, dpi=DPI, format="png")
    return path
