"""Chapter 3, inverted pendulum (§3.6, l. 3640-4280): eqs 3.76-3.104 and Figs 3.2-3.15.

Problem data (typed in, with their lines); every gain and matrix below them is computed by
the design procedures of ``osmc.design`` (``nonlinear_osmc``, ``hjb_series``, ``clf``,
``sdre``) and every figure observable by simulating the laws of
``osmc.controllers.nonlinear_surface`` on :class:`~osmc.systems.inverted_pendulum.
InvertedPendulum` with the analytic backend.

The example is defined here once: :data:`PARAMETERS` (what a user may vary, defaulting to
the problem data) and :func:`controller_factory`, which this module's runs call at the
defaults and the MuJoCo scenarios (``sim.scenarios.inverted_pendulum``) at a user's values;
:data:`FIGURES` names each approach's figures, :data:`FIGURE_AXES` their printed axes.

Decisions where the text is silent (documented, tested in tests/osmc/test_inverted_pendulum):
- disturbance (Fig. 3.2, l. 3658 "|d| < 0.05 ... band-limited white noise"): a zero-order
  held Gaussian sequence, sample time 0.01 s, standard deviation 0.0125 N m (|d| < 0.05 is
  then a 4-sigma bound), clipped to +-0.05 N m, seed 0; applied as xi = d / J. With it the
  realisation's peak |d| and the peak |s| both fall in (0.04, 0.05], the ranges the axes of
  Figs 3.2, 3.5, 3.9 and 3.13 imply;
- control period 1 ms (u, v held, phi advanced by forward Euler; eta h = 0.05); the text
  simulates in continuous time: every figure row is also computed with the law evaluated
  without a hold (:mod:`osmc.continuous`; the ``.reading.continuous`` rows), and
  ``sec3.6.control_period`` gives the hold's largest trajectory difference and its order;
- duration 20 s and x(0) = (pi/2, 0) from the figures' time axes and l. 3729.

Figure readings: only the axis tick labels of the figures survive in the reference text. A
figure's automatic axis limits enclose its data and are the nearest tick values, so a
limit pair [lo, hi] with tick spacing d says the extreme lies within one tick of the limit
(e.g. Fig. 3.6's axis -20..5: min u in [-20, -15)). Such a reading is judged with
tolerance d/2 about the interval's midpoint: status ``figure-only`` when ours lies inside,
``mismatch`` when a noise-insensitive transient observable lies outside, and
``not-reproducible`` when an observable dominated by the noise (whose model the text does
not give) lies outside. The tops of the u axes of Figs 3.6, 3.10 and 3.14 (5, with ticks
5) would only place the noise-driven max u in (0, 5], the first tick: not judged.
"""

from __future__ import annotations

import functools
import math
import operator
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from osmc.continuous import simulate_continuous, trajectory_difference
from osmc.controllers.nonlinear_surface import (
    HjbSeriesSurfaceRate,
    SdreSurfaceRate,
    SontagSurfaceRate,
    nonlinear_sliding_mode,
)
from osmc.controllers.sliding_mode import SlidingModeControl
from osmc.design.checks import definiteness_tolerance
from osmc.design.clf import ClfDesign, osmc_clf
from osmc.design.hjb_series import HjbSeriesDesign, osmc_hjb_series
from osmc.design.nonlinear_osmc import NonlinearOsmcProblem, nonlinear_osmc_problem
from osmc.design.sdre import SdreDesign, osmc_sdre, sdre_matrices, sdre_rate
from osmc.disturbances import BandLimitedNoise
from osmc.metrics import quadratic_cost, settling_time
from osmc.parameters import Parameter, defaults, state_parameters
from osmc.published import (
    Entry,
    RoundedIntermediate,
    Row,
    Verdict,
    control_period_entry,
    error_class,
    evaluate,
    explain,
    judge_interval,
    judge_printed,
    most_serious_error,
    printed_tolerance,
    reading_entries,
    rounding_rule,
)
from osmc.rollout import Rollout
from osmc.simulate import simulate
from osmc.systems.inverted_pendulum import InvertedPendulum, torque_noise

__all__ = [
    "APPROACHES",
    "CONTROL_DT",
    "DURATION",
    "FIGURES",
    "FIGURE_AXES",
    "PARAMETERS",
    "X0",
    "controller",
    "controller_factory",
    "costs",
    "designs",
    "disturbance",
    "entries",
    "problem",
    "rollout",
]

# ------------------------------------------------------------------ problem data
X0 = (math.pi / 2.0, 0.0)  # x1(0) = pi/2, x2(0) = 0 (l. 3729)
C1 = 1.0  # c1 of s = x1 + x2 + phi (3.74), l. 3743
M = 5.0  # switching gain, l. 3743
EPSILON = 0.1  # boundary layer, l. 3743
Q = np.diag([1.0, 10.0])  # I = ∫ (x1^2 + 10 x2^2 + u^2) dt (3.73, 3.83)
D_BOUND = 0.05  # |d| < 0.05 N m (l. 3658); |xi| < 5 (l. 3679)
HJB_ORDER = 5  # "We choose the 5th order approximation" (3.93, l. 3825)
H = (1.0, 3.0, 1.0)  # (3.95), l. 3846
P33 = 10.0  # "We pick up p33 = 10" (l. 3967)
DURATION = 20.0  # s, time axes of Figs 3.2-3.15
# Our choices (see the module docstring).
CONTROL_DT = 1e-3  # s
NOISE_SAMPLE_TIME = 0.01  # s
NOISE_STD = 0.0125  # N m (= D_BOUND / 4)
SEED = 0
_SIGNIFICANTLY_SMALLER = 0.5  # our reading of §3.6.4's "significantly smaller" (a ratio)

# What a user may vary (osmc.parameters): the defaults are the problem data above.
PARAMETERS = {
    **state_parameters(InvertedPendulum.state_names, X0, ("rad", "rad/s")),
    "duration": Parameter(DURATION, "s", "simulated time"),
    "control_dt": Parameter(CONTROL_DT, "s", "control period (u held over it)"),
    "M": Parameter(M, "", "switching gain (l. 3743)"),
    "epsilon": Parameter(EPSILON, "", "boundary layer (l. 3743)"),
    "c1": Parameter(C1, "", "surface s = c1 x1 + x2 + phi (3.74)"),
    "Q11": Parameter(float(Q[0, 0]), "", "weight on x1^2 of the cost (3.73)"),
    "Q22": Parameter(float(Q[1, 1]), "", "weight on x2^2 of the cost (3.73)"),
}

APPROACHES = ("hjb", "clf", "sdre")
FIGURES = {  # approach -> the figures of its run: x1, x2, s, u, then the x1 of all three
    "hjb": ("fig3.3", "fig3.4", "fig3.5", "fig3.6", "fig3.15"),
    "clf": ("fig3.7", "fig3.8", "fig3.9", "fig3.10", "fig3.15"),
    "sdre": ("fig3.11", "fig3.12", "fig3.13", "fig3.14", "fig3.15"),
}
_APPROACH_SECTION = {"hjb": "§3.6.1", "clf": "§3.6.2", "sdre": "§3.6.3"}
# Figure id -> signal -> (lo, hi): the printed y axis, its outermost tick labels (the only
# content of a figure the reference text keeps). In Figs 3.4 and 3.12 the "0" label is lost
# between 0.1 and -0.1.
FIGURE_AXES: dict[str, dict[str, tuple[float, float]]] = {
    "fig3.2": {"d": (-0.05, 0.05)},  # l. 3704-3722
    "fig3.3": {"x1": (-0.2, 1.6)},  # l. 3850-3865
    "fig3.4": {"x2": (-0.9, 0.1)},  # l. 3872-3891
    "fig3.5": {"s": (-0.05, 0.05)},  # l. 3899-3920
    "fig3.6": {"u": (-20.0, 5.0)},  # l. 3927-3936
    "fig3.7": {"x1": (-0.2, 1.6)},  # l. 3992-4006
    "fig3.8": {"x2": (-1.2, 0.2)},  # l. 4043-4056
    "fig3.9": {"s": (-0.05, 0.05)},  # l. 4063-4084
    "fig3.10": {"u": (-40.0, 5.0)},  # l. 4092-4109
    "fig3.11": {"x1": (-0.2, 1.6)},  # l. 4143-4158
    "fig3.12": {"x2": (-0.9, 0.1)},  # l. 4165-4184
    "fig3.13": {"s": (-0.05, 0.05)},  # l. 4192-4213
    "fig3.14": {"u": (-25.0, 5.0)},  # l. 4220-4231
    "fig3.15": {"x1": (-0.2, 1.6)},  # l. 4238-4254
}
# The tick spacing of each signal's axes (rad, rad/s, ...); Fig. 3.8's x2 axis has 0.2.
_TICK = {"d": 0.01, "x1": 0.2, "x2": 0.1, "s": 0.01, "u": 5.0}
_X1_TICK = _TICK["x1"]


def _tick(figure: str, signal: str) -> float:
    return 0.2 if (figure, signal) == ("fig3.8", "x2") else _TICK[signal]


# -------------------------------------------------------- the law and the runs
def plant() -> InvertedPendulum:
    return InvertedPendulum()  # Table 3.1 defaults


def _problem(pendulum: InvertedPendulum, params: Mapping[str, float]) -> NonlinearOsmcProblem:
    return nonlinear_osmc_problem(
        pendulum,
        c=[params["c1"]],
        M=params["M"],
        epsilon=params["epsilon"],
        Q=np.diag([params["Q11"], params["Q22"]]),
        xi_bound=pendulum.xi_from_torque(D_BOUND),
    )


def _design(approach: str, pr: NonlinearOsmcProblem) -> HjbSeriesDesign | ClfDesign | SdreDesign:
    if approach == "hjb":
        return osmc_hjb_series(pr, HJB_ORDER)
    if approach == "clf":
        return osmc_clf(pr, H, P33)
    if approach == "sdre":
        return osmc_sdre(pr)
    raise ValueError(f"approach must be one of {APPROACHES}, got {approach!r}")


_SURFACE_RATE = {"hjb": HjbSeriesSurfaceRate, "clf": SontagSurfaceRate, "sdre": SdreSurfaceRate}


def controller_factory(
    approach: str, pendulum: InvertedPendulum, params: Mapping[str, float]
) -> Callable[[], SlidingModeControl]:
    """Fresh §3.6 controllers of ``approach`` (one of APPROACHES) designed on ``pendulum``
    (Table 3.1's, or the MuJoCo scenarios' plant read from the compiled MJCF) with the
    parameter values ``params`` (every name of :data:`PARAMETERS`). The stateless surface
    rate phi' = v(x, phi) is built once: every controller made shares it."""
    pr = _problem(pendulum, params)
    design = _design(approach, pr)
    rate = _SURFACE_RATE[approach](design)
    return lambda: nonlinear_sliding_mode(pr, rate)


def controller(approach: str, pendulum: InvertedPendulum | None = None) -> SlidingModeControl:
    """A fresh §3.6 controller of ``approach`` at the published values (on Table 3.1)."""
    return controller_factory(
        approach, pendulum if pendulum is not None else plant(), defaults(PARAMETERS)
    )()


@functools.cache
def problem(pendulum: InvertedPendulum | None = None) -> NonlinearOsmcProblem:
    """The §3.6 design problem at the published values on ``pendulum`` (default Table 3.1)."""
    return _problem(pendulum if pendulum is not None else plant(), defaults(PARAMETERS))


@functools.cache
def designs(
    pendulum: InvertedPendulum | None = None,
) -> tuple[HjbSeriesDesign, ClfDesign, SdreDesign]:
    """The HJB, CLF and SDRE designs of :func:`problem`."""
    pr = problem(pendulum)
    return tuple(_design(a, pr) for a in APPROACHES)


def disturbance(seed: int = SEED, pendulum: InvertedPendulum | None = None) -> BandLimitedNoise:
    """The §3.6 disturbance xi = d / J (rad/s^2) of our documented noise model."""
    return torque_noise(
        pendulum if pendulum is not None else plant(),
        seed=seed,
        sample_time=NOISE_SAMPLE_TIME,
        std_torque=NOISE_STD,
        bound_torque=D_BOUND,
    )


def rollout(approach: str, *, seed: int | None = SEED, duration: float = DURATION) -> Rollout:
    """Simulate §3.6 (``seed=None``: no disturbance)."""
    return simulate(
        plant(),
        controller(approach),
        X0,
        duration=duration,
        control_dt=CONTROL_DT,
        disturbance=None if seed is None else disturbance(seed),
        metadata={"scenario": f"sec3.6 {approach}", "seed": seed},
    )


# ------------------------------------------------ the catalogue: the designs (3.76-3.104)
_UPPER_NAMES = ("P11", "P12", "P13", "P22", "P23", "P33")
# The printed upper triangles of P_bar (3.88, first matrix) and of the CLF's P (l. 3959).
_P_BAR_TEXT = ("223.1263", "20.0499", "0", "2.2515", "0", "0")
_CLF_P_TEXT = ("1.93", "0.01", "1.93", "0.0884", "0.01", "10")
# J4 of 3.91 (l. 3813) and the coefficients of 3.94 (l. 3838): exponents of (x1, x2, x3),
# the value as printed.
_J4_TEXT = (
    ((4, 0, 0), "-22.3320"),
    ((3, 1, 0), "-6.6501"),
    ((2, 2, 0), "-0.7642"),
    ((1, 3, 0), "-0.0407"),
    ((0, 4, 0), "-0.0008"),
)
_V_STAR_TEXT = (
    ((1, 0, 0), "20.0499"),
    ((0, 1, 0), "2.2515"),
    ((3, 0, 0), "-3.3251"),
    ((2, 1, 0), "-0.7642"),
    ((1, 2, 0), "-0.0611"),
    ((0, 3, 0), "-0.0016"),
)
_SDRE_STATE = (0.7, -0.3)  # an arbitrary state, for the constant parts of N(x) and Q(x)
_LEMMA_STATE = ((0.8, -0.5), 0.2)  # (x, phi) of the counterexample to Lemma 3.5


@dataclass(frozen=True)
class DesignRuns:
    """What the design rows are computed from: the §3.6 problem and its HJB, CLF and SDRE
    designs, the SDRE's Q(x) and N(x) at :data:`_SDRE_STATE`, and its v* at
    :data:`_LEMMA_STATE` under two factorisations of the drift."""

    pr: NonlinearOsmcProblem
    hjb: HjbSeriesDesign
    clf: ClfDesign
    sdre: SdreDesign
    Q_x: np.ndarray  # Q(x) of 3.104
    N_x: np.ndarray  # N(x) of 3.104
    k1: float  # the drift factor of x1, 10 sinc(x1/pi)
    v_text: float  # v* of the factorisation of 3.101
    v_other: float  # v* of K(x) + 3 [x2, -x1]

    @property
    def fbar1(self) -> np.ndarray:
        """The linear part of fbar (sin x1 -> x1)."""
        return self.hjb.fbar.coefficients(1)

    @property
    def mu(self) -> float:
        return float(self.N_x[0, 0])


@functools.cache
def design_runs() -> DesignRuns:
    pr = problem()
    hjb, clf, sdre = designs()
    _, _, Q_x, N_x = sdre_matrices(sdre, _SDRE_STATE)
    x, phi = _LEMMA_STATE
    K_extra = (3.0 * x[1], -3.0 * x[0])  # K_extra . x = 0: f = (K + K_extra) x too
    return DesignRuns(
        pr=pr,
        hjb=hjb,
        clf=clf,
        sdre=sdre,
        Q_x=Q_x,
        N_x=N_x,
        k1=pr.plant.drift_factor(_SDRE_STATE)[0],
        v_text=sdre_rate(sdre, x, phi),
        v_other=sdre_rate(sdre, x, phi, K_extra=K_extra),
    )


def _floats(values) -> list[float]:
    return [float(v) for v in values]


def _coef(p, exps) -> float:
    return float(p.coefficient(exps))


def _corner(P: np.ndarray) -> np.ndarray:
    E = np.zeros_like(P)
    E[-1, -1] = 1.0
    return E


def _mono_name(exps: Sequence[int]) -> str:
    parts = []
    for i, k in enumerate(exps):
        if k == 1:
            parts.append(f"x{i + 1}")
        elif k > 1:
            parts.append(f"x{i + 1}^{k}")
    return "".join(parts) or "1"


# -- how ours is computed
def _entries(matrix: str, runs: DesignRuns) -> list[float]:
    """The entries (by rows) of the runs' matrix or vector named ``matrix``."""
    return _floats(np.ravel(operator.attrgetter(matrix)(runs)))


def _upper_triangle(matrix: str, runs: DesignRuns) -> list[float]:
    """The upper triangle (by rows) of the runs' matrix named ``matrix``."""
    P = operator.attrgetter(matrix)(runs)
    return [float(P[i, j]) for i in range(P.shape[0]) for j in range(i, P.shape[0])]


def _fbar(runs: DesignRuns) -> list[float]:
    """[sin x1, x1, x2, x3] coefficients of fbar."""
    a, fb1 = runs.pr.plant.params.a, runs.fbar1
    return _floats([a, fb1[0] - a, fb1[1], fb1[2]])


def _J_coef(degree: int, exps: tuple[int, ...], runs: DesignRuns) -> float:
    return _coef(runs.hjb.term(degree), exps)


def _largest_coef(degree: int, runs: DesignRuns) -> float:
    return max((abs(c) for _, c in runs.hjb.term(degree).terms), default=0.0)


def _largest_x3_coef(runs: DesignRuns) -> float:
    """Of an x3 monomial in J2..J5 as solved (without imposing that none involves x3)."""
    return max((abs(c) for t in runs.hjb.terms for e, c in t.terms if e[2] > 0), default=0.0)


def _minus_fbar(runs: DesignRuns) -> list[float]:
    """[sin x1, x1, x2, x3] coefficients of the -fbar part of v* (3.94)."""
    return [-v for v in _fbar(runs)]


def _feedback_coef(exps: tuple[int, ...], runs: DesignRuns) -> float:
    """Of -(1/2) B' dJ5/dz, the part of v* (3.94) beyond -fbar."""
    return _coef(runs.hjb.feedback(), exps)


def _p33_min(runs: DesignRuns) -> float:
    return float(runs.clf.p_free_min)


def _independent(runs: DesignRuns) -> bool:
    return bool(runs.clf.independence[-1] > 1e-9 * runs.clf.independence[0])


def _N(runs: DesignRuns) -> list[float]:
    """[mu - 10 sinc, N2, N3] of N(x)."""
    return _floats([runs.mu - runs.k1, runs.N_x[1, 0], runs.N_x[2, 0]])


def _Q(runs: DesignRuns) -> list[float]:
    """[Q11 - mu^2, Q12/mu, Q13/mu, Q22, Q23, Q33] of Q(x)."""
    Q_x, mu = runs.Q_x, runs.mu
    return _floats(
        [Q_x[0, 0] - mu * mu, Q_x[0, 1] / mu, Q_x[0, 2] / mu, Q_x[1, 1], Q_x[1, 2], Q_x[2, 2]]
    )


def _factorisation_free(runs: DesignRuns) -> bool:
    return abs(runs.v_text - runs.v_other) <= 1e-9 * max(1.0, abs(runs.v_text))


# -- how it is judged
def _digits(
    what: str,
    printed: str | Sequence[str],
    ours: Any,
    runs: DesignRuns,
    *,
    off_status: str = "mismatch",
    evidence: str = "",
) -> Verdict:
    """``match`` when ours rounds to every printed digit, else ``off_status`` and the
    ``evidence`` for it (by default, that it differs beyond them)."""
    ok = judge_printed(printed, ours)
    tail = (
        "agrees to the printed digits" if ok else (evidence or "differs beyond the printed digits")
    )
    return ("match" if ok else off_status), f"{what}; {tail}"


def _twice_rounded_P_bar(printed: Sequence[str], ours: list[float], runs: DesignRuns) -> Verdict:
    """P = 2 P_bar (3.88, second matrix): printed as twice the *rounded* P_bar."""
    bar = _upper_triangle("hjb.P_bar", runs)
    off = [i for i, (p, o) in enumerate(zip(printed, ours, strict=True)) if not judge_printed(p, o)]
    doubled = all(abs(float(printed[i]) - 2.0 * float(_P_BAR_TEXT[i])) < 1e-9 for i in off)
    # The class of each off entry: P_bar is the intermediate, printed to 4 decimals.
    via = {
        i: RoundedIntermediate(f"P_bar{_UPPER_NAMES[i][1:]}", bar[i], 4, lambda v: 2.0 * v)
        for i in off
    }
    classes = {i: error_class(printed[i], ours[i], via=via[i]) for i in off}
    cls = most_serious_error(classes.values()) if off else "match"
    if not off:
        status, tail = "match", "agrees to the printed digits"
    elif doubled and cls != "thesis-error":
        status = cls
        tail = "; ".join(
            f"{_UPPER_NAMES[i]}: {classes[i]} ({rounding_rule(printed[i], ours[i], via=via[i])}):"
            f" printed {printed[i]} = 2 x the 4-decimal {via[i].rounded()} ({via[i].name} as "
            f"3.88 prints it: {_P_BAR_TEXT[i]}), while 2 P_bar = {ours[i]:.6f} rounds to "
            f"{ours[i]:.4f}"
            for i in off
        )
    else:
        names = [_UPPER_NAMES[i] for i in off]
        status, tail = "mismatch", f"{names} differ beyond the printed digits"
    return status, f"P = 2 P_bar, J2 = x'Px/2, upper triangle; {tail}"


def _x1x2_typo(printed: str, ours: float, runs: DesignRuns) -> Verdict:
    """Evidence: ours to the printed digits is one digit away (is_typo), and the text's own
    3.88 and 3.94 print the right digits of the same number."""
    typo = not judge_printed(printed, ours) and error_class(printed, ours) == "typo"
    return _digits(
        "J2 coefficient of x1 x2 = 2 P_bar12",
        printed,
        ours,
        runs,
        off_status="typo" if typo else "mismatch",
        evidence=(
            f"typo: ours to the printed 4 decimals is {ours:.4f}, one digit away from "
            f"{printed}; the text's own 3.88 prints P_bar12 = 20.0499 and P12 = 40.0998, and "
            "3.94's 20.0499 x1 is half of 40.0998"
            if typo
            else ""
        ),
    )


def _odd_term_vanishes(printed: float, ours: float, runs: DesignRuns) -> Verdict:
    return ("match" if ours < 1e-9 else "mismatch"), (
        "largest |coefficient| of the solved term: odd terms vanish (f odd, L even)"
    )


def _no_x3_term(printed: float, ours: float, runs: DesignRuns) -> Verdict:
    return ("match" if ours < 1e-12 else "mismatch"), (
        "Remark after 3.92: no J_i involves x3; largest |coefficient| of an x3 monomial in "
        "J2..J5 as solved without imposing it (rounding level)"
    )


def _j4_slip(exps: tuple[int, ...], printed: str, ours: float, runs: DesignRuns) -> Verdict:
    """Evidence for a slip: every other J4 coefficient agrees to its printed digits and the
    printed value is ours truncated (not rounded) to the printed decimals."""
    J4 = runs.hjb.term(4)
    others_ok = all(judge_printed(p, _coef(J4, e)) for e, p in _J4_TEXT if e != exps)
    truncated = math.trunc(ours / printed_tolerance(printed) / 2.0)
    truncated *= 2.0 * printed_tolerance(printed)
    slip = others_ok and judge_printed(printed, truncated) and not judge_printed(printed, ours)
    off = error_class(printed, ours) if slip else "mismatch"
    if off not in ("rounding", "typo"):
        off = "mismatch"
    evidence = (
        f"the order-4 equation is a nonsingular linear system (operator eigenvalues = sums "
        f"of 4 eigenvalues of A_hat) with the unique solution {ours:.7f}, which rounds to "
        f"{ours:.4f}; "
        + (
            f"{off} ({rounding_rule(printed, ours) or 'one digit'}): the other four J4 "
            f"coefficients agree to every printed digit, so the printed {printed} is a "
            f"last-digit slip (truncation to {truncated:.4f}, not rounding)"
            if off != "mismatch"
            else "differs beyond the printed digits"
        )
    )
    what = f"J4 coefficient of {_mono_name(exps)} from the order-4 equation (3.15)"
    return _digits(what, printed, ours, runs, off_status=off, evidence=evidence)


def _v_star_slip(exps: tuple[int, ...], printed: str, ours: float, runs: DesignRuns) -> Verdict:
    """A cubic term of (1/2) dJ/dx2 is (b + 1)/2 times the J4 coefficient of
    x1^a x2^(b+1): the same derivative of the printed (4-decimal) J4 of 3.91."""
    a, b, _ = exps
    src_j4 = (a, b + 1, 0)
    j4_text = dict(_J4_TEXT)
    evidence, off = "", "mismatch"
    if src_j4 in j4_text and not judge_printed(printed, ours):
        factor = 0.5 * (b + 1)
        via = RoundedIntermediate(
            name=f"J4's {_mono_name(src_j4)} coefficient",
            exact=_coef(runs.hjb.term(4), src_j4),
            decimals=4,  # as 3.91 prints J4
            derive=lambda v: factor * v,
        )
        cls = error_class(printed, ours, via=via)
        if rounding_rule(printed, ours, via=via) == "rounded intermediate":
            off = cls
            evidence = (
                f"rounding (rounded intermediate): the printed value is the derivative of "
                f"the 4-decimal J4 of 3.91 ({factor:g} x {via.rounded()} = "
                f"{via.value():.6g}; 3.91 prints {j4_text[src_j4]}), not of J4 itself "
                f"({ours:.6f})"
            )
    what = f"coefficient of {_mono_name(exps)} in -(1/2) B' dJ5/dz = (1/2) dJ5/dx2"
    return _digits(what, printed, ours, runs, off_status=off, evidence=evidence)


def _p33_bound(printed: str, ours: float, runs: DesignRuns) -> Verdict:
    """Evidence for (3.96): P at a p33 between the printed bound and ours, and the bound
    the text's own rounded entries (l. 3959) give by the same Schur complement."""
    clf = runs.clf
    p33_test = 0.5 * (float(printed) + clf.p_free_min)
    lam_at_test = np.linalg.eigvalsh(clf.P + (p33_test - clf.p_free) * _corner(clf.P))
    lo_at_test = float(np.min(lam_at_test))
    # Negative beyond rounding: below -n eps max |lambda| (checks.definiteness_tolerance).
    indefinite = lo_at_test < -definiteness_tolerance(lam_at_test)
    p11, p12, p13, p22, p23 = (float(v) for v in _CLF_P_TEXT[:5])
    r_text = np.array([p13, p23])
    p33_min_text = float(r_text @ np.linalg.solve(np.array([[p11, p12], [p12, p22]]), r_text))
    wrong = float(printed) < p33_test < clf.p_free_min and indefinite
    cls, why = explain(printed, clf.p_free_min) if wrong else ("mismatch", "")
    return _digits(
        f"P > 0 exactly when p33 > {clf.p_free_min:.6f} (Schur complement; rows 1 and 3 of "
        "P coincide at p33 = p11 since p13 = p11, p23 = p12)",
        printed,
        ours,
        runs,
        off_status=cls,
        evidence=(
            "thesis-error (bound not a certificate): "
            if cls == "thesis-error"
            else (f"{why}; " if why else "")
        )
        + f"at p33 = {p33_test:.6f} > {printed} P has the eigenvalue {lo_at_test:.2e}"
        + (" < 0" if indefinite else "")
        + f"; the rounded entries of l. 3959 give {p33_min_text:.4f}, not {printed}",
    )


def _full_rank(printed: bool, ours: bool, runs: DesignRuns) -> Verdict:
    return ("match" if ours else "mismatch"), (
        "C, H and B'P linearly independent (Theorem 3.4, l. 3975): singular values "
        + ", ".join(f"{v:.4g}" for v in runs.clf.independence)
        + " of [B'P; H; C], judged independent when the smallest exceeds 1e-9 of the largest"
    )


def _same_sdre(printed: bool, ours: bool, runs: DesignRuns) -> Verdict:
    """Theorem 3.6 / Lemma 3.5: is the SDRE solution independent of the factorisation?"""
    x, phi = _LEMMA_STATE
    return ("match" if ours else "thesis-error"), (
        "Theorem 3.6 via Lemma 3.5 ('both problems have the same generalized SDRE'): "
        f"at x = {x}, phi = {phi}, the factorisation of 3.101 gives v* = {runs.v_text:.6f}, "
        f"K(x) + 3 [x2, -x1] gives v* = {runs.v_other:.6f}; A - B N' changes with the "
        "factorisation while Q - N N' does not, so the SDRE (unlike the exact optimum) "
        "depends on it"
        + ("" if ours else "; thesis-error (false claim): a counterexample to Lemma 3.5")
    )


DESIGN_ROWS: tuple[Row, ...] = (
    Row(
        "eq3.76.A",
        ("0", "1", "0", "-50", "-51", "-50", "0", "0", "0"),
        "eq. 3.76, l. 3747",
        functools.partial(_entries, "pr.A"),
        functools.partial(_digits, "A of (3.8) for c1 = 1, eta = M/eps = 50 (rows)"),
    ),
    Row(
        "eq3.77.B",
        ("0", "-1", "1"),
        "eq. 3.77, l. 3750",
        functools.partial(_entries, "pr.B"),
        functools.partial(_digits, "B of (3.8)"),
    ),
    Row(
        "eq3.78.fbar",
        ("10", "50", "41", "50"),
        "eq. 3.78, l. 3752",
        _fbar,
        functools.partial(
            _digits, "fbar = 10 sin x1 + 50 x1 + 41 x2 + 50 x3: [sin coefficient, x1, x2, x3]"
        ),
    ),
    Row(
        "eq3.80.fbar1",
        ("60", "41", "50"),
        "eq. 3.80, l. 3761",
        functools.partial(_entries, "fbar1"),
        functools.partial(_digits, "linear part of fbar (sin x1 -> x1)"),
    ),
    Row(
        "eq3.82.A_bar",
        ("0", "1", "0", "10", "-10", "0", "-60", "-41", "-50"),
        "eq. 3.82, l. 3770",
        functools.partial(_entries, "hjb.A_bar"),
        functools.partial(_digits, "A - B fbar1 (rows)"),
    ),
    Row(
        "eq3.88.P_bar",
        _P_BAR_TEXT,
        "eq. 3.88 (first matrix), l. 3804-3806",
        functools.partial(_upper_triangle, "hjb.P_bar"),
        functools.partial(
            _digits, "stabilising solution of the Riccati equation (3.87), upper triangle"
        ),
    ),
    Row(
        "eq3.88.P",
        ("446.2526", "40.0998", "0", "4.5030", "0", "0"),
        "eq. 3.88 (second matrix), l. 3804-3806",
        functools.partial(_upper_triangle, "hjb.P"),
        _twice_rounded_P_bar,
    ),
    Row(
        "eq3.89.x1^2",
        "223.1263",
        "eq. 3.89, l. 3809",
        functools.partial(_J_coef, 2, (2, 0, 0)),
        functools.partial(_digits, "J2 coef. of x1^2"),
    ),
    Row(
        "eq3.89.x1x2",
        "40.0988",
        "eq. 3.89, l. 3809 (repeated in 3.93)",
        functools.partial(_J_coef, 2, (1, 1, 0)),
        _x1x2_typo,
    ),
    Row(
        "eq3.89.x2^2",
        "2.2515",
        "eq. 3.89, l. 3809",
        functools.partial(_J_coef, 2, (0, 2, 0)),
        functools.partial(_digits, "J2 coef. of x2^2"),
    ),
    Row(
        "eq3.90.J3",
        0.0,
        "eq. 3.90, l. 3811",
        functools.partial(_largest_coef, 3),
        _odd_term_vanishes,
    ),
    Row(
        "eq3.92.J5",
        0.0,
        "eq. 3.92, l. 3815",
        functools.partial(_largest_coef, 5),
        _odd_term_vanishes,
    ),
    *(
        Row(
            f"eq3.91.{_mono_name(exps)}",
            printed,
            "eq. 3.91, l. 3813",
            functools.partial(_J_coef, 4, exps),
            functools.partial(_j4_slip, exps),
        )
        for exps, printed in _J4_TEXT
    ),
    Row("eq3.91.x3_terms", 0.0, "Remark, l. 3817", _largest_x3_coef, _no_x3_term),
    # v* = -fbar - (1/2) B' dJ5/dz (3.94): the -fbar part and the feedback polynomial.
    Row(
        "eq3.94.fbar",
        ("-10", "-50", "-41", "-50"),
        "eq. 3.94, l. 3836",
        _minus_fbar,
        functools.partial(_digits, "the -fbar part of v*: [sin x1, x1, x2, x3] coefficients"),
    ),
    *(
        Row(
            f"eq3.94.{_mono_name(exps)}",
            printed,
            "eq. 3.94, l. 3838",
            functools.partial(_feedback_coef, exps),
            functools.partial(_v_star_slip, exps),
        )
        for exps, printed in _V_STAR_TEXT
    ),
    # CLF (3.95-3.98).
    Row(
        "eq3.97.P",
        _CLF_P_TEXT,
        "eq. 3.97 and l. 3947-3959 (the six equations), l. 3972",
        functools.partial(_upper_triangle, "clf.P"),
        functools.partial(
            _digits,
            "solution of P A + A'P = -H'H, H = [1 3 1], with the free p33 = 10; upper triangle",
        ),
    ),
    Row("eq3.96.p33_min", "1.9302", "eq. 3.96, l. 3965", _p33_min, _p33_bound),
    Row(
        "eq3.98.P_cal",
        ("2.43", "0.51", "2.43", "0.5884", "0.51", "10.50"),
        "eq. 3.98, l. 3986",
        functools.partial(_upper_triangle, "clf.P_cal"),
        functools.partial(_digits, "V = x'(P + C'C/2)x with C = [1 1 1], upper triangle"),
    ),
    Row("thm3.4.independent", True, "l. 3975", _independent, _full_rank),
    # SDRE (3.104): the constant parts of N(x) and Q(x) at an arbitrary state.
    Row(
        "eq3.104.N",
        ("50", "41", "50"),
        "eq. 3.104, l. 4132",
        _N,
        functools.partial(
            _digits,
            "N(x) = [mu, 41, 50]' with mu = 50 + 10 sinc(x1/pi): [mu - 10 sinc, N2, N3] at "
            f"x = {_SDRE_STATE}",
        ),
    ),
    Row(
        "eq3.104.Q",
        ("1", "41", "50", "1691", "2050", "2500"),
        "eq. 3.104, l. 4131-4133",
        _Q,
        functools.partial(
            _digits,
            "Q(x) = [[1 + mu^2, 41 mu, 50 mu], [., 1691, 2050], [., ., 2500]]: "
            f"[Q11 - mu^2, Q12/mu, Q13/mu, Q22, Q23, Q33] at x = {_SDRE_STATE}",
        ),
    ),
    Row(
        "thm3.6.sdre_factorisation_free",
        True,
        "Lemma 3.5 (l. 3473) and Theorem 3.6 (l. 3570-3617)",
        _factorisation_free,
        _same_sdre,
    ),
)


# ------------------------------------------------ the catalogue: the figures (3.2-3.15)
# Where a figure's automatic axis limits place an extreme of ``signal``: within the tick
# next to the limit (tick labels are decimals: rounded to 12 places, the binary error of
# the sum dropped).
def _bottom(figure: str, signal: str) -> tuple[float, float]:
    """[lo, lo + tick]: the minimum's."""
    lo = FIGURE_AXES[figure][signal][0]
    return lo, round(lo + _tick(figure, signal), 12)


def _top(figure: str, signal: str) -> tuple[float, float]:
    """[hi - tick, hi]: the maximum's."""
    hi = FIGURE_AXES[figure][signal][1]
    return round(hi - _tick(figure, signal), 12), hi


def _peak(figure: str, signal: str) -> tuple[float, float]:
    """[m - tick, m], m = max(-lo, hi): the peak magnitude's."""
    lo, hi = FIGURE_AXES[figure][signal]
    m = max(-lo, hi)
    return round(m - _tick(figure, signal), 12), m


def _mid(interval: tuple[float, float]) -> float:
    """The reading a figure's interval [lo, hi] gives: its midpoint (printed +- half)."""
    lo, hi = interval
    return 0.5 * (lo + hi)


def _source(figure: str, approach: str) -> str:
    return f"Fig. {figure.removeprefix('fig')} ({_APPROACH_SECTION[approach]})"


# The resolution of the x1 readings: a quarter of the x1 axes' tick.
_X1_RESOLUTION = 0.25 * _X1_TICK


@dataclass(frozen=True)
class FigureRuns:
    """What the figure rows are computed from: each approach's run with the noise and the
    CLF law's noise-free first 3 s, all under one evaluation of the law (the 1 ms hold, or
    the continuous-time one)."""

    rollouts: Mapping[str, Rollout]  # approach -> its run of DURATION s
    clf_free: Rollout

    def x1(self, approach: str) -> np.ndarray:
        return self.rollouts[approach].signal("x1")

    def x1_gap(self, a: str, b: str) -> float:
        """max over t of |x1_a - x1_b|."""
        return float(np.max(np.abs(self.x1(a) - self.x1(b))))

    @property
    def spread(self) -> float:
        """max over t of the spread of the three x1."""
        stack = np.vstack([self.x1(k) for k in APPROACHES])
        return float(np.max(np.max(stack, 0) - np.min(stack, 0)))

    @property
    def rms(self) -> dict[str, float]:
        """RMS x1 over 10-20 s, per approach."""
        half = self.rollouts["hjb"].t >= 10.0
        return {k: float(np.sqrt(np.mean(self.x1(k)[half] ** 2))) for k in APPROACHES}

    @property
    def variation_ratio(self) -> float:
        """The CLF's RMS x1 over the larger of the HJB's and the SDRE's."""
        rms = self.rms
        return rms["clf"] / max(rms["hjb"], rms["sdre"])


@functools.cache
def figure_runs(continuous: bool = False) -> FigureRuns:
    """The figure rows' runs: :func:`rollout`'s (the 1 ms hold), or with ``continuous``
    :func:`continuous_rollout`'s (the law evaluated without a hold)."""
    run = continuous_rollout if continuous else rollout
    return FigureRuns(
        rollouts={k: run(k) for k in APPROACHES}, clf_free=run("clf", seed=None, duration=3.0)
    )


# -- how ours is computed
def _noise_peak(runs: FigureRuns) -> float:
    """Peak |d| (N m) of the realisation."""
    return float(max(abs(v) for v in runs.rollouts["hjb"].signal("xi")) * plant().params.J)


def _min(approach: str, signal: str, runs: FigureRuns) -> float:
    return float(np.min(runs.rollouts[approach].signal(signal)))


def _max(approach: str, signal: str, runs: FigureRuns) -> float:
    return float(np.max(runs.rollouts[approach].signal(signal)))


def _peak_abs(approach: str, signal: str, runs: FigureRuns) -> float:
    return float(np.max(np.abs(runs.rollouts[approach].signal(signal))))


def _final(approach: str, signal: str, runs: FigureRuns) -> float:
    return float(runs.rollouts[approach].signal(signal)[-1])


def costs(rollout: Rollout) -> dict[str, float]:
    """The cost of eq. 3.73, ∫ (x1^2 + 10 x2^2 + u^2) dt, and the settling time of x1 into
    |x1| <= 0.05 rad (the figures' resolution): the observables of the §3.6 scenarios."""
    return {
        "I_3_73": quadratic_cost(rollout, Q, [[1.0]]),
        "x1_settling": settling_time(rollout.t, rollout.x[:, 0], band=_X1_RESOLUTION),
    }


def _settling(approach: str, runs: FigureRuns, band: float = _X1_RESOLUTION) -> float:
    """The time after which |x1| <= band."""
    r = runs.rollouts[approach]
    return settling_time(r.t, r.signal("x1"), band=band)


def _hjb_sdre_identical(runs: FigureRuns) -> bool:
    return runs.x1_gap("hjb", "sdre") < _X1_RESOLUTION


def _all_close(runs: FigureRuns) -> bool:
    return runs.spread < _X1_TICK


def _clf_smaller_variation(runs: FigureRuns) -> bool:
    return runs.variation_ratio < _SIGNIFICANTLY_SMALLER


# -- how it is judged
def _axis_verdict(
    interval: tuple[float, float],
    what: str,
    printed: float,
    ours: float,
    *,
    noisy: bool,
    note: str = "",
) -> Verdict:
    """A reading [lo, hi] judged by :func:`judge_interval`: a failure is ``mismatch`` for a
    transient observable, ``not-reproducible`` for one dominated by the noise (``noisy``)."""
    lo, hi = interval
    status = judge_interval(ours, lo, hi, fail_status="not-reproducible" if noisy else "mismatch")
    reason = (
        f"{what}: the axis limits imply [{lo:g}, {hi:g}] (reading {printed:g} +- "
        f"{0.5 * (hi - lo):g}); ours "
        + ("inside" if status == "figure-only" else "outside")
        + (" (dominated by the noise, whose model the text does not give)" if noisy else "")
    )
    if note:
        reason += f"; {note}"
    return status, reason


def _noise_within_axis(printed: float, ours: float, runs: FigureRuns) -> Verdict:
    return _axis_verdict(
        _peak("fig3.2", "d"),
        f"peak |d| (N m) of the noise realisation (seed {SEED}, sample {NOISE_SAMPLE_TIME:g} s, "
        f"std {NOISE_STD:g})",
        printed,
        ours,
        noisy=True,
    )


def _x1_dip(figure: str, printed: float, ours: float, runs: FigureRuns) -> Verdict:
    (lo, hi), dip = FIGURE_AXES[figure]["x1"], _bottom(figure, "x1")
    what = (
        f"min x1 (rad): axis {lo:g}..{hi:g}, ticks {_tick(figure, 'x1'):g}, so x1 dips below "
        f"{dip[1]:g}"
    )
    return _axis_verdict(dip, what, printed, ours, noisy=True)


def _no_settling_reading(
    approach: str, figure: str, printed: None, ours: float, runs: FigureRuns
) -> Verdict:
    """No reading: the axes bound a settling time only by the plotted window, and the text
    states none. Ours (the band is our choice) is not-reproducible while x1 settles within
    the run; if it did not, the figure (which ends at the equilibrium, x1_final) would
    contradict it: a mismatch."""
    q = _X1_RESOLUTION
    lo, hi = FIGURE_AXES[figure]["x1"]
    settles = math.isfinite(ours)
    other_bands = {b: _settling(approach, runs, band=b) for b in (0.5 * q, 2.0 * q)}
    return ("not-reproducible" if settles else "mismatch"), (
        f"time (s) after which |x1| <= {q:g} rad (a quarter tick; the band is ours, the text "
        "gives none), reported to compare the three approaches; no reading: the figure's "
        f"curve is not in the reference text (only its axis ticks, x1 {lo:g}..{hi:g} rad and "
        f"t 0..{DURATION:g} s), which bound a settling time only by the plotted "
        f"[0, {DURATION:g}] s, and §3.6 states none; ours depends on the band ("
        + ", ".join(f"{v:.4g} s at {b:g} rad" for b, v in other_bands.items())
        + ") and on the noise model"
        + (
            ""
            if settles
            else "; x1 does not settle within the run, while the figure ends at the equilibrium"
        )
    )


def _at_equilibrium(printed: float, ours: float, runs: FigureRuns) -> Verdict:
    q = _X1_RESOLUTION
    return judge_interval(ours, -q, q), (
        f"x1({DURATION:g} s) (rad): the figure ends at the upright equilibrium up to the "
        f"noise-driven variation; judged |x1({DURATION:g})| <= {q:g} rad (a quarter of the "
        f"x1 axis's tick {_X1_TICK:g})"
    )


def _x2_transient(
    approach: str, figure: str, printed: float, ours: float, runs: FigureRuns
) -> Verdict:
    interval = _bottom(figure, "x2")
    note = ""
    if approach == "clf":
        x2 = runs.clf_free.signal("x2")
        note = (
            f"without noise min x2 = {float(np.min(x2)):.4f} at "
            f"t = {float(runs.clf_free.t[np.argmin(x2)]):.3f} s: the "
            f"transient itself dips below the axis limit {interval[0]:g}"
        )
    what = "min x2 (rad/s), the transient's peak velocity"
    return _axis_verdict(interval, what, printed, ours, noisy=False, note=note)


def _x2_noise(figure: str, printed: float, ours: float, runs: FigureRuns) -> Verdict:
    what = "max x2 (rad/s), reached in the noise-driven steady state"
    return _axis_verdict(_top(figure, "x2"), what, printed, ours, noisy=True)


def _s_within_axis(figure: str, printed: float, ours: float, runs: FigureRuns) -> Verdict:
    interval = _peak(figure, "s")
    what = f"max |s| (axis +-{interval[1]:g}, ticks {_tick(figure, 's'):g})"
    return _axis_verdict(interval, what, printed, ours, noisy=True)


def _inside_layer(printed: float, ours: float, runs: FigureRuns) -> Verdict:
    return ("match" if ours < printed else "mismatch"), (
        f"Theorem 3.1: |s| stays inside the boundary layer |s| < eps = {printed:g} from "
        "s(0) = 0 (ours: max |s| over the run, s(0) included)"
    )


def _u_peak(approach: str, figure: str, printed: float, ours: float, runs: FigureRuns) -> Verdict:
    if approach == "clf":
        note = f"without noise min u = {float(np.min(runs.clf_free.signal('u'))):.3f}"
    else:
        u0 = float(runs.rollouts[approach].signal("u")[0])
        note = f"u(0) = {u0:.3f} (the peak is the first sample)"
    what = "min u (rad/s^2), the peak control"
    return _axis_verdict(_bottom(figure, "u"), what, printed, ours, noisy=False, note=note)


# §3.6.4 / Fig. 3.15: the comparison claims. The text states no criterion for any of them;
# the two closeness claims are judged against Fig. 3.15's tick spacing (a quarter tick, the
# resolution of the x1_final readings, for 'almost identical'; one tick for 'quite
# close'), the variation claim by a ratio we choose. Each reason states the thresholds
# that give the same verdict.
def _almost_identical(printed: bool, ours: bool, runs: FigureRuns) -> Verdict:
    d_hs = runs.x1_gap("hjb", "sdre")
    return ("match" if ours else "mismatch"), (
        f"'the response using HJB and SDRE are almost identical': max |x1_HJB - x1_SDRE| = "
        f"{d_hs:.4f} rad, judged < {_X1_RESOLUTION:g} rad, a quarter of Fig. 3.15's tick "
        f"{_X1_TICK:g} (the text gives no criterion; the verdict is the same for any threshold "
        f"above {d_hs:.4f}; for contrast, max |x1 - x1_CLF| = {runs.x1_gap('hjb', 'clf'):.4f} "
        f"(HJB) and {runs.x1_gap('sdre', 'clf'):.4f} (SDRE) rad)"
    )


def _quite_close(printed: bool, ours: bool, runs: FigureRuns) -> Verdict:
    return ("match" if ours else "mismatch"), (
        f"'All of them are quite close': max over t of the spread of the three x1 = "
        f"{runs.spread:.4f} rad, judged < {_X1_TICK:g} rad, one tick of Fig. 3.15 (the text "
        f"gives no criterion; the verdict is the same for any threshold above "
        f"{runs.spread:.4f})"
    )


def _significantly_smaller(printed: bool, ours: bool, runs: FigureRuns) -> Verdict:
    rms, ratio = runs.rms, runs.variation_ratio
    return ("match" if ours else "mismatch"), (
        "'the variation in the response using CLF approach is significantly smaller': RMS "
        f"x1 over 10-20 s = {rms['hjb']:.5f} (HJB), {rms['sdre']:.5f} (SDRE), "
        f"{rms['clf']:.5f} (CLF) rad; ratio {ratio:.3f}, judged < "
        f"{_SIGNIFICANTLY_SMALLER:g} (our reading of 'significantly': at most half; the text "
        f"gives no criterion, and the verdict is the same for any threshold above "
        f"{ratio:.3f})"
    )


# The noise alone: no run's period changes it (no sensitivity row).
NOISE_ROWS: tuple[Row, ...] = (
    Row(
        "fig3.2.d_max",
        _mid(_peak("fig3.2", "d")),
        "Fig. 3.2, l. 3700-3726",
        _noise_peak,
        _noise_within_axis,
    ),
)
FIGURE_ROWS: tuple[Row, ...] = (
    *(
        row
        for k, (f1, f2, f3, f4, _) in FIGURES.items()  # the figures of x1, x2, s and u
        for row in (
            Row(
                f"{f1}.x1_min",
                _mid(_bottom(f1, "x1")),
                _source(f1, k),
                functools.partial(_min, k, "x1"),
                functools.partial(_x1_dip, f1),
            ),
            Row(
                f"{f1}.x1_settling",
                None,
                _source(f1, k),
                functools.partial(_settling, k),
                functools.partial(_no_settling_reading, k, f1),
                "s",
            ),
            Row(
                f"{f1}.x1_final",
                0.0,
                _source(f1, k),
                functools.partial(_final, k, "x1"),
                _at_equilibrium,
                "rad",
            ),
            Row(
                f"{f2}.x2_min",
                _mid(_bottom(f2, "x2")),
                _source(f2, k),
                functools.partial(_min, k, "x2"),
                functools.partial(_x2_transient, k, f2),
            ),
            Row(
                f"{f2}.x2_max",
                _mid(_top(f2, "x2")),
                _source(f2, k),
                functools.partial(_max, k, "x2"),
                functools.partial(_x2_noise, f2),
            ),
            Row(
                f"{f3}.s_max",
                _mid(_peak(f3, "s")),
                _source(f3, k),
                functools.partial(_peak_abs, k, "s"),
                functools.partial(_s_within_axis, f3),
            ),
            Row(
                f"thm3.1.{k}.s_bound",
                EPSILON,
                "Theorem 3.1, l. 2774",
                functools.partial(_peak_abs, k, "s"),
                _inside_layer,
            ),
            Row(
                f"{f4}.u_min",
                _mid(_bottom(f4, "u")),
                _source(f4, k),
                functools.partial(_min, k, "u"),
                functools.partial(_u_peak, k, f4),
            ),
        )
    ),
    Row(
        "fig3.15.hjb_sdre_identical",
        True,
        "§3.6.4, l. 4262-4266",
        _hjb_sdre_identical,
        _almost_identical,
    ),
    Row("fig3.15.all_close", True, "§3.6.4, l. 4262", _all_close, _quite_close),
    Row(
        "fig3.15.clf_smaller_variation",
        True,
        "§3.6.4, l. 4268-4272",
        _clf_smaller_variation,
        _significantly_smaller,
    ),
)


# ------------------------------------------------------- sensitivity: control period
# The continuous-time evaluation (osmc.continuous): RK4 steps of 1 ms with the law at
# every stage (its own error, at the kinks of sat, is below 3e-5, against 4e-3 for the 1 ms
# hold and 2e-3 for the 0.5 ms hold; tested). The hold periods of the
# convergence fit each divide the noise's 10 ms hold and lie in the asymptotic range (5 ms
# does not, for the pendulum's CLF law); the fit runs over the first 5 s, which hold the
# 1 ms hold's largest difference over the run (tested).
CONTINUOUS_DT = 1e-3  # s
HOLD_PERIODS = (2e-3, 1e-3, 5e-4)  # s
FIT_WINDOW = 5.0  # s
# Resolution of the figures' x readings: a quarter tick of the x1 axes (0.2 rad) and of the
# finest x2 axis (Fig. 3.4's 0.1 rad/s).
_X_RESOLUTION = (_X1_RESOLUTION, 0.25 * _tick("fig3.4", "x2"))
_CONTINUOUS = (
    "the law evaluated at every RK4 stage, no hold (osmc.continuous, "
    f"{CONTINUOUS_DT * 1e3:g} ms steps)"
)
_HOLD = f"u held {CONTROL_DT * 1e3:g} ms, phi advanced by forward Euler (RK4, 1 ms)"
_CONTINUOUS_TEXT = (
    "§3.6's law 3.75 (l. 3740, with phi-dot) is continuous-time, as is the plant 3.1 "
    "(l. 2723-2725), and the text names no control period (its only sampling periods are "
    "Chapter 4's discrete-time designs, l. 4311-4317)"
)


@functools.cache
def continuous_rollout(
    approach: str, *, seed: int | None = SEED, duration: float = DURATION
) -> Rollout:
    """:func:`rollout` with the law evaluated in continuous time (no hold)."""
    return simulate_continuous(
        plant(),
        controller(approach),
        X0,
        duration=duration,
        record_dt=CONTROL_DT,
        integration_dt=CONTINUOUS_DT,
        disturbance=None if seed is None else disturbance(seed),
        metadata={"scenario": f"sec3.6 {approach} continuous", "seed": seed},
    )


@functools.cache
def hold_convergence() -> dict[float, float]:
    """Per hold period of HOLD_PERIODS: the largest |x_hold - x_cont| over the three
    approaches on [0, FIT_WINDOW] s."""
    out = {}
    for dt in HOLD_PERIODS:
        worst = 0.0
        for k in APPROACHES:
            r = simulate(
                plant(),
                controller(k),
                X0,
                duration=FIT_WINDOW,
                control_dt=dt,
                disturbance=disturbance(SEED),
            )
            worst = max(worst, trajectory_difference(r, continuous_rollout(k))[0])
        out[dt] = worst
    return out


def _control_period(held: Sequence[Entry], continuous: Sequence[Entry]) -> Entry:
    """The summary row: the 1 ms hold's largest trajectory difference and its order;
    ``held`` and ``continuous`` are the figure rows under each reading."""
    status = {e.key: e.status for e in continuous}
    hold, cont = figure_runs(), figure_runs(continuous=True)
    return control_period_entry(
        "sec3.6.control_period",
        section="§3.6",
        pairs={k: (hold.rollouts[k], cont.rollouts[k]) for k in APPROACHES},
        state_names=plant().state_names,
        resolution=_X_RESOLUTION,
        resolution_text=f"x1 {_X_RESOLUTION[0]:g} rad, x2 {_X_RESOLUTION[1]:g} rad/s of Fig. 3.4",
        control_dt=CONTROL_DT,
        fit=hold_convergence(),
        fit_window=FIT_WINDOW,
        flips=sum(status[e.key] != e.status for e in held),
        n_rows=len(held),
        reading=_CONTINUOUS,
        evidence=_CONTINUOUS_TEXT,
        source="§3.6, l. 3729-3745; Figs 3.3-3.15",
    )


def entries() -> list[Entry]:
    held = evaluate(FIGURE_ROWS, figure_runs())
    continuous = evaluate(FIGURE_ROWS, figure_runs(continuous=True))
    return [
        *evaluate(DESIGN_ROWS, design_runs()),
        *evaluate(NOISE_ROWS, figure_runs()),
        *held,
        # Figs 3.3-3.15 under the continuous-time evaluation: one reading row per figure row.
        *reading_entries(
            held,
            continuous,
            "continuous",
            reading=_CONTINUOUS,
            base_name="hold_1ms",
            base_reading=_HOLD,
            supported="continuous",
            evidence=_CONTINUOUS_TEXT,
        ),
        _control_period(held, continuous),
    ]
