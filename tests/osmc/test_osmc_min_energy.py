"""§2.7.1: minimum-energy OSMC with a fixed terminal state (eqs 2.62-2.81)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from osmc.controllers.min_energy_surface import MinEnergySurfaceRate, min_energy_sliding_mode
from osmc.design.osmc_min_energy import (
    controllability_gramian,
    min_energy_osmc,
    min_energy_osmc_fundamental,
    sampled_data_terminal_error,
)
from osmc.simulate import simulate
from osmc.systems.double_integrator import DoubleIntegrator
from osmc.systems.lane_change import LaneChangeVehicle, nominal_lateral_model

EPS = np.finfo(float).eps


def _lane_change_pair():
    A, B, _ = nominal_lateral_model(LaneChangeVehicle()).matrices()
    return A, B


def _lane_change_design(M=15.0, epsilon=0.1):
    A, B = _lane_change_pair()
    # Terminal constraints of §2.7.2 (l. 2620); C = [2, 1] as in the published example.
    return min_energy_osmc(A, B, [2.0, 1.0], M, epsilon, x0=[0, 0], x_f=[5, 0], t_f=3.0)


# ---------------------------------------------------------------------------- Gramian
def test_gramian_equals_quadrature_of_its_definition():
    A, B = _lane_change_pair()
    W = controllability_gramian(A, B, 3.0)
    ref, err = scipy.integrate.quad_vec(
        lambda s: scipy.linalg.expm(A * s) @ B @ B.T @ scipy.linalg.expm(A.T * s),
        0.0,
        3.0,
        epsabs=1e-10,
        epsrel=1e-12,
    )
    assert np.max(np.abs(W - ref)) <= 1e-11 * np.max(np.abs(ref)) + err


def test_gramian_of_fast_stable_modes_has_its_closed_form():
    # Diagonal A: W_ij = b_i b_j (1 - exp((l_i + l_j) T)) / -(l_i + l_j). The mode -1000
    # over 3 s would overflow a Van Loan step over the whole horizon (exp(3000)).
    lam = np.array([-1000.0, -1.0, 0.5])
    b = np.array([1.0, 2.0, -1.0])
    T = 3.0
    s = lam[:, None] + lam[None, :]
    closed = np.outer(b, b) * np.expm1(s * T) / s
    W = controllability_gramian(np.diag(lam), b, T)
    assert W == pytest.approx(closed, rel=1e-12)


# ------------------------------------------------------- closed forms and optimality
def test_double_integrator_transfer_equals_cubic_closed_form():
    # x1' = x2, x2' = u from rest to (d, 0) in T: u* = (6d/T^2)(1 - 2t/T),
    # x1* = d(3 r^2 - 2 r^3), r = t/T, energy (1/2)∫u*^2 = 6 d^2 / T^3. A is defective.
    A, B, _ = DoubleIntegrator().matrices()
    d, T, c1 = 2.0, 2.0, 1.5
    design = min_energy_osmc(A, B, [c1, 1.0], 1.0, 0.1, x0=[0, 0], x_f=[d, 0], t_f=T)
    assert design.energy == pytest.approx(6 * d**2 / T**3, rel=1e-12)
    for t in np.linspace(0.0, T, 9):
        r = t / T
        u = 6 * d / T**2 * (1 - 2 * r)
        x = np.array([d * (3 * r**2 - 2 * r**3), d * (6 * r - 6 * r**2) / T])
        assert design.control(t) == pytest.approx(u, abs=1e-12)
        assert design.state(t) == pytest.approx(x, abs=1e-12)
        v = -u - c1 * x[1]  # v* = -CB u* - CA x*, CB = 1, CA = [0, c1]
        assert design.surface_rate_taylor(t) == pytest.approx(v, abs=1e-12)


def test_design_meets_both_boundary_conditions():
    design = _lane_change_design()
    assert design.state(0.0) == pytest.approx([0.0, 0.0], abs=1e-14)
    assert design.augmented_state(3.0) == pytest.approx(design.z_f, abs=1e-11)
    assert design.z_f == pytest.approx([5.0, 0.0, -10.0], abs=0.0)


def test_energy_equals_integral_of_u_squared():
    design = _lane_change_design()
    integral, err = scipy.integrate.quad(lambda t: design.control(t) ** 2, 0.0, 3.0, limit=200)
    assert 0.5 * integral == pytest.approx(design.energy, rel=1e-10, abs=err)


def test_any_other_transfer_costs_more():
    # u* is orthogonal (in L2) to every w steering 0 to 0; then ∫(u*+w)^2 = ∫u*^2 + ∫w^2.
    design = _lane_change_design()
    A, B, T = design.A, design.B, 3.0
    ts = np.linspace(0.0, T, 1201)
    step = scipy.linalg.expm(A * (ts[1] - ts[0]))
    kernel = [B[:, 0]]  # e^{A(T - t)} B on the grid, from t = T backwards
    for _ in ts[1:]:
        kernel.append(step @ kernel[-1])
    kernel = np.array(kernel[::-1])
    u = kernel @ design.multiplier  # u*(t) = B' e^{A'(T - t)} lam
    q = np.sin(np.pi * ts / T) + 0.3 * ts
    reach = scipy.integrate.simpson(kernel * q[:, None], x=ts, axis=0)
    w = q - kernel @ np.linalg.solve(design.gramian, reach)  # projected onto 0 -> 0 transfers
    assert np.max(np.abs(scipy.integrate.simpson(kernel * w[:, None], x=ts, axis=0))) < 1e-9
    assert abs(scipy.integrate.simpson(u * w, x=ts)) < 1e-9 * np.sqrt(2 * design.energy)
    extra = 0.5 * scipy.integrate.simpson((u + w) ** 2, x=ts) - design.energy
    assert extra == pytest.approx(0.5 * scipy.integrate.simpson(w * w, x=ts), rel=1e-6)
    assert extra > 0.0


# --------------------------------------------------------------- the hot-path table
def test_taylor_table_equals_the_matrix_exponential_form():
    design = _lane_change_design()
    rng = np.random.default_rng(0)
    scale = max(abs(design.surface_rate(t)) for t in (0.0, 3.0))
    for t in np.concatenate([rng.uniform(0.0, 3.0, 40), [0.0, 3.0, 0.0625, 2.9375]]):
        assert design.surface_rate_taylor(t) == pytest.approx(
            design.surface_rate(t), abs=1e-12 * scale
        )


def test_surface_rate_callable_is_the_design_and_freezes_after_t_f():
    design = _lane_change_design()
    rate = MinEnergySurfaceRate(design)
    # Bits: the same Horner sum over the same table in Python floats (the same code path).
    assert rate(0.0, [0.0, 0.0], 0.0) == design.surface_rate_taylor(0.0)
    for t in (0.3, 1.7, 2.999):
        assert rate(t, [9.0, -9.0], 4.0) == design.surface_rate_taylor(t)  # open loop
    assert rate(3.0, [5.0, 0.0], -10.0) == 0.0
    assert rate(4.5, [5.0, 0.0], -10.0) == 0.0
    with pytest.raises(ValueError, match="before the design's t0"):
        rate(-0.1, [0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="redesign for this initial state"):
        rate(0.0, [0.1, 0.0], 0.0)


# ---------------------------------------------- the printed fundamental-matrix form
@pytest.mark.parametrize(
    ("plant", "C", "M"),
    [("lane", [2.0, 1.0], 0.2), ("lane", [0.0, 1.0], 0.05), ("double", [1.0, 1.0], 0.3)],
)
def test_gramian_form_equals_fundamental_matrix_form(plant, C, M):
    if plant == "lane":
        A, B = _lane_change_pair()
        x0, x_f, T = [0.0, 0.0], [5.0, 0.0], 3.0
    else:
        A, B, _ = DoubleIntegrator().matrices()
        x0, x_f, T = [1.0, -0.5], [0.0, 0.0], 2.0
    eps_bl = 0.1
    design = min_energy_osmc(A, B, C, M, eps_bl, x0=x0, x_f=x_f, t_f=T)
    printed = min_energy_osmc_fundamental(A, B, C, M, eps_bl, x0=x0, x_f=x_f, t_f=T)
    ts = np.linspace(0.0, T, 13)
    v = np.array([design.surface_rate(t) for t in ts])
    # The printed form computes v through Psi: its rounding error is about eps ||Psi||
    # times the scale of v.
    tol = EPS * np.linalg.norm(printed.psi_f, 2) * np.max(np.abs(v))
    for t, vt in zip(ts, v, strict=True):
        assert printed.surface_rate(t) == pytest.approx(vt, abs=tol)
    z = printed.augmented_state_costate(T)[:3]
    assert z == pytest.approx(design.z_f, abs=tol * T)


def test_psi12_is_singular_because_the_s_mode_is_uncontrollable():
    A, B = _lane_change_pair()
    for C, M, eps_bl in (([2.0, 1.0], 0.2, 0.1), ([0.0, 1.0], 0.1, 0.2), ([1.0, 3.0], 0.05, 0.1)):
        sol = min_energy_osmc_fundamental(A, B, C, M, eps_bl, x0=[0, 0], x_f=[5, 0], t_f=3.0)
        sv = sol.psi12_singular_values
        assert sv[-1] <= 64 * EPS * sv[0]  # rank n = 2 of n + 1 = 3
        # [C, 1] is a left eigenvector of Abar (eigenvalue -M/eps) that Bbar does not excite.
        w = np.append(C, 1.0)
        aug = sol.augmented
        assert w @ aug.A_bar == pytest.approx(-(M / eps_bl) * w, abs=1e-12 * M / eps_bl)
        assert w @ aug.B_bar[:, 0] == pytest.approx(0.0, abs=1e-15)


def test_printed_form_fails_at_the_example_gains():
    # M/eps = 150 over 3 s puts exp(450) in Psi; 1500 overflows it.
    A, B = _lane_change_pair()
    with pytest.raises(ValueError, match=r"lost its digits at .* = 450"):
        min_energy_osmc_fundamental(A, B, [2, 1], 15.0, 0.1, x0=[0, 0], x_f=[5, 0], t_f=3.0)
    with pytest.raises(ValueError, match="overflows"):
        min_energy_osmc_fundamental(A, B, [2, 1], 15.0, 0.01, x0=[0, 0], x_f=[5, 0], t_f=3.0)


# ------------------------------------------------------------------------ bad input
def test_refuses_bad_input():
    A, B = _lane_change_pair()
    kw = {"x0": [0, 0], "x_f": [5, 0]}
    for fn in (min_energy_osmc, min_energy_osmc_fundamental):
        with pytest.raises(ValueError, match="t_f must be > t0"):
            fn(A, B, [2, 1], 15.0, 0.1, t_f=0.0, **kw)
        with pytest.raises(ValueError, match="t_f must be > t0"):
            fn(A, B, [2, 1], 15.0, 0.1, t_f=1.0, t0=2.0, **kw)
        with pytest.raises(ValueError, match="not controllable"):
            fn(np.diag([-1.0, -2.0]), [1.0, 0.0], [1, 1], 15.0, 0.1, t_f=3.0, **kw)
        with pytest.raises(ValueError, match="x0 must be a vector of length 2"):
            fn(A, B, [2, 1], 15.0, 0.1, t_f=3.0, x0=[0, 0, 0], x_f=[5, 0])
        with pytest.raises(ValueError, match="epsilon must be > 0"):
            fn(A, B, [2, 1], 15.0, 0.0, t_f=3.0, **kw)
        with pytest.raises(ValueError, match="C B must be nonzero"):
            fn(A, B, [1, 0], 15.0, 0.1, t_f=3.0, **kw)


# --------------------------------------------------- the sampled law on the nominal plant
def _nominal_run(design, dt):
    plant = nominal_lateral_model(LaneChangeVehicle())
    law = min_energy_sliding_mode(design, input_name="delta")
    return simulate(plant, law, [0.0, 0.0], duration=3.0, control_dt=dt, method="exact")


def test_sampled_law_meets_terminal_constraint_to_its_first_order_error():
    # x(3) - x_f = dt e1 + O(dt^2), e1 from the half-period hold and the Euler phi;
    # the neglected terms are of relative order (M/eps) dt.
    design = _lane_change_design()
    e1 = sampled_data_terminal_error(design)
    g = design.M / design.epsilon
    for dt in (2e-3, 1e-3):
        r = _nominal_run(design, dt)
        error = r.x[-1] - design.x_f
        assert np.all(np.abs(error - dt * e1) <= g * dt * np.abs(dt * e1))
        assert np.max(np.abs(r.signal("s"))) < design.epsilon  # stays in the boundary layer


def test_nominal_closed_loop_follows_the_optimal_trajectory_to_first_order():
    # Along the run, x(t_k) - x*(t_k) = dt e1(t_k) + O(dt^2): the first-order error at
    # every time, not only at t_f; neglected terms of relative order (M/eps) dt.
    design = _lane_change_design()
    dt = 2e-3
    r = _nominal_run(design, dt)
    g = design.M / design.epsilon
    times = r.t[::150]
    e1 = np.array([sampled_data_terminal_error(design, t) for t in times])
    x_star = np.array([design.state(t) for t in times])
    deviation = r.x[::150] - x_star
    assert np.max(np.abs(deviation - dt * e1)) <= g * dt * dt * np.max(np.abs(e1))
