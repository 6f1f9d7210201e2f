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

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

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
from osmc.published import Entry, Row, Verdict, evaluate, judge_interval, judge_printed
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


# ---------------------------------------------------------------------------- the catalogue
_FIG_5_11 = "Fig. 5.11, l. 6970-6986; claim l. 6949-6966"
_FIG_5_12 = "Fig. 5.12, l. 6988-7007"
# The substantive kind a thesis-error row of the converged-run claim names.
_DIVERGES = "thesis-error (does not converge): "


@dataclass(frozen=True)
class Runs:
    """What the rows are computed from: the published design and its 1 ms run, the ideal
    first stage from x(0), and the corrected variant's run."""

    published: ChainedFormSmcDesign
    t_c: float  # the ideal motion's time to zero x2..x4, s
    z_t: tuple[float, ...]  # the ideal chained state at the end of stage 1
    sigma0: float  # u1 of the first interval
    r: Rollout
    x1_t: float  # x1 at the end of stage 1 of the run
    band: float  # the band a stabilised sampled run ends in at 8 s
    norm_coarse: float  # |x(8 s)| of a 10 ms run
    corrected: ChainedFormSmcDesign
    rc: Rollout

    @property
    def final(self) -> np.ndarray:
        return self.r.x[-1]

    @property
    def premise_fails(self) -> bool:
        """Stage 1 cannot converge within Delta: evidence that a figure showing the
        converged run is not the printed design's."""
        return self.t_c > self.published.switching_interval

    @property
    def claim_fail(self) -> str:
        return "thesis-error" if self.premise_fails else "mismatch"

    @property
    def evidence(self) -> str:
        delta, z_t = self.published.switching_interval, self.z_t
        return (
            f"the ideal sliding motion with u1 = {self.sigma0:g} needs {self.t_c:.4g} s "
            + (">" if self.premise_fails else "<=")
            + f" Delta = {delta:g} s to zero x2..x4, and ends stage 1 at z(T) = ({z_t[0]:.4g}, "
            f"{z_t[1]:.4g}, {z_t[2]:.4g}, {z_t[3]:.4g}), which the sampled law approaches as "
            f"the period shrinks; stage 2 has only x1(T) = {self.x1_t:.4g} of travel (u1 = -k "
            f"x1); a {10 * CONTROL_DT * 1e3:g} ms run ends at |x(8 s)| = {self.norm_coarse:.3g} "
            f"({CONTROL_DT * 1e3:g} ms: {float(np.linalg.norm(self.final)):.3g})"
        )

    def tolerance(self, unit: str) -> str:
        return (
            f"tolerance M control_dt + |x1(T)| exp(-k ({DURATION:g} - T)) = {self.band:.3g}"
            f"{' ' + unit if unit else ''}, the band a stabilised sampled run ends in"
        )


@functools.cache
def runs() -> Runs:
    published = design("published")
    z0 = DubinsCarChainedTransform(CAR).to_chained(X0)
    ideal = ideal_first_stage(published, z0)
    r = example_rollout(published)
    x1_t, band = _stabilised_band(published, r)
    # A coarser period, to show the failure is not the sampling's (cheap: 800 steps).
    coarse = example_rollout(published, control_dt=10.0 * CONTROL_DT)
    corrected = design("single_interval")
    return Runs(
        published=published,
        t_c=first_stage_convergence_time(published, z0),
        z_t=tuple(float(v) for v in ideal[-1].z_end),
        sigma0=ideal[0].sigma,
        r=r,
        x1_t=x1_t,
        band=band,
        norm_coarse=float(np.linalg.norm(coarse.x[-1])),
        corrected=corrected,
        rc=example_rollout(corrected),
    )


# -- how ours is computed
def _stage_switch(runs: Runs) -> float:
    """The first control instant of stage 2 in the run."""
    stage = runs.r.signal("stage")
    return float(runs.r.t_control[int(np.argmax(stage == 2.0))])


def _convergence_time(runs: Runs) -> float:
    return runs.t_c


def _final_state(i: int, runs: Runs) -> float:
    return float(runs.final[i])


def _final_norm(runs: Runs) -> float:
    return float(np.linalg.norm(runs.final))


def _end_xy(runs: Runs) -> list[float]:
    return [float(runs.final[0]), float(runs.final[1])]


def _v1_min(runs: Runs) -> float:
    return float(np.min(runs.r.signal("v1")))


def _v2_peak(runs: Runs) -> float:
    return float(np.max(np.abs(runs.r.signal("v2"))))


def _s_range(runs: Runs) -> list[float]:
    s_all = np.concatenate([runs.r.signal("s1"), runs.r.signal("s2")])
    return [float(np.min(s_all)), float(np.max(s_all))]


def _corrected_final_norm(runs: Runs) -> float:
    return float(np.linalg.norm(runs.rc.x[-1]))


def _corrected_v2_peak(runs: Runs) -> float:
    return float(np.max(np.abs(runs.rc.signal("v2"))))


# -- how it is judged
def _printed_digits(printed: str, ours: float, runs: Runs) -> Verdict:
    ok = judge_printed(printed, ours)
    return ("match" if ok else "mismatch"), (
        f"first control instant of stage 2 in the {CONTROL_DT * 1e3:g} ms rollout (T of Table 5.5)"
    )


def _within_delta(printed: float, ours: float, runs: Runs) -> Verdict:
    """The premise of the two-stage design: x2..x4 converge within Delta."""
    fails = runs.premise_fails
    return ("thesis-error" if fails else "match"), (
        "the two-stage design needs x2..x4 to converge within Delta (l. 6905-6909); "
        f"with Table 5.5 the ideal motion (s2 ramp at M = {runs.published.switching_gain:g}, "
        "then the finite-time formulas below 5.40) takes "
        + ("longer than" if fails else "no longer than")
        + f" Delta = {printed:g} s from x(0)"
        + ("; thesis-error (premise fails): stage 1 cannot converge within Delta" if fails else "")
    )


def _stabilised(name: str, unit: str, printed: float, ours: float, runs: Runs) -> Verdict:
    """The claim: every state at 0 at 8 s, within the band of a stabilised sampled run."""
    status = judge_interval(ours, -runs.band, runs.band, fail_status=runs.claim_fail)
    return status, (
        f"{name}(8 s); reading: stabilised to 0 (the text's claim), {runs.tolerance(unit)}; "
        + (
            "agrees"
            if status == "figure-only"
            else (_DIVERGES if status == "thesis-error" else "does not converge: ") + runs.evidence
        )
    )


def _stabilised_norm(printed: float, ours: float, runs: Runs) -> Verdict:
    status = judge_interval(ours, 0.0, runs.band, fail_status=runs.claim_fail)
    return status, (
        f"|(x, y, theta, phi)(8 s)|; reading 0 (the claim), {runs.tolerance('')}; "
        + (_DIVERGES if status == "thesis-error" else "")
        + runs.evidence
    )


def _path_ends_at_origin(printed: list[float], ours: list[float], runs: Runs) -> Verdict:
    status = judge_interval(math.hypot(*ours), 0.0, runs.band, fail_status=runs.claim_fail)
    return status, (
        f"end of the x-y path at 8 s; reading: the origin, {runs.tolerance('m')}; "
        + (_DIVERGES if status == "thesis-error" else "")
        + runs.evidence
    )


def _v1_bottom(printed: float, ours: float, runs: Runs) -> Verdict:
    """With auto-limits the minimum lies in the lowest tick interval of the axis; the claim
    (theta(T) = 0, x1(T) = x1(0)) puts it at v1(T) = -k x1(0), the bottom."""
    bottom, tick = FIGURE_AXES["fig5.12"]["v1"][0], _TICKS["fig5.12"]["v1"]
    theta_t = float(runs.r.x[round(runs.published.first_stage_duration / CONTROL_DT), 2])
    status = judge_interval(ours, bottom, bottom + tick, fail_status=runs.claim_fail)
    return status, (
        f"reading: the v1 axis bottoms at {bottom:g} (tick labels 2, -2, -4, -6), so the "
        f"minimum lies in [{bottom:g}, {bottom + tick:g}]; the claim puts it at v1(T) = "
        f"-k x1(T)/cos theta(T) = -k x1(0) = {printed:g} when theta(T) = 0 (stage 1 "
        f"converged); ours: theta(T) = {theta_t:.4g} rad, x1(T) = {runs.x1_t:.4g}, min v1 = "
        f"{ours:.4g} m/s: "
        + (
            "agrees"
            if status == "figure-only"
            else "disagrees"
            + ("; " + _DIVERGES if status == "thesis-error" else ", as ")
            + runs.evidence
        )
    )


def _v2_reading() -> tuple[float, float]:
    """The peak |v2| the auto-scaled +-10 axis implies: in its outermost tick interval."""
    top, tick = FIGURE_AXES["fig5.12"]["v2"][1], _TICKS["fig5.12"]["v2"]
    return top - tick, top


def _v2_top(printed: float, ours: float, runs: Runs) -> Verdict:
    lo, hi = _v2_reading()
    status = judge_interval(ours, _above(lo), hi)
    return status, (
        f"reading: the v2 axis spans +-{hi:g} (tick labels 10, -5, -10 survive in the text), "
        f"so the peak |v2| lies in ({lo:g}, {hi:g}] if the axis was auto-scaled; ours "
        + ("agrees" if status == "figure-only" else "lies outside that range")
    )


def _s_inside_axis(printed: list[float], ours: list[float], runs: Runs) -> Verdict:
    # s(0) is fixed by the printed law and the printed x(0) alone (no simulation choice).
    s0 = (float(runs.r.signal("s1")[0]), float(runs.r.signal("s2")[0]))
    lo, hi = printed
    s0_outside = _judge_all(s0, lo, hi) != "figure-only"
    status = _judge_all(ours, lo, hi, fail_status="thesis-error" if s0_outside else "mismatch")
    return status, (
        f"reading: the axis extent [{lo:g}, {hi:g}] of Fig. 5.14 (both s1 and s2); by eqs "
        f"5.38-5.43 with u1(0) = {runs.sigma0:g}, s1(0) = x3 - c1 x4^(3/5) = {s0[0]:g} and "
        f"s2(0) = {s0[1]:g}, and the surfaces jump at the u1 switches; ours "
        + (
            "lies inside"
            if status == "figure-only"
            else "leaves the axis"
            + (
                ": s(0) alone does; thesis-error (self-inconsistent data): the figure cannot "
                "show the printed law from the printed x(0)"
                if s0_outside
                else ""
            )
        )
    )


def _corrected_stabilised(printed: float, ours: float, runs: Runs) -> Verdict:
    _, band = _stabilised_band(runs.corrected, runs.rc)
    status = judge_interval(ours, 0.0, band)
    return status, (
        f"corrected variant (Table 5.5 gains, Delta = T = "
        f"{runs.corrected.switching_interval:g} s, negative powers floored for "
        f"{CONTROL_DT * 1e3:g} ms): |x(8 s)|, reading 0 (the claim), tolerance M control_dt + "
        f"|x1(T)| exp(-k ({DURATION:g} - T)) = {band:.3g}; "
        + ("agrees" if status == "figure-only" else "disagrees")
    )


def _corrected_v2_top(printed: float, ours: float, runs: Runs) -> Verdict:
    lo, hi = _v2_reading()
    status = judge_interval(ours, _above(lo), hi)
    return status, (
        f"corrected variant: peak |v2| against the +-{hi:g} axis of Fig. 5.12 (reading: in "
        f"({lo:g}, {hi:g}]); ours " + ("agrees" if status == "figure-only" else "disagrees")
    )


_STATE_UNITS = (("x", "m"), ("y", "m"), ("theta", "rad"), ("phi", "rad"))
ROWS: tuple[Row, ...] = (
    Row("table5.5.T.stage_switch", "4", "Table 5.5, l. 6926", _stage_switch, _printed_digits, "s"),
    Row(
        "sec5.3.2.first_interval_convergence_time",
        TABLE_5_5["switching_interval"],  # Delta, which x2..x4 must converge within
        "remark after eq. 5.46, l. 6905-6909; Table 5.5",
        _convergence_time,
        _within_delta,
        "s",
    ),
    *(
        Row(
            f"fig5.11.{name}_final",
            0.0,
            _FIG_5_11,
            functools.partial(_final_state, i),
            functools.partial(_stabilised, name, unit),
            unit,
        )
        for i, (name, unit) in enumerate(_STATE_UNITS)
    ),
    Row("fig5.11.final_norm", 0.0, _FIG_5_11, _final_norm, _stabilised_norm),
    Row(
        "fig5.13.end_xy", [0.0, 0.0], "Fig. 5.13, l. 7010-7026", _end_xy, _path_ends_at_origin, "m"
    ),
    Row(
        "fig5.12.v1_min",
        # The claim's v1(T) = -k x1(0).
        -TABLE_5_5["second_stage_gain"] * X0[0],
        _FIG_5_12,
        _v1_min,
        _v1_bottom,
        "m/s",
    ),
    Row("fig5.12.v2_peak", 10.0, _FIG_5_12, _v2_peak, _v2_top, "rad/s"),
    Row(
        "fig5.14.s_range",
        list(FIGURE_AXES["fig5.14"]["s1"]),  # s2's too
        "Fig. 5.14, l. 7028-7045",
        _s_range,
        _s_inside_axis,
    ),
    # The corrected variant (separately named keys).
    Row(
        "fig5.11.single_interval.final_norm",
        0.0,
        _FIG_5_11,
        _corrected_final_norm,
        _corrected_stabilised,
    ),
    Row(
        "fig5.12.single_interval.v2_peak",
        10.0,
        _FIG_5_12,
        _corrected_v2_peak,
        _corrected_v2_top,
        "rad/s",
    ),
)


def entries() -> list[Entry]:
    return evaluate(ROWS, runs())
