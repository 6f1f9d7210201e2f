"""The sweep engine: results depend on the case specs only, never on the scheduling."""

from __future__ import annotations

import dataclasses
import pickle
import sys
from concurrent.futures import ThreadPoolExecutor
from functools import partial

import numpy as np
import pytest

from osmc.rollout import RolloutError
from sim.runner import prepare, run
from sim.sweep import (
    CaseResult,
    CaseSpec,
    Evaluate,
    _tasks,
    evaluate,
    observables,
    run_spec,
    run_sweep,
)

pytestmark = pytest.mark.numerics

# Short, cheap, and varied: both backends, a seeded noise, a perturbation, an initial-state
# override and a failure (the fixed-pitch quadrotor is lost at about 6.5 s: left-domain).
TORA_X0 = (0.5, 0.0, 1.0, 0.0)
CASES = [
    CaseSpec("inverted-pendulum/hjb", "analytic", seed=1, duration=0.5),
    CaseSpec("inverted-pendulum/hjb", "mujoco", seed=2, duration=0.5),
    CaseSpec("inverted-pendulum/clf", "mujoco", seed=3, perturbation={"mass": 1.3}, duration=0.5),
    CaseSpec("double-integrator/smc", "mujoco", seed=4, perturbation={"mass": 0.7}, duration=0.5),
    CaseSpec("double-integrator/osmc", "analytic", seed=5, duration=0.5),
    CaseSpec("tora/corrected", "mujoco", x0=TORA_X0, duration=0.5),
    CaseSpec("inverted-pendulum/sdre", "analytic", seed=3, duration=0.5),
]
FAILING = CaseSpec("quadrotor/nonnegative-thrust", "mujoco", duration=7.0)


def _bits(metrics) -> dict[str, str]:
    """Floats by their exact bits (so that NaN equals NaN)."""
    return {k: float(v).hex() for k, v in metrics.items()}


def _key(results: list[CaseResult]) -> list:
    """Everything a result carries, floats bit for bit."""
    return [(r.spec, r.status, _bits(r.metrics)) for r in results]


@pytest.fixture(scope="module")
def serial():
    return run_sweep(CASES, observables, executor="serial")


def test_serial_results_are_the_direct_runs(serial):
    """The engine adds nothing: each metric is the scenario's observable of the run the
    runner gives for the same spec (same prepare, seed, duration, state)."""
    assert [r.spec for r in serial] == CASES and all(r.ok for r in serial)
    for spec, r in zip(CASES, serial, strict=True):
        p = prepare(spec.scenario, perturb=spec.perturb)
        if spec.x0 is not None:
            p = dataclasses.replace(p, case=dataclasses.replace(p.case, x0=spec.x0))
        direct = p.scenario.figures(run(p, spec.backend, seed=spec.seed, duration=spec.duration))
        assert _bits(r.metrics) == _bits(direct)


def test_the_initial_state_override_reaches_the_rollout():
    r = run_spec(CASES[5])
    assert tuple(r.x[0]) == pytest.approx(TORA_X0, abs=1e-12)


def test_local_pool_of_two_workers_is_bit_identical(serial):
    pooled = run_sweep(CASES, observables, executor="process", workers=2, chunksize=2)
    assert _key(pooled) == _key(serial)
    # Any chunking and the default pool give the same.
    assert _key(run_sweep(CASES, observables, workers=2, chunksize=1)) == _key(serial)


def test_a_given_executor_is_used_and_left_open(serial):
    with ThreadPoolExecutor(2) as ex:
        assert _key(run_sweep(CASES[:2], observables, executor=ex)) == _key(serial[:2])
        assert ex.submit(lambda: 1).result() == 1  # still open


@pytest.mark.slow
def test_dask_local_cluster_is_bit_identical(serial):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        dashboard_address=None,
        silence_logs=40,
    ) as cluster:
        address = cluster.scheduler_address.removeprefix("tcp://")
        results = run_sweep(CASES, observables, executor=f"dask://{address}", chunksize=2)
        mixed = run_sweep(MIXED, Evaluate(_summary), executor=f"dask://{address}")
    assert _key(results) == _key(serial)
    alone = run_sweep(MIXED, partial(evaluate, metrics=_summary), executor="serial")
    assert _key(mixed) == _key(alone)


def test_a_failing_case_keeps_its_status_and_partial_metrics():
    """The fixed-pitch quadrotor leaves the reduced model's domain (|psi| -> pi/2) at about
    6.5 s: that case reports left-domain and the metrics of the rollout up to then; the
    sweep goes on, serially and on a pool alike."""
    with pytest.raises(RolloutError) as err:
        run_spec(FAILING)
    partial_rollout = err.value.rollout
    expected = prepare(FAILING.scenario).scenario.figures(partial_rollout)
    cases = [FAILING, CASES[0]]
    for executor in ("serial", "process"):
        failed, fine = run_sweep(cases, observables, executor=executor, workers=2, chunksize=1)
        assert failed.status == "left-domain" and "psi" in failed.message
        assert _bits(failed.metrics) == _bits(expected)
        assert 6.0 < partial_rollout.t[-1] < FAILING.duration
        assert fine.ok


def test_a_metric_undefined_on_a_partial_rollout_leaves_the_status():
    def needs_ten_seconds(rollout):
        if rollout.t[-1] < 10.0:
            raise ValueError("too short")
        return {}

    r = evaluate(FAILING, needs_ten_seconds)
    assert r.status == "left-domain" and r.metrics == {} and "too short" in r.message


def _final_x1(spec):
    return {"x1": run_spec(spec).x[-1, 0]}


def test_a_metrics_mapping_is_taken_as_completed(serial):
    (r,) = run_sweep(CASES[:1], _final_x1, executor="serial")
    assert r.ok and r.metrics == {"x1": serial[0].metrics["x1_final"]}


@pytest.mark.parametrize(
    "executor", ["threads", "dask://", "dask://host", "dask://host:port", "tcp://h:1", 3]
)
def test_bad_executor_lists_the_valid_forms(executor):
    with pytest.raises(ValueError, match=r"valid forms: .*'serial'.*'process'.*'dask://HOST:PORT'"):
        run_sweep(CASES[:1], observables, executor=executor)


def test_missing_dask_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails
    with pytest.raises(ImportError, match=r"'\.\[dask\]'.*'dask' extra"):
        run_sweep(CASES[:1], observables, executor="dask://127.0.0.1:8786")


@pytest.mark.parametrize("kw", [{"workers": 0}, {"workers": 1.5}, {"chunksize": 0}])
def test_bad_sizes_are_refused(kw):
    with pytest.raises(ValueError, match="positive integer"):
        run_sweep(CASES[:1], observables, executor="process", **kw)


def test_spec_normalises_and_pickles():
    a = CaseSpec("tora/corrected", perturbation={"mass": 1.3, "damping": 2}, seed=True + 1)
    b = CaseSpec("tora/corrected", perturbation=(("damping", 2.0), ("mass", 1.3)), seed=2)
    assert a == b and hash(a) == hash(b) and pickle.loads(pickle.dumps(a)) == a
    assert a.perturb == {"damping": 2.0, "mass": 1.3}
    for bad in ({"seed": -1}, {"seed": 1.5}, {"backend": "bullet"}, {"duration": 0.0}):
        with pytest.raises(ValueError):
            CaseSpec("tora/corrected", **bad)


def test_empty_sweep_is_empty():
    assert run_sweep([], observables, executor="process", workers=2) == []


def _blas_threads(spec):
    from sim.sweep import _blas_controls

    return {f"lib{i}": get() for i, (_, get) in enumerate(_blas_controls())}


@pytest.mark.parametrize("executor", ["serial", "process"])
def test_cases_run_with_one_blas_thread_and_the_count_is_restored(executor):
    """A case is single-threaded: the engine sets every loaded OpenBLAS to one thread for
    the sweep (its idle threads otherwise compete for the cores; the fork pool's workers
    inherit it) and restores this process's count after."""
    from sim.sweep import _blas_controls

    controls = _blas_controls()
    if not controls:
        pytest.skip("no OpenBLAS loaded (numpy built on another BLAS)")
    before = [get() for _, get in controls]
    controls[0][0](2)  # more than one (where the library allows it), so that one is a change
    count = controls[0][1]()
    try:
        results = run_sweep(CASES[:2], _blas_threads, executor=executor, workers=2)
        assert [set(r.metrics.values()) for r in results] == [{1.0}, {1.0}]
        assert controls[0][1]() == count
    finally:
        for (setter, _), n in zip(controls, before, strict=True):
            setter(n)


def _summary(rollout):
    """Metrics any scenario has: the final state, the control's energy, the length."""
    out = {f"x{i}": v for i, v in enumerate(rollout.x[-1].tolist())}
    return {**out, "u2": float(np.sum(rollout.u**2)), "n": float(rollout.n_intervals)}


# Ensemble groups (hjb x 4 seeds, two initial states; osmc x 2), a scenario without an array
# form (tora: the cascade law), a lone analytic case, and a MuJoCo case between them.
MIXED = [
    *(CaseSpec("inverted-pendulum/hjb", "analytic", seed=s, duration=0.5) for s in range(3)),
    CaseSpec("tora/corrected", "analytic", duration=0.5),
    CaseSpec("inverted-pendulum/hjb", "mujoco", seed=2, duration=0.5),
    CaseSpec("inverted-pendulum/hjb", "analytic", seed=7, x0=(0.2, -1.0), duration=0.5),
    CaseSpec("double-integrator/osmc", "analytic", seed=5, duration=0.5),
    CaseSpec("tora/corrected", "analytic", x0=(0.2, 0.0, -0.5, 0.0), duration=0.5),
    CaseSpec("double-integrator/osmc", "analytic", seed=6, duration=0.5),
    CaseSpec("inverted-pendulum/sdre", "analytic", seed=3, duration=0.5),
]


def test_every_case_is_its_solo_run_bit_for_bit():
    # A sweep's case is the same compiled run as the case run alone (run_spec), in this
    # process or in a worker: the metrics carry the solo run's bits.
    alone = [_score_alone(c) for c in MIXED]
    for executor, workers in (("serial", None), ("process", 2)):
        swept = run_sweep(MIXED, Evaluate(_summary), executor=executor, workers=workers)
        assert [_bits(r.metrics) for r in swept] == alone and all(r.ok for r in swept)


def _score_alone(spec: CaseSpec) -> dict[str, str]:
    return _bits(_summary(run_spec(spec)))


def test_cases_travel_in_about_four_tasks_per_worker():
    cases = [CaseSpec("inverted-pendulum/hjb", "analytic", seed=s) for s in range(140)]
    assert [len(t) for t in _tasks(cases, 2, None)] == [18] * 7 + [14]
    assert [len(t) for t in _tasks(cases * 10, 2, None)] == [64] * 21 + [56]  # at most 64
    assert [len(t) for t in _tasks(cases, 2, 50)] == [50, 50, 40]
    tasks = _tasks(cases, 1, None, max_alone=1)
    assert len(tasks) == 140 and sorted(i for t in tasks for i in t) == list(range(140))


def test_a_wrong_initial_state_length_is_refused_alone_or_among_others():
    bad = CaseSpec("inverted-pendulum/hjb", "analytic", x0=(1.0, 2.0, 3.0), duration=0.1)
    good = CaseSpec("inverted-pendulum/hjb", "analytic", duration=0.1)
    for cases in ([bad], [good, bad]):
        with pytest.raises(ValueError, match="x0 of inverted-pendulum/hjb has 2 states, got 3"):
            run_sweep(cases, Evaluate(_summary), executor="serial")


def _counted(cases, fn, **options) -> tuple[list[CaseResult], list[tuple[int, int]]]:
    calls: list[tuple[int, int]] = []
    results = run_sweep(
        cases, fn, progress=lambda done, total: calls.append((done, total)), **options
    )
    return results, calls


def test_progress_counts_every_case_as_its_task_ends_and_changes_no_result(serial):
    n = len(CASES)
    # Serially, one case at a time: every case counted, the results the same bits.
    results, calls = _counted(CASES, observables, executor="serial")
    assert _key(results) == _key(serial)
    assert calls == [(k, n) for k in range(n + 1)]
    # In a pool, as the tasks end (any order): from 0 to every case, never backwards.
    pooled, calls = _counted(CASES, observables, executor="process", workers=2, chunksize=2)
    assert _key(pooled) == _key(serial)
    done = [d for d, total in calls]
    assert calls[0] == (0, n) and calls[-1] == (n, n) and done == sorted(done)
    assert len(calls) == 1 + len(_tasks(CASES, 2, 2))


def test_a_case_of_a_scenario_replaced_under_its_name_runs_the_new_one():
    """The per-process cache of prepared scenarios is keyed by name; a scenario registered
    again under that name (``replace=True``) is prepared again, not served from it."""
    import dataclasses

    from sim import scenarios
    from sim.sweep import CaseSpec, run_spec

    base = scenarios.load("tora/published")
    name = "my-tora/x0"
    start = {**base.parameters, "x0.z1": dataclasses.replace(base.parameters["x0.z1"], default=0.5)}
    try:
        scenarios.register(dataclasses.replace(base, name=name))
        first = run_spec(CaseSpec(name, backend="analytic", duration=0.01))
        scenarios.register(dataclasses.replace(base, name=name, parameters=start), replace=True)
        second = run_spec(CaseSpec(name, backend="analytic", duration=0.01))
    finally:
        scenarios._REGISTERED.pop(name, None)
    assert first.x[0, 0] == base.defaults()["x0.z1"] and second.x[0, 0] == 0.5
