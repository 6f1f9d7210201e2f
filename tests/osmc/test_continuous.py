"""osmc.continuous: the laws evaluated without a hold, against closed forms and a DOP853
reference, and the helpers of the control-period sensitivity rows."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from osmc.continuous import (
    ContinuousClosedLoop,
    convergence_order,
    simulate_continuous,
    trajectory_difference,
)
from osmc.controllers.discrete_sliding_mode import ReachingLawDiscreteSMC
from osmc.controllers.sliding_mode import LinearForm, SlidingModeControl
from osmc.controllers.state_feedback import LinearStateFeedback
from osmc.published import ch2_double_integrator as di
from osmc.published import ch3_inverted_pendulum as ch3
from osmc.simulate import simulate
from osmc.systems.double_integrator import DoubleIntegrator

PLANT = DoubleIntegrator()
A, B, _ = PLANT.matrices()


def test_state_feedback_is_the_closed_loop_exponential():
    K = np.array([[10.0, math.sqrt(120.0)]])
    r = simulate_continuous(
        PLANT,
        LinearStateFeedback(K),
        (3.0, 0.0),
        duration=2.0,
        record_dt=1e-3,
        integration_dt=1e-3,
    )
    exact = np.array([scipy.linalg.expm((A - B @ K) * t) @ [3.0, 0.0] for t in r.t])
    assert np.max(np.abs(r.x[:, :2] - exact)) < 1e-9
    assert np.all(r.x[:, 2] == 0.0)  # no surface: phi stays 0
    np.testing.assert_allclose(r.signal("u"), -(r.x[:-1, :2] @ K[0]), rtol=0, atol=1e-12)


def test_sliding_law_matches_a_dop853_solution_of_the_augmented_system():
    # The conventional SMC of eq. 2.55 from x(0) = (3, 0): reaching phase (sign region),
    # entry into the boundary layer (the kink of sat), then the layer.
    law = di.controllers()["smc"]
    r = simulate_continuous(PLANT, law, di.X0, duration=2.0, record_dt=1e-3, integration_dt=5e-4)
    C, M, eps = np.array(di.SMC_C), di.SMC_M, di.EPSILON

    def f(t, x):
        s = C @ x
        u = -(C @ A @ x + M * np.clip(s / eps, -1.0, 1.0))
        return A @ x + B[:, 0] * u

    ref = scipy.integrate.solve_ivp(
        f, (0.0, 2.0), list(di.X0), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=r.t
    )
    assert np.max(np.abs(r.x[:, :2] - ref.y.T)) < 2e-5  # RK4 across the kink of sat
    # The recorded u is the law at the recorded state (not a held value).
    x = r.x[:-1, :2]
    u = -(x @ (C @ A) + M * np.clip(x @ C / eps, -1.0, 1.0))
    np.testing.assert_allclose(r.signal("u"), u, rtol=0, atol=1e-12)


def test_moving_surface_starts_on_it_and_phi_is_integrated():
    # OSMC of Table 2.1: phi(0) = -C x(0) (s(0) = 0), phi' = k . [x, phi] integrated with x.
    law = di.controllers()["osmc"]
    r = simulate_continuous(PLANT, law, di.X0, duration=1.0, record_dt=1e-3, integration_dt=5e-4)
    C = np.asarray(law.C)
    assert r.x[0, 2] == pytest.approx(-C @ np.asarray(di.X0))
    assert r.signal("s")[0] == pytest.approx(0.0, abs=1e-15)
    # Without noise, inside the layer s' = -(M/eps) s: s stays 0, so phi = -C x throughout
    # (phi integrated with the state, not advanced per period).
    s_rec = r.signal("s")
    assert np.max(np.abs(s_rec)) < 1e-9
    np.testing.assert_allclose(r.x[:, 2], -(r.x[:, :2] @ C), rtol=0, atol=1e-9)
    assert np.ptp(r.x[:, 2]) > 1.0  # phi does move (from -C x(0) = 0 by >1)


def test_continuous_reference_error_is_far_below_the_hold_difference():
    h = di.CONTINUOUS_DT

    # Against half the step: the noisy Ch. 2 SMC run (the stiffest law: M/eps = 150) and
    # the Ch. 3 CLF run (the largest 1 ms difference of Chapter 3).
    def pair(run):
        coarse, fine = run(h), run(h / 2)
        return float(np.max(np.abs(coarse.x - fine.x)))

    smc = pair(
        lambda dt: simulate_continuous(
            PLANT,
            di.controllers()["smc"],
            di.X0,
            duration=di.DURATION,
            record_dt=1e-3,
            integration_dt=dt,
            disturbance=di.noise(0),
        )
    )
    clf = pair(
        lambda dt: simulate_continuous(
            ch3.plant(),
            ch3.controller("clf"),
            ch3.X0,
            duration=3.0,
            record_dt=1e-3,
            integration_dt=dt,
            disturbance=ch3.disturbance(),
        )
    )
    assert smc < 3e-5 and clf < 3e-5
    assert ch3.CONTINUOUS_DT == h
    # ... while even the finest hold of the convergence fits differs fifty times more.
    assert min(di.hold_convergence()[5e-4], ch3.hold_convergence()[5e-4]) > 50 * max(smc, clf)


def test_trajectory_difference_compares_shared_samples_and_refuses_other_grids():
    law = LinearStateFeedback([[10.0, math.sqrt(120.0)]])
    cont = simulate_continuous(
        PLANT, law, (3.0, 0.0), duration=1.0, record_dt=1e-3, integration_dt=1e-3
    )
    coarse = simulate(PLANT, law, (3.0, 0.0), duration=1.0, control_dt=2e-3)
    fine = simulate(PLANT, law, (3.0, 0.0), duration=1.0, control_dt=5e-4)
    d2, j2, t2 = trajectory_difference(coarse, cont)
    manual = np.max(np.abs(coarse.x - cont.x[::2, :2]))
    assert d2 == manual and j2 in (0, 1) and 0.0 <= t2 <= 1.0
    d05 = trajectory_difference(fine, cont)[0]
    assert d05 == np.max(np.abs(fine.x[::2] - cont.x[:, :2]))
    assert d05 < d2
    odd = simulate(PLANT, law, (3.0, 0.0), duration=0.9, control_dt=1.5e-3)
    with pytest.raises(ValueError, match="whole multiples"):
        trajectory_difference(odd, cont)


def test_convergence_order_is_the_log_log_slope():
    assert convergence_order({1e-3: 2e-3, 2e-3: 4e-3, 4e-3: 8e-3}) == pytest.approx(1.0)
    assert convergence_order({1e-3: 1e-6, 1e-2: 1e-4}) == pytest.approx(2.0)


def test_other_laws_are_refused():
    law = ReachingLawDiscreteSMC(
        F=np.eye(2), G=[0.0, 1.0], C=[1.0, 1.0], r=0.5, epsilon=1.0, T=0.01
    )
    with pytest.raises(TypeError, match="SlidingModeControl and LinearStateFeedback"):
        ContinuousClosedLoop(PLANT, law)
    sign_law = SlidingModeControl(
        C=(2.0, 1.0), CB=1.0, drift=LinearForm((0.0, 2.0)), M=15.0, epsilon=0.0
    )
    loop = ContinuousClosedLoop(PLANT, sign_law)  # the sign law is supported (epsilon = 0)
    assert loop.state_names == ("x1", "x2", "phi") and loop.input_names == ()
    assert loop.law_at(0.0, [1.0, 0.0, 0.0])[0] == pytest.approx(-15.0)
