"""The report's figures: every FIGURES entry renders, its lines are the rollouts' signals,
every axis label has a unit, every id is a figure the dissertation has; the overlays.

The figures are rendered from short runs (each scenario's ``short_duration``) through the
same plot functions; one figure is rendered at its full span through ``render_figure``.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from sim.report import style
from sim.report.figures import FIGURES, collect_rollouts, render_all, render_figure
from sim.report.overlay import DIFFERENCE_FLOOR, overlay_figure, render_overlay
from sim.scenarios import load

PUBLISHED = Path(__file__).resolve().parents[2] / "results" / "published.json"
J_TABLE_3_1 = 0.01  # kg m^2, the pendulum's inertia about the pivot (Table 3.1)
UNIT = re.compile(r"[\(\[][^\(\)\[\]]+[\)\]]")


def _short(spec) -> float:
    if not spec.scenarios:
        return spec.duration
    return min(spec.duration, max(load(s).short_duration for s in spec.scenarios))


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """Every figure from short runs: id -> (figure, rollouts, png path)."""
    out = tmp_path_factory.mktemp("figures")
    cache: dict = {}
    result = {}
    for fig_id, spec in FIGURES.items():
        span = _short(spec)
        rollouts = collect_rollouts(spec, duration=span, cache=cache)
        fig = spec.plot(rollouts, span=span)
        result[fig_id] = (fig, rollouts, style.save(fig, out / f"{fig_id}.png"))
    return result


def _expected(rollout, signal: str, transform: str) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) a line of ``signal`` must carry, computed here from the rollout alone."""
    if transform == "eta":  # eta = y_E' = U sin(theta_r) + V cos(theta_r) (eq. 2.83)
        x = rollout.x
        names = rollout.state_names
        th, U, V = (x[:, names.index(n)] for n in ("theta_r", "U", "V"))
        return rollout.t, U * np.sin(th) + V * np.cos(th)
    y = rollout.signal(signal)
    t = rollout.t if signal in rollout.state_names else rollout.t[:-1]
    if transform == "deg":
        y = y * (180.0 / math.pi)
    elif transform == "abs":
        y = np.abs(y)
    elif transform == "torque":
        y = J_TABLE_3_1 * y
    elif transform.startswith("vs:"):
        t = rollout.signal(transform[3:])
    else:
        assert transform == "", transform
    return t, y


@pytest.mark.slow
def test_every_figure_renders_a_non_trivial_png(rendered):
    assert len(rendered) == len(FIGURES) >= 40
    for fig_id, (fig, _, path) in rendered.items():
        assert path.name == f"{fig_id}.png" and 10_000 < path.stat().st_size < 400_000, fig_id
        img = matplotlib.image.imread(path)
        assert img.shape[1] >= 600 and img.shape[0] >= 380, (fig_id, img.shape)
        # at most 6.4 x 4 in per panel at the report's resolution
        assert img.shape[1] <= 6.4 * style.DPI + 1, (fig_id, img.shape)
        assert img.shape[0] <= 4.0 * style.DPI * len(fig.axes) + 1, (fig_id, img.shape)
        assert float(np.std(img[..., :3])) > 0.05, fig_id  # not a blank canvas


@pytest.mark.slow
def test_every_plotted_line_is_its_rollouts_signal(rendered):
    n_lines = 0
    for fig_id, (fig, rollouts, _) in rendered.items():
        first = fig.axes[0].lines[0]
        assert first.get_gid().startswith("analytic|"), fig_id
        for ax in fig.axes:
            for ln in ax.lines:
                gid = ln.get_gid()
                if gid in (None, "printed"):
                    continue
                backend, source, signal, transform = gid.split("|")
                t, y = _expected(rollouts[(source, backend)], signal, transform)
                # exact: the figure holds the rollout's own samples
                np.testing.assert_array_equal(np.asarray(ln.get_ydata(), float), y, err_msg=gid)
                np.testing.assert_array_equal(np.asarray(ln.get_xdata(), float), t, err_msg=gid)
                n_lines += 1
        # both backends drawn wherever the figure asks for both
        drawn = {ln.get_gid().split("|")[0] for ax in fig.axes for ln in ax.lines if ln.get_gid()}
        assert set(FIGURES[fig_id].backends) <= drawn, fig_id
    assert n_lines > 150


@pytest.mark.slow
def test_a_mujoco_line_differs_from_the_reduced_one_only_where_the_twin_is_not_exact(rendered):
    fig, rollouts, _ = rendered["fig3.3"]  # the pendulum: an exact twin
    a, m = (ln.get_ydata() for ln in fig.axes[0].lines[:2])
    assert np.max(np.abs(np.asarray(a) - np.asarray(m))) < 1e-9
    fig, rollouts, _ = rendered["fig5.11"]  # the wheeled car against eq. 5.36: not exact
    x_a = rollouts[("dubins-car/published", "analytic")].signal("x")
    x_m = rollouts[("dubins-car/published", "mujoco")].signal("x")
    assert abs(x_a[-1] - x_m[-1]) > 1e-4


@pytest.mark.slow
def test_every_axis_label_has_a_unit(rendered):
    for fig_id, (fig, _, _) in rendered.items():
        for ax in fig.axes:
            assert UNIT.search(ax.get_ylabel()), (fig_id, ax.get_ylabel())
            assert not ax.get_xlabel() or UNIT.search(ax.get_xlabel()), (fig_id, ax.get_xlabel())
        assert UNIT.search(fig.axes[-1].get_xlabel()), fig_id


@pytest.mark.slow
def test_the_time_axis_is_the_runs_span(rendered):
    for fig_id, (fig, _, _) in rendered.items():
        spec = FIGURES[fig_id]
        if fig.axes[-1].get_xlabel() == "time (s)":
            assert fig.axes[-1].get_xlim() == pytest.approx((0.0, _short(spec))), fig_id


def test_every_figure_id_is_a_dissertation_figure_tag_or_published_key():
    keys = [e["key"] for e in json.loads(PUBLISHED.read_text())["entries"]]
    for fig_id, spec in FIGURES.items():
        assert re.fullmatch(r"fig[2-5]\.\d+(\.[a-z_]+)?", fig_id), fig_id
        base = ".".join(fig_id.split(".")[:2])
        tagged = bool(spec.scenarios) and all(base in load(s).tags for s in spec.scenarios)
        keyed = any(k.startswith(fig_id + ".") for k in keys)
        assert tagged or keyed, fig_id
        assert spec.title and spec.what.endswith(".") and spec.duration > 0, fig_id
        if "exact twin" in spec.what:
            assert all(load(s).exact_twin for s in spec.scenarios), fig_id


def test_every_scenario_figure_tag_has_a_figure():
    from sim.scenarios import all_scenarios

    tags = {t for sc in all_scenarios() for t in sc.tags if re.fullmatch(r"fig\d+\.\d+", t)}
    assert tags <= set(FIGURES), sorted(tags - set(FIGURES))


def test_render_figure_at_the_full_span(tmp_path):
    path = render_figure("fig4.10", tmp_path)  # Figs 4.10-4.12: the published ch4 rollout
    assert path == tmp_path / "fig4.10.png" and path.stat().st_size > 10_000
    paths = render_all(tmp_path, only=["fig2.9", "fig2.11"], quick=True)
    assert list(paths) == ["fig2.9", "fig2.11"] and all(p.is_file() for p in paths.values())
    spec = FIGURES["fig2.9"]
    fig = spec.plot(collect_rollouts(spec))
    assert fig.axes[0].get_xlim() == (0.0, 3.0)  # the 3 s of Fig. 2.9
    with pytest.raises(KeyError, match=r"valid figures: fig2\.2, "):
        render_figure("fig9.9", tmp_path)


def test_a_run_that_stops_early_is_drawn_with_the_stop_noted():
    spec = FIGURES["fig5.6.nonnegative_thrust"]
    rollouts = collect_rollouts(spec, duration=7.0)
    ends = {b: rollouts[("quadrotor/nonnegative-thrust", b)].t[-1] for b in spec.backends}
    assert all(6.0 < t < 7.0 for t in ends.values()), ends  # the vehicle is lost at ~6.5 s
    fig = spec.plot(rollouts)
    title = fig.get_suptitle()
    assert "MuJoCo twin stopped at t = 6." in title and "left-domain" in title
    assert fig.axes[0].get_xlim() == (0.0, 50.0)  # still the 50 s axis of Fig. 5.6


def test_overlay_of_an_exact_twin(tmp_path):
    path, comparison = render_overlay("tora/published", tmp_path, duration=1.0)
    assert path == tmp_path / "overlay-tora--published.png" and path.stat().st_size > 10_000
    # the TORA twin is exact (models/tora/README.md: 1e-15 over 10 s)
    assert math.isnan(comparison["time_to_divergence"])
    assert max(s["max_abs"] for s in comparison["signals"].values()) < 1e-9
    assert comparison["backends"]["mujoco"]["status"] == "completed"


def test_overlay_panels_and_difference_are_the_rollouts(tmp_path):
    from sim.runner import run

    sc = load("lane-change/min-energy-osmc")
    m, a = run(sc, "mujoco", duration=0.5), run(sc, "analytic", duration=0.5)
    fig = overlay_figure(sc, m, a, thresholds=1e-3, span=0.5)
    n_panels = len(a.state_names) + len(a.input_names) + 1  # states, delta, s
    assert len(fig.axes) == n_panels + 1
    for ax in fig.axes:
        assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()
    y_e = fig.axes[1].lines  # y_E: reduced model first, then the twin
    np.testing.assert_array_equal(y_e[0].get_ydata(), a.signal("y_E"))
    np.testing.assert_array_equal(y_e[1].get_ydata(), m.signal("y_E"))
    diff = {ln.get_gid(): ln for ln in fig.axes[-1].lines if ln.get_gid()}
    line = diff["difference|lane-change/min-energy-osmc|y_E|"]
    # both record every 1 ms: the shared samples are all of them
    expected = np.maximum(np.abs(m.signal("y_E") - a.signal("y_E")), DIFFERENCE_FLOOR)
    np.testing.assert_array_equal(line.get_ydata(), expected)
    assert [ln.get_ydata()[0] for ln in fig.axes[-1].lines if ln.get_gid() == "threshold"] == [1e-3]
