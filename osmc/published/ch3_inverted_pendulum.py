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

import math
from collections.abc import Callable, Mapping, Sequence
from functools import cache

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
from osmc.metrics import settling_time
from osmc.parameters import Parameter, defaults, state_parameters
from osmc.published import (
    Entry,
    RoundedIntermediate,
    control_period_entry,
    error_class,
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
    rate phi' = v(x, phi) is built once: every controller made shares its compiled
    expressions."""
    pr = _problem(pendulum, params)
    design = _design(approach, pr)
    rate = _SURFACE_RATE[approach](design)
    return lambda: nonlinear_sliding_mode(pr, rate)


def controller(approach: str, pendulum: InvertedPendulum | None = None) -> SlidingModeControl:
    """A fresh §3.6 controller of ``approach`` at the published values (on Table 3.1)."""
    return controller_factory(
        approach, pendulum if pendulum is not None else plant(), defaults(PARAMETERS)
    )()


@cache
def problem(pendulum: InvertedPendulum | None = None) -> NonlinearOsmcProblem:
    """The §3.6 design problem at the published values on ``pendulum`` (default Table 3.1)."""
    return _problem(pendulum if pendulum is not None else plant(), defaults(PARAMETERS))


@cache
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


# ----------------------------------------------------------------- helpers
def _printed(
    key: str, printed: Sequence[str], ours: Sequence[float], source: str, what: str
) -> Entry:
    ok = judge_printed(list(printed), [float(v) for v in ours])
    return Entry(
        key=key,
        printed=[float(p) for p in printed],
        ours=[float(v) for v in ours],
        status="match" if ok else "mismatch",
        reason=what
        + ("; agrees to the printed digits" if ok else "; differs beyond the printed digits"),
        source=source,
    )


def _scalar(
    key: str,
    printed: str,
    ours: float,
    source: str,
    what: str,
    *,
    off_status: str = "mismatch",
    evidence: str = "",
) -> Entry:
    ok = judge_printed(printed, ours)
    tail = (
        "agrees to the printed digits" if ok else (evidence or "differs beyond the printed digits")
    )
    return Entry(
        key=key,
        printed=float(printed),
        ours=float(ours),
        status="match" if ok else off_status,
        reason=f"{what}; {tail}",
        source=source,
    )


_UPPER_NAMES = ("P11", "P12", "P13", "P22", "P23", "P33")


def _upper(P: np.ndarray) -> list[float]:
    return [float(P[i, j]) for i in range(P.shape[0]) for j in range(i, P.shape[0])]


def _coef(p, exps) -> float:
    return float(p.coefficient(exps))


# ------------------------------------------------------------ design entries
def _design_entries() -> list[Entry]:
    pr = problem()
    hjb, clf, sdre = designs()
    a = pr.plant.params.a
    out: list[Entry] = []
    out.append(
        _printed(
            "eq3.76.A",
            ["0", "1", "0", "-50", "-51", "-50", "0", "0", "0"],
            pr.A.ravel(),
            "eq. 3.76, l. 3747",
            "A of (3.8) for c1 = 1, eta = M/eps = 50 (rows)",
        )
    )
    out.append(
        _printed("eq3.77.B", ["0", "-1", "1"], pr.B.ravel(), "eq. 3.77, l. 3750", "B of (3.8)")
    )
    fb1 = hjb.fbar.coefficients(1)
    out.append(
        _printed(
            "eq3.78.fbar",
            ["10", "50", "41", "50"],
            [a, fb1[0] - a, fb1[1], fb1[2]],
            "eq. 3.78, l. 3752",
            "fbar = 10 sin x1 + 50 x1 + 41 x2 + 50 x3: [sin coefficient, x1, x2, x3]",
        )
    )
    out.append(
        _printed(
            "eq3.80.fbar1",
            ["60", "41", "50"],
            fb1,
            "eq. 3.80, l. 3761",
            "linear part of fbar (sin x1 -> x1)",
        )
    )
    out.append(
        _printed(
            "eq3.82.A_bar",
            ["0", "1", "0", "10", "-10", "0", "-60", "-41", "-50"],
            hjb.A_bar.ravel(),
            "eq. 3.82, l. 3770",
            "A - B fbar1 (rows)",
        )
    )
    out.append(
        _printed(
            "eq3.88.P_bar",
            ["223.1263", "20.0499", "0", "2.2515", "0", "0"],
            _upper(hjb.P_bar),
            "eq. 3.88 (first matrix), l. 3804-3806",
            "stabilising solution of the Riccati equation (3.87), upper triangle",
        )
    )
    out.append(_eq_3_88_P(hjb.P, hjb.P_bar))
    J2, J3, J4, J5 = (hjb.term(k) for k in (2, 3, 4, 5))
    src = "eq. 3.89, l. 3809"
    out.append(_scalar("eq3.89.x1^2", "223.1263", _coef(J2, (2, 0, 0)), src, "J2 coef. of x1^2"))
    x1x2 = _coef(J2, (1, 1, 0))
    # Evidence: ours to the printed digits is one digit away (is_typo), and the text's own
    # 3.88 and 3.94 print the right digits of the same number.
    x1x2_class = "match" if judge_printed("40.0988", x1x2) else error_class("40.0988", x1x2)
    out.append(
        _scalar(
            "eq3.89.x1x2",
            "40.0988",
            x1x2,
            "eq. 3.89, l. 3809 (repeated in 3.93)",
            "J2 coefficient of x1 x2 = 2 P_bar12",
            off_status=x1x2_class if x1x2_class == "typo" else "mismatch",
            evidence=(
                f"typo: ours to the printed 4 decimals is {x1x2:.4f}, one digit away from "
                "40.0988; the text's own 3.88 prints P_bar12 = 20.0499 and P12 = 40.0998, and "
                "3.94's 20.0499 x1 is half of 40.0998"
                if x1x2_class == "typo"
                else ""
            ),
        )
    )
    out.append(_scalar("eq3.89.x2^2", "2.2515", _coef(J2, (0, 2, 0)), src, "J2 coef. of x2^2"))
    for key, poly, line in (("eq3.90.J3", J3, 3811), ("eq3.92.J5", J5, 3815)):
        big = max((abs(c) for _, c in poly.terms), default=0.0)
        out.append(
            Entry(
                key=key,
                printed=0.0,
                ours=big,
                status="match" if big < 1e-9 else "mismatch",
                reason="largest |coefficient| of the solved term: odd terms vanish (f odd, L even)",
                source=f"eq. {key[2:6]}, l. {line}",
            )
        )
    j4_printed = (
        ((4, 0, 0), "-22.3320"),
        ((3, 1, 0), "-6.6501"),
        ((2, 2, 0), "-0.7642"),
        ((1, 3, 0), "-0.0407"),
        ((0, 4, 0), "-0.0008"),
    )
    j4_ok = {exps: judge_printed(printed, _coef(J4, exps)) for exps, printed in j4_printed}
    for exps, printed in j4_printed:
        name = _mono_name(exps)
        ours = _coef(J4, exps)
        # Evidence for a slip: every other J4 coefficient agrees to its printed digits and
        # the printed value is ours truncated (not rounded) to the printed decimals.
        others_ok = all(ok for e, ok in j4_ok.items() if e != exps)
        truncated = math.trunc(ours / printed_tolerance(printed) / 2.0)
        truncated *= 2.0 * printed_tolerance(printed)
        slip = others_ok and judge_printed(printed, truncated)
        slip = slip and not judge_printed(printed, ours)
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
        out.append(
            _scalar(
                f"eq3.91.{name}",
                printed,
                ours,
                "eq. 3.91, l. 3813",
                f"J4 coefficient of {name} from the order-4 equation (3.15)",
                off_status=off,
                evidence=evidence,
            )
        )
    x3_big = max(
        (abs(c) for t in hjb.terms for e, c in t.terms if e[2] > 0),
        default=0.0,
    )
    out.append(
        Entry(
            key="eq3.91.x3_terms",
            printed=0.0,
            ours=x3_big,
            status="match" if x3_big < 1e-12 else "mismatch",
            reason="Remark after 3.92: no J_i involves x3; largest |coefficient| of an x3 "
            "monomial in J2..J5 as solved without imposing it (rounding level)",
            source="Remark, l. 3817",
        )
    )
    # v* = -fbar - (1/2) B' dJ5/dz (3.94): the -fbar part and the feedback polynomial.
    out.append(
        _printed(
            "eq3.94.fbar",
            ["-10", "-50", "-41", "-50"],
            [-a, -(fb1[0] - a), -fb1[1], -fb1[2]],
            "eq. 3.94, l. 3836",
            "the -fbar part of v*: [sin x1, x1, x2, x3] coefficients",
        )
    )
    fb = hjb.feedback()
    v_printed = (
        ((1, 0, 0), "20.0499"),
        ((0, 1, 0), "2.2515"),
        ((3, 0, 0), "-3.3251"),
        ((2, 1, 0), "-0.7642"),
        ((1, 2, 0), "-0.0611"),
        ((0, 3, 0), "-0.0016"),
    )
    j4_text = dict(j4_printed)
    for exps, printed in v_printed:
        name = _mono_name(exps)
        ours = _coef(fb, exps)
        # A cubic term of (1/2) dJ/dx2 is (b + 1)/2 times the J4 coefficient of
        # x1^a x2^(b+1): the same derivative of the printed (4-decimal) J4 of 3.91.
        a, b, _ = exps
        src_j4 = (a, b + 1, 0)
        evidence, off = "", "mismatch"
        if src_j4 in j4_text and not judge_printed(printed, ours):
            factor = 0.5 * (b + 1)
            via = RoundedIntermediate(
                name=f"J4's {_mono_name(src_j4)} coefficient",
                exact=_coef(J4, src_j4),
                decimals=4,  # as 3.91 prints J4
                derive=lambda v, f=factor: f * v,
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
        out.append(
            _scalar(
                f"eq3.94.{name}",
                printed,
                ours,
                "eq. 3.94, l. 3838",
                f"coefficient of {name} in -(1/2) B' dJ5/dz = (1/2) dJ5/dx2",
                off_status=off,
                evidence=evidence,
            )
        )

    # CLF (3.95-3.98).
    P = clf.P
    printed_P = ["1.93", "0.01", "1.93", "0.0884", "0.01", "10"]  # upper triangle, l. 3959
    out.append(
        _printed(
            "eq3.97.P",
            printed_P,
            _upper(P),
            "eq. 3.97 and l. 3947-3959 (the six equations), l. 3972",
            "solution of P A + A'P = -H'H, H = [1 3 1], with the free p33 = 10; upper triangle",
        )
    )
    # Evidence for (3.96): P at a p33 between the printed bound and ours, and the bound the
    # text's own rounded entries (l. 3959) give by the same Schur complement.
    p33_printed = "1.9302"
    p33_test = 0.5 * (float(p33_printed) + clf.p_free_min)
    lam_at_test = np.linalg.eigvalsh(P + (p33_test - clf.p_free) * _corner(P))
    lo_at_test = float(np.min(lam_at_test))
    # Negative beyond rounding: below -n eps max |lambda| (checks.definiteness_tolerance).
    indefinite = lo_at_test < -definiteness_tolerance(lam_at_test)
    p11, p12, p13, p22, p23 = (float(v) for v in printed_P[:5])
    r_text = np.array([p13, p23])
    p33_min_text = float(r_text @ np.linalg.solve(np.array([[p11, p12], [p12, p22]]), r_text))
    wrong = float(p33_printed) < p33_test < clf.p_free_min and indefinite
    p33_class, p33_why = explain(p33_printed, clf.p_free_min) if wrong else ("mismatch", "")
    out.append(
        _scalar(
            "eq3.96.p33_min",
            p33_printed,
            clf.p_free_min,
            "eq. 3.96, l. 3965",
            f"P > 0 exactly when p33 > {clf.p_free_min:.6f} (Schur complement; rows 1 and 3 of "
            "P coincide at p33 = p11 since p13 = p11, p23 = p12)",
            off_status=p33_class,
            evidence=(
                "thesis-error (bound not a certificate): "
                if p33_class == "thesis-error"
                else (f"{p33_why}; " if p33_why else "")
            )
            + f"at p33 = {p33_test:.6f} > {p33_printed} P has the eigenvalue "
            f"{lo_at_test:.2e}"
            + (" < 0" if indefinite else "")
            + f"; the rounded entries of l. 3959 give {p33_min_text:.4f}, not "
            f"{p33_printed}",
        )
    )
    out.append(
        _printed(
            "eq3.98.P_cal",
            ["2.43", "0.51", "2.43", "0.5884", "0.51", "10.50"],
            _upper(clf.P_cal),
            "eq. 3.98, l. 3986",
            "V = x'(P + C'C/2)x with C = [1 1 1], upper triangle",
        )
    )
    independent = bool(clf.independence[-1] > 1e-9 * clf.independence[0])
    out.append(
        Entry(
            key="thm3.4.independent",
            printed=True,
            ours=independent,
            status="match" if independent else "mismatch",
            reason="C, H and B'P linearly independent (Theorem 3.4, l. 3975): singular values "
            + ", ".join(f"{v:.4g}" for v in clf.independence)
            + " of [B'P; H; C], judged independent when the smallest exceeds 1e-9 of the "
            "largest",
            source="l. 3975",
        )
    )
    # SDRE (3.104): the constant parts of N(x) and Q(x) at an arbitrary state.
    x = (0.7, -0.3)
    _, _, Qz, Nz = sdre_matrices(sdre, x)
    k1 = pr.plant.drift_factor(x)[0]
    mu = float(Nz[0, 0])
    out.append(
        _printed(
            "eq3.104.N",
            ["50", "41", "50"],
            [mu - k1, Nz[1, 0], Nz[2, 0]],
            "eq. 3.104, l. 4132",
            "N(x) = [mu, 41, 50]' with mu = 50 + 10 sinc(x1/pi): "
            "[mu - 10 sinc, N2, N3] at x = (0.7, -0.3)",
        )
    )
    out.append(
        _printed(
            "eq3.104.Q",
            ["1", "41", "50", "1691", "2050", "2500"],
            [Qz[0, 0] - mu * mu, Qz[0, 1] / mu, Qz[0, 2] / mu, Qz[1, 1], Qz[1, 2], Qz[2, 2]],
            "eq. 3.104, l. 4131-4133",
            "Q(x) = [[1 + mu^2, 41 mu, 50 mu], [., 1691, 2050], [., ., 2500]]: "
            "[Q11 - mu^2, Q12/mu, Q13/mu, Q22, Q23, Q33] at x = (0.7, -0.3)",
        )
    )
    out.append(_theorem_3_6(sdre))
    return out


def _theorem_3_6(sdre: SdreDesign) -> Entry:
    """Theorem 3.6 / Lemma 3.5: is the SDRE solution independent of the factorisation?"""
    x, phi = (0.8, -0.5), 0.2
    K_extra = (3.0 * x[1], -3.0 * x[0])  # K_extra . x = 0: f = (K + K_extra) x too
    v_text = sdre_rate(sdre, x, phi)
    v_other = sdre_rate(sdre, x, phi, K_extra=K_extra)
    same = abs(v_text - v_other) <= 1e-9 * max(1.0, abs(v_text))
    return Entry(
        key="thm3.6.sdre_factorisation_free",
        printed=True,
        ours=same,
        status="match" if same else "thesis-error",
        reason="Theorem 3.6 via Lemma 3.5 ('both problems have the same generalized SDRE'): "
        f"at x = {x}, phi = {phi}, the factorisation of 3.101 gives v* = {v_text:.6f}, "
        f"K(x) + 3 [x2, -x1] gives v* = {v_other:.6f}; A - B N' changes with the "
        "factorisation while Q - N N' does not, so the SDRE (unlike the exact optimum) "
        "depends on it"
        + ("" if same else "; thesis-error (false claim): a counterexample to Lemma 3.5"),
        source="Lemma 3.5 (l. 3473) and Theorem 3.6 (l. 3570-3617)",
    )


def _eq_3_88_P(P: np.ndarray, P_bar: np.ndarray) -> Entry:
    """P = 2 P_bar (3.88, second matrix): printed as twice the *rounded* P_bar."""
    printed = ["446.2526", "40.0998", "0", "4.5030", "0", "0"]
    printed_bar = ["223.1263", "20.0499", "0", "2.2515", "0", "0"]
    ours = _upper(P)
    bar = _upper(P_bar)
    off = [i for i, (p, o) in enumerate(zip(printed, ours, strict=True)) if not judge_printed(p, o)]
    doubled = all(abs(float(printed[i]) - 2.0 * float(printed_bar[i])) < 1e-9 for i in off)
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
            f"3.88 prints it: {printed_bar[i]}), while 2 P_bar = {ours[i]:.6f} rounds to "
            f"{ours[i]:.4f}"
            for i in off
        )
    else:
        names = [_UPPER_NAMES[i] for i in off]
        status, tail = "mismatch", f"{names} differ beyond the printed digits"
    return Entry(
        key="eq3.88.P",
        printed=[float(p) for p in printed],
        ours=ours,
        status=status,
        reason=f"P = 2 P_bar, J2 = x'Px/2, upper triangle; {tail}",
        source="eq. 3.88 (second matrix), l. 3804-3806",
    )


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


# ------------------------------------------------------------ figure entries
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


def _figure(
    key: str,
    lo: float,
    hi: float,
    ours: float,
    *,
    source: str,
    what: str,
    noisy: bool,
    note: str = "",
) -> Entry:
    """A reading [lo, hi] judged by :func:`judge_interval`: a failure is ``mismatch`` for a
    transient observable, ``not-reproducible`` for one dominated by the noise (``noisy``)."""
    mid, tol = 0.5 * (lo + hi), 0.5 * (hi - lo)
    status = judge_interval(ours, lo, hi, fail_status="not-reproducible" if noisy else "mismatch")
    ok = status == "figure-only"
    reason = (
        f"{what}: the axis limits imply [{lo:g}, {hi:g}] (reading {mid:g} +- {tol:g}); ours "
        + ("inside" if ok else "outside")
        + (" (dominated by the noise, whose model the text does not give)" if noisy else "")
    )
    if note:
        reason += f"; {note}"
    return Entry(
        key=key, printed=mid, ours=float(ours), status=status, reason=reason, source=source
    )


@cache
def _held_rollout(approach: str, *, seed: int | None = SEED, duration: float = DURATION) -> Rollout:
    """:func:`rollout`, memoised: the figure rows and their sensitivity rows share the runs."""
    return rollout(approach, seed=seed, duration=duration)


def _figure_entries(run=_held_rollout) -> list[Entry]:
    """The figure rows from the runs ``run(approach, seed=..., duration=...)`` gives
    (default: :func:`rollout`'s, the 1 ms hold; :func:`_control_period` passes the
    continuous-time evaluation)."""
    runs = {k: run(k) for k in APPROACHES}
    out: list[Entry] = []
    d_max = max(abs(v) for v in runs["hjb"].signal("xi")) * plant().params.J
    out.append(
        _figure(
            "fig3.2.d_max",
            *_peak("fig3.2", "d"),
            d_max,
            source="Fig. 3.2, l. 3700-3726",
            what="peak |d| (N m) of the noise realisation (seed 0, sample 0.01 s, std 0.0125)",
            noisy=True,
        )
    )
    clf_free = run("clf", seed=None, duration=3.0)
    for k in APPROACHES:
        r = runs[k]
        f1, f2, f3, f4 = FIGURES[k][:4]  # the figures of x1, x2, s and u
        src = {f: f"Fig. {f.removeprefix('fig')} ({_APPROACH_SECTION[k]})" for f in FIGURES[k]}
        t, x1, x2 = r.t, r.signal("x1"), r.signal("x2")
        s, u = r.signal("s"), r.signal("u")
        x1_axis, x1_dip = FIGURE_AXES[f1]["x1"], _bottom(f1, "x1")
        out.append(
            _figure(
                f"{f1}.x1_min",
                *x1_dip,
                float(np.min(x1)),
                source=src[f1],
                what=f"min x1 (rad): axis {x1_axis[0]:g}..{x1_axis[1]:g}, ticks "
                f"{_tick(f1, 'x1'):g}, so x1 dips below {x1_dip[1]:g}",
                noisy=True,
            )
        )
        q = 0.25 * _X1_TICK
        ts = settling_time(t, x1, band=q)
        # No reading: the axes bound a settling time only by the plotted window, and the
        # text states none. Ours (the band is our choice) is not-reproducible while x1
        # settles within the run; if it did not, the figure (which ends at the equilibrium,
        # x1_final) would contradict it: a mismatch.
        settles = math.isfinite(ts)
        other_bands = {b: settling_time(t, x1, band=b) for b in (0.5 * q, 2.0 * q)}
        out.append(
            Entry(
                key=f"{f1}.x1_settling",
                printed=None,
                ours=ts,
                status="not-reproducible" if settles else "mismatch",
                reason=f"time (s) after which |x1| <= {q:g} rad (a quarter tick; the band is "
                "ours, the text gives none), reported to compare the three approaches; no "
                "reading: the figure's curve is not in the reference text (only its axis "
                f"ticks, x1 {x1_axis[0]:g}..{x1_axis[1]:g} rad and t 0..{DURATION:g} s), which "
                f"bound a settling time only by the plotted [0, {DURATION:g}] s, and §3.6 states "
                "none; ours depends on the band ("
                + ", ".join(f"{v:.4g} s at {b:g} rad" for b, v in other_bands.items())
                + ") and on the noise model"
                + (
                    ""
                    if settles
                    else "; x1 does not settle within the run, while the figure "
                    "ends at the equilibrium"
                ),
                source=src[f1],
                unit="s",
            )
        )
        x1_end = float(x1[-1])
        out.append(
            Entry(
                key=f"{f1}.x1_final",
                printed=0.0,
                ours=x1_end,
                status=judge_interval(x1_end, -q, q),
                reason="x1(20 s) (rad): the figure ends at the upright equilibrium up to the "
                f"noise-driven variation; judged |x1(20)| <= {q:g} rad (a quarter of the x1 "
                f"axis's tick {_X1_TICK:g})",
                source=src[f1],
                unit="rad",
            )
        )
        lo_min, hi_min = _bottom(f2, "x2")
        note = ""
        if k == "clf":
            note = (
                f"without noise min x2 = {float(np.min(clf_free.signal('x2'))):.4f} at "
                f"t = {float(clf_free.t[np.argmin(clf_free.signal('x2'))]):.3f} s: the "
                f"transient itself dips below the axis limit {lo_min:g}"
            )
        out.append(
            _figure(
                f"{f2}.x2_min",
                lo_min,
                hi_min,
                float(np.min(x2)),
                source=src[f2],
                what="min x2 (rad/s), the transient's peak velocity",
                noisy=False,
                note=note,
            )
        )
        out.append(
            _figure(
                f"{f2}.x2_max",
                *_top(f2, "x2"),
                float(np.max(x2)),
                source=src[f2],
                what="max x2 (rad/s), reached in the noise-driven steady state",
                noisy=True,
            )
        )
        s_max = float(np.max(np.abs(s)))
        s_peak = _peak(f3, "s")
        out.append(
            _figure(
                f"{f3}.s_max",
                *s_peak,
                s_max,
                source=src[f3],
                what=f"max |s| (axis +-{s_peak[1]:g}, ticks {_tick(f3, 's'):g})",
                noisy=True,
            )
        )
        out.append(
            Entry(
                key=f"thm3.1.{k}.s_bound",
                printed=EPSILON,
                ours=s_max,
                status="match" if s_max < EPSILON else "mismatch",
                reason="Theorem 3.1: s(0) = 0 and |s| stays inside the boundary layer "
                "|s| < eps = 0.1 (ours: max |s| over the run)",
                source="Theorem 3.1, l. 2774",
            )
        )
        note = ""
        if k == "clf":
            note = f"without noise min u = {float(np.min(clf_free.signal('u'))):.3f}"
        else:
            note = f"u(0) = {float(u[0]):.3f} (the peak is the first sample)"
        out.append(
            _figure(
                f"{f4}.u_min",
                *_bottom(f4, "u"),
                float(np.min(u)),
                source=src[f4],
                what="min u (rad/s^2), the peak control",
                noisy=False,
                note=note,
            )
        )
    # §3.6.4 / Fig. 3.15: the comparison claims. The text states no criterion for any of
    # them; the two closeness claims are judged against Fig. 3.15's tick spacing (a quarter
    # tick, the resolution of the x1_final readings, for 'almost identical'; one tick for
    # 'quite close'), the variation claim by a ratio we choose. Each reason states the
    # thresholds that give the same verdict.
    x1 = {k: runs[k].signal("x1") for k in APPROACHES}
    d_hs = float(np.max(np.abs(x1["hjb"] - x1["sdre"])))
    d_clf = {k: float(np.max(np.abs(x1[k] - x1["clf"]))) for k in ("hjb", "sdre")}
    stack = np.vstack(list(x1.values()))
    spread = float(np.max(np.max(stack, 0) - np.min(stack, 0)))
    half = runs["hjb"].t >= 10.0
    rms = {k: float(np.sqrt(np.mean(x1[k][half] ** 2))) for k in APPROACHES}
    identical_tol = 0.25 * _X1_TICK
    close_tol = _X1_TICK
    out.append(
        Entry(
            key="fig3.15.hjb_sdre_identical",
            printed=True,
            ours=d_hs < identical_tol,
            status="match" if d_hs < identical_tol else "mismatch",
            reason=f"'the response using HJB and SDRE are almost identical': max |x1_HJB - "
            f"x1_SDRE| = {d_hs:.4f} rad, judged < {identical_tol:g} rad, a quarter of Fig. "
            f"3.15's tick {_X1_TICK:g} (the text gives no criterion; the verdict is the same "
            f"for any threshold above {d_hs:.4f}; for contrast, max |x1 - x1_CLF| = "
            f"{d_clf['hjb']:.4f} (HJB) and {d_clf['sdre']:.4f} (SDRE) rad)",
            source="§3.6.4, l. 4262-4266",
        )
    )
    out.append(
        Entry(
            key="fig3.15.all_close",
            printed=True,
            ours=spread < close_tol,
            status="match" if spread < close_tol else "mismatch",
            reason=f"'All of them are quite close': max over t of the spread of the three x1 "
            f"= {spread:.4f} rad, judged < {close_tol:g} rad, one tick of Fig. 3.15 (the text "
            f"gives no criterion; the verdict is the same for any threshold above "
            f"{spread:.4f})",
            source="§3.6.4, l. 4262",
        )
    )
    ratio = rms["clf"] / max(rms["hjb"], rms["sdre"])
    out.append(
        Entry(
            key="fig3.15.clf_smaller_variation",
            printed=True,
            ours=ratio < _SIGNIFICANTLY_SMALLER,
            status="match" if ratio < _SIGNIFICANTLY_SMALLER else "mismatch",
            reason="'the variation in the response using CLF approach is significantly "
            f"smaller': RMS x1 over 10-20 s = {rms['hjb']:.5f} (HJB), {rms['sdre']:.5f} "
            f"(SDRE), {rms['clf']:.5f} (CLF) rad; ratio {ratio:.3f}, judged < "
            f"{_SIGNIFICANTLY_SMALLER:g} (our reading of 'significantly': at most half; the "
            f"text gives no criterion, and the verdict is the same for any threshold above "
            f"{ratio:.3f})",
            source="§3.6.4, l. 4268-4272",
        )
    )
    return out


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
_X_RESOLUTION = (0.25 * _X1_TICK, 0.25 * _tick("fig3.4", "x2"))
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
_NOT_TRAJECTORY = ("fig3.2.d_max",)  # the noise alone: no run's period changes it


@cache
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


@cache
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


def _control_period() -> list[Entry]:
    """Figs 3.3-3.15 under the continuous-time evaluation (one reading row per figure row)
    and the summary row: the 1 ms hold's largest trajectory difference and its order."""
    base = [e for e in _figure_entries() if e.key not in _NOT_TRAJECTORY]
    alt = {e.key: e for e in _figure_entries(continuous_rollout)}
    out = reading_entries(
        base,
        list(alt.values()),
        "continuous",
        reading=_CONTINUOUS,
        base_name="hold_1ms",
        base_reading=_HOLD,
        supported="continuous",
        evidence=_CONTINUOUS_TEXT,
    )
    out.append(
        control_period_entry(
            "sec3.6.control_period",
            section="§3.6",
            pairs={k: (_held_rollout(k), continuous_rollout(k)) for k in APPROACHES},
            state_names=plant().state_names,
            resolution=_X_RESOLUTION,
            resolution_text=f"x1 {_X_RESOLUTION[0]:g} rad, x2 {_X_RESOLUTION[1]:g} rad/s of "
            "Fig. 3.4",
            control_dt=CONTROL_DT,
            fit=hold_convergence(),
            fit_window=FIT_WINDOW,
            flips=sum(alt[e.key].status != e.status for e in base),
            n_rows=len(base),
            reading=_CONTINUOUS,
            evidence=_CONTINUOUS_TEXT,
            source="§3.6, l. 3729-3745; Figs 3.3-3.15",
        )
    )
    return out


def entries() -> list[Entry]:
    return _design_entries() + _figure_entries() + _control_period()
