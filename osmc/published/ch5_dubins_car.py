"""Chapter 5, the Dubins car (§5.3.3, l. 6949-7045): Table 5.5 and Figs 5.11-5.14.

The example: the two-stage chained-form SMC of eqs 5.37-5.48 with the parameters of
Table 5.5 on the car of eq. 5.36 (l = 1 m) from (x, y, theta, phi)(0) = (3, 1, 0, 0), for
the 8 s the figures show. The text claims the car is stabilised (l. 6949-6966, §5.4).

The extracted text holds the figures' axis tick labels but not their curves, so the only
readings possible are the axis extents and the values the claim implies (every state at 0
at t = 8 s). What the text does not give, and this module chooses:

- the control period: 1 ms (zero-order hold of (v1, v2), RK4 with one 1 ms step);
- epsilon of eq. 5.48: 0.01 (:data:`DEAD_ZONE`);
- the law as printed (no regularisation of the negative powers) for the published run; the
  corrected variant floors them (see :mod:`osmc.design.chained_form`).

Finding: the claim does not hold for Table 5.5. With u1 = -1 held, the ideal sliding
motion from x(0) needs 3.487 s to bring x2..x4 to zero (reaching s2 = 0 in 1/3 s, s1 = 0 at
2.669 s, x4 = 0 at 3.487 s), more than Delta = 2 s; after the switch at t = 2 s the surfaces
jump (s1 0.864, s2 1.621) and the second interval ends at T = 4 s with the ideal chained
state (3, 0.157, -0.283, 0.170), far from zero. Stage 2 then has only x1(T) = 3 of travel
(u1 = -k x1, the integral of |u1| is x1(T)), and its u2, switched by the sign of u1 and off
in the dead zone, leaves the car at y = 0.065 m, theta = 0.18 rad, phi = 0.25 rad at 8 s.
The sampled runs approach the ideal motion as the period shrinks (within M control_dt at
1 ms and 0.1 ms), and the 10 ms and 1 ms runs, with epsilon from 0.001 to 0.1, all end
with |x(8 s)| > 0.3: the failure is the design's, not the simulation's.

Corrected variant ("single interval"): the remark after eq. 5.46 says the states converge
within Delta "if Delta is large enough". Keeping every Table 5.5 gain and T = 4 s but not
switching u1 inside the first stage (Delta = T, allowed since 3.487 s < 4 s) and flooring
the negative powers for the 1 ms period, the car reaches the origin to within M control_dt.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np

from osmc.controllers.chained_form_sliding_mode import (
    ChainedFormSlidingModeControl,
    InChainedCoordinates,
)
from osmc.design.chained_form import (
    ChainedFormSmcDesign,
    chained_form_smc_design,
    first_stage_convergence_time,
    ideal_first_stage,
    single_interval_design,
)
from osmc.parameters import Parameter, defaults, initial_state, state_parameters
from osmc.published import Entry, judge_interval, judge_printed
from osmc.rollout import Rollout
from osmc.simulate import simulate
from osmc.systems.dubins_car import DubinsCar, DubinsCarChainedTransform, DubinsCarParameters

__all__ = [
    "CAR",
    "CONTROL_DT",
    "DEAD_ZONE",
    "DURATION",
    "FIGURES",
    "FIGURE_AXES",
    "TABLE_5_5",
    "VARIANTS",
    "X0",
    "controller_factory",
    "design",
    "entries",
    "example_rollout",
    "parameters",
]

# Table 5.5 (l. 6924-6932): Delta = 2, T = 4, p1 = 3, q1 = 5, p2 = 3, q2 = 5, c1 = 1,
# c2 = 1, M = 3, k = 2.
TABLE_5_5 = {
    "switching_interval": 2.0,
    "first_stage_duration": 4.0,
    "p1": 3,
    "q1": 5,
    "p2": 3,
    "q2": 5,
    "c1": 1.0,
    "c2": 1.0,
    "switching_gain": 3.0,
    "second_stage_gain": 2.0,
}
# Epsilon of eq. 5.48: "a small positive number" (l. 6947), not in Table 5.5: our choice.
DEAD_ZONE = 0.01
# (x, y, theta, phi)(0) = (3, 1, 0, 0) (m, m, rad, rad), l. 6956-6958.
X0 = (3.0, 1.0, 0.0, 0.0)
# l = 1 (l. 6953).
CAR = DubinsCarParameters(wheelbase=1.0)
# Not given: our control period (s).
CONTROL_DT = 1e-3
# The figures' time axes run to 8 s (l. 6985, 7006, 7044).
DURATION = 8.0


# The two runs of §5.3.3: the law as printed with Table 5.5, and the corrected variant.
VARIANTS = ("published", "single_interval")
# The figures of each run.
FIGURES = {v: ("fig5.11", "fig5.12", "fig5.13", "fig5.14") for v in VARIANTS}
# The printed y axes (lo, hi) of each figure, by signal (Fig. 5.13: x on the horizontal axis
# and y on the vertical one), and (_TICKS) the tick spacing the readings use.
FIGURE_AXES: dict[str, dict[str, tuple[float, float]]] = {
    "fig5.11": {n: (-1.0, 3.0) for n in ("x", "y", "theta", "phi")},  # l. 6968-6986
    "fig5.12": {"v1": (-6.0, 2.0), "v2": (-10.0, 10.0)},  # l. 6988-6996, 6998-7006
    "fig5.13": {"x": (0.0, 3.0), "y": (-0.2, 1.2)},  # l. 7024, 7009-7023
    "fig5.14": {"s1": (-0.2, 1.2), "s2": (-0.2, 1.2)},  # l. 7028-7045
}
_TICKS = {"fig5.12": {"v1": 2.0, "v2": 5.0}}  # tick labels 2, -2, -4, -6; 10, -5, -10

_STATES = DubinsCar.state_names
# Table 5.5 entries a user varies: parameter name -> chained_form_smc_design argument.
_TABLE = {
    "M": ("switching_gain", "", "switching gain of the first stage"),
    "k": ("second_stage_gain", "", "gain of the second stage"),
    "T": ("first_stage_duration", "s", "duration of the first stage"),
    "c1": ("c1", "", "surface coefficient c1"),
    "c2": ("c2", "", "surface coefficient c2"),
}


def parameters(variant: str) -> dict[str, Parameter]:
    """x0, duration, control_dt, the Table 5.5 gains, epsilon of eq. 5.48 and, for the
    published variant, the switching interval Delta (the single-interval one has Delta = T)."""
    out = {
        **state_parameters(_STATES, X0, ("m", "m", "rad", "rad")),
        "duration": Parameter(DURATION, "s", "simulated time"),
        "control_dt": Parameter(
            CONTROL_DT, "s", "control period (the single-interval floors follow it)"
        ),
        **{
            name: Parameter(float(TABLE_5_5[key]), unit, what)
            for name, (key, unit, what) in _TABLE.items()
        },
        "epsilon": Parameter(DEAD_ZONE, "", "epsilon of eq. 5.48"),
    }
    if variant == "published":
        out["Delta"] = Parameter(
            float(TABLE_5_5["switching_interval"]), "s", "switching interval of u1"
        )
    return out


def design(
    variant: str,
    car: DubinsCarParameters = CAR,
    params: Mapping[str, float] | None = None,
) -> ChainedFormSmcDesign:
    """The design of ``variant`` (one of VARIANTS) for the car ``car`` with the values
    ``params`` of :func:`parameters` (default: the published ones): ``"published"`` is
    Table 5.5 as printed (no floors), ``"single_interval"`` has Delta = T and the negative
    powers floored for the control period (its convergence check from x0 uses ``car``)."""
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; valid variants: {', '.join(VARIANTS)}")
    params = defaults(parameters(variant)) if params is None else params
    table = {**TABLE_5_5, **{key: params[name] for name, (key, _, _) in _TABLE.items()}}
    if variant == "published":
        table["switching_interval"] = params["Delta"]
        return chained_form_smc_design(**table, dead_zone=params["epsilon"])
    base = chained_form_smc_design(
        **table, dead_zone=params["epsilon"], control_dt=params["control_dt"]
    )
    z0 = DubinsCarChainedTransform(car).to_chained(initial_state(params, _STATES))
    return single_interval_design(base, z0)


def _law(designed: ChainedFormSmcDesign, car: DubinsCarParameters) -> InChainedCoordinates:
    """The chained-form SMC of ``designed`` on the car ``car`` (the wheelbase enters the
    chained-form transformation and the input change)."""
    return InChainedCoordinates(
        ChainedFormSlidingModeControl(designed), DubinsCarChainedTransform(car)
    )


def controller_factory(
    variant: str, plant: DubinsCar, params: Mapping[str, float]
) -> Callable[[], InChainedCoordinates]:
    """Fresh §5.3.3 controllers of ``variant`` for the reduced ``plant`` with the values
    ``params`` of :func:`parameters`, designed once."""
    designed = design(variant, plant.parameters, params)
    return lambda: _law(designed, plant.parameters)


def example_rollout(
    design: ChainedFormSmcDesign,
    *,
    control_dt: float = CONTROL_DT,
    duration: float = DURATION,
    x0=X0,
) -> Rollout:
    """The §5.3.3 closed loop on the car of eq. 5.36 (analytic backend)."""
    return simulate(DubinsCar(CAR), _law(design, CAR), x0, duration=duration, control_dt=control_dt)


def _stage_switch_time(r: Rollout) -> float:
    stage = r.signal("stage")
    return float(r.t_control[int(np.argmax(stage == 2.0))])


def _judge_all(values, lo: float, hi: float, *, fail_status: str = "mismatch") -> str:
    """:func:`judge_interval` on each value: ``figure-only`` when all lie in [lo, hi]."""
    statuses = {judge_interval(v, lo, hi, fail_status=fail_status) for v in values}
    return "figure-only" if statuses == {"figure-only"} else fail_status


def _above(lo: float) -> float:
    """The open lower end of a reading '(lo, ...]' as a closed one for judge_interval."""
    return math.nextafter(lo, math.inf)


def _stabilised_band(design: ChainedFormSmcDesign, r: Rollout) -> tuple[float, float]:
    """(x1(T), band): the band a stabilised sampled run ends in at DURATION, M control_dt
    (stage 1's sampled surfaces) plus |x1(T)| exp(-k (DURATION - T)) (stage 2's u1 = -k x1),
    the bound the corrected variant meets (see the tests)."""
    x1_t = float(r.x[round(design.first_stage_duration / CONTROL_DT), 0])
    band = design.switching_gain * CONTROL_DT + abs(x1_t) * math.exp(
        -design.second_stage_gain * (DURATION - design.first_stage_duration)
    )
    return x1_t, band


def entries() -> list[Entry]:
    published = design("published")
    delta, t_stage = published.switching_interval, published.first_stage_duration
    transform = DubinsCarChainedTransform(CAR)
    z0 = transform.to_chained(X0)
    t_c = first_stage_convergence_time(published, z0)
    ideal = ideal_first_stage(published, z0)
    z_t = ideal[-1].z_end
    sigma0 = ideal[0].sigma  # u1 of the first interval
    r = example_rollout(published)
    final = r.x[-1]
    norm = float(np.linalg.norm(final))
    x1_t, band = _stabilised_band(published, r)
    # A coarser period, to show the failure is not the sampling's (cheap: 800 steps).
    coarse_dt = 10.0 * CONTROL_DT
    norm_coarse = float(np.linalg.norm(example_rollout(published, control_dt=coarse_dt).x[-1]))
    # The design's premise fails (stage 1 cannot converge within Delta): evidence that a
    # figure showing the converged run is not the printed design's.
    premise_fails = t_c > delta
    claim_fail = "thesis-error" if premise_fails else "mismatch"
    # The substantive kind a thesis-error row of the converged-run claim names.
    diverges = "thesis-error (does not converge): "
    evidence = (
        f"the ideal sliding motion with u1 = {sigma0:g} needs {t_c:.4g} s "
        + (">" if premise_fails else "<=")
        + f" Delta = {delta:g} s to zero x2..x4, and ends stage 1 at z(T) = ({z_t[0]:.4g}, "
        f"{z_t[1]:.4g}, {z_t[2]:.4g}, {z_t[3]:.4g}), which the sampled law approaches as the "
        f"period shrinks; stage 2 has only x1(T) = {x1_t:.4g} of travel (u1 = -k x1); a "
        f"{coarse_dt * 1e3:g} ms run ends at |x(8 s)| = {norm_coarse:.3g} "
        f"({CONTROL_DT * 1e3:g} ms: {norm:.3g})"
    )

    def tolerance(unit: str) -> str:
        return (
            f"tolerance M control_dt + |x1(T)| exp(-k ({DURATION:g} - T)) = {band:.3g}"
            f"{' ' + unit if unit else ''}, the band a stabilised sampled run ends in"
        )

    src_fig11 = "Fig. 5.11, l. 6970-6986; claim l. 6949-6966"
    out: list[Entry] = []

    t_switch = _stage_switch_time(r)
    out.append(
        Entry(
            key="table5.5.T.stage_switch",
            printed=4.0,
            ours=t_switch,
            status="match" if judge_printed("4", t_switch) else "mismatch",
            reason=f"first control instant of stage 2 in the {CONTROL_DT * 1e3:g} ms rollout (T "
            "of Table 5.5)",
            source="Table 5.5, l. 6926",
            unit="s",
        )
    )
    out.append(
        Entry(
            key="sec5.3.2.first_interval_convergence_time",
            printed=2.0,
            ours=t_c,
            status="thesis-error" if premise_fails else "match",
            reason=(
                "the two-stage design needs x2..x4 to converge within Delta (l. 6905-6909); "
                f"with Table 5.5 the ideal motion (s2 ramp at M = {published.switching_gain:g}, "
                "then the finite-time "
                "formulas below 5.40) takes "
                + ("longer than" if premise_fails else "no longer than")
                + f" Delta = {delta:g} s from x(0)"
                + (
                    "; thesis-error (premise fails): stage 1 cannot converge within Delta"
                    if premise_fails
                    else ""
                )
            ),
            source="remark after eq. 5.46, l. 6905-6909; Table 5.5",
            unit="s",
        )
    )
    names = (("x", "m"), ("y", "m"), ("theta", "rad"), ("phi", "rad"))
    for i, (name, unit) in enumerate(names):
        status = judge_interval(final[i], -band, band, fail_status=claim_fail)
        out.append(
            Entry(
                key=f"fig5.11.{name}_final",
                printed=0.0,
                ours=float(final[i]),
                status=status,
                reason=(
                    f"{name}(8 s); reading: stabilised to 0 (the text's claim), "
                    f"{tolerance(unit)}; "
                    + (
                        "agrees"
                        if status == "figure-only"
                        else (diverges if status == "thesis-error" else "does not converge: ")
                        + evidence
                    )
                ),
                source=src_fig11,
                unit=unit,
            )
        )
    norm_status = judge_interval(norm, 0.0, band, fail_status=claim_fail)
    out.append(
        Entry(
            key="fig5.11.final_norm",
            printed=0.0,
            ours=norm,
            status=norm_status,
            reason=f"|(x, y, theta, phi)(8 s)|; reading 0 (the claim), {tolerance('')}; "
            + (diverges if norm_status == "thesis-error" else "")
            + evidence,
            source=src_fig11,
        )
    )
    end_xy = [float(final[0]), float(final[1])]
    end_status = judge_interval(math.hypot(*end_xy), 0.0, band, fail_status=claim_fail)
    out.append(
        Entry(
            key="fig5.13.end_xy",
            printed=[0.0, 0.0],
            ours=end_xy,
            status=end_status,
            reason=f"end of the x-y path at 8 s; reading: the origin, {tolerance('m')}; "
            + (diverges if end_status == "thesis-error" else "")
            + evidence,
            source="Fig. 5.13, l. 7010-7026",
            unit="m",
        )
    )

    i_t = round(t_stage / CONTROL_DT)
    v1_min = float(np.min(r.signal("v1")))
    theta_t = float(r.x[i_t, 2])
    k = published.second_stage_gain
    # With auto-limits the minimum lies in the lowest tick interval of the axis; the claim
    # (theta(T) = 0, x1(T) = x1(0)) puts it at v1(T) = -k x1(0), the bottom.
    v1_bottom, v1_tick = FIGURE_AXES["fig5.12"]["v1"][0], _TICKS["fig5.12"]["v1"]
    v1_claim = -k * X0[0]
    v1_status = judge_interval(v1_min, v1_bottom, v1_bottom + v1_tick, fail_status=claim_fail)
    out.append(
        Entry(
            key="fig5.12.v1_min",
            printed=v1_claim,
            ours=v1_min,
            status=v1_status,
            reason=(
                f"reading: the v1 axis bottoms at {v1_bottom:g} (tick labels 2, -2, -4, -6), so "
                f"the minimum lies in [{v1_bottom:g}, {v1_bottom + v1_tick:g}]; the claim puts it "
                f"at v1(T) = -k x1(T)/cos theta(T) = -k x1(0) = {v1_claim:g} when theta(T) = 0 "
                f"(stage 1 converged); ours: theta(T) = {theta_t:.4g} rad, x1(T) = {x1_t:.4g}, "
                f"min v1 = {v1_min:.4g} m/s: "
                + (
                    "agrees"
                    if v1_status == "figure-only"
                    else "disagrees"
                    + ("; " + diverges if v1_status == "thesis-error" else ", as ")
                    + evidence
                )
            ),
            source="Fig. 5.12, l. 6988-7007",
            unit="m/s",
        )
    )
    v2_top, v2_tick = FIGURE_AXES["fig5.12"]["v2"][1], _TICKS["fig5.12"]["v2"]
    v2_reading = (v2_top - v2_tick, v2_top)
    v2_peak = float(np.max(np.abs(r.signal("v2"))))
    v2_status = judge_interval(v2_peak, _above(v2_reading[0]), v2_reading[1])
    out.append(
        Entry(
            key="fig5.12.v2_peak",
            printed=10.0,
            ours=v2_peak,
            status=v2_status,
            reason=(
                f"reading: the v2 axis spans +-{v2_top:g} (tick labels 10, -5, -10 survive in the "
                f"text), so the peak |v2| lies in ({v2_reading[0]:g}, {v2_reading[1]:g}] if the "
                "axis was auto-scaled; ours "
                + ("agrees" if v2_status == "figure-only" else "lies outside that range")
            ),
            source="Fig. 5.12, l. 6988-7007",
            unit="rad/s",
        )
    )
    s_axis = FIGURE_AXES["fig5.14"]["s1"]  # s2's too
    s_all = np.concatenate([r.signal("s1"), r.signal("s2")])
    s_range = [float(np.min(s_all)), float(np.max(s_all))]
    s0 = (float(r.signal("s1")[0]), float(r.signal("s2")[0]))
    # s(0) is fixed by the printed law and the printed x(0) alone (no simulation choice).
    s0_outside = _judge_all(s0, *s_axis) != "figure-only"
    s_status = _judge_all(
        s_range, *s_axis, fail_status="thesis-error" if s0_outside else "mismatch"
    )
    out.append(
        Entry(
            key="fig5.14.s_range",
            printed=list(s_axis),
            ours=s_range,
            status=s_status,
            reason=(
                f"reading: the axis extent [{s_axis[0]:g}, {s_axis[1]:g}] of Fig. 5.14 (both s1 "
                f"and s2); by eqs 5.38-5.43 with u1(0) = {sigma0:g}, s1(0) = x3 - c1 x4^(3/5) = "
                f"{s0[0]:g} and s2(0) = {s0[1]:g}, and the surfaces jump at the u1 switches; ours "
                + (
                    "lies inside"
                    if s_status == "figure-only"
                    else "leaves the axis"
                    + (
                        ": s(0) alone does; thesis-error (self-inconsistent data): the figure "
                        "cannot show the printed law from the printed x(0)"
                        if s0_outside
                        else ""
                    )
                )
            ),
            source="Fig. 5.14, l. 7028-7045",
        )
    )

    # The corrected variant (separately named keys).
    fixed = design("single_interval")
    rc = example_rollout(fixed)
    fixed_norm = float(np.linalg.norm(rc.x[-1]))
    _, fixed_band = _stabilised_band(fixed, rc)
    fixed_status = judge_interval(fixed_norm, 0.0, fixed_band)
    out.append(
        Entry(
            key="fig5.11.single_interval.final_norm",
            printed=0.0,
            ours=fixed_norm,
            status=fixed_status,
            reason=(
                f"corrected variant (Table 5.5 gains, Delta = T = {fixed.switching_interval:g} "
                f"s, negative powers floored for {CONTROL_DT * 1e3:g} ms): |x(8 s)|, reading 0 "
                f"(the claim), tolerance M control_dt + |x1(T)| exp(-k ({DURATION:g} - T)) = "
                f"{fixed_band:.3g}; " + ("agrees" if fixed_status == "figure-only" else "disagrees")
            ),
            source=src_fig11,
        )
    )
    v2_fixed = float(np.max(np.abs(rc.signal("v2"))))
    v2_fixed_status = judge_interval(v2_fixed, _above(v2_reading[0]), v2_reading[1])
    out.append(
        Entry(
            key="fig5.12.single_interval.v2_peak",
            printed=10.0,
            ours=v2_fixed,
            status=v2_fixed_status,
            reason=(
                f"corrected variant: peak |v2| against the +-{v2_top:g} axis of Fig. 5.12 "
                f"(reading: in ({v2_reading[0]:g}, {v2_reading[1]:g}]); ours "
                + ("agrees" if v2_fixed_status == "figure-only" else "disagrees")
            ),
            source="Fig. 5.12, l. 6988-7007",
            unit="rad/s",
        )
    )
    return out
