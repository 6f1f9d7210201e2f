"""Identifying the noise of Tables 2.2-2.3 (§2.5.3): which held noise reproduces both
printed mean I2s, and what it then predicts for the other columns.

The text says only "band-limited white noise ... maximum magnitude less than 15" (l.
1965-1970) and shows one realisation (Fig. 2.2, ±15 axis). A noise that a 2007 simulation
would use is a zero-order-held sequence of independent samples: a hold time T, a sample
distribution (Gaussian, Gaussian clipped at the bound, uniform on [-b, b]) and a variance
sigma^2 (intensity W = sigma^2 T, the two-sided PSD it approximates at low frequency).

Why two numbers identify it. The optimal control's loop (u = -K x) and the SMC's loop
inside its boundary layer (u = -2 x2 - (M/eps)(2 x1 + x2), |s| < eps = 0.1 almost always:
checked below) are linear, so E[I2] over [10, 20] s is W times a gain g_c(T) of the
spectrum alone (the transient from x(0) = (3, 0) has decayed by e^-10 by t = 10 s: a share
of 1e-6). The ratio g_smc(T) / g_opt(T) depends on T only: the SMC's loop (bandwidth 150
rad/s) sees the roll-off of the held noise's spectrum, sinc^2(omega T / 2), that the
optimal loop (about 10 rad/s) does not. The printed ratio 0.1612 / 2.577 fixes T; then
2.577 fixes W; the distribution does not enter E[I2] (second moments only) but decides
whether |xi| < 15 holds and how Fig. 2.2 looks.

How E[I2] is computed: exactly, for the sampled-data loop (u held over the 1 ms control
period, the noise held over T), from second moments. On a fine step delta that divides
both periods (0.1 ms), the augmented state z = (x1, x2, u, xi) advances linearly; at a
control instant u <- -K x, at a noise instant xi <- a fresh sample (variance sigma^2);
over each step the cost (1/2) ∫ x'Qx dt is a quadratic form in z (Van Loan's integral).
The stationary second moment is the fixed point of the map over one common period (a
discrete Lyapunov equation), and E[I2] is 10 s times the stationary cost rate. (The exact
integral: our tables integrate the 1 ms samples by the trapezoid rule, lower by about
(h omega)^2 / 12, 0.2 % for the SMC's 150 rad/s and 1e-5 for the optimal loop, a tenth of
a standard error or less.) The
simulated realisations (:func:`osmc.simulate.simulate`, the same laws with the
saturation) check it (tests/osmc/test_ch2_noise.py).

The fit: over hold times on a grid of 0.1 ms steps from 0.1 ms to 100 ms (every common
simulation step of the time among them: 1e-4, 1e-3, 1e-2 s), W by weighted least squares
on the two printed means, each weighted by its standard error (the printed column's
sample standard deviation over sqrt(10)); the hold time that minimises the sum of squared
z-scores is the fit. No column is tuned on its own: the other columns (OSMC's I2, the
three I1 means, the spreads of the columns) are predictions.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.special

from osmc.published import Entry, Row, Verdict, evaluate
from osmc.published import ch2_double_integrator as ch2
from osmc.systems.double_integrator import DoubleIntegrator

__all__ = [
    "FAMILY_HOLD_TIMES",
    "FINE_STEP",
    "NoiseFit",
    "entries",
    "expected_costs",
    "fitted_models",
    "i1_expected",
    "identify",
    "scan",
    "simulable_fit",
]

FINE_STEP = 1e-4  # s: every hold time of the family is a multiple of it, so is control_dt
# The family's hold times (s): 0.1 ms to 100 ms, the common simulation steps among them.
FAMILY_HOLD_TIMES = (
    1e-4, 2e-4, 5e-4, 1e-3, 1.5e-3, 2e-3, 2.5e-3, 3e-3, 3.5e-3, 4e-3, 5e-3, 7e-3, 1e-2, 2e-2,
    5e-2, 1e-1,
)  # fmt: skip
DISTRIBUTIONS = ("gaussian", "clipped gaussian", "uniform")
_LINEAR = ("optimal", "smc")  # the two loops that are linear (the SMC inside its layer)


def _printed(column: str) -> np.ndarray:
    return np.array([float(v) for v in ch2._TABLE_2_3[column]])


def printed_mean_and_se(column: str) -> tuple[float, float]:
    """Table 2.3's printed mean of a column and its standard error (the sample standard
    deviation of its ten printed realisations over sqrt(10))."""
    v = _printed(column)
    return float(ch2._TABLE_2_3_MEAN[column]), float(np.std(v, ddof=1) / math.sqrt(v.size))


def _gain(name: str) -> np.ndarray:
    """u = -G x of the loop inside the boundary layer, (1, 2)."""
    A, _, _ = DoubleIntegrator().matrices()
    if name == "optimal":
        return np.asarray(ch2.designs().optimal.K, dtype=float).reshape(1, 2)
    C = np.asarray(ch2.SMC_C, dtype=float)
    return ((C @ A + (ch2.SMC_M / ch2.EPSILON) * C) / ch2._smc_cb()).reshape(1, 2)


@functools.cache
def _step_maps(delta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Over one fine step of length ``delta`` with u and xi held: the transition F of
    z = (x1, x2, u, xi), the cost form Qd (z'Qd z = ∫_0^delta x'Qx dt), and the same
    for x'Qx + u^2 (Qd_u, for I1)."""
    A, B, _ = DoubleIntegrator().matrices()
    Ac = np.zeros((4, 4))
    Ac[:2, :2], Ac[:2, 2:3], Ac[:2, 3:4] = A, B, B
    Qc = np.zeros((4, 4))
    Qc[:2, :2] = ch2.Q_2_53
    Qc_u = Qc.copy()
    Qc_u[2, 2] = float(ch2.R_2_53[0, 0])

    def van_loan(Qw):
        # ∫_0^delta e^{Ac' t} Qw e^{Ac t} dt from one exponential (Van Loan, 1978).
        big = np.zeros((8, 8))
        big[:4, :4], big[:4, 4:], big[4:, 4:] = -Ac.T, Qw, Ac
        E = scipy.linalg.expm(big * delta)
        return E[4:, 4:].T @ E[:4, 4:]

    F = scipy.linalg.expm(Ac * delta)
    return F, van_loan(Qc), van_loan(Qc_u)


def _schedule(hold_time: float) -> tuple[int, int, int]:
    """(steps per control period, steps per noise hold, steps per common period)."""
    m_u = round(ch2.CONTROL_DT / FINE_STEP)
    m_d = round(hold_time / FINE_STEP)
    if m_d < 1 or abs(m_d * FINE_STEP - hold_time) > 1e-9 * hold_time:
        raise ValueError(
            f"hold_time must be a whole multiple of {FINE_STEP:g} s, got {hold_time!r}"
        )
    return m_u, m_d, math.lcm(m_u, m_d)


def _period_maps(name: str, hold_time: float):
    """The steps of one common period as (linear map, noise injected) pairs acting on the
    second moment S = E[z z']: S <- L S L' + N."""
    m_u, m_d, period = _schedule(hold_time)
    F, Qd, _ = _step_maps(FINE_STEP)
    G = _gain(name)
    control = np.eye(4)
    control[2, :] = 0.0
    control[2, :2] = -G[0]
    fresh = np.eye(4)
    fresh[3, 3] = 0.0
    e_d = np.zeros((4, 4))
    e_d[3, 3] = 1.0
    steps = []
    for i in range(period):
        L = np.eye(4)
        N = np.zeros((4, 4))
        if i % m_u == 0:
            L = control @ L
        if i % m_d == 0:
            L, N = fresh @ L, e_d.copy()
        steps.append((L, N))
    return steps, F, Qd


@functools.cache
def _stationary_rate(name: str, hold_time: float) -> float:
    """Stationary E[(1/2) x'Qx] per second for unit sample variance (sigma^2 = 1)."""
    steps, F, Qd = _period_maps(name, hold_time)
    # Compose the affine map S -> P S P' + Nsum over the period (each step: event, then F).
    P = np.eye(4)
    Nsum = np.zeros((4, 4))
    for L, N in steps:
        P, Nsum = F @ L @ P, F @ (L @ Nsum @ L.T + N) @ F.T
    S = scipy.linalg.solve_discrete_lyapunov(P, Nsum)
    cost = 0.0
    for L, N in steps:
        S = L @ S @ L.T + N
        cost += float(np.trace(Qd @ S))
        S = F @ S @ F.T
    return 0.5 * cost / (len(steps) * FINE_STEP)


def expected_costs(name: str, hold_time: float, variance: float) -> float:
    """E[I2] of the optimal control's or the SMC's loop (the SMC linear inside its layer)
    under held noise of this hold time and sample variance: 10 s of the stationary rate
    (the transient's share is 1e-6, module docstring)."""
    if name not in _LINEAR:
        raise ValueError(f"name must be one of {_LINEAR} (the linear loops), got {name!r}")
    return (ch2.DURATION - ch2.I2_START) * variance * _stationary_rate(name, hold_time)


def i1_expected(name: str, hold_time: float, variance: float) -> float:
    """E[I1] = E[(1/2) ∫_0^20 (x'Qx + u^2) dt] from x(0) = (3, 0): the second moment
    propagated over the whole run (transient and noise together)."""
    steps, F, _ = _period_maps(name, hold_time)
    _, _, Qd_u = _step_maps(FINE_STEP)
    S = np.zeros((4, 4))
    S[:2, :2] = np.outer(ch2.X0, ch2.X0)
    total = 0.0
    n = round(ch2.DURATION / FINE_STEP)
    for i in range(n):
        L, N = steps[i % len(steps)]
        S = L @ S @ L.T + variance * N
        total += float(np.trace(Qd_u @ S))
        S = F @ S @ F.T
    return 0.5 * total


@dataclass(frozen=True)
class ScanRow:
    """One hold time of the family: the intensity W fitted to both printed means, the
    expected means at it, their z-scores, and the ratio g_smc / g_opt."""

    hold_time: float
    intensity: float
    ratio: float
    mean_optimal: float
    mean_smc: float
    z_optimal: float
    z_smc: float

    @property
    def chi2(self) -> float:
        return self.z_optimal**2 + self.z_smc**2


@functools.cache
def scan() -> tuple[ScanRow, ...]:
    """Every hold time of :data:`FAMILY_HOLD_TIMES` plus, around the best of them, every
    multiple of the fine step between its neighbours."""
    p = {n: printed_mean_and_se(n) for n in _LINEAR}

    def row(T: float) -> ScanRow:
        g = {n: expected_costs(n, T, 1.0 / T) for n in _LINEAR}  # per unit intensity
        # Weighted least squares for W: minimise sum ((W g - mean) / se)^2.
        num = sum(g[n] * p[n][0] / p[n][1] ** 2 for n in _LINEAR)
        den = sum(g[n] ** 2 / p[n][1] ** 2 for n in _LINEAR)
        W = num / den
        m = {n: W * g[n] for n in _LINEAR}
        z = {n: (m[n] - p[n][0]) / p[n][1] for n in _LINEAR}
        return ScanRow(
            T, W, g["smc"] / g["optimal"], m["optimal"], m["smc"], z["optimal"], z["smc"]
        )

    rows = {T: row(T) for T in FAMILY_HOLD_TIMES}
    best = min(rows.values(), key=lambda r: r.chi2).hold_time
    i = FAMILY_HOLD_TIMES.index(best)
    lo = FAMILY_HOLD_TIMES[max(i - 1, 0)]
    hi = FAMILY_HOLD_TIMES[min(i + 1, len(FAMILY_HOLD_TIMES) - 1)]
    k = round(lo / FINE_STEP)
    while k * FINE_STEP <= hi + 1e-12:
        T = round(k * FINE_STEP, 10)
        if T not in rows:
            rows[T] = row(T)
        k += 1
    return tuple(sorted(rows.values(), key=lambda r: r.hold_time))


def _clipped_variance(std: float, bound: float) -> float:
    """Var(clip(std Z, -bound, bound)), Z standard normal (closed form)."""
    a = bound / std
    phi = math.exp(-0.5 * a * a) / math.sqrt(2.0 * math.pi)
    tail = 0.5 * scipy.special.erfc(a / math.sqrt(2.0))
    inside = (1.0 - 2.0 * tail) - 2.0 * a * phi  # E[Z^2; |Z| < a]
    return std * std * inside + 2.0 * tail * bound * bound


@dataclass(frozen=True)
class DistributionFit:
    """One distribution at the fitted (hold time, variance): its parameter, whether
    |xi| < 15 holds, and the largest |xi| of realisation 1 (Fig. 2.2)."""

    distribution: str
    parameter: str
    value: float
    bound_holds: bool
    why: str


@dataclass(frozen=True)
class NoiseFit:
    """The identification's result (module docstring)."""

    best: ScanRow
    rows: tuple[ScanRow, ...]
    distributions: tuple[DistributionFit, ...]
    layer_fraction: float  # P(|s| >= eps) of the SMC's loop at the fit (linearity check)

    @property
    def variance(self) -> float:
        return self.best.intensity / self.best.hold_time


def _distribution_fits(T: float, variance: float) -> tuple[DistributionFit, ...]:
    bound = ch2.NOISE_BOUND
    sigma = math.sqrt(variance)
    n_samples = len(ch2.SEEDS) * round(ch2.DURATION / T)
    tail = math.erfc(bound / (sigma * math.sqrt(2.0)))  # P(|N(0, sigma^2)| >= 15)
    p_exceed = -math.expm1(n_samples * math.log1p(-tail)) if tail < 1.0 else 1.0
    gauss = DistributionFit(
        "gaussian",
        "std",
        sigma,
        p_exceed < 0.5,
        f"P(max |xi| >= {bound:g} over the {n_samples} samples of ten realisations) = "
        f"{p_exceed:.3g}",
    )
    if variance < bound * bound:
        pre = scipy.optimize.brentq(
            lambda s: _clipped_variance(s, bound) - variance, sigma, 100.0 * sigma + bound
        )
        clipped = DistributionFit(
            "clipped gaussian",
            "std before clipping",
            pre,
            True,
            f"clipped at {bound:g}: {math.erfc(bound / (pre * math.sqrt(2.0))):.2%} of the "
            "samples sit at the bound (flat tops at ±15 in Fig. 2.2)",
        )
    else:
        clipped = DistributionFit(
            "clipped gaussian", "std before clipping", math.inf, False, "variance above 15^2"
        )
    b = math.sqrt(3.0 * variance)
    uniform = DistributionFit(
        "uniform",
        "bound b",
        b,
        b < bound,
        f"uniform on [-{b:.3g}, {b:.3g}]: |xi| <= {b:.3g}"
        + (f" < {bound:g}, filling {b / bound:.0%} of Fig. 2.2's axis" if b < bound else ""),
    )
    return gauss, clipped, uniform


def _layer_fraction(T: float, variance: float) -> float:
    """P(|s| >= eps) for the SMC's stationary s = 2 x1 + x2 (Gaussian approximation of its
    stationary law; the samples' distribution enters through the fourth moments only)."""
    steps, F, _ = _period_maps("smc", T)
    P = np.eye(4)
    Nsum = np.zeros((4, 4))
    for L, N in steps:
        P, Nsum = F @ L @ P, F @ (L @ Nsum @ L.T + N) @ F.T
    S = variance * scipy.linalg.solve_discrete_lyapunov(P, Nsum)
    c = np.array([*ch2.SMC_C, 0.0, 0.0])
    std_s = math.sqrt(float(c @ S @ c))
    return math.erfc(ch2.EPSILON / (std_s * math.sqrt(2.0)))


@functools.cache
def identify() -> NoiseFit:
    """The best-fitting held noise (module docstring)."""
    rows = scan()
    best = min(rows, key=lambda r: r.chi2)
    variance = best.intensity / best.hold_time
    return NoiseFit(
        best=best,
        rows=rows,
        distributions=_distribution_fits(best.hold_time, variance),
        layer_fraction=_layer_fraction(best.hold_time, variance),
    )


# ---------------------------------------------------------------- predictions
@functools.cache
def simulable_fit() -> ScanRow:
    """The best fit among hold times that are whole multiples of the 1 ms control period
    (what :func:`osmc.simulate.simulate` can run: a noise sample may not change inside a
    control period)."""
    rows = [
        r
        for r in scan()
        if abs(r.hold_time / ch2.CONTROL_DT - round(r.hold_time / ch2.CONTROL_DT)) < 1e-9
    ]
    return min(rows, key=lambda r: r.chi2)


def fitted_models() -> dict[str, ch2.NoiseModel]:
    """The noise models of :func:`simulable_fit`, one per distribution that keeps
    |xi| < 15 (the unclipped Gaussian does not)."""
    row = simulable_fit()
    variance = row.intensity / row.hold_time
    out = {}
    for d in _distribution_fits(row.hold_time, variance):
        if not d.bound_holds:
            continue
        if d.distribution == "clipped gaussian":
            out[d.distribution] = ch2.NoiseModel("gaussian", row.hold_time, d.value)
        elif d.distribution == "uniform":
            out[d.distribution] = ch2.NoiseModel("uniform", row.hold_time, math.sqrt(variance))
    return out


def _slug(distribution: str) -> str:
    return distribution.replace(" ", "_")


# ---------------------------------------------------------------------------- the catalogue
@dataclass(frozen=True)
class Runs:
    """What the fit row is computed from: the identification and the best fit the 1 ms
    simulation can run."""

    fit: NoiseFit
    simulable: ScanRow


@functools.cache
def runs() -> Runs:
    return Runs(fit=identify(), simulable=simulable_fit())


# -- how ours is computed
def _fitted_means(runs: Runs) -> list[float]:
    return [runs.fit.best.mean_optimal, runs.fit.best.mean_smc]


# -- how it is judged
def _fits_both(printed: list[str], ours: list[float], runs: Runs) -> Verdict:
    """Both printed means within one standard error, with a distribution that keeps
    |xi| < 15."""
    fit, b, s = runs.fit, runs.fit.best, runs.simulable
    within = [r.hold_time for r in fit.rows if max(abs(r.z_optimal), abs(r.z_smc)) <= 1.0]
    feasible = [d for d in fit.distributions if d.bound_holds]
    ok = max(abs(b.z_optimal), abs(b.z_smc)) <= 1.0 and bool(feasible)
    dists = "; ".join(
        f"{d.distribution} ({d.parameter} {d.value:.4g}): {d.why}" for d in fit.distributions
    )
    return ("match" if ok else "not-reproducible"), (
        f"expected mean I2 of the optimal control and the SMC under the best-fitting held "
        f"noise of the family (hold times {FAMILY_HOLD_TIMES[0] * 1e3:g}-"
        f"{FAMILY_HOLD_TIMES[-1] * 1e3:g} ms, W by least squares on both printed means): "
        f"hold time {b.hold_time * 1e3:.3g} ms, W = {b.intensity:.4g} (sample std "
        f"{math.sqrt(fit.variance):.3g}), {b.z_optimal:+.2f} and {b.z_smc:+.2f} standard "
        f"errors from the printed means (criterion: both within 1); hold times within 1 "
        f"standard error of both: {min(within) * 1e3:.3g}-{max(within) * 1e3:.3g} ms "
        f"(the ratio I2_smc / I2_opt, {b.ratio:.4f} at the fit, printed "
        f"{float(printed[1]) / float(printed[0]):.4f}, "
        f"falls from {fit.rows[0].ratio:.4f} at {fit.rows[0].hold_time * 1e3:g} ms to "
        f"{fit.rows[-1].ratio:.4f} at {fit.rows[-1].hold_time * 1e3:g} ms); |s| >= eps "
        f"with probability {fit.layer_fraction:.1e} (the SMC's loop is linear); by "
        f"distribution: {dists}; the 1 ms simulation runs the nearest whole multiple, "
        f"{s.hold_time * 1e3:g} ms (W = {s.intensity:.4g}, {s.z_optimal:+.2f} and "
        f"{s.z_smc:+.2f} standard errors)"
    )


def _predicted_mean(fn: str, name: str, printed: str, ours: float, runs: ch2.CostRuns) -> Verdict:
    """A Table 2.2/2.3 mean under an identified noise, judged as the mean under ours is
    (:func:`osmc.published.ch2_double_integrator._judge_mean`), with the spread of the ten
    against the printed column's."""
    status, why = ch2._judge_mean(fn, name, printed, ours, runs, "this noise")
    _, columns, _, _ = ch2._TABLES[fn]
    spread = float(np.std(runs.values(fn, name), ddof=1))
    printed_spread = float(np.std([float(v) for v in columns[name]], ddof=1))
    return status, (
        f"mean of 10 under the identified noise, {runs.model.describe()} "
        f"(table2.3.noise.fit; max |xi| {runs.noise_max:.3g}); "
        f"standard error {runs.standard_error(fn, name):.2g}; spread of the ten {spread:.3g} "
        f"against the printed column's {printed_spread:.3g}: {why}"
    )


FIT_ROWS: tuple[Row, ...] = (
    Row(
        "table2.3.noise.fit",
        [ch2._TABLE_2_3_MEAN[n] for n in _LINEAR],
        "Table 2.3 means, l. 2194; the noise, l. 1965-1970 and Fig. 2.2",
        _fitted_means,
        _fits_both,
    ),
)
# The means of Tables 2.2-2.3 under each distribution's identified noise (its cost runs),
# for the distributions fitted_models can return (it runs those that keep |xi| < 15; the
# unclipped Gaussian is never one of them).
PREDICTION_ROWS: dict[str, tuple[Row, ...]] = {
    distribution: tuple(
        Row(
            f"table{table}.{name}.mean.fitted_{_slug(distribution)}",
            means[name],
            f"Table {table}, l. {first}",
            functools.partial(ch2._mean, fn, name),
            functools.partial(_predicted_mean, fn, name),
        )
        for name in ch2._PUBLISHED
        for fn, (table, _, means, (first, _)) in ch2._TABLES.items()
    )
    for distribution in ("clipped gaussian", "uniform")
}


def entries() -> list[Entry]:
    return [
        *evaluate(FIT_ROWS, runs()),
        *(
            e
            for distribution, model in fitted_models().items()
            for e in evaluate(PREDICTION_ROWS[distribution], ch2.cost_runs(model))
        ),
    ]
