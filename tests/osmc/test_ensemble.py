"""Lockstep ensembles: every case's rollout equals its own ``simulate`` run, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osmc.compiled import function
from osmc.controllers.nonlinear_surface import SdreSurfaceRate
from osmc.controllers.sliding_mode import SlidingModeControl
from osmc.controllers.state_feedback import LinearStateFeedback
from osmc.design.clf import sontag_formula
from osmc.disturbances import BandLimitedNoise, FunctionDisturbance
from osmc.ensemble import simulate_ensemble
from osmc.published import ch2_double_integrator as ch2
from osmc.published import ch3_inverted_pendulum as ch3
from osmc.rollout import RolloutError, Status
from osmc.simulate import simulate
from osmc.systems.double_integrator import DoubleIntegrator
from osmc.systems.inverted_pendulum import sin_ratio
from osmc.vectorised import (
    NotVectorisable,
    array_functions,
    array_sat,
    array_sign,
    unit_sat,
    unit_sign,
    vectorised,
)

pytestmark = pytest.mark.numerics

FIELDS = ("t", "x", "u", "d", "diagnostics")


def _same(a, b) -> None:
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.status == b.status and a.message == b.message
    assert dict(a.metadata) == dict(b.metadata)


@pytest.mark.parametrize("float_fn", list(array_functions()), ids=lambda f: f.__name__)
def test_every_array_function_equals_its_float_function_bit_for_bit(float_fn):
    # The premise of bit-identical ensembles, checked on the machine that runs the suite:
    # each array form gives exactly the float function's value (osmc.libm: libm's own).
    # Arguments over [-10, 10] (where the laws' angles live) and log-uniform magnitudes
    # from 1e-300 to 1e300 of both signs (argument reduction, overflow, underflow).
    rng = np.random.default_rng(0)
    wide = np.sign(rng.uniform(-1.0, 1.0, 20_000)) * 10.0 ** rng.uniform(-300.0, 300.0, 20_000)
    x = np.concatenate([rng.uniform(-10.0, 10.0, 50_000), wide])
    y = np.concatenate([rng.uniform(-10.0, 10.0, 50_000), wide[::-1]])
    if float_fn is math.sqrt:
        x = np.abs(x)
    array_fn = array_functions()[float_fn]
    with np.errstate(over="ignore"):  # exp of a large argument is inf in both forms
        if float_fn is math.atan2:
            expected = [float_fn(a, b) for a, b in zip(x.tolist(), y.tolist(), strict=True)]
            got = array_fn(x, y)
        else:
            expected = []
            for a in x.tolist():
                try:
                    expected.append(float_fn(a))
                except OverflowError:  # math.exp raises where the C function returns inf
                    expected.append(math.inf)
            got = array_fn(x)
    assert np.array_equal(got, expected)
    assert vectorised(float_fn) is array_fn


def test_array_sat_and_sign_equal_the_float_branches():
    v = np.array([-3.0, -1.0, -0.5, -0.0, 0.0, 0.25, 1.0, 7.0, np.inf, -np.inf, np.nan])
    for array_fn, float_fn in ((array_sat, unit_sat), (array_sign, unit_sign)):
        expected = np.array([float_fn(a) for a in v.tolist()])
        assert np.array_equal(array_fn(v), expected, equal_nan=True)


def test_vectorised_compiled_function_recompiles_its_source_over_arrays():
    f = function("x", "2.5 * sin(x[0]) - x[1] * x[1]", sin=math.sin)
    g = vectorised(f)
    x0, x1 = np.linspace(-2.0, 2.0, 7), np.linspace(1.0, 3.0, 7)
    assert np.array_equal(g((x0, x1)), [f((a, b)) for a, b in zip(x0, x1, strict=True)])
    with pytest.raises(NotVectorisable, match=r"osmc\.compiled\.function"):
        vectorised(lambda x: x)


def _pendulum(approach: str = "hjb"):
    plant = ch3.plant()
    return plant, lambda: ch3.controller(approach, plant)


def test_pendulum_hjb_ensemble_equals_each_solo_run_bit_for_bit():
    plant, make = _pendulum()
    x0s = [ch3.X0, (0.3, -1.0), (-1.2, 2.0), ch3.X0]
    seeds = [0, 1, 2, 3]
    ens = simulate_ensemble(
        plant,
        make(),
        x0s,
        duration=1.0,
        control_dt=ch3.CONTROL_DT,
        disturbances=[ch3.disturbance(s, plant) for s in seeds],
        method="rk4",
        metadata=[{"seed": s} for s in seeds],
    )
    assert len(ens) == 4
    for x0, seed, r in zip(x0s, seeds, ens, strict=True):
        solo = simulate(
            plant,
            make(),
            x0,
            duration=1.0,
            control_dt=ch3.CONTROL_DT,
            disturbance=ch3.disturbance(seed, plant),
            method="rk4",
            metadata={"seed": seed},
        )
        _same(r, solo)
    # different seeds really are different cases
    assert not np.array_equal(ens[0].x, ens[3].x)


_NUMPY_TRANSCENDENTALS = ("sin", "cos", "tan", "exp", "arctan", "arctan2", "tanh", "log")


@pytest.mark.parametrize("approach", ["hjb", "clf", "sdre"])
def test_pendulum_ensembles_do_not_depend_on_numpys_transcendental_functions(approach, monkeypatch):
    # numpy's SIMD kernels differ from libm by CPU. Stand in for another CPU: every numpy
    # transcendental function returns one ulp above its value. The ensembles must not
    # notice (they call libm through osmc.libm), so each case still equals its solo run.
    plant, make = _pendulum(approach)
    x0s, seeds = [ch3.X0, (0.3, -1.0)], [0, 1]
    solos = [
        simulate(
            plant,
            make(),
            x0,
            duration=0.3,
            control_dt=ch3.CONTROL_DT,
            disturbance=ch3.disturbance(seed, plant),
            method="rk4",
        )
        for x0, seed in zip(x0s, seeds, strict=True)
    ]
    # numba reads numpy's ufuncs when it loads a kernel: load them before the stand-in.
    x = np.zeros(2)
    for float_fn, array_fn in array_functions().items():
        array_fn(x, x) if float_fn is math.atan2 else array_fn(x)
    for name in _NUMPY_TRANSCENDENTALS:
        true_fn = getattr(np, name)

        def off_by_one_ulp(*args, _fn=true_fn, **kwargs):
            return np.nextafter(_fn(*args, **kwargs), np.inf)

        monkeypatch.setattr(np, name, off_by_one_ulp)
    assert np.sin(0.5) != math.sin(0.5)  # the stand-in is in place
    ens = simulate_ensemble(
        plant,
        make(),
        x0s,
        duration=0.3,
        control_dt=ch3.CONTROL_DT,
        disturbances=[ch3.disturbance(s, plant) for s in seeds],
        method="rk4",
    )
    for r, solo in zip(ens, solos, strict=True):
        _same(r, solo)


@pytest.mark.parametrize("name", ["optimal", "smc", "osmc"])
def test_double_integrator_ensembles_equal_solo_runs_bit_for_bit(name):
    # the exact (matrix exponential) stepper on arrays, and three laws: u = -K x, the
    # static-surface SMC and the OSMC with its surface rate
    plant = DoubleIntegrator()

    def make():
        return ch2.controllers()[name]

    noise = [ch2.noise(s) for s in (0, 1, 2)]
    x0s = [ch2.X0] * 3
    ens = simulate_ensemble(
        plant, make(), x0s, duration=0.5, control_dt=ch2.CONTROL_DT, disturbances=noise
    )
    for seed, r in enumerate(ens):
        solo = simulate(
            plant,
            make(),
            ch2.X0,
            duration=0.5,
            control_dt=ch2.CONTROL_DT,
            disturbance=ch2.noise(seed),
        )
        _same(r, solo)


def test_a_diverging_case_is_cut_where_simulate_stops_it_and_spares_the_others():
    plant = DoubleIntegrator()
    law = LinearStateFeedback([[-1.0, -1.0]])  # positive feedback: x grows like e^{1.6 t}
    x0s = [(1.0, 0.0), (0.0, 0.0), (-2.0, 0.5)]
    ens = simulate_ensemble(plant, law, x0s, duration=5.0, control_dt=0.01, divergence_bound=20.0)
    for x0, r in zip(x0s, ens, strict=True):
        try:
            solo = simulate(plant, law, x0, duration=5.0, control_dt=0.01, divergence_bound=20.0)
        except RolloutError as err:
            solo = err.rollout
        _same(r, solo)
    assert [r.status for r in ens] == [Status.DIVERGED, Status.COMPLETED, Status.DIVERGED]
    assert ens[0].n_intervals < 500 and ens[1].n_intervals == 500
    assert np.all(ens[1].x == 0.0)


def test_sontag_formula_array_form_takes_the_same_branches_bit_for_bit():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=2000), rng.normal(size=2000)
    a[:100], b[100:200], b[200:300] = -(a[:100] ** 2), 0.0, 1e-300  # every branch, and near 0
    q = rng.uniform(0.0, 5.0, 2000)
    q[300:400] = 0.0  # the negative branch's denominator 0 at a < 0, q b^2 = 0
    expected = [sontag_formula(*v) for v in zip(a.tolist(), b.tolist(), q.tolist(), strict=True)]
    with np.errstate(all="ignore"):
        assert np.array_equal(vectorised(sontag_formula)(a, b, q), expected)


@pytest.mark.parametrize("approach", ["clf", "sdre"])
def test_pendulum_clf_and_sdre_ensembles_equal_solo_runs_bit_for_bit(approach):
    # Sontag's formula, the SDRE's closed-form Riccati solution and sin(x1)/x1 (its series
    # branch at x1 = 0 exactly: the second case starts there) over arrays
    plant, make = _pendulum(approach)
    kw = dict(duration=0.5, control_dt=ch3.CONTROL_DT, method="rk4")
    x0s = [ch3.X0, (0.0, 0.5), (-0.4, 0.0)]
    noise = [ch3.disturbance(s, plant) for s in (0, 1, 2)]
    ens = simulate_ensemble(plant, make(), x0s, disturbances=noise, **kw)
    for x0, seed, r in zip(x0s, (0, 1, 2), ens, strict=True):
        _same(r, simulate(plant, make(), x0, disturbance=ch3.disturbance(seed, plant), **kw))


def test_sin_ratio_array_form_equals_the_float_function():
    x = np.concatenate([np.linspace(-3e-4, 3e-4, 601), np.linspace(-4.0, 4.0, 801), [0.0]])
    assert np.array_equal(vectorised(sin_ratio)(x), [sin_ratio(v) for v in x.tolist()])


def test_what_has_no_array_form_is_refused_by_name():
    plant, make = _pendulum()
    kw = dict(duration=0.1, control_dt=ch3.CONTROL_DT)
    numerical = SlidingModeControl(
        C=[ch3.C1, 1.0],
        CB=1.0,
        drift=plant.drift,
        M=ch3.M,
        epsilon=ch3.EPSILON,
        surface_rate=SdreSurfaceRate(ch3.designs(plant)[2], solver="care"),
    )
    with pytest.raises(NotVectorisable, match="care"):
        simulate_ensemble(plant, numerical, [ch3.X0], **kw)
    with pytest.raises(NotVectorisable, match="scipy"):
        simulate_ensemble(plant, make(), [ch3.X0], method="scipy", **kw)
    feedback = FunctionDisturbance(lambda t, x: (0.1 * x[0],), "state feedback")
    object.__setattr__(feedback, "state_dependent", True)
    with pytest.raises(NotVectorisable, match="state-dependent"):
        simulate_ensemble(plant, make(), [ch3.X0], disturbances=[feedback], **kw)


def test_bad_ensemble_arguments_name_the_parameter():
    plant, make = _pendulum()
    kw = dict(duration=0.1, control_dt=ch3.CONTROL_DT)
    with pytest.raises(ValueError, match=r"x0s must have shape \(N >= 1, 2\).*\(3,\)"):
        simulate_ensemble(plant, make(), [1.0, 2.0, 3.0], **kw)
    with pytest.raises(ValueError, match=r"x0s\[1\] must be finite"):
        simulate_ensemble(plant, make(), [ch3.X0, (np.nan, 0.0)], **kw)
    with pytest.raises(ValueError, match="disturbances must have one entry per case \\(2\\)"):
        simulate_ensemble(plant, make(), [ch3.X0, ch3.X0], disturbances=[None], **kw)
    with pytest.raises(ValueError, match=r"duration=0\.1005"):
        simulate_ensemble(plant, make(), [ch3.X0], duration=0.1005, control_dt=ch3.CONTROL_DT)


def test_noise_schedule_array_equals_the_schedule():
    noise = BandLimitedNoise(sample_time=0.01, std=0.2, bound=0.3, seed=5)
    times = (0.001 * np.arange(2500)).tolist()
    rows = BandLimitedNoise(sample_time=0.01, std=0.2, bound=0.3, seed=5).schedule(times)
    assert np.array_equal(noise.schedule_array(times), np.array(rows))
    assert noise.schedule_array([]).shape == (0, 1)
    # and calls after it still give the same samples
    assert noise(1.234, ()) == rows[1234]
