"""Chapter 2, lane change (§2.7.2): a_y, a_eta, b_v, Table 2.4's C_r, eq. 2.77, Figs 2.9-2.11.

The minimum-energy OSMC is designed on the nominal lateral model (eqs 2.95-2.96) derived
from the bicycle model, then drives (a) the nominal model and (b) the nonlinear bicycle
model for 3 s from straight running at 30 m/s. Figs 2.9-2.11 show the nonlinear run (Fig.
2.10 plots U, which the nominal model does not have).

Problem data the text gives: U = 30 m/s (l. 2634), the terminal constraints y_E(0) = 0,
y_E(3) = 5 m, eta(0) = eta(3) = 0 (l. 2620), Table 2.4 (l. 2622-2632). What it does not give, and
what we chose:
- the surface C, gain M and boundary layer epsilon of the example: C = [2, 1] and M = 15
  of the chapter's conventional SMC (eq. 2.55, l. 1948) and epsilon = 0.1 of §2.5.3
  (l. 1932). C = [2, 1] (c1 > 0) lets the sliding motion correct a lateral-position
  error, which Table 2.1's C = [0, 1] cannot. The nominal closed loop does not depend on
  them (it follows x*, u* exactly); the nonlinear run does.
- the control period: 1 ms (the text's law is continuous-time); with M/epsilon = 150 the
  sampled boundary layer has (M/epsilon) dt = 0.15.
- C_r, the slip-angle unit, the tire-load reading and g: see osmc/systems/lane_change.py.

Figure readings: the extracted text has the figures' axes but not their curves, and every
reading is judged with judge_interval on the interval its reason states. Where an entry
relies on the axis limits, it assumes MATLAB's automatic limits (the smallest tick-multiple
interval that contains the data: the data's minimum lies in [lo, lo + tick), its maximum in
(hi - tick, hi]). A curve's end point read as the constraint it should meet is read to a
tenth of the finest tick showing it (choice). A plotted value with no reading (the curve
itself) is not-reproducible, with 'no reading' in its reason, where ours depends on our
choices; the nominal steering peak, neither printed nor plotted nor choice-dependent, is no
entry (sec2.7.nonlinear.delta_peak quotes it).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from osmc.controllers.min_energy_surface import ObservedStateController, min_energy_sliding_mode
from osmc.design.osmc_min_energy import (
    FundamentalMatrixSolution,
    MinEnergyOsmcDesign,
    min_energy_osmc,
    min_energy_osmc_fundamental,
    sampled_data_terminal_error,
)
from osmc.parameters import Parameter, defaults, state_parameters
from osmc.published import (
    Entry,
    Row,
    Verdict,
    evaluate,
    judge_figure,
    judge_interval,
    judge_printed,
    printed_tolerance,
)
from osmc.rollout import Rollout
from osmc.simulate import simulate
from osmc.systems.lane_change import (
    LaneChangeVehicle,
    NominalLateralModel,
    TireScaleFit,
    fit_tire_scale,
    nominal_lateral_model,
)

__all__ = [
    "FIGURES",
    "FIGURE_AXES",
    "PARAMETERS",
    "LaneChangeRuns",
    "controller",
    "controller_factory",
    "design",
    "entries",
    "lane_change_runs",
]

PRINTED_A_Y = "0"  # l. 2638
PRINTED_A_ETA = "-3.7471"  # l. 2638
PRINTED_B_V = "-63.389"  # l. 2638
U_NOMINAL = 30.0  # m/s, l. 2634
T_FINAL = 3.0  # s, l. 2620
X0 = (0.0, 0.0)  # (y_E, eta)(0): l. 2620
X_FINAL = (5.0, 0.0)  # (y_E, eta)(3): l. 2620
SURFACE_C = (2.0, 1.0)  # choice: eq. 2.55's surface, l. 1948
GAIN_M = 15.0  # choice: eq. 2.55's gain, l. 1948
EPSILON = 0.1  # choice: §2.5.3, l. 1932
CONTROL_DT = 1e-3  # s, choice
M_OVER_EPS_COMPUTABLE = 2.0  # where the printed fundamental-matrix form still computes
FUNDAMENTAL_RTOL = 1e-8  # relative residual eq. 2.77 must be solved to (the design's default)
F_BREAKPOINTS = (4.0, 8.0)  # deg, f of eq. 2.87, l. 2558-2561
F_W_BREAKPOINT = 4000.0  # N, f_w of eq. 2.88, l. 2563-2565
READ_FRACTION = 0.1  # choice: a curve's end point is read to a tenth of a tick

# The parameters of the example: the bicycle model's initial state (straight running at U),
# the run, the gain and boundary layer of the law and the lane change it is designed for.
PARAMETERS = {
    **state_parameters(
        LaneChangeVehicle.state_names,
        LaneChangeVehicle(U_nominal=U_NOMINAL).operating_point(),
        ("m", "m", "rad", "m/s", "m/s", "rad/s"),
    ),
    "duration": Parameter(T_FINAL, "s", "simulated time"),
    "control_dt": Parameter(CONTROL_DT, "s", "control period (u held over it)"),
    "M": Parameter(GAIN_M, "", "switching gain"),
    "epsilon": Parameter(EPSILON, "", "boundary layer"),
    "t_f": Parameter(T_FINAL, "s", "the design's final time (lane change completed)"),
    "y_E_final": Parameter(X_FINAL[0], "m", "lateral offset reached at t_f"),
}
# The figures of the nonlinear run.
FIGURES = ("fig2.9", "fig2.10", "fig2.11")
# The figures' axes as the extracted text prints them: (lo, hi) by signal (Fig. 2.11: x_E
# on the horizontal axis, y_E on the vertical one), and (_TICKS) their tick spacing.
FIGURE_AXES: dict[str, dict[str, tuple[float, float]]] = {
    "fig2.9": {"y_E": (-3.0, 5.0), "eta": (-3.0, 5.0)},  # m and m/s, l. 2649-2659
    "fig2.10": {"U": (29.2, 30.1)},  # m/s, l. 2665-2684
    "fig2.11": {"x_E": (0.0, 90.0), "y_E": (0.0, 5.0)},  # m, l. 2705 and l. 2691-2704
}
_TICKS = {
    "fig2.9": {"y_E": 1.0, "eta": 1.0},
    "fig2.10": {"U": 0.1},
    "fig2.11": {"x_E": 10.0, "y_E": 0.5},
}


def _axis(fig: str, signal: str) -> tuple[float, float, float]:
    """(bottom, top, tick) of the printed axis of ``signal`` in ``fig``."""
    return (*FIGURE_AXES[fig][signal], _TICKS[fig][signal])


def design(
    vehicle: LaneChangeVehicle | None = None, params: Mapping[str, float] | None = None
) -> MinEnergyOsmcDesign:
    """The minimum-energy OSMC of §2.7.2 on the nominal lateral model of ``vehicle``
    (default: Table 2.4 at U = 30 m/s; the MuJoCo scenario passes the vehicle read from
    the compiled MJCF) with the values ``params`` of :data:`PARAMETERS` (default: the
    published ones); it starts from (y_E, eta) = X0."""
    vehicle = LaneChangeVehicle(U_nominal=U_NOMINAL) if vehicle is None else vehicle
    params = defaults(PARAMETERS) if params is None else params
    A, B, _ = nominal_lateral_model(vehicle).matrices()
    return min_energy_osmc(
        A,
        B,
        SURFACE_C,
        params["M"],
        params["epsilon"],
        x0=X0,
        x_f=(params["y_E_final"], *X_FINAL[1:]),
        t_f=params["t_f"],
        t0=0.0,
    )


def controller(
    vehicle: LaneChangeVehicle, designed: MinEnergyOsmcDesign
) -> ObservedStateController:
    """A fresh law for the bicycle model: the OSMC of ``designed`` fed (y_E, eta) from the
    bicycle state through ``vehicle.lateral_state`` (its compiled map,
    ``vehicle.lateral_measurement()``: the law is compiled)."""
    return ObservedStateController(
        min_energy_sliding_mode(designed, input_name="delta"), vehicle.lateral_measurement()
    )


def controller_factory(
    plant: LaneChangeVehicle, params: Mapping[str, float]
) -> Callable[[], ObservedStateController]:
    """Fresh laws for the bicycle model ``plant`` with the values ``params`` of
    :data:`PARAMETERS`, designed once on its nominal lateral model."""
    designed = design(plant, params)
    return lambda: controller(plant, designed)


def _bicycle_run(vehicle: LaneChangeVehicle, design: MinEnergyOsmcDesign) -> Rollout:
    law = controller(vehicle, design)
    return simulate(
        vehicle,
        law,
        vehicle.operating_point(),
        duration=T_FINAL,
        control_dt=CONTROL_DT,
        method="rk4",
    )


def _tire_branch(alpha_deg: float) -> str:
    lo, hi = F_BREAKPOINTS
    if alpha_deg >= hi:
        return f"saturates (f constant from {hi:g} deg)"
    if alpha_deg > lo:
        return f"enters f's second branch (past {lo:g} deg)"
    return f"stays in f's linear branch (below {lo:g} deg)"


def _within(
    ours: float,
    interval: tuple[float, float],
    how: str,
    unit: str,
    *,
    open_lo: bool = False,
    open_hi: bool = False,
) -> Verdict:
    """A figure reading judged by :func:`judge_interval` on ``interval`` (an open end is
    moved in by one ulp)."""
    lo, hi = interval
    status = judge_interval(
        ours,
        math.nextafter(lo, math.inf) if open_lo else lo,
        math.nextafter(hi, -math.inf) if open_hi else hi,
    )
    text = f"{'(' if open_lo else '['}{lo:g}, {hi:g}{')' if open_hi else ']'}"
    outside = max(lo - ours, ours - hi, 0.0)
    return status, (
        f"{how}; interval {text} {unit}"
        + ("" if status == "figure-only" else f"; ours is {outside:.3g} {unit} outside")
    )


# ---------------------------------------------------------------------------- the catalogue
_NO_CHOICE = "ours depends on C, M, epsilon, which §2.7 does not give"
# (bottom, top, tick) of the printed axes the readings use.
_B9, _T9, _K9 = _axis("fig2.9", "y_E")  # eta shares the axis
_B10, _T10, _K10 = _axis("fig2.10", "U")
_TX, _KX = _axis("fig2.11", "x_E")[1:]
_BY, _TY, _KY = _axis("fig2.11", "y_E")


def _rd(value: float) -> float:
    """An interval end from the printed axes, without binary noise."""
    return round(value, 9)


@dataclass(frozen=True)
class LaneChangeRuns:
    """Everything the entries are read from (computed once per process)."""

    vehicle: LaneChangeVehicle
    nominal: NominalLateralModel
    fit: TireScaleFit
    fit_rad: TireScaleFit
    fit_axle_load: TireScaleFit
    design: MinEnergyOsmcDesign
    terminal_error_per_dt: np.ndarray
    fundamental: FundamentalMatrixSolution  # the printed form at M/epsilon = 2
    fundamental_at_example: bool  # whether the printed form computes at the example's M
    nominal_run: Rollout
    nonlinear_run: Rollout
    nominal_delta_peak: float  # deg, peak |delta| on the nominal model
    U_min_slip_in_rad: float
    U_min_no_drive_torque: float

    @property
    def psi12_rank_tolerance(self) -> float:
        """numpy.linalg.matrix_rank's default: sigma_1 max(shape) eps (the rounding of
        Psi12)."""
        sv = self.fundamental.psi12_singular_values
        return float(sv[0]) * sv.shape[0] * np.finfo(float).eps

    @property
    def lateral(self) -> np.ndarray:
        """(y_E, eta) along the nonlinear run, one row per sample."""
        veh = self.vehicle
        return np.array([veh.lateral_state(x) for x in self.nonlinear_run.x])


@functools.cache
def lane_change_runs() -> LaneChangeRuns:
    vehicle = LaneChangeVehicle(U_nominal=U_NOMINAL)
    nominal = nominal_lateral_model(vehicle)
    designed = design(vehicle, defaults(PARAMETERS))
    nominal_run = simulate(
        nominal,
        min_energy_sliding_mode(designed, input_name="delta"),
        X0,
        duration=T_FINAL,
        control_dt=CONTROL_DT,
        method="exact",
    )
    nonlinear_run = _bicycle_run(vehicle, designed)
    fit = fit_tire_scale(PRINTED_A_ETA, PRINTED_B_V, vehicle=vehicle)
    fit_rad = fit_tire_scale(PRINTED_A_ETA, PRINTED_B_V, vehicle=vehicle, slip_unit="rad")
    in_rad = replace(
        vehicle, params=replace(vehicle.params, slip_unit="rad", C_r=fit_rad.least_squares)
    )
    try:
        _printed_form(nominal, GAIN_M)
        at_example = True
    except ValueError:
        at_example = False
    return LaneChangeRuns(
        vehicle=vehicle,
        nominal=nominal,
        fit=fit,
        fit_rad=fit_rad,
        fit_axle_load=fit_tire_scale(PRINTED_A_ETA, PRINTED_B_V, vehicle=vehicle, tires_per_axle=1),
        design=designed,
        terminal_error_per_dt=sampled_data_terminal_error(designed),
        fundamental=_printed_form(nominal, M_OVER_EPS_COMPUTABLE * EPSILON),
        fundamental_at_example=at_example,
        nominal_run=nominal_run,
        nonlinear_run=nonlinear_run,
        nominal_delta_peak=math.degrees(float(np.max(np.abs(nominal_run.u[:, 0])))),
        U_min_slip_in_rad=float(np.min(_bicycle_run(in_rad, designed).signal("U"))),
        U_min_no_drive_torque=float(
            np.min(_bicycle_run(replace(vehicle, T_f=0.0), designed).signal("U"))
        ),
    )


def _printed_form(nominal: NominalLateralModel, M: float) -> FundamentalMatrixSolution:
    """Eq. 2.77 solved by the printed fundamental-matrix form for the lane change on the
    nominal model, with gain ``M`` and the example's epsilon."""
    A, B, _ = nominal.matrices()
    return min_energy_osmc_fundamental(
        A, B, SURFACE_C, M, EPSILON, x0=X0, x_f=X_FINAL, t_f=T_FINAL, rtol=FUNDAMENTAL_RTOL
    )


# -- how ours is computed
def _linearisation(name: str, runs: LaneChangeRuns) -> float:
    return float(getattr(runs.nominal, name))


def _tire_scale(runs: LaneChangeRuns) -> float:
    return runs.fit.least_squares


def _tire_scale_at_axle_loads(runs: LaneChangeRuns) -> list[float]:
    """C_r from a_eta and from b_v, with f_w at the axle loads."""
    return [runs.fit_axle_load.from_a_eta, runs.fit_axle_load.from_b_v]


def _psi12_rank(runs: LaneChangeRuns) -> int:
    sv = runs.fundamental.psi12_singular_values
    return int(np.sum(sv > runs.psi12_rank_tolerance))


def _nominal_final(i: int, runs: LaneChangeRuns) -> float:
    return float(runs.nominal_run.x[-1, i])


def _lateral_final(i: int, runs: LaneChangeRuns) -> float:
    return float(runs.lateral[-1, i])


def _lateral_max(i: int, runs: LaneChangeRuns) -> float:
    return float(runs.lateral[:, i].max())


def _lateral_min(runs: LaneChangeRuns) -> float:
    """The lowest value of y_E or eta."""
    return float(runs.lateral.min())


def _U_min(runs: LaneChangeRuns) -> float:
    return float(runs.nonlinear_run.signal("U").min())


def _xE_final(runs: LaneChangeRuns) -> float:
    return float(runs.nonlinear_run.signal("x_E")[-1])


def _delta_peak(runs: LaneChangeRuns) -> float:
    return math.degrees(float(np.max(np.abs(runs.nonlinear_run.u[:, 0]))))


# -- how it is judged
def _linearised(what: str, printed: str, ours: float, runs: LaneChangeRuns) -> Verdict:
    p = runs.vehicle.params
    ok = judge_printed(printed, ours)
    return ("match" if ok else "mismatch"), (
        f"linearisation of the bicycle model at U = {runs.vehicle.U_nominal:g} m/s: {what}, "
        f"with C_r = {p.C_r:g} /{p.slip_unit}, slip angles in {p.slip_unit}, f_w on the load "
        f"of one of {p.tires_per_axle} tires per axle, g = {p.g:g}; "
        + ("agrees to the printed digits" if ok else "differs beyond the printed digits")
    )


def _fits_both(printed: None, ours: float, runs: LaneChangeRuns) -> Verdict:
    fit, rad, p = runs.fit, runs.fit_rad, runs.vehicle.params
    head = (
        f"Table 2.4 omits C_r; root-find on the linearisation: a_eta gives {fit.from_a_eta:.7f}, "
        f"b_v gives {fit.from_b_v:.7f} /{fit.slip_unit}, "
    )
    if fit.joint_interval is not None:
        lo, hi = fit.joint_interval
        body = (
            f"both printed values round correctly for C_r in [{lo:.7f}, {hi:.7f}] (ours: their "
            f"weighted least squares; the model uses the round {p.C_r:g})"
        )
    else:
        body = (
            f"no single C_r rounds to both printed values (a_eta's interval "
            f"[{fit.a_eta_interval[0]:.7f}, {fit.a_eta_interval[1]:.7f}], b_v's "
            f"[{fit.b_v_interval[0]:.7f}, {fit.b_v_interval[1]:.7f}]): our reading fails"
        )
    if rad.joint_interval is not None:
        units = (
            f"in radians C_r = {rad.least_squares:.3f} fits equally ({rad.least_squares:.3f} / "
            f"{fit.least_squares:.7f} = {rad.least_squares / fit.least_squares:.6f} = 180/pi), "
            "the linearisation cannot tell the units apart"
        )
    else:
        units = f"in radians no C_r fits (least squares {rad.least_squares:.3f})"
    status = "not-reproducible" if fit.joint_interval is not None else "mismatch"
    return status, (
        head + body + f"; slip angle in {fit.slip_unit} (f's breakpoints {F_BREAKPOINTS[0]:g} and "
        f"{F_BREAKPOINTS[1]:g} are degrees; {units}), f_w on the load of one of "
        f"{fit.tires_per_axle} tires per axle, g = {p.g:g} m/s^2"
    )


def _fits_both_at_axle_loads(printed: None, ours: list[float], runs: LaneChangeRuns) -> Verdict:
    lit, p = runs.fit_axle_load, runs.vehicle.params
    loads = [w / lit.tires_per_axle for w in (p.front_load, p.rear_load)]
    branches = "/".join("first" if w <= F_W_BREAKPOINT else "second" for w in loads)
    a_half, b_half = printed_tolerance(PRINTED_A_ETA), printed_tolerance(PRINTED_B_V)
    (a_lo, a_hi), (b_lo, b_hi) = lit.a_eta_interval, lit.b_v_interval
    evidence = (
        f"C_r = {lit.from_a_eta:.4f} /deg (from a_eta) gives b_v off by {lit.b_v_residual:+.3f} "
        f"({abs(lit.b_v_residual) / b_half:.0f} half-units of the printed digit), C_r = "
        f"{lit.from_b_v:.4f} (from b_v) gives a_eta off by {lit.a_eta_residual:+.4f} "
        f"({abs(lit.a_eta_residual) / a_half:.0f} half-units); the C_r intervals that round to "
        f"each, [{a_lo:.5f}, {a_hi:.5f}] and [{b_lo:.5f}, {b_hi:.5f}],"
    )
    if lit.joint_interval is None:
        status = "thesis-error"
        verdict = (
            f"no single C_r reproduces both: {evidence} are disjoint; thesis-error "
            "(self-inconsistent data): the printed law and the printed coefficients disagree"
            + (
                " (the per-tire reading reconciles them, a load convention the text uses "
                "nowhere: eqs 2.90/2.92 give the axle loads)"
                if runs.fit.joint_interval
                else ""
            )
        )
    else:
        status = "not-reproducible"
        verdict = f"a single C_r reproduces both: {evidence} intersect"
    return status, (
        "with f_w evaluated at the axle loads of eqs 2.90/2.92 as printed "
        f"({loads[0]:.0f} N, {loads[1]:.0f} N: f_w's {branches} branch, breakpoint "
        f"{F_W_BREAKPOINT:g} N) " + verdict
    )


def _psi12_invertible(printed: None, ours: int, runs: LaneChangeRuns) -> Verdict:
    """Theorem 2.8 and eq. 2.78 need Psi12(t_f, t0) invertible."""
    sol = runs.fundamental
    sv, n = sol.psi12_singular_values, runs.nominal.matrices()[0].shape[0]
    w_b = float(abs(np.append(SURFACE_C, 1.0) @ sol.augmented.B_bar[:, 0]))
    g_t = GAIN_M / EPSILON * T_FINAL
    if runs.fundamental_at_example:
        at_example = f"it also computes at the example's M/epsilon = {GAIN_M / EPSILON:g}"
    else:
        at_example = (
            f"at the example's M/epsilon = {GAIN_M / EPSILON:g} (exp({g_t:g}) in Psi) the "
            f"printed form cannot solve eq. 2.77 to {FUNDAMENTAL_RTOL:g} relative; the Gramian "
            "form is used"
        )
    singular = ours < n + 1
    return ("thesis-error" if singular else "match"), (
        f"Theorem 2.8 and eq. 2.78 need Psi12(t_f, t0) ({n + 1}x{n + 1}) invertible; "
        f"it has rank {ours} (singular values {sv[0]:.3g}, {sv[1]:.3g}, {sv[2]:.2g} at the "
        f"lane change with M/epsilon = {M_OVER_EPS_COMPUTABLE:g}; rank at numpy's default "
        f"tolerance sigma_1 {sv.shape[0]} eps = {runs.psi12_rank_tolerance:.2g})"
        + (
            ", for every C, M, epsilon; thesis-error (singular formula): s = Cx + phi "
            "obeys s' = -(M/epsilon) s whatever v "
            f"is ([C, 1] Bbar = {w_b:.1g}), so (Abar, Bbar) is uncontrollable. The "
            "extremal v is still unique (rank-n pseudo-inverse, equal to the Gramian form); "
            if singular
            else ": Theorem 2.8's hypothesis holds here; "
        )
        + at_example
    )


def _meets_the_constraint(i: int, printed: float, ours: float, runs: LaneChangeRuns) -> Verdict:
    """The terminal constraint within the sampled-data error predicted to first order."""
    dt, g = CONTROL_DT, GAIN_M / EPSILON
    predicted = runs.terminal_error_per_dt * dt
    tol = abs(predicted[i]) * (1.0 + g * dt)
    ok = judge_figure(printed, ours, abs_tol=tol)
    return ("match" if ok else "mismatch"), (
        f"terminal constraint on the nominal model, OSMC sampled at {dt:g} s: "
        f"the sampled-data error predicted to first order is {predicted[i]:+.3e} "
        f"(half-period hold and Euler phi); tolerance |predicted| (1 + (M/eps) dt) = "
        f"{tol:.3e}"
    )


def _yE_ends_on_target(printed: float, ours: float, runs: LaneChangeRuns) -> Verdict:
    return _within(
        ours,
        (printed - READ_FRACTION * _KY, printed + READ_FRACTION * _KY),
        f"y_E(3) of the bicycle model, read as the constraint {printed:g} (the curve is not "
        f"in the extracted text) to a tenth of Fig. 2.11's {_KY:g} m tick (the finer of the "
        "two figures showing y_E); the axis top is judged in fig2.11.yE_max",
        "m",
    )


def _yE_in_the_top_tick(printed: float, ours: float, runs: LaneChangeRuns) -> Verdict:
    r, y = runs.nonlinear_run, runs.lateral[:, 0]
    return _within(
        ours,
        (_rd(_TY - _KY), _TY),
        f"highest y_E of the bicycle model: Fig. 2.11's y axis runs {_BY:g}.."
        f"{_TY:g} in {_KY:g} m ticks (Fig. 2.9's tops out at {_T9:g} too), so under automatic "
        f"limits max y_E is in ({_rd(_TY - _KY):g}, {_TY:g}]; ours "
        f"{'overshoots' if y.max() > X_FINAL[0] else 'stays within'} the lane: peak "
        f"{y.max():.4f} at t = {r.t[int(np.argmax(y))]:.3f} s, y_E(3) = {y[-1]:.4f}",
        "m",
        open_lo=True,
    )


def _eta_ends_on_target(printed: float, ours: float, runs: LaneChangeRuns) -> Verdict:
    return _within(
        ours,
        (printed - READ_FRACTION * _K9, printed + READ_FRACTION * _K9),
        f"eta(3) of the bicycle model, read as the constraint {printed:g} to a tenth of "
        f"Fig. 2.9's {_K9:g} m/s tick",
        "m/s",
    )


def _eta_peak_has_no_reading(printed: None, ours: float, runs: LaneChangeRuns) -> Verdict:
    eta = runs.lateral[:, 1]
    return "not-reproducible", (
        f"peak eta of the bicycle model (at t = {runs.nonlinear_run.t[int(np.argmax(eta))]:.3f} "
        "s); no reading: the curve is not in the extracted text and the axes bound it only by "
        f"[{_B9:g}, {_T9:g}]; {_NO_CHOICE}"
    )


def _dips_into_the_bottom_tick(printed: float, ours: float, runs: LaneChangeRuns) -> Verdict:
    y, eta = runs.lateral[:, 0], runs.lateral[:, 1]
    lo, hi = _B9, _rd(_B9 + _K9)
    dips = lo <= ours < hi
    return _within(
        ours,
        (lo, hi),
        f"lowest value plotted in Fig. 2.9 (y_E or eta): the axis runs from {_B9:g} to "
        f"{_T9:g} in ticks of {_K9:g} (m; m/s), so under automatic limits some curve dips "
        f"into [{lo:g}, {hi:g}); ours {'does' if dips else 'does not'} (min y_E "
        f"{y.min():.4f}, min eta {eta.min():.4f})",
        "m, m/s",
        open_hi=True,
    )


def _U_in_the_bottom_tick(printed: float, ours: float, runs: LaneChangeRuns) -> Verdict:
    r = runs.nonlinear_run
    U = r.signal("U")
    return _within(
        ours,
        (_B10, _rd(_B10 + _K10)),
        f"lowest U of the bicycle model: the axis runs {_B10:g}..{_T10:g} in {_K10:g} m/s "
        f"ticks, so under automatic limits min U is in [{_B10:g}, {_rd(_B10 + _K10):g}) and "
        f"max U in ({_rd(_T10 - _K10):g}, {_T10:g}]; ours "
        f"{'never exceeds' if U.max() <= U[0] else 'exceeds'} its start {U[0]:.3f} (max "
        f"{U.max():.3f}) and falls to {U.min():.3f} at t = {r.t[int(np.argmin(U))]:.3f} s. "
        f"Variants tried: slip angle in rad (C_r refitted, f's breakpoints then at "
        f"{F_BREAKPOINTS[0]:g} and {F_BREAKPOINTS[1]:g} rad): {runs.U_min_slip_in_rad:.3f}; "
        f"T_f = 0 during the manoeuvre: {runs.U_min_no_drive_torque:.3f}",
        "m/s",
        open_hi=True,
    )


def _xE_in_the_top_tick(printed: float, ours: float, runs: LaneChangeRuns) -> Verdict:
    return _within(
        ours,
        (_rd(_TX - _KX), _TX),
        f"down range x_E(3): the axis ends at {_TX:g} m in {_KX:g} m ticks, so under automatic "
        f"limits x_E(3) is in ({_rd(_TX - _KX):g}, {_TX:g}]",
        "m",
        open_lo=True,
    )


def _steering_has_no_reading(printed: None, ours: float, runs: LaneChangeRuns) -> Verdict:
    r, veh = runs.nonlinear_run, runs.vehicle
    alpha_f = math.degrees(
        max(abs(veh.slip_angles(x, float(d))[0]) for x, d in zip(r.x[:-1], r.u[:, 0], strict=True))
    )
    return "not-reproducible", (
        "peak |delta| on the bicycle model; no reading: no figure or table shows the "
        f"steering; {_NO_CHOICE}: the front tire {_tire_branch(alpha_f)}, peak |alpha_f| "
        f"{alpha_f:.2f} deg, and the law steers {ours / runs.nominal_delta_peak:.2f} "
        f"times the nominal model's peak {runs.nominal_delta_peak:.3f} deg"
    )


ROWS: tuple[Row, ...] = (
    *(
        Row(
            f"sec2.7.{name}",
            printed,
            "§2.7.2, l. 2638",
            functools.partial(_linearisation, name),
            functools.partial(_linearised, what),
            unit,
        )
        for name, printed, what, unit in (
            ("a_y", PRINTED_A_Y, "d eta'/d y_E (eta' does not contain y_E)", "1/s^2"),
            ("a_eta", PRINTED_A_ETA, "d eta'/dV = -(C_f + C_r)/(m U)", "1/s"),
            ("b_v", PRINTED_B_V, "d eta'/d delta = -(C_f + T_f/R_f)/m", "m/s^2/rad"),
        )
    ),
    Row(
        "table2.4.Cr",
        None,
        "Table 2.4, l. 2622-2632; eqs 2.87-2.92, l. 2548-2575",
        _tire_scale,
        _fits_both,
        "1/deg",
    ),
    Row(
        "table2.4.Cr.axle_load",
        None,
        "eqs 2.88-2.92, l. 2564-2572; l. 2638",
        _tire_scale_at_axle_loads,
        _fits_both_at_axle_loads,
        "1/deg",
    ),
    Row(
        "eq2.77.psi12_rank",
        None,
        "eqs 2.77-2.81, Theorem 2.8, l. 2405-2447",
        _psi12_rank,
        _psi12_invertible,
    ),
    *(
        Row(
            f"sec2.7.nominal.{name}_final",
            X_FINAL[i],
            "l. 2620",
            functools.partial(_nominal_final, i),
            functools.partial(_meets_the_constraint, i),
            unit,
        )
        for i, (name, unit) in enumerate((("yE", "m"), ("eta", "m/s")))
    ),
    Row(
        "fig2.9.yE_final",
        X_FINAL[0],  # read as the constraint
        "Fig. 2.9, Fig. 2.11",
        functools.partial(_lateral_final, 0),
        _yE_ends_on_target,
        "m",
    ),
    Row(
        "fig2.11.yE_max",
        _rd(_TY - _KY / 2),  # the middle of the top tick interval
        "Fig. 2.11, l. 2691-2704",
        functools.partial(_lateral_max, 0),
        _yE_in_the_top_tick,
        "m",
    ),
    Row(
        "fig2.9.eta_final",
        X_FINAL[1],  # read as the constraint
        "Fig. 2.9",
        functools.partial(_lateral_final, 1),
        _eta_ends_on_target,
        "m/s",
    ),
    Row(
        "fig2.9.eta_peak",
        None,
        "Fig. 2.9",
        functools.partial(_lateral_max, 1),
        _eta_peak_has_no_reading,
        "m/s",
    ),
    Row(
        "fig2.9.axis_min",
        _rd(_B9 + _K9 / 2),  # the middle of the bottom tick interval
        "Fig. 2.9, l. 2649-2659",
        _lateral_min,
        _dips_into_the_bottom_tick,
        "m, m/s",
    ),
    Row(
        "fig2.10.U_min",
        _rd(_B10 + _K10 / 2),  # the middle of the bottom tick interval
        "Fig. 2.10, l. 2665-2684",
        _U_min,
        _U_in_the_bottom_tick,
        "m/s",
    ),
    Row(
        "fig2.11.xE_final",
        _rd(_TX - _KX / 2),  # the middle of the top tick interval
        "Fig. 2.11, l. 2705",
        _xE_final,
        _xE_in_the_top_tick,
        "m",
    ),
    Row(
        "sec2.7.nonlinear.delta_peak", None, "§2.7.2", _delta_peak, _steering_has_no_reading, "deg"
    ),
)


def entries() -> list[Entry]:
    return evaluate(ROWS, lane_change_runs())
