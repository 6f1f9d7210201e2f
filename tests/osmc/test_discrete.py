"""Chapter 4 closed loops: the discrete plant of eq. 4.87, the discrete sliding-mode laws and
the claims of §4.2.3 and §4.3.4 (osmc.systems.discrete_second_order,
osmc.controllers.discrete_sliding_mode, osmc.published.ch4_discrete)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osmc.controllers.discrete_sliding_mode import ReachingLawDiscreteSMC, SwitchedGainDiscreteSMC
from osmc.design.odsmc import vertex_spectral_radius
from osmc.disturbances import FunctionDisturbance, ZeroDisturbance
from osmc.published import STATUSES, judge_printed
from osmc.published.ch4_discrete import (
    controller_2_invariance,
    entries,
    fig_4_1_to_4_9_rollout,
    fig_4_10_to_4_12_rollout,
    fig_4_10_x2_min_variants,
    first_entry_step,
    printed_p_residuals,
    state_dependent_design,
    table_4_1_design,
)
from osmc.simulate import simulate
from osmc.systems.discrete_second_order import DiscreteSecondOrder, LinearStateDisturbance
from osmc.systems.double_integrator import DoubleIntegrator

F_4_87 = np.array([[1.2, 0.1], [1.0, 0.6]])  # eq. 4.87, l. 5431-5435
G_4_87 = np.array([0.0, 1.0])  # eq. 4.87


def _sequence_disturbance(values: np.ndarray, T: float, name: str) -> FunctionDisturbance:
    """d_k = values[k] at t = k T."""
    return FunctionDisturbance(fn=lambda t, x: (float(values[round(t / T)]),), name=name)


# -------------------------------------------------------------------------- the plant
def test_discrete_second_order_step_is_eq_4_87():
    plant = DiscreteSecondOrder()
    rng = np.random.default_rng(1)
    for _ in range(20):
        x, u, d = rng.standard_normal(2), rng.standard_normal(1), rng.standard_normal(1)
        np.testing.assert_allclose(
            plant.step(x, u, d), F_4_87 @ x + G_4_87 * (u[0] + d[0]), rtol=1e-15, atol=1e-15
        )
    F, G, Gd = plant.matrices()
    np.testing.assert_array_equal(F, F_4_87)
    np.testing.assert_array_equal(G.ravel(), G_4_87)
    np.testing.assert_array_equal(Gd, G)


@pytest.mark.parametrize("T", [0.0, -0.1, float("inf")])
def test_discrete_second_order_refuses_bad_sample_time(T):
    with pytest.raises(ValueError, match="sample_time must be > 0 s"):
        DiscreteSecondOrder(sample_time=T)


def test_discrete_second_order_refuses_bad_matrices():
    with pytest.raises(ValueError, match="F must be a finite 2x2 matrix"):
        DiscreteSecondOrder(F=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)))
    with pytest.raises(ValueError, match="G must be a vector of length 2"):
        DiscreteSecondOrder(G=(0.0, 1.0, 0.0))


def test_linear_state_disturbance_is_q_dot_x():
    d = LinearStateDisturbance(q=(0.09, -0.05))
    assert d(0.0, [2.0, 3.0]) == pytest.approx((0.09 * 2.0 - 0.05 * 3.0,), abs=1e-16)
    with pytest.raises(ValueError, match="x must have length 2"):
        d(0.0, [1.0])


# ------------------------------------------------------------- periods and bad input
def test_simulate_refuses_a_period_other_than_the_design_period():
    law = ReachingLawDiscreteSMC.from_design(table_4_1_design(1))  # T = 0.05 s
    with pytest.raises(ValueError, match=r"does not match the period 0\.05 s"):
        simulate(DoubleIntegrator(), law, [1.0, 0.0], duration=1.0, control_dt=0.01)
    plant = DiscreteSecondOrder()
    law = SwitchedGainDiscreteSMC.from_design(state_dependent_design(), T=0.2)
    with pytest.raises(ValueError, match="must equal the discrete plant's sample time"):
        simulate(plant, law, [1.0, 0.0], duration=1.0, control_dt=0.2)


@pytest.mark.parametrize("T", [0.0, -0.05, float("nan")])
def test_discrete_laws_refuse_nonpositive_period(T):
    d = table_4_1_design(1)
    with pytest.raises(ValueError, match="T \\(sampling period\\) must be > 0"):
        ReachingLawDiscreteSMC(F=d.F, G=d.G, C=d.C, r=d.r, epsilon=d.epsilon, T=T, K=d.K)
    with pytest.raises(ValueError, match="T \\(sampling period\\) must be > 0"):
        SwitchedGainDiscreteSMC.from_design(state_dependent_design(), T=T)


def test_discrete_laws_refuse_bad_gains_and_x0():
    d = table_4_1_design(1)
    g = np.asarray(d.G, dtype=float).ravel()
    # C orthogonal to the stored G (C G = 0 exactly, up to an ulp of g0 g1 in floats), and the
    # printed C = [1, -0.025] (1.0e-19 off zero, 1/200 of the bound 2 eps ||C|| ||G||).
    for C in ([g[1], -g[0]], [1.0, -0.025]):
        with pytest.raises(ValueError, match="C G must be nonzero"):
            ReachingLawDiscreteSMC(F=d.F, G=d.G, C=C, r=0.5, epsilon=0.6, T=0.05)
    with pytest.raises(ValueError, match="r must satisfy 0 < r < 1"):
        SwitchedGainDiscreteSMC(F=F_4_87, G=G_4_87, C=[3.7, 1.0], r=-0.5, M=0.1, T=0.1)
    with pytest.raises(ValueError, match="K must have 3 entries"):
        ReachingLawDiscreteSMC(F=d.F, G=d.G, C=d.C, r=0.5, epsilon=0.6, T=0.05, K=[1.0, 2.0])
    law = ReachingLawDiscreteSMC.from_design(d)
    with pytest.raises(ValueError, match="x0 must have length 2"):
        law.reset([1.0, 0.0, 0.0])


# ------------------------------------------------------ §4.2.3, the reaching law 4.15
@pytest.mark.parametrize("i", [1, 2, 3])
def test_switching_function_obeys_eq_4_16(i):
    # s_{k+1} = r s_k - eps T sign(s_k) + CG (d_k - d_{k-1}) for k >= 1, and s_1 = CG d_0
    # (the estimate of d_{-1} is 0): the law cancels everything else exactly under the ZOH.
    d = table_4_1_design(i)
    ro = fig_4_1_to_4_9_rollout(i)
    s, dist = ro.signal("s"), ro.signal("xi")
    assert s[0] == 0.0  # phi_0 = -C x_0: exact, minus the same Python dot product s adds
    assert s[1] == pytest.approx(d.CG * dist[0], abs=1e-14)
    pred = d.r * s[1:-1] - d.epsilon * d.T * np.sign(s[1:-1]) + d.CG * np.diff(dist)[:-1]
    np.testing.assert_allclose(s[2:], pred, rtol=0, atol=1e-12)


@pytest.mark.parametrize("i", [1, 3])
def test_disturbance_estimate_is_the_previous_disturbance(i):
    ro = fig_4_1_to_4_9_rollout(i)
    d_hat, dist = ro.signal("d_hat"), ro.signal("xi")
    assert d_hat[0] == 0.0
    np.testing.assert_allclose(d_hat[1:], dist[:-1], rtol=0, atol=1e-9)


@pytest.mark.parametrize("i", [1, 2, 3])
def test_theorem_4_1_band_holds_after_entry(i):
    # Eq. 4.38 satisfies |d_k - d_{k-1}| < 10 T for k >= 1 (4.39); s enters Omega within
    # N_max steps (4.21) of s_1 and stays in it.
    d = table_4_1_design(i)
    ro = fig_4_1_to_4_9_rollout(i)
    assert np.max(np.abs(np.diff(ro.signal("xi")))) < d.delta_d * d.T
    s = ro.signal("s")
    k_in = first_entry_step(s, d.band, start=1)
    assert k_in - 1 <= d.reaching_steps_bound(s[1])
    assert np.max(np.abs(s[k_in:])) <= d.band


def test_theorem_4_1_band_is_invariant_for_random_rate_bounded_disturbances():
    # Monte Carlo over seeded disturbances with |d_0| < delta_d T and increments
    # |d_k - d_{k-1}| < delta_d T: s never leaves Omega (s_0 = 0 is inside).
    d = table_4_1_design(1)
    rng = np.random.default_rng(42)
    n = 200
    worst = 0.0
    for _ in range(25):
        lim = 0.999 * d.delta_d * d.T
        values = np.cumsum(rng.uniform(-lim, lim, size=n + 1))
        ro = simulate(
            DoubleIntegrator(),
            ReachingLawDiscreteSMC.from_design(d),
            [1.0, 0.0],
            duration=n * d.T,
            control_dt=d.T,
            disturbance=_sequence_disturbance(values, d.T, "random walk"),
            method="exact",
        )
        worst = max(worst, float(np.max(np.abs(ro.signal("s")))))
    assert worst <= d.band


def test_reaching_law_falls_into_its_two_cycle_after_any_perturbation():
    # With d = 0 the ideal s == 0 is not robust: one tiny kick (1e-9 at k = 1, or a rounding
    # error) starts s_{k+1} = r s_k - eps T sign(s_k), whose attractor is the 2-cycle
    # +-eps T / (1 + r) (0.02 for controller 1), and the control chatters with it.
    d = table_4_1_design(1)
    kick = np.zeros(201)
    kick[1] = 1e-9
    ro = simulate(
        DoubleIntegrator(),
        ReachingLawDiscreteSMC.from_design(d),
        [1.0, 0.0],
        duration=10.0,
        control_dt=d.T,
        disturbance=_sequence_disturbance(kick, d.T, "one kick"),
        method="exact",
    )
    s = ro.signal("s")
    amplitude = d.epsilon * d.T / (1.0 + d.r)
    np.testing.assert_allclose(np.abs(s[-40:]), amplitude, rtol=1e-9)
    assert np.all(np.sign(s[-40:-1]) == -np.sign(s[-39:]))


def test_smaller_period_gives_smaller_band_and_better_accuracy():
    # l. 4712-4716: Controller 3 (T = 0.01) confines s to a smaller layer and the state
    # closer to 0 than Controller 1 (T = 0.05).
    out = {}
    for i in (1, 3):
        d, ro = table_4_1_design(i), fig_4_1_to_4_9_rollout(i)
        s = ro.signal("s")
        late = ro.t >= 8.0 - 1e-9
        out[i] = (
            d.band,
            float(np.max(np.abs(s[first_entry_step(s, d.band, start=1) :]))),
            np.max(np.abs(ro.x[late]), axis=0),
        )
    assert out[3][0] < out[1][0] / 10
    assert out[3][1] < out[1][1] / 10
    assert np.all(out[3][2] < out[1][2] / 4)


def test_reaching_law_state_matches_zoh_of_continuous_double_integrator():
    # The analytic backend's exact ZOH and a fine RK4 integration of x' = (u, ...) agree: the
    # discrete design is exercised on the continuous plant.
    d = table_4_1_design(1)
    kw = dict(
        duration=2.0,
        control_dt=d.T,
        disturbance=FunctionDisturbance(
            fn=lambda t, x: (0.5 * math.sin(20.0 * t) + 1.0,), name="eq. 4.38"
        ),
    )
    a = simulate(DoubleIntegrator(), ReachingLawDiscreteSMC.from_design(d), [1, 0], **kw)
    b = simulate(
        DoubleIntegrator(), ReachingLawDiscreteSMC.from_design(d), [1, 0], method="rk4", **kw
    )
    # RK4 is exact for piecewise-constant inputs on a double integrator (cubic in t).
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)


# --------------------------------------------------- §4.3.4, the switched-gain law 4.74
def test_switched_gain_contracts_outside_and_cancels_inside_the_layer():
    # Theorem 4.7: outside the layer |s_{k+1}| < r |s_k|; inside it u = -(C*G)^-1 C*F x
    # (4.84), so s_{k+1} = C*G d_k exactly.
    d = state_dependent_design()
    ro = fig_4_10_to_4_12_rollout()
    s, inside, dist = ro.signal("s"), ro.signal("inside").astype(bool), ro.signal("d")
    s_next = (ro.x[1:] @ d.C_star.T)[:, 0]
    assert np.all(np.abs(s_next[~inside]) < d.r * np.abs(s[~inside]))
    np.testing.assert_allclose(s_next[inside], d.CG * dist[inside], rtol=0, atol=1e-13)
    assert np.sum(~inside) == 2  # the two reaching steps of Fig. 4.11


def test_inside_the_layer_the_loop_is_psi_plus_g_q():
    d = state_dependent_design()
    ro = fig_4_10_to_4_12_rollout()
    inside = ro.signal("inside").astype(bool)
    A = d.Psi + d.G @ np.array([[0.09, -0.05]])  # eq. 4.85 with d_k = [0.09, -0.05] x_k
    np.testing.assert_allclose(ro.x[1:][inside], ro.x[:-1][inside] @ A.T, rtol=0, atol=1e-13)


def test_fig_4_11_claim_s_enters_the_layer_then_converges_to_zero():
    ro = fig_4_10_to_4_12_rollout()
    s, delta = ro.signal("s"), ro.signal("delta")
    k_in = first_entry_step(s, delta)
    assert k_in == 2
    assert np.all(np.abs(s[k_in:]) <= delta[k_in:])
    # Inside, x_{k+1} = (Psi + G q') x_k (4.85) and s_{k+1} = C*G q'x_k: closed form.
    d = state_dependent_design()
    q = np.array([[0.09, -0.05]])
    A = d.Psi + d.G @ q
    m = len(s) - 1 - k_in
    s_last = d.CG * float((q @ np.linalg.matrix_power(A, m - 1) @ ro.x[k_in])[0])
    assert s[-1] == pytest.approx(s_last, rel=1e-10)
    assert abs(s[-1]) < 1e-3 * abs(s[0])


def test_nominal_switched_gain_reaches_s_zero_and_slides_with_pole_minus_k():
    # Theorems 4.4-4.5 with d = 0: once inside, s_{k+1} = 0 and x1 then decays by -K per step.
    d = state_dependent_design()
    plant = DiscreteSecondOrder()
    ro = simulate(
        plant,
        SwitchedGainDiscreteSMC.from_design(d, T=plant.sample_time),
        [1.0, 0.0],
        duration=3.0,
        control_dt=plant.sample_time,
        disturbance=ZeroDisturbance(),
    )
    s = (ro.x @ d.C_star.T)[:, 0]
    k_in = first_entry_step(ro.signal("s"), ro.signal("delta"))
    assert np.max(np.abs(s[k_in + 1 :])) < 1e-14
    x1 = ro.x[k_in + 1 :, 0]
    np.testing.assert_allclose(x1[1:], -d.K[0, 0] * x1[:-1], rtol=1e-12)


def test_lyapunov_function_decreases_inside_the_layer_only_with_the_stated_p():
    # Theorem 4.8's V = x'Px decreases along Fig. 4.10 inside the layer with the P of the
    # stated equation; with the printed P (4.89) it increases at the first step inside.
    d = state_dependent_design()
    ro = fig_4_10_to_4_12_rollout()
    inside = ro.signal("inside").astype(bool)
    P_printed = np.array([[5.6973, -17.3119], [-17.3119, 64.8024]])
    dV = np.diff(np.einsum("ki,ij,kj->k", ro.x, d.P, ro.x))
    dVp = np.diff(np.einsum("ki,ij,kj->k", ro.x, P_printed, ro.x))
    assert np.all(dV[inside] < 0.0)
    assert dVp[inside][0] > 4.0


def test_time_varying_q_inside_the_certified_box_keeps_v_decreasing():
    # Monte Carlo of the corrected Theorem 4.8: from random states inside the layer, with a
    # new random q_k in |q_i| <= 0.1 at every step, x'Px decreases while the state stays inside.
    d = state_dependent_design()
    plant = DiscreteSecondOrder()
    rng = np.random.default_rng(3)
    n = 40
    checked = 0
    for _ in range(30):
        q = rng.uniform(-0.1, 0.1, size=(n, 2))
        x0 = rng.standard_normal(2)
        x0[1] = -float(d.C_star[0, 0]) * x0[0] + 0.05 * rng.standard_normal()  # near s = 0
        dist = FunctionDisturbance(
            fn=lambda t, x, q=q: (float(q[round(t / 0.1)] @ np.asarray(x)),), name="random q"
        )
        ro = simulate(
            plant,
            SwitchedGainDiscreteSMC.from_design(d, T=plant.sample_time),
            x0,
            duration=n * plant.sample_time,
            control_dt=plant.sample_time,
            disturbance=dist,
        )
        inside = ro.signal("inside").astype(bool)
        dV = np.diff(np.einsum("ki,ij,kj->k", ro.x, d.P, ro.x))
        assert np.all(dV[inside] < 0.0)
        checked += int(np.sum(inside))
    assert checked > 600


# ---------------------------------------------------------------------- published
def test_published_entries_have_unique_keys_and_expected_verdicts():
    got = {e.key: e for e in entries()}
    assert len(got) == len(entries())
    assert all(e.status in STATUSES for e in got.values())
    for i in (1, 2, 3):
        assert got[f"table4.1.controller{i}.K"].status == "match"
    for key in ("eq4.36.F", "eq4.36.G", "eq4.37.F", "eq4.37.G", "eq4.87.C_star", "eq4.88.Psi"):
        assert got[key].status == "match", key
    # eq. 4.89: the printed P fails the stated equation far beyond what rounding it to 4
    # decimals can cause, and solves the transposed one within that rounding bound.
    res = printed_p_residuals()
    assert res["stated"] > 1000.0 > 1e5 * res["stated_rounding"]
    assert res["transposed"] <= res["transposed_rounding"] < 2e-3
    assert got["eq4.89.P"].status == "thesis-error"
    assert got["eq4.89.P_transposed"].status == "match"
    # eq. 4.90: the formula with the stated P is 0.8241, with the transposed P 0.1242; at
    # |q_i| = 0.8241 a vertex q destabilises Psi + G q'.
    d = state_dependent_design()
    assert got["eq4.90.bound"].ours == pytest.approx(1.0 / math.sqrt(d.P[1, 1]), rel=1e-14)
    assert not judge_printed("0.1242", got["eq4.90.bound"].ours)
    assert judge_printed("0.1242", got["eq4.90.bound_transposed"].ours)
    assert vertex_spectral_radius(d.Psi, d.G, d.q_bound) > 1.03
    assert got["eq4.90.bound"].status == "thesis-error"
    assert got["eq4.90.bound_transposed"].status == "match"
    cert = got["eq4.90.bound_certified"]
    assert cert.status == "not-reproducible"
    assert cert.ours == pytest.approx(d.q_certified) and cert.ours > 0.1
    # Controller 2's figures: thesis-error because the two rollouts coincide (scale 0.1).
    inv = controller_2_invariance()
    assert inv["scaled"] and inv["scale"] == pytest.approx(0.1)
    assert max(inv["x"], inv["u"], inv["s"]) < 1e-12
    assert got["fig4.6.u_min"].status == "thesis-error"
    # Figure readings that ours falls outside, with no evidence against the figure: mismatch.
    for key in ("fig4.2.s_min", "fig4.7.x2_min", "fig4.8.s_min", "fig4.10.x2_min"):
        assert got[key].status == "mismatch", key
    assert got["fig4.7.x2_min"].ours < -0.6  # below the lowest tick of Fig. 4.7
    # No variant of the layer or the disturbance keeps Fig. 4.10's x2 above -3.5.
    variants = fig_4_10_x2_min_variants()
    assert len(variants) == 6
    assert max(variants.values()) == pytest.approx(got["fig4.10.x2_min"].ours)
    assert max(variants.values()) < -3.5
    band = got["fig4.2.s_band"]
    assert band.ours <= table_4_1_design(1).band


def test_figure_readings_are_outermost_tick_intervals_of_the_printed_axes():
    from osmc.published import ch4_discrete as ch4

    got = {e.key: e for e in entries()}
    assert set(ch4.FIGURE_AXES) == {f"fig4.{n}" for n in range(1, 13)}
    assert {f for figs in ch4.FIGURES.values() for f in figs} == {f"fig4.{n}" for n in range(1, 10)}
    for fig, names in ch4._INNER_TICKS.items():
        for name in names:
            signal, extreme = name.split("_")
            lo, hi = ch4.FIGURE_AXES[f"fig4.{fig}"][signal]
            r_lo, r_hi, _ = ch4._reading(fig, name)
            # one end of the reading is the axis end on the extreme's side, the other a tick
            assert (r_lo == lo < r_hi < hi) if extreme == "min" else (lo < r_lo < r_hi == hi)
            e = got[f"fig4.{fig}.{name}"]
            assert e.printed == 0.5 * (r_lo + r_hi)
            assert f"outermost tick interval [{r_lo:g}, {r_hi:g}]" in e.reason


# --------------------------------------------------------- sensitivity: sign(0)
def test_sign_at_zero_rows_pin_the_verdicts_under_both_readings():
    from osmc.published import ch4_discrete as ch4
    from osmc.published import evaluate, parse_reading

    got = {e.key: e for e in entries()}
    tail = ".reading.sign0_is_1"
    assert sorted(k for k in got if ".reading." in k) == sorted(
        k + tail for k in ("fig4.3.u_min", "fig4.8.s_max", "fig4.8.s_min", "fig4.8.s_band")
    )
    # s_0 = C x_0 + phi_0 = 0 exactly, so u_0 holds sign(0); then (4.16 with the
    # unmeasured d_-1 = 0) s_1 = CG d_0 - eps T sign(0), d_0 = 1 (eq. 4.38 at t = 0).
    d = table_4_1_design(3)
    CG = float(np.ravel(d.C) @ np.ravel(d.G))
    ro0, ro1 = fig_4_1_to_4_9_rollout(3), ch4.sign0_is_1_rollout(3)
    assert ro0.signal("s")[0] == 0.0 == ro1.signal("s")[0]
    assert ro0.signal("s")[1] == pytest.approx(CG, abs=1e-15)  # 0.01005
    assert ro1.signal("s")[1] == pytest.approx(CG - d.epsilon * d.T, abs=1e-15)  # 0.00805
    # Fig. 4.8: max s read as [0.010, 0.012]: inside only with sign(0) = 0.
    base, alt = got["fig4.8.s_max"], got["fig4.8.s_max" + tail]
    assert base.ours == pytest.approx(CG) and 0.010 <= base.ours <= 0.012
    assert alt.ours == pytest.approx(CG - d.epsilon * d.T) and alt.ours < 0.010
    assert (base.status, alt.status) == ("figure-only", "mismatch")
    # Fig. 4.3: min u of controller 1 read as [-4.5, -4.0]: inside only with sign(0) = 0.
    base, alt = got["fig4.3.u_min"], got["fig4.3.u_min" + tail]
    assert -4.5 <= base.ours <= -4.0 < alt.ours
    assert (base.status, alt.status) == ("figure-only", "mismatch")
    # The rest of Fig. 4.8 does not see sign(0) (its extremes come after the first step).
    for key, status in (("fig4.8.s_min", "mismatch"), ("fig4.8.s_band", "figure-only")):
        assert got[key].status == got[key + tail].status == status
        assert got[key + tail].ours == pytest.approx(got[key].ours, abs=1e-12)
    # No other row of Figs 4.1-4.9 changes verdict under sign(0) = 1.
    alt_rows = {e.key: e for e in evaluate(ch4.FIGURE_4_1_TO_4_9_ROWS, ch4.runs(sign0_is_1=True))}
    changed = sorted(k for k, e in alt_rows.items() if e.status != got[k].status)
    assert changed == ["fig4.3.u_min", "fig4.8.s_max"]
    parts = parse_reading("fig4.8.s_max" + tail, got["fig4.8.s_max" + tail].reason)
    assert parts["base_reading"] == "sign0_is_0" and parts["supported"] == "both"
    assert "l. 469" in parts["evidence"] and "l. 1177-1180" in parts["evidence"]


def test_sign_at_zero_law_differs_from_4_15_only_at_s_zero():
    from osmc.published.ch4_discrete import _SignAtZero

    d = table_4_1_design(3)
    base, alt = ReachingLawDiscreteSMC.from_design(d), _SignAtZero.from_design(d)
    for law in (base, alt):
        law.reset([1.0, 0.0])
    (u0,), _ = base(0.0, [1.0, 0.0])
    (u1,), _ = alt(0.0, [1.0, 0.0])
    CG = float(np.ravel(d.C) @ np.ravel(d.G))
    assert u1 - u0 == pytest.approx(-d.epsilon * d.T / CG)  # s_0 = 0: the sign(0) term
    assert alt.u_prev == u1  # what 4.14 subtracts at the next sample
    # At the next sample (s != 0) the laws agree but for 4.14's estimate, which sees the
    # extra control as a disturbance of -CG (u1 - u0) and hands it back: u differs by it.
    x = [0.9, -0.2]
    (v0,), (s0, *_) = base(0.01, x)
    (v1,), (s1, *_) = alt(0.01, x)
    assert s0 == s1 != 0.0
    assert v1 - v0 == pytest.approx(u1 - u0, rel=1e-9)
