"""§2.5.3, double integrator: eq. 2.54, Table 2.1, Tables 2.2-2.3 and Figs 2.2-2.6 as
computed by osmc.published.ch2_double_integrator, against closed forms and exact
expectations, and the findings about the printed values pinned with their evidence."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from osmc.design.lqr import lqr
from osmc.design.osmc_lqr import expected_state_cost, on_surface_rate_gains, osmc_lqr
from osmc.parameters import defaults
from osmc.published import ch2_double_integrator as di
from osmc.published import evaluate, judge_printed
from osmc.simulate import simulate, zoh_matrices
from osmc.systems.double_integrator import DoubleIntegrator

PLANT = DoubleIntegrator()
A, B, E = PLANT.matrices()


@pytest.fixture(scope="module")
def study():
    return di.cost_study()  # 10 realisations x 4 controllers x 20 s at 1 ms (cached)


@pytest.fixture(scope="module")
def table():
    entries = di.entries()
    keys = [e.key for e in entries]
    assert len(keys) == len(set(keys))
    return {e.key: e for e in entries}


# ------------------------------------------------------------------ designs
def test_eq_2_54_gain_is_the_closed_form(table):
    # Double integrator, Q = diag(q1, q2), R = 1: K = [sqrt(q1), sqrt(q2 + 2 sqrt(q1))].
    K = di.designs().optimal.K[0]
    assert K == pytest.approx([10.0, math.sqrt(120.0)], rel=1e-12)
    assert table["eq2.54.k1"].status == "match" and table["eq2.54.k2"].status == "match"


@pytest.mark.parametrize("name", di.CONTROLLERS)
def test_parameters_default_to_the_problem_data(name):
    p = defaults(di.parameters(name))
    assert (p["x0.x1"], p["x0.x2"], p["duration"], p["control_dt"]) == (3.0, 0.0, 20.0, 1e-3)
    design = {"M", "epsilon", "c1"} if name == "smc" else {"Q11", "Q22", "R"}
    if name.startswith("osmc"):
        design |= {"M", "epsilon"}
    assert set(p) - {"x0.x1", "x0.x2", "duration", "control_dt"} == design
    assert p.get("M") in (None, di.SMC_M if name == "smc" else di.OSMC_M)


def test_controller_factory_designs_with_the_parameter_values():
    def law(name, **over):
        return di.controller_factory(name, PLANT, {**defaults(di.parameters(name)), **over})()

    def rate(controller) -> tuple[float, ...]:
        return (*controller.surface_rate.kx, controller.surface_rate.kphi)

    K = lqr(A, B, np.diag([100.0, 50.0]), np.array([[2.0]])).K
    (u,), _ = law("optimal", Q22=50.0, R=2.0)(0.0, (1.0, 2.0))
    assert u == pytest.approx(-float(K[0] @ [1.0, 2.0]), rel=1e-15)
    smc = law("smc", M=20.0, epsilon=0.2, c1=3.0)
    assert (smc.M, smc.epsilon, smc.C) == (20.0, 0.2, (3.0, 1.0))
    d = osmc_lqr(A, B, di.OSMC_C, M=30.0, epsilon=0.1, Q=di.Q_2_53, R=1.0, disturbance_bound=15.0)
    for name, k in (("osmc", d.k), ("osmc_on_surface", on_surface_rate_gains(d))):
        got = law(name, M=30.0)
        assert got.M == 30.0 and rate(got) == tuple(float(v) for v in k)
    # At the defaults, the designs the entries judge.
    assert rate(law("osmc")) == tuple(float(v) for v in di.designs().osmc.k)


def test_table_2_1_entries_follow_the_stated_sign_convention(table):
    assert table["table2.1.k.negated_phi"].status == "match"
    assert judge_printed(["-10", "175.0455", "-186"], table["table2.1.k.negated_phi"].ours)
    # In eq. 2.26's own convention k1, k2 flip sign; k3 = -M/eps agrees.
    assert table["table2.1.k1"].ours == pytest.approx(10.0, rel=1e-9)
    assert table["table2.1.k2"].ours == pytest.approx(10.0 * math.sqrt(1.2) - 186.0, rel=1e-9)
    assert [table[f"table2.1.k{i}"].status for i in (1, 2, 3)] == [
        "convention",
        "convention",
        "match",
    ]
    for i in (1, 2):
        assert "convention: the printed k are for -phi" in table[f"table2.1.k{i}"].reason
    assert table["table2.1.c2"].status == "match"


def test_table_2_1_M_does_not_follow_from_the_search(table):
    d = di.designs()
    # Evidence 1: Step 3 runs to the end of the search interval (no interior minimiser).
    assert d.search.at_bound and d.search.M == pytest.approx(di.SEARCH_M_BOUNDS[1])
    assert d.search_with_control.M == pytest.approx(di.OSMC_M, rel=1e-6)
    # Evidence 2: at the optimal gains of any M, (2.51) is the LQR loop's stationary cost
    # rate (1/2 W tr(Q Sigma) with W = 1), the same for every M: nothing singles out 18.6.
    lqr_rate = di.white_noise_i2("optimal", 1.0) / (di.DURATION - di.I2_START)
    for M in (15.5, di.OSMC_M, 100.0, di.SEARCH_M_BOUNDS[1]):
        k = osmc_lqr(A, B, di.OSMC_C, M=M, epsilon=di.EPSILON, Q=di.Q_2_53).k
        cost = expected_state_cost(A, B, di.OSMC_C, M=M, epsilon=di.EPSILON, k=k, Q=di.Q_2_53)
        assert cost == pytest.approx(lqr_rate, rel=1e-8)
    assert table["table2.1.M"].status == "thesis-error"
    assert table["table2.1.M"].ours == pytest.approx(di.SEARCH_M_BOUNDS[1])


def test_printed_k_in_eq_2_26_convention_is_unstable_as_the_reason_says(table):
    # u = -(Chat + k)/CB . [x; phi] with Chat = [0, 186, 186]: u = 10 x1 - 361.0455 x2,
    # characteristic polynomial l^2 + 361.0455 l - 10 (and the layer mode -186).
    root = (-361.0455 + math.sqrt(361.0455**2 + 40.0)) / 2.0
    for key in ("table2.1.k1", "table2.1.k2"):
        reason = table[key].reason
        assert "u = 10 x1 - 361.0455 x2" in reason and f"{root:+.4g})" in reason
        assert table[key].status == "convention"


# ------------------------------------------------------------- the tables
def test_osmc_is_the_optimal_control_inside_the_layer(study):
    # Inside |s| <= eps the OSMC control is u = -(Chat + k) z = -K_lqr x for any phi.
    for a, b in zip(study.I1["osmc"], study.I1["optimal"], strict=True):
        assert a == pytest.approx(b, rel=1e-10)
    for a, b in zip(study.I2["osmc"], study.I2["optimal"], strict=True):
        assert a == pytest.approx(b, rel=1e-8)
    assert max(study.noise_max) < di.NOISE_BOUND < di.OSMC_M  # Theorem 2.1's condition
    s = study.figure["osmc"].signal("s")
    # |s| <= max|xi| / (M/eps): s_{k+1} = (1 - h M/eps) s_k + h xi_k (CA = 0 here).
    assert np.max(np.abs(s)) <= max(study.noise_max) / (di.OSMC_M / di.EPSILON) + 1e-12


def _held_noise_expectation(name: str) -> tuple[float, float]:
    """E[I1] - I1(noise-free), E[I2] - I2(noise-free) of a linear sampled loop under the
    held Gaussian noise, exactly: the covariance of [w; xi] is propagated step by step
    through the ZOH loop (xi re-drawn every NOISE_SAMPLE_TIME) and summed with the same
    trapezoid/rectangle weights as osmc.metrics.quadratic_cost. Clipping at 15 = 4.7
    sigma is ignored (it changes the variance by < 1e-5 relative)."""
    h = di.CONTROL_DT
    F, G, Gd = zoh_matrices(A, B, E, h)
    d = di.designs()
    if name in ("optimal", "osmc"):
        L = d.optimal.K
        Phi, Gam = F - G @ L, Gd
    elif name == "smc":  # inside the layer: u = -(C A + (M/eps) C) x / CB
        C = np.asarray(di.SMC_C)
        L = ((C @ A + (di.SMC_M / di.EPSILON) * C) / di.SMC_C[1])[None, :]
        Phi, Gam = F - G @ L, Gd
    else:  # osmc_on_surface in z = [x; phi]: u = -(Chat + k') z / CB, phi+ = phi + h k'.z
        o, kv = d.osmc, d.osmc_on_surface_k[None, :]
        L = (o.system.C_hat + kv) / o.CB
        Phi = np.zeros((3, 3))
        Phi[:2, :2] = F
        Phi[:2, :] -= G @ L
        Phi[2, :] = np.array([0.0, 0.0, 1.0]) + h * kv[0]
        Gam = np.vstack([Gd, [[0.0]]])
    nw = Phi.shape[0]
    T = np.eye(nw + 1)
    T[:nw, :nw], T[:nw, nw:] = Phi, Gam
    Qw = np.zeros((nw, nw))
    Qw[:2, :2] = di.Q_2_53
    m = round(di.NOISE_SAMPLE_TIME / h)
    N = round(di.DURATION / h)
    S = np.zeros((nw + 1, nw + 1))
    q = np.empty(N + 1)
    uu = np.empty(N)
    for k in range(N):
        if k % m == 0:  # a new independent sample: no correlation with the past
            S[nw, :], S[:, nw] = 0.0, 0.0
            S[nw, nw] = di.NOISE_STD**2
        q[k] = np.trace(Qw @ S[:nw, :nw])
        uu[k] = (L @ S[:nw, :nw] @ L.T)[0, 0]
        S = T @ S @ T.T
    q[N] = np.trace(Qw @ S[:nw, :nw])
    k10 = round(di.I2_START / h)
    trap = lambda v: h * (np.sum(v) - 0.5 * (v[0] + v[-1]))  # noqa: E731
    return 0.5 * (trap(q) + h * np.sum(uu)), 0.5 * trap(q[k10:])


@pytest.mark.parametrize("name", di.CONTROLLERS)
def test_tables_agree_with_the_exact_held_noise_expectation(study, name):
    e1, e2 = _held_noise_expectation(name)
    free = study.noise_free[name]
    checks = [("I2", e2 + di.i2(free))]
    if name != "smc":  # the SMC is linear only after its reaching phase (I2's window)
        checks.append(("I1", e1 + di.i1(free)))
    for fn, expected in checks:
        values = np.asarray(getattr(study, fn)[name])
        sem = np.std(values, ddof=1) / math.sqrt(values.size)
        # Ten fixed seeds: the mean lies within 3 standard errors of the expectation.
        assert abs(values.mean() - expected) <= 3.0 * sem, (fn, values.mean(), expected, sem)


def test_printed_I2_magnitudes_fit_the_10_to_20_s_window_with_intensity_near_0_1(study, table):
    # White-noise limit, x1'' + a x1' + b x1 = xi: var x1 = W/(2ab), var x2 = W/(2a);
    # I2 = 10 s x (1/2)(100 var x1 + 100 var x2).
    def white(a, b):
        return 10.0 * 0.5 * (100.0 / (2 * a * b) + 100.0 / (2 * a))

    lqr_unit, smc_unit = white(math.sqrt(120.0), 10.0), white(152.0, 300.0)
    assert di.white_noise_i2("optimal", 1.0) == pytest.approx(lqr_unit, rel=1e-10)
    assert di.white_noise_i2("smc", 1.0) == pytest.approx(smc_unit, rel=1e-10)
    assert di.white_noise_i2("osmc", 1.0) == pytest.approx(lqr_unit, rel=1e-9)
    # The printed means imply W = 0.1027 (optimal) and 0.0977 (SMC): both near 0.1, our W.
    assert di.noise(0).intensity == pytest.approx(0.1, rel=1e-12)
    for name, implied in (("optimal", 0.10265), ("smc", 0.09768)):
        W = float(di._TABLE_2_3_MEAN[name]) / di.white_noise_i2(name, 1.0)
        assert W == pytest.approx(implied, abs=5e-5)
        assert f"the printed mean implies W = {W:.4g}" in table[f"table2.3.{name}.mean"].reason
    # The window [10, 20] s holds noise only; over [0, 20] s without the 1/2 the
    # deterministic part alone would be x0'P x0 = 944.6 for the optimal control.
    for name in ("optimal", "smc"):
        assert di.i2(study.noise_free[name]) < 1e-5
    P = lqr(A, B, di.Q_2_53, di.R_2_53).P
    x0 = np.asarray(di.X0)
    state_part = 2.0 * (
        di.i1(study.noise_free["optimal"])
        - 0.5 * float(np.sum(study.noise_free["optimal"].u[:, 0] ** 2) * di.CONTROL_DT)
    )
    assert state_part == pytest.approx(944.58, abs=0.01)
    assert float(x0 @ P @ x0) > state_part  # the rest is the control term


def test_printed_I1_of_optimal_and_osmc_is_below_the_finite_horizon_minimum(study, table):
    d = di.designs()
    P = lqr(A, B, di.Q_2_53, di.R_2_53).P
    x0 = np.asarray(di.X0)
    # The 20 s horizon loses exp(-2 * 1.005 * 20) of the infinite-horizon value.
    assert d.finite_horizon_cost == pytest.approx(0.5 * float(x0 @ P @ x0), rel=1e-9)
    for name in ("optimal", "osmc"):
        printed = [float(v) for v in di._TABLE_2_2[name]]
        # The evidence: the printed mean and every realisation lie below the bound.
        assert float(di._TABLE_2_2_MEAN[name]) < d.finite_horizon_cost - 6.0
        assert max(printed) < d.finite_horizon_cost - 6.0
        assert f"is below {d.finite_horizon_cost:.2f}" in table[f"table2.2.{name}.mean"].reason
        assert table[f"table2.2.{name}.mean"].status == "thesis-error"
    # Our sampled noise-free optimal control pays slightly more than the minimum.
    free = di.i1(study.noise_free["optimal"])
    assert 0.0 < free - d.finite_horizon_cost < 1e-2


def test_smc_noise_free_I1_exceeds_the_printed_mean(study, table):
    # Continuous-time SMC of eq. 2.55, in closed form. Reaching phase (s = 2 x1 + x2 > eps):
    # u = -2 x2 - 15, so x2 = -7.5 (1 - e^-2t), x1 = 3 - 7.5 t + 3.75 (1 - e^-2t),
    # u = -15 e^-2t and s = 6 - 15 t, reaching s = eps at t_r = 5.9 / 15. Inside the layer
    # the loop is linear (s' = -150 s keeps it there): the rest of the cost is
    # (1/2) x(t_r)' Y x(t_r) with a Lyapunov equation (the tail beyond 20 s is e^-78).
    t_r = (6.0 - di.EPSILON) / di.SMC_M

    def x_reach(t):
        e = math.exp(-2.0 * t)
        return 3.0 - 7.5 * t + 3.75 * (1.0 - e), -7.5 * (1.0 - e), -15.0 * e

    def integrand(t):
        x1, x2, u = x_reach(t)
        return 0.5 * (100.0 * x1 * x1 + 100.0 * x2 * x2 + u * u)

    phase1 = scipy.integrate.quad(integrand, 0.0, t_r, epsabs=1e-12, epsrel=1e-13)[0]
    C = np.asarray(di.SMC_C)
    L = ((C @ A + (di.SMC_M / di.EPSILON) * C) / di.SMC_C[1])[None, :]
    A_cl = A - B @ L
    Y = scipy.linalg.solve_continuous_lyapunov(A_cl.T, -(di.Q_2_53 + L.T @ L))
    xr = np.array(x_reach(t_r)[:2])
    assert 2.0 * xr[0] + xr[1] == pytest.approx(di.EPSILON, abs=1e-12)
    continuous = phase1 + 0.5 * float(xr @ Y @ xr)
    # The sampled law converges at first order: Richardson from h and 2h.
    h = di.CONTROL_DT
    j_h = di.i1(study.noise_free["smc"])
    r2 = simulate(PLANT, di.controllers()["smc"], di.X0, duration=di.DURATION, control_dt=2 * h)
    j_2h = di.i1(r2)
    assert (j_2h - continuous) / (j_h - continuous) == pytest.approx(2.0, rel=0.1)
    assert 2.0 * j_h - j_2h == pytest.approx(continuous, abs=0.1 * abs(j_h - continuous))
    printed = float(di._TABLE_2_2_MEAN["smc"])
    assert continuous > 1.03 * printed  # noise only adds
    assert di.i1(study.noise_free["smc"]) > printed  # the evidence the status rests on
    assert table["table2.2.smc.mean"].status == "mismatch"


def test_claims_and_their_statuses(study, table):
    m2 = {n: np.mean(study.I2[n]) for n in di.CONTROLLERS}
    # The evidence for the OSMC findings: realisation by realisation our OSMC's I1 and I2
    # are the optimal control's (the same loop inside the layer, never left: |xi| < M) ...
    for fn in ("I1", "I2"):
        for a, b in zip(getattr(study, fn)["osmc"], getattr(study, fn)["optimal"], strict=True):
            assert a == pytest.approx(b, rel=1e-8)
    assert max(study.noise_max) < di.OSMC_M
    # ... while the printed means differ far beyond their printed digits.
    p2 = {n: float(di._TABLE_2_3_MEAN[n]) for n in ("osmc", "optimal")}
    p1 = {n: float(di._TABLE_2_2_MEAN[n]) for n in ("osmc", "optimal")}
    assert p2["osmc"] / p2["optimal"] == pytest.approx(0.0597, abs=5e-5)
    assert p1["osmc"] / p1["optimal"] - 1.0 > 50 * (0.05 / 480.1 + 0.05 / 485.4)
    assert table["sec2.5.3.I2_osmc_over_optimal"].ours == pytest.approx(1.0, rel=1e-8)
    assert table["sec2.5.3.I1_osmc_over_optimal"].ours == pytest.approx(1.0, rel=1e-12)
    for key in (
        "sec2.5.3.I2_osmc_over_optimal",
        "sec2.5.3.I1_osmc_over_optimal",
        "table2.3.osmc.mean",
    ):
        assert table[key].status == "thesis-error", key
    # The corrected variant achieves the robustness claim (I2 a few % of the optimal's).
    assert m2["osmc_on_surface"] / m2["optimal"] < 0.0597
    assert table["sec2.5.3.I1_optimal_best"].ours is True
    assert table["sec2.5.3.I1_smc_worst"].ours is True
    # Fig. 2.6's 'much larger': the x1 std on [6, 20] s; the OSMC's equals the optimal's
    # (ratio 1, false under any reading of 'larger'), the SMC's is a twentieth of it (true
    # for any threshold above 0.05; the module's 1/2 is a reading, not a fitted value).
    late = di.r_mask(study.figure["optimal"], 6.0, di.DURATION)
    std = {n: np.std(study.figure[n].signal("x1")[late]) for n in di._PUBLISHED}
    assert std["osmc"] / std["optimal"] == pytest.approx(1.0, rel=1e-9)
    assert std["smc"] / std["optimal"] < 0.06
    assert table["fig2.6.osmc_over_optimal_x1_spread_after_6s"].ours is False
    assert table["fig2.6.osmc_over_optimal_x1_spread_after_6s"].status == "thesis-error"
    assert table["fig2.6.smc_over_optimal_x1_spread_after_6s"].ours is True
    assert table["fig2.6.smc_over_optimal_x1_spread_after_6s"].status == "match"


# ------------------------------------------------------------------ figures
def test_figure_observables_against_closed_forms(study, table):
    free = study.noise_free
    # u(0): -K x0 = -30 (optimal, OSMC), -2 x2 - 15 sat(6/0.1) = -15 (SMC).
    assert free["optimal"].u[0, 0] == pytest.approx(-30.0, rel=1e-12)
    assert free["osmc"].u[0, 0] == pytest.approx(-30.0, rel=1e-12)
    assert free["smc"].u[0, 0] == pytest.approx(-15.0, rel=1e-12)
    # SMC reaching phase: s' = -15 from s(0) = 6 until |s| = eps: t = 5.9 / 15 s.
    s = free["smc"].signal("s")
    t_reach = free["smc"].t[int(np.argmax(np.abs(s) <= di.EPSILON))]
    assert abs(t_reach - 5.9 / 15.0) <= di.CONTROL_DT
    # Noise-free optimal x2: 3 l1 l2 (e^{l1 t} - e^{l2 t}) / (l2 - l1), peak at
    # t* = ln(l2 / l1) / (l1 - l2); the sampled loop differs by O(h |l_fast|) ~ 1%.
    l1, l2 = np.sort(np.roots([1.0, math.sqrt(120.0), 10.0]).real)[::-1]
    t_star = math.log(l2 / l1) / (l1 - l2)
    x2_peak = abs(3 * l1 * l2 * (math.exp(l1 * t_star) - math.exp(l2 * t_star)) / (l2 - l1))
    got = float(np.max(np.abs(free["optimal"].signal("x2"))))
    assert got == pytest.approx(x2_peak, rel=di.CONTROL_DT * abs(l2))
    for key in ("fig2.4.s_bound", "fig2.5.s_bound", "fig2.2.noise_max"):
        assert table[key].status == "match"


def test_figure_readings_are_the_outermost_tick_intervals(table):
    # Axis convention (module comment, as ch3): an extreme lies in the outermost tick
    # interval of its axis. x2 of Figs 2.3-2.5 is -5..5 with ticks 5 (labels -5, 0, 5), so
    # the reading of max |x2| is [0, 5], the whole half-axis: one tick per half-axis is all
    # the figure resolves. u of Figs 2.3/2.5 is -40..20 (ticks 20): max |u| in [20, 40]; u of
    # Fig. 2.4 is -20..20 (ticks 20): [0, 20]. These are transient extremes with closed
    # forms, which the entries carry: u(0) = -K x0 = -30 (optimal, OSMC) and -15 (SMC);
    # the SMC's reaching phase x2 = -7.5 (1 - e^-2t) until t_r = 5.9/15 s.
    intervals = {"x2_peak": (0.0, 5.0), "x1_final": (-0.5, 0.5)}  # x1: a quarter of tick 2
    u_peak = {
        "fig2.3": (20.0, 40.0, 30.0),
        "fig2.4": (0.0, 20.0, 15.0),
        "fig2.5": (20.0, 40.0, 30.0),
    }
    t_r = (6.0 - di.EPSILON) / di.SMC_M
    x2_smc = 7.5 * (1.0 - math.exp(-2.0 * t_r))
    assert table["fig2.4.x2_peak"].ours == pytest.approx(x2_smc, rel=0.01)
    for fig, (lo, hi, closed) in u_peak.items():
        e = table[f"{fig}.u_peak"]
        assert e.ours == pytest.approx(closed, rel=1e-12)
        assert f"reading [{lo:g}, {hi:g}], ours inside" in e.reason
        assert e.status == "figure-only"
        for what, (lo, hi) in intervals.items():
            e = table[f"{fig}.{what}"]
            assert lo <= e.ours <= hi and f"reading [{lo:g}, {hi:g}], ours inside" in e.reason
            assert e.status == "figure-only"
    # Fig. 2.6: observation 2 ('After 6 seconds ... x1 is around the origin') bounds the
    # settling time above; observation 1 ('Before 2 seconds, when x1 is far from the origin',
    # about the optimal control and the OSMC) bounds theirs below. The band 0.1 is ours.
    for name, lo in (("optimal", 2.0), ("osmc", 2.0), ("smc", 0.0)):
        e = table[f"fig2.6.{name}.x1_settling"]
        assert lo <= e.ours <= 6.0 and f"reading [{lo:g}, 6], ours inside" in e.reason
        assert e.status == "figure-only"
    # The intervals end where the printed axes end (FIGURE_AXES).
    for name in ("optimal", "smc", "osmc"):
        (fig,) = di.FIGURES[name]
        axes = di.FIGURE_AXES[fig]
        assert table[f"{fig}.u_peak"].printed == 0.5 * (u_peak[fig][0] - axes["u"][0])
        assert f"x2 axis {axes['x2'][0]:g}..{axes['x2'][1]:g}" in table[f"{fig}.x2_peak"].reason
    # A reading outside its interval fails (the statuses are computed, not typed).
    assert di._in_reading(0.0, 5.0, 5.5, "why")[0] == "mismatch"


# ------------------------------------------------- sensitivity: the control period
# Figs 2.3-2.6 under the continuous-time evaluation of the laws (.reading.continuous rows):
# per row, the interval it is judged by (the base row's reading), and the verdict under the
# 1 ms hold (the base row) and under the continuous evaluation (the reading row).
_FIG_READINGS = {
    "fig2.3.x1_final": (-0.5, 0.5),
    "fig2.3.x2_peak": (0.0, 5.0),
    "fig2.3.u_peak": (20.0, 40.0),
    "fig2.4.x1_final": (-0.5, 0.5),
    "fig2.4.x2_peak": (0.0, 5.0),
    "fig2.4.u_peak": (0.0, 20.0),
    "fig2.4.s_bound": (0.0, di.EPSILON),  # Theorem 2.1: |s| < eps after reaching
    "fig2.5.x1_final": (-0.5, 0.5),
    "fig2.5.x2_peak": (0.0, 5.0),
    "fig2.5.u_peak": (20.0, 40.0),
    "fig2.5.s_bound": (0.0, di.EPSILON),
    "fig2.6.optimal.x1_settling": (2.0, 6.0),
    "fig2.6.smc.x1_settling": (0.0, 6.0),
    "fig2.6.osmc.x1_settling": (2.0, 6.0),
    "fig2.6.osmc_minus_optimal_x1_before_2s": (0.0, 0.125),
}
_FIG_VERDICTS = {
    **{key: "figure-only" for key in _FIG_READINGS},
    "fig2.4.s_bound": "match",
    "fig2.5.s_bound": "match",
    "fig2.6.smc_over_optimal_x1_spread_after_6s": "match",
    "fig2.6.osmc_over_optimal_x1_spread_after_6s": "thesis-error",
}


def test_control_period_rows_pin_each_verdict_under_both_readings(table):
    from osmc.published import parse_reading

    readings = sorted(k for k in table if ".reading." in k)
    assert readings == sorted(f"{k}.reading.continuous" for k in _FIG_VERDICTS)
    cont = di.continuous_figure_runs()
    # The base rows' code on these runs.
    recomputed = {e.key: e for e in evaluate(di.FIGURE_ROWS, di.figure_runs(continuous=True))}
    for key, verdict in _FIG_VERDICTS.items():
        base, alt = table[key], table[f"{key}.reading.continuous"]
        assert base.status == verdict and alt.status == verdict, key
        assert alt.ours == recomputed[key].ours and alt.printed == base.printed
        if key in _FIG_READINGS:
            lo, hi = _FIG_READINGS[key]
            assert lo <= base.ours <= hi and lo <= alt.ours <= hi, key
        parts = parse_reading(alt.key, alt.reason)
        assert parts["base"] == key and parts["base_reading"] == "hold_1ms"
        assert parts["supported"] == "continuous" and "l. 1944-1948" in parts["evidence"]
    # The two spread claims: std of x1 on [6, 20] s, continuous evaluation.
    late = di.r_mask(cont["optimal"], 6.0, di.DURATION)
    std = {n: np.std(cont[n].signal("x1")[late]) for n in ("optimal", "smc", "osmc")}
    assert std["smc"] / std["optimal"] < 0.5 < std["osmc"] / std["optimal"]
    # The reaching SMC's u starts at -30 under both readings (u(0) is the same law at x0).
    assert table["fig2.3.u_peak"].ours == pytest.approx(30.0)
    assert table["fig2.3.u_peak.reading.continuous"].ours == pytest.approx(30.0)


def test_control_period_summary_is_the_largest_difference_and_linear_in_the_period(table):
    e = table["sec2.5.3.control_period"]
    hold, cont = di.cost_study().figure, di.continuous_figure_runs()
    names = ("optimal", "smc", "osmc")
    diffs = {n: np.abs(hold[n].x - cont[n].x[:, :2]) for n in names}
    largest = max(float(d.max()) for d in diffs.values())
    assert e.ours[0] == pytest.approx(largest, rel=1e-12)
    # millimetres of x2 in the first transient, far below a quarter tick of the figures
    assert 1e-3 < largest < 0.01 and e.status == "match"
    assert max(float(d[:, 0].max()) for d in diffs.values()) < 0.125  # Fig. 2.6's x1
    # Order 1: halving the period halves the difference; the fitted slope is 1.
    fit = di.hold_convergence()
    assert fit[5e-4] / fit[1e-3] == pytest.approx(0.5, rel=0.02)
    assert fit[1e-3] / fit[2e-3] == pytest.approx(0.5, rel=0.02)
    assert e.ours[1] == pytest.approx(1.0, abs=0.03)
    # The fit's window [0, 5] s holds the 1 ms hold's largest difference over the run.
    assert fit[1e-3] == pytest.approx(largest, rel=1e-12)
