"""The exact twins (double integrator, pendulum, TORA): MuJoCo equals the reduced model.

Derivative level like Drake's acrobot test (set the state through the adapter, mj_forward,
compare qacc with f(x, u, d)); then whole trajectories, and the RK4 error order.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from osmc.rollout import RolloutError, Status
from sim.adapters.inverted_pendulum import InvertedPendulumAdapter
from sim.adapters.tora import ToraAdapter
from sim.comparison import compare
from sim.models import load_model
from sim.runner import prepare, run
from sim.scenarios import all_scenarios, names


def _twins() -> dict[str, type]:
    """Every model stem that a scenario declares an exact twin, with its adapter."""
    return {sc.model: sc.adapter for sc in all_scenarios() if sc.exact_twin}


TWINS = _twins()


def _scales(stem: str):
    """(state, control, disturbance) sampling scales of a twin, reduced-model units: 1.5
    times the largest magnitude of each signal over its scenarios' short analytic runs
    (at least 1), so that the samples cover the states and inputs the laws visit."""
    xs, us, ds = [], [], []
    for sc in all_scenarios():
        if sc.model == stem and sc.exact_twin:
            r = run(prepare(sc), "analytic", duration=sc.short_duration)
            xs.append(np.max(np.abs(r.x), axis=0))
            us.append(np.max(np.abs(r.u), axis=0))
            ds.append(np.max(np.abs(r.d), axis=0) if r.d.size else np.zeros(r.d.shape[1]))
    return tuple(np.maximum(1.5 * np.max(v, axis=0), 1.0) for v in (xs, us, ds))


@pytest.mark.parametrize("stem", sorted(TWINS))
def test_mujoco_qacc_matches_reduced_model(stem):
    model = load_model(stem)
    adapter = TWINS[stem](model)
    plant = TWINS[stem].reduced_plant(model)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(20071)
    xs, us, ds = _scales(stem)
    worst = 0.0
    for _ in range(100):
        x = rng.uniform(-1, 1, len(xs)) * xs
        u = rng.uniform(-1, 1, len(us)) * us
        d = rng.uniform(-1, 1, len(ds)) * ds
        mujoco.mj_resetData(model, data)
        adapter.set_state(data, x.tolist())
        adapter.apply(data, u.tolist(), d.tolist())
        mujoco.mj_forward(model, data)
        f = plant.f(0.0, x, u, d)
        # The reduced state is (position, velocity) pairs in dof order, so qacc are the
        # rates of the velocity states (every odd entry of f).
        expected = f[1::2]
        worst = max(worst, float(np.max(np.abs(data.qacc - expected) / (1 + np.abs(expected)))))
    assert worst < 1e-9, worst


@pytest.mark.parametrize("stem", sorted(TWINS))
def test_adapter_round_trip(stem):
    model = load_model(stem)
    adapter = TWINS[stem](model)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    scale = _scales(stem)[0]
    for _ in range(20):
        x = (rng.uniform(-1, 1, len(scale)) * scale).tolist()
        adapter.set_state(data, x)
        assert adapter.state(data) == x


def test_parameters_read_from_mjcf_are_the_dissertations():
    pend = InvertedPendulumAdapter.reduced_plant(load_model("inverted_pendulum")).params
    assert pend.a == pytest.approx(10.0, rel=1e-12)  # m g l / J (Table 3.1)
    assert pend.b == pytest.approx(10.0, rel=1e-12)  # beta / J
    assert pend.J == pytest.approx(0.01, rel=1e-12)
    tora = ToraAdapter.reduced_plant(load_model("tora")).params
    assert tora.epsilon == pytest.approx(0.1, rel=1e-12)  # Table 5.1
    assert float(load_model("double_integrator").body("block").mass[0]) == 1.0


EXACT = [n for n in names("exact-twin")]


@pytest.mark.parametrize("name", EXACT)
def test_backends_agree_over_the_rollout(name):
    """Same method (RK4 at the same step, or exact ZOH against RK4 on a polynomial
    trajectory) on both sides: they agree to accumulated rounding. Bound: N steps of
    relative rounding ~1e-16 on states of size <= 10 amplified by the closed loop over
    2 s, well under 1e-9; a sign-law chatter flip would show as an O(M dt) jump instead."""
    p = prepare(name)
    a = run(p, "analytic", duration=2.0)
    m = run(p, "mujoco", duration=2.0)
    c = compare(m, a, thresholds=1e-9)
    for state in a.state_names:
        assert c[state].max_abs < 1e-9, (state, c[state])
    assert math.isnan(c.time_to_divergence)


@pytest.mark.parametrize("name", ["inverted-pendulum/hjb", "tora/corrected"])
def test_rk4_difference_shrinks_at_fourth_order(name):
    """MuJoCo RK4 at 1e-3, 5e-4, 2.5e-4 s against the DOP853 reference (rtol 1e-11) of the
    same held controls: the error must fall by ~2^4 per halving."""
    p = prepare(name)
    case = p.case
    from osmc.simulate import simulate

    noise = None if case.make_disturbance is None else case.make_disturbance(0)
    ref = simulate(
        case.plant,
        case.make_controller(),
        case.x0,
        duration=1.0,
        control_dt=case.control_dt,
        disturbance=noise,
        method="scipy",
        rtol=1e-12,
        atol=1e-13,
    )
    errors = []
    for h in (1e-3, 5e-4, 2.5e-4):
        ph = prepare(name, timestep=h)
        m = run(ph, "mujoco", duration=1.0)
        c = compare(m, ref, thresholds=1.0)
        errors.append(max(c[s].max_abs for s in ref.state_names))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.5), (errors, orders)


def test_same_scenario_twice_is_bit_identical():
    p = prepare("inverted-pendulum/clf")
    a = run(p, "mujoco", duration=1.0)
    b = run(p, "mujoco", duration=1.0)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    assert np.array_equal(a.channels["qpos"], b.channels["qpos"])


def test_a_nan_control_stops_the_mujoco_run_and_keeps_the_record():
    from osmc.controllers.base import Controller
    from sim.backends.mujoco import simulate as mujoco_simulate

    class NanAtHalf(Controller):
        def reset(self, x0, t0=0.0):
            pass

        def __call__(self, t, x):
            return ((float("nan") if t >= 0.5 else 0.0),), ()

    model = load_model("inverted_pendulum")
    plant = InvertedPendulumAdapter.reduced_plant(model)
    with pytest.raises(RolloutError, match=r"from t=0\.5 s") as info:
        mujoco_simulate(
            model,
            InvertedPendulumAdapter(model),
            NanAtHalf(),
            [0.1, 0.0],
            duration=1.0,
            control_dt=0.01,
            plant=plant,
        )
    r = info.value.rollout
    assert r.status is Status.DIVERGED
    assert r.t[-1] == pytest.approx(0.5) and np.all(np.isfinite(r.x))


def test_control_period_must_be_a_whole_multiple_of_the_timestep():
    with pytest.raises(ValueError, match="not a whole multiple of timestep"):
        run(prepare("inverted-pendulum/clf", timestep=0.0003), "mujoco", duration=0.3)


@pytest.mark.parametrize("backend", ["analytic", "mujoco"])
def test_an_interrupt_keeps_whole_periods_and_says_so(backend):
    """Ctrl-C (KeyboardInterrupt) inside the law: the run stops with status 'interrupted'
    and the rollout of every control period completed before it."""
    from osmc.controllers.base import Controller

    class Interrupts(Controller):
        def reset(self, x0, t0=0.0):
            pass

        def __call__(self, t, x):
            if t >= 0.25:
                raise KeyboardInterrupt
            return (0.0,), ()

    p = prepare("inverted-pendulum/hjb")
    from dataclasses import replace

    p = replace(p, case=replace(p.case, make_controller=Interrupts, make_disturbance=None))
    with pytest.raises(RolloutError, match=r"interrupted at t=0\.25") as info:
        run(p, backend, duration=1.0)
    r = info.value.rollout
    assert r.status is Status.INTERRUPTED
    assert r.t[-1] == pytest.approx(0.25) and np.all(np.isfinite(r.x))
