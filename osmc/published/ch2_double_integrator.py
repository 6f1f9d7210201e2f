"""Chapter 2, double integrator (§2.5.3): eq. 2.54, Table 2.1, Tables 2.2-2.3, Figs 2.2-2.6.

Problem data (typed in, with their source lines in the reference text):

- plant (2.52) x1' = x2, x2' = u + xi (:class:`~osmc.systems.double_integrator.DoubleIntegrator`);
- weights (2.53) Q = diag(100, 100), R = 1 (l. 1924-1930); epsilon = 0.1 (l. 1932);
- OSMC surface c1 = 0, c2 = 1 (Table 2.1, l. 1903-1906; c_n = 1 "such that CB = 1",
  l. 1735) and M = 18.6 (Table 2.1) as the design inputs of the gains k1..k3;
- conventional SMC (2.55) u = -2 x2 - 15 sigma_eps(2 x1 + x2) (l. 1948): C = [2, 1],
  M = 15, the same epsilon = 0.1 (the text names no other);
- x(0) = (3, 0) (l. 1975); 20 s (the upper limit of I1 (2.56) and the time axes of
  Figs 2.2-2.6); I1 = (1/2) ∫_0^20 (100 x1^2 + 100 x2^2 + u^2) dt (2.56, l. 2111) and
  I2 = (1/2) ∫_10^20 (100 x1^2 + 100 x2^2) dt (2.57, l. 2120). Both carry the factor 1/2 in
  the text (the extracted lines show the "1" above and "2" below the integral sign);
  :func:`osmc.metrics.quadratic_cost` has none, so it is multiplied by 1/2 here. The
  printed I1 (~480) confirms it: the noise-free optimum from x(0) = (3, 0) is
  (1/2) x0'P x0 = 492.95 with the 1/2 and 985.9 without.

Decisions where the text is silent (each tested in tests/osmc/test_double_integrator.py):

- control_dt = 1 ms with the exact zero-order-hold method; the OSMC's phi is advanced by
  :class:`~osmc.controllers.sliding_mode.SlidingModeControl` (forward Euler per period).
- The noise (l. 1965-1970: "band-limited white noise ... maximum magnitude less than 15",
  ten realisations): :class:`~osmc.disturbances.BandLimitedNoise` with sample time
  0.01 s and intensity (two-sided PSD) 0.1, i.e. std sqrt(0.1 / 0.01) = 3.16, clipped at
  15; seeds 0..9 are realisations 1..10. Why: I2 of the optimal control is noise-dominated
  (the transient from x1(0) = 3 has decayed by e^-10 at t = 10 s: its share of I2 is
  1e-6), and in the white-noise limit E[I2] = 25.10 W for u = -10 x1 - 10.9545 x2 (1.650 W
  for the SMC), so the printed 2.577 (0.1612) fixes W ≈ 0.103 (0.098) once the 1/2 is
  settled by I1 (without it, W ≈ 0.05). We take W = 0.1, the default noise power of
  Simulink's Band-Limited White Noise block, which this noise models. With W = 0.1 a
  sample time of 0.01 s keeps every realisation inside |xi| < 15 (max 12.8 over seeds
  0..9) and fills Fig. 2.2's ±15 axis, as the text says; 0.005 s would already exceed 15
  (std 4.5 over 4000 samples). The clipping is then inactive and only guarantees the
  stated bound. The price: the SMC's loop (bandwidth 150 rad/s) sees the held noise's
  spectral roll-off, so its I2 is 0.111, not the white-noise 0.165; a noise white up to
  150 rad/s with W = 0.1 would need a sample time of ~2 ms and break |xi| < 15. No
  choice reproduces both I2 columns and the bound at once.
- Tables 2.2-2.3 are computed for the three controllers and the corrected OSMC variant
  (``osmc_on_surface``, :func:`osmc.design.osmc_lqr.on_surface_rate_gains`) on the same
  realisations, each with :func:`osmc.simulate.simulate` (exact ZOH at 1 ms).

Every gain is computed here from the problem data; the printed values appear only as the
``printed`` side of the entries.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from osmc.controllers.base import Controller
from osmc.controllers.sliding_mode import LinearForm, LinearSurfaceRate, SlidingModeControl
from osmc.controllers.state_feedback import LinearStateFeedback
from osmc.design.lqr import LqrDesign, lqr
from osmc.design.osmc_lqr import (
    OsmcLqrDesign,
    ParameterSearchResult,
    expected_state_cost,
    on_surface_rate_gains,
    optimal_parameter_search,
    osmc_lqr,
    osmc_lqr_finite,
    stationary_cost_rate,
)
from osmc.disturbances import BandLimitedNoise
from osmc.metrics import peak_abs, quadratic_cost, settling_time
from osmc.published import Entry, judge_figure, judge_printed
from osmc.rollout import Rollout
from osmc.simulate import simulate
from osmc.systems.double_integrator import DoubleIntegrator

__all__ = [
    "CONTROLLERS",
    "CostStudy",
    "DoubleIntegratorDesigns",
    "controllers",
    "cost_study",
    "designs",
    "entries",
    "noise",
]

# Eq. 2.53: Q = diag(100, 100), R = 1 (l. 1924-1930).
Q_2_53 = np.diag([100.0, 100.0])
R_2_53 = np.array([[1.0]])
EPSILON = 0.1  # boundary layer, "We pick up eps = 0.1" (l. 1932)
OSMC_C = (0.0, 1.0)  # c1, c2 of Table 2.1 (l. 1904); c_n = 1 so that CB = 1 (l. 1735)
OSMC_M = 18.6  # M of Table 2.1 (l. 1905), used as the design input of k1..k3
SMC_C = (2.0, 1.0)  # eq. 2.55 (l. 1948): s = 2 x1 + x2
SMC_M = 15.0  # eq. 2.55: the switching gain 15
X0 = (3.0, 0.0)  # x1(0) = 3, x2(0) = 0 (l. 1975)
DURATION = 20.0  # s, upper limit of I1 (2.56); Figs 2.2-2.6 span 0-20 s
I2_START = 10.0  # s, lower limit of I2 (2.57)
NOISE_BOUND = 15.0  # |xi| < 15 (l. 1965)
CONTROL_DT = 1e-3  # s, our choice (the text's laws are continuous-time)
NOISE_SAMPLE_TIME = 0.01  # s, our choice (module docstring)
NOISE_INTENSITY = 0.1  # two-sided PSD W, our choice (module docstring)
NOISE_STD = math.sqrt(NOISE_INTENSITY / NOISE_SAMPLE_TIME)
SEEDS = tuple(range(10))  # realisations 1..10 of Tables 2.2-2.3
SEARCH_M_BOUNDS = (15.0, 1000.0)  # M > rho |CB| = 15 (2.18); the upper end is arbitrary

# The three controllers of §2.5.3 and the corrected OSMC variant (on_surface_rate_gains).
CONTROLLERS = ("optimal", "smc", "osmc", "osmc_on_surface")
_PUBLISHED = ("optimal", "smc", "osmc")
_COLUMN = {"optimal": "Optimal control", "smc": "Sliding mode control", "osmc": "Optimal SMC"}

# Printed values (strings keep their printed digits).
_TABLE_2_2 = {  # I1, Table 2.2 (l. 2136-2147)
    "optimal": "482.4 479.7 478.6 478.4 480.1 481.1 481.3 481.1 479.0 478.8".split(),
    "smc": "562.5 560.4 558.0 557.0 560.1 561.5 561.0 560.7 558.4 556.2".split(),
    "osmc": "485.9 485.1 485.5 485.2 485.7 486.2 485.3 485.8 484.4 485.3".split(),
}
_TABLE_2_2_MEAN = {"optimal": "480.1", "smc": "559.6", "osmc": "485.4"}
_TABLE_2_3 = {  # I2, Table 2.3 (l. 2183-2194)
    "optimal": "2.074 2.312 2.909 2.272 2.189 2.683 2.924 2.356 3.000 3.046".split(),
    "smc": "0.1650 0.1538 0.1665 0.1652 0.1621 0.1592 0.1589 0.1627 0.1470 0.1717".split(),
    "osmc": "0.1584 0.1470 0.1582 0.1588 0.1558 0.1514 0.1509 0.1561 0.1381 0.1640".split(),
}
_TABLE_2_3_MEAN = {"optimal": "2.577", "smc": "0.1612", "osmc": "0.1539"}


# ------------------------------------------------------------------------ designs
@dataclass(frozen=True)
class DoubleIntegratorDesigns:
    """The designs of §2.5.3, all computed from the problem data above.

    Attributes:
        optimal: LQR of (2.53), u = -K x (eq. 2.54).
        osmc: the OSMC of Table 2.1 (C = [0, 1], M = 18.6, eps = 0.1).
        osmc_on_surface_k: the corrected variant's phi-rate gains (on_surface_rate_gains).
        search: the iterative search of §2.5.2 as the text states it (criterion 2.51).
        search_with_control: the same with R u^2 added to the criterion.
        finite_horizon_cost: the minimum of the noise-free I1 over [0, 20] s of *any*
            control (finite-time LQR from x(0), terminal weight 0: §2.6).
    """

    optimal: LqrDesign
    osmc: OsmcLqrDesign
    osmc_on_surface_k: np.ndarray
    search: ParameterSearchResult
    search_with_control: ParameterSearchResult
    finite_horizon_cost: float


@functools.cache
def designs() -> DoubleIntegratorDesigns:
    A, B, _ = DoubleIntegrator().matrices()
    optimal = lqr(A, B, Q_2_53, R_2_53)
    osmc = osmc_lqr(
        A, B, OSMC_C, M=OSMC_M, epsilon=EPSILON, Q=Q_2_53, R=1.0, disturbance_bound=NOISE_BOUND
    )
    search_args = dict(epsilon=EPSILON, Q=Q_2_53, R=1.0, M0=OSMC_M, M_bounds=SEARCH_M_BOUNDS)
    search = optimal_parameter_search(A, B, OSMC_C, **search_args)
    search_u = optimal_parameter_search(A, B, OSMC_C, include_control=True, **search_args)
    finite = osmc_lqr_finite(A, B, OSMC_C, M=OSMC_M, epsilon=EPSILON, Q=Q_2_53, tf=DURATION)
    return DoubleIntegratorDesigns(
        optimal=optimal,
        osmc=osmc,
        osmc_on_surface_k=on_surface_rate_gains(osmc),
        search=search,
        search_with_control=search_u,
        finite_horizon_cost=finite.cost(X0),
    )


def controllers() -> dict[str, Controller]:
    """Fresh controllers (they hold state), keyed by :data:`CONTROLLERS`."""
    d = designs()
    A, _, _ = DoubleIntegrator().matrices()
    osmc = d.osmc

    def sliding(C, CB, M, rate) -> SlidingModeControl:
        C = np.asarray(C, dtype=float)
        return SlidingModeControl(
            C=C, CB=CB, drift=LinearForm(C @ A), M=M, epsilon=EPSILON, surface_rate=rate
        )

    return {
        "optimal": LinearStateFeedback(d.optimal.K),
        "smc": sliding(SMC_C, _smc_cb(), SMC_M, None),
        "osmc": sliding(osmc.C, osmc.CB, osmc.M, LinearSurfaceRate(osmc.k)),
        "osmc_on_surface": sliding(osmc.C, osmc.CB, osmc.M, LinearSurfaceRate(d.osmc_on_surface_k)),
    }


def _smc_cb() -> float:
    _, B, _ = DoubleIntegrator().matrices()
    return float(np.asarray(SMC_C) @ B[:, 0])


def noise(seed: int) -> BandLimitedNoise:
    """Realisation ``seed + 1`` of the band-limited white noise (module docstring)."""
    return BandLimitedNoise(
        sample_time=NOISE_SAMPLE_TIME, std=NOISE_STD, bound=NOISE_BOUND, seed=int(seed)
    )


# ------------------------------------------------------------------ cost study
def i1(rollout: Rollout) -> float:
    """I1 of eq. 2.56: (1/2) ∫_0^20 (100 x1^2 + 100 x2^2 + u^2) dt."""
    return 0.5 * quadratic_cost(rollout, Q_2_53, R_2_53, t_end=DURATION)


def i2(rollout: Rollout) -> float:
    """I2 of eq. 2.57: (1/2) ∫_10^20 (100 x1^2 + 100 x2^2) dt."""
    return 0.5 * quadratic_cost(rollout, Q_2_53, t_start=I2_START, t_end=DURATION)


@dataclass(frozen=True)
class CostStudy:
    """Tables 2.2-2.3 as computed: I1, I2 per controller and realisation (seeds 0..9),
    the seed-0 rollouts (Figs 2.3-2.6) and the noise-free rollouts."""

    I1: dict[str, tuple[float, ...]]
    I2: dict[str, tuple[float, ...]]
    noise_max: tuple[float, ...]
    figure: dict[str, Rollout]
    noise_free: dict[str, Rollout]

    def mean(self, table: str, name: str) -> float:
        return float(np.mean(getattr(self, table)[name]))


@functools.cache
def cost_study() -> CostStudy:
    plant = DoubleIntegrator()
    I1: dict[str, list[float]] = {name: [] for name in CONTROLLERS}
    I2: dict[str, list[float]] = {name: [] for name in CONTROLLERS}
    noise_max: list[float] = []
    figure: dict[str, Rollout] = {}
    for seed in SEEDS:
        laws = controllers()
        runs = [
            simulate(
                plant,
                laws[n],
                X0,
                duration=DURATION,
                control_dt=CONTROL_DT,
                disturbance=noise(seed),
            )
            for n in CONTROLLERS
        ]
        noise_max.append(float(np.max(np.abs(runs[0].d))))
        for name, r in zip(CONTROLLERS, runs, strict=True):
            I1[name].append(i1(r))
            I2[name].append(i2(r))
            if seed == SEEDS[0]:
                figure[name] = r
    laws = controllers()
    free = [
        simulate(plant, laws[n], X0, duration=DURATION, control_dt=CONTROL_DT) for n in CONTROLLERS
    ]
    return CostStudy(
        I1={k: tuple(v) for k, v in I1.items()},
        I2={k: tuple(v) for k, v in I2.items()},
        noise_max=tuple(noise_max),
        figure=figure,
        noise_free=dict(zip(CONTROLLERS, free, strict=True)),
    )


def white_noise_i2(name: str, intensity: float = NOISE_INTENSITY) -> float:
    """E[I2] of a controller in the white-noise limit (stationary over the 10 s window):
    10 s x (1/2) W tr(Q Sigma) of its linear closed loop inside the boundary layer."""
    d = designs()
    A, B, _ = DoubleIntegrator().matrices()
    if name == "optimal":
        A_cl, E, Qw = A - B @ d.optimal.K, B, Q_2_53
    elif name == "smc":
        C = np.asarray(SMC_C)
        A_cl = A - B @ ((C @ A + (SMC_M / EPSILON) * C)[None, :] / _smc_cb())
        E, Qw = B, Q_2_53
    else:
        k = d.osmc.k if name == "osmc" else d.osmc_on_surface_k
        return (DURATION - I2_START) * expected_state_cost(
            A, B, d.osmc.C, M=d.osmc.M, epsilon=EPSILON, k=k, Q=Q_2_53, intensity=intensity
        )
    return (DURATION - I2_START) * stationary_cost_rate(A_cl, E, Qw, intensity=intensity)


# --------------------------------------------------------------------- entries
def _eq_2_54() -> list[Entry]:
    K = designs().optimal.K[0]
    printed = ("10", "10.9545")  # u_opt = -10 x1 - 10.9545 x2 (l. 1944)
    out = []
    for i, p in enumerate(printed):
        ok = judge_printed(p, K[i])
        out.append(
            Entry(
                key=f"eq2.54.k{i + 1}",
                printed=float(p),
                ours=float(K[i]),
                status="match" if ok else "mismatch",
                reason="LQR gain of eq. 2.53 (Q = diag(100,100), R = 1), u = -Kx; "
                + ("agrees to the printed digits" if ok else "differs beyond the printed digits"),
                source="eq. 2.54, l. 1944",
            )
        )
    return out


def _table_2_1() -> list[Entry]:
    d = designs()
    osmc, search, search_u = d.osmc, d.search, d.search_with_control
    A, B, _ = DoubleIntegrator().matrices()
    src = "Table 2.1, l. 1903-1908"
    out = []
    # c1: no step of §2.5.2 produces it; at the optimal gains (2.51) does not depend on it.
    costs_c1 = []
    for c1 in (-1.0, 0.0, 1.0, 5.0):
        design_c1 = osmc_lqr(A, B, (c1, 1.0), M=OSMC_M, epsilon=EPSILON, Q=Q_2_53)
        costs_c1.append(
            expected_state_cost(A, B, (c1, 1.0), M=OSMC_M, epsilon=EPSILON, k=design_c1.k, Q=Q_2_53)
        )
    spread = max(costs_c1) - min(costs_c1)
    out.append(
        Entry(
            key="table2.1.c1",
            printed=0.0,
            ours=None,
            status="not-reproducible",
            reason=(
                "no step of §2.5.2 determines c1 (Step 2 gives the k_i, Step 3 M/eps); at the "
                "optimal gains E[I] of (2.51) is the same for c1 in {-1, 0, 1, 5} (spread "
                f"{spread:.1e} of {costs_c1[1]:.6g}), since the loop is then the LQR loop; "
                "c1 = 0 is taken as a design input"
            ),
            source=src,
        )
    )
    c2 = 1.0 / float(B[-1, 0])  # c_n = 1 / b_n makes CB = 1 (l. 1735)
    out.append(
        Entry(
            key="table2.1.c2",
            printed=1.0,
            ours=c2,
            status="match" if judge_printed("1", c2) else "mismatch",
            reason="c_n chosen so that CB = 1 (l. 1735): c2 = 1 / b2",
            source=src,
        )
    )
    out.append(
        Entry(
            key="table2.1.M",
            printed=18.6,
            ours=search.M,
            status="thesis-error",
            reason=(
                "Steps 1-4 of §2.5.2 from M0 = 18.6 with criterion (2.51) (Qhat = Q, long-T "
                f"rate): {search.message}. With the Step-2 gains held, (2.51) decreases "
                "strictly in M, so Step 3 always returns the upper end of the search interval "
                f"(here {SEARCH_M_BOUNDS[1]:g}); at the optimal gains E[I] = "
                f"{search.history[0][1]:.6g} W for every M (the OSMC loop is the LQR loop), "
                "so no stated criterion singles out 18.6 (independent of the noise intensity, "
                "which only scales E[I]). Adding R u^2 to the criterion makes every M a fixed "
                f"point ({search_u.message}). 18.6 is kept as the design input of k1..k3"
            ),
            source=src,
        )
    )
    printed_k = ("-10", "175.0455", "-186")
    k = osmc.k
    for i, p in enumerate(printed_k):
        ok_value = judge_printed(p, k[i])
        ok_magnitude = judge_printed(p.lstrip("-"), abs(k[i]))
        if ok_value:
            status, why = "match", "agrees to the printed digits"
        elif ok_magnitude:
            status = "thesis-error"
            why = (
                "magnitude agrees to the printed digits, sign opposite: the printed k1, k2 "
                "are those of phĩ = -phi (see table2.1.k.negated_phi); read in eq. 2.26's own "
                "convention the printed triple gives u = 10 x1 - 361.05 x2, an unstable loop "
                "(eigenvalue +0.0277)"
            )
        else:
            status, why = "mismatch", "differs beyond the printed digits"
        out.append(
            Entry(
                key=f"table2.1.k{i + 1}",
                printed=float(p),
                ours=float(k[i]),
                status=status,
                reason=(
                    "phi' = k1 x1 + k2 x2 + k3 phi (2.26) with s = C x + phi (2.17), k = "
                    "-Rbar^-1 (Bbar'P + Nbar') of the transformed LQR problem (Riccati residual "
                    f"{osmc.residual_norm:.1e}), M = 18.6, eps = 0.1: " + why
                ),
                source=src,
            )
        )
    neg = osmc.negated_phi_gains()
    ok = judge_printed(list(printed_k), neg)
    out.append(
        Entry(
            key="table2.1.k.negated_phi",
            printed=[float(p) for p in printed_k],
            ours=neg.tolist(),
            status="match" if ok else "mismatch",
            reason=(
                "the same law in the variable phĩ = -phi (surface s = C x - phĩ): "
                "phĩ' = -k1 x1 - k2 x2 + k3 phĩ; "
                + ("agrees to the printed digits" if ok else "differs beyond the printed digits")
            ),
            source=src,
        )
    )
    return out


def _noise_reason() -> str:
    return (
        f"our noise: held Gaussian, sample time {NOISE_SAMPLE_TIME:g} s, intensity "
        f"{NOISE_INTENSITY:g} (std {NOISE_STD:.3g}), clipped at {NOISE_BOUND:g}, seeds 0-9 "
        "(the text gives none of these)"
    )


def _tables() -> list[Entry]:
    study = cost_study()
    d = designs()
    out = []
    bound = d.finite_horizon_cost  # min noise-free I1 over [0, 20] s of any control
    free_i1 = {name: i1(study.noise_free[name]) for name in CONTROLLERS}
    free_i2 = {name: i2(study.noise_free[name]) for name in CONTROLLERS}
    same = max(
        abs(a - b) for a, b in zip(study.I1["osmc"], study.I1["optimal"], strict=True)
    ) / max(study.I1["optimal"])
    for name in _PUBLISHED:
        col = _COLUMN[name]
        for table, printed, printed_mean, fn in (
            ("2.2", _TABLE_2_2, _TABLE_2_2_MEAN, "I1"),
            ("2.3", _TABLE_2_3, _TABLE_2_3_MEAN, "I2"),
        ):
            values = getattr(study, fn)[name]
            mean = float(np.mean(values))
            sem = float(np.std(values, ddof=1) / math.sqrt(len(values)))
            src = f"Table {table}, column '{col}', l. {2136 if table == '2.2' else 2183}-"
            src += f"{2147 if table == '2.2' else 2194}"
            out.append(
                Entry(
                    key=f"table{table}.{name}",
                    printed=[float(p) for p in printed[name]],
                    ours=list(values),
                    status="not-reproducible",
                    reason=(
                        f"{fn} per realisation; the realisations cannot be recovered; "
                        + _noise_reason()
                    ),
                    source=src,
                )
            )
            status, why = _judge_mean(fn, name, mean, sem, printed_mean[name], bound, free_i1)
            if fn == "I2":
                white = white_noise_i2(name)
                implied = float(printed_mean[name]) / white_noise_i2(name, 1.0)
                why += (
                    f"; white-noise limit with W = {NOISE_INTENSITY:g}: {white:.4g} (the printed "
                    f"mean implies W = {implied:.4g}); noise-free I2 {free_i2[name]:.1e} (the "
                    "[10, 20] s window of (2.57) holds noise only)"
                )
            if name == "osmc":
                why += (
                    "; our OSMC rollouts equal the optimal control's to "
                    f"{same:.1e} (relative): inside the layer u = -K_lqr x identically"
                )
            out.append(
                Entry(
                    key=f"table{table}.{name}.mean",
                    printed=float(printed_mean[name]),
                    ours=mean,
                    status=status,
                    reason=f"mean of 10 (standard error {sem:.2g}): {why}",
                    source=src,
                )
            )
    return out


def _judge_mean(
    fn: str,
    name: str,
    mean: float,
    sem: float,
    printed: str,
    bound: float,
    free_i1: dict[str, float],
) -> tuple[str, str]:
    p = float(printed)
    if fn == "I1":
        gap = bound - max(float(v) for v in _TABLE_2_2[name])
        if name in ("optimal", "osmc"):
            return "thesis-error", (
                f"the printed value is below {bound:.2f}, the minimum of the noise-free I1 over "
                "[0, 20] s of any control (finite-time LQR, §2.6); for a linear law "
                "I1 = I1(noise-free) + (zero-mean linear term) + (nonnegative quadratic "
                f"term), so E[I1] >= {bound:.2f} under any zero-mean noise; every printed "
                f"realisation of this column lies {gap:.1f}"
                " or more below it"
                + (
                    " (our OSMC is that linear law inside the boundary layer)"
                    if name == "osmc"
                    else ""
                )
            )
        return "mismatch", (
            f"our noise-free I1 is already {free_i1[name]:.2f} > printed {p:g}; the noise "
            "adds to it (the law cancels xi, paying ~(1/2)∫xi^2)"
        )
    if name == "osmc":
        opt = float(np.mean(cost_study().I2["optimal"]))
        return "thesis-error", (
            f"ours is {mean / opt:.4f} of the optimal control's I2 (printed 5.97%), for any "
            "noise with |xi| < M = 18.6: s(0) = 0 and Theorem 2.1 keep |s| < eps, where "
            "the OSMC control is u = -K_lqr x exactly"
        )
    status = "not-reproducible"
    z = abs(mean - p) / sem
    return status, (
        f"{z:.1f} standard errors from the printed mean under our noise model; the value "
        "scales with the noise intensity and (for the SMC) its spectrum near 150 rad/s"
    )


def _claims() -> list[Entry]:
    study = cost_study()
    m1 = {n: study.mean("I1", n) for n in CONTROLLERS}
    m2 = {n: study.mean("I2", n) for n in CONTROLLERS}
    src1 = "§2.5.3 observation 1, l. 2127-2132"
    src2 = "§2.5.3 observation 2, l. 2151-2155"
    tie = abs(m1["osmc"] - m1["optimal"]) <= 1e-9 * m1["optimal"]
    out = [
        Entry(
            key="sec2.5.3.I1_optimal_best",
            printed=True,
            ours=bool(m1["optimal"] <= min(m1["smc"], m1["osmc"]) or tie),
            status="match"
            if (m1["optimal"] <= m1["smc"] and (tie or m1["optimal"] < m1["osmc"]))
            else "mismatch",
            reason=(
                f"mean I1: optimal {m1['optimal']:.2f}, SMC {m1['smc']:.2f}, OSMC "
                f"{m1['osmc']:.2f}"
                + (" (OSMC ties: it is the same loop)" if tie else "")
                + "; "
                + _noise_reason()
            ),
            source=src1,
        ),
        Entry(
            key="sec2.5.3.I1_smc_worst",
            printed=True,
            ours=bool(m1["smc"] >= max(m1["optimal"], m1["osmc"])),
            status="match" if m1["smc"] >= max(m1["optimal"], m1["osmc"]) else "mismatch",
            reason=f"mean I1 of the SMC {m1['smc']:.2f} vs {m1['optimal']:.2f} / {m1['osmc']:.2f}",
            source=src1,
        ),
    ]
    ratio_i1 = m1["osmc"] / m1["optimal"]
    printed_r1 = float(_TABLE_2_2_MEAN["osmc"]) / float(_TABLE_2_2_MEAN["optimal"])
    out.append(
        Entry(
            key="sec2.5.3.I1_osmc_over_optimal",
            printed=round(printed_r1, 4),
            ours=ratio_i1,
            status="thesis-error",
            reason=(
                "'the performance of the optimal SMC is quite close to that of the optimal "
                f"control' (printed ratio 485.4/480.1): ours {ratio_i1:.6f}; the claim holds, "
                "but the printed difference cannot: the OSMC of (2.20)/(2.26) with the Table 2.1 "
                "gains is the optimal control's loop inside the boundary layer"
            ),
            source=src1,
        )
    )
    ratio_i2 = m2["osmc"] / m2["optimal"]
    out.append(
        Entry(
            key="sec2.5.3.I2_osmc_over_optimal",
            printed=0.0597,
            ours=ratio_i2,
            status="thesis-error",
            reason=(
                "'the average I2 of the optimal SMC is only 5.97% of that of the optimal "
                f"control': ours {ratio_i2:.4f}; the OSMC of (2.20)/(2.26) with these gains is "
                "u = -K_lqr x for |s| <= eps, and |xi| < 15 < M keeps |s| < eps (Theorem 2.1)"
            ),
            source=src2,
        )
    )
    ratio_v = m2["osmc_on_surface"] / m2["optimal"]
    ratio_v1 = m1["osmc_on_surface"] / m1["optimal"]
    out.append(
        Entry(
            key="sec2.5.3.I2_osmc_over_optimal.on_surface_variant",
            printed=0.0597,
            ours=ratio_v,
            status="not-reproducible",
            reason=(
                "corrected variant (not in the text): the phi-rate law evaluated on s = 0 "
                "(on_surface_rate_gains, phi' = "
                + ", ".join(f"{v:.6g}" for v in designs().osmc_on_surface_k)
                + f" . [x; phi]), same nominal response; its I2 is {ratio_v:.4f} of the optimal "
                f"control's and its I1 {ratio_v1:.4f} of it, so 'much more robust' holds for "
                "it; the numbers depend on " + _noise_reason()
            ),
            source=src2,
        )
    )
    return out


def _figures() -> list[Entry]:
    study = cost_study()
    fig = study.figure
    out = []
    axis = "reading from the figure's axis range (the extracted text holds the axis labels only)"
    names = {"optimal": "fig2.3", "smc": "fig2.4", "osmc": "fig2.5"}
    for name, key in names.items():
        r = fig[name]
        t, x1 = r.t, r.signal("x1")
        src = f"Fig. {key[3:]}, l. {dict(optimal=2014, smc=2061, osmc=2087)[name]}"
        x1_final = float(x1[-1])
        out.append(
            _fig(
                f"{key}.x1_final",
                0.0,
                x1_final,
                0.5,
                "x1 at 20 s, ±0.5 (x1 axis -2..4, ticks 2); " + axis,
                src,
            )
        )
        x2_peak, _ = peak_abs(r, "x2")
        out.append(
            _fig(
                f"{key}.x2_peak",
                2.5,
                x2_peak,
                2.5,
                "max |x2|: the x2 axis is -5..5, so 0..5; " + axis,
                src,
            )
        )
        u_peak, t_peak = peak_abs(r, "u")
        if name == "smc":
            reading, tol, why = 10.0, 10.0, "u axis -20..20 (ticks 20): 0..20"
        else:
            reading, tol, why = 30.0, 10.0, "u axis -40..20 with the minimum below -20: 20..40"
        out.append(
            _fig(
                f"{key}.u_peak",
                reading,
                u_peak,
                tol,
                f"max |u| (at {t_peak:.3g} s): " + why + "; " + axis,
                src,
            )
        )
        if name != "optimal":
            s = r.signal("s")
            start = 0.0
            if name == "smc":
                start = float(t[int(np.argmax(np.abs(s) <= EPSILON))])
            mask = r.t_control >= start
            s_max = float(np.max(np.abs(s[mask])))
            ok = s_max <= EPSILON
            out.append(
                Entry(
                    key=f"{key}.s_bound",
                    printed=EPSILON,
                    ours=s_max,
                    status="match" if ok else "mismatch",
                    reason=(
                        f"max |s| from t = {start:.3g} s to 20 s against Theorem 2.1's "
                        "|s| < eps = 0.1 "
                        + (
                            "(the SMC's reaching time: s(0) = 6)"
                            if name == "smc"
                            else "(s(0) = 0: no reaching phase)"
                        )
                    ),
                    source="Theorem 2.1, l. 1387-1392; " + src,
                )
            )
    # Fig. 2.6: the three x1 responses, and the text's two observations about it.
    src = "Fig. 2.6, l. 2104; observations l. 2016-2028"
    for name in _PUBLISHED:
        r = fig[name]
        ts = settling_time(r.t, r.signal("x1"), band=0.1)
        out.append(
            _fig(
                f"fig2.6.{name}.x1_settling",
                3.0,
                ts,
                3.0,
                "first time after which "
                "|x1| <= 0.1 to the end: 'after 6 seconds ... x1 is around the origin', "
                "so 0..6 s",
                src,
            )
        )
    early = r_mask(fig["optimal"], 0.0, 2.0)
    diff = float(
        np.max(np.abs(fig["osmc"].signal("x1")[early] - fig["optimal"].signal("x1")[early]))
    )
    out.append(
        _fig(
            "fig2.6.osmc_minus_optimal_x1_before_2s",
            0.0,
            diff,
            0.05,
            "max |x1_osmc - x1_opt| on [0, 2] s: 'very close' (Fig. 2.6 axis ticks 0.5: ±0.05)",
            src,
        )
    )
    late = r_mask(fig["optimal"], 6.0, DURATION)
    spread = {n: float(np.std(fig[n].signal("x1")[late])) for n in _PUBLISHED}
    for name in ("smc", "osmc"):
        ratio = spread[name] / spread["optimal"]
        ok = ratio < 0.5
        out.append(
            Entry(
                key=f"fig2.6.{name}_over_optimal_x1_spread_after_6s",
                printed=True,
                ours=bool(ok),
                status="match" if ok else "thesis-error",
                reason=(
                    "'after 6 seconds the variation of the response of the optimal control is "
                    f"much larger than those of the other two': std of x1 on [6, 20] s, {name} "
                    f"{spread[name]:.3g} vs optimal {spread['optimal']:.3g} (ratio {ratio:.3g}; "
                    "'much larger' read as ratio < 0.5)"
                    + ("; the OSMC loop is the LQR loop inside the layer" if not ok else "")
                ),
                source=src,
            )
        )
    # Fig. 2.2: the noise realisation stays below 15.
    nmax = max(study.noise_max)
    out.append(
        Entry(
            key="fig2.2.noise_max",
            printed=NOISE_BOUND,
            ours=nmax,
            status="match" if nmax < NOISE_BOUND else "mismatch",
            reason="max |xi| over the ten realisations against 'less than 15' (l. 1965); "
            + _noise_reason(),
            source="Fig. 2.2, l. 1963-1967",
        )
    )
    return out


def r_mask(r: Rollout, t_start: float, t_end: float) -> np.ndarray:
    """Boolean mask of the state samples with t_start <= t <= t_end."""
    return (r.t >= t_start - 1e-12) & (r.t <= t_end + 1e-12)


def _fig(key: str, reading: float, ours: float, tol: float, why: str, src: str) -> Entry:
    ok = judge_figure(reading, ours, abs_tol=tol)
    return Entry(
        key=key,
        printed=reading,
        ours=float(ours),
        status="figure-only" if ok else "mismatch",
        reason=f"{why}; tolerance ±{tol:g}" + ("" if ok else ": outside the reading"),
        source=src,
    )


def entries() -> list[Entry]:
    return _eq_2_54() + _table_2_1() + _tables() + _claims() + _figures()
