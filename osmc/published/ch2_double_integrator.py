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
  The text's laws are continuous-time: every figure row is also computed with the laws
  evaluated without a hold (:mod:`osmc.continuous`; the ``.reading.continuous`` rows), and
  ``sec2.5.3.control_period`` gives the hold's largest trajectory difference and its order.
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
  spectral roll-off, so its I2 is 0.111, not the white-noise 0.165. The identification
  (:mod:`osmc.published.ch2_noise`) finds the held noise that reproduces both printed mean
  I2s: a hold time of 2.5 ms (1.5-3.5 ms within one standard error) and W = 0.103; an
  unclipped Gaussian of that variance breaks |xi| < 15, a Gaussian clipped at 15 or a
  uniform one on [-11.1, 11.1] keeps it. Its Table 2.2/2.3 rows stand beside these
  (``..._fitted_<distribution>``); the rows here keep the 0.01 s noise above.
- Tables 2.2-2.3 are computed for the three controllers and the corrected OSMC variant
  (``osmc_on_surface``, :func:`osmc.design.osmc_lqr.on_surface_rate_gains`) on the same
  realisations, each with :func:`osmc.simulate.simulate` (exact ZOH at 1 ms).

Every gain is computed here from the problem data; the printed values appear only as the
``printed`` side of the entries.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from osmc.continuous import simulate_continuous, trajectory_difference
from osmc.controllers.base import Controller
from osmc.controllers.sliding_mode import LinearForm, LinearSurfaceRate, SlidingModeControl
from osmc.controllers.state_feedback import LinearStateFeedback
from osmc.design.checks import hurwitz_tolerance
from osmc.design.lqr import LqrDesign, lqr
from osmc.design.osmc_lqr import (
    OsmcLqrDesign,
    ParameterSearchResult,
    closed_loop_matrix,
    expected_state_cost,
    on_surface_rate_gains,
    optimal_parameter_search,
    osmc_lqr,
    osmc_lqr_finite,
    stationary_cost_rate,
)
from osmc.disturbances import BandLimitedNoise
from osmc.metrics import peak_abs, quadratic_cost, settling_time
from osmc.parameters import Parameter, defaults, state_parameters
from osmc.published import (
    Entry,
    Row,
    Verdict,
    control_period_entry,
    error_class,
    evaluate,
    judge_interval,
    judge_printed,
    printed_tolerance,
    reading_entries,
)
from osmc.rollout import Rollout
from osmc.simulate import simulate
from osmc.systems.double_integrator import DoubleIntegrator

__all__ = [
    "CONTROLLERS",
    "FIGURES",
    "FIGURE_AXES",
    "CostStudy",
    "DoubleIntegratorDesigns",
    "controller_factory",
    "controllers",
    "cost_study",
    "costs",
    "designs",
    "entries",
    "noise",
    "parameters",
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
# The figure each controller's run plots (Figs 2.3-2.5; the corrected variant beside the
# OSMC's).
FIGURES = {
    "optimal": ("fig2.3",),
    "smc": ("fig2.4",),
    "osmc": ("fig2.5",),
    "osmc_on_surface": ("fig2.5",),
}
# The printed y axes (figure id -> signal -> (lo, hi)): each axis's outermost tick labels,
# the only part of the figures the reference text keeps (labels lost in the extraction
# noted). x1 and x2 of Figs 2.3-2.5 (l. 1988-2000, 2041-2051, 2064-2075): labels -2, 0, 2,
# 4 (one of 0, 2 lost in each) and -5, 0, 5 (the 0 lost in Fig. 2.4).
_X_AXES = {"x1": (-2.0, 4.0), "x2": (-5.0, 5.0)}
FIGURE_AXES: dict[str, dict[str, tuple[float, float]]] = {
    "fig2.2": {"xi": (-15.0, 15.0)},  # l. 1951-1959: labels 15, 10, -5, -10, -15
    "fig2.3": {**_X_AXES, "u": (-40.0, 20.0)},  # l. 2003-2010: u labels 20, 0, -20, -40
    "fig2.4": {**_X_AXES, "u": (-20.0, 20.0)},  # l. 2054-2057: u labels 20, -20 (0 lost)
    "fig2.5": {**_X_AXES, "u": (-40.0, 20.0)},  # l. 2078-2083: u labels 20, -20, -40
    "fig2.6": {"x1": (-0.5, 3.0)},  # l. 2091-2100: labels 3, 2.5, 1.5, 0.5, -0.5
}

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


# ------------------------------------------------------------------- parameters
def _weights(q11: float, q22: float, r: float) -> dict[str, Parameter]:
    return {
        "Q11": Parameter(q11, "", "state weight on x1^2 of the design's cost"),
        "Q22": Parameter(q22, "", "state weight on x2^2 of the design's cost"),
        "R": Parameter(r, "", "control weight on u^2 of the design's cost"),
    }


def parameters(name: str) -> dict[str, Parameter]:
    """The parameters of controller ``name`` (one of :data:`CONTROLLERS`): the initial
    state, the duration, the control period and the law's design inputs, each defaulting to
    the problem data above."""
    out = {
        **state_parameters(DoubleIntegrator.state_names, X0),
        "duration": Parameter(DURATION, "s", "simulated time"),
        "control_dt": Parameter(CONTROL_DT, "s", "control period (u held over it)"),
    }
    q = np.diag(Q_2_53)
    weights = _weights(float(q[0]), float(q[1]), float(R_2_53[0, 0]))
    if name == "optimal":
        return {**out, **weights}
    if name == "smc":
        return {
            **out,
            "M": Parameter(SMC_M, "", "switching gain of eq. 2.55"),
            "epsilon": Parameter(EPSILON, "", "boundary layer of sigma_eps"),
            "c1": Parameter(SMC_C[0], "1/s", "surface s = c1 x1 + x2"),
        }
    return {
        **out,
        "M": Parameter(OSMC_M, "", "switching gain (Table 2.1), a design input of k1..k3"),
        "epsilon": Parameter(EPSILON, "", "boundary layer"),
        **weights,
    }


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


def _lqr_design(A: np.ndarray, B: np.ndarray, params: Mapping[str, float]) -> LqrDesign:
    """The LQR of eq. 2.54 with the weights of ``params``."""
    Q = np.diag([params["Q11"], params["Q22"]])
    return lqr(A, B, Q, np.array([[params["R"]]]))


def _osmc_design(A: np.ndarray, B: np.ndarray, params: Mapping[str, float]) -> OsmcLqrDesign:
    """The OSMC of Table 2.1 with the M, epsilon and weights of ``params``."""
    return osmc_lqr(
        A,
        B,
        OSMC_C,
        M=params["M"],
        epsilon=params["epsilon"],
        Q=np.diag([params["Q11"], params["Q22"]]),
        R=params["R"],
        disturbance_bound=NOISE_BOUND,
    )


def controller_factory(
    name: str, plant: DoubleIntegrator, params: Mapping[str, float]
) -> Callable[[], Controller]:
    """A factory of fresh controllers ``name`` (one of :data:`CONTROLLERS`) designed on
    ``plant`` with the parameter values ``params`` (every name of :func:`parameters`)."""
    A, B, _ = plant.matrices()
    if name == "optimal":
        K = _lqr_design(A, B, params).K
        return lambda: LinearStateFeedback(K)

    def sliding(C, CB, M, epsilon, rate) -> Controller:
        C = np.asarray(C, dtype=float)
        return SlidingModeControl(
            C=C, CB=CB, drift=LinearForm(C @ A), M=M, epsilon=epsilon, surface_rate=rate
        )

    eps = params["epsilon"]
    if name == "smc":
        C = np.array([params["c1"], SMC_C[1]])
        CB = float(C @ B[:, 0])
        return lambda: sliding(C, CB, params["M"], eps, None)
    d = _osmc_design(A, B, params)
    k = d.k if name == "osmc" else on_surface_rate_gains(d)
    return lambda: sliding(d.C, d.CB, d.M, eps, LinearSurfaceRate(k))


@functools.cache
def designs() -> DoubleIntegratorDesigns:
    A, B, _ = DoubleIntegrator().matrices()
    optimal = _lqr_design(A, B, defaults(parameters("optimal")))
    osmc = _osmc_design(A, B, defaults(parameters("osmc")))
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
    """Fresh controllers (they hold state), keyed by :data:`CONTROLLERS`, at the defaults."""
    plant = DoubleIntegrator()
    return {n: controller_factory(n, plant, defaults(parameters(n)))() for n in CONTROLLERS}


def _smc_cb() -> float:
    _, B, _ = DoubleIntegrator().matrices()
    return float(np.asarray(SMC_C) @ B[:, 0])


@dataclass(frozen=True)
class NoiseModel:
    """A held noise: ``distribution`` (``gaussian``, clipped at ``bound``, or ``uniform``),
    hold time (s) and sample standard deviation before clipping."""

    distribution: str
    sample_time: float
    std: float
    bound: float = NOISE_BOUND

    def realisation(self, seed: int) -> BandLimitedNoise:
        return BandLimitedNoise(
            sample_time=self.sample_time,
            std=self.std,
            bound=self.bound,
            seed=int(seed),
            distribution=self.distribution,
        )

    def describe(self) -> str:
        clip = f", clipped at {self.bound:g}" if math.isfinite(self.bound) else ""
        return (
            f"{self.distribution} samples held {self.sample_time * 1e3:g} ms, std "
            f"{self.std:.4g}{clip} (W = {self.std**2 * self.sample_time:.4g})"
        )


NOISE = NoiseModel("gaussian", NOISE_SAMPLE_TIME, NOISE_STD)
"""The noise of our Tables 2.2-2.3 rows (module docstring; osmc.published.ch2_noise
identifies the one that reproduces both printed mean I2s)."""


def noise(seed: int) -> BandLimitedNoise:
    """Realisation ``seed + 1`` of the band-limited white noise (module docstring)."""
    return NOISE.realisation(seed)


# ------------------------------------------------------------------ cost study
def i1(rollout: Rollout, t_end: float = DURATION) -> float:
    """I1 of eq. 2.56: (1/2) ∫_0^20 (100 x1^2 + 100 x2^2 + u^2) dt (to ``t_end``)."""
    return 0.5 * quadratic_cost(rollout, Q_2_53, R_2_53, t_end=t_end)


def i2(rollout: Rollout, t_end: float = DURATION) -> float:
    """I2 of eq. 2.57: (1/2) ∫_10^20 (100 x1^2 + 100 x2^2) dt (to ``t_end``)."""
    return 0.5 * quadratic_cost(rollout, Q_2_53, t_start=I2_START, t_end=t_end)


def costs(rollout: Rollout) -> dict[str, float]:
    """I1 and I2 as far as the run goes (I2 once it passes 10 s): the observables of the
    §2.5.3 scenarios, whatever their duration."""
    end = min(DURATION, float(rollout.t[-1]))
    out = {"I1": i1(rollout, end)}
    if end > I2_START:
        out["I2"] = i2(rollout, end)
    return out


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
def cost_study(model: NoiseModel = NOISE) -> CostStudy:
    """Tables 2.2-2.3 under ``model`` (default: :data:`NOISE`), seeds 0..9."""
    plant = DoubleIntegrator()
    I1: dict[str, list[float]] = {}
    I2: dict[str, list[float]] = {}
    figure: dict[str, Rollout] = {}
    # Each controller over the ten realisations (compiled runs: about a millisecond each).
    for name, law in controllers().items():
        runs = [
            simulate(
                plant,
                law,
                X0,
                duration=DURATION,
                control_dt=CONTROL_DT,
                disturbance=model.realisation(seed),
            )
            for seed in SEEDS
        ]
        I1[name] = [i1(r) for r in runs]
        I2[name] = [i2(r) for r in runs]
        figure[name] = runs[0]
    noise_max = [float(np.max(np.abs(r.d))) for r in runs]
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


def _relative_gap(a, b) -> float:
    """max |a_i - b_i| / max |b_i|: how far two columns of a table are from equal."""
    return max(abs(x - y) for x, y in zip(a, b, strict=True)) / max(abs(y) for y in b)


def _noise_reason() -> str:
    return (
        f"our noise: held Gaussian, sample time {NOISE_SAMPLE_TIME:g} s, intensity "
        f"{NOISE_INTENSITY:g} (std {NOISE_STD:.3g}), clipped at {NOISE_BOUND:g}, seeds 0-9 "
        "(the text gives none of these)"
    )


# ---------------------------------------------------------------------------- the catalogue
# ------------------------------------------------------- eq. 2.54 and Table 2.1: the designs
_TABLE_2_1_SOURCE = "Table 2.1, l. 1903-1908"
_EQ_2_54_K = ("10", "10.9545")  # u_opt = -10 x1 - 10.9545 x2 (l. 1944)
_TABLE_2_1_K = ("-10", "175.0455", "-186")  # k1, k2, k3
# E[I] of (2.51) at the optimal gains is evaluated for these c1 (no step of §2.5.2 gives
# c1) and these M (a grid spanning the search interval).
_C1_GRID = (-1.0, 0.0, 1.0, 5.0)
_FLAT_M = (SEARCH_M_BOUNDS[0] + 0.5, OSMC_M, 100.0, SEARCH_M_BOUNDS[1])


@dataclass(frozen=True)
class DesignRuns:
    """What the eq. 2.54 and Table 2.1 rows are computed from: the designs, E[I] of (2.51)
    at the optimal gains designed with each c1 of _C1_GRID and each M of _FLAT_M, and the
    loop of the printed k read in eq. 2.26's own convention."""

    designs: DoubleIntegratorDesigns
    costs_c1: tuple[float, ...]
    costs_M: tuple[float, ...]
    text_row: np.ndarray  # u = -text_row . [x; phi] with the printed k in eq. 2.26
    text_eigenvalue: float  # the largest real part of that loop's eigenvalues
    text_unstable: bool  # beyond rounding: Re lambda > n eps ||A||_F (hurwitz_tolerance)

    @property
    def spread_M(self) -> float:
        """The relative spread of E[I] over _FLAT_M."""
        return (max(self.costs_M) - min(self.costs_M)) / min(self.costs_M)

    @property
    def flat(self) -> bool:
        """E[I] at the optimal gains does not depend on M: the OSMC loop is the LQR loop."""
        return self.spread_M < 1e-6


def _cost_at_optimal_gains(A: np.ndarray, B: np.ndarray, C, M: float) -> float:
    """E[I] of (2.51) at the gains k of the OSMC design with surface C and gain M."""
    k = osmc_lqr(A, B, C, M=M, epsilon=EPSILON, Q=Q_2_53).k
    return expected_state_cost(A, B, C, M=M, epsilon=EPSILON, k=k, Q=Q_2_53)


@functools.cache
def design_runs() -> DesignRuns:
    A, B, _ = DoubleIntegrator().matrices()
    d = designs()
    k_text = [float(p) for p in _TABLE_2_1_K]
    A_text, _ = closed_loop_matrix(A, B, OSMC_C, M=OSMC_M, epsilon=EPSILON, k=k_text)
    text_eigenvalue = float(np.max(np.linalg.eigvals(A_text).real))
    return DesignRuns(
        designs=d,
        costs_c1=tuple(_cost_at_optimal_gains(A, B, (c1, 1.0), OSMC_M) for c1 in _C1_GRID),
        costs_M=tuple(_cost_at_optimal_gains(A, B, OSMC_C, m) for m in _FLAT_M),
        text_row=(d.osmc.system.C_hat[0] + np.asarray(k_text)) / d.osmc.CB,
        text_eigenvalue=text_eigenvalue,
        text_unstable=text_eigenvalue > hurwitz_tolerance(A_text),
    )


# -- how ours is computed
def _lqr_gain(i: int, runs: DesignRuns) -> float:
    return float(runs.designs.optimal.K[0][i])


def _no_c1(runs: DesignRuns) -> None:
    """No step of §2.5.2 produces c1."""
    return None


def _c2(runs: DesignRuns) -> float:
    _, B, _ = DoubleIntegrator().matrices()
    return 1.0 / float(B[-1, 0])  # c_n = 1 / b_n makes CB = 1 (l. 1735)


def _searched_M(runs: DesignRuns) -> float:
    return runs.designs.search.M


def _osmc_gain(i: int, runs: DesignRuns) -> float:
    return float(runs.designs.osmc.k[i])


def _negated_phi_gains(runs: DesignRuns) -> list[float]:
    return runs.designs.osmc.negated_phi_gains().tolist()


# -- how it is judged
def _agrees_to_digits(what: str, printed, ours, runs) -> Verdict:
    ok = judge_printed(printed, ours)
    return ("match" if ok else "mismatch"), what + (
        "agrees to the printed digits" if ok else "differs beyond the printed digits"
    )


def _c1_not_determined(printed: float, ours: None, runs: DesignRuns) -> Verdict:
    """At the optimal gains (2.51) does not depend on c1."""
    spread = max(runs.costs_c1) - min(runs.costs_c1)
    grid = ", ".join(f"{c:g}" for c in _C1_GRID)
    return "not-reproducible", (
        "no step of §2.5.2 determines c1 (Step 2 gives the k_i, Step 3 M/eps); at the "
        f"optimal gains E[I] of (2.51) is the same for c1 in {{{grid}}} (spread "
        f"{spread:.1e} of {runs.costs_c1[1]:.6g}), since the loop is then the LQR loop; "
        "c1 = 0 is taken as a design input"
    )


def _cb_is_one(printed: str, ours: float, runs: DesignRuns) -> Verdict:
    return ("match" if judge_printed(printed, ours) else "mismatch"), (
        "c_n chosen so that CB = 1 (l. 1735): c2 = 1 / b2"
    )


def _search_returns_M(printed: str, ours: float, runs: DesignRuns) -> Verdict:
    search, search_u = runs.designs.search, runs.designs.search_with_control
    if judge_printed(printed, ours):
        status = "match"
    elif search.at_bound and runs.flat:
        status = error_class(printed, ours)  # no stated criterion singles out an M
    else:
        status = "mismatch"
    return status, (
        f"Steps 1-4 of §2.5.2 from M0 = {OSMC_M:g} with criterion (2.51) (Qhat = Q, long-T "
        f"rate): {search.message}. With the Step-2 gains held, (2.51) falls from "
        f"{search.history[0][1]:.6g} at M = {search.history[0][0]:g} to "
        f"{search.history[1][1]:.3g} at M = {search.history[1][0]:g}, so Step 3 returns "
        + ("the upper end" if search.at_bound else "an interior point")
        + f" of the search interval ({SEARCH_M_BOUNDS[0]:g}, {SEARCH_M_BOUNDS[1]:g}); "
        "at the optimal gains E[I] of (2.51) is "
        + ", ".join(f"{c:.6g}" for c in runs.costs_M)
        + " W for M = "
        + ", ".join(f"{m:g}" for m in _FLAT_M)
        + f" (relative spread {runs.spread_M:.1e}: the OSMC loop is the LQR loop), "
        f"so no stated criterion singles out {OSMC_M:g} (independent of the noise intensity, "
        "which only scales E[I]). Adding R u^2 to the criterion makes every M a fixed "
        f"point ({search_u.message}). {OSMC_M:g} is kept as the design input of k1..k3"
        + (
            "; thesis-error (procedure cannot give it): the stated search cannot "
            f"return {OSMC_M:g}, nor any other interior M"
            if status == "thesis-error"
            else ""
        )
    )


def _linear_form(coefficients, names) -> str:
    """'a x1 - b x2' from coefficients (7 significant digits; zero terms left out)."""
    parts = [(float(c), n) for c, n in zip(coefficients, names, strict=True) if c != 0.0]
    if not parts:
        return "0"
    text = f"{parts[0][0]:.7g} {parts[0][1]}"
    for c, n in parts[1:]:
        text += f" {'-' if c < 0 else '+'} {abs(c):.7g} {n}"
    return text


def _phi_rate_gain(printed: str, ours: float, runs: DesignRuns) -> Verdict:
    """k_i of eq. 2.26. A printed k of our magnitude and the opposite sign is the gain of
    -phi: a convention, where the evidence stands that the printed triple read in eq.
    2.26's own convention destabilises the loop."""
    if judge_printed(printed, ours):
        status, why = "match", "agrees to the printed digits"
    elif judge_printed(printed.lstrip("-"), abs(ours)):
        unstable = runs.text_unstable
        status = error_class(printed, ours, conventions=[lambda v: -v]) if unstable else "mismatch"
        why = (
            (
                "convention: the printed k are for -phi (s = Cx - phi, the form of eq. "
                "2.28, whose dx_n carries -(M/eps) x_n + (M/eps) x_(n+1)); "
                if status == "convention"
                else ""
            )
            + "magnitude agrees to the printed digits, sign opposite: the printed k1, k2 "
            "are those of phĩ = -phi (see table2.1.k.negated_phi); read in eq. 2.26's own "
            f"convention the printed triple gives u = "
            f"{_linear_form(-runs.text_row, ('x1', 'x2', 'phi'))}, "
            + ("an unstable" if unstable else "a stable")
            + f" loop (largest eigenvalue real part {runs.text_eigenvalue:+.4g})"
        )
    else:
        status, why = "mismatch", "differs beyond the printed digits"
    return status, (
        "phi' = k1 x1 + k2 x2 + k3 phi (2.26) with s = C x + phi (2.17), k = "
        "-Rbar^-1 (Bbar'P + Nbar') of the transformed LQR problem (Riccati residual "
        f"{runs.designs.osmc.residual_norm:.1e}), M = {OSMC_M:g}, eps = {EPSILON:g}: " + why
    )


DESIGN_ROWS: tuple[Row, ...] = (
    *(
        Row(
            f"eq2.54.k{i + 1}",
            printed,
            "eq. 2.54, l. 1944",
            functools.partial(_lqr_gain, i),
            functools.partial(
                _agrees_to_digits, "LQR gain of eq. 2.53 (Q = diag(100,100), R = 1), u = -Kx; "
            ),
        )
        for i, printed in enumerate(_EQ_2_54_K)
    ),
    Row("table2.1.c1", 0.0, _TABLE_2_1_SOURCE, _no_c1, _c1_not_determined),
    Row("table2.1.c2", "1", _TABLE_2_1_SOURCE, _c2, _cb_is_one),
    Row("table2.1.M", "18.6", _TABLE_2_1_SOURCE, _searched_M, _search_returns_M),
    *(
        Row(
            f"table2.1.k{i + 1}",
            printed,
            _TABLE_2_1_SOURCE,
            functools.partial(_osmc_gain, i),
            _phi_rate_gain,
        )
        for i, printed in enumerate(_TABLE_2_1_K)
    ),
    Row(
        "table2.1.k.negated_phi",
        list(_TABLE_2_1_K),
        _TABLE_2_1_SOURCE,
        _negated_phi_gains,
        functools.partial(
            _agrees_to_digits,
            "the same law in the variable phĩ = -phi (surface s = C x - phĩ): "
            "phĩ' = -k1 x1 - k2 x2 + k3 phĩ; ",
        ),
    ),
)


# ---------------------------------------- Tables 2.2-2.3 and the observations about them
# Each cost's table: its number, printed columns and means, and lines.
_TABLES = {
    "I1": ("2.2", _TABLE_2_2, _TABLE_2_2_MEAN, (2136, 2147)),
    "I2": ("2.3", _TABLE_2_3, _TABLE_2_3_MEAN, (2183, 2194)),
}
_OBSERVATION_1 = "§2.5.3 observation 1, l. 2127-2132"
_OBSERVATION_2 = "§2.5.3 observation 2, l. 2151-2155"
# 'the performance of the optimal SMC is quite close to that of the optimal control': the
# ratio of the printed mean I1s.
_I1_RATIO = float(_TABLE_2_2_MEAN["osmc"]) / float(_TABLE_2_2_MEAN["optimal"])
_I2_RATIO = "0.0597"  # "only 5.97%" (l. 2153)


@dataclass(frozen=True)
class CostRuns:
    """What the rows of Tables 2.2-2.3 and of the observations about them are computed
    from: the cost study under one noise model, the designs, and each controller's
    noise-free I1 and I2."""

    model: NoiseModel
    study: CostStudy
    designs: DoubleIntegratorDesigns
    free_i1: dict[str, float]
    free_i2: dict[str, float]

    @property
    def bound(self) -> float:
        """The minimum of the noise-free I1 over [0, 20] s of any control."""
        return self.designs.finite_horizon_cost

    @property
    def noise_max(self) -> float:
        """max |xi| over the ten realisations."""
        return max(self.study.noise_max)

    @property
    def inside(self) -> bool:
        """|xi| < M: the OSMC never leaves its boundary layer."""
        return self.noise_max < OSMC_M

    def values(self, fn: str, name: str) -> tuple[float, ...]:
        return getattr(self.study, fn)[name]

    def mean(self, fn: str, name: str) -> float:
        return self.study.mean(fn, name)

    def means(self, fn: str) -> dict[str, float]:
        return {name: self.mean(fn, name) for name in CONTROLLERS}

    def standard_error(self, fn: str, name: str) -> float:
        values = self.values(fn, name)
        return float(np.std(values, ddof=1) / math.sqrt(len(values)))

    def same(self, fn: str) -> float:
        """How far the OSMC's ten values of ``fn`` are from the optimal control's."""
        return _relative_gap(self.values(fn, "osmc"), self.values(fn, "optimal"))

    @property
    def osmc_ties(self) -> bool:
        """The OSMC's mean I1 equals the optimal control's (the same loop)."""
        m1_opt = self.mean("I1", "optimal")
        return abs(self.mean("I1", "osmc") - m1_opt) <= 1e-9 * m1_opt


@functools.cache
def cost_runs(model: NoiseModel = NOISE) -> CostRuns:
    """The runs of the cost rows under ``model``; NOISE is :func:`cost_study`'s default
    call, whose cache the figure runs and the tests share."""
    study = cost_study() if model == NOISE else cost_study(model)
    return CostRuns(
        model=model,
        study=study,
        designs=designs(),
        free_i1={name: i1(study.noise_free[name]) for name in CONTROLLERS},
        free_i2={name: i2(study.noise_free[name]) for name in CONTROLLERS},
    )


def _table_source(fn: str, name: str) -> str:
    table, _, _, (first, last) = _TABLES[fn]
    return f"Table {table}, column '{_COLUMN[name]}', l. {first}-{last}"


# -- how ours is computed
def _realisations(fn: str, name: str, runs: CostRuns) -> list[float]:
    return list(runs.values(fn, name))


def _mean(fn: str, name: str, runs: CostRuns) -> float:
    return runs.mean(fn, name)


def _optimal_is_best(runs: CostRuns) -> bool:
    m1 = runs.means("I1")
    return bool(m1["optimal"] <= min(m1["smc"], m1["osmc"]) or runs.osmc_ties)


def _smc_is_worst(runs: CostRuns) -> bool:
    m1 = runs.means("I1")
    return bool(m1["smc"] >= max(m1["optimal"], m1["osmc"]))


def _over_optimal(fn: str, name: str, runs: CostRuns) -> float:
    return runs.mean(fn, name) / runs.mean(fn, "optimal")


def _noise_max(runs: CostRuns) -> float:
    return runs.noise_max


# -- how it is judged
def _unrecoverable(fn: str, printed, ours, runs: CostRuns) -> Verdict:
    return "not-reproducible", (
        f"{fn} per realisation; the realisations cannot be recovered; " + _noise_reason()
    )


def _identified_noise() -> str:
    """One clause pointing to the noise identification (osmc.published.ch2_noise). That
    module builds on this one, so its numbers stay in its own rows rather than being
    imported back here (an import cycle)."""
    return (
        "the noise identification (row table2.3.noise.fit) fits the hold time and intensity "
        "of a held noise to both printed mean I2s, its Table 2.2/2.3 rows beside these (keys "
        "ending fitted_<distribution>)"
    )


def _judge_mean(
    fn: str,
    name: str,
    printed: str,
    mean: float,
    runs: CostRuns,
    noise_label: str = "our noise model",
) -> Verdict:
    """Status and reason of a Table 2.2/2.3 mean ``mean`` of the realisations of ``runs``
    (the rows here: :func:`cost_runs` under :data:`NOISE`); ``noise_label`` is how the
    reason names their noise."""
    p = float(printed)
    z = abs(mean - p) / runs.standard_error(fn, name)
    noise_model = (
        f"{z:.1f} standard errors from the printed mean under {noise_label}; the value "
        "scales with the noise intensity and (for the SMC) its spectrum near 150 rad/s"
    )
    if fn == "I1" and name in ("optimal", "osmc"):
        bound = runs.bound
        gap = bound - max(float(v) for v in _TABLE_2_2[name])
        # Evidence: the printed mean lies below a bound that E[I1] cannot undercut.
        below = p < bound
        return ("thesis-error" if below else "not-reproducible"), (
            f"the printed value {p:g} is "
            + ("below" if below else "not below")
            + f" {bound:.2f}, the minimum of the noise-free I1 over "
            "[0, 20] s of any control (finite-time LQR, §2.6); for a linear law "
            "I1 = I1(noise-free) + (zero-mean linear term) + (nonnegative quadratic "
            f"term), so E[I1] >= {bound:.2f} under any zero-mean noise; every printed "
            f"realisation of this column lies {gap:.1f}"
            " or more below it"
            + (" (our OSMC is that linear law inside the boundary layer)" if name == "osmc" else "")
            + ("" if below else "; " + noise_model)
        )
    if fn == "I1":
        free = runs.free_i1[name]
        above = free > p
        return ("mismatch" if above else "not-reproducible"), (
            f"our noise-free I1 is {free:.2f}, "
            + (
                f"already > printed {p:g}; the noise adds to it (the law cancels xi, paying "
                "~(1/2)∫xi^2)"
                if above
                else f"not above printed {p:g}; " + noise_model
            )
        )
    if name == "osmc":
        opt = runs.mean("I2", "optimal")
        p_opt = _TABLE_2_3_MEAN["optimal"]
        same_i2 = runs.same("I2")
        # Evidence: with |xi| < M our OSMC and optimal rollouts coincide (any realisation),
        # so the printed OSMC and optimal means would have to be equal; they differ beyond
        # their printed digits.
        same_loop = same_i2 < 1e-6 and runs.inside
        printed_differ = abs(p - float(p_opt)) > printed_tolerance(printed) + printed_tolerance(
            p_opt
        )
        wrong = same_loop and printed_differ
        return ("thesis-error" if wrong else "not-reproducible"), (
            f"ours is {mean / opt:.4f} of the optimal control's I2 (our ten I2 of the two "
            f"controls differ by {same_i2:.1e} relative; printed {p:g} vs {p_opt}, i.e. "
            f"{p / float(p_opt):.2%}), as for any noise with |xi| < M = {OSMC_M:g} (ours: "
            f"max |xi| {runs.noise_max:.3g}): s(0) = 0 and Theorem 2.1 keep |s| < eps, "
            "where the OSMC control is u = -K_lqr x exactly" + ("" if wrong else "; " + noise_model)
        )
    return "not-reproducible", noise_model


def _mean_verdict(fn: str, name: str, printed: str, ours: float, runs: CostRuns) -> Verdict:
    status, why = _judge_mean(fn, name, printed, ours, runs)
    why = f"noise: {runs.model.describe()} (module docstring); " + why
    if fn == "I2" and name in ("optimal", "smc"):
        why += "; " + _identified_noise()
    if fn == "I2":
        white = white_noise_i2(name)
        implied = float(printed) / white_noise_i2(name, 1.0)
        why += (
            f"; white-noise limit with W = {NOISE_INTENSITY:g}: {white:.4g} (the printed "
            f"mean implies W = {implied:.4g}); noise-free I2 {runs.free_i2[name]:.1e} (the "
            "[10, 20] s window of (2.57) holds noise only)"
        )
    if name == "osmc":
        why += (
            "; our OSMC rollouts equal the optimal control's to "
            f"{runs.same('I1'):.1e} (relative): inside the layer u = -K_lqr x identically"
        )
    return status, f"mean of 10 (standard error {runs.standard_error(fn, name):.2g}): {why}"


def _optimal_best_verdict(printed: bool, ours: bool, runs: CostRuns) -> Verdict:
    m1 = runs.means("I1")
    tie = runs.osmc_ties
    ok = m1["optimal"] <= m1["smc"] and (tie or m1["optimal"] < m1["osmc"])
    return ("match" if ok else "mismatch"), (
        f"mean I1: optimal {m1['optimal']:.2f}, SMC {m1['smc']:.2f}, OSMC "
        f"{m1['osmc']:.2f}"
        + (" (OSMC ties: it is the same loop)" if tie else "")
        + "; "
        + _noise_reason()
    )


def _smc_worst_verdict(printed: bool, ours: bool, runs: CostRuns) -> Verdict:
    m1 = runs.means("I1")
    return ("match" if ours else "mismatch"), (
        f"mean I1 of the SMC {m1['smc']:.2f} vs {m1['optimal']:.2f} / {m1['osmc']:.2f}"
    )


def _quite_close(printed: float, ours: float, runs: CostRuns) -> Verdict:
    """The ratio of the printed means against ours. Evidence for both ratios: our OSMC and
    optimal rollouts coincide realisation by realisation (the same loop inside the layer,
    which |xi| < M never leaves), so the ratio is 1 for any noise with |xi| < M, whatever
    its model."""
    p_osmc, p_opt = _TABLE_2_2_MEAN["osmc"], _TABLE_2_2_MEAN["optimal"]
    # The printed ratio's uncertainty from the printed digits of the two means.
    tol = _I1_RATIO * (
        printed_tolerance(p_osmc) / float(p_osmc) + printed_tolerance(p_opt) / float(p_opt)
    )
    same_i1 = runs.same("I1")
    if abs(ours - _I1_RATIO) <= tol:
        status = "match"
    elif same_i1 < 1e-9 and runs.inside and abs(_I1_RATIO - 1.0) > tol:
        status = "thesis-error"  # a ratio of two printed means: no digits of its own
    else:
        status = "not-reproducible"
    return status, (
        "'the performance of the optimal SMC is quite close to that of the optimal "
        f"control' (printed ratio {p_osmc}/{p_opt} = {_I1_RATIO:.4f} +- "
        f"{tol:.1e} from the printed digits): ours {ours:.6f} (our ten I1 of "
        f"the two controls differ by {same_i1:.1e} relative, max |xi| "
        f"{runs.noise_max:.3g} < M = {OSMC_M:g}); the claim holds, "
        + (
            "and so does the printed difference"
            if status == "match"
            else "but the printed difference cannot: the OSMC of (2.20)/(2.26) with the "
            "Table 2.1 gains is the optimal control's loop inside the boundary layer"
        )
        + (
            "; thesis-error (same loop): the two printed means of one loop differ "
            "beyond their digits"
            if status == "thesis-error"
            else ""
        )
    )


def _much_more_robust(printed: str, ours: float, runs: CostRuns) -> Verdict:
    same_i2 = runs.same("I2")
    if judge_printed(printed, ours):
        status = "match"
    elif same_i2 < 1e-6 and runs.inside:
        status = error_class(printed, ours)
    else:
        status = "not-reproducible"
    return status, (
        "'the average I2 of the optimal SMC is only 5.97% of that of the optimal "
        f"control': ours {ours:.4f} (our ten I2 of the two controls differ by "
        f"{same_i2:.1e} relative); the OSMC of (2.20)/(2.26) with these gains is "
        f"u = -K_lqr x for |s| <= eps, and |xi| < {NOISE_BOUND:g} < M = {OSMC_M:g} "
        f"keeps |s| < eps (Theorem 2.1; ours: max |xi| {runs.noise_max:.3g})"
        + (
            "; thesis-error (same loop): the ratio of one loop's I2 to itself is 1"
            if status == "thesis-error"
            else ""
        )
    )


def _corrected_variant_robust(printed: float, ours: float, runs: CostRuns) -> Verdict:
    ratio_i1 = _over_optimal("I1", "osmc_on_surface", runs)
    return "not-reproducible", (
        "corrected variant (not in the text): the phi-rate law evaluated on s = 0 "
        "(on_surface_rate_gains, phi' = "
        + ", ".join(f"{v:.6g}" for v in runs.designs.osmc_on_surface_k)
        + f" . [x; phi]), same nominal response; its I2 is {ours:.4f} of the optimal "
        f"control's and its I1 {ratio_i1:.4f} of it, so 'much more robust' holds for "
        "it; the numbers depend on " + _noise_reason()
    )


def _below_bound(printed: float, ours: float, runs: CostRuns) -> Verdict:
    return ("match" if ours < printed else "mismatch"), (
        f"max |xi| over the ten realisations against 'less than {printed:g}' (l. 1965); "
        + _noise_reason()
    )


COST_ROWS: tuple[Row, ...] = (
    # Per column: the ten realisations, then their mean.
    *(
        row
        for name in _PUBLISHED
        for fn, (table, column, means, _) in _TABLES.items()
        for row in (
            Row(
                f"table{table}.{name}",
                column[name],
                _table_source(fn, name),
                functools.partial(_realisations, fn, name),
                functools.partial(_unrecoverable, fn),
            ),
            Row(
                f"table{table}.{name}.mean",
                means[name],
                _table_source(fn, name),
                functools.partial(_mean, fn, name),
                functools.partial(_mean_verdict, fn, name),
            ),
        )
    ),
    Row("sec2.5.3.I1_optimal_best", True, _OBSERVATION_1, _optimal_is_best, _optimal_best_verdict),
    Row("sec2.5.3.I1_smc_worst", True, _OBSERVATION_1, _smc_is_worst, _smc_worst_verdict),
    Row(
        "sec2.5.3.I1_osmc_over_optimal",
        round(_I1_RATIO, 4),
        _OBSERVATION_1,
        functools.partial(_over_optimal, "I1", "osmc"),
        _quite_close,
    ),
    Row(
        "sec2.5.3.I2_osmc_over_optimal",
        _I2_RATIO,
        _OBSERVATION_2,
        functools.partial(_over_optimal, "I2", "osmc"),
        _much_more_robust,
    ),
    Row(
        "sec2.5.3.I2_osmc_over_optimal.on_surface_variant",
        _I2_RATIO,
        _OBSERVATION_2,
        functools.partial(_over_optimal, "I2", "osmc_on_surface"),
        _corrected_variant_robust,
    ),
)
# Fig. 2.2: the noise realisations stay below 15 (the cost study's noise).
FIG_2_2_ROWS: tuple[Row, ...] = (
    Row(
        "fig2.2.noise_max",
        NOISE_BOUND,
        "Fig. 2.2, l. 1963-1967",
        _noise_max,
        _below_bound,
    ),
)


# ------------------------------------------------------------------- Figs 2.3-2.6
# Figure readings (Figs 2.3-2.6): only the axis tick labels survive in the reference text.
# As in ch3_inverted_pendulum, a figure's automatic axis limits are the nearest ticks that
# enclose its data, so an extreme lies in the outermost tick interval of its axis. Where the
# axis has one tick per half-axis (x2 of Figs 2.3-2.5: -5, 0, 5; u of Fig. 2.4: -20, 0, 20)
# that interval is the whole half-axis, the finest reading the figure allows; these are
# transient, noise-insensitive extremes (a peak beyond the tick would be a mismatch).
# The tick spacings of the axes of FIGURE_AXES.
_X1_TICK = 2.0  # Figs 2.3-2.5 x1 axis
_X2_TICK = 5.0  # Figs 2.3-2.5 x2 axis
_U_TICK = 20.0  # Figs 2.3-2.5 u axis
_FIG_2_6_TICK = 0.5  # Fig. 2.6 x1 axis
# "x1 around the origin" (l. 2022) as |x1| <= 0.1: our band (a fifth of Fig. 2.6's tick);
# the text gives none, so each settling reason states the bands giving the same verdict.
SETTLING_BAND = 0.1
_FAR_UNTIL = 2.0  # s, "Before 2 seconds, when x1 is far from the origin" (l. 2016)
_NEAR_FROM = 6.0  # s, "After 6 seconds, when x1 is around the origin" (l. 2022)
# "much larger" (l. 2024): the optimal's x1 spread at least twice the other's. Our reading
# (the text gives no criterion); each reason states the thresholds giving the same verdict.
_MUCH_LARGER = 0.5

# The figure of each published controller's run and where it stands.
_FIGURE = {name: FIGURES[name][0] for name in _PUBLISHED}
_FIGURE_SOURCE = {
    name: f"Fig. {_FIGURE[name][3:]}, l. {line}"
    for name, line in (("optimal", 2014), ("smc", 2061), ("osmc", 2087))
}
_FIG_2_6 = "Fig. 2.6, l. 2104; observations l. 2016-2028"
_TICKS_ONLY = "the extracted text holds the axis tick labels only"


@dataclass(frozen=True)
class FigureRuns:
    """What the figure rows are computed from: the seed-0 run of each published controller,
    the cost study's (the 1 ms hold) or the continuous-time evaluation of its law."""

    rollouts: dict[str, Rollout]

    def peak(self, name: str, signal: str) -> tuple[float, float]:
        """max |signal| of ``name``'s run and its time."""
        return peak_abs(self.rollouts[name], signal)

    def bound_from(self, name: str) -> float:
        """Where Theorem 2.1's |s| < eps applies: after the SMC's reaching phase (its
        first sample inside the layer), from 0 for the OSMC (s(0) = 0)."""
        if name != "smc":
            return 0.0
        r = self.rollouts[name]
        return float(r.t[int(np.argmax(np.abs(r.signal("s")) <= EPSILON))])

    def x1_max(self, name: str, t_start: float) -> float:
        """max |x1| of ``name``'s run from ``t_start`` to the end."""
        r = self.rollouts[name]
        return float(np.max(np.abs(r.signal("x1")[r_mask(r, t_start, DURATION)])))

    def spread(self, name: str) -> float:
        """The std of x1 after _NEAR_FROM (the instants of the optimal control's run)."""
        late = r_mask(self.rollouts["optimal"], _NEAR_FROM, DURATION)
        return float(np.std(self.rollouts[name].signal("x1")[late]))

    def spread_ratio(self, name: str) -> float:
        return self.spread(name) / self.spread("optimal")


@functools.cache
def figure_runs(continuous: bool = False) -> FigureRuns:
    """The seed-0 runs of Figs 2.3-2.6: the cost study's, or (``continuous``) those of
    :func:`continuous_figure_runs`."""
    return FigureRuns(continuous_figure_runs() if continuous else cost_study().figure)


def r_mask(r: Rollout, t_start: float, t_end: float) -> np.ndarray:
    """Boolean mask of the state samples with t_start <= t <= t_end."""
    return (r.t >= t_start - 1e-12) & (r.t <= t_end + 1e-12)


# The readings [lo, hi] of the figure rows; a row's printed value is its reading's midpoint
# (the 'very close' row's is 0, the difference the text implies).
_X1_FINAL = (-0.25 * _X1_TICK, 0.25 * _X1_TICK)  # a quarter tick around the origin
_VERY_CLOSE = (0.0, 0.25 * _FIG_2_6_TICK)  # a quarter of Fig. 2.6's tick


def _x2_peak_reading(name: str) -> tuple[float, float]:
    """max |x2|: min x2 lies in the outermost tick interval of the x2 axis, here the whole
    half-axis."""
    return 0.0, -FIGURE_AXES[_FIGURE[name]]["x2"][0]


def _u_peak_reading(name: str) -> tuple[float, float]:
    """max |u| = -min u here (min u lies in [u_lo, u_lo + tick), max u in (0, u_hi])."""
    u_lo = FIGURE_AXES[_FIGURE[name]]["u"][0]
    return max(0.0, -(u_lo + _U_TICK)), -u_lo


def _settling_reading(name: str) -> tuple[float, float]:
    """Observation 2 bounds the settling time above; observation 1 (about the optimal
    control and the OSMC, whose curves it compares) bounds it below."""
    return (_FAR_UNTIL if name in ("optimal", "osmc") else 0.0), _NEAR_FROM


def _midpoint(lo: float, hi: float) -> float:
    return 0.5 * (lo + hi)


# -- how ours is computed
def _x1_final(name: str, runs: FigureRuns) -> float:
    return float(runs.rollouts[name].signal("x1")[-1])


def _peak(signal: str, name: str, runs: FigureRuns) -> float:
    return float(runs.peak(name, signal)[0])


def _s_max(name: str, runs: FigureRuns) -> float:
    r = runs.rollouts[name]
    return float(np.max(np.abs(r.signal("s")[r.t_control >= runs.bound_from(name)])))


def _settling(name: str, runs: FigureRuns) -> float:
    r = runs.rollouts[name]
    return float(settling_time(r.t, r.signal("x1"), band=SETTLING_BAND))


def _early_gap(runs: FigureRuns) -> float:
    opt, osmc = runs.rollouts["optimal"], runs.rollouts["osmc"]
    early = r_mask(opt, 0.0, _FAR_UNTIL)
    return float(np.max(np.abs(osmc.signal("x1")[early] - opt.signal("x1")[early])))


def _spread_smaller(name: str, runs: FigureRuns) -> bool:
    return bool(runs.spread_ratio(name) < _MUCH_LARGER)


# -- how it is judged
def _in_reading(lo: float, hi: float, ours: float, why: str) -> Verdict:
    """A figure reading [lo, hi] judged by :func:`judge_interval`; ``why`` says where it
    comes from."""
    status = judge_interval(ours, lo, hi)
    return status, f"{why}; reading [{lo:g}, {hi:g}], ours " + (
        "inside" if status == "figure-only" else "outside"
    )


def _at_origin(printed: float, ours: float, runs: FigureRuns) -> Verdict:
    return _in_reading(
        *_X1_FINAL,
        ours,
        f"x1 at 20 s: the curve ends at the origin, read to a quarter of the x1 axis's "
        f"tick {_X1_TICK:g} (as ch3_inverted_pendulum reads final values); " + _TICKS_ONLY,
    )


def _x2_peak_in_axis(name: str, printed: float, ours: float, runs: FigureRuns) -> Verdict:
    x2_lo, x2_hi = FIGURE_AXES[_FIGURE[name]]["x2"]
    return _in_reading(
        *_x2_peak_reading(name),
        ours,
        f"max |x2| (at {runs.peak(name, 'x2')[1]:.3g} s): x2 axis {x2_lo:g}..{x2_hi:g} with "
        f"ticks {_X2_TICK:g}, so min x2 lies in the outermost tick interval [{x2_lo:g}, "
        f"{x2_lo + _X2_TICK:g}), the whole half-axis (one tick per half-axis: no finer "
        "reading exists); " + _TICKS_ONLY,
    )


def _u_peak_in_axis(name: str, printed: float, ours: float, runs: FigureRuns) -> Verdict:
    u_lo, u_hi = FIGURE_AXES[_FIGURE[name]]["u"]
    lo, hi = _u_peak_reading(name)
    return _in_reading(
        lo,
        hi,
        ours,
        f"max |u| (at {runs.peak(name, 'u')[1]:.3g} s): u axis {u_lo:g}..{u_hi:g} with ticks "
        f"{_U_TICK:g}, so min u lies in the outermost tick interval [{u_lo:g}, "
        f"{u_lo + _U_TICK:g})"
        + (" (the whole half-axis: no finer reading exists)" if lo == 0.0 else "")
        + f" and max u <= {u_hi:g}; "
        + _TICKS_ONLY,
    )


def _inside_layer(name: str, printed: float, ours: float, runs: FigureRuns) -> Verdict:
    """Theorem 2.1: |s| < eps once inside the layer."""
    start, s0 = runs.bound_from(name), float(runs.rollouts[name].signal("s")[0])
    return ("match" if ours <= printed else "mismatch"), (
        f"max |s| from t = {start:.3g} s to 20 s against Theorem 2.1's |s| < eps = "
        f"{printed:g} "
        + (
            f"(the SMC's reaching time: s(0) = {s0:.3g})"
            if name == "smc"
            else f"(s(0) = {s0:.3g}: no reaching phase)"
        )
    )


def _settles_between(name: str, printed: float, ours: float, runs: FigureRuns) -> Verdict:
    lo, hi = _settling_reading(name)
    band_lo, band_hi = runs.x1_max(name, _NEAR_FROM), runs.x1_max(name, lo)
    return _in_reading(
        lo,
        hi,
        ours,
        f"first time after which |x1| <= {SETTLING_BAND:g} to the end: 'After "
        f"{_NEAR_FROM:g} seconds, when x1 is around the origin' bounds it above"
        + (
            f", 'Before {_FAR_UNTIL:g} seconds, when x1 is far from the origin' below"
            if lo > 0.0
            else " (observation 1 compares the other two curves: no lower bound)"
        )
        + f"; band {SETTLING_BAND:g} is ours (the text gives none): the verdict is the "
        f"same for any band in [{band_lo:.3g}, " + (f"{band_hi:.3g})" if lo > 0.0 else "inf)"),
    )


def _very_close(printed: float, ours: float, runs: FigureRuns) -> Verdict:
    return _in_reading(
        *_VERY_CLOSE,
        ours,
        f"max |x1_osmc - x1_opt| on [0, {_FAR_UNTIL:g}] s: 'very close', read as within a "
        f"quarter of Fig. 2.6's tick {_FIG_2_6_TICK:g} (the resolution of the x1_final "
        "readings; the text gives no criterion)",
    )


def _much_larger(name: str, printed: bool, ours: bool, runs: FigureRuns) -> Verdict:
    # Evidence for a thesis-error: the OSMC's x1 is the optimal control's (same loop).
    same_x1 = _relative_gap(
        runs.rollouts["osmc"].signal("x1"), runs.rollouts["optimal"].signal("x1")
    )
    fail = "thesis-error" if name == "osmc" and same_x1 < 1e-9 else "mismatch"
    ratios = {n: runs.spread_ratio(n) for n in ("smc", "osmc")}
    return ("match" if ours else fail), (
        "'after 6 seconds the variation of the response of the optimal control is "
        f"much larger than those of the other two': std of x1 on [{_NEAR_FROM:g}, "
        f"{DURATION:g}] s, {name} {runs.spread(name):.3g} vs optimal "
        f"{runs.spread('optimal'):.3g} (ratio {ratios[name]:.3g}); 'much larger' read as "
        f"ratio < {_MUCH_LARGER:g} (ours; the text gives no criterion): the verdicts of "
        f"both curves are the same for any threshold in ({ratios['smc']:.3g}, "
        f"{ratios['osmc']:.3g}]"
        + (
            "; thesis-error (same loop): the OSMC loop is the LQR loop inside "
            f"the layer (x1 curves equal to {same_x1:.1e} relative)"
            if not ours and fail == "thesis-error"
            else ""
        )
    )


FIGURE_ROWS: tuple[Row, ...] = (
    # Figs 2.3-2.5: each controller's x1, x2, u and (the sliding-mode laws) s.
    *(
        row
        for name in _PUBLISHED
        for row in (
            Row(
                f"{_FIGURE[name]}.x1_final",
                _midpoint(*_X1_FINAL),
                _FIGURE_SOURCE[name],
                functools.partial(_x1_final, name),
                _at_origin,
            ),
            Row(
                f"{_FIGURE[name]}.x2_peak",
                _midpoint(*_x2_peak_reading(name)),
                _FIGURE_SOURCE[name],
                functools.partial(_peak, "x2", name),
                functools.partial(_x2_peak_in_axis, name),
            ),
            Row(
                f"{_FIGURE[name]}.u_peak",
                _midpoint(*_u_peak_reading(name)),
                _FIGURE_SOURCE[name],
                functools.partial(_peak, "u", name),
                functools.partial(_u_peak_in_axis, name),
            ),
            *(
                ()
                if name == "optimal"
                else (
                    Row(
                        f"{_FIGURE[name]}.s_bound",
                        EPSILON,
                        "Theorem 2.1, l. 1387-1392; " + _FIGURE_SOURCE[name],
                        functools.partial(_s_max, name),
                        functools.partial(_inside_layer, name),
                    ),
                )
            ),
        )
    ),
    # Fig. 2.6: the three x1 responses, and the text's two observations about it.
    *(
        Row(
            f"fig2.6.{name}.x1_settling",
            _midpoint(*_settling_reading(name)),
            _FIG_2_6,
            functools.partial(_settling, name),
            functools.partial(_settles_between, name),
        )
        for name in _PUBLISHED
    ),
    Row("fig2.6.osmc_minus_optimal_x1_before_2s", 0.0, _FIG_2_6, _early_gap, _very_close),
    *(
        Row(
            f"fig2.6.{name}_over_optimal_x1_spread_after_6s",
            True,
            _FIG_2_6,
            functools.partial(_spread_smaller, name),
            functools.partial(_much_larger, name),
        )
        for name in ("smc", "osmc")
    ),
)


# ------------------------------------------------------- sensitivity: control period
# The continuous-time evaluation (osmc.continuous): RK4 steps of 1 ms with the law at
# every stage (its own error, at the kinks of sat, is below 3e-5, against 3e-3 for the 1 ms
# hold and 2e-3 for the 0.5 ms hold; tested). The hold periods of the
# convergence fit each divide the noise's 10 ms hold and lie in the asymptotic range (5 ms
# does not, for the pendulum's CLF law); the fit runs over the first 5 s, which hold the
# 1 ms hold's largest difference over the run (tested).
CONTINUOUS_DT = 1e-3  # s
HOLD_PERIODS = (2e-3, 1e-3, 5e-4)  # s
FIT_WINDOW = 5.0  # s
# Resolution of the figures' x readings: a quarter tick of Fig. 2.6's x1 axis (0.5) and of
# Figs 2.3-2.5's x2 axis (5).
_X_RESOLUTION = (0.25 * _FIG_2_6_TICK, 0.25 * _X2_TICK)
_CONTINUOUS = (
    "the law evaluated at every RK4 stage, no hold (osmc.continuous, "
    f"{CONTINUOUS_DT * 1e3:g} ms steps)"
)
_HOLD = f"u held {CONTROL_DT * 1e3:g} ms, phi advanced by forward Euler (exact ZOH)"
_CONTINUOUS_TEXT = (
    "§2.5.3's laws are continuous-time (2.54, 2.55 at l. 1944-1948 on the plant 2.52, "
    "l. 1916, in the chapter on continuous-time systems, l. 1027-1032) and the text names "
    "no control period"
)


@functools.cache
def continuous_figure_runs() -> dict[str, Rollout]:
    """The seed-0 runs of Figs 2.3-2.6 with the laws evaluated in continuous time."""
    laws = controllers()
    return {
        name: simulate_continuous(
            DoubleIntegrator(),
            laws[name],
            X0,
            duration=DURATION,
            record_dt=CONTROL_DT,
            integration_dt=CONTINUOUS_DT,
            disturbance=noise(SEEDS[0]),
        )
        for name in _PUBLISHED
    }


@functools.cache
def hold_convergence() -> dict[float, float]:
    """Per hold period of HOLD_PERIODS: the largest |x_hold - x_cont| over the three laws
    on [0, FIT_WINDOW] s."""
    cont = continuous_figure_runs()
    out = {}
    for dt in HOLD_PERIODS:
        laws = controllers()
        runs = [
            simulate(
                DoubleIntegrator(),
                laws[name],
                X0,
                duration=FIT_WINDOW,
                control_dt=dt,
                disturbance=noise(SEEDS[0]),
            )
            for name in _PUBLISHED
        ]
        out[dt] = max(
            trajectory_difference(r, cont[n])[0] for r, n in zip(runs, _PUBLISHED, strict=True)
        )
    return out


def _control_period(base: list[Entry], continuous: list[Entry]) -> Entry:
    """The summary row: the 1 ms hold's largest trajectory difference and its order;
    ``base`` and ``continuous`` are the figure rows under the two readings."""
    hold, cont = figure_runs().rollouts, figure_runs(continuous=True).rollouts
    return control_period_entry(
        "sec2.5.3.control_period",
        section="§2.5.3",
        pairs={n: (hold[n], cont[n]) for n in _PUBLISHED},
        state_names=DoubleIntegrator.state_names,
        resolution=_X_RESOLUTION,
        resolution_text=f"x1 {_X_RESOLUTION[0]:g} of Fig. 2.6, x2 {_X_RESOLUTION[1]:g} of "
        "Figs 2.3-2.5",
        control_dt=CONTROL_DT,
        fit=hold_convergence(),
        fit_window=FIT_WINDOW,
        flips=sum(a.status != e.status for e, a in zip(base, continuous, strict=True)),
        n_rows=len(base),
        reading=_CONTINUOUS,
        evidence=_CONTINUOUS_TEXT,
        source="§2.5.3, l. 1916-1948; Figs 2.3-2.6",
        note="Tables 2.2-2.3 are not rerun (40 runs); ",
    )


def entries() -> list[Entry]:
    figures = evaluate(FIGURE_ROWS, figure_runs())
    continuous = evaluate(FIGURE_ROWS, figure_runs(continuous=True))
    return [
        *evaluate(DESIGN_ROWS, design_runs()),
        *evaluate(COST_ROWS, cost_runs()),
        *figures,
        *evaluate(FIG_2_2_ROWS, cost_runs()),
        # Figs 2.3-2.6 under the continuous-time evaluation of the laws.
        *reading_entries(
            figures,
            continuous,
            "continuous",
            reading=_CONTINUOUS,
            base_name="hold_1ms",
            base_reading=_HOLD,
            supported="continuous",
            evidence=_CONTINUOUS_TEXT,
        ),
        _control_period(figures, continuous),
    ]
