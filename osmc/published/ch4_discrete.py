"""Chapter 4, discrete-time optimal sliding-mode control: eqs 4.36-4.37, Table 4.1,
Figs 4.1-4.9 (§4.2.3, the sampled double integrator) and eqs 4.87-4.90, Figs 4.10-4.12
(§4.3.4, the abstract second-order system).

Figure readings. The reference text keeps only the tick labels of each plot. The figures
are MATLAB plots with automatic axis limits, which put each limit at the first tick beyond
the data, so an extreme of a plotted signal lies in the outermost tick interval on its
side: a figure entry's ``printed`` is the middle of that interval, and the entry is judged
by :func:`osmc.published.judge_interval` on the interval itself: ``figure-only`` when ours
lies inside, ``mismatch`` outside, and ``thesis-error`` outside for Controller 2 (Figs
4.4-4.6): Controller 2 is Controller 1 with C and eps both scaled by 0.1, and the law 4.15
with the optimal surface 4.31 is invariant under that scaling (only s scales by 0.1; see
``tests/osmc/test_odsmc.py::test_scaling_c_and_epsilon_leaves_state_and_control_unchanged``),
so Figs 4.4 and 4.6 must repeat Figs 4.1 and 4.3, and Fig. 4.5 must be Fig. 4.2 divided by
10. They do not (Fig. 4.6 reaches -16..-18, Fig. 4.3 stays above -4.5). That evidence is
computed: the entries are ``thesis-error`` only while our rollouts of the two controllers
agree (:func:`controller_2_invariance`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cache, partial

import numpy as np

from osmc.controllers.discrete_sliding_mode import ReachingLawDiscreteSMC, SwitchedGainDiscreteSMC
from osmc.design.odsmc import (
    RateBoundedOdsmc,
    StateDependentOdsmc,
    common_lyapunov_box_bound,
    discrete_lyapunov_residual,
    discrete_lyapunov_solution,
    odsmc_rate_bounded,
    odsmc_state_dependent,
    sampled_pair,
    theorem_4_8_bound,
    vertex_spectral_radius,
)
from osmc.disturbances import FunctionDisturbance, ZeroDisturbance
from osmc.parameters import Parameter, defaults, state_parameters
from osmc.published import (
    Entry,
    Row,
    Verdict,
    evaluate,
    explain,
    judge_interval,
    judge_printed,
    most_serious_error,
    printed_tolerance,
    reading_entries,
)
from osmc.rollout import Rollout
from osmc.simulate import simulate
from osmc.systems.discrete_second_order import DiscreteSecondOrder, LinearStateDisturbance
from osmc.systems.double_integrator import DoubleIntegrator

__all__ = [
    "CONTROLLERS",
    "FIGURES",
    "FIGURE_AXES",
    "Table41Controller",
    "controller_2_invariance",
    "controller_factory",
    "disturbance_4_38",
    "entries",
    "fig_4_1_to_4_9_rollout",
    "fig_4_10_to_4_12_rollout",
    "fig_4_10_x2_min_variants",
    "first_entry_step",
    "parameters",
    "printed_p_residuals",
    "state_dependent_design",
    "table_4_1_design",
]

# ------------------------------------------------------------------ §4.2.3 problem data
X0_4_35 = (1.0, 0.0)  # x1(0) = 1, x2(0) = 0 (l. 4649)
Q_4_40 = np.diag([10.0, 10.0])  # eq. 4.40 (l. 4680)
DELTA_D_4_39 = 10.0  # |d_k - d_{k-1}| < 10 T (eq. 4.39, l. 4672), per second
DURATION_FIGS_4_1_TO_4_9 = 10.0  # s, the time axes of Figs 4.1-4.9


@dataclass(frozen=True)
class Table41Controller:
    """One column of Table 4.1 (l. 4705-4712): T (s), r, C, eps."""

    T: float
    r: float
    C: tuple[float, float]
    epsilon: float


CONTROLLERS = {
    1: Table41Controller(T=0.05, r=0.5, C=(1.0, 1.0), epsilon=0.6),  # Table 4.1
    2: Table41Controller(T=0.05, r=0.5, C=(0.1, 0.1), epsilon=0.06),  # Table 4.1
    3: Table41Controller(T=0.01, r=0.5, C=(1.0, 1.0), epsilon=0.2),  # Table 4.1
}
# Table 4.1, row K (l. 4710)
K_TABLE_4_1 = {
    1: ("0.3535", "0.3590", "0.5"),
    2: ("0.0353", "0.0359", "0.5"),
    3: ("0.4689", "0.4700", "0.5"),
}
FIGS_BY_CONTROLLER = {1: (1, 2, 3), 2: (4, 5, 6), 3: (7, 8, 9)}
# The figures each controller's run plots (x, s, u).
FIGURES = {i: tuple(f"fig4.{n}" for n in figs) for i, figs in FIGS_BY_CONTROLLER.items()}

# ------------------------------------------------------------------ §4.3.4 problem data
Q_4_87 = np.diag([1.0, 10.0])  # l. 5453-5456
R_4_87 = 0.5  # r = 0.5 (l. 5528)
M_4_87 = 0.1  # M = 0.1 (l. 5528)
Q_BOUND_4_87 = 0.1  # |q1| < 0.1, |q2| < 0.1 (l. 5439)
Q_SIM_4_87 = (0.09, -0.05)  # d_k = [0.09, -0.05] x_k (l. 5524)
X0_4_87 = (1.0, 0.0)  # l. 5525
P_4_89 = (("5.6973", "-17.3119"), ("-17.3119", "64.8024"))  # eq. 4.89, l. 5485
Q_BOUND_4_90 = "0.1242"  # eq. 4.90, l. 5493
DURATION_FIGS_4_10_TO_4_12 = 5.0  # s, the time axes of Figs 4.10-4.12

# ------------------------------------------------------------------ figure axes
# The printed y axes (figure id -> signal -> (lo, hi)): each axis's outermost tick labels,
# the only part of the plots the reference text keeps; the signals of one panel share it.
_STATES = ("x1", "x2")
FIGURE_AXES: dict[str, dict[str, tuple[float, float]]] = {
    "fig4.1": dict.fromkeys(_STATES, (-0.8, 1.0)),  # l. 4720-4737: ticks 1 .. -0.8
    "fig4.2": {"s": (-0.03, 0.06)},  # l. 4744-4761: 0.06 .. -0.03
    "fig4.3": {"u": (-4.5, 0.5)},  # l. 4767-4786: 0.5 .. -4.5
    "fig4.4": dict.fromkeys(_STATES, (-1.0, 1.0)),  # l. 4793-4815: 1 .. -1
    "fig4.5": {"s": (-0.08, 0.01)},  # l. 4821-4838: 0.01 .. -0.08
    "fig4.6": {"u": (-18.0, 0.0)},  # l. 4845-4864: 0 .. -18
    "fig4.7": dict.fromkeys(_STATES, (-0.6, 1.0)),  # l. 4870-4886: 1 .. -0.6
    "fig4.8": {"s": (-0.002, 0.012)},  # l. 4893-4902: 12e-3 .. -2e-3
    "fig4.9": {"u": (-4.5, 0.5)},  # l. 4908-4927: 0.5 .. -4.5
    "fig4.10": dict.fromkeys(_STATES, (-3.5, 1.5)),  # l. 5499-5518: 1.5 .. -3.5
    "fig4.11": dict.fromkeys(("delta", "s"), (0.0, 4.0)),  # l. 5545-5556: 4 .. 0 (|s_k|)
    "fig4.12": {"u": (-4.0, 0.0)},  # l. 5563-5579: 0 .. -4
}
# The tick next to the end of each axis beyond which a plotted extreme lies: with the end,
# the outermost tick interval that holds it (figure -> <signal>_<min|max> -> tick label).
_INNER_TICKS = {
    1: {"x2_min": -0.6},
    2: {"s_max": 0.05, "s_min": -0.02},
    3: {"u_min": -4.0, "u_max": 0.0},
    4: {"x2_min": -0.8},
    5: {"s_max": 0.0, "s_min": -0.07},
    6: {"u_min": -16.0, "u_max": -2.0},
    7: {"x2_min": -0.4},
    8: {"s_max": 0.010, "s_min": 0.0},
    9: {"u_min": -4.0, "u_max": 0.0},
    10: {"x1_max": 1.0, "x2_min": -3.0},
    11: {"s_max": 3.5},
    12: {"u_min": -3.5, "u_max": -0.5},
}


def disturbance_4_38() -> FunctionDisturbance:
    """d_k = 0.5 sin(20 k T) + 1 (eq. 4.38), sampled at the control instants t = kT."""
    return FunctionDisturbance(
        fn=lambda t, x: (0.5 * math.sin(20.0 * t) + 1.0,),
        name="eq. 4.38: d_k = 0.5 sin(20 kT) + 1",
        state_dependent=False,
    )


def parameters(i: int) -> dict[str, Parameter]:
    """The parameters of controller ``i`` (1-3) of Table 4.1: the initial state, the
    duration, the sampling period and the law's design inputs, each defaulting to the
    problem data above."""
    spec = CONTROLLERS[i]
    q = np.diag(Q_4_40)
    return {
        **state_parameters(DoubleIntegrator.state_names, X0_4_35),
        "duration": Parameter(DURATION_FIGS_4_1_TO_4_9, "s", "simulated time"),
        "control_dt": Parameter(spec.T, "s", "sampling period T: the law is designed for it"),
        "r": Parameter(spec.r, "", "reaching-law rate, 0 < r < 1"),
        "epsilon": Parameter(spec.epsilon, "", "switching gain eps (eps T sign(s))"),
        "c1": Parameter(spec.C[0], "", "surface s = c1 x1 + c2 x2"),
        "c2": Parameter(spec.C[1], "", "surface s = c1 x1 + c2 x2"),
        "Q11": Parameter(float(q[0]), "", "state weight on x1^2 (eq. 4.40)"),
        "Q22": Parameter(float(q[1]), "", "state weight on x2^2 (eq. 4.40)"),
    }


def _rate_bounded_design(plant: DoubleIntegrator, params: Mapping[str, float]) -> RateBoundedOdsmc:
    """The ODSMC of Table 4.1 with the values ``params`` (every name of :func:`parameters`)
    on ``plant`` sampled with a zero-order hold at T = ``control_dt`` (eqs 4.35-4.37)."""
    T = params["control_dt"]
    F, G, _ = sampled_pair(plant, T)
    return odsmc_rate_bounded(
        F,
        G,
        (params["c1"], params["c2"]),
        T=T,
        r=params["r"],
        epsilon=params["epsilon"],
        delta_d=DELTA_D_4_39,
        Q=np.diag([params["Q11"], params["Q22"]]),
    )


def controller_factory(
    plant: DoubleIntegrator, params: Mapping[str, float]
) -> Callable[[], ReachingLawDiscreteSMC]:
    """A factory of fresh laws 4.15 designed on ``plant`` with the parameter values
    ``params`` (every name of :func:`parameters`)."""
    design = _rate_bounded_design(plant, params)
    return lambda: ReachingLawDiscreteSMC.from_design(design)


@cache
def table_4_1_design(i: int) -> RateBoundedOdsmc:
    """The ODSMC of controller ``i`` (1-3) of Table 4.1 on the double integrator sampled
    with a zero-order hold (eqs 4.35-4.37)."""
    return _rate_bounded_design(DoubleIntegrator(), defaults(parameters(i)))


@cache
def fig_4_1_to_4_9_rollout(i: int) -> Rollout:
    """Controller ``i`` on the continuous double integrator (exact ZOH) under eq. 4.38."""
    plant, params = DoubleIntegrator(), defaults(parameters(i))
    return simulate(
        plant,
        controller_factory(plant, params)(),
        X0_4_35,
        duration=DURATION_FIGS_4_1_TO_4_9,
        control_dt=params["control_dt"],
        disturbance=disturbance_4_38(),
        method="exact",
        metadata={"scenario": f"Table 4.1 controller {i}"},
    )


@cache
def state_dependent_design() -> StateDependentOdsmc:
    """The ODSMC of §4.3.4 for eq. 4.87."""
    F, G, _ = DiscreteSecondOrder().matrices()
    return odsmc_state_dependent(F, G, Q_4_87, r=R_4_87, M=M_4_87, q=Q_BOUND_4_87)


@cache
def fig_4_10_to_4_12_rollout() -> Rollout:
    """The law 4.74 on eq. 4.87 with d_k = [0.09, -0.05] x_k (Figs 4.10-4.12)."""
    plant = DiscreteSecondOrder()
    return simulate(
        plant,
        SwitchedGainDiscreteSMC.from_design(state_dependent_design(), T=plant.sample_time),
        X0_4_87,
        duration=DURATION_FIGS_4_10_TO_4_12,
        control_dt=plant.sample_time,
        disturbance=LinearStateDisturbance(q=Q_SIM_4_87),
        metadata={"scenario": "eq. 4.87, Figs 4.10-4.12"},
    )


@cache
def fig_4_10_x2_min_variants() -> dict[str, float]:
    """min x2 over Fig. 4.10's time axis for variants of the law 4.74 and the disturbance:
    the layer 4.76 with the design's q (``Q_BOUND_4_87``) or q = 0 (the nominal 4.47), under
    d_k = q_sim'x_k, d_k = -q_sim'x_k and d = 0 (q_sim = [0.09, -0.05], l. 5524)."""
    d = state_dependent_design()
    plant = DiscreteSecondOrder()
    disturbances = {
        "d = q_sim'x": LinearStateDisturbance(q=Q_SIM_4_87),
        "d = -q_sim'x": LinearStateDisturbance(q=tuple(-v for v in Q_SIM_4_87)),
        "d = 0": ZeroDisturbance(),
    }
    out = {}
    for layer_q in (d.q, 0.0):
        for name, dist in disturbances.items():
            law = SwitchedGainDiscreteSMC(
                F=d.F, G=d.G, C=d.C_star, r=d.r, M=d.M, q=layer_q, T=plant.sample_time
            )
            ro = simulate(
                plant,
                law,
                X0_4_87,
                duration=DURATION_FIGS_4_10_TO_4_12,
                control_dt=plant.sample_time,
                disturbance=dist,
            )
            out[f"layer q = {layer_q:g}, {name}"] = float(np.min(ro.x[:, 1]))
    return out


def first_entry_step(s: np.ndarray, band: np.ndarray | float, *, start: int = 0) -> int:
    """The first index k >= ``start`` with |s_k| <= band_k (len(s) when none)."""
    inside = np.abs(np.asarray(s)) <= np.broadcast_to(band, np.shape(s))
    hits = np.nonzero(inside[start:])[0]
    return int(start + hits[0]) if hits.size else len(s)


# ------------------------------------------------------------------------- judging
def _flat(values) -> list:
    return list(np.ravel(np.asarray(values, dtype=object)))


def _diag(M: np.ndarray) -> str:
    return "diag(" + ", ".join(f"{v:g}" for v in np.diag(M)) + ")"


def _reading(fig: int, name: str) -> tuple[float, float, str]:
    """The plotted extreme ``name`` (``<signal>_min`` or ``<signal>_max``) of Fig. 4.<fig>
    in the outermost tick interval [lo, hi] on its side of the axis: the interval, how."""
    signal, extreme = name.split("_")
    lo, hi = FIGURE_AXES[f"fig4.{fig}"][signal]
    tick = _INNER_TICKS[fig][name]
    lo, hi = (lo, tick) if extreme == "min" else (tick, hi)
    return lo, hi, f"read off the axis as the outermost tick interval [{lo:g}, {hi:g}]"


def _read_off(fig: int, name: str) -> float:
    """The reading of a plotted extreme: the middle of its :func:`_reading` interval."""
    lo, hi, _ = _reading(fig, name)
    return 0.5 * (lo + hi)


def _ends_on_zero(tick: float) -> tuple[float, float, str]:
    """A curve that ends on the zero line: 0 within half the axis's tick spacing."""
    how = f"the curve ends on 0 (within half the tick spacing {tick:g})"
    return -0.5 * tick, 0.5 * tick, how


def _extreme_of(ro: Rollout, name: str) -> float:
    """The extreme ``name`` (``<signal>_min`` or ``<signal>_max``) of a run's signal or state."""
    signal, extreme = name.split("_")
    values = ro.x[:, _STATES.index(signal)] if signal in _STATES else ro.signal(signal)
    return float(np.min(values) if extreme == "min" else np.max(values))


def _digits(what: str, printed, ours, runs) -> Verdict:
    """Printed digits (a vector or matrix of them) against ours."""
    ok = judge_printed([str(p) for p in _flat(printed)], np.ravel(ours))
    return ("match" if ok else "mismatch"), (
        what + ("; agrees to the printed digits" if ok else "; differs beyond them")
    )


def _figure_verdict(
    reading: tuple[float, float, str],
    ours: float,
    what: str,
    *,
    evidence: str = "",
    note: str = "",
) -> Verdict:
    """A figure reading judged by :func:`judge_interval` on the reading's interval:
    figure-only inside; outside, mismatch, or thesis-error when ``evidence`` (a computed
    reason why the figure is wrong) is given."""
    lo, hi, how = reading
    fail = "thesis-error" if evidence else "mismatch"
    status = judge_interval(ours, lo, hi, fail_status=fail)
    read, tol = 0.5 * (lo + hi), 0.5 * (hi - lo)
    reason = f"{what}; {how} (reading {read:g} +- {tol:g}); ours is "
    if status == "figure-only":
        reason += "inside"
    else:
        tick = lo if ours < lo else hi
        reason += f"outside (it passes the {tick:g} tick by {abs(ours - tick):.2g})"
        if evidence:
            reason += f"; {evidence}"
    if note:
        reason += f"; {note}"
    return status, reason


# Rollouts that agree to this relative tolerance are the same response (the two
# controllers' floating-point operations differ only by the scaling, so they agree to
# rounding; 1e-9 leaves room for other BLAS builds).
_INVARIANCE_RTOL = 1e-9


@cache
def controller_2_invariance() -> dict[str, float | bool]:
    """The evidence against Figs 4.4-4.6. ``scale`` = eps2 / eps1; ``scaled``: Controller 2
    is Controller 1 with C and eps multiplied by ``scale`` (same T, r); ``x``, ``u``, ``s``:
    max |x2 - x1| / max |x1|, max |u2 - u1| / max |u1| and max |s2 - scale s1| / max |scale s1|
    of their rollouts."""
    c1, c2 = CONTROLLERS[1], CONTROLLERS[2]
    scale = c2.epsilon / c1.epsilon
    scaled = (
        c1.T == c2.T
        and c1.r == c2.r
        and bool(np.allclose(c2.C, scale * np.asarray(c1.C), rtol=1e-12, atol=0.0))
    )
    ro1, ro2 = fig_4_1_to_4_9_rollout(1), fig_4_1_to_4_9_rollout(2)

    def rel(a, b) -> float:
        return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))

    return {
        "scale": scale,
        "scaled": scaled,
        "x": rel(ro2.x, ro1.x),
        "u": rel(ro2.signal("u"), ro1.signal("u")),
        "s": rel(ro2.signal("s"), scale * ro1.signal("s")),
    }


def _invariance_evidence() -> str:
    """The thesis-error evidence for Controller 2's figures, or '' when it does not hold."""
    inv = controller_2_invariance()
    worst = max(inv["x"], inv["u"], inv["s"])
    if not (inv["scaled"] and worst <= _INVARIANCE_RTOL):
        return ""
    k = inv["scale"]
    return (
        f"thesis-error (same loop): Controller 2 is Controller 1 with C and eps scaled by {k:g}, "
        "under which 4.15 with the optimal surface (4.31) is invariant (same x and u, s "
        f"times {k:g}; our two rollouts agree to relative {worst:.1e} <= {_INVARIANCE_RTOL:g}), "
        "so this "
        "figure must repeat Controller 1's"
    )


def _rounding_bound(A: np.ndarray, half_unit: float) -> float:
    """The largest change of max |A'PA - P + I| when every entry of P moves by at most
    ``half_unit``: |(A'EA)_kl| <= half_unit c_k c_l with c the column sums of |A|, plus
    |E_kl| <= half_unit."""
    c = np.sum(np.abs(A), axis=0)
    return float(half_unit * (np.max(c) ** 2 + 1.0))


@cache
def printed_p_residuals() -> dict[str, float]:
    """max |residual| of the printed P (eq. 4.89) in the stated equation Psi'P Psi - P = -I
    and in the transposed Psi P Psi' - P = -I, each with the bound that rounding P to the
    printed digits (half a unit of the 4th decimal) can cause (:func:`_rounding_bound`)."""
    Psi = state_dependent_design().Psi
    P = np.array(P_4_89, dtype=float)
    half = max(printed_tolerance(p) for p in _flat(P_4_89))
    return {
        "stated": float(np.max(np.abs(discrete_lyapunov_residual(Psi, P)))),
        "transposed": float(np.max(np.abs(discrete_lyapunov_residual(Psi, P, transposed=True)))),
        "stated_rounding": _rounding_bound(Psi, half),
        "transposed_rounding": _rounding_bound(Psi.T, half),
    }


# ---------------------------------------------------------- sensitivity: sign(0)
# s_0 = C x_0 + phi_0 = 0 exactly (phi_0 = -C x_0), so the first control of 4.15 holds
# sign(0). The text defines sgn twice: 1.3 gives sgn(0) = 0 (l. 469), 2.5 gives sgn(s) = 1
# for s >= 0 (l. 1177-1180); 4.15 writes sign, defined by neither. The base rows take 0
# (osmc.signals.sign); the reading sign0_is_1 takes 2.5's value.
_SIGN0_TEXT = (
    "sgn(0) = 0 by 1.3 (l. 469), sgn(0) = 1 by 2.5 (l. 1177-1180), and 4.15 (l. 4454) writes "
    "sign, defined by neither"
)


class _SignAtZero(ReachingLawDiscreteSMC):
    """Eq. 4.15 with sign(0) = ``sign0`` (the base law has sign(0) = 0): where s_k == 0 the
    switching term -eps T sign(s_k) / CG gets the value ``sign0`` instead of 0."""

    sign0 = 1.0

    def __call__(self, t: float, x) -> tuple[tuple[float, ...], tuple[float, ...]]:
        (u,), (s, phi, d_hat, u_sw) = super().__call__(t, x)
        if s == 0.0:
            du = -self.inv_CG * self.eps_T * self.sign0
            u, u_sw = u + du, u_sw + du
            self.u_prev = u  # the u the plant receives, for 4.14 at the next sample
        return (u,), (s, phi, d_hat, u_sw)


@cache
def sign0_is_1_rollout(i: int) -> Rollout:
    """:func:`fig_4_1_to_4_9_rollout` with sign(0) = 1 in 4.15 (eq. 2.5's sgn)."""
    design = table_4_1_design(i)
    return simulate(
        DoubleIntegrator(),
        _SignAtZero.from_design(design),
        X0_4_35,
        duration=DURATION_FIGS_4_1_TO_4_9,
        control_dt=design.T,
        disturbance=disturbance_4_38(),
        method="exact",
        metadata={"scenario": f"Table 4.1 controller {i}, sign(0) = 1"},
    )


# ---------------------------------------------------------------- the catalogue: §4.2.3
# Eqs 4.36-4.37: eq -> (T, F, G, line), as printed.
_SAMPLED_PAIRS = {
    "eq4.36": (0.05, (("1", "0.05"), ("0", "1")), ("0.00125", "0.05"), 4655),
    "eq4.37": (0.01, (("1", "0.01"), ("0", "1")), ("0.00005", "0.01"), 4663),
}
_FIG_LINES = {1: 4741, 2: 4765, 3: 4790, 4: 4819, 5: 4842, 6: 4868, 7: 4890, 8: 4906, 9: 4931}


@dataclass(frozen=True)
class Runs:
    """What the rows of §4.2.3 are computed from: the sampled pairs of eqs 4.36-4.37, each
    controller's design and its run of Figs 4.1-4.9 (under one reading of sign(0)), and the
    evidence against Controller 2's figures (from the base runs)."""

    sampled: Mapping[float, Mapping[str, np.ndarray]]  # T -> {"F": F, "G": G as a vector}
    designs: Mapping[int, RateBoundedOdsmc]
    rollouts: Mapping[int, Rollout]
    invariance: str  # the thesis-error evidence for Controller 2's figures, '' when none

    def evidence(self, i: int) -> str:
        return self.invariance if i == 2 else ""

    def label(self, i: int) -> str:
        x0 = ", ".join(f"{v:g}" for v in X0_4_35)
        return (
            f"controller {i} (T = {self.designs[i].T} s), {DURATION_FIGS_4_1_TO_4_9:g} s from "
            f"x = ({x0}) under eq. 4.38"
        )

    def band_entry(self, i: int) -> int:
        """The step where s first enters the band Omega of Theorem 4.1 (after s_0)."""
        return first_entry_step(self.rollouts[i].signal("s"), self.designs[i].band, start=1)


def _sampled_pair(T: float) -> dict[str, np.ndarray]:
    F, G, _ = sampled_pair(DoubleIntegrator(), T)
    return {"F": F, "G": G.ravel()}


@cache
def runs(sign0_is_1: bool = False) -> Runs:
    """The runs of §4.2.3: the published law (sign(0) = 0), or sign(0) = 1."""
    rollout = sign0_is_1_rollout if sign0_is_1 else fig_4_1_to_4_9_rollout
    return Runs(
        sampled={T: _sampled_pair(T) for T, *_ in _SAMPLED_PAIRS.values()},
        designs={i: table_4_1_design(i) for i in CONTROLLERS},
        rollouts={i: rollout(i) for i in CONTROLLERS},
        invariance=_invariance_evidence(),
    )


# -- how ours is computed
def _sampled(T: float, part: str, runs: Runs) -> list:
    return np.asarray(runs.sampled[T][part], dtype=float).tolist()


def _gain(i: int, runs: Runs) -> list[float]:
    return runs.designs[i].K.ravel().tolist()


def _extreme(i: int, name: str, runs: Runs) -> float:
    return _extreme_of(runs.rollouts[i], name)


def _final_state(i: int, j: int, runs: Runs) -> float:
    return float(runs.rollouts[i].x[-1, j - 1])


def _band_max(i: int, runs: Runs) -> float:
    """max |s_k| from the step where s first enters the band on."""
    return float(np.max(np.abs(runs.rollouts[i].signal("s")[runs.band_entry(i) :])))


# -- how it is judged
def _judge_gain(i: int, printed, ours, runs: Runs) -> Verdict:
    d = runs.designs[i]
    what = (
        f"DARE with cross term (4.32) for T = {d.T}, r = {d.r}, C = {d.C.ravel().tolist()}, "
        f"Q = {_diag(d.Q)}, R = {d.R:g}; v = -K [x; phi]"
    )
    return _digits(what, printed, ours, runs)


def _s_min_note(d: RateBoundedOdsmc, fig: int) -> str:
    """Figs 4.2 and 4.8: why the plotted minimum of s is not ours."""
    if fig not in (2, 8):
        return ""
    return (
        f"the plotted minimum sits at -eps T = {-d.epsilon * d.T:g}, while the disturbance "
        "term CG (d_k - d_(k-1)) of 4.16 carries s below it, down to at most "
        f"-(eps + |CG| delta_d) T = {-d.band:.4g} (Theorem 4.1)"
    )


def _judge_extreme(i: int, fig: int, name: str, printed, ours, runs: Runs) -> Verdict:
    """A plotted extreme against the outermost tick interval on its side of the axis."""
    what = f"{'max' if name.endswith('max') else 'min'} of {name.split('_')[0]} for {runs.label(i)}"
    note = _s_min_note(runs.designs[i], fig) if name == "s_min" else ""
    return _figure_verdict(_reading(fig, name), ours, what, evidence=runs.evidence(i), note=note)


def _judge_settles(i: int, j: int, printed, ours, runs: Runs) -> Verdict:
    """The state's final value: the curves settle on 0 (tick spacing 0.2)."""
    what = f"x{j}({DURATION_FIGS_4_1_TO_4_9:g} s) for {runs.label(i)}"
    return _figure_verdict(_ends_on_zero(0.2), ours, what, evidence=runs.evidence(i))


def _judge_band(i: int, printed, ours, runs: Runs) -> Verdict:
    """The quasi-sliding band: theory (4.17) vs simulation."""
    d, s = runs.designs[i], runs.rollouts[i].signal("s")
    status = judge_interval(ours, 0.0, d.band)
    return status, (
        f"max |s_k| from the step k = {runs.band_entry(i)} where s first enters Omega on, "
        f"judged on [0, {d.band:.6g}]: Theorem 4.1 predicts (eps + |CG| delta_d) T "
        f"= {d.band:.6g} (delta_d = {d.delta_d:g}, eq. 4.39); the simulation "
        + ("stays inside" if status == "figure-only" else "leaves it")
        + f"; s_1 = CG d_0 = {s[1]:.6g} because d_(-1) is not measured (taken as 0)"
    )


def _fig_source(fig: int) -> str:
    return f"Fig. 4.{fig}, l. {_FIG_LINES[fig]}"


EQ_4_36_4_37_ROWS: tuple[Row, ...] = tuple(
    Row(
        f"{eq}.{part}",
        printed,
        f"eq. {eq[2:]}, l. {line}",
        partial(_sampled, T, part),
        partial(
            _digits, f"exact ZOH of the double integrator (4.35) at T = {T} s (expm, Van Loan)"
        ),
    )
    for eq, (T, F, G, line) in _SAMPLED_PAIRS.items()
    for part, printed in (("F", F), ("G", G))
)
TABLE_4_1_ROWS: tuple[Row, ...] = tuple(
    Row(
        f"table4.1.controller{i}.K",
        printed,
        "Table 4.1, l. 4710",
        partial(_gain, i),
        partial(_judge_gain, i),
    )
    for i, printed in K_TABLE_4_1.items()
)
# Each controller's rows: the extremes of its x, s and u figures, where its states end,
# and its quasi-sliding band.
FIGURE_4_1_TO_4_9_ROWS: tuple[Row, ...] = tuple(
    row
    for i, (fx, fs, fu) in FIGS_BY_CONTROLLER.items()
    for row in (
        *(
            Row(
                f"fig4.{fig}.{name}",
                _read_off(fig, name),
                _fig_source(fig),
                partial(_extreme, i, name),
                partial(_judge_extreme, i, fig, name),
            )
            for fig, name in (
                (fx, "x2_min"),
                (fs, "s_max"),
                (fs, "s_min"),
                (fu, "u_min"),
                (fu, "u_max"),
            )
        ),
        *(
            Row(
                f"fig4.{fx}.x{j}_final",
                0.0,  # the curves settle on 0
                _fig_source(fx),
                partial(_final_state, i, j),
                partial(_judge_settles, i, j),
            )
            for j in (1, 2)
        ),
        Row(
            f"fig4.{fs}.s_band",
            None,
            f"{_fig_source(fs)}; eq. 4.17",
            partial(_band_max, i),
            partial(_judge_band, i),
        ),
    )
)


def _sign_at_zero(base: list[Entry], alternative: list[Entry]) -> list[Entry]:
    """Fig. 4.8's rows, and every other row of Figs 4.1-4.9 whose verdict sign(0) changes,
    under sign(0) = 1 (``alternative``: the rows of ``base`` on the runs with sign(0) = 1)."""
    changed = {a.key for a, e in zip(alternative, base, strict=True) if a.status != e.status}
    out = []
    for i, figs in FIGS_BY_CONTROLLER.items():
        rows = [
            e
            for e in base
            if int(e.key.split(".")[1]) in figs
            and (e.key.startswith("fig4.8.") or e.key in changed)
        ]
        s0 = runs().rollouts[i].signal("s")[0]
        out += reading_entries(
            rows,
            alternative,
            "sign0_is_1",
            reading=f"sign(0) = 1 in 4.15 (eq. 2.5's sgn), at s_0 = {s0:g}",
            base_name="sign0_is_0",
            base_reading="sign(0) = 0 (eq. 1.3's sgn, MATLAB's sign)",
            supported="both",
            evidence=_SIGN0_TEXT,
        )
    return out


# ---------------------------------------------------------------- the catalogue: §4.3.4
_Q_SIM = ", ".join(f"{v:g}" for v in Q_SIM_4_87)
_LAW_4_74 = (
    f"law 4.74 on eq. 4.87, d = [{_Q_SIM}] x, from x = ({', '.join(f'{v:g}' for v in X0_4_87)})"
)


@dataclass(frozen=True)
class StateDependentRuns:
    """What the rows of §4.3.4 are computed from: the design for eq. 4.87, the P of the
    transposed Lyapunov equation, the printed P's residuals, the run of Figs 4.10-4.12 and
    the min x2 of the variants of the law and the disturbance."""

    design: StateDependentOdsmc
    P_t: np.ndarray  # solves the transposed Psi P Psi' - P = -I (MATLAB dlyap(Psi, I))
    bound_t: float  # sqrt(1/|G'PG|) with P_t
    residuals: Mapping[str, float]  # printed_p_residuals()
    rollout: Rollout
    x2_min_variants: Mapping[str, float]

    @property
    def p_explained(self) -> list[tuple[str, str]]:
        """The class and clause of each entry of the printed P that does not round from ours."""
        return [
            explain(p, o)
            for p, o in zip(_flat(P_4_89), self.design.P.ravel(), strict=True)
            if not judge_printed(p, o)
        ]

    @property
    def p_status(self) -> str:
        """The status of the printed P: the most serious class over its entries that do not
        round, when its residual in the stated equation exceeds the rounding bound."""
        res = self.residuals
        if judge_printed(_flat(P_4_89), self.design.P.ravel()):
            return "match"
        if res["stated"] > res["stated_rounding"]:
            return most_serious_error(c for c, _ in self.p_explained)
        return "mismatch"

    @property
    def entry_step(self) -> int:
        """The step where s first enters the layer delta."""
        return first_entry_step(self.rollout.signal("s"), self.rollout.signal("delta"))


@cache
def state_dependent_runs() -> StateDependentRuns:
    d = state_dependent_design()
    P_t = discrete_lyapunov_solution(d.Psi, transposed=True)
    return StateDependentRuns(
        design=d,
        P_t=P_t,
        bound_t=theorem_4_8_bound(P_t, d.G),
        residuals=printed_p_residuals(),
        rollout=fig_4_10_to_4_12_rollout(),
        x2_min_variants=fig_4_10_x2_min_variants(),
    )


# -- how ours is computed
def _design_value(name: str, runs: StateDependentRuns) -> float | list:
    """A number or matrix of the design, as printed (a one-row matrix as a flat list)."""
    value = np.asarray(getattr(runs.design, name), dtype=float)
    return (value.ravel() if value.ndim == 2 and value.shape[0] == 1 else value).tolist()


def _transposed_P(runs: StateDependentRuns) -> list:
    return runs.P_t.tolist()


def _q_bound_transposed(runs: StateDependentRuns) -> float:
    return runs.bound_t


def _q_certified(runs: StateDependentRuns) -> float:
    d = runs.design
    return common_lyapunov_box_bound(d.Psi, d.G, d.P)


def _plotted_extreme(name: str, runs: StateDependentRuns) -> float:
    return _extreme_of(runs.rollout, name)


def _plot_end_state(j: int, runs: StateDependentRuns) -> float:
    return float(runs.rollout.x[-1, j - 1])


def _s_peak(runs: StateDependentRuns) -> float:
    return float(np.max(np.abs(runs.rollout.signal("s"))))


def _exits_after_entry(runs: StateDependentRuns) -> int:
    """Samples with |s_k| > delta_k after s first enters the layer."""
    s, delta, k_in = runs.rollout.signal("s"), runs.rollout.signal("delta"), runs.entry_step
    return int(np.sum(np.abs(s[k_in:]) > delta[k_in:]))


def _s_end(runs: StateDependentRuns) -> float:
    return float(abs(runs.rollout.signal("s")[-1]))


# -- how it is judged
def _judge_P(printed, ours, runs: StateDependentRuns) -> Verdict:
    """The printed P against the solution of the stated equation; its residuals in the
    stated and the transposed equation against what rounding P can cause."""
    res, status = runs.residuals, runs.p_status
    p_ok = judge_printed(_flat(printed), runs.design.P.ravel())
    return status, (
        "ours solves the stated Psi'P Psi - P = -I; the printed P "
        + ("agrees with ours to the printed digits" if p_ok else "differs from ours")
        + f" and leaves a residual (max abs) of {res['stated']:.4g} in it, against "
        f"{res['stated_rounding']:.2g} that rounding P to the printed digits can cause "
        f"(criterion: thesis-error above that bound); in the transposed "
        f"Psi P Psi' - P = -I it leaves {res['transposed']:.2g} (rounding bound "
        f"{res['transposed_rounding']:.2g}), "
        + (
            "so it solves the wrong equation"
            if res["transposed"] <= res["transposed_rounding"]
            else "so it solves neither"
        )
        + (
            "; thesis-error (wrong equation solved): the printed P is not a solution of "
            "the stated equation, and no entry is a rounding slip or a typo of ours"
            if status == "thesis-error"
            else "".join(f"; {why}" for c, why in runs.p_explained if c == status)
        )
    )


def _judge_P_transposed(printed, ours, runs: StateDependentRuns) -> Verdict:
    ok = judge_printed(_flat(printed), runs.P_t.ravel())
    return ("match" if ok else "mismatch"), (
        "the solution of the transposed equation Psi P Psi' - P = -I (MATLAB "
        "dlyap(Psi, I)); " + ("reproduces the printed digits" if ok else "differs beyond them")
    )


def _judge_bound(printed: str, ours: float, runs: StateDependentRuns) -> Verdict:
    """The printed bound against the formula of Theorem 4.8 with the stated P, and whether
    the formula certifies anything at the worst vertex of the box."""
    d, b_t = runs.design, runs.bound_t
    b_t_ok = judge_printed(printed, b_t)
    worst_q = vertex_spectral_radius(d.Psi, d.G, ours)
    if judge_printed(printed, ours):
        status, why = "match", ""
    elif runs.p_status == "thesis-error" and b_t_ok:
        status, why = explain(printed, ours)
    else:
        status, why = "mismatch", ""
    return status, (
        "sqrt(1/|G'PG|) with the P of the stated Lyapunov equation; the printed "
        f"{printed} "
        + (
            "is the formula with the printed (transposed-equation) P of eq4.89.P "
            f"(eq4.90.bound_transposed = {b_t:.4f})"
            if b_t_ok
            else f"is not the formula with the transposed P either ({b_t:.4f})"
        )
        + f". At |q_i| = {ours:.4f} a constant q at the worst box vertex gives "
        f"Psi + G q' the spectral radius {worst_q:.4f}"
        + (
            " > 1, so the formula is no certificate either (the proof 4.86 drops 2 x'Psi'PG d)"
            if worst_q > 1.0
            else " <= 1"
        )
        + (
            "; thesis-error (wrong equation solved): the printed bound comes from the "
            "P of the transposed equation" + ("; bound not a certificate" if worst_q > 1.0 else "")
            if status == "thesis-error"
            else (f"; {why}" if why else "")
        )
    )


def _judge_bound_transposed(printed: str, ours: float, runs: StateDependentRuns) -> Verdict:
    return ("match" if judge_printed(printed, ours) else "mismatch"), (
        "sqrt(1/|G'PG|) with the transposed-equation P: how the printed value arose"
    )


def _judge_certified(printed: str, ours: float, runs: StateDependentRuns) -> Verdict:
    """Corrected variant (not in the text): the box the corrected Theorem 4.8 certifies."""
    return "not-reproducible", (
        "corrected variant (not in the text): the corrected Theorem 4.8, the largest "
        "q for which x'Px (stated P) decreases for every time-varying q_k in the box "
        f"|q_i| <= q (exact vertex test) is {ours:.4f}; the example's q = "
        f"{Q_BOUND_4_87:g} is "
        + (
            "certified, so the conclusion of 4.90 holds although the printed bound "
            "is not what the theorem computes"
            if ours > Q_BOUND_4_87
            else "not certified"
        )
    )


def _judge_plotted(fig: int, name: str, what: str, printed, ours, runs) -> Verdict:
    """A plotted extreme of Figs 4.10-4.12 against the outermost tick interval on its side."""
    return _figure_verdict(_reading(fig, name), ours, f"{what}, {_LAW_4_74}")


def _judge_x2_min(printed, ours, runs: StateDependentRuns) -> Verdict:
    """Fig. 4.10's min x2, with the highest min x2 over the variants of the law."""
    x2_lo, x2_hi, _ = _reading(10, "x2_min")  # Fig. 4.10's lowest tick interval
    variants = runs.x2_min_variants
    best = max(variants, key=variants.__getitem__)
    note = (
        f"the highest min x2 over {len(variants)} variants (layer 4.76 with q = "
        f"{runs.design.q:g} or 0, d = +-[{_Q_SIM}] x or 0) is "
        f"{variants[best]:.4g} ({best}), "
        + (
            f"below {x2_lo:g} as well"
            if variants[best] < x2_lo
            else f"{'inside' if variants[best] <= x2_hi else 'above'} the reading"
        )
    )
    return _figure_verdict(_reading(10, "x2_min"), ours, f"min of x2, {_LAW_4_74}", note=note)


def _judge_plot_end(what: str, printed, ours, runs: StateDependentRuns) -> Verdict:
    """Where a curve ends: on 0 (tick spacing 0.5)."""
    ro = runs.rollout
    note = f"time axis uses T = {float(ro.metadata['control_dt'])} s per step (not given)"
    what = f"{what} at the end of the plot (step {len(ro.t) - 1})"
    return _figure_verdict(_ends_on_zero(0.5), ours, what, note=note)


def _judge_s_peak(printed, ours, runs: StateDependentRuns) -> Verdict:
    s0 = abs(runs.rollout.signal("s")[0])
    return _figure_verdict(
        _reading(11, "s_max"), ours, f"max |s_k| (= |C* x_0| = {s0:.5g}), {_LAW_4_74}"
    )


def _judge_exits(printed: int, ours: int, runs: StateDependentRuns) -> Verdict:
    return ("match" if ours == 0 else "mismatch"), (
        f"samples with |s_k| > delta_k after s first enters the layer (step {runs.entry_step}); "
        "the text (l. 5529) says s_k converges to the layer and then to zero"
    )


SEC_4_3_4_ROWS: tuple[Row, ...] = (
    Row(
        "eq4.87.N",
        (("10", "0"), ("12", "1")),
        "§4.3.4, l. 5445-5447",
        partial(_design_value, "N"),
        partial(
            _digits,
            "controllable canonical transformation z = N x (rows h, h F with h G = 0, h F G = 1)",
        ),
    ),
    Row(
        "eq4.87.Q_hat",
        (("14.41", "-12"), ("-12", "10")),
        "§4.3.4, l. 5463-5465",
        partial(_design_value, "Q_hat"),
        partial(_digits, f"Q_hat = N^-T Q N^-1 with Q = {_diag(Q_4_87)}"),
    ),
    Row(
        "eq4.87.K",
        ("-0.8315",),
        "§4.3.4, l. 5466",
        partial(_design_value, "K"),
        partial(_digits, "LQR of the reduced system (4.66)-(4.70) with the cross term Q_hat12"),
    ),
    Row(
        "eq4.87.C_star",
        ("3.6855", "1"),
        "§4.3.4, l. 5468",
        partial(_design_value, "C_star"),
        partial(_digits, "C* = [K, 1] N (4.71)"),
    ),
    Row(
        "eq4.88.Psi",
        (("1.2", "0.1"), ("-4.4226", "-0.3685")),
        "eq. 4.88, l. 5477",
        partial(_design_value, "Psi"),
        partial(_digits, "Psi = F - G (C*G)^-1 C*F"),
    ),
    Row("eq4.89.P", P_4_89, "eq. 4.89, l. 5485", partial(_design_value, "P"), _judge_P),
    Row("eq4.89.P_transposed", P_4_89, "eq. 4.89, l. 5485", _transposed_P, _judge_P_transposed),
    Row(
        "eq4.90.bound",
        Q_BOUND_4_90,
        "eq. 4.90, l. 5493",
        partial(_design_value, "q_bound"),
        _judge_bound,
    ),
    Row(
        "eq4.90.bound_transposed",
        Q_BOUND_4_90,
        "eq. 4.90, l. 5493",
        _q_bound_transposed,
        _judge_bound_transposed,
    ),
    Row(
        "eq4.90.bound_certified",
        Q_BOUND_4_90,
        "eq. 4.90, l. 5493; Theorem 4.8",
        _q_certified,
        _judge_certified,
    ),
)
FIGURE_4_10_TO_4_12_ROWS: tuple[Row, ...] = (
    Row(
        "fig4.10.x1_max",
        _read_off(10, "x1_max"),
        "Fig. 4.10, l. 5522",
        partial(_plotted_extreme, "x1_max"),
        partial(_judge_plotted, 10, "x1_max", "max of x1"),
    ),
    Row(
        "fig4.10.x2_min",
        _read_off(10, "x2_min"),
        "Fig. 4.10, l. 5522",
        partial(_plotted_extreme, "x2_min"),
        _judge_x2_min,
    ),
    *(
        Row(
            f"fig4.10.x{j}_final",
            0.0,  # the curves end on 0
            "Fig. 4.10, l. 5522",
            partial(_plot_end_state, j),
            partial(_judge_plot_end, f"x{j}"),
        )
        for j in (1, 2)
    ),
    Row("fig4.11.s_max", _read_off(11, "s_max"), "Fig. 4.11, l. 5560", _s_peak, _judge_s_peak),
    Row(
        "fig4.11.exits_after_entry",
        0,
        "Fig. 4.11, l. 5528-5531",
        _exits_after_entry,
        _judge_exits,
    ),
    Row(
        "fig4.11.s_final",
        0.0,  # |s_k| ends on 0
        "Fig. 4.11, l. 5560",
        _s_end,
        partial(_judge_plot_end, "|s_k|"),
    ),
    Row(
        "fig4.12.u_min",
        _read_off(12, "u_min"),
        "Fig. 4.12, l. 5583",
        partial(_plotted_extreme, "u_min"),
        partial(_judge_plotted, 12, "u_min", "min of u_k (u_0)"),
    ),
    Row(
        "fig4.12.u_max",
        _read_off(12, "u_max"),
        "Fig. 4.12, l. 5583",
        partial(_plotted_extreme, "u_max"),
        partial(_judge_plotted, 12, "u_max", "max of u_k"),
    ),
)


def entries() -> list[Entry]:
    figures = evaluate(FIGURE_4_1_TO_4_9_ROWS, runs())
    return (
        evaluate(EQ_4_36_4_37_ROWS + TABLE_4_1_ROWS, runs())
        + figures
        + _sign_at_zero(figures, evaluate(FIGURE_4_1_TO_4_9_ROWS, runs(sign0_is_1=True)))
        + evaluate(SEC_4_3_4_ROWS + FIGURE_4_10_TO_4_12_ROWS, state_dependent_runs())
    )
