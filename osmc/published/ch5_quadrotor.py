"""Chapter 5, quadrotor (§5.2.4, l. 6230-6600): Tables 5.3-5.4, eqs 5.27-5.33, Figs 5.6-5.9.

One closed-loop run of the published controller (thrust PID 5.24-5.25, yaw SMC 5.28,
cascaded SMC Case 1 after 5.31, Table 5.4) on the reduced model from the initial state of
Table 5.3, for the 50 s the figures show.

Figure readings. The reference text holds only the tick labels of Figs 5.6-5.9, not the
curves. Each range entry reads the axis: with MATLAB's automatic limits the curve's
extreme lies in the outermost tick interval (e.g. the z axis of Fig. 5.6 ends at 3 with
ticks 1 m apart, so max z is read as 2.5 +- 0.5); final values are read as "ends on the
target" with a quarter of the tick spacing. Where the reduced model's response lies
outside a reading, the entry is a mismatch and says why.

Choices: control period 1 ms (the sign laws chatter with an amplitude set by it, so force
peaks depend on it; positions and angles do not, see the tests), RK4 with 1 ms substeps,
initial velocities zero (Table 5.3 lists positions and angles only), C = 1 m
(:mod:`osmc.systems.quadrotor`). Fig. 5.8's rows are also computed under the reading
sat10 (``.reading.sat10``): Table 5.4's mu = 10, which no equation uses, taken as the
boundary layer sat(mu s) of the cascade law.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping

import numpy as np

from osmc.controllers.quadrotor_cascade import QuadrotorCascadeControl
from osmc.design.cascade import sliding_matrix
from osmc.design.quadrotor_cascade import (
    TABLE_5_4,
    QuadrotorCascadeDesign,
    quadrotor_cascade_design,
    required_switching_gain,
)
from osmc.metrics import settling_time
from osmc.parameters import Parameter, defaults, initial_state, state_parameters
from osmc.published import Entry, Row, Verdict, evaluate, judge_interval, reading_entries
from osmc.rollout import Rollout
from osmc.simulate import simulate
from osmc.systems.quadrotor import (
    STATE_NAMES,
    Quadrotor,
    QuadrotorCascadeForm,
    QuadrotorParameters,
    inputs_to_rotor_forces,
    to_cascade,
)

__all__ = [
    "CONTROL_DT",
    "DURATION",
    "FIGURES",
    "FIGURE_AXES",
    "PARAMETERS",
    "X0",
    "closed_loop",
    "controller_factory",
    "design",
    "entries",
    "observables",
]

# Table 5.3 (l. 6503-6510): x(0) = 2 m, y(0) = 1 m, z(0) = 0, theta = psi = phi = 0;
# velocities are not listed and are taken zero.
X0 = (2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
DURATION = 50.0  # s, the time axis of Figs 5.6-5.9 (l. 6560)
CONTROL_DT = 1e-3  # s, this project's choice

# Line of each figure's caption in the reference text.
_FIG_LINES = {"5.6": 6574, "5.7": 6616, "5.8": 6648, "5.9": 6665}  # the captions
# Settling bands: 2 % of the initial offset from the target.
_BAND = {"x": 0.04, "y": 0.02, "z": 0.06, "phi": math.radians(1.2)}
# The time after which the text takes phi (so T^(phi) of 5.31) as time invariant (l. 6580).
_INVARIANT_AFTER = 5.0  # s

# The parameters of the example: the initial state (units of STATE_NAMES), the run, and the
# Table 5.4 entries a user varies, by parameter name -> QuadrotorControlData field.
_UNITS = ("m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
_TABLE = {
    "M": ("M", "", "switching gain of the cascaded SMC (5.6)"),
    "rho": ("rho", "", "reaching margin rho of the cascaded SMC"),
    "lam": ("lam", "", "proportional reaching gain lambda of the cascaded SMC"),
    "epsilon": ("epsilon", "m/s^2", "linear band of sat in the thrust rate loop (5.25)"),
    "M_phi": ("M_phi", "rad/s^2", "switching gain of the yaw law (5.28)"),
    "z_d": ("z_d", "m", "desired altitude"),
    "phi_d": ("phi_d", "rad", "desired yaw"),
}
PARAMETERS = {
    **state_parameters(STATE_NAMES, X0, _UNITS),
    "duration": Parameter(DURATION, "s", "simulated time"),
    "control_dt": Parameter(CONTROL_DT, "s", "control period (u held over it)"),
    **{
        name: Parameter(float(getattr(TABLE_5_4, f)), unit, what)
        for name, (f, unit, what) in _TABLE.items()
    },
}
# The figures of the run.
FIGURES = ("fig5.6", "fig5.7", "fig5.8", "fig5.9")
# The printed y axes (lo, hi) of each figure, by signal (the angles of Fig. 5.7 in deg),
# and (_TICKS) their tick spacing: a reading puts an extreme in the outermost tick interval
# and a final value on its target to a quarter of a tick (the module docstring).
FIGURE_AXES: dict[str, dict[str, tuple[float, float]]] = {
    "fig5.6": {"x": (-2.0, 4.0), "y": (-1.0, 2.0), "z": (0.0, 3.0)},  # l. 6560-6574
    "fig5.7": {"theta": (-4.0, 2.0), "psi": (-2.0, 1.0), "phi": (0.0, 100.0)},  # l. 6600-6616
    "fig5.8": {  # l. 6625-6648
        "F1": (0.0, 20.0),
        "F2": (0.0, 20.0),
        "F3": (0.0, 10.0),
        "F4": (-10.0, 10.0),
    },
    "fig5.9": {"u1": (7.0, 13.0), "u1_d": (7.0, 13.0)},  # l. 6650-6665
}
_TICKS = {
    "fig5.6": {"x": 2.0, "y": 1.0, "z": 1.0},
    "fig5.7": {"theta": 2.0, "psi": 1.0, "phi": 50.0},
    "fig5.8": {"F1": 10.0, "F2": 10.0, "F3": 5.0, "F4": 10.0},
    "fig5.9": {"u1": 1.0, "u1_d": 1.0},
}


def design(
    plant_params: QuadrotorParameters | None = None,
    params: Mapping[str, float] | None = None,
    *,
    switching_epsilon: float = 0.0,
) -> QuadrotorCascadeDesign:
    """The §5.2.4 design for the plant ``plant_params`` (default: Table 5.3 with C = 1 m),
    e.g. the one read from the MJCF twin, with the values ``params`` of :data:`PARAMETERS`
    (default: the published ones; the design checks the initial state);
    ``switching_epsilon`` > 0 replaces the sign law by a boundary layer of that width."""
    params = defaults(PARAMETERS) if params is None else params
    data = dataclasses.replace(TABLE_5_4, **{f: params[name] for name, (f, _, _) in _TABLE.items()})
    return quadrotor_cascade_design(
        plant_params or QuadrotorParameters(),
        data,
        initial_state(params, STATE_NAMES),
        switching_epsilon=switching_epsilon,
    )


def controller_factory(
    plant: Quadrotor, params: Mapping[str, float]
) -> Callable[[], QuadrotorCascadeControl]:
    """Fresh controllers (thrust PID, yaw SMC, cascaded SMC) for the reduced ``plant`` with
    the values ``params`` of :data:`PARAMETERS`, designed once."""
    designed = design(plant.params, params)
    return lambda: QuadrotorCascadeControl(designed)


@functools.lru_cache(maxsize=2)
def closed_loop(switching_epsilon: float = 0.0) -> tuple[QuadrotorCascadeDesign, Rollout]:
    """The published design and its 50 s closed-loop rollout (deterministic; memoised);
    ``switching_epsilon`` > 0 replaces the sign law by a boundary layer of that width."""
    plant, params = Quadrotor(QuadrotorParameters()), defaults(PARAMETERS)
    designed = design(plant.params, params, switching_epsilon=switching_epsilon)
    rollout = simulate(
        plant,
        QuadrotorCascadeControl(designed),
        initial_state(params, STATE_NAMES),
        duration=params["duration"],
        control_dt=params["control_dt"],
        method="rk4",
    )
    return designed, rollout


def linear_altitude_step(design: QuadrotorCascadeDesign, t: np.ndarray) -> np.ndarray:
    """z(t) of the altitude loop when u1 = u1d exactly (5.24 with the tilt compensated):
    z'' = kz1 (z_d - z) + kz2 ∫(z_d - z) - kz3 z' - (K3/m) z', from rest at z = 0."""
    th, p = design.thrust, design.params
    num = [th.kp * th.reference, th.ki * th.reference]
    den = [1.0, th.kd + p.drag_z / p.mass, th.kp, th.ki]
    import scipy.signal  # lazily: importing it costs about 1 s

    _, z = scipy.signal.step(scipy.signal.lti(num, den), T=t)
    return z


def observables(design: QuadrotorCascadeDesign, rollout: Rollout) -> dict[str, float]:
    """What Figs 5.6-5.9 and the text's claims show, from one rollout (SI, angles in deg)."""
    t, X = rollout.t, rollout.x
    tc = rollout.t_control
    deg = np.degrees
    obs: dict[str, float] = {}
    for i, name in enumerate(("x", "y", "z")):
        obs[f"{name}_final"] = float(X[-1, i])
        obs[f"{name}_min"] = float(np.min(X[:, i]))
        obs[f"{name}_max"] = float(np.max(X[:, i]))
    obs["z_peak_time"] = float(t[np.argmax(X[:, 2])])
    for i, name in ((3, "theta"), (4, "psi"), (5, "phi")):
        obs[f"{name}_final_deg"] = float(deg(X[-1, i]))
        obs[f"{name}_min_deg"] = float(deg(np.min(X[:, i])))
        obs[f"{name}_max_deg"] = float(deg(np.max(X[:, i])))
    targets = {"x": 0.0, "y": 0.0, "z": design.data.z_d, "phi": design.data.phi_d}
    index = {"x": 0, "y": 1, "z": 2, "phi": 5}
    for name, band in _BAND.items():
        obs[f"{name}_settling"] = settling_time(
            t, X[:, index[name]], band=band, final=targets[name]
        )
    after5 = t >= _INVARIANT_AFTER
    obs["phi_dot_max_after_5s"] = float(np.max(np.abs(X[after5, 11])))
    obs["phi_error_max_after_5s_deg"] = float(deg(np.max(np.abs(X[after5, 5] - design.data.phi_d))))
    F = np.column_stack([rollout.signal(f"F{i}") for i in range(1, 5)])
    for i in range(4):
        obs[f"F{i + 1}_max"] = float(np.max(F[:, i]))
        obs[f"F{i + 1}_min"] = float(np.min(F[:, i]))
        obs[f"F{i + 1}_0"] = float(F[0, i])
        obs[f"F{i + 1}_final_mean"] = float(np.mean(F[tc >= DURATION - 1.0, i]))
    obs["F_final_ptp"] = float(np.max(np.ptp(F[tc >= DURATION - 1.0], axis=0)))
    obs["F_min"] = float(np.min(F))
    obs["F_min_time"] = float(tc[np.unravel_index(np.argmin(F), F.shape)[0]])
    u1, u1d = rollout.signal("u1"), rollout.signal("u1_d")
    for i in range(4):
        obs[f"u{i + 1}_0"] = float(rollout.u[0, i])
    obs["u1_min"] = float(np.min(u1))
    obs["u1_final"] = float(u1[-1])
    obs["u1_tracking_max"] = float(np.max(np.abs(u1 - u1d)))
    obs["u1_rate_max"] = float(np.max(np.abs(np.diff(u1)) / np.diff(tc)))
    tilt = np.cos(X[:-1, 3]) * np.cos(X[:-1, 4])
    g = design.params.gravity
    # First time from which 5.29 holds to the end of the run (nan if it fails at the end).
    obs["eta_time"] = settling_time(tc, u1 - g / tilt, band=design.data.eta)
    obs["thrust_vertical_min"] = float(np.min(u1 * tilt))
    s = np.column_stack([rollout.signal("s1"), rollout.signal("s2")])
    obs["s_max_after_1s"] = float(np.max(np.abs(s[tc >= 1.0])))
    obs["s_phi_max_after_1s"] = float(np.max(np.abs(rollout.signal("s_phi")[tc >= 1.0])))
    # The text's M(x) of 5.6 along the run (every 10th control sample, with the held u1):
    # its maximum, and the first time from which the printed constant M meets it to the end
    # (nan when it fails at the end).
    data, every = design.data, 10
    needed = np.array(
        [
            required_switching_gain(
                design.bounds, data.c, data.rho, to_cascade(X[k].tolist(), float(u1[k]))
            )
            for k in range(0, len(tc), every)
        ]
    )
    short = needed > data.M
    obs["gain_needed_max"] = float(np.max(needed))
    if short[-1]:
        obs["gain_met_from"] = float("nan")
    else:
        late = np.nonzero(short)[0]
        obs["gain_met_from"] = float(tc[::every][late[-1] + 1] if late.size else tc[0])
    return obs


def _axis(fig: str, signal: str) -> tuple[float, float, float]:
    """(lo, hi, tick) of the printed axis of ``signal`` in ``fig`` (:data:`FIGURE_AXES`)."""
    return (*FIGURE_AXES[fig][signal], _TICKS[fig][signal])


def _axis_text(fig: str, signal: str) -> str:
    lo, hi, _ = _axis(fig, signal)
    return f"axis [{lo:g}, {hi:g}]"


def _top(fig: str, signal: str) -> tuple[float, float, str]:
    """The reading of a maximum: the outermost tick interval (hi - tick, hi]."""
    _, hi, tick = _axis(fig, signal)
    return (hi - tick, hi, "(]")


def _bottom(fig: str, signal: str) -> tuple[float, float, str]:
    """The reading of a minimum: the outermost tick interval [lo, lo + tick)."""
    lo, _, tick = _axis(fig, signal)
    return (lo, lo + tick, "[)")


def _ends_on(fig: str, signal: str, target: float) -> tuple[float, float, str]:
    """The reading of a final value: ``target`` to a quarter of the tick spacing."""
    quarter = _axis(fig, signal)[2] / 4.0
    return (target - quarter, target + quarter, "[]")


def _judge_reading(ours: float, interval: tuple[float, float, str]) -> str:
    """:func:`judge_interval` on a reading (lo, hi, kind): an open end ('(' or ')') is moved
    to the next float inside, so that ours on it lies outside."""
    lo, hi, kind = interval
    lo_in = math.nextafter(lo, math.inf) if kind[0] == "(" else lo
    hi_in = math.nextafter(hi, -math.inf) if kind[1] == ")" else hi
    return judge_interval(ours, lo_in, hi_in)


def _judge_all(values: list[float], intervals: list[tuple[float, float]]) -> str:
    """``figure-only`` when every value lies in its closed interval, else ``mismatch``."""
    statuses = {judge_interval(v, lo, hi) for v, (lo, hi) in zip(values, intervals, strict=True)}
    return "figure-only" if statuses == {"figure-only"} else "mismatch"


def _initial_cascade_norms(u1_0: float) -> tuple[float, float]:
    """(||E1||, ||x4||) of 5.6 at X0 with thrust u1(0): E1 = (x1, x2, f1(x3)) of 5.31."""
    x = to_cascade(list(X0), u1_0)
    f1 = (math.sin(x[4]) * math.cos(x[5]), math.sin(x[5]))
    return math.sqrt(sum(v * v for v in (*x[0:4], *f1))), math.hypot(x[6], x[7])


def _gain_slope(design: QuadrotorCascadeDesign) -> float:
    b, (c1, c2, c3) = design.bounds, design.data.c
    return c1 * b.d1 + c2 * b.d2 + c3 * (b.beta1 * b.d1 + b.beta2 * b.d2)


def _fmt_eigs(eigs: np.ndarray) -> str:
    vals = sorted({complex(round(v.real, 6), round(abs(v.imag), 6)) for v in eigs}, key=abs)
    return ", ".join(f"{v.real:g}" + (f" +- {v.imag:g}i" if v.imag else "") for v in vals)


def _moment_factor_interval(
    a: list[float], b: list[float], bounds: list[tuple[float, float]]
) -> tuple[float, float]:
    """The interval of C > 0 for which lo_i <= a_i + b_i / C <= hi_i for every i
    (empty when lo > hi), via w = 1/C > 0."""
    w_lo, w_hi = 0.0, math.inf
    for ai, bi, (lo, hi) in zip(a, b, bounds, strict=True):
        if bi == 0.0:  # exact: b_i = +-u4 I_yaw / (4 C_m), a product, is 0 only for u4 = 0
            if not lo <= ai <= hi:
                return math.inf, 0.0
            continue
        w1, w2 = (lo - ai) / bi, (hi - ai) / bi
        w_lo, w_hi = max(w_lo, min(w1, w2)), min(w_hi, max(w1, w2))
    if w_lo > w_hi or w_hi <= 0.0:
        return math.inf, 0.0
    return (1.0 / w_hi, 1.0 / w_lo if w_lo > 0.0 else math.inf)


# ---------------------------------------------------------------------------- the catalogue
_SOURCE = {f"fig{fig}": f"Fig. {fig}, l. {line}" for fig, line in _FIG_LINES.items()}
_PLANT = QuadrotorParameters()  # Table 5.3 with C = 1 m, the plant of the run
_HOVER = _PLANT.mass * _PLANT.gravity / 4.0  # N, each rotor's thrust at hover
_PHI_D_DEG = round(math.degrees(TABLE_5_4.phi_d), 9)  # deg, without binary noise
# What the text says lambda_min(Q)/(2 lambda_max(P)) equals (l. 5993): lambda_left(-A_n1)
# of Table 5.4's c, A_n1 of eq. 5.9 as the design builds it (n = 2).
_LAMBDA_LEFT = float(
    np.min((-np.linalg.eigvals(sliding_matrix(TABLE_5_4.c, QuadrotorCascadeForm.n))).real)
)
_NO_OVERSHOOT = "ours reaches the target without crossing it"
# 5.6 and 5.28 print sign; Table 5.4 lists mu = 10, which no equation of §5.2.4 uses. The
# reading sat10 takes it as the boundary layer of the cascade law, sign(s) -> sat(mu s)
# (quadrotor_cascade_design's switching_epsilon = 1/mu); the yaw law keeps its sgn.
_SAT10_EPSILON = 1.0 / TABLE_5_4.mu
_SAT10 = (
    f"sign(s) of the cascade law 5.6 replaced by sat(mu s) with Table 5.4's mu = "
    f"{TABLE_5_4.mu:g} (boundary layer {_SAT10_EPSILON:g}; the yaw law 5.28 keeps sgn), held "
    f"{CONTROL_DT * 1e3:g} ms"
)
_SIGN_1MS = f"the printed sign of 5.6 and sgn of 5.28, held {CONTROL_DT * 1e3:g} ms (our period)"
_SWITCHING_TEXT = (
    f"5.6 (l. 5921) and 5.28 (l. 6371) print sign and sgn, and Table 5.4's mu = "
    f"{TABLE_5_4.mu:g} (l. 6518) enters no equation of §5.2.4 (the text names no control "
    f"period: {CONTROL_DT * 1e3:g} ms is ours)"
)


@dataclasses.dataclass(frozen=True)
class Runs:
    """What the rows are computed from: a design and what Figs 5.6-5.9 and the text's claims
    show of its 50 s run (:func:`observables`)."""

    design: QuadrotorCascadeDesign
    obs: Mapping[str, float]

    def altitude_step(self) -> tuple[np.ndarray, np.ndarray]:
        """t and z(t) of the linear altitude loop (:func:`linear_altitude_step`) over the
        figures' 50 s."""
        t = np.linspace(0.0, DURATION, 50001)
        return t, linear_altitude_step(self.design, t)


@functools.cache
def runs(switching_epsilon: float = 0.0) -> Runs:
    """The runs of :func:`closed_loop` with ``switching_epsilon`` (0: the printed sign law)."""
    design, rollout = closed_loop(switching_epsilon)
    return Runs(design, observables(design, rollout))


@functools.lru_cache(maxsize=1)
def switching_law_run() -> tuple[QuadrotorCascadeDesign, Rollout]:
    """The design and 50 s rollout of the reading sat10 (:func:`closed_loop` with the
    boundary layer 1/mu of Table 5.4)."""
    return closed_loop(_SAT10_EPSILON)


# -- how ours is computed
def _observed(name: str, runs: Runs) -> float:
    return runs.obs[name]


def _observed_list(names: tuple[str, ...], runs: Runs) -> list[float]:
    return [runs.obs[name] for name in names]


def _required_gain(runs: Runs) -> float:
    """The switching gain 5.6 at the initial state of Table 5.3."""
    return runs.design.initial_required_gain


def _gamma_and_lambda_left(runs: Runs) -> list[float]:
    return [runs.design.cascade.gamma, runs.design.cascade.lambda_left]


def _lyapunov_margin(runs: Runs) -> float:
    return runs.design.cascade.lyapunov_margin


# -- how it is judged
def _meets_the_gain_of_5_6(printed: float, ours: float, runs: Runs) -> Verdict:
    """5.6 makes M a function of the state, the table prints a constant. It is a 5.6 gain
    where it meets 5.6 along the whole run (match); where it falls short only until a time
    after which it holds, and the loop converges, the printed constant is not shown wrong
    and ours depends on where 5.6 is evaluated (not-reproducible); otherwise (it fails at
    the end, or the loop does not converge) a mismatch."""
    design, obs = runs.design, runs.obs
    cd, b, data = design.cascade, design.bounds, design.data
    e1_limit = (data.M - data.rho) / (cd.M_E if cd.M_E else _gain_slope(design))
    e1_0, x4_0 = _initial_cascade_norms(obs["u1_0"])
    # Convergence: x and y end inside their 2 % settling bands (nan: they do not).
    settle_xy = (obs["x_settling"], obs["y_settling"])
    converges = all(math.isfinite(v) for v in settle_xy)
    outcome = (
        f"the loop converges anyway (x, y inside their 2 % bands from {settle_xy[0]:.2f} s, "
        f"{settle_xy[1]:.2f} s), so M = {data.M:g} is not shown wrong; the text does not say "
        f"at which state it took the constant from the state-dependent 5.6, and ours (5.6 at "
        "Table 5.3's initial state) is that choice"
        if converges
        else "and x, y do not settle within the run"
    )
    met_from = obs["gain_met_from"]
    gain_ok = data.M >= max(ours, obs["gain_needed_max"])
    if gain_ok:
        status = "match"
    elif converges and math.isfinite(met_from):
        status = "not-reproducible"
    else:
        status = "mismatch"
    return status, (
        "the switching gain 5.6 the text defines, (c1 d1 + c2 d2) ||E1|| + beta3 d4 "
        f"||x4|| + rho with d1 = k/(g - eta) = {b.d1:.4f}, d2 = {b.d2:.4f} (5.32-5.33), "
        f"at the initial state of Table 5.3 (||E1|| = {e1_0:.4f} with u1(0) = "
        f"{obs['u1_0']:g} m/s^2, ||x4|| = {x4_0:g}): the printed constant M = "
        f"{data.M:g} meets it only for ||E1|| <= {e1_limit:.4f}, "
        + (
            f"which holds along the run (5.6 at most {obs['gain_needed_max']:.4g})"
            if gain_ok
            else "so the sufficient condition of Theorem 5.1 fails at t = 0"
            + (
                f" and holds from t = {met_from:.3g} s to the end (5.6 along the run "
                f"peaks at {obs['gain_needed_max']:.4g} before)"
                if math.isfinite(met_from)
                else " and at the end of the run"
            )
            + "; "
            + outcome
        )
        + " (the state-dependent variant is tested)"
    )


def _gamma_below_lambda_left(printed: None, ours: list[float], runs: Runs) -> Verdict:
    cd = runs.design.cascade
    c = ", ".join(f"{v:g}" for v in runs.design.data.c)
    return ("match" if cd.text_condition else "mismatch"), (
        f"[gamma, lambda_left]: the text's condition gamma = max(d1, d2) < "
        f"lambda_left(-A_n1) (l. 5905) with c = ({c}), eigenvalues "
        f"{_fmt_eigs(cd.eigenvalues)} " + ("holds" if cd.text_condition else "fails")
    )


def _equals_lambda_left(printed: float, ours: float, runs: Runs) -> Verdict:
    cd = runs.design.cascade
    equal = math.isclose(ours, cd.lambda_left, rel_tol=1e-9)
    return ("match" if equal else "thesis-error"), (
        "lambda_min(Q)/(2 lambda_max(P)) with Q = I, P A_n1 + A_n1' P = -I: the text "
        f"says it equals lambda_left(-A_n1) = {cd.lambda_left:g} (l. 5993; judged to a "
        "relative 1e-9), true only for a normal matrix; "
        f"for this companion A_n1 it is {ours:.4f} "
        + ("<" if ours < cd.gamma else ">=")
        + f" gamma = {cd.gamma:.4f}, so the proof's condition (5.11) "
        + ("holds" if cd.lyapunov_condition else "does not hold")
        + " for the quadrotor"
        + ("" if equal else "; thesis-error (false claim): the stated equality fails for A_n1")
    )


def _rate_bound_holds(printed: float, ours: float, runs: Runs) -> Verdict:
    ok = ours <= printed
    return ("match" if ok else "mismatch"), (
        "max |u1'| over the run against the bound |u1'| <= k of 5.27 "
        + ("(holds)" if ok else "(violated)")
    )


def _thrust_bound_holds(printed: float, ours: float, runs: Runs) -> Verdict:
    ok = ours >= printed
    return ("match" if ok else "mismatch"), (
        "min over the run of u1 cos(theta) cos(psi) against g - eta of 5.30 (the bound behind "
        "d1, d2 of 5.32-5.33) " + ("(holds from t = 0)" if ok else "(violated)")
    )


def _holds_after_some_time(printed: None, ours: float, runs: Runs) -> Verdict:
    """5.29 "after some time": from t_eta on to the end, t_eta within the 5 s after which
    the text takes T^(phi) of 5.31 time invariant (l. 6580), the same design step."""
    ok = ours <= _INVARIANT_AFTER  # False for nan (violated at the end)
    return ("match" if ok else "mismatch"), (
        f"first time from which |u1 - g/(cos theta cos psi)| <= eta = {runs.design.data.eta:g} "
        "holds to the end of the run; the text assumes it 'after some time' (5.29), "
        f"criterion: from at most {_INVARIANT_AFTER:g} s on, when the text takes T^(phi) "
        "of 5.31 time invariant (l. 6580): " + ("holds" if ok else "fails")
    )


def _phi_settles_first(printed: None, ours: list[float], runs: Runs) -> Verdict:
    obs = runs.obs
    phi_first = obs["phi_settling"] < min(obs["x_settling"], obs["y_settling"], obs["z_settling"])
    earlier = [n for n in ("x", "y", "z") if obs[f"{n}_settling"] <= obs["phi_settling"]]
    later = [n for n in ("x", "y", "z") if n not in earlier]
    yaw_pole = -runs.design.yaw.c
    slowest_cascade = float(np.max(runs.design.cascade.eigenvalues.real))
    return ("match" if phi_first else "mismatch"), (
        "2 % settling times [phi, x, y, z] (s): the text says phi converges faster "
        "than the other states (l. 6578); "
        + (
            "it does"
            if phi_first
            else f"{' and '.join(earlier) or 'none'} settle first: on its surface the "
            f"yaw error decays as exp({yaw_pole:g} t) (c_phi), on theirs the cascade "
            "errors as "
            f"exp({slowest_cascade:g} t) or faster (c of Table 5.4); "
            + (
                f"only {', '.join(n + ' (PID)' if n == 'z' else n for n in later)} settles later"
                if later
                else "none settles later"
            )
        )
    )


def _phi_invariant_after_5s(printed: None, ours: list[float], runs: Runs) -> Verdict:
    """phi "time invariant after 5 s": inside its 2 % settling band for every t >= 5 s."""
    band_deg = math.degrees(_BAND["phi"])
    ok = ours[1] <= band_deg
    return ("match" if ok else "mismatch"), (
        f"[max |phi'| (rad/s), max |phi - phi_d| (deg)] for t >= {_INVARIANT_AFTER:g} "
        f"s: the text takes phi time invariant after {_INVARIANT_AFTER:g} s (l. 6580); "
        f"criterion: phi stays inside its 2 % settling band ({band_deg:.3g} deg): "
        + ("holds" if ok else "fails")
    )


def _u1_tracks_u1d(printed: None, ours: float, runs: Runs) -> Verdict:
    """The claim 'u1 tracks u1d': the curves coincide at Fig. 5.9's resolution (a quarter
    tick)."""
    k, rate_max = runs.design.data.k, runs.obs["u1_rate_max"]
    tick = _TICKS["fig5.9"]["u1"]
    ok = ours <= tick / 4.0
    return ("match" if ok else "mismatch"), (
        "max |u1 - u1d|: 'u1 successfully tracks u1d with a small time delay' "
        f"(l. 6584); criterion: at most a quarter of Fig. 5.9's {tick:g} m/s^2 "
        f"tick ({tick / 4.0:g}), where the two curves coincide: "
        + ("holds" if ok else "fails")
        + (
            f"; the rate bound k = {k:g} is never reached (max |u1'| = {rate_max:.4g}, "
            "eq5.27.u1_rate_max)"
            if rate_max < k
            else f"; u1' reaches the rate bound k = {k:g} (eq5.27.u1_rate_max)"
        )
    )


def _read_off(
    interval: tuple[float, float, str],
    what: str,
    why: str | Callable[[Runs], str],
    printed: float,
    ours: float,
    runs: Runs,
) -> Verdict:
    """A figure reading as an interval (lo, hi, kind), kind '[]', '(]' or '[)' saying which
    ends belong to it, judged by :func:`judge_interval` (ours outside is a mismatch, and
    ``why``, a text or a function of the runs giving it, says why where given)."""
    lo, hi, kind = interval
    status = _judge_reading(ours, interval)
    inside = status == "figure-only"
    reason = f"{what}: read as {kind[0]}{lo:g}, {hi:g}{kind[1]}; ours is " + (
        "inside" if inside else "outside"
    )
    if not inside and why:
        reason += ": " + (why(runs) if callable(why) else why)
    return status, reason


def _z_overshoots(runs: Runs) -> str:
    _, z_lin = runs.altitude_step()
    z_d, z_peak = runs.design.data.z_d, float(np.max(z_lin))
    return (
        "with u1 = u1d, 5.24 and the Table 5.4 gains make z a linear PID loop whose step "
        f"response peaks at {z_peak:.3f} m ({100 * (z_peak / z_d - 1):.0f} % overshoot), so "
        f"a z axis ending at {z_d:g} m is not the response of 5.24 (ours peaks at "
        f"{runs.obs['z_max']:.3f} m at {runs.obs['z_peak_time']:.2f} s)"
    )


def _reaching_tilts(runs: Runs) -> str:
    obs = runs.obs
    tilt = max(abs(obs["theta_min_deg"]), abs(obs["theta_max_deg"]))
    return (
        f"the reaching phase of the cascade law (s(0) = c1 x1(0), M = {runs.design.data.M:g}, "
        "sign law) tilts "
        f"the body by up to {tilt:.1f} deg while x, y converge within "
        f"{max(obs['x_settling'], obs['y_settling']):.1f} s"
    )


def _chatter(runs: Runs) -> str:
    p = runs.design.params
    yaw_force = p.inertia_yaw * runs.design.yaw.M / (4 * p.moment_factor)
    return (
        f"the sign laws 5.6 and 5.28 sampled at {CONTROL_DT * 1e3:g} ms chatter (u2, u3 by "
        f"+-M, u4 by +-M_phi: +-{yaw_force:.3g} N per rotor from yaw alone), so peaks depend "
        "on the control period; the reaching transient adds the rest"
    )


def _pid_dip(runs: Runs) -> str:
    p = runs.design.params
    t, z = runs.altitude_step()
    z_dot = np.gradient(z, t)
    u1d_lin = p.gravity + np.gradient(z_dot, t) + p.drag_z / p.mass * z_dot  # = PID + g (5.24)
    return (
        f"with u1 = u1d the PID loop's u1d = g + z'' + (K3/m) z' has its minimum "
        f"{float(np.min(u1d_lin)):.3f} m/s^2; going below {_bottom('fig5.9', 'u1')[1]:g} "
        "needs a harder braking of z than 5.24 with Table 5.4 gives"
    )


def _forces_at_t0(printed: None, ours: list[float], runs: Runs) -> Verdict:
    """t = 0: fixed by the laws (u2, u3 at full switching gain), independent of control_dt.
    F_i(0) = a_i + b_i / C (inverse of 5.21): a from (u1, u2, u3), b from u4 at C = 1."""
    p = runs.design.params
    bounds = [FIGURE_AXES["fig5.8"][f"F{i}"] for i in range(1, 5)]
    u0 = [runs.obs[f"u{i}_0"] for i in range(1, 5)]
    unit_c = dataclasses.replace(p, moment_factor=1.0)
    a = inputs_to_rotor_forces([u0[0], u0[1], u0[2], 0.0], unit_c).tolist()
    b = inputs_to_rotor_forces([0.0, 0.0, 0.0, u0[3]], unit_c).tolist()
    c_lo, c_hi = _moment_factor_interval(a, b, bounds)
    span = f"C in [{c_lo:.3g}, {c_hi:.3g}] m" if c_lo <= c_hi else "no C > 0"
    f4_axis = bounds[3][0]
    if a[3] + b[3] / p.moment_factor < f4_axis:
        c_f4 = abs(b[3]) / (a[3] - f4_axis) if a[3] > f4_axis else math.inf
        f4_note = (
            f"; F4(0) = {a[3]:.3f} - {abs(b[3]):.3f}/C N is below the {f4_axis:g} N end of its "
            f"axis for every C < {c_f4:.3g} m"
        )
    else:
        f4_note = ""
    return _judge_all(ours, bounds), (
        "[F1..F4](0) from 5.21 inverted at u(0) = ("
        + ", ".join(f"{v:.6g}" for v in u0)
        + ") (independent of the control period); F_i(0) = a_i + b_i / C, and "
        + f"{span} would put all four inside their axes"
        + f4_note
    )


def _negative_thrust(printed: float, ours: float, runs: Runs) -> Verdict:
    """F4's axis [-10, 10] N with ticks 10: its minimum lies in the lower tick interval."""
    lo, hi, tick = _axis("fig5.8", "F4")
    status = judge_interval(ours, lo, lo + tick)
    return status, (
        f"min over rotors and time of F_i (at t = {runs.obs['F_min_time']:.3f} s); Fig. 5.8 "
        f"shows F4 < 0 (axis [{lo:g}, {hi:g}] N: read as [{lo:g}, {lo + tick:g}]); ours is "
        + ("inside" if status == "figure-only" else "outside")
        + "; the reduced model allows negative thrust, which a fixed-pitch rotor "
        "cannot give; " + _chatter(runs)
    )


def _ends_on_hover(printed: float, ours: list[float], runs: Runs) -> Verdict:
    """Ending on the target: to a quarter of each rotor's tick spacing (module docstring)."""
    quarter = [_TICKS["fig5.8"][f"F{i}"] / 4.0 for i in range(1, 5)]
    status = _judge_all(ours, [(printed - q, printed + q) for q in quarter])
    return status, (
        f"mean of F1..F4 over the last second, read as ending on the hover thrust m g "
        f"/ 4 = {printed:g} N to a quarter of each axis's tick (+-"
        + ", ".join(f"{q:g}" for q in quarter)
        + " N); ours "
        + ("is inside" if status == "figure-only" else "is outside")
        + f"; the sign-law chatter (peak-to-peak up to {runs.obs['F_final_ptp']:.3g} N in that "
        "second) averages out"
    )


def _figure_row(
    key: str,
    interval: tuple[float, float, str],
    what: str,
    *,
    why: str | Callable[[Runs], str] = "",
    unit: str,
) -> Row:
    """The row of a figure reading of the observable the key ends in (``fig5.6.x_max``:
    ``x_max``), judged by :func:`_read_off` on ``interval``; printed is its midpoint."""
    fig, name = key.rsplit(".", 1)
    return Row(
        key,
        _middle(interval),
        _SOURCE[fig],
        functools.partial(_observed, name),
        functools.partial(_read_off, interval, what, why),
        unit,
    )


def _final_rows(
    fig: str, unit: str, targets: tuple[tuple[str, float, str], ...]
) -> tuple[Row, ...]:
    """The rows of the final values of ``fig``, each (signal, target, how the reason names
    the target) read as ending on its target; an angle's observable is in deg."""
    suffix = "_deg" if unit == "deg" else ""
    return tuple(
        _figure_row(
            f"{fig}.{name}_final{suffix}",
            _ends_on(fig, name, target),
            f"{name}(50 s), ends on {target_text} ({_ticks(fig, name)} {unit})",
            unit=unit,
        )
        for name, target, target_text in targets
    )


def _middle(interval: tuple[float, float, str]) -> float:
    return 0.5 * (interval[0] + interval[1])


def _ticks(fig: str, signal: str) -> str:
    """The tick spacing of ``signal``'s axis in ``fig`` as a reason states it."""
    return f"ticks {_TICKS[fig][signal]:g}"


DESIGN_ROWS: tuple[Row, ...] = (
    Row(
        "table5.4.M",
        TABLE_5_4.M,
        "Table 5.4, l. 6519; eq. 5.6, l. 5925",
        _required_gain,
        _meets_the_gain_of_5_6,
    ),
    Row(
        "sec5.2.4.gamma_vs_lambda_left",
        None,
        "Table 5.4, l. 6518; l. 5905, l. 6484-6488",
        _gamma_and_lambda_left,
        _gamma_below_lambda_left,
    ),
    Row(
        "sec5.2.4.lyapunov_ratio",
        _LAMBDA_LEFT,
        "eq. 5.11, l. 5985-5995; Table 5.4",
        _lyapunov_margin,
        _equals_lambda_left,
    ),
)
CLAIM_ROWS: tuple[Row, ...] = (
    Row(
        "eq5.27.u1_rate_max",
        TABLE_5_4.k,
        "eq. 5.27, l. 6366; Table 5.4",
        functools.partial(_observed, "u1_rate_max"),
        _rate_bound_holds,
        "m/s^3",
    ),
    Row(
        "eq5.30.thrust_vertical_min",
        _PLANT.gravity - TABLE_5_4.eta,
        "eq. 5.30, l. 6400; Table 5.4 (eta = 1)",
        functools.partial(_observed, "thrust_vertical_min"),
        _thrust_bound_holds,
        "m/s^2",
    ),
    Row(
        "eq5.29.eta_time",
        None,
        "eq. 5.29, l. 6394",
        functools.partial(_observed, "eta_time"),
        _holds_after_some_time,
        "s",
    ),
    Row(
        "fig5.7.phi_settles_first",
        None,
        f"{_SOURCE['fig5.7']}; l. 6578",
        functools.partial(_observed_list, tuple(f"{n}_settling" for n in ("phi", "x", "y", "z"))),
        _phi_settles_first,
        "s",
    ),
    Row(
        "fig5.7.phi_constant_after_5s",
        None,
        f"{_SOURCE['fig5.7']}; l. 6580",
        functools.partial(_observed_list, ("phi_dot_max_after_5s", "phi_error_max_after_5s_deg")),
        _phi_invariant_after_5s,
    ),
    Row(
        "fig5.9.u1_tracking",
        None,
        f"{_SOURCE['fig5.9']}; l. 6584",
        functools.partial(_observed, "u1_tracking_max"),
        _u1_tracks_u1d,
        "m/s^2",
    ),
)
# The figures' readings (module docstring): an extreme in the outermost tick interval of its
# axis, a final value on its target to a quarter of the tick spacing.
FIG_5_6_5_7_ROWS: tuple[Row, ...] = (
    *_final_rows("fig5.6", "m", (("x", 0.0, "0"), ("y", 0.0, "0"), ("z", TABLE_5_4.z_d, "z_d"))),
    *(
        row
        for name, x0 in (("x", X0[0]), ("y", X0[1]))
        for row in (
            _figure_row(
                f"fig5.6.{name}_max",
                _top("fig5.6", name),
                f"max {name}, {_axis_text('fig5.6', name)} with {_ticks('fig5.6', name)} m: the "
                f"curve rises above {name}(0) = {x0:g}",
                why=_NO_OVERSHOOT,
                unit="m",
            ),
            _figure_row(
                f"fig5.6.{name}_min",
                _bottom("fig5.6", name),
                f"min {name}, {_axis_text('fig5.6', name)}: the curve goes below 0",
                why=_NO_OVERSHOOT,
                unit="m",
            ),
        )
    ),
    _figure_row(
        "fig5.6.z_max",
        _top("fig5.6", "z"),
        f"max z, {_axis_text('fig5.6', 'z')} with {_ticks('fig5.6', 'z')} m",
        why=_z_overshoots,
        unit="m",
    ),
    *(
        row
        for name in ("theta", "psi")
        for row in (
            _figure_row(
                f"fig5.7.{name}_min_deg",
                _bottom("fig5.7", name),
                f"min {name}, {_axis_text('fig5.7', name)} deg with {_ticks('fig5.7', name)}",
                why=_reaching_tilts,
                unit="deg",
            ),
            _figure_row(
                f"fig5.7.{name}_max_deg",
                _top("fig5.7", name),
                f"max {name}, {_axis_text('fig5.7', name)} deg",
                why=_reaching_tilts,
                unit="deg",
            ),
        )
    ),
    *_final_rows(
        "fig5.7",
        "deg",
        (
            ("theta", 0.0, "0"),
            ("psi", 0.0, "0"),
            ("phi", _PHI_D_DEG, f"phi_d = {_PHI_D_DEG:g} deg"),
        ),
    ),
    _figure_row(
        "fig5.7.phi_max_deg",
        _top("fig5.7", "phi"),
        f"max phi, {_axis_text('fig5.7', 'phi')} deg with {_ticks('fig5.7', 'phi')}",
        unit="deg",
    ),
)
FIG_5_8_ROWS: tuple[Row, ...] = (
    *(
        _figure_row(
            f"fig5.8.F{i}_{end}",
            extreme("fig5.8", f"F{i}"),
            f"{end} F{i}, {_axis_text('fig5.8', f'F{i}')} N with {_ticks('fig5.8', f'F{i}')}",
            why=_chatter,
            unit="N",
        )
        for i in range(1, 5)
        for end, extreme in (("max", _top), ("min", _bottom))
    ),
    Row(
        "fig5.8.F_t0",
        None,
        f"{_SOURCE['fig5.8']}; eq. 5.21",
        functools.partial(_observed_list, tuple(f"F{i}_0" for i in range(1, 5))),
        _forces_at_t0,
        "N",
    ),
    Row(
        "fig5.8.F_min",
        _middle(_bottom("fig5.8", "F4")),  # F4's lowest tick interval (judged closed)
        _SOURCE["fig5.8"],
        functools.partial(_observed, "F_min"),
        _negative_thrust,
        "N",
    ),
    Row(
        "fig5.8.F_final_mean",
        _HOVER,
        _SOURCE["fig5.8"],
        functools.partial(_observed_list, tuple(f"F{i}_final_mean" for i in range(1, 5))),
        _ends_on_hover,
        "N",
    ),
)
FIG_5_9_ROWS: tuple[Row, ...] = (
    _figure_row(
        "fig5.9.u1_0",
        _top("fig5.9", "u1"),
        f"u1(0) = u1d(0) = kz1 z_d + g (l. 6364), {_axis_text('fig5.9', 'u1')} with "
        f"{_ticks('fig5.9', 'u1')}",
        unit="m/s^2",
    ),
    _figure_row(
        "fig5.9.u1_min",
        _bottom("fig5.9", "u1"),
        f"min u1, {_axis_text('fig5.9', 'u1')}",
        why=_pid_dip,
        unit="m/s^2",
    ),
    _figure_row(
        "fig5.9.u1_final",
        _ends_on("fig5.9", "u1", _PLANT.gravity),
        f"u1(50 s), ends on the hover value g ({_ticks('fig5.9', 'u1')})",
        unit="m/s^2",
    ),
)
ROWS: tuple[Row, ...] = DESIGN_ROWS + CLAIM_ROWS + FIG_5_6_5_7_ROWS + FIG_5_8_ROWS + FIG_5_9_ROWS


def entries() -> list[Entry]:
    """The rows on the published run, and Fig. 5.8's rows under the reading sat10 (the rows
    whose reasons name the sign-law chatter, and the rest of the figure); no other row of
    the run changes verdict under it (tested)."""
    return evaluate(ROWS, runs()) + reading_entries(
        evaluate(FIG_5_8_ROWS, runs()),
        evaluate(FIG_5_8_ROWS, runs(_SAT10_EPSILON)),
        "sat10",
        detail_format=".3g",
        unit=" N",
        reading=_SAT10,
        base_name="sign_1ms",
        base_reading=_SIGN_1MS,
        supported="sign_1ms",
        evidence=_SWITCHING_TEXT,
    )
