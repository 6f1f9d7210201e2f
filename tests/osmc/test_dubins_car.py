"""The Dubins car (eq. 5.36), its chained form (5.35) and the two-stage SMC (5.37-5.48)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from osmc.controllers.chained_form_sliding_mode import (
    ChainedFormSlidingModeControl,
    InChainedCoordinates,
)
from osmc.design.chained_form import (
    chained_form_smc_design,
    first_stage_convergence_time,
    ideal_first_stage,
    ideal_interval,
    real_power,
    single_interval_design,
    surfaces,
    terminal_floor,
    terminal_time,
)
from osmc.parameters import defaults
from osmc.published import ch5_dubins_car as ch5
from osmc.rollout import RolloutError, Status
from osmc.simulate import simulate
from osmc.systems.chained_form import ChainedForm, chained_rates
from osmc.systems.dubins_car import DubinsCar, DubinsCarChainedTransform, DubinsCarParameters

TRANSFORM = DubinsCarChainedTransform(DubinsCarParameters(wheelbase=1.0))
Z0 = TRANSFORM.to_chained(ch5.X0)  # (3, 0, 0, 1)


def _single_interval(**values):
    """The single-interval design with some parameter values changed."""
    variant = "single_interval"
    return ch5.design(variant, params={**defaults(ch5.parameters(variant)), **values})


def _random_states(rng, n):
    """Car states well inside the chart |theta|, |phi| < pi/2."""
    return np.column_stack(
        [
            rng.uniform(-3, 3, n),
            rng.uniform(-3, 3, n),
            rng.uniform(-1.2, 1.2, n),
            rng.uniform(-1.2, 1.2, n),
        ]
    )


@pytest.fixture(scope="module")
def published_run():
    return ch5.example_rollout(ch5.design("published"))


@pytest.fixture(scope="module")
def corrected_run():
    return ch5.example_rollout(ch5.design("single_interval"))


# ---------------------------------------------------------------------- the car model
def test_constant_steering_drives_the_circle_of_radius_l_over_tan_phi():
    # Eq. 5.36 with v1 = 1.5 m/s, v2 = 0, phi = 0.4 rad: a circle of radius R = l / tan phi
    # traversed at theta' = v1 tan(phi) / l (closed form), l = 2 m.
    car = DubinsCar(DubinsCarParameters(wheelbase=2.0))
    v1, phi = 1.5, 0.4
    sol = scipy.integrate.solve_ivp(
        lambda t, x: car.f(t, x, np.array([v1, 0.0]), np.zeros(2)),
        (0.0, 3.0),
        [0.0, 0.0, 0.0, phi],
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
    )
    w, radius = v1 * math.tan(phi) / 2.0, 2.0 / math.tan(phi)
    expected = [radius * math.sin(3 * w), radius * (1 - math.cos(3 * w)), 3 * w, phi]
    assert np.allclose(sol.y[:, -1], expected, atol=1e-9)


def test_input_disturbance_adds_to_the_velocities():
    car = DubinsCar()
    x = np.array([0.0, 0.0, 0.3, 0.2])
    assert np.allclose(
        car.f(0.0, x, np.array([1.0, 2.0]), np.array([0.5, -1.0])),
        car.f(0.0, x, np.array([1.5, 1.0]), np.zeros(2)),
        rtol=0,
        atol=0,
    )


def test_domain_violation_at_the_transformation_and_steering_singularities():
    car = DubinsCar()
    assert car.domain_violation(np.array([0.0, 0.0, 1.5, 1.5])) is None
    assert "theta" in car.domain_violation(np.array([0.0, 0.0, math.pi / 2, 0.0]))
    assert "phi" in car.domain_violation(np.array([0.0, 0.0, 0.0, -math.pi / 2]))
    with pytest.raises(ValueError, match="theta"):
        TRANSFORM.to_chained((0.0, 0.0, -2.0, 0.0))
    with pytest.raises(ValueError, match="wheelbase"):
        DubinsCarParameters(wheelbase=0.0)


def test_chained_transform_and_input_change_round_trip():
    rng = np.random.default_rng(0)
    for x in _random_states(rng, 200):
        z = TRANSFORM.to_chained(x)
        assert np.allclose(TRANSFORM.from_chained(z), x, rtol=0, atol=1e-12)
        u = rng.uniform(-5, 5, 2)
        v = TRANSFORM.input_from_chained(x, u)
        assert np.allclose(TRANSFORM.input_to_chained(x, v), u, rtol=1e-12, atol=1e-12)
    for z in rng.uniform(-4, 4, (200, 4)):
        assert np.allclose(TRANSFORM.to_chained(TRANSFORM.from_chained(z)), z, atol=1e-10)


@pytest.mark.parametrize("wheelbase", [1.0, 2.5])
def test_transformed_car_dynamics_are_the_chained_form(wheelbase):
    # d/dt to_chained(x) along eq. 5.36 driven by v = input_from_chained(x, u) must be
    # (u1, u2, x2 u1, x3 u1). Central differences along x +- h xdot with a state-space step
    # h |xdot| = 1e-6: truncation (1e-6)^2 |D^3 z| |xdot| / 6 <~ 1e-12 * 1e4 * 50 / 6 ~ 1e-7
    # and rounding eps |z| |xdot| / 1e-6 <~ 2e-16 * 20 * 50 / 1e-6 ~ 2e-7 for the states drawn
    # (|theta|, |phi| <= 1.2 rad: |z| <~ 20, |D^3 z| <~ 1e4, |xdot| <~ 50), so 1e-5 (relative
    # to 1 + |rate|) bounds both.
    car = DubinsCar(DubinsCarParameters(wheelbase=wheelbase))
    transform = DubinsCarChainedTransform(car.parameters)
    rng = np.random.default_rng(1)
    for x in _random_states(rng, 100):
        u = rng.uniform(-2, 2, 2)
        v = np.array(transform.input_from_chained(x, u))
        xdot = car.f(0.0, x, v, np.zeros(2))
        h = 1e-6 / np.linalg.norm(xdot)
        zp = np.array(transform.to_chained(x + h * xdot))
        zm = np.array(transform.to_chained(x - h * xdot))
        rates = chained_rates(transform.to_chained(x), u[0], u[1])
        assert np.allclose((zp - zm) / (2 * h), rates, rtol=1e-5, atol=1e-5)


def test_chained_form_plant_is_eq_5_35():
    plant = ChainedForm(order=5)
    rates = plant.f(0.0, np.array([1.0, 2.0, 3.0, 4.0, 5.0]), np.array([0.5, -1.0]), np.zeros(2))
    assert rates.tolist() == [0.5, -1.0, 1.0, 1.5, 2.0]
    assert plant.state_names == ("x1", "x2", "x3", "x4", "x5")
    with pytest.raises(ValueError, match="order"):
        ChainedForm(order=2)


# -------------------------------------------------------------------------- the design
def test_real_power_is_the_real_root():
    assert real_power(-32.0, 3, 5) == pytest.approx(-8.0, rel=1e-14)
    assert real_power(-32.0, -2, 5) == pytest.approx(0.25, rel=1e-14)  # even numerator
    assert real_power(-32.0, -7, 5) == pytest.approx(-1.0 / 128.0, rel=1e-14)
    assert real_power(0.0, -7, 5) == 0.0  # the zero-base convention
    assert real_power(-1e-12, -2, 5, floor=1e-2) == pytest.approx(1e-2 ** (-0.4), rel=1e-14)
    assert real_power(-1e-12, -7, 5, floor=1e-2) == pytest.approx(-(1e-2 ** (-1.4)), rel=1e-14)


def test_terminal_time_is_the_finite_time_formula_and_floor_its_inverse():
    # x' = -2 x^(3/5) from x0 = 0.7: closed form q/(c(q-p)) x0^((q-p)/q); solve_ivp event.
    t_c = terminal_time(2.0, 3, 5, 0.7)
    assert t_c == pytest.approx(5 / (2 * 2) * 0.7**0.4, rel=1e-15)

    def hit(t, y):
        return y[0] - 1e-6

    hit.terminal = True
    sol = scipy.integrate.solve_ivp(
        lambda t, y: [-2.0 * real_power(y[0], 3, 5)],
        (0.0, 2.0),
        [0.7],
        events=hit,
        rtol=1e-12,
        atol=1e-14,
    )
    # x reaches 1e-6 at t_c - (5/4) (1e-6)^0.4 (closed form); solve_ivp's rtol 1e-12 on a
    # solution that is smooth away from its terminal point gives the event to ~1e-10 s.
    assert sol.t_events[0][0] == pytest.approx(t_c - 1.25 * 1e-6**0.4, abs=1e-9)
    assert terminal_time(1.0, 3, 5, terminal_floor(1.0, 3, 5, 0.01)) == pytest.approx(0.01)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"p1": 2}, "p1 must be a positive odd"),
        ({"q2": 4}, "q2 must be a positive odd"),
        ({"p1": 5, "q1": 3}, "q1 must exceed p1"),
        ({"p2": 3, "q2": 9}, "relatively prime"),
        ({"p1": 3.0}, "p1 must be an integer"),
        ({"c1": 0.0}, "c1"),
        ({"c2": -1.0}, "c2"),
        ({"switching_gain": 0.0}, "switching_gain"),
        ({"second_stage_gain": -2.0}, "second_stage_gain"),
        ({"switching_interval": 0.0}, "switching_interval"),
        ({"first_stage_duration": -4.0}, "first_stage_duration"),
        ({"dead_zone": 0.0}, "dead_zone"),
        ({"control_dt": 0.0}, "control_dt"),
        ({"control_dt": 1e-3, "floor_periods": 0}, "floor_periods"),
    ],
)
def test_design_refuses_bad_parameters(change, message):
    args = {**ch5.TABLE_5_5, "dead_zone": ch5.DEAD_ZONE, **change}
    with pytest.raises(ValueError, match=message):
        chained_form_smc_design(**args)


def test_floors_are_the_terminal_levels_of_ten_periods():
    d = chained_form_smc_design(**ch5.TABLE_5_5, dead_zone=0.01, control_dt=1e-3)
    assert d.x4_floor == pytest.approx((0.4 * 1.0 * 1e-2) ** 2.5, rel=1e-14)
    assert d.s1_floor == pytest.approx((0.4 * 1.0 * 1e-2) ** 2.5, rel=1e-14)
    assert ch5.design("published").x4_floor == 0.0 and ch5.design("published").control_dt is None


def test_ideal_interval_on_the_manifold_is_the_terminal_closed_form():
    # On s1 = s2 = 0 with u1 = +1 from x4 = 0.8: x3 = -c1 x4^(3/5), x2 = (3/5) c1^2 x4^(1/5);
    # x4(t) = (x4^(2/5) - (2/5) c1 t)^(5/2), zero at t = 2.5 x4^(2/5) / c1 (c1 = 1.7).
    d = chained_form_smc_design(**{**ch5.TABLE_5_5, "c1": 1.7}, dead_zone=0.01)
    x4 = 0.8
    z = (0.0, 0.6 * 1.7**2 * x4**0.2, -1.7 * x4**0.6, x4)
    assert np.allclose(surfaces(d, z, 1.0), (0.0, 0.0), atol=1e-15)
    piece = ideal_interval(d, z, 1.0, t_end=1.0)
    assert piece.reach_time == pytest.approx(0.0, abs=1e-14)
    assert piece.convergence_time == pytest.approx(2.5 * x4**0.4 / 1.7, rel=1e-12)
    x4_1 = (x4**0.4 - 0.4 * 1.7) ** 2.5
    expected = (1.0, 0.6 * 1.7**2 * x4_1**0.2, -1.7 * x4_1**0.6, x4_1)
    assert np.allclose(piece.z_end, expected, rtol=1e-9, atol=1e-12)


def test_ideal_reaching_phase_is_the_s2_ramp():
    # From x(0) of §5.3.3 with u1 = -1: s1(0) = s2(0) = -1, s2 reaches 0 at |s2(0)|/M = 1/3 s.
    d = ch5.design("published")
    piece = ideal_interval(d, Z0, -1.0, t_end=0.2)
    assert (piece.s1_start, piece.s2_start) == (-1.0, -1.0)
    assert piece.reach_time == pytest.approx(1.0 / 3.0, rel=1e-15)
    # s2(0.2) = -1 + 3 * 0.2 = -0.4, recomputed from the reconstructed state
    assert surfaces(d, piece.z_end, -1.0)[1] == pytest.approx(-0.4, abs=1e-9)


def test_first_interval_cannot_converge_within_delta():
    # The premise of the two-stage design fails for Table 5.5: the ideal motion from x(0)
    # needs more than Delta = 2 s, and the ideal state at T = 4 s is not zero.
    d = ch5.design("published")
    t_c = first_stage_convergence_time(d, Z0)
    assert t_c > d.switching_interval
    assert t_c == pytest.approx(3.4874, abs=5e-5)
    pieces = ideal_first_stage(d, Z0)
    assert [p.sigma for p in pieces] == [-1.0, 1.0]
    assert not any(p.converged for p in pieces)
    assert np.linalg.norm(pieces[-1].z_end[1:]) > 0.3


@pytest.mark.parametrize("dt", [1e-3, 1e-4])
def test_sampled_first_stage_converges_to_the_ideal_motion(dt):
    # Once s2 is reached, each hold moves s2 by at most M dt, and the (s1, x4) cascade
    # contracts, so the sampled state stays within the band M dt of the ideal one.
    d = ch5.design("published")
    ideal_t = np.array(ideal_first_stage(d, Z0)[-1].z_end)
    r = simulate(ChainedForm(), ChainedFormSlidingModeControl(d), Z0, duration=4.0, control_dt=dt)
    assert np.max(np.abs(r.x[-1] - ideal_t)) <= d.switching_gain * dt


def test_car_first_stage_follows_the_ideal_chained_motion(published_run):
    # The car holds (v1, v2) rather than (u1, u2) over a period: u1 = v1 cos(theta) drifts
    # by O(dt) within a hold, a second error of the order of the band: bound 2 M dt.
    d = ch5.design("published")
    ideal_t = np.array(ideal_first_stage(d, Z0)[-1].z_end)
    i = round(4.0 / ch5.CONTROL_DT)
    z_t = np.array(TRANSFORM.to_chained(published_run.x[i]))
    assert np.max(np.abs(z_t - ideal_t)) <= 2 * d.switching_gain * ch5.CONTROL_DT


def test_single_interval_design_needs_t_above_the_convergence_time():
    fixed = ch5.design("single_interval")
    assert fixed.switching_interval == fixed.first_stage_duration == 4.0
    short = chained_form_smc_design(
        **{**ch5.TABLE_5_5, "first_stage_duration": 3.0}, dead_zone=0.01
    )
    with pytest.raises(ValueError, match="ideal convergence time"):
        single_interval_design(short, Z0)


# ---------------------------------------------------------------------------- the law
def _law(**change):
    return ChainedFormSlidingModeControl(
        chained_form_smc_design(**{**ch5.TABLE_5_5, **change}, dead_zone=0.01)
    )


def test_u1_switches_every_delta_then_becomes_minus_k_x1():
    law = _law()
    z = (3.0, 0.1, 0.2, 0.5)
    law.reset(z, 10.0)
    u1 = {t: law(t, z)[0][0] for t in (10.0, 11.999, 12.0, 13.999)}
    assert u1 == {10.0: -1.0, 11.999: -1.0, 12.0: 1.0, 13.999: 1.0}
    assert (law.stage, law.phase, law.t_last_switch) == (1, 1, 12.0)
    (u1_2, _), diag = law(14.0, z)
    assert u1_2 == -2.0 * 3.0 and law.stage == 2 and diag[0] == 2.0
    law.reset((-3.0, 0.1, 0.2, 0.5), 0.0)  # x1(0) < 0: u1 = +1 first
    assert law(0.0, z)[0][0] == 1.0 and (law.stage, law.phase) == (1, 0)
    law.reset((0.0, 0.1, 0.2, 0.5), 0.0)  # decision: sgn 0 taken as +1
    assert law(0.0, z)[0][0] == -1.0
    with pytest.raises(ValueError, match="time went back"):
        law(-1.0, z)


@pytest.mark.parametrize("first", [3.0, -3.0])
def test_u2_makes_the_second_surface_rate_minus_m_sign(first):
    # Along x' = (u1, u2, x2 u1, x3 u1) with the law's (u1, u2), s2' = -M sgn(s2) (5.44-5.46).
    # Central differences of s2 with h = 1e-6 s; s2 is smooth away from x4 = 0, s1 = 0.
    law = _law(c1=1.3, c2=0.7, switching_gain=2.5)
    d = law.design
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(50):
        z = np.array([first, *rng.uniform(-1, 1, 2), rng.uniform(0.2, 1.0) * rng.choice([-1, 1])])
        law.reset(z, 0.0)
        (u1, u2), diag = law(0.0, z)
        s1 = diag[2]
        if abs(s1) < 0.05:
            continue
        rates = np.array(chained_rates(z, u1, u2))
        sp = surfaces(d, z + h * rates, u1)[1]
        sm = surfaces(d, z - h * rates, u1)[1]
        assert (sp - sm) / (2 * h) == pytest.approx(-2.5 * np.sign(diag[3]), abs=1e-5)


def test_equivalent_u2_on_the_manifold_is_unbounded_as_x4_vanishes():
    # On s1 = s2 = 0 with u1 = +1: u2_eq = -(3/25) c1^3 x4^(-1/5) (eq. 5.45 without the
    # switching part; closed form from the terminal motion), -> -inf as x4 -> 0.
    law = _law(c1=1.5)
    for x4 in (1.0, 1e-3, 1e-9):
        z = (-1.0, 0.6 * 1.5**2 * x4**0.2, -1.5 * x4**0.6, x4)
        law.reset(z, 0.0)
        (u1, _), diag = law(0.0, z)
        assert u1 == 1.0 and abs(diag[2]) < 1e-12
        assert diag[6] == pytest.approx(-(3 / 25) * 1.5**3 * x4 ** (-0.2), rel=1e-9)


def test_dead_zone_switches_u2_off_in_stage_two():
    law = _law(first_stage_duration=1.0)
    z = (0.004, 0.3, 0.2, 0.5)  # |u1| = 2 * 0.004 = 0.008 <= epsilon = 0.01
    law.reset(z, 0.0)
    (u1, u2), diag = law(1.0, z)
    assert (u1, u2, diag[6]) == (-0.008, 0.0, 0.0)
    (u1, u2), _ = law(1.0, (0.006, 0.3, 0.2, 0.5))
    assert u1 == -0.012 and u2 != 0.0


def test_in_chained_coordinates_applies_the_input_change():
    law = _law()
    wrapped = InChainedCoordinates(_law(), TRANSFORM)
    x = (3.0, 1.0, 0.3, -0.2)
    z = TRANSFORM.to_chained(x)
    law.reset(z, 0.0)
    wrapped.reset(x, 0.0)
    u, diag = law(0.0, z)
    v, diag_w = wrapped(0.0, x)
    # Bits: the wrapper calls the same law and the same transformation (same code path).
    assert v == TRANSFORM.input_from_chained(x, u) and diag_w == diag
    assert wrapped.input_names == ("v1", "v2")


# ----------------------------------------------------------------- the §5.3.3 example
def test_published_run_switches_stage_at_t_and_starts_at_minus_one_surfaces(published_run):
    r = published_run
    assert r.ok
    stage = r.signal("stage")
    assert r.t_control[int(np.argmax(stage == 2.0))] == pytest.approx(4.0, abs=1e-12)
    assert (r.signal("s1")[0], r.signal("s2")[0]) == (-1.0, -1.0)
    # v1(T) = -k x1(T) / cos theta(T) (eqs 5.47 and the input change), x1(T) = 3 to O(dt)
    i = round(4.0 / ch5.CONTROL_DT)
    assert r.signal("v1")[i] == pytest.approx(-2.0 * r.x[i, 0] / math.cos(r.x[i, 2]), rel=1e-12)
    assert r.x[i, 0] == pytest.approx(3.0, abs=ch5.CONTROL_DT)


def test_published_claim_fails_the_car_is_not_at_the_origin(published_run):
    # Pinned failure of the §5.3.3 claim: y, theta, phi stay away from zero at 8 s, and the
    # final chained state is what the ideal first stage left, barely moved by stage 2
    # (its u1 = -k x1 has only x1(T) = 3 of travel).
    final = published_run.x[-1]
    assert abs(final[0]) < 2e-3  # x = x1 -> 3 exp(-2 * 4) = 1e-3
    assert final[1] > 0.05 and final[2] > 0.15 and final[3] > 0.2
    assert np.linalg.norm(final) > 0.3


@pytest.mark.parametrize(("dt", "eps"), [(1e-2, 0.01), (1e-3, 1e-3), (1e-3, 0.1)])
def test_published_failure_does_not_depend_on_period_or_dead_zone(dt, eps):
    r = ch5.example_rollout(chained_form_smc_design(**ch5.TABLE_5_5, dead_zone=eps), control_dt=dt)
    assert np.linalg.norm(r.x[-1]) > 0.3


def test_floors_leave_the_published_run_unchanged(published_run):
    floored = ch5.example_rollout(
        chained_form_smc_design(**ch5.TABLE_5_5, dead_zone=ch5.DEAD_ZONE, control_dt=ch5.CONTROL_DT)
    )
    # Bits: floors that never bind leave the same code path (same machine, same run).
    assert np.array_equal(floored.x, published_run.x)


def test_corrected_variant_reaches_the_origin_within_the_sampling_band(corrected_run):
    r = corrected_run
    d = ch5.design("single_interval")
    x1_t = r.x[round(4.0 / ch5.CONTROL_DT), 0]
    assert x1_t == pytest.approx(3.0 - 4.0, abs=1e-3)  # u1 = -1 over the whole first stage
    band = d.switching_gain * ch5.CONTROL_DT + abs(x1_t) * math.exp(-2.0 * 4.0)
    assert np.linalg.norm(r.x[-1]) <= band
    assert np.max(np.abs(r.signal("v2"))) < 10.0  # within Fig. 5.12's axis


@pytest.mark.parametrize("dt", [2e-3, 5e-4])
def test_corrected_variant_at_other_periods(dt):
    r = ch5.example_rollout(_single_interval(control_dt=dt), control_dt=dt)
    band = 3.0 * dt + 1.0 * math.exp(-2.0 * 4.0)
    assert np.linalg.norm(r.x[-1]) <= band
    assert np.max(np.abs(r.signal("v2"))) < 10.0


@pytest.mark.parametrize("dt", [2e-3, 1e-3, 5e-4])
def test_corrected_variant_needs_the_floors(dt):
    # Pinned: Delta = T alone is not enough for the sampled law. Without floors it meets the
    # singular powers as x4 -> 0: |u2| beyond 1e3 and either phi past pi/2 (a domain exit) or
    # a residual |x(8 s)| above 0.5; floors of one period (N = 1) still spike |v2| above 100.
    unfloored = single_interval_design(ch5.design("published"), Z0)
    try:
        r = ch5.example_rollout(unfloored, control_dt=dt)
        assert np.linalg.norm(r.x[-1]) > 0.5
    except RolloutError as err:
        assert err.rollout.status is Status.DOMAIN
        r = err.rollout
    assert np.max(np.abs(r.signal("u2"))) > 1e3
    one = single_interval_design(
        chained_form_smc_design(**ch5.TABLE_5_5, dead_zone=0.01, control_dt=dt, floor_periods=1),
        Z0,
    )
    assert np.max(np.abs(ch5.example_rollout(one, control_dt=dt).signal("v2"))) > 100.0


def test_entries_report_the_claim_as_failed(published_run):
    table = {e.key: e for e in ch5.entries()}
    assert table["table5.5.T.stage_switch"].status == "match"
    # The evidence behind every thesis-error: stage 1 cannot converge within Delta.
    d = ch5.design("published")
    t_c = table["sec5.3.2.first_interval_convergence_time"].ours
    assert t_c == pytest.approx(3.4874, abs=5e-5) and t_c > d.switching_interval
    # "Stabilised" means ending in the sampling band M dt + |x1(T)| exp(-k (8 - T)), which
    # the corrected variant meets (test above): 0.004 here, x1(T) = 3.
    x1_t = published_run.x[round(d.first_stage_duration / ch5.CONTROL_DT), 0]
    band = d.switching_gain * ch5.CONTROL_DT + abs(x1_t) * math.exp(-2.0 * 4.0)
    assert f"= {band:.3g}" in table["fig5.11.x_final"].reason
    assert abs(table["fig5.11.x_final"].ours) <= band
    assert table["fig5.11.x_final"].status == "figure-only"
    for key in ("fig5.11.y_final", "fig5.11.theta_final", "fig5.11.phi_final"):
        assert table[key].status == "thesis-error" and abs(table[key].ours) > band
    assert table["fig5.11.final_norm"].status == "thesis-error"
    assert table["fig5.13.end_xy"].status == "thesis-error"
    # The reason's 10 ms run is computed, and fails like the 1 ms one.
    coarse = ch5.example_rollout(d, control_dt=10 * ch5.CONTROL_DT)
    assert f"10 ms run ends at |x(8 s)| = {np.linalg.norm(coarse.x[-1]):.3g}" in (
        table["fig5.11.final_norm"].reason
    )
    # v1: the axis bottoms at -6 = -k x1(0), so min v1 in [-6, -4]; ours goes below it
    # because theta(T) != 0 (stage 1 unconverged).
    v1 = table["fig5.12.v1_min"]
    assert v1.ours < -6.0 and abs(published_run.x[round(4.0 / ch5.CONTROL_DT), 2]) > 0.2
    assert v1.status == "thesis-error"
    # v2: the auto-scaled axis +-10 puts the peak in (5, 10]; ours is below, no evidence.
    v2 = table["fig5.12.v2_peak"]
    assert v2.ours <= 5.0 and v2.status == "mismatch"
    # s: the axis [-0.2, 1.2] excludes s1(0) = s2(0) = -1, fixed by the printed law and x(0).
    sr = table["fig5.14.s_range"]
    assert (published_run.signal("s1")[0], published_run.signal("s2")[0]) == (-1.0, -1.0)
    assert sr.ours[0] < -0.2 and sr.status == "thesis-error"
    fixed = table["fig5.11.single_interval.final_norm"]
    assert "agrees" in fixed.reason and fixed.status == "figure-only"
    assert 5.0 < table["fig5.12.single_interval.v2_peak"].ours <= 10.0
    assert table["fig5.12.single_interval.v2_peak"].status == "figure-only"


def test_every_design_parameter_reaches_the_design():
    values = {
        **defaults(ch5.parameters("published")),
        "M": 4.0,
        "k": 3.0,
        "T": 5.0,
        "c1": 1.5,
        "c2": 2.0,
        "epsilon": 0.02,
        "Delta": 2.5,
    }
    d = ch5.design("published", params=values)
    gains = (d.switching_gain, d.second_stage_gain, d.first_stage_duration, d.c1, d.c2)
    assert gains == (4.0, 3.0, 5.0, 1.5, 2.0)
    assert (d.dead_zone, d.switching_interval, d.control_dt) == (0.02, 2.5, None)
    law = ch5.controller_factory("published", DubinsCar(ch5.CAR), values)()
    assert law.law.design == d
    # The single-interval variant: Delta = T, floors for the control period it is given.
    si = _single_interval(control_dt=2e-3, T=5.0)
    assert si.switching_interval == si.first_stage_duration == 5.0 and si.control_dt == 2e-3
    with pytest.raises(ValueError, match="unknown variant 'x'; valid variants: published"):
        ch5.design("x")
