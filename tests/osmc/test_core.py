"""The shared machinery: signals, disturbances, rollouts, the analytic backend, metrics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osmc.controllers.base import Controller
from osmc.controllers.state_feedback import LinearStateFeedback
from osmc.disturbances import BandLimitedNoise, FunctionDisturbance
from osmc.metrics import peak_abs, quadratic_cost, settling_time
from osmc.rollout import Rollout, RolloutError, Status, stack_rows
from osmc.signals import boundary_layer, odd_power, sat, sign
from osmc.simulate import simulate, zoh_matrices
from osmc.systems.base import ContinuousPlant
from osmc.systems.double_integrator import DoubleIntegrator


# ----------------------------------------------------------------------------- signals
def test_sign_sat_boundary_layer_values():
    assert [sign(-2.0), sign(0.0), sign(3.0)] == [-1.0, 0.0, 1.0]
    assert [sat(-5.0), sat(0.25), sat(7.0)] == [-1.0, 0.25, 1.0]
    assert boundary_layer(0.05, 0.1) == pytest.approx(0.5, abs=1e-15)
    assert boundary_layer(-1.0, 0.1) == -1.0


def test_boundary_layer_refuses_nonpositive_epsilon():
    with pytest.raises(ValueError, match="epsilon"):
        boundary_layer(1.0, 0.0)


def test_odd_power_is_the_real_root_of_negatives():
    assert odd_power(-32.0, 3, 5) == pytest.approx(-8.0, rel=1e-14)  # (-32)^(3/5) = -8
    assert odd_power(27.0, 1, 3) == pytest.approx(3.0, rel=1e-14)
    with pytest.raises(ValueError, match="odd"):
        odd_power(1.0, 2, 3)


# ------------------------------------------------------------------------ disturbances
def test_noise_depends_on_seed_and_time_only():
    a = BandLimitedNoise(sample_time=0.01, std=5.0, bound=15.0, seed=3)
    b = BandLimitedNoise(sample_time=0.01, std=5.0, bound=15.0, seed=3)
    times = [0.0, 0.005, 0.01, 12.34, 19.99]
    late_first = [b(t, [0.0]) for t in reversed(times)][::-1]
    assert [a(t, [0.0]) for t in times] == late_first
    assert a(0.0, [0.0]) == a(0.009, [0.0])  # held within a sample
    c = BandLimitedNoise(sample_time=0.01, std=5.0, bound=15.0, seed=4)
    assert a(1.0, [0.0]) != c(1.0, [0.0])


def test_noise_is_clipped_and_has_the_stated_std():
    noise = BandLimitedNoise(sample_time=0.01, std=5.0, bound=7.0, seed=0)
    v = noise.values(200_000)[:, 0]
    assert np.max(np.abs(v)) <= 7.0
    unclipped = BandLimitedNoise(sample_time=0.01, std=5.0, bound=math.inf, seed=0)
    w = unclipped.values(200_000)[:, 0]
    # std of 200k Gaussian samples: standard error 5 / sqrt(2 * 200k) = 0.008 -> 5 sigma.
    assert np.std(w) == pytest.approx(5.0, abs=0.04)
    assert noise.intensity == pytest.approx(25.0 * 0.01)


# -------------------------------------------------------------------------- rollout
def _tiny_rollout(**kw):
    args = dict(
        t=[0.0, 0.1, 0.2],
        x=[[1.0], [2.0], [3.0]],
        u=[[0.0], [1.0]],
        d=[[0.0], [0.0]],
        diagnostics=np.zeros((2, 0)),
        state_names=("x",),
        input_names=("u",),
        disturbance_names=("d",),
        diagnostic_names=(),
    )
    args.update(kw)
    return Rollout(**args)


def test_rollout_validates_shapes_and_time():
    with pytest.raises(ValueError, match="strictly increasing"):
        _tiny_rollout(t=[0.0, 0.2, 0.1])
    with pytest.raises(ValueError, match="u must have shape"):
        _tiny_rollout(u=[[0.0]])


def test_stack_rows_values_and_width_errors():
    rows = [(1.0, -0.0), [2.5, 3], (np.float64(4.0), -5.0)]
    out = stack_rows(rows, 2)
    assert out.shape == (3, 2) and out.dtype == float
    assert [v.hex() for v in out.ravel().tolist()] == [
        v.hex() for v in (1.0, -0.0, 2.5, 3.0, 4.0, -5.0)
    ]
    assert stack_rows([], 3).shape == (0, 3) and stack_rows([(), ()], 0).shape == (2, 0)
    for bad in ([(1.0, 2.0), (3.0,)], [(1.0, 2.0), (3.0, 4.0, 5.0)]):
        with pytest.raises(ValueError, match="rows must all have 2 values"):
            stack_rows(bad, 2)
    with pytest.raises(ValueError, match="could not convert"):
        stack_rows([(1.0, "a")], 2)


def test_rollout_save_load_round_trip(tmp_path):
    r = _tiny_rollout(
        metadata={"seed": 3, "K": np.array([1.0, 2.0])}, channels={"q": [[1], [2], [3]]}
    )
    r.save(tmp_path / "r.npz")
    back = Rollout.load(tmp_path / "r.npz")
    assert np.array_equal(back.x, r.x) and np.array_equal(back.t, r.t)
    assert back.metadata["K"] == [1.0, 2.0] and back.status is Status.COMPLETED
    assert np.array_equal(back.channels["q"], [[1], [2], [3]])
    with pytest.raises(KeyError, match="valid names: x, u, d"):
        r.signal("y")


# --------------------------------------------------------------- analytic backend
def _lqr_gain():
    return [[10.0, 10.954451150103322]]


@pytest.mark.parametrize("method", ["rk4", "scipy"])
def test_integrators_agree_with_exact_zoh(method):
    plant = DoubleIntegrator()
    noise = BandLimitedNoise(sample_time=0.01, std=5.0, bound=15.0, seed=1)
    runs = {
        m: simulate(
            plant,
            LinearStateFeedback(_lqr_gain()),
            [3.0, 0.0],
            duration=2.0,
            control_dt=0.01,
            disturbance=noise,
            method=m,
        )
        for m in ("exact", method)
    }
    # The plant is linear with u and d held, so RK4 at h = 1 ms has local error
    # ~ |A|^5 h^5 / 120 per step and the scipy run has rtol 1e-11: both well below 1e-8.
    assert np.max(np.abs(runs["exact"].x - runs[method].x)) < 1e-8


def test_rk4_error_shrinks_at_fourth_order():
    class Pendulum(ContinuousPlant):
        state_names, input_names, disturbance_names = ("a", "w"), ("u",), ("d",)

        def f(self, t, x, u, d):
            return np.array([x[1], 10 * np.sin(x[0]) - 10 * x[1] + u[0] + d[0]])

    plant, ctrl = Pendulum(), LinearStateFeedback([[30.0, 5.0]])
    ref = simulate(
        plant,
        ctrl,
        [1.0, 0.0],
        duration=1.0,
        control_dt=0.02,
        method="scipy",
        rtol=1e-13,
        atol=1e-14,
    ).x
    errors = [
        np.max(
            np.abs(
                simulate(
                    plant,
                    ctrl,
                    [1.0, 0.0],
                    duration=1.0,
                    control_dt=0.02,
                    method="rk4",
                    integration_dt=h,
                ).x
                - ref
            )
        )
        for h in (0.02, 0.01, 0.005)
    ]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.7), (errors, orders)


def test_zoh_matrices_of_double_integrator_closed_form():
    F, G, Gd = zoh_matrices(*DoubleIntegrator().matrices(), 0.05)
    assert np.allclose(F, [[1.0, 0.05], [0.0, 1.0]], atol=1e-15)
    assert np.allclose(G, [[0.05**2 / 2], [0.05]], atol=1e-15)
    assert np.allclose(Gd, G, atol=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(duration=1.0, control_dt=0.3), "duration=1.0 s is not a whole multiple"),
        (
            dict(duration=1.0, control_dt=0.01, method="rk4", integration_dt=0.003),
            "control_dt=0.01 s is not a whole multiple of integration_dt",
        ),
        (dict(duration=1.0, control_dt=0.01, method="euler"), "method must be one of"),
        (dict(duration=1.0, control_dt=-0.01), "control_dt must be > 0"),
    ],
)
def test_simulate_refuses_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate(DoubleIntegrator(), LinearStateFeedback(_lqr_gain()), [3.0, 0.0], **kwargs)


def test_simulate_refuses_wrong_x0_length_and_noise_period():
    ctrl = LinearStateFeedback(_lqr_gain())
    with pytest.raises(ValueError, match="x0 must be a vector of length 2"):
        simulate(DoubleIntegrator(), ctrl, [3.0], duration=1.0, control_dt=0.01)
    noise = BandLimitedNoise(sample_time=0.015, std=1.0, bound=3.0, seed=0)
    with pytest.raises(ValueError, match=r"disturbance\.sample_time"):
        simulate(
            DoubleIntegrator(), ctrl, [3.0, 0.0], duration=1.0, control_dt=0.01, disturbance=noise
        )


def test_divergence_stops_with_time_state_and_partial_rollout():
    unstable = LinearStateFeedback([[-100.0, -100.0]])  # positive feedback
    with pytest.raises(RolloutError, match=r"diverged at t=") as info:
        simulate(
            DoubleIntegrator(),
            unstable,
            [1.0, 0.0],
            duration=10.0,
            control_dt=0.01,
            divergence_bound=1e6,
        )
    err = info.value
    r = err.rollout
    assert r.status is Status.DIVERGED
    assert r.t[-1] == pytest.approx(err.t) and np.array_equal(r.x[-1], err.x)
    assert np.max(np.abs(err.x)) > 1e6 and np.all(np.abs(r.x[:-1]) <= 1e6)
    assert 0.0 < err.t < 10.0


def test_a_raising_controller_keeps_what_was_recorded():
    class Breaks(Controller):
        def reset(self, x0, t0=0.0):
            pass

        def __call__(self, t, x):
            if t >= 0.5:
                raise ArithmeticError("boom")
            return (0.0,), ()

    with pytest.raises(RolloutError, match=r"raised at t=0\.5") as info:
        simulate(DoubleIntegrator(), Breaks(), [1.0, 1.0], duration=1.0, control_dt=0.1)
    r = info.value.rollout
    assert r.status is Status.FAILED and r.n_intervals == 5
    assert r.x[-1].tolist() == pytest.approx([1.5, 1.0])  # x1 = 1 + t with u = 0


def test_state_dependent_disturbance_is_sampled_at_the_hold_start():
    d = FunctionDisturbance(fn=lambda t, x: (-x[1],), name="viscous")
    r = simulate(
        DoubleIntegrator(),
        LinearStateFeedback([[0.0, 0.0]]),
        [0.0, 1.0],
        duration=0.3,
        control_dt=0.1,
        disturbance=d,
    )
    assert np.allclose(r.d[:, 0], -r.x[:-1, 1])


# ------------------------------------------------------------------------- metrics
def test_quadratic_cost_closed_form():
    # x' = -x, x(0) = 1 under u = -x on x' = u: ∫ (q x^2 + r u^2) dt = (q + r) / 2 over [0, inf).
    class Integrator(ContinuousPlant):
        state_names, input_names, disturbance_names = ("x",), ("u",), ("d",)

        def f(self, t, x, u, d):
            return [u[0] + d[0]]

    r = simulate(Integrator(), LinearStateFeedback([[1.0]]), [1.0], duration=20.0, control_dt=1e-3)
    # Sampled hold at h = 1 ms: the trajectory is (1 - h)^k, cost error O(h) ~ 1e-3.
    assert quadratic_cost(r, [[3.0]], [[1.0]]) == pytest.approx(2.0, rel=2e-3)
    assert quadratic_cost(r, [[3.0]]) == pytest.approx(1.5, rel=2e-3)


def test_settling_time_and_peak():
    t = np.linspace(0.0, 10.0, 1001)
    y = np.exp(-t)
    assert settling_time(t, y, band=0.05) == pytest.approx(-math.log(0.05), abs=0.011)
    assert math.isnan(settling_time(t, 1.0 + 0 * t, band=0.5))
    r = _tiny_rollout()
    assert peak_abs(r, "x") == (3.0, 0.2)


# ------------------------------------------------------------------- sliding mode law
def test_conventional_smc_is_eq_2_55():
    from osmc.controllers.sliding_mode import LinearForm, SlidingModeControl

    # Eq. 2.55: u = -2 x2 - 15 sigma_eps(2 x1 + x2), eps = 0.1: C = [2, 1], C A x = 2 x2.
    law = SlidingModeControl(
        C=[2.0, 1.0], CB=1.0, drift=LinearForm([0.0, 2.0]), M=15.0, epsilon=0.1
    )
    law.reset([3.0, 0.0])
    for x in ([3.0, 0.0], [0.01, 0.02], [-0.3, 0.5]):
        s = 2 * x[0] + x[1]
        (u,), _ = law(0.0, x)
        assert u == pytest.approx(-2 * x[1] - 15 * max(-1.0, min(1.0, s / 0.1)), abs=1e-14)


def test_dynamic_surface_stays_in_boundary_layer_under_bounded_noise():
    # Theorem 2.1: s(0) = 0 and M > rho |CB| keep |s| < eps for all t; sampled at 1 ms the
    # hold adds at most |CB| rho h + |C A| |dx| h ~ 0.02 to the invariant layer eps = 0.1.
    from osmc.controllers.sliding_mode import LinearForm, LinearSurfaceRate, SlidingModeControl

    law = SlidingModeControl(
        C=[0.0, 1.0],
        CB=1.0,
        drift=LinearForm([0.0, 0.0]),
        M=18.6,
        epsilon=0.1,
        surface_rate=LinearSurfaceRate([-10, 175, -186]),
    )
    noise = BandLimitedNoise(sample_time=0.01, std=5.0, bound=15.0, seed=2)
    r = simulate(
        DoubleIntegrator(), law, [3.0, 0.0], duration=5.0, control_dt=1e-3, disturbance=noise
    )
    s = r.signal("s")
    assert s[0] == 0.0  # exact: phi(0) is minus the same C x(0) that s adds to it
    assert np.max(np.abs(s)) < 0.1


def test_real_power_even_and_negative_exponents():
    from osmc.signals import real_power

    assert real_power(-32.0, 3, 5) == pytest.approx(-8.0, rel=1e-14)
    assert real_power(-32.0, 2, 5) == pytest.approx(4.0, rel=1e-14)  # even numerator: positive
    assert real_power(-32.0, -1, 5) == pytest.approx(-0.5, rel=1e-14)
    assert real_power(0.0, -2, 5) == 0.0
    assert real_power(1e-12, -1, 1, floor=1e-3) == pytest.approx(1e3, rel=1e-12)


def test_quadratic_cost_window_and_refusals():
    r = _tiny_rollout()  # x = 1, 2, 3 at t = 0, 0.1, 0.2; u = 0, 1
    # Trapezoid of x^2 over [0.1, 0.2]: 0.05 * (4 + 9); u^2 = 1 over the same interval.
    assert quadratic_cost(r, [[1.0]], [[1.0]], t_start=0.1) == pytest.approx(0.05 * 13 + 0.1)
    assert quadratic_cost(r, [[1.0]], t_end=0.1) == pytest.approx(0.05 * 5)
    with pytest.raises(ValueError, match="not a sample time"):
        quadratic_cost(r, [[1.0]], t_start=0.05)
    with pytest.raises(ValueError, match="leaves no interval"):
        quadratic_cost(r, [[1.0]], t_start=0.2)


def test_pairwise_sum_is_numpys_sum_bit_for_bit():
    # osmc.metrics sums a cost's terms as numpy's np.sum does (its pairwise summation)
    # and promises those bits: every length up to two blocks of 128 and a few long ones,
    # terms of magnitudes 1e-8 to 1e8 (where another order rounds differently).
    from osmc.metrics import pairwise_sum

    rng = np.random.default_rng(11)
    for n in [*range(300), 1023, 1024, 4097, 10_001, 100_003]:
        a = rng.normal(size=n) * 10.0 ** rng.integers(-8, 9, size=n)
        assert pairwise_sum(a, 0, n) == np.sum(a), n
        if n > 3:  # from an offset: a window of a rollout
            assert pairwise_sum(a, 3, n - 3) == np.sum(a[3:]), n
    b = rng.normal(size=1000) * 10.0 ** rng.integers(-8, 9, size=1000)
    assert pairwise_sum(b, 0, 1000) != math.fsum(b)  # the order matters here


def test_lqr_stabilizable_pair_needs_require_stabilizable():
    from osmc.design.lqr import lqr, riccati_residual

    # x1' = -x1 (uncontrollable but stable), x2' = u: stabilizable, not controllable.
    A, B = np.diag([-1.0, 0.0]), np.array([[0.0], [1.0]])
    with pytest.raises(ValueError, match="not controllable"):
        lqr(A, B, np.eye(2), [[1.0]])
    d = lqr(A, B, np.eye(2), [[1.0]], require="stabilizable")
    assert np.max(np.abs(riccati_residual(A, B, np.eye(2), [[1.0]], d.P))) < 1e-10
    assert d.K[0] == pytest.approx([0.0, 1.0], abs=1e-10)  # scalar integrator: K = sqrt(q/r)
    with pytest.raises(ValueError, match="not stabilizable"):
        lqr(np.diag([1.0, 0.0]), B, np.eye(2), [[1.0]], require="stabilizable")
