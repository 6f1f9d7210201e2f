"""The compiled loops against the interpreted ones, and MuJoCo's errors inside a run.

A law, plant or adapter with a kernel runs in the backends' compiled loops; the same
objects with their kernels hidden run in the interpreted loops (a law written in Python
takes that path). Both must give the same rollout bit for bit: the same floats go through
the same operations in the same order. And a MuJoCo error (``mju_error``, which outside
the bindings would end the process) must end a run as ``failed``, keeping what was
recorded."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from osmc.controllers.state_feedback import LinearStateFeedback
from osmc.rollout import RolloutError, Status
from osmc.systems.double_integrator import DoubleIntegrator
from sim.adapters.one_joint import OneJointAdapter
from sim.backends import mujoco as twin
from sim.doctor import _Interpreted
from sim.runner import prepare, run
from sim.scenarios import names


class _InterpretedAdapter:
    """An adapter with its kernels hidden (the interpreted loop's adapter)."""

    def __init__(self, adapter) -> None:
        self._adapter = adapter

    def __getattr__(self, name):
        return getattr(self._adapter, name)

    def compiled(self):
        return None


def _scenarios_with_kernels() -> list[str]:
    out = []
    for name in names():
        p = prepare(name)
        adapter = p.scenario.adapter(p.model, nominal=p.nominal)
        if p.case.make_controller().compiled() is not None and adapter.compiled() is not None:
            out.append(name)
    return out


COMPILED = _scenarios_with_kernels()
BY_ADDRESS = [name for name in COMPILED if twin.steps_safely(prepare(name).model)]


def test_the_compiled_path_covers_the_scenarios_it_should():
    # Every scenario's law, plant and adapter are kernels; every model but the car's
    # (contacts: the bindings step it) is stepped by address.
    assert COMPILED == list(names())
    assert [name for name in COMPILED if name not in BY_ADDRESS] == [
        "dubins-car/published",
        "dubins-car/single-interval",
    ]


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_and_interpreted_mujoco_runs_are_the_same_bits(name):
    p = prepare(name)
    adapter = p.scenario.adapter(p.model, nominal=p.nominal)
    runs = []
    for law, adapt in (
        (p.case.make_controller(), adapter),
        (_Interpreted(p.case.make_controller()), _InterpretedAdapter(adapter)),
    ):
        dist = None if p.case.make_disturbance is None else p.case.make_disturbance(0)
        runs.append(
            twin.simulate(
                p.model,
                adapt,
                law,
                p.case.x0,
                duration=0.3,
                control_dt=p.case.control_dt,
                disturbance=dist,
                plant=p.case.plant,
            )
        )
    compiled, interpreted = runs
    for key in ("t", "x", "u", "d", "diagnostics"):
        assert np.array_equal(getattr(compiled, key), getattr(interpreted, key)), key
    for key, value in compiled.channels.items():
        assert np.array_equal(value, interpreted.channels[key]), key


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_and_interpreted_analytic_runs_are_the_same_bits(name):
    from osmc.simulate import simulate

    p = prepare(name)
    case = p.case
    runs = [
        simulate(
            case.plant,
            law,
            case.x0,
            duration=0.3,
            control_dt=case.control_dt,
            disturbance=None if case.make_disturbance is None else case.make_disturbance(0),
            method=case.analytic_method,
        )
        for law in (case.make_controller(), _Interpreted(case.make_controller()))
    ]
    for key in ("t", "x", "u", "d", "diagnostics"):
        assert np.array_equal(getattr(runs[0], key), getattr(runs[1], key)), key


# A box that falls onto a plane: its first contact needs more memory than the model's
# 6 KB arena holds (measured: mj_stackAlloc "stack overflow at mj_island" at step 285).
_DROP = """
<mujoco>
  <size memory="{memory}"/>
  <option timestep="0.001" integrator="RK4"/>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body pos="0 0 0.5">
      <joint name="z" type="slide" axis="0 0 1"/>
      <geom type="box" size="0.1 0.1 0.1" mass="1"/>
    </body>
  </worldbody>
  <actuator><motor name="f" joint="z"/></actuator>
</mujoco>"""


class _Slide(OneJointAdapter):
    joint, actuator = "z", "f"

    @classmethod
    def inertia(cls, model):
        return 1.0


def _drop(memory: str, *, integrator: str = "RK4", interpreted: bool = False, **options):
    xml = _DROP.format(memory=memory).replace('integrator="RK4"', f'integrator="{integrator}"')
    model = mujoco.MjModel.from_xml_string(xml)
    law = LinearStateFeedback([[0.0, 0.0]])  # compiled, and no force: the box falls
    adapter = _Slide(model)
    if interpreted:
        law, adapter = _Interpreted(law), _InterpretedAdapter(adapter)
    return model, twin.chunks(
        model,
        adapter,
        law,
        (0.0, 0.0),
        duration=options.pop("duration", 1.0),
        control_dt=options.pop("control_dt", 0.01),
        plant=DoubleIntegrator(),
        **options,
    )


def _loop_of(monkeypatch) -> list[str]:
    """How the MuJoCo backend's runs are stepped, appended as they start: "by address",
    "by the bindings" (both compiled) or "interpreted"."""
    taken = []
    compiled, interpreted = twin._compiled_chunks, twin._interpreted_chunks

    def spy_compiled(*a, by_address, **k):
        taken.append("by address" if by_address else "by the bindings")
        return compiled(*a, by_address=by_address, **k)

    def spy_interpreted(*a, **k):
        taken.append("interpreted")
        return interpreted(*a, **k)

    monkeypatch.setattr(twin, "_compiled_chunks", spy_compiled)
    monkeypatch.setattr(twin, "_interpreted_chunks", spy_interpreted)
    return taken


def _pieces_or_error(pieces):
    kept = []
    try:
        for piece in pieces:
            kept.append(piece)
    except RolloutError as err:
        return kept, err
    return kept, None


@pytest.mark.parametrize(
    ("integrator", "control_dt", "loop"),
    [
        ("RK4", 0.01, "interpreted"),  # 10 RK4 steps a period: no callback
        ("implicitfast", 0.01, "by the bindings"),  # 10 steps: the callback records 9
        ("RK4", 0.001, "by the bindings"),  # one step a period: no callback needed
    ],
)
def test_a_mujoco_error_ends_each_loop_the_way_it_ends_the_interpreted_one(
    monkeypatch, integrator, control_dt, loop
):
    # The contact arena overflow (mju_error) inside mj_step, in the loop the model takes
    # and in the interpreted loop: the same failed piece, message and time, bit for bit.
    taken = _loop_of(monkeypatch)
    runs = []
    for interpreted in (False, True):
        _, pieces = _drop(
            "6K", integrator=integrator, interpreted=interpreted, control_dt=control_dt,
            chunk_periods=round(0.1 / control_dt),
        )  # fmt: skip
        runs.append(_pieces_or_error(pieces))
    assert taken == [loop, "interpreted"]
    (kept, err), (kept_i, err_i) = runs
    assert err is not None and err.rollout.status is Status.FAILED
    assert "mj_stackAlloc" in str(err) and str(err) == str(err_i) and err.t == err_i.t
    assert len(kept) == len(kept_i) >= 1
    for a, b in zip([*kept, err.rollout], [*kept_i, err_i.rollout], strict=True):
        for key in ("t", "x", "u", "diagnostics"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
        for key, value in a.channels.items():
            np.testing.assert_array_equal(value, b.channels[key])


def test_runs_of_the_callback_loop_in_threads_are_their_serial_runs(monkeypatch):
    # mjcb_control is one global: each run's callback finds its own MjData in the table.
    from concurrent.futures import ThreadPoolExecutor

    taken = _loop_of(monkeypatch)
    p = prepare("dubins-car/published")

    def one(_):
        return run(p, "mujoco", duration=0.3)

    serial = [one(i) for i in range(2)]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(one, range(4)))
    assert set(taken) == {"by the bindings"} and mujoco.get_mjcb_control() is None
    for r in threaded:
        for key in ("t", "x", "u", "diagnostics"):
            np.testing.assert_array_equal(getattr(r, key), getattr(serial[0], key))
        for key, value in r.channels.items():
            np.testing.assert_array_equal(value, serial[0].channels[key])


def test_a_callback_replaced_mid_run_fails_the_run_and_keeps_the_periods_before(monkeypatch):
    # Someone else's mjcb_control set while the car runs: the periods after it would go
    # unrecorded, so the run stops at the first of them, as failed.
    p = prepare("dubins-car/published")

    def progress(fraction):
        if fraction > 0.0:
            mujoco.set_mjcb_control(None)

    with pytest.raises(RolloutError) as err:
        twin.simulate(
            p.model, p.adapter, p.case.make_controller(), p.case.x0, duration=1.5,
            control_dt=p.case.control_dt, plant=p.case.plant, progress=progress,
        )  # fmt: skip
    assert err.value.rollout.status is Status.FAILED
    assert "control callback did not run" in str(err.value)
    # progress at period 1000 (t = 1 s): the callback is gone for period 1000's steps.
    assert err.value.t == pytest.approx(1.0) and err.value.rollout.t[-1] == pytest.approx(1.0)


def test_a_python_callback_keeps_a_run_that_needs_one_out_of_the_callback_loop(monkeypatch):
    p = prepare("dubins-car/published")
    taken = _loop_of(monkeypatch)
    calls = []
    mujoco.set_mjcb_control(lambda m, d: calls.append(d.time))
    try:
        r = run(p, "mujoco", duration=0.01)
    finally:
        mujoco.set_mjcb_control(None)
    # 20 physics steps and the forward pass that sets the initial state up
    assert taken == ["interpreted"] and r.ok and len(calls) == 21


def test_a_mujoco_error_mid_run_fails_the_run_and_keeps_every_piece_before_it():
    model, pieces = _drop("6K", chunk_periods=10)
    assert not twin.steps_safely(model)  # contacts: the bindings step it
    kept = []
    with pytest.raises(RolloutError) as err:
        for piece in pieces:
            kept.append(piece)
    assert err.value.rollout.status is Status.FAILED
    assert "mj_stackAlloc" in str(err.value) and "t=0.28 s" in str(err.value)
    # 28 whole pieces of 0.1 s before the failing period (step 285), then the failing
    # piece's whole periods (0.28 s to 0.28 s: none).
    assert len(kept) == 2 and kept[-1].t[-1] == pytest.approx(0.2)
    assert err.value.rollout.t[-1] == pytest.approx(0.28)
    assert err.value.t == pytest.approx(0.28)


@pytest.mark.parametrize("name", BY_ADDRESS)
def test_a_steps_memory_does_not_depend_on_the_state_without_constraints(name):
    # The premise of stepping outside the bindings: with nefc = 0 at every state, one
    # step's stack and arena use is the same from any state, so the probe step through the
    # bindings (which would have raised) proves every later one fits.
    p = prepare(name)
    model = p.model
    assert twin.steps_safely(model)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    first = (data.maxuse_stack, data.maxuse_arena)
    rng = np.random.default_rng(3)
    for _ in range(50):
        data.qpos[:] = rng.normal(size=model.nq)
        data.qvel[:] = 10.0 * rng.normal(size=model.nv)
        data.ctrl[:] = 100.0 * rng.normal(size=model.nu)
        mujoco.mj_step(model, data)
        assert data.nefc == 0 and (data.maxuse_stack, data.maxuse_arena) == first


def test_a_model_without_constraints_is_stepped_compiled():
    xml = _DROP.replace('<geom type="plane" size="1 1 0.1"/>', "")
    model = mujoco.MjModel.from_xml_string(xml.format(memory="1M"))
    assert twin.steps_safely(model)
    r = twin.simulate(
        model,
        _Slide(model),
        LinearStateFeedback([[0.0, 0.0]]),
        (0.0, 0.0),
        duration=0.5,
        control_dt=0.01,
        plant=DoubleIntegrator(),
    )
    # Free fall from rest: z = -g t^2 / 2 to RK4's rounding (exact for a polynomial of
    # degree 2), v = -g t.
    g = -model.opt.gravity[2]
    np.testing.assert_allclose(r.x[:, 0], -0.5 * g * r.t**2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.x[:, 1], -g * r.t, rtol=0, atol=1e-12)


def test_a_python_callback_keeps_runs_out_of_the_compiled_loop():
    xml = _DROP.replace('<geom type="plane" size="1 1 0.1"/>', "")
    model = mujoco.MjModel.from_xml_string(xml.format(memory="1M"))
    calls = []
    mujoco.set_mjcb_control(lambda m, d: calls.append(d.time))
    try:
        assert not twin.steps_safely(model)
        twin.simulate(
            model,
            _Slide(model),
            LinearStateFeedback([[0.0, 0.0]]),
            (0.0, 0.0),
            duration=0.05,
            control_dt=0.01,
            plant=DoubleIntegrator(),
        )
    finally:
        mujoco.set_mjcb_control(None)
    assert len(calls) >= 50  # the callback ran, from the interpreted loop's mj_step


def test_run_uses_the_compiled_loop_for_a_compiled_scenario(monkeypatch):
    taken = _loop_of(monkeypatch)
    run(prepare("inverted-pendulum/hjb"), "mujoco", duration=0.1)
    run(prepare("dubins-car/published"), "mujoco", duration=0.01)
    assert taken == ["by address", "by the bindings"]


def _both_loops(p, law_factory, duration, x0=None):
    """The run of ``law_factory()`` on p's twin by the compiled loop and by the interpreted
    one: (rollout or RolloutError) each."""
    out = []
    for wrap in (lambda c: c, _Interpreted):
        adapter = p.adapter if wrap is not _Interpreted else _InterpretedAdapter(p.adapter)
        try:
            out.append(
                twin.simulate(
                    p.model,
                    adapter,
                    wrap(law_factory()),
                    p.case.x0 if x0 is None else x0,
                    duration=duration,
                    control_dt=p.case.control_dt,
                    plant=p.case.plant,
                )
            )
        except RolloutError as err:
            out.append(err)
    return out


@pytest.mark.parametrize(
    ("name", "x0", "duration", "status"),
    [
        # a hinge rate past MuJoCo's 1e10 limit: its bad-qvel warning in the first period
        ("inverted-pendulum/hjb", (0.5, 0.0), 0.2, "completed"),
        ("inverted-pendulum/hjb", (0.5, 2e10), 0.2, "diverged"),
        # the rotors that only push lose the vehicle at about 6.5 s (|psi| -> pi/2)
        ("quadrotor/nonnegative-thrust", None, 7.0, "left-domain"),
    ],
)
def test_both_loops_stop_a_run_at_the_same_period_with_the_same_message(name, x0, duration, status):
    p = prepare(name)
    compiled, interpreted = _both_loops(p, p.case.make_controller, duration, x0)
    if status == "completed":
        assert compiled.ok and interpreted.ok
        np.testing.assert_array_equal(compiled.x, interpreted.x)
        return
    assert isinstance(compiled, RolloutError) and isinstance(interpreted, RolloutError)
    assert compiled.rollout.status.value == status == interpreted.rollout.status.value
    assert str(compiled) == str(interpreted) and compiled.t == interpreted.t
    np.testing.assert_array_equal(compiled.x, interpreted.x)
    for key in ("t", "x", "u", "diagnostics"):
        np.testing.assert_array_equal(
            getattr(compiled.rollout, key), getattr(interpreted.rollout, key)
        )


@pytest.mark.parametrize("name", ["double-integrator/smc", "dubins-car/published"])
def test_a_pooled_mjdata_keeps_none_of_the_last_runs_rows(name):
    # The context vector stays with its MjData in the pool, the rows with the rollout
    # only: once the rollout is dropped, its recorded arrays are freed (weak references
    # to them die), whichever way the loop stepped.
    import gc
    import weakref

    p = prepare(name)
    r = run(p, "mujoco", duration=0.05)
    arrays = (r.t, r.x, r.channels["qpos"], r.channels["ctrl_applied"])
    refs = [weakref.ref(a.base if a.base is not None else a) for a in arrays]
    del arrays
    del r
    gc.collect()
    assert all(ref() is None for ref in refs)
