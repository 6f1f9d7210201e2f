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

Figure readings: the extracted text has the figures' axes but not their curves. Where an
entry relies on the axis limits, its reason says so and assumes MATLAB's automatic limits
(the smallest tick-multiple interval that contains the data).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from osmc.controllers.min_energy_surface import ObservedStateController, min_energy_sliding_mode
from osmc.design.osmc_min_energy import (
    MinEnergyOsmcDesign,
    min_energy_osmc,
    min_energy_osmc_fundamental,
    sampled_data_terminal_error,
)
from osmc.published import Entry, judge_figure, judge_printed
from osmc.rollout import Rollout
from osmc.simulate import simulate
from osmc.systems.lane_change import (
    LaneChangeVehicle,
    NominalLateralModel,
    TireScaleFit,
    fit_tire_scale,
    nominal_lateral_model,
)

__all__ = ["LaneChangeRuns", "controller", "design", "entries", "lane_change_runs"]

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


@dataclass(frozen=True)
class LaneChangeRuns:
    """Everything the entries are read from (computed once per process)."""

    vehicle: LaneChangeVehicle
    nominal: NominalLateralModel
    fit: TireScaleFit
    fit_axle_load: TireScaleFit
    design: MinEnergyOsmcDesign
    terminal_error_per_dt: np.ndarray
    nominal_run: Rollout
    nonlinear_run: Rollout
    U_min_slip_in_rad: float
    U_min_no_drive_torque: float


@lru_cache(maxsize=1)
def lane_change_runs() -> LaneChangeRuns:
    vehicle = LaneChangeVehicle(U_nominal=U_NOMINAL)
    nominal = nominal_lateral_model(vehicle)
    A, B, _ = nominal.matrices()
    design = min_energy_osmc(
        A, B, SURFACE_C, GAIN_M, EPSILON, x0=X0, x_f=X_FINAL, t_f=T_FINAL, t0=0.0
    )
    nominal_run = simulate(
        nominal,
        min_energy_sliding_mode(design, input_name="delta"),
        X0,
        duration=T_FINAL,
        control_dt=CONTROL_DT,
        method="exact",
    )
    nonlinear_run = _bicycle_run(vehicle, design)
    fit = fit_tire_scale(PRINTED_A_ETA, PRINTED_B_V, vehicle=vehicle)
    fit_rad = fit_tire_scale(PRINTED_A_ETA, PRINTED_B_V, vehicle=vehicle, slip_unit="rad")
    in_rad = replace(
        vehicle, params=replace(vehicle.params, slip_unit="rad", C_r=fit_rad.least_squares)
    )
    return LaneChangeRuns(
        vehicle=vehicle,
        nominal=nominal,
        fit=fit,
        fit_axle_load=fit_tire_scale(PRINTED_A_ETA, PRINTED_B_V, vehicle=vehicle, tires_per_axle=1),
        design=design,
        terminal_error_per_dt=sampled_data_terminal_error(design),
        nominal_run=nominal_run,
        nonlinear_run=nonlinear_run,
        U_min_slip_in_rad=float(np.min(_bicycle_run(in_rad, design).signal("U"))),
        U_min_no_drive_torque=float(
            np.min(_bicycle_run(replace(vehicle, T_f=0.0), design).signal("U"))
        ),
    )


@lru_cache(maxsize=8)
def design(vehicle: LaneChangeVehicle | None = None) -> MinEnergyOsmcDesign:
    """The minimum-energy OSMC of §2.7.2 on the nominal lateral model of ``vehicle``
    (default: Table 2.4 at U = 30 m/s; the MuJoCo scenario passes the vehicle read from
    the compiled MJCF)."""
    vehicle = LaneChangeVehicle(U_nominal=U_NOMINAL) if vehicle is None else vehicle
    A, B, _ = nominal_lateral_model(vehicle).matrices()
    return min_energy_osmc(
        A, B, SURFACE_C, GAIN_M, EPSILON, x0=X0, x_f=X_FINAL, t_f=T_FINAL, t0=0.0
    )


def controller(
    vehicle: LaneChangeVehicle | None = None,
    designed: MinEnergyOsmcDesign | None = None,
) -> ObservedStateController:
    """A fresh law for the bicycle model: the OSMC of ``designed`` (default:
    ``design(vehicle)``) fed (y_E, eta) from the bicycle state through
    ``vehicle.lateral_state``."""
    vehicle = LaneChangeVehicle(U_nominal=U_NOMINAL) if vehicle is None else vehicle
    designed = design(vehicle) if designed is None else designed
    return ObservedStateController(
        min_energy_sliding_mode(designed, input_name="delta"), vehicle.lateral_state
    )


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


def _coefficients(runs: LaneChangeRuns) -> list[Entry]:
    out = []
    for key, printed, ours, what in (
        ("sec2.7.a_y", PRINTED_A_Y, runs.nominal.a_y, "d eta'/d y_E (eta' does not contain y_E)"),
        ("sec2.7.a_eta", PRINTED_A_ETA, runs.nominal.a_eta, "d eta'/dV = -(C_f + C_r)/(m U)"),
        ("sec2.7.b_v", PRINTED_B_V, runs.nominal.b_v, "d eta'/d delta = -(C_f + T_f/R_f)/m"),
    ):
        ok = judge_printed(printed, ours)
        out.append(
            Entry(
                key=key,
                printed=float(printed),
                ours=float(ours),
                status="match" if ok else "mismatch",
                reason=f"linearisation of the bicycle model at U = 30 m/s: {what}, with "
                "C_r = 0.4 /deg, slip angles in degrees, f_w on the per-tire load, g = 9.81; "
                + ("agrees to the printed digits" if ok else "differs beyond the printed digits"),
                source="§2.7.2, l. 2638",
                unit={"sec2.7.a_y": "1/s^2", "sec2.7.a_eta": "1/s"}.get(key, "m/s^2/rad"),
            )
        )
    fit, lit = runs.fit, runs.fit_axle_load
    lo, hi = fit.joint_interval if fit.joint_interval is not None else (math.nan, math.nan)
    out.append(
        Entry(
            key="table2.4.Cr",
            printed=None,
            ours=fit.least_squares,
            status="not-reproducible",
            reason=f"Table 2.4 omits C_r; root-find on the linearisation: a_eta gives "
            f"{fit.from_a_eta:.7f}, b_v gives {fit.from_b_v:.7f} /deg, both printed values "
            f"round correctly for C_r in [{lo:.7f}, {hi:.7f}] (ours: their weighted least "
            "squares; the model uses the round 0.4); slip angle in degrees (f's breakpoints "
            "4 and 8 are degrees; in radians C_r = 22.918 fits equally, the linearisation "
            "cannot tell the units apart), f_w on the per-tire load, g = 9.81 m/s^2",
            source="Table 2.4, l. 2622-2632; eqs 2.87-2.92, l. 2548-2575",
            unit="1/deg",
        )
    )
    out.append(
        Entry(
            key="table2.4.Cr.axle_load",
            printed=None,
            ours=[lit.from_a_eta, lit.from_b_v],
            status="thesis-error",
            reason="with f_w evaluated at the axle loads of eqs 2.90/2.92 as printed "
            f"(7164 N, 5591 N: f_w's second branch) no single C_r reproduces both: "
            f"C_r = {lit.from_a_eta:.4f} /deg (from a_eta) gives b_v off by "
            f"{lit.b_v_residual:+.3f}, C_r = {lit.from_b_v:.4f} (from b_v) gives a_eta off "
            f"by {lit.a_eta_residual:+.4f}; the printed law and the printed coefficients "
            "disagree (the per-tire reading reconciles them)",
            source="eqs 2.88-2.92, l. 2564-2572; l. 2638",
            unit="1/deg",
        )
    )
    return out


def _fundamental_matrix(runs: LaneChangeRuns) -> list[Entry]:
    A, B, _ = runs.nominal.matrices()
    sol = min_energy_osmc_fundamental(
        A,
        B,
        SURFACE_C,
        M_OVER_EPS_COMPUTABLE * EPSILON,
        EPSILON,
        x0=X0,
        x_f=X_FINAL,
        t_f=T_FINAL,
    )
    sv = sol.psi12_singular_values
    rank = int(np.sum(sv > 1e-12 * sv[0]))
    try:
        min_energy_osmc_fundamental(
            A, B, SURFACE_C, GAIN_M, EPSILON, x0=X0, x_f=X_FINAL, t_f=T_FINAL
        )
        at_example = "it also computes at the example's M/epsilon = 150"
    except ValueError:
        at_example = (
            "at the example's M/epsilon = 150 (exp(450) in Psi) the printed form cannot "
            "solve eq. 2.77 to 1e-8 relative; the Gramian form is used"
        )
    return [
        Entry(
            key="eq2.77.psi12_rank",
            printed=None,
            ours=rank,
            status="thesis-error",
            reason=f"Theorem 2.8 and eq. 2.78 need Psi12(t_f, t0) (3x3) invertible; it has "
            f"rank {rank} (singular values {sv[0]:.3g}, {sv[1]:.3g}, {sv[2]:.2g} at the lane "
            "change with M/epsilon = 2) for every C, M, epsilon: s = Cx + phi obeys "
            "s' = -(M/epsilon) s whatever v is, so (Abar, Bbar) is uncontrollable. The "
            "extremal v is still unique (rank-n pseudo-inverse, equal to the Gramian form); "
            + at_example,
            source="eqs 2.77-2.81, Theorem 2.8, l. 2405-2447",
        )
    ]


def _nominal_run(runs: LaneChangeRuns) -> list[Entry]:
    r = runs.nominal_run
    dt = CONTROL_DT
    g = GAIN_M / EPSILON
    predicted = runs.terminal_error_per_dt * dt
    out = []
    for i, (name, target, unit) in enumerate((("yE", 5.0, "m"), ("eta", 0.0, "m/s"))):
        ours = float(r.x[-1, i])
        tol = abs(predicted[i]) * (1.0 + g * dt)
        ok = judge_figure(target, ours, abs_tol=tol)
        out.append(
            Entry(
                key=f"sec2.7.nominal.{name}_final",
                printed=target,
                ours=ours,
                status="match" if ok else "mismatch",
                reason=f"terminal constraint on the nominal model, OSMC sampled at {dt:g} s: "
                f"the sampled-data error predicted to first order is {predicted[i]:+.3e} "
                f"(half-period hold and Euler phi); tolerance |predicted| (1 + (M/eps) dt) = "
                f"{tol:.3e}",
                source="l. 2620",
                unit=unit,
            )
        )
    u0, uf = (math.degrees(runs.design.control(t)) for t in (0.0, T_FINAL))
    out.append(
        Entry(
            key="sec2.7.nominal.delta_peak",
            printed=None,
            ours=math.degrees(float(np.max(np.abs(r.u[:, 0])))),
            status="figure-only",
            reason=f"peak |delta| on the nominal model (the minimum-energy u* runs from "
            f"{u0:.4f} deg at t0 to {uf:+.4f} deg at t_f); no figure shows the steering: "
            "recorded, not judged",
            source="§2.7.2",
            unit="deg",
        )
    )
    return out


def _nonlinear_run(runs: LaneChangeRuns) -> list[Entry]:
    r = runs.nonlinear_run
    veh = runs.vehicle
    lateral = np.array([veh.lateral_state(x) for x in r.x])
    y, eta = lateral[:, 0], lateral[:, 1]
    U = r.signal("U")
    out = []

    def figure(key, read, ours, tol, how, source, unit):
        ok = judge_figure(read, ours, abs_tol=tol)
        out.append(
            Entry(
                key=key,
                printed=read,
                ours=float(ours),
                status="figure-only" if ok else "mismatch",
                reason=f"{how}; tolerance {tol:g} {unit}"
                + ("" if ok else f"; ours is {abs(ours - read) - tol:.3g} {unit} outside"),
                source=source,
                unit=unit,
            )
        )

    figure(
        "fig2.9.yE_final",
        5.0,
        y[-1],
        0.05,
        "y_E(3) of the bicycle model, read as 5 (the constraint; Figs 2.9/2.11 axes top out "
        f"at 5, ours peaks at {y.max():.4f})",
        "Fig. 2.9, Fig. 2.11",
        "m",
    )
    figure(
        "fig2.9.eta_final",
        0.0,
        eta[-1],
        0.1,
        "eta(3) of the bicycle model, read as 0 (1 m/s ticks, read to a tenth)",
        "Fig. 2.9",
        "m/s",
    )
    out.append(
        Entry(
            key="fig2.9.eta_peak",
            printed=None,
            ours=float(eta.max()),
            status="figure-only",
            reason="peak eta of the bicycle model; the curve is not in the extracted text, "
            "so there is no reading: recorded, not judged",
            source="Fig. 2.9",
            unit="m/s",
        )
    )
    figure(
        "fig2.9.axis_min",
        -2.5,
        min(y.min(), eta.min()),
        0.5,
        "lowest value plotted in Fig. 2.9 (y_E or eta): the axis runs from -3 to 5 in 1 m "
        "ticks, so under automatic limits some curve dips into [-3, -2); ours "
        "(y_E and eta stay >= about 0) does not",
        "Fig. 2.9",
        "m, m/s",
    )
    figure(
        "fig2.10.U_min",
        29.25,
        U.min(),
        0.05,
        "lowest U of the bicycle model: the axis runs 29.2..30.1 in 0.1 m/s ticks, so under "
        "automatic limits min U is in [29.2, 29.3) (and max U above 30.0; ours starts at "
        f"30 and only falls, to {U[-1]:.3f}). Variants tried: slip angle in rad (C_r "
        f"refitted, the tires never saturate): {runs.U_min_slip_in_rad:.3f}; T_f = 0 during "
        f"the manoeuvre: {runs.U_min_no_drive_torque:.3f}",
        "Fig. 2.10",
        "m/s",
    )
    figure(
        "fig2.11.xE_final",
        85.0,
        r.signal("x_E")[-1],
        5.0,
        "down range x_E(3): the axis ends at 90 m in 10 m ticks, so x_E(3) is in (80, 90]",
        "Fig. 2.11",
        "m",
    )
    out.append(
        Entry(
            key="sec2.7.nonlinear.delta_peak",
            printed=None,
            ours=math.degrees(float(np.max(np.abs(r.u[:, 0])))),
            status="figure-only",
            reason="peak |delta| on the bicycle model (depends on C, M, epsilon, which §2.7 "
            "does not give; the tires saturate and the law steers harder than the nominal "
            "6.87 deg); no figure shows the steering: recorded, not judged",
            source="§2.7.2",
            unit="deg",
        )
    )
    return out


def entries() -> list[Entry]:
    runs = lane_change_runs()
    return (
        _coefficients(runs) + _fundamental_matrix(runs) + _nominal_run(runs) + _nonlinear_run(runs)
    )
