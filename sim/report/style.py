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

Colours are the Okabe-Ito palette (:data:`OKABE_ITO`; Okabe & Ito, "Color Universal
Design", 2008), ordered in :data:`SERIES_COLORS` so that the first
:data:`MAX_SERIES_PER_AXES` colours are the most distinct: every pair of them differs by a
CIEDE2000 distance of 19.96 or more (sky blue against blue under tritanopia) in normal
vision and under each simulated dichromacy (protanopia, deuteranopia, tritanopia; Machado et
al. 2009, severity 1), all seven by 22.2 or more in normal vision
(``tests/sim/test_report_figures.py`` computes the distances).
No axes of the report carries more than :data:`MAX_SERIES_PER_AXES` series.

- **Chatter**: a time series that reverses direction several times within one pixel column
  of its axes (a sliding-mode control switching every sample, say) would fill its panel
  solid. :func:`line` with ``dense=True`` draws it as its range over each pixel column (a
  light band in the series' colour for the solid backend, the band's outline in the line
  style for the dashed one, so that two bands do not mix) and its mean over the column
  (the line, in the series' style): the band says where the signal goes, the line what it
  averages to (:func:`column_envelope`, :func:`chatters`).
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from sim.files import replacing
from sim.units import units  # the scenarios' units, shared with the logs

__all__ = [
    "BACKENDS",
    "BAND_ALPHA",
    "CHATTER_COLUMNS",
    "CHATTER_HEIGHT",
    "CHATTER_REVERSALS",
    "DPI",
    "MAX_SERIES_PER_AXES",
    "OKABE_ITO",
    "PANEL_HEIGHT",
    "PANEL_WIDTH",
    "PRINTED",
    "SERIES_COLORS",
    "SINGLE_SIZE",
    "STYLE_KEY_COLOR",
    "Envelope",
    "chatters",
    "column_envelope",
    "columns_of",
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
    "wrap",
]

DPI = 100
PANEL_WIDTH = 6.4  # in
PANEL_HEIGHT = 2.0  # in, per stacked panel
SINGLE_SIZE = (6.4, 4.0)  # in, a figure with one axes
FONT_SIZE = 8.5

OKABE_ITO: dict[str, str] = {  # the palette's colours but yellow (too light on white)
    "blue": "#0072B2",
    "orange": "#E69F00",
    "sky blue": "#56B4E9",
    "black": "#000000",
    "vermillion": "#D55E00",
    "bluish green": "#009E73",
    "reddish purple": "#CC79A7",
}
# In this order the first four are pairwise >= 19.96 CIEDE2000 apart under normal vision
# and each simulated dichromacy (the old order's first four: 10.9, blue beside bluish green
# 12 under tritanopia, hard to tell apart as thin lines in normal vision, Fig. 2.6).
SERIES_COLORS: tuple[str, ...] = tuple(OKABE_ITO.values())
MAX_SERIES_PER_AXES = 4
BACKENDS: dict[str, dict[str, Any]] = {
    "analytic": {
        "color": OKABE_ITO["blue"],
        "linestyle": "-",
        "linewidth": 1.3,
        "label": "reduced model",
    },
    "mujoco": {
        "color": OKABE_ITO["vermillion"],
        "linestyle": "--",
        "linewidth": 1.1,
        "label": "MuJoCo twin",
    },
}
PRINTED: dict[str, Any] = {
    "color": "#7F7F7F",
    "linestyle": ":",
    "linewidth": 0.9,
    "label": "dissertation's axis range",
}
# Legend entries that stand for a line style only (a backend where the colours are
# series): grey, like the printed guides, so that no series colour means two things.
STYLE_KEY_COLOR = "#7F7F7F"
BAND_ALPHA = 0.28  # opacity of a chattering series' per-column range
# A series chatters when its direction reverses at least CHATTER_REVERSALS times within a
# pixel column, over at least CHATTER_HEIGHT of its whole range, in at least
# CHATTER_COLUMNS columns (a smooth curve reverses at most once per column).
CHATTER_REVERSALS = 3
CHATTER_COLUMNS = 10
CHATTER_HEIGHT = 0.02  # of the series' whole range: ~3 px of a 150 px panel
BAND_LABEL = "chatter: range per pixel column (line: its mean)"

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
    table = units(model)
    if signal not in table:
        raise KeyError(
            f"no unit for signal {signal!r} of model {model!r}; declare it in its scenarios' units"
        )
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


@dataclass(frozen=True)
class Envelope:
    """A series reduced to pixel columns: ``t`` the centres of the columns that hold a
    sample (s), ``mean``, ``lo`` and ``hi`` the mean, min and max of those samples."""

    t: np.ndarray
    mean: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def columns_of(ax: Axes) -> int:
    """The pixel columns of ``ax`` by its place in its grid under the figure's default
    margins, which no layout changes (the constrained layout then gives an axes about 15 %
    more: a column of :func:`column_envelope` is at most one pixel)."""
    fig = ax.get_figure(root=True)
    spec = ax.get_subplotspec()
    box = spec.get_position(fig) if spec is not None else ax.get_position(original=True)
    return max(1, int(box.width * fig.get_figwidth() * fig.dpi))


def _column_index(x: np.ndarray, x0: float, x1: float, columns: int) -> np.ndarray:
    width = (x1 - x0) / columns
    return np.clip(np.floor((x - x0) / width).astype(int), 0, columns - 1)


def column_envelope(x, y, x0: float, x1: float, columns: int) -> Envelope:
    """Mean, min and max of the samples (``x`` increasing) of ``y`` in each of ``columns``
    equal columns of [x0, x1]; samples outside it or not finite are left out."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = (x >= x0) & (x <= x1) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if not len(x):
        empty = np.zeros(0)
        return Envelope(empty, empty, empty, empty)
    idx = _column_index(x, x0, x1, columns)
    starts = np.flatnonzero(np.r_[True, idx[1:] != idx[:-1]])
    counts = np.diff(np.r_[starts, len(y)])
    width = (x1 - x0) / columns
    return Envelope(
        t=x0 + (idx[starts] + 0.5) * width,
        mean=np.add.reduceat(y, starts) / counts,
        lo=np.minimum.reduceat(y, starts),
        hi=np.maximum.reduceat(y, starts),
    )


def chatters(
    x,
    y,
    x0: float,
    x1: float,
    columns: int,
    *,
    reversals: int = CHATTER_REVERSALS,
    min_columns: int = CHATTER_COLUMNS,
    height: float = CHATTER_HEIGHT,
    visible_range: float | None = None,
) -> bool:
    """True when ``y`` reverses direction at least ``reversals`` times within a pixel
    column, over a range of at least ``height`` times ``visible_range`` (the axes' y
    range; default the series' whole range), in at least ``min_columns`` of the
    ``columns`` columns of [x0, x1] (a wiggle too small to see does not count)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = (x >= x0) & (x <= x1) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if len(y) < 3:
        return False
    dy = np.diff(y)
    turn = dy[:-1] * dy[1:] < 0  # a reversal at sample i + 1
    if np.count_nonzero(turn) < reversals * min_columns:
        return False
    per_column = np.bincount(_column_index(x[1:-1][turn], x0, x1, columns), minlength=columns)
    env = column_envelope(x, y, x0, x1, columns)
    spread = np.zeros(columns)
    spread[_column_index(env.t, x0, x1, columns)] = env.hi - env.lo
    if visible_range is None:
        visible_range = float(np.max(y)) - float(np.min(y))
    visible = spread >= height * visible_range
    return int(np.count_nonzero((per_column >= reversals) & visible)) >= min_columns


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
    dense: bool = False,
    xspan: tuple[float, float] | None = None,
    yspan: tuple[float, float] | None = None,
    **kwargs: Any,
):
    """Plot one signal in ``backend``'s style (``color`` overrides the backend's colour for
    an axes with several series; ``step`` draws a held signal as steps).

    ``dense`` (a time series over ``xspan``, default its own extent): where it chatters
    (:func:`chatters`, over the axes' pixel columns and the y range ``yspan``, default its
    own) it is drawn as its per-column range, a band with gid ``"band|<gid>"``, and its
    per-column mean, the returned line."""
    style: Mapping[str, Any] = BACKENDS[backend]
    color = color or style["color"]
    common = {
        "color": color,
        "linestyle": style["linestyle"],
        "linewidth": style["linewidth"],
        "label": style["label"] if label is None else label,
        "gid": gid,
    }
    if dense and len(x):
        x0, x1 = (float(x[0]), float(x[-1])) if xspan is None else map(float, xspan)
        columns = columns_of(ax)
        visible = None if yspan is None else float(yspan[1]) - float(yspan[0])
        if x1 > x0 and chatters(x, y, x0, x1, columns, visible_range=visible):
            env = column_envelope(x, y, x0, x1, columns)
            if style["linestyle"] == "-":  # the solid backend's band filled
                look = {"facecolor": color, "alpha": BAND_ALPHA, "linewidth": 0.0}
            else:  # the others' outlined in their line style: two fills would mix colours
                look = {
                    "facecolor": "none",
                    "edgecolor": color,
                    "linestyle": style["linestyle"],
                    "linewidth": 0.6,
                }
            ax.fill_between(
                env.t,
                env.lo,
                env.hi,
                label="_nolegend_",
                gid=f"band|{gid or ''}",
                **look,
            )
            (artist,) = ax.plot(env.t, env.mean, **common, **kwargs)
            return artist
    (artist,) = ax.plot(x, y, drawstyle="steps-post" if step else "default", **common, **kwargs)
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
            [], [], color=STYLE_KEY_COLOR, linestyle=st["linestyle"], linewidth=st["linewidth"]
        )
    if any(str(c.get_gid() or "").startswith("band|") for c in ax.collections):
        seen[BAND_LABEL] = Patch(color=STYLE_KEY_COLOR, alpha=BAND_ALPHA, linewidth=0.0)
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


def _chars(width_in: float, fontsize: float) -> int:
    # a glyph of DejaVu Sans averages about 0.6 em
    return max(20, int(width_in * 72.0 / (0.62 * fontsize)))


def wrap(text: str, width_in: float, fontsize: float) -> str:
    """``text`` wrapped into lines that fit ``width_in`` inches at ``fontsize`` points."""
    chars = _chars(width_in, fontsize)
    return "\n".join(textwrap.fill(part, chars) for part in text.split("\n"))


def title(fig: Figure, text: str, notes: Sequence[str] = ()) -> None:
    """The figure's title, and ``notes`` (a run that stopped early, say) on the next line,
    or one line each where they do not fit on one; each line wrapped to the figure's
    width only where it still does not fit."""
    size = FONT_SIZE + 0.5
    width = fig.get_figwidth() - 0.3
    parts = [text]
    if notes:
        joined = "; ".join(notes)
        parts += [joined] if len(joined) <= _chars(width, size) else list(notes)
    fig.suptitle(wrap("\n".join(parts), width, size), fontsize=size)


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as PNG at :data:`DPI` and return the path."""
    path = Path(path)
    with matplotlib.rc_context(_RC), replacing(path) as tmp:
        fig.savefig(tmp, dpi=DPI, format="png")
    return path
