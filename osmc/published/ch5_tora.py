"""Chapter 5, the TORA (§5.2.3, l. 6080-6230): eqs 5.17-5.19, Tables 5.1-5.2, Figs 5.3-5.4.

Problem data (typed in, with their source) and the three controller variants:

- ``published``: Table 5.2 as printed (c = 21.75, 22.25, 8; constant M = 5; rho = 1;
  lambda = 1) on the form 5.18 with the fictitious d2 = 11 eps x3;
- ``text_gain``: the printed c with the text's own state-dependent switching gain
  M(x) = (c2 d2) ||E1|| + rho (5.6 with d2 = 2.2, l. 6190), which guarantees reaching;
- ``corrected``: the surface recomputed so that the *true* linearised sliding dynamics
  (d2 = 11 eps x3 is a known state function, not a disturbance) have the poles
  ``CORRECTED_POLES``, with the switching gain of 5.6 including the term (de4/dx2) d2 that
  the text omits.

The example is defined here once: :func:`parameters` (what a user may vary in a variant,
defaulting to the problem data) and :func:`controller_factory`, which this module's runs
call at the defaults and the MuJoCo scenarios (``sim.scenarios.tora``) at a user's values;
:data:`FIGURES` names each variant's figures, :data:`FIGURE_AXES` their printed axes.

Findings (pinned in tests/osmc/test_tora.py):

1. With the printed c the nominal sliding matrix A_n1 is Hurwitz (poles -3, -2.5 +- 1j) and
   the text's condition gamma = 2.2 < lambda_left(-A_n1) = 2.5 holds, but the *true*
   sliding dynamics, whose linearisation has the characteristic polynomial
   s^3 + c3 s^2 + (g - c2/(kappa - 1)) s + (g c3 - c1/(kappa - 1)), g = kappa/(kappa - 1),
   = s^3 + 8 s^2 - 1.125 s + 6.625, have eigenvalues 0.117 +- 0.889j: unstable. Routh
   on that polynomial needs c1 > c2 c3 while A_n1 Hurwitz needs c1 < c2 c3: *no* c
   satisfying the text's criterion stabilises the TORA's true sliding dynamics, for any
   fictitious gain kappa > 1.
2. The text's perturbation bound rests on lambda_max(P) = 1/(2 lambda_left(-A_n1)) for
   Q = I (l. 5993); for the companion matrix it is false: 1/(2 lambda_max(P)) = 0.1117, not
   2.5, far below gamma = 2.2.
3. The printed constant M = 5 is far below the text's own M(x0) = 224.5: from Table 5.1's
   state no sliding mode is reached (s crosses zero but |s| grows, from 13.9 to 25.7 over
   the second half) and the loop oscillates with a growing amplitude (z1(10) = -1.40). With
   the text's M(x) the sliding mode is reached, and the state still does not converge
   (finding 1).
4. The printed input map below 5.18 is the inverse map (u in terms of v, l. 6127).

Control period: the text gives none; 1 ms (``CONTROL_DT``), RK4 with one substep per period.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cache, partial

import numpy as np

from osmc.controllers.cascade_sliding_mode import CascadeSlidingModeControl
from osmc.design.cascade import (
    CascadeSMCDesign,
    DisturbanceBounds,
    cascade_smc_design,
    error_variables,
    surface_for_sliding_poles,
)
from osmc.design.checks import is_hurwitz
from osmc.metrics import final_value
from osmc.parameters import Parameter, defaults, state_parameters
from osmc.published import Entry, Row, Verdict, evaluate, judge_interval, judge_printed
from osmc.rollout import Rollout, RolloutError
from osmc.simulate import simulate
from osmc.systems.tora import (
    ToraCascadeForm,
    ToraParameters,
    ToraPlant,
    ToraTransformation,
    input_map,
    printed_input_map,
    to_cascade,
)

__all__ = [
    "CONTROL_DT",
    "CORRECTED_POLES",
    "FIGURES",
    "FIGURE_AXES",
    "TABLE_5_1_X0",
    "TABLE_5_2",
    "VARIANTS",
    "controller",
    "controller_factory",
    "design",
    "entries",
    "parameters",
    "rollout",
    "text_bounds",
]

# Table 5.1 (l. 6176-6182): eps = 0.1; z1(0) = 1, z2(0) = 0, theta1(0) = pi, theta2(0) = 0.
TABLE_5_1_EPSILON = "0.1"
TABLE_5_1_X0 = (1.0, 0.0, math.pi, 0.0)
# Table 5.2 (l. 6194-6201).
TABLE_5_2 = {"M": 5.0, "rho": 1.0, "lam": 1.0, "c": (21.75, 22.25, 8.0)}
# Eq. 5.18 (l. 6148-6152): the fictitious term -11 eps x3 + 11 eps x3.
FICTITIOUS_GAIN = 11.0
# l. 6186-6192: |d2| = 11 eps |x3| <= 2.2 ||e||_2; |df1/dx3| < 12 eps.
D2_BOUND = "2.2"
DF1DX3_BOUND_FACTOR = 12.0
# Our choices (the text gives no control period; the poles of the corrected variant:
# a fast real pole for the rotor-angle lag and the platform pair at its natural frequency
# 1; of the dampings tried, 0.1, 0.15, 0.2 and 0.25, 0.15 is the largest whose transient from
# Table 5.1's state keeps |theta1| <= pi; 0.2 just exceeds pi and 0.25 lets the rotor spin,
# see tests/osmc/test_tora.py).
CONTROL_DT = 1e-3
CORRECTED_POLES = (-2.0, complex(-0.15, 1.0), complex(-0.15, -1.0))
FIGURE_DURATION = 10.0  # Figs 5.3-5.4 span 0-10 s
VARIANTS = ("published", "text_gain", "corrected")
# variant -> the figures of its run (z1 and theta1, v); the report draws the other variants'
# runs beside the printed ones, as fig5.3.<variant> and fig5.4.<variant>.
FIGURES = dict.fromkeys(VARIANTS, ("fig5.3", "fig5.4"))
# Figure id -> signal -> (lo, hi): the printed y axis, its outermost tick labels (the only
# content of a figure the reference text keeps).
FIGURE_AXES: dict[str, dict[str, tuple[float, float]]] = {
    "fig5.3": {"z1": (-0.5, 1.0), "theta1": (-4.0, 4.0)},  # l. 6197-6202, l. 6206-6213
    "fig5.4": {"v": (-50.0, 40.0)},  # l. 6233-6252
}
_TICK = {"z1": 0.5, "theta1": 2.0, "v": 10.0}  # the tick spacing of each axis


def parameters(variant: str) -> dict[str, Parameter]:
    """What a user may vary in ``variant`` (osmc.parameters; the defaults are the problem
    data): x0, duration, control_dt, rho and lambda of Table 5.2; the published variant also
    its constant switching gain M and surface c1..c3 (the others compute M(x); the corrected
    one places its surface's poles)."""
    t = TABLE_5_2
    out = {
        **state_parameters(ToraPlant.state_names, TABLE_5_1_X0),
        "duration": Parameter(FIGURE_DURATION, "s", "simulated time"),
        "control_dt": Parameter(CONTROL_DT, "s", "control period (u held over it)"),
        "rho": Parameter(t["rho"], "", "reaching margin rho of the switching gain"),
        "lam": Parameter(t["lam"], "", "proportional reaching gain lambda"),
    }
    if variant == "published":
        out["M"] = Parameter(t["M"], "", "constant switching gain (Table 5.2)")
    if variant in ("published", "text_gain"):
        for i, c in enumerate(t["c"], start=1):
            out[f"c{i}"] = Parameter(c, "", f"surface coefficient c{i} (Table 5.2)")
    return out


def _form(params: ToraParameters | None = None) -> ToraCascadeForm:
    return ToraCascadeForm(params or ToraParameters(), fictitious_gain=FICTITIOUS_GAIN)


def _design_samples(params: ToraParameters | None = None) -> list[tuple[float, ...]]:
    eps = (params or ToraParameters()).epsilon
    states = [TABLE_5_1_X0, (-0.5, 0.8, 2.0, -1.5), (0.3, -0.2, -math.pi / 2, 2.0)]
    return [to_cascade(z, eps) for z in states]


def text_bounds(
    *, corrected: bool = False, params: ToraParameters | None = None
) -> DisturbanceBounds:
    """The constants of Assumptions 4-8 for the TORA (l. 6182-6192): d1 = d3 = 0,
    d2 = 2.2 (printed), beta1 = |df1/dx1| = 1, beta2 = 0, beta3 = 12 eps. ``corrected``
    adds the bound |de4/dx2| = |df1/dx1| = 1 on the term the text's M omits."""
    form = _form(params)
    J1, J2, _, _ = form.jacobians((0.0, 0.0, 0.0, 0.0))  # constant in x1, x2 (x3 only)
    # e4 = J1 x2 + J2 f1 + J3 x4 (l. 5700-5720). The Jacobians depend on x3 alone and
    # J2 = df1/dx2 = 0, so de4/dx2 = J1 + J2 df1/dx2 = J1 + J2^2, a constant.
    return DisturbanceBounds(
        d2=float(D2_BOUND),
        beta1=abs(J1[0][0]),
        beta_u=DF1DX3_BOUND_FACTOR * form.eps,
        beta_e4_2=abs(J1[0][0] + J2[0][0] * J2[0][0]) if corrected else 0.0,
    )


def _design(variant: str, tora: ToraParameters, params: Mapping[str, float]) -> CascadeSMCDesign:
    """The design of ``variant`` on ``tora`` with the parameter values ``params``."""
    form = _form(tora)
    common = {
        "samples": _design_samples(tora),
        "x3_box": [2.0 * math.pi],
        "lam": params["lam"],
        "rho": params["rho"],
    }
    if variant == "corrected":
        c = surface_for_sliding_poles(form, CORRECTED_POLES)
        return cascade_smc_design(
            form,
            c,
            M=None,
            bounds=text_bounds(corrected=True, params=tora),
            sliding_check="actual",
            **common,
        )
    if variant not in ("published", "text_gain"):
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    return cascade_smc_design(
        form,
        (params["c1"], params["c2"], params["c3"]),
        M=params["M"] if variant == "published" else None,
        bounds=text_bounds(params=tora),
        **common,
    )


@cache
def design(variant: str = "published", params: ToraParameters | None = None) -> CascadeSMCDesign:
    """The frozen design of one of ``VARIANTS`` at the published values (on ``params``,
    default Table 5.1)."""
    return _design(variant, params or ToraParameters(), defaults(parameters(variant)))


def controller_factory(
    variant: str, plant: ToraPlant, params: Mapping[str, float]
) -> Callable[[], CascadeSlidingModeControl]:
    """Fresh cascade SMCs of ``variant`` (one of VARIANTS) acting on the TORA's own state,
    output v, designed on ``plant`` (Table 5.1's, or the MuJoCo scenarios' plant read from
    the compiled MJCF) with the parameter values ``params`` (every name of
    :func:`parameters`)."""
    tora = plant.params
    designed, form = _design(variant, tora, params), _form(tora)
    return lambda: CascadeSlidingModeControl(
        designed, form, ToraTransformation(tora), input_names=("v",)
    )


def controller(
    variant: str = "published", params: ToraParameters | None = None
) -> CascadeSlidingModeControl:
    """A fresh cascade SMC of ``variant`` at the published values (on Table 5.1)."""
    plant = ToraPlant(params or ToraParameters())
    return controller_factory(variant, plant, defaults(parameters(variant)))()


@cache
def rollout(variant: str = "published", duration: float = FIGURE_DURATION) -> Rollout:
    """Table 5.1's initial state under ``variant`` on eq. 5.17 (analytic backend). A run
    that diverges returns its partial rollout (status says so)."""
    try:
        return simulate(
            ToraPlant(ToraParameters()),
            controller(variant),
            TABLE_5_1_X0,
            duration=duration,
            control_dt=CONTROL_DT,
            method="rk4",
        )
    except RolloutError as err:
        return err.rollout


def _cplx(values) -> list[list[float]]:
    ordered = sorted((complex(v) for v in values), key=lambda z: (round(z.real, 9), z.imag))
    return [[float(z.real), float(z.imag)] for z in ordered]


def _roots_text(values) -> str:
    """'-3, -2.5 +- 1j': real roots, then each conjugate pair once."""
    parts = []
    for re, im in _cplx(values):
        if abs(im) <= 1e-12 * max(1.0, abs(re)):
            parts.append(f"{re:.4g}")
        elif im > 0.0:
            parts.append(f"{re:.4g} +- {im:.4g}j")
    return ", ".join(parts)


def _poly_text(roots) -> str:
    """The monic polynomial with these roots, 's^3 + 8 s^2 - 1.125 s + 6.625'."""
    coeffs = np.real(np.poly(np.asarray(roots, dtype=complex)))
    n = len(coeffs) - 1
    text = f"s^{n}"
    for k, a in enumerate(coeffs[1:], start=1):
        power = n - k
        mono = "" if power == 0 else (" s" if power == 1 else f" s^{power}")
        text += f" {'-' if a < 0 else '+'} {abs(a):.4g}{mono}"
    return text


def _last_tick(figure: str, signal: str, end: str) -> tuple[float, float]:
    """(reading, tolerance): the tick next to the ``end`` ("bottom" or "top") of a printed
    axis, where the automatic limit places the signal's extreme (judged about its middle)."""
    lo, hi = FIGURE_AXES[figure][signal]
    tol = 0.5 * _TICK[signal]
    return (lo + tol if end == "bottom" else hi - tol), tol


def _figure_verdict(
    reading_tol: tuple[float, float], ours: float, what: str, *, evidence: str = ""
) -> Verdict:
    """A figure reading ``reading +- tol`` (``reading_tol``) judged by :func:`judge_interval`:
    figure-only inside; outside, mismatch, or thesis-error when ``evidence`` (a computed
    reason why the figure is wrong) is given."""
    reading, tol = reading_tol
    lo, hi = reading - tol, reading + tol
    status = judge_interval(ours, lo, hi, fail_status="thesis-error" if evidence else "mismatch")
    inside = status == "figure-only"
    return status, (
        f"{what}; reading {reading:g} +- {tol:g}, i.e. [{lo:g}, {hi:g}] (read from the "
        "plot's axis ticks, the only content of the figure in the reference text); "
        + ("ours lies within it" if inside else "ours lies outside it")
        + (f". {evidence}" if evidence and not inside else "")
    )


def _sliding(r: Rollout) -> dict[str, float]:
    """How far a run is from a sliding mode: |s(0)|, max |s| over the second half of its
    time axis, and the number of zero crossings of s."""
    s = r.signal("s")
    t = r.t_control  # s is a diagnostic, one sample per control period
    late = t >= 0.5 * r.t[-1]
    return {
        "s0": float(abs(s[0])),
        "s_late": float(np.max(np.abs(s[late]))),
        "t_late": float(t[late][0]),
        "crossings": int(np.sum(np.diff(np.sign(s)) != 0)),
    }


# The rounding level of the plant's 2 x 2 solve for x4' (|x4'| ~ 1): a residual of the
# input map below it is zero.
_INPUT_MAP_TOL = 1e-9


def _local_d2_ratio(form: ToraCascadeForm) -> float:
    """sup of |d2| / ||E1|| as x -> 0 with x2 = x4 = 0: E1 = (x1, 0, f1) ~ L (x1, x3),
    d2 = g'(x1, x3), so the sup is ||L^-T g||."""
    J1, _, J3, _ = form.jacobians((0.0, 0.0, 0.0, 0.0))
    L = np.array([[1.0, 0.0], [J1[0][0], J3[0][0]]])
    g = np.array([0.0, form.known_disturbance((0.0, 0.0, 1.0, 0.0))[1][0]])  # d2 linear in x3
    return float(np.linalg.norm(np.linalg.solve(L.T, g)))


# ---------------------------------------------------------------------------- the catalogue
# The states |d2| / ||E1|| is maximised over (x1 in [-X1, X1], x3 in [-X3, X3]; x2 = 0
# maximises it, x4 does not enter), and the x3 that |df1/dx3| is maximised over.
_D2_GRID_X1, _D2_GRID_X3 = 3.0, 2.0 * math.pi
_DF1DX3_GRID = np.linspace(0.0, 2.0 * math.pi, 721)
# The input u the printed map below 5.18 is tried with, at Table 5.1's state.
_INPUT_MAP_U = 1.0
# The label of each figure run's rows.
_LABELS = {"published": "Table 5.2 as printed", "corrected": "corrected design"}


@dataclass(frozen=True)
class Runs:
    """What the rows are computed from: Table 5.1's plant and its form 5.18, the published
    and text-gain designs, each variant's run of Figs 5.3-5.4 and how far the published run
    is from a sliding mode, and |df1/dx3| over x3."""

    tora: ToraParameters
    form: ToraCascadeForm
    published: CascadeSMCDesign
    text_gain: CascadeSMCDesign
    rollouts: Mapping[str, Rollout]
    sliding: Mapping[str, float]  # _sliding of the published run
    df1dx3: np.ndarray  # |df1/dx3| over _DF1DX3_GRID

    @property
    def x0(self) -> tuple[float, ...]:
        """Table 5.1's state in the cascade coordinates."""
        return to_cascade(TABLE_5_1_X0, self.tora.epsilon)

    @property
    def no_sliding(self) -> bool:
        """The published run reaches no sliding mode: |s| grows."""
        return self.sliding["s_late"] > self.sliding["s0"]

    @property
    def diverge(self) -> str:
        """The thesis-error evidence against the published figures, '' when none."""
        pub = self.published
        if pub.actual_sliding_hurwitz:
            return ""
        return (
            "thesis-error (unstable loop): the printed design cannot converge: its true "
            f"sliding dynamics are unstable (max Re = "
            f"{float(np.max(pub.actual_sliding_eigenvalues.real)):.4g} > 0, "
            "sec5.2.3.actual_sliding.eigenvalues)"
            + (
                f", and M = {TABLE_5_2['M']:g} reaches no sliding mode (table5.2.M)"
                if self.no_sliding
                else ""
            )
        )

    def x4_dot(self, v: float) -> float:
        """x4' of the plant at Table 5.1's state under the input v."""
        plant = ToraPlant(self.tora)
        return float(plant.f(0.0, np.array(TABLE_5_1_X0), np.array([v]), np.zeros(2))[3])


@cache
def runs() -> Runs:
    form = _form()
    rollouts = {v: rollout(v, FIGURE_DURATION) for v in VARIANTS}
    return Runs(
        tora=ToraParameters(),
        form=form,
        published=design("published"),
        text_gain=design("text_gain"),
        rollouts=rollouts,
        sliding=_sliding(rollouts["published"]),
        df1dx3=np.array(
            [abs(form.jacobians((0.0, 0.0, float(x3), 0.0))[2][0][0]) for x3 in _DF1DX3_GRID]
        ),
    )


# -- how ours is computed
def _epsilon(runs: Runs) -> float:
    return runs.tora.epsilon


def _not_recomputed(runs: Runs) -> None:
    return None


def _published(name: str, runs: Runs) -> float:
    """A number of the published design."""
    return getattr(runs.published, name)


def _published_roots(name: str, runs: Runs) -> list[list[float]]:
    """Eigenvalues of the published design, [re, im] sorted."""
    return _cplx(getattr(runs.published, name))


def _d2_ratio(runs: Runs) -> float:
    """The supremum of |d2| / ||E1|| over the grid of states."""
    form, worst = runs.form, 0.0
    for x1 in np.linspace(-_D2_GRID_X1, _D2_GRID_X1, 25):
        for x3 in np.linspace(-_D2_GRID_X3, _D2_GRID_X3, 201):
            x = (float(x1), 0.0, float(x3), 0.0)
            e1, e2, e3, _ = error_variables(form, x)
            nE = math.sqrt(e1[0] ** 2 + e2[0] ** 2 + e3[0] ** 2)
            if nE > 1e-9:
                worst = max(worst, abs(form.known_disturbance(x)[1][0]) / nE)
    return worst


def _df1dx3_max(runs: Runs) -> float:
    return float(np.max(runs.df1dx3))


def _text_gain_at_x0(runs: Runs) -> float:
    """The text's own M = (c1 d1 + ...) ||E1|| + beta3 d3 + rho (5.6) at Table 5.1's state."""
    tg = runs.text_gain
    e1, e2, e3, _ = error_variables(runs.form, runs.x0)
    return tg.M_const + tg.M_E * math.sqrt(e1[0] ** 2 + e2[0] ** 2 + e3[0] ** 2)


def _input_map_residual(runs: Runs) -> float:
    """x4' - u when v is computed by the map printed with 5.18."""
    v = printed_input_map(runs.x0, _INPUT_MAP_U, runs.tora.epsilon)
    return runs.x4_dot(v) - _INPUT_MAP_U


def _z1_final(variant: str, runs: Runs) -> float:
    return final_value(runs.rollouts[variant], "z1")


def _extreme(variant: str, signal: str, end: str, runs: Runs) -> float:
    """The extreme of ``signal`` at the ``end`` ("bottom" or "top") of its axis."""
    values = runs.rollouts[variant].signal(signal)
    return float(np.min(values) if end == "bottom" else np.max(values))


# -- how it is judged
def _judge_epsilon(printed: str, ours: float, runs: Runs) -> Verdict:
    p = runs.tora
    return ("match" if judge_printed(printed, ours) else "mismatch"), (
        "eps = m e / sqrt((I + m e^2)(M_p + m)) from the SPEC's masses "
        f"(M_p + m = {p.total_mass:g} kg, k = {p.spring:g} N/m, I + m e^2 = "
        f"{p.rotor_inertia:g} kg m^2, m e = {p.eccentric_moment:g} kg m)"
    )


def _judge_surface(printed, ours, runs: Runs) -> Verdict:
    return "not-reproducible", (
        "the text gives no poles and no criterion that fixes c (only A_n1 Hurwitz "
        "and gamma < lambda_left(-A_n1), l. 5897-5898), so there is nothing to recompute "
        f"c from; the printed c give A_n1 the eigenvalues "
        f"{_roots_text(runs.published.eigenvalues)} (sec5.2.3.A_n1.eigenvalues)"
    )


def _judge_hurwitz(printed, ours, runs: Runs) -> Verdict:
    pub = runs.published
    hurwitz = is_hurwitz(pub.A_n, pub.eigenvalues)  # Re < -n eps ||A_n||_F (checks.py)
    max_re = float(np.max(pub.eigenvalues.real))
    return ("match" if hurwitz else "thesis-error"), (
        "the text requires A_n1 Hurwitz (l. 5897); with the printed c its "
        f"eigenvalues [re, im] are {_roots_text(pub.eigenvalues)}: max Re = {max_re:.4g} "
        + ("< 0, Hurwitz" if hurwitz else ">= 0, not Hurwitz; thesis-error (unstable loop)")
    )


def _judge_text_condition(printed: str, ours: float, runs: Runs) -> Verdict:
    pub = runs.published
    ok = pub.text_condition
    op, verdict = ("<", "holds") if ok else (">=", "fails")
    return ("match" if ok else "mismatch"), (
        "claim: gamma = max(d1, d2, beta1 d1 + beta2 d2) < lambda_left(-A_n1) (l. 5897); "
        f"printed is gamma = {pub.gamma:g}, ours lambda_left = {ours:.6g}, and "
        f"{pub.gamma:g} {op} {ours:.6g}: the claim {verdict}"
    )


def _judge_lyapunov_margin(printed, ours: float, runs: Runs) -> Verdict:
    pub = runs.published
    ok = math.isclose(ours, pub.lambda_left, rel_tol=1e-9)
    return ("match" if ok else "thesis-error"), (
        "printed: none; the text claims lambda_min(Q)/(2 lambda_max(P)) = "
        "lambda_left(-A_n1) for Q = I (l. 6001) without a number (lambda_left = "
        f"{pub.lambda_left:.6g} for the printed c). Ours, 1/(2 lambda_max(P)) with "
        f"P A_n1 + A_n1'P = -I, is {ours:.4g}: "
        + (
            "equal to lambda_left (relative 1e-9)"
            if ok
            else "not lambda_left (the equality holds only for a normal A_n1, not for "
            "the companion matrix)"
        )
        + f", and {'above' if pub.lyapunov_condition else 'below'} gamma = "
        f"{pub.gamma:g}, so the proof's condition 5.11 "
        + ("holds" if pub.lyapunov_condition else "fails")
        + ("" if ok else "; thesis-error (false claim): the stated equality fails")
    )


def _judge_actual_sliding(printed, ours, runs: Runs) -> Verdict:
    pub = runs.published
    act = pub.actual_sliding_eigenvalues
    act_max = float(np.max(act.real))
    return ("thesis-error" if not pub.actual_sliding_hurwitz else "match"), (
        f"d2 = {FICTITIOUS_GAIN:g} eps x3 is a known function of the state, so the "
        "true dynamics on s = 0 are the zero dynamics of 5.18, not E1' = A_n1 E1; "
        f"linearised at 0 their eigenvalues [re, im] are the roots of {_poly_text(act)}: "
        + (
            f"thesis-error (unstable loop): max Re = {act_max:.4g} >= 0; the text claims stability"
            if not pub.actual_sliding_hurwitz
            else f"stable (max Re = {act_max:.4g} < 0), as the text claims"
        )
    )


def _judge_d2_bound(printed: str, ours: float, runs: Runs) -> Verdict:
    """|d2| <= 2.2 ||E1|| (l. 6174), judged on the grid's supremum."""
    ok = ours <= float(printed)
    return ("match" if ok else "thesis-error"), (
        f"claim: |d2| <= {printed} ||E1||; ours: max of |d2| / ||E1|| over x1 in "
        f"[{-_D2_GRID_X1:g}, {_D2_GRID_X1:g}], x3 in [{-_D2_GRID_X3:.4g}, {_D2_GRID_X3:.4g}] "
        f"(x2 = 0 maximises it, x4 does not enter) is {ours:.4g} "
        + ("<=" if ok else ">")
        + f" {printed}, so the claim "
        + ("holds" if ok else "fails (thesis-error, false claim)")
        + f" (the sharp value, approached as x -> 0, is {_local_d2_ratio(runs.form):.4g})"
    )


def _judge_df1dx3_bound(printed: float, ours: float, runs: Runs) -> Verdict:
    """|df1/dx3| < 12 eps (eq. 5.19), judged as the non-strict '<=' to rounding."""
    k3 = int(np.argmax(runs.df1dx3))
    ok = ours <= printed + 1e-12  # 1e-12: rounding of eps (cos x3 - kappa)
    return ("match" if ok else "thesis-error"), (
        f"claim: |df1/dx3| = eps |cos x3 - {FICTITIOUS_GAIN:g}| < "
        f"{DF1DX3_BOUND_FACTOR:g} eps = {printed:g}; ours: the max over x3 in "
        f"[0, {_DF1DX3_GRID[-1]:.4g}] ({len(_DF1DX3_GRID)} points) is {ours:.6g}, at x3 = "
        f"{_DF1DX3_GRID[k3]:.4g}; judged as the non-strict '<=' (to 1e-12, rounding), which "
        + ("holds" if ok else "fails (thesis-error, false claim)")
        + ("; the text's strict '<' fails at that x3" if ok and ours >= printed - 1e-12 else "")
    )


def _judge_switching_gain(printed: float, ours: float, runs: Runs) -> Verdict:
    """The printed constant M against the text's own M(x0), and whether its run slides."""
    sl, no_sliding = runs.sliding, runs.no_sliding
    if printed >= ours:
        status = "match"
    else:
        status = "thesis-error" if no_sliding else "mismatch"
    return status, (
        "the text's own M = (c1 d1 + c2 d2 + c3 beta1 d1 + c3 beta2 d2) ||E1|| + "
        f"beta3 d3 + rho (5.6) at Table 5.1's state is {ours:.4g}; the printed constant "
        f"M = {printed:g} is "
        + ("not below it" if printed >= ours else "below it")
        + f", and with it max |s| over t >= {sl['t_late']:g} s is {sl['s_late']:.3g} "
        + (">" if no_sliding else "<=")
        + f" |s(0)| = {sl['s0']:.3g} (s crosses 0 {sl['crossings']} times): "
        + ("no sliding mode is reached" if no_sliding else "s is attracted")
        + " (criterion: thesis-error when M is below the text's gain and |s| grows)"
        + (
            "; thesis-error (premise fails): M is below the gain of the text's own 5.6"
            if status == "thesis-error"
            else ""
        )
    )


def _judge_input_map(printed: float, ours: float, runs: Runs) -> Verdict:
    """The printed map against the derived one: x4' - u is zero to rounding for the right
    map; the printed one is x4' as a function of v."""
    u, eps = _INPUT_MAP_U, runs.tora.epsilon
    res_ours = runs.x4_dot(input_map(runs.x0, u, eps)) - u
    inverse_err = printed_input_map(runs.x0, u, eps) - runs.x4_dot(u)
    if abs(ours) <= _INPUT_MAP_TOL:
        status = "match"
    else:
        status = "thesis-error" if abs(res_ours) <= _INPUT_MAP_TOL else "mismatch"
    return status, (
        f"x4' - u (should be 0) at Table 5.1's state with u = {u:g} when v is "
        f"computed by the map printed with 5.18 (l. 6120-6124): {ours:.4g}; with "
        "the derived map v = (1 - eps^2 cos^2 x3) u - eps cos x3 (x1 - (1 + x4^2) eps "
        "sin x3) it is "
        f"{res_ours:.1e} (criterion: zero to {_INPUT_MAP_TOL:g}, rounding). The printed "
        + (
            f"map is the inverse map (x4' from v: it differs from the plant's x4' at v = "
            f"{u:g} by {inverse_err:.1e})"
            if abs(inverse_err) <= _INPUT_MAP_TOL
            else "map is not the inverse map either"
        )
        + (
            "; thesis-error (wrong equation solved): the printed map does not give x4' = u"
            if status == "thesis-error"
            else ""
        )
    )


def _judge_z1_final(variant: str, printed: float, ours: float, runs: Runs) -> Verdict:
    what = (
        f"z1({FIGURE_DURATION:g} s), {_LABELS[variant]}; the text: 'successfully stabilizes'; "
        "tolerance = one z1 tick. No controller can do better than |x1| amplitude "
        ">= 1 - eps t (x1'' + x1 = eps sin x3)"
    )
    evidence = runs.diverge if variant == "published" else ""
    return _figure_verdict((printed, _TICK["z1"]), ours, what, evidence=evidence)


def _judge_z1_min(variant: str, printed: float, ours: float, runs: Runs) -> Verdict:
    """x1'' + x1 = eps sin x3 from x1(0) = X0[0], x2(0) = 0 gives x1(pi) <= -x1(0) + 2 eps,
    so z1(pi) = x1 - eps sin x3 <= -x1(0) + 3 eps whatever v is."""
    x1_0 = runs.x0[0]
    z1_bound = -x1_0 + 3.0 * runs.tora.epsilon
    z1_low = FIGURE_AXES["fig5.3"]["z1"][0]
    z1_pi = float(runs.rollouts[variant].signal("z1")[round(math.pi / CONTROL_DT)])
    impossible = ""
    if z1_bound < z1_low and z1_pi <= z1_bound:
        impossible = (
            "thesis-error (impossible for any control): "
            f"from Table 5.1's state any v gives z1(pi) <= -{x1_0:g} + 3 eps = "
            f"{z1_bound:g} < {z1_low:g} (x1'' + x1 = eps sin x3; ours "
            f"z1(pi) = {z1_pi:.4g}), so no response can stay above the lowest tick"
        )
    what = (
        f"min z1 on [0, {FIGURE_DURATION:g}] s, {_LABELS[variant]}; the lowest z1 tick is "
        f"{z1_low:g}"
    )
    return _figure_verdict(_last_tick("fig5.3", "z1", "bottom"), ours, what, evidence=impossible)


def _judge_near_end(
    variant: str, fig: str, signal: str, end: str, printed: float, ours: float, runs: Runs
) -> Verdict:
    """An extreme of ``signal`` between the two ticks at the ``end`` of its axis."""
    what = (
        f"{'max' if end == 'top' else 'min'} {signal}, {_LABELS[variant]}; between the {end} "
        f"two {signal} ticks"
    )
    return _figure_verdict(_last_tick(fig, signal, end), ours, what)


def _judge_text_gain(printed: float, ours: float, runs: Runs) -> Verdict:
    """The printed c with the text's own M(x): the sliding mode is reached, and the state
    does not converge."""
    r, tg = runs.rollouts["text_gain"], runs.text_gain
    s = np.abs(r.signal("s"))
    k = int(np.argmax(s < 0.05))
    what = (
        f"z1({FIGURE_DURATION:g} s) with the printed c and the text's own M(x) of 5.6 "
        f"instead of M = {TABLE_5_2['M']:g}: the sliding mode is reached at t = "
        f"{r.t[k]:.3g} s and |s| <= {float(np.max(s[k:])):.2g} after, yet the state does "
        "not converge"
    )
    evidence = (
        "thesis-error (unstable loop): the true sliding dynamics of the printed c are "
        "unstable "
        f"(max Re = {float(np.max(tg.actual_sliding_eigenvalues.real)):.4g} > 0, "
        "sec5.2.3.actual_sliding.eigenvalues)."
        if not tg.actual_sliding_hurwitz
        else ""
    )
    return _figure_verdict((printed, _TICK["z1"]), ours, what, evidence=evidence)


def _key(variant: str, fig: str, name: str) -> str:
    """The key of a figure row: ``<fig>.<name>`` for the published run, else
    ``<fig>.<variant>.<name>``."""
    return f"{fig}.{name}" if variant == "published" else f"{fig}.{variant}.{name}"


ROWS: tuple[Row, ...] = (
    Row("table5.1.epsilon", TABLE_5_1_EPSILON, "Table 5.1, l. 6178", _epsilon, _judge_epsilon),
    Row("table5.2.c", TABLE_5_2["c"], "Table 5.2, l. 6196-6200", _not_recomputed, _judge_surface),
    Row(
        "sec5.2.3.A_n1.eigenvalues",
        None,
        "l. 5895-5905, Table 5.2",
        partial(_published_roots, "eigenvalues"),
        _judge_hurwitz,
    ),
    Row(
        "sec5.2.3.lambda_left",
        D2_BOUND,  # gamma = d2
        "l. 5897, l. 6174",
        partial(_published, "lambda_left"),
        _judge_text_condition,
    ),
    Row(
        "sec5.2.3.lyapunov_margin",
        None,
        "eq. 5.11, l. 5985-6001",
        partial(_published, "lyapunov_margin"),
        _judge_lyapunov_margin,
    ),
    Row(
        "sec5.2.3.actual_sliding.eigenvalues",
        None,
        "l. 5970-6000, l. 6160-6195",
        partial(_published_roots, "actual_sliding_eigenvalues"),
        _judge_actual_sliding,
    ),
    Row("sec5.2.3.d2_bound", D2_BOUND, "l. 6166-6174", _d2_ratio, _judge_d2_bound),
    Row(
        "eq5.19.df1dx3_bound",
        DF1DX3_BOUND_FACTOR * ToraParameters().epsilon,  # 12 eps
        "eq. 5.19, l. 6151-6166",
        _df1dx3_max,
        _judge_df1dx3_bound,
    ),
    Row(
        "table5.2.M",
        TABLE_5_2["M"],
        "Table 5.2, eq. 5.6, l. 5925",
        _text_gain_at_x0,
        _judge_switching_gain,
    ),
    Row("eq5.18.input_map", 0.0, "l. 6120-6124", _input_map_residual, _judge_input_map),
    # Figs 5.3-5.4 of the published run and the corrected variant's (keys <fig>.corrected.*).
    *(
        row
        for variant in _LABELS
        for row in (
            Row(
                _key(variant, "fig5.3", "z1_final"),
                0.0,  # the claim: stabilised
                "Fig. 5.3, l. 6205-6220",
                partial(_z1_final, variant),
                partial(_judge_z1_final, variant),
            ),
            Row(
                _key(variant, "fig5.3", "z1_min"),
                _last_tick("fig5.3", "z1", "bottom")[0],
                "Fig. 5.3",
                partial(_extreme, variant, "z1", "bottom"),
                partial(_judge_z1_min, variant),
            ),
            *(
                Row(
                    _key(variant, fig, f"{signal}_{'max' if end == 'top' else 'min'}"),
                    _last_tick(fig, signal, end)[0],
                    source,
                    partial(_extreme, variant, signal, end),
                    partial(_judge_near_end, variant, fig, signal, end),
                )
                for fig, signal, end, source in (
                    ("fig5.3", "theta1", "top", "Fig. 5.3"),
                    ("fig5.3", "theta1", "bottom", "Fig. 5.3"),
                    ("fig5.4", "v", "top", "Fig. 5.4, l. 6222-6240"),
                    ("fig5.4", "v", "bottom", "Fig. 5.4"),
                )
            ),
        )
    ),
    Row(
        _key("text_gain", "fig5.3", "z1_final"),
        0.0,
        "Fig. 5.3, eq. 5.6",
        partial(_z1_final, "text_gain"),
        _judge_text_gain,
    ),
)


def entries() -> list[Entry]:
    return evaluate(ROWS, runs())
