"""§2.7.2: the bicycle model, its nominal lateral model, C_r, and the lane-change example."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from osmc.controllers.min_energy_surface import ObservedStateController, min_energy_sliding_mode
from osmc.design.osmc_min_energy import min_energy_osmc_fundamental
from osmc.parameters import defaults
from osmc.published import judge_printed, printed_tolerance
from osmc.published.ch2_lane_change import (
    PARAMETERS,
    controller_factory,
    design,
    entries,
    lane_change_runs,
)
from osmc.simulate import simulate
from osmc.systems.lane_change import (
    LaneChangeVehicle,
    VehicleParameters,
    fit_tire_scale,
    load_gain,
    nominal_lateral_model,
    slip_gain,
    tire_force,
)


# ------------------------------------------------------------------------- tire law
def test_slip_gain_is_the_printed_piecewise_law():
    # eq. 2.87: lambda on [0, 4], 0.125 lambda + 3.5 on (4, 8), 4.5 from 8 (continuous).
    # Exact: at these points every operation has a dyadic result (no rounding anywhere).
    assert [slip_gain(v) for v in (0.0, 2.0, 4.0, 6.0, 8.0, 20.0)] == [
        0.0,
        2.0,
        4.0,
        4.25,
        4.5,
        4.5,
    ]
    assert slip_gain(4.0 + 1e-12) == pytest.approx(4.0, abs=1e-12)


def test_load_gain_is_the_printed_law_and_jumps_at_4000_newton():
    # eq. 2.88 as printed: 0.5 w up to 4000 N, 0.05 w + 600 above: 2000 N drops to 800 N.
    assert load_gain(3000.0) == 1500.0  # exact: 0.5 w
    assert load_gain(4000.0) == 2000.0
    assert load_gain(4000.0 + 1e-9) == pytest.approx(800.0, abs=1e-9)
    assert load_gain(7164.0) == pytest.approx(958.2, abs=1e-12)


def test_tire_force_is_odd_saturates_in_degrees_and_opposes_slip():
    p = VehicleParameters()
    load = p.front_load
    one_deg = math.radians(1.0)
    per_deg = p.tires_per_axle * p.C_r * load_gain(load / p.tires_per_axle)
    assert tire_force(one_deg, load, p) == pytest.approx(-per_deg, rel=1e-14)
    assert tire_force(-one_deg, load, p) == pytest.approx(per_deg, rel=1e-14)
    assert tire_force(math.radians(30.0), load, p) == pytest.approx(-4.5 * per_deg, rel=1e-14)
    assert tire_force(0.0, load, p) == 0.0


def test_parameters_refuse_bad_values():
    with pytest.raises(ValueError, match="C_r must be > 0"):
        VehicleParameters(C_r=0.0)
    with pytest.raises(ValueError, match="slip_unit must be one of"):
        VehicleParameters(slip_unit="grad")
    with pytest.raises(ValueError, match="tires_per_axle must be an int >= 1"):
        VehicleParameters(tires_per_axle=0)
    with pytest.raises(ValueError, match="U_nominal must be > 0"):
        LaneChangeVehicle(U_nominal=-1.0)


# ---------------------------------------------------------------- bicycle model
def test_operating_point_is_straight_running():
    veh = LaneChangeVehicle()
    dx = veh.f(0.0, veh.operating_point(), np.array([0.0]), np.array([]))
    assert dx == pytest.approx([30.0, 0.0, 0.0, 0.0, 0.0, 0.0], abs=1e-13)


def test_eta_is_the_lateral_velocity_and_its_derivative_the_flow_derivative():
    veh = LaneChangeVehicle()
    rng = np.random.default_rng(2)
    for _ in range(10):
        x = np.array([5.0, 1.0, *rng.uniform(-0.1, 0.1, 1), 30.0, *rng.uniform(-1, 1, 2)])
        delta = float(rng.uniform(-0.1, 0.1))
        dx = veh.f(0.0, x, np.array([delta]), np.array([]))
        assert veh.lateral_state(x)[1] == pytest.approx(dx[1], rel=1e-14)
        h = 1e-6  # along the flow: truncation h^2 |eta'''| ~ 1e-10, rounding eps |eta|/h ~ 1e-9
        up = veh.lateral_state(x + h * dx)[1]
        down = veh.lateral_state(x - h * dx)[1]
        assert (up - down) / (2 * h) == pytest.approx(veh.lateral_acceleration(x, delta), abs=1e-7)


def test_domain_violation_when_the_car_stops():
    veh = LaneChangeVehicle()
    assert veh.domain_violation(veh.operating_point()) is None
    assert "U = 0.0" in veh.domain_violation(np.array([0, 0, 0, 0.0, 0, 0]))


# ------------------------------------------------------------- linearisation, C_r
def test_linearisation_equals_finite_difference_jacobian():
    # a_y = d eta'/d y_E, a_eta = d eta'/dV, b_v = d eta'/d delta at the operating point.
    # Central differences with h = 1e-6: the tire law is linear below 4 deg and
    # atan(x) = x - x^3/3 + ..., so the truncation is ~ (h/U)^2 relative (1e-15); the
    # rounding is ~ eps |eta'| / h with |eta'| ~ |a_eta| h: also ~ 1e-15 relative.
    veh = LaneChangeVehicle()
    nom = nominal_lateral_model(veh)
    x_op = veh.operating_point()
    h = 1e-6

    def d_eta_dot(index=None, d_delta=0.0):
        e = np.zeros(6)
        if index is not None:
            e[index] = h
        up = veh.lateral_acceleration(x_op + e, d_delta * h)
        down = veh.lateral_acceleration(x_op - e, -d_delta * h)
        return (up - down) / (2 * h)

    assert d_eta_dot(index=1) == pytest.approx(nom.a_y, abs=1e-12)
    assert d_eta_dot(index=4) == pytest.approx(nom.a_eta, rel=1e-12)
    assert d_eta_dot(d_delta=1.0) == pytest.approx(nom.b_v, rel=1e-12)
    # What the nominal model leaves to xi: d eta'/d theta = U' = 0, d eta'/d r = c_r.
    assert d_eta_dot(index=2) == pytest.approx(0.0, abs=1e-9)
    p = veh.params
    c_r = p.b * p.cornering_stiffness(p.rear_load) - p.a * p.cornering_stiffness(p.front_load)
    assert d_eta_dot(index=5) == pytest.approx(c_r / (p.m * 30.0), rel=1e-9)
    A, B, E = nom.matrices()
    assert A.tolist() == [[0.0, 1.0], [0.0, nom.a_eta]]
    assert B.tolist() == [[0.0], [nom.b_v]] and E.tolist() == [[0.0], [1.0]]


def test_a_y_a_eta_b_v_reproduce_the_printed_digits():
    nom = nominal_lateral_model(LaneChangeVehicle())  # U = 30 m/s, l. 2634
    assert nom.a_y == 0.0  # printed a_y = 0, l. 2638
    assert judge_printed("-3.7471", nom.a_eta)  # l. 2638
    assert judge_printed("-63.389", nom.b_v)  # l. 2638


def test_tire_scale_root_find_recovers_cr_04_per_degree():
    fit = fit_tire_scale("-3.7471", "-63.389")
    lo, hi = fit.joint_interval
    assert lo <= 0.4 <= hi
    assert fit.from_a_eta == pytest.approx(0.3999953, abs=1e-7)
    assert fit.from_b_v == pytest.approx(0.3999986, abs=1e-7)
    assert lo <= fit.least_squares <= hi


def test_tire_law_on_the_axle_load_reproduces_no_single_cr():
    # The literal reading (f_w of the 7164 N / 5591 N axle loads): the two roots differ by
    # 7.7 %, each missing the other coefficient by thousands of half-units.
    fit = fit_tire_scale("-3.7471", "-63.389", tires_per_axle=1)
    assert fit.joint_interval is None
    assert fit.from_b_v / fit.from_a_eta == pytest.approx(1.0772, abs=1e-4)
    assert abs(fit.b_v_residual) > 4.5 and abs(fit.a_eta_residual) > 0.28


def test_linearisation_cannot_tell_degrees_from_radians():
    deg = fit_tire_scale("-3.7471", "-63.389", slip_unit="deg")
    rad = fit_tire_scale("-3.7471", "-63.389", slip_unit="rad")
    assert rad.least_squares == pytest.approx(deg.least_squares * 180.0 / math.pi, rel=1e-12)
    veh = LaneChangeVehicle()
    in_rad = replace(veh, params=replace(veh.params, slip_unit="rad", C_r=rad.least_squares))
    a, b = (
        nominal_lateral_model(in_rad),
        nominal_lateral_model(replace(veh, params=replace(veh.params, C_r=deg.least_squares))),
    )
    assert (a.a_eta, a.b_v) == pytest.approx((b.a_eta, b.b_v), rel=1e-12)


# --------------------------------------------------------------------- the example
def test_bicycle_rk4_matches_the_scipy_reference():
    runs = lane_change_runs()
    veh, design = runs.vehicle, runs.design
    law = ObservedStateController(
        min_energy_sliding_mode(design, input_name="delta"), veh.lateral_state
    )
    ref = simulate(
        veh,
        law,
        veh.operating_point(),
        duration=0.3,
        control_dt=1e-3,
        method="scipy",
        rtol=1e-11,
        atol=1e-11,
    )
    # RK4 at 1 ms against DOP853 at 1e-11: the hold intervals are integrated separately
    # by both; RK4's global error is O(h^4) (about 1e-11 here), far below the bound.
    assert np.max(np.abs(ref.x - runs.nonlinear_run.x[:301])) < 1e-9


def test_observed_controller_feeds_the_lateral_state():
    runs = lane_change_runs()
    r = runs.nonlinear_run
    s = r.signal("s")
    phi = r.signal("phi")
    C = runs.design.C
    lateral = np.array([runs.vehicle.lateral_state(x) for x in r.x[:-1]])
    assert s == pytest.approx(lateral @ C + phi, abs=1e-12)


def test_nominal_run_meets_the_terminal_constraint_within_its_sampling_error():
    runs = lane_change_runs()
    dt, g = 1e-3, runs.design.M / runs.design.epsilon
    predicted = dt * runs.terminal_error_per_dt
    error = runs.nominal_run.x[-1] - np.array([5.0, 0.0])  # y_E(3) = 5, eta(3) = 0, l. 2620
    assert np.all(np.abs(error - predicted) <= g * dt * np.abs(predicted))


def test_bicycle_run_reaches_the_lane_and_pins_the_figure_mismatches():
    runs = lane_change_runs()
    r = runs.nonlinear_run
    y, eta = np.array([runs.vehicle.lateral_state(x) for x in r.x]).T
    assert abs(y[-1] - 5.0) <= 0.05 and abs(eta[-1]) <= 0.1  # Figs 2.9/2.11 readings
    assert 80.0 < r.signal("x_E")[-1] <= 90.0  # Fig. 2.11's axis
    U = r.signal("U")
    # Fig. 2.10's axis (29.2..30.1) implies min U in [29.2, 29.3) and max U > 30; ours:
    assert U.min() > 29.3 and U.max() == U[0] == 30.0
    # Fig. 2.9's axis down to -3 implies a curve below -2; ours stays near zero:
    assert min(y.min(), eta.min()) > -0.1
    # The tires saturate: the lumped xi exceeds M and |s| leaves the boundary layer.
    assert np.max(np.abs(r.signal("s"))) > runs.design.epsilon
    # The law steers beyond twice the nominal minimum-energy peak (about 6.87 deg).
    assert runs.nominal_delta_peak == pytest.approx(
        np.degrees(np.max(np.abs(runs.nominal_run.u))), rel=1e-15
    )
    assert np.degrees(np.max(np.abs(r.u))) > 2 * runs.nominal_delta_peak


def test_published_entries_have_the_expected_verdicts():
    # The evidence of these: test_a_y_a_eta_b_v_reproduce_the_printed_digits and
    # test_nominal_run_meets_the_terminal_constraint_within_its_sampling_error.
    got = {e.key: e for e in entries()}
    for key in ("sec2.7.a_y", "sec2.7.a_eta", "sec2.7.b_v"):
        assert got[key].status == "match"
    for key in ("sec2.7.nominal.yE_final", "sec2.7.nominal.eta_final"):
        assert got[key].status == "match"
    assert all(e.reason for e in got.values())


def test_axle_load_verdict_rests_on_disjoint_intervals():
    # thesis-error because no C_r rounds to both printed coefficients under the literal
    # axle-load reading, while the per-tire reading has one (Table 2.4's C_r: not given).
    got = {e.key: e for e in entries()}
    runs = lane_change_runs()
    lit, fit = runs.fit_axle_load, runs.fit
    assert lit.joint_interval is None and lit.a_eta_interval[1] < lit.b_v_interval[0]
    assert abs(lit.b_v_residual) > 9000 * printed_tolerance("-63.389")
    assert abs(lit.a_eta_residual) > 5000 * printed_tolerance("-3.7471")
    assert got["table2.4.Cr.axle_load"].status == "thesis-error"
    p = runs.vehicle.params
    assert f"({p.front_load:.0f} N, {p.rear_load:.0f} N" in got["table2.4.Cr.axle_load"].reason
    assert fit.joint_interval is not None
    assert got["table2.4.Cr"].status == "not-reproducible"
    assert f"C_r = {runs.fit_rad.least_squares:.3f} fits" in got["table2.4.Cr"].reason


def test_psi12_verdict_rests_on_its_rank():
    # Rank at numpy's default tolerance (sigma_1 max(shape) eps): 2 < n + 1 = 3.
    got = {e.key: e for e in entries()}
    A, B, _ = lane_change_runs().nominal.matrices()
    sol = min_energy_osmc_fundamental(A, B, [2.0, 1.0], 0.2, 0.1, x0=[0, 0], x_f=[5, 0], t_f=3.0)
    P12 = sol.psi_f[:3, 3:]
    sv = np.linalg.svd(P12, compute_uv=False)
    tol = sv[0] * 3 * np.finfo(float).eps
    assert sv[2] <= tol < sv[1]
    assert np.linalg.matrix_rank(P12) == got["eq2.77.psi12_rank"].ours == 2
    assert got["eq2.77.psi12_rank"].status == "thesis-error"


def test_figure_verdicts_rest_on_their_intervals():
    # The intervals of the reasons: end points read to a tenth of a tick, axis limits under
    # MATLAB's automatic limits (module docstring).
    got = {e.key: e for e in entries()}
    runs = lane_change_runs()
    r = runs.nonlinear_run
    y, eta = np.array([runs.vehicle.lateral_state(x) for x in r.x]).T
    U, x_E = r.signal("U"), r.signal("x_E")
    expected = {
        "fig2.9.yE_final": (4.95 <= y[-1] <= 5.05, "figure-only"),
        "fig2.11.yE_max": (4.5 < y.max() <= 5.0, "mismatch"),  # ours 5.014
        "fig2.9.eta_final": (-0.1 <= eta[-1] <= 0.1, "figure-only"),
        "fig2.9.axis_min": (-3.0 <= min(y.min(), eta.min()) < -2.0, "mismatch"),
        "fig2.10.U_min": (29.2 <= U.min() < 29.3, "mismatch"),  # ours 29.64
        "fig2.11.xE_final": (80.0 < x_E[-1] <= 90.0, "figure-only"),
    }
    for key, (inside, status) in expected.items():
        assert got[key].status == ("figure-only" if inside else "mismatch") == status, key
    # No reading: not-reproducible, said so; the nominal steering peak is no entry.
    for key in ("fig2.9.eta_peak", "sec2.7.nonlinear.delta_peak"):
        assert got[key].status == "not-reproducible" and got[key].printed is None
        assert "no reading" in got[key].reason
    assert "sec2.7.nominal.delta_peak" not in got
    assert f"{runs.nominal_delta_peak:.3f} deg" in got["sec2.7.nonlinear.delta_peak"].reason


def test_every_design_parameter_reaches_the_design():
    values = {**defaults(PARAMETERS), "M": 10.0, "epsilon": 0.2, "t_f": 3.5, "y_E_final": 4.0}
    vehicle = LaneChangeVehicle(U_nominal=30.0)
    d = design(vehicle, values)
    assert (d.M, d.epsilon, d.t_f, d.x_f.tolist()) == (10.0, 0.2, 3.5, [4.0, 0.0])
    law = controller_factory(vehicle, values)()
    assert law.inner.M == 10.0 and law.inner.epsilon == 0.2
    published = design()  # the published values
    assert (published.M, published.epsilon, published.t_f) == (15.0, 0.1, 3.0)
    assert published.x_f.tolist() == [5.0, 0.0] and published.x0.tolist() == [0.0, 0.0]
