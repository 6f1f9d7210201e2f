"""§3.6: the inverted pendulum (3.70-3.72, Table 3.1), the transformed problem (3.74-3.79),
the Chapter 3 law, and the closed-loop claims of Figs 3.2-3.15."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from osmc.controllers.nonlinear_surface import (
    HjbSeriesSurfaceRate,
    SdreSurfaceRate,
    nonlinear_sliding_mode,
)
from osmc.design.polynomial import Polynomial
from osmc.published import ch3_inverted_pendulum as ch3
from osmc.simulate import simulate
from osmc.systems.inverted_pendulum import InvertedPendulum, PendulumParameters


# ------------------------------------------------------------------------ plant
def test_table_3_1_gives_the_coefficients_of_eq_3_72():
    p = PendulumParameters()
    assert p.a == pytest.approx(10.0, rel=1e-15)  # m g l / J
    assert p.b == pytest.approx(10.0, rel=1e-15)  # beta / J
    plant = InvertedPendulum()
    rng = np.random.default_rng(0)
    for x1, x2, u, xi in rng.normal(size=(10, 4)):
        dx = plant.f(0.0, np.array([x1, x2]), np.array([u]), np.array([xi]))
        assert dx == pytest.approx([x2, 10 * math.sin(x1) - 10 * x2 + u + xi], rel=1e-14)
        # (3.70): J omega' = m g l sin(theta) - beta omega + tau + d with tau = J u, d = J xi.
        J = p.J
        torque_balance = p.m * p.g * p.l * math.sin(x1) - p.beta * x2 + plant.torque(u) + J * xi
        assert J * dx[1] == pytest.approx(torque_balance, rel=1e-13)
    assert plant.f(0.0, np.zeros(2), np.zeros(1), np.zeros(1)) == pytest.approx([0.0, 0.0])


def test_drift_factor_and_series_reproduce_the_drift():
    plant = InvertedPendulum()
    for x in [(0.0, 0.3), (1e-9, -1.0), (1e-5, 2.0), (1.2, -0.7), (-3.0, 0.1)]:
        k1, k2 = plant.drift_factor(x)
        assert k1 * x[0] + k2 * x[1] == pytest.approx(plant.drift(x), rel=1e-15, abs=1e-15)
    assert plant.drift_factor((0.0, 0.0)) == (10.0, -10.0)  # sinc(0) = 1 (3.102)
    series = plant.drift_series(7)
    assert series.coefficient((3, 0)) == pytest.approx(-10 / 6)
    assert series.coefficient((5, 0)) == pytest.approx(10 / 120)
    for h in (0.2, 0.1):
        x = (h, 0.5 * h)
        assert abs(series(x) - plant.drift(x)) < 10 * h**9 / math.factorial(9) * 1.01


def test_pendulum_refuses_bad_parameters():
    with pytest.raises(ValueError, match="J must be > 0"):
        PendulumParameters(J=0.0)
    with pytest.raises(ValueError, match="beta must be >= 0"):
        PendulumParameters(beta=-0.1)


def test_disturbance_is_band_limited_torque_noise_in_xi_units():
    noise = ch3.disturbance(0)
    assert noise.sample_time == 0.01 and noise.bound == pytest.approx(5.0)  # 0.05 N m / J
    d = noise.values(200_000)[:, 0] * 0.01
    assert np.max(np.abs(d)) <= 0.05
    assert np.std(d) == pytest.approx(0.0125, rel=0.01)  # std 0.0125 N m before clipping
    assert ch3.disturbance(0)(3.0, [0, 0]) == noise(3.0, [0, 0])  # bits: same seed, same draws


# --------------------------------------------------------- transformed problem
def test_transformed_problem_is_eqs_3_76_to_3_79():
    pr = ch3.problem()
    assert pr.eta == pytest.approx(50.0)
    assert pr.A == pytest.approx(np.array([[0, 1, 0], [-50, -51, -50], [0, 0, 0]]), abs=0)
    assert pr.B[:, 0] == pytest.approx([0.0, -1.0, 1.0], abs=0)
    z = (0.3, -0.2, 0.4)
    fbar = 10 * math.sin(0.3) + 50 * 0.3 + 41 * -0.2 + 50 * 0.4  # (3.78)
    assert pr.fbar(z) == pytest.approx(fbar, rel=1e-14)
    assert pr.L(z) == pytest.approx(0.3**2 + 10 * 0.2**2)  # 3.79 (printed "x1 + 10 x2^2")
    fs = pr.fbar_series(3)
    # (3.80); rel 1e-14: sums of products of the plant's parameters (through a BLAS product).
    expected = dict(Polynomial.linear([60.0, 41.0, 50.0]).terms)
    assert dict(fs.homogeneous(1).terms) == pytest.approx(expected, rel=1e-14)


def test_augmented_dynamics_are_linear_inside_the_layer():
    """z' = A z + B v + e2 xi (3.7-3.8) whatever f is, under u = -(fbar + v) (3.6)."""
    pr, plant = ch3.problem(), ch3.plant()
    rng = np.random.default_rng(1)
    for z, v, xi in zip(
        rng.normal(size=(10, 3)), rng.normal(size=10), rng.normal(size=10), strict=True
    ):
        u = pr.control(z, v)
        x_dot = plant.f(0.0, z[:2], np.array([u]), np.array([xi]))
        z_dot = pr.A @ z + pr.B[:, 0] * v + np.array([0.0, xi, 0.0])
        assert z_dot == pytest.approx([*x_dot, v], rel=1e-12, abs=1e-12)


def test_sliding_mode_law_is_eq_3_75():
    hjb, _, _ = ch3.designs()
    rate = HjbSeriesSurfaceRate(hjb)
    law = nonlinear_sliding_mode(ch3.problem(), rate)
    rng = np.random.default_rng(2)
    for x1, x2, dphi in rng.normal(size=(10, 3)) * [1.0, 1.0, 0.3]:
        law.reset([x1, x2], 0.0)
        phi = -(x1 + x2) + dphi  # a surface value inside and outside the layer
        law.phi = phi
        (u,), diag = law(0.0, [x1, x2])
        s = x1 + x2 + phi
        v = rate(0.0, (x1, x2), phi)
        # (3.75) inside the layer; M sat(s/eps) outside (3.4).
        switching = 50.0 * s if abs(s) <= 0.1 else 5.0 * math.copysign(1.0, s)
        expected = -x2 - 10 * math.sin(x1) + 10 * x2 - v - switching
        assert u == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert diag[0] == pytest.approx(s)
    law.reset([1.0, 0.5])
    assert law.phi == -1.5  # phi(0) = -c1 x1(0) - x2(0) (3.23); exact: -1.0 - 0.5


def test_hjb_plant_input_is_the_series_optimal_feedback():
    """Inside the layer u = -(fbar + v*) = -(1/2) dJ5/dx2: the HJB OSMC gives the plant the
    power-series optimal control of the original problem, whatever phi is."""
    hjb, _, _ = ch3.designs()
    rate, pr = HjbSeriesSurfaceRate(hjb), ch3.problem()
    dJ_dx2 = hjb.value.diff(1)
    for phi in (-2.0, 0.0, 1.0):
        z = (0.7, -0.3, phi)
        assert pr.control(z, rate(0.0, z[:2], phi)) == pytest.approx(-0.5 * dJ_dx2(z), rel=1e-12)


# ------------------------------------------------------------------- closed loop
def test_rk4_backend_agrees_with_the_accurate_reference():
    kwargs = dict(duration=0.5, control_dt=ch3.CONTROL_DT, disturbance=ch3.disturbance(0))
    a = simulate(ch3.plant(), ch3.controller("hjb"), ch3.X0, method="rk4", **kwargs)
    b = simulate(ch3.plant(), ch3.controller("hjb"), ch3.X0, method="scipy", **kwargs)
    assert np.abs(a.x - b.x).max() < 1e-9


def test_first_control_samples_are_the_closed_forms_of_figs_3_6_and_3_14():
    hjb, _, _ = ch3.designs()
    x0 = ch3.X0
    z0 = (*x0, -(x0[0] + x0[1]))
    law = ch3.controller("hjb")
    law.reset(list(x0))
    assert law(0.0, list(x0))[0][0] == pytest.approx(-0.5 * hjb.value.diff(1)(z0), rel=1e-12)
    assert law(0.0, list(x0))[0][0] == pytest.approx(-18.607, abs=5e-4)
    law = ch3.controller("sdre")
    law.reset(list(x0))
    k1 = 10.0 / (math.pi / 2)  # 10 sinc(1/2)
    p12 = k1 + math.sqrt(k1 * k1 + 1.0)
    assert law(0.0, list(x0))[0][0] == pytest.approx(-p12 * math.pi / 2, rel=1e-12)
    assert -25.0 <= -p12 * math.pi / 2 < -20.0  # Fig. 3.14's axis -25..5


def test_clf_transient_dips_below_fig_3_8_axis_without_noise():
    """Pins the Fig. 3.8 discrepancy: the noise-free min x2 is -1.2165 < -1.2 (axis limit),
    while min u = -38.47 sits inside Fig. 3.10's [-40, -35)."""
    r = ch3.rollout("clf", seed=None, duration=1.0)
    assert float(np.min(r.signal("x2"))) == pytest.approx(-1.2165, abs=5e-4)
    assert -40.0 <= float(np.min(r.signal("u"))) < -35.0


def test_boundary_layer_is_invariant_under_the_noise_for_every_approach():
    """Theorem 3.1: s(0) = 0 and |s| < eps with M = 5 >= sup |xi| = 5 (l. 3680)."""
    for approach in ch3.APPROACHES:
        r = ch3.rollout(approach, duration=4.0)
        s = r.signal("s")
        assert s[0] == 0.0  # exact: phi(0) is minus the same C x(0) that s adds to it
        assert np.max(np.abs(s)) < ch3.EPSILON


def test_care_solver_gives_the_running_laws_rate_along_its_trajectory():
    # The compiled closed form the loop runs against scipy's generalised CARE on (3.104),
    # at every sample of a closed-loop run (the rate the law held there, phi_dot).
    _, _, sdre = ch3.designs()
    rate = SdreSurfaceRate(sdre)
    r = ch3.rollout("sdre", seed=None, duration=0.05)
    phi, phi_dot = r.signal("phi"), r.signal("phi_dot")
    for k in range(0, r.n_intervals, 5):
        care = rate.care_value(r.t[k], r.x[k], phi[k])
        assert care == pytest.approx(phi_dot[k], rel=1e-8, abs=1e-8)


@pytest.fixture(scope="module")
def published():
    return {e.key: e for e in ch3.entries()}


def test_published_figure_claims(published):
    # §3.6.4: HJB ~ SDRE, all close, CLF steadier; Theorem 3.1 for each approach.
    for key in (
        "fig3.15.hjb_sdre_identical",
        "fig3.15.all_close",
        "fig3.15.clf_smaller_variation",
        "thm3.1.hjb.s_bound",
        "thm3.1.clf.s_bound",
        "thm3.1.sdre.s_bound",
    ):
        assert published[key].status == "match", published[key].reason
    # The text gives no criterion for §3.6.4: 'almost identical' is judged at a quarter of
    # Fig. 3.15's 0.2 rad tick, 'quite close' at one tick, 'significantly smaller' as a
    # ratio below 1/2 (our reading). The evidence, with margins (the HJB-SDRE gap is a tenth
    # of their gap to the CLF response, so the claims are told apart at any resolution):
    runs = {k: ch3.rollout(k) for k in ch3.APPROACHES}
    x1 = {k: r.signal("x1") for k, r in runs.items()}
    d_hs = np.max(np.abs(x1["hjb"] - x1["sdre"]))
    assert d_hs < 0.25 * 0.2 and d_hs < 0.15 * np.max(np.abs(x1["hjb"] - x1["clf"]))
    stack = np.vstack(list(x1.values()))
    assert np.max(stack.max(0) - stack.min(0)) < 0.2
    late = runs["hjb"].t >= 10.0
    rms = {k: np.sqrt(np.mean(v[late] ** 2)) for k, v in x1.items()}
    assert rms["clf"] / max(rms["hjb"], rms["sdre"]) < 0.3
    assert not any(k.endswith(".u_max") for k in published)  # (0, 5]: one tick, dropped
    # Transient readings consistent with the figures' axes ...
    for key in (
        "fig3.4.x2_min",
        "fig3.6.u_min",
        "fig3.10.u_min",
        "fig3.12.x2_min",
        "fig3.14.u_min",
    ):
        assert published[key].status == "figure-only", published[key].reason
    # ... except Fig. 3.8 (pinned above).
    assert published["fig3.8.x2_min"].status == "mismatch"
    for approach_fig in (3, 7, 11):
        e = published[f"fig3.{approach_fig}.x1_final"]
        assert e.status == "figure-only" and abs(e.ours) < 0.05  # a quarter of tick 0.2
        # No reading (the axes bound a settling time only by the plotted window): ours,
        # which depends on our band, is not-reproducible while x1 settles within the run.
        e = published[f"fig3.{approach_fig}.x1_settling"]
        assert e.status == "not-reproducible" and e.printed is None
        assert 0.0 < e.ours < ch3.DURATION and "no reading" in e.reason


_TEXT = Path("/work/shared/reference/xu2007-dissertation.txt")
_NUMBER = re.compile(r"−?\d+(\.\d+)?")  # a tick label line ("−" is the text's minus)
_AXIS_LINE = re.compile(r"[a-z]\d?( −?\d+(\.\d+)?)?|HJB|SDRE|CLF")  # "x1", "x1 0.8", legend


def _y_tick_labels(lines: list[str], number: str) -> list[float]:
    """The y tick labels of Fig. ``number``: the label lines above its time axis, up to the
    panel's title ("x1(t)") or page number (the repository does not ship the text)."""
    caption = next(i for i, line in enumerate(lines) if line.startswith(f"Figure {number}:"))
    i = max(i for i in range(caption) if lines[i] == "time (sec)") - 2  # above the t ticks
    labels = []
    while _NUMBER.fullmatch(line := lines[i].strip()) or _AXIS_LINE.fullmatch(line) or not line:
        if _NUMBER.fullmatch(line):
            labels.append(float(line.replace("−", "-")))
        i -= 1
    return [v for v in labels if abs(v) < 50.0]  # the page number above the axis dropped


@pytest.mark.skipif(not _TEXT.is_file(), reason="the reference text is not here")
def test_figure_axes_are_the_printed_tick_labels():
    """FIGURE_AXES (the figures' axes and the readings judged against them) are the outermost
    tick labels of each figure's y axis, and the readings' tick spacing is the labels'."""
    lines = _TEXT.read_text(encoding="utf-8").splitlines()
    assert set(ch3.FIGURE_AXES) == {f"fig3.{n}" for n in range(2, 16)}
    for fig, axes in ch3.FIGURE_AXES.items():
        ((signal, axis),) = axes.items()
        labels = sorted(_y_tick_labels(lines, fig.removeprefix("fig")))
        assert axis == (labels[0], labels[-1]), fig
        assert min(np.diff(labels)) == pytest.approx(ch3._tick(fig, signal)), fig


def test_published_design_numbers(published):
    for key in ("eq3.88.P_bar", "eq3.97.P", "eq3.98.P_cal", "eq3.94.x1", "eq3.91.x1^3x2"):
        assert published[key].status == "match", published[key].reason
    # Theorem 3.4: [B'P; H; C] has full rank (three clearly nonzero singular values).
    _, clf, _ = ch3.designs()
    assert np.linalg.matrix_rank(np.vstack([clf.B.T @ clf.P, clf.H, clf.C])) == 3
    assert clf.independence[-1] > 0.01 * clf.independence[0]
    assert published["thm3.4.independent"].status == "match"
    # (3.96): P > 0 iff p33 > p11 (rows 1 and 3 coincide at p33 = p11): ours 1.93157; the
    # printed entries (p13 = p11 = 1.93) give 1.93 exactly; at a p33 between 1.9302 and
    # ours P is indefinite, so the printed bound is wrong.
    assert clf.p_free_min == pytest.approx(clf.P[0, 0], rel=1e-12)
    p33 = 0.5 * (1.9302 + clf.p_free_min)
    P = clf.P.copy()
    P[2, 2] = p33
    assert 1.9302 < p33 < clf.p_free_min and np.min(np.linalg.eigvalsh(P)) < 0.0
    reason = published["eq3.96.p33_min"].reason
    assert f"at p33 = {p33:.6f} > 1.9302" in reason and "give 1.9300, not 1.9302" in reason
    for key, status in (
        ("eq3.88.P", "rounding"),  # 2 x the 4-decimal P_bar11
        ("eq3.89.x1x2", "typo"),  # 40.0988 for 40.0998
        ("eq3.91.x1^4", "rounding"),  # -22.3320 for -22.33209
        ("eq3.94.x1x2^2", "rounding"),  # from the 4-decimal J4
        ("eq3.94.x2^3", "rounding"),
        ("eq3.96.p33_min", "thesis-error"),  # P indefinite above the printed bound
        ("thm3.6.sdre_factorisation_free", "thesis-error"),  # a counterexample
    ):
        assert published[key].status == status, published[key].reason
        assert status in published[key].reason


# ------------------------------------------------- sensitivity: the control period
# Figs 3.3-3.15 under the continuous-time evaluation of the laws (.reading.continuous rows):
# per row, the interval it is judged by and the verdict under the 1 ms hold (the base row)
# and under the continuous evaluation (the reading row).
def _ch3_readings():
    rows = {}
    x2 = {"hjb": ((-0.9, -0.8), (0.0, 0.1)), "clf": ((-1.2, -1.0), (0.0, 0.2))}
    u = {"hjb": (-20.0, -15.0), "clf": (-40.0, -35.0), "sdre": (-25.0, -20.0)}
    for k, figs in ch3.FIGURES.items():
        f1, f2, f3, f4 = (f.removeprefix("fig3.") for f in figs[:4])
        x2_min, x2_max = x2.get(k, x2["hjb"])
        # (interval, verdict, ours inside it), the same under both readings
        rows[f"fig3.{f1}.x1_min"] = ((-0.2, 0.0), "figure-only", True)
        # no reading: ours within the run (the band is ours)
        rows[f"fig3.{f1}.x1_settling"] = ((0.0, ch3.DURATION), "not-reproducible", True)
        rows[f"fig3.{f1}.x1_final"] = ((-0.05, 0.05), "figure-only", True)
        # Fig. 3.8: the CLF transient itself passes -1.2
        clf = k == "clf"
        rows[f"fig3.{f2}.x2_min"] = (x2_min, "mismatch" if clf else "figure-only", not clf)
        # Figs 3.4, 3.12: the noise-driven max x2 passes 0.1
        rows[f"fig3.{f2}.x2_max"] = (x2_max, "figure-only" if clf else "not-reproducible", clf)
        rows[f"fig3.{f3}.s_max"] = ((0.04, 0.05), "figure-only", True)
        rows[f"thm3.1.{k}.s_bound"] = ((0.0, ch3.EPSILON), "match", True)
        rows[f"fig3.{f4}.u_min"] = (u[k], "figure-only", True)
    for claim in ("hjb_sdre_identical", "all_close", "clf_smaller_variation"):
        rows[f"fig3.15.{claim}"] = (None, "match", True)
    return rows


def test_control_period_rows_pin_each_verdict_under_both_readings(published):
    from osmc.published import evaluate, parse_reading

    rows = _ch3_readings()
    readings = sorted(k for k in published if ".reading." in k)
    assert readings == sorted(f"{k}.reading.continuous" for k in rows)
    recomputed = {e.key: e for e in evaluate(ch3.FIGURE_ROWS, ch3.figure_runs(continuous=True))}
    for key, (interval, verdict, inside) in rows.items():
        base, alt = published[key], published[f"{key}.reading.continuous"]
        assert base.status == verdict and alt.status == verdict, key
        assert alt.ours == recomputed[key].ours
        if interval is not None:
            lo, hi = interval
            for v in (base.ours, alt.ours):
                assert (lo <= v <= hi) == inside, (key, v)
        parts = parse_reading(alt.key, alt.reason)
        assert parts["supported"] == "continuous" and "l. 3740" in parts["evidence"]
    # Inside the layer s' = -(M/eps) s + xi for every surface rate: under the continuous
    # evaluation the three s are one and the same signal (the held law only nearly so).
    s = {k: ch3.continuous_rollout(k).signal("s") for k in ch3.APPROACHES}
    assert np.max(np.abs(s["hjb"] - s["clf"])) < 1e-9
    assert np.max(np.abs(s["hjb"] - s["sdre"])) < 1e-9


def test_control_period_summary_is_the_largest_difference_and_linear_in_the_period(published):
    e = published["sec3.6.control_period"]
    diffs = {
        k: np.abs(ch3.rollout(k).x - ch3.continuous_rollout(k).x[:, :2]) for k in ch3.APPROACHES
    }
    largest = max(float(d.max()) for d in diffs.values())
    assert e.ours[0] == pytest.approx(largest, rel=1e-12)
    # the CLF run's x2 in its first transient: milliradians per second, far below the
    # figures' quarter tick (0.025 rad/s of Fig. 3.4's x2)
    assert 1e-3 < largest < 0.025 and e.status == "match"
    fit = ch3.hold_convergence()
    assert fit[5e-4] / fit[1e-3] == pytest.approx(0.5, rel=0.02)
    assert fit[1e-3] / fit[2e-3] == pytest.approx(0.5, rel=0.02)
    assert e.ours[1] == pytest.approx(1.0, abs=0.03)
    assert fit[1e-3] == pytest.approx(largest, rel=1e-12)  # the 5 s window holds the max
