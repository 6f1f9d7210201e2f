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
   state s never reaches zero and the loop oscillates with a growing amplitude (z1(10) =
   -1.40). With the text's M(x) the sliding mode is reached, and the state still does not
   converge (finding 1).
4. The printed input map below 5.18 is the inverse map (u in terms of v, l. 6127).

Control period: the text gives none; 1 ms (``CONTROL_DT``), RK4 with one substep per period.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from osmc.controllers.cascade_sliding_mode import CascadeSlidingModeControl
from osmc.design.cascade import (
    CascadeSMCDesign,
    DisturbanceBounds,
    cascade_smc_design,
    companion_from_poles,
    error_variables,
    surface_for_sliding_poles,
)
from osmc.metrics import final_value
from osmc.published import Entry, judge_figure, judge_printed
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
    "TABLE_5_1_X0",
    "TABLE_5_2",
    "VARIANTS",
    "controller",
    "design",
    "entries",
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
    return DisturbanceBounds(
        d2=float(D2_BOUND),
        beta1=abs(form.jacobians((0.0, 0.0, 0.0, 0.0))[0][0][0]),
        beta_u=DF1DX3_BOUND_FACTOR * form.eps,
        beta_e4_2=1.0 if corrected else 0.0,
    )


@cache
def design(variant: str = "published", params: ToraParameters | None = None) -> CascadeSMCDesign:
    """The frozen design of one of ``VARIANTS`` (on ``params``, default Table 5.1; the MuJoCo
    scenarios pass the parameters read from the compiled MJCF)."""
    form = _form(params)
    common = {"samples": _design_samples(params), "x3_box": [2.0 * math.pi]}
    t = TABLE_5_2
    if variant == "published":
        return cascade_smc_design(
            form,
            t["c"],
            lam=t["lam"],
            rho=t["rho"],
            M=t["M"],
            bounds=text_bounds(params=params),
            **common,
        )
    if variant == "text_gain":
        return cascade_smc_design(
            form,
            t["c"],
            lam=t["lam"],
            rho=t["rho"],
            M=None,
            bounds=text_bounds(params=params),
            **common,
        )
    if variant == "corrected":
        c = surface_for_sliding_poles(form, CORRECTED_POLES)
        return cascade_smc_design(
            form,
            c,
            lam=t["lam"],
            rho=t["rho"],
            M=None,
            bounds=text_bounds(corrected=True, params=params),
            sliding_check="actual",
            **common,
        )
    raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")


def controller(
    variant: str = "published", params: ToraParameters | None = None
) -> CascadeSlidingModeControl:
    """The cascade SMC of ``variant`` acting on the TORA's own state, output v."""
    params = params or ToraParameters()
    return CascadeSlidingModeControl(
        design(variant, params), _form(params), ToraTransformation(params), input_names=("v",)
    )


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


def _fig(key, reading, ours, tol, what, source, *, fail_status="mismatch", why="") -> Entry:
    ok = judge_figure(reading, ours, abs_tol=tol)
    return Entry(
        key=key,
        printed=float(reading),
        ours=float(ours),
        status="figure-only" if ok else fail_status,
        reason=(
            f"{what}; reading {reading:g} +- {tol:g} (read from the plot's axis ticks, the only "
            f"content of the figure in the reference text); "
            + ("ours lies within it" if ok else f"ours lies outside it. {why}")
        ),
        source=source,
    )


def _design_entries() -> list[Entry]:
    pub = design("published")
    eps = ToraParameters().epsilon
    out = [
        Entry(
            key="table5.1.epsilon",
            printed=float(TABLE_5_1_EPSILON),
            ours=eps,
            status="match" if judge_printed(TABLE_5_1_EPSILON, eps) else "mismatch",
            reason="eps = m e / sqrt((I + m e^2)(M_p + m)) from the SPEC's masses "
            "(1 kg, 1 N/m, 1 kg m^2, 0.1 kg m)",
            source="Table 5.1, l. 6178",
        )
    ]
    c = companion_from_poles((-3.0, complex(-2.5, 1.0), complex(-2.5, -1.0)))
    ok = judge_printed(["21.75", "22.25", "8"], c)
    out.append(
        Entry(
            key="table5.2.c",
            printed=list(TABLE_5_2["c"]),
            ours=list(c),
            status="not-reproducible",
            reason="the text states no poles or criterion fixing c (only A_n1 Hurwitz and "
            "gamma < lambda_left); the printed c place the poles of A_n1 exactly at -3, "
            "-2.5 +- 1j, and c recomputed from those inferred poles "
            + ("equals the printed values" if ok else "differs"),
            source="Table 5.2, l. 6196-6200",
        )
    )
    out.append(
        Entry(
            key="sec5.2.3.A_n1.eigenvalues",
            printed=None,
            ours=_cplx(pub.eigenvalues),
            status="match" if np.all(pub.eigenvalues.real < 0) else "thesis-error",
            reason="the text requires A_n1 Hurwitz (l. 5900); with the printed c its "
            "eigenvalues [re, im] are as listed: Hurwitz",
            source="l. 5895-5905, Table 5.2",
        )
    )
    out.append(
        Entry(
            key="sec5.2.3.lambda_left",
            printed=float(D2_BOUND),
            ours=pub.lambda_left,
            status="match" if pub.text_condition else "mismatch",
            reason=f"the text's condition gamma = {pub.gamma:g} < lambda_left(-A_n1) "
            f"({'holds' if pub.text_condition else 'fails'}: lambda_left = "
            f"{pub.lambda_left:.6g}); printed is gamma",
            source="l. 5905, l. 6190",
        )
    )
    out.append(
        Entry(
            key="sec5.2.3.lyapunov_margin",
            printed=pub.lambda_left,
            ours=pub.lyapunov_margin,
            status="thesis-error",
            reason="the text claims lambda_min(Q)/(2 lambda_max(P)) = lambda_left(-A_n1) for "
            "Q = I (l. 5993); true only for a normal A_n1: for the companion matrix it is "
            f"{pub.lyapunov_margin:.4g} (P from the Lyapunov equation), below gamma = "
            f"{pub.gamma:g}, so the proof's condition 5.11 fails",
            source="eq. 5.11, l. 5985-5995",
        )
    )
    act = pub.actual_sliding_eigenvalues
    out.append(
        Entry(
            key="sec5.2.3.actual_sliding.eigenvalues",
            printed=None,
            ours=_cplx(act),
            status="thesis-error" if not pub.actual_sliding_hurwitz else "match",
            reason="d2 = 11 eps x3 is a known function of the state, so the true dynamics on "
            "s = 0 are the zero dynamics of 5.18, not E1' = A_n1 E1; linearised at 0 their "
            "eigenvalues [re, im] are the roots of s^3 + 8 s^2 - 1.125 s + 6.625: unstable "
            "(max Re = " + f"{float(np.max(act.real)):.4g}); the text claims stability",
            source="l. 5970-6000, l. 6160-6195",
        )
    )
    # |d2| <= 2.2 ||E1|| (l. 6190): the supremum of |d2| / ||E1|| over a grid of states.
    form = _form()
    worst = 0.0
    for x1 in np.linspace(-3.0, 3.0, 25):
        for x3 in np.linspace(-2.0 * math.pi, 2.0 * math.pi, 201):
            x = (float(x1), 0.0, float(x3), 0.0)
            e1, e2, e3, _ = error_variables(form, x)
            nE = math.sqrt(e1[0] ** 2 + e2[0] ** 2 + e3[0] ** 2)
            if nE > 1e-9:
                worst = max(worst, abs(form.known_disturbance(x)[1][0]) / nE)
    out.append(
        Entry(
            key="sec5.2.3.d2_bound",
            printed=float(D2_BOUND),
            ours=worst,
            status="match" if worst <= float(D2_BOUND) else "thesis-error",
            reason="printed: the bound |d2| <= 2.2 ||e||; ours: max of |d2| / ||E1|| over "
            "x1 in [-3, 3], x3 in [-2 pi, 2 pi] (x2 = 0 maximises it); the bound holds "
            "(the sharp local value is 1.1 sqrt(2) = 1.556)",
            source="l. 6186-6192",
        )
    )
    j3max = max(
        abs(form.jacobians((0.0, 0.0, float(x3), 0.0))[2][0][0])
        for x3 in np.linspace(0.0, 2.0 * math.pi, 721)
    )
    out.append(
        Entry(
            key="eq5.19.df1dx3_bound",
            printed=DF1DX3_BOUND_FACTOR * eps,
            ours=j3max,
            status="match" if j3max <= DF1DX3_BOUND_FACTOR * eps + 1e-12 else "thesis-error",
            reason="|df1/dx3| = eps |cos x3 - 11| <= 12 eps; the maximum is attained at "
            "x3 = pi, so the text's strict '<' is a '<='",
            source="eq. 5.19, l. 6184-6188",
        )
    )
    tg = design("text_gain")
    x0 = to_cascade(TABLE_5_1_X0, eps)
    e1, e2, e3, _ = error_variables(form, x0)
    M_x0 = tg.M_const + tg.M_E * math.sqrt(e1[0] ** 2 + e2[0] ** 2 + e3[0] ** 2)
    out.append(
        Entry(
            key="table5.2.M",
            printed=TABLE_5_2["M"],
            ours=M_x0,
            status="thesis-error",
            reason="the text's own M = (c1 d1 + c2 d2 + c3 beta1 d1 + c3 beta2 d2) ||E1|| + "
            "beta3 d3 + rho (5.6) at Table 5.1's state; the printed constant M = 5 is far "
            "below it, and with it s never reaches 0 from that state (see fig5.3 entries)",
            source="Table 5.2, eq. 5.6, l. 5925",
        )
    )
    # Printed input map: theta1'' - u when v is computed by the printed formula.
    plant = ToraPlant(ToraParameters())
    u = 1.0
    v_printed = printed_input_map(x0, u, eps)
    v_ours = input_map(x0, u, eps)

    def acc(v: float) -> float:
        return float(plant.f(0.0, np.array(TABLE_5_1_X0), np.array([v]), np.zeros(2))[3])

    out.append(
        Entry(
            key="eq5.18.input_map",
            printed=0.0,
            ours=acc(v_printed) - u,
            status="thesis-error",
            reason="x4' - u (should be 0) at Table 5.1's state with u = 1 when v is computed "
            "by the map printed below 5.18; it is the inverse map (u from v). With the "
            f"derived map v = (1 - eps^2 cos^2 x3) u - eps cos x3 (x1 - (1 + x4^2) eps sin "
            f"x3) the residual is {acc(v_ours) - u:.1e}",
            source="l. 6127-6130",
        )
    )
    return out


def _figure_entries() -> list[Entry]:
    out: list[Entry] = []
    why_diverge = (
        "The printed design cannot converge: its true sliding dynamics are unstable "
        "(sec5.2.3.actual_sliding.eigenvalues) and M = 5 does not even reach s = 0."
    )
    for variant, stem in (("published", "fig5.3"), ("corrected", "fig5.3.corrected")):
        r = rollout(variant, FIGURE_DURATION)
        label = "Table 5.2 as printed" if variant == "published" else "corrected design"
        fail = "thesis-error" if variant == "published" else "mismatch"
        z1, th = r.signal("z1"), r.signal("theta1")
        out += [
            _fig(
                f"{stem}.z1_final",
                0.0,
                final_value(r, "z1"),
                0.5,
                f"z1(10 s), {label}; the text: 'successfully stabilizes'; tolerance = one "
                "z1 tick (0.5 m). No controller can do better than |x1| amplitude >= "
                "1 - eps t (x1'' + x1 = eps sin x3)",
                "Fig. 5.3, l. 6205-6220",
                fail_status=fail,
                why=why_diverge if variant == "published" else "",
            ),
            _fig(
                f"{stem}.z1_min",
                -0.25,
                float(np.min(z1)),
                0.25,
                f"min z1 on [0, 10] s, {label}; the lowest z1 tick is -0.5. From Table 5.1's "
                "state any v gives z1(pi) <= -1 + 3 eps = -0.7 (x1'' + x1 = eps sin x3), so a "
                "correct response must go below that tick",
                "Fig. 5.3",
                fail_status=fail,
            ),
            _fig(
                f"{stem}.theta1_max",
                3.0,
                float(np.max(th)),
                1.0,
                f"max theta1, {label}; axis (2, 4] rad",
                "Fig. 5.3",
            ),
            _fig(
                f"{stem}.theta1_min",
                -3.0,
                float(np.min(th)),
                1.0,
                f"min theta1, {label}; axis [-4, -2) rad",
                "Fig. 5.3",
            ),
        ]
        fstem = "fig5.4" if variant == "published" else "fig5.4.corrected"
        v = r.signal("v")
        out += [
            _fig(
                f"{fstem}.v_max",
                35.0,
                float(np.max(v)),
                5.0,
                f"max v, {label}; top tick 40, so the peak is in (30, 40]",
                "Fig. 5.4, l. 6222-6240",
            ),
            _fig(
                f"{fstem}.v_min",
                -45.0,
                float(np.min(v)),
                5.0,
                f"min v, {label}; bottom tick -50, so the trough is in [-50, -40)",
                "Fig. 5.4",
            ),
        ]
    r = rollout("text_gain", FIGURE_DURATION)
    s = np.abs(r.signal("s"))
    k = int(np.argmax(s < 0.05))
    out.append(
        _fig(
            "fig5.3.text_gain.z1_final",
            0.0,
            final_value(r, "z1"),
            0.5,
            "z1(10 s) with the printed c and the text's own M(x) of 5.6 instead of M = 5: the "
            f"sliding mode is reached at t = {r.t[k]:.3g} s and |s| <= "
            f"{float(np.max(s[k:])):.2g} after, yet the state does not converge",
            "Fig. 5.3, eq. 5.6",
            fail_status="thesis-error",
            why="The true sliding dynamics of the printed c are unstable "
            "(sec5.2.3.actual_sliding.eigenvalues).",
        )
    )
    return out


def entries() -> list[Entry]:
    return _design_entries() + _figure_entries()
